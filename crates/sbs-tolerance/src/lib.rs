//! Tolerance study of a steer-by-switch system (issue 15 item 4, `sbs tolerance`).
//!
//! Monte Carlo over the table of distributions in [`spec`] (sensor placement, ring
//! and beam width, the solenoid's release current, spool frequency, supply voltage,
//! oil temperature through viscosity and bulk modulus, friction): each sample is the
//! vehicle with its drawn values, simulated on the whole system in the default
//! manoeuvre, full left and return (`turn-and-return`) and full right and return
//! (`right-turn-and-return`), and measured as the run summary measures it: centring
//! error, limit angle, response delay and return time, on both sides.
//!
//! Sample `k` draws from its own ChaCha8 stream (the study's seed, stream `k`), so
//! its values do not depend on how many jobs run, in which order, or how the study is
//! split into shards; the samples are collected in index order and every figure is a
//! pure function of them. Nothing here reads a clock.

#![warn(missing_docs)]

pub mod figures;
pub mod spec;
pub mod stats;

use rand::rngs::ChaCha8Rng;
use rand::SeedableRng;
use rayon::prelude::*;
use sbs_circuit::netlist::ElementKind;
use sbs_circuit::Netlist;
use sbs_config::Vehicle;
use sbs_sim::roles::{self, Role};
use sbs_sim::runner::{load_circuit, Prepared, DEFAULT_AUX_CIRCUIT};
use sbs_sim::system::{Steps, System};
use sbs_sim::trace::Summary;
use sbs_sim::Scenario;
use serde_json::{json, Value as Json};
use spec::{Spec, BULK_MODULUS_KEY, COIL_RELEASE, OIL_TEMPERATURE, SUPPLY_VOLTAGE, VISCOSITY_KEYS};
use stats::Stats;
use std::fmt::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Samples of `sbs tolerance` unless `--samples` says otherwise.
pub const DEFAULT_SAMPLES: usize = 1000;

/// Seed unless `--seed` says otherwise.
pub const DEFAULT_SEED: u64 = 1;

/// Worst samples written as reproducible files, per ranking.
pub const DEFAULT_WORST: usize = 5;

/// The coil key the release current maps to (the on/off solenoid's release current).
pub const RELEASE_CURRENT_KEY: &str = "hydraulics.coil_release_current_a";
/// The coils' rated current, the release fraction's reference.
pub const RATED_CURRENT_KEY: &str = "hydraulics.coil_rated_current_a";

/// The metrics of a sample: (column name, unit, meaning).
pub const METRICS: [(&str, &str, &str); 8] = [
    (
        "centring_left_deg",
        "deg",
        "wheel angle where the return after the full left turn stops (summary's centring_error_deg)",
    ),
    ("centring_right_deg", "deg", "the same after the full right turn"),
    (
        "limit_left_deg",
        "deg",
        "largest wheel angle of the left turn (stopped by P1)",
    ),
    (
        "limit_right_deg",
        "deg",
        "largest wheel angle of the right turn, by size (stopped by P2)",
    ),
    (
        "response_left_s",
        "s",
        "from the left lever command to 0.5° of wheel motion",
    ),
    ("response_right_s", "s", "the same for the right command"),
    (
        "return_left_s",
        "s",
        "from the lever's return to neutral after the left turn until the wheels stop",
    ),
    ("return_right_s", "s", "the same after the right turn"),
];

/// The two manoeuvres of a sample: (scenario name, lever position), the built-in
/// scenarios of those names re-written for the sampled vehicle.
pub const MANOEUVRES: [(&str, &str); 2] = [("turn-and-return", "left"), ("right-turn-and-return", "right")];

/// Lever command to the side, s (as the built-in `turn-and-return`).
pub const TURN_AT_S: f64 = 0.5;
/// Lever back to neutral, s.
pub const RELEASE_AT_S: f64 = 3.0;
/// Simulated time of each manoeuvre, s.
pub const DURATION_S: f64 = 6.0;

/// Why a study cannot run (all are input problems).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A file or option problem, located.
    #[error("{0}")]
    Input(String),
}

/// Samples `k` with k mod count = index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// Number of shards (1: the whole study).
    pub count: usize,
}

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parse `K/N` (0 ≤ K < N).
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard {s}: expected K/N, e.g. 0/4"))?;
        let (k, n): (usize, usize) = (
            k.trim()
                .parse()
                .map_err(|_| format!("--shard {s}: K is not a whole number"))?,
            n.trim()
                .parse()
                .map_err(|_| format!("--shard {s}: N is not a whole number"))?,
        );
        if n == 0 || k >= n {
            return Err(format!("--shard {s}: expected 0 ≤ K < N"));
        }
        Ok(Shard { index: k, count: n })
    }

    /// Whether sample `k` belongs to this shard.
    pub fn has(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What a study runs.
#[derive(Debug, Clone)]
pub struct Config {
    /// The nominal vehicle.
    pub vehicle: Vehicle,
    /// The main control circuit (built-in name or netlist file).
    pub control: String,
    /// The distributions.
    pub spec: Spec,
    /// Samples of the whole study (a shard runs its share of them).
    pub samples: usize,
    /// Seed of every sample's stream.
    pub seed: u64,
    /// Which samples this run does.
    pub shard: Shard,
    /// Worst samples written per ranking.
    pub worst: usize,
}

/// The parts every sample shares, resolved once.
#[derive(Debug, Clone)]
pub struct Setup {
    main: Netlist,
    aux: Netlist,
    /// The main circuit's supply: element name and nominal voltage, V.
    supply: Option<(String, f64)>,
    /// Nominal value of each entry, in entry order.
    nominal: Vec<f64>,
}

/// One sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Its index in the study (its stream).
    pub index: usize,
    /// The drawn value of each entry of the table, in entry order and unit.
    pub inputs: Vec<f64>,
    /// The metrics in [`METRICS`] order, or why the sample gave none.
    pub outcome: Result<[f64; 8], String>,
}

/// A finished study (or one shard of it).
#[derive(Debug, Clone)]
pub struct Study {
    /// What ran.
    pub config: Config,
    /// Shared parts.
    pub setup: Setup,
    /// The samples, in index order.
    pub samples: Vec<Sample>,
    /// The nominal vehicle's metrics (no value drawn), or why there are none.
    pub nominal: Result<[f64; 8], String>,
}

impl Setup {
    /// The nominal value of each entry of the table, in entry order and unit.
    pub fn nominal(&self) -> &[f64] {
        &self.nominal
    }
}

impl Config {
    /// Resolve the circuits and the nominal values; fails on any input problem.
    pub fn setup(&self) -> Result<Setup, StudyError> {
        let input = |e: String| StudyError::Input(e);
        let main =
            load_circuit(&self.control).map_err(|e| input(format!("--control {}: {e}", self.control)))?;
        roles::check(&main, Role::Main).map_err(|why| input(format!("--control {}: {why}", self.control)))?;
        let aux = load_circuit(DEFAULT_AUX_CIRCUIT).map_err(|e| input(e.to_string()))?;
        let supply = main.elements.iter().find_map(|e| match &e.kind {
            ElementKind::Supply(s) => Some((e.name.clone(), s.voltage_v)),
            _ => None,
        });
        let mut nominal = vec![];
        for e in &self.spec.entries {
            let x = match e.parameter.as_str() {
                SUPPLY_VOLTAGE => match &supply {
                    Some((_, v)) => *v,
                    None => {
                        return Err(input(format!(
                        "the tolerance table varies {SUPPLY_VOLTAGE}, but circuit `{}` has no supply element",
                        self.control
                    )))
                    }
                },
                OIL_TEMPERATURE => self.spec.oil.reference_temperature_c,
                COIL_RELEASE => {
                    self.vehicle.number(RELEASE_CURRENT_KEY) / self.vehicle.number(RATED_CURRENT_KEY)
                }
                key => self.vehicle.number(key),
            };
            nominal.push(x);
        }
        Ok(Setup {
            main,
            aux,
            supply,
            nominal,
        })
    }

    /// The drawn values of sample `index`, in entry order: stream `index` of the seed.
    pub fn draw(&self, setup: &Setup, index: usize) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(index as u64);
        self.spec
            .entries
            .iter()
            .zip(&setup.nominal)
            .map(|(e, &nominal)| e.draw(nominal, &mut rng))
            .collect()
    }

    /// The vehicle of a sample with `inputs`, or why the drawn values are refused
    /// (out of a key's range, failing the plant's cross-field checks).
    pub fn sample_vehicle(&self, setup: &Setup, index: usize, inputs: &[f64]) -> Result<Vehicle, String> {
        let mut values: Vec<(&str, f64)> = vec![];
        let mut set = |key: &'static str, f: &dyn Fn(f64) -> f64, v: &Vehicle| {
            let current = values
                .iter()
                .find(|(k, _)| *k == key)
                .map_or_else(|| v.number(key), |(_, x)| *x);
            let x = f(current);
            match values.iter_mut().find(|(k, _)| *k == key) {
                Some(slot) => slot.1 = x,
                None => values.push((key, x)),
            }
        };
        // direct keys first, then the derived quantities act on the result
        for (e, &x) in self.spec.entries.iter().zip(inputs) {
            if let Some(f) = sbs_config::registry::field(&e.parameter) {
                set(f.key, &|_| x, &self.vehicle);
            }
        }
        for ((e, &x), &nominal) in self.spec.entries.iter().zip(inputs).zip(&setup.nominal) {
            match e.parameter.as_str() {
                COIL_RELEASE => {
                    // release = x·i_rated: the nominal release scaled by x/x_nominal
                    let r = x / nominal;
                    set(RELEASE_CURRENT_KEY, &|c| c * r, &self.vehicle);
                }
                OIL_TEMPERATURE => {
                    let nu = self.spec.oil.viscosity_ratio(x);
                    let beta = self.spec.oil.bulk_modulus_ratio(x);
                    set(BULK_MODULUS_KEY, &|c| c * beta, &self.vehicle);
                    for (key, power) in VISCOSITY_KEYS {
                        set(key, &|c| c * nu.powi(power), &self.vehicle);
                    }
                }
                _ => {}
            }
        }
        let mut v = self.vehicle.clone();
        v.set_numbers(&values, &format!("<tolerance sample {index}>"))
            .map_err(|e| format!("drawn values refused: {e}"))?;
        v.set_text(
            "name",
            &format!(
                "{} (tolerance sample {index}, seed {})",
                self.vehicle.name(),
                self.seed
            ),
        )
        .map_err(|e| e.to_string())?;
        Ok(v)
    }

    /// The supply voltage of a sample, if the table varies it and it differs from
    /// the netlist's.
    fn sample_voltage(&self, setup: &Setup, inputs: &[f64]) -> Option<(String, f64)> {
        let (name, nominal) = setup.supply.as_ref()?;
        let i = self
            .spec
            .entries
            .iter()
            .position(|e| e.parameter == SUPPLY_VOLTAGE)?;
        (inputs[i] != *nominal).then(|| (name.clone(), inputs[i]))
    }

    /// The scenario file of one manoeuvre of a sample (`None`: the nominal run), with
    /// `vehicle = "vehicle.toml"` beside it: `sbs simulate` runs it as the study did.
    pub fn scenario_text(&self, setup: &Setup, manoeuvre: usize, sample: Option<(usize, &[f64])>) -> String {
        let (name, side) = MANOEUVRES[manoeuvre];
        let mut t = String::new();
        match sample {
            Some((index, _)) => {
                let _ = writeln!(
                    t,
                    "# sbs tolerance: sample {index} of seed {seed}, the {name} manoeuvre on the sampled vehicle.\n\
                     # Reproduce from this folder: sbs simulate {name}.toml --out OUT",
                    seed = self.seed
                );
            }
            None => t.push_str("# sbs tolerance: the nominal run\n"),
        }
        // a TOML basic string (escapes as TOML writes them)
        let q = |s: &str| toml_edit::Value::from(s).to_string().trim().to_string();
        let _ = write!(
            t,
            "name = {}\ndescription = {}\nduration_s = {DURATION_S:?}\ncontrol = {}\nvehicle = \"vehicle.toml\"\n\
             speed_kmh = 0.0\nengine = true\n\
             # the study's own integration, so that `sbs simulate` reproduces its figures\n\
             solver = \"fixed\"\n\n[[lever]]\nt_s = {TURN_AT_S:?}\nposition = \"{side}\"\n\n\
             [[lever]]\nt_s = {RELEASE_AT_S:?}\nposition = \"neutral\"\n",
            q(name),
            q(&format!(
                "Lever full {side} at {TURN_AT_S} s, held to the limit, released at {RELEASE_AT_S} s: automatic return to straight."
            )),
            q(&self.control),
        );
        if let Some((element, v)) = sample.and_then(|(_, inputs)| self.sample_voltage(setup, inputs)) {
            let _ = write!(
                t,
                "\n# the drawn supply voltage\n[[fault]]\nt_s = 0.0\nelement = {}\nkind = \"voltage\"\nvoltage_v = {v:?}\n",
                q(&element)
            );
        }
        t
    }

    /// Run both manoeuvres on `vehicle`; `sample` as in [`Config::scenario_text`].
    pub fn measure(
        &self,
        setup: &Setup,
        vehicle: &Vehicle,
        sample: Option<(usize, &[f64])>,
    ) -> Result<[f64; 8], String> {
        let mut summaries = vec![];
        for (m, (name, _)) in MANOEUVRES.iter().enumerate() {
            let text = self.scenario_text(setup, m, sample);
            let scenario = Scenario::parse(&text, "<sbs tolerance>").map_err(|e| format!("internal: {e}"))?;
            let plant = vehicle
                .plant_params()
                .map_err(|e| format!("vehicle refused: {e}"))?;
            let spring = vehicle.core_params().switch_lever.switch_spring_n_per_m;
            let steps = Steps {
                output_every: 1000,
                ..Steps::default()
            };
            System::new(&scenario, &setup.main, &setup.aux, plant.clone(), spring, steps)
                .map_err(|e| format!("system refused: {e}"))?;
            let prepared = Prepared {
                scenario,
                vehicle: vehicle.clone(),
                main: setup.main.clone(),
                aux: setup.aux.clone(),
                plant,
            };
            let run = prepared.run(steps, |_| {}).map_err(|e| format!("{name}: {e}"))?;
            summaries.push(run.summary);
        }
        metrics(&summaries[0], &summaries[1])
    }

    /// Draw and run sample `index`.
    pub fn run_sample(&self, setup: &Setup, index: usize) -> Sample {
        let inputs = self.draw(setup, index);
        let outcome = self
            .sample_vehicle(setup, index, &inputs)
            .and_then(|v| self.measure(setup, &v, Some((index, &inputs))));
        Sample {
            index,
            inputs,
            outcome,
        }
    }

    /// Run this shard's samples on `jobs` threads (0: all cores), calling `progress`
    /// with (done, total) after each sample, and the nominal run.
    pub fn run(&self, jobs: usize, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<Study, StudyError> {
        let setup = self.setup()?;
        let indices: Vec<usize> = (0..self.samples).filter(|&k| self.shard.has(k)).collect();
        let total = indices.len();
        let done = AtomicUsize::new(0);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .map_err(|e| StudyError::Input(format!("cannot start {jobs} jobs: {e}")))?;
        let (samples, nominal) = pool.install(|| {
            rayon::join(
                || {
                    indices
                        .par_iter()
                        .map(|&k| {
                            let s = self.run_sample(&setup, k);
                            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                            s
                        })
                        .collect::<Vec<Sample>>()
                },
                || self.measure(&setup, &self.vehicle, None),
            )
        });
        Ok(Study {
            config: self.clone(),
            setup,
            samples,
            nominal,
        })
    }
}

/// The eight metrics from the left and the right manoeuvre's summaries.
fn metrics(left: &Summary, right: &Summary) -> Result<[f64; 8], String> {
    let need = |x: Option<f64>, what: &str| x.ok_or_else(|| format!("no {what}"));
    Ok([
        need(
            left.centring_error_deg,
            "centring figure after the left turn (the wheels still moved at the end)",
        )?,
        need(
            right.centring_error_deg,
            "centring figure after the right turn (the wheels still moved at the end)",
        )?,
        left.max_wheel_angle_deg,
        -right.min_wheel_angle_deg,
        need(left.response_delay_s, "response to the left command")?,
        need(right.response_delay_s, "response to the right command")?,
        need(left.return_time_s, "return time after the left turn")?,
        need(right.return_time_s, "return time after the right turn")?,
    ])
}

/// How the worst samples are ranked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ranking {
    /// By the larger |centring error| of the two sides.
    Centring,
    /// By the larger limit angle of the two sides.
    Limit,
}

impl Ranking {
    /// Both rankings.
    pub const ALL: [Ranking; 2] = [Ranking::Centring, Ranking::Limit];

    /// Folder and file name part.
    pub fn name(self) -> &'static str {
        match self {
            Ranking::Centring => "centring",
            Ranking::Limit => "limit",
        }
    }

    /// The ranked figure of a sample's metrics.
    pub fn key(self, m: &[f64; 8]) -> f64 {
        match self {
            Ranking::Centring => m[0].abs().max(m[1].abs()),
            Ranking::Limit => m[2].max(m[3]),
        }
    }
}

fn fmt_num(x: f64) -> String {
    format!("{x:?}")
}

impl Study {
    /// The samples that gave metrics.
    pub fn ok(&self) -> impl Iterator<Item = (&Sample, &[f64; 8])> {
        self.samples
            .iter()
            .filter_map(|s| s.outcome.as_ref().ok().map(|m| (s, m)))
    }

    /// The samples that gave none, with why.
    pub fn failed(&self) -> impl Iterator<Item = (&Sample, &str)> {
        self.samples
            .iter()
            .filter_map(|s| s.outcome.as_ref().err().map(|e| (s, e.as_str())))
    }

    /// The figures of metric `i` over the samples that have it.
    pub fn stats(&self, i: usize) -> Option<Stats> {
        let values: Vec<f64> = self.ok().map(|(_, m)| m[i]).collect();
        stats::stats(&values)
    }

    /// The `config.worst` worst samples by `ranking`, worst first (ties by index).
    pub fn worst(&self, ranking: Ranking) -> Vec<&Sample> {
        let mut ok: Vec<(&Sample, f64)> = self.ok().map(|(s, m)| (s, ranking.key(m))).collect();
        ok.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.index.cmp(&b.0.index)));
        ok.into_iter().take(self.config.worst).map(|(s, _)| s).collect()
    }

    /// samples.csv: one row per sample: index, status, every drawn input, every
    /// metric, and why a failed sample gave none. Numbers in Rust's shortest
    /// round-trip form, so the file reads back to the same values.
    pub fn samples_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(vec![]);
        let mut header = vec!["sample".to_string(), "status".into()];
        header.extend(self.config.spec.entries.iter().map(|e| e.parameter.clone()));
        header.extend(METRICS.iter().map(|m| m.0.to_string()));
        header.push("reason".into());
        let _ = w.write_record(&header);
        for s in &self.samples {
            let mut row = vec![s.index.to_string()];
            row.push(if s.outcome.is_ok() { "ok" } else { "failed" }.into());
            row.extend(s.inputs.iter().map(|&x| fmt_num(x)));
            match &s.outcome {
                Ok(m) => {
                    row.extend(m.iter().map(|&x| fmt_num(x)));
                    row.push(String::new());
                }
                Err(why) => {
                    row.extend(std::iter::repeat_n(String::new(), METRICS.len()));
                    row.push(why.clone());
                }
            }
            let _ = w.write_record(&row);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }

    /// Read back a samples.csv written by [`Study::samples_csv`] for this study's
    /// table (to merge shards).
    pub fn parse_samples_csv(spec: &Spec, text: &str, file: &str) -> Result<Vec<Sample>, String> {
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let n_in = spec.entries.len();
        let headers = r.headers().map_err(|e| format!("{file}: {e}"))?.clone();
        let mut want = vec!["sample".to_string(), "status".into()];
        want.extend(spec.entries.iter().map(|e| e.parameter.clone()));
        want.extend(METRICS.iter().map(|m| m.0.to_string()));
        want.push("reason".into());
        if headers.iter().collect::<Vec<_>>() != want.iter().map(String::as_str).collect::<Vec<_>>() {
            return Err(format!(
                "{file}:1: the columns are not those of this study's table; expected {}",
                want.join(",")
            ));
        }
        let mut out = vec![];
        for (line, rec) in r.records().enumerate() {
            let at = |what: String| format!("{file}:{}: {what}", line + 2);
            let rec = rec.map_err(|e| at(e.to_string()))?;
            let num = |i: usize| -> Result<f64, String> {
                rec[i]
                    .parse::<f64>()
                    .map_err(|_| at(format!("`{}` is not a number", &rec[i])))
            };
            let index = rec[0]
                .parse::<usize>()
                .map_err(|_| at("bad sample index".into()))?;
            let inputs = (0..n_in).map(|i| num(2 + i)).collect::<Result<Vec<_>, _>>()?;
            let outcome = match &rec[1] {
                "ok" => {
                    let mut m = [0.0; 8];
                    for (j, slot) in m.iter_mut().enumerate() {
                        *slot = num(2 + n_in + j)?;
                    }
                    Ok(m)
                }
                "failed" => Err(rec[2 + n_in + METRICS.len()].to_string()),
                other => return Err(at(format!("status `{other}`; expected ok or failed"))),
            };
            out.push(Sample {
                index,
                inputs,
                outcome,
            });
        }
        Ok(out)
    }

    /// Join shards of one study (same vehicle, control, table, seed, samples) into
    /// the study they are parts of. Every sample must be there once.
    pub fn merge(mut parts: Vec<Study>) -> Result<Study, String> {
        let first = parts.first().ok_or("nothing to merge")?.clone();
        let c = &first.config;
        for p in &parts[1..] {
            let d = &p.config;
            if d.seed != c.seed
                || d.samples != c.samples
                || d.control != c.control
                || d.spec != c.spec
                || d.vehicle != c.vehicle
            {
                return Err(
                    "the shards are not of one study: seed, samples, control, table or vehicle differ".into(),
                );
            }
        }
        let mut samples: Vec<Sample> = parts
            .iter_mut()
            .flat_map(|p| std::mem::take(&mut p.samples))
            .collect();
        samples.sort_by_key(|s| s.index);
        let indices: Vec<usize> = samples.iter().map(|s| s.index).collect();
        if indices != (0..c.samples).collect::<Vec<_>>() {
            let missing: Vec<String> = (0..c.samples)
                .filter(|k| indices.binary_search(k).is_err())
                .take(5)
                .map(|k| k.to_string())
                .collect();
            return Err(if missing.is_empty() {
                "a sample is in two shards".into()
            } else {
                format!(
                    "samples missing (e.g. {}): not every shard was given",
                    missing.join(", ")
                )
            });
        }
        let mut config = first.config.clone();
        config.shard = Shard::ALL;
        Ok(Study {
            config,
            setup: first.setup,
            samples,
            nominal: first.nominal,
        })
    }

    /// summary.json: the study, the nominal run's metrics, per metric count, mean,
    /// sd, min, p1 p5 p50 p95 p99 and max, the failed samples and the worst ones.
    pub fn summary_json(&self) -> Json {
        let mut metrics = serde_json::Map::new();
        for (i, (name, unit, doc)) in METRICS.iter().enumerate() {
            let v = match self.stats(i) {
                None => json!({ "unit": unit, "meaning": doc, "count": 0 }),
                Some(s) => json!({
                    "unit": unit,
                    "meaning": doc,
                    "count": s.count,
                    "mean": s.mean,
                    "sd": s.sd,
                    "min": s.min,
                    "p1": s.percentiles[0],
                    "p5": s.percentiles[1],
                    "p50": s.percentiles[2],
                    "p95": s.percentiles[3],
                    "p99": s.percentiles[4],
                    "max": s.max,
                }),
            };
            metrics.insert(name.to_string(), v);
        }
        let nominal = match &self.nominal {
            Ok(m) => Json::Object(
                METRICS
                    .iter()
                    .zip(m)
                    .map(|((n, _, _), x)| (n.to_string(), json!(x)))
                    .collect(),
            ),
            Err(e) => json!({ "error": e }),
        };
        let c = &self.config;
        json!({
            "study": {
                "vehicle": c.vehicle.name(),
                "control": c.control,
                "seed": c.seed,
                "samples": c.samples,
                "shard": c.shard.to_string(),
                "samples_run": self.samples.len(),
                "ok": self.ok().count(),
                "failed": self.failed().count(),
            },
            "nominal": nominal,
            "metrics": Json::Object(metrics),
            "failed_samples": self.failed().map(|(s, why)| json!({ "sample": s.index, "reason": why })).collect::<Vec<_>>(),
            "worst": Ranking::ALL.iter().map(|r| (r.name().to_string(), json!(self.worst(*r).iter().map(|s| s.index).collect::<Vec<_>>()))).collect::<serde_json::Map<_, _>>(),
        })
    }

    /// Correlation of each drawn parameter (rows, entry order) with each metric
    /// (columns, [`METRICS`] order) over the samples that gave figures: which
    /// tolerance drives which spread. `None` where a column or row does not vary.
    pub fn sensitivity(&self) -> Vec<[Option<f64>; 8]> {
        let ok: Vec<(&Sample, &[f64; 8])> = self.ok().collect();
        (0..self.config.spec.entries.len())
            .map(|j| {
                let x: Vec<f64> = ok.iter().map(|(s, _)| s.inputs[j]).collect();
                std::array::from_fn(|i| {
                    let y: Vec<f64> = ok.iter().map(|(_, m)| m[i]).collect();
                    if x.len() < 3 {
                        None
                    } else {
                        correlation(&x, &y)
                    }
                })
            })
            .collect()
    }

    /// study.toml: what ran, so shards can be checked and merged.
    pub fn study_toml(&self) -> String {
        let c = &self.config;
        format!(
            "# sbs tolerance: what this study ran (read back by --merge)\nseed = {}\nsamples = {}\ncontrol = {}\nshard = \"{}\"\nworst = {}\n",
            c.seed,
            c.samples,
            toml_edit::Value::from(c.control.as_str()).to_string().trim(),
            c.shard,
            c.worst
        )
    }

    /// The reproducible files of sample `s`: (file name, text): the sampled vehicle,
    /// both manoeuvres' scenario files and a README with its values and metrics.
    pub fn reproduction(&self, s: &Sample) -> Result<Vec<(String, String)>, String> {
        let v = self.config.sample_vehicle(&self.setup, s.index, &s.inputs)?;
        let mut files = vec![("vehicle.toml".to_string(), v.to_toml())];
        for (m, (name, _)) in MANOEUVRES.iter().enumerate() {
            files.push((
                format!("{name}.toml"),
                self.config
                    .scenario_text(&self.setup, m, Some((s.index, &s.inputs))),
            ));
        }
        let mut readme = format!(
            "# Tolerance sample {} (seed {})\n\nReproduce from this folder:\n\n```sh\nsbs simulate turn-and-return.toml --out left\nsbs simulate right-turn-and-return.toml --out right\n```\n\n\
             `left/summary.json` and `right/summary.json` then hold the figures below (centring_error_deg, \
             max/min_wheel_angle_deg, response_delay_s, return_time_s).\n\n| drawn | value | nominal |\n| --- | --- | --- |\n",
            s.index, self.config.seed
        );
        for ((e, x), n) in self
            .config
            .spec
            .entries
            .iter()
            .zip(&s.inputs)
            .zip(&self.setup.nominal)
        {
            let _ = writeln!(
                readme,
                "| `{}`{} | {x:.6} | {n:.6} |",
                e.parameter,
                bracket(&e.unit)
            );
        }
        readme.push_str("\n| metric | value |\n| --- | --- |\n");
        if let Ok(m) = &s.outcome {
            for ((name, unit, _), x) in METRICS.iter().zip(m) {
                let _ = writeln!(readme, "| {name}{} | {x:.4} |", bracket(unit));
            }
        }
        files.push(("README.md".to_string(), readme));
        Ok(files)
    }

    /// The folder of a worst sample: `worst/centring-1-sample-123`.
    pub fn worst_dir(ranking: Ranking, rank: usize, s: &Sample) -> String {
        format!("worst/{}-{}-sample-{}", ranking.name(), rank + 1, s.index)
    }

    /// tolerance.md: what was varied and why, the results, the failed and worst samples.
    pub fn markdown(&self) -> String {
        let c = &self.config;
        let mut t = format!(
            "# Tolerance study: {}\n\n{} samples (seed {}, shard {}) of the `{}` control on `{}`, each run through \
             `turn-and-return` and `right-turn-and-return`; {} gave every figure, {} failed.\n\n## What was varied\n\n\
             | parameter | unit | nominal | distribution | source |\n| --- | --- | --- | --- | --- |\n",
            c.vehicle.name(),
            self.samples.len(),
            c.seed,
            c.shard,
            c.control,
            c.vehicle.name(),
            self.ok().count(),
            self.failed().count(),
        );
        for (e, n) in c.spec.entries.iter().zip(&self.setup.nominal) {
            let _ = writeln!(
                t,
                "| `{}` | {} | {} | {} | {} |",
                e.parameter,
                e.unit,
                sig(*n),
                e.describe(),
                e.source.replace('|', "/")
            );
        }
        let o = &c.spec.oil;
        let _ = write!(
            t,
            "\nOil: ν(T) by Walther's equation (ASTM D341) through {} mm²/s at 40 °C and {} mm²/s at 100 °C \
             ({:.1} mm²/s at 20 °C, {:.1} at 80 °C); the vehicle's oil values hold at {} °C; β(T) = β·exp(−{}·(T − {} °C)). \
             Laminar leakages scale with 1/ν, the seal's viscous friction with ν.\n\n## Results\n\n\
             | metric | unit | nominal | mean | sd | min | p1 | p5 | p50 | p95 | p99 | max |\n\
             | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
            o.viscosity_40c_mm2_s,
            o.viscosity_100c_mm2_s,
            o.viscosity_mm2_s(20.0),
            o.viscosity_mm2_s(80.0),
            o.reference_temperature_c,
            o.bulk_modulus_fraction_per_k,
            o.reference_temperature_c,
        );
        for (i, (name, unit, _)) in METRICS.iter().enumerate() {
            let nominal = self
                .nominal
                .as_ref()
                .map_or("–".to_string(), |m| format!("{:.4}", m[i]));
            match self.stats(i) {
                Some(s) => {
                    let p = s.percentiles;
                    let _ = writeln!(
                        t,
                        "| {name} | {unit} | {nominal} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
                        s.mean, s.sd, s.min, p[0], p[1], p[2], p[3], p[4], s.max
                    );
                }
                None => {
                    let _ = writeln!(t, "| {name} | {unit} | {nominal} | no sample gave it |||||||||");
                }
            }
        }
        t.push_str(
            "\n## What drives the spread\n\nPearson correlation of each drawn parameter with each figure over the samples \
             (±1: the figure follows the parameter; near 0: no linear effect; |r| ≥ 0.3 in bold).\n\n| parameter |",
        );
        for (name, _, _) in METRICS {
            let _ = write!(t, " {name} |");
        }
        t.push_str("\n| --- |");
        t.push_str(&" --- |".repeat(METRICS.len()));
        t.push('\n');
        for (e, row) in c.spec.entries.iter().zip(self.sensitivity()) {
            let _ = write!(t, "| `{}` |", e.parameter);
            for r in row {
                let _ = match r {
                    Some(r) if r.abs() >= 0.3 => write!(t, " **{r:+.2}** |"),
                    Some(r) => write!(t, " {r:+.2} |"),
                    None => write!(t, " – |"),
                };
            }
            t.push('\n');
        }
        t.push_str("\nHistograms: `figures/*.png` (and `.svg`); every sample: `samples.csv`; the figures above: `summary.json`.\n");
        for r in Ranking::ALL {
            let _ = write!(
                t,
                "\n## Worst samples by {}\n\nEach folder holds the sampled `vehicle.toml` and the two scenario files; \
                 `sbs simulate` run in it reproduces the figures.\n\n| rank | sample | folder | centring L / R deg | limit L / R deg |\n| --- | --- | --- | --- | --- |\n",
                match r {
                    Ranking::Centring => "|centring error|",
                    Ranking::Limit => "limit angle",
                }
            );
            for (rank, s) in self.worst(r).iter().enumerate() {
                if let Ok(m) = &s.outcome {
                    let _ = writeln!(
                        t,
                        "| {} | {} | `{}` | {:.3} / {:.3} | {:.2} / {:.2} |",
                        rank + 1,
                        s.index,
                        Self::worst_dir(r, rank, s),
                        m[0],
                        m[1],
                        m[2],
                        m[3]
                    );
                }
            }
        }
        let failed: Vec<_> = self.failed().collect();
        if !failed.is_empty() {
            t.push_str("\n## Failed samples\n\nCounted, not fatal: the run diverged, was refused, or gave no figure.\n\n");
            for (s, why) in failed {
                let _ = writeln!(t, "- sample {}: {}", s.index, why.replace('\n', " "));
            }
        }
        t
    }
}

/// ` [unit]`, or nothing for a pure number.
fn bracket(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" [{unit}]")
    }
}

/// Pearson's correlation coefficient of `x` and `y` (equal lengths); `None` when
/// either does not vary.
pub fn correlation(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Four significant digits, without trailing noise.
pub fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}
