//! The WebSocket's client commands: one JSON object per text frame, at most
//! [`MAX_COMMAND_BYTES`]; the parser never panics (a proptest runs it on arbitrary
//! text) and names what it expected.

use sbs_sim::scenario::{AuxPress, FaultCircuit, LeverPosition};
use serde_json::Value;

/// Largest command accepted, bytes. A command is a few dozen bytes; 4 KiB leaves
/// room for a long element name without letting a client make the server parse
/// megabytes.
pub const MAX_COMMAND_BYTES: usize = 4096;

/// Fastest and slowest real-time factor (issue 13: ×0.1 to ×10).
pub const RATE_RANGE: (f64, f64) = (0.1, 10.0);

/// Largest guidance target, deg: a scenario's `[[guidance]]` `target_deg` range
/// (docs/scenarios.md; the ECU clamps it further to its ±60° limit).
pub const GUIDANCE_MAX_DEG: f64 = 90.0;

/// Largest single-step request, logic steps (10 s of simulated time).
pub const MAX_STEP_COUNT: u64 = 10_000;

/// A fault to inject now.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultSpec {
    /// Circuit of the element.
    pub circuit: FaultCircuit,
    /// Element name, as a scenario's `[[fault]]` names it (`C1`, `P3`, `SA`,
    /// `main_valve`…; `sbs faults list`).
    pub element: String,
    /// Fault kind (the scenario file's names).
    pub kind: String,
    /// New supply voltage, V, for `voltage`.
    pub voltage_v: Option<f64>,
    /// A sensor offset (mm, deg) or noise σ (deg), for `offset` and `noisy`.
    pub value: Option<f64>,
    /// How long a supply drop lasts, s, for `drop`.
    pub duration_s: Option<f64>,
}

/// A client command.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// `{"lever": "left"}`: a named position.
    Lever(LeverPosition),
    /// `{"lever_travel_mm": 4.5}`: a travel, + = left.
    LeverTravelMm(f64),
    /// `{"aux": "right"}` (`left`, `right`, `none`).
    Aux(AuxPress),
    /// `{"engine": true}`.
    Engine(bool),
    /// `{"supply": false}`.
    Supply(bool),
    /// `{"aux_supply": false}`.
    AuxSupply(bool),
    /// `{"speed_kmh": 8.0}`.
    SpeedKmh(f64),
    /// `{"fault": {"circuit": "main", "element": "C1", "kind": "welded"}}`.
    Fault(FaultSpec),
    /// `{"pause": true}`.
    Pause(bool),
    /// `{"rate": 2.0}`: real-time factor.
    Rate(f64),
    /// `{"step": 1}`: run this many 1 ms steps (while paused).
    Step(u64),
    /// `{"reset": {"control": "fig6-ac"}}`: a new session (optionally another variant).
    Reset {
        /// Control variant of the new session; `None` keeps the present one.
        control: Option<String>,
    },
    /// `{"guidance": {"seq": 17, "target_deg": 12.0}}`: one message of a guidance
    /// stream, for the ECU's command channel (signed by the server).
    Guidance {
        /// The sender's sequence number: a number not above the last one is a replay.
        seq: u32,
        /// Target mean wheel angle, deg, + = left.
        target_deg: f64,
    },
}

impl Command {
    /// The command's key.
    pub fn name(&self) -> &'static str {
        match self {
            Command::Lever(_) => "lever",
            Command::LeverTravelMm(_) => "lever_travel_mm",
            Command::Aux(_) => "aux",
            Command::Engine(_) => "engine",
            Command::Supply(_) => "supply",
            Command::AuxSupply(_) => "aux_supply",
            Command::SpeedKmh(_) => "speed_kmh",
            Command::Fault(_) => "fault",
            Command::Pause(_) => "pause",
            Command::Rate(_) => "rate",
            Command::Step(_) => "step",
            Command::Reset { .. } => "reset",
            Command::Guidance { .. } => "guidance",
        }
    }
}

/// Every command key, for error messages.
pub const KEYS: &str = "lever, lever_travel_mm, aux, engine, supply, aux_supply, speed_kmh, fault, pause, rate, step, reset, guidance";

fn lever_position(s: &str) -> Option<LeverPosition> {
    Some(match s {
        "left" => LeverPosition::Left,
        "left-hold" => LeverPosition::LeftHold,
        "neutral" => LeverPosition::Neutral,
        "right-hold" => LeverPosition::RightHold,
        "right" => LeverPosition::Right,
        _ => return None,
    })
}

fn number(v: &Value, key: &str, lo: f64, hi: f64) -> Result<f64, String> {
    match v.as_f64() {
        Some(x) if x.is_finite() && (lo..=hi).contains(&x) => Ok(x),
        _ => Err(format!("`{key}`: expected a number from {lo} to {hi}, got {v}")),
    }
}

fn boolean(v: &Value, key: &str) -> Result<bool, String> {
    v.as_bool()
        .ok_or_else(|| format!("`{key}`: expected true or false, got {v}"))
}

fn short(s: &str) -> String {
    s.chars().take(40).collect()
}

/// Parse one command frame. Errors say what was expected.
pub fn parse(text: &str) -> Result<Command, String> {
    if text.len() > MAX_COMMAND_BYTES {
        return Err(format!(
            "command of {} bytes: at most {MAX_COMMAND_BYTES}",
            text.len()
        ));
    }
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let Value::Object(map) = v else {
        return Err("expected a JSON object with one key".into());
    };
    if map.len() != 1 {
        return Err(format!(
            "expected exactly one key (one of: {KEYS}), got {}",
            map.len()
        ));
    }
    let Some((k, v)) = map.iter().next() else {
        return Err("empty object".into());
    };
    Ok(match k.as_str() {
        "lever" => {
            let s = v.as_str().unwrap_or("");
            Command::Lever(lever_position(s).ok_or_else(|| {
                format!("`lever`: expected one of left, left-hold, neutral, right-hold, right, got {v}")
            })?)
        }
        "lever_travel_mm" => Command::LeverTravelMm(number(v, k, -100.0, 100.0)?),
        "aux" => Command::Aux(match v.as_str() {
            Some("left") => AuxPress::Left,
            Some("right") => AuxPress::Right,
            Some("none") => AuxPress::None,
            _ => return Err(format!("`aux`: expected left, right or none, got {v}")),
        }),
        "engine" => Command::Engine(boolean(v, k)?),
        "supply" => Command::Supply(boolean(v, k)?),
        "aux_supply" => Command::AuxSupply(boolean(v, k)?),
        // the scenario file's range: manoeuvring speeds
        "speed_kmh" => {
            let max = sbs_sim::scenario::MAX_SPEED_KMH;
            Command::SpeedKmh(number(v, k, -max, max)?)
        }
        "pause" => Command::Pause(boolean(v, k)?),
        "rate" => Command::Rate(number(v, k, RATE_RANGE.0, RATE_RANGE.1)?),
        "step" => Command::Step(number(v, k, 1.0, MAX_STEP_COUNT as f64)?.round() as u64),
        "reset" => {
            let control = match v.get("control") {
                None | Some(Value::Null) => None,
                Some(Value::String(s)) if !s.is_empty() && s.len() <= 200 => Some(s.clone()),
                Some(other) => return Err(format!("`reset.control`: expected a circuit name, got {other}")),
            };
            if !v.is_object() {
                return Err(format!(
                    "`reset`: expected an object like {{\"control\": \"fig5-dc\"}}, got {v}"
                ));
            }
            Command::Reset { control }
        }
        "fault" => {
            let circuit = match v.get("circuit").and_then(Value::as_str) {
                None | Some("main") => FaultCircuit::Main,
                Some("aux") => FaultCircuit::Aux,
                Some(o) => {
                    return Err(format!(
                        "`fault.circuit`: expected main or aux, got `{}`",
                        short(o)
                    ))
                }
            };
            let element = v
                .get("element")
                .and_then(Value::as_str)
                .filter(|s| !s.is_empty() && s.len() <= 64)
                .ok_or("`fault.element`: expected an element name (C1, P3, V)")?
                .to_string();
            let kind = v
                .get("kind")
                .and_then(Value::as_str)
                .filter(|s| !s.is_empty() && s.len() <= 64)
                .ok_or("`fault.kind`: expected a fault kind (`sbs faults list`)")?
                .to_string();
            let opt = |key: &str, lo: f64, hi: f64| match v.get(key) {
                None => Ok(None),
                Some(x) => number(x, &format!("fault.{key}"), lo, hi).map(Some),
            };
            let voltage_v = opt("voltage_v", 0.0, 1000.0)?;
            let value = opt("value", -1000.0, 1000.0)?;
            let duration_s = opt("duration_s", 0.0, 600.0)?;
            // the element and kind are checked as a scenario's are (the circuit
            // elements' names against the netlist later, in the session)
            let values = sbs_sim::fault::FaultValues {
                voltage_v,
                value,
                duration_s,
            };
            sbs_sim::fault::Fault::parse(circuit, &element, &kind, values)
                .map_err(|e| format!("`fault`: {e}"))?;
            Command::Fault(FaultSpec {
                circuit,
                element,
                kind,
                voltage_v,
                value,
                duration_s,
            })
        }
        "guidance" => {
            let seq = v
                .get("seq")
                .and_then(Value::as_u64)
                .filter(|n| *n <= u64::from(u32::MAX))
                .ok_or_else(|| format!("`guidance.seq`: expected a whole number 0 to {}", u32::MAX))?;
            let target = v
                .get("target_deg")
                .ok_or("`guidance.target_deg`: expected the target wheel angle, deg")?;
            let target_deg = number(target, "guidance.target_deg", -GUIDANCE_MAX_DEG, GUIDANCE_MAX_DEG)?;
            Command::Guidance {
                seq: seq as u32,
                target_deg,
            }
        }
        other => {
            return Err(format!(
                "unknown command `{}`: expected one of {KEYS}",
                short(other)
            ))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn the_documented_commands_parse() {
        assert_eq!(
            parse(r#"{"lever":"left"}"#),
            Ok(Command::Lever(LeverPosition::Left))
        );
        assert_eq!(
            parse(r#"{"lever_travel_mm":4.5}"#),
            Ok(Command::LeverTravelMm(4.5))
        );
        assert_eq!(parse(r#"{"aux":"right"}"#), Ok(Command::Aux(AuxPress::Right)));
        assert_eq!(parse(r#"{"rate":10}"#), Ok(Command::Rate(10.0)));
        assert!(matches!(
            parse(r#"{"guidance":{"seq":17,"target_deg":12.0}}"#),
            Ok(Command::Guidance {
                seq: 17,
                target_deg: 12.0
            })
        ));
        for bad in [
            r#"{"guidance":{"target_deg":12.0}}"#,
            r#"{"guidance":{"seq":-1,"target_deg":12.0}}"#,
            r#"{"guidance":{"seq":1.5,"target_deg":12.0}}"#,
            r#"{"guidance":{"seq":4294967296,"target_deg":1}}"#,
            r#"{"guidance":{"seq":1}}"#,
            r#"{"guidance":{"seq":1,"target_deg":91}}"#,
            r#"{"guidance":{"seq":1,"target_deg":"12"}}"#,
        ] {
            let e = parse(bad).unwrap_err();
            assert!(e.contains("guidance."), "{bad}: {e}");
        }
        let f = parse(r#"{"fault":{"element":"C1","kind":"welded"}}"#).unwrap();
        assert_eq!(
            f,
            Command::Fault(FaultSpec {
                circuit: FaultCircuit::Main,
                element: "C1".into(),
                kind: "welded".into(),
                voltage_v: None,
                value: None,
                duration_s: None,
            })
        );
    }

    #[test]
    fn bad_commands_say_what_was_expected() {
        assert!(parse(r#"{"lever":"up"}"#).unwrap_err().contains("left-hold"));
        assert!(parse(r#"{"rate":11}"#).unwrap_err().contains("0.1 to 10"));
        assert!(parse(r#"{"rate":0.05}"#).is_err());
        assert!(parse(r#"{"lever":"left","aux":"none"}"#)
            .unwrap_err()
            .contains("exactly one key"));
        assert!(parse("[1]").is_err());
        assert!(parse(r#"{"fault":{"element":"C1","kind":"melted"}}"#)
            .unwrap_err()
            .contains("welded"));
        assert!(parse(&format!("{{\"lever\":\"{}\"}}", "x".repeat(5000)))
            .unwrap_err()
            .contains("at most"));
    }

    proptest! {
        #[test]
        fn the_command_parser_never_panics(s in ".{0,300}") {
            let _ = parse(&s);
        }

        #[test]
        fn json_shaped_input_never_panics(k in "[a-z_]{0,12}", v in prop_oneof![
            Just("null".to_string()), Just("{}".to_string()), Just("[]".to_string()),
            any::<f64>().prop_map(|x| format!("{x}")), "\"[a-z-]{0,10}\"",
            Just(r#"{"element":"","kind":"voltage"}"#.to_string()),
        ]) {
            let _ = parse(&format!("{{\"{k}\":{v}}}"));
        }
    }
}
