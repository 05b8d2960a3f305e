//! Plant tests, each against an analytic or conserved quantity (issue 4, "Done when").

use super::*;
use crate::params::{CylinderKind, HydraulicsParams, LinkageKind, SensorParams, BAR, L_PER_MIN};
use std::vec::Vec;

pub(super) const DT: f64 = 1e-4;
pub(super) const RATED: f64 = 1.25;

/// The engine at its rated 2000 rpm, coils SA and SB at these currents, A.
pub(super) fn inputs(sa: f64, sb: f64) -> PlantInputs {
    PlantInputs {
        sa_current_a: sa,
        sb_current_a: sb,
        engine_speed_rpm: 2000.0,
        ..PlantInputs::default()
    }
}

/// Step `plant` for `secs` with inputs from `u(t)`, calling `f` after each step.
fn run(plant: &mut Plant, dt: f64, secs: f64, u: impl Fn(f64) -> PlantInputs, mut f: impl FnMut(&Plant)) {
    let n = (secs / dt).round() as usize;
    for _ in 0..n {
        let inp = u(plant.time_s());
        plant.step(dt, &inp);
        f(plant);
    }
}

/// A circuit with every leakage and every load removed, so analytic results hold exactly.
fn ideal_params() -> PlantParams {
    let mut p = PlantParams::default();
    let h = &mut p.hydraulics;
    h.pump_leakage_m3_per_s_per_pa = 0.0;
    h.aux_pump_leakage_m3_per_s_per_pa = 0.0;
    h.main_valve.leakage_m3_per_s_per_pa = 0.0;
    h.aux_valve.leakage_m3_per_s_per_pa = 0.0;
    h.shutoff_leakage_area_m2 = 0.0;
    h.cylinder_leakage_m3_per_s_per_pa = 0.0;
    h.seal_coulomb_friction_n = 0.0;
    p.linkage.axle_load_n = 0.0;
    p
}

#[test]
fn closed_volume_pressure_build_up_is_beta_q_t_over_v() {
    // Valve centred and leak-free: the pump line is a closed volume fed at Q.
    let mut p = ideal_params();
    p.hydraulics.relief_pressure_pa = 400.0 * BAR;
    let plant_params = p.clone();
    let mut plant = Plant::new(p).unwrap();
    let h = &plant_params.hydraulics;
    let q = h.pump_flow_m3_per_s * 2000.0 / h.pump_rated_speed_rpm;
    let mut worst = 0.0f64;
    run(
        &mut plant,
        DT,
        0.02,
        |_| inputs(0.0, 0.0),
        |pl| {
            let expect = h.bulk_modulus_pa * q * pl.time_s() / h.pump_line_volume_m3;
            let got = pl.state().pump_pressure_pa;
            worst = worst.max((got - expect).abs() / expect);
        },
    );
    assert!(worst < 1e-9, "relative error {worst}");
    // 20 ms at 10 L/min into 0.1 L: 333 bar.
    let p_end = plant.state().pump_pressure_pa;
    assert!(p_end > 330.0 * BAR);
    // Everything pumped is stored by compression, V·Δp/β.
    let v = plant.volumes();
    let stored = h.pump_line_volume_m3 * p_end / h.bulk_modulus_pa;
    assert!((v.compressed_m3 - stored).abs() < 1e-12 * stored);
    assert!((v.main_pumped_m3 - stored).abs() < 1e-12 * stored);
}

#[test]
fn constant_flow_extension_is_q_over_a_with_outflow_ratio() {
    let mut p = ideal_params();
    p.hydraulics.cylinder_kind = CylinderKind::SingleRod;
    let h = p.hydraulics.clone();
    let q = h.flow_control_m3_per_s.unwrap();
    let mut plant = Plant::new(p).unwrap();
    run(&mut plant, DT, 0.5, |_| inputs(RATED, 0.0), |_| {});
    let o = plant.outputs();
    let v_expect = q / h.area_a_m2();
    let v = o.cylinder_velocity_m_per_s;
    assert!((v - v_expect).abs() / v_expect < 1e-6, "v {v} vs {v_expect}");
    // Outflow from B to tank over inflow to A = A_B/A_A.
    let ratio = -o.flow_into_b_m3_per_s / o.flow_into_a_m3_per_s;
    let expect = h.area_b_m2() / h.area_a_m2();
    assert!((ratio - expect).abs() < 1e-6, "{ratio} vs {expect}");
    assert!((o.flow_into_a_m3_per_s - q).abs() < 1e-6 * q);
}

#[test]
fn ring_down_frequency_matches_hydraulic_spring() {
    // Closed valve, no friction, no leakage: the loaded piston on the two oil columns
    // rings at ω = √(β·A²·(1/V1 + 1/V2)/m).
    let mut p = ideal_params();
    p.hydraulics.seal_viscous_friction_n_s_per_m = 0.0;
    let h = p.hydraulics.clone();
    let m = h.piston_mass_kg + p.linkage.steered_mass_kg;
    let mut plant = Plant::new(p).unwrap();
    let mut st = *plant.state();
    st.chamber_a_pa = 50.0 * BAR;
    st.chamber_b_pa = 50.0 * BAR;
    st.rod_velocity_m_per_s = 0.01;
    plant.set_state(st);
    let a = h.area_a_m2();
    let v1 = h.cylinder_dead_volume_m3 + a * h.cylinder_half_stroke_m;
    let w = libm::sqrt(h.bulk_modulus_pa * a * a * (2.0 / v1) / m);
    let mut crossings = Vec::new();
    let mut last = plant.state().rod_velocity_m_per_s;
    run(
        &mut plant,
        1e-5,
        0.1,
        |_| PlantInputs::default(),
        |pl| {
            let v = pl.state().rod_velocity_m_per_s;
            if last > 0.0 && v <= 0.0 {
                // Linear interpolation of the downward zero crossing.
                crossings.push(pl.time_s() - 1e-5 * v / (v - last));
            }
            last = v;
        },
    );
    assert!(crossings.len() >= 5);
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let w_sim = 2.0 * core::f64::consts::PI / period;
    assert!((w_sim - w).abs() / w < 2e-3, "ω sim {w_sim} vs {w}");
}

#[test]
fn relief_pressure_and_full_bypass_at_end_stop() {
    let p = ideal_params();
    let h = p.hydraulics.clone();
    let mut plant = Plant::new(p).unwrap();
    run(&mut plant, DT, 1.6, |_| inputs(RATED, 0.0), |_| {});
    let o = plant.outputs();
    assert!(o.cylinder_position_m > h.cylinder_half_stroke_m, "at the stop");
    let q_pump = h.pump_flow_m3_per_s * 2000.0 / h.pump_rated_speed_rpm;
    let g = h.relief_rated_flow_m3_per_s / h.relief_override_pa;
    let p_expect = h.relief_pressure_pa + q_pump / g;
    assert!((o.pump_pressure_pa - p_expect).abs() < 1e-6 * p_expect);
    // All the pump flow goes over the relief valve; the chamber is at pump pressure.
    assert!((o.relief_flow_m3_per_s - q_pump).abs() < 1e-6 * q_pump);
    // ... so all the pump's power is heat in the relief valve.
    assert!((o.relief_power_w - o.pump_power_w).abs() < 1e-6 * o.pump_power_w);
    assert!((o.pump_power_w - p_expect * q_pump).abs() < 1e-5 * o.pump_power_w);
    assert!((o.chamber_a_pa - p_expect).abs() < 1e-3 * p_expect);
    assert!(o.cylinder_velocity_m_per_s.abs() < 1e-9);
}

/// Time from the left stop to the right stop: (time between ±0.12 m, whole stroke).
fn lock_to_lock(p: PlantParams) -> (f64, f64) {
    let half = p.hydraulics.cylinder_half_stroke_m;
    let mut plant = Plant::new(p).unwrap();
    run(&mut plant, DT, 1.5, |_| inputs(RATED, 0.0), |_| {});
    let t0 = plant.time_s();
    let (mut t_in, mut t_out, mut t_end) = (None, None, None);
    run(
        &mut plant,
        DT,
        3.0,
        |_| inputs(0.0, RATED),
        |pl| {
            let s = pl.state().rod_position_m;
            let t = pl.time_s();
            if t_in.is_none() && s < 0.12 {
                t_in = Some(t);
            }
            if t_out.is_none() && s < -0.12 {
                t_out = Some(t);
            }
            if t_end.is_none() && s < -half {
                t_end = Some(t - t0);
            }
        },
    );
    (t_out.unwrap() - t_in.unwrap(), t_end.unwrap())
}

#[test]
fn lock_to_lock_time_is_swept_volume_over_net_flow() {
    let h = HydraulicsParams::default();
    let q = h.flow_control_m3_per_s.unwrap();
    let a = h.area_b_m2();
    let expect_mid = a * 0.24 / q;
    let expect = a * 2.0 * h.cylinder_half_stroke_m / q;
    // Leak-free: the net flow is the flow control setting.
    let (mid, lock) = lock_to_lock(ideal_params());
    assert!(
        (mid - expect_mid).abs() / expect_mid < 1e-3,
        "{mid} vs {expect_mid}"
    );
    // Whole stroke, plus the ≈ 20 ms the valve takes to open.
    assert!(lock > expect && lock < expect + 0.03, "{lock} vs {expect}");
    // Default plant: valve-edge and cross-piston leakage (≈ 5e-7 m³/s, 0.4 % of the
    // flow) slow it slightly.
    let (mid, _) = lock_to_lock(PlantParams::default());
    assert!(
        mid > expect_mid && mid < 1.01 * expect_mid,
        "{mid} vs {expect_mid}"
    );
}

/// Oil crossing the boundary of the pressurised circuit (nodes P, X, A, B) at a
/// state, m³/s: (in, out). In: main pump (displacement · speed − leakage) and aux
/// pump (through its check valve). Out: both relief valves, and the return edges
/// A→T, B→T (main) and A→T', B→T' (aux, to the secondary reservoir), each the
/// square-root orifice of its open area plus the laminar clearance leakage.
/// Written from the component laws and the states alone, not from the step.
fn boundary_flows(p: &PlantParams, st: &PlantState, u: &PlantInputs) -> (f64, f64) {
    let h = &p.hydraulics;
    let k = h.discharge_coefficient * libm::sqrt(2.0 / h.oil_density_kg_per_m3);
    let pt = h.orifice_transition_pressure_pa;
    let turb = |area: f64, dp: f64| orifice(k, area, dp, pt, libm::sqrt(pt)).q;
    let (mv, av) = (&h.main_valve, &h.aux_valve);
    // V1 on the A line, V2 on the B line.
    let opening = |c: f64| h.shutoff_leakage_area_m2 + (1.0 - c.clamp(0.0, 1.0)) * h.shutoff_open_area_m2;
    let (shutoff_a, shutoff_b) = (opening(st.v1_closure), opening(st.v2_closure));
    // Clearance leakage passes the shut-off valve in proportion to its opening.
    let full = h.shutoff_leakage_area_m2 + h.shutoff_open_area_m2;
    let (lm_a, lm_b) = (
        mv.leakage_m3_per_s_per_pa * shutoff_a / full,
        mv.leakage_m3_per_s_per_pa * shutoff_b / full,
    );
    let lx = av.leakage_m3_per_s_per_pa;
    let (pp, px, pa, pb) = (
        st.pump_pressure_pa,
        st.aux_pressure_pa,
        st.chamber_a_pa,
        st.chamber_b_pa,
    );
    // A→T opens with P→B (spool towards SB), B→T with P→A.
    let a_at = series_area(
        edge_area(-st.main_spool, mv.overlap_fraction, mv.max_area_m2),
        shutoff_a,
    );
    let a_bt = series_area(
        edge_area(st.main_spool, mv.overlap_fraction, mv.max_area_m2),
        shutoff_b,
    );
    let x_at = edge_area(-st.aux_spool, av.overlap_fraction, av.max_area_m2);
    let x_bt = edge_area(st.aux_spool, av.overlap_fraction, av.max_area_m2);
    let pump = h.pump_flow_m3_per_s * u.engine_speed_rpm / h.pump_rated_speed_rpm
        - h.pump_leakage_m3_per_s_per_pa * pp;
    let aux_raw = h.aux_pump_displacement_m3_per_rev / (2.0 * core::f64::consts::PI)
        * st.aux_motor_speed_rad_per_s
        - h.aux_pump_leakage_m3_per_s_per_pa * px;
    let aux = if aux_raw > 0.0 && st.secondary_reservoir_m3 > 0.0 {
        aux_raw
    } else {
        0.0
    };
    let relief_q = |p: f64, crack: f64, rated: f64, over: f64| rated / over * (p - crack).max(0.0);
    let out = relief_q(
        pp,
        h.relief_pressure_pa,
        h.relief_rated_flow_m3_per_s,
        h.relief_override_pa,
    ) + relief_q(
        px,
        h.aux_relief_pressure_pa,
        h.aux_relief_rated_flow_m3_per_s,
        h.aux_relief_override_pa,
    ) + turb(a_at, pa)
        + turb(a_bt, pb)
        + (lm_a * pa + lm_b * pb)
        + turb(x_at, pa)
        + turb(x_bt, pb)
        + lx * (pa + pb);
    (pump + aux, out)
}

/// The node volumes, m³, and the oil each stores by compression per unit of its
/// volume, w = ∫₀ᵖ dp/β (`stored_per_volume`, dimensionless), at a state (P, X,
/// A, B).
fn node_volumes_and_storage(p: &PlantParams, st: &PlantState) -> ([f64; 4], [f64; 4]) {
    let h = &p.hydraulics;
    let s = st.rod_position_m;
    let vol = [
        h.pump_line_volume_m3,
        h.aux_line_volume_m3,
        h.cylinder_dead_volume_m3 + h.area_a_m2() * (h.cylinder_half_stroke_m + s),
        h.cylinder_dead_volume_m3 + h.area_b_m2() * (h.cylinder_half_stroke_m - s),
    ];
    let w = [
        st.pump_pressure_pa,
        st.aux_pressure_pa,
        st.chamber_a_pa,
        st.chamber_b_pa,
    ]
    .map(|x| crate::components::stored_per_volume(h.bulk_modulus_pa, x));
    (vol, w)
}

/// The oil balance of one run with step `dt`, m³: (pumped, residual every 10 ms,
/// plant), residual = pumped − returned − Σ ∫V dw − (A_A − A_B)·Δs. The boundary flows are
/// evaluated from each state by the component laws and integrated by the
/// trapezoidal rule; the stored oil is Σ ∫V dw over the four nodes (mass
/// conservation, dρ/ρ = dp/β = dw, also below vacuum where w stands for the
/// vapour cavity) plus the net volume the rod swept. Neither side uses the
/// step's linearised flows or its ledger.
///
/// Single rod (so the piston displaces net volume): main turn to the left stop
/// (relief), back right, hold (all the pump flow over the relief), then the
/// auxiliary circuit with the engine off.
fn oil_balance_run(dt: f64) -> (f64, Vec<f64>, Plant) {
    let mut p = PlantParams::default();
    p.hydraulics.cylinder_kind = CylinderKind::SingleRod;
    let params = p.clone();
    let mut plant = Plant::new(p).unwrap();
    let u = |t: f64| {
        if t < 1.5 {
            inputs(RATED, 0.0)
        } else if t < 2.5 {
            inputs(0.0, RATED)
        } else if t < 3.0 {
            inputs(0.0, 0.0)
        } else {
            PlantInputs {
                aux_left_current_a: RATED,
                v1_current_a: RATED,
                v2_current_a: RATED,
                aux_motor_voltage_v: 24.0,
                ..PlantInputs::default()
            }
        }
    };
    let (mut pumped, mut returned, mut stored) = (0.0, 0.0, 0.0);
    let mut reached_stop = false;
    let s0 = plant.state().rod_position_m;
    let h = params.hydraulics.clone();
    let net_area = h.area_a_m2() - h.area_b_m2();
    let every = (0.01 / dt).round() as usize;
    let mut residuals = Vec::new();
    for i in 1..=(6.0 / dt).round() as usize {
        let inp = u(plant.time_s());
        let before = *plant.state();
        plant.step(dt, &inp);
        let after = *plant.state();
        let (in0, out0) = boundary_flows(&params, &before, &inp);
        let (in1, out1) = boundary_flows(&params, &after, &inp);
        pumped += 0.5 * dt * (in0 + in1);
        returned += 0.5 * dt * (out0 + out1);
        let (v0, w0) = node_volumes_and_storage(&params, &before);
        let (v1, w1) = node_volumes_and_storage(&params, &after);
        for n in 0..4 {
            stored += 0.5 * (v0[n] + v1[n]) * (w1[n] - w0[n]);
        }
        reached_stop |= after.rod_position_m > h.cylinder_half_stroke_m;
        if i % every == 0 {
            let displaced = net_area * (after.rod_position_m - s0);
            residuals.push(pumped - returned - stored - displaced);
        }
    }
    assert!(reached_stop, "the run reaches the end stop (relief)");
    assert!(plant.volumes().aux_pumped_m3 > 1e-5 && plant.volumes().displaced_m3.abs() > 1e-6);
    (pumped, residuals, plant)
}

#[test]
fn oil_pumped_less_oil_returned_is_the_oil_the_pressures_and_the_stroke_hold() {
    // The step is first order in time (it holds the valve areas of the step's
    // start, and is backward Euler in the pressures), so against the
    // state-evaluated balance it leaks O(h) at each valve transient and reversal:
    // measured at the end −1.33e-4 of the pumped volume at 1e-4 s, −6.70e-5 at
    // 5e-5 s. A true leak or source does not shrink with the step: the
    // Richardson extrapolation 2·r(h/2) − r(h), every 10 ms, is the balance of
    // the converged model: measured at most 1.4e-6 of the pumped volume; bound
    // 1e-5.
    let (pumped, r1s, _) = oil_balance_run(DT);
    let (pumped2, r2s, plant) = oil_balance_run(0.5 * DT);
    assert_eq!(r1s.len(), r2s.len());
    let (r1, r2) = (*r1s.last().unwrap(), *r2s.last().unwrap());
    let extrapolated = r1s
        .iter()
        .zip(&r2s)
        .map(|(a, b)| 2.0 * b - a)
        .fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
    eprintln!(
        "oil balance residual: {:.3e} of {pumped:.4e} m³ pumped at {DT:e} s, {:.3e} at {:e} s, extrapolated at most {:.2e}",
        r1 / pumped,
        r2 / pumped2,
        0.5 * DT,
        extrapolated / pumped
    );
    assert!(r1.abs() < 3e-4 * pumped, "residual {r1:e} of {pumped:e} pumped");
    assert!(
        (0.4..0.6).contains(&(r2 / r1)),
        "first order: {r2:e} at h/2 vs {r1:e} at h"
    );
    assert!(
        extrapolated.abs() < 1e-5 * pumped,
        "extrapolated residual {extrapolated:e} of {pumped:e} pumped"
    );

    // The step's own ledger of its linearised flows closes to round-off: its
    // bookkeeping only (zero by construction, it proves the sums consistent).
    let v = plant.volumes();
    let pumped_ledger = v.main_pumped_m3 + v.aux_pumped_m3;
    assert!(
        v.residual_m3().abs() < 1e-13 * pumped_ledger,
        "ledger residual {:e}",
        v.residual_m3()
    );
    // Secondary reservoir lost what the aux pump delivered minus returns.
    let st = plant.state();
    let drop = plant.params().hydraulics.secondary_reservoir_volume_m3 - st.secondary_reservoir_m3;
    assert!((drop - (v.aux_pumped_m3 - v.reservoir_return_m3)).abs() < 1e-15);
}

fn turn_trace(dt: f64) -> Vec<f64> {
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let every = (0.01 / dt).round() as usize;
    let mut out = Vec::new();
    let mut i = 0usize;
    run(
        &mut plant,
        dt,
        3.0,
        |t| {
            if t < 0.8 {
                inputs(RATED, 0.0)
            } else if t < 1.5 {
                inputs(0.0, 0.0)
            } else {
                inputs(0.0, RATED)
            }
        },
        |pl| {
            i += 1;
            if i.is_multiple_of(every) {
                out.push(pl.outputs().wheel_angle_mean_rad);
            }
        },
    );
    out
}

#[test]
fn halving_the_step_changes_wheel_angle_trace_below_0_1_percent() {
    let a = turn_trace(1e-4);
    let b = turn_trace(5e-5);
    assert_eq!(a.len(), b.len());
    let peak = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let worst = a.iter().zip(&b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    eprintln!(
        "halving the step: max change {:.4} % of peak",
        100.0 * worst / peak
    );
    assert!(worst / peak < 1e-3, "max change {:.3e} of peak", worst / peak);
}

#[test]
fn default_vehicle_does_sixty_degrees_in_one_second() {
    // DESIGN.md §4 / paper NUMERICAL ANALYSES: 60° in 1 s with the valve fully open.
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let mut t60 = None;
    run(
        &mut plant,
        DT,
        1.2,
        |_| inputs(RATED, 0.0),
        |pl| {
            if t60.is_none() && pl.outputs().wheel_angle_mean_rad >= 60f64.to_radians() {
                t60 = Some(pl.time_s());
            }
        },
    );
    let t = t60.unwrap();
    assert!((t - 1.0).abs() < 0.01, "60° at {t} s");
    // ... and P1 sees the ring at that moment (left limit sensor).
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    run(&mut plant, DT, t, |_| inputs(RATED, 0.0), |_| {});
    assert!(plant.outputs().target_in_front[0]);
}

#[test]
fn sensors_see_the_ring_at_centre_and_limits_only() {
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    assert_eq!(plant.outputs().target_in_front, [false, false, true]);
    let mut seen = [false; 3];
    let mut p3_left_centre_at = None;
    run(
        &mut plant,
        DT,
        0.5,
        |_| inputs(RATED, 0.0),
        |pl| {
            let o = pl.outputs();
            for (s, now) in seen.iter_mut().zip(o.target_in_front) {
                *s |= now;
            }
            if p3_left_centre_at.is_none() && !o.target_in_front[2] {
                p3_left_centre_at = Some(o.ring_position_m);
            }
        },
    );
    assert_eq!(seen, [false, false, true]);
    let sp = SensorParams::default();
    let edge = 0.5 * (sp.ring_width_m + sp.beam_width_m);
    let s = p3_left_centre_at.unwrap();
    assert!(s > edge && s < edge + 2e-4, "P3 released at {s}");
}

#[test]
fn auxiliary_circuit_steers_with_main_pump_stopped() {
    let p = PlantParams::default();
    let h = p.hydraulics.clone();
    let mut plant = Plant::new(p).unwrap();
    let aux_left = PlantInputs {
        aux_left_current_a: RATED,
        v1_current_a: RATED,
        v2_current_a: RATED,
        aux_motor_voltage_v: 24.0,
        engine_speed_rpm: 0.0,
        ..PlantInputs::default()
    };
    run(&mut plant, DT, 1.0, |_| aux_left, |_| {});
    let o = plant.outputs();
    assert!(o.cylinder_position_m > 0.03, "moved {}", o.cylinder_position_m);
    assert_eq!(o.pump_flow_m3_per_s.max(0.0), 0.0);
    // Steady speed = aux pump delivery / A (motor slows a little under load).
    let v = o.cylinder_velocity_m_per_s;
    let q = o.aux_pump_flow_m3_per_s;
    assert!(
        (v - q / h.area_a_m2()).abs() / v < 0.01,
        "v {v} q/A {}",
        q / h.area_a_m2()
    );
    // The motor is up to speed well inside 0.1 s (DESIGN.md §6) and draws current:
    // at the speed where its torque k·(V − k·ω)/R carries the pump's D·p_X and the
    // drag, ω = (V − R·(D·p_X + T_drag)/k)/k.
    let mut pl2 = Plant::new(PlantParams::default()).unwrap();
    run(&mut pl2, DT, 0.1, |_| aux_left, |_| {});
    let o = pl2.outputs();
    let k = h.aux_motor_emf_constant_v_s();
    let load_nm = h.aux_pump_displacement_m3_per_rev / (2.0 * PI) * pl2.state().aux_pressure_pa
        + h.aux_motor_friction_torque_n_m;
    let loaded = (24.0 - h.aux_motor_resistance_ohm * load_nm / k) / k;
    assert!(
        (o.aux_motor_speed_rad_per_s - loaded).abs() < 0.02 * loaded,
        "{} rad/s against {loaded}",
        o.aux_motor_speed_rad_per_s
    );
    assert!(o.aux_motor_current_a > 1.0);
}

#[test]
fn shutoff_valves_isolate_the_main_circuit() {
    // Failure case: the main spool is stuck towards B (A→T open) and the engine is off.
    // Without the shut-off valves the auxiliary oil for chamber A escapes to the main
    // tank through A→T; with them closed, the auxiliary circuit steers.
    let aux_left = |shut: f64| PlantInputs {
        sb_current_a: RATED,
        aux_left_current_a: RATED,
        v1_current_a: shut,
        v2_current_a: shut,
        aux_motor_voltage_v: 24.0,
        engine_speed_rpm: 0.0,
        ..PlantInputs::default()
    };
    let travel = |shut: f64| {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        run(&mut plant, DT, 1.0, |_| aux_left(shut), |_| {});
        (plant.state().rod_position_m, plant.outputs().tank_return_m3_per_s)
    };
    let (s_open, tank_open) = travel(0.0);
    let (s_closed, tank_closed) = travel(RATED);
    assert!(s_closed > 0.03, "isolated aux steers: {s_closed}");
    assert!(s_open < 0.2 * s_closed, "leaky main lines: {s_open}");
    // Flow lost to the main tank once the shut-off valves have closed.
    assert!(tank_closed < 1e-3 * tank_open, "{tank_closed} vs {tank_open}");

    // And with the shut-off valves closed the main valve cannot move the cylinder.
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let closed = PlantInputs {
        v1_current_a: RATED,
        v2_current_a: RATED,
        ..inputs(0.0, 0.0)
    };
    run(&mut plant, DT, 0.2, |_| closed, |_| {});
    let main_only = PlantInputs {
        sa_current_a: RATED,
        ..closed
    };
    run(&mut plant, DT, 0.5, |_| main_only, |_| {});
    assert!(
        plant.state().rod_position_m.abs() < 1e-4,
        "{}",
        plant.state().rod_position_m
    );
    assert!(plant.outputs().pump_pressure_pa > plant.params().hydraulics.relief_pressure_pa);
}

#[test]
fn check_valve_keeps_aux_line_charged_when_motor_stops() {
    // Leaky pump but leak-free aux valve: once the motor stops, the inlet check valve
    // stops the line draining back through the pump; only the relief valve lets the
    // pressure down to its cracking pressure, where it stays.
    let mut p = PlantParams::default();
    p.hydraulics.aux_valve.leakage_m3_per_s_per_pa = 0.0;
    assert!(p.hydraulics.aux_pump_leakage_m3_per_s_per_pa > 0.0);
    let mut plant = Plant::new(p).unwrap();
    let on = PlantInputs {
        v1_current_a: RATED,
        v2_current_a: RATED,
        aux_motor_voltage_v: 24.0,
        ..PlantInputs::default()
    };
    run(&mut plant, DT, 0.3, |_| on, |_| {});
    let crack = plant.params().hydraulics.aux_relief_pressure_pa;
    assert!(plant.state().aux_pressure_pa > crack);
    run(&mut plant, DT, 1.0, |_| PlantInputs::default(), |_| {});
    let st = plant.state();
    assert!(
        (st.aux_pressure_pa - crack).abs() < 1e-3 * crack,
        "{}",
        st.aux_pressure_pa
    );
    assert!(st.aux_motor_speed_rad_per_s.abs() < 1.0);
    assert_eq!(plant.outputs().aux_pump_flow_m3_per_s, 0.0);
}

#[test]
fn scrub_torque_decays_with_speed_and_aligning_torque_centres() {
    let plant = Plant::new(PlantParams::default()).unwrap();
    let t0 = plant.scrub_torque_nm(0.0);
    assert_eq!(t0, PlantParams::default().linkage.standstill_kingpin_torque_nm());
    let t_half = plant.scrub_torque_nm(0.5);
    let f = PlantParams::default().linkage.scrub_residual_fraction;
    assert!((t_half / t0 - (f + (1.0 - f) / core::f64::consts::E)).abs() < 1e-12);
    assert!((plant.scrub_torque_nm(50.0) / t0 - f).abs() < 1e-12);
    // At speed, a steered wheel with no pressure is pushed back towards centre.
    let mut st = *plant.state();
    st.rod_position_m = 0.05;
    let u = PlantInputs {
        vehicle_speed_m_per_s: 5.0,
        ..PlantInputs::default()
    };
    let d = plant.derivatives(&st, &u);
    assert!(d[5] < 0.0);
    let d0 = plant.derivatives(&st, &PlantInputs::default());
    assert_eq!(d0[5], 0.0);
}

/// Quasi-steady creep velocity of the held rod at `s`, m/s, from the leakage
/// network alone (not from the step): with every valve edge closed each chamber
/// leaks g_M to the main valve's P and T ports and g_X to the aux valve's (whose
/// P node floats at the chambers' mean pressure), and c_AB across the piston. For
/// the double-rod cylinder the difference of the two chamber balances gives
/// A·v = −(g_M + g_X + c_AB)·Δp, and the rod's force balance (mass negligible at
/// this creep) A·Δp + F(s, v) = 0, with F the seal, scrub and aligning forces the
/// plant's `derivatives` gives at zero pressure.
fn leak_creep_velocity(plant: &Plant, s: f64, u: &PlantInputs) -> f64 {
    let h = &plant.params().hydraulics;
    assert_eq!(h.cylinder_kind, CylinderKind::DoubleRod);
    let g = h.main_valve.leakage_m3_per_s_per_pa
        + h.aux_valve.leakage_m3_per_s_per_pa
        + h.cylinder_leakage_m3_per_s_per_pa;
    let a = h.area_a_m2();
    let mass = h.piston_mass_kg + plant.params().linkage.steered_mass_kg;
    let mut st = PlantState::initial(plant.params());
    st.rod_position_m = s;
    let mut residual = |v: f64| {
        st.rod_velocity_m_per_s = v;
        let f_ext = mass * plant.derivatives(&st, u)[5];
        -v * a * a / g + f_ext
    };
    // residual falls with v; bisect on [−1 cm/s, +1 cm/s].
    let (mut lo, mut hi) = (-1e-2, 1e-2);
    assert!(residual(lo) > 0.0 && residual(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn held_angle_drifts_back_at_the_rate_the_leakage_conductances_predict() {
    // Closed-centre valve, vehicle at 4 m/s: cross-piston and spool leakage let the
    // aligning torque slowly straighten the wheels (what the driver would feel as
    // drift). The hold starts hydraulically settled: chamber pressures split by
    // the force balance and their mean at the leakage network's steady value (else
    // its ≈ 2 s relaxation pumps oil between the unequal chambers and adds to the
    // creep), so the drift is the leakage alone.
    let params = PlantParams::default();
    let h = params.hydraulics.clone();
    let mut plant = Plant::new(params).unwrap();
    let hold = PlantInputs {
        vehicle_speed_m_per_s: 4.0,
        ..inputs(0.0, 0.0)
    };
    let s0 = 0.07;
    let v0 = leak_creep_velocity(&plant, s0, &hold);
    let (lm, lx) = (
        h.main_valve.leakage_m3_per_s_per_pa,
        h.aux_valve.leakage_m3_per_s_per_pa,
    );
    let g = lm + lx + h.cylinder_leakage_m3_per_s_per_pa;
    let dp = -v0 * h.area_a_m2() / g;
    // Steady network: p_X = p_mean; chambers' sum g_M (p_P − p_m) = (g_M + g_X) p_m;
    // pump node q − g_pump p_P − G_r (p_P − p_crack) − 2 g_M (p_P − p_m) = 0.
    let q0 = h.pump_flow_m3_per_s * hold.engine_speed_rpm / h.pump_rated_speed_rpm;
    let g_r = h.relief_rated_flow_m3_per_s / h.relief_override_pa;
    let mean_per_pp = lm / (2.0 * lm + lx);
    let pp = (q0 + g_r * h.relief_pressure_pa)
        / (h.pump_leakage_m3_per_s_per_pa + g_r + 2.0 * lm * (1.0 - mean_per_pp));
    let pm = mean_per_pp * pp;
    let mut st = PlantState::initial(plant.params());
    st.rod_position_m = s0;
    st.rod_velocity_m_per_s = v0;
    st.pump_pressure_pa = pp;
    st.aux_pressure_pa = pm;
    st.chamber_a_pa = pm + 0.5 * dp;
    st.chamber_b_pa = pm - 0.5 * dp;
    plant.set_state(st);
    let secs = 2.0;
    run(&mut plant, DT, secs, |_| hold, |_| {});

    // Predicted: ds/dt = v(s) integrated by RK4 (v changes by < 1 % over the drift).
    let (mut s, n) = (s0, 20);
    let dt = secs / n as f64;
    for _ in 0..n {
        let k1 = leak_creep_velocity(&plant, s, &hold);
        let k2 = leak_creep_velocity(&plant, s + 0.5 * dt * k1, &hold);
        let k3 = leak_creep_velocity(&plant, s + 0.5 * dt * k2, &hold);
        let k4 = leak_creep_velocity(&plant, s + dt * k3, &hold);
        s += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    let angle = |s: f64| plant.linkage().pose(s).mean_angle_rad();
    let predicted = angle(s0) - angle(s);
    let simulated = angle(s0) - plant.outputs().wheel_angle_mean_rad;
    eprintln!(
        "held-angle drift in {secs} s at {:.2}°: simulated {:.5}°, predicted {:.5}° ({:+.3} %); Δp {:.2} bar, p_mean {:.2} bar",
        angle(s0).to_degrees(),
        simulated.to_degrees(),
        predicted.to_degrees(),
        100.0 * (simulated - predicted) / predicted,
        dp / BAR,
        pm / BAR
    );
    assert!(
        predicted > 0.05f64.to_radians(),
        "a drift to measure: {predicted}"
    );
    assert!(
        (simulated - predicted).abs() < 0.01 * predicted,
        "drift simulated {simulated} rad vs predicted {predicted} rad"
    );
}

#[test]
fn runs_are_bit_for_bit_deterministic() {
    let trace = || {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        let mut h = 0u64;
        run(
            &mut plant,
            DT,
            1.0,
            |t| inputs(if t < 0.6 { RATED } else { 0.0 }, 0.0),
            |pl| {
                h = h.rotate_left(7) ^ pl.state().chamber_a_pa.to_bits();
            },
        );
        (h, plant.state().to_array().map(f64::to_bits))
    };
    assert_eq!(trace(), trace());
}

#[test]
fn vehicle_circles_at_wheelbase_over_tan_delta() {
    // Turn to a held angle, then drive: the path is a circle of radius L / tan δ.
    // Leak-free, so the held angle stays put (drift has its own test).
    let mut plant = Plant::new(ideal_params()).unwrap();
    run(&mut plant, DT, 0.4, |_| inputs(RATED, 0.0), |_| {});
    // Let the lightly damped ring-down after the valve closes die out.
    run(&mut plant, DT, 1.5, |_| inputs(0.0, 0.0), |_| {});
    let o = plant.outputs();
    let r = o.turning_radius_m;
    let l = plant.params().vehicle.wheelbase_m;
    assert!((r - l / libm::tan(o.wheel_angle_mean_rad)).abs() < 1e-12 * r);
    // Centre of curvature from the current pose.
    let (x0, y0, psi0) = (o.vehicle_x_m, o.vehicle_y_m, o.heading_rad);
    let (cx, cy) = (x0 - r * libm::sin(psi0), y0 + r * libm::cos(psi0));
    let drive = PlantInputs {
        vehicle_speed_m_per_s: 0.5,
        ..inputs(0.0, 0.0)
    };
    let mut worst = 0.0f64;
    let a_start = o.wheel_angle_mean_rad;
    run(
        &mut plant,
        DT,
        4.0,
        |_| drive,
        |pl| {
            let o = pl.outputs();
            let d = libm::hypot(o.vehicle_x_m - cx, o.vehicle_y_m - cy);
            worst = worst.max((d - r).abs());
        },
    );
    let drift = (plant.outputs().wheel_angle_mean_rad - a_start).abs() / a_start;
    assert!(drift < 1e-6, "angle drift {drift}");
    assert!(worst < 1e-6 * r, "radius error {worst} of {r}");
}

#[test]
fn trapezoid_linkage_plant_runs_with_short_stroke() {
    let mut p = PlantParams::default();
    p.linkage.kind = LinkageKind::Trapezoid;
    assert!(p.validate().is_err(), "the 0.14 m stroke would toggle the arms");
    p.hydraulics.cylinder_half_stroke_m = 0.05;
    p.sensors.p1_position_m = 0.048;
    p.sensors.p2_position_m = -0.048;
    let mut plant = Plant::new(p).unwrap();
    run(&mut plant, DT, 0.5, |_| inputs(RATED, 0.0), |_| {});
    let o = plant.outputs();
    assert!(o.wheel_angle_left_rad > o.wheel_angle_right_rad);
    assert!(o.wheel_angle_mean_rad > o.wheel_angle_right_rad);
    assert!(o.wheel_angle_mean_rad < o.wheel_angle_left_rad);
}

#[test]
fn flow_control_sets_the_rate_independent_of_engine_speed() {
    let speed_at = |rpm: f64| {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        let u = PlantInputs {
            engine_speed_rpm: rpm,
            ..inputs(RATED, 0.0)
        };
        run(&mut plant, DT, 0.3, |_| u, |_| {});
        plant.state().rod_velocity_m_per_s
    };
    let (a, b) = (speed_at(1800.0), speed_at(2500.0));
    assert!((a - b).abs() / b < 1e-3, "{a} vs {b}");
    // Below the setting the pump limits: at 1000 rpm ≈ 5 L/min.
    let slow = speed_at(1000.0);
    let h = HydraulicsParams::default();
    let q = h.pump_flow_m3_per_s * 1000.0 / h.pump_rated_speed_rpm;
    assert!(slow < 0.99 * q / h.area_a_m2());
    assert!(slow > 0.9 * q / h.area_a_m2());
    let _ = L_PER_MIN;
}

#[test]
fn cavitated_chamber_refills_without_absorbing_flow() {
    // Regression: with the pressure stepped as p + Δp and a pressure-dependent β, a
    // chamber sucked below vacuum on reversal from an end stop stayed at −1.3 bar and
    // swallowed the whole pump flow for ~0.7 s (the step went down with the stiff
    // capacitance and came back with the soft one). Pressures now follow the stored
    // volume, so the chamber refills with the volume it lost.
    let p = ideal_params();
    let h = p.hydraulics.clone();
    let q = h.flow_control_m3_per_s.unwrap();
    let mut plant = Plant::new(p).unwrap();
    run(&mut plant, DT, 1.5, |_| inputs(RATED, 0.0), |_| {});
    let mut lowest = 0.0f64;
    run(
        &mut plant,
        DT,
        0.3,
        |_| inputs(0.0, RATED),
        |pl| {
            let st = pl.state();
            lowest = lowest.min(st.chamber_a_pa.min(st.chamber_b_pa));
        },
    );
    let v = plant.state().rod_velocity_m_per_s;
    let expect = -q / h.area_b_m2();
    assert!((v - expect).abs() < 0.01 * expect.abs(), "v {v} vs {expect}");
    assert!(lowest > -1.0e5 - 1.0e3, "pressure {lowest} Pa below vacuum");
}

#[test]
fn invalid_parameters_are_rejected_by_new() {
    let mut p = PlantParams::default();
    p.sensors.p1_position_m = -0.1;
    assert_eq!(Plant::new(p).unwrap_err().field, "sensors.p1_position");
}

#[test]
fn advance_splits_a_tick_into_equal_steps() {
    let mut a = Plant::new(PlantParams::default()).unwrap();
    let mut b = Plant::new(PlantParams::default()).unwrap();
    let u = inputs(RATED, 0.0);
    for _ in 0..100 {
        assert_eq!(a.advance(1e-3, 1e-4, &u), 10);
        for _ in 0..10 {
            b.step(1e-4, &u);
        }
    }
    assert_eq!(a.state(), b.state());
    assert_eq!(a.advance(1e-3, 3e-4, &u), 4);
    assert_eq!(a.advance(0.0, 1e-4, &u), 0);
}

#[test]
fn random_input_sequences_stay_finite_and_conserve_oil() {
    // Seeded sweep over coil currents, engine on/off, aux motor, shut-off valves and
    // speed, changed every 50–300 ms, for each cylinder and linkage kind.
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for variant in 0..3 {
        let mut p = PlantParams::default();
        if variant == 1 {
            p.hydraulics.cylinder_kind = CylinderKind::SingleRod;
        }
        if variant == 2 {
            p.linkage.kind = LinkageKind::Trapezoid;
            p.hydraulics.cylinder_half_stroke_m = 0.05;
            p.sensors.p1_position_m = 0.048;
            p.sensors.p2_position_m = -0.048;
        }
        let half = p.hydraulics.cylinder_half_stroke_m;
        let mut plant = Plant::new(p).unwrap();
        let mut t_change = 0.0;
        let mut u = PlantInputs::default();
        let mut lowest = 0.0f64;
        let coil = |x: f64| {
            if x < 0.4 {
                0.0
            } else if x < 0.5 {
                0.7 * RATED
            } else {
                RATED
            }
        };
        for _ in 0..60_000 {
            if plant.time_s() >= t_change {
                u = PlantInputs {
                    sa_current_a: coil(next()),
                    sb_current_a: coil(next()),
                    aux_left_current_a: coil(next()),
                    aux_right_current_a: coil(next()),
                    v1_current_a: coil(next()),
                    v2_current_a: coil(next()),
                    aux_motor_voltage_v: if next() < 0.5 { 0.0 } else { 24.0 },
                    // switched off, or (the last draw) through a relay left closed
                    aux_motor_circuit_open: next() < 0.5,
                    // a relay network's source resistance, or none
                    aux_motor_source_resistance_ohm: if next() < 0.5 { 0.0 } else { 0.3 },
                    engine_speed_rpm: if next() < 0.3 {
                        0.0
                    } else {
                        800.0 + 1700.0 * next()
                    },
                    vehicle_speed_m_per_s: 6.0 * next(),
                };
                t_change += 0.05 + 0.25 * next();
            }
            plant.step(DT, &u);
            let st = plant.state();
            lowest = lowest
                .min(st.pump_pressure_pa)
                .min(st.aux_pressure_pa)
                .min(st.chamber_a_pa)
                .min(st.chamber_b_pa);
        }
        // Never far below vacuum (−1 bar gauge): below it the pressure only stands
        // for the vapour cavity, 1e5 Pa per chamber volume; 0.2 bar = a 20 % cavity.
        assert!(lowest > -1.2e5, "variant {variant}: {lowest} Pa");
        let st = plant.state();
        assert!(
            st.to_array().iter().all(|x| x.is_finite()),
            "variant {variant}: {st:?}"
        );
        assert!(st.rod_position_m.abs() < half + 1e-3, "variant {variant}");
        let o = plant.outputs();
        assert!(o.wheel_angle_left_rad.is_finite() && o.wheel_angle_right_rad.is_finite());
        let v = plant.volumes();
        let pumped = v.main_pumped_m3 + v.aux_pumped_m3;
        assert!(
            v.residual_m3().abs() < 1e-12 * pumped,
            "variant {variant}: residual {:e} of {pumped:e}",
            v.residual_m3()
        );
    }
}

#[test]
fn fast_paths_track_the_general_step_over_a_manoeuvre() {
    // Left turn, hold, right turn to the stop, hold, then the auxiliary circuit
    // (shut-off valves closed, main pump stopped) and back to the engine: every
    // combination of "aux idle" and "main valve closed" occurs. One plant takes
    // `step` (which picks the fast paths), the other always the general path; the
    // fast paths are the same equations with constant coefficients folded, so the
    // two agree to round-off at every step.
    let aux_left = PlantInputs {
        aux_left_current_a: RATED,
        v1_current_a: RATED,
        v2_current_a: RATED,
        aux_motor_voltage_v: 24.0,
        vehicle_speed_m_per_s: 1.5,
        ..PlantInputs::default()
    };
    let u = |t: f64| {
        let mut u = match t {
            t if t < 0.5 => inputs(RATED, 0.0),
            t if t < 0.8 => inputs(0.0, 0.0),
            t if t < 1.8 => inputs(0.0, RATED),
            t if t < 2.1 => inputs(0.0, 0.0),
            t if t < 2.6 => aux_left,
            _ => inputs(RATED, 0.0),
        };
        u.vehicle_speed_m_per_s = 1.5;
        u
    };
    let mut fast = Plant::new(PlantParams::default()).unwrap();
    let mut general = fast.clone();
    // Smallest magnitude each state counts as (Pa, m, m/s, spool, ..., m³, m, rad).
    let floor = [
        1e-3, 1e-3, 1e-3, 1e-3, 1e-12, 1e-12, 1e-12, 1e-9, 1e-12, 1e-9, 1e-12, 1e-12, 1e-9, 1e-15, 1e-12,
        1e-12, 1e-12,
    ];
    let mut paths = [[0u32; 2]; 2];
    for i in 0..30_000 {
        let inp = u(i as f64 * DT);
        fast.refresh_caches(DT, &inp);
        paths[fast.aux_idle(&inp) as usize][fast.main_closed() as usize] += 1;
        fast.step(DT, &inp);
        general.step_general(DT, &inp);
        let (a, b) = (fast.state().to_array(), general.state().to_array());
        for k in 0..N_STATES {
            let d = (a[k] - b[k]).abs() / a[k].abs().max(b[k].abs()).max(floor[k]);
            assert!(d < 1e-9, "step {i}, state {k}: fast {} general {}", a[k], b[k]);
        }
    }
    assert!(paths.iter().flatten().all(|&n| n > 100), "paths taken {paths:?}");
}

/// A state and inputs drawn for fast path `path` (bit 1: aux idle, bit 0: main valve
/// closed), from uniform draws `r()` in [0, 1): pressures from slight vacuum to above
/// the relief, the rod anywhere including past a stop, spools in or beyond their
/// overlap, shut-off valves and coils in any combination.
fn random_case(plant: &Plant, path: usize, r: &mut dyn FnMut() -> f64) -> (PlantState, PlantInputs) {
    let h = &plant.params().hydraulics;
    let bar = |lo: f64, hi: f64, x: f64| (lo + (hi - lo) * x) * BAR;
    let (aux_idle, main_closed) = (path & 2 != 0, path & 1 != 0);
    let mut st = *plant.state();
    let spool = |closed: bool, overlap: f64, x: f64, y: f64| {
        if closed {
            overlap * (2.0 * x - 1.0)
        } else {
            (overlap + (1.0 - overlap) * x) * if y < 0.5 { -1.0 } else { 1.0 }
        }
    };
    st.main_spool = spool(main_closed, h.main_valve.overlap_fraction, r(), r());
    st.main_spool_rate_per_s = 20.0 * (r() - 0.5);
    st.aux_spool = spool(aux_idle, h.aux_valve.overlap_fraction, r(), r());
    st.aux_spool_rate_per_s = if aux_idle { 0.0 } else { 20.0 * (r() - 0.5) };
    st.pump_pressure_pa = bar(if main_closed { 0.0 } else { -0.5 }, 140.0, r());
    st.aux_pressure_pa = if aux_idle {
        bar(0.0, 99.0, r())
    } else {
        bar(-0.5, 110.0, r())
    };
    st.chamber_a_pa = bar(-1.5, 140.0, r());
    st.chamber_b_pa = bar(-1.5, 140.0, r());
    st.rod_position_m = 1.02 * h.cylinder_half_stroke_m * (2.0 * r() - 1.0);
    st.rod_velocity_m_per_s = 0.4 * (r() - 0.5);
    let closure = |x: f64| {
        if x < 0.3 {
            0.0
        } else if x < 0.6 {
            1.0
        } else {
            x
        }
    };
    st.v1_closure = closure(r());
    // The closed-valve constants need equal leakage on both sides (V1 = V2).
    st.v2_closure = if main_closed || r() < 0.7 {
        st.v1_closure
    } else {
        closure(r())
    };
    st.aux_motor_speed_rad_per_s = if aux_idle { 0.0 } else { 400.0 * r() };
    let coil = |x: f64| if x < 0.5 { 0.0 } else { RATED };
    let u = PlantInputs {
        sa_current_a: coil(r()),
        sb_current_a: coil(r()),
        aux_left_current_a: coil(r()),
        aux_right_current_a: coil(r()),
        v1_current_a: coil(r()),
        v2_current_a: coil(r()),
        aux_motor_voltage_v: if aux_idle { 0.0 } else { 24.0 * r() },
        aux_motor_circuit_open: !aux_idle && r() < 0.3,
        aux_motor_source_resistance_ohm: if aux_idle || r() < 0.5 { 0.0 } else { 9.0 * r() },
        engine_speed_rpm: if r() < 0.2 { 0.0 } else { 2500.0 * r() },
        vehicle_speed_m_per_s: 5.0 * r(),
    };
    (st, u)
}

#[test]
fn fast_paths_agree_with_the_general_step() {
    // Random states and inputs, drawn for each fast path (aux idle × main valve
    // closed, and the flow control valve saturated inside the open-valve path), for
    // the double- and single-rod cylinder: one `step` (which picks the fast path) and
    // one general step from the same plant must give the same new state to
    // round-off. The general step is an independent writing of the same equations
    // (docs/plant.md's order, every term summed per element), so a wrong folded
    // constant or a dropped term in a fast path shows here (checked: replacing
    // the first `ai.t_x` by `ai.h_lx` in the fast chamber rows fails on the first
    // aux-idle case; the worst difference of the correct code is ≈ 1e-15).
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut r = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    // Smallest magnitude each state counts as (Pa, m, m/s, spool, ..., m³, m, rad).
    let floor = [
        1.0, 1.0, 1.0, 1.0, 1e-12, 1e-9, 1e-12, 1e-9, 1e-12, 1e-9, 1e-12, 1e-12, 1e-9, 1e-15, 1e-12, 1e-12,
        1e-12,
    ];
    let mut taken = [0u32; 5];
    let mut worst = 0.0f64;
    for kind in [CylinderKind::DoubleRod, CylinderKind::SingleRod] {
        let mut p = PlantParams::default();
        p.hydraulics.cylinder_kind = kind;
        let base = Plant::new(p).unwrap();
        for case in 0..8_000 {
            let path = case % 4;
            let (st, u) = random_case(&base, path, &mut r);
            let mut fast = base.clone();
            fast.set_state(st);
            let mut general = fast.clone();
            assert!(fast.refresh_caches(DT, &u));
            let (ai, mc) = (fast.aux_idle(&u), fast.main_closed());
            assert_eq!(
                (ai as usize) * 2 + mc as usize,
                path,
                "case {case}: drawn for path {path}"
            );
            let saturated = fast.areas.pa_saturation_pa < (st.pump_pressure_pa - st.chamber_a_pa).abs()
                || fast.areas.pb_saturation_pa < (st.pump_pressure_pa - st.chamber_b_pa).abs();
            taken[path] += 1;
            taken[4] += (saturated && !mc) as u32;
            fast.step(DT, &u);
            general.step_general(DT, &u);
            let (a, b, old) = (fast.state().to_array(), general.state().to_array(), st.to_array());
            for k in 0..N_STATES {
                // Relative to the state's size and to the step's change of it.
                let scale = a[k].abs().max(b[k].abs()).max(floor[k]) + (a[k] - old[k]).abs();
                let d = (a[k] - b[k]).abs() / scale;
                worst = worst.max(d);
                assert!(
                    d < 1e-12,
                    "{kind:?} case {case} (path {path}), state {k}: fast {} general {} from {}",
                    a[k],
                    b[k],
                    old[k]
                );
            }
            let (la, lb) = (fast.volumes(), general.volumes());
            let pumped = la.main_pumped_m3.abs() + la.aux_pumped_m3.abs() + 1e-18;
            assert!((la.tank_return_m3 - lb.tank_return_m3).abs() < 1e-11 * pumped + 1e-20);
            assert!((la.compressed_m3 - lb.compressed_m3).abs() < 1e-11 * pumped + 1e-20);
        }
    }
    assert!(taken.iter().all(|&n| n > 500), "cases per path {taken:?}");
    std::println!("worst relative difference {worst:e}, cases {taken:?}");
}

#[test]
fn saturation_drop_is_where_the_flow_control_valve_starts_to_hold() {
    // The step skips the orifice root beyond `pa_saturation_pa`; that drop must be
    // where the full evaluation (orifice, then flow control valve) saturates.
    let plant = Plant::new(PlantParams::default()).unwrap();
    let q_set = plant.params().hydraulics.flow_control_m3_per_s.unwrap();
    let c = plant.c;
    for spool in [0.3, 0.6, 1.0] {
        let mut st = *plant.state();
        st.main_spool = spool;
        let ar = plant.areas(&st);
        let dp = ar.pa_saturation_pa;
        assert!(dp.is_finite() && dp >= c.p_t, "spool {spool}: {dp}");
        assert_eq!(ar.pb_saturation_pa, f64::INFINITY, "P→B closed");
        let full = |dp: f64| flow_control(orifice(c.k, ar.pa, dp, c.p_t, c.sqrt_p_t), Some(q_set));
        let (below, above) = (full(dp * (1.0 - 1e-9)), full(dp * (1.0 + 1e-9)));
        assert!(below.g > 0.0 && below.q < q_set, "spool {spool}: {below:?}");
        assert_eq!((above.q, above.g), (q_set, 0.0), "spool {spool}");
    }
}

#[test]
fn armature_pulls_in_at_pickup_and_releases_at_release_current_not_before() {
    // A current ramp 0 → rated → 0 on SA in 1 mA steps (one per 1e-4 s step):
    // the armature must flip in at the first step with i ≥ pick-up and out at the
    // first step with i ≤ release, whatever the band in between.
    let p = PlantParams::default();
    let s = p.hydraulics.main_valve.solenoid;
    let mut plant = Plant::new(p).unwrap();
    let di = 1e-3;
    let n = (s.rated_current_a / di).round() as usize;
    let ramp: Vec<f64> = (0..=n).chain((0..n).rev()).map(|k| k as f64 * di).collect();
    let (mut pulled_at, mut released_at) = (None, None);
    let mut was = false;
    for (k, &i) in ramp.iter().enumerate() {
        plant.step(DT, &inputs(i, 0.0));
        let now = plant.armatures().sa;
        if now && !was {
            pulled_at = Some((k, i));
        }
        if !now && was {
            released_at = Some((k, i));
        }
        was = now;
    }
    let (kp, ip) = pulled_at.expect("never pulled in");
    let (kr, ir) = released_at.expect("never released");
    assert!(ip >= 0.875 && ip - di < 0.875, "pulled in at {ip} A");
    assert!(kp < n, "pulled in on the way up");
    assert!(ir <= 0.375 && ir + di > 0.375, "released at {ir} A");
    assert!(kr > n, "released on the way down");
    assert!(!plant.armatures().sa);
}

#[test]
fn both_armatures_pulled_keep_the_spool_centred_and_derivatives_see_the_latch() {
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    // Both coils in the hysteresis band from rest: nothing pulls in.
    let band = inputs(0.6, 0.6);
    plant.step(DT, &band);
    assert_eq!(*plant.armatures(), Armatures::default());
    // SA alone picks up; then SB picks up too: the command cancels, spool stays centred.
    plant.step(DT, &inputs(1.0, 0.6));
    assert!(plant.armatures().sa && !plant.armatures().sb);
    let st = *plant.state();
    // derivatives at the same currents see SA held: the spool accelerates to +1
    let d = plant.derivatives(&st, &inputs(0.6, 0.6));
    let w = PlantParams::default()
        .hydraulics
        .main_valve
        .spool_natural_frequency_rad_per_s;
    let expect = w * w * (1.0 - st.main_spool) - 2.0 * w * st.main_spool_rate_per_s;
    assert!(
        (d[7] - expect).abs() <= 1e-9 * expect.abs(),
        "{} vs {expect}",
        d[7]
    );
    // ... and a current below release in u drops it for the derivatives (not stored)
    let d0 = plant.derivatives(&st, &inputs(0.1, 0.0));
    let expect0 = w * w * (0.0 - st.main_spool) - 2.0 * w * st.main_spool_rate_per_s;
    assert!((d0[7] - expect0).abs() <= 1e-9 * expect0.abs().max(1.0));
    assert!(plant.armatures().sa);
    for _ in 0..2000 {
        plant.step(DT, &inputs(1.25, 1.25));
    }
    assert!(plant.armatures().sa && plant.armatures().sb);
    assert!(
        plant.state().main_spool.abs() < 1e-9,
        "{}",
        plant.state().main_spool
    );
}

/// Everything a step leaves that a later step or a reader sees, as text: the state,
/// the oil ledger, the outputs (with the last step's flows), the armatures, the faults
/// and the time. `Debug` prints each f64's shortest round-trip digits, so equal text is
/// equal bits.
fn observable(p: &Plant) -> String {
    std::format!(
        "{:?} {:?} {:?} {:?} {:?} {:?}",
        p.state(),
        p.volumes(),
        p.outputs(),
        p.armatures(),
        p.faults(),
        p.time_s()
    )
}

/// The plant of [`cache_manoeuvre`]: the default one with shut-off valves 15× faster
/// (2 ms), so that they come to rest on their targets within a stage of it.
fn cache_params() -> PlantParams {
    let mut p = PlantParams::default();
    p.hydraulics.shutoff_time_constant_s = 0.002;
    p
}

/// Step `k` of a manoeuvre that visits every cached quantity: step sizes in the
/// adaptive integrator's pattern (h, then h/2 twice), with another h now and then; rest,
/// a left turn (the main spool moving, the valve open), a hold (valve closed), both
/// shut-off valves closing on the closed valve and coming to rest (the closed-valve
/// coefficients' leakage changing at every step, then holding, while the step size
/// alternates), the aux circuit steering right with the motor running, the shut-off
/// valves opening again, a right turn and a hold while driving at 3 m/s.
fn cache_manoeuvre(k: usize) -> (f64, PlantInputs) {
    // h, h/2, h/2 as in a trial: every step size change but the first of each run of
    // 57 swaps the two slots; then three steps of another h (two new step sizes).
    let h = if (k / 3) % 20 == 19 { 3e-4 } else { 1e-4 };
    let h = if k.is_multiple_of(3) { h } else { 0.5 * h };
    let mut u = inputs(0.0, 0.0);
    match k / 600 {
        0 => {}
        1 => u.sa_current_a = RATED,
        2 => {}
        3 => (u.v1_current_a, u.v2_current_a) = (RATED, RATED),
        4 => {
            (u.v1_current_a, u.v2_current_a) = (RATED, RATED);
            u.aux_right_current_a = RATED;
            u.aux_motor_voltage_v = 24.0;
        }
        5 => u.sb_current_a = RATED,
        _ => u.vehicle_speed_m_per_s = 3.0,
    }
    (h, u)
}

/// Steps of [`cache_manoeuvre`].
const CACHE_MANOEUVRE_STEPS: usize = 4200;

#[test]
fn step_constants_kept_for_two_step_sizes_give_the_bits_of_recomputed_ones() {
    // Regression guard for the two slots of step-size constants: a plant that swaps
    // them in when the step size comes back must step bit for bit as one that
    // recomputes them at every step (the closed-valve coefficients also depend on the
    // shut-off openings, so a slot swapped in after those moved must be brought up to
    // date). The manoeuvre runs every fast path and both shut-off lags.
    let mut kept = Plant::new(cache_params()).unwrap();
    let mut recomputed = kept.clone();
    let mut paths = [false; 4];
    let mut most_closed = 0.0f64;
    for k in 0..CACHE_MANOEUVRE_STEPS {
        let (h, u) = cache_manoeuvre(k);
        paths[kept.aux_idle(&u) as usize * 2 + kept.main_closed() as usize] = true;
        kept.step(h, &u);
        recomputed.forget_step_constants();
        recomputed.step(h, &u);
        assert_eq!(observable(&kept), observable(&recomputed), "step {k}");
        most_closed = most_closed.max(kept.state().v1_closure);
    }
    assert_eq!(paths, [true; 4], "every fast path taken");
    let st = kept.state();
    assert!(most_closed == 1.0 && st.v1_closure == 0.0, "{most_closed} {st:?}");
    assert!(st.vehicle.heading_rad() != 0.0, "{st:?}");
}

#[test]
fn restored_plant_steps_as_a_clone_taken_at_the_snapshot() {
    // What `Plant::snapshot` leaves out must not matter: after the plant has run on
    // with other inputs, faults and a state of its own, `restore` puts it back where a
    // clone taken at the snapshot is, and the two step alike bit for bit. The snapshot
    // is taken holding (valve closed), one step before and just before the shut-off
    // valves are energised, and the plant runs on with those currents (the coil
    // commands are cached by them: restored, the plant must neither keep the commands
    // it ran on with nor skip the new ones), at the step size that follows, with V1
    // stuck closed (the step constants it returns with are for that step size but
    // another shut-off opening).
    let energised = 1800;
    assert!(cache_manoeuvre(energised).1 != cache_manoeuvre(energised - 1).1);
    for snap_at in [energised - 1, energised] {
        let mut plant = Plant::new(cache_params()).unwrap();
        for k in 0..snap_at {
            let (h, u) = cache_manoeuvre(k);
            plant.step(h, &u);
        }
        assert!(plant.main_closed());
        let mut twin = plant.clone();
        let snapshot = plant.snapshot();
        plant.set_fault(PlantFault::HoseABurst);
        plant.set_fault(PlantFault::V1StuckClosed);
        let mut away = cache_manoeuvre(energised).1;
        away.vehicle_speed_m_per_s = 5.0;
        for _ in 0..500 {
            plant.step(cache_manoeuvre(snap_at).0, &away);
        }
        let mut st = *plant.state();
        st.main_spool = -0.5;
        plant.set_state(st);
        plant.restore(&snapshot);
        assert_eq!(observable(&plant), observable(&twin));
        for k in snap_at..CACHE_MANOEUVRE_STEPS {
            let (h, u) = cache_manoeuvre(k);
            plant.step(h, &u);
            twin.step(h, &u);
            assert_eq!(
                observable(&plant),
                observable(&twin),
                "snapshot at {snap_at}, step {k}"
            );
        }
    }
}

#[test]
fn valve_lags_are_ready_whenever_a_valve_may_start_to_move() {
    // The step computes a spool's or the shut-off valves' lag for its step size only
    // once one moves (`Plant::ready_lags`), and does not test for it itself: each way
    // a valve at rest can be set moving without a new step size must provide it. A
    // plant at rest (no lag computed yet) is set moving by `set_state`, by
    // `set_armatures` and by `restore`, then steps as one that recomputes every step
    // constant at every step (in a debug build a missing lag also trips the step's
    // assertion).
    let h = 1e-4;
    let rest = inputs(0.0, 0.0);
    let at_rest = || {
        let mut p = Plant::new(cache_params()).unwrap();
        for _ in 0..20 {
            p.step(h, &rest);
        }
        assert_eq!(p.step_consts.lags_ready, 0, "no valve has moved yet");
        p
    };
    let mut by_state = at_rest();
    let mut st = *by_state.state();
    (st.main_spool, st.aux_spool, st.v1_closure) = (0.3, -0.2, 0.5);
    by_state.set_state(st);

    let mut by_armatures = at_rest();
    by_armatures.set_armatures(Armatures {
        sa: true,
        aux_right: true,
        v2: true,
        ..Armatures::default()
    });

    // Snapshot with the main spool moving; on at rest (the spool put on its command)
    // with a step size of its own; back.
    let mut by_restore = Plant::new(cache_params()).unwrap();
    let left = inputs(RATED, 0.0);
    for _ in 0..5 {
        by_restore.step(h, &left);
    }
    let snapshot = by_restore.snapshot();
    let mut st = *by_restore.state();
    (st.main_spool, st.main_spool_rate_per_s) = (1.0, 0.0);
    by_restore.set_state(st);
    let h_away = 0.7 * h;
    by_restore.step(h_away, &left);
    assert_eq!(by_restore.step_consts.lags_ready, 0);
    by_restore.restore(&snapshot);

    let all = StepConsts::MAIN_LAG | StepConsts::AUX_LAG | StepConsts::SHUTOFF;
    for (what, mut plant, u, h, moving) in [
        ("set_state", by_state, rest, h, all),
        ("set_armatures", by_armatures, rest, h, all),
        ("restore", by_restore, left, h_away, StepConsts::MAIN_LAG),
    ] {
        let mut recomputed = plant.clone();
        for k in 0..300 {
            plant.step(h, &u);
            recomputed.forget_step_constants();
            recomputed.step(h, &u);
            assert_eq!(observable(&plant), observable(&recomputed), "{what}, step {k}");
        }
        assert_eq!(
            plant.step_consts.lags_ready, moving,
            "{what}: the valves that moved"
        );
    }
}

/// The adaptive trial's first two steps taken the way it took them before
/// [`Plant::step_whole_and_first_half`]: the whole step, back to `start`, the first half.
fn whole_then_first_half_separately(
    plant: &mut Plant,
    h: f64,
    u: &PlantInputs,
    start: &PlantSnapshot,
) -> [f64; N_STATES] {
    plant.step(h, u);
    let y1 = plant.state().to_array();
    plant.restore(start);
    plant.step(0.5 * h, u);
    y1
}

#[test]
fn whole_and_first_half_give_the_bits_of_two_separate_steps() {
    // Sharing the start evaluation between the trial's whole step and first half
    // (and skipping the restore of caches the whole step refreshed) must change no
    // bit: from random states on every fast path (the rod past a stop too), with coil
    // currents other than the plant's cached commands (so the snapshot's armatures
    // and commands are not those of the step), with faults (the general path), and
    // along the cache manoeuvre's trials (step sizes repeating and not, the shut-off
    // valves moving), the whole step's state, the plant after the first half and the
    // plant after the trial's second half and the next trial are the same as with
    // `step`, `restore`, `step`.
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut r = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let bits = |y: [f64; N_STATES]| y.map(f64::to_bits);
    let mut paths = [0u32; 5];
    for kind in [CylinderKind::DoubleRod, CylinderKind::SingleRod] {
        let mut p = PlantParams::default();
        p.hydraulics.cylinder_kind = kind;
        let base = Plant::new(p).unwrap();
        for case in 0..4_000 {
            let (st, u) = random_case(&base, case % 4, &mut r);
            let mut shared = base.clone();
            shared.set_state(st);
            if case % 16 == 15 {
                shared.set_fault(PlantFault::HoseABurst);
            }
            // A step size of the adaptive range, or a repeat of the last one.
            let h = if case % 5 == 0 {
                DT
            } else {
                5e-5 + 2e-2 * r() * r()
            };
            let mut separate = shared.clone();
            {
                let mut probe = shared.clone();
                assert!(probe.refresh_caches(h, &u));
                let path = (probe.aux_idle(&u) as usize) * 2 + probe.main_closed() as usize;
                paths[if probe.extras() { 4 } else { path }] += 1;
            }
            let start = shared.snapshot();
            let y1 = shared.step_whole_and_first_half(h, &u, &start);
            let y1_ref = whole_then_first_half_separately(&mut separate, h, &u, &start);
            assert_eq!(bits(y1), bits(y1_ref), "{kind:?} case {case}: whole step");
            assert_eq!(
                observable(&shared),
                observable(&separate),
                "{kind:?} case {case}: first half"
            );
            for plant in [&mut shared, &mut separate] {
                plant.step(0.5 * h, &u);
                plant.step(0.7 * h, &u);
            }
            assert_eq!(
                observable(&shared),
                observable(&separate),
                "{kind:?} case {case}: after"
            );
        }
    }
    assert!(paths.iter().all(|&n| n > 200), "paths taken {paths:?}");

    let mut shared = Plant::new(cache_params()).unwrap();
    let mut separate = shared.clone();
    for k in (0..CACHE_MANOEUVRE_STEPS).step_by(3) {
        let (h, u) = cache_manoeuvre(k);
        let start = shared.snapshot();
        let y1 = shared.step_whole_and_first_half(h, &u, &start);
        let y1_ref = whole_then_first_half_separately(&mut separate, h, &u, &start);
        assert_eq!(bits(y1), bits(y1_ref), "manoeuvre step {k}: whole step");
        shared.step(0.5 * h, &u);
        separate.step(0.5 * h, &u);
        assert_eq!(observable(&shared), observable(&separate), "manoeuvre step {k}");
    }
}
