//! What a run records (issue 17 item 4: "interpolate output samples from the
//! integrator's states when asked for them"): the rows of the logic ticks stepped one
//! by one, and for each stretch of ticks the plant ran ahead of the controller
//! ([`crate::system::System::run`], "Quiet stretches") only what its rows are made of
//! — the integrator's accepted states, the row's fields that held over it, and the
//! coil windings' state and voltages to replay their currents. The rows of such a
//! stretch are made when they are read ([`Recording::for_each_row`]): each tick's
//! plant outputs interpolated linearly between the two accepted states around it, the
//! windings stepped tick by tick as the machine stepped them (tests
//! `a_chunk_s_rows_interpolate_its_states_and_replay_its_windings`, and
//! `a_recording_ending_in_a_stretch_reads_back_the_system_s_own_last_row` in
//! tests/quiet_skip.rs), at a fraction of the memory; a run that only needs its
//! summary never makes them: its summary is made from the states themselves, each
//! interval between two of them at the cost of its ends
//! ([`Recording::summarize_into`]).

use crate::lever::LeverTimeline;
use crate::scenario::Speed;
use crate::trace::{SummaryBuilder, TraceRow};
use sbs_control::{Coil, COILS};
use sbs_hydraulics::plant::PlantOutputs;
use sbs_machine::winding::{step_unsettled, Winding};

/// One chunk of ticks the plant ran ahead of the controller: ticks `c0`..`c1` (their
/// controller steps skipped), rows `c0 + 1`..=`c1`.
#[derive(Debug, Clone)]
pub(crate) struct AheadChunk {
    /// The chunk's first tick.
    pub c0: u64,
    /// The tick it ends at (its last row's).
    pub c1: u64,
    /// Logic step, s.
    pub dt_s: f64,
    /// The integrator's accepted states the rows read, (plant time, the outputs a
    /// row reads), from the one at tick `c0` (at plant time `samples[0].0`) to the one
    /// at tick `c1` (the last).
    pub samples: Vec<(f64, RowOutputs)>,
    /// The row's fields that held over the chunk (lever, contactors, supply, lamp,
    /// diagnostics), as at tick `c0`.
    pub template: TraceRow,
    /// Whether the machine fits the auxiliary motor (the `aux_motor_on` column).
    pub motor_fitted: bool,
    /// The coil windings before tick `c0`'s drive; `None` when every one is at the
    /// fixed point of its update (the rows keep the template's currents), as in most
    /// chunks: so most keep no copy of them.
    pub windings: Option<Box<[Option<Winding>; COILS]>>,
    /// The voltage across each winding over every tick of the chunk, V.
    pub voltages_v: [f64; COILS],
    /// The lever may move inside the chunk (without changing a switch contact): its
    /// rows read it from the run's lever timeline ([`Recording`]), as the ticks sensed
    /// it; otherwise it stands where the template has it.
    pub lever_moves: bool,
    /// The push-button spring, N/m (the driver's power on a moving lever).
    pub spring_n_per_m: f64,
}

/// A stretch of the record.
#[derive(Debug, Clone)]
enum Segment {
    /// Rows of ticks stepped one by one (or fast-forwarded with their rows made).
    Rows(Vec<TraceRow>),
    /// A chunk the plant ran ahead, its rows made when read.
    Ahead(Box<AheadChunk>),
}

/// A run's record, row 0 (t = 0) to the last tick.
#[derive(Debug, Clone)]
pub struct Recording {
    segments: Vec<Segment>,
    /// The scenario's vehicle speed over time (the `speed_kmh` column of the chunks).
    speed: Speed,
    /// The lever over time (the `lever_travel_mm` and `driver_power_w` columns of the
    /// chunks in which it moves).
    lever: LeverTimeline,
    rows: usize,
}

/// The two accepted states of `samples` (in time order) around plant time `t_s` and
/// the weight of the later one, found from `*cursor` on (so a walk in time order
/// costs one comparison per sample); `None` at or past the last state.
fn bracket<'a, T>(samples: &'a [(f64, T)], cursor: &mut usize, t_s: f64) -> Option<(&'a T, &'a T, f64)> {
    let last = samples.len() - 1;
    while *cursor < last && samples[*cursor + 1].0 <= t_s {
        *cursor += 1;
    }
    if *cursor >= last {
        return None;
    }
    let ((ta, a), (tb, b)) = (&samples[*cursor], &samples[*cursor + 1]);
    Some((a, b, ((t_s - ta) / (tb - ta)).clamp(0.0, 1.0)))
}

/// The plant's outputs at plant time `t_s`, interpolated linearly between the two
/// accepted states of `samples` (in time order) around it, found from `*cursor` on
/// (so a walk in time order costs one comparison per sample); a quantity equal at
/// both ends is taken as it is (an infinite turning radius stays infinite), the
/// ring's in-front flags are the earlier state's. The last state when `t_s` is at or
/// past it.
pub(crate) fn interpolate_from(
    samples: &[(f64, PlantOutputs)],
    cursor: &mut usize,
    t_s: f64,
) -> PlantOutputs {
    match bracket(samples, cursor, t_s) {
        Some((a, b, w)) => lerp_outputs(a, b, w, t_s),
        None => samples[samples.len() - 1].1,
    }
}

/// The ring position at plant time `t_s`, interpolated as [`interpolate_from`] does
/// (the same arithmetic, so the same bits): what a sensor check inside a stretch reads.
pub(crate) fn ring_from(samples: &[(f64, PlantOutputs)], cursor: &mut usize, t_s: f64) -> f64 {
    let Some((a, b, w)) = bracket(samples, cursor, t_s) else {
        return samples[samples.len() - 1].1.ring_position_m;
    };
    lerp(a.ring_position_m, b.ring_position_m, w)
}

/// `x` to `y` at weight `w` of `y`; `x` itself when the two are equal (an infinite
/// turning radius stays infinite, a held value keeps its bits).
fn lerp(x: f64, y: f64, w: f64) -> f64 {
    if x == y {
        x
    } else {
        x + (y - x) * w
    }
}

/// What a trace row reads of the plant's outputs: the part of [`PlantOutputs`] a
/// stretch's chunk keeps of each accepted state (16 numbers, 128 of its 264 bytes: a
/// long run's record is mostly these, and memory first touched costs a page fault
/// each 4 KiB; docs/performance.md, "The record and the summary from the states").
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RowOutputs {
    cylinder_position_m: f64,
    wheel_angle_left_rad: f64,
    wheel_angle_right_rad: f64,
    wheel_angle_mean_rad: f64,
    pump_pressure_pa: f64,
    aux_pressure_pa: f64,
    relief_power_w: f64,
    vehicle_x_m: f64,
    vehicle_y_m: f64,
    heading_rad: f64,
    chamber_a_pa: f64,
    chamber_b_pa: f64,
    aux_motor_current_a: f64,
    main_spool: f64,
    v1_closure: f64,
    v2_closure: f64,
}

impl From<&PlantOutputs> for RowOutputs {
    fn from(o: &PlantOutputs) -> Self {
        Self {
            cylinder_position_m: o.cylinder_position_m,
            wheel_angle_left_rad: o.wheel_angle_left_rad,
            wheel_angle_right_rad: o.wheel_angle_right_rad,
            wheel_angle_mean_rad: o.wheel_angle_mean_rad,
            pump_pressure_pa: o.pump_pressure_pa,
            aux_pressure_pa: o.aux_pressure_pa,
            relief_power_w: o.relief_power_w,
            vehicle_x_m: o.vehicle_x_m,
            vehicle_y_m: o.vehicle_y_m,
            heading_rad: o.heading_rad,
            chamber_a_pa: o.chamber_a_pa,
            chamber_b_pa: o.chamber_b_pa,
            aux_motor_current_a: o.aux_motor_current_a,
            main_spool: o.main_spool,
            v1_closure: o.v1_closure,
            v2_closure: o.v2_closure,
        }
    }
}

impl RowOutputs {
    /// `self` to `b` at weight `w` of `b`, each field as [`lerp_outputs`] takes it (the
    /// same arithmetic: the same bits); with `summary_only`, only the fields a
    /// [`crate::trace::SummaryBuilder`] reads ([`set_summary_plant_fields`]), the others
    /// as `self` has them.
    pub(crate) fn lerp(&self, b: &Self, w: f64, summary_only: bool) -> Self {
        let l = |x: f64, y: f64| lerp(x, y, w);
        let mut o = Self {
            cylinder_position_m: l(self.cylinder_position_m, b.cylinder_position_m),
            wheel_angle_left_rad: l(self.wheel_angle_left_rad, b.wheel_angle_left_rad),
            wheel_angle_right_rad: l(self.wheel_angle_right_rad, b.wheel_angle_right_rad),
            wheel_angle_mean_rad: l(self.wheel_angle_mean_rad, b.wheel_angle_mean_rad),
            pump_pressure_pa: l(self.pump_pressure_pa, b.pump_pressure_pa),
            aux_pressure_pa: l(self.aux_pressure_pa, b.aux_pressure_pa),
            relief_power_w: l(self.relief_power_w, b.relief_power_w),
            vehicle_x_m: l(self.vehicle_x_m, b.vehicle_x_m),
            vehicle_y_m: l(self.vehicle_y_m, b.vehicle_y_m),
            heading_rad: l(self.heading_rad, b.heading_rad),
            ..*self
        };
        if !summary_only {
            o.chamber_a_pa = l(self.chamber_a_pa, b.chamber_a_pa);
            o.chamber_b_pa = l(self.chamber_b_pa, b.chamber_b_pa);
            o.aux_motor_current_a = l(self.aux_motor_current_a, b.aux_motor_current_a);
            o.main_spool = l(self.main_spool, b.main_spool);
            o.v1_closure = l(self.v1_closure, b.v1_closure);
            o.v2_closure = l(self.v2_closure, b.v2_closure);
        }
        o
    }
}

/// The fields of a trace row the plant's outputs `o` give (the wheels, the rod, the
/// pressures, the valves, the vehicle, the motor, the relief), for a machine that
/// fits the auxiliary motor or not.
pub(crate) fn set_plant_fields(row: &mut TraceRow, o: &RowOutputs, motor_fitted: bool) {
    set_summary_plant_fields(row, o);
    row.wheel_left_deg = o.wheel_angle_left_rad.to_degrees();
    row.wheel_right_deg = o.wheel_angle_right_rad.to_degrees();
    row.chamber_a_bar = o.chamber_a_pa / 1e5;
    row.chamber_b_bar = o.chamber_b_pa / 1e5;
    row.aux_motor_on = motor_fitted && o.aux_motor_current_a.abs() > 0.5;
    row.v1_closure = o.v1_closure;
    row.v2_closure = o.v2_closure;
    row.main_spool = o.main_spool;
    row.aux_motor_a = o.aux_motor_current_a;
}

/// The part of [`set_plant_fields`] a [`crate::trace::SummaryBuilder`] reads: the
/// mean wheel angle, the rod, the pump and auxiliary pressures, the vehicle's path,
/// the single-track angle and the relief's power.
fn set_summary_plant_fields(row: &mut TraceRow, o: &RowOutputs) {
    row.wheel_angle_deg = 0.5 * (o.wheel_angle_left_rad + o.wheel_angle_right_rad).to_degrees();
    row.cylinder_position_mm = o.cylinder_position_m * 1000.0;
    row.pump_pressure_bar = o.pump_pressure_pa / 1e5;
    row.x_m = o.vehicle_x_m;
    row.y_m = o.vehicle_y_m;
    row.heading_deg = o.heading_rad.to_degrees();
    row.aux_pressure_bar = o.aux_pressure_pa / 1e5;
    row.single_track_deg = o.wheel_angle_mean_rad.to_degrees();
    row.relief_power_w = o.relief_power_w;
}

/// The coil-current fields of a trace row from the windings (0 where none is fitted).
pub(crate) fn set_current_fields(row: &mut TraceRow, windings: &[Option<Winding>; COILS]) {
    let cur = |c: Coil| windings[c as usize].map_or(0.0, |w| w.current_a()).abs();
    row.sa_a = cur(Coil::Sa);
    row.sb_a = cur(Coil::Sb);
    row.aux_sa_a = cur(Coil::AuxSa);
    row.aux_sb_a = cur(Coil::AuxSb);
}

/// The outputs at plant time `t_s` between the accepted states `a` and `b`, `w` the
/// weight of `b`: linear in each (a quantity equal at both ends taken as it is: an
/// infinite turning radius stays infinite), the ring's in-front flags as `a` has them.
/// Each field by the arithmetic [`RowOutputs::lerp`] uses, so a row gets the same bits
/// from a full state as from the part a chunk keeps.
fn lerp_outputs(a: &PlantOutputs, b: &PlantOutputs, w: f64, t_s: f64) -> PlantOutputs {
    let l = |x: f64, y: f64| lerp(x, y, w);
    PlantOutputs {
        time_s: t_s,
        cylinder_position_m: l(a.cylinder_position_m, b.cylinder_position_m),
        wheel_angle_left_rad: l(a.wheel_angle_left_rad, b.wheel_angle_left_rad),
        wheel_angle_right_rad: l(a.wheel_angle_right_rad, b.wheel_angle_right_rad),
        wheel_angle_mean_rad: l(a.wheel_angle_mean_rad, b.wheel_angle_mean_rad),
        pump_pressure_pa: l(a.pump_pressure_pa, b.pump_pressure_pa),
        aux_pressure_pa: l(a.aux_pressure_pa, b.aux_pressure_pa),
        relief_power_w: l(a.relief_power_w, b.relief_power_w),
        vehicle_x_m: l(a.vehicle_x_m, b.vehicle_x_m),
        vehicle_y_m: l(a.vehicle_y_m, b.vehicle_y_m),
        heading_rad: l(a.heading_rad, b.heading_rad),
        chamber_a_pa: l(a.chamber_a_pa, b.chamber_a_pa),
        chamber_b_pa: l(a.chamber_b_pa, b.chamber_b_pa),
        aux_motor_current_a: l(a.aux_motor_current_a, b.aux_motor_current_a),
        main_spool: l(a.main_spool, b.main_spool),
        v1_closure: l(a.v1_closure, b.v1_closure),
        v2_closure: l(a.v2_closure, b.v2_closure),
        cylinder_velocity_m_per_s: l(a.cylinder_velocity_m_per_s, b.cylinder_velocity_m_per_s),
        ring_position_m: l(a.ring_position_m, b.ring_position_m),
        pump_flow_m3_per_s: l(a.pump_flow_m3_per_s, b.pump_flow_m3_per_s),
        relief_flow_m3_per_s: l(a.relief_flow_m3_per_s, b.relief_flow_m3_per_s),
        pump_power_w: l(a.pump_power_w, b.pump_power_w),
        flow_into_a_m3_per_s: l(a.flow_into_a_m3_per_s, b.flow_into_a_m3_per_s),
        flow_into_b_m3_per_s: l(a.flow_into_b_m3_per_s, b.flow_into_b_m3_per_s),
        tank_return_m3_per_s: l(a.tank_return_m3_per_s, b.tank_return_m3_per_s),
        unloading_flow_m3_per_s: l(a.unloading_flow_m3_per_s, b.unloading_flow_m3_per_s),
        leak_flow_m3_per_s: l(a.leak_flow_m3_per_s, b.leak_flow_m3_per_s),
        aux_pump_flow_m3_per_s: l(a.aux_pump_flow_m3_per_s, b.aux_pump_flow_m3_per_s),
        aux_motor_speed_rad_per_s: l(a.aux_motor_speed_rad_per_s, b.aux_motor_speed_rad_per_s),
        aux_spool: l(a.aux_spool, b.aux_spool),
        secondary_reservoir_m3: l(a.secondary_reservoir_m3, b.secondary_reservoir_m3),
        turning_radius_m: l(a.turning_radius_m, b.turning_radius_m),
        ..*a
    }
}

/// The outputs a trace row reads ([`set_plant_fields`]) at plant time `t_s`,
/// interpolated between the kept states `samples` as [`interpolate_from`] does.
fn row_outputs_from(samples: &[(f64, RowOutputs)], cursor: &mut usize, t_s: f64) -> RowOutputs {
    match bracket(samples, cursor, t_s) {
        Some((a, b, w)) => a.lerp(b, w, false),
        None => samples[samples.len() - 1].1,
    }
}

/// The first tick of `lo..=hi` whose plant time, `t0_s + (k − c0)·dt_s` (the
/// arithmetic the rows are read at), is at or after `t_s`; `hi` if none before it: a
/// guess from the times, moved onto the exact boundary (the plant times rise with the
/// tick). What a walk over a chunk's accepted states asks to skip the ticks of an
/// interval at once.
pub(crate) fn first_tick_at_or_after(t_s: f64, t0_s: f64, c0: u64, dt_s: f64, lo: u64, hi: u64) -> u64 {
    let plant_t = |k: u64| t0_s + (k - c0) as f64 * dt_s;
    let guess = (c0 as f64 + ((t_s - t0_s) / dt_s).ceil()).max(0.0) as u64;
    let mut k = guess.clamp(lo, hi);
    while k > lo && plant_t(k - 1) >= t_s {
        k -= 1;
    }
    while k < hi && plant_t(k) < t_s {
        k += 1;
    }
    k
}

/// Of the accepted states `samples` of a chunk from tick `c0` (at plant time
/// `samples[0].0`) to tick `c1` (the last), `dt_s` per tick, what its rows read, each
/// only in the fields a row reads ([`RowOutputs`]): the first and the last state, the
/// two states around each interval in which several ticks' rows are interpolated
/// ([`bracket`]: the last state at or before the tick and the one
/// after it), and for an interval with one tick only, that tick's row outputs as a
/// state at its own time (a row read at a state's time is that state, bit for bit).
/// So every row is what it was, and in a switching transient, with several steps per
/// tick, a chunk keeps one state per tick (docs/performance.md, "The record and the summary from the states").
pub(crate) fn rows_read(
    samples: &[(f64, PlantOutputs)],
    c0: u64,
    c1: u64,
    dt_s: f64,
    kept: &mut Vec<(f64, RowOutputs)>,
) -> Vec<(f64, RowOutputs)> {
    let t0 = samples[0].0;
    let last = samples.len() - 1;
    let plant_t = |k: u64| t0 + (k - c0) as f64 * dt_s;
    kept.clear();
    let mut pushed = None;
    let mut keep = |i: usize, kept: &mut Vec<(f64, RowOutputs)>| {
        if pushed.is_none_or(|p| p < i) {
            kept.push((samples[i].0, (&samples[i].1).into()));
            pushed = Some(i);
        }
    };
    keep(0, kept);
    // k: the first tick whose row reads from state i on (its time at or after it)
    let mut k = c0 + 1;
    for i in 0..last {
        let (ta, tb) = (samples[i].0, samples[i + 1].0);
        if k >= c1 || plant_t(k) >= tb {
            // no row in this interval: its states are kept only for a neighbour's
            continue;
        }
        let first = k;
        // on to the first tick at or after state i + 1
        k = first_tick_at_or_after(tb, t0, c0, dt_s, first + 1, c1);
        if k == first + 1 {
            // one row: its outputs, as the reader would interpolate them
            let t = plant_t(first);
            let w = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
            let (a, b) = (
                RowOutputs::from(&samples[i].1),
                RowOutputs::from(&samples[i + 1].1),
            );
            kept.push((t, a.lerp(&b, w, false)));
        } else {
            keep(i, kept);
            keep(i + 1, kept);
        }
    }
    keep(last, kept);
    kept.to_vec()
}

/// The lever's travel, mm, and rate, mm/s, in the rows of ticks `from`..=`to` (the
/// row of tick k shows it as tick k − 1 sensed it, at (k − 1)·`dt_s`), as (first
/// tick, position) for each run of ticks one position holds over: a lever at rest
/// stays where it is until its next command
/// ([`LeverTimeline::next_command_after_s`]), a moving one changes every tick.
fn lever_runs(lever: &LeverTimeline, from: u64, to: u64, dt_s: f64) -> Vec<(u64, (f64, f64))> {
    let mut runs = Vec::new();
    let mut k = from;
    while k <= to {
        let sensed_s = (k - 1) as f64 * dt_s;
        let here = lever.at(sensed_s);
        runs.push((k, here));
        k += 1;
        if here.1 == 0.0 {
            let next_s = lever.next_command_after_s(sensed_s);
            while k <= to && ((k - 1) as f64 * dt_s) < next_s {
                k += 1;
            }
        }
    }
    runs
}

impl AheadChunk {
    /// The chunk's rows into the summary `b`, without making each: between two
    /// accepted states, and while the lever stands, the rows the summary reads lie on
    /// a line ([`SummaryBuilder::push_run`]), so each run of them costs its two ends;
    /// the rows of a moving lever (the driver's power changes tick by tick) are pushed
    /// one by one.
    fn summarize_into(&self, lever: &LeverTimeline, b: &mut SummaryBuilder) {
        let t0 = self.samples[0].0;
        let plant_t = |k: u64| t0 + (k - self.c0) as f64 * self.dt_s;
        // the lever in the rows of ticks c0 + 1 ..= c1, if it moves in the chunk: the
        // ticks each position holds from (`lever_runs`)
        let runs = if self.lever_moves {
            lever_runs(lever, self.c0 + 1, self.c1, self.dt_s)
        } else {
            Vec::new()
        };
        let lever_of = |k: u64| {
            let r = runs.partition_point(|(from, _)| *from <= k);
            r.checked_sub(1).map(|r| runs[r].1)
        };
        // the row of tick k from the plant's outputs `o`, as `for_each_row` makes it
        // (the same arithmetic: the same bits)
        let row_of = |k: u64, o: &RowOutputs| {
            let mut row = self.template;
            if let Some((mm, rate)) = lever_of(k) {
                row.lever_travel_mm = mm;
                row.driver_power_w = self.spring_n_per_m * (mm / 1000.0) * (rate / 1000.0);
            }
            row.t_s = k as f64 * self.dt_s;
            set_summary_plant_fields(&mut row, o);
            row
        };
        // ... between the accepted states i and i + 1
        let row_between = |k: u64, i: usize| {
            let ((ta, a), (tb, bs)) = (&self.samples[i], &self.samples[i + 1]);
            let t_plant = plant_t(k);
            let w = ((t_plant - ta) / (tb - ta)).clamp(0.0, 1.0);
            row_of(k, &a.lerp(bs, w, true))
        };
        // rows c0 + 1 ..= c1 − 1 by the interval of states they fall in (a row at a
        // state's own time reads from the interval it begins) and the lever's
        // standing, then row c1, the last state itself
        let mut k = self.c0 + 1;
        for i in 0..self.samples.len() - 1 {
            // the first tick (before c1) at or after the next state
            let tb = self.samples[i + 1].0;
            let end = first_tick_at_or_after(tb, t0, self.c0, self.dt_s, k, self.c1);
            while k < end {
                let from = k;
                // on to the next position of the lever, if one starts before `end`
                let next = runs.partition_point(|(first, _)| *first <= from);
                k = runs.get(next).map_or(end, |(first, _)| (*first).min(end));
                b.push_run((k - from) as usize, |j| row_between(from + j as u64, i));
            }
        }
        b.push(&row_of(self.c1, &self.samples[self.samples.len() - 1].1));
    }

    /// Call `f` with each of the chunk's rows, `c0 + 1` to `c1`.
    fn for_each_row(&self, speed: &Speed, lever: &LeverTimeline, f: &mut impl FnMut(&TraceRow)) {
        // windings at their fixed point keep the template's currents
        let mut windings = self.windings.as_deref().copied();
        let mut settled = [false; COILS];
        let mut cursor = 0;
        let t0 = self.samples[0].0;
        let mut row = self.template;
        for j in self.c0..self.c1 {
            // tick j: the windings over it, then the row at its end
            if let Some(windings) = &mut windings {
                if !settled.iter().all(|&s| s) {
                    step_unsettled(windings, &self.voltages_v, self.dt_s, &mut settled);
                    set_current_fields(&mut row, windings);
                }
            }
            let k = j + 1;
            let o = if k == self.c1 {
                self.samples[self.samples.len() - 1].1
            } else {
                row_outputs_from(&self.samples, &mut cursor, t0 + (k - self.c0) as f64 * self.dt_s)
            };
            let t_s = k as f64 * self.dt_s;
            if self.lever_moves {
                // the row after tick j shows the lever as tick j sensed it
                let (mm, rate) = lever.at(j as f64 * self.dt_s);
                row.lever_travel_mm = mm;
                row.driver_power_w = self.spring_n_per_m * (mm / 1000.0) * (rate / 1000.0);
            }
            row.t_s = t_s;
            row.speed_kmh = speed.at_kmh(t_s);
            set_plant_fields(&mut row, &o, self.motor_fitted);
            f(&row);
        }
    }
}

impl Recording {
    /// An empty record of a run on the scenario speed timeline `speed` and the lever
    /// timeline `lever`, with room for `capacity` rows stepped one by one.
    pub(crate) fn new(speed: Speed, lever: LeverTimeline, capacity: usize) -> Self {
        Self {
            segments: vec![Segment::Rows(Vec::with_capacity(capacity))],
            speed,
            lever,
            rows: 0,
        }
    }

    /// Rows in all.
    pub fn len(&self) -> usize {
        self.rows
    }

    /// True when no row is recorded.
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    /// Append a row.
    pub(crate) fn push_row(&mut self, r: TraceRow) {
        self.tail_rows().push(r);
        self.rows += 1;
    }

    /// The rows at the end of the record, to push to or to cut back (a rolled-back
    /// fast-forward); [`Recording::recount`] after cutting.
    pub(crate) fn tail_rows(&mut self) -> &mut Vec<TraceRow> {
        if !matches!(self.segments.last(), Some(Segment::Rows(_))) {
            self.segments.push(Segment::Rows(Vec::new()));
        }
        match self.segments.last_mut() {
            Some(Segment::Rows(rows)) => rows,
            _ => unreachable!("a rows segment was just made the last"),
        }
    }

    /// Count the rows again after [`Recording::tail_rows`] was pushed to or cut.
    pub(crate) fn recount(&mut self) {
        self.rows = self
            .segments
            .iter()
            .map(|s| match s {
                Segment::Rows(r) => r.len(),
                Segment::Ahead(c) => (c.c1 - c.c0) as usize,
            })
            .sum();
    }

    /// Append a chunk the plant ran ahead.
    pub(crate) fn push_chunk(&mut self, c: AheadChunk) {
        self.rows += (c.c1 - c.c0) as usize;
        self.segments.push(Segment::Ahead(Box::new(c)));
    }

    /// Call `f` with every row in time order, making the rows of the stretches as
    /// they are read.
    pub fn for_each_row(&self, mut f: impl FnMut(&TraceRow)) {
        for s in &self.segments {
            match s {
                Segment::Rows(rows) => rows.iter().for_each(&mut f),
                Segment::Ahead(c) => c.for_each_row(&self.speed, &self.lever, &mut f),
            }
        }
    }

    /// Every row into the summary `b`, the stretches' rows not each made
    /// ([`SummaryBuilder::push_run`] over each interval between two of the
    /// integrator's accepted states). The summary of the full rows up to the rounding
    /// of its sums (test `the_summary_from_the_integrator_s_states_is_the_summary_of_the_full_rows`).
    pub fn summarize_into(&self, b: &mut SummaryBuilder) {
        for s in &self.segments {
            match s {
                Segment::Rows(rows) => rows.iter().for_each(|r| b.push(r)),
                Segment::Ahead(c) => c.summarize_into(&self.lever, b),
            }
        }
    }

    /// Every row.
    pub fn rows(&self) -> Vec<TraceRow> {
        let mut v = Vec::with_capacity(self.rows);
        self.for_each_row(|r| v.push(*r));
        v
    }

    /// Every `every`-th row (row 0, `every`, 2·`every`, …) and the last.
    pub fn rows_every(&self, every: usize) -> Vec<TraceRow> {
        let every = every.max(1);
        let last = self.rows.saturating_sub(1);
        let mut v = Vec::with_capacity(self.rows / every + 2);
        let mut i = 0;
        self.for_each_row(|r| {
            if i % every == 0 || i == last {
                v.push(*r);
            }
            i += 1;
        });
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Speed;
    use sbs_machine::winding::WindingParams;

    /// A plant output whose wheel angle, ring and pump pressure are `x` times a unit
    /// each, the rest zero.
    fn state(x: f64) -> PlantOutputs {
        let at_rest = sbs_hydraulics::plant::Plant::new(sbs_hydraulics::params::PlantParams::default())
            .expect("the default plant")
            .outputs();
        PlantOutputs {
            wheel_angle_left_rad: 0.1 * x,
            wheel_angle_right_rad: 0.1 * x,
            wheel_angle_mean_rad: 0.1 * x,
            ring_position_m: 0.01 * x,
            pump_pressure_pa: 1e6 * x,
            ..at_rest
        }
    }

    /// A lever timeline with no command: the lever at neutral throughout.
    fn still_lever() -> LeverTimeline {
        let s = crate::Scenario::parse(
            "name = \"t\"\nduration_s = 1.0\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n",
            "t",
        )
        .expect("a scenario without commands");
        LeverTimeline::new(
            &s,
            crate::lever::LeverGeometry {
                full_mm: 10.0,
                hold_mm: 4.5,
            },
        )
    }

    #[test]
    fn a_chunk_s_rows_interpolate_its_states_and_replay_its_windings() {
        // ticks 0..10 of 1 ms; accepted states at 0, 3.5 and 10 ms on a plant whose
        // outputs grow as 1, 2, 5 (piecewise linear in between); S-A's winding
        // (18 Ω, τ = 10 ms) switched on with 24 V at tick 0
        let coil = WindingParams {
            resistance_ohm: 18.0,
            inductance_h: 0.18,
            supply_frequency_hz: 0.0,
            turn_off_clamp_v: Some(0.7),
        };
        let mut windings = [None; COILS];
        windings[Coil::Sa as usize] = Some(Winding::new(coil));
        let mut voltages_v = [0.0; COILS];
        voltages_v[Coil::Sa as usize] = 24.0;
        let chunk = AheadChunk {
            c0: 0,
            c1: 10,
            dt_s: 1e-3,
            samples: [(0.0, 1.0), (3.5e-3, 2.0), (10e-3, 5.0)]
                .map(|(t, x)| (t, (&state(x)).into()))
                .to_vec(),
            template: TraceRow {
                lever_travel_mm: 7.0,
                c1_on: true,
                ..TraceRow::default()
            },
            motor_fitted: false,
            windings: Some(Box::new(windings)),
            voltages_v,
            lever_moves: false,
            spring_n_per_m: 0.0,
        };
        let mut rows = vec![];
        chunk.for_each_row(&Speed::Constant(4.0), &still_lever(), &mut |r| rows.push(*r));
        assert_eq!(rows.len(), 10);
        for (i, r) in rows.iter().enumerate() {
            let t = (i + 1) as f64 * 1e-3;
            // the piecewise-linear growth, by hand
            let x = if t <= 3.5e-3 {
                1.0 + t / 3.5e-3
            } else {
                2.0 + 3.0 * (t - 3.5e-3) / 6.5e-3
            };
            assert!((r.t_s - t).abs() < 1e-15);
            assert!(
                (r.wheel_angle_deg - (0.1 * x).to_degrees()).abs() < 1e-9,
                "{t}: {}",
                r.wheel_angle_deg
            );
            assert!((r.pump_pressure_bar - 10.0 * x).abs() < 1e-9);
            // the L/R rise in closed form: 24/18 · (1 − e^(−t/τ))
            let i_a = 24.0 / 18.0 * (1.0 - (-t / 0.01).exp());
            assert!((r.sa_a - i_a).abs() < 1e-12, "{t}: {} against {i_a}", r.sa_a);
            assert_eq!((r.lever_travel_mm, r.c1_on, r.speed_kmh), (7.0, true, 4.0));
        }
        // the last row is the last accepted state itself
        assert_eq!(rows[9].pump_pressure_bar, 50.0);
    }

    /// The plant's outputs at time `t_s` on a made-up smooth path: every field a row
    /// reads moves, none linearly.
    fn path(t_s: f64) -> PlantOutputs {
        let at_rest = state(0.0);
        let (s, c) = ((40.0 * t_s).sin(), (25.0 * t_s).cos());
        PlantOutputs {
            time_s: t_s,
            cylinder_position_m: 0.05 * s,
            wheel_angle_left_rad: 0.4 * s,
            wheel_angle_right_rad: 0.38 * s + 0.01 * c,
            wheel_angle_mean_rad: 0.39 * s,
            pump_pressure_pa: 1e7 * (1.0 + s * c),
            aux_pressure_pa: 2e6 * c * c,
            relief_power_w: 500.0 * (1.0 + c),
            vehicle_x_m: 2.0 * t_s + 0.01 * s,
            vehicle_y_m: 0.3 * t_s * t_s,
            heading_rad: 0.2 * t_s + 0.001 * c,
            chamber_a_pa: 5e6 * (1.0 + s),
            chamber_b_pa: 4e6 * (1.0 - c),
            aux_motor_current_a: 3.0 * s * s,
            main_spool: s,
            v1_closure: 0.5 * (1.0 + c),
            v2_closure: 0.5 * (1.0 - s),
            ring_position_m: 0.01 * s,
            ..at_rest
        }
    }

    /// A chunk of ticks 0..100 (1 ms) over the accepted states `samples`.
    fn chunk_over(samples: Vec<(f64, RowOutputs)>, lever_moves: bool) -> AheadChunk {
        AheadChunk {
            c0: 0,
            c1: 100,
            dt_s: 1e-3,
            samples,
            template: TraceRow::default(),
            motor_fitted: true,
            windings: None,
            voltages_v: [0.0; COILS],
            lever_moves,
            spring_n_per_m: 2000.0,
        }
    }

    #[test]
    fn a_chunk_keeps_only_the_states_its_rows_read_and_its_rows_stay_the_same() {
        // accepted states over 0.1 s: a transient of 0.2–0.45 ms steps (several per
        // tick) for 30 ms, then steps of 3–17 ms (several ticks per step), one of them
        // ending on a tick's own time; the rows and the summary made from the states a
        // chunk keeps (`rows_read`) must be those made from all of them, bit for bit
        let short = [0.2e-3, 0.35e-3, 0.45e-3, 0.25e-3, 0.3e-3];
        let long = [3e-3, 7e-3, 17e-3, 5e-3, 4.5e-3];
        let mut times: Vec<f64> = vec![0.0];
        let mut i = 0;
        while *times.last().unwrap() < 0.095 {
            let t = *times.last().unwrap();
            let h = if t < 0.03 { short[i % 5] } else { long[i % 5] };
            times.push(if (t + h - 0.05).abs() < 2e-3 { 0.05 } else { t + h });
            i += 1;
        }
        *times.last_mut().unwrap() = 100.0 * 1e-3;
        let samples: Vec<(f64, PlantOutputs)> = times.iter().map(|&t| (t, path(t))).collect();
        let all = samples.iter().map(|(t, o)| (*t, o.into())).collect();
        let kept = rows_read(&samples, 0, 100, 1e-3, &mut Vec::new());
        assert!(
            kept.len() < samples.len() / 2,
            "{} of {} states kept",
            kept.len(),
            samples.len()
        );
        let (full, thin) = (chunk_over(all, false), chunk_over(kept, false));
        let rows = |c: &AheadChunk| {
            let mut v = vec![];
            c.for_each_row(&Speed::Constant(0.0), &still_lever(), &mut |r| v.push(*r));
            v
        };
        let (a, b) = (rows(&full), rows(&thin));
        assert_eq!(a.len(), 100);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x, y, "row at {} s", x.t_s);
        }
        // the rows are the interpolation of the path, not the path: they move
        assert!(a.windows(2).all(|w| w[0].wheel_angle_deg != w[1].wheel_angle_deg));
        let scenario = crate::Scenario::load("turn-and-return").expect("built in");
        let summary = |c: &AheadChunk| {
            let mut b = SummaryBuilder::new(&scenario, 2.0, 100);
            c.summarize_into(&still_lever(), &mut b);
            b.finish()
        };
        assert_eq!(summary(&full), summary(&thin));
    }

    #[test]
    fn a_moving_lever_s_rows_and_summary_read_it_from_the_timeline() {
        // a lever pushed to the hold point at 20 ms, on from there at 60 ms (the
        // driver's power positive from the command's own tick) and back at 80 ms,
        // 10 ms a move, inside a chunk: each row shows the lever as the tick before
        // sensed it, the driver's power from it, and the summary made by runs of one
        // lever position equals the summary of the rows one by one
        let s = crate::Scenario::parse(
            "name = \"t\"\nduration_s = 1.0\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n\
             lever_move_time_s = 0.01\n[[lever]]\nt_s = 0.02\nposition = \"left-hold\"\n\
             [[lever]]\nt_s = 0.06\nposition = \"left\"\n[[lever]]\nt_s = 0.08\nposition = \"neutral\"\n",
            "t",
        )
        .expect("parses");
        let lever = LeverTimeline::new(
            &s,
            crate::lever::LeverGeometry {
                full_mm: 10.0,
                hold_mm: 4.5,
            },
        );
        let samples = [0.0, 0.013, 0.04, 0.041, 0.09, 0.1]
            .map(|t| (t, (&path(t)).into()))
            .to_vec();
        let chunk = chunk_over(samples, true);
        let mut rows = vec![];
        chunk.for_each_row(&Speed::Constant(0.0), &lever, &mut |r| rows.push(*r));
        let mut moving = 0;
        for r in &rows {
            let k = (r.t_s / 1e-3).round();
            let (mm, rate) = lever.at((k - 1.0) * 1e-3);
            assert_eq!(r.lever_travel_mm, mm, "row {k}");
            assert_eq!(r.driver_power_w, 2000.0 * (mm / 1000.0) * (rate / 1000.0));
            moving += usize::from(rate != 0.0);
        }
        assert!(moving > 5 && rows.iter().any(|r| r.lever_travel_mm == 10.0));
        let mut by_runs = SummaryBuilder::new(&s, 2.0, 100);
        chunk.summarize_into(&lever, &mut by_runs);
        let mut by_rows = SummaryBuilder::new(&s, 2.0, 100);
        rows.iter().for_each(|r| by_rows.push(r));
        let (a, b) = (by_runs.finish(), by_rows.finish());
        assert!(a.driver_energy_j > 0.0);
        assert_eq!(a.differs_from(&b, 1e-12), None, "{a:?}\n{b:?}");
    }

    #[test]
    fn a_record_counts_and_thins_its_rows() {
        let mut rec = Recording::new(Speed::Constant(0.0), still_lever(), 4);
        for k in 0..5 {
            rec.push_row(TraceRow {
                t_s: k as f64,
                ..TraceRow::default()
            });
        }
        rec.tail_rows().truncate(3);
        rec.recount();
        assert_eq!(rec.len(), 3);
        let t: Vec<f64> = rec.rows_every(2).iter().map(|r| r.t_s).collect();
        assert_eq!(t, [0.0, 2.0]);
        let all: Vec<f64> = rec.rows().iter().map(|r| r.t_s).collect();
        assert_eq!(all, [0.0, 1.0, 2.0]);
    }
}
