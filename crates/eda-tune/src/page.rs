//! The tuning run's page: the front (the first two objectives) and each objective and
//! constraint over each varied key, feasible candidates in blue, infeasible in grey, failed ones
//! left out (counted), the best ringed, a constraint's bounds drawn, the axes by short labels
//! with units; the table of the front, and every candidate's row, which its points link to.

use plotters::prelude::*;

use crate::{TuneSetup, Tuned};

/// One candidate in a scatter: x, y, its kind (0 infeasible, 1 feasible, 2 the best) and its
/// index in the sweep.
type Point = (f64, f64, u8, usize);

/// A scatter of candidates with the constraint's `bounds` (min, max) drawn across it; each
/// point links to its candidate's row (`#c<index>`) and names it on hover.
fn scatter(
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[Point],
    bounds: (Option<f64>, Option<f64>),
) -> String {
    let mut svg = String::new();
    let mut links = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (420, 320)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let finite: Vec<_> = points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let range = |f: &dyn Fn(&&Point) -> f64, extra: &[f64]| {
            let (lo, hi) = finite
                .iter()
                .map(f)
                .chain(extra.iter().copied())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                });
            if !(lo.is_finite() && hi.is_finite()) {
                (0.0, 1.0)
            } else if hi > lo {
                let pad = 0.05 * (hi - lo);
                (lo - pad, hi + pad)
            } else {
                (lo - 0.5 - lo.abs() * 0.05, hi + 0.5 + hi.abs() * 0.05)
            }
        };
        let lines: Vec<f64> = [bounds.0, bounds.1].into_iter().flatten().collect();
        let (x0, x1) = range(&|p| p.0, &[]);
        let (y0, y1) = range(&|p| p.1, &lines);
        if let Ok(mut c) = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
        {
            let _ = c
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .light_line_style(RGBColor(235, 235, 235))
                .draw();
            // the constraint's bounds: the feasible band between them
            let bound = RGBColor(214, 39, 40).mix(0.7).stroke_width(1);
            for y in &lines {
                let _ = c.draw_series(std::iter::once(PathElement::new(
                    vec![(x0, *y), (x1, *y)],
                    bound,
                )));
            }
            for kind in [0u8, 1, 2] {
                let style = match kind {
                    0 => RGBColor(170, 170, 170).filled(),
                    1 => RGBColor(31, 119, 180).filled(),
                    _ => RGBColor(214, 39, 40).stroke_width(2),
                };
                let size = if kind == 2 { 6 } else { 3 };
                let _ = c.draw_series(
                    finite
                        .iter()
                        .filter(|p| p.2 == kind || (kind == 1 && p.2 == 2))
                        .map(|p| Circle::new((p.0, p.1), size, style)),
                );
            }
            for p in &finite {
                let (px, py) = c.backend_coord(&(p.0, p.1));
                links.push_str(&format!(
                    "<a href=\"#c{i}\"><circle cx=\"{px}\" cy=\"{py}\" r=\"6\" fill=\"transparent\"><title>candidate {i}: {x:.6}, {y:.6}</title></circle></a>\n",
                    i = p.3,
                    x = p.0,
                    y = p.1
                ));
            }
        }
        let _ = root.present();
    }
    match svg.rfind("</svg>") {
        Some(end) => format!("{}{links}{}", &svg[..end], &svg[end..]),
        None => svg,
    }
}

/// A task-file key path as a short label with its unit: `phases[draw].position[0].stiffness`
/// reads "draw: stiffness (N/m)", an entry `…centre_m[2]` "draw: centre_m[2] (m)".
fn key_label(key: &str) -> String {
    let phase = key
        .strip_prefix("phases[")
        .and_then(|r| r.split(']').next())
        .filter(|p| p.parse::<usize>().is_err());
    let last = key.rsplit('.').next().unwrap_or(key);
    let range = eda_task::ranges::for_key::<eda_sim::Scene>(key);
    let unit = range.map_or("", |r| r.unit);
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" ({unit})")
    };
    match phase {
        Some(p) => format!("{p}: {last}{unit}"),
        None => format!("{last}{unit}"),
    }
}

/// A metric (`PHASE.METRIC`, or a varied key as an objective) as a short label with its unit:
/// "draw: ink to the demonstration, mean (mm)".
fn metric_label(name: &str) -> String {
    if name.contains('[') {
        return key_label(name);
    }
    let (phase, metric) = name.split_once('.').unwrap_or(("", name));
    let (label, unit) = eda_task::metrics::label_and_unit(metric);
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" ({unit})")
    };
    if phase.is_empty() {
        format!("{label}{unit}")
    } else {
        format!("{phase}: {label}{unit}")
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The figures: the trade-off of two objectives, and each objective and constraint over each
/// varied key (feasible, infeasible and the best told apart, a constraint's bounds drawn),
/// axes by short labels with units.
fn figures(setup: &TuneSetup, tuned: &Tuned, names: &[String]) -> Vec<String> {
    let evals = &tuned.evaluations;
    let kind = |i: usize| {
        if Some(i) == tuned.best {
            2
        } else if evals[i].feasible {
            1
        } else {
            0
        }
    };
    let mut figures = Vec::new();
    let short = |s: &str| s.rsplit('.').next().unwrap_or(s).to_owned();
    let none = (None, None);
    if names.len() >= 2 {
        let pts: Vec<Point> = (0..evals.len())
            .map(|i| {
                (
                    evals[i].objectives[0],
                    evals[i].objectives[1],
                    kind(i),
                    evals[i].index,
                )
            })
            .collect();
        let (x, y) = (metric_label(&names[0]), metric_label(&names[1]));
        figures.push(scatter("the trade-off", &x, &y, &pts, none));
    }
    for (k, v) in setup.vary.iter().enumerate() {
        let key = v.key.to_string();
        let x = key_label(&key);
        for (j, name) in names.iter().enumerate() {
            if name.as_str() == key.as_str() {
                continue;
            }
            let pts: Vec<Point> = (0..evals.len())
                .map(|i| {
                    (
                        evals[i].values[k],
                        evals[i].objectives[j],
                        kind(i),
                        evals[i].index,
                    )
                })
                .collect();
            let title = format!("{} over {}", short(name), short(&key));
            figures.push(scatter(&title, &x, &metric_label(name), &pts, none));
        }
        for c in &setup.constraints {
            let pts: Vec<Point> = (0..evals.len())
                .map(|i| {
                    let y = evals[i]
                        .metrics
                        .get(&c.metric.0)
                        .copied()
                        .unwrap_or(f64::NAN);
                    (evals[i].values[k], y, kind(i), evals[i].index)
                })
                .collect();
            let title = format!(
                "{} over {} (bounds in red)",
                short(&c.metric.0),
                short(&key)
            );
            let y = metric_label(&c.metric.0);
            figures.push(scatter(&title, &x, &y, &pts, (c.min, c.max)));
        }
    }
    figures
}

/// The page, as HTML with the figures inline.
pub fn page(setup: &TuneSetup, tuned: &Tuned) -> String {
    let evals = &tuned.evaluations;
    let names: Vec<String> = setup
        .objectives
        .iter()
        .map(|o| o.metric.0.clone())
        .collect();
    let figures = figures(setup, tuned, &names);
    let failed = evals
        .iter()
        .filter(|e| e.status != crate::Status::Ok)
        .count();
    let feasible = evals.iter().filter(|e| e.feasible).count();
    let mut rows = String::new();
    for &i in &tuned.front {
        let e = &evals[i];
        let cells: Vec<String> = e
            .values
            .iter()
            .chain(&e.objectives)
            .map(|x| format!("<td>{x:.6}</td>"))
            .collect();
        rows.push_str(&format!(
            "<tr><td><a href=\"#c{i}\">{i}</a></td>{}</tr>\n",
            cells.join(""),
            i = e.index,
        ));
    }
    // every candidate, each row the target of its points' links
    let mut all = String::new();
    for (k, e) in evals.iter().enumerate() {
        let status = match &e.status {
            crate::Status::Ok => "ok".to_owned(),
            crate::Status::Invalid(w) => format!("invalid: {w}"),
            crate::Status::Unstable(w) => format!("unstable: {w}"),
            crate::Status::Fault(w) => format!("fault: {w}"),
            crate::Status::Interrupted => "interrupted".to_owned(),
        };
        let limits = setup
            .constraints
            .iter()
            .map(|c| e.metrics.get(&c.metric.0).copied().unwrap_or(f64::NAN));
        let cells: String = e
            .values
            .iter()
            .chain(&e.objectives)
            .copied()
            .chain(limits)
            .map(|x| format!("<td>{x:.6}</td>"))
            .collect();
        let mark = if Some(k) == tuned.best {
            " class=\"best\""
        } else {
            ""
        };
        all.push_str(&format!(
            "<tr id=\"c{i}\"{mark}><td>{i}</td>{cells}<td>{}</td><td class=\"k\">{}</td></tr>\n",
            if e.feasible { "yes" } else { "no" },
            esc(&status),
            i = e.index,
        ));
    }
    let head: Vec<String> = setup
        .vary
        .iter()
        .map(|v| key_label(&v.key.to_string()))
        .chain(names.iter().map(|n| metric_label(n)))
        .map(|h| format!("<th>{}</th>", esc(&h)))
        .collect();
    let all_head: String = head
        .iter()
        .cloned()
        .chain(
            setup
                .constraints
                .iter()
                .map(|c| format!("<th>{}</th>", esc(&metric_label(&c.metric.0)))),
        )
        .collect();
    let constraints: Vec<String> = setup
        .constraints
        .iter()
        .map(|c| {
            let (a, b) = (
                c.min.map_or("−∞".into(), |x| x.to_string()),
                c.max.map_or("∞".into(), |x| x.to_string()),
            );
            format!("<li>{} in [{a}, {b}]</li>", esc(&metric_label(&c.metric.0)))
        })
        .collect();
    let best = match tuned.best {
        Some(i) => format!("best: candidate {} (written as best.toml)", evals[i].index),
        None => "no candidate met every constraint".into(),
    };
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>eda tune: {task}</title>\
<style>body{{font-family:sans-serif;margin:2em;max-width:1400px}} .figs{{display:flex;flex-wrap:wrap;gap:8px}} table{{border-collapse:collapse}} td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}} td.k{{text-align:left}} tr.best{{background:#fde2e2}} tr:target{{background:#fff3bf}}</style></head><body>\
<h1>eda tune: {task}</h1><p>{n} candidates ({method}); {feasible} feasible, {failed} refused, unstable or faulted; {best}.</p>\
<p>Constraints:</p><ul>{constraints}</ul><p>Blue: feasible; grey: infeasible; ringed red: the best; red lines: a constraint's bounds. Click a point for its row.</p>\
<div class=\"figs\">{figs}</div><h2>The front</h2><table><tr><th>#</th>{head}</tr>{rows}</table>\
<h2>Every candidate</h2><p>Each point of the figures links to its row here.</p><table><tr><th>#</th>{all_head}<th>feasible</th><th>status</th></tr>{all}</table></body></html>\n",
        task = esc(&setup.task),
        n = evals.len(),
        method = esc(&setup.method),
        constraints = constraints.join(""),
        figs = figures.join("\n"),
        head = head.join(""),
    )
}
