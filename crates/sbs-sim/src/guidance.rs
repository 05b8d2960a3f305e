//! The guidance sender: a scenario's `[[guidance]]` entries turned into the command
//! stream a remote or guidance system sends the software ECU (docs/ecu.md, "Guidance"):
//! one message every 1/`rate_hz`, each with the next sequence number and the send
//! time as its timestamp, signed with HMAC-SHA256 under the key the ECU's parameters
//! hold; `corrupt` spoils the tag, `replay` resends the last authentic message.

use crate::scenario::{GuidanceEvent, GuidanceStream};
use sbs_control::{GuidanceCommand, GuidanceTarget, GUIDANCE_MAC_LEN};
use sbs_ecu::guidance::{sign, GUIDANCE_KEY_LEN};

/// The sender's state along a scenario's `[[guidance]]` timeline.
#[derive(Debug, Clone)]
pub struct GuidanceSender {
    events: Vec<GuidanceEvent>,
    key: [u8; GUIDANCE_KEY_LEN],
    next_event: usize,
    stream: GuidanceStream,
    target_deg: f64,
    period_s: f64,
    next_send_s: f64,
    sequence: u32,
    last_authentic: Option<GuidanceCommand>,
    sent: u32,
}

impl GuidanceSender {
    /// Sign with `key` from now on (the receiving ECU's pre-shared key).
    pub fn set_key(&mut self, key: [u8; GUIDANCE_KEY_LEN]) {
        self.key = key;
    }

    /// A sender for `events` (in time order) signing with `key`.
    pub fn new(events: &[GuidanceEvent], key: [u8; GUIDANCE_KEY_LEN]) -> Self {
        Self {
            events: events.to_vec(),
            key,
            next_event: 0,
            stream: GuidanceStream::Stop,
            target_deg: 0.0,
            period_s: 1.0 / crate::scenario::DEFAULT_GUIDANCE_RATE_HZ,
            next_send_s: 0.0,
            sequence: 0,
            last_authentic: None,
            sent: 0,
        }
    }

    /// Append an entry at the end of the timeline (a live session: see
    /// [`crate::system::System::push_guidance`]); the caller keeps the time order.
    pub fn push(&mut self, e: GuidanceEvent) {
        self.events.push(e);
    }

    /// Messages sent so far (of every kind).
    pub fn sent(&self) -> u32 {
        self.sent
    }

    /// The message arriving at `t_s`, if one is due (call once per controller tick, in
    /// time order). An entry restarts the schedule: its first message goes at its
    /// own time.
    pub fn at(&mut self, t_s: f64) -> Option<GuidanceCommand> {
        while let Some(e) = self.events.get(self.next_event).filter(|e| e.t_s <= t_s + 1e-9) {
            self.stream = e.stream;
            if let Some(d) = e.target_deg {
                self.target_deg = d;
            }
            self.period_s = 1.0 / e.rate_hz;
            self.next_send_s = e.t_s;
            self.next_event += 1;
        }
        if self.stream == GuidanceStream::Stop || t_s + 1e-9 < self.next_send_s {
            return None;
        }
        // a fixed schedule from the entry's time (no drift from the tick's rounding)
        while self.next_send_s <= t_s + 1e-9 {
            self.next_send_s += self.period_s;
        }
        let msg = match self.stream {
            GuidanceStream::Replay => self.last_authentic,
            GuidanceStream::Stop => None,
            GuidanceStream::Send | GuidanceStream::Corrupt => {
                self.sequence = self.sequence.wrapping_add(1);
                let m = sign(
                    &self.key,
                    GuidanceCommand {
                        target: GuidanceTarget::Angle {
                            wheel_angle_rad: self.target_deg.to_radians(),
                        },
                        sequence: self.sequence,
                        timestamp_s: t_s,
                        mac: [0; GUIDANCE_MAC_LEN],
                    },
                );
                if self.stream == GuidanceStream::Corrupt {
                    let mut bad = m;
                    bad.mac[0] ^= 0xa5;
                    Some(bad)
                } else {
                    self.last_authentic = Some(m);
                    Some(m)
                }
            }
        };
        if msg.is_some() {
            self.sent += 1;
        }
        msg
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sbs_ecu::guidance::verify;

    fn ev(t_s: f64, target: Option<f64>, rate_hz: f64, stream: GuidanceStream) -> GuidanceEvent {
        GuidanceEvent {
            t_s,
            target_deg: target,
            rate_hz,
            stream,
        }
    }

    #[test]
    fn the_stream_sends_at_its_rate_signs_corrupts_replays_and_stops() {
        let key = [3u8; GUIDANCE_KEY_LEN];
        let events = [
            ev(0.1, Some(20.0), 50.0, GuidanceStream::Send),
            ev(0.5, None, 100.0, GuidanceStream::Corrupt),
            ev(0.6, None, 100.0, GuidanceStream::Replay),
            ev(0.7, None, 50.0, GuidanceStream::Stop),
        ];
        let mut tx = GuidanceSender::new(&events, key);
        let msgs: Vec<(f64, GuidanceCommand)> = (0..1000)
            .filter_map(|k| {
                let t = k as f64 * 1e-3;
                tx.at(t).map(|m| (t, m))
            })
            .collect();
        // 0.10 … 0.48 s every 20 ms: 20 authentic, then 10 corrupt, 10 replays, none
        let (good, rest): (Vec<_>, Vec<_>) = msgs.iter().partition(|(t, _)| *t < 0.5 - 1e-9);
        assert_eq!(good.len(), 20);
        assert!(good.iter().all(|(_, m)| verify(&key, m)));
        assert!(good.windows(2).all(|w| w[1].1.sequence == w[0].1.sequence + 1));
        assert!(good.iter().all(|(t, m)| m.timestamp_s == *t));
        assert_eq!(
            good[0].1.target,
            GuidanceTarget::Angle {
                wheel_angle_rad: 20.0_f64.to_radians()
            }
        );
        let corrupt: Vec<_> = rest.iter().filter(|(t, _)| *t < 0.6 - 1e-9).collect();
        assert_eq!(corrupt.len(), 10);
        assert!(corrupt.iter().all(|(_, m)| !verify(&key, m)));
        let replay: Vec<_> = rest.iter().filter(|(t, _)| *t >= 0.6 - 1e-9).collect();
        assert_eq!(replay.len(), 10);
        assert!(replay.iter().all(|(_, m)| *m == good[19].1));
        assert!(msgs.iter().all(|(t, _)| *t < 0.7 - 1e-9));
        assert_eq!(tx.sent(), 40);
    }
}
