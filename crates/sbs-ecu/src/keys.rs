//! The vehicle file's `[ecu]` keys: every [`EcuParams`] field once, with its key (unit
//! in the name), factor to SI, allowed range and meaning, and how it is read from and
//! written to the struct. `sbs-config` builds its schema entries from these tables
//! (crates/sbs-config/src/ecu_fields.rs), so a key is declared here and nowhere else.
//!
//! Every key is optional: an `[ecu]` section may list only some keys, the others keep
//! [`EcuParams::default`]; a file without the section runs the defaults. The meanings,
//! defaults and sources are the field docs of [`EcuParams`]; the `doc` here is the one
//! line `sbs vehicle show` prints.

use crate::guidance::GUIDANCE_KEY_LEN;
use crate::params::EcuParams;

const DEG: f64 = core::f64::consts::PI / 180.0;
const MS: f64 = 1e-3;
const BAR: f64 = 1e5;

/// One numeric `[ecu]` key.
#[derive(Clone, Copy, Debug)]
pub struct EcuKey {
    /// Dotted key, `ecu.name_unit`.
    pub key: &'static str,
    /// Unit as shown to users (empty for a ratio).
    pub unit: &'static str,
    /// Multiply the file value by this to get the field's SI value.
    pub to_si: f64,
    /// Lower bound (file units) and whether it is allowed; `None` = unbounded.
    pub min: Option<(f64, bool)>,
    /// Upper bound (file units) and whether it is allowed; `None` = unbounded.
    pub max: Option<(f64, bool)>,
    /// Meaning (one line).
    pub doc: &'static str,
    /// The field's SI value.
    pub get: fn(&EcuParams) -> f64,
    /// Set the field from an SI value.
    pub set: fn(&mut EcuParams, f64),
}

impl EcuKey {
    /// Whether `x` (file units) is finite and in range.
    pub fn contains(&self, x: f64) -> bool {
        let lo = match self.min {
            Some((m, true)) => x >= m,
            Some((m, false)) => x > m,
            None => true,
        };
        let hi = match self.max {
            Some((m, true)) => x <= m,
            Some((m, false)) => x < m,
            None => true,
        };
        x.is_finite() && lo && hi
    }

    /// The value of this key in `p`, in file units.
    pub fn value(&self, p: &EcuParams) -> f64 {
        (self.get)(p) / self.to_si
    }
}

/// One boolean `[ecu]` key.
#[derive(Clone, Copy, Debug)]
pub struct EcuFlagKey {
    /// Dotted key.
    pub key: &'static str,
    /// Meaning (one line).
    pub doc: &'static str,
    /// The field.
    pub get: fn(&EcuParams) -> bool,
    /// Set the field.
    pub set: fn(&mut EcuParams, bool),
}

/// The guidance channel's pre-shared key, as 64 hexadecimal digits (32 bytes).
pub const GUIDANCE_KEY_HEX: &str = "ecu.guidance_key_hex";

/// Meaning of [`GUIDANCE_KEY_HEX`].
pub const GUIDANCE_KEY_DOC: &str = "pre-shared key of the guidance channel's HMAC-SHA256, 64 hex digits (32 bytes); the default is the simulation's public key: provision a secret one per vehicle";

/// An end of a range: the bound (file units) and whether it is allowed.
type End = Option<(f64, bool)>;

const fn pos(max: f64) -> (End, End) {
    (Some((0.0, false)), Some((max, true)))
}
const fn non_neg(max: f64) -> (End, End) {
    (Some((0.0, true)), Some((max, true)))
}
const fn open(min: f64, max: f64) -> (End, End) {
    (Some((min, false)), Some((max, false)))
}
const fn closed(min: f64, max: f64) -> (End, End) {
    (Some((min, true)), Some((max, true)))
}

macro_rules! key {
    ($key:literal, $unit:literal, $to_si:expr, $range:expr, $field:ident, $doc:literal) => {
        EcuKey {
            key: $key,
            unit: $unit,
            to_si: $to_si,
            min: $range.0,
            max: $range.1,
            doc: $doc,
            get: |p| p.$field,
            set: |p, x| p.$field = x,
        }
    };
}

/// The numeric `[ecu]` keys, in file order.
pub const ECU_KEYS: &[EcuKey] = &[
    key!("ecu.tick_ms", "ms", MS, closed(1.0, 10.0), tick_s, "fixed task period (a whole number of the simulation's 1 ms logic step)"),
    EcuKey {
        key: "ecu.coil_resistance_ohm",
        unit: "Ω",
        to_si: 1.0,
        min: Some((0.0, false)),
        max: Some((1000.0, true)),
        doc: "nominal winding resistance of every coil (S-A, S-B, aux, V1, V2): the expected current is drive × supply / R",
        get: |p| p.coil_resistance_ohm[0],
        set: |p, x| p.coil_resistance_ohm = [x; sbs_control::COILS],
    },
    key!("ecu.coil_settle_ms", "ms", MS, pos(1000.0), coil_settle_s, "a coil's command and supply steady this long before its current is judged (5 L/R)"),
    key!("ecu.coil_open_fraction", "", 1.0, open(0.0, 1.0), coil_open_fraction, "driven coil under this fraction of its expected current: open"),
    key!("ecu.coil_short_fraction", "", 1.0, open(1.0, 10.0), coil_short_fraction, "driven coil over this fraction of its expected current: short"),
    key!("ecu.coil_stuck_on_fraction", "", 1.0, open(0.0, 1.0), coil_stuck_on_fraction, "coil commanded off carrying over this fraction of its full current: driver stuck on"),
    key!("ecu.coil_pull_current_a", "A", 1.0, pos(10.0), coil_pull_current_a, "current at which a coil's armature has pulled (counts as steering)"),
    key!("ecu.coil_release_current_a", "A", 1.0, pos(10.0), coil_release_current_a, "current under which a released coil counts as released (interlock)"),
    key!("ecu.interlock_dead_time_ms", "ms", MS, non_neg(100.0), interlock_dead_time_s, "dead time between releasing one direction's coil and driving the other"),
    key!("ecu.preexcite_current_a", "A", 1.0, non_neg(10.0), preexcite_current_a, "current a coil is pre-excited to while its switch's stop tongue is open and the start tongue not yet closed (0 = off); below the armature's pick-up"),
    key!("ecu.preexcite_max_ms", "ms", MS, non_neg(1000.0), preexcite_max_s, "longest pre-excitation after the stop tongue opened (a hold at the third step ends it)"),
    key!("ecu.peak_duty", "", 1.0, closed(1.0, 4.0), peak_duty, "drive level of the peak phase, × the coil's supply (1 = the supply itself; above 1 needs a boost rail)"),
    key!("ecu.peak_max_ms", "ms", MS, non_neg(1000.0), peak_max_s, "longest peak phase after a coil is driven (it also ends when the current reaches ecu.peak_current_a)"),
    key!("ecu.peak_current_a", "A", 1.0, pos(10.0), peak_current_a, "current at which the peak phase ends and the hold phase begins"),
    key!("ecu.hold_current_a", "A", 1.0, non_neg(10.0), hold_current_a, "current the hold phase keeps a pulled coil at (0 = full drive, no hold phase); above the armature's drop-out"),
    key!("ecu.selftest_pulse_ms", "ms", MS, pos(100.0), selftest_pulse_s, "power-up self-test: each coil's continuity pulse (under its pick-up)"),
    key!("ecu.selftest_gap_ms", "ms", MS, non_neg(100.0), selftest_gap_s, "power-up self-test: decay time after each pulse before the next coil"),
    key!("ecu.selftest_open_fraction", "", 1.0, open(0.0, 1.0), selftest_open_fraction, "power-up self-test: a pulsed coil under this fraction of V/R is open"),
    key!("ecu.unintended_angle_deg", "deg", DEG, pos(45.0), unintended_angle_rad, "with a WAS: motion this far with no coil driven is unintended steering (E87)"),
    key!("ecu.stuck_detect_ms", "ms", MS, pos(10000.0), stuck_detect_s, "with a WAS: a pulled coil this long with no motion is a stuck spool (E88)"),
    key!("ecu.stuck_angle_deg", "deg", DEG, pos(45.0), stuck_angle_rad, "with a WAS: least motion a pulled coil must give within ecu.stuck_detect_ms"),
    key!("ecu.undervoltage_v", "V", 1.0, pos(1000.0), undervoltage_v, "main supply under this voltage is under-voltage (E91)"),
    key!("ecu.undervoltage_detect_ms", "ms", MS, non_neg(1000.0), undervoltage_detect_s, "under-voltage this long before E91 is latched"),
    key!("ecu.supply_failover_s", "s", 1.0, pos(60.0), supply_failover_s, "main supply away this long hands steering to the auxiliary circuit"),
    key!("ecu.switch_inconsistent_detect_ms", "ms", MS, non_neg(1000.0), switch_inconsistent_detect_s, "start and stop tongue both closed this long: stuck contact (E71/E72)"),
    key!("ecu.return_timeout_s", "s", 1.0, pos(60.0), return_timeout_s, "longest automatic return without a WAS"),
    key!("ecu.return_budget_ratio", "", 1.0, pos(10.0), return_budget_ratio, "a return may last this multiple of the time driven away from centre (dead reckoning, no WAS)"),
    key!("ecu.return_budget_margin_ms", "ms", MS, non_neg(1000.0), return_budget_margin_s, "fixed margin of the return budget"),
    key!("ecu.limit_travel_s", "s", 1.0, pos(60.0), limit_travel_s, "time to drive from centre to either limit on the main circuit"),
    key!("ecu.aux_speed_ratio", "", 1.0, pos(10.0), aux_speed_ratio, "auxiliary circuit's steering speed over the main one's"),
    key!("ecu.coast_ms", "ms", MS, non_neg(10000.0), coast_s, "after a drive stops the wheels coast this long (a P3 edge within it is the drive's)"),
    key!("ecu.p3_leave_timeout_ms", "ms", MS, pos(10000.0), p3_leave_timeout_s, "longest drive away from centre with P3 still seeing the ring (E84)"),
    key!("ecu.min_main_pressure_bar", "bar", BAR, non_neg(1000.0), min_main_pressure_pa, "main-line pressure under this with the engine running: pressure lost (E92)"),
    key!("ecu.pressure_lost_detect_ms", "ms", MS, non_neg(10000.0), pressure_lost_detect_s, "low pressure this long before the main circuit is declared lost"),
    key!("ecu.engine_start_grace_s", "s", 1.0, non_neg(60.0), engine_start_grace_s, "after the engine starts, time for the pump to build pressure"),
    key!("ecu.limit_angle_deg", "deg", DEG, open(0.0, 90.0), limit_angle_rad, "limit angle where a turn is stopped with a WAS"),
    key!("ecu.was_range_deg", "deg", DEG, pos(180.0), was_range_rad, "a WAS reading beyond this is out of range (E83)"),
    key!("ecu.stop_delay_ms", "ms", MS, pos(200.0), stop_delay_s, "stopping delay of a return against the WAS rate (learned from each return)"),
    key!("ecu.limit_stop_delay_ms", "ms", MS, pos(200.0), limit_stop_delay_s, "stopping delay of a limit stop against the WAS rate (learned)"),
    key!("ecu.was_alpha", "", 1.0, closed(0.01, 1.0), was_alpha, "gain of the WAS's alpha-beta tracker (β = α²/(2 − α))"),
    key!("ecu.was_still_ms", "ms", MS, pos(10000.0), was_still_s, "a WAS reading unchanged this long means the wheels stand still"),
    key!("ecu.was_extrapolate_ms", "ms", MS, non_neg(1000.0), was_extrapolate_s, "longest extrapolation of the WAS's last sample"),
    key!("ecu.guidance_timeout_ms", "ms", MS, pos(10000.0), guidance_timeout_s, "no valid guidance message this long ends guidance (E95)"),
    key!("ecu.guidance_max_age_ms", "ms", MS, pos(10000.0), guidance_max_age_s, "a guidance message older than this is stale"),
    key!("ecu.guidance_max_lead_ms", "ms", MS, non_neg(1000.0), guidance_max_lead_s, "a guidance message stamped further ahead than this is refused"),
    key!("ecu.guidance_deadband_deg", "deg", DEG, pos(10.0), guidance_deadband_rad, "guidance corrects when the wheels are further than this from the target"),
    key!("ecu.centre_band_deg", "deg", DEG, pos(10.0), centre_band_rad, "with a WAS the wheels are off centre beyond this"),
    key!("ecu.p3_plausible_deg", "deg", DEG, pos(45.0), p3_plausible_rad, "P3 seeing the ring with the WAS further than this from centre is implausible (E83)"),
    key!("ecu.trim_threshold_deg", "deg", DEG, non_neg(10.0), trim_threshold_rad, "with a WAS a rest further than this from centre is trimmed by a short pulse (0 = no trim)"),
    key!("ecu.trim_max_deg", "deg", DEG, pos(45.0), trim_max_rad, "a rest further than this from centre is not trimmed"),
    key!("ecu.trim_tries", "", 1.0, closed(0.0, 100.0), trim_tries, "trim pulses in a row that may miss before the trim waits for the driver"),
    key!("ecu.trim_gain_deg_per_s", "deg/s", DEG, pos(10000.0), trim_gain_rad_per_s, "wheel angle a trim pulse moves per second of its on-time after the pull (learned)"),
    key!("ecu.trim_average_ms", "ms", MS, pos(10000.0), trim_average_s, "the rest angle a trim decides on is the WAS's mean over this long"),
    key!("ecu.trim_aim", "", 1.0, closed(0.0, 1.0), trim_aim, "the fraction of the error a trim pulse aims to take out"),
];

/// The boolean `[ecu]` keys.
pub const ECU_FLAG_KEYS: &[EcuFlagKey] = &[EcuFlagKey {
    key: "ecu.fast_decay",
    doc: "a released coil is driven with the reverse supply until its current is under the release current",
    get: |p| p.fast_decay,
    set: |p, b| p.fast_decay = b,
}];

/// The numeric key `key`, if there is one.
pub fn key(key: &str) -> Option<&'static EcuKey> {
    ECU_KEYS.iter().find(|k| k.key == key)
}

/// The guidance key as 64 lower-case hexadecimal digits.
pub fn guidance_key_hex(p: &EcuParams) -> [u8; 2 * GUIDANCE_KEY_LEN] {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut out = [b'0'; 2 * GUIDANCE_KEY_LEN];
    for (pair, byte) in out.chunks_exact_mut(2).zip(p.guidance_key.iter()) {
        let (hi, lo) = (usize::from(byte >> 4), usize::from(byte & 0xf));
        if let (Some(h), Some(l)) = (DIGITS.get(hi), DIGITS.get(lo)) {
            pair.copy_from_slice(&[*h, *l]);
        }
    }
    out
}

/// Parse 64 hexadecimal digits into a guidance key; `None` if `text` is anything else.
pub fn parse_guidance_key_hex(text: &str) -> Option<[u8; GUIDANCE_KEY_LEN]> {
    let bytes = text.as_bytes();
    if bytes.len() != 2 * GUIDANCE_KEY_LEN {
        return None;
    }
    let digit = |c: u8| -> Option<u8> {
        match c {
            b'0'..=b'9' => Some(c - b'0'),
            b'a'..=b'f' => Some(c - b'a' + 10),
            b'A'..=b'F' => Some(c - b'A' + 10),
            _ => None,
        }
    };
    let mut key = [0u8; GUIDANCE_KEY_LEN];
    for (slot, pair) in key.iter_mut().zip(bytes.chunks_exact(2)) {
        let (h, l) = (pair.first().copied()?, pair.get(1).copied()?);
        *slot = (digit(h)? << 4) | digit(l)?;
    }
    Some(key)
}

/// A cross-field check of [`EcuParams`] failed: the key it names, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcuParamError {
    /// The `[ecu]` key at fault.
    pub key: &'static str,
    /// The rule it breaks.
    pub reason: &'static str,
}

impl EcuParams {
    /// The cross-field checks a vehicle file's `[ecu]` section must pass (each key's
    /// own range is checked by the loader from [`ECU_KEYS`]).
    pub fn validate(&self) -> Result<(), EcuParamError> {
        let fail = |key, reason| Err(EcuParamError { key, reason });
        if self.coil_release_current_a >= self.coil_pull_current_a {
            return fail(
                "ecu.coil_release_current_a",
                "the release current must be under the pull current",
            );
        }
        if self.preexcite_current_a >= self.coil_pull_current_a {
            return fail(
                "ecu.preexcite_current_a",
                "pre-excitation must stay under the pull current (the armature must not move)",
            );
        }
        if self.hold_current_a > 0.0 && self.hold_current_a <= self.coil_release_current_a {
            return fail(
                "ecu.hold_current_a",
                "the hold current must be above the release current (or 0 for no hold phase)",
            );
        }
        if self.peak_current_a < self.coil_pull_current_a {
            return fail(
                "ecu.peak_current_a",
                "the peak phase must last until the coil has pulled (peak current ≥ pull current)",
            );
        }
        if self.guidance_max_age_s > self.guidance_timeout_s {
            return fail(
                "ecu.guidance_max_age_ms",
                "a message older than the guidance timeout cannot be fresh",
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_default_is_inside_its_keys_range_and_keys_are_unique() {
        let d = EcuParams::default();
        let mut seen = std::vec::Vec::new();
        for k in ECU_KEYS {
            assert!(k.key.starts_with("ecu."), "{}", k.key);
            assert!(
                k.contains(k.value(&d)),
                "{} default {} outside",
                k.key,
                k.value(&d)
            );
            assert!(!seen.contains(&k.key), "duplicate {}", k.key);
            seen.push(k.key);
        }
        assert_eq!(d.validate(), Ok(()));
    }

    #[test]
    fn each_key_sets_its_own_field_only() {
        // writing a key changes what that key reads and no other key
        let d = EcuParams::default();
        for k in ECU_KEYS {
            let mut p = d;
            let v = k.value(&d);
            let new = if k.contains(v * 0.5) && v != 0.0 {
                v * 0.5
            } else {
                k.max.map_or(v + 1.0, |m| m.0)
            };
            (k.set)(&mut p, new * k.to_si);
            assert!(
                (k.value(&p) - new).abs() <= 1e-12 * new.abs().max(1.0),
                "{}",
                k.key
            );
            for other in ECU_KEYS.iter().filter(|o| o.key != k.key) {
                assert_eq!(
                    other.value(&p),
                    other.value(&d),
                    "{} changed {}",
                    k.key,
                    other.key
                );
            }
        }
    }

    #[test]
    fn the_guidance_key_round_trips_through_hex_and_bad_hex_is_refused() {
        let d = EcuParams::default();
        let hex = guidance_key_hex(&d);
        let text = core::str::from_utf8(&hex).unwrap();
        // the default key is the ASCII text "sbs-sim public guidance test key"
        assert!(text.starts_with("7362732d73696d"), "{text}");
        assert_eq!(parse_guidance_key_hex(text), Some(d.guidance_key));
        assert_eq!(parse_guidance_key_hex(&text.to_uppercase()), Some(d.guidance_key));
        assert_eq!(parse_guidance_key_hex(&text[..62]), None);
        assert_eq!(parse_guidance_key_hex(&text.replace('7', "g")), None);
    }

    #[test]
    fn cross_field_checks_name_the_key_at_fault() {
        let p = EcuParams {
            hold_current_a: 0.1,
            ..EcuParams::default()
        };
        assert_eq!(p.validate().unwrap_err().key, "ecu.hold_current_a");
        let p = EcuParams {
            preexcite_current_a: 0.9,
            ..EcuParams::default()
        };
        assert_eq!(p.validate().unwrap_err().key, "ecu.preexcite_current_a");
        let p = EcuParams {
            coil_release_current_a: 1.0,
            ..EcuParams::default()
        };
        assert_eq!(p.validate().unwrap_err().key, "ecu.coil_release_current_a");
    }
}
