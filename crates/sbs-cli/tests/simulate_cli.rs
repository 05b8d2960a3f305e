//! System tests of `sbs simulate`, `sbs report` and the scenarios, through the real
//! binary, on the default vehicle (the paper's tractor) at standstill unless stated.

use serde_json::Value as Json;
use std::path::Path;

mod common;
use common::*;

/// One parsed trace.csv.
struct Trace {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Trace {
    fn read(path: &Path) -> Trace {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let columns: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        // every column is a number but the text column `diag` (read as NaN here)
        let rows = lines
            .map(|l| {
                l.split(',')
                    .zip(&columns)
                    // `diag` is text; an empty field (`was_deg` without a wheel-angle
                    // sensor) has no value
                    .map(|(x, c)| {
                        if c == "diag" || x.is_empty() {
                            f64::NAN
                        } else {
                            x.parse().unwrap()
                        }
                    })
                    .collect()
            })
            .collect();
        Trace { columns, rows }
    }

    fn col(&self, name: &str) -> usize {
        self.columns
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    /// Value of `name` at the first sample at or after `t_s`.
    fn at(&self, name: &str, t_s: f64) -> f64 {
        let (t, c) = (self.col("t_s"), self.col(name));
        self.rows
            .iter()
            .find(|r| r[t] >= t_s - 1e-9)
            .map(|r| r[c])
            .unwrap()
    }

    fn max_over(&self, name: &str, from: f64, to: f64) -> f64 {
        let (t, c) = (self.col("t_s"), self.col(name));
        self.rows
            .iter()
            .filter(|r| r[t] >= from && r[t] <= to)
            .map(|r| r[c])
            .fold(f64::NEG_INFINITY, f64::max)
    }

    fn min_over(&self, name: &str, from: f64, to: f64) -> f64 {
        let (t, c) = (self.col("t_s"), self.col(name));
        self.rows
            .iter()
            .filter(|r| r[t] >= from && r[t] <= to)
            .map(|r| r[c])
            .fold(f64::INFINITY, f64::min)
    }
}

/// Run `sbs simulate` with `args` into a fresh directory; return it with the summary.
/// `sbs simulate FILE --out DIR/o` run in `dir`, which must be refused with exit code
/// 2 and write nothing; its stderr.
fn simulate_refused(file: &std::path::Path, dir: &std::path::Path) -> String {
    let out = dir.join("o");
    let o = sbs(
        &["simulate", file.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir,
    );
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(!out.exists(), "nothing written");
    e
}

fn simulate(args: &[&str]) -> (tempfile::TempDir, Json) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let mut all = vec!["simulate"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let o = sbs(&all, dir.path());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (dir, summary)
}

fn trace_of(dir: &tempfile::TempDir) -> Trace {
    Trace::read(&dir.path().join("o").join("trace.csv"))
}

/// The wheel angle at which the target ring reaches P1 on the default vehicle:
/// sensor at r_K·sin 60° + 2.5 mm with a 5 mm window (ring 4 mm + beam 1 mm), so the
/// ring's leading edge meets the beam at 60°, the paper's θ_W.
const LIMIT_DEG: f64 = 60.0;

#[test]
fn full_left_turns_fast_stops_at_p1_holds_and_returns_to_straight() {
    let (dir, s) = simulate(&["turn-and-return"]);
    let t = trace_of(&dir);
    // the columns the issue asks for, in its order
    let expected = "t_s,lever_travel_mm,wheel_angle_deg,wheel_left_deg,wheel_right_deg,cylinder_position_mm,sa_a,sb_a,c1_on,c2_on,pump_pressure_bar,chamber_a_bar,chamber_b_bar,aux_motor_on,speed_kmh,x_m,y_m,heading_deg,driver_power_w";
    assert!(t.columns.join(",").starts_with(expected));
    // 1 ms output interval
    assert!((t.at("t_s", 1.0) - 1.0).abs() < 1e-9 && (t.rows[1][0] - 0.001).abs() < 1e-12);

    let delay = s["response_delay_s"].as_f64().unwrap();
    assert!(
        delay > 0.0 && delay < 0.1,
        "wheels move within 0.1 s of the lever: {delay}"
    );
    // stops at the left limit set by P1 (a little past it: sensor, coil and valve delays)
    let max = s["max_wheel_angle_deg"].as_f64().unwrap();
    assert!(max > LIMIT_DEG && max < LIMIT_DEG + 4.0, "{max}");
    // S-A is cut at the limit while C1 stays on
    assert!(t.at("sa_a", 2.5) < 0.01 && t.at("c1_on", 2.5) == 1.0);
    // stays there while the lever is held
    let held = t.at("wheel_angle_deg", 2.9) - t.at("wheel_angle_deg", 1.9);
    assert!(held.abs() < 0.5, "held: {held}");
    // release: S-B returns the wheels, then all stops near straight
    assert!(t.at("sb_a", 3.3) > 1.0);
    let centring = s["centring_error_deg"].as_f64().unwrap();
    // the valve closes late (sensor, contactor and spool delays): the return from the left
    // overshoots past the centre to the right, so the error is negative, within the window
    assert!(
        centring < 0.0 && centring > -1.0,
        "overshoots a little past the centre: {centring}"
    );
    assert!(t.at("c1_on", 5.9) == 0.0 && t.at("sa_a", 5.9) < 0.01 && t.at("sb_a", 5.9) < 0.01);
    assert!((t.at("wheel_angle_deg", 5.99) - centring).abs() < 0.1);
    let ret = s["return_time_s"].as_f64().unwrap();
    assert!(
        ret > 0.8 && ret < 1.6,
        "60° back at about the turning rate: {ret}"
    );
    // the summary's required keys
    for k in [
        "scenario",
        "control",
        "max_wheel_angle_deg",
        "min_wheel_angle_deg",
        "final_wheel_angle_deg",
        "response_delay_s",
        "centring_error_deg",
        "return_time_s",
        "peak_pump_pressure_bar",
        "driver_energy_j",
        "simulated_s",
        "wall_s",
        "realtime_factor",
    ] {
        assert!(s.get(k).is_some(), "summary has {k}");
    }
    assert_eq!(s["simulated_s"].as_f64().unwrap(), 6.0);
    // the driver's work is the switch spring's energy ½·K·x² = 0.05 J for 10 mm at 1000 N/m
    let e = s["driver_energy_j"].as_f64().unwrap();
    assert!((e - 0.05).abs() < 0.003, "{e}");
    for f in [
        "wheel-angle.svg",
        "wheel-angle.png",
        "pressures.svg",
        "pressures.png",
    ] {
        assert!(
            std::fs::metadata(dir.path().join("o").join(f)).unwrap().len() > 1000,
            "{f}"
        );
    }
}

#[test]
fn a_path_figure_at_standstill_is_not_written_and_the_output_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = sbs(
        &["simulate", "turn-and-return", "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("path.png").exists() && !out.join("path.svg").exists());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("no path figure: the vehicle did not move"),
        "{stdout}"
    );
    // at speed it is written
    let out2 = dir.path().join("c");
    let o = sbs(
        &["simulate", "circle-10kmh", "--out", out2.to_str().unwrap()],
        dir.path(),
    );
    assert!(o.status.success());
    assert!(std::fs::metadata(out2.join("path.png")).unwrap().len() > 1000);
}

#[test]
fn left_hold_keeps_the_angle_for_five_seconds_then_neutral_returns() {
    let (dir, s) = simulate(&["hold"]);
    let t = trace_of(&dir);
    let a0 = t.at("wheel_angle_deg", 1.3);
    assert!(a0 > 10.0, "turned before the hold: {a0}");
    let drift = t.max_over("wheel_angle_deg", 1.3, 6.3) - t.min_over("wheel_angle_deg", 1.3, 6.3);
    assert!(drift < 0.5, "within 0.5° for 5 s: {drift}");
    // both solenoids off while holding
    assert!(t.max_over("sa_a", 1.3, 6.3) < 0.01 && t.max_over("sb_a", 1.3, 6.3) < 0.01);
    let centring = s["centring_error_deg"].as_f64().unwrap();
    assert!(
        centring < 0.0 && centring > -1.0,
        "overshoots a little past the centre: {centring}"
    );
}

#[test]
fn right_mirrors_left_within_a_tenth_of_a_degree() {
    let (l, _) = simulate(&["turn-and-return"]);
    let (r, _) = simulate(&["right-turn-and-return"]);
    let (tl, tr) = (trace_of(&l), trace_of(&r));
    let c = tl.col("wheel_angle_deg");
    let worst = tl
        .rows
        .iter()
        .zip(&tr.rows)
        .map(|(a, b)| (a[c] + b[c]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.1, "mirror: {worst}");
    // and the contactor roles swap
    assert_eq!(tr.at("c2_on", 2.0), 1.0);
    assert_eq!(tr.at("c1_on", 2.0), 0.0);
}

#[test]
fn triplet_matches_fig5_and_no_diodes_fails_to_return() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let o = sbs(
        &[
            "simulate",
            "turn-and-return",
            "--control",
            "fig5-dc,fig6-triplet,fig6-triplet-ac,fig5-no-diodes",
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "comparison.svg",
        "comparison.png",
        "fig5-dc/trace.csv",
        "fig6-triplet/trace.csv",
        "fig5-no-diodes/summary.json",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let all: Json =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(all.as_array().unwrap().len(), 4);
    let dc = Trace::read(&out.join("fig5-dc/trace.csv"));
    let tri = Trace::read(&out.join("fig6-triplet/trace.csv"));
    let nod = Trace::read(&out.join("fig5-no-diodes/trace.csv"));
    let c = dc.col("wheel_angle_deg");
    let worst = dc
        .rows
        .iter()
        .zip(&tri.rows)
        .map(|(a, b)| (a[c] - b[c]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.1, "triplet vs fig5: {worst}");
    // on AC (rms model, AC coils) the timing differs a little, the behaviour not
    let ac = Trace::read(&out.join("fig6-triplet-ac/trace.csv"));
    let worst_ac = dc
        .rows
        .iter()
        .zip(&ac.rows)
        .map(|(a, b)| (a[c] - b[c]).abs())
        .fold(0.0, f64::max);
    assert!(worst_ac < 0.5, "AC triplet vs fig5: {worst_ac}");
    assert!(ac.at("wheel_angle_deg", 5.9).abs() < 1.0);
    // without d1/d2: after release both coils carry current and the wheels stay turned
    assert!(
        nod.at("sa_a", 4.0) > 1.0 && nod.at("sb_a", 4.0) > 1.0,
        "sneak path feeds S-A and S-B"
    );
    assert!(
        nod.at("wheel_angle_deg", 5.9) > 30.0,
        "no return without the diodes"
    );
    assert!(dc.at("wheel_angle_deg", 5.9).abs() < 1.0);
}

#[test]
fn engine_off_main_lever_does_nothing_and_aux_switches_steer_both_ways() {
    let (dir, s) = simulate(&["engine-off-aux"]);
    let t = trace_of(&dir);
    assert!(
        t.max_over("wheel_angle_deg", 0.0, 1.99).abs() < 0.1,
        "main lever without oil"
    );
    assert!(t.min_over("wheel_angle_deg", 0.0, 1.99).abs() < 0.1);
    assert_eq!(t.at("aux_motor_on", 2.5), 1.0);
    assert_eq!(t.at("aux_motor_on", 3.5), 0.0);
    let left = t.at("wheel_angle_deg", 3.0);
    assert!(left > 5.0, "aux left: {left}");
    let right = t.at("wheel_angle_deg", 6.0);
    assert!(right < -5.0, "aux right: {right}");
    // the angle holds while neither aux switch is pressed
    assert!((t.at("wheel_angle_deg", 3.9) - t.at("wheel_angle_deg", 3.3)).abs() < 0.5);
    assert!(s["peak_aux_pressure_bar"].as_f64().unwrap() > 5.0);
}

#[test]
fn held_turn_at_10_kmh_drives_the_expected_circle() {
    let (dir, s) = simulate(&["circle-10kmh"]);
    let path = s["path_radius_m"].as_f64().unwrap();
    let kin = s["kinematic_radius_m"].as_f64().unwrap();
    assert!((path - kin).abs() / kin < 0.02, "path {path} vs L/tan δ {kin}");
    let t = trace_of(&dir);
    assert_eq!(t.at("speed_kmh", 5.0), 10.0);
    // the heading keeps turning left
    assert!(t.at("heading_deg", 19.0) > t.at("heading_deg", 10.0) + 45.0);
}

#[test]
fn ackermann_trapezoid_turns_the_inner_wheel_more_and_the_circle_still_fits() {
    let dir = tempfile::tempdir().unwrap();
    let text = stdout(&sbs(&["vehicle", "show"], dir.path()));
    let line = text.lines().find(|l| l.starts_with("type = ")).unwrap();
    let f = dir.path().join("ackermann.toml");
    // the trapezoid's arms toggle beyond ≈ 58 mm of rod travel: a shorter cylinder, limits at 52 mm
    let set = |text: String, key: &str, value: &str| {
        let old = text
            .lines()
            .find(|l| l.starts_with(&format!("{key} = ")))
            .unwrap()
            .to_string();
        text.replace(&old, &format!("{key} = {value}"))
    };
    let text = set(
        text.replace(line, "type = \"trapezoid\""),
        "cylinder_half_stroke_mm",
        "55.0",
    );
    let text = set(set(text, "p1_position_mm", "52.0"), "p2_position_mm", "-52.0");
    std::fs::write(&f, text).unwrap();
    let (run, s) = simulate(&["circle-10kmh", "--vehicle", f.to_str().unwrap()]);
    let t = trace_of(&run);
    let (l, r, m) = (
        t.at("wheel_left_deg", 10.0),
        t.at("wheel_right_deg", 10.0),
        t.at("wheel_angle_deg", 10.0),
    );
    assert!(l > r + 0.5, "inner (left) wheel turns more: {l} vs {r}");
    assert!(
        (m - 0.5 * (l + r)).abs() < 1e-9,
        "wheel_angle_deg is the mean of both wheels"
    );
    let (path, kin) = (
        s["path_radius_m"].as_f64().unwrap(),
        s["kinematic_radius_m"].as_f64().unwrap(),
    );
    assert!((path - kin).abs() / kin < 0.02, "path {path} vs L/tan δ {kin}");
}

#[test]
fn same_inputs_give_the_same_trace_bit_for_bit() {
    let (a, _) = simulate(&["supply-interruption"]);
    let (b, _) = simulate(&["supply-interruption"]);
    let read = |d: &tempfile::TempDir| std::fs::read(d.path().join("o").join("trace.csv")).unwrap();
    assert_eq!(read(&a), read(&b));
}

#[test]
fn supply_interruption_during_the_return_loses_the_return_direction() {
    let (dir, s) = simulate(&["supply-interruption"]);
    let t = trace_of(&dir);
    assert_eq!(t.at("c1_on", 1.7), 1.0, "returning, C1 holds");
    assert_eq!(
        t.at("c1_on", 2.0),
        0.0,
        "dropped out in the gap and not picked up again"
    );
    let f = s["final_wheel_angle_deg"].as_f64().unwrap();
    assert!(f > 10.0, "the wheels stop short of straight: {f}");
}

#[test]
fn welded_c1_hides_until_the_next_right_turn_which_does_not_return() {
    let (dir, _) = simulate(&["fault-c1-welded"]);
    let t = trace_of(&dir);
    assert!(
        t.at("wheel_angle_deg", 3.9).abs() < 1.0,
        "the return from the left still stops at straight"
    );
    assert_eq!(t.at("c1_on", 3.9), 1.0, "C1 stays picked up: welded");
    assert!(
        t.at("sa_a", 7.0) > 1.0 && t.at("sb_a", 7.0) > 1.0,
        "both coils fed after the right release"
    );
    assert!(
        t.at("wheel_angle_deg", 7.9) < -10.0,
        "the wheels stay turned right"
    );
}

#[test]
fn blind_centre_sensor_lets_the_return_run_to_the_opposite_limit() {
    let (_, s) = simulate(&["fault-p3-stuck-closed"]);
    let min = s["min_wheel_angle_deg"].as_f64().unwrap();
    assert!(min < -LIMIT_DEG && min > -LIMIT_DEG - 4.0, "stopped by P2: {min}");
}

#[test]
fn fault_on_a_missing_element_is_reported_with_the_scenario_line() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("f.toml");
    std::fs::write(
        &f,
        "name = \"f\"\nduration_s = 1.0\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n[[fault]]\nt_s = 0.1\nelement = \"C9\"\nkind = \"welded\"\n",
    )
    .unwrap();
    let o = sbs(&["simulate", f.to_str().unwrap(), "--out", "o"], dir.path());
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("f.toml:5:") && e.contains("C9"), "{e}");
    // and a kind the element cannot have
    std::fs::write(
        &f,
        "name = \"f\"\nduration_s = 1.0\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n[[fault]]\nt_s = 0.1\nelement = \"P3\"\nkind = \"welded\"\n",
    )
    .unwrap();
    let o = sbs(&["simulate", f.to_str().unwrap(), "--out", "o"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("photo sensor"));
    assert!(!dir.path().join("o").exists());
}

#[test]
fn the_vehicle_file_sizes_the_plant_a_larger_flow_control_steers_faster() {
    let dir = tempfile::tempdir().unwrap();
    let shown = sbs(&["vehicle", "show"], dir.path());
    let text = stdout(&shown);
    let line = text
        .lines()
        .find(|l| l.starts_with("flow_control_l_per_min"))
        .unwrap();
    let fast = text.replace(line, "flow_control_l_per_min = 9.3");
    let f = dir.path().join("fast.toml");
    std::fs::write(&f, fast).unwrap();
    let (_, base) = simulate(&["turn-and-return"]);
    let (_, quick) = simulate(&["turn-and-return", "--vehicle", f.to_str().unwrap()]);
    let (tb, tq) = (
        base["return_time_s"].as_f64().unwrap(),
        quick["return_time_s"].as_f64().unwrap(),
    );
    // the return is flow-limited: time ∝ 1 / flow setting (7.75 → 9.3 L/min, −17 %)
    assert!(tq < 0.9 * tb && tq > 0.75 * tb, "{tq} vs {tb}");
    // a non-physical plant value is a located input error
    let bad = text.replace(line, "flow_control_l_per_min = -1.0");
    std::fs::write(&f, bad).unwrap();
    let o = sbs(
        &["simulate", "--vehicle", f.to_str().unwrap(), "--out", "o"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("hydraulics.flow_control_l_per_min"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_out_path_that_is_a_file_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("f"), "x").unwrap();
    for args in [
        vec!["simulate", "--out", "f"],
        vec!["report", "--out", "f"],
        vec!["plot", "analysis", "--out", "f"],
    ] {
        let o = sbs(&args, dir.path());
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains("not a directory"));
    }
    assert_eq!(std::fs::read_to_string(dir.path().join("f")).unwrap(), "x");
}

#[test]
fn output_interval_thins_the_trace() {
    let (dir, _) = simulate(&["turn-and-return", "--output-ms", "10"]);
    let t = trace_of(&dir);
    assert_eq!(t.rows.len(), 601);
    assert!((t.rows[1][0] - 0.01).abs() < 1e-12);
}

#[test]
fn bad_scenario_files_get_located_errors_exit_2_and_nothing_written() {
    let base = "name = \"x\"\nduration_s = 2.0\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n[[lever]]\nt_s = 0.5\nposition = \"left\"\n";
    let cases = [
        (
            base.replace("position = \"left\"", "position = \"sideways\""),
            7,
            "lever[0].position",
            "left, left-hold",
        ),
        (
            base.replace("t_s = 0.5", "t_s = 5.0"),
            6,
            "lever[0].t_s",
            "0 ≤ t_s ≤ duration_s",
        ),
        (
            base.replace("duration_s = 2.0", "duraton_s = 2.0"),
            2,
            "duraton_s",
            "did you mean `duration_s`",
        ),
        (
            base.replace("duration_s = 2.0", "duration_s = \"long\""),
            2,
            "key `duration_s`: wrong type",
            "0 < x ≤ 600 s",
        ),
        (
            base.replace("control = \"fig5-dc\"", "control = \"fig99\""),
            0,
            "",
            "fig5-dc",
        ),
        (
            base.replace("vehicle = \"mf135\"", "vehicle = \"no-such-vehicle.toml\""),
            0,
            "",
            "no-such-vehicle.toml",
        ),
        // a plant part with a kind it cannot have (issue 9's typed faults)
        (
            format!("{base}[[fault]]\nt_s = 0.0\nelement = \"main_valve\"\nkind = \"burst\"\n"),
            11,
            "fault[0].kind",
            "stuck-centre, stuck-left, stuck-right",
        ),
        // a coil fault misspelt
        (
            format!("{base}[[fault]]\nt_s = 0.0\nelement = \"SA\"\nkind = \"coil-opn\"\n"),
            11,
            "fault[0].kind",
            "did you mean `coil-open`",
        ),
    ];
    for (text, line, key, expected) in cases {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("bad.toml");
        std::fs::write(&f, &text).unwrap();
        let e = simulate_refused(&f, dir.path());
        if line > 0 {
            assert!(e.contains(&format!("bad.toml:{line}:")), "line {line}: {e}");
        }
        assert!(e.contains(key), "{key}: {e}");
        assert!(e.contains(expected), "{expected}: {e}");
    }
    let dir = tempfile::tempdir().unwrap();
    let o = sbs(&["simulate", "no-such-scenario", "--out", "o"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("turn-and-return"));
}

#[test]
fn report_is_self_contained_and_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str| {
        let out = dir.path().join(name);
        let o = sbs(&["report", "--out", out.to_str().unwrap()], dir.path());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).contains("report.html"));
        std::fs::read_to_string(out.join("report.html")).unwrap()
    };
    let a = run("r1");
    let b = run("r2");
    assert_eq!(a, b, "same vehicle, same report");
    assert_relay_vs_ecu_table(&a);
    // every figure has a caption saying what it shows
    let figures = a.matches("<figure").count();
    assert_eq!(a.matches("<svg").count(), figures, "every chart is in a <figure>");
    assert_eq!(
        a.matches("<figcaption>").count(),
        figures,
        "every figure has a caption"
    );
    // Figs 15–21, each of the 13 built-in scenarios' wheel-angle panels (mixed-60s the
    // 13th), the pressures of turn-and-return and engine-off-aux, the path at 10 km/h, the
    // variants, the tolerance study's four histograms, the relay-vs-ECU comparison, and
    // the six relay-hazard scenarios under the ECU
    assert_eq!(figures, 7 + 13 + 2 + 1 + 1 + 4 + 1 + 6, "figures in the report");
    for hazard in [
        "supply-interruption",
        "opposite-press-in-return",
        "fault-p3-stuck-closed",
        "p3-blind-mid-turn",
        "p1-blind-to-the-stop",
        "engine-stall-mid-turn",
    ] {
        assert!(
            a.contains(&format!("id=\"ecu-{hazard}\"")),
            "{hazard} under the ECU"
        );
    }
    // the codes are marked with the time they were latched (the 50 ms dropout at 1.8 s
    // is latched 10 ms into it, docs/ecu.md)
    assert!(a.contains("Codes latched: E91 at 1.811 s"), "E91 marked");
    assert!(dir.path().join("r1/tolerance/samples.csv").exists());
    assert!(dir.path().join("r1/tolerance/figures/hist-centring.png").exists());
    assert!(!a.contains("<figcaption></figcaption>"), "no empty caption");
    assert!(
        a.contains("<svg") && !a.contains("<img src=\"http"),
        "figures embedded"
    );
    for s in [
        "turn-and-return",
        "hold",
        "engine-off-aux",
        "circle-10kmh",
        "fig5-no-diodes",
        "Fig 19",
        "388.37",
    ] {
        assert!(a.contains(s), "{s}");
    }
    assert!(dir.path().join("r1/scenarios/hold/trace.csv").exists());
    assert!(dir.path().join("r1/figures/fig15-mechanical-power.png").exists());
}

#[test]
fn was_deg_is_empty_on_the_paper_tractor_and_tracks_the_wheels_on_mf135_was() {
    let (dir, _) = simulate(&["turn-and-return"]);
    let t = trace_of(&dir);
    let c = t.col("was_deg");
    assert!(t.rows.iter().all(|r| r[c].is_nan()), "mf135 has no WAS");
    let (dir, _) = simulate(&["turn-and-return", "--vehicle", "mf135-was"]);
    let t = trace_of(&dir);
    let (c, w) = (t.col("was_deg"), t.col("wheel_angle_deg"));
    // 5 σ (0.1°) + half an ADC step (0.021°) + the hold (≤ 11 ms: a 10 ms sample period
    // and the 1 ms tick) at the wheels' ≈ 62°/s (0.68°)
    for r in &t.rows[1..] {
        assert!((r[c] - r[w]).abs() < 0.5 + 0.022 + 0.69, "{} vs {}", r[c], r[w]);
    }
    assert!(t.max_over("was_deg", 0.0, 10.0) > 55.0);
}

/// Issue 10: `--control ecu` runs the software controller; trace.csv's `diag` column
/// and summary.json's `diagnostics` list show its latched codes (the 50 ms dropout of
/// `supply-interruption` is the under-voltage code E91, and the return is finished).
#[test]
fn control_ecu_shows_its_latched_codes_in_the_trace_and_the_summary() {
    let (dir, summary) = simulate(&["supply-interruption", "--control", "ecu"]);
    assert_eq!(summary["control"], "ecu");
    assert_eq!(summary["diagnostics"], serde_json::json!(["E91"]));
    assert!(
        summary["final_wheel_angle_deg"].as_f64().unwrap().abs() < 0.5,
        "{summary}"
    );
    let text = std::fs::read_to_string(dir.path().join("o/trace.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].ends_with(",diag"));
    assert!(lines[1].ends_with(','), "no code at t = 0: {}", lines[1]);
    assert!(
        lines.last().unwrap().ends_with(",E91"),
        "{}",
        lines.last().unwrap()
    );
    // the relay circuits raise none
    let (_, relay) = simulate(&["supply-interruption"]);
    assert_eq!(relay["diagnostics"], serde_json::json!([]));
}

/// The report's relay-vs-ECU table is computed: each built-in scenario with its relay
/// circuit, the ECU, and the ECU with the WAS, and the figures are the runs' own.
fn assert_relay_vs_ecu_table(html: &str) {
    let start = html.find("id=\"ecu\"").expect("the ECU section");
    let table = &html[start..start + html[start..].find("</table>").unwrap()];
    let n = sbs_sim::scenario::builtin_names().len();
    assert_eq!(
        table.matches("<tr>").count(),
        1 + 3 * n,
        "header + 3 rows per scenario"
    );
    // the ECU with the WAS centres turn-and-return within 0.3° (the system test's bound),
    // the relays at −0.75° (the golden figure)
    let row = |label: &str| {
        let at = table
            .find(&format!("<td>turn-and-return</td><td>{label}</td>"))
            .unwrap_or_else(|| panic!("{label}"));
        let rest = &table[at..];
        let cell = rest.split("<td class=n>").nth(1).unwrap();
        cell[..cell.find("</td>").unwrap()].parse::<f64>().unwrap()
    };
    assert!((row("fig5-dc") + 0.75).abs() < 0.01);
    assert!(row("ecu + WAS (mf135-was)").abs() <= 0.3);
    assert!(
        table.contains("refused:"),
        "the welded-contactor scenario on the ECU"
    );
}

#[test]
fn solver_flag_selects_the_plant_integration_and_the_summary_records_it() {
    // `--solver fixed`: the 0.1 ms step, 10 per 1 ms logic step over the 6 s run; the
    // default is the adaptive solver (issue 17)
    let (_d, fixed) = simulate(&["turn-and-return", "--solver", "fixed"]);
    assert_eq!(fixed["solver"], "fixed");
    assert_eq!(fixed["steps"].as_u64(), Some(60_000));
    assert_eq!(fixed["plant_step_s"].as_f64(), Some(1e-4));
    let (_d, adaptive) = simulate(&["turn-and-return"]);
    assert_eq!(adaptive["solver"], "adaptive");
    assert_eq!(adaptive["solver_rtol"].as_f64(), Some(3e-3));
    assert!(adaptive["plant_step_s"].is_null());
    // the quiet stretches fast-forwarded with the adaptive solver (not with the fixed
    // one): steps across ticks there, so fewer steps than the 6 000 logic ticks
    assert_eq!(fixed["skip_quiet"], false);
    assert_eq!(fixed["ticks_skipped"].as_u64(), Some(0));
    assert_eq!(adaptive["skip_quiet"], true);
    let skipped = adaptive["ticks_skipped"].as_u64().unwrap();
    assert!((1_000..6_000).contains(&skipped), "{skipped}");
    assert!(adaptive["quiet_stretches"].as_u64().unwrap() > 0);
    assert_eq!(adaptive["quiet_stretches_rolled_back"].as_u64(), Some(0));
    let n = adaptive["steps"].as_u64().unwrap();
    assert!((100..6_000).contains(&n), "{n}");
    // the four armature changes (SA in, out; SB in, out) in both
    assert_eq!(fixed["events"].as_u64(), Some(4));
    assert_eq!(adaptive["events"].as_u64(), Some(4));
    let (f, a) = (
        fixed["max_wheel_angle_deg"].as_f64().unwrap(),
        adaptive["max_wheel_angle_deg"].as_f64().unwrap(),
    );
    assert!((f - a).abs() < 0.02, "{f} vs {a}");
}

/// The turn-and-return scenario with `lines` added to its header, written to a file in
/// a fresh directory.
fn turn_with_header(lines: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let text = sbs_sim::scenario::BUILTIN_SCENARIOS
        .iter()
        .find(|(n, _)| *n == "turn-and-return")
        .unwrap()
        .1
        .replace("engine = true\n", &format!("engine = true\n{lines}"));
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.toml");
    std::fs::write(&f, text).unwrap();
    (dir, f)
}

#[test]
fn the_scenario_files_solver_reaches_the_run_and_the_flags_win_over_it() {
    let (_f, file) = turn_with_header("solver = \"adaptive\"\nsolver_rtol = 2e-4\n");
    let path = file.to_str().unwrap();
    let (_d, from_file) = simulate(&[path]);
    assert_eq!(from_file["solver"], "adaptive");
    assert_eq!(from_file["solver_rtol"].as_f64(), Some(2e-4));
    assert!(from_file["plant_step_s"].is_null());
    // what the integration did is the adaptive solver's, not a label: fewer steps than
    // the fixed solver's 60 000, at least one per 1 ms tick stepped (the quiet
    // stretches it fast-forwards span many ticks a step)
    let n = from_file["steps"].as_u64().unwrap();
    let skipped = from_file["ticks_skipped"].as_u64().unwrap();
    assert!(
        skipped > 0 && (6_000 - skipped..60_000).contains(&n),
        "{n}, {skipped} skipped"
    );
    // --solver wins over the file's `solver`
    let (_d, fixed) = simulate(&[path, "--solver", "fixed"]);
    assert_eq!(fixed["solver"], "fixed");
    assert_eq!(fixed["steps"].as_u64(), Some(60_000));
    assert!(fixed["solver_rtol"].is_null());
    // --solver-rtol wins over the file's `solver_rtol`; the file's `solver` still holds,
    // and a looser tolerance takes fewer steps
    let (_d, loose) = simulate(&[path, "--solver-rtol", "1e-2"]);
    assert_eq!(loose["solver"], "adaptive");
    assert_eq!(loose["solver_rtol"].as_f64(), Some(1e-2));
    assert!(loose["steps"].as_u64().unwrap() < n, "{loose:#} against {n}");
    // a file with only a tolerance runs the default, adaptive, at it; `--solver
    // fixed` runs the reference step and ignores it
    let (_f2, rtol_only) = turn_with_header("solver_rtol = 2e-4\n");
    let rtol_path = rtol_only.to_str().unwrap();
    let (_d, plain) = simulate(&[rtol_path]);
    assert_eq!(plain["solver"], "adaptive");
    assert_eq!(plain["solver_rtol"].as_f64(), Some(2e-4));
    assert_eq!(
        plain["steps"], from_file["steps"],
        "the same run as the file's own"
    );
    let (_d, chosen) = simulate(&[rtol_path, "--solver", "fixed"]);
    assert_eq!(chosen["solver"], "fixed");
    assert!(chosen["solver_rtol"].is_null());
}

#[test]
fn a_bad_solver_in_the_scenario_file_is_located_exit_2_and_nothing_written() {
    for (lines, line, column, key, expected) in [
        ("solver = \"bdf\"\n", 10, 10, "solver", "one of fixed, adaptive"),
        (
            "solver = \"adaptive\"\nsolver_rtol = 0.0\n",
            11,
            15,
            "solver_rtol",
            "0 < x ≤ 0.1",
        ),
        ("solver_rtol = \"tight\"\n", 10, 15, "solver_rtol", "0 < x ≤ 0.1"),
    ] {
        let (dir, f) = turn_with_header(lines);
        let e = simulate_refused(&f, dir.path());
        assert!(
            e.contains(&format!("s.toml:{line}:{column}: key `{key}`")),
            "{lines}: {e}"
        );
        assert!(e.contains(expected), "{expected}: {e}");
        assert!(!e.contains("panicked"), "{e}");
    }
}

#[test]
fn solver_rtol_that_is_not_a_tolerance_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = sbs(
        &[
            "simulate",
            "--solver",
            "adaptive",
            "--solver-rtol",
            "0",
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--solver-rtol"));
}
