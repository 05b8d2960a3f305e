//! The software ECU (`control = "ecu"`, crates/sbs-ecu) on the paper's tractor, through
//! the whole co-simulation: the same machine the relay circuits drive (Fig 5's switch
//! box b1/b2, P1/P2/P3, S-A/S-B; Fig 8's auxiliary coils, M, V1/V2). The relay
//! circuits' own figures on the same scenarios are the yardstick.

use std::cell::RefCell;
use std::rc::Rc;

use sbs_control::{Coil, Controller, ControllerInputs, ControllerOutputs};
use sbs_ecu::{Ecu, EcuParams};
use sbs_hydraulics::params::PlantParams;
use sbs_sim::relay::Hardware;
use sbs_sim::runner::{prepare, RunResult};
use sbs_sim::system::{Steps, System};
use sbs_sim::trace::TraceRow;
use sbs_sim::Scenario;

fn run_scenario(s: &Scenario, control: &str) -> RunResult {
    prepare(s, None, Some(control))
        .unwrap()
        .run(Steps::default(), |_| {})
        .unwrap()
}

fn run(name: &str, control: &str) -> RunResult {
    run_scenario(&Scenario::load(name).unwrap(), control)
}

fn parse(text: &str) -> Scenario {
    Scenario::parse(text, "t.toml").unwrap()
}

/// The ECU wrapped to record every tick's outputs.
struct Recorder {
    ecu: Ecu,
    log: Rc<RefCell<Vec<ControllerOutputs>>>,
}

impl Controller for Recorder {
    fn tick_s(&self) -> f64 {
        self.ecu.tick_s()
    }
    fn step(&mut self, now_s: f64, inputs: &ControllerInputs) -> ControllerOutputs {
        let out = self.ecu.step(now_s, inputs);
        self.log.borrow_mut().push(out);
        out
    }
}

/// The ECU's run of `s` on the default tractor with every tick's outputs.
fn recorded(s: &Scenario) -> (Vec<TraceRow>, Vec<ControllerOutputs>) {
    let p = PlantParams::default();
    let load = |n: &str| sbs_circuit::builtin::load(n).unwrap().unwrap();
    let hw = Hardware::of_circuits(&load("fig5-dc"), &load("fig8-auxiliary"), &p).unwrap();
    let log = Rc::new(RefCell::new(vec![]));
    let ecu = Recorder {
        ecu: Ecu::new(EcuParams::default()),
        log: log.clone(),
    };
    let mut sys = System::with_controller(s, hw, Box::new(ecu), p, 1000.0, Steps::default()).unwrap();
    let rows = sys.run(|_| {}).unwrap();
    let outs = log.borrow().clone();
    (rows, outs)
}

/// No tick drives S-A and S-B (or the auxiliary pair) at once, with any non-zero
/// level (the reverse fast-decay drive counts), and no coil pair ever carries more
/// than the 0.2 A release current in both windings at once.
fn assert_never_both(rows: &[TraceRow], outs: &[ControllerOutputs], what: &str) {
    for (k, o) in outs.iter().enumerate() {
        let on = |c: Coil| o.coil(c).level() != 0.0;
        assert!(!(on(Coil::Sa) && on(Coil::Sb)), "{what}: S-A and S-B at tick {k}");
        assert!(
            !(on(Coil::AuxSa) && on(Coil::AuxSb)),
            "{what}: aux pair at tick {k}"
        );
    }
    for r in rows {
        assert!(
            !(r.sa_a > 0.2 && r.sb_a > 0.2),
            "{what}: both currents at {} s",
            r.t_s
        );
    }
}

const OPPOSITE_PRESS: &str = r#"
name = "opposite-press"
description = "Left to the limit, release; during the return the right button is pressed and released."
duration_s = 6.0
control = "fig5-dc"
vehicle = "mf135"
[[lever]]
t_s = 0.5
position = "left"
[[lever]]
t_s = 2.0
position = "neutral"
[[lever]]
t_s = 2.3
position = "right"
[[lever]]
t_s = 2.6
position = "neutral"
"#;

#[test]
fn turn_and_return_and_its_mirror_centre_better_than_the_relays_and_never_drive_both_coils() {
    for name in ["turn-and-return", "right-turn-and-return"] {
        let relay = run(name, "fig5-dc");
        let ecu = run(name, "ecu");
        let (r, e) = (
            relay.summary.centring_error_deg.unwrap(),
            ecu.summary.centring_error_deg.unwrap(),
        );
        // the relays' figure is pinned by the golden test; the ECU's fast decay cuts the
        // coil's tail
        // with the on/off solenoids' hysteresis and the hold phase's short release the
        // ECU centres at 0.23° on the paper's sensors (0.38° with the full drive)
        assert!(
            e.abs() < 0.4 && e.abs() < r.abs() - 0.1,
            "{name}: ecu {e}, relay {r}"
        );
        assert_eq!(e.signum(), r.signum(), "the same side: an overshoot past centre");
        // the limit overshoot and the response improve too (no contactor to pick up)
        let (ro, eo) = (
            relay.limit_overshoot_deg.unwrap(),
            ecu.limit_overshoot_deg.unwrap(),
        );
        assert!(eo < ro - 0.2, "{name}: limit overshoot ecu {eo}, relay {ro}");
        let (rr, er) = (
            relay.summary.response_delay_s.unwrap(),
            ecu.summary.response_delay_s.unwrap(),
        );
        assert!(er < rr && er <= 0.060, "{name}: response ecu {er}, relay {rr}");
        assert!(
            ecu.summary.diagnostics.is_empty(),
            "{:?}",
            ecu.summary.diagnostics
        );
        assert!(ecu.rows.iter().all(|row| !row.warning_on && row.diag.is_empty()));
        let (rows, outs) = recorded(&Scenario::load(name).unwrap());
        assert_never_both(&rows, &outs, name);
    }
}

#[test]
fn a_supply_dropout_during_the_return_is_ridden_through_and_the_wheels_centre() {
    let relay = run("supply-interruption", "fig5-dc");
    assert!(
        relay.summary.final_wheel_angle_deg > 30.0,
        "the relays forget: {}",
        relay.summary.final_wheel_angle_deg
    );
    let ecu = run("supply-interruption", "ecu");
    let fin = ecu.summary.final_wheel_angle_deg;
    assert!(fin.abs() < 0.5, "{fin}");
    assert_eq!(ecu.summary.diagnostics, ["E91"]);
    // latched 10 ms into the dropout at 1.8 s, and shown from then on
    let first = ecu.rows.iter().find(|r| !r.diag.is_empty()).unwrap();
    assert!((first.t_s - 1.811).abs() < 1.5e-3, "{}", first.t_s);
    assert!(ecu.rows.last().unwrap().warning_on);
    let (rows, outs) = recorded(&Scenario::load("supply-interruption").unwrap());
    assert_never_both(&rows, &outs, "supply-interruption");
}

#[test]
fn an_opposite_press_during_the_return_wins_and_never_strands_the_wheels() {
    let s = parse(OPPOSITE_PRESS);
    let relay = run_scenario(&s, "fig5-dc");
    let ecu = run_scenario(&s, "ecu");
    // the relay circuit latches both contactors: both coils pull, the wheels stay
    let last = relay.rows.last().unwrap();
    assert!(last.wheel_angle_deg > 5.0, "relay: {}", last.wheel_angle_deg);
    let fin = ecu.summary.final_wheel_angle_deg;
    assert!(fin.abs() < 0.5, "ecu: {fin}");
    assert!(ecu.summary.diagnostics.is_empty());
    let (rows, outs) = recorded(&s);
    assert_never_both(&rows, &outs, "opposite press");
    // pressing right through centre: the release returns from the right
    let through = OPPOSITE_PRESS.replace("t_s = 2.6", "t_s = 3.6");
    let s = parse(&through);
    let ecu = run_scenario(&s, "ecu");
    assert!(
        ecu.summary.min_wheel_angle_deg < -20.0,
        "{}",
        ecu.summary.min_wheel_angle_deg
    );
    assert!(
        ecu.summary.final_wheel_angle_deg.abs() < 0.5,
        "{}",
        ecu.summary.final_wheel_angle_deg
    );
    let (rows, outs) = recorded(&s);
    assert_never_both(&rows, &outs, "opposite press through centre");
}

#[test]
fn a_blind_p3_ends_in_the_documented_safe_state_not_at_the_opposite_limit() {
    // blind from power-up: the side of centre is unknown (E85) until P1 sees the
    // ring; the return from the limit then stops on its budget (E81)
    let relay = run("fault-p3-stuck-closed", "fig5-dc");
    assert!(relay.summary.final_wheel_angle_deg < -60.0);
    let ecu = run("fault-p3-stuck-closed", "ecu");
    let fin = ecu.summary.final_wheel_angle_deg;
    // budget 1.1 × 1.0 s + 50 ms from the limit at 61 °/s: ≈ 0.15 s past centre
    assert!(fin < 0.0 && fin > -12.0, "{fin}");
    assert_eq!(ecu.summary.diagnostics, ["E85", "E81"]);
    let last = ecu.rows.last().unwrap();
    assert!(last.warning_on);
    let (rows, outs) = recorded(&Scenario::load("fault-p3-stuck-closed").unwrap());
    assert_never_both(&rows, &outs, "fault-p3-stuck-closed");

    // blind once the turn has left P3: the ECU knows the side, and the return's
    // dead-reckoned budget (1.1 × the 0.65 s driven away + 50 ms) stops it
    let mid = r#"
name = "p3-blind-mid-turn"
duration_s = 4.0
control = "fig5-dc"
vehicle = "mf135"
[[fault]]
t_s = 0.8
element = "P3"
kind = "stuck-closed"
[[lever]]
t_s = 0.5
position = "left"
[[lever]]
t_s = 1.2
position = "neutral"
"#;
    let ecu = run_scenario(&parse(mid), "ecu");
    let s = &ecu.summary;
    assert!(s.max_wheel_angle_deg > 35.0, "{}", s.max_wheel_angle_deg);
    assert!(
        s.final_wheel_angle_deg < 0.0 && s.final_wheel_angle_deg > -0.1 * s.max_wheel_angle_deg - 5.0,
        "{}",
        s.final_wheel_angle_deg
    );
    // the main circuit drove the whole return with no sensor seeing the ring move: to
    // the photo sensors a blind P3 looks like no motion, so the main circuit is given
    // up too (E88, the same tick): the wheels stop where E81 alone stopped them
    assert_eq!(s.diagnostics, ["E88", "E81"]);
    let relay = run_scenario(&parse(mid), "fig5-dc");
    assert!(
        relay.summary.final_wheel_angle_deg < -60.0,
        "relay to the opposite limit"
    );
}

/// How long chamber B stands near vacuum (below −0.9 bar gauge) after `t0_s`: from the
/// first such row to the last, s.
fn vacuum_in_b_after(rows: &[TraceRow], t0_s: f64) -> f64 {
    let t: Vec<f64> = rows
        .iter()
        .filter(|r| r.t_s > t0_s && r.chamber_b_bar < -0.9)
        .map(|r| r.t_s)
        .collect();
    t.last().zip(t.first()).map_or(0.0, |(b, a)| b - a)
}

#[test]
fn a_blind_p1_runs_the_turn_to_the_end_stop_under_the_ecu_too_unless_a_was_stops_it() {
    // P1 stuck closed from power-up: nothing sees the ring at the limit. The relays feed
    // S-A until the release; the ECU without a WAS has P1 as its only limit, so its turn
    // runs past where a healthy P1 stops it (62.3° under the ECU, 63.3° under the
    // relays) to the cylinder's end stop (140 mm half stroke) the same way, and no code
    // is latched
    let relay = run("p1-blind-to-the-stop", "fig5-dc");
    let ecu = run("p1-blind-to-the-stop", "ecu");
    for (what, r) in [("relays", &relay), ("ECU", &ecu)] {
        let s = &r.summary;
        assert!(s.max_wheel_angle_deg > 64.0, "{what}: {}", s.max_wheel_angle_deg);
        let rod = r
            .rows
            .iter()
            .map(|x| x.cylinder_position_mm)
            .fold(f64::MIN, f64::max);
        assert!(rod >= 140.0, "{what}: the rod at {rod} mm");
        // released at 3 s at 5.4 km/h: the aligning torque overruns the oil and chamber
        // B stands at vacuum before the cavity closes; P3 still ends the return
        let vacuum = vacuum_in_b_after(&r.rows, 3.0);
        assert!(vacuum > 0.1, "{what}: chamber B at vacuum for {vacuum} s");
        assert!(
            s.final_wheel_angle_deg.abs() < 1.0,
            "{what}: {}",
            s.final_wheel_angle_deg
        );
    }
    assert!(
        ecu.summary.diagnostics.is_empty(),
        "{:?}",
        ecu.summary.diagnostics
    );
    assert!(!ecu.rows.last().unwrap().warning_on, "no lamp");
    let (rows, outs) = recorded(&Scenario::load("p1-blind-to-the-stop").unwrap());
    assert_never_both(&rows, &outs, "p1-blind-to-the-stop");
    // with a WAS the ECU stops the turn at 60° on its own (within the 0.2° of its
    // healthy limits), still with no code; the return from there cavitates too
    let was = run_on("p1-blind-to-the-stop", "mf135-was");
    let s = &was.summary;
    assert!(
        (s.max_wheel_angle_deg - 60.0).abs() <= 0.2,
        "{}",
        s.max_wheel_angle_deg
    );
    assert!(s.diagnostics.is_empty(), "{:?}", s.diagnostics);
    assert!(vacuum_in_b_after(&was.rows, 3.0) > 0.05);
    assert!(
        s.centring_error_deg.unwrap().abs() <= 0.15,
        "{:?}",
        s.centring_error_deg
    );
}

#[test]
fn an_engine_stall_mid_turn_fails_over_to_the_auxiliary_circuit_within_100_ms() {
    let s = parse(
        r#"
name = "stall-mid-turn"
duration_s = 5.0
control = "fig5-dc"
vehicle = "mf135"
[[lever]]
t_s = 0.3
position = "left"
[[set]]
t_s = 0.6
engine = false
[[lever]]
t_s = 1.2
position = "neutral"
"#,
    );
    let ecu = run_scenario(&s, "ecu");
    let rows = &ecu.rows;
    // the auxiliary left coil pulls (current over the plant's 0.88 A full-travel
    // point) and the motor runs within 100 ms of the stall
    let aux = rows.iter().find(|r| r.aux_sa_a > 0.88).unwrap();
    assert!(aux.t_s > 0.6 && aux.t_s - 0.6 < 0.1, "aux at {}", aux.t_s);
    let motor = rows.iter().find(|r| r.aux_motor_on).unwrap();
    assert!(motor.t_s - 0.6 < 0.1, "motor at {}", motor.t_s);
    assert!(rows
        .iter()
        .filter(|r| r.t_s > 0.62 && r.t_s < 1.2)
        .all(|r| r.warning_on));
    // the shut-off valves close the main lines while the auxiliary circuit steers
    let at = |t: f64| rows.iter().find(|r| r.t_s >= t).unwrap();
    assert!(
        at(1.0).v1_closure > 0.9 && at(1.0).v2_closure > 0.9,
        "{} {}",
        at(1.0).v1_closure,
        at(1.0).v2_closure
    );
    // the wheels keep turning left on the auxiliary pump, then return through it
    assert!(at(1.19).wheel_angle_deg > at(0.7).wheel_angle_deg + 5.0);
    // inside P3's ±0.93° window (±2.5 mm at r_K = 0.155 m): the slower auxiliary
    // circuit (0.58× the main speed) stops short of centre instead of past it
    let fin = ecu.summary.final_wheel_angle_deg;
    assert!(fin > 0.0 && fin < 0.93, "{fin}");
    assert_eq!(ecu.summary.diagnostics, ["E93"]);
    // the relays: the lever does nothing once the pump has stopped
    let relay = run_scenario(&s, "fig5-dc");
    assert!(relay.rows.iter().all(|r| r.aux_sa_a == 0.0));
}

#[test]
fn relay_faults_are_refused_for_the_ecu_with_a_located_error() {
    let s = Scenario::load("fault-c1-welded").unwrap();
    let e = prepare(&s, None, Some("ecu"))
        .err()
        .expect("no contactor on the ECU")
        .to_string();
    assert!(
        e.starts_with("<built-in scenario fault-c1-welded>:18:") && e.contains("`C1`"),
        "{e}"
    );
}

/// Property: over a few hundred seeded random lever and supply sequences, the ECU on
/// the tractor never drives S-A and S-B together (nor the auxiliary pair).
#[test]
fn never_both_main_coils_over_random_lever_and_supply_sequences() {
    let mut rng = sbs_testkit::Xorshift::new(0xec0_5eed);
    let positions = ["left", "right", "neutral", "left-hold", "right-hold"];
    for case in 0..300 {
        let mut text =
            String::from("name = \"p\"\nduration_s = 1.5\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n");
        let mut t = 0.0;
        for _ in 0..6 {
            t += 0.05 + 0.05 * rng.below(5) as f64;
            let p = positions[rng.below(positions.len())];
            text.push_str(&format!("[[lever]]\nt_s = {t:.3}\nposition = \"{p}\"\n"));
        }
        let mut t = 0.0;
        for _ in 0..rng.below(4) {
            t += 0.1 + 0.1 * rng.below(5) as f64;
            let on = rng.below(2) == 0;
            text.push_str(&format!("[[set]]\nt_s = {t:.3}\nsupply = {on}\n"));
        }
        let s = parse(&text);
        let (rows, outs) = recorded(&s);
        assert_never_both(&rows, &outs, &format!("case {case}:\n{text}"));
    }
}

fn run_on(name: &str, vehicle: &str) -> RunResult {
    prepare(&Scenario::load(name).unwrap(), Some(vehicle), Some("ecu"))
        .unwrap()
        .run(Steps::default(), |_| {})
        .unwrap()
}

/// The response (lever command → 0.5° of wheel motion) split into its three shares:
/// the plunger's travel to the start tongue, the ECU's (from the start tongue closing to
/// the armature's pick-up: one tick plus the coil current's rise) and the valve's and
/// cylinder's (pick-up to 0.5°). Returns (plunger, ecu, hydraulics) in s.
fn response_split(rows: &[TraceRow], command_s: f64, side: f64) -> (f64, f64, f64) {
    // fig5-dc's start tongues close at 6 mm of plunger travel (circuits/fig5-dc.toml)
    let start = rows
        .iter()
        .find(|r| r.lever_travel_mm * side >= 6.0 - 1e-9)
        .unwrap()
        .t_s;
    let pickup_a = PlantParams::default()
        .hydraulics
        .main_valve
        .solenoid
        .pickup_current_a;
    let coil = |r: &TraceRow| if side > 0.0 { r.sa_a } else { r.sb_a };
    let picked = rows.iter().find(|r| coil(r) >= pickup_a).unwrap().t_s;
    let moved = rows.iter().find(|r| r.wheel_angle_deg.abs() >= 0.5).unwrap().t_s;
    (start - command_s, picked - start, moved - picked)
}

/// Issue 10's targets on the tractor with a wheel-angle sensor (`mf135-was`: 100 Hz,
/// 12 bit, 0.1° noise): centring within 0.3°, the limit within 0.5° of 60°, hold drift
/// under 0.2° in 5 s, response (lever command → 0.5°) within 50 ms. Of the response,
/// the plunger needs 30 ms to close the start tongue (6 mm at 0.2 mm/ms) and the valve
/// and cylinder 18 ms from the armature's pick-up to 0.5°, which leaves the ECU 2 ms:
/// the pre-excitation (0.5 A) and the 2× boost rail's peak (48 V) take the coil to the
/// pick-up in τ·ln(2.17/1.79) = 1.9 ms, against 6.0 ms at 24 V and 10.7 ms from rest.
#[test]
fn was_centring_on_the_tractor_meets_issue_10s_targets() {
    for (name, side) in [("turn-and-return", 1.0), ("right-turn-and-return", -1.0)] {
        let was = run_on(name, "mf135-was");
        let photo = run_on(name, "mf135");
        let s = &was.summary;
        let e = s.centring_error_deg.unwrap();
        // the paper's sensors alone: 0.23° with the hold phase's short release (0.38°
        // with the full drive); the WAS does better still
        let p = photo.summary.centring_error_deg.unwrap();
        assert!(e.abs() <= 0.15 && p.abs() <= 0.3, "{name}: WAS {e}, photo {p}");
        // the limit: the wheels' furthest angle within 0.5° of 60° either way (short
        // of P1's edge the summary has no overshoot to report)
        let reach = if side > 0.0 {
            s.max_wheel_angle_deg
        } else {
            -s.min_wheel_angle_deg
        };
        assert!((reach - 60.0).abs() <= 0.5, "{name}: limit at {reach}");
        let photo_reach = photo.limit_overshoot_deg.unwrap();
        assert!(photo_reach > 2.0, "{name}: photo overshoot {photo_reach}");
        // response, lever at 0.5 s: plunger 30 ms (6 mm at 0.2 mm/ms), the ECU's share
        // with pre-excitation and boost ≤ 3 ms (the 1.9 ms rise and up to a tick to
        // see the tongue), the valve's and cylinder's ≤ 20 ms; the whole within 50 ms
        // (the trace's 1 ms rows: the first row at 0.5° is at most 50 ms after the
        // command, so the crossing is too)
        let (plunger, ecu, hydraulics) = response_split(&was.rows, 0.5, side);
        assert!((plunger - 0.030).abs() <= 1.5e-3, "{name}: plunger {plunger}");
        assert!(ecu <= 0.003, "{name}: ECU's share {ecu}");
        assert!(hydraulics <= 0.020, "{name}: valve and cylinder {hydraulics}");
        let response = s.response_delay_s.unwrap();
        assert!(response <= 0.050 + 1e-9, "{name}: response {response}");
        assert!(s.diagnostics.is_empty(), "{:?}", s.diagnostics);
        assert!(was.rows.iter().all(|r| !r.warning_on));
    }
    // hold: left-hold for 5 s holds within 0.2°, and the release centres
    let hold = run_on("hold", "mf135-was");
    let at = |t: f64| hold.rows.iter().find(|r| r.t_s >= t).unwrap().wheel_angle_deg;
    let drift = at(5.9) - at(1.3);
    assert!(drift.abs() <= 0.2 && at(1.3) > 20.0, "drift {drift}");
    let e = hold.summary.centring_error_deg.unwrap();
    assert!(e.abs() <= 0.3, "hold's return: {e}");
}

/// A vehicle file `tractor.toml` in a fresh directory: `mf135-was` with `ecu` appended
/// as its `[ecu]` section.
fn was_vehicle_with_ecu(dir: &str, ecu: &str) -> String {
    let d = std::env::temp_dir().join(format!("sbs-ecu-{dir}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let path = d.join("tractor.toml");
    let base = sbs_config::BUILTIN_VEHICLES[1].1;
    std::fs::write(
        &path,
        format!(
            "{base}
[ecu]
{ecu}
"
        ),
    )
    .unwrap();
    path.to_str().unwrap().to_string()
}

/// The vehicle file's `[ecu]` keys reach the controller: a board without the default
/// 2× boost rail (`peak_duty = 1`) lengthens the ECU's share of the response (the coil
/// from 0.5 A to the 0.875 A pick-up at 48 V: τ·ln(2.17/1.79) = 1.9 ms; at 24 V
/// τ·ln(0.83/0.46) = 6.0 ms), and no hold phase (`hold_current_a = 0`) keeps the coil
/// at the full 1.33 A instead of 0.625 A.
#[test]
fn the_vehicle_files_ecu_section_changes_the_coil_drive() {
    let s = Scenario::load("turn-and-return").unwrap();
    let run_with = |vehicle: &str| {
        prepare(&s, Some(vehicle), Some("ecu"))
            .unwrap()
            .run(Steps::default(), |_| {})
            .unwrap()
    };
    let boosted = run_with("mf135-was");
    let base = run_with(&was_vehicle_with_ecu("no-boost", "peak_duty = 1.0"));
    let (_, ecu0, _) = response_split(&base.rows, 0.5, 1.0);
    let (_, ecu2, _) = response_split(&boosted.rows, 0.5, 1.0);
    assert!(ecu2 <= 0.0035 && ecu2 < ecu0 - 0.002, "boost {ecu2}, 24 V {ecu0}");
    let (r0, r2) = (
        base.summary.response_delay_s.unwrap(),
        boosted.summary.response_delay_s.unwrap(),
    );
    assert!(r2 < r0, "response boosted {r2}, 24 V {r0}");
    // the boost ends at the 1.0 A peak current: never over the coil's rated 1.25 A
    let peak = |r: &RunResult| r.rows.iter().map(|r| r.sa_a).fold(0.0, f64::max);
    assert!(peak(&boosted) < 1.25, "{}", peak(&boosted));
    // holding at 0.625 A: mid-turn the S-A current is the hold's, V/R without it
    let full = run_with(&was_vehicle_with_ecu("nohold", "hold_current_a = 0"));
    let at = |r: &RunResult, t: f64| r.rows.iter().find(|x| x.t_s >= t).unwrap().sa_a;
    assert!((at(&boosted, 1.0) - 0.625).abs() < 0.02, "{}", at(&boosted, 1.0));
    assert!((at(&full, 1.0) - 24.0 / 18.0).abs() < 0.02, "{}", at(&full, 1.0));
}

/// The ECU behind a shared handle, so a test can read its guidance counters after the
/// run.
struct Shared(Rc<RefCell<Ecu>>);

impl Controller for Shared {
    fn tick_s(&self) -> f64 {
        self.0.borrow().tick_s()
    }
    fn step(&mut self, now_s: f64, inputs: &ControllerInputs) -> ControllerOutputs {
        self.0.borrow_mut().step(now_s, inputs)
    }
}

/// Run `text` with the ECU on `vehicle`; the trace and the ECU after the run.
fn run_guided(text: &str, vehicle: &str) -> (Vec<TraceRow>, Ecu) {
    let s = parse(text);
    let prep = prepare(&s, Some(vehicle), Some("ecu")).unwrap();
    let hw = Hardware::of_circuits(&prep.main, &prep.aux, &prep.plant).unwrap();
    let ecu = Rc::new(RefCell::new(Ecu::new(EcuParams::default())));
    let mut sys = System::with_controller(
        &prep.scenario,
        hw,
        Box::new(Shared(ecu.clone())),
        prep.plant.clone(),
        1000.0,
        Steps::default(),
    )
    .unwrap();
    let rows = sys.run(|_| {}).unwrap();
    let ecu = ecu.borrow().clone();
    (rows, ecu)
}

const GUIDED: &str = r#"
name = "guided-step"
duration_s = 3.0
control = "ecu"
vehicle = "mf135-was"
[[guidance]]
t_s = 0.3
target_deg = 0.0
[[guidance]]
t_s = 0.5
target_deg = 20.0
[[guidance]]
t_s = 2.0
stream = "stop"
"#;

#[test]
fn guidance_on_the_tractor_follows_a_20_degree_step_and_ends_when_the_stream_stops() {
    let (rows, ecu) = run_guided(GUIDED, "mf135-was");
    let at = |t: f64| rows.iter().find(|r| r.t_s >= t).unwrap();
    let max = rows.iter().map(|r| r.wheel_angle_deg).fold(f64::MIN, f64::max);
    assert!(max <= 21.0, "overshoot {}", max - 20.0);
    assert!(
        (at(1.9).wheel_angle_deg - 20.0).abs() < 0.5,
        "{}",
        at(1.9).wheel_angle_deg
    );
    // messages every 20 ms from 0.30 s to 1.98 s: 85, all accepted
    let st = ecu.guidance_stats();
    assert_eq!((st.accepted, st.bad_mac, st.replayed, st.stale), (85, 0, 0, 0));
    // the last message came at 1.98 s: guidance ends within 200 ms + one tick, the
    // lamp comes on, the wheels hold
    let ended = ecu.latched_at_s(sbs_ecu::DiagCode::GuidanceLost).unwrap();
    assert!(
        ended > 2.18 - 1e-9 && ended <= 1.98 + 0.2 + 0.001 + 1e-9,
        "{ended}"
    );
    let first = rows.iter().find(|r| r.diag.contains(95)).unwrap();
    assert!((first.t_s - ended).abs() < 1.5e-3);
    assert!(at(2.3).warning_on && !at(2.1).warning_on);
    assert!((rows.last().unwrap().wheel_angle_deg - at(1.9).wheel_angle_deg).abs() < 0.2);
    // without a WAS the ECU refuses guidance: nothing moves
    let (rows, ecu) = run_guided(GUIDED, "mf135");
    assert!(rows.iter().all(|r| r.wheel_angle_deg.abs() < 1e-9));
    assert_eq!(ecu.latched_at_s(sbs_ecu::DiagCode::GuidanceLost), Some(0.3));
}

#[test]
fn corrupt_and_replayed_guidance_messages_are_ignored_and_counted_on_the_tractor() {
    for (stream, bad) in [("corrupt", (0, 90, 0)), ("replay", (0, 0, 90))] {
        let text = GUIDED.replace(
            "t_s = 2.0\nstream = \"stop\"",
            &format!("t_s = 1.2\ntarget_deg = -20.0\nstream = \"{stream}\""),
        );
        let (rows, ecu) = run_guided(&text, "mf135-was");
        let st = ecu.guidance_stats();
        // 0.30 … 1.18 s authentic (45), then 1.20 … 2.98 s bad (90)
        assert_eq!(st.accepted, 45, "{stream}");
        assert_eq!((st.stale, st.bad_mac, st.replayed), bad, "{stream}");
        // the −20° of the bad messages is never followed; guidance ends 0.2 s after
        // the last authentic message
        let min = rows.iter().map(|r| r.wheel_angle_deg).fold(f64::MAX, f64::min);
        assert!(min > -0.5, "{stream}: {min}");
        let ended = ecu.latched_at_s(sbs_ecu::DiagCode::GuidanceLost).unwrap();
        assert!((ended - (1.18 + 0.201)).abs() < 1e-6, "{stream}: {ended}");
        assert!(rows.iter().any(|r| r.diag.contains(96)));
    }
}

#[test]
fn guidance_with_the_relay_circuits_is_refused_with_a_located_error() {
    let s = parse(&GUIDED.replace("control = \"ecu\"", "control = \"fig5-dc\""));
    let e = prepare(&s, None, None)
        .err()
        .expect("relays take no guidance")
        .to_string();
    assert!(e.starts_with("t.toml:4:") && e.contains("[[guidance]]"), "{e}");
}

/// Run `text` with the ECU on `mf135-was`.
fn run_was(text: &str) -> RunResult {
    prepare(&parse(text), Some("mf135-was"), Some("ecu"))
        .unwrap()
        .run(Steps::default(), |_| {})
        .unwrap()
}

/// The plant's typed fault `main_valve stuck-left` with the lever at rest: the ECU sees
/// the WAS move with no coil driven (E87) within 0.1 s, closes V1/V2 and gives up the
/// main circuit; the lever then steers right through the auxiliary circuit.
#[test]
fn unintended_steering_from_a_jammed_spool_closes_the_shut_off_valves_on_the_tractor() {
    let r = run_was(
        r#"
name = "spool-jams-left"
duration_s = 3.0
control = "ecu"
vehicle = "mf135-was"
[[fault]]
t_s = 0.5
element = "main_valve"
kind = "stuck-left"
[[lever]]
t_s = 1.5
position = "right"
[[lever]]
t_s = 2.0
position = "neutral"
"#,
    );
    assert_eq!(r.summary.diagnostics, ["E87"]);
    let first = r.rows.iter().find(|x| x.diag.contains(87)).unwrap();
    assert!(first.t_s > 0.5 && first.t_s - 0.5 < 0.1, "E87 at {}", first.t_s);
    let at = |t: f64| r.rows.iter().find(|x| x.t_s >= t).unwrap();
    // the shut-off valves close (τ = 30 ms) and the wheels stop a few degrees out
    assert!(at(first.t_s + 0.15).v1_closure > 0.9 && at(first.t_s + 0.15).v2_closure > 0.9);
    let stopped = at(first.t_s + 0.2).wheel_angle_deg;
    assert!(stopped > 1.0 && stopped < 8.0, "{stopped}");
    assert!(
        (at(1.49).wheel_angle_deg - stopped).abs() < 0.3,
        "{}",
        at(1.49).wheel_angle_deg
    );
    assert!(at(1.0).warning_on);
    // the lever then steers right through the auxiliary circuit
    assert!(
        at(2.0).wheel_angle_deg < stopped - 5.0,
        "{}",
        at(2.0).wheel_angle_deg
    );
    assert!(at(1.8).aux_sb_a > 0.5 && at(1.8).aux_motor_on);
}

/// The plant's typed fault `main_valve stuck-centre`: the lever's turn pulls S-A with no
/// motion; the ECU latches E88 within 0.15 s of the pull and the auxiliary circuit
/// steers the turn on.
#[test]
fn a_spool_stuck_at_centre_is_found_and_the_auxiliary_circuit_steers_on_the_tractor() {
    let r = run_was(
        r#"
name = "spool-jams-centre"
duration_s = 3.0
control = "ecu"
vehicle = "mf135-was"
[[fault]]
t_s = 0.1
element = "main_valve"
kind = "stuck-centre"
[[lever]]
t_s = 0.5
position = "left"
[[lever]]
t_s = 1.5
position = "neutral"
"#,
    );
    assert_eq!(r.summary.diagnostics, ["E88"]);
    let first = r.rows.iter().find(|x| x.diag.contains(88)).unwrap();
    // the start tongue at 0.53 s, S-A pulls ≈ 5 ms later, then 0.15 s without motion
    assert!(first.t_s > 0.68 && first.t_s < 0.70, "E88 at {}", first.t_s);
    let at = |t: f64| r.rows.iter().find(|x| x.t_s >= t).unwrap();
    assert!(
        at(0.68).wheel_angle_deg.abs() < 0.1,
        "{}",
        at(0.68).wheel_angle_deg
    );
    assert!(at(1.0).aux_sa_a > 0.5 && at(1.0).warning_on);
    // the auxiliary pump (≈ 35 °/s at full speed) runs up from the failover on
    assert!(at(1.5).wheel_angle_deg > 10.0, "{}", at(1.5).wheel_angle_deg);
    // and the release returns through the auxiliary circuit
    assert!(
        r.summary.final_wheel_angle_deg.abs() < 1.0,
        "{}",
        r.summary.final_wheel_angle_deg
    );
}

/// The main-circuit oil and spool faults of issue 11's campaign, each as the plant's
/// typed fault (`element`, `kind`).
const MAIN_CIRCUIT_FAULTS: [(&str, &str); 5] = [
    ("pump", "lost"),
    ("hose_p", "burst"),
    ("flow_control", "stuck-closed"),
    ("relief", "stuck-open"),
    ("main_valve", "stuck-centre"),
];

/// `mf135` (no WAS, no pressure signal), the ECU, one main-circuit fault at `fault_s`
/// and the lever's `(t_s, position)` events.
fn run_main_fault(
    element: &str,
    kind: &str,
    fault_s: f64,
    duration_s: f64,
    lever: &[(f64, &str)],
) -> RunResult {
    let mut text = format!(
        "name = \"main-fault\"\nduration_s = {duration_s}\ncontrol = \"ecu\"\nvehicle = \"mf135\"\n\
         [[fault]]\nt_s = {fault_s}\nelement = \"{element}\"\nkind = \"{kind}\"\n"
    );
    for (t, pos) in lever {
        text.push_str(&format!("[[lever]]\nt_s = {t}\nposition = \"{pos}\"\n"));
    }
    run_scenario(&parse(&text), "ecu")
}

/// Issue 11's hazardous ECU rows on the paper's tractor: with no WAS and no pressure
/// signal a main-circuit oil or spool fault left the ECU driving S-A with nothing
/// moving, and the wheels stranded. The ECU now reads "commanded, no motion" from P3:
/// S-A pulled for 0.15 s with the ring still in P3's window (it leaves in 18 ms at
/// full rod speed) is E88, and the auxiliary circuit takes the turn and the return.
#[test]
fn a_main_circuit_fault_before_a_turn_fails_over_on_no_motion_and_the_aux_circuit_returns_to_centre() {
    for (element, kind) in MAIN_CIRCUIT_FAULTS {
        let what = format!("{element}:{kind}");
        let r = run_main_fault(element, kind, 0.1, 5.0, &[(0.5, "left"), (1.5, "neutral")]);
        let at = |t: f64| r.rows.iter().find(|x| x.t_s >= t).unwrap();
        // the start tongue closes at 0.53 s (6 mm at 0.2 mm/ms), S-A pulls ≈ 5 ms later,
        // then 0.15 s of pull with P3 still seeing the ring
        let first = r.rows.iter().find(|x| x.diag.contains(88)).expect(&what);
        assert!(
            first.t_s > 0.68 && first.t_s < 0.70,
            "{what}: E88 at {}",
            first.t_s
        );
        assert!(at(0.68).wheel_angle_deg.abs() < 1.0, "{what}: moved before E88");
        // the auxiliary valve pulls and its motor runs within 20 ms of the failover
        let aux = at(first.t_s + 0.02);
        assert!(
            aux.aux_sa_a > 0.5 && aux.aux_motor_on,
            "{what}: aux at {}",
            aux.t_s
        );
        // the lever steers through the aux circuit (≈ 26 °/s against the main's 60 °/s)
        assert!(
            at(1.5).wheel_angle_deg > 10.0,
            "{what}: {}",
            at(1.5).wheel_angle_deg
        );
        // the release returns through the aux circuit to centre
        let fin = r.summary.final_wheel_angle_deg;
        assert!(fin.abs() < 2.0, "{what}: final {fin}");
        assert!(
            r.summary.diagnostics.iter().any(|c| c == "E88"),
            "{what}: {:?}",
            r.summary.diagnostics
        );
        let last = r.rows.last().unwrap();
        assert!(last.warning_on && last.diag.contains(88), "{what}");
        assert!(!last.aux_motor_on, "{what}: the aux motor stops once centred");
    }
}

/// The same faults with the wheels at the left limit: the return's S-B pull leaves the
/// ring in P1's window (it leaves within ≈ 36 ms at full rod speed): E88 after 0.15 s,
/// and the return starts afresh on the auxiliary circuit and reaches centre.
#[test]
fn a_main_circuit_fault_at_the_limit_fails_over_when_the_return_leaves_p1_unmoved() {
    for (element, kind) in MAIN_CIRCUIT_FAULTS {
        let what = format!("{element}:{kind}");
        let r = run_main_fault(element, kind, 1.7, 6.5, &[(0.3, "left"), (2.0, "neutral")]);
        let at = |t: f64| r.rows.iter().find(|x| x.t_s >= t).unwrap();
        assert!(
            at(1.99).wheel_angle_deg > 59.0,
            "{what}: at the limit {}",
            at(1.99).wheel_angle_deg
        );
        let first = r.rows.iter().find(|x| x.diag.contains(88)).expect(&what);
        // the stop tongue closes ≈ 15 ms after the release, then the return's pull
        // and 0.15 s with P1 still seeing the ring
        assert!(
            first.t_s > 2.15 && first.t_s < 2.25,
            "{what}: E88 at {}",
            first.t_s
        );
        assert!(at(first.t_s).wheel_angle_deg > 59.0, "{what}: moved before E88");
        let aux = at(first.t_s + 0.02);
        assert!(
            aux.aux_sb_a > 0.5 && aux.aux_motor_on,
            "{what}: aux at {}",
            aux.t_s
        );
        let fin = r.summary.final_wheel_angle_deg;
        assert!(fin.abs() < 2.0, "{what}: final {fin}");
        let last = r.rows.last().unwrap();
        assert!(last.warning_on && last.diag.contains(88), "{what}");
    }
}

/// Mid-angle, the photo sensors cannot tell a blind P3 from no motion: a return the
/// main circuit drove to its budget with no sensor edge stops there (E81, as for a
/// blind P3) and gives the main circuit up (E88): the lever then steers through the
/// auxiliary circuit, and a press through centre gives P3's edge back.
#[test]
fn a_main_circuit_fault_while_holding_gives_the_main_circuit_up_at_the_returns_budget() {
    let r = run_main_fault(
        "pump",
        "lost",
        1.0,
        7.0,
        &[
            (0.3, "left"),
            (0.8, "left-hold"),
            (1.3, "neutral"),
            (2.5, "right"),
            (4.0, "neutral"),
        ],
    );
    let at = |t: f64| r.rows.iter().find(|x| x.t_s >= t).unwrap();
    let held = at(1.3).wheel_angle_deg;
    assert!(held > 20.0, "{held}");
    // no motion in the return: the wheels stay where the hold left them
    assert!(
        (at(2.4).wheel_angle_deg - held).abs() < 1.0,
        "{}",
        at(2.4).wheel_angle_deg
    );
    let t88 = r.rows.iter().find(|x| x.diag.contains(88)).unwrap().t_s;
    let t81 = r.rows.iter().find(|x| x.diag.contains(81)).unwrap().t_s;
    assert_eq!(t88, t81);
    // the budget: 1.1 × the ≈ 0.47 s S-A pulled + 50 ms after the return's pull
    assert!(t88 > 1.7 && t88 < 2.0, "E88 at {t88}");
    // the lever right steers through the aux circuit, across centre (P3 seen)
    assert!(at(2.6).aux_sb_a > 0.5 && at(2.6).aux_motor_on);
    assert!(at(4.0).wheel_angle_deg < -2.0, "{}", at(4.0).wheel_angle_deg);
    // so the release returns through the aux circuit from the right
    assert!(
        r.summary.final_wheel_angle_deg.abs() < 2.0,
        "{}",
        r.summary.final_wheel_angle_deg
    );
    assert!(r.rows.last().unwrap().warning_on);
}

mod props {
    use super::*;
    use proptest::prelude::*;

    const POSITIONS: [&str; 5] = ["left", "right", "neutral", "left-hold", "right-hold"];

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 200,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0xec0_0003),
            ..ProptestConfig::default()
        })]

        /// Through the whole simulation (`mf135-was`): random lever sequences (up to
        /// five positions, 50–400 ms apart, after the 60 ms self-test), then the lever
        /// neutral for 3 s: never S-A and S-B together, and the wheels end within 0.3° of
        /// centre (issue 10's bound; short and interrupted returns that stop up to 1°
        /// out are finished by the centring trim, docs/ecu.md).
        #[test]
        fn random_lever_sequences_on_the_tractor_end_centred_and_never_drive_both_coils(
            steps in proptest::collection::vec((0..5usize, 50..400u32), 1..6),
        ) {
            let end_s = 0.1 + steps.iter().map(|(_, ms)| f64::from(*ms) * 1e-3).sum::<f64>();
            let mut text = format!(
                "name = \"p\"\nduration_s = {:.3}\ncontrol = \"ecu\"\nvehicle = \"mf135-was\"\n",
                end_s + 3.0
            );
            let mut t = 0.1;
            for (p, ms) in &steps {
                text.push_str(&format!("[[lever]]\nt_s = {t:.3}\nposition = \"{}\"\n", POSITIONS[*p]));
                t += f64::from(*ms) * 1e-3;
            }
            text.push_str(&format!("[[lever]]\nt_s = {t:.3}\nposition = \"neutral\"\n"));
            let s = parse(&text);
            let prep = prepare(&s, Some("mf135-was"), Some("ecu")).unwrap();
            let hw = Hardware::of_circuits(&prep.main, &prep.aux, &prep.plant).unwrap();
            let log = Rc::new(RefCell::new(vec![]));
            let ecu = Recorder { ecu: Ecu::new(EcuParams::default()), log: log.clone() };
            let mut sys = System::with_controller(&prep.scenario, hw, Box::new(ecu), prep.plant.clone(), 1000.0, Steps::default()).unwrap();
            let rows = sys.run(|_| {}).unwrap();
            assert_never_both(&rows, &log.borrow(), &text);
            let end = rows.last().unwrap().wheel_angle_deg;
            prop_assert!(end.abs() <= 0.3, "ended at {end}°:\n{text}");
        }
    }
}

/// Found by `sbs hazards search --control ecu` (docs/hazards.md): full left, then right
/// with the main supply dropping 50 ms later, released on the auxiliary circuit. The
/// return budget, reckoned at the pumps' rated speed ratio (0.58), ran out ≈ 8° short
/// of centre and nothing resumed the return when the supply came back.
#[test]
fn the_aux_return_after_a_supply_dropout_reaches_centre() {
    let s = parse(
        "name = \"aux-return\"\nduration_s = 6.55\ncontrol = \"ecu\"\nvehicle = \"mf135\"\n\
         [[lever]]\nt_s = 0.5\nposition = \"left\"\n[[lever]]\nt_s = 2.0\nposition = \"right\"\n\
         [[lever]]\nt_s = 3.55\nposition = \"neutral\"\n\
         [[set]]\nt_s = 2.05\nsupply = false\n[[set]]\nt_s = 5.05\nsupply = true\n",
    );
    let r = run_scenario(&s, "ecu");
    let fin = r.summary.final_wheel_angle_deg;
    assert!(fin.abs() < 1.0, "final {fin}°, {:?}", r.summary.diagnostics);
    assert!(
        !r.summary.diagnostics.iter().any(|d| d == "E81"),
        "{:?}",
        r.summary.diagnostics
    );
    // The speed ratio the ECU reckons with must not exceed the plant's: the mean rate
    // over the aux coil's steady stretch against the main circuit's over its turn.
    let rate = |on: &dyn Fn(&TraceRow) -> bool| {
        let run: Vec<&TraceRow> = r.rows.iter().filter(|x| on(x)).collect();
        let (a, b) = (run[run.len() / 5], run[run.len() * 4 / 5]);
        ((b.wheel_angle_deg - a.wheel_angle_deg) / (b.t_s - a.t_s)).abs()
    };
    let main = rate(&|x| x.sa_a > 0.5 && x.wheel_angle_deg < 55.0);
    let aux = rate(&|x| x.aux_sb_a > 0.5 && x.wheel_angle_deg > 10.0);
    let ratio = aux / main;
    assert!(
        EcuParams::default().aux_speed_ratio < ratio && ratio < 0.6,
        "aux {aux:.1}°/s over main {main:.1}°/s = {ratio:.3}"
    );
}
