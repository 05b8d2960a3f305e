//! Every key of a scenario file, declared once: table, name, unit, allowed values,
//! default and meaning. The parser ([`crate::scenario`]) takes its ranges and choices
//! and the wording of its errors from here, and [`markdown`] prints the same table
//! for `docs/scenarios.md` (a test keeps the two equal), so the documented format is
//! the one that is parsed.

use crate::scenario::{
    GuidanceStream, LeverPosition, SolverKind, MAX_DURATION_S, MAX_SOLVER_RTOL, MAX_SPEED_KMH,
};
use sbs_config::schema::{Kind, Range};

/// One key of a scenario file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScenarioKey {
    /// The array of tables the key belongs to (`lever` for `[[lever]]` entries), or
    /// `""` for the top level.
    pub table: &'static str,
    /// The key as written in the file.
    pub name: &'static str,
    /// Unit as shown to users, empty for none.
    pub unit: &'static str,
    /// What values it takes; for event times the range is completed by the scenario's
    /// own `duration_s`.
    pub kind: Kind,
    /// Whether the key must be present.
    pub required: bool,
    /// The value used when the key is left out, as prose (empty when required).
    pub default: &'static str,
    /// What it is and why its limits are what they are.
    pub doc: &'static str,
}

impl ScenarioKey {
    /// What a value must look like, for error messages and the docs.
    pub fn expected(&self) -> String {
        let base = match self.kind {
            Kind::Number(r) => r.describe(self.unit),
            Kind::Text => "a string".to_string(),
            Kind::Bool => "true or false".to_string(),
            Kind::Choice(options) => format!("one of {}", options.join(", ")),
        };
        if self.name == "t_s" {
            format!("{base}, at most duration_s")
        } else {
            base
        }
    }
}

const fn key(
    table: &'static str,
    name: &'static str,
    unit: &'static str,
    kind: Kind,
    default: &'static str,
    doc: &'static str,
) -> ScenarioKey {
    ScenarioKey {
        table,
        name,
        unit,
        kind,
        required: default.is_empty(),
        default,
        doc,
    }
}

const TIME: Kind = Kind::Number(Range::NON_NEGATIVE);
const TIME_DOC: &str =
    "time of the event from the start of the run; events of one kind in non-decreasing order";
const SPEED: Kind = Kind::Number(Range::closed(-MAX_SPEED_KMH, MAX_SPEED_KMH));
const AUX_PRESS: &[&str] = &["left", "right", "none"];
const FAULT_CIRCUITS: &[&str] = &["main", "aux"];

/// The tables of a scenario file, in file order: (name, what an entry is).
pub const TABLES: &[(&str, &str)] = &[
    ("", "top level"),
    ("speed", "A speed timeline, linearly interpolated, held before the first and after the last point (instead of `speed_kmh`)"),
    ("lever", "At `t_s` the lever starts moving to a position (paper Fig 7); give exactly one of `position` and `travel_mm`"),
    ("aux", "Which auxiliary start switch is held from `t_s` on (paper Fig 8)"),
    ("set", "Machine state from `t_s` on; at least one of `engine`, `supply`, `aux_supply`"),
    ("fault", "A fault injected at `t_s` (DESIGN.md §6), checked against the circuit before anything runs"),
    ("guidance", "From `t_s` on, the guidance command stream to the software controller (`control = \"ecu\"` only; docs/ecu.md): messages signed with HMAC-SHA256 under the ECU's key, every 1/`rate_hz`; guidance needs a wheel-angle sensor"),
];

/// Every key, in file order.
pub const SCENARIO_KEYS: &[ScenarioKey] = &[
    key("", "name", "", Kind::Text, "", "name of the scenario, used in reports; not empty"),
    key("", "description", "", Kind::Text, "empty", "what the scenario shows, for `sbs scenario list` and the report"),
    key(
        "",
        "duration_s",
        "s",
        Kind::Number(Range::up_to(MAX_DURATION_S)),
        "",
        "simulated time; at most 600 s because every 1 ms sample is kept in memory for the summary (about 120 MB at 600 s)",
    ),
    key(
        "",
        "control",
        "",
        Kind::Text,
        "",
        "main control circuit: a built-in name (`sbs circuit list`) or a netlist file; it must be a main circuit, with the photo sensors P1, P2, P3 that limit the turn and return the wheels (paper Fig 5), or `ecu` for the software controller (docs/ecu.md) on the Fig 5 machine",
    ),
    key("", "vehicle", "", Kind::Text, "", "a built-in vehicle (`sbs vehicle list`) or a vehicle file"),
    key(
        "",
        "aux_control",
        "",
        Kind::Text,
        "`fig8-auxiliary`",
        "auxiliary circuit: a built-in name or a netlist file; it must be an auxiliary circuit, with the motor-pump M and no photo sensors (paper Fig 8)",
    ),
    key(
        "",
        "speed_kmh",
        "km/h",
        SPEED,
        "0",
        "constant vehicle speed, + = forward; the kinematic vehicle model is for manoeuvring speeds, hence ±60 km/h; not together with `[[speed]]`",
    ),
    key("", "engine", "", Kind::Bool, "true", "engine running (main pump driven) at the start"),
    key(
        "",
        "engine_speed_rpm",
        "rpm",
        Kind::Number(Range::up_to(10_000.0)),
        "2000",
        "engine (main pump drive) speed while it runs; the pump exceeds the flow control valve's setting from about 1600 rpm (docs/plant.md); use `engine = false` for a stopped engine",
    ),
    key(
        "",
        "lever_move_time_s",
        "s",
        Kind::Number(Range::up_to(5.0)),
        "0.05",
        "time one lever move takes; a hand moves the 10 mm lever in a few tens of milliseconds, and a move is never instant, so the staggered contacts are crossed in order",
    ),
    key(
        "",
        "solver",
        "",
        Kind::Choice(&SolverKind::NAMES),
        "`adaptive`",
        "how the plant is integrated (docs/performance.md, issue 17): `adaptive`, error-controlled steps with the quiet stretches run ahead of the controller, within every accuracy bound of a 10 µs reference; `fixed`, 0.1 ms steps, the reference the golden figures pin; `sbs simulate --solver` overrides it",
    ),
    key(
        "",
        "solver_rtol",
        "",
        Kind::Number(Range::up_to(MAX_SOLVER_RTOL)),
        "0.003",
        "relative tolerance of the adaptive solver, whenever it runs (this file's `solver` or `--solver adaptive`); its absolute tolerances scale with it; 3e-3 keeps every built-in run within 0.04 % of a 10 µs reference's wheel-angle trace and 0.002° of its limit and centring angles (test `adaptive_solver_matches_fixed_and_a_fine_reference_on_every_builtin_scenario`; 1e-2 breaks the 0.02° bound), above 0.1 the error control means nothing; `sbs simulate --solver-rtol` overrides it",
    ),
    key("speed", "t_s", "s", TIME, "", TIME_DOC),
    key("speed", "speed_kmh", "km/h", SPEED, "", "speed at `t_s`, + = forward"),
    key("lever", "t_s", "s", TIME, "", TIME_DOC),
    key(
        "lever",
        "position",
        "",
        Kind::Choice(&LeverPosition::NAMES),
        "none",
        "a named position resolved on the circuit: `left` is b1's full travel, `left-hold` halfway between where b1's last stop contact opens and its first start contact closes (the paper's third step); `right`, `right-hold` the same on b2",
    ),
    key(
        "lever",
        "travel_mm",
        "mm",
        Kind::Number(Range { min: None, max: None }),
        "none",
        "lever travel, + = left (presses b1), − = right (presses b2)",
    ),
    key("aux", "t_s", "s", TIME, "", TIME_DOC),
    key("aux", "press", "", Kind::Choice(AUX_PRESS), "", "the auxiliary start switch held from now on"),
    key("set", "t_s", "s", TIME, "", TIME_DOC),
    key("set", "engine", "", Kind::Bool, "unchanged", "engine (main pump) on or off"),
    key("set", "supply", "", Kind::Bool, "unchanged", "main circuit supply on or off"),
    key("set", "aux_supply", "", Kind::Bool, "unchanged", "auxiliary circuit supply on or off"),
    key("fault", "t_s", "s", TIME, "", TIME_DOC),
    key(
        "fault",
        "circuit",
        "",
        Kind::Choice(FAULT_CIRCUITS),
        "`main`",
        "the circuit the element is in: `main` (`control`) or `aux` (`aux_control`)",
    ),
    key(
        "fault",
        "element",
        "",
        Kind::Text,
        "",
        "what fails: a part of the plant (`main_valve`, `hose_a`, `hose_b`, `hose_p`, `pump`, `relief`, `flow_control`, `check_valve`, `V1`/`V2` as valves, `aux_motor`), of the machine (the valve coils `SA`, `SB`, `V1`, `V2`; the photo sensors `P1`, `P2`, `P3`, `P3b`; `WAS`; `main_pressure`; `supply`, `aux_supply`) or an element of the relay circuit named by its netlist (a contactor `C1`, a fuse `e`, a supply `V`); `sbs faults list` lists every mode",
    ),
    key(
        "fault",
        "kind",
        "",
        Kind::Text,
        "",
        "what happens to it: the plant's `stuck-centre`, `stuck-left`, `stuck-right`, `burst`, `lost`, `stuck-open`, `stuck-closed`, `stalled`; a coil's `coil-open`, `coil-short`; a photo sensor's `stuck-open`, `stuck-closed`, `offset`; the WAS's `stuck`, `offset`, `noisy`; `main_pressure` `stuck`; `aux_motor` `open`; a supply bus's `drop`; a contactor's `coil-open`, `coil-short`, `welded`, `wont-pick-up`, `wont-drop-out`; a fuse's `blown`; a netlist supply's `voltage`; `ok` clears a coil, sensor or contactor fault",
    ),
    key(
        "fault",
        "voltage_v",
        "V",
        Kind::Number(Range::NON_NEGATIVE),
        "none",
        "for `kind = \"voltage\"` only (and then required): the supply's new voltage",
    ),
    key(
        "fault",
        "value",
        "mm or deg",
        Kind::Number(Range::open(-1000.0, 1000.0)),
        "none",
        "for `offset` (a photo sensor's shift in mm, the WAS's in deg) and `noisy` (the WAS's σ in deg) only, and then required",
    ),
    key(
        "fault",
        "duration_s",
        "s",
        Kind::Number(Range::POSITIVE),
        "none",
        "for a supply bus's `drop` only (and then required): how long it stays off",
    ),
    key("guidance", "t_s", "s", TIME, "", TIME_DOC),
    key(
        "guidance",
        "target_deg",
        "deg",
        Kind::Number(Range::closed(-90.0, 90.0)),
        "the previous entry's",
        "target mean wheel angle, + = left; the ECU clamps it to its ±60° limit; the first sending entry needs one",
    ),
    key(
        "guidance",
        "rate_hz",
        "Hz",
        Kind::Number(Range::closed(1.0, 1000.0)),
        "50",
        "messages per second (at most one per 1 ms tick)",
    ),
    key(
        "guidance",
        "stream",
        "",
        Kind::Choice(&GuidanceStream::NAMES),
        "`send`",
        "`send` authentic messages, `stop` sending, `corrupt` (wrong tags), `replay` (the last authentic message again, its old sequence number)",
    ),
];

/// The key `name` of `table` (`""` for the top level).
pub fn scenario_key(table: &str, name: &str) -> Option<&'static ScenarioKey> {
    SCENARIO_KEYS.iter().find(|k| k.table == table && k.name == name)
}

/// The key table as Markdown, one table per section, for `docs/scenarios.md`.
pub fn markdown() -> String {
    let mut out = String::new();
    for (table, what) in TABLES {
        let title = if table.is_empty() {
            "Top level".to_string()
        } else {
            format!("`[[{table}]]`")
        };
        out.push_str(&format!("### {title}\n\n"));
        if !table.is_empty() {
            out.push_str(&format!("{what}.\n\n"));
        }
        out.push_str("| key | unit | allowed | default | meaning |\n| --- | --- | --- | --- | --- |\n");
        for k in SCENARIO_KEYS.iter().filter(|k| k.table == *table) {
            let default = if k.required { "required" } else { k.default };
            out.push_str(&format!(
                "| `{}` | {} | {} | {} | {} |\n",
                k.name,
                k.unit,
                k.expected(),
                default,
                k.doc
            ));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{DEFAULT_ENGINE_SPEED_RPM, DEFAULT_LEVER_MOVE_TIME_S};

    /// The defaults written in the table are the parser's.
    #[test]
    fn documented_defaults_are_the_parsers() {
        assert_eq!(scenario_key("", "lever_move_time_s").unwrap().default, "0.05");
        assert_eq!(DEFAULT_LEVER_MOVE_TIME_S, 0.05);
        assert_eq!(scenario_key("", "engine_speed_rpm").unwrap().default, "2000");
        assert_eq!(DEFAULT_ENGINE_SPEED_RPM, 2000.0);
        assert_eq!(
            scenario_key("", "aux_control").unwrap().default,
            format!("`{}`", crate::runner::DEFAULT_AUX_CIRCUIT)
        );
        assert_eq!(scenario_key("", "solver").unwrap().default, "`adaptive`");
        assert_eq!(
            crate::scenario::SolverSetting::default().plant_solver().name(),
            "adaptive"
        );
        assert_eq!(crate::system::PlantSolver::default().name(), "fixed");
        assert_eq!(scenario_key("", "solver_rtol").unwrap().default, "0.003");
        assert_eq!(crate::system::DEFAULT_SOLVER_RTOL, 0.003);
    }

    #[test]
    fn every_table_has_keys_and_every_key_a_table() {
        for k in SCENARIO_KEYS {
            assert!(TABLES.iter().any(|(t, _)| *t == k.table), "{}", k.name);
        }
        for (t, _) in TABLES {
            assert!(SCENARIO_KEYS.iter().any(|k| k.table == *t), "{t}");
        }
    }

    /// Every value the table documents for a choice key parses, and a value outside
    /// it does not: the table is the parser's list, not a copy.
    #[test]
    fn every_documented_choice_is_accepted_by_the_parser() {
        let base = "name = \"t\"\nduration_s = 5.0\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n";
        let entry = |table: &str, name: &str, value: &str| {
            if table.is_empty() {
                return format!("{base}{name} = \"{value}\"\n");
            }
            let rest = match table {
                "lever" => "",
                "aux" => "",
                "guidance" => "target_deg = 5.0\n",
                "fault" if name == "circuit" => "element = \"C1\"\nkind = \"ok\"\n",
                "fault" => "element = \"V\"\nvoltage_v = 1.0\n",
                _ => unreachable!(),
            };
            let rest = if table == "fault" && name == "kind" && value != "voltage" {
                "element = \"C1\"\n"
            } else {
                rest
            };
            format!("{base}[[{table}]]\nt_s = 1.0\n{name} = \"{value}\"\n{rest}")
        };
        for k in SCENARIO_KEYS {
            let Kind::Choice(options) = k.kind else { continue };
            for o in options {
                let text = entry(k.table, k.name, o);
                crate::Scenario::parse(&text, "t")
                    .unwrap_or_else(|e| panic!("{}.{} = {o}: {e}", k.table, k.name));
            }
            let e = crate::Scenario::parse(&entry(k.table, k.name, "zzz"), "t").unwrap_err();
            assert_eq!(
                e.expected.as_deref().map(|x| x.starts_with(&k.expected())),
                Some(true),
                "{e}"
            );
        }
    }

    /// docs/scenarios.md carries the generated table between its markers; regenerate
    /// with `cargo run -p sbs-sim --example scenario_keys` and paste.
    #[test]
    fn docs_scenarios_md_lists_every_key_as_the_parser_reads_it() {
        let doc = include_str!("../../../docs/scenarios.md");
        let begin =
            "<!-- scenario-keys:begin (generated: cargo run -p sbs-sim --example scenario_keys) -->\n";
        let end = "<!-- scenario-keys:end -->";
        let start = doc.find(begin).expect("begin marker") + begin.len();
        let stop = doc.find(end).expect("end marker");
        assert_eq!(
            &doc[start..stop],
            markdown(),
            "docs/scenarios.md is out of date: run `cargo run -p sbs-sim --example scenario_keys`"
        );
    }
}
