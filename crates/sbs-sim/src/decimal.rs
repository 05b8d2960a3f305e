//! A float written as `format!("{x}")` writes it, about twice as fast over a whole
//! trace: the trace's CSV has 32 numbers a row and 60 000 rows a minute, and the
//! standard formatter's time dominated writing it (docs/performance.md, "Writing the
//! trace").
//!
//! The digits come from the `ryu` crate: the shortest that round-trip, as the standard
//! formatter's. This module only lays them out as the standard `Display` does, in
//! plain decimal with no exponent and no trailing `.0`. It is written here because no
//! crate offers that layout (ryu's own switches to exponents: `1e-7`, `1e16`).
//!
//! **One difference, and why it does not matter.** When two shortest digit strings are
//! equally near the exact value (a tie in the last of 17 digits, e.g.
//! −1974967546427533.25, exactly between …533.2 and …533.3), ryu and the standard
//! formatter may pick different ones. Both parse back to the same f64, so the trace is
//! as exact either way, and the same inputs still give the same bytes. The tests hold
//! every written number to round-trip with the standard formatter's length, and to be
//! the standard formatter's text on trace-sized values. The built-in traces compared
//! byte for byte with the old writer were identical.
/// Append `x` to `out` as `format!("{x}")` would (up to the ties of the module doc).
pub fn push_f64(out: &mut String, x: f64) {
    if !x.is_finite() {
        // NaN, inf, -inf: rare in a trace; the standard formatter's spelling
        use std::fmt::Write;
        let _ = write!(out, "{x}");
        return;
    }
    let mut buf = ryu::Buffer::new();
    let s = buf.format_finite(x);
    let (negative, s) = match s.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, s),
    };
    let (mantissa, exponent) = match s.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (s, 0),
    };
    let (int_part, frac_part) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    // the digits, and where the decimal point falls among them
    let mut digits = [0u8; 40];
    let mut n = 0;
    for b in int_part.bytes().chain(frac_part.bytes()) {
        if n < digits.len() {
            digits[n] = b;
            n += 1;
        }
    }
    let mut point = int_part.len() as i32 + exponent;
    // strip leading zeros (moving the point) and trailing zeros
    let mut start = 0;
    while start < n && digits[start] == b'0' {
        start += 1;
        point -= 1;
    }
    while n > start && digits[n - 1] == b'0' {
        n -= 1;
    }
    if negative {
        out.push('-');
    }
    let d = &digits[start..n];
    if d.is_empty() {
        out.push('0');
        return;
    }
    let push = |out: &mut String, bytes: &[u8]| {
        for &b in bytes {
            out.push(char::from(b));
        }
    };
    let len = d.len() as i32;
    if point <= 0 {
        out.push_str("0.");
        for _ in 0..-point {
            out.push('0');
        }
        push(out, d);
    } else if point >= len {
        push(out, d);
        for _ in 0..point - len {
            out.push('0');
        }
    } else {
        let (a, b) = d.split_at(point as usize);
        push(out, a);
        out.push('.');
        push(out, b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn written(x: f64) -> String {
        let mut s = String::new();
        push_f64(&mut s, x);
        s
    }

    /// Found by the round-trip property: a tie in the 17th digit, where ryu writes …533.2
    /// and the standard formatter …533.3; both are the same f64.
    #[test]
    fn a_tie_in_the_last_digit_may_differ_from_the_standard_formatter_but_round_trips() {
        // −1974967546427533.25, exact (the ulp here is 0.25)
        let x = -(1_974_967_546_427_533.0 + 0.25);
        let (ours, std_text) = (written(x), format!("{x}"));
        assert_eq!(ours.parse::<f64>().unwrap(), x);
        assert_eq!(std_text.parse::<f64>().unwrap(), x);
        assert_eq!(ours.len(), std_text.len());
    }

    #[test]
    fn edge_values_are_written_as_the_standard_formatter_writes_them() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.1 + 0.2,
            1e-7,
            -2.5e-8,
            123456.0,
            1e15,
            1e16,
            1.5e16,
            1e21,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            63.25,
            -0.7500000000000001,
            1.0 / 3.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(written(x), format!("{x}"), "{x:e}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 20_000,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x00de_c1a1),
            ..ProptestConfig::default()
        })]

        /// Any bit pattern (every exponent, subnormals, NaNs): what is written parses
        /// back to the same value (NaN to a NaN) with as many significant digits as the
        /// standard formatter writes (the shortest), in its layout.
        #[test]
        fn any_f64_round_trips_in_the_standard_formatters_length_and_layout(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            let (ours, std_text) = (written(x), format!("{x}"));
            let back: f64 = ours.parse().unwrap();
            prop_assert!(back.to_bits() == x.to_bits() || (x.is_nan() && back.is_nan()), "{ours}");
            let significant = |s: &str| {
                let d: String = s.chars().filter(char::is_ascii_digit).collect();
                d.trim_start_matches('0').trim_end_matches('0').len()
            };
            prop_assert_eq!(significant(&ours), significant(&std_text), "{} vs {}", ours, std_text);
            prop_assert_eq!(ours.len(), std_text.len(), "{} vs {}", ours, std_text);
        }

        /// Values of a trace's size and resolution the same.
        #[test]
        fn trace_sized_values_are_written_as_the_standard_formatter_writes_them(
            x in -1e4f64..1e4, k in 0u32..12,
        ) {
            let y = (x * 10f64.powi(k as i32)).round() / 10f64.powi(k as i32);
            prop_assert_eq!(written(x), format!("{x}"));
            prop_assert_eq!(written(y), format!("{y}"));
        }
    }
}
