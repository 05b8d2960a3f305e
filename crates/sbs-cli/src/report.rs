//! `sbs report` and the main job: the analysis, every built-in scenario and the
//! circuit-variant comparison for one vehicle, in one self-contained HTML page
//! (figures embedded as inline SVG) plus the files behind it.
//!
//! The page holds no time stamps and no wall-clock figures, so the same vehicle gives
//! the same bytes; the run times are in each scenario's `summary.json`.

use crate::analysis;
use crate::claims::{self, angle_at};
use crate::figures;
use crate::output::OutDir;
use crate::sim_figures;
use crate::simulate_cmd::{self, TimedRun};
use anyhow::Context;
use sbs_config::Vehicle;
use sbs_sim::runner::RunResult;
use sbs_sim::scenario::{LeverPosition, LeverTarget};
use sbs_sim::system::Steps;
use sbs_sim::trace::TraceRow;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Circuit variants compared on `turn-and-return`.
pub const VARIANTS: [&str; 4] = ["fig5-dc", "fig6-triplet", "fig6-triplet-ac", "fig5-no-diodes"];

/// Main valve centres compared on `hold` (values of `hydraulics.valve_centre`).
pub const CENTRES: [&str; 3] = ["closed", "tandem", "open"];

/// One valve centre's `hold` run, as the report's table shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct CentreRow {
    /// `hydraulics.valve_centre` value.
    pub centre: &'static str,
    /// Mean relief power over the run, W.
    pub mean_relief_power_w: f64,
    /// Relief heat over the run, J.
    pub relief_heat_j: f64,
    /// Mean main pump pressure over the run, bar.
    pub mean_pump_pressure_bar: f64,
    /// Angle change over the hold (0.3 s after the hold command to the release), deg.
    pub held_drift_deg: f64,
}

/// Run `hold` (already prepared for the vehicle) once per valve centre.
fn centre_rows(hold: &simulate_cmd::TimedRun) -> anyhow::Result<Vec<CentreRow>> {
    let p = &hold.prepared;
    let sc = &p.scenario;
    let t0 = sc.lever.get(1).map_or(1.0, |e| e.t_s) + 0.3;
    let t1 = sc.lever.get(2).map_or(6.5, |e| e.t_s);
    let mut out = vec![];
    for name in CENTRES {
        let mut plant = p.plant.clone();
        plant
            .set_choice("hydraulics.valve_centre", name)
            .map_err(|e| anyhow::anyhow!("hydraulics.valve_centre = {name}: {e:?}"))?;
        let prepared = sbs_sim::runner::Prepared {
            scenario: sc.clone(),
            vehicle: p.vehicle.clone(),
            main: p.main.clone(),
            aux: p.aux.clone(),
            plant,
        };
        let r = simulate_cmd::run_timed(prepared, Steps::default())?.result;
        let rows = &r.rows;
        let mean_p = rows.iter().map(|x| x.pump_pressure_bar).sum::<f64>() / rows.len().max(1) as f64;
        out.push(CentreRow {
            centre: name,
            mean_relief_power_w: r.summary.mean_relief_power_w,
            relief_heat_j: r.summary.relief_heat_j,
            mean_pump_pressure_bar: mean_p,
            held_drift_deg: angle_at(rows, t1) - angle_at(rows, t0),
        });
    }
    Ok(out)
}

/// The valve-centre table (HTML).
fn centres_html(rows: &[CentreRow]) -> String {
    let mut h = String::from(
        "<p>The paper does not say what the main valve connects at neutral; the closed centre is this project's \
         reading (<code>hydraulics.valve_centre</code>, docs/plant.md). The <code>hold</code> scenario run with each \
         centre: with a fixed pump, a closed centre sends all the pump flow over the relief valve whenever the valve is \
         at neutral; a tandem centre unloads the pump and still locks the cylinder; an open centre unloads it and lets \
         the wheels float.</p><table id=centres><tr><th>valve centre</th><th>mean relief power W</th>\
         <th>relief heat J</th><th>mean pump pressure bar</th><th>drift over the hold °</th></tr>",
    );
    for r in rows {
        let _ = write!(
            h,
            "<tr><td>{}</td><td class=n>{:.1}</td><td class=n>{:.0}</td><td class=n>{:.1}</td><td class=n>{:.3}</td></tr>",
            r.centre, r.mean_relief_power_w, r.relief_heat_j, r.mean_pump_pressure_bar, r.held_drift_deg
        );
    }
    h.push_str("</table>");
    h
}

pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Strip the XML prologue so an SVG document can be inlined in HTML.
fn inline_svg(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

/// A figure of the page: the SVG inline, the caption under it.
fn figure_html(id: Option<&str>, svg: &str, caption: &str) -> String {
    let id = id.map_or(String::new(), |i| format!(" id=\"{}\"", esc(i)));
    format!(
        "<figure{id}>{}<figcaption>{}</figcaption></figure>",
        inline_svg(svg),
        esc(caption)
    )
}

/// One row of the relay-vs-ECU table: a scenario under one controller (and vehicle).
pub struct EcuCompareRow {
    scenario: String,
    /// What ran: `fig5-dc`, `ecu`, `ecu + WAS (mf135-was)`.
    label: String,
    /// The run, or why it could not run (the ECU refuses contactor faults).
    run: Result<RunFigures, String>,
}

/// The relay-vs-ECU table's rows, the turn-and-return trace of each controller
/// (label, rows), and the ECU's run of each relay-hazard scenario (scenario,
/// description, rows) for its figure.
type EcuCompare = (
    Vec<EcuCompareRow>,
    Vec<(String, Vec<TraceRow>)>,
    Vec<(String, String, Vec<TraceRow>)>,
);

/// The built-in scenarios of the relay circuits' hazards (docs/simulation.md), drawn
/// under the ECU in the report.
const ECU_HAZARDS: &[&str] = &[
    "supply-interruption",
    "opposite-press-in-return",
    "fault-p3-stuck-closed",
    "p3-blind-mid-turn",
    "p1-blind-to-the-stop",
    "engine-stall-mid-turn",
];

/// The figures of one run the relay-vs-ECU table shows.
struct RunFigures {
    centring_deg: Option<f64>,
    limit_overshoot_deg: Option<f64>,
    /// The furthest angle reached either way, deg (a WAS stops the limit short of
    /// P1's edge, where the overshoot is not defined).
    reach_deg: f64,
    response_s: Option<f64>,
    /// `hold` only: the drift from 0.3 s after the hold command to the release, deg.
    hold_drift_deg: Option<f64>,
    final_deg: f64,
    codes: Vec<String>,
    lamp: bool,
}

fn run_figures(r: &RunResult, scenario: &sbs_sim::Scenario) -> RunFigures {
    let s = &r.summary;
    let hold_drift_deg = (scenario.name == "hold" && scenario.lever.len() >= 3).then(|| {
        let t0 = scenario.lever[1].t_s + 0.3;
        angle_at(&r.rows, scenario.lever[2].t_s) - angle_at(&r.rows, t0)
    });
    RunFigures {
        centring_deg: s.centring_error_deg,
        limit_overshoot_deg: r.limit_overshoot_deg,
        reach_deg: s.max_wheel_angle_deg.max(-s.min_wheel_angle_deg),
        response_s: s.response_delay_s,
        hold_drift_deg,
        final_deg: s.final_wheel_angle_deg,
        codes: s.diagnostics.clone(),
        lamp: r.rows.last().is_some_and(|x| x.warning_on),
    }
}

/// The relay-vs-ECU comparison: every built-in scenario with its own relay circuit,
/// with the ECU on the report's vehicle, and (for the default tractor) with the ECU
/// on `mf135-was`, the same tractor with a wheel-angle sensor.
fn ecu_compare(relay_runs: &[TimedRun], vehicle_arg: Option<&str>) -> anyhow::Result<EcuCompare> {
    let default_vehicle = vehicle_arg.is_none_or(|v| v == sbs_config::DEFAULT_VEHICLE);
    let mut rows = vec![];
    let mut traces = vec![];
    let mut hazards = vec![];
    for relay in relay_runs {
        let sc = &relay.prepared.scenario;
        rows.push(EcuCompareRow {
            scenario: sc.name.clone(),
            label: sc.control.clone(),
            run: Ok(run_figures(&relay.result, sc)),
        });
        if sc.name == "turn-and-return" {
            traces.push((format!("relays ({})", sc.control), relay.result.rows.clone()));
        }
        let base = simulate_cmd::load_scenario(&sc.name)?;
        let mut ecus = vec![("ecu".to_string(), vehicle_arg)];
        if default_vehicle {
            ecus.push(("ecu + WAS (mf135-was)".to_string(), Some("mf135-was")));
        }
        for (label, vehicle) in ecus {
            let run = match sbs_sim::runner::prepare(&base, vehicle, Some(sbs_sim::runner::ECU_CONTROL)) {
                Err(e) => Err(format!("refused: {e}")),
                Ok(p) => {
                    let r = simulate_cmd::run_timed(p, Steps::default())?;
                    if sc.name == "turn-and-return" {
                        traces.push((label.clone(), r.result.rows.clone()));
                    }
                    if label == "ecu" && ECU_HAZARDS.contains(&sc.name.as_str()) {
                        hazards.push((sc.name.clone(), sc.description.clone(), r.result.rows.clone()));
                    }
                    Ok(run_figures(&r.result, &r.prepared.scenario))
                }
            };
            rows.push(EcuCompareRow {
                scenario: sc.name.clone(),
                label,
                run,
            });
        }
    }
    Ok((rows, traces, hazards))
}

fn ecu_compare_html(rows: &[EcuCompareRow]) -> String {
    let mut h = String::from(
        "<table><tr><th>scenario</th><th>control</th><th>centring °</th><th>limit overshoot °</th><th>furthest °</th>\
         <th>response s</th><th>hold drift °</th><th>final °</th><th>codes</th><th>lamp</th></tr>",
    );
    for r in rows {
        let _ = write!(h, "<tr><td>{}</td><td>{}</td>", esc(&r.scenario), esc(&r.label));
        match &r.run {
            Err(why) => {
                let _ = write!(h, "<td colspan=8>{}</td></tr>", esc(why));
            }
            Ok(f) => {
                let _ = write!(
                    h,
                    "<td class=n>{}</td><td class=n>{}</td><td class=n>{:.2}</td><td class=n>{}</td><td class=n>{}</td>\
                     <td class=n>{:.2}</td><td>{}</td><td>{}</td></tr>",
                    fmt_opt(f.centring_deg, 2, ""),
                    fmt_opt(f.limit_overshoot_deg, 2, ""),
                    f.reach_deg,
                    fmt_opt(f.response_s, 3, ""),
                    fmt_opt(f.hold_drift_deg, 3, ""),
                    f.final_deg,
                    esc(&f.codes.join(" ")),
                    if f.lamp { "on" } else { "off" }
                );
            }
        }
    }
    h.push_str(
        "</table><p class=notes>Centring: where the wheels stop after the last return to neutral. Limit overshoot: \
         the run past the angle where P1's (P2's) window begins, “–” when the wheels stop short of it (the WAS anticipates \
         the stop at 60°; see “furthest”). Response: lever command to 0.5° of wheel motion (30 ms of it is the lever's \
         plunger closing the start tongue). Codes and lamp: the ECU's latched diagnostics (docs/ecu.md) and its warning \
         lamp at the end; the relay circuits have neither. The ECU refuses contactor faults (it has no contactors).</p>",
    );
    h
}

fn fmt_opt(x: Option<f64>, digits: usize, unit: &str) -> String {
    x.map_or("–".into(), |v| format!("{v:.digits$}{unit}"))
}

/// Everything the report shows, computed.
pub struct ReportData {
    vehicle_name: String,
    analysis_text: String,
    analysis_html: String,
    /// The analysis figures as (file name, bytes), SVG and PNG.
    figure_files: Vec<(String, Vec<u8>)>,
    /// The analysis figures' captions as (file stem, caption).
    figure_captions: Vec<(String, String)>,
    runs: Vec<TimedRun>,
    variants: Vec<TimedRun>,
    /// `hold` with each main valve centre.
    centres: Vec<CentreRow>,
    /// What `sbs design` would choose for this vehicle (HTML).
    design_html: String,
    /// The feasibility check before the runs (issue 15): the box at the top.
    checked: crate::feasibility::Checked,
    /// The standards table (issue 15).
    standards: Vec<sbs_design::standards::Row>,
    /// The tolerance section (HTML) and its files under `tolerance/`.
    tolerance: (String, crate::tolerance_cmd::Files),
    /// The relay-vs-ECU table and the turn-and-return traces of each controller.
    ecu: EcuCompare,
    /// The reduced fault campaign's section (HTML).
    campaign_html: String,
}

/// Run the analysis, every built-in scenario and the variants for `vehicle`.
pub fn compute(vehicle: &Vehicle, vehicle_arg: Option<&str>) -> anyhow::Result<ReportData> {
    let a = sbs_core::effort::analyze(&vehicle.core_params());
    analysis::check_finite(vehicle, &a, vehicle_arg.unwrap_or("<built-in default vehicle>"))?;
    let figure_files = figures::rendered_files(vehicle.name(), &vehicle.core_params())?;
    let mut prepared = vec![];
    for name in sbs_sim::scenario::builtin_names() {
        let s = simulate_cmd::load_scenario(name)?;
        prepared.push(simulate_cmd::prepare_run(&s, vehicle_arg, None)?);
    }
    let base = simulate_cmd::load_scenario("turn-and-return")?;
    let mut prepared_variants = vec![];
    for c in VARIANTS {
        prepared_variants.push(simulate_cmd::prepare_run(&base, vehicle_arg, Some(c))?);
    }
    let runs: Vec<TimedRun> = prepared
        .into_iter()
        .map(|p| simulate_cmd::run_timed(p, Steps::default()))
        .collect::<anyhow::Result<_>>()?;
    let variants = prepared_variants
        .into_iter()
        .map(|p| simulate_cmd::run_timed(p, Steps::default()))
        .collect::<anyhow::Result<_>>()?;
    let centres = match runs.iter().find(|r| r.prepared.scenario.name == "hold") {
        Some(hold) => centre_rows(hold)?,
        None => vec![],
    };
    let ecu = ecu_compare(&runs, vehicle_arg)?;
    let checked = crate::feasibility::check(vehicle, vehicle_arg.unwrap_or("<built-in default vehicle>"));
    let standards = crate::feasibility::standards_rows(vehicle, &runs);
    Ok(ReportData {
        checked,
        standards,
        vehicle_name: vehicle.name().to_string(),
        analysis_text: analysis::text(vehicle, &a),
        analysis_html: analysis_html(vehicle, &a),
        figure_files,
        figure_captions: figures::analysis_figures(vehicle.name(), &vehicle.core_params())
            .into_iter()
            .map(|f| (f.stem.to_string(), f.caption))
            .collect(),
        runs,
        variants,
        centres,
        design_html: crate::design_section::html(vehicle),
        tolerance: crate::tolerance_cmd::report_section(vehicle, "7. Tolerance study")?,
        ecu,
        campaign_html: crate::campaign_cmd::report_section(vehicle_arg)?,
    })
}

fn analysis_html(v: &Vehicle, a: &sbs_core::effort::EffortAnalysis) -> String {
    let show_paper = analysis::is_paper_vehicle(v);
    let mut notes = vec![];
    let mut h = String::new();
    for (system, title) in analysis::SYSTEMS {
        let _ = write!(
            h,
            "<h3>{}</h3><table><tr><th>quantity</th><th>unit</th><th>computed</th>",
            esc(title)
        );
        if show_paper {
            h.push_str("<th>paper</th><th>deviation</th><th>note</th>");
        }
        h.push_str("</tr>");
        for r in analysis::rows(a).iter().filter(|r| r.system == system) {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td class=n>{}</td>",
                r.quantity,
                esc(r.unit),
                analysis::sig(r.value)
            );
            if show_paper {
                match analysis::paper_cell(show_paper, r, &mut notes) {
                    Some(c) => {
                        let _ = write!(
                            h,
                            "<td class=n>{}</td><td class=n>{:+.2} %</td><td>{}</td>",
                            analysis::sig(c.value),
                            c.deviation_pct,
                            c.note.map_or(String::new(), |i| format!("[{i}]"))
                        );
                    }
                    None => h.push_str("<td>–</td><td></td><td></td>"),
                }
            }
            h.push_str("</tr>");
        }
        h.push_str("</table>");
    }
    if !notes.is_empty() {
        h.push_str("<ol class=notes>");
        for n in notes {
            let _ = write!(h, "<li>{}</li>", esc(n.text()));
        }
        h.push_str("</ol><p>The computations behind each note are in <code>docs/paper-notes.md</code>.</p>");
    }
    h
}

impl ReportData {
    fn run(&self, name: &str) -> Option<&TimedRun> {
        self.runs.iter().find(|r| r.prepared.scenario.name == name)
    }

    /// Rows of the "paper says / simulation shows" table; every outcome sentence is
    /// chosen by the computed result (`claims`).
    fn claims(&self) -> Vec<(String, String)> {
        let mut c: Vec<(String, String)> = vec![];
        let release = |r: &TimedRun| {
            r.prepared
                .scenario
                .lever
                .iter()
                .rev()
                .find(|e| e.target == LeverTarget::Position(LeverPosition::Neutral))
                .map(|e| e.t_s)
        };
        if let Some(r) = self.run("turn-and-return") {
            let s = &r.result.summary;
            c.push((
                "Pressing the button turns the front wheels (DESCRIPTION OF THE MECHANISM).".into(),
                claims::response(s),
            ));
            c.push((
                "P1 and P2 limit the turning of the front wheels (STEERING PROCESS).".into(),
                claims::limit(s, &r.result.rows, release(r)),
            ));
            c.push((
                "Releasing the button returns the wheels automatically to straight (STEERING PROCESS)."
                    .into(),
                claims::automatic_return(s, s.max_wheel_angle_deg > -s.min_wheel_angle_deg),
            ));
        }
        if let (Some(l), Some(r)) = (self.run("turn-and-return"), self.run("right-turn-and-return")) {
            c.push((
                "Right steering is the mirror of left (\"similarly for right steering\").".into(),
                claims::mirror(&l.result.summary, &r.result.summary),
            ));
        }
        if let Some(r) = self.run("hold") {
            let rows = &r.result.rows;
            let t0 = r.prepared.scenario.lever.get(1).map_or(1.0, |e| e.t_s) + 0.3;
            let t1 = r.prepared.scenario.lever.get(2).map_or(6.5, |e| e.t_s);
            let drift = angle_at(rows, t1) - angle_at(rows, t0);
            // The cross-piston leakage the held load drives: k·(p_A − p_B), averaged over the hold.
            let held: Vec<&TraceRow> = rows.iter().filter(|x| x.t_s >= t0 && x.t_s <= t1).collect();
            let dp_bar = held
                .iter()
                .map(|x| x.chamber_a_bar - x.chamber_b_bar)
                .sum::<f64>()
                / held.len().max(1) as f64;
            let h = &r.prepared.plant.hydraulics;
            let q_m3_s = h.cylinder_leakage_m3_per_s_per_pa * dp_bar * 1e5;
            let (cm3_min, mm_s) = (q_m3_s * 6e7, q_m3_s / h.area_a_m2() * 1e3);
            let leak_text = format!(
                "across the piston {dp_bar:.2} bar on average (at standstill the tyre scrub of Eq 1 is friction and \
                 does not push the wheels back), which drives {cm3_min:.3} cm³/min of internal leakage, \
                 {mm_s:.5} mm/s of rod creep; the rest is oil the closed-centre spool's clearances let in"
            );
            c.push((
                "The third step: the staggered stop/start tongues stop the turn and hold the angle (STEERING PROCESS).".into(),
                claims::hold(&r.result.summary, angle_at(rows, t0), t1 - t0, drift, &leak_text),
            ));
        }
        if self.variants.len() == VARIANTS.len() {
            let dc = &self.variants[0].result;
            let max_diff = |other: &RunResult| {
                dc.rows
                    .iter()
                    .zip(&other.rows)
                    .map(|(a, b)| (a.wheel_angle_deg - b.wheel_angle_deg).abs())
                    .fold(0.0, f64::max)
            };
            let (tri, ac, nod) = (
                &self.variants[1].result,
                &self.variants[2].result,
                &self.variants[3].result,
            );
            c.push((
                "Fig 6: triplet switches without diodes work the same, on DC and AC.".into(),
                claims::triplet(max_diff(tri), max_diff(ac), &ac.summary),
            ));
            let after_release = release(&self.variants[3]).unwrap_or(0.0);
            c.push((
                "Diodes d1 and d2 prevent the return of current to the solenoid valve through L1→T1 (STEERING PROCESS).".into(),
                claims::no_diodes(
                    &nod.summary,
                    claims::both_coils_fed_after(&nod.rows, after_release),
                    &dc.summary,
                ),
            ));
        }
        if let Some(r) = self.run("engine-off-aux") {
            let sc = &r.prepared.scenario;
            let before_aux = sc.aux.first().map_or(sc.duration_s, |e| e.t_s);
            let main_only = r
                .result
                .rows
                .iter()
                .filter(|x| x.t_s < before_aux)
                .map(|x| x.wheel_angle_deg.abs())
                .fold(0.0, f64::max);
            c.push((
                "The auxiliary system steers with the engine off (PROTECTION AGAINST FAILURE).".into(),
                claims::engine_off(&r.result.summary, main_only),
            ));
        }
        if let Some(r) = self.run("circle-10kmh") {
            let speed = r.result.rows.last().map_or(0.0, |x| x.speed_kmh);
            c.push((
                "(Vehicle check) A held angle at speed drives a circle of radius wheelbase / tan δ.".into(),
                claims::circle(&r.result.summary, speed),
            ));
        }
        if let Some(r) = self.run("supply-interruption") {
            let set = &r.prepared.scenario.set;
            let off = set.iter().find(|e| e.supply == Some(false)).map(|e| e.t_s);
            let on = off.and_then(|t0| set.iter().find(|e| e.supply == Some(true) && e.t_s > t0));
            let gap_s = off.zip(on).map_or(0.0, |(t0, e)| e.t_s - t0);
            let c1_dropped = r.result.rows.last().is_some_and(|x| !x.c1_on);
            c.push((
                "(Not in the paper) A short supply interruption during the return to straight.".into(),
                claims::supply_interruption(&r.result.summary, gap_s, c1_dropped),
            ));
        }
        if let Some(r) = self.run("fault-c1-welded") {
            let rows = &r.result.rows;
            let sc = &r.prepared.scenario;
            let before_right = sc.lever.get(2).map_or(4.0, |e| e.t_s);
            let last_release = release(r).unwrap_or(sc.duration_s);
            c.push((
                "(Not in the paper) Contactor C1 welds during a left turn.".into(),
                claims::c1_welded(
                    &r.result.summary,
                    angle_at(rows, before_right - 0.01),
                    claims::both_coils_fed_after(rows, last_release),
                ),
            ));
        }
        if let Some(r) = self.run("fault-p3-stuck-closed") {
            c.push((
                "(Not in the paper) The centre sensor P3 is blind (output stuck closed).".into(),
                claims::p3_blind(&r.result.summary),
            ));
        }
        if let Some(r) = self.run("turn-and-return") {
            let a = sbs_core::effort::analyze(&r.prepared.vehicle.core_params());
            c.push((
                "The driver's effort is negligible (Conclusions 2).".into(),
                claims::driver_effort(
                    r.result.summary.driver_energy_j,
                    a.steer_by_switch.driver_work_j,
                    a.mechanical.driver_work_j,
                    r.prepared
                        .vehicle
                        .core_params()
                        .manoeuvre
                        .wheel_angle_rad
                        .to_degrees(),
                ),
            ));
        }
        // On a vehicle whose wheels barely turn (a cylinder too weak for its axle) the
        // claims about limits, returns, holds and faults have nothing to judge.
        if let Some(r) = self.run("turn-and-return") {
            let s = &r.result.summary;
            if let Some(why) = claims::unjudged(s) {
                for (paper, shows) in c.iter_mut().skip(3) {
                    if !paper.starts_with("The driver's effort") {
                        *shows = why.clone();
                    }
                }
            }
        }
        c
    }

    /// The HTML page.
    pub fn html(&self) -> anyhow::Result<String> {
        let mut h = String::new();
        let _ = write!(
            h,
            "<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>steer-by-switch report: {name}</title>\
             <style>body{{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}}\
             table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:3px 8px;text-align:left;vertical-align:top}}\
             td.n{{text-align:right;font-variant-numeric:tabular-nums}}svg{{max-width:100%;height:auto;display:block;margin:1em 0}}\
             .notes{{font-size:90%}}code{{background:#f3f3f3}}tr.differs td{{background:#fff3cf}}\
             figure{{margin:1.5em 0}}figcaption{{font-size:92%;color:#333;max-width:60em}}</style></head><body>\
             <h1>steer-by-switch report</h1><p>Vehicle: <b>{name}</b>. Produced by <code>sbs report</code> \
             (or <code>cargo run --release</code> for the built-in tractor). Every number below is computed by the tool; \
             the scenario files are under <code>scenarios/</code>, the circuits under <code>circuits/</code>.</p>",
            name = esc(&self.vehicle_name)
        );
        h.push_str(&crate::feasibility::findings_html(&self.checked));
        h.push_str("<h2>1. The paper's claims beside the simulation</h2><table><tr><th>the paper says</th><th>the simulation shows</th></tr>");
        for (claim, shows) in self.claims() {
            let _ = write!(h, "<tr><td>{}</td><td>{}</td></tr>", esc(&claim), esc(&shows));
        }
        h.push_str("</table>");

        h.push_str("<h2>2. Steering effort (paper Eqs 1–18)</h2>");
        h.push_str(&self.analysis_html);
        for (name, bytes) in &self.figure_files {
            if let Some(stem) = name.strip_suffix(".svg") {
                let svg = std::str::from_utf8(bytes).context("SVG text")?;
                let caption = self
                    .figure_captions
                    .iter()
                    .find(|(s, _)| s == stem)
                    .map_or("", |(_, c)| c.as_str());
                h.push_str(&figure_html(Some(stem), svg, caption));
            }
        }

        h.push_str("<h2>3. Scenarios</h2><table><tr><th>scenario</th><th>max °</th><th>min °</th><th>final °</th>\
                    <th>response s</th><th>stops after release °</th><th>return s</th><th>peak pump bar</th><th>driver J</th></tr>");
        for r in &self.runs {
            let s = &r.result.summary;
            let _ = write!(
                h,
                "<tr><td><a href=\"#s-{n}\">{n}</a></td><td class=n>{:.2}</td><td class=n>{:.2}</td><td class=n>{:.2}</td>\
                 <td class=n>{}</td><td class=n>{}</td><td class=n>{}</td><td class=n>{:.1}</td><td class=n>{:.3}</td></tr>",
                s.max_wheel_angle_deg,
                s.min_wheel_angle_deg,
                s.final_wheel_angle_deg,
                fmt_opt(s.response_delay_s, 3, ""),
                fmt_opt(s.centring_error_deg, 2, ""),
                fmt_opt(s.return_time_s, 2, ""),
                s.peak_pump_pressure_bar,
                s.driver_energy_j,
                n = esc(&r.prepared.scenario.name)
            );
        }
        h.push_str(
            "</table><p class=notes>“Stops after release”: where the wheels stop after the last lever return to \
             neutral, the centring error when they return to straight, the angle they are left at when they do not \
             (section 1 says which).</p>",
        );
        for r in &self.runs {
            let sc = &r.prepared.scenario;
            let title = format!("{} ({})", sc.name, sc.control);
            let _ = write!(
                h,
                "<h3 id=\"s-{}\">{}</h3><p>{}</p>",
                esc(&sc.name),
                esc(&title),
                esc(&sc.description)
            );
            // every run's wheel-angle panels; the pressures where they tell something
            // (the relief level, the auxiliary pump); the path where the vehicle drives
            let shown = |stem: &str| match stem {
                "wheel-angle" => true,
                "pressures" => sc.name == "engine-off-aux" || sc.name == "turn-and-return",
                "path" => sc.name == "circle-10kmh",
                _ => false,
            };
            let relief_bar = r.prepared.plant.hydraulics.relief_pressure_pa * 1e-5;
            for f in sim_figures::run_figures(&title, &sc.description, &r.result.rows, relief_bar) {
                if shown(f.stem) {
                    h.push_str(&figure_html(None, &f.plot.to_svg()?, &f.caption));
                }
            }
        }

        h.push_str(
            "<h2>4. Circuit variants on turn-and-return</h2><p>Fig 5 (DC, double switches, diodes), Fig 6 (triplet switches, \
             no diodes) on DC and on AC, and Fig 5 without its diodes d1/d2 on the same scenario. ",
        );
        if let Some((_, no_diodes)) = self
            .claims()
            .into_iter()
            .find(|(claim, _)| claim.starts_with("Diodes d1 and d2"))
        {
            h.push_str(&esc(&no_diodes));
        }
        h.push_str("</p>");
        let traces: Vec<(String, &[TraceRow])> = self
            .variants
            .iter()
            .map(|r| (r.prepared.scenario.control.clone(), r.result.rows.as_slice()))
            .collect();
        let cmp = sim_figures::comparison("turn-and-return", &traces);
        h.push_str(&figure_html(Some("variants"), &cmp.plot.to_svg()?, &cmp.caption));
        if !self.centres.is_empty() {
            h.push_str("<h3 id=\"valve-centre\">Valve centre on hold: relief heat</h3>");
            h.push_str(&centres_html(&self.centres));
        }

        h.push_str(
            "<h3 id=\"ecu\">The relay circuits against the software ECU</h3><p>Every built-in scenario with its relay \
             circuit, with the software controller <code>sbs-ecu</code> (<code>control = \"ecu\"</code>, docs/ecu.md) on \
             the same machine, and, for the default tractor, with the ECU on <code>mf135-was</code> (the same tractor with a \
             wheel-angle sensor).</p>",
        );
        h.push_str(&ecu_compare_html(&self.ecu.0));
        if !self.ecu.1.is_empty() {
            let traces: Vec<(String, &[TraceRow])> = self
                .ecu
                .1
                .iter()
                .map(|(l, rows)| (l.clone(), rows.as_slice()))
                .collect();
            let mut cmp = sim_figures::comparison("turn-and-return", &traces);
            cmp.caption =
                "turn-and-return under the relay circuits and the software ECU (without and with a \
                           wheel-angle sensor): wheel angle over time."
                    .to_string();
            h.push_str(&figure_html(
                Some("ecu-compare"),
                &cmp.plot.to_svg()?,
                &cmp.caption,
            ));
        }
        for (name, description, rows) in &self.ecu.2 {
            let f = sim_figures::ecu_run(name, description, rows);
            h.push_str(&figure_html(
                Some(&format!("ecu-{name}")),
                &f.plot.to_svg()?,
                &f.caption,
            ));
        }

        h.push_str(&self.campaign_html);

        h.push_str(&crate::feasibility::standards_html(5, &self.standards));

        h.push_str("<h2>6. Designing the system for this vehicle</h2>");
        h.push_str(&self.design_html);

        h.push_str(&self.tolerance.0);

        let st = Steps::default();
        let _ = write!(
            h,
            "<h2>8. How this was computed</h2><p>Circuit logic step {} ms, plant step {} ms (fixed-step, linearly implicit), output every {} ms. \
             The circuit is solved by nodal analysis; the plant integrates the pump, relief and flow control valves, the 4/3 \
             closed-centre valve, the cylinder and linkage, and the single-track vehicle. Models and their sources: \
             <code>docs/circuits.md</code>, <code>docs/plant.md</code>, <code>docs/simulation.md</code>.</p></body></html>",
            st.logic_s * 1e3,
            st.logic_s * 1e3 / st.plant_substeps as f64,
            st.logic_s * 1e3 * st.output_every as f64
        );
        h.push('\n');
        Ok(h)
    }

    /// Every file of the report, rendered in memory: (path relative to the output
    /// directory, bytes).
    pub fn files(&self) -> anyhow::Result<Vec<(PathBuf, Vec<u8>)>> {
        let mut files = vec![(PathBuf::from("report.html"), self.html()?.into_bytes())];
        for (name, bytes) in &self.figure_files {
            files.push((Path::new("figures").join(name), bytes.clone()));
        }
        files.push(("analysis.txt".into(), self.analysis_text.clone().into_bytes()));
        files.extend(self.tolerance.1.iter().cloned());
        for r in &self.runs {
            let dir = Path::new("scenarios").join(&r.prepared.scenario.name);
            files.extend(
                simulate_cmd::run_files(r)?
                    .into_iter()
                    .map(|(p, b)| (dir.join(p), b)),
            );
        }
        Ok(files)
    }

    /// A few lines for the terminal.
    pub fn terminal_summary(&self) -> String {
        let mut s = String::new();
        for r in &self.runs {
            let x = &r.result.summary;
            let _ = writeln!(
                s,
                "  {:<24} max {:6.2}°  min {:6.2}°  final {:6.2}°  centring {:>7}  {:>6.0}× real time",
                r.prepared.scenario.name,
                x.max_wheel_angle_deg,
                x.min_wheel_angle_deg,
                x.final_wheel_angle_deg,
                fmt_opt(x.centring_error_deg, 2, "°"),
                x.simulated_s / r.wall_s.max(1e-9)
            );
        }
        s
    }
}

/// Compute the report for `vehicle` and write it as the whole content of `dir`; also
/// writes the analysis figures under `dir/figures`. Returns the report's path.
pub fn write_report(
    vehicle: &Vehicle,
    vehicle_arg: Option<&str>,
    dir: OutDir,
) -> anyhow::Result<(PathBuf, ReportData)> {
    let data = compute(vehicle, vehicle_arg)?;
    let files = data.files()?;
    let path = dir.path().join("report.html");
    dir.write_all(&files, "the report")?;
    Ok((path, data))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn valve_centre_table_shows_relief_heat_closed_far_above_tandem() {
        let sc = simulate_cmd::load_scenario("hold").unwrap();
        let hold = simulate_cmd::run_timed(
            simulate_cmd::prepare_run(&sc, None, None).unwrap(),
            Steps::default(),
        )
        .unwrap();
        let rows = centre_rows(&hold).unwrap();
        assert_eq!(rows.iter().map(|r| r.centre).collect::<Vec<_>>(), CENTRES);
        let h = &hold.prepared.plant.hydraulics;
        // Upper bound: all the pump flow over the relief at cracking + override.
        let bound_w = (h.relief_pressure_pa + h.relief_override_pa) * h.pump_flow_m3_per_s;
        let (closed, tandem, open) = (&rows[0], &rows[1], &rows[2]);
        // Closed: at neutral (≈ 8 of the 9 s) all the flow goes over the relief.
        assert!(
            closed.mean_relief_power_w > 0.75 * bound_w && closed.mean_relief_power_w < bound_w,
            "{closed:?} vs {bound_w}"
        );
        // The same figure the summary of the built-in `hold` run reports.
        assert!(
            (closed.relief_heat_j - hold.result.summary.relief_heat_j).abs() < 1e-9 * closed.relief_heat_j
        );
        // Tandem and open unload the pump at neutral; the relief cracks only while the
        // spool is off centre (the ≈ 2.25 L/min the flow control valve does not pass,
        // for the ≈ 1 s of turning and returning): a few per cent of the closed figure.
        for r in [tandem, open] {
            assert!(r.mean_relief_power_w < 0.05 * closed.mean_relief_power_w, "{r:?}");
            assert!(
                r.mean_pump_pressure_bar < 0.2 * closed.mean_pump_pressure_bar,
                "{r:?}"
            );
        }
        assert!(closed.mean_relief_power_w > tandem.mean_relief_power_w);
        // Tandem still locks the cylinder over the hold (as closed does: leakage only).
        assert!(tandem.held_drift_deg.abs() < 0.2, "{tandem:?}");
        let html = centres_html(&rows);
        assert!(html.contains("<table id=centres>"));
        assert_eq!(html.matches("<tr><td>").count(), 3);
        assert!(html.contains(&format!("{:.1}", closed.mean_relief_power_w)));
    }
}
