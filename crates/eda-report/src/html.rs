//! One self-contained HTML page per run: the task, its metrics, the figures, and a 3-D replay
//! of the arm (link origins as a stick figure, the tool path and the table) in plain
//! JavaScript on a canvas, with play/pause and a time slider. No network access.

use std::fmt::Write as _;

use eda::run::Log;
use eda_task::RunRecord;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The report page of a run: its record, its log, the replay frames (body origins and the
/// tip, world, m) taken every `replay_dt_s` of robot time, and its figures.
pub fn report(
    record: &RunRecord,
    log: &Log,
    replay: &[Vec<[f64; 3]>],
    replay_dt_s: f64,
    figures: &[(String, String)],
) -> String {
    let mut h = String::new();
    let title = escape(&record.task);
    let _ = write!(
        h,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>eda: {title}</title>\n<style>\
body{{font-family:sans-serif;margin:24px;max-width:1100px;color:#222}} table{{border-collapse:collapse;margin:8px 0}}\
td,th{{border:1px solid #ccc;padding:3px 8px;font-size:13px;text-align:right}} th{{background:#f3f3f3}} td.k{{text-align:left}}\
.fig{{display:inline-block;margin:6px;vertical-align:top}} #replay{{border:1px solid #bbb;background:#fff}} .bad{{color:#b00}}\
</style></head>\n<body data-status=\"loading\" data-errors=\"0\">\n<h1>{title}</h1>\n<p>{}</p>\n",
        escape(&record.description)
    );
    match &record.fault {
        Some((f, t)) => {
            let _ = writeln!(
                h,
                "<p class=\"bad\">The run stopped at t = {t:.3} s: {}.</p>",
                escape(&f.to_string())
            );
        }
        None => {
            let _ = writeln!(
                h,
                "<p>The run completed: {} control ticks at {} ms.</p>",
                log.rows(),
                record.control_period_s * 1e3
            );
        }
    }
    let _ = writeln!(
        h,
        "<p>Start configuration q (rad): [{}]</p>",
        record
            .start_q_rad
            .iter()
            .map(|q| format!("{q:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    h.push_str("<h2>Metrics</h2>\n<table><tr><th>phase</th><th>metric</th><th>value</th></tr>\n");
    for p in &record.phases {
        for (k, v) in &p.metrics {
            let _ = writeln!(
                h,
                "<tr><td class=\"k\">{}</td><td class=\"k\">{}</td><td>{v:.6}</td></tr>",
                escape(&p.name),
                escape(k)
            );
        }
    }
    h.push_str("</table>\n<h2>Replay</h2>\n<canvas id=\"replay\" width=\"760\" height=\"520\"></canvas>\n<div><button id=\"play\">Pause</button> <input type=\"range\" id=\"slider\" min=\"0\" value=\"0\" style=\"width:520px\"> <span id=\"time\"></span></div>\n<h2>Figures</h2>\n");
    for (name, svg) in figures {
        let _ = writeln!(
            h,
            "<div class=\"fig\" title=\"{}\">{}</div>",
            escape(name),
            svg
        );
    }
    let frames = serde_json::to_string(replay).unwrap_or_else(|_| "[]".into());
    let table = record.table_height_m;
    let _ = write!(
        h,
        "<script>\nconst FRAMES = {frames};\nconst DT = {dt};\nconst TABLE = {table};\n{js}</script>\n</body></html>\n",
        dt = replay_dt_s,
        table = table.map_or("null".into(), |z| format!("{z}")),
        js = REPLAY_JS
    );
    h
}

const REPLAY_JS: &str = r#"
window.addEventListener('error', () => { document.body.dataset.errors = String(Number(document.body.dataset.errors) + 1); });
(function () {
  const canvas = document.getElementById('replay');
  const ctx = canvas.getContext('2d');
  const slider = document.getElementById('slider');
  const button = document.getElementById('play');
  const label = document.getElementById('time');
  if (!FRAMES.length) { document.body.dataset.status = 'empty'; return; }
  slider.max = String(FRAMES.length - 1);
  // oblique view: azimuth 35°, elevation 20°
  const az = 35 * Math.PI / 180, el = 20 * Math.PI / 180;
  const view = (p) => {
    const x = p[0] * Math.cos(az) + p[1] * Math.sin(az);
    const d = -p[0] * Math.sin(az) + p[1] * Math.cos(az);
    return [d, p[2] * Math.cos(el) - x * Math.sin(el)];
  };
  let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
  const grow = (p) => { const v = view(p); lo = [Math.min(lo[0], v[0]), Math.min(lo[1], v[1])]; hi = [Math.max(hi[0], v[0]), Math.max(hi[1], v[1])]; };
  FRAMES.forEach(f => f.forEach(grow));
  const tz = TABLE === null ? null : TABLE;
  const corners = tz === null ? [] : [[0.2, -0.4, tz], [0.9, -0.4, tz], [0.9, 0.4, tz], [0.2, 0.4, tz]];
  corners.forEach(grow);
  const s = 0.9 * Math.min(canvas.width / (hi[0] - lo[0]), canvas.height / (hi[1] - lo[1]));
  const px = (p) => { const v = view(p); return [canvas.width / 2 + (v[0] - (lo[0] + hi[0]) / 2) * s, canvas.height / 2 - (v[1] - (lo[1] + hi[1]) / 2) * s]; };
  const tip = (f) => f[f.length - 1];
  let k = 0, playing = true, last = null;
  function draw() {
    ctx.fillStyle = '#ffffff'; ctx.fillRect(0, 0, canvas.width, canvas.height);
    if (corners.length) {
      ctx.fillStyle = '#efe6d6'; ctx.strokeStyle = '#b9a88a'; ctx.beginPath();
      corners.forEach((c, i) => { const q = px(c); if (i) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); });
      ctx.closePath(); ctx.fill(); ctx.stroke();
    }
    ctx.strokeStyle = '#d62728'; ctx.lineWidth = 1.5; ctx.beginPath();
    for (let i = 0; i <= k; i++) { const q = px(tip(FRAMES[i])); if (i) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); }
    ctx.stroke();
    const f = FRAMES[k];
    ctx.strokeStyle = '#1f77b4'; ctx.lineWidth = 5; ctx.lineCap = 'round'; ctx.beginPath();
    f.forEach((p, i) => { const q = px(p); if (i) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); });
    ctx.stroke();
    ctx.fillStyle = '#333';
    f.forEach(p => { const q = px(p); ctx.beginPath(); ctx.arc(q[0], q[1], 3.5, 0, 2 * Math.PI); ctx.fill(); });
    slider.value = String(k);
    label.textContent = 't = ' + (k * DT).toFixed(2) + ' s';
  }
  function tick(ts) {
    if (playing) {
      if (last === null || ts - last >= DT * 1000) { k = (k + 1) % FRAMES.length; last = ts; draw(); }
    }
    requestAnimationFrame(tick);
  }
  button.addEventListener('click', () => { playing = !playing; button.textContent = playing ? 'Pause' : 'Play'; });
  slider.addEventListener('input', () => { k = Number(slider.value); draw(); });
  draw();
  const img = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
  let ink = 0;
  for (let i = 0; i < img.length; i += 4) if (img[i] < 250 || img[i + 1] < 250 || img[i + 2] < 250) ink++;
  document.body.dataset.nonblank = String(ink);
  document.body.dataset.status = 'drawn';
  requestAnimationFrame(tick);
})();
"#;
