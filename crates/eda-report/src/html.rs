//! One self-contained HTML page per run, and an index of runs. A run's page opens with a
//! summary (what the task is, whether it completed, its checks against the paper's claims),
//! then the metrics by phase with their units, the figures, and a 3-D replay of the arm with
//! its tool, the table, the ink as it is drawn and erased and the virtual position
//! (`replay3d.js` on three.js, `assets/three/`; the 2-D replay without WebGL). No network
//! access: everything is inlined.

use std::fmt::Write as _;

use eda::run::Log;
use eda_task::metrics::{label_and_unit, lookup};
use eda_task::record::Replay;
use eda_task::{CheckRecord, RunRecord};

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

pub(crate) const STYLE: &str = "body{font-family:sans-serif;margin:24px;max-width:1150px;color:#222;line-height:1.4}\
table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:3px 8px;font-size:13px;text-align:right;vertical-align:top}\
th{background:#f3f3f3}td.k{text-align:left}.pass{color:#1a7f37;font-weight:bold}.fail{color:#b00;font-weight:bold}.unknown{color:#777;font-style:italic}\
.bad{color:#b00}.summary{background:#f7f9fb;border:1px solid #d8e0e8;padding:10px 16px;margin:12px 0}\
.fig{display:inline-block;margin:6px;vertical-align:top}.phases{display:flex;flex-wrap:wrap;gap:16px}\
#replay,#replay3d canvas{border:1px solid #bbb;background:#fff}img.thumb{width:360px;border:1px solid #ddd;background:#fff}";

/// A value with four significant figures, without exponent noise for ordinary sizes.
fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e9 {
        format!("{v:.0}")
    } else if (1e-4..1e6).contains(&v.abs()) {
        let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 7) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

/// The checks of a run as table rows: claim, phase, measured, criterion, verdict.
///
/// `completed`: the run ran every phase, so that a check without a value is one whose metric
/// the run could not measure, not one of a phase cut short.
fn check_rows(checks: &[CheckRecord], completed: bool, h: &mut String) {
    h.push_str("<table><tr><th>claim</th><th>phase</th><th>measured</th><th>criterion</th><th>verdict</th></tr>\n");
    for c in checks {
        let (label, unit) = label_and_unit(&c.metric);
        let unknown = if c.value.is_none() && completed {
            "not evaluated: this run did not measure it (a robot over FRI or FCI reports no table contact)"
        } else {
            "not evaluated: its phase did not run to its end"
        };
        let measured = c
            .value
            .map_or("not measured".into(), |v| format!("{} {unit}", number(v)));
        let _ = writeln!(
            h,
            "<tr><td class=\"k\">{}</td><td class=\"k\">{}</td><td>{label}: {measured}</td><td>{} {unit}</td><td class=\"{}\">{}</td></tr>",
            escape(&c.claim),
            escape(&c.phase),
            escape(&c.criterion()),
            match (c.evaluated, c.passed) {
                (false, _) => "unknown",
                (true, true) => "pass",
                (true, false) => "fail",
            },
            match (c.evaluated, c.passed) {
                (false, _) => unknown,
                (true, true) => "✓ pass",
                (true, false) => "✗ fail",
            },
        );
    }
    h.push_str("</table>\n");
}

/// "completed: N ticks at P ms", or where and why the run stopped.
fn status(record: &RunRecord, log: &Log) -> String {
    match &record.outcome.fault {
        Some(f) => format!(
            "<span class=\"bad\">stopped at t = {:.3} s: {}</span>",
            f.time_s,
            escape(&f.what)
        ),
        None => format!(
            "completed: {} control ticks at {} ms",
            log.rows(),
            record.control_period_s * 1e3
        ),
    }
}

/// "N of M checks pass." for a completed run; for one that did not complete, that its
/// checks are judged on the part that ran (a check of a phase that did not run fails).
fn checks_line(record: &RunRecord) -> String {
    let checks = &record.outcome.checks;
    let passed = checks.iter().filter(|c| c.passed).count();
    match record.outcome.status {
        eda_task::Status::Completed => {
            let unknown = checks.iter().filter(|c| !c.evaluated).count();
            match unknown {
                0 => format!("{passed} of {} checks pass.", checks.len()),
                _ => format!(
                    "{passed} of {} checks pass, and {unknown} could not be evaluated (this run did not measure their figure).",
                    checks.len()
                ),
            }
        }
        status => {
            let how = serde_json::to_value(status)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default();
            let unknown = checks.iter().filter(|c| !c.evaluated).count();
            format!(
                "The run did not complete ({how}): {passed} of {} checks pass, and {unknown} could not be evaluated (their phase did not run to its end); this is not the task's verdict.",
                checks.len()
            )
        }
    }
}

/// The summary box of a run: what the task is, how the run ended, its checks.
fn summary(record: &RunRecord, log: &Log, h: &mut String) {
    let _ = write!(
        h,
        "<div class=\"summary\"><p>{}</p>\n<p>Robot {}, {} actuation; {}.</p>\n",
        escape(&record.description),
        escape(&record.robot),
        serde_json::to_value(record.outcome.actuation)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default(),
        status(record, log)
    );
    if let Some(file) = &record.calibration {
        let _ = write!(h, "<p>The simulated arm is calibrated by {}", escape(file));
        if let Some(caveat) = &record.calibration_caveat {
            let _ = write!(h, ": <span class=\"bad\">{}</span>", escape(caveat));
        }
        h.push_str(".</p>\n");
    }
    if !record.outcome.checks.is_empty() {
        let _ = writeln!(h, "<p><b>{}</b></p>", checks_line(record));
        check_rows(
            &record.outcome.checks,
            record.outcome.status == eda_task::Status::Completed,
            h,
        );
    }
    h.push_str("</div>\n");
}

/// Each phase's metrics with their labels and units, the phases side by side.
fn metrics(record: &RunRecord, h: &mut String) {
    h.push_str("<div class=\"phases\">\n");
    for (p, outcome) in record.phases.iter().zip(&record.outcome.phases) {
        let tool = p
            .tool
            .as_ref()
            .map_or(String::new(), |(t, _)| format!(", tool {}", escape(t)));
        let _ = writeln!(
            h,
            "<div><h3>{} <small>({:.2}–{:.2} s{tool})</small></h3><table><tr><th>metric</th><th>value</th><th>unit</th></tr>",
            escape(&p.name),
            p.span_s.0,
            p.span_s.1
        );
        for (k, v) in &outcome.metrics {
            let (label, unit) = label_and_unit(k);
            let title = match lookup(k) {
                Some(n) => format!("{k}: {}", n.metric.meaning),
                None => k.clone(),
            };
            let _ = writeln!(
                h,
                "<tr><td class=\"k\" title=\"{}\">{label}</td><td>{}</td><td class=\"k\">{unit}</td></tr>",
                escape(&title),
                number(*v)
            );
        }
        h.push_str("</table></div>\n");
    }
    h.push_str("</div>\n");
}

/// The report page of a run: its record, its log, the replay frames and its figures.
pub fn report(
    record: &RunRecord,
    log: &Log,
    replay: &Replay,
    figures: &[(String, String)],
) -> String {
    let mut h = String::new();
    let title = escape(&record.outcome.task);
    let _ = write!(
        h,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>eda: {title}</title>\n<style>{STYLE}</style></head>\n<body data-status=\"loading\" data-errors=\"0\">\n<h1>{title}</h1>\n"
    );
    summary(record, log, &mut h);
    h.push_str("<h2>Metrics by phase</h2>\n");
    metrics(record, &mut h);
    h.push_str("<h2>Figures</h2>\n");
    for (name, svg) in figures {
        let _ = writeln!(
            h,
            "<div class=\"fig\" title=\"{}\">{svg}</div>",
            escape(name)
        );
    }
    h.push_str("<h2>Replay</h2>\n<div id=\"replay3d\"></div>\n<canvas id=\"replay\" width=\"760\" height=\"560\" style=\"display:none\"></canvas>\n<div><button id=\"play\">Pause</button> <input type=\"range\" id=\"slider\" min=\"0\" value=\"0\" style=\"width:520px\"> <span id=\"time\"></span></div>\n<p id=\"replay-note\">Drag to turn, the wheel zooms, a right or shift drag pans, a double click resets. The grid has 10 cm squares; the axes are x red, y green, z blue (0.3 m); the green ghost is the virtual position p0, the red line the tool's path in the phase.</p>\n<p id=\"phases\"></p>\n");
    let _ = writeln!(
        h,
        "<p>Start configuration q (rad): [{}]</p>",
        record
            .outcome
            .start_q_rad
            .iter()
            .map(|q| format!("{q:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = write!(
        h,
        "<script>\n{THREE_JS}\n</script>\n<script>\nconst REPLAY = {};\n{REPLAY_JS}\n{REPLAY3D_JS}</script>\n</body></html>\n",
        crate::replay::replay_json(record, log, replay)
    );
    h
}

/// The report's style with every rule inside `.eda-run` (`body` becomes the element itself),
/// so that a page embedding the fragment keeps its own style.
fn scoped_style() -> String {
    STYLE
        .split_inclusive('}')
        .map(|rule| {
            let (selectors, declarations) = rule.split_once('{').unwrap_or((rule, ""));
            let scoped: Vec<String> = selectors
                .split(',')
                .map(|sel| match sel.trim() {
                    "body" => ".eda-run".to_owned(),
                    sel => format!(".eda-run {sel}"),
                })
                .collect();
            format!("{}{{{declarations}", scoped.join(","))
        })
        .collect()
}

/// A run as a fragment for a notebook (Jupyter's `_repr_html_` of `eda.Run`): its title, the
/// summary with its checks, the metrics by phase, and the key figures (the key figure of
/// [`key_figure`] and the position's time course), styled within its own element.
pub fn notebook(record: &RunRecord, log: &Log, figures: &[(String, String)]) -> String {
    let mut h = format!(
        "<div class=\"eda-run\"><style>{}</style>\n<h3>{}</h3>\n",
        scoped_style(),
        escape(&record.outcome.task)
    );
    summary(record, log, &mut h);
    metrics(record, &mut h);
    let key = key_figure(figures);
    let shown = figures
        .iter()
        .filter(|(name, _)| Some(name) == key.as_ref() || name == "position.svg");
    for (name, svg) in shown {
        let _ = writeln!(
            h,
            "<div class=\"fig\" title=\"{}\">{svg}</div>",
            escape(name)
        );
    }
    h.push_str("</div>\n");
    h
}

/// One run in an index: its record, where its outputs are (relative to the index), and what
/// was written there.
#[derive(Clone, Debug)]
pub struct IndexEntry<'a> {
    /// The run.
    pub record: &'a RunRecord,
    /// Its folder, relative to the index page.
    pub dir: String,
    /// Whether `report.html` was written.
    pub report: bool,
    /// Its key figure (an SVG file name in `dir`), when figures were written.
    pub thumbnail: Option<String>,
}

/// The key figure of a run: the drawing when there is one, else the path, else the joints.
pub fn key_figure(figures: &[(String, String)]) -> Option<String> {
    ["drawing.svg", "path.svg", "joints.svg"]
        .into_iter()
        .find(|k| figures.iter().any(|(n, _)| n == k))
        .map(str::to_owned)
}

/// An index page of runs: per run its key figure, status, and its claims beside what was
/// measured with the verdicts.
pub fn index(title: &str, intro: &str, entries: &[IndexEntry]) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>eda: {}</title>\n<style>{STYLE}</style></head>\n<body>\n<h1>{}</h1>\n<p>{}</p>\n",
        escape(title),
        escape(title),
        escape(intro)
    );
    let (all, passed) = entries.iter().fold((0, 0), |(a, p), e| {
        (
            a + e.record.outcome.checks.len(),
            p + e.record.outcome.checks.iter().filter(|c| c.passed).count(),
        )
    });
    let incomplete = entries
        .iter()
        .filter(|e| e.record.outcome.status != eda_task::Status::Completed)
        .count();
    if all > 0 {
        let note = match incomplete {
            0 => String::new(),
            k => format!(
                " {k} run(s) did not complete: their checks are judged on the part that ran."
            ),
        };
        let _ = writeln!(
            h,
            "<p class=\"{}\">{passed} of {all} checks pass.{note}</p>",
            if passed == all && incomplete == 0 {
                "pass"
            } else {
                "fail"
            }
        );
    }
    h.push_str(
        "<table><tr><th>task</th><th>key figure</th><th>claims, measured, verdicts</th></tr>\n",
    );
    for e in entries {
        let r = e.record;
        let name = escape(&r.outcome.task);
        let link = if e.report {
            format!("<a href=\"{}/report.html\">{name}</a>", escape(&e.dir))
        } else {
            name
        };
        // the key figure links to the run's report (or, without one, to the figure itself)
        let thumb = e.thumbnail.as_ref().map_or(String::new(), |t| {
            let (dir, t) = (escape(&e.dir), escape(t));
            let target = if e.report {
                format!("{dir}/report.html")
            } else {
                format!("{dir}/{t}")
            };
            format!(
                "<a href=\"{target}\"><img class=\"thumb\" src=\"{dir}/{t}\" alt=\"{t}: open\"></a>"
            )
        });
        let status = match &r.outcome.fault {
            Some(f) => format!(
                "<span class=\"bad\">stopped at {:.3} s: {}</span>",
                f.time_s,
                escape(&f.what)
            ),
            None => "completed".into(),
        };
        let _ = write!(
            h,
            "<tr><td class=\"k\"><b>{link}</b><br>{}<br>{status}</td><td>{thumb}</td><td class=\"k\">",
            escape(&r.description)
        );
        if r.outcome.checks.is_empty() {
            h.push_str("no checks");
        } else {
            check_rows(
                &r.outcome.checks,
                r.outcome.status == eda_task::Status::Completed,
                &mut h,
            );
        }
        h.push_str("</td></tr>\n");
    }
    h.push_str("</table>\n</body></html>\n");
    h
}

/// three.js 0.188.0 (MIT), only the classes the 3-D replay uses, bundled and minified once
/// (`assets/three/build.sh`); the global `THREE`.
pub(crate) const THREE_JS: &str = include_str!("../assets/three/three.min.js");

/// The 3-D replay; without WebGL it calls `replay2d`.
pub(crate) const REPLAY3D_JS: &str = include_str!("replay3d.js");

/// The 2-D replay (an oblique view on a canvas), `replay2d()`: the 3-D replay's fallback.
pub(crate) const REPLAY_JS: &str = r#"
window.addEventListener('error', () => { document.body.dataset.errors = String(Number(document.body.dataset.errors) + 1); });
function replay2d() {
  const R = REPLAY, FRAMES = R.frames;
  const canvas = document.getElementById('replay');
  const ctx = canvas.getContext('2d');
  const slider = document.getElementById('slider');
  const button = document.getElementById('play');
  const label = document.getElementById('time');
  if (!FRAMES.length) { document.body.dataset.status = 'empty'; return; }
  slider.max = String(FRAMES.length - 1);
  document.getElementById('phases').textContent = 'Phases: ' + R.phases.map(p => p.name + ' from ' + (p.start * R.dt).toFixed(2) + ' s' + (p.kind === 'none' ? '' : ' (' + p.kind + ')')).join(', ');
  // oblique view: azimuth 35°, elevation 25°
  const az = 35 * Math.PI / 180, el = 25 * Math.PI / 180;
  const view = (p) => {
    const x = p[0] * Math.cos(az) + p[1] * Math.sin(az);
    const d = -p[0] * Math.sin(az) + p[1] * Math.cos(az);
    return [d, p[2] * Math.cos(el) - x * Math.sin(el)];
  };
  let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
  const grow = (p) => { const v = view(p); lo = [Math.min(lo[0], v[0]), Math.min(lo[1], v[1])]; hi = [Math.max(hi[0], v[0]), Math.max(hi[1], v[1])]; };
  FRAMES.forEach(f => f.forEach(grow));
  const tz = R.table;
  const corners = tz === null ? [] : [[0.2, -0.4, tz], [0.9, -0.4, tz], [0.9, 0.4, tz], [0.2, 0.4, tz]];
  corners.forEach(grow);
  const s = 0.9 * Math.min(canvas.width / (hi[0] - lo[0]), canvas.height / (hi[1] - lo[1]));
  const px = (p) => { const v = view(p); return [canvas.width / 2 + (v[0] - (lo[0] + hi[0]) / 2) * s, canvas.height / 2 - (v[1] - (lo[1] + hi[1]) / 2) * s]; };
  const phaseAt = (k) => { let i = 0; R.phases.forEach((p, j) => { if (p.start <= k) i = j; }); return i; };
  const toolPoint = (f, ph) => ph.point === null ? f[Math.min(R.tip, f.length - 1)] : f[ph.point];
  const onTable = (p) => [p[0], p[1], tz === null ? p[2] : tz];
  const TABLE = '#efe6d6', INK = '#1f3f8f';
  // report.html#t=6.5 opens the replay paused at 6.5 s
  const at = /t=([0-9.]+)/.exec(location.hash);
  let k = at ? Math.min(FRAMES.length - 1, Math.round(Number(at[1]) / R.dt)) : 0, playing = !at, last = null;
  function path(points, stroke, width) {
    ctx.strokeStyle = stroke; ctx.lineWidth = width; ctx.lineCap = 'round'; ctx.lineJoin = 'round'; ctx.beginPath();
    let open = false;
    points.forEach(p => { if (p === null) { open = false; return; } const q = px(p); if (open) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); open = true; });
    ctx.stroke();
  }
  function draw() {
    ctx.fillStyle = '#ffffff'; ctx.fillRect(0, 0, canvas.width, canvas.height);
    if (corners.length) {
      ctx.fillStyle = TABLE; ctx.strokeStyle = '#b9a88a'; ctx.lineWidth = 1; ctx.beginPath();
      corners.forEach((c, i) => { const q = px(c); if (i) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); });
      ctx.closePath(); ctx.fill(); ctx.stroke();
    }
    const i = phaseAt(k), ph = R.phases[i];
    // the ink when this phase began (exact), then what this phase does to it so far
    const before = i > 0 ? R.ink[i - 1] : null;
    if (before && tz !== null) {
      ctx.fillStyle = INK;
      before.forEach(p => { const q = px([p[0], p[1], tz]); ctx.fillRect(q[0] - 1, q[1] - 1, 2, 2); });
    }
    if (ph.kind !== 'none' && tz !== null) {
      const touched = [];
      for (let j = ph.start; j <= k; j++) touched.push(R.contact[j] === 1 ? onTable(toolPoint(FRAMES[j], ph)) : null);
      if (ph.kind === 'pen') path(touched, INK, 2);
      else path(touched, TABLE, Math.max(2, ph.width * s));
    }
    // the tool's path so far in this phase
    const trace = [];
    for (let j = ph.start; j <= k; j++) trace.push(toolPoint(FRAMES[j], ph));
    path(trace, 'rgba(214,39,40,0.6)', 1);
    const f = FRAMES[k];
    path(f.slice(0, R.tip + 1), '#1f77b4', 5);
    ctx.fillStyle = '#333';
    f.slice(0, R.tip + 1).forEach(p => { const q = px(p); ctx.beginPath(); ctx.arc(q[0], q[1], 3.5, 0, 2 * Math.PI); ctx.fill(); });
    if (ph.point !== null) {
      path([f[R.tip], f[ph.point]], ph.kind === 'eraser' ? '#777' : '#222', ph.kind === 'eraser' ? 8 : 3);
      const q = px(f[ph.point]); ctx.fillStyle = '#d62728'; ctx.beginPath(); ctx.arc(q[0], q[1], 3, 0, 2 * Math.PI); ctx.fill();
    }
    ctx.fillStyle = '#222'; ctx.font = '15px sans-serif';
    ctx.fillText('phase "' + ph.name + '"' + (ph.kind === 'none' ? '' : ', ' + ph.kind) + (R.contact[k] === 1 ? ', in contact' : ''), 12, 22);
    slider.value = String(k);
    label.textContent = 't = ' + (k * R.dt).toFixed(2) + ' s';
  }
  function tick(ts) {
    if (playing) {
      if (last === null || ts - last >= R.dt * 1000) { k = (k + 1) % FRAMES.length; last = ts; draw(); }
    }
    requestAnimationFrame(tick);
  }
  button.textContent = playing ? 'Pause' : 'Play';
  button.addEventListener('click', () => { playing = !playing; button.textContent = playing ? 'Pause' : 'Play'; });
  slider.addEventListener('input', () => { k = Number(slider.value); draw(); });
  draw();
  const img = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
  let ink = 0;
  for (let i = 0; i < img.length; i += 4) if (img[i] < 250 || img[i + 1] < 250 || img[i + 2] < 250) ink++;
  document.body.dataset.nonblank = String(ink);
  document.body.dataset.status = 'drawn';
  document.body.dataset.frame = String(k);
  // report.html#t=S shows the replay itself, not the page's top
  if (at) { canvas.scrollIntoView({ block: 'center' }); document.body.dataset.scrolled = String(Math.round(window.scrollY)); }
  requestAnimationFrame(tick);
}
"#;

#[cfg(test)]
mod tests {
    /// Every rule of the notebook's style applies inside `.eda-run` only: a notebook's own
    /// tables, bodies and figures keep their look.
    #[test]
    fn the_notebook_style_is_scoped_to_its_element() {
        let style = super::scoped_style();
        let rules: Vec<&str> = style.split_inclusive('}').collect();
        assert_eq!(rules.len(), super::STYLE.matches('}').count());
        for rule in rules {
            let selectors = rule.split_once('{').expect("a rule").0;
            for sel in selectors.split(',') {
                assert!(sel.starts_with(".eda-run"), "{sel} in {rule}");
            }
        }
        assert!(style.contains(".eda-run{font-family"));
        assert!(style.contains(".eda-run td.k{"));
    }
}
