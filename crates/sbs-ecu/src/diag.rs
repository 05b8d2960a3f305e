//! The ECU's diagnostic codes: each with its description, how it is detected and the
//! reaction, latched with the time it was first seen (docs/ecu.md lists them).

use sbs_control::Coil;

/// What is wrong with a coil, judged from its driver's current sense.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoilFault {
    /// Driven, but carrying under `coil_open_fraction` of the expected current.
    Open,
    /// Driven, carrying over `coil_short_fraction` of the expected current.
    Short,
    /// Commanded off, carrying over `coil_stuck_on_fraction` of its current.
    StuckOn,
}

/// A diagnostic code. [`DiagCode::code`] gives its number, shown as `E<number>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiagCode {
    /// A coil's current does not match its command (codes 11–63: tens = the coil,
    /// S-A 1, S-B 2, aux S-A 3, aux S-B 4, V1 5, V2 6; units = open 1, short 2,
    /// driver stuck on 3).
    Coil(Coil, CoilFault),
    /// b1's start tongue closed while its stop tongue is closed (a stuck contact).
    B1Inconsistent,
    /// b2's start tongue closed while its stop tongue is closed.
    B2Inconsistent,
    /// The automatic return outlasted its time budget, or reached the opposite limit
    /// sensor: P3 missed the ring (blind P3).
    ReturnTimeout,
    /// The WAS crossed centre without P3 seeing the ring (blind P3, caught by the WAS).
    P3MissedCrossing,
    /// The WAS reads out of range, not a number, or disagrees with P3.
    WasImplausible,
    /// P3 kept seeing the ring through a turn, or changed without a steering command.
    P3Implausible,
    /// At power-up the wheels were neither at centre nor at a limit, and no WAS: the
    /// side of centre is unknown.
    PositionUnknown,
    /// Power-up self-test: two photo sensors saw the ring at once (a sensor or its wiring
    /// stuck); the position cannot be trusted.
    SensorsContradict,
    /// With a WAS: the wheels moved with no steering coil driven (a spool stuck open,
    /// a driver stuck on the valve side): unintended steering.
    UnintendedSteering,
    /// A steering coil pulled with no motion of the wheels (a spool stuck at centre, a
    /// pump, hose, relief or flow control lost): with a WAS, less than 0.5° in 0.15 s;
    /// without one, a main coil pulled for 0.15 s with the ring still in the window it
    /// must leave (P3 from centre, P1/P2 in a return from the limit), or a return the
    /// main circuit drove to its budget with no sensor edge (there also E81).
    SpoolStuck,
    /// The main supply was below `undervoltage_v`.
    SupplyUnderVoltage,
    /// The main-line pressure was lost while the engine ran.
    PressureLost,
    /// Information: the engine was off and the auxiliary circuit steered.
    AuxiliarySteering,
    /// Neither the main nor the auxiliary circuit could steer: fail-silent.
    NoSteeringLeft,
    /// Guidance ended: no valid message for the timeout, the WAS lost, or guidance
    /// asked for with no trusted WAS.
    GuidanceLost,
    /// Information: a guidance message was rejected (bad MAC, old sequence number,
    /// stale or future timestamp); each is counted.
    GuidanceRejected,
}

/// The codes that say what happened, not that a part is faulty
/// ([`DiagCode::is_transient`]).
const TRANSIENT: [DiagCode; 4] = [
    DiagCode::SupplyUnderVoltage,
    DiagCode::AuxiliarySteering,
    DiagCode::GuidanceLost,
    DiagCode::GuidanceRejected,
];

/// Number of distinct codes (the latch table's size).
pub const CODES: usize = 6 * 3 + 16;

fn coil_number(c: Coil) -> u16 {
    match c {
        Coil::Sa => 1,
        Coil::Sb => 2,
        Coil::AuxSa => 3,
        Coil::AuxSb => 4,
        Coil::V1 => 5,
        Coil::V2 => 6,
    }
}

fn fault_number(f: CoilFault) -> u16 {
    match f {
        CoilFault::Open => 1,
        CoilFault::Short => 2,
        CoilFault::StuckOn => 3,
    }
}

impl DiagCode {
    /// A code that says what happened, not that a part of the machine is faulty: a
    /// main supply dip ridden through (E91), the auxiliary circuit steering with the
    /// engine off (E93), guidance ended (E95), a guidance message rejected (E96). Once
    /// the condition has passed the machine is as sound as before, so these do not stop
    /// the centring trim.
    pub fn is_transient(self) -> bool {
        TRANSIENT.contains(&self)
    }

    /// The code's number (shown as `E<number>` in trace.csv and summary.json).
    pub fn code(self) -> u16 {
        match self {
            DiagCode::Coil(c, f) => 10 * coil_number(c) + fault_number(f),
            DiagCode::B1Inconsistent => 71,
            DiagCode::B2Inconsistent => 72,
            DiagCode::ReturnTimeout => 81,
            DiagCode::P3MissedCrossing => 82,
            DiagCode::WasImplausible => 83,
            DiagCode::P3Implausible => 84,
            DiagCode::PositionUnknown => 85,
            DiagCode::SensorsContradict => 86,
            DiagCode::UnintendedSteering => 87,
            DiagCode::SpoolStuck => 88,
            DiagCode::SupplyUnderVoltage => 91,
            DiagCode::PressureLost => 92,
            DiagCode::AuxiliarySteering => 93,
            DiagCode::NoSteeringLeft => 94,
            DiagCode::GuidanceLost => 95,
            DiagCode::GuidanceRejected => 96,
        }
    }

    /// The slot of the latch table, 0..[`CODES`].
    pub(crate) fn slot(self) -> usize {
        match self {
            DiagCode::Coil(c, f) => usize::from(coil_number(c) - 1) * 3 + usize::from(fault_number(f) - 1),
            DiagCode::B1Inconsistent => 18,
            DiagCode::B2Inconsistent => 19,
            DiagCode::ReturnTimeout => 20,
            DiagCode::P3MissedCrossing => 21,
            DiagCode::WasImplausible => 22,
            DiagCode::P3Implausible => 23,
            DiagCode::PositionUnknown => 24,
            DiagCode::SupplyUnderVoltage => 25,
            DiagCode::PressureLost => 26,
            DiagCode::AuxiliarySteering => 27,
            DiagCode::NoSteeringLeft => 28,
            DiagCode::GuidanceLost => 29,
            DiagCode::GuidanceRejected => 30,
            DiagCode::SensorsContradict => 31,
            DiagCode::UnintendedSteering => 32,
            DiagCode::SpoolStuck => 33,
        }
    }

    /// The code of `number`, if it is one.
    pub fn from_code(number: u16) -> Option<DiagCode> {
        let coil = match number / 10 {
            1 => Some(Coil::Sa),
            2 => Some(Coil::Sb),
            3 => Some(Coil::AuxSa),
            4 => Some(Coil::AuxSb),
            5 => Some(Coil::V1),
            6 => Some(Coil::V2),
            _ => None,
        };
        let fault = match number % 10 {
            1 => Some(CoilFault::Open),
            2 => Some(CoilFault::Short),
            3 => Some(CoilFault::StuckOn),
            _ => None,
        };
        if let (Some(c), Some(f)) = (coil, fault) {
            return Some(DiagCode::Coil(c, f));
        }
        Some(match number {
            71 => DiagCode::B1Inconsistent,
            72 => DiagCode::B2Inconsistent,
            81 => DiagCode::ReturnTimeout,
            82 => DiagCode::P3MissedCrossing,
            83 => DiagCode::WasImplausible,
            84 => DiagCode::P3Implausible,
            85 => DiagCode::PositionUnknown,
            86 => DiagCode::SensorsContradict,
            87 => DiagCode::UnintendedSteering,
            88 => DiagCode::SpoolStuck,
            91 => DiagCode::SupplyUnderVoltage,
            92 => DiagCode::PressureLost,
            93 => DiagCode::AuxiliarySteering,
            94 => DiagCode::NoSteeringLeft,
            95 => DiagCode::GuidanceLost,
            96 => DiagCode::GuidanceRejected,
            _ => return None,
        })
    }

    /// True for a fault (it lights the warning lamp); false for the information code
    /// [`DiagCode::AuxiliarySteering`].
    pub fn is_fault(self) -> bool {
        !matches!(self, DiagCode::AuxiliarySteering | DiagCode::GuidanceRejected)
    }

    /// One line: what the code means.
    pub fn description(self) -> &'static str {
        match self {
            DiagCode::Coil(_, CoilFault::Open) => "coil open: driven, current under half the expected",
            DiagCode::Coil(_, CoilFault::Short) => "coil short: driven, current over 1.5x the expected",
            DiagCode::Coil(_, CoilFault::StuckOn) => {
                "driver stuck on: commanded off, the coil carries current"
            }
            DiagCode::B1Inconsistent => "switch b1: start tongue closed with the stop tongue closed",
            DiagCode::B2Inconsistent => "switch b2: start tongue closed with the stop tongue closed",
            DiagCode::ReturnTimeout => {
                "return to straight outlasted its budget or reached the opposite limit: P3 blind"
            }
            DiagCode::P3MissedCrossing => "the wheel-angle sensor crossed centre without a P3 edge: P3 blind",
            DiagCode::WasImplausible => "wheel-angle sensor out of range or against P3",
            DiagCode::P3Implausible => "P3 kept the ring through a turn, or changed with no steering command",
            DiagCode::PositionUnknown => "power-up off centre without a wheel-angle sensor: side unknown",
            DiagCode::SensorsContradict => "power-up self-test: two photo sensors see the ring at once",
            DiagCode::UnintendedSteering => {
                "the wheels moved with no steering coil driven: unintended steering"
            }
            DiagCode::SpoolStuck => {
                "a steering coil pulled and the wheels did not move: spool stuck or main oil lost"
            }
            DiagCode::SupplyUnderVoltage => "main supply under-voltage",
            DiagCode::PressureLost => "main-line pressure lost while the engine runs",
            DiagCode::AuxiliarySteering => "engine off: steering through the auxiliary circuit",
            DiagCode::NoSteeringLeft => "neither the main nor the auxiliary circuit can steer",
            DiagCode::GuidanceLost => {
                "guidance ended: no valid message within the timeout, or no trusted wheel-angle sensor"
            }
            DiagCode::GuidanceRejected => {
                "guidance message rejected: bad MAC, old sequence number or stale timestamp"
            }
        }
    }

    /// One line: what the ECU does about it.
    pub fn reaction(self) -> &'static str {
        match self {
            DiagCode::Coil(c, _) if !c.is_aux() => {
                "main coil drivers off; steering moves to the auxiliary circuit; lamp and buzzer"
            }
            DiagCode::Coil(_, _) => "that driver off; lamp",
            DiagCode::B1Inconsistent | DiagCode::B2Inconsistent => {
                "the switch counts as released (automatic return); lamp"
            }
            DiagCode::ReturnTimeout => {
                "return stopped, no automatic return until the ring is seen again; lamp and buzzer"
            }
            DiagCode::P3MissedCrossing => "centring from the wheel-angle sensor alone; lamp",
            DiagCode::WasImplausible => "wheel-angle sensor ignored, photo sensors only; lamp",
            DiagCode::P3Implausible => "side of centre from the drive direction and the limit sensors; lamp",
            DiagCode::PositionUnknown => "no automatic return until P1, P2 or P3 sees the ring; lamp",
            DiagCode::SensorsContradict => "steering off (the lever does nothing); lamp and buzzer",
            DiagCode::UnintendedSteering => {
                "shut-off valves V1/V2 closed, the main circuit given up: the auxiliary circuit steers; lamp and buzzer"
            }
            DiagCode::SpoolStuck => {
                "that circuit given up: failover to the auxiliary circuit (fail-silent if it was the auxiliary); lamp and buzzer"
            }
            DiagCode::SupplyUnderVoltage => {
                "coil currents not judged; the pending manoeuvre is kept and finished when the supply is back; lamp"
            }
            DiagCode::PressureLost => "automatic failover to the auxiliary circuit; lamp and buzzer",
            DiagCode::AuxiliarySteering => "lever steers through the auxiliary circuit; lamp and buzzer while it steers",
            DiagCode::NoSteeringLeft => "all drivers off (fail-silent); lamp and buzzer",
            DiagCode::GuidanceLost => "the wheels hold; steering handed back to the driver's lever; lamp",
            DiagCode::GuidanceRejected => "the message ignored and counted",
        }
    }
}

/// The latch table: the time each code was first seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Latch {
    at_s: [Option<f64>; CODES],
}

impl Default for Latch {
    fn default() -> Self {
        Self { at_s: [None; CODES] }
    }
}

impl Latch {
    /// Latch `code` at `now_s`; true when it is new.
    pub(crate) fn set(&mut self, code: DiagCode, now_s: f64) -> bool {
        match self.at_s.get_mut(code.slot()) {
            Some(slot @ None) => {
                *slot = Some(now_s);
                true
            }
            _ => false,
        }
    }

    /// Whether a code that is not [`DiagCode::is_transient`] is latched.
    pub(crate) fn any_fault(&self) -> bool {
        self.at_s
            .iter()
            .enumerate()
            .any(|(slot, at)| at.is_some() && !TRANSIENT.iter().any(|c| c.slot() == slot))
    }

    /// When `code` was latched.
    pub(crate) fn at(&self, code: DiagCode) -> Option<f64> {
        self.at_s.get(code.slot()).copied().flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_has_its_own_number_and_slot_and_round_trips() {
        let mut all = std::vec::Vec::new();
        for c in Coil::ALL {
            for f in [CoilFault::Open, CoilFault::Short, CoilFault::StuckOn] {
                all.push(DiagCode::Coil(c, f));
            }
        }
        for n in [71, 72, 81, 82, 83, 84, 85, 86, 87, 88, 91, 92, 93, 94, 95, 96] {
            all.push(DiagCode::from_code(n).unwrap());
        }
        assert_eq!(all.len(), CODES);
        let mut slots: std::vec::Vec<usize> = all.iter().map(|d| d.slot()).collect();
        slots.sort_unstable();
        assert_eq!(slots, (0..CODES).collect::<std::vec::Vec<_>>());
        for d in &all {
            assert_eq!(DiagCode::from_code(d.code()), Some(*d));
            assert!(!d.description().is_empty() && !d.reaction().is_empty());
        }
        assert_eq!(DiagCode::Coil(Coil::Sb, CoilFault::Short).code(), 22);
        // the transient codes, and only they, leave the latch without a fault
        for d in &all {
            let mut latch = Latch::default();
            latch.set(*d, 1.0);
            assert_eq!(latch.any_fault(), !d.is_transient(), "{d:?}");
        }
        let transient: std::vec::Vec<u16> = all
            .iter()
            .filter(|d| d.is_transient())
            .map(|d| d.code())
            .collect();
        assert_eq!(transient, [91, 93, 95, 96]);
        assert_eq!(DiagCode::from_code(70), None);
        assert_eq!(DiagCode::from_code(14), None);
    }
}
