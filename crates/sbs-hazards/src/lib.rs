//! `sbs hazards search` (issue 11 item 4): a bounded exhaustive search over the
//! driver's and the environment's action sequences — the lever to each named
//! position, the auxiliary switches, the main supply's drop and return, each followed
//! by a dwell of 50, 300 or 1500 ms — on the full co-simulation, checking four safety
//! properties ([`Property`]) on every 1 ms row. Breadth first, so the sequence
//! reported for a violated property is a shortest one; states are hashed to discrete
//! cells to prune the tree ([`steering::Cell`]). Each counterexample is written as a
//! scenario file and confirmed by running that file through the full model as
//! `sbs simulate` does. docs/hazards.md says why the full model and not an
//! abstraction, what the cells merge, and what the properties' numbers are.
#![warn(missing_docs)]

pub mod bfs;
pub mod monitor;
pub mod steering;

pub use monitor::{Commands, Monitor, Property, Thresholds, Violation};
pub use steering::{search, Action, Actions, Finding, Move, Report, SearchError, DWELLS_MS};

/// `DIR/hazards.json`: the list of `{property, control, sequence, scenario,
/// confirmed}`, one per finding (`scenario` is the file name written beside it).
pub fn hazards_json(reports: &[Report]) -> String {
    let list: Vec<serde_json::Value> = reports
        .iter()
        .flat_map(|r| {
            r.findings.iter().map(|f| {
                serde_json::json!({
                    "property": f.property.name(),
                    "control": r.control,
                    "sequence": f.sequence.iter().map(|m| m.to_string()).collect::<Vec<_>>(),
                    "scenario": format!("{}.toml", f.scenario_name),
                    "confirmed": f.confirmed,
                })
            })
        })
        .collect();
    let mut s = serde_json::to_string_pretty(&list).unwrap_or_else(|_| "[]".into());
    s.push('\n');
    s
}

/// The summary printed on stdout.
pub fn summary(r: &Report) -> String {
    let mut o = format!(
        "hazard search: control {} on {}, depth {}: {} states explored ({} transitions simulated, {} refused; new cells per level {:?})\n",
        r.control, r.vehicle, r.depth, r.states, r.transitions, r.refused, r.new_per_level
    );
    for p in Property::ALL {
        match r.findings.iter().find(|f| f.property == p) {
            Some(f) => o.push_str(&format!(
                "  {:<19} VIOLATED in {} moves: {}\n  {:<19}   {} ({}.toml): {}\n",
                p.name(),
                f.sequence.len(),
                f.sequence
                    .iter()
                    .map(|m| m.to_string())
                    .collect::<Vec<_>>()
                    .join("; "),
                "",
                if f.confirmed {
                    "confirmed on the full model"
                } else {
                    "NOT confirmed"
                },
                f.scenario_name,
                f.detail
            )),
            None => o.push_str(&format!("  {:<19} holds to depth {}\n", p.name(), r.depth)),
        }
    }
    o
}
