//! The paper's relay circuits as one [`Controller`], and the machine they are wired to.
//!
//! [`RelayController`] wraps the main circuit (Figs 5–7) and the auxiliary circuit
//! (Fig 8) of `sbs-circuit`. Each tick it sets the netlists' contacts from the
//! controller's inputs: the buttons' contacts from the switch box's tongue states, the
//! photo sensors' contacts from the sensors' outputs, the supplies from the supply
//! voltages; it solves the network and returns each coil's drive as the voltage
//! across the coil over the supply voltage ([`Drive::Duty`]). It reads nothing the
//! real wiring could not: no coil current, no pressure, no position.
//!
//! The circuit keeps the contactors (their coils, pick-up and drop-out), diodes, fuses
//! and wiring, and solves with each valve coil and the motor as the load the wiring
//! sees (R on DC, the impedance |Z| at the supply frequency on AC); its own L/R lag is
//! switched off ([`Circuit::set_coil_lag`]). The windings' L/R current lag, the
//! sensors' optics and response time and the plungers are the machine's
//! ([`sbs_machine`]), built here from the same netlists by [`Hardware::of_circuits`]
//! with the vehicle's sensor placement (Fig 2).
//!
//! Every drive is the voltage of the solution that holds over the tick (after the
//! inputs are applied, before the tick's relay transitions), as the circuit's own coil
//! lag always used it. The one change: the motor M's voltage was read after the
//! tick's transitions; it is now the held one too, which differs only in a tick where
//! the auxiliary circuit itself switches (its fuse blowing; Fig 8 has no contactor),
//! by that one millisecond.
//!
//! It lives in `sbs-sim`, not `sbs-circuit`: the coupling's knowledge of which element
//! plays which role (`SA`, `SB`, `V1`, `b1`, `P3`…) is already here (roles, lever
//! geometry), and `sbs-circuit` stays a general circuit simulator that does not
//! depend on the controller interface.

use crate::system::SystemError;
use sbs_circuit::netlist::{ContactKind, ElementKind, LoadKind, SupplyKind};
use sbs_circuit::{Circuit, ElementId, Netlist};
use sbs_control::{
    Coil, Controller, ControllerInputs, ControllerOutputs, Drive, PhotoSensor, SwitchContacts, COILS,
    MAX_TONGUES, PHOTO_SENSORS,
};
use sbs_hydraulics::params::{PlantParams, PressureSensorKind, SensorParams};
use sbs_machine::{
    Button, ButtonTongue, LeverLinkage, Machine, PhotoSensorParams, PressureSensorParams, SwitchBox,
    WasParams, WindingParams,
};

fn circuit_err(n: &Netlist, what: String) -> SystemError {
    SystemError::Circuit {
        circuit: n.name.clone(),
        what,
    }
}

fn element(n: &Netlist, name: &str) -> Result<ElementId, SystemError> {
    n.element_id(name)
        .ok_or_else(|| circuit_err(n, format!("no element `{name}`")))
}

/// The main circuit's coils and the auxiliary circuit's, by [`Coil`].
fn coil_netlist(c: Coil) -> (bool, &'static str) {
    (c.is_aux(), c.netlist_name())
}

/// The photo sensors of a netlist, by slot; a sensor the machine has no slot for is
/// refused.
fn sensor_ids(n: &Netlist) -> Result<[Option<ElementId>; PHOTO_SENSORS], SystemError> {
    let mut ids = [None; PHOTO_SENSORS];
    for (id, e) in n.element_ids() {
        if let ElementKind::Sensor(_) = e.kind {
            let slot = PhotoSensor::from_name(&e.name).ok_or_else(|| {
                circuit_err(
                    n,
                    format!(
                        "photo sensor `{}`: the machine has sensors P1, P2, P3 and P3b only",
                        e.name
                    ),
                )
            })?;
            ids[slot as usize] = Some(id);
        }
    }
    Ok(ids)
}

/// The relay circuits as a controller.
#[derive(Debug, Clone)]
pub struct RelayController {
    main: Circuit,
    aux: Circuit,
    tick_s: f64,
    /// b1, b2 of the main circuit; b1, b2 of the auxiliary one.
    main_buttons: [ElementId; 2],
    aux_buttons: [ElementId; 2],
    main_sensors: [Option<ElementId>; PHOTO_SENSORS],
    aux_sensors: [Option<ElementId>; PHOTO_SENSORS],
    coils: [Option<ElementId>; COILS],
    motor: Option<ElementId>,
    c1: Option<ElementId>,
    c2: Option<ElementId>,
    /// The last tick's transitions (contactors, fuses) changed nothing: the outputs it
    /// returned come from the solution the circuits hold now.
    unchanged_by_last_tick: bool,
    /// The auxiliary network at the motor's terminals after the last step, as a
    /// Thévenin source (V, Ω; an infinite resistance: no path, an open circuit), and
    /// the auxiliary circuit's solve it was found from (found again only after a
    /// re-solve).
    motor_source: Option<((f64, f64), u64)>,
}

impl RelayController {
    /// The relay controller of these circuits, ticking every `tick_s`. The main circuit
    /// needs coils `SA`, `SB` and buttons `b1`, `b2`; the auxiliary one `SA`, `SB`,
    /// `b1`, `b2` (V1, V2 and the motor M are optional).
    pub fn new(main: &Netlist, aux: &Netlist, tick_s: f64) -> Result<Self, SystemError> {
        let mut coils = [None; COILS];
        for c in Coil::ALL {
            let (is_aux, name) = coil_netlist(c);
            let n = if is_aux { aux } else { main };
            coils[c as usize] = match c {
                Coil::V1 | Coil::V2 => n.element_id(name),
                _ => Some(element(n, name)?),
            };
        }
        Ok(Self {
            main_buttons: [element(main, "b1")?, element(main, "b2")?],
            aux_buttons: [element(aux, "b1")?, element(aux, "b2")?],
            main_sensors: sensor_ids(main)?,
            aux_sensors: sensor_ids(aux)?,
            coils,
            motor: motor_index(aux),
            c1: main.element_id("C1"),
            c2: main.element_id("C2"),
            main: lagless(main),
            aux: lagless(aux),
            tick_s,
            unchanged_by_last_tick: false,
            motor_source: None,
        })
    }

    /// The main circuit.
    pub fn main(&self) -> &Circuit {
        &self.main
    }

    /// The auxiliary circuit.
    pub fn aux(&self) -> &Circuit {
        &self.aux
    }

    /// The main circuit, for fault injection.
    pub fn main_mut(&mut self) -> &mut Circuit {
        &mut self.main
    }

    /// The auxiliary circuit, for fault injection.
    pub fn aux_mut(&mut self) -> &mut Circuit {
        &mut self.aux
    }

    /// Whether contactor C1 (C2) has picked up; false when the circuit has none.
    pub fn c1_c2_on(&self) -> (bool, bool) {
        let on = |id: Option<ElementId>| id.is_some_and(|id| self.main.contactor_on_by_id(id));
        (on(self.c1), on(self.c2))
    }
}

/// A circuit that leaves the coils' L/R lag to the machine's windings.
fn lagless(n: &Netlist) -> Circuit {
    let mut c = Circuit::from_netlist(n);
    c.set_coil_lag(false);
    c
}

fn set_buttons(c: &mut Circuit, ids: [ElementId; 2], contacts: [&SwitchContacts; 2]) {
    for (id, sw) in ids.into_iter().zip(contacts) {
        for (k, t) in sw.tongues().iter().enumerate() {
            c.set_button_contact(id, k, t.closed);
        }
    }
}

fn set_sensors(c: &mut Circuit, ids: &[Option<ElementId>; PHOTO_SENSORS], photo: &[bool; PHOTO_SENSORS]) {
    for (id, &closed) in ids.iter().zip(photo) {
        if let Some(id) = id {
            c.set_sensor_output(*id, closed);
        }
    }
}

impl Controller for RelayController {
    fn tick_s(&self) -> f64 {
        self.tick_s
    }

    /// The netlist's motor M becomes the vehicle's: its resistance replaced by the
    /// armature's (the netlist's is the running equivalent for a circuit run alone),
    /// the back-EMF of the present speed in series, so the fuse and the supply carry
    /// the motor's true current. Nothing when the circuit has no motor.
    fn motor_terminals(&mut self, armature_resistance_ohm: f64, back_emf_v: f64) {
        if let Some(id) = self.motor {
            // `motor` was found as a motor load when the controller was built
            let _ = self
                .aux
                .set_motor_armature(id, armature_resistance_ohm, back_emf_v);
        }
    }

    /// Quiet when the last tick's transitions changed nothing (its outputs, taken
    /// before them, are those of the solution held now: no re-solve in
    /// [`Circuit::step`]) and both circuits are at rest ([`Circuit::at_rest`]:
    /// solved, no contactor timer running or about to run, no fuse warm or above its
    /// rating, no sensor response pending). Then the same inputs set no contact and no supply
    /// (each setter changes only what differs), so nothing is re-solved, the held
    /// solution gives the same coil and motor drives, and the tick's `Circuit::step`
    /// changes only the circuits' clocks ([`Circuit::time_s`], which nothing in the
    /// co-simulation reads; it lags by the skipped ticks). The same motor terminals
    /// set nothing either ([`Circuit::set_motor_armature`] changes only what differs).
    /// `now_s` is not read.
    fn quiet(&self) -> bool {
        self.unchanged_by_last_tick && self.main.at_rest() && self.aux.at_rest()
    }

    /// The auxiliary network behind M as the last step left it: M is fed through the
    /// diodes d1/d2 and sits beside the shut-off solenoids V1/V2, so a switch held
    /// feeds it from the supply through the fuse and a diode, and a switch released
    /// leaves a turning rotor generating into V1 and V2 (about 9 Ω, no source
    /// voltage); with nothing across it (both diodes blocking, no solenoid) the
    /// resistance is infinite: an open circuit. `None` without a motor in the netlist.
    fn motor_source(&self) -> Option<(f64, f64)> {
        self.motor_source.map(|(s, _)| s)
    }

    /// The relay circuits have no current sense: `step` reads contacts, sensors and
    /// supplies only.
    fn reads_coil_currents(&self) -> bool {
        false
    }

    fn step(&mut self, _now_s: f64, inputs: &ControllerInputs) -> ControllerOutputs {
        // inputs → contacts
        set_buttons(&mut self.main, self.main_buttons, [&inputs.b1, &inputs.b2]);
        set_buttons(&mut self.aux, self.aux_buttons, [&inputs.aux_b1, &inputs.aux_b2]);
        set_sensors(&mut self.main, &self.main_sensors, &inputs.photo_closed);
        set_sensors(&mut self.aux, &self.aux_sensors, &inputs.photo_closed);
        self.main.set_all_supplies(inputs.supply_voltage_v > 0.0);
        self.aux.set_all_supplies(inputs.aux_supply_voltage_v > 0.0);
        self.main.settle();
        self.aux.settle();

        // the voltage across each coil, held over the tick
        let level = |c: &Circuit, id: Option<ElementId>, supply_v: f64| match id {
            Some(id) if supply_v > 0.0 => Drive::Duty(c.element_voltage_v(id).unwrap_or(0.0) / supply_v),
            _ => Drive::Off,
        };
        let mut out = ControllerOutputs::default();
        for c in Coil::ALL {
            let (circuit, supply_v) = if c.is_aux() {
                (&self.aux, inputs.aux_supply_voltage_v)
            } else {
                (&self.main, inputs.supply_voltage_v)
            };
            out.set_coil(c, level(circuit, self.coils[c as usize], supply_v));
        }
        // the motor's source from this solution (found again only after a re-solve)
        if let Some(m) = self.motor {
            let solve = self.aux.solve_count();
            if self.motor_source.is_none_or(|(_, at)| at != solve) {
                let source = self.aux.thevenin_at(m).unwrap_or((0.0, f64::INFINITY));
                self.motor_source = Some((source, solve));
            }
        }
        out.aux_motor = match self.motor_source() {
            Some((_, r)) if r < f64::INFINITY => level(&self.aux, self.motor, inputs.aux_supply_voltage_v),
            _ => Drive::Off,
        };

        // contactor timers, fuses: transitions at the end of the tick (a transition
        // re-solves the network: the solve count tells)
        let solves = self.main.solve_count() + self.aux.solve_count();
        self.main.step(self.tick_s);
        self.aux.step(self.tick_s);
        self.unchanged_by_last_tick = solves == self.main.solve_count() + self.aux.solve_count();
        out
    }
}

fn motor_index(n: &Netlist) -> Option<ElementId> {
    n.element_ids()
        .find(|(_, e)| matches!(&e.kind, ElementKind::Load(l) if l.kind == LoadKind::Motor))
        .map(|(id, _)| id)
}

/// The machine the circuits are wired to, with its supply voltages.
#[derive(Debug, Clone)]
pub struct Hardware {
    /// Windings, sensors, switches.
    pub machine: Machine,
    /// Main supply voltage, V (rms on AC).
    pub supply_v: f64,
    /// Auxiliary supply voltage, V.
    pub aux_supply_v: f64,
}

fn supply_of(n: &Netlist) -> (f64, f64) {
    n.elements
        .iter()
        .find_map(|e| match &e.kind {
            ElementKind::Supply(s) => Some((
                s.voltage_v,
                match s.kind {
                    SupplyKind::Ac { frequency_hz } => frequency_hz,
                    SupplyKind::Dc => 0.0,
                },
            )),
            _ => None,
        })
        .unwrap_or((0.0, 0.0))
}

/// A coil's (or the motor's) winding as the netlist gives it; `turn_off_clamp_v` is
/// what carries its current once its drive is off (the vehicle's freewheel choice
/// for a valve coil, `None` for the motor).
fn winding(
    n: &Netlist,
    id: usize,
    frequency_hz: f64,
    turn_off_clamp_v: Option<f64>,
) -> Result<WindingParams, SystemError> {
    let e = &n.elements[id];
    match &e.kind {
        ElementKind::Load(l) => Ok(WindingParams {
            resistance_ohm: l.resistance_ohm,
            inductance_h: l.inductance_h,
            supply_frequency_hz: frequency_hz,
            turn_off_clamp_v,
        }),
        _ => Err(circuit_err(
            n,
            format!("`{}` must be a solenoid coil (it drives the valve)", e.name),
        )),
    }
}

fn button(n: &Netlist, name: &str) -> Result<Button, SystemError> {
    let id = element(n, name)?;
    let ElementKind::Button(b) = &n.elements[id.index()].kind else {
        return Err(circuit_err(n, format!("`{name}` must be a push button")));
    };
    let a = &n.actuators[b.actuator];
    let tongues: Vec<ButtonTongue> = b
        .contacts
        .iter()
        .map(|c| ButtonTongue {
            at_mm: c.at_mm,
            normally_closed: c.contact.kind == ContactKind::NormallyClosed,
        })
        .collect();
    Button::new(a.min_mm, a.max_mm, b.sign, b.travel_mm, &tongues).ok_or_else(|| {
        circuit_err(
            n,
            format!(
                "button `{name}` has {} contacts; a switch has at most {MAX_TONGUES}",
                tongues.len()
            ),
        )
    })
}

/// The vehicle's wheel-angle sensor, if it fits one (`sensors.was_range_deg` > 0).
pub fn was_of(s: &SensorParams) -> Option<WasParams> {
    (s.was_range_rad > 0.0).then_some(WasParams {
        range_rad: s.was_range_rad,
        // whole numbers within range: checked when the vehicle was loaded
        resolution_bits: s.was_resolution_bits as u32,
        noise_rad: s.was_noise_rad,
        sample_rate_hz: s.was_sample_rate_hz,
        seed: s.was_seed as u64,
    })
}

/// The vehicle's main-line pressure sensor, if it fits one.
pub fn main_pressure_of(s: &SensorParams) -> Option<PressureSensorParams> {
    match s.main_pressure_sensor {
        PressureSensorKind::None => None,
        PressureSensorKind::Switch => Some(PressureSensorParams::Switch {
            set_point_pa: s.main_pressure_switch_pa,
            hysteresis_pa: s.main_pressure_switch_hysteresis_pa,
        }),
        PressureSensorKind::Transducer => Some(PressureSensorParams::Transducer {
            range_pa: s.main_pressure_range_pa,
            resolution_bits: s.main_pressure_resolution_bits as u32,
        }),
    }
}

impl Hardware {
    /// The machine of the paper's tractor as these circuits are wired to it: the coil
    /// windings' R and L as the netlists give them (at the supply's frequency on AC),
    /// with the vehicle's coil turn-off (`hydraulics.coil_freewheel`) on DC,
    /// the photo sensors P1, P2, P3 where the vehicle places them (Fig 2; window ring +
    /// beam) with the netlist's response time, other sensors (P3b) where the netlist
    /// has them, the switch box and the auxiliary start switches with the netlists'
    /// actuation points; the wheel-angle sensor and the main line's pressure sensor if
    /// the vehicle fits them (`[sensors]`; the circuits read neither).
    pub fn of_circuits(main: &Netlist, aux: &Netlist, plant: &PlantParams) -> Result<Self, SystemError> {
        let (supply_v, main_hz) = supply_of(main);
        let (aux_supply_v, aux_hz) = supply_of(aux);
        let mut coils = [None; COILS];
        // The valve coils' turn-off (freewheel diode or clamp) on DC; an AC coil's
        // rms envelope decays with τ as before (a diode cannot sit across it).
        let clamp_v = plant.hydraulics.coil_turn_off_voltage_v();
        for c in Coil::ALL {
            let (is_aux, name) = coil_netlist(c);
            let (n, hz) = if is_aux { (aux, aux_hz) } else { (main, main_hz) };
            let turn_off = (hz <= 0.0).then_some(clamp_v);
            coils[c as usize] = match n.element_index(name) {
                Some(i) => Some(winding(n, i, hz, turn_off)?),
                None if matches!(c, Coil::V1 | Coil::V2) => None,
                None => return Err(circuit_err(n, format!("no element `{name}`"))),
            };
        }
        let motor_fitted = motor_index(aux).is_some();

        let s = &plant.sensors;
        let window_m = s.ring_width_m + s.beam_width_m;
        let mut photo = [None; PHOTO_SENSORS];
        for n in [aux, main] {
            for e in &n.elements {
                let ElementKind::Sensor(sensor) = &e.kind else {
                    continue;
                };
                let Some(slot) = PhotoSensor::from_name(&e.name) else {
                    return Err(circuit_err(
                        n,
                        format!(
                            "photo sensor `{}`: the machine has sensors P1, P2, P3 and P3b only",
                            e.name
                        ),
                    ));
                };
                let placed = match slot {
                    PhotoSensor::P1 => Some(s.p1_position_m),
                    PhotoSensor::P2 => Some(s.p2_position_m),
                    PhotoSensor::P3 => Some(s.p3_position_m),
                    PhotoSensor::P3b => None,
                };
                photo[slot as usize] = Some(match placed {
                    Some(position_m) => PhotoSensorParams {
                        position_m,
                        window_m,
                        response_s: sensor.response_s,
                    },
                    None => PhotoSensorParams {
                        position_m: sensor.position_mm / 1000.0,
                        window_m: sensor.window_mm / 1000.0,
                        response_s: sensor.response_s,
                    },
                });
            }
        }

        let linkage = if main.actuator_index("lever").is_some() {
            LeverLinkage::OneActuator
        } else {
            LeverLinkage::TwoPlungers
        };
        let switch_box = SwitchBox {
            b1: button(main, "b1")?,
            b2: button(main, "b2")?,
            linkage,
        };
        let machine = Machine::new(
            coils,
            motor_fitted,
            photo,
            switch_box,
            button(aux, "b1")?,
            button(aux, "b2")?,
        )
        .with_was(was_of(s))
        .with_main_pressure(main_pressure_of(s));
        Ok(Self {
            machine,
            supply_v,
            aux_supply_v,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::prepare;
    use crate::system::{Steps, System};
    use crate::Scenario;

    /// The built-in turn-and-return (lever left at 0.5 s, held to P1, neutral at 3 s)
    /// stepped tick by tick to `t_s`.
    fn turn_and_return_at(t_s: f64) -> System {
        let s = Scenario::load("turn-and-return").unwrap();
        let mut sys = prepare(&s, None, None).unwrap().system(Steps::default()).unwrap();
        while sys.time_s() < t_s - 1e-9 {
            sys.step();
        }
        sys
    }

    #[test]
    fn a_quiet_relay_controller_stepped_with_unchanged_inputs_returns_the_same_outputs() {
        // at rest before the lever moves (0.4 s), and held at the left limit (2.5 s:
        // C1 held, P1 sees the ring, S-A cut)
        for t in [0.4, 2.5] {
            let sys = turn_and_return_at(t);
            let mut r = sys.relay().unwrap().clone();
            assert!(r.quiet(), "{t} s: quiet");
            let inputs = sys.controller_inputs();
            let (c1, c2) = r.c1_c2_on();
            assert_eq!((c1, c2), (t > 1.0, false), "{t} s");
            let first = r.step(t, &inputs);
            for k in 1..=2000 {
                assert_eq!(r.step(t + k as f64 * 1e-3, &inputs), first, "{t} s, tick {k}");
                assert!(r.quiet(), "{t} s, tick {k}: the promise holds on");
            }
            assert_eq!(r.c1_c2_on(), (c1, c2), "{t} s");
            // the same for a controller that was not stepped at all: the skip
            let mut skipped = sys.relay().unwrap().clone();
            assert_eq!(skipped.step(t + 2.001, &inputs), first, "{t} s");
        }
    }

    #[test]
    fn a_relay_controller_is_not_quiet_until_its_outputs_stop_changing_after_a_pick_up() {
        // b1 pressed from rest: C1's coil is fed, its pick-up delay runs; the same
        // inputs then change the outputs (S-A fed once C1 has picked up), which is
        // what the promise must not cover. Regression: C1 picks up at the end of a
        // tick whose outputs were taken before it, and the circuits are at rest
        // after it; quiet then promised the stale outputs (S-A off) until the
        // relay controller also required that the tick's transitions changed nothing.
        let sys = turn_and_return_at(0.4);
        let mut r = sys.relay().unwrap().clone();
        let mut inputs = sys.controller_inputs();
        inputs.b1 = sys.machine().switch_box.contacts(10.0).0;
        let first = r.step(0.4, &inputs);
        assert!(!r.quiet());
        assert!(first.coil(Coil::Sa).level() < 0.1, "S-A not yet fed: {first:?}");
        let mut changed_at = None;
        for k in 1..100 {
            let out = r.step(0.4 + k as f64 * 1e-3, &inputs);
            if out != first {
                changed_at = Some(k);
                break;
            }
            assert!(!r.quiet(), "tick {k}: quiet before its outputs changed");
        }
        let k = changed_at.expect("the outputs change");
        assert!(k > 3, "after C1's pick-up delay: tick {k}");
        assert!(r.c1_c2_on().0);
        assert!(r.quiet(), "quiet once S-A is fed and nothing is pending");
    }
}
