//! Figures as SVG strings, labelled with units, in the spirit of the paper's Fig. 2–4.

use eda::run::Log;
use eda_sim::runner::TaskRun;
use eda_sim::task::{TaskSpec, TermSpec};
use plotters::prelude::*;

/// One curve of a chart.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Palette index.
    pub color: usize,
    /// Draw as dots instead of a line.
    pub dots: bool,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(110, 110, 110),
];

fn bounds(series: &[Series], equal: bool) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(a, b) in &s.points {
            if a.is_finite() && b.is_finite() {
                x = (x.0.min(a), x.1.max(a));
                y = (y.0.min(b), y.1.max(b));
            }
        }
    }
    if !x.0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |r: (f64, f64)| {
        let w = (r.1 - r.0).max(1e-9);
        (r.0 - 0.05 * w, r.1 + 0.05 * w)
    };
    let (mut x, mut y) = (pad(x), pad(y));
    if equal {
        let (wx, wy) = (x.1 - x.0, y.1 - y.0);
        let w = wx.max(wy);
        let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
        x = (cx - 0.5 * w, cx + 0.5 * w);
        y = (cy - 0.5 * w, cy + 0.5 * w);
    }
    (x, y)
}

/// A chart of curves with optional shaded x-intervals; `equal` keeps the axes' scales equal
/// (paths in a plane). Returns the SVG text.
pub fn chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    shaded: &[(f64, f64)],
    equal: bool,
) -> String {
    let mut svg = String::new();
    let size = if equal { (560, 560) } else { (760, 420) };
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let _ = root.fill(&WHITE);
        let ((x0, x1), (y0, y1)) = bounds(series, equal);
        let Ok(mut c) = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
        else {
            return svg_error(title);
        };
        let _ = c
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .light_line_style(RGBColor(235, 235, 235))
            .draw();
        for &(a, b) in shaded {
            let _ = c.draw_series(std::iter::once(Rectangle::new(
                [(a, y0), (b, y1)],
                RGBColor(255, 200, 120).mix(0.25).filled(),
            )));
        }
        for s in series {
            let color = PALETTE[s.color % PALETTE.len()];
            if s.dots {
                let step = (s.points.len() / 4000).max(1);
                if let Ok(a) = c.draw_series(
                    s.points
                        .iter()
                        .step_by(step)
                        .map(|&p| Circle::new(p, 1, color.filled())),
                ) {
                    a.label(s.name.clone())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
                }
            } else if let Ok(a) = c.draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(2),
            )) {
                a.label(s.name.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
        let _ = c
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw();
        let _ = root.present();
    }
    svg
}

fn svg_error(title: &str) -> String {
    format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"400\" height=\"60\"><text x=\"10\" y=\"30\">{title}: no data</text></svg>")
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The two coordinates in which the virtual trajectory moves most (the plane of the task).
fn plane_axes(log: &Log) -> (usize, usize) {
    let mut ext: Vec<(f64, usize)> = (0..3)
        .map(|a| {
            let c = log.column(&format!("p0_{}_m", AXES[a]));
            let (lo, hi) = c
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(*v), h.max(*v))
                });
            (if c.is_empty() { 0.0 } else { hi - lo }, a)
        })
        .collect();
    ext.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut i, mut j) = (ext[0].1, ext[1].1);
    if i > j {
        std::mem::swap(&mut i, &mut j);
    }
    (i, j)
}

fn series(log: &Log, x: &str, y: &str, name: &str, color: usize) -> Series {
    let (xs, ys) = (log.column(x), log.column(y));
    Series {
        name: name.into(),
        points: xs.into_iter().zip(ys).collect(),
        color,
        dots: false,
    }
}

/// Figures from a log alone (what `eda plot` redraws): the path in the task's plane, the
/// coordinates and speeds over time, the contact force. (file name, SVG) pairs.
pub fn log_figures(log: &Log, shaded: &[(f64, f64)]) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let joints: Vec<Series> = (1..=log
        .columns
        .iter()
        .filter(|c| c.starts_with('q') && c.ends_with("_rad") && !c.starts_with("qd"))
        .count())
        .map(|i| series(log, "t_s", &format!("q{i}_rad"), &format!("q{i}"), i - 1))
        .collect();
    if !joints.is_empty() {
        out.push((
            "joints.svg".into(),
            chart(
                "Joint positions",
                "t (s)",
                "q (rad)",
                &joints,
                shaded,
                false,
            ),
        ));
    }
    if log.index("p_x_m").is_none() {
        return out;
    }
    let (i, j) = plane_axes(log);
    let (ai, aj) = (AXES[i], AXES[j]);
    out.push((
        "path.svg".into(),
        chart(
            &format!(
                "Tool path in the {}{} plane",
                ai.to_uppercase(),
                aj.to_uppercase()
            ),
            &format!("{ai} (m)"),
            &format!("{aj} (m)"),
            &[
                series(
                    log,
                    &format!("p0_{ai}_m"),
                    &format!("p0_{aj}_m"),
                    "virtual p0",
                    1,
                ),
                series(
                    log,
                    &format!("p_{ai}_m"),
                    &format!("p_{aj}_m"),
                    "actual p",
                    0,
                ),
            ],
            &[],
            true,
        ),
    ));
    let mut pos = Vec::new();
    for (k, a) in [ai, aj].iter().enumerate() {
        pos.push(series(
            log,
            "t_s",
            &format!("p0_{a}_m"),
            &format!("p0 {a}"),
            2 * k + 1,
        ));
        pos.push(series(
            log,
            "t_s",
            &format!("p_{a}_m"),
            &format!("p {a}"),
            2 * k,
        ));
    }
    out.push((
        "position.svg".into(),
        chart(
            "Position over time",
            "t (s)",
            "position (m)",
            &pos,
            shaded,
            false,
        ),
    ));
    let t = log.column("t_s");
    let speed = |prefix: &str| -> Vec<(f64, f64)> {
        let c: Vec<Vec<f64>> = AXES
            .iter()
            .map(|a| log.column(&format!("{prefix}_{a}_m_s")))
            .collect();
        t.iter()
            .enumerate()
            .map(|(k, &tt)| {
                (
                    tt,
                    (c[0][k].powi(2) + c[1][k].powi(2) + c[2][k].powi(2)).sqrt(),
                )
            })
            .collect()
    };
    let mut vel = vec![
        Series {
            name: "|ṗ0|".into(),
            points: speed("v0"),
            color: 1,
            dots: false,
        },
        Series {
            name: "|ṗ|".into(),
            points: speed("v"),
            color: 0,
            dots: false,
        },
    ];
    for (k, a) in [ai, aj].iter().enumerate() {
        vel.push(series(
            log,
            "t_s",
            &format!("v_{a}_m_s"),
            &format!("ṗ {a}"),
            2 + k,
        ));
    }
    out.push((
        "velocity.svg".into(),
        chart(
            "Tool velocity (shaded: submovements)",
            "t (s)",
            "velocity (m/s)",
            &vel,
            shaded,
            false,
        ),
    ));
    if log.index("fz_n").is_some() {
        out.push((
            "force.svg".into(),
            chart(
                "Contact force of the table on the tool",
                "t (s)",
                "normal force (N)",
                &[series(log, "t_s", "fz_n", "F_z", 0)],
                shaded,
                false,
            ),
        ));
    }
    out
}

/// The submovements' time spans (robot time, s) of a task's position trajectories.
pub fn submovement_spans(spec: &TaskSpec, run: &TaskRun) -> Vec<(f64, f64)> {
    let mut v = Vec::new();
    for (phase, result) in spec.phases.iter().zip(&run.phases) {
        for p in &phase.position {
            for term in &p.trajectory {
                if let TermSpec::Submovement {
                    start_s,
                    duration_s,
                    ..
                } = term
                {
                    v.push((
                        result.span_s.0 + start_s,
                        result.span_s.0 + start_s + duration_s,
                    ));
                }
            }
        }
    }
    v
}

/// All figures of a task run: the log's, plus the drawing (demonstration, DMP reproduction, ink
/// after each phase) for tasks with a canvas.
pub fn task_figures(spec: &TaskSpec, run: &TaskRun) -> Vec<(String, String)> {
    let mut out = log_figures(&run.log, &submovement_spans(spec, run));
    if !run.demonstrations.is_empty() || !run.ink_after_phase.is_empty() {
        let mut s = Vec::new();
        let pts = |v: &Vec<[f64; 2]>| v.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>();
        if let Some(d) = run.demonstrations.first() {
            s.push(Series {
                name: "demonstration".into(),
                points: pts(d),
                color: 5,
                dots: false,
            });
        }
        if let Some(r) = run.reproductions.first() {
            s.push(Series {
                name: "DMP reproduction".into(),
                points: pts(r),
                color: 1,
                dots: false,
            });
        }
        for (k, ink) in run.ink_after_phase.iter().enumerate() {
            let name = format!(
                "ink after '{}'",
                run.phases.get(k).map(|p| p.name.as_str()).unwrap_or("?")
            );
            s.push(Series {
                name,
                points: pts(ink),
                color: if k == 0 { 0 } else { 2 },
                dots: true,
            });
        }
        out.push((
            "drawing.svg".into(),
            chart(
                "Drawing on the table (top view)",
                "x (m)",
                "y (m)",
                &s,
                &[],
                true,
            ),
        ));
    }
    out
}
