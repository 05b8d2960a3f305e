//! `sbs`: the steer-by-switch command line.
//!
//! With no arguments it runs the main job on the built-in default vehicle (the paper's
//! Massey-Ferguson 135). Exit codes: 0 success, 1 failure while running, 2 bad input.

mod analysis;
mod campaign_cmd;
mod circuit_cmd;
mod claims;
mod design_cmd;
mod design_section;
mod exit;
mod feasibility;
mod figures;
mod fmu_cmd;
mod hazards_cmd;
mod output;
mod report;
mod serve_cmd;
mod sim_figures;
mod simulate_cmd;
mod tolerance_cmd;

use clap::{Parser, Subcommand};
use sbs_config::Vehicle;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "sbs",
    version,
    about = "steer-by-switch: steering-effort analysis, circuits, hydraulics and simulation of the paper's system",
    long_about = "steer-by-switch: steering-effort analysis, circuits, hydraulics and simulation of the paper's \
                  system.\n\nWith no command, runs the main job on the built-in default vehicle (the paper's \
                  Massey-Ferguson 135): prints the analysis, simulates every built-in scenario and writes the \
                  whole report under out/ (report.html, figures, each scenario's trace and summary)."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// The steering-effort analysis (paper Eqs 1-18): mechanical, power steering, steer-by-switch.
    Analyze {
        /// Vehicle file (TOML) or built-in name; default: the paper's tractor.
        #[arg(long, value_name = "FILE")]
        vehicle: Option<String>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = analysis::Format::Text)]
        format: analysis::Format,
        /// Vary one numeric key: KEY=FROM:TO:COUNT, e.g. axle.load_n=2000:20000:10.
        #[arg(long, value_name = "KEY=FROM:TO:COUNT")]
        sweep: Option<String>,
    },
    /// Vehicle descriptions.
    #[command(subcommand)]
    Vehicle(VehicleCommand),
    /// Figures.
    #[command(subcommand)]
    Plot(PlotCommand),
    /// Relay circuits (the paper's Figs 5-8): check a netlist, trace it with an events file.
    #[command(subcommand)]
    Circuit(circuit_cmd::CircuitCommand),
    /// Simulate a scenario on the whole system (circuit, hydraulics, linkage, vehicle).
    Simulate(simulate_cmd::SimulateArgs),
    /// Size a steer-by-switch system for a vehicle: a complete vehicle file and a design sheet.
    Design(design_cmd::DesignArgs),
    /// Tolerance study: Monte Carlo over the parts' and operating conditions' stated
    /// distributions, as distributions of centring error, limit angle, response and return time.
    Tolerance(tolerance_cmd::ToleranceArgs),
    /// Built-in scenarios.
    #[command(subcommand)]
    Scenario(ScenarioCommand),
    /// Fault modes the model can inject (a scenario's `[[fault]]` entries).
    #[command(subcommand)]
    Faults(FaultsCommand),
    /// Hazard search over driver and environment action sequences (docs/hazards.md).
    #[command(subcommand)]
    Hazards(hazards_cmd::HazardsCommand),
    /// The steering system as an FMI 2.0 co-simulation FMU (docs/fmu.md).
    #[command(subcommand)]
    Fmu(fmu_cmd::FmuCommand),
    /// Drive the simulated tractor live from a browser (http://127.0.0.1:8080), and
    /// optionally from AgOpenGPS over its steer-module UDP protocol (docs/live.md).
    Serve(serve_cmd::ServeArgs),
    /// The full report for a vehicle: analysis, every built-in scenario, circuit variants, standards, design, tolerances (report.html).
    Report {
        /// Vehicle file (TOML) or built-in name; default: the paper's tractor.
        #[arg(long, value_name = "FILE")]
        vehicle: Option<String>,
        /// Output directory: replaced whole (see `sbs simulate --help`).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Replace --out even if it holds files sbs did not write.
        #[arg(long)]
        force: bool,
    },
}

#[derive(Subcommand)]
enum ScenarioCommand {
    /// List the built-in scenarios.
    List,
    /// Check a scenario (built-in name or file) and print it: the file is parsed, its
    /// vehicle and circuits resolved and their roles checked, as `sbs simulate` would.
    Show {
        /// Scenario file, or a built-in name (see `sbs scenario list`).
        #[arg(value_name = "FILE|NAME")]
        scenario: String,
    },
}

#[derive(Subcommand)]
enum FaultsCommand {
    /// Every fault mode: element, kind, its number if any, where it acts, what it means.
    List,
    /// The fault campaign: every fault mode × injection phase × control variant, classified
    /// against the fault-free run, as fmea.csv / fmea.md (docs/faults.md).
    Campaign(campaign_cmd::CampaignArgs),
    /// Join the folders of a campaign's shards into the whole campaign's tables.
    Merge(campaign_cmd::MergeArgs),
}

#[derive(Subcommand)]
enum VehicleCommand {
    /// Print the effective vehicle description as TOML (a valid input file).
    Show {
        /// Vehicle file (TOML) or built-in name; default: the paper's tractor.
        #[arg(long, value_name = "FILE")]
        vehicle: Option<String>,
    },
    /// List the built-in vehicles.
    List,
}

#[derive(Subcommand)]
enum PlotCommand {
    /// The paper's Figures 15-21 redrawn, as SVG and PNG.
    Analysis {
        /// Vehicle file (TOML) or built-in name; default: the paper's tractor.
        #[arg(long, value_name = "FILE")]
        vehicle: Option<String>,
        /// Output directory: replaced whole (see `sbs simulate --help`).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Replace --out even if it holds files sbs did not write.
        #[arg(long)]
        force: bool,
    },
}

fn main() -> ExitCode {
    restore_sigpipe();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(exit::code_for(&e))
        }
    }
}

/// Let a closed pipe end the process quietly (`sbs analyze | head`), as Unix tools do,
/// instead of a panic inside `println!`: Rust's runtime ignores SIGPIPE by default.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any other thread exists; SIG_DFL is a
    // valid disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        None => main_job(),
        Some(Command::Analyze {
            vehicle,
            format,
            sweep,
        }) => analyze_cmd(vehicle.as_deref(), format, sweep.as_deref()),
        Some(Command::Vehicle(VehicleCommand::Show { vehicle })) => {
            print!("{}", load_vehicle(vehicle.as_deref())?.to_toml());
            Ok(())
        }
        Some(Command::Vehicle(VehicleCommand::List)) => {
            for name in sbs_config::builtin_names() {
                println!("{name}\t{}", Vehicle::builtin(name)?.name());
            }
            Ok(())
        }
        Some(Command::Circuit(cmd)) => circuit_cmd::run(cmd),
        Some(Command::Simulate(args)) => simulate_cmd::run(args),
        Some(Command::Serve(args)) => serve_cmd::run(args),
        Some(Command::Design(args)) => design_cmd::run(args),
        Some(Command::Tolerance(args)) => tolerance_cmd::run(args),
        Some(Command::Fmu(cmd)) => fmu_cmd::run(cmd),
        Some(Command::Hazards(cmd)) => hazards_cmd::run(cmd),
        Some(Command::Report { vehicle, out, force }) => {
            let out = output::OutDir::claim(&out, force)?;
            let v = load_vehicle(vehicle.as_deref())?;
            feasibility::warn(&v, vehicle.as_deref().unwrap_or("<built-in default vehicle>"));
            let (path, data) = report::write_report(&v, vehicle.as_deref(), out)?;
            print!("{}", data.terminal_summary());
            println!("Report: {}", path.display());
            Ok(())
        }
        Some(Command::Faults(FaultsCommand::List)) => {
            println!("element\tkind\tparameter\ton\tmeaning");
            for m in sbs_sim::fault::all_modes() {
                let param = if m.parameter.is_empty() { "-" } else { m.parameter };
                println!("{}\t{}\t{param}\t{}\t{}", m.element, m.kind, m.on, m.meaning);
            }
            Ok(())
        }
        Some(Command::Faults(FaultsCommand::Campaign(args))) => campaign_cmd::run(args),
        Some(Command::Faults(FaultsCommand::Merge(args))) => campaign_cmd::merge(args),
        Some(Command::Scenario(ScenarioCommand::List)) => {
            for name in sbs_sim::scenario::builtin_names() {
                let s = sbs_sim::Scenario::load(name)?;
                println!("{name}\t{}", s.description);
            }
            Ok(())
        }
        Some(Command::Scenario(ScenarioCommand::Show { scenario })) => {
            // Checked as `sbs simulate` checks it, before anything is printed.
            let s = simulate_cmd::load_scenario(&scenario)?;
            simulate_cmd::prepare_run(&s, None, None)?;
            let text = match sbs_sim::scenario::BUILTIN_SCENARIOS
                .iter()
                .find(|(n, _)| *n == scenario)
            {
                Some((_, text)) => text.to_string(),
                None => std::fs::read_to_string(&scenario).map_err(|e| {
                    exit::input_error(format!("{scenario}: cannot read the scenario file: {e}"))
                })?,
            };
            print!("{text}");
            Ok(())
        }
        Some(Command::Plot(PlotCommand::Analysis { vehicle, out, force })) => {
            let out = output::OutDir::claim(&out, force)?;
            let v = load_vehicle(vehicle.as_deref())?;
            let a = sbs_core::effort::analyze(&v.core_params());
            analysis::check_finite(&v, &a, vehicle.as_deref().unwrap_or("<built-in default vehicle>"))?;
            for path in write_analysis_figures(&v, out)? {
                println!("{}", path.display());
            }
            Ok(())
        }
    }
}

/// Load `--vehicle` (path or built-in name), or the default vehicle.
fn load_vehicle(arg: Option<&str>) -> anyhow::Result<Vehicle> {
    match arg {
        None => Ok(Vehicle::builtin_default()),
        Some(a) => Vehicle::load(a).map_err(|e| exit::InputError::from(e).into()),
    }
}

fn analyze_cmd(vehicle: Option<&str>, format: analysis::Format, sweep: Option<&str>) -> anyhow::Result<()> {
    use analysis::Format;
    let v = load_vehicle(vehicle)?;
    let origin = vehicle.unwrap_or("<built-in default vehicle>");
    let out = match sweep {
        None => {
            let a = sbs_core::effort::analyze(&v.core_params());
            analysis::check_finite(&v, &a, origin)?;
            match format {
                Format::Text => analysis::text(&v, &a),
                Format::Json => format!("{:#}\n", analysis::json(&v, &a)),
                Format::Csv => analysis::csv(&v, &a),
            }
        }
        Some(arg) => {
            let sweep = analysis::sweep_or_error(arg, &v)?;
            let results = analysis::run_sweep(&v, &sweep);
            analysis::check_sweep_finite(&sweep, &results)?;
            match format {
                Format::Text => analysis::sweep_text(&sweep, &results),
                Format::Json => format!("{:#}\n", analysis::sweep_json(&sweep, &results)),
                Format::Csv => analysis::sweep_csv(&sweep, &results),
            }
        }
    };
    print!("{out}");
    Ok(())
}

/// Render every analysis figure first, then write them all as the folder's content.
fn write_analysis_figures(v: &Vehicle, dir: output::OutDir) -> anyhow::Result<Vec<PathBuf>> {
    let files: Vec<(PathBuf, Vec<u8>)> = figures::rendered_files(v.name(), &v.core_params())?
        .into_iter()
        .map(|(name, bytes)| (PathBuf::from(name), bytes))
        .collect();
    let paths = files.iter().map(|(p, _)| dir.path().join(p)).collect();
    dir.write_all(&files, "the analysis figures")?;
    Ok(paths)
}

/// The main job on the default vehicle: the analysis table, then the report (every
/// built-in scenario, the circuit variants, the figures) under `out/`.
fn main_job() -> anyhow::Result<()> {
    let out = output::OutDir::claim_main_job(Path::new("out"))?;
    let v = Vehicle::builtin_default();
    let a = sbs_core::effort::analyze(&v.core_params());
    print!("{}", analysis::text(&v, &a));
    feasibility::warn(&v, "<built-in default vehicle>");
    println!("\nSimulating the built-in scenarios on {} ...", v.name());
    let (path, data) = report::write_report(&v, None, out)?;
    print!("{}", data.terminal_summary());
    println!(
        "\nReport: {} (figures under out/figures, traces under out/scenarios)",
        path.display()
    );
    Ok(())
}
