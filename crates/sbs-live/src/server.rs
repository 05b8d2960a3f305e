//! The web server: the page, the WebSocket, the downloads, the real-time loop and the
//! AgOpenGPS port. The wall clock is read here, never in the model: a task turns
//! elapsed wall time × the rate into whole 1 ms steps of the session.

use crate::aog::{self, Pgn};
use crate::protocol::{self, Command};
use crate::session::Session;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};
use tokio::net::{TcpListener, UdpSocket};
use tokio::sync::{broadcast, oneshot};

/// State frames per second sent to every WebSocket client (issue 13: e.g. 50 Hz; a
/// 20 ms frame is smooth on a 60 Hz screen and ≈ 50 kB/s of JSON).
pub const FRAME_HZ: u32 = 50;

/// Wall-clock period of the stepping task, ms.
const STEP_PERIOD_MS: u64 = 5;

/// Most steps run in one period: ×10 needs 50 per 5 ms; a slower machine falls behind
/// rather than queueing work (the frame says `lagging`).
const MAX_STEPS_PER_PERIOD: u64 = 200;

/// `sbs serve`'s options.
#[derive(Debug, Clone)]
pub struct Options {
    /// HTTP address.
    pub listen: SocketAddr,
    /// Access token: required in `?token=` on the page, downloads and WebSocket.
    pub token: Option<String>,
    /// Vehicle file or built-in name; `None`: [`default_vehicle`] of the control.
    pub vehicle: Option<String>,
    /// Control variant (circuit name, netlist path or `ecu`).
    pub control: String,
    /// The AgOpenGPS steer port's address, when enabled.
    pub agopengps: Option<SocketAddr>,
    /// Port PGN 253 answers go to on the sender's address ([`aog::REPLY_PORT`]; tests
    /// use another so they can run side by side).
    pub aog_reply_port: u16,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            listen: SocketAddr::from(([127, 0, 0, 1], 8080)),
            token: None,
            vehicle: None,
            control: "fig5-dc".into(),
            agopengps: None,
            aog_reply_port: aog::REPLY_PORT,
        }
    }
}

/// The vehicle a session runs when none is given: the paper's tractor `mf135` under
/// the relay circuits; under `ecu`, `mf135-was`, the same tractor with a wheel-angle
/// sensor, which the ECU's guidance needs (without one it refuses guidance, E95).
pub fn default_vehicle(control: &str) -> &'static str {
    if sbs_sim::runner::is_ecu(control) {
        "mf135-was"
    } else {
        "mf135"
    }
}

/// The vehicle of a session: the given one, or [`default_vehicle`] of the control.
pub fn vehicle_for(given: Option<&str>, control: &str) -> String {
    given.unwrap_or(default_vehicle(control)).to_string()
}

/// Refuse to listen beyond loopback without a token (the caller exits 2).
pub fn check_exposure(o: &Options) -> Result<(), String> {
    let loopback = |a: &SocketAddr| a.ip().is_loopback();
    let exposed = !loopback(&o.listen) || o.agopengps.as_ref().is_some_and(|a| !loopback(a));
    if exposed && o.token.as_deref().is_none_or(str::is_empty) {
        return Err(format!(
            "refusing to listen on {} without --token: anyone on the network could steer; \
             give --token or listen on 127.0.0.1",
            o.listen
        ));
    }
    Ok(())
}

/// Equal in time independent of where `a` and `b` differ (length leaks, content not).
pub fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// Counters of the AgOpenGPS port.
#[derive(Debug, Default, Clone, Copy)]
struct AogStats {
    rx: u64,
    tx: u64,
    bad: u64,
    /// PGN 252/251 accepted and ignored (nothing of the machine maps to them).
    ignored_settings: u64,
    other: u64,
    last_target_deg: Option<f64>,
    /// Sequence number of the last guidance message the port sent on.
    seq: u32,
    /// The last PGN 252 and 251 received, decoded.
    settings: Option<aog::SteerSettings>,
    config: Option<aog::SteerConfig>,
}

struct Live {
    session: Session,
    /// The `--vehicle` given, if any.
    vehicle: Option<String>,
    paused: bool,
    rate: f64,
    pending_steps: u64,
    budget_steps: f64,
    lagging: bool,
    controller: Option<u64>,
    next_client: u64,
    aog: AogStats,
}

/// A request to the simulation thread, which alone owns the session (the
/// controller is not `Send`, and one owner keeps every command at a tick boundary).
enum Req {
    /// A new client: its id and hello frame.
    Hello(oneshot::Sender<(u64, String)>),
    /// A client left.
    Leave(u64),
    /// A command frame of a client: the reply frame, if any.
    Command(u64, String, oneshot::Sender<Option<String>>),
    /// The record (scenario file).
    Record(oneshot::Sender<Option<String>>),
    /// The trace CSV.
    Trace(oneshot::Sender<String>),
    /// The present session's circuit drawings (`hello.schematics`).
    Schematics(oneshot::Sender<String>),
    /// An AgOpenGPS datagram: the answer, if any.
    Datagram(Vec<u8>, oneshot::Sender<Option<Vec<u8>>>),
}

#[derive(Clone)]
struct App {
    sim: mpsc::Sender<Req>,
    token: Option<Arc<str>>,
    frames: broadcast::Sender<Arc<str>>,
}

impl App {
    async fn ask<T>(&self, make: impl FnOnce(oneshot::Sender<T>) -> Req) -> Option<T> {
        let (tx, rx) = oneshot::channel();
        self.sim.send(make(tx)).ok()?;
        rx.await.ok()
    }
}

/// A running server.
pub struct Running {
    /// The HTTP address it listens on (the port resolved).
    pub http: SocketAddr,
    /// The AgOpenGPS port's address, when enabled.
    pub agopengps: Option<SocketAddr>,
    tasks: Vec<tokio::task::JoinHandle<()>>,
}

impl Running {
    /// Stop every task.
    pub fn stop(self) {
        for t in self.tasks {
            t.abort();
        }
    }

    /// Wait until the HTTP task ends (never, unless it fails).
    pub async fn wait(mut self) {
        if let Some(t) = self.tasks.pop() {
            let _ = t.await;
        }
    }
}

/// Start the server on the present tokio runtime.
pub async fn start(o: Options) -> anyhow::Result<Running> {
    check_exposure(&o).map_err(anyhow::Error::msg)?;
    // build the first session here, so a bad vehicle or circuit fails the start
    Session::new(&vehicle_for(o.vehicle.as_deref(), &o.control), &o.control)?;
    let (frames, _) = broadcast::channel(8);
    let (sim, requests) = mpsc::channel();
    {
        let (frames, vehicle, control) = (frames.clone(), o.vehicle.clone(), o.control.clone());
        std::thread::Builder::new()
            .name("sbs-live-sim".into())
            .spawn(move || sim_thread(vehicle.as_deref(), &control, requests, frames))?;
    }
    let app = App {
        sim,
        token: o.token.as_deref().map(Arc::from),
        frames,
    };
    let mut tasks = vec![];
    let mut aog_addr = None;
    if let Some(a) = o.agopengps {
        let sock = UdpSocket::bind(a).await?;
        aog_addr = Some(sock.local_addr()?);
        tasks.push(tokio::spawn(aog_loop(app.clone(), sock, o.aog_reply_port)));
    }
    let listener = TcpListener::bind(o.listen).await?;
    let http = listener.local_addr()?;
    let router = Router::new()
        .route("/", get(page))
        .route(
            "/app.js",
            get(|| asset("text/javascript", include_str!("../assets/app.js"))),
        )
        .route(
            "/style.css",
            get(|| asset("text/css", include_str!("../assets/style.css"))),
        )
        .route("/ws", get(ws))
        .route("/record.toml", get(record))
        .route("/trace.csv", get(trace_csv))
        .route("/schematics.json", get(schematics))
        .with_state(app);
    tasks.push(tokio::spawn(async move {
        let _ = axum::serve(listener, router).await;
    }));
    Ok(Running {
        http,
        agopengps: aog_addr,
        tasks,
    })
}

/// Run the server until interrupted (the `sbs serve` command).
pub fn serve_blocking(o: Options) -> anyhow::Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let token = o.token.clone();
        let r = start(o).await?;
        match token {
            Some(t) => eprintln!("sbs serve: open http://{}/?token={t}", r.http),
            None => eprintln!("sbs serve: open http://{}/", r.http),
        }
        if let Some(a) = r.agopengps {
            eprintln!("sbs serve: AgOpenGPS steer port on udp {a}");
        }
        r.wait().await;
        Ok(())
    })
}

/// The simulation thread: steps the session by wall-clock time × rate (read here,
/// outside the model), applies requests between steps, publishes state frames.
fn sim_thread(
    vehicle: Option<&str>,
    control: &str,
    requests: mpsc::Receiver<Req>,
    frames: broadcast::Sender<Arc<str>>,
) {
    let Ok(session) = Session::new(&vehicle_for(vehicle, control), control) else {
        return;
    };
    let mut l = Live {
        session,
        vehicle: vehicle.map(str::to_string),
        paused: false,
        rate: 1.0,
        pending_steps: 0,
        budget_steps: 0.0,
        lagging: false,
        controller: None,
        next_client: 1,
        aog: AogStats::default(),
    };
    let step_period = Duration::from_millis(STEP_PERIOD_MS);
    let frame_period = Duration::from_micros(1_000_000 / FRAME_HZ as u64);
    let mut last_step = Instant::now();
    let mut next_frame = Instant::now();
    loop {
        let now = Instant::now();
        let until = (last_step + step_period).min(next_frame);
        let wait = until.saturating_duration_since(now);
        match requests.recv_timeout(wait) {
            Ok(r) => {
                l.request(r);
                continue;
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            // the server is gone
            Err(mpsc::RecvTimeoutError::Disconnected) => return,
        }
        let now = Instant::now();
        if now >= last_step + step_period {
            let wall_s = (now - last_step).as_secs_f64();
            last_step = now;
            l.advance(wall_s);
        }
        if now >= next_frame {
            next_frame += frame_period;
            if next_frame < now {
                next_frame = now + frame_period;
            }
            let _ = frames.send(Arc::from(state_frame(&l)));
        }
    }
}

impl Live {
    fn advance(&mut self, wall_s: f64) {
        let mut n = std::mem::take(&mut self.pending_steps);
        if !self.paused {
            self.budget_steps += wall_s * self.rate / 1e-3;
            let whole = self.budget_steps.floor().max(0.0);
            self.budget_steps -= whole;
            let want = whole as u64;
            self.lagging = want > MAX_STEPS_PER_PERIOD;
            n += want.min(MAX_STEPS_PER_PERIOD);
        }
        self.session.step(n);
    }

    fn request(&mut self, r: Req) {
        match r {
            Req::Hello(tx) => {
                let me = self.next_client;
                self.next_client += 1;
                let _ = tx.send((me, hello_frame(self, me)));
            }
            Req::Leave(me) => {
                if self.controller == Some(me) {
                    self.controller = None;
                }
            }
            Req::Command(me, text, tx) => {
                let _ = tx.send(handle(self, me, &text));
            }
            Req::Record(tx) => {
                let _ = tx.send(self.session.record());
            }
            Req::Trace(tx) => {
                let _ = tx.send(sbs_sim::trace::to_csv(self.session.rows()));
            }
            Req::Schematics(tx) => {
                let _ = tx.send(self.session.schematics().to_string());
            }
            Req::Datagram(d, tx) => {
                let _ = tx.send(datagram(self, &d));
            }
        }
    }
}

fn state_frame(l: &Live) -> String {
    let s = &l.session;
    let row = s.system().row();
    let mut cols = serde_json::Map::new();
    for (name, v) in sbs_sim::trace::COLUMNS.iter().zip(row.values()) {
        cols.insert((*name).into(), if v.is_finite() { json!(v) } else { Value::Null });
    }
    cols.insert("diag".into(), json!(sbs_sim::trace::diag_names(&row.diag)));
    let g = s.geometry();
    json!({
        "type": "state",
        "t_s": row.t_s,
        "paused": l.paused,
        "rate": l.rate,
        "lagging": l.lagging,
        "stopped": s.stopped,
        "control": s.control(),
        "controller": l.controller,
        "lever_geometry_mm": {"full": g.full_mm, "hold": g.hold_mm},
        "columns": cols,
        "elements": s.elements(),
        "ecu": s.ecu_io(),
        "hydraulics": s.hydraulics(),
        "follow_target_deg": s.follow().map(|f| f.target_deg),
        "guidance": {
            "messages": s.guidance_log().messages, "replays": s.guidance_log().replays,
            "last_seq": s.guidance_log().last_seq, "last_target_deg": s.guidance_log().last_target_deg,
            "last_at_s": s.guidance_log().last_at_s,
        },
        "agopengps": {
            "rx": l.aog.rx, "tx": l.aog.tx, "bad": l.aog.bad,
            "ignored_settings": l.aog.ignored_settings, "other": l.aog.other,
            "target_deg": l.aog.last_target_deg,
            "settings": l.aog.settings.map(|v| json!({
                "gain_p": v.gain_p, "high_pwm": v.high_pwm, "low_pwm": v.low_pwm, "min_pwm": v.min_pwm,
                "counts_per_deg": v.counts_per_deg, "steer_offset": v.steer_offset,
                "ackerman_fix_pct": v.ackerman_fix_pct,
            })),
            "config": l.aog.config.map(|v| json!({
                "set0": v.set0, "pulse_count_max": v.pulse_count_max, "min_speed": v.min_speed, "set1": v.set1,
            })),
        },
    })
    .to_string()
}

fn authorised(app: &App, q: &HashMap<String, String>) -> bool {
    match &app.token {
        None => true,
        Some(t) => q
            .get("token")
            .is_some_and(|g| constant_time_eq(g.as_bytes(), t.as_bytes())),
    }
}

fn refuse() -> Response {
    (
        StatusCode::UNAUTHORIZED,
        "sbs serve: a token is required: open the page as /?token=…\n",
    )
        .into_response()
}

async fn asset(mime: &'static str, body: &'static str) -> Response {
    (
        [(header::CONTENT_TYPE, mime), (header::CACHE_CONTROL, "no-cache")],
        body,
    )
        .into_response()
}

async fn page(State(app): State<App>, Query(q): Query<HashMap<String, String>>) -> Response {
    if !authorised(&app, &q) {
        return refuse();
    }
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (
                header::CONTENT_SECURITY_POLICY,
                "default-src 'self'; connect-src 'self'; style-src 'self'; img-src 'self' data:",
            ),
        ],
        include_str!("../assets/index.html"),
    )
        .into_response()
}

async fn record(State(app): State<App>, Query(q): Query<HashMap<String, String>>) -> Response {
    if !authorised(&app, &q) {
        return refuse();
    }
    match app.ask(Req::Record).await.flatten() {
        Some(text) => (
            [
                (header::CONTENT_TYPE, "application/toml"),
                (
                    header::CONTENT_DISPOSITION,
                    "attachment; filename=\"live-session.toml\"",
                ),
            ],
            text,
        )
            .into_response(),
        None => (
            StatusCode::CONFLICT,
            "nothing recorded yet: the session has not run a step\n",
        )
            .into_response(),
    }
}

async fn trace_csv(State(app): State<App>, Query(q): Query<HashMap<String, String>>) -> Response {
    if !authorised(&app, &q) {
        return refuse();
    }
    let Some(text) = app.ask(Req::Trace).await else {
        return (StatusCode::SERVICE_UNAVAILABLE, "the simulation has stopped\n").into_response();
    };
    (
        [
            (header::CONTENT_TYPE, "text/csv"),
            (header::CONTENT_DISPOSITION, "attachment; filename=\"trace.csv\""),
        ],
        text,
    )
        .into_response()
}

/// The present session's circuit drawings: a watching client fetches them when the
/// controlling client changes the control (only the controller gets the new hello).
async fn schematics(State(app): State<App>, Query(q): Query<HashMap<String, String>>) -> Response {
    if !authorised(&app, &q) {
        return refuse();
    }
    let Some(text) = app.ask(Req::Schematics).await else {
        return (StatusCode::SERVICE_UNAVAILABLE, "the simulation has stopped\n").into_response();
    };
    ([(header::CONTENT_TYPE, "application/json")], text).into_response()
}

/// The WebSocket's `Origin` must be this server (a page elsewhere may not drive it);
/// a client that sends none (not a browser) is let through.
fn origin_ok(h: &HeaderMap) -> bool {
    let Some(origin) = h.get(header::ORIGIN) else {
        return true;
    };
    let (Ok(origin), Some(Ok(host))) = (origin.to_str(), h.get(header::HOST).map(|v| v.to_str())) else {
        return false;
    };
    origin == format!("http://{host}") || origin == format!("https://{host}")
}

async fn ws(
    State(app): State<App>,
    Query(q): Query<HashMap<String, String>>,
    headers: HeaderMap,
    up: WebSocketUpgrade,
) -> Response {
    if !authorised(&app, &q) {
        return refuse();
    }
    if !origin_ok(&headers) {
        return (
            StatusCode::FORBIDDEN,
            "sbs serve: WebSocket from another origin\n",
        )
            .into_response();
    }
    up.max_message_size(protocol::MAX_COMMAND_BYTES)
        .max_frame_size(protocol::MAX_COMMAND_BYTES)
        .on_upgrade(move |s| client(app, s))
}

fn error_frame(msg: &str) -> String {
    json!({"type": "error", "error": msg}).to_string()
}

async fn client(app: App, socket: WebSocket) {
    let Some((me, hello)) = app.ask(Req::Hello).await else {
        return;
    };
    let mut frames = app.frames.subscribe();
    let (mut tx, mut rx) = socket.split();
    if tx.send(Message::Text(hello.into())).await.is_err() {
        return;
    }
    loop {
        tokio::select! {
            f = frames.recv() => match f {
                Ok(text) => {
                    if tx.send(Message::Text(text.as_ref().into())).await.is_err() {
                        break;
                    }
                }
                Err(broadcast::error::RecvError::Lagged(_)) => continue,
                Err(_) => break,
            },
            m = rx.next() => match m {
                Some(Ok(Message::Text(t))) => {
                    let reply = app.ask(|r| Req::Command(me, t.as_str().to_string(), r)).await.flatten();
                    if let Some(r) = reply {
                        if tx.send(Message::Text(r.into())).await.is_err() {
                            break;
                        }
                    }
                }
                Some(Ok(Message::Binary(_))) => {
                    if tx.send(Message::Text(error_frame("binary frames are not commands: send JSON text").into())).await.is_err() {
                        break;
                    }
                }
                Some(Ok(_)) => {}
                // a too-large frame or a broken connection ends the client
                Some(Err(_)) | None => break,
            },
        }
    }
    let _ = app.sim.send(Req::Leave(me));
}

fn hello_frame(l: &Live, me: u64) -> String {
    let g = l.session.geometry();
    json!({
        "type": "hello",
        "client": me,
        "frame_hz": FRAME_HZ,
        "vehicle": l.session.vehicle(),
        "control": l.session.control(),
        "controls": controls(),
        "faults": l.session.fault_menu(),
        "schematics": l.session.schematics(),
        "lever_geometry_mm": {"full": g.full_mm, "hold": g.hold_mm},
    })
    .to_string()
}

/// The control variants the page offers: the built-in circuits that fit the main
/// role, and the ECU.
fn controls() -> Vec<String> {
    let mut v: Vec<String> = sbs_circuit::builtin::names()
        .filter(|n| {
            sbs_sim::runner::load_circuit(n)
                .is_ok_and(|c| sbs_sim::roles::check(&c, sbs_sim::roles::Role::Main).is_ok())
        })
        .map(str::to_string)
        .collect();
    v.push(sbs_sim::runner::ECU_CONTROL.into());
    v
}

/// Handle one command; the reply, if any (an error frame, or an ack for reset).
fn handle(l: &mut Live, me: u64, text: &str) -> Option<String> {
    let cmd = match protocol::parse(text) {
        Ok(c) => c,
        Err(e) => return Some(error_frame(&e)),
    };
    // one client at a time controls: the first to send a command, until it leaves
    match l.controller {
        Some(c) if c != me => {
            return Some(error_frame(&format!(
                "client {c} is in control; this one watches"
            )));
        }
        _ => l.controller = Some(me),
    }
    let r: Result<(), String> = match cmd {
        Command::Pause(p) => {
            l.paused = p;
            l.budget_steps = 0.0;
            Ok(())
        }
        Command::Rate(r) => {
            l.rate = r;
            Ok(())
        }
        Command::Step(n) => {
            l.pending_steps = l.pending_steps.saturating_add(n).min(protocol::MAX_STEP_COUNT);
            Ok(())
        }
        Command::Reset { control } => {
            let control = control.unwrap_or_else(|| l.session.control().to_string());
            match Session::new(&vehicle_for(l.vehicle.as_deref(), &control), &control) {
                Ok(s) => {
                    l.session = s;
                    l.budget_steps = 0.0;
                    return Some(hello_frame(l, me));
                }
                Err(e) => Err(format!("reset: {e:#}")),
            }
        }
        Command::Guidance { seq, target_deg } => {
            // under the ECU: signed into its command channel (200 ms timeout); under
            // the relay circuits: the angle follower for the same timeout
            l.session
                .guidance(seq, target_deg)
                .map(|_| ())
                .map_err(|e| format!("guidance: {e:#}"))
        }
        c => l.session.apply(&c).map_err(|e| format!("{e:#}")),
    };
    r.err().map(|e| error_frame(&e))
}

async fn aog_loop(app: App, sock: UdpSocket, reply_port: u16) {
    let mut buf = vec![0u8; aog::MAX_DATAGRAM_BYTES + 1];
    loop {
        let Ok((n, from)) = sock.recv_from(&mut buf).await else {
            continue;
        };
        // a datagram longer than the buffer is cut to it: `n` is then above the limit
        let d = buf[..n].to_vec();
        let Some(reply) = app.ask(|r| Req::Datagram(d, r)).await else {
            return;
        };
        if let Some(frame) = reply {
            let to = SocketAddr::new(from.ip(), reply_port);
            let _ = sock.send_to(&frame, to).await;
        }
    }
}

/// One AgOpenGPS datagram: counted, applied, answered (PGN 254 only).
fn datagram(l: &mut Live, d: &[u8]) -> Option<Vec<u8>> {
    l.aog.rx += 1;
    match aog::parse(d) {
        Ok(Pgn::SteerData {
            speed_kmh,
            guidance_on,
            target_deg,
            ..
        }) => {
            l.aog.tx += 1;
            Some(steer_data(l, speed_kmh, guidance_on, target_deg))
        }
        Ok(p @ (Pgn::SteerSettings(_) | Pgn::SteerConfig(_))) => {
            match p {
                Pgn::SteerSettings(v) => l.aog.settings = Some(v),
                Pgn::SteerConfig(v) => l.aog.config = Some(v),
                _ => {}
            }
            l.aog.ignored_settings += 1;
            if l.aog.ignored_settings.is_power_of_two() {
                eprintln!(
                    "sbs serve: warning: AgOpenGPS PGN 252/251 decoded and ignored ({} so far): they tune a \
                     proportional drive and a raw WAS, which this switching valve and calibrated WAS do not \
                     have (docs/live.md)",
                    l.aog.ignored_settings
                );
            }
            None
        }
        Ok(Pgn::Other(_)) => {
            l.aog.other += 1;
            None
        }
        Err(_) => {
            l.aog.bad += 1;
            None
        }
    }
}

/// Apply a PGN 254 and build the PGN 253 answer. The module firmware steers only with
/// guidance on and at 0.1 km/h or more (Autosteer_UDP_v5.ino); so does this. Each
/// such PGN 254 is one guidance message ([`Session::guidance`]): under the ECU into
/// its command channel, under the relay circuits to the angle follower; both let go
/// 200 ms after the last one.
fn steer_data(l: &mut Live, speed_kmh: f64, guidance_on: bool, target_deg: f64) -> Vec<u8> {
    let s = &mut l.session;
    let now_kmh = s.system().row().speed_kmh;
    if (speed_kmh - now_kmh).abs() > 1e-9 {
        let _ = s.apply(&Command::SpeedKmh(
            speed_kmh.min(sbs_sim::scenario::MAX_SPEED_KMH),
        ));
    }
    let engaged = guidance_on && speed_kmh >= 0.1;
    if engaged {
        // one guidance message per PGN 254, numbered by the port
        l.aog.seq = l.aog.seq.wrapping_add(1);
        let _ = s.guidance(l.aog.seq, target_deg);
    } else if !s.is_ecu() {
        // the follower lets go at once; the ECU ends guidance at its timeout
        let _ = s.set_follow(None);
    }
    l.aog.last_target_deg = Some(target_deg);
    let row = l.session.system().row();
    let full = l.session.geometry().full_mm;
    let pwm = (row.lever_travel_mm.abs() / full * 255.0)
        .round()
        .clamp(0.0, 255.0) as u8;
    aog::pgn253(row.wheel_angle_deg, engaged, pwm)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_offered_control_variant_starts_a_session() {
        let c = controls();
        assert!(
            c.contains(&"fig5-dc".to_string()) && c.contains(&"ecu".to_string()),
            "{c:?}"
        );
        assert!(
            !c.contains(&"fig8-auxiliary".to_string()),
            "the aux circuit is not a main circuit"
        );
        for name in &c {
            assert!(Session::new("mf135", name).is_ok(), "{name}");
        }
    }

    #[test]
    fn the_token_comparison_is_exact() {
        assert!(constant_time_eq(b"abc", b"abc"));
        assert!(!constant_time_eq(b"abc", b"abd"));
        assert!(!constant_time_eq(b"abc", b"ab"));
        assert!(!constant_time_eq(b"", b"a"));
    }

    #[test]
    fn origin_must_be_this_host() {
        let mut h = HeaderMap::new();
        h.insert(header::HOST, "127.0.0.1:8080".parse().unwrap());
        assert!(origin_ok(&h), "no Origin: not a browser");
        h.insert(header::ORIGIN, "http://127.0.0.1:8080".parse().unwrap());
        assert!(origin_ok(&h));
        h.insert(header::ORIGIN, "http://127.0.0.1:8081".parse().unwrap());
        assert!(!origin_ok(&h));
        h.insert(header::ORIGIN, "null".parse().unwrap());
        assert!(!origin_ok(&h));
    }
}
