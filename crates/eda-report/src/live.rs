//! The live view's page (`eda run … --view`): the report's 3-D replay, fed over a WebSocket
//! at `/live` on the page's own host while the run goes (the server is `eda-view`). Messages:
//! `{"hello": {task, tip, dt, table, phases}}` when a task starts (the page starts anew),
//! `{"frames": [[t, phase, contact, [points], p0 | null], …]}` as the run goes, and
//! `{"end": true}` when it is over.

use crate::html::{REPLAY3D_JS, REPLAY_JS, STYLE, THREE_JS};

/// The bootstrap: builds `REPLAY` from the messages and starts the 3-D view at the first
/// frames. What a browser test reads: `data-status` (`waiting`, `live`, `ended`,
/// `disconnected`, then the view's own `drawn3d`), `data-frames`, `data-first-t`,
/// `data-task`.
const LIVE_JS: &str = r#"
(function () {
  const R = REPLAY, body = document.body, state = document.getElementById('state');
  let started = false, hello = null, ended = false;
  const say = (s, text) => { body.dataset.live = s; state.textContent = text; };
  // the ink a new phase starts with: every point where a pen phase's tool touched so far
  // (erasing is not shown live; the report's ink is the canvas's)
  const inkSoFar = () => {
    const pts = [];
    R.phases.forEach((p, j) => {
      if (p.kind !== 'pen') return;
      const stop = j + 1 < R.phases.length ? R.phases[j + 1].start : R.frames.length;
      for (let f = p.start; f < stop; f++) {
        if (R.contact[f] !== 1) continue;
        const q = p.point === null ? R.frames[f][Math.min(R.tip, R.frames[f].length - 1)] : R.frames[f][p.point];
        pts.push([q[0], q[1]]);
      }
    });
    return pts;
  };
  say('waiting', 'waiting for the run…');
  const ws = new WebSocket('ws://' + location.host + '/live');
  ws.onmessage = (e) => {
    const m = JSON.parse(e.data);
    if (m.hello) {
      // a second task: start the page anew (it gets the new task's frames so far)
      if (hello !== null) { location.reload(); return; }
      hello = m.hello;
      R.tip = hello.tip; R.dt = hello.dt; R.table = hello.table;
      document.getElementById('task').textContent = hello.task;
      body.dataset.task = hello.task;
      say('live', 'live: ' + hello.task);
    }
    if (m.frames) {
      let phase = R.phases.length ? R.phaseIndex[R.phaseIndex.length - 1] : -1;
      for (const f of m.frames) {
        if (f[1] !== phase && hello && hello.phases[f[1]]) {
          phase = f[1];
          if (R.phases.length) R.ink[R.phases.length - 1] = inkSoFar();
          R.phases.push(Object.assign({}, hello.phases[phase], { start: R.frames.length }));
          R.phaseIndex.push(phase);
        }
        R.times.push(f[0]); R.contact.push(f[2]); R.frames.push(f[3]); R.virtual.push(f[4]);
      }
      body.dataset.frames = String(R.frames.length);
      if (R.times.length) body.dataset.firstT = String(R.times[0]);
      if (!started && R.frames.length && R.phases.length) { started = true; replay3d(); }
    }
    if (m.end) { ended = true; say('ended', 'the run is over: ' + (hello ? hello.task : '')); }
  };
  ws.onclose = () => { if (!ended) say('disconnected', 'the run is no longer served (it ended, or eda stopped)'); };
})();
"#;

/// The live view's page: three.js, the 3-D replay and its 2-D fallback, and the bootstrap
/// that feeds them from the run.
pub fn live_page() -> String {
    format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>eda live</title>\n<style>{STYLE}</style></head>\n<body data-status=\"loading\" data-errors=\"0\">\n<h1>eda live: <span id=\"task\">…</span></h1>\n<p id=\"state\"></p>\n<div id=\"replay3d\"></div>\n<canvas id=\"replay\" width=\"760\" height=\"560\" style=\"display:none\"></canvas>\n<div><button id=\"play\">Pause</button> <input type=\"range\" id=\"slider\" min=\"0\" value=\"0\" style=\"width:520px\"> <span id=\"time\"></span></div>\n<p id=\"replay-note\">Drag to turn, the wheel zooms, a right or shift drag pans, a double click resets. The grid has 10 cm squares; the axes are x red, y green, z blue (0.3 m); the green ghost is the virtual position p0, the red line the tool's path in the phase. The view plays at the robot's pace towards the newest state.</p>\n<p id=\"phases\"></p>\n<script>\n{THREE_JS}\n</script>\n<script>\nconst REPLAY = {{\"live\":true,\"frames\":[],\"times\":[],\"contact\":[],\"virtual\":[],\"phases\":[],\"phaseIndex\":[],\"ink\":[],\"tip\":0,\"dt\":0.02,\"table\":null}};\n{REPLAY_JS}\n{REPLAY3D_JS}\n{LIVE_JS}</script>\n</body></html>\n"
    )
}
