//! The tuning run's page: the front (the first two objectives) and each objective over each
//! varied key, feasible candidates in blue, infeasible in grey, failed ones left out (counted),
//! the best ringed; and the table of the front.

use plotters::prelude::*;

use crate::{TuneSetup, Tuned};

fn scatter(title: &str, x_label: &str, y_label: &str, points: &[(f64, f64, u8)]) -> String {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (420, 320)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let finite: Vec<_> = points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let range = |f: &dyn Fn(&&(f64, f64, u8)) -> f64| {
            let (lo, hi) = finite
                .iter()
                .map(f)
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
        let (x0, x1) = range(&|p| p.0);
        let (y0, y1) = range(&|p| p.1);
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
        }
        let _ = root.present();
    }
    svg
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The figures: the trade-off of two objectives, and each objective and constraint over each
/// varied key (feasible, infeasible and the best told apart).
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
    // a long key path by its last part in titles (the axes keep it whole, a metric's with
    // its declared unit)
    let short = |s: &str| s.rsplit('.').next().unwrap_or(s).to_owned();
    let axis = |s: &str| {
        let unit = eda_task::metrics::label_and_unit(&short(s)).1;
        if unit.is_empty() {
            s.to_owned()
        } else {
            format!("{s} ({unit})")
        }
    };
    if names.len() >= 2 {
        let pts: Vec<_> = (0..evals.len())
            .map(|i| (evals[i].objectives[0], evals[i].objectives[1], kind(i)))
            .collect();
        figures.push(scatter(
            "the trade-off",
            &axis(&names[0]),
            &axis(&names[1]),
            &pts,
        ));
    }
    for (k, v) in setup.vary.iter().enumerate() {
        for (j, name) in names.iter().enumerate() {
            if name.as_str() == v.key.to_string().as_str() {
                continue;
            }
            let pts: Vec<_> = (0..evals.len())
                .map(|i| (evals[i].values[k], evals[i].objectives[j], kind(i)))
                .collect();
            let title = format!("{} over {}", short(name), short(&v.key.to_string()));
            figures.push(scatter(&title, &v.key.to_string(), &axis(name), &pts));
        }
        for c in &setup.constraints {
            let pts: Vec<_> = (0..evals.len())
                .map(|i| {
                    let y = evals[i]
                        .metrics
                        .get(&c.metric.0)
                        .copied()
                        .unwrap_or(f64::NAN);
                    (evals[i].values[k], y, kind(i))
                })
                .collect();
            let title = format!("{} over {}", short(&c.metric.0), short(&v.key.to_string()));
            figures.push(scatter(
                &title,
                &v.key.to_string(),
                &axis(&c.metric.0),
                &pts,
            ));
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
            "<tr><td>{}</td>{}</tr>\n",
            e.index,
            cells.join("")
        ));
    }
    let head: Vec<String> = setup
        .vary
        .iter()
        .map(|v| v.key.to_string())
        .chain(names.iter().cloned())
        .map(|h| format!("<th>{}</th>", esc(&h)))
        .collect();
    let constraints: Vec<String> = setup
        .constraints
        .iter()
        .map(|c| {
            let (a, b) = (
                c.min.map_or("−∞".into(), |x| x.to_string()),
                c.max.map_or("∞".into(), |x| x.to_string()),
            );
            format!("<li>{} in [{a}, {b}]</li>", esc(&c.metric.0))
        })
        .collect();
    let best = match tuned.best {
        Some(i) => format!("best: candidate {} (written as best.toml)", evals[i].index),
        None => "no candidate met every constraint".into(),
    };
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>eda tune: {task}</title>\
<style>body{{font-family:sans-serif;margin:2em;max-width:1400px}} .figs{{display:flex;flex-wrap:wrap;gap:8px}} table{{border-collapse:collapse}} td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}}</style></head><body>\
<h1>eda tune: {task}</h1><p>{n} candidates ({method}); {feasible} feasible, {failed} refused, unstable or faulted; {best}.</p>\
<p>Constraints:</p><ul>{constraints}</ul><p>Blue: feasible; grey: infeasible; ringed red: the best.</p>\
<div class=\"figs\">{figs}</div><h2>The front</h2><table><tr><th>#</th>{head}</tr>{rows}</table></body></html>\n",
        task = esc(&setup.task),
        n = evals.len(),
        method = esc(&setup.method),
        constraints = constraints.join(""),
        figs = figures.join("\n"),
        head = head.join(""),
    )
}
