//! One live session: the co-simulation driven by commands as they come, each applied
//! at a tick boundary as an event appended to the running scenario
//! (`System::push_lever` and its siblings), so the scenario the session has built is
//! its record and replays in `sbs simulate` to the same trace, bit for bit.
//!
//! Nothing here reads a clock: the server decides how many 1 ms steps to run from the
//! wall clock, outside the model ([`crate::server`]).

use crate::protocol::{Command, FaultSpec};
use sbs_sim::fault::{Fault, FaultValues};
use sbs_sim::lever::{LeverGeometry, LeverTimeline};
use sbs_sim::runner::{self, Prepared};
use sbs_sim::scenario::{
    AuxEvent, AuxPress, FaultCircuit, FaultEvent, GuidanceEvent, GuidanceStream, LeverEvent, LeverPosition,
    LeverTarget, SetEvent, Speed, DEFAULT_GUIDANCE_RATE_HZ,
};
use sbs_sim::system::{Steps, System};
use sbs_sim::trace::TraceRow;
use sbs_sim::Scenario;
use serde_json::{json, Value};

/// Longest session, s: a scenario file's longest duration
/// (`sbs_sim::scenario::MAX_DURATION_S`, 600 s), so that the record replays; the
/// session stops there (reset starts a new one).
pub const MAX_SESSION_S: f64 = sbs_sim::scenario::MAX_DURATION_S;

/// The scenario a session starts from: no timelines, engine on, standing still.
fn base_scenario(control: &str, vehicle: &str) -> String {
    format!(
        "name = \"live-session\"\ndescription = \"Recorded from sbs serve.\"\nduration_s = 600.0\n\
         control = \"{control}\"\nvehicle = \"{vehicle}\"\nspeed_kmh = 0.0\nengine = true\n"
    )
}

/// The angle-follow controller that steers the relay machine to a target wheel angle
/// (AgOpenGPS's PGN 254) until the ECU's guidance channel lands: the lever full
/// towards the target while the error exceeds the band, the hold position inside it,
/// neutral for a target near straight (the circuits return to straight themselves).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Follow {
    /// Target wheel angle, deg, + = left.
    pub target_deg: f64,
}

/// Error band of the angle follower, deg: inside it the lever holds. 1°: the relay
/// machine turns at ≈ 60 °/s on the paper's tractor (docs/simulation.md), so the lever
/// is re-decided every 10 ms within ≈ 0.6°; assumed, not from the paper.
pub const FOLLOW_BAND_DEG: f64 = 1.0;
/// Error beyond which the follower moves again from a hold, deg: twice the band, so
/// a held angle is not chased for every tenth of a degree (assumed).
pub const FOLLOW_START_DEG: f64 = 2.0;
/// How far ahead the follower looks, s: the lever's move time (50 ms) plus the coil's
/// and spool's response (≈ 30 ms on the paper's tractor, docs/simulation.md); assumed
/// from those, tuned so that the follower does not hunt.
pub const FOLLOW_LEAD_S: f64 = 0.08;
/// Re-decide the follower's lever every this many 1 ms steps.
pub const FOLLOW_EVERY_STEPS: u64 = 10;

/// How long a guidance message keeps the relay machine's angle follower engaged, s:
/// the ECU's guidance timeout (`EcuParams::guidance_timeout_s`, 0.2 s, issue 10), so
/// a stream that stops hands back to the driver the same way under either control.
pub fn guidance_timeout_s() -> f64 {
    sbs_ecu::EcuParams::default().guidance_timeout_s
}

/// What became of a guidance message ([`Session::guidance`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GuidanceRoute {
    /// Signed and sent to the ECU's command channel, a new sequence number.
    Ecu,
    /// Sent to the ECU as a replay (its sequence number not above the last one): the
    /// ECU rejects and counts it.
    EcuReplay,
    /// The relay machine's stand-in: the angle follower, for the timeout.
    Follower,
    /// The relay machine's stand-in, an old sequence number: ignored and counted (it
    /// does not renew the follower, as the ECU rejects a replay).
    Ignored,
}

/// The guidance stream a session has sent, for the state frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GuidanceLog {
    /// Messages received (every route).
    pub messages: u64,
    /// The last new sequence number.
    pub last_seq: Option<u32>,
    /// The last target, deg.
    pub last_target_deg: Option<f64>,
    /// When the last new message (not a replay) arrived, s of simulated time.
    pub last_at_s: Option<f64>,
    /// Messages sent as replays (an old sequence number).
    pub replays: u64,
}

/// A running session.
pub struct Session {
    prepared: Prepared,
    sys: System,
    geometry: LeverGeometry,
    rows: Vec<TraceRow>,
    steps: u64,
    /// Why the run stopped (a divergence), if it did.
    pub stopped: Option<String>,
    follow: Option<Follow>,
    follow_lever: Option<LeverPosition>,
    follow_last_deg: Option<f64>,
    /// The follower lets go at this time unless guidance renews it.
    follow_until_s: Option<f64>,
    /// A guidance message was pushed for this step: its `stop` entry follows it.
    guidance_stop_due: bool,
    guidance: GuidanceLog,
}

impl Session {
    /// A session on `vehicle` (file or built-in name) with `control` (a circuit name,
    /// a netlist path or `ecu`).
    pub fn new(vehicle: &str, control: &str) -> anyhow::Result<Session> {
        let s = Scenario::parse(&base_scenario(control, vehicle), "live-session.toml")?;
        let prepared = runner::prepare(&s, None, None)?;
        let sys = build(&prepared)?;
        let geometry = LeverTimeline::new(&prepared.scenario, geometry_of(&prepared)?).geometry();
        let rows = vec![sys.row()];
        Ok(Session {
            prepared,
            sys,
            geometry,
            rows,
            steps: 0,
            stopped: None,
            follow: None,
            follow_lever: None,
            follow_last_deg: None,
            follow_until_s: None,
            guidance_stop_due: false,
            guidance: GuidanceLog::default(),
        })
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.sys.time_s()
    }

    /// The control variant.
    pub fn control(&self) -> &str {
        &self.prepared.scenario.control
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &str {
        &self.prepared.scenario.vehicle
    }

    /// The system (read-only).
    pub fn system(&self) -> &System {
        &self.sys
    }

    /// The lever's named positions on this circuit.
    pub fn geometry(&self) -> LeverGeometry {
        self.geometry
    }

    /// Run `n` logic steps (fewer if the run diverges: it then stops for good).
    pub fn step(&mut self, n: u64) {
        for _ in 0..n {
            if self.stopped.is_some() {
                return;
            }
            if self.steps.is_multiple_of(FOLLOW_EVERY_STEPS) {
                self.follow_tick();
            }
            self.sys.step();
            self.steps += 1;
            if let Err(d) = self.sys.check_sane() {
                self.stopped = Some(d.to_string());
            }
            self.rows.push(self.sys.row());
            if std::mem::take(&mut self.guidance_stop_due) {
                // one message per client message: the stream stops after it, so a
                // client that stops sending meets the ECU's timeout
                let stop = GuidanceEvent {
                    t_s: self.time_s(),
                    target_deg: None,
                    rate_hz: DEFAULT_GUIDANCE_RATE_HZ,
                    stream: GuidanceStream::Stop,
                };
                if let Err(e) = self.sys.push_guidance(stop) {
                    self.stopped = Some(format!("guidance: {e}"));
                }
            }
            if self.time_s() >= MAX_SESSION_S - 1e-9 {
                self.stopped = Some(format!(
                    "the session reached {MAX_SESSION_S} s, a scenario's longest: reset to go on"
                ));
            }
        }
    }

    /// Whether the software ECU runs the logic (`control = "ecu"`).
    pub fn is_ecu(&self) -> bool {
        runner::is_ecu(self.control())
    }

    /// The guidance messages so far.
    pub fn guidance_log(&self) -> GuidanceLog {
        self.guidance
    }

    /// One guidance message now (the WebSocket's `guidance`, AgOpenGPS's PGN 254).
    /// Under the ECU: a `[[guidance]]` entry at now that sends one message, signed
    /// with the simulation's key by the scenario's sender (a `replay` entry when `seq`
    /// is not above the last new one), and a `stop` entry one step later, so each
    /// message of the client is one message of the channel and a client that stops
    /// sending meets the ECU's 200 ms timeout; the record carries both entries and
    /// replays. Under a relay control: the angle follower steers to the target for
    /// [`guidance_timeout_s`] (the documented stand-in; the relay machine has no
    /// command channel); an old `seq` is ignored.
    pub fn guidance(&mut self, seq: u32, target_deg: f64) -> anyhow::Result<GuidanceRoute> {
        let t_s = self.time_s();
        let fresh = self.guidance.last_seq.is_none_or(|l| seq > l);
        let route = if !self.is_ecu() {
            if fresh {
                self.set_follow(Some(Follow { target_deg }))?;
                self.follow_until_s = Some(t_s + guidance_timeout_s());
                GuidanceRoute::Follower
            } else {
                GuidanceRoute::Ignored
            }
        } else {
            let stream = if fresh {
                GuidanceStream::Send
            } else {
                GuidanceStream::Replay
            };
            self.sys.push_guidance(GuidanceEvent {
                t_s,
                target_deg: fresh.then_some(target_deg),
                rate_hz: DEFAULT_GUIDANCE_RATE_HZ,
                stream,
            })?;
            self.guidance_stop_due = true;
            if fresh {
                GuidanceRoute::Ecu
            } else {
                GuidanceRoute::EcuReplay
            }
        };
        self.guidance.messages += 1;
        if fresh {
            self.guidance.last_seq = Some(seq);
            self.guidance.last_target_deg = Some(target_deg);
            self.guidance.last_at_s = Some(t_s);
        } else {
            self.guidance.replays += 1;
        }
        Ok(route)
    }

    /// Set or clear the angle follower's target (AgOpenGPS guidance on/off).
    pub fn set_follow(&mut self, f: Option<Follow>) -> anyhow::Result<()> {
        if f.is_none() && self.follow.is_some() {
            // guidance off: hand back to the driver, lever released
            self.push_lever(LeverTarget::Position(LeverPosition::Neutral))?;
            self.follow_lever = None;
        }
        self.follow = f;
        Ok(())
    }

    /// The follower's target, if guidance is on.
    pub fn follow(&self) -> Option<Follow> {
        self.follow
    }

    fn follow_tick(&mut self) {
        if self
            .follow_until_s
            .is_some_and(|u| self.follow.is_some() && self.time_s() > u + 1e-9)
        {
            // the guidance stream stopped: hand back to the driver
            self.follow_until_s = None;
            let _ = self.set_follow(None);
        }
        let Some(f) = self.follow else { return };
        let angle = self.sys.row().wheel_angle_deg;
        let rate_deg_s = self
            .follow_last_deg
            .map_or(0.0, |a| (angle - a) / (FOLLOW_EVERY_STEPS as f64 * 1e-3));
        self.follow_last_deg = Some(angle);
        // where the wheels will be once a lever change has taken effect
        let err = f.target_deg - (angle + rate_deg_s * FOLLOW_LEAD_S);
        let moving = matches!(
            self.follow_lever,
            Some(LeverPosition::Left | LeverPosition::Right)
        );
        let start = if moving { FOLLOW_BAND_DEG } else { FOLLOW_START_DEG };
        // The Fig 5 circuits steer outward with a full press and return to straight
        // on release, and a hold position stops either motion. A driver's way with
        // them, followed here: out with the side's full travel; back towards straight
        // (an overshoot, or a target on the other side) by releasing; the hold
        // position once there. Never the opposite side's switch while the wheels are
        // off straight: the circuits then latch both rungs (S-A and S-B fed together).
        let side = |x: f64| {
            if x >= 0.0 {
                LeverPosition::Left
            } else {
                LeverPosition::Right
            }
        };
        let hold = |x: f64| {
            if x >= 0.0 {
                LeverPosition::LeftHold
            } else {
                LeverPosition::RightHold
            }
        };
        let other_side = angle * f.target_deg < 0.0 && angle.abs() > FOLLOW_BAND_DEG;
        let want = if err.abs() <= start {
            if f.target_deg.abs() < FOLLOW_BAND_DEG {
                LeverPosition::Neutral
            } else {
                hold(angle)
            }
        } else if other_side || err * f.target_deg < 0.0 {
            // back towards straight
            LeverPosition::Neutral
        } else {
            side(err)
        };
        if self.follow_lever != Some(want) {
            self.follow_lever = Some(want);
            // a lever event at now is never refused
            let _ = self.push_lever(LeverTarget::Position(want));
        }
    }

    /// The driver's lever takes over from the follower: it lets go, and decides
    /// afresh when guidance engages again.
    fn take_over(&mut self) {
        self.follow = None;
        self.follow_until_s = None;
        self.follow_lever = None;
        self.follow_last_deg = None;
    }

    fn push_lever(&mut self, target: LeverTarget) -> anyhow::Result<()> {
        let t_s = self.time_s();
        Ok(self.sys.push_lever(LeverEvent { t_s, target })?)
    }

    /// Apply a command now (at the tick boundary between steps). Server-level commands
    /// (pause, rate, step, reset, guidance) are not the session's and are refused.
    pub fn apply(&mut self, c: &Command) -> anyhow::Result<()> {
        let t_s = self.time_s();
        match c {
            Command::Lever(p) => {
                self.take_over();
                self.push_lever(LeverTarget::Position(*p))
            }
            Command::LeverTravelMm(x) => {
                self.take_over();
                self.push_lever(LeverTarget::TravelMm(*x))
            }
            Command::Aux(p) => Ok(self.sys.push_aux(AuxEvent { t_s, press: *p })?),
            Command::Engine(on) => Ok(self.sys.push_set(SetEvent {
                t_s,
                engine: Some(*on),
                ..SetEvent::default()
            })?),
            Command::Supply(on) => Ok(self.sys.push_set(SetEvent {
                t_s,
                supply: Some(*on),
                ..SetEvent::default()
            })?),
            Command::AuxSupply(on) => Ok(self.sys.push_set(SetEvent {
                t_s,
                aux_supply: Some(*on),
                ..SetEvent::default()
            })?),
            Command::SpeedKmh(v) => Ok(self.sys.push_speed_step(t_s, *v)?),
            Command::Fault(f) => self.fault(f, t_s),
            other => anyhow::bail!("`{}` is not a session command", other.name()),
        }
    }

    fn fault(&mut self, f: &FaultSpec, t_s: f64) -> anyhow::Result<()> {
        let values = FaultValues {
            voltage_v: f.voltage_v,
            value: f.value,
            duration_s: f.duration_s,
        };
        let fault = Fault::parse(f.circuit, &f.element, &f.kind, values)
            .map_err(|e| anyhow::anyhow!("fault `{}` `{}`: {e}", f.element, f.kind))?;
        Ok(self.sys.push_fault(FaultEvent { t_s, fault, line: 0 })?)
    }

    /// The faults a page may offer: every contactor, photo sensor and supply of the
    /// relay circuits with the kinds that apply to it; the photo sensors alone under
    /// the ECU.
    pub fn fault_menu(&self) -> Value {
        let mut out = vec![];
        // the relay circuits' own elements: contactors, fuses, supplies
        if let Some(r) = self.sys.relay() {
            for (circuit, c) in [("main", r.main()), ("aux", r.aux())] {
                for id in c.element_ids() {
                    let kinds: &[&str] = match c.element_kind(id) {
                        "contactor" => &[
                            "ok",
                            "coil-open",
                            "coil-short",
                            "welded",
                            "wont-pick-up",
                            "wont-drop-out",
                        ],
                        "fuse" => &["blown"],
                        "supply" => &["voltage"],
                        _ => continue,
                    };
                    out.push(json!({"circuit": circuit, "element": c.element_name(id), "kinds": kinds}));
                }
            }
        }
        // the machine's and the plant's parts, under any controller
        let mut parts: Vec<(&str, Vec<&str>)> = vec![];
        for m in sbs_sim::fault::all_modes()
            .into_iter()
            .filter(|m| m.on != "circuit")
        {
            match parts.iter_mut().find(|(e, _)| *e == m.element) {
                Some((_, kinds)) => kinds.push(m.kind),
                None => parts.push((m.element, vec![m.kind])),
            }
        }
        for (element, kinds) in parts {
            out.push(json!({"circuit": "main", "element": element, "kinds": kinds}));
        }
        Value::Array(out)
    }

    /// The circuits' elements now: name, kind, on (contactor picked up, sensor or
    /// contact closed, supply live, fuse intact), current, and each contact's state.
    pub fn elements(&self) -> Value {
        let Some(r) = self.sys.relay() else {
            return Value::Array(vec![]);
        };
        let mut out = vec![];
        for (circuit, c) in [("main", r.main()), ("aux", r.aux())] {
            let n = c.netlist();
            for id in c.element_ids() {
                let name = c.element_name(id);
                let kind = c.element_kind(id);
                let current = c.current_a(id).unwrap_or(0.0);
                let on = match kind {
                    "contactor" => c.contactor_on_by_id(id),
                    "sensor" => c.contact_closed(name).unwrap_or(false),
                    "fuse" => !c.fuse_blown_by_id(id),
                    "supply" => c.element_voltage_v(id).is_some_and(|v| v.abs() > 0.5),
                    _ => current.abs() > 1e-3,
                };
                let labels: Vec<String> = match &n.elements[id.index()].kind {
                    sbs_circuit::netlist::ElementKind::Button(b) => {
                        b.contacts.iter().map(|k| k.contact.label.clone()).collect()
                    }
                    sbs_circuit::netlist::ElementKind::Contactor(k) => {
                        k.contacts.iter().map(|k| k.label.clone()).collect()
                    }
                    _ => vec![],
                };
                let contacts: Vec<Value> = labels
                    .iter()
                    .map(|l| {
                        json!({"label": l, "closed": c.contact_closed(&format!("{name}.{l}")).unwrap_or(false)})
                    })
                    .collect();
                out.push(json!({
                    "circuit": circuit, "name": name, "kind": kind, "on": on,
                    "current_a": finite(current), "contacts": contacts,
                }));
            }
        }
        Value::Array(out)
    }

    /// The controller's inputs and outputs now, for the circuit panel under the ECU
    /// (a software controller has no circuit to draw): each switch's tongues
    /// (`closed`), the photo sensors, the WAS, the pressure signal, the supplies, each
    /// coil's measured current and drive (duty, 0…1), the motor relay, lamp and
    /// buzzer, the mode read off the drives, the codes latched so far, and the
    /// guidance stream. `null` under the relay circuits (their elements are drawn).
    pub fn ecu_io(&self) -> Value {
        if !self.is_ecu() {
            return Value::Null;
        }
        use sbs_control::{Coil, PhotoSensor, PressureSignal, SwitchContacts};
        let i = self.sys.controller_inputs();
        let o = self.sys.controller_outputs();
        let sw = |c: &SwitchContacts| -> Value {
            c.tongues()
                .iter()
                .map(
                    |t| json!({"kind": if t.normally_closed { "stop" } else { "start" }, "closed": t.closed}),
                )
                .collect()
        };
        let coils: Vec<Value> = Coil::ALL
            .iter()
            .map(|c| {
                let name = match c {
                    Coil::Sa => "S-A",
                    Coil::Sb => "S-B",
                    Coil::AuxSa => "aux S-A",
                    Coil::AuxSb => "aux S-B",
                    Coil::V1 => "V1",
                    Coil::V2 => "V2",
                };
                json!({"name": name, "duty": finite(o.coil(*c).level()),
                       "current_a": finite(i.coil_current_a[*c as usize])})
            })
            .collect();
        let photo: Vec<Value> = PhotoSensor::ALL
            .iter()
            .map(|p| json!({"name": p.name(), "closed": i.photo_closed[*p as usize]}))
            .collect();
        let pressure = match i.main_pressure {
            None => Value::Null,
            Some(PressureSignal::Switch { closed }) => json!({"switch_closed": closed}),
            Some(PressureSignal::Transducer { pressure_pa }) => json!({"bar": finite(pressure_pa * 1e-5)}),
        };
        let driven = |c: Coil| o.coil(c).level() > 0.05;
        let mode = match (
            driven(Coil::Sa),
            driven(Coil::Sb),
            driven(Coil::AuxSa),
            driven(Coil::AuxSb),
        ) {
            (true, true, _, _) | (_, _, true, true) => "both sides driven",
            (true, _, _, _) => "main left",
            (_, true, _, _) => "main right",
            (_, _, true, _) => "aux left",
            (_, _, _, true) => "aux right",
            _ => "idle",
        };
        let row = self.sys.row();
        let g = self.guidance;
        json!({
            "mode": mode,
            "inputs": {
                "b1": sw(&i.b1), "b2": sw(&i.b2), "aux_b1": sw(&i.aux_b1), "aux_b2": sw(&i.aux_b2),
                "photo": photo,
                "was_deg": i.wheel_angle_rad.map(|r| finite(r.to_degrees())),
                "pressure": pressure,
                "supply_v": finite(i.supply_voltage_v), "aux_supply_v": finite(i.aux_supply_voltage_v),
                "engine_running": i.engine_running,
            },
            "outputs": {
                "coils": coils,
                "aux_motor": finite(o.aux_motor.level()),
                "warning_lamp": o.warning_lamp, "buzzer": o.buzzer,
            },
            "diag": sbs_sim::trace::diag_names(&row.diag),
            "guidance": {
                "messages": g.messages, "replays": g.replays, "last_seq": g.last_seq,
                "last_target_deg": g.last_target_deg, "last_at_s": g.last_at_s,
            },
        })
    }

    /// The drawings of the relay circuits (main, aux) for the page
    /// ([`crate::schematic`]); empty under the ECU (the page shows its inputs and
    /// outputs instead, [`Session::ecu_io`]).
    pub fn schematics(&self) -> Value {
        let Some(r) = self.sys.relay() else {
            return Value::Array(vec![]);
        };
        json!([
            crate::schematic::schematic(r.main().netlist(), "main"),
            crate::schematic::schematic(r.aux().netlist(), "aux"),
        ])
    }

    /// The hydraulic circuit's flows now (Fig 9), L/min: pump, relief, into chambers
    /// A and B, back to tank, the auxiliary pump; the auxiliary spool (−1…1) and the
    /// rod's speed, mm/s. The pressures and the main spool are trace columns.
    pub fn hydraulics(&self) -> Value {
        let o = self.sys.plant().outputs();
        let lpm = |q: f64| finite(q * 60_000.0);
        json!({
            "pump_flow_lpm": lpm(o.pump_flow_m3_per_s),
            "relief_flow_lpm": lpm(o.relief_flow_m3_per_s),
            "flow_into_a_lpm": lpm(o.flow_into_a_m3_per_s),
            "flow_into_b_lpm": lpm(o.flow_into_b_m3_per_s),
            "tank_return_lpm": lpm(o.tank_return_m3_per_s),
            "aux_pump_flow_lpm": lpm(o.aux_pump_flow_m3_per_s),
            "aux_spool": finite(o.aux_spool),
            "rod_speed_mm_s": finite(o.cylinder_velocity_m_per_s * 1e3),
        })
    }

    /// The trace rows so far (t = 0 and after every step).
    pub fn rows(&self) -> &[TraceRow] {
        &self.rows
    }

    /// The session as a scenario file: the events it applied, `duration_s` = now.
    /// `sbs simulate` on it gives this session's trace, bit for bit (times and values
    /// are written in Rust's shortest round-trip form). `None` before the first step
    /// (a scenario needs a duration above zero).
    pub fn record(&self) -> Option<String> {
        if self.steps == 0 {
            return None;
        }
        let mut s = self.sys.scenario().clone();
        s.duration_s = self.time_s();
        Some(scenario_toml(&s))
    }
}

fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn geometry_of(p: &Prepared) -> anyhow::Result<LeverGeometry> {
    if runner::is_ecu(&p.scenario.control) {
        let hw = sbs_sim::relay::Hardware::of_circuits(&p.main, &p.aux, &p.plant)?;
        sbs_sim::system::button_geometry(&hw.machine.switch_box.b1)
            .ok_or_else(|| anyhow::anyhow!("b1 has no start tongue"))
    } else {
        Ok(sbs_sim::system::lever_geometry(&p.main)?)
    }
}

fn build(p: &Prepared) -> anyhow::Result<System> {
    let spring = p.vehicle.core_params().switch_lever.switch_spring_n_per_m;
    let steps = Steps::default();
    Ok(if runner::is_ecu(&p.scenario.control) {
        let params = runner::ecu_params(&p.vehicle)?;
        runner::ecu_system_with(
            &p.scenario,
            &p.main,
            &p.aux,
            p.plant.clone(),
            params,
            spring,
            steps,
        )?
    } else {
        System::new(&p.scenario, &p.main, &p.aux, p.plant.clone(), spring, steps)?
    })
}

/// A TOML string literal.
fn q(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

/// A float in TOML: Rust's shortest round-trip form, always with a `.` or exponent.
fn f(x: f64) -> String {
    format!("{x:?}")
}

/// The scenario as a file `Scenario::parse` reads back to the same value.
pub fn scenario_toml(s: &Scenario) -> String {
    let mut o = String::new();
    o.push_str("# Recorded by `sbs serve`: replay with `sbs simulate` on this file.\n");
    o.push_str(&format!("name = {}\n", q(&s.name)));
    o.push_str(&format!("description = {}\n", q(&s.description)));
    o.push_str(&format!("duration_s = {}\n", f(s.duration_s)));
    o.push_str(&format!("control = {}\n", q(&s.control)));
    o.push_str(&format!("vehicle = {}\n", q(&s.vehicle)));
    o.push_str(&format!("aux_control = {}\n", q(&s.aux_control)));
    o.push_str(&format!("engine = {}\n", s.engine));
    o.push_str(&format!("engine_speed_rpm = {}\n", f(s.engine_speed_rpm)));
    o.push_str(&format!("lever_move_time_s = {}\n", f(s.lever_move_time_s)));
    // the session's own integration (a live session steps the fixed 0.1 ms plant
    // whatever its scenario says), so that `sbs simulate` replays the session
    o.push_str("solver = \"fixed\"\n");
    match &s.speed {
        Speed::Constant(v) => o.push_str(&format!("speed_kmh = {}\n", f(*v))),
        Speed::Timeline(pts) => {
            for (t, v) in pts {
                o.push_str(&format!("\n[[speed]]\nt_s = {}\nspeed_kmh = {}\n", f(*t), f(*v)));
            }
        }
    }
    for e in &s.lever {
        o.push_str(&format!("\n[[lever]]\nt_s = {}\n", f(e.t_s)));
        match e.target {
            LeverTarget::Position(p) => o.push_str(&format!("position = \"{}\"\n", position_name(p))),
            LeverTarget::TravelMm(x) => o.push_str(&format!("travel_mm = {}\n", f(x))),
        }
    }
    for e in &s.aux {
        let p = match e.press {
            AuxPress::Left => "left",
            AuxPress::Right => "right",
            AuxPress::None => "none",
        };
        o.push_str(&format!("\n[[aux]]\nt_s = {}\npress = \"{p}\"\n", f(e.t_s)));
    }
    for e in &s.set {
        o.push_str(&format!("\n[[set]]\nt_s = {}\n", f(e.t_s)));
        for (k, v) in [
            ("engine", e.engine),
            ("supply", e.supply),
            ("aux_supply", e.aux_supply),
        ] {
            if let Some(v) = v {
                o.push_str(&format!("{k} = {v}\n"));
            }
        }
    }
    for e in &s.guidance {
        o.push_str(&format!(
            "\n[[guidance]]\nt_s = {}\nrate_hz = {}\nstream = \"{}\"\n",
            f(e.t_s),
            f(e.rate_hz),
            GuidanceStream::NAMES[e.stream as usize]
        ));
        if let Some(d) = e.target_deg {
            o.push_str(&format!("target_deg = {}\n", f(d)));
        }
    }
    for e in &s.fault {
        let entry = e.fault.entry();
        let c = match entry.circuit {
            FaultCircuit::Main => "main",
            FaultCircuit::Aux => "aux",
        };
        o.push_str(&format!(
            "\n[[fault]]\nt_s = {}\ncircuit = \"{c}\"\nelement = {}\nkind = {}\n",
            f(e.t_s),
            q(&entry.element),
            q(entry.kind)
        ));
        for (key, v) in [
            ("voltage_v", entry.values.voltage_v),
            ("value", entry.values.value),
            ("duration_s", entry.values.duration_s),
        ] {
            if let Some(v) = v {
                o.push_str(&format!("{key} = {}\n", f(v)));
            }
        }
    }
    o
}

/// The scenario file's name of a lever position.
pub fn position_name(p: LeverPosition) -> &'static str {
    match p {
        LeverPosition::Left => "left",
        LeverPosition::LeftHold => "left-hold",
        LeverPosition::Neutral => "neutral",
        LeverPosition::RightHold => "right-hold",
        LeverPosition::Right => "right",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn angle(s: &Session) -> f64 {
        s.system().row().wheel_angle_deg
    }

    #[test]
    fn the_follower_reaches_the_target_holds_it_and_lets_go_to_straight() {
        let mut s = Session::new("mf135", "fig5-dc").unwrap();
        s.apply(&Command::SpeedKmh(5.0)).unwrap();
        s.set_follow(Some(Follow { target_deg: 15.0 })).unwrap();
        s.step(3000);
        let a = angle(&s);
        assert!(
            (a - 15.0).abs() < FOLLOW_START_DEG + FOLLOW_BAND_DEG,
            "following 15°: {a}"
        );
        s.step(2000);
        let held = angle(&s);
        assert!(
            (held - 15.0).abs() < FOLLOW_START_DEG + FOLLOW_BAND_DEG,
            "held at 15°: {held}"
        );
        // a right target: the follower crosses straight and settles there
        s.set_follow(Some(Follow { target_deg: -10.0 })).unwrap();
        s.step(3000);
        let r = angle(&s);
        assert!(
            (r + 10.0).abs() < FOLLOW_START_DEG + FOLLOW_BAND_DEG,
            "following -10°: {r}"
        );
        // guidance off: the lever goes neutral and the circuits return to straight
        s.set_follow(None).unwrap();
        s.step(3000);
        assert!(angle(&s).abs() < 2.0, "released: {}", angle(&s));
        assert_eq!(s.system().row().lever_travel_mm, 0.0);
    }

    #[test]
    fn guidance_steers_again_after_the_driver_took_over() {
        let mut s = Session::new("mf135", "fig5-dc").unwrap();
        s.set_follow(Some(Follow { target_deg: 12.0 })).unwrap();
        s.step(2000);
        s.apply(&Command::Lever(LeverPosition::Neutral)).unwrap();
        s.step(3000);
        assert!(
            angle(&s).abs() < 2.0,
            "the driver's neutral returned it: {}",
            angle(&s)
        );
        s.set_follow(Some(Follow { target_deg: 12.0 })).unwrap();
        s.step(2500);
        assert!((angle(&s) - 12.0).abs() < 2.0, "engaged again: {}", angle(&s));
    }

    #[test]
    fn a_followed_session_replays_from_its_record() {
        let mut s = Session::new("mf135", "fig5-dc").unwrap();
        s.apply(&Command::SpeedKmh(4.0)).unwrap();
        s.set_follow(Some(Follow { target_deg: 8.0 })).unwrap();
        s.step(1500);
        s.set_follow(None).unwrap();
        s.step(700);
        let text = s.record().unwrap();
        let sc = Scenario::parse(&text, "r.toml").unwrap();
        let replay = runner::prepare(&sc, None, None)
            .unwrap()
            .run(Steps::default(), |_| {})
            .unwrap();
        assert_eq!(replay.rows.as_slice(), s.rows());
    }

    /// A client that sends `target_deg` at 50 Hz for `n` messages from `seq0`.
    fn stream(s: &mut Session, seq0: u32, n: u32, target_deg: f64) -> u32 {
        for k in 0..n {
            s.guidance(seq0 + k, target_deg).unwrap();
            s.step(20);
        }
        seq0 + n
    }

    fn first_time_with(s: &Session, code: &str) -> Option<f64> {
        s.rows()
            .iter()
            .find(|r| sbs_sim::trace::diag_names(&r.diag).iter().any(|c| c == code))
            .map(|r| r.t_s)
    }

    #[test]
    fn guidance_through_the_ecu_is_followed_and_a_silent_client_meets_the_200_ms_timeout() {
        let mut s = Session::new("mf135-was", "ecu").unwrap();
        s.step(600); // the engine's start grace (0.5 s) before guidance
        stream(&mut s, 1, 150, 12.0);
        // the ECU's guidance lands inside its 0.5° deadband plus the 0.3° a stop
        // lands short (docs/ecu.md: 20° followed to 19.70°)
        let a = angle(&s);
        assert!((a - 12.0).abs() < 0.8, "followed to {a}");
        assert_eq!(first_time_with(&s, "E95"), None, "no timeout while it streams");
        let last_s = s.guidance_log().last_at_s.unwrap();
        s.step(400);
        let end = first_time_with(&s, "E95").expect("the timeout ends guidance");
        // the ECU ends guidance at its first tick after 200 ms without a message
        assert!(
            end > last_s + guidance_timeout_s() && end <= last_s + guidance_timeout_s() + 0.003,
            "last message {last_s} s, timeout at {end} s"
        );
        // the wheels hold where they are (no automatic return after a timeout)
        assert!((angle(&s) - a).abs() < 0.5, "held {a} → {}", angle(&s));
    }

    #[test]
    fn an_old_sequence_number_is_a_replay_the_ecu_rejects() {
        let mut s = Session::new("mf135-was", "ecu").unwrap();
        s.step(600);
        stream(&mut s, 10, 5, 5.0);
        assert_eq!(s.guidance(10, -20.0).unwrap(), GuidanceRoute::EcuReplay);
        s.step(1);
        assert!(
            first_time_with(&s, "E96").is_some(),
            "the ECU counted a rejected message"
        );
        assert_eq!(s.guidance_log().replays, 1);
        assert_eq!(s.guidance_log().last_target_deg, Some(5.0));
    }

    #[test]
    fn a_guided_ecu_session_replays_bit_for_bit_from_its_record() {
        let mut s = Session::new("mf135-was", "ecu").unwrap();
        s.apply(&Command::SpeedKmh(6.0)).unwrap();
        s.step(600);
        let next = stream(&mut s, 1, 60, 10.0);
        s.guidance(next - 1, 3.0).unwrap(); // a replay
        s.step(20);
        stream(&mut s, next, 30, -6.0);
        s.step(500); // silent: the timeout
        s.apply(&Command::Lever(LeverPosition::Left)).unwrap();
        s.step(300);
        let text = s.record().unwrap();
        assert!(
            text.contains("[[guidance]]") && text.contains("stream = \"replay\""),
            "{text}"
        );
        let sc = Scenario::parse(&text, "r.toml").unwrap();
        let replay = runner::prepare(&sc, None, None)
            .unwrap()
            .run(Steps::default(), |_| {})
            .unwrap();
        assert_eq!(replay.rows.len(), s.rows().len());
        assert_eq!(replay.rows.as_slice(), s.rows());
    }

    #[test]
    fn guidance_under_the_relays_drives_the_follower_and_lets_go_after_the_timeout() {
        let mut s = Session::new("mf135", "fig5-dc").unwrap();
        assert_eq!(s.guidance(1, 12.0).unwrap(), GuidanceRoute::Follower);
        stream(&mut s, 2, 100, 12.0);
        assert_eq!(s.guidance(50, -12.0).unwrap(), GuidanceRoute::Ignored);
        assert_eq!(
            s.follow(),
            Some(Follow { target_deg: 12.0 }),
            "a replay does not retarget"
        );
        assert!(
            (angle(&s) - 12.0).abs() < FOLLOW_START_DEG + FOLLOW_BAND_DEG,
            "{}",
            angle(&s)
        );
        let last_s = s.guidance_log().last_at_s.unwrap();
        s.step(250);
        assert!(s.follow().is_none(), "the follower let go");
        // it let go at its first decision after the timeout: the lever went neutral then
        assert!(
            s.system().scenario().lever.last().is_some_and(|e| {
                e.target == LeverTarget::Position(LeverPosition::Neutral)
                    && e.t_s > last_s + guidance_timeout_s()
                    && e.t_s <= last_s + guidance_timeout_s() + FOLLOW_EVERY_STEPS as f64 * 1e-3 + 1e-9
            }),
            "last lever event {:?}, last message {last_s}",
            s.system().scenario().lever.last()
        );
    }

    #[test]
    fn the_ecu_panel_shows_the_lever_s_tongues_and_the_coil_it_drives() {
        let mut s = Session::new("mf135-was", "ecu").unwrap();
        s.step(600);
        let rest = s.ecu_io();
        assert_eq!(rest["mode"], "idle", "{rest}");
        assert_eq!(
            rest["inputs"]["b1"][1]["closed"], false,
            "b1's start tongue open at rest"
        );
        s.apply(&Command::Lever(LeverPosition::Left)).unwrap();
        s.step(300);
        let io = s.ecu_io();
        assert_eq!(io["inputs"]["b1"][1]["kind"], "start");
        assert_eq!(io["inputs"]["b1"][1]["closed"], true, "{io}");
        assert_eq!(io["mode"], "main left", "{io}");
        let sa = &io["outputs"]["coils"][0];
        assert_eq!(sa["name"], "S-A");
        // driven (after its peak the ECU holds S-A at a part duty, docs/ecu.md)
        assert!(sa["duty"].as_f64().unwrap() > 0.2, "{sa}");
        // the measured current the panel shows is the trace's S-A current
        assert_eq!(sa["current_a"].as_f64().unwrap(), s.system().row().sa_a, "{sa}");
        assert!(angle(&s) > 5.0, "and the wheels turn left: {}", angle(&s));
        assert!(Session::new("mf135", "fig5-dc").unwrap().ecu_io().is_null());
    }

    #[test]
    fn the_hydraulic_panel_s_rod_speed_is_the_trace_s_rate_of_the_cylinder() {
        let mut s = Session::new("mf135", "fig5-dc").unwrap();
        s.apply(&Command::Lever(LeverPosition::Left)).unwrap();
        s.step(400);
        let h = s.hydraulics();
        let rows = s.rows();
        let (a, b) = (&rows[rows.len() - 2], &rows[rows.len() - 1]);
        let rate_mm_s = (b.cylinder_position_mm - a.cylinder_position_mm) / (b.t_s - a.t_s);
        let shown = h["rod_speed_mm_s"].as_f64().unwrap();
        assert!(shown.abs() > 10.0, "the rod moves: {shown}");
        assert!(
            (shown - rate_mm_s).abs() < 0.05 * rate_mm_s.abs(),
            "{shown} vs {rate_mm_s}"
        );
        assert!(h["pump_flow_lpm"].as_f64().unwrap() > 0.0, "{h}");
    }

    #[test]
    fn a_written_scenario_reads_back_to_the_same_value() {
        for name in sbs_sim::scenario::builtin_names() {
            let s = Scenario::load(name).unwrap();
            let text = scenario_toml(&s);
            let back = Scenario::parse(&text, &s.file).unwrap();
            assert_eq!(back.lever, s.lever, "{name}");
            assert_eq!(back.aux, s.aux, "{name}");
            assert_eq!(back.set, s.set, "{name}");
            assert_eq!(back.speed, s.speed, "{name}");
            assert_eq!(back.duration_s, s.duration_s, "{name}");
            assert_eq!(back.engine, s.engine, "{name}");
            assert_eq!(back.guidance, s.guidance, "{name}");
            let strip = |v: &[FaultEvent]| v.iter().map(|e| (e.t_s, e.fault.clone())).collect::<Vec<_>>();
            assert_eq!(strip(&back.fault), strip(&s.fault), "{name}");
        }
    }
}
