//! The whole system (Fig 5 circuit, Fig 8 auxiliary circuit, plant, vehicle) on a 10 s
//! turn-and-return, with the fixed 0.1 ms plant step, with the adaptive solver, and
//! with the adaptive solver fast-forwarding the quiet stretches; the target
//! is at least 1,000× real time on one core. And the built-in 60 s `mixed-60s`
//! (issue 17 item 4: ≥ 10,000× asked), both solvers, timed as `sbs simulate`'s
//! `realtime_factor` times it (`Prepared::run`: the run, every 1 ms row recorded, the
//! summary; not the files). And `mixed-60s` on the software ECU, stepped tick by tick
//! and running ahead while it is settled (`_ecu`, `_ecu_skip`).
//!
//! Run: `cargo bench -p sbs-sim --bench system`
use criterion::{criterion_group, criterion_main, Criterion};
use sbs_sim::runner::prepare;
use sbs_sim::system::{PlantSolver, Steps};
use sbs_sim::Scenario;
use std::hint::black_box;

const SCENARIO: &str = include_str!("turn-and-return-10s.toml");

fn bench(c: &mut Criterion) {
    let scenario = Scenario::parse(SCENARIO, "bench").unwrap();
    let turn = prepare(&scenario, None, None).unwrap();
    let mixed = prepare(&Scenario::load("mixed-60s").unwrap(), None, None).unwrap();
    let mixed_ecu = prepare(&Scenario::load("mixed-60s").unwrap(), None, Some("ecu")).unwrap();
    let mut g = c.benchmark_group("system");
    g.sample_size(20);
    let adaptive = PlantSolver::adaptive(sbs_sim::system::DEFAULT_SOLVER_RTOL);
    // the adaptive solver alone, and with the quiet stretches fast-forwarded
    // (Steps::skip_quiet, docs/performance.md)
    for (name, prepared, solver, skip_quiet) in [
        ("turn_and_return_10s", &turn, PlantSolver::Fixed, false),
        ("turn_and_return_10s_adaptive", &turn, adaptive, false),
        ("turn_and_return_10s_adaptive_skip", &turn, adaptive, true),
        ("mixed_60s", &mixed, PlantSolver::Fixed, false),
        ("mixed_60s_adaptive", &mixed, adaptive, false),
        ("mixed_60s_adaptive_skip", &mixed, adaptive, true),
        ("mixed_60s_ecu_adaptive", &mixed_ecu, adaptive, false),
        ("mixed_60s_ecu_adaptive_skip", &mixed_ecu, adaptive, true),
    ] {
        let steps = Steps {
            solver,
            skip_quiet,
            ..Steps::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    prepared
                        .run(steps, |_| {})
                        .expect("the benchmark runs stay sane")
                        .summary
                        .final_wheel_angle_deg,
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
