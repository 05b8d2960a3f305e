//! The physical parts between a steering controller and the hydraulics (DESIGN.md §1,
//! "the plant owns the physics, controllers own the logic"; issue 9 item 1):
//!
//! - [`winding`]: a coil winding's R/L current lag (the valve coils S-A, S-B, the
//!   auxiliary coils, the shut-off solenoids V1/V2; the motor M's armature is the
//!   plant's, which owns its mechanics);
//! - [`photo`]: a photo sensor's optics (its position on the cylinder, the window in
//!   which the target ring interrupts the beam) and its response time (paper Fig 2);
//! - [`switch_box`]: the push-button switches' plungers and tongues: travel → contact
//!   states at the staggered actuation points (paper Figs 5–7);
//! - [`was`]: a wheel-angle sensor (ratiometric output, ADC, noise from a seeded
//!   generator, sample-and-hold, range clamp), not on the paper's tractor;
//! - [`pressure`]: the main line's pressure switch or transducer;
//! - [`Machine`]: one set of them, fed by a controller's outputs and read into its
//!   inputs by the co-simulation (`sbs-sim`).
//!
//! `no_std`, no allocation, time passed in. Units: SI, except plunger travel and
//! actuation points in mm (the switch datasheets' and the netlists' unit, named `_mm`).
#![no_std]
#![warn(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

#[cfg(test)]
extern crate std;

pub mod photo;
pub mod pressure;
pub mod switch_box;
pub mod was;
pub mod winding;

pub use photo::{PhotoSensorModel, PhotoSensorParams, SensorFault};
pub use pressure::{PressureFault, PressureSensor, PressureSensorParams};
pub use switch_box::{Button, ButtonTongue, LeverLinkage, SwitchBox, TongueFault};
pub use was::{WasFault, WasParams, WheelAngleSensor};
pub use winding::{CoilFault, Winding, WindingParams, SHORTED_COIL_RESISTANCE_OHM};

use sbs_control::{Coil, ControllerOutputs, PressureSignal, COILS, PHOTO_SENSORS};

/// Why a fault's scenario spelling was refused ([`SensorFault::parse`],
/// [`WasFault::parse`], [`PressureFault::parse`]). The kind and its number come
/// separately: the caller reads the number from its own key and passes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultSpellingError {
    /// Not a kind this sensor takes.
    Unknown,
    /// The kind needs a number (`offset`, `noisy`) and none was given.
    NeedsValue,
    /// The kind takes no number and one was given.
    TakesNoValue,
    /// The number is not finite, or out of its range (a negative σ).
    BadValue,
}

impl core::fmt::Display for FaultSpellingError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            FaultSpellingError::Unknown => "not a fault kind of this sensor",
            FaultSpellingError::NeedsValue => "this fault kind needs a value",
            FaultSpellingError::TakesNoValue => "this fault kind takes no value",
            FaultSpellingError::BadValue => "the value is not finite or out of range",
        })
    }
}

/// The machine's electrical and optical parts: one winding per coil the machine fits
/// (indexed by [`Coil`]), whether the auxiliary motor is fitted, the photo sensors
/// (indexed by [`sbs_control::PhotoSensor`]), the main switch box and the two
/// auxiliary start switches.
#[derive(Debug, Clone)]
pub struct Machine {
    /// The windings of the coils fitted.
    pub coils: [Option<Winding>; COILS],
    /// Whether the auxiliary motor M is fitted. Its armature (resistance, back-EMF,
    /// current) is the plant's (`sbs-hydraulics`), which owns its mechanics: one model
    /// of the motor for every controller (issue 9).
    pub motor_fitted: bool,
    /// The photo sensors fitted.
    pub photo: [Option<PhotoSensorModel>; PHOTO_SENSORS],
    /// The main switch box (b1, b2 or the Fig 7 lever box).
    pub switch_box: SwitchBox,
    /// The auxiliary start switches (Fig 8 b1, b2).
    pub aux_b1: Button,
    /// The auxiliary right start switch.
    pub aux_b2: Button,
    /// The wheel-angle sensor, if fitted (not on the paper's tractor).
    pub was: Option<WheelAngleSensor>,
    /// The main line's pressure switch or transducer, if fitted.
    pub main_pressure: Option<PressureSensor>,
    /// Voltage across the motor over the last tick, V.
    motor_voltage_v: f64,
    /// Whether the motor's armature circuit was open over the last tick.
    motor_circuit_open: bool,
}

impl Machine {
    /// A machine of these parts, at rest (no current, sensors as at the centre).
    pub fn new(
        coils: [Option<WindingParams>; COILS],
        motor_fitted: bool,
        photo: [Option<PhotoSensorParams>; PHOTO_SENSORS],
        switch_box: SwitchBox,
        aux_b1: Button,
        aux_b2: Button,
    ) -> Self {
        Self {
            coils: coils.map(|c| c.map(Winding::new)),
            motor_fitted,
            photo: photo.map(|p| p.map(PhotoSensorModel::new)),
            switch_box,
            aux_b1,
            aux_b2,
            was: None,
            main_pressure: None,
            motor_voltage_v: 0.0,
            motor_circuit_open: true,
        }
    }

    /// The same machine with a wheel-angle sensor (`None`: without).
    pub fn with_was(mut self, was: Option<WasParams>) -> Self {
        self.was = was.map(WheelAngleSensor::new);
        self
    }

    /// The same machine with a pressure sensor on the main line (`None`: without).
    pub fn with_main_pressure(mut self, sensor: Option<PressureSensorParams>) -> Self {
        self.main_pressure = sensor.map(PressureSensor::new);
        self
    }

    /// The signal sensors see the plant at `now_s`: the wheel-angle sensor the mean
    /// wheel angle `wheel_angle_rad` (it samples if a sample is due), the pressure
    /// sensor the main line at `main_pressure_pa` (Pa gauge).
    pub fn sense_signals(&mut self, now_s: f64, wheel_angle_rad: f64, main_pressure_pa: f64) {
        if let Some(w) = &mut self.was {
            w.sample(now_s, wheel_angle_rad);
        }
        if let Some(p) = &mut self.main_pressure {
            p.sense(main_pressure_pa);
        }
    }

    /// The wheel-angle sensor's reading, rad (`None` when none is fitted).
    pub fn was_reading_rad(&self) -> Option<f64> {
        self.was.as_ref().map(|w| w.reading_rad())
    }

    /// The main line's pressure signal (`None` when no sensor is fitted).
    pub fn main_pressure_signal(&self) -> Option<PressureSignal> {
        self.main_pressure.as_ref().map(|p| p.signal())
    }

    /// The sensors' optics see the target ring at `ring_m` (m from centre, + = left).
    pub fn sense(&mut self, ring_m: f64) {
        for s in self.photo.iter_mut().flatten() {
            s.sense(ring_m);
        }
    }

    /// True when every photo sensor holds at `ring_m` ([`PhotoSensorModel::holds_at`]):
    /// sensing the ring there and running the response timers would change no output.
    pub fn photo_holds_at(&self, ring_m: f64) -> bool {
        self.photo.iter().flatten().all(|s| s.holds_at(ring_m))
    }

    /// True when every photo sensor holds at every ring position between `a_m` and
    /// `b_m` ([`PhotoSensorModel::holds_over`]): a ring interpolated linearly between
    /// two integrator states changes no output at any tick in between.
    pub fn photo_holds_over(&self, a_m: f64, b_m: f64) -> bool {
        self.photo.iter().flatten().all(|s| s.holds_over(a_m, b_m))
    }

    /// True when a wheel-angle sensor or a main-line pressure sensor is fitted: signals
    /// that sample the plant's state itself rather than a beam edge.
    pub fn has_signal_sensors(&self) -> bool {
        self.was.is_some() || self.main_pressure.is_some()
    }

    /// Run the sensors' response timers over `dt_s`.
    pub fn advance_sensors(&mut self, dt_s: f64) {
        for s in self.photo.iter_mut().flatten() {
            s.advance(dt_s);
        }
    }

    /// Each sensor's output (true = conducting); a slot without a sensor reads true.
    pub fn photo_outputs(&self) -> [bool; PHOTO_SENSORS] {
        self.photo.map(|s| s.is_none_or(|s| s.output_closed()))
    }

    /// Feed the windings with the controller's drives for one tick of `dt_s`: the main
    /// coils from `supply_v`, the auxiliary coils and the motor from `aux_supply_v`.
    pub fn drive(&mut self, out: &ControllerOutputs, supply_v: f64, aux_supply_v: f64, dt_s: f64) {
        let v = Self::coil_voltages_v(out, supply_v, aux_supply_v);
        for (w, v) in self.coils.iter_mut().zip(v) {
            if let Some(w) = w {
                w.step(dt_s, v);
            }
        }
        self.motor_voltage_v = if self.motor_fitted {
            out.aux_motor.level() * aux_supply_v
        } else {
            0.0
        };
        // A drive of no level is an open contact (the ECU's motor relay, Fig 8's diodes
        // blocking), not a short across the armature: the motor carries no current.
        self.motor_circuit_open = !self.motor_fitted || out.aux_motor.level() == 0.0;
    }

    /// The voltage [`Machine::drive`] puts across each coil's winding for the drives
    /// `out`, V, indexed by [`Coil`]: the main coils' levels of `supply_v`, the
    /// auxiliary coils' of `aux_supply_v`.
    pub fn coil_voltages_v(out: &ControllerOutputs, supply_v: f64, aux_supply_v: f64) -> [f64; COILS] {
        Coil::ALL.map(|c| out.coil(c).level() * if c.is_aux() { aux_supply_v } else { supply_v })
    }

    /// Current in coil `c`'s winding, A (signed; 0 when not fitted).
    pub fn coil_current_a(&self, c: Coil) -> f64 {
        self.coils[c as usize].map_or(0.0, |w| w.current_a())
    }

    /// True when coil `c` is fitted.
    pub fn has_coil(&self, c: Coil) -> bool {
        self.coils[c as usize].is_some()
    }

    /// Every coil driver's current, A, indexed by [`Coil`] (a driver stage's current
    /// sense: the turns' current when healthy, the short's when shorted, 0 when open).
    pub fn coil_currents_a(&self) -> [f64; COILS] {
        let mut i = [0.0; COILS];
        for (slot, w) in i.iter_mut().zip(&self.coils) {
            *slot = w.map_or(0.0, |w| w.driver_current_a());
        }
        i
    }

    /// Voltage across the auxiliary motor over the last tick, V.
    pub fn motor_voltage_v(&self) -> f64 {
        self.motor_voltage_v
    }

    /// Whether the auxiliary motor's armature circuit was open over the last tick: no
    /// motor fitted, or its drive off (no current flows, whatever the rotor's speed).
    pub fn motor_circuit_open(&self) -> bool {
        self.motor_circuit_open
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A machine of no windings, no photo sensors and default switches.
    fn bare() -> Machine {
        Machine::new(
            [None; COILS],
            false,
            [None; PHOTO_SENSORS],
            SwitchBox::default(),
            Button::default(),
            Button::default(),
        )
    }

    #[test]
    fn a_machine_without_signal_sensors_reads_none() {
        let mut m = bare();
        m.sense_signals(0.0, 0.5, 1.0e7);
        assert_eq!(m.was_reading_rad(), None);
        assert_eq!(m.main_pressure_signal(), None);
    }

    #[test]
    fn the_machine_feeds_its_was_and_pressure_sensor_and_their_faults_act() {
        let mut m = bare()
            .with_was(Some(WasParams {
                range_rad: 1.2,
                resolution_bits: 16,
                noise_rad: 0.0,
                sample_rate_hz: 100.0,
                seed: 3,
            }))
            .with_main_pressure(Some(PressureSensorParams::Switch {
                set_point_pa: 5.0e6,
                hysteresis_pa: 1.0e6,
            }));
        // 16 bits over 5 V, 4 V over 2.4 rad: one step is 5/65536 · 0.6 rad/V = 46 µrad
        let lsb = 5.0 / 65536.0 * 2.4 / 4.0;
        m.sense_signals(0.0, 0.5, 6.0e6);
        assert!((m.was_reading_rad().unwrap() - 0.5).abs() <= 0.5 * lsb + 1e-12);
        assert_eq!(
            m.main_pressure_signal(),
            Some(PressureSignal::Switch { closed: true })
        );
        // both stuck: a new angle and a lost pump change nothing
        if let Some(w) = &mut m.was {
            w.set_fault(WasFault::Stuck);
        }
        if let Some(p) = &mut m.main_pressure {
            p.set_fault(PressureFault::Stuck);
        }
        m.sense_signals(0.01, -0.5, 0.0);
        assert!((m.was_reading_rad().unwrap() - 0.5).abs() <= 0.5 * lsb + 1e-12);
        assert_eq!(
            m.main_pressure_signal(),
            Some(PressureSignal::Switch { closed: true })
        );
        // healthy again: the next due sample follows; below set point − hysteresis opens
        if let Some(w) = &mut m.was {
            w.set_fault(WasFault::None);
        }
        if let Some(p) = &mut m.main_pressure {
            p.set_fault(PressureFault::None);
        }
        m.sense_signals(0.02, -0.5, 3.9e6);
        assert!((m.was_reading_rad().unwrap() + 0.5).abs() <= 0.5 * lsb + 1e-12);
        assert_eq!(
            m.main_pressure_signal(),
            Some(PressureSignal::Switch { closed: false })
        );
    }
}
