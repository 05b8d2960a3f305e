//! The plant's order-3 Rosenbrock-W step (issue 17, [`crate::AdaptiveMethod::Ros34pw2`]):
//! ROS34PW2 (Rang & Angermann 2005), a stiffly accurate, L-stable, 4-stage linearly
//! implicit method with an embedded order-2 estimate, of order 3 with any
//! approximation of the Jacobian. Each stage solves (I/(γh) − J)·u_i =
//! f(z + Σ a_ij·u_j) + Σ (c_ij/h)·u_j with one matrix per step ([`Tableau`]).
//!
//! What it integrates is the continuous model of [`Plant::derivatives`] with one
//! change of variable: the four pressures are carried as the oil volume their
//! compression stores per unit volume, w = ∫₀ᵖ dp/β(p)
//! ([`crate::components::stored_per_volume`]), so ẇ = q/V, smooth through the
//! cavitation law where ṗ = q·β(p)/V is not (β falls 10⁴-fold towards vacuum). The
//! plant's Euler step does the same through [`crate::components::pressure_after`];
//! in p the method stalls at the first cavitating chamber
//! (`examples/rodas3_probe.rs`, docs/performance.md).
//!
//! The Jacobian is the one the Euler step's structured elimination already has,
//! in the same blocks: the stiff core (pressures, rod) with the orifice, relief and
//! pump slopes, the capacitances, the piston areas, the friction slope and the
//! rod force's whole slope in the rod position (end stop and linkage, by a
//! difference) ([`Plant::solve_core_rows`], here at γh and for each stage's
//! right-hand side); each spool's second-order lag and each shut-off lag exactly
//! (they are linear); the aux motor in its back-EMF. Left out: the valve areas'
//! dependence on the spools and closures, the chamber volumes' on the rod position,
//! the pump flow's on the motor speed, the reservoir and the vehicle (explicit).
//! That is why the method is a W-method: Rodas3 (Sandu et al. 1997), order 3 only
//! with the exact Jacobian, falls to order 1 with these blocks while a spool moves
//! (test `a_rosenbrock_w_step_keeps_its_order_where_rodas3_loses_it`).

use super::{Eval, FlowsAfter, LastFlows, Plant, PlantInputs, PlantState, PoseTerms, RodStep, N_STATES};
use crate::components::{bulk_modulus, pressure_from_stored, stored_per_volume};

/// A 4-stage Rosenbrock method in the form without Jacobian products (Hairer &
/// Wanner, *Solving ODEs II*, IV.7, (7.25)): stage i solves
/// (I/(γh) − J)·u_i = f(z + Σ_j a_ij·u_j) + Σ_j (c_ij/h)·u_j, then
/// z_new = z + Σ m_i·u_i and the estimate is Σ e_i·u_i.
pub(crate) struct Tableau {
    gamma: f64,
    /// a_ij and c_ij of stage i (row i, from 0), j < i (the rest 0).
    a: [[f64; 3]; 4],
    c: [[f64; 3]; 4],
    m: [f64; 4],
    e: [f64; 4],
}

/// Rodas3 (Sandu et al. 1997, as KPP tabulates it): stiffly accurate, L-stable,
/// order 3 with an exact Jacobian; stage 2 reuses stage 1's right-hand side. Only
/// the tests use it, to show what the W-method's order is worth here.
#[cfg(test)]
pub(crate) const RODAS3: Tableau = Tableau {
    gamma: 0.5,
    a: [[0.0; 3], [0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 0.0, 1.0]],
    c: [
        [0.0; 3],
        [4.0, 0.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, -1.0, -8.0 / 3.0],
    ],
    m: [2.0, 0.0, 1.0, 1.0],
    e: [0.0, 0.0, 0.0, 1.0],
};

/// ROS34PW2 (Rang & Angermann, "New Rosenbrock W-methods of order 3 for partial
/// differential algebraic equations of index 1", BIT 45, 2005): stiffly accurate,
/// L-stable, and a W-method — order 3 with any approximation of the Jacobian,
/// which the plant's blocks are (the module's doc). Its published (α, Γ, b, b̂)
/// as PETSc tabulates them (TSROSWRA34PW2), brought to this form by a = α·Γ⁻¹,
/// c = diag(1/γ) − Γ⁻¹, m = b·Γ⁻¹, e = (b − b̂)·Γ⁻¹ (the same transformation
/// gives RODAS3's coefficients from PETSc's Rodas3 tableau, checked when these
/// were computed). Four new right-hand sides per step.
pub(crate) const ROS34PW2: Tableau = Tableau {
    gamma: 0.435_866_521_508_459,
    a: [
        [0.0; 3],
        [2.0, 0.0, 0.0],
        [1.419_217_317_455_764_7, -0.259_232_211_672_969_7, 0.0],
        [
            4.184_760_482_319_16,
            -0.285_192_017_355_495_93,
            2.294_280_360_279_042,
        ],
    ],
    c: [
        [0.0; 3],
        [-4.588_560_720_558_084, 0.0, 0.0],
        [-4.184_760_482_319_16, 0.285_192_017_355_495_93, 0.0],
        [
            -6.368_179_200_128_358,
            -6.795_620_944_466_837,
            2.870_098_604_331_056,
        ],
    ],
    m: [
        4.184_760_482_319_159_5,
        -0.285_192_017_355_495_6,
        2.294_280_360_279_041_4,
        1.0,
    ],
    e: [
        0.277_749_947_647_967_23,
        -1.403_239_895_175_998_8,
        1.772_630_127_667_550_7,
        0.5,
    ],
};

impl Tableau {
    /// Plant evaluations per step: the start's, one per stage whose argument is not
    /// the last one's, and the end's (the outputs and the ledger).
    pub(crate) fn evaluations(&self) -> u64 {
        let new = (1..4).filter(|&i| self.a[i] != self.a[i - 1]).count() as u64;
        2 + new
    }
}

/// The integration variables before the rod: the pressures P, X, A, B as stored
/// volume per volume (dimensionless), in [`PlantState::to_array`]'s order.
const PRESSURES: usize = 4;

/// A vector of the integration variables (or of a stage's increments).
type Z = [f64; N_STATES];

/// What every stage's solve needs of the step's start: its evaluation (slopes,
/// capacitances, the rod row's mass for γh), γh, and each pressure node's bulk
/// modulus and volume there.
struct Linear {
    e: Eval,
    gh: f64,
    beta: [f64; PRESSURES],
    volume_m3: [f64; PRESSURES],
    /// The aux motor's armature conductance, S (0: its circuit open).
    motor_conductance_s: f64,
}

impl Plant {
    /// One step of `method` of `h` (positive, finite) from the present state with
    /// `u` held: the plant left at the new state (its time, pose, valve areas, oil
    /// ledger and outputs' flows too), and the embedded error estimate returned, per
    /// state in [`PlantState::to_array`]'s units (the pressures' in Pa at the new
    /// pressure's bulk modulus). The caller judges it and restores a snapshot if it
    /// rejects the step ([`crate::adaptive`]).
    pub(crate) fn step_rosenbrock(&mut self, method: &Tableau, h: f64, u: &PlantInputs) -> Z {
        self.refresh_inputs(u);
        let u = &self.effective_inputs(u);
        let beta0 = self.params.hydraulics.bulk_modulus_pa;
        let gh = method.gamma * h;
        let rod = RodStep {
            h_s: gh,
            ..RodStep::default()
        };
        let st0 = self.state;
        let e0 = self.evaluate(&st0, u, self.pose, self.road_load, &self.areas, &rod);
        let y0 = st0.to_array();
        let z0 = stored(beta0, &y0);
        let beta: [f64; PRESSURES] = core::array::from_fn(|i| bulk_modulus(beta0, y0[i]));
        let cap = [e0.cap_p, e0.cap_x, e0.cap_a, e0.cap_b];
        // −∂F/∂s whole, by a difference: the end stop's spring and the linkage's
        // (the aligning torque's lever and ratio change with the rod position), which
        // the Euler step leaves out of its matrix. In it the stages follow that
        // spring: Rodas3 on the benchmark turn came to 2.7e-4 of the fine run with it,
        // 9.3e-4 without (docs/performance.md, "A third-order step").
        let mut e0 = e0;
        {
            let ds = 1e-7;
            let mut shifted = st0;
            shifted.rod_position_m += ds;
            let pose = PoseTerms::new(&self.linkage.pose(shifted.rod_position_m));
            let mut e = e0;
            self.rod_forces(&shifted, pose, self.road_load, gh, &mut e);
            let stiffness = -(e.force - e0.force) / ds;
            e0.rod_mass += gh * gh * (stiffness - e0.stop_stiffness);
            e0.stop_stiffness = stiffness;
        }
        let lin = Linear {
            e: e0,
            gh,
            beta,
            volume_m3: core::array::from_fn(|i| cap[i] * beta[i]),
            motor_conductance_s: self.c.armature_conductance_s(u),
        };
        let f0 = self.rates_stored(&st0, u, &e0);
        // the stages: u_i from f at z + Σ a_ij·u_j (a stage whose argument is the
        // last one's reuses its right-hand side: Rodas3's second)
        let mut stages = [[0.0; N_STATES]; 4];
        let mut f = f0;
        let mut last_arg = [0.0; 3];
        for i in 0..4 {
            let (arow, crow) = (method.a[i], method.c[i]);
            if arow != last_arg {
                let z: Z = core::array::from_fn(|k| {
                    z0[k] + arow[0] * stages[0][k] + arow[1] * stages[1][k] + arow[2] * stages[2][k]
                });
                f = self.rates_at(&z, u, &rod);
                last_arg = arow;
            }
            let r: Z = core::array::from_fn(|k| {
                f[k] + (crow[0] * stages[0][k] + crow[1] * stages[1][k] + crow[2] * stages[2][k]) / h
            });
            stages[i] = self.solve_stage(&lin, &r);
        }
        let combine = |w: &[f64; 4]| -> Z {
            core::array::from_fn(|k| {
                w[0] * stages[0][k] + w[1] * stages[1][k] + w[2] * stages[2][k] + w[3] * stages[3][k]
            })
        };
        let step = combine(&method.m);
        let err = combine(&method.e);
        let z_new: Z = core::array::from_fn(|k| z0[k] + step[k]);

        let mut y_new = unstored(beta0, &z_new);
        // Quantities that cannot go below zero or past one stay there.
        y_new[13] = y_new[13].max(0.0);
        y_new[10] = y_new[10].clamp(0.0, 1.0);
        y_new[11] = y_new[11].clamp(0.0, 1.0);
        // the aux rotor: held at rest by a stall, never backwards (the check valve)
        if self.fx.stalled || y_new[12] < 0.0 {
            y_new[12] = 0.0;
        }
        let estimate: Z = core::array::from_fn(|i| {
            if i < PRESSURES {
                err[i] * bulk_modulus(beta0, y_new[i])
            } else {
                err[i]
            }
        });
        self.set_state(PlantState::from_array(&y_new));
        // The new state's flows: the outputs', and the ledger's end (trapezoidal).
        let e1 = self.evaluate(&self.state, u, self.pose, self.road_load, &self.areas, &rod);
        // the oil the compression stored: the stored volume's change times the
        // nodes' mean volume over the step
        let cap1 = [e1.cap_p, e1.cap_x, e1.cap_a, e1.cap_b];
        let compressed_m3: f64 = (0..PRESSURES)
            .map(|i| {
                let v1 = cap1[i] * bulk_modulus(beta0, y_new[i]);
                0.5 * (lin.volume_m3[i] + v1) * (z_new[i] - z0[i])
            })
            .sum();
        self.book_rosenbrock(h, &e0, &e1, compressed_m3, y_new[4] - y0[4], u);
        self.time_s += h;
        estimate
    }

    /// The rates of the integration variables at `st` with its evaluation `e`: the
    /// model's ([`Plant::rates`]) with the pressures' as ẇ = ṗ/β(p) = q/V.
    fn rates_stored(&self, st: &PlantState, u: &PlantInputs, e: &Eval) -> Z {
        let beta0 = self.params.hydraulics.bulk_modulus_pa;
        let mut f = self.rates(st, u, e, self.commands_cached);
        let p = [
            st.pump_pressure_pa,
            st.aux_pressure_pa,
            st.chamber_a_pa,
            st.chamber_b_pa,
        ];
        for (fi, pi) in f.iter_mut().zip(p) {
            *fi /= bulk_modulus(beta0, pi);
        }
        f
    }

    /// [`Self::rates_stored`] at a stage's variables `z` (its pose and valve areas
    /// computed for it).
    fn rates_at(&self, z: &Z, u: &PlantInputs, rod: &RodStep) -> Z {
        let st = PlantState::from_array(&unstored(self.params.hydraulics.bulk_modulus_pa, z));
        let pose = PoseTerms::new(&self.linkage.pose(st.rod_position_m));
        let e = self.evaluate(&st, u, pose, self.road_load, &self.areas(&st), rod);
        self.rates_stored(&st, u, &e)
    }

    /// Solve (I/(γh) − J)·k = r for one stage, J in the blocks of the module's doc.
    fn solve_stage(&self, lin: &Linear, r: &Z) -> Z {
        let hp = &self.params.hydraulics;
        let c = &self.c;
        let gh = lin.gh;
        let a = 1.0 / gh;
        let mut k = [0.0; N_STATES];
        // The stiff core in pressure-like unknowns κ = β·k_w: each node's row times
        // its volume is the Euler step's with h = γh and the net flow V·r_w; the rod
        // row's impulse γh·(m·r_v − γh·k_stop·r_s), and k_s = γh·(r_s + k_v).
        let q: [f64; PRESSURES] = core::array::from_fn(|i| lin.volume_m3[i] * r[i]);
        let impulse = gh * (c.mass * r[5] - gh * lin.e.stop_stiffness * r[4]);
        let kappa = self.solve_core_rows(gh, &lin.e, q, impulse);
        for i in 0..PRESSURES {
            k[i] = kappa[i] / lin.beta[i];
        }
        k[5] = kappa[4];
        k[4] = gh * (r[4] + k[5]);
        // The spools' lags ẋ = v, v̇ = ω²(u − x) − 2ζω·v, exactly.
        for (i, v) in [(6, &hp.main_valve), (8, &hp.aux_valve)] {
            let (w, z) = (v.spool_natural_frequency_rad_per_s, v.spool_damping_ratio);
            let b = a + 2.0 * z * w;
            let det = a * b + w * w;
            k[i] = (b * r[i] + r[i + 1]) / det;
            k[i + 1] = (a * r[i + 1] - w * w * r[i]) / det;
        }
        // The shut-off lags ċ = (u − c)/τ.
        let tau = hp.shutoff_time_constant_s;
        k[10] = r[10] / (a + 1.0 / tau);
        k[11] = r[11] / (a + 1.0 / tau);
        // The aux motor, implicit in its back-EMF (J·ω̇ = k·(V − k·ω)·g − T, g the
        // circuit's conductance, 0 when it is open).
        k[12] = if self.fx.stalled {
            0.0
        } else {
            r[12] / (a + c.motor_k * c.motor_k * lin.motor_conductance_s / hp.aux_motor_inertia_kg_m2)
        };
        // The reservoir and the vehicle: explicit.
        for i in 13..N_STATES {
            k[i] = gh * r[i];
        }
        k
    }

    /// The oil ledger and the outputs' flows over a Rosenbrock step: the boundary
    /// flows by the trapezoid of their values at the step's ends (`e0`, `e1`), the
    /// compressed volume `compressed_m3` as the caller found it, the displaced as the
    /// piston areas times the rod's travel `ds_m`. It closes to the trapezoid's
    /// O(h³) per step, not to round-off as the Euler step's does.
    fn book_rosenbrock(
        &mut self,
        h: f64,
        e0: &Eval,
        e1: &Eval,
        compressed_m3: f64,
        ds_m: f64,
        u: &PlantInputs,
    ) {
        let (aa, ab) = (self.c.area_a, self.c.area_b);
        let none = super::CoreIncrement {
            p: 0.0,
            x: 0.0,
            a: 0.0,
            b: 0.0,
            v: 0.0,
            s: 0.0,
        };
        let (f0, f1) = (FlowsAfter::of(e0, &none), FlowsAfter::of(e1, &none));
        let mean = |a: f64, b: f64| 0.5 * h * (a + b);
        let lg = &mut self.ledger;
        lg.main_pumped_m3 += mean(f0.pump, f1.pump);
        lg.aux_pumped_m3 += mean(f0.xp, f1.xp);
        lg.tank_return_m3 += mean(f0.tank(), f1.tank());
        lg.leak_m3 += mean(f0.leak(), f1.leak());
        lg.reservoir_return_m3 += mean(f0.reservoir_return(), f1.reservoir_return());
        lg.compressed_m3 += compressed_m3;
        lg.displaced_m3 += (aa - ab) * ds_m;
        lg.swept_a_m3 += aa * ds_m;
        let motor_current = if self.fx.stalled {
            self.c.armature_current_a(u, 0.0)
        } else {
            e1.motor_current
        };
        self.last = LastFlows {
            pump: f1.pump,
            relief: f1.relief,
            into_a: f1.net_into_a(),
            into_b: f1.net_into_b(),
            tank: f1.tank(),
            unloading: f1.pt,
            leak: f1.leak(),
            aux_pump: f1.xp,
            motor_current,
        };
    }
}

/// The integration variables of the plant's state array `y` (the pressures as
/// stored volume).
fn stored(beta0: f64, y: &Z) -> Z {
    with_pressures(y, |p| stored_per_volume(beta0, p))
}

/// The plant's state array of integration variables `z` (the pressures back from
/// stored volume).
fn unstored(beta0: f64, z: &Z) -> Z {
    with_pressures(z, |w| pressure_from_stored(beta0, w))
}

/// `v` with `f` applied to its first [`PRESSURES`] entries.
fn with_pressures(v: &Z, f: impl Fn(f64) -> f64) -> Z {
    core::array::from_fn(|i| if i < PRESSURES { f(v[i]) } else { v[i] })
}
