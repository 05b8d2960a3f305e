//! Plant alone stepping 10 s of turns (left, hold, right, ...) at 1e-4 s and 2e-4 s.
use criterion::{criterion_group, criterion_main, Criterion};
use sbs_hydraulics::{Plant, PlantParams};
use std::hint::black_box;

#[path = "common/scenario.rs"]
mod scenario;

fn ten_seconds_of_turn(dt: f64) -> f64 {
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let n = (10.0 / dt).round() as u32;
    let mut acc = 0.0;
    for i in 0..n {
        let u = scenario::turn_inputs(i as f64 * dt);
        plant.step(dt, black_box(&u));
        acc += plant.state().rod_position_m;
    }
    acc
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant");
    g.sample_size(20);
    g.bench_function("10s_turn_dt1e-4", |b| {
        b.iter(|| black_box(ten_seconds_of_turn(1e-4)))
    });
    g.bench_function("10s_turn_dt2e-4", |b| {
        b.iter(|| black_box(ten_seconds_of_turn(2e-4)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
