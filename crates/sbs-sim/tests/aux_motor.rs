//! One model of the auxiliary motor M (issue 9 item 2): the relay circuit's wiring
//! carries the current of the plant's motor (armature resistance and back-EMF), not a
//! resistor of its own, so the fuse and the supply see the inrush at standstill and the
//! running current the pump's load sets.
use sbs_hydraulics::params::PlantParams;
use sbs_sim::system::{Steps, System};
use sbs_sim::Scenario;

const AUX_LEFT: &str = r#"
name = "aux-left"
duration_s = 1.0
control = "fig5-dc"
vehicle = "mf135"
speed_kmh = 0.0
engine = false

[[aux]]
t_s = 0.1
press = "left"
"#;

#[test]
fn the_circuit_and_the_plant_carry_one_motor_current() {
    let s = Scenario::parse(AUX_LEFT, "aux-left.toml").unwrap();
    let p = PlantParams::default();
    let main = sbs_circuit::builtin::load("fig5-dc").unwrap().unwrap();
    let aux = sbs_circuit::builtin::load("fig8-auxiliary").unwrap().unwrap();
    let mut sys = System::new(&s, &main, &aux, p.clone(), 1000.0, Steps::default()).unwrap();
    let h = &p.hydraulics;
    let k = h.aux_motor_rated_voltage_v / h.aux_motor_no_load_speed_rad_per_s;
    let mut first_on = None;
    let mut peak_a: f64 = 0.0;
    let mut compared = 0;
    let mut agreeing = 0;
    for _ in 0..1000 {
        // the circuit's current at the speed the plant starts this step from, and the
        // plant's current at the end of the last step, at that same speed
        let w = sys.plant().outputs().aux_motor_speed_rad_per_s;
        let plant_a_at_w = sys.plant().outputs().aux_motor_current_a;
        sys.step();
        let relay = sys.relay().unwrap();
        let m = relay.aux().element("M").unwrap();
        let circuit_a = relay.aux().current_a(m).unwrap();
        let terminal_v = relay.aux().element_voltage_v(m).unwrap();
        if circuit_a.abs() < 1e-6 {
            continue;
        }
        peak_a = peak_a.max(circuit_a);
        // the circuit's motor is the armature: V = R·i + k·ω
        let emf = terminal_v - h.aux_motor_resistance_ohm * circuit_a;
        assert!(
            (emf - k * w).abs() < 1e-6 * (1.0 + k * w),
            "emf {emf} vs k·ω {}",
            k * w
        );
        if first_on.is_none() {
            first_on = Some(circuit_a);
            // standstill: the whole supply over the series resistances (supply 0.02 Ω,
            // fuse, diode slope 0.01 Ω and drop, armature 0.5 Ω), minus the coils' share
            assert!(w == 0.0);
            assert!(circuit_a > 35.0 && circuit_a < 24.0 / 0.5, "inrush {circuit_a}");
        } else if compared < 500 {
            // the plant's current at the end of the step, from the same voltage; the
            // speed moved over the step, so the two differ by k·Δω/R at most
            // the plant took its current from the network's Thévenin source at the
            // last tick: at the same speed the two agree to round-off, unless a
            // contact or a diode changed the network between the two solves
            if (plant_a_at_w - circuit_a).abs() <= 1e-9 * (1.0 + circuit_a.abs()) {
                agreeing += 1;
            }
            let plant = sys.plant().outputs();
            let dw = (plant.aux_motor_speed_rad_per_s - w).abs();
            let bound = k * dw / h.aux_motor_resistance_ohm + 1e-6;
            assert!(
                (plant.aux_motor_current_a - circuit_a).abs() <= bound,
                "circuit {circuit_a} A, plant {} A, bound {bound}",
                plant.aux_motor_current_a
            );
            compared += 1;
        }
    }
    assert!(compared > 400, "the motor ran: {compared} steps compared");
    assert!(
        agreeing + 2 >= compared,
        "{agreeing} of {compared} ticks agree with the network"
    );
    // running current, once up to speed, well below the inrush and the 30 A fuse
    let relay = sys.relay().unwrap();
    let running = relay.aux().current_a(relay.aux().element("M").unwrap()).unwrap();
    assert!(running < 0.5 * peak_a, "running {running} A, inrush {peak_a} A");
    assert!(
        !relay.aux().fuse_blown("e").unwrap(),
        "the 30 A fuse takes the inrush"
    );
}

/// The ECU stops the auxiliary motor through a relay: an open contact, not a short.
/// From the tick its drive goes off the armature carries no current (the plant once
/// took the drive's 0 V as a short and braked the rotor with −k·ω/R, −41 A), and the
/// rotor, still turning, slows on the pump's load and its drag to rest.
#[test]
fn a_motor_the_ecu_switches_off_carries_no_current_and_coasts_to_rest() {
    use sbs_control::Drive;
    let sc = Scenario::load("engine-stall-mid-turn").unwrap();
    let p = sbs_sim::runner::prepare(&sc, None, Some("ecu")).unwrap();
    let mut sys = p.system(Steps::default()).unwrap();
    let mut was_on = false;
    let mut off_at_rad_per_s = None;
    let mut last_w = f64::INFINITY;
    let mut rest_ticks = 0;
    for _ in 0..5000 {
        sys.step();
        let on = sys.controller_outputs().aux_motor != Drive::Off;
        let o = sys.plant().outputs();
        if was_on && !on && off_at_rad_per_s.is_none() {
            off_at_rad_per_s = Some(o.aux_motor_speed_rad_per_s);
        }
        was_on |= on;
        if on {
            last_w = f64::INFINITY;
        } else if off_at_rad_per_s.is_some() {
            assert_eq!(
                o.aux_motor_current_a,
                0.0,
                "an open circuit at {} s",
                sys.time_s()
            );
            assert!(o.aux_motor_speed_rad_per_s <= last_w, "no drive, yet faster");
            last_w = o.aux_motor_speed_rad_per_s;
            rest_ticks += usize::from(last_w == 0.0);
        }
    }
    let w_off = off_at_rad_per_s.expect("the ECU ran the motor and stopped it");
    assert!(w_off > 100.0, "it was turning when stopped: {w_off} rad/s");
    assert!(rest_ticks > 100, "and came to rest: {rest_ticks} ticks at 0");
}
