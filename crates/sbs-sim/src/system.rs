//! The whole steer-by-switch system in one deterministic loop.
//!
//! One tick, in the order the signals flow (DESIGN.md §1, docs/simulation.md): the plant
//! owns the physics, the controller (any [`Controller`]: the relay circuits through
//! [`RelayController`], or a software one) only the logic.
//!
//! 1. **driver input**: the scenario's events due at this instant are applied (lever
//!    target, auxiliary switches, engine and supply states, faults);
//! 2. **switch box** (machine): the lever travel at this instant sets b1's and b2's
//!    tongues (b1 for + travel, b2 for −, or the Fig 7 lever box), the auxiliary
//!    switches the Fig 8 start switches';
//! 3. **sensors** (machine): the photo sensors' optics see the target ring where the
//!    plant left it; each output follows after its response time; a wheel-angle
//!    sensor, if fitted, samples the mean wheel angle when a sample is due, and a
//!    main-line pressure switch or transducer, if fitted, the pump pressure;
//! 4. **controller**: one tick with those inputs (the relay circuits: contactor timers,
//!    fuse heating, re-solve on any discrete change); out come the coil drives;
//! 5. **coil windings** (machine): each coil's current follows its drive with the
//!    winding's L/R lag;
//! 6. **valve, hydraulics, linkage, vehicle**: the coil currents (S-A, S-B, the
//!    auxiliary coils, the shut-off solenoids V) and the motor voltage are held over
//!    the logic step while the plant takes its fixed sub-steps; the ring position it
//!    reaches is the next tick's sensor input.
//!
//! Time steps: logic 1 ms (the relays, sensors and coils have time constants of 1–20 ms;
//! a sensor edge is seen at most 1 ms late, 0.13 mm of piston travel at full speed),
//! plant 0.1 ms (docs/plant.md), output every 1 ms by default. An event takes effect
//! at the logic tick nearest to its time. Nothing reads a clock: the same inputs give the
//! same trace bit for bit.
//!
//! Quiet stretches ([`Steps::skip_quiet`], issue 17): while the controller promises
//! quiet ([`Controller::quiet`]) and nothing it reads changes, [`System::run`] skips its
//! steps, and with the adaptive solver runs the plant ahead across many ticks, the
//! rows in between interpolated, whether the wheels move or not; the first tick at
//! which a photo sensor's beam or a valve armature would change ends the stretch there
//! (`System::run_ahead`). Anything else that changes inside a stretch rolls it back
//! and redoes it tick by tick (docs/performance.md, "Quiet stretches").

use crate::fault::{CircuitFaultKind, Fault, MachineFault};
use crate::lever::{LeverGeometry, LeverTimeline};
use crate::record::{
    first_tick_at_or_after, interpolate_from, ring_from, rows_read, set_current_fields, set_plant_fields,
    AheadChunk, Recording, RowOutputs,
};
use crate::relay::{Hardware, RelayController};
use crate::scenario::{AuxEvent, AuxPress, FaultCircuit, FaultEvent, LeverEvent, Scenario, SetEvent, Speed};
use crate::trace::TraceRow;
use sbs_circuit::netlist::{ContactKind, ElementKind};
use sbs_circuit::{ContactorFault, DiodeFault, ElementId, Netlist};
use sbs_control::{Coil, Controller, ControllerInputs, ControllerOutputs};
use sbs_hydraulics::params::PlantParams;
use sbs_hydraulics::plant::{Plant, PlantInputs, PlantOutputs, PlantSnapshot};
use sbs_hydraulics::{Adaptive, PlantFault};
pub use sbs_hydraulics::{AdaptiveStats, AdaptiveTolerances};
use sbs_machine::winding::step_unsettled;
use sbs_machine::{Button, CoilFault, Machine, SHORTED_COIL_RESISTANCE_OHM};

/// Resistance the wiring sees across an open motor winding, Ω (the insulation's:
/// nothing flows).
const OPEN_WINDING_OHM: f64 = 1e9;

/// How the plant is integrated over each logic step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum PlantSolver {
    /// [`Steps::plant_substeps`] equal steps per logic step (0.1 ms by default,
    /// docs/plant.md): the reference, and what the golden figures pin.
    #[default]
    Fixed,
    /// Error-controlled steps ([`sbs_hydraulics::Adaptive`]: the plant's step with
    /// Richardson extrapolation), none longer than one logic step, the step size
    /// carried from one logic step to the next and restarted small at each
    /// discontinuity of the plant's inputs (an armature picks up or releases, the
    /// engine, the motor voltage or the speed changes).
    Adaptive(AdaptiveTolerances),
}

/// The co-simulation's relative tolerance for the adaptive solver when a run names
/// none (`solver_rtol` in a scenario, `sbs simulate --solver-rtol`): 3e-3. Measured
/// on every built-in run against the 10 µs reference (tests/solver_accuracy.rs;
/// docs/performance.md, "The default tolerance"): at 3e-3 the worst wheel-angle trace
/// error is 0.04 % (bound 1 %), the worst limit or centring difference 0.002°
/// (bound 0.02°), every event within a tick, each as good as or better than the fixed
/// 0.1 ms step's; 1e-2 breaks the 0.02° bound (engine-stall-mid-turn's held angle
/// 0.024° off), so 3e-3 keeps a factor of three. It takes a third fewer plant
/// evaluations than 1e-3 on `mixed-60s`. The plant alone keeps its own default
/// ([`AdaptiveTolerances::default`], 1e-3), which its tests pin.
pub const DEFAULT_SOLVER_RTOL: f64 = 3e-3;

/// The co-simulation's longest adaptive plant step, s: 0.2 s, a chunk of the record
/// ([`crate::record`]'s 200 ticks; the plant alone keeps 20 ms,
/// [`AdaptiveTolerances::max_step_s`]). It matters only inside quiet stretches, where
/// the plant runs ahead across ticks; the error control takes the steps down wherever
/// the oil or the wheels move, and on a curve it holds the bow of each step's chord
/// (the rows between two accepted states are read on it) to the position tolerance
/// (3 mm at the default rtol; `sbs_hydraulics::adaptive`, the path's bow). Against
/// the 50 ms it was, the longer step takes 7 % fewer plant evaluations on `mixed-60s`
/// (11 % on the benchmark's turn, at rest) with the accuracy test's figures unchanged
/// to their printed digits. What it costs is in the rows' path: `mixed-60s`'s stays
/// within 13 mm of the fixed run's over its 75 m (the largest distance between the
/// two traces' x, y; 9.8 mm before the fifth stage's cuts of the plant's kinks,
/// docs/performance.md), and `circle-10kmh`'s
/// `path_radius_m`, the rows' polyline length over the heading change, is 4.78616 m
/// against the fixed run's 4.78677 m (4.78668 m at 50 ms): 1.3e-4 short, the chords'
/// length against the arc's.
pub const DEFAULT_MAX_STEP_S: f64 = 0.2;

impl PlantSolver {
    /// The adaptive solver with the plant's default tolerances
    /// ([`AdaptiveTolerances::default`]) but `rtol`, the absolute tolerances scaled
    /// with it (those of [`sbs_hydraulics::adaptive::ABS_TOL`] at rtol 1e-3), and the
    /// co-simulation's longest step [`DEFAULT_MAX_STEP_S`] (outside quiet stretches a
    /// step never spans more than one logic step).
    pub fn adaptive(rtol: f64) -> Self {
        PlantSolver::Adaptive(AdaptiveTolerances {
            rtol,
            atol_scale: rtol / AdaptiveTolerances::default().rtol,
            max_step_s: DEFAULT_MAX_STEP_S,
            ..AdaptiveTolerances::default()
        })
    }

    /// The name `sbs simulate --solver` and `summary.json` use.
    pub fn name(&self) -> &'static str {
        match self {
            PlantSolver::Fixed => "fixed",
            PlantSolver::Adaptive(_) => "adaptive",
        }
    }
}

/// What the plant's integration did over a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IntegrationCounts {
    /// Plant steps accepted (fixed: every sub-step), those of a stretch run ahead
    /// (`System::run_ahead`) integrated past an event and redone included; a stretch
    /// of the tick-by-tick fast-forward that is rolled back takes its steps with it.
    pub steps: u64,
    /// Trial steps rejected by the error control (0 for the fixed solver).
    pub rejected: u64,
    /// Plant steps evaluated (adaptive: three per trial; fixed: = `steps`), counted as
    /// `steps` are.
    pub plant_evaluations: u64,
    /// Discrete events: logic steps at which a valve armature picked up or released
    /// (what a lever command, a sensor edge or a contactor does to the plant), or a
    /// scenario aux-switch, set or fault event was applied.
    pub events: u64,
    /// Logic ticks inside quiet stretches whose controller step was skipped
    /// ([`Steps::skip_quiet`]); ticks of a stretch that was rolled back are not counted.
    pub ticks_skipped: u64,
    /// Quiet stretches taken to their end.
    pub stretches: u64,
    /// Quiet stretches rolled back because an input of the controller (or of the
    /// plant) changed inside them, and redone tick by tick.
    pub stretches_rolled_back: u64,
}

/// Step sizes of the co-simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steps {
    /// Logic (circuit) step, s. Default 1 ms.
    pub logic_s: f64,
    /// Plant sub-steps per logic step. Default 10 (0.1 ms).
    pub plant_substeps: u32,
    /// Output interval of the returned trace in logic steps. Default 1 (every 1 ms).
    /// The summary is always computed from every logic step.
    pub output_every: u32,
    /// How the plant is integrated. Default [`PlantSolver::Fixed`].
    pub solver: PlantSolver,
    /// Fast-forward through quiet stretches in [`System::run`] (issue 17): while the
    /// controller promises quiet ([`Controller::quiet`]) and nothing it reads changes,
    /// its steps are skipped; with [`PlantSolver::Adaptive`] the plant then takes
    /// steps across many ticks and the skipped ticks' rows are interpolated from the
    /// integrator's states (with [`PlantSolver::Fixed`] it keeps its sub-steps, so the
    /// run is the same bit for bit: what the tests use to check the rule). Default
    /// false, so the fixed solver stays the reference; [`Steps::with_solver`] turns
    /// it on with the adaptive solver. The rule and its checks: docs/performance.md,
    /// "Quiet stretches".
    pub skip_quiet: bool,
}

impl Default for Steps {
    fn default() -> Self {
        Self {
            logic_s: 1e-3,
            plant_substeps: 10,
            output_every: 1,
            solver: PlantSolver::Fixed,
            skip_quiet: false,
        }
    }
}

impl Steps {
    /// The default steps with `solver`, fast-forwarding through quiet stretches with
    /// the adaptive solver ([`Steps::skip_quiet`]) and not with the fixed one.
    pub fn with_solver(solver: PlantSolver) -> Self {
        Self {
            solver,
            skip_quiet: matches!(solver, PlantSolver::Adaptive(_)),
            ..Self::default()
        }
    }
}

/// Longest quiet stretch taken at once, logic ticks (1 s at 1 ms): a rolled-back
/// stretch is redone tick by tick up to the tick where the change was seen, so a
/// longer one costs more only when it fails late; 1 s keeps that bounded.
const MAX_STRETCH_TICKS: u64 = 1000;

/// Shortest quiet stretch worth taking by the tick-by-tick fast-forward, logic ticks:
/// below it the copy of the system taken for a rollback costs more than the plant
/// steps saved.
const MIN_STRETCH_TICKS: u64 = 20;

/// Shortest quiet stretch worth running ahead ([`System::run_ahead`]), logic ticks:
/// its backup is the plant's snapshot, not a copy of the system, so shorter gaps pay.
/// On mixed-60s 10 ticks skip 168 more ticks in 12 more stretches than 20 and take
/// 4 % fewer instructions; 5 finds no gap more.
const MIN_AHEAD_TICKS: u64 = 10;

/// When the plant counts as settled for a stretch (checked over the last logic tick
/// before it): the rod slower than this, m/s. 1 mm/s is 1/140 of the rod's full speed
/// (0.137 m/s) and 1 µm per tick; it admits the slow creep left after a stop (on the
/// benchmark turn ≤ 0.3 mm/s at the limit, ≤ 0.06 mm/s after the return) and
/// excludes every steering motion. Only a prediction (see [`System::settled`]).
const SETTLED_ROD_SPEED_M_PER_S: f64 = 1e-3;

/// Settled: no pressure (pump, auxiliary, chambers A and B) changed by more than this
/// over the last tick, Pa (0.1 bar per ms). A valve switching moves the pump line by
/// 10–20 bar in its first tick; the leakage settling left after it (chambers and
/// auxiliary line, ≤ 2–10 kPa per ms on the benchmark turn, decaying over seconds)
/// is smooth, and what the long steps are for.
const SETTLED_PRESSURE_STEP_PA: f64 = 1e4;

/// Settled: neither spool nor shut-off closure moved by more than this over the last
/// tick (fraction of travel): the valves at rest, 1e-3 of the adaptive solver's
/// absolute tolerance on them (1e-4).
const SETTLED_SPOOL_STEP: f64 = 1e-7;

/// A problem building the system from its parts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SystemError {
    /// The control circuit lacks something the coupling needs.
    #[error("control circuit `{circuit}`: {what}")]
    Circuit {
        /// Netlist name.
        circuit: String,
        /// What is missing or wrong.
        what: String,
    },
    /// The plant parameters are not usable: the field and the check it failed.
    #[error("plant parameters: {0}")]
    Plant(sbs_hydraulics::params::ParamError),
    /// A vehicle's description does not give a usable plant.
    #[error("vehicle `{vehicle}`: {error}")]
    Vehicle {
        /// The vehicle's name.
        vehicle: String,
        /// The field and the check it failed.
        error: sbs_hydraulics::params::ParamError,
    },
    /// The controller does not fit the co-simulation: its tick is not a whole number
    /// of logic steps, or the machine gives it no lever geometry.
    #[error("controller: {0}")]
    Controller(String),
    /// A scenario fault names an element the circuit does not have, or a fault kind
    /// that element cannot have.
    #[error("{file}:{line}: [[fault]] {what}")]
    Fault {
        /// Scenario file.
        file: String,
        /// Line of the `[[fault]]` entry.
        line: usize,
        /// What is wrong.
        what: String,
    },
}

/// Why a run stopped before its end: the state left the region where the model means
/// anything. A diverging or unphysical run is an error, never a trace of numbers
/// (issue 16).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "simulation stopped at t = {t_s:.4} s: {quantity} = {value:.1} {unit}, {why}; likely input: {likely}"
)]
pub struct Divergence {
    /// Simulated time of the first logic step whose state failed the check, s.
    pub t_s: f64,
    /// The quantity, as named in the trace (e.g. `pump_pressure_bar`).
    pub quantity: &'static str,
    /// Its value, in `unit`.
    pub value: f64,
    /// Unit of `value`.
    pub unit: &'static str,
    /// The bound it broke.
    pub why: String,
    /// The vehicle keys (or other input) most likely to blame.
    pub likely: &'static str,
}

/// Nodal-solve counters of the relay circuits (summed over main and auxiliary).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SolverCounts {
    /// Solves that produced a non-finite voltage.
    pub failed: u64,
    /// Solves whose diode states did not settle.
    pub unconverged: u64,
}

/// Limits of a sane state, fixed when the system is built.
#[derive(Debug, Clone, Copy)]
struct SaneBounds {
    /// No pressure may exceed this, Pa: 10× the highest relief setting. A relief valve
    /// sized for its pump holds the line within its override of the setting, and a
    /// load on a locked cylinder raises a chamber by F/A, a few times the relief at
    /// most; ten times is far outside anything the paper's system does.
    pressure_pa: f64,
    /// The highest relief setting, Pa (for the message).
    relief_pa: f64,
    /// Largest rod travel from centre, m: the half stroke plus 5 mm. The end stops
    /// (5e7 N/m by default) give way 0.24 mm at the default relief force; 5 mm means
    /// the piston went through its stop.
    travel_m: f64,
}

impl SaneBounds {
    fn of(p: &PlantParams) -> Self {
        let h = &p.hydraulics;
        let relief_pa = h.relief_pressure_pa.max(h.aux_relief_pressure_pa);
        Self {
            pressure_pa: 10.0 * relief_pa,
            relief_pa,
            travel_m: h.cylinder_half_stroke_m + 5e-3,
        }
    }
}

/// A scenario fault resolved on its target (the circuit elements to their handles).
#[derive(Debug, Clone, Copy)]
enum Resolved {
    /// A contactor of the relay circuits.
    Contactor(FaultCircuit, ElementId, ContactorFault),
    /// A supply of the relay circuits (its voltage, V).
    Voltage(FaultCircuit, ElementId, f64),
    /// A fuse of the relay circuits blown.
    FuseBlown(FaultCircuit, ElementId),
    /// A diode of the relay circuits open or shorted.
    Diode(FaultCircuit, ElementId, DiodeFault),
    /// A physical part of the machine, whatever controller reads or drives it.
    Machine(MachineFault),
    /// A part of the hydraulics.
    Plant(PlantFault),
}

/// Resolve a fault entry. `netlists` are the relay circuits (main, aux), `None` for a
/// software controller, which has no contactors, fuses or netlist supplies: only the
/// machine's and the plant's parts take faults then.
fn resolve_fault(
    e: &FaultEvent,
    netlists: Option<(&Netlist, &Netlist)>,
    file: &str,
) -> Result<Resolved, SystemError> {
    let err = |what: String| SystemError::Fault {
        file: file.to_string(),
        line: e.line,
        what,
    };
    let (circuit, element, kind) = match &e.fault {
        Fault::Machine(m) => return Ok(Resolved::Machine(*m)),
        Fault::Plant(p) => return Ok(Resolved::Plant(*p)),
        Fault::Circuit {
            circuit,
            element,
            kind,
        } => (*circuit, element, *kind),
    };
    let Some((main, aux)) = netlists else {
        return Err(err(format!(
            "element `{element}`: a software controller has no relay-circuit elements; the machine's \
             and the plant's parts take faults (`sbs faults list`)"
        )));
    };
    let netlist = match circuit {
        FaultCircuit::Main => main,
        FaultCircuit::Aux => aux,
    };
    let id = netlist.element_id(element).ok_or_else(|| {
        err(format!(
            "element `{element}`: circuit `{}` has no such element, and it is no part of the machine or \
             plant (`sbs faults list`)",
            netlist.name
        ))
    })?;
    let what = &netlist.elements[id.index()].kind;
    match (what, kind) {
        (ElementKind::Contactor(_), CircuitFaultKind::Contactor(f)) => {
            Ok(Resolved::Contactor(circuit, id, f))
        }
        (ElementKind::Supply(_), CircuitFaultKind::Voltage(v)) => Ok(Resolved::Voltage(circuit, id, v)),
        (ElementKind::Fuse(_), CircuitFaultKind::FuseBlown) => Ok(Resolved::FuseBlown(circuit, id)),
        (ElementKind::Diode(_), CircuitFaultKind::Diode(f)) => Ok(Resolved::Diode(circuit, id, f)),
        (ElementKind::Diode(_), CircuitFaultKind::Contactor(ContactorFault::None)) => {
            Ok(Resolved::Diode(circuit, id, DiodeFault::None))
        }
        _ => Err(err(format!(
            "this kind does not apply to `{element}` ({}); contactors take ok, coil-open, coil-short, \
             welded, wont-pick-up, wont-drop-out; fuses blown; diodes open, short; supplies voltage",
            match what {
                ElementKind::Contactor(_) => "a contactor",
                ElementKind::Supply(_) => "a supply",
                ElementKind::Fuse(_) => "a fuse",
                ElementKind::Diode(_) => "a diode",
                _ => "an element that takes no faults",
            }
        ))),
    }
}

/// The push-button switch a tongue fault names: the main switch box's b1/b2 or the
/// auxiliary start switches.
fn switch_of(machine: &mut Machine, aux: bool, right: bool) -> &mut Button {
    match (aux, right) {
        (false, false) => &mut machine.switch_box.b1,
        (false, true) => &mut machine.switch_box.b2,
        (true, false) => &mut machine.aux_b1,
        (true, true) => &mut machine.aux_b2,
    }
}

/// Every tongue fault of the scenario names a tongue its switch has (a located
/// error otherwise, with the entry's line).
fn check_tongue_faults(scenario: &Scenario, machine: &Machine) -> Result<(), SystemError> {
    for e in &scenario.fault {
        if let Fault::Machine(MachineFault::Tongue {
            aux, right, tongue, ..
        }) = e.fault
        {
            let b = match (aux, right) {
                (false, false) => &machine.switch_box.b1,
                (false, true) => &machine.switch_box.b2,
                (true, false) => &machine.aux_b1,
                (true, true) => &machine.aux_b2,
            };
            let n = b.tongues().len();
            if usize::from(tongue) >= n {
                return Err(SystemError::Fault {
                    file: scenario.file.clone(),
                    line: e.line,
                    what: format!(
                        "{}`{}` has {n} tongues, not {}; expected value = 1..{n}",
                        if aux { "aux/" } else { "" },
                        if right { "b2" } else { "b1" },
                        tongue + 1
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Where the lever's named positions sit on this circuit: full travel of b1 (or the
/// lever), and the hold point halfway between where the last stop (NC) contact has
/// opened and the first start (NO) contact closes.
pub fn lever_geometry(netlist: &Netlist) -> Result<LeverGeometry, SystemError> {
    let err = |what: String| SystemError::Circuit {
        circuit: netlist.name.clone(),
        what,
    };
    let button = netlist
        .elements
        .iter()
        .find_map(|e| match &e.kind {
            ElementKind::Button(b) if e.name == "b1" || netlist.actuators[b.actuator].name == "lever" => {
                Some(b)
            }
            _ => None,
        })
        .ok_or_else(|| err("no button b1 (or lever) to steer left with".into()))?;
    let stop = button
        .contacts
        .iter()
        .filter(|c| c.contact.kind == ContactKind::NormallyClosed)
        .map(|c| c.at_mm)
        .fold(f64::NEG_INFINITY, f64::max);
    let start = button
        .contacts
        .iter()
        .filter(|c| c.contact.kind == ContactKind::NormallyOpen)
        .map(|c| c.at_mm)
        .fold(f64::INFINITY, f64::min);
    geometry(button.travel_mm, stop, start)
        .ok_or_else(|| err("b1 has no start (normally open) contact".into()))
}

/// The lever geometry of the machine's switch b1 (as [`lever_geometry`] for a netlist).
pub fn button_geometry(b1: &Button) -> Option<LeverGeometry> {
    let t = b1.tongues();
    let stop = t
        .iter()
        .filter(|k| k.normally_closed)
        .map(|k| k.at_mm)
        .fold(f64::NEG_INFINITY, f64::max);
    let start = t
        .iter()
        .filter(|k| !k.normally_closed)
        .map(|k| k.at_mm)
        .fold(f64::INFINITY, f64::min);
    geometry(b1.travel_mm, stop, start)
}

fn geometry(full_mm: f64, stop: f64, start: f64) -> Option<LeverGeometry> {
    if !start.is_finite() {
        return None;
    }
    let hold_mm = if stop.is_finite() && stop < start {
        0.5 * (stop + start)
    } else {
        0.5 * start
    };
    Some(LeverGeometry { full_mm, hold_mm })
}

/// Inputs a host sets directly (an FMU's importer, the live page), overriding the
/// scenario's timelines from the next step on; `None` leaves an input to the scenario.
/// The values hold until set again.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ExternalInputs {
    /// Lever travel, mm, + = left (b1), − = right (b2); reached at once (a host that
    /// wants a ramp sets it every step). The driver's power uses its backward difference.
    pub lever_travel_mm: Option<f64>,
    /// The auxiliary start switch held.
    pub aux_press: Option<AuxPress>,
    /// Engine (main pump) running.
    pub engine_on: Option<bool>,
    /// Main supply on.
    pub supply_on: Option<bool>,
    /// Auxiliary supply on.
    pub aux_supply_on: Option<bool>,
    /// Vehicle speed, km/h.
    pub speed_kmh: Option<f64>,
}

impl ExternalInputs {
    /// `self` with every input `other` sets replaced by `other`'s.
    fn overridden_by(self, other: ExternalInputs) -> Self {
        Self {
            lever_travel_mm: other.lever_travel_mm.or(self.lever_travel_mm),
            aux_press: other.aux_press.or(self.aux_press),
            engine_on: other.engine_on.or(self.engine_on),
            supply_on: other.supply_on.or(self.supply_on),
            aux_supply_on: other.aux_supply_on.or(self.aux_supply_on),
            speed_kmh: other.speed_kmh.or(self.speed_kmh),
        }
    }
}

/// What runs the logic.
enum Control {
    /// The relay circuits (their contactors and supplies take faults; the trace shows
    /// C1, C2).
    Relay(Box<RelayController>),
    /// The software ECU, held by its type so that the system can be copied
    /// ([`System::try_clone`]), with the skip promise made on its behalf.
    Ecu(Box<EcuRun>),
    /// Any other controller.
    Other(Box<dyn Controller>),
}

/// The software ECU in the co-simulation, with the skip promise
/// ([`Controller::quiet`]) the ECU leaves to its caller: its last step left it settled
/// ([`sbs_ecu::Ecu::settled`]) and left its whole state as it found it (a copy taken
/// before the step, when the step before had ended settled, compares equal). The
/// fast-forward then skips its steps as it does the relay circuits'; the test
/// `fast_forward_with_the_fixed_solver_is_the_tick_by_tick_run_bit_for_bit` and the
/// generated runs of `the_ecu_s_quiet_stretches_keep_generated_runs_bit_for_bit_with_the_fixed_step`
/// hold the runs to the tick-by-tick ones bit for bit.
#[derive(Debug, Clone)]
pub(crate) struct EcuRun {
    ecu: sbs_ecu::Ecu,
    quiet: bool,
}

impl Controller for EcuRun {
    fn tick_s(&self) -> f64 {
        self.ecu.tick_s()
    }

    fn step(&mut self, now_s: f64, inputs: &ControllerInputs) -> ControllerOutputs {
        let before = self.ecu.settled().then(|| self.ecu.clone());
        let out = self.ecu.step(now_s, inputs);
        self.quiet = self.ecu.settled() && before.is_some_and(|b| b == self.ecu);
        out
    }

    fn quiet(&self) -> bool {
        self.quiet
    }

    fn reads_coil_currents(&self) -> bool {
        self.ecu.reads_coil_currents()
    }

    fn motor_terminals(&mut self, armature_resistance_ohm: f64, back_emf_v: f64) {
        self.ecu.motor_terminals(armature_resistance_ohm, back_emf_v)
    }

    fn motor_source(&self) -> Option<(f64, f64)> {
        self.ecu.motor_source()
    }
}

impl Control {
    fn controller(&mut self) -> &mut dyn Controller {
        match self {
            Control::Relay(r) => r.as_mut(),
            Control::Ecu(e) => e.as_mut(),
            Control::Other(c) => c.as_mut(),
        }
    }

    fn controller_ref(&self) -> &dyn Controller {
        match self {
            Control::Relay(r) => r.as_ref(),
            Control::Ecu(e) => e.as_ref(),
            Control::Other(c) => c.as_ref(),
        }
    }

    /// The controller's skip promise after its last step ([`Controller::quiet`]).
    fn quiet(&self) -> bool {
        self.controller_ref().quiet()
    }

    /// Whether the controller reads the coil current sense
    /// ([`Controller::reads_coil_currents`]).
    fn reads_coil_currents(&self) -> bool {
        self.controller_ref().reads_coil_currents()
    }

    /// What the controller's wiring puts behind the auxiliary motor
    /// ([`Controller::motor_source`]).
    fn motor_source(&self) -> Option<(f64, f64)> {
        self.controller_ref().motor_source()
    }

    /// A copy, when the controller's type is known (the relay circuits, the ECU).
    fn try_clone(&self) -> Option<Control> {
        match self {
            Control::Relay(r) => Some(Control::Relay(r.clone())),
            Control::Ecu(e) => Some(Control::Ecu(e.clone())),
            Control::Other(_) => None,
        }
    }
}

/// The coupled system.
pub struct System {
    scenario: Scenario,
    steps: Steps,
    control: Control,
    /// Logic ticks per controller tick.
    control_every: u64,
    outputs: ControllerOutputs,
    machine: Machine,
    supply_v: f64,
    aux_supply_v: f64,
    supply_on: bool,
    aux_supply_on: bool,
    plant: Plant,
    lever: LeverTimeline,
    spring_n_per_m: f64,
    engine_speed_rpm: f64,
    engine_on: bool,
    aux_press: AuxPress,
    next_aux: usize,
    next_set: usize,
    faults: Vec<(f64, Resolved)>,
    next_fault: usize,
    tick: u64,
    out: PlantOutputs,
    lever_mm: f64,
    lever_rate_mm_s: f64,
    bounds: SaneBounds,
    /// The auxiliary motor's k, V·s/rad (its back-EMF is the wiring's concern).
    motor_emf_constant_v_s: f64,
    /// What a host set directly ([`System::set_external`]).
    external: ExternalInputs,
    /// The auxiliary motor's winding is open (a fault): no current, no torque.
    motor_open: bool,
    /// When a supply drop (a fault) ends, s.
    supply_back_at_s: Option<f64>,
    /// When an auxiliary supply drop ends, s.
    aux_supply_back_at_s: Option<f64>,
    /// The scenario's guidance command stream (`[[guidance]]`).
    guidance: crate::guidance::GuidanceSender,
    /// The adaptive integrator's memory ([`PlantSolver::Adaptive`]).
    adaptive: Option<Adaptive>,
    /// What the integration did so far.
    counts: IntegrationCounts,
    /// The controller's inputs at its last step and the motor terminals set before it
    /// (what the skip rule compares against); `None` before the first step.
    last_step: Option<(ControllerInputs, (f64, f64))>,
    /// The plant's inputs over the last logic step.
    last_plant_inputs: PlantInputs,
    /// The plant's outputs one logic step before `out` (the settled check).
    prev_out: PlantOutputs,
    /// No quiet stretch is tried before this tick (after a rollback).
    skip_retry_at: u64,
    /// Ticks to wait after the next rollback (doubles on each, back to the minimum
    /// after a stretch that held).
    skip_backoff_ticks: u64,
    /// The buffers of a stretch's chunk ([`System::run_ahead`]), kept across chunks and
    /// stretches so a run allocates them once. Their contents between stretches mean
    /// nothing.
    ahead_scratch: AheadScratch,
}

/// What [`System::run_ahead`] builds a chunk in: the integrator's accepted states
/// (plant time, outputs) and the plant's snapshot at those an event's tick may be
/// reached from (a resumption from the state before the tick). A chunk keeps only the
/// states its rows read ([`rows_read`]).
#[derive(Debug, Default)]
struct AheadScratch {
    samples: Vec<(f64, PlantOutputs)>,
    /// (index in `samples`, the plant's snapshot there), from the start of the first
    /// step over which a photo sensor may not hold on: the states before it hold at
    /// every tick, so no event's tick is reached from them.
    snapshots: Vec<(usize, PlantSnapshot)>,
    /// The states a chunk keeps, before they are copied to it at their number.
    kept: Vec<(f64, RowOutputs)>,
}

impl System {
    /// Build the system with the relay circuits as its controller, on the machine they
    /// are wired to ([`Hardware::of_circuits`]). `spring_n_per_m` is the push-button
    /// spring K (for the driver's power).
    pub fn new(
        scenario: &Scenario,
        main_netlist: &Netlist,
        aux_netlist: &Netlist,
        plant_params: PlantParams,
        spring_n_per_m: f64,
        steps: Steps,
    ) -> Result<System, SystemError> {
        let geometry = lever_geometry(main_netlist)?;
        let hardware = Hardware::of_circuits(main_netlist, aux_netlist, &plant_params)?;
        let relay = RelayController::new(main_netlist, aux_netlist, steps.logic_s)?;
        check_tongue_faults(scenario, &hardware.machine)?;
        let faults = scenario
            .fault
            .iter()
            .map(|e| resolve_fault(e, Some((main_netlist, aux_netlist)), &scenario.file).map(|f| (e.t_s, f)))
            .collect::<Result<Vec<_>, _>>()?;
        Self::build(
            scenario,
            hardware,
            Control::Relay(Box::new(relay)),
            faults,
            geometry,
            plant_params,
            spring_n_per_m,
            steps,
        )
    }

    /// Build the system with any controller on the given machine. Scenario faults may
    /// name the machine's photo sensors only (a software controller has no contactors
    /// or netlist supplies). The lever's named positions come from the switch box's b1.
    pub fn with_controller(
        scenario: &Scenario,
        hardware: Hardware,
        controller: Box<dyn Controller>,
        plant_params: PlantParams,
        spring_n_per_m: f64,
        steps: Steps,
    ) -> Result<System, SystemError> {
        Self::with_control(
            scenario,
            hardware,
            Control::Other(controller),
            plant_params,
            spring_n_per_m,
            steps,
        )
    }

    /// [`System::with_controller`] with the software ECU, held by its type so that
    /// the system can be copied ([`System::try_clone`]); it runs exactly as the same
    /// ECU through `with_controller` does.
    pub fn with_ecu(
        scenario: &Scenario,
        hardware: Hardware,
        ecu: sbs_ecu::Ecu,
        plant_params: PlantParams,
        spring_n_per_m: f64,
        steps: Steps,
    ) -> Result<System, SystemError> {
        Self::with_control(
            scenario,
            hardware,
            Control::Ecu(Box::new(EcuRun { ecu, quiet: false })),
            plant_params,
            spring_n_per_m,
            steps,
        )
    }

    fn with_control(
        scenario: &Scenario,
        hardware: Hardware,
        control: Control,
        plant_params: PlantParams,
        spring_n_per_m: f64,
        steps: Steps,
    ) -> Result<System, SystemError> {
        let geometry = button_geometry(&hardware.machine.switch_box.b1)
            .ok_or_else(|| SystemError::Controller("switch b1 has no start (normally open) tongue".into()))?;
        check_tongue_faults(scenario, &hardware.machine)?;
        let faults = scenario
            .fault
            .iter()
            .map(|e| resolve_fault(e, None, &scenario.file).map(|f| (e.t_s, f)))
            .collect::<Result<Vec<_>, _>>()?;
        Self::build(
            scenario,
            hardware,
            control,
            faults,
            geometry,
            plant_params,
            spring_n_per_m,
            steps,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn build(
        scenario: &Scenario,
        hardware: Hardware,
        mut control: Control,
        faults: Vec<(f64, Resolved)>,
        geometry: LeverGeometry,
        plant_params: PlantParams,
        spring_n_per_m: f64,
        steps: Steps,
    ) -> Result<System, SystemError> {
        let tick_s = control.controller().tick_s();
        let ratio = tick_s / steps.logic_s;
        let control_every = ratio.round();
        if !(control_every >= 1.0 && (ratio - control_every).abs() < 1e-6) {
            return Err(SystemError::Controller(format!(
                "tick {tick_s} s is not a whole number of {} s logic steps",
                steps.logic_s
            )));
        }
        let bounds = SaneBounds::of(&plant_params);
        let motor_emf_constant_v_s = plant_params.hydraulics.aux_motor_emf_constant_v_s();
        let plant = Plant::new(plant_params).map_err(SystemError::Plant)?;
        let out = plant.outputs();
        Ok(System {
            lever: LeverTimeline::new(scenario, geometry),
            scenario: scenario.clone(),
            steps,
            control,
            control_every: control_every as u64,
            outputs: ControllerOutputs::default(),
            machine: hardware.machine,
            supply_v: hardware.supply_v,
            aux_supply_v: hardware.aux_supply_v,
            supply_on: true,
            aux_supply_on: true,
            plant,
            spring_n_per_m,
            engine_speed_rpm: scenario.engine_speed_rpm,
            engine_on: scenario.engine,
            aux_press: AuxPress::None,
            next_aux: 0,
            next_set: 0,
            faults,
            next_fault: 0,
            tick: 0,
            out,
            lever_mm: 0.0,
            lever_rate_mm_s: 0.0,
            bounds,
            motor_emf_constant_v_s,
            external: ExternalInputs::default(),
            motor_open: false,
            supply_back_at_s: None,
            aux_supply_back_at_s: None,
            guidance: crate::guidance::GuidanceSender::new(
                &scenario.guidance,
                sbs_ecu::EcuParams::default().guidance_key,
            ),
            adaptive: match steps.solver {
                PlantSolver::Fixed => None,
                PlantSolver::Adaptive(tol) => Some(Adaptive::new(tol)),
            },
            counts: IntegrationCounts::default(),
            last_step: None,
            last_plant_inputs: PlantInputs::default(),
            prev_out: out,
            skip_retry_at: 0,
            skip_backoff_ticks: MIN_STRETCH_TICKS,
            ahead_scratch: AheadScratch::default(),
        })
    }

    /// The pre-shared key the scenario's `[[guidance]]` stream is signed with (by
    /// default the ECU's default key; a vehicle's `[ecu]` `guidance_key_hex` changes
    /// both ends).
    pub fn set_guidance_key(&mut self, key: [u8; sbs_ecu::guidance::GUIDANCE_KEY_LEN]) {
        self.guidance.set_key(key);
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.tick as f64 * self.steps.logic_s
    }

    /// The relay controller, when the relay circuits run the logic (read-only).
    pub fn relay(&self) -> Option<&RelayController> {
        match &self.control {
            Control::Relay(r) => Some(r),
            Control::Ecu(_) | Control::Other(_) => None,
        }
    }

    /// The software ECU, when it runs the logic as built by [`System::with_ecu`]
    /// (read-only).
    pub fn ecu(&self) -> Option<&sbs_ecu::Ecu> {
        match &self.control {
            Control::Ecu(e) => Some(&e.ecu),
            Control::Relay(_) | Control::Other(_) => None,
        }
    }

    /// A copy of the whole system in its present state, which runs on exactly as this
    /// one does (a search that branches from a state: `sbs hazards search`); `None`
    /// for a controller given as a bare [`Controller`] ([`System::with_controller`]),
    /// which cannot be copied.
    pub fn try_clone(&self) -> Option<System> {
        Some(System {
            scenario: self.scenario.clone(),
            steps: self.steps,
            control: self.control.try_clone()?,
            control_every: self.control_every,
            outputs: self.outputs,
            machine: self.machine.clone(),
            supply_v: self.supply_v,
            aux_supply_v: self.aux_supply_v,
            supply_on: self.supply_on,
            aux_supply_on: self.aux_supply_on,
            plant: self.plant.clone(),
            lever: self.lever.clone(),
            spring_n_per_m: self.spring_n_per_m,
            engine_speed_rpm: self.engine_speed_rpm,
            engine_on: self.engine_on,
            aux_press: self.aux_press,
            next_aux: self.next_aux,
            next_set: self.next_set,
            faults: self.faults.clone(),
            next_fault: self.next_fault,
            tick: self.tick,
            out: self.out,
            lever_mm: self.lever_mm,
            lever_rate_mm_s: self.lever_rate_mm_s,
            bounds: self.bounds,
            motor_emf_constant_v_s: self.motor_emf_constant_v_s,
            external: self.external,
            motor_open: self.motor_open,
            supply_back_at_s: self.supply_back_at_s,
            aux_supply_back_at_s: self.aux_supply_back_at_s,
            guidance: self.guidance.clone(),
            adaptive: self.adaptive,
            counts: self.counts,
            last_step: self.last_step,
            last_plant_inputs: self.last_plant_inputs,
            prev_out: self.prev_out,
            skip_retry_at: self.skip_retry_at,
            skip_backoff_ticks: self.skip_backoff_ticks,
            ahead_scratch: AheadScratch::default(),
        })
    }

    /// The machine's windings, sensors and switches (read-only).
    pub fn machine(&self) -> &Machine {
        &self.machine
    }

    /// The plant (read-only).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    fn apply_events(&mut self, t: f64) {
        // half a logic step of tolerance: event times are decimal, ticks are k·dt
        let due = t + 0.5 * self.steps.logic_s;
        while let Some(e) = self.scenario.aux.get(self.next_aux).filter(|e| e.t_s < due) {
            self.aux_press = e.press;
            self.next_aux += 1;
        }
        while let Some(e) = self
            .scenario
            .set
            .get(self.next_set)
            .filter(|e| e.t_s < due)
            .copied()
        {
            if let Some(on) = e.engine {
                self.engine_on = on;
            }
            if let Some(on) = e.supply {
                self.supply_on = on;
            }
            if let Some(on) = e.aux_supply {
                self.aux_supply_on = on;
            }
            self.next_set += 1;
        }
        while let Some(&(t_fault, fault)) = self.faults.get(self.next_fault).filter(|f| f.0 < due) {
            self.inject(t_fault, fault);
            self.next_fault += 1;
        }
        // a supply drop ends
        for (until, on) in [
            (&mut self.supply_back_at_s, &mut self.supply_on),
            (&mut self.aux_supply_back_at_s, &mut self.aux_supply_on),
        ] {
            if until.is_some_and(|t_back| t_back < due) {
                *until = None;
                *on = true;
            }
        }
    }

    /// Apply one fault now (`t_s`, its time, starts a supply drop's clock).
    fn inject(&mut self, t_s: f64, fault: Resolved) {
        // The element kinds were checked when the system was built.
        match (fault, &mut self.control) {
            (Resolved::Contactor(circuit, id, f), Control::Relay(r)) => {
                let _ = circuit_of(r, circuit).set_contactor_fault(id, f);
            }
            (Resolved::Voltage(circuit, id, v), Control::Relay(r)) => {
                let _ = circuit_of(r, circuit).set_supply_voltage(id, v);
            }
            (Resolved::FuseBlown(circuit, id), Control::Relay(r)) => {
                let _ = circuit_of(r, circuit).blow_fuse(id);
            }
            (Resolved::Diode(circuit, id, f), Control::Relay(r)) => {
                let _ = circuit_of(r, circuit).set_diode_fault(id, f);
            }
            // resolved against the relay circuits only
            (
                Resolved::Contactor(..)
                | Resolved::Voltage(..)
                | Resolved::FuseBlown(..)
                | Resolved::Diode(..),
                Control::Ecu(_) | Control::Other(_),
            ) => {}
            (Resolved::Plant(p), _) => self.plant.set_fault(p),
            (Resolved::Machine(m), control) => {
                let machine = &mut self.machine;
                match m {
                    MachineFault::Coil(c, f) => {
                        if let Some(w) = &mut machine.coils[c as usize] {
                            w.set_fault(f);
                        }
                        // the relay circuit's wiring sees the open or shorted coil
                        if let Control::Relay(r) = control {
                            let circuit = if c.is_aux() { r.aux_mut() } else { r.main_mut() };
                            if let Some(id) = circuit.element(c.netlist_name()) {
                                let ohm = match f {
                                    CoilFault::None => None,
                                    CoilFault::Open => Some(f64::INFINITY),
                                    CoilFault::Short => Some(SHORTED_COIL_RESISTANCE_OHM),
                                };
                                let _ = circuit.set_load_resistance(id, ohm);
                            }
                        }
                    }
                    MachineFault::Photo(s, f) => {
                        if let Some(sensor) = &mut machine.photo[s as usize] {
                            sensor.set_fault(f);
                        }
                    }
                    MachineFault::Was(f) => {
                        if let Some(was) = &mut machine.was {
                            was.set_fault(f);
                        }
                    }
                    MachineFault::Pressure(f) => {
                        if let Some(p) = &mut machine.main_pressure {
                            p.set_fault(f);
                        }
                    }
                    MachineFault::AuxMotorOpen => self.motor_open = true,
                    MachineFault::Tongue {
                        aux,
                        right,
                        tongue,
                        fault,
                    } => {
                        // checked against the switch's tongues when the system was built
                        let _ = switch_of(machine, aux, right).set_tongue_fault(usize::from(tongue), fault);
                    }
                    MachineFault::SupplyDrop { aux, duration_s } => {
                        let back = Some(t_s + duration_s);
                        if aux {
                            self.aux_supply_on = false;
                            self.aux_supply_back_at_s = back;
                        } else {
                            self.supply_on = false;
                            self.supply_back_at_s = back;
                        }
                    }
                }
            }
        }
    }

    /// The controller's inputs at this instant, from the machine and the plant.
    fn inputs(&self) -> ControllerInputs {
        let (b1, b2) = self.machine.switch_box.contacts(self.lever_mm);
        let full = self.machine.aux_b1.travel_mm;
        let (l, r) = match self.aux_press {
            AuxPress::Left => (full, 0.0),
            AuxPress::Right => (0.0, full),
            AuxPress::None => (0.0, 0.0),
        };
        ControllerInputs {
            b1,
            b2,
            aux_b1: self.machine.aux_b1.contacts(l),
            aux_b2: self.machine.aux_b2.contacts(r),
            photo_closed: self.machine.photo_outputs(),
            wheel_angle_rad: self.machine.was_reading_rad(),
            main_pressure: self.machine.main_pressure_signal(),
            supply_voltage_v: self.bus_v(),
            aux_supply_voltage_v: self.aux_bus_v(),
            coil_current_a: self.machine.coil_currents_a(),
            engine_running: self.engine_on,
            guidance: None,
        }
    }

    /// True when the controller's inputs now are `last` as far as the controller reads
    /// them: all of them, or all but the coil current sense for a controller that
    /// does not read it ([`Controller::reads_coil_currents`]).
    fn inputs_unchanged(&self, last: &ControllerInputs) -> bool {
        let mut now = self.inputs();
        if !self.control.reads_coil_currents() {
            now.coil_current_a = last.coil_current_a;
        }
        now == *last
    }

    fn bus_v(&self) -> f64 {
        if self.supply_on {
            self.supply_v
        } else {
            0.0
        }
    }

    fn aux_bus_v(&self) -> f64 {
        if self.aux_supply_on {
            self.aux_supply_v
        } else {
            0.0
        }
    }

    /// Set inputs directly, overriding the scenario's timelines from the next step on
    /// (each input `e` sets; the others keep what they had). Time is still the
    /// system's: a host calls [`System::step`] for each logic step it wants.
    pub fn set_external(&mut self, e: ExternalInputs) {
        self.external = self.external.overridden_by(e);
    }

    /// The scenario as run so far: the file's, with every event a live session
    /// appended ([`System::push_lever`] and its siblings). Written out with its
    /// `duration_s` set to [`System::time_s`], it replays this run bit for bit.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    fn check_live_time(&self, t_s: f64, last_s: Option<f64>) -> Result<(), SystemError> {
        let now = self.time_s();
        if !(t_s.is_finite() && t_s >= now - 0.5 * self.steps.logic_s && last_s.is_none_or(|l| t_s >= l)) {
            return Err(SystemError::Controller(format!(
                "event at {t_s} s: a live event must not be earlier than now ({now} s) nor than the last one"
            )));
        }
        Ok(())
    }

    /// Append a lever command to the scenario's timeline (a live session). Its time
    /// must not be in the past nor before the last lever command; a command at
    /// [`System::time_s`] acts in the next [`System::step`].
    pub fn push_lever(&mut self, e: LeverEvent) -> Result<(), SystemError> {
        self.check_live_time(e.t_s, self.scenario.lever.last().map(|l| l.t_s))?;
        self.scenario.lever.push(e);
        self.lever.push(&e);
        Ok(())
    }

    /// Append an auxiliary-switch command (see [`System::push_lever`]).
    pub fn push_aux(&mut self, e: AuxEvent) -> Result<(), SystemError> {
        self.check_live_time(e.t_s, self.scenario.aux.last().map(|l| l.t_s))?;
        self.scenario.aux.push(e);
        Ok(())
    }

    /// Append a change of the guidance command stream (`[[guidance]]`, see
    /// [`System::push_lever`]): the scenario's sender signs and sends from it as it does
    /// from the file's entries. A relay controller takes no stream (as
    /// `runner::prepare` refuses it in a file).
    pub fn push_guidance(&mut self, e: crate::scenario::GuidanceEvent) -> Result<(), SystemError> {
        self.check_live_time(e.t_s, self.scenario.guidance.last().map(|l| l.t_s))?;
        if matches!(self.control, Control::Relay(_)) {
            return Err(SystemError::Controller(
                "a relay circuit takes no guidance stream: `control = \"ecu\"` does".into(),
            ));
        }
        if e.stream != crate::scenario::GuidanceStream::Stop
            && e.target_deg.is_none()
            && self.scenario.guidance.iter().all(|g| g.target_deg.is_none())
        {
            return Err(SystemError::Controller("a guidance stream needs a target".into()));
        }
        self.scenario.guidance.push(e);
        self.guidance.push(e);
        Ok(())
    }

    /// What the controller read at its last tick's instant, rebuilt from the machine
    /// now (switch tongues, photo sensors, WAS, pressure, supplies, coil currents); the
    /// guidance frame is not kept (`None`).
    pub fn controller_inputs(&self) -> ControllerInputs {
        self.inputs()
    }

    /// The controller's outputs now (held since its last tick): coil drives, motor
    /// relay, lamp, buzzer, the codes raised at that tick.
    pub fn controller_outputs(&self) -> &ControllerOutputs {
        &self.outputs
    }

    /// Append a change of engine or supplies (see [`System::push_lever`]).
    pub fn push_set(&mut self, e: SetEvent) -> Result<(), SystemError> {
        self.check_live_time(e.t_s, self.scenario.set.last().map(|l| l.t_s))?;
        self.scenario.set.push(e);
        Ok(())
    }

    /// Append a fault (see [`System::push_lever`]), resolved as the scenario file's
    /// faults are: circuit faults against the relay circuits' netlists (refused under
    /// another controller), machine and plant faults under any.
    pub fn push_fault(&mut self, e: FaultEvent) -> Result<(), SystemError> {
        self.check_live_time(e.t_s, self.scenario.fault.last().map(|l| l.t_s))?;
        let netlists = match &self.control {
            Control::Relay(r) => Some((r.main().netlist(), r.aux().netlist())),
            Control::Ecu(_) | Control::Other(_) => None,
        };
        let f = resolve_fault(&e, netlists, &self.scenario.file)?;
        self.faults.push((e.t_s, f));
        self.scenario.fault.push(e);
        Ok(())
    }

    /// Change the vehicle speed from the step after the one that starts at `after_s`
    /// on, as a step: the scenario's speed becomes a timeline with two points at
    /// `after_s` (the old and the new speed), which holds the old speed up to and
    /// including `after_s` and the new one after it, exactly (no interpolated value
    /// falls between). `after_s` must not be before the last point.
    pub fn push_speed_step(&mut self, after_s: f64, kmh: f64) -> Result<(), SystemError> {
        let old = self.scenario.speed.at_kmh(after_s);
        if let Speed::Constant(v) = self.scenario.speed {
            self.scenario.speed = Speed::Timeline(vec![(0.0, v)]);
        }
        let Speed::Timeline(pts) = &mut self.scenario.speed else {
            return Err(SystemError::Controller("speed: no timeline".into()));
        };
        let last = pts.last().map(|p| p.0);
        if !(after_s.is_finite() && kmh.is_finite() && last.is_none_or(|l| after_s >= l)) {
            return Err(SystemError::Controller(format!(
                "speed step at {after_s} s to {kmh} km/h: not after the last point"
            )));
        }
        pts.push((after_s, old));
        pts.push((after_s, kmh));
        Ok(())
    }

    /// The vehicle speed at `t_s`, km/h: the host's, or the scenario's timeline.
    fn speed_kmh(&self, t_s: f64) -> f64 {
        self.external
            .speed_kmh
            .unwrap_or_else(|| self.scenario.speed.at_kmh(t_s))
    }

    /// Advance one logic step.
    pub fn step(&mut self) {
        let events_before = self.events_applied();
        let t = self.sense();
        // controller
        let terminals = self.motor_terminals_now();
        self.control
            .controller()
            .motor_terminals(terminals.0, terminals.1);
        if self.tick.is_multiple_of(self.control_every) {
            let mut inputs = self.inputs();
            inputs.guidance = self.guidance.at(t);
            self.outputs = self.control.controller().step(t, &inputs);
            self.last_step = Some((inputs, terminals));
        }
        let inputs = self.drive_machine(t);
        let dt = self.steps.logic_s;
        let armatures = *self.plant.armatures();
        match &mut self.adaptive {
            None => self.step_plant_fixed(&inputs),
            Some(a) => {
                a.advance(&mut self.plant, dt, &inputs);
                self.sync_adaptive_counts();
            }
        }
        if *self.plant.armatures() != armatures || events_before != self.events_applied() {
            self.counts.events += 1;
        }
        self.prev_out = self.out;
        self.out = self.plant.outputs();
        self.tick += 1;
    }

    /// One logic step of the plant with the fixed solver: [`Steps::plant_substeps`]
    /// equal steps with `inputs` held, counted.
    fn step_plant_fixed(&mut self, inputs: &PlantInputs) {
        let n = self.steps.plant_substeps;
        let h = self.steps.logic_s / n as f64;
        for _ in 0..n {
            self.plant.step(h, inputs);
        }
        self.counts.steps += u64::from(n);
        self.counts.plant_evaluations += u64::from(n);
    }

    /// The integration counts from the adaptive integrator's counters (every step
    /// and evaluation it did).
    fn sync_adaptive_counts(&mut self) {
        if let Some(a) = &self.adaptive {
            let s = a.stats();
            self.counts.steps = s.steps;
            self.counts.rejected = s.rejected;
            self.counts.plant_evaluations = s.plant_steps;
        }
    }

    /// Scenario events applied so far (aux, set, fault entries).
    fn events_applied(&self) -> usize {
        self.next_aux + self.next_set + self.next_fault
    }

    /// The first part of a logic step: the scenario's events and a host's inputs, the
    /// lever into the switch box, the sensors see the plant. Returns the step's time.
    fn sense(&mut self) -> f64 {
        let t = self.time_s();
        self.apply_events(t);
        let x = self.external;
        if let Some(p) = x.aux_press {
            self.aux_press = p;
        }
        self.engine_on = x.engine_on.unwrap_or(self.engine_on);
        self.supply_on = x.supply_on.unwrap_or(self.supply_on);
        self.aux_supply_on = x.aux_supply_on.unwrap_or(self.aux_supply_on);

        // driver input → switch box; the optics see the ring where the plant left it
        let (mm, rate) = match x.lever_travel_mm {
            Some(mm) => (mm, (mm - self.lever_mm) / self.steps.logic_s),
            None => self.lever.at(t),
        };
        self.lever_mm = mm;
        self.lever_rate_mm_s = rate;
        self.machine.sense(self.out.ring_position_m);
        let o = &self.out;
        let wheel_rad = 0.5 * (o.wheel_angle_left_rad + o.wheel_angle_right_rad);
        self.machine.sense_signals(t, wheel_rad, o.pump_pressure_pa);
        t
    }

    /// The auxiliary motor at the controller's terminals now: armature resistance, Ω,
    /// and back-EMF, V ([`Controller::motor_terminals`]).
    fn motor_terminals_now(&self) -> (f64, f64) {
        // a controller whose wiring carries the motor's current sees its terminals
        let emf_v = self.motor_emf_constant_v_s * self.out.aux_motor_speed_rad_per_s;
        // an open winding (a fault) draws nothing
        let armature_ohm = if self.motor_open {
            OPEN_WINDING_OHM
        } else {
            self.plant.params().hydraulics.aux_motor_resistance_ohm
        };
        (armature_ohm, emf_v)
    }

    /// The part of a logic step after the controller: the sensors' response timers,
    /// the coil windings driven over the step; returns the plant's inputs for it.
    fn drive_machine(&mut self, t: f64) -> PlantInputs {
        let dt = self.steps.logic_s;
        self.machine.advance_sensors(dt);
        let (bus, aux_bus) = (self.bus_v(), self.aux_bus_v());
        self.machine.drive(&self.outputs, bus, aux_bus, dt);
        let inputs = self.plant_inputs(t);
        self.last_plant_inputs = inputs;
        inputs
    }

    /// The plant's inputs over a logic step starting at `t`, from the machine's coil
    /// windings, the motor's voltage, the engine and the vehicle speed.
    fn plant_inputs(&self, t: f64) -> PlantInputs {
        // valve → hydraulics → linkage → vehicle
        let m = &self.machine;
        // The motor: fed by the controller's own wiring where it has a source for it
        // (the relay network's Thévenin source, an infinite resistance an open
        // circuit), else through the machine's relay (its drive off: open); an open
        // winding (a fault) or no motor fitted: open.
        let (source_v, source_ohm, source_open) = match self.control.motor_source() {
            Some((v, r)) => (v, r, r.is_nan() || r == f64::INFINITY),
            None => (m.motor_voltage_v().max(0.0), 0.0, m.motor_circuit_open()),
        };
        let motor_open = self.motor_open || !m.motor_fitted || source_open;
        with_coil_currents(
            &m.coils,
            PlantInputs {
                aux_motor_voltage_v: if motor_open { 0.0 } else { source_v },
                aux_motor_source_resistance_ohm: if motor_open { 0.0 } else { source_ohm },
                aux_motor_circuit_open: motor_open,
                engine_speed_rpm: if self.engine_on {
                    self.engine_speed_rpm
                } else {
                    0.0
                },
                vehicle_speed_m_per_s: self.speed_kmh(t) / 3.6,
                ..PlantInputs::default()
            },
        )
    }

    /// What the plant's integration did so far.
    pub fn integration_counts(&self) -> IntegrationCounts {
        self.counts
    }

    /// The present state as a trace row.
    pub fn row(&self) -> TraceRow {
        self.row_of(&self.out, self.time_s())
    }

    /// A trace row at `t_s` with the plant's outputs `o` and everything else as it
    /// is now (inside a quiet stretch the machine, the lever and the controller's
    /// outputs do not change).
    fn row_of(&self, o: &PlantOutputs, t_s: f64) -> TraceRow {
        let m = &self.machine;
        let (c1_on, c2_on) = self.relay().map_or((false, false), |r| r.c1_c2_on());
        let x_m = self.lever_mm / 1000.0;
        let v_m_s = self.lever_rate_mm_s / 1000.0;
        let mut row = TraceRow {
            t_s,
            lever_travel_mm: self.lever_mm,
            c1_on,
            c2_on,
            speed_kmh: self.speed_kmh(t_s),
            driver_power_w: self.spring_n_per_m * x_m * v_m_s,
            supply_v: self.bus_v(),
            warning_on: self.outputs.warning_lamp,
            was_deg: m.was_reading_rad().map(f64::to_degrees),
            diag: self.outputs.diagnostics,
            ..TraceRow::default()
        };
        set_plant_fields(&mut row, &o.into(), m.motor_fitted);
        set_current_fields(&mut row, &m.coils);
        row
    }

    /// Check that the present state is one the model means anything in: every plant
    /// output finite, no pressure beyond 10× the highest relief setting, the rod within
    /// 5 mm of its stops, and every nodal solve of both circuits converged. The first
    /// failure is returned with the time, the quantity and the input most likely to
    /// blame.
    pub fn check_sane(&self) -> Result<(), Divergence> {
        self.plant_sane(&self.out, self.time_s())?;
        self.circuits_sane()
    }

    /// The plant's part of [`System::check_sane`] on the outputs `o` at `t_s`. Every
    /// bound is an interval of one quantity (finite, |p| at most 10× the relief, |x|
    /// at most the half stroke and 5 mm), so states interpolated linearly between two
    /// sane ones are sane too: a quiet stretch checks only the integrator's states.
    fn plant_sane(&self, o: &PlantOutputs, t_s: f64) -> Result<(), Divergence> {
        let b = &self.bounds;
        let fail = |quantity, value, unit, why: String, likely| Divergence {
            t_s,
            quantity,
            value,
            unit,
            why,
            likely,
        };
        const STIFF: &str = "hydraulics.bulk_modulus_mpa against the oil volumes (pump_line_volume_l, \
                             cylinder_dead_volume_l, aux_line_volume_l) and the plant step";
        // the common case at a glance: every raw value far inside the finite range
        // (so each in its printed unit too); the names are made only otherwise
        let raw = [
            o.cylinder_position_m,
            o.cylinder_velocity_m_per_s,
            o.wheel_angle_left_rad,
            o.wheel_angle_right_rad,
            o.pump_pressure_pa,
            o.aux_pressure_pa,
            o.chamber_a_pa,
            o.chamber_b_pa,
            o.aux_motor_speed_rad_per_s,
            o.vehicle_x_m,
            o.vehicle_y_m,
            o.heading_rad,
        ];
        let plainly_finite = raw.iter().all(|v| v.abs() < 1e300);
        if !plainly_finite {
            let finite = [
                ("cylinder_position_mm", o.cylinder_position_m * 1e3, "mm"),
                ("cylinder_velocity_m_per_s", o.cylinder_velocity_m_per_s, "m/s"),
                ("wheel_left_deg", o.wheel_angle_left_rad.to_degrees(), "°"),
                ("wheel_right_deg", o.wheel_angle_right_rad.to_degrees(), "°"),
                ("pump_pressure_bar", o.pump_pressure_pa / 1e5, "bar"),
                ("aux_pressure_bar", o.aux_pressure_pa / 1e5, "bar"),
                ("chamber_a_bar", o.chamber_a_pa / 1e5, "bar"),
                ("chamber_b_bar", o.chamber_b_pa / 1e5, "bar"),
                ("aux_motor_speed_rad_per_s", o.aux_motor_speed_rad_per_s, "rad/s"),
                ("x_m", o.vehicle_x_m, "m"),
                ("y_m", o.vehicle_y_m, "m"),
                ("heading_deg", o.heading_rad.to_degrees(), "°"),
            ];
            if let Some(&(q, v, unit)) = finite.iter().find(|(_, v, _)| !v.is_finite()) {
                return Err(fail(q, v, unit, "not a finite number".into(), STIFF));
            }
        }
        let limit_bar = b.pressure_pa / 1e5;
        let why = || {
            format!(
                "beyond {limit_bar:.0} bar (10× the highest relief setting, {:.0} bar)",
                b.relief_pa / 1e5
            )
        };
        for (q, p_pa, likely) in [
            (
                "pump_pressure_bar",
                o.pump_pressure_pa,
                "hydraulics.pump_flow_l_per_min against relief_rated_flow_l_per_min and \
                 relief_override_bar (the relief valve cannot pass the pump's flow)",
            ),
            (
                "aux_pressure_bar",
                o.aux_pressure_pa,
                "hydraulics.aux_pump_displacement_cm3_per_rev and aux_motor_no_load_speed_rpm \
                 against the auxiliary relief",
            ),
            (
                "chamber_a_bar",
                o.chamber_a_pa,
                "axle.load_n against hydraulics.cylinder_bore_mm and cylinder_rod_mm (the load \
                 pressure on a locked cylinder)",
            ),
            (
                "chamber_b_bar",
                o.chamber_b_pa,
                "axle.load_n against hydraulics.cylinder_bore_mm and cylinder_rod_mm (the load \
                 pressure on a locked cylinder)",
            ),
        ] {
            if p_pa.abs() > b.pressure_pa {
                return Err(fail(q, p_pa / 1e5, "bar", why(), likely));
            }
        }
        if o.cylinder_position_m.abs() > b.travel_m {
            return Err(fail(
                "cylinder_position_mm",
                o.cylinder_position_m * 1e3,
                "mm",
                format!(
                    "beyond {:.1} mm (the half stroke plus 5 mm: the piston went through its end stop)",
                    b.travel_m * 1e3
                ),
                "hydraulics.end_stop_stiffness_n_per_m, or the pump and relief keys (the force on the stop)",
            ));
        }
        Ok(())
    }

    /// The relay circuits' part of [`System::check_sane`]: every nodal solve converged.
    fn circuits_sane(&self) -> Result<(), Divergence> {
        let fail = |quantity, value, unit, why: String, likely| Divergence {
            t_s: self.time_s(),
            quantity,
            value,
            unit,
            why,
            likely,
        };
        for (which, c) in self.relay_circuits() {
            let bad = c.failed_solve_count() + c.unconverged_count();
            if bad > 0 {
                return Err(fail(
                    "circuit_solves",
                    bad as f64,
                    "failed or unconverged",
                    format!(
                        "the {which} circuit `{}` had {} failed and {} unconverged nodal solves",
                        c.netlist().name,
                        c.failed_solve_count(),
                        c.unconverged_count()
                    ),
                    "the control circuit's netlist (element values, diode network)",
                ));
            }
        }
        Ok(())
    }

    /// The relay circuits a relay controller runs, named "main" and "auxiliary" (none
    /// for a software controller).
    fn relay_circuits(&self) -> impl Iterator<Item = (&'static str, &sbs_circuit::Circuit)> {
        self.relay()
            .map(|r| [("main", r.main()), ("auxiliary", r.aux())])
            .into_iter()
            .flatten()
    }

    /// The nodal solves of the relay circuits so far that failed (non-finite, replaced
    /// by 0 V) and that did not converge (diode states still changing): both must stay
    /// 0 in a good run, and [`System::check_sane`] stops a run at the first.
    pub fn solver_counts(&self) -> SolverCounts {
        self.relay_circuits()
            .fold(SolverCounts::default(), |acc, (_, c)| SolverCounts {
                failed: acc.failed + c.failed_solve_count(),
                unconverged: acc.unconverged + c.unconverged_count(),
            })
    }

    /// Run the scenario to its end, recording a row at t = 0 and after every logic
    /// step. `progress` is called with the simulated time every simulated second.
    /// Stops at the first logic step whose state fails [`System::check_sane`].
    /// With [`Steps::skip_quiet`], quiet stretches are fast-forwarded (the controller's
    /// steps skipped under its promise, [`Controller::quiet`]; a row for every tick all
    /// the same; docs/performance.md, "Quiet stretches").
    pub fn run(&mut self, progress: impl FnMut(f64)) -> Result<Vec<TraceRow>, Divergence> {
        Ok(self.record(progress)?.rows())
    }

    /// [`System::run`], returning the run's record ([`Recording`]): the rows of the
    /// quiet stretches run ahead are kept as the integrator's states and made when
    /// read, so a caller that needs only the summary never stores them.
    pub fn record(&mut self, mut progress: impl FnMut(f64)) -> Result<Recording, Divergence> {
        let n = (self.scenario.duration_s / self.steps.logic_s).round() as u64;
        let mut rec = Recording::new(self.scenario.speed.clone(), self.lever.clone(), n as usize + 1);
        self.check_sane()?;
        rec.push_row(self.row());
        let per_second = (1.0 / self.steps.logic_s).round().max(1.0) as u64;
        while self.tick < n {
            let from = self.tick;
            let quiet = self.quiet_ticks(n);
            if quiet > 0 {
                if self.runs_ahead() {
                    self.run_ahead(quiet, &mut rec)?;
                } else {
                    let result = self.fast_forward(quiet, rec.tail_rows());
                    rec.recount();
                    result?;
                }
            } else {
                self.step();
                self.check_sane()?;
                rec.push_row(self.row());
            }
            if self.tick / per_second > from / per_second {
                progress((self.tick / per_second * per_second) as f64 * self.steps.logic_s);
            }
        }
        Ok(rec)
    }

    /// The plant has settled over the last logic tick: the rod slower than
    /// [`SETTLED_ROD_SPEED_M_PER_S`], no pressure changed by more than
    /// [`SETTLED_PRESSURE_STEP_PA`], no spool or shut-off closure by more than
    /// [`SETTLED_SPOOL_STEP`]. A prediction that a stretch will hold (nothing the
    /// controller sees is about to change) and that its rows, interpolated between
    /// long plant steps, are as good as the tick-by-tick ones; the exactness of the
    /// skip rests on the checks in [`System::fast_forward`], not on this.
    fn settled(&self) -> bool {
        let (o, p) = (&self.out, &self.prev_out);
        let pressures = [
            (o.pump_pressure_pa, p.pump_pressure_pa),
            (o.aux_pressure_pa, p.aux_pressure_pa),
            (o.chamber_a_pa, p.chamber_a_pa),
            (o.chamber_b_pa, p.chamber_b_pa),
        ];
        let travels = [
            (o.main_spool, p.main_spool),
            (o.aux_spool, p.aux_spool),
            (o.v1_closure, p.v1_closure),
            (o.v2_closure, p.v2_closure),
        ];
        o.cylinder_velocity_m_per_s.abs() <= SETTLED_ROD_SPEED_M_PER_S
            && pressures
                .iter()
                .all(|(a, b)| (a - b).abs() <= SETTLED_PRESSURE_STEP_PA)
            && travels.iter().all(|(a, b)| (a - b).abs() <= SETTLED_SPOOL_STEP)
    }

    /// How many logic ticks from now a quiet stretch may span (0: none starts now),
    /// `n_end` being the run's last tick. A stretch starts only when
    /// [`Steps::skip_quiet`] is on, the controller can be copied (for a rollback) and
    /// promised quiet after its last step ([`Controller::quiet`]), no host input is
    /// set ([`System::set_external`]), the scenario sends no guidance stream, the
    /// plant may run ahead ([`System::runs_ahead`]) or else has settled
    /// ([`System::settled`]), and no rollback happened within the back-off. It ends
    /// before the first tick at which a scenario event falls due (aux switch, set,
    /// fault, the end of a supply drop) and, run ahead, at which the lever sets other
    /// switch contacts than the controller's last step saw; otherwise (the tick-by-tick
    /// fast-forward) at which the lever is not where it stood over the last tick or the
    /// vehicle speed differs from the last tick's. At most [`MAX_STRETCH_TICKS`], and
    /// none shorter than [`MIN_STRETCH_TICKS`] ([`MIN_AHEAD_TICKS`] run ahead).
    fn quiet_ticks(&self, n_end: u64) -> u64 {
        if !self.steps.skip_quiet
            || self.tick < self.skip_retry_at
            || self.last_step.is_none()
            || matches!(self.control, Control::Other(_))
            || self.external != ExternalInputs::default()
            || !self.scenario.guidance.is_empty()
            || !self.control.quiet()
        {
            return 0;
        }
        let ahead = self.runs_ahead();
        if !(ahead || self.settled()) {
            return 0;
        }
        let dt = self.steps.logic_s;
        let next_event_s = [
            self.scenario.aux.get(self.next_aux).map(|e| e.t_s),
            self.scenario.set.get(self.next_set).map(|e| e.t_s),
            self.faults.get(self.next_fault).map(|f| f.0),
            self.supply_back_at_s,
            self.aux_supply_back_at_s,
        ]
        .into_iter()
        .flatten()
        .fold(f64::INFINITY, f64::min);
        let lever = (self.lever_mm, self.lever_rate_mm_s);
        let now_s = self.time_s();
        let speed = self.last_plant_inputs.vehicle_speed_m_per_s;
        let max = MAX_STRETCH_TICKS.min(n_end.saturating_sub(self.tick));
        let mut n = 0;
        if ahead {
            // Run ahead, the lever may move as long as the switch contacts it sets stay
            // those of the controller's last step (and the plant follows a speed ramp
            // tick by tick). The lever is evaluated only while it moves: at rest, it
            // stays until its next command.
            let Some((last, _)) = &self.last_step else {
                return 0;
            };
            let contacts = (last.b1, last.b2);
            // the first tick (from now) at which `due` holds, `due` true from there on:
            // a guess from the times, then moved onto the exact boundary
            let tick = self.tick;
            let first = |due: &dyn Fn(f64) -> bool, guess_s: f64| -> u64 {
                let at = |m: u64| due((tick + m) as f64 * dt);
                let g = ((guess_s / dt).floor() - tick as f64).clamp(0.0, max as f64);
                let mut m = g as u64;
                while m > 0 && at(m - 1) {
                    m -= 1;
                }
                while m < max && !at(m) {
                    m += 1;
                }
                m
            };
            // as `apply_events` takes them: due within half a tick
            let event_at = first(&|t| next_event_s < t + 0.5 * dt, next_event_s - 0.5 * dt);
            while n < event_at {
                let t = (tick + n) as f64 * dt;
                let (mm, rate) = self.lever.at(t);
                if self.machine.switch_box.contacts(mm) != contacts {
                    break;
                }
                let next_s = self.lever.next_command_after_s(t);
                // the ticks before the next command (and the event)
                let until = first(&|u| u >= next_s, next_s).min(event_at).max(n + 1);
                if rate == 0.0 {
                    // at rest until its next command: the ticks before it need no look
                    n = n.max(until);
                } else {
                    // Moving: its travel is monotone until the next command (the move,
                    // then rest at its target), and each tongue is actuated past its
                    // point, so once the contacts differ they differ to the end of it;
                    // the first tick that sees them differ is found by bisection.
                    let differ = |m: u64| {
                        let (mm, _) = self.lever.at((tick + m) as f64 * dt);
                        self.machine.switch_box.contacts(mm) != contacts
                    };
                    if !differ(until - 1) {
                        n = until;
                    } else {
                        // differ(n) is false, differ(hi) true
                        let (mut lo, mut hi) = (n, until - 1);
                        while hi - lo > 1 {
                            let mid = lo + (hi - lo) / 2;
                            if differ(mid) {
                                hi = mid;
                            } else {
                                lo = mid;
                            }
                        }
                        n = hi;
                        break;
                    }
                }
            }
        } else {
            // the lever at rest where it stood over the last tick, until its next command
            if lever.1 != 0.0 || self.lever.at(now_s) != lever {
                return 0;
            }
            let next_lever_s = self.lever.next_command_after_s(now_s);
            while n < max {
                let t = (self.tick + n) as f64 * dt;
                if next_event_s < t + 0.5 * dt || t >= next_lever_s || self.speed_kmh(t) / 3.6 != speed {
                    break;
                }
                n += 1;
            }
        }
        if n < if ahead { MIN_AHEAD_TICKS } else { MIN_STRETCH_TICKS } {
            0
        } else {
            n
        }
    }

    /// True when a quiet stretch may run the plant ahead of the controller
    /// ([`System::run_ahead`]) from here: the adaptive solver; no wheel-angle or
    /// pressure sensor (their samples read the plant's state at every tick); every
    /// photo sensor holding where the ring is now ([`Machine::photo_holds_at`]); the
    /// controller's inputs as far as it reads them and its motor terminals now those
    /// of its last step; the auxiliary motor's speed (its back-EMF at the terminals)
    /// unchanged over the last tick. Unlike the tick-by-tick fast-forward, the plant
    /// need not have settled: the wheels may be moving.
    fn runs_ahead(&self) -> bool {
        let Some((inputs, terminals)) = &self.last_step else {
            return false;
        };
        self.adaptive.is_some()
            && !self.machine.has_signal_sensors()
            && self.machine.photo_holds_at(self.out.ring_position_m)
            && self.out.aux_motor_speed_rad_per_s == self.prev_out.aux_motor_speed_rad_per_s
            && self.motor_terminals_now() == *terminals
            && self.inputs_unchanged(inputs)
    }

    /// Run a quiet stretch of up to `ticks` logic ticks with the plant ahead of the
    /// controller ([`System::runs_ahead`] holds), recording its rows as chunks
    /// ([`crate::record`]: the integrator's states, made into rows when read).
    ///
    /// Inside it nothing the controller reads can change but a photo sensor's beam:
    /// the switch contacts (a lever move inside it keeps them) and the scenario's
    /// events are constant ([`System::quiet_ticks`]), no sensor response is pending,
    /// and the coil current sense, which may still be settling, is not read. So the
    /// controller is not stepped, and the plant is advanced with its inputs of the
    /// stretch's start, 0.2 s at a time ([`CHUNK_TICKS`]), in runs of one vehicle
    /// speed or of one linear ramp of it. On a ramp each plant step takes the speed at
    /// its middle on the line through the ticks' held speeds at their middles
    /// ([`sbs_hydraulics::Adaptive::advance_until_ramping`]): the distance the ticks
    /// drive, to half a tick of the ramp, and the road load within half a step of the
    /// tick's. (The ramp was first taken in 50 ms pieces, each at its middle tick's
    /// speed: exact in the distance, but the wheels pressed by the aligning torque
    /// answered each piece's speed at once, a staircase up to 0.5° off the reference on
    /// a steep ramp; 40 of 300 generated runs with ramps were outside a bound,
    /// docs/performance.md, "Generated runs".) Holding the inputs is exact while no
    /// armature would change: the plant reads the coil currents only through the
    /// armatures' latch.
    /// The windings are still driven tick by tick until they reach a fixed point of
    /// their update (their currents are in the rows, and a current that crosses a
    /// pick-up or drop-out threshold is an event).
    ///
    /// Events are located, not sampled. An armature change depends on the windings
    /// alone: the first tick with one, found before the plant is integrated, ends the
    /// chunk. A photo sensor that may see the ring, interpolated linearly between two
    /// of the integrator's accepted states, differently somewhere between them
    /// ([`Machine::photo_holds_over`], exact) stops the integration after the second
    /// ([`Adaptive::advance_until`]), and the plant goes on only to the tick at or after
    /// it; the ticks of such intervals alone are then looked at one by one
    /// ([`Machine::photo_holds_at`]), and the first that sees the change ends the
    /// chunk, reached from the last accepted state before it (the [`PlantSnapshot`]
    /// the integrator took at that step's start) if it is earlier. The stretch
    /// ends there, and [`System::step`] takes the tick (unless the photo sensors see
    /// no change in the integrator's own state there, when it goes on).
    /// The plant's sanity is checked on the accepted states (enough:
    /// [`System::plant_sane`]); a state that fails, an armature the plant changes
    /// itself or an auxiliary motor that does not stand still rolls the whole stretch
    /// back and redoes it tick by tick. Nothing but the plant, the integrator, the
    /// windings, the sensors' memory of the ring and the tick changes in a stretch,
    /// so those are all a rollback restores.
    fn run_ahead(&mut self, ticks: u64, rec: &mut Recording) -> Result<(), Divergence> {
        let mut scratch = std::mem::take(&mut self.ahead_scratch);
        let result = self.run_ahead_with(ticks, rec, &mut scratch);
        self.ahead_scratch = scratch;
        result
    }

    /// [`System::run_ahead`] with the buffers a chunk is built in.
    fn run_ahead_with(
        &mut self,
        ticks: u64,
        rec: &mut Recording,
        scratch: &mut AheadScratch,
    ) -> Result<(), Divergence> {
        let AheadScratch {
            samples,
            snapshots,
            kept,
        } = scratch;
        let from = self.tick;
        let end = from + ticks;
        // what a stretch changes (the plant through its snapshot: not its parameters)
        let backup = (
            self.plant.snapshot(),
            self.adaptive,
            self.machine.coils,
            self.last_plant_inputs,
            self.out,
            self.prev_out,
        );
        let held = self.last_plant_inputs;
        let armatures = *self.plant.armatures();
        let motor_speed = self.out.aux_motor_speed_rad_per_s;
        let dt = self.steps.logic_s;
        let voltages_v = Machine::coil_voltages_v(&self.outputs, self.bus_v(), self.aux_bus_v());
        let mut chunks: Vec<AheadChunk> = Vec::new();
        let mut runs: Vec<(u64, u64, f64, f64)> = Vec::new();
        // the windings at a fixed point of their update: driving them changes nothing
        let mut settled = [false; sbs_control::COILS];
        let mut ended = false;
        while self.tick < end && !ended {
            let c0 = self.tick;
            let start = (self.plant.snapshot(), self.machine.coils);
            let settled_at_start = settled.iter().all(|&s| s);
            let template = self.row();
            let mut c1 = (c0 + CHUNK_TICKS).min(end);
            // whether the lever may move inside the chunk (its contacts stay:
            // `quiet_ticks`); not if it stands where the template has it until after
            // the chunk's last tick
            let lever_moves = !(self.lever_rate_mm_s == 0.0
                && self.lever.at(c0 as f64 * dt) == (self.lever_mm, self.lever_rate_mm_s)
                && self.lever.next_command_after_s(c0 as f64 * dt) >= (c1 - 1) as f64 * dt + 0.5 * dt);
            // the chunk's ticks in runs of one vehicle speed or one ramp (first tick,
            // ticks, the first tick's speed, the ramp's rate, m/s per s)
            let speed_at = |k: u64| self.speed_kmh(k as f64 * dt) / 3.6;
            runs.clear();
            let mut j = c0;
            while j < c1 {
                let v = speed_at(j);
                // the ticks the timeline holds the speed over (no host speed inside a
                // stretch: `quiet_ticks`), then tick by tick to the run's exact end
                let held_s = self.scenario.speed.held_until_s(j as f64 * dt);
                let mut r = j + 1;
                if held_s > (j + 1) as f64 * dt {
                    let mut m = (held_s / dt).floor().min((c1 - 1) as f64) as u64;
                    while m > j && m as f64 * dt > held_s {
                        m -= 1;
                    }
                    r = r.max(m + 1);
                }
                while r < c1 && speed_at(r).to_bits() == v.to_bits() {
                    r += 1;
                }
                if r > j + 1 || speed_at(j + 1).to_bits() == v.to_bits() {
                    runs.push((j, r - j, v, 0.0));
                    j = r;
                } else if let Some((end_s, rate_kmh_per_s)) = self.scenario.speed.ramp_at(j as f64 * dt) {
                    // the ticks whose time lies on the ramp's segment
                    let mut r = j + 1;
                    while r < c1 && (r as f64 * dt) < end_s {
                        r += 1;
                    }
                    runs.push((j, r - j, v, rate_kmh_per_s / 3.6));
                    j = r;
                } else {
                    // a step of the speed: its tick alone
                    runs.push((j, 1, v, 0.0));
                    j += 1;
                }
            }
            // the accepted states from the chunk's start, each with the plant's snapshot
            let t0 = self.plant.time_s();
            let plant_t = |k: u64| t0 + (k - c0) as f64 * dt;
            samples.clear();
            samples.push((t0, self.out));
            snapshots.clear();
            let mut checked = 1;
            // An armature change does not depend on the plant's path (the windings'
            // currents against the latch): the chunk ends at the first tick with one.
            // The windings after it, kept for the chunk's end: (ticks stepped, whether
            // they reached their fixed point there, the windings, their settled
            // marks); none when an armature change ended it (they are a tick past).
            let prescan = {
                let (mut coils, mut done) = (self.machine.coils, settled);
                let mut stepped = 0;
                let mut ended_on_armature = false;
                for j in c0..c1 {
                    if done.iter().all(|&s| s) {
                        break;
                    }
                    step_unsettled(&mut coils, &voltages_v, dt, &mut done);
                    if self.plant.armatures_after(&with_coil_currents(&coils, held)) != armatures {
                        // tick j's drive is the next chunk's: this one ends before it
                        ended_on_armature = true;
                        c1 = j;
                        break;
                    }
                    stepped += 1;
                }
                (!ended_on_armature).then(|| (stepped, done.iter().all(|&s| s), coils, done))
            };
            if c1 == c0 {
                break;
            }
            // whether c1 is a tick at which the scan below found a sensor's output
            // would change (the plant taken back to it): the stretch ends there
            let mut event_at_c1 = false;
            loop {
                // Integrate from where the plant is to tick c1, stopping at the first
                // accepted state in which a photo sensor would see the ring differently:
                // then only to the first tick at or after it.
                let Some(a) = &mut self.adaptive else {
                    return Ok(());
                };
                let machine = &self.machine;
                let mut edge_at_s = None;
                // whether a sensor may not hold between two of the new accepted states
                // (then the ticks are looked at below; otherwise every tick holds)
                let mut may_change = false;
                // the ring at the last accepted state: an edge may lie anywhere between
                // it and the next (the rows interpolate the ring linearly in between)
                let mut ring_m = samples
                    .last()
                    .map_or(self.out.ring_position_m, |s| s.1.ring_position_m);
                for &(r0, n, v, rate) in &runs {
                    let to_tick = (r0 + n).min(c1);
                    let (from_s, to_s) = (plant_t(r0).max(self.plant.time_s()), plant_t(to_tick));
                    if r0 >= c1 || to_s <= from_s {
                        continue;
                    }
                    // On a ramp, the speed the ticks hold in turn (each its start's)
                    // made a line through their middles: the plant's inputs at time t,
                    // the speed on it.
                    let inputs_at = |t: f64| PlantInputs {
                        vehicle_speed_m_per_s: if rate == 0.0 {
                            v
                        } else {
                            v + rate * (t - plant_t(r0) - 0.5 * dt)
                        },
                        ..held
                    };
                    let u = inputs_at(self.plant.time_s());
                    let duration_s = to_s - self.plant.time_s();
                    let (_, stopped) =
                        a.advance_until_ramping(&mut self.plant, duration_s, &u, rate, |p, before| {
                            let o = p.outputs();
                            let holds = machine.photo_holds_over(ring_m, o.ring_position_m);
                            if may_change || !holds {
                                // an event's tick may be reached from the step's start
                                snapshots.push((samples.len() - 1, *before));
                            }
                            samples.push((p.time_s(), o));
                            ring_m = o.ring_position_m;
                            may_change |= !holds;
                            edge_at_s.is_some() || holds
                        });
                    if stopped && edge_at_s.is_none() {
                        let t = self.plant.time_s();
                        edge_at_s = Some(t);
                        // the first tick at or after the state that sees it
                        let k = c0 + ((t - t0) / dt).ceil().max(0.0) as u64;
                        c1 = c1.min(k.max(c0 + 1));
                        // the rest of this run up to it, without stopping
                        let rest_s = plant_t(c1.min(to_tick)) - self.plant.time_s();
                        let u = inputs_at(self.plant.time_s());
                        a.advance_until_ramping(&mut self.plant, rest_s, &u, rate, |p, before| {
                            snapshots.push((samples.len() - 1, *before));
                            samples.push((p.time_s(), p.outputs()));
                            true
                        });
                    }
                }
                let bad = *self.plant.armatures() != armatures
                    || samples[checked..].iter().any(|(t, o)| {
                        o.aux_motor_speed_rad_per_s != motor_speed || self.plant_sane(o, *t).is_err()
                    });
                checked = samples.len();
                if bad {
                    self.plant.restore(&backup.0);
                    if let (Some(a), Some(b)) = (&mut self.adaptive, &backup.1) {
                        a.rewind_to(b);
                    }
                    (
                        self.machine.coils,
                        self.last_plant_inputs,
                        self.out,
                        self.prev_out,
                    ) = (backup.2, backup.3, backup.4, backup.5);
                    self.tick = from;
                    return self.roll_back(c1 - from, |r| rec.push_row(r));
                }
                // the sensing at each tick after the chunk's first (the armatures
                // cannot change before c1: found above), looked at tick by tick only
                // between two accepted states over which a sensor may not hold (the
                // ticks before the states just integrated were looked at already)
                let mut stop = None;
                let mut cursor = 0;
                let mut k = c0 + 1;
                for (i, pair) in samples.windows(2).enumerate() {
                    if !may_change {
                        break;
                    }
                    let ((_, a), (tb, b)) = (&pair[0], &pair[1]);
                    let last = i + 2 == samples.len();
                    // the ticks read between these two states (the chunk's last tick is
                    // the integrator's own last state)
                    let inside = |k: u64| k < c1 && plant_t(k) < *tb || last && k == c1;
                    if !(k <= c1 && inside(k)) {
                        continue;
                    }
                    if self
                        .machine
                        .photo_holds_over(a.ring_position_m, b.ring_position_m)
                    {
                        // on to the first tick at or after the next state (past the
                        // last tick if this interval ends the chunk)
                        k = first_tick_at_or_after(*tb, t0, c0, dt, k + 1, c1);
                        if last && k == c1 {
                            k = c1 + 1;
                        }
                        continue;
                    }
                    while k <= c1 && inside(k) {
                        let ring_m = if k == c1 {
                            self.plant.outputs().ring_position_m
                        } else {
                            ring_from(samples, &mut cursor, plant_t(k))
                        };
                        if !self.machine.photo_holds_at(ring_m) {
                            stop = Some(k);
                            break;
                        }
                        k += 1;
                    }
                    if stop.is_some() {
                        break;
                    }
                }
                match stop {
                    Some(k) if k < c1 => {
                        // An event before the chunk's end: back to the last accepted
                        // state before its tick, and from there to the tick.
                        let i = samples.partition_point(|(t, _)| *t <= plant_t(k)).max(1) - 1;
                        // the tick's interval is one the scan looked into, at or after
                        // the first that may not hold: its start has a snapshot
                        let at = snapshots.partition_point(|(j, _)| *j < i);
                        let snapshot = snapshots
                            .get(at)
                            .filter(|(j, _)| *j == i)
                            .expect("a snapshot from the first step a sensor may not hold over on");
                        self.plant.restore(&snapshot.1);
                        // the step accepted from there is the one to try first
                        if let (Some(a), Some(next)) = (&mut self.adaptive, samples.get(i + 1)) {
                            a.set_next_step_s(next.0 - samples[i].0);
                        }
                        samples.truncate(i + 1);
                        snapshots.truncate(at + 1);
                        checked = checked.min(samples.len());
                        c1 = k;
                        event_at_c1 = true;
                    }
                    _ => {
                        // the windings over the chunk's ticks (Machine::drive with the
                        // held drives, the settled ones left out): the pre-scan's if it
                        // stepped them as far (or to their fixed point)
                        let reusable = prescan.filter(|&(stepped, fixed, _, _)| {
                            stepped == c1 - c0 || (fixed && stepped <= c1 - c0)
                        });
                        if let Some((_, _, coils, done)) = reusable {
                            (self.machine.coils, settled) = (coils, done);
                        } else {
                            for _ in c0..c1 {
                                if settled.iter().all(|&s| s) {
                                    break;
                                }
                                step_unsettled(&mut self.machine.coils, &voltages_v, dt, &mut settled);
                            }
                        }
                        // seen in the integrator's own state at c1: the next step senses
                        // it. Also when the scan found the event at a tick the plant was
                        // taken back to: the second scan, from an accepted state at the
                        // tick itself (the end of a run of one speed, or of a chunk), has nothing left
                        // to integrate, sees no interval over which a sensor may change,
                        // and would let the next chunk start at the tick unsensed (test
                        // `an_event_at_a_tick_an_accepted_state_falls_on_ends_the_stretch`).
                        ended = stop.is_some() || event_at_c1;
                        let exact = self.plant.outputs();
                        *samples.last_mut().expect("the chunk's start at least") =
                            (self.plant.time_s(), exact);
                        let mut cursor = 0;
                        self.prev_out = if c1 - c0 == 1 {
                            self.out
                        } else {
                            interpolate_from(samples, &mut cursor, plant_t(c1 - 1))
                        };
                        self.out = exact;
                        self.tick = c1;
                        chunks.push(AheadChunk {
                            c0,
                            c1,
                            dt_s: dt,
                            samples: rows_read(samples, c0, c1, dt, kept),
                            template,
                            motor_fitted: self.machine.motor_fitted,
                            windings: (!settled_at_start).then(|| Box::new(start.1)),
                            voltages_v,
                            lever_moves,
                            spring_n_per_m: self.spring_n_per_m,
                        });
                        break;
                    }
                }
            }
        }
        self.sync_adaptive_counts();
        // the plant's inputs and the lever as the last tick had them
        let last_s = self.tick.saturating_sub(1) as f64 * dt;
        self.last_plant_inputs = self.plant_inputs(last_s);
        (self.lever_mm, self.lever_rate_mm_s) = self.lever.at(last_s);
        for c in chunks {
            rec.push_chunk(c);
        }
        if self.tick == from {
            // an armature changes at the stretch's first tick: nothing skipped
            self.step();
            self.check_sane()?;
            rec.push_row(self.row());
            return Ok(());
        }
        // the optics saw every tick's ring but the last (which the next step senses)
        self.machine.sense(self.prev_out.ring_position_m);
        self.counts.ticks_skipped += self.tick - from;
        self.counts.stretches += 1;
        self.skip_backoff_ticks = MIN_STRETCH_TICKS;
        Ok(())
    }

    /// Redo `ticks` of a quiet stretch tick by tick, from its start (to which the
    /// caller has restored the system), with their rows recorded; the next stretch
    /// waits out the back-off.
    fn roll_back(&mut self, ticks: u64, mut push: impl FnMut(TraceRow)) -> Result<(), Divergence> {
        self.counts.stretches_rolled_back += 1;
        for _ in 0..ticks {
            self.step();
            self.check_sane()?;
            push(self.row());
        }
        self.skip_retry_at = self.tick + self.skip_backoff_ticks;
        self.skip_backoff_ticks = (2 * self.skip_backoff_ticks).min(MAX_STRETCH_TICKS);
        Ok(())
    }

    /// Fast-forward `ticks` logic ticks of a quiet stretch ([`System::quiet_ticks`]),
    /// pushing a row for each. Each tick runs as [`System::step`] does (events, lever,
    /// sensors, the machine's windings and sensor timers) but for the controller: its
    /// step is skipped and its outputs held, which the skip rule allows while its
    /// inputs and the motor terminals equal those of its last step (checked at every
    /// tick). The plant's inputs must equal the last tick's (checked), so it is
    /// advanced with them held: the fixed solver in its sub-steps per tick (the same
    /// run bit for bit), the adaptive one in steps across ticks, 0.1 s of ticks at a
    /// time, each tick's outputs interpolated linearly between the integrator's
    /// accepted states (the stretch's last tick is the integrator's own state). When a
    /// check fails at a tick (an input changed: a sensor edge, a WAS or pressure
    /// sample, a coil current, the motor's EMF), when an armature changes or a state
    /// fails [`System::check_sane`], the whole stretch is rolled back to its start
    /// ([`System::try_clone`]) and redone tick by tick through that tick, so every
    /// controller step the run keeps had the inputs it would have had.
    fn fast_forward(&mut self, ticks: u64, rows: &mut Vec<TraceRow>) -> Result<(), Divergence> {
        let Some(backup) = self.try_clone() else {
            // only a bare controller cannot be copied, and `quiet_ticks` excludes it
            for _ in 0..ticks {
                self.step();
                self.check_sane()?;
                rows.push(self.row());
            }
            return Ok(());
        };
        let Some((last_inputs, last_terminals)) = self.last_step else {
            return Ok(());
        };
        let rows_at = rows.len();
        let held = self.last_plant_inputs;
        let armatures = *self.plant.armatures();
        let dt = self.steps.logic_s;
        // the adaptive solver's accepted states over the present chunk: (plant time, outputs)
        let mut samples: Vec<(f64, PlantOutputs)> = Vec::new();
        let mut cursor = 0;
        let (mut chunk_from, mut chunk_to, mut chunk_t0) = (0u64, 0u64, 0.0);
        for j in 0..ticks {
            let events_before = self.events_applied();
            let t = self.sense();
            let mut same =
                events_before == self.events_applied() && self.motor_terminals_now() == last_terminals;
            if same && self.tick.is_multiple_of(self.control_every) {
                same = self.inputs_unchanged(&last_inputs);
            }
            same = same && self.drive_machine(t) == held;
            if same {
                match &mut self.adaptive {
                    None => {
                        self.step_plant_fixed(&held);
                        self.prev_out = self.out;
                        self.out = self.plant.outputs();
                    }
                    Some(a) => {
                        if j == chunk_to {
                            let len = CHUNK_TICKS.min(ticks - j);
                            samples.clear();
                            cursor = 0;
                            samples.push((self.plant.time_s(), self.plant.outputs()));
                            chunk_t0 = self.plant.time_s();
                            a.advance_observed(&mut self.plant, len as f64 * dt, &held, |p| {
                                samples.push((p.time_s(), p.outputs()))
                            });
                            (chunk_from, chunk_to) = (j, j + len);
                            self.sync_adaptive_counts();
                        }
                        self.prev_out = self.out;
                        self.out = if j + 1 == chunk_to {
                            self.plant.outputs()
                        } else {
                            let t_plant = chunk_t0 + (j + 1 - chunk_from) as f64 * dt;
                            interpolate_from(&samples, &mut cursor, t_plant)
                        };
                    }
                }
                self.tick += 1;
                same = *self.plant.armatures() == armatures && self.check_sane().is_ok();
            }
            if !same {
                // roll back, redo tick by tick through tick j
                *self = backup;
                rows.truncate(rows_at);
                return self.roll_back(j + 1, |r| rows.push(r));
            }
            rows.push(self.row());
        }
        self.counts.ticks_skipped += ticks;
        self.counts.stretches += 1;
        self.skip_backoff_ticks = MIN_STRETCH_TICKS;
        Ok(())
    }
}

/// `u` with the coil currents of the windings `coils` (indexed by [`Coil`]): the
/// magnitudes the valve armatures see. Each shut-off solenoid drives its own valve (V1:
/// A line, V2: B line); a circuit that fits only one of them drives both valves with
/// it (one coil for both, as a single V of Fig 8 would).
fn with_coil_currents(
    coils: &[Option<sbs_machine::winding::Winding>; sbs_control::COILS],
    u: PlantInputs,
) -> PlantInputs {
    let cur = |c: Coil| coils[c as usize].map_or(0.0, |w| w.current_a()).abs();
    let fitted = |c: Coil| coils[c as usize].is_some();
    let (v1_current_a, v2_current_a) = match (fitted(Coil::V1), fitted(Coil::V2)) {
        (true, true) => (cur(Coil::V1), cur(Coil::V2)),
        (true, false) => (cur(Coil::V1), cur(Coil::V1)),
        (false, true) => (cur(Coil::V2), cur(Coil::V2)),
        (false, false) => (0.0, 0.0),
    };
    PlantInputs {
        sa_current_a: cur(Coil::Sa),
        sb_current_a: cur(Coil::Sb),
        aux_left_current_a: cur(Coil::AuxSa),
        aux_right_current_a: cur(Coil::AuxSb),
        v1_current_a,
        v2_current_a,
        ..u
    }
}

/// Plant ticks advanced at once by the adaptive solver in a quiet stretch: 0.2 s, four
/// of its longest steps ([`DEFAULT_MAX_STEP_S`]), so a chunk ends on a step of full
/// length. A photo-sensor edge inside a chunk costs no re-integration (it is reached
/// from the last accepted state before its tick), so the length only trades the
/// chunks' own cost (a record entry, the windings' pre-scan) against the buffer of
/// the chunk's accepted states: 0.1 s took 1 % more instructions and 20 % more of
/// the memory a cold run first touches on mixed-60s, 0.5 s 1 % more instructions
/// (docs/performance.md, "The record and the summary from the states").
const CHUNK_TICKS: u64 = 200;

fn circuit_of(r: &mut RelayController, c: FaultCircuit) -> &mut sbs_circuit::Circuit {
    match c {
        FaultCircuit::Main => r.main_mut(),
        FaultCircuit::Aux => r.aux_mut(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sbs_control::PhotoSensor;

    fn builtin(name: &str) -> Netlist {
        sbs_circuit::builtin::load(name).unwrap().unwrap()
    }

    #[test]
    fn hold_point_is_halfway_between_stop_and_start() {
        // fig5-dc: 1-2 opens at 3 mm, 3-4 closes at 6 mm, 10 mm travel
        let g = lever_geometry(&builtin("fig5-dc")).unwrap();
        assert_eq!(
            g,
            LeverGeometry {
                full_mm: 10.0,
                hold_mm: 4.5
            }
        );
        // the Fig 7 lever actuator gives the same geometry
        assert_eq!(lever_geometry(&builtin("fig7-lever")).unwrap(), g);
    }

    #[test]
    fn sensors_are_placed_where_the_vehicle_has_them() {
        let n = builtin("fig5-dc");
        let p = PlantParams::default();
        let hw = Hardware::of_circuits(&n, &builtin("fig8-auxiliary"), &p).unwrap();
        let sensor = |s: PhotoSensor| {
            let q = *hw.machine.photo[s as usize].expect("fitted").params();
            (q.position_m, q.window_m, q.response_s)
        };
        let window = p.sensors.ring_width_m + p.sensors.beam_width_m;
        // the netlist's response time (1.5 ms), the vehicle's geometry (Fig 2)
        assert_eq!(sensor(PhotoSensor::P1), (p.sensors.p1_position_m, window, 1.5e-3));
        assert_eq!(sensor(PhotoSensor::P2), (p.sensors.p2_position_m, window, 1.5e-3));
        assert_eq!(sensor(PhotoSensor::P3), (0.0, window, 1.5e-3));
        assert!(hw.machine.photo[PhotoSensor::P3b as usize].is_none());
        // fig5-two-p3's second centre sensor keeps the netlist's geometry
        let hw = Hardware::of_circuits(&builtin("fig5-two-p3"), &builtin("fig8-auxiliary"), &p).unwrap();
        let q = hw.machine.photo[PhotoSensor::P3b as usize].expect("fitted");
        assert_eq!((q.params().position_m, q.params().window_m), (0.0, 4e-3));
    }

    #[test]
    fn a_control_circuit_without_the_valve_coils_is_refused() {
        let s = Scenario::parse(
            "name = \"t\"\nduration_s = 1.0\ncontrol = \"x\"\nvehicle = \"mf135\"\n",
            "t",
        )
        .unwrap();
        // Fig 5 with the S-A coil taken out: the coupling has nothing to drive port A with
        let mut n = builtin("fig5-dc");
        n.elements.retain(|e| e.name != "SA");
        let err = System::new(
            &s,
            &n,
            &builtin("fig8-auxiliary"),
            PlantParams::default(),
            1000.0,
            Steps::default(),
        )
        .err()
        .expect("no SA");
        assert!(err.to_string().contains("no element `SA`"), "{err}");
    }

    /// The system on Fig 5 and Fig 8 with plant `p`.
    fn fig5_system(s: &Scenario, p: PlantParams) -> System {
        System::new(
            s,
            &builtin("fig5-dc"),
            &builtin("fig8-auxiliary"),
            p,
            1000.0,
            Steps::default(),
        )
        .unwrap()
    }

    fn quick_run(p: PlantParams) -> Result<Vec<TraceRow>, Divergence> {
        let s = Scenario::parse(
            "name = \"t\"\nduration_s = 0.5\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n",
            "t",
        )
        .unwrap();
        let mut sys = fig5_system(&s, p);
        sys.run(|_| {})
    }

    #[test]
    fn a_copy_taken_mid_run_runs_on_exactly_as_the_original() {
        // the relay circuits and the ECU: copy at 0.7 s (mid-turn), run both to 2 s
        let s = Scenario::load("opposite-press-in-return").unwrap();
        let p = PlantParams::default();
        let relay = fig5_system(&s, p.clone());
        let hw = Hardware::of_circuits(&builtin("fig5-dc"), &builtin("fig8-auxiliary"), &p).unwrap();
        let ecu = System::with_ecu(
            &s,
            hw.clone(),
            sbs_ecu::Ecu::new(sbs_ecu::EcuParams::default()),
            p.clone(),
            1000.0,
            Steps::default(),
        )
        .unwrap();
        for mut a in [relay, ecu] {
            (0..700).for_each(|_| a.step());
            let mut b = a.try_clone().expect("a known controller copies");
            for _ in 0..1300 {
                a.step();
                b.step();
                assert_eq!(a.row(), b.row());
            }
            assert!(a.row().wheel_angle_deg.abs() > 1.0, "the wheels moved");
        }
        // the ECU held by type runs as the same ECU behind the trait
        let boxed: Box<dyn Controller> = Box::new(sbs_ecu::Ecu::new(sbs_ecu::EcuParams::default()));
        let mut generic =
            System::with_controller(&s, hw.clone(), boxed, p.clone(), 1000.0, Steps::default()).unwrap();
        assert!(
            generic.try_clone().is_none(),
            "a bare controller cannot be copied"
        );
        let ecu = sbs_ecu::Ecu::new(sbs_ecu::EcuParams::default());
        let mut typed = System::with_ecu(&s, hw, ecu, p, 1000.0, Steps::default()).unwrap();
        for _ in 0..3000 {
            generic.step();
            typed.step();
            assert_eq!(generic.row(), typed.row());
        }
    }

    #[test]
    fn a_stretch_run_ahead_ends_at_the_first_tick_whose_lever_contacts_differ() {
        // mixed-60s's first 12 s (turns to the hold point, held, released; no aux,
        // set or fault event), stepped tick by tick with the adaptive solver: at every
        // tick a stretch run ahead could start, every tick it would span (`quiet_ticks`,
        // whose search over a moving lever bisects) must sense the switch contacts of
        // the controller's last step, looked at one by one, and a stretch shorter than
        // its limits must end just before a tick whose contacts differ
        let s = Scenario::load("mixed-60s").unwrap();
        let steps = Steps::with_solver(PlantSolver::adaptive(DEFAULT_SOLVER_RTOL));
        let mut sys = System::new(
            &s,
            &builtin("fig5-dc"),
            &builtin("fig8-auxiliary"),
            PlantParams::default(),
            1000.0,
            steps,
        )
        .unwrap();
        let n_end = 12_000;
        let (mut checked, mut ended_on_contacts) = (0, 0);
        while sys.tick < n_end {
            let q = sys.quiet_ticks(n_end);
            if q > 0 && sys.runs_ahead() {
                let seen = sys.last_step.as_ref().map(|(i, _)| (i.b1, i.b2)).unwrap();
                let contacts_at = |m: u64| {
                    let (mm, _) = sys.lever.at((sys.tick + m) as f64 * sys.steps.logic_s);
                    sys.machine.switch_box.contacts(mm)
                };
                for m in 0..q {
                    assert_eq!(
                        contacts_at(m),
                        seen,
                        "tick {} + {m} of a stretch of {q}",
                        sys.tick
                    );
                }
                checked += 1;
                if q < MAX_STRETCH_TICKS && sys.tick + q < n_end {
                    assert_ne!(
                        contacts_at(q),
                        seen,
                        "tick {}: a stretch of {q} ends early",
                        sys.tick
                    );
                    ended_on_contacts += 1;
                }
            }
            sys.step();
        }
        assert!(
            checked > 10 && ended_on_contacts > 0,
            "{checked} stretches, {ended_on_contacts} ended on contacts"
        );
    }

    #[test]
    fn a_stretch_with_a_photo_sensor_edge_inside_it_is_rolled_back_and_redone_tick_by_tick() {
        // turn-and-return at 5 s: returned and at rest, the relay quiet. A P3 whose
        // output reads clear (as built for a ring at the centre) while the ring sits
        // 1 mm inside its window, with a 50 ms response: its output opens 50 ms later,
        // inside the quiet stretch that starts now
        let s = Scenario::load("turn-and-return").unwrap();
        let mut sys = fig5_system(&s, PlantParams::default());
        while sys.time_s() < 5.0 - 1e-9 {
            sys.step();
        }
        let ring = sys.out.ring_position_m;
        let p3 = sbs_machine::PhotoSensorParams {
            position_m: ring + 1e-3 * ring.signum(),
            window_m: 4e-3,
            response_s: 0.05,
        };
        assert!(p3.position_m.abs() > 2e-3, "built clear: ring at {ring} m");
        sys.machine.photo[PhotoSensor::P3 as usize] = Some(sbs_machine::PhotoSensorModel::new(p3));
        assert!(sys.machine.photo_outputs()[PhotoSensor::P3 as usize]);
        // one tick for the controller to see it (the vehicle's own P3 read open)
        sys.step();
        // tick by tick: the controller sees P3 open 50 ticks on
        let mut by_tick = sys.try_clone().unwrap();
        let start = by_tick.tick;
        let mut probe = sys.try_clone().unwrap();
        let edge = (0..200)
            .find(|_| {
                probe.step();
                !probe.controller_inputs().photo(PhotoSensor::P3)
            })
            .expect("P3 opens");
        assert!((40..=55).contains(&edge), "{edge}");
        let rows_by_tick = by_tick.run(|_| {}).unwrap();
        sys.steps.skip_quiet = true;
        assert!(sys.quiet_ticks(6000) > edge as u64, "the stretch spans the edge");
        let rows = sys.run(|_| {}).unwrap();
        assert_eq!(rows.len(), rows_by_tick.len());
        assert_eq!(rows, rows_by_tick, "the same run bit for bit (fixed solver)");
        let c = sys.integration_counts();
        assert_eq!(c.stretches_rolled_back, 1, "{c:?}");
        assert!(
            c.stretches >= 1 && c.ticks_skipped > 500,
            "a stretch after the edge: {c:?}"
        );
        assert_eq!(by_tick.integration_counts().ticks_skipped, 0);
        assert_eq!(start, 5001);
    }

    #[test]
    fn pressure_beyond_ten_times_the_relief_stops_the_run() {
        // A dead-headed pump settles where its internal leakage g_L·p and the relief
        // g_R·(p − p_crack), g_R = Q_rated/Δp_override, take its flow Q:
        // p = (Q + g_R·p_crack)/(g_L + g_R). With a 1e5 bar override that is ≈ 2000 bar
        // (leakage-limited; the valve-edge leakage, 4 % of g_L, ignored), beyond the
        // 1250 bar bound; the default override settles at 133 bar and passes.
        let mut p = PlantParams::default();
        p.hydraulics.relief_override_pa = 1e5 * 1e5;
        let h = &p.hydraulics;
        let g_r = h.relief_rated_flow_m3_per_s / h.relief_override_pa;
        let settle_bar = (h.pump_flow_m3_per_s + g_r * h.relief_pressure_pa)
            / (h.pump_leakage_m3_per_s_per_pa + g_r)
            / 1e5;
        assert!(settle_bar > 1900.0, "{settle_bar}");
        let d = match quick_run(p) {
            Ok(rows) => panic!("ran to the end, {} rows", rows.len()),
            Err(d) => d,
        };
        assert_eq!(d.quantity, "pump_pressure_bar");
        // stopped at the first crossing: within one 1 ms tick's rise (≈ 6 bar) of it
        assert!(d.value > 1250.0 && d.value < 1260.0, "{d}");
        assert!(d.t_s > 0.0 && d.t_s < 0.5, "{d}");
        assert!(d.likely.contains("pump_flow_l_per_min"), "{d}");
        let rows = quick_run(PlantParams::default()).expect("the default plant stays sane");
        let peak = rows.iter().map(|r| r.pump_pressure_bar).fold(0.0, f64::max);
        assert!(peak < 150.0, "{peak}");
    }

    #[test]
    fn a_non_finite_state_or_a_failed_solve_is_insane() {
        let s = Scenario::load("turn-and-return").unwrap();
        let mut sys = fig5_system(&s, PlantParams::default());
        sys.step();
        assert_eq!(sys.check_sane(), Ok(()));
        let good = sys.out;
        sys.out.chamber_b_pa = f64::NAN;
        let d = sys.check_sane().unwrap_err();
        assert_eq!(
            (d.quantity, d.why.as_str()),
            ("chamber_b_bar", "not a finite number")
        );
        assert_eq!(d.t_s, 0.001);
        sys.out = good;
        sys.out.cylinder_position_m = 0.146;
        assert_eq!(sys.check_sane().unwrap_err().quantity, "cylinder_position_mm");
        sys.out.cylinder_position_m = 0.144; // within 5 mm of the 140 mm stop
        assert_eq!(sys.check_sane(), Ok(()));
    }

    #[test]
    fn events_take_effect_at_the_nearest_logic_tick() {
        let run = |t_event: &str| {
            let s = Scenario::parse(
                &format!(
                    "name = \"t\"\nduration_s = 0.01\ncontrol = \"fig5-dc\"\nvehicle = \"mf135\"\n[[set]]\nt_s = {t_event}\nengine = false\n"
                ),
                "t",
            )
            .unwrap();
            let mut sys = fig5_system(&s, PlantParams::default());
            // the tick (in ms) at which the engine goes off
            (0..10).find(|_| {
                sys.step();
                !sys.engine_on
            })
        };
        assert_eq!(run("0.0024"), Some(2), "2.4 ms rounds to the 2 ms tick");
        assert_eq!(run("0.0026"), Some(3), "2.6 ms rounds to the 3 ms tick");
        assert_eq!(
            run("0.003"),
            Some(3),
            "a time on the grid takes effect at its own tick"
        );
    }
}
