//! `sbs serve`'s refusals happen before it listens: exit 2 with a message.
use std::process::Command;

fn sbs(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sbs"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn serve_beyond_loopback_without_a_token_exits_2() {
    let o = sbs(&["serve", "--listen", "0.0.0.0:0"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--token"), "{err}");
}

#[test]
fn serve_with_a_bad_address_or_control_exits_2() {
    let o = sbs(&["serve", "--listen", "localhost"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--listen"));
    let o = sbs(&["serve", "--listen", "127.0.0.1:0", "--control", "fig99"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A live session under the ECU, steered by guidance messages (a stream, a replayed
/// sequence number, a silent client meeting the 200 ms timeout, the lever taking
/// over), recorded and run by the `sbs simulate` binary: the same trace, line by line.
#[test]
fn a_recorded_guidance_session_replays_bit_for_bit_in_sbs_simulate() {
    use sbs_live::protocol::Command as C;
    use sbs_sim::scenario::LeverPosition;
    let mut s = sbs_live::session::Session::new("mf135-was", "ecu").unwrap();
    s.apply(&C::SpeedKmh(5.0)).unwrap();
    s.step(600);
    for seq in 1..=80u32 {
        s.guidance(seq, 14.0).unwrap();
        s.step(20);
    }
    s.guidance(80, -14.0).unwrap(); // a replay
    s.step(400); // silent: the timeout
    s.apply(&C::Lever(LeverPosition::Right)).unwrap();
    s.step(300);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("live-session.toml");
    std::fs::write(&file, s.record().unwrap()).unwrap();
    let out = dir.path().join("o");
    let o = Command::new(env!("CARGO_BIN_EXE_sbs"))
        .args(["simulate", file.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let replayed = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let live = sbs_sim::trace::to_csv(s.rows());
    assert_eq!(replayed.lines().count(), live.lines().count());
    for (i, (a, b)) in replayed.lines().zip(live.lines()).enumerate() {
        assert_eq!(a, b, "line {i}");
    }
    // and the session did steer under guidance
    assert!(s.rows().iter().any(|r| r.wheel_angle_deg > 10.0));
}
