//! The fault campaign (issue 11): every fault mode of each control variant, injected
//! in each phase of a standard manoeuvre, simulated on the whole system and compared
//! with the fault-free run; each outcome classified by rules computed from the traces
//! ([`classify`]), with its detection and recovery times; the table as an FMEA
//! ([`fmea`]).
//!
//! Runs go on all cores (rayon); the results are a pure function of the
//! configuration, in a fixed order, so they are the same bit for bit for any number
//! of jobs, and a campaign split into shards ([`Shard`], `--shard K/N`) and merged
//! ([`merge`]) gives the same tables as one run.

pub mod classify;
pub mod fmea;
pub mod spec;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use sbs_sim::runner::{prepare, Prepared};
use sbs_sim::system::Steps;
use sbs_sim::trace::TraceRow;
use sbs_sim::Scenario;

pub use classify::{classify, Class, Outcome, Sample};
pub use spec::{MachineParts, Mode, Phase, RunSpec, DEFAULT_CONTROLS, SPEEDS_KMH};

/// The classifier reads the traces at this interval, logic steps (10 ms: the
/// contactors' and valves' delays are 10–60 ms, the angles move ≤ 0.6° in it).
pub const SAMPLE_EVERY: usize = 10;

/// Why a campaign cannot run or merge. Every variant is a problem with the input.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A control, vehicle or scenario problem (as `sbs simulate` reports it).
    #[error("{0}")]
    Input(String),
    /// The fault-free run of a variant failed.
    #[error("the fault-free run of {control} at {speed_kmh} km/h: {why}")]
    Baseline {
        /// The variant.
        control: String,
        /// Speed, km/h.
        speed_kmh: f64,
        /// What happened.
        why: String,
    },
    /// Parts that do not make one campaign.
    #[error("merge: {0}")]
    Merge(String),
}

/// One part of a campaign: runs with index `i` where `i % count == index - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based part number.
    pub index: usize,
    /// Number of parts.
    pub count: usize,
}

impl Shard {
    /// The whole campaign.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parse `K/N` (1 ≤ K ≤ N).
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}`: expected K/N, e.g. 2/8"))?;
        let (k, n): (usize, usize) = (
            k.trim()
                .parse()
                .map_err(|_| format!("`{s}`: K is not a whole number"))?,
            n.trim()
                .parse()
                .map_err(|_| format!("`{s}`: N is not a whole number"))?,
        );
        if n == 0 || k == 0 || k > n {
            return Err(format!("`{s}`: expected 1 ≤ K ≤ N"));
        }
        Ok(Shard { index: k, count: n })
    }

    /// Whether run `i` is in this part.
    pub fn has(self, i: usize) -> bool {
        i % self.count == self.index - 1
    }
}

/// What a campaign runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Control variants, in table order.
    pub controls: Vec<String>,
    /// Vehicle: built-in name or file.
    pub vehicle: String,
    /// Speeds of the manoeuvre set, km/h.
    pub speeds_kmh: Vec<f64>,
    /// Injection phases.
    pub phases: Vec<Phase>,
    /// Only the modes with these labels (`None`: every mode of each variant).
    pub only: Option<Vec<String>>,
    /// This part.
    pub shard: Shard,
}

impl Config {
    /// The default campaign (issue 11) on `vehicle`.
    pub fn default_on(vehicle: &str) -> Config {
        Config {
            controls: DEFAULT_CONTROLS.iter().map(|s| s.to_string()).collect(),
            vehicle: vehicle.to_string(),
            speeds_kmh: SPEEDS_KMH.to_vec(),
            phases: Phase::ALL.to_vec(),
            only: None,
            shard: Shard::WHOLE,
        }
    }

    /// The manifest line that identifies the campaign a part belongs to (everything
    /// but the shard).
    pub fn identity(&self) -> String {
        format!(
            "controls={};vehicle={};speeds={};phases={};only={}",
            self.controls.join(","),
            self.vehicle,
            self.speeds_kmh
                .iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(","),
            self.phases.iter().map(|p| p.name()).collect::<Vec<_>>().join(","),
            self.only.as_ref().map_or("-".into(), |v| v.join(","))
        )
    }
}

/// One finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Its place in the whole campaign.
    pub index: usize,
    /// What ran.
    pub spec: RunSpec,
    /// The opposite press went left (only for the driver mode).
    pub side_left: bool,
    /// The figures.
    pub outcome: Outcome,
    /// Why the run stopped early, if it did (a divergence, counted hazardous).
    pub note: Option<String>,
}

/// A variant ready to run: its resolved parts and its modes.
struct Variant {
    control: String,
    prepared: Prepared,
    modes: Vec<Mode>,
}

/// A campaign's results: the configuration and its rows in index order.
#[derive(Debug, Clone, PartialEq)]
pub struct Results {
    /// What ran (the shard as run, or [`Shard::WHOLE`] after a merge).
    pub config: Config,
    /// Number of runs in the whole campaign.
    pub total: usize,
    /// The rows of this part, by index.
    pub rows: Vec<Row>,
}

fn base_spec(control: &str, vehicle: &str, speed_kmh: f64) -> RunSpec {
    RunSpec {
        control: control.to_string(),
        vehicle: vehicle.to_string(),
        speed_kmh,
        phase: Phase::Straight,
        mode: None,
    }
}

fn prepare_spec(spec: &RunSpec, side_left: bool) -> Result<Prepared, String> {
    let text = spec.scenario_text(side_left);
    let file = format!("{}.toml", spec.file_stem());
    let s = Scenario::parse(&text, &file).map_err(|e| e.to_string())?;
    prepare(&s, None, None).map_err(|e| e.to_string())
}

/// The run's scenario on `base`'s resolved vehicle and circuits (no file read again).
fn on_base(base: &Prepared, spec: &RunSpec, side_left: bool) -> Result<Prepared, String> {
    let text = spec.scenario_text(side_left);
    let s = Scenario::parse(&text, &format!("{}.toml", spec.file_stem())).map_err(|e| e.to_string())?;
    Ok(Prepared {
        scenario: s,
        vehicle: base.vehicle.clone(),
        main: base.main.clone(),
        aux: base.aux.clone(),
        plant: base.plant.clone(),
    })
}

/// Simulate, returning the trace every [`SAMPLE_EVERY`] steps (and the error that
/// stopped it, with the samples so far).
fn simulate(p: &Prepared) -> Result<Vec<TraceRow>, (String, Vec<TraceRow>)> {
    let mut sys = p
        .system(Steps::default())
        .map_err(|e| (e.to_string(), Vec::new()))?;
    let keep = |rows: Vec<TraceRow>| -> Vec<TraceRow> { rows.into_iter().step_by(SAMPLE_EVERY).collect() };
    // run step by step so that a divergence keeps the samples so far
    let mut rows = Vec::new();
    let steps = (p.scenario.duration_s / Steps::default().logic_s).round() as usize;
    rows.push(sys.row());
    for _ in 0..steps {
        sys.step();
        if let Err(d) = sys.check_sane() {
            rows.push(sys.row());
            return Err((d.to_string(), keep(rows)));
        }
        rows.push(sys.row());
    }
    Ok(keep(rows))
}

/// The classifier's view of a trace.
pub fn samples(rows: &[TraceRow]) -> Vec<Sample> {
    rows.iter()
        .map(|r| Sample {
            t_s: r.t_s,
            wheel_deg: r.wheel_angle_deg,
            warned: r.warning_on || !r.diag.codes().is_empty(),
            aux_on: r.aux_motor_on,
        })
        .collect()
}

fn variants(config: &Config) -> Result<Vec<Variant>, CampaignError> {
    let mut out = Vec::new();
    for control in &config.controls {
        let spec = base_spec(control, &config.vehicle, 0.0);
        let prepared = prepare_spec(&spec, false).map_err(CampaignError::Input)?;
        let sys = prepared
            .system(Steps::default())
            .map_err(|e| CampaignError::Input(e.to_string()))?;
        let m = sys.machine();
        let parts = MachineParts {
            was: m.was.is_some(),
            pressure: m.main_pressure.is_some(),
            p3b: m.photo[sbs_control::PhotoSensor::P3b as usize].is_some(),
        };
        let relay = !sbs_sim::runner::is_ecu(control);
        let mut modes = spec::modes(&prepared.main, &prepared.aux, relay, parts);
        if let Some(only) = &config.only {
            modes.retain(|m| only.contains(&m.label()));
        }
        out.push(Variant {
            control: control.clone(),
            prepared,
            modes,
        });
    }
    Ok(out)
}

/// Every run of the whole campaign in index order: (variant, speed, phase, mode).
/// The driver's opposite press runs in the returning phase only: elsewhere pressing
/// the other switch is an ordinary command, not a misuse (straight ahead it is a
/// right turn), and the fault-free run is no reference for it.
fn enumerate(config: &Config, variants: &[Variant]) -> Vec<(usize, f64, Phase, usize)> {
    let mut v = Vec::new();
    for (vi, var) in variants.iter().enumerate() {
        for &speed in &config.speeds_kmh {
            for &phase in &config.phases {
                for (mi, m) in var.modes.iter().enumerate() {
                    if *m == Mode::OppositePress && phase != Phase::Returning {
                        continue;
                    }
                    v.push((vi, speed, phase, mi));
                }
            }
        }
    }
    v
}

/// Run this part of the campaign on `jobs` threads (0: all cores), calling
/// `progress(done, total)` after each run.
pub fn run(
    config: &Config,
    jobs: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Results, CampaignError> {
    let variants = variants(config)?;
    let all = enumerate(config, &variants);
    let total = all.len();
    let mine: Vec<(usize, (usize, f64, Phase, usize))> = all
        .iter()
        .copied()
        .enumerate()
        .filter(|(i, _)| config.shard.has(*i))
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CampaignError::Input(format!("cannot start {jobs} jobs: {e}")))?;
    // the fault-free runs, one per variant and speed
    let keys: Vec<(usize, f64)> = (0..variants.len())
        .flat_map(|v| config.speeds_kmh.iter().map(move |s| (v, *s)))
        .collect();
    let baselines: Vec<Result<Vec<Sample>, CampaignError>> = pool.install(|| {
        keys.par_iter()
            .map(|&(vi, speed)| {
                let var = &variants[vi];
                let spec = base_spec(&var.control, &config.vehicle, speed);
                let p = on_base(&var.prepared, &spec, false).map_err(CampaignError::Input)?;
                simulate(&p)
                    .map(|r| samples(&r))
                    .map_err(|(why, _)| CampaignError::Baseline {
                        control: var.control.clone(),
                        speed_kmh: speed,
                        why,
                    })
            })
            .collect()
    });
    let mut base: BTreeMap<(usize, u64), Vec<Sample>> = BTreeMap::new();
    for (k, b) in keys.iter().zip(baselines) {
        base.insert((k.0, k.1.to_bits()), b?);
    }
    let done = AtomicUsize::new(0);
    let n_mine = mine.len();
    let rows: Vec<Result<Row, CampaignError>> = pool.install(|| {
        mine.par_iter()
            .map(|&(index, (vi, speed, phase, mi))| {
                let var = &variants[vi];
                let b = &base[&(vi, speed.to_bits())];
                let row = run_one(index, var, config, speed, phase, &var.modes[mi], b);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, n_mine);
                row
            })
            .collect()
    });
    Ok(Results {
        config: config.clone(),
        total,
        rows: rows.into_iter().collect::<Result<Vec<_>, _>>()?,
    })
}

/// Which way the driver's opposite press goes: against the wheels' side in the
/// fault-free run at the injection (left when they are right of centre by more than
/// 0.5°; right otherwise).
fn opposite_left(base: &[Sample], t_s: f64) -> bool {
    base.iter()
        .find(|x| x.t_s >= t_s - 1e-9)
        .is_some_and(|x| x.wheel_deg < -0.5)
}

fn run_one(
    index: usize,
    var: &Variant,
    config: &Config,
    speed_kmh: f64,
    phase: Phase,
    mode: &Mode,
    base: &[Sample],
) -> Result<Row, CampaignError> {
    let spec = RunSpec {
        control: var.control.clone(),
        vehicle: config.vehicle.clone(),
        speed_kmh,
        phase,
        mode: Some(mode.clone()),
    };
    let side_left = *mode == Mode::OppositePress && opposite_left(base, phase.inject_s());
    let p = on_base(&var.prepared, &spec, side_left).map_err(CampaignError::Input)?;
    let lever = spec.lever(side_left);
    let (samples_f, note) = match simulate(&p) {
        Ok(r) => (samples(&r), None),
        Err((why, r)) => (samples(&r), Some(why)),
    };
    let mut outcome = classify(&samples_f, base, &lever, phase.inject_s());
    if note.is_some() {
        // the model left its sane region: counted hazardous (nothing vouches for it)
        outcome.class = Class::Hazardous;
    }
    Ok(Row {
        index,
        spec,
        side_left,
        outcome,
        note,
    })
}

/// The traces of one row's run and its fault-free run (for the worst-case plots).
pub fn traces(row: &Row) -> Result<(Vec<TraceRow>, Vec<TraceRow>), CampaignError> {
    let p = prepare_spec(&row.spec, row.side_left).map_err(CampaignError::Input)?;
    let fault = simulate(&p).unwrap_or_else(|(_, r)| r);
    let mut b = row.spec.clone();
    b.mode = None;
    let pb = on_base(&p, &b, false).map_err(CampaignError::Input)?;
    let base = simulate(&pb).map_err(|(why, _)| CampaignError::Baseline {
        control: row.spec.control.clone(),
        speed_kmh: row.spec.speed_kmh,
        why,
    })?;
    Ok((fault, base))
}

/// Join campaign parts (each read back from its `runs.csv` and manifest) into the
/// whole campaign: they must be parts of one configuration, each index exactly once.
pub fn merge(parts: Vec<Results>) -> Result<Results, CampaignError> {
    let first = parts
        .first()
        .ok_or_else(|| CampaignError::Merge("no parts given".into()))?;
    let (id, total, count) = (first.config.identity(), first.total, first.config.shard.count);
    let mut seen = vec![false; count];
    let mut rows = Vec::new();
    for p in &parts {
        if p.config.identity() != id || p.total != total || p.config.shard.count != count {
            return Err(CampaignError::Merge(format!(
                "part {}/{} is of another campaign ({} runs, {})",
                p.config.shard.index,
                p.config.shard.count,
                p.total,
                p.config.identity()
            )));
        }
        let k = p.config.shard.index - 1;
        if std::mem::replace(&mut seen[k], true) {
            return Err(CampaignError::Merge(format!(
                "part {}/{count} given twice",
                k + 1
            )));
        }
        rows.extend(p.rows.iter().cloned());
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(CampaignError::Merge(format!("part {}/{count} is missing", k + 1)));
    }
    rows.sort_by_key(|r| r.index);
    if rows.len() != total || rows.iter().enumerate().any(|(i, r)| r.index != i) {
        return Err(CampaignError::Merge(format!(
            "the parts hold {} runs of {total}, not each once",
            rows.len()
        )));
    }
    let mut config = first.config.clone();
    config.shard = Shard::WHOLE;
    Ok(Results { config, total, rows })
}
