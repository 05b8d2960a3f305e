//! The steering system as a [`Model`] for the search: the full co-simulation
//! (`sbs_sim::system::System`, copied at every branch with [`System::try_clone`]),
//! driven by the driver's and the environment's actions, each followed by a dwell.

use crate::bfs::{self, Model};
use crate::monitor::{Commands, Monitor, Property, Thresholds};
use sbs_sim::runner::{self, Prepared, RunError};
use sbs_sim::scenario::{AuxEvent, AuxPress, LeverEvent, LeverPosition, LeverTarget, Scenario, SetEvent};
use sbs_sim::system::{Steps, System};
use std::fmt;

/// Dwell times after an action, ms: 50 (a tap: shorter than a contactor's and a
/// valve's switching together, DESIGN.md §4), 300 (a short press: the wheels leave
/// the centre window, ≈ 18° at 60°/s) and 1500 (long enough for a full turn to the
/// limit, ≈ 1 s, and for the return to settle, [`Thresholds::settle_s`]).
pub const DWELLS_MS: [u32; 3] = [50, 300, 1500];

/// Simulated time before the first action, ms: the engine-driven pump brings the
/// line up to pressure from rest at t = 0 (the built-in scenarios' first move is at
/// 0.5 s too).
pub const WARM_UP_MS: u32 = 500;

/// Width of the wheel-angle bins of a search cell, deg (5°: 26 bins over ±65°).
/// Finer bins find the same counterexamples on the relay circuits at depth 3 and
/// multiply the cells (docs/hazards.md, "Cells").
pub const WHEEL_BIN_DEG: f64 = 5.0;

/// What the driver or the environment does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// The lever to a named position (paper Fig 7; docs/scenarios.md).
    Lever(LeverPosition),
    /// An auxiliary start switch held, or released (paper Fig 8).
    Aux(AuxPress),
    /// The main supply drops out.
    SupplyDrop,
    /// The main supply comes back.
    SupplyReturn,
}

/// One step of a sequence: an action, then a dwell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Move {
    /// The action.
    pub action: Action,
    /// How long nothing else happens after it, ms.
    pub dwell_ms: u32,
}

fn lever_name(p: LeverPosition) -> &'static str {
    match p {
        LeverPosition::Left => "left",
        LeverPosition::LeftHold => "left-hold",
        LeverPosition::Neutral => "neutral",
        LeverPosition::RightHold => "right-hold",
        LeverPosition::Right => "right",
    }
}

fn aux_name(a: AuxPress) -> &'static str {
    match a {
        AuxPress::Left => "left",
        AuxPress::Right => "right",
        AuxPress::None => "none",
    }
}

impl fmt::Display for Move {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.action {
            Action::Lever(p) => write!(f, "lever {}", lever_name(p))?,
            Action::Aux(a) => write!(f, "aux {}", aux_name(a))?,
            Action::SupplyDrop => write!(f, "supply off")?,
            Action::SupplyReturn => write!(f, "supply on")?,
        }
        write!(f, ", {} ms", self.dwell_ms)
    }
}

/// Which actions the search tries.
#[derive(Debug, Clone, PartialEq)]
pub struct Actions {
    /// Lever positions.
    pub lever: Vec<LeverPosition>,
    /// Auxiliary presses (`None` = release).
    pub aux: Vec<AuxPress>,
    /// Supply drop and return.
    pub supply: bool,
    /// Dwell times, ms.
    pub dwells_ms: Vec<u32>,
}

impl Default for Actions {
    /// Every named lever position, both auxiliary switches and their release, the
    /// supply's drop and return, each with every dwell of [`DWELLS_MS`].
    fn default() -> Self {
        Actions {
            lever: vec![
                LeverPosition::Neutral,
                LeverPosition::Left,
                LeverPosition::LeftHold,
                LeverPosition::Right,
                LeverPosition::RightHold,
            ],
            aux: vec![AuxPress::None, AuxPress::Left, AuxPress::Right],
            supply: true,
            dwells_ms: DWELLS_MS.to_vec(),
        }
    }
}

/// A state of the search: the system, the properties' monitor and the time, ms.
pub struct Node {
    sys: System,
    monitor: Monitor,
    t_ms: u64,
}

/// The steering system as a search model.
pub struct Steering {
    actions: Actions,
}

impl Steering {
    /// Run `sys` for `ms` logic steps, observing every row; the properties violated.
    fn dwell(sys: &mut System, monitor: &mut Monitor, ms: u32) -> Option<u64> {
        let before = monitor.violated();
        for _ in 0..ms {
            sys.step();
            sys.check_sane().ok()?;
            monitor.observe(&sys.row());
        }
        Some(monitor.violated() & !before)
    }
}

/// The discrete cell a state is hashed to.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Cell {
    /// The commands in force: lever, aux, supply.
    cmd: (u8, u8, bool),
    /// The monitor's timing bucket ([`Monitor::cell`]).
    monitor: (u8, bool, bool, u64),
    /// Mean wheel angle in bins of [`WHEEL_BIN_DEG`].
    wheel_bin: i32,
    /// The ring in front of P1, P2, P3 (the sensors' zones: what the circuits see).
    zones: [bool; 3],
    /// Main spool: −1, 0 or +1 (where it is heading: the direction the wheels move).
    spool: i8,
    /// Each valve coil energised (S-A, S-B, aux S-A, aux S-B), the contactors C1 and C2,
    /// the motor M, the shut-off valves closed, the lamp.
    discrete: [bool; 9],
    /// The ECU's diagnostic codes (bits), its idea of the position and its drive.
    ecu: String,
}

impl Model for Steering {
    type State = Node;
    type Action = Move;
    type Cell = Cell;

    fn properties(&self) -> usize {
        Property::ALL.len()
    }

    fn actions(&self, s: &Node) -> Vec<Move> {
        let c = s.monitor.commands();
        let mut acts: Vec<Action> = Vec::new();
        acts.extend(
            self.actions
                .lever
                .iter()
                .filter(|&&p| p != c.lever)
                .map(|&p| Action::Lever(p)),
        );
        acts.extend(
            self.actions
                .aux
                .iter()
                .filter(|&&a| a != c.aux)
                .map(|&a| Action::Aux(a)),
        );
        if self.actions.supply {
            acts.push(if c.supply_on {
                Action::SupplyDrop
            } else {
                Action::SupplyReturn
            });
        }
        acts.into_iter()
            .flat_map(|action| {
                self.actions
                    .dwells_ms
                    .iter()
                    .map(move |&dwell_ms| Move { action, dwell_ms })
            })
            .collect()
    }

    fn apply(&self, s: &Node, m: Move) -> Option<(Node, u64)> {
        let mut sys = s.sys.try_clone()?;
        let mut monitor = s.monitor.clone();
        // a time on the millisecond grid, written to the scenario file exactly
        let t_s = s.t_ms as f64 / 1000.0;
        let mut cmd = monitor.commands();
        match m.action {
            Action::Lever(p) => {
                cmd.lever = p;
                sys.push_lever(LeverEvent {
                    t_s,
                    target: LeverTarget::Position(p),
                })
                .ok()?;
            }
            Action::Aux(a) => {
                cmd.aux = a;
                sys.push_aux(AuxEvent { t_s, press: a }).ok()?;
            }
            Action::SupplyDrop | Action::SupplyReturn => {
                cmd.supply_on = m.action == Action::SupplyReturn;
                sys.push_set(SetEvent {
                    t_s,
                    supply: Some(cmd.supply_on),
                    ..SetEvent::default()
                })
                .ok()?;
            }
        }
        monitor.command(t_s, cmd);
        let violated = Self::dwell(&mut sys, &mut monitor, m.dwell_ms)?;
        Some((
            Node {
                sys,
                monitor,
                t_ms: s.t_ms + u64::from(m.dwell_ms),
            },
            violated,
        ))
    }

    fn cell(&self, s: &Node) -> Cell {
        let r = s.sys.row();
        let th = s.monitor.thresholds();
        let on = |i: f64| i >= th.pickup_current_a;
        let ecu = s
            .sys
            .ecu()
            .map(|e| format!("{:?}{:?}{:?}", e.position(), e.drive(), r.diag))
            .unwrap_or_default();
        Cell {
            cmd: {
                let c = s.monitor.commands();
                (c.lever as u8, c.aux as u8, c.supply_on)
            },
            monitor: s.monitor.cell(r.t_s),
            wheel_bin: (r.wheel_angle_deg / WHEEL_BIN_DEG).floor() as i32,
            zones: s.sys.plant().outputs().target_in_front,
            spool: (r.main_spool.round()) as i8,
            discrete: [
                on(r.sa_a),
                on(r.sb_a),
                on(r.aux_sa_a),
                on(r.aux_sb_a),
                r.c1_on,
                r.c2_on,
                r.aux_motor_on,
                r.v1_closure > 0.5 || r.v2_closure > 0.5,
                r.warning_on,
            ],
            ecu,
        }
    }
}

/// One violated property with its shortest sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// The property.
    pub property: Property,
    /// The shortest sequence found (every shorter one was searched).
    pub sequence: Vec<Move>,
    /// The scenario file that reproduces it (TOML text).
    pub scenario_toml: String,
    /// The scenario's name (its file is `NAME.toml`).
    pub scenario_name: String,
    /// Confirmed on the full model: the scenario file, run as `sbs simulate` runs it,
    /// violates the same property, checked on its trace.
    pub confirmed: bool,
    /// What the confirming run saw (or why it could not confirm).
    pub detail: String,
}

/// What a search found on one control.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The control searched (as given).
    pub control: String,
    /// The vehicle.
    pub vehicle: String,
    /// Depth searched (actions per sequence, at most).
    pub depth: usize,
    /// Distinct cells reached: the states explored.
    pub states: usize,
    /// Transitions simulated.
    pub transitions: usize,
    /// Transitions that left the model's sane region (not expanded).
    pub refused: usize,
    /// New cells per level.
    pub new_per_level: Vec<usize>,
    /// Every violated property with its shortest sequence, in property order.
    pub findings: Vec<Finding>,
}

/// Why a search could not run.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// The control, the vehicle or a file they name is bad input.
    #[error("{0}")]
    Input(#[from] RunError),
    /// The system cannot be searched (it violates a property at rest, or its
    /// controller cannot be copied).
    #[error("{0}")]
    Run(String),
}

/// The search's starting scenario: the control and vehicle, no events, the longest
/// duration a scenario may have (events are appended as the search goes).
fn base_scenario(control: &str, vehicle: &str) -> Result<Scenario, RunError> {
    let text = format!(
        "name = \"hazard-search\"\nduration_s = 600.0\ncontrol = {}\nvehicle = {}\n",
        toml_str(control),
        toml_str(vehicle)
    );
    Ok(Scenario::parse(&text, "<hazard search>")?)
}

fn toml_str(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

/// Search every sequence of at most `depth` moves of `actions` on `control` (a
/// built-in circuit, a netlist file or `ecu`) with `vehicle`, then write and confirm
/// a scenario per violated property.
pub fn search(control: &str, vehicle: &str, depth: usize, actions: Actions) -> Result<Report, SearchError> {
    let prepared = runner::prepare(&base_scenario(control, vehicle)?, None, None)?;
    let mut sys = prepared.system(Steps::default()).map_err(RunError::from)?;
    let mut monitor = Monitor::new(Thresholds::of(&prepared.plant));
    let warm = Steering::dwell(&mut sys, &mut monitor, WARM_UP_MS);
    let model = Steering { actions };
    let init = Node {
        sys,
        monitor,
        t_ms: u64::from(WARM_UP_MS),
    };
    let outcome = if warm == Some(0) && init.sys.try_clone().is_some() {
        bfs::search(&model, init, depth)
    } else {
        return Err(SearchError::Run(format!(
            "{control}: the system at rest violates a property, or its controller cannot be copied for the search"
        )));
    };
    let findings = outcome
        .counterexamples
        .iter()
        .flatten()
        .map(|c| {
            let property = Property::ALL[c.property];
            finding(&prepared, control, property, &c.sequence)
        })
        .collect();
    Ok(Report {
        control: control.to_string(),
        vehicle: vehicle.to_string(),
        depth: outcome.depth,
        states: outcome.states,
        transitions: outcome.transitions,
        refused: outcome.refused,
        new_per_level: outcome.new_per_level,
        findings,
    })
}

/// A file name part for a control: a built-in name as it is, a path by its stem.
fn control_stem(control: &str) -> String {
    std::path::Path::new(control)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(control)
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

fn finding(prepared: &Prepared, control: &str, property: Property, sequence: &[Move]) -> Finding {
    let scenario_name = format!("hazard-{}-{}", control_stem(control), property.name());
    let text = scenario_toml(&prepared.scenario, &scenario_name, property, sequence);
    let (confirmed, detail) = match confirm(&text, &scenario_name, property) {
        Ok(Some(v)) => (true, format!("at {:.3} s: {}", v.t_s, v.detail)),
        Ok(None) => (
            false,
            "the full-model run of the scenario file does not violate it".into(),
        ),
        Err(e) => (false, format!("the scenario file does not run: {e}")),
    };
    Finding {
        property,
        sequence: sequence.to_vec(),
        scenario_toml: text,
        scenario_name,
        confirmed,
        detail,
    }
}

/// The scenario file of a sequence: the warm-up, then each move at its time.
pub fn scenario_toml(base: &Scenario, name: &str, property: Property, sequence: &[Move]) -> String {
    let mut o = String::new();
    let seq: Vec<String> = sequence.iter().map(|m| m.to_string()).collect();
    o.push_str(&format!(
        "# Written by `sbs hazards search` (docs/hazards.md): the shortest sequence found that\n\
         # violates `{}` ({}).\n# Replay: sbs simulate THIS_FILE\n",
        property.name(),
        property.meaning()
    ));
    o.push_str(&format!("name = {}\n", toml_str(name)));
    o.push_str(&format!(
        "description = {}\n",
        toml_str(&format!(
            "Hazard search on {}: {} violates {}.",
            base.control,
            seq.join("; "),
            property.name()
        ))
    ));
    let end_ms = u64::from(WARM_UP_MS) + sequence.iter().map(|m| u64::from(m.dwell_ms)).sum::<u64>();
    o.push_str(&format!("duration_s = {:?}\n", end_ms as f64 / 1000.0));
    o.push_str(&format!("control = {}\n", toml_str(&base.control)));
    o.push_str(&format!("vehicle = {}\n", toml_str(&base.vehicle)));
    // the integration the search confirmed it with, so that the replay is that run
    o.push_str("solver = \"fixed\"\n");
    let mut t_ms = u64::from(WARM_UP_MS);
    let (mut lever, mut aux, mut set) = (String::new(), String::new(), String::new());
    for m in sequence {
        let t = format!("{:?}", t_ms as f64 / 1000.0);
        match m.action {
            Action::Lever(p) => lever.push_str(&format!(
                "\n[[lever]]\nt_s = {t}\nposition = \"{}\"\n",
                lever_name(p)
            )),
            Action::Aux(a) => aux.push_str(&format!("\n[[aux]]\nt_s = {t}\npress = \"{}\"\n", aux_name(a))),
            Action::SupplyDrop => set.push_str(&format!("\n[[set]]\nt_s = {t}\nsupply = false\n")),
            Action::SupplyReturn => set.push_str(&format!("\n[[set]]\nt_s = {t}\nsupply = true\n")),
        }
        t_ms += u64::from(m.dwell_ms);
    }
    o.push_str(&lever);
    o.push_str(&aux);
    o.push_str(&set);
    o
}

/// The commands of a scenario's events in force after `t_ms` (events at or before it).
fn commands_at(s: &Scenario, t_ms: u64) -> Commands {
    let due = |t_s: f64| (t_s * 1000.0).round() as u64 <= t_ms;
    let mut c = Commands::default();
    for e in s.lever.iter().filter(|e| due(e.t_s)) {
        if let LeverTarget::Position(p) = e.target {
            c.lever = p;
        }
    }
    for e in s.aux.iter().filter(|e| due(e.t_s)) {
        c.aux = e.press;
    }
    for e in s.set.iter().filter(|e| due(e.t_s)) {
        c.supply_on = e.supply.unwrap_or(c.supply_on);
    }
    c
}

/// Run a scenario file's text as `sbs simulate` does (parse, resolve, run on the full
/// model) and check `property` on its trace; the violation seen, if any.
pub fn confirm(
    text: &str,
    file: &str,
    property: Property,
) -> Result<Option<crate::monitor::Violation>, RunError> {
    let scenario = Scenario::parse(text, file)?;
    let prepared = runner::prepare(&scenario, None, None)?;
    let run = prepared
        .run(Steps::default(), |_| {})
        .map_err(|d| RunError::System(sbs_sim::system::SystemError::Controller(d.to_string())))?;
    let mut monitor = Monitor::new(Thresholds::of(&prepared.plant));
    let mut last = commands_at(&prepared.scenario, 0);
    for (i, row) in run.rows.iter().enumerate().skip(1) {
        // the row after step i−1, which started at (i − 1) ms
        let t_ms = i as u64 - 1;
        let c = commands_at(&prepared.scenario, t_ms);
        if c != last {
            monitor.command(t_ms as f64 / 1000.0, c);
            last = c;
        }
        if let Some(v) = monitor.observe(row).into_iter().find(|v| v.property == property) {
            return Ok(Some(v));
        }
    }
    Ok(None)
}
