//! Quick timing of the plant alone: 10 s of a turn at 1e-4 s, best of N runs.
//! `cargo run --release -p sbs-hydraulics --example speed [dt_s]` (default 1e-4).
use sbs_hydraulics::{Plant, PlantInputs, PlantParams};
use std::time::Instant;

fn main() {
    let dt: f64 = std::env::args()
        .nth(1)
        .map_or(1e-4, |a| a.parse().expect("dt in s"));
    let n = (10.0 / dt).round() as u32;
    let mut best = f64::INFINITY;
    for _ in 0..30 {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        let t0 = Instant::now();
        for i in 0..n {
            let t = i as f64 * dt;
            let sa = if t < 1.0 || (8.0..9.0).contains(&t) {
                1.25
            } else {
                0.0
            };
            let sb = if (3.0..4.0).contains(&t) || (5.0..6.0).contains(&t) {
                1.25
            } else {
                0.0
            };
            let u = PlantInputs {
                sa_current_a: sa,
                sb_current_a: sb,
                engine_speed_rpm: 2000.0,
                vehicle_speed_m_per_s: 1.5,
                ..PlantInputs::default()
            };
            plant.step(dt, std::hint::black_box(&u));
        }
        std::hint::black_box(plant.state());
        best = best.min(t0.elapsed().as_secs_f64());
    }
    println!(
        "dt {dt:e} s: best {:.3} ms per 10 s simulated = {:.0}x real time, {:.0} ns/step",
        best * 1e3,
        10.0 / best,
        best * 1e9 / n as f64
    );
}
