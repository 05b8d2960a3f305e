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
    /// Injection phases, comma-separated (straight, turning, holding, returning, at-limit).
    #[arg(
        long,
        value_name = "P,…",
        value_delimiter = ',',
        default_value = "straight,turning,holding,returning,at-limit"
    )]
    pub phases: Vec<String>,
    /// Speeds of the manoeuvre set, km/h, comma-separated.
    #[arg(long, value_name = "KMH,…", value_delimiter = ',', default_value = "0,10")]
    pub speeds: Vec<f64>,
    /// Only these modes (their `fault` column spelling, e.g. C1:welded,driver:opposite-press);
    /// default: every mode of each variant.
    #[arg(long, value_name = "MODE,…", value_delimiter = ',')]
    pub faults: Option<Vec<String>>,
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
    config.phases = args
        .phases
        .iter()
        .map(|p| {
            sbs_campaign::Phase::ALL
                .into_iter()
                .find(|x| x.name() == p.trim())
                .ok_or_else(|| input_error(format!("--phases: `{p}` is not a phase; expected straight, turning, holding, returning or at-limit")))
        })
        .collect::<anyhow::Result<_>>()?;
    if let Some(s) = args.speeds.iter().find(|s| !(s.is_finite() && s.abs() <= 60.0)) {
        return Err(input_error(format!(
            "--speeds: {s} km/h; expected a speed within ±60 km/h"
        )));
    }
    config.speeds_kmh = args.speeds.clone();
    if let Some(f) = &args.faults {
        for m in f {
            sbs_campaign::Mode::parse(m).map_err(|e| input_error(format!("--faults: {e}")))?;
        }
        config.only = Some(f.clone());
    }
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

/// The modes of the report's reduced campaign: the four known relay hazards (the
/// opposite press during a return, a welded contactor, a blind P3, a supply dropout)
/// and one or two modes of each other family (contactor, valve coil, sensor, switch
/// tongue, pump, hose, spool), so the section stays a few seconds long even in a
/// debug build (the whole campaign: `sbs faults campaign`).
pub const REPORT_MODES: [&str; 12] = [
    "driver:opposite-press",
    "C1:welded",
    "P3:stuck-closed",
    "supply:drop=0.05",
    "C1:wont-drop-out",
    "SA:coil-open",
    "P3:stuck-open",
    "b1:stuck-closed=2",
    "pump:lost",
    "hose_b:burst",
    "main_valve:stuck-left",
    "aux_relief:stuck-open",
];

/// The report's fault-campaign section (HTML): the reduced campaign of
/// [`REPORT_MODES`] injected during the return at standstill, on Fig 5, Fig 5
/// interlocked and the ECU, on the report's vehicle: the class counts and the FMEA
/// rows.
pub fn report_section(vehicle_arg: Option<&str>) -> anyhow::Result<String> {
    use crate::report::esc;
    let mut config = Config::default_on(&vehicle_name(vehicle_arg));
    config.controls = ["fig5-dc", "fig5-interlocked", "ecu"].map(String::from).to_vec();
    config.speeds_kmh = vec![0.0];
    config.phases = vec![sbs_campaign::Phase::Returning];
    config.only = Some(REPORT_MODES.map(String::from).to_vec());
    let r = sbs_campaign::run(&config, all_cores(), &|_, _| {}).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut h = String::from(
        "<h3 id=\"fault-campaign\">Fault campaign (reduced)</h3><p>Twelve fault modes — the four known relay hazards \
         (the opposite button during a return, a welded contactor, a blind P3, a supply dropout) and one or two of each \
         other family — injected during the automatic return (1.45 s) of the standard manoeuvre at standstill, on Fig 5, \
         Fig 5 interlocked and the software ECU, each classified against its fault-free run by the rules of \
         <code>docs/faults.md</code>. The whole campaign (every mode, five phases, 0 and 10 km/h, four variants) is \
         <code>sbs faults campaign --out DIR</code>.</p>",
    );
    h.push_str(
        "<table><tr><th>control</th><th>none</th><th>degraded</th><th>lost</th><th>hazardous</th></tr>",
    );
    for (c, n) in fmea::counts(&r) {
        h.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&c),
            n[0],
            n[1],
            n[2],
            n[3]
        ));
    }
    h.push_str("</table><table><tr><th>control</th><th>item</th><th>failure mode</th><th>effect</th><th>class</th><th>S</th><th>detection</th><th>D</th><th>O</th><th>AP</th></tr>");
    for row in &r.rows {
        let m = row.spec.mode.as_ref().expect("a campaign row has a mode");
        let el = m.element();
        let o = &row.outcome;
        let (s, d, (occ, _)) = (o.class.severity(), fmea::detection(o), fmea::occurrence(&el));
        h.push_str(&format!(
            "<tr><td>{}</td><td>{} <code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{s}</td><td>{}</td><td>{d}</td><td>{}</td><td>{}</td></tr>",
            esc(&row.spec.control),
            esc(fmea::item_function(&el).0),
            esc(&el),
            esc(&m.kind()),
            esc(&fmea::effect(row)),
            o.class.name(),
            o.detect_ms.map_or("undetected".into(), |ms| format!("after {ms:.0} ms")),
            occ.map_or("n/a".into(), |x| x.to_string()),
            fmea::action_priority(s, occ, d)
        ));
    }
    h.push_str("</table><p>");
    h.push_str(&esc(&fmea::rules_md()));
    h.push_str("</p>");
    Ok(h)
}
