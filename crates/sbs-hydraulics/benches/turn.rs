//! Plant alone stepping 10 s of turns (left, hold, right, ...) at 1e-4 s and 2e-4 s,
//! inputs held per 1 ms tick as in the co-simulation; and at 1e-4 s with inputs
//! evaluated before every step (the input function's cost included). And the
//! adaptive integrator's two methods over the same turn with the inputs held per
//! 50 ms window (so that the steps are the integrators' own, as in a quiet
//! stretch), at the co-simulation's rtol 3e-3: the linearly implicit Euler with
//! Richardson extrapolation (1.7e-4 of the peak angle off a 1e-5 s run) and the
//! Rosenbrock-W method ROS34PW2 (6.9e-5 off; test
//! `the_rosenbrock_method_follows_the_turn_in_fewer_steps_and_keeps_the_oil_ledger`),
//! and each at the tolerance where both are about 1.6e-4 off.
use criterion::{criterion_group, criterion_main, Criterion};
use sbs_hydraulics::{Adaptive, AdaptiveMethod, AdaptiveTolerances, Plant, PlantParams};
use std::hint::black_box;

#[path = "common/scenario.rs"]
mod scenario;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant");
    g.sample_size(20);
    let fresh = || Plant::new(PlantParams::default()).unwrap();
    g.bench_function("10s_turn_dt1e-4", |b| {
        b.iter(|| black_box(scenario::ten_seconds_by_ticks(&mut fresh(), 1e-4)))
    });
    g.bench_function("10s_turn_dt2e-4", |b| {
        b.iter(|| black_box(scenario::ten_seconds_by_ticks(&mut fresh(), 2e-4)))
    });
    g.bench_function("10s_turn_dt1e-4_inputs_every_step", |b| {
        b.iter(|| black_box(scenario::ten_seconds_by_steps(&mut fresh(), 1e-4)))
    });
    // and each at the tolerance where the two come out about as close to the fine
    // run (1.6e-4 of the peak angle: the extrapolated Euler step at 1e-3, ROS34PW2
    // at 1e-2; rodas3_probe's table)
    let runs = [
        (
            "10s_turn_adaptive_richardson_50ms_windows",
            AdaptiveMethod::Richardson,
            3e-3,
        ),
        (
            "10s_turn_adaptive_ros34pw2_50ms_windows",
            AdaptiveMethod::Ros34pw2,
            3e-3,
        ),
        (
            "10s_turn_adaptive_richardson_rtol1e-3_50ms_windows",
            AdaptiveMethod::Richardson,
            1e-3,
        ),
        (
            "10s_turn_adaptive_ros34pw2_rtol1e-2_50ms_windows",
            AdaptiveMethod::Ros34pw2,
            1e-2,
        ),
    ];
    for (name, method, rtol) in runs {
        let tol = AdaptiveTolerances {
            rtol,
            atol_scale: rtol / AdaptiveTolerances::default().rtol,
            method,
            ..AdaptiveTolerances::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut plant = fresh();
                let mut ad = Adaptive::new(tol);
                for k in 0..200 {
                    ad.advance(&mut plant, 0.05, &scenario::turn_inputs(k as f64 * 0.05));
                }
                black_box(plant.state().rod_position_m)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
