//! The FMU through its C functions, in process: the same run as `sbs simulate`, a
//! parameter change equal to the same vehicle-file change, get/set state, many
//! instances, and every bad call a status with a log message.
use sbs_fmu::archive;
use sbs_fmu::ffi::*;
use sbs_fmu::model::{self, Role};
use sbs_sim::system::Steps;
use sbs_sim::trace::{TraceRow, COLUMNS};
use sbs_sim::Scenario;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

/// Messages the logger received.
static LOG: Mutex<Vec<(i32, String)>> = Mutex::new(Vec::new());

/// The logger with the fixed arguments this FMU passes ("%s" and the message); the
/// call site's variadic pointer arguments are passed as these on x86-64 and aarch64
/// Linux alike.
unsafe extern "C" fn logger(
    _env: *mut c_void,
    _name: *const c_char,
    status: i32,
    _category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    assert_eq!(CStr::from_ptr(format).to_str().unwrap(), "%s");
    let m = CStr::from_ptr(message).to_string_lossy().into_owned();
    LOG.lock().unwrap().push((status, m));
}

fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    *mut c_void,
                    *const c_char,
                    i32,
                    *const c_char,
                    *const c_char,
                    *const c_char,
                ),
                fmi2CallbackLogger,
            >(logger)
        }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

fn logged(what: &str) -> bool {
    LOG.lock()
        .unwrap()
        .iter()
        .any(|(s, m)| *s == FMI2_ERROR && m.contains(what))
}

/// An unpacked FMU's resources for the paper's tractor (or `vehicle`) on Fig 5 DC.
fn resources(vehicle: &sbs_config::Vehicle) -> tempfile::TempDir {
    resources_for(vehicle, "fig5-dc")
}

/// The same with the controller `control` (`fig5-dc`, `ecu`, `none`).
fn resources_for(vehicle: &sbs_config::Vehicle, control: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let main = archive::circuit_source("fig5-dc").unwrap();
    let aux = archive::circuit_source("fig8-auxiliary").unwrap();
    for (name, bytes) in archive::resources(vehicle, control, &main, &aux) {
        std::fs::write(dir.path().join(name), bytes).unwrap();
    }
    dir
}

struct Fmu {
    c: fmi2Component,
    _dir: tempfile::TempDir,
    cb: Box<fmi2CallbackFunctions>,
}

fn vr(name: &str) -> u32 {
    model::variables().iter().find(|v| v.name == name).unwrap().vr
}

/// Value reference in the `--control none` FMU.
fn host_vr(name: &str) -> u32 {
    model::variables_for(true)
        .iter()
        .find(|v| v.name == name)
        .unwrap()
        .vr
}

impl Fmu {
    fn new() -> Fmu {
        Self::with_vehicle(&sbs_config::Vehicle::builtin_default())
    }

    fn with_vehicle(v: &sbs_config::Vehicle) -> Fmu {
        Self::with(v, "fig5-dc")
    }

    fn with(v: &sbs_config::Vehicle, control: &str) -> Fmu {
        let dir = resources_for(v, control);
        let cb = Box::new(callbacks());
        let uri = CString::new(format!("file://{}", dir.path().display())).unwrap();
        let guid = CString::new(model::guid_for(control == model::HOST_CONTROL)).unwrap();
        let c = unsafe { fmi2Instantiate(c"t".as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), &*cb, 0, 0) };
        assert!(!c.is_null());
        Fmu { c, _dir: dir, cb }
    }

    fn init(&self) {
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
            assert_eq!(fmi2EnterInitializationMode(self.c), FMI2_OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), FMI2_OK);
        }
    }

    fn set_real(&self, name: &str, x: f64) -> i32 {
        unsafe { fmi2SetReal(self.c, &vr(name), 1, &x) }
    }

    fn real(&self, name: &str) -> f64 {
        let mut x = f64::NAN;
        assert_eq!(unsafe { fmi2GetReal(self.c, &vr(name), 1, &mut x) }, FMI2_OK);
        x
    }

    /// Every output, in model order, as numbers.
    fn outputs(&self) -> Vec<f64> {
        model::variables()
            .iter()
            .filter(|v| v.causality() == "output")
            .map(|v| unsafe {
                match v.ty {
                    model::Type::Real => self.real(&v.name),
                    model::Type::Boolean => {
                        let mut b = 0;
                        assert_eq!(fmi2GetBoolean(self.c, &v.vr, 1, &mut b), FMI2_OK);
                        f64::from(b)
                    }
                    model::Type::Integer => {
                        let mut i = 0;
                        assert_eq!(fmi2GetInteger(self.c, &v.vr, 1, &mut i), FMI2_OK);
                        f64::from(i)
                    }
                }
            })
            .collect()
    }

    fn step(&self, t: f64, h: f64) -> i32 {
        unsafe { fmi2DoStep(self.c, t, h, 1) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        let _ = &self.cb;
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// The outputs of a trace row, in model order (the column the FMU reads for each).
fn expected(row: &TraceRow) -> Vec<f64> {
    let v = row.values();
    model::variables()
        .iter()
        .filter(|x| x.causality() == "output")
        .map(|x| match x.role {
            Role::Trace(i) => v[i],
            Role::DiagCount => row.diag.codes().len() as f64,
            _ => unreachable!(),
        })
        .collect()
}

fn reference(vehicle: Option<&str>) -> Vec<TraceRow> {
    let s = Scenario::load("turn-and-return").unwrap();
    let p = sbs_sim::runner::prepare(&s, vehicle, None).unwrap();
    p.run(Steps::default(), |_| {}).unwrap().rows.into_vec()
}

/// Drive the FMU with the reference's lever (the travel a row reports is the one its
/// tick used: row k+1's is the input at t_k) in `per`-tick communication steps.
fn drive(fmu: &Fmu, rows: &[TraceRow], per: usize) -> Vec<Vec<f64>> {
    let mut out = vec![fmu.outputs()];
    let n = rows.len() - 1;
    let mut k = 0;
    while k < n {
        let m = per.min(n - k);
        assert_eq!(
            fmu.set_real("lever_travel_mm", rows[k + 1].lever_travel_mm),
            FMI2_OK
        );
        // a held lever over the step: only where the reference holds it too
        if (1..m).all(|j| rows[k + 1 + j].lever_travel_mm == rows[k + 1].lever_travel_mm) {
            assert_eq!(fmu.step(k as f64 * 1e-3, m as f64 * 1e-3), FMI2_OK);
            k += m;
        } else {
            assert_eq!(fmu.step(k as f64 * 1e-3, 1e-3), FMI2_OK);
            k += 1;
        }
        out.push(fmu.outputs());
    }
    out
}

/// Compare all outputs but the driver's power: the scenario's lever ramp has an
/// exact rate, a host's lever a backward difference (docs/fmu.md).
fn assert_same(got: &[f64], want: &[f64], t: f64) {
    let names: Vec<String> = model::variables()
        .iter()
        .filter(|v| v.causality() == "output")
        .map(|v| v.name.clone())
        .collect();
    for ((g, w), name) in got.iter().zip(want).zip(&names) {
        if name == "driver_power_w" {
            continue;
        }
        assert!(
            g == w || (g.is_nan() && w.is_nan()),
            "{name} at t = {t} s: FMU {g}, sbs simulate {w}"
        );
    }
}

#[test]
fn the_fmu_driven_by_the_scenarios_lever_gives_the_same_run_as_sbs_simulate() {
    let rows = reference(None);
    let fmu = Fmu::new();
    fmu.init();
    let got = drive(&fmu, &rows, 1);
    assert_eq!(got.len(), rows.len());
    for (g, r) in got.iter().zip(&rows) {
        assert_same(g, &expected(r), r.t_s);
    }
    assert!(rows.iter().any(|r| r.wheel_angle_deg > 30.0), "the run steered");
    // every output column appears in the comparison
    assert_eq!(got[0].len(), COLUMNS.len() - 3);
}

#[test]
fn long_communication_steps_give_the_same_run_as_1_ms_steps() {
    let rows = reference(None);
    let a = Fmu::new();
    a.init();
    let b = Fmu::new();
    b.init();
    // 50 ms steps where the lever holds: the outputs at the common points agree
    let fine = drive(&a, &rows, 1);
    let coarse_fmu_end = {
        drive(&b, &rows, 50);
        b.outputs()
    };
    assert_same(&coarse_fmu_end, fine.last().unwrap(), 6.0);
    assert_eq!(b.real("wheel_angle_deg"), rows.last().unwrap().wheel_angle_deg);
}

#[test]
fn a_relief_setting_through_the_fmu_changes_the_run_as_the_same_vehicle_file_change() {
    let key = "hydraulics.relief_pressure_bar";
    let mut v = sbs_config::Vehicle::builtin_default();
    let lowered = 0.6 * v.number(key);
    v.set_number(key, lowered, "test").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("low-relief.toml");
    std::fs::write(&file, v.to_toml()).unwrap();
    let rows = reference(Some(file.to_str().unwrap()));
    let base = reference(None);

    let fmu = Fmu::new();
    unsafe {
        assert_eq!(fmi2SetupExperiment(fmu.c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
    }
    assert_eq!(fmu.set_real(key, lowered), FMI2_OK);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(fmu.c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.c), FMI2_OK);
    }
    let got = drive(&fmu, &rows, 1);
    for (g, r) in got.iter().zip(&rows) {
        assert_same(g, &expected(r), r.t_s);
    }
    let peak = |rs: &[TraceRow]| rs.iter().map(|r| r.pump_pressure_bar).fold(0.0, f64::max);
    assert!(peak(&rows) < peak(&base) - 10.0, "the lower relief setting shows");
    assert!(
        peak(&rows) <= lowered * 1.2,
        "pump pressure held near the new setting"
    );
}

#[test]
fn a_state_saved_at_2_s_and_restored_repeats_the_next_2_s_bit_for_bit() {
    let fmu = Fmu::new();
    fmu.init();
    let mut t = 0.0;
    let mut run = |fmu: &Fmu, from_ms: u64, ms: u64| -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        for k in from_ms..from_ms + ms {
            // lever full left from 0.5 s to 3 s, then released
            let lever = if (500..3000).contains(&k) { 10.0 } else { 0.0 };
            assert_eq!(fmu.set_real("lever_travel_mm", lever), FMI2_OK);
            assert_eq!(fmu.step(k as f64 * 1e-3, 1e-3), FMI2_OK);
            out.push(fmu.outputs());
        }
        t = (from_ms + ms) as f64 * 1e-3;
        out
    };
    run(&fmu, 0, 2000);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(fmu.c, &mut state) }, FMI2_OK);
    let first = run(&fmu, 2000, 2000);
    assert_eq!(unsafe { fmi2SetFMUstate(fmu.c, state) }, FMI2_OK);
    let mut now = f64::NAN;
    assert_eq!(unsafe { fmi2GetRealStatus(fmu.c, 2, &mut now) }, FMI2_OK);
    assert_eq!(now, 2.0);
    let again = run(&fmu, 2000, 2000);
    assert_eq!(first.len(), again.len());
    for (a, b) in first.iter().zip(&again) {
        for (x, y) in a.iter().zip(b) {
            assert!(x == y || (x.is_nan() && y.is_nan()));
        }
    }
    // the two halves differ (the lever was released at 3 s), so the check has teeth
    assert_ne!(first[0], first[1500]);
    assert_eq!(unsafe { fmi2FreeFMUstate(fmu.c, &mut state) }, FMI2_OK);
    assert!(state.is_null());
    assert_eq!(t, 4.0);
}

#[test]
fn two_instances_stepped_in_turn_run_as_each_alone() {
    let a = Fmu::new();
    let b = Fmu::new();
    a.init();
    b.init();
    a.set_real("lever_travel_mm", 10.0);
    b.set_real("lever_travel_mm", -10.0);
    for k in 0..1500 {
        assert_eq!(a.step(k as f64 * 1e-3, 1e-3), FMI2_OK);
        assert_eq!(b.step(k as f64 * 1e-3, 1e-3), FMI2_OK);
    }
    let alone = Fmu::new();
    alone.init();
    alone.set_real("lever_travel_mm", 10.0);
    assert_eq!(alone.step(0.0, 1.5), FMI2_OK);
    let bits = |v: Vec<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a.outputs()), bits(alone.outputs()));
    // mirror images: left and right turns by the same amount
    assert!(a.real("wheel_angle_deg") > 20.0);
    assert!((a.real("wheel_angle_deg") + b.real("wheel_angle_deg")).abs() < 1.0);
}

#[test]
fn a_wrong_guid_gives_no_instance_and_says_why() {
    let dir = resources(&sbs_config::Vehicle::builtin_default());
    let cb = callbacks();
    let uri = CString::new(format!("file://{}", dir.path().display())).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            c"t".as_ptr(),
            1,
            c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
            uri.as_ptr(),
            &cb,
            0,
            0,
        )
    };
    assert!(c.is_null());
    assert!(logged("does not match this binary"));
    // model exchange is refused too
    let guid = CString::new(model::guid()).unwrap();
    let c = unsafe { fmi2Instantiate(c"t".as_ptr(), 0, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0) };
    assert!(c.is_null());
    assert!(logged("co-simulation only"));
}

#[test]
fn bad_calls_return_an_error_status_and_log_why() {
    let fmu = Fmu::new();
    // stepping before initialisation
    assert_eq!(fmu.step(0.0, 1e-3), FMI2_ERROR);
    assert!(logged("fmi2DoStep is not allowed in state Instantiated"));
    // an out-of-range parameter
    assert_eq!(fmu.set_real("hydraulics.relief_pressure_bar", -5.0), FMI2_ERROR);
    assert!(logged("out of range"));
    fmu.init();
    // setting an output
    assert_eq!(fmu.set_real("wheel_angle_deg", 3.0), FMI2_ERROR);
    assert!(logged("is an output and cannot be set"));
    // a fixed parameter after initialisation
    assert_eq!(fmu.set_real("hydraulics.relief_pressure_bar", 100.0), FMI2_ERROR);
    assert!(logged("is a fixed parameter"));
    // a step that is not whole milliseconds, and one at the wrong time
    assert_eq!(fmu.step(0.0, 1.5e-3), FMI2_ERROR);
    assert!(logged("not a positive whole number"));
    assert_eq!(fmu.step(0.5, 1e-3), FMI2_ERROR);
    assert!(logged("is not the FMU's time"));
    // an unknown value reference, a wrong type
    let bad = 100_000u32;
    let mut x = 0.0;
    assert_eq!(unsafe { fmi2GetReal(fmu.c, &bad, 1, &mut x) }, FMI2_ERROR);
    let mut i = 0;
    assert_eq!(
        unsafe { fmi2GetInteger(fmu.c, &vr("wheel_angle_deg"), 1, &mut i) },
        FMI2_ERROR
    );
    // an aux switch value that is not left/right/none
    let aux = 2;
    assert_eq!(
        unsafe { fmi2SetInteger(fmu.c, &vr("aux_switch"), 1, &aux) },
        FMI2_ERROR
    );
    // none of that spoiled the instance
    assert_eq!(fmu.step(0.0, 1e-3), FMI2_OK);
    // reset: back to instantiated, the parameter settable again
    assert_eq!(unsafe { fmi2Reset(fmu.c) }, FMI2_OK);
    assert_eq!(fmu.set_real("hydraulics.relief_pressure_bar", 100.0), FMI2_OK);
    fmu.init();
    assert_eq!(fmu.real("hydraulics.relief_pressure_bar"), 100.0);
    // a null component
    assert_eq!(
        unsafe { fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 1) },
        FMI2_ERROR
    );
}

#[test]
fn the_engine_and_aux_inputs_reach_the_plant() {
    let fmu = Fmu::new();
    fmu.init();
    let f = 0;
    let left = 1;
    unsafe {
        assert_eq!(fmi2SetBoolean(fmu.c, &vr("engine_on"), 1, &f), FMI2_OK);
        assert_eq!(fmi2SetInteger(fmu.c, &vr("aux_switch"), 1, &left), FMI2_OK);
    }
    assert_eq!(fmu.step(0.0, 1.0), FMI2_OK);
    // engine off, aux left held: the auxiliary motor-pump steers left (paper Fig 8)
    let mut on = 0;
    unsafe { fmi2GetBoolean(fmu.c, &vr("aux_motor_on"), 1, &mut on) };
    assert_eq!(on, 1);
    assert!(fmu.real("pump_pressure_bar") < 1.0);
    assert!(fmu.real("wheel_angle_deg") > 1.0);
}

#[test]
fn docs_fmu_md_lists_every_input_and_output_of_both_kinds_and_nothing_else() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/fmu.md")).unwrap();
    let listed: Vec<&str> = doc
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split_once("` | "))
        .filter(|(_, rest)| {
            ["Real |", "Integer |", "Boolean |"]
                .iter()
                .any(|t| rest.starts_with(t))
        })
        .map(|(name, _)| name)
        .collect();
    // the inputs, then the drive inputs of `--control none`, then the outputs
    let vars = model::variables();
    let mut want: Vec<String> = vars
        .iter()
        .filter(|v| v.causality() == "input")
        .map(|v| v.name.clone())
        .collect();
    want.extend(model::DRIVE_INPUTS.iter().map(|d| d.0.to_string()));
    want.extend(
        vars.iter()
            .filter(|v| v.causality() == "output")
            .map(|v| v.name.clone()),
    );
    assert!(model::variables_for(true)
        .iter()
        .filter(|v| v.causality() == "input")
        .all(|v| want.contains(&v.name)));
    assert_eq!(listed, want);
}

#[test]
fn with_control_none_the_hosts_coil_drives_steer_the_plant_as_the_relays_would() {
    let v = sbs_config::Vehicle::builtin_default();
    let host = Fmu::with(&v, "none");
    host.init();
    let get = |f: &Fmu, vr: u32| {
        let mut x = f64::NAN;
        assert_eq!(unsafe { fmi2GetReal(f.c, &vr, 1, &mut x) }, FMI2_OK);
        x
    };
    let set = |f: &Fmu, vr: u32, x: f64| unsafe { fmi2SetReal(f.c, &vr, 1, &x) };
    // the lever is not an input: the host is the controller
    assert!(model::variables_for(true)
        .iter()
        .all(|v| v.name != "lever_travel_mm"));
    assert_eq!(set(&host, host_vr("sa_drive"), 1.0), FMI2_OK);
    assert_eq!(host.step(0.0, 0.3), FMI2_OK);
    // the relay circuits with the lever full left put (nearly) the supply on S-A too:
    // the winding's current is the same to the contacts' and wires' drops
    let relays = Fmu::new();
    relays.init();
    relays.set_real("lever_travel_mm", 10.0);
    assert_eq!(relays.step(0.0, 0.3), FMI2_OK);
    let (i_host, i_relay) = (get(&host, host_vr("sa_a")), relays.real("sa_a"));
    assert!(i_relay > 0.5, "S-A on under the relays: {i_relay} A");
    assert!(
        (i_host - i_relay).abs() < 0.05 * i_relay,
        "S-A {i_host} A driven by the host, {i_relay} A by the relays"
    );
    let left = get(&host, host_vr("wheel_angle_deg"));
    assert!(left > 5.0, "steered left: {left} deg");
    // S-B instead: back to the right
    assert_eq!(set(&host, host_vr("sa_drive"), 0.0), FMI2_OK);
    assert_eq!(set(&host, host_vr("sb_drive"), 1.0), FMI2_OK);
    assert_eq!(host.step(0.3, 0.6), FMI2_OK);
    assert!(get(&host, host_vr("wheel_angle_deg")) < left - 5.0);
    // a drive is a fraction of the supply
    assert_eq!(set(&host, host_vr("sb_drive"), 1.5), FMI2_ERROR);
    assert!(logged("expected a fraction of the supply 0..1"));
    // get/set state replays the drives too
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(host.c, &mut s) }, FMI2_OK);
    assert_eq!(host.step(0.9, 0.1), FMI2_OK);
    let a = get(&host, host_vr("cylinder_position_mm"));
    assert_eq!(unsafe { fmi2SetFMUstate(host.c, s) }, FMI2_OK);
    assert_eq!(host.step(0.9, 0.1), FMI2_OK);
    assert_eq!(get(&host, host_vr("cylinder_position_mm")).to_bits(), a.to_bits());
    assert_eq!(unsafe { fmi2FreeFMUstate(host.c, &mut s) }, FMI2_OK);
    // the two FMUs' GUIDs differ: one's library state cannot load the other's description
    assert_ne!(model::guid_for(true), model::guid());
}
