//! The live view's server thread: on 127.0.0.1 (or the address given) it serves the 3-D
//! page at `/` and the run's frames over a WebSocket at `/live`. It takes the samples the
//! control thread pushed ([`Feed`]), turns each into the arm's points (forward kinematics on
//! this thread, not the control thread's) and sends them to every viewer; a viewer that joins
//! late first gets the run so far (up to [`MAX_FRAMES`]).

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use eda::{Data, Model};
use tungstenite::{Message, WebSocket};

use crate::feed::{Feed, Sample};

/// The frames a late viewer gets at most (30 minutes at 20 ms); older ones are forgotten.
pub const MAX_FRAMES: usize = 90_000;

/// The largest request head the server reads (bytes).
const MAX_REQUEST: usize = 16 * 1024;

/// How often the server thread takes the feed's samples and sends them.
const POLL: Duration = Duration::from_millis(15);

/// What a viewer needs to draw a task's run: its name, the arm, the control period, the
/// table and each phase's tool.
#[derive(Clone, Debug)]
pub struct LiveTask {
    /// The task's name.
    pub name: String,
    /// The arm's model (its points are computed from the samples' q).
    pub model: Model,
    /// The task's control period (s); the view keeps a tick every 20 ms of it, as the
    /// report's replay does.
    pub control_period_s: f64,
    /// The table's height (m), when the world has one.
    pub table_height_m: Option<f64>,
    /// Each phase's name and tool.
    pub phases: Vec<LivePhase>,
}

/// A phase as the view shows it.
#[derive(Clone, Debug)]
pub struct LivePhase {
    /// Its name.
    pub name: String,
    /// The tool's frame name, when the phase holds one.
    pub tool: Option<String>,
    /// `"pen"`, `"eraser"` or `"none"`.
    pub kind: &'static str,
    /// An eraser's width (m).
    pub width_m: f64,
}

/// A running live view: its address, and the feed to give the runs it shows.
#[derive(Debug)]
pub struct LiveView {
    addr: SocketAddr,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

#[derive(Debug)]
struct Shared {
    feed: Arc<Feed>,
    /// The task being shown, set by [`LiveView::show`] (taken by the server thread).
    next: Mutex<Option<LiveTask>>,
    stop: AtomicBool,
}

impl LiveView {
    /// Serve a live view on `addr` (port 0: any free port), fed by `feed`.
    pub fn start(addr: SocketAddr, feed: Arc<Feed>) -> std::io::Result<Self> {
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let shared = Arc::new(Shared {
            feed,
            next: Mutex::new(None),
            stop: AtomicBool::new(false),
        });
        let inner = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("eda-live-view".into())
            .spawn(move || serve(listener, &inner))?;
        Ok(Self {
            addr,
            shared,
            thread: Some(thread),
        })
    }

    /// Where it is served.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Show `task` from now on: the viewers are told, and the frames start anew. Call it
    /// before the task's run starts (not from the control loop).
    pub fn show(&self, task: LiveTask) {
        self.shared.feed.restart(task.stride());
        if let Ok(mut next) = self.shared.next.lock() {
            *next = Some(task);
        }
    }

    /// Send what the feed still holds, tell the viewers the run is over, and stop serving.
    pub fn finish(mut self) {
        self.stop_thread();
    }

    fn stop_thread(&mut self) {
        self.shared.feed.end();
        self.shared.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.stop_thread();
    }
}

/// What the server thread keeps of the task shown.
struct Shown {
    task: LiveTask,
    data: Data,
    hello: String,
    frames: VecDeque<String>,
}

impl Shown {
    fn new(task: LiveTask) -> Self {
        let data = Data::new(&task.model);
        let hello = hello_json(&task);
        Self {
            task,
            data,
            hello,
            frames: VecDeque::new(),
        }
    }

    /// One sample as a frame's JSON: `[t, phase, contact, [points], [p0] | null]` (`None`:
    /// a sample of another arm).
    fn frame(&mut self, s: &Sample) -> Option<String> {
        if s.joints != self.task.model.dof() {
            return None;
        }
        let q = &s.q[..s.joints];
        use std::fmt::Write as _;
        let pts = eda_task::record::replay_points(&self.task.model, &mut self.data, q);
        let mut f = format!("[{:.4},{},{},[", s.t, s.phase, u8::from(s.contact));
        for (i, p) in pts.iter().enumerate() {
            let comma = if i > 0 { "," } else { "" };
            let _ = write!(f, "{comma}[{:.4},{:.4},{:.4}]", p[0], p[1], p[2]);
        }
        let _ = match s.virtual_m {
            Some(v) => write!(f, "],[{:.4},{:.4},{:.4}]]", v[0], v[1], v[2]),
            None => write!(f, "],null]"),
        };
        Some(f)
    }
}

impl LiveTask {
    /// What the view shows of `spec`'s run on `model`.
    pub fn of<E: eda_task::Environment>(spec: &eda_task::TaskSpec<E>, model: &Model) -> Self {
        use eda_task::environment::{Contact, ToolShape};
        let phases = spec
            .phases
            .iter()
            .map(|p| {
                let tool = spec.tool_of(p);
                let (kind, width_m) = tool
                    .map_or(ToolShape::None, |t| t.contact.shape())
                    .replay_kind();
                LivePhase {
                    name: p.name.clone(),
                    tool: tool.map(|t| t.name.clone()),
                    kind,
                    width_m,
                }
            })
            .collect();
        Self {
            name: spec.name.clone(),
            model: model.clone(),
            control_period_s: spec.control_period_s,
            table_height_m: spec.environment.table_height_m(),
            phases,
        }
    }

    /// Ticks between two frames: 20 ms of robot time (the report's replay rate).
    pub fn stride(&self) -> usize {
        (0.02 / self.control_period_s).round().max(1.0) as usize
    }
}

fn hello_json(task: &LiveTask) -> String {
    let names = eda_task::record::replay_names(&task.model);
    let tip = 1 + task.model.bodies().len();
    let phases: Vec<serde_json::Value> = task
        .phases
        .iter()
        .map(|p| {
            let point = p
                .tool
                .as_ref()
                .and_then(|t| names.iter().position(|n| n == t));
            serde_json::json!({"name": p.name, "point": point, "kind": p.kind, "width": p.width_m})
        })
        .collect();
    serde_json::json!({
        "hello": {
            "task": task.name,
            "tip": tip,
            "dt": task.control_period_s * task.stride() as f64,
            "table": task.table_height_m,
            "phases": phases,
        }
    })
    .to_string()
}

fn batch_json<S: AsRef<str>>(frames: &[S]) -> String {
    let mut s = String::from("{\"frames\":[");
    for (i, f) in frames.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        s.push_str(f.as_ref());
    }
    s.push_str("]}");
    s
}

fn serve(listener: TcpListener, shared: &Shared) {
    let page = eda_report::live::live_page();
    let mut viewers: Vec<WebSocket<TcpStream>> = Vec::new();
    let mut shown: Option<Shown> = None;
    let mut told_end = false;
    loop {
        let stopping = shared.stop.load(Ordering::Acquire);
        // a new task: every viewer starts anew
        if let Some(task) = shared.next.lock().ok().and_then(|mut n| n.take()) {
            let s = Shown::new(task);
            broadcast(&mut viewers, &s.hello);
            shown = Some(s);
            told_end = false;
        }
        // new viewers get the task and its frames so far
        while let Ok((stream, _)) = listener.accept() {
            if let Some(mut ws) = answer(stream, &page) {
                if let Some(s) = &shown {
                    let (a, b) = s.frames.as_slices();
                    let ok = send(&mut ws, &s.hello)
                        && a.chunks(500)
                            .chain(b.chunks(500))
                            .all(|c| send(&mut ws, &batch_json(c)))
                        && (!told_end || send(&mut ws, "{\"end\":true}"));
                    if !ok {
                        continue;
                    }
                }
                viewers.push(ws);
            }
        }
        // the samples since the last poll, kept and sent on
        if let Some(s) = shown.as_mut() {
            let mut added = 0;
            while let Some(sample) = shared.feed.pop() {
                if let Some(f) = s.frame(&sample) {
                    s.frames.push_back(f);
                    added += 1;
                    if s.frames.len() > MAX_FRAMES {
                        s.frames.pop_front();
                    }
                }
            }
            let added = added.min(s.frames.len());
            if added > 0 {
                let new: Vec<&str> = s
                    .frames
                    .iter()
                    .skip(s.frames.len() - added)
                    .map(String::as_str)
                    .collect();
                broadcast(&mut viewers, &batch_json(&new));
            }
        } else {
            // no task shown: nothing to draw them with
            while shared.feed.pop().is_some() {}
        }
        if shared.feed.is_ended() && !told_end && shown.is_some() {
            broadcast(&mut viewers, "{\"end\":true}");
            told_end = true;
        }
        if stopping {
            for mut v in viewers {
                let _ = v.close(None);
                let _ = v.flush();
            }
            return;
        }
        std::thread::sleep(POLL);
    }
}

fn send(ws: &mut WebSocket<TcpStream>, text: &str) -> bool {
    ws.send(Message::text(text.to_owned())).is_ok()
}

/// Send `text` to every viewer; one that cannot take it is dropped.
fn broadcast(viewers: &mut Vec<WebSocket<TcpStream>>, text: &str) {
    viewers.retain_mut(|ws| send(ws, text));
}

/// Answer one connection: `/live` becomes a viewer's WebSocket, `/` gets the page, anything
/// else 404. A request that does not come within a second, or is larger than
/// [`MAX_REQUEST`], is dropped.
fn answer(stream: TcpStream, page: &str) -> Option<WebSocket<TcpStream>> {
    stream.set_nonblocking(false).ok()?;
    stream.set_read_timeout(Some(Duration::from_secs(1))).ok()?;
    stream
        .set_write_timeout(Some(Duration::from_secs(2)))
        .ok()?;
    let _ = stream.set_nodelay(true);
    // the request line decides, read without taking it from the stream
    let mut head = [0u8; 1024];
    let mut seen = 0;
    for _ in 0..20 {
        seen = stream.peek(&mut head).ok()?;
        if head[..seen].windows(2).any(|w| w == b"\r\n") || seen == head.len() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let line = String::from_utf8_lossy(&head[..seen]);
    let path = line.split_whitespace().nth(1).unwrap_or("");
    if path == "/live" {
        return tungstenite::accept(stream).ok();
    }
    let mut stream = stream;
    read_head(&mut stream)?;
    let (status, body, kind) = if path == "/" || path.starts_with("/?") || path.starts_with("/#") {
        ("200 OK", page, "text/html; charset=utf-8")
    } else {
        ("404 Not Found", "not found\n", "text/plain; charset=utf-8")
    };
    let reply = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(reply.as_bytes());
    let _ = stream.write_all(body.as_bytes());
    let _ = stream.flush();
    None
}

/// Read a request's head, up to its blank line ([`MAX_REQUEST`] at most).
fn read_head(stream: &mut TcpStream) -> Option<()> {
    let mut got = Vec::with_capacity(1024);
    let mut buf = [0u8; 1024];
    while !got.windows(4).any(|w| w == b"\r\n\r\n") {
        let k = stream.read(&mut buf).ok()?;
        if k == 0 || got.len() + k > MAX_REQUEST {
            return None;
        }
        got.extend_from_slice(&buf[..k]);
    }
    Some(())
}
