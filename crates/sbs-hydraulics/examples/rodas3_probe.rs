//! Probe (issue 17): how many steps an order-3, L-stable Rosenbrock method with an
//! embedded order-2 estimate (Rodas3: Sandu et al., "Benchmarking stiff ODE solvers for
//! atmospheric chemistry II", Atmos. Environ. 31, 1997; 4 stages, 3 new right-hand
//! sides per step, one Jacobian) takes on the plant benchmark's 10 s turn, against the
//! plant's adaptive integrator with each of its methods (the linearly implicit Euler
//! with Richardson extrapolation, and the Rosenbrock-W step ROS34PW2 that this probe
//! led to: `sbs_hydraulics::AdaptiveMethod`) at the same tolerances, all measured
//! against a fixed 1e-5 s run's wheel angle every 50 ms (`WINDOW_S`).
//!
//! The probe integrates `Plant::derivatives` (the continuous model the plant's step
//! discretises) with a dense finite-difference Jacobian and nalgebra's LU: it counts
//! steps and right-hand sides, not the cost a production version would have (an
//! analytic Jacobian in the plant's structured elimination). It answers whether the
//! order is worth that rewrite (docs/performance.md, "What would close the gap").
//!
//! Run: `cargo run --release -p sbs-hydraulics --example rodas3_probe`
use nalgebra::{SMatrix, SVector};
use sbs_hydraulics::adaptive::ABS_TOL;
use sbs_hydraulics::components::{bulk_modulus, pressure_from_stored, stored_per_volume};
use sbs_hydraulics::{
    Adaptive, AdaptiveMethod, AdaptiveTolerances, Plant, PlantInputs, PlantParams, PlantState, N_STATES,
};

#[allow(dead_code)] // the bench's drivers are not used here
#[path = "../benches/common/scenario.rs"]
mod scenario;
use scenario::turn_inputs;

type V = SVector<f64, N_STATES>;
type M = SMatrix<f64, N_STATES, N_STATES>;

/// Typical size of each state, for the finite-difference increments (pressures as
/// stored volume per volume, 10 bar at β₀ = 1 GPa;
/// rod m and m/s, spools and rates, closures, motor rad/s, reservoir m³, vehicle).
const SCALE: [f64; N_STATES] = [
    1e-3, 1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1.0, 1e2, 1.0, 1e2, 1.0, 1.0, 1e2, 1e-3, 1.0, 1.0, 1.0,
];

/// The four pressures (p_P, p_X, p_A, p_B) are integrated as the oil volume their
/// compression stores per unit volume, w = ∫₀ᵖ dp/β(p) (`components::stored_per_volume`):
/// ẇ = ṗ/β(p) = q/V, smooth through the cavitation law, where ṗ = q·β(p)/V is not (β
/// falls 10⁴-fold towards vacuum). The plant's own step does the same
/// (`components::pressure_after`). Without it the probe's steps stall at the first
/// cavitating chamber at the loose tolerances.
const PRESSURES: usize = 4;

fn pressures_of(plant: &Plant, z: &V) -> [f64; N_STATES] {
    let beta0 = plant.params().hydraulics.bulk_modulus_pa;
    core::array::from_fn(|i| {
        if i < PRESSURES {
            pressure_from_stored(beta0, z[i])
        } else {
            z[i]
        }
    })
}

fn stored_of(plant: &Plant, y: &[f64; N_STATES]) -> V {
    let beta0 = plant.params().hydraulics.bulk_modulus_pa;
    V::from_fn(|i, _| {
        if i < PRESSURES {
            stored_per_volume(beta0, y[i])
        } else {
            y[i]
        }
    })
}

fn rates(plant: &Plant, u: &PlantInputs, z: &V) -> V {
    let beta0 = plant.params().hydraulics.bulk_modulus_pa;
    let y = pressures_of(plant, z);
    let d = plant.derivatives(&PlantState::from_array(&y), u);
    V::from_fn(|i, _| {
        if i < PRESSURES {
            d[i] / bulk_modulus(beta0, y[i])
        } else {
            d[i]
        }
    })
}

/// Forward differences, each column's increment 1e-7 of the state's size.
/// With `blocks`, only the blocks the plant's own structured elimination could
/// have: the stiff core (the four pressures, rod position and velocity) together,
/// each spool's lag, each shut-off lag and the aux motor on their own, nothing for
/// the reservoir and the vehicle (no valve area's dependence on its spool, no pump
/// flow's on the motor speed).
fn jacobian(plant: &Plant, u: &PlantInputs, y: &V, f0: &V, blocks: bool) -> M {
    let mut j = M::zeros();
    for c in 0..N_STATES {
        let d = 1e-7 * y[c].abs().max(SCALE[c]);
        let mut yp = *y;
        yp[c] += d;
        let fp = rates(plant, u, &yp);
        j.set_column(c, &((fp - f0) / d));
    }
    if blocks {
        let block = |i: usize| match i {
            0..=5 => 0,
            6 | 7 => 1,
            8 | 9 => 2,
            10 => 3,
            11 => 4,
            12 => 5,
            _ => 6 + i,
        };
        for r in 0..N_STATES {
            for c in 0..N_STATES {
                if block(r) != block(c) || r >= 13 {
                    j[(r, c)] = 0.0;
                }
            }
        }
    }
    j
}

#[derive(Default, Debug, Clone, Copy)]
struct Counts {
    steps: u64,
    rejected: u64,
    rhs: u64,
    jacobians: u64,
}

struct Rodas3 {
    tol: AdaptiveTolerances,
    /// The Jacobian in the plant's blocks only ([`jacobian`]).
    blocks: bool,
    h_next_s: f64,
    counts: Counts,
}

impl Rodas3 {
    /// Advance `y` (at `t`) by `duration_s` with `u` held.
    fn advance(&mut self, plant: &Plant, y: &mut V, duration_s: f64, u: &PlantInputs) {
        let mut left = duration_s;
        while left > 1e-6 * self.tol.min_step_s {
            let mut h = self.h_next_s.min(self.tol.max_step_s);
            let last = h >= 0.9 * left;
            if last {
                h = left;
            }
            let f0 = rates(plant, u, y);
            let jac = jacobian(plant, u, y, &f0, self.blocks);
            self.counts.rhs += 1;
            self.counts.jacobians += 1;
            // Rodas3 (KPP's coefficients): γ = 1/2; stage i solves
            // (I/(γh) − J)·k_i = f(y + Σ a_ij k_j) + Σ (c_ij/h)·k_j.
            let w = M::identity() / (0.5 * h) - jac;
            let lu = w.lu();
            let solve = |r: V| lu.solve(&r).expect("I/(γh) − J is regular");
            let k1 = solve(f0);
            let k2 = solve(f0 + k1 * (4.0 / h));
            let f3 = rates(plant, u, &(*y + k1 * 2.0));
            let k3 = solve(f3 + (k1 - k2) / h);
            let f4 = rates(plant, u, &(*y + k1 * 2.0 + k3));
            let k4 = solve(f4 + (k1 - k2 - k3 * (8.0 / 3.0)) / h);
            self.counts.rhs += 2;
            let y_new = *y + k1 * 2.0 + k3 + k4;
            let mut err = 0.0f64;
            let mut finite = true;
            // the estimate in the plant's units (pressures in Pa: k4's stored volume
            // times β at the new pressure), against the plant integrator's scales
            let (p_old, p_new) = (pressures_of(plant, y), pressures_of(plant, &y_new));
            let beta0 = plant.params().hydraulics.bulk_modulus_pa;
            for i in 0..N_STATES {
                finite &= y_new[i].is_finite();
                let e = if i < PRESSURES {
                    k4[i] * bulk_modulus(beta0, p_new[i])
                } else {
                    k4[i]
                };
                let scale =
                    self.tol.atol_scale * ABS_TOL[i] + self.tol.rtol * p_old[i].abs().max(p_new[i].abs());
                err = err.max(e.abs() / scale);
            }
            let factor = if err > 0.0 {
                (0.9 / err.cbrt()).clamp(0.2, 4.0)
            } else {
                4.0
            };
            let h_new = (h * factor).clamp(self.tol.min_step_s, self.tol.max_step_s);
            let at_floor = h <= self.tol.min_step_s / 0.9 * (1.0 + 1e-9);
            if !finite || (err > 1.0 && !at_floor) {
                self.counts.rejected += 1;
                self.h_next_s = if finite { h_new } else { self.tol.min_step_s };
                continue;
            }
            *y = y_new;
            y[13] = y[13].max(0.0);
            y[10] = y[10].clamp(0.0, 1.0);
            y[11] = y[11].clamp(0.0, 1.0);
            self.counts.steps += 1;
            left -= h;
            self.h_next_s = if last { h_new.max(self.h_next_s) } else { h_new };
            if last {
                break;
            }
        }
    }
}

fn wheel_angle_deg(plant: &Plant, rod_m: f64) -> f64 {
    plant.linkage().pose(rod_m).mean_angle_rad().to_degrees()
}

/// max |a − b| / max |b|.
fn trace_error(a: &[f64], b: &[f64]) -> f64 {
    let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / peak
}

/// The probe's sampling window, s: the inputs are held over each (the benchmark's
/// turn changes them on whole seconds), as a co-simulation's quiet stretch holds them,
/// so the steps are not cut to the 1 ms ticks and the integrators' own step sizes
/// show.
const WINDOW_S: f64 = 0.05;

fn main() {
    let windows = (10.0 / WINDOW_S).round() as usize;
    let fixed_trace = |dt: f64| -> Vec<f64> {
        let mut p = Plant::new(PlantParams::default()).unwrap();
        (0..windows)
            .map(|k| {
                p.advance(WINDOW_S, dt, &turn_inputs(k as f64 * WINDOW_S));
                wheel_angle_deg(&p, p.state().rod_position_m)
            })
            .collect()
    };
    let reference = fixed_trace(1e-5);
    let fixed = fixed_trace(1e-4);
    println!(
        "fixed 1e-4 s: trace error {:.2e}, 100000 steps",
        trace_error(&fixed, &reference)
    );
    // the first 3 s (left turn to the stop, hold) has no cavitation; the right turn
    // after it runs the rod ahead of the oil (chamber B at vapour pressure)
    let first = (3.0 / WINDOW_S).round() as usize;
    println!("| rtol | integrator | accepted steps, first 3 s | all 10 s | rejected, all | right-hand sides or plant steps, all | trace error, first 3 s | all |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for rtol in [1e-5, 1e-3, 3e-3, 1e-2] {
        let tol = AdaptiveTolerances {
            rtol,
            atol_scale: rtol / AdaptiveTolerances::default().rtol,
            ..AdaptiveTolerances::default()
        };
        // the plant's own adaptive integrator, both methods
        for method in [AdaptiveMethod::Richardson, AdaptiveMethod::Ros34pw2] {
            let tol = AdaptiveTolerances { method, ..tol };
            let mut plant = Plant::new(PlantParams::default()).unwrap();
            let mut ad = Adaptive::new(tol);
            let (mut trace, mut steps_first) = (Vec::new(), 0);
            for k in 0..windows {
                ad.advance(&mut plant, WINDOW_S, &turn_inputs(k as f64 * WINDOW_S));
                trace.push(wheel_angle_deg(&plant, plant.state().rod_position_m));
                if k + 1 == first {
                    steps_first = ad.stats().steps;
                }
            }
            let s = *ad.stats();
            println!(
            "| {rtol:.0e} | plant's adaptive, {method:?} | {steps_first} | {} | {} | {} plant steps | {:.2e} | {:.2e} |",
            s.steps,
            s.rejected,
            s.plant_steps,
            trace_error(&trace[..first], &reference[..first]),
            trace_error(&trace, &reference)
        );
        }
        for blocks in [false, true] {
            // Rodas3 on the continuous model, the latch carried window by window
            let mut plant = Plant::new(PlantParams::default()).unwrap();
            let mut y = stored_of(&plant, &plant.state().to_array());
            let mut ros = Rodas3 {
                tol,
                blocks,
                h_next_s: tol.restart_step_s,
                counts: Counts::default(),
            };
            let mut last_key = None;
            let (mut trace, mut steps_first) = (Vec::new(), 0);
            for k in 0..windows {
                let u = turn_inputs(k as f64 * WINDOW_S);
                let armatures = plant.armatures_after(&u);
                let key = (
                    armatures,
                    u.engine_speed_rpm.to_bits(),
                    u.aux_motor_voltage_v.to_bits(),
                );
                if last_key != Some(key) {
                    // a discontinuity: restart at the small step, as the plant's does
                    ros.h_next_s = ros.h_next_s.min(tol.restart_step_s);
                    last_key = Some(key);
                }
                plant.set_armatures(armatures);
                ros.advance(&plant, &mut y, WINDOW_S, &u);
                trace.push(wheel_angle_deg(&plant, y[4]));
                if k + 1 == first {
                    steps_first = ros.counts.steps;
                }
            }
            let c = ros.counts;
            println!(
                "| {rtol:.0e} | Rodas3 (probe), {} Jacobian | {steps_first} | {} | {} | {} right-hand sides, {} Jacobians | {:.2e} | {:.2e} |",
                if blocks { "block" } else { "full" },
                c.steps,
                c.rejected,
                c.rhs,
                c.jacobians,
                trace_error(&trace[..first], &reference[..first]),
                trace_error(&trace, &reference)
            );
        }
    }
}
