//! The live view end to end, without a browser: a feed ticked as a run's loop ticks it, the
//! page over HTTP, frames over the WebSocket to a viewer and to a viewer that joins late, the
//! end of the run; and the control path's tick allocating nothing.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::Arc;
use std::time::{Duration, Instant};

use eda::log::{Log, LogLayout, Quantity};
use eda::run::Watch;
use eda_view::{Feed, LivePhase, LiveTask, LiveView};
use tungstenite::Message;

/// A log of `rows` ticks at 1 ms of the iiwa's 7 joints: t, phase, q, contact.
fn log_of(rows: usize) -> (Log, usize) {
    let mut quantities = vec![Quantity::Time, Quantity::Phase];
    quantities.extend((0..7).map(Quantity::JointPosition));
    quantities.push(Quantity::Contact);
    let mut log = Log {
        layout: LogLayout::from_quantities(&quantities),
        data: Vec::new(),
    };
    let w = log.width();
    log.data.reserve(rows * w);
    (log, w)
}

fn push_row(log: &mut Log, k: usize) {
    let t = k as f64 * 0.001;
    log.data.push(t);
    log.data.push(if k < 100 { 0.0 } else { 1.0 });
    for i in 0..7 {
        log.data.push(0.1 * i as f64 + t);
    }
    log.data.push(if k.is_multiple_of(40) { 1.0 } else { 0.0 });
}

fn task() -> LiveTask {
    LiveTask {
        name: "live test".into(),
        model: eda::Model::iiwa14(),
        control_period_s: 0.001,
        table_height_m: Some(0.1),
        phases: ["reach", "draw"]
            .into_iter()
            .map(|name| LivePhase {
                name: name.into(),
                tool: None,
                kind: "none",
                width_m: 0.0,
            })
            .collect(),
    }
}

type Viewer = tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>;

fn viewer(view: &LiveView) -> Viewer {
    let (ws, _) = tungstenite::connect(format!("ws://{}/live", view.addr())).unwrap();
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    }
    ws
}

/// Messages until `frames` frames came, or the end was said (with `until_end`).
fn read_until(
    ws: &mut Viewer,
    frames: usize,
    until_end: bool,
) -> (Vec<serde_json::Value>, usize, bool) {
    let (mut got, mut count, mut ended) = (Vec::new(), 0, false);
    let deadline = Instant::now() + Duration::from_secs(10);
    while (count < frames || (until_end && !ended)) && Instant::now() < deadline {
        let Ok(Message::Text(text)) = ws.read() else {
            continue;
        };
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        if let Some(f) = v.get("frames").and_then(|f| f.as_array()) {
            count += f.len();
        }
        ended |= v.get("end").is_some();
        got.push(v);
    }
    (got, count, ended)
}

#[test]
fn a_run_is_served_live_and_a_late_viewer_gets_it_from_the_start() {
    let feed = Arc::new(Feed::new(1));
    let view = LiveView::start("127.0.0.1:0".parse().unwrap(), feed.clone()).unwrap();
    // the page
    let mut http = TcpStream::connect(view.addr()).unwrap();
    http.write_all(b"GET / HTTP/1.1\r\nHost: x\r\n\r\n")
        .unwrap();
    let mut page = String::new();
    http.read_to_string(&mut page).unwrap();
    assert!(
        page.starts_with("HTTP/1.1 200 OK"),
        "{}",
        &page[..80.min(page.len())]
    );
    assert!(page.contains("eda live") && page.contains("new WebSocket"));
    let mut missing = TcpStream::connect(view.addr()).unwrap();
    missing.write_all(b"GET /nothing HTTP/1.1\r\n\r\n").unwrap();
    let mut reply = String::new();
    missing.read_to_string(&mut reply).unwrap();
    assert!(reply.starts_with("HTTP/1.1 404"), "{reply}");

    view.show(task());
    let mut first = viewer(&view);
    let (mut log, _) = log_of(400);
    // 200 ticks at 1 ms: a frame every 20 ticks, 10 frames
    for k in 0..200 {
        push_row(&mut log, k);
        feed.tick(&log);
    }
    let (got, count, _) = read_until(&mut first, 10, false);
    let hello = got.iter().find_map(|v| v.get("hello")).expect("hello");
    assert_eq!(hello["task"], "live test");
    assert_eq!(hello["dt"], 0.02);
    assert_eq!(hello["phases"][1]["name"], "draw");
    assert_eq!(count, 10);
    let frames: Vec<&serde_json::Value> = got
        .iter()
        .filter_map(|v| v.get("frames").and_then(|f| f.as_array()))
        .flatten()
        .collect();
    // a frame: t, phase, contact, the points (base, 7 bodies, the tip), p0 (none here)
    assert_eq!(frames[0][0], 0.0);
    assert_eq!(frames[9][0], 0.18);
    assert_eq!(frames[9][1], 1);
    assert_eq!(frames[2][2], 1, "tick 40 touches");
    assert_eq!(frames[0][3].as_array().unwrap().len(), 9);
    assert!(frames[0][4].is_null());
    // a viewer that joins late gets the run from its start, then what follows
    let mut late = viewer(&view);
    for k in 200..400 {
        push_row(&mut log, k);
        feed.tick(&log);
    }
    let (got, count, _) = read_until(&mut late, 20, false);
    assert!(got[0].get("hello").is_some());
    assert_eq!(count, 20);
    let first_t = got.iter().find_map(|v| {
        v.get("frames")
            .and_then(|f| f.as_array())
            .map(|f| f[0][0].clone())
    });
    assert_eq!(first_t, Some(serde_json::json!(0.0)));
    assert_eq!(feed.dropped(), 0);
    view.finish();
    let (_, _, ended) = read_until(&mut first, 0, true);
    assert!(ended, "the first viewer was not told that the run ended");
}

#[test]
fn the_control_paths_tick_allocates_nothing() {
    let feed = Feed::new(20);
    let (mut log, _) = log_of(2000);
    for k in 0..2000 {
        push_row(&mut log, k);
    }
    let mut rows = Log {
        layout: log.layout.clone(),
        data: Vec::with_capacity(log.data.len()),
    };
    let w = log.width();
    let n = eda_testing::allocations_in(|| {
        for k in 0..2000 {
            rows.data.extend_from_slice(&log.data[k * w..(k + 1) * w]);
            feed.tick(&rows);
        }
    });
    assert_eq!(n, 0, "{n} allocations in 2000 ticks");
    // every 20th tick was kept
    let mut kept = 0;
    while feed.pop().is_some() {
        kept += 1;
    }
    assert_eq!(kept, 100);
}
