//! The circuit engine: nodal analysis of the switched network, diode states by
//! iteration, and the discrete/continuous element dynamics advanced by
//! [`Circuit::step`].
//!
//! ## Model
//! Every element is a conductance between two nodes (a closed contact, a coil,
//! a wire), a Norton source (a supply with its internal resistance) or a
//! piecewise-linear diode (forward drop + on-resistance when conducting,
//! absent when blocking). Open contacts, blown fuses and blocking diodes are
//! removed from the network; every node is tied to ground by
//! [`LEAK_CONDUCTANCE_S`] so a subnet cut off by open switches has a
//! well-defined voltage (0 V) and the matrix is never singular.
//!
//! The network is re-solved only when a discrete state changes (a contact, a
//! diode, a supply or a fuse); between changes the solution is reused.
//! Time never comes from a clock: the caller passes `dt_s` to
//! [`Circuit::step`].

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use crate::netlist::{ContactKind, ElementKind, LoadKind, Netlist, NodeId, SupplyKind};

/// Conductance tying every node to ground, S (1 GΩ). Small enough to carry
/// < 25 nA at 24 V (invisible in every output), large enough to keep the
/// nodal matrix regular when open contacts leave a node floating, so an open
/// switch never yields a NaN.
pub const LEAK_CONDUCTANCE_S: f64 = 1e-9;

/// Tolerance on a diode's current below which a conducting diode is taken to
/// be reverse-biased, A.
const DIODE_CURRENT_EPS_A: f64 = 1e-9;
/// Tolerance on a blocking diode's voltage above its forward drop, V.
const DIODE_VOLTAGE_EPS_V: f64 = 1e-9;
/// Slack on timer comparisons, s (timers are sums of `dt`s).
const TIME_EPS_S: f64 = 1e-9;

/// Handle to an element, for lookups off the hot path. Only a netlist or a circuit
/// hands them out ([`Netlist::element_id`], [`Circuit::element`]), so a handle always
/// names an element of the netlist it came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ElementId(pub(crate) usize);

impl ElementId {
    /// The element's position in [`Netlist::elements`].
    pub fn index(self) -> usize {
        self.0
    }
}

/// Handle to an actuator (button plunger or lever), handed out by the circuit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ActuatorId(pub(crate) usize);

impl ActuatorId {
    /// The actuator's position in [`Netlist::actuators`].
    pub fn index(self) -> usize {
        self.0
    }
}

/// Errors of the name-based API.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum CircuitError {
    /// No element has that name.
    #[error("unknown element `{0}`")]
    UnknownElement(String),
    /// No actuator has that name.
    #[error("unknown actuator `{0}`")]
    UnknownActuator(String),
    /// The element exists but is of another kind.
    #[error("element `{name}` is not a {expected}")]
    WrongKind {
        /// Element name.
        name: String,
        /// What the call needed.
        expected: &'static str,
    },
}

/// Resistance of a contactor coil with shorted turns, Ω (fault
/// [`ContactorFault::CoilShort`]): low enough that the fuse must act.
pub const SHORTED_COIL_RESISTANCE_OHM: f64 = 0.05;

/// Injectable contactor faults (the relay failure modes FluidSIM offers,
/// DESIGN.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactorFault {
    /// Healthy.
    #[default]
    None,
    /// Coil open: no coil current, the contactor releases after its delay.
    CoilOpen,
    /// Coil shorted: ~0.05 Ω, the fuse blows when the coil is fed.
    CoilShort,
    /// Contacts welded: stays picked up whatever the coil does.
    Welded,
    /// Armature stuck open: never picks up.
    WontPickUp,
    /// Armature stuck closed once picked up: never drops out.
    WontDropOut,
}

impl ContactorFault {
    /// The fault holds the armature where it is whatever the coil does (welded, or
    /// stuck out / in from its present state `on`).
    fn holds(self, on: bool) -> bool {
        match self {
            ContactorFault::Welded => true,
            ContactorFault::WontPickUp => !on,
            ContactorFault::WontDropOut => on,
            _ => false,
        }
    }

    /// The coil voltage the armature acts on, V, from the voltage across its
    /// terminals: an open or shorted coil makes no useful field whatever that is.
    fn effective_coil_v(self, terminal_v: f64) -> f64 {
        match self {
            ContactorFault::CoilOpen | ContactorFault::CoilShort => 0.0,
            _ => terminal_v.abs(),
        }
    }

    /// Parse the event-file spelling (`ok`, `coil-open`, `coil-short`,
    /// The scenario file's name of the fault (the inverse of [`Self::parse`]).
    pub fn name(self) -> &'static str {
        match self {
            ContactorFault::None => "ok",
            ContactorFault::CoilOpen => "coil-open",
            ContactorFault::CoilShort => "coil-short",
            ContactorFault::Welded => "welded",
            ContactorFault::WontPickUp => "wont-pick-up",
            ContactorFault::WontDropOut => "wont-drop-out",
        }
    }

    /// `welded`, `wont-pick-up`, `wont-drop-out`).
    pub fn parse(s: &str) -> Option<ContactorFault> {
        Some(match s {
            "ok" => ContactorFault::None,
            "coil-open" => ContactorFault::CoilOpen,
            "coil-short" => ContactorFault::CoilShort,
            "welded" => ContactorFault::Welded,
            "wont-pick-up" => ContactorFault::WontPickUp,
            "wont-drop-out" => ContactorFault::WontDropOut,
            _ => return None,
        })
    }
}

/// Injectable diode faults (issue 11 item 1): the two ways a semiconductor junction
/// fails, open (a bond wire lifted, a cracked die) or shorted (a punched-through
/// junction, the usual end of an overloaded diode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DiodeFault {
    /// Healthy: the piecewise-linear diode.
    #[default]
    None,
    /// Open: conducts in neither direction.
    Open,
    /// Shorted: conducts both ways through its on-resistance, with no forward drop.
    Short,
}

impl DiodeFault {
    /// The scenario file's spelling (`ok`, `open`, `short`).
    pub fn name(self) -> &'static str {
        match self {
            DiodeFault::None => "ok",
            DiodeFault::Open => "open",
            DiodeFault::Short => "short",
        }
    }

    /// Parse the spelling of [`Self::name`].
    pub fn parse(s: &str) -> Option<DiodeFault> {
        Some(match s {
            "ok" => DiodeFault::None,
            "open" => DiodeFault::Open,
            "short" => DiodeFault::Short,
            _ => return None,
        })
    }
}

/// Injectable photo sensor faults of the standalone circuit (`sbs circuit trace`, which
/// models the sensors itself). The co-simulation's sensors are the machine's, with
/// their own `sbs_machine::SensorFault`: a second small enum rather than a dependency
/// of this general circuit simulator on the machine and controller crates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SensorFault {
    /// Healthy.
    #[default]
    None,
    /// Output stays open (dirty lens, broken wire: "target always in front").
    StuckOpen,
    /// Output stays closed (sensor blind to the target, welded output).
    StuckClosed,
}

impl SensorFault {
    /// Parse the event-file spelling (`ok`, `stuck-open`, `stuck-closed`).
    pub fn parse(s: &str) -> Option<SensorFault> {
        Some(match s {
            "ok" => SensorFault::None,
            "stuck-open" => SensorFault::StuckOpen,
            "stuck-closed" => SensorFault::StuckClosed,
            _ => return None,
        })
    }
}

#[derive(Debug, Clone, Copy)]
struct Branch {
    a: usize,
    b: usize,
    g: f64,
}

#[derive(Debug, Clone, Copy)]
struct Switch {
    br: Branch,
    closed: bool,
}

#[derive(Debug, Clone, Copy)]
struct DiodeRt {
    a: usize,
    b: usize,
    g_on: f64,
    vf: f64,
    on: bool,
    fault: DiodeFault,
}

#[derive(Debug, Clone, Copy)]
struct SourceRt {
    plus: usize,
    minus: usize,
    g: f64,
    v: f64,
    on: bool,
}

#[derive(Debug, Clone)]
enum ElemRt {
    Supply {
        src: usize,
    },
    Fuse {
        sw: usize,
        rating_a: f64,
        i2t_a2s: f64,
        heat_a2s: f64,
        blown: bool,
    },
    Wire {
        st: usize,
    },
    Button {
        /// (switch index, actuation travel mm, kind)
        contacts: Vec<(usize, f64, ContactKind)>,
        sign: f64,
        travel_mm: f64,
    },
    Diode {
        d: usize,
    },
    Contactor {
        coil: usize,
        pickup_v: f64,
        dropout_v: f64,
        pickup_delay_s: f64,
        dropout_delay_s: f64,
        on: bool,
        timer_s: f64,
        contacts: Vec<(usize, ContactKind)>,
        /// Healthy coil conductance, S.
        coil_g: f64,
        fault: ContactorFault,
    },
    Sensor {
        sw: usize,
        position_mm: f64,
        half_window_mm: f64,
        response_s: f64,
        /// Pending contact state and the time left until it applies.
        pending: Option<(bool, f64)>,
        fault: SensorFault,
    },
    Load {
        st: usize,
        tau_s: f64,
        current_a: f64,
        /// Series source opposing the current (a motor's back-EMF), V; 0 for a
        /// solenoid or lamp.
        emf_v: f64,
        /// The netlist's conductance (R on DC, |Z| on AC), S, for undoing a fault.
        healthy_g: f64,
    },
}

/// A running circuit.
#[derive(Debug, Clone)]
pub struct Circuit {
    netlist: Netlist,
    g_base: DMatrix<f64>,
    work: DMatrix<f64>,
    rhs: DVector<f64>,
    v: DVector<f64>,
    statics: Vec<Branch>,
    switches: Vec<Switch>,
    diodes: Vec<DiodeRt>,
    sources: Vec<SourceRt>,
    rt: Vec<ElemRt>,
    /// buttons (element indices) per actuator
    actuator_buttons: Vec<Vec<usize>>,
    actuator_travel_mm: Vec<f64>,
    target_mm: f64,
    time_s: f64,
    /// Whether the circuit integrates the solenoids', motors' and lamps' L/R lag
    /// itself (standalone); off when a machine model outside owns the windings.
    coil_lag: bool,
    dirty: bool,
    solves: u64,
    unconverged: u64,
    failed: u64,
}

fn stamp(m: &mut DMatrix<f64>, a: usize, b: usize, g: f64) {
    if a > 0 {
        m[(a - 1, a - 1)] += g;
    }
    if b > 0 {
        m[(b - 1, b - 1)] += g;
    }
    if a > 0 && b > 0 {
        m[(a - 1, b - 1)] -= g;
        m[(b - 1, a - 1)] -= g;
    }
}

fn inject(rhs: &mut DVector<f64>, node: usize, i: f64) {
    if node > 0 {
        rhs[node - 1] += i;
    }
}

/// Whether a contactor in state `on` whose coil acts on `u` V runs its timer towards a
/// change: a picked-up one under its drop-out voltage, a released one at or over its
/// pick-up voltage (`step` runs the timer on this, `at_rest` asks it).
fn contactor_changing(on: bool, u: f64, pickup_v: f64, dropout_v: f64) -> bool {
    if on {
        u < dropout_v
    } else {
        u >= pickup_v
    }
}

fn volt(v: &DVector<f64>, node: usize) -> f64 {
    if node == 0 {
        0.0
    } else {
        v[node - 1]
    }
}

fn contact_closed(kind: ContactKind, actuated: bool) -> bool {
    match kind {
        ContactKind::NormallyOpen => actuated,
        ContactKind::NormallyClosed => !actuated,
    }
}

impl Circuit {
    /// Build a circuit in its rest state: supplies on, fuses intact,
    /// contactors released, every actuator at 0 mm, target at the centre
    /// (0 mm). The network is solved once.
    ///
    /// The netlist is expected to come from [`Netlist::parse`] (or a
    /// built-in), which guarantees node and actuator indices are in range.
    pub fn from_netlist(netlist: &Netlist) -> Circuit {
        let n = netlist.nodes.len() - 1;
        let omega = netlist.elements.iter().find_map(|e| match &e.kind {
            ElementKind::Supply(s) => match s.kind {
                SupplyKind::Ac { frequency_hz } => Some(2.0 * std::f64::consts::PI * frequency_hz),
                SupplyKind::Dc => None,
            },
            _ => None,
        });
        // Coil conductance: 1/R on DC, 1/|Z| = 1/sqrt(R² + (ωL)²) on AC.
        let coil_g = |r: f64, l: f64| match omega {
            None => 1.0 / r,
            Some(w) => 1.0 / (r * r + (w * l) * (w * l)).sqrt(),
        };
        let mut statics = Vec::new();
        let mut switches = Vec::new();
        let mut diodes = Vec::new();
        let mut sources = Vec::new();
        let mut rt = Vec::new();
        let mut actuator_buttons = vec![Vec::new(); netlist.actuators.len()];
        for (idx, e) in netlist.elements.iter().enumerate() {
            let r = match &e.kind {
                ElementKind::Supply(s) => {
                    sources.push(SourceRt {
                        plus: s.plus.0,
                        minus: s.minus.0,
                        g: 1.0 / s.internal_resistance_ohm,
                        v: s.voltage_v,
                        on: true,
                    });
                    ElemRt::Supply {
                        src: sources.len() - 1,
                    }
                }
                ElementKind::Fuse(f) => {
                    switches.push(Switch {
                        br: Branch {
                            a: f.from.0,
                            b: f.to.0,
                            g: 1.0 / f.resistance_ohm,
                        },
                        closed: true,
                    });
                    ElemRt::Fuse {
                        sw: switches.len() - 1,
                        rating_a: f.rating_a,
                        i2t_a2s: f.melting_i2t_a2s,
                        heat_a2s: 0.0,
                        blown: false,
                    }
                }
                ElementKind::Wire(w) => {
                    statics.push(Branch {
                        a: w.from.0,
                        b: w.to.0,
                        g: 1.0 / w.resistance_ohm,
                    });
                    ElemRt::Wire {
                        st: statics.len() - 1,
                    }
                }
                ElementKind::Button(b) => {
                    actuator_buttons[b.actuator].push(idx);
                    let contacts = b
                        .contacts
                        .iter()
                        .map(|c| {
                            switches.push(Switch {
                                br: Branch {
                                    a: c.contact.from.0,
                                    b: c.contact.to.0,
                                    g: 1.0 / c.contact.resistance_ohm,
                                },
                                closed: contact_closed(c.contact.kind, false),
                            });
                            (switches.len() - 1, c.at_mm, c.contact.kind)
                        })
                        .collect();
                    ElemRt::Button {
                        contacts,
                        sign: b.sign,
                        travel_mm: b.travel_mm,
                    }
                }
                ElementKind::Diode(d) => {
                    diodes.push(DiodeRt {
                        a: d.anode.0,
                        b: d.cathode.0,
                        g_on: 1.0 / d.on_resistance_ohm,
                        vf: d.forward_drop_v,
                        on: false,
                        fault: DiodeFault::None,
                    });
                    ElemRt::Diode { d: diodes.len() - 1 }
                }
                ElementKind::Contactor(c) => {
                    statics.push(Branch {
                        a: c.a1.0,
                        b: c.a2.0,
                        g: coil_g(c.coil_resistance_ohm, c.coil_inductance_h),
                    });
                    let coil = statics.len() - 1;
                    let coil_g = statics[coil].g;
                    let contacts = c
                        .contacts
                        .iter()
                        .map(|k| {
                            switches.push(Switch {
                                br: Branch {
                                    a: k.from.0,
                                    b: k.to.0,
                                    g: 1.0 / k.resistance_ohm,
                                },
                                closed: contact_closed(k.kind, false),
                            });
                            (switches.len() - 1, k.kind)
                        })
                        .collect();
                    ElemRt::Contactor {
                        coil,
                        pickup_v: c.pickup_fraction * c.rated_voltage_v,
                        dropout_v: c.dropout_fraction * c.rated_voltage_v,
                        pickup_delay_s: c.pickup_delay_s,
                        dropout_delay_s: c.dropout_delay_s,
                        on: false,
                        timer_s: 0.0,
                        contacts,
                        coil_g,
                        fault: ContactorFault::None,
                    }
                }
                ElementKind::Sensor(s) => {
                    let in_front = s.position_mm.abs() <= s.window_mm / 2.0;
                    switches.push(Switch {
                        br: Branch {
                            a: s.from.0,
                            b: s.to.0,
                            g: 1.0 / s.resistance_ohm,
                        },
                        closed: !in_front,
                    });
                    ElemRt::Sensor {
                        sw: switches.len() - 1,
                        position_mm: s.position_mm,
                        half_window_mm: s.window_mm / 2.0,
                        response_s: s.response_s,
                        pending: None,
                        fault: SensorFault::None,
                    }
                }
                ElementKind::Load(l) => {
                    let g = coil_g(l.resistance_ohm, l.inductance_h);
                    statics.push(Branch {
                        a: l.from.0,
                        b: l.to.0,
                        g,
                    });
                    ElemRt::Load {
                        st: statics.len() - 1,
                        tau_s: l.inductance_h / l.resistance_ohm,
                        current_a: 0.0,
                        emf_v: 0.0,
                        healthy_g: g,
                    }
                }
            };
            rt.push(r);
        }
        let mut g_base = DMatrix::zeros(n, n);
        for i in 0..n {
            g_base[(i, i)] = LEAK_CONDUCTANCE_S;
        }
        for b in &statics {
            stamp(&mut g_base, b.a, b.b, b.g);
        }
        let mut c = Circuit {
            netlist: netlist.clone(),
            work: g_base.clone(),
            g_base,
            rhs: DVector::zeros(n),
            v: DVector::zeros(n),
            statics,
            switches,
            diodes,
            sources,
            rt,
            actuator_buttons,
            actuator_travel_mm: vec![0.0; netlist.actuators.len()],
            target_mm: 0.0,
            time_s: 0.0,
            coil_lag: true,
            dirty: true,
            solves: 0,
            unconverged: 0,
            failed: 0,
        };
        c.settle();
        c
    }

    /// The netlist this circuit was built from.
    pub fn netlist(&self) -> &Netlist {
        &self.netlist
    }

    /// Simulated time, s (sum of the `dt_s` passed to [`Circuit::step`]).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Number of nodal solves so far (each diode iteration counts as one).
    pub fn solve_count(&self) -> u64 {
        self.solves
    }

    /// Solves whose diode states did not settle within the iteration limit
    /// (should stay 0; a non-zero value means an ill-posed diode network).
    pub fn unconverged_count(&self) -> u64 {
        self.unconverged
    }

    /// Solves that produced a non-finite voltage and were replaced by 0 V
    /// (should stay 0; reported rather than panicking).
    pub fn failed_solve_count(&self) -> u64 {
        self.failed
    }

    /// Look up an element by name.
    pub fn element(&self, name: &str) -> Option<ElementId> {
        self.netlist.element_index(name).map(ElementId)
    }

    /// Look up an actuator by name.
    pub fn actuator(&self, name: &str) -> Option<ActuatorId> {
        self.netlist.actuator_index(name).map(ActuatorId)
    }

    fn element_or_err(&self, name: &str) -> Result<ElementId, CircuitError> {
        self.element(name)
            .ok_or_else(|| CircuitError::UnknownElement(name.to_string()))
    }

    // ------------------------------------------------------------------ inputs

    /// Set an actuator's travel, mm (clamped to its range). A button's
    /// contacts switch at their `at_mm`; the Fig 7 lever presses the button
    /// with `sign = 1` for positive travel and the one with `sign = -1` for
    /// negative travel.
    /// A handle from another circuit (out of range) is ignored.
    pub fn set_actuator_travel(&mut self, id: ActuatorId, travel_mm: f64) {
        let Some(a) = self.netlist.actuators.get(id.0) else {
            return;
        };
        let t = if travel_mm.is_finite() {
            travel_mm.clamp(a.min_mm, a.max_mm)
        } else {
            0.0
        };
        self.actuator_travel_mm[id.0] = t;
        for &bi in &self.actuator_buttons[id.0] {
            if let ElemRt::Button {
                contacts,
                sign,
                travel_mm,
            } = &self.rt[bi]
            {
                let pressed = (sign * t).clamp(0.0, *travel_mm);
                for &(sw, at, kind) in contacts {
                    let closed = contact_closed(kind, pressed >= at - 1e-9);
                    if self.switches[sw].closed != closed {
                        self.switches[sw].closed = closed;
                        self.dirty = true;
                    }
                }
            }
        }
    }

    /// Set contact `k` (in the netlist's order) of button `id` directly, `true` =
    /// conducting: the contact states as a switch box outside the circuit reports them
    /// (the co-simulation's relay adapter, where the plungers belong to the machine).
    /// Returns false for a handle that is not a button or a `k` beyond its contacts.
    pub fn set_button_contact(&mut self, id: ElementId, k: usize, closed: bool) -> bool {
        let Some(ElemRt::Button { contacts, .. }) = self.rt.get(id.0) else {
            return false;
        };
        let Some(&(sw, _, _)) = contacts.get(k) else {
            return false;
        };
        if self.switches[sw].closed != closed {
            self.switches[sw].closed = closed;
            self.dirty = true;
        }
        true
    }

    /// Set photo sensor `id`'s output contact directly, `true` = conducting: the
    /// output of a sensor modelled outside the circuit (optics and response time on
    /// the machine side). Any pending response of the circuit's own sensor model is
    /// dropped. Returns false for a handle that is not a sensor.
    pub fn set_sensor_output(&mut self, id: ElementId, closed: bool) -> bool {
        let Some(ElemRt::Sensor { sw, pending, .. }) = self.rt.get_mut(id.0) else {
            return false;
        };
        *pending = None;
        let sw = *sw;
        if self.switches[sw].closed != closed {
            self.switches[sw].closed = closed;
            self.dirty = true;
        }
        true
    }

    /// Whether the circuit integrates the L/R lag of its solenoids, motors and lamps
    /// (on by default). Off, [`Circuit::current_a`] of such a load is the current the
    /// present solution drives through its resistance (or |Z| on AC): for a caller
    /// whose own winding model takes the voltage across the load (the co-simulation's
    /// machine). The network solve is the same either way.
    pub fn set_coil_lag(&mut self, on: bool) {
        self.coil_lag = on;
    }

    /// Set an actuator's travel by name, mm.
    pub fn set_actuator_travel_mm(&mut self, name: &str, travel_mm: f64) -> Result<(), CircuitError> {
        let id = self
            .actuator(name)
            .ok_or_else(|| CircuitError::UnknownActuator(name.to_string()))?;
        self.set_actuator_travel(id, travel_mm);
        Ok(())
    }

    /// Present travel of an actuator, mm.
    pub fn actuator_travel_mm(&self, id: ActuatorId) -> f64 {
        self.actuator_travel_mm.get(id.0).copied().unwrap_or(0.0)
    }

    /// Set the target ring position along the cylinder, mm from centre,
    /// + = left. Each photo sensor's contact follows after its response time.
    pub fn set_target_position_mm(&mut self, mm: f64) {
        self.target_mm = mm;
        for i in 0..self.rt.len() {
            if let ElemRt::Sensor {
                sw,
                position_mm,
                half_window_mm,
                response_s,
                pending,
                fault: SensorFault::None,
            } = &mut self.rt[i]
            {
                let want_closed = (mm - *position_mm).abs() > *half_window_mm;
                let sw = *sw;
                if want_closed == self.switches[sw].closed {
                    // Back where the contact already is: a blip shorter than
                    // the response time never reaches the output.
                    *pending = None;
                } else if *response_s <= 0.0 {
                    *pending = None;
                    self.switches[sw].closed = want_closed;
                    self.dirty = true;
                } else if pending.map(|p| p.0) != Some(want_closed) {
                    *pending = Some((want_closed, *response_s));
                }
            }
        }
    }

    /// Present target ring position, mm.
    pub fn target_position_mm(&self) -> f64 {
        self.target_mm
    }

    /// Switch one supply on or off.
    pub fn set_supply_by_id(&mut self, id: ElementId, on: bool) -> Result<(), CircuitError> {
        match self.rt.get(id.0) {
            Some(ElemRt::Supply { src }) => {
                let s = &mut self.sources[*src];
                if s.on != on {
                    s.on = on;
                    self.dirty = true;
                }
                Ok(())
            }
            _ => Err(CircuitError::WrongKind {
                name: self.name_of(id).to_string(),
                expected: "supply",
            }),
        }
    }

    /// Switch a supply on or off by name; `"all"` switches every supply.
    pub fn set_supply(&mut self, name: &str, on: bool) -> Result<(), CircuitError> {
        if name == "all" {
            self.set_all_supplies(on);
            return Ok(());
        }
        let id = self.element_or_err(name)?;
        self.set_supply_by_id(id, on)
    }

    /// Switch every supply on or off.
    pub fn set_all_supplies(&mut self, on: bool) {
        for s in &mut self.sources {
            if s.on != on {
                s.on = on;
                self.dirty = true;
            }
        }
    }

    /// Replace a blown fuse (it is intact and cold again).
    pub fn replace_fuse(&mut self, name: &str) -> Result<(), CircuitError> {
        let id = self.element_or_err(name)?;
        match &mut self.rt[id.0] {
            ElemRt::Fuse {
                sw, heat_a2s, blown, ..
            } => {
                *heat_a2s = 0.0;
                *blown = false;
                self.switches[*sw].closed = true;
                self.dirty = true;
                Ok(())
            }
            _ => Err(CircuitError::WrongKind {
                name: name.to_string(),
                expected: "fuse",
            }),
        }
    }

    /// Change a supply's voltage, V (rms on AC): a faulty or sagging supply.
    pub fn set_supply_voltage(&mut self, id: ElementId, voltage_v: f64) -> Result<(), CircuitError> {
        match self.rt.get(id.0) {
            Some(ElemRt::Supply { src }) => {
                let s = &mut self.sources[*src];
                let v = if voltage_v.is_finite() {
                    voltage_v.max(0.0)
                } else {
                    0.0
                };
                if s.v != v {
                    s.v = v;
                    self.dirty = true;
                }
                Ok(())
            }
            _ => Err(CircuitError::WrongKind {
                name: self.name_of(id).to_string(),
                expected: "supply",
            }),
        }
    }

    /// Open (`resistance_ohm` = ∞) or short (a small resistance) a solenoid, motor or
    /// lamp, or give it back its own: the wiring's view of a coil fault of the machine
    /// (an open coil draws nothing; a shorted one draws what the wiring and the fuse
    /// let through). `None` restores the netlist's value.
    pub fn set_load_resistance(
        &mut self,
        id: ElementId,
        resistance_ohm: Option<f64>,
    ) -> Result<(), CircuitError> {
        let name = self.name_of(id).to_string();
        let Some(&ElemRt::Load { st, healthy_g, .. }) = self.rt.get(id.0) else {
            return Err(CircuitError::WrongKind {
                name,
                expected: "solenoid, motor or lamp",
            });
        };
        let healthy = healthy_g;
        let g = match resistance_ohm {
            None => healthy,
            Some(r) if r.is_infinite() => 0.0,
            Some(r) if r > 0.0 && r.is_finite() => 1.0 / r,
            Some(_) => return Ok(()),
        };
        if self.statics[st].g != g {
            self.statics[st].g = g;
            self.rebuild_base();
        }
        Ok(())
    }

    /// Blow a fuse now (a fault: it stays open until [`Circuit::replace_fuse`]).
    pub fn blow_fuse(&mut self, id: ElementId) -> Result<(), CircuitError> {
        let name = self.name_of(id).to_string();
        match self.rt.get_mut(id.0) {
            Some(ElemRt::Fuse { sw, blown, .. }) => {
                *blown = true;
                let sw = *sw;
                if self.switches[sw].closed {
                    self.switches[sw].closed = false;
                    self.dirty = true;
                }
                Ok(())
            }
            _ => Err(CircuitError::WrongKind {
                name,
                expected: "fuse",
            }),
        }
    }

    /// Set a motor's armature: its resistance, Ω, and its back-EMF, V (k·ω, opposing
    /// the current). A circuit run alone keeps the netlist's resistance (the motor's
    /// running equivalent) and no EMF; a co-simulation that owns the motor's mechanics
    /// sets the vehicle's armature resistance once and the EMF of the present speed
    /// every tick, so the fuse and the supply carry the motor's true current, inrush
    /// at standstill included. A non-finite value or a resistance ≤ 0 leaves that
    /// part unchanged.
    pub fn set_motor_armature(
        &mut self,
        id: ElementId,
        resistance_ohm: f64,
        emf_v: f64,
    ) -> Result<(), CircuitError> {
        let is_motor = matches!(
            self.netlist.elements.get(id.0).map(|e| &e.kind),
            Some(ElementKind::Load(l)) if l.kind == LoadKind::Motor
        );
        let Some(ElemRt::Load { st, emf_v: e, .. }) = self.rt.get_mut(id.0).filter(|_| is_motor) else {
            return Err(CircuitError::WrongKind {
                name: self.name_of(id).to_string(),
                expected: "motor",
            });
        };
        let st = *st;
        if emf_v.is_finite() && *e != emf_v {
            *e = emf_v;
            self.dirty = true;
        }
        if resistance_ohm.is_finite() && resistance_ohm > 0.0 {
            let g = 1.0 / resistance_ohm;
            if self.statics[st].g != g {
                self.statics[st].g = g;
                self.rebuild_base();
            }
        }
        Ok(())
    }

    /// Inject (or clear, with [`DiodeFault::None`]) a diode fault.
    pub fn set_diode_fault(&mut self, id: ElementId, f: DiodeFault) -> Result<(), CircuitError> {
        let name = self.name_of(id).to_string();
        let Some(ElemRt::Diode { d }) = self.rt.get(id.0) else {
            return Err(CircuitError::WrongKind {
                name,
                expected: "diode",
            });
        };
        let d = &mut self.diodes[*d];
        d.fault = f;
        d.on = false;
        self.dirty = true;
        Ok(())
    }

    /// Inject (or clear, with [`ContactorFault::None`]) a contactor fault.
    /// `Welded` actuates the contacts at once; the coil faults change the
    /// coil's conductance; the stuck-armature faults freeze the state from
    /// now on.
    pub fn set_contactor_fault(&mut self, id: ElementId, f: ContactorFault) -> Result<(), CircuitError> {
        let name = self.name_of(id).to_string();
        let Some(ElemRt::Contactor {
            coil,
            coil_g,
            fault,
            on,
            timer_s,
            contacts,
            ..
        }) = self.rt.get_mut(id.0)
        else {
            return Err(CircuitError::WrongKind {
                name,
                expected: "contactor",
            });
        };
        *fault = f;
        let g = match f {
            ContactorFault::CoilOpen => 0.0,
            ContactorFault::CoilShort => 1.0 / SHORTED_COIL_RESISTANCE_OHM,
            _ => *coil_g,
        };
        if f == ContactorFault::Welded && !*on {
            *on = true;
            *timer_s = 0.0;
            for &(sw, kind) in contacts.iter() {
                self.switches[sw].closed = contact_closed(kind, true);
            }
        }
        let coil = *coil;
        if self.statics[coil].g != g {
            self.statics[coil].g = g;
            self.rebuild_base();
        }
        self.dirty = true;
        Ok(())
    }

    /// Inject (or clear, with [`SensorFault::None`]) a photo sensor fault.
    /// Clearing it makes the contact follow the present target at once.
    pub fn set_sensor_fault(&mut self, id: ElementId, f: SensorFault) -> Result<(), CircuitError> {
        let name = self.name_of(id).to_string();
        let target = self.target_mm;
        let Some(ElemRt::Sensor {
            sw,
            position_mm,
            half_window_mm,
            pending,
            fault,
            ..
        }) = self.rt.get_mut(id.0)
        else {
            return Err(CircuitError::WrongKind {
                name,
                expected: "sensor",
            });
        };
        *fault = f;
        *pending = None;
        let closed = match f {
            SensorFault::StuckOpen => false,
            SensorFault::StuckClosed => true,
            SensorFault::None => (target - *position_mm).abs() > *half_window_mm,
        };
        if self.switches[*sw].closed != closed {
            self.switches[*sw].closed = closed;
            self.dirty = true;
        }
        Ok(())
    }

    fn rebuild_base(&mut self) {
        self.g_base.fill(0.0);
        for i in 0..self.g_base.nrows() {
            self.g_base[(i, i)] = LEAK_CONDUCTANCE_S;
        }
        for b in &self.statics {
            stamp(&mut self.g_base, b.a, b.b, b.g);
        }
        self.dirty = true;
    }

    // ------------------------------------------------------------------ time

    /// Re-solve the network now if a discrete state changed since the last
    /// solve. Called by [`Circuit::step`]; call it after changing inputs to
    /// read outputs at the present instant.
    pub fn settle(&mut self) {
        if self.dirty {
            self.solve();
        }
    }

    /// Advance by `dt_s` seconds. The present solution is taken to hold over
    /// the step: fuses heat, coil currents follow their L/R lag, contactor and
    /// sensor timers run; contacts that complete their transition switch at
    /// the end of the step and the network is re-solved if anything changed.
    /// A non-positive or non-finite `dt_s` does nothing.
    pub fn step(&mut self, dt_s: f64) {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return;
        }
        self.settle();
        for i in 0..self.rt.len() {
            match &mut self.rt[i] {
                ElemRt::Fuse {
                    sw,
                    rating_a,
                    i2t_a2s,
                    heat_a2s,
                    blown,
                } if !*blown => {
                    let b = self.switches[*sw].br;
                    let cur = b.g * (volt(&self.v, b.a) - volt(&self.v, b.b));
                    *heat_a2s = (*heat_a2s + (cur * cur - *rating_a * *rating_a) * dt_s).max(0.0);
                    if *heat_a2s >= *i2t_a2s {
                        *blown = true;
                        self.switches[*sw].closed = false;
                        self.dirty = true;
                    }
                }
                ElemRt::Load {
                    st,
                    tau_s,
                    current_a,
                    emf_v,
                    ..
                } if *tau_s > 0.0 && self.coil_lag => {
                    // Exact for a constant steady-state current over the step.
                    let b = self.statics[*st];
                    let target = b.g * (volt(&self.v, b.a) - volt(&self.v, b.b) - *emf_v);
                    *current_a += (target - *current_a) * (1.0 - (-dt_s / *tau_s).exp());
                }
                ElemRt::Contactor {
                    coil,
                    pickup_v,
                    dropout_v,
                    pickup_delay_s,
                    dropout_delay_s,
                    on,
                    timer_s,
                    contacts,
                    fault,
                    ..
                } => {
                    if fault.holds(*on) {
                        *timer_s = 0.0;
                        continue;
                    }
                    let b = self.statics[*coil];
                    let u = fault.effective_coil_v(volt(&self.v, b.a) - volt(&self.v, b.b));
                    let delay = if *on { *dropout_delay_s } else { *pickup_delay_s };
                    if contactor_changing(*on, u, *pickup_v, *dropout_v) {
                        *timer_s += dt_s;
                        if *timer_s >= delay - TIME_EPS_S {
                            *on = !*on;
                            *timer_s = 0.0;
                            for &(sw, kind) in contacts.iter() {
                                self.switches[sw].closed = contact_closed(kind, *on);
                            }
                            self.dirty = true;
                        }
                    } else {
                        *timer_s = 0.0;
                    }
                }
                ElemRt::Sensor { sw, pending, .. } => {
                    if let Some((state, left)) = pending {
                        *left -= dt_s;
                        if *left <= TIME_EPS_S {
                            self.switches[*sw].closed = *state;
                            *pending = None;
                            self.dirty = true;
                        }
                    }
                }
                _ => {}
            }
        }
        self.time_s += dt_s;
        self.settle();
    }

    /// True when the circuit is at rest: a [`Circuit::step`] with its inputs as they
    /// are (contacts, supplies, faults, motor EMF unchanged) changes no state but the
    /// clock ([`Circuit::time_s`]), so its solution, its currents and its contacts
    /// stay as they are for any number of further steps. Exactly when all of these
    /// hold:
    /// - the network is solved for the present contacts (nothing pending a re-solve);
    /// - every contactor's timer is idle (0) and its coil voltage keeps it where it
    ///   is (released: below pick-up; held: at or above drop-out), or a fault blocks
    ///   it (welded, won't pick up / drop out);
    /// - no photo sensor of the circuit's own model has a response pending;
    /// - every intact fuse is cold (heat 0) and carries at most its rating, so it
    ///   stays cold (above the rating it heats; warm below it, it cools: both change
    ///   the state a later overload starts from);
    /// - with the coil lag on ([`Circuit::set_coil_lag`]), every lagged load's current
    ///   equals its steady state exactly (off, as in the co-simulation, there is no
    ///   lag state).
    ///
    /// This is what the controller interface's skip rule (`sbs_control::Controller::quiet`)
    /// needs of the relay circuits: the relay controller in `sbs-sim` is quiet when both
    /// its circuits are at rest.
    pub fn at_rest(&self) -> bool {
        if self.dirty {
            return false;
        }
        self.rt.iter().all(|r| match r {
            ElemRt::Fuse {
                sw,
                rating_a,
                heat_a2s,
                blown,
                ..
            } => {
                let cur = self.branch_current(self.switches[*sw].br);
                *blown || (*heat_a2s == 0.0 && cur * cur <= *rating_a * *rating_a)
            }
            ElemRt::Load {
                st,
                tau_s,
                current_a,
                emf_v,
                ..
            } => {
                if !(*tau_s > 0.0 && self.coil_lag) {
                    return true;
                }
                let b = self.statics[*st];
                let target = b.g * (volt(&self.v, b.a) - volt(&self.v, b.b) - *emf_v);
                *current_a == target
            }
            ElemRt::Contactor {
                coil,
                pickup_v,
                dropout_v,
                on,
                timer_s,
                fault,
                ..
            } => {
                if *timer_s != 0.0 {
                    return false;
                }
                if fault.holds(*on) {
                    return true;
                }
                let b = self.statics[*coil];
                let u = fault.effective_coil_v(volt(&self.v, b.a) - volt(&self.v, b.b));
                // the condition that would run the timer (`step`)
                !contactor_changing(*on, u, *pickup_v, *dropout_v)
            }
            ElemRt::Sensor { pending, .. } => pending.is_none(),
            _ => true,
        })
    }

    fn solve(&mut self) {
        let max_iter = 2 * self.diodes.len() + 4;
        let mut converged = false;
        for _ in 0..max_iter {
            self.work.copy_from(&self.g_base);
            self.rhs.fill(0.0);
            for s in &self.switches {
                if s.closed {
                    stamp(&mut self.work, s.br.a, s.br.b, s.br.g);
                }
            }
            for s in &self.sources {
                if s.on {
                    stamp(&mut self.work, s.plus, s.minus, s.g);
                    inject(&mut self.rhs, s.plus, s.g * s.v);
                    inject(&mut self.rhs, s.minus, -s.g * s.v);
                }
            }
            // a load's series EMF e: i = g·(v_a − v_b − e), the Norton source g·e
            for r in &self.rt {
                if let ElemRt::Load { st, emf_v, .. } = r {
                    if *emf_v != 0.0 {
                        let b = self.statics[*st];
                        inject(&mut self.rhs, b.a, b.g * emf_v);
                        inject(&mut self.rhs, b.b, -b.g * emf_v);
                    }
                }
            }
            for d in &self.diodes {
                match d.fault {
                    DiodeFault::Open => {}
                    // a short: the on-resistance both ways, no junction drop
                    DiodeFault::Short => stamp(&mut self.work, d.a, d.b, d.g_on),
                    DiodeFault::None if d.on => {
                        stamp(&mut self.work, d.a, d.b, d.g_on);
                        inject(&mut self.rhs, d.a, d.g_on * d.vf);
                        inject(&mut self.rhs, d.b, -d.g_on * d.vf);
                    }
                    DiodeFault::None => {}
                }
            }
            self.solves += 1;
            self.v.copy_from(&self.rhs);
            let ok = self.work.clone().lu().solve_mut(&mut self.v);
            if !ok || self.v.iter().any(|x| !x.is_finite()) {
                self.failed += 1;
                self.v.fill(0.0);
                converged = true;
                break;
            }
            let mut changed = false;
            let v = &self.v;
            for d in self.diodes.iter_mut().filter(|d| d.fault == DiodeFault::None) {
                let vd = volt(v, d.a) - volt(v, d.b);
                if d.on {
                    if d.g_on * (vd - d.vf) < -DIODE_CURRENT_EPS_A {
                        d.on = false;
                        changed = true;
                    }
                } else if vd > d.vf + DIODE_VOLTAGE_EPS_V {
                    d.on = true;
                    changed = true;
                }
            }
            if !changed {
                converged = true;
                break;
            }
        }
        if !converged {
            self.unconverged += 1;
        }
        self.dirty = false;
    }

    // ------------------------------------------------------------------ outputs

    fn name_of(&self, id: ElementId) -> &str {
        self.netlist.elements.get(id.0).map_or("?", |e| e.name.as_str())
    }

    fn branch_current(&self, b: Branch) -> f64 {
        b.g * (volt(&self.v, b.a) - volt(&self.v, b.b))
    }

    /// Current through an element, A, in its from→to (anode→cathode,
    /// A1→A2) direction; for a supply, the current it delivers out of its
    /// plus terminal; for a contactor, its coil current; for a solenoid,
    /// motor or lamp with inductance, the lagged coil current. `None` for a
    /// button (it has several contacts) or an unknown handle.
    pub fn current_a(&self, id: ElementId) -> Option<f64> {
        Some(match self.rt.get(id.0)? {
            ElemRt::Supply { src } => {
                let s = self.sources[*src];
                if s.on {
                    s.g * (s.v - (volt(&self.v, s.plus) - volt(&self.v, s.minus)))
                } else {
                    0.0
                }
            }
            ElemRt::Fuse { sw, .. } => {
                let s = self.switches[*sw];
                if s.closed {
                    self.branch_current(s.br)
                } else {
                    0.0
                }
            }
            ElemRt::Wire { st } => self.branch_current(self.statics[*st]),
            ElemRt::Button { .. } => return None,
            ElemRt::Diode { d } => {
                let d = self.diodes[*d];
                if d.on {
                    d.g_on * (volt(&self.v, d.a) - volt(&self.v, d.b) - d.vf)
                } else {
                    0.0
                }
            }
            ElemRt::Contactor { coil, .. } => self.branch_current(self.statics[*coil]),
            ElemRt::Sensor { sw, .. } => {
                let s = self.switches[*sw];
                if s.closed {
                    self.branch_current(s.br)
                } else {
                    0.0
                }
            }
            ElemRt::Load {
                st,
                tau_s,
                current_a,
                emf_v,
                ..
            } => {
                if *tau_s > 0.0 && self.coil_lag {
                    *current_a
                } else {
                    self.branch_current(self.statics[*st]) - self.statics[*st].g * emf_v
                }
            }
        })
    }

    /// Coil current by name, A (contactor coil, solenoid, motor, lamp);
    /// `None` for an unknown name or an element that has no coil.
    pub fn coil_current_a(&self, name: &str) -> Option<f64> {
        let id = self.element(name)?;
        if self.is_coil_like(id) {
            self.current_a(id)
        } else {
            None
        }
    }

    /// True for elements whose current is a CSV output: contactor coils,
    /// solenoids, motors, lamps.
    pub fn is_coil_like(&self, id: ElementId) -> bool {
        matches!(
            self.rt.get(id.0),
            Some(ElemRt::Contactor { .. } | ElemRt::Load { .. })
        )
    }

    /// True when the element is a contactor.
    pub fn is_contactor(&self, id: ElementId) -> bool {
        matches!(self.rt.get(id.0), Some(ElemRt::Contactor { .. }))
    }

    /// True when the element is a fuse.
    pub fn is_fuse(&self, id: ElementId) -> bool {
        matches!(self.rt.get(id.0), Some(ElemRt::Fuse { .. }))
    }

    /// Whether a contactor has picked up (its contacts are actuated).
    pub fn contactor_on_by_id(&self, id: ElementId) -> bool {
        matches!(self.rt.get(id.0), Some(ElemRt::Contactor { on: true, .. }))
    }

    /// Whether the contactor called `name` has picked up.
    pub fn contactor_on(&self, name: &str) -> Result<bool, CircuitError> {
        let id = self.element_or_err(name)?;
        if self.is_contactor(id) {
            Ok(self.contactor_on_by_id(id))
        } else {
            Err(CircuitError::WrongKind {
                name: name.to_string(),
                expected: "contactor",
            })
        }
    }

    /// Whether a fuse has blown.
    pub fn fuse_blown_by_id(&self, id: ElementId) -> bool {
        matches!(self.rt.get(id.0), Some(ElemRt::Fuse { blown: true, .. }))
    }

    /// Whether the fuse called `name` has blown.
    pub fn fuse_blown(&self, name: &str) -> Result<bool, CircuitError> {
        let id = self.element_or_err(name)?;
        if self.is_fuse(id) {
            Ok(self.fuse_blown_by_id(id))
        } else {
            Err(CircuitError::WrongKind {
                name: name.to_string(),
                expected: "fuse",
            })
        }
    }

    /// State of a contact: `"b1.1-2"`, `"C1.13-14"` (element `.` label), or
    /// a sensor's name (`"P3"`). `Some(true)` when closed.
    pub fn contact_closed(&self, name: &str) -> Option<bool> {
        let (elem, label) = match name.split_once('.') {
            Some((e, l)) => (e, Some(l)),
            None => (name, None),
        };
        let id = self.element(elem)?;
        let e = &self.netlist.elements[id.0];
        match (&self.rt[id.0], label, &e.kind) {
            (ElemRt::Sensor { sw, .. }, None, _) => Some(self.switches[*sw].closed),
            (ElemRt::Button { contacts, .. }, Some(l), ElementKind::Button(b)) => {
                let k = b.contacts.iter().position(|c| c.contact.label == l)?;
                Some(self.switches[contacts[k].0].closed)
            }
            (ElemRt::Contactor { contacts, .. }, Some(l), ElementKind::Contactor(c)) => {
                let k = c.contacts.iter().position(|c| c.label == l)?;
                Some(self.switches[contacts[k].0].closed)
            }
            _ => None,
        }
    }

    /// Voltage of a node against ground, V (rms on AC).
    pub fn node_voltage_v(&self, node: &str) -> Option<f64> {
        let i = self.netlist.nodes.iter().position(|n| n == node)?;
        Some(volt(&self.v, i))
    }

    /// Voltage of a node by its index in [`Netlist::nodes`], V (0 for an
    /// index out of range). The allocation-free form of
    /// [`Circuit::node_voltage_v`] for hot loops.
    pub fn node_voltage(&self, node: NodeId) -> f64 {
        if node.0 < self.netlist.nodes.len() {
            volt(&self.v, node.0)
        } else {
            0.0
        }
    }

    /// Voltage across a two-terminal element, V: from − to (plus − minus for
    /// a supply, anode − cathode for a diode, A1 − A2 for a contactor's
    /// coil). `None` for a button or an unknown handle.
    pub fn element_voltage_v(&self, id: ElementId) -> Option<f64> {
        let (a, b) = match &self.netlist.elements.get(id.0)?.kind {
            ElementKind::Supply(x) => (x.plus, x.minus),
            ElementKind::Fuse(x) => (x.from, x.to),
            ElementKind::Wire(x) => (x.from, x.to),
            ElementKind::Button(_) => return None,
            ElementKind::Diode(x) => (x.anode, x.cathode),
            ElementKind::Contactor(x) => (x.a1, x.a2),
            ElementKind::Sensor(x) => (x.from, x.to),
            ElementKind::Load(x) => (x.from, x.to),
        };
        Some(volt(&self.v, a.0) - volt(&self.v, b.0))
    }

    /// What drives a load: the rest of the network at its terminals as a Thévenin
    /// source, linearised at the last solve (each diode as it conducts there): its
    /// open-circuit voltage from → to, V, and its resistance, Ω. A co-simulation whose
    /// load moves within a tick (a motor's back-EMF) takes its current from these
    /// rather than from the terminal voltage of the tick's start. The resistance is
    /// the driving-point resistance at the terminals (one more solve of the last
    /// matrix, a unit current in) with the load's own conductance taken out of it.
    /// `None` for an element that is not a load, after a failed solve, or when only
    /// the leak conductances ([`LEAK_CONDUCTANCE_S`]) reach the load, less than
    /// 1 µS: an open circuit.
    pub fn thevenin_at(&self, id: ElementId) -> Option<(f64, f64)> {
        let Some(ElemRt::Load { st, emf_v, .. }) = self.rt.get(id.0) else {
            return None;
        };
        let b = self.statics[*st];
        let mut x = DVector::zeros(self.v.len());
        inject(&mut x, b.a, 1.0);
        inject(&mut x, b.b, -1.0);
        if !self.work.clone().lu().solve_mut(&mut x) {
            return None;
        }
        // the load in parallel with the rest: 1/R_dp = g_load + g_th
        let g_th = 1.0 / (volt(&x, b.a) - volt(&x, b.b)) - b.g;
        // a NaN is an open circuit too
        if g_th.is_nan() || g_th < 1e-6 {
            return None;
        }
        let r_th = 1.0 / g_th;
        let v_term = volt(&self.v, b.a) - volt(&self.v, b.b);
        let i = b.g * (v_term - emf_v);
        Some((v_term + r_th * i, r_th))
    }

    /// Element ids in netlist order.
    pub fn element_ids(&self) -> impl Iterator<Item = ElementId> {
        (0..self.rt.len()).map(ElementId)
    }

    /// Name of an element.
    pub fn element_name(&self, id: ElementId) -> &str {
        self.name_of(id)
    }

    /// Short kind word of an element (`supply`, `fuse`, `wire`, `button`,
    /// `diode`, `contactor`, `sensor`, `solenoid`, `motor`, `lamp`).
    pub fn element_kind(&self, id: ElementId) -> &'static str {
        match &self.netlist.elements[id.0].kind {
            ElementKind::Supply(_) => "supply",
            ElementKind::Fuse(_) => "fuse",
            ElementKind::Wire(_) => "wire",
            ElementKind::Button(_) => "button",
            ElementKind::Diode(_) => "diode",
            ElementKind::Contactor(_) => "contactor",
            ElementKind::Sensor(_) => "sensor",
            ElementKind::Load(l) => match l.kind {
                LoadKind::Solenoid => "solenoid",
                LoadKind::Motor => "motor",
                LoadKind::Lamp => "lamp",
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig5() -> Circuit {
        let n = crate::builtin::load("fig5-dc").unwrap().unwrap();
        Circuit::from_netlist(&n)
    }

    #[test]
    fn the_thevenin_source_at_the_motor_gives_the_current_of_a_full_solve_at_any_emf() {
        // Fig 8 with b1 pressed: M fed through the supply, the fuse and d1 (the shut-off
        // solenoids beside it, S-A beside d1). The source the rest of the network is at
        // M's terminals, found from one solve, must give the current that full solves
        // find at other back-EMFs: i = (V_th − e)/(R_a + R_th), the network being linear
        // while its diodes keep their states.
        let n = crate::builtin::load("fig8-auxiliary").unwrap().unwrap();
        let mut c = Circuit::from_netlist(&n);
        c.set_coil_lag(false);
        let m = c.element("M").unwrap();
        let b1 = c.element("b1").unwrap();
        c.set_button_contact(b1, 0, true);
        let r_a = 0.5;
        c.set_motor_armature(m, r_a, 5.0).unwrap();
        c.settle();
        let (v_th, r_th) = c.thevenin_at(m).expect("fed");
        assert!(v_th > 20.0 && v_th < 24.0, "{v_th} V");
        assert!(r_th > 0.02 && r_th < 0.2, "{r_th} Ω");
        for emf in [0.0, 5.0, 12.0, 18.0] {
            c.set_motor_armature(m, r_a, emf).unwrap();
            c.settle();
            let i = c.current_a(m).unwrap();
            let predicted = (v_th - emf) / (r_a + r_th);
            assert!(
                (i - predicted).abs() < 1e-9 * (1.0 + i.abs()),
                "at {emf} V: {i} A against {predicted}"
            );
        }
        // Released with the rotor turning: d1 and d2 block, the motor is a generator
        // across V1 and V2 (18 Ω each): no source voltage behind 9 Ω.
        c.set_button_contact(b1, 0, false);
        c.set_motor_armature(m, r_a, 15.0).unwrap();
        c.settle();
        let (v_th, r_th) = c.thevenin_at(m).expect("the solenoids load it");
        assert!(v_th.abs() < 1e-6, "{v_th} V");
        assert!((r_th - 9.0).abs() < 1e-6, "{r_th} Ω");
        assert!(c.current_a(m).unwrap() < -1.0);
        // S-A now: b1 open and d1 blocking leave its node to the leak conductances, an
        // open circuit; and only a load has a source (not a button, not a fuse).
        let sa = c.element("SA").unwrap();
        assert!(c.thevenin_at(sa).is_none());
        assert!(c.thevenin_at(b1).is_none());
        let fuse = c.element("e").unwrap();
        assert!(c.thevenin_at(fuse).is_none());
    }

    /// Step 1 ms at a time until S-A sees a voltage (C1 picked up, L1→T1 closed);
    /// returns that voltage.
    fn until_sa_fed(c: &mut Circuit) -> f64 {
        let sa = c.element("SA").unwrap();
        for _ in 0..50 {
            c.step(1e-3);
            let v = c.element_voltage_v(sa).unwrap();
            if v > 1.0 {
                return v;
            }
        }
        panic!("S-A never fed");
    }

    #[test]
    fn contacts_set_from_outside_drive_the_network_as_the_plunger_would() {
        // b1 pressed fully by its plunger, and b1's contacts set directly to the
        // same states (1-2 open, 3-4 closed), give the same S-A voltage
        let mut by_plunger = fig5();
        let b1 = by_plunger.actuator("b1").unwrap();
        by_plunger.set_actuator_travel(b1, 10.0);
        let v_plunger = until_sa_fed(&mut by_plunger);
        let mut direct = fig5();
        let b1e = direct.element("b1").unwrap();
        assert!(direct.set_button_contact(b1e, 0, false));
        assert!(direct.set_button_contact(b1e, 1, true));
        assert!(!direct.set_button_contact(b1e, 2, true), "b1 has two contacts");
        let v = until_sa_fed(&mut direct);
        assert!(v > 23.0, "{v}");
        assert_eq!(v_plunger, v);
        assert_eq!(direct.contact_closed("b1.3-4"), Some(true));
        // a sensor's output set from outside: P1 opened cuts S-A
        let (p1, sa) = (direct.element("P1").unwrap(), direct.element("SA").unwrap());
        assert!(direct.set_sensor_output(p1, false));
        assert!(!direct.set_sensor_output(sa, false), "SA is not a sensor");
        direct.settle();
        assert!(direct.element_voltage_v(sa).unwrap().abs() < 1e-6);
    }

    /// Every observable of the circuit: each element's voltage and current, each
    /// contactor's state.
    fn observables(c: &Circuit) -> Vec<(Option<f64>, Option<f64>, bool)> {
        c.element_ids()
            .map(|id| (c.element_voltage_v(id), c.current_a(id), c.contactor_on_by_id(id)))
            .collect()
    }

    #[test]
    fn a_circuit_at_rest_keeps_every_voltage_current_and_contact_and_one_in_transition_is_not_at_rest() {
        let mut c = fig5();
        c.set_coil_lag(false);
        assert!(c.at_rest(), "built at rest: nothing pressed, C1 released");
        // b1 pressed: C1's coil sees the supply, its pick-up timer runs
        let b1 = c.actuator("b1").unwrap();
        c.set_actuator_travel(b1, 10.0);
        assert!(!c.at_rest(), "a contact changed: the network is not solved yet");
        c.settle();
        assert!(!c.at_rest(), "C1's pick-up is pending");
        let mut ticks = 0;
        while !c.at_rest() {
            c.step(1e-3);
            ticks += 1;
            assert!(ticks < 100, "never at rest");
        }
        // at rest only once C1 has picked up (its 10–20 ms delay), with S-A fed
        assert!(c.contactor_on("C1").unwrap());
        assert!(ticks > 5, "{ticks}");
        let sa = c.element("SA").unwrap();
        assert!(c.element_voltage_v(sa).unwrap() > 20.0);
        // held at rest: 1000 further ticks change nothing a reader sees
        let before = observables(&c);
        for _ in 0..1000 {
            c.step(1e-3);
            assert!(c.at_rest());
        }
        assert_eq!(observables(&c), before);
        // with the coil lag on, the lagged S-A current is still rising: not at rest
        let mut lagged = fig5();
        lagged.set_actuator_travel(b1, 10.0);
        until_sa_fed(&mut lagged);
        lagged.step(1e-3);
        assert!(!lagged.at_rest(), "S-A's current still follows its L/R lag");
    }

    #[test]
    fn without_its_own_lag_a_coil_reads_the_solved_current() {
        let (mut bare, mut lagged) = (fig5(), fig5());
        bare.set_coil_lag(false);
        let b1 = bare.actuator("b1").unwrap();
        bare.set_actuator_travel(b1, 10.0);
        lagged.set_actuator_travel(b1, 10.0);
        let v = until_sa_fed(&mut bare);
        assert_eq!(until_sa_fed(&mut lagged), v);
        let sa = bare.element("SA").unwrap();
        // without the lag: V/R at once (18 Ω)
        assert!((bare.current_a(sa).unwrap() - v / 18.0).abs() < 1e-12);
        // with it: the current starts from 0 in the step after the voltage appeared
        // and follows V/R·(1 − e^(−t/τ)), τ = 0.18 H / 18 Ω = 10 ms
        for k in 1..=5 {
            lagged.step(1e-3);
            let i = lagged.current_a(sa).unwrap();
            let want = v / 18.0 * (1.0 - (-(k as f64) * 0.1).exp());
            assert!((i - want).abs() < 1e-9, "k = {k}: {i} vs {want}");
        }
    }

    /// A diode (Vf 0.7 V, Ron 0.1 Ω) in series with a 10 Ω lamp on 24 V (0.01 Ω
    /// inside), both ways round: healthy it passes (24 − Vf)/(10.11 Ω) forward and
    /// nothing reversed; open, nothing either way; shorted, 24 V/10.11 Ω both ways.
    #[test]
    fn a_diode_fault_opens_or_shorts_the_junction_both_ways() {
        let net = |anode: &str, cathode: &str| {
            format!(
                r#"
[circuit]
name = "diode-fault"
ground = "0"
nodes = ["0", "v", "k"]
[[supply]]
name = "V"
plus = "v"
minus = "0"
voltage_v = 24.0
internal_resistance_ohm = 0.01
[[diode]]
name = "d"
anode = "{anode}"
cathode = "{cathode}"
forward_drop_v = 0.7
on_resistance_ohm = 0.1
[[lamp]]
name = "L"
from = "k"
to = "0"
resistance_ohm = 10.0
"#
            )
        };
        for (forward, anode, cathode) in [(true, "v", "k"), (false, "k", "v")] {
            let n = Netlist::parse(&net(anode, cathode), "diode-fault.toml").unwrap();
            let mut c = Circuit::from_netlist(&n);
            c.set_coil_lag(false);
            let (d, lamp) = (c.element("d").unwrap(), c.element("L").unwrap());
            let current = |c: &mut Circuit| {
                c.settle();
                c.current_a(lamp).unwrap()
            };
            let healthy = if forward { (24.0 - 0.7) / 10.11 } else { 0.0 };
            assert!((current(&mut c) - healthy).abs() < 1e-3, "forward {forward}");
            c.set_diode_fault(d, DiodeFault::Open).unwrap();
            assert!(current(&mut c).abs() < 1e-3, "open, forward {forward}");
            c.set_diode_fault(d, DiodeFault::Short).unwrap();
            assert!(
                (current(&mut c) - 24.0 / 10.11).abs() < 1e-3,
                "short, forward {forward}"
            );
            c.set_diode_fault(d, DiodeFault::None).unwrap();
            assert!(
                (current(&mut c) - healthy).abs() < 1e-3,
                "cleared, forward {forward}"
            );
            assert!(
                c.set_diode_fault(lamp, DiodeFault::Open).is_err(),
                "a lamp is no diode"
            );
        }
        assert_eq!(DiodeFault::parse("short"), Some(DiodeFault::Short));
        assert_eq!(DiodeFault::parse(DiodeFault::Open.name()), Some(DiodeFault::Open));
    }

    /// A motor with back-EMF e on a supply V (internal resistance Rs) through a fuse
    /// (cold resistance Rf): i = (V − e)/(Rs + Rf + Ra), closed form; with e above the
    /// supply the current reverses (the motor feeds back) and the terminal voltage is
    /// e − i·Ra.
    #[test]
    fn a_motor_with_back_emf_draws_the_closed_form_current() {
        let text = r#"
[circuit]
name = "motor-emf"
ground = "0"
nodes = ["0", "v", "m"]
[[supply]]
name = "V"
plus = "v"
minus = "0"
voltage_v = 24.0
internal_resistance_ohm = 0.02
[[fuse]]
name = "e"
from = "v"
to = "m"
rating_a = 30.0
resistance_ohm = 0.01
[[motor]]
name = "M"
from = "m"
to = "0"
resistance_ohm = 1.15
inductance_h = 0.0
"#;
        let n = Netlist::parse(text, "motor-emf.toml").unwrap();
        let mut c = Circuit::from_netlist(&n);
        c.set_coil_lag(false);
        let m = c.element("M").unwrap();
        let standalone = c.current_a(m).unwrap();
        assert!(
            (standalone - 24.0 / (0.02 + 0.01 + 1.15)).abs() < 1e-3,
            "{standalone}"
        );
        for emf_v in [0.0, 12.0, 20.0, 30.0] {
            c.set_motor_armature(m, 0.5, emf_v).unwrap();
            c.settle();
            let want = (24.0 - emf_v) / (0.02 + 0.01 + 0.5);
            let got = c.current_a(m).unwrap();
            assert!(
                (got - want).abs() < 1e-3 * want.abs().max(1.0),
                "e={emf_v}: {got} vs {want}"
            );
            let terminal = c.element_voltage_v(m).unwrap();
            assert!((terminal - (emf_v + got * 0.5)).abs() < 1e-6, "{terminal}");
        }
        let sa_like = c.element("V").unwrap();
        assert!(
            c.set_motor_armature(sa_like, 0.5, 1.0).is_err(),
            "a supply is not a motor"
        );
    }
}
