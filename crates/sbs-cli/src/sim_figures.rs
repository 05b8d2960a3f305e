//! Figures of a simulation run: wheel angle with lever and coil states, pressures,
//! vehicle path, and the comparison of circuit variants.

use sbs_plot::{Chart, Series, Stack};
use sbs_sim::trace::TraceRow;

/// Points per curve at most: the trace is thinned evenly for drawing (the CSV keeps
/// every sample).
const MAX_POINTS: usize = 2000;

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

/// Wheel angles, lever travel, coil currents and contactor states against time.
pub fn wheel_angle(title: &str, rows: &[TraceRow]) -> Stack {
    let angles = Chart::new(
        format!("{title}: wheel angle"),
        "time [s]",
        "wheel angle [deg] (+ = left)",
    )
    .with(Series::line(
        "mean (single track)",
        series(rows, |r| r.wheel_angle_deg),
    ))
    .with(Series::line("left wheel", series(rows, |r| r.wheel_left_deg)))
    .with(Series::line("right wheel", series(rows, |r| r.wheel_right_deg)));
    let lever = Chart::new("driver input", "time [s]", "lever travel [mm] (+ = left)")
        .with(Series::step("lever", series(rows, |r| r.lever_travel_mm)));
    let coils = Chart::new("coils and contactors", "time [s]", "current [A] / state [0-1]")
        .with(Series::step("S-A current", series(rows, |r| r.sa_a)))
        .with(Series::step("S-B current", series(rows, |r| r.sb_a)))
        .with(Series::step("C1 on", series(rows, |r| r.c1_on as u8 as f64)))
        .with(Series::step("C2 on", series(rows, |r| r.c2_on as u8 as f64)))
        .with(Series::step("aux S-A", series(rows, |r| r.aux_sa_a)))
        .with(Series::step("aux S-B", series(rows, |r| r.aux_sb_a)))
        .with(Series::step(
            "aux motor M on",
            series(rows, |r| r.aux_motor_on as u8 as f64),
        ));
    Stack::new(vec![angles, lever, coils])
}

/// Pump, chamber and auxiliary pressures against time.
pub fn pressures(title: &str, rows: &[TraceRow]) -> Chart {
    Chart::new(format!("{title}: pressures"), "time [s]", "pressure [bar gauge]")
        .with(Series::line("main pump", series(rows, |r| r.pump_pressure_bar)))
        .with(Series::line("chamber A", series(rows, |r| r.chamber_a_bar)))
        .with(Series::line("chamber B", series(rows, |r| r.chamber_b_bar)))
        .with(Series::line(
            "auxiliary pump",
            series(rows, |r| r.aux_pressure_bar),
        ))
}

/// The vehicle's path (rear-axle centre).
pub fn path(title: &str, rows: &[TraceRow]) -> Chart {
    Chart::new(format!("{title}: vehicle path"), "x [m]", "y [m]").with(Series::line(
        "rear-axle centre",
        thin(rows).map(|r| (r.x_m, r.y_m)).collect(),
    ))
}

/// Wheel angle of several runs on one plot.
pub fn comparison(title: &str, runs: &[(String, &[TraceRow])]) -> Chart {
    let mut c = Chart::new(
        format!("{title}: circuit variants"),
        "time [s]",
        "wheel angle [deg] (+ = left)",
    );
    for (name, rows) in runs {
        c = c.with(Series::line(name.clone(), series(rows, |r| r.wheel_angle_deg)));
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
