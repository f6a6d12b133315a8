//! `eda run --view`: a headless browser watches a simulated run live. One page, opened as the
//! run starts, draws the arm in 3-D and is read twice, its frames grown in between; a page
//! opened later gets the run from its start. Chromium is driven over its DevTools protocol
//! (a WebSocket), so that the pages are read at real moments of the run.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use tungstenite::Message;

use super::{free_tcp_port, out_dir, tasks_dir};

/// A headless Chromium with its DevTools endpoint.
struct Browser {
    child: Child,
    port: u16,
}

impl Browser {
    fn start(chromium: &str, profile: &std::path::Path) -> Self {
        let mut child = Command::new(chromium)
            .args([
                "--headless",
                "--no-sandbox",
                "--enable-unsafe-swiftshader",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--window-size=1200,1000",
                "--remote-debugging-port=0",
            ])
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg("about:blank")
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .unwrap();
        let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
        let port = loop {
            let line = lines.next().expect("chromium ended").unwrap();
            if let Some(rest) = line.split("DevTools listening on ws://127.0.0.1:").nth(1) {
                break rest.split('/').next().unwrap().parse().unwrap();
            }
        };
        // keep draining its stderr, so that it never blocks on a full pipe
        std::thread::spawn(move || for _ in lines {});
        Self { child, port }
    }

    /// Open `url` in a new page; the page's DevTools socket.
    fn open(&self, url: &str) -> Page {
        let mut http = TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        http.set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        write!(
            http,
            "PUT /json/new?{url} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nConnection: close\r\n\r\n",
            self.port
        )
        .unwrap();
        // the reply's head, then its Content-Length of body
        let mut reply = Vec::new();
        let mut byte = [0u8; 1];
        while !reply.ends_with(b"\r\n\r\n") {
            http.read_exact(&mut byte).unwrap();
            reply.push(byte[0]);
        }
        let head = String::from_utf8_lossy(&reply).to_ascii_lowercase();
        let length: usize = head
            .split("content-length:")
            .nth(1)
            .and_then(|r| r.split("\r\n").next())
            .and_then(|v| v.trim().parse().ok())
            .expect("a Content-Length");
        let mut body = vec![0u8; length];
        http.read_exact(&mut body).unwrap();
        let target: serde_json::Value = serde_json::from_slice(&body).unwrap();
        let ws_url = target["webSocketDebuggerUrl"].as_str().unwrap();
        let (ws, _) = tungstenite::connect(ws_url).unwrap();
        if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_ref() {
            s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        }
        Page { ws, next_id: 1 }
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

struct Page {
    ws: tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>,
    next_id: u64,
}

impl Page {
    /// The page's `document.body.dataset` now.
    fn dataset(&mut self) -> serde_json::Value {
        let id = self.next_id;
        self.next_id += 1;
        let call = serde_json::json!({
            "id": id,
            "method": "Runtime.evaluate",
            "params": {
                "expression": "JSON.stringify(Object.assign({}, document.body ? document.body.dataset : {}))",
                "returnByValue": true,
            },
        });
        self.ws.send(Message::text(call.to_string())).unwrap();
        loop {
            let Message::Text(text) = self.ws.read().unwrap() else {
                continue;
            };
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            if v["id"] == id {
                let value = v["result"]["result"]["value"].as_str().unwrap_or("{}");
                return serde_json::from_str(value).unwrap();
            }
        }
    }

    /// The dataset once `ready` holds of it (polled for up to `within`).
    fn wait_for(
        &mut self,
        within: Duration,
        ready: impl Fn(&serde_json::Value) -> bool,
    ) -> serde_json::Value {
        let deadline = Instant::now() + within;
        loop {
            let d = self.dataset();
            if ready(&d) || Instant::now() > deadline {
                return d;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

fn frames(d: &serde_json::Value) -> f64 {
    d["frames"]
        .as_str()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0)
}

#[test]
fn a_browser_watches_a_simulated_run_live() {
    let Some(chromium) = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .find(|p| std::path::Path::new(p).exists())
    else {
        eprintln!("NOTICE: chromium is not installed; the live view's browser test is skipped");
        return;
    };
    let out = out_dir("live-view");
    let browser = Browser::start(chromium, &out.join("chromium-profile"));
    let addr = format!("127.0.0.1:{}", free_tcp_port());
    let task = tasks_dir().join("task1_submovements.toml");
    // a phase of 6 s, held to real time
    let mut run = Command::new(env!("CARGO_BIN_EXE_eda"))
        .args(["run", task.to_str().unwrap(), "--view", &addr])
        .args(["--report", "none", "--out"])
        .arg(out.join("run"))
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while TcpStream::connect(&addr).is_err() {
        assert!(Instant::now() < deadline, "the live view never answered");
        std::thread::sleep(Duration::from_millis(50));
    }
    let url = format!("http://{addr}/");
    let mut watching = browser.open(&url);
    let first = watching.wait_for(Duration::from_secs(10), |d| {
        d["status"] == "drawn3d" && frames(d) > 0.0
    });
    // the rate from a read half a second later (the first read may come before the page
    // has taken every message already sent to it)
    std::thread::sleep(Duration::from_millis(500));
    let base = watching.dataset();
    let since = Instant::now();
    std::thread::sleep(Duration::from_millis(1000));
    let later = watching.dataset();
    let between = since.elapsed().as_secs_f64();
    // a page opened later into the phase
    std::thread::sleep(Duration::from_millis(500));
    let mut joining = browser.open(&url);
    let joined = joining.wait_for(Duration::from_secs(10), |d| d["status"] == "drawn3d");
    let status = run.wait().unwrap();
    assert!(status.success(), "eda run --view failed");
    let ended = watching.wait_for(Duration::from_secs(5), |d| d["live"] == "ended");
    eprintln!("first {first}\nlater {later}\njoined {joined}\nended {ended}");
    for d in [&first, &later, &joined] {
        assert_eq!(d["task"], "task1-submovements", "{d}");
        assert_eq!(d["status"], "drawn3d", "{d}");
        assert_eq!(d["errors"], "0", "{d}");
        let painted: f64 = d["nonblank"].as_str().unwrap().parse().unwrap();
        assert!(painted > 20_000.0, "nearly blank: {d}");
        // every page has the run from its start, whenever it was opened
        assert_eq!(d["firstT"], "0", "{d}");
    }
    // the open page kept receiving the run as it went, 50 frames a second at 20 ms (the
    // reads' own time blurs it), and its view moved on with it, within a second of the newest
    // state (measured: 2 frames behind on an idle machine; a software renderer under the
    // parallel tests' load falls further behind)
    let rate = (frames(&later) - frames(&base)) / between;
    assert!((30.0..=70.0).contains(&rate), "{rate} frames a second");
    let shown = |d: &serde_json::Value| -> f64 { d["frame"].as_str().unwrap().parse().unwrap() };
    assert!(
        shown(&later) > shown(&base),
        "the view did not move: {base} {later}"
    );
    assert!(
        shown(&later) >= frames(&later) - 50.0,
        "the view lags the run by over a second: {later}"
    );
    // the page opened later got the frames before it at once
    assert!(frames(&joined) > frames(&later), "{joined} {later}");
    assert_eq!(
        ended["live"], "ended",
        "the page was not told the run ended"
    );
    // 6 s of phase: 300 frames, every one delivered
    assert_eq!(frames(&ended), 300.0, "{ended}");
}

/// Over FRI (eda's simulated FRI robot on loopback, in real time) the same view is fed from
/// the client's control loop: a viewer connected before the session gets every frame of the
/// phase and is told when the run ends.
#[test]
fn the_live_view_follows_a_run_over_fri() {
    // the session over loopback meets the machine's load: one that a busy machine broke is
    // tried once more, and says so
    for attempt in 0..2 {
        match watch_a_run_over_fri(attempt) {
            Ok(()) => return,
            Err(e) if attempt == 0 => eprintln!("{e}; trying once more"),
            Err(e) => panic!("{e}"),
        }
    }
}

/// One run over fri-sim with a viewer: `Err` when the session itself broke.
fn watch_a_run_over_fri(attempt: usize) -> Result<(), String> {
    let addr = format!("127.0.0.1:{}", free_tcp_port());
    let out = out_dir(&format!("live-view-fri-{attempt}"));
    let task = tasks_dir().join("task1_submovements.toml");
    let mut run = Command::new(env!("CARGO_BIN_EXE_eda"))
        .args([
            "run",
            task.to_str().unwrap(),
            "--robot",
            "fri-sim",
            "--view",
            &addr,
        ])
        .args(["--time-scale", "0.3", "--report", "none", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    let (mut ws, _) = loop {
        if let Ok(c) = tungstenite::connect(format!("ws://{addr}/live")) {
            break c;
        }
        assert!(Instant::now() < deadline, "the live view never answered");
        std::thread::sleep(Duration::from_millis(20));
    };
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    }
    let (mut task_name, mut frames, mut ended, mut phases) = (None, Vec::new(), false, 0);
    while !ended {
        let Ok(m) = ws.read() else { break };
        let Message::Text(text) = m else { continue };
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        if let Some(h) = v.get("hello") {
            task_name = h["task"].as_str().map(str::to_owned);
            phases = h["phases"].as_array().map_or(0, Vec::len);
        }
        frames.extend(v["frames"].as_array().cloned().unwrap_or_default());
        ended |= v.get("end").is_some();
    }
    let status = run.wait().unwrap();
    if !status.success() {
        return Err(format!(
            "the fri-sim session did not complete ({status}; {} frames seen)",
            frames.len()
        ));
    }
    assert_eq!(task_name.as_deref(), Some("task1-submovements"));
    assert_eq!(phases, 1);
    assert!(ended, "the viewer was not told that the run ended");
    // 6 s × 0.3 of phase at 20 ms: 90 frames, and those of the approach before it
    assert!(frames.len() >= 90, "{} frames", frames.len());
    let times: Vec<f64> = frames.iter().map(|f| f[0].as_f64().unwrap()).collect();
    assert!(
        times.windows(2).all(|w| w[1] > w[0]),
        "the frames are not in the robot's time order"
    );
    Ok(())
}
