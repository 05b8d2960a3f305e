//! The steering controller's interface: what a steer-by-switch controller sees and
//! drives on the real machine, and the [`Controller`] trait (DESIGN.md §1, "the
//! boundary"; issue 9 item 1).
//!
//! The plant owns the physics (coil windings, photo-sensor optics, the switch box's
//! plungers, valves, pumps); a controller owns the logic and sees only the signals a
//! real controller's terminals carry. Two kinds of controller implement the trait: the
//! paper's relay circuits (Figs 5–8, through `sbs-circuit`, adapted in `sbs-sim`) and a
//! software ECU. `sbs-sim` runs either on the same machine.
//!
//! Every quantity is SI (V, A, Pa, rad, s). `#![no_std]`, no allocation, no clock:
//! time is passed in to [`Controller::step`], so a controller is deterministic and
//! runs unchanged on a microcontroller (cross-built for `thumbv7em-none-eabihf` in CI).
#![no_std]
#![warn(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

#[cfg(test)]
extern crate std;

/// Most tongues (contacts) one switch can have: the Fig 6 triplet switch has three
/// (two start, one stop); one spare.
pub const MAX_TONGUES: usize = 4;

/// One tongue (contact) of a push-button switch as the controller's input sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tongue {
    /// True for a stop tongue (normally closed: opens when pressed past its point),
    /// false for a start tongue (normally open: closes when pressed past its point).
    /// Paper, Fig 5: "double stop-start switch"; the staggered "third step" variant
    /// opens the stop tongue before the start tongue closes.
    pub normally_closed: bool,
    /// The contact's present state: true = conducting.
    pub closed: bool,
}

/// The contacts of one push-button switch (b1 or b2 of Figs 5–6, one half of the
/// Fig 7 lever box, or an auxiliary start switch of Fig 8), in the order of the
/// switch's datasheet (the netlist's contact order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SwitchContacts {
    tongues: [Tongue; MAX_TONGUES],
    len: u8,
}

impl SwitchContacts {
    /// A switch with these tongues; beyond [`MAX_TONGUES`] they are dropped (the
    /// machine side refuses such a switch when it is built).
    pub fn new(tongues: &[Tongue]) -> Self {
        let mut s = Self::default();
        for (slot, t) in s.tongues.iter_mut().zip(tongues) {
            *slot = *t;
            s.len += 1;
        }
        s
    }

    /// The tongues.
    pub fn tongues(&self) -> &[Tongue] {
        &self.tongues[..usize::from(self.len)]
    }

    /// Set the state of tongue `k` (ignored beyond the switch's tongues).
    pub fn set_closed(&mut self, k: usize, closed: bool) {
        if let Some(t) = self.tongues[..usize::from(self.len)].get_mut(k) {
            t.closed = closed;
        }
    }

    /// True while any start (normally open) tongue conducts: the switch is pressed
    /// past its first start point.
    pub fn start_closed(&self) -> bool {
        self.tongues().iter().any(|t| !t.normally_closed && t.closed)
    }

    /// True while every stop (normally closed) tongue conducts: the switch is not
    /// pressed past its stop point. A switch without a stop tongue gives true.
    pub fn stop_closed(&self) -> bool {
        self.tongues().iter().all(|t| !t.normally_closed || t.closed)
    }
}

/// The photo sensors on the steering cylinder (paper Fig 2): each output conducts
/// while the target ring is *not* in front of its beam (DESIGN.md §3: "a sensor opens
/// its contact while the target ring is in front of it").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhotoSensor {
    /// Left limit sensor P1.
    P1 = 0,
    /// Right limit sensor P2.
    P2 = 1,
    /// Centre sensor P3.
    P3 = 2,
    /// A second centre sensor beside P3 (circuit `fig5-two-p3`: one per holding rung).
    P3b = 3,
}

impl PhotoSensor {
    /// All sensors, in index order.
    pub const ALL: [PhotoSensor; PHOTO_SENSORS] = [
        PhotoSensor::P1,
        PhotoSensor::P2,
        PhotoSensor::P3,
        PhotoSensor::P3b,
    ];

    /// The sensor's name on the drawings and in the netlists.
    pub fn name(self) -> &'static str {
        match self {
            PhotoSensor::P1 => "P1",
            PhotoSensor::P2 => "P2",
            PhotoSensor::P3 => "P3",
            PhotoSensor::P3b => "P3b",
        }
    }

    /// The sensor called `name`, if the machine has one.
    pub fn from_name(name: &str) -> Option<PhotoSensor> {
        PhotoSensor::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// Number of photo sensor slots.
pub const PHOTO_SENSORS: usize = 4;

/// The solenoid coils a steering controller drives (paper Figs 5, 8, 9).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coil {
    /// Main valve coil S-A: opens P→A, B→T, steers left.
    Sa = 0,
    /// Main valve coil S-B: opens P→B, A→T, steers right.
    Sb = 1,
    /// Auxiliary valve's left coil (Fig 8 S-A).
    AuxSa = 2,
    /// Auxiliary valve's right coil (Fig 8 S-B).
    AuxSb = 3,
    /// Shut-off solenoid V1 (Fig 8: closes the main lines to the cylinder).
    V1 = 4,
    /// Shut-off solenoid V2.
    V2 = 5,
}

/// Number of coils in [`Coil`].
pub const COILS: usize = 6;

impl Coil {
    /// All coils, in index order.
    pub const ALL: [Coil; COILS] = [Coil::Sa, Coil::Sb, Coil::AuxSa, Coil::AuxSb, Coil::V1, Coil::V2];

    /// The coil's name in the netlists (`SA`, `SB` in both circuits, `V1`, `V2`).
    pub fn netlist_name(self) -> &'static str {
        match self {
            Coil::Sa | Coil::AuxSa => "SA",
            Coil::Sb | Coil::AuxSb => "SB",
            Coil::V1 => "V1",
            Coil::V2 => "V2",
        }
    }

    /// True for the coils of the auxiliary circuit (Fig 8).
    pub fn is_aux(self) -> bool {
        !matches!(self, Coil::Sa | Coil::Sb)
    }
}

/// How a driver output is driven over one controller tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Drive {
    /// No voltage across the load.
    #[default]
    Off,
    /// The full supply across the load.
    On,
    /// A fraction of the supply voltage across the load, averaged over the tick: a PWM
    /// duty cycle 0..1, or, for a relay circuit, the voltage across the coil divided by
    /// the supply voltage (contact and wire drops make it a little below 1). Not
    /// clamped: a relay network can put a small reverse voltage on a coil.
    Duty(f64),
}

impl Drive {
    /// The drive as a fraction of the supply voltage: 0, 1 or the duty.
    pub fn level(self) -> f64 {
        match self {
            Drive::Off => 0.0,
            Drive::On => 1.0,
            Drive::Duty(d) => {
                if d.is_finite() {
                    d
                } else {
                    0.0
                }
            }
        }
    }
}

/// What a guidance message asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GuidanceTarget {
    /// A mean wheel angle, rad, + = left (ISO 8855).
    Angle {
        /// The demanded angle, rad.
        wheel_angle_rad: f64,
    },
    /// A steering rate, rad/s, + = towards left: the controller moves its target
    /// angle at this rate.
    Rate {
        /// The demanded rate, rad/s.
        wheel_rate_rad_s: f64,
    },
}

/// Length of a guidance message's authentication tag, bytes (HMAC-SHA256).
pub const GUIDANCE_MAC_LEN: usize = 32;

/// Length of a guidance message's authenticated bytes ([`GuidanceCommand::payload`]).
pub const GUIDANCE_PAYLOAD_LEN: usize = 21;

/// One message of a remote or guidance system's command channel (DESIGN.md §1:
/// remote/robotic steering; the paper's advantage 4), as it arrives at the
/// controller's input: the target, a sequence number that must increase, the sender's
/// timestamp, and a message authentication code over [`GuidanceCommand::payload`]
/// with a key both ends hold. The interface only carries the frame; checking it is
/// the controller's job.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceCommand {
    /// What is demanded.
    pub target: GuidanceTarget,
    /// The sender's message counter: each new message carries a larger one.
    pub sequence: u32,
    /// When the sender made the message, s, on the clock the controller's time is
    /// passed in on (a synchronised clock).
    pub timestamp_s: f64,
    /// The tag over the payload (HMAC-SHA256 for `sbs-ecu`).
    pub mac: [u8; GUIDANCE_MAC_LEN],
}

impl GuidanceCommand {
    /// The authenticated bytes: the target's kind (0 = angle, 1 = rate), its value
    /// (f64, little-endian), the sequence number (u32, little-endian), the timestamp
    /// (f64 seconds, little-endian).
    pub fn payload(&self) -> [u8; GUIDANCE_PAYLOAD_LEN] {
        let (kind, value) = match self.target {
            GuidanceTarget::Angle { wheel_angle_rad } => (0u8, wheel_angle_rad),
            GuidanceTarget::Rate { wheel_rate_rad_s } => (1u8, wheel_rate_rad_s),
        };
        let mut out = [0u8; GUIDANCE_PAYLOAD_LEN];
        let parts: [&[u8]; 4] = [
            &[kind],
            &value.to_le_bytes(),
            &self.sequence.to_le_bytes(),
            &self.timestamp_s.to_le_bytes(),
        ];
        let mut at = 0;
        for part in parts {
            for (slot, byte) in out.iter_mut().skip(at).zip(part) {
                *slot = *byte;
            }
            at += part.len();
        }
        out
    }
}

/// The main line's pressure as the controller's input sees it (paper Fig 9: the pump
/// line upstream of the flow control valve).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PressureSignal {
    /// A pressure switch: its contact, true = closed (the pressure is above the set
    /// point, or has not yet fallen below it by the hysteresis).
    Switch {
        /// The contact conducts.
        closed: bool,
    },
    /// A pressure transducer's reading through its calibration, Pa gauge (quantised
    /// and clamped to the transducer's range).
    Transducer {
        /// The reading, Pa gauge.
        pressure_pa: f64,
    },
}

impl PressureSignal {
    /// The transducer's reading, Pa; `None` for a switch.
    pub fn pressure_pa(self) -> Option<f64> {
        match self {
            PressureSignal::Transducer { pressure_pa } => Some(pressure_pa),
            PressureSignal::Switch { .. } => None,
        }
    }

    /// The switch's contact; `None` for a transducer.
    pub fn switch_closed(self) -> Option<bool> {
        match self {
            PressureSignal::Switch { closed } => Some(closed),
            PressureSignal::Transducer { .. } => None,
        }
    }
}

/// Everything the controller reads at one tick, as the real machine presents it at the
/// controller's terminals.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerInputs {
    /// Main left switch b1 (Figs 5–6), or the left half of the Fig 7 lever box.
    pub b1: SwitchContacts,
    /// Main right switch b2, or the right half of the lever box.
    pub b2: SwitchContacts,
    /// Auxiliary left start switch (Fig 8 b1).
    pub aux_b1: SwitchContacts,
    /// Auxiliary right start switch (Fig 8 b2).
    pub aux_b2: SwitchContacts,
    /// Each photo sensor's output after its optics and response time, indexed by
    /// [`PhotoSensor`]: true = conducting (ring not in front). A slot the machine does
    /// not fit reads true (no sensor: nothing interrupts).
    pub photo_closed: [bool; PHOTO_SENSORS],
    /// A continuous wheel-angle sensor's reading, rad, + = left; `None` when none is
    /// fitted (the paper's tractor has none). The angle the sensor's ADC code gives
    /// through its nominal calibration (the line an ECU stores at end of line), so it
    /// carries the sensor's noise, quantisation, range clamp, sample-and-hold and
    /// faults; not the voltage: a controller works in SI and the calibration is fixed
    /// per sensor (the machine side holds it, `sbs_machine::was`).
    pub wheel_angle_rad: Option<f64>,
    /// The main line's (pump) pressure signal: a pressure switch's contact or a
    /// transducer's reading; `None` when neither is fitted (the paper's tractor).
    pub main_pressure: Option<PressureSignal>,
    /// Voltage of the main supply, V (rms on AC); 0 while it is disconnected.
    pub supply_voltage_v: f64,
    /// Voltage of the auxiliary circuit's own supply (Fig 8), V; 0 while disconnected.
    pub aux_supply_voltage_v: f64,
    /// Measured current of each coil driver, A, indexed by [`Coil`] (0 for a coil the
    /// machine does not fit). A relay circuit cannot read it; a software ECU's driver
    /// stage can (open/short coil diagnosis).
    pub coil_current_a: [f64; COILS],
    /// True while the engine runs (the main pump turns with it: paper Fig 9).
    pub engine_running: bool,
    /// The guidance message that arrived this tick, if any (a stream at, say, 50 Hz
    /// gives one every 20 ticks); unauthenticated as received.
    pub guidance: Option<GuidanceCommand>,
}

impl ControllerInputs {
    /// The output of photo sensor `s`.
    pub fn photo(&self, s: PhotoSensor) -> bool {
        self.photo_closed[s as usize]
    }
}

/// Capacity of a [`Diagnostics`] set.
pub const MAX_DIAGNOSTICS: usize = 8;

/// A fixed-size set of diagnostic codes (no allocation): the controller's fault
/// memory for this tick. Codes are the controller's own; 0 is not a code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Diagnostics {
    codes: [u16; MAX_DIAGNOSTICS],
    len: u8,
}

impl Diagnostics {
    /// Add `code` (nothing if present). Returns false when the set is full, so a
    /// controller can raise a "fault memory full" lamp instead.
    pub fn insert(&mut self, code: u16) -> bool {
        if self.contains(code) {
            return true;
        }
        match self.codes.get_mut(usize::from(self.len)) {
            Some(slot) => {
                *slot = code;
                self.len += 1;
                true
            }
            None => false,
        }
    }

    /// True when `code` is set.
    pub fn contains(&self, code: u16) -> bool {
        self.codes().contains(&code)
    }

    /// The codes set, in the order they were inserted.
    pub fn codes(&self) -> &[u16] {
        &self.codes[..usize::from(self.len)]
    }

    /// True when no code is set.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Everything the controller drives at one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerOutputs {
    /// Drive of each coil, indexed by [`Coil`]: the voltage the driver puts across the
    /// winding, as a fraction of the supply feeding it (main supply for S-A, S-B; the
    /// auxiliary supply for the others).
    pub coils: [Drive; COILS],
    /// The auxiliary motor-pump M's relay (Fig 8), as a fraction of the auxiliary
    /// supply across the motor.
    pub aux_motor: Drive,
    /// The warning lamp on the dashboard.
    pub warning_lamp: bool,
    /// The buzzer.
    pub buzzer: bool,
    /// Diagnostic codes raised this tick.
    pub diagnostics: Diagnostics,
}

impl ControllerOutputs {
    /// The drive of coil `c`.
    pub fn coil(&self, c: Coil) -> Drive {
        self.coils[c as usize]
    }

    /// Set the drive of coil `c`.
    pub fn set_coil(&mut self, c: Coil, d: Drive) {
        self.coils[c as usize] = d;
    }
}

/// A steering controller: reads [`ControllerInputs`], drives [`ControllerOutputs`],
/// once per fixed tick. Time is passed in, never read from a clock (DESIGN.md §2), so
/// the same inputs give the same outputs bit for bit.
pub trait Controller {
    /// The controller's fixed tick, s (the relay circuits: the co-simulation's 1 ms
    /// logic step; a software ECU: its task period). The caller calls
    /// [`Controller::step`] once per tick and holds the outputs in between.
    fn tick_s(&self) -> f64;

    /// Advance one tick starting at `now_s` (s since the start of the run) with the
    /// inputs present at that instant; the outputs hold until the next call.
    fn step(&mut self, now_s: f64, inputs: &ControllerInputs) -> ControllerOutputs;

    /// The auxiliary motor M at its terminals before each tick: armature resistance, Ω,
    /// and back-EMF at its present speed, V. This is not a signal a controller reads:
    /// it is the electrical coupling of a controller whose own wiring carries the
    /// motor's current (the relay circuits of Fig 8, with their fuse and supply, which
    /// must see the inrush and the running current). A controller that switches the
    /// motor through a relay of the machine ignores it, which the default does.
    fn motor_terminals(&mut self, _armature_resistance_ohm: f64, _back_emf_v: f64) {}

    /// The other half of that coupling: what the controller's own wiring puts behind
    /// the motor after its last step, the rest of its network at the motor's terminals
    /// as a Thévenin source (open-circuit voltage, V; resistance, Ω), so that the
    /// armature's current follows the speed the rotor reaches within the tick instead
    /// of the terminal voltage at its start; an infinite resistance where the wiring
    /// leaves the motor's circuit open. `None`, the default: the machine drives the
    /// motor from [`ControllerOutputs::aux_motor`] (through its relay).
    fn motor_source(&self) -> Option<(f64, f64)> {
        None
    }

    /// The skip rule (issue 17): asked right after a [`Controller::step`], true is the
    /// controller's promise that, as long as each further call gets inputs equal to
    /// those of that step (`ControllerInputs == ` the last ones, the guidance frame
    /// included, and [`Controller::motor_terminals`] the same two values as before
    /// it), every further `step` returns outputs equal to the last step's and leaves
    /// the controller in a state from which this promise still holds. A caller may
    /// then skip those calls (and the `motor_terminals` calls before them) and hold
    /// the outputs: nothing the controller drives, now or after its inputs next
    /// change, differs from stepping it tick by tick. Two allowances: values compare
    /// with `==` (0.0 equals −0.0; a controller that tells them apart must not
    /// promise), and a counter that only counts elapsed time and that no output
    /// depends on may lag by the skipped ticks.
    ///
    /// What the promise excludes: anything that runs on the controller's own time
    /// while its inputs stand still — a timer or delay running (a contactor's
    /// pick-up, a return timeout, a diagnostic window), a transition pending, a state
    /// still converging (a lagged current, a filter), a step that reads `now_s`.
    /// The default is no promise (false), which is always correct: every controller
    /// that does not implement it is stepped every tick, as before.
    fn quiet(&self) -> bool {
        false
    }

    /// False for a controller whose [`Controller::step`] never reads
    /// [`ControllerInputs::coil_current_a`] (one without current sense: the relay
    /// circuits, whose contacts and coils are wired, not measured). The skip rule's
    /// comparison ([`Controller::quiet`]) then leaves those values out, so a coil
    /// current still settling onto its drive (the winding's L/R lag, tens of ticks)
    /// does not end a quiet stretch. The default, true, is always correct.
    fn reads_coil_currents(&self) -> bool {
        true
    }
}

impl<C: Controller + ?Sized> Controller for &mut C {
    fn tick_s(&self) -> f64 {
        (**self).tick_s()
    }
    fn step(&mut self, now_s: f64, inputs: &ControllerInputs) -> ControllerOutputs {
        (**self).step(now_s, inputs)
    }
    fn motor_terminals(&mut self, armature_resistance_ohm: f64, back_emf_v: f64) {
        (**self).motor_terminals(armature_resistance_ohm, back_emf_v)
    }
    fn motor_source(&self) -> Option<(f64, f64)> {
        (**self).motor_source()
    }
    fn quiet(&self) -> bool {
        (**self).quiet()
    }
    fn reads_coil_currents(&self) -> bool {
        (**self).reads_coil_currents()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NC: Tongue = Tongue {
        normally_closed: true,
        closed: true,
    };
    const NO: Tongue = Tongue {
        normally_closed: false,
        closed: false,
    };

    #[test]
    fn a_switch_reports_start_and_stop_from_its_tongues() {
        // Fig 5 b1: stop 1-2 (NC), start 3-4 (NO), at rest
        let mut b1 = SwitchContacts::new(&[NC, NO]);
        assert_eq!(b1.tongues().len(), 2);
        assert!(b1.stop_closed() && !b1.start_closed());
        // the third step: stop opened, start not yet closed
        b1.set_closed(0, false);
        assert!(!b1.stop_closed() && !b1.start_closed());
        b1.set_closed(1, true);
        assert!(b1.start_closed());
        b1.set_closed(7, true); // beyond the switch: ignored
        assert_eq!(b1.tongues().len(), 2);
        // more tongues than the capacity are dropped
        assert_eq!(SwitchContacts::new(&[NO; 6]).tongues().len(), MAX_TONGUES);
    }

    #[test]
    fn diagnostics_are_a_set_of_fixed_capacity() {
        let mut d = Diagnostics::default();
        assert!(d.is_empty());
        for code in 1..=MAX_DIAGNOSTICS as u16 {
            assert!(d.insert(code));
        }
        assert!(d.insert(3), "present already: no room needed");
        assert!(!d.insert(99), "full");
        assert_eq!(d.codes().len(), MAX_DIAGNOSTICS);
        assert!(d.contains(5) && !d.contains(99));
    }

    #[test]
    fn drive_levels() {
        assert_eq!(Drive::Off.level(), 0.0);
        assert_eq!(Drive::On.level(), 1.0);
        assert_eq!(Drive::Duty(0.25).level(), 0.25);
        assert_eq!(Drive::Duty(f64::NAN).level(), 0.0);
        assert_eq!(ControllerOutputs::default().coil(Coil::V2), Drive::Off);
    }

    #[test]
    fn a_pressure_signal_is_a_switch_or_a_transducer() {
        let t = PressureSignal::Transducer { pressure_pa: 1.25e7 };
        assert_eq!((t.pressure_pa(), t.switch_closed()), (Some(1.25e7), None));
        let s = PressureSignal::Switch { closed: true };
        assert_eq!((s.pressure_pa(), s.switch_closed()), (None, Some(true)));
        assert_eq!(ControllerInputs::default().main_pressure, None);
    }

    #[test]
    fn names_round_trip() {
        for s in PhotoSensor::ALL {
            assert_eq!(PhotoSensor::from_name(s.name()), Some(s));
            assert_eq!(PhotoSensor::ALL[s as usize], s);
        }
        for c in Coil::ALL {
            assert_eq!(Coil::ALL[c as usize], c);
        }
        assert_eq!(PhotoSensor::from_name("P4"), None);
    }
}
