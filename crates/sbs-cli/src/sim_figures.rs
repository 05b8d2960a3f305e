//! Figures of a simulation run: wheel angle with lever, coil currents and contactor
//! states, pressures, vehicle path, and the comparison of circuit variants. Each comes
//! with the caption the report prints under it: what it shows and what to look for.

use sbs_plot::{Chart, PlotError, Series, Stack};
use sbs_sim::trace::TraceRow;

/// Points per curve at most: the trace is thinned evenly for drawing (the CSV keeps
/// every sample).
const MAX_POINTS: usize = 2000;

/// Lines closer than this everywhere are called identical in a caption, deg.
pub const IDENTICAL_DEG: f64 = 0.01;

/// A path shorter than this has nothing to draw, m.
pub const STILL_PATH_M: f64 = 1e-3;

fn thin(rows: &[TraceRow]) -> impl Iterator<Item = &TraceRow> {
    let every = rows.len().div_ceil(MAX_POINTS).max(1);
    rows.iter()
        .enumerate()
        .filter(move |(i, _)| i % every == 0 || *i + 1 == rows.len())
        .map(|(_, r)| r)
}

fn series(rows: &[TraceRow], f: impl Fn(&TraceRow) -> f64) -> Vec<(f64, f64)> {
    thin(rows).map(|r| (r.t_s, f(r))).collect()
}

/// The largest difference of `f` and `g` over `rows`.
fn max_diff(rows: &[TraceRow], f: impl Fn(&TraceRow) -> f64, g: impl Fn(&TraceRow) -> f64) -> f64 {
    rows.iter().map(|r| (f(r) - g(r)).abs()).fold(0.0, f64::max)
}

/// A drawing: one chart or panels stacked on a shared time axis.
pub enum Plot {
    /// One chart.
    Chart(Chart),
    /// Stacked panels.
    Stack(Stack),
}

impl Plot {
    /// SVG text.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        match self {
            Plot::Chart(c) => c.to_svg(),
            Plot::Stack(s) => s.to_svg(),
        }
    }

    /// PNG bytes.
    pub fn to_png(&self) -> Result<Vec<u8>, PlotError> {
        match self {
            Plot::Chart(c) => c.to_png(),
            Plot::Stack(s) => s.to_png(),
        }
    }

    /// The charts it is made of.
    #[cfg(test)]
    pub fn charts(&self) -> Vec<&Chart> {
        match self {
            Plot::Chart(c) => vec![c],
            Plot::Stack(s) => s.charts.iter().collect(),
        }
    }
}

/// A figure of a run: file stem, drawing, and caption.
pub struct RunFigure {
    /// File name without extension (`wheel-angle`).
    pub stem: &'static str,
    /// The drawing.
    pub plot: Plot,
    /// What it shows and what to look for, one or two sentences.
    pub caption: String,
}

/// Lane height of the on/off states panel: each state gets a lane of this height, its
/// "on" level 0.8 above the lane's floor.
const LANE: f64 = 1.25;

/// Wheel angles, lever travel, coil currents and contactor states against time, four
/// panels sharing the time axis. `description` is the scenario's, for the caption.
pub fn wheel_angle(title: &str, description: &str, rows: &[TraceRow]) -> RunFigure {
    // the three angles coincide with the parallel linkage: drawn widest to narrowest,
    // solid, dashed, dotted, so each stays visible
    let angles = Chart::new(
        format!("{title}: wheel angle"),
        "time [s]",
        "wheel angle [deg] (+ = left)",
    )
    .with(Series::line("mean (single track)", series(rows, |r| r.wheel_angle_deg)).width(5))
    .with(Series::dashed("left wheel", series(rows, |r| r.wheel_left_deg)).width(3))
    .with(Series::dotted("right wheel", series(rows, |r| r.wheel_right_deg)).width(2));
    let lever = Chart::new("driver input", "time [s]", "lever travel [mm] (+ = left)")
        .with(Series::step("lever", series(rows, |r| r.lever_travel_mm)));
    let currents = Chart::new("valve coil currents", "time [s]", "current [A]")
        // S-A wide under a narrow S-B: when both are fed (a fault) both still show
        .with(Series::step("S-A", series(rows, |r| r.sa_a)).width(6))
        .with(Series::step("S-B", series(rows, |r| r.sb_a)).width(2))
        .with(Series::dashed("aux S-A", series(rows, |r| r.aux_sa_a)))
        .with(Series::dashed("aux S-B", series(rows, |r| r.aux_sb_a)));
    // one lane per state, top to bottom in legend order
    let lane = |i: usize, on: fn(&TraceRow) -> bool| {
        let floor = (2 - i) as f64 * LANE;
        series(rows, move |r| floor + if on(r) { 0.8 } else { 0.0 })
    };
    let states = Chart::new(
        "contactors and auxiliary motor",
        "time [s]",
        "state, one lane each (high = on)",
    )
    .without_y_tick_labels()
    .with(Series::step("C1 (top lane)", lane(0, |r| r.c1_on)))
    .with(Series::step("C2 (middle lane)", lane(1, |r| r.c2_on)))
    .with(Series::step(
        "aux motor M (bottom lane)",
        lane(2, |r| r.aux_motor_on),
    ));

    let lr = max_diff(rows, |r| r.wheel_left_deg, |r| r.wheel_right_deg);
    let mean = max_diff(rows, |r| r.wheel_left_deg, |r| r.wheel_angle_deg);
    let wheels = if lr < IDENTICAL_DEG && mean < IDENTICAL_DEG {
        "the mean, left and right wheel angles are identical (parallel linkage): the dashed and dotted lines lie on the solid one"
            .to_string()
    } else {
        format!("the left and right wheels differ by up to {lr:.2}° (the inner wheel turns more)")
    };
    let caption = format!(
        "{description} Top to bottom: the wheel angle ({wheels}); the driver's lever travel; the main valve's coil \
         currents S-A (wide) and S-B (narrow, so both show when they are fed together) and the auxiliary valve's \
         (dashed); the contactors C1, C2 and the auxiliary \
         motor M, each in its own lane (high = on). Read a turn as lever → contactor → coil current → wheel angle; \
         S-A and S-B fed at once is a sneak path or a welded contact holding the valve centred."
    );
    RunFigure {
        stem: "wheel-angle",
        plot: Plot::Stack(Stack::new(vec![angles, lever, currents, states])),
        caption,
    }
}

/// Pump, chamber and auxiliary pressures against time; `relief_bar` is the main relief
/// valve's setting, for the caption.
pub fn pressures(title: &str, rows: &[TraceRow], relief_bar: f64) -> RunFigure {
    let chart = Chart::new(format!("{title}: pressures"), "time [s]", "pressure [bar gauge]")
        .with(Series::line("main pump", series(rows, |r| r.pump_pressure_bar)))
        .with(Series::line("chamber A", series(rows, |r| r.chamber_a_bar)))
        .with(Series::line("chamber B", series(rows, |r| r.chamber_b_bar)))
        .with(Series::dashed(
            "auxiliary pump",
            series(rows, |r| r.aux_pressure_bar),
        ));
    let peak = rows.iter().map(|r| r.pump_pressure_bar).fold(0.0, f64::max);
    let aux = rows.iter().map(|r| r.aux_pressure_bar).fold(0.0, f64::max);
    let main = if peak >= 0.9 * relief_bar {
        format!(
            "The main pump reaches {peak:.0} bar, its relief setting ({relief_bar:.0} bar), whenever the \
             closed-centre valve is shut: its whole flow then crosses the relief valve; while steering it falls to \
             what the load needs."
        )
    } else {
        format!("The main pump stays below its relief setting ({relief_bar:.0} bar): at most {peak:.0} bar.")
    };
    let caption = format!(
        "The main pump line, the cylinder's chambers A and B, and the auxiliary pump line (dashed). {main} The \
         auxiliary pump line peaks at {aux:.0} bar."
    );
    RunFigure {
        stem: "pressures",
        plot: Plot::Chart(chart),
        caption,
    }
}

/// The vehicle's path (rear-axle centre), drawn to scale; `None` when the vehicle did
/// not move (no path to draw).
pub fn path(title: &str, rows: &[TraceRow]) -> Option<RunFigure> {
    let length_m: f64 = rows
        .windows(2)
        .map(|w| (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m))
        .sum();
    // (a NaN length is no path either)
    if length_m.is_nan() || length_m < STILL_PATH_M {
        return None;
    }
    let chart = Chart::new(format!("{title}: vehicle path"), "x [m]", "y [m]")
        .equal_aspect()
        .with(Series::line(
            "rear-axle centre",
            thin(rows).map(|r| (r.x_m, r.y_m)).collect(),
        ));
    Some(RunFigure {
        stem: "path",
        plot: Plot::Chart(chart),
        caption: format!(
            "The rear-axle centre's path over the run ({length_m:.1} m), drawn to scale (equal axes): a held angle \
             at constant speed is a circle of radius wheelbase / tan δ."
        ),
    })
}

/// Why a run has no path figure, for the user; `None` when it has one.
pub fn path_skipped(rows: &[TraceRow]) -> Option<&'static str> {
    path("", rows)
        .is_none()
        .then_some("no path figure: the vehicle did not move (speed 0 for the whole run)")
}

/// How the `i`-th of several possibly coinciding lines is drawn: widest first.
fn layered(i: usize, label: String, points: Vec<(f64, f64)>) -> Series {
    match i % 4 {
        0 => Series::line(label, points).width(6),
        1 => Series::dashed(label, points).width(3),
        2 => Series::dotted(label, points).width(3),
        _ => Series::line(label, points).width(2),
    }
}

/// Wheel angle of several runs on one plot; the caption names the runs whose lines
/// coincide.
pub fn comparison(title: &str, runs: &[(String, &[TraceRow])]) -> RunFigure {
    let mut c = Chart::new(
        format!("{title}: circuit variants"),
        "time [s]",
        "wheel angle [deg] (+ = left)",
    );
    for (i, (name, rows)) in runs.iter().enumerate() {
        c = c.with(layered(i, name.clone(), series(rows, |r| r.wheel_angle_deg)));
    }
    let mut same = vec![];
    for (i, (a, ra)) in runs.iter().enumerate() {
        for (b, rb) in &runs[i + 1..] {
            let d = ra
                .iter()
                .zip(rb.iter())
                .map(|(x, y)| (x.wheel_angle_deg - y.wheel_angle_deg).abs())
                .fold(0.0, f64::max);
            if d < IDENTICAL_DEG && ra.len() == rb.len() {
                same.push(format!("{a} and {b} are identical (at most {d:.4}° apart)"));
            }
        }
    }
    let coincide = if same.is_empty() {
        "No two variants coincide.".to_string()
    } else {
        format!(
            "{}: their lines lie on each other, drawn widest first (solid, dashed, dotted) so each shows.",
            same.join("; ")
        )
    };
    RunFigure {
        stem: "comparison",
        plot: Plot::Chart(c),
        caption: format!(
            "The mean wheel angle of the same scenario on each circuit variant. {coincide} A variant that leaves \
             the others after the release is one whose return fails."
        ),
    }
}

/// The figures of one run: the wheel-angle panels, the pressures, and the path when
/// the vehicle moved.
/// `relief_bar` is the main relief valve's setting.
pub fn run_figures(title: &str, description: &str, rows: &[TraceRow], relief_bar: f64) -> Vec<RunFigure> {
    let mut v = vec![
        wheel_angle(title, description, rows),
        pressures(title, rows, relief_bar),
    ];
    v.extend(path(title, rows));
    v
}

/// The diagnostic codes of a run with the time each first appears in the trace, in the
/// order raised (`E91 at 1.811 s`).
pub fn codes_raised(rows: &[TraceRow]) -> Vec<(u16, f64)> {
    let mut out: Vec<(u16, f64)> = vec![];
    for r in rows {
        for &c in r.diag.codes() {
            if !out.iter().any(|(k, _)| *k == c) {
                out.push((c, r.t_s));
            }
        }
    }
    out
}

/// A run of the software ECU: wheel angle (and the WAS reading when fitted), the coil
/// currents the ECU's drives produce (valve coils, auxiliary coils, the shut-off valves'
/// closure), and the warning lamp, the auxiliary motor and each latched diagnostic
/// code as lanes, the code's lane stepping up when it is latched.
pub fn ecu_run(title: &str, description: &str, rows: &[TraceRow]) -> RunFigure {
    let mut angles = Chart::new(
        format!("{title} (software ECU): wheel angle"),
        "time [s]",
        "wheel angle [deg] (+ = left)",
    )
    .with(Series::line("mean wheel angle", series(rows, |r| r.wheel_angle_deg)).width(3));
    let was = rows.iter().any(|r| r.was_deg.is_some());
    if was {
        let reading: Vec<(f64, f64)> = thin(rows).filter_map(|r| r.was_deg.map(|w| (r.t_s, w))).collect();
        angles = angles.with(Series::dotted("WAS reading", reading));
    }
    let currents = Chart::new("coil currents (the ECU's drives)", "time [s]", "current [A]")
        .with(Series::step("S-A", series(rows, |r| r.sa_a)).width(5))
        .with(Series::step("S-B", series(rows, |r| r.sb_a)).width(2))
        .with(Series::dashed("aux S-A", series(rows, |r| r.aux_sa_a)))
        .with(Series::dashed("aux S-B", series(rows, |r| r.aux_sb_a)))
        .with(Series::dotted("V1 closure (0–1)", series(rows, |r| r.v1_closure)));
    let codes = codes_raised(rows);
    let lanes = 2 + codes.len();
    let lane = |i: usize, on: &dyn Fn(&TraceRow) -> bool| {
        let floor = (lanes - 1 - i) as f64 * LANE;
        series(rows, |r| floor + if on(r) { 0.8 } else { 0.0 })
    };
    let mut states = Chart::new(
        "warning lamp, auxiliary motor, diagnostic codes",
        "time [s]",
        "one lane each (high = on / latched)",
    )
    .without_y_tick_labels()
    .with(Series::step("warning lamp", lane(0, &|r| r.warning_on)))
    .with(Series::step("aux motor M", lane(1, &|r| r.aux_motor_on)));
    for (k, (code, _)) in codes.iter().enumerate() {
        let code = *code;
        states = states.with(Series::step(
            format!("E{code}"),
            lane(2 + k, &move |r| r.diag.codes().contains(&code)),
        ));
    }
    let raised = if codes.is_empty() {
        "No code is latched.".to_string()
    } else {
        format!(
            "Codes latched: {} (docs/ecu.md lists each with its detection time and reaction).",
            codes
                .iter()
                .map(|(c, t)| format!("E{c} at {t:.3} s"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let caption = format!(
        "{description} Under the software ECU. Top to bottom: the wheel angle{}; the coil currents \
         (S-A wide, S-B narrow: they are never high together; aux dashed; V1's closure dotted, 1 = the main \
         lines shut): the power-up self-test's 3 ms pulses in the first 60 ms, the 0.5 A pre-excitation while the \
         lever passes the third step, the peak to 1 A and the 0.625 A hold; the warning lamp, the auxiliary motor and each latched code in its own lane. Look for the \
         wheels ending at centre (or the documented safe state with the lamp on and a code latched) and the \
         step of each code at the moment its fault is detected. {raised}",
        if was { " and the WAS reading (dotted)" } else { "" }
    );
    RunFigure {
        stem: "ecu-run",
        plot: Plot::Stack(Stack::new(vec![angles, currents, states])),
        caption,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(speed: bool) -> Vec<TraceRow> {
        (0..=3000)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let a = (30.0 * t).min(20.0);
                let psi = if speed { 0.5 * t } else { 0.0 };
                TraceRow {
                    t_s: t,
                    wheel_angle_deg: a,
                    wheel_left_deg: a,
                    wheel_right_deg: a,
                    sa_a: 1.3,
                    sb_a: 1.3,
                    aux_sb_a: 1.3,
                    c1_on: t > 1.0,
                    c2_on: t > 1.0,
                    x_m: if speed { 5.0 * psi.sin() } else { 0.0 },
                    y_m: if speed { 5.0 * (1.0 - psi.cos()) } else { 0.0 },
                    ..Default::default()
                }
            })
            .collect()
    }

    fn colour_count(png_bytes: &[u8], c: sbs_plot::RGBColor) -> usize {
        let mut reader = png::Decoder::new(std::io::Cursor::new(png_bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut buf).unwrap();
        buf.chunks(3)
            .filter(|p| p[0] == c.0 && p[1] == c.1 && p[2] == c.2)
            .count()
    }

    #[test]
    fn thinning_keeps_first_and_last_and_bounds_the_count() {
        let rows: Vec<TraceRow> = (0..10_001)
            .map(|i| TraceRow {
                t_s: i as f64,
                ..Default::default()
            })
            .collect();
        let s = series(&rows, |r| r.t_s);
        assert!(s.len() <= MAX_POINTS + 1);
        assert_eq!(s.first().unwrap().0, 0.0);
        assert_eq!(s.last().unwrap().0, 10_000.0);
    }

    #[test]
    fn coinciding_wheel_angle_lines_all_stay_visible_and_the_caption_says_identical() {
        let f = wheel_angle("t", "A test.", &rows(false));
        let Plot::Stack(st) = &f.plot else {
            panic!("panels")
        };
        let png = st.charts[0].to_png().unwrap();
        // the mean, left and right lines are equal: each colour must still show
        for (i, c) in sbs_plot::PALETTE[..3].iter().enumerate() {
            let n = colour_count(&png, *c);
            assert!(n > 300, "series {i} shows {n} pixels of its colour");
        }
        assert!(f.caption.contains("identical"), "{}", f.caption);
        // S-A and S-B fed together (the welded-C1 fault): both coil lines show
        let png = st.charts[2].to_png().unwrap();
        for (i, c) in sbs_plot::PALETTE[..2].iter().enumerate() {
            let n = colour_count(&png, *c);
            assert!(n > 300, "coil {i} shows {n} pixels of its colour");
        }
    }

    #[test]
    fn currents_and_states_are_separate_panels_with_one_unit_each() {
        let f = wheel_angle("t", "A test.", &rows(false));
        let charts = f.plot.charts();
        assert_eq!(charts.len(), 4);
        for c in &charts {
            assert!(!c.y_label.contains(" / "), "one quantity per axis: {}", c.y_label);
        }
        assert_eq!(charts[2].y_label, "current [A]");
        assert!(!charts[3].y_tick_labels, "lanes have no numeric ticks");
    }

    #[test]
    fn every_run_figure_has_few_enough_series_for_distinct_colours_and_a_caption() {
        let r = rows(true);
        let traces = vec![
            ("a".to_string(), r.as_slice()),
            ("b".to_string(), r.as_slice()),
            ("c".to_string(), r.as_slice()),
            ("d".to_string(), r.as_slice()),
        ];
        let mut figs = run_figures("t", "A test.", &r, 130.0);
        figs.push(comparison("t", &traces));
        assert_eq!(figs.len(), 4, "wheel angle, pressures, path, comparison");
        for f in &figs {
            assert!(f.caption.len() > 40, "{}: caption {:?}", f.stem, f.caption);
            for c in f.plot.charts() {
                assert!(
                    c.series.len() <= sbs_plot::DISTINCT_SERIES,
                    "{}: {} has {} series",
                    f.stem,
                    c.title,
                    c.series.len()
                );
            }
        }
    }

    #[test]
    fn a_standstill_run_has_no_path_figure_and_says_why() {
        let r = rows(false);
        assert!(path("t", &r).is_none());
        assert!(run_figures("t", "A test.", &r, 130.0)
            .iter()
            .all(|f| f.stem != "path"));
        assert!(path_skipped(&r).is_some_and(|s| s.contains("did not move")));
        assert!(path_skipped(&rows(true)).is_none());
    }

    #[test]
    fn the_pressures_caption_claims_the_relief_level_only_when_reached() {
        let mut r = rows(false);
        for x in &mut r {
            x.pump_pressure_bar = 132.8;
        }
        assert!(pressures("t", &r, 130.0)
            .caption
            .contains("its relief setting (130 bar), whenever"));
        for x in &mut r {
            x.pump_pressure_bar = 1.1;
        }
        let c = pressures("t", &r, 130.0).caption;
        assert!(c.contains("stays below") && !c.contains("whenever"), "{c}");
    }

    #[test]
    fn the_path_is_drawn_to_scale() {
        let f = path("t", &rows(true)).unwrap();
        let Plot::Chart(c) = &f.plot else {
            panic!("one chart")
        };
        assert!(c.equal_aspect);
    }

    #[test]
    fn the_comparison_caption_names_identical_variants_only() {
        let r = rows(false);
        let mut other = rows(false);
        for x in &mut other {
            x.wheel_angle_deg += 5.0;
        }
        let f = comparison(
            "t",
            &[
                ("fig5-dc".into(), r.as_slice()),
                ("fig6-triplet".into(), r.as_slice()),
                ("odd".into(), other.as_slice()),
            ],
        );
        assert!(
            f.caption.contains("fig5-dc and fig6-triplet are identical"),
            "{}",
            f.caption
        );
        assert!(!f.caption.contains("and odd"), "{}", f.caption);
        let g = comparison(
            "t",
            &[("a".into(), r.as_slice()), ("odd".into(), other.as_slice())],
        );
        assert!(g.caption.contains("No two variants coincide"), "{}", g.caption);
    }

    #[test]
    fn the_ecu_run_figure_marks_each_code_when_it_is_latched() {
        // E91 latched at 1.2 s, E93 at 2.0 s (rows every ms, as the trace records)
        let rows: Vec<TraceRow> = (0..=3000)
            .map(|i| {
                let t = f64::from(i) * 1e-3;
                let mut diag = sbs_sim::trace::TraceRow::default().diag;
                if t >= 1.2 {
                    diag.insert(91);
                }
                if t >= 2.0 {
                    diag.insert(93);
                }
                TraceRow {
                    t_s: t,
                    warning_on: t >= 1.2,
                    diag,
                    ..Default::default()
                }
            })
            .collect();
        let codes = codes_raised(&rows);
        assert_eq!(codes.len(), 2);
        assert_eq!((codes[0].0, codes[1].0), (91, 93));
        assert!((codes[0].1 - 1.2).abs() < 1e-9 && (codes[1].1 - 2.0).abs() < 1e-9);
        let f = ecu_run("t", "A test.", &rows);
        assert!(
            f.caption.contains("E91 at 1.200 s, E93 at 2.000 s"),
            "{}",
            f.caption
        );
        let charts = f.plot.charts();
        assert_eq!(charts.len(), 3);
        // lamp, motor and one lane per code
        let svg = f.plot.to_svg().unwrap();
        assert!(svg.contains("E91") && svg.contains("E93") && svg.contains("warning lamp"));
        // no code: said so
        let quiet: Vec<TraceRow> = rows
            .iter()
            .map(|r| TraceRow {
                diag: Default::default(),
                ..*r
            })
            .collect();
        assert!(ecu_run("t", "", &quiet).caption.contains("No code is latched."));
    }
}
