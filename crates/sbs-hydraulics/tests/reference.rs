//! The fixed-step plant against a stiff adaptive reference (diffsol BDF, tight
//! tolerance) integrating the same continuous model, `Plant::derivatives`.

use diffsol::{DenseMatrix, NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod};
use sbs_hydraulics::{Plant, PlantInputs, PlantParams, PlantState, N_STATES};

/// Typical magnitude of each state, for the finite-difference Jacobian products and
/// the absolute tolerances.
const SCALE: [f64; N_STATES] = [
    1e6, 1e6, 1e6, 1e6, // pressures, Pa
    1e-2, 1e-2, // rod position m, velocity m/s
    1.0, 1e2, 1.0, 1e2, // spools, rates
    1.0, 1e2,  // shut-off closure, motor speed rad/s
    1e-3, // reservoir m³
    1.0, 1.0, 1.0, // vehicle x, y, heading
];

fn rhs(plant: &Plant, u: &PlantInputs, x: &[f64], y: &mut [f64]) {
    let arr: [f64; N_STATES] = x.try_into().unwrap();
    let d = plant.derivatives(&PlantState::from_array(&arr), u);
    y.copy_from_slice(&d);
}

/// Integrate from `y0` at `t0` with inputs `u`, returning the states at `t_eval`
/// (the last entry is the segment end).
fn reference_segment(
    plant: &Plant,
    u: PlantInputs,
    t0: f64,
    y0: [f64; N_STATES],
    t_eval: &[f64],
) -> Vec<[f64; N_STATES]> {
    type M = NalgebraMat<f64>;
    let atol: Vec<f64> = SCALE.iter().map(|s| 1e-9 * s).collect();
    let problem = OdeBuilder::<M>::new()
        .t0(t0)
        .rtol(1e-8)
        .atol(atol)
        .h0(1e-7)
        .rhs_implicit(
            move |x: &[f64], _p: &[f64], _t: f64, y: &mut [f64]| rhs(plant, &u, x, y),
            move |x: &[f64], _p: &[f64], _t: f64, v: &[f64], y: &mut [f64]| {
                // Directional finite difference, the step scaled per state.
                let norm = v
                    .iter()
                    .zip(SCALE)
                    .fold(0.0f64, |m, (vi, s)| m.max((vi / s).abs()));
                if norm == 0.0 {
                    y.fill(0.0);
                    return;
                }
                let eps = 1e-7 / norm;
                let xp: Vec<f64> = x.iter().zip(v).map(|(xi, vi)| xi + eps * vi).collect();
                let xm: Vec<f64> = x.iter().zip(v).map(|(xi, vi)| xi - eps * vi).collect();
                let mut fm = vec![0.0; N_STATES];
                rhs(plant, &u, &xp, y);
                rhs(plant, &u, &xm, &mut fm);
                for (yi, fi) in y.iter_mut().zip(fm) {
                    *yi = (*yi - fi) / (2.0 * eps);
                }
            },
        )
        .init(move |_p, _t, y: &mut [f64]| y.copy_from_slice(&y0), N_STATES)
        .build()
        .unwrap();
    let mut solver = problem.bdf::<NalgebraLU<f64>>().unwrap();
    let (ys, _) = solver.solve_dense(t_eval).unwrap();
    (0..t_eval.len())
        .map(|j| core::array::from_fn(|i| ys.get_index(i, j)))
        .collect()
}

fn scenario(t: f64) -> PlantInputs {
    let (sa, sb) = if t < 0.8 {
        (1.25, 0.0)
    } else if t < 1.5 {
        (0.0, 0.0)
    } else {
        (0.0, 1.25)
    };
    PlantInputs {
        sa_current_a: sa,
        sb_current_a: sb,
        engine_speed_rpm: 2000.0,
        vehicle_speed_m_per_s: 2.0,
        ..PlantInputs::default()
    }
}

#[test]
fn fixed_step_matches_stiff_reference_on_a_full_turn() {
    compare_with_reference(1e-4, 0.01);
}

#[test]
fn fixed_step_of_2e_4_still_matches_reference() {
    // The twice-as-fast step (docs/plant.md, docs/performance.md) keeps the 1 % bound.
    compare_with_reference(2e-4, 0.01);
}

/// Max wheel-angle and heading differences (fractions of peak) between the fixed
/// step `dt` and the BDF reference on the same turn; asserts both below `bound`.
fn compare_with_reference(dt: f64, bound: f64) {
    let params = PlantParams::default();
    let sample: f64 = 0.01;
    let breaks = [0.0f64, 0.8, 1.5, 2.6];

    // Fixed step, sampled every 10 ms.
    let mut plant = Plant::new(params.clone()).unwrap();
    let mut fixed = Vec::new();
    let n = (breaks[3] / dt).round() as usize;
    for i in 0..n {
        let t = i as f64 * dt;
        plant.step(dt, &scenario(t + 0.5 * dt));
        if (i + 1) % (sample / dt).round() as usize == 0 {
            let o = plant.outputs();
            fixed.push((o.wheel_angle_mean_rad, o.heading_rad, o.chamber_a_pa));
        }
    }

    // Reference, restarted at every input change.
    let reference_plant = Plant::new(params).unwrap();
    let mut y = PlantState::initial(reference_plant.params()).to_array();
    let mut refr = Vec::new();
    for w in breaks.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let k0 = (t0 / sample).round() as usize + 1;
        let k1 = (t1 / sample).round() as usize;
        let t_eval: Vec<f64> = (k0..=k1).map(|k| k as f64 * sample).collect();
        let ys = reference_segment(&reference_plant, scenario(0.5 * (t0 + t1)), t0, y, &t_eval);
        for s in &ys {
            let st = PlantState::from_array(s);
            let pose = reference_plant.linkage().pose(st.rod_position_m);
            refr.push((pose.mean_angle_rad(), st.vehicle.heading_rad(), st.chamber_a_pa));
        }
        y = *ys.last().unwrap();
    }
    assert_eq!(fixed.len(), refr.len());

    let peak = refr.iter().fold(0.0f64, |m, r| m.max(r.0.abs()));
    let worst = fixed
        .iter()
        .zip(&refr)
        .fold(0.0f64, |m, (f, r)| m.max((f.0 - r.0).abs()));
    assert!(peak > 40f64.to_radians());
    assert!(
        worst / peak < bound,
        "wheel angle: max difference {:.4} % of peak",
        100.0 * worst / peak
    );
    let heading_peak = refr.iter().fold(0.0f64, |m, r| m.max(r.1.abs()));
    let heading_worst = fixed
        .iter()
        .zip(&refr)
        .fold(0.0f64, |m, (f, r)| m.max((f.1 - r.1).abs()));
    assert!(
        heading_worst / heading_peak < bound,
        "heading: max difference {:.4} % of peak",
        100.0 * heading_worst / heading_peak
    );
    eprintln!(
        "fixed step {dt:e} s vs BDF: wheel angle {:.4} %, heading {:.4} % of peak",
        100.0 * worst / peak,
        100.0 * heading_worst / heading_peak
    );
}
