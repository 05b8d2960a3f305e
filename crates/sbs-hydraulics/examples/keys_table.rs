//! Print the plant's vehicle-file keys as a Markdown table (used for docs/plant.md).
//! `cargo run -p sbs-hydraulics --example keys_table`
use sbs_hydraulics::keys::{AXLE_KEYS, PLANT_CHOICE_KEYS, PLANT_KEYS};
use sbs_hydraulics::PlantParams;

fn bound(b: Option<(f64, bool)>, lower: bool) -> String {
    match b {
        None => String::new(),
        Some((v, inc)) => match (lower, inc) {
            (true, true) => format!("≥ {v}"),
            (true, false) => format!("> {v}"),
            (false, true) => format!("≤ {v}"),
            (false, false) => format!("< {v}"),
        },
    }
}

fn main() {
    let d = PlantParams::default();
    println!("| key | unit | range | default | meaning |");
    println!("| --- | --- | --- | --- | --- |");
    for c in PLANT_CHOICE_KEYS {
        println!(
            "| `{}` | | {} | `{}` | {} |",
            c.key,
            c.options.join(", "),
            d.choice(c.key).unwrap(),
            c.doc
        );
    }
    for k in PLANT_KEYS.iter().chain(AXLE_KEYS) {
        let r = [bound(k.min, true), bound(k.max, false)]
            .into_iter()
            .filter(|s| !s.is_empty())
            .collect::<Vec<_>>()
            .join(", ");
        let v = d.number(k.key).unwrap();
        let v = format!("{:.6}", v)
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string();
        println!(
            "| `{}` | {} | {} | {} | {} |",
            k.key,
            k.unit,
            if r.is_empty() { "any".into() } else { r },
            v,
            k.doc
        );
    }
}
