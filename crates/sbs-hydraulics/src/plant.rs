//! The plant: hydraulic circuit of paper Fig 9 + cylinder + linkage + vehicle, and
//! its fixed-step integrator.
//!
//! # Circuit (hydraulic nodes, gauge pressure, tank at 0)
//! - **P**: main pump line. Pump (engine driven, leakage) in; relief valve to tank;
//!   out through the pressure-compensated flow control valve and the main 4/3 valve
//!   (edges P→A, P→B) and the normally-open shut-off valves to the chambers.
//! - **X**: auxiliary pump line (paper Figs 8, 9). Electric motor-pump from the
//!   secondary reservoir with a check valve at its inlet (no backflow through the
//!   pump), its own relief valve, its own 4/3 valve straight to the chambers,
//!   returns to the secondary reservoir.
//! - **A**, **B**: cylinder chambers with their hoses. Pressure in A pushes the rod
//!   towards +s (steers left); cross-piston leakage A↔B.
//!
//! Orifices in series on one path (flow control metering orifice, valve edge,
//! shut-off valve) are combined exactly into one area (square-root law), so the
//! short line between the main valve and the shut-off valve is not a separate node.
//!
//! # Integrator
//! Linearly implicit (Rosenbrock–)Euler on the stiff core (p_P, p_X, p_A, p_B, v, s)
//! with the analytic Jacobian of the stiff terms (orifice and relief slopes, chamber
//! capacitances, piston areas, friction and end-stop slopes), solved by structured
//! elimination (two scalar nodes, then a 2×2 system). The spool lags and the
//! shut-off valve lag are linear and are advanced exactly (zero-order hold); the
//! auxiliary motor speed semi-implicitly; the vehicle with the arc chord. See
//! docs/plant.md for the choice of step (1e-4 s).
//!
//! Every flow used in the step is the linearised flow at the new state, so the oil
//! volume ledger (pumped = returned + displaced + compressed) closes to round-off.

use crate::components::{
    bulk_modulus, edge_area, flow_control, orifice, pressure_after, relief, series_area, smooth_sign_eps_sq,
    Flow, SecondOrderLag,
};
use fast::{AuxIdle, MainClosed};

#[path = "plant_fast.rs"]
pub(crate) mod fast;
#[path = "plant_rosenbrock.rs"]
pub(crate) mod rosenbrock;
use crate::faults::{FaultSet, PlantFault};
use crate::linkage::{Linkage, LinkagePose};
use crate::params::{HydraulicsParams, ParamError, PlantParams, SolenoidParams, ValveCentre, G_STANDARD};
use crate::vehicle::{turning_radius_m, VehicleState};
use core::f64::consts::PI;

/// Inputs held constant over one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantInputs {
    /// Current in main valve coil SA, A: opens P→A, B→T, steers left.
    pub sa_current_a: f64,
    /// Current in main valve coil SB, A: opens P→B, A→T, steers right.
    pub sb_current_a: f64,
    /// Current in the auxiliary valve's left coil, A (aux P→A).
    pub aux_left_current_a: f64,
    /// Current in the auxiliary valve's right coil, A (aux P→B).
    pub aux_right_current_a: f64,
    /// Current in shut-off solenoid V1, A (Fig 8). Energised = the main line to
    /// chamber A closed (which line each valve closes is this project's reading: the
    /// paper says only that the two "close the oil ducts of the main steering system
    /// to the steering cylinder").
    pub v1_current_a: f64,
    /// Current in shut-off solenoid V2, A. Energised = the main line to chamber B
    /// closed.
    pub v2_current_a: f64,
    /// Voltage of the drive behind the auxiliary DC motor M's armature while its circuit
    /// is closed, V: the drive's open-circuit (Thévenin) voltage, behind
    /// [`Self::aux_motor_source_resistance_ohm`].
    pub aux_motor_voltage_v: f64,
    /// Resistance of the drive in series with the armature, Ω: 0 for a relay straight
    /// across the supply (the default); the Thévenin resistance of a relay network
    /// that feeds the motor through its fuse, diodes and other loads (Fig 8), so the
    /// current follows the rotor's speed within a tick as the network's would.
    pub aux_motor_source_resistance_ohm: f64,
    /// The auxiliary motor's armature circuit is open: no current flows whatever the
    /// voltage or the rotor's speed (the ECU's motor relay or Fig 8's diodes off, the
    /// winding broken). Closed (`false`, the default), the armature carries
    /// (V − k·ω)/(R + R_s) either way; 0 V through a closed circuit is a short that
    /// brakes a turning rotor.
    pub aux_motor_circuit_open: bool,
    /// Engine speed driving the main pump, rpm (0 = engine off).
    pub engine_speed_rpm: f64,
    /// Vehicle forward speed, m/s.
    pub vehicle_speed_m_per_s: f64,
}

/// Number of states in [`PlantState::to_array`].
pub const N_STATES: usize = 17;

/// The plant's state. All fields SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantState {
    /// Main pump line pressure p_P, Pa gauge.
    pub pump_pressure_pa: f64,
    /// Auxiliary pump line pressure p_X, Pa gauge.
    pub aux_pressure_pa: f64,
    /// Chamber A pressure, Pa gauge.
    pub chamber_a_pa: f64,
    /// Chamber B pressure, Pa gauge.
    pub chamber_b_pa: f64,
    /// Piston/rod position from centre, m, + = towards left steering.
    pub rod_position_m: f64,
    /// Rod velocity, m/s.
    pub rod_velocity_m_per_s: f64,
    /// Main spool position, −1..1 (+ = SA side).
    pub main_spool: f64,
    /// Main spool velocity, 1/s.
    pub main_spool_rate_per_s: f64,
    /// Auxiliary spool position, −1..1 (+ = left coil).
    pub aux_spool: f64,
    /// Auxiliary spool velocity, 1/s.
    pub aux_spool_rate_per_s: f64,
    /// Shut-off valve V1 (chamber A line) closure 0 (open) .. 1 (closed).
    pub v1_closure: f64,
    /// Shut-off valve V2 (chamber B line) closure 0 (open) .. 1 (closed).
    pub v2_closure: f64,
    /// Auxiliary motor speed, rad/s.
    pub aux_motor_speed_rad_per_s: f64,
    /// Oil in the secondary reservoir, m³.
    pub secondary_reservoir_m3: f64,
    /// Vehicle pose.
    pub vehicle: VehicleState,
}

impl PlantState {
    /// At rest, straight ahead, pressures at 0 gauge, reservoir full.
    pub fn initial(p: &PlantParams) -> Self {
        Self {
            pump_pressure_pa: 0.0,
            aux_pressure_pa: 0.0,
            chamber_a_pa: 0.0,
            chamber_b_pa: 0.0,
            rod_position_m: 0.0,
            rod_velocity_m_per_s: 0.0,
            main_spool: 0.0,
            main_spool_rate_per_s: 0.0,
            aux_spool: 0.0,
            aux_spool_rate_per_s: 0.0,
            v1_closure: 0.0,
            v2_closure: 0.0,
            aux_motor_speed_rad_per_s: 0.0,
            secondary_reservoir_m3: p.hydraulics.secondary_reservoir_volume_m3,
            vehicle: VehicleState::default(),
        }
    }

    /// Flatten for a general ODE solver (order: p_P, p_X, p_A, p_B, s, v, x_main,
    /// ẋ_main, x_aux, ẋ_aux, V1 closure, V2 closure, ω_aux, reservoir, X, Y, ψ).
    pub fn to_array(&self) -> [f64; N_STATES] {
        let (x_m, y_m) = self.vehicle.position_m();
        [
            self.pump_pressure_pa,
            self.aux_pressure_pa,
            self.chamber_a_pa,
            self.chamber_b_pa,
            self.rod_position_m,
            self.rod_velocity_m_per_s,
            self.main_spool,
            self.main_spool_rate_per_s,
            self.aux_spool,
            self.aux_spool_rate_per_s,
            self.v1_closure,
            self.v2_closure,
            self.aux_motor_speed_rad_per_s,
            self.secondary_reservoir_m3,
            x_m,
            y_m,
            self.vehicle.heading_rad(),
        ]
    }

    /// Inverse of [`Self::to_array`].
    pub fn from_array(y: &[f64; N_STATES]) -> Self {
        Self {
            pump_pressure_pa: y[0],
            aux_pressure_pa: y[1],
            chamber_a_pa: y[2],
            chamber_b_pa: y[3],
            rod_position_m: y[4],
            rod_velocity_m_per_s: y[5],
            main_spool: y[6],
            main_spool_rate_per_s: y[7],
            aux_spool: y[8],
            aux_spool_rate_per_s: y[9],
            v1_closure: y[10],
            v2_closure: y[11],
            aux_motor_speed_rad_per_s: y[12],
            secondary_reservoir_m3: y[13],
            vehicle: VehicleState::new(y[14], y[15], y[16]),
        }
    }
}

/// What the plant shows after a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantOutputs {
    /// Simulated time, s.
    pub time_s: f64,
    /// Cylinder (rod) position from centre, m, + = left.
    pub cylinder_position_m: f64,
    /// Cylinder velocity, m/s.
    pub cylinder_velocity_m_per_s: f64,
    /// Target ring position along the cylinder frame, m (Fig 2).
    pub ring_position_m: f64,
    /// Whether the ring is in front of P1 (left limit), P2 (right limit), P3 (centre).
    /// The sensor's contact is open while this is true (DESIGN.md §3).
    pub target_in_front: [bool; 3],
    /// Left wheel angle, rad, + = left (ISO 8855).
    pub wheel_angle_left_rad: f64,
    /// Right wheel angle, rad.
    pub wheel_angle_right_rad: f64,
    /// Single-track (mean) wheel angle, rad: cot δ = (cot δ_L + cot δ_R)/2.
    pub wheel_angle_mean_rad: f64,
    /// Main pump line pressure, Pa.
    pub pump_pressure_pa: f64,
    /// Auxiliary pump line pressure, Pa.
    pub aux_pressure_pa: f64,
    /// Chamber A pressure, Pa.
    pub chamber_a_pa: f64,
    /// Chamber B pressure, Pa.
    pub chamber_b_pa: f64,
    /// Main pump delivery (after internal leakage), m³/s.
    pub pump_flow_m3_per_s: f64,
    /// Main relief valve flow, m³/s.
    pub relief_flow_m3_per_s: f64,
    /// Hydraulic power the main pump delivers, p_P·q_pump, W.
    pub pump_power_w: f64,
    /// Power lost as heat over the main relief valve, p_P·q_relief, W (with a fixed
    /// pump and a closed-centre valve this is most of the pump power while holding).
    pub relief_power_w: f64,
    /// Net flow into chamber A from both valves, m³/s.
    pub flow_into_a_m3_per_s: f64,
    /// Net flow into chamber B from both valves, m³/s.
    pub flow_into_b_m3_per_s: f64,
    /// Flow back to the main tank (relief + valve returns + unloading path + burst
    /// hoses), m³/s.
    pub tank_return_m3_per_s: f64,
    /// Flow through the main valve's neutral P→T passage (open or tandem centre),
    /// m³/s.
    pub unloading_flow_m3_per_s: f64,
    /// Flow out of burst hoses to tank (faults `hose_a`/`hose_b`/`hose_p` `burst`),
    /// m³/s; part of [`Self::tank_return_m3_per_s`].
    pub leak_flow_m3_per_s: f64,
    /// Auxiliary pump delivery, m³/s.
    pub aux_pump_flow_m3_per_s: f64,
    /// Auxiliary motor current, A.
    pub aux_motor_current_a: f64,
    /// Auxiliary motor speed, rad/s.
    pub aux_motor_speed_rad_per_s: f64,
    /// Main spool position −1..1.
    pub main_spool: f64,
    /// Auxiliary spool position −1..1.
    pub aux_spool: f64,
    /// Shut-off valve V1 (A line) closure 0..1.
    pub v1_closure: f64,
    /// Shut-off valve V2 (B line) closure 0..1.
    pub v2_closure: f64,
    /// Oil in the secondary reservoir, m³.
    pub secondary_reservoir_m3: f64,
    /// Vehicle rear-axle X, m.
    pub vehicle_x_m: f64,
    /// Vehicle rear-axle Y, m.
    pub vehicle_y_m: f64,
    /// Vehicle heading, rad.
    pub heading_rad: f64,
    /// Turning radius of the rear-axle centre, m (signed, + = left; ∞ straight).
    pub turning_radius_m: f64,
}

/// The linkage terms of the step: the sum of both transmission ratios and tan of
/// the single-track angle.
#[derive(Clone, Copy, Debug)]
struct PoseTerms {
    n_sum: f64,
    tan_mean: f64,
}

impl PoseTerms {
    #[inline(always)]
    fn new(p: &LinkagePose) -> Self {
        Self {
            n_sum: p.left.ratio_rad_per_m + p.right.ratio_rad_per_m,
            tan_mean: p.tan_mean(),
        }
    }
}

/// Cumulative oil volumes since the start, m³ (for the conservation check).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VolumeLedger {
    /// Delivered by the main pump.
    pub main_pumped_m3: f64,
    /// Delivered by the auxiliary pump.
    pub aux_pumped_m3: f64,
    /// Returned to the main tank (relief + valve returns + unloading path + burst
    /// hoses).
    pub tank_return_m3: f64,
    /// Of [`Self::tank_return_m3`], what left through burst hoses (faults).
    pub leak_m3: f64,
    /// Returned to the secondary reservoir (aux relief + aux valve returns).
    pub reservoir_return_m3: f64,
    /// Stored by compression, Σ (V/β)·Δp.
    pub compressed_m3: f64,
    /// Net volume swept by the piston, (A_A − A_B)·Δs (0 for a double rod).
    pub displaced_m3: f64,
    /// Swept volume on the A side, A_A·Δs.
    pub swept_a_m3: f64,
}

impl VolumeLedger {
    /// pumped − (returned + compressed + displaced): zero up to round-off.
    pub fn residual_m3(&self) -> f64 {
        (self.main_pumped_m3 + self.aux_pumped_m3)
            - (self.tank_return_m3 + self.reservoir_return_m3 + self.compressed_m3 + self.displaced_m3)
    }
}

/// Constants derived from the parameters once.
#[derive(Clone, Copy, Debug)]
struct Consts {
    k: f64,
    p_t: f64,
    sqrt_p_t: f64,
    area_a: f64,
    area_b: f64,
    fcv_area: Option<f64>,
    relief_g: f64,
    /// Opening of the relief valve stuck open, m².
    relief_open_area: f64,
    aux_relief_g: f64,
    /// Opening of the aux relief valve stuck open, m².
    aux_relief_open_area: f64,
    mass: f64,
    torque_scrub_standstill: f64,
    motor_k: f64,
    /// The aux motor's drag torque, N·m ([`HydraulicsParams::aux_motor_friction_torque_n_m`]).
    motor_drag_nm: f64,
    /// The aux motor's and pump's inertia, kg·m².
    motor_inertia_kg_m2: f64,
    /// The aux motor's armature resistance, Ω.
    motor_resistance_ohm: f64,
    inv_beta: f64,
    inv_resistance: f64,
    inv_wheelbase: f64,
    pump_m3_per_rpm: f64,
    aux_pump_m3_per_rad: f64,
    axle_mass_kg: f64,
    /// Chamber volumes (dead + hose + swept) with the piston at centre, m³.
    vol_a_centre: f64,
    vol_b_centre: f64,
    /// Floor of a chamber volume (a tenth of the dead volume), m³.
    vol_floor: f64,
    /// ε² of the friction's smooth sign, (m/s)².
    friction_eps_sq: f64,
}

impl Consts {
    /// The auxiliary motor's armature current at the rotor speed `w_rad_per_s`, A:
    /// (V − k·ω)/(R + R_source) through a closed circuit, none through an open one
    /// ([`PlantInputs::aux_motor_circuit_open`]).
    #[inline(always)]
    fn armature_current_a(&self, u: &PlantInputs, w_rad_per_s: f64) -> f64 {
        (u.aux_motor_voltage_v - self.motor_k * w_rad_per_s) * self.armature_conductance_s(u)
    }

    /// The conductance of the auxiliary motor's armature circuit, S: 1/(R + R_source)
    /// closed, 0 open.
    #[inline(always)]
    pub(crate) fn armature_conductance_s(&self, u: &PlantInputs) -> f64 {
        if u.aux_motor_circuit_open {
            0.0
        } else if u.aux_motor_source_resistance_ohm == 0.0 {
            self.inv_resistance
        } else {
            1.0 / (self.motor_resistance_ohm + u.aux_motor_source_resistance_ohm)
        }
    }

    /// The auxiliary motor-pump's speed after a step `h_s` from `w_rad_per_s`, rad/s:
    /// J·ω̇ = k·i − T_pump − T_drag. Through a closed circuit i = (V − k·ω)/(R + R_s)
    /// is taken at the new speed (implicit in the back-EMF: `closed_inv_den` is
    /// 1/(J + h·k²/R), the step's constant for R_s = 0); through an open one i = 0.
    /// Never below 0: the inlet check valve holds the pump against turning backwards,
    /// and a rotor at rest stays there until the motor's torque exceeds the pump's and
    /// the drag.
    #[inline(always)]
    fn motor_speed_after(
        &self,
        h_s: f64,
        w_rad_per_s: f64,
        u: &PlantInputs,
        pump_torque_nm: f64,
        closed_inv_den: f64,
    ) -> f64 {
        let inertia_kg_m2 = self.motor_inertia_kg_m2;
        let g = self.armature_conductance_s(u);
        let inv_den = if g == self.inv_resistance {
            closed_inv_den
        } else {
            1.0 / (inertia_kg_m2 + h_s * self.motor_k * self.motor_k * g)
        };
        let drive_nm = self.motor_k * u.aux_motor_voltage_v * g;
        let w =
            (inertia_kg_m2 * w_rad_per_s + h_s * (drive_nm - pump_torque_nm - self.motor_drag_nm)) * inv_den;
        // written so that a NaN stays a NaN for the sanity checks
        if w < 0.0 {
            0.0
        } else {
            w
        }
    }

    /// The auxiliary motor-pump's acceleration at the speed `w_rad_per_s` with the
    /// armature current `current_a` and the pump's torque, rad/s²: the motor's torque
    /// less the pump's and the drag; at rest, none unless that is positive (the stop
    /// of [`Self::motor_speed_after`]).
    #[inline(always)]
    fn motor_acceleration(&self, w_rad_per_s: f64, current_a: f64, pump_torque_nm: f64) -> f64 {
        let net_nm = self.motor_k * current_a - pump_torque_nm - self.motor_drag_nm;
        if w_rad_per_s > 0.0 || net_nm > 0.0 {
            net_nm / self.motor_inertia_kg_m2
        } else {
            0.0
        }
    }
}

/// The road's load on the rod at one vehicle speed (recomputed when it changes).
#[derive(Clone, Copy, Debug, Default)]
struct RoadLoad {
    /// Half the axle's scrub torque (one wheel's share), N·m.
    scrub_each_nm: f64,
    /// One wheel's aligning torque per unit tan δ of the single-track angle, N·m:
    /// (pneumatic + caster trail) · ½ · m_axle · V² / L.
    align_each_per_tan_nm: f64,
}

/// Step-size dependent constants of the rod row.
#[derive(Clone, Copy, Debug, Default)]
struct RodStep {
    /// The step these are for, s.
    h_s: f64,
    /// h·A_A, m²·s.
    h_area_a: f64,
    /// −h·A_B, m²·s.
    neg_h_area_b: f64,
    /// m + h·c_viscous: the rod mass of the step before the friction slope and
    /// end-stop terms, kg.
    mass_base: f64,
}

/// The step-size dependent discretisations of one step size h: the rod row's
/// products, the motor's implicit denominator, the idle and closed-valve coefficients,
/// and, computed only once a step needs them (a spool or a shut-off valve moving), the
/// exact lag updates. A plant keeps two, for the step size of its last step and for
/// the one before ([`Plant::step`] swaps them when the step goes back to the other
/// size, as the adaptive integrator's whole and half steps do), so each is computed
/// once per step size, by the same functions: the same bits as recomputing them.
#[derive(Clone, Copy, Debug)]
struct StepConsts {
    /// The step these are for, s; NaN in a slot not filled yet (no step has its bits).
    h_s: f64,
    rod: RodStep,
    /// 1 / (J + h·k²/R) of the aux motor's step, 1/(kg·m²).
    motor_inv_den: f64,
    aux_idle: AuxIdle,
    /// The closed-valve coefficients, which also depend on the main edges' laminar
    /// leakage ([`Areas::main_leak`], i.e. on the shut-off openings) ...
    main_closed: MainClosed,
    /// ... this one (its bits): [`Self::for_main_leak`] brings them up to date.
    main_closed_leak: u64,
    /// Which of the lags below are computed for `h_s` ([`Self::MAIN_LAG`], ...): a
    /// step of a plant at rest needs none of them, and the adaptive integrator's
    /// step sizes rarely repeat, so they are not computed with the rest. The step
    /// does not test this: [`Plant::ready_lags`] computes them wherever a spool or
    /// a shut-off valve may start to move (a new step size, new coil commands, a
    /// new state), and a valve at rest on its command stays there.
    lags_ready: u8,
    main_lag: SecondOrderLag,
    aux_lag: SecondOrderLag,
    /// exp(−h/τ) of the shut-off valves' first-order lag.
    shutoff_decay: f64,
}

impl StepConsts {
    const MAIN_LAG: u8 = 1;
    const AUX_LAG: u8 = 2;
    const SHUTOFF: u8 = 4;

    /// An empty slot.
    fn none() -> Self {
        Self {
            h_s: f64::NAN,
            rod: RodStep::default(),
            motor_inv_den: 0.0,
            aux_idle: AuxIdle::default(),
            main_closed: MainClosed::default(),
            main_closed_leak: u64::MAX,
            lags_ready: 0,
            main_lag: SecondOrderLag::new(1.0, 1.0, 0.0),
            aux_lag: SecondOrderLag::new(1.0, 1.0, 0.0),
            shutoff_decay: 1.0,
        }
    }

    /// Make these the constants of a step `h` (positive, finite) with the main
    /// edges' leakage `main_leak`, m³/(s·Pa); the lags left to be computed.
    fn fill(&mut self, hp: &HydraulicsParams, c: &Consts, main_leak: f64, h: f64) {
        let km = c.motor_k;
        self.h_s = h;
        self.rod = RodStep {
            h_s: h,
            h_area_a: h * c.area_a,
            neg_h_area_b: -h * c.area_b,
            mass_base: c.mass + h * hp.seal_viscous_friction_n_s_per_m,
        };
        self.motor_inv_den = 1.0 / (hp.aux_motor_inertia_kg_m2 + h * km * km * c.inv_resistance);
        self.aux_idle = AuxIdle::new(hp, c.inv_beta, h);
        self.main_closed = MainClosed::new(hp, c, &self.aux_idle, main_leak, h);
        self.main_closed_leak = main_leak.to_bits();
        self.lags_ready = 0;
    }

    /// Recompute the closed-valve coefficients if they are not for `main_leak`.
    #[inline]
    fn for_main_leak(&mut self, hp: &HydraulicsParams, c: &Consts, main_leak: f64) {
        if self.main_closed_leak != main_leak.to_bits() {
            self.main_closed = MainClosed::new(hp, c, &self.aux_idle, main_leak, self.h_s);
            self.main_closed_leak = main_leak.to_bits();
        }
    }

    /// Compute the lags in `which` (a set of [`Self::MAIN_LAG`], ...) for `h_s`.
    #[inline(never)]
    fn compute_lags(&mut self, hp: &HydraulicsParams, which: u8) {
        let h = self.h_s;
        if which & Self::MAIN_LAG != 0 {
            let v = &hp.main_valve;
            self.main_lag =
                SecondOrderLag::new(v.spool_natural_frequency_rad_per_s, v.spool_damping_ratio, h);
        }
        if which & Self::AUX_LAG != 0 {
            let v = &hp.aux_valve;
            self.aux_lag = SecondOrderLag::new(v.spool_natural_frequency_rad_per_s, v.spool_damping_ratio, h);
        }
        if which & Self::SHUTOFF != 0 {
            self.shutoff_decay = libm::exp(-h / hp.shutoff_time_constant_s);
        }
        self.lags_ready |= which;
    }
}

/// Everything the rates depend on, evaluated at one state.
#[derive(Clone, Copy, Debug, Default)]
struct Eval {
    q_pump: Flow,
    q_rel: Flow,
    q_pa: Flow,
    q_pb: Flow,
    q_at: Flow,
    q_bt: Flow,
    /// Neutral passage P→T (open, tandem centre).
    q_pt: Flow,
    /// Burst hoses to tank from P, A, B.
    q_leak_p: Flow,
    q_leak_a: Flow,
    q_leak_b: Flow,
    q_xp: Flow,
    q_xrel: Flow,
    q_xa: Flow,
    q_xb: Flow,
    q_axt: Flow,
    q_bxt: Flow,
    q_ab: f64,
    c_ab: f64,
    cap_p: f64,
    cap_x: f64,
    cap_a: f64,
    cap_b: f64,
    force: f64,
    /// Rod mass of the linearly implicit step, M = m + h·(−∂F/∂v) + h²·(−∂F/∂s), kg.
    rod_mass: f64,
    /// Rod impulse of the step, h·(F − h·(−∂F/∂s)·v), N·s.
    rod_impulse: f64,
    /// −∂F/∂s of the end stop, N/m (0 off the stops): what the rod row's impulse
    /// is made of for a right-hand side other than the step's start
    /// (`plant_rosenbrock.rs`; the general evaluation sets it, the fast paths not).
    stop_stiffness: f64,
    motor_current: f64,
    pump_torque: f64,
    curvature: f64,
}

/// Flows of the last step (linearised, i.e. at the new state), m³/s, for the outputs.
#[derive(Clone, Copy, Debug, Default)]
struct LastFlows {
    pump: f64,
    relief: f64,
    into_a: f64,
    into_b: f64,
    tank: f64,
    unloading: f64,
    leak: f64,
    aux_pump: f64,
    motor_current: f64,
}

/// Valve areas, m², which depend only on the spool positions and shut-off closure
/// (cached between steps while those do not change).
#[derive(Clone, Copy, Debug, Default)]
struct Areas {
    key: [u64; 4],
    pa: f64,
    pb: f64,
    /// |Δp| above which the flow control valve saturates on P→A, P→B, Pa:
    /// (q_set / (k·A))², the drop at which the open edge would pass the setting
    /// (∞ without a flow control valve, for a closed edge, or when that drop lies
    /// in the orifice's regularised region, where the full evaluation decides).
    pa_saturation_pa: f64,
    pb_saturation_pa: f64,
    at: f64,
    bt: f64,
    xa: f64,
    xb: f64,
    /// Neutral passage P→T, m² (open, tandem centre; 0 for closed).
    pt: f64,
    /// Burst-hose leak orifices from P, A, B to tank, m² (faults).
    leak_p: f64,
    leak_a: f64,
    leak_b: f64,
    /// Laminar leakage of each main edge on the A side (P→A, A→T, through V1),
    /// m³/(s·Pa); also the closed-valve coefficients' g_M.
    main_leak: f64,
    /// The same on the B side (P→B, B→T, through V2).
    main_leak_b: f64,
    /// Shut-off valve openings V1 (A line), V2 (B line) (leakage + open area), m².
    shutoff_a: f64,
    shutoff_b: f64,
    /// Both sides' leakage equal, no neutral P→T passage and no fault: the closed
    /// valve's constant coefficients ([`MainClosed`]) apply.
    plain: bool,
    /// pa, pb, at, bt all 0 and `plain`.
    main_closed: bool,
    /// xa, xb both 0.
    aux_closed: bool,
}

/// The stiff core's increments over one step (general step).
#[derive(Clone, Copy, Debug)]
struct CoreIncrement {
    /// Δp_P, Δp_X, Δp_A, Δp_B, Pa.
    p: f64,
    x: f64,
    a: f64,
    b: f64,
    /// Δv, m/s.
    v: f64,
    /// Δs, m.
    s: f64,
}

/// Every element flow at the end of a step, linearised (q + g·Δ(drop)), m³/s.
#[derive(Clone, Copy, Debug)]
struct FlowsAfter {
    pump: f64,
    relief: f64,
    pa: f64,
    pb: f64,
    at: f64,
    bt: f64,
    pt: f64,
    leak_p: f64,
    leak_a: f64,
    leak_b: f64,
    xp: f64,
    xrel: f64,
    xa: f64,
    xb: f64,
    axt: f64,
    bxt: f64,
}

impl FlowsAfter {
    fn of(e: &Eval, d: &CoreIncrement) -> Self {
        let lin = |f: Flow, dp: f64| f.q + f.g * dp;
        Self {
            pump: e.q_pump.q - e.q_pump.g * d.p,
            relief: lin(e.q_rel, d.p),
            pa: lin(e.q_pa, d.p - d.a),
            pb: lin(e.q_pb, d.p - d.b),
            at: lin(e.q_at, d.a),
            bt: lin(e.q_bt, d.b),
            pt: lin(e.q_pt, d.p),
            leak_p: lin(e.q_leak_p, d.p),
            leak_a: lin(e.q_leak_a, d.a),
            leak_b: lin(e.q_leak_b, d.b),
            xp: e.q_xp.q - e.q_xp.g * d.x,
            xrel: lin(e.q_xrel, d.x),
            xa: lin(e.q_xa, d.x - d.a),
            xb: lin(e.q_xb, d.x - d.b),
            axt: lin(e.q_axt, d.a),
            bxt: lin(e.q_bxt, d.b),
        }
    }

    /// Burst hoses to tank.
    fn leak(&self) -> f64 {
        self.leak_p + self.leak_a + self.leak_b
    }

    /// Back to the main tank: relief, valve returns, neutral passage, burst hoses.
    fn tank(&self) -> f64 {
        self.relief + self.at + self.bt + self.pt + self.leak()
    }

    /// Back to the secondary reservoir: aux relief and aux valve returns.
    fn reservoir_return(&self) -> f64 {
        self.xrel + self.axt + self.bxt
    }

    /// Net valve flow into chamber A (both valves).
    fn net_into_a(&self) -> f64 {
        self.pa + self.xa - self.at - self.axt
    }

    /// Net valve flow into chamber B.
    fn net_into_b(&self) -> f64 {
        self.pb + self.xb - self.bt - self.bxt
    }
}

/// Solve the chamber–rod block
/// `[m11 m12 m13; m12 m22 m23; −m13 −m23 M]·[Δp_A Δp_B Δv] = [r1 r2 f]`
/// (`p = [m11, m12, m22]`, `m = [m13, m23]`, `r = [r1, r2, f]`) by eliminating the
/// symmetric chamber block P: with z = adj(P)·m,
/// Δv = (det P·f + z·r) / (det P·M + z·m), Δp = (adj(P)·r − z·Δv) / det P.
fn solve_chambers_and_rod(p: [f64; 3], m: [f64; 2], rod_mass: f64, r: [f64; 3]) -> (f64, f64, f64) {
    let [m11, m12, m22] = p;
    let [m13, m23] = m;
    let det = m11 * m22 - m12 * m12;
    let (z1, z2) = (m22 * m13 - m12 * m23, m11 * m23 - m12 * m13);
    let d_v = (det * r[2] + (z1 * r[0] + z2 * r[1])) / (det * rod_mass + (z1 * m13 + z2 * m23));
    let d_a = (m22 * r[0] - m12 * r[1] - z1 * d_v) / det;
    let d_b = (m11 * r[1] - m12 * r[0] - z2 * d_v) / det;
    (d_a, d_b, d_v)
}
/// The hydraulic, linkage and vehicle plant. Deterministic: the same inputs and
/// steps give the same outputs bit for bit; no clock is read.
#[derive(Clone, Debug)]
pub struct Plant {
    params: PlantParams,
    c: Consts,
    linkage: Linkage,
    state: PlantState,
    /// What the step needs of the linkage pose at the current rod position (the
    /// whole pose is recomputed from the position for the outputs).
    pose: PoseTerms,
    time_s: f64,
    ledger: VolumeLedger,
    last: LastFlows,
    /// Step-size dependent discretisations for the step size of the last step ...
    step_consts: StepConsts,
    /// ... and for the step size before it (the adaptive integrator alternates h and
    /// h/2): swapped in when the step goes back to it, not recomputed.
    other_step_consts: StepConsts,
    // Speed-dependent road load, recomputed when the speed input changes.
    speed_cached: f64,
    road_load: RoadLoad,
    areas: Areas,
    /// The armatures (discrete state beside the continuous [`PlantState`]): each
    /// valve coil's on/off armature, updated when a coil current changes.
    armatures: Armatures,
    // Coil commands, recomputed when a coil current changes.
    commands_key: [u64; 6],
    commands_cached: (f64, f64, f64, f64),
    /// The faults set ([`Self::set_fault`]) and what they do.
    faults: FaultSet,
    fx: FaultEffects,
}

/// What a [`Plant`] changes as it runs, copied out by [`Plant::snapshot`] and put back
/// by [`Plant::restore`]: the state and the linkage pose at it, the time, the oil
/// ledger, the last step's flows, the armatures and the coil commands latched from
/// them, the valve areas at the state, the faults. Not in it: what never changes
/// after [`Plant::new`] (the parameters, the constants derived from them, the linkage
/// geometry: a third of the plant) and the caches keyed by their inputs (the step-size
/// and road-load constants), which hold for any state. A trial step of the adaptive
/// integrator ([`crate::Adaptive`]) copies this, not the whole plant.
#[derive(Clone, Copy, Debug)]
pub struct PlantSnapshot {
    state: PlantState,
    pose: PoseTerms,
    time_s: f64,
    ledger: VolumeLedger,
    last: LastFlows,
    areas: Areas,
    armatures: Armatures,
    commands_key: [u64; 6],
    commands_cached: (f64, f64, f64, f64),
    faults: FaultSet,
    fx: FaultEffects,
}

/// What the set faults do, resolved once when they change.
#[derive(Clone, Copy, Debug, Default)]
struct FaultEffects {
    /// Main spool stuck at this position.
    spool: Option<f64>,
    /// V1, V2 stuck at this closure.
    v1: Option<f64>,
    v2: Option<f64>,
    pump_lost: bool,
    relief_open: bool,
    aux_relief_open: bool,
    fcv_closed: bool,
    /// Check valve stuck open (`Some(true)`) or closed (`Some(false)`).
    check_open: Option<bool>,
    stalled: bool,
    /// Burst-hose areas from P, A, B, m².
    leak: [f64; 3],
}

impl FaultEffects {
    fn of(set: FaultSet, burst_area_m2: f64) -> Self {
        use PlantFault::*;
        let mut fx = Self::default();
        for f in set.iter() {
            match f {
                MainSpoolStuckCentre => fx.spool = Some(0.0),
                MainSpoolStuckLeft => fx.spool = Some(1.0),
                MainSpoolStuckRight => fx.spool = Some(-1.0),
                PumpLost => fx.pump_lost = true,
                HosePBurst => fx.leak[0] = burst_area_m2,
                HoseABurst => fx.leak[1] = burst_area_m2,
                HoseBBurst => fx.leak[2] = burst_area_m2,
                ReliefStuckOpen => fx.relief_open = true,
                FlowControlStuckClosed => fx.fcv_closed = true,
                CheckValveStuckOpen => fx.check_open = Some(true),
                CheckValveStuckClosed => fx.check_open = Some(false),
                V1StuckOpen => fx.v1 = Some(0.0),
                V1StuckClosed => fx.v1 = Some(1.0),
                V2StuckOpen => fx.v2 = Some(0.0),
                V2StuckClosed => fx.v2 = Some(1.0),
                AuxMotorStalled => fx.stalled = true,
                AuxReliefStuckOpen => fx.aux_relief_open = true,
            }
        }
        fx
    }
}

/// Which valve armatures are pulled in: the discrete state of the on/off solenoids
/// ([`crate::SolenoidParams::latch`]), held by the plant beside its continuous state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Armatures {
    /// Main valve coil SA (port A, steers left).
    pub sa: bool,
    /// Main valve coil SB (port B, steers right).
    pub sb: bool,
    /// Auxiliary valve, left coil.
    pub aux_left: bool,
    /// Auxiliary valve, right coil.
    pub aux_right: bool,
    /// Shut-off solenoid V1 (chamber A line).
    pub v1: bool,
    /// Shut-off solenoid V2 (chamber B line).
    pub v2: bool,
}

impl Plant {
    /// A plant at rest ([`PlantState::initial`]).
    pub fn new(params: PlantParams) -> Result<Self, ParamError> {
        params.validate()?;
        let h = &params.hydraulics;
        let k = h.discharge_coefficient * libm::sqrt(2.0 / h.oil_density_kg_per_m3);
        let fcv_area = h
            .flow_control_m3_per_s
            .map(|q| q / (k * libm::sqrt(h.flow_control_min_drop_pa)));
        let c = Consts {
            k,
            p_t: h.orifice_transition_pressure_pa,
            sqrt_p_t: libm::sqrt(h.orifice_transition_pressure_pa),
            area_a: h.area_a_m2(),
            area_b: h.area_b_m2(),
            fcv_area,
            relief_g: h.relief_rated_flow_m3_per_s / h.relief_override_pa,
            relief_open_area: h.relief_stuck_open_area_m2(),
            aux_relief_g: h.aux_relief_rated_flow_m3_per_s / h.aux_relief_override_pa,
            aux_relief_open_area: h.aux_relief_stuck_open_area_m2(),
            mass: h.piston_mass_kg + params.linkage.steered_mass_kg,
            torque_scrub_standstill: params.linkage.standstill_kingpin_torque_nm(),
            motor_k: h.aux_motor_emf_constant_v_s(),
            motor_drag_nm: h.aux_motor_friction_torque_n_m,
            motor_inertia_kg_m2: h.aux_motor_inertia_kg_m2,
            motor_resistance_ohm: h.aux_motor_resistance_ohm,
            inv_beta: 1.0 / h.bulk_modulus_pa,
            inv_resistance: 1.0 / h.aux_motor_resistance_ohm,
            inv_wheelbase: 1.0 / params.vehicle.wheelbase_m,
            pump_m3_per_rpm: h.pump_flow_m3_per_s / h.pump_rated_speed_rpm,
            aux_pump_m3_per_rad: h.aux_pump_displacement_m3_per_rev / (2.0 * PI),
            axle_mass_kg: params.linkage.axle_load_n / G_STANDARD,
            vol_a_centre: h.cylinder_dead_volume_m3 + h.area_a_m2() * h.cylinder_half_stroke_m,
            vol_b_centre: h.cylinder_dead_volume_m3 + h.area_b_m2() * h.cylinder_half_stroke_m,
            vol_floor: 0.1 * h.cylinder_dead_volume_m3,
            friction_eps_sq: h.friction_velocity_scale_m_per_s * h.friction_velocity_scale_m_per_s,
        };
        let linkage = Linkage::new(&params.linkage);
        let state = PlantState::initial(&params);
        let pose = PoseTerms::new(&linkage.pose(0.0));
        let mut plant = Self {
            params,
            c,
            linkage,
            state,
            pose,
            time_s: 0.0,
            ledger: VolumeLedger::default(),
            last: LastFlows::default(),
            step_consts: StepConsts::none(),
            other_step_consts: StepConsts::none(),
            speed_cached: f64::NAN,
            road_load: RoadLoad::default(),
            areas: Areas::default(),
            armatures: Armatures::default(),
            commands_key: [u64::MAX; 6],
            commands_cached: (0.0, 0.0, 0.0, 0.0),
            faults: FaultSet::NONE,
            fx: FaultEffects::default(),
        };
        plant.areas = plant.areas(&plant.state);
        Ok(plant)
    }

    /// Replace the state (e.g. start at an angle); resets nothing else.
    pub fn set_state(&mut self, state: PlantState) {
        self.state = state;
        self.pose = PoseTerms::new(&self.linkage.pose(state.rod_position_m));
        // The valve areas as the next step would bring them up to date (only a valve
        // that moved is recomputed), here, so that a snapshot taken now holds them.
        let key = Self::areas_key(&state);
        if key != self.areas.key {
            self.refresh_areas(key);
        }
        self.ready_lags();
    }

    /// What the plant changes as it runs ([`PlantSnapshot`]), to return to with
    /// [`Self::restore`].
    #[inline]
    pub fn snapshot(&self) -> PlantSnapshot {
        PlantSnapshot {
            state: self.state,
            pose: self.pose,
            time_s: self.time_s,
            ledger: self.ledger,
            last: self.last,
            areas: self.areas,
            armatures: self.armatures,
            commands_key: self.commands_key,
            commands_cached: self.commands_cached,
            faults: self.faults,
            fx: self.fx,
        }
    }

    /// Return to a [`Self::snapshot`] of this plant (or of a clone of it: the
    /// parameters are not in the snapshot, so one taken from a plant with other
    /// parameters gives a meaningless plant). The plant then steps exactly as it
    /// would have from the snapshot's moment, bit for bit (test
    /// `restored_plant_steps_as_a_clone_taken_at_the_snapshot`).
    #[inline]
    pub fn restore(&mut self, snapshot: &PlantSnapshot) {
        let s = snapshot;
        self.restore_motion(s);
        self.areas = s.areas;
        self.armatures = s.armatures;
        self.commands_key = s.commands_key;
        self.commands_cached = s.commands_cached;
        self.faults = s.faults;
        self.fx = s.fx;
        self.sync_main_closed();
        self.ready_lags();
    }

    /// The part of [`Plant::restore`] a fast step changes: the state, the pose at it,
    /// the time, the oil ledger and the last step's flows (what the trial's whole step
    /// puts back before its first half, `plant_fast.rs`).
    #[inline]
    pub(crate) fn restore_motion(&mut self, s: &PlantSnapshot) {
        self.state = s.state;
        self.pose = s.pose;
        self.time_s = s.time_s;
        self.ledger = s.ledger;
        self.last = s.last;
    }

    /// The state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// The parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The pressure drops, Pa, across the P→A and P→B paths beyond which the flow
    /// control valve holds their flow at its setting (infinite without one, or with
    /// the path closed), at the valve areas of the present state: where the paths'
    /// flow has a kink (the adaptive step is cut where a drop crosses one).
    pub(crate) fn flow_control_saturation_pa(&self) -> (f64, f64) {
        (self.areas.pa_saturation_pa, self.areas.pb_saturation_pa)
    }

    /// The linkage geometry.
    pub fn linkage(&self) -> &Linkage {
        &self.linkage
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Cumulative oil volumes.
    pub fn volumes(&self) -> &VolumeLedger {
        &self.ledger
    }

    /// Set a fault (it stays until cleared; a stuck position replaces the other
    /// stuck position of the same element). A stuck part is put in its stuck position
    /// at once: the main spool at 0 or ±1 at rest, a shut-off valve open or closed, the
    /// aux motor at speed 0.
    pub fn set_fault(&mut self, fault: PlantFault) {
        self.faults.insert(fault);
        self.apply_faults();
    }

    /// Clear one fault (a freed part then moves as its inputs command).
    pub fn clear_fault(&mut self, fault: PlantFault) {
        self.faults.remove(fault);
        self.apply_faults();
    }

    /// Clear every fault.
    pub fn clear_faults(&mut self) {
        self.faults = FaultSet::NONE;
        self.apply_faults();
    }

    /// The faults set.
    pub fn faults(&self) -> FaultSet {
        self.faults
    }

    /// Resolve the fault set and bring the state and caches in line with it.
    fn apply_faults(&mut self) {
        self.fx = FaultEffects::of(self.faults, self.params.hydraulics.hose_burst_area_m2);
        let st = &mut self.state;
        if let Some(x) = self.fx.spool {
            st.main_spool = x;
            st.main_spool_rate_per_s = 0.0;
        }
        if let Some(c) = self.fx.v1 {
            st.v1_closure = c;
        }
        if let Some(c) = self.fx.v2 {
            st.v2_closure = c;
        }
        if self.fx.stalled {
            st.aux_motor_speed_rad_per_s = 0.0;
        }
        // Commands and areas recomputed with the faults at the next step.
        self.commands_key = [u64::MAX; 6];
        self.areas = self.areas(&self.state);
        self.sync_main_closed();
    }

    /// The inputs as the faulted plant sees them (a lost pump turns as with the
    /// engine off).
    #[inline]
    fn effective_inputs(&self, u: &PlantInputs) -> PlantInputs {
        let mut v = *u;
        if self.fx.pump_lost {
            v.engine_speed_rpm = 0.0;
        }
        v
    }

    /// Scrub torque of the axle at a rolling speed, N·m: paper Eq 1 at standstill,
    /// decaying exponentially with speed to a residual fraction (docs/plant.md).
    pub fn scrub_torque_nm(&self, speed_m_per_s: f64) -> f64 {
        let l = &self.params.linkage;
        let f = l.scrub_residual_fraction
            + (1.0 - l.scrub_residual_fraction)
                * libm::exp(-libm::fabs(speed_m_per_s) / l.scrub_decay_speed_m_per_s);
        self.c.torque_scrub_standstill * f
    }

    /// The road's load terms at a vehicle speed (see [`RoadLoad`]).
    fn road_load(&self, speed_m_per_s: f64) -> RoadLoad {
        let l = &self.params.linkage;
        let c = &self.c;
        RoadLoad {
            scrub_each_nm: 0.5 * self.scrub_torque_nm(speed_m_per_s),
            align_each_per_tan_nm: (l.pneumatic_trail_m + l.caster_trail_m)
                * 0.5
                * (c.axle_mass_kg * speed_m_per_s * speed_m_per_s * c.inv_wheelbase),
        }
    }

    // ---- The general step: the model of docs/plant.md, term by term. ----
    //
    // This is the specification of the step. The fast paths (module `fast`,
    // plant_fast.rs) compute the same equations with terms folded that are zero or
    // constant in the states they assume; test `fast_paths_agree_with_the_general_step`
    // holds them to this code.

    /// Flows, capacitances and forces at a state, in the order of docs/plant.md
    /// ("Hydraulic circuit"): main pump and relief, the main valve's paths (flow
    /// control valve, edges, shut-off valves), the neutral passage and burst hoses,
    /// the auxiliary circuit, the chambers' capacitances and leakage, the rod. `rod`
    /// is the step the rod's linearly implicit mass and impulse are for
    /// (`RodStep::default()`, h = 0, for the continuous rates).
    fn evaluate(
        &self,
        st: &PlantState,
        u: &PlantInputs,
        pose: PoseTerms,
        road_load: RoadLoad,
        areas: &Areas,
        rod: &RodStep,
    ) -> Eval {
        let mut e = Eval::default();
        self.pump_and_relief(st, u, &mut e);
        self.main_valve_paths(st, areas, &mut e);
        self.neutral_passage_and_hoses(st, areas, &mut e);
        self.aux_circuit(st, u, areas, &mut e);
        self.chambers(st, &mut e);
        self.rod_forces(st, pose, road_load, rod.h_s, &mut e);
        e
    }

    /// Turbulent orifice of `area_m2` at a drop `dp_pa` (regularised near 0,
    /// docs/plant.md "orifice").
    fn orifice_flow(&self, area_m2: f64, dp_pa: f64) -> Flow {
        let c = &self.c;
        orifice(c.k, area_m2, dp_pa, c.p_t, c.sqrt_p_t)
    }

    /// One valve path: the turbulent flow through its series area, limited by the
    /// flow control valve `setting` on a supply path, plus the laminar clearance
    /// leakage `leak`·Δp of the edge (m³/(s·Pa)).
    fn valve_path(&self, area_m2: f64, dp_pa: f64, leak: f64, setting: Option<f64>) -> Flow {
        let turbulent = flow_control(self.orifice_flow(area_m2, dp_pa), setting);
        Flow {
            q: turbulent.q + leak * dp_pa,
            g: turbulent.g + leak,
        }
    }

    /// Main pump, q = Q_rated·n/n_rated − C_l·p_P (`g` = C_l, the slope of the
    /// delivery's *loss*), and the relief valve: its static characteristic, or an
    /// orifice to tank when stuck open (fault).
    fn pump_and_relief(&self, st: &PlantState, u: &PlantInputs, e: &mut Eval) {
        let h = &self.params.hydraulics;
        let pp = st.pump_pressure_pa;
        e.q_pump = Flow {
            q: self.c.pump_m3_per_rpm * u.engine_speed_rpm - h.pump_leakage_m3_per_s_per_pa * pp,
            g: h.pump_leakage_m3_per_s_per_pa,
        };
        e.q_rel = if self.fx.relief_open {
            self.orifice_flow(self.c.relief_open_area, pp)
        } else {
            relief(pp, h.relief_pressure_pa, self.c.relief_g)
        };
    }

    /// The main 4/3 valve's four paths: P→A, P→B through the flow control valve,
    /// A→T, B→T; each in series with its side's shut-off valve (V1: A, V2: B), each
    /// edge with its clearance leakage through that valve.
    fn main_valve_paths(&self, st: &PlantState, ar: &Areas, e: &mut Eval) {
        let fcv = self.params.hydraulics.flow_control_m3_per_s;
        let (pp, pa, pb) = (st.pump_pressure_pa, st.chamber_a_pa, st.chamber_b_pa);
        e.q_pa = self.valve_path(ar.pa, pp - pa, ar.main_leak, fcv);
        e.q_pb = self.valve_path(ar.pb, pp - pb, ar.main_leak_b, fcv);
        e.q_at = self.valve_path(ar.at, pa, ar.main_leak, None);
        e.q_bt = self.valve_path(ar.bt, pb, ar.main_leak_b, None);
    }

    /// The neutral P→T passage (open, tandem centre) and the burst hoses from P, A,
    /// B to tank (faults); each 0 when its area is.
    fn neutral_passage_and_hoses(&self, st: &PlantState, ar: &Areas, e: &mut Eval) {
        e.q_pt = self.orifice_flow(ar.pt, st.pump_pressure_pa);
        e.q_leak_p = self.orifice_flow(ar.leak_p, st.pump_pressure_pa);
        e.q_leak_a = self.orifice_flow(ar.leak_a, st.chamber_a_pa);
        e.q_leak_b = self.orifice_flow(ar.leak_b, st.chamber_b_pa);
    }

    /// The auxiliary circuit (Figs 8, 9): the 4/3 valve's edges straight to the
    /// chambers, returns to the secondary reservoir; the motor-pump with the check
    /// valve at its inlet (no reverse flow, no delivery from an empty reservoir; a
    /// check valve stuck closed passes nothing, stuck open it lets the line drain
    /// back through the pump's leakage path); the aux relief; the motor's current.
    fn aux_circuit(&self, st: &PlantState, u: &PlantInputs, ar: &Areas, e: &mut Eval) {
        let h = &self.params.hydraulics;
        let c = &self.c;
        let lx = h.aux_valve.leakage_m3_per_s_per_pa;
        let (px, pa, pb) = (st.aux_pressure_pa, st.chamber_a_pa, st.chamber_b_pa);
        e.q_xa = self.valve_path(ar.xa, px - pa, lx, None);
        e.q_xb = self.valve_path(ar.xb, px - pb, lx, None);
        e.q_axt = self.valve_path(ar.xb, pa, lx, None);
        e.q_bxt = self.valve_path(ar.xa, pb, lx, None);

        let w = st.aux_motor_speed_rad_per_s;
        let q_raw = c.aux_pump_m3_per_rad * w - h.aux_pump_leakage_m3_per_s_per_pa * px;
        let check = self.fx.check_open;
        let flowing = q_raw > 0.0 && st.secondary_reservoir_m3 > 0.0 && check != Some(false);
        let backflow = check == Some(true) && q_raw <= 0.0;
        e.q_xp = if flowing || backflow {
            Flow {
                q: q_raw,
                g: h.aux_pump_leakage_m3_per_s_per_pa,
            }
        } else {
            Flow::default()
        };
        // stuck open (a fault), an orifice to the secondary reservoir
        e.q_xrel = if self.fx.aux_relief_open {
            self.orifice_flow(c.aux_relief_open_area, px)
        } else {
            relief(px, h.aux_relief_pressure_pa, c.aux_relief_g)
        };
        e.pump_torque = if flowing { c.aux_pump_m3_per_rad * px } else { 0.0 };
        e.motor_current = c.armature_current_a(u, w);
    }

    /// Capacitances V/β of the four nodes (β falling below 0 bar gauge: cavitation),
    /// the chamber volumes V_A = V_dead + A_A·(s_max + s), V_B = V_dead + A_B·(s_max − s)
    /// (never below a tenth of the dead volume), and the cross-piston leakage.
    fn chambers(&self, st: &PlantState, e: &mut Eval) {
        let h = &self.params.hydraulics;
        let c = &self.c;
        let cap = |v: f64, p: f64| {
            if p >= 0.0 {
                v * c.inv_beta
            } else {
                v / bulk_modulus(h.bulk_modulus_pa, p)
            }
        };
        let s = st.rod_position_m;
        let vol_a = (c.vol_a_centre + c.area_a * s).max(c.vol_floor);
        let vol_b = (c.vol_b_centre - c.area_b * s).max(c.vol_floor);
        e.cap_p = cap(h.pump_line_volume_m3, st.pump_pressure_pa);
        e.cap_x = cap(h.aux_line_volume_m3, st.aux_pressure_pa);
        e.cap_a = cap(vol_a, st.chamber_a_pa);
        e.cap_b = cap(vol_b, st.chamber_b_pa);
        e.c_ab = h.cylinder_leakage_m3_per_s_per_pa;
        e.q_ab = e.c_ab * (st.chamber_a_pa - st.chamber_b_pa);
    }

    /// Forces on the rod (+ = towards left steering): pressures, seal friction
    /// (Coulomb with a smooth sign, viscous), the road's scrub and aligning torques
    /// through the linkage ratios, the end stops; and the step's linearly implicit
    /// rod mass M = m + h·(−∂F/∂v) + h²·(−∂F/∂s) and impulse h·(F − h·(−∂F/∂s)·v)
    /// for a step `h_s` (the linkage ratio's own slope is left out).
    fn rod_forces(&self, st: &PlantState, pose: PoseTerms, road: RoadLoad, h_s: f64, e: &mut Eval) {
        let h = &self.params.hydraulics;
        let c = &self.c;
        let (s, v) = (st.rod_position_m, st.rod_velocity_m_per_s);
        let (sg, dsg) = smooth_sign_eps_sq(v, c.friction_eps_sq);
        let seal = h.seal_coulomb_friction_n * sg + h.seal_viscous_friction_n_s_per_m * v;
        let road_force = (road.scrub_each_nm * sg + road.align_each_per_tan_nm * pose.tan_mean) * pose.n_sum;
        let half = h.cylinder_half_stroke_m;
        // Beyond a stop: a spring and damper on the penetration.
        let (k_stop, d_stop, penetration) = if libm::fabs(s) > half {
            let pen = if s > half { s - half } else { s + half };
            (h.end_stop_stiffness_n_per_m, h.end_stop_damping_n_s_per_m, pen)
        } else {
            (0.0, 0.0, 0.0)
        };
        let stop = k_stop * penetration + d_stop * v;
        e.force = c.area_a * st.chamber_a_pa - c.area_b * st.chamber_b_pa - seal - road_force - stop;
        let neg_df_dv = h.seal_viscous_friction_n_s_per_m
            + dsg * (h.seal_coulomb_friction_n + road.scrub_each_nm * pose.n_sum)
            + d_stop;
        e.rod_mass = c.mass + h_s * neg_df_dv + h_s * h_s * k_stop;
        e.rod_impulse = h_s * (e.force - k_stop * h_s * v);
        e.stop_stiffness = k_stop;
        e.curvature = pose.tan_mean * c.inv_wheelbase;
    }

    /// Valve opening areas at the given spool positions and shut-off closures (and
    /// the faults set).
    #[inline]
    fn areas(&self, st: &PlantState) -> Areas {
        let h = &self.params.hydraulics;
        let opening = |closure: f64| {
            let openness = 1.0 - closure.clamp(0.0, 1.0);
            h.shutoff_leakage_area_m2 + openness * h.shutoff_open_area_m2
        };
        let leak = |shutoff: f64| {
            h.main_valve.leakage_m3_per_s_per_pa * shutoff
                / (h.shutoff_leakage_area_m2 + h.shutoff_open_area_m2)
        };
        let (shutoff_a, shutoff_b) = (opening(st.v1_closure), opening(st.v2_closure));
        let mut ar = Areas {
            key: Self::areas_key(st),
            shutoff_a,
            shutoff_b,
            main_leak: leak(shutoff_a),
            main_leak_b: leak(shutoff_b),
            leak_p: self.fx.leak[0],
            leak_a: self.fx.leak[1],
            leak_b: self.fx.leak[2],
            ..Areas::default()
        };
        self.set_main_areas(&mut ar, st.main_spool);
        self.set_aux_areas(&mut ar, st.aux_spool);
        ar
    }

    /// The main valve's edge areas in `ar` for spool position `xm` (and the
    /// shut-off openings already in `ar`). V1 is in series with the A side's edges
    /// (P→A, A→T), V2 with the B side's (P→B, B→T).
    #[inline]
    fn set_main_areas(&self, ar: &mut Areas, xm: f64) {
        let h = &self.params.hydraulics;
        let mv = &h.main_valve;
        let e_left = edge_area(xm, mv.overlap_fraction, mv.max_area_m2);
        let e_right = edge_area(-xm, mv.overlap_fraction, mv.max_area_m2);
        let a_pa = series_area(e_left, ar.shutoff_a);
        let a_pb = series_area(e_right, ar.shutoff_b);
        // P→A opens with B→T, P→B with A→T (same spool lands). An open centre's
        // neutral A→T, B→T passages are in parallel with those edges (areas add) and
        // behind the same shut-off valves; a tandem or open centre's P→T passage goes
        // from the pump line straight to tank (not through the flow control valve,
        // which meters the work ports only).
        let (a_at, a_bt, pt) = match h.valve_centre {
            ValveCentre::Closed => (
                series_area(e_right, ar.shutoff_a),
                series_area(e_left, ar.shutoff_b),
                0.0,
            ),
            centre => {
                let ov = mv.overlap_fraction;
                let n = if ov > 0.0 {
                    h.valve_centre_area_m2 * (1.0 - libm::fabs(xm) / ov).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let n_ab = if centre == ValveCentre::Open { n } else { 0.0 };
                (
                    series_area(e_right + n_ab, ar.shutoff_a),
                    series_area(e_left + n_ab, ar.shutoff_b),
                    n,
                )
            }
        };
        let (pa, pb) = match self.c.fcv_area {
            _ if self.fx.fcv_closed => (0.0, 0.0),
            Some(af) => (series_area(a_pa, af), series_area(a_pb, af)),
            None => (a_pa, a_pb),
        };
        let saturation = |area: f64| match h.flow_control_m3_per_s {
            Some(q_set) if area > 0.0 => {
                let r = q_set / (self.c.k * area);
                let dp = r * r;
                if dp >= self.c.p_t {
                    dp
                } else {
                    f64::INFINITY
                }
            }
            _ => f64::INFINITY,
        };
        ar.pa = pa;
        ar.pb = pb;
        ar.pa_saturation_pa = saturation(pa);
        ar.pb_saturation_pa = saturation(pb);
        ar.at = a_at;
        ar.bt = a_bt;
        ar.pt = pt;
        ar.plain = ar.main_leak.to_bits() == ar.main_leak_b.to_bits() && pt == 0.0 && self.faults.is_empty();
        ar.main_closed = pa == 0.0 && pb == 0.0 && a_at == 0.0 && a_bt == 0.0 && ar.plain;
    }

    /// The aux valve's edge areas in `ar` for spool position `xa`.
    #[inline]
    fn set_aux_areas(&self, ar: &mut Areas, xa: f64) {
        let av = &self.params.hydraulics.aux_valve;
        ar.xa = edge_area(xa, av.overlap_fraction, av.max_area_m2);
        ar.xb = edge_area(-xa, av.overlap_fraction, av.max_area_m2);
        ar.aux_closed = ar.xa == 0.0 && ar.xb == 0.0;
    }

    /// Whether a valve's cached areas also hold for its spool moving from the bits
    /// `old` to `new`: unchanged, or before and after inside its overlap
    /// (|x| ≤ overlap), where both of its edges are exactly closed (`edge_area`
    /// clamps to 0, and a series area with 0 is 0).
    #[inline]
    fn spool_areas_unchanged(old: u64, new: u64, overlap: f64) -> bool {
        old == new
            || (libm::fabs(f64::from_bits(old)) <= overlap && libm::fabs(f64::from_bits(new)) <= overlap)
    }

    /// What the valve areas depend on in a state ([`Areas::key`]): the spool
    /// positions and shut-off closures, their bits.
    #[inline(always)]
    fn areas_key(st: &PlantState) -> [u64; 4] {
        [
            st.main_spool.to_bits(),
            st.aux_spool.to_bits(),
            st.v1_closure.to_bits(),
            st.v2_closure.to_bits(),
        ]
    }

    /// Bring the cached valve areas to the spool positions and closure in `key`,
    /// recomputing only the valve whose spool left the cached areas (the areas are
    /// the same functions of their own spool either way), and the closed-valve
    /// coefficients only when the shut-off opening changed.
    fn refresh_areas(&mut self, key: [u64; 4]) {
        let hp = &self.params.hydraulics;
        let old = self.areas.key;
        if key[2] != old[2] || key[3] != old[3] {
            self.areas = self.areas(&self.state);
            self.sync_main_closed();
            return;
        }
        let mut ar = self.areas;
        // Inside the overlap an open or tandem centre's neutral passages still change.
        let main_overlap = match hp.valve_centre {
            ValveCentre::Closed => hp.main_valve.overlap_fraction,
            _ => -1.0,
        };
        if !Self::spool_areas_unchanged(old[0], key[0], main_overlap) {
            self.set_main_areas(&mut ar, f64::from_bits(key[0]));
        }
        if !Self::spool_areas_unchanged(old[1], key[1], hp.aux_valve.overlap_fraction) {
            self.set_aux_areas(&mut ar, f64::from_bits(key[1]));
        }
        ar.key = key;
        self.areas = ar;
    }

    /// The armatures after the coils carry the currents of `u`, from `held` before
    /// (each coil's hysteresis, [`crate::SolenoidParams::latch`]).
    #[inline]
    fn latched(&self, held: &Armatures, u: &PlantInputs) -> Armatures {
        let h = &self.params.hydraulics;
        let ms = &h.main_valve.solenoid;
        let xs = &h.aux_valve.solenoid;
        let vs = &h.shutoff_solenoid;
        Armatures {
            sa: ms.latch(held.sa, u.sa_current_a),
            sb: ms.latch(held.sb, u.sb_current_a),
            aux_left: xs.latch(held.aux_left, u.aux_left_current_a),
            aux_right: xs.latch(held.aux_right, u.aux_right_current_a),
            v1: vs.latch(held.v1, u.v1_current_a),
            v2: vs.latch(held.v2, u.v2_current_a),
        }
    }

    /// Spool, aux spool, V1 and V2 targets from the armatures: travel(SA) − travel(SB)
    /// (both pulled = centred), the aux valve likewise, each shut-off closure; a stuck
    /// part's target is its stuck position.
    #[inline]
    fn commands(&self, a: &Armatures) -> (f64, f64, f64, f64) {
        let t = SolenoidParams::travel;
        let fx = &self.fx;
        (
            fx.spool.unwrap_or_else(|| t(a.sa) - t(a.sb)),
            t(a.aux_left) - t(a.aux_right),
            fx.v1.unwrap_or_else(|| t(a.v1)),
            fx.v2.unwrap_or_else(|| t(a.v2)),
        )
    }

    /// The armatures the next step would leave for coil currents `u` (the
    /// hysteresis applied to [`Self::armatures`], nothing stored).
    pub fn armatures_after(&self, u: &PlantInputs) -> Armatures {
        self.latched(&self.armatures, u)
    }

    /// The valve armatures as they stand after the last step.
    pub fn armatures(&self) -> &Armatures {
        &self.armatures
    }

    /// Set the armatures (e.g. start with a coil held in); they take effect at the
    /// next step unless a coil current changes them.
    pub fn set_armatures(&mut self, armatures: Armatures) {
        self.armatures = armatures;
        self.commands_cached = self.commands(&armatures);
        self.ready_lags();
    }

    /// Time derivatives of [`PlantState::to_array`] at `state` (the continuous model;
    /// for reference solvers and tests — [`Self::step`] integrates the same equations).
    ///
    /// The armatures are discrete state, not part of `state`: the derivatives use the
    /// armatures the plant holds, updated for the currents of `u` as the next step
    /// would update them ([`Self::armatures`] then the hysteresis), without storing
    /// them. With `u` held constant over an interval that is a constant, so a
    /// reference solver integrating between input changes sees the same piecewise
    /// smooth system as [`Self::step`]; a solver that changes the coil currents must
    /// step the plant (or [`Self::set_armatures`]) to carry the latch along.
    pub fn derivatives(&self, state: &PlantState, u: &PlantInputs) -> [f64; N_STATES] {
        let u = &self.effective_inputs(u);
        let pose = PoseTerms::new(&self.linkage.pose(state.rod_position_m));
        // h = 0: the step's rod mass and impulse are not used here.
        let e = self.evaluate(
            state,
            u,
            pose,
            self.road_load(u.vehicle_speed_m_per_s),
            &self.areas(state),
            &RodStep::default(),
        );
        let commands = self.commands(&self.latched(&self.armatures, u));
        self.rates(state, u, &e, commands)
    }

    /// Net flow into P, X, A, B at an evaluation, m³/s, with the rod at velocity `v`
    /// (its displacement flows), in that order.
    #[inline]
    fn net_flows(&self, e: &Eval, v: f64) -> [f64; 4] {
        let c = &self.c;
        [
            e.q_pump.q - e.q_rel.q - e.q_pa.q - e.q_pb.q - e.q_pt.q - e.q_leak_p.q,
            e.q_xp.q - e.q_xrel.q - e.q_xa.q - e.q_xb.q,
            e.q_pa.q + e.q_xa.q - e.q_at.q - e.q_axt.q - e.q_ab - c.area_a * v - e.q_leak_a.q,
            e.q_pb.q + e.q_xb.q - e.q_bt.q - e.q_bxt.q + e.q_ab + c.area_b * v - e.q_leak_b.q,
        ]
    }

    /// Time derivatives of [`PlantState::to_array`] at `state`, its evaluation `e`
    /// and the valve commands (main spool, aux spool, V1, V2): the continuous model
    /// ([`Self::derivatives`], and the Rosenbrock step's stages).
    fn rates(
        &self,
        state: &PlantState,
        u: &PlantInputs,
        e: &Eval,
        commands: (f64, f64, f64, f64),
    ) -> [f64; N_STATES] {
        let (um, ua, u1, u2) = commands;
        let c = &self.c;
        let h = &self.params.hydraulics;
        let v = state.rod_velocity_m_per_s;
        let mv = &h.main_valve;
        let av = &h.aux_valve;
        let (wm, zm) = (mv.spool_natural_frequency_rad_per_s, mv.spool_damping_ratio);
        let (wa, za) = (av.spool_natural_frequency_rad_per_s, av.spool_damping_ratio);
        let speed = u.vehicle_speed_m_per_s;
        let psi = state.vehicle.heading_rad();
        let [q_p, q_x, q_a, q_b] = self.net_flows(e, v);
        [
            q_p / e.cap_p,
            q_x / e.cap_x,
            q_a / e.cap_a,
            q_b / e.cap_b,
            v,
            e.force / c.mass,
            state.main_spool_rate_per_s,
            wm * wm * (um - state.main_spool) - 2.0 * zm * wm * state.main_spool_rate_per_s,
            state.aux_spool_rate_per_s,
            wa * wa * (ua - state.aux_spool) - 2.0 * za * wa * state.aux_spool_rate_per_s,
            (u1 - state.v1_closure) / h.shutoff_time_constant_s,
            (u2 - state.v2_closure) / h.shutoff_time_constant_s,
            if self.fx.stalled {
                0.0
            } else {
                c.motor_acceleration(state.aux_motor_speed_rad_per_s, e.motor_current, e.pump_torque)
            },
            e.q_xrel.q + e.q_axt.q + e.q_bxt.q - e.q_xp.q,
            speed * libm::cos(psi),
            speed * libm::sin(psi),
            speed * e.curvature,
        ]
    }

    /// Advance the plant by `dt_s` seconds with `u` held constant. Recommended
    /// dt_s = 1e-4 s (docs/plant.md); the step is stable for larger steps but less
    /// accurate. A non-positive or non-finite `dt_s` does nothing.
    pub fn step(&mut self, dt_s: f64, u: &PlantInputs) {
        if !self.refresh_caches(dt_s, u) {
            return;
        }
        if self.extras() {
            self.step_faulted(dt_s, u);
        } else {
            self.step_fast(dt_s, u);
        }
    }

    /// Whether the step needs the elements a healthy closed-centre plant does not
    /// have (a fault, or an open or tandem centre's neutral passages): then it runs
    /// the general path with them (`EXTRAS`); otherwise they are left out at compile
    /// time and the step is the healthy plant's.
    #[inline(always)]
    fn extras(&self) -> bool {
        !self.faults.is_empty() | (self.params.hydraulics.valve_centre != ValveCentre::Closed)
    }

    /// A step with faults set or a non-closed centre: always the general path with
    /// the extra elements, with the faulted inputs; a stalled motor's rotor held at
    /// rest (it draws V/R).
    #[cold]
    #[inline(never)]
    fn step_faulted(&mut self, dt_s: f64, u: &PlantInputs) {
        let u = self.effective_inputs(u);
        self.integrate_general(dt_s, &u);
        if self.fx.stalled {
            self.state.aux_motor_speed_rad_per_s = 0.0;
            self.last.motor_current = self.c.armature_current_a(&u, 0.0);
        }
    }

    /// Make the step constants those of a step `h` (positive, finite): the other
    /// slot's if it holds this step (swapped), otherwise computed, the current ones
    /// kept as the other slot. Out of line: the fixed step never comes here after
    /// its first step.
    #[inline(never)]
    fn change_step(&mut self, h: f64) {
        if h.to_bits() == self.other_step_consts.h_s.to_bits() {
            core::mem::swap(&mut self.step_consts, &mut self.other_step_consts);
            self.sync_main_closed();
        } else {
            self.other_step_consts = self.step_consts;
            let hp = &self.params.hydraulics;
            self.step_consts.fill(hp, &self.c, self.areas.main_leak, h);
        }
        self.ready_lags();
    }

    /// Which lags ([`StepConsts::MAIN_LAG`], ...) a step from the current state with
    /// the current coil commands moves: a spool not at rest on its command
    /// ([`SecondOrderLag::step`] returns at once for one that is), a shut-off valve
    /// not on its target.
    #[inline]
    fn lags_needed(&self) -> u8 {
        let (um, ua, u1, u2) = self.commands_cached;
        let st = &self.state;
        let moving = |x: f64, v: f64, u: f64| !(x == u && v == 0.0);
        (moving(st.main_spool, st.main_spool_rate_per_s, um) as u8 * StepConsts::MAIN_LAG)
            | (moving(st.aux_spool, st.aux_spool_rate_per_s, ua) as u8 * StepConsts::AUX_LAG)
            | (((st.v1_closure != u1) | (st.v2_closure != u2)) as u8 * StepConsts::SHUTOFF)
    }

    /// Compute the lags the next step needs and the step constants lack. Called
    /// wherever a valve may start to move: a new step size ([`Self::change_step`]),
    /// new coil commands, a new state ([`Self::set_state`], [`Self::restore`],
    /// [`Self::set_armatures`]). Between those a valve at rest stays at rest (its
    /// command is held, and the lags leave a valve on its command where it is), so
    /// the step itself does not test for them: the fixed step's code is as before.
    #[inline]
    fn ready_lags(&mut self) {
        let missing = self.lags_needed() & !self.step_consts.lags_ready;
        if missing != 0 {
            self.step_consts.compute_lags(&self.params.hydraulics, missing);
        }
    }

    /// Debug builds: the lags a step is about to use are ready ([`Self::ready_lags`]).
    #[inline(always)]
    fn debug_assert_lags_ready(&self) {
        let needed = self.lags_needed();
        debug_assert!(
            self.step_consts.lags_ready & needed == needed,
            "lags needed {needed:#b}, ready {:#b}",
            self.step_consts.lags_ready
        );
    }

    /// Empty both slots of step constants, so the next step computes its own (tests
    /// compare the slots with recomputing).
    #[cfg(test)]
    fn forget_step_constants(&mut self) {
        self.step_consts = StepConsts::none();
        self.other_step_consts = StepConsts::none();
    }

    /// The closed-valve coefficients brought to the areas' leakage (after the
    /// shut-off openings changed).
    #[inline]
    fn sync_main_closed(&mut self) {
        self.step_consts
            .for_main_leak(&self.params.hydraulics, &self.c, self.areas.main_leak);
    }

    /// Bring the caches (step-size constants, road load, valve areas, coil
    /// commands) up to date for a step of `dt_s` with inputs `u`; false (and nothing
    /// changed) for a step that is not positive and finite.
    #[inline(always)]
    fn refresh_caches(&mut self, dt_s: f64, u: &PlantInputs) -> bool {
        let h = dt_s;
        // The step constants are only ever for a valid step (NaN at start), so the
        // validity check is needed only when the step changes.
        if h.to_bits() != self.step_consts.h_s.to_bits() {
            if !(dt_s > 0.0 && dt_s.is_finite()) {
                return false;
            }
            self.change_step(h);
        }
        self.refresh_inputs(u);
        true
    }

    /// The caches [`Self::refresh_caches`] keeps that do not depend on the step size
    /// (road load, valve areas, armatures, coil commands), for inputs `u`.
    #[inline(always)]
    fn refresh_inputs(&mut self, u: &PlantInputs) {
        if u.vehicle_speed_m_per_s.to_bits() != self.speed_cached.to_bits() {
            self.road_load = self.road_load(u.vehicle_speed_m_per_s);
            self.speed_cached = u.vehicle_speed_m_per_s;
        }
        let key = Self::areas_key(&self.state);
        let ak = &self.areas.key;
        if (key[0] ^ ak[0]) | (key[1] ^ ak[1]) | (key[2] ^ ak[2]) | (key[3] ^ ak[3]) != 0 {
            self.refresh_areas(key);
        }
        let ckey = [
            u.sa_current_a.to_bits(),
            u.sb_current_a.to_bits(),
            u.aux_left_current_a.to_bits(),
            u.aux_right_current_a.to_bits(),
            u.v1_current_a.to_bits(),
            u.v2_current_a.to_bits(),
        ];
        let ck = &self.commands_key;
        let changed = (ckey[0] ^ ck[0])
            | (ckey[1] ^ ck[1])
            | (ckey[2] ^ ck[2])
            | (ckey[3] ^ ck[3])
            | (ckey[4] ^ ck[4])
            | (ckey[5] ^ ck[5]);
        if changed != 0 {
            // The hysteresis only moves when a current changes: with the same
            // current, the latch maps a state to itself.
            self.armatures = self.latched(&self.armatures, u);
            self.commands_key = ckey;
            let commands = self.commands(&self.armatures);
            // Mostly the same (a coil current moved without its armature): only a
            // new command can set a valve at rest moving.
            if commands != self.commands_cached {
                self.commands_cached = commands;
                self.ready_lags();
            }
        }
    }

    /// [`Self::step`] always through the general path (tests compare the fast
    /// paths with it).
    #[cfg(test)]
    fn step_general(&mut self, dt_s: f64, u: &PlantInputs) {
        if self.refresh_caches(dt_s, u) {
            if self.extras() {
                self.step_faulted(dt_s, u);
            } else {
                self.integrate_general(dt_s, u);
            }
        }
    }

    /// One linearly implicit Euler step of the whole plant, the general step (caches
    /// already refreshed by [`Self::refresh_caches`]): the stiff core (p_P, p_X, p_A,
    /// p_B, v, s) solved together, the element flows linearised at the new state and
    /// booked in the oil ledger, then the valve lags (exact), the aux motor
    /// (implicit in its back-EMF) and the vehicle.
    fn integrate_general(&mut self, h: f64, u: &PlantInputs) {
        self.debug_assert_lags_ready();
        let e = self.evaluate(
            &self.state,
            u,
            self.pose,
            self.road_load,
            &self.areas,
            &self.step_consts.rod,
        );
        let d = self.solve_stiff_core(h, &e);
        let f = FlowsAfter::of(&e, &d);
        self.book_volumes(h, &e, &d, &f);
        self.update_core_state(h, &d, &f);
        self.advance_valve_lags();
        let motor_current = self.advance_aux_motor(h, u, &e);
        self.advance_vehicle(h, u, &e);
        self.last = LastFlows {
            pump: f.pump,
            relief: f.relief,
            into_a: f.net_into_a(),
            into_b: f.net_into_b(),
            tank: f.tank(),
            unloading: f.pt,
            leak: f.leak(),
            aux_pump: f.xp,
            motor_current,
        };
        self.time_s += h;
    }

    /// The stiff core's increments over a step h: the node balances
    /// C·Δp = h·(q + Σ g·Δ(drop)) of P, X, A, B and the rod
    /// M·Δv = f + h·A_A·Δp_A − h·A_B·Δp_B, Δs = h·(v + Δv) (docs/plant.md, chamber
    /// equations; the slopes g from [`Eval`]). P and X are eliminated first
    /// (Δp_P = e_P + a_PA·Δp_A + a_PB·Δp_B), leaving the chamber–rod 3×3 system.
    fn solve_stiff_core(&self, h: f64, e: &Eval) -> CoreIncrement {
        let v = self.state.rod_velocity_m_per_s;
        // Net flow into each node at the old state.
        let q = self.net_flows(e, v);
        let [p, x, a, b, d_v] = self.solve_core_rows(h, e, q, e.rod_impulse);
        CoreIncrement {
            p,
            x,
            a,
            b,
            v: d_v,
            s: h * (v + d_v),
        }
    }

    /// The stiff core's linear system for a step h with the slopes of `e` and any
    /// right-hand side: node balances (C + h·Σg)·Δp − h·Σ g·Δp_other + h·A·Δv =
    /// h·q for the net flows `q` = [q_P, q_X, q_A, q_B], m³/s, and the rod row
    /// M·Δv − h·(A_A·Δp_A − A_B·Δp_B) = `impulse`, N·s, with M = `e.rod_mass` (for
    /// h); returns [Δp_P, Δp_X, Δp_A, Δp_B, Δv]. The linearly implicit Euler step's
    /// right-hand side is the flows and impulse at its start
    /// ([`Self::solve_stiff_core`]); the Rosenbrock step's stages solve it for theirs
    /// (`plant_rosenbrock.rs`).
    fn solve_core_rows(&self, h: f64, e: &Eval, q: [f64; 4], impulse: f64) -> [f64; 5] {
        let c = &self.c;
        let [q_p, q_x, q_a, q_b] = q;
        // Pump nodes: (C_P + h·Σg_P)·Δp_P = h·(q_P + g_PA·Δp_A + g_PB·Δp_B), and X.
        let g_p = e.q_pump.g + e.q_rel.g + e.q_pa.g + e.q_pb.g + e.q_pt.g + e.q_leak_p.g;
        let hd_p = h / (e.cap_p + h * g_p);
        let (e_p, a_pa, a_pb) = (hd_p * q_p, hd_p * e.q_pa.g, hd_p * e.q_pb.g);
        let g_x = e.q_xp.g + e.q_xrel.g + e.q_xa.g + e.q_xb.g;
        let hd_x = h / (e.cap_x + h * g_x);
        let (e_x, a_xa, a_xb) = (hd_x * q_x, hd_x * e.q_xa.g, hd_x * e.q_xb.g);
        // Chamber rows with P and X substituted: [m11 m12; m12 m22]·Δp + m·Δv = r.
        let g_a = e.q_pa.g + e.q_xa.g + e.q_at.g + e.q_axt.g + e.c_ab + e.q_leak_a.g;
        let g_b = e.q_pb.g + e.q_xb.g + e.q_bt.g + e.q_bxt.g + e.c_ab + e.q_leak_b.g;
        let m11 = e.cap_a + h * g_a - h * e.q_pa.g * a_pa - h * e.q_xa.g * a_xa;
        let m12 = -h * e.c_ab - h * e.q_pa.g * a_pb - h * e.q_xa.g * a_xb;
        let m22 = e.cap_b + h * g_b - h * e.q_pb.g * a_pb - h * e.q_xb.g * a_xb;
        let r1 = h * (q_a + e.q_pa.g * e_p + e.q_xa.g * e_x);
        let r2 = h * (q_b + e.q_pb.g * e_p + e.q_xb.g * e_x);
        let (d_a, d_b, d_v) = solve_chambers_and_rod(
            [m11, m12, m22],
            [h * c.area_a, -h * c.area_b],
            e.rod_mass,
            [r1, r2, impulse],
        );
        [
            e_p + a_pa * d_a + a_pb * d_b,
            e_x + a_xa * d_a + a_xb * d_b,
            d_a,
            d_b,
            d_v,
        ]
    }

    /// The oil ledger over the step: every boundary flow at the new state
    /// (linearised), so pumped = returned + compressed + displaced to round-off.
    fn book_volumes(&mut self, h: f64, e: &Eval, d: &CoreIncrement, f: &FlowsAfter) {
        let (aa, ab) = (self.c.area_a, self.c.area_b);
        let lg = &mut self.ledger;
        lg.main_pumped_m3 += h * f.pump;
        lg.aux_pumped_m3 += h * f.xp;
        lg.tank_return_m3 += h * f.tank();
        lg.leak_m3 += h * f.leak();
        lg.reservoir_return_m3 += h * f.reservoir_return();
        lg.compressed_m3 += e.cap_p * d.p + e.cap_x * d.x + e.cap_a * d.a + e.cap_b * d.b;
        lg.displaced_m3 += (aa - ab) * d.s;
        lg.swept_a_m3 += aa * d.s;
    }

    /// The stiff core's new state: pressures from the stored volumes
    /// ([`pressure_after`], p + Δp unless cavitating), rod, secondary reservoir.
    fn update_core_state(&mut self, h: f64, d: &CoreIncrement, f: &FlowsAfter) {
        let beta = self.params.hydraulics.bulk_modulus_pa;
        let st = &mut self.state;
        st.pump_pressure_pa = pressure_after(beta, st.pump_pressure_pa, d.p);
        st.aux_pressure_pa = pressure_after(beta, st.aux_pressure_pa, d.x);
        st.chamber_a_pa = pressure_after(beta, st.chamber_a_pa, d.a);
        st.chamber_b_pa = pressure_after(beta, st.chamber_b_pa, d.b);
        st.rod_velocity_m_per_s += d.v;
        st.rod_position_m += d.s;
        st.secondary_reservoir_m3 += h * (f.reservoir_return() - f.xp);
    }

    /// The spools' second-order lags and the shut-off valves' first-order lags
    /// towards their commands, each advanced exactly over the step (zero-order hold);
    /// a shut-off closure snaps onto its target once within 1e-9.
    fn advance_valve_lags(&mut self) {
        let (um, ua, u1, u2) = self.commands_cached;
        let st = &mut self.state;
        let sc = &self.step_consts;
        sc.main_lag
            .step(&mut st.main_spool, &mut st.main_spool_rate_per_s, um);
        sc.aux_lag
            .step(&mut st.aux_spool, &mut st.aux_spool_rate_per_s, ua);
        // A stale decay (a valve at rest, `Plant::ready_lags`) is finite, and
        // (target − target)·decay = 0 gives the target.
        let decay = sc.shutoff_decay;
        let lag = |closure: &mut f64, target: f64| {
            let dc = (*closure - target) * decay;
            *closure = if libm::fabs(dc) < 1e-9 {
                target
            } else {
                target + dc
            };
        };
        lag(&mut st.v1_closure, u1);
        lag(&mut st.v2_closure, u2);
    }

    /// The auxiliary motor over a step ([`Consts::motor_speed_after`]); returns its
    /// current at the new speed, A.
    fn advance_aux_motor(&mut self, h: f64, u: &PlantInputs, e: &Eval) -> f64 {
        let w = &mut self.state.aux_motor_speed_rad_per_s;
        *w = self
            .c
            .motor_speed_after(h, *w, u, e.pump_torque, self.step_consts.motor_inv_den);
        self.c.armature_current_a(u, *w)
    }

    /// The vehicle's kinematic single-track path over the step, with the curvature
    /// at the old and the new rod position (arc chord), and the pose terms for the
    /// next step.
    fn advance_vehicle(&mut self, h: f64, u: &PlantInputs, e: &Eval) {
        let new_pose = PoseTerms::new(&self.linkage.pose(self.state.rod_position_m));
        let k1 = new_pose.tan_mean * self.c.inv_wheelbase;
        self.state
            .vehicle
            .step(h, u.vehicle_speed_m_per_s, e.curvature, k1);
        self.pose = new_pose;
    }
    /// Advance by `duration_s` in equal steps of at most `max_step_s` (e.g. one 1 ms
    /// circuit tick in ten 1e-4 s steps), inputs held. Returns the number of steps.
    pub fn advance(&mut self, duration_s: f64, max_step_s: f64, u: &PlantInputs) -> u32 {
        if !(duration_s > 0.0 && max_step_s > 0.0 && duration_s.is_finite()) {
            return 0;
        }
        // Round before taking the ceiling so that 1e-3 / 1e-4 gives 10, not 11.
        let ratio = duration_s / max_step_s;
        let n = libm::ceil(ratio - 1e-9 * ratio).max(1.0) as u32;
        let h = duration_s / n as f64;
        for _ in 0..n {
            self.step(h, u);
        }
        n
    }

    /// Outputs at the current state (flows are those of the last step).
    pub fn outputs(&self) -> PlantOutputs {
        let st = &self.state;
        let e = &self.last;
        let sp = &self.params.sensors;
        let ring = st.rod_position_m;
        let half_window = 0.5 * (sp.ring_width_m + sp.beam_width_m);
        let seen = |pos: f64| libm::fabs(ring - pos) <= half_window;
        // A pure function of the position: the same pose the step used.
        let pose = self.linkage.pose(st.rod_position_m);
        let tan_mean = pose.tan_mean();
        let left_rad = pose.left.angle_rad();
        // A parallel linkage turns both wheels alike: one arc tangent for both.
        let right_rad = if pose.right == pose.left {
            left_rad
        } else {
            pose.right.angle_rad()
        };
        let (x_m, y_m) = st.vehicle.position_m();
        PlantOutputs {
            time_s: self.time_s,
            cylinder_position_m: st.rod_position_m,
            cylinder_velocity_m_per_s: st.rod_velocity_m_per_s,
            ring_position_m: ring,
            target_in_front: [
                seen(sp.p1_position_m),
                seen(sp.p2_position_m),
                seen(sp.p3_position_m),
            ],
            wheel_angle_left_rad: left_rad,
            wheel_angle_right_rad: right_rad,
            wheel_angle_mean_rad: libm::atan(tan_mean),
            pump_pressure_pa: st.pump_pressure_pa,
            aux_pressure_pa: st.aux_pressure_pa,
            chamber_a_pa: st.chamber_a_pa,
            chamber_b_pa: st.chamber_b_pa,
            pump_flow_m3_per_s: e.pump,
            relief_flow_m3_per_s: e.relief,
            pump_power_w: st.pump_pressure_pa * e.pump,
            relief_power_w: st.pump_pressure_pa * e.relief,
            flow_into_a_m3_per_s: e.into_a,
            flow_into_b_m3_per_s: e.into_b,
            tank_return_m3_per_s: e.tank,
            unloading_flow_m3_per_s: e.unloading,
            leak_flow_m3_per_s: e.leak,
            aux_pump_flow_m3_per_s: e.aux_pump,
            aux_motor_current_a: e.motor_current,
            aux_motor_speed_rad_per_s: st.aux_motor_speed_rad_per_s,
            main_spool: st.main_spool,
            aux_spool: st.aux_spool,
            v1_closure: st.v1_closure,
            v2_closure: st.v2_closure,
            secondary_reservoir_m3: st.secondary_reservoir_m3,
            vehicle_x_m: x_m,
            vehicle_y_m: y_m,
            heading_rad: st.vehicle.heading_rad(),
            turning_radius_m: turning_radius_m(self.params.vehicle.wheelbase_m, tan_mean),
        }
    }
}

#[cfg(test)]
#[path = "plant_tests.rs"]
mod tests;

#[cfg(test)]
#[path = "fault_tests.rs"]
mod fault_tests;
