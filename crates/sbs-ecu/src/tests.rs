//! Unit tests of the state machine: hand-built inputs, and a toy plant (a second,
//! independent model: first-order coil currents, a lagging spool with overlap, a
//! constant wheel rate) closing the loop.

use super::*;
use sbs_control::{GuidanceCommand, PressureSignal, Tongue, GUIDANCE_MAC_LEN, MAX_DIAGNOSTICS};
use std::vec::Vec;

const NC: Tongue = Tongue {
    normally_closed: true,
    closed: true,
};
const NO: Tongue = Tongue {
    normally_closed: false,
    closed: false,
};

/// A Fig 5 double switch (stop 1-2 NC, start 3-4 NO) at one of its three steps.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Press {
    Rest,
    Hold,
    Full,
}

fn switch(p: Press) -> SwitchContacts {
    let mut s = SwitchContacts::new(&[NC, NO]);
    match p {
        Press::Rest => {}
        Press::Hold => s.set_closed(0, false),
        Press::Full => {
            s.set_closed(0, false);
            s.set_closed(1, true);
        }
    }
    s
}

/// Lever: + left (b1), − right (b2).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Lever {
    Neutral,
    Left,
    Right,
    HoldLeft,
    HoldRight,
}

fn deg(x: f64) -> f64 {
    x.to_radians()
}

/// The toy plant: 18 Ω / 10 ms coils on 24 V, on/off armatures with hysteresis (in at
/// 0.875 A, out at 0.375 A: docs/plant.md, "Solenoids"), a spool lagging 12 ms with
/// 15 % overlap, 61 °/s at full spool (60° in ≈ 1 s), the auxiliary
/// circuit at 0.58 of it, P3's window ±0.93°, P1's from 60° to 62°.
struct Toy {
    theta: f64,
    i: [f64; COILS],
    /// Each coil's armature is in.
    arm: [bool; COILS],
    spool: f64,
    aux_spool: f64,
    supply_v: f64,
    aux_v: f64,
    engine: bool,
    p3_blind: bool,
    was: bool,
    lever: Lever,
    aux_press: Option<Dir>,
    pressure: Option<f64>,
    guidance: Option<GuidanceCommand>,
    /// The main spool jammed at this travel (−1..1), the coils ignored.
    spool_stuck: Option<f64>,
    /// P1 sees the ring whatever the angle (a sensor stuck).
    p1_stuck_seeing: bool,
    /// These coils' windings are open (no current).
    open: [bool; COILS],
}

const RATE: f64 = 61.0 * core::f64::consts::PI / 180.0;

/// The armature after a current `i`: in at 0.875 A, out at 0.375 A, else as it was.
fn latch(was_in: bool, i: f64) -> bool {
    if i >= 0.875 {
        true
    } else if i <= 0.375 {
        false
    } else {
        was_in
    }
}

fn travel(arm: bool) -> f64 {
    if arm {
        1.0
    } else {
        0.0
    }
}

fn flow(s: f64) -> f64 {
    s.signum() * ((s.abs() - 0.15).max(0.0) / 0.85)
}

impl Toy {
    fn new() -> Self {
        Self {
            theta: 0.0,
            i: [0.0; COILS],
            arm: [false; COILS],
            spool: 0.0,
            aux_spool: 0.0,
            supply_v: 24.0,
            aux_v: 24.0,
            engine: true,
            p3_blind: false,
            was: false,
            lever: Lever::Neutral,
            aux_press: None,
            pressure: None,
            guidance: None,
            spool_stuck: None,
            p1_stuck_seeing: false,
            open: [false; COILS],
        }
    }

    fn inputs(&self) -> ControllerInputs {
        let a = self.theta.to_degrees();
        let (b1, b2) = match self.lever {
            Lever::Neutral => (Press::Rest, Press::Rest),
            Lever::Left => (Press::Full, Press::Rest),
            Lever::Right => (Press::Rest, Press::Full),
            Lever::HoldLeft => (Press::Hold, Press::Rest),
            Lever::HoldRight => (Press::Rest, Press::Hold),
        };
        let aux = |on: bool| {
            let mut s = SwitchContacts::new(&[NO]);
            s.set_closed(0, on);
            s
        };
        ControllerInputs {
            b1: switch(b1),
            b2: switch(b2),
            aux_b1: aux(self.aux_press == Some(Dir::Left)),
            aux_b2: aux(self.aux_press == Some(Dir::Right)),
            photo_closed: [
                !(self.p1_stuck_seeing || (60.0..=62.0).contains(&a)),
                !(-62.0..=-60.0).contains(&a),
                self.p3_blind || a.abs() > 0.93,
                true,
            ],
            wheel_angle_rad: self.was.then_some(self.theta),
            main_pressure: self
                .pressure
                .map(|pressure_pa| PressureSignal::Transducer { pressure_pa }),
            supply_voltage_v: self.supply_v,
            aux_supply_voltage_v: self.aux_v,
            coil_current_a: self.i,
            engine_running: self.engine,
            guidance: self.guidance,
        }
    }

    fn step(&mut self, out: &ControllerOutputs, dt: f64) {
        let k = 1.0 - (-dt / 0.01).exp();
        for (c, i) in Coil::ALL.iter().zip(self.i.iter_mut()) {
            let bus = if c.is_aux() { self.aux_v } else { self.supply_v };
            *i += (out.coil(*c).level() * bus / 18.0 - *i) * k;
        }
        for (i, open) in self.i.iter_mut().zip(self.open) {
            if open {
                *i = 0.0;
            }
        }
        for (a, i) in self.arm.iter_mut().zip(self.i) {
            *a = latch(*a, i.abs());
        }
        let [sa, sb, asa, asb, v1, _] = self.arm;
        let shut = travel(v1) > 0.5;
        let u = if self.engine && !shut {
            travel(sa) - travel(sb)
        } else {
            0.0
        };
        let motor = out.aux_motor.level() * self.aux_v > 12.0;
        let ua = if motor { travel(asa) - travel(asb) } else { 0.0 };
        let ks = 1.0 - (-dt / 0.012).exp();
        self.spool += (u - self.spool) * ks;
        if let Some(x) = self.spool_stuck {
            self.spool = if shut { 0.0 } else { x };
        }
        self.aux_spool += (ua - self.aux_spool) * ks;
        let rate = RATE * flow(self.spool) + 0.58 * RATE * flow(self.aux_spool);
        self.theta = (self.theta + rate * dt).clamp(deg(-63.5), deg(63.5));
    }
}

/// Run `ecu` on `toy` for `secs`, with `script(t, toy)` changing the toy before each
/// tick; every tick's outputs are checked for the interlock. Returns (t, angle deg,
/// outputs) per tick.
fn run(
    ecu: &mut Ecu,
    toy: &mut Toy,
    secs: f64,
    mut script: impl FnMut(f64, &mut Toy),
) -> Vec<(f64, f64, ControllerOutputs)> {
    let dt = ecu.tick_s();
    let n = (secs / dt).round() as usize;
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt;
        script(t, toy);
        let out = ecu.step(t, &toy.inputs());
        assert_interlock(&out);
        toy.step(&out, dt);
        rows.push((t, toy.theta.to_degrees(), out));
    }
    rows
}

/// No two coils steering opposite ways carry a drive at once (any non-zero level: a
/// reverse fast-decay drive counts too).
fn assert_interlock(out: &ControllerOutputs) {
    let on = |c: Coil| out.coil(c).level() != 0.0;
    let left = on(Coil::Sa) || on(Coil::AuxSa);
    let right = on(Coil::Sb) || on(Coil::AuxSb);
    assert!(!(left && right), "both directions driven: {out:?}");
}

/// Full left from 0.1 s to `release_s`, then neutral.
/// The driver holds `lever` from `from_s` to `to_s`, neutral otherwise.
fn press(lever: Lever, from_s: f64, to_s: f64) -> impl FnMut(f64, &mut Toy) {
    move |t, toy| {
        toy.lever = if (from_s..to_s).contains(&t) {
            lever
        } else {
            Lever::Neutral
        }
    }
}

fn left_then_release(release_s: f64) -> impl FnMut(f64, &mut Toy) {
    press(Lever::Left, 0.1, release_s)
}

fn codes(ecu: &Ecu) -> Vec<u16> {
    ecu.diagnostics().codes().to_vec()
}

/// A default ECU that has passed its power-up self-test on a toy at rest (the coils
/// answer its pulses), and the time of its first tick after the test: the start of a
/// test that hand-builds its inputs from then on.
fn booted() -> (Ecu, f64) {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    let secs = ecu.selftest_duration_s() + 1e-3;
    let rows = run(&mut ecu, &mut toy, secs, |_, _| {});
    assert!(ecu.selftest_done() && codes(&ecu).is_empty(), "{:?}", codes(&ecu));
    (ecu, rows.last().unwrap().0 + 1e-3)
}

#[test]
fn turn_left_stops_at_p1_and_the_release_returns_into_p3s_window() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    let rows = run(&mut ecu, &mut toy, 4.0, left_then_release(1.8));
    let max = rows.iter().map(|r| r.1).fold(f64::MIN, f64::max);
    // stopped by P1 (60°) with the spool's run-on, never past the window's far edge
    assert!(max > 60.0 && max < 62.0, "{max}");
    let end = rows.last().unwrap().1;
    // the return ends inside P3's ±0.93° window (the run-on after the edge ≲ 1°)
    assert!(end.abs() < 0.93, "{end}");
    assert_eq!(ecu.position(), Position::Centre);
    assert!(codes(&ecu).is_empty(), "{:?}", codes(&ecu));
    assert!(rows.iter().all(|r| !r.2.warning_lamp));
}

#[test]
fn hold_at_the_third_step_keeps_the_angle_and_release_still_returns() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    let rows = run(&mut ecu, &mut toy, 3.0, |t, toy| {
        toy.lever = match t {
            t if t < 0.1 => Lever::Neutral,
            t if t < 0.5 => Lever::Left,
            t if t < 1.5 => Lever::HoldLeft,
            _ => Lever::Neutral,
        }
    });
    let at = |s: f64| rows.iter().find(|r| r.0 >= s).unwrap().1;
    // 0.4 s of turning: about 0.4 × 61° less the spool's delay
    assert!(at(0.6) > 15.0 && at(0.6) < 25.0, "{}", at(0.6));
    assert!((at(1.45) - at(0.6)).abs() < 1e-9, "held");
    assert!(rows.last().unwrap().1.abs() < 0.93);
}

#[test]
fn an_opposite_press_during_a_return_wins_and_the_release_returns_from_the_new_side() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    // left to 30°, release (return starts, S-B), press left again, release, then
    // press right through centre to the right, release
    let rows = run(&mut ecu, &mut toy, 5.0, |t, toy| {
        toy.lever = match t {
            t if t < 0.1 => Lever::Neutral,
            t if t < 0.6 => Lever::Left,
            t if t < 0.8 => Lever::Neutral,
            t if t < 1.0 => Lever::Left,
            t if t < 1.2 => Lever::Neutral,
            t if t < 2.0 => Lever::Right,
            _ => Lever::Neutral,
        }
    });
    // the second left press is driven by S-A only after S-B has released
    let first_sa = rows
        .iter()
        .filter(|r| r.0 >= 0.8)
        .find(|r| r.2.coil(Coil::Sa).level() > 0.0)
        .unwrap();
    let last_sb = rows
        .iter()
        .filter(|r| r.0 >= 0.6 && r.0 < first_sa.0)
        .rfind(|r| r.2.coil(Coil::Sb).level() != 0.0)
        .unwrap();
    assert!(first_sa.0 - last_sb.0 >= 0.001, "a tick at least between them");
    let at = |s: f64| rows.iter().find(|r| r.0 >= s).unwrap().1;
    assert!(at(1.99) < -10.0, "went through centre to the right: {}", at(1.99));
    // and the release returned from the right
    let end = rows.last().unwrap().1;
    assert!(end.abs() < 0.93, "{end}");
    assert!(codes(&ecu).is_empty(), "{:?}", codes(&ecu));
}

#[test]
fn a_supply_dropout_during_the_return_is_ridden_through_and_the_return_finished() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    let mut script = left_then_release(1.0);
    let rows = run(&mut ecu, &mut toy, 4.0, |t, toy| {
        script(t, toy);
        toy.supply_v = if (1.3..1.35).contains(&t) { 0.0 } else { 24.0 };
    });
    let at = |s: f64| rows.iter().find(|r| r.0 >= s).unwrap().1;
    assert!(at(1.36) > 5.0, "still off centre after the dropout: {}", at(1.36));
    assert!(rows.last().unwrap().1.abs() < 0.93, "returned");
    // the dropout is latched, found after its 10 ms detection time
    let t91 = ecu.latched_at_s(DiagCode::SupplyUnderVoltage).unwrap();
    assert!((t91 - 1.31).abs() < 1.5e-3, "{t91}");
    assert_eq!(codes(&ecu), [91]);
    assert!(rows.last().unwrap().2.warning_lamp);
}

#[test]
fn a_blind_p3_return_stops_on_its_budget_with_a_latched_code() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    let mut script = left_then_release(0.6);
    let rows = run(&mut ecu, &mut toy, 3.0, |t, toy| {
        script(t, toy);
        // P3 goes blind once the ring has left it
        toy.p3_blind = t > 0.3;
    });
    let turned = rows.iter().map(|r| r.1).fold(f64::MIN, f64::max);
    assert!(turned > 20.0, "{turned}");
    let end = rows.last().unwrap().1;
    // the budget: 1.1 × the drive away + 50 ms: at most 10 % of the turn plus 50 ms
    // at 61 °/s, plus the run-on, past centre; far from the relay's opposite limit
    assert!(end < 0.0 && end > -(0.1 * turned + 0.05 * 61.0 + 2.0), "{end}");
    // the main circuit drove the whole return and no sensor saw the ring move: without
    // a WAS a blind P3 cannot be told from no motion, so the main circuit is given up
    // too (E88, before E81 in the same tick); the wheels stop all the same
    assert_eq!(codes(&ecu), [88, 81]);
    assert!(ecu.main_lost());
    assert_eq!(ecu.position(), Position::Unknown);
    let last = rows.last().unwrap().2;
    assert!(last.warning_lamp && last.buzzer);
}

#[test]
fn a_ring_past_the_limit_window_does_not_restart_the_turn() {
    // the lever held full left; the wheels overshoot P1's window (the limit latch
    // remembers P1): nothing drives S-A again
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    let rows = run(&mut ecu, &mut toy, 1.5, |t, toy| {
        toy.lever = Lever::Left;
        if (t - 1.2).abs() < 1e-9 {
            toy.theta = deg(62.5); // pushed beyond the window
        }
    });
    assert!(rows
        .iter()
        .filter(|r| r.0 > 1.2)
        .all(|r| r.2.coil(Coil::Sa) == Drive::Off));
}

#[test]
fn a_stuck_start_tongue_is_latched_and_the_switch_counts_as_released() {
    let (mut ecu, t0) = booted();
    let mut inp = Toy::new().inputs();
    inp.b1.set_closed(1, true); // start closed with the stop tongue closed
    let mut first = None;
    for k in 0..40 {
        let t = t0 + f64::from(k) * 1e-3;
        let out = ecu.step(t, &inp);
        assert_eq!(out.coil(Coil::Sa), Drive::Off, "never trusted");
        if first.is_none() && !out.diagnostics.is_empty() {
            first = Some(t);
        }
    }
    assert_eq!(codes(&ecu), [71]);
    assert!((first.unwrap() - t0 - 0.020).abs() < 1e-9, "{first:?}");
}

#[test]
fn coil_open_short_and_stuck_driver_are_found_after_the_settling_time() {
    // S-A driven while its sense reads 0 A: open, at 50 ms; the reaction moves steering
    // to the auxiliary circuit
    let (mut ecu, t0) = booted();
    let mut inp = Toy::new().inputs();
    inp.b1 = switch(Press::Full);
    let mut at = None;
    for k in 0..80 {
        let t = t0 + f64::from(k) * 1e-3;
        let out = ecu.step(t, &inp);
        if at.is_none() && !out.diagnostics.is_empty() {
            at = Some(t);
            assert!(out.warning_lamp);
        }
    }
    assert_eq!(codes(&ecu), [11]);
    // the boost's peak (at most `peak_max_s`, 10 ms: an open coil never reaches the
    // peak current), then the settling time of the steady drive, 50 ms
    let t = at.unwrap() - t0;
    assert!((t - 0.060).abs() < 1.5e-3, "{t}");
    assert!(ecu.main_lost());
    assert_eq!(ecu.drive(), Some((Circuit::Aux, Dir::Left)));

    // S-B driven, 3 A on a 1.33 A coil: short
    let (mut ecu, t0) = booted();
    let mut inp = Toy::new().inputs();
    inp.b2 = switch(Press::Full);
    inp.coil_current_a[1] = 3.0;
    // the interlock waits on the "current" of the other direction only; S-B itself
    // carries 3 A, which the short test judges after the settling time (the hold
    // phase's duty expects 0.625 A, the peak's 1.33 A: 3 A is a short against either)
    for k in 0..80 {
        ecu.step(t0 + f64::from(k) * 1e-3, &inp);
    }
    assert_eq!(codes(&ecu), [22]);

    // nothing commanded, S-A carries 1.3 A: its driver is stuck on; V1/V2 close
    let (mut ecu, t0) = booted();
    let mut inp = Toy::new().inputs();
    inp.coil_current_a[0] = 1.3;
    let mut out = ControllerOutputs::default();
    // S-A's command has been off since its self-test pulse, more than the settling time
    // before t0: judged at once (and V1/V2's own currents, which this fixed input never
    // raises, are judged only 50 ms after they are driven)
    for k in 0..40 {
        out = ecu.step(t0 + f64::from(k) * 1e-3, &inp);
    }
    assert_eq!(codes(&ecu), [13]);
    assert_eq!(out.coil(Coil::V1), Drive::On);
    assert_eq!(out.coil(Coil::V2), Drive::On);
}

#[test]
fn engine_off_steers_through_the_auxiliary_circuit_with_lamp_and_buzzer() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.engine = false;
    let rows = run(&mut ecu, &mut toy, 4.0, left_then_release(1.5));
    let at = |s: f64| rows.iter().find(|r| r.0 >= s).unwrap();
    let turning = at(1.0).2;
    // held at 0.625 A after the peak: the duty 0.625 A × 18 Ω / 24 V
    assert_eq!(turning.coil(Coil::AuxSa), Drive::Duty(0.625 * 18.0 / 24.0));
    assert_eq!(turning.aux_motor, Drive::On);
    assert_eq!(
        (turning.coil(Coil::V1), turning.coil(Coil::V2)),
        (Drive::On, Drive::On)
    );
    assert_eq!(turning.coil(Coil::Sa), Drive::Off);
    assert!(turning.warning_lamp && turning.buzzer);
    // 1.4 s at 0.58 × 61 °/s, less the delays
    assert!(at(1.5).1 > 35.0 && at(1.5).1 < 50.0, "{}", at(1.5).1);
    // the automatic return works through the auxiliary circuit too
    assert!(rows.last().unwrap().1.abs() < 0.93);
    assert_eq!(codes(&ecu), [93]);
}

#[test]
fn pressure_lost_while_the_engine_runs_fails_over_within_the_detection_time() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.pressure = Some(130e5);
    let mut script = left_then_release(2.0);
    let rows = run(&mut ecu, &mut toy, 1.0, |t, toy| {
        script(t, toy);
        if t >= 0.5 {
            toy.pressure = Some(0.0);
            toy.engine = true; // a burst line: the engine still runs
        }
    });
    let t92 = ecu.latched_at_s(DiagCode::PressureLost).unwrap();
    assert!((t92 - 0.55).abs() < 1.5e-3, "{t92}");
    let aux_on = rows
        .iter()
        .find(|r| r.2.coil(Coil::AuxSa) == Drive::On)
        .unwrap()
        .0;
    assert!(aux_on - 0.5 < 0.1, "failover {aux_on}");
    assert!(rows.last().unwrap().2.buzzer);
}

#[test]
fn with_a_was_the_return_and_the_limit_are_anticipated_and_the_stop_learned() {
    // two turns to the limit and back: the first return uses the parameter's stop
    // delay (the tractor's, not the toy's), the second the delay learned from the first
    let twice = |t: f64, toy: &mut Toy| {
        toy.lever = if (0.1..1.5).contains(&t) || (4.0..5.4).contains(&t) {
            Lever::Left
        } else {
            Lever::Neutral
        }
    };
    let centre_error = |was: bool, params: EcuParams| {
        let mut ecu = Ecu::new(params);
        let mut toy = Toy::new();
        toy.was = was;
        let rows = run(&mut ecu, &mut toy, 8.0, twice);
        let first = rows.iter().find(|r| r.0 >= 3.9).unwrap().1;
        let max = rows.iter().map(|r| r.1).fold(f64::MIN, f64::max);
        (
            first,
            rows.last().unwrap().1,
            max,
            codes(&ecu),
            ecu.stop_delay_s(),
        )
    };
    // the anticipation alone, without the centring trim
    let no_trim = EcuParams {
        trim_threshold_rad: 0.0,
        ..EcuParams::default()
    };
    let (_, photo_end, photo_max, _, _) = centre_error(false, EcuParams::default());
    let (was_first, was_end, was_max, was_codes, learned_s) = centre_error(true, no_trim);
    assert!(photo_end.abs() > 0.3, "the toy's photo error: {photo_end}");
    // the toy's flow stops sooner than the tractor's 19 ms: the first return stops short
    // of centre (≈ 0.6°), the learned delay is shorter, and the second return centres
    assert!(was_first > 0.3, "first return: {was_first}");
    assert!(
        learned_s < EcuParams::default().stop_delay_s - 0.005,
        "{learned_s}"
    );
    assert!(was_end.abs() < 0.1, "with WAS: {was_end} (photo {photo_end})");
    // the limit anticipated too: the stop lands near 60°, not after P1's edge
    assert!(
        was_max < photo_max && was_max > 58.5 && was_max < 60.5,
        "{was_max} vs {photo_max}"
    );
    assert!(was_codes.is_empty(), "{was_codes:?}");
    // with the trim (the default) the first return's short stop is trimmed to within
    // its 0.2° threshold before the second turn
    let (trimmed_first, trimmed_end, _, trimmed_codes, _) = centre_error(true, EcuParams::default());
    let threshold = EcuParams::default().trim_threshold_rad.to_degrees();
    assert!(
        trimmed_first.abs() <= threshold,
        "trimmed first return: {trimmed_first}"
    );
    assert!(trimmed_end.abs() <= threshold, "{trimmed_end}");
    assert!(trimmed_codes.is_empty(), "{trimmed_codes:?}");
}

#[test]
fn with_a_was_a_blind_p3_is_caught_at_the_crossing_and_centring_still_works() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    let mut script = left_then_release(0.8);
    let rows = run(&mut ecu, &mut toy, 3.0, |t, toy| {
        script(t, toy);
        toy.p3_blind = t > 0.3;
        // then right through centre: the WAS crosses, P3 sees nothing
        if (1.8..2.2).contains(&t) {
            toy.lever = Lever::Right;
        }
    });
    assert!(codes(&ecu).contains(&82), "{:?}", codes(&ecu));
    assert!(rows.last().unwrap().1.abs() < 0.3);
}

#[test]
fn a_was_out_of_range_is_dropped_for_the_photo_sensors() {
    let mut ecu = Ecu::default();
    let mut inp = Toy::new().inputs();
    inp.wheel_angle_rad = Some(deg(95.0));
    let out = ecu.step(0.0, &inp);
    assert_eq!(codes(&ecu), [83]);
    assert!(out.warning_lamp);
    // P3 sees the ring: centre, from the photo sensors
    assert_eq!(ecu.position(), Position::Centre);
}

#[test]
fn power_up_off_centre_without_was_makes_no_automatic_return() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.theta = deg(20.0);
    let rows = run(&mut ecu, &mut toy, 1.0, |_, _| {});
    assert_eq!(codes(&ecu), [85]);
    // after the self-test's pulses nothing is driven, and the pulses moved nothing
    let test_s = ecu.selftest_duration_s();
    assert!(rows
        .iter()
        .filter(|r| r.0 >= test_s)
        .all(|r| r.2.coils.iter().all(|d| *d == Drive::Off)));
    assert!((rows.last().unwrap().1 - 20.0).abs() < 1e-9);
}

#[test]
fn both_switches_pressed_hold_and_nothing_is_driven() {
    let (mut ecu, t0) = booted();
    let mut inp = Toy::new().inputs();
    inp.b1 = switch(Press::Full);
    inp.b2 = switch(Press::Full);
    for k in 0..10 {
        let out = ecu.step(t0 + f64::from(k) * 1e-3, &inp);
        assert!(out.coils.iter().all(|d| *d == Drive::Off));
    }
}

#[test]
fn runs_are_deterministic_bit_for_bit() {
    let once = || {
        let mut ecu = Ecu::default();
        let mut toy = Toy::new();
        run(&mut ecu, &mut toy, 3.0, left_then_release(1.5))
            .iter()
            .map(|r| r.1.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(once(), once());
}

/// Property: over random sequences of every input (switch tongues, sensors, coil
/// currents, supplies, engine, pressure, WAS), no two coils steering opposite ways
/// are ever driven at once, and the outputs are always finite drives.
#[test]
fn never_both_directions_over_random_input_sequences() {
    let mut rng = sbs_testkit::Xorshift::new(0x05ee_dec0);
    let tongue = |rng: &mut sbs_testkit::Xorshift| {
        let mut s = switch(Press::Rest);
        s.set_closed(0, rng.below(2) == 0);
        s.set_closed(1, rng.below(2) == 0);
        s
    };
    for case in 0..500 {
        let mut ecu = Ecu::default();
        let mut toy = Toy::new();
        for k in 0..2000 {
            let t = f64::from(k) * 1e-3;
            // change something every few ticks; otherwise the toy's own loop runs
            if rng.below(20) == 0 {
                match rng.below(9) {
                    0 => {
                        toy.lever = [Lever::Neutral, Lever::Left, Lever::Right, Lever::HoldLeft][rng.below(4)]
                    }
                    1 => toy.supply_v = [0.0, 12.0, 24.0, 24.0][rng.below(4)],
                    2 => toy.engine = rng.below(3) != 0,
                    3 => toy.aux_press = [None, Some(Dir::Left), Some(Dir::Right)][rng.below(3)],
                    4 => toy.p3_blind = rng.below(4) == 0,
                    5 => toy.was = rng.below(2) == 0,
                    6 => toy.pressure = [None, Some(0.0), Some(130e5)][rng.below(3)],
                    7 => toy.aux_v = [0.0, 24.0][rng.below(2)],
                    _ => toy.theta = deg(rng.below(121) as f64 - 60.0),
                }
            }
            let mut inp = toy.inputs();
            if rng.below(50) == 0 {
                // raw, inconsistent tongues and sensor noise
                inp.b1 = tongue(&mut rng);
                inp.b2 = tongue(&mut rng);
                inp.photo_closed[rng.below(3)] ^= true;
                inp.coil_current_a[rng.below(COILS)] = rng.below(40) as f64 * 0.1;
            }
            let out = ecu.step(t, &inp);
            assert_interlock(&out);
            for d in out.coils {
                // at most the boost rail's peak level (2× the supply)
                let peak = EcuParams::default().peak_duty;
                assert!(d.level().is_finite() && d.level().abs() <= peak, "case {case}");
            }
            toy.step(&out, 1e-3);
        }
        assert!(ecu.diagnostics().codes().len() <= MAX_DIAGNOSTICS);
    }
}

#[test]
fn a_p3_that_never_loses_the_ring_is_caught_and_the_return_ends_on_its_budget() {
    // P3 stuck seeing the ring (output stuck open): no edge ever; after 0.3 s of
    // turning E84, the side comes from the drive; the return has no centre edge and
    // ends on its budget (E81) near centre instead of running to the right limit
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    let mut script = left_then_release(0.8);
    let rows = {
        let dt = ecu.tick_s();
        let mut rows = Vec::new();
        for k in 0..3000 {
            let t = f64::from(k) * dt;
            script(t, &mut toy);
            let mut inp = toy.inputs();
            inp.photo_closed[2] = false; // P3 always sees the ring
            let out = ecu.step(t, &inp);
            assert_interlock(&out);
            toy.step(&out, dt);
            rows.push((t, toy.theta.to_degrees(), out));
        }
        rows
    };
    // "commanded, no motion" first: 0.15 s of S-A pulled (from ≈ 0.11 s) with P3 still
    // seeing the ring hands the drive to the auxiliary circuit (E88); the ring still
    // does not leave P3, so 0.3 s of turning after the press E84 gives the side
    let t88 = ecu.latched_at_s(DiagCode::SpoolStuck).unwrap();
    assert!(t88 > 0.25 && t88 < 0.27, "{t88}");
    let t84 = ecu.latched_at_s(DiagCode::P3Implausible).unwrap();
    assert!(t84 > 0.4 && t84 < 0.45, "{t84}");
    assert_eq!(codes(&ecu), [88, 84, 81]);
    let turned = rows.iter().map(|r| r.1).fold(f64::MIN, f64::max);
    let end = rows.last().unwrap().1;
    // the return is the auxiliary circuit's: the toy's aux runs at 0.58 of the main
    // rate where the ECU reckons 0.40, so its budget lets the wheels travel up to
    // 0.58/0.40 × (1.1 × the turn) back, plus the 50 ms margin (0.125 s of real aux
    // drive, 4.4°) and the run-on: past centre, far from the opposite limit (−60°)
    let over = 0.58 / 0.40 * 1.1 - 1.0;
    let margin_deg = 0.05 / 0.40 * 0.58 * 61.0;
    assert!(
        end < 0.0 && end > -(over * turned + margin_deg + 2.0),
        "{end} after {turned}"
    );
    assert_eq!(ecu.position(), Position::Unknown);
}

#[test]
fn with_no_circuit_left_a_demand_is_fail_silent_with_lamp_and_buzzer() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.engine = false;
    toy.aux_v = 0.0;
    toy.lever = Lever::Left;
    let rows = run(&mut ecu, &mut toy, 0.2, |_, _| {});
    let last = rows.last().unwrap().2;
    // after the self-test (which skips the auxiliary coils: no supply) nothing driven
    let test_s = ecu.selftest_duration_s();
    assert!(rows
        .iter()
        .filter(|r| r.0 >= test_s - 1e-9)
        .all(|r| r.2.coils.iter().all(|d| *d == Drive::Off)));
    assert_eq!(last.aux_motor, Drive::Off);
    assert!(last.warning_lamp && last.buzzer);
    assert_eq!(codes(&ecu), [94]);
    let at = ecu.latched_at_s(DiagCode::NoSteeringLeft).unwrap();
    assert!(
        (at - test_s).abs() < 1.5e-3,
        "the first demand after the test: {at}"
    );
}

/// How a test's guidance stream behaves from some time on.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stream {
    Good,
    Corrupt,
    Replay,
}

/// A guidance sender: every `period_s` a message with the next sequence number (a
/// replay resends the last good one), signed with the ECU's default key (a corrupt
/// one has its tag's first byte flipped).
struct Sender {
    period_s: f64,
    next_s: f64,
    seq: u32,
    last: Option<GuidanceCommand>,
}

impl Sender {
    fn new(start_s: f64) -> Self {
        Self {
            period_s: 0.02,
            next_s: start_s,
            seq: 0,
            last: None,
        }
    }
    fn tick(&mut self, t: f64, target_deg: f64, mode: Stream) -> Option<GuidanceCommand> {
        if t + 1e-9 < self.next_s {
            return None;
        }
        self.next_s += self.period_s;
        if mode == Stream::Replay {
            return self.last;
        }
        self.seq += 1;
        let cmd = GuidanceCommand {
            target: GuidanceTarget::Angle {
                wheel_angle_rad: deg(target_deg),
            },
            sequence: self.seq,
            timestamp_s: t,
            mac: [0; GUIDANCE_MAC_LEN],
        };
        let mut signed = guidance::sign(&EcuParams::default().guidance_key, cmd);
        if mode == Stream::Corrupt {
            signed.mac[0] ^= 0x5a;
        } else {
            self.last = Some(signed);
        }
        Some(signed)
    }
}

#[test]
fn guidance_follows_a_20_degree_step_without_overshooting_by_a_degree() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    let mut tx = Sender::new(0.1);
    let rows = run(&mut ecu, &mut toy, 3.0, |t, toy| {
        let target = if t < 1.0 { 0.0 } else { 20.0 };
        toy.guidance = tx.tick(t, target, Stream::Good);
    });
    let before = rows
        .iter()
        .filter(|r| r.0 < 1.0)
        .map(|r| r.1.abs())
        .fold(0.0, f64::max);
    assert!(before < 0.01, "a zero target moves nothing: {before}");
    let max = rows.iter().map(|r| r.1).fold(f64::MIN, f64::max);
    assert!(max < 21.0, "overshoot {}", max - 20.0);
    let end = rows.last().unwrap().1;
    assert!((end - 20.0).abs() < 0.5, "{end}");
    // at the toy's 61 °/s the 20° take about 0.33 s, plus the valve's lag (and, when
    // the first stop lands short of the 19.5° mark, the 0.1 s coast before a second)
    let reached = rows.iter().find(|r| r.1 > 19.5).unwrap().0;
    assert!(reached > 1.3 && reached < 1.5, "{reached}");
    assert!(ecu.guidance_active());
    let st = ecu.guidance_stats();
    assert_eq!((st.bad_mac, st.replayed, st.stale), (0, 0, 0));
    assert_eq!(st.accepted, 145, "every 20 ms from 0.1 s to 2.98 s");
    assert!(codes(&ecu).is_empty(), "{:?}", codes(&ecu));
    // and back to −10°: the right coil corrects
    let mut ecu2 = ecu.clone();
    let mut t0 = 3.0;
    let mut rows = Vec::new();
    for _ in 0..1500 {
        toy.guidance = tx.tick(t0, -10.0, Stream::Good);
        let out = ecu2.step(t0, &toy.inputs());
        assert_interlock(&out);
        toy.step(&out, 1e-3);
        rows.push(toy.theta.to_degrees());
        t0 += 1e-3;
    }
    let min = rows.iter().copied().fold(f64::MAX, f64::min);
    assert!(min > -11.0 && (rows.last().unwrap() + 10.0).abs() < 0.5, "{min}");
}

#[test]
fn a_stopped_stream_ends_guidance_within_the_timeout_and_one_tick_and_the_wheels_hold() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    let mut tx = Sender::new(0.1);
    let mut last_sent = 0.0;
    let rows = run(&mut ecu, &mut toy, 3.0, |t, toy| {
        toy.guidance = if t < 1.0 {
            tx.tick(t, 15.0, Stream::Good)
        } else {
            None
        };
        if toy.guidance.is_some() {
            last_sent = t;
        }
    });
    let ended = ecu.latched_at_s(DiagCode::GuidanceLost).unwrap();
    assert!(
        ended > last_sent + 0.2 - 1e-9 && ended <= last_sent + 0.2 + 1e-3 + 1e-9,
        "ended at {ended}, last message {last_sent}"
    );
    assert!(!ecu.guidance_active());
    // the wheels stay where guidance left them (no automatic return), lamp on
    let at_end = rows.iter().find(|r| r.0 >= ended).unwrap().1;
    assert!((at_end - 15.0).abs() < 0.5, "{at_end}");
    assert!((rows.last().unwrap().1 - at_end).abs() < 1e-9);
    assert!(rows.last().unwrap().2.warning_lamp);
}

#[test]
fn bad_macs_and_old_sequence_numbers_are_ignored_and_counted() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    let mut tx = Sender::new(0.1);
    // good at 10° until 0.8 s, then messages for 30° with bad tags: they move nothing
    // and do not keep the stream alive, so guidance ends 0.2 s after the last good one
    let rows = run(&mut ecu, &mut toy, 2.0, |t, toy| {
        let mode = if t < 0.79 { Stream::Good } else { Stream::Corrupt };
        toy.guidance = tx.tick(t, if t < 0.79 { 10.0 } else { 30.0 }, mode);
    });
    let max = rows.iter().map(|r| r.1).fold(f64::MIN, f64::max);
    assert!(max < 11.0, "{max}");
    let st = ecu.guidance_stats();
    assert_eq!(st.accepted, 35, "0.10 s to 0.78 s");
    assert_eq!(st.bad_mac, 60, "0.80 s to 1.98 s");
    let first_bad = ecu.latched_at_s(DiagCode::GuidanceRejected).unwrap();
    assert!((first_bad - 0.8).abs() < 1e-6, "{first_bad}");
    let lost = ecu.latched_at_s(DiagCode::GuidanceLost).unwrap();
    assert!((lost - (0.78 + 0.201)).abs() < 1e-6, "{lost}");

    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    let mut tx = Sender::new(0.1);
    run(&mut ecu, &mut toy, 2.0, |t, toy| {
        let mode = if t < 0.79 { Stream::Good } else { Stream::Replay };
        toy.guidance = tx.tick(t, 10.0, mode);
    });
    let st = ecu.guidance_stats();
    assert_eq!((st.accepted, st.replayed, st.bad_mac), (35, 60, 0));
    assert!(ecu.latched_at_s(DiagCode::GuidanceLost).is_some());
    // the codes: E96 is information (no lamp of its own), E95 lights the lamp
    assert!(!DiagCode::GuidanceRejected.is_fault() && DiagCode::GuidanceLost.is_fault());
}

#[test]
fn a_stale_message_is_rejected_and_guidance_needs_the_was() {
    let key = EcuParams::default().guidance_key;
    let msg = |seq: u32, ts: f64| {
        guidance::sign(
            &key,
            GuidanceCommand {
                target: GuidanceTarget::Angle {
                    wheel_angle_rad: deg(10.0),
                },
                sequence: seq,
                timestamp_s: ts,
                mac: [0; GUIDANCE_MAC_LEN],
            },
        )
    };
    let (mut ecu, _) = booted();
    let mut toy = Toy::new();
    toy.was = true;
    let mut inp = toy.inputs();
    inp.guidance = Some(msg(1, 0.85));
    ecu.step(1.0, &inp); // 150 ms old
    inp.guidance = Some(msg(2, 1.1));
    ecu.step(1.001, &inp); // 99 ms ahead
    assert_eq!(ecu.guidance_stats().stale, 2);
    assert!(!ecu.guidance_active());
    inp.guidance = Some(msg(3, 0.95));
    ecu.step(1.002, &inp); // 52 ms old: fine
    assert!(ecu.guidance_active());
    // no WAS: refused, E95, nothing driven
    let (mut ecu, t0) = booted();
    let mut inp = Toy::new().inputs();
    inp.guidance = Some(msg(1, t0));
    let out = ecu.step(t0, &inp);
    assert!(!ecu.guidance_active());
    assert_eq!(ecu.latched_at_s(DiagCode::GuidanceLost), Some(t0));
    assert!(Coil::ALL.iter().all(|&c| out.coil(c) == Drive::Off));
}

#[test]
fn the_drivers_lever_overrides_guidance_and_ends_the_session() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    let mut tx = Sender::new(0.1);
    let rows = run(&mut ecu, &mut toy, 3.0, |t, toy| {
        toy.guidance = tx.tick(t, 20.0, Stream::Good);
        toy.lever = if (1.0..1.3).contains(&t) {
            Lever::Right
        } else {
            Lever::Neutral
        };
    });
    // the press steered right while guidance asked for 20° left
    let at = |x: f64| rows.iter().find(|r| r.0 >= x).unwrap().1;
    assert!(at(1.3) < at(1.0) - 10.0, "{} {}", at(1.0), at(1.3));
    // the session ended: the stream goes on, but guidance does not re-engage while it
    // does; the wheels stay off the 20° target
    assert!(!ecu.guidance_active());
    assert!((rows.last().unwrap().1 - 20.0).abs() > 5.0);
    assert!(ecu.latched_at_s(DiagCode::GuidanceLost).is_none());
}

#[test]
fn a_rate_target_moves_the_target_angle_at_that_rate() {
    let key = EcuParams::default().guidance_key;
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    let mut seq = 0;
    // 10 °/s for 1 s from 0.1 s, then 0 °/s: the target is 10°, and the wheels follow it
    let rows = run(&mut ecu, &mut toy, 2.0, |t, toy| {
        let k = (t * 1000.0).round() as u64;
        toy.guidance = (k >= 100 && k.is_multiple_of(20)).then(|| {
            seq += 1;
            let r = if t < 1.1 { deg(10.0) } else { 0.0 };
            guidance::sign(
                &key,
                GuidanceCommand {
                    target: GuidanceTarget::Rate { wheel_rate_rad_s: r },
                    sequence: seq,
                    timestamp_s: t,
                    mac: [0; GUIDANCE_MAC_LEN],
                },
            )
        });
    });
    let target = ecu.guidance_target_rad().to_degrees();
    assert!((target - 10.0).abs() < 0.05, "{target}");
    // half way the wheels lag the moving target by at most the deadband plus what the
    // target moves while a correction waits for the coast (10 °/s × 0.1 s)
    let mid = rows.iter().find(|r| r.0 >= 0.6).unwrap().1;
    let p = EcuParams::default();
    let lag_deg = (p.guidance_deadband_rad + deg(10.0) * p.coast_s).to_degrees();
    assert!(
        mid < 5.0 + 0.5 && mid > 5.0 - lag_deg,
        "half way: {mid}, lag bound {lag_deg}"
    );
    assert!(
        (rows.last().unwrap().1 - 10.0).abs() < 0.6,
        "{}",
        rows.last().unwrap().1
    );
}

/// The rising edges of a coil's drive after `from_s`: the pulses it was given.
fn pulses(rows: &[(f64, f64, ControllerOutputs)], c: Coil, from_s: f64) -> usize {
    rows.windows(2)
        .filter(|w| w[1].0 >= from_s && w[0].2.coil(c).level() <= 0.0 && w[1].2.coil(c).level() > 0.0)
        .count()
}

#[test]
fn the_centring_trim_never_moves_wheels_nobody_has_steered() {
    // powered up 1° left of centre, lever neutral: no return (nothing armed it) and no
    // trim (no drive yet), whatever the WAS reads
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    toy.theta = deg(1.0);
    let rows = run(&mut ecu, &mut toy, 2.0, |_, _| {});
    assert_eq!(pulses(&rows, Coil::Sb, 0.07), 0);
    assert!(
        (toy.theta.to_degrees() - 1.0).abs() < 1e-12,
        "{}",
        toy.theta.to_degrees()
    );
}

#[test]
fn a_trim_that_moves_nothing_gives_up_after_its_tries() {
    // a turn and its return, then the spool jams at centre and the wheels are knocked
    // 0.8° left (under the 1° of unintended steering, E87): the trim pulses S-B, sees no step, and
    // stops after `trim_tries` misses; no pulse is long enough to look like a stuck
    // spool (E88) and nothing is latched
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    let mut script = press(Lever::Left, 0.1, 0.4);
    let rows = run(&mut ecu, &mut toy, 4.0, |t, toy| {
        script(t, toy);
        if (t - 1.5).abs() < 5e-4 {
            toy.spool_stuck = Some(0.0);
            toy.theta = deg(0.8);
        }
    });
    let tries = EcuParams::default().trim_tries;
    let n = pulses(&rows, Coil::Sb, 1.5);
    assert!(n >= 1 && n as f64 <= tries, "{n} pulses, {:?}", codes(&ecu));
    let last = rows.iter().rfind(|r| r.2.coil(Coil::Sb).level() > 0.0).unwrap().0;
    assert!(last < 3.0, "still pulsing at {last} s");
    assert!(codes(&ecu).is_empty(), "{:?}", codes(&ecu));
}

#[test]
fn the_whole_ecu_state_fits_in_two_kilobytes_of_ram() {
    // the firmware keeps it on the stack (docs/ecu.md, "On hardware"): parameters,
    // latch table, tracker, guidance state
    let bytes = core::mem::size_of::<Ecu>();
    std::println!("size_of::<Ecu>() = {bytes} bytes");
    assert!(bytes < 2048, "{bytes}");
}

#[test]
fn the_power_up_self_test_pulses_each_coil_alone_moves_nothing_and_gates_steering() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    // the driver presses left at 10 ms, during the test
    let mut max_i: f64 = 0.0;
    let rows = run(&mut ecu, &mut toy, 0.2, |t, toy| {
        toy.lever = if t >= 0.01 { Lever::Left } else { Lever::Neutral };
        if t <= 0.060 + 1e-9 {
            max_i = toy.i.iter().fold(max_i, |m, i| m.max(i.abs()));
        }
    });
    let test_s = ecu.selftest_duration_s();
    assert!((test_s - 0.060).abs() < 1e-12, "six coils × (3 ms + 7 ms)");
    let during: Vec<_> = rows.iter().filter(|r| r.0 < test_s - 1e-9).collect();
    for c in Coil::ALL {
        // each coil is pulsed (full drive) for 3 ms, in its own 10 ms slot
        let on: Vec<f64> = during
            .iter()
            .filter(|r| r.2.coil(c) == Drive::On)
            .map(|r| r.0)
            .collect();
        assert_eq!(on.len(), 3, "{c:?}: {on:?}");
        let slot = 0.010 * f64::from(u8::try_from(ix(c)).unwrap());
        assert!((on[0] - slot).abs() < 1e-9, "{c:?} at {}", on[0]);
    }
    // one coil at a time, and at most 1.33 A·(1 − e^(−0.3)) = 0.346 A: no armature moves
    for r in &during {
        assert!(
            r.2.coils.iter().filter(|d| d.level() != 0.0).count() <= 1,
            "{r:?}"
        );
        assert_eq!(r.1, 0.0);
    }
    assert!(max_i > 0.3 && max_i < 0.35, "{max_i}");
    // the press waits for the test's end (its last tick checks the sensors), then steers
    let first = rows
        .iter()
        .find(|r| r.0 >= test_s - 1e-9 && r.2.coil(Coil::Sa).level() > 0.0)
        .unwrap();
    assert!((first.0 - test_s - 0.001).abs() < 1e-9, "{}", first.0);
    assert!(rows.last().unwrap().1 > 5.0);
    assert!(codes(&ecu).is_empty(), "{:?}", codes(&ecu));
}

#[test]
fn a_coil_open_at_power_up_is_found_by_its_pulse_and_the_lever_steers_through_the_aux_circuit() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.open[0] = true; // S-A
    let rows = run(&mut ecu, &mut toy, 1.0, press(Lever::Left, 0.2, 0.6));
    assert_eq!(codes(&ecu), [11]);
    // judged at the end of its 3 ms pulse
    assert_eq!(
        ecu.latched_at_s(DiagCode::Coil(Coil::Sa, CoilFault::Open)),
        Some(0.003)
    );
    assert!(ecu.main_lost());
    let at = |s: f64| rows.iter().find(|r| r.0 >= s).unwrap();
    assert!(at(0.5).2.coil(Coil::AuxSa).level() > 0.0 && at(0.5).2.warning_lamp);
    assert!(at(0.59).1 > 10.0, "{}", at(0.59).1);
    // and S-A itself is never driven again after its pulse
    assert!(rows
        .iter()
        .filter(|r| r.0 > 0.01)
        .all(|r| r.2.coil(Coil::Sa).level() <= 0.0));
}

#[test]
fn two_photo_sensors_seeing_the_ring_at_power_up_keep_steering_off_with_lamp_and_buzzer() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.p1_stuck_seeing = true; // with P3 seeing the ring at centre
    let rows = run(&mut ecu, &mut toy, 0.5, |t, toy| {
        toy.lever = if t >= 0.1 { Lever::Right } else { Lever::Neutral };
    });
    assert_eq!(codes(&ecu), [86]);
    assert_eq!(ecu.latched_at_s(DiagCode::SensorsContradict), Some(0.060));
    let test_s = ecu.selftest_duration_s();
    assert!(rows
        .iter()
        .filter(|r| r.0 >= test_s - 1e-9)
        .all(|r| r.2.coils.iter().all(|d| d.level() <= 0.0)));
    assert_eq!(rows.last().unwrap().1, 0.0);
    let last = rows.last().unwrap().2;
    assert!(last.warning_lamp && last.buzzer);
}

#[test]
fn unintended_steering_from_a_stuck_open_spool_closes_the_shut_off_valves_within_its_time() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    let rows = run(&mut ecu, &mut toy, 2.0, |t, toy| {
        // the main spool jams at full S-A travel at 0.5 s, the lever at rest
        if t >= 0.5 {
            toy.spool_stuck = Some(1.0);
        }
        toy.lever = if (1.2..1.5).contains(&t) {
            Lever::Right
        } else {
            Lever::Neutral
        };
    });
    let t87 = ecu.latched_at_s(DiagCode::UnintendedSteering).unwrap();
    // 1° at the toy's 61 °/s (after the 12 ms spool lag) is ≈ 30 ms: found within 0.1 s
    assert!(t87 > 0.5 && t87 - 0.5 < 0.1, "{t87}");
    assert!(ecu.main_lost());
    let at = |s: f64| rows.iter().find(|r| r.0 >= s).unwrap();
    assert_eq!(at(t87 + 0.002).2.coil(Coil::V1), Drive::On);
    assert_eq!(at(t87 + 0.002).2.coil(Coil::V2), Drive::On);
    // V closed: the wheels stop a degree or two past the threshold and stay
    let stopped = at(t87 + 0.1).1;
    assert!(stopped > 1.0 && stopped < 4.0, "{stopped}");
    assert!((at(1.19).1 - stopped).abs() < 1e-6);
    // the lever steers through the auxiliary circuit (right, against the jammed spool)
    assert!(at(1.5).1 < stopped - 5.0, "{}", at(1.5).1);
    assert!(at(1.3).2.coil(Coil::AuxSb).level() > 0.0 && at(1.3).2.buzzer);
}

#[test]
fn a_spool_stuck_at_centre_is_found_by_no_motion_and_the_aux_circuit_takes_over() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.was = true;
    toy.spool_stuck = Some(0.0);
    let rows = run(&mut ecu, &mut toy, 1.5, press(Lever::Left, 0.2, 1.0));
    let t88 = ecu.latched_at_s(DiagCode::SpoolStuck).unwrap();
    // S-A pulls ≈ 10 ms after the press (from the 0.5 A pre-excitation: less), then 0.15 s
    assert!(t88 > 0.35 && t88 < 0.38, "{t88}");
    let at = |s: f64| rows.iter().find(|r| r.0 >= s).unwrap();
    assert_eq!(at(0.3).1, 0.0, "nothing moves on the main circuit");
    assert!(at(t88 + 0.01).2.coil(Coil::AuxSa).level() > 0.0);
    assert!(at(0.99).1 > 20.0, "aux steers: {}", at(0.99).1);
    assert_eq!(codes(&ecu), [88]);
}

/// Without a WAS (the paper's sensors only): the spool stuck at centre leaves the ring
/// in P3's window while S-A is held; 0.15 s of that is "commanded, no motion" (E88),
/// the aux circuit takes the turn, and the release returns to centre on P3's edge.
#[test]
fn without_a_was_a_spool_stuck_at_centre_is_found_by_p3_and_the_aux_circuit_turns_and_returns() {
    let mut ecu = Ecu::default();
    let mut toy = Toy::new();
    toy.spool_stuck = Some(0.0);
    let rows = run(&mut ecu, &mut toy, 3.5, press(Lever::Left, 0.2, 1.0));
    let t88 = ecu.latched_at_s(DiagCode::SpoolStuck).unwrap();
    // the same time as with a WAS: S-A pulls ≈ 10 ms after the press, then 0.15 s
    assert!(t88 > 0.35 && t88 < 0.38, "{t88}");
    assert!(ecu.main_lost());
    let at = |s: f64| rows.iter().find(|r| r.0 >= s).unwrap();
    assert_eq!(at(0.3).1, 0.0, "nothing moves on the main circuit");
    let aux = at(t88 + 0.01).2;
    assert!(aux.coil(Coil::AuxSa).level() > 0.0 && aux.coil(Coil::Sa).level() <= 0.0);
    assert!(at(0.99).1 > 10.0, "aux steers: {}", at(0.99).1);
    let last = rows.last().unwrap();
    // P3's edge stops the return within the toy's stopping distance (< 1°)
    assert!(last.1.abs() < 1.0, "returned: {}", last.1);
    assert_eq!(codes(&ecu), [88]);
    assert!(last.2.warning_lamp);
}

/// Property tests (proptest) over random sequences of short segments of lever, Fig 8
/// switch and supply states, on the toy plant (cheap: a few thousand ticks a case).
mod props {
    use super::*;
    use proptest::prelude::*;

    const LEVERS: [Lever; 5] = [
        Lever::Neutral,
        Lever::Left,
        Lever::Right,
        Lever::HoldLeft,
        Lever::HoldRight,
    ];

    /// One segment: lever, Fig 8 switch (0 none, 1 left, 2 right), main supply (0 V,
    /// 15 V under-voltage, 24 V), auxiliary supply on, engine on, and its length, ms.
    #[derive(Debug, Clone, Copy)]
    struct Seg {
        lever: usize,
        aux: usize,
        supply: usize,
        aux_on: bool,
        engine: bool,
        ms: u32,
    }

    fn seg() -> impl Strategy<Value = Seg> {
        (
            0..5usize,
            prop_oneof![4 => Just(0usize), 1 => 1..3usize],
            prop_oneof![1 => 0..2usize, 4 => Just(2usize)],
            prop_oneof![1 => Just(false), 4 => Just(true)],
            prop_oneof![1 => Just(false), 4 => Just(true)],
            10..300u32,
        )
            .prop_map(|(lever, aux, supply, aux_on, engine, ms)| Seg {
                lever,
                aux,
                supply,
                aux_on,
                engine,
                ms,
            })
    }

    /// A lever-and-supply segment (no Fig 8 switch, engine on, auxiliary supply on):
    /// the driver's lever, and main-supply dropouts of 5–35 ms that the ECU rides
    /// through (five in a row stay under the 0.2 s after which the main supply counts as
    /// lost and the auxiliary circuit steers: a fault, outside this property).
    fn lever_seg() -> impl Strategy<Value = Seg> {
        prop_oneof![
            6 => (0..5usize, 10..300u32).prop_map(|(lever, ms)| (lever, 2usize, ms)),
            1 => (0..5usize, 5..35u32).prop_map(|(lever, ms)| (lever, 0usize, ms)),
        ]
        .prop_map(|(lever, supply, ms)| Seg {
            lever,
            aux: 0,
            supply,
            aux_on: true,
            engine: true,
            ms,
        })
    }

    /// The ECU's parameters for the toy: its stopping delays are the toy's own, 8.5 ms
    /// (what the ECU learns from the toy's first return: its stop after a release is
    /// quicker than the tractor's 19 ms; with the tractor's the first return on the toy
    /// stops 0.6° short). A vehicle's `[ecu]` section carries them the same way.
    fn toy_params() -> EcuParams {
        EcuParams {
            stop_delay_s: 0.0085,
            limit_stop_delay_s: 0.0085,
            ..EcuParams::default()
        }
    }

    fn apply(toy: &mut Toy, s: &Seg) {
        toy.lever = LEVERS[s.lever];
        toy.aux_press = [None, Some(Dir::Left), Some(Dir::Right)][s.aux];
        toy.supply_v = [0.0, 15.0, 24.0][s.supply];
        toy.aux_v = if s.aux_on { 24.0 } else { 0.0 };
        toy.engine = s.engine;
    }

    /// Run the segments from power-up, then `tail_s` with the lever neutral and both
    /// supplies and the engine on; every tick checked: no two opposite coils driven, and
    /// S-A and S-B (and the auxiliary pair) never both over the 0.2 A release current.
    fn run_segments(params: EcuParams, toy: &mut Toy, segs: &[Seg], tail_s: f64) -> Ecu {
        let mut ecu = Ecu::new(params);
        let mut t = 0.0;
        let mut k = 0u32;
        let mut run_for = |ecu: &mut Ecu, toy: &mut Toy, ms: u32| {
            for _ in 0..ms {
                let out = ecu.step(t, &toy.inputs());
                assert_interlock(&out);
                toy.step(&out, 1e-3);
                let [sa, sb, asa, asb, _, _] = toy.i.map(f64::abs);
                assert!(!(sa > 0.2 && sb > 0.2), "S-A {sa} A and S-B {sb} A at {t}");
                assert!(!(asa > 0.2 && asb > 0.2), "aux pair at {t}");
                k += 1;
                t = f64::from(k) * 1e-3;
            }
        };
        for s in segs {
            apply(toy, s);
            run_for(&mut ecu, toy, s.ms);
        }
        apply(
            toy,
            &Seg {
                lever: 0,
                aux: 0,
                supply: 2,
                aux_on: true,
                engine: true,
                ms: 0,
            },
        );
        let tail_ms = (tail_s * 1e3).round() as u32;
        run_for(&mut ecu, toy, tail_ms);
        ecu
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 2000,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0xec0_0001),
            ..ProptestConfig::default()
        })]

        /// Never both coils: over random lever, Fig 8 switch, supply and engine
        /// sequences, with and without a WAS.
        #[test]
        fn never_both_coils_over_random_lever_aux_and_supply_sequences(
            segs in proptest::collection::vec(seg(), 1..6),
            was in any::<bool>(),
        ) {
            let mut toy = Toy::new();
            toy.was = was;
            run_segments(EcuParams::default(), &mut toy, &segs, 0.0);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 1000,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0xec0_0002),
            ..ProptestConfig::default()
        })]

        /// With the lever neutral for 3 s and no fault (main supply dropouts ridden
        /// through), the wheels end within 0.3° of centre (toy with a WAS), issue 10's
        /// bound. Without the centring trim the property found sequences ending 0.33°
        /// and 0.58° out (a return of about 1° after a hold,
        /// `a_return_cut_short_by_a_hold_resumes_after_the_hold`); the trim finishes
        /// them.
        #[test]
        fn with_the_lever_neutral_for_3_s_and_no_fault_the_wheels_end_within_0_3_deg_of_centre(
            segs in proptest::collection::vec(lever_seg(), 1..6),
        ) {
            let mut toy = Toy::new();
            toy.was = true;
            run_segments(toy_params(), &mut toy, &segs, 3.0);
            let end = toy.theta.to_degrees();
            prop_assert!(end.abs() <= 0.3, "ended at {end}°");
        }
    }

    /// Found by the centring property: a short press, a release whose return is cut
    /// short by a hold at the third step, then neutral. The anticipated stop used to
    /// read "centre" while the wheels coasted after the hold had cut the drive, and the
    /// return was disarmed with the wheels 1° out; now only the ECU's own release (or
    /// the centre band) centres the position, and the return resumes. The resumed
    /// return is a 1° move, released on its anticipated stop, and comes to rest 0.33°
    /// out (with the trim off); the centring trim then brings it within its 0.2°
    /// threshold (docs/ecu.md, "Centring trim").
    #[test]
    fn a_return_cut_short_by_a_hold_resumes_after_the_hold() {
        let seg = |lever, ms| Seg {
            lever,
            aux: 0,
            supply: 2,
            aux_on: true,
            engine: true,
            ms,
        };
        let mut toy = Toy::new();
        toy.was = true;
        let segs = [seg(1, 95), seg(0, 23), seg(3, 36)];
        // as found: no trim, and the coils switched on the 24 V bus (no boost rail)
        let no_trim = EcuParams {
            trim_threshold_rad: 0.0,
            peak_duty: 1.0,
            ..toy_params()
        };
        let ecu = run_segments(no_trim, &mut toy, &segs, 3.0);
        let end = toy.theta.to_degrees();
        // the return resumed after the hold (the wheels were 0.98° out when it was cut)
        // and its own stop, released on its anticipation, came to rest 0.3–0.5° out:
        // the ECU reads the wheels off centre again but the return is spent
        assert_eq!(ecu.position(), Position::Off(Dir::Left));
        assert!(end > 0.3 && end < 0.5, "ended at {end}° without the trim");
        // the trim finishes it
        let mut toy = Toy::new();
        toy.was = true;
        let with_trim = EcuParams {
            peak_duty: 1.0,
            ..toy_params()
        };
        let ecu = run_segments(with_trim, &mut toy, &segs, 3.0);
        let end = toy.theta.to_degrees();
        assert!(end.abs() <= 0.2, "ended at {end}° with the trim");
        assert!(ecu.diagnostics().codes().is_empty());
    }
}
