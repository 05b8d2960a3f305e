//! Plant parameters, SI units inside, with the paper's Massey-Ferguson 135 as default.
//!
//! Every field documents its unit, its meaning and why its default is what it is.
//! The sizing of the defaults (60° of wheel angle in 1 s with the valve fully open,
//! paper NUMERICAL ANALYSES; DESIGN.md §4) is derived in `docs/plant.md`.

use core::f64::consts::PI;
use core::fmt;

#[inline]
fn sq(x: f64) -> f64 {
    x * x
}

/// Litres per minute to m³/s.
pub const L_PER_MIN: f64 = 1.0e-3 / 60.0;
/// One bar in Pa.
pub const BAR: f64 = 1.0e5;
/// Standard gravity, m/s² (used to turn the axle load W into a mass).
pub const G_STANDARD: f64 = 9.806_65;

/// Everything the plant needs, split by sub-system.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlantParams {
    /// Oil, pumps, valves, volumes and the steering cylinder.
    pub hydraulics: HydraulicsParams,
    /// Cylinder → tie rods → kingpin arms → wheels, and the road load.
    pub linkage: LinkageParams,
    /// Target ring and photo sensors P1, P2, P3 (paper Fig 2).
    pub sensors: SensorParams,
    /// Kinematic single-track vehicle.
    pub vehicle: VehicleKinematicsParams,
}

/// Cylinder construction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CylinderKind {
    /// Through rod on both sides: equal areas, equal speed both ways (the usual
    /// steering cylinder; default).
    DoubleRod,
    /// Rod only on the B side: chamber A is the full bore, A_B = π/4·(D² − d²).
    SingleRod,
}

/// What the main 4/3 valve connects at neutral (spool inside its overlap).
///
/// The paper does not specify the valve centre (Fig 9 is missing from the text, and
/// the text names only a "solenoid valve"); the closed centre is this project's
/// reading, and the other two are the usual alternatives. The neutral passages open
/// as the spool enters its overlap region: their area is
/// `centre_area·clamp(1 − |x|/overlap, 0, 1)`, full at x = 0 and closed at the
/// overlap where the metering edges start to open, so every area is continuous in
/// the spool position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValveCentre {
    /// P, A, B, T all blocked at neutral (default): the cylinder is locked and the
    /// pump flow goes over the relief valve.
    Closed,
    /// P, A and B all to tank at neutral: the pump unloads, the cylinder floats.
    Open,
    /// P to tank, A and B blocked at neutral: the pump unloads, the cylinder is
    /// locked.
    Tandem,
}

/// An on/off solenoid (coil + armature + return spring), used for every valve coil
/// (SA/SB, the auxiliary valve's, the shut-off solenoids V).
///
/// A DC on/off solenoid has hysteresis: with the armature out the magnetic gap is
/// wide and the force weak, so it takes the pick-up current to pull it in; once in,
/// the gap is closed and a fraction of that current holds it. The armature is
/// pulled in when |i| ≥ `pickup_current_a`, stays in until |i| ≤
/// `release_current_a`, then the spring returns it ([`Self::latch`]). The armature
/// state is discrete; the spool (or shut-off poppet) it pushes follows it with the
/// valve's own lag (docs/plant.md, "Solenoids").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolenoidParams {
    /// Rated coil current, A. Default 1.25 A: a 30 W, 24 V DC valve coil
    /// (24 V as the relays of DESIGN.md §4).
    pub rated_current_a: f64,
    /// Pick-up current, A: the armature is pulled in at |i| ≥ this. Default 0.875 A
    /// = 70 % of rated: the pick-up of the relays of DESIGN.md §4 (FluidSIM: pick-up
    /// at 70 % of rated), inside the relay-datasheet "must operate ≤ 70–80 % of
    /// nominal" and below the 90 % of rated voltage at which a DC valve coil must
    /// still pull in (Womack Design Data Sheet 30: supply within ±10 % of the coil
    /// rating). With the coil's 1.33 A steady current it picks up 12 ms after
    /// switch-on (τ = 10 ms), as the old proportional model reached full travel.
    pub pickup_current_a: f64,
    /// Release current, A: a pulled-in armature is held until |i| ≤ this. Default
    /// 0.375 A = 30 % of rated: the drop-out of DESIGN.md §4's relays (FluidSIM:
    /// 30 % of rated), above the datasheet floor "must release ≥ 5–10 % of
    /// nominal"; docs/plant.md ("Solenoids") tabulates the run's sensitivity to it.
    pub release_current_a: f64,
}

impl Default for SolenoidParams {
    fn default() -> Self {
        Self {
            rated_current_a: 1.25,
            pickup_current_a: 0.875,
            release_current_a: 0.375,
        }
    }
}

impl HydraulicsParams {
    /// The voltage that opposes a valve coil's current once its drive is off, V:
    /// the diode drop with a freewheel diode, the clamp voltage without.
    pub fn coil_turn_off_voltage_v(&self) -> f64 {
        match self.coil_freewheel {
            CoilFreewheel::Diode => self.coil_diode_drop_v,
            CoilFreewheel::None => self.coil_clamp_voltage_v,
        }
    }
}

impl SolenoidParams {
    /// The armature's state after the coil carries `current_a` (either polarity),
    /// given its state `pulled_in` before: in at |i| ≥ pick-up, out at |i| ≤
    /// release, otherwise unchanged (the hysteresis band).
    #[inline]
    pub fn latch(&self, pulled_in: bool, current_a: f64) -> bool {
        let i = libm::fabs(current_a);
        if i >= self.pickup_current_a {
            true
        } else if i <= self.release_current_a {
            false
        } else {
            pulled_in
        }
    }

    /// Travel command of an armature, 0 (out) or 1 (pulled in).
    #[inline]
    pub fn travel(pulled_in: bool) -> f64 {
        if pulled_in {
            1.0
        } else {
            0.0
        }
    }
}

/// What carries a valve coil's current when its drive switches off (DC).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CoilFreewheel {
    /// A freewheel (flyback) diode across the coil: the current circulates through
    /// it and decays with τ = L/R against the diode drop (default: the usual
    /// protection of the switching contact or transistor of a DC coil).
    Diode,
    /// No diode: the turn-off is clamped by the contact arc or the driver's clamp at
    /// a much higher voltage, so the current collapses several times faster.
    None,
}

/// A 4/3 closed-centre directional valve with two coils and a spring-centred spool.
///
/// Spool position x is normalised to −1..1 (+1 = coil A fully pulled: P→A and B→T
/// open). The spool follows the coil command u = travel(i_A) − travel(i_B) as a
/// 2nd-order lag ẍ = ω²(u − x) − 2ζωẋ (Hopsan Hydraulic43Valve, DESIGN.md §4).
/// Each metering edge opens linearly once |x| passes the overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionalValveParams {
    /// Spool natural frequency, rad/s. Default 150 rad/s, mid of the 100–200 rad/s of
    /// DESIGN.md §4; with ζ = 1 the spool reaches 90 % travel in ≈ 26 ms
    /// (DC valves switch on in 20–60 ms).
    pub spool_natural_frequency_rad_per_s: f64,
    /// Spool damping ratio, dimensionless. Default 1.0 (DESIGN.md §4).
    pub spool_damping_ratio: f64,
    /// Full opening area of one metering edge, m². Default 12 mm² (≈ 3.9 mm
    /// diameter): a size-6 valve; it passes the 7.75 L/min of the default flow
    /// control valve at ≈ 1.1 bar per edge.
    pub max_area_m2: f64,
    /// Positive overlap as a fraction of spool travel, 0..1. Default 0.15: the edges
    /// open only past 15 % travel (closed centre that really closes).
    pub overlap_fraction: f64,
    /// Leakage of each metering edge through the spool clearance, m³/(s·Pa): laminar
    /// (annular gap) flow, in parallel with the edge opening. Default 3e-14:
    /// 18 cm³/min at 100 bar, typical of a size-6 spool valve.
    pub leakage_m3_per_s_per_pa: f64,
    /// The two coils.
    pub solenoid: SolenoidParams,
}

impl Default for DirectionalValveParams {
    fn default() -> Self {
        Self {
            spool_natural_frequency_rad_per_s: 150.0,
            spool_damping_ratio: 1.0,
            max_area_m2: 12.0e-6,
            overlap_fraction: 0.15,
            leakage_m3_per_s_per_pa: 3.0e-14,
            solenoid: SolenoidParams::default(),
        }
    }
}

/// Hydraulic circuit (paper Fig 9) and steering cylinder (Figs 1, 2).
#[derive(Clone, Debug, PartialEq)]
pub struct HydraulicsParams {
    /// Oil density, kg/m³. Default 870 (mineral hydraulic oil, DESIGN.md §4).
    pub oil_density_kg_per_m3: f64,
    /// Effective bulk modulus of oil plus hoses, Pa. Default 1.0 GPa (DESIGN.md §4
    /// baseline; pure oil 1.5–1.7 GPa, hoses lower it).
    pub bulk_modulus_pa: f64,
    /// Orifice discharge coefficient Cq. Default 0.67 (sharp-edged, DESIGN.md §4).
    pub discharge_coefficient: f64,
    /// Pressure drop below which the orifice square root is replaced by a smooth
    /// cubic (same value and slope at the joint), Pa. Default 0.1 bar: far below any
    /// working drop, and it keeps the flow derivative finite at Δp = 0.
    pub orifice_transition_pressure_pa: f64,

    /// Main pump geometric flow at [`Self::pump_rated_speed_rpm`] of the engine, m³/s
    /// (displacement × pump speed; the flow scales with engine speed). Default
    /// 10 L/min (5 cm³/rev on the engine timing gear at 2000 rpm), above the 7.75 L/min
    /// the flow control valve passes, so the steering rate does not depend on engine
    /// speed above ≈ 1650 rpm.
    pub pump_flow_m3_per_s: f64,
    /// Engine speed at which the pump delivers [`Self::pump_flow_m3_per_s`], rpm.
    /// Default 2000 rpm (the MF135's rated speed). For an electric main motor-pump,
    /// pass the motor speed as the engine speed input.
    pub pump_rated_speed_rpm: f64,
    /// Pump internal leakage, m³/(s·Pa), back to the tank. Default 8e-13: 5 % volumetric
    /// loss at 100 bar and 2000 rpm (gear pump).
    pub pump_leakage_m3_per_s_per_pa: f64,
    /// Oil volume between pump, relief valve and flow control valve, m³. Default
    /// 0.1 L (about 1.3 m of 10 mm hose).
    pub pump_line_volume_m3: f64,
    /// Relief valve cracking pressure, Pa. Default 125 bar, the low end of steering
    /// circuits (DESIGN.md §4): ≈ 4× the 30 bar standstill load.
    pub relief_pressure_pa: f64,
    /// Relief valve pressure rise above cracking at its rated flow, Pa. Default 10 bar.
    pub relief_override_pa: f64,
    /// Relief valve rated flow, m³/s (flow at cracking + override). Default 12 L/min.
    pub relief_rated_flow_m3_per_s: f64,
    /// Pressure-compensated flow control valve setting, m³/s; `None` = no flow control
    /// valve. Default 7.75 L/min: the swept volume to 60° (A·r_K·sin 60° = 0.1265 L)
    /// in 0.979 s, plus ≈ 17 ms for the spool to open, so 60° is reached ≈ 1.0 s after
    /// the coil is energised (paper RESULTS: "the steering rate could be adjusted by
    /// installing a volume control valve"; sizing in docs/plant.md).
    pub flow_control_m3_per_s: Option<f64>,
    /// Pressure drop the compensator needs to regulate, Pa. Default 5 bar (typical
    /// 2-way pressure-compensated flow control valve).
    pub flow_control_min_drop_pa: f64,
    /// Main 4/3 solenoid valve (SA/SB coils).
    pub main_valve: DirectionalValveParams,
    /// What the main valve connects at neutral. Default closed centre (this
    /// project's reading; the paper does not specify it, see [`ValveCentre`]).
    pub valve_centre: ValveCentre,
    /// Area of each neutral passage of an open or tandem centre fully open (spool at
    /// 0), m². Default 12 mm², the same as a metering edge
    /// ([`DirectionalValveParams::max_area_m2`]): assumed, a size-6 valve's centre
    /// passage being of the size of its ports; the 10 L/min of the pump then unloads
    /// at ≈ 1.9 bar.
    pub valve_centre_area_m2: f64,
    /// Area of the leak orifice of a burst hose (faults `hose_a`/`hose_b`/`hose_p`
    /// `burst`), m². Default 20 mm²: assumed, a split of about two thirds of the bore of
    /// the 1/4" (6.3 mm, 31 mm²) hose class of these lines; the flow control valve's
    /// 7.75 L/min then leaks away at ≈ 0.4 bar.
    pub hose_burst_area_m2: f64,

    /// Shut-off valve (2/2, normally open, closes when energised) full opening area,
    /// m². Default 30 mm²: negligible drop at steering flows.
    pub shutoff_open_area_m2: f64,
    /// Shut-off valve leakage area when closed, m². Default 1e-10 m² (seat valve).
    pub shutoff_leakage_area_m2: f64,
    /// Shut-off valve closing/opening time constant, s. Default 30 ms (DC valves
    /// switch in 20–60 ms, DESIGN.md §4).
    pub shutoff_time_constant_s: f64,
    /// Shut-off valve coils.
    pub shutoff_solenoid: SolenoidParams,
    /// What carries every valve coil's current at turn-off on DC (machine side: the
    /// windings of `sbs-machine`; the plant itself sees only the current). Default
    /// [`CoilFreewheel::Diode`]: DC valve coils are normally fitted with a
    /// suppression diode (plug or driver) to protect the switching contact.
    pub coil_freewheel: CoilFreewheel,
    /// Forward drop of the freewheel diode, V. Default 0.7 V: a silicon PN diode
    /// (flyback diodes drop 0.7–1.5 V; 1N400x class ≈ 0.8 V at 1 A).
    pub coil_diode_drop_v: f64,
    /// Turn-off clamp voltage without a freewheel diode, V: what the contact arc or
    /// the driver's clamp holds across the coil while its current collapses.
    /// Default 50 V, assumed: smart high-side drivers clamp inductive turn-off
    /// around 40–60 V and a 24 V contact's arc is of the same order; with R = 18 Ω
    /// it brings the 1.33 A of a coil down to the 0.375 A release current in
    /// 0.27·τ, against 1.2·τ through the diode (4.5× faster).
    pub coil_clamp_voltage_v: f64,

    /// Cylinder bore D, m. Default 40 mm (DESIGN.md §4 sizing).
    pub cylinder_bore_m: f64,
    /// Cylinder rod diameter d, m. Default 20 mm (DESIGN.md §4 sizing).
    pub cylinder_rod_m: f64,
    /// Double or single rod. Default double rod (equal speeds both ways).
    pub cylinder_kind: CylinderKind,
    /// Piston travel from centre to each end stop, m. Default 0.140 m: 60° at the
    /// limit sensors needs r_K·sin 60° = 0.134 m; 6 mm more before the stop.
    pub cylinder_half_stroke_m: f64,
    /// Dead volume of each chamber at its end stop, hose to the valve included, m³.
    /// Default 0.05 L (≈ 1 m of 8 mm hose).
    pub cylinder_dead_volume_m3: f64,
    /// Internal (cross-piston) leakage, m³/(s·Pa). Default 5e-14: 30 cm³/min at
    /// 100 bar, a worn-in seal; this is what lets a held angle drift under load.
    pub cylinder_leakage_m3_per_s_per_pa: f64,
    /// Seal Coulomb friction, N. Default 150 N (two rod seals + piston seal, 40 mm).
    pub seal_coulomb_friction_n: f64,
    /// Seal viscous friction, N·s/m. Default 500.
    pub seal_viscous_friction_n_s_per_m: f64,
    /// Velocity scale of the friction sign regularisation v/√(v² + v_ε²), m/s.
    /// Default 1 mm/s (0.75 % of the 0.134 m/s steering speed).
    pub friction_velocity_scale_m_per_s: f64,
    /// Moving mass of piston and rods, kg. Default 3 kg.
    pub piston_mass_kg: f64,
    /// End-stop contact stiffness, N/m. Default 5e7 (0.25 mm at the relief force).
    pub end_stop_stiffness_n_per_m: f64,
    /// End-stop contact damping, N·s/m. Default 5e4 (ζ ≈ 0.5 with 43 kg).
    pub end_stop_damping_n_s_per_m: f64,

    /// Auxiliary pump displacement, m³/rev. Default 1.5 cm³/rev: 4.5 L/min at
    /// 3000 rpm, slower steering (≈ 1.7 s to 60°) but enough for a get-home system.
    pub aux_pump_displacement_m3_per_rev: f64,
    /// Auxiliary pump leakage, m³/(s·Pa). Default 5e-13.
    pub aux_pump_leakage_m3_per_s_per_pa: f64,
    /// Oil volume between auxiliary pump, its relief valve and its solenoid valve, m³.
    /// Default 0.05 L.
    pub aux_line_volume_m3: f64,
    /// Auxiliary relief valve cracking pressure, Pa. Default 100 bar.
    pub aux_relief_pressure_pa: f64,
    /// Auxiliary relief valve override at its rated flow, Pa. Default 10 bar.
    pub aux_relief_override_pa: f64,
    /// Auxiliary relief valve rated flow, m³/s. Default 6 L/min.
    pub aux_relief_rated_flow_m3_per_s: f64,
    /// Auxiliary 4/3 solenoid valve (Fig 8/9); smaller than the main one.
    pub aux_valve: DirectionalValveParams,
    /// Auxiliary DC motor rated voltage, V. Default 24 V (as DESIGN.md §4 relays).
    pub aux_motor_rated_voltage_v: f64,
    /// Auxiliary motor no-load speed at rated voltage, rad/s. Default 3000 rpm.
    pub aux_motor_no_load_speed_rad_per_s: f64,
    /// Auxiliary motor armature resistance, Ω. Default 0.5 Ω (≈ 0.5 kW class).
    pub aux_motor_resistance_ohm: f64,
    /// Auxiliary motor + pump rotor inertia, kg·m². Default 2e-4: mechanical time
    /// constant J·R/k² ≈ 17 ms, so the pump is up to speed within the 0.1 s of
    /// DESIGN.md §6.
    pub aux_motor_inertia_kg_m2: f64,
    /// Auxiliary motor and pump drag, a Coulomb torque against the rotor's turning, N·m.
    /// Default 0.05 N·m (assumed, as the paper gives no motor data: a no-load current
    /// of ≈ 0.65 A at the default EMF constant, 0.076 V·s; brushes and bearings of a
    /// 0.5 kW class motor and the pump's mechanical losses at no pressure). It is what
    /// stops a rotor left unpowered: switched off, the armature's circuit opens and
    /// carries no current, the pump's load brakes the rotor down to the speed at which
    /// its leakage takes all its delivery, and the drag brings it to rest.
    pub aux_motor_friction_torque_n_m: f64,
    /// Initial oil in the secondary reservoir, m³. Default 2 L.
    pub secondary_reservoir_volume_m3: f64,
}

impl Default for HydraulicsParams {
    fn default() -> Self {
        Self {
            oil_density_kg_per_m3: 870.0,
            bulk_modulus_pa: 1.0e9,
            discharge_coefficient: 0.67,
            orifice_transition_pressure_pa: 0.1 * BAR,
            pump_flow_m3_per_s: 10.0 * L_PER_MIN,
            pump_rated_speed_rpm: 2000.0,
            pump_leakage_m3_per_s_per_pa: 8.0e-13,
            pump_line_volume_m3: 0.1e-3,
            relief_pressure_pa: 125.0 * BAR,
            relief_override_pa: 10.0 * BAR,
            relief_rated_flow_m3_per_s: 12.0 * L_PER_MIN,
            flow_control_m3_per_s: Some(7.75 * L_PER_MIN),
            flow_control_min_drop_pa: 5.0 * BAR,
            main_valve: DirectionalValveParams::default(),
            valve_centre: ValveCentre::Closed,
            valve_centre_area_m2: 12.0e-6,
            hose_burst_area_m2: 20.0e-6,
            shutoff_open_area_m2: 30.0e-6,
            shutoff_leakage_area_m2: 1.0e-10,
            shutoff_time_constant_s: 0.030,
            shutoff_solenoid: SolenoidParams::default(),
            coil_freewheel: CoilFreewheel::Diode,
            coil_diode_drop_v: 0.7,
            coil_clamp_voltage_v: 50.0,
            cylinder_bore_m: 0.040,
            cylinder_rod_m: 0.020,
            cylinder_kind: CylinderKind::DoubleRod,
            cylinder_half_stroke_m: 0.140,
            cylinder_dead_volume_m3: 0.05e-3,
            cylinder_leakage_m3_per_s_per_pa: 5.0e-14,
            seal_coulomb_friction_n: 150.0,
            seal_viscous_friction_n_s_per_m: 500.0,
            friction_velocity_scale_m_per_s: 1.0e-3,
            piston_mass_kg: 3.0,
            end_stop_stiffness_n_per_m: 5.0e7,
            end_stop_damping_n_s_per_m: 5.0e4,
            aux_pump_displacement_m3_per_rev: 1.5e-6,
            aux_pump_leakage_m3_per_s_per_pa: 5.0e-13,
            aux_line_volume_m3: 0.05e-3,
            aux_relief_pressure_pa: 100.0 * BAR,
            aux_relief_override_pa: 10.0 * BAR,
            aux_relief_rated_flow_m3_per_s: 6.0 * L_PER_MIN,
            aux_valve: DirectionalValveParams {
                max_area_m2: 6.0e-6,
                ..DirectionalValveParams::default()
            },
            aux_motor_rated_voltage_v: 24.0,
            aux_motor_no_load_speed_rad_per_s: 3000.0 * 2.0 * PI / 60.0,
            aux_motor_resistance_ohm: 0.5,
            aux_motor_inertia_kg_m2: 2.0e-4,
            aux_motor_friction_torque_n_m: 0.05,
            secondary_reservoir_volume_m3: 2.0e-3,
        }
    }
}

impl HydraulicsParams {
    /// Piston area on the A side (pressure there steers left), m².
    pub fn area_a_m2(&self) -> f64 {
        match self.cylinder_kind {
            CylinderKind::DoubleRod => PI / 4.0 * (sq(self.cylinder_bore_m) - sq(self.cylinder_rod_m)),
            CylinderKind::SingleRod => PI / 4.0 * sq(self.cylinder_bore_m),
        }
    }
    /// Opening of the auxiliary relief valve stuck open (fault `aux_relief`
    /// `stuck-open`), m²: as [`Self::relief_stuck_open_area_m2`], from the aux valve's
    /// own rating, q_rated/(Cq·√(2·Δp_override/ρ)) (≈ 3.7 mm² for the defaults).
    pub fn aux_relief_stuck_open_area_m2(&self) -> f64 {
        self.aux_relief_rated_flow_m3_per_s
            / (self.discharge_coefficient
                * libm::sqrt(2.0 * self.aux_relief_override_pa / self.oil_density_kg_per_m3))
    }

    /// Opening of the main relief valve stuck open (fault `relief` `stuck-open`), m²:
    /// the orifice that passes the valve's rated flow at its override drop,
    /// q_rated/(Cq·√(2·Δp_override/ρ)) (6.2 mm² for the defaults: derived from the
    /// valve's own rating, not a separate datum).
    pub fn relief_stuck_open_area_m2(&self) -> f64 {
        self.relief_rated_flow_m3_per_s
            / (self.discharge_coefficient
                * libm::sqrt(2.0 * self.relief_override_pa / self.oil_density_kg_per_m3))
    }
    /// Piston (annulus) area on the B side (pressure there steers right), m².
    pub fn area_b_m2(&self) -> f64 {
        PI / 4.0 * (sq(self.cylinder_bore_m) - sq(self.cylinder_rod_m))
    }
    /// The auxiliary motor's back-EMF (and torque) constant k, V·s/rad = N·m/A: the
    /// rated voltage over the no-load speed (a permanent-magnet DC motor's no-load
    /// speed is where k·ω balances the supply).
    pub fn aux_motor_emf_constant_v_s(&self) -> f64 {
        self.aux_motor_rated_voltage_v / self.aux_motor_no_load_speed_rad_per_s
    }
}

/// Which steering geometry turns cylinder travel into wheel angles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkageKind {
    /// Both wheels at the same angle, s = r_K·sin δ (tie rods long compared with the
    /// arm, arms square to the cylinder). This is the paper's model (v_K = r_K·θ̇_W,
    /// NUMERICAL ANALYSES) and the default.
    Parallel,
    /// Ackermann trapezoid: kingpin arms splayed by `ackermann_arm_angle_rad`,
    /// finite tie rods from the rod ends to the arm ends (exact planar geometry).
    Trapezoid,
}

/// Steering linkage (Figs 1, 14) and the road load on it (paper Eq 1).
#[derive(Clone, Debug, PartialEq)]
pub struct LinkageParams {
    /// Geometry model. Default [`LinkageKind::Parallel`].
    pub kind: LinkageKind,
    /// Kingpin arm length r_K, m. Default 0.155 m (paper, NUMERICAL ANALYSES).
    pub kingpin_arm_m: f64,
    /// Steered mass m_K reflected to the cylinder rod, kg. Default 40 kg (paper).
    pub steered_mass_kg: f64,
    /// Weight on the steered axle W, N. Default 9813.3 N (paper).
    pub axle_load_n: f64,
    /// Tyre–road friction coefficient u at standstill. Default 0.7 (paper Eq 1).
    pub tyre_road_friction: f64,
    /// Tyre width B in Eq 1, m. Default 0.15 m (paper).
    pub tyre_width_m: f64,
    /// Kingpin offset E (scrub radius) in Eq 1, m. Default 0.02 m (paper).
    pub kingpin_offset_m: f64,
    /// Fraction of the standstill scrub torque left at high rolling speed. Default 0.1.
    pub scrub_residual_fraction: f64,
    /// Rolling speed over which the scrub torque decays by 1/e, m/s. Default 0.5 m/s
    /// (≈ 2 km/h); exponential decay with rolling, see docs/plant.md.
    pub scrub_decay_speed_m_per_s: f64,
    /// Pneumatic trail of the front tyre, m. Default 0.03 m (≈ 1/6 of a 0.2 m contact
    /// length, 6.00-16 tractor front tyre).
    pub pneumatic_trail_m: f64,
    /// Mechanical (caster) trail, m. Default 0.02 m.
    pub caster_trail_m: f64,
    /// Trapezoid only: distance between the kingpin axes, m. Default 1.2 m.
    pub kingpin_spacing_m: f64,
    /// Trapezoid only: outward splay of each arm from straight ahead, rad. Default
    /// 36°: with the split tie rods of a central cylinder the classic "arms point at
    /// the rear axle centre" rule (≈ 18°) gives far too little Ackermann; a scan of
    /// this geometry (docs/plant.md) puts the outer wheel within 0.4° of ideal
    /// Ackermann (cot δo − cot δi = k/L) for inner angles up to 40°.
    pub ackermann_arm_angle_rad: f64,
    /// Trapezoid only: lateral distance of each rod end (tie-rod inner joint) from
    /// the cylinder centre at centre position, m. Default 0.30 m.
    pub rod_end_half_span_m: f64,
}

impl Default for LinkageParams {
    fn default() -> Self {
        Self {
            kind: LinkageKind::Parallel,
            kingpin_arm_m: 0.155,
            steered_mass_kg: 40.0,
            axle_load_n: 9813.3,
            tyre_road_friction: 0.7,
            tyre_width_m: 0.15,
            kingpin_offset_m: 0.02,
            scrub_residual_fraction: 0.1,
            scrub_decay_speed_m_per_s: 0.5,
            pneumatic_trail_m: 0.03,
            caster_trail_m: 0.02,
            kingpin_spacing_m: 1.2,
            ackermann_arm_angle_rad: 36.0 * PI / 180.0,
            rod_end_half_span_m: 0.30,
        }
    }
}

impl LinkageParams {
    /// Standstill kingpin torque of the whole axle, N·m, paper Eq 1:
    /// T_W = W·u·√(B²/8 + E²). With the defaults 389.3 N·m (the paper prints 388.37).
    pub fn standstill_kingpin_torque_nm(&self) -> f64 {
        self.axle_load_n
            * self.tyre_road_friction
            * libm::sqrt(self.tyre_width_m * self.tyre_width_m / 8.0 + sq(self.kingpin_offset_m))
    }
}

/// Target ring on the piston rod and photo sensors P1 (left limit), P2 (right
/// limit), P3 (centre), paper Fig 2. Positions are along the cylinder axis in the
/// frame fixed to the cylinder body, + towards left steering, ring at 0 when the
/// piston is centred.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorParams {
    /// Width of the target ring along the rod, m. Default 4 mm.
    pub ring_width_m: f64,
    /// Width of each light beam, m. Default 1 mm (small photo-interrupter).
    pub beam_width_m: f64,
    /// P1 (left limit) position, m. Default r_K·sin 60° + 2.5 mm = 0.13673 m, so the
    /// ring's leading edge reaches the beam at 60° of wheel angle.
    pub p1_position_m: f64,
    /// P2 (right limit) position, m. Default −0.13673 m (mirror of P1).
    pub p2_position_m: f64,
    /// P3 (centre) position, m. Default 0.
    pub p3_position_m: f64,
    /// Wheel-angle sensor (WAS): half its measuring range, rad; −range..+range maps
    /// onto 0.5–4.5 V. 0 = no WAS fitted, the default: the paper's tractor has none
    /// (the relay circuits read only P1–P3). A fitted one: ±70° in `mf135-was`
    /// (assumed: beyond the 60° lock with margin, so the sensor never saturates in
    /// use). The sensor itself is `sbs_machine::was`.
    pub was_range_rad: f64,
    /// WAS: ADC resolution, bits over 0..5 V (a whole number, 1..=24). Default 12
    /// (assumed: the usual resolution of an off-highway ECU's analogue inputs; with
    /// ±70° one step is 0.043°).
    pub was_resolution_bits: f64,
    /// WAS: standard deviation of its noise, rad. Default 0.1° (assumed: a Hall
    /// rotary sensor's noise is of the order of 0.1 % of its span, 0.14° for 140°;
    /// well inside the "noise < 3 % of full scale" a PVED-CLS asks of its WAS,
    /// DESIGN.md §9).
    pub was_noise_rad: f64,
    /// WAS: sample rate, Hz (sample-and-hold between samples). Default 100 Hz
    /// (assumed: a 10 ms analogue-input task; AgOpenGPS's steer loop runs at 40 Hz,
    /// DESIGN.md §9).
    pub was_sample_rate_hz: f64,
    /// WAS: seed of its noise generator (a whole number, 0..=2^53). Default 1: any
    /// fixed seed keeps runs reproducible bit for bit.
    pub was_seed: f64,
    /// The main line's pressure sensor. Default none: the paper's tractor has none
    /// and its relay circuits could not read one.
    pub main_pressure_sensor: PressureSensorKind,
    /// Pressure switch: closes at this pressure (rising), Pa. Default 50 bar (assumed:
    /// between the 0 bar of a stopped pump and the ≈ 125 bar the running pump holds
    /// against the closed-centre valve and the relief, docs/plant.md).
    pub main_pressure_switch_pa: f64,
    /// Pressure switch: opens this far below its set point (falling), Pa; below the
    /// set point. Default 10 bar (assumed: adjustable hydraulic pressure switches
    /// have a few to 15 % of their range as hysteresis).
    pub main_pressure_switch_hysteresis_pa: f64,
    /// Pressure transducer: full scale, Pa; 0..range maps onto 0.5–4.5 V. Default
    /// 250 bar (assumed: a standard catalogue range about twice the 125 bar relief
    /// setting, so relief peaks stay in range).
    pub main_pressure_range_pa: f64,
    /// Pressure transducer: ADC resolution, bits over 0..5 V (a whole number,
    /// 1..=24). Default 12, as the WAS.
    pub main_pressure_resolution_bits: f64,
}

/// The main line's pressure sensor (paper Fig 9: the pump line).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PressureSensorKind {
    /// None fitted (the paper's tractor).
    None,
    /// A pressure switch (set point, hysteresis; closed above).
    Switch,
    /// A pressure transducer (range, ADC resolution).
    Transducer,
}

impl Default for SensorParams {
    fn default() -> Self {
        let edge = 0.155 * libm::sin(PI / 3.0) + 0.5 * (0.004 + 0.001);
        Self {
            ring_width_m: 0.004,
            beam_width_m: 0.001,
            p1_position_m: edge,
            p2_position_m: -edge,
            p3_position_m: 0.0,
            was_range_rad: 0.0,
            was_resolution_bits: 12.0,
            was_noise_rad: 0.1 * PI / 180.0,
            was_sample_rate_hz: 100.0,
            was_seed: 1.0,
            main_pressure_sensor: PressureSensorKind::None,
            main_pressure_switch_pa: 50.0 * BAR,
            main_pressure_switch_hysteresis_pa: 10.0 * BAR,
            main_pressure_range_pa: 250.0 * BAR,
            main_pressure_resolution_bits: 12.0,
        }
    }
}

/// Kinematic single-track (bicycle) vehicle.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleKinematicsParams {
    /// Wheelbase L, m. Default 1.82 m (Massey-Ferguson 135).
    pub wheelbase_m: f64,
}

impl Default for VehicleKinematicsParams {
    fn default() -> Self {
        Self { wheelbase_m: 1.82 }
    }
}

/// A parameter outside its valid range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// `section.field` name, as in the vehicle TOML without unit suffix.
    pub field: &'static str,
    /// What is wrong.
    pub reason: &'static str,
    /// For a check against other fields: the bound the value broke, in the SI unit of
    /// `field`, as (relation, value), e.g. `("x <", 0.1519)` for a half stroke that
    /// must stay below 98 % of a 155 mm kingpin arm. A loader converts it to the file's
    /// unit so the user sees the limit, not only the rule.
    pub limit_si: Option<(&'static str, f64)>,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.reason)
    }
}

fn positive(v: f64, field: &'static str) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            field,
            reason: "must be a finite number > 0",
            limit_si: None,
        })
    }
}

/// A whole number within lo..=hi (bit counts, seeds).
fn whole_in(v: f64, lo: f64, hi: f64, field: &'static str) -> Result<(), ParamError> {
    if v.is_finite() && v >= lo && v <= hi && libm::floor(v) == v {
        Ok(())
    } else {
        Err(ParamError {
            field,
            reason: "must be a whole number within its range",
            limit_si: None,
        })
    }
}

fn non_negative(v: f64, field: &'static str) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            field,
            reason: "must be a finite number >= 0",
            limit_si: None,
        })
    }
}

fn check_valve(v: &DirectionalValveParams, name: &'static str) -> Result<(), ParamError> {
    positive(v.spool_natural_frequency_rad_per_s, name)?;
    positive(v.spool_damping_ratio, name)?;
    positive(v.max_area_m2, name)?;
    non_negative(v.leakage_m3_per_s_per_pa, name)?;
    if !(0.0..0.95).contains(&v.overlap_fraction) {
        return Err(ParamError {
            field: name,
            reason: "overlap fraction must be in 0..0.95",
            limit_si: None,
        });
    }
    check_solenoid(&v.solenoid, name)
}

fn check_solenoid(s: &SolenoidParams, name: &'static str) -> Result<(), ParamError> {
    positive(s.rated_current_a, name)?;
    // The coil keys set every solenoid alike, so the errors name the file's keys.
    if !(s.release_current_a > 0.0 && s.release_current_a.is_finite()) {
        return Err(ParamError {
            field: "hydraulics.coil_release_current",
            reason: "a solenoid's release current must be > 0 (an armature that never releases \
                     would hold its valve open with no current)",
            limit_si: Some(("x >", 0.0)),
        });
    }
    if s.pickup_current_a.is_nan() || s.release_current_a >= s.pickup_current_a {
        return Err(ParamError {
            field: "hydraulics.coil_release_current",
            reason: "a solenoid needs release current < pick-up current (hysteresis: the \
                     closed gap holds at less current than pulls it in)",
            limit_si: Some(("x <", s.pickup_current_a)),
        });
    }
    if s.pickup_current_a > s.rated_current_a {
        return Err(ParamError {
            field: "hydraulics.coil_pickup_current",
            reason: "a solenoid must pick up at its rated current (pick-up <= rated)",
            limit_si: Some(("x <=", s.rated_current_a)),
        });
    }
    Ok(())
}

impl PlantParams {
    /// Check every field for physical sense; the plant assumes these hold.
    pub fn validate(&self) -> Result<(), ParamError> {
        let h = &self.hydraulics;
        positive(h.oil_density_kg_per_m3, "hydraulics.oil_density")?;
        positive(h.bulk_modulus_pa, "hydraulics.bulk_modulus")?;
        positive(h.discharge_coefficient, "hydraulics.discharge_coefficient")?;
        positive(
            h.orifice_transition_pressure_pa,
            "hydraulics.orifice_transition_pressure",
        )?;
        non_negative(h.pump_flow_m3_per_s, "hydraulics.pump_flow")?;
        positive(h.pump_rated_speed_rpm, "hydraulics.pump_rated_speed")?;
        non_negative(h.pump_leakage_m3_per_s_per_pa, "hydraulics.pump_leakage")?;
        positive(h.pump_line_volume_m3, "hydraulics.pump_line_volume")?;
        positive(h.relief_pressure_pa, "hydraulics.relief_pressure")?;
        positive(h.relief_override_pa, "hydraulics.relief_override")?;
        positive(h.relief_rated_flow_m3_per_s, "hydraulics.relief_rated_flow")?;
        // A relief valve is sized for the pump's full flow: one that passes less at its
        // rated override lets the line pressure climb to crack + override·Q/Q_rated
        // (the linear relief of docs/plant.md), e.g. 950 bar for 1000 L/min through a
        // 12 L/min valve, a number the tool must not print as a result (issue 16).
        if h.pump_flow_m3_per_s > h.relief_rated_flow_m3_per_s {
            return Err(ParamError {
                field: "hydraulics.pump_flow",
                reason: "pump flow must not exceed relief_rated_flow_l_per_min (a relief valve \
                         passes the pump's full flow at its rated override)",
                limit_si: Some(("x <=", h.relief_rated_flow_m3_per_s)),
            });
        }
        if let Some(q) = h.flow_control_m3_per_s {
            positive(q, "hydraulics.flow_control")?;
        }
        positive(h.flow_control_min_drop_pa, "hydraulics.flow_control_min_drop")?;
        check_valve(&h.main_valve, "hydraulics.main_valve")?;
        positive(h.shutoff_open_area_m2, "hydraulics.shutoff_open_area")?;
        non_negative(h.shutoff_leakage_area_m2, "hydraulics.shutoff_leakage_area")?;
        non_negative(h.valve_centre_area_m2, "hydraulics.valve_centre_area")?;
        non_negative(h.hose_burst_area_m2, "hydraulics.hose_burst_area")?;
        positive(h.shutoff_time_constant_s, "hydraulics.shutoff_time_constant")?;
        check_solenoid(&h.shutoff_solenoid, "hydraulics.shutoff_solenoid")?;
        non_negative(h.coil_diode_drop_v, "hydraulics.coil_diode_drop")?;
        positive(h.coil_clamp_voltage_v, "hydraulics.coil_clamp_voltage")?;
        positive(h.cylinder_bore_m, "hydraulics.cylinder_bore")?;
        positive(h.cylinder_rod_m, "hydraulics.cylinder_rod")?;
        if h.cylinder_rod_m >= h.cylinder_bore_m {
            return Err(ParamError {
                field: "hydraulics.cylinder_rod",
                reason: "rod must be thinner than the bore",
                limit_si: Some(("x <", h.cylinder_bore_m)),
            });
        }
        positive(h.cylinder_half_stroke_m, "hydraulics.cylinder_half_stroke")?;
        positive(h.cylinder_dead_volume_m3, "hydraulics.cylinder_dead_volume")?;
        non_negative(h.cylinder_leakage_m3_per_s_per_pa, "hydraulics.cylinder_leakage")?;
        non_negative(h.seal_coulomb_friction_n, "hydraulics.seal_coulomb_friction")?;
        non_negative(
            h.seal_viscous_friction_n_s_per_m,
            "hydraulics.seal_viscous_friction",
        )?;
        positive(
            h.friction_velocity_scale_m_per_s,
            "hydraulics.friction_velocity_scale",
        )?;
        non_negative(h.piston_mass_kg, "hydraulics.piston_mass")?;
        positive(h.end_stop_stiffness_n_per_m, "hydraulics.end_stop_stiffness")?;
        non_negative(h.end_stop_damping_n_s_per_m, "hydraulics.end_stop_damping")?;
        non_negative(
            h.aux_pump_displacement_m3_per_rev,
            "hydraulics.aux_pump_displacement",
        )?;
        non_negative(h.aux_pump_leakage_m3_per_s_per_pa, "hydraulics.aux_pump_leakage")?;
        positive(h.aux_line_volume_m3, "hydraulics.aux_line_volume")?;
        positive(h.aux_relief_pressure_pa, "hydraulics.aux_relief_pressure")?;
        positive(h.aux_relief_override_pa, "hydraulics.aux_relief_override")?;
        positive(
            h.aux_relief_rated_flow_m3_per_s,
            "hydraulics.aux_relief_rated_flow",
        )?;
        check_valve(&h.aux_valve, "hydraulics.aux_valve")?;
        positive(h.aux_motor_rated_voltage_v, "hydraulics.aux_motor_rated_voltage")?;
        positive(
            h.aux_motor_no_load_speed_rad_per_s,
            "hydraulics.aux_motor_no_load_speed",
        )?;
        positive(h.aux_motor_resistance_ohm, "hydraulics.aux_motor_resistance")?;
        positive(h.aux_motor_inertia_kg_m2, "hydraulics.aux_motor_inertia")?;
        non_negative(
            h.aux_motor_friction_torque_n_m,
            "hydraulics.aux_motor_friction_torque",
        )?;
        non_negative(
            h.secondary_reservoir_volume_m3,
            "hydraulics.secondary_reservoir_volume",
        )?;

        let l = &self.linkage;
        positive(l.kingpin_arm_m, "linkage.kingpin_arm")?;
        non_negative(l.steered_mass_kg, "linkage.steered_mass")?;
        if l.steered_mass_kg + h.piston_mass_kg <= 0.0 {
            return Err(ParamError {
                field: "linkage.steered_mass",
                reason: "steered mass plus piston mass must be > 0",
                limit_si: None,
            });
        }
        non_negative(l.axle_load_n, "linkage.axle_load")?;
        non_negative(l.tyre_road_friction, "linkage.tyre_road_friction")?;
        non_negative(l.tyre_width_m, "linkage.tyre_width")?;
        non_negative(l.kingpin_offset_m, "linkage.kingpin_offset")?;
        if !(0.0..=1.0).contains(&l.scrub_residual_fraction) {
            return Err(ParamError {
                field: "linkage.scrub_residual_fraction",
                reason: "must be in 0..1",
                limit_si: None,
            });
        }
        positive(l.scrub_decay_speed_m_per_s, "linkage.scrub_decay_speed")?;
        non_negative(l.pneumatic_trail_m, "linkage.pneumatic_trail")?;
        non_negative(l.caster_trail_m, "linkage.caster_trail")?;
        match l.kind {
            LinkageKind::Parallel => {
                if h.cylinder_half_stroke_m >= 0.98 * l.kingpin_arm_m {
                    return Err(ParamError {
                        field: "hydraulics.cylinder_half_stroke",
                        reason: "half stroke must stay below 98 % of the kingpin arm (s = r_K·sin δ)",
                        limit_si: Some(("x <", 0.98 * l.kingpin_arm_m)),
                    });
                }
            }
            LinkageKind::Trapezoid => {
                positive(l.kingpin_spacing_m, "linkage.kingpin_spacing")?;
                positive(l.rod_end_half_span_m, "linkage.rod_end_half_span")?;
                if !(0.0..0.7).contains(&l.ackermann_arm_angle_rad) {
                    return Err(ParamError {
                        field: "linkage.ackermann_arm_angle",
                        reason: "must be in 0..40 degrees",
                        limit_si: None,
                    });
                }
                let tie = 0.5 * l.kingpin_spacing_m + l.kingpin_arm_m * libm::sin(l.ackermann_arm_angle_rad)
                    - l.rod_end_half_span_m;
                if tie <= 2.0 * h.cylinder_half_stroke_m {
                    return Err(ParamError {
                        field: "linkage.rod_end_half_span",
                        reason: "tie rods must be longer than the full stroke",
                        limit_si: Some((
                            "x <",
                            0.5 * l.kingpin_spacing_m
                                + l.kingpin_arm_m * libm::sin(l.ackermann_arm_angle_rad)
                                - 2.0 * h.cylinder_half_stroke_m,
                        )),
                    });
                }
                // The inner arm end can move at most r_K·(1 − sin β0) towards the
                // tie rod before it lines up with it (toggle); keep a margin.
                let reach = l.kingpin_arm_m * (1.0 - libm::sin(l.ackermann_arm_angle_rad));
                if h.cylinder_half_stroke_m >= 0.9 * reach {
                    return Err(ParamError {
                        field: "hydraulics.cylinder_half_stroke",
                        reason: "half stroke must stay below 90 % of r_K·(1 − sin β0) (arm toggle)",
                        limit_si: Some(("x <", 0.9 * reach)),
                    });
                }
            }
        }

        let s = &self.sensors;
        positive(s.ring_width_m, "sensors.ring_width")?;
        non_negative(s.beam_width_m, "sensors.beam_width")?;
        for (v, name) in [
            (s.p1_position_m, "sensors.p1_position"),
            (s.p2_position_m, "sensors.p2_position"),
            (s.p3_position_m, "sensors.p3_position"),
        ] {
            if !v.is_finite() || v.abs() > h.cylinder_half_stroke_m + s.ring_width_m {
                return Err(ParamError {
                    field: name,
                    reason: "sensor must sit within the ring's travel (half stroke + ring width)",
                    limit_si: Some(("|x| ≤", h.cylinder_half_stroke_m + s.ring_width_m)),
                });
            }
        }
        if s.p2_position_m >= s.p3_position_m {
            return Err(ParamError {
                field: "sensors.p2_position",
                reason: "need P2 (right) < P3 (centre) < P1 (left)",
                limit_si: Some(("x <", s.p3_position_m)),
            });
        }
        if s.p3_position_m >= s.p1_position_m {
            return Err(ParamError {
                field: "sensors.p1_position",
                reason: "need P2 (right) < P3 (centre) < P1 (left)",
                limit_si: Some(("x >", s.p3_position_m)),
            });
        }
        non_negative(s.was_range_rad, "sensors.was_range")?;
        if s.was_range_rad >= PI {
            return Err(ParamError {
                field: "sensors.was_range",
                reason: "the WAS's half range must stay below 180°",
                limit_si: Some(("x <", PI)),
            });
        }
        whole_in(s.was_resolution_bits, 1.0, 24.0, "sensors.was_resolution")?;
        non_negative(s.was_noise_rad, "sensors.was_noise")?;
        positive(s.was_sample_rate_hz, "sensors.was_sample_rate")?;
        whole_in(s.was_seed, 0.0, 9_007_199_254_740_992.0, "sensors.was_seed")?;
        positive(s.main_pressure_switch_pa, "sensors.main_pressure_switch")?;
        non_negative(
            s.main_pressure_switch_hysteresis_pa,
            "sensors.main_pressure_switch_hysteresis",
        )?;
        if s.main_pressure_switch_hysteresis_pa >= s.main_pressure_switch_pa {
            return Err(ParamError {
                field: "sensors.main_pressure_switch_hysteresis",
                reason: "the switch's hysteresis must be below its set point (it would never open)",
                limit_si: Some(("x <", s.main_pressure_switch_pa)),
            });
        }
        positive(s.main_pressure_range_pa, "sensors.main_pressure_range")?;
        whole_in(
            s.main_pressure_resolution_bits,
            1.0,
            24.0,
            "sensors.main_pressure_resolution",
        )?;
        positive(self.vehicle.wheelbase_m, "vehicle.wheelbase")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        PlantParams::default().validate().unwrap();
    }

    #[test]
    fn eq1_kingpin_torque_matches_paper_rounding() {
        // Paper: T_W = 388.37 N·m, F_W = T_W/r_K = 2505.6 N. Our exact evaluation of
        // Eq 1 gives 389.3 N·m; the paper's figure is 0.25 % lower (its rounding).
        let l = LinkageParams::default();
        let t = l.standstill_kingpin_torque_nm();
        assert!((t - 388.37).abs() / 388.37 < 0.003, "{t}");
    }

    #[test]
    fn default_p1_edge_is_at_sixty_degrees() {
        let s = SensorParams::default();
        let edge = s.p1_position_m - 0.5 * (s.ring_width_m + s.beam_width_m);
        let delta = libm::asin(edge / LinkageParams::default().kingpin_arm_m);
        assert!((delta.to_degrees() - 60.0).abs() < 1e-9);
    }

    #[test]
    fn sensor_counts_must_be_whole_and_the_switch_must_open_again() {
        let mut p = PlantParams::default();
        p.sensors.was_resolution_bits = 12.5;
        assert_eq!(p.validate().unwrap_err().field, "sensors.was_resolution");
        let mut p = PlantParams::default();
        p.sensors.was_seed = 0.25;
        assert_eq!(p.validate().unwrap_err().field, "sensors.was_seed");
        let mut p = PlantParams::default();
        p.sensors.main_pressure_switch_hysteresis_pa = p.sensors.main_pressure_switch_pa;
        assert_eq!(
            p.validate().unwrap_err().field,
            "sensors.main_pressure_switch_hysteresis"
        );
        let mut p = PlantParams::default();
        p.sensors.was_range_rad = PI;
        assert_eq!(p.validate().unwrap_err().field, "sensors.was_range");
    }

    #[test]
    fn rejects_rod_thicker_than_bore() {
        let mut p = PlantParams::default();
        p.hydraulics.cylinder_rod_m = 0.05;
        assert_eq!(p.validate().unwrap_err().field, "hydraulics.cylinder_rod");
    }

    #[test]
    fn relief_that_cannot_pass_the_pump_flow_is_refused() {
        let mut p = PlantParams::default();
        p.hydraulics.pump_flow_m3_per_s = 1.01 * p.hydraulics.relief_rated_flow_m3_per_s;
        assert_eq!(p.validate().unwrap_err().field, "hydraulics.pump_flow");
        p.hydraulics.relief_rated_flow_m3_per_s = p.hydraulics.pump_flow_m3_per_s;
        p.validate().unwrap();
    }

    #[test]
    fn rejects_stroke_longer_than_arm() {
        let mut p = PlantParams::default();
        p.hydraulics.cylinder_half_stroke_m = 0.16;
        assert!(p.validate().is_err());
    }

    #[test]
    fn solenoid_latches_between_pickup_and_release() {
        let s = SolenoidParams::default();
        assert!(!s.latch(false, 0.0));
        // inside the hysteresis band the state is kept, either polarity
        let mid = 0.5 * (s.pickup_current_a + s.release_current_a);
        assert!(!s.latch(false, mid));
        assert!(s.latch(true, mid));
        assert!(s.latch(true, -mid));
        assert!(s.latch(false, s.pickup_current_a));
        assert!(s.latch(false, -s.rated_current_a));
        assert!(!s.latch(true, s.release_current_a));
        assert_eq!(SolenoidParams::travel(true), 1.0);
        assert_eq!(SolenoidParams::travel(false), 0.0);
    }

    #[test]
    fn solenoid_needs_release_below_pickup_below_rated() {
        let mut p = PlantParams::default();
        p.hydraulics.main_valve.solenoid.release_current_a =
            p.hydraulics.main_valve.solenoid.pickup_current_a;
        let e = p.validate().unwrap_err();
        assert_eq!(e.field, "hydraulics.coil_release_current");
        assert_eq!(e.limit_si, Some(("x <", 0.875)));
        let mut p = PlantParams::default();
        p.hydraulics.shutoff_solenoid.pickup_current_a = 1.3;
        assert_eq!(p.validate().unwrap_err().field, "hydraulics.coil_pickup_current");
        let mut p = PlantParams::default();
        p.hydraulics.aux_valve.solenoid.release_current_a = 0.0;
        assert_eq!(p.validate().unwrap_err().field, "hydraulics.coil_release_current");
    }
}
