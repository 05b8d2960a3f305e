//! Plant alone stepping 10 s of turns (left, hold, right, ...) at 1e-4 s and 2e-4 s,
//! inputs held per 1 ms tick as in the co-simulation; and at 1e-4 s with inputs
//! evaluated before every step (the input function's cost included).
use criterion::{criterion_group, criterion_main, Criterion};
use sbs_hydraulics::{Plant, PlantParams};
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
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
