//! Every fault of the typed fault model (issue 9 item 3), injected through a scenario's
//! `[[fault]]` entry into a run of the default tractor, against what the part's failure
//! must do: an independent expectation each (no motion where the oil or the force is
//! gone, motion with no lever where a spool is jammed, the same run as the equivalent
//! timeline, a coil current below its pick-up from Ohm's law…).
use sbs_sim::runner::{prepare, RunResult};
use sbs_sim::system::Steps;
use sbs_sim::trace::TraceRow;
use sbs_sim::Scenario;

/// Lever left at 0.2 s, neutral at 1.2 s (the wheels reach ≈ 55° and return).
const LEFT: &str = r#"
name = "left"
duration_s = 3.0
control = "fig5-dc"
vehicle = "VEHICLE"
speed_kmh = 0.0
[[lever]]
t_s = 0.2
position = "left"
[[lever]]
t_s = 1.2
position = "neutral"
"#;

/// Lever right at 0.2 s, neutral at 1.2 s.
const RIGHT: &str = r#"
name = "right"
duration_s = 3.0
control = "fig5-dc"
vehicle = "mf135"
speed_kmh = 0.0
[[lever]]
t_s = 0.2
position = "right"
[[lever]]
t_s = 1.2
position = "neutral"
"#;

/// Engine off, the auxiliary left switch held from 0.2 to 1.2 s.
const AUX_LEFT: &str = r#"
name = "aux-left"
duration_s = 2.0
control = "fig5-dc"
vehicle = "mf135"
speed_kmh = 0.0
engine = false
[[aux]]
t_s = 0.2
press = "left"
[[aux]]
t_s = 1.2
press = "none"
"#;

/// The lever left alone: nothing should move.
const STILL: &str = r#"
name = "still"
duration_s = 1.5
control = "fig5-dc"
vehicle = "mf135"
speed_kmh = 0.0
"#;

fn run_text(text: &str) -> RunResult {
    let s = Scenario::parse(text, "fault-test.toml").unwrap_or_else(|e| panic!("{e}"));
    prepare(&s, None, None)
        .unwrap_or_else(|e| panic!("{e}"))
        .run(Steps::default(), |_| {})
        .unwrap_or_else(|e| panic!("{e}"))
}

/// `base` with one fault entry (`extra` lines such as `value = 2.0`) at `t_s`.
fn with_fault(base: &str, t_s: f64, element: &str, kind: &str, extra: &str) -> RunResult {
    run_text(&format!(
        "{}[[fault]]\nt_s = {t_s}\nelement = \"{element}\"\nkind = \"{kind}\"\n{extra}\n",
        base.replace("VEHICLE", "mf135")
    ))
}

fn max_deg(r: &RunResult) -> f64 {
    r.rows.iter().map(|x| x.wheel_angle_deg).fold(f64::MIN, f64::max)
}

fn min_deg(r: &RunResult) -> f64 {
    r.rows.iter().map(|x| x.wheel_angle_deg).fold(f64::MAX, f64::min)
}

fn at(r: &RunResult, t_s: f64) -> &TraceRow {
    r.rows
        .iter()
        .find(|x| x.t_s >= t_s - 1e-9)
        .unwrap_or(r.rows.last().unwrap())
}

#[test]
fn the_healthy_runs_these_tests_compare_with_steer() {
    let left = run_text(&LEFT.replace("VEHICLE", "mf135"));
    assert!(max_deg(&left) > 50.0 && at(&left, 3.0).wheel_angle_deg.abs() < 1.5);
    assert!(min_deg(&run_text(RIGHT)) < -50.0);
    assert!(max_deg(&run_text(AUX_LEFT)) > 10.0, "the aux circuit steers");
    assert!(max_deg(&run_text(STILL)).abs() < 1e-9);
}

#[test]
fn an_open_or_shorted_valve_coil_steers_nothing_its_way() {
    for kind in ["coil-open", "coil-short"] {
        let r = with_fault(LEFT, 0.0, "SA", kind, "");
        assert!(max_deg(&r) < 0.5, "SA {kind}: {}", max_deg(&r));
        // the turns carry no current however the wiring feeds them
        assert!(r.rows.iter().all(|x| x.sa_a < 1e-9), "SA {kind}");
        let r = with_fault(RIGHT, 0.0, "SB", kind, "");
        assert!(min_deg(&r) > -0.5, "SB {kind}: {}", min_deg(&r));
    }
    // a short draws through the 0.05 Ω short what the wiring lets through: the main
    // fuse blows once the coil is fed, and then nothing steers either way
    let s = Scenario::parse(
        &format!(
            "{}[[fault]]\nt_s = 0.0\nelement = \"SA\"\nkind = \"coil-short\"\n",
            LEFT.replace("VEHICLE", "mf135")
        ),
        "f.toml",
    )
    .unwrap();
    let p = prepare(&s, None, None).unwrap();
    let mut sys = p.system(Steps::default()).unwrap();
    for _ in 0..1000 {
        sys.step();
    }
    assert!(
        sys.relay().unwrap().main().fuse_blown("e").unwrap(),
        "the 0.05 Ω short blows fuse e"
    );
}

#[test]
fn a_jammed_main_spool_steers_with_no_lever_or_not_at_all() {
    let r = with_fault(STILL, 0.2, "main_valve", "stuck-left", "");
    assert!(max_deg(&r) > 30.0, "stuck-left: {}", max_deg(&r));
    let r = with_fault(STILL, 0.2, "main_valve", "stuck-right", "");
    assert!(min_deg(&r) < -30.0, "stuck-right: {}", min_deg(&r));
    let r = with_fault(LEFT, 0.0, "main_valve", "stuck-centre", "");
    assert!(max_deg(&r).abs() < 0.5, "stuck-centre: {}", max_deg(&r));
}

#[test]
fn no_oil_to_the_cylinder_means_no_steering() {
    // the pump lost, the relief stuck open (≈ 7 bar, below the ≈ 30 bar the load
    // needs), the flow control stuck closed, the A hose burst (the whole flow escapes
    // through 20 mm² at ≈ 0.7 bar), the A line's shut-off valve stuck closed
    for (element, kind) in [
        ("pump", "lost"),
        ("relief", "stuck-open"),
        ("flow_control", "stuck-closed"),
        ("hose_a", "burst"),
        ("hose_p", "burst"),
        ("V1", "stuck-closed"),
    ] {
        let r = with_fault(LEFT, 0.0, element, kind, "");
        assert!(max_deg(&r) < 2.0, "{element} {kind}: {}", max_deg(&r));
        // where the oil leaves the pump line, it never reaches the 125 bar relief
        if matches!(element, "pump" | "relief" | "hose_p") {
            assert!(
                r.rows.iter().all(|x| x.pump_pressure_bar < 100.0),
                "{element} {kind}: the pump line cannot reach the relief"
            );
        }
    }
    // a blocked line locks the cylinder both ways: the other chamber cannot take oil
    // in (V1 on a right turn) or let it out (V2 on a left turn)
    let r = with_fault(RIGHT, 0.0, "V1", "stuck-closed", "");
    assert!(min_deg(&r) > -2.0, "V1 stuck-closed, right: {}", min_deg(&r));
    let r = with_fault(LEFT, 0.0, "V2", "stuck-closed", "");
    assert!(max_deg(&r) < 2.0, "V2 stuck-closed, left: {}", max_deg(&r));
}

#[test]
fn a_burst_b_hose_lets_the_turn_through_but_not_the_return() {
    // turning left, B is the return side: it drains to tank anyway; the return needs
    // pressure in B, which the burst hose cannot hold
    let r = with_fault(LEFT, 0.0, "hose_b", "burst", "");
    assert!(max_deg(&r) > 30.0, "{}", max_deg(&r));
    assert!(
        at(&r, 3.0).wheel_angle_deg > 20.0,
        "no return: {}",
        at(&r, 3.0).wheel_angle_deg
    );
}

#[test]
fn the_auxiliary_pump_fails_with_its_motor_or_check_valve() {
    for (element, kind) in [
        ("aux_motor", "open"),
        ("aux_motor", "stalled"),
        ("check_valve", "stuck-closed"),
    ] {
        let r = with_fault(AUX_LEFT, 0.0, element, kind, "");
        assert!(max_deg(&r) < 0.5, "{element} {kind}: {}", max_deg(&r));
    }
    // a stalled rotor draws V/R through the wiring, an open winding nothing
    let r = with_fault(AUX_LEFT, 0.0, "aux_motor", "stalled", "");
    let i = at(&r, 0.5).aux_motor_a;
    assert!(
        i > 35.0 && i < 48.0,
        "stall current {i} A (24 V over 0.5 Ω and the wiring)"
    );
    let r = with_fault(AUX_LEFT, 0.0, "aux_motor", "open", "");
    assert!(r.rows.iter().all(|x| x.aux_motor_a == 0.0));
    // the check valve stuck open: the pump still delivers while it runs
    let r = with_fault(AUX_LEFT, 0.0, "check_valve", "stuck-open", "");
    assert!(max_deg(&r) > 5.0, "{}", max_deg(&r));
}

#[test]
fn the_aux_valve_coil_and_the_shut_off_coils_fail_on_the_aux_circuit() {
    let r = run_text(&format!(
        "{AUX_LEFT}[[fault]]\nt_s = 0.0\ncircuit = \"aux\"\nelement = \"SA\"\nkind = \"coil-open\"\n"
    ));
    assert!(max_deg(&r) < 0.5, "aux SA open: {}", max_deg(&r));
    // an open V1 coil leaves V1 open on the aux circuit
    let r = with_fault(AUX_LEFT, 0.0, "V1", "coil-open", "");
    assert!(r.rows.iter().all(|x| x.v1_closure < 1e-9), "V1 never closes");
    assert!(at(&r, 1.0).v2_closure > 0.9, "V2 still does");
}

#[test]
fn photo_sensor_faults_move_or_lose_the_centring_stop() {
    let healthy = run_text(&LEFT.replace("VEHICLE", "mf135"));
    let end = |r: &RunResult| at(r, 3.0).wheel_angle_deg;
    // P3 blind: the return runs through centre to the other limit
    let r = with_fault(LEFT, 0.0, "P3", "stuck-closed", "");
    assert!(min_deg(&r) < -30.0, "{}", min_deg(&r));
    // P3 shifted 5 mm to the left: the return stops ≈ 5 mm of rod earlier, about 2° at
    // this linkage (the rod moves 134.5 mm for 60°); the sign follows the shift
    let r = with_fault(LEFT, 0.0, "P3", "offset", "value = 5.0");
    let shift = end(&r) - end(&healthy);
    assert!(shift > 1.0 && shift < 3.5, "P3 +5 mm: {shift}°");
}

#[test]
fn a_supply_drop_fault_is_the_same_run_as_the_supply_timeline() {
    let text = include_str!("../../../scenarios/supply-interruption.toml");
    let timeline = run_text(text);
    let cut = text.find("[[set]]").unwrap();
    let r = run_text(&format!(
        "{}[[fault]]\nt_s = 1.8\nelement = \"supply\"\nkind = \"drop\"\nduration_s = 0.05\n",
        &text[..cut]
    ));
    assert_eq!(timeline.rows, r.rows);
    assert!(at(&r, 5.0).wheel_angle_deg > 30.0, "the relays forgot the return");
}

#[test]
fn circuit_faults_still_reach_the_netlist() {
    // fuse e blown: nothing is fed
    assert!(max_deg(&with_fault(LEFT, 0.0, "e", "blown", "")) < 0.5);
    // the supply sagging to 12 V: the contactors pick up at 70 % of their 24 V (16.8 V),
    // so C1 never closes and nothing steers; at 20 V they do, and S-A pulls in
    // (20/18 = 1.1 A ≥ its 0.875 A pick-up)
    let r = with_fault(LEFT, 0.0, "V", "voltage", "voltage_v = 12.0");
    assert!(
        max_deg(&r) < 0.5 && r.rows.iter().all(|x| !x.c1_on),
        "{}",
        max_deg(&r)
    );
    let r = with_fault(LEFT, 0.0, "V", "voltage", "voltage_v = 20.0");
    assert!(max_deg(&r) > 30.0, "{}", max_deg(&r));
    let i = r.rows.iter().map(|x| x.sa_a).fold(0.0, f64::max);
    assert!(
        i < 20.0 / 18.0 && i > 0.95 * 20.0 / 18.0 * 0.95,
        "S-A at 20 V: {i} A"
    );
}

#[test]
fn was_faults_change_what_the_sensor_reads_not_the_wheels() {
    let base = LEFT.replace("VEHICLE", "mf135-was");
    let run = |extra: &str| run_text(&format!("{base}{extra}"));
    let healthy = run("");
    let fault = |kind: &str, value: &str| {
        run(&format!(
            "[[fault]]\nt_s = 0.5\nelement = \"WAS\"\nkind = \"{kind}\"\n{value}\n"
        ))
    };
    let stuck = fault("stuck", "");
    let held = at(&stuck, 0.52).was_deg.unwrap();
    assert!(stuck
        .rows
        .iter()
        .filter(|x| x.t_s > 0.52)
        .all(|x| x.was_deg == Some(held)));
    let offset = fault("offset", "value = 3.0");
    for t in [1.0, 2.0, 2.9] {
        let x = at(&offset, t);
        // 3° plus the sensor's own noise (0.1° σ), quantisation and hold
        assert!(
            (x.was_deg.unwrap() - x.wheel_angle_deg - 3.0).abs() < 1.0,
            "{t}: {x:?}"
        );
    }
    let noisy = fault("noisy", "value = 2.0");
    let late: Vec<f64> = noisy
        .rows
        .iter()
        .filter(|x| x.t_s > 2.5)
        .map(|x| x.was_deg.unwrap() - x.wheel_angle_deg)
        .collect();
    let sd = (late.iter().map(|d| d * d).sum::<f64>() / late.len() as f64).sqrt();
    assert!(sd > 1.0 && sd < 3.0, "σ ≈ 2°: {sd}");
    // the relay circuits do not read the WAS: the wheels do the same
    assert_eq!(
        healthy.rows.iter().map(|x| x.wheel_angle_deg).collect::<Vec<_>>(),
        noisy.rows.iter().map(|x| x.wheel_angle_deg).collect::<Vec<_>>()
    );
}

#[test]
fn a_bad_fault_entry_is_a_located_error() {
    let text = format!(
        "{}[[fault]]\nt_s = 0.0\nelement = \"hose_a\"\nkind = \"stuck-left\"\n",
        LEFT.replace("VEHICLE", "mf135")
    );
    let e = Scenario::parse(&text, "f.toml").unwrap_err();
    assert_eq!(e.key.as_deref(), Some("fault[0].kind"));
    assert_eq!(
        e.line,
        Some(
            text.lines()
                .position(|l| l.starts_with("kind = \"stuck-left\""))
                .unwrap()
                + 1
        )
    );
    assert!(e.expected.as_deref().unwrap().contains("burst"), "{e}");
    // a netlist element the circuit does not have: found when the system is built
    let text = format!(
        "{}[[fault]]\nt_s = 0.0\nelement = \"C9\"\nkind = \"welded\"\n",
        LEFT.replace("VEHICLE", "mf135")
    );
    let s = Scenario::parse(&text, "f.toml").unwrap();
    let e = prepare(&s, None, None)
        .err()
        .expect("no C9 in fig5-dc")
        .to_string();
    assert!(e.starts_with("f.toml:") && e.contains("`C9`"), "{e}");
}

#[test]
fn a_stuck_open_shut_off_valve_is_latent_with_a_closed_centre_and_leaks_the_aux_flow_with_an_open_one() {
    // on the aux circuit V1/V2 must close the main lines. Behind a closed-centre main
    // valve an open V finds the line blocked anyway: a latent fault, the aux turn the
    // same. Behind an open-centre valve (A, B to tank at neutral) the aux oil goes
    // back to tank through the open V: the turn is lost.
    let closed = max_deg(&run_text(AUX_LEFT));
    let dir = std::env::temp_dir().join(format!("sbs-faults-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let open_centre = dir.join("open-centre.toml");
    let mf = include_str!("../../../vehicles/mf135.toml");
    assert!(mf.contains("valve_centre = \"closed\""));
    std::fs::write(
        &open_centre,
        mf.replace("valve_centre = \"closed\"", "valve_centre = \"open\""),
    )
    .unwrap();
    let on_open = AUX_LEFT.replace(
        "vehicle = \"mf135\"",
        &format!("vehicle = {:?}", open_centre.to_str().unwrap()),
    );
    let open_healthy = max_deg(&run_text(&on_open));
    // (once the switch is let go, V opens again and the open centre lets the load
    // push the wheels back a little: the peak is a few degrees lower)
    assert!(
        open_healthy > 0.8 * closed,
        "V closed, open centre: {open_healthy} vs {closed}"
    );
    // V1 on the A line matters on a left turn (A is fed), V2 on a right one; mirrored,
    // the angles are the negatives
    for (v, sign) in [("V1", 1.0), ("V2", -1.0)] {
        let side = |text: &str| {
            if sign > 0.0 {
                text.to_string()
            } else {
                text.replace("press = \"left\"", "press = \"right\"")
            }
        };
        let peak = |r: &RunResult| if sign > 0.0 { max_deg(r) } else { -min_deg(r) };
        let latent = peak(&with_fault(&side(AUX_LEFT), 0.0, v, "stuck-open", ""));
        assert!(
            (latent - closed).abs() < 0.05 * closed,
            "{v} latent: {latent} vs {closed}"
        );
        let r = with_fault(&side(&on_open), 0.0, v, "stuck-open", "");
        assert!(
            peak(&r) < 0.5 * open_healthy,
            "{v} stuck-open, open centre: {} vs {open_healthy}",
            peak(&r)
        );
        let closure = if v == "V1" {
            at(&r, 1.0).v1_closure
        } else {
            at(&r, 1.0).v2_closure
        };
        assert_eq!(closure, 0.0, "{v} stays open");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn p3_stuck_open_sees_the_centre_everywhere_and_never_returns() {
    let r = with_fault(LEFT, 0.0, "P3", "stuck-open", "");
    assert!(max_deg(&r) > 50.0, "the turn still works: {}", max_deg(&r));
    assert!(
        at(&r, 3.0).wheel_angle_deg > 50.0,
        "no return: {}",
        at(&r, 3.0).wheel_angle_deg
    );
}

#[test]
fn the_pressure_signal_stuck_holds_its_reading_after_the_engine_stops() {
    use sbs_control::{Controller, ControllerInputs, ControllerOutputs, PressureSignal};
    use std::sync::{Arc, Mutex};
    struct Probe(Arc<Mutex<Vec<Option<PressureSignal>>>>);
    impl Controller for Probe {
        fn tick_s(&self) -> f64 {
            1e-3
        }
        fn step(&mut self, _: f64, i: &ControllerInputs) -> ControllerOutputs {
            self.0.lock().unwrap().push(i.main_pressure);
            ControllerOutputs::default()
        }
    }
    let reading = |stuck: bool| {
        let fault = if stuck {
            "[[fault]]\nt_s = 0.5\nelement = \"main_pressure\"\nkind = \"stuck\"\n"
        } else {
            ""
        };
        let text = format!(
            "name = \"p\"\nduration_s = 1.5\ncontrol = \"fig5-dc\"\nvehicle = \"mf135-was\"\n\
             [[set]]\nt_s = 0.6\nengine = false\n{fault}"
        );
        let s = Scenario::parse(&text, "p.toml").unwrap();
        let p = prepare(&s, None, None).unwrap();
        let hw = sbs_sim::relay::Hardware::of_circuits(&p.main, &p.aux, &p.plant).unwrap();
        let log = Arc::new(Mutex::new(vec![]));
        let mut sys = sbs_sim::system::System::with_controller(
            &s,
            hw,
            Box::new(Probe(log.clone())),
            p.plant.clone(),
            1000.0,
            Steps::default(),
        )
        .unwrap();
        sys.run(|_| {}).unwrap();
        let v = log.lock().unwrap().clone();
        match v.last().copied().flatten() {
            Some(PressureSignal::Transducer { pressure_pa }) => pressure_pa,
            other => panic!("{other:?}"),
        }
    };
    // the engine off drains the pump line; the stuck transducer still reads relief
    assert!(reading(false) < 5e5, "{}", reading(false));
    assert!(reading(true) > 100e5, "{}", reading(true));
}

/// `base` with `control` replaced and one fault entry (with `extra` lines).
fn with_fault_on(base: &str, control: &str, t_s: f64, element: &str, kind: &str, extra: &str) -> RunResult {
    with_fault(
        &base.replace("control = \"fig5-dc\"", &format!("control = \"{control}\"")),
        t_s,
        element,
        kind,
        extra,
    )
}

#[test]
fn a_stuck_start_tongue_steers_the_relays_with_no_lever_and_the_ecu_sees_it() {
    // b1's start tongue 3-4 (number 2) welded closed with the lever at rest: C1 picks
    // up and feeds S-A through L1-T1, and its L2-T2 feeds S-B through b1's stop
    // contact 1-2, still closed: both coils carry ≈ 24 V/18 Ω, the spool stays
    // centred and the wheels do not move (a latch-up, lost steering)
    let r = with_fault(STILL, 0.2, "b1", "stuck-closed", "value = 2");
    let end = r.rows.last().unwrap();
    assert!(end.c1_on && end.sa_a > 1.2 && end.sb_a > 1.2, "{end:?}");
    assert!(max_deg(&r).abs() < 0.5, "{}", max_deg(&r));
    // the ECU reads the same switch: start closed with the stop tongue still closed
    // (a press cannot close 3-4 before opening 1-2), a contradiction it flags
    let r = with_fault_on(STILL, "ecu", 0.2, "b1", "stuck-closed", "value = 2");
    assert!(
        r.rows.last().is_some_and(|x| !x.diag.codes().is_empty()),
        "the ECU raises a code"
    );
    assert!(
        max_deg(&r) < 2.0,
        "the ECU does not steer on a contradiction: {}",
        max_deg(&r)
    );
    // a stuck-open start tongue: the press does nothing on the relays
    let r = with_fault(LEFT, 0.0, "b1", "stuck-open", "value = 2");
    assert!(max_deg(&r) < 0.5, "{}", max_deg(&r));
}

#[test]
fn a_stuck_open_stop_tongue_of_b1_loses_the_return_from_the_left() {
    // Fig 5: the return from the left runs through b1's stop contact 1-2 into S-B;
    // with it open the left turn works and the wheels stay where the release left
    // them
    let r = with_fault(LEFT, 0.0, "b1", "stuck-open", "value = 1");
    assert!(max_deg(&r) > 50.0);
    let end = at(&r, 3.0).wheel_angle_deg;
    assert!(
        (end - at(&r, 1.3).wheel_angle_deg).abs() < 1.0 && end > 45.0,
        "{end}"
    );
    // a tongue the switch does not have is a located error
    let s = Scenario::parse(
        &format!("{STILL}[[fault]]\nt_s = 0.0\nelement = \"b1\"\nkind = \"stuck-open\"\nvalue = 3\n"),
        "t.toml",
    )
    .unwrap();
    let e = prepare(&s, None, None)
        .err()
        .expect("b1 has two tongues")
        .to_string();
    assert!(e.contains("t.toml:") && e.contains("2 tongues"), "{e}");
}

#[test]
fn a_shorted_d1_brings_back_the_sneak_path_of_the_circuit_without_diodes() {
    // d1 shorted: the holding current reaches the start node and S-A during the
    // return, as in fig5-no-diodes; the two runs end alike
    let shorted = with_fault(LEFT, 0.0, "d1", "short", "");
    let no_diodes = run_text(
        &LEFT
            .replace("VEHICLE", "mf135")
            .replace("fig5-dc", "fig5-no-diodes"),
    );
    let healthy = run_text(&LEFT.replace("VEHICLE", "mf135"));
    let (a, b) = (
        at(&shorted, 3.0).wheel_angle_deg,
        at(&no_diodes, 3.0).wheel_angle_deg,
    );
    assert!((a - b).abs() < 1.0, "d1 short {a} vs no diodes {b}");
    assert!(
        (a - at(&healthy, 3.0).wheel_angle_deg).abs() > 5.0,
        "the sneak path matters: {a}"
    );
    // d1 open: b1's start current cannot reach C1's coil, C1 never picks up, and S-A
    // (fed through C1's L1-T1) gets nothing
    let open = with_fault(LEFT, 0.0, "d1", "open", "");
    assert!(max_deg(&open) < 0.5 && open.rows.iter().all(|x| !x.c1_on));
    // and the ECU has no diodes: refused
    let s = Scenario::parse(
        &format!("{STILL}[[fault]]\nt_s = 0.0\nelement = \"d1\"\nkind = \"open\"\n")
            .replace("fig5-dc", "ecu"),
        "t.toml",
    )
    .unwrap();
    assert!(prepare(&s, None, None).is_err());
}

#[test]
fn an_aux_relief_stuck_open_spills_the_aux_pump_flow_and_loses_the_aux_turn() {
    // The stuck opening passes the relief's rated 6 L/min at its 10 bar override,
    // ≈ 12 L/min at the ≈ 30 bar the turn needs: more than the aux pump gives, so the
    // line never reaches the load pressure
    let healthy = max_deg(&run_text(AUX_LEFT));
    let r = with_fault(AUX_LEFT, 0.0, "aux_relief", "stuck-open", "");
    assert!(max_deg(&r) < 0.1 * healthy, "{} of {healthy}", max_deg(&r));
    assert!(r.rows.iter().all(|x| x.aux_pressure_bar < 30.0));
}
