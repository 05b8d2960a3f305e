//! Faults of the hydraulic plant (issue 9 item 3, the plant half).
//!
//! A [`PlantFault`] is one failed element in one failure mode. The plant holds a set
//! of them as part of its state ([`crate::Plant::set_fault`],
//! [`crate::Plant::clear_fault`], [`crate::Plant::clear_faults`]); scripts name them
//! by an element and a kind ([`PlantFault::element`], [`PlantFault::kind`],
//! [`PlantFault::parse`], [`PlantFault::ALL`]). A stuck part is taken to be in its
//! stuck position from the moment the fault is set (a jammed part does not travel
//! there first). `no_std`, `Copy`, no allocation.
//!
//! The element names `V1`, `V2` are also the names of the shut-off solenoids' coils
//! in the circuits (Fig 8); here they name the valves' mechanical faults only.

/// One failed element of the hydraulic plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PlantFault {
    /// Main 4/3 spool jammed in its centre: the coils SA/SB do nothing.
    MainSpoolStuckCentre,
    /// Main spool jammed at full SA travel (P→A, B→T open: steers left).
    MainSpoolStuckLeft,
    /// Main spool jammed at full SB travel (P→B, A→T open: steers right).
    MainSpoolStuckRight,
    /// Main pump delivers nothing (drive lost, sheared shaft); its internal leakage
    /// stays.
    PumpLost,
    /// Hose of chamber A burst: an orifice from chamber A to tank
    /// ([`crate::HydraulicsParams::hose_burst_area_m2`]).
    HoseABurst,
    /// Hose of chamber B burst.
    HoseBBurst,
    /// Pump line burst: an orifice from the pump node P to tank.
    HosePBurst,
    /// Main relief valve stuck open: an orifice from P to tank of the opening the
    /// valve has at its rated flow ([`crate::HydraulicsParams::relief_stuck_open_area_m2`]).
    ReliefStuckOpen,
    /// Flow control valve stuck closed: the P→A and P→B paths pass only the spool's
    /// clearance leakage.
    FlowControlStuckClosed,
    /// Auxiliary pump's inlet check valve stuck open: the auxiliary line drains back
    /// through the pump (its leakage path) to the secondary reservoir.
    CheckValveStuckOpen,
    /// Auxiliary pump's inlet check valve stuck closed: no auxiliary delivery.
    CheckValveStuckClosed,
    /// Shut-off valve V1 (chamber A line) stuck open: its coil does not close it.
    V1StuckOpen,
    /// Shut-off valve V1 stuck closed (the A line blocked, leakage only).
    V1StuckClosed,
    /// Shut-off valve V2 (chamber B line) stuck open.
    V2StuckOpen,
    /// Shut-off valve V2 stuck closed.
    V2StuckClosed,
    /// Auxiliary motor-pump's rotor locked: speed 0, the motor draws its stall
    /// current V/R.
    AuxMotorStalled,
    /// Auxiliary relief valve stuck open (issue 11 item 1): an orifice from the aux
    /// line X to the secondary reservoir of the opening the valve has at its rated
    /// flow ([`crate::HydraulicsParams::aux_relief_stuck_open_area_m2`]).
    AuxReliefStuckOpen,
}

/// Number of [`PlantFault`] variants.
pub const PLANT_FAULTS: usize = 17;

impl PlantFault {
    /// Every fault, in declaration order.
    pub const ALL: [PlantFault; PLANT_FAULTS] = [
        PlantFault::MainSpoolStuckCentre,
        PlantFault::MainSpoolStuckLeft,
        PlantFault::MainSpoolStuckRight,
        PlantFault::PumpLost,
        PlantFault::HoseABurst,
        PlantFault::HoseBBurst,
        PlantFault::HosePBurst,
        PlantFault::ReliefStuckOpen,
        PlantFault::FlowControlStuckClosed,
        PlantFault::CheckValveStuckOpen,
        PlantFault::CheckValveStuckClosed,
        PlantFault::V1StuckOpen,
        PlantFault::V1StuckClosed,
        PlantFault::V2StuckOpen,
        PlantFault::V2StuckClosed,
        PlantFault::AuxMotorStalled,
        PlantFault::AuxReliefStuckOpen,
    ];

    /// The failed element's stable name for scripts: `main_valve`, `pump`, `hose_a`,
    /// `hose_b`, `hose_p`, `relief`, `flow_control`, `check_valve`, `V1`, `V2`,
    /// `aux_motor`, `aux_relief`.
    pub const fn element(self) -> &'static str {
        use PlantFault::*;
        match self {
            MainSpoolStuckCentre | MainSpoolStuckLeft | MainSpoolStuckRight => "main_valve",
            PumpLost => "pump",
            HoseABurst => "hose_a",
            HoseBBurst => "hose_b",
            HosePBurst => "hose_p",
            ReliefStuckOpen => "relief",
            FlowControlStuckClosed => "flow_control",
            CheckValveStuckOpen | CheckValveStuckClosed => "check_valve",
            V1StuckOpen | V1StuckClosed => "V1",
            V2StuckOpen | V2StuckClosed => "V2",
            AuxMotorStalled => "aux_motor",
            AuxReliefStuckOpen => "aux_relief",
        }
    }

    /// The failure mode's stable name for scripts: `stuck-centre`, `stuck-left`,
    /// `stuck-right`, `lost`, `burst`, `stuck-open`, `stuck-closed`, `stalled`.
    pub const fn kind(self) -> &'static str {
        use PlantFault::*;
        match self {
            MainSpoolStuckCentre => "stuck-centre",
            MainSpoolStuckLeft => "stuck-left",
            MainSpoolStuckRight => "stuck-right",
            PumpLost => "lost",
            HoseABurst | HoseBBurst | HosePBurst => "burst",
            ReliefStuckOpen | CheckValveStuckOpen | V1StuckOpen | V2StuckOpen | AuxReliefStuckOpen => {
                "stuck-open"
            }
            FlowControlStuckClosed | CheckValveStuckClosed | V1StuckClosed | V2StuckClosed => "stuck-closed",
            AuxMotorStalled => "stalled",
        }
    }

    /// The fault named by `element` and `kind` (exact spellings of
    /// [`Self::element`] / [`Self::kind`]), or `None`.
    pub fn parse(element: &str, kind: &str) -> Option<PlantFault> {
        Self::ALL
            .iter()
            .copied()
            .find(|f| f.element() == element && f.kind() == kind)
    }

    /// Every (element, kind) pair, in the order of [`Self::ALL`].
    pub fn pairs() -> impl Iterator<Item = (&'static str, &'static str)> {
        Self::ALL.iter().map(|f| (f.element(), f.kind()))
    }

    /// Bit of this fault in a [`FaultSet`].
    const fn bit(self) -> u32 {
        1 << self as u32
    }

    /// Faults that cannot hold together with this one (the same element in
    /// another stuck position): setting this one clears them.
    const fn exclusive_bits(self) -> u32 {
        use PlantFault::*;
        let group = match self {
            MainSpoolStuckCentre | MainSpoolStuckLeft | MainSpoolStuckRight => {
                MainSpoolStuckCentre.bit() | MainSpoolStuckLeft.bit() | MainSpoolStuckRight.bit()
            }
            CheckValveStuckOpen | CheckValveStuckClosed => {
                CheckValveStuckOpen.bit() | CheckValveStuckClosed.bit()
            }
            V1StuckOpen | V1StuckClosed => V1StuckOpen.bit() | V1StuckClosed.bit(),
            V2StuckOpen | V2StuckClosed => V2StuckOpen.bit() | V2StuckClosed.bit(),
            _ => 0,
        };
        group & !self.bit()
    }
}

/// A set of [`PlantFault`]s (a bit set; empty = healthy plant).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FaultSet(u32);

impl FaultSet {
    /// No fault.
    pub const NONE: FaultSet = FaultSet(0);

    /// Whether no fault is set.
    #[inline]
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Whether `f` is set.
    #[inline]
    pub const fn contains(self, f: PlantFault) -> bool {
        self.0 & f.bit() != 0
    }

    /// Add `f`, removing the faults of the same element it excludes (a spool stuck
    /// left is not also stuck right).
    pub fn insert(&mut self, f: PlantFault) {
        self.0 = (self.0 & !f.exclusive_bits()) | f.bit();
    }

    /// Remove `f`.
    pub fn remove(&mut self, f: PlantFault) {
        self.0 &= !f.bit();
    }

    /// The faults set, in the order of [`PlantFault::ALL`].
    pub fn iter(self) -> impl Iterator<Item = PlantFault> {
        PlantFault::ALL.into_iter().filter(move |f| self.contains(*f))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_fault_parses_back_from_its_spelling_and_spellings_are_unique() {
        for (i, f) in PlantFault::ALL.iter().enumerate() {
            assert_eq!(*f as usize, i);
            assert_eq!(PlantFault::parse(f.element(), f.kind()), Some(*f));
            for g in &PlantFault::ALL[i + 1..] {
                assert!((f.element(), f.kind()) != (g.element(), g.kind()));
            }
        }
        assert_eq!(PlantFault::pairs().count(), PLANT_FAULTS);
    }

    #[test]
    fn the_spellings_the_issue_asks_for_parse() {
        let want = [
            ("main_valve", "stuck-centre"),
            ("main_valve", "stuck-left"),
            ("main_valve", "stuck-right"),
            ("hose_a", "burst"),
            ("hose_b", "burst"),
            ("hose_p", "burst"),
            ("pump", "lost"),
            ("relief", "stuck-open"),
            ("flow_control", "stuck-closed"),
            ("check_valve", "stuck-open"),
            ("check_valve", "stuck-closed"),
            ("V1", "stuck-open"),
            ("V1", "stuck-closed"),
            ("V2", "stuck-open"),
            ("V2", "stuck-closed"),
            ("aux_motor", "stalled"),
        ];
        for (e, k) in want {
            assert!(PlantFault::parse(e, k).is_some(), "{e} {k}");
        }
        assert_eq!(PlantFault::parse("v1", "stuck-open"), None);
        assert_eq!(PlantFault::parse("relief", "stuck-closed"), None);
        assert_eq!(PlantFault::parse("main_valve", "stuck_left"), None);
    }

    #[test]
    fn a_stuck_position_replaces_the_other_of_the_same_element() {
        let mut s = FaultSet::NONE;
        s.insert(PlantFault::MainSpoolStuckLeft);
        s.insert(PlantFault::HoseABurst);
        s.insert(PlantFault::MainSpoolStuckRight);
        assert!(!s.contains(PlantFault::MainSpoolStuckLeft));
        assert!(s.contains(PlantFault::MainSpoolStuckRight));
        assert!(s.contains(PlantFault::HoseABurst));
        s.insert(PlantFault::V1StuckOpen);
        s.insert(PlantFault::V2StuckClosed);
        s.insert(PlantFault::V1StuckClosed);
        assert_eq!(
            s.iter().collect::<std::vec::Vec<_>>(),
            [
                PlantFault::MainSpoolStuckRight,
                PlantFault::HoseABurst,
                PlantFault::V1StuckClosed,
                PlantFault::V2StuckClosed
            ]
        );
        s.remove(PlantFault::HoseABurst);
        s.remove(PlantFault::MainSpoolStuckRight);
        s.remove(PlantFault::V1StuckClosed);
        s.remove(PlantFault::V2StuckClosed);
        assert!(s.is_empty());
    }
}
