//! The benchmark's turn, shared by `benches/turn.rs` and `examples/speed.rs`.
use sbs_hydraulics::{Plant, PlantInputs};
use std::hint::black_box;

/// Inputs at time `t_s` of the 10 s benchmark: left 1 s, hold 2 s, right 1 s, hold
/// 1 s, right 1 s, hold 2 s, left 1 s, hold; engine at 2000 rpm, 1.5 m/s.
pub fn turn_inputs(t_s: f64) -> PlantInputs {
    let (sa, sb) = match t_s {
        t if t < 1.0 => (1.25, 0.0),
        t if t < 3.0 => (0.0, 0.0),
        t if t < 4.0 => (0.0, 1.25),
        t if t < 5.0 => (0.0, 0.0),
        t if t < 6.0 => (0.0, 1.25),
        t if t < 8.0 => (0.0, 0.0),
        t if t < 9.0 => (1.25, 0.0),
        _ => (0.0, 0.0),
    };
    PlantInputs {
        sa_current_a: sa,
        sb_current_a: sb,
        engine_speed_rpm: 2000.0,
        vehicle_speed_m_per_s: 1.5,
        ..PlantInputs::default()
    }
}

/// Length of one input tick, s: the co-simulation holds the plant's inputs for
/// one 1 ms circuit tick and steps the plant through it.
pub const TICK_S: f64 = 1e-3;

/// Step `plant` through the 10 s turn in steps of `dt_s`, the inputs taken once per
/// 1 ms tick as in the co-simulation (so the input function's cost stays out of
/// the plant's figure); returns the sum of the rod positions after each tick.
pub fn ten_seconds_by_ticks(plant: &mut Plant, dt_s: f64) -> f64 {
    let steps_per_tick = (TICK_S / dt_s).round() as u32;
    let ticks = (10.0 / TICK_S).round() as u32;
    let mut acc = 0.0;
    for k in 0..ticks {
        let u = turn_inputs(k as f64 * TICK_S);
        for _ in 0..steps_per_tick {
            plant.step(dt_s, black_box(&u));
        }
        acc += plant.state().rod_position_m;
    }
    acc
}

/// The same turn with the inputs evaluated before every step (the older harness:
/// its figure includes the input function).
pub fn ten_seconds_by_steps(plant: &mut Plant, dt_s: f64) -> f64 {
    let n = (10.0 / dt_s).round() as u32;
    let mut acc = 0.0;
    for i in 0..n {
        let u = turn_inputs(i as f64 * dt_s);
        plant.step(dt_s, black_box(&u));
        acc += plant.state().rod_position_m;
    }
    acc
}
