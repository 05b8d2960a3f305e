//! Quick timing of the plant alone: 10 s of a turn at 1e-4 s, best of N runs, the
//! inputs held per 1 ms tick (as in the co-simulation and `benches/turn.rs`).
//! `cargo run --release -p sbs-hydraulics --example speed [dt_s] [steps]`
//! (default 1e-4; `steps`: inputs evaluated before every step instead).
use sbs_hydraulics::{Plant, PlantParams};
use std::time::Instant;

#[path = "../benches/common/scenario.rs"]
mod scenario;

fn main() {
    let dt: f64 = std::env::args()
        .nth(1)
        .map_or(1e-4, |a| a.parse().expect("dt in s"));
    let every_step = std::env::args().nth(2).is_some_and(|a| a == "steps");
    let n = (10.0 / dt).round();
    let mut best = f64::INFINITY;
    // One pass in a debug build (CI runs every example); timings need --release.
    let runs = if cfg!(debug_assertions) { 1 } else { 30 };
    for _ in 0..runs {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        let t0 = Instant::now();
        std::hint::black_box(if every_step {
            scenario::ten_seconds_by_steps(&mut plant, dt)
        } else {
            scenario::ten_seconds_by_ticks(&mut plant, dt)
        });
        best = best.min(t0.elapsed().as_secs_f64());
    }
    println!(
        "dt {dt:e} s: best {:.3} ms per 10 s simulated = {:.0}x real time, {:.0} ns/step",
        best * 1e3,
        10.0 / best,
        best * 1e9 / n
    );
}
