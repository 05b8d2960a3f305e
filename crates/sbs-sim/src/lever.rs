//! The driver's lever over time: scenario commands turned into a travel at any instant.
//!
//! Each command starts a straight-line move from wherever the lever is to the target,
//! taking `lever_move_time_s`; a command arriving mid-move starts from the present
//! travel. A move is never instant, so the staggered contacts of the paper's "third
//! step" (stop opens before start closes) are always passed in order.

use crate::scenario::{LeverEvent, LeverPosition, LeverTarget, Scenario};

/// Where the named positions sit, from the control circuit's contact points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeverGeometry {
    /// Full travel to either side, mm.
    pub full_mm: f64,
    /// Hold point (between the stop and the start point), mm from neutral.
    pub hold_mm: f64,
}

impl LeverGeometry {
    /// Travel for a named position, mm, + = left.
    pub fn travel_mm(&self, p: LeverPosition) -> f64 {
        match p {
            LeverPosition::Left => self.full_mm,
            LeverPosition::LeftHold => self.hold_mm,
            LeverPosition::Neutral => 0.0,
            LeverPosition::RightHold => -self.hold_mm,
            LeverPosition::Right => -self.full_mm,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Move {
    t_s: f64,
    target_mm: f64,
}

/// The lever's travel over time.
#[derive(Debug, Clone, PartialEq)]
pub struct LeverTimeline {
    moves: Vec<Move>,
    /// The travel at each move's start, mm (where the moves before it left the
    /// lever), so that [`LeverTimeline::at`] finds its move by bisection instead of
    /// replaying every move before it.
    starts_mm: Vec<f64>,
    move_time_s: f64,
    geometry: LeverGeometry,
}

impl LeverTimeline {
    /// Resolve the scenario's lever commands on `geometry`. Explicit travels beyond the
    /// full travel are clamped to it (the lever hits its stop).
    pub fn new(scenario: &Scenario, geometry: LeverGeometry) -> Self {
        let moves: Vec<Move> = scenario
            .lever
            .iter()
            .map(|e| Self::resolve(e, geometry))
            .collect();
        let mut timeline = Self {
            moves: Vec::new(),
            starts_mm: Vec::new(),
            move_time_s: scenario.lever_move_time_s,
            geometry,
        };
        for m in moves {
            timeline.append(m);
        }
        timeline
    }

    /// Append a move (not earlier than the last), with the travel it starts from:
    /// where the last move has taken the lever by the new move's time.
    fn append(&mut self, m: Move) {
        let start_mm = match (self.moves.last(), self.starts_mm.last()) {
            (Some(last), Some(&from)) => self.travel(last, from, m.t_s).0,
            _ => 0.0,
        };
        self.moves.push(m);
        self.starts_mm.push(start_mm);
    }

    /// Travel and rate of move `m` begun at travel `from` (mm), evaluated at `until`
    /// (its own time or later), and whether it is still under way there.
    fn travel(&self, m: &Move, from: f64, until: f64) -> (f64, bool) {
        let frac = ((until - m.t_s) / self.move_time_s).clamp(0.0, 1.0);
        (from + (m.target_mm - from) * frac, frac < 1.0)
    }

    fn resolve(e: &LeverEvent, geometry: LeverGeometry) -> Move {
        Move {
            t_s: e.t_s,
            target_mm: match e.target {
                LeverTarget::Position(p) => geometry.travel_mm(p),
                LeverTarget::TravelMm(x) => x.clamp(-geometry.full_mm, geometry.full_mm),
            },
        }
    }

    /// Append a command (a live session's); it must not be earlier than the last one.
    pub fn push(&mut self, e: &LeverEvent) {
        let m = Self::resolve(e, self.geometry);
        self.append(m);
    }

    /// Where the named positions sit.
    pub fn geometry(&self) -> LeverGeometry {
        self.geometry
    }

    /// The time of the first command after `t_s` (infinite if none): a lever at rest
    /// at `t_s` stays where it is at every instant before it.
    pub fn next_command_after_s(&self, t_s: f64) -> f64 {
        self.moves
            .iter()
            .map(|m| m.t_s)
            .filter(|&t| t > t_s)
            .fold(f64::INFINITY, f64::min)
    }

    /// Travel at `t_s` and its rate (mm, mm/s).
    pub fn at(&self, t_s: f64) -> (f64, f64) {
        // the last command at or before t_s: it moves the lever from where the ones
        // before it left it
        let i = self.moves.partition_point(|m| m.t_s <= t_s);
        let Some(i) = i.checked_sub(1) else {
            return (0.0, 0.0);
        };
        let m = &self.moves[i];
        let from = self.starts_mm[i];
        let (pos, moving) = self.travel(m, from, t_s);
        let rate = if moving {
            (m.target_mm - from) / self.move_time_s
        } else {
            0.0
        };
        (pos, rate)
    }

    /// [`LeverTimeline::at`] the way it was first written: every move replayed from
    /// the first (the reference the bisection is tested against).
    #[cfg(test)]
    fn at_by_replay(&self, t_s: f64) -> (f64, f64) {
        let mut pos = 0.0;
        let mut rate = 0.0;
        for (i, m) in self.moves.iter().enumerate() {
            if m.t_s > t_s {
                break;
            }
            let next_start = self.moves.get(i + 1).map_or(f64::INFINITY, |n| n.t_s);
            let until = t_s.min(next_start);
            let from = pos;
            let frac = ((until - m.t_s) / self.move_time_s).clamp(0.0, 1.0);
            pos = from + (m.target_mm - from) * frac;
            rate = if frac < 1.0 && until == t_s {
                (m.target_mm - from) / self.move_time_s
            } else {
                0.0
            };
        }
        (pos, rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timeline(lever: &str, move_time: f64) -> LeverTimeline {
        let text = format!(
            "name = \"t\"\nduration_s = 4.0\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\nlever_move_time_s = {move_time}\n{lever}"
        );
        let s = Scenario::parse(&text, "t").unwrap();
        LeverTimeline::new(
            &s,
            LeverGeometry {
                full_mm: 10.0,
                hold_mm: 4.5,
            },
        )
    }

    #[test]
    fn bisection_gives_the_travel_of_replaying_every_move() {
        // commands that interrupt each other mid-move, two at the same instant, and a
        // hold: the bisection over the moves' start travels must give the replay's
        // travel and rate bit for bit at every instant
        let l = timeline(
            "[[lever]]\nt_s = 0.5\nposition = \"left\"\n[[lever]]\nt_s = 0.53\nposition = \"right\"\n\
             [[lever]]\nt_s = 0.6\nposition = \"left-hold\"\n[[lever]]\nt_s = 0.6\nposition = \"neutral\"\n\
             [[lever]]\nt_s = 1.0\ntravel_mm = 3.0\n[[lever]]\nt_s = 2.0\nposition = \"right-hold\"\n",
            0.1,
        );
        let mut moving = 0;
        for k in 0..30_000 {
            let t = k as f64 * 1e-4;
            assert_eq!(
                l.at(t).0.to_bits(),
                l.at_by_replay(t).0.to_bits(),
                "travel at {t} s"
            );
            assert_eq!(
                l.at(t).1.to_bits(),
                l.at_by_replay(t).1.to_bits(),
                "rate at {t} s"
            );
            moving += usize::from(l.at(t).1 != 0.0);
        }
        assert!(moving > 2000, "{moving}");
    }

    #[test]
    fn a_lever_at_rest_stays_there_until_the_next_command() {
        let l = timeline(
            "[[lever]]\nt_s = 1.0\nposition = \"left\"\n[[lever]]\nt_s = 2.0\nposition = \"right-hold\"\n[[lever]]\nt_s = 2.05\nposition = \"neutral\"\n",
            0.1,
        );
        let mut at_rest = 0;
        for k in 0..4000 {
            let t = k as f64 * 1e-3;
            let (x, rate) = l.at(t);
            let next = l.next_command_after_s(t);
            assert!(next > t);
            if rate != 0.0 {
                continue;
            }
            at_rest += 1;
            for j in k..4000 {
                let u = j as f64 * 1e-3;
                if u >= next {
                    break;
                }
                assert_eq!(
                    l.at(u),
                    (x, 0.0),
                    "from {t} s, at {u} s (next command at {next} s)"
                );
            }
        }
        assert!(at_rest > 3000, "{at_rest}");
        assert_eq!(l.next_command_after_s(1.0), 2.0);
        assert_eq!(l.next_command_after_s(2.05), f64::INFINITY);
    }

    #[test]
    fn moves_take_the_move_time_and_hold_after() {
        let l = timeline(
            "[[lever]]\nt_s = 1.0\nposition = \"left\"\n[[lever]]\nt_s = 2.0\nposition = \"right-hold\"\n",
            0.1,
        );
        assert_eq!(l.at(0.5), (0.0, 0.0));
        let (x, v) = l.at(1.05);
        assert!((x - 5.0).abs() < 1e-9 && (v - 100.0).abs() < 1e-9);
        assert_eq!(l.at(1.5), (10.0, 0.0));
        let (x, _) = l.at(2.05);
        assert!((x - (10.0 + (-4.5 - 10.0) * 0.5)).abs() < 1e-9);
        assert_eq!(l.at(3.0).0, -4.5);
    }

    #[test]
    fn a_command_mid_move_starts_from_the_present_travel() {
        let l = timeline(
            "[[lever]]\nt_s = 1.0\nposition = \"left\"\n[[lever]]\nt_s = 1.05\nposition = \"neutral\"\n",
            0.1,
        );
        // at 1.05 the lever is at 5 mm and turns back
        let (x, v) = l.at(1.1);
        assert!((x - 2.5).abs() < 1e-9, "{x}");
        assert!((v + 50.0).abs() < 1e-9, "{v}");
        assert_eq!(l.at(1.2).0, 0.0);
    }

    #[test]
    fn explicit_travel_is_clamped_to_the_stop() {
        let l = timeline("[[lever]]\nt_s = 0.0\ntravel_mm = 25.0\n", 0.05);
        assert_eq!(l.at(1.0).0, 10.0);
    }
}
