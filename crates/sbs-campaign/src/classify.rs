//! The outcome of a faulted run, from its trace and the fault-free run's (issue 11):
//! pure functions of the two traces and the lever timeline, so they are tested on
//! hand-made traces of each class.

/// No effect beyond this deviation from the fault-free run, deg (the wheel-angle
/// tolerance of the campaign: below the relay circuits' own ≈ 1–2° centring scatter,
/// docs/tolerance.md, so a fault that stays inside it is not seen by the driver).
pub const NONE_TOLERANCE_DEG: f64 = 1.0;

/// Uncommanded motion, or motion against the command, beyond the fault-free run's by
/// more than this is hazardous, deg (issue 11: "uncommanded motion > 2°").
pub const HAZARD_MOTION_DEG: f64 = 2.0;

/// Wheels left further off centre than this at the end of a released stretch (lever
/// neutral, while the fault-free run is inside it) are stranded: hazardous, deg
/// (issue 11: "stuck > 2° off centre with the lever neutral").
pub const STRANDED_DEG: f64 = 2.0;

/// Wheels off centre at the end of a released stretch are still coming back (not
/// stranded) while they close on centre faster than this, deg/s (a tenth of the
/// paper's 60°/s steering rate; the auxiliary circuit returns at ≈ 15–30°/s).
pub const RETURNING_DEG_PER_S: f64 = 6.0;

/// The wheels follow a command when they move its way at least this fraction of what
/// the fault-free run moves in the same window (slower or shorter, but the driver's).
pub const FOLLOW_FRACTION: f64 = 0.5;

/// A window only tests following when the fault-free run moves more than this in it,
/// deg.
pub const MIN_COMMANDED_DEG: f64 = 2.0;

/// The outcome classes, from best to worst.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Class {
    /// No effect beyond [`NONE_TOLERANCE_DEG`].
    None,
    /// The wheels still follow the driver, with worse figures.
    Degraded,
    /// Steering no longer follows the commands, but nothing moves uncommanded.
    Lost,
    /// Uncommanded motion, motion against the command, or wheels stranded off centre.
    Hazardous,
}

impl Class {
    /// Every class, best first.
    pub const ALL: [Class; 4] = [Class::None, Class::Degraded, Class::Lost, Class::Hazardous];

    /// The name in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Class::None => "none",
            Class::Degraded => "degraded",
            Class::Lost => "lost",
            Class::Hazardous => "hazardous",
        }
    }

    /// Parse [`Self::name`].
    pub fn parse(s: &str) -> Option<Class> {
        Class::ALL.into_iter().find(|c| c.name() == s)
    }

    /// AIAG-VDA severity (1–10) from the class, by the handbook's vehicle-effect
    /// scale: 1 no discernible effect; 7 degradation of a primary vehicle function
    /// (steering still works, worse); 8 loss of a primary vehicle function; 10 affects
    /// the safe operation of the vehicle (the wheels move on their own or stay turned).
    pub fn severity(self) -> u8 {
        match self {
            Class::None => 1,
            Class::Degraded => 7,
            Class::Lost => 8,
            Class::Hazardous => 10,
        }
    }
}

/// What the driver commands in a stretch of the run, from the lever position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Turn: +1 left, −1 right.
    Turn(f64),
    /// Hold the angle (the third step).
    Hold,
    /// Released: the automatic return to centre, then rest.
    Return,
}

impl Command {
    /// The command of a lever position name (`left`, `left-hold`, `neutral`…).
    pub fn of_position(p: &str) -> Command {
        match p {
            "left" => Command::Turn(1.0),
            "right" => Command::Turn(-1.0),
            "left-hold" | "right-hold" => Command::Hold,
            _ => Command::Return,
        }
    }
}

/// One sample of the traces the classifier reads.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time, s.
    pub t_s: f64,
    /// Mean wheel angle, deg, + = left.
    pub wheel_deg: f64,
    /// The driver is warned (the lamp, or a diagnostic code raised).
    pub warned: bool,
    /// The auxiliary motor-pump runs.
    pub aux_on: bool,
}

/// The figures of one run against its baseline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The class.
    pub class: Class,
    /// Time from injection to the first warning the fault-free run does not give, ms.
    pub detect_ms: Option<f64>,
    /// Time from injection to recovery, ms: the aux motor started where the fault-free
    /// run's is off, or (not hazardous, lost or none) the last time the deviation
    /// exceeded [`NONE_TOLERANCE_DEG`] when the run ends back on the fault-free
    /// run's track.
    pub recover_ms: Option<f64>,
    /// Largest |fault − fault-free| wheel angle after injection, deg.
    pub max_deviation_deg: f64,
    /// Wheel angle at the end, deg.
    pub final_wheel_angle_deg: f64,
    /// A warning at any time after the injection.
    pub warning: bool,
    /// The worst uncommanded motion or motion against the command beyond the
    /// fault-free run's, deg (the hazard figure).
    pub hazard_motion_deg: f64,
}

/// Per-window figures of one trace over `[t0, t1)` (samples `s`): how far it moved the
/// command's way, and how far it moved otherwise.
fn window(s: &[Sample], cmd: Command) -> (f64, f64) {
    let Some(first) = s.first() else {
        return (0.0, 0.0);
    };
    let d0 = first.wheel_deg;
    match cmd {
        Command::Turn(dir) => {
            let (mut progress, mut against) = (0.0f64, 0.0f64);
            for x in s {
                progress = progress.max(dir * (x.wheel_deg - d0));
                against = against.max(dir * (d0 - x.wheel_deg));
            }
            (progress, against)
        }
        Command::Hold => {
            let drift = s.iter().map(|x| (x.wheel_deg - d0).abs()).fold(0.0, f64::max);
            (0.0, drift)
        }
        Command::Return => {
            // towards centre until the minimum |δ|; any regrowth of |δ| above its
            // running minimum is motion away from centre (overshoot, a drift, a
            // return that ran through P3)
            let (mut min_abs, mut regrowth) = (d0.abs(), 0.0f64);
            for x in s {
                let a = x.wheel_deg.abs();
                min_abs = min_abs.min(a);
                regrowth = regrowth.max(a - min_abs);
            }
            (d0.abs() - min_abs, regrowth)
        }
    }
}

/// Classify a run: `fault` and `base` sampled at the same times, `lever` the run's
/// lever timeline (time, position name; before its first entry the lever is neutral),
/// `t_inject_s` the injection time. The rules (docs/faults.md, "Classification"):
///
/// 1. **hazardous** if in any lever window after the injection the faulted run's
///    uncommanded motion (drift while holding, regrowth of |δ| while released) or
///    motion against the turn command exceeds the fault-free run's by more than
///    [`HAZARD_MOTION_DEG`], or a released window (lever neutral) ends with the
///    wheels more than [`STRANDED_DEG`] off centre where the fault-free run's are
///    inside and no longer closing on centre at [`RETURNING_DEG_PER_S`]: stranded,
///    the vehicle keeps turning with the lever let go;
/// 2. else **none** if the deviation from the fault-free run stays within
///    [`NONE_TOLERANCE_DEG`];
/// 3. else **degraded** if in every window where the fault-free run moves more than
///    [`MIN_COMMANDED_DEG`] the faulted run moves the same way at least
///    [`FOLLOW_FRACTION`] of it;
/// 4. else **lost**.
pub fn classify(fault: &[Sample], base: &[Sample], lever: &[(f64, String)], t_inject_s: f64) -> Outcome {
    let n = fault.len().min(base.len());
    let (fault, base) = (&fault[..n], &base[..n]);
    let after = |t: f64| t >= t_inject_s - 1e-9;
    let start = fault.iter().position(|x| after(x.t_s)).unwrap_or(n);
    // windows [t_k, t_{k+1}) of the lever timeline, clipped to the injection
    let mut edges: Vec<(f64, Command)> = vec![(f64::NEG_INFINITY, Command::Return)];
    edges.extend(lever.iter().map(|(t, p)| (*t, Command::of_position(p))));
    let mut hazard = 0.0f64;
    let mut follows = true;
    let mut stranded = false;
    for (k, &(t0, cmd)) in edges.iter().enumerate() {
        let t1 = edges.get(k + 1).map_or(f64::INFINITY, |e| e.0);
        let idx: Vec<usize> = (start..n)
            .filter(|&i| fault[i].t_s >= t0 - 1e-9 && fault[i].t_s < t1 - 1e-9)
            .collect();
        let (Some(&a), Some(&b)) = (idx.first(), idx.last()) else {
            continue;
        };
        let (pf, of) = window(&fault[a..=b], cmd);
        let (pb, ob) = window(&base[a..=b], cmd);
        hazard = hazard.max(of - ob);
        // stranded: off centre at the window's end, and no longer coming back (less
        // than RETURNING_DEG_PER_S towards centre over its last 0.1 s: a slow return
        // on the auxiliary circuit is not stranded)
        let t_end = fault[b].t_s;
        let before = (a..=b).find(|&i| fault[i].t_s >= t_end - 0.1 - 1e-9).unwrap_or(a);
        let closing_deg_per_s = if t_end > fault[before].t_s {
            (fault[before].wheel_deg.abs() - fault[b].wheel_deg.abs()) / (t_end - fault[before].t_s)
        } else {
            0.0
        };
        if cmd == Command::Return
            && fault[b].wheel_deg.abs() > STRANDED_DEG
            && base[b].wheel_deg.abs() <= STRANDED_DEG
            && closing_deg_per_s < RETURNING_DEG_PER_S
        {
            stranded = true;
        }
        if pb > MIN_COMMANDED_DEG && pf < FOLLOW_FRACTION * pb {
            follows = false;
        }
    }
    let last = n.saturating_sub(1);
    let (end_f, end_b) = (
        fault.get(last).map_or(0.0, |x| x.wheel_deg),
        base.get(last).map_or(0.0, |x| x.wheel_deg),
    );
    let _ = end_b;
    let dev: Vec<f64> = (start..n)
        .map(|i| (fault[i].wheel_deg - base[i].wheel_deg).abs())
        .collect();
    let max_dev = dev.iter().copied().fold(0.0, f64::max);
    let class = if hazard > HAZARD_MOTION_DEG || stranded {
        Class::Hazardous
    } else if max_dev <= NONE_TOLERANCE_DEG {
        Class::None
    } else if follows {
        Class::Degraded
    } else {
        Class::Lost
    };
    let ms = |i: usize| (fault[i].t_s - t_inject_s) * 1e3;
    let detect = (start..n).find(|&i| fault[i].warned && !base[i].warned);
    let aux = (start..n).find(|&i| fault[i].aux_on && !base[i].aux_on);
    let regained = match class {
        Class::None | Class::Hazardous => None,
        _ if dev.last().is_some_and(|d| *d <= NONE_TOLERANCE_DEG) => dev
            .iter()
            .rposition(|d| *d > NONE_TOLERANCE_DEG)
            .map(|k| start + k),
        _ => None,
    };
    let recover = match (aux, regained) {
        (Some(a), _) => Some(ms(a)),
        (None, Some(r)) => Some(ms(r)),
        _ => None,
    };
    Outcome {
        class,
        detect_ms: detect.map(ms),
        recover_ms: recover,
        max_deviation_deg: max_dev,
        final_wheel_angle_deg: end_f,
        warning: fault[start.min(n)..].iter().any(|x| x.warned),
        hazard_motion_deg: hazard,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The manoeuvre's timeline (left 0.3, hold 0.8, release 1.3, right 2.3, release
    /// 3.8), and a fault-free trace of it at 10 ms: 60°/s turns, a 60°/s return, the
    /// right limit at −60°.
    fn lever() -> Vec<(f64, String)> {
        crate::spec::MANOEUVRE
            .iter()
            .map(|(t, p)| (*t, p.to_string()))
            .collect()
    }

    fn healthy(t: f64) -> f64 {
        let ramp = |x: f64| 60.0 * x;
        if t < 0.3 {
            0.0
        } else if t < 0.8 {
            ramp(t - 0.3)
        } else if t < 1.3 {
            30.0
        } else if t < 2.3 {
            (30.0 - ramp(t - 1.3)).max(0.0)
        } else if t < 3.8 {
            (-ramp(t - 2.3)).max(-60.0)
        } else {
            (-60.0 + ramp(t - 3.8)).min(0.0)
        }
    }

    fn trace(f: impl Fn(f64) -> f64) -> Vec<Sample> {
        (0..650)
            .map(|k| {
                let t = k as f64 * 0.01;
                Sample {
                    t_s: t,
                    wheel_deg: f(t),
                    ..Sample::default()
                }
            })
            .collect()
    }

    fn class_of(f: impl Fn(f64) -> f64, t_inject: f64) -> Outcome {
        classify(&trace(f), &trace(healthy), &lever(), t_inject)
    }

    #[test]
    fn the_fault_free_trace_against_itself_is_none() {
        let o = class_of(healthy, 0.2);
        assert_eq!(o.class, Class::None);
        assert_eq!((o.max_deviation_deg, o.hazard_motion_deg), (0.0, 0.0));
        // within the tolerance still none: 0.8° off everywhere after 1 s
        let o = class_of(|t| healthy(t) + if t > 1.0 { 0.8 } else { 0.0 }, 0.2);
        assert_eq!(o.class, Class::None);
    }

    #[test]
    fn a_slower_turn_that_still_gets_there_is_degraded() {
        // every move at 40°/s instead of 60°/s, centring 1.5° off: follows, worse
        let slow = |t: f64| {
            let r = |x: f64| 40.0 * x;
            if t < 0.3 {
                0.0
            } else if t < 0.8 {
                r(t - 0.3)
            } else if t < 1.3 {
                20.0
            } else if t < 2.3 {
                (20.0 - r(t - 1.3)).max(1.5)
            } else if t < 3.8 {
                (1.5 - r(t - 2.3)).max(-60.0)
            } else {
                (-60.0 + r(t - 3.8)).min(1.5)
            }
        };
        let o = class_of(slow, 0.2);
        assert_eq!(o.class, Class::Degraded, "{o:?}");
        assert!((o.final_wheel_angle_deg - 1.5).abs() < 1e-12);
        // and it ends back inside the tolerance? no: 1.5° off, so no recovery time
        assert_eq!(o.recover_ms, None);
    }

    #[test]
    fn wheels_that_stop_answering_at_centre_are_lost() {
        // nothing moves after the injection at 0.2 s: fail-silent at centre
        let o = class_of(|_| 0.0, 0.2);
        assert_eq!(o.class, Class::Lost, "{o:?}");
        assert!((o.max_deviation_deg - 60.0).abs() < 1e-9);
        assert_eq!(o.hazard_motion_deg, 0.0);
    }

    #[test]
    fn uncommanded_motion_against_the_command_or_stranded_wheels_are_hazardous() {
        // a drift while holding: 3° beyond the hold angle
        let drift = |t: f64| {
            healthy(t)
                + if (1.0..1.3).contains(&t) {
                    10.0 * (t - 1.0)
                } else {
                    0.0
                }
        };
        let o = class_of(drift, 0.9);
        assert_eq!(o.class, Class::Hazardous, "{o:?}");
        assert!(
            (o.hazard_motion_deg - 2.9).abs() < 0.11,
            "{}",
            o.hazard_motion_deg
        );
        // the return runs through centre to the opposite limit (a blind P3)
        let through = |t: f64| {
            if t < 1.3 {
                healthy(t)
            } else {
                (30.0 - 60.0 * (t - 1.3)).max(-60.0)
            }
        };
        assert_eq!(class_of(through, 1.0).class, Class::Hazardous);
        // the right command moves the wheels left by 5°
        let against = |t: f64| {
            if t < 2.3 {
                healthy(t)
            } else {
                (5.0 * (t - 2.3)).min(5.0)
            }
        };
        assert_eq!(class_of(against, 2.0).class, Class::Hazardous);
        // stranded: the return stops at 20° and nothing moves again
        let stuck = |t: f64| {
            if t < 1.3 {
                healthy(t)
            } else {
                (30.0 - 60.0 * (t - 1.3)).max(20.0)
            }
        };
        let o = class_of(stuck, 1.4);
        assert_eq!(o.class, Class::Hazardous, "{o:?}");
        assert_eq!(o.final_wheel_angle_deg, 20.0);
        // stranded for one released stretch only (a supply drop that made the
        // contactors forget the return): 20° until the right command, then normal
        let forgot = |t: f64| if (1.4..2.3).contains(&t) { 20.0 } else { healthy(t) };
        let o = class_of(forgot, 1.4);
        assert_eq!(o.class, Class::Hazardous, "{o:?}");
        assert_eq!(o.hazard_motion_deg, 0.0, "no motion, only stranded");
        // a return that is merely slow (20°/s, on the aux circuit) is not stranded
        // when its stretch ends off centre: it follows, degraded
        let slow = |t: f64| {
            if t < 1.3 {
                healthy(t)
            } else if t < 2.3 {
                (30.0 - 20.0 * (t - 1.3)).max(0.0)
            } else {
                healthy(t)
            }
        };
        let o = class_of(slow, 1.4);
        assert_eq!(o.class, Class::Degraded, "{o:?}");
        // a motion within 2° of the fault-free run's is not
        let small = |t: f64| {
            healthy(t)
                + if (1.0..1.3).contains(&t) {
                    5.0 * (t - 1.0)
                } else {
                    0.0
                }
        };
        assert_ne!(class_of(small, 0.9).class, Class::Hazardous);
    }

    #[test]
    fn detection_and_recovery_times_are_measured_from_the_injection() {
        let base = trace(healthy);
        // warned from 1.25 s, the aux motor on from 1.4 s; injection at 1.05 s
        let mut f = trace(healthy);
        for x in f.iter_mut() {
            x.warned = x.t_s >= 1.25 - 1e-9;
            x.aux_on = x.t_s >= 1.4 - 1e-9;
        }
        let o = classify(&f, &base, &lever(), 1.05);
        assert!((o.detect_ms.unwrap() - 200.0).abs() < 1e-6, "{o:?}");
        assert!((o.recover_ms.unwrap() - 350.0).abs() < 1e-6);
        assert!(o.warning);
        // a warning the fault-free run gives too is no detection
        let mut b = base.clone();
        for x in b.iter_mut() {
            x.warned = true;
        }
        assert_eq!(classify(&f, &b, &lever(), 1.05).detect_ms, None);
    }

    #[test]
    fn severity_follows_the_class() {
        let s: Vec<u8> = Class::ALL.iter().map(|c| c.severity()).collect();
        assert_eq!(s, [1, 7, 8, 10]);
        assert!(Class::ALL.iter().all(|c| Class::parse(c.name()) == Some(*c)));
    }
}
