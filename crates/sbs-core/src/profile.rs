//! Motion profiles of a turn over time, and the driver's power along them
//! (paper Figs 15–18).
//!
//! The paper's table uses one nominal rate and acceleration for the whole turn
//! (θ̇ = θ/t, θ̈ = θ̇/t), which is not a motion any system can follow from rest to
//! rest. For the power-over-time figures the project uses one smooth rest-to-rest
//! profile for every system, the **cycloidal** profile
//!
//! θ(t) = Θ·(τ − sin(2πτ)/(2π)), τ = t/T,
//!
//! which covers exactly the angle Θ in the time T, starts and stops with zero rate
//! and zero acceleration, has mean rate Θ/T (the paper's θ̇) and peak rate 2Θ/T.
//! Its energy balance is exact: the inertia terms integrate to zero over the turn,
//! so the driver's work is the load torque times the angle (mechanical, power
//! steering) or the spring energy ½·K·r_l²·θ_l² (steer-by-switch).

use crate::effort::{axle_loads, lever_inertia_kg_m2, rack_and_pinion_ratio, steering_wheel_inertia_kg_m2};
use crate::params::VehicleParams;
use core::f64::consts::PI;

/// Angle, rate and acceleration at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Angle, rad.
    pub angle_rad: f64,
    /// Rate, rad/s.
    pub rate_rad_s: f64,
    /// Acceleration, rad/s².
    pub accel_rad_s2: f64,
}

/// Cycloidal rest-to-rest motion through `total_rad` in `duration_s`, evaluated at `t_s`.
/// Before 0 it is at rest at 0, after `duration_s` at rest at `total_rad`.
pub fn cycloidal(total_rad: f64, duration_s: f64, t_s: f64) -> Kinematics {
    if t_s <= 0.0 {
        return Kinematics {
            angle_rad: 0.0,
            rate_rad_s: 0.0,
            accel_rad_s2: 0.0,
        };
    }
    if t_s >= duration_s {
        return Kinematics {
            angle_rad: total_rad,
            rate_rad_s: 0.0,
            accel_rad_s2: 0.0,
        };
    }
    let tau = t_s / duration_s;
    let w = 2.0 * PI * tau;
    Kinematics {
        angle_rad: total_rad * (tau - libm::sin(w) / (2.0 * PI)),
        rate_rad_s: total_rad / duration_s * (1.0 - libm::cos(w)),
        accel_rad_s2: total_rad / (duration_s * duration_s) * 2.0 * PI * libm::sin(w),
    }
}

/// The driver's torque and power at one instant of the turn, for the three systems.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerSample {
    /// Time since the start of the turn, s.
    pub t_s: f64,
    /// Mechanical steering: driver torque (Eq 7 with the instantaneous acceleration), N·m.
    pub mechanical_torque_nm: f64,
    /// Mechanical steering: driver power, W.
    pub mechanical_power_w: f64,
    /// Power steering: driver torque (Eq 10), N·m.
    pub power_steering_torque_nm: f64,
    /// Power steering: driver power, W.
    pub power_steering_power_w: f64,
    /// Steer-by-switch: driver torque on the lever (Eq 16), N·m.
    pub switch_torque_nm: f64,
    /// Steer-by-switch: driver power, W.
    pub switch_power_w: f64,
}

/// Driver torque and power at `t_s` when the wheels follow the cycloidal profile
/// through θ_W in t_W and the lever the same profile through θ_l in t_press.
///
/// The resisting loads F_f and F_W oppose the motion with constant magnitude while
/// the wheels move (the rate is never negative on this profile); the steered mass
/// adds m_K·r_K·θ̈_W(t) and the steering wheel I_s·θ̈_s(t). The lever spring
/// resists with K·r_l²·θ_l(t), growing with the press.
pub fn power_at(p: &VehicleParams, t_s: f64) -> PowerSample {
    let loads = axle_loads(p);
    let ratio = rack_and_pinion_ratio(p);
    let wheel = cycloidal(p.manoeuvre.wheel_angle_rad, p.manoeuvre.turn_time_s, t_s);
    let moving = wheel.rate_rad_s > 0.0;
    let rate_s = wheel.rate_rad_s * ratio;
    let accel_s = wheel.accel_rad_s2 * ratio;
    let i_s = steering_wheel_inertia_kg_m2(p);

    let resisting_n = if moving {
        loads.rack_friction_n + loads.wheel_force_n
    } else {
        0.0
    };
    let mass_force_n = p.axle.steered_mass_kg * p.axle.kingpin_arm_m * wheel.accel_rad_s2;
    let mechanical_torque_nm = (resisting_n + mass_force_n) * p.mechanical.pinion_radius_m + i_s * accel_s;

    let twist_torque_nm = if moving {
        p.power_steering.torsion_bar_stiffness_nm_per_rad * p.power_steering.torsion_bar_twist_rad
    } else {
        0.0
    };
    let power_steering_torque_nm = twist_torque_nm + i_s * accel_s;

    let l = &p.switch_lever;
    let lever_total_rad = l.lever_travel_m / l.lever_radius_m;
    let lever = cycloidal(lever_total_rad, l.press_time_s, t_s);
    let switch_torque_nm = l.switch_spring_n_per_m * l.lever_radius_m * l.lever_radius_m * lever.angle_rad
        + lever_inertia_kg_m2(p) * lever.accel_rad_s2;

    PowerSample {
        t_s,
        mechanical_torque_nm,
        mechanical_power_w: mechanical_torque_nm * rate_s,
        power_steering_torque_nm,
        power_steering_power_w: power_steering_torque_nm * rate_s,
        switch_torque_nm,
        switch_power_w: switch_torque_nm * lever.rate_rad_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MF: VehicleParams = VehicleParams::MF135;

    /// Trapezoid-rule integral of `f` over [0, t_end] with `n` intervals.
    fn integrate(t_end: f64, n: usize, f: impl Fn(f64) -> f64) -> f64 {
        let h = t_end / n as f64;
        let mut sum = 0.5 * (f(0.0) + f(t_end));
        for k in 1..n {
            sum += f(k as f64 * h);
        }
        sum * h
    }

    #[test]
    fn cycloidal_covers_the_angle_and_rests_at_both_ends() {
        let k0 = cycloidal(2.0, 1.5, 0.0);
        let k1 = cycloidal(2.0, 1.5, 1.5);
        assert_eq!(k0.rate_rad_s, 0.0);
        assert_eq!(k1.angle_rad, 2.0);
        let mid = cycloidal(2.0, 1.5, 0.75);
        assert!((mid.angle_rad - 1.0).abs() < 1e-12);
        assert!(
            (mid.rate_rad_s - 2.0 * 2.0 / 1.5).abs() < 1e-12,
            "peak rate is 2Θ/T"
        );
        // rate is the derivative of angle
        let h = 1e-6;
        let d = (cycloidal(2.0, 1.5, 0.3 + h).angle_rad - cycloidal(2.0, 1.5, 0.3 - h).angle_rad) / (2.0 * h);
        assert!((d - cycloidal(2.0, 1.5, 0.3).rate_rad_s).abs() < 1e-6);
        // the mean rate is the paper's Θ/T
        let mean = integrate(1.5, 4000, |t| cycloidal(2.0, 1.5, t).rate_rad_s) / 1.5;
        assert!((mean - 2.0 / 1.5).abs() < 1e-9);
    }

    #[test]
    fn mechanical_work_is_load_times_angle_because_inertia_integrates_to_zero() {
        let loads = axle_loads(&MF);
        let ratio = rack_and_pinion_ratio(&MF);
        let work = integrate(1.0, 20_000, |t| power_at(&MF, t).mechanical_power_w);
        let expected = (loads.rack_friction_n + loads.wheel_force_n)
            * MF.mechanical.pinion_radius_m
            * MF.manoeuvre.wheel_angle_rad
            * ratio;
        assert!((work - expected).abs() < 1e-6 * expected, "{work} vs {expected}");
    }

    #[test]
    fn switch_work_is_spring_energy() {
        let l = &MF.switch_lever;
        let theta = l.lever_travel_m / l.lever_radius_m;
        let energy = 0.5 * l.switch_spring_n_per_m * l.lever_radius_m * l.lever_radius_m * theta * theta;
        let work = integrate(1.0, 20_000, |t| power_at(&MF, t).switch_power_w);
        assert!((work - energy).abs() < 1e-8, "{work} vs {energy}");
    }

    #[test]
    fn power_is_zero_outside_the_turn() {
        let s = power_at(&MF, 1.2);
        assert_eq!(s.mechanical_power_w, 0.0);
        assert_eq!(s.power_steering_power_w, 0.0);
        assert_eq!(s.switch_power_w, 0.0);
    }
}
