//! `sbs simulate`: run a scenario on the whole system and write the trace, the summary
//! and the plots; with several `--control` values, compare the circuit variants.

use crate::exit::input_error;
use crate::sim_figures;
use anyhow::Context;
use sbs_sim::runner::{prepare, Prepared, RunResult};
use sbs_sim::scenario::{SolverKind, SolverSetting, MAX_SOLVER_RTOL};
use sbs_sim::system::{PlantSolver, Steps};
use sbs_sim::Scenario;
use serde_json::{json, Value as Json};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `sbs simulate`.
#[derive(clap::Args)]
pub struct SimulateArgs {
    /// Scenario: a built-in name (see `sbs scenario list`) or a scenario file.
    #[arg(default_value = "turn-and-return")]
    pub scenario: String,
    /// Vehicle file or built-in name (overrides the scenario's).
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<String>,
    /// Control circuit(s), comma-separated: built-in names, netlist files, or `ecu` for
    /// the software controller (overrides the scenario's). Several values run each and
    /// compare them (e.g. `fig5-dc,ecu`).
    #[arg(long, value_name = "NAME[,NAME...]", value_delimiter = ',')]
    pub control: Vec<String>,
    /// Output directory. It is written whole: a folder an earlier sbs run wrote is
    /// replaced (no stale files stay), a new or empty one is created, one with other
    /// files is refused unless --force.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace --out even if it holds files sbs did not write.
    #[arg(long)]
    pub force: bool,
    /// Output interval of trace.csv, ms (a whole number; the logic step is 1 ms).
    #[arg(long, value_name = "MS", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub output_ms: u32,
    /// Plant integration: `adaptive` (error-controlled steps, the quiet stretches run
    /// ahead of the controller; docs/performance.md) or `fixed` (0.1 ms steps, the
    /// reference the golden figures pin). Overrides the scenario's `solver`; without
    /// either, `adaptive`.
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// Relative tolerance of the adaptive solver (its absolute tolerances scale with
    /// it, `atol_scale` = rtol / 1e-3; steps of at most the 1 ms logic step, or 0.2 s
    /// inside a quiet stretch).
    /// Overrides the scenario's `solver_rtol`; without either, 3e-3.
    #[arg(long, value_name = "RTOL")]
    pub solver_rtol: Option<f64>,
}

/// `--solver`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverArg {
    /// 10 equal plant steps per 1 ms logic step.
    Fixed,
    /// Error-controlled plant steps (Richardson-extrapolated linearly implicit Euler).
    Adaptive,
}

impl SimulateArgs {
    /// The plant solver of a run of `scenario`: the flags where given, else the
    /// scenario file's `solver` and `solver_rtol`, else adaptive at rtol 3e-3. A `--solver-rtol` that is not a tolerance is refused (exit 2),
    /// whichever solver runs.
    pub fn plant_solver(&self, scenario: &Scenario) -> anyhow::Result<PlantSolver> {
        if let Some(rtol) = self.solver_rtol {
            if !(rtol.is_finite() && rtol > 0.0 && rtol <= MAX_SOLVER_RTOL) {
                return Err(input_error(format!(
                    "--solver-rtol: {rtol} is not a tolerance; expected a number > 0 and ≤ {MAX_SOLVER_RTOL}"
                )));
            }
        }
        let flags = SolverSetting {
            kind: self.solver.map(|s| match s {
                SolverArg::Fixed => SolverKind::Fixed,
                SolverArg::Adaptive => SolverKind::Adaptive,
            }),
            rtol: self.solver_rtol,
        };
        Ok(scenario.solver.or(flags).plant_solver())
    }
}

/// A finished run with its timing.
pub struct TimedRun {
    /// What ran.
    pub prepared: Prepared,
    /// Trace and summary.
    pub result: RunResult,
    /// Wall-clock time of the simulation, s (measured here, outside the models).
    pub wall_s: f64,
    /// The step sizes and solver it ran with.
    pub steps: Steps,
}

/// Load a scenario, mapping problems to exit code 2.
pub fn load_scenario(name: &str) -> anyhow::Result<Scenario> {
    Scenario::load(name).map_err(|e| input_error(e.to_string()))
}

/// Resolve one run, mapping problems to exit code 2.
pub fn prepare_run(
    scenario: &Scenario,
    vehicle: Option<&str>,
    control: Option<&str>,
) -> anyhow::Result<Prepared> {
    prepare(scenario, vehicle, control).map_err(|e| input_error(e.to_string()))
}

/// How long a run goes before its progress is shown, s of wall time: a run done
/// sooner (most are: milliseconds) prints nothing, and its `realtime_factor` does
/// not time the terminal.
const PROGRESS_AFTER_S: f64 = 1.0;

/// Run one prepared scenario, with progress on stderr for long runs (every 5 s
/// simulated, once the run has taken [`PROGRESS_AFTER_S`]). A run that diverges is an
/// error (exit 1) naming the scenario, the control and the vehicle.
pub fn run_timed(prepared: Prepared, steps: Steps) -> anyhow::Result<TimedRun> {
    let label = format!("{} / {}", prepared.scenario.name, prepared.scenario.control);
    let duration = prepared.scenario.duration_s;
    let start = Instant::now();
    let result = prepared.run(steps, |t| {
        // the CLI's own clock, outside the model: only whether to print
        if (t.round() as u64).is_multiple_of(5) && start.elapsed().as_secs_f64() >= PROGRESS_AFTER_S {
            eprintln!("  {label}: {t:.0} of {duration:.0} s simulated");
        }
    });
    let wall_s = start.elapsed().as_secs_f64();
    let result = result.with_context(|| {
        format!(
            "{label} on vehicle `{}` ({})",
            prepared.vehicle.name(),
            prepared.scenario.vehicle
        )
    })?;
    Ok(TimedRun {
        prepared,
        result,
        wall_s,
        steps,
    })
}

fn opt(x: Option<f64>) -> Json {
    x.map_or(Json::Null, |v| json!(v))
}

/// The summary object of `summary.json`.
pub fn summary_json(run: &TimedRun) -> Json {
    let s = &run.result.summary;
    let sc = &run.prepared.scenario;
    json!({
        "scenario": sc.name,
        "description": sc.description,
        "control": sc.control,
        "aux_control": sc.aux_control,
        "vehicle": run.prepared.vehicle.name(),
        "max_wheel_angle_deg": s.max_wheel_angle_deg,
        "min_wheel_angle_deg": s.min_wheel_angle_deg,
        "final_wheel_angle_deg": s.final_wheel_angle_deg,
        "response_delay_s": opt(s.response_delay_s),
        "centring_error_deg": opt(s.centring_error_deg),
        "return_time_s": opt(s.return_time_s),
        "peak_pump_pressure_bar": s.peak_pump_pressure_bar,
        "peak_aux_pressure_bar": s.peak_aux_pressure_bar,
        "driver_energy_j": s.driver_energy_j,
        "relief_heat_j": s.relief_heat_j,
        "mean_relief_power_w": s.mean_relief_power_w,
        "path_radius_m": opt(s.path_radius_m),
        "kinematic_radius_m": opt(s.kinematic_radius_m),
        "limit_overshoot_deg": opt(run.result.limit_overshoot_deg),
        "circuit_failed_solves": run.result.solver.failed,
        "circuit_unconverged_solves": run.result.solver.unconverged,
        "diagnostics": s.diagnostics,
        "simulated_s": s.simulated_s,
        "wall_s": run.wall_s,
        "realtime_factor": if run.wall_s > 0.0 { s.simulated_s / run.wall_s } else { f64::INFINITY },
        "logic_step_s": run.steps.logic_s,
        "plant_step_s": match run.steps.solver {
            PlantSolver::Fixed => json!(run.steps.logic_s / run.steps.plant_substeps as f64),
            PlantSolver::Adaptive(_) => Json::Null,
        },
        "solver": run.steps.solver.name(),
        "solver_rtol": match run.steps.solver {
            PlantSolver::Fixed => Json::Null,
            PlantSolver::Adaptive(t) => json!(t.rtol),
        },
        "steps": run.result.integration.steps,
        "rejected_steps": run.result.integration.rejected,
        "plant_evaluations": run.result.integration.plant_evaluations,
        "events": run.result.integration.events,
        "skip_quiet": run.steps.skip_quiet,
        "ticks_skipped": run.result.integration.ticks_skipped,
        "quiet_stretches": run.result.integration.stretches,
        "quiet_stretches_rolled_back": run.result.integration.stretches_rolled_back,
    })
}

/// Files of one run, rendered in memory: (relative path, bytes).
pub fn run_files(run: &TimedRun) -> anyhow::Result<Vec<(PathBuf, Vec<u8>)>> {
    let rows = &run.result.rows;
    let title = format!(
        "{} ({})",
        run.prepared.scenario.name, run.prepared.scenario.control
    );
    let mut files = vec![
        (
            PathBuf::from("trace.csv"),
            sbs_sim::trace::to_csv(rows).into_bytes(),
        ),
        (
            PathBuf::from("summary.json"),
            format!("{:#}\n", summary_json(run)).into_bytes(),
        ),
    ];
    // a figure with no data (the path at standstill) is not written; `run` says so
    let relief_bar = run.prepared.plant.hydraulics.relief_pressure_pa * 1e-5;
    for f in sim_figures::run_figures(&title, &run.prepared.scenario.description, rows, relief_bar) {
        files.push((format!("{}.svg", f.stem).into(), f.plot.to_svg()?.into_bytes()));
        files.push((format!("{}.png", f.stem).into(), f.plot.to_png()?));
    }
    Ok(files)
}

/// The subfolder of each run when several controls are compared: the circuit's name
/// or file stem, with `-2`, `-3`… added where two would share one (e.g. `fig6-triplet`
/// and `circuits/fig6-triplet.toml`), so no run overwrites another's files.
fn control_dirs(controls: &[String]) -> Vec<String> {
    let mut dirs: Vec<String> = vec![];
    for c in controls {
        let stem = Path::new(c)
            .file_stem()
            .map_or(c.to_string(), |s| s.to_string_lossy().into_owned());
        let mut name = stem.clone();
        let mut k = 2;
        while dirs.contains(&name) {
            name = format!("{stem}-{k}");
            k += 1;
        }
        dirs.push(name);
    }
    dirs
}

/// The same control given twice compares a run with itself: refused (exit 2).
fn refuse_repeated_controls(controls: &[String]) -> anyhow::Result<()> {
    for (i, c) in controls.iter().enumerate() {
        if controls[..i].contains(c) {
            return Err(input_error(format!(
                "--control: `{c}` is given twice; expected each circuit once (a run compared with \
                 itself shows nothing)"
            )));
        }
    }
    Ok(())
}

/// `sbs simulate`.
pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let out = crate::output::OutDir::claim(&args.out, args.force)?;
    refuse_repeated_controls(&args.control)?;
    let scenario = load_scenario(&args.scenario)?;
    let controls: Vec<Option<&str>> = if args.control.is_empty() {
        vec![None]
    } else {
        args.control.iter().map(|c| Some(c.as_str())).collect()
    };
    // Check every input before simulating or writing anything.
    let prepared: Vec<Prepared> = controls
        .iter()
        .map(|c| prepare_run(&scenario, args.vehicle.as_deref(), *c))
        .collect::<anyhow::Result<_>>()?;
    // The check before the run (issue 15): a warning, the run still happens. Every
    // prepared run has the same vehicle; only the control differs.
    if let Some(p) = prepared.first() {
        crate::feasibility::warn(&p.vehicle, &p.scenario.vehicle);
    }
    // quiet stretches fast-forwarded with the adaptive solver, not with the fixed one
    let steps = Steps {
        output_every: args.output_ms,
        ..Steps::with_solver(args.plant_solver(&scenario)?)
    };
    let runs: Vec<TimedRun> = prepared
        .into_iter()
        .map(|p| run_timed(p, steps))
        .collect::<anyhow::Result<_>>()?;

    let mut files: Vec<(PathBuf, Vec<u8>)> = vec![];
    if runs.len() == 1 {
        files.extend(run_files(&runs[0])?);
    } else {
        let dirs = control_dirs(&args.control);
        for (r, dir) in runs.iter().zip(&dirs) {
            files.extend(
                run_files(r)?
                    .into_iter()
                    .map(|(p, b)| (Path::new(dir).join(p), b)),
            );
        }
        // labelled by folder, so two files of one circuit name stay apart in the legend
        let traces: Vec<(String, &[sbs_sim::trace::TraceRow])> = runs
            .iter()
            .zip(&dirs)
            .map(|(r, dir)| (dir.clone(), r.result.rows.as_slice()))
            .collect();
        let chart = sim_figures::comparison(&scenario.name, &traces).plot;
        files.push(("comparison.svg".into(), chart.to_svg()?.into_bytes()));
        files.push(("comparison.png".into(), chart.to_png()?));
        let all: Vec<Json> = runs
            .iter()
            .zip(&dirs)
            .map(|(r, dir)| {
                let mut j = summary_json(r);
                j["folder"] = json!(dir);
                j
            })
            .collect();
        files.push((
            "summary.json".into(),
            format!("{:#}\n", Json::Array(all)).into_bytes(),
        ));
    }
    let written = out.write_all(&files, "sbs simulate")?;
    for r in &runs {
        let s = &r.result.summary;
        println!(
            "{} / {}: max {:.2}°, min {:.2}°, final {:.2}°, response {}, centring error {}, peak pump {:.1} bar, {:.0}× real time",
            r.prepared.scenario.name,
            r.prepared.scenario.control,
            s.max_wheel_angle_deg,
            s.min_wheel_angle_deg,
            s.final_wheel_angle_deg,
            s.response_delay_s.map_or("-".into(), |d| format!("{:.3} s", d)),
            s.centring_error_deg.map_or("-".into(), |d| format!("{d:.2}°")),
            s.peak_pump_pressure_bar,
            s.simulated_s / r.wall_s.max(1e-9),
        );
        if let Some(why) = sim_figures::path_skipped(&r.result.rows) {
            println!("  {why}");
        }
    }
    println!("Wrote {written} files under {}", args.out.display());
    Ok(())
}
