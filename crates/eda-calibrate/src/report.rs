//! The calibration's page: per log, the tool's path measured, simulated with the model's
//! values and fitted, and the virtual one; the prediction error over time beside the arm's own
//! tracking error; the numbers; the fitted values with their uncertainties.

use eda_report::figures::{chart, Series};

use crate::{Fit, Replay};

/// One log on the page.
pub struct LogPage<'a> {
    /// Its name (the file).
    pub name: String,
    /// Not fitted: a `--validate` run.
    pub held_out: bool,
    /// Replayed with the task's own values.
    pub before: &'a Replay,
    /// Replayed with the fitted values.
    pub after: &'a Replay,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn mm(x: f64) -> String {
    if x.is_finite() {
        format!("{:.3}", x * 1e3)
    } else {
        "—".into()
    }
}

/// The two world axes along which the measured path spans most, in order.
fn plane(r: &Replay) -> (usize, usize) {
    let mut ext: Vec<(f64, usize)> = (0..3)
        .map(|a| {
            let (lo, hi) = r
                .measured
                .iter()
                .map(|p| p[a])
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(v), h.max(v))
                });
            ((hi - lo).max(0.0), a)
        })
        .collect();
    ext.sort_by(|a, b| b.0.total_cmp(&a.0));
    (ext[0].1.min(ext[1].1), ext[0].1.max(ext[1].1))
}

/// Of two replays of one log, the one whose virtual path reaches farther (a run that faulted
/// stops early; the virtual path does not depend on the plant): the measured tracking error is
/// read from it.
pub fn tracked<'a>(before: &'a Replay, after: &'a Replay) -> &'a Replay {
    let count = |r: &Replay| r.virtual_.iter().filter(|v| v[0].is_finite()).count();
    if count(after) > count(before) {
        after
    } else {
        before
    }
}

fn figures(log: &LogPage) -> Vec<String> {
    let (i, j) = plane(log.before);
    let short = std::path::Path::new(&log.name)
        .file_name()
        .map_or(log.name.clone(), |f| f.to_string_lossy().into_owned());
    let axis = ["x", "y", "z"];
    let path = |ps: &[[f64; 3]]| -> Vec<(f64, f64)> {
        ps.iter()
            .filter(|p| p[i].is_finite() && p[j].is_finite())
            .map(|p| (p[i], p[j]))
            .collect()
    };
    // the measured path wide and light at the bottom, the model's on it, the fitted one thin
    // on top: where they coincide, each stays visible
    let mut measured = Series::line("measured", path(&log.before.measured), 6);
    measured.width = 7;
    let mut fitted = Series::line("simulated, fitted", path(&log.after.simulated), 1);
    fitted.width = 1;
    let mut virtual_ = Series::line("virtual", path(&tracked(log.before, log.after).virtual_), 2);
    virtual_.width = 1;
    // a series without points (no virtual path in a joint-space task) leaves the legend too
    let drawn = |v: Vec<Series>| -> Vec<Series> {
        v.into_iter().filter(|s| !s.points.is_empty()).collect()
    };
    let paths = chart(
        &format!("{short}: the tool's path"),
        &format!("{} (m)", axis[i]),
        &format!("{} (m)", axis[j]),
        &drawn(vec![
            measured,
            Series::line("simulated, model's", path(&log.before.simulated), 5),
            fitted,
            virtual_,
        ]),
        &[],
        true,
    );
    let over_time = |d: Vec<f64>| -> Vec<(f64, f64)> {
        log.before
            .times
            .iter()
            .zip(d)
            .filter(|(_, d)| d.is_finite())
            .map(|(t, d)| (*t, d * 1e3))
            .collect()
    };
    let errors = chart(
        &format!("{short}: prediction error (measured − simulated) and tracking error"),
        "t (s)",
        "distance (mm)",
        &drawn(vec![
            Series::line("error, model's", over_time(log.before.errors()), 5),
            Series::line("error, fitted", over_time(log.after.errors()), 1),
            Series::line(
                "tracking error",
                over_time(tracked(log.before, log.after).tracking()),
                2,
            ),
        ]),
        &[],
        false,
    );
    vec![paths, errors]
}

/// The page (HTML, figures inline).
pub fn page(title: &str, fit: &Fit, logs: &[LogPage]) -> String {
    let mut rows = String::new();
    let mut figs = String::new();
    for log in logs {
        let (b, a) = (log.before, log.after);
        let tracking = tracked(log.before, log.after).tracking_rms();
        let ratio = |r: &Replay| {
            let x = r.error_rms() / tracking;
            if x.is_finite() {
                format!("{:.1} %", 100.0 * x)
            } else {
                "—".into()
            }
        };
        let faults = [b, a]
            .iter()
            .filter_map(|r| r.fault.clone())
            .collect::<Vec<_>>()
            .join("; ");
        rows.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(&log.name),
            if log.held_out { "held out" } else { "fitted" },
            mm(b.error_rms()),
            mm(b.error_max()),
            mm(a.error_rms()),
            mm(a.error_max()),
            mm(tracking),
            ratio(b),
            ratio(a),
            esc(&faults),
        ));
        figs.push_str(&format!(
            "<h3>{}{}</h3><div class=\"figs\">{}</div>\n",
            esc(&log.name),
            if log.held_out { " (held out)" } else { "" },
            figures(log).join("\n")
        ));
    }
    let mut params = String::new();
    for (k, p) in fit.params.iter().enumerate() {
        let prior = if fit.prior[k].is_finite() {
            format!("{:.2e}", fit.prior[k])
        } else {
            "none".into()
        };
        let mut supported = crate::fit::support(fit, k);
        if fit.at_bound[k] {
            supported.push_str(", on a bound of its range");
        }
        params.push_str(&format!(
            "<tr><td>{}</td><td>{:.6}</td><td>{:.2e}</td><td>{prior}</td><td>{}</td></tr>\n",
            esc(&p.name()),
            fit.values[k],
            fit.std[k],
            esc(&supported),
        ));
    }
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>eda calibrate: {title}</title>\
<style>body{{font-family:sans-serif;margin:2em;max-width:1500px}} .figs{{display:flex;flex-wrap:wrap;gap:8px}} table{{border-collapse:collapse;margin-bottom:1em}} td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}}</style></head><body>\
<h1>eda calibrate: {title}</h1>\
<p>Each log replayed in closed loop under its task's controller, with the simulated arm's values from the task (the model's) and fitted ({iterations} Levenberg–Marquardt iterations). The tool is each phase's first position element's frame. Wide light grey: measured; dark grey: simulated with the model's values; thin red: fitted (where the fit is good, on the measured path); green: the virtual trajectory and the tracking error (measured − virtual). The prediction error (measured minus simulated tool position) is set against the arm's own tracking error (measured minus virtual position): a ratio well below 100 % means the simulator predicts the arm's deviations, not only its path (—: no phase of the task has a virtual tool position).</p>\
<h2>Per log (mm)</h2><table><tr><th>log</th><th></th><th>RMS, model's values</th><th>max</th><th>RMS, fitted</th><th>max</th><th>measured tracking RMS</th><th>ratio, model's values</th><th>ratio, fitted</th><th>faults</th></tr>{rows}</table>\
<h2>Fitted values</h2><p>Compared: {compared}. The logs supported {supported} of {count} parameters; the fit ended: {ended}.</p><table><tr><th>parameter</th><th>value</th><th>standard uncertainty</th><th>prior's width</th><th>supported by the logs</th></tr>{params}</table>\
<h2>Figures</h2>{figs}</body></html>\n",
        title = esc(title),
        iterations = fit.iterations,
        compared = esc(&fit.weights.describe()),
        supported = fit.supported(),
        count = fit.params.len(),
        ended = fit.ended.name().replace('_', " "),
    )
}
