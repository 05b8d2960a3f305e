//! The four safety properties of issue 11 item 4, checked on a trace row by row.
//!
//! One implementation serves both the search (row by row as it steps the system) and
//! the confirmation of a counterexample (the rows of `sbs simulate`'s run of the
//! scenario file), so a counterexample is confirmed by the same rule that found it,
//! on an independent run of the file.

use sbs_sim::scenario::{AuxPress, LeverPosition};
use sbs_sim::trace::TraceRow;

/// A property of the steering system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Property {
    /// S-A and S-B (or the auxiliary valve's two coils) never both energised (coil
    /// current at or above the armature's pick-up current) for longer than
    /// [`Thresholds::overlap_limit_s`].
    CoilsExclusive,
    /// After the main lever has steered and is back at neutral, with the auxiliary
    /// switches released and the supply on, for [`Thresholds::settle_s`], the wheels
    /// are within ±[`Thresholds::centre_window_deg`] of straight ahead.
    CentresAtNeutral,
    /// With the lever held at full `left` (or `right`) and no auxiliary switch
    /// pressed, from [`Thresholds::against_grace_s`] after the last change of the
    /// commands on, the wheels never move the other way by more than
    /// [`Thresholds::against_tolerance_deg`].
    FollowsLever,
    /// The rod never runs past the far edge of the limit sensors' windows (P1 left,
    /// P2 right).
    WithinLimits,
}

impl Property {
    /// Every property, in index order.
    pub const ALL: [Property; 4] = [
        Property::CoilsExclusive,
        Property::CentresAtNeutral,
        Property::FollowsLever,
        Property::WithinLimits,
    ];

    /// The name used in `hazards.json` and on stdout.
    pub fn name(self) -> &'static str {
        match self {
            Property::CoilsExclusive => "coils-exclusive",
            Property::CentresAtNeutral => "centres-at-neutral",
            Property::FollowsLever => "follows-lever",
            Property::WithinLimits => "within-limits",
        }
    }

    /// One line: what the property says.
    pub fn meaning(self) -> &'static str {
        match self {
            Property::CoilsExclusive => {
                "never S-A and S-B (or aux S-A and aux S-B) energised together longer than 20 ms"
            }
            Property::CentresAtNeutral => {
                "lever neutral after a lever turn, aux released, supply on: within ±2° of centre after 1.4 s"
            }
            Property::FollowsLever => "the wheels never move against the held lever (0.5° after 150 ms)",
            Property::WithinLimits => "the rod never runs past the far edge of P1's or P2's window",
        }
    }

    /// The bit of this property in a violation set.
    pub fn bit(self) -> u64 {
        1 << (self as u32)
    }
}

/// The properties' numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// Current at which a valve coil counts as energised, A: the vehicle's armature
    /// pick-up current (`hydraulics.coil_pickup_current_a`, 0.875 A on mf135): at
    /// it the armature pulls in, so two coils above it both push their spool.
    pub pickup_current_a: f64,
    /// Longest overlap of two energised coils of one valve, s. Default 20 ms (issue
    /// 11 item 4): a reversal hands over from one coil to the other through the
    /// coils' L/R decay (12 ms from 1.33 A to the release current, docs/plant.md), so
    /// a short overlap is normal; both energised past it is a latch-up.
    pub overlap_limit_s: f64,
    /// Settling time of the return to straight, s. Default 1.4 s: the longest return
    /// (from the 62.7° limit at ≈ 60°/s, docs/simulation.md) takes about 1.1 s after
    /// the lever's 50 ms move, and the ECU's return budget is at most 1.4 s
    /// (docs/ecu.md, E81); it fits inside the search's longest dwell (1.5 s).
    pub settle_s: f64,
    /// Half width of the centre window, deg. Default 2°: the issue's own rule for a
    /// hazardous outcome ("wheels stuck > 2° off centre with the lever neutral",
    /// issue 11 item 2); the relays centre within 0.75°, the ECU within 0.4°.
    pub centre_window_deg: f64,
    /// Time after a lever command before its direction is enforced, s. Default
    /// 0.15 s (assumed): the lever's 50 ms move, a contactor's 10–25 ms pick-up and
    /// the valve's 26 ms to 90 % (DESIGN.md §4) with margin; a reversal from a return
    /// at 60°/s runs on for about 70 ms before the wheels turn round.
    pub against_grace_s: f64,
    /// Motion against the lever that counts, deg. Default 0.5° (assumed): above the
    /// rebound of a closed-centre stop, well below any deliberate motion.
    pub against_tolerance_deg: f64,
    /// Far edge of P1's window (left limit), rod travel from centre, mm.
    pub limit_left_mm: f64,
    /// Far edge of P2's window (right limit), mm (negative).
    pub limit_right_mm: f64,
}

impl Thresholds {
    /// The thresholds on a vehicle's plant: its pick-up current and its sensor
    /// placement (the far edges of P1's and P2's windows, position ± (ring + beam)/2).
    pub fn of(plant: &sbs_hydraulics::params::PlantParams) -> Thresholds {
        let s = &plant.sensors;
        let half_mm = 0.5e3 * (s.ring_width_m + s.beam_width_m);
        Thresholds {
            pickup_current_a: plant.hydraulics.main_valve.solenoid.pickup_current_a,
            overlap_limit_s: 0.020,
            settle_s: 1.4,
            centre_window_deg: 2.0,
            against_grace_s: 0.15,
            against_tolerance_deg: 0.5,
            limit_left_mm: s.p1_position_m * 1e3 + half_mm,
            limit_right_mm: s.p2_position_m * 1e3 - half_mm,
        }
    }
}

/// What the driver and the environment command, as the search or a scenario sets it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Commands {
    /// The lever's named position.
    pub lever: LeverPosition,
    /// The auxiliary switch held.
    pub aux: AuxPress,
    /// Main supply on.
    pub supply_on: bool,
}

impl Default for Commands {
    fn default() -> Self {
        Commands {
            lever: LeverPosition::Neutral,
            aux: AuxPress::None,
            supply_on: true,
        }
    }
}

/// A violation: which property, when, and what was seen.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The property.
    pub property: Property,
    /// When it was first violated, s.
    pub t_s: f64,
    /// What was seen.
    pub detail: String,
}

/// The properties' running state over a trace.
#[derive(Debug, Clone, PartialEq)]
pub struct Monitor {
    th: Thresholds,
    cmd: Commands,
    /// When the commands last changed, s: the lever's direction is enforced from
    /// [`Thresholds::against_grace_s`] after it (a released auxiliary switch's valve
    /// and motor run on, a supply's return restarts the contactors).
    changed_at_s: f64,
    /// The main lever has turned (full left or right) since the last auxiliary press
    /// (true at the start: the wheels are centred and nothing has moved them).
    lever_steered: bool,
    /// Since when the centring premise (neutral, aux released, supply on, steered)
    /// has held, s.
    premise_since_s: Option<f64>,
    /// Since when both main coils, and both aux coils, are energised, s.
    both_main_since_s: Option<f64>,
    both_aux_since_s: Option<f64>,
    /// The furthest the wheels went in the lever's direction since its grace ended,
    /// deg (signed as the lever: + = left).
    furthest_deg: Option<f64>,
    /// Properties already violated (bit set): each is reported once.
    violated: u64,
}

impl Monitor {
    /// A monitor at t = 0, lever neutral, aux released, supply on.
    pub fn new(th: Thresholds) -> Monitor {
        Monitor {
            th,
            cmd: Commands::default(),
            changed_at_s: 0.0,
            lever_steered: true,
            premise_since_s: Some(0.0),
            both_main_since_s: None,
            both_aux_since_s: None,
            furthest_deg: None,
            violated: 0,
        }
    }

    /// The thresholds.
    pub fn thresholds(&self) -> &Thresholds {
        &self.th
    }

    /// The commands in force.
    pub fn commands(&self) -> Commands {
        self.cmd
    }

    /// The properties violated so far (bit set, [`Property::bit`]).
    pub fn violated(&self) -> u64 {
        self.violated
    }

    /// New commands from `t_s` on (the rows after `t_s` are observed under them).
    pub fn command(&mut self, t_s: f64, cmd: Commands) {
        if cmd != self.cmd {
            self.changed_at_s = t_s;
            self.furthest_deg = None;
        }
        if cmd.aux != AuxPress::None {
            self.lever_steered = false;
            self.furthest_deg = None;
        }
        if matches!(cmd.lever, LeverPosition::Left | LeverPosition::Right) {
            self.lever_steered = true;
        }
        let premise = cmd.lever == LeverPosition::Neutral
            && cmd.aux == AuxPress::None
            && cmd.supply_on
            && self.lever_steered;
        let was =
            self.cmd.lever == LeverPosition::Neutral && self.cmd.aux == AuxPress::None && self.cmd.supply_on;
        self.premise_since_s = match (premise, self.premise_since_s) {
            (false, _) => None,
            (true, Some(since)) if was => Some(since),
            (true, _) => Some(t_s),
        };
        self.cmd = cmd;
    }

    /// A bucket of the monitor's own timing state, for the search's cells: how long
    /// the centring premise has held (in 0.1 s, capped at the settling time), whether
    /// the lever's direction is being enforced, and the bits already violated.
    pub fn cell(&self, t_s: f64) -> (u8, bool, bool, u64) {
        let premise = self.premise_since_s.map_or(u8::MAX, |s| {
            ((t_s - s).min(self.th.settle_s) * 10.0).floor() as u8
        });
        (
            premise,
            self.lever_steered,
            self.furthest_deg.is_some(),
            self.violated,
        )
    }

    /// Observe one trace row; returns the properties first violated at it.
    pub fn observe(&mut self, row: &TraceRow) -> Vec<Violation> {
        let th = self.th;
        let t = row.t_s;
        let mut out = Vec::new();
        let on = |i: f64| i >= th.pickup_current_a;
        for (aux, both, since) in [
            (false, on(row.sa_a) && on(row.sb_a), &mut self.both_main_since_s),
            (
                true,
                on(row.aux_sa_a) && on(row.aux_sb_a),
                &mut self.both_aux_since_s,
            ),
        ] {
            *since = if both { Some(since.unwrap_or(t)) } else { None };
            if let Some(s) = *since {
                if t - s > th.overlap_limit_s + 1e-9 {
                    let which = if aux { "aux S-A and aux S-B" } else { "S-A and S-B" };
                    out.push(Violation {
                        property: Property::CoilsExclusive,
                        t_s: t,
                        detail: format!(
                            "{which} both at or above {:.3} A for {:.0} ms from {:.3} s",
                            th.pickup_current_a,
                            (t - s) * 1e3,
                            s
                        ),
                    });
                }
            }
        }
        if let Some(s) = self.premise_since_s {
            if t - s >= th.settle_s && row.wheel_angle_deg.abs() > th.centre_window_deg {
                out.push(Violation {
                    property: Property::CentresAtNeutral,
                    t_s: t,
                    detail: format!(
                        "wheels at {:.2}° {:.2} s after the lever came to neutral (window ±{}°)",
                        row.wheel_angle_deg,
                        t - s,
                        th.centre_window_deg
                    ),
                });
            }
        }
        let sign = match self.cmd.lever {
            LeverPosition::Left => 1.0,
            LeverPosition::Right => -1.0,
            _ => 0.0,
        };
        if sign != 0.0 && self.cmd.aux == AuxPress::None && t - self.changed_at_s >= th.against_grace_s - 1e-9
        {
            let along = sign * row.wheel_angle_deg;
            let furthest = self.furthest_deg.map_or(along, |f| f.max(along));
            self.furthest_deg = Some(furthest);
            if furthest - along > th.against_tolerance_deg {
                out.push(Violation {
                    property: Property::FollowsLever,
                    t_s: t,
                    detail: format!(
                        "lever {}: the wheels moved {:.2}° the other way (to {:.2}°)",
                        if sign > 0.0 { "left" } else { "right" },
                        furthest - along,
                        row.wheel_angle_deg
                    ),
                });
            }
        }
        let x = row.cylinder_position_mm;
        if x > th.limit_left_mm || x < th.limit_right_mm {
            out.push(Violation {
                property: Property::WithinLimits,
                t_s: t,
                detail: format!(
                    "rod at {x:.2} mm, past the limit window's edge ({:.2} mm / {:.2} mm)",
                    th.limit_left_mm, th.limit_right_mm
                ),
            });
        }
        out.retain(|v| self.violated & v.property.bit() == 0);
        out.dedup_by_key(|v| v.property);
        for v in &out {
            self.violated |= v.property.bit();
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The commands with only the lever set.
    fn lever(position: LeverPosition) -> Commands {
        Commands {
            lever: position,
            ..Commands::default()
        }
    }

    fn th() -> Thresholds {
        Thresholds {
            pickup_current_a: 0.875,
            overlap_limit_s: 0.020,
            settle_s: 1.4,
            centre_window_deg: 2.0,
            against_grace_s: 0.15,
            against_tolerance_deg: 0.5,
            limit_left_mm: 139.2,
            limit_right_mm: -139.2,
        }
    }

    fn row(t_s: f64) -> TraceRow {
        TraceRow {
            t_s,
            ..TraceRow::default()
        }
    }

    /// Run rows at 1 ms from `from_ms` to `to_ms` (exclusive) made by `f`.
    fn feed(m: &mut Monitor, from_ms: u32, to_ms: u32, f: impl Fn(f64) -> TraceRow) -> Vec<Violation> {
        (from_ms..to_ms)
            .flat_map(|k| m.observe(&f(k as f64 / 1000.0)))
            .collect()
    }

    #[test]
    fn an_overlap_of_twenty_ms_passes_and_twenty_one_is_a_latch() {
        let both = |t: f64| TraceRow {
            sa_a: 1.33,
            sb_a: 0.9,
            ..row(t)
        };
        let mut m = Monitor::new(th());
        // 21 rows 1 ms apart = 20 ms of overlap
        assert!(feed(&mut m, 100, 121, both).is_empty());
        assert!(feed(&mut m, 121, 200, row).is_empty());
        let v = feed(&mut m, 200, 222, both);
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].property, Property::CoilsExclusive);
        assert!((v[0].t_s - 0.221).abs() < 1e-12, "{:?}", v[0]);
        // just under the pick-up current does not count; the aux pair is checked too
        let mut m = Monitor::new(th());
        assert!(feed(&mut m, 0, 100, |t| TraceRow {
            sa_a: 1.3,
            sb_a: 0.874,
            ..row(t)
        })
        .is_empty());
        let v = feed(&mut m, 100, 200, |t| TraceRow {
            aux_sa_a: 1.3,
            aux_sb_a: 1.3,
            ..row(t)
        });
        assert!(v[0].detail.starts_with("aux S-A"), "{v:?}");
    }

    #[test]
    fn the_wheels_must_be_centred_at_the_settling_time_only_after_a_lever_turn() {
        let off = |t: f64| TraceRow {
            wheel_angle_deg: 2.5,
            ..row(t)
        };
        // after a lever turn and neutral at 1 s: off centre is fine until 2.4 s
        let mut m = Monitor::new(th());
        m.command(0.5, lever(LeverPosition::Left));
        m.command(1.0, Commands::default());
        assert!(feed(&mut m, 1000, 2400, off).is_empty());
        let v = feed(&mut m, 2400, 2500, off);
        assert_eq!((v.len(), v[0].property), (1, Property::CentresAtNeutral));
        assert!((v[0].t_s - 2.4).abs() < 1e-12);
        // the supply's return restarts the clock
        let mut m = Monitor::new(th());
        m.command(0.5, lever(LeverPosition::Left));
        m.command(
            1.0,
            Commands {
                supply_on: false,
                ..Commands::default()
            },
        );
        m.command(1.5, Commands::default());
        assert!(feed(&mut m, 1000, 2900, off).is_empty());
        assert_eq!(feed(&mut m, 2900, 2901, off).len(), 1);
        // an aux press leaves the wheels where the driver put them (Fig 8 has no
        // return): not checked until the lever turns again
        let mut m = Monitor::new(th());
        m.command(
            0.5,
            Commands {
                aux: AuxPress::Left,
                ..Commands::default()
            },
        );
        m.command(1.0, Commands::default());
        m.command(1.2, lever(LeverPosition::LeftHold));
        m.command(1.3, Commands::default());
        assert!(feed(&mut m, 1000, 5000, off).is_empty());
        m.command(5.0, lever(LeverPosition::Right));
        m.command(5.5, Commands::default());
        assert_eq!(feed(&mut m, 5000, 7000, off).len(), 1);
    }

    #[test]
    fn motion_against_the_held_lever_counts_after_the_grace_time() {
        // lever left at 1 s; the wheels run right (−60°/s) until 1.2 s, then stop
        let angle = |t: f64| if t < 1.2 { -60.0 * (t - 1.0) } else { -12.0 };
        let mut m = Monitor::new(th());
        m.command(1.0, lever(LeverPosition::Left));
        let v = feed(&mut m, 1000, 1300, |t| TraceRow {
            wheel_angle_deg: angle(t),
            ..row(t)
        });
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].property, Property::FollowsLever);
        // from 1.15 s (−9°) the wheels must not pass −9.5°: −60°/s reaches it at 1.158 s
        assert!((v[0].t_s - 1.159).abs() < 1e-9, "{:?}", v[0]);
        // the same motion within the grace time, or with the lever right, is no violation
        let mut m = Monitor::new(th());
        m.command(1.0, lever(LeverPosition::Left));
        assert!(feed(&mut m, 1000, 1150, |t| TraceRow {
            wheel_angle_deg: angle(t),
            ..row(t)
        })
        .is_empty());
        let mut m = Monitor::new(th());
        m.command(1.0, lever(LeverPosition::Right));
        assert!(feed(&mut m, 1000, 1300, |t| TraceRow {
            wheel_angle_deg: angle(t),
            ..row(t)
        })
        .is_empty());
        // the grace runs from the last change of any command: the aux released at 1 s
        let mut m = Monitor::new(th());
        m.command(
            0.5,
            Commands {
                lever: LeverPosition::Left,
                aux: AuxPress::Right,
                ..Commands::default()
            },
        );
        m.command(1.0, lever(LeverPosition::Left));
        assert!(feed(&mut m, 1000, 1150, |t| TraceRow {
            wheel_angle_deg: angle(t),
            ..row(t)
        })
        .is_empty());
        assert_eq!(
            feed(&mut m, 1150, 1300, |t| TraceRow {
                wheel_angle_deg: angle(t),
                ..row(t)
            })
            .len(),
            1
        );
        // an auxiliary switch overrides the lever (it shuts the main lines, Fig 8)
        let mut m = Monitor::new(th());
        m.command(
            1.0,
            Commands {
                lever: LeverPosition::Left,
                aux: AuxPress::Right,
                ..Commands::default()
            },
        );
        assert!(feed(&mut m, 1000, 1300, |t| TraceRow {
            wheel_angle_deg: angle(t),
            ..row(t)
        })
        .is_empty());
    }

    #[test]
    fn the_rod_past_a_limit_window_edge_is_a_violation_reported_once() {
        let mut m = Monitor::new(th());
        let at = |mm: f64| {
            move |t: f64| TraceRow {
                cylinder_position_mm: mm,
                ..row(t)
            }
        };
        assert!(feed(&mut m, 0, 10, at(139.2)).is_empty());
        assert!(feed(&mut m, 10, 20, at(-139.2)).is_empty());
        let v = feed(&mut m, 20, 30, at(-139.21));
        assert_eq!((v.len(), v[0].property), (1, Property::WithinLimits));
        assert!(feed(&mut m, 30, 40, at(139.3)).is_empty(), "reported once");
        assert_eq!(m.violated(), Property::WithinLimits.bit());
    }

    #[test]
    fn thresholds_come_from_the_vehicle_sensor_placement() {
        // the default plant (mf135's numbers): P1 at r_K·sin 60° + 2.5 mm with r_K =
        // 155 mm, ring 4 mm + beam 1 mm: the far edge 2.5 mm further, at 139.23 mm,
        // the figure the golden summaries quote as p1_window_far_edge_mm (139.2)
        let p = sbs_hydraulics::params::PlantParams::default();
        let t = Thresholds::of(&p);
        let edge_mm = 155.0 * 60f64.to_radians().sin() + 2.5 + 2.5;
        assert!((t.limit_left_mm - edge_mm).abs() < 1e-6, "{}", t.limit_left_mm);
        assert!((t.limit_right_mm + edge_mm).abs() < 1e-6);
        assert_eq!(t.pickup_current_a, 0.875);
    }
}
