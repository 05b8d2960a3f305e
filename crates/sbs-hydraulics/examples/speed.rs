//! Quick timing of the plant alone: 10 s of a turn at 1e-4 s, best of N runs.
//! `cargo run --release -p sbs-hydraulics --example speed [dt_s]` (default 1e-4).
use sbs_hydraulics::{Plant, PlantParams};
use std::time::Instant;

#[path = "../benches/common/scenario.rs"]
mod scenario;

fn main() {
    let dt: f64 = std::env::args()
        .nth(1)
        .map_or(1e-4, |a| a.parse().expect("dt in s"));
    let n = (10.0 / dt).round() as u32;
    let mut best = f64::INFINITY;
    // One pass in a debug build (CI runs every example); timings need --release.
    let runs = if cfg!(debug_assertions) { 1 } else { 30 };
    for _ in 0..runs {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        let t0 = Instant::now();
        for i in 0..n {
            let u = scenario::turn_inputs(i as f64 * dt);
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
