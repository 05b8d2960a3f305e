//! The AgOpenGPS steer-module protocol (UDP): PGN 254 in, PGN 253 out.
//!
//! Source of the layout: the AgOpenGPS Boards repository's `PGN.md` ("AOG message
//! format" and the Steer Module table) and its `Autosteer_UDP_v5.ino`, which is how a
//! real module reads and answers these frames. A frame is `0x80 0x81 src pgn len
//! data… crc`; `len` counts the data bytes; the CRC is the low byte of the sum of
//! every byte from `src` to the end of the data. Multi-byte fields are little-endian.
//!
//! | PGN | from | data |
//! | --- | --- | --- |
//! | 254 AutoSteer Data | AgIO (src 0x7F) | speed ×10 km/h (u16), status (bit 0: guidance on), steer angle ×100 deg (i16), xte, SC1to8, SC9to16 |
//! | 253 From AutoSteer | steer module (src 0x7E) | actual steer angle ×100 deg (i16), IMU heading (i16), IMU roll (i16), switch byte, PWM display |
//! | 252 Steer Settings | AgIO | gainP, highPWM, lowPWM, minPWM, countsPerDeg, steerOffset (i16), ackermanFix |
//! | 251 Steer Config | AgIO | set0, pulseCount, minSpeed, sett1, 4 spare |

/// Largest datagram read, bytes; anything longer is dropped (and counted). AgOpenGPS's
/// frames are 14 bytes; 512 leaves room for any PGN without letting a sender make the
/// port buffer more.
pub const MAX_DATAGRAM_BYTES: usize = 512;

/// Port a steer module answers to (AgIO listens there: PGN.md and the module's
/// `portDestination`).
pub const REPLY_PORT: u16 = 9999;

/// Source byte of a steer module's frames (PGN.md: Steer Module, src 0x7E = 126).
pub const STEER_MODULE_SRC: u8 = 0x7E;

/// IMU heading and roll a module without an IMU sends (the Boards firmware's 9999 and
/// 8888 markers): this simulation has no IMU.
pub const NO_IMU_HEADING: i16 = 9999;
/// See [`NO_IMU_HEADING`].
pub const NO_IMU_ROLL: i16 = 8888;

/// A parsed frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Pgn {
    /// PGN 254, AutoSteer Data.
    SteerData {
        /// Vehicle speed, km/h.
        speed_kmh: f64,
        /// Guidance on (status bit 0).
        guidance_on: bool,
        /// Target steer angle, deg.
        target_deg: f64,
        /// Cross-track error byte (AgOpenGPS's units; not used by the model).
        xte: u8,
    },
    /// PGN 252, Steer Settings: decoded, shown, and ignored (docs/live.md says why
    /// for each byte).
    SteerSettings(SteerSettings),
    /// PGN 251, Steer Config: decoded, shown, and ignored.
    SteerConfig(SteerConfig),
    /// A well-formed frame of another PGN.
    Other(u8),
}

/// PGN 252's data, as the module firmware reads it (Autosteer_UDP_v5.ino): the
/// proportional steering loop of a PWM-driven motor or proportional valve and the
/// raw wheel-angle sensor's calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SteerSettings {
    /// Proportional gain: PWM counts per degree of error (byte 5).
    pub gain_p: u8,
    /// Largest PWM drive, counts of 255 (byte 6).
    pub high_pwm: u8,
    /// PWM drive at small errors, counts (byte 7; the firmware overwrites it with
    /// 1.2 × minPWM).
    pub low_pwm: u8,
    /// PWM added to any non-zero drive ("instant on"), counts (byte 8).
    pub min_pwm: u8,
    /// WAS counts per degree (byte 9).
    pub counts_per_deg: u8,
    /// WAS zero offset, counts (bytes 10–11, i16).
    pub steer_offset: i16,
    /// Factor on right-hand angles, percent (byte 12).
    pub ackerman_fix_pct: u8,
}

/// PGN 251's data (Autosteer_UDP_v5.ino): the module's wiring options.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SteerConfig {
    /// Bits: 0 invert WAS, 1 relay active high, 2 motor direction, 3 single-input
    /// WAS, 4 Cytron driver, 5 steer switch, 6 steer button, 7 shaft encoder (byte 5).
    pub set0: u8,
    /// Encoder or pressure kick-out count (byte 6).
    pub pulse_count_max: u8,
    /// Minimum speed byte (byte 7; the firmware does not read it).
    pub min_speed: u8,
    /// Bits: 0 Danfoss valve, 1 pressure sensor, 2 current sensor, 3 X axis (byte 8).
    pub set1: u8,
}

/// Why a datagram was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FrameError {
    /// Shorter than a frame's header and CRC, or than its `len` says.
    Short,
    /// Longer than [`MAX_DATAGRAM_BYTES`] or than its `len` says.
    Long,
    /// Not starting with 0x80 0x81.
    Preamble,
    /// CRC mismatch.
    Crc {
        /// In the frame.
        got: u8,
        /// Computed.
        want: u8,
    },
    /// A known PGN with the wrong data length.
    Length(u8),
}

/// The CRC of AgOpenGPS frames: low byte of the sum of `bytes` (src to end of data).
pub fn crc(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0u8, |a, b| a.wrapping_add(*b))
}

/// Build a frame from src, pgn and data (at most 255 bytes of data).
pub fn frame(src: u8, pgn: u8, data: &[u8]) -> Vec<u8> {
    let data = &data[..data.len().min(255)];
    let mut f = vec![0x80, 0x81, src, pgn, data.len() as u8];
    f.extend_from_slice(data);
    let c = crc(&f[2..]);
    f.push(c);
    f
}

/// Parse one datagram. Never panics.
pub fn parse(d: &[u8]) -> Result<Pgn, FrameError> {
    if d.len() > MAX_DATAGRAM_BYTES {
        return Err(FrameError::Long);
    }
    if d.len() < 6 {
        return Err(FrameError::Short);
    }
    if d[0] != 0x80 || d[1] != 0x81 {
        return Err(FrameError::Preamble);
    }
    let (pgn, len) = (d[3], d[4] as usize);
    let end = 5 + len;
    if d.len() < end + 1 {
        return Err(FrameError::Short);
    }
    if d.len() > end + 1 {
        return Err(FrameError::Long);
    }
    let want = crc(&d[2..end]);
    if d[end] != want {
        return Err(FrameError::Crc { got: d[end], want });
    }
    let data = &d[5..end];
    let u16_at = |i: usize| u16::from_le_bytes([data[i], data[i + 1]]);
    Ok(match pgn {
        254 => {
            if len != 8 {
                return Err(FrameError::Length(pgn));
            }
            Pgn::SteerData {
                speed_kmh: f64::from(u16_at(0)) * 0.1,
                guidance_on: data[2] & 1 == 1,
                target_deg: f64::from(u16_at(3) as i16) * 0.01,
                xte: data[5],
            }
        }
        252 => {
            if len != 8 {
                return Err(FrameError::Length(pgn));
            }
            Pgn::SteerSettings(SteerSettings {
                gain_p: data[0],
                high_pwm: data[1],
                low_pwm: data[2],
                min_pwm: data[3],
                counts_per_deg: data[4],
                steer_offset: u16_at(5) as i16,
                ackerman_fix_pct: data[7],
            })
        }
        251 => {
            if len != 8 {
                return Err(FrameError::Length(pgn));
            }
            Pgn::SteerConfig(SteerConfig {
                set0: data[0],
                pulse_count_max: data[1],
                min_speed: data[2],
                set1: data[3],
            })
        }
        other => Pgn::Other(other),
    })
}

/// PGN 253 from the steer module: the actual angle, no IMU, the switch byte (bit 1 is
/// the steer switch, 0 = steering engaged, as the module's active-low input reads) and
/// the PWM display byte (0–255: here the lever's share of full travel, as a PWM
/// module's duty would show how hard it steers).
pub fn pgn253(actual_deg: f64, engaged: bool, pwm_display: u8) -> Vec<u8> {
    let a = (actual_deg * 100.0)
        .round()
        .clamp(i16::MIN as f64, i16::MAX as f64) as i16;
    let mut d = Vec::with_capacity(8);
    d.extend_from_slice(&a.to_le_bytes());
    d.extend_from_slice(&NO_IMU_HEADING.to_le_bytes());
    d.extend_from_slice(&NO_IMU_ROLL.to_le_bytes());
    d.push(if engaged { 0 } else { 1 << 1 });
    d.push(pwm_display);
    frame(STEER_MODULE_SRC, 253, &d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_pgn_254_of_agopengps_parses() {
        // 5.0 km/h, guidance on, -12.34 deg, by hand: 50 = 0x32, -1234 = 0xFB2E
        let mut d = vec![0x80, 0x81, 0x7F, 254, 8, 0x32, 0x00, 0x01, 0x2E, 0xFB, 7, 0, 0];
        let sum: u32 = d[2..].iter().map(|b| *b as u32).sum();
        d.push((sum & 0xFF) as u8);
        assert_eq!(
            parse(&d),
            Ok(Pgn::SteerData {
                speed_kmh: 5.0,
                guidance_on: true,
                target_deg: -12.34,
                xte: 7
            })
        );
        let mut bad = d.clone();
        bad[13] ^= 1;
        assert!(matches!(parse(&bad), Err(FrameError::Crc { .. })));
        assert_eq!(parse(&d[..10]), Err(FrameError::Short));
    }

    #[test]
    fn pgn_252_and_251_decode_byte_by_byte_as_the_firmware_reads_them() {
        // by hand: Kp 20, high 235, low 50, min 40, 110 counts/deg, offset -300
        // (0xFED4 little-endian), Ackermann 100 %
        let d = frame(0x7F, 252, &[20, 235, 50, 40, 110, 0xD4, 0xFE, 100]);
        assert_eq!(
            parse(&d),
            Ok(Pgn::SteerSettings(SteerSettings {
                gain_p: 20,
                high_pwm: 235,
                low_pwm: 50,
                min_pwm: 40,
                counts_per_deg: 110,
                steer_offset: -300,
                ackerman_fix_pct: 100
            }))
        );
        let c = frame(0x7F, 251, &[0b0010_0001, 3, 5, 0b10, 0, 0, 0, 0]);
        assert_eq!(
            parse(&c),
            Ok(Pgn::SteerConfig(SteerConfig {
                set0: 0b0010_0001,
                pulse_count_max: 3,
                min_speed: 5,
                set1: 0b10
            }))
        );
        // the firmware's frames are 8 data bytes: a short one is refused, not guessed
        assert_eq!(parse(&frame(0x7F, 252, &[])), Err(FrameError::Length(252)));
        assert_eq!(parse(&frame(0x7F, 251, &[1, 2, 3])), Err(FrameError::Length(251)));
    }

    #[test]
    fn a_pgn_253_carries_the_angle_and_a_crc_over_src_to_data() {
        let f = pgn253(-3.5, true, 128);
        assert_eq!(f.len(), 14);
        assert_eq!(&f[..5], &[0x80, 0x81, 0x7E, 253, 8]);
        assert_eq!(i16::from_le_bytes([f[5], f[6]]), -350);
        let sum: u32 = f[2..13].iter().map(|b| *b as u32).sum();
        assert_eq!(f[13] as u32, sum % 256);
        assert_eq!(f[11], 0, "engaged: the steer switch bit reads 0");
        assert_eq!(pgn253(0.0, false, 0)[11], 2);
    }

    proptest! {
        #[test]
        fn the_datagram_parser_never_panics(d in proptest::collection::vec(any::<u8>(), 0..700)) {
            let _ = parse(&d);
        }

        #[test]
        fn frames_built_here_parse_back(pgn in any::<u8>(), data in proptest::collection::vec(any::<u8>(), 0..40)) {
            let f = frame(0x7F, pgn, &data);
            match parse(&f) {
                Ok(_) | Err(FrameError::Length(_)) => {}
                Err(e) => prop_assert!(false, "{e:?}"),
            }
        }
    }
}
