//! Scenario files: what the driver and the machine do over time.
//!
//! ```toml
//! name = "turn-and-return"
//! duration_s = 6.0
//! control = "fig5-dc"           # circuit name or netlist path
//! vehicle = "mf135"             # built-in name or path
//! speed_kmh = 0.0               # or a [[speed]] timeline (t_s, speed_kmh)
//! engine = true                 # main pump driven
//! lever_move_time_s = 0.05      # how long one lever move takes (optional)
//! solver = "adaptive"           # plant integration: adaptive (default) | fixed (optional)
//! solver_rtol = 3e-3            # the adaptive solver's relative tolerance (optional)
//! [[lever]]
//! t_s = 0.5
//! position = "left"             # left | left-hold | neutral | right-hold | right, or travel_mm = 7.5
//! [[aux]]
//! t_s = 4.0
//! press = "left"                # left | right | none
//! [[set]]
//! t_s = 3.0
//! engine = false                # and/or supply = false, aux_supply = false
//! ```
//!
//! Every key, with unit, default and allowed values, is declared once in
//! [`crate::scenario_keys`] (printed as docs/scenarios.md). Every problem is reported
//! with file, line, column, the key as written (`set[0].supply` for an entry of an
//! array of tables) and what was expected; the names of `control`, `vehicle` and
//! `aux_control` keep their place in the file ([`Scenario::at`]) for the errors found
//! when they are resolved.

use crate::fault::{Fault, FaultValues};
use crate::scenario_keys::{scenario_key, ScenarioKey};
use crate::system::PlantSolver;
use sbs_config::error::{line_column, nearest};
use sbs_config::schema::Kind;
use sbs_config::ConfigError;
use serde::Deserialize;
use toml::Spanned;

/// A named lever position (paper Fig 7: one lever presses b1 to the left, b2 to the right).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LeverPosition {
    /// Full travel to the left: b1 pressed through both contacts, turn left.
    Left,
    /// Between b1's stop and start points (the paper's third step): hold the angle.
    LeftHold,
    /// Released: return to straight.
    Neutral,
    /// Between b2's stop and start points: hold.
    RightHold,
    /// Full travel to the right.
    Right,
}

impl LeverPosition {
    /// The names used in scenario files.
    pub const NAMES: [&'static str; 5] = ["left", "left-hold", "neutral", "right-hold", "right"];

    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "left" => Self::Left,
            "left-hold" => Self::LeftHold,
            "neutral" => Self::Neutral,
            "right-hold" => Self::RightHold,
            "right" => Self::Right,
            _ => return None,
        })
    }
}

/// Where the lever is sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LeverTarget {
    /// A named position, resolved against the circuit's contact points.
    Position(LeverPosition),
    /// Lever travel, mm, + = left.
    TravelMm(f64),
}

/// One lever command: at `t_s` the lever starts moving to `target`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeverEvent {
    /// Time the move starts, s.
    pub t_s: f64,
    /// Where to.
    pub target: LeverTarget,
}

/// Which auxiliary start switch is pressed (Fig 8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AuxPress {
    /// The left start switch.
    Left,
    /// The right start switch.
    Right,
    /// Neither.
    None,
}

/// What the guidance sender does from a `[[guidance]]` entry on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GuidanceStream {
    /// Send authentic messages with increasing sequence numbers.
    Send,
    /// Send nothing (the stream stops: the ECU's timeout ends guidance).
    Stop,
    /// Send messages whose tag is wrong (a corrupted or forged message).
    Corrupt,
    /// Resend the last authentic message, old sequence number and all.
    Replay,
}

impl GuidanceStream {
    /// The names a scenario file uses, in the order of the variants.
    pub const NAMES: [&'static str; 4] = ["send", "stop", "corrupt", "replay"];
}

/// How the plant is integrated (`solver` in a scenario file; the front end's
/// `--solver` overrides it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverKind {
    /// [`PlantSolver::Fixed`]: 0.1 ms steps, the reference.
    Fixed,
    /// [`PlantSolver::Adaptive`]: error-controlled steps.
    Adaptive,
}

impl SolverKind {
    /// The names a scenario file uses, in the order of the variants (also
    /// [`PlantSolver::name`]'s).
    pub const NAMES: [&'static str; 2] = ["fixed", "adaptive"];
}

/// Largest accepted `solver_rtol` (and `--solver-rtol`): 0.1. Above it the error
/// control accepts steps that are 10 % off and means nothing.
pub const MAX_SOLVER_RTOL: f64 = 0.1;

/// The plant integration a scenario asks for, each part `None` where the file leaves
/// the key out; [`SolverSetting::or`] puts command-line flags over it, and
/// [`SolverSetting::plant_solver`] fills the defaults (adaptive, rtol 3e-3).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolverSetting {
    /// `solver`.
    pub kind: Option<SolverKind>,
    /// `solver_rtol`, the adaptive solver's relative tolerance (used whenever the
    /// adaptive solver runs, whoever chose it).
    pub rtol: Option<f64>,
}

impl SolverSetting {
    /// `over`'s parts where it has them, else this setting's: a flag given on the
    /// command line wins over the file, as `--control` and `--vehicle` do.
    pub fn or(self, over: SolverSetting) -> SolverSetting {
        SolverSetting {
            kind: over.kind.or(self.kind),
            rtol: over.rtol.or(self.rtol),
        }
    }

    /// The solver to run: the adaptive one (issue 17: the default, within every
    /// accuracy bound of the 10 µs reference and faster; tests/solver_accuracy.rs)
    /// with its tolerance defaulting to [`crate::system::DEFAULT_SOLVER_RTOL`]
    /// (3e-3), unless the setting says `fixed` (the 0.1 ms reference step the golden
    /// figures pin).
    pub fn plant_solver(self) -> PlantSolver {
        match self.kind {
            Some(SolverKind::Fixed) => PlantSolver::Fixed,
            None | Some(SolverKind::Adaptive) => {
                PlantSolver::adaptive(self.rtol.unwrap_or(crate::system::DEFAULT_SOLVER_RTOL))
            }
        }
    }
}

/// Default message rate of a guidance stream, Hz: 50 (a message every 20 ms, issue 10).
pub const DEFAULT_GUIDANCE_RATE_HZ: f64 = 50.0;

/// A change of the guidance command stream at a time (`[[guidance]]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceEvent {
    /// Time, s.
    pub t_s: f64,
    /// The target mean wheel angle from now on, deg, + = left; `None` keeps the
    /// previous entry's.
    pub target_deg: Option<f64>,
    /// Messages per second from now on, Hz.
    pub rate_hz: f64,
    /// What is sent.
    pub stream: GuidanceStream,
}

/// One auxiliary-switch command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AuxEvent {
    /// Time, s.
    pub t_s: f64,
    /// Which switch is held from now on.
    pub press: AuxPress,
}

/// A change of machine state at a time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SetEvent {
    /// Time, s.
    pub t_s: f64,
    /// Engine (main pump) on or off.
    pub engine: Option<bool>,
    /// Main circuit supply on or off.
    pub supply: Option<bool>,
    /// Auxiliary circuit supply on or off.
    pub aux_supply: Option<bool>,
}

/// Which circuit a fault is injected into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultCircuit {
    /// The main control circuit (`control`).
    Main,
    /// The auxiliary circuit (`aux_control`).
    Aux,
}

/// A fault injected at a time (DESIGN.md §6: the relay failure modes FluidSIM offers,
/// the machine's and the plant's; [`crate::fault`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FaultEvent {
    /// Time, s.
    pub t_s: f64,
    /// The fault, parsed once from the entry's element, kind and numbers.
    pub fault: Fault,
    /// 1-based line of the `[[fault]]` entry in the scenario file, for later errors.
    pub line: usize,
}

/// Vehicle speed over time.
#[derive(Debug, Clone, PartialEq)]
pub enum Speed {
    /// Constant, km/h.
    Constant(f64),
    /// (t_s, km/h) points, linearly interpolated, held before the first and after the last.
    Timeline(Vec<(f64, f64)>),
}

impl Speed {
    /// Speed at `t_s`, km/h.
    pub fn at_kmh(&self, t_s: f64) -> f64 {
        match self {
            Speed::Constant(v) => *v,
            Speed::Timeline(pts) => {
                let first = pts[0];
                if t_s <= first.0 {
                    return first.1;
                }
                for w in pts.windows(2) {
                    let (a, b) = (w[0], w[1]);
                    if t_s <= b.0 {
                        if b.0 == a.0 {
                            return b.1;
                        }
                        return a.1 + (b.1 - a.1) * (t_s - a.0) / (b.0 - a.0);
                    }
                }
                pts[pts.len() - 1].1
            }
        }
    }

    /// The latest time up to which the speed stays what it is at `t_s`, s: every
    /// [`Speed::at_kmh`] in [`t_s`, the returned time] gives its value, bit for bit
    /// (a segment between two equal points interpolates to its start exactly);
    /// infinite when it never changes again, `t_s` itself inside a ramp or at a step. What a caller
    /// that groups many samples of one speed asks once instead of at each sample.
    pub fn held_until_s(&self, t_s: f64) -> f64 {
        let Speed::Timeline(pts) = self else {
            return f64::INFINITY;
        };
        let v = self.at_kmh(t_s).to_bits();
        // held before the first point
        let mut until = t_s.max(pts[0].0);
        for w in pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            // a window gives the times after its start up to its end; one of no
            // length (a step) changes the speed right after it
            if b.0 < until || (b.0 == until && a.0 < b.0) {
                continue;
            }
            if a.1.to_bits() == v && b.1.to_bits() == v {
                until = b.0;
            } else {
                return until;
            }
        }
        f64::INFINITY
    }

    /// The linear ramp [`Speed::at_kmh`] has `t_s` on, if any: the end of its segment
    /// of the timeline, s, and its rate, km/h per s. `t_s` lies at or after the
    /// segment's start and before its end, in the segment `at_kmh` takes it from (at
    /// a step's instant it gives the speed before the step: no ramp there); a segment
    /// between two equal speeds is not a ramp. What the co-simulation's quiet
    /// stretches give the plant instead of sampling the speed tick by tick
    /// (`System::run_ahead`).
    pub fn ramp_at(&self, t_s: f64) -> Option<(f64, f64)> {
        let Speed::Timeline(pts) = self else {
            return None;
        };
        let w = pts.windows(2).find(|w| t_s <= w[1].0)?;
        let (a, b) = (w[0], w[1]);
        (a.0 <= t_s && t_s < b.0 && a.1 != b.1).then(|| (b.0, (b.1 - a.1) / (b.0 - a.0)))
    }
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name, used in reports.
    pub name: String,
    /// What the scenario shows (optional in the file).
    pub description: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Main control circuit: built-in name or netlist path.
    pub control: String,
    /// Vehicle: built-in name or path.
    pub vehicle: String,
    /// Vehicle speed.
    pub speed: Speed,
    /// Engine running (main pump driven) at the start.
    pub engine: bool,
    /// Engine (main pump drive) speed while running, rpm. Default 2000 rpm: the
    /// plant's pump is sized to exceed the flow control valve's setting from about
    /// 1600 rpm (docs/plant.md).
    pub engine_speed_rpm: f64,
    /// Auxiliary circuit: built-in name or netlist path. Default `fig8-auxiliary`.
    pub aux_control: String,
    /// Time one lever move takes, s. Default 0.05 s: a hand moves the 10 mm lever in a
    /// few tens of milliseconds; the move is never instant, so the staggered contacts
    /// are passed in order.
    pub lever_move_time_s: f64,
    /// The plant integration the file asks for (`solver`, `solver_rtol`); parts left
    /// out are `None`.
    pub solver: SolverSetting,
    /// Lever commands in time order.
    pub lever: Vec<LeverEvent>,
    /// Auxiliary-switch commands in time order.
    pub aux: Vec<AuxEvent>,
    /// Machine state changes in time order.
    pub set: Vec<SetEvent>,
    /// Injected faults in time order.
    pub fault: Vec<FaultEvent>,
    /// Guidance command stream changes in time order (`control = "ecu"` only).
    pub guidance: Vec<GuidanceEvent>,
    /// The file the scenario came from (for errors found when its names are resolved).
    pub file: String,
    /// Where `control`, `vehicle` and `aux_control` are written in the file, for
    /// errors found when the names are resolved; `None` for a value that is not from
    /// the file (a default, or a command-line override).
    pub at: NameLocations,
}

/// 1-based line and column of a value in the scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// Line.
    pub line: usize,
    /// Column, in characters.
    pub column: usize,
}

/// Where the names a scenario resolves later are written (see [`Scenario::at`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NameLocations {
    /// The `control` value.
    pub control: Option<Location>,
    /// The `vehicle` value.
    pub vehicle: Option<Location>,
    /// The `aux_control` value.
    pub aux_control: Option<Location>,
}

impl Scenario {
    /// An error about the name in `key` (`control`, `vehicle`, `aux_control`), at its
    /// place in the scenario file when it was written there, else about the command
    /// line option that set it (`--control`, `--vehicle`).
    pub fn name_error(&self, key: &str, message: impl Into<String>) -> ConfigError {
        let at = match key {
            "control" => self.at.control,
            "vehicle" => self.at.vehicle,
            "aux_control" => self.at.aux_control,
            _ => None,
        };
        match at {
            Some(l) => {
                let mut e = ConfigError::new(&self.file, message).key(key);
                e.line = Some(l.line);
                e.column = Some(l.column);
                e
            }
            None if key == "aux_control" => ConfigError::new(&self.file, message).key(key),
            None => ConfigError::new(format!("--{key}"), message),
        }
    }
}

/// Default lever move time, s (see [`Scenario::lever_move_time_s`]).
pub const DEFAULT_LEVER_MOVE_TIME_S: f64 = 0.05;

/// Longest scenario, s: the run keeps every 1 ms sample in memory for the summary
/// (about 200 bytes each, 120 MB at this length).
pub const MAX_DURATION_S: f64 = 600.0;

/// Default engine speed, rpm (see [`Scenario::engine_speed_rpm`]).
pub const DEFAULT_ENGINE_SPEED_RPM: f64 = 2000.0;

/// Largest accepted |speed|, km/h (the kinematic vehicle model is for manoeuvring speeds).
pub const MAX_SPEED_KMH: f64 = 60.0;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Spanned<String>,
    #[serde(default)]
    description: Option<String>,
    duration_s: Spanned<f64>,
    control: Spanned<String>,
    vehicle: Spanned<String>,
    #[serde(default)]
    speed_kmh: Option<Spanned<f64>>,
    #[serde(default)]
    speed: Vec<Spanned<RawSpeed>>,
    #[serde(default = "default_true")]
    engine: bool,
    #[serde(default)]
    engine_speed_rpm: Option<Spanned<f64>>,
    #[serde(default)]
    aux_control: Option<Spanned<String>>,
    #[serde(default)]
    lever_move_time_s: Option<Spanned<f64>>,
    #[serde(default)]
    solver: Option<Spanned<String>>,
    #[serde(default)]
    solver_rtol: Option<Spanned<f64>>,
    #[serde(default)]
    lever: Vec<Spanned<RawLever>>,
    #[serde(default)]
    aux: Vec<Spanned<RawAux>>,
    #[serde(default)]
    set: Vec<Spanned<RawSet>>,
    #[serde(default)]
    fault: Vec<Spanned<RawFault>>,
    #[serde(default)]
    guidance: Vec<Spanned<RawGuidance>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFault {
    t_s: Spanned<f64>,
    #[serde(default)]
    circuit: Option<Spanned<String>>,
    element: Spanned<String>,
    kind: Spanned<String>,
    #[serde(default)]
    voltage_v: Option<Spanned<f64>>,
    #[serde(default)]
    value: Option<Spanned<f64>>,
    #[serde(default)]
    duration_s: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGuidance {
    t_s: Spanned<f64>,
    #[serde(default)]
    target_deg: Option<Spanned<f64>>,
    #[serde(default)]
    rate_hz: Option<Spanned<f64>>,
    #[serde(default)]
    stream: Option<Spanned<String>>,
}

fn default_true() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpeed {
    t_s: Spanned<f64>,
    speed_kmh: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLever {
    t_s: Spanned<f64>,
    #[serde(default)]
    position: Option<Spanned<String>>,
    #[serde(default)]
    travel_mm: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAux {
    t_s: Spanned<f64>,
    press: Spanned<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSet {
    t_s: Spanned<f64>,
    #[serde(default)]
    engine: Option<bool>,
    #[serde(default)]
    supply: Option<bool>,
    #[serde(default)]
    aux_supply: Option<bool>,
}

/// Built-in scenarios: (name, file text), shipped under `scenarios/`.
pub const BUILTIN_SCENARIOS: &[(&str, &str)] = &[
    (
        "turn-and-return",
        include_str!("../../../scenarios/turn-and-return.toml"),
    ),
    (
        "right-turn-and-return",
        include_str!("../../../scenarios/right-turn-and-return.toml"),
    ),
    ("hold", include_str!("../../../scenarios/hold.toml")),
    (
        "engine-off-aux",
        include_str!("../../../scenarios/engine-off-aux.toml"),
    ),
    (
        "circle-10kmh",
        include_str!("../../../scenarios/circle-10kmh.toml"),
    ),
    (
        "supply-interruption",
        include_str!("../../../scenarios/supply-interruption.toml"),
    ),
    (
        "fault-c1-welded",
        include_str!("../../../scenarios/fault-c1-welded.toml"),
    ),
    (
        "fault-p3-stuck-closed",
        include_str!("../../../scenarios/fault-p3-stuck-closed.toml"),
    ),
    (
        "opposite-press-in-return",
        include_str!("../../../scenarios/opposite-press-in-return.toml"),
    ),
    (
        "p3-blind-mid-turn",
        include_str!("../../../scenarios/p3-blind-mid-turn.toml"),
    ),
    (
        "p1-blind-to-the-stop",
        include_str!("../../../scenarios/p1-blind-to-the-stop.toml"),
    ),
    (
        "engine-stall-mid-turn",
        include_str!("../../../scenarios/engine-stall-mid-turn.toml"),
    ),
    ("mixed-60s", include_str!("../../../scenarios/mixed-60s.toml")),
];

/// The built-in scenarios the software ECU is compared on with the relay circuits
/// (docs/ecu.md's table, the golden `+ecu` figures): the turn, and the relay hazards
/// the ECU must not repeat.
pub const ECU_COMPARISON_RUNS: [&str; 7] = [
    "turn-and-return",
    "supply-interruption",
    "fault-p3-stuck-closed",
    "opposite-press-in-return",
    "p3-blind-mid-turn",
    "p1-blind-to-the-stop",
    "engine-stall-mid-turn",
];

/// Names of the built-in scenarios.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN_SCENARIOS.iter().map(|(n, _)| *n).collect()
}

impl Scenario {
    /// A built-in scenario by name, or a scenario file by path.
    pub fn load(name_or_path: &str) -> Result<Scenario, ConfigError> {
        if let Some((n, text)) = BUILTIN_SCENARIOS.iter().find(|(n, _)| *n == name_or_path) {
            return Scenario::parse(text, &format!("<built-in scenario {n}>"));
        }
        let path = std::path::Path::new(name_or_path);
        if !path.exists() && !name_or_path.ends_with(".toml") {
            return Err(
                ConfigError::new(name_or_path, "no such scenario file or built-in scenario")
                    .expected(format!("a file path or one of: {}", builtin_names().join(", "))),
            );
        }
        if path.is_dir() {
            return Err(
                ConfigError::new(name_or_path, "is a directory, not a scenario file")
                    .expected(format!("a file path or one of: {}", builtin_names().join(", "))),
            );
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::new(name_or_path, format!("cannot read the scenario file: {e}")))?;
        Scenario::parse(&text, name_or_path)
    }

    /// Parse and validate scenario text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Scenario, ConfigError> {
        let raw: RawScenario = toml::from_str(text).map_err(|e| toml_error(e, text, file))?;
        let mut p = Parser {
            text,
            file,
            duration_s: 0.0,
        };
        p.duration_s = p.number(&raw.duration_s, "duration_s", "", "duration_s")?;
        let name = p.header(&raw)?;
        let locate = |span: std::ops::Range<usize>| {
            let (line, column) = line_column(text, span.start);
            Some(Location { line, column })
        };
        let at_names = NameLocations {
            control: locate(raw.control.span()),
            vehicle: locate(raw.vehicle.span()),
            aux_control: raw.aux_control.as_ref().and_then(|a| locate(a.span())),
        };
        let lever_move_time_s = match &raw.lever_move_time_s {
            None => DEFAULT_LEVER_MOVE_TIME_S,
            Some(v) => p.number(v, "lever_move_time_s", "", "lever_move_time_s")?,
        };
        let engine_speed_rpm = match &raw.engine_speed_rpm {
            None => DEFAULT_ENGINE_SPEED_RPM,
            Some(v) => p.number(v, "engine_speed_rpm", "", "engine_speed_rpm")?,
        };
        let solver = p.solver(&raw)?;
        Ok(Scenario {
            name,
            description: raw.description.clone().unwrap_or_default(),
            duration_s: p.duration_s,
            speed: p.speed(&raw)?,
            lever: p.lever(&raw.lever)?,
            aux: p.aux(&raw.aux)?,
            set: p.set(&raw.set)?,
            fault: p.faults(&raw.fault)?,
            guidance: p.guidance(&raw.guidance)?,
            control: raw.control.into_inner().trim().to_string(),
            vehicle: raw.vehicle.into_inner().trim().to_string(),
            engine: raw.engine,
            engine_speed_rpm,
            aux_control: raw
                .aux_control
                .map(|a| a.into_inner().trim().to_string())
                .unwrap_or_else(|| crate::runner::DEFAULT_AUX_CIRCUIT.to_string()),
            lever_move_time_s,
            solver,
            file: file.to_string(),
            at: at_names,
        })
    }
}

/// The scenario text being parsed: every error is built here, located in it.
struct Parser<'a> {
    text: &'a str,
    file: &'a str,
    /// The scenario's duration, s, once read (event times are checked against it).
    duration_s: f64,
}

impl Parser<'_> {
    /// An error at `span` with its key and what was expected.
    fn at(&self, msg: String, key: &str, span: std::ops::Range<usize>, expected: String) -> ConfigError {
        ConfigError::new(self.file, msg)
            .key(key)
            .expected(expected)
            .at(self.text, span.start)
    }

    /// A number checked against its key's range in the key table.
    fn number(&self, v: &Spanned<f64>, path: &str, table: &str, name: &str) -> Result<f64, ConfigError> {
        let spec = scenario_key(table, name).expect("every parsed key is in the key table");
        let x = *v.get_ref();
        match spec.kind {
            Kind::Number(range) if !range.contains(x) => Err(ConfigError::new(
                self.file,
                format!("value {x}{} is out of range", unit_suffix(spec.unit)),
            )
            .key(path)
            .expected(spec.expected())
            .at(self.text, v.span().start)),
            _ => Ok(x),
        }
    }

    /// An event time, within the scenario.
    fn time(&self, t: &Spanned<f64>, key: &str, duration: f64) -> Result<f64, ConfigError> {
        let v = *t.get_ref();
        if v.is_finite() && (0.0..=duration).contains(&v) {
            Ok(v)
        } else {
            Err(self.at(
                format!("time {v} s is outside the scenario"),
                key,
                t.span(),
                format!("a time 0 ≤ t_s ≤ duration_s ({duration} s)"),
            ))
        }
    }

    /// The events of one timeline are in non-decreasing time order.
    fn ordered(&self, times: &[(f64, std::ops::Range<usize>)], key: &str) -> Result<(), ConfigError> {
        for w in times.windows(2) {
            if w[1].0 < w[0].0 {
                return Err(self.at(
                    format!("events out of order: {} s after {} s", w[1].0, w[0].0),
                    key,
                    w[1].1.clone(),
                    "events in non-decreasing time order".into(),
                ));
            }
        }
        Ok(())
    }

    /// The name, and that `control` and `vehicle` are not empty.
    fn header(&self, raw: &RawScenario) -> Result<String, ConfigError> {
        let name = raw.name.get_ref().trim().to_string();
        if name.is_empty() {
            return Err(self.at(
                "empty name".into(),
                "name",
                raw.name.span(),
                "a non-empty string".into(),
            ));
        }
        for (s, key) in [(&raw.control, "control"), (&raw.vehicle, "vehicle")] {
            if s.get_ref().trim().is_empty() {
                return Err(self.at(
                    format!("empty {key}"),
                    key,
                    s.span(),
                    "a built-in name or a file path".into(),
                ));
            }
        }
        Ok(name)
    }

    /// `solver` and `solver_rtol`.
    fn solver(&self, raw: &RawScenario) -> Result<SolverSetting, ConfigError> {
        let kind = match &raw.solver {
            None => None,
            Some(v) => Some(match v.get_ref().as_str() {
                "fixed" => SolverKind::Fixed,
                "adaptive" => SolverKind::Adaptive,
                other => {
                    let hint = nearest(other, SolverKind::NAMES)
                        .map(|n| format!(" (did you mean `{n}`?)"))
                        .unwrap_or_default();
                    return Err(self.at(
                        format!("unknown solver `{other}`"),
                        "solver",
                        v.span(),
                        format!("{}{hint}", expected_of("", "solver")),
                    ));
                }
            }),
        };
        let rtol = match &raw.solver_rtol {
            None => None,
            Some(v) => Some(self.number(v, "solver_rtol", "", "solver_rtol")?),
        };
        Ok(SolverSetting { kind, rtol })
    }

    /// `speed_kmh` or the `[[speed]]` timeline.
    fn speed(&self, raw: &RawScenario) -> Result<Speed, ConfigError> {
        let speed_value = |v: &Spanned<f64>, key: &str| self.number(v, key, "speed", "speed_kmh");
        Ok(match (&raw.speed_kmh, raw.speed.is_empty()) {
            (Some(s), false) => {
                return Err(self.at(
                    "both speed_kmh and a [[speed]] timeline".into(),
                    "speed_kmh",
                    s.span(),
                    "either speed_kmh or [[speed]] entries, not both".into(),
                ))
            }
            (Some(s), true) => Speed::Constant(speed_value(s, "speed_kmh")?),
            (None, true) => Speed::Constant(0.0),
            (None, false) => {
                let mut pts = vec![];
                let mut times = vec![];
                for (i, p) in raw.speed.iter().enumerate() {
                    let key = format!("speed[{i}]");
                    let t = self.time(&p.get_ref().t_s, &format!("{key}.t_s"), self.duration_s)?;
                    times.push((t, p.get_ref().t_s.span()));
                    pts.push((
                        t,
                        speed_value(&p.get_ref().speed_kmh, &format!("{key}.speed_kmh"))?,
                    ));
                }
                self.ordered(&times, "speed.t_s")?;
                Speed::Timeline(pts)
            }
        })
    }

    /// The `[[lever]]` timeline.
    fn lever(&self, events: &[Spanned<RawLever>]) -> Result<Vec<LeverEvent>, ConfigError> {
        let mut lever = vec![];
        let mut times = vec![];
        for (i, ev) in events.iter().enumerate() {
            let key = format!("lever[{i}]");
            let e = ev.get_ref();
            let t_s = self.time(&e.t_s, &format!("{key}.t_s"), self.duration_s)?;
            times.push((t_s, e.t_s.span()));
            let target = match (&e.position, &e.travel_mm) {
                (Some(p), None) => match LeverPosition::parse(p.get_ref()) {
                    Some(pos) => LeverTarget::Position(pos),
                    None => {
                        let hint = nearest(p.get_ref(), LeverPosition::NAMES)
                            .map(|n| format!(" (did you mean `{n}`?)"))
                            .unwrap_or_default();
                        return Err(self.at(
                            format!("unknown lever position `{}`", p.get_ref()),
                            &format!("{key}.position"),
                            p.span(),
                            format!("one of {}{hint}", LeverPosition::NAMES.join(", ")),
                        ));
                    }
                },
                (None, Some(mm)) => {
                    let x = *mm.get_ref();
                    if !x.is_finite() {
                        return Err(self.at(
                            "travel is not finite".into(),
                            &format!("{key}.travel_mm"),
                            mm.span(),
                            "a finite travel in mm, + = left".into(),
                        ));
                    }
                    LeverTarget::TravelMm(x)
                }
                _ => {
                    return Err(self.at(
                        "a lever event needs exactly one of position and travel_mm".into(),
                        &key,
                        ev.span(),
                        format!(
                            "position = one of {} or travel_mm = a number",
                            LeverPosition::NAMES.join(", ")
                        ),
                    ))
                }
            };
            lever.push(LeverEvent { t_s, target });
        }
        self.ordered(&times, "lever.t_s")?;
        Ok(lever)
    }

    /// The `[[aux]]` timeline.
    fn aux(&self, events: &[Spanned<RawAux>]) -> Result<Vec<AuxEvent>, ConfigError> {
        let mut aux = vec![];
        let mut times = vec![];
        for (i, ev) in events.iter().enumerate() {
            let key = format!("aux[{i}]");
            let e = ev.get_ref();
            let t_s = self.time(&e.t_s, &format!("{key}.t_s"), self.duration_s)?;
            times.push((t_s, e.t_s.span()));
            let press = match e.press.get_ref().as_str() {
                "left" => AuxPress::Left,
                "right" => AuxPress::Right,
                "none" => AuxPress::None,
                other => {
                    return Err(self.at(
                        format!("unknown aux switch `{other}`"),
                        &format!("{key}.press"),
                        e.press.span(),
                        expected_of("aux", "press"),
                    ))
                }
            };
            aux.push(AuxEvent { t_s, press });
        }
        self.ordered(&times, "aux.t_s")?;
        Ok(aux)
    }

    /// The `[[set]]` timeline.
    fn set(&self, events: &[Spanned<RawSet>]) -> Result<Vec<SetEvent>, ConfigError> {
        let mut set = vec![];
        let mut times = vec![];
        for (i, ev) in events.iter().enumerate() {
            let key = format!("set[{i}]");
            let e = ev.get_ref();
            let t_s = self.time(&e.t_s, &format!("{key}.t_s"), self.duration_s)?;
            times.push((t_s, e.t_s.span()));
            if e.engine.is_none() && e.supply.is_none() && e.aux_supply.is_none() {
                return Err(self.at(
                    "a [[set]] entry changes nothing".into(),
                    &key,
                    ev.span(),
                    "at least one of engine, supply, aux_supply".into(),
                ));
            }
            set.push(SetEvent {
                t_s,
                engine: e.engine,
                supply: e.supply,
                aux_supply: e.aux_supply,
            });
        }
        self.ordered(&times, "set.t_s")?;
        Ok(set)
    }

    /// The `[[guidance]]` timeline: a sending entry needs a target, its own or an
    /// earlier entry's.
    fn guidance(&self, events: &[Spanned<RawGuidance>]) -> Result<Vec<GuidanceEvent>, ConfigError> {
        let mut out = vec![];
        let mut times = vec![];
        let mut have_target = false;
        for (i, ev) in events.iter().enumerate() {
            let key = format!("guidance[{i}]");
            let e = ev.get_ref();
            let t_s = self.time(&e.t_s, &format!("{key}.t_s"), self.duration_s)?;
            times.push((t_s, e.t_s.span()));
            let target_deg = match &e.target_deg {
                Some(v) => Some(self.number(v, &format!("{key}.target_deg"), "guidance", "target_deg")?),
                None => None,
            };
            let rate_hz = match &e.rate_hz {
                Some(v) => self.number(v, &format!("{key}.rate_hz"), "guidance", "rate_hz")?,
                None => DEFAULT_GUIDANCE_RATE_HZ,
            };
            let stream = match &e.stream {
                None => GuidanceStream::Send,
                Some(v) => match GuidanceStream::NAMES
                    .iter()
                    .position(|n| *n == v.get_ref().as_str())
                {
                    Some(0) => GuidanceStream::Send,
                    Some(1) => GuidanceStream::Stop,
                    Some(2) => GuidanceStream::Corrupt,
                    Some(_) => GuidanceStream::Replay,
                    None => {
                        return Err(self.at(
                            format!("unknown guidance stream `{}`", v.get_ref()),
                            &format!("{key}.stream"),
                            v.span(),
                            expected_of("guidance", "stream"),
                        ))
                    }
                },
            };
            have_target |= target_deg.is_some();
            if stream != GuidanceStream::Stop && !have_target {
                return Err(self.at(
                    "a [[guidance]] stream needs a target".into(),
                    &format!("{key}.target_deg"),
                    ev.span(),
                    "target_deg in this entry or an earlier one".into(),
                ));
            }
            out.push(GuidanceEvent {
                t_s,
                target_deg,
                rate_hz,
                stream,
            });
        }
        self.ordered(&times, "guidance.t_s")?;
        Ok(out)
    }

    /// The `[[fault]]` entries.
    fn faults(&self, events: &[Spanned<RawFault>]) -> Result<Vec<FaultEvent>, ConfigError> {
        let mut fault = vec![];
        let mut times = vec![];
        for (i, ev) in events.iter().enumerate() {
            let key = format!("fault[{i}]");
            let e = ev.get_ref();
            let t_s = self.time(&e.t_s, &format!("{key}.t_s"), self.duration_s)?;
            times.push((t_s, e.t_s.span()));
            let circuit = match e.circuit.as_ref().map(|c| (c.get_ref().as_str(), c.span())) {
                None | Some(("main", _)) => FaultCircuit::Main,
                Some(("aux", _)) => FaultCircuit::Aux,
                Some((other, span)) => {
                    return Err(self.at(
                        format!("unknown circuit `{other}`"),
                        &format!("{key}.circuit"),
                        span,
                        expected_of("fault", "circuit"),
                    ))
                }
            };
            let kind = e.kind.get_ref().as_str();
            let element = e.element.get_ref().as_str();
            let num = |v: &Option<Spanned<f64>>, name: &str| -> Result<Option<f64>, ConfigError> {
                v.as_ref()
                    .map(|x| self.number(x, &format!("{key}.{name}"), "fault", name))
                    .transpose()
            };
            let values = FaultValues {
                voltage_v: num(&e.voltage_v, "voltage_v")?,
                value: num(&e.value, "value")?,
                duration_s: num(&e.duration_s, "duration_s")?,
            };
            let parsed = Fault::parse(circuit, element, kind, values).map_err(|f| {
                let kinds: Vec<&str> = crate::fault::all_modes().iter().map(|m| m.kind).collect();
                let hint = nearest(kind, kinds.iter().copied())
                    .filter(|n| *n != kind)
                    .map(|n| format!(" (did you mean `{n}`?)"))
                    .unwrap_or_default();
                self.at(
                    f.message,
                    &format!("{key}.kind"),
                    e.kind.span(),
                    format!("{}{hint}", f.expected),
                )
            })?;
            fault.push(FaultEvent {
                t_s,
                fault: parsed,
                line: line_column(self.text, ev.span().start).0,
            });
        }
        self.ordered(&times, "fault.t_s")?;
        Ok(fault)
    }
}

/// What the key table says `table.name` takes.
fn expected_of(table: &str, name: &str) -> String {
    scenario_key(table, name).map_or_else(String::new, |k| k.expected())
}

fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// The key whose value covers byte `offset` of `text`, as written (`duration_s`,
/// `set[0].supply`), with its entry in the key table; for errors that the `toml` crate
/// reports with a span but without the key (a wrong type).
fn key_at(text: &str, offset: usize) -> Option<(String, Option<&'static ScenarioKey>)> {
    let doc = toml_edit::ImDocument::parse(text).ok()?;
    let covers = |item: &toml_edit::Item| item.span().is_some_and(|s| s.contains(&offset));
    for (name, item) in doc.as_table().iter() {
        if let Some(tables) = item.as_array_of_tables() {
            for (i, t) in tables.iter().enumerate() {
                for (sub, sub_item) in t.iter() {
                    if covers(sub_item) {
                        return Some((format!("{name}[{i}].{sub}"), scenario_key(name, sub)));
                    }
                }
            }
        } else if covers(item) {
            return Some((name.to_string(), scenario_key("", name)));
        }
    }
    None
}

/// A TOML or structure error from the `toml` crate, located and with the nearest key
/// suggested for unknown fields.
fn toml_error(e: toml::de::Error, text: &str, file: &str) -> ConfigError {
    let message = e.message().trim().to_string();
    let mut err = ConfigError::new(file, message.clone());
    if let Some(span) = e.span() {
        let (line, column) = line_column(text, span.start);
        err.line = Some(line);
        err.column = Some(column);
    }
    // serde: "unknown field `x`, expected one of `a`, `b`" / "missing field `x`"
    if let Some(rest) = message.strip_prefix("unknown field `") {
        if let Some((field, expected)) = rest.split_once('`') {
            err.key = Some(field.to_string());
            let options: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
            err.message = "unknown key".into();
            err.expected = Some(match nearest(field, options.iter().copied()) {
                Some(n) => format!("one of {}; did you mean `{n}`?", options.join(", ")),
                None => format!("one of {}", options.join(", ")),
            });
        }
    } else if message.starts_with("invalid type") {
        // serde: "invalid type: string \"6\", expected f64": name the key and say what
        // it takes in the file's terms.
        if let Some((path, spec)) = e.span().and_then(|s| key_at(text, s.start)) {
            let found = message
                .strip_prefix("invalid type: ")
                .and_then(|r| r.split(", expected").next())
                .unwrap_or("another type");
            err.key = Some(path);
            err.message = format!("wrong type: found {found}");
            if let Some(spec) = spec {
                err.expected = Some(spec.expected());
            }
        }
    } else if let Some(rest) = message.strip_prefix("missing field `") {
        if let Some((field, _)) = rest.split_once('`') {
            err.key = Some(field.to_string());
            err.message = "missing key".into();
        }
    }
    err
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
name = "t"
duration_s = 6.0
control = "fig5-dc"
vehicle = "mf135"
speed_kmh = 0.0
engine = true
[[lever]]
t_s = 0.5
position = "left"
[[lever]]
t_s = 2.5
travel_mm = 4.5
[[aux]]
t_s = 4.0
press = "left"
[[set]]
t_s = 3.0
engine = false
"#;

    #[test]
    fn parses_the_issue_example() {
        let s = Scenario::parse(BASE, "t.toml").unwrap();
        assert_eq!(s.duration_s, 6.0);
        assert_eq!(s.lever[0].target, LeverTarget::Position(LeverPosition::Left));
        assert_eq!(s.lever[1].target, LeverTarget::TravelMm(4.5));
        assert_eq!(s.aux[0].press, AuxPress::Left);
        assert_eq!(s.set[0].engine, Some(false));
        assert_eq!(s.lever_move_time_s, DEFAULT_LEVER_MOVE_TIME_S);
    }

    #[test]
    fn every_builtin_scenario_parses() {
        for (name, text) in BUILTIN_SCENARIOS {
            let s = Scenario::parse(text, name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(s.name, *name, "the file's name matches its built-in name");
        }
    }

    fn err(text: &str) -> ConfigError {
        Scenario::parse(text, "s.toml").unwrap_err()
    }

    #[test]
    fn unknown_key_is_located_with_suggestion() {
        let e = err(&BASE.replace("position = \"left\"", "possition = \"left\""));
        assert_eq!(e.key.as_deref(), Some("possition"));
        assert!(e.expected.as_deref().unwrap().contains("did you mean `position`"));
        assert_eq!(e.line, Some(10));
    }

    #[test]
    fn bad_values_are_located() {
        let cases = [
            (
                BASE.replace("position = \"left\"", "position = \"lefty\""),
                "lever[0].position",
                10,
            ),
            (BASE.replace("t_s = 4.0", "t_s = 9.0"), "aux[0].t_s", 15),
            (BASE.replace("t_s = 2.5", "t_s = 0.1"), "lever.t_s", 12),
            (
                BASE.replace("duration_s = 6.0", "duration_s = -1.0"),
                "duration_s",
                3,
            ),
            (
                BASE.replace("speed_kmh = 0.0", "speed_kmh = 500.0"),
                "speed_kmh",
                6,
            ),
            (
                BASE.replace("press = \"left\"", "press = \"up\""),
                "aux[0].press",
                16,
            ),
        ];
        for (text, key, line) in cases {
            let e = err(&text);
            assert_eq!(e.key.as_deref(), Some(key), "{e}");
            assert_eq!(e.line, Some(line), "{e}");
            assert!(e.expected.is_some());
        }
    }

    #[test]
    fn wrong_type_and_missing_key_are_reported() {
        let e = err(&BASE.replace("duration_s = 6.0", "duration_s = \"six\""));
        assert_eq!(e.line, Some(3), "{e}");
        let e = err(&BASE.replace("control = \"fig5-dc\"\n", ""));
        assert_eq!(e.key.as_deref(), Some("control"), "{e}");
        assert_eq!(e.message, "missing key");
    }

    /// Issue 16 item 5: `duration_s = "6"` gave `invalid type: string "6", expected f64`
    /// with no key.
    #[test]
    fn a_string_duration_names_the_key_and_the_range_it_takes() {
        let e = err(&BASE.replace("duration_s = 6.0", "duration_s = \"6\""));
        assert_eq!(e.key.as_deref(), Some("duration_s"), "{e}");
        assert_eq!((e.line, e.column), (Some(3), Some(14)), "{e}");
        assert_eq!(e.message, "wrong type: found string \"6\"", "{e}");
        assert_eq!(
            e.expected.as_deref(),
            Some("a finite number 0 < x ≤ 600 s"),
            "{e}"
        );
    }

    /// Issue 16 item 5: `supply = "off"` in a `[[set]]` entry, the same.
    #[test]
    fn a_string_supply_in_a_set_entry_names_the_entry_key() {
        let e = err(&BASE.replace("engine = false", "supply = \"off\""));
        assert_eq!(e.key.as_deref(), Some("set[0].supply"), "{e}");
        assert_eq!((e.line, e.column), (Some(19), Some(10)), "{e}");
        assert_eq!(e.expected.as_deref(), Some("true or false"), "{e}");
        assert!(
            e.to_string()
                .starts_with("s.toml:19:10: key `set[0].supply`: wrong type"),
            "{e}"
        );
    }

    #[test]
    fn names_to_resolve_keep_their_place_in_the_file() {
        let text = BASE.replace("engine = true\n", "engine = true\naux_control = \"x\"\n");
        let s = Scenario::parse(&text, "s.toml").unwrap();
        assert_eq!(s.at.control, Some(Location { line: 4, column: 11 }));
        assert_eq!(s.at.vehicle, Some(Location { line: 5, column: 11 }));
        assert_eq!(s.at.aux_control, Some(Location { line: 8, column: 15 }));
        let e = s.name_error("control", "no such circuit");
        assert_eq!(e.to_string(), "s.toml:4:11: key `control`: no such circuit");
    }

    #[test]
    fn faults_parse_and_bad_ones_are_located() {
        let ok = format!("{BASE}[[fault]]\nt_s = 1.0\nelement = \"C1\"\nkind = \"welded\"\n[[fault]]\nt_s = 2.0\ncircuit = \"aux\"\nelement = \"V\"\nkind = \"voltage\"\nvoltage_v = 12.0\n");
        let s = Scenario::parse(&ok, "t").unwrap();
        assert_eq!(s.fault.len(), 2);
        assert_eq!(s.fault[0].line, 20);
        assert_eq!(
            s.fault[1].fault,
            Fault::Circuit {
                circuit: FaultCircuit::Aux,
                element: "V".into(),
                kind: crate::fault::CircuitFaultKind::Voltage(12.0)
            }
        );
        let e = err(&ok.replace("kind = \"welded\"", "kind = \"weldd\""));
        assert_eq!(e.key.as_deref(), Some("fault[0].kind"));
        assert!(e.expected.as_deref().unwrap().contains("did you mean `welded`"));
        let e = err(&ok.replace("voltage_v = 12.0\n", ""));
        assert_eq!(e.key.as_deref(), Some("fault[1].kind"));
        assert!(e.message.contains("needs voltage_v"), "{e}");
        // a plant part with a kind it cannot have, located at the kind
        let e = err(&ok.replace("element = \"C1\"", "element = \"main_valve\""));
        assert_eq!(
            (e.key.as_deref(), e.line),
            (Some("fault[0].kind"), Some(23)),
            "{e}"
        );
        assert!(e.expected.as_deref().unwrap().contains("stuck-left"), "{e}");
        // an offset needs its number
        let e = err(&ok.replace(
            "element = \"C1\"\nkind = \"welded\"",
            "element = \"P3\"\nkind = \"offset\"",
        ));
        assert!(e.message.contains("needs a number"), "{e}");
        let e = err(&ok.replace("circuit = \"aux\"", "circuit = \"other\""));
        assert_eq!(e.key.as_deref(), Some("fault[1].circuit"));
    }

    /// Single-line mutations of every built-in scenario parse or give a located error,
    /// never a panic.
    #[test]
    fn mutated_scenarios_never_panic_and_errors_are_located() {
        let junk = [
            "= \"x\"", "= -1", "= 1e400", "= nan", "= [1]", "= {}", "= true", "=",
        ];
        let mutations = sbs_testkit::Mutations {
            drop_line: true,
            replacements: &junk,
            ..Default::default()
        };
        for (name, text) in BUILTIN_SCENARIOS {
            for t in sbs_testkit::line_mutations(text, &mutations) {
                if let Err(e) = Scenario::parse(&t, name) {
                    assert!(e.line.is_some(), "{name}: no location for: {e}");
                }
            }
        }
    }

    #[test]
    fn guidance_entries_parse_and_a_stream_without_a_target_is_located() {
        let ok = format!(
            "{BASE}[[guidance]]\nt_s = 1.0\ntarget_deg = 20.0\n[[guidance]]\nt_s = 2.0\nrate_hz = 10.0\nstream = \"replay\"\n[[guidance]]\nt_s = 3.0\nstream = \"stop\"\n"
        );
        let s = Scenario::parse(&ok, "t.toml").unwrap();
        assert_eq!(s.guidance.len(), 3);
        assert_eq!(s.guidance[0].target_deg, Some(20.0));
        assert_eq!(s.guidance[0].rate_hz, DEFAULT_GUIDANCE_RATE_HZ);
        assert_eq!(s.guidance[0].stream, GuidanceStream::Send);
        assert_eq!((s.guidance[1].target_deg, s.guidance[1].rate_hz), (None, 10.0));
        assert_eq!(s.guidance[1].stream, GuidanceStream::Replay);
        assert_eq!(s.guidance[2].stream, GuidanceStream::Stop);
        // a stream with no target anywhere before it: located at the entry
        let e = err(&format!("{BASE}[[guidance]]\nt_s = 1.0\nstream = \"corrupt\"\n"));
        assert_eq!(e.key.as_deref(), Some("guidance[0].target_deg"), "{e}");
        assert!(e.line.is_some(), "{e}");
        // out of range and out of order
        let e = err(&ok.replace("rate_hz = 10.0", "rate_hz = 0.0"));
        assert_eq!(e.key.as_deref(), Some("guidance[1].rate_hz"), "{e}");
        let e = err(&ok.replace("t_s = 3.0", "t_s = 1.5"));
        assert_eq!(e.key.as_deref(), Some("guidance.t_s"), "{e}");
    }

    #[test]
    fn the_solver_keys_parse_and_default_to_the_adaptive_solver() {
        let s = Scenario::parse(BASE, "t.toml").unwrap();
        assert_eq!(s.solver, SolverSetting::default());
        assert_eq!(
            s.solver.plant_solver(),
            PlantSolver::adaptive(crate::system::DEFAULT_SOLVER_RTOL)
        );
        let fixed = Scenario::parse(
            &BASE.replace("engine = true\n", "engine = true\nsolver = \"fixed\"\n"),
            "t.toml",
        )
        .unwrap();
        assert_eq!(fixed.solver.plant_solver(), PlantSolver::Fixed);
        let text = BASE.replace(
            "engine = true\n",
            "engine = true\nsolver = \"adaptive\"\nsolver_rtol = 2e-4\n",
        );
        let s = Scenario::parse(&text, "t.toml").unwrap();
        assert_eq!(s.solver.kind, Some(SolverKind::Adaptive));
        assert_eq!(s.solver.rtol, Some(2e-4));
        match s.solver.plant_solver() {
            PlantSolver::Adaptive(t) => {
                assert_eq!(t.rtol, 2e-4);
                // the absolute tolerances scale with it, as with `--solver-rtol`
                assert!((t.atol_scale - 0.2).abs() < 1e-12, "{}", t.atol_scale);
            }
            other => panic!("{other:?}"),
        }
        // adaptive without a tolerance: the default's
        let text = BASE.replace("engine = true\n", "engine = true\nsolver = \"adaptive\"\n");
        let s = Scenario::parse(&text, "t.toml").unwrap();
        assert_eq!(
            s.solver.plant_solver(),
            PlantSolver::adaptive(crate::system::DEFAULT_SOLVER_RTOL)
        );
    }

    /// What a flag gives wins over the file, part by part; what it leaves out the file
    /// still sets.
    #[test]
    fn a_solver_flag_wins_over_the_file() {
        let file = SolverSetting {
            kind: Some(SolverKind::Adaptive),
            rtol: Some(1e-4),
        };
        let fixed_flag = SolverSetting {
            kind: Some(SolverKind::Fixed),
            rtol: None,
        };
        assert_eq!(file.or(fixed_flag).plant_solver(), PlantSolver::Fixed);
        let rtol_flag = SolverSetting {
            kind: None,
            rtol: Some(1e-2),
        };
        assert_eq!(file.or(rtol_flag).plant_solver(), PlantSolver::adaptive(1e-2));
        assert_eq!(file.or(SolverSetting::default()), file);
        // the file's tolerance serves `--solver adaptive` on a file that says nothing else
        let file_rtol = SolverSetting {
            kind: None,
            rtol: Some(1e-4),
        };
        let adaptive_flag = SolverSetting {
            kind: Some(SolverKind::Adaptive),
            rtol: None,
        };
        assert_eq!(
            file_rtol.or(adaptive_flag).plant_solver(),
            PlantSolver::adaptive(1e-4)
        );
    }

    #[test]
    fn a_bad_solver_or_tolerance_is_located_with_what_it_takes() {
        let with = |lines: &str| BASE.replace("engine = true\n", &format!("engine = true\n{lines}"));
        let e = err(&with("solver = \"adaptiv\"\n"));
        assert_eq!(e.key.as_deref(), Some("solver"), "{e}");
        assert_eq!((e.line, e.column), (Some(8), Some(10)), "{e}");
        assert_eq!(
            e.expected.as_deref(),
            Some("one of fixed, adaptive (did you mean `adaptive`?)"),
            "{e}"
        );
        assert!(
            e.to_string()
                .starts_with("s.toml:8:10: key `solver`: unknown solver `adaptiv`"),
            "{e}"
        );
        for bad in ["0.0", "-1e-3", "0.5", "nan", "inf"] {
            let e = err(&with(&format!("solver = \"adaptive\"\nsolver_rtol = {bad}\n")));
            assert_eq!(e.key.as_deref(), Some("solver_rtol"), "{bad}: {e}");
            assert_eq!((e.line, e.column), (Some(9), Some(15)), "{bad}: {e}");
            assert_eq!(
                e.expected.as_deref(),
                Some("a finite number 0 < x ≤ 0.1"),
                "{bad}: {e}"
            );
        }
        let e = err(&with("solver_rtol = \"1e-3\"\n"));
        assert_eq!(e.key.as_deref(), Some("solver_rtol"), "{e}");
        assert_eq!(e.line, Some(8), "{e}");
        assert_eq!(e.expected.as_deref(), Some("a finite number 0 < x ≤ 0.1"), "{e}");
    }

    #[test]
    fn lever_event_needs_exactly_one_target() {
        let e = err(&BASE.replace("travel_mm = 4.5", "travel_mm = 4.5\nposition = \"left\""));
        assert_eq!(e.key.as_deref(), Some("lever[1]"), "{e}");
    }

    #[test]
    fn speed_timeline_interpolates_and_holds() {
        let s = Speed::Timeline(vec![(1.0, 0.0), (3.0, 10.0)]);
        assert_eq!(s.at_kmh(0.0), 0.0);
        assert_eq!(s.at_kmh(2.0), 5.0);
        assert_eq!(s.at_kmh(9.0), 10.0);
    }

    #[test]
    fn a_ramp_is_found_where_the_speed_lies_on_a_line_and_nowhere_else() {
        // standstill to 2 s, a ramp to 10 km/h at 4 s, held to 6 s, a step to 5 km/h,
        // a ramp down to 0 at 8 s
        let s = Speed::Timeline(vec![
            (0.0, 0.0),
            (2.0, 0.0),
            (4.0, 10.0),
            (6.0, 10.0),
            (6.0, 5.0),
            (8.0, 0.0),
        ]);
        // inside the ramps; at a ramp's start at_kmh still gives the segment before
        let on_a_ramp = |t: f64| (t > 2.0 && t < 4.0) || (t > 6.0 && t < 8.0);
        for j in 0..=900 {
            let t = j as f64 * 0.01;
            match s.ramp_at(t) {
                Some((end_s, rate)) => {
                    // on the line from t to the segment's end, as at_kmh interpolates
                    for k in 0..=20 {
                        let u = t + (end_s - t) * k as f64 / 20.0;
                        let on_line = s.at_kmh(t) + rate * (u - t);
                        assert!((s.at_kmh(u) - on_line).abs() < 1e-9, "{u} s from {t} s");
                    }
                    assert!(on_a_ramp(t), "{t} s");
                }
                None => assert!(!on_a_ramp(t), "{t} s"),
            }
        }
        assert_eq!(s.ramp_at(3.0), Some((4.0, 5.0)));
        assert_eq!(s.ramp_at(7.0), Some((8.0, -2.5)));
        assert_eq!(Speed::Constant(3.0).ramp_at(1.0), None);
    }

    #[test]
    fn the_speed_is_held_exactly_to_where_held_until_says_and_no_further() {
        // standstill to 2 s, a ramp to 10 km/h at 4 s, held to 6 s, a step to 5 km/h
        // at 6 s (as a live host's speed step makes it), held to the end
        let s = Speed::Timeline(vec![(0.0, 0.0), (2.0, 0.0), (4.0, 10.0), (6.0, 10.0), (6.0, 5.0)]);
        let cases = [
            (0.0, 2.0),
            (1.3, 2.0),
            (2.0, 2.0),
            (3.0, 3.0),
            (4.0, 6.0),
            (5.5, 6.0),
            (6.0, 6.0),
        ];
        for (t, want) in cases {
            assert_eq!(s.held_until_s(t), want, "from {t} s");
        }
        assert_eq!(s.held_until_s(6.5), f64::INFINITY);
        assert_eq!(Speed::Constant(3.0).held_until_s(1.0), f64::INFINITY);
        // every sample up to it has the speed's bits, one just after it not
        for j in 0..=700 {
            let t = j as f64 * 0.01;
            let (v, until) = (s.at_kmh(t).to_bits(), s.held_until_s(t));
            let end = until.min(8.0);
            for k in 0..=100 {
                let u = t + (end - t) * k as f64 / 100.0;
                assert_eq!(s.at_kmh(u.min(end)).to_bits(), v, "{u} s in [{t}, {until}]");
            }
            if until.is_finite() {
                assert_ne!(s.at_kmh(until + 1e-9).to_bits(), v, "just after {until} from {t}");
            }
        }
    }
}
