//! What a campaign runs: the control variants, the fault modes each one takes, the
//! standard manoeuvre and its injection phases, and each run's scenario file.

use sbs_circuit::netlist::ElementKind;
use sbs_circuit::Netlist;
use sbs_hydraulics::PlantFault;
use sbs_sim::fault::{Fault, FaultEntry};
use sbs_sim::scenario::FaultCircuit;

/// The control variants a campaign runs unless told otherwise: the paper's Fig 5
/// (DC, double switches with diodes), Fig 6 (triplet switches, no diodes), Fig 5 with
/// the interlock that keeps both contactors from holding, and the software ECU.
pub const DEFAULT_CONTROLS: [&str; 4] = ["fig5-dc", "fig6-triplet", "fig5-interlocked", "ecu"];

/// The standard manoeuvre's lever timeline (issue 11: turn left, hold, release, turn
/// right, release): (time s, lever position). Left at 0.3 s (≈ 30° by 0.8 s at the
/// paper's 60°/s), held 0.5 s, released (the automatic return to centre takes ≈ 0.5
/// s), right at 2.3 s for 1.5 s (the right limit, ≈ 60°, after ≈ 1 s, so the wheels
/// sit at the limit for the last 0.5 s), released at 3.8 s (≈ 1 s back to centre).
pub const MANOEUVRE: [(f64, &str); 5] = [
    (0.3, "left"),
    (0.8, "left-hold"),
    (1.3, "neutral"),
    (2.3, "right"),
    (3.8, "neutral"),
];

/// Length of every run, s: the manoeuvre's last release plus 2.7 s (the ≈ 1 s return
/// from the limit, and time for a slower return on the auxiliary circuit after a
/// failover, before a wheel still off centre counts as stranded).
pub const DURATION_S: f64 = 6.5;

/// The vehicle speeds of the manoeuvre set, km/h: standstill (the highest kingpin
/// torque, paper Eq. 1) and 10 km/h (issue 11).
pub const SPEEDS_KMH: [f64; 2] = [0.0, 10.0];

/// How long the driver's opposite press lasts, s (the `opposite-press-in-return`
/// scenario's 0.3 s).
pub const OPPOSITE_PRESS_S: f64 = 0.3;

/// Where in the manoeuvre a fault is injected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Phase {
    /// Straight ahead, before the first command (0.2 s).
    Straight,
    /// During the left turn (0.55 s, ≈ 15°).
    Turning,
    /// While the angle is held (1.05 s, ≈ 30°).
    Holding,
    /// During the automatic return after the release (1.45 s).
    Returning,
    /// At the right limit, the lever still right (3.6 s).
    AtLimit,
}

impl Phase {
    /// Every phase in campaign order.
    pub const ALL: [Phase; 5] = [
        Phase::Straight,
        Phase::Turning,
        Phase::Holding,
        Phase::Returning,
        Phase::AtLimit,
    ];

    /// The phase's name in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Straight => "straight",
            Phase::Turning => "turning",
            Phase::Holding => "holding",
            Phase::Returning => "returning",
            Phase::AtLimit => "at-limit",
        }
    }

    /// Injection time, s (see each variant; a test checks that the fault-free run of
    /// each default variant is in the phase then).
    pub fn inject_s(self) -> f64 {
        match self {
            Phase::Straight => 0.2,
            Phase::Turning => 0.55,
            Phase::Holding => 1.05,
            Phase::Returning => 1.45,
            Phase::AtLimit => 3.6,
        }
    }
}

/// What goes wrong in a run: a fault of the typed model, or a foreseeable driver error.
#[derive(Debug, Clone, PartialEq)]
pub enum Mode {
    /// A fault (`sbs faults list`), with its spelling `[aux/]element:kind[=n]`
    /// (kept as written: the numbers of the tables and the scenario files are the
    /// spelling's, not the SI value's round trip through degrees or millimetres).
    Fault {
        /// As `Fault::from_str` reads it.
        label: String,
        /// The fault.
        fault: Fault,
    },
    /// The driver presses the opposite switch for [`OPPOSITE_PRESS_S`] (the one
    /// opposite the wheels' side; right when straight) and goes back to the
    /// manoeuvre's lever position: the known relay latch-up during a return.
    OppositePress,
}

impl Mode {
    /// The `fault` column: `[aux/]element:kind[=n]` as `Fault::from_str` reads it,
    /// or `driver:opposite-press`.
    pub fn label(&self) -> String {
        match self {
            Mode::OppositePress => "driver:opposite-press".into(),
            Mode::Fault { label, .. } => label.clone(),
        }
    }

    /// The `element` column.
    pub fn element(&self) -> String {
        match self {
            Mode::OppositePress => "driver".into(),
            Mode::Fault { fault, .. } => element_name(&fault.entry()),
        }
    }

    /// The `kind` column.
    pub fn kind(&self) -> String {
        match self {
            Mode::OppositePress => "opposite-press".into(),
            Mode::Fault { fault, .. } => fault.entry().kind.to_string(),
        }
    }

    /// Parse a `fault` column back.
    pub fn parse(label: &str) -> Result<Mode, String> {
        if label == "driver:opposite-press" {
            return Ok(Mode::OppositePress);
        }
        label
            .parse::<Fault>()
            .map(|fault| Mode::Fault {
                label: label.to_string(),
                fault,
            })
            .map_err(|e| format!("`{label}`: {e}"))
    }
}

fn element_name(e: &FaultEntry) -> String {
    match e.circuit {
        FaultCircuit::Aux => format!("aux/{}", e.element),
        FaultCircuit::Main => e.element.clone(),
    }
}

/// What the machine a variant runs on offers beyond its netlists (from a built system).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MachineParts {
    /// A wheel-angle sensor is fitted (the vehicle's `[sensors]`).
    pub was: bool,
    /// A main-line pressure signal is fitted.
    pub pressure: bool,
    /// A second centre sensor P3b (`fig5-two-p3`).
    pub p3b: bool,
}

fn fault(s: &str) -> Mode {
    Mode::parse(s).unwrap_or_else(|e| panic!("campaign mode {e}"))
}

/// Every mode a variant takes, in a fixed order: the relay circuits' own elements
/// (`relay = true`: each contactor, fuse and diode of the main and auxiliary
/// netlists, and the main supply at 12 V), then the machine's parts (valve and
/// shut-off coils, photo sensors, each tongue of b1, b2 and the auxiliary switches, the
/// WAS and the pressure signal where fitted, the aux motor, the supply buses), then
/// every plant fault, then the driver's opposite press. The numbers: a photo sensor
/// bracket slipped 2.5 mm (assumed: a clamp bracket that slides under vibration by
/// about its bolt clearance), a WAS 3° off and 2° σ (docs/faults.md's test values),
/// 50 ms supply drops (the `supply-interruption` scenario's).
pub fn modes(main: &Netlist, aux: &Netlist, relay: bool, parts: MachineParts) -> Vec<Mode> {
    let mut v = Vec::new();
    if relay {
        for (prefix, n) in [("", main), ("aux/", aux)] {
            for e in &n.elements {
                let kinds: &[&str] = match e.kind {
                    ElementKind::Contactor(_) => &[
                        "coil-open",
                        "coil-short",
                        "welded",
                        "wont-pick-up",
                        "wont-drop-out",
                    ],
                    ElementKind::Fuse(_) => &["blown"],
                    ElementKind::Diode(_) => &["open", "short"],
                    _ => &[],
                };
                for k in kinds {
                    v.push(fault(&format!("{prefix}{}:{k}", e.name)));
                }
            }
        }
        if let Some(s) = main
            .elements
            .iter()
            .find(|e| matches!(e.kind, ElementKind::Supply(_)))
        {
            v.push(fault(&format!("{}:voltage=12", s.name)));
        }
    }
    for s in [
        "SA:coil-open",
        "SA:coil-short",
        "SB:coil-open",
        "SB:coil-short",
        "aux/SA:coil-open",
        "aux/SB:coil-open",
        "V1:coil-open",
        "V2:coil-open",
    ] {
        v.push(fault(s));
    }
    let mut photo = vec!["P1", "P2", "P3"];
    if parts.p3b {
        photo.push("P3b");
    }
    for p in photo {
        for k in ["stuck-open", "stuck-closed", "offset=2.5"] {
            v.push(fault(&format!("{p}:{k}")));
        }
    }
    for (prefix, n) in [("", main), ("aux/", aux)] {
        for b in ["b1", "b2"] {
            let tongues = n
                .elements
                .iter()
                .find(|e| e.name == b)
                .and_then(|e| match &e.kind {
                    ElementKind::Button(x) => Some(x.contacts.len()),
                    _ => None,
                })
                .unwrap_or(0);
            for t in 1..=tongues {
                for k in ["stuck-open", "stuck-closed"] {
                    v.push(fault(&format!("{prefix}{b}:{k}={t}")));
                }
            }
        }
    }
    if parts.was {
        for s in ["WAS:stuck", "WAS:offset=3", "WAS:noisy=2"] {
            v.push(fault(s));
        }
    }
    if parts.pressure {
        v.push(fault("main_pressure:stuck"));
    }
    for s in ["aux_motor:open", "supply:drop=0.05", "aux_supply:drop=0.05"] {
        v.push(fault(s));
    }
    for p in PlantFault::ALL {
        v.push(fault(&format!("{}:{}", p.element(), p.kind())));
    }
    v.push(Mode::OppositePress);
    v
}

/// One run of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// The control variant (`fig5-dc`, `ecu`…).
    pub control: String,
    /// The vehicle (built-in name or file) as given.
    pub vehicle: String,
    /// Vehicle speed, km/h.
    pub speed_kmh: f64,
    /// Injection phase.
    pub phase: Phase,
    /// What goes wrong (`None`: the fault-free baseline).
    pub mode: Option<Mode>,
}

impl RunSpec {
    /// The `phase` column: the phase's name, with `@10kmh` at speed.
    pub fn phase_label(&self) -> String {
        if self.speed_kmh == 0.0 {
            self.phase.name().to_string()
        } else {
            format!("{}@{}kmh", self.phase.name(), self.speed_kmh)
        }
    }

    /// The lever timeline of this run: the manoeuvre, with the driver's opposite press
    /// spliced in at the injection time (`side_left`: the press is on the left).
    pub fn lever(&self, side_left: bool) -> Vec<(f64, String)> {
        let mut v: Vec<(f64, String)> = MANOEUVRE.iter().map(|(t, p)| (*t, p.to_string())).collect();
        if self.mode == Some(Mode::OppositePress) {
            let (t0, t1) = (self.phase.inject_s(), self.phase.inject_s() + OPPOSITE_PRESS_S);
            let back = MANOEUVRE
                .iter()
                .rev()
                .find(|(t, _)| *t <= t1)
                .map_or("neutral", |(_, p)| p)
                .to_string();
            v.retain(|(t, _)| *t < t0 || *t > t1);
            let at = v.iter().position(|(t, _)| *t > t0).unwrap_or(v.len());
            v.insert(at, (t1, back));
            v.insert(at, (t0, if side_left { "left" } else { "right" }.to_string()));
        }
        v
    }

    /// The scenario file that reproduces this run with `sbs simulate`
    /// (`side_left`: which way an opposite press goes).
    pub fn scenario_text(&self, side_left: bool) -> String {
        let mut s = String::new();
        let what = self.mode.as_ref().map_or("no fault".to_string(), Mode::label);
        s.push_str(&format!(
            "# Fault campaign run (docs/faults.md): {what} injected at {} s ({}) of the standard\n\
             # manoeuvre (left, hold, release, right, release) on {} at {} km/h.\n",
            self.phase.inject_s(),
            self.phase.name(),
            self.control,
            self.speed_kmh
        ));
        s.push_str(&format!(
            "name = {}\ndescription = {}\nduration_s = {DURATION_S}\ncontrol = {}\nvehicle = {}\nspeed_kmh = {}\nengine = true\n\
             # the campaign's own integration, so that `sbs simulate` reproduces its figures\n\
             solver = \"fixed\"\n",
            quote(&format!("campaign {} {what} {}", self.control, self.phase_label())),
            quote(&format!("{what} at {} s of the campaign manoeuvre", self.phase.inject_s())),
            quote(&self.control),
            quote(&self.vehicle),
            self.speed_kmh
        ));
        for (t, p) in self.lever(side_left) {
            s.push_str(&format!("\n[[lever]]\nt_s = {t}\nposition = {}\n", quote(&p)));
        }
        if let Some(Mode::Fault { label, fault }) = &self.mode {
            // the spelling's own number, under the key the kind takes
            let e = fault.entry();
            s.push_str(&format!(
                "\n[[fault]]\nt_s = {}\nelement = {}\nkind = {}\n",
                self.phase.inject_s(),
                quote(&e.element),
                quote(e.kind)
            ));
            if e.circuit == FaultCircuit::Aux {
                s.push_str("circuit = \"aux\"\n");
            }
            if let Some((_, n)) = label.rsplit_once('=') {
                let key = match e.kind {
                    "voltage" => "voltage_v",
                    "drop" => "duration_s",
                    _ => "value",
                };
                s.push_str(&format!("{key} = {n}\n"));
            }
        }
        s
    }

    /// A file name for the run's scenario: control, fault and phase, with every
    /// character outside `[A-Za-z0-9.-]` as `_`.
    pub fn file_stem(&self) -> String {
        let what = self.mode.as_ref().map_or("baseline".to_string(), Mode::label);
        format!("{}__{what}__{}", self.control, self.phase_label())
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    }
}

/// A TOML basic string.
fn quote(s: &str) -> String {
    let mut q = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            c if c.is_control() => q.push_str(&format!("\\u{:04X}", c as u32)),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    fn netlist(name: &str) -> Netlist {
        sbs_circuit::builtin::load(name).unwrap().unwrap()
    }

    #[test]
    fn every_mode_label_reads_back_to_the_same_mode() {
        let (main, aux) = (netlist("fig5-dc"), netlist("fig8-auxiliary"));
        let modes = modes(
            &main,
            &aux,
            true,
            MachineParts {
                was: true,
                pressure: true,
                p3b: false,
            },
        );
        assert!(modes.len() > 60, "{}", modes.len());
        for m in &modes {
            assert_eq!(&Mode::parse(&m.label()).unwrap(), m, "{}", m.label());
            // the scenario file injects the same fault
            let r = RunSpec {
                control: "fig5-dc".into(),
                vehicle: "mf135".into(),
                speed_kmh: 0.0,
                phase: Phase::Holding,
                mode: Some(m.clone()),
            };
            let sc = sbs_sim::Scenario::parse(&r.scenario_text(false), "x.toml").unwrap();
            if let Mode::Fault { fault, .. } = m {
                assert_eq!(&sc.fault[0].fault, fault, "{}", m.label());
                assert_eq!(sc.fault[0].t_s, 1.05);
            }
        }
        // the relay circuits' elements only on the relay variants
        let ecu = super::modes(&main, &aux, false, MachineParts::default());
        assert!(ecu.iter().all(|m| !matches!(
            m,
            Mode::Fault {
                fault: Fault::Circuit { .. },
                ..
            }
        )));
        assert!(ecu.len() < modes.len());
        // the list is covered: welded contactor, tongues, diodes, aux relief
        for l in [
            "C1:welded",
            "b1:stuck-closed=2",
            "d1:short",
            "aux_relief:stuck-open",
            "supply:drop=0.05",
        ] {
            assert!(modes.iter().any(|m| m.label() == l), "{l}");
        }
    }

    #[test]
    fn the_opposite_press_is_spliced_into_the_lever_timeline() {
        let r = RunSpec {
            control: "fig5-dc".into(),
            vehicle: "mf135".into(),
            speed_kmh: 0.0,
            phase: Phase::Returning,
            mode: Some(Mode::OppositePress),
        };
        let l = r.lever(false);
        let times: Vec<f64> = l.iter().map(|(t, _)| *t).collect();
        assert!(times.windows(2).all(|w| w[0] <= w[1]), "{times:?}");
        assert!(l.contains(&(1.45, "right".to_string())));
        assert!(l.contains(&(1.75, "neutral".to_string())));
        // the scenario parses, with that timeline
        let s = sbs_sim::Scenario::parse(&r.scenario_text(false), "x.toml").unwrap();
        assert_eq!(s.lever.len(), 7);
    }
}
