//! Schema entries of the `[ecu]` section (the software controller's parameters,
//! issue 10), built at compile time from `sbs-ecu`'s own key table
//! ([`sbs_ecu::keys`]), so each key's name, unit, range and meaning are written once.
//!
//! Unlike the other sections, every `[ecu]` key is optional on its own: a section may
//! list only the keys it changes, the others keep [`EcuParams::default`], and a file
//! without the section runs the defaults ([`default_value`] fills them in).
//! [`crate::Vehicle::ecu_params`] turns a loaded vehicle into [`EcuParams`].

use crate::schema::{FieldSpec, Kind, Range, SectionSpec};
use crate::{ConfigError, Value, Vehicle};
use sbs_ecu::keys::{
    guidance_key_hex, parse_guidance_key_hex, EcuKey, ECU_FLAG_KEYS, ECU_KEYS, GUIDANCE_KEY_DOC,
    GUIDANCE_KEY_HEX,
};
use sbs_ecu::EcuParams;

/// The `[ecu]` section. Optional, and each of its keys too.
pub const ECU_SECTIONS: &[SectionSpec] = &[SectionSpec {
    name: "ecu",
    doc: "the software controller (control = \"ecu\"): coil drive, diagnostics, WAS use, guidance; every key optional (the rest keep their defaults)",
    optional: true,
}];

const N: usize = ECU_KEYS.len();

const fn numeric_fields() -> [FieldSpec; N] {
    let mut out = [FieldSpec {
        key: "",
        unit: "",
        doc: "",
        kind: Kind::Text,
    }; N];
    let mut i = 0;
    while i < N {
        let k: &EcuKey = &ECU_KEYS[i];
        out[i] = FieldSpec {
            key: k.key,
            unit: k.unit,
            doc: k.doc,
            kind: Kind::Number(Range {
                min: k.min,
                max: k.max,
            }),
        };
        i += 1;
    }
    out
}

const NUMERIC: [FieldSpec; N] = numeric_fields();

const F: usize = ECU_FLAG_KEYS.len();

const fn flag_fields() -> [FieldSpec; F] {
    let mut out = [FieldSpec {
        key: "",
        unit: "",
        doc: "",
        kind: Kind::Bool,
    }; F];
    let mut i = 0;
    while i < F {
        out[i] = FieldSpec {
            key: ECU_FLAG_KEYS[i].key,
            unit: "",
            doc: ECU_FLAG_KEYS[i].doc,
            kind: Kind::Bool,
        };
        i += 1;
    }
    out
}

const FLAGS: [FieldSpec; F] = flag_fields();

/// The `[ecu]` section's numeric keys, in file order.
pub const ECU_FIELDS: &[FieldSpec] = &NUMERIC;

/// The `[ecu]` section's boolean keys.
pub const ECU_FLAG_FIELDS: &[FieldSpec] = &FLAGS;

/// The `[ecu]` section's text keys (the guidance key, checked as 64 hex digits).
pub const ECU_TEXT_FIELDS: &[FieldSpec] = &[FieldSpec {
    key: GUIDANCE_KEY_HEX,
    unit: "",
    doc: GUIDANCE_KEY_DOC,
    kind: Kind::Text,
}];

/// The built-in value of an `[ecu]` key (file units), from [`EcuParams::default`];
/// `None` for a key of another section.
pub fn default_value(key: &str) -> Option<Value> {
    let d = EcuParams::default();
    if let Some(k) = ECU_KEYS.iter().find(|k| k.key == key) {
        return Some(Value::Number(k.value(&d)));
    }
    if let Some(k) = ECU_FLAG_KEYS.iter().find(|k| k.key == key) {
        return Some(Value::Bool((k.get)(&d)));
    }
    (key == GUIDANCE_KEY_HEX).then(|| {
        let hex = guidance_key_hex(&d);
        Value::Text(String::from_utf8_lossy(&hex).into_owned())
    })
}

/// Why a vehicle's `[ecu]` keys do not make a controller: the key and the rule.
#[derive(Debug, Clone, PartialEq)]
pub struct EcuKeyError {
    /// The key at fault.
    pub key: &'static str,
    /// What is wrong.
    pub reason: String,
    /// What would be accepted.
    pub expected: String,
}

impl Vehicle {
    /// The software controller's parameters: the defaults, with every `[ecu]` key the
    /// vehicle sets, then the cross-field checks ([`EcuParams::validate`]).
    pub fn ecu_params(&self) -> Result<EcuParams, EcuKeyError> {
        let mut p = EcuParams::default();
        for k in ECU_KEYS {
            if let Some(Value::Number(x)) = self.get(k.key) {
                (k.set)(&mut p, *x * k.to_si);
            }
        }
        for k in ECU_FLAG_KEYS {
            if let Some(Value::Bool(b)) = self.get(k.key) {
                (k.set)(&mut p, *b);
            }
        }
        if let Some(Value::Text(hex)) = self.get(GUIDANCE_KEY_HEX) {
            p.guidance_key = parse_guidance_key_hex(hex).ok_or_else(|| EcuKeyError {
                key: GUIDANCE_KEY_HEX,
                reason: format!("`{hex}` is not a 32-byte key"),
                expected: "64 hexadecimal digits (0-9, a-f)".into(),
            })?;
        }
        p.validate().map_err(|e| EcuKeyError {
            key: e.key,
            reason: format!("{} does not fit the other [ecu] keys", self.describe(e.key)),
            expected: e.reason.to_string(),
        })?;
        Ok(p)
    }

    fn describe(&self, key: &str) -> String {
        match (self.get(key), ECU_KEYS.iter().find(|k| k.key == key)) {
            (Some(Value::Number(x)), Some(k)) if !k.unit.is_empty() => format!("{x} {}", k.unit),
            (Some(Value::Number(x)), _) => format!("{x}"),
            _ => "the value".into(),
        }
    }

    pub(crate) fn ecu_error(&self, e: &EcuKeyError, file: &str) -> ConfigError {
        ConfigError::new(file, e.reason.clone())
            .key(e.key)
            .expected(e.expected.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_vehicle;

    const WAS: &str = include_str!("../../../vehicles/mf135-was.toml");

    fn with_ecu(section: &str) -> String {
        format!("{WAS}\n[ecu]\n{section}\n")
    }

    #[test]
    fn a_vehicle_without_an_ecu_section_runs_the_defaults() {
        for v in [
            Vehicle::builtin("mf135").unwrap(),
            Vehicle::builtin("mf135-was").unwrap(),
        ] {
            assert_eq!(v.ecu_params().unwrap(), EcuParams::default());
        }
    }

    #[test]
    fn a_partial_ecu_section_sets_its_keys_and_keeps_the_rest() {
        let v = parse_vehicle(
            &with_ecu("peak_duty = 2.0\ncentre_band_deg = 0.5\nfast_decay = false"),
            "t.toml",
            None,
        )
        .unwrap();
        let p = v.ecu_params().unwrap();
        let d = EcuParams::default();
        assert_eq!(p.peak_duty, 2.0);
        assert!((p.centre_band_rad - 0.5f64.to_radians()).abs() < 1e-15);
        assert!(!p.fast_decay);
        // everything else as the default
        let mut q = p;
        q.peak_duty = d.peak_duty;
        q.centre_band_rad = d.centre_band_rad;
        q.fast_decay = d.fast_decay;
        assert_eq!(q, d);
        // the ms keys are in ms: 27 ms is the default's 0.027 s
        let v = parse_vehicle(&with_ecu("limit_stop_delay_ms = 30"), "t.toml", None).unwrap();
        assert!((v.ecu_params().unwrap().limit_stop_delay_s - 0.030).abs() < 1e-15);
        // `sbs vehicle show` writes every [ecu] key, and the text loads back
        let back = parse_vehicle(&v.to_toml(), "shown", None).unwrap();
        assert_eq!(back.ecu_params().unwrap(), v.ecu_params().unwrap());
    }

    #[test]
    fn a_bad_ecu_value_is_located_with_its_key_and_what_was_expected() {
        let text = with_ecu("hold_current_a = 0.5\npeak_duty = 9.0");
        let e = parse_vehicle(&text, "t.toml", None).unwrap_err();
        let line = text.lines().position(|l| l.starts_with("peak_duty")).unwrap() + 1;
        assert_eq!(e.key.as_deref(), Some("ecu.peak_duty"), "{e}");
        assert_eq!((e.line, e.column), (Some(line), Some(13)), "{e}");
        assert_eq!(e.expected.as_deref(), Some("a finite number 1 ≤ x ≤ 4"), "{e}");
        assert!(e.to_string().starts_with(&format!("t.toml:{line}:13")), "{e}");
        // an unknown key names the nearest
        let e = parse_vehicle(&with_ecu("peak_dutty = 2.0"), "t.toml", None).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("ecu.peak_dutty"));
        assert!(e.expected.as_deref().unwrap().contains("`peak_duty`"), "{e}");
        // wrong type
        let e = parse_vehicle(&with_ecu("fast_decay = 1"), "t.toml", None).unwrap_err();
        assert_eq!(e.expected.as_deref(), Some("true or false"), "{e}");
        // a cross-field rule: the hold current under the armature's release
        let text = with_ecu("coil_release_current_a = 0.3\nhold_current_a = 0.25");
        let e = parse_vehicle(&text, "t.toml", None).unwrap_err();
        let line = text
            .lines()
            .position(|l| l.starts_with("hold_current_a"))
            .unwrap()
            + 1;
        assert_eq!(e.key.as_deref(), Some("ecu.hold_current_a"), "{e}");
        assert_eq!(e.line, Some(line), "{e}");
        assert!(e.message.contains("0.25 A"), "{e}");
        assert!(
            e.expected
                .as_deref()
                .unwrap()
                .contains("above the release current"),
            "{e}"
        );
        // the guidance key must be 64 hex digits
        let text = with_ecu("guidance_key_hex = \"00ff\"");
        let e = parse_vehicle(&text, "t.toml", None).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("ecu.guidance_key_hex"), "{e}");
        assert!(e.line.is_some() && e.expected.as_deref().unwrap().contains("64 hexadecimal"));
        let key = "ab".repeat(32);
        let v = parse_vehicle(
            &with_ecu(&format!("guidance_key_hex = \"{key}\"")),
            "t.toml",
            None,
        )
        .unwrap();
        assert_eq!(v.ecu_params().unwrap().guidance_key, [0xab; 32]);
    }
}
