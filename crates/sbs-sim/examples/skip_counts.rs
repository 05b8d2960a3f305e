//! The benchmark's 10 s turn-and-return once per configuration of the `system`
//! benchmark, with what the integration did: plant steps, evaluations, ticks skipped
//! and stretches rolled back (docs/performance.md, "Quiet stretches"). With an argument
//! (`fixed`, `adaptive`, `skip`) it runs only the configuration whose name contains it
//! (for `valgrind --tool=callgrind`); a second argument names a built-in scenario to
//! run instead (`skip_counts skip mixed-60s`, the benchmark's other run).
use sbs_sim::runner::prepare;
use sbs_sim::system::{PlantSolver, Steps};
use sbs_sim::Scenario;

const SCENARIO: &str = include_str!("../benches/turn-and-return-10s.toml");

fn main() {
    let scenario = match std::env::args().nth(2) {
        Some(name) => Scenario::load(&name).expect("a built-in scenario"),
        None => Scenario::parse(SCENARIO, "skip_counts").expect("the benchmark scenario parses"),
    };
    let prepared = prepare(&scenario, None, None).expect("the built-in parts fit");
    let adaptive = PlantSolver::adaptive(sbs_sim::system::DEFAULT_SOLVER_RTOL);
    let mut reference = None;
    let only = std::env::args().nth(1);
    for (name, solver, skip_quiet) in [
        ("fixed", PlantSolver::Fixed, false),
        ("adaptive", adaptive, false),
        ("adaptive + skip", adaptive, true),
    ] {
        if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
            continue;
        }
        let r = prepared
            .run(
                Steps {
                    solver,
                    skip_quiet,
                    ..Steps::default()
                },
                |_| {},
            )
            .expect("the turn stays sane");
        let i = r.integration;
        let dev = reference.as_ref().map(|rows: &Vec<sbs_sim::trace::TraceRow>| {
            rows.iter()
                .zip(&r.rows)
                .map(|(a, b)| (a.wheel_angle_deg - b.wheel_angle_deg).abs())
                .fold(0.0f64, f64::max)
        });
        println!(
            "{name}: {} steps, {} evaluations, {} rejected, {} ticks skipped in {} stretches, {} rolled back; centring error {:?}°; max |Δ wheel angle| against the adaptive run {:?}°",
            i.steps,
            i.plant_evaluations,
            i.rejected,
            i.ticks_skipped,
            i.stretches,
            i.stretches_rolled_back,
            r.summary.centring_error_deg,
            dev
        );
        if name == "adaptive" {
            reference = Some(r.rows.into_vec());
        }
    }
}
