//! Steering-effort analysis of the paper (MODELING OF THE STEERING SYSTEM and
//! NUMERICAL ANALYSES, Eqs 1–18), at full precision from the inputs.
//!
//! The paper rounds intermediate values (θ̇_W = 1.04 rad/s, I_s = 0.092 kg·m², …) and
//! drops a term in places; nothing here is rounded. `docs/paper-notes.md` sets the
//! paper's printed numbers beside these and explains each difference.
//!
//! Kinematics of the analysed turn, as the issue and the paper's numbers define them:
//! the rate θ̇_W = θ_W / t_W is reached within t_W, so the nominal angular
//! acceleration is θ̈_W = θ̇_W / t_W (for t_W = 1 s the paper's numbers coincide:
//! it writes a_K = r_K·θ̇_W "= 0.16").

use crate::params::VehicleParams;
use crate::GRAVITY_M_S2;

/// Loads at the steered axle for the analysed turn (paper Eqs 1–3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxleLoads {
    /// θ̇_W = θ_W / t_W, rad/s.
    pub wheel_rate_rad_s: f64,
    /// θ̈_W = θ̇_W / t_W, rad/s².
    pub wheel_accel_rad_s2: f64,
    /// T_W = W·u·sqrt(B²/8 + E²), kingpin torque, N·m (Eq 1; the form Eq 2 and the paper's number use).
    pub kingpin_torque_nm: f64,
    /// F_W = T_W / r_K, force needed at the kingpin arm, N (Eq 2 as the text uses it).
    pub wheel_force_n: f64,
    /// F_f = u_K·m_K·g, friction force on pinion and rack, N.
    pub rack_friction_n: f64,
    /// a = r_K·θ̈_W, acceleration of the tie rod, m/s².
    pub tie_rod_accel_m_s2: f64,
    /// m_K·a, inertia force of the steered mass, N.
    pub inertia_force_n: f64,
}

/// Driver effort with a mechanical rack-and-pinion steering (paper Eqs 3–9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MechanicalEffort {
    /// θ_s = θ_W·r_K/r_P, steering-wheel angle for the turn, rad.
    pub input_angle_rad: f64,
    /// θ̇_s = θ̇_W·r_K/r_P, steering-wheel rate, rad/s.
    pub input_rate_rad_s: f64,
    /// θ̈_s = θ̇_s / t_W, steering-wheel acceleration, rad/s².
    pub input_accel_rad_s2: f64,
    /// I_s = m_S·r_S² + ½·m_C·r_C², steering wheel and column inertia, kg·m².
    pub inertia_kg_m2: f64,
    /// (F_f + F_W + m_K·a)·r_P, pinion torque (Eq 4), N·m.
    pub rack_torque_nm: f64,
    /// I_s·θ̈_s, N·m.
    pub inertia_torque_nm: f64,
    /// T_d, driver torque (Eq 7), N·m.
    pub driver_torque_nm: f64,
    /// F_d = T_d / r_S, driver force at the rim (Eq 6), N.
    pub driver_force_n: f64,
    /// P = T_d·θ̇_s, driver power (Eq 9), W.
    pub driver_power_w: f64,
    /// U = T_d·θ_s, driver work for the turn (Eq 8), J.
    pub driver_work_j: f64,
}

/// Driver effort with hydraulic power steering (paper Eqs 10–11).
///
/// As in the paper, the steering wheel, column and rack-and-pinion ratio are those of
/// the mechanical system ("assuming that the specifications of the steering wheel
/// resemble to the mechanical system").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerSteeringEffort {
    /// θ̇_s, steering-wheel rate (same ratio as the mechanical system), rad/s.
    pub input_rate_rad_s: f64,
    /// K_v·Δθ, torque to twist the torsion bar, N·m.
    pub torsion_torque_nm: f64,
    /// I_s·θ̈_s, N·m.
    pub inertia_torque_nm: f64,
    /// T_d (Eq 10), N·m.
    pub driver_torque_nm: f64,
    /// F_d = T_d / r_S (Eq 11), N.
    pub driver_force_n: f64,
    /// P = T_d·θ̇_s, W.
    pub driver_power_w: f64,
    /// U = T_d·θ_s (Eq 8 form), J.
    pub driver_work_j: f64,
}

/// Driver effort with steer-by-switch (paper Eqs 14–18).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchEffort {
    /// θ_l = travel / r_l, lever angle to press the switch fully, rad.
    pub input_angle_rad: f64,
    /// θ̇_l = θ_l / t_press, rad/s.
    pub input_rate_rad_s: f64,
    /// θ̈_l = θ̇_l / t_press, rad/s².
    pub input_accel_rad_s2: f64,
    /// I_l = ¼·m·(D/2)² + m·L²/12, lever inertia about its centre of mass, kg·m².
    pub inertia_kg_m2: f64,
    /// K·r_l²·θ_l, torque against the switch spring, N·m.
    pub spring_torque_nm: f64,
    /// I_l·θ̈_l, N·m.
    pub inertia_torque_nm: f64,
    /// T_d (Eq 16), N·m.
    pub driver_torque_nm: f64,
    /// F_d = T_d / r_l, N.
    pub driver_force_n: f64,
    /// P = T_d·θ̇_l (Eq 18), W.
    pub driver_power_w: f64,
    /// U = T_d·θ_l (Eq 8 form; Eq 17 as printed is not dimensionally a work), J.
    pub driver_work_j: f64,
}

/// The whole analysis for one vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffortAnalysis {
    /// Axle loads.
    pub axle: AxleLoads,
    /// Mechanical rack-and-pinion steering.
    pub mechanical: MechanicalEffort,
    /// Hydraulic power steering.
    pub power_steering: PowerSteeringEffort,
    /// Steer-by-switch.
    pub steer_by_switch: SwitchEffort,
}

/// Kingpin torque T_W = W·u·sqrt(B²/8 + E²), N·m (paper Eq 1).
///
/// Eq 1 is printed with (B/8)² under the root, Eq 2 with B²/8; the paper's number
/// (388.37 N·m) and the hydraulic-steering sizing guides use B²/8.
pub fn kingpin_torque_nm(p: &VehicleParams) -> f64 {
    let a = &p.axle;
    a.load_n
        * a.tyre_road_friction
        * libm::sqrt(a.tyre_width_m * a.tyre_width_m / 8.0 + a.kingpin_offset_m * a.kingpin_offset_m)
}

/// Axle loads for the turn (paper Eqs 1–3).
pub fn axle_loads(p: &VehicleParams) -> AxleLoads {
    let a = &p.axle;
    let m = &p.manoeuvre;
    let wheel_rate_rad_s = m.wheel_angle_rad / m.turn_time_s;
    let wheel_accel_rad_s2 = wheel_rate_rad_s / m.turn_time_s;
    let kingpin_torque_nm = kingpin_torque_nm(p);
    let tie_rod_accel_m_s2 = a.kingpin_arm_m * wheel_accel_rad_s2;
    AxleLoads {
        wheel_rate_rad_s,
        wheel_accel_rad_s2,
        kingpin_torque_nm,
        wheel_force_n: kingpin_torque_nm / a.kingpin_arm_m,
        rack_friction_n: a.rack_friction * a.steered_mass_kg * GRAVITY_M_S2,
        tie_rod_accel_m_s2,
        inertia_force_n: a.steered_mass_kg * tie_rod_accel_m_s2,
    }
}

/// Steering wheel and column inertia I_s = m_S·r_S² + ½·m_C·r_C², kg·m².
pub fn steering_wheel_inertia_kg_m2(p: &VehicleParams) -> f64 {
    let m = &p.mechanical;
    m.steering_wheel_mass_kg * m.steering_wheel_radius_m * m.steering_wheel_radius_m
        + 0.5 * m.column_mass_kg * m.column_radius_m * m.column_radius_m
}

/// Lever inertia about its centre of mass, I_l = ¼·m·(D/2)² + m·L²/12, kg·m²
/// (a solid rod of diameter D and length L about a transverse axis).
pub fn lever_inertia_kg_m2(p: &VehicleParams) -> f64 {
    let l = &p.switch_lever;
    let r = l.lever_diameter_m / 2.0;
    0.25 * l.lever_mass_kg * r * r + l.lever_mass_kg * l.lever_length_m * l.lever_length_m / 12.0
}

/// Steering-wheel to front-wheel ratio of the rack and pinion, r_K / r_P (θ_s = θ_W·r_K/r_P).
pub fn rack_and_pinion_ratio(p: &VehicleParams) -> f64 {
    p.axle.kingpin_arm_m / p.mechanical.pinion_radius_m
}

/// Steering-wheel to front-wheel ratio of a hydrostatic steering unit that makes
/// `lock_to_lock_turns` turns from hard left (θ_W) to hard right (−θ_W).
pub fn steering_unit_ratio(p: &VehicleParams) -> f64 {
    p.power_steering.lock_to_lock_turns * 2.0 * core::f64::consts::PI / (2.0 * p.manoeuvre.wheel_angle_rad)
}

/// Mechanical effort with the wheel force F_W given (Fig 19 varies it).
pub fn mechanical_effort_with_wheel_force(p: &VehicleParams, wheel_force_n: f64) -> MechanicalEffort {
    let axle = axle_loads(p);
    let ratio = rack_and_pinion_ratio(p);
    let input_angle_rad = p.manoeuvre.wheel_angle_rad * ratio;
    let input_rate_rad_s = axle.wheel_rate_rad_s * ratio;
    let input_accel_rad_s2 = input_rate_rad_s / p.manoeuvre.turn_time_s;
    let inertia_kg_m2 = steering_wheel_inertia_kg_m2(p);
    let rack_torque_nm =
        (axle.rack_friction_n + wheel_force_n + axle.inertia_force_n) * p.mechanical.pinion_radius_m;
    let inertia_torque_nm = inertia_kg_m2 * input_accel_rad_s2;
    let driver_torque_nm = rack_torque_nm + inertia_torque_nm;
    MechanicalEffort {
        input_angle_rad,
        input_rate_rad_s,
        input_accel_rad_s2,
        inertia_kg_m2,
        rack_torque_nm,
        inertia_torque_nm,
        driver_torque_nm,
        driver_force_n: driver_torque_nm / p.mechanical.steering_wheel_radius_m,
        driver_power_w: driver_torque_nm * input_rate_rad_s,
        driver_work_j: driver_torque_nm * input_angle_rad,
    }
}

/// Mechanical effort (paper Eqs 6–9).
pub fn mechanical_effort(p: &VehicleParams) -> MechanicalEffort {
    mechanical_effort_with_wheel_force(p, axle_loads(p).wheel_force_n)
}

/// Power-steering effort (paper Eqs 10–11).
pub fn power_steering_effort(p: &VehicleParams) -> PowerSteeringEffort {
    let mech = mechanical_effort(p);
    let torsion_torque_nm =
        p.power_steering.torsion_bar_stiffness_nm_per_rad * p.power_steering.torsion_bar_twist_rad;
    let inertia_torque_nm = mech.inertia_torque_nm;
    let driver_torque_nm = torsion_torque_nm + inertia_torque_nm;
    PowerSteeringEffort {
        input_rate_rad_s: mech.input_rate_rad_s,
        torsion_torque_nm,
        inertia_torque_nm,
        driver_torque_nm,
        driver_force_n: driver_torque_nm / p.mechanical.steering_wheel_radius_m,
        driver_power_w: driver_torque_nm * mech.input_rate_rad_s,
        driver_work_j: driver_torque_nm * mech.input_angle_rad,
    }
}

/// Steer-by-switch effort (paper Eqs 14–18).
pub fn switch_effort(p: &VehicleParams) -> SwitchEffort {
    let l = &p.switch_lever;
    let input_angle_rad = l.lever_travel_m / l.lever_radius_m;
    let input_rate_rad_s = input_angle_rad / l.press_time_s;
    let input_accel_rad_s2 = input_rate_rad_s / l.press_time_s;
    let inertia_kg_m2 = lever_inertia_kg_m2(p);
    let spring_torque_nm = l.switch_spring_n_per_m * l.lever_radius_m * l.lever_radius_m * input_angle_rad;
    let inertia_torque_nm = inertia_kg_m2 * input_accel_rad_s2;
    let driver_torque_nm = spring_torque_nm + inertia_torque_nm;
    SwitchEffort {
        input_angle_rad,
        input_rate_rad_s,
        input_accel_rad_s2,
        inertia_kg_m2,
        spring_torque_nm,
        inertia_torque_nm,
        driver_torque_nm,
        driver_force_n: driver_torque_nm / l.lever_radius_m,
        driver_power_w: driver_torque_nm * input_rate_rad_s,
        driver_work_j: driver_torque_nm * input_angle_rad,
    }
}

/// The whole analysis.
pub fn analyze(p: &VehicleParams) -> EffortAnalysis {
    EffortAnalysis {
        axle: axle_loads(p),
        mechanical: mechanical_effort(p),
        power_steering: power_steering_effort(p),
        steer_by_switch: switch_effort(p),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    const MF: VehicleParams = VehicleParams::MF135;

    #[test]
    fn eq1_kingpin_torque_by_hand() {
        // 9813.3 · 0.7 · sqrt(0.15²/8 + 0.02²) = 6869.31 · sqrt(0.0032125)
        let by_hand = 6869.31 * 0.003_212_5_f64.sqrt();
        assert!(close(kingpin_torque_nm(&MF), by_hand, 1e-12));
        assert!(close(by_hand, 389.345_07, 1e-7));
    }

    #[test]
    fn axle_loads_by_hand() {
        let a = axle_loads(&MF);
        let rate = core::f64::consts::PI / 3.0;
        assert!(close(a.wheel_rate_rad_s, rate, 1e-15));
        assert!(close(a.wheel_accel_rad_s2, rate, 1e-15));
        assert!(close(a.wheel_force_n, kingpin_torque_nm(&MF) / 0.155, 1e-15));
        assert!(close(a.rack_friction_n, 235.44, 1e-12));
        assert!(close(a.inertia_force_n, 40.0 * 0.155 * rate, 1e-12));
    }

    #[test]
    fn wheel_acceleration_scales_with_turn_time_squared() {
        let mut p = MF;
        p.manoeuvre.turn_time_s = 2.0;
        let a = axle_loads(&p);
        assert!(close(a.wheel_rate_rad_s, core::f64::consts::PI / 6.0, 1e-15));
        assert!(close(a.wheel_accel_rad_s2, core::f64::consts::PI / 12.0, 1e-15));
    }

    #[test]
    fn inertias_by_hand() {
        assert!(close(
            steering_wheel_inertia_kg_m2(&MF),
            2.0 * 0.046225 + 0.5 * 1.47 * 0.000169,
            1e-12
        ));
        // ¼·0.12·0.005² + 0.12·0.2²/12 = 7.5e-7 + 4e-4
        assert!(close(lever_inertia_kg_m2(&MF), 4.0075e-4, 1e-12));
    }

    #[test]
    fn eq7_mechanical_torque_includes_inertia_term() {
        let m = mechanical_effort(&MF);
        let a = axle_loads(&MF);
        let rate_s = a.wheel_rate_rad_s * 0.155 / 0.015;
        let rack = (a.rack_friction_n + a.wheel_force_n + a.inertia_force_n) * 0.015;
        let inertia = steering_wheel_inertia_kg_m2(&MF) * rate_s;
        assert!(close(m.input_rate_rad_s, rate_s, 1e-12));
        assert!(close(m.rack_torque_nm, rack, 1e-12));
        assert!(close(m.driver_torque_nm, rack + inertia, 1e-12));
        assert!(close(m.driver_force_n, (rack + inertia) / 0.215, 1e-12));
        assert!(close(m.driver_power_w, (rack + inertia) * rate_s, 1e-12));
        // The check: F_d from Eq 6 is about 197 N, not the printed 163.33 N.
        assert!((m.driver_force_n - 197.0).abs() < 1.0, "{}", m.driver_force_n);
    }

    #[test]
    fn eq10_power_steering_by_hand() {
        let ps = power_steering_effort(&MF);
        let m = mechanical_effort(&MF);
        assert!(close(ps.torsion_torque_nm, 1.843 * 0.06, 1e-12));
        assert!(close(
            ps.driver_torque_nm,
            1.843 * 0.06 + m.inertia_torque_nm,
            1e-12
        ));
        assert!(close(
            ps.driver_power_w,
            ps.driver_torque_nm * m.input_rate_rad_s,
            1e-12
        ));
    }

    #[test]
    fn eq16_switch_by_hand() {
        let s = switch_effort(&MF);
        assert!(close(s.input_angle_rad, 0.1, 1e-12));
        assert!(close(s.input_rate_rad_s, 0.1, 1e-12));
        assert!(close(s.spring_torque_nm, 1000.0 * 0.01 * 0.1, 1e-12));
        assert!(close(s.inertia_torque_nm, 4.0075e-4 * 0.1, 1e-12));
        assert!(close(s.driver_torque_nm, 1.0 + 4.0075e-5, 1e-12));
        assert!(close(s.driver_force_n, (1.0 + 4.0075e-5) / 0.1, 1e-12));
        assert!(close(s.driver_power_w, (1.0 + 4.0075e-5) * 0.1, 1e-12));
    }

    #[test]
    fn switch_effort_does_not_depend_on_axle_load() {
        let mut heavy = MF;
        heavy.axle.load_n *= 10.0;
        assert_eq!(switch_effort(&heavy), switch_effort(&MF));
        assert!(mechanical_effort(&heavy).driver_force_n > 5.0 * mechanical_effort(&MF).driver_force_n);
    }

    #[test]
    fn steering_unit_ratio_gives_lock_to_lock_turns() {
        // hard left to hard right is 2·θ_W of wheel angle
        let turns =
            2.0 * MF.manoeuvre.wheel_angle_rad * steering_unit_ratio(&MF) / (2.0 * core::f64::consts::PI);
        assert!(close(turns, 4.0, 1e-12));
    }
}
