//! `sbs serve` over real sockets on loopback: the WebSocket's frames and commands,
//! the downloads, the AgOpenGPS port, the token and Origin checks.
mod common;
use common::*;
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn state_frames_arrive_at_fifty_per_second() {
    let srv = server(sbs_live::Options::default()).await;
    let mut ws = connect(srv.http, "").await;
    let hello = next_of(&mut ws, "hello", 5.0).await;
    assert_eq!(hello["frame_hz"], 50);
    next_of(&mut ws, "state", 5.0).await;
    let start = tokio::time::Instant::now();
    let mut n = 0;
    let mut first_t = None;
    let mut last_t = 0.0;
    while start.elapsed() < Duration::from_secs(2) {
        let f = next_of(&mut ws, "state", 2.0).await;
        let t = f["t_s"].as_f64().unwrap();
        first_t.get_or_insert(t);
        last_t = t;
        n += 1;
    }
    // 2 s at 50 Hz: 100 frames; a loaded CI machine may stretch a few periods
    assert!((85..=105).contains(&n), "{n} frames in 2 s");
    // and simulated time runs at ×1 of the wall clock
    let sim = last_t - first_t.unwrap();
    assert!((1.6..=2.2).contains(&sim), "{sim} s simulated in 2 s");
    srv.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_lever_command_turns_the_wheels_and_release_returns_them() {
    // The waits are on the simulated clock of the frames (`t_s`), not the wall's: the
    // server paces the run at ×1 of the wall clock, but a loaded machine lets it fall
    // behind, and 1.2 s of wall time was then less than 1.2 s of steering.
    async fn state_after(ws: &mut Ws, t_s: f64) -> serde_json::Value {
        loop {
            let f = next_of(ws, "state", 10.0).await;
            if f["t_s"].as_f64().unwrap() >= t_s {
                return f;
            }
        }
    }
    let srv = server(sbs_live::Options::default()).await;
    let mut ws = connect(srv.http, "").await;
    let t0 = latest_state(&mut ws).await["t_s"].as_f64().unwrap();
    send(&mut ws, r#"{"lever":"left"}"#).await;
    let f = state_after(&mut ws, t0 + 1.2).await;
    let a = f["columns"]["wheel_angle_deg"].as_f64().unwrap();
    assert!(a > 20.0, "left for 1.2 s: {a}°: {f}");
    assert!(f["columns"]["lever_travel_mm"].as_f64().unwrap() > 5.0);
    let t1 = f["t_s"].as_f64().unwrap();
    send(&mut ws, r#"{"lever":"neutral"}"#).await;
    let f = state_after(&mut ws, t1 + 2.5).await;
    let back = f["columns"]["wheel_angle_deg"].as_f64().unwrap();
    assert!(back.abs() < 3.0, "released: back to straight, {back}°");
    srv.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_frames_get_error_frames_and_the_server_lives_on() {
    let srv = server(sbs_live::Options::default()).await;
    let mut ws = connect(srv.http, "").await;
    next_of(&mut ws, "hello", 5.0).await;
    for bad in ["not json", r#"{"lever":"up"}"#, r#"{"warp":1}"#, "[]"] {
        send(&mut ws, bad).await;
        let e = next_of(&mut ws, "error", 3.0).await;
        assert!(e["error"].as_str().unwrap().contains("expected"), "{bad}: {e}");
    }
    // a guidance message that lacks its target says what it expected
    send(&mut ws, r#"{"guidance":{"seq":17}}"#).await;
    let e = next_of(&mut ws, "error", 3.0).await;
    assert!(
        e["error"].as_str().unwrap().contains("guidance.target_deg"),
        "{e}"
    );
    // a valid command makes this client the one in control
    send(&mut ws, r#"{"rate":1}"#).await;
    // a second client watches while the first controls
    let mut other = connect(srv.http, "").await;
    next_of(&mut other, "hello", 5.0).await;
    send(&mut other, r#"{"lever":"left"}"#).await;
    let e = next_of(&mut other, "error", 3.0).await;
    assert!(e["error"].as_str().unwrap().contains("in control"), "{e}");
    next_of(&mut other, "state", 3.0).await;
    // the controller changes the control: only it gets the new hello; a watcher sees
    // the control change in the state frames and fetches the new drawings
    send(&mut ws, r#"{"reset":{"control":"fig7-lever"}}"#).await;
    next_of(&mut ws, "hello", 5.0).await;
    loop {
        if next_of(&mut other, "state", 3.0).await["control"] == "fig7-lever" {
            break;
        }
    }
    let (status, body) = get(srv.http, "/schematics.json").await;
    assert_eq!(status, 200);
    let drawings: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(drawings[0]["name"], "fig7-lever", "{drawings}");
    assert_eq!(drawings[1]["name"], "fig8-auxiliary");
    // an oversized frame closes that connection only
    let _ = futures_util::SinkExt::send(
        &mut other,
        tokio_tungstenite::tungstenite::Message::Text("x".repeat(10_000).into()),
    )
    .await;
    next_of(&mut ws, "state", 3.0).await;
    assert_eq!(get(srv.http, "/").await.0, 200);
    srv.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_recorded_session_replays_to_the_same_trace_bit_for_bit() {
    let srv = server(sbs_live::Options::default()).await;
    let mut ws = connect(srv.http, "").await;
    next_of(&mut ws, "state", 5.0).await;
    send(&mut ws, r#"{"rate":5}"#).await;
    let script: [(&str, u64); 8] = [
        (r#"{"speed_kmh":6}"#, 100),
        (r#"{"lever":"left"}"#, 150),
        (r#"{"lever":"left-hold"}"#, 200),
        (r#"{"fault":{"element":"C1","kind":"welded"}}"#, 100),
        (r#"{"lever_travel_mm":-4.5}"#, 100),
        (r#"{"lever":"neutral"}"#, 150),
        (r#"{"engine":false}"#, 50),
        (r#"{"aux":"right"}"#, 200),
    ];
    for (cmd, wait_ms) in script {
        send(&mut ws, cmd).await;
        tokio::time::sleep(Duration::from_millis(wait_ms)).await;
    }
    send(&mut ws, r#"{"pause":true}"#).await;
    loop {
        if next_of(&mut ws, "state", 3.0).await["paused"] == true {
            break;
        }
    }
    let (s1, record) = get(srv.http, "/record.toml").await;
    let (s2, live_csv) = get(srv.http, "/trace.csv").await;
    assert_eq!((s1, s2), (200, 200));
    assert!(
        record.contains("[[fault]]") && record.contains("travel_mm = -4.5"),
        "{record}"
    );
    srv.stop();

    let scenario = sbs_sim::Scenario::parse(&record, "live-session.toml").expect("the record parses");
    let prepared = sbs_sim::runner::prepare(&scenario, None, None).unwrap();
    let replay = prepared.run(sbs_sim::system::Steps::default(), |_| {}).unwrap();
    let replay_csv = sbs_sim::trace::to_csv(&replay.rows);
    assert!(replay.rows.len() > 1000, "{} rows", replay.rows.len());
    assert_eq!(live_csv.lines().count(), replay_csv.lines().count());
    for (i, (a, b)) in live_csv.lines().zip(replay_csv.lines()).enumerate() {
        assert_eq!(a, b, "line {i}");
    }
    assert!(
        replay.rows.iter().any(|r| r.wheel_angle_deg > 5.0),
        "the session steered"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_guidance_stream_over_the_websocket_is_followed_by_the_ecu_and_its_stop_hits_the_timeout() {
    let srv = server(sbs_live::Options {
        control: "ecu".into(),
        ..sbs_live::Options::default()
    })
    .await;
    let mut ws = connect(srv.http, "").await;
    let hello = next_of(&mut ws, "hello", 5.0).await;
    assert_eq!(hello["vehicle"], "mf135-was", "the ECU's guidance needs the WAS");
    // past the engine's start grace (0.5 s)
    tokio::time::sleep(Duration::from_millis(700)).await;
    // 50 Hz for 2.5 s of wall clock
    let start = tokio::time::Instant::now();
    let mut seq = 0u32;
    while start.elapsed() < Duration::from_millis(2500) {
        seq += 1;
        send(
            &mut ws,
            &format!(r#"{{"guidance":{{"seq":{seq},"target_deg":12.0}}}}"#),
        )
        .await;
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let f = latest_state(&mut ws).await;
    let a = f["columns"]["wheel_angle_deg"].as_f64().unwrap();
    assert!((a - 12.0).abs() < 1.0, "followed to {a}°: {f}");
    assert_eq!(f["ecu"]["guidance"]["last_seq"], seq, "{f}");
    // the client goes silent: guidance ends at the ECU's 200 ms timeout (E95)
    tokio::time::sleep(Duration::from_millis(500)).await;
    let f = latest_state(&mut ws).await;
    let diag = f["ecu"]["diag"].as_array().unwrap();
    assert!(diag.iter().any(|c| c == "E95"), "{f}");
    send(&mut ws, r#"{"pause":true}"#).await;
    while next_of(&mut ws, "state", 3.0).await["paused"] != true {}
    let (status, record) = get(srv.http, "/record.toml").await;
    assert_eq!(status, 200);
    srv.stop();
    // the record replays, and in it the timeout lands 200 ms after the last message
    let scenario = sbs_sim::Scenario::parse(&record, "live-session.toml").expect("the record parses");
    let sends: Vec<f64> = scenario
        .guidance
        .iter()
        .filter(|g| g.stream == sbs_sim::scenario::GuidanceStream::Send)
        .map(|g| g.t_s)
        .collect();
    assert!(sends.len() >= 100, "{} messages in 2.5 s at 50 Hz", sends.len());
    let replay = sbs_sim::runner::prepare(&scenario, None, None)
        .unwrap()
        .run(sbs_sim::system::Steps::default(), |_| {})
        .unwrap();
    let e95 = replay
        .rows
        .iter()
        .find(|r| sbs_sim::trace::diag_names(&r.diag).iter().any(|c| c == "E95"))
        .expect("E95 in the replay")
        .t_s;
    let last = *sends.last().unwrap();
    assert!(
        e95 > last + 0.2 && e95 <= last + 0.203,
        "last message {last} s, E95 at {e95} s"
    );
}

/// An AgIO frame (src 0x7F) with the CRC by its definition: sum of src..data, low byte.
fn frame(pgn: u8, data: &[u8]) -> Vec<u8> {
    let mut f = vec![0x80, 0x81, 0x7F, pgn, data.len() as u8];
    f.extend_from_slice(data);
    let sum: u32 = f[2..].iter().map(|b| u32::from(*b)).sum();
    f.push((sum % 256) as u8);
    f
}

/// Send a datagram to the port and wait for its 14-byte answer.
async fn exchange(agio: &tokio::net::UdpSocket, port: std::net::SocketAddr, pkt: &[u8]) -> [u8; 14] {
    agio.send_to(pkt, port).await.unwrap();
    let mut b = [0u8; 64];
    let (n, _) = tokio::time::timeout(Duration::from_secs(2), agio.recv_from(&mut b))
        .await
        .expect("a PGN 253 in time")
        .unwrap();
    assert_eq!(n, 14);
    let mut out = [0u8; 14];
    out.copy_from_slice(&b[..14]);
    out
}

fn pgn254(speed_kmh: f64, on: bool, target_deg: f64) -> Vec<u8> {
    let s = ((speed_kmh * 10.0).round() as u16).to_le_bytes();
    let a = ((target_deg * 100.0).round() as i16).to_le_bytes();
    let mut f = vec![
        0x80, 0x81, 0x7F, 254, 8, s[0], s[1], on as u8, a[0], a[1], 0, 0, 0,
    ];
    // the CRC by its definition: sum of src..data, low byte
    let sum: u32 = f[2..].iter().map(|b| u32::from(*b)).sum();
    f.push((sum % 256) as u8);
    f
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pgn_254_in_gives_pgn_253_out_and_the_wheels_approach_the_target() {
    // AgIO's side: a socket that receives the module's answers
    let agio = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let srv = server(sbs_live::Options {
        agopengps: Some("127.0.0.1:0".parse().unwrap()),
        aog_reply_port: agio.local_addr().unwrap().port(),
        ..sbs_live::Options::default()
    })
    .await;
    let port = srv.agopengps.unwrap();
    let mut buf = [0u8; 64];
    let mut angles = vec![];
    for _ in 0..30 {
        agio.send_to(&pgn254(5.0, true, 15.0), port).await.unwrap();
        let (n, from) = tokio::time::timeout(Duration::from_secs(2), agio.recv_from(&mut buf))
            .await
            .expect("a PGN 253 in time")
            .unwrap();
        assert_eq!(from, port);
        let f = &buf[..n];
        assert_eq!(n, 14);
        assert_eq!(&f[..5], &[0x80, 0x81, 0x7E, 253, 8]);
        let sum: u32 = f[2..13].iter().map(|b| u32::from(*b)).sum();
        assert_eq!(u32::from(f[13]), sum % 256, "CRC");
        assert_eq!(f[11] & 0b10, 0, "steer switch reads engaged");
        angles.push(f64::from(i16::from_le_bytes([f[5], f[6]])) / 100.0);
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let last = *angles.last().unwrap();
    assert!(
        (last - 15.0).abs() < 3.0,
        "after 3 s: {last}° (want ≈ 15°): {angles:?}"
    );
    assert!(angles[0] < 5.0, "it started straight: {}", angles[0]);
    // settings and junk are counted, not answered
    let mut ws = connect(srv.http, "").await;
    // settings and config are decoded and counted, not answered; junk is counted
    agio.send_to(&frame(252, &[20, 235, 50, 40, 110, 0xD4, 0xFE, 100]), port)
        .await
        .unwrap();
    agio.send_to(&frame(251, &[0b0010_0000, 3, 5, 0, 0, 0, 0, 0]), port)
        .await
        .unwrap();
    // a PGN 252 with no data (the firmware's have 8 bytes); CRC (0x7F + 252) mod 256 = 0x7B
    agio.send_to(&[0x80, 0x81, 0x7F, 252, 0, 0x7B], port)
        .await
        .unwrap();
    agio.send_to(b"garbage", port).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let f = latest_state(&mut ws).await;
    assert_eq!(f["agopengps"]["ignored_settings"], 2, "{f}");
    assert_eq!(f["agopengps"]["bad"], 2, "{f}");
    assert_eq!(f["agopengps"]["settings"]["gain_p"], 20, "{f}");
    assert_eq!(f["agopengps"]["settings"]["steer_offset"], -300, "{f}");
    assert_eq!(f["agopengps"]["config"]["set0"], 32, "{f}");
    // nothing was answered to them: the next datagram AgIO sees answers a PGN 254
    agio.send_to(&pgn254(5.0, true, 15.0), port).await.unwrap();
    let (n, _) = tokio::time::timeout(Duration::from_secs(2), agio.recv_from(&mut buf))
        .await
        .expect("a PGN 253 in time")
        .unwrap();
    assert_eq!((n, buf[3]), (14, 253));
    assert_eq!(f["columns"]["speed_kmh"], 5.0);
    srv.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pgn_254_under_the_ecu_steers_through_its_guidance_channel_and_guidance_off_hits_the_timeout() {
    let agio = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let srv = server(sbs_live::Options {
        control: "ecu".into(),
        agopengps: Some("127.0.0.1:0".parse().unwrap()),
        aog_reply_port: agio.local_addr().unwrap().port(),
        ..sbs_live::Options::default()
    })
    .await;
    let port = srv.agopengps.unwrap();
    let mut ws = connect(srv.http, "").await;
    next_of(&mut ws, "state", 5.0).await;
    tokio::time::sleep(Duration::from_millis(700)).await; // the engine's start grace
                                                          // AgOpenGPS sends PGN 254 at its fix rate: 10 Hz, inside the 200 ms timeout
    let mut last = [0u8; 14];
    for _ in 0..30 {
        last = exchange(&agio, port, &pgn254(4.0, true, -10.0)).await;
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let angle = f64::from(i16::from_le_bytes([last[5], last[6]])) / 100.0;
    assert!((angle + 10.0).abs() < 1.0, "the ECU followed -10°: {angle}°");
    assert_eq!(last[11] & 0b10, 0, "engaged");
    // guidance off: nothing more reaches the channel; the ECU's timeout ends it
    let off = exchange(&agio, port, &pgn254(4.0, false, -10.0)).await;
    assert_eq!(off[11] & 0b10, 0b10, "the steer switch reads off");
    tokio::time::sleep(Duration::from_millis(400)).await;
    let f = latest_state(&mut ws).await;
    assert!(
        f["ecu"]["diag"].as_array().unwrap().iter().any(|c| c == "E95"),
        "{f}"
    );
    srv.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_token_guards_the_page_downloads_and_websocket_and_origin_is_checked() {
    let srv = server(sbs_live::Options {
        token: Some("s3cret".into()),
        ..sbs_live::Options::default()
    })
    .await;
    assert_eq!(get(srv.http, "/").await.0, 401);
    assert_eq!(get(srv.http, "/?token=s3creT").await.0, 401);
    assert_eq!(get(srv.http, "/?token=s3cret").await.0, 200);
    assert_eq!(get(srv.http, "/trace.csv").await.0, 401);
    let url = format!("ws://{}/ws?token=nope", srv.http);
    assert!(tokio_tungstenite::connect_async(url).await.is_err());
    let mut ws = connect(srv.http, "?token=s3cret").await;
    next_of(&mut ws, "hello", 5.0).await;
    // a page of another origin may not open the WebSocket
    use tokio_tungstenite::tungstenite::client::IntoClientRequest;
    let mut req = format!("ws://{}/ws?token=s3cret", srv.http)
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Origin", "http://evil.example".parse().unwrap());
    assert!(tokio_tungstenite::connect_async(req).await.is_err());
    srv.stop();
}

#[test]
fn listening_beyond_loopback_needs_a_token() {
    let o = sbs_live::Options {
        listen: "0.0.0.0:8080".parse().unwrap(),
        ..sbs_live::Options::default()
    };
    assert!(sbs_live::check_exposure(&o).unwrap_err().contains("--token"));
    let with = sbs_live::Options {
        token: Some("t".into()),
        ..o
    };
    assert!(sbs_live::check_exposure(&with).is_ok());
    assert!(sbs_live::check_exposure(&sbs_live::Options::default()).is_ok());
}
