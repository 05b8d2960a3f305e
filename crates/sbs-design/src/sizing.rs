//! The closed-form part of the design: from the axle (paper Eqs 1–2), the manoeuvre and
//! the linkage to a cylinder, pump, relief, valve, auxiliary pump, reservoir and lever
//! spring. Each choice is recorded as a [`Step`] for the design sheet. The simulated
//! part (the steering rate as built, the sensor placement) is in `crate::measure`.

use crate::catalogue::Catalogue;
use crate::{DesignError, DesignOptions};
use sbs_hydraulics::params::{CylinderKind, HydraulicsParams, PlantParams};
use sbs_hydraulics::Linkage;
use std::f64::consts::PI;

/// One choice of the design, as the sheet shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// What is chosen.
    pub what: &'static str,
    /// The rule, as an equation with the paper's or the source's symbols.
    pub rule: String,
    /// The result with its unit.
    pub result: String,
    /// Margin, source or remark.
    pub note: String,
}

/// The sized quantities, in SI units unless the name says otherwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Sizing {
    /// Axle kingpin torque at standstill, paper Eq 1, N·m.
    pub kingpin_torque_nm: f64,
    /// Cylinder travel from centre that gives the manoeuvre's (mean) wheel angle θ_W, m.
    pub stroke_to_angle_m: f64,
    /// Largest rod force over ±`stroke_to_angle_m` at standstill (scrub through the
    /// linkage ratio, plus seal friction), N.
    pub worst_rod_force_n: f64,
    /// Relief cracking pressure, Pa.
    pub relief_pa: f64,
    /// Bore, mm.
    pub bore_mm: f64,
    /// Rod, mm.
    pub rod_mm: f64,
    /// Area that pushes against the worst load (the smaller side), m².
    pub force_area_m2: f64,
    /// Area the flow fills at the slower speed (the larger side), m².
    pub flow_area_m2: f64,
    /// Pressure at the worst load, Pa.
    pub worst_pressure_pa: f64,
    /// Piston travel from centre to each end stop, mm.
    pub half_stroke_mm: f64,
    /// Flow-control setting, m³/s (refined by simulation).
    pub flow_control_m3_per_s: f64,
    /// Main pump displacement, cm³/rev.
    pub pump_displacement_cm3: f64,
    /// Main pump flow at the rated engine speed, m³/s.
    pub pump_flow_m3_per_s: f64,
    /// Relief valve rated flow, m³/s.
    pub relief_rated_flow_m3_per_s: f64,
    /// Main valve opening per metering edge, mm².
    pub valve_area_mm2: f64,
    /// Auxiliary pump displacement, cm³/rev.
    pub aux_displacement_cm3: f64,
    /// Auxiliary motor armature resistance, Ω (the vehicle's, or lower for a stronger motor).
    pub aux_motor_resistance_ohm: f64,
    /// Secondary reservoir volume, L.
    pub reservoir_l: f64,
    /// Lever (push-button) spring, N/m.
    pub lever_spring_n_per_m: f64,
    /// The steps, in order.
    pub steps: Vec<Step>,
}

/// Time the main spool needs to pass its overlap and build pressure after the coil is
/// energised, s: ≈ 17 ms on the default valve (ω = 150 rad/s, ζ = 1, 15 % overlap;
/// docs/plant.md, "Sizing the default"). Only the first guess of the flow setting uses
/// it; the simulation measures the real figure.
pub const SPOOL_OPENING_S: f64 = 0.017;

/// Room between the limit sensors' stopping point and the end stops, mm: the default
/// tractor has 5.8 mm (docs/plant.md), room for the limit overshoot of a slow sensor.
pub const END_STOP_CLEARANCE_MM: f64 = 6.0;

fn area(d_mm: f64) -> f64 {
    PI / 4.0 * (d_mm * 1e-3) * (d_mm * 1e-3)
}

/// Cylinder travel at which the single-track (mean) wheel angle is `angle_rad`
/// (bisection on the linkage's pose, which is monotonic over the steering range).
pub fn stroke_for_mean_angle(linkage: &Linkage, angle_rad: f64, limit_m: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, limit_m);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if linkage.pose(mid).mean_angle_rad() < angle_rad {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Rod force that turns both wheels against the standstill scrub at cylinder travel
/// `s_m`, N: each wheel carries half of the axle's kingpin torque `kingpin_torque_nm`
/// (paper Eq 1) and the linkage turns it into rod force through that wheel's ratio
/// dδ/ds (Eq 2 through the linkage: ½T_W·(dδ_L/ds + dδ_R/ds); the parallel linkage's
/// ratio is 1/(r_K·cos δ), so at the centre this is T_W/r_K). Seal friction is not
/// included ([`seal_force_n`]).
pub fn scrub_rod_force_n(linkage: &Linkage, kingpin_torque_nm: f64, s_m: f64) -> f64 {
    let p = linkage.pose(s_m);
    0.5 * kingpin_torque_nm * (p.left.ratio_rad_per_m + p.right.ratio_rad_per_m)
}

/// Samples of [`worst_scrub_rod_force_n`] over −s_W..s_W.
const FORCE_SAMPLES: usize = 200;

/// The largest [`scrub_rod_force_n`] over the travel −`s_w_m`..`s_w_m` (the manoeuvre
/// to θ_W either way), N, and the travel where it is, m. Sampled at 201 points; the
/// ends are among them, where the parallel linkage has its largest ratio.
pub fn worst_scrub_rod_force_n(linkage: &Linkage, kingpin_torque_nm: f64, s_w_m: f64) -> (f64, f64) {
    (0..=FORCE_SAMPLES)
        .map(|i| -s_w_m + 2.0 * s_w_m * i as f64 / FORCE_SAMPLES as f64)
        .map(|s| (scrub_rod_force_n(linkage, kingpin_torque_nm, s), s))
        .fold((0.0, 0.0), |best, x| if x.0 > best.0 { x } else { best })
}

/// Seal friction on the rod at rod speed `v_m_per_s`, N: Coulomb plus viscous.
pub fn seal_force_n(h: &HydraulicsParams, v_m_per_s: f64) -> f64 {
    h.seal_coulomb_friction_n + h.seal_viscous_friction_n_s_per_m * v_m_per_s
}

/// What the design must meet: the manoeuvre and the driver's lever.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    /// θ_W, the (mean) wheel angle of the manoeuvre, rad.
    pub theta_w_rad: f64,
    /// t_W, the time the turn to θ_W may take, s.
    pub turn_time_s: f64,
    /// Full travel of the lever at the switch, m.
    pub lever_travel_m: f64,
}

/// Size the system around `plant` (its fixed parts: oil, leakages, valve dynamics,
/// motor) for `demand`. `flow_m3_per_s` gives the flow-control setting (e.g. refined
/// by simulation) instead of its first guess; the pump, relief flow and valve follow it.
pub fn size(
    plant: &PlantParams,
    demand: &Demand,
    opts: &DesignOptions,
    cat: &Catalogue,
    flow_m3_per_s: Option<f64>,
) -> Result<Sizing, DesignError> {
    let Demand {
        theta_w_rad,
        turn_time_s,
        lever_travel_m,
    } = *demand;
    let h = &plant.hydraulics;
    let l = &plant.linkage;
    let mut steps = vec![];
    let t_w = l.standstill_kingpin_torque_nm();
    steps.push(Step {
        what: "kingpin torque at standstill",
        rule: "T_W = W·u·√(B²/8 + E²)  (paper Eq 1)".into(),
        result: format!("{t_w:.0} N·m"),
        note: format!(
            "W = {:.0} N, u = {}, B = {} m, E = {} m",
            l.axle_load_n, l.tyre_road_friction, l.tyre_width_m, l.kingpin_offset_m
        ),
    });

    // Stroke to θ_W through the vehicle's linkage; the parallel linkage of the paper
    // cannot pass s = r_K.
    let linkage = Linkage::new(l);
    let reach = 0.97 * l.kingpin_arm_m;
    if linkage.pose(reach).mean_angle_rad() < theta_w_rad {
        return Err(DesignError::Infeasible(format!(
            "manoeuvre.wheel_angle_deg = {:.1}: the linkage (r_K = {} m) cannot reach it before the arm \
             lines up with the rod; expected an angle below {:.1}°",
            theta_w_rad.to_degrees(),
            l.kingpin_arm_m,
            linkage.pose(reach).mean_angle_rad().to_degrees()
        )));
    }
    let s_w = stroke_for_mean_angle(&linkage, theta_w_rad, reach);
    steps.push(Step {
        what: "cylinder travel to the wheel angle",
        rule: "s_W: mean wheel angle δ(s_W) = θ_W  (parallel linkage: s = r_K·sin δ, Fig 14)".into(),
        result: format!("{:.1} mm", s_w * 1e3),
        note: format!("θ_W = {:.1}°", theta_w_rad.to_degrees()),
    });

    // Worst rod force: each wheel's half of T_W through its ratio dδ/ds, plus the seals.
    let seal = seal_force_n(h, s_w / turn_time_s);
    let rod_force = |s: f64| scrub_rod_force_n(&linkage, t_w, s) + seal;
    let worst = worst_scrub_rod_force_n(&linkage, t_w, s_w).0 + seal;
    steps.push(Step {
        what: "worst steering load on the rod",
        rule: "F = ½T_W·(dδ_L/ds + dδ_R/ds) + F_seal + c_v·v  (Eq 2 through the linkage; max over ±s_W)"
            .into(),
        result: format!("{:.2} kN", worst / 1e3),
        note: format!(
            "at the wheel angle the ratio is largest (parallel: 1/(r_K·cos θ_W)); seals {:.0} N",
            seal
        ),
    });

    let relief_pa = opts.relief_bar.map_or(h.relief_pressure_pa, |b| b * 1e5);
    let working = opts.working_pressure_fraction * relief_pa;
    let a_req = worst / working;
    let areas = |bore: f64, rod: f64| -> (f64, f64) {
        let annulus = area(bore) - area(rod);
        match h.cylinder_kind {
            CylinderKind::DoubleRod => (annulus, annulus),
            CylinderKind::SingleRod => (annulus, area(bore)),
        }
    };
    let pick_rod = |bore: f64| opts.rod_mm.or_else(|| cat.rod_for_bore(bore));
    let (bore, rod) = match opts.bore_mm {
        Some(b) => (b, pick_rod(b).ok_or_else(|| no_rod(b))?),
        None => cat
            .cylinder
            .bores_mm
            .iter()
            .filter_map(|&b| pick_rod(b).map(|r| (b, r)))
            .find(|&(b, r)| r < b && areas(b, r).0 >= a_req)
            .ok_or_else(|| {
                DesignError::Infeasible(format!(
                    "no catalogue bore gives {:.1} cm² at {:.0} % of a {:.0} bar relief; raise the relief \
                     (--relief-bar) or add bores to the catalogue",
                    a_req * 1e4,
                    opts.working_pressure_fraction * 100.0,
                    relief_pa / 1e5
                ))
            })?,
    };
    if rod >= bore {
        return Err(DesignError::Infeasible(format!(
            "rod {rod} mm is not thinner than the bore {bore} mm"
        )));
    }
    let (force_area, flow_area) = areas(bore, rod);
    let worst_p = worst / force_area;
    steps.push(Step {
        what: "cylinder bore and rod",
        rule: format!(
            "smallest ISO 3320 bore with A·{:.0} % p_relief ≥ F (rod ≈ D/2)",
            opts.working_pressure_fraction * 100.0
        ),
        result: format!("{bore:.0}/{rod:.0} mm, A = {:.2} cm²", force_area * 1e4),
        note: format!(
            "worst load needs {:.0} bar = {:.0} % of the {:.0} bar relief (needed area {:.2} cm²){}",
            worst_p / 1e5,
            100.0 * worst_p / relief_pa,
            relief_pa / 1e5,
            a_req * 1e4,
            if worst_p > working {
                "; OVER the stated margin (bore fixed by option)"
            } else {
                ""
            }
        ),
    });

    let half_stroke_mm = (s_w * 1e3 + END_STOP_CLEARANCE_MM).ceil();
    steps.push(Step {
        what: "half stroke (centre to end stop)",
        rule: format!("s_W + {END_STOP_CLEARANCE_MM} mm, rounded up to whole mm"),
        result: format!("{half_stroke_mm:.0} mm"),
        note: "room for the limit sensors' overshoot before the stop".into(),
    });

    let q_guess = flow_area * s_w / (turn_time_s - SPOOL_OPENING_S);
    steps.push(Step {
        what: "flow-control setting (first guess)",
        rule: format!("Q = A·s_W/(t_W − {:.0} ms spool opening)", SPOOL_OPENING_S * 1e3),
        result: format!("{:.2} L/min", q_guess * 6e4),
        note: format!("t_W = {turn_time_s} s; refined below by simulating the turn"),
    });
    let q = flow_m3_per_s.unwrap_or(q_guess);

    let rated_rev_per_s = h.pump_rated_speed_rpm / 60.0;
    let disp_needed = opts.pump_margin * q / rated_rev_per_s * 1e6;
    let disp = cat.pump_at_least(disp_needed).ok_or_else(|| {
        DesignError::Infeasible(format!(
            "no catalogue pump of {disp_needed:.1} cm³/rev or more; add larger pumps to the catalogue"
        ))
    })?;
    let pump_q = disp * 1e-6 * rated_rev_per_s;
    steps.push(Step {
        what: "main pump",
        rule: format!(
            "smallest R10 displacement with D·n ≥ {:.2}·Q (flow control, leakage and a low idle)",
            opts.pump_margin
        ),
        result: format!(
            "{disp} cm³/rev → {:.1} L/min at {:.0} rpm",
            pump_q * 6e4,
            h.pump_rated_speed_rpm
        ),
        note: format!("needed {disp_needed:.2} cm³/rev"),
    });
    let relief_q = 1.2 * pump_q;
    steps.push(Step {
        what: "relief valve",
        rule: "cracking p_relief; rated flow 1.2 × pump flow (it must pass all of it)".into(),
        result: format!("{:.0} bar, {:.1} L/min", relief_pa / 1e5, relief_q * 6e4),
        note: format!(
            "worst steering load {:.0} bar leaves {:.0} bar for the valve drops",
            worst_p / 1e5,
            (relief_pa - worst_p) / 1e5
        ),
    });

    let dp_edge = opts.valve_drop_bar_per_edge * 1e5;
    let valve_area = q / (h.discharge_coefficient * (2.0 * dp_edge / h.oil_density_kg_per_m3).sqrt());
    let valve_mm2 = (valve_area * 1e6 * 2.0).ceil() / 2.0;
    steps.push(Step {
        what: "main valve opening per edge",
        rule: format!(
            "A_v = Q/(C_q·√(2Δp/ρ)) with Δp = {} bar per metering edge, to 0.5 mm²",
            opts.valve_drop_bar_per_edge
        ),
        result: format!("{valve_mm2} mm²"),
        note: format!(
            "C_q = {}, ρ = {} kg/m³",
            h.discharge_coefficient, h.oil_density_kg_per_m3
        ),
    });

    // Auxiliary pump on the DC motor M: at load pressure p the motor turns at
    // ω = ω0 − R·d·p/k² (k = V/ω0, d = D/2π), the pump gives Q = d·ω, the rod moves at
    // Q/A; the time to θ_W is ∫ds/v over the stroke with p(s) = F(s)/A + the valve's
    // two edges. The smallest catalogue pump that makes it within the get-home time.
    let aux_time = opts.aux_time_factor * turn_time_s;
    let w0 = h.aux_motor_no_load_speed_rad_per_s;
    let k = h.aux_motor_rated_voltage_v / w0;
    let pressure_at = |s: f64| rod_force(s) / force_area + 2.0 * dp_edge;
    // The motor: the vehicle's if its peak power V²/4R covers the hydraulic power at
    // the worst load with a quarter to spare (it then runs above ¾ of ω0, on the
    // efficient side of its peak); else the resistance that does (a stronger motor).
    let p_hyd = pressure_at(s_w) * flow_area * s_w / aux_time;
    let v_m = h.aux_motor_rated_voltage_v;
    let r_needed = v_m * v_m / (4.0 * p_hyd / 0.75);
    let r_m = if h.aux_motor_resistance_ohm <= r_needed {
        h.aux_motor_resistance_ohm
    } else {
        // down to 3 significant digits, so the file reads well and still suffices
        let scale = 10f64.powi(2 - r_needed.log10().floor() as i32);
        (r_needed * scale).floor() / scale
    };
    steps.push(Step {
        what: "auxiliary motor M",
        rule: "V²/(4R) ≥ p_worst·A·s_W/t_aux / 0.75 (peak power, ¼ to spare)".into(),
        result: format!(
            "{v_m} V, {:.0} rpm no-load, R = {r_m} Ω (peak {:.2} kW)",
            w0 * 60.0 / (2.0 * PI),
            v_m * v_m / (4.0 * r_m) / 1e3
        ),
        note: if r_m < h.aux_motor_resistance_ohm {
            format!(
                "the vehicle's motor ({} Ω, peak {:.2} kW) is too weak for {:.2} kW of hydraulic power",
                h.aux_motor_resistance_ohm,
                v_m * v_m / (4.0 * h.aux_motor_resistance_ohm) / 1e3,
                p_hyd / 1e3
            )
        } else {
            format!(
                "the vehicle's motor covers {:.2} kW of hydraulic power",
                p_hyd / 1e3
            )
        },
    });
    let aux_time_for = |d_cm3: f64| -> Option<f64> {
        let d = d_cm3 * 1e-6 / (2.0 * PI);
        let n = 100;
        let mut t = 0.0;
        for i in 0..n {
            let s = s_w * (i as f64 + 0.5) / n as f64;
            // the motor's torque k·(V − k·ω)/R carries the pump's d·p and the drag
            let w = w0 - r_m * (d * pressure_at(s) + h.aux_motor_friction_torque_n_m) / (k * k);
            if w <= 0.0 {
                return None;
            }
            t += (s_w / n as f64) / (d * w / flow_area);
        }
        Some(t)
    };
    let aux = cat
        .pump
        .displacements_cm3_per_rev
        .iter()
        .copied()
        .find(|&d| aux_time_for(d).is_some_and(|t| t <= aux_time));
    let Some(aux_disp) = aux else {
        let best = cat
            .pump
            .displacements_cm3_per_rev
            .iter()
            .filter_map(|&d| aux_time_for(d))
            .fold(f64::INFINITY, f64::min);
        return Err(DesignError::Infeasible(format!(
            "the auxiliary motor ({} V, {:.0} rpm, {} Ω) cannot reach θ_W in {aux_time:.2} s with any \
             catalogue pump (best {best:.2} s); choose a stronger motor (hydraulics.aux_motor_*) or a \
             longer get-home time",
            h.aux_motor_rated_voltage_v,
            w0 * 60.0 / (2.0 * PI),
            r_m
        )));
    };
    let aux_t = aux_time_for(aux_disp).unwrap_or(f64::INFINITY);
    let motor_a = aux_disp * 1e-6 / (2.0 * PI) * pressure_at(s_w) / k;
    let fuse_note = if motor_a > 30.0 {
        "; above the 30 A fuse of the paper's Fig 8 circuit (circuits/fig8-auxiliary.toml): rate its fuse \
         and wiring for it"
            .to_string()
    } else {
        String::new()
    };
    steps.push(Step {
        what: "auxiliary pump on motor M",
        rule: format!(
            "smallest R10 pump with ∫ds·A/(d·(ω0 − R·(d·p(s) + T_drag)/k²)) ≤ {}·t_W, d = D/2π, k = V/ω0",
            opts.aux_time_factor
        ),
        result: format!("{aux_disp} cm³/rev"),
        note: format!(
            "θ_W in {aux_t:.2} s (a get-home rate, {}× the normal turn time); motor current ≈ {motor_a:.0} A \
             at the worst load{fuse_note}",
            opts.aux_time_factor
        ),
    });

    let lock_to_lock_m3 = flow_area * 2.0 * half_stroke_mm * 1e-3;
    let reservoir_l = (opts.aux_strokes * lock_to_lock_m3 * 1.2 * 1e3 * 2.0).ceil() / 2.0;
    steps.push(Step {
        what: "secondary reservoir",
        rule: format!(
            "{} lock-to-lock strokes × A·2·half stroke × 1.2, to 0.5 L",
            opts.aux_strokes
        ),
        result: format!("{reservoir_l} L"),
        note: format!("one lock-to-lock stroke takes {:.3} L", lock_to_lock_m3 * 1e3),
    });

    let spring = opts.lever_force_n / lever_travel_m;
    steps.push(Step {
        what: "lever (push-button) spring",
        rule: "K = F_lever / x_max".into(),
        result: format!("{spring:.0} N/m"),
        note: format!(
            "{} N at full travel {} mm; MIL-STD-1472 gives 2.8–11 N for fingertip push buttons",
            opts.lever_force_n,
            lever_travel_m * 1e3
        ),
    });

    Ok(Sizing {
        kingpin_torque_nm: t_w,
        stroke_to_angle_m: s_w,
        worst_rod_force_n: worst,
        relief_pa,
        bore_mm: bore,
        rod_mm: rod,
        force_area_m2: force_area,
        flow_area_m2: flow_area,
        worst_pressure_pa: worst_p,
        half_stroke_mm,
        flow_control_m3_per_s: q,
        pump_displacement_cm3: disp,
        pump_flow_m3_per_s: pump_q,
        relief_rated_flow_m3_per_s: relief_q,
        valve_area_mm2: valve_mm2,
        aux_displacement_cm3: aux_disp,
        aux_motor_resistance_ohm: r_m,
        reservoir_l,
        lever_spring_n_per_m: spring,
        steps,
    })
}

fn no_rod(bore: f64) -> DesignError {
    DesignError::Infeasible(format!("no catalogue rod thinner than the {bore} mm bore"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tractor() -> Sizing {
        let demand = Demand {
            theta_w_rad: 60f64.to_radians(),
            turn_time_s: 1.0,
            lever_travel_m: 0.01,
        };
        size(
            &PlantParams::default(),
            &demand,
            &DesignOptions::default(),
            &Catalogue::builtin(),
            None,
        )
        .unwrap()
    }

    #[test]
    fn stroke_to_angle_inverts_the_parallel_linkage() {
        let s = tractor();
        // s = r_K·sin 60° (docs/plant.md: 0.1342 m)
        assert!((s.stroke_to_angle_m - 0.155 * 60f64.to_radians().sin()).abs() < 1e-9);
    }

    #[test]
    fn worst_load_is_eq2_over_cos_at_the_angle_plus_seals() {
        let s = tractor();
        let p = PlantParams::default();
        let h = &p.hydraulics;
        // parallel linkage: F = T_W/(r_K·cos θ_W) + F_seal + c_v·s_W/t_W
        let expected = p.linkage.standstill_kingpin_torque_nm() / (0.155 * 0.5)
            + h.seal_coulomb_friction_n
            + h.seal_viscous_friction_n_s_per_m * s.stroke_to_angle_m;
        assert!(
            (s.worst_rod_force_n - expected).abs() < 1e-6 * expected,
            "{}",
            s.worst_rod_force_n
        );
    }

    #[test]
    fn the_bore_is_the_smallest_that_keeps_the_margin() {
        let s = tractor();
        let o = DesignOptions::default();
        // 40/20 carries the load within 60 % of 125 bar; the next smaller, 32/16, does not
        assert_eq!((s.bore_mm, s.rod_mm), (40.0, 20.0));
        let small = area(32.0) - area(16.0);
        assert!(small * o.working_pressure_fraction * s.relief_pa < s.worst_rod_force_n);
        assert!(s.force_area_m2 * o.working_pressure_fraction * s.relief_pa >= s.worst_rod_force_n);
    }

    #[test]
    fn the_tractor_design_is_close_to_its_built_in_hydraulics() {
        // docs/plant.md's hand sizing: 7.75 L/min, 10 L/min pump (5 cm³ at 2000 rpm),
        // 12 L/min relief, 12 mm² valve (1.1 bar per edge), 2 L reservoir, 1000 N/m
        let s = tractor();
        assert!(
            (s.flow_control_m3_per_s * 6e4 - 7.75).abs() < 0.1,
            "{}",
            s.flow_control_m3_per_s * 6e4
        );
        assert_eq!(s.pump_displacement_cm3, 5.0);
        assert!((s.relief_rated_flow_m3_per_s * 6e4 - 12.0).abs() < 1e-9);
        assert!((12.0..=13.0).contains(&s.valve_area_mm2), "{}", s.valve_area_mm2);
        assert_eq!(s.reservoir_l, 2.0);
        assert_eq!(s.half_stroke_mm, 141.0);
        assert!((s.lever_spring_n_per_m - 1000.0).abs() < 1e-9);
    }

    #[test]
    fn aux_pump_is_the_smallest_that_makes_the_get_home_time() {
        let s = tractor();
        let h = PlantParams::default().hydraulics;
        let o = DesignOptions::default();
        // Independent check at the worst (constant) load: a pump one size down cannot
        // make it even at the lightest load, the centre's (scrub/r_K + seals).
        let cat = Catalogue::builtin();
        let i = cat
            .pump
            .displacements_cm3_per_rev
            .iter()
            .position(|d| *d == s.aux_displacement_cm3)
            .unwrap();
        assert!(i > 0);
        let smaller = cat.pump.displacements_cm3_per_rev[i - 1] * 1e-6 / (2.0 * PI);
        let k = h.aux_motor_rated_voltage_v / h.aux_motor_no_load_speed_rad_per_s;
        let t_w = PlantParams::default().linkage.standstill_kingpin_torque_nm();
        let p_light = (t_w / 0.155 + h.seal_coulomb_friction_n) / s.force_area_m2 + 2e5;
        let w = h.aux_motor_no_load_speed_rad_per_s
            - h.aux_motor_resistance_ohm * (smaller * p_light + h.aux_motor_friction_torque_n_m) / (k * k);
        let fastest = s.flow_area_m2 * s.stroke_to_angle_m / (smaller * w);
        assert!(fastest > o.aux_time_factor * 1.0, "{fastest}");
    }
}
