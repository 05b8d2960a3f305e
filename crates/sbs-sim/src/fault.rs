//! One typed fault model (issue 9 item 3): every fault a scenario's `[[fault]]` entry
//! (or a fault campaign) can inject, parsed once from its element and kind.
//!
//! A fault is on the relay circuits' wiring ([`Fault::Circuit`]: a contactor, a fuse, a
//! netlist supply), on a physical part of the machine ([`Fault::Machine`]: a coil's
//! winding, a photo sensor, the wheel-angle sensor, the pressure signal, the auxiliary
//! motor's winding, a supply bus) or on the hydraulics ([`Fault::Plant`]). The element
//! name decides: the plant's and the machine's parts have fixed names (`main_valve`,
//! `hose_a`, `pump`, `SA`, `P3`, `WAS`…); any other name is a relay-circuit element,
//! checked against the netlist when the system is built. `V1`/`V2` name both the
//! shut-off solenoids' coils (`coil-open`, `coil-short`) and their valves
//! (`stuck-open`, `stuck-closed`): the kind decides.
//!
//! The spellings are stable (scripts depend on them); [`all_modes`] lists every mode
//! with its meaning.

use core::fmt;
use core::str::FromStr;

use sbs_circuit::{ContactorFault, DiodeFault};
use sbs_control::{Coil, PhotoSensor};
use sbs_hydraulics::PlantFault;
use sbs_machine::{CoilFault, FaultSpellingError, PressureFault, SensorFault, TongueFault, WasFault};

use crate::scenario::FaultCircuit;
use sbs_control::MAX_TONGUES;

/// A fault on the relay circuits' wiring, by netlist element name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CircuitFaultKind {
    /// A contactor's fault (`ok`, `coil-open`, `coil-short`, `welded`, `wont-pick-up`,
    /// `wont-drop-out`).
    Contactor(ContactorFault),
    /// A netlist supply's voltage from now on, V (`voltage`, with `voltage_v`).
    Voltage(f64),
    /// A fuse blown (`blown`).
    FuseBlown,
    /// A diode open or shorted (`open`, `short`; issue 11 item 1).
    Diode(DiodeFault),
}

/// A fault on a physical part of the machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MachineFault {
    /// A valve coil's winding open or shorted (`SA`, `SB` — in the `aux` circuit the
    /// auxiliary valve's — `V1`, `V2`; `coil-open`, `coil-short`, `ok`).
    Coil(Coil, CoilFault),
    /// A photo sensor (`P1`, `P2`, `P3`, `P3b`; `stuck-open`, `stuck-closed`,
    /// `offset` with `value` in mm, `ok`).
    Photo(PhotoSensor, SensorFault),
    /// The wheel-angle sensor (`WAS`; `stuck`, `offset` with `value` in deg, `noisy`
    /// with `value` = σ in deg, `ok`).
    Was(WasFault),
    /// The main line's pressure signal (`main_pressure`; `stuck`, `ok`).
    Pressure(PressureFault),
    /// The auxiliary motor's winding open (`aux_motor`, `open`): no current, no
    /// torque.
    AuxMotorOpen,
    /// One tongue of a push-button switch stuck (`b1`, `b2`; with `circuit = "aux"`
    /// the auxiliary start switches; `stuck-open`, `stuck-closed`, `ok`, with `value`
    /// = the tongue's number, 1-based in the netlist's contact order: Fig 5's b1 has
    /// 1 = stop 1-2, 2 = start 3-4). The switch is the machine's, so every controller
    /// sees the stuck contact in its inputs (issue 11 item 1).
    Tongue {
        /// The auxiliary start switches (else the main switch box).
        aux: bool,
        /// b2 (else b1).
        right: bool,
        /// The tongue, 0-based.
        tongue: u8,
        /// What it does.
        fault: TongueFault,
    },
    /// A supply bus off for a while (`supply` or `aux_supply`, `drop`, with
    /// `duration_s`): what a loose battery terminal does.
    SupplyDrop {
        /// The auxiliary supply (else the main one).
        aux: bool,
        /// How long it stays off, s.
        duration_s: f64,
    },
}

/// One fault.
#[derive(Debug, Clone, PartialEq)]
pub enum Fault {
    /// On the relay circuits' wiring: the element by its netlist name, in the main or
    /// the auxiliary circuit.
    Circuit {
        /// Which circuit.
        circuit: FaultCircuit,
        /// Netlist element name.
        element: String,
        /// What happens to it.
        kind: CircuitFaultKind,
    },
    /// On a physical part of the machine.
    Machine(MachineFault),
    /// On the hydraulics.
    Plant(PlantFault),
}

/// Why an element/kind pair is not a fault.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FaultError {
    /// What is wrong.
    pub message: String,
    /// What would be right.
    pub expected: String,
}

impl fmt::Display for FaultError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}; expected {}", self.message, self.expected)
    }
}

impl std::error::Error for FaultError {}

/// The numbers a fault entry may carry besides its element and kind.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FaultValues {
    /// `voltage_v`: a netlist supply's new voltage, V.
    pub voltage_v: Option<f64>,
    /// `value`: a sensor offset (mm for a photo sensor, deg for the WAS) or a noise σ
    /// (deg).
    pub value: Option<f64>,
    /// `duration_s`: how long a supply drop lasts, s.
    pub duration_s: Option<f64>,
}

const PHOTO: [&str; 4] = ["P1", "P2", "P3", "P3b"];
const CONTACTOR_KINDS: &str = "ok, coil-open, coil-short, welded, wont-pick-up, wont-drop-out";

fn err(message: String, expected: impl Into<String>) -> FaultError {
    FaultError {
        message,
        expected: expected.into(),
    }
}

fn spelling(
    e: FaultSpellingError,
    element: &str,
    kind: &str,
    kinds: &str,
    unit: &str,
    what: &str,
) -> FaultError {
    match e {
        FaultSpellingError::Unknown => err(
            format!("kind `{kind}` does not apply to `{element}` ({what})"),
            format!("one of {kinds}"),
        ),
        FaultSpellingError::NeedsValue => err(
            format!("kind `{kind}` of `{element}` needs a number"),
            format!("value = the {kind} in {unit}"),
        ),
        FaultSpellingError::TakesNoValue => err(
            format!("kind `{kind}` of `{element}` takes no value"),
            "no `value` key for this kind",
        ),
        FaultSpellingError::BadValue => err(
            format!("the value of `{element}` `{kind}` is not finite or out of range"),
            format!("a finite number in {unit} (≥ 0 for a σ)"),
        ),
    }
}

impl Fault {
    /// The fault `kind` of `element` (in `circuit`, which matters for the valve coils
    /// `SA`/`SB` and the netlist elements), with the numbers the entry gives.
    pub fn parse(
        circuit: FaultCircuit,
        element: &str,
        kind: &str,
        v: FaultValues,
    ) -> Result<Fault, FaultError> {
        let no_numbers = |what: &str| -> Result<(), FaultError> {
            match (v.voltage_v, v.value, v.duration_s) {
                (None, None, None) => Ok(()),
                _ => Err(err(
                    format!("`{element}` `{kind}` takes no number"),
                    format!("no voltage_v, value or duration_s for {what}"),
                )),
            }
        };
        // the plant's parts; V1/V2 as valves
        if let Some(p) = PlantFault::parse(element, kind) {
            no_numbers("a plant fault")?;
            return Ok(Fault::Plant(p));
        }
        let plant_elements: Vec<&str> = PlantFault::pairs().map(|(e, _)| e).collect();
        let is_coil = matches!(element, "SA" | "SB" | "V1" | "V2");
        // parts with faults on both sides: the coils (V1/V2 as valves are the plant's),
        // the auxiliary motor (`stalled` is the plant's, `open` the machine's)
        if plant_elements.contains(&element) && !is_coil && element != "aux_motor" {
            let kinds: Vec<&str> = PlantFault::pairs()
                .filter(|(e, _)| *e == element)
                .map(|(_, k)| k)
                .collect();
            return Err(err(
                format!("kind `{kind}` does not apply to `{element}`"),
                format!("one of {}", kinds.join(", ")),
            ));
        }
        if is_coil {
            let coil = match (element, circuit) {
                ("SA", FaultCircuit::Main) => Coil::Sa,
                ("SB", FaultCircuit::Main) => Coil::Sb,
                ("SA", FaultCircuit::Aux) => Coil::AuxSa,
                ("SB", FaultCircuit::Aux) => Coil::AuxSb,
                ("V1", _) => Coil::V1,
                _ => Coil::V2,
            };
            let f = CoilFault::parse(kind).ok_or_else(|| {
                let valve = if matches!(element, "V1" | "V2") {
                    "; as a valve stuck-open, stuck-closed"
                } else {
                    ""
                };
                err(
                    format!("kind `{kind}` does not apply to `{element}` (a valve coil)"),
                    format!("one of ok, coil-open, coil-short{valve}"),
                )
            })?;
            no_numbers("a coil fault")?;
            return Ok(Fault::Machine(MachineFault::Coil(coil, f)));
        }
        if matches!(element, "b1" | "b2") {
            let f = TongueFault::parse(kind).ok_or_else(|| {
                err(
                    format!("kind `{kind}` does not apply to `{element}` (a push-button switch's tongue)"),
                    "one of ok, stuck-open, stuck-closed, with value = the tongue's number",
                )
            })?;
            let tongue = match (v.value, v.voltage_v, v.duration_s) {
                (Some(n), None, None) if n.fract() == 0.0 && (1.0..=MAX_TONGUES as f64).contains(&n) => {
                    n as u8 - 1
                }
                _ => {
                    return Err(err(
                        format!("`{element}` `{kind}` needs the tongue's number"),
                        format!(
                            "value = 1..{MAX_TONGUES}, the tongue in the netlist's contact order \
                             (Fig 5: 1 = stop 1-2, 2 = start 3-4), and nothing else"
                        ),
                    ))
                }
            };
            return Ok(Fault::Machine(MachineFault::Tongue {
                aux: circuit == FaultCircuit::Aux,
                right: element == "b2",
                tongue,
                fault: f,
            }));
        }
        if PHOTO.contains(&element) {
            let slot = PhotoSensor::from_name(element).unwrap_or(PhotoSensor::P3);
            if v.voltage_v.is_some() || v.duration_s.is_some() {
                return Err(err(
                    format!("`{element}` `{kind}` takes no voltage_v or duration_s"),
                    "value = the offset in mm, for kind = \"offset\" only",
                ));
            }
            return SensorFault::parse(kind, v.value)
                .map(|f| Fault::Machine(MachineFault::Photo(slot, f)))
                .map_err(|e| {
                    spelling(
                        e,
                        element,
                        kind,
                        "ok, stuck-open, stuck-closed, offset",
                        "mm",
                        "a photo sensor",
                    )
                });
        }
        match element {
            "WAS" => {
                if v.voltage_v.is_some() || v.duration_s.is_some() {
                    return Err(err(
                        format!("`WAS` `{kind}` takes no voltage_v or duration_s"),
                        "value = the offset or σ in deg, for offset and noisy",
                    ));
                }
                WasFault::parse(kind, v.value)
                    .map(|f| Fault::Machine(MachineFault::Was(f)))
                    .map_err(|e| {
                        spelling(
                            e,
                            element,
                            kind,
                            "ok, stuck, offset, noisy",
                            "deg",
                            "the wheel-angle sensor",
                        )
                    })
            }
            "main_pressure" => {
                no_numbers("the pressure signal")?;
                PressureFault::parse(kind, None)
                    .map(|f| Fault::Machine(MachineFault::Pressure(f)))
                    .map_err(|e| spelling(e, element, kind, "ok, stuck", "", "the pressure signal"))
            }
            "aux_motor" => match kind {
                "open" => {
                    no_numbers("a motor fault")?;
                    Ok(Fault::Machine(MachineFault::AuxMotorOpen))
                }
                _ => Err(err(
                    format!("kind `{kind}` does not apply to `aux_motor`"),
                    "one of open, stalled",
                )),
            },
            "supply" | "aux_supply" => match (kind, v.duration_s) {
                ("drop", Some(d))
                    if d.is_finite() && d > 0.0 && v.voltage_v.is_none() && v.value.is_none() =>
                {
                    Ok(Fault::Machine(MachineFault::SupplyDrop {
                        aux: element == "aux_supply",
                        duration_s: d,
                    }))
                }
                ("drop", _) => Err(err(
                    format!("a `{element}` drop needs its length"),
                    "duration_s = how long the supply stays off, s (> 0), and nothing else",
                )),
                _ => Err(err(
                    format!("kind `{kind}` does not apply to `{element}` (a supply bus)"),
                    "drop (with duration_s); a netlist supply such as `V` takes voltage",
                )),
            },
            _ => Self::parse_circuit(circuit, element, kind, v),
        }
    }

    /// A relay-circuit element's fault (the element is checked against the netlist
    /// when the system is built).
    fn parse_circuit(
        circuit: FaultCircuit,
        element: &str,
        kind: &str,
        v: FaultValues,
    ) -> Result<Fault, FaultError> {
        let kind_of = match kind {
            "voltage" => match (v.voltage_v, v.value, v.duration_s) {
                (Some(volts), None, None) => CircuitFaultKind::Voltage(volts),
                _ => {
                    return Err(err(
                        "a voltage fault needs voltage_v".into(),
                        "voltage_v = the supply's new voltage in V, and no value or duration_s",
                    ))
                }
            },
            "blown" => CircuitFaultKind::FuseBlown,
            "open" => CircuitFaultKind::Diode(DiodeFault::Open),
            "short" => CircuitFaultKind::Diode(DiodeFault::Short),
            other => match ContactorFault::parse(other) {
                Some(f) => CircuitFaultKind::Contactor(f),
                None => {
                    return Err(err(
                        format!("unknown fault kind `{kind}` for `{element}`"),
                        format!(
                            "a contactor's {CONTACTOR_KINDS}; a fuse's blown; a diode's open, short; \
                             a netlist supply's voltage; \
                             or an element of the machine or plant (`sbs faults list`)"
                        ),
                    ))
                }
            },
        };
        if !matches!(kind_of, CircuitFaultKind::Voltage(_)) && v != FaultValues::default() {
            return Err(err(
                format!("`{element}` `{kind}` takes no number"),
                "no voltage_v, value or duration_s for a contactor or fuse fault",
            ));
        }
        Ok(Fault::Circuit {
            circuit,
            element: element.to_string(),
            kind: kind_of,
        })
    }
}

/// A fault as a scenario's `[[fault]]` entry writes it: what [`Fault::parse`] reads
/// back to the same fault.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultEntry {
    /// `circuit`.
    pub circuit: FaultCircuit,
    /// `element`.
    pub element: String,
    /// `kind`.
    pub kind: &'static str,
    /// `voltage_v`, `value`, `duration_s`.
    pub values: FaultValues,
}

impl Fault {
    /// The entry that writes this fault (the inverse of [`Fault::parse`]).
    pub fn entry(&self) -> FaultEntry {
        let main = FaultCircuit::Main;
        let plain = |circuit, element: &str, kind| FaultEntry {
            circuit,
            element: element.to_string(),
            kind,
            values: FaultValues::default(),
        };
        let with = |element: &str, kind, values| FaultEntry {
            circuit: main,
            element: element.to_string(),
            kind,
            values,
        };
        let value = |v: f64| FaultValues {
            value: Some(v),
            ..FaultValues::default()
        };
        match self {
            Fault::Circuit {
                circuit,
                element,
                kind,
            } => match kind {
                CircuitFaultKind::Contactor(f) => plain(*circuit, element, f.name()),
                CircuitFaultKind::FuseBlown => plain(*circuit, element, "blown"),
                CircuitFaultKind::Diode(f) => plain(*circuit, element, f.name()),
                CircuitFaultKind::Voltage(v) => FaultEntry {
                    circuit: *circuit,
                    element: element.clone(),
                    kind: "voltage",
                    values: FaultValues {
                        voltage_v: Some(*v),
                        ..FaultValues::default()
                    },
                },
            },
            Fault::Plant(p) => plain(main, p.element(), p.kind()),
            Fault::Machine(m) => match *m {
                MachineFault::Coil(c, f) => {
                    let circuit = if c.is_aux() { FaultCircuit::Aux } else { main };
                    let kind = match f {
                        CoilFault::None => "ok",
                        CoilFault::Open => "coil-open",
                        CoilFault::Short => "coil-short",
                    };
                    plain(circuit, c.netlist_name(), kind)
                }
                MachineFault::Photo(s, f) => match f {
                    SensorFault::None => plain(main, s.name(), "ok"),
                    SensorFault::StuckOpen => plain(main, s.name(), "stuck-open"),
                    SensorFault::StuckClosed => plain(main, s.name(), "stuck-closed"),
                    SensorFault::Offset { shift_m } => with(s.name(), "offset", value(shift_m * 1e3)),
                },
                MachineFault::Was(f) => match f {
                    WasFault::None => plain(main, "WAS", "ok"),
                    WasFault::Stuck => plain(main, "WAS", "stuck"),
                    WasFault::Offset { offset_rad } => with("WAS", "offset", value(offset_rad.to_degrees())),
                    WasFault::Noisy { sigma_rad } => with("WAS", "noisy", value(sigma_rad.to_degrees())),
                },
                MachineFault::Pressure(f) => match f {
                    PressureFault::None => plain(main, "main_pressure", "ok"),
                    PressureFault::Stuck => plain(main, "main_pressure", "stuck"),
                },
                MachineFault::AuxMotorOpen => plain(main, "aux_motor", "open"),
                MachineFault::Tongue {
                    aux,
                    right,
                    tongue,
                    fault,
                } => FaultEntry {
                    circuit: if aux { FaultCircuit::Aux } else { main },
                    element: (if right { "b2" } else { "b1" }).to_string(),
                    kind: fault.name(),
                    values: value(f64::from(tongue) + 1.0),
                },
                MachineFault::SupplyDrop { aux, duration_s } => with(
                    if aux { "aux_supply" } else { "supply" },
                    "drop",
                    FaultValues {
                        duration_s: Some(duration_s),
                        ..FaultValues::default()
                    },
                ),
            },
        }
    }
}

/// `[aux/]element:kind[=number]`, e.g. `SA:coil-open`, `main_valve:stuck-left`,
/// `aux/SA:coil-short`, `P3:offset=2.5`, `V:voltage=12`, `supply:drop=0.05`: the
/// number is the entry's `voltage_v`, `duration_s` or `value` as the kind takes.
impl FromStr for Fault {
    type Err = FaultError;
    fn from_str(s: &str) -> Result<Fault, FaultError> {
        let (circuit, rest) = match s.strip_prefix("aux/") {
            Some(r) => (FaultCircuit::Aux, r),
            None => (FaultCircuit::Main, s.strip_prefix("main/").unwrap_or(s)),
        };
        let (element, kind) = rest.split_once(':').ok_or_else(|| {
            err(
                format!("`{s}` is not element:kind"),
                "e.g. SA:coil-open, main_valve:stuck-left, P3:offset=2.5",
            )
        })?;
        let (kind, number) = match kind.split_once('=') {
            Some((k, n)) => {
                let x: f64 = n
                    .trim()
                    .parse()
                    .map_err(|_| err(format!("`{n}` is not a number"), "a number after `=`"))?;
                (k, Some(x))
            }
            None => (kind, None),
        };
        let (element, kind) = (element.trim(), kind.trim());
        let v = match (kind, number) {
            ("voltage", n) => FaultValues {
                voltage_v: n,
                ..FaultValues::default()
            },
            ("drop", n) => FaultValues {
                duration_s: n,
                ..FaultValues::default()
            },
            (_, n) => FaultValues {
                value: n,
                ..FaultValues::default()
            },
        };
        Fault::parse(circuit, element, kind, v)
    }
}

/// One fault mode the model can inject, for `sbs faults list` and campaigns.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultMode {
    /// Element as a scenario names it.
    pub element: &'static str,
    /// Kind.
    pub kind: &'static str,
    /// The number it takes, if any (`value = … mm`), as text.
    pub parameter: &'static str,
    /// Where it acts: `circuit`, `machine` or `plant`.
    pub on: &'static str,
    /// What it means.
    pub meaning: &'static str,
}

const fn mode(
    element: &'static str,
    kind: &'static str,
    parameter: &'static str,
    on: &'static str,
    meaning: &'static str,
) -> FaultMode {
    FaultMode {
        element,
        kind,
        parameter,
        on,
        meaning,
    }
}

/// Every fault mode (for the relay circuits, `C1`/`C2`, `e` and `V` stand for any
/// contactor, fuse and supply of the netlist).
pub fn all_modes() -> Vec<FaultMode> {
    let mut v = vec![
        mode(
            "C1",
            "coil-open",
            "",
            "circuit",
            "contactor coil open: it drops out and never picks up",
        ),
        mode(
            "C1",
            "coil-short",
            "",
            "circuit",
            "contactor coil shorted: the fuse blows when it is fed",
        ),
        mode(
            "C1",
            "welded",
            "",
            "circuit",
            "contacts welded: stays picked up whatever the coil does",
        ),
        mode(
            "C1",
            "wont-pick-up",
            "",
            "circuit",
            "armature stuck open: never picks up",
        ),
        mode(
            "C1",
            "wont-drop-out",
            "",
            "circuit",
            "armature stuck once picked up: never drops out",
        ),
        mode("e", "blown", "", "circuit", "a fuse blown"),
        mode(
            "d1",
            "open",
            "",
            "circuit",
            "a diode open: its branch carries nothing",
        ),
        mode(
            "d1",
            "short",
            "",
            "circuit",
            "a diode shorted: it conducts both ways (Fig 5's sneak path comes back)",
        ),
        mode(
            "b1",
            "stuck-open",
            "value (tongue number)",
            "machine",
            "a switch tongue never conducts (burnt contact); b2, aux/b1, aux/b2 alike",
        ),
        mode(
            "b1",
            "stuck-closed",
            "value (tongue number)",
            "machine",
            "a switch tongue always conducts (contacts welded by an arc)",
        ),
        mode(
            "V",
            "voltage",
            "voltage_v (V)",
            "circuit",
            "a netlist supply at another voltage (sag, overvoltage)",
        ),
        mode(
            "SA",
            "coil-open",
            "",
            "machine",
            "main valve coil S-A open: no left steering",
        ),
        mode(
            "SA",
            "coil-short",
            "",
            "machine",
            "main valve coil S-A shorted: no force, the feed carries a short",
        ),
        mode(
            "SB",
            "coil-open",
            "",
            "machine",
            "main valve coil S-B open: no right steering",
        ),
        mode("SB", "coil-short", "", "machine", "main valve coil S-B shorted"),
        mode(
            "V1",
            "coil-open",
            "",
            "machine",
            "shut-off solenoid V1's coil open: the A line stays open on aux",
        ),
        mode(
            "V2",
            "coil-open",
            "",
            "machine",
            "shut-off solenoid V2's coil open",
        ),
        mode(
            "P3",
            "stuck-open",
            "",
            "machine",
            "photo sensor output stays open (dirty lens, broken wire)",
        ),
        mode(
            "P3",
            "stuck-closed",
            "",
            "machine",
            "photo sensor blind to the target",
        ),
        mode(
            "P3",
            "offset",
            "value (mm)",
            "machine",
            "photo sensor bracket slipped along the cylinder",
        ),
        mode(
            "WAS",
            "stuck",
            "",
            "machine",
            "wheel-angle sensor holds its last reading",
        ),
        mode(
            "WAS",
            "offset",
            "value (deg)",
            "machine",
            "wheel-angle sensor reads off by a fixed angle",
        ),
        mode(
            "WAS",
            "noisy",
            "value (deg, σ)",
            "machine",
            "wheel-angle sensor noise of this σ",
        ),
        mode(
            "main_pressure",
            "stuck",
            "",
            "machine",
            "the main line's pressure signal frozen",
        ),
        mode(
            "aux_motor",
            "open",
            "",
            "machine",
            "auxiliary motor winding open: no auxiliary pump",
        ),
        mode(
            "supply",
            "drop",
            "duration_s (s)",
            "machine",
            "main supply off for a while",
        ),
        mode(
            "aux_supply",
            "drop",
            "duration_s (s)",
            "machine",
            "auxiliary supply off for a while",
        ),
    ];
    for p in PlantFault::ALL {
        v.push(mode(p.element(), p.kind(), "", "plant", plant_meaning(p)));
    }
    v
}

fn plant_meaning(p: PlantFault) -> &'static str {
    use PlantFault::*;
    match p {
        MainSpoolStuckCentre => "main spool jammed at centre: the coils do nothing",
        MainSpoolStuckLeft => "main spool jammed at full S-A travel: steers left",
        MainSpoolStuckRight => "main spool jammed at full S-B travel: steers right",
        PumpLost => "main pump delivers nothing",
        HoseABurst => "hose of chamber A burst: a leak to tank",
        HoseBBurst => "hose of chamber B burst: a leak to tank",
        HosePBurst => "pump line burst: a leak to tank",
        ReliefStuckOpen => "main relief valve stuck open",
        FlowControlStuckClosed => "flow control valve stuck closed",
        CheckValveStuckOpen => "auxiliary pump's check valve stuck open: the aux line drains",
        CheckValveStuckClosed => "auxiliary pump's check valve stuck closed: no aux delivery",
        V1StuckOpen => "shut-off valve V1 stuck open",
        V1StuckClosed => "shut-off valve V1 stuck closed: the A line blocked",
        V2StuckOpen => "shut-off valve V2 stuck open",
        V2StuckClosed => "shut-off valve V2 stuck closed: the B line blocked",
        AuxMotorStalled => "auxiliary motor's rotor locked: stall current",
        AuxReliefStuckOpen => "auxiliary relief valve stuck open: the aux line drains to the reservoir",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Result<Fault, FaultError> {
        s.parse()
    }

    #[test]
    fn the_issue_spellings_parse_to_their_parts() {
        use MachineFault::*;
        let main = FaultCircuit::Main;
        assert_eq!(
            p("SA:coil-open"),
            Ok(Fault::Machine(Coil(sbs_control::Coil::Sa, CoilFault::Open)))
        );
        assert_eq!(
            p("SB:coil-short"),
            Ok(Fault::Machine(Coil(sbs_control::Coil::Sb, CoilFault::Short)))
        );
        assert_eq!(
            p("aux/SA:coil-open"),
            Ok(Fault::Machine(Coil(sbs_control::Coil::AuxSa, CoilFault::Open)))
        );
        for (s, f) in [
            ("main_valve:stuck-centre", PlantFault::MainSpoolStuckCentre),
            ("main_valve:stuck-left", PlantFault::MainSpoolStuckLeft),
            ("main_valve:stuck-right", PlantFault::MainSpoolStuckRight),
            ("hose_a:burst", PlantFault::HoseABurst),
            ("hose_b:burst", PlantFault::HoseBBurst),
            ("pump:lost", PlantFault::PumpLost),
            ("V1:stuck-closed", PlantFault::V1StuckClosed),
            ("aux_motor:stalled", PlantFault::AuxMotorStalled),
        ] {
            assert_eq!(p(s), Ok(Fault::Plant(f)), "{s}");
        }
        assert_eq!(
            p("V2:coil-open"),
            Ok(Fault::Machine(Coil(sbs_control::Coil::V2, CoilFault::Open)))
        );
        assert_eq!(
            p("P3:stuck-closed"),
            Ok(Fault::Machine(Photo(PhotoSensor::P3, SensorFault::StuckClosed)))
        );
        assert_eq!(
            p("P1:offset=2"),
            Ok(Fault::Machine(Photo(
                PhotoSensor::P1,
                SensorFault::Offset { shift_m: 0.002 }
            )))
        );
        assert_eq!(
            p("supply:drop=0.05"),
            Ok(Fault::Machine(SupplyDrop {
                aux: false,
                duration_s: 0.05
            }))
        );
        assert_eq!(
            p("C1:welded"),
            Ok(Fault::Circuit {
                circuit: main,
                element: "C1".into(),
                kind: CircuitFaultKind::Contactor(ContactorFault::Welded)
            })
        );
        assert_eq!(
            p("aux/V:voltage=12"),
            Ok(Fault::Circuit {
                circuit: FaultCircuit::Aux,
                element: "V".into(),
                kind: CircuitFaultKind::Voltage(12.0)
            })
        );
    }

    #[test]
    fn a_wrong_kind_names_the_kinds_the_element_takes() {
        let e = p("main_valve:burst").unwrap_err();
        assert!(e.expected.contains("stuck-centre"), "{e}");
        let e = p("SA:welded").unwrap_err();
        assert!(
            e.expected.contains("coil-open") && !e.expected.contains("stuck-open"),
            "{e}"
        );
        let e = p("V1:welded").unwrap_err();
        assert!(e.expected.contains("stuck-closed"), "{e}");
        let e = p("P3:offset").unwrap_err();
        assert!(e.message.contains("needs a number"), "{e}");
        let e = p("supply:drop").unwrap_err();
        assert!(e.expected.contains("duration_s"), "{e}");
        let e = p("C1:melted").unwrap_err();
        assert!(e.expected.contains("welded"), "{e}");
        assert!(p("C1").is_err() && p("P3:offset=x").is_err());
    }

    #[test]
    fn every_fault_writes_the_entry_that_reads_back_to_it() {
        let mut faults: Vec<Fault> = all_modes()
            .iter()
            .map(|m| {
                let number = match m.parameter {
                    "" => "",
                    p if p.contains("tongue") => "=2",
                    _ => "=2.5",
                };
                p(&format!("{}:{}{number}", m.element, m.kind)).unwrap()
            })
            .collect();
        faults.push(p("aux/SB:coil-short").unwrap());
        faults.push(p("WAS:noisy=0.7").unwrap());
        for f in faults {
            let e = f.entry();
            let back = Fault::parse(e.circuit, &e.element, e.kind, e.values).unwrap();
            match (&f, &back) {
                // degrees and millimetres back through their SI values
                (
                    Fault::Machine(MachineFault::Was(WasFault::Offset { offset_rad: a })),
                    Fault::Machine(MachineFault::Was(WasFault::Offset { offset_rad: b })),
                ) => {
                    assert!((a - b).abs() < 1e-12)
                }
                (
                    Fault::Machine(MachineFault::Was(WasFault::Noisy { sigma_rad: a })),
                    Fault::Machine(MachineFault::Was(WasFault::Noisy { sigma_rad: b })),
                ) => {
                    assert!((a - b).abs() < 1e-12)
                }
                (
                    Fault::Machine(MachineFault::Photo(_, SensorFault::Offset { shift_m: a })),
                    Fault::Machine(MachineFault::Photo(_, SensorFault::Offset { shift_m: b })),
                ) => {
                    assert!((a - b).abs() < 1e-12)
                }
                _ => assert_eq!(f, back, "{e:?}"),
            }
        }
    }

    #[test]
    fn every_listed_mode_parses() {
        let modes = all_modes();
        assert!(modes.len() >= 25, "{} modes", modes.len());
        for m in &modes {
            let number = if m.parameter.is_empty() { "" } else { "=1" };
            let s = format!("{}:{}{number}", m.element, m.kind);
            let f = p(&s).unwrap_or_else(|e| panic!("{s}: {e}"));
            let on = match f {
                Fault::Circuit { .. } => "circuit",
                Fault::Machine(_) => "machine",
                Fault::Plant(_) => "plant",
            };
            assert_eq!(on, m.on, "{s}");
        }
    }
}
