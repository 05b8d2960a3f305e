//! The machine's signal sensors in the co-simulation (issue 9 items 2–4): the
//! wheel-angle sensor (WAS) of `mf135-was` in the trace's `was_deg`, empty on the
//! paper's `mf135`, and the relay circuits running bit for bit the same on both (they
//! read neither the WAS nor the pressure transducer).

use sbs_control::{Controller, ControllerInputs, ControllerOutputs, PressureSignal};
use sbs_sim::relay::{Hardware, RelayController};
use sbs_sim::runner::prepare;
use sbs_sim::system::{Steps, System};
use sbs_sim::trace::{to_csv, TraceRow, COLUMNS};
use sbs_sim::Scenario;
use std::cell::RefCell;
use std::rc::Rc;

fn run(scenario: &str, vehicle: &str) -> Vec<TraceRow> {
    let s = Scenario::load(scenario).unwrap();
    let p = prepare(&s, Some(vehicle), None).unwrap();
    p.run(Steps::default(), |_| {}).unwrap().rows.into_vec()
}

#[test]
fn mf135_was_gives_a_was_column_that_tracks_the_wheels() {
    let rows = run("turn-and-return", "mf135-was");
    // mf135-was: ±70° over 4 V, 12 bits over 5 V, σ = 0.1°, 100 Hz
    let lsb_deg = 140.0 * (5.0 / 4096.0) / 4.0;
    let sigma_deg = 0.1;
    // A row at t holds the sample taken at the start of its tick (t − 1 ms) or the
    // last 10 ms instant before; that sample saw the wheels of the row at that instant.
    let at = |t: f64| &rows[(t * 1000.0).round() as usize];
    let mut residuals = Vec::new();
    for r in &rows[1..] {
        let sample_t = ((r.t_s - 1e-3) * 100.0 + 1e-9).floor() / 100.0;
        let seen = at(sample_t).wheel_angle_deg;
        let was = r.was_deg.expect("mf135-was fits a WAS");
        // 5 σ of noise plus half a step: a healthy reading is never further off
        assert!(
            (was - seen).abs() <= 5.0 * sigma_deg + 0.5 * lsb_deg,
            "t = {}: was {was}, wheels {seen} at {sample_t}",
            r.t_s
        );
        if (r.t_s - sample_t - 1e-3).abs() < 1e-9 {
            residuals.push(was - seen);
        }
    }
    // one residual per sample, 100 a second: their mean near 0 and σ near the
    // sensor's (quantisation adds lsb²/12, 0.5 % of σ²)
    let n = residuals.len() as f64;
    assert!(n > 300.0, "{n}");
    let mean = residuals.iter().sum::<f64>() / n;
    let sd = (residuals.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(mean.abs() < 4.0 * sigma_deg / n.sqrt(), "{mean}");
    assert!((sd / sigma_deg - 1.0).abs() < 0.2, "{sd}");
    // coarse: against the row's own angle, the hold (≤ 11 ms at the wheels' rate)
    // adds at most rate × 11 ms
    let rate = rows
        .windows(2)
        .map(|w| ((w[1].wheel_angle_deg - w[0].wheel_angle_deg) / 1e-3).abs())
        .fold(0.0, f64::max);
    for r in &rows[1..] {
        let off = (r.was_deg.unwrap() - r.wheel_angle_deg).abs();
        assert!(
            off <= 5.0 * sigma_deg + 0.5 * lsb_deg + rate * 0.011,
            "{off} at {}",
            r.t_s
        );
    }
    // the turn reaches the 60° region: the sensor's range (70°) is not left
    let max_was = rows.iter().filter_map(|r| r.was_deg).fold(0.0, f64::max);
    assert!(max_was > 55.0 && max_was < 70.0, "{max_was}");
    // the CSV carries it as a number
    let csv = to_csv(&rows[..3]);
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "was_deg").unwrap();
    let field = csv
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .nth(col)
        .unwrap()
        .to_string();
    assert_eq!(field.parse::<f64>().unwrap(), rows[1].was_deg.unwrap());
}

#[test]
fn mf135_has_no_was_and_its_column_is_empty() {
    let rows = run("turn-and-return", "mf135");
    assert!(rows.iter().all(|r| r.was_deg.is_none()));
    let csv = to_csv(&rows[..3]);
    let col = COLUMNS.iter().position(|h| *h == "was_deg").unwrap();
    for line in csv.lines().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), COLUMNS.len());
        assert_eq!(fields[col], "", "{line}");
    }
}

#[test]
fn sensors_the_relay_circuits_do_not_read_change_nothing() {
    // every built-in scenario on mf135 and on mf135-was: the same trace bit for bit,
    // but for the WAS column
    for name in sbs_sim::scenario::builtin_names() {
        let a = run(name, "mf135");
        let b = run(name, "mf135-was");
        assert_eq!(a.len(), b.len(), "{name}");
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(*x, TraceRow { was_deg: None, ..*y }, "{name} at {}", x.t_s);
        }
    }
}

/// A controller that never drives anything and records what it is given.
struct Recorder(Rc<RefCell<Vec<ControllerInputs>>>);

impl Controller for Recorder {
    fn tick_s(&self) -> f64 {
        1e-3
    }
    fn step(&mut self, _now_s: f64, inputs: &ControllerInputs) -> ControllerOutputs {
        self.0.borrow_mut().push(*inputs);
        ControllerOutputs::default()
    }
}

#[test]
fn a_controller_reads_the_was_and_the_main_line_pressure() {
    let s = Scenario::load("turn-and-return").unwrap();
    let seen = |vehicle: &str| {
        let p = prepare(&s, Some(vehicle), None).unwrap();
        let hw = Hardware::of_circuits(&p.main, &p.aux, &p.plant).unwrap();
        let log = Rc::new(RefCell::new(Vec::new()));
        let mut sys = System::with_controller(
            &p.scenario,
            hw,
            Box::new(Recorder(log.clone())),
            p.plant.clone(),
            1000.0,
            Steps::default(),
        )
        .unwrap();
        let mut pump_bar = Vec::new();
        for _ in 0..300 {
            pump_bar.push(sys.row().pump_pressure_bar);
            sys.step();
        }
        let inputs = log.borrow().clone();
        (inputs, pump_bar)
    };
    let (inputs, _) = seen("mf135");
    assert!(inputs
        .iter()
        .all(|i| i.wheel_angle_rad.is_none() && i.main_pressure.is_none()));
    let (inputs, pump_bar) = seen("mf135-was");
    assert!(pump_bar.iter().any(|p| *p > 100.0), "the pump is running");
    // 250 bar over 4 V at 12 bits: a step of 0.0763 bar; the transducer reads the pump
    // line of the same instant within half a step (clamped at 0 below)
    let lsb_bar = 250.0 * (5.0 / 4096.0) / 4.0;
    for (i, p) in inputs.iter().zip(&pump_bar) {
        let Some(PressureSignal::Transducer { pressure_pa }) = i.main_pressure else {
            panic!("mf135-was fits a transducer: {:?}", i.main_pressure);
        };
        let truth = p.clamp(0.0, 250.0);
        assert!(
            (pressure_pa / 1e5 - truth).abs() <= 0.5 * lsb_bar + 1e-9,
            "{pressure_pa} vs {p}"
        );
        assert!(i.wheel_angle_rad.is_some());
    }
}

#[test]
fn the_relay_controller_ignores_the_signals() {
    // The relay circuits' step is a function of the contacts, supplies and time only:
    // the same inputs with and without a WAS reading and a pressure give the same
    // drives.
    let main = sbs_sim::runner::load_circuit("fig5-dc").unwrap();
    let aux = sbs_sim::runner::load_circuit("fig8-auxiliary").unwrap();
    let mut a = RelayController::new(&main, &aux, 1e-3).unwrap();
    let mut b = a.clone();
    let hw = Hardware::of_circuits(&main, &aux, &sbs_hydraulics::PlantParams::default()).unwrap();
    let (b1, b2) = hw.machine.switch_box.contacts(10.0);
    let base = ControllerInputs {
        b1,
        b2,
        photo_closed: hw.machine.photo_outputs(),
        supply_voltage_v: hw.supply_v,
        aux_supply_voltage_v: hw.aux_supply_v,
        engine_running: true,
        ..Default::default()
    };
    let with = ControllerInputs {
        wheel_angle_rad: Some(0.5),
        main_pressure: Some(PressureSignal::Switch { closed: true }),
        ..base
    };
    for k in 0..50 {
        let t = k as f64 * 1e-3;
        assert_eq!(a.step(t, &base), b.step(t, &with));
    }
}
