//! The plant step's fast paths: the same linearly implicit Euler step as the general
//! step in [`super`] (`Plant::integrate_general`, the specification, docs/plant.md),
//! specialised for the states a healthy closed-centre plant spends most of its time
//! in. Every specialisation here folds a term that is exactly zero or exactly constant
//! under its stated assumption, so it computes the same equations; the only
//! differences from the general step are the order of summation (round-off). Test
//! `fast_paths_agree_with_the_general_step` (plant_tests.rs) steps each variant from
//! random states and inputs against the general step.
//!
//! | fast path | assumes | saves (docs/performance.md, the 10 s turn) |
//! | --- | --- | --- |
//! | no extras (`Plant::step` only comes here without faults and with a closed centre) | no neutral P→T passage, no burst hose, relief not stuck open, check valve healthy | the four extra orifices and their sums |
//! | `AUX_IDLE` ([`Plant::aux_idle`]) | aux spool in its overlap, motor at rest and unpowered, 0 ≤ p_X ≤ aux cracking | the X row's division and the aux edges' roots: constants in [`AuxIdle`] |
//! | `MAIN_CLOSED` ([`Plant::main_closed`]) | main spool in its overlap, p_P ≥ 0, both sides' leakage equal | the P row's division: constants in [`MainClosed`], ≈ 2 % (holding path summed per pressure) |
//! | flow control valve saturated (`supply_edge`) | \|Δp\| beyond `Areas::pa_saturation_pa`, where `flow_control` returns the setting with slope 0 | the orifice root, and the P row's division (closed-valve constants), ≈ 5 % |
//! | bit-level sign tests (`aux_idle`, the pressure update, the resting spools) | a clear sign bit means ≥ +0; −0 and NaN take the general branch | a few compares and branches per step |
//! | [`sqrt`] (SSE2 intrinsic) | x86_64 with SSE2; IEEE sqrt is correctly rounded, so the bits equal `libm::sqrt`'s | libm's x86 `asm!` sqrt is opaque and non-VEX (8× slower step under `+avx`) |

use super::{Areas, Consts, Eval, LastFlows, Plant, PlantInputs, PlantState, PoseTerms, RoadLoad, RodStep};
use crate::components::{
    bulk_modulus, flow_control, orifice, pressure_after, relief, smooth_sign_eps_sq, Flow,
};

/// IEEE square root (correctly rounded, so bit for bit the same as `libm::sqrt`).
///
/// Assumes: x86_64 with SSE2 (otherwise it is `libm::sqrt`). Saves: `libm::sqrt`'s
/// x86 version is an `asm!` block, opaque to the optimiser and always the legacy
/// (non-VEX) encoding, which stalls badly when the surrounding code is compiled for
/// AVX (measured: the plant step 8× slower with `-C target-feature=+avx`). The
/// intrinsic lets the compiler schedule it and pick the encoding. `core` has no
/// stable `f64::sqrt`, hence this shim.
#[inline(always)]
pub(crate) fn sqrt(x: f64) -> f64 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        use core::arch::x86_64::{_mm_cvtsd_f64, _mm_set_sd, _mm_sqrt_pd};
        // SAFETY: the three intrinsics need SSE2 only, which this branch is compiled
        // for (`target_feature = "sse2"`); they touch no memory.
        unsafe { _mm_cvtsd_f64(_mm_sqrt_pd(_mm_set_sd(x))) }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        libm::sqrt(x)
    }
}

/// The auxiliary node's step coefficients while the aux circuit is idle
/// ([`Plant::aux_idle`]), for the current step size: the general expressions with
/// g = laminar leakage on all four aux edges, no pump or relief flow, C_X = V_X/β.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct AuxIdle {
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
    pub(super) fn new(p: &crate::params::HydraulicsParams, inv_beta: f64, h: f64) -> Self {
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
pub(super) struct MainClosed {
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
    pub(super) fn new(
        p: &crate::params::HydraulicsParams,
        c: &Consts,
        aux: &AuxIdle,
        lm: f64,
        h: f64,
    ) -> Self {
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

/// A fast step's evaluation at its start state ([`Plant::evaluate_fast`]), with what
/// the rod row's step-size terms are made of, so that another step size's are formed
/// from it ([`Self::for_step`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct StartEval {
    /// The flows, capacitances and forces, and the rod mass and impulse of the step
    /// it was evaluated for.
    pub(super) e: Eval,
    /// The friction's smooth-sign slope at the rod velocity, s/m.
    dsg: f64,
    /// F_seal + scrub_each·n_sum: the friction forces the slope multiplies, N.
    friction_force: f64,
    /// The rod beyond an end stop (then [`Eval::force`] holds the stop's force).
    beyond_stop: bool,
}

impl StartEval {
    /// The same evaluation for the step of `rod` (rod velocity `v`, m/s): the rod
    /// row's mass M = m + h·c_v + h·dsg·(F_seal + scrub_each·n_sum) [+ h·D + h²·K
    /// beyond a stop], kg, and impulse h·(F − K·h·v) [K = 0 inside the stops], N·s,
    /// by the expressions of [`Plant::evaluate_fast`] (the same bits as evaluating
    /// for that step).
    #[inline(always)]
    pub(super) fn for_step(&self, hp: &crate::params::HydraulicsParams, rod: &RodStep, v: f64) -> Self {
        let h_s = rod.h_s;
        let mut rod_mass = rod.mass_base + (h_s * self.dsg) * self.friction_force;
        let rod_impulse = if self.beyond_stop {
            let (k_stop, d_stop) = (hp.end_stop_stiffness_n_per_m, hp.end_stop_damping_n_s_per_m);
            rod_mass += h_s * d_stop + h_s * h_s * k_stop;
            h_s * (self.e.force - k_stop * h_s * v)
        } else {
            h_s * self.e.force
        };
        let mut out = *self;
        out.e.rod_mass = rod_mass;
        out.e.rod_impulse = rod_impulse;
        out
    }
}

impl Plant {
    /// [`Plant::step`] for a healthy closed-centre plant (no extras): the variant
    /// for whether the aux circuit is idle and the main valve closed.
    #[inline(always)]
    pub(super) fn step_fast(&mut self, h: f64, u: &PlantInputs) {
        match (self.aux_idle(u), self.main_closed()) {
            (true, true) => self.integrate_fast::<true, true>(h, u),
            (true, false) => self.integrate_fast::<true, false>(h, u),
            (false, true) => self.integrate_fast::<false, true>(h, u),
            (false, false) => self.integrate_fast::<false, false>(h, u),
        }
    }

    /// The adaptive trial's first two plant steps from one start state: the whole
    /// step `h` (its state returned, [`PlantState::to_array`]), back to `start` (a
    /// snapshot of the plant as it is now), then the first half step `h`/2 — the
    /// plant left after it. The same bits as `step(h)`, `to_array`,
    /// `restore(start)`, `step(h / 2)`: both steps start from the same state with
    /// the same inputs and caches, so on a fast path the evaluation at the start
    /// (`evaluate_fast`, every flow, capacitance and force) is made once
    /// and only the rod row's step-size terms are formed per step (test
    /// `whole_and_first_half_give_the_bits_of_two_separate_steps`). A faulted or
    /// non-closed-centre plant takes the two steps separately.
    pub fn step_whole_and_first_half(
        &mut self,
        h: f64,
        u: &PlantInputs,
        start: &super::PlantSnapshot,
    ) -> [f64; super::N_STATES] {
        if !self.refresh_caches(h, u) || self.extras() {
            // Nothing to share: a step that does nothing, or the general path.
            if self.extras() {
                self.step_faulted(h, u);
            }
            let y1 = self.state.to_array();
            self.restore(start);
            self.step(0.5 * h, u);
            return y1;
        }
        match (self.aux_idle(u), self.main_closed()) {
            (true, true) => self.whole_and_first_half::<true, true>(h, u, start),
            (true, false) => self.whole_and_first_half::<true, false>(h, u, start),
            (false, true) => self.whole_and_first_half::<false, true>(h, u, start),
            (false, false) => self.whole_and_first_half::<false, false>(h, u, start),
        }
    }

    /// [`Self::step_whole_and_first_half`] on one fast path (caches refreshed for
    /// the whole step).
    #[inline(never)]
    fn whole_and_first_half<const AUX_IDLE: bool, const MAIN_CLOSED: bool>(
        &mut self,
        h: f64,
        u: &PlantInputs,
        start: &super::PlantSnapshot,
    ) -> [f64; super::N_STATES] {
        let e0 = self.evaluate_fast::<AUX_IDLE, MAIN_CLOSED>(
            &self.state,
            u,
            self.pose,
            self.road_load,
            &self.areas,
            &self.step_consts.rod,
        );
        self.integrate_fast_from::<AUX_IDLE, MAIN_CLOSED>(h, u, &e0);
        let y1 = self.state.to_array();
        // Back to the start: only what a fast step changes. The caches the whole
        // step was refreshed to (valve areas, armatures, coil commands, road load)
        // are those of this state and `u`, so `restore` and `refresh_caches` would
        // bring them back to the same bits; only the step constants change, to h/2.
        self.restore_motion(start);
        let h2 = 0.5 * h;
        if h2.to_bits() != self.step_consts.h_s.to_bits() {
            if h2 == 0.0 {
                // h/2 underflowed: that step does nothing.
                return y1;
            }
            self.change_step(h2);
        }
        debug_assert!(
            self.areas.key == Self::areas_key(&self.state)
                && self.speed_cached.to_bits() == u.vehicle_speed_m_per_s.to_bits()
                && self.commands_key[0] == u.sa_current_a.to_bits()
                && self.commands_key[5] == u.v2_current_a.to_bits()
                && !self.extras()
                && self.aux_idle(u) == AUX_IDLE
                && self.main_closed() == MAIN_CLOSED,
            "the first half step has the whole step's caches and path"
        );
        let e_half = e0.for_step(
            &self.params.hydraulics,
            &self.step_consts.rod,
            self.state.rod_velocity_m_per_s,
        );
        self.integrate_fast_from::<AUX_IDLE, MAIN_CLOSED>(h2, u, &e_half);
        y1
    }

    /// Flows, capacitances and forces at a state, and the rod row's mass and
    /// impulse for the step of `rod`. Only those two depend on the step size: the
    /// adaptive trial's whole step and first half start from the same state and share
    /// the rest, with the rod terms of the half formed by [`StartEval::for_step`]
    /// ([`Plant::step_whole_and_first_half`]).
    #[inline(always)]
    pub(super) fn evaluate_fast<const AUX_IDLE: bool, const MAIN_CLOSED: bool>(
        &self,
        st: &PlantState,
        u: &PlantInputs,
        pose: PoseTerms,
        road_load: RoadLoad,
        areas: &Areas,
        rod: &RodStep,
    ) -> StartEval {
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
        // No neutral P→T passage and no burst hose here (closed centre, no fault).

        // Main pump and relief.
        let q_pump = Flow {
            q: c.pump_m3_per_rpm * u.engine_speed_rpm - h.pump_leakage_m3_per_s_per_pa * pp,
            g: h.pump_leakage_m3_per_s_per_pa,
        };
        // No fault here: the relief valve is its static characteristic.
        let q_rel = relief(pp, h.relief_pressure_pa, c.relief_g);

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
        // AUX_IDLE: ω = 0 and p_X ≥ 0, so q_x_raw ≤ 0: not flowing. No fault here:
        // the check valve is healthy.
        let flowing = !AUX_IDLE && q_x_raw > 0.0 && st.secondary_reservoir_m3 > 0.0;
        let q_xp = if flowing {
            Flow {
                q: q_x_raw,
                g: h.aux_pump_leakage_m3_per_s_per_pa,
            }
        } else {
            Flow::default()
        };
        // AUX_IDLE: p_X ≤ cracking, the relief is shut.
        let q_xrel = if AUX_IDLE {
            Flow::default()
        } else {
            relief(px, h.aux_relief_pressure_pa, c.aux_relief_g)
        };
        let pump_torque = if flowing { c.aux_pump_m3_per_rad * px } else { 0.0 };
        let motor_current = c.armature_current_a(u, w);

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
        // The same expressions as StartEval::for_step, written out here so that the
        // fixed step's code is as it was (the rod mass and impulse formed amid the
        // evaluation, not after it: 2.7 % slower on the plant's turn, lowest of 30).
        let h_s = rod.h_s;
        let friction_force = f_seal + scrub_each * n_sum;
        let mut rod_mass = rod.mass_base + (h_s * dsg) * friction_force;
        // Beyond a stop (one test for both; the penetration is then non-zero).
        let beyond_stop = libm::fabs(s) > half;
        let rod_impulse = if beyond_stop {
            let pen = if s > half { s - half } else { s + half };
            let (k_stop, d_stop) = (h.end_stop_stiffness_n_per_m, h.end_stop_damping_n_s_per_m);
            force -= k_stop * pen + d_stop * v;
            rod_mass += h_s * d_stop + h_s * h_s * k_stop;
            h_s * (force - k_stop * h_s * v)
        } else {
            h_s * force
        };

        let e = Eval {
            q_pump,
            q_rel,
            q_pa,
            q_pb,
            q_at,
            q_bt,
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
            ..Eval::default()
        };
        StartEval {
            e,
            dsg,
            friction_force,
            beyond_stop,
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
    pub(super) fn aux_idle(&self, u: &PlantInputs) -> bool {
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
    pub(super) fn main_closed(&self) -> bool {
        self.areas.main_closed & (self.state.pump_pressure_pa.to_bits() >> 63 == 0)
    }

    /// One step of the stiff core, the lags, the motor and the vehicle (caches
    /// already refreshed); `AUX_IDLE` only when [`Self::aux_idle`].
    #[inline(always)]
    pub(super) fn integrate_fast<const AUX_IDLE: bool, const MAIN_CLOSED: bool>(
        &mut self,
        h: f64,
        u: &PlantInputs,
    ) {
        let start = self.evaluate_fast::<AUX_IDLE, MAIN_CLOSED>(
            &self.state,
            u,
            self.pose,
            self.road_load,
            &self.areas,
            &self.step_consts.rod,
        );
        self.integrate_fast_from::<AUX_IDLE, MAIN_CLOSED>(h, u, &start);
    }

    /// [`Self::integrate_fast`] from the evaluation at the current state, `start`
    /// ([`Self::evaluate_fast`] with the current caches and step constants).
    #[inline(always)]
    pub(super) fn integrate_fast_from<const AUX_IDLE: bool, const MAIN_CLOSED: bool>(
        &mut self,
        h: f64,
        u: &PlantInputs,
        start: &StartEval,
    ) {
        self.debug_assert_lags_ready();
        let rod = self.step_consts.rod;
        let e = &start.e;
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
            let ho = &self.step_consts.main_closed;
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
            let (q_p, tank0) = (
                e.q_pump.q - e.q_rel.q - e.q_pa.q - e.q_pb.q,
                e.q_rel.q + e.q_at.q + e.q_bt.q,
            );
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

        // Pump nodes: Δp_P = e_P + a_PA Δp_A + a_PB Δp_B (and likewise X).
        let mc = &self.step_consts.main_closed;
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
        let ai = self.step_consts.aux_idle;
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
            let ho = &self.step_consts.main_closed;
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
            let (unloading, leak) = (0.0, 0.0);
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
        let sc = &self.step_consts;
        if resting != 0 {
            sc.main_lag
                .step(&mut ns.main_spool, &mut ns.main_spool_rate_per_s, um);
            sc.aux_lag
                .step(&mut ns.aux_spool, &mut ns.aux_spool_rate_per_s, ua);
        }
        // Snap onto the target once within 1e-9 (areas are cached while it rests).
        // At rest on the target the update would give `us` again: skipped.
        let decay = sc.shutoff_decay;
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

        // Auxiliary motor: J ω̇ = k·i − T_pump − T_drag, implicit in the back-EMF.
        // AUX_IDLE: ω = 0, V = 0, no pump torque: the update gives 0.
        ns.aux_motor_speed_rad_per_s = if AUX_IDLE {
            0.0
        } else {
            self.c.motor_speed_after(
                h,
                ns.aux_motor_speed_rad_per_s,
                u,
                e.pump_torque,
                self.step_consts.motor_inv_den,
            )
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
                self.c.armature_current_a(u, ns.aux_motor_speed_rad_per_s)
            },
        };

        self.pose = new_pose;
        self.time_s += h;
    }
}
