//! What the system tests that compare two integrations of the same runs share: the
//! runs, and the summary figures' bound.
#![allow(dead_code)] // each test binary uses its own part

use sbs_sim::trace::Summary;

/// Every built-in scenario on its own circuits, and the ECU's comparison runs of
/// docs/ecu.md ([`sbs_sim::scenario::ECU_COMPARISON_RUNS`]).
pub fn builtin_and_ecu_runs() -> Vec<(String, Option<&'static str>)> {
    let mut runs: Vec<(String, Option<&str>)> = sbs_sim::scenario::builtin_names()
        .into_iter()
        .map(|n| (n.to_string(), None))
        .collect();
    for n in sbs_sim::scenario::ECU_COMPARISON_RUNS {
        runs.push((n.to_string(), Some("ecu")));
    }
    runs
}

/// The summary's limit angles and centring error of `a` and `b` that differ by more
/// than 0.02° (issue 17's bound) or exist in one only, as messages naming `label`
/// and the two runs (`names`).
pub fn angle_differences(label: &str, a: &Summary, b: &Summary, names: (&str, &str)) -> Vec<String> {
    let mut bad = vec![];
    for (what, x, y) in [
        (
            "max wheel angle",
            Some(a.max_wheel_angle_deg),
            Some(b.max_wheel_angle_deg),
        ),
        (
            "min wheel angle",
            Some(a.min_wheel_angle_deg),
            Some(b.min_wheel_angle_deg),
        ),
        ("centring error", a.centring_error_deg, b.centring_error_deg),
    ] {
        match (x, y) {
            (Some(x), Some(y)) if (x - y).abs() <= 0.02 => {}
            (None, None) => {}
            _ => bad.push(format!("{label}: {what} {} {x:?}, {} {y:?}", names.0, names.1)),
        }
    }
    bad
}
