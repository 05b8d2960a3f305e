//! The FMU's variables and its `modelDescription.xml`, generated from the project's
//! own tables: the inputs of [`sbs_sim::system::ExternalInputs`], the trace's columns
//! ([`sbs_sim::trace::COLUMNS`]) as outputs, and every numeric key of the vehicle file
//! ([`sbs_config::registry::fields`]) plus the scenario's `engine_speed_rpm` as
//! parameters, with the units and ranges those tables declare.

use sbs_config::registry;
use sbs_config::schema::{Kind, Range};
use sbs_config::Vehicle;
use sbs_sim::trace::COLUMN_DOCS;

/// The FMU's model identifier: the shared library is `binaries/linux64/sbs.so`.
pub const MODEL_IDENTIFIER: &str = "sbs";

/// The co-simulation's logic step, s: every communication step must be a whole number
/// of these (docs/simulation.md: relays, sensors and coils tick at 1 ms).
pub const LOGIC_STEP_S: f64 = 1e-3;

/// FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer`.
    Integer,
    /// `fmi2Boolean`.
    Boolean,
}

/// An input the importer sets; held over each 1 ms tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// Lever travel, mm, + = left (b1).
    LeverTravelMm,
    /// Vehicle speed, km/h.
    SpeedKmh,
    /// Auxiliary start switch: +1 left, −1 right, 0 none.
    AuxSwitch,
    /// Engine (main pump) running.
    EngineOn,
    /// Main supply on.
    SupplyOn,
    /// Auxiliary supply on.
    AuxSupplyOn,
    /// With `--control none`: a coil's drive (index in [`sbs_control::Coil::ALL`]) or,
    /// at index [`sbs_control::COILS`], the auxiliary motor relay's, as a fraction of
    /// the supply feeding it, 0..1.
    Drive(usize),
}

/// The controller name that makes the host the controller: the coil drives are inputs.
pub const HOST_CONTROL: &str = "none";

/// The drive inputs of `--control none`, in [`Input::Drive`] index order.
pub const DRIVE_INPUTS: [(&str, &str); 7] = [
    (
        "sa_drive",
        "main valve coil S-A drive (steers left), fraction of the main supply 0..1",
    ),
    (
        "sb_drive",
        "main valve coil S-B drive (steers right), fraction of the main supply 0..1",
    ),
    (
        "aux_sa_drive",
        "auxiliary valve left coil drive, fraction of the auxiliary supply 0..1",
    ),
    (
        "aux_sb_drive",
        "auxiliary valve right coil drive, fraction of the auxiliary supply 0..1",
    ),
    (
        "v1_drive",
        "shut-off solenoid V1 drive, fraction of the auxiliary supply 0..1",
    ),
    (
        "v2_drive",
        "shut-off solenoid V2 drive, fraction of the auxiliary supply 0..1",
    ),
    (
        "aux_motor_drive",
        "auxiliary motor-pump M relay, fraction of the auxiliary supply 0..1",
    ),
];

/// Where a variable's value comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Role {
    /// An input.
    Input(Input),
    /// An output: index into [`sbs_sim::trace::TraceRow::values`].
    Trace(usize),
    /// An output: the number of latched diagnostic codes.
    DiagCount,
    /// A parameter: a numeric key of the vehicle file.
    Vehicle(&'static str),
    /// A parameter: the scenario's engine speed.
    EngineSpeed,
}

/// One scalar variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Var {
    /// Name in the model description (vehicle keys keep their dotted form).
    pub name: String,
    /// Value reference (unique over all types).
    pub vr: u32,
    /// Base type.
    pub ty: Type,
    /// What it is.
    pub role: Role,
    /// Unit as the project writes it, empty for none.
    pub unit: &'static str,
    /// Description.
    pub description: String,
    /// Allowed range (parameters).
    pub range: Option<Range>,
}

impl Var {
    /// `input`, `output` or `parameter`.
    pub fn causality(&self) -> &'static str {
        match self.role {
            Role::Input(_) => "input",
            Role::Trace(_) | Role::DiagCount => "output",
            Role::Vehicle(_) | Role::EngineSpeed => "parameter",
        }
    }
}

/// The input table: name, input, type, unit, description.
const INPUTS: [(&str, Input, Type, &str, &str); 6] = [
    (
        "lever_travel_mm",
        Input::LeverTravelMm,
        Type::Real,
        "mm",
        "lever travel, + = left (presses b1), - = right (b2); sampled at the start of each 1 ms tick",
    ),
    (
        "speed_kmh",
        Input::SpeedKmh,
        Type::Real,
        "km/h",
        "vehicle speed, + = forward",
    ),
    (
        "aux_switch",
        Input::AuxSwitch,
        Type::Integer,
        "",
        "auxiliary start switch held (paper Fig 8): +1 left, -1 right, 0 none",
    ),
    (
        "engine_on",
        Input::EngineOn,
        Type::Boolean,
        "",
        "engine (main pump) running",
    ),
    (
        "supply_on",
        Input::SupplyOn,
        Type::Boolean,
        "",
        "main supply (battery) connected",
    ),
    (
        "aux_supply_on",
        Input::AuxSupplyOn,
        Type::Boolean,
        "",
        "auxiliary supply connected",
    ),
];

/// Trace columns that are not outputs: time is the FMU's own, the lever travel and the
/// speed are inputs, `diag` is text (its count is `diag_count`).
const NOT_OUTPUTS: [&str; 4] = ["t_s", "lever_travel_mm", "speed_kmh", "diag"];

/// Trace columns that are Booleans.
const BOOLEAN_COLUMNS: [&str; 4] = ["c1_on", "c2_on", "aux_motor_on", "warning_on"];

/// The scenario key `engine_speed_rpm` (its unit, range, default and doc).
fn engine_speed_key() -> &'static sbs_sim::scenario_keys::ScenarioKey {
    sbs_sim::scenario_keys::scenario_key("", "engine_speed_rpm")
        .expect("the scenario table has engine_speed_rpm")
}

/// Every variable of the FMU with a controller inside (the relay circuits or the ECU).
pub fn variables() -> Vec<Var> {
    variables_for(false)
}

/// Every variable, in value-reference order: inputs, outputs, parameters. With
/// `host_drives` (`--control none`) the coil drives replace the lever and the
/// auxiliary switch as inputs: the importer's own controller drives the plant.
pub fn variables_for(host_drives: bool) -> Vec<Var> {
    let mut out = Vec::new();
    let mut push = |name: &str, ty, role, unit, description: &str, range| {
        let vr = out.len() as u32;
        out.push(Var {
            name: name.to_string(),
            vr,
            ty,
            role,
            unit,
            description: description.to_string(),
            range,
        });
    };
    for (name, input, ty, unit, doc) in INPUTS {
        if host_drives && matches!(input, Input::LeverTravelMm | Input::AuxSwitch) {
            continue;
        }
        push(name, ty, Role::Input(input), unit, doc, None);
    }
    if host_drives {
        for (i, (name, doc)) in DRIVE_INPUTS.iter().enumerate() {
            push(name, Type::Real, Role::Input(Input::Drive(i)), "", doc, None);
        }
    }
    for (i, &(c, unit, doc)) in COLUMN_DOCS.iter().enumerate() {
        if NOT_OUTPUTS.contains(&c) {
            continue;
        }
        let ty = if BOOLEAN_COLUMNS.contains(&c) {
            Type::Boolean
        } else {
            Type::Real
        };
        push(c, ty, Role::Trace(i), unit, doc, None);
    }
    push(
        "diag_count",
        Type::Integer,
        Role::DiagCount,
        "",
        "number of the controller's latched diagnostic codes (the relay circuits have none)",
        None,
    );
    for f in registry::fields() {
        if let Kind::Number(r) = f.kind {
            push(f.key, Type::Real, Role::Vehicle(f.key), f.unit, f.doc, Some(r));
        }
    }
    let k = engine_speed_key();
    let Kind::Number(r) = k.kind else {
        unreachable!("engine_speed_rpm is numeric")
    };
    push(
        "engine_speed_rpm",
        Type::Real,
        Role::EngineSpeed,
        k.unit,
        k.doc,
        Some(r),
    );
    out
}

/// The scenario's default engine speed, rpm.
pub fn default_engine_speed_rpm() -> f64 {
    engine_speed_key()
        .default
        .parse()
        .expect("the default engine speed is a number")
}

/// FNV-1a, 64 bit, seeded.
fn fnv(seed: u64, bytes: &[u8]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325 ^ seed;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The GUID: a hash of the variables' names, types, causalities and value references
/// (and the crate version), so a binary built from other tables refuses a model
/// description that does not match it. Start values are not part of it: they are
/// the vehicle's, read from the FMU's resources.
pub fn guid() -> String {
    guid_for(false)
}

/// The GUID of the FMU with (`true`) or without the coil drives as inputs.
pub fn guid_for(host_drives: bool) -> String {
    let mut text = format!("sbs-fmu {}\n", env!("CARGO_PKG_VERSION"));
    for v in variables_for(host_drives) {
        text.push_str(&format!("{} {} {:?} {}\n", v.vr, v.name, v.ty, v.causality()));
    }
    let a = fnv(0, text.as_bytes());
    let b = fnv(0x5bd1_e995, text.as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            c => o.push(c),
        }
    }
    o
}

/// A number as the model description writes it (shortest round trip).
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// Base-unit exponents and factor of a unit the project uses, where the FMI base units
/// (kg, m, s, A, K, mol, cd, rad) express it.
fn base_unit(unit: &str) -> Option<String> {
    let (attrs, factor) = match unit {
        "m" => ("m=\"1\"", 1.0),
        "mm" => ("m=\"1\"", 1e-3),
        "s" => ("s=\"1\"", 1.0),
        "A" => ("A=\"1\"", 1.0),
        "V" => ("kg=\"1\" m=\"2\" s=\"-3\" A=\"-1\"", 1.0),
        "W" => ("kg=\"1\" m=\"2\" s=\"-3\"", 1.0),
        "N" => ("kg=\"1\" m=\"1\" s=\"-2\"", 1.0),
        "bar" => ("kg=\"1\" m=\"-1\" s=\"-2\"", 1e5),
        "deg" => ("rad=\"1\"", core::f64::consts::PI / 180.0),
        "km/h" => ("m=\"1\" s=\"-1\"", 1.0 / 3.6),
        "kg" => ("kg=\"1\"", 1.0),
        _ => return None,
    };
    Some(if factor == 1.0 {
        format!("<BaseUnit {attrs}/>")
    } else {
        format!("<BaseUnit {attrs} factor=\"{}\"/>", num(factor))
    })
}

/// The model description for an FMU built on `vehicle` with the controller `control`
/// (a relay circuit's name, `ecu`, or `none` for the coil drives as inputs): start
/// values are the vehicle's.
pub fn model_description(vehicle: &Vehicle, control: &str) -> String {
    let host = control == HOST_CONTROL;
    let vars = variables_for(host);
    let mut units: Vec<&str> = vars.iter().map(|v| v.unit).filter(|u| !u.is_empty()).collect();
    units.sort_unstable();
    units.dedup();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"sbs\" guid=\"{}\" \
         description=\"{}\" generationTool=\"sbs fmu export {}\" \
         variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n",
        guid_for(host),
        xml_escape(&format!(
            "steer-by-switch steering system (vehicle {}, control {control}): controller, machine, hydraulics, linkage, vehicle",
            vehicle.name()
        )),
        env!("CARGO_PKG_VERSION"),
    ));
    x.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" canHandleVariableCommunicationStepSize=\"true\" \
         canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
         canInterpolateInputs=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\"/>\n"
    ));
    x.push_str("  <UnitDefinitions>\n");
    for u in &units {
        match base_unit(u) {
            Some(b) => x.push_str(&format!("    <Unit name=\"{}\">{b}</Unit>\n", xml_escape(u))),
            None => x.push_str(&format!("    <Unit name=\"{}\"/>\n", xml_escape(u))),
        }
    }
    x.push_str("  </UnitDefinitions>\n");
    x.push_str(&format!(
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"6.0\" stepSize=\"{}\"/>\n",
        num(LOGIC_STEP_S)
    ));
    x.push_str("  <ModelVariables>\n");
    for v in &vars {
        let variability = match v.role {
            Role::Vehicle(_) | Role::EngineSpeed => "fixed",
            Role::Input(_) | Role::Trace(_) | Role::DiagCount => {
                if v.ty == Type::Real {
                    "continuous"
                } else {
                    "discrete"
                }
            }
        };
        let initial = match v.role {
            Role::Vehicle(_) | Role::EngineSpeed => " initial=\"exact\"",
            Role::Trace(_) | Role::DiagCount => " initial=\"calculated\"",
            Role::Input(_) => "",
        };
        x.push_str(&format!(
            "    <!-- {} --><ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{variability}\"{initial}>\n",
            v.vr,
            xml_escape(&v.name),
            v.vr,
            xml_escape(&v.description),
            v.causality(),
        ));
        let start = match v.role {
            Role::Input(i) => Some(match i {
                Input::LeverTravelMm | Input::SpeedKmh | Input::AuxSwitch => "0".to_string(),
                Input::Drive(_) => "0.0".to_string(),
                Input::EngineOn | Input::SupplyOn | Input::AuxSupplyOn => "true".to_string(),
            }),
            Role::Vehicle(k) => Some(num(vehicle.number(k))),
            Role::EngineSpeed => Some(num(default_engine_speed_rpm())),
            Role::Trace(_) | Role::DiagCount => None,
        };
        let mut attrs = String::new();
        if !v.unit.is_empty() {
            attrs.push_str(&format!(" unit=\"{}\"", xml_escape(v.unit)));
        }
        if let Some(r) = v.range {
            if let Some((lo, _)) = r.min {
                attrs.push_str(&format!(" min=\"{}\"", num(lo)));
            }
            if let Some((hi, _)) = r.max {
                attrs.push_str(&format!(" max=\"{}\"", num(hi)));
            }
        }
        if v.role == Role::Input(Input::AuxSwitch) {
            attrs.push_str(" min=\"-1\" max=\"1\"");
        }
        if matches!(v.role, Role::Input(Input::Drive(_))) {
            attrs.push_str(" min=\"0.0\" max=\"1.0\"");
        }
        if let Some(s) = start {
            attrs.push_str(&format!(" start=\"{s}\""));
        }
        let tag = match v.ty {
            Type::Real => "Real",
            Type::Integer => "Integer",
            Type::Boolean => "Boolean",
        };
        x.push_str(&format!("      <{tag}{attrs}/>\n    </ScalarVariable>\n"));
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    for v in vars.iter().filter(|v| v.causality() == "output") {
        x.push_str(&format!("      <Unknown index=\"{}\"/>\n", v.vr + 1));
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for v in vars.iter().filter(|v| v.causality() == "output") {
        x.push_str(&format!("      <Unknown index=\"{}\"/>\n", v.vr + 1));
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use sbs_sim::trace::COLUMNS;

    #[test]
    fn every_vehicle_number_is_a_parameter_and_every_output_column_an_output() {
        let vars = variables();
        let numeric = registry::fields()
            .filter(|f| matches!(f.kind, Kind::Number(_)))
            .count();
        let params = vars.iter().filter(|v| matches!(v.role, Role::Vehicle(_))).count();
        assert_eq!(params, numeric);
        assert!(numeric > 50, "the vehicle file has many numeric keys");
        let outputs = vars.iter().filter(|v| v.causality() == "output").count();
        // the trace's columns less time, the two inputs and the text column, plus the count
        assert_eq!(outputs, COLUMNS.len() - 4 + 1);
        let mut names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), vars.len(), "names are unique");
        assert!(vars.iter().enumerate().all(|(i, v)| v.vr as usize == i));
    }

    #[test]
    fn the_guid_is_stable_and_shaped_like_one() {
        let g = guid();
        assert_eq!(g, guid());
        assert_eq!(g.len(), 38);
        assert!(g.starts_with('{') && g.ends_with('}'));
        assert_eq!(g.matches('-').count(), 4);
    }

    #[test]
    fn base_units_convert_to_si() {
        // 1 bar = 1e5 Pa, 1 km/h = 1/3.6 m/s: independent of the code's table
        assert!(base_unit("bar").unwrap().contains("factor=\"100000.0\""));
        assert!(base_unit("km/h").unwrap().contains("0.2777777777777778"));
    }
}
