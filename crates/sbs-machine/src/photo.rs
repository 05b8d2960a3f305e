//! A photo sensor on the steering cylinder (paper Fig 2): a beam across the path of
//! the target ring on the rod. The ring interrupts the beam while ring and beam
//! overlap, i.e. while the ring's centre is within ±(ring + beam)/2 of the sensor;
//! the output then opens ("a sensor opens its contact while the target ring is in
//! front of it", DESIGN.md §3). The output follows the optics after the sensor's
//! response time (1.5 ms in the paper-class netlists): a blip shorter than that never
//! reaches the output.
//!
//! Sampled: [`PhotoSensorModel::sense`] takes the ring position at a tick's start,
//! [`PhotoSensorModel::advance`] runs the response timer over the tick; an output
//! change that completes during the tick is seen from the next tick on.

use crate::FaultSpellingError;

/// Slack on timer comparisons, s (timers are sums of tick lengths).
const TIME_EPS_S: f64 = 1e-9;

/// Where a sensor sits and how fast it answers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhotoSensorParams {
    /// Position along the cylinder, m from centre, + = left.
    pub position_m: f64,
    /// Width of the zone in which the ring interrupts the beam, m: ring width + beam
    /// width.
    pub window_m: f64,
    /// Delay between the ring entering or leaving the zone and the output following, s.
    pub response_s: f64,
}

/// Injectable sensor faults.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SensorFault {
    /// Healthy.
    #[default]
    None,
    /// Output stays open (dirty lens, broken wire: "target always in front").
    StuckOpen,
    /// Output stays closed (sensor blind to the target, welded output).
    StuckClosed,
    /// The sensor sits this far from where it should (a bracket that slipped on the
    /// cylinder): it sees the ring as a healthy sensor at the shifted position would.
    Offset {
        /// Shift along the cylinder, m, + = left.
        shift_m: f64,
    },
}

impl SensorFault {
    /// The scenario spellings, in the order of [`SensorFault::parse`].
    pub const SPELLINGS: &'static [&'static str] = &["ok", "stuck-open", "stuck-closed", "offset"];

    /// Parse a spelling; `value_mm` is the number the caller read beside it, in the
    /// file's unit, mm (`offset`: the shift, + = left); the others take none.
    pub fn parse(kind: &str, value_mm: Option<f64>) -> Result<SensorFault, FaultSpellingError> {
        let f = match kind {
            "ok" => SensorFault::None,
            "stuck-open" => SensorFault::StuckOpen,
            "stuck-closed" => SensorFault::StuckClosed,
            "offset" => {
                return match value_mm {
                    Some(v) if v.is_finite() => Ok(SensorFault::Offset { shift_m: v * 1e-3 }),
                    Some(_) => Err(FaultSpellingError::BadValue),
                    None => Err(FaultSpellingError::NeedsValue),
                }
            }
            _ => return Err(FaultSpellingError::Unknown),
        };
        match value_mm {
            None => Ok(f),
            Some(_) => Err(FaultSpellingError::TakesNoValue),
        }
    }

    /// True for the faults that freeze the output (stuck open or closed).
    fn is_stuck(self) -> bool {
        matches!(self, SensorFault::StuckOpen | SensorFault::StuckClosed)
    }
}

/// A photo sensor and its state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhotoSensorModel {
    params: PhotoSensorParams,
    half_window_m: f64,
    closed: bool,
    /// Pending output state and the time left until it applies, s.
    pending: Option<(bool, f64)>,
    fault: SensorFault,
    last_ring_m: f64,
}

impl PhotoSensorModel {
    /// A healthy sensor with the ring at the centre.
    pub fn new(params: PhotoSensorParams) -> Self {
        let half_window_m = params.window_m / 2.0;
        Self {
            params,
            half_window_m,
            closed: params.position_m.abs() > half_window_m,
            pending: None,
            fault: SensorFault::None,
            last_ring_m: 0.0,
        }
    }

    /// Its parameters.
    pub fn params(&self) -> &PhotoSensorParams {
        &self.params
    }

    /// Where the sensor's beam is, m: its position plus an [`SensorFault::Offset`].
    pub fn effective_position_m(&self) -> f64 {
        match self.fault {
            SensorFault::Offset { shift_m } => self.params.position_m + shift_m,
            _ => self.params.position_m,
        }
    }

    fn beam_clear(&self, ring_m: f64) -> bool {
        (ring_m - self.effective_position_m()).abs() > self.half_window_m
    }

    /// The optics see the ring at `ring_m` (m from centre, + = left). An output change
    /// starts its response time; without one it applies at once. A faulty sensor's
    /// output does not follow.
    pub fn sense(&mut self, ring_m: f64) {
        self.last_ring_m = ring_m;
        if self.fault.is_stuck() {
            return;
        }
        let want_closed = self.beam_clear(ring_m);
        if want_closed == self.closed {
            // back where the output already is: the blip never reaches it
            self.pending = None;
        } else if self.params.response_s <= 0.0 {
            self.pending = None;
            self.closed = want_closed;
        } else if self.pending.map(|p| p.0) != Some(want_closed) {
            self.pending = Some((want_closed, self.params.response_s));
        }
    }

    /// True when the optics seeing the ring at `ring_m` would change nothing: no
    /// response is pending and the beam's state there is the output's (or the output
    /// is stuck). A caller that steps the plant ahead of the sensors (the
    /// co-simulation's quiet stretches, issue 17) checks each tick's ring position
    /// with this instead of sensing it: while it holds, [`PhotoSensorModel::sense`]
    /// and [`PhotoSensorModel::advance`] leave the output where it is.
    pub fn holds_at(&self, ring_m: f64) -> bool {
        self.pending.is_none() && (self.fault.is_stuck() || self.beam_clear(ring_m) == self.closed)
    }

    /// True when [`PhotoSensorModel::holds_at`] holds at every ring position between
    /// `a_m` and `b_m` (either order, both included): what a caller that interpolates
    /// the ring linearly between two integrator states (the co-simulation's quiet
    /// stretches) asks once per interval instead of once per tick. Exact, not a
    /// bound: the beam test, `|ring − position| > half window`, is
    /// monotone on each side of the beam, so over an interval it is decided at its
    /// ends, and a clear beam holds only if the whole interval lies on one side.
    pub fn holds_over(&self, a_m: f64, b_m: f64) -> bool {
        if self.pending.is_some() {
            return false;
        }
        if self.fault.is_stuck() {
            return true;
        }
        let (lo, hi) = if a_m <= b_m { (a_m, b_m) } else { (b_m, a_m) };
        if lo.is_nan() || hi.is_nan() {
            // not a number: no promise
            return false;
        }
        let p = self.effective_position_m();
        if self.closed {
            // clear all the way: wholly beyond the window's far edge on one side
            (lo >= p && self.beam_clear(lo)) || (hi <= p && self.beam_clear(hi))
        } else {
            // in front all the way: both ends inside the window
            !self.beam_clear(lo) && !self.beam_clear(hi)
        }
    }

    /// Run the response timer over `dt_s`.
    pub fn advance(&mut self, dt_s: f64) {
        if let Some((state, left)) = &mut self.pending {
            *left -= dt_s;
            if *left <= TIME_EPS_S {
                self.closed = *state;
                self.pending = None;
            }
        }
    }

    /// Inject (or clear, with [`SensorFault::None`]) a fault. A stuck output takes its
    /// state at once; an offset or clearing makes it follow the ring last seen at once
    /// (from the shifted or the true position).
    pub fn set_fault(&mut self, f: SensorFault) {
        self.fault = f;
        self.pending = None;
        self.closed = match f {
            SensorFault::StuckOpen => false,
            SensorFault::StuckClosed => true,
            SensorFault::None | SensorFault::Offset { .. } => self.beam_clear(self.last_ring_m),
        };
    }

    /// The fault present.
    pub fn fault(&self) -> SensorFault {
        self.fault
    }

    /// The output: true = conducting (the ring is not in front).
    pub fn output_closed(&self) -> bool {
        self.closed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// P3: at the centre, a 4 mm window (ring + beam), 1.5 ms response.
    const P3: PhotoSensorParams = PhotoSensorParams {
        position_m: 0.0,
        window_m: 4e-3,
        response_s: 1.5e-3,
    };

    /// The output at each 1 ms tick when the ring moves at `v` m/s from `x0`.
    fn outputs(p: PhotoSensorParams, x0: f64, v: f64, ticks: usize) -> std::vec::Vec<bool> {
        let mut s = PhotoSensorModel::new(p);
        (0..ticks)
            .map(|k| {
                s.sense(x0 + v * k as f64 * 1e-3);
                let out = s.output_closed();
                s.advance(1e-3);
                out
            })
            .collect()
    }

    #[test]
    fn holds_at_says_exactly_when_sensing_the_ring_there_would_change_nothing() {
        // from states reached along a sweep (pending responses included), and with
        // each fault: holding means one sense and one advance leave the output and
        // the pending response as they were; not holding means they change one of them
        let faults = [
            SensorFault::None,
            SensorFault::StuckOpen,
            SensorFault::StuckClosed,
            SensorFault::Offset { shift_m: 1e-3 },
        ];
        let (mut held, mut changed) = (0, 0);
        for f in faults {
            let mut s = PhotoSensorModel::new(P3);
            s.set_fault(f);
            for k in 0..400 {
                // the ring swings through the window and back, 0.05 mm per tick
                let x = |j: i32| 1e-3 * (5.0 * (j as f64 * 0.02).sin());
                let ring = x(k);
                let probe = x(k + 1);
                let mut next = s;
                next.sense(probe);
                next.advance(1e-3);
                let same = (next.output_closed(), next.pending) == (s.output_closed(), s.pending);
                assert_eq!(s.holds_at(probe), same, "{f:?} at tick {k}");
                if same {
                    held += 1;
                } else {
                    changed += 1;
                }
                s.sense(ring);
                s.advance(1e-3);
            }
        }
        assert!(held > 100 && changed > 10, "{held} held, {changed} changed");
    }

    #[test]
    fn holds_over_an_interval_exactly_when_it_holds_at_every_point_of_it() {
        // intervals of ring positions around P3's window (edges at ±2 mm), from a
        // sensor clear, in front, pending and faulty: holding over [a, b] must be
        // holding at each of 401 points spread over it (the window's edges among
        // them where they fall inside), and an interval that straddles the window
        // from clear must not hold although both its ends do
        let points = |a: f64, b: f64| {
            (0..=400).map(move |j| (a + (b - a) * j as f64 / 400.0).clamp(a.min(b), a.max(b)))
        };
        let ends = [-6e-3, -2.5e-3, -2e-3, -1e-3, 0.0, 1.5e-3, 2e-3, 2.2e-3, 7e-3];
        let faults = [
            SensorFault::None,
            SensorFault::StuckOpen,
            SensorFault::Offset { shift_m: 1e-3 },
        ];
        let settled = |f: SensorFault, ring: f64| {
            let mut s = PhotoSensorModel::new(P3);
            s.set_fault(f);
            s.sense(ring);
            s.advance(1.0);
            s
        };
        let mut pending = PhotoSensorModel::new(P3);
        pending.sense(5e-3);
        let sensors = faults
            .iter()
            .flat_map(|&f| [0.0, 5e-3, -5e-3].map(|ring| settled(f, ring)))
            .chain([pending]);
        let (mut held, mut not) = (0, 0);
        for s in sensors {
            for &a in &ends {
                for &b in &ends {
                    let everywhere = points(a, b)
                        .chain(
                            [-2e-3, 2e-3]
                                .into_iter()
                                .filter(|e| (a.min(b)..=a.max(b)).contains(e)),
                        )
                        .all(|r| s.holds_at(r));
                    assert_eq!(s.holds_over(a, b), everywhere, "{s:?} over [{a}, {b}]");
                    if everywhere {
                        held += 1;
                    } else {
                        not += 1;
                    }
                }
            }
        }
        assert!(held > 50 && not > 50, "{held} held, {not} not");
        let clear = settled(SensorFault::None, 5e-3);
        assert!(clear.holds_at(-6e-3) && clear.holds_at(7e-3) && !clear.holds_over(-6e-3, 7e-3));
    }

    #[test]
    fn the_output_follows_the_window_after_the_response_time() {
        // the ring leaves P3's window (edge at 2 mm) moving at 0.5 m/s: it is past the
        // edge from t = 4 ms (2.0 mm; the edge itself still counts as in front) on, so
        // the first sample beyond is at k = 5 (2.5 mm); the output follows 1.5 ms
        // later, i.e. at the end of the second tick after: seen from k = 7.
        let o = outputs(P3, 0.0, 0.5, 10);
        let first_closed = o.iter().position(|&c| c).unwrap();
        assert_eq!(first_closed, 7, "{o:?}");
        // without a response time it follows at the first sample beyond the edge
        let o = outputs(
            PhotoSensorParams {
                response_s: 0.0,
                ..P3
            },
            0.0,
            0.5,
            10,
        );
        assert_eq!(o.iter().position(|&c| c), Some(5), "{o:?}");
        // a 3 ms response: one more tick
        let o = outputs(
            PhotoSensorParams {
                response_s: 3e-3,
                ..P3
            },
            0.0,
            0.5,
            12,
        );
        assert_eq!(o.iter().position(|&c| c), Some(8), "{o:?}");
    }

    #[test]
    fn a_blip_shorter_than_the_response_time_is_never_seen() {
        let mut s = PhotoSensorModel::new(P3);
        assert!(!s.output_closed(), "ring at the centre: beam interrupted");
        s.sense(5e-3); // out of the window for one 1 ms tick
        s.advance(1e-3);
        s.sense(0.0); // back before the 1.5 ms ran out
        s.advance(1e-3);
        s.advance(1e-3);
        assert!(!s.output_closed());
    }

    #[test]
    fn faults_hold_the_output_and_clearing_follows_the_ring() {
        let mut s = PhotoSensorModel::new(P3);
        s.set_fault(SensorFault::StuckClosed);
        assert!(s.output_closed());
        s.sense(0.0);
        s.advance(1.0);
        assert!(s.output_closed(), "stuck: the ring in front changes nothing");
        s.sense(0.1);
        s.set_fault(SensorFault::None);
        assert!(s.output_closed(), "0.1 m off: clear");
        s.set_fault(SensorFault::StuckOpen);
        assert!(!s.output_closed());
        assert_eq!(SensorFault::parse("stuck-open", None), Ok(SensorFault::StuckOpen));
        assert_eq!(SensorFault::parse("ok", None), Ok(SensorFault::None));
        assert_eq!(SensorFault::parse("open", None), Err(FaultSpellingError::Unknown));
        assert_eq!(
            SensorFault::parse("stuck-open", Some(2.0)),
            Err(FaultSpellingError::TakesNoValue)
        );
        assert_eq!(
            SensorFault::parse("offset", None),
            Err(FaultSpellingError::NeedsValue)
        );
        assert_eq!(
            SensorFault::parse("offset", Some(f64::INFINITY)),
            Err(FaultSpellingError::BadValue)
        );
    }

    #[test]
    fn an_offset_sensor_sees_the_ring_from_its_shifted_position() {
        // P1 at 136.734 mm (window 5 mm: the ring's edge reaches the beam 2.5 mm
        // before), shifted 10 mm to the left: the output opens when the ring reaches
        // 146.734 − 2.5 = 144.234 mm instead of 134.234 mm
        let p1 = PhotoSensorParams {
            position_m: 0.136734,
            window_m: 5e-3,
            response_s: 0.0,
        };
        let first_open = |fault: SensorFault| {
            let mut s = PhotoSensorModel::new(p1);
            s.set_fault(fault);
            // the ring creeps left 0.1 mm per sample from 120 mm
            (0..400).find_map(|k| {
                let x_mm = 120.0 + 0.1 * k as f64;
                s.sense(x_mm * 1e-3);
                (!s.output_closed()).then_some(x_mm)
            })
        };
        let healthy = first_open(SensorFault::None).unwrap();
        let shifted = first_open(SensorFault::parse("offset", Some(10.0)).unwrap()).unwrap();
        assert!((healthy - 134.3).abs() < 0.05, "{healthy}");
        assert!((shifted - 144.3).abs() < 0.05, "{shifted}");
        // set at once on the ring last seen: at 138 mm a healthy P1 is open, one
        // shifted 10 mm right (126.7 mm, window to 129.2 mm) is clear
        let mut s = PhotoSensorModel::new(p1);
        s.sense(0.138);
        assert!(!s.output_closed());
        s.set_fault(SensorFault::Offset { shift_m: -0.010 });
        assert!(s.output_closed());
        assert!((s.effective_position_m() - 0.126734).abs() < 1e-12);
    }
}
