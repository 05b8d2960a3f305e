//! The adaptive plant solver against the fixed 0.1 ms one and against a tight
//! reference (issue 17 item 3), on every built-in scenario with its own relay circuits
//! (the 60 s `mixed-60s` included) and on the scenarios the software ECU is documented
//! on (docs/ecu.md): the wheel-angle trace within 1 % of its peak (max |Δ| over the
//! run / max |angle|), the centring error and the limit angles (largest and smallest
//! wheel angle) within 0.02°, and every discrete event within 1 ms — C1, C2, the
//! auxiliary motor, the warning lamp and the diagnostics from the trace, each photo
//! sensor's output (P1, P2, P3, P3b) and each coil's drive from the controller. Beside
//! those, the pressures the trace prints (the pump's, chambers A and B) within 2 % of
//! their peak, or no farther off than the fixed 0.1 ms step ([`PRESSURE_BOUND`]).
//!
//! **The reference** is the same system with the plant at a fixed 10 µs step (100 per
//! 1 ms logic step), run on every scenario: the plant's own convergence puts a 10 µs
//! step within 0.013 % of a tight stiff reference in the wheel angle (LSODA at rtol
//! 1e-9 on the plant benchmark's turn; docs/performance.md "Peer: SciPy") and the fixed
//! step converges to the diffsol BDF reference at rtol 1e-8 (sbs-hydraulics
//! tests/reference.rs). The BDF itself is not run on the whole system: its inputs (the
//! coil currents of the machine's windings, the controller's drives) change at every
//! 1 ms tick, so its continuous segments are 1 ms long, and each would be a fresh BDF
//! start (a new history and a finite-difference Jacobian from h0 = 1e-7 s) — 188 000
//! of them here, each ended by the next tick before a multistep method has grown its
//! steps — and it would need a third plant path inside `System::step`.
//!
//! **Verdicts.** The adaptive run must be within every bound of the reference. Against
//! the fixed run it must be too, unless the fixed run is itself outside a bound of the
//! reference where the adaptive run is not: a sensor edge that falls within a few µs
//! of a logic tick is taken one tick apart by two solvers that are both within their
//! error, and on two ECU runs the 0.1 ms step takes the limit stop a tick late (the
//! run prints which).
//!
//! The test fails when it should: before the adaptive step was cut where a spool enters
//! or leaves its overlap (test `spool_leaving_its_overlap_inside_a_step_does_not_delay_the_valve`,
//! sbs-hydraulics) it found four runs (turn-and-return and its mirror, turn-and-return
//! and opposite-press-in-return on the ECU) whose centring error or limit angle had
//! moved by one logic step's rod travel, 0.05–0.1°; at rtol 3e-2 (test
//! `a_loose_adaptive_tolerance_is_caught_by_the_reference`, ignored) it finds
//! fault-p3-stuck-closed's limit and centring error 0.021° off, the auxiliary motor's
//! stop on engine-stall-mid-turn+ecu 3 ms late, and the pressures of the runs with
//! quiet stretches 13.6 % of their peak off at the pump's start-up.
//!
//! **Beyond the built-ins**, generated runs ([`generated_scenario`]: seeded lever
//! sequences, speeds and faults, 5 s each) are held to the same bounds, compared up to
//! a decision taken a tick apart on a sensor crossing within the solvers' accuracy of
//! the tick ([`TICK_APART_DEG`]: 9 of the first 300 runs; after it the runs are a
//! tick's rod travel apart, beyond the limit angles' 0.02°, whichever solver is right).
//! The sweep found three kinks of the plant the adaptive step went over unseen (the end
//! stop's contact, the flow control valve's saturation, a chamber refilling from a
//! cavity with a hose burst; sbs-hydraulics `adaptive.rs`); all 300 are within every
//! bound since. `SBS_SWEEP_RUNS=300` runs all 300 (100 by default);
//! `SBS_SWEEP_PRINT=<i>` prints run i's scenario file, to run it with `sbs simulate`;
//! `SBS_ACCURACY_RTOL=<rtol>` holds the built-in and the generated runs at another
//! tolerance than `sbs simulate`'s default (to measure one).
//! `SBS_SWEEP_CONTROL=<circuit>` runs them on another main circuit (each of the other
//! six built-ins: all 300 within every bound), and `SBS_SWEEP_CONTROL=ecu` on the
//! software ECU: all 300 within every bound since the motor's circuit opens when the
//! ECU stops it (12 were outside one while the plant shorted the armature at 0 V: its
//! braking current fell through the trace's 0.5 A "on" threshold 2–5 ms apart; the
//! ECU's decisions a tick apart now count the motor too). `SBS_SWEEP_RAMPS=1` gives the runs speed ramps: 4 of 300 outside a
//! bound, open, as the tick-by-tick adaptive run is too (two hose B bursts, two
//! decisions a tick apart with the wheels 0.006° apart; docs/performance.md,
//! "Generated runs").
//!
//! Run time: the reference is 10× a fixed run; the 20 built-in runs and the 100
//! generated ones take about 22 s on two threads in the debug build of `cargo test` on
//! the 2-core sandbox.
//! `cargo test -p sbs-sim --test solver_accuracy -- --nocapture` prints the figures of
//! each run.

mod common;

use sbs_control::Drive;
use sbs_sim::runner::prepare;
use sbs_sim::system::{IntegrationCounts, PlantSolver, Steps};
use sbs_sim::trace::{summarize, Summary, TraceRow};
use sbs_sim::Scenario;

/// Fixed plant steps per 1 ms logic step of the reference run: 10 µs.
const REFERENCE_SUBSTEPS: u32 = 100;

/// What the discrete-event comparison reads beside the trace, once per logic step.
#[derive(Clone, Copy, PartialEq)]
struct Discrete {
    /// Each photo sensor's output (true = conducting).
    photo: [bool; sbs_control::PHOTO_SENSORS],
    /// Each coil driven (more than a tenth of its supply: relay circuits put a few
    /// percent on a released coil through the network, the ECU holds at 0.375–0.47).
    coils: [bool; sbs_control::COILS],
}

/// One run: the trace at every logic step, its summary, the integration counts and the
/// discrete signals at every logic step (row for row with the trace; `None` for a run
/// through `System::run`, whose quiet stretches hold them without stepping).
struct Run {
    rows: Vec<TraceRow>,
    summary: Summary,
    integration: IntegrationCounts,
    discrete: Option<Vec<Discrete>>,
}

fn driven(d: Drive) -> bool {
    match d {
        Drive::Off => false,
        Drive::On => true,
        Drive::Duty(x) => x > 0.1,
    }
}

/// Run `scenario` (with `control` instead of its own) stepping the system as
/// `System::run` does, reading the photo sensors and the controller's drives after
/// every logic step.
fn run(scenario: &str, control: Option<&str>, solver: PlantSolver, plant_substeps: u32) -> Run {
    let sc = Scenario::load(scenario).expect("built-in scenario");
    run_of(&sc, control, solver, plant_substeps)
}

/// [`run`] of a scenario at hand.
fn run_of(sc: &Scenario, control: Option<&str>, solver: PlantSolver, plant_substeps: u32) -> Run {
    let scenario = &sc.name;
    let p = prepare(sc, None, control).expect("prepares");
    let steps = Steps {
        solver,
        plant_substeps,
        ..Steps::default()
    };
    let mut sys = p.system(steps).expect("builds");
    let n = (sc.duration_s / steps.logic_s).round() as usize;
    let mut rows = Vec::with_capacity(n + 1);
    let mut discrete = Vec::with_capacity(n + 1);
    let mut record = |sys: &sbs_sim::system::System| {
        rows.push(sys.row());
        discrete.push(Discrete {
            photo: sys.machine().photo_outputs(),
            coils: sys.controller_outputs().coils.map(driven),
        });
    };
    record(&sys);
    for _ in 0..n {
        sys.step();
        sys.check_sane().unwrap_or_else(|e| panic!("{scenario}: {e}"));
        record(&sys);
    }
    let summary = summarize(&p.scenario, &rows, p.plant.vehicle.wheelbase_m);
    Run {
        rows,
        summary,
        integration: sys.integration_counts(),
        discrete: Some(discrete),
    }
}

/// Run `scenario` as `sbs simulate --solver adaptive` does: through `System::run`
/// with the quiet stretches run ahead ([`Steps::with_solver`]).
fn run_skipping(scenario: &str, control: Option<&str>, rtol: f64) -> Run {
    let sc = Scenario::load(scenario).expect("built-in scenario");
    run_skipping_of(&sc, control, rtol)
}

/// [`run_skipping`] of a scenario at hand.
fn run_skipping_of(sc: &Scenario, control: Option<&str>, rtol: f64) -> Run {
    let scenario = &sc.name;
    let p = prepare(sc, None, control).expect("prepares");
    let r = p
        .run(Steps::with_solver(PlantSolver::adaptive(rtol)), |_| {})
        .unwrap_or_else(|e| panic!("{scenario}: {e}"));
    Run {
        rows: r.rows.into_vec(),
        summary: r.summary,
        integration: r.integration,
        discrete: None,
    }
}

/// Times at which a discrete signal changes, s.
fn edges<T: PartialEq>(t: &[f64], v: &[T]) -> Vec<f64> {
    (1..v.len()).filter(|&i| v[i] != v[i - 1]).map(|i| t[i]).collect()
}

/// The smallest peak the wheel-angle trace error is taken against, degrees: a run in
/// which a fault keeps the wheels within a degree of straight (a relief stuck open,
/// V1 stuck closed) is not judged by its thousandths of a degree over its tenths
/// (0.0006° over a 0.07° peak is 0.8 %). Every built-in run steers beyond it.
const TRACE_PEAK_FLOOR_DEG: f64 = 1.0;

/// The wheel-angle trace error of `b` against `a`: max |Δ| / max |a| (the issue's
/// measure), the peak at least [`TRACE_PEAK_FLOOR_DEG`].
fn trace_error(a: &Run, b: &Run) -> f64 {
    let peak = a
        .rows
        .iter()
        .fold(TRACE_PEAK_FLOOR_DEG, |m, r| m.max(r.wheel_angle_deg.abs()));
    let dev = a.rows.iter().zip(&b.rows).fold(0.0f64, |m, (x, y)| {
        m.max((x.wheel_angle_deg - y.wheel_angle_deg).abs())
    });
    dev / peak
}

/// Bound of [`pressure_error`] for the adaptive runs: 2 % of the run's peak pressure,
/// or the fixed 0.1 ms step's own error where that is larger. Not one of the issue's
/// bounds (which are on the wheels and the events), a guard on what the trace prints
/// beside them. The pressures move by tens of bar per millisecond in the switching
/// transients and ring or chatter after them, so a few microseconds of timing are
/// bars: at the default rtol the adaptive runs are at most 1.35 % off the reference,
/// the fixed step up to 4.07 %, and 7.46 % on the return from the end stop through a
/// cavity (`p1-blind-to-the-stop`: chamber B chattering between vacuum and 11 bar),
/// where the adaptive runs are 0.62 % off (4.1 % before the step was cut at the end
/// stop's contact). The generated runs: at most 1.43 %.
const PRESSURE_BOUND: f64 = 0.02;

/// The pressure trace error of `b` against `a`: max |Δ| of the pump's and the two
/// chambers' pressures over the run / the largest of them in `a`.
fn pressure_error(a: &Run, b: &Run) -> f64 {
    let p = |r: &TraceRow| [r.pump_pressure_bar, r.chamber_a_bar, r.chamber_b_bar];
    let peak = a.rows.iter().flat_map(p).fold(0.0f64, |m, x| m.max(x.abs()));
    let dev = a.rows.iter().zip(&b.rows).fold(0.0f64, |m, (x, y)| {
        p(x).iter().zip(p(y)).fold(m, |m, (u, v)| m.max((u - v).abs()))
    });
    dev / peak
}

/// Where `b` is outside a bound of `a` (none: empty), and the largest edge shift, s.
fn compare(label: &str, a: &Run, b: &Run) -> (Vec<String>, f64) {
    let mut bad = vec![];
    assert_eq!(a.rows.len(), b.rows.len(), "{label}: rows");
    let err = trace_error(a, b);
    if err > 0.01 {
        bad.push(format!("{label}: wheel-angle trace {:.3} % of peak", 100.0 * err));
    }
    bad.extend(common::angle_differences(
        label,
        &a.summary,
        &b.summary,
        ("", "against"),
    ));
    let t: Vec<f64> = a.rows.iter().map(|r| r.t_s).collect();
    let mut signals: Vec<(String, Vec<f64>, Vec<f64>)> = vec![];
    let mut trace_signal = |what: &str, f: fn(&TraceRow) -> String| {
        let va: Vec<String> = a.rows.iter().map(f).collect();
        let vb: Vec<String> = b.rows.iter().map(f).collect();
        signals.push((what.to_string(), edges(&t, &va), edges(&t, &vb)));
    };
    trace_signal("C1", |r| r.c1_on.to_string());
    trace_signal("C2", |r| r.c2_on.to_string());
    trace_signal("aux motor", |r| r.aux_motor_on.to_string());
    trace_signal("warning", |r| r.warning_on.to_string());
    trace_signal("diagnostics", |r| format!("{:?}", r.diag));
    trace_signal("S-A fed", |r| (r.sa_a > 0.5).to_string());
    trace_signal("S-B fed", |r| (r.sb_a > 0.5).to_string());
    if let (Some(da), Some(db)) = (&a.discrete, &b.discrete) {
        for (i, sensor) in sbs_control::PhotoSensor::ALL.iter().enumerate() {
            let va: Vec<bool> = da.iter().map(|d| d.photo[i]).collect();
            let vb: Vec<bool> = db.iter().map(|d| d.photo[i]).collect();
            signals.push((sensor.name().to_string(), edges(&t, &va), edges(&t, &vb)));
        }
        for (i, coil) in sbs_control::Coil::ALL.iter().enumerate() {
            let va: Vec<bool> = da.iter().map(|d| d.coils[i]).collect();
            let vb: Vec<bool> = db.iter().map(|d| d.coils[i]).collect();
            signals.push((format!("{coil:?} drive"), edges(&t, &va), edges(&t, &vb)));
        }
    }
    let mut worst = 0.0f64;
    for (what, ea, eb) in signals {
        let close = ea.len() == eb.len()
            && ea.iter().zip(&eb).all(|(x, y)| {
                worst = worst.max((x - y).abs());
                (x - y).abs() <= 1e-3 + 1e-9
            });
        if !close {
            bad.push(format!("{label}: {what} edges {ea:?} against {eb:?}"));
        }
    }
    (bad, worst)
}

/// The verdict on one run: its problems, a line of figures, and the steps of the fixed
/// run, the adaptive run's steps and its plant evaluations.
type Verdict = (Vec<String>, String, [u64; 3]);

/// The verdict on one run.
fn check(scenario: &str, control: Option<&str>, rtol: f64) -> Verdict {
    let label = format!("{scenario}{}", control.map_or(String::new(), |c| format!("+{c}")));
    let f = run(
        scenario,
        control,
        PlantSolver::Fixed,
        Steps::default().plant_substeps,
    );
    let a = run(
        scenario,
        control,
        PlantSolver::adaptive(rtol),
        Steps::default().plant_substeps,
    );
    let s = run_skipping(scenario, control, rtol);
    let r = run(scenario, control, PlantSolver::Fixed, REFERENCE_SUBSTEPS);
    let (mut bad, shift_a) = compare(&format!("{label} adaptive vs reference"), &r, &a);
    let (bad_s, shift_s) = compare(
        &format!("{label} adaptive + quiet stretches vs reference"),
        &r,
        &s,
    );
    bad.extend(bad_s);
    let pressure_bound = PRESSURE_BOUND.max(pressure_error(&r, &f));
    for (what, b) in [("adaptive", &a), ("adaptive + quiet stretches", &s)] {
        let e = pressure_error(&r, b);
        if e > pressure_bound {
            bad.push(format!(
                "{label} {what}: pressure trace {:.2} % of peak",
                100.0 * e
            ));
        }
    }
    let (fixed_vs_reference, shift_f) = compare(&format!("{label} fixed vs reference"), &r, &f);
    let mut note = String::new();
    for (what, b) in [("adaptive", &a), ("adaptive + quiet stretches", &s)] {
        let (against_fixed, _) = compare(&format!("{label} {what} vs fixed"), &f, b);
        if !against_fixed.is_empty() {
            if fixed_vs_reference.is_empty() {
                // the fixed run is within the reference's bounds and this one is not
                // within the fixed run's: this run is the one off
                bad.extend(against_fixed);
            } else if note.is_empty() {
                note = format!("; the fixed run is off the reference: {fixed_vs_reference:?}");
            }
        }
    }
    let d = |x: Option<f64>, y: Option<f64>| match (x, y) {
        (Some(x), Some(y)) => format!("{:+.4}", y - x),
        _ => "—".into(),
    };
    let line = format!(
        "{label}: pressure error adaptive {:.2} %, with quiet stretches {:.2} %, fixed {:.2} %; trace error adaptive {:.3} %, with quiet stretches {:.3} %, fixed {:.3} % of the reference; limit Δ adaptive {} / {}, with quiet stretches {} / {}, fixed {} / {}°; centring Δ adaptive {}, with quiet stretches {}, fixed {}°; largest edge shift adaptive {:.0} ms, with quiet stretches {:.0} ms, fixed {:.0} ms; steps fixed {}, adaptive {} ({} evaluations), with quiet stretches {} ({} evaluations, {} ticks skipped), events {} / {}{note}",
        100.0 * pressure_error(&r, &a),
        100.0 * pressure_error(&r, &s),
        100.0 * pressure_error(&r, &f),
        100.0 * trace_error(&r, &a),
        100.0 * trace_error(&r, &s),
        100.0 * trace_error(&r, &f),
        d(Some(r.summary.max_wheel_angle_deg), Some(a.summary.max_wheel_angle_deg)),
        d(Some(r.summary.min_wheel_angle_deg), Some(a.summary.min_wheel_angle_deg)),
        d(Some(r.summary.max_wheel_angle_deg), Some(s.summary.max_wheel_angle_deg)),
        d(Some(r.summary.min_wheel_angle_deg), Some(s.summary.min_wheel_angle_deg)),
        d(Some(r.summary.max_wheel_angle_deg), Some(f.summary.max_wheel_angle_deg)),
        d(Some(r.summary.min_wheel_angle_deg), Some(f.summary.min_wheel_angle_deg)),
        d(r.summary.centring_error_deg, a.summary.centring_error_deg),
        d(r.summary.centring_error_deg, s.summary.centring_error_deg),
        d(r.summary.centring_error_deg, f.summary.centring_error_deg),
        1e3 * shift_a,
        1e3 * shift_s,
        1e3 * shift_f,
        f.integration.steps,
        a.integration.steps,
        a.integration.plant_evaluations,
        s.integration.steps,
        s.integration.plant_evaluations,
        s.integration.ticks_skipped,
        f.integration.events,
        a.integration.events,
    );
    (
        bad,
        line,
        [
            f.integration.steps,
            a.integration.steps,
            a.integration.plant_evaluations,
        ],
    )
}

/// `job(0)` … `job(n − 1)` on two worker threads (the machine's cores), the results
/// in the order of their numbers.
fn on_two_workers<T: Send>(n: usize, job: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).min(2);
    let mut results: Vec<(usize, T)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                s.spawn(|| {
                    let mut out = vec![];
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if i >= n {
                            break;
                        }
                        out.push((i, job(i)));
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a run panicked"))
            .collect()
    });
    results.sort_by_key(|(i, _)| *i);
    results.into_iter().map(|(_, r)| r).collect()
}

/// Check every run on two worker threads (the machine's cores), in a fixed order of
/// results.
fn check_all(rtol: f64) -> (Vec<String>, [u64; 3]) {
    let runs = common::builtin_and_ecu_runs();
    let results = on_two_workers(runs.len(), |i| {
        let (scenario, control) = &runs[i];
        check(scenario, *control, rtol)
    });
    let mut bad = vec![];
    let mut totals = [0u64; 3];
    for (b, line, counts) in results {
        println!("{line}");
        bad.extend(b);
        for (t, c) in totals.iter_mut().zip(counts) {
            *t += c;
        }
    }
    println!(
        "all: fixed {} steps, adaptive {} steps, {} evaluations",
        totals[0], totals[1], totals[2]
    );
    (bad, totals)
}

#[test]
fn adaptive_solver_matches_fixed_and_a_fine_reference_on_every_builtin_scenario() {
    let (bad, [fixed_steps, _, evaluations]) = check_all(rtol_under_test());
    assert!(bad.is_empty(), "{} differences:\n{}", bad.len(), bad.join("\n"));
    assert!(
        evaluations < fixed_steps,
        "the adaptive solver must take fewer plant steps"
    );
}

/// The reference is converged where it matters most: on the ECU's turn-and-return
/// (where the 0.1 ms step takes the limit stop a tick late) halving its step to 5 µs
/// moves no event and leaves the trace, the limit and the centring error far inside
/// the bounds the adaptive run is held to.
#[test]
fn the_10_us_reference_agrees_with_a_5_us_run() {
    let r = run(
        "turn-and-return",
        Some("ecu"),
        PlantSolver::Fixed,
        REFERENCE_SUBSTEPS,
    );
    let finer = run(
        "turn-and-return",
        Some("ecu"),
        PlantSolver::Fixed,
        2 * REFERENCE_SUBSTEPS,
    );
    let (bad, shift) = compare("10 µs vs 5 µs", &finer, &r);
    assert!(bad.is_empty(), "{bad:?}");
    assert_eq!(shift, 0.0, "no event moves");
    let err = trace_error(&finer, &r);
    let (sf, sr) = (&finer.summary, &r.summary);
    let limit = (sf.max_wheel_angle_deg - sr.max_wheel_angle_deg).abs();
    let centring = (sf.centring_error_deg.unwrap() - sr.centring_error_deg.unwrap()).abs();
    println!(
        "10 µs vs 5 µs: trace {:.4} %, limit {limit:.5}°, centring {centring:.5}°",
        100.0 * err
    );
    assert!(err < 1e-3, "a tenth of the bound: {err}");
    assert!(limit < 2e-3 && centring < 2e-3, "{limit} {centring}");
}

/// The bounds are tight enough to see a loose tolerance: at rtol 3e-2 some run leaves
/// them. Not a property of the product, a check of the check; run with
/// `cargo test --release -p sbs-sim --test solver_accuracy -- --ignored --nocapture`.
#[test]
#[ignore]
fn a_loose_adaptive_tolerance_is_caught_by_the_reference() {
    let (bad, _) = check_all(3e-2);
    println!("{}", bad.join("\n"));
    assert!(!bad.is_empty());
}

#[test]
fn a_return_from_the_end_stop_through_a_cavity_stays_on_the_reference() {
    // Regression (the built-in `p1-blind-to-the-stop`, which the test above also runs
    // among every built-in): the limit sensor P1 blind, the left turn runs on to the
    // cylinder's end stop; released at 3 s, the return at 5.4 km/h lets the aligning
    // torque overrun the oil, and chamber B stands at vacuum for 0.2 s before its
    // cavity closes. With the quiet stretches' long steps through it the return ran 5 %
    // slow: 2.7 % of the peak angle off the 10 µs reference at the default rtol
    // (bound 1 %), where the tick-by-tick adaptive run is 0.03 % off. A step is now at
    // most 0.5 ms while a chamber cavitates (sbs-hydraulics
    // `AdaptiveTolerances::cavitating_max_step_s`; 0.11 % at 1 ms) and cut where the
    // rod meets the stop (0.007 %, the pressures 0.62 % of their peak off, from 4.1 %);
    // every bound of the built-in runs holds here too.
    let sc = Scenario::load("p1-blind-to-the-stop").expect("the built-in scenario");
    let reference = run_of(&sc, None, PlantSolver::Fixed, REFERENCE_SUBSTEPS);
    let skipping = run_skipping_of(&sc, None, sbs_sim::system::DEFAULT_SOLVER_RTOL);
    let (bad, shift) = compare(
        "p1-blind-to-the-stop with quiet stretches vs reference",
        &reference,
        &skipping,
    );
    let pressure = pressure_error(&reference, &skipping);
    let fixed = run_of(&sc, None, PlantSolver::Fixed, Steps::default().plant_substeps);
    let pressure_fixed = pressure_error(&reference, &fixed);
    println!(
        "trace error {:.3} %, pressure error {:.2} % (fixed {:.2} %), largest edge shift {:.0} ms, {} ticks skipped",
        100.0 * trace_error(&reference, &skipping),
        100.0 * pressure,
        100.0 * pressure_fixed,
        1e3 * shift,
        skipping.integration.ticks_skipped
    );
    assert!(skipping.integration.ticks_skipped > 1000, "the return runs ahead");
    assert!(
        reference.summary.max_wheel_angle_deg > 62.0,
        "the turn reaches the end stop past P1's 60°: {:?}",
        reference.summary.max_wheel_angle_deg
    );
    assert!(bad.is_empty(), "{bad:#?}");
    assert!(
        pressure <= PRESSURE_BOUND.max(pressure_fixed),
        "pressure trace {:.2} % of peak, the fixed step's {:.2} %",
        100.0 * pressure,
        100.0 * pressure_fixed
    );
}

/// A regression scenario (TOML) run as `sbs simulate` runs it against the reference,
/// its figures printed: the two runs, what is outside a bound, the largest edge shift.
fn regression_run(toml: &str, label: &str) -> (Run, Run, Vec<String>, f64) {
    let sc = Scenario::parse(toml, label).expect("the scenario parses");
    let reference = run_of(&sc, None, PlantSolver::Fixed, REFERENCE_SUBSTEPS);
    let skipping = run_skipping_of(&sc, None, sbs_sim::system::DEFAULT_SOLVER_RTOL);
    let (bad, shift) = compare(label, &reference, &skipping);
    println!(
        "{label}: trace error {:.3} %, max wheel angle {:.4}° against the reference's {:.4}°, \
         largest edge shift {:.0} ms, {} ticks skipped",
        100.0 * trace_error(&reference, &skipping),
        skipping.summary.max_wheel_angle_deg,
        reference.summary.max_wheel_angle_deg,
        1e3 * shift,
        skipping.integration.ticks_skipped
    );
    (reference, skipping, bad, shift)
}

#[test]
fn an_event_at_a_tick_an_accepted_state_falls_on_ends_the_stretch() {
    // Regression: running ahead, a photo sensor's change found at a tick by the scan
    // of the interpolated ring takes the plant back to the last accepted state before
    // the tick and on to it; when that state lies on the tick itself (the end of a run
    // of one speed, or of a chunk), nothing was left to integrate, the second scan saw
    // no interval over which a sensor may change, and the next chunk started at the
    // tick without sensing it. Found by the generated runs with speed ramps (then
    // taken in 50 ms pieces: P1's stop a tick late, the turn 0.12° past the
    // reference). Here the speed steps by 0.01 km/h at every tick while the left turn
    // nears P1 (as a host that sends its speed each tick would have it), so every
    // accepted state lies on a tick: without the fix P1's stop comes a tick late, the
    // turn 0.11° past the reference's 63.236°. The stretch now ends at such a tick.
    let mut toml = String::from(
        "name = \"left-turn-speed-stepping\"\nduration_s = 3.0\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n\
         [[lever]]\nt_s = 0.3\nposition = \"left\"\n",
    );
    for k in 0..400 {
        let t = 1.1 + 0.001 * k as f64;
        for v in [0.01 * k as f64, 0.01 * (k + 1) as f64] {
            toml += &format!("[[speed]]\nt_s = {t:.3}\nspeed_kmh = {v:.2}\n");
        }
    }
    let (reference, skipping, bad, _) = regression_run(&toml, "left-turn-speed-stepping");
    assert!(skipping.integration.ticks_skipped > 1000, "the turn runs ahead");
    assert!(
        reference.summary.max_wheel_angle_deg < 63.5,
        "P1 stops the turn short of the end stop: {}",
        reference.summary.max_wheel_angle_deg
    );
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn a_speed_ramp_is_followed_without_a_staircase() {
    // Regression: in a quiet stretch the speed ramp was taken in 50 ms pieces, each at
    // its middle tick's speed. The distance was exact, but with the valve closed at the
    // limit the aligning torque presses the wheels against the oil, and they answered
    // each piece's speed at once: a staircase, the wheels up to 0.5° off the reference
    // and P1 crossed late (2.6 % of the peak angle here; 40 of 300 generated runs with
    // ramps outside a bound, `SBS_SWEEP_RAMPS`). Each plant step now takes the speed
    // at its middle on the ramp.
    let (_, skipping, bad, _) = regression_run(
        r#"
name = "left-turn-speeding-up"
duration_s = 5.0
control = "fig5-dc"
vehicle = "mf135"
[[speed]]
t_s = 0.0
speed_kmh = 2.5
[[speed]]
t_s = 1.066
speed_kmh = 2.5
[[speed]]
t_s = 4.24
speed_kmh = 20.0
[[lever]]
t_s = 1.656
position = "left"
"#,
        "left-turn-speeding-up",
    );
    assert!(skipping.integration.ticks_skipped > 1000, "the ramp runs ahead");
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Faults a generated run may carry ([`generated_scenario`]): the photo sensors blind
/// or seeing the ring where it is not, a welded or stuck contactor, an open valve coil,
/// jammed or burst hydraulics, a lost pump, a stalled auxiliary motor, a supply drop.
const SWEEP_FAULTS: &[&str] = &[
    "element = \"P1\"\nkind = \"stuck-closed\"",
    "element = \"P2\"\nkind = \"stuck-closed\"",
    "element = \"P3\"\nkind = \"stuck-closed\"",
    "element = \"P3\"\nkind = \"stuck-open\"",
    "element = \"C1\"\nkind = \"welded\"",
    "element = \"C2\"\nkind = \"wont-pick-up\"",
    "element = \"SA\"\nkind = \"coil-open\"",
    "element = \"main_valve\"\nkind = \"stuck-left\"",
    "element = \"hose_b\"\nkind = \"burst\"",
    "element = \"pump\"\nkind = \"lost\"",
    "element = \"V1\"\nkind = \"stuck-closed\"",
    "element = \"check_valve\"\nkind = \"stuck-open\"",
    "element = \"relief\"\nkind = \"stuck-open\"",
    "element = \"aux_motor\"\nkind = \"stalled\"",
    "element = \"supply\"\nkind = \"drop\"\nduration_s = 0.05",
];

/// Generated run `i` of the sweep (seeded, so the same runs every time): 5 s on the
/// paper's circuits at one of five speeds (0 to 15 km/h); one to four lever moves at
/// random times, the first to full travel left or right, the others to any of its
/// five positions; in half the runs one of [`SWEEP_FAULTS`] at a random time (for
/// another control than Fig 5's, `other_control`, the contactor faults become an
/// open S-A coil); in one in six the engine stopping. With `ramps`, the speed is held
/// and then ramped to another of four (0 to 20 km/h) instead of held throughout.
fn generated_scenario(i: u64, other_control: bool, ramps: bool) -> Scenario {
    use rand::{rngs::ChaCha8Rng, RngExt as _, SeedableRng};
    let mut rng = ChaCha8Rng::seed_from_u64(0x5b5_0017 + i);
    let speed = [0.0, 2.5, 5.4, 10.0, 15.0][rng.random_range(0..5)];
    let mut text =
        format!("name = \"sweep-{i}\"\nduration_s = 5.0\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n");
    if ramps {
        // held, then ramped to another of four speeds (0 to 20 km/h) over 0.5–4.5 s
        let t0 = (rng.random_range(0.0..2.0f64) * 1000.0).round() / 1000.0;
        let t1 = (rng.random_range(2.5..4.5f64) * 1000.0).round() / 1000.0;
        let v1 = [0.0, 5.0, 12.0, 20.0][rng.random_range(0..4)];
        for (t, v) in [(0.0, speed), (t0, speed), (t1, v1)] {
            text += &format!("[[speed]]\nt_s = {t}\nspeed_kmh = {v}\n");
        }
    } else {
        text += &format!("speed_kmh = {speed}\n");
    }
    let mut times: Vec<f64> = (0..rng.random_range(1..5))
        .map(|_| (rng.random_range(0.2..4.2f64) * 1000.0).round() / 1000.0)
        .collect();
    times.sort_by(f64::total_cmp);
    for (k, t) in times.into_iter().enumerate() {
        // the first move a full turn, the later ones to any position
        let position = match k {
            0 => ["left", "right"][rng.random_range(0..2)],
            _ => sbs_sim::scenario::LeverPosition::NAMES[rng.random_range(0..5)],
        };
        text += &format!("[[lever]]\nt_s = {t}\nposition = \"{position}\"\n");
    }
    if rng.random_range(0..2) == 0 {
        let mut fault = SWEEP_FAULTS[rng.random_range(0..SWEEP_FAULTS.len())];
        if other_control && (fault.contains("\"C1\"") || fault.contains("\"C2\"")) {
            // another control need not have these contactors: the main valve coil
            // instead
            fault = "element = \"SA\"\nkind = \"coil-open\"";
        }
        let t = (rng.random_range(0.0..3.0f64) * 1000.0).round() / 1000.0;
        text += &format!("[[fault]]\nt_s = {t}\n{fault}\n");
    }
    if rng.random_range(0..6) == 0 {
        let t = (rng.random_range(0.5..4.0f64) * 1000.0).round() / 1000.0;
        text += &format!("[[set]]\nt_s = {t}\nengine = false\n");
    }
    if std::env::var("SBS_SWEEP_PRINT").is_ok_and(|v| v == i.to_string()) {
        eprintln!("{text}");
    }
    Scenario::parse(&text, &format!("sweep-{i}"))
        .unwrap_or_else(|e| panic!("generated run {i} parses: {e}\n{text}"))
}

/// Largest difference of the wheel angle, degrees, at the tick before the two runs'
/// first different coil drive or contactor ([`tick_apart`]) for the difference to be
/// a decision taken a tick apart on a sensor crossing within the solvers' accuracy of
/// that tick: 0.005°, about 7 µm of rod travel at the limit sensors, a quarter of
/// the fixed 0.1 ms step's wheel-angle error on turn-and-return (0.019°). The sweep found such flips at P1, P2 and P3 with the wheel
/// angles 0.0005–0.0025° apart; what follows them is a tick of the rod's travel apart
/// (up to 0.1° at full speed), beyond the 0.02° bound of the limit angles.
const TICK_APART_DEG: f64 = 0.005;

/// The row at which `b` first drives a main valve coil, holds a contactor or runs the
/// auxiliary motor differently from `a` (the ECU's failover stops the motor on the
/// same sensor edges), if the wheel angles at the row before are within [`TICK_APART_DEG`].
fn tick_apart(a: &Run, b: &Run) -> Option<usize> {
    let k = (1..a.rows.len()).find(|&k| {
        let (x, y) = (&a.rows[k], &b.rows[k]);
        (x.sa_a - y.sa_a).abs() > 0.05
            || (x.sb_a - y.sb_a).abs() > 0.05
            || x.c1_on != y.c1_on
            || x.c2_on != y.c2_on
            || x.aux_motor_on != y.aux_motor_on
    })?;
    ((a.rows[k - 1].wheel_angle_deg - b.rows[k - 1].wheel_angle_deg).abs() <= TICK_APART_DEG).then_some(k)
}

/// `sbs simulate`'s default (adaptive, quiet stretches) against the reference on
/// generated run `i`, on `control` instead of the run's own circuit if given: what is
/// outside a bound, and the run's line.
fn sweep_check(i: u64, control: Option<&str>, ramps: bool) -> (Vec<String>, String) {
    let sc = generated_scenario(i, control.is_some_and(|c| c != "fig5-dc"), ramps);
    let label = format!("sweep-{i}");
    let reference = run_of(&sc, control, PlantSolver::Fixed, REFERENCE_SUBSTEPS);
    let fixed = run_of(&sc, control, PlantSolver::Fixed, Steps::default().plant_substeps);
    let skipping = run_skipping_of(&sc, control, rtol_under_test());
    // A decision a tick apart on a crossing that falls within the solvers' accuracy
    // of a tick: the runs are compared up to it
    let (reference, fixed, skipping, flipped_at_s) = match tick_apart(&reference, &skipping) {
        Some(k) => {
            let wheelbase_m = prepare(&sc, None, None)
                .expect("prepares")
                .plant
                .vehicle
                .wheelbase_m;
            let upto = |r: &Run| Run {
                rows: r.rows[..k].to_vec(),
                summary: summarize(&sc, &r.rows[..k], wheelbase_m),
                integration: r.integration,
                discrete: r.discrete.as_ref().map(|d| d[..k].to_vec()),
            };
            (
                upto(&reference),
                upto(&fixed),
                upto(&skipping),
                Some(reference.rows[k].t_s),
            )
        }
        None => (reference, fixed, skipping, None),
    };
    let (mut bad, shift) = compare(&label, &reference, &skipping);
    let (pressure, pressure_fixed) = (
        pressure_error(&reference, &skipping),
        pressure_error(&reference, &fixed),
    );
    if pressure > PRESSURE_BOUND.max(pressure_fixed) {
        bad.push(format!(
            "{label}: pressure trace {:.2} % of peak (fixed {:.2} %)",
            100.0 * pressure,
            100.0 * pressure_fixed
        ));
    }
    let line = format!(
        "{label}: trace error {:.3} % (fixed {:.3} %), pressure error {:.2} % (fixed {:.2} %), largest edge shift {:.0} ms, {} ticks skipped{}",
        100.0 * trace_error(&reference, &skipping),
        100.0 * trace_error(&reference, &fixed),
        100.0 * pressure,
        100.0 * pressure_fixed,
        1e3 * shift,
        skipping.integration.ticks_skipped,
        flipped_at_s.map_or(String::new(), |t| format!("; compared up to {t:.3} s, a decision a tick apart"))
    );
    (bad, line)
}

/// The adaptive solver's rtol the built-in and the generated runs are held at:
/// `sbs simulate`'s default, or `SBS_ACCURACY_RTOL` (to measure another).
fn rtol_under_test() -> f64 {
    std::env::var("SBS_ACCURACY_RTOL").map_or(sbs_sim::system::DEFAULT_SOLVER_RTOL, |v| {
        v.parse().expect("SBS_ACCURACY_RTOL: a number")
    })
}

/// Runs `from..to` of the sweep on two worker threads: what is outside a bound.
fn sweep(from: u64, to: u64) -> Vec<String> {
    // SBS_SWEEP_CONTROL=ecu (or a built-in circuit): the runs on it instead;
    // SBS_SWEEP_RAMPS=1: with speed ramps
    let control = std::env::var("SBS_SWEEP_CONTROL").ok();
    let ramps = std::env::var_os("SBS_SWEEP_RAMPS").is_some();
    let results = on_two_workers((to - from) as usize, |k| {
        sweep_check(from + k as u64, control.as_deref(), ramps)
    });
    let mut bad = vec![];
    for (b, line) in results {
        println!("{line}");
        bad.extend(b);
    }
    bad
}

#[test]
fn a_motor_the_ecu_switches_off_is_not_shorted_so_its_edges_stay_on_the_reference() {
    // Generated runs 38 and 39 on the ECU fail over to the auxiliary circuit and stop
    // its motor. While the plant took the drive's 0 V for a short across the armature,
    // the braking current (−41 A, decaying) fell through the trace's 0.5 A "on"
    // threshold 2–5 ms apart in the adaptive run and the reference; the circuit opens
    // now and carries nothing from the tick the ECU stops the motor.
    let bad: Vec<String> = [38, 39]
        .into_iter()
        .flat_map(|i| sweep_check(i, Some("ecu"), false).0)
        .collect();
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn the_ecu_s_quiet_stretches_keep_generated_runs_bit_for_bit_with_the_fixed_step() {
    // The ECU promises quiet only when settled (sbs-ecu `Ecu::settled_at`: no drive,
    // every timer unarmed or past the longest time it is compared with) and when its
    // last step left its state as it found it. With the fixed step the fast-forward
    // skips only the controller's steps, so a promise broken anywhere (a timer left
    // out, a state that still moves) is a row that differs from the tick-by-tick run.
    // 40 generated runs by default (lever moves, faults, engine stops), SBS_SWEEP_RUNS
    // for more; each with the engine stopped and started again and the main supply
    // dropped and back, at seeded times, for the timers those arm (the engine's start
    // grace, the under-voltage's detection and failover); the odd runs on the tractor
    // with a main-line pressure transducer and no WAS (the pressure-loss timer: the WAS
    // would keep the ECU from settling).
    let n = std::env::var("SBS_SWEEP_RUNS").map_or(40, |v| v.parse().expect("a number of runs"));
    let results = on_two_workers(n, |i| {
        use rand::{rngs::ChaCha8Rng, RngExt as _, SeedableRng};
        let mut sc = generated_scenario(i as u64, true, false);
        let mut rng = ChaCha8Rng::seed_from_u64(0xec0_0017 + i as u64);
        let mut at = |from: f64, to: f64| (rng.random_range(from..to) * 1000.0f64).round() / 1000.0;
        let (engine_off, supply_off) = (at(0.5, 3.0), at(0.5, 4.0));
        let (engine_on, supply_on) = (engine_off + at(0.05, 1.5), supply_off + at(0.01, 0.8));
        let set = |t_s, engine, supply| sbs_sim::scenario::SetEvent {
            t_s,
            engine,
            supply,
            aux_supply: None,
        };
        sc.set.extend([
            set(engine_off, Some(false), None),
            set(engine_on, Some(true), None),
            set(supply_off, None, Some(false)),
            set(supply_on, None, Some(true)),
        ]);
        sc.set.sort_by(|x, y| x.t_s.total_cmp(&y.t_s));
        let mut p = prepare(&sc, None, Some("ecu")).expect("prepares");
        if i % 2 == 1 {
            p.plant.sensors.main_pressure_sensor = sbs_hydraulics::params::PressureSensorKind::Transducer;
            let sys = p.system(Steps::default()).expect("builds");
            assert!(
                sys.controller_inputs().main_pressure.is_some(),
                "the transducer is read"
            );
        }
        let run = |skip_quiet| {
            p.run(
                Steps {
                    skip_quiet,
                    ..Steps::default()
                },
                |_| {},
            )
            .expect("runs")
        };
        let (a, b) = (run(false), run(true));
        let first_difference = a.rows.iter().zip(b.rows.iter()).position(|(x, y)| x != y);
        (
            first_difference.map(|k| format!("sweep-{i}: row {k} differs")),
            b.integration.ticks_skipped,
        )
    });
    let bad: Vec<String> = results.iter().filter_map(|(d, _)| d.clone()).collect();
    let skipped: u64 = results.iter().map(|(_, s)| s).sum();
    assert!(bad.is_empty(), "{bad:#?}");
    assert!(
        skipped > 10 * n as u64 * 100,
        "the runs have quiet stretches: {skipped} ticks skipped in {n} runs"
    );
}

#[test]
fn generated_runs_beyond_the_built_ins_stay_on_the_reference() {
    // 100 runs by default (the file's tests about 22 s of the debug build on two threads);
    // SBS_SWEEP_RUNS=300 runs the 300 the plant's kinks were found and checked on
    let n = std::env::var("SBS_SWEEP_RUNS").map_or(100, |v| v.parse().expect("a number of runs"));
    let bad = sweep(0, n);
    assert!(bad.is_empty(), "{bad:#?}");
}
