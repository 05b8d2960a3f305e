//! `sbs-ecu`: a software steering controller for the steer-by-switch machine (issue
//! 10), a second implementation of [`sbs_control::Controller`] beside the paper's relay
//! circuits (docs/ecu.md).
//!
//! It keeps the paper's driver interface — left or right while b1 or b2 is pressed
//! (start tongue closed), hold at the third step (stop tongue open, start not closed),
//! release for the automatic return to straight, end limits at P1 and P2 — and removes
//! the relay circuits' hazards: S-A and S-B are never driven together (an interlock on
//! the measured coil currents); a press always wins over a return and the return
//! resumes from wherever the wheels are; the side of centre the wheels are on is kept
//! through a supply dropout and the pending return finished; a return longer than its
//! dead-reckoned budget stops with a latched code instead of running to the opposite
//! limit; the limits are latched, so a ring that overshoots a limit sensor's window
//! does not restart the turn. With a wheel-angle sensor (WAS) centring and limits use
//! its angle with the stopping distance anticipated; the photo sensors then check it.
//! When the main circuit is lost (engine off, pressure lost, a main coil fault, the
//! main supply gone) the lever steers through the auxiliary circuit (coils, motor M,
//! shut-off valves V1/V2) with the warning lamp and the buzzer. A remote or guidance
//! system steers through authenticated messages ([`guidance`]: HMAC-SHA256, sequence
//! numbers, timestamps, a 200 ms timeout); the lever always wins. [`hal`] connects it
//! to a board's embedded-hal 1.0 pins.
//!
//! Power: the ECU's logic is assumed to be fed through a hold-up capacitor (or from the
//! auxiliary supply) that outlasts a dropout of the main supply, which it measures as
//! `supply_voltage_v` (the coils' bus): it keeps its RAM through a dropout. After a
//! real power-up it derives the state from the sensors: the WAS when fitted, else P3
//! (centre), P1 or P2 (a limit), else the side is unknown (code E85) and no automatic
//! return is made until a sensor sees the ring.
//!
//! # No panics, no allocation
//!
//! `#![no_std]`, no allocation: every table is a fixed array. Outside tests the crate
//! denies `clippy::unwrap_used`, `expect_used`, `panic`, `indexing_slicing` (arrays are
//! read with `get`, which cannot fail) and `as_conversions` (no `as` cast at all, so no
//! unchecked float-to-int conversion: time is kept in f64 seconds and compared, never
//! converted to a tick count). Maths through `libm`. Deterministic: time is passed in.
#![no_std]
#![warn(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing,
        clippy::as_conversions
    )
)]

#[cfg(test)]
extern crate std;

mod diag;
pub mod guidance;
pub mod hal;
pub mod keys;
mod params;

pub use diag::{CoilFault, DiagCode, CODES};
pub use guidance::GuidanceStats;
pub use params::EcuParams;

use sbs_control::{
    Coil, Controller, ControllerInputs, ControllerOutputs, Diagnostics, Drive, GuidanceTarget, PhotoSensor,
    PressureSignal, SwitchContacts, COILS,
};

/// Below this wheel rate a stop being learned counts as finished, rad/s (1 °/s, the
/// simulation's "stopped" rate, crates/sbs-sim/src/trace.rs).
const STOPPED_RAD_S: f64 = 1.0 * core::f64::consts::PI / 180.0;

/// A stop released within this angle of the limit angle is a limit stop, rad (5°: the
/// angle rate climbs steeply over the last degrees before the lock).
const LIMIT_ZONE_RAD: f64 = 5.0 * core::f64::consts::PI / 180.0;

/// A release at more than this rate is a stop worth learning from, rad/s (5 °/s).
const MOVING_RAD_S: f64 = 5.0 * core::f64::consts::PI / 180.0;

/// A steering direction (+ = left, ISO 8855).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    /// Towards left steering (S-A).
    Left,
    /// Towards right steering (S-B).
    Right,
}

impl Dir {
    /// The other direction.
    pub fn opposite(self) -> Dir {
        match self {
            Dir::Left => Dir::Right,
            Dir::Right => Dir::Left,
        }
    }
}

/// What kind of stop a release makes, for learning the stopping delays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StopKind {
    /// The wheels moving towards centre (a return).
    Toward,
    /// Away from centre, within 5° of the limit angle (a limit stop).
    Limit,
    /// Away from centre elsewhere (a hold, a guidance correction).
    Away,
}

/// Which valve steers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Circuit {
    /// The main 4/3 valve (S-A, S-B), fed by the engine's pump.
    Main,
    /// The auxiliary valve (aux S-A, S-B) with motor-pump M, the shut-off valves V1/V2
    /// closed (paper Fig 8).
    Aux,
}

/// Where the ECU knows the wheels to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Position {
    /// At straight ahead (P3 sees the ring, or the WAS is within its centre band).
    Centre,
    /// Off centre, on this side.
    Off(Dir),
    /// Not known (power-up off centre without WAS, or after a blind-P3 stop).
    Unknown,
}

/// What the driver's main switches ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Demand {
    /// A start tongue is closed: steer this way.
    Turn(Dir),
    /// The third step: a stop tongue open, no start tongue closed — hold the angle.
    Hold,
    /// Both switches at rest: return to straight if a turn is pending.
    Release,
}

/// One switch's state as both its tongues agree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sw {
    Pressed,
    Hold,
    Released,
}

/// Trim pulses at most between two of the driver's commands, whatever they achieve: a
/// bound on the valve's work at rest (assumed: a trim lands in two or three).
const TRIM_MAX_PULSES: f64 = 8.0;

/// `s` rounded to a whole number of ticks of `tick_s`, at least one (no float-to-int
/// cast: the crate denies `as`; counted, up to 1 000 ticks).
fn round_ticks(s: f64, tick_s: f64) -> f64 {
    let mut n = 1.0;
    while (n + 0.5) * tick_s < s && n < 1000.0 {
        n += 1.0;
    }
    n * tick_s
}

fn ix(c: Coil) -> usize {
    match c {
        Coil::Sa => 0,
        Coil::Sb => 1,
        Coil::AuxSa => 2,
        Coil::AuxSb => 3,
        Coil::V1 => 4,
        Coil::V2 => 5,
    }
}

/// A value per coil, read and written without indexing that could fail.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PerCoil<T>([T; COILS]);

impl<T: Copy + Default> PerCoil<T> {
    fn get(&self, c: Coil) -> T {
        self.0.get(ix(c)).copied().unwrap_or_default()
    }
    fn set(&mut self, c: Coil, v: T) {
        if let Some(slot) = self.0.get_mut(ix(c)) {
            *slot = v;
        }
    }
}

/// The coil that steers `dir` on `circuit`.
pub fn coil_of(circuit: Circuit, dir: Dir) -> Coil {
    match (circuit, dir) {
        (Circuit::Main, Dir::Left) => Coil::Sa,
        (Circuit::Main, Dir::Right) => Coil::Sb,
        (Circuit::Aux, Dir::Left) => Coil::AuxSa,
        (Circuit::Aux, Dir::Right) => Coil::AuxSb,
    }
}

/// The direction a valve coil steers; `None` for the shut-off solenoids.
pub fn dir_of(c: Coil) -> Option<Dir> {
    match c {
        Coil::Sa | Coil::AuxSa => Some(Dir::Left),
        Coil::Sb | Coil::AuxSb => Some(Dir::Right),
        Coil::V1 | Coil::V2 => None,
    }
}

/// The wheel-angle reading the ECU uses, rad, + = left: the one place that knows how
/// the WAS reaches the controller (today `ControllerInputs::wheel_angle_rad`; a
/// voltage input would be scaled here).
pub fn wheel_angle_rad(inputs: &ControllerInputs) -> Option<f64> {
    inputs.wheel_angle_rad
}

/// The ECU.
#[derive(Debug, Clone, PartialEq)]
pub struct Ecu {
    p: EcuParams,
    started: bool,
    position: Position,
    /// A lever turn happened since the wheels were last at centre: a release returns.
    return_armed: bool,
    /// A return timed out: no automatic return until a sensor sees the ring again.
    return_blocked: bool,

    /// The coil driven now (circuit, direction).
    drive: Option<(Circuit, Dir)>,
    /// When the present drive started, s; whether its peak phase has ended; whether
    /// its coil has pulled (current at `coil_pull_current_a`) since.
    drive_since_s: f64,
    peak_done: bool,
    pulled: bool,
    /// Since when each switch (b1, b2) has been at its third step after rest (stop
    /// tongue opened, start not yet closed): the window of pre-excitation.
    hold_from_rest_since_s: [Option<f64>; 2],
    /// Each switch's state at the last tick.
    prev_sw: [Sw; 2],
    /// The coil pre-excited this tick.
    preexcited: Option<Coil>,
    /// The power-up self-test: when it started, s; finished; which coils were pulsed
    /// and judged.
    selftest_t0_s: f64,
    selftest_done: bool,
    selftest_pulsed: PerCoil<bool>,
    selftest_judged: PerCoil<bool>,
    /// The self-test found the photo sensors contradicting each other: steering off.
    sensors_bad: bool,
    /// With a WAS: the angle the wheels came to rest at after the last drive (for
    /// unintended steering), rad; the angle when the present drive started and since
    /// when its coil has been pulled (for a stuck spool).
    rest_ref_rad: Option<f64>,
    drive_start_rad: Option<f64>,
    held_since_s: Option<f64>,
    /// When the last drive ended, s, and its direction.
    released_at_s: f64,
    released_dir: Option<Dir>,
    /// Direction of the last drive that moved the wheels (coil pulled).
    last_motion: Option<Dir>,
    /// Coils waiting for their current to fall (fast decay while they do).
    releasing: PerCoil<bool>,
    /// The limits reached (latched until a drive the other way has pulled).
    at_limit_left: bool,
    at_limit_right: bool,
    /// P3 (P1, P2) saw the ring at the last tick.
    prev_p3: bool,
    prev_p1: bool,
    prev_p2: bool,
    /// Dead reckoning since the wheels left centre, s on the main circuit's scale:
    /// drive away from centre, drive towards it.
    away_s: f64,
    toward_s: f64,
    /// Drive away from centre while P3 still sees the ring, s.
    away_in_p3_s: f64,
    /// The same drive on the main circuit's time scale (the away time it reckons), s.
    away_in_p3_reckoned_s: f64,
    /// Without a WAS: how long the present main-circuit drive has been pulled while the
    /// photo sensor that sees the ring (P3 at centre, P1 or P2 at the limit the drive
    /// leaves) still sees it, s ("commanded, no motion", E88).
    no_motion_s: f64,
    /// The return under way was driven on the main circuit, and a limit sensor losing
    /// the ring during it showed that the wheels moved.
    return_on_main: bool,
    return_moved: bool,
    /// Last tick's drive level of each coil, and since when it (and the coil's supply)
    /// has been steady.
    level: PerCoil<f64>,
    steady_since_s: PerCoil<f64>,
    /// Drivers switched off after a coil fault.
    disabled: PerCoil<bool>,
    /// V1/V2 held closed (a main driver stuck on).
    shutoff_hold: bool,
    /// Since when each switch has been inconsistent.
    switch_bad_since_s: [Option<f64>; 2],
    under_since_s: Option<f64>,
    pressure_low_since_s: Option<f64>,
    engine_on_since_s: Option<f64>,
    /// The main circuit is lost for good (pressure lost, a main coil fault).
    main_lost: bool,
    /// The WAS is distrusted (latched).
    was_dead: bool,
    /// The tracked angle at the last WAS sample (a reading that changed), rad, and
    /// when that sample came, s.
    was_sample: Option<(f64, f64)>,
    /// The last WAS reading, rad (a new sample is a reading that differs from it).
    was_last_rad: Option<f64>,
    rate_rad_s: f64,
    /// The last side the WAS read beyond the centre band, and whether P3 has seen the
    /// ring since.
    was_side: Option<Dir>,
    p3_seen_since_side: bool,
    no_steering: bool,
    /// The main circuit could steer at this tick (`main_available`).
    main_ok: bool,
    /// The stopping delays in use with a WAS, s, of a return and of a limit stop:
    /// the parameters' at first, then the first stop of each kind, later ones averaged
    /// in (the angle run on after a release over the rate at the release).
    stop_delay_s: f64,
    limit_stop_delay_s: f64,
    /// A stop being watched: angle (rad) and rate (rad/s) at the release, its time,
    /// and its kind.
    stop_watch: Option<(f64, f64, f64, StopKind)>,
    stop_learned: bool,
    limit_stop_learned: bool,
    latch: diag::Latch,
    diagnostics: Diagnostics,
    memory_full: bool,
    guidance: GuidanceState,
    /// The centring trim (docs/ecu.md, "Centring trim").
    trim: TrimState,
    /// The last step ended settled ([`Ecu::settled`]).
    settled: bool,
}

/// The centring trim's state: a short pulse of the main valve towards centre when the
/// wheels have come to rest just outside it after a return.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct TrimState {
    /// The pulse under way: its direction, when it was asked for, its on-time after
    /// the pull, s, and when the coil pulled.
    pulse: Option<TrimPulse>,
    /// The last pulse, to be judged once the wheels are at rest: the angle it started
    /// from, rad, its direction and its on-time, s.
    judge: Option<(f64, Dir, f64)>,
    /// Pulses since the driver last steered that missed (took less than a quarter of
    /// the error out), and all pulses since then.
    misses: f64,
    pulses: f64,
    /// The raw WAS readings at rest summed, rad, and their count.
    mean: (f64, f64),
    /// The pulse gain in use, rad per s of on-time (the parameter's, then learned).
    gain_rad_per_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct TrimPulse {
    dir: Dir,
    from_rad: f64,
    asked_s: f64,
    on_s: f64,
    pulled_s: Option<f64>,
}

/// The guidance channel's state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct GuidanceState {
    /// The last accepted sequence number.
    seq: Option<u32>,
    /// When the last valid message came, s.
    last_valid_s: Option<f64>,
    /// Guidance steers (a valid stream, a trusted WAS, no driver override).
    active: bool,
    /// The driver took over: valid messages do not engage guidance until the stream
    /// has been silent for the timeout (a new session).
    overridden: bool,
    /// The target angle, rad, and the demanded rate (rate mode), rad/s.
    target_rad: f64,
    rate_rad_s: Option<f64>,
    /// The correction under way.
    moving: Option<Dir>,
    stats: GuidanceStats,
}

impl Default for Ecu {
    fn default() -> Self {
        Self::new(EcuParams::default())
    }
}

impl Ecu {
    /// An ECU before its first tick (it derives its state from the sensors then).
    pub fn new(params: EcuParams) -> Self {
        Self {
            p: params,
            started: false,
            position: Position::Unknown,
            return_armed: false,
            return_blocked: false,
            drive: None,
            drive_since_s: 0.0,
            peak_done: false,
            pulled: false,
            hold_from_rest_since_s: [None; 2],
            prev_sw: [Sw::Released; 2],
            preexcited: None,
            selftest_t0_s: 0.0,
            selftest_done: false,
            selftest_pulsed: PerCoil([false; COILS]),
            selftest_judged: PerCoil([false; COILS]),
            sensors_bad: false,
            rest_ref_rad: None,
            drive_start_rad: None,
            held_since_s: None,
            released_at_s: f64::NEG_INFINITY,
            released_dir: None,
            last_motion: None,
            releasing: PerCoil([false; COILS]),
            at_limit_left: false,
            at_limit_right: false,
            prev_p3: false,
            prev_p1: false,
            prev_p2: false,
            away_s: 0.0,
            toward_s: 0.0,
            no_motion_s: 0.0,
            return_on_main: false,
            return_moved: false,
            away_in_p3_s: 0.0,
            away_in_p3_reckoned_s: 0.0,
            level: PerCoil([0.0; COILS]),
            steady_since_s: PerCoil([0.0; COILS]),
            disabled: PerCoil([false; COILS]),
            shutoff_hold: false,
            switch_bad_since_s: [None; 2],
            under_since_s: None,
            pressure_low_since_s: None,
            engine_on_since_s: None,
            main_lost: false,
            was_dead: false,
            was_sample: None,
            was_last_rad: None,
            rate_rad_s: 0.0,
            was_side: None,
            p3_seen_since_side: false,
            no_steering: false,
            main_ok: false,
            stop_delay_s: params.stop_delay_s,
            limit_stop_delay_s: params.limit_stop_delay_s,
            stop_watch: None,
            stop_learned: false,
            limit_stop_learned: false,
            latch: diag::Latch::default(),
            diagnostics: Diagnostics::default(),
            memory_full: false,
            guidance: GuidanceState::default(),
            trim: TrimState {
                gain_rad_per_s: params.trim_gain_rad_per_s,
                ..TrimState::default()
            },
            settled: false,
        }
    }

    /// The power-up self-test's length, s: one slot (pulse + gap) per coil.
    pub fn selftest_duration_s(&self) -> f64 {
        let slot = self.p.selftest_pulse_s + self.p.selftest_gap_s;
        Coil::ALL.iter().map(|_| slot).sum()
    }

    /// True once the power-up self-test has finished (steering is gated until then).
    pub fn selftest_done(&self) -> bool {
        self.selftest_done
    }

    /// The parameters.
    pub fn params(&self) -> &EcuParams {
        &self.p
    }

    /// Where the ECU knows the wheels to be.
    pub fn position(&self) -> Position {
        self.position
    }

    /// The coil driven now.
    pub fn drive(&self) -> Option<(Circuit, Dir)> {
        self.drive
    }

    /// The stopping delay used to anticipate a return's stop with a WAS, s (learned).
    pub fn stop_delay_s(&self) -> f64 {
        self.stop_delay_s
    }

    /// The stopping delay used to anticipate a limit stop with a WAS, s (learned).
    pub fn limit_stop_delay_s(&self) -> f64 {
        self.limit_stop_delay_s
    }

    /// The guidance messages seen so far, by outcome.
    pub fn guidance_stats(&self) -> GuidanceStats {
        self.guidance.stats
    }

    /// True while guidance steers.
    pub fn guidance_active(&self) -> bool {
        self.guidance.active
    }

    /// The guidance target angle, rad (meaningful while guidance is active).
    pub fn guidance_target_rad(&self) -> f64 {
        self.guidance.target_rad
    }

    /// When `code` was latched, s (`None` if it never was).
    pub fn latched_at_s(&self, code: DiagCode) -> Option<f64> {
        self.latch.at(code)
    }

    /// The latched codes, in the order they were raised (the first
    /// [`sbs_control::MAX_DIAGNOSTICS`]; more light the lamp only).
    pub fn diagnostics(&self) -> Diagnostics {
        self.diagnostics
    }

    /// True when the main circuit is not available and steering goes through the
    /// auxiliary one.
    pub fn main_lost(&self) -> bool {
        self.main_lost
    }

    fn raise(&mut self, code: DiagCode, now_s: f64) {
        if self.latch.set(code, now_s) && !self.diagnostics.insert(code.code()) {
            self.memory_full = true;
        }
    }

    fn current_a(inputs: &ControllerInputs, c: Coil) -> f64 {
        libm::fabs(inputs.coil_current_a.get(ix(c)).copied().unwrap_or(0.0))
    }

    fn bus_v(inputs: &ControllerInputs, c: Coil) -> f64 {
        if c.is_aux() {
            inputs.aux_supply_voltage_v
        } else {
            inputs.supply_voltage_v
        }
    }

    fn bus_ok(&self, inputs: &ControllerInputs, c: Coil) -> bool {
        Self::bus_v(inputs, c) >= self.p.undervoltage_v
    }

    /// The main supply: latch under-voltage after its detection time. True while the
    /// supply is at or above the threshold.
    fn supervise_supply(&mut self, now_s: f64, inputs: &ControllerInputs) -> bool {
        let ok = inputs.supply_voltage_v >= self.p.undervoltage_v;
        if ok {
            self.under_since_s = None;
        } else {
            let since = *self.under_since_s.get_or_insert(now_s);
            if now_s - since >= self.p.undervoltage_detect_s - 1e-9 {
                self.raise(DiagCode::SupplyUnderVoltage, now_s);
            }
        }
        ok
    }

    fn switch(&mut self, k: usize, sw: &SwitchContacts, now_s: f64) -> Sw {
        let has_stop = sw.tongues().iter().any(|t| t.normally_closed);
        let (start, stop) = (sw.start_closed(), sw.stop_closed());
        let slot = self.switch_bad_since_s.get_mut(k);
        if has_stop && start && stop {
            // both tongues closed: a stuck contact; neither is trusted
            let since = slot.map_or(now_s, |s| *s.get_or_insert(now_s));
            if now_s - since >= self.p.switch_inconsistent_detect_s - 1e-9 {
                let code = if k == 0 {
                    DiagCode::B1Inconsistent
                } else {
                    DiagCode::B2Inconsistent
                };
                self.raise(code, now_s);
            }
            return Sw::Released;
        }
        if let Some(s) = slot {
            *s = None;
        }
        if start {
            Sw::Pressed
        } else if !stop {
            Sw::Hold
        } else {
            Sw::Released
        }
    }

    /// What the main switches ask for: a press needs both tongues of its switch to
    /// agree; both switches pressed is a conflict and holds.
    fn demand(&mut self, now_s: f64, inputs: &ControllerInputs) -> Demand {
        let l = self.switch(0, &inputs.b1, now_s);
        let r = self.switch(1, &inputs.b2, now_s);
        for (k, sw) in [(0, l), (1, r)] {
            let prev = self.prev_sw.get(k).copied().unwrap_or(Sw::Released);
            if let Some(since) = self.hold_from_rest_since_s.get_mut(k) {
                *since = match (prev, sw) {
                    (Sw::Released, Sw::Hold) => Some(now_s),
                    (Sw::Hold, Sw::Hold) => *since,
                    _ => None,
                };
            }
            if let Some(slot) = self.prev_sw.get_mut(k) {
                *slot = sw;
            }
        }
        match (l, r) {
            (Sw::Pressed, Sw::Pressed) => Demand::Hold,
            (Sw::Pressed, _) => Demand::Turn(Dir::Left),
            (_, Sw::Pressed) => Demand::Turn(Dir::Right),
            (Sw::Hold, _) | (_, Sw::Hold) => Demand::Hold,
            _ => Demand::Release,
        }
    }

    /// The WAS angle and filtered rate, when fitted and trusted.
    fn was(&mut self, now_s: f64, inputs: &ControllerInputs) -> Option<(f64, f64)> {
        let theta = wheel_angle_rad(inputs)?;
        if self.was_dead {
            return None;
        }
        if !theta.is_finite() || libm::fabs(theta) > self.p.was_range_rad {
            self.was_dead = true;
            self.raise(DiagCode::WasImplausible, now_s);
            return None;
        }
        // A sampled sensor (an ADC at 100 Hz) repeats its reading between samples: a
        // new sample is a reading that changed. Each one updates an alpha-beta tracker
        // of angle and rate (which averages the sensor's noise out of both); between
        // samples the angle is extrapolated at the tracked rate.
        let (alpha, beta) = (self.p.was_alpha, self.p.was_beta());
        if self.was_last_rad != Some(theta) {
            match self.was_sample {
                Some((est, t0)) => {
                    let dt = (now_s - t0).max(self.p.tick_s);
                    let predicted = est + self.rate_rad_s * dt;
                    let residual = theta - predicted;
                    self.was_sample = Some((predicted + alpha * residual, now_s));
                    self.rate_rad_s += beta * residual / dt;
                }
                None => self.was_sample = Some((theta, now_s)),
            }
        } else if self
            .was_sample
            .is_some_and(|(_, t0)| now_s - t0 > self.p.was_still_s)
        {
            // a reading repeated for several samples: the wheels stand still
            self.rate_rad_s = 0.0;
            self.was_sample = Some((theta, now_s));
        }
        self.was_last_rad = Some(theta);
        let (est, t0) = self.was_sample.unwrap_or((theta, now_s));
        let age = (now_s - t0).clamp(0.0, self.p.was_extrapolate_s);
        Some((est + self.rate_rad_s * age, self.rate_rad_s))
    }

    fn set_position(&mut self, pos: Position) {
        if pos == Position::Centre && self.position != Position::Centre {
            self.away_s = 0.0;
            self.toward_s = 0.0;
            self.return_on_main = false;
            self.return_moved = false;
            self.return_armed = false;
            self.return_blocked = false;
        }
        if let Position::Off(_) = pos {
            if self.position == Position::Centre {
                self.away_s = 0.0;
                self.toward_s = 0.0;
                self.return_on_main = false;
                self.return_moved = false;
            }
        }
        if pos != Position::Centre {
            self.away_in_p3_s = 0.0;
            self.away_in_p3_reckoned_s = 0.0;
        }
        self.position = pos;
    }

    /// The first tick: the state from the sensors (a real power-up).
    fn power_up(&mut self, now_s: f64, inputs: &ControllerInputs, was: Option<(f64, f64)>) {
        self.started = true;
        self.selftest_t0_s = now_s;
        let p3 = !inputs.photo(PhotoSensor::P3);
        self.prev_p3 = p3;
        self.prev_p1 = !inputs.photo(PhotoSensor::P1);
        self.prev_p2 = !inputs.photo(PhotoSensor::P2);
        if inputs.engine_running {
            self.engine_on_since_s = Some(now_s - self.p.engine_start_grace_s);
        }
        let band = self.p.centre_band_rad;
        self.position = match was {
            Some((t, _)) if t > band => Position::Off(Dir::Left),
            Some((t, _)) if t < -band => Position::Off(Dir::Right),
            Some(_) => Position::Centre,
            None if p3 => Position::Centre,
            None if !inputs.photo(PhotoSensor::P1) => Position::Off(Dir::Left),
            None if !inputs.photo(PhotoSensor::P2) => Position::Off(Dir::Right),
            None => {
                self.raise(DiagCode::PositionUnknown, now_s);
                Position::Unknown
            }
        };
        if let Position::Off(_) = self.position {
            self.away_s = self.p.limit_travel_s;
        }
    }

    /// Where the wheels are: from the WAS when trusted (P3 then checks it), else from
    /// the photo sensors' edges and the direction of the drive that moved them.
    fn track(&mut self, now_s: f64, inputs: &ControllerInputs, was: Option<(f64, f64)>) {
        let p3 = !inputs.photo(PhotoSensor::P3);
        let p1 = !inputs.photo(PhotoSensor::P1);
        let p2 = !inputs.photo(PhotoSensor::P2);
        let (entered, left) = (p3 && !self.prev_p3, !p3 && self.prev_p3);
        self.prev_p3 = p3;
        if p1 {
            self.at_limit_left = true;
        }
        if p2 {
            self.at_limit_right = true;
        }
        if let Some((theta, rate)) = was {
            self.track_was(now_s, p3, theta, rate);
            return;
        }
        if entered {
            self.set_position(Position::Centre);
        }
        if left {
            let moving = self.drive.map(|(_, d)| d).or_else(|| {
                (now_s - self.released_at_s <= self.p.coast_s)
                    .then_some(self.last_motion)
                    .flatten()
            });
            match moving {
                Some(d) => self.set_position(Position::Off(d)),
                None => {
                    self.raise(DiagCode::P3Implausible, now_s);
                    self.set_position(Position::Unknown);
                }
            }
        }
        let lost_limit = match self.position {
            Position::Off(Dir::Left) => !p1 && self.prev_p1,
            Position::Off(Dir::Right) => !p2 && self.prev_p2,
            _ => false,
        };
        if lost_limit
            && self
                .drive
                .is_some_and(|(_, d)| Position::Off(d.opposite()) == self.position)
        {
            self.return_moved = true;
        }
        self.prev_p1 = p1;
        self.prev_p2 = p2;
        for (seen, dir) in [(p1, Dir::Left), (p2, Dir::Right)] {
            if seen {
                if self.position != Position::Off(dir) {
                    self.set_position(Position::Off(dir));
                    self.toward_s = 0.0;
                }
                self.away_s = self.away_s.max(self.p.limit_travel_s);
            }
        }
        if self.position == Position::Centre && p3 && self.away_in_p3_s > self.p.p3_leave_timeout_s {
            // driven away for longer than the ring needs to leave the window
            self.raise(DiagCode::P3Implausible, now_s);
            if let Some(d) = self.last_motion {
                let away = self.away_in_p3_reckoned_s;
                self.set_position(Position::Off(d));
                self.away_s = away;
            }
        }
    }

    fn track_was(&mut self, now_s: f64, p3: bool, theta: f64, rate: f64) {
        let band = self.p.centre_band_rad;
        if p3 && libm::fabs(theta) > self.p.p3_plausible_rad {
            self.was_dead = true;
            self.raise(DiagCode::WasImplausible, now_s);
            return;
        }
        // a blind P3: the WAS crossed from one side to the other with no P3 edge
        let side = if theta > band {
            Some(Dir::Left)
        } else if theta < -band {
            Some(Dir::Right)
        } else {
            None
        };
        if libm::fabs(theta) > self.p.p3_plausible_rad {
            // far from centre: P3 cannot see the ring; the next crossing must show it
            self.p3_seen_since_side = false;
        }
        if p3 {
            self.p3_seen_since_side = true;
        }
        if let Some(s) = side {
            if self.was_side.is_some_and(|w| w != s) && !self.p3_seen_since_side {
                self.raise(DiagCode::P3MissedCrossing, now_s);
            }
            self.was_side = Some(s);
        }
        // learn the stopping delay: the run-on after a release over the rate then
        if let Some((theta0, rate0, t0, kind)) = self.stop_watch {
            if self.drive.is_some() {
                self.stop_watch = None;
            } else if libm::fabs(rate) < STOPPED_RAD_S || now_s - t0 > 0.2 {
                // the end angle at the last sample (not extrapolated)
                let end = self.was_sample.map_or(theta, |(a, _)| a);
                let est = (end - theta0) / rate0;
                // the first stop of each kind replaces the parameter, later ones are
                // averaged in; a stop away from centre short of the limits works
                // against the steering load and says nothing about either
                let slot = match kind {
                    StopKind::Toward => Some((&mut self.stop_delay_s, &mut self.stop_learned)),
                    StopKind::Limit => Some((&mut self.limit_stop_delay_s, &mut self.limit_stop_learned)),
                    StopKind::Away => None,
                };
                if let Some((slot, learned)) = slot.filter(|_| (0.005..=0.08).contains(&est)) {
                    *slot = if *learned { 0.5 * (*slot + est) } else { est };
                    *learned = true;
                }
                self.stop_watch = None;
            }
        }
        // the stop anticipated: where the wheels come to rest if released now
        let rest = theta + rate * self.stop_delay_s;
        let toward = self.drive.map(|(_, d)| d);
        let next = match self.position {
            Position::Centre | Position::Unknown => match side {
                Some(s) => Position::Off(s),
                None => Position::Centre,
            },
            Position::Off(Dir::Left) if side == Some(Dir::Right) => Position::Off(Dir::Right),
            Position::Off(Dir::Right) if side == Some(Dir::Left) => Position::Off(Dir::Left),
            // the anticipated stop reaches centre: centred, if a drive towards centre
            // is what moves the wheels (the ECU releases it now) or they are inside the
            // centre band; wheels coasting to rest outside it after a drive was cut
            // short (a hold, a press) are still off centre, and the return resumes
            Position::Off(Dir::Left) if rest <= 0.0 && (toward == Some(Dir::Right) || side.is_none()) => {
                Position::Centre
            }
            Position::Off(Dir::Right) if rest >= 0.0 && (toward == Some(Dir::Left) || side.is_none()) => {
                Position::Centre
            }
            keep => keep,
        };

        if next != self.position {
            self.set_position(next);
        }
    }

    /// The main circuit's supply of steering: engine, pressure, coils, supply.
    fn main_available(&mut self, now_s: f64, inputs: &ControllerInputs) -> bool {
        if inputs.engine_running {
            self.engine_on_since_s.get_or_insert(now_s);
        } else {
            self.engine_on_since_s = None;
        }
        let ready = self
            .engine_on_since_s
            .is_some_and(|t| now_s - t >= self.p.engine_start_grace_s - 1e-9);
        // a transducer below the threshold, or a pressure switch open, is pressure lost
        let low = match inputs.main_pressure {
            Some(PressureSignal::Transducer { pressure_pa }) => {
                Some(pressure_pa.is_nan() || pressure_pa < self.p.min_main_pressure_pa)
            }
            Some(PressureSignal::Switch { closed }) => Some(!closed),
            None => None,
        };
        match low {
            Some(true) if ready => {
                let since = *self.pressure_low_since_s.get_or_insert(now_s);
                if now_s - since >= self.p.pressure_lost_detect_s - 1e-9 {
                    self.raise(DiagCode::PressureLost, now_s);
                    self.main_lost = true;
                }
            }
            _ => self.pressure_low_since_s = None,
        }
        // a main supply gone for longer than a dropout: the auxiliary one steers
        let supply_gone = self
            .under_since_s
            .is_some_and(|t| now_s - t >= self.p.supply_failover_s - 1e-9);
        ready && !self.main_lost && !supply_gone
    }

    /// True while the driven coil's armature is in: its current has reached the pull
    /// current during this drive and is still at 0.8 × the hold current (above the
    /// armature's drop-out), or, without a hold phase, at the pull current.
    fn coil_held(&mut self, inputs: &ControllerInputs, c: Coil) -> bool {
        let i = Self::current_a(inputs, c);
        if i >= self.p.coil_pull_current_a {
            self.pulled = true;
        }
        let floor = if self.p.hold_current_a > 0.0 {
            (0.8 * self.p.hold_current_a).min(self.p.coil_pull_current_a)
        } else {
            self.p.coil_pull_current_a
        };
        self.pulled && i >= floor
    }

    /// The dead reckoning of the drive held over the last tick, counted while its coil
    /// has pulled.
    fn reckon(&mut self, inputs: &ControllerInputs) {
        let Some((circuit, dir)) = self.drive else {
            self.no_motion_s = 0.0;
            return;
        };
        if !self.coil_held(inputs, coil_of(circuit, dir)) {
            self.no_motion_s = 0.0;
            return;
        }
        // the sensor the ring must leave: P3 from centre, the limit sensor of the side
        // a drive towards centre leaves
        let leaving = match self.position {
            Position::Centre => Some(PhotoSensor::P3),
            Position::Off(Dir::Left) if dir == Dir::Right => Some(PhotoSensor::P1),
            Position::Off(Dir::Right) if dir == Dir::Left => Some(PhotoSensor::P2),
            _ => None,
        };
        let still_seen = leaving.is_some_and(|s| !inputs.photo(s));
        if circuit == Circuit::Main && still_seen {
            self.no_motion_s += self.p.tick_s;
        } else {
            self.no_motion_s = 0.0;
        }
        if let (Circuit::Main, Position::Off(side)) = (circuit, self.position) {
            if side != dir {
                self.return_on_main = true;
            }
        }
        self.last_motion = Some(dir);
        match dir {
            Dir::Left => self.at_limit_right = false,
            Dir::Right => self.at_limit_left = false,
        }
        let dt = self.p.tick_s
            * match circuit {
                Circuit::Main => 1.0,
                Circuit::Aux => self.p.aux_speed_ratio,
            };
        match self.position {
            Position::Centre => {
                self.away_in_p3_s += self.p.tick_s;
                self.away_in_p3_reckoned_s += dt;
            }
            Position::Off(side) if side == dir => self.away_s += dt,
            Position::Off(_) => self.toward_s += dt,
            Position::Unknown => {}
        }
    }

    /// True when a turn towards `dir` must not be driven: the limit sensor has been
    /// seen, or the WAS anticipates the stop beyond the limit angle (latched like the
    /// photo sensor: the rate falls once the coil is released, and the limit must not
    /// let go then).
    fn at_limit(&mut self, dir: Dir, was: Option<(f64, f64)>) -> bool {
        let photo = match dir {
            Dir::Left => self.at_limit_left,
            Dir::Right => self.at_limit_right,
        };
        let was = was.is_some_and(|(theta, rate)| match dir {
            Dir::Left => theta + rate.max(0.0) * self.limit_stop_delay_s >= self.p.limit_angle_rad,
            Dir::Right => theta + rate.min(0.0) * self.limit_stop_delay_s <= -self.p.limit_angle_rad,
        });
        if was {
            match dir {
                Dir::Left => self.at_limit_left = true,
                Dir::Right => self.at_limit_right = true,
            }
        }
        photo || was
    }

    /// The circuit that steers now, or none (fail-silent).
    fn circuit(&self, main: bool, inputs: &ControllerInputs) -> Option<Circuit> {
        let usable = |c: &[Coil]| c.iter().all(|&c| !self.disabled.get(c));
        if main && usable(&[Coil::Sa, Coil::Sb]) {
            Some(Circuit::Main)
        } else if inputs.aux_supply_voltage_v >= self.p.undervoltage_v && usable(&[Coil::AuxSa, Coil::AuxSb])
        {
            Some(Circuit::Aux)
        } else {
            None
        }
    }

    /// What should be driven this tick.
    fn decide(
        &mut self,
        now_s: f64,
        inputs: &ControllerInputs,
        demand: Demand,
        main: bool,
        was: Option<(f64, f64)>,
    ) -> Option<(Circuit, Dir)> {
        let circuit = self.circuit(main, inputs);
        // Fig 8's start switches steer the auxiliary circuit directly, as wired
        let aux_press = match (inputs.aux_b1.start_closed(), inputs.aux_b2.start_closed()) {
            (true, false) => Some(Dir::Left),
            (false, true) => Some(Dir::Right),
            _ => None,
        };
        let want = if let Some(d) = aux_press {
            self.return_armed = false;
            let aux_ok = inputs.aux_supply_voltage_v >= self.p.undervoltage_v;
            (aux_ok && !self.at_limit(d, was)).then_some((Circuit::Aux, d))
        } else {
            match demand {
                Demand::Turn(d) => {
                    self.return_armed = true;
                    self.return_blocked = false;
                    if self.at_limit(d, was) {
                        None
                    } else {
                        circuit.map(|c| (c, d))
                    }
                }
                Demand::Hold => None,
                Demand::Release if self.guidance.active => self
                    .guidance_drive(now_s, was)
                    .and_then(|d| circuit.map(|c| (c, d))),
                Demand::Release => match self.return_due(now_s, inputs, was) {
                    Some(d) => circuit.map(|c| (c, d)),
                    None if circuit == Some(Circuit::Main) => {
                        self.trim_due(now_s, inputs, was).map(|d| (Circuit::Main, d))
                    }
                    None => None,
                },
            }
        };
        if !matches!(demand, Demand::Release) || aux_press.is_some() || self.guidance.active {
            // the driver (or guidance) steers: a trim ends, and its misses are forgotten
            self.trim.pulse = None;
            self.trim.judge = None;
            self.trim.misses = 0.0;
            self.trim.pulses = 0.0;
        }
        let asked = aux_press.is_some()
            || matches!(demand, Demand::Turn(_))
            || (demand == Demand::Release && self.return_due_quiet());
        self.no_steering = circuit.is_none() && asked;
        if self.no_steering {
            self.raise(DiagCode::NoSteeringLeft, now_s);
        }
        if let Some((Circuit::Aux, _)) = want {
            if !inputs.engine_running {
                self.raise(DiagCode::AuxiliarySteering, now_s);
            }
        }
        want
    }

    /// The guidance channel: check this tick's message (tag, order, age), follow a
    /// rate target, end guidance on the timeout, a lost WAS or the driver's override.
    fn guidance_input(
        &mut self,
        now_s: f64,
        inputs: &ControllerInputs,
        demand: Demand,
        was: Option<(f64, f64)>,
    ) {
        let p = self.p;
        let g = &mut self.guidance;
        let mut rejected = false;
        let mut refused = false;
        if let Some(cmd) = inputs.guidance {
            if !guidance::verify(&p.guidance_key, &cmd) {
                g.stats.bad_mac = g.stats.bad_mac.saturating_add(1);
                rejected = true;
            } else if g.seq.is_some_and(|last| cmd.sequence <= last) {
                g.stats.replayed = g.stats.replayed.saturating_add(1);
                rejected = true;
            } else if !(cmd.timestamp_s >= now_s - p.guidance_max_age_s - 1e-9
                && cmd.timestamp_s <= now_s + p.guidance_max_lead_s + 1e-9)
            {
                g.stats.stale = g.stats.stale.saturating_add(1);
                rejected = true;
            } else {
                g.stats.accepted = g.stats.accepted.saturating_add(1);
                g.seq = Some(cmd.sequence);
                g.last_valid_s = Some(now_s);
                let lim = p.limit_angle_rad;
                match cmd.target {
                    GuidanceTarget::Angle { wheel_angle_rad } if wheel_angle_rad.is_finite() => {
                        g.target_rad = wheel_angle_rad.clamp(-lim, lim);
                        g.rate_rad_s = None;
                    }
                    GuidanceTarget::Rate { wheel_rate_rad_s } if wheel_rate_rad_s.is_finite() => {
                        if g.rate_rad_s.is_none() || !g.active {
                            g.target_rad = was.map_or(0.0, |(theta, _)| theta);
                        }
                        g.rate_rad_s = Some(wheel_rate_rad_s);
                    }
                    _ => {}
                }
                if !g.active && !g.overridden {
                    if was.is_some() {
                        g.active = true;
                        g.moving = None;
                        // guidance owns the angle now: no automatic return after it
                        self.return_armed = false;
                    } else {
                        refused = true;
                    }
                }
            }
        }
        let g = &mut self.guidance;
        let silent = g
            .last_valid_s
            .is_none_or(|t| now_s - t > p.guidance_timeout_s + 1e-9);
        if silent {
            g.overridden = false;
        }
        let mut lost = false;
        if g.active {
            let driver =
                demand != Demand::Release || inputs.aux_b1.start_closed() || inputs.aux_b2.start_closed();
            if driver {
                // the driver's lever always wins, and ends this guidance session
                g.active = false;
                g.overridden = true;
            } else if silent || was.is_none() {
                g.active = false;
                lost = true;
            } else if let Some(r) = g.rate_rad_s {
                let lim = p.limit_angle_rad;
                g.target_rad = (g.target_rad + r * p.tick_s).clamp(-lim, lim);
            }
        }
        if rejected {
            self.raise(DiagCode::GuidanceRejected, now_s);
        }
        if lost || refused {
            self.raise(DiagCode::GuidanceLost, now_s);
        }
    }

    /// Guidance's drive: towards the target when the wheels are further from it than
    /// the deadband, released when the anticipated stop reaches it. A new correction
    /// waits until the wheels have coasted to rest after the last drive (`coast_s`):
    /// the WAS tracker's rate lags the stop, and a correction on its extrapolation
    /// would chase a phantom overshoot.
    fn guidance_drive(&mut self, now_s: f64, was: Option<(f64, f64)>) -> Option<Dir> {
        let (theta, rate) = was?;
        let target = self.guidance.target_rad;
        let rest = theta + rate * self.stop_delay_s;
        let band = self.p.guidance_deadband_rad;
        let settled = self.drive.is_some() || now_s - self.released_at_s >= self.p.coast_s - 1e-9;
        let next = match self.guidance.moving {
            Some(Dir::Left) if rest < target => Some(Dir::Left),
            Some(Dir::Right) if rest > target => Some(Dir::Right),
            Some(_) => None,
            None if !settled => None,
            None if theta < target - band => Some(Dir::Left),
            None if theta > target + band => Some(Dir::Right),
            None => None,
        };
        let next = next.filter(|&d| !self.at_limit(d, was));
        self.guidance.moving = next;
        next
    }

    /// The centring trim's drive, with a trusted WAS, the lever released and no return
    /// due: when the wheels have come to rest (`coast_s` after the last drive) further
    /// than `trim_threshold_rad` and less than `trim_max_rad` from centre, a pulse of
    /// the main valve towards centre, on after the coil has pulled for `trim_aim` of
    /// the error over the learned gain (`trim_gain_rad_per_s`), in whole ticks. Each
    /// pulse is judged at the next rest: its step teaches the gain, and `trim_tries`
    /// pulses in a row that miss end the trim until the driver steers. Only after a
    /// drive (never at power-up); never with a fault's code latched (a fault's safe
    /// state is not the trim's to change; [`DiagCode::is_transient`] codes do not
    /// count) or the main circuit given up.
    fn trim_due(&mut self, now_s: f64, inputs: &ControllerInputs, was: Option<(f64, f64)>) -> Option<Dir> {
        let p = &self.p;
        let raw = match (was, wheel_angle_rad(inputs)) {
            (Some(_), Some(raw))
                if p.trim_threshold_rad > 0.0 && !self.main_lost && !self.latch.any_fault() =>
            {
                raw
            }
            _ => {
                self.trim.pulse = None;
                self.trim.mean = (0.0, 0.0);
                return None;
            }
        };
        if let Some(mut pulse) = self.trim.pulse {
            let driven = self.drive == Some((Circuit::Main, pulse.dir));
            if driven && self.pulled && pulse.pulled_s.is_none() {
                pulse.pulled_s = Some(now_s);
            }
            let done = pulse
                .pulled_s
                .is_some_and(|t| now_s - t >= pulse.on_s - 0.5 * p.tick_s);
            // a coil that does not pull within the peak's longest time plus the coil's
            // rise is not the trim's to diagnose (the coil supervision does): give up
            let stale = pulse.pulled_s.is_none() && now_s - pulse.asked_s > p.peak_max_s + p.coil_settle_s;
            if done || stale {
                self.trim.pulse = None;
                self.trim.judge = done.then_some((pulse.from_rad, pulse.dir, pulse.on_s));
                if stale {
                    // counted as a miss, so a coil that never pulls is not asked forever
                    self.trim.misses += 1.0;
                }
                return None;
            }
            self.trim.pulse = Some(pulse);
            return Some(pulse.dir);
        }
        // only after a drive (a return, a turn): never at power-up, so the ECU does not
        // move wheels that nobody has steered
        let after_drive = self.released_at_s.is_finite();
        if self.drive.is_some() || !after_drive || now_s - self.released_at_s < p.coast_s - 1e-9 {
            self.trim.mean = (0.0, 0.0);
            return None;
        }
        // the rest angle: the mean of the raw readings over `trim_average_s` (the
        // tracker's estimate keeps too much of the sensor's noise for a 0.2° decision)
        let (sum, n) = self.trim.mean;
        let (sum, n) = (sum + raw, n + 1.0);
        if n * p.tick_s < p.trim_average_s - 1e-9 {
            self.trim.mean = (sum, n);
            return None;
        }
        self.trim.mean = (0.0, 0.0);
        let theta = sum / n;
        let err = libm::fabs(theta);
        if let Some((from, dir, on_s)) = self.trim.judge.take() {
            let toward = match dir {
                Dir::Left => 1.0,
                Dir::Right => -1.0,
            };
            let step = (theta - from) * toward;
            // a step clear of the WAS's noise measures the gain: the newest measurement
            // is used (the pulse-to-step curve is convex, so the gain of a pulse near
            // the next one's length is the best guess), moved at most threefold a
            // time so that one disturbed stop cannot throw it far
            if step > 0.25 * p.trim_threshold_rad && on_s >= p.tick_s - 1e-9 {
                let g = self.trim.gain_rad_per_s;
                self.trim.gain_rad_per_s = (step / on_s).clamp(g / 3.0, 3.0 * g);
            } else if step <= 0.25 * p.trim_threshold_rad {
                // too short to move the wheels clear of the noise: twice as long next
                self.trim.gain_rad_per_s *= 0.5;
            }
            // a pulse that did not take a quarter of the error out (no motion, or an
            // overshoot) is a miss; one that landed inside the threshold clears them
            if err <= p.trim_threshold_rad {
                self.trim.misses = 0.0;
            } else if err > 0.75 * libm::fabs(from) {
                self.trim.misses += 1.0;
            }
        }
        let spent = self.trim.misses >= p.trim_tries || self.trim.pulses >= TRIM_MAX_PULSES;
        if err <= p.trim_threshold_rad || err >= p.trim_max_rad || spent {
            return None;
        }
        self.trim.pulses += 1.0;
        let dir = if theta > 0.0 { Dir::Right } else { Dir::Left };
        let pulse = TrimPulse {
            dir,
            from_rad: theta,
            asked_s: now_s,
            // whole ticks, at least one
            on_s: round_ticks(p.trim_aim * err / self.trim.gain_rad_per_s, p.tick_s),
            pulled_s: None,
        };
        self.trim.pulse = Some(pulse);
        Some(dir)
    }

    fn return_due_quiet(&self) -> bool {
        matches!(self.position, Position::Off(_)) && self.return_armed && !self.return_blocked
    }

    /// The direction of a due automatic return, after its budget and the opposite
    /// limit have been checked.
    fn return_due(&mut self, now_s: f64, inputs: &ControllerInputs, was: Option<(f64, f64)>) -> Option<Dir> {
        if !self.return_due_quiet() {
            return None;
        }
        let Position::Off(side) = self.position else {
            return None;
        };
        let toward = side.opposite();
        let budget = (self.p.return_budget_ratio * self.away_s + self.p.return_budget_margin_s)
            .min(self.p.return_timeout_s);
        let opposite_limit = match toward {
            Dir::Left => !inputs.photo(PhotoSensor::P1),
            Dir::Right => !inputs.photo(PhotoSensor::P2),
        };
        // with a trusted WAS the centre is its own; the budget is for P3 only
        let over = was.is_none() && self.toward_s > budget;
        if over && self.return_on_main && !self.return_moved && !self.main_lost {
            // the main circuit drove the whole return and no sensor saw the ring move:
            // a blind P3 or no motion, which the photo sensors cannot tell apart. The
            // return stops (E81, as for a blind P3: no drive on a guess) and the main
            // circuit is given up (E88): the lever steers through the auxiliary one.
            self.raise(DiagCode::SpoolStuck, now_s);
            self.main_lost = true;
        }
        if over || opposite_limit {
            self.raise(DiagCode::ReturnTimeout, now_s);
            self.return_blocked = true;
            self.position = Position::Unknown;
            return None;
        }
        Some(toward)
    }

    /// Drive the chosen coil through the interlock: a coil steering the other way
    /// must have released (current below `coil_release_current_a`, then the dead
    /// time) before this one is driven. Released coils decay fast.
    fn actuate(
        &mut self,
        now_s: f64,
        inputs: &ControllerInputs,
        want: Option<(Circuit, Dir)>,
        was: Option<(f64, f64)>,
    ) -> ControllerOutputs {
        if want != self.drive {
            if let Some((c, d)) = self.drive.take() {
                // a trim pulse's run-on after a few ms of drive says nothing about a
                // return's stop, whose delay the stop watch learns
                let trimmed = self.trim.judge.is_some() || self.trim.pulse.is_some();
                self.stop_watch = was
                    .filter(|(_, rate)| !trimmed && libm::fabs(*rate) > MOVING_RAD_S)
                    .map(|(theta, rate)| {
                        let kind = if theta * rate < 0.0 {
                            StopKind::Toward
                        } else if libm::fabs(theta) > self.p.limit_angle_rad - LIMIT_ZONE_RAD {
                            StopKind::Limit
                        } else {
                            StopKind::Away
                        };
                        (theta, rate, now_s, kind)
                    });
                self.releasing.set(coil_of(c, d), true);
                self.released_at_s = now_s;
                self.released_dir = Some(d);
            }
        }
        for c in Coil::ALL {
            if self.releasing.get(c) && Self::current_a(inputs, c) < self.p.coil_release_current_a {
                self.releasing.set(c, false);
            }
        }
        if let (None, Some((circuit, dir))) = (self.drive, want) {
            let against = dir.opposite();
            let busy = Coil::ALL.iter().any(|&c| {
                dir_of(c) == Some(against)
                    && (self.releasing.get(c) || Self::current_a(inputs, c) >= self.p.coil_release_current_a)
            });
            let dead = self.released_dir == Some(against)
                && now_s - self.released_at_s < self.p.interlock_dead_time_s - 1e-9;
            let coil = coil_of(circuit, dir);
            if !busy && !dead && !self.disabled.get(coil) {
                self.releasing.set(coil, false);
                self.drive = Some((circuit, dir));
                self.drive_since_s = now_s;
                self.peak_done = false;
                self.pulled = false;
            }
        }
        let mut out = ControllerOutputs::default();
        if let Some((circuit, dir)) = self.drive {
            let coil = coil_of(circuit, dir);
            out.set_coil(coil, self.peak_and_hold(now_s, inputs, coil));
        }
        self.preexcited = None;
        if let Some(coil) = self.preexcite_coil(now_s, inputs, want) {
            // the supply itself up to the pre-excitation current, then its holding duty
            let level = if Self::current_a(inputs, coil) < self.p.preexcite_current_a {
                1.0
            } else {
                self.duty_for(inputs, coil, self.p.preexcite_current_a)
            };
            out.set_coil(coil, Drive::Duty(level));
            self.preexcited = Some(coil);
        }
        for c in Coil::ALL {
            if self.releasing.get(c) && self.p.fast_decay && self.bus_ok(inputs, c) && !self.disabled.get(c) {
                out.set_coil(c, Drive::Duty(-1.0));
            }
        }
        let aux_steering = matches!(self.drive, Some((Circuit::Aux, _)));
        if aux_steering || self.shutoff_hold {
            for v in [Coil::V1, Coil::V2] {
                if !self.disabled.get(v) {
                    out.set_coil(v, Drive::On);
                }
            }
        }
        if aux_steering {
            out.aux_motor = Drive::On;
        }
        out
    }

    /// The duty that holds `coil` at `current_a` on its present supply (open loop, on
    /// the nominal resistance), 0..1.
    fn duty_for(&self, inputs: &ControllerInputs, coil: Coil, current_a: f64) -> f64 {
        let r = self.p.coil_resistance_ohm.get(ix(coil)).copied().unwrap_or(0.0);
        let bus = Self::bus_v(inputs, coil);
        if bus > 1.0 {
            (current_a * r / bus).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// The driven coil's level: the peak (`peak_duty`) until its current reaches
    /// `peak_current_a` or `peak_max_s` has passed; then the hold duty that keeps
    /// `hold_current_a` once the current has reached `peak_current_a` (the armature is
    /// in), the supply itself until then (a boost never lasts beyond `peak_max_s`),
    /// and full drive throughout without a hold phase. A held current that falls under
    /// 0.8 × the hold current (a supply dropout) starts a new peak.
    fn peak_and_hold(&mut self, now_s: f64, inputs: &ControllerInputs, coil: Coil) -> Drive {
        let i = Self::current_a(inputs, coil);
        if i >= self.p.peak_current_a {
            self.peak_done = true;
        } else if self.peak_done && i < 0.8 * self.p.hold_current_a {
            // the current fell under the hold (a supply dropout): the armature may have
            // dropped out, so pull it in again with a new peak
            self.peak_done = false;
            self.drive_since_s = now_s;
        }
        let boost = !self.peak_done && now_s - self.drive_since_s < self.p.peak_max_s - 1e-9;
        let level = if boost {
            // a trim pulse is not boosted: the current then rises slowly through the
            // pick-up and the pulse's length after the pull is what sizes its step
            if self.trim.pulse.is_some() {
                1.0
            } else {
                self.p.peak_duty
            }
        } else if self.peak_done && self.p.hold_current_a > 0.0 {
            self.duty_for(inputs, coil, self.p.hold_current_a)
        } else {
            1.0
        };
        if level == 1.0 {
            Drive::On
        } else {
            Drive::Duty(level)
        }
    }

    /// The coil to pre-excite this tick: nothing is driven, one switch has been at its
    /// third step since it left rest for less than `preexcite_max_s` (the lever on its
    /// way to the start tongue), the other is at rest, the turn is allowed (no limit),
    /// and the interlock would let that coil be driven now.
    fn preexcite_coil(
        &mut self,
        now_s: f64,
        inputs: &ControllerInputs,
        want: Option<(Circuit, Dir)>,
    ) -> Option<Coil> {
        if self.p.preexcite_current_a <= 0.0 || self.drive.is_some() || want.is_some() {
            return None;
        }
        let fresh = |s: Option<&Option<f64>>| {
            s.copied()
                .flatten()
                .is_some_and(|t| now_s - t < self.p.preexcite_max_s - 1e-9)
        };
        let rest = |k: usize| self.prev_sw.get(k) == Some(&Sw::Released);
        let dir = if fresh(self.hold_from_rest_since_s.first()) && rest(1) {
            Dir::Left
        } else if fresh(self.hold_from_rest_since_s.get(1)) && rest(0) {
            Dir::Right
        } else {
            return None;
        };
        if self.no_steering || self.at_limit_latched(dir) {
            return None;
        }
        let main = self.main_ok;
        let circuit = self.circuit(main, inputs)?;
        let coil = coil_of(circuit, dir);
        let against = dir.opposite();
        let busy = Coil::ALL.iter().any(|&c| {
            dir_of(c) == Some(against)
                && (self.releasing.get(c) || Self::current_a(inputs, c) >= self.p.coil_release_current_a)
        });
        let dead = self.released_dir == Some(against)
            && now_s - self.released_at_s < self.p.interlock_dead_time_s - 1e-9;
        let ok = !busy
            && !dead
            && !self.disabled.get(coil)
            && !self.releasing.get(coil)
            && self.bus_ok(inputs, coil);
        ok.then_some(coil)
    }

    fn at_limit_latched(&self, dir: Dir) -> bool {
        match dir {
            Dir::Left => self.at_limit_left,
            Dir::Right => self.at_limit_right,
        }
    }

    /// Compare each coil's current with the drive held over the last tick, once the
    /// drive and its supply have been steady for `coil_settle_s`.
    fn coil_diagnostics(&mut self, now_s: f64, inputs: &ControllerInputs) {
        for c in Coil::ALL {
            let level = self.level.get(c);
            let since = self.steady_since_s.get(c);
            let bus = Self::bus_v(inputs, c);
            if !self.bus_ok(inputs, c) || self.disabled.get(c) || now_s - since < self.p.coil_settle_s - 1e-9
            {
                continue;
            }
            let r = self
                .p
                .coil_resistance_ohm
                .get(ix(c))
                .copied()
                .unwrap_or(f64::INFINITY);
            let full_a = bus / r;
            let i = Self::current_a(inputs, c);
            let fault = if level > 0.1 {
                let expected = level * full_a;
                if i < self.p.coil_open_fraction * expected {
                    Some(CoilFault::Open)
                } else if i > self.p.coil_short_fraction * expected {
                    Some(CoilFault::Short)
                } else {
                    None
                }
            } else if level == 0.0 && i > self.p.coil_stuck_on_fraction * full_a {
                Some(CoilFault::StuckOn)
            } else {
                None
            };
            if let Some(f) = fault {
                self.raise(DiagCode::Coil(c, f), now_s);
                self.disabled.set(c, true);
                if !c.is_aux() {
                    self.main_lost = true;
                    if f == CoilFault::StuckOn {
                        self.shutoff_hold = true;
                    }
                }
            }
        }
    }

    /// Remember this tick's drive levels: a change (or a supply out of range) restarts
    /// the settling time.
    fn remember(&mut self, now_s: f64, inputs: &ControllerInputs, out: &ControllerOutputs) {
        for c in Coil::ALL {
            let level = out.coil(c).level();
            if level != self.level.get(c) || !self.bus_ok(inputs, c) {
                self.steady_since_s.set(c, now_s);
            }
            self.level.set(c, level);
        }
    }
}

impl Ecu {
    /// The warning lamp, the buzzer and the diagnostics of `out`.
    fn lamps(&self, out: &mut ControllerOutputs, main_unavailable: bool) {
        let any_fault = self
            .diagnostics
            .codes()
            .iter()
            .any(|&n| DiagCode::from_code(n).is_some_and(DiagCode::is_fault));
        let on_aux = main_unavailable || matches!(self.drive, Some((Circuit::Aux, _)));
        out.warning_lamp = any_fault || self.memory_full || on_aux || self.no_steering || self.sensors_bad;
        out.buzzer = matches!(self.drive, Some((Circuit::Aux, _)))
            || self.return_blocked
            || self.no_steering
            || self.sensors_bad;
        out.diagnostics = self.diagnostics;
    }

    /// One tick of the power-up self-test. Each coil in turn (S-A, S-B, aux S-A, aux
    /// S-B, V1, V2) gets a continuity pulse of `selftest_pulse_s` from its supply (a
    /// coil whose supply is under-voltage is skipped), is judged at the pulse's end
    /// (under `selftest_open_fraction` × V/R: open; over `coil_short_fraction` × V/R:
    /// short; the coil code latched, the driver disabled, a main coil hands steering to
    /// the auxiliary circuit), and decays fast in the `selftest_gap_s` that follows, so
    /// two coils never carry a drive together. At the end, the sensors' plausibility:
    /// two photo sensors seeing the ring at once is E86 (steering off); a WAS reading
    /// against a limit sensor that sees the ring is E83 (the WAS ignored).
    fn selftest_step(&mut self, now_s: f64, inputs: &ControllerInputs) -> ControllerOutputs {
        let mut out = ControllerOutputs::default();
        let (pulse, gap) = (self.p.selftest_pulse_s, self.p.selftest_gap_s);
        let mut start = self.selftest_t0_s;
        for c in Coil::ALL {
            let pulse_end = start + pulse;
            let slot_end = pulse_end + gap;
            let i = Self::current_a(inputs, c);
            if now_s >= start - 1e-9 && now_s < pulse_end - 1e-9 {
                if self.bus_ok(inputs, c) {
                    out.set_coil(c, Drive::On);
                    self.selftest_pulsed.set(c, true);
                }
            } else if now_s >= pulse_end - 1e-9 && now_s < slot_end - 1e-9 {
                if self.selftest_pulsed.get(c) && !self.selftest_judged.get(c) {
                    self.selftest_judged.set(c, true);
                    let r = self
                        .p
                        .coil_resistance_ohm
                        .get(ix(c))
                        .copied()
                        .unwrap_or(f64::INFINITY);
                    let full_a = Self::bus_v(inputs, c) / r;
                    let fault = if i < self.p.selftest_open_fraction * full_a {
                        Some(CoilFault::Open)
                    } else if i > self.p.coil_short_fraction * full_a {
                        Some(CoilFault::Short)
                    } else {
                        None
                    };
                    if let Some(f) = fault {
                        self.raise(DiagCode::Coil(c, f), now_s);
                        self.disabled.set(c, true);
                        if !c.is_aux() {
                            self.main_lost = true;
                        }
                    }
                }
                if self.p.fast_decay && i >= self.p.coil_release_current_a && !self.disabled.get(c) {
                    out.set_coil(c, Drive::Duty(-1.0));
                }
            }
            start = slot_end;
        }
        if now_s >= start - 1e-9 {
            self.selftest_done = true;
            let seen = [PhotoSensor::P1, PhotoSensor::P2, PhotoSensor::P3].map(|s| !inputs.photo(s));
            if seen.iter().filter(|&&x| x).count() > 1 {
                self.sensors_bad = true;
                self.raise(DiagCode::SensorsContradict, now_s);
            }
            if let (Some(theta), false) = (wheel_angle_rad(inputs), self.was_dead) {
                let far = self.p.limit_angle_rad - self.p.p3_plausible_rad;
                let [p1, p2, _] = seen;
                if (p1 && theta < far) || (p2 && theta > -far) {
                    self.was_dead = true;
                    self.raise(DiagCode::WasImplausible, now_s);
                }
            }
        }
        out
    }

    /// With a trusted WAS, the wheels' motion against the commands: moving further than
    /// `unintended_angle_rad` from where they came to rest with no steering coil driven
    /// (and the coast time past) while moving at over 5 °/s is unintended steering (E87: V1/V2 closed, the main
    /// circuit given up); a steering coil pulled for `stuck_detect_s` with less than
    /// `stuck_angle_rad` of motion is a stuck spool (E88: that circuit given up).
    fn supervise_motion(&mut self, now_s: f64, inputs: &ControllerInputs, was: Option<(f64, f64)>) {
        let Some((theta, rate)) = was else {
            self.rest_ref_rad = None;
            self.drive_start_rad = None;
            self.held_since_s = None;
            // the photo sensors only: a pulled main coil that leaves the ring in the
            // window it must leave (P3 from centre, the limit sensor in a return) for
            // `stuck_detect_s` is no motion (the ring leaves either window in ≤ 36 ms
            // at the full rod speed): the auxiliary circuit takes over the drive
            if self.no_motion_s >= self.p.stuck_detect_s - 1e-9 && !self.main_lost {
                self.raise(DiagCode::SpoolStuck, now_s);
                self.main_lost = true;
                self.no_motion_s = 0.0;
                if let Position::Off(_) = self.position {
                    // the drive towards centre moved nothing: the return starts afresh
                    self.toward_s = 0.0;
                }
            }
            return;
        };
        match self.drive {
            None => {
                self.drive_start_rad = None;
                self.held_since_s = None;
                if now_s - self.released_at_s < self.p.coast_s - 1e-9 {
                    self.rest_ref_rad = None;
                    return;
                }
                let rest = *self.rest_ref_rad.get_or_insert(theta);
                // moving (over 5 °/s, far above the valve leakage's ≈ 0.04 °/s) and
                // already further than the threshold from the rest angle
                if libm::fabs(theta - rest) > self.p.unintended_angle_rad && libm::fabs(rate) > MOVING_RAD_S {
                    self.raise(DiagCode::UnintendedSteering, now_s);
                    self.shutoff_hold = true;
                    self.main_lost = true;
                    self.rest_ref_rad = Some(theta);
                }
            }
            Some((circuit, dir)) => {
                self.rest_ref_rad = None;
                let start = *self.drive_start_rad.get_or_insert(theta);
                if !self.coil_held(inputs, coil_of(circuit, dir)) {
                    self.held_since_s = None;
                    return;
                }
                let since = *self.held_since_s.get_or_insert(now_s);
                if now_s - since >= self.p.stuck_detect_s - 1e-9
                    && libm::fabs(theta - start) < self.p.stuck_angle_rad
                {
                    self.raise(DiagCode::SpoolStuck, now_s);
                    match circuit {
                        Circuit::Main => self.main_lost = true,
                        Circuit::Aux => {
                            self.disabled.set(Coil::AuxSa, true);
                            self.disabled.set(Coil::AuxSb, true);
                        }
                    }
                    self.held_since_s = None;
                }
            }
        }
    }
}

impl Controller for Ecu {
    fn tick_s(&self) -> f64 {
        self.p.tick_s
    }

    fn step(&mut self, now_s: f64, inputs: &ControllerInputs) -> ControllerOutputs {
        let out = self.tick(now_s, inputs);
        self.settled = self.settled_at(now_s, inputs, &out);
        out
    }
}

impl Ecu {
    /// Whether the last step left the ECU settled: nothing it does can depend on the
    /// time while its inputs stand still ([`Ecu::settled_at`]). Half of the skip
    /// promise ([`Controller::quiet`]): a caller that also finds that the step left
    /// the state as it found it (`==` on the whole `Ecu`, which a copy taken before
    /// the step tells) knows that every further step with the same inputs finds the
    /// same state and the same inputs and returns the same outputs, except for what it
    /// reads of `now_s`, and in a settled state every comparison with `now_s` has gone
    /// one way for good. The ECU does not take that copy itself: a board never skips a
    /// tick, and its stack need not hold a second state (the co-simulation does it,
    /// sbs-sim's `EcuRun`).
    pub fn settled(&self) -> bool {
        self.settled
    }

    /// Whether, after a step at `now_s` with `inputs` giving `out`, nothing the ECU
    /// does can depend on the time while the inputs stand still: steering done (no
    /// drive, no pre-excitation, no coil driven or decaying, each coil's level steady
    /// for the diagnostics' settling time), the self-test over, the trim and the stop
    /// watch idle, and every timer of the state either unarmed or past the longest
    /// time it is compared with: the supply's under-voltage (detection and failover),
    /// the switches' inconsistency, the pre-excitation window, the engine's start
    /// grace, the pressure's loss, the coast and the interlock dead time after the
    /// last drive, the guidance stream's timeout. No promise with a WAS reading (its
    /// tracker extrapolates with the time) or a guidance frame (its age is checked
    /// against the time) in the inputs. Conservative: a state left out here is one
    /// the ECU is stepped through tick by tick.
    fn settled_at(&self, now_s: f64, inputs: &ControllerInputs, out: &ControllerOutputs) -> bool {
        let p = &self.p;
        // a timer compared as `now − since ≥ after − 1e-9` has fired for good
        let past = |since: Option<f64>, after_s: f64| since.is_none_or(|t| now_s - t >= after_s);
        let coils_idle = Coil::ALL.iter().all(|&c| {
            out.coil(c) == Drive::Off
                && !self.releasing.get(c)
                && now_s - self.steady_since_s.get(c) >= p.coil_settle_s
        });
        self.started
            && self.selftest_done
            && self.drive.is_none()
            && self.preexcited.is_none()
            && coils_idle
            && out.aux_motor == Drive::Off
            && wheel_angle_rad(inputs).is_none()
            && inputs.guidance.is_none()
            && self.trim.pulse.is_none()
            && self.stop_watch.is_none()
            && self.held_since_s.is_none()
            && past(self.under_since_s, p.undervoltage_detect_s.max(p.supply_failover_s))
            && self
                .switch_bad_since_s
                .iter()
                .all(|&s| past(s, p.switch_inconsistent_detect_s))
            && self
                .hold_from_rest_since_s
                .iter()
                .all(|&s| past(s, p.preexcite_max_s))
            && past(self.engine_on_since_s, p.engine_start_grace_s)
            && past(self.pressure_low_since_s, p.pressure_lost_detect_s)
            // compared as `≤ coast` and `< dead time`: past once strictly beyond
            && now_s - self.released_at_s > p.coast_s.max(p.interlock_dead_time_s)
            && self
                .guidance
                .last_valid_s
                .is_none_or(|t| now_s - t > p.guidance_timeout_s + 1e-9)
    }

    /// One tick of the ECU's logic ([`Controller::step`]).
    fn tick(&mut self, now_s: f64, inputs: &ControllerInputs) -> ControllerOutputs {
        self.supervise_supply(now_s, inputs);
        let was = self.was(now_s, inputs);
        if !self.started {
            self.power_up(now_s, inputs, was);
        }
        if !self.selftest_done {
            // steering is gated until the self-test has finished; the switches are
            // still read (a stuck contact is latched, a press waits)
            self.demand(now_s, inputs);
            let mut out = self.selftest_step(now_s, inputs);
            self.remember(now_s, inputs, &out);
            self.lamps(&mut out, false);
            return out;
        }
        self.coil_diagnostics(now_s, inputs);
        let demand = self.demand(now_s, inputs);
        let demand = if self.sensors_bad { Demand::Hold } else { demand };
        self.reckon(inputs);
        self.supervise_motion(now_s, inputs, was);
        self.track(now_s, inputs, was);
        let main = self.main_available(now_s, inputs);
        self.main_ok = main;
        self.guidance_input(now_s, inputs, demand, was);
        let want = self.decide(now_s, inputs, demand, main, was);
        let mut out = self.actuate(now_s, inputs, want, was);
        self.remember(now_s, inputs, &out);
        self.lamps(&mut out, !main);
        out
    }
}

#[cfg(test)]
mod tests;
