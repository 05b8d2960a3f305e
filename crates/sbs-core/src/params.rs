//! Vehicle parameters for the steering-effort analysis, in SI units.
//!
//! The defaults are the paper's Massey-Ferguson 135 (section NUMERICAL ANALYSES).
//! Config files use practical units with the unit in the key name
//! (`wheel_angle_deg`); the conversion to these SI structs happens in `sbs-config`.

/// The steered axle and its load (paper Eqs 1–3, Fig 12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axle {
    /// W, weight on the steered axle, N. Paper: 9813.3 N.
    pub load_n: f64,
    /// B, tyre width, m. Paper: 0.15 m.
    pub tyre_width_m: f64,
    /// E, kingpin offset, m. Paper: 0.02 m.
    pub kingpin_offset_m: f64,
    /// u, tyre–road friction coefficient. Paper: 0.7 ("assumed 0.7 for more applications").
    pub tyre_road_friction: f64,
    /// r_K, kingpin arm length, m. Paper: 0.155 m.
    pub kingpin_arm_m: f64,
    /// m_K, mass of tie rod, kingpin arms and front wheels, kg. Paper: 40 kg.
    pub steered_mass_kg: f64,
    /// u_K, friction coefficient between pinion and rack (F_f = u_K·m_K·g). Paper: 0.6.
    pub rack_friction: f64,
}

/// The manoeuvre the analysis is done for: a turn of θ_W in t_W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manoeuvre {
    /// θ_W, front-wheel angle of the turn to the left or right, rad. Paper: 60°.
    pub wheel_angle_rad: f64,
    /// t_W, time of the turn, s. Paper: "must be accomplished in one second".
    pub turn_time_s: f64,
}

/// The mechanical rack-and-pinion steering (paper Figs 11, 12; Eqs 3–9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mechanical {
    /// r_P, pinion radius, m. Paper: 0.015 m.
    pub pinion_radius_m: f64,
    /// r_S, steering-wheel radius, m. Paper: 0.215 m.
    pub steering_wheel_radius_m: f64,
    /// m_S, steering-wheel mass (treated as a ring, I = m·r²), kg. Paper: 2 kg.
    pub steering_wheel_mass_kg: f64,
    /// m_C, steering-column mass (treated as a solid cylinder, I = ½·m·r²), kg. Paper: 1.47 kg.
    pub column_mass_kg: f64,
    /// r_C, steering-column radius, m. Paper: 0.013 m.
    pub column_radius_m: f64,
}

/// The hydraulic power steering (paper Fig 13; Eqs 10–12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerSteering {
    /// K_v, torsion-bar stiffness of the rotary valve, N·m/rad. Paper, after Proca and Keyhani (1998): 1.843.
    pub torsion_bar_stiffness_nm_per_rad: f64,
    /// Δθ, torsion-bar twist during the turn, rad. Paper: the range is ±0.06 rad; the maximum is used.
    pub torsion_bar_twist_rad: f64,
    /// Steering-wheel turns from hard left to hard right on a hydrostatic steering unit.
    /// Paper, RESULTS: "the steering wheel rotates about 4 revolutions". Used for Fig 21.
    pub lock_to_lock_turns: f64,
}

/// The steer-by-switch lever and push-button switch (paper Fig 14; Eqs 13–18).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchLever {
    /// r_l, lever radius (pivot to switch), m. Paper: 0.1 m.
    pub lever_radius_m: f64,
    /// Maximum displacement at the switch, m. Paper: "the maximum displacement of the lever is 10 mm".
    pub lever_travel_m: f64,
    /// m, lever mass, kg. Paper: 0.12 kg.
    pub lever_mass_kg: f64,
    /// D, lever (rod) diameter, m. Paper: 0.01 m.
    pub lever_diameter_m: f64,
    /// L, lever length, m. Not printed in the paper; 0.2 m reproduces its I_l = 0.0004 kg·m².
    pub lever_length_m: f64,
    /// K, push-button spring constant, N/m. Paper: 1000 N/m.
    pub switch_spring_n_per_m: f64,
    /// Time to press the switch through its travel, s. Paper: t = 1 s.
    pub press_time_s: f64,
}

/// Everything the steering-effort analysis needs about a vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleParams {
    /// Steered axle and its load.
    pub axle: Axle,
    /// The turn analysed.
    pub manoeuvre: Manoeuvre,
    /// Mechanical steering data.
    pub mechanical: Mechanical,
    /// Power steering data.
    pub power_steering: PowerSteering,
    /// Steer-by-switch lever data.
    pub switch_lever: SwitchLever,
}

impl VehicleParams {
    /// The paper's Massey-Ferguson 135 (section NUMERICAL ANALYSES), the built-in default.
    pub const MF135: VehicleParams = VehicleParams {
        axle: Axle {
            load_n: 9813.3,
            tyre_width_m: 0.15,
            kingpin_offset_m: 0.02,
            tyre_road_friction: 0.7,
            kingpin_arm_m: 0.155,
            steered_mass_kg: 40.0,
            rack_friction: 0.6,
        },
        manoeuvre: Manoeuvre {
            wheel_angle_rad: 60.0 * core::f64::consts::PI / 180.0,
            turn_time_s: 1.0,
        },
        mechanical: Mechanical {
            pinion_radius_m: 0.015,
            steering_wheel_radius_m: 0.215,
            steering_wheel_mass_kg: 2.0,
            column_mass_kg: 1.47,
            column_radius_m: 0.013,
        },
        power_steering: PowerSteering {
            torsion_bar_stiffness_nm_per_rad: 1.843,
            torsion_bar_twist_rad: 0.06,
            lock_to_lock_turns: 4.0,
        },
        switch_lever: SwitchLever {
            lever_radius_m: 0.1,
            lever_travel_m: 0.01,
            lever_mass_kg: 0.12,
            lever_diameter_m: 0.01,
            lever_length_m: 0.2,
            switch_spring_n_per_m: 1000.0,
            press_time_s: 1.0,
        },
    };
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self::MF135
    }
}
