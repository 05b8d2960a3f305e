//! The ECU on a board: an adapter from embedded-hal 1.0 pins to the controller
//! interface (issue 10 item 5).
//!
//! Digital inputs ([`embedded_hal::digital::InputPin`], high = contact closed) read the
//! switch box's tongues, the auxiliary start switches, the photo sensors' outputs and
//! the engine-running signal; a small [`AnalogIn`] trait (embedded-hal 1.0 has no ADC
//! trait) reads volts at a pin for the supplies, the coil drivers' current sense, the
//! WAS and the pressure transducer; each coil is driven through a
//! [`embedded_hal::pwm::SetDutyCycle`] channel (the low-side or H-bridge driver's PWM
//! input) and an [`embedded_hal::digital::OutputPin`] for the reverse (fast-decay)
//! direction; the motor relay, lamp and buzzer are output pins. A board with a boost
//! rail ([`BoostRail`]) has one more output pin that puts the rail on the coil drivers,
//! for the levels above 1 (the ECU's overexcited peak phase, `EcuParams::peak_duty`).
//! The pins of one kind share one type: a HAL's type-erased pins (`ErasedPin`,
//! `AnyPin`) give that.
//!
//! [`Calibration`] scales the analogue readings to the interface's SI units in this
//! one place: the WAS's 0.5–4.5 V over ±range (ratiometric, mf135-was), the
//! transducer's 0.5–4.5 V over 0–250 bar, the supply dividers and current-sense
//! gains. No allocation, no panic.

use embedded_hal::digital::{InputPin, OutputPin};
use embedded_hal::pwm::SetDutyCycle;
use sbs_control::{
    Coil, ControllerInputs, ControllerOutputs, PressureSignal, SwitchContacts, Tongue, COILS, PHOTO_SENSORS,
};

/// An analogue input: the voltage at the pin, V.
pub trait AnalogIn {
    /// The error of a conversion.
    type Error;
    /// Convert once and return the pin's voltage, V.
    fn read_volts(&mut self) -> Result<f64, Self::Error>;
}

/// Which part of the board failed (the HAL's own error is not kept: the types differ
/// from pin to pin).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HalError {
    /// A digital input or output.
    Digital,
    /// A PWM channel.
    Pwm,
    /// An analogue conversion.
    Analog,
}

/// How the analogue pins' volts become the interface's quantities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Supply divider: supply V per pin V. 11 (assumed: 100 kΩ over 10 kΩ puts a 24 V
    /// system's 33 V peak under a 3.3 V ADC's full scale).
    pub supply_v_per_v: f64,
    /// Current sense: coil A per pin V. 1 (assumed: a 0.1 Ω shunt with a ×10 amplifier;
    /// the 1.33 A of an 18 Ω coil on 24 V reads 1.33 V).
    pub coil_a_per_v: f64,
    /// The WAS's half range, rad: 70°, as mf135-was (0.5 V = −70°, 4.5 V = +70°).
    pub was_half_range_rad: f64,
    /// The pressure transducer's full scale, Pa: 250 bar, as mf135-was (0.5–4.5 V).
    pub pressure_full_scale_pa: f64,
}

impl Default for Calibration {
    fn default() -> Self {
        Self {
            supply_v_per_v: 11.0,
            coil_a_per_v: 1.0,
            was_half_range_rad: 70.0_f64.to_radians(),
            pressure_full_scale_pa: 250e5,
        }
    }
}

impl Calibration {
    /// The angle of a ratiometric WAS reading `v` volts: 0.5–4.5 V over ±half range.
    /// Outside 0.25–4.75 V (a broken wire or a short) the reading is not a number, so
    /// the ECU's range check latches E83.
    pub fn was_rad(&self, v: f64) -> f64 {
        if (0.25..=4.75).contains(&v) {
            (v - 2.5) / 2.0 * self.was_half_range_rad
        } else {
            f64::NAN
        }
    }

    /// The pressure of a 0.5–4.5 V transducer reading, Pa (clamped at 0 below 0.5 V).
    pub fn pressure_pa(&self, v: f64) -> f64 {
        ((v - 0.5) / 4.0 * self.pressure_full_scale_pa).max(0.0)
    }
}

/// The board's inputs.
pub struct BoardInputs<D, A> {
    /// b1's stop (NC) and start (NO) tongues, b2's the same (Fig 5's double switches).
    pub b1: [D; 2],
    /// b2's stop and start tongues.
    pub b2: [D; 2],
    /// The auxiliary start switches (Fig 8), left and right.
    pub aux: [D; 2],
    /// The photo sensors' outputs P1, P2, P3, P4 (high = contact closed, no ring seen).
    pub photo: [D; PHOTO_SENSORS],
    /// Engine running (e.g. the alternator's D+ signal).
    pub engine: D,
    /// Main and auxiliary supply, through their dividers.
    pub supply: [A; 2],
    /// Each coil driver's current sense, in `Coil::ALL` order.
    pub coil_current: [A; COILS],
    /// The WAS, if fitted.
    pub was: Option<A>,
    /// The main line's pressure transducer, if fitted.
    pub pressure: Option<A>,
}

/// The boost ratio of the default board: a 48 V boost rail over the 24 V bus.
pub const BOOST_RATIO: f64 = 2.0;

/// A boost rail shared by the coil drivers: while its enable pin is high, every coil
/// driver switches the rail's voltage (`ratio` × the supply) instead of the supply.
///
/// The board must put the supply back on the drivers as soon as the enable falls (a
/// rail selector, not only a converter switched off with its output capacitor still
/// charged), and a duty written to a channel must act before the next pin write
/// (a timer with preloaded compare registers applies it only at its next update event,
/// up to a PWM period later: turn the preload off, as `firmware/` does).
///
/// Coil limits: the rail is only asked for by a level above 1, which the ECU sends only
/// in the peak phase of peak-and-hold (`EcuParams::peak_duty`); the ECU ends that phase
/// when the measured current reaches `peak_current_a` (1.0 A, under the coils' rated
/// 1.25 A) or after `peak_max_s` (10 ms, one L/R time constant of the 18 Ω / 0.18 H
/// coil), whichever is first, so a coil's own boost lasts at most 10 ms and never drives
/// it past its rated current. The rail is on only while some coil is in its peak; a
/// coil held meanwhile gets pulses of the rail's voltage at its duty / ratio, the same
/// mean voltage and current as from the supply. The adapter adds its own bound: a level
/// beyond the ratio is clamped to it (the rail itself at full duty).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoostRail<O> {
    /// High = the rail on the coil drivers, low = the supply.
    pub enable: O,
    /// The rail's voltage over the supply's: [`BOOST_RATIO`] (2.0) on the default board.
    /// A ratio that is not a number above 1 is treated as no rail.
    pub ratio: f64,
}

impl<O> BoostRail<O> {
    /// The default board's rail ([`BOOST_RATIO`]) switched by `enable`.
    pub fn new(enable: O) -> Self {
        Self {
            enable,
            ratio: BOOST_RATIO,
        }
    }

    /// The ratio if the rail can boost at all (a number above 1).
    fn usable_ratio(&self) -> Option<f64> {
        (self.ratio.is_finite() && self.ratio > 1.0).then_some(self.ratio)
    }
}

/// The board's outputs.
///
/// A coil's drive level ([`sbs_control::Drive::level`], × the supply) becomes a PWM duty and the
/// reverse pin's state: |level| is the duty, a negative level drives the reverse
/// (fast-decay) direction. Levels above 1 need the boost rail: when any coil's |level|
/// exceeds 1 in a write, the rail is switched on and *every* coil's duty is its
/// |level| / ratio (the drivers share the rail, so each coil still gets the
/// volt-seconds the ECU asked for), levels beyond the ratio clamped to it; otherwise
/// the rail is off and the duties are the levels. Without a rail (`boost: None`)
/// levels are clamped to ±1.
///
/// Order of the pin writes, so that the rail is never across a coil at a duty computed
/// for the plain supply: when the rail is to be on, all the coils' duties (for the
/// rail, so no higher than the supply's would be) are written first and the rail is
/// switched on last; when it is to be off, the rail is switched off first and the
/// duties (for the supply) written after. In between, every coil sees at most the
/// larger of the voltages asked for in the last write and this one.
pub struct BoardOutputs<P, O> {
    /// Each coil's PWM channel, in `Coil::ALL` order.
    pub coil_pwm: [P; COILS],
    /// Each coil's reverse-direction pin (the H-bridge's, for fast decay).
    pub coil_reverse: [O; COILS],
    /// The coil drivers' boost rail; `None` on a board without one.
    pub boost: Option<BoostRail<O>>,
    /// The auxiliary motor's relay, the warning lamp, the buzzer.
    pub motor: O,
    /// The warning lamp.
    pub lamp: O,
    /// The buzzer.
    pub buzzer: O,
}

const NC: Tongue = Tongue {
    normally_closed: true,
    closed: true,
};
const NO: Tongue = Tongue {
    normally_closed: false,
    closed: false,
};

fn high<D: InputPin>(pin: &mut D) -> Result<bool, HalError> {
    pin.is_high().map_err(|_| HalError::Digital)
}

fn volts<A: AnalogIn>(pin: &mut A) -> Result<f64, HalError> {
    pin.read_volts().map_err(|_| HalError::Analog)
}

impl<D: InputPin, A: AnalogIn> BoardInputs<D, A> {
    /// Read every input once into the controller interface (no guidance: messages come
    /// from the board's communication stack).
    pub fn read(&mut self, cal: &Calibration) -> Result<ControllerInputs, HalError> {
        let double = |pins: &mut [D; 2]| -> Result<SwitchContacts, HalError> {
            let mut s = SwitchContacts::new(&[NC, NO]);
            let [stop, start] = pins;
            s.set_closed(0, high(stop)?);
            s.set_closed(1, high(start)?);
            Ok(s)
        };
        let b1 = double(&mut self.b1)?;
        let b2 = double(&mut self.b2)?;
        let single = |pin: &mut D| -> Result<SwitchContacts, HalError> {
            let mut s = SwitchContacts::new(&[NO]);
            s.set_closed(0, high(pin)?);
            Ok(s)
        };
        let [al, ar] = &mut self.aux;
        let (aux_b1, aux_b2) = (single(al)?, single(ar)?);
        let mut photo_closed = [true; PHOTO_SENSORS];
        for (slot, pin) in photo_closed.iter_mut().zip(self.photo.iter_mut()) {
            *slot = high(pin)?;
        }
        let [main, aux] = &mut self.supply;
        let mut coil_current_a = [0.0; COILS];
        for (slot, pin) in coil_current_a.iter_mut().zip(self.coil_current.iter_mut()) {
            *slot = volts(pin)? * cal.coil_a_per_v;
        }
        let wheel_angle_rad = match &mut self.was {
            Some(pin) => Some(cal.was_rad(volts(pin)?)),
            None => None,
        };
        let main_pressure = match &mut self.pressure {
            Some(pin) => Some(PressureSignal::Transducer {
                pressure_pa: cal.pressure_pa(volts(pin)?),
            }),
            None => None,
        };
        Ok(ControllerInputs {
            b1,
            b2,
            aux_b1,
            aux_b2,
            photo_closed,
            wheel_angle_rad,
            main_pressure,
            supply_voltage_v: volts(main)? * cal.supply_v_per_v,
            aux_supply_voltage_v: volts(aux)? * cal.supply_v_per_v,
            coil_current_a,
            engine_running: high(&mut self.engine)?,
            guidance: None,
        })
    }
}

/// A fraction 0..=1 as a PWM duty in per mille, rounded to the nearest step.
fn per_mille(fraction: f64) -> u16 {
    // no float-to-int cast (the crate denies `as`): the largest per-mille step at or
    // below fraction × 1000 + ½, by bisection (ten comparisons); NaN gives 0
    let x = fraction * 1000.0 + 0.5;
    let (mut lo, mut hi) = (0u16, 1000u16);
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        if f64::from(mid) <= x {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    lo
}

/// A drive level as a PWM duty in per mille and the reverse pin's state, for drivers
/// whose voltage is `scale` × the supply (1 = the supply, the ratio = the boost rail):
/// the level is clamped to ±scale and divided by it.
fn duty_per_mille(level: f64, scale: f64) -> (u16, bool) {
    let level = level.clamp(-scale, scale);
    (per_mille(libm::fabs(level) / scale), level < 0.0)
}

impl<P: SetDutyCycle, O: OutputPin> BoardOutputs<P, O> {
    /// Drive every output from the controller's outputs (the order of the writes: see
    /// [`BoardOutputs`]). On an error the remaining writes of this call are not made;
    /// the rail is then never left on at duties computed for the supply.
    pub fn write(&mut self, out: &ControllerOutputs) -> Result<(), HalError> {
        let levels = Coil::ALL.map(|c| out.coil(c).level());
        let rail = self
            .boost
            .as_ref()
            .and_then(BoostRail::usable_ratio)
            .filter(|_| levels.iter().any(|l| libm::fabs(*l) > 1.0));
        let digital = |r: Result<(), O::Error>| r.map_err(|_| HalError::Digital);
        if rail.is_none() {
            // rail off before any duty rises to the supply's
            if let Some(b) = &mut self.boost {
                digital(b.enable.set_low())?;
            }
        }
        let scale = rail.unwrap_or(1.0);
        for ((level, pwm), rev) in levels
            .iter()
            .zip(self.coil_pwm.iter_mut())
            .zip(self.coil_reverse.iter_mut())
        {
            let (per_mille, reverse) = duty_per_mille(*level, scale);
            // the direction first, so a reversal never drives forward at the new duty
            if per_mille == 0 || !reverse {
                digital(rev.set_low())?;
            }
            pwm.set_duty_cycle_fraction(per_mille, 1000)
                .map_err(|_| HalError::Pwm)?;
            if reverse && per_mille > 0 {
                digital(rev.set_high())?;
            }
        }
        if rail.is_some() {
            // rail on once every duty is the rail's
            if let Some(b) = &mut self.boost {
                digital(b.enable.set_high())?;
            }
        }
        let set = |pin: &mut O, on: bool| if on { pin.set_high() } else { pin.set_low() };
        digital(set(&mut self.motor, out.aux_motor.level() > 0.5))?;
        digital(set(&mut self.lamp, out.warning_lamp))?;
        digital(set(&mut self.buzzer, out.buzzer))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::convert::Infallible;
    use sbs_control::Drive;
    use std::cell::{Cell, RefCell};
    use std::rc::Rc;
    use std::vec::Vec;

    /// A pin whose level a test sets (or reads back).
    #[derive(Clone, Default)]
    struct Pin(Rc<Cell<bool>>);
    impl embedded_hal::digital::ErrorType for Pin {
        type Error = Infallible;
    }
    impl InputPin for Pin {
        fn is_high(&mut self) -> Result<bool, Infallible> {
            Ok(self.0.get())
        }
        fn is_low(&mut self) -> Result<bool, Infallible> {
            Ok(!self.0.get())
        }
    }
    impl OutputPin for Pin {
        fn set_high(&mut self) -> Result<(), Infallible> {
            self.0.set(true);
            Ok(())
        }
        fn set_low(&mut self) -> Result<(), Infallible> {
            self.0.set(false);
            Ok(())
        }
    }
    #[derive(Clone, Default)]
    struct Adc(Rc<Cell<f64>>);
    impl AnalogIn for Adc {
        type Error = Infallible;
        fn read_volts(&mut self) -> Result<f64, Infallible> {
            Ok(self.0.get())
        }
    }
    /// A PWM channel with a 2000-count period (as a timer would have).
    #[derive(Clone, Default)]
    struct Pwm(Rc<Cell<u16>>);
    impl embedded_hal::pwm::ErrorType for Pwm {
        type Error = Infallible;
    }
    impl SetDutyCycle for Pwm {
        fn max_duty_cycle(&self) -> u16 {
            2000
        }
        fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Infallible> {
            self.0.set(duty);
            Ok(())
        }
    }

    #[test]
    fn inputs_are_read_into_the_interface_with_their_calibration() {
        let pins: [Pin; 13] = Default::default();
        let adcs: [Adc; 10] = Default::default();
        let mut board = BoardInputs {
            b1: [pins[0].clone(), pins[1].clone()],
            b2: [pins[2].clone(), pins[3].clone()],
            aux: [pins[4].clone(), pins[5].clone()],
            photo: [pins[6].clone(), pins[7].clone(), pins[8].clone(), pins[9].clone()],
            engine: pins[10].clone(),
            supply: [adcs[0].clone(), adcs[1].clone()],
            coil_current: core::array::from_fn(|k| adcs[2 + k].clone()),
            was: Some(adcs[8].clone()),
            pressure: Some(adcs[9].clone()),
        };
        // b1 pressed (stop open, start closed), b2 at rest (stop closed)
        pins[1].0.set(true);
        pins[2].0.set(true);
        pins[8].0.set(true); // P3's contact closed
        pins[10].0.set(true);
        adcs[0].0.set(24.0 / 11.0);
        adcs[2].0.set(1.2);
        adcs[8].0.set(3.5); // (3.5 − 2.5)/2 × 70° = 35°
        adcs[9].0.set(2.5); // 2/4 of 250 bar
        let cal = Calibration::default();
        let i = board.read(&cal).unwrap();
        assert!(i.b1.start_closed() && !i.b1.stop_closed());
        assert!(!i.b2.start_closed() && i.b2.stop_closed());
        assert_eq!(i.photo_closed, [false, false, true, false]);
        assert!(i.engine_running);
        assert!((i.supply_voltage_v - 24.0).abs() < 1e-12);
        assert_eq!(i.coil_current_a[0], 1.2);
        assert!((i.wheel_angle_rad.unwrap().to_degrees() - 35.0).abs() < 1e-9);
        assert_eq!(i.main_pressure.unwrap().pressure_pa(), Some(125e5));
        // a broken WAS wire (0 V) reads as not a number: the ECU latches E83
        adcs[8].0.set(0.0);
        assert!(board.read(&cal).unwrap().wheel_angle_rad.unwrap().is_nan());
    }

    #[test]
    fn outputs_drive_pwm_duty_reverse_pins_and_the_lamps() {
        let pwm: [Pwm; COILS] = Default::default();
        let rev: [Pin; COILS] = Default::default();
        let misc: [Pin; 3] = Default::default();
        let mut board = BoardOutputs {
            coil_pwm: pwm.clone(),
            coil_reverse: rev.clone(),
            boost: None,
            motor: misc[0].clone(),
            lamp: misc[1].clone(),
            buzzer: misc[2].clone(),
        };
        let mut out = ControllerOutputs::default();
        out.set_coil(Coil::Sa, Drive::On);
        out.set_coil(Coil::Sb, Drive::Duty(-1.0));
        out.set_coil(Coil::V1, Drive::Duty(0.25));
        out.warning_lamp = true;
        board.write(&out).unwrap();
        // full drive is the whole 2000-count period, a quarter is 500
        assert_eq!((pwm[0].0.get(), rev[0].0.get()), (2000, false));
        assert_eq!((pwm[1].0.get(), rev[1].0.get()), (2000, true), "fast decay");
        assert_eq!(pwm[4].0.get(), 500);
        assert_eq!(pwm[2].0.get(), 0);
        assert!(!misc[0].0.get() && misc[1].0.get() && !misc[2].0.get());
        board.write(&ControllerOutputs::default()).unwrap();
        assert!(pwm.iter().all(|p| p.0.get() == 0) && rev.iter().all(|p| !p.0.get()));
    }
    /// One pin write, as a recording board logs it.
    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Write {
        /// Coil k's PWM channel set to this many of 2000 counts.
        Duty(usize, u16),
        /// Coil k's reverse pin.
        Reverse(usize, bool),
        /// The boost rail's enable.
        Rail(bool),
        /// The motor relay, lamp or buzzer.
        Other,
    }

    type Log = Rc<RefCell<Vec<Write>>>;

    /// A PWM channel (2000 counts) that logs its writes.
    struct RecPwm(usize, Log);
    impl embedded_hal::pwm::ErrorType for RecPwm {
        type Error = Infallible;
    }
    impl SetDutyCycle for RecPwm {
        fn max_duty_cycle(&self) -> u16 {
            2000
        }
        fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Infallible> {
            self.1.borrow_mut().push(Write::Duty(self.0, duty));
            Ok(())
        }
    }

    /// An output pin that logs its writes as `what(level)`.
    struct RecPin(fn(bool) -> Write, Log);
    impl embedded_hal::digital::ErrorType for RecPin {
        type Error = Infallible;
    }
    impl OutputPin for RecPin {
        fn set_high(&mut self) -> Result<(), Infallible> {
            self.1.borrow_mut().push((self.0)(true));
            Ok(())
        }
        fn set_low(&mut self) -> Result<(), Infallible> {
            self.1.borrow_mut().push((self.0)(false));
            Ok(())
        }
    }

    /// A board of recording pins, with the default 2× rail or none.
    fn recording_board(rail: bool) -> (BoardOutputs<RecPwm, RecPin>, Log) {
        let log = Log::default();
        let rev: [fn(bool) -> Write; COILS] = [
            |h| Write::Reverse(0, h),
            |h| Write::Reverse(1, h),
            |h| Write::Reverse(2, h),
            |h| Write::Reverse(3, h),
            |h| Write::Reverse(4, h),
            |h| Write::Reverse(5, h),
        ];
        let board = BoardOutputs {
            coil_pwm: core::array::from_fn(|k| RecPwm(k, log.clone())),
            coil_reverse: rev.map(|f| RecPin(f, log.clone())),
            boost: rail.then(|| BoostRail::new(RecPin(Write::Rail, log.clone()))),
            motor: RecPin(|_| Write::Other, log.clone()),
            lamp: RecPin(|_| Write::Other, log.clone()),
            buzzer: RecPin(|_| Write::Other, log.clone()),
        };
        (board, log)
    }

    /// The board's state after the log's writes: each coil's counts and reverse pin,
    /// and the rail.
    #[derive(Debug, Clone, Copy, Default, PartialEq)]
    struct State {
        duty: [u16; COILS],
        reverse: [bool; COILS],
        rail: bool,
    }

    impl State {
        fn apply(&mut self, w: Write) {
            match w {
                Write::Duty(k, d) => self.duty[k] = d,
                Write::Reverse(k, h) => self.reverse[k] = h,
                Write::Rail(h) => self.rail = h,
                Write::Other => {}
            }
        }
        /// Coil k's voltage, × the supply, with the default 2× rail.
        fn volts(&self, k: usize) -> f64 {
            let v = f64::from(self.duty[k]) / 2000.0 * if self.rail { 2.0 } else { 1.0 };
            if self.reverse[k] {
                -v
            } else {
                v
            }
        }
    }

    /// Write `levels` and return the board's state after it.
    fn write_levels(board: &mut BoardOutputs<RecPwm, RecPin>, log: &Log, levels: [f64; COILS]) -> State {
        let mut out = ControllerOutputs::default();
        for (c, l) in Coil::ALL.iter().zip(levels) {
            out.set_coil(*c, Drive::Duty(l));
        }
        board.write(&out).unwrap();
        let mut s = State::default();
        for w in log.borrow().iter() {
            s.apply(*w);
        }
        s
    }

    #[test]
    fn a_boost_level_switches_the_rail_on_and_every_coil_is_scaled_by_the_ratio() {
        let (mut board, log) = recording_board(true);
        let s = write_levels(&mut board, &log, [2.0, 0.0, 1.0, 0.47, -1.0, 3.0]);
        assert!(s.rail);
        // 2.0 at ratio 2 is the whole period (1000 ‰ = 2000 counts); 1.0 while another
        // coil boosts is half (500 ‰); 0.47 is 235 ‰
        assert_eq!(s.duty, [2000, 0, 1000, 470, 1000, 2000]);
        // fast decay through the rail: −1 is 500 ‰ reverse
        assert_eq!(s.reverse, [false, false, false, false, true, false]);
        // 3.0 is beyond the rail: clamped to it (the rail at full duty)
        assert_eq!(s.volts(5), 2.0);
        for k in 0..5 {
            let asked = [2.0, 0.0, 1.0, 0.47, -1.0][k];
            assert!((s.volts(k) - asked).abs() < 1e-3, "coil {k}: {}", s.volts(k));
        }
    }

    #[test]
    fn without_a_level_over_one_the_rail_is_off_and_duties_are_the_levels() {
        let (mut board, log) = recording_board(true);
        write_levels(&mut board, &log, [2.0; COILS]);
        let s = write_levels(&mut board, &log, [1.0, 0.47, 0.375, -1.0, 0.0, 1.0]);
        assert!(!s.rail);
        assert_eq!(s.duty, [2000, 940, 750, 2000, 0, 2000]);
        assert_eq!(s.reverse, [false, false, false, true, false, false]);
        // and a board at rest never touches the rail but to hold it off
        let (mut board, log) = recording_board(true);
        let s = write_levels(&mut board, &log, [0.0; COILS]);
        assert!(!s.rail && log.borrow().first() == Some(&Write::Rail(false)));
    }

    #[test]
    fn a_board_without_a_rail_clamps_a_boost_level_to_full_duty() {
        let (mut board, log) = recording_board(false);
        let s = write_levels(&mut board, &log, [2.0, 1.0, 0.5, -2.0, 0.0, 0.0]);
        assert_eq!(s.duty, [2000, 2000, 1000, 2000, 0, 0]);
        assert!(s.reverse[3]);
        assert!(!log.borrow().iter().any(|w| matches!(w, Write::Rail(_))));
        // a rail whose ratio is not above 1 is no rail
        let (mut board, log) = recording_board(true);
        if let Some(b) = &mut board.boost {
            b.ratio = f64::NAN;
        }
        let s = write_levels(&mut board, &log, [2.0, 1.0, 0.5, -2.0, 0.0, 0.0]);
        assert!(!s.rail);
        assert_eq!(s.duty, [2000, 2000, 1000, 2000, 0, 0]);
    }

    #[test]
    fn pin_writes_never_put_the_rail_on_a_coil_at_a_duty_for_the_supply() {
        // rail off → on → on → off → on, with coils rising, falling and reversing
        let ticks: [[f64; COILS]; 6] = [
            [1.0, 0.47, 0.0, 0.0, 1.0, 0.0],
            [2.0, 1.0, 0.0, 0.0, 1.0, 0.375],
            [2.0, -1.0, 1.5, 0.0, 1.0, 0.375],
            [1.0, 0.47, 0.2, 0.0, 1.0, 0.0],
            [0.47, -1.0, 2.0, 1.0, 1.0, 0.0],
            [0.0; COILS],
        ];
        let (mut board, log) = recording_board(true);
        let mut state = State::default();
        let mut before = [0.0_f64; COILS];
        for levels in ticks {
            log.borrow_mut().clear();
            write_levels(&mut board, &log, levels);
            let writes = log.borrow().clone();
            let rail_at = writes.iter().position(|w| matches!(w, Write::Rail(_)));
            let last_duty = writes.iter().rposition(|w| matches!(w, Write::Duty(..)));
            let first_duty = writes.iter().position(|w| matches!(w, Write::Duty(..)));
            if state.rail != levels.iter().any(|l| l.abs() > 1.0) {
                // the switch of the rail is on the safe side of every duty write
                if state.rail {
                    assert!(rail_at < first_duty, "rail off before the duties rise");
                } else {
                    assert!(rail_at > last_duty, "rail on after the duties fall");
                }
            }
            // after every single write, no coil has more voltage than the larger of
            // the levels asked for in the last tick and this one
            for w in writes {
                state.apply(w);
                for k in 0..COILS {
                    let most = before[k].abs().max(levels[k].abs()) + 1e-3;
                    assert!(state.volts(k).abs() <= most, "coil {k} after {w:?}: {state:?}");
                }
            }
            before = levels;
        }
    }
}
