//! The push-button switches (paper Figs 5–7): a plunger pressed by the driver (or the
//! Fig 7 hand lever) and tongues that switch at staggered points of its travel. The
//! "third step": b1's stop tongue opens at 3 mm, its start tongue closes at 6 mm
//! (circuits/fig5-dc.toml), so between the two both are open and the valve holds.

use sbs_control::{SwitchContacts, Tongue, MAX_TONGUES};

/// Slack on the actuation points, mm.
const AT_EPS_MM: f64 = 1e-9;

/// One tongue of a switch.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ButtonTongue {
    /// Plunger travel at which the tongue switches, mm.
    pub at_mm: f64,
    /// True for a stop tongue (normally closed).
    pub normally_closed: bool,
}

/// A tongue's fault (issue 11 item 1): the contact no longer follows the plunger.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TongueFault {
    /// Healthy.
    #[default]
    None,
    /// The contact never conducts (a burnt or bent tongue, dirt on the contact face).
    StuckOpen,
    /// The contact always conducts (tongues welded by an arc, a jammed tongue).
    StuckClosed,
}

impl TongueFault {
    /// The scenario file's spelling (`ok`, `stuck-open`, `stuck-closed`).
    pub fn name(self) -> &'static str {
        match self {
            TongueFault::None => "ok",
            TongueFault::StuckOpen => "stuck-open",
            TongueFault::StuckClosed => "stuck-closed",
        }
    }

    /// Parse the spelling of [`Self::name`].
    pub fn parse(s: &str) -> Option<TongueFault> {
        Some(match s {
            "ok" => TongueFault::None,
            "stuck-open" => TongueFault::StuckOpen,
            "stuck-closed" => TongueFault::StuckClosed,
            _ => return None,
        })
    }
}

/// A push-button switch and the actuator that presses it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Button {
    /// The actuator's travel range, mm (it is clamped to it).
    pub actuator_min_mm: f64,
    /// Upper end of the actuator's range, mm.
    pub actuator_max_mm: f64,
    /// +1: positive actuator travel presses the plunger; −1: negative travel does (the
    /// Fig 7 lever: + presses b1, − presses b2).
    pub sign: f64,
    /// Full travel of the plunger, mm.
    pub travel_mm: f64,
    tongues: [ButtonTongue; MAX_TONGUES],
    faults: [TongueFault; MAX_TONGUES],
    len: u8,
}

impl Button {
    /// A switch with these tongues; `None` beyond [`MAX_TONGUES`] of them.
    pub fn new(
        actuator_min_mm: f64,
        actuator_max_mm: f64,
        sign: f64,
        travel_mm: f64,
        tongues: &[ButtonTongue],
    ) -> Option<Self> {
        if tongues.len() > MAX_TONGUES {
            return None;
        }
        let mut b = Self {
            actuator_min_mm,
            actuator_max_mm,
            sign,
            travel_mm,
            ..Self::default()
        };
        b.tongues[..tongues.len()].copy_from_slice(tongues);
        b.len = tongues.len() as u8;
        Some(b)
    }

    /// The tongues.
    pub fn tongues(&self) -> &[ButtonTongue] {
        &self.tongues[..usize::from(self.len)]
    }

    /// Set tongue `k`'s fault (0-based, in the netlist's contact order); false (and
    /// nothing changed) beyond the switch's tongues.
    pub fn set_tongue_fault(&mut self, k: usize, f: TongueFault) -> bool {
        if k >= usize::from(self.len) {
            return false;
        }
        self.faults[k] = f;
        true
    }

    /// The contact states with the actuator at `actuator_mm` (clamped to its range; a
    /// non-finite travel counts as 0): a tongue is actuated once the plunger is pressed
    /// to its point.
    pub fn contacts(&self, actuator_mm: f64) -> SwitchContacts {
        let t = if actuator_mm.is_finite() {
            actuator_mm.clamp(self.actuator_min_mm, self.actuator_max_mm)
        } else {
            0.0
        };
        let pressed_mm = (self.sign * t).clamp(0.0, self.travel_mm);
        let mut out = [Tongue::default(); MAX_TONGUES];
        for ((o, k), f) in out.iter_mut().zip(self.tongues()).zip(self.faults) {
            let actuated = pressed_mm >= k.at_mm - AT_EPS_MM;
            *o = Tongue {
                normally_closed: k.normally_closed,
                closed: match f {
                    TongueFault::None => actuated != k.normally_closed,
                    TongueFault::StuckOpen => false,
                    TongueFault::StuckClosed => true,
                },
            };
        }
        SwitchContacts::new(&out[..usize::from(self.len)])
    }
}

/// How the driver's lever reaches the two switches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LeverLinkage {
    /// Two push buttons: + travel presses b1, − travel presses b2 (Figs 5, 6).
    #[default]
    TwoPlungers,
    /// One hand lever driving both from one actuator (Fig 7).
    OneActuator,
}

/// The main switch box: b1 (left) and b2 (right).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SwitchBox {
    /// Left switch.
    pub b1: Button,
    /// Right switch.
    pub b2: Button,
    /// How the lever reaches them.
    pub linkage: LeverLinkage,
}

impl SwitchBox {
    /// b1's and b2's contacts with the lever at `lever_mm` (+ = left).
    pub fn contacts(&self, lever_mm: f64) -> (SwitchContacts, SwitchContacts) {
        match self.linkage {
            LeverLinkage::OneActuator => (self.b1.contacts(lever_mm), self.b2.contacts(lever_mm)),
            LeverLinkage::TwoPlungers => (
                self.b1.contacts(lever_mm.max(0.0)),
                self.b2.contacts((-lever_mm).max(0.0)),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fig 5 b1: stop 1-2 opens at 3 mm, start 3-4 closes at 6 mm, 10 mm travel.
    fn fig5_b1(sign: f64, min_mm: f64) -> Button {
        let tongues = [
            ButtonTongue {
                at_mm: 3.0,
                normally_closed: true,
            },
            ButtonTongue {
                at_mm: 6.0,
                normally_closed: false,
            },
        ];
        Button::new(min_mm, 10.0, sign, 10.0, &tongues).unwrap()
    }

    fn states(c: SwitchContacts) -> (bool, bool) {
        (c.tongues()[0].closed, c.tongues()[1].closed)
    }

    #[test]
    fn a_stuck_tongue_ignores_the_plunger_and_the_other_tongue_does_not() {
        let mut b = fig5_b1(1.0, 0.0);
        assert!(b.set_tongue_fault(1, TongueFault::StuckClosed));
        assert!(
            !b.set_tongue_fault(2, TongueFault::StuckOpen),
            "b1 has two tongues"
        );
        // the start tongue conducts at rest; the stop tongue still opens at 3 mm
        assert_eq!(states(b.contacts(0.0)), (true, true));
        assert_eq!(states(b.contacts(4.0)), (false, true));
        let mut b = fig5_b1(1.0, 0.0);
        b.set_tongue_fault(0, TongueFault::StuckOpen);
        assert_eq!(states(b.contacts(0.0)), (false, false));
        assert_eq!(states(b.contacts(10.0)), (false, true));
        b.set_tongue_fault(0, TongueFault::None);
        assert_eq!(states(b.contacts(0.0)), (true, false));
        assert_eq!(TongueFault::parse("stuck-closed"), Some(TongueFault::StuckClosed));
    }

    #[test]
    fn tongues_switch_at_their_staggered_points() {
        let b = fig5_b1(1.0, 0.0);
        for (mm, want) in [
            (0.0, (true, false)),
            (2.99, (true, false)),
            (3.0, (false, false)), // stop open, start not yet: the third step
            (4.5, (false, false)),
            (5.99, (false, false)),
            (6.0, (false, true)),
            (10.0, (false, true)),
            (25.0, (false, true)), // clamped to the travel
            (-4.0, (true, false)), // clamped to the actuator's range
            (f64::NAN, (true, false)),
        ] {
            assert_eq!(states(b.contacts(mm)), want, "{mm} mm");
        }
        assert!(Button::new(0.0, 1.0, 1.0, 1.0, &[ButtonTongue::default(); 5]).is_none());
    }

    #[test]
    fn the_lever_presses_one_switch_per_side() {
        let two = SwitchBox {
            b1: fig5_b1(1.0, 0.0),
            b2: fig5_b1(1.0, 0.0),
            linkage: LeverLinkage::TwoPlungers,
        };
        let one = SwitchBox {
            b1: fig5_b1(1.0, -10.0),
            b2: fig5_b1(-1.0, -10.0),
            linkage: LeverLinkage::OneActuator,
        };
        for sb in [two, one] {
            let (b1, b2) = sb.contacts(7.0);
            assert!(b1.start_closed() && !b2.start_closed() && b2.stop_closed());
            let (b1, b2) = sb.contacts(-4.5);
            assert!(b1.stop_closed() && !b2.stop_closed() && !b2.start_closed());
        }
    }
}
