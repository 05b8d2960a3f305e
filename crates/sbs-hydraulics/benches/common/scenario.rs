//! The benchmark's turn, shared by `benches/turn.rs` and `examples/speed.rs`.
use sbs_hydraulics::PlantInputs;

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
