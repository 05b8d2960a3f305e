//! The adaptive plant solver against the fixed 0.1 ms one (issue 17), on every
//! built-in scenario with its own relay circuits and on the scenarios the software ECU
//! is documented on (docs/ecu.md): the wheel-angle trace within 1 % of its peak, the
//! centring error and the limit angles within 0.02°, and every discrete event (C1, C2,
//! the auxiliary motor, the warning lamp, the diagnostics) on a tick within 1 ms of
//! the fixed run's. The fixed solver is the reference here because the golden figures
//! pin it and it is itself within 0.11 % of a stiff BDF reference (docs/plant.md).
//! The test fails when it should: before the adaptive step was cut where a spool enters
//! or leaves its overlap (test `spool_leaving_its_overlap_inside_a_step_does_not_delay_the_valve`,
//! sbs-hydraulics) it found four runs (turn-and-return and its mirror, turn-and-return
//! and opposite-press-in-return on the ECU) whose centring error or limit angle had
//! moved by one logic step's rod travel, 0.05–0.1°.

use sbs_sim::runner::{prepare, RunResult};
use sbs_sim::system::{AdaptiveTolerances, PlantSolver, Steps};
use sbs_sim::trace::TraceRow;
use sbs_sim::Scenario;

fn run(scenario: &str, control: Option<&str>, solver: PlantSolver) -> RunResult {
    run_with(scenario, control, solver, Steps::default().plant_substeps)
}

/// The run with `plant_substeps` fixed steps per 1 ms logic step (the reference:
/// 100, 10 µs).
fn run_with(scenario: &str, control: Option<&str>, solver: PlantSolver, plant_substeps: u32) -> RunResult {
    let sc = Scenario::load(scenario).expect("built-in scenario");
    let p = prepare(&sc, None, control).expect("prepares");
    p.run(
        Steps {
            solver,
            plant_substeps,
            ..Steps::default()
        },
        |_| {},
    )
    .unwrap_or_else(|e| panic!("{scenario}: {e}"))
}

/// A discrete signal of the trace, as text.
type Signal = fn(&TraceRow) -> String;

/// Times at which a discrete signal of the trace changes, s.
fn edges(rows: &[TraceRow], signal: Signal) -> Vec<f64> {
    rows.windows(2)
        .filter(|w| signal(&w[0]) != signal(&w[1]))
        .map(|w| w[1].t_s)
        .collect()
}

/// What differs between the fixed and the adaptive run beyond the bounds (none: empty).
fn compare(label: &str, fixed: &RunResult, adaptive: &RunResult) -> Vec<String> {
    let mut bad = vec![];
    let (a, b) = (&fixed.rows, &adaptive.rows);
    assert_eq!(a.len(), b.len(), "{label}: rows");
    let peak = a.iter().fold(0.0f64, |m, r| m.max(r.wheel_angle_deg.abs()));
    let dev = a.iter().zip(b).fold(0.0f64, |m, (x, y)| {
        m.max((x.wheel_angle_deg - y.wheel_angle_deg).abs())
    });
    if peak > 0.0 && dev / peak > 0.01 {
        bad.push(format!(
            "{label}: wheel-angle trace {:.3} % of peak",
            100.0 * dev / peak
        ));
    }
    let (sf, sa) = (&fixed.summary, &adaptive.summary);
    for (what, x, y) in [
        (
            "max wheel angle",
            Some(sf.max_wheel_angle_deg),
            Some(sa.max_wheel_angle_deg),
        ),
        (
            "min wheel angle",
            Some(sf.min_wheel_angle_deg),
            Some(sa.min_wheel_angle_deg),
        ),
        ("centring error", sf.centring_error_deg, sa.centring_error_deg),
    ] {
        match (x, y) {
            (Some(x), Some(y)) if (x - y).abs() <= 0.02 => {}
            (None, None) => {}
            _ => bad.push(format!("{label}: {what} fixed {x:?} adaptive {y:?}")),
        }
    }
    let signals: [(&str, Signal); 5] = [
        ("C1", |r| r.c1_on.to_string()),
        ("C2", |r| r.c2_on.to_string()),
        ("aux motor", |r| r.aux_motor_on.to_string()),
        ("warning", |r| r.warning_on.to_string()),
        ("diagnostics", |r| format!("{:?}", r.diag)),
    ];
    for (what, signal) in signals {
        let (ea, eb) = (edges(a, signal), edges(b, signal));
        let close = ea.len() == eb.len() && ea.iter().zip(&eb).all(|(x, y)| (x - y).abs() <= 1e-3 + 1e-9);
        if !close {
            bad.push(format!("{label}: {what} edges fixed {ea:?} adaptive {eb:?}"));
        }
    }
    bad
}

#[test]
fn adaptive_solver_matches_fixed_on_every_builtin_scenario() {
    let adaptive = PlantSolver::adaptive(AdaptiveTolerances::default().rtol);
    let mut runs: Vec<(String, Option<&str>)> = sbs_sim::scenario::builtin_names()
        .into_iter()
        .map(|n| (n.to_string(), None))
        .collect();
    for n in [
        "turn-and-return",
        "supply-interruption",
        "fault-p3-stuck-closed",
        "opposite-press-in-return",
        "p3-blind-mid-turn",
        "engine-stall-mid-turn",
    ] {
        runs.push((n.to_string(), Some("ecu")));
    }
    let mut bad = vec![];
    let mut fixed_off_by_a_tick: Vec<String> = vec![];
    let (mut fixed_steps, mut adaptive_steps, mut evaluations) = (0, 0, 0);
    for (scenario, control) in &runs {
        let label = format!("{scenario}{}", control.map_or(String::new(), |c| format!("+{c}")));
        let f = run(scenario, *control, PlantSolver::Fixed);
        let a = run(scenario, *control, adaptive);
        fixed_steps += f.integration.steps;
        adaptive_steps += a.integration.steps;
        evaluations += a.integration.plant_evaluations;
        println!(
            "{label}: fixed {} steps, adaptive {} steps ({} evaluations, {} rejected), events {} / {}",
            f.integration.steps,
            a.integration.steps,
            a.integration.plant_evaluations,
            a.integration.rejected,
            f.integration.events,
            a.integration.events
        );
        let against_fixed = compare(&label, &f, &a);
        if !against_fixed.is_empty() {
            // A sensor edge that falls within a few µs of a logic tick is taken one
            // tick apart by two solvers that are both within their error; the 10 µs
            // fixed run decides which of the two is off.
            let reference = run_with(scenario, *control, PlantSolver::Fixed, 100);
            let against_reference = compare(&label, &reference, &a);
            if against_reference.is_empty() {
                assert!(
                    !compare(&label, &reference, &f).is_empty(),
                    "{label}: the fixed run differs from the adaptive one but not from the reference"
                );
                println!("{label}: the fixed 0.1 ms run is a tick off the 10 µs reference; adaptive agrees with it: {against_fixed:?}");
                fixed_off_by_a_tick.push(label.clone());
            } else {
                bad.extend(against_fixed);
                bad.extend(against_reference);
            }
        }
    }
    println!("fixed runs a tick off the reference: {fixed_off_by_a_tick:?}");
    println!("all: fixed {fixed_steps} steps, adaptive {adaptive_steps} steps, {evaluations} evaluations");
    assert!(bad.is_empty(), "{} differences:\n{}", bad.len(), bad.join("\n"));
    assert!(
        evaluations < fixed_steps,
        "the adaptive solver must take fewer plant steps"
    );
}
