//! `sbs faults campaign` and `sbs faults merge` (issue 11): the fault campaign on all
//! cores with a progress bar, its tables and scenario files written whole through
//! [`OutDir`].

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use sbs_campaign::{fmea, Class, Config, Results, Shard};

use crate::exit::input_error;
use crate::output::OutDir;

/// `sbs faults campaign` options.
#[derive(clap::Args)]
pub struct CampaignArgs {
    /// Control variants, comma-separated (built-in circuit names or `ecu`).
    #[arg(
        long,
        value_name = "A,B,…",
        value_delimiter = ',',
        default_value = "fig5-dc,fig6-triplet,fig5-interlocked,ecu"
    )]
    pub control: Vec<String>,
    /// Vehicle file or built-in name; default: the paper's tractor (`mf135`).
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<String>,
    /// Parallel jobs; default: every core. The tables do not depend on it.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only part K of N (1-based): runs i with i mod N = K − 1; join the parts'
    /// folders with `sbs faults merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Output directory (written whole: fmea.csv, fmea.md, plots, scenarios/).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace --out even if it holds files sbs did not write.
    #[arg(long)]
    pub force: bool,
}

/// `sbs faults merge` options.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The parts' folders (each written by `sbs faults campaign --shard K/N`).
    #[arg(required = true, value_name = "DIR")]
    pub parts: Vec<PathBuf>,
    /// Output directory for the joined campaign.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace --out even if it holds files sbs did not write.
    #[arg(long)]
    pub force: bool,
}

fn all_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A vehicle file by its absolute path (the scenario files find it from their own
/// folder); a built-in name as it is.
fn vehicle_name(v: Option<&str>) -> String {
    match v {
        None => "mf135".into(),
        Some(v) if sbs_config::builtin_names().contains(&v) => v.to_string(),
        Some(v) => std::fs::canonicalize(v).map_or(v.to_string(), |p| p.display().to_string()),
    }
}

/// `sbs faults campaign`.
pub fn run(args: CampaignArgs) -> anyhow::Result<()> {
    let out = OutDir::claim(&args.out, args.force)?;
    let jobs = args.jobs.unwrap_or_else(all_cores).max(1);
    let shard = match &args.shard {
        None => Shard::WHOLE,
        Some(s) => Shard::parse(s).map_err(|e| input_error(format!("--shard {e}")))?,
    };
    let mut config = Config::default_on(&vehicle_name(args.vehicle.as_deref()));
    config.controls = args.control.iter().map(|c| c.trim().to_string()).collect();
    config.shard = shard;
    let start = Instant::now();
    let results = run_with_progress(&config, jobs)?;
    let run_s = start.elapsed().as_secs_f64();
    finish(results, out, &format!("in {run_s:.1} s on {jobs} jobs"))
}

/// `sbs faults merge`.
pub fn merge(args: MergeArgs) -> anyhow::Result<()> {
    let out = OutDir::claim(&args.out, args.force)?;
    let mut parts = Vec::new();
    for d in &args.parts {
        let read = |name: &str| -> anyhow::Result<String> {
            let p = d.join(name);
            std::fs::read_to_string(&p).map_err(|e| {
                input_error(format!(
                    "{}: cannot read ({e}); expected a folder `sbs faults campaign` wrote",
                    p.display()
                ))
            })
        };
        let part = fmea::read_part(
            &d.display().to_string(),
            &read("campaign.txt")?,
            &read("runs.csv")?,
        )
        .map_err(|e| input_error(e.to_string()))?;
        parts.push(part);
    }
    let results = sbs_campaign::merge(parts).map_err(|e| input_error(e.to_string()))?;
    finish(results, out, &format!("merged from {} parts", args.parts.len()))
}

fn finish(results: Results, out: OutDir, how: &str) -> anyhow::Result<()> {
    let path = out.path().to_path_buf();
    let files = fmea::files(&results, true).map_err(|e| anyhow::anyhow!("{e}"))?;
    out.write_all(&files, "sbs faults campaign")?;
    println!(
        "{} runs of {} ({how}); shard {}/{}",
        results.rows.len(),
        results.total,
        results.config.shard.index,
        results.config.shard.count
    );
    println!("control\tnone\tdegraded\tlost\thazardous");
    for (c, n) in fmea::counts(&results) {
        println!("{c}\t{}\t{}\t{}\t{}", n[0], n[1], n[2], n[3]);
    }
    let hazardous_ecu: Vec<_> = results
        .rows
        .iter()
        .filter(|r| sbs_sim::runner::is_ecu(&r.spec.control) && r.outcome.class == Class::Hazardous)
        .collect();
    for r in hazardous_ecu {
        println!(
            "  ecu hazardous: {} {} ({})",
            r.spec.mode.as_ref().map_or(String::new(), |m| m.label()),
            r.spec.phase_label(),
            fmea::effect(r)
        );
    }
    println!("{}", Path::new(&path).join("fmea.md").display());
    Ok(())
}

/// Run with a progress bar on a terminal (indicatif, with its ETA) or a plain line
/// every 10 % otherwise. Wall time is read here, for the progress only.
fn run_with_progress(config: &Config, jobs: usize) -> anyhow::Result<Results> {
    let start = Instant::now();
    let tty = std::io::stderr().is_terminal();
    let bar = Mutex::new(None::<indicatif::ProgressBar>);
    let next = Mutex::new(1usize);
    let progress = |done: usize, total: usize| {
        if tty {
            let mut b = bar.lock().unwrap_or_else(|e| e.into_inner());
            let pb = b.get_or_insert_with(|| {
                let pb = indicatif::ProgressBar::new(total as u64);
                if let Ok(style) = indicatif::ProgressStyle::with_template(
                    "campaign {bar:40} {pos}/{len} runs, {elapsed} elapsed, ETA {eta}",
                ) {
                    pb.set_style(style);
                }
                pb
            });
            pb.set_position(done as u64);
            if done == total {
                pb.finish_and_clear();
            }
        } else {
            let mut next = next.lock().unwrap_or_else(|e| e.into_inner());
            if done * 10 >= *next * total {
                while done * 10 >= *next * total {
                    *next += 1;
                }
                eprintln!(
                    "  {done}/{total} runs ({:.0} %), {:.1} s",
                    100.0 * done as f64 / total.max(1) as f64,
                    start.elapsed().as_secs_f64()
                );
            }
        }
    };
    eprintln!(
        "campaign: {} on `{}`, shard {}/{}, {jobs} jobs",
        config.controls.join(", "),
        config.vehicle,
        config.shard.index,
        config.shard.count
    );
    sbs_campaign::run(config, jobs, &progress).map_err(|e| input_error(e.to_string()))
}
