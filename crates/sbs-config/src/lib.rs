//! Vehicle description files for steer-by-switch.
//!
//! A vehicle file is TOML; its keys are declared in [`schema`] with unit and allowed
//! values. [`parse_vehicle`] checks every key (unknown keys with the nearest valid
//! one, types, missing keys, non-physical values) and reports the file, line,
//! column, key and what was expected. The built-in default vehicle is the paper's
//! Massey-Ferguson 135, shipped as `vehicles/mf135.toml` and compiled in.
#![warn(missing_docs)]

pub mod ecu_fields;
pub mod error;
pub mod plant_fields;
pub mod registry;
pub mod schema;

use std::collections::BTreeMap;
use std::path::Path;

pub use error::{ConfigError, SourceError};
use schema::{FieldSpec, Kind};

/// One value of a vehicle file, in the units of its key.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number.
    Number(f64),
    /// A string (also a choice).
    Text(String),
    /// A boolean.
    Bool(bool),
}

/// A validated vehicle description: a value for every key of the [`schema`].
///
/// Two vehicles are equal when their values are; where the values came from
/// ([`Vehicle::defaulted_sections`]) is not part of the comparison.
#[derive(Debug, Clone)]
pub struct Vehicle {
    values: BTreeMap<&'static str, Value>,
    /// Optional sections the file left out, filled from the defaults, in schema order.
    defaulted: Vec<&'static str>,
}

impl PartialEq for Vehicle {
    fn eq(&self, other: &Self) -> bool {
        self.values == other.values
    }
}

/// Built-in vehicles: (name, file text). `mf135` is the paper's tractor; `mf135-was` the
/// same with a wheel-angle sensor and a main-line pressure transducer (the signals a
/// software controller reads; the relay circuits read neither).
pub const BUILTIN_VEHICLES: &[(&str, &str)] = &[
    ("mf135", include_str!("../../../vehicles/mf135.toml")),
    ("mf135-was", include_str!("../../../vehicles/mf135-was.toml")),
];

/// Name of the built-in default vehicle.
pub const DEFAULT_VEHICLE: &str = "mf135";

impl Vehicle {
    /// The built-in default vehicle (the paper's Massey-Ferguson 135).
    pub fn builtin_default() -> Vehicle {
        Self::builtin(DEFAULT_VEHICLE).expect("the built-in default vehicle is valid (tested)")
    }

    /// A built-in vehicle by name.
    pub fn builtin(name: &str) -> Result<Vehicle, ConfigError> {
        match BUILTIN_VEHICLES.iter().find(|(n, _)| *n == name) {
            Some((n, text)) => parse_vehicle(text, &format!("<built-in {n}>"), None),
            None => Err(ConfigError::new(name, "no such built-in vehicle")
                .expected(format!("a file path or one of: {}", builtin_names().join(", ")))),
        }
    }

    /// Load from a file path, or a built-in name when no such file exists.
    pub fn load(path_or_name: &str) -> Result<Vehicle, ConfigError> {
        let path = Path::new(path_or_name);
        let builtin = BUILTIN_VEHICLES.iter().any(|(n, _)| *n == path_or_name);
        if !path.exists() && !builtin {
            return Err(
                ConfigError::new(path_or_name, "no such vehicle file or built-in vehicle").expected(format!(
                    "a vehicle file (TOML) or one of: {}",
                    builtin_names().join(", ")
                )),
            );
        }
        if path.is_dir() {
            return Err(
                ConfigError::new(path_or_name, "is a directory, not a vehicle file").expected(format!(
                    "a vehicle file (TOML) or one of: {}",
                    builtin_names().join(", ")
                )),
            );
        }
        if path.exists() {
            let text = std::fs::read_to_string(path)
                .map_err(|e| ConfigError::new(path_or_name, format!("cannot read the vehicle file: {e}")))?;
            parse_vehicle(&text, path_or_name, Some(&Self::builtin_default()))
        } else {
            Self::builtin(path_or_name)
        }
    }

    /// The vehicle's name.
    pub fn name(&self) -> &str {
        self.text("name")
    }

    /// The number at `key`. Panics if the schema has no such numeric key: callers name
    /// keys from the schema, and tests cover every such call.
    pub fn number(&self, key: &str) -> f64 {
        match self.values.get(key) {
            Some(Value::Number(x)) => *x,
            other => panic!("vehicle key {key} is not a number in the schema: {other:?}"),
        }
    }

    /// The string at `key` (text or choice). Panics like [`Vehicle::number`].
    pub fn text(&self, key: &str) -> &str {
        match self.values.get(key) {
            Some(Value::Text(s)) => s,
            other => panic!("vehicle key {key} is not text in the schema: {other:?}"),
        }
    }

    /// The boolean at `key`. Panics like [`Vehicle::number`].
    pub fn flag(&self, key: &str) -> bool {
        match self.values.get(key) {
            Some(Value::Bool(b)) => *b,
            other => panic!("vehicle key {key} is not a boolean in the schema: {other:?}"),
        }
    }

    /// The value at `key`, if the schema has it.
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.values.get(key)
    }

    /// The optional sections (`[hydraulics]`, `[linkage]`, `[sensors]`, `[vehicle]`)
    /// the file left out and [`parse_vehicle`] filled from its defaults (for
    /// [`Vehicle::load`]: the built-in default vehicle's), in schema order; empty for
    /// a file that gives every section. A user who wrote only the analysis sections is
    /// told from this which built-in values their simulation runs on (issue 15).
    /// Keys set later ([`Vehicle::set_numbers`]) do not change it: it says how the
    /// vehicle was loaded.
    pub fn defaulted_sections(&self) -> &[&'static str] {
        &self.defaulted
    }

    /// Set a numeric key (for sweeps), checking the key and its range. `origin` names
    /// where the value comes from in error messages (e.g. `--sweep`).
    pub fn set_number(&mut self, key: &str, value: f64, origin: &str) -> Result<(), ConfigError> {
        self.set_numbers(&[(key, value)], origin)
    }

    /// Set several numeric keys at once, each checked against its range, then the
    /// plant's cross-field checks once on the result (a design changes a bore, a stroke
    /// and the sensors together; one at a time, an intermediate mix could be refused).
    /// Nothing changes on an error.
    pub fn set_numbers(&mut self, values: &[(&str, f64)], origin: &str) -> Result<(), ConfigError> {
        let mut changed = self.clone();
        for &(key, value) in values {
            let spec = registry::field(key).ok_or_else(|| unknown_key(origin, key))?;
            let Kind::Number(range) = spec.kind else {
                return Err(
                    ConfigError::new(origin, "this key is not numeric and cannot be swept")
                        .key(key)
                        .expected(spec.expected()),
                );
            };
            if !range.contains(value) {
                return Err(ConfigError::new(origin, format!("value {value} is out of range"))
                    .key(key)
                    .expected(range.describe(spec.unit)));
            }
            changed.values.insert(spec.key, Value::Number(value));
        }
        // The plant's cross-field checks (a half stroke the kingpin arm cannot take, …).
        if let Err(e) = changed.plant_params() {
            let err = changed.plant_error(&e, origin);
            let with = values
                .iter()
                .map(|(k, v)| format!("{k} = {v}"))
                .collect::<Vec<_>>()
                .join(", ");
            return Err(ConfigError::new(origin, format!("with {with}: {}", err.message))
                .key(err.key.clone().unwrap_or_default())
                .expected(
                    err.expected
                        .clone()
                        .unwrap_or_else(|| "a value the plant accepts".into()),
                ));
        }
        *self = changed;
        Ok(())
    }

    /// Set a text key (e.g. `name`), checking that the schema has it as text.
    pub fn set_text(&mut self, key: &str, value: &str) -> Result<(), ConfigError> {
        let spec = registry::field(key).ok_or_else(|| unknown_key("set_text", key))?;
        match self.values.get(spec.key) {
            Some(Value::Text(_)) => {
                self.values.insert(spec.key, Value::Text(value.to_string()));
                Ok(())
            }
            _ => Err(ConfigError::new("set_text", "this key is not text").key(key)),
        }
    }

    /// The analysis parameters in SI units.
    pub fn core_params(&self) -> sbs_core::params::VehicleParams {
        use sbs_core::params::*;
        let n = |k: &str| self.number(k);
        VehicleParams {
            axle: Axle {
                load_n: n("axle.load_n"),
                tyre_width_m: n("axle.tyre_width_m"),
                kingpin_offset_m: n("axle.kingpin_offset_m"),
                tyre_road_friction: n("axle.tyre_road_friction"),
                kingpin_arm_m: n("axle.kingpin_arm_m"),
                steered_mass_kg: n("axle.steered_mass_kg"),
                rack_friction: n("axle.rack_friction"),
            },
            manoeuvre: Manoeuvre {
                wheel_angle_rad: n("manoeuvre.wheel_angle_deg").to_radians(),
                turn_time_s: n("manoeuvre.turn_time_s"),
            },
            mechanical: Mechanical {
                pinion_radius_m: n("mechanical.pinion_radius_m"),
                steering_wheel_radius_m: n("mechanical.steering_wheel_radius_m"),
                steering_wheel_mass_kg: n("mechanical.steering_wheel_mass_kg"),
                column_mass_kg: n("mechanical.column_mass_kg"),
                column_radius_m: n("mechanical.column_radius_m"),
            },
            power_steering: PowerSteering {
                torsion_bar_stiffness_nm_per_rad: n("power_steering.torsion_bar_stiffness_nm_per_rad"),
                torsion_bar_twist_rad: n("power_steering.torsion_bar_twist_rad"),
                lock_to_lock_turns: n("power_steering.lock_to_lock_turns"),
            },
            switch_lever: SwitchLever {
                lever_radius_m: n("switch_lever.lever_radius_m"),
                lever_travel_m: n("switch_lever.lever_travel_m"),
                lever_mass_kg: n("switch_lever.lever_mass_kg"),
                lever_diameter_m: n("switch_lever.lever_diameter_m"),
                lever_length_m: n("switch_lever.lever_length_m"),
                switch_spring_n_per_m: n("switch_lever.switch_spring_n_per_m"),
                press_time_s: n("switch_lever.press_time_s"),
            },
        }
    }

    /// The description as TOML, every key with its unit and meaning as a comment.
    /// The output is a valid vehicle file that loads back to the same vehicle.
    pub fn to_toml(&self) -> String {
        let mut out = String::from("# steer-by-switch vehicle description (sbs vehicle show)\n");
        for f in registry::fields().filter(|f| f.section().is_empty()) {
            push_line(&mut out, f, &self.values[f.key]);
        }
        for s in registry::sections() {
            out.push_str(&format!("\n[{}]  # {}\n", s.name, s.doc));
            for f in registry::fields().filter(|f| f.section() == s.name) {
                push_line(&mut out, f, &self.values[f.key]);
            }
        }
        out
    }
}

fn push_line(out: &mut String, f: &FieldSpec, v: &Value) {
    let value = match v {
        // `{:?}` prints the shortest text that reads back to the same f64, with a `.0` on integers.
        Value::Number(x) => format!("{x:?}"),
        Value::Text(s) => toml_edit::Value::from(s.as_str()).to_string().trim().to_string(),
        Value::Bool(b) => b.to_string(),
    };
    let unit = if f.unit.is_empty() {
        String::new()
    } else {
        format!(" [{}]", f.unit)
    };
    out.push_str(&format!("{} = {}  # {}{}\n", f.name(), value, f.doc, unit));
}

/// Names of the built-in vehicles.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN_VEHICLES.iter().map(|(n, _)| *n).collect()
}

/// An unknown-key error for `key`, suggesting the candidate nearest to `word`;
/// `valid` says what would have been accepted.
fn unknown<'a>(
    file: &str,
    key: String,
    message: &str,
    word: &str,
    valid: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> ConfigError {
    let e = ConfigError::new(file, message).key(key);
    match error::nearest(word, candidates) {
        Some(near) => e.expected(format!("{valid}; did you mean `{near}`?")),
        None => e.expected(format!("{valid} (see `sbs vehicle show` for all keys)")),
    }
}

/// A dotted key (`--sweep`) that the schema does not have.
fn unknown_key(file: &str, key: &str) -> ConfigError {
    unknown(
        file,
        key.to_string(),
        "unknown key",
        key,
        "a valid key",
        registry::fields().map(|f| f.key),
    )
}

/// Parse and validate a vehicle file. `file` names it in errors. Optional sections
/// the file leaves out are taken from `defaults` (when given).
pub fn parse_vehicle(text: &str, file: &str, defaults: Option<&Vehicle>) -> Result<Vehicle, ConfigError> {
    let doc = toml_edit::ImDocument::parse(text).map_err(|e| {
        ConfigError::new(file, format!("invalid TOML: {}", e.message().trim())).at_span(text, e.span())
    })?;
    let root = doc.as_table();
    let mut values = BTreeMap::new();
    // Where each key's value is, for the cross-field checks at the end.
    let mut spans: BTreeMap<&'static str, usize> = BTreeMap::new();

    for (name, item) in root.iter() {
        let key_span = root.get_key_value(name).and_then(|(k, _)| k.span());
        if let Some(spec) = registry::field(name).filter(|f| f.section().is_empty()) {
            values.insert(spec.key, read_value(spec, item, text, file)?);
            if let Some(span) = item.span() {
                spans.insert(spec.key, span.start);
            }
        } else if registry::section(name).is_some() {
            let table = item.as_table_like().ok_or_else(|| {
                ConfigError::new(file, "expected a table")
                    .key(name)
                    .expected(format!("a [{name}] section"))
                    .at_span(text, item.span().or(key_span.clone()))
            })?;
            for (sub, sub_item) in table.iter() {
                let dotted = format!("{name}.{sub}");
                let sub_span = table.get_key_value(sub).and_then(|(k, _)| k.span());
                match registry::field(&dotted) {
                    Some(spec) => {
                        values.insert(spec.key, read_value(spec, sub_item, text, file)?);
                        if let Some(span) = sub_item.span() {
                            spans.insert(spec.key, span.start);
                        }
                    }
                    None => return Err(unknown_in_section(file, name, sub).at_span(text, sub_span)),
                }
            }
        } else {
            return Err(unknown_top_level(file, name).at_span(text, key_span));
        }
    }

    for f in registry::fields() {
        if values.contains_key(f.key) {
            continue;
        }
        let section = f.section();
        let section_present = !section.is_empty() && root.contains_key(section);
        let optional = registry::section(section).is_some_and(|s| s.optional);
        if let Some(v) = registry::key_default(f.key) {
            // a key that may be left out on its own ([ecu]): its built-in value
            values.insert(f.key, v);
            continue;
        }
        match defaults {
            Some(d) if optional && !section_present => {
                values.insert(f.key, d.values[f.key].clone());
            }
            _ => {
                let span = if section_present {
                    root.get(section).and_then(|i| i.span())
                } else {
                    None
                };
                let where_ = if section.is_empty() {
                    "at the top of the file".to_string()
                } else if section_present {
                    format!("in [{section}]")
                } else {
                    format!("in a [{section}] section (the section is missing)")
                };
                return Err(ConfigError::new(file, format!("missing key {where_}"))
                    .key(f.key)
                    .expected(f.expected())
                    .at(text, span.map_or(text.len(), |s| s.start)));
            }
        }
    }
    let defaulted = registry::sections()
        .filter(|s| s.optional && !root.contains_key(s.name) && defaults.is_some())
        // a section whose keys default one by one is not a section taken from the
        // default vehicle
        .filter(|s| {
            registry::fields()
                .filter(|f| f.section() == s.name)
                .any(|f| registry::key_default(f.key).is_none())
        })
        .map(|s| s.name)
        .collect();
    let vehicle = Vehicle { values, defaulted };
    // The plant's cross-field checks, so every command (`analyze` too) refuses a
    // vehicle the simulation could not build. The error points at the key it names
    // or, when the file leaves that key to the defaults, at the section or the top.
    if let Err(e) = vehicle.plant_params() {
        let err = vehicle.plant_error(&e, file);
        let offset = err
            .key
            .as_deref()
            .and_then(|k| {
                spans.get(k).copied().or_else(|| {
                    root.get(k.split('.').next()?)
                        .and_then(|i| i.span())
                        .map(|s| s.start)
                })
            })
            .unwrap_or(0);
        return Err(err.at(text, offset));
    }
    // The software controller's cross-field checks, located like the plant's.
    if let Err(e) = vehicle.ecu_params() {
        let offset = spans
            .get(e.key)
            .copied()
            .or_else(|| root.get("ecu").and_then(|i| i.span()).map(|s| s.start))
            .unwrap_or(0);
        return Err(vehicle.ecu_error(&e, file).at(text, offset));
    }
    Ok(vehicle)
}

fn unknown_top_level(file: &str, name: &str) -> ConfigError {
    let candidates = registry::sections().map(|s| s.name).chain(
        registry::fields()
            .filter(|f| f.section().is_empty())
            .map(|f| f.key),
    );
    unknown(
        file,
        name.to_string(),
        "unknown key or section",
        name,
        "a valid key or [section]",
        candidates,
    )
}

fn unknown_in_section(file: &str, section: &str, sub: &str) -> ConfigError {
    let names = registry::fields()
        .filter(|f| f.section() == section)
        .map(|f| f.name());
    unknown(
        file,
        format!("{section}.{sub}"),
        "unknown key",
        sub,
        &format!("a valid key of [{section}]"),
        names,
    )
}

fn read_value(
    spec: &FieldSpec,
    item: &toml_edit::Item,
    text: &str,
    file: &str,
) -> Result<Value, ConfigError> {
    let err = |msg: String| {
        ConfigError::new(file, msg)
            .key(spec.key)
            .expected(spec.expected())
            .at_span(text, item.span())
    };
    let value = item.as_value();
    match spec.kind {
        Kind::Number(range) => {
            let x = match value {
                Some(toml_edit::Value::Float(f)) => *f.value(),
                Some(toml_edit::Value::Integer(i)) => *i.value() as f64,
                _ => return Err(err(format!("wrong type: found {}", type_name(item)))),
            };
            if range.contains(x) {
                Ok(Value::Number(x))
            } else {
                Err(err(format!("value {x} is out of range")))
            }
        }
        Kind::Text => match value.and_then(|v| v.as_str()) {
            Some(s) => Ok(Value::Text(s.to_string())),
            None => Err(err(format!("wrong type: found {}", type_name(item)))),
        },
        Kind::Bool => match value.and_then(|v| v.as_bool()) {
            Some(b) => Ok(Value::Bool(b)),
            None => Err(err(format!("wrong type: found {}", type_name(item)))),
        },
        Kind::Choice(options) => match value.and_then(|v| v.as_str()) {
            Some(s) if options.contains(&s) => Ok(Value::Text(s.to_string())),
            Some(s) => Err(err(format!("`{s}` is not a valid choice"))),
            None => Err(err(format!("wrong type: found {}", type_name(item)))),
        },
    }
}

fn type_name(item: &toml_edit::Item) -> &'static str {
    match item {
        toml_edit::Item::None => "nothing",
        toml_edit::Item::Table(_) => "a table",
        toml_edit::Item::ArrayOfTables(_) => "an array of tables",
        toml_edit::Item::Value(v) => match v {
            toml_edit::Value::String(_) => "a string",
            toml_edit::Value::Integer(_) => "an integer",
            toml_edit::Value::Float(_) => "a float",
            toml_edit::Value::Boolean(_) => "a boolean",
            toml_edit::Value::Datetime(_) => "a date-time",
            toml_edit::Value::Array(_) => "an array",
            toml_edit::Value::InlineTable(_) => "an inline table",
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sbs_core::params::VehicleParams;

    const MF: &str = include_str!("../../../vehicles/mf135.toml");

    #[test]
    fn builtin_default_is_the_papers_tractor_as_in_the_core() {
        let v = Vehicle::builtin_default();
        assert_eq!(v.name(), "Massey-Ferguson 135 (paper)");
        let p = v.core_params();
        let c = VehicleParams::MF135;
        // degrees → radians may differ in the last bit from the core constant's own expression
        assert!((p.manoeuvre.wheel_angle_rad - c.manoeuvre.wheel_angle_rad).abs() < 1e-15);
        let mut p2 = p;
        p2.manoeuvre.wheel_angle_rad = c.manoeuvre.wheel_angle_rad;
        assert_eq!(p2, c);
    }

    #[test]
    fn show_output_loads_back_to_the_same_vehicle() {
        let v = Vehicle::builtin_default();
        let text = v.to_toml();
        let back = parse_vehicle(&text, "shown", None).unwrap();
        assert_eq!(back, v);
    }

    fn err_of(text: &str) -> ConfigError {
        parse_vehicle(text, "t.toml", None).unwrap_err()
    }

    #[test]
    fn unknown_key_names_line_column_and_nearest() {
        let text = MF.replace("load_n = 9813.3", "lod_n = 9813.3");
        let e = err_of(&text);
        let line = text.lines().position(|l| l.starts_with("lod_n")).unwrap() + 1;
        assert_eq!((e.line, e.column), (Some(line), Some(1)));
        assert_eq!(e.key.as_deref(), Some("axle.lod_n"));
        assert!(e.expected.as_deref().unwrap().contains("`load_n`"));
    }

    #[test]
    fn wrong_type_is_reported_at_the_value() {
        let text = MF.replace("load_n = 9813.3", "load_n = \"heavy\"");
        let e = err_of(&text);
        assert!(e.message.contains("wrong type: found a string"), "{e}");
        assert_eq!(e.column, Some(10));
        assert_eq!(e.key.as_deref(), Some("axle.load_n"));
    }

    #[test]
    fn missing_key_names_its_section() {
        let text = MF.replace("kingpin_arm_m = 0.155      # r_K\n", "");
        let e = err_of(&text);
        assert_eq!(e.key.as_deref(), Some("axle.kingpin_arm_m"));
        assert!(e.message.contains("missing key in [axle]"), "{e}");
        assert!(e.line.is_some());
    }

    #[test]
    fn non_physical_values_are_rejected_with_their_range() {
        for (from, to, key, expected) in [
            (
                "steered_mass_kg = 40.0",
                "steered_mass_kg = 0.0",
                "axle.steered_mass_kg",
                "0 < x ≤ 10000 kg",
            ),
            (
                "tyre_road_friction = 0.7",
                "tyre_road_friction = 2.5",
                "axle.tyre_road_friction",
                "0 ≤ x ≤ 2",
            ),
            (
                "wheel_angle_deg = 60.0",
                "wheel_angle_deg = 90.0",
                "manoeuvre.wheel_angle_deg",
                "0 < x < 90 deg",
            ),
            (
                "turn_time_s = 1.0",
                "turn_time_s = -1.0",
                "manoeuvre.turn_time_s",
                "0.01 ≤ x ≤ 600 s",
            ),
            (
                "switch_spring_n_per_m = 1000.0",
                "switch_spring_n_per_m = nan",
                "switch_lever.switch_spring_n_per_m",
                "0 < x ≤ 1000000 N/m",
            ),
        ] {
            let e = err_of(&MF.replace(from, to));
            assert_eq!(e.key.as_deref(), Some(key));
            assert!(e.expected.as_deref().unwrap().contains(expected), "{e}");
        }
    }

    /// Issue 16 item 1: `load_n = 1e308` was accepted and the analysis printed `inf`.
    #[test]
    fn an_axle_load_of_1e308_is_refused_with_its_ceiling() {
        let e = err_of(&MF.replace("load_n = 9813.3", "load_n = 1e308"));
        assert_eq!(e.key.as_deref(), Some("axle.load_n"), "{e}");
        assert_eq!(
            e.expected.as_deref(),
            Some("a finite number 0 < x ≤ 1000000 N"),
            "{e}"
        );
    }

    #[test]
    fn integers_are_accepted_for_numbers() {
        let v = parse_vehicle(
            &MF.replace("steered_mass_kg = 40.0", "steered_mass_kg = 40"),
            "t",
            None,
        )
        .unwrap();
        assert_eq!(v.number("axle.steered_mass_kg"), 40.0);
    }

    #[test]
    fn syntax_error_has_a_location() {
        let e = err_of("name = \"x\"\n[axle\n");
        assert_eq!(e.line, Some(2));
        assert!(e.message.starts_with("invalid TOML"));
    }

    /// Every single-line mutation of the built-in file (line dropped, value replaced by
    /// junk of another type, key garbled, line duplicated) either loads or gives a
    /// located error: never a panic.
    #[test]
    fn mutated_vehicle_files_never_panic_and_errors_are_located() {
        let junk = [
            "= \"x\"",
            "= -1",
            "= 1e400",
            "= nan",
            "= [1, 2]",
            "= { a = 1 }",
            "= true",
            "=",
            "= 0",
        ];
        let mutations = sbs_testkit::Mutations {
            drop_line: true,
            duplicate_line: true,
            replacements: &junk,
            garble_key: true,
            ..Default::default()
        };
        for text in sbs_testkit::line_mutations(MF, &mutations) {
            if let Err(e) = parse_vehicle(&text, "m.toml", Some(&Vehicle::builtin_default())) {
                assert!(e.line.is_some(), "no location for: {e}");
                let _ = e.to_string();
            }
        }
    }

    /// Issue 16 item 5: a P1 beyond the stroke was reported only when simulating, as
    /// `sensors.p1_position` (no unit, no file, no limit), and `analyze` took the file.
    #[test]
    fn p1_beyond_the_stroke_names_the_key_as_written_its_line_and_limit() {
        let text = MF.replace("p1_position_mm = 136.734", "p1_position_mm = 150.0");
        let e = err_of(&text);
        let line = text
            .lines()
            .position(|l| l.starts_with("p1_position_mm"))
            .unwrap()
            + 1;
        assert_eq!(e.key.as_deref(), Some("sensors.p1_position_mm"), "{e}");
        assert_eq!((e.line, e.column), (Some(line), Some(18)), "{e}");
        assert!(e.message.contains("150 mm"), "{e}");
        // half stroke 140 mm + ring width 4 mm
        assert_eq!(e.expected.as_deref(), Some("|x| ≤ 144.0 mm"), "{e}");
    }

    /// Issue 16 item 5: the trapezoid linkage out of the arms' reach named
    /// `hydraulics.cylinder_half_stroke`, without `_mm`, file, line or limit.
    #[test]
    fn trapezoid_out_of_reach_names_the_half_stroke_key_with_its_limit() {
        let text = MF.replacen("type = \"parallel\"", "type = \"trapezoid\"", 1);
        let e = err_of(&text);
        let line = text
            .lines()
            .position(|l| l.starts_with("cylinder_half_stroke_mm"))
            .unwrap()
            + 1;
        assert_eq!(
            e.key.as_deref(),
            Some("hydraulics.cylinder_half_stroke_mm"),
            "{e}"
        );
        assert_eq!(e.line, Some(line), "{e}");
        // 0.9 · 155 mm · (1 − sin 36°)
        let limit = 0.9 * 155.0 * (1.0 - 36f64.to_radians().sin());
        assert_eq!(
            e.expected.as_deref(),
            Some(format!("x < {limit:.2} mm").as_str()),
            "{e}"
        );
        assert!(e.to_string().starts_with(&format!("t.toml:{line}:")), "{e}");
    }

    /// A cross-field problem with a key the file leaves to the defaults is located at
    /// its section (here the file has no plant sections at all).
    #[test]
    fn a_short_kingpin_arm_against_the_default_stroke_is_located() {
        let core = MF.split("\n# Plant (issue 4)").next().unwrap();
        let text = core.replace("kingpin_arm_m = 0.155", "kingpin_arm_m = 0.1");
        let e = parse_vehicle(&text, "t.toml", Some(&Vehicle::builtin_default())).unwrap_err();
        assert_eq!(
            e.key.as_deref(),
            Some("hydraulics.cylinder_half_stroke_mm"),
            "{e}"
        );
        assert_eq!(e.expected.as_deref(), Some("x < 98.00 mm"), "{e}");
        assert!(e.line.is_some(), "{e}");
    }

    /// Issue 15: a file with the analysis sections only is told which sections it got
    /// from the defaults; a full file and a file with some plant sections are not.
    #[test]
    fn defaulted_sections_are_the_optional_sections_the_file_left_out() {
        let d = Vehicle::builtin_default();
        assert!(d.defaulted_sections().is_empty());
        let core = MF.split("\n# Plant (issue 4)").next().unwrap();
        let v = parse_vehicle(core, "t.toml", Some(&d)).unwrap();
        assert_eq!(
            v.defaulted_sections(),
            ["hydraulics", "linkage", "sensors", "vehicle"]
        );
        assert_eq!(v, d, "same values, so equal");
        let with_vehicle = format!("{core}\n[vehicle]\nwheelbase_m = 2.5\n");
        let w = parse_vehicle(&with_vehicle, "t.toml", Some(&d)).unwrap();
        assert_eq!(w.defaulted_sections(), ["hydraulics", "linkage", "sensors"]);
        assert!(parse_vehicle(MF, "t.toml", Some(&d))
            .unwrap()
            .defaulted_sections()
            .is_empty());
    }

    /// Issue 16 item 5: `--vehicle nosuch` said only "cannot read the vehicle file".
    #[test]
    fn unknown_vehicle_name_lists_the_builtin_vehicles() {
        let e = Vehicle::load("nosuch").unwrap_err();
        assert!(e.expected.as_deref().unwrap().contains("mf135"), "{e}");
        let dir = std::env::temp_dir();
        let e = Vehicle::load(dir.to_str().unwrap()).unwrap_err();
        assert!(e.message.contains("directory"), "{e}");
    }

    #[test]
    fn a_swept_value_the_plant_cannot_take_is_refused_with_its_limit() {
        let mut v = Vehicle::builtin_default();
        let e = v.set_number("axle.kingpin_arm_m", 0.1, "--sweep").unwrap_err();
        assert_eq!(
            e.key.as_deref(),
            Some("hydraulics.cylinder_half_stroke_mm"),
            "{e}"
        );
        assert!(e.message.contains("axle.kingpin_arm_m = 0.1"), "{e}");
        assert_eq!(v, Vehicle::builtin_default(), "unchanged on error");
    }

    #[test]
    fn set_number_checks_key_and_range() {
        let mut v = Vehicle::builtin_default();
        v.set_number("axle.load_n", 2000.0, "--sweep").unwrap();
        assert_eq!(v.core_params().axle.load_n, 2000.0);
        let e = v.set_number("axle.lod_n", 1.0, "--sweep").unwrap_err();
        assert!(e.expected.as_deref().unwrap().contains("axle.load_n"));
        assert!(v.set_number("axle.load_n", -1.0, "--sweep").is_err());
        assert!(v.set_number("name", 1.0, "--sweep").is_err());
    }
}
