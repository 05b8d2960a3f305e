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
use crate::faults::{FaultSet, PlantFault};
use crate::linkage::{Linkage, LinkagePose};
use crate::params::{ParamError, PlantParams, SolenoidParams, ValveCentre, G_STANDARD};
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
    /// Voltage across the auxiliary DC motor M, V (0 = off).
    pub aux_motor_voltage_v: f64,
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
            self.vehicle.x_m(),
            self.vehicle.y_m(),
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

/// The auxiliary node's step coefficients while the aux circuit is idle
/// ([`Plant::aux_idle`]), for the current step size: the general expressions with
/// g = laminar leakage on all four aux edges, no pump or relief flow, C_X = V_X/β.
#[derive(Clone, Copy, Debug, Default)]
struct AuxIdle {
    /// h / (C_X + h·Σg).
    hd_x: f64,
    /// hd_x·g.
    a_x: f64,
    /// h·g.
    h_lx: f64,
    /// h·g·a_x.
    t_x: f64,
}

impl AuxIdle {
    fn new(p: &crate::params::HydraulicsParams, inv_beta: f64, h: f64) -> Self {
        let lx = p.aux_valve.leakage_m3_per_s_per_pa;
        let hd_x = h / (p.aux_line_volume_m3 * inv_beta + h * (0.0 + 0.0 + lx + lx));
        let a_x = hd_x * lx;
        let h_lx = h * lx;
        Self {
            hd_x,
            a_x,
            h_lx,
            t_x: h_lx * a_x,
        }
    }
}

/// The pump node's step coefficients while the main valve is closed
/// ([`Plant::main_closed`]), for the current step size and shut-off opening, with
/// the relief shut (`[0]`) and open (`[1]`): the general expressions with
/// g = laminar leakage on all four main edges and C_P = V_P/β.
#[derive(Clone, Copy, Debug, Default)]
struct MainClosed {
    /// h / (C_P + h·Σg).
    hd_p: [f64; 2],
    /// hd_p·g.
    a_p: [f64; 2],
    /// h·g.
    h_lm: f64,
    /// h·g·a_p.
    t_p: [f64; 2],
    /// With the aux circuit idle too: the chamber rows' diagonal less the
    /// capacitance, h·Σg − t_P − t_X ...
    diag_hold: [f64; 2],
    /// ... and their coupling.
    m12_hold: [f64; 2],
    /// g_X, the aux valve's laminar leakage per edge, m³/(s·Pa) (holding path).
    aux_leak: f64,
    /// 2·g_X.
    two_aux_leak: f64,
    /// 2·g_M.
    two_main_leak: f64,
    /// 2·(g_M + g_X): each chamber's leakage to both valves' P and T ports.
    two_leak_sum: f64,
}

impl MainClosed {
    fn new(p: &crate::params::HydraulicsParams, c: &Consts, aux: &AuxIdle, lm: f64, h: f64) -> Self {
        let lx = p.aux_valve.leakage_m3_per_s_per_pa;
        let c_ab = p.cylinder_leakage_m3_per_s_per_pa;
        let cap_p = p.pump_line_volume_m3 * c.inv_beta;
        let g_pump = p.pump_leakage_m3_per_s_per_pa;
        let h_lm = h * lm;
        let g_hold = lm + lx + lm + lx + c_ab;
        let mut out = Self {
            h_lm,
            aux_leak: lx,
            two_aux_leak: 2.0 * lx,
            two_main_leak: 2.0 * lm,
            two_leak_sum: 2.0 * (lm + lx),
            ..Self::default()
        };
        for (i, g_rel) in [0.0, c.relief_g].into_iter().enumerate() {
            let hd_p = h / (cap_p + h * (g_pump + g_rel + lm + lm));
            out.hd_p[i] = hd_p;
            out.a_p[i] = hd_p * lm;
            out.t_p[i] = h_lm * out.a_p[i];
            out.m12_hold[i] = -h * c_ab - out.t_p[i] - aux.t_x;
            out.diag_hold[i] = h * g_hold - out.t_p[i] - aux.t_x;
        }
        out
    }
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
    // Step-size dependent discretisations, recomputed when dt changes.
    dt_cached: f64,
    main_lag: SecondOrderLag,
    aux_lag: SecondOrderLag,
    shutoff_decay: f64,
    motor_inv_den: f64,
    aux_idle_consts: AuxIdle,
    main_closed_consts: MainClosed,
    rod_step: RodStep,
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
        let lag = SecondOrderLag::new(1.0, 1.0, 0.0);
        let mut plant = Self {
            params,
            c,
            linkage,
            state,
            pose,
            time_s: 0.0,
            ledger: VolumeLedger::default(),
            last: LastFlows::default(),
            dt_cached: f64::NAN,
            main_lag: lag,
            aux_lag: lag,
            shutoff_decay: 1.0,
            motor_inv_den: 0.0,
            aux_idle_consts: AuxIdle::default(),
            main_closed_consts: MainClosed::default(),
            rod_step: RodStep::default(),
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
        self.areas = self.areas(&state);
        self.main_closed_consts = MainClosed::new(
            &self.params.hydraulics,
            &self.c,
            &self.aux_idle_consts,
            self.areas.main_leak,
            self.dt_cached,
        );
    }

    /// The state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// The parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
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
        self.main_closed_consts = MainClosed::new(
            &self.params.hydraulics,
            &self.c,
            &self.aux_idle_consts,
            self.areas.main_leak,
            self.dt_cached,
        );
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

    /// Flows, capacitances and forces at a state.
    #[inline(always)]
    fn evaluate<const AUX_IDLE: bool, const MAIN_CLOSED: bool, const EXTRAS: bool>(
        &self,
        st: &PlantState,
        u: &PlantInputs,
        pose: PoseTerms,
        road_load: RoadLoad,
        areas: &Areas,
        rod: &RodStep,
    ) -> Eval {
        let h = &self.params.hydraulics;
        let c = &self.c;
        let (k, pt, spt) = (c.k, c.p_t, c.sqrt_p_t);
        let (pp, px, pa, pb) = (
            st.pump_pressure_pa,
            st.aux_pressure_pa,
            st.chamber_a_pa,
            st.chamber_b_pa,
        );

        // Main valve: turbulent flow through the open edges (in series with the
        // shut-off valve, and the flow control valve on the P side), laminar clearance
        // leakage across every edge (through the shut-off valve's opening).
        let ar = areas;
        let fcv = h.flow_control_m3_per_s;
        let (lm, lm_b) = (ar.main_leak, ar.main_leak_b);
        // A closed edge (area 0) is laminar leakage alone: `orifice` and
        // `flow_control` would give (0, 0) and 0 + x = x, so skipping them is exact.
        let edge = |area: f64, dp: f64, c_l: f64, fc: Option<f64>| {
            if area == 0.0 {
                Flow { q: c_l * dp, g: c_l }
            } else {
                let f = flow_control(orifice(k, area, dp, pt, spt), fc);
                Flow {
                    q: f.q + c_l * dp,
                    g: f.g + c_l,
                }
            }
        };
        // MAIN_CLOSED (see `main_closed`): all four areas are 0, the closed-edge case.
        // `l` is the side's leakage (equal on both sides when MAIN_CLOSED).
        let main_edge = |area: f64, dp: f64, l: f64, fc: Option<f64>| {
            if MAIN_CLOSED {
                Flow { q: l * dp, g: l }
            } else {
                edge(area, dp, l, fc)
            }
        };
        // Beyond the saturation drop the flow control valve holds its setting:
        // `flow_control` would return (q_set·sign Δp, 0) after the root, so the
        // root is skipped.
        let supply_edge = |area: f64, saturation_pa: f64, dp: f64, l: f64| {
            if !MAIN_CLOSED && libm::fabs(dp) > saturation_pa {
                // saturation_pa is finite only with the valve fitted.
                let q_set = fcv.unwrap_or(0.0);
                Flow {
                    q: (if dp < 0.0 { -q_set } else { q_set }) + l * dp,
                    g: l,
                }
            } else {
                main_edge(area, dp, l, fcv)
            }
        };
        let q_pa = supply_edge(ar.pa, ar.pa_saturation_pa, pp - pa, lm);
        let q_pb = supply_edge(ar.pb, ar.pb_saturation_pa, pp - pb, lm_b);
        let q_at = main_edge(ar.at, pa, lm, None);
        let q_bt = main_edge(ar.bt, pb, lm_b, None);
        // Neutral P→T passage and burst hoses: none while MAIN_CLOSED (`plain`);
        // `orifice` returns (0, 0) at once for a zero area.
        let (q_pt, q_leak_p, q_leak_a, q_leak_b) = if MAIN_CLOSED || !EXTRAS {
            Default::default()
        } else {
            (
                orifice(k, ar.pt, pp, pt, spt),
                orifice(k, ar.leak_p, pp, pt, spt),
                orifice(k, ar.leak_a, pa, pt, spt),
                orifice(k, ar.leak_b, pb, pt, spt),
            )
        };

        // Main pump and relief.
        let q_pump = Flow {
            q: c.pump_m3_per_rpm * u.engine_speed_rpm - h.pump_leakage_m3_per_s_per_pa * pp,
            g: h.pump_leakage_m3_per_s_per_pa,
        };
        // A relief valve stuck open is an orifice to tank (faults take the general
        // path only).
        let q_rel = if EXTRAS && !MAIN_CLOSED && self.fx.relief_open {
            orifice(k, c.relief_open_area, pp, pt, spt)
        } else {
            relief(pp, h.relief_pressure_pa, c.relief_g)
        };

        // Auxiliary valve: its A/B ports go straight to the chambers, T to the
        // secondary reservoir.
        let lx = h.aux_valve.leakage_m3_per_s_per_pa;
        // AUX_IDLE (see `aux_idle`): both aux areas are 0, so every aux edge is the
        // closed-edge case of `edge`.
        let aux_edge = |area: f64, dp: f64| {
            if AUX_IDLE {
                Flow { q: lx * dp, g: lx }
            } else {
                edge(area, dp, lx, None)
            }
        };
        let q_xa = aux_edge(ar.xa, px - pa);
        let q_xb = aux_edge(ar.xb, px - pb);
        let q_axt = aux_edge(ar.xb, pa);
        let q_bxt = aux_edge(ar.xa, pb);

        // Auxiliary pump with inlet check valve: no reverse flow through the pump,
        // and no delivery once the secondary reservoir is empty.
        let w = st.aux_motor_speed_rad_per_s;
        let q_x_raw = c.aux_pump_m3_per_rad * w - h.aux_pump_leakage_m3_per_s_per_pa * px;
        // AUX_IDLE: ω = 0 and p_X ≥ 0, so q_x_raw ≤ 0: not flowing. A check valve
        // stuck closed passes nothing; stuck open, it lets the line drain back through
        // the pump's leakage path (q_x_raw < 0) into the secondary reservoir.
        let check = if AUX_IDLE || !EXTRAS {
            None
        } else {
            self.fx.check_open
        };
        let flowing = !AUX_IDLE && q_x_raw > 0.0 && st.secondary_reservoir_m3 > 0.0 && check != Some(false);
        let backflow = check == Some(true) && q_x_raw <= 0.0;
        let q_xp = if flowing || backflow {
            Flow {
                q: q_x_raw,
                g: h.aux_pump_leakage_m3_per_s_per_pa,
            }
        } else {
            Flow::default()
        };
        // AUX_IDLE: p_X ≤ cracking, the relief is shut. Stuck open (a fault: the
        // general path only), an orifice to the secondary reservoir.
        let q_xrel = if AUX_IDLE {
            Flow::default()
        } else if EXTRAS && self.fx.aux_relief_open {
            orifice(k, c.aux_relief_open_area, px, pt, spt)
        } else {
            relief(px, h.aux_relief_pressure_pa, c.aux_relief_g)
        };
        let pump_torque = if flowing { c.aux_pump_m3_per_rad * px } else { 0.0 };
        let motor_current = (u.aux_motor_voltage_v - c.motor_k * w) * c.inv_resistance;

        // Capacitances V/β.
        let beta = h.bulk_modulus_pa;
        let s = st.rod_position_m;
        let half = h.cylinder_half_stroke_m;
        // max(x, floor) written as a comparison: the same value (a NaN x also gives
        // the floor) without `f64::max`'s NaN-handling instructions.
        let at_least = |x: f64, floor: f64| if x > floor { x } else { floor };
        let vol_a = at_least(c.vol_a_centre + c.area_a * s, c.vol_floor);
        let vol_b = at_least(c.vol_b_centre - c.area_b * s, c.vol_floor);
        let ib = c.inv_beta;
        let cap = |v: f64, p: f64| {
            if p >= 0.0 {
                v * ib
            } else {
                v / bulk_modulus(beta, p)
            }
        };
        // MAIN_CLOSED: p_P ≥ 0.
        let cap_p = if MAIN_CLOSED {
            h.pump_line_volume_m3 * ib
        } else {
            cap(h.pump_line_volume_m3, pp)
        };
        // AUX_IDLE: p_X ≥ 0.
        let cap_x = if AUX_IDLE {
            h.aux_line_volume_m3 * ib
        } else {
            cap(h.aux_line_volume_m3, px)
        };
        let cap_a = cap(vol_a, pa);
        let cap_b = cap(vol_b, pb);
        let c_ab = h.cylinder_leakage_m3_per_s_per_pa;

        // Forces on the rod (+ = towards left steering).
        let v = st.rod_velocity_m_per_s;
        let (sg, dsg) = smooth_sign_eps_sq(v, c.friction_eps_sq);
        let n_sum = pose.n_sum;
        let curvature = pose.tan_mean * c.inv_wheelbase;
        // Lateral force on the front axle for the kinematic path, half per wheel;
        // aligning torque = (pneumatic + caster trail) · lateral force (RoadLoad).
        let align_each = road_load.align_each_per_tan_nm * pose.tan_mean;
        let scrub_each = road_load.scrub_each_nm;
        let road = (scrub_each * sg + align_each) * n_sum;
        let f_seal = h.seal_coulomb_friction_n;
        let seal = f_seal * sg + h.seal_viscous_friction_n_s_per_m * v;
        let mut force = c.area_a * pa - c.area_b * pb - seal - road;
        // M = m + h·c_v + h·dsg·(F_seal + scrub_each·n_sum) [+ h·D + h²·K beyond a
        // stop], the linkage ratio n_sum last (it ends the rod position's chain).
        let h_s = rod.h_s;
        let mut rod_mass = rod.mass_base + (h_s * dsg) * (f_seal + scrub_each * n_sum);
        // Beyond a stop (one test for both; the penetration is then non-zero).
        let rod_impulse = if libm::fabs(s) > half {
            let pen = if s > half { s - half } else { s + half };
            let (k_stop, d_stop) = (h.end_stop_stiffness_n_per_m, h.end_stop_damping_n_s_per_m);
            force -= k_stop * pen + d_stop * v;
            rod_mass += h_s * d_stop + h_s * h_s * k_stop;
            h_s * (force - k_stop * h_s * v)
        } else {
            h_s * force
        };

        Eval {
            q_pump,
            q_rel,
            q_pa,
            q_pb,
            q_at,
            q_bt,
            q_pt,
            q_leak_p,
            q_leak_a,
            q_leak_b,
            q_xp,
            q_xrel,
            q_xa,
            q_xb,
            q_axt,
            q_bxt,
            q_ab: c_ab * (pa - pb),
            c_ab,
            cap_p,
            cap_x,
            cap_a,
            cap_b,
            force,
            rod_mass,
            rod_impulse,
            motor_current,
            pump_torque,
            curvature,
        }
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
            key: [
                st.main_spool.to_bits(),
                st.aux_spool.to_bits(),
                st.v1_closure.to_bits(),
                st.v2_closure.to_bits(),
            ],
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

    /// Bring the cached valve areas to the spool positions and closure in `key`,
    /// recomputing only the valve whose spool left the cached areas (the areas are
    /// the same functions of their own spool either way), and the closed-valve
    /// coefficients only when the shut-off opening changed.
    fn refresh_areas(&mut self, key: [u64; 4], h_s: f64) {
        let hp = &self.params.hydraulics;
        let old = self.areas.key;
        if key[2] != old[2] || key[3] != old[3] {
            self.areas = self.areas(&self.state);
            self.main_closed_consts =
                MainClosed::new(hp, &self.c, &self.aux_idle_consts, self.areas.main_leak, h_s);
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

    /// The valve armatures as they stand after the last step.
    pub fn armatures(&self) -> &Armatures {
        &self.armatures
    }

    /// Set the armatures (e.g. start with a coil held in); they take effect at the
    /// next step unless a coil current changes them.
    pub fn set_armatures(&mut self, armatures: Armatures) {
        self.armatures = armatures;
        self.commands_cached = self.commands(&armatures);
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
        let h = &self.params.hydraulics;
        let pose = PoseTerms::new(&self.linkage.pose(state.rod_position_m));
        // h = 0: the step's rod mass and impulse are not used here.
        let e = self.evaluate::<false, false, true>(
            state,
            u,
            pose,
            self.road_load(u.vehicle_speed_m_per_s),
            &self.areas(state),
            &RodStep::default(),
        );
        let (um, ua, u1, u2) = self.commands(&self.latched(&self.armatures, u));
        let c = &self.c;
        let v = state.rod_velocity_m_per_s;
        let mv = &h.main_valve;
        let av = &h.aux_valve;
        let (wm, zm) = (mv.spool_natural_frequency_rad_per_s, mv.spool_damping_ratio);
        let (wa, za) = (av.spool_natural_frequency_rad_per_s, av.spool_damping_ratio);
        let speed = u.vehicle_speed_m_per_s;
        let psi = state.vehicle.heading_rad();
        [
            (e.q_pump.q - e.q_rel.q - e.q_pa.q - e.q_pb.q - e.q_pt.q - e.q_leak_p.q) / e.cap_p,
            (e.q_xp.q - e.q_xrel.q - e.q_xa.q - e.q_xb.q) / e.cap_x,
            (e.q_pa.q + e.q_xa.q - e.q_at.q - e.q_axt.q - e.q_ab - c.area_a * v - e.q_leak_a.q) / e.cap_a,
            (e.q_pb.q + e.q_xb.q - e.q_bt.q - e.q_bxt.q + e.q_ab + c.area_b * v - e.q_leak_b.q) / e.cap_b,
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
                (c.motor_k * e.motor_current - e.pump_torque) / h.aux_motor_inertia_kg_m2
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
            return;
        }
        match (self.aux_idle(u), self.main_closed()) {
            (true, true) => self.integrate::<true, true, false>(dt_s, u),
            (true, false) => self.integrate::<true, false, false>(dt_s, u),
            (false, true) => self.integrate::<false, true, false>(dt_s, u),
            (false, false) => self.integrate::<false, false, false>(dt_s, u),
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
        self.integrate::<false, false, true>(dt_s, &u);
        if self.fx.stalled {
            self.state.aux_motor_speed_rad_per_s = 0.0;
            self.last.motor_current = u.aux_motor_voltage_v * self.c.inv_resistance;
        }
    }

    /// Bring the caches (step-size constants, road load, valve areas, coil
    /// commands) up to date for a step of `dt_s` with inputs `u`; false (and nothing
    /// changed) for a step that is not positive and finite.
    #[inline(always)]
    fn refresh_caches(&mut self, dt_s: f64, u: &PlantInputs) -> bool {
        let h = dt_s;
        // `dt_cached` only ever holds a valid step (NaN at start), so the validity
        // check is needed only when the step changes.
        if h.to_bits() != self.dt_cached.to_bits() {
            if !(dt_s > 0.0 && dt_s.is_finite()) {
                return false;
            }
            let hp = &self.params.hydraulics;
            self.main_lag = SecondOrderLag::new(
                hp.main_valve.spool_natural_frequency_rad_per_s,
                hp.main_valve.spool_damping_ratio,
                h,
            );
            self.aux_lag = SecondOrderLag::new(
                hp.aux_valve.spool_natural_frequency_rad_per_s,
                hp.aux_valve.spool_damping_ratio,
                h,
            );
            self.shutoff_decay = libm::exp(-h / hp.shutoff_time_constant_s);
            let km = self.c.motor_k;
            self.motor_inv_den = 1.0 / (hp.aux_motor_inertia_kg_m2 + h * km * km * self.c.inv_resistance);
            self.rod_step = RodStep {
                h_s: h,
                h_area_a: h * self.c.area_a,
                neg_h_area_b: -h * self.c.area_b,
                mass_base: self.c.mass + h * hp.seal_viscous_friction_n_s_per_m,
            };
            self.aux_idle_consts = AuxIdle::new(hp, self.c.inv_beta, h);
            self.main_closed_consts =
                MainClosed::new(hp, &self.c, &self.aux_idle_consts, self.areas.main_leak, h);
            self.dt_cached = h;
        }
        if u.vehicle_speed_m_per_s.to_bits() != self.speed_cached.to_bits() {
            self.road_load = self.road_load(u.vehicle_speed_m_per_s);
            self.speed_cached = u.vehicle_speed_m_per_s;
        }
        let key = [
            self.state.main_spool.to_bits(),
            self.state.aux_spool.to_bits(),
            self.state.v1_closure.to_bits(),
            self.state.v2_closure.to_bits(),
        ];
        let ak = &self.areas.key;
        if (key[0] ^ ak[0]) | (key[1] ^ ak[1]) | (key[2] ^ ak[2]) | (key[3] ^ ak[3]) != 0 {
            self.refresh_areas(key, h);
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
            self.commands_cached = self.commands(&self.armatures);
            self.commands_key = ckey;
        }
        true
    }

    /// [`Self::step`] always through the general path (tests compare the fast
    /// paths with it).
    #[cfg(test)]
    fn step_general(&mut self, dt_s: f64, u: &PlantInputs) {
        if self.refresh_caches(dt_s, u) {
            if self.extras() {
                self.integrate::<false, false, true>(dt_s, u);
            } else {
                self.integrate::<false, false, false>(dt_s, u);
            }
        }
    }

    /// Whether the auxiliary circuit is idle over the next step: both aux valve
    /// edges closed (spool inside its overlap), motor stopped and unpowered, p_X
    /// between 0 and the aux relief's cracking pressure. Then the pump does not
    /// deliver (its check valve holds, ω = 0, p_X ≥ 0), the relief is shut, the
    /// aux edges are laminar leakage only and the X node's capacitance is V/β: the
    /// X row of the step has constant coefficients ([`AuxIdle`]), evaluated once
    /// with the same expressions as the general path (p_X still moves with the
    /// leakage). With the main valve closed as well, the holding path also sums
    /// its leakage flows per pressure: the same equations, the same numbers to
    /// round-off (test `fast_paths_agree_with_the_general_step`).
    #[inline]
    fn aux_idle(&self, u: &PlantInputs) -> bool {
        let st = &self.state;
        // Tested on the bits, without branches: ω and V are +0, p_X has a clear
        // sign bit (a stricter test than == 0 / ≥ 0, which only sends the rare −0
        // to the general path).
        let px = st.aux_pressure_pa;
        let zero =
            (st.aux_motor_speed_rad_per_s.to_bits() | u.aux_motor_voltage_v.to_bits() | (px.to_bits() >> 63))
                == 0;
        self.areas.aux_closed & zero & (px <= self.params.hydraulics.aux_relief_pressure_pa)
    }

    /// Whether all four main valve edges are closed (spool inside its overlap) and
    /// p_P ≥ 0: then every main edge is laminar leakage only and C_P = V_P/β, so the
    /// P row of the step has constant coefficients for each state of the relief
    /// ([`MainClosed`], evaluated with the same expressions as the general path).
    #[inline]
    fn main_closed(&self) -> bool {
        self.areas.main_closed & (self.state.pump_pressure_pa.to_bits() >> 63 == 0)
    }

    /// One step of the stiff core, the lags, the motor and the vehicle (caches
    /// already refreshed); `AUX_IDLE` only when [`Self::aux_idle`].
    #[inline(always)]
    fn integrate<const AUX_IDLE: bool, const MAIN_CLOSED: bool, const EXTRAS: bool>(
        &mut self,
        h: f64,
        u: &PlantInputs,
    ) {
        let rod = self.rod_step;
        let e = self.evaluate::<AUX_IDLE, MAIN_CLOSED, EXTRAS>(
            &self.state,
            u,
            self.pose,
            self.road_load,
            &self.areas,
            &rod,
        );
        let (aa, ab) = (self.c.area_a, self.c.area_b);
        let v = self.state.rod_velocity_m_per_s;

        // Net flows into each node at the old state; valve flows into the chambers
        // (the chamber rows below extend them, and the outputs linearise them), and
        // the returns, aggregated here so that the twelve element flows need not
        // stay live over the solve.
        let hold = AUX_IDLE && MAIN_CLOSED;
        let lm = self.areas.main_leak;
        let (q_p, q_x, into_a0, into_b0, tank0, res0) = if hold {
            // Holding, every valve edge is laminar leakage (g_M on the main valve,
            // g_X on the aux valve) and neither the aux pump nor its relief flows:
            // the same sums collected per pressure,
            //   q_P = q_pump − q_rel − g_M (2 p_P − p_A − p_B),
            //   q_X = −g_X (2 p_X − p_A − p_B),
            //   into_A = g_M p_P + g_X p_X − 2 (g_M + g_X) p_A   (and B),
            //   tank = q_rel + g_M (p_A + p_B),   reservoir = g_X (p_A + p_B).
            let st = &self.state;
            let (pp, px) = (st.pump_pressure_pa, st.aux_pressure_pa);
            let (pa, pb) = (st.chamber_a_pa, st.chamber_b_pa);
            let ho = &self.main_closed_consts;
            let sum_ab = pa + pb;
            let feed = lm * pp + ho.aux_leak * px;
            (
                e.q_pump.q - e.q_rel.q - (ho.two_main_leak * pp - lm * sum_ab),
                ho.aux_leak * sum_ab - ho.two_aux_leak * px,
                feed - ho.two_leak_sum * pa,
                feed - ho.two_leak_sum * pb,
                e.q_rel.q + lm * sum_ab,
                ho.aux_leak * sum_ab,
            )
        } else {
            // AUX_IDLE: no pump or relief flow (both +0; 0 − 0 − a − b = −(a + b)).
            let q_x = if AUX_IDLE {
                -(e.q_xa.q + e.q_xb.q)
            } else {
                e.q_xp.q - e.q_xrel.q - e.q_xa.q - e.q_xb.q
            };
            let res0 = if AUX_IDLE {
                e.q_axt.q + e.q_bxt.q
            } else {
                e.q_xrel.q + e.q_axt.q + e.q_bxt.q
            };
            // The neutral P→T passage and burst hoses last (each +0 when absent, which
            // leaves the sums unchanged bit for bit).
            let (q_p0, tank0) = (
                e.q_pump.q - e.q_rel.q - e.q_pa.q - e.q_pb.q,
                e.q_rel.q + e.q_at.q + e.q_bt.q,
            );
            let (q_p, tank0) = if EXTRAS {
                (
                    q_p0 - (e.q_pt.q + e.q_leak_p.q),
                    tank0 + ((e.q_pt.q + e.q_leak_p.q) + (e.q_leak_a.q + e.q_leak_b.q)),
                )
            } else {
                (q_p0, tank0)
            };
            (
                q_p,
                q_x,
                e.q_pa.q + e.q_xa.q - e.q_at.q - e.q_axt.q,
                e.q_pb.q + e.q_xb.q - e.q_bt.q - e.q_bxt.q,
                tank0,
                res0,
            )
        };
        let (q_a, q_b) = (into_a0 - e.q_ab - aa * v, into_b0 + e.q_ab + ab * v);
        let (q_a, q_b) = if EXTRAS {
            (q_a - e.q_leak_a.q, q_b - e.q_leak_b.q)
        } else {
            (q_a, q_b)
        };

        // Pump nodes: Δp_P = e_P + a_PA Δp_A + a_PB Δp_B (and likewise X).
        let mc = &self.main_closed_consts;
        let ri = (e.q_rel.g != 0.0) as usize;
        // The P row has the closed valve's coefficients whenever both supply edges
        // pass their laminar leakage slope alone (closed, or the flow control valve
        // saturated: slope 0 + leakage) and p_P ≥ 0 (C_P = V_P/β): the same
        // expressions, evaluated in `MainClosed`, so the same numbers.
        // (`plain`: both sides' leakage equal, no P→T passage, no fault.)
        let p_row_const = MAIN_CLOSED
            || (self.areas.plain
                & (e.q_pa.g == lm)
                & (e.q_pb.g == lm)
                & (self.state.pump_pressure_pa.to_bits() >> 63 == 0));
        // h·g_P·a_P products of the chamber rows. The block is symmetric:
        // u_AB = h·g_PA·hd_P·g_PB = u_BA (one product for both; likewise t_AB = t_BA
        // below).
        let (e_p, a_pa, a_pb, u_aa, u_ab, u_bb, hg_pa, hg_pb) = if p_row_const {
            let t = mc.t_p[ri];
            (
                mc.hd_p[ri] * q_p,
                mc.a_p[ri],
                mc.a_p[ri],
                t,
                t,
                t,
                mc.h_lm,
                mc.h_lm,
            )
        } else {
            let g_p = e.q_pump.g + e.q_rel.g + e.q_pa.g + e.q_pb.g;
            let g_p = if EXTRAS {
                g_p + (e.q_pt.g + e.q_leak_p.g)
            } else {
                g_p
            };
            let hd_p = h / (e.cap_p + h * g_p);
            let (a_pa, a_pb) = (hd_p * e.q_pa.g, hd_p * e.q_pb.g);
            let (hg_pa, hg_pb) = (h * e.q_pa.g, h * e.q_pb.g);
            (
                hd_p * q_p,
                a_pa,
                a_pb,
                hg_pa * a_pa,
                hg_pa * a_pb,
                hg_pb * a_pb,
                hg_pa,
                hg_pb,
            )
        };
        let ai = self.aux_idle_consts;
        let (e_x, a_xa, a_xb) = if AUX_IDLE {
            (ai.hd_x * q_x, ai.a_x, ai.a_x)
        } else {
            let hd_x = h / (e.cap_x + h * (e.q_xp.g + e.q_xrel.g + e.q_xa.g + e.q_xb.g));
            (hd_x * q_x, hd_x * e.q_xa.g, hd_x * e.q_xb.g)
        };
        // h·g_X·a_X products of the chamber rows (constants while idle).
        let (t_aa, t_ab, t_bb, hg_xa, hg_xb) = if AUX_IDLE {
            (ai.t_x, ai.t_x, ai.t_x, ai.h_lx, ai.h_lx)
        } else {
            let (hg_xa, hg_xb) = (h * e.q_xa.g, h * e.q_xb.g);
            (hg_xa * a_xa, hg_xa * a_xb, hg_xb * a_xb, hg_xa, hg_xb)
        };

        // Chamber rows: P Δp + m Δv = r, P = [m11 m12; m12 m22], m = [m13; m23].
        let (m11, m12, m22) = if AUX_IDLE && MAIN_CLOSED {
            // Everything but the capacitances is constant while holding.
            let (diag, off) = (mc.diag_hold[ri], mc.m12_hold[ri]);
            (e.cap_a + diag, off, e.cap_b + diag)
        } else {
            let g_a = e.q_pa.g + e.q_xa.g + e.q_at.g + e.q_axt.g + e.c_ab;
            let g_b = e.q_pb.g + e.q_xb.g + e.q_bt.g + e.q_bxt.g + e.c_ab;
            let (g_a, g_b) = if EXTRAS {
                (g_a + e.q_leak_a.g, g_b + e.q_leak_b.g)
            } else {
                (g_a, g_b)
            };
            (
                e.cap_a + h * g_a - u_aa - t_aa,
                -h * e.c_ab - u_ab - t_ab,
                e.cap_b + h * g_b - u_bb - t_bb,
            )
        };
        let (m13, m23) = (rod.h_area_a, rod.neg_h_area_b);
        let r1 = h * q_a + hg_pa * e_p + hg_xa * e_x;
        let r2 = h * q_b + hg_pb * e_p + hg_xb * e_x;

        // Rod: M Δv = f + h A_A Δp_A − h A_B Δp_B, M = m + h D + h² K,
        // f = h (F − K h v) (Eval::rod_mass, Eval::rod_impulse), i.e.
        // −m13 Δp_A − m23 Δp_B + M Δv = f.
        //
        // Block elimination with the chamber block first: P holds no term of the rod
        // velocity, so its determinant D and adjugate products are formed while the
        // velocity's friction terms (smooth sign: a root and a division) are still
        // running. With z = adj(P) m (= (mᵀ adj(P))ᵀ, P being symmetric)
        //   Δv = (D f + z·r) / (D M + z·m),
        //   Δp = (adj(P) r − z Δv) / D,
        // one division between the rod's state and its update, and no product of M
        // with the 2×2 block (as a Cramer solve of the reduced system would have).
        let (m_rod, f_rod) = (e.rod_mass, e.rod_impulse);
        let det_p = m11 * m22 - m12 * m12;
        let inv_det_p = 1.0 / det_p;
        let (z1, z2) = (m22 * m13 - m12 * m23, m11 * m23 - m12 * m13);
        let coupling = z1 * m13 + z2 * m23;
        let (y1, y2) = (m22 * r1 - m12 * r2, m11 * r2 - m12 * r1);
        let d_v = (det_p * f_rod + (z1 * r1 + z2 * r2)) / (det_p * m_rod + coupling);
        let d_a = (y1 - z1 * d_v) * inv_det_p;
        let d_b = (y2 - z2 * d_v) * inv_det_p;
        let d_s = h * (v + d_v);
        let d_p_p = e_p + a_pa * d_a + a_pb * d_b;
        let d_p_x = e_x + a_xa * d_a + a_xb * d_b;

        // Linearised element flows over the step (= flows at the new state to first
        // order), summed per destination: q + g·Δ of each element, the q parts
        // aggregated above.
        let q_pump = e.q_pump.q - e.q_pump.g * d_p_p;
        let q_rel = e.q_rel.q + e.q_rel.g * d_p_p;
        let q_xp = if AUX_IDLE {
            0.0
        } else {
            e.q_xp.q - e.q_xp.g * d_p_x
        };
        let (tank, to_reservoir, into_a, into_b, unloading, leak) = if hold {
            // The same sums as above, collected per Δp.
            let ho = &self.main_closed_consts;
            let sum_d = d_a + d_b;
            let feed = lm * d_p_p + ho.aux_leak * d_p_x;
            (
                tank0 + (e.q_rel.g * d_p_p + lm * sum_d),
                h * (res0 + ho.aux_leak * sum_d),
                into_a0 + (feed - ho.two_leak_sum * d_a),
                into_b0 + (feed - ho.two_leak_sum * d_b),
                0.0,
                0.0,
            )
        } else {
            let tank = tank0 + (e.q_rel.g * d_p_p + e.q_at.g * d_a + e.q_bt.g * d_b);
            let (tank, unloading, leak) = if EXTRAS {
                let leak = (e.q_leak_p.q + e.q_leak_p.g * d_p_p)
                    + (e.q_leak_a.q + e.q_leak_a.g * d_a)
                    + (e.q_leak_b.q + e.q_leak_b.g * d_b);
                (
                    tank + ((e.q_pt.g + e.q_leak_p.g) * d_p_p + (e.q_leak_a.g * d_a + e.q_leak_b.g * d_b)),
                    e.q_pt.q + e.q_pt.g * d_p_p,
                    leak,
                )
            } else {
                (tank, 0.0, 0.0)
            };
            // AUX_IDLE: the aux relief's slope is +0.
            let to_reservoir = if AUX_IDLE {
                h * (res0 + (e.q_axt.g * d_a + e.q_bxt.g * d_b))
            } else {
                h * (res0 + (e.q_xrel.g * d_p_x + e.q_axt.g * d_a + e.q_bxt.g * d_b))
            };
            (
                tank,
                to_reservoir,
                into_a0 + e.q_pa.g * (d_p_p - d_a) + e.q_xa.g * (d_p_x - d_a) - (e.q_at.g + e.q_axt.g) * d_a,
                into_b0 + e.q_pb.g * (d_p_p - d_b) + e.q_xb.g * (d_p_x - d_b) - (e.q_bt.g + e.q_bxt.g) * d_b,
                unloading,
                leak,
            )
        };
        let lg = &mut self.ledger;
        lg.main_pumped_m3 += h * q_pump;
        // AUX_IDLE: q_xp is +0, adding it changes nothing.
        if !AUX_IDLE {
            lg.aux_pumped_m3 += h * q_xp;
        }
        lg.tank_return_m3 += h * tank;
        if EXTRAS {
            lg.leak_m3 += h * leak;
        }
        lg.reservoir_return_m3 += to_reservoir;
        lg.compressed_m3 += e.cap_p * d_p_p + e.cap_x * d_p_x + e.cap_a * d_a + e.cap_b * d_b;
        lg.displaced_m3 += (aa - ab) * d_s;
        lg.swept_a_m3 += aa * d_s;

        // Pressures from the stored volumes (identical to p + Δp unless cavitating).
        // The state is updated in place (no copy of it per step).
        let beta = self.params.hydraulics.bulk_modulus_pa;
        let ns = &mut self.state;
        let old = [
            ns.pump_pressure_pa,
            ns.aux_pressure_pa,
            ns.chamber_a_pa,
            ns.chamber_b_pa,
        ];
        let new = [old[0] + d_p_p, old[1] + d_p_x, old[2] + d_a, old[3] + d_b];
        // All eight with a clear sign bit (≥ +0): `pressure_after` is p + Δp for each,
        // so the four are taken at once; otherwise (−0, negative, NaN) each goes
        // through `pressure_after` as before.
        let signs = old.iter().chain(&new).fold(0u64, |acc, p| acc | p.to_bits());
        if signs >> 63 == 0 {
            [
                ns.pump_pressure_pa,
                ns.aux_pressure_pa,
                ns.chamber_a_pa,
                ns.chamber_b_pa,
            ] = new;
        } else {
            ns.pump_pressure_pa = pressure_after(beta, old[0], d_p_p);
            ns.aux_pressure_pa = pressure_after(beta, old[1], d_p_x);
            ns.chamber_a_pa = pressure_after(beta, old[2], d_a);
            ns.chamber_b_pa = pressure_after(beta, old[3], d_b);
        }
        ns.rod_velocity_m_per_s += d_v;
        ns.rod_position_m += d_s;
        // AUX_IDLE: q_xp is +0 (x − 0 = x).
        ns.secondary_reservoir_m3 += if AUX_IDLE {
            to_reservoir
        } else {
            to_reservoir - h * q_xp
        };

        let (um, ua, u1, u2) = self.commands_cached;
        // Both spools resting on their commands (bit for bit: then `step` would
        // return at once) is tested with one branch.
        let resting = (ns.main_spool.to_bits() ^ um.to_bits())
            | ns.main_spool_rate_per_s.to_bits()
            | (ns.aux_spool.to_bits() ^ ua.to_bits())
            | ns.aux_spool_rate_per_s.to_bits();
        if resting != 0 {
            self.main_lag
                .step(&mut ns.main_spool, &mut ns.main_spool_rate_per_s, um);
            self.aux_lag
                .step(&mut ns.aux_spool, &mut ns.aux_spool_rate_per_s, ua);
        }
        // Snap onto the target once within 1e-9 (areas are cached while it rests).
        // At rest on the target the update would give `us` again: skipped.
        let decay = self.shutoff_decay;
        let lag = |closure: &mut f64, target: f64| {
            if *closure != target {
                let dc = (*closure - target) * decay;
                *closure = if libm::fabs(dc) < 1e-9 {
                    target
                } else {
                    target + dc
                };
            }
        };
        lag(&mut ns.v1_closure, u1);
        lag(&mut ns.v2_closure, u2);

        // Auxiliary motor: J ω̇ = k (V − k ω)/R − T_pump, implicit in the back-EMF.
        let hp = &self.params.hydraulics;
        let (km, ir, j) = (self.c.motor_k, self.c.inv_resistance, hp.aux_motor_inertia_kg_m2);
        // AUX_IDLE: ω = 0, V = 0, no pump torque: the update gives 0.
        ns.aux_motor_speed_rad_per_s = if AUX_IDLE {
            0.0
        } else {
            (j * ns.aux_motor_speed_rad_per_s + h * (km * u.aux_motor_voltage_v * ir - e.pump_torque))
                * self.motor_inv_den
        };

        let new_pose = PoseTerms::new(&self.linkage.pose(ns.rod_position_m));
        let k1 = new_pose.tan_mean * self.c.inv_wheelbase;
        ns.vehicle.step(h, u.vehicle_speed_m_per_s, e.curvature, k1);
        self.last = LastFlows {
            pump: q_pump,
            relief: q_rel,
            into_a,
            into_b,
            tank,
            unloading,
            leak,
            aux_pump: q_xp,
            // AUX_IDLE: V and ω are +0, so is the current.
            motor_current: if AUX_IDLE {
                0.0
            } else {
                (u.aux_motor_voltage_v - km * ns.aux_motor_speed_rad_per_s) * ir
            },
        };

        self.pose = new_pose;
        self.time_s += h;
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
            wheel_angle_left_rad: pose.left.angle_rad(),
            wheel_angle_right_rad: pose.right.angle_rad(),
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
            vehicle_x_m: st.vehicle.x_m(),
            vehicle_y_m: st.vehicle.y_m(),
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
