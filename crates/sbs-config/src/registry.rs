//! Every section and key of the vehicle file: the core sections of [`crate::schema`]
//! and the plant's of [`crate::plant_fields`], gathered here so that neither of the two
//! depends on the other (the schema declares the types and the effort analysis's keys;
//! the plant's keys are built from `sbs-hydraulics`' table with those types).

use crate::ecu_fields::{ECU_FIELDS, ECU_FLAG_FIELDS, ECU_SECTIONS, ECU_TEXT_FIELDS};
use crate::plant_fields::{PLANT_CHOICE_FIELDS, PLANT_FIELDS, PLANT_SECTIONS};
use crate::schema::{FieldSpec, SectionSpec, CORE_FIELDS, CORE_SECTIONS};

/// Every group of sections, in file order.
pub const SECTION_GROUPS: &[&[SectionSpec]] = &[CORE_SECTIONS, PLANT_SECTIONS, ECU_SECTIONS];

/// Every group of keys, in file order.
pub const FIELD_GROUPS: &[&[FieldSpec]] = &[
    CORE_FIELDS,
    PLANT_CHOICE_FIELDS,
    PLANT_FIELDS,
    ECU_FIELDS,
    ECU_FLAG_FIELDS,
    ECU_TEXT_FIELDS,
];

/// Every section.
pub fn sections() -> impl Iterator<Item = &'static SectionSpec> {
    SECTION_GROUPS.iter().flat_map(|g| g.iter())
}

/// Every key.
pub fn fields() -> impl Iterator<Item = &'static FieldSpec> {
    FIELD_GROUPS.iter().flat_map(|g| g.iter())
}

/// The key `dotted`, if it exists.
pub fn field(dotted: &str) -> Option<&'static FieldSpec> {
    fields().find(|f| f.key == dotted)
}

/// The built-in value of a key that may be left out on its own (every `[ecu]` key:
/// [`crate::ecu_fields::default_value`]); `None` for a key whose section must be
/// complete.
pub fn key_default(dotted: &str) -> Option<crate::Value> {
    crate::ecu_fields::default_value(dotted)
}

/// The section `name`, if it exists.
pub fn section(name: &str) -> Option<&'static SectionSpec> {
    sections().find(|s| s.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_belongs_to_a_declared_section_and_is_unique() {
        let mut seen = std::collections::BTreeSet::new();
        for f in fields() {
            assert!(seen.insert(f.key), "duplicate key {}", f.key);
            assert!(
                f.section().is_empty() || section(f.section()).is_some(),
                "{} has no section",
                f.key
            );
        }
    }
}
