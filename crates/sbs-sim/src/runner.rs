//! Running a scenario end to end: resolve the vehicle and circuits it names, build the
//! system, run it, summarise.

use crate::record::Recording;
use crate::roles::{self, Role};
use crate::scenario::Scenario;
use crate::system::{Divergence, IntegrationCounts, SolverCounts, Steps, System, SystemError};
use crate::trace::{Summary, SummaryBuilder, TraceRow};
use sbs_circuit::Netlist;
use sbs_config::{SourceError, Vehicle};
use sbs_hydraulics::params::PlantParams;

/// The auxiliary circuit used unless a scenario says otherwise (paper Fig 8).
pub const DEFAULT_AUX_CIRCUIT: &str = "fig8-auxiliary";

/// The `control` name that selects the software ECU (`sbs-ecu`) instead of a relay
/// circuit.
pub const ECU_CONTROL: &str = "ecu";

/// The main circuit whose machine the ECU drives: the paper's Fig 5 DC wiring of the
/// switch box b1/b2 (double stop-start switches), P1/P2/P3 and the coils S-A, S-B (the
/// auxiliary side is the scenario's `aux_control`, Fig 8 by default).
pub const ECU_MACHINE_CIRCUIT: &str = "fig5-dc";

/// True when `control` names the software ECU.
pub fn is_ecu(control: &str) -> bool {
    control == ECU_CONTROL
}

/// The system of a scenario with the ECU of `params` on the machine of `main` and
/// `aux`.
pub fn ecu_system_with(
    scenario: &Scenario,
    main: &Netlist,
    aux: &Netlist,
    plant: PlantParams,
    params: sbs_ecu::EcuParams,
    spring_n_per_m: f64,
    steps: Steps,
) -> Result<System, SystemError> {
    let hardware = crate::relay::Hardware::of_circuits(main, aux, &plant)?;
    let ecu = sbs_ecu::Ecu::new(params);
    let mut sys = System::with_ecu(scenario, hardware, ecu, plant, spring_n_per_m, steps)?;
    sys.set_guidance_key(params.guidance_key);
    Ok(sys)
}

/// The `[ecu]` parameters of `vehicle` (checked when the file was loaded), for every
/// front end that builds an ECU system (simulate, the FMU, the live server).
pub fn ecu_params(vehicle: &Vehicle) -> Result<sbs_ecu::EcuParams, SystemError> {
    vehicle.ecu_params().map_err(|e| {
        SystemError::Controller(format!(
            "vehicle `{}`: {}: {} (expected {})",
            vehicle.name(),
            e.key,
            e.reason,
            e.expected
        ))
    })
}

/// Why a run could not start. Every variant is a problem with the user's input.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A scenario, vehicle or netlist file problem (file:line:column, key, expected).
    #[error("{0}")]
    Source(#[from] SourceError),
    /// A name that is neither a built-in circuit nor a readable file.
    #[error("{name}: {why}; expected a netlist file or one of: {builtins}")]
    UnknownCircuit {
        /// As given.
        name: String,
        /// What went wrong.
        why: String,
        /// Built-in names.
        builtins: String,
    },
    /// The parts do not fit together.
    #[error("{0}")]
    System(#[from] SystemError),
}

/// A built-in circuit by name, or a netlist file by path.
pub fn load_circuit(name_or_path: &str) -> Result<Netlist, RunError> {
    if let Some(n) = sbs_circuit::builtin::load(name_or_path) {
        return Ok(n?);
    }
    let builtins = sbs_circuit::builtin::names().collect::<Vec<_>>().join(", ");
    if std::path::Path::new(name_or_path).is_dir() {
        return Err(RunError::UnknownCircuit {
            name: name_or_path.to_string(),
            why: "is a directory, not a netlist file".into(),
            builtins,
        });
    }
    let text = std::fs::read_to_string(name_or_path).map_err(|e| RunError::UnknownCircuit {
        name: name_or_path.to_string(),
        why: format!("not a built-in circuit and cannot be read ({e})"),
        builtins,
    })?;
    Ok(Netlist::parse(&text, name_or_path)?)
}

/// Everything a run needs, resolved and checked, before any simulation.
pub struct Prepared {
    /// The scenario (with `control` and `vehicle` as used).
    pub scenario: Scenario,
    /// The vehicle.
    pub vehicle: Vehicle,
    /// Main control circuit.
    pub main: Netlist,
    /// Auxiliary circuit.
    pub aux: Netlist,
    /// The vehicle's plant, in SI units.
    pub plant: PlantParams,
}

/// Resolve a scenario's vehicle and circuits; `vehicle` and `control` override the
/// scenario's own. Fails on any input problem, before anything runs.
pub fn prepare(
    scenario: &Scenario,
    vehicle: Option<&str>,
    control: Option<&str>,
) -> Result<Prepared, RunError> {
    let mut scenario = scenario.clone();
    if let Some(v) = vehicle {
        scenario.vehicle = v.to_string();
        scenario.at.vehicle = None;
    }
    if let Some(c) = control {
        scenario.control = c.to_string();
        scenario.at.control = None;
    }
    let vehicle = Vehicle::load(&scenario.vehicle).map_err(|e| {
        // A name that finds no file is the scenario's (or the option's) problem; an
        // error inside a vehicle file already names that file and line.
        if e.line.is_some() {
            RunError::Source(e)
        } else {
            let located = scenario.name_error("vehicle", format!("`{}`: {}", scenario.vehicle, e.message));
            RunError::Source(match &e.expected {
                Some(x) => located.expected(x.clone()),
                None => located,
            })
        }
    })?;
    let ecu = is_ecu(&scenario.control);
    if !ecu && !scenario.guidance.is_empty() {
        return Err(RunError::Source(
            scenario
                .name_error(
                    "control",
                    format!("`{}` cannot take the `[[guidance]]` stream", scenario.control),
                )
                .expected(format!(
                    "`{ECU_CONTROL}` (the software controller) for a scenario with `[[guidance]]`"
                )),
        ));
    }
    let main_name = if ecu {
        ECU_MACHINE_CIRCUIT
    } else {
        scenario.control.as_str()
    };
    let main = load_role(&scenario, "control", main_name, Role::Main)?;
    let aux = load_role(&scenario, "aux_control", &scenario.aux_control, Role::Aux)?;
    let plant = crate::plant_params(&vehicle)?;
    // build once to check that the parts fit (cheap: no time is simulated)
    system(&scenario, &main, &aux, &plant, &vehicle, Steps::default())?;
    Ok(Prepared {
        scenario,
        vehicle,
        main,
        aux,
        plant,
    })
}

/// Load the circuit named by the scenario's `key` and check it fits `role`; a name
/// that finds nothing, or a circuit in the wrong role, is reported at the key's place
/// in the scenario file (or as the command-line option that gave it).
fn load_role(scenario: &Scenario, key: &str, name: &str, role: Role) -> Result<Netlist, RunError> {
    let netlist = load_circuit(name).map_err(|e| match e {
        RunError::UnknownCircuit { name, why, builtins } => {
            RunError::Source(scenario.name_error(key, format!("`{name}`: {why}")).expected(
                if key == "control" {
                    format!("a netlist file, `{ECU_CONTROL}` (the software controller) or one of: {builtins}")
                } else {
                    format!("a netlist file or one of: {builtins}")
                },
            ))
        }
        other => other,
    })?;
    roles::check(&netlist, role)
        .map_err(|why| RunError::Source(scenario.name_error(key, why).expected(roles::expected(role))))?;
    Ok(netlist)
}

/// The system of a run: the relay circuits, or the ECU when `control = "ecu"`.
fn system(
    scenario: &Scenario,
    main: &Netlist,
    aux: &Netlist,
    plant: &PlantParams,
    vehicle: &Vehicle,
    steps: Steps,
) -> Result<System, SystemError> {
    let spring_n_per_m = spring(vehicle);
    if is_ecu(&scenario.control) {
        let params = ecu_params(vehicle)?;
        ecu_system_with(scenario, main, aux, plant.clone(), params, spring_n_per_m, steps)
    } else {
        System::new(scenario, main, aux, plant.clone(), spring_n_per_m, steps)
    }
}

fn spring(v: &Vehicle) -> f64 {
    v.core_params().switch_lever.switch_spring_n_per_m
}

/// The trace of a finished run at its output interval, made from the run's record
/// ([`Recording`]) when it is first read: the rows of the quiet stretches are
/// interpolated from the integrator's states only if a caller asks for them (writes
/// the CSV, plots, compares), never for the summary alone. Reads as a `Vec<TraceRow>`.
pub struct Trace {
    recording: Recording,
    every: usize,
    rows: std::sync::OnceLock<Vec<TraceRow>>,
}

impl Trace {
    /// The trace of `recording` at every `every`-th row (and the last).
    pub fn new(recording: Recording, every: usize) -> Self {
        Self {
            recording,
            every: every.max(1),
            rows: std::sync::OnceLock::new(),
        }
    }

    /// The run's record at the full logic rate.
    pub fn recording(&self) -> &Recording {
        &self.recording
    }

    /// The rows, made if not yet read.
    pub fn into_vec(self) -> Vec<TraceRow> {
        let Self {
            recording,
            every,
            rows,
        } = self;
        rows.into_inner().unwrap_or_else(|| recording.rows_every(every))
    }
}

impl std::ops::Deref for Trace {
    type Target = Vec<TraceRow>;
    fn deref(&self) -> &Vec<TraceRow> {
        self.rows.get_or_init(|| self.recording.rows_every(self.every))
    }
}

impl std::fmt::Debug for Trace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl PartialEq for Trace {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl<'a> IntoIterator for &'a Trace {
    type Item = &'a TraceRow;
    type IntoIter = std::slice::Iter<'a, TraceRow>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl IntoIterator for Trace {
    type Item = TraceRow;
    type IntoIter = std::vec::IntoIter<TraceRow>;
    fn into_iter(self) -> Self::IntoIter {
        self.into_vec().into_iter()
    }
}

/// A finished run.
pub struct RunResult {
    /// The trace at the output interval (made when first read).
    pub rows: Trace,
    /// Its summary.
    pub summary: Summary,
    /// How far the wheels ran past the limit angle the vehicle's sensor placement
    /// sets (the mean wheel angle with the rod at P1's or P2's entering edge), deg,
    /// the larger of the two sides; `None` if neither edge was reached.
    pub limit_overshoot_deg: Option<f64>,
    /// The relay circuits' solver counters at the end (both 0 in a good run).
    pub solver: SolverCounts,
    /// What the plant's integration did ([`Steps::solver`]).
    pub integration: IntegrationCounts,
}

/// The wheels' run past the limit angles P1 and P2 set on `plant` (see
/// [`RunResult::limit_overshoot_deg`]), from the full-rate trace `rows`.
pub fn limit_overshoot_deg(plant: &PlantParams, rows: &[TraceRow]) -> Option<f64> {
    let max_mm = rows
        .iter()
        .map(|r| r.cylinder_position_mm)
        .fold(f64::MIN, f64::max);
    let min_mm = rows
        .iter()
        .map(|r| r.cylinder_position_mm)
        .fold(f64::MAX, f64::min);
    let max_deg = rows.iter().map(|r| r.wheel_angle_deg).fold(f64::MIN, f64::max);
    let min_deg = rows.iter().map(|r| r.wheel_angle_deg).fold(f64::MAX, f64::min);
    overshoot_from_extremes(plant, (max_mm, min_mm), (max_deg, min_deg))
}

/// [`limit_overshoot_deg`] from the trace's largest and smallest rod positions, mm,
/// and wheel angles, deg.
fn overshoot_from_extremes(
    plant: &PlantParams,
    (max_mm, min_mm): (f64, f64),
    (max_deg, min_deg): (f64, f64),
) -> Option<f64> {
    let linkage = sbs_hydraulics::Linkage::new(&plant.linkage);
    let s = &plant.sensors;
    let half = 0.5 * (s.ring_width_m + s.beam_width_m);
    let angle = |travel_m: f64| linkage.pose(travel_m).mean_angle_rad().to_degrees();
    let (edge_l, edge_r) = (s.p1_position_m - half, s.p2_position_m + half);
    let left = (max_mm * 1e-3 >= edge_l).then(|| max_deg - angle(edge_l));
    let right = (min_mm * 1e-3 <= edge_r).then(|| angle(edge_r) - min_deg);
    match (left, right) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

impl Prepared {
    /// The system at rest at t = 0, for a caller that steps it itself (a host, a test
    /// that reads the circuits or the machine between steps).
    pub fn system(&self, steps: Steps) -> Result<System, SystemError> {
        system(
            &self.scenario,
            &self.main,
            &self.aux,
            &self.plant,
            &self.vehicle,
            steps,
        )
    }

    /// Run to the end with `steps`, calling `progress` with the simulated time. A run
    /// whose state leaves the sane region stops with the [`Divergence`].
    pub fn run(&self, steps: Steps, progress: impl FnMut(f64)) -> Result<RunResult, Divergence> {
        let mut sys = self.system(steps).expect("checked by prepare");
        let recording = sys.record(progress)?;
        // one pass over the rows as they are made: the summary and the extremes
        let mut b = SummaryBuilder::new(
            &self.scenario,
            sys.plant().params().vehicle.wheelbase_m,
            recording.len(),
        );
        recording.summarize_into(&mut b);
        let limit_overshoot_deg =
            overshoot_from_extremes(&self.plant, b.cylinder_extremes_mm(), b.wheel_extremes_deg());
        let summary = b.finish();
        let solver = sys.solver_counts();
        let integration = sys.integration_counts();
        Ok(RunResult {
            rows: Trace::new(recording, steps.output_every as usize),
            summary,
            limit_overshoot_deg,
            solver,
            integration,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(name: &str) -> RunResult {
        let s = Scenario::load(name).unwrap();
        prepare(&s, None, None)
            .unwrap()
            .run(Steps::default(), |_| {})
            .unwrap()
    }

    #[test]
    fn limit_overshoot_is_the_run_past_the_sixty_degree_edge_and_none_short_of_it() {
        // mf135.toml places P1 at r_K·sin 60° + 2.5 mm (to the µm: 0.86 µm short, i.e.
        // 6e-4° at dδ/ds = 1/(r_K·cos 60°)): its entering edge is at 60°, so the
        // overshoot is the largest angle less 60°
        let r = run("turn-and-return");
        let o = r.limit_overshoot_deg.unwrap();
        assert!((o - (r.summary.max_wheel_angle_deg - 60.0)).abs() < 1e-3, "{o}");
        assert!(o > 2.0 && o < 3.5, "the documented 62.7° limit: {o}");
        // the hold scenario stops at 26°, far from either edge
        assert_eq!(run("hold").limit_overshoot_deg, None);
    }

    #[test]
    fn trace_shows_the_supply_dropout_the_motor_current_and_no_lamp() {
        // supply-interruption: the main supply is off for 50 ms during the return
        let r = run("supply-interruption");
        let off: Vec<_> = r.rows.iter().filter(|row| row.supply_v == 0.0).collect();
        assert!(
            (45..=55).contains(&off.len()),
            "{} rows without supply",
            off.len()
        );
        assert!(r
            .rows
            .iter()
            .all(|row| row.supply_v == 0.0 || row.supply_v == 24.0));
        assert!(r.rows.iter().all(|row| !row.warning_on), "Fig 5 has no lamp");
        // engine-off-aux: the motor runs only while an auxiliary switch is pressed
        let aux = run("engine-off-aux");
        assert!(aux.rows.iter().any(|row| row.aux_motor_a > 1.0));
        assert!(aux.rows.first().is_some_and(|row| row.aux_motor_a == 0.0));
    }

    #[test]
    fn each_shut_off_coil_drives_its_own_valve_closure_in_the_trace() {
        // engine-off-aux: Fig 8 feeds V1 and V2 together while an auxiliary switch is
        // pressed; each closes its valve (τ = 30 ms), and both are open before.
        let r = run("engine-off-aux");
        assert!(r
            .rows
            .first()
            .is_some_and(|x| x.v1_closure == 0.0 && x.v2_closure == 0.0));
        let shut = r.rows.iter().filter(|x| x.v1_closure > 0.99).count();
        assert!(shut > 100, "{shut} rows with V1 closed");
        assert!(r
            .rows
            .iter()
            .all(|x| (x.v1_closure > 0.99) == (x.v2_closure > 0.99)));
        // The relief never works with the engine off.
        assert_eq!(r.summary.relief_heat_j, 0.0);
    }

    #[test]
    fn a_good_run_has_no_failed_or_unconverged_solves() {
        assert_eq!(run("turn-and-return").solver, SolverCounts::default());
    }
}
