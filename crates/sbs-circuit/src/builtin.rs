//! The paper's circuits, shipped as TOML under `circuits/` and built into the
//! library with `include_str!`.

use crate::error::SourceError;
use crate::netlist::Netlist;

/// Built-in netlists: (name, TOML source, one-line summary).
pub const BUILTINS: &[(&str, &str, &str)] = &[
    (
        "fig5-dc",
        include_str!("../../../circuits/fig5-dc.toml"),
        "Fig 5: DC circuit, double stop-start switches with staggered tongues, diodes d1/d2",
    ),
    (
        "fig5-no-diodes",
        include_str!("../../../circuits/fig5-no-diodes.toml"),
        "Fig 5 without d1/d2: shows the sneak path the diodes prevent",
    ),
    (
        "fig5-two-p3",
        include_str!("../../../circuits/fig5-two-p3.toml"),
        "Fig 5 with a second P3 contact so each holding rung has its own (project variant)",
    ),
    (
        "fig5-interlocked",
        include_str!("../../../circuits/fig5-interlocked.toml"),
        "Fig 5 with NC interlock contacts between C1 and C2 (project variant)",
    ),
    (
        "fig6-triplet",
        include_str!("../../../circuits/fig6-triplet.toml"),
        "Fig 6: triplet switches (two start, one stop), no diodes, 24 V DC",
    ),
    (
        "fig6-triplet-ac",
        include_str!("../../../circuits/fig6-triplet-ac.toml"),
        "Fig 6 on 24 V 50 Hz AC (rms model, AC coils)",
    ),
    (
        "fig7-lever",
        include_str!("../../../circuits/fig7-lever.toml"),
        "Fig 7: Fig 5 circuit with b1 and b2 in one box driven by the lever (+ = b1, - = b2)",
    ),
    (
        "fig8-auxiliary",
        include_str!("../../../circuits/fig8-auxiliary.toml"),
        "Fig 8: auxiliary circuit, two start switches, valve coils, motor-pump M, shut-off solenoids V",
    ),
];

/// TOML source of a built-in netlist.
pub fn source(name: &str) -> Option<&'static str> {
    BUILTINS.iter().find(|b| b.0 == name).map(|b| b.1)
}

/// Names of the built-in netlists.
pub fn names() -> impl Iterator<Item = &'static str> {
    BUILTINS.iter().map(|b| b.0)
}

/// Parse a built-in netlist. `None` if no built-in has that name.
pub fn load(name: &str) -> Option<Result<Netlist, SourceError>> {
    source(name).map(|src| Netlist::parse(src, &format!("<builtin {name}>")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_and_is_named_after_itself() {
        for (name, _, _) in BUILTINS {
            let n = load(name).unwrap().unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(&n.name, name);
        }
    }

    #[test]
    fn unknown_builtin_is_none() {
        assert!(load("fig99").is_none());
    }
}
