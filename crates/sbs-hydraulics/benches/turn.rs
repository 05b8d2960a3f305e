//! Plant alone stepping 10 s of turns (left, hold, right, ...) at 1e-4 s and 2e-4 s.
use criterion::{criterion_group, criterion_main, Criterion};
use sbs_hydraulics::{Plant, PlantInputs, PlantParams};
use std::hint::black_box;

fn ten_seconds_of_turn(dt: f64) -> f64 {
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let n = (10.0 / dt).round() as u32;
    let mut acc = 0.0;
    for i in 0..n {
        let t = i as f64 * dt;
        // Left for 1 s, hold 2 s, back right 1 s, hold, then right turn and back.
        let (sa, sb) = match t {
            t if t < 1.0 => (1.25, 0.0),
            t if t < 3.0 => (0.0, 0.0),
            t if t < 4.0 => (0.0, 1.25),
            t if t < 5.0 => (0.0, 0.0),
            t if t < 6.0 => (0.0, 1.25),
            t if t < 8.0 => (0.0, 0.0),
            t if t < 9.0 => (1.25, 0.0),
            _ => (0.0, 0.0),
        };
        let u = PlantInputs {
            sa_current_a: sa,
            sb_current_a: sb,
            engine_speed_rpm: 2000.0,
            vehicle_speed_m_per_s: 1.5,
            ..PlantInputs::default()
        };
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
