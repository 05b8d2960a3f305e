//! Error-controlled integration of the plant (issue 17): the plant's own linearly
//! implicit Euler step ([`Plant::step`], L-stable on the stiff oil volumes at any step)
//! with Richardson extrapolation. Each trial step of size h is taken once whole and
//! once as two halves; their difference estimates the local error of the halves
//! (Euler's local error is O(h²), so the two differ by ≈ C·h²/2), and
//! 2·(halves) − (whole) is a second-order result, which is kept (local extrapolation).
//! This is the first column of the extrapolated linearly implicit Euler method of
//! Deuflhard's SEULEX (Hairer & Wanner, *Solving ODEs II*, IV.9): the extrapolated
//! step keeps the stability of the implicit Euler (its amplification
//! 2·R(z/2)² − R(z), R(z) = 1/(1 − z), tends to 0 as z → −∞), so the steps follow the
//! dynamics, from [`AdaptiveTolerances::min_step_s`] in a valve transient to
//! [`AdaptiveTolerances::max_step_s`] when the oil has settled.
//!
//! The step controller: accept when the error norm (max over the states of
//! |halves − whole| / (atol + rtol·|y|)) is ≤ 1, then h_new = h·clamp(0.9·err^(−1/2),
//! 0.2, 4); reject otherwise and retry with h_new. A trial in which a spool enters or
//! leaves its overlap is cut as well (to a quarter, down to the smallest step): the
//! step holds the valve areas of its start, so the edge's opening inside the step is
//! late by up to the step, in the whole and the halves alike, where the estimate cannot
//! see it (docs/performance.md, "Adaptive plant solver"); so is one in which the rod
//! meets or leaves a cylinder end stop, whose spring and damper the step likewise
//! takes from its start, or in which the flow control valve starts or stops holding
//! a path's flow, or a relief valve cracks or closes (docs/performance.md,
//! "Generated runs"). A discontinuity in the inputs (an
//! armature picks up or releases, the engine or the motor voltage changes, the vehicle
//! speed jumps) restarts the controller at [`AdaptiveTolerances::restart_step_s`], so the
//! switching transient is not first met with a long step.
//!
//! The continuous states are extrapolated; the oil ledger ([`Plant::volumes`]) and the
//! outputs' flows are those of the two half steps (so the ledger closes to the
//! extrapolation's O(h²), not to round-off as in the fixed step).
//!
//! A second method, [`AdaptiveMethod::Ros34pw2`], takes each step as an order-3
//! Rosenbrock-W step with an order-2 estimate (`plant_rosenbrock.rs`), under the same
//! controller (h_new ∝ err^(−1/3)), spool-edge cuts, cavitation cap and restarts: on
//! the plant alone 3.6× closer to a fine run than the pair at the same tolerance, and
//! within 25 % of the pair's time at the same accuracy (docs/performance.md, "A
//! third-order step"); the co-simulation keeps the pair.

use crate::plant::fast::sqrt;
use crate::plant::rosenbrock::{Tableau, ROS34PW2};
use crate::plant::{Armatures, Plant, PlantInputs, PlantSnapshot, PlantState, N_STATES};

/// Tolerances and step limits of the adaptive plant integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveTolerances {
    /// Relative tolerance of each state's local error per step. Default 1e-3
    /// (assumed): on the plant benchmark's 10 s turn it keeps the wheel-angle trace
    /// within 1.6e-4 of its peak from a 1e-5 s fixed-step run, better than the fixed
    /// 1e-4 s step's 1.1e-3 (test `adaptive_turn_matches_a_fine_fixed_step_with_fewer_steps`);
    /// a tenth of it costs 1.6× the steps for no gain there, 3e-3 breaks the 1 % bound.
    pub rtol: f64,
    /// Factor on the absolute tolerances [`ABS_TOL`] (one per state, in its unit).
    /// Default 1.
    pub atol_scale: f64,
    /// Smallest step, s: a step this small is accepted whatever its error. Default
    /// 5e-5 s, half the fixed step (docs/plant.md: 1e-4 s resolves every plant
    /// dynamic; the issue asks for ≈ 0.05 ms in transients).
    pub min_step_s: f64,
    /// Largest step, s. Default 0.02 s: the fastest lag left when the oil has settled
    /// is the spool's (ω = 150 rad/s, 6.7 ms), which the exact lag update handles at
    /// any step; 20 ms keeps the vehicle path's arc chord within its accuracy at
    /// 10 km/h (0.06 m of travel per step).
    pub max_step_s: f64,
    /// Step taken after a discontinuity in the inputs, s. Default 1e-4 s, the fixed
    /// step: what resolves a switching transient from its start.
    pub restart_step_s: f64,
    /// Largest step while a cylinder chamber cavitates (its gauge pressure below 0 at
    /// either end of the step), s. Default 5e-4 s, half the co-simulation's logic
    /// tick (1 ms, the longest step outside a quiet stretch). The cavity's collapse
    /// is a jump of the chamber's stiffness by 10⁴ ([`crate::components::bulk_modulus`]) that the
    /// error estimate does not see coming over a long step: returning from the end
    /// stop at 5.4 km/h with the limit sensor blind, the rod overruns the oil and
    /// chamber B stands at vacuum for 0.2 s; with longer steps there the return ran
    /// 5 % slow, 2.7 % of the peak angle off the reference at rtol 3e-3 (0.11 % with
    /// the cap; test `a_return_from_the_end_stop_through_a_cavity_stays_on_the_reference`,
    /// sbs-sim). On the plant benchmark's turn in 50 ms windows the cap takes the
    /// extrapolated Euler step at rtol 3e-3 from 1.6e-2 of the peak angle off a fine
    /// run to 1.9e-4 (its right turn's cavitating reversal), in fewer steps. Half the
    /// tick since the generated runs of sbs-sim's accuracy test: with hose B burst,
    /// chamber A cavitates and refills every few milliseconds as the rod surges at the
    /// start of a turn, and at 1 ms the wheels fell 0.02° behind and a P1 edge came
    /// 13 ms late (docs/performance.md, "Generated runs"); mixed-60s takes 0.2 % more
    /// plant evaluations for it, the benchmark turn none.
    pub cavitating_max_step_s: f64,
    /// The method of each step. Default [`AdaptiveMethod::Richardson`].
    pub method: AdaptiveMethod,
}

/// The adaptive integrator's method of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AdaptiveMethod {
    /// The plant's linearly implicit Euler step taken whole and as two halves, the
    /// halves extrapolated (order 2, the estimate of order 1; the module's doc):
    /// three plant steps per trial.
    #[default]
    Richardson,
    /// ROS34PW2, the order-3 Rosenbrock-W step with its order-2 estimate
    /// (`plant_rosenbrock.rs`; order 3 with the plant's block Jacobian): five
    /// evaluations per trial (four stages' and the end's, for the outputs and the
    /// ledger). On the plant alone it keeps the benchmark turn within 6.9e-5 of a
    /// 1e-5 s run in 32 % fewer steps than the pair, which is 1.7e-4 off at the same
    /// tolerance (test `the_rosenbrock_method_follows_the_turn_in_fewer_steps_and_keeps_the_oil_ledger`);
    /// at the same accuracy the two cost about the same. Not the co-simulation's:
    /// its rows between two accepted states are read on the line through them,
    /// whose own O(h²) error bounds the steps as the Euler estimate does
    /// (docs/performance.md, "A third-order step").
    Ros34pw2,
}

impl Default for AdaptiveTolerances {
    fn default() -> Self {
        Self {
            rtol: 1e-3,
            atol_scale: 1.0,
            min_step_s: 5e-5,
            max_step_s: 0.02,
            restart_step_s: 1e-4,
            cavitating_max_step_s: 5e-4,
            method: AdaptiveMethod::Richardson,
        }
    }
}

/// Absolute tolerance of each state of [`PlantState::to_array`] at
/// `atol_scale = 1`, in its unit: pressures 1000 Pa (10 mbar, 1e-4 of the relief
/// setting), rod 10 µm and 0.1 mm/s (1e-3 of its full speed), spools 1e-4 of their
/// travel and 0.01 /s, shut-off closures 1e-4, motor 0.1 rad/s, reservoir 10 mm³,
/// vehicle 1 mm and 1e-5 rad. Each is below what a trace or summary prints to
/// (assumed scales, not from a source; a tenth of them costs 1.6× the steps on the
/// plant benchmark's turn for no gain in its wheel-angle trace).
pub const ABS_TOL: [f64; N_STATES] = [
    1e3, 1e3, 1e3, 1e3, 1e-5, 1e-4, 1e-4, 1e-2, 1e-4, 1e-2, 1e-4, 1e-4, 1e-1, 1e-8, 1e-3, 1e-3, 1e-5,
];

/// Indices in [`PlantState::to_array`] of the pump's and the auxiliary pump's
/// pressure, of chambers A and B, the rod's position, the main and the aux spool
/// (what [`Edges::between`] reads).
const PUMP_PA: usize = 0;
const AUX_PA: usize = 1;
const CHAMBER_A_PA: usize = 2;
const CHAMBER_B_PA: usize = 3;
const ROD_M: usize = 4;
const MAIN_SPOOL: usize = 6;
const AUX_SPOOL: usize = 8;
/// Index of the vehicle's x in [`PlantState::to_array`], and of its y.
const X_M: usize = 14;
const Y_M: usize = 15;
/// Index of the vehicle's heading.
const HEADING: usize = 16;

/// Largest change of the vehicle speed between two calls that is not a jump, m/s:
/// 0.1 m/s (0.36 km/h). A scenario's speed ramp sampled at the co-simulation's 1 ms
/// ticks changes by about 1e-3 m/s per tick (10 km/h over 3 s: 9.3e-4 m/s), and in its
/// 50 ms pieces inside a quiet stretch by 0.046 m/s (a ramp of up to 2 m/s² stays
/// below 0.1), where a restart at the smallest step at every change would take a dozen
/// plant steps each for nothing; a step change of the speed (a scenario that sets it
/// at once) is far above it.
pub const SPEED_JUMP_M_PER_S: f64 = 0.1;

/// What the adaptive integrator did so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AdaptiveStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected trial steps (error above tolerance).
    pub rejected: u64,
    /// Plant steps evaluated (three per trial: the whole and two halves).
    pub plant_steps: u64,
    /// Restarts at a discontinuity of the inputs.
    pub restarts: u64,
    /// Trial steps cut because a kink of the plant lay inside them: a spool entered
    /// or left its overlap, the rod met or left an end stop, the flow control valve
    /// started or stopped holding a path's flow, a relief cracked or closed (the
    /// module's doc).
    pub edge_cuts: u64,
}

/// The adaptive integrator's memory between calls: the next step size, the inputs
/// of the last call (to see a discontinuity), and its counters.
#[derive(Clone, Copy, Debug)]
pub struct Adaptive {
    tol: AdaptiveTolerances,
    h_next_s: f64,
    last_inputs: Option<((Armatures, [u64; 4]), f64)>,
    stats: AdaptiveStats,
}

impl Adaptive {
    /// An integrator with these tolerances; its first step is the restart step.
    pub fn new(tol: AdaptiveTolerances) -> Self {
        Self {
            tol,
            h_next_s: tol.restart_step_s,
            last_inputs: None,
            stats: AdaptiveStats::default(),
        }
    }

    /// The tolerances.
    pub fn tolerances(&self) -> &AdaptiveTolerances {
        &self.tol
    }

    /// The counters so far.
    pub fn stats(&self) -> &AdaptiveStats {
        &self.stats
    }

    /// Go back to `earlier` (a copy of this integrator taken before), keeping this
    /// one's counters: the step size and the inputs it had then, for a caller that
    /// puts the plant back to that moment too (the co-simulation's quiet stretches),
    /// with the work done since still counted.
    pub fn rewind_to(&mut self, earlier: &Adaptive) {
        let stats = self.stats;
        *self = *earlier;
        self.stats = stats;
    }

    /// Make `h_s` the next trial's step (clamped to the smallest and largest step): a
    /// caller that puts the plant back to one of its accepted states gives the step
    /// accepted from there.
    pub fn set_next_step_s(&mut self, h_s: f64) {
        if h_s.is_finite() && h_s > 0.0 {
            self.h_next_s = h_s.clamp(self.tol.min_step_s, self.tol.max_step_s);
        }
    }

    /// The step the next trial will take, s (before it is cut to the interval).
    pub fn next_step_s(&self) -> f64 {
        self.h_next_s
    }

    /// Advance `plant` by `duration_s` with `u` held, in error-controlled steps;
    /// returns the steps accepted. A non-positive or non-finite duration does nothing.
    pub fn advance(&mut self, plant: &mut Plant, duration_s: f64, u: &PlantInputs) -> u32 {
        self.advance_observed(plant, duration_s, u, |_| {})
    }

    /// [`Adaptive::advance`], calling `on_step` with the plant after each accepted
    /// step (its state and [`Plant::outputs`] at the step's end): the integrator's
    /// states, from which a caller interpolates output samples between steps that
    /// span many of its ticks (the co-simulation's quiet stretches, issue 17 item 4).
    pub fn advance_observed(
        &mut self,
        plant: &mut Plant,
        duration_s: f64,
        u: &PlantInputs,
        mut on_step: impl FnMut(&Plant),
    ) -> u32 {
        self.advance_until(plant, duration_s, u, |p, _| {
            on_step(p);
            true
        })
        .0
    }

    /// [`Adaptive::advance_observed`] that stops after the first accepted step at
    /// which `on_step` returns false (a caller that watches for an event in the
    /// states: the co-simulation's photo-sensor edges); returns the steps accepted and
    /// whether it stopped there, before the interval's end. `on_step` also gets the
    /// plant's snapshot at the step's start (taken for the trial anyway): what a
    /// caller that finds its event inside the step resumes from, without a snapshot
    /// of its own at every step.
    pub fn advance_until(
        &mut self,
        plant: &mut Plant,
        duration_s: f64,
        u: &PlantInputs,
        on_step: impl FnMut(&Plant, &PlantSnapshot) -> bool,
    ) -> (u32, bool) {
        self.advance_until_ramping(plant, duration_s, u, 0.0, on_step)
    }

    /// [`Adaptive::advance_until`] with the vehicle speed ramping at
    /// `speed_rate_m_per_s2` from `u`'s at the plant's present time: each trial step
    /// takes the speed at its middle (the distance driven over a linear ramp exact,
    /// and the road load within half a step of the ramp), where a caller that holds
    /// the speed per piece of a ramp would leave the plant's response to it a
    /// staircase. At a rate of 0 it is [`Adaptive::advance_until`], bit for bit.
    pub fn advance_until_ramping(
        &mut self,
        plant: &mut Plant,
        duration_s: f64,
        u: &PlantInputs,
        speed_rate_m_per_s2: f64,
        mut on_step: impl FnMut(&Plant, &PlantSnapshot) -> bool,
    ) -> (u32, bool) {
        if !(duration_s > 0.0 && duration_s.is_finite()) {
            return (0, false);
        }
        self.note_inputs(plant, u);
        let t_start = plant.time_s();
        let t_end = t_start + duration_s;
        let mut accepted = 0;
        loop {
            let left = t_end - plant.time_s();
            // Within a millionth of the smallest step of the end: there.
            if left <= 1e-6 * self.tol.min_step_s {
                break;
            }
            let mut h = self.h_next_s.min(self.tol.max_step_s);
            // Do not leave a sliver: stretch to the end if within 10 % of it.
            let last = h >= 0.9 * left;
            if last {
                h = left;
            }
            let start = plant.snapshot();
            let ramped;
            let u_step = if speed_rate_m_per_s2 == 0.0 {
                u
            } else {
                ramped = PlantInputs {
                    vehicle_speed_m_per_s: u.vehicle_speed_m_per_s
                        + speed_rate_m_per_s2 * (plant.time_s() - t_start + 0.5 * h),
                    ..*u
                };
                &ramped
            };
            let (ok, h_new) = match self.tol.method {
                AdaptiveMethod::Richardson => self.trial(plant, h, u_step, &start),
                AdaptiveMethod::Ros34pw2 => self.trial_rosenbrock(&ROS34PW2, plant, h, u_step, &start),
            };
            match ok {
                true => {
                    accepted += 1;
                    self.stats.steps += 1;
                    let go_on = on_step(plant, &start);
                    // A step cut to the interval's end does not shrink the next.
                    self.h_next_s = if last { h_new.max(self.h_next_s) } else { h_new };
                    if last {
                        break;
                    }
                    if !go_on {
                        return (accepted, true);
                    }
                }
                false => {
                    self.stats.rejected += 1;
                    self.h_next_s = h_new;
                }
            }
        }
        (accepted, false)
    }

    /// Restart at a small step if the inputs jumped since the last call: an armature
    /// would change (the latch, [`Plant::armatures_after`]), the engine speed, the
    /// aux motor's drive (voltage, source resistance, circuit) differ, or the vehicle speed differs by more than
    /// [`SPEED_JUMP_M_PER_S`] (less is a speed ramp sampled at the caller's ticks,
    /// which the error control follows without a restart).
    fn note_inputs(&mut self, plant: &Plant, u: &PlantInputs) {
        let key = (
            plant.armatures_after(u),
            [
                u.engine_speed_rpm.to_bits(),
                u.aux_motor_voltage_v.to_bits(),
                u.aux_motor_source_resistance_ohm.to_bits(),
                u64::from(u.aux_motor_circuit_open),
            ],
        );
        let speed = u.vehicle_speed_m_per_s;
        let changed = match self.last_inputs {
            Some((k, last_speed)) => {
                let jumped = match (speed - last_speed).abs() {
                    d if d <= SPEED_JUMP_M_PER_S => false,
                    // more, or not a number
                    _ => true,
                };
                k != key || jumped
            }
            None => true,
        } || key.0 != *plant.armatures();
        if changed {
            self.h_next_s = self.h_next_s.min(self.tol.restart_step_s);
            self.stats.restarts += 1;
        }
        self.last_inputs = Some((key, speed));
    }

    /// One trial step of `h` from `start`, the plant's snapshot now: `plant` advanced
    /// to the extrapolated state if accepted (true), left as it was if not; and the
    /// step to try next.
    fn trial(&mut self, plant: &mut Plant, h: f64, u: &PlantInputs, start: &PlantSnapshot) -> (bool, f64) {
        // All three steps in place, from one copy of what a step changes (not the
        // whole plant, whose parameters never change): the whole step, back to the
        // start, the two halves; back to the start again if the trial is rejected.
        // The plant's step constants for h and h/2 stay in its two slots across
        // the trials, computed once per step size.
        // The whole step and the first half share the evaluation at the start.
        let y0 = plant.state().to_array();
        let y1 = plant.step_whole_and_first_half(h, u, start);
        let halves = plant;
        let mid_m = halves.state().vehicle.position_m();
        halves.step(0.5 * h, u);
        self.stats.plant_steps += 3;
        let y2 = halves.state().to_array();
        // the estimate is the halves' difference from the whole, and the kept state
        // the halves extrapolated by it
        let (mut d, mut y, mut finite) = ([0.0; N_STATES], y2, true);
        for k in 0..N_STATES {
            d[k] = y2[k] - y1[k];
            y[k] = y2[k] + d[k];
            finite &= y[k].is_finite();
        }
        let err = self.error_norm(&y0, &y2, &d);
        // The path's bow: the vehicle's arc is integrated exactly, so the estimate
        // above is zero for x and y however long the step, but a caller that reads
        // rows between accepted states on the chord (the co-simulation's quiet
        // stretches) is off the arc by the bow at the step's middle, v²·κ·h²/8. It is
        // held to the positions' absolute tolerance like an error (it grows as h², as
        // the estimate does, so the same controller serves). The bow is a distance, so
        // its length is what is held (x's tolerance, which is y's).
        let bow = (
            mid_m.0 - 0.5 * (y0[X_M] + y[X_M]),
            mid_m.1 - 0.5 * (y0[Y_M] + y[Y_M]),
        );
        let err = self.with_bow(err, sqrt(bow.0 * bow.0 + bow.1 * bow.1));
        let edges = Edges::between(halves, &y0, &y2);
        match self.verdict(h, err, 2, finite, edges) {
            Verdict::Reject(h_next) => {
                halves.restore(start);
                (false, h_next)
            }
            // The extrapolation cannot be used even at the smallest step: keep the
            // two half steps as they are (if those are not finite either, the plant
            // diverged, and the caller's sanity check stops the run).
            Verdict::KeepAtFloor => (true, self.tol.min_step_s),
            Verdict::Accept(h_new) => {
                let mut st = PlantState::from_array(&y);
                // Quantities that cannot go below zero stay there (the extrapolation
                // of a draining reservoir or a closing valve may overshoot by
                // round-off).
                st.secondary_reservoir_m3 = st.secondary_reservoir_m3.max(0.0);
                st.v1_closure = st.v1_closure.clamp(0.0, 1.0);
                st.v2_closure = st.v2_closure.clamp(0.0, 1.0);
                halves.set_state(st);
                (true, h_new)
            }
        }
    }

    /// One Rosenbrock trial step of `h` from `start` with `method`
    /// ([`AdaptiveMethod::Ros34pw2`]), counted as its [`Tableau::evaluations`]
    /// plant evaluations: `plant` at the step's end if accepted (true),
    /// back at `start` if not; and the step to try next. The estimate is of order 2
    /// (h_new ∝ err^(−1/3)); the path's bow is the chord's, L·|Δψ|/8 (no middle
    /// state here), held as in [`Self::trial`].
    fn trial_rosenbrock(
        &mut self,
        method: &Tableau,
        plant: &mut Plant,
        h: f64,
        u: &PlantInputs,
        start: &PlantSnapshot,
    ) -> (bool, f64) {
        let y0 = plant.state().to_array();
        let estimate = plant.step_rosenbrock(method, h, u);
        self.stats.plant_steps += method.evaluations();
        let y1 = plant.state().to_array();
        let finite = y1.iter().chain(&estimate).all(|v| v.is_finite());
        let err = self.error_norm(&y0, &y1, &estimate);
        let (dx, dy) = (y1[X_M] - y0[X_M], y1[Y_M] - y0[Y_M]);
        let err = self.with_bow(
            err,
            sqrt(dx * dx + dy * dy) * libm::fabs(y1[HEADING] - y0[HEADING]) / 8.0,
        );
        let edges = Edges::between(plant, &y0, &y1);
        match self.verdict(h, err, 3, finite, edges) {
            Verdict::Reject(h_next) => {
                plant.restore(start);
                (false, h_next)
            }
            // nothing else to keep: a plant not finite at the smallest step has
            // diverged, and the caller's sanity check stops the run
            Verdict::KeepAtFloor => (true, self.tol.min_step_s),
            Verdict::Accept(h_new) => (true, h_new),
        }
    }

    /// The error norm of a trial from `y0` to `y1` with the local error `estimate`:
    /// max over the states of |estimate| / (atol + rtol·max(|y0|, |y1|)). A NaN in
    /// `estimate` is passed over; the callers reject a trial whose numbers are not
    /// finite without judging it on the norm.
    fn error_norm(&self, y0: &[f64; N_STATES], y1: &[f64; N_STATES], estimate: &[f64; N_STATES]) -> f64 {
        let mut err = 0.0f64;
        for k in 0..N_STATES {
            let scale = self.tol.atol_scale * ABS_TOL[k] + self.tol.rtol * greater(y0[k].abs(), y1[k].abs());
            err = greater(estimate[k].abs() / scale, err);
        }
        err
    }

    /// The error norm `err` with the path's bow `bow_m`, m, held to the positions'
    /// absolute tolerance ([`Self::trial`]).
    fn with_bow(&self, err: f64, bow_m: f64) -> f64 {
        greater(bow_m / (self.tol.atol_scale * ABS_TOL[X_M]), err)
    }

    /// What becomes of a trial of `h` with error norm `err` (of an estimate whose
    /// error grows as h^`order`, 2 or 3), all of its numbers `finite` or not, and what
    /// it crossed ([`Edges`]).
    fn verdict(&mut self, h: f64, err: f64, order: u8, finite: bool, edges: Edges) -> Verdict {
        let factor = if err > 0.0 {
            let shrink = match order {
                2 => libm::sqrt(err),
                _ => libm::cbrt(err),
            };
            (0.9 / shrink).clamp(0.2, 4.0)
        } else {
            4.0
        };
        let h_new = (h * factor).clamp(self.tol.min_step_s, self.tol.max_step_s);
        // At the smallest step, or stretched from it to the interval's end (by up to
        // 1/0.9, see `advance`): no smaller step will be tried.
        let at_floor = h <= self.tol.min_step_s / 0.9 * (1.0 + 1e-9);
        if edges.kink && !at_floor {
            self.stats.edge_cuts += 1;
            return Verdict::Reject((0.25 * h).max(self.tol.min_step_s));
        }
        let cap = self.tol.cavitating_max_step_s.max(self.tol.min_step_s);
        // A chamber cavitates at an end of a step longer than the cap (or than the
        // cap stretched to the interval's end, by up to 1/0.9 as `advance` does, which
        // a retry at the cap would take again): that step again at the cap.
        if edges.cavitating && h > cap / 0.9 * (1.0 + 1e-9) && !at_floor {
            return Verdict::Reject(cap);
        }
        if !finite && at_floor {
            return Verdict::KeepAtFloor;
        }
        if !finite || (err > 1.0 && !at_floor) {
            return Verdict::Reject(if finite { h_new } else { self.tol.min_step_s });
        }
        Verdict::Accept(if edges.cavitating { h_new.min(cap) } else { h_new })
    }
}

/// The larger of `a` and `b` by a plain compare (`b` if either is NaN): the error
/// norm's maximum without `f64::max`, whose NaN rule costs a compare and a blend per
/// use (callgrind: the trial's norm loop went from 336 k to 120 k instructions of
/// the 10 s turn's 6.3 M).
#[inline(always)]
fn greater(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// What a trial step crossed between its states `y0` and `y1`.
#[derive(Clone, Copy)]
struct Edges {
    /// A kink of the plant lies inside the step: a spool entered or left its overlap
    /// (its edges open or close), the rod met or left an end stop (its position
    /// crossed the half stroke: the stop's spring and damper take hold or let go), or
    /// the drop across the P→A or P→B path crossed the flow control valve's
    /// saturation (`Plant::flow_control_saturation_pa`: the flow held at the setting
    /// on one side, an orifice's on the other), or the pump's or the auxiliary pump's
    /// pressure crossed its relief valve's cracking pressure (no flow below, a
    /// conductance above: at the pump's start-up, a 3.4 ms step across it at rtol
    /// 5e-3 overshot the reference by 7 bar). The Euler step takes the areas, the
    /// stop and the flow's slope from its start (the halves miss the same part of it
    /// as the whole, so the error estimate cannot see it) and a Rosenbrock stage sees
    /// the kink only where its points fall: such a step is cut until it is at the
    /// smallest step ([`Adaptive::verdict`]). A step may also jump a band whole (the
    /// drop from +30 to −9 bar over a ±6.3 bar saturation in one 10 ms step), which
    /// counts as crossing it. Found by the generated runs of sbs-sim's accuracy test
    /// (docs/performance.md, "Generated runs"): pressed into the end stop, chamber A
    /// overshot the reference by 3–4 % of the peak pressure in a 10 ms step across
    /// the saturation; and in `p1-blind-to-the-stop` the run with quiet stretches
    /// went from 0.110 % of the peak angle and 4.1 % of the peak pressure off the
    /// reference to 0.007 % and 0.6 % with the stop's contact cut.
    kink: bool,
    /// A cylinder chamber cavitates (gauge pressure below 0) at either end:
    /// [`AdaptiveTolerances::cavitating_max_step_s`].
    cavitating: bool,
}

impl Edges {
    fn between(plant: &Plant, y0: &[f64; N_STATES], y1: &[f64; N_STATES]) -> Self {
        let hp = &plant.params().hydraulics;
        // whether x went from one of the three parts of the line that ±band cuts it
        // into to another (a step may jump the band whole)
        let part = |x: f64, band: f64| (x > band) as i8 - (x < -band) as i8;
        let crosses = |x0: f64, x1: f64, band: f64| part(x0, band) != part(x1, band);
        let (sat_a_pa, sat_b_pa) = plant.flow_control_saturation_pa();
        // the drop from P to a chamber, and a pressure above its relief's cracking
        let drop = |y: &[f64; N_STATES], k: usize| y[PUMP_PA] - y[k];
        let (relief, aux_relief) = (hp.relief_pressure_pa, hp.aux_relief_pressure_pa);
        Self {
            kink: crosses(y0[MAIN_SPOOL], y1[MAIN_SPOOL], hp.main_valve.overlap_fraction)
                || crosses(y0[AUX_SPOOL], y1[AUX_SPOOL], hp.aux_valve.overlap_fraction)
                || crosses(y0[ROD_M], y1[ROD_M], hp.cylinder_half_stroke_m)
                || crosses(drop(y0, CHAMBER_A_PA), drop(y1, CHAMBER_A_PA), sat_a_pa)
                || crosses(drop(y0, CHAMBER_B_PA), drop(y1, CHAMBER_B_PA), sat_b_pa)
                || crosses(y0[PUMP_PA] - relief, y1[PUMP_PA] - relief, 0.0)
                || crosses(y0[AUX_PA] - aux_relief, y1[AUX_PA] - aux_relief, 0.0),
            cavitating: [y0, y1]
                .iter()
                .any(|y| y[CHAMBER_A_PA] < 0.0 || y[CHAMBER_B_PA] < 0.0),
        }
    }
}

/// What becomes of a trial step ([`Adaptive::verdict`]).
enum Verdict {
    /// Keep its end; the next step's size, s.
    Accept(f64),
    /// Back to its start; the size to retry with, s.
    Reject(f64),
    /// Not finite at the smallest step: keep what the plant holds.
    KeepAtFloor,
}

#[cfg(test)]
#[path = "adaptive_tests.rs"]
mod tests;
