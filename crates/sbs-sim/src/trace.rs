//! The recorded trace of a run and the summary figures computed from it.
//!
//! The summary is a pure function of the trace and the scenario, so it can be checked
//! on hand-made traces (tests below) as well as on simulated ones.

use crate::scenario::{AuxPress, LeverPosition, LeverTarget, Scenario};
use sbs_control::Diagnostics;

/// One output sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TraceRow {
    /// Time, s.
    pub t_s: f64,
    /// Lever travel, mm, + = left.
    pub lever_travel_mm: f64,
    /// Mean of the left and right wheel angles, deg, + = left.
    pub wheel_angle_deg: f64,
    /// Left wheel angle, deg.
    pub wheel_left_deg: f64,
    /// Right wheel angle, deg.
    pub wheel_right_deg: f64,
    /// Cylinder rod position from centre, mm, + = left.
    pub cylinder_position_mm: f64,
    /// Main valve coil S-A current, A.
    pub sa_a: f64,
    /// Main valve coil S-B current, A.
    pub sb_a: f64,
    /// Contactor C1 picked up.
    pub c1_on: bool,
    /// Contactor C2 picked up.
    pub c2_on: bool,
    /// Main pump line pressure, bar gauge.
    pub pump_pressure_bar: f64,
    /// Cylinder chamber A pressure, bar.
    pub chamber_a_bar: f64,
    /// Cylinder chamber B pressure, bar.
    pub chamber_b_bar: f64,
    /// Auxiliary motor-pump M energised.
    pub aux_motor_on: bool,
    /// Vehicle speed, km/h.
    pub speed_kmh: f64,
    /// Vehicle position X, m.
    pub x_m: f64,
    /// Vehicle position Y, m.
    pub y_m: f64,
    /// Heading, deg.
    pub heading_deg: f64,
    /// Driver's power on the lever (spring force × travel rate), W; negative while the
    /// spring pushes the lever back.
    pub driver_power_w: f64,
    /// Auxiliary valve left coil current, A.
    pub aux_sa_a: f64,
    /// Auxiliary valve right coil current, A.
    pub aux_sb_a: f64,
    /// Auxiliary pump line pressure, bar.
    pub aux_pressure_bar: f64,
    /// Shut-off valve V1 (chamber A line) closure, 0 (open) .. 1 (closed).
    pub v1_closure: f64,
    /// Shut-off valve V2 (chamber B line) closure, 0 (open) .. 1 (closed).
    pub v2_closure: f64,
    /// Main valve spool position, −1 .. 1 (+ = S-A side).
    pub main_spool: f64,
    /// Single-track equivalent wheel angle, deg: cot δ = (cot δ_L + cot δ_R)/2, the
    /// angle whose wheelbase / tan δ is the turning radius (equal to the mean for the
    /// parallel linkage, a little different for the Ackermann trapezoid).
    pub single_track_deg: f64,
    /// Main supply voltage at the controller's terminals, V (0 while the supply is off).
    pub supply_v: f64,
    /// Auxiliary motor current, A, from the plant's motor model (armature resistance
    /// and back-EMF; docs/plant.md).
    pub aux_motor_a: f64,
    /// The controller's warning lamp output (the paper's relay circuits have none).
    pub warning_on: bool,
    /// Heat over the main relief valve, p_P·q_relief, W (the plant's
    /// `relief_power_w`: with a closed centre, most of the pump power at neutral).
    pub relief_power_w: f64,
    /// The wheel-angle sensor's reading, deg, + = left: what the controller reads
    /// (noise, quantisation, sample-and-hold, range clamp); `None` (an empty CSV
    /// field) when the vehicle fits no WAS, as the paper's tractor.
    pub was_deg: Option<f64>,
    /// The controller's latched diagnostic codes (the relay circuits have none); in
    /// the CSV as `E<code>` joined by `;`, empty when none.
    pub diag: Diagnostics,
}

/// Each CSV column: name, unit and meaning (from [`TraceRow`]'s field docs), the
/// numeric ones in [`TraceRow::values`] order, then the text column `diag`. The FMU's
/// model description takes its outputs' units and descriptions from here.
pub const COLUMN_DOCS: [(&str, &str, &str); 32] = [
    ("t_s", "s", "time"),
    (
        "lever_travel_mm",
        "mm",
        "lever travel used in the last tick, + = left",
    ),
    (
        "wheel_angle_deg",
        "deg",
        "mean of the left and right wheel angles, + = left",
    ),
    ("wheel_left_deg", "deg", "left wheel angle"),
    ("wheel_right_deg", "deg", "right wheel angle"),
    (
        "cylinder_position_mm",
        "mm",
        "cylinder rod position from centre, + = left",
    ),
    ("sa_a", "A", "main valve coil S-A current"),
    ("sb_a", "A", "main valve coil S-B current"),
    ("c1_on", "", "contactor C1 picked up"),
    ("c2_on", "", "contactor C2 picked up"),
    ("pump_pressure_bar", "bar", "main pump line pressure, gauge"),
    ("chamber_a_bar", "bar", "cylinder chamber A pressure"),
    ("chamber_b_bar", "bar", "cylinder chamber B pressure"),
    ("aux_motor_on", "", "auxiliary motor-pump M energised"),
    ("speed_kmh", "km/h", "vehicle speed"),
    ("x_m", "m", "vehicle position X"),
    ("y_m", "m", "vehicle position Y"),
    ("heading_deg", "deg", "vehicle heading"),
    (
        "driver_power_w",
        "W",
        "driver's power on the lever (spring force times the lever's backward-difference rate)",
    ),
    ("aux_sa_a", "A", "auxiliary valve left coil current"),
    ("aux_sb_a", "A", "auxiliary valve right coil current"),
    ("aux_pressure_bar", "bar", "auxiliary pump line pressure"),
    (
        "v1_closure",
        "",
        "shut-off valve V1 (chamber A line) closure, 0 open .. 1 closed",
    ),
    (
        "v2_closure",
        "",
        "shut-off valve V2 (chamber B line) closure, 0 open .. 1 closed",
    ),
    (
        "main_spool",
        "",
        "main valve spool position, -1 .. 1, + = S-A side",
    ),
    ("single_track_deg", "deg", "single-track equivalent wheel angle"),
    (
        "supply_v",
        "V",
        "main supply voltage at the controller's terminals",
    ),
    ("aux_motor_a", "A", "auxiliary motor current"),
    ("warning_on", "", "the controller's warning lamp"),
    ("relief_power_w", "W", "heat over the main relief valve"),
    (
        "was_deg",
        "deg",
        "wheel-angle sensor reading as the controller reads it; NaN when the vehicle fits no WAS",
    ),
    ("diag", "", "latched diagnostic codes"),
];

/// Column names of the CSV ([`COLUMN_DOCS`]' names). The first 19 are the ones the
/// issue lists; the rest are extra.
pub const COLUMNS: [&str; 32] = column_names();

const fn column_names() -> [&'static str; 32] {
    let mut out = [""; 32];
    let mut i = 0;
    while i < out.len() {
        out[i] = COLUMN_DOCS[i].0;
        i += 1;
    }
    out
}

/// The diagnostic codes as the trace and the summary show them: `E<code>` each, in
/// the order they were raised.
pub fn diag_names(d: &Diagnostics) -> Vec<String> {
    d.codes().iter().map(|c| format!("E{c}")).collect()
}

impl TraceRow {
    /// Values in [`COLUMNS`] order (booleans as 0/1; an absent WAS as NaN).
    pub fn values(&self) -> [f64; 31] {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        [
            self.t_s,
            self.lever_travel_mm,
            self.wheel_angle_deg,
            self.wheel_left_deg,
            self.wheel_right_deg,
            self.cylinder_position_mm,
            self.sa_a,
            self.sb_a,
            b(self.c1_on),
            b(self.c2_on),
            self.pump_pressure_bar,
            self.chamber_a_bar,
            self.chamber_b_bar,
            b(self.aux_motor_on),
            self.speed_kmh,
            self.x_m,
            self.y_m,
            self.heading_deg,
            self.driver_power_w,
            self.aux_sa_a,
            self.aux_sb_a,
            self.aux_pressure_bar,
            self.v1_closure,
            self.v2_closure,
            self.main_spool,
            self.single_track_deg,
            self.supply_v,
            self.aux_motor_a,
            b(self.warning_on),
            self.relief_power_w,
            self.was_deg.unwrap_or(f64::NAN),
        ]
    }
}

/// The trace as CSV text. Numbers are printed in Rust's shortest round-trip form, so
/// the same run gives the same bytes.
pub fn to_csv(rows: &[TraceRow]) -> String {
    use std::fmt::Write;
    /// How a column is written.
    #[derive(Clone, Copy, PartialEq)]
    enum Kind {
        Flag,
        OptionalNumber,
        Number,
    }
    let kinds = COLUMNS.map(|c| match c {
        "c1_on" | "c2_on" | "aux_motor_on" => Kind::Flag,
        // no sensor: an empty field, not a number
        "was_deg" => Kind::OptionalNumber,
        _ => Kind::Number,
    });
    // ≈ 12 bytes a value (measured on mixed-60s: 11.6)
    let mut out = String::with_capacity(64 + rows.len() * COLUMNS.len() * 12);
    out.push_str(&COLUMNS.join(","));
    out.push('\n');
    for r in rows {
        for (i, (x, kind)) in r.values().iter().zip(kinds).enumerate() {
            if i > 0 {
                out.push(',');
            }
            match kind {
                Kind::Flag => out.push(if *x > 0.5 { '1' } else { '0' }),
                Kind::OptionalNumber if x.is_nan() => {}
                // exactly `format!("{x}")`, without its allocation and several times
                // faster (crate::decimal)
                _ => crate::decimal::push_f64(&mut out, *x),
            }
        }
        out.push(',');
        for (k, c) in r.diag.codes().iter().enumerate() {
            if k > 0 {
                out.push(';');
            }
            let _ = write!(out, "E{c}");
        }
        out.push('\n');
    }
    out
}

/// Wheel angle change that counts as "the wheels moved", deg (the 0.5°).
pub const MOTION_THRESHOLD_DEG: f64 = 0.5;

/// Wheel rate below which the wheels count as stopped, deg/s.
pub const STOPPED_RATE_DEG_S: f64 = 1.0;

/// Summary figures of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Largest mean wheel angle, deg.
    pub max_wheel_angle_deg: f64,
    /// Smallest mean wheel angle, deg.
    pub min_wheel_angle_deg: f64,
    /// Wheel angle at the end, deg.
    pub final_wheel_angle_deg: f64,
    /// From the command that steers (the last lever command away from neutral or
    /// auxiliary press before the wheels first move) to 0.5° of wheel motion, s.
    pub response_delay_s: Option<f64>,
    /// Wheel angle where the motion stops after the last return to neutral, deg.
    pub centring_error_deg: Option<f64>,
    /// From the last lever return to neutral until the wheels stop, s.
    pub return_time_s: Option<f64>,
    /// Peak main pump pressure, bar.
    pub peak_pump_pressure_bar: f64,
    /// Peak auxiliary pump pressure, bar.
    pub peak_aux_pressure_bar: f64,
    /// The driver's work on the lever: the integral of the positive power, J.
    pub driver_energy_j: f64,
    /// Heat dissipated over the main relief valve over the run, J: the trapezoidal
    /// integral of `relief_power_w` (what the valve centre decides, docs/plant.md).
    pub relief_heat_j: f64,
    /// Mean relief power over the run, relief_heat_j / simulated_s, W.
    pub mean_relief_power_w: f64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Radius of the vehicle's path over the last quarter of the run, from the path
    /// itself (speed / heading rate), m; `None` at standstill or driving straight.
    pub path_radius_m: Option<f64>,
    /// Radius a kinematic single-track vehicle drives at the mean wheel angle of the
    /// same interval, wheelbase / tan δ, m.
    pub kinematic_radius_m: Option<f64>,
    /// Every diagnostic code the controller latched during the run (`E<code>`), in the
    /// order they first appeared; empty for the relay circuits.
    pub diagnostics: Vec<String>,
}

impl Summary {
    /// The first figure in which this summary and `other` differ, by name, if any:
    /// the extremes, the timings, the diagnostics and the simulated time exactly, the
    /// figures summed over the rows (the driver's energy, the relief's heat and mean
    /// power, the path and kinematic radii) within `rel` of their size. What a summary
    /// made from the integrator's states ([`SummaryBuilder::push_run`]) is held to
    /// against one made from every row: the same rows, summed in another order.
    pub fn differs_from(&self, other: &Summary, rel: f64) -> Option<&'static str> {
        let near = |a: f64, b: f64| a == b || (a - b).abs() <= rel * a.abs().max(b.abs());
        let near_opt = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => near(a, b),
            (a, b) => a == b,
        };
        let exact = [
            (
                "max_wheel_angle_deg",
                self.max_wheel_angle_deg == other.max_wheel_angle_deg,
            ),
            (
                "min_wheel_angle_deg",
                self.min_wheel_angle_deg == other.min_wheel_angle_deg,
            ),
            (
                "final_wheel_angle_deg",
                self.final_wheel_angle_deg == other.final_wheel_angle_deg,
            ),
            (
                "response_delay_s",
                self.response_delay_s == other.response_delay_s,
            ),
            (
                "centring_error_deg",
                self.centring_error_deg == other.centring_error_deg,
            ),
            ("return_time_s", self.return_time_s == other.return_time_s),
            (
                "peak_pump_pressure_bar",
                self.peak_pump_pressure_bar == other.peak_pump_pressure_bar,
            ),
            (
                "peak_aux_pressure_bar",
                self.peak_aux_pressure_bar == other.peak_aux_pressure_bar,
            ),
            ("simulated_s", self.simulated_s == other.simulated_s),
            ("diagnostics", self.diagnostics == other.diagnostics),
        ];
        let summed = [
            (
                "driver_energy_j",
                near(self.driver_energy_j, other.driver_energy_j),
            ),
            ("relief_heat_j", near(self.relief_heat_j, other.relief_heat_j)),
            (
                "mean_relief_power_w",
                near(self.mean_relief_power_w, other.mean_relief_power_w),
            ),
            ("path_radius_m", near_opt(self.path_radius_m, other.path_radius_m)),
            (
                "kinematic_radius_m",
                near_opt(self.kinematic_radius_m, other.kinematic_radius_m),
            ),
        ];
        exact
            .into_iter()
            .chain(summed)
            .find(|(_, same)| !same)
            .map(|(name, _)| name)
    }
}

/// The path over the last quarter of a run, accumulated row by row: the radius of
/// the path (speed / heading rate) and wheelbase / tan δ at the mean single-track
/// wheel angle, if the vehicle moves and turns.
#[derive(Debug, Clone, Copy, Default)]
struct PathTail {
    /// The first row's time, s, and heading, deg.
    first: Option<(f64, f64)>,
    /// The last row's time, s, heading, deg, and position x, y, m.
    last: Option<(f64, f64, f64, f64)>,
    dist_m: f64,
    single_track_sum_deg: f64,
    count: usize,
}

impl PathTail {
    fn push(&mut self, r: &TraceRow) {
        if let Some((_, _, x, y)) = self.last {
            self.dist_m += (r.x_m - x).hypot(r.y_m - y);
        } else {
            self.first = Some((r.t_s, r.heading_deg));
        }
        self.single_track_sum_deg += r.single_track_deg;
        self.count += 1;
        self.last = Some((r.t_s, r.heading_deg, r.x_m, r.y_m));
    }

    fn radii(&self, wheelbase_m: f64) -> (Option<f64>, Option<f64>) {
        let (Some((ta, ha)), Some((tb, hb, _, _))) = (self.first, self.last) else {
            return (None, None);
        };
        let dt = tb - ta;
        let dpsi = (hb - ha).to_radians();
        if dt <= 0.0 || self.dist_m < 1e-3 || dpsi.abs() < 1e-6 {
            return (None, None);
        }
        let mean_delta = self.single_track_sum_deg / self.count as f64;
        let tan = mean_delta.to_radians().tan();
        (
            Some(self.dist_m / dpsi.abs()),
            (tan.abs() > 1e-9).then(|| wheelbase_m / tan.abs()),
        )
    }
}

/// What [`SummaryBuilder`] keeps of the row before: time, s, wheel angle, deg, the
/// driver's and the relief's power, W.
#[derive(Debug, Clone, Copy)]
struct Prev {
    t_s: f64,
    wheel_angle_deg: f64,
    driver_power_w: f64,
    relief_power_w: f64,
}

/// A [`Summary`] computed row by row, in one pass over a trace that need not be
/// stored (a run's rows are made from its integrator's states as they are read:
/// [`crate::record::Recording`]). [`summarize`] is this over a slice.
#[derive(Debug, Clone)]
pub struct SummaryBuilder {
    wheelbase_m: f64,
    /// Rows expected in all (the path radius is taken over the last quarter of them).
    rows_expected: usize,
    rows: usize,
    /// The first row's time, s.
    first_t_s: Option<f64>,
    prev: Option<Prev>,
    max_deg: f64,
    min_deg: f64,
    max_cylinder_mm: f64,
    min_cylinder_mm: f64,
    /// Steering commands (lever away from neutral, auxiliary presses), in time order.
    commands: Vec<f64>,
    response_start_deg: Option<f64>,
    response_delay_s: Option<f64>,
    /// The last return to neutral after a turn command, if a centring figure applies.
    last_return_s: Option<f64>,
    first_after_return_deg: Option<f64>,
    /// The last row after the return at which the wheels were still moving: (t, angle).
    moving_until: Option<(f64, f64)>,
    peak_pump_bar: f64,
    peak_aux_bar: f64,
    energy_j: f64,
    relief_heat_j: f64,
    tail: PathTail,
    diagnostics: Vec<String>,
    last_diag: Option<Diagnostics>,
}

impl SummaryBuilder {
    /// A summary of `scenario`'s run of `rows_expected` rows (the run's duration over
    /// its output step, plus the row at t = 0).
    pub fn new(scenario: &Scenario, wheelbase_m: f64, rows_expected: usize) -> Self {
        let is_neutral = |t: &LeverTarget| match t {
            LeverTarget::Position(p) => *p == LeverPosition::Neutral,
            LeverTarget::TravelMm(x) => *x == 0.0,
        };
        // The response is timed from the command that steers: the first 0.5° of motion
        // (from the angle at the first steering command) is credited to the last
        // steering command before it, a lever command away from neutral or an
        // auxiliary press. With the engine off the main lever moves nothing; the
        // auxiliary press that then steers is the one the driver waits on.
        let mut commands: Vec<f64> = scenario
            .lever
            .iter()
            .filter(|e| !is_neutral(&e.target))
            .map(|e| e.t_s)
            .chain(
                scenario
                    .aux
                    .iter()
                    .filter(|a| a.press != AuxPress::None)
                    .map(|a| a.t_s),
            )
            .collect();
        commands.sort_by(f64::total_cmp);
        // The last return to neutral that follows a turn command. Auxiliary steering
        // after it moves the wheels for another reason: no centring figure then.
        let last_return_s = scenario
            .lever
            .iter()
            .enumerate()
            .rev()
            .find(|(i, e)| {
                is_neutral(&e.target) && scenario.lever[..*i].iter().any(|p| !is_neutral(&p.target))
            })
            .map(|(_, e)| e.t_s)
            .filter(|t| scenario.aux.iter().all(|a| a.t_s < *t));
        Self {
            wheelbase_m,
            rows_expected,
            rows: 0,
            first_t_s: None,
            prev: None,
            max_deg: f64::NEG_INFINITY,
            min_deg: f64::INFINITY,
            max_cylinder_mm: f64::MIN,
            min_cylinder_mm: f64::MAX,
            commands,
            response_start_deg: None,
            response_delay_s: None,
            last_return_s,
            first_after_return_deg: None,
            moving_until: None,
            peak_pump_bar: 0.0,
            peak_aux_bar: 0.0,
            energy_j: 0.0,
            relief_heat_j: 0.0,
            tail: PathTail::default(),
            diagnostics: vec![],
            last_diag: None,
        }
    }

    /// The next row (in time order).
    pub fn push(&mut self, r: &TraceRow) {
        let angle = r.wheel_angle_deg;
        self.max_deg = self.max_deg.max(angle);
        self.min_deg = self.min_deg.min(angle);
        self.max_cylinder_mm = self.max_cylinder_mm.max(r.cylinder_position_mm);
        self.min_cylinder_mm = self.min_cylinder_mm.min(r.cylinder_position_mm);
        self.peak_pump_bar = self.peak_pump_bar.max(r.pump_pressure_bar);
        self.peak_aux_bar = self.peak_aux_bar.max(r.aux_pressure_bar);
        if let Some(&first_cmd) = self.commands.first() {
            if self.response_delay_s.is_none() && r.t_s >= first_cmd {
                let start = *self.response_start_deg.get_or_insert(angle);
                if (angle - start).abs() >= MOTION_THRESHOLD_DEG {
                    let cmd = self.commands.iter().rev().find(|&&t| t <= r.t_s);
                    // never found again: the search ends at the first motion
                    self.response_delay_s = Some(cmd.map_or(f64::NAN, |c| r.t_s - c));
                }
            }
        }
        if let Some(t_cmd) = self.last_return_s {
            if r.t_s >= t_cmd {
                match &self.prev {
                    Some(p) if p.t_s >= t_cmd => {
                        let dt = r.t_s - p.t_s;
                        if dt > 0.0 && ((angle - p.wheel_angle_deg) / dt).abs() >= STOPPED_RATE_DEG_S {
                            self.moving_until = Some((r.t_s, angle));
                        }
                    }
                    _ => self.first_after_return_deg = Some(angle),
                }
            }
        }
        if let Some(p) = &self.prev {
            let dt = r.t_s - p.t_s;
            self.energy_j += 0.5 * (p.driver_power_w.max(0.0) + r.driver_power_w.max(0.0)) * dt;
            self.relief_heat_j += 0.5 * (p.relief_power_w + r.relief_power_w) * dt;
        }
        if self.rows >= self.rows_expected * 3 / 4 {
            self.tail.push(r);
        }
        // the latched codes change at few rows: name them only there
        if self.last_diag.as_ref() != Some(&r.diag) {
            self.last_diag = Some(r.diag);
            for name in diag_names(&r.diag) {
                if !self.diagnostics.contains(&name) {
                    self.diagnostics.push(name);
                }
            }
        }
        self.first_t_s.get_or_insert(r.t_s);
        self.prev = Some(Prev {
            t_s: r.t_s,
            wheel_angle_deg: angle,
            driver_power_w: r.driver_power_w,
            relief_power_w: r.relief_power_w,
        });
        self.rows += 1;
    }

    /// The next `n` rows (in time order), row `i` made by `row_at(i)`, when they lie
    /// on one straight line: each field a summary reads is linear in the row's time
    /// from row 0 to row `n − 1` but the driver's power and the diagnostics, which
    /// are the same in all (the rows of one chunk between two of the integrator's
    /// accepted states, [`crate::record`]). As [`SummaryBuilder::push`] of each row,
    /// but computed from the run's two ends and its length, not from each row:
    ///
    /// - the extremes are at an end (a linear interpolation is monotone, in floating
    ///   point too), so they are exactly those of the rows;
    /// - the path in the last quarter is the chord from end to end, the mean
    ///   single-track angle's sum is the arithmetic series', the relief's and the
    ///   driver's energy the trapezoid over the whole run (exact on a line): equal to
    ///   the rows' sums up to their rounding (held to 1e-12 by the tests);
    /// - the stop after the return is decided for the run from its rate, against
    ///   [`STOPPED_RATE_DEG_S`] with a margin of 1e-6 of it that no row's rounding
    ///   reaches; a run whose rate is within it is pushed row by row, as is a run over
    ///   which the response search could end (the start angle not yet taken, or an
    ///   end 0.5° or more from it), the return command falls, or the last quarter
    ///   begins.
    ///
    /// Test `a_straight_run_of_rows_summarises_as_its_rows_do`.
    pub fn push_run(&mut self, n: usize, row_at: impl Fn(usize) -> TraceRow) {
        if n <= 2 {
            (0..n).for_each(|i| self.push(&row_at(i)));
            return;
        }
        let first = row_at(0);
        let last = row_at(n - 1);
        let row_by_row = |b: &mut Self, from: usize| (from..n).for_each(|i| b.push(&row_at(i)));
        let return_inside = self.last_return_s.is_some_and(|t| t > first.t_s && t <= last.t_s);
        let tail_from = self.rows_expected * 3 / 4;
        let tail_begins = self.rows < tail_from && self.rows + n > tail_from;
        self.push(&first);
        // The response search still open over the run: the angle moves monotonically
        // along it, so its distance from the start angle is largest at an end; if both
        // are short of the threshold no row between crosses it.
        let response_open = self.response_delay_s.is_none()
            && self.commands.first().is_some_and(|&c| last.t_s >= c)
            && !self.response_start_deg.is_some_and(|start| {
                (first.wheel_angle_deg - start).abs() < MOTION_THRESHOLD_DEG
                    && (last.wheel_angle_deg - start).abs() < MOTION_THRESHOLD_DEG
            });
        if response_open || return_inside || tail_begins || first.diag != last.diag {
            row_by_row(self, 1);
            return;
        }
        // rows 1 ..= n − 1 and the pair before each, all on the line
        let span_s = last.t_s - first.t_s;
        if self.last_return_s.is_some_and(|t| first.t_s >= t) {
            let rate = ((last.wheel_angle_deg - first.wheel_angle_deg) / span_s).abs();
            if (rate - STOPPED_RATE_DEG_S).abs() <= 1e-6 * STOPPED_RATE_DEG_S || !rate.is_finite() {
                row_by_row(self, 1);
                return;
            }
            if rate > STOPPED_RATE_DEG_S {
                self.moving_until = Some((last.t_s, last.wheel_angle_deg));
            }
        }
        self.max_deg = self.max_deg.max(last.wheel_angle_deg);
        self.min_deg = self.min_deg.min(last.wheel_angle_deg);
        self.max_cylinder_mm = self.max_cylinder_mm.max(last.cylinder_position_mm);
        self.min_cylinder_mm = self.min_cylinder_mm.min(last.cylinder_position_mm);
        self.peak_pump_bar = self.peak_pump_bar.max(last.pump_pressure_bar);
        self.peak_aux_bar = self.peak_aux_bar.max(last.aux_pressure_bar);
        self.energy_j += first.driver_power_w.max(0.0) * span_s;
        self.relief_heat_j += 0.5 * (first.relief_power_w + last.relief_power_w) * span_s;
        if self.rows >= tail_from {
            let t = &mut self.tail;
            t.dist_m += (last.x_m - first.x_m).hypot(last.y_m - first.y_m);
            // Σ over rows 1 ..= n − 1 of a line through rows 0 and n − 1
            let inner = (n - 1) as f64;
            t.single_track_sum_deg += inner * first.single_track_deg
                + (last.single_track_deg - first.single_track_deg) * 0.5 * n as f64;
            t.count += n - 1;
            t.last = Some((last.t_s, last.heading_deg, last.x_m, last.y_m));
        }
        self.prev = Some(Prev {
            t_s: last.t_s,
            wheel_angle_deg: last.wheel_angle_deg,
            driver_power_w: last.driver_power_w,
            relief_power_w: last.relief_power_w,
        });
        self.rows += n - 1;
    }

    /// The largest and smallest cylinder rod positions so far, mm.
    pub fn cylinder_extremes_mm(&self) -> (f64, f64) {
        (self.max_cylinder_mm, self.min_cylinder_mm)
    }

    /// The largest and smallest mean wheel angles so far, deg.
    pub fn wheel_extremes_deg(&self) -> (f64, f64) {
        (self.max_deg, self.min_deg)
    }

    /// The summary of the rows pushed.
    pub fn finish(self) -> Summary {
        let (last_t_s, last_deg) = self.prev.map_or((0.0, 0.0), |p| (p.t_s, p.wheel_angle_deg));
        let (centring_error_deg, return_time_s) = match self.last_return_s {
            None => (None, None),
            Some(t_cmd) => match self.moving_until {
                Some((t, angle)) if last_t_s - t >= 0.2 => (Some(angle), Some(t - t_cmd)),
                // still moving at the end: no stop to report
                Some(_) => (None, None),
                // never moved after the command: it stopped where it was
                None => (self.first_after_return_deg, Some(0.0)),
            },
        };
        let span_s = self.first_t_s.map_or(0.0, |f| last_t_s - f);
        let (path_radius_m, kinematic_radius_m) = if self.rows == self.rows_expected {
            self.tail.radii(self.wheelbase_m)
        } else {
            // fewer rows than announced: the last quarter of those there are is not
            // known in one pass (a caller's mistake; `summarize` always knows)
            (None, None)
        };
        Summary {
            diagnostics: self.diagnostics,
            path_radius_m,
            kinematic_radius_m,
            max_wheel_angle_deg: self.max_deg,
            min_wheel_angle_deg: self.min_deg,
            final_wheel_angle_deg: last_deg,
            response_delay_s: self.response_delay_s.filter(|d| !d.is_nan()),
            centring_error_deg,
            return_time_s,
            peak_pump_pressure_bar: self.peak_pump_bar,
            peak_aux_pressure_bar: self.peak_aux_bar,
            driver_energy_j: self.energy_j,
            relief_heat_j: self.relief_heat_j,
            mean_relief_power_w: if span_s > 0.0 {
                self.relief_heat_j / span_s
            } else {
                0.0
            },
            simulated_s: last_t_s,
        }
    }
}

/// Summarise `rows` (in time order) for `scenario`.
pub fn summarize(scenario: &Scenario, rows: &[TraceRow], wheelbase_m: f64) -> Summary {
    let mut b = SummaryBuilder::new(scenario, wheelbase_m, rows.len());
    for r in rows {
        b.push(r);
    }
    b.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_column_has_a_meaning_and_the_unit_its_name_says() {
        for (name, unit, doc) in COLUMN_DOCS {
            assert!(!doc.is_empty(), "{name} has no description");
            let by_suffix = [
                ("_deg", "deg"),
                ("_mm", "mm"),
                ("_bar", "bar"),
                ("_kmh", "km/h"),
                ("_a", "A"),
                ("_v", "V"),
                ("_w", "W"),
                ("_m", "m"),
                ("_s", "s"),
                ("_on", ""),
            ];
            if let Some((_, want)) = by_suffix.iter().find(|(s, _)| name.ends_with(s)) {
                assert_eq!(unit, *want, "{name}");
            }
        }
    }

    fn scenario(lever: &str) -> Scenario {
        let text =
            format!("name = \"t\"\nduration_s = 4.0\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n{lever}");
        Scenario::parse(&text, "t").unwrap()
    }

    /// A hand-made trace: still until 0.55 s, then 60 °/s up to 30° at 1.05 s, held,
    /// release at 2.0 s, back at 0.2° at 2.5 s (60 °/s), still after.
    fn trace() -> Vec<TraceRow> {
        (0..=4000)
            .map(|i| {
                let t = i as f64 * 0.001;
                let a = if t < 0.55 {
                    0.0
                } else if t < 1.05 {
                    60.0 * (t - 0.55)
                } else if t < 2.0 {
                    30.0
                } else if t < 2.4967 {
                    30.0 - 60.0 * (t - 2.0)
                } else {
                    0.2
                };
                TraceRow {
                    t_s: t,
                    wheel_angle_deg: a,
                    pump_pressure_bar: a,
                    driver_power_w: if t < 0.6 { 1.0 } else { -1.0 },
                    relief_power_w: 50.0 * t,
                    ..Default::default()
                }
            })
            .collect()
    }

    #[test]
    fn a_straight_run_of_rows_summarises_as_its_rows_do() {
        // the hand-made trace on a path in its last quarter, pushed in runs of many
        // lengths that never span one of its kinks or jumps (the motion's start and
        // end, the driver's power turning, the return's start and its stop): every
        // figure as from the rows one by one, the sums to their rounding. The runs
        // cross the first command, the response, the return command and the last
        // quarter's start (pushed row by row there), and include the stop's
        // creep at the threshold rate
        let mut rows = trace();
        for r in &mut rows {
            r.x_m = 2.0 * r.t_s;
            r.y_m = 0.5 * r.t_s;
            r.heading_deg = 10.0 * r.t_s;
            r.single_track_deg = 0.5 * r.wheel_angle_deg;
            r.cylinder_position_mm = -r.wheel_angle_deg;
        }
        // a creep after the stop: exactly 1 °/s from 3.2 s (0.2° to 0.4°), then
        // 2 °/s to 1.0° at 3.5 s; still after it (the stop)
        for r in &mut rows[3200..] {
            r.wheel_angle_deg = match r.t_s {
                t if t < 3.4 => 0.2 + (t - 3.2),
                // row 3700 (3.7 s) is the ramp's last
                t if t < 3.7 + 1e-9 => 0.4 + 2.0 * (t - 3.4),
                _ => 1.0,
            };
            r.single_track_deg = 0.5 * r.wheel_angle_deg;
        }
        let cuts = [550, 600, 1050, 2000, 2497, 3200, 3400, 3701];
        let s = scenario(
            "[[lever]]\nt_s = 0.5\nposition = \"left\"\n[[lever]]\nt_s = 2.0\nposition = \"neutral\"\n",
        );
        let by_row = summarize(&s, &rows, 1.82);
        assert!(by_row.path_radius_m.is_some() && by_row.return_time_s.is_some());
        for pattern in [&[1usize, 7, 50, 3, 120][..], &[2], &[400], &[13, 1]] {
            let mut b = SummaryBuilder::new(&s, 1.82, rows.len());
            let (mut i, mut p) = (0, 0);
            while i < rows.len() {
                let next_cut = cuts.iter().copied().find(|&c| c > i).unwrap_or(rows.len());
                let n = pattern[p % pattern.len()].min(next_cut - i).min(rows.len() - i);
                b.push_run(n, |j| rows[i + j]);
                (i, p) = (i + n, p + 1);
            }
            let by_run = b.finish();
            assert_eq!(
                by_run.differs_from(&by_row, 1e-12),
                None,
                "{pattern:?}: {by_run:?}\n{by_row:?}"
            );
        }
        // and the comparison itself sees a figure that moved
        let moved = Summary {
            relief_heat_j: by_row.relief_heat_j * (1.0 + 1e-9),
            ..by_row.clone()
        };
        assert_eq!(moved.differs_from(&by_row, 1e-12), Some("relief_heat_j"));
    }

    #[test]
    fn summary_of_a_hand_made_trace() {
        let s = scenario(
            "[[lever]]\nt_s = 0.5\nposition = \"left\"\n[[lever]]\nt_s = 2.0\nposition = \"neutral\"\n",
        );
        let sum = summarize(&s, &trace(), 1.82);
        assert_eq!(sum.max_wheel_angle_deg, 30.0);
        assert_eq!(sum.min_wheel_angle_deg, 0.0);
        // 0.5° of motion at 60 °/s after 0.55 s: 0.55 + 0.5/60 − 0.5
        let delay = sum.response_delay_s.unwrap();
        assert!((delay - (0.05 + 0.5 / 60.0)).abs() < 0.0015, "{delay}");
        let ret = sum.return_time_s.unwrap();
        assert!((ret - 0.4967).abs() < 0.0015, "{ret}");
        assert!((sum.centring_error_deg.unwrap() - 0.2).abs() < 0.1);
        assert_eq!(sum.peak_pump_pressure_bar, 30.0);
        assert!(
            (sum.driver_energy_j - 0.6).abs() < 0.002,
            "{}",
            sum.driver_energy_j
        );
        assert_eq!(sum.simulated_s, 4.0);
        // ∫ 50·t dt over 4 s = 25·4² = 400 J (the trapezoid is exact on a ramp).
        assert!((sum.relief_heat_j - 400.0).abs() < 1e-9, "{}", sum.relief_heat_j);
        assert!((sum.mean_relief_power_w - 100.0).abs() < 1e-9);
        assert!(sum.path_radius_m.is_none(), "standstill has no path radius");
    }

    #[test]
    fn radius_of_a_hand_made_circle() {
        // 10 m circle at 2 m/s, wheel angle such that L/tan δ = 10 m
        let delta = (1.82_f64 / 10.0).atan().to_degrees();
        let rows: Vec<TraceRow> = (0..=1000)
            .map(|i| {
                let t = i as f64 * 0.01;
                let psi = 2.0 * t / 10.0;
                TraceRow {
                    t_s: t,
                    x_m: 10.0 * psi.sin(),
                    y_m: 10.0 * (1.0 - psi.cos()),
                    heading_deg: psi.to_degrees(),
                    single_track_deg: delta,
                    ..Default::default()
                }
            })
            .collect();
        let mut tail = PathTail::default();
        rows.iter().for_each(|r| tail.push(r));
        let (path, kin) = tail.radii(1.82);
        assert!((path.unwrap() - 10.0).abs() < 1e-3, "{path:?}");
        assert!((kin.unwrap() - 10.0).abs() < 1e-9);
    }

    #[test]
    fn response_is_timed_from_the_command_that_steers_not_a_dead_lever() {
        // the lever at 0.2 s moves nothing (engine off); the auxiliary press at 0.5 s
        // steers, and the hand-made wheels move 0.5° at 0.55 + 0.5/60 s
        let s = scenario(
            "[[lever]]\nt_s = 0.2\nposition = \"left\"\n[[lever]]\nt_s = 0.3\nposition = \"neutral\"\n\
             [[aux]]\nt_s = 0.5\npress = \"left\"\n[[aux]]\nt_s = 1.0\npress = \"none\"\n",
        );
        let delay = summarize(&s, &trace(), 1.82).response_delay_s.unwrap();
        assert!((delay - (0.05 + 0.5 / 60.0)).abs() < 0.0015, "{delay}");
    }

    #[test]
    fn no_return_command_means_no_centring_figures() {
        let s = scenario("[[lever]]\nt_s = 0.5\nposition = \"left\"\n");
        let sum = summarize(&s, &trace(), 1.82);
        assert!(sum.centring_error_deg.is_none() && sum.return_time_s.is_none());
    }

    #[test]
    fn csv_has_header_and_one_line_per_row() {
        let rows = trace();
        let csv = to_csv(&rows[..3]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 4);
        assert!(lines[0].starts_with("t_s,lever_travel_mm,wheel_angle_deg,wheel_left_deg,wheel_right_deg,cylinder_position_mm,sa_a,sb_a,c1_on,c2_on,pump_pressure_bar,chamber_a_bar,chamber_b_bar,aux_motor_on,speed_kmh,x_m,y_m,heading_deg,driver_power_w"));
        assert_eq!(lines[1].split(',').count(), COLUMNS.len());
        assert!(
            lines[0].ends_with(",warning_on,relief_power_w,was_deg,diag"),
            "{}",
            lines[0]
        );
        assert!(lines[1].ends_with(','), "no codes: an empty diag field");
    }

    #[test]
    fn diag_column_lists_the_codes_and_the_summary_collects_them_in_order() {
        let mut rows = trace();
        let mut d = Diagnostics::default();
        d.insert(91);
        rows[10].diag = d;
        d.insert(81);
        for r in &mut rows[11..] {
            r.diag = d;
        }
        let csv = to_csv(&rows[9..12]);
        let lines: Vec<&str> = csv.lines().collect();
        assert!(lines[1].ends_with(','), "{}", lines[1]);
        assert!(lines[2].ends_with(",E91"), "{}", lines[2]);
        assert!(lines[3].ends_with(",E91;E81"), "{}", lines[3]);
        let s = scenario("[[lever]]\nt_s = 0.5\nposition = \"left\"\n");
        assert_eq!(summarize(&s, &rows, 1.82).diagnostics, ["E91", "E81"]);
    }
}
