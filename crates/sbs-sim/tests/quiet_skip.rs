//! The quiet-stretch fast-forward (issue 17, items 2 and 4, first part) against the
//! same run stepped tick by tick with the same solver, on every built-in scenario with
//! its own relay circuits and on the scenarios the software ECU is documented on
//! (docs/ecu.md; the ECU promises quiet only when settled, `Ecu::settled_at`).
//!
//! With the fixed solver the fast-forward skips only the controller's steps (the
//! plant keeps its 0.1 ms sub-steps), so the run must be the tick-by-tick one bit for
//! bit: that checks the skip rule and the rollback, independently of any
//! interpolation. With the adaptive solver the plant takes steps across the stretch
//! and the rows in between are interpolated: every discrete event (C1, C2, S-A and
//! S-B fed, the auxiliary motor, the lamp, the diagnostics) must fall on the same
//! tick, the wheel-angle trace within 1e-3 of its peak, the centring error and the
//! limit angles within 0.02°.

mod common;

use sbs_sim::runner::{prepare, RunResult};
use sbs_sim::system::{PlantSolver, Steps};
use sbs_sim::trace::TraceRow;
use sbs_sim::Scenario;

fn run(scenario: &str, vehicle: Option<&str>, control: Option<&str>, steps: Steps) -> RunResult {
    let sc = Scenario::load(scenario).expect("built-in scenario");
    let p = prepare(&sc, vehicle, control).expect("prepares");
    p.run(steps, |_| {}).unwrap_or_else(|e| panic!("{scenario}: {e}"))
}

fn with(solver: PlantSolver, skip_quiet: bool) -> Steps {
    Steps {
        solver,
        skip_quiet,
        ..Steps::default()
    }
}

fn label(scenario: &str, control: Option<&str>) -> String {
    format!("{scenario}{}", control.map_or(String::new(), |c| format!("+{c}")))
}

#[test]
fn fast_forward_with_the_fixed_solver_is_the_tick_by_tick_run_bit_for_bit() {
    let (mut skipped, mut skipped_ecu) = (0, 0);
    for (scenario, control) in common::builtin_and_ecu_runs() {
        let l = label(&scenario, control);
        let a = run(&scenario, None, control, with(PlantSolver::Fixed, false));
        let b = run(&scenario, None, control, with(PlantSolver::Fixed, true));
        assert_eq!(a.rows.len(), b.rows.len(), "{l}");
        for (x, y) in a.rows.iter().zip(&b.rows) {
            assert_eq!(x, y, "{l}: first row that differs");
        }
        assert_eq!(a.integration.steps, b.integration.steps, "{l}");
        assert_eq!(a.integration.ticks_skipped, 0, "{l}: off means off");
        if control == Some("ecu") {
            skipped_ecu += b.integration.ticks_skipped;
        }
        println!(
            "{l}: {} of {} ticks skipped in {} stretches, {} rolled back",
            b.integration.ticks_skipped,
            b.rows.len() - 1,
            b.integration.stretches,
            b.integration.stretches_rolled_back
        );
        skipped += b.integration.ticks_skipped;
    }
    assert!(
        skipped > 10_000,
        "the relay runs have quiet stretches: {skipped} ticks skipped"
    );
    assert!(
        skipped_ecu > 5_000,
        "so do the ECU's, settled: {skipped_ecu} ticks skipped"
    );
}

#[test]
fn a_noisy_wheel_angle_sensor_rolls_every_stretch_back_and_the_run_stays_bit_for_bit() {
    // mf135-was: a WAS with 0.1° of noise sampled at 100 Hz. The relay circuits do not
    // read it, but it is one of their inputs: each new sample differs, so a stretch
    // (≥ 20 ticks) always meets one and is rolled back; the back-off keeps the
    // attempts few.
    let a = run(
        "turn-and-return",
        Some("mf135-was"),
        None,
        with(PlantSolver::Fixed, false),
    );
    let b = run(
        "turn-and-return",
        Some("mf135-was"),
        None,
        with(PlantSolver::Fixed, true),
    );
    assert_eq!(a.rows, b.rows);
    let i = b.integration;
    assert!(i.stretches_rolled_back > 0, "{i:?}");
    assert_eq!((i.stretches, i.ticks_skipped), (0, 0), "{i:?}");
    assert!(i.stretches_rolled_back < 20, "the back-off: {i:?}");
}

/// A discrete signal of the trace, as text.
type Signal = fn(&TraceRow) -> String;

/// Ticks (row indices) at which a discrete signal changes.
fn edges(rows: &[TraceRow], signal: Signal) -> Vec<usize> {
    rows.windows(2)
        .enumerate()
        .filter(|(_, w)| signal(&w[0]) != signal(&w[1]))
        .map(|(i, _)| i + 1)
        .collect()
}

#[test]
fn fast_forward_with_the_adaptive_solver_matches_its_tick_by_tick_run_on_every_builtin_scenario() {
    let adaptive = PlantSolver::adaptive(1e-3);
    let mut bad = vec![];
    let (mut evaluations_tick, mut evaluations_skip, mut skipped, mut ticks) = (0, 0, 0, 0);
    for (scenario, control) in common::builtin_and_ecu_runs() {
        let l = label(&scenario, control);
        let a = run(&scenario, None, control, with(adaptive, false));
        let b = run(&scenario, None, control, with(adaptive, true));
        assert_eq!(a.rows.len(), b.rows.len(), "{l}");
        let peak = a.rows.iter().fold(0.0f64, |m, r| m.max(r.wheel_angle_deg.abs()));
        let dev = a.rows.iter().zip(&b.rows).fold(0.0f64, |m, (x, y)| {
            m.max((x.wheel_angle_deg - y.wheel_angle_deg).abs())
        });
        if peak > 0.0 && dev > 1e-3 * peak {
            bad.push(format!(
                "{l}: wheel-angle trace off by {dev:.2e}° of a {peak:.1}° peak"
            ));
        }
        bad.extend(common::angle_differences(
            &l,
            &a.summary,
            &b.summary,
            ("tick by tick", "fast-forward"),
        ));
        let signals: [(&str, Signal); 7] = [
            ("C1", |r| r.c1_on.to_string()),
            ("C2", |r| r.c2_on.to_string()),
            ("S-A fed", |r| (r.sa_a > 0.5).to_string()),
            ("S-B fed", |r| (r.sb_a > 0.5).to_string()),
            ("aux motor", |r| r.aux_motor_on.to_string()),
            ("warning", |r| r.warning_on.to_string()),
            ("diagnostics", |r| format!("{:?}", r.diag)),
        ];
        for (what, signal) in signals {
            let (ea, eb) = (edges(&a.rows, signal), edges(&b.rows, signal));
            if ea != eb {
                bad.push(format!(
                    "{l}: {what} at ticks {ea:?} tick by tick, {eb:?} fast-forward"
                ));
            }
        }
        println!(
            "{l}: wheel angle within {dev:.1e}° of {peak:.1}°; {} of {} ticks skipped ({} stretches, {} rolled back); plant evaluations {} → {}",
            b.integration.ticks_skipped,
            b.rows.len() - 1,
            b.integration.stretches,
            b.integration.stretches_rolled_back,
            a.integration.plant_evaluations,
            b.integration.plant_evaluations
        );
        evaluations_tick += a.integration.plant_evaluations;
        evaluations_skip += b.integration.plant_evaluations;
        skipped += b.integration.ticks_skipped;
        ticks += b.rows.len() as u64 - 1;
    }
    println!(
        "all: {skipped} of {ticks} ticks skipped; plant evaluations {evaluations_tick} → {evaluations_skip}"
    );
    assert!(bad.is_empty(), "{} differences:\n{}", bad.len(), bad.join("\n"));
    assert!(
        evaluations_skip < evaluations_tick,
        "steps across the stretches take fewer plant evaluations"
    );
}

#[test]
fn the_plant_runs_ahead_of_the_relay_circuits_while_the_wheels_turn() {
    // turn-and-return: the wheels move for about 1.5 of its 6 s (the turn to the P1
    // limit, the return to P3). A stretch that needs the plant settled covers only
    // the still part (≈ 75 % of the ticks); run ahead, the plant takes the turn and
    // the return inside stretches too, ended only where a sensor edge, a contactor or
    // an armature needs the controller (at most a few dozen ticks each).
    let r = run(
        "turn-and-return",
        None,
        None,
        Steps::with_solver(PlantSolver::adaptive(1e-3)),
    );
    let moving = r
        .rows
        .windows(2)
        .filter(|w| (w[1].wheel_angle_deg - w[0].wheel_angle_deg).abs() > 0.01)
        .count();
    let ticks = r.rows.len() as u64 - 1;
    let i = r.integration;
    assert!(moving > 1000, "the wheels move on {moving} ticks");
    assert!(
        i.ticks_skipped as f64 > 0.97 * ticks as f64,
        "{} of {ticks} ticks skipped ({moving} moving): {i:?}",
        i.ticks_skipped
    );
    assert_eq!(i.stretches_rolled_back, 0, "{i:?}");
}

#[test]
fn a_recording_ending_in_a_stretch_reads_back_the_system_s_own_last_row() {
    // turn-and-return ends with the wheels at rest after the return, inside a quiet
    // stretch: its last row, made from the record (the last accepted state, the
    // windings replayed, the held fields), must be the row the system itself gives
    // at the end, bit for bit; and the record holds a row per tick
    let sc = Scenario::load("turn-and-return").expect("built-in scenario");
    let p = prepare(&sc, None, None).expect("prepares");
    let mut sys = p
        .system(Steps::with_solver(PlantSolver::adaptive(1e-3)))
        .expect("builds");
    let rec = sys.record(|_| {}).expect("runs");
    assert!(sys.integration_counts().ticks_skipped > 5000);
    let rows = rec.rows();
    assert_eq!(rows.len(), 6001);
    assert_eq!(rows.last(), Some(&sys.row()));
    assert!(rows.windows(2).all(|w| (w[1].t_s - w[0].t_s - 1e-3).abs() < 1e-9));
}

#[test]
fn the_summary_from_the_integrator_s_states_is_the_summary_of_the_full_rows() {
    // the summary of a run is made from the stretches' accepted states, not from
    // their rows (SummaryBuilder::push_run): on runs with turns, holds, limits, a
    // speed ramp and a fault, it must be the one of the full rows, every extreme,
    // timing and code exactly, the sums to their rounding
    for name in [
        "mixed-60s",
        "turn-and-return",
        "fault-c1-welded",
        "engine-off-aux",
    ] {
        let sc = Scenario::load(name).expect("built-in scenario");
        let p = prepare(&sc, None, None).expect("prepares");
        let r = p
            .run(
                Steps::with_solver(PlantSolver::adaptive(sbs_sim::system::DEFAULT_SOLVER_RTOL)),
                |_| {},
            )
            .expect("runs");
        assert!(r.integration.ticks_skipped > 0, "{name}");
        let full = sbs_sim::trace::summarize(&p.scenario, &r.rows, p.plant.vehicle.wheelbase_m);
        assert_eq!(
            r.summary.differs_from(&full, 1e-12),
            None,
            "{name}: {:?}\n{full:?}",
            r.summary
        );
    }
}
