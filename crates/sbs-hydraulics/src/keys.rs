//! Vehicle-file keys of the plant (`[hydraulics]`, `[linkage]`, `[sensors]`,
//! `[vehicle]`, and the plant's use of `[axle]`), in practical units with the unit in
//! the key name, mapped to the SI fields of [`PlantParams`].
//!
//! [`PLANT_KEYS`] is the one table: key, unit, factor to SI, allowed range, meaning.
//! A loader reads the number for each key and calls [`PlantParams::set_number`]
//! (or [`PlantParams::set_choice`] for the choice keys), then
//! [`PlantParams::validate`] for the cross-field checks. The defaults of every key
//! are those of [`PlantParams::default`], read back with [`PlantParams::number`].

use crate::params::{
    CoilFreewheel, CylinderKind, LinkageKind, PlantParams, PressureSensorKind, ValveCentre, BAR, L_PER_MIN,
};
use core::f64::consts::PI;

/// One numeric key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantKey {
    /// Dotted key, `section.name_unit`.
    pub key: &'static str,
    /// Unit as shown to users.
    pub unit: &'static str,
    /// Multiply the file value by this to get SI.
    pub to_si: f64,
    /// Lower bound (file units) and whether it is allowed; `None` = unbounded.
    pub min: Option<(f64, bool)>,
    /// Upper bound (file units) and whether it is allowed; `None` = unbounded.
    pub max: Option<(f64, bool)>,
    /// Meaning, symbol and source.
    pub doc: &'static str,
}

impl PlantKey {
    /// Whether `x` (file units) is finite and in range.
    pub fn contains(&self, x: f64) -> bool {
        let lo = match self.min {
            Some((m, true)) => x >= m,
            Some((m, false)) => x > m,
            None => true,
        };
        let hi = match self.max {
            Some((m, true)) => x <= m,
            Some((m, false)) => x < m,
            None => true,
        };
        x.is_finite() && lo && hi
    }
}

/// A choice key (its value is one of `options`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantChoiceKey {
    /// Dotted key.
    pub key: &'static str,
    /// Allowed values, the default first.
    pub options: &'static [&'static str],
    /// Meaning.
    pub doc: &'static str,
}

/// The plant's sections: (name, meaning).
pub const PLANT_SECTIONS: &[(&str, &str)] = &[
    (
        "hydraulics",
        "pumps, valves, volumes and steering cylinder (paper Figs 2, 8, 9)",
    ),
    (
        "linkage",
        "cylinder to wheels, road load (paper Figs 1, 14, Eq 1)",
    ),
    (
        "sensors",
        "target ring and photo sensors P1, P2, P3 (paper Fig 2); the wheel-angle sensor and the main line's pressure signal, if fitted",
    ),
    ("vehicle", "kinematic single-track vehicle"),
];

/// The choice keys.
pub const PLANT_CHOICE_KEYS: &[PlantChoiceKey] = &[
    PlantChoiceKey {
        key: "hydraulics.cylinder_type",
        options: &["double_rod", "single_rod"],
        doc: "double rod (equal areas) or single rod (rod on the B side)",
    },
    PlantChoiceKey {
        key: "linkage.type",
        options: &["parallel", "trapezoid"],
        doc: "parallel: both wheels alike, s = r_K·sin δ (paper); trapezoid: Ackermann geometry",
    },
    PlantChoiceKey {
        key: "sensors.main_pressure_sensor",
        options: &["none", "switch", "transducer"],
        doc: "the main line's pressure signal to the controller: none (the paper's tractor), a pressure switch or a transducer",
    },
    PlantChoiceKey {
        key: "hydraulics.coil_freewheel",
        options: &["diode", "none"],
        doc: "what carries a valve coil's current at turn-off (DC): a freewheel diode (slow decay, τ = L/R) or none (clamped at coil_clamp_voltage_v, fast)",
    },
    PlantChoiceKey {
        key: "hydraulics.valve_centre",
        options: &["closed", "open", "tandem"],
        doc: "main valve at neutral: closed (all ports blocked; this project's reading, the paper does not say), \
              open (P, A, B to tank) or tandem (P to tank, A and B blocked)",
    },
];

const POS: Option<(f64, bool)> = Some((0.0, false));
const NONNEG: Option<(f64, bool)> = Some((0.0, true));
const NOMAX: Option<(f64, bool)> = None;
const ANY: Option<(f64, bool)> = None;
const MM: f64 = 1.0e-3;
const LITRE: f64 = 1.0e-3;
/// Laminar leakage given as L/min at 100 bar.
const LEAK: f64 = L_PER_MIN / (100.0 * BAR);

const fn k(
    key: &'static str,
    unit: &'static str,
    to_si: f64,
    min: Option<(f64, bool)>,
    max: Option<(f64, bool)>,
    doc: &'static str,
) -> PlantKey {
    PlantKey {
        key,
        unit,
        to_si,
        min,
        max,
        doc,
    }
}

/// Keys of `[axle]` (declared by the effort analysis) that the plant also reads.
pub const AXLE_KEYS: &[PlantKey] = &[
    k(
        "axle.load_n",
        "N",
        1.0,
        NONNEG,
        NOMAX,
        "W, weight on the steered axle (paper Eq 1)",
    ),
    k(
        "axle.tyre_width_m",
        "m",
        1.0,
        NONNEG,
        NOMAX,
        "B, tyre width (Eq 1)",
    ),
    k(
        "axle.kingpin_offset_m",
        "m",
        1.0,
        NONNEG,
        NOMAX,
        "E, kingpin offset (Eq 1)",
    ),
    k(
        "axle.tyre_road_friction",
        "",
        1.0,
        NONNEG,
        Some((2.0, true)),
        "u, tyre-road friction at standstill (Eq 1)",
    ),
    k("axle.kingpin_arm_m", "m", 1.0, POS, NOMAX, "r_K, kingpin arm"),
    k(
        "axle.steered_mass_kg",
        "kg",
        1.0,
        NONNEG,
        NOMAX,
        "m_K, steered mass reflected to the cylinder rod",
    ),
];

/// Numeric keys of the plant's own sections.
pub const PLANT_KEYS: &[PlantKey] = &[
    // [hydraulics] — oil
    k(
        "hydraulics.oil_density_kg_per_m3",
        "kg/m³",
        1.0,
        Some((500.0, true)),
        Some((1500.0, true)),
        "ρ, oil density",
    ),
    k(
        "hydraulics.bulk_modulus_mpa",
        "MPa",
        1.0e6,
        POS,
        Some((5000.0, true)),
        "β, effective bulk modulus of oil and hoses",
    ),
    k(
        "hydraulics.discharge_coefficient",
        "",
        1.0,
        POS,
        Some((1.0, true)),
        "Cq of every orifice",
    ),
    // main pump and relief
    k(
        "hydraulics.pump_flow_l_per_min",
        "L/min",
        L_PER_MIN,
        NONNEG,
        NOMAX,
        "main pump geometric flow at the rated engine speed",
    ),
    k(
        "hydraulics.pump_rated_speed_rpm",
        "rpm",
        1.0,
        POS,
        NOMAX,
        "engine speed for pump_flow_l_per_min",
    ),
    k(
        "hydraulics.pump_leakage_l_per_min_at_100_bar",
        "L/min",
        LEAK,
        NONNEG,
        NOMAX,
        "pump internal leakage at 100 bar (laminar, ∝ pressure)",
    ),
    k(
        "hydraulics.pump_line_volume_l",
        "L",
        LITRE,
        POS,
        NOMAX,
        "oil between pump, relief and flow control valve",
    ),
    k(
        "hydraulics.relief_pressure_bar",
        "bar",
        BAR,
        POS,
        NOMAX,
        "relief valve cracking pressure",
    ),
    k(
        "hydraulics.relief_override_bar",
        "bar",
        BAR,
        POS,
        NOMAX,
        "pressure rise from cracking to rated flow",
    ),
    k(
        "hydraulics.relief_rated_flow_l_per_min",
        "L/min",
        L_PER_MIN,
        POS,
        NOMAX,
        "relief valve rated flow",
    ),
    k(
        "hydraulics.flow_control_l_per_min",
        "L/min",
        L_PER_MIN,
        NONNEG,
        NOMAX,
        "pressure-compensated flow control setting (0 = no valve); sets the steering rate",
    ),
    k(
        "hydraulics.flow_control_min_drop_bar",
        "bar",
        BAR,
        POS,
        NOMAX,
        "pressure drop the compensator needs",
    ),
    // main 4/3 valve and coils
    k(
        "hydraulics.main_valve_area_mm2",
        "mm²",
        MM * MM,
        POS,
        NOMAX,
        "opening area of one metering edge, fully open",
    ),
    k(
        "hydraulics.main_valve_frequency_rad_per_s",
        "rad/s",
        1.0,
        POS,
        NOMAX,
        "spool natural frequency (2nd-order lag)",
    ),
    k(
        "hydraulics.main_valve_damping_ratio",
        "",
        1.0,
        POS,
        NOMAX,
        "spool damping ratio",
    ),
    k(
        "hydraulics.main_valve_overlap_fraction",
        "",
        1.0,
        NONNEG,
        Some((0.95, false)),
        "spool overlap as a fraction of travel",
    ),
    k(
        "hydraulics.main_valve_leakage_l_per_min_at_100_bar",
        "L/min",
        LEAK,
        NONNEG,
        NOMAX,
        "clearance leakage of each edge at 100 bar",
    ),
    k(
        "hydraulics.coil_rated_current_a",
        "A",
        1.0,
        POS,
        NOMAX,
        "rated current of every valve coil (SA, SB, aux, V)",
    ),
    k(
        "hydraulics.coil_pickup_current_a",
        "A",
        1.0,
        POS,
        NOMAX,
        "current at which a coil's armature pulls in (≤ rated; 70 % of rated, relay-class must-operate)",
    ),
    k(
        "hydraulics.coil_release_current_a",
        "A",
        1.0,
        POS,
        NOMAX,
        "current at or below which a pulled-in armature drops out (< pick-up; 30 % of rated, relay-class drop-out)",
    ),
    k(
        "hydraulics.coil_diode_drop_v",
        "V",
        1.0,
        NONNEG,
        NOMAX,
        "forward drop of the coils' freewheel diode (coil_freewheel = diode; silicon ≈ 0.7 V)",
    ),
    k(
        "hydraulics.coil_clamp_voltage_v",
        "V",
        1.0,
        POS,
        NOMAX,
        "turn-off clamp voltage of a coil without a freewheel diode (contact arc or driver clamp; assumed 50 V)",
    ),
    // shut-off valves
    k(
        "hydraulics.shutoff_area_mm2",
        "mm²",
        MM * MM,
        POS,
        NOMAX,
        "shut-off valve V opening area",
    ),
    k(
        "hydraulics.shutoff_time_constant_s",
        "s",
        1.0,
        POS,
        NOMAX,
        "shut-off valve closing/opening time constant",
    ),
    // cylinder
    k(
        "hydraulics.cylinder_bore_mm",
        "mm",
        MM,
        POS,
        NOMAX,
        "D, cylinder bore",
    ),
    k(
        "hydraulics.cylinder_rod_mm",
        "mm",
        MM,
        POS,
        NOMAX,
        "d, rod diameter",
    ),
    k(
        "hydraulics.cylinder_half_stroke_mm",
        "mm",
        MM,
        POS,
        NOMAX,
        "piston travel from centre to each end stop",
    ),
    k(
        "hydraulics.cylinder_dead_volume_l",
        "L",
        LITRE,
        POS,
        NOMAX,
        "each chamber's volume at its stop, hose included",
    ),
    k(
        "hydraulics.cylinder_leakage_l_per_min_at_100_bar",
        "L/min",
        LEAK,
        NONNEG,
        NOMAX,
        "cross-piston leakage at 100 bar",
    ),
    k(
        "hydraulics.seal_friction_n",
        "N",
        1.0,
        NONNEG,
        NOMAX,
        "seal Coulomb friction",
    ),
    k(
        "hydraulics.seal_viscous_friction_n_s_per_m",
        "N·s/m",
        1.0,
        NONNEG,
        NOMAX,
        "seal viscous friction",
    ),
    k(
        "hydraulics.piston_mass_kg",
        "kg",
        1.0,
        NONNEG,
        NOMAX,
        "piston and rods",
    ),
    k(
        "hydraulics.end_stop_stiffness_n_per_m",
        "N/m",
        1.0,
        POS,
        NOMAX,
        "end-stop contact stiffness",
    ),
    k(
        "hydraulics.end_stop_damping_n_s_per_m",
        "N·s/m",
        1.0,
        NONNEG,
        NOMAX,
        "end-stop contact damping",
    ),
    // auxiliary circuit
    k(
        "hydraulics.aux_pump_displacement_cm3_per_rev",
        "cm³/rev",
        1.0e-6,
        NONNEG,
        NOMAX,
        "auxiliary pump displacement",
    ),
    k(
        "hydraulics.aux_line_volume_l",
        "L",
        LITRE,
        POS,
        NOMAX,
        "oil between aux pump, its relief and its valve",
    ),
    k(
        "hydraulics.aux_relief_pressure_bar",
        "bar",
        BAR,
        POS,
        NOMAX,
        "auxiliary relief cracking pressure",
    ),
    k(
        "hydraulics.aux_valve_area_mm2",
        "mm²",
        MM * MM,
        POS,
        NOMAX,
        "auxiliary valve edge area, fully open",
    ),
    k(
        "hydraulics.aux_motor_rated_voltage_v",
        "V",
        1.0,
        POS,
        NOMAX,
        "auxiliary DC motor rated voltage",
    ),
    k(
        "hydraulics.aux_motor_no_load_speed_rpm",
        "rpm",
        2.0 * PI / 60.0,
        POS,
        NOMAX,
        "auxiliary motor no-load speed at rated voltage",
    ),
    k(
        "hydraulics.aux_motor_resistance_ohm",
        "Ω",
        1.0,
        POS,
        NOMAX,
        "auxiliary motor armature resistance",
    ),
    k(
        "hydraulics.aux_motor_inertia_kg_m2",
        "kg·m²",
        1.0,
        POS,
        NOMAX,
        "auxiliary motor and pump inertia",
    ),
    k(
        "hydraulics.aux_motor_friction_torque_n_m",
        "N·m",
        1.0,
        NONNEG,
        NOMAX,
        "auxiliary motor and pump drag (Coulomb)",
    ),
    k(
        "hydraulics.secondary_reservoir_l",
        "L",
        LITRE,
        NONNEG,
        NOMAX,
        "oil in the secondary reservoir at start",
    ),
    // [linkage]
    k(
        "linkage.scrub_residual_fraction",
        "",
        1.0,
        NONNEG,
        Some((1.0, true)),
        "fraction of Eq 1's torque left at speed",
    ),
    k(
        "linkage.scrub_decay_speed_m_per_s",
        "m/s",
        1.0,
        POS,
        NOMAX,
        "rolling speed of 1/e decay of the scrub torque",
    ),
    k(
        "linkage.pneumatic_trail_m",
        "m",
        1.0,
        NONNEG,
        NOMAX,
        "tyre pneumatic trail (aligning torque)",
    ),
    k(
        "linkage.caster_trail_m",
        "m",
        1.0,
        NONNEG,
        NOMAX,
        "caster (mechanical) trail (aligning torque)",
    ),
    k(
        "linkage.kingpin_spacing_m",
        "m",
        1.0,
        POS,
        NOMAX,
        "trapezoid: distance between kingpins",
    ),
    k(
        "linkage.ackermann_arm_angle_deg",
        "deg",
        PI / 180.0,
        NONNEG,
        Some((40.0, false)),
        "trapezoid: outward splay of the arms",
    ),
    k(
        "linkage.rod_end_half_span_m",
        "m",
        1.0,
        POS,
        NOMAX,
        "trapezoid: rod end to cylinder centre",
    ),
    // [sensors]
    k("sensors.ring_width_mm", "mm", MM, POS, NOMAX, "target ring width"),
    k(
        "sensors.beam_width_mm",
        "mm",
        MM,
        NONNEG,
        NOMAX,
        "photo sensor beam width",
    ),
    k(
        "sensors.p1_position_mm",
        "mm",
        MM,
        ANY,
        NOMAX,
        "P1 (left limit) along the cylinder, + = left",
    ),
    k("sensors.p2_position_mm", "mm", MM, ANY, NOMAX, "P2 (right limit)"),
    k("sensors.p3_position_mm", "mm", MM, ANY, NOMAX, "P3 (centre)"),
    k(
        "sensors.was_range_deg",
        "deg",
        PI / 180.0,
        NONNEG,
        Some((180.0, false)),
        "wheel-angle sensor: half range, ±range → 0.5–4.5 V; 0 = no WAS (the paper's tractor)",
    ),
    k(
        "sensors.was_resolution_bits",
        "bit",
        1.0,
        Some((1.0, true)),
        Some((24.0, true)),
        "WAS: ADC resolution over 0–5 V (whole number; assumed 12, a typical ECU input)",
    ),
    k(
        "sensors.was_noise_deg",
        "deg",
        PI / 180.0,
        NONNEG,
        NOMAX,
        "WAS: noise standard deviation (assumed 0.1°, ~0.1 % of span)",
    ),
    k(
        "sensors.was_sample_rate_hz",
        "Hz",
        1.0,
        POS,
        NOMAX,
        "WAS: sample rate, held between samples (assumed 100 Hz)",
    ),
    k(
        "sensors.was_seed",
        "",
        1.0,
        NONNEG,
        Some((9_007_199_254_740_992.0, true)),
        "WAS: seed of the noise generator (whole number; same seed, same run)",
    ),
    k(
        "sensors.main_pressure_switch_bar",
        "bar",
        BAR,
        POS,
        NOMAX,
        "pressure switch: closes at (rising); assumed 50 bar",
    ),
    k(
        "sensors.main_pressure_switch_hysteresis_bar",
        "bar",
        BAR,
        NONNEG,
        NOMAX,
        "pressure switch: opens this far below the set point; assumed 10 bar",
    ),
    k(
        "sensors.main_pressure_range_bar",
        "bar",
        BAR,
        POS,
        NOMAX,
        "pressure transducer: full scale, 0..range → 0.5–4.5 V; assumed 250 bar",
    ),
    k(
        "sensors.main_pressure_resolution_bits",
        "bit",
        1.0,
        Some((1.0, true)),
        Some((24.0, true)),
        "pressure transducer: ADC resolution over 0–5 V (whole number)",
    ),
    // [vehicle]
    k("vehicle.wheelbase_m", "m", 1.0, POS, NOMAX, "L, wheelbase"),
];

/// Why a key could not be set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyError {
    /// Not a plant key.
    Unknown,
    /// Outside the key's range.
    OutOfRange,
    /// Not one of the choice's options.
    BadChoice,
}

/// Find a numeric key (plant or axle).
pub fn plant_key(key: &str) -> Option<&'static PlantKey> {
    PLANT_KEYS.iter().chain(AXLE_KEYS).find(|k| k.key == key)
}

impl PlantParams {
    /// Mutable SI field behind a numeric key, and the setter for keys that write
    /// several fields (the coil keys set every coil).
    fn field_mut(&mut self, key: &str) -> Option<&mut f64> {
        let h = &mut self.hydraulics;
        let l = &mut self.linkage;
        let s = &mut self.sensors;
        Some(match key {
            "axle.load_n" => &mut l.axle_load_n,
            "axle.tyre_width_m" => &mut l.tyre_width_m,
            "axle.kingpin_offset_m" => &mut l.kingpin_offset_m,
            "axle.tyre_road_friction" => &mut l.tyre_road_friction,
            "axle.kingpin_arm_m" => &mut l.kingpin_arm_m,
            "axle.steered_mass_kg" => &mut l.steered_mass_kg,
            "hydraulics.oil_density_kg_per_m3" => &mut h.oil_density_kg_per_m3,
            "hydraulics.bulk_modulus_mpa" => &mut h.bulk_modulus_pa,
            "hydraulics.discharge_coefficient" => &mut h.discharge_coefficient,
            "hydraulics.pump_flow_l_per_min" => &mut h.pump_flow_m3_per_s,
            "hydraulics.pump_rated_speed_rpm" => &mut h.pump_rated_speed_rpm,
            "hydraulics.pump_leakage_l_per_min_at_100_bar" => &mut h.pump_leakage_m3_per_s_per_pa,
            "hydraulics.pump_line_volume_l" => &mut h.pump_line_volume_m3,
            "hydraulics.relief_pressure_bar" => &mut h.relief_pressure_pa,
            "hydraulics.relief_override_bar" => &mut h.relief_override_pa,
            "hydraulics.relief_rated_flow_l_per_min" => &mut h.relief_rated_flow_m3_per_s,
            "hydraulics.flow_control_min_drop_bar" => &mut h.flow_control_min_drop_pa,
            "hydraulics.main_valve_area_mm2" => &mut h.main_valve.max_area_m2,
            "hydraulics.main_valve_frequency_rad_per_s" => {
                &mut h.main_valve.spool_natural_frequency_rad_per_s
            }
            "hydraulics.main_valve_damping_ratio" => &mut h.main_valve.spool_damping_ratio,
            "hydraulics.main_valve_overlap_fraction" => &mut h.main_valve.overlap_fraction,
            "hydraulics.main_valve_leakage_l_per_min_at_100_bar" => &mut h.main_valve.leakage_m3_per_s_per_pa,
            "hydraulics.coil_rated_current_a" => &mut h.main_valve.solenoid.rated_current_a,
            "hydraulics.coil_pickup_current_a" => &mut h.main_valve.solenoid.pickup_current_a,
            "hydraulics.coil_release_current_a" => &mut h.main_valve.solenoid.release_current_a,
            "hydraulics.coil_diode_drop_v" => &mut h.coil_diode_drop_v,
            "hydraulics.coil_clamp_voltage_v" => &mut h.coil_clamp_voltage_v,
            "hydraulics.shutoff_area_mm2" => &mut h.shutoff_open_area_m2,
            "hydraulics.shutoff_time_constant_s" => &mut h.shutoff_time_constant_s,
            "hydraulics.cylinder_bore_mm" => &mut h.cylinder_bore_m,
            "hydraulics.cylinder_rod_mm" => &mut h.cylinder_rod_m,
            "hydraulics.cylinder_half_stroke_mm" => &mut h.cylinder_half_stroke_m,
            "hydraulics.cylinder_dead_volume_l" => &mut h.cylinder_dead_volume_m3,
            "hydraulics.cylinder_leakage_l_per_min_at_100_bar" => &mut h.cylinder_leakage_m3_per_s_per_pa,
            "hydraulics.seal_friction_n" => &mut h.seal_coulomb_friction_n,
            "hydraulics.seal_viscous_friction_n_s_per_m" => &mut h.seal_viscous_friction_n_s_per_m,
            "hydraulics.piston_mass_kg" => &mut h.piston_mass_kg,
            "hydraulics.end_stop_stiffness_n_per_m" => &mut h.end_stop_stiffness_n_per_m,
            "hydraulics.end_stop_damping_n_s_per_m" => &mut h.end_stop_damping_n_s_per_m,
            "hydraulics.aux_pump_displacement_cm3_per_rev" => &mut h.aux_pump_displacement_m3_per_rev,
            "hydraulics.aux_line_volume_l" => &mut h.aux_line_volume_m3,
            "hydraulics.aux_relief_pressure_bar" => &mut h.aux_relief_pressure_pa,
            "hydraulics.aux_valve_area_mm2" => &mut h.aux_valve.max_area_m2,
            "hydraulics.aux_motor_rated_voltage_v" => &mut h.aux_motor_rated_voltage_v,
            "hydraulics.aux_motor_no_load_speed_rpm" => &mut h.aux_motor_no_load_speed_rad_per_s,
            "hydraulics.aux_motor_resistance_ohm" => &mut h.aux_motor_resistance_ohm,
            "hydraulics.aux_motor_inertia_kg_m2" => &mut h.aux_motor_inertia_kg_m2,
            "hydraulics.aux_motor_friction_torque_n_m" => &mut h.aux_motor_friction_torque_n_m,
            "hydraulics.secondary_reservoir_l" => &mut h.secondary_reservoir_volume_m3,
            "linkage.scrub_residual_fraction" => &mut l.scrub_residual_fraction,
            "linkage.scrub_decay_speed_m_per_s" => &mut l.scrub_decay_speed_m_per_s,
            "linkage.pneumatic_trail_m" => &mut l.pneumatic_trail_m,
            "linkage.caster_trail_m" => &mut l.caster_trail_m,
            "linkage.kingpin_spacing_m" => &mut l.kingpin_spacing_m,
            "linkage.ackermann_arm_angle_deg" => &mut l.ackermann_arm_angle_rad,
            "linkage.rod_end_half_span_m" => &mut l.rod_end_half_span_m,
            "sensors.ring_width_mm" => &mut s.ring_width_m,
            "sensors.beam_width_mm" => &mut s.beam_width_m,
            "sensors.p1_position_mm" => &mut s.p1_position_m,
            "sensors.p2_position_mm" => &mut s.p2_position_m,
            "sensors.p3_position_mm" => &mut s.p3_position_m,
            "sensors.was_range_deg" => &mut s.was_range_rad,
            "sensors.was_resolution_bits" => &mut s.was_resolution_bits,
            "sensors.was_noise_deg" => &mut s.was_noise_rad,
            "sensors.was_sample_rate_hz" => &mut s.was_sample_rate_hz,
            "sensors.was_seed" => &mut s.was_seed,
            "sensors.main_pressure_switch_bar" => &mut s.main_pressure_switch_pa,
            "sensors.main_pressure_switch_hysteresis_bar" => &mut s.main_pressure_switch_hysteresis_pa,
            "sensors.main_pressure_range_bar" => &mut s.main_pressure_range_pa,
            "sensors.main_pressure_resolution_bits" => &mut s.main_pressure_resolution_bits,
            "vehicle.wheelbase_m" => &mut self.vehicle.wheelbase_m,
            _ => return None,
        })
    }

    /// Set a numeric key from its file value (file units). The flow control key maps
    /// 0 to "no valve"; the coil keys set every coil (SA/SB, aux, V).
    pub fn set_number(&mut self, key: &str, value: f64) -> Result<(), KeyError> {
        let spec = plant_key(key).ok_or(KeyError::Unknown)?;
        if !spec.contains(value) {
            return Err(KeyError::OutOfRange);
        }
        let si = value * spec.to_si;
        if key == "hydraulics.flow_control_l_per_min" {
            self.hydraulics.flow_control_m3_per_s = if si > 0.0 { Some(si) } else { None };
            return Ok(());
        }
        *self.field_mut(key).ok_or(KeyError::Unknown)? = si;
        let h = &mut self.hydraulics;
        let main = h.main_valve.solenoid;
        match key {
            "hydraulics.coil_rated_current_a"
            | "hydraulics.coil_pickup_current_a"
            | "hydraulics.coil_release_current_a" => {
                h.aux_valve.solenoid = main;
                h.shutoff_solenoid = main;
            }
            _ => {}
        }
        Ok(())
    }

    /// The value of a numeric key in file units (for `sbs vehicle show` and defaults).
    pub fn number(&self, key: &str) -> Option<f64> {
        let spec = plant_key(key)?;
        if key == "hydraulics.flow_control_l_per_min" {
            return Some(self.hydraulics.flow_control_m3_per_s.unwrap_or(0.0) / spec.to_si);
        }
        let mut copy = self.clone();
        let v = *copy.field_mut(key)?;
        Some(v / spec.to_si)
    }

    /// Set a choice key.
    pub fn set_choice(&mut self, key: &str, value: &str) -> Result<(), KeyError> {
        match (key, value) {
            ("hydraulics.cylinder_type", "double_rod") => {
                self.hydraulics.cylinder_kind = CylinderKind::DoubleRod
            }
            ("hydraulics.cylinder_type", "single_rod") => {
                self.hydraulics.cylinder_kind = CylinderKind::SingleRod
            }
            ("linkage.type", "parallel") => self.linkage.kind = LinkageKind::Parallel,
            ("linkage.type", "trapezoid") => self.linkage.kind = LinkageKind::Trapezoid,
            ("sensors.main_pressure_sensor", "none") => {
                self.sensors.main_pressure_sensor = PressureSensorKind::None
            }
            ("sensors.main_pressure_sensor", "switch") => {
                self.sensors.main_pressure_sensor = PressureSensorKind::Switch
            }
            ("sensors.main_pressure_sensor", "transducer") => {
                self.sensors.main_pressure_sensor = PressureSensorKind::Transducer
            }
            ("hydraulics.coil_freewheel", "diode") => self.hydraulics.coil_freewheel = CoilFreewheel::Diode,
            ("hydraulics.coil_freewheel", "none") => self.hydraulics.coil_freewheel = CoilFreewheel::None,
            ("hydraulics.valve_centre", "closed") => self.hydraulics.valve_centre = ValveCentre::Closed,
            ("hydraulics.valve_centre", "open") => self.hydraulics.valve_centre = ValveCentre::Open,
            ("hydraulics.valve_centre", "tandem") => self.hydraulics.valve_centre = ValveCentre::Tandem,
            (
                "hydraulics.cylinder_type"
                | "linkage.type"
                | "sensors.main_pressure_sensor"
                | "hydraulics.coil_freewheel"
                | "hydraulics.valve_centre",
                _,
            ) => return Err(KeyError::BadChoice),
            _ => return Err(KeyError::Unknown),
        }
        Ok(())
    }

    /// The value of a choice key.
    pub fn choice(&self, key: &str) -> Option<&'static str> {
        match key {
            "hydraulics.cylinder_type" => Some(match self.hydraulics.cylinder_kind {
                CylinderKind::DoubleRod => "double_rod",
                CylinderKind::SingleRod => "single_rod",
            }),
            "hydraulics.valve_centre" => Some(match self.hydraulics.valve_centre {
                ValveCentre::Closed => "closed",
                ValveCentre::Open => "open",
                ValveCentre::Tandem => "tandem",
            }),
            "linkage.type" => Some(match self.linkage.kind {
                LinkageKind::Parallel => "parallel",
                LinkageKind::Trapezoid => "trapezoid",
            }),
            "sensors.main_pressure_sensor" => Some(match self.sensors.main_pressure_sensor {
                PressureSensorKind::None => "none",
                PressureSensorKind::Switch => "switch",
                PressureSensorKind::Transducer => "transducer",
            }),
            "hydraulics.coil_freewheel" => Some(match self.hydraulics.coil_freewheel {
                CoilFreewheel::Diode => "diode",
                CoilFreewheel::None => "none",
            }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_round_trips_through_its_field() {
        let d = PlantParams::default();
        for spec in PLANT_KEYS.iter().chain(AXLE_KEYS) {
            let v = d
                .number(spec.key)
                .unwrap_or_else(|| panic!("{} unmapped", spec.key));
            assert!(spec.contains(v), "default of {} = {v} out of its range", spec.key);
            let mut p = d.clone();
            p.set_number(spec.key, v).unwrap();
            p.validate().unwrap();
            let back = p.number(spec.key).unwrap();
            assert!(
                (back - v).abs() <= 1e-12 * v.abs(),
                "{} does not round-trip",
                spec.key
            );
            // A changed value lands in the field.
            let w = if v == 0.0 { 0.5 } else { v * 0.9 };
            if spec.contains(w) {
                p.set_number(spec.key, w).unwrap();
                assert!((p.number(spec.key).unwrap() - w).abs() <= 1e-12 * w.abs());
            }
        }
    }

    #[test]
    fn keys_are_unique_and_in_plant_sections() {
        let all: std::vec::Vec<&str> = PLANT_KEYS
            .iter()
            .map(|k| k.key)
            .chain(PLANT_CHOICE_KEYS.iter().map(|c| c.key))
            .collect();
        for (i, a) in all.iter().enumerate() {
            assert!(!all[i + 1..].contains(a), "duplicate {a}");
            let section = a.split('.').next().unwrap();
            assert!(PLANT_SECTIONS.iter().any(|(s, _)| *s == section), "{a}");
        }
    }

    #[test]
    fn defaults_read_back_in_file_units() {
        let d = PlantParams::default();
        assert_eq!(d.number("hydraulics.cylinder_bore_mm"), Some(40.0));
        assert!((d.number("hydraulics.relief_pressure_bar").unwrap() - 125.0).abs() < 1e-9);
        assert!((d.number("hydraulics.flow_control_l_per_min").unwrap() - 7.75).abs() < 1e-9);
        assert!((d.number("hydraulics.pump_flow_l_per_min").unwrap() - 10.0).abs() < 1e-9);
        assert!((d.number("linkage.ackermann_arm_angle_deg").unwrap() - 36.0).abs() < 1e-9);
        assert_eq!(d.choice("linkage.type"), Some("parallel"));
    }

    #[test]
    fn flow_control_zero_means_no_valve_and_coils_are_shared() {
        let mut p = PlantParams::default();
        p.set_number("hydraulics.flow_control_l_per_min", 0.0).unwrap();
        assert_eq!(p.hydraulics.flow_control_m3_per_s, None);
        p.set_number("hydraulics.coil_rated_current_a", 2.5).unwrap();
        assert_eq!(p.hydraulics.shutoff_solenoid.rated_current_a, 2.5);
        assert_eq!(p.hydraulics.aux_valve.solenoid.rated_current_a, 2.5);
        assert_eq!(
            p.set_number("hydraulics.cylinder_bore_mm", -1.0),
            Err(KeyError::OutOfRange)
        );
        assert_eq!(p.set_number("hydraulics.nope", 1.0), Err(KeyError::Unknown));
        assert_eq!(p.set_choice("linkage.type", "rack"), Err(KeyError::BadChoice));
        assert_eq!(
            p.set_choice("hydraulics.coil_freewheel", "zener"),
            Err(KeyError::BadChoice)
        );
        p.set_choice("hydraulics.coil_freewheel", "none").unwrap();
        assert_eq!(p.hydraulics.coil_turn_off_voltage_v(), 50.0);
        p.set_number("hydraulics.coil_release_current_a", 0.2).unwrap();
        assert_eq!(p.hydraulics.shutoff_solenoid.release_current_a, 0.2);
        p.set_choice("hydraulics.cylinder_type", "single_rod").unwrap();
        assert_eq!(p.hydraulics.cylinder_kind, CylinderKind::SingleRod);
    }

    #[test]
    fn every_choice_round_trips_and_the_default_pressure_sensor_is_none() {
        let d = PlantParams::default();
        assert_eq!(d.choice("sensors.main_pressure_sensor"), Some("none"));
        for c in PLANT_CHOICE_KEYS {
            assert_eq!(d.choice(c.key), Some(c.options[0]), "{}: default first", c.key);
            for o in c.options {
                let mut p = d.clone();
                p.set_choice(c.key, o).unwrap();
                assert_eq!(p.choice(c.key), Some(*o));
            }
            assert_eq!(d.clone().set_choice(c.key, "nope"), Err(KeyError::BadChoice));
        }
        // the WAS is absent by default; its keys read back in file units
        assert_eq!(d.number("sensors.was_range_deg"), Some(0.0));
        assert!((d.number("sensors.was_noise_deg").unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(d.number("sensors.main_pressure_range_bar"), Some(250.0));
    }

    #[test]
    fn valve_centre_is_a_choice_defaulting_to_closed() {
        let mut p = PlantParams::default();
        assert_eq!(p.choice("hydraulics.valve_centre"), Some("closed"));
        for (name, want) in [
            ("open", ValveCentre::Open),
            ("tandem", ValveCentre::Tandem),
            ("closed", ValveCentre::Closed),
        ] {
            p.set_choice("hydraulics.valve_centre", name).unwrap();
            assert_eq!(p.hydraulics.valve_centre, want);
            assert_eq!(p.choice("hydraulics.valve_centre"), Some(name));
        }
        assert_eq!(
            p.set_choice("hydraulics.valve_centre", "float"),
            Err(KeyError::BadChoice)
        );
    }
}
