//! The numbers the paper prints in NUMERICAL ANALYSES for its Massey-Ferguson 135,
//! and the known cause of each deviation from the exact computation.
//!
//! Only results the paper prints are listed (not terms that appear inside one of its
//! sums). `docs/paper-notes.md` gives the full computation behind every note.

/// A quantity the paper prints, with its value and, where the computed value
/// differs, the cause.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperValue {
    /// System: `axle`, `mechanical`, `power_steering` or `steer_by_switch`.
    pub system: &'static str,
    /// Quantity key, as in the analysis JSON (`kingpin_torque_nm`, …).
    pub quantity: &'static str,
    /// The value as printed.
    pub value: f64,
    /// Why the exact computation differs, if it does; `None` where they agree.
    pub note: Option<Note>,
}

/// Known causes of deviation between the paper's numbers and the exact computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Note {
    /// θ̇_W = π/3 rad/s = 1.0472 is printed rounded to 1.04.
    RoundedWheelRate,
    /// T_W = 388.37 N·m does not follow from Eq 1 with the printed inputs (389.35 N·m).
    KingpinTorque,
    /// I_s printed rounded to 0.092 kg·m² (exact 0.092574).
    RoundedWheelInertia,
    /// The printed mechanical T_d leaves out Eq 7's inertia term I_s·θ̈_s.
    MechanicalTorqueOmitsInertia,
    /// F_d = 163.33 N does not follow from Eq 6 (≈197 N).
    DriverForceNotReproducible,
    /// I_l needs the lever length, which the paper does not print (0.2 m gives 0.0004).
    LeverLengthNotPrinted,
    /// The power-steering numbers use the rounded I_s and θ̈_s (but, unlike the
    /// mechanical T_d, do include the inertia term).
    PowerSteeringRounded,
}

impl Note {
    /// Every note, in footnote order.
    pub const ALL: [Note; 7] = [
        Note::RoundedWheelRate,
        Note::KingpinTorque,
        Note::RoundedWheelInertia,
        Note::MechanicalTorqueOmitsInertia,
        Note::DriverForceNotReproducible,
        Note::LeverLengthNotPrinted,
        Note::PowerSteeringRounded,
    ];

    /// One-line explanation for a table footnote.
    pub fn text(self) -> &'static str {
        match self {
            Note::RoundedWheelRate => {
                "the paper rounds θ̇_W = θ_W/t_W = π/3 = 1.0472 rad/s to 1.04 (−0.69 %); every rate, acceleration and power after it inherits the rounding"
            }
            Note::KingpinTorque => {
                "Eq 1 with the printed W, u, B, E gives 389.35 N·m; the printed 388.37 N·m does not follow (F_W = 388.37/0.155 inherits it)"
            }
            Note::RoundedWheelInertia => "I_s is printed rounded to 0.092 kg·m² (exact 0.092574)",
            Note::MechanicalTorqueOmitsInertia => {
                "the printed T_d = 41.2 N·m is the rack torque alone: Eq 7's inertia term I_s·θ̈_s (≈1.0 N·m) is left out, and the power inherits it"
            }
            Note::DriverForceNotReproducible => {
                "F_d = 163.33 N follows neither from Eq 6 (196.8 N) nor from the printed T_d (41.2/0.215 = 191.6 N)"
            }
            Note::LeverLengthNotPrinted => {
                "I_l needs the lever length, which is not printed; L = 0.2 m gives 0.00040075 kg·m², printed as 0.0004"
            }
            Note::PowerSteeringRounded => {
                "computed with the rounded I_s = 0.092 and θ̈_s = 10.74; unlike the mechanical T_d it includes the inertia term"
            }
        }
    }
}

/// The paper's printed values for the Massey-Ferguson 135.
pub const MF135_PRINTED: &[PaperValue] = &[
    PaperValue {
        system: "axle",
        quantity: "wheel_rate_rad_s",
        value: 1.04,
        note: Some(Note::RoundedWheelRate),
    },
    PaperValue {
        system: "axle",
        quantity: "kingpin_torque_nm",
        value: 388.37,
        note: Some(Note::KingpinTorque),
    },
    PaperValue {
        system: "axle",
        quantity: "wheel_force_n",
        value: 2505.6,
        note: Some(Note::KingpinTorque),
    },
    PaperValue {
        system: "axle",
        quantity: "rack_friction_n",
        value: 235.44,
        note: None,
    },
    PaperValue {
        system: "axle",
        quantity: "tie_rod_accel_m_s2",
        value: 0.16,
        note: Some(Note::RoundedWheelRate),
    },
    PaperValue {
        system: "axle",
        quantity: "inertia_force_n",
        value: 6.4,
        note: Some(Note::RoundedWheelRate),
    },
    PaperValue {
        system: "mechanical",
        quantity: "input_angle_rad",
        value: 10.74,
        note: Some(Note::RoundedWheelRate),
    },
    PaperValue {
        system: "mechanical",
        quantity: "input_rate_rad_s",
        value: 10.74,
        note: Some(Note::RoundedWheelRate),
    },
    PaperValue {
        system: "mechanical",
        quantity: "inertia_kg_m2",
        value: 0.092,
        note: Some(Note::RoundedWheelInertia),
    },
    PaperValue {
        system: "mechanical",
        quantity: "rack_torque_nm",
        value: 41.2,
        note: Some(Note::KingpinTorque),
    },
    PaperValue {
        system: "mechanical",
        quantity: "driver_torque_nm",
        value: 41.2,
        note: Some(Note::MechanicalTorqueOmitsInertia),
    },
    PaperValue {
        system: "mechanical",
        quantity: "driver_force_n",
        value: 163.33,
        note: Some(Note::DriverForceNotReproducible),
    },
    PaperValue {
        system: "mechanical",
        quantity: "driver_power_w",
        value: 442.5,
        note: Some(Note::MechanicalTorqueOmitsInertia),
    },
    PaperValue {
        system: "power_steering",
        quantity: "input_rate_rad_s",
        value: 10.74,
        note: Some(Note::RoundedWheelRate),
    },
    PaperValue {
        system: "power_steering",
        quantity: "driver_torque_nm",
        value: 1.1,
        note: Some(Note::PowerSteeringRounded),
    },
    PaperValue {
        system: "power_steering",
        quantity: "driver_power_w",
        value: 11.81,
        note: Some(Note::PowerSteeringRounded),
    },
    PaperValue {
        system: "steer_by_switch",
        quantity: "input_angle_rad",
        value: 0.1,
        note: None,
    },
    PaperValue {
        system: "steer_by_switch",
        quantity: "input_rate_rad_s",
        value: 0.1,
        note: None,
    },
    PaperValue {
        system: "steer_by_switch",
        quantity: "inertia_kg_m2",
        value: 0.0004,
        note: Some(Note::LeverLengthNotPrinted),
    },
    PaperValue {
        system: "steer_by_switch",
        quantity: "driver_torque_nm",
        value: 1.0,
        note: None,
    },
    PaperValue {
        system: "steer_by_switch",
        quantity: "driver_power_w",
        value: 0.1,
        note: None,
    },
];

/// The paper's printed value for `system`/`quantity`, if it prints one.
pub fn printed(system: &str, quantity: &str) -> Option<&'static PaperValue> {
    MF135_PRINTED
        .iter()
        .find(|v| v.system == system && v.quantity == quantity)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::effort::analyze;
    use crate::params::VehicleParams;

    /// Recomputing the paper's chain with its own rounded intermediates must land on
    /// its printed results: this pins the explanations given in the notes.
    #[test]
    fn paper_chain_with_its_rounded_intermediates_reproduces_its_numbers() {
        let rate: f64 = 1.04; // printed θ̇_W
        let tw: f64 = 388.37; // printed T_W
        let fw = tw / 0.155;
        assert!((fw - 2505.6).abs() < 0.05);
        let accel = 0.155 * rate;
        assert!((accel - 0.16).abs() < 0.005);
        let mass_accel: f64 = 40.0 * 0.16;
        let rack_torque = (235.44 + 2505.6 + mass_accel) * 0.015;
        assert!((rack_torque - 41.2).abs() < 0.05, "printed to one decimal");
        let rate_s = rate * 0.155 / 0.015;
        assert!((rate_s - 10.74).abs() < 0.01);
        assert!((41.2_f64 * 10.74 - 442.5).abs() < 0.05);
        let ps: f64 = 1.843 * 0.06 + 0.092 * 10.74;
        assert!((ps - 1.1).abs() < 0.005);
        assert!((1.1_f64 * 10.74 - 11.81).abs() < 0.01);
    }

    #[test]
    fn agreeing_values_have_no_note_and_deviating_ones_do() {
        let a = analyze(&VehicleParams::MF135);
        let exact = |s: &str, q: &str| -> f64 {
            match (s, q) {
                ("axle", "rack_friction_n") => a.axle.rack_friction_n,
                ("steer_by_switch", "input_angle_rad") => a.steer_by_switch.input_angle_rad,
                ("steer_by_switch", "input_rate_rad_s") => a.steer_by_switch.input_rate_rad_s,
                ("steer_by_switch", "driver_torque_nm") => a.steer_by_switch.driver_torque_nm,
                ("steer_by_switch", "driver_power_w") => a.steer_by_switch.driver_power_w,
                _ => f64::NAN,
            }
        };
        for v in MF135_PRINTED.iter().filter(|v| v.note.is_none()) {
            let e = exact(v.system, v.quantity);
            assert!(
                ((e - v.value) / v.value).abs() < 1e-3,
                "{}.{}: {e} vs {}",
                v.system,
                v.quantity,
                v.value
            );
        }
    }

    #[test]
    fn lookup_finds_printed_values() {
        assert_eq!(printed("axle", "kingpin_torque_nm").unwrap().value, 388.37);
        assert!(printed("axle", "no_such_quantity").is_none());
    }
}
