//! A real browser drives the page: headless Chromium (Debian's /usr/bin/chromium,
//! installed by .ci/run) over the Chrome DevTools protocol. Load the page, hold ← for
//! one second, read the displayed wheel angle (> 20°), release, see it return; no
//! console errors; screenshots under target/live-browser/.
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_tungstenite::tungstenite::Message;

const CHROMIUM: &str = "/usr/bin/chromium";

struct Browser {
    child: Child,
    dir: PathBuf,
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

struct Cdp {
    ws: tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>,
    id: u64,
    errors: Vec<String>,
}

impl Cdp {
    fn event(&mut self, m: &Value) {
        let p = &m["params"];
        match m["method"].as_str() {
            Some("Runtime.exceptionThrown") => {
                self.errors.push(format!("exception: {}", p["exceptionDetails"]))
            }
            Some("Runtime.consoleAPICalled") if p["type"] == "error" => {
                self.errors.push(format!("console.error: {}", p["args"]))
            }
            Some("Log.entryAdded") if p["entry"]["level"] == "error" => {
                self.errors.push(format!("log: {}", p["entry"]["text"]))
            }
            _ => {}
        }
    }

    async fn call(&mut self, method: &str, params: Value) -> Value {
        self.id += 1;
        let id = self.id;
        let msg = json!({"id": id, "method": method, "params": params}).to_string();
        self.ws
            .send(Message::Text(msg.into()))
            .await
            .expect("send to the browser");
        loop {
            let m = tokio::time::timeout(Duration::from_secs(20), self.ws.next())
                .await
                .unwrap_or_else(|_| panic!("{method}: no answer in 20 s"))
                .expect("browser connection open")
                .expect("browser message");
            let Message::Text(t) = m else { continue };
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            if v["id"] == id {
                assert!(v.get("error").is_none(), "{method}: {v}");
                return v["result"].clone();
            }
            self.event(&v);
        }
    }

    async fn eval(&mut self, js: &str) -> Value {
        let r = self
            .call(
                "Runtime.evaluate",
                json!({"expression": js, "returnByValue": true}),
            )
            .await;
        r["result"]["value"].clone()
    }

    async fn key(&mut self, kind: &str) {
        self.call(
            "Input.dispatchKeyEvent",
            json!({"type": kind, "key": "ArrowLeft", "code": "ArrowLeft", "windowsVirtualKeyCode": 37}),
        )
        .await;
    }

    async fn wheel_angle(&mut self) -> f64 {
        let text = self
            .eval("document.getElementById('wheel-angle').textContent")
            .await;
        let s = text.as_str().unwrap_or("").trim_end_matches('°').to_string();
        s.parse()
            .unwrap_or_else(|_| panic!("displayed wheel angle `{s}`"))
    }

    async fn screenshot(&mut self, path: &Path) {
        use base64::Engine;
        let r = self
            .call("Page.captureScreenshot", json!({"format": "png"}))
            .await;
        let png = base64::engine::general_purpose::STANDARD
            .decode(r["data"].as_str().unwrap())
            .unwrap();
        assert!(png.starts_with(b"\x89PNG"), "a PNG");
        std::fs::write(path, png).unwrap();
    }
}

impl Cdp {
    /// A screenshot of one element (`#id`) at twice the scale.
    async fn screenshot_of(&mut self, id: &str, path: &Path) {
        use base64::Engine;
        let r = self
            .eval(&format!(
                "(function(){{const r=document.getElementById('{id}').getBoundingClientRect();return [r.x,r.y,r.width,r.height];}})()"
            ))
            .await;
        let v: Vec<f64> = r
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let clip = json!({"x": v[0], "y": v[1], "width": v[2], "height": v[3], "scale": 2});
        let r = self
            .call("Page.captureScreenshot", json!({"format": "png", "clip": clip}))
            .await;
        let png = base64::engine::general_purpose::STANDARD
            .decode(r["data"].as_str().unwrap())
            .unwrap();
        std::fs::write(path, png).unwrap();
    }
}

/// GET from the DevTools HTTP server (which may keep the connection open: the body
/// is read by its Content-Length).
async fn http_get(port: u16, path: &str) -> String {
    let fut = async {
        let mut s = tokio::net::TcpStream::connect(("127.0.0.1", port)).await.unwrap();
        let req = format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n");
        s.write_all(req.as_bytes()).await.unwrap();
        let mut buf = vec![];
        let mut chunk = [0u8; 4096];
        loop {
            let n = s.read(&mut chunk).await.unwrap();
            buf.extend_from_slice(&chunk[..n]);
            let text = String::from_utf8_lossy(&buf).to_string();
            if let Some((head, body)) = text.split_once("\r\n\r\n") {
                let len = head
                    .lines()
                    .find_map(|l| {
                        l.to_ascii_lowercase()
                            .strip_prefix("content-length:")
                            .map(|v| v.trim().to_string())
                    })
                    .and_then(|v| v.parse::<usize>().ok());
                if n == 0 || len.is_some_and(|len| body.len() >= len) {
                    return body.to_string();
                }
            }
            if n == 0 {
                return String::new();
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(20), fut)
        .await
        .expect("DevTools HTTP answer in time")
}

fn out_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    let d = target.join("live-browser");
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_browser_steers_left_with_the_arrow_key_and_the_wheels_return_on_release() {
    if !Path::new(CHROMIUM).exists() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have {CHROMIUM} (.ci/run installs it)"
        );
        eprintln!("skipped: no {CHROMIUM} (apt-get install chromium; .ci/run does)");
        return;
    }
    let srv = sbs_live::start(sbs_live::Options {
        listen: "127.0.0.1:0".parse().unwrap(),
        ..sbs_live::Options::default()
    })
    .await
    .unwrap();

    let dir = std::env::temp_dir().join(format!("sbs-live-chromium-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let child = Command::new(CHROMIUM)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--window-size=1500,1100",
            "--remote-debugging-port=0",
        ])
        .arg(format!("--user-data-dir={}", dir.display()))
        .arg("about:blank")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start chromium");
    let browser = Browser { child, dir };

    // the browser writes its DevTools port here once it listens
    let port_file = browser.dir.join("DevToolsActivePort");
    let mut port = None;
    for _ in 0..300 {
        if let Some(p) = std::fs::read_to_string(&port_file)
            .ok()
            .and_then(|t| t.lines().next().and_then(|l| l.parse::<u16>().ok()))
        {
            port = Some(p);
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let port = port.expect("chromium's DevTools port within 30 s");
    let list: Value = serde_json::from_str(&http_get(port, "/json/list").await).unwrap();
    let page = list
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["type"] == "page")
        .expect("a page target");
    let url = page["webSocketDebuggerUrl"].as_str().unwrap().to_string();
    let (ws, _) = tokio_tungstenite::connect_async(url).await.unwrap();
    let mut cdp = Cdp {
        ws,
        id: 0,
        errors: vec![],
    };
    cdp.call("Runtime.enable", json!({})).await;
    cdp.call("Log.enable", json!({})).await;
    cdp.call("Page.enable", json!({})).await;
    cdp.call("Page.navigate", json!({"url": format!("http://{}/", srv.http)}))
        .await;

    // the page is live once it shows simulated time
    let mut live = false;
    for _ in 0..100 {
        let s = cdp
            .eval("document.getElementById('status') && document.getElementById('status').textContent")
            .await;
        if s.as_str().is_some_and(|s| s.starts_with("t = ")) {
            live = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert!(live, "the page connected and shows state frames");
    let before = cdp.wheel_angle().await;
    assert!(before.abs() < 1.0, "straight at the start: {before}°");
    // the Fig 5 schematic is drawn from the netlist: C1's coil and its contacts are
    // there, dropped out and open at rest
    let lit = |key: &str| {
        format!("(function(){{const e=document.querySelector('[data-key=\"{key}\"]');return e?e.getAttribute('data-lit'):'absent';}})()")
    };
    assert_eq!(
        cdp.eval(&lit("main:C1")).await,
        "0",
        "C1's coil drawn, not energised"
    );
    assert_eq!(
        cdp.eval(&lit("main:C1.L1-T1")).await,
        "0",
        "C1's L1-T1 drawn open"
    );
    assert_eq!(
        cdp.eval(&lit("main:P3.7-8")).await,
        "0",
        "P3 sees the ring at centre: open"
    );
    assert_eq!(cdp.eval(&lit("main:P1")).await, "1", "P1 sees no ring: closed");
    let parts = cdp
        .eval("document.querySelectorAll('#schematic-main .part').length")
        .await;
    assert!(
        parts.as_u64().is_some_and(|n| n >= 20),
        "Fig 5's parts drawn: {parts}"
    );
    assert_eq!(
        cdp.eval("!!document.getElementById('schematic-aux') && !!document.getElementById('main-spool')")
            .await,
        true,
        "the auxiliary circuit and Fig 9's valve are drawn"
    );

    cdp.key("keyDown").await;
    tokio::time::sleep(Duration::from_secs(1)).await;
    let held = cdp.wheel_angle().await;
    let out = out_dir();
    cdp.screenshot(&out.join("turning-left.png")).await;
    cdp.screenshot_of("circuit-panel", &out.join("circuit-turning-left.png"))
        .await;
    assert!(held > 20.0, "← held for 1 s: the page shows {held}°");
    // pressing ←: b1's start contact closed, C1 picked up, S-A energised
    assert_eq!(cdp.eval(&lit("main:b1.3-4")).await, "1", "b1 3-4 closed");
    assert_eq!(cdp.eval(&lit("main:C1")).await, "1", "C1 lit after pressing ←");
    assert_eq!(
        cdp.eval(&lit("main:C1.L1-T1")).await,
        "1",
        "C1's L1-T1 drawn closed"
    );
    // S-A is fed through P1: lit while turning, both off once the ring reaches P1 at
    // the limit (Fig 5: the limit sensor in series with the valve coil)
    let (sa, p1) = (cdp.eval(&lit("main:SA")).await, cdp.eval(&lit("main:P1")).await);
    assert_eq!(sa, p1, "S-A lit exactly while P1 is closed");
    let title = cdp
        .eval("document.querySelector('[data-key=\"main:C1\"] title').textContent")
        .await;
    assert!(
        title
            .as_str()
            .is_some_and(|t| t.contains("picked up") && t.contains(" A")),
        "hover shows C1's state and current: {title}"
    );

    cdp.key("keyUp").await;
    let mut back = held;
    for _ in 0..60 {
        tokio::time::sleep(Duration::from_millis(100)).await;
        back = cdp.wheel_angle().await;
        if back.abs() < 2.0 {
            break;
        }
    }
    assert!(back.abs() < 2.0, "released: the wheels return, {back}°");
    cdp.screenshot(&out.join("returned.png")).await;
    // every built-in main circuit is drawn when the page switches to it
    for c in [
        "fig5-interlocked",
        "fig5-no-diodes",
        "fig5-two-p3",
        "fig6-triplet-ac",
        "fig7-lever",
    ] {
        cdp.eval(&format!(
            "(function(){{const s=document.getElementById('control');s.value='{c}';s.dispatchEvent(new Event('change'));}})()"
        ))
        .await;
        let mut drawn = false;
        for _ in 0..50 {
            tokio::time::sleep(Duration::from_millis(100)).await;
            let v = cdp
                .eval(&format!(
                    "(function(){{const e=document.getElementById('schematic-main');return !!e && e.getAttribute('aria-label').endsWith(' {c}') && e.querySelectorAll('.part').length>=15;}})()"
                ))
                .await;
            if v == true {
                drawn = true;
                break;
            }
        }
        assert!(drawn, "{c} drawn");
        tokio::time::sleep(Duration::from_millis(200)).await;
        cdp.screenshot_of("circuit-panel", &out.join(format!("circuit-{c}.png")))
            .await;
    }
    // under the ECU the circuit panel shows its inputs and outputs
    cdp.eval("(function(){const s=document.getElementById('control');s.value='ecu';s.dispatchEvent(new Event('change'));})()")
        .await;
    let mut ecu = false;
    for _ in 0..50 {
        tokio::time::sleep(Duration::from_millis(100)).await;
        let v = cdp
            .eval("(function(){const e=document.getElementById('ecu-io');return !!e && !e.classList.contains('hidden') && e.textContent.includes('ECU') && e.textContent.includes('aux S-A') && !document.getElementById('schematic-main');})()")
            .await;
        if v == true {
            ecu = true;
            break;
        }
    }
    assert!(ecu, "the ECU's inputs and outputs replace the schematic");
    // the page's guidance stream steers the ECU to its target, then its end hits the
    // ECU's timeout (E95 in the panel's codes)
    tokio::time::sleep(Duration::from_millis(700)).await; // the engine's start grace
    cdp.eval("(function(){document.getElementById('guide-deg').value='10';const g=document.getElementById('guide');g.checked=true;g.dispatchEvent(new Event('change'));})()")
        .await;
    let mut guided = f64::NAN;
    for _ in 0..40 {
        tokio::time::sleep(Duration::from_millis(100)).await;
        guided = cdp.wheel_angle().await;
        if (guided - 10.0).abs() < 1.0 {
            break;
        }
    }
    assert!((guided - 10.0).abs() < 1.0, "guided to 10°: {guided}°");
    cdp.eval("(function(){const g=document.getElementById('guide');g.checked=false;g.dispatchEvent(new Event('change'));})()")
        .await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let codes = cdp.eval("document.getElementById('ecu-io').textContent").await;
    assert!(
        codes.as_str().is_some_and(|t| t.contains("E95")),
        "the timeout: {codes}"
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    cdp.screenshot(&out.join("ecu.png")).await;
    cdp.screenshot_of("circuit-panel", &out.join("circuit-ecu.png"))
        .await;
    // let the page draw a few more frames before judging its console
    tokio::time::sleep(Duration::from_millis(300)).await;
    cdp.eval("1").await;
    assert!(cdp.errors.is_empty(), "console errors: {:?}", cdp.errors);
    drop(browser);
    srv.stop();
}
