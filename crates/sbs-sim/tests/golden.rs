//! The documented figures, pinned.
//!
//! `docs/simulation.md` ("What the default tractor shows") and `out/report.html` quote
//! figures of the built-in scenarios on the default vehicle: the 63.3° limit, the
//! −0.75° / −2.02 mm centring overshoot, 38.6° after a supply dropout, −33° with a
//! welded C1, about 57° without the diodes, 138.4 mm against a window edge at 139.2 mm,
//! the angle held in the third step, the end stop at 64.8° (140.2 mm) and −0.73° after
//! it with P1 blind. This test runs every built-in scenario (and
//! `turn-and-return` on `fig5-no-diodes`) through the library and compares its summary
//! figures, with sign, against `tests/golden/summaries.toml` within the tolerance
//! written beside each value; a second test checks that the numbers quoted in
//! `docs/simulation.md` are these values, rounded.
//!
//! When the model changes on purpose, the figures change: run
//! `cargo test -p sbs-sim --test golden -- --nocapture`, read the "now" values
//! printed for each failure, and update the golden file *and* the quoted numbers in
//! `docs/simulation.md` in the same commit (the report computes its sentences from the
//! results, so it follows by itself).

use sbs_sim::runner::prepare;
use sbs_sim::system::{PlantSolver, Steps};
use sbs_sim::trace::TraceRow;
use sbs_sim::Scenario;
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// The golden file, relative to this crate.
const GOLDEN_PATH: &str = "tests/golden/summaries.toml";
const GOLDEN: &str = include_str!("golden/summaries.toml");
const SIMULATION_MD: &str = include_str!("../../../docs/simulation.md");

/// One run's figures by key (the `summary.json` key where there is one); `None` where
/// the summary reports no figure (e.g. no centring error after an auxiliary turn).
type Figures = BTreeMap<String, Option<f64>>;

/// The runs the golden file holds: (section name, scenario, control override).
fn runs() -> Vec<(String, String, Option<&'static str>)> {
    let mut v: Vec<_> = sbs_sim::scenario::builtin_names()
        .into_iter()
        .map(|n| (n.to_string(), n.to_string(), None))
        .collect();
    v.push((
        "turn-and-return+fig5-no-diodes".into(),
        "turn-and-return".into(),
        Some("fig5-no-diodes"),
    ));
    // the software ECU on the relay hazards (docs/ecu.md's table)
    for n in sbs_sim::scenario::ECU_COMPARISON_RUNS {
        v.push((format!("{n}+ecu"), n.into(), Some("ecu")));
    }
    v
}

/// The mean wheel angle at the first sample at or after `t_s`, deg.
fn angle_at(rows: &[TraceRow], t_s: f64) -> f64 {
    rows.iter()
        .find(|r| r.t_s >= t_s - 1e-9)
        .or(rows.last())
        .map_or(f64::NAN, |r| r.wheel_angle_deg)
}

fn measure(scenario: &str, control: Option<&str>) -> Figures {
    let sc = Scenario::load(scenario).expect("built-in scenario");
    let p = prepare(&sc, None, control).expect("built-in scenario prepares");
    let r = p
        // pinned to the fixed 0.1 ms solver, the reference (issue 17)
        .run(
            Steps {
                solver: PlantSolver::Fixed,
                ..Steps::default()
            },
            |_| {},
        )
        .unwrap_or_else(|e| panic!("{scenario}: {e}"));
    let (s, rows) = (&r.summary, &r.rows);
    let mut f = Figures::new();
    let mut put = |k: &str, v: Option<f64>| {
        f.insert(k.to_string(), v);
    };
    put("max_wheel_angle_deg", Some(s.max_wheel_angle_deg));
    put("min_wheel_angle_deg", Some(s.min_wheel_angle_deg));
    put("final_wheel_angle_deg", Some(s.final_wheel_angle_deg));
    put("response_delay_s", s.response_delay_s);
    put("centring_error_deg", s.centring_error_deg);
    put("return_time_s", s.return_time_s);
    put("peak_pump_pressure_bar", Some(s.peak_pump_pressure_bar));
    put("peak_aux_pressure_bar", Some(s.peak_aux_pressure_bar));
    put("driver_energy_j", Some(s.driver_energy_j));
    put("relief_heat_j", Some(s.relief_heat_j));
    put("path_radius_m", s.path_radius_m);
    put("kinematic_radius_m", s.kinematic_radius_m);
    // Figures of the trace that the docs quote beside the summary's.
    let cyl = || rows.iter().map(|r| r.cylinder_position_mm);
    let max_cyl = cyl().fold(f64::NEG_INFINITY, f64::max);
    put("max_cylinder_position_mm", Some(max_cyl));
    put(
        "min_cylinder_position_mm",
        Some(cyl().fold(f64::INFINITY, f64::min)),
    );
    put(
        "final_cylinder_position_mm",
        rows.last().map(|r| r.cylinder_position_mm),
    );
    // The rod where the centring error is taken (the sample the summary reports).
    let last_neutral = sc.lever.last().map(|e| e.t_s);
    put(
        "cylinder_at_centring_stop_mm",
        s.return_time_s.zip(last_neutral).and_then(|(dt, t0)| {
            rows.iter()
                .find(|r| r.t_s >= t0 + dt - 1e-9)
                .map(|r| r.cylinder_position_mm)
        }),
    );
    // How far P1's window (ring + beam) reaches beyond the sensor, and what is left of
    // it at the rod's furthest travel (the left limit of turn-and-return).
    let sn = &p.plant.sensors;
    let edge_mm = (sn.p1_position_m + 0.5 * (sn.ring_width_m + sn.beam_width_m)) * 1e3;
    if scenario == "turn-and-return" && control.is_none() {
        put("p1_window_far_edge_mm", Some(edge_mm));
        put("p1_window_margin_mm", Some(edge_mm - max_cyl));
    }
    if scenario == "hold" {
        // the report's "held at": 0.3 s after the hold command, and the drift until release
        let t0 = sc.lever[1].t_s + 0.3;
        let t1 = sc.lever[2].t_s;
        put("held_angle_deg", Some(angle_at(rows, t0)));
        put("held_drift_deg", Some(angle_at(rows, t1) - angle_at(rows, t0)));
    }
    f
}

/// Every run measured once, shared by the tests of this file.
fn measured() -> &'static BTreeMap<String, Figures> {
    static M: OnceLock<BTreeMap<String, Figures>> = OnceLock::new();
    M.get_or_init(|| {
        runs()
            .into_iter()
            .map(|(section, sc, control)| (section, measure(&sc, control)))
            .collect()
    })
}

/// A golden entry: the value (or none) and its tolerance.
#[derive(Debug, Clone, Copy)]
struct Golden {
    value: Option<f64>,
    tol: f64,
}

fn golden() -> BTreeMap<String, BTreeMap<String, Golden>> {
    let doc: toml::Table = GOLDEN.parse().expect("the golden file is TOML");
    let mut out = BTreeMap::new();
    for (section, t) in doc {
        let t = t.as_table().unwrap_or_else(|| panic!("[{section}] is a table"));
        let mut m = BTreeMap::new();
        for (k, v) in t {
            let g = match v {
                toml::Value::String(s) if s == "none" => Golden {
                    value: None,
                    tol: 0.0,
                },
                toml::Value::Table(e) => Golden {
                    value: Some(
                        e.get("value")
                            .and_then(toml::Value::as_float)
                            .unwrap_or_else(|| panic!("[{section}] {k}: value = <float>")),
                    ),
                    tol: e
                        .get("tol")
                        .and_then(toml::Value::as_float)
                        .unwrap_or_else(|| panic!("[{section}] {k}: tol = <float>")),
                },
                other => panic!("[{section}] {k}: expected {{ value, tol }} or \"none\", found {other}"),
            };
            m.insert(k.clone(), g);
        }
        out.insert(section, m);
    }
    out
}

/// The tolerance a new golden entry gets, by the unit in its key: about the last digit
/// the docs and report print, tightened tenfold; the run is deterministic, so these
/// only absorb floating-point differences between platforms.
fn default_tol(key: &str) -> f64 {
    if key.ends_with("_deg") {
        0.002
    } else if key.ends_with("_mm") {
        0.005
    } else if key.ends_with("_s") {
        0.0015
    } else if key.ends_with("_bar") {
        0.05
    } else if key.ends_with("_j") {
        0.0005
    } else {
        0.005
    }
}

/// The measured figures in the golden file's format, to paste after a deliberate change.
fn as_golden_toml(m: &BTreeMap<String, Figures>) -> String {
    let mut s = String::new();
    for (section, f) in m {
        s.push_str(&format!("\n[\"{section}\"]\n"));
        for (k, v) in f {
            match v {
                None => s.push_str(&format!("{k} = \"none\"\n")),
                Some(x) => s.push_str(&format!("{k} = {{ value = {x:.4}, tol = {} }}\n", default_tol(k))),
            }
        }
    }
    s
}

#[test]
fn built_in_scenarios_reproduce_the_golden_summary_figures() {
    let now = measured();
    let gold = golden();
    let mut problems = vec![];
    for (section, figures) in now {
        let Some(g) = gold.get(section) else {
            problems.push(format!("[{section}] is missing from the golden file"));
            continue;
        };
        for (k, v) in figures {
            match (g.get(k), v) {
                (None, _) => problems.push(format!("[{section}] {k}: not in the golden file (now {v:?})")),
                (Some(e), Some(x)) if e.value.is_some_and(|y| (x - y).abs() <= e.tol) => {}
                (Some(e), None) if e.value.is_none() => {}
                (Some(e), _) => problems.push(format!(
                    "[{section}] {k}: golden {} ± {}, now {}",
                    e.value.map_or("none".into(), |y| y.to_string()),
                    e.tol,
                    v.map_or("none".into(), |x| format!("{x:.6}"))
                )),
            }
        }
        for k in g.keys().filter(|k| !figures.contains_key(*k)) {
            problems.push(format!(
                "[{section}] {k}: in the golden file but no longer measured"
            ));
        }
    }
    for section in gold.keys().filter(|s| !now.contains_key(*s)) {
        problems.push(format!("[{section}]: in the golden file but no longer run"));
    }
    assert!(
        problems.is_empty(),
        "the built-in scenarios no longer give the golden figures:\n  {}\n\n\
         If the model changed on purpose, update {GOLDEN_PATH} and the numbers quoted in \
         docs/simulation.md (\"What the default tractor shows\") together. The measured figures \
         in the golden format:\n{}",
        problems.join("\n  "),
        as_golden_toml(now)
    );
}

/// A number as the docs print it: `decimals` places, a typographic minus (U+2212) for
/// negative values, a `+` when `plus`.
fn quoted(x: f64, decimals: usize, plus: bool) -> String {
    let s = format!("{:.*}", decimals, x.abs());
    if x < 0.0 && s.trim_start_matches(['0', '.']).is_empty() {
        s
    } else if x < 0.0 {
        format!("\u{2212}{s}")
    } else if plus {
        format!("+{s}")
    } else {
        s
    }
}

/// A number as quoted: (value, decimals, with a plus sign).
type Quoted = (f64, usize, bool);

#[test]
fn docs_simulation_md_quotes_the_golden_figures() {
    let gold = golden();
    let g = |section: &str, key: &str| -> f64 {
        gold.get(section)
            .and_then(|m| m.get(key))
            .and_then(|e| e.value)
            .unwrap_or_else(|| panic!("[{section}] {key} has a value in the golden file"))
    };
    let tr = "turn-and-return";
    // (text with one `{}` per number, the numbers as (value, decimals, with plus sign))
    let quotes: Vec<(&str, Vec<Quoted>)> = vec![
        (
            "The wheels stop at {}°",
            vec![(g(tr, "max_wheel_angle_deg"), 1, false)],
        ),
        (
            "Centring error, about {}°",
            vec![(g(tr, "centring_error_deg"), 2, false)],
        ),
        (
            "the rod stops at {} mm",
            vec![(g(tr, "cylinder_at_centring_stop_mm"), 2, false)],
        ),
        (
            "creeps on to {} mm, {}°",
            vec![
                (g(tr, "final_cylinder_position_mm"), 2, false),
                (g(tr, "final_wheel_angle_deg"), 2, false),
            ],
        ),
        (
            "{}° after a left turn, {}° after a right one",
            vec![
                (g(tr, "centring_error_deg"), 2, false),
                (g("right-turn-and-return", "centring_error_deg"), 2, true),
            ],
        ),
        (
            "the wheels stay at about {}°",
            vec![(
                g("turn-and-return+fig5-no-diodes", "final_wheel_angle_deg"),
                0,
                false,
            )],
        ),
        (
            "({}° in `supply-interruption`)",
            vec![(g("supply-interruption", "final_wheel_angle_deg"), 1, false)],
        ),
        (
            "({}° in `fault-c1-welded`)",
            vec![(g("fault-c1-welded", "final_wheel_angle_deg"), 0, false)],
        ),
        (
            "The limit window has {} mm to spare",
            vec![(g(tr, "p1_window_margin_mm"), 2, false)],
        ),
        (
            "the one timed: {} s in `engine-off-aux`",
            vec![(g("engine-off-aux", "response_delay_s"), 3, false)],
        ),
        (
            "crosses the relief valve at ≈ {} bar",
            vec![(g(tr, "peak_pump_pressure_bar"), 0, false)],
        ),
        (
            "the cylinder's end stop at {}° (the rod at {} mm",
            vec![
                (g("p1-blind-to-the-stop", "max_wheel_angle_deg"), 1, false),
                (g("p1-blind-to-the-stop", "max_cylinder_position_mm"), 1, false),
            ],
        ),
        (
            "P3 ends the return as usual ({}°)",
            vec![(g("p1-blind-to-the-stop", "centring_error_deg"), 2, false)],
        ),
        (
            "reaches to {} mm; the wheels stop at {} mm",
            vec![
                (g(tr, "p1_window_far_edge_mm"), 1, false),
                (g(tr, "max_cylinder_position_mm"), 1, false),
            ],
        ),
    ];
    // the docs wrap lines anywhere: compare with whitespace runs collapsed
    let doc = SIMULATION_MD.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut missing = vec![];
    for (pattern, numbers) in quotes {
        let mut text = pattern.to_string();
        for (x, d, plus) in numbers {
            text = text.replacen("{}", &quoted(x, d, plus), 1);
        }
        if !doc.contains(&text) {
            missing.push(text);
        }
    }
    assert!(
        missing.is_empty(),
        "docs/simulation.md should quote the golden figures of {GOLDEN_PATH}; not found:\n  {}\n\
         Update the docs' numbers (or this test's phrases, if the wording changed) together with the golden file.",
        missing.join("\n  ")
    );
}

#[test]
fn quoted_numbers_use_the_typographic_minus_and_no_negative_zero() {
    assert_eq!(quoted(-0.4321, 2, false), "\u{2212}0.43");
    assert_eq!(quoted(0.4321, 2, true), "+0.43");
    assert_eq!(quoted(-0.001, 2, false), "0.00");
    assert_eq!(quoted(56.8, 0, false), "57");
}
