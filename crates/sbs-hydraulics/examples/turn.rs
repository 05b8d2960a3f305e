//! Print a trace of the default plant: 1.2 s left with SA energised, hold, return.
//! `cargo run -p sbs-hydraulics --example turn`
use sbs_hydraulics::{Plant, PlantInputs, PlantParams, BAR, L_PER_MIN};

fn main() {
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let dt = 1e-4;
    let mut t60 = None;
    println!("t_s  s_mm  delta_deg  pP_bar  pA_bar  pB_bar  q_pump_lpm  q_relief_lpm  q_A_lpm  spool");
    for i in 0..30_000u32 {
        let t = i as f64 * dt;
        let (sa, sb) = if t < 1.2 {
            (1.25, 0.0)
        } else if t < 2.0 {
            (0.0, 0.0)
        } else {
            (0.0, 1.25)
        };
        let u = PlantInputs {
            sa_current_a: sa,
            sb_current_a: sb,
            engine_speed_rpm: 2000.0,
            ..PlantInputs::default()
        };
        plant.step(dt, &u);
        let o = plant.outputs();
        if t60.is_none() && o.wheel_angle_mean_rad.to_degrees() >= 60.0 {
            t60 = Some(o.time_s);
        }
        if i % 1000 == 999 || i < 500 && i % 50 == 49 {
            println!(
                "{:.3} {:7.2} {:7.2} {:7.2} {:7.2} {:7.2} {:6.3} {:6.3} {:6.3} {:5.2}",
                o.time_s,
                o.cylinder_position_m * 1e3,
                o.wheel_angle_mean_rad.to_degrees(),
                o.pump_pressure_pa / BAR,
                o.chamber_a_pa / BAR,
                o.chamber_b_pa / BAR,
                o.pump_flow_m3_per_s / L_PER_MIN,
                o.relief_flow_m3_per_s / L_PER_MIN,
                o.flow_into_a_m3_per_s / L_PER_MIN,
                o.main_spool
            );
        }
    }
    println!(
        "60 deg reached at {t60:?} s; ledger residual {:e} m3",
        plant.volumes().residual_m3()
    );
}
