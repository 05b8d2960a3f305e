//! One FMU instance in Rust terms: the FMI 2.0 co-simulation state machine over
//! [`sbs_sim::system::System`], with every bad call an [`FmiError`] (the C layer,
//! `ffi.rs`, turns it into a status and a log message).
//!
//! Get/set state is by **replay**: the system holds trait objects (the controller)
//! that cannot be cloned, but it is deterministic bit for bit, so a saved state is the
//! parameters, the time and the log of input changes, and restoring it rebuilds the
//! system and replays the log. Restoring costs simulating up to the saved time again
//! (docs/fmu.md, limitations).

use crate::model::{self, Input, Role, Type, Var, LOGIC_STEP_S};
use sbs_circuit::Netlist;
use sbs_config::Vehicle;
use sbs_control::{Coil, Controller, ControllerInputs, ControllerOutputs, Drive, COILS};
use sbs_sim::scenario::AuxPress;
use sbs_sim::system::{ExternalInputs, Steps, System};
use sbs_sim::Scenario;
use std::path::Path;
use std::sync::{Arc, Mutex};

/// The controller of `--control none`: its outputs are the host's coil drives,
/// set before each tick through the shared cell.
struct HostController {
    drives: Arc<Mutex<ControllerOutputs>>,
}

impl Controller for HostController {
    fn tick_s(&self) -> f64 {
        LOGIC_STEP_S
    }

    fn step(&mut self, _now_s: f64, _inputs: &ControllerInputs) -> ControllerOutputs {
        *self.drives.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The host's drives as controller outputs.
fn outputs_of(drives: &[f64; COILS + 1]) -> ControllerOutputs {
    let mut o = ControllerOutputs::default();
    for (c, d) in Coil::ALL.iter().zip(drives) {
        o.set_coil(*c, Drive::Duty(*d));
    }
    o.aux_motor = Drive::Duty(drives[COILS]);
    o
}

/// FMI status of a failed call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// `fmi2Warning`: the call did what it could.
    Warning,
    /// `fmi2Error`: the call did nothing (or the step failed); the instance may be
    /// reset or freed.
    Error,
}

/// A refused call: its status, the log category and the message.
#[derive(Debug, Clone, PartialEq)]
pub struct FmiError {
    /// Status returned.
    pub status: Status,
    /// Log category (`logStatusError`, …).
    pub category: &'static str,
    /// What went wrong, for the logger.
    pub message: String,
}

fn err(message: impl Into<String>) -> FmiError {
    FmiError {
        status: Status::Error,
        category: "logStatusError",
        message: message.into(),
    }
}

/// Where the instance is in the FMI 2.0 co-simulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// After `fmi2Instantiate` (or `fmi2Reset`).
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping.
    StepComplete,
    /// A step failed (the model left its valid region); only reset, get and free.
    StepFailed,
    /// After `fmi2Terminate`.
    Terminated,
}

/// What an FMU is built from: the vehicle, the circuits and the controller choice,
/// read from the FMU's `resources/` (see [`Config::from_resources`]).
#[derive(Debug, Clone)]
pub struct Config {
    /// The vehicle (the parameters' start values).
    pub vehicle: Vehicle,
    /// The controller: a relay circuit's name, or `ecu`.
    pub control: String,
    /// Main circuit (for `ecu`, the machine the ECU drives).
    pub main: Netlist,
    /// Auxiliary circuit.
    pub aux: Netlist,
}

/// A built system and, with `--control none`, the cell its host controller reads.
type Built = (System, Option<Arc<Mutex<ControllerOutputs>>>);

/// File names in the FMU's `resources/`.
pub mod files {
    /// The vehicle file.
    pub const VEHICLE: &str = "vehicle.toml";
    /// The main circuit's netlist.
    pub const MAIN: &str = "main-circuit.toml";
    /// The auxiliary circuit's netlist.
    pub const AUX: &str = "aux-circuit.toml";
    /// One line: the controller (`ecu` or the main circuit's name).
    pub const CONTROL: &str = "control.txt";
}

impl Config {
    /// A vehicle (file or built-in name) and a controller (`ecu`, a built-in circuit's
    /// name or a netlist file), as `sbs simulate --vehicle --control` resolves them,
    /// with the default auxiliary circuit (Fig 8).
    pub fn new(vehicle: &str, control: &str) -> Result<Config, String> {
        let vehicle = Vehicle::load(vehicle).map_err(|e| e.to_string())?;
        let main_name = if sbs_sim::runner::is_ecu(control) || control == model::HOST_CONTROL {
            sbs_sim::runner::ECU_MACHINE_CIRCUIT
        } else {
            control
        };
        let main = sbs_sim::runner::load_circuit(main_name).map_err(|e| e.to_string())?;
        let aux =
            sbs_sim::runner::load_circuit(sbs_sim::runner::DEFAULT_AUX_CIRCUIT).map_err(|e| e.to_string())?;
        let config = Config {
            vehicle,
            control: control.to_string(),
            main,
            aux,
        };
        config.build(&config.vehicle, model::default_engine_speed_rpm())?;
        Ok(config)
    }

    /// Read the files [`files`] names from an FMU's unpacked `resources/` folder.
    pub fn from_resources(dir: &Path) -> Result<Config, String> {
        let read = |name: &str| {
            let p = dir.join(name);
            std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))
        };
        let vehicle_path = dir.join(files::VEHICLE);
        let vehicle = Vehicle::load(&vehicle_path.to_string_lossy()).map_err(|e| e.to_string())?;
        let control = read(files::CONTROL)?.trim().to_string();
        let main_path = dir.join(files::MAIN).to_string_lossy().into_owned();
        let aux_path = dir.join(files::AUX).to_string_lossy().into_owned();
        let main = Netlist::parse(&read(files::MAIN)?, &main_path).map_err(|e| e.to_string())?;
        let aux = Netlist::parse(&read(files::AUX)?, &aux_path).map_err(|e| e.to_string())?;
        let config = Config {
            vehicle,
            control,
            main,
            aux,
        };
        config.build(&config.vehicle, model::default_engine_speed_rpm())?;
        Ok(config)
    }

    /// Whether the host drives the coils (`--control none`).
    pub fn host_drives(&self) -> bool {
        self.control == model::HOST_CONTROL
    }

    /// The system for `vehicle` (this config's, with parameters changed) at its start.
    fn build(&self, vehicle: &Vehicle, engine_speed_rpm: f64) -> Result<Built, String> {
        // A scenario with no timelines: every input is the host's.
        let text = format!(
            "name = \"fmu\"\nduration_s = 1.0\ncontrol = \"{}\"\nvehicle = \"{}\"\nengine_speed_rpm = {engine_speed_rpm:?}\n",
            self.main.name.replace(['"', '\\'], ""),
            sbs_config::DEFAULT_VEHICLE,
        );
        let scenario = Scenario::parse(&text, "<fmu>").map_err(|e| e.to_string())?;
        let plant = sbs_sim::plant_params(vehicle).map_err(|e| e.to_string())?;
        let spring = vehicle.core_params().switch_lever.switch_spring_n_per_m;
        let steps = Steps::default();
        let mut cell = None;
        let sys = if self.host_drives() {
            // the machine the ECU drives (Fig 5 DC and Fig 8's parts), no logic
            let hardware = sbs_sim::relay::Hardware::of_circuits(&self.main, &self.aux, &plant)
                .map_err(|e| e.to_string())?;
            let drives = Arc::new(Mutex::new(ControllerOutputs::default()));
            cell = Some(drives.clone());
            System::with_controller(
                &scenario,
                hardware,
                Box::new(HostController { drives }),
                plant,
                spring,
                steps,
            )
        } else if sbs_sim::runner::is_ecu(&self.control) {
            sbs_sim::runner::ecu_params(vehicle).and_then(|params| {
                sbs_sim::runner::ecu_system_with(
                    &scenario, &self.main, &self.aux, plant, params, spring, steps,
                )
            })
        } else {
            System::new(&scenario, &self.main, &self.aux, plant, spring, steps)
        };
        sys.map(|s| (s, cell)).map_err(|e| e.to_string())
    }
}

/// The inputs' present values.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Inputs {
    lever_travel_mm: f64,
    speed_kmh: f64,
    aux_switch: i32,
    engine_on: bool,
    supply_on: bool,
    aux_supply_on: bool,
    /// `--control none`: the coils' and the motor relay's drives, 0..1.
    drives: [f64; COILS + 1],
}

impl Default for Inputs {
    fn default() -> Self {
        Self {
            lever_travel_mm: 0.0,
            speed_kmh: 0.0,
            aux_switch: 0,
            engine_on: true,
            supply_on: true,
            aux_supply_on: true,
            drives: [0.0; COILS + 1],
        }
    }
}

impl Inputs {
    fn external(&self) -> ExternalInputs {
        ExternalInputs {
            lever_travel_mm: Some(self.lever_travel_mm),
            aux_press: Some(match self.aux_switch {
                1 => AuxPress::Left,
                -1 => AuxPress::Right,
                _ => AuxPress::None,
            }),
            engine_on: Some(self.engine_on),
            supply_on: Some(self.supply_on),
            aux_supply_on: Some(self.aux_supply_on),
            speed_kmh: Some(self.speed_kmh),
        }
    }
}

/// A saved state ([`Instance::get_state`]): enough to rebuild the run bit for bit.
#[derive(Debug, Clone)]
pub struct Snapshot {
    state: State,
    vehicle: Vehicle,
    engine_speed_rpm: f64,
    start_time_s: f64,
    inputs: Inputs,
    log: Vec<(u64, Inputs)>,
    ticks: u64,
}

/// One instance.
pub struct Instance {
    config: Config,
    vars: Vec<Var>,
    state: State,
    /// The vehicle with the parameters set so far.
    vehicle: Vehicle,
    engine_speed_rpm: f64,
    start_time_s: f64,
    stop_time_s: Option<f64>,
    inputs: Inputs,
    /// The inputs of each tick at which they changed (for replay).
    log: Vec<(u64, Inputs)>,
    /// The system, built at `fmi2EnterInitializationMode` and again whenever a
    /// parameter changes before stepping starts.
    system: Option<System>,
    /// With `--control none`: the drives the host controller hands the machine.
    host: Option<Arc<Mutex<ControllerOutputs>>>,
}

impl Instance {
    /// A new instance; `guid` must be this build's ([`model::guid`]).
    pub fn new(config: Config, guid: &str) -> Result<Instance, FmiError> {
        let want = model::guid_for(config.host_drives());
        if guid != want {
            return Err(err(format!(
                "GUID {guid} does not match this binary's {want} (the model description and the library are from different builds)"
            )));
        }
        let vehicle = config.vehicle.clone();
        let vars = model::variables_for(config.host_drives());
        Ok(Instance {
            config,
            vars,
            state: State::Instantiated,
            vehicle,
            engine_speed_rpm: model::default_engine_speed_rpm(),
            start_time_s: 0.0,
            stop_time_s: None,
            inputs: Inputs::default(),
            log: Vec::new(),
            system: None,
            host: None,
        })
    }

    /// The present state.
    pub fn state(&self) -> State {
        self.state
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.start_time_s + self.system.as_ref().map_or(0.0, |s| s.time_s())
    }

    fn expect(&self, call: &str, allowed: &[State]) -> Result<(), FmiError> {
        if allowed.contains(&self.state) {
            Ok(())
        } else {
            Err(err(format!("{call} is not allowed in state {:?}", self.state)))
        }
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(&mut self, start_time_s: f64, stop_time_s: Option<f64>) -> Result<(), FmiError> {
        self.expect("fmi2SetupExperiment", &[State::Instantiated])?;
        if !start_time_s.is_finite() {
            return Err(err(format!("start time {start_time_s} is not finite")));
        }
        self.start_time_s = start_time_s;
        self.stop_time_s = stop_time_s;
        Ok(())
    }

    fn rebuild(&mut self) -> Result<(), FmiError> {
        let (sys, host) = self
            .config
            .build(&self.vehicle, self.engine_speed_rpm)
            .map_err(|e| err(format!("cannot build the system with these parameters: {e}")))?;
        self.system = Some(sys);
        self.host = host;
        self.log.clear();
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), FmiError> {
        self.expect("fmi2EnterInitializationMode", &[State::Instantiated])?;
        self.rebuild()?;
        self.state = State::Initialization;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> Result<(), FmiError> {
        self.expect("fmi2ExitInitializationMode", &[State::Initialization])?;
        if self.system.is_none() {
            self.rebuild()?;
        }
        self.state = State::StepComplete;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmiError> {
        self.expect("fmi2Terminate", &[State::StepComplete, State::StepFailed])?;
        self.state = State::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to just instantiated, parameters and inputs at their starts.
    pub fn reset(&mut self) {
        self.state = State::Instantiated;
        self.vehicle = self.config.vehicle.clone();
        self.engine_speed_rpm = model::default_engine_speed_rpm();
        self.start_time_s = 0.0;
        self.stop_time_s = None;
        self.inputs = Inputs::default();
        self.log.clear();
        self.system = None;
    }

    fn var(&self, vr: u32) -> Result<&Var, FmiError> {
        self.vars
            .get(vr as usize)
            .ok_or_else(|| err(format!("no variable has value reference {vr}")))
    }

    fn typed(&self, vr: u32, ty: Type, call: &str) -> Result<&Var, FmiError> {
        let v = self.var(vr)?;
        if v.ty != ty {
            return Err(err(format!(
                "{call}: `{}` (vr {vr}) is a {:?}, not a {ty:?}",
                v.name, v.ty
            )));
        }
        Ok(v)
    }

    fn readable(&self, call: &str) -> Result<(), FmiError> {
        self.expect(
            call,
            &[
                State::Initialization,
                State::StepComplete,
                State::StepFailed,
                State::Terminated,
            ],
        )
    }

    fn value(&self, v: &Var) -> f64 {
        let row = self.system.as_ref().map(|s| s.row()).unwrap_or_default();
        match v.role {
            Role::Input(i) => match i {
                Input::LeverTravelMm => self.inputs.lever_travel_mm,
                Input::SpeedKmh => self.inputs.speed_kmh,
                Input::AuxSwitch => f64::from(self.inputs.aux_switch),
                Input::EngineOn => f64::from(u8::from(self.inputs.engine_on)),
                Input::SupplyOn => f64::from(u8::from(self.inputs.supply_on)),
                Input::AuxSupplyOn => f64::from(u8::from(self.inputs.aux_supply_on)),
                Input::Drive(i) => self.inputs.drives[i],
            },
            Role::Trace(i) => row.values()[i],
            Role::DiagCount => row.diag.codes().len() as f64,
            Role::Vehicle(k) => self.vehicle.number(k),
            Role::EngineSpeed => self.engine_speed_rpm,
        }
    }

    /// `fmi2GetReal`.
    pub fn get_real(&self, vr: u32) -> Result<f64, FmiError> {
        self.readable("fmi2GetReal")?;
        let v = self.typed(vr, Type::Real, "fmi2GetReal")?;
        Ok(self.value(v))
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&self, vr: u32) -> Result<i32, FmiError> {
        self.readable("fmi2GetInteger")?;
        let v = self.typed(vr, Type::Integer, "fmi2GetInteger")?;
        Ok(self.value(v) as i32)
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&self, vr: u32) -> Result<bool, FmiError> {
        self.readable("fmi2GetBoolean")?;
        let v = self.typed(vr, Type::Boolean, "fmi2GetBoolean")?;
        Ok(self.value(v) > 0.5)
    }

    /// Checks common to every set: the variable may be set in this state.
    fn settable(&self, vr: u32, ty: Type, call: &str) -> Result<Var, FmiError> {
        let v = self.typed(vr, ty, call)?.clone();
        match v.role {
            Role::Trace(_) | Role::DiagCount => Err(err(format!(
                "{call}: `{}` is an output and cannot be set",
                v.name
            ))),
            Role::Input(_) => {
                self.expect(
                    call,
                    &[State::Instantiated, State::Initialization, State::StepComplete],
                )?;
                Ok(v)
            }
            Role::Vehicle(_) | Role::EngineSpeed => {
                if matches!(self.state, State::Instantiated | State::Initialization) {
                    Ok(v)
                } else {
                    Err(err(format!(
                        "{call}: `{}` is a fixed parameter: set it before fmi2ExitInitializationMode (state is {:?})",
                        v.name, self.state
                    )))
                }
            }
        }
    }

    /// `fmi2SetReal`: an input, or a parameter before stepping starts (checked against
    /// its range; the plant's cross-field checks run when the system is rebuilt).
    pub fn set_real(&mut self, vr: u32, x: f64) -> Result<(), FmiError> {
        let v = self.settable(vr, Type::Real, "fmi2SetReal")?;
        match v.role {
            Role::Input(Input::LeverTravelMm) | Role::Input(Input::SpeedKmh) => {
                if !x.is_finite() {
                    return Err(err(format!("fmi2SetReal: `{}` = {x} is not finite", v.name)));
                }
                if v.role == Role::Input(Input::LeverTravelMm) {
                    self.inputs.lever_travel_mm = x;
                } else {
                    self.inputs.speed_kmh = x;
                }
            }
            Role::Input(Input::Drive(i)) => {
                if !(0.0..=1.0).contains(&x) {
                    return Err(err(format!(
                        "fmi2SetReal: `{}` = {x}: expected a fraction of the supply 0..1",
                        v.name
                    )));
                }
                self.inputs.drives[i] = x;
            }
            Role::Vehicle(k) => {
                let range = v.range.expect("parameters have a range");
                if !range.contains(x) {
                    return Err(err(format!(
                        "fmi2SetReal: `{k}` = {x} is out of range: expected {}",
                        range.describe(v.unit)
                    )));
                }
                let mut changed = self.vehicle.clone();
                changed
                    .set_number(k, x, "fmi2SetReal")
                    .map_err(|e| err(format!("fmi2SetReal: {e}")))?;
                self.vehicle = changed;
                self.parameters_changed()?;
            }
            Role::EngineSpeed => {
                let range = v.range.expect("parameters have a range");
                if !range.contains(x) {
                    return Err(err(format!(
                        "fmi2SetReal: `engine_speed_rpm` = {x} is out of range: expected {}",
                        range.describe(v.unit)
                    )));
                }
                self.engine_speed_rpm = x;
                self.parameters_changed()?;
            }
            _ => unreachable!("settable Real variables are the Real inputs and parameters"),
        }
        Ok(())
    }

    fn parameters_changed(&mut self) -> Result<(), FmiError> {
        if self.state == State::Initialization {
            self.rebuild()
        } else {
            self.system = None;
            Ok(())
        }
    }

    /// `fmi2SetInteger`: `aux_switch`.
    pub fn set_integer(&mut self, vr: u32, x: i32) -> Result<(), FmiError> {
        let v = self.settable(vr, Type::Integer, "fmi2SetInteger")?;
        if !(-1..=1).contains(&x) {
            return Err(err(format!(
                "fmi2SetInteger: `{}` = {x}: expected +1 (left), -1 (right) or 0 (none)",
                v.name
            )));
        }
        self.inputs.aux_switch = x;
        Ok(())
    }

    /// `fmi2SetBoolean`: the engine and supplies.
    pub fn set_boolean(&mut self, vr: u32, x: bool) -> Result<(), FmiError> {
        let v = self.settable(vr, Type::Boolean, "fmi2SetBoolean")?;
        match v.role {
            Role::Input(Input::EngineOn) => self.inputs.engine_on = x,
            Role::Input(Input::SupplyOn) => self.inputs.supply_on = x,
            Role::Input(Input::AuxSupplyOn) => self.inputs.aux_supply_on = x,
            _ => unreachable!("settable Boolean variables are the Boolean inputs"),
        }
        Ok(())
    }

    /// One logic tick with the present inputs.
    fn tick(
        sys: &mut System,
        host: Option<&Arc<Mutex<ControllerOutputs>>>,
        log: &mut Vec<(u64, Inputs)>,
        inputs: Inputs,
    ) {
        if log.last().is_none_or(|(_, last)| *last != inputs) {
            log.push(((sys.time_s() / LOGIC_STEP_S).round() as u64, inputs));
        }
        if let Some(h) = host {
            *h.lock().unwrap_or_else(|p| p.into_inner()) = outputs_of(&inputs.drives);
        }
        sys.set_external(inputs.external());
        sys.step();
    }

    /// The number of 1 ms ticks in a communication step of `h_s`, or an error.
    pub fn ticks_of(h_s: f64) -> Result<u64, FmiError> {
        let n = (h_s / LOGIC_STEP_S).round();
        if !h_s.is_finite()
            || h_s <= 0.0
            || n < 1.0
            || (h_s - n * LOGIC_STEP_S).abs() > 1e-9 * h_s.max(LOGIC_STEP_S)
        {
            return Err(err(format!(
                "fmi2DoStep: communication step {h_s} s is not a positive whole number of the {LOGIC_STEP_S} s logic step"
            )));
        }
        Ok(n as u64)
    }

    /// `fmi2DoStep`: `h_s / 1 ms` logic ticks with the inputs held.
    pub fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), FmiError> {
        self.expect("fmi2DoStep", &[State::StepComplete])?;
        let now = self.time_s();
        if (t_s - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(err(format!(
                "fmi2DoStep: currentCommunicationPoint {t_s} s is not the FMU's time {now} s"
            )));
        }
        let n = Self::ticks_of(h_s)?;
        let inputs = self.inputs;
        let sys = self.system.as_mut().expect("a stepping instance has its system");
        for _ in 0..n {
            Self::tick(sys, self.host.as_ref(), &mut self.log, inputs);
            if let Err(d) = sys.check_sane() {
                self.state = State::StepFailed;
                return Err(err(format!("fmi2DoStep: {d}")));
            }
        }
        Ok(())
    }

    /// `fmi2GetFMUstate`.
    pub fn get_state(&self) -> Result<Snapshot, FmiError> {
        self.expect(
            "fmi2GetFMUstate",
            &[
                State::Instantiated,
                State::Initialization,
                State::StepComplete,
                State::StepFailed,
                State::Terminated,
            ],
        )?;
        Ok(Snapshot {
            state: self.state,
            vehicle: self.vehicle.clone(),
            engine_speed_rpm: self.engine_speed_rpm,
            start_time_s: self.start_time_s,
            inputs: self.inputs,
            log: self.log.clone(),
            ticks: self
                .system
                .as_ref()
                .map_or(0, |s| (s.time_s() / LOGIC_STEP_S).round() as u64),
        })
    }

    /// `fmi2SetFMUstate`: rebuild and replay (the module's doc).
    pub fn set_state(&mut self, s: &Snapshot) -> Result<(), FmiError> {
        self.vehicle = s.vehicle.clone();
        self.engine_speed_rpm = s.engine_speed_rpm;
        self.start_time_s = s.start_time_s;
        self.state = s.state;
        if s.state == State::Instantiated {
            self.system = None;
            self.inputs = s.inputs;
            self.log = s.log.clone();
            return Ok(());
        }
        self.rebuild()?;
        let sys = self.system.as_mut().expect("just built");
        let mut next = 0;
        let mut inputs = Inputs::default();
        for tick in 0..s.ticks {
            while next < s.log.len() && s.log[next].0 <= tick {
                inputs = s.log[next].1;
                next += 1;
            }
            Self::tick(sys, self.host.as_ref(), &mut self.log, inputs);
        }
        self.inputs = s.inputs;
        debug_assert_eq!(self.log.len(), s.log.len());
        Ok(())
    }

    /// The present row of outputs, for tests and tools (`None` before initialisation).
    pub fn row(&self) -> Option<sbs_sim::trace::TraceRow> {
        self.system.as_ref().map(|s| s.row())
    }
}
