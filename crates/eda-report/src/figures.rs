//! Figures as SVG strings, labelled with units, in the spirit of the paper's Fig. 2–4.

use eda::log::{Axis, Quantity, Spatial};
use eda::run::Log;
use eda_task::RunRecord;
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
    /// Line width (px); a wide light line under a thin one keeps both visible.
    pub width: u32,
}

impl Series {
    /// A line of width 2.
    pub fn line(name: &str, points: Vec<(f64, f64)>, color: usize) -> Self {
        Self {
            name: name.into(),
            points,
            color,
            dots: false,
            width: 2,
        }
    }
}

const PALETTE: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(110, 110, 110),
    RGBColor(190, 190, 190),
];

/// The most points a line keeps (a figure of a 20 s run at 1 kHz stays small; the log keeps
/// every sample).
pub const MAX_LINE_POINTS: usize = 1600;

/// The most dots a dotted series keeps.
pub const MAX_DOTS: usize = 3000;

/// `points` reduced to about `max` by keeping, in each of `max / 2` buckets of consecutive
/// points, the lowest and the highest in y (in their order): peaks survive, the shape stays.
pub fn decimate(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max || max < 4 {
        return points.to_vec();
    }
    let buckets = max / 2;
    let size = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(max + 2);
    for chunk in points.chunks(size) {
        let lo = (0..chunk.len()).min_by(|&i, &j| chunk[i].1.total_cmp(&chunk[j].1));
        let hi = (0..chunk.len()).max_by(|&i, &j| chunk[i].1.total_cmp(&chunk[j].1));
        let (Some(lo), Some(hi)) = (lo, hi) else {
            continue;
        };
        out.push(chunk[lo.min(hi)]);
        if lo != hi {
            out.push(chunk[lo.max(hi)]);
        }
    }
    if out.last() != points.last() {
        out.push(points[points.len() - 1]);
    }
    out
}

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

/// Height (px) of the legend strip's rows under the plot.
const LEGEND_ROW_PX: u32 = 22;
/// At most this many legend entries to a row.
const LEGEND_PER_ROW: usize = 4;

/// How many legend entries fit in a row of a chart `width` px wide: as many cells as hold the
/// longest label (its mark, and about 7 px a character at 13 px), at most [`LEGEND_PER_ROW`].
fn legend_per_row(series: &[Series], width: u32) -> usize {
    let longest = legend_entries(series)
        .iter()
        .map(|s| s.name.chars().count())
        .max()
        .unwrap_or(0);
    let cell = 26 + 7 * longest as i32 + 16;
    ((width as i32 - 80) / cell.max(1)).clamp(1, LEGEND_PER_ROW as i32) as usize
}

/// A chart of curves with optional shaded x-intervals; `equal` keeps the axes' scales equal
/// (paths in a plane). The legend sits in a strip under the plot, never over the data. Lines
/// are decimated to [`MAX_LINE_POINTS`], dots to [`MAX_DOTS`]. Returns the SVG text.
pub fn chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    shaded: &[(f64, f64)],
    equal: bool,
) -> String {
    chart_with(title, x_label, y_label, series, shaded, &[], equal)
}

/// Where a phase begins on a time axis, and its name.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseMark {
    /// Its first tick's time (s).
    pub t: f64,
    /// Its name.
    pub name: String,
}

/// [`chart`] with the phases' boundaries marked on its x axis (time): a grey line at each
/// phase's start after the first, its name at the top.
pub fn chart_with(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    shaded: &[(f64, f64)],
    phases: &[PhaseMark],
    equal: bool,
) -> String {
    let mut svg = String::new();
    let (w, h) = if equal { (560, 560) } else { (760, 420) };
    let rows = legend_entries(series)
        .len()
        .div_ceil(legend_per_row(series, w)) as u32;
    let size = (w, h + rows * LEGEND_ROW_PX + 6);
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let _ = root.fill(&WHITE);
        let (plot, legend) = root.split_vertically(h);
        let ((x0, x1), (y0, y1)) = bounds(series, equal);
        let Ok(mut c) = ChartBuilder::on(&plot)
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
            .x_label_formatter(&|v| tick(*v, x1 - x0))
            .y_label_formatter(&|v| tick(*v, y1 - y0))
            .light_line_style(RGBColor(235, 235, 235))
            .draw();
        for &(a, b) in shaded {
            let _ = c.draw_series(std::iter::once(Rectangle::new(
                [(a, y0), (b, y1)],
                RGBColor(255, 200, 120).mix(0.25).filled(),
            )));
        }
        let grey = RGBColor(120, 120, 120);
        for m in phases.iter().skip(1).filter(|m| m.t > x0 && m.t < x1) {
            let line = [(m.t, y0), (m.t, y1)];
            let _ = c.draw_series(std::iter::once(PathElement::new(
                line,
                grey.stroke_width(1),
            )));
            let label = Text::new(
                format!(" {}", m.name),
                (m.t, y1),
                ("sans-serif", 12).into_font().color(&grey),
            );
            let _ = c.draw_series(std::iter::once(label));
        }
        for s in series {
            let color = PALETTE[s.color % PALETTE.len()];
            if s.dots {
                let step = s.points.len().div_ceil(MAX_DOTS).max(1);
                let dots = s.points.iter().step_by(step);
                let _ = c.draw_series(dots.map(|&p| Circle::new(p, 1, color.filled())));
            } else {
                let points = decimate(&s.points, MAX_LINE_POINTS);
                let _ = c.draw_series(LineSeries::new(points, color.stroke_width(s.width)));
            }
        }
        draw_legend(&legend, series);
        let _ = root.present();
    }
    svg
}

/// An axis tick's label on an axis of `span`: at most nine decimals, trailing zeros dropped,
/// never "-0" (a tick within 1e-9 of the span of zero, such as a zero computed as −1e-17, is
/// 0); a tiny value in scientific notation.
pub fn tick(v: f64, span: f64) -> String {
    if v.abs() <= 1e-9 * span.abs() {
        return "0".to_owned();
    }
    if v.abs() < 1e-6 {
        return format!("{v:.2e}");
    }
    let s = format!("{v:.9}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    match s {
        "-0" | "" => "0".to_owned(),
        s => s.to_owned(),
    }
}

/// The series that name a legend entry: the first of each name.
fn legend_entries(series: &[Series]) -> Vec<&Series> {
    let mut seen = Vec::new();
    series
        .iter()
        .filter(|s| {
            let new = !seen.contains(&&s.name);
            seen.push(&s.name);
            new
        })
        .collect()
}

/// The series' names with their marks, left to right in rows under the plot.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    series: &[Series],
) {
    let (width, _) = area.dim_in_pixel();
    let per_row = legend_per_row(series, width);
    let cell = (width as i32 - 80) / per_row as i32;
    for (k, s) in legend_entries(series).into_iter().enumerate() {
        let color = PALETTE[s.color % PALETTE.len()];
        let x = 70 + (k % per_row) as i32 * cell;
        let y = 10 + (k / per_row) as i32 * LEGEND_ROW_PX as i32;
        if s.dots {
            let _ = area.draw(&Circle::new((x + 10, y), 3, color.filled()));
        } else {
            let mark = PathElement::new(
                vec![(x, y), (x + 20, y)],
                color.stroke_width(s.width.min(6)),
            );
            let _ = area.draw(&mark);
        }
        let text = Text::new(s.name.clone(), (x + 26, y - 7), ("sans-serif", 13));
        let _ = area.draw(&text);
    }
}

fn svg_error(title: &str) -> String {
    format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"400\" height=\"60\"><text x=\"10\" y=\"30\">{title}: no data</text></svg>")
}

/// The first position element's `signal` along `axis`.
fn spatial(signal: Spatial, axis: Axis) -> Quantity {
    Quantity::Spatial {
        signal,
        element: 0,
        axis,
    }
}

/// The two axes along which the virtual trajectory moves most (the plane of the task).
fn plane_axes(log: &Log) -> (Axis, Axis) {
    let mut ext: Vec<(f64, Axis)> = Axis::ALL
        .iter()
        .map(|&a| {
            let c = log.values(spatial(Spatial::VirtualPosition, a));
            let (lo, hi) = c
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(*v), h.max(*v))
                });
            (if c.is_empty() { 0.0 } else { hi - lo }, a)
        })
        .collect();
    ext.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (i, j) = (ext[0].1, ext[1].1);
    (i.min(j), i.max(j))
}

fn series(log: &Log, x: Quantity, y: Quantity, name: &str, color: usize) -> Series {
    let (xs, ys) = (log.values(x), log.values(y));
    Series::line(name, xs.into_iter().zip(ys).collect(), color)
}

/// Where each phase of `log` begins (its phase column), named from `names` by index ("phase
/// k" beyond them).
pub fn phase_marks(log: &Log, names: &[String]) -> Vec<PhaseMark> {
    let (t, phase) = (log.values(Quantity::Time), log.values(Quantity::Phase));
    let mut marks: Vec<PhaseMark> = Vec::new();
    for (k, (&tk, &p)) in t.iter().zip(&phase).enumerate() {
        if k == 0 || p != phase[k - 1] {
            let i = p.max(0.0) as usize;
            let name = names
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("phase {}", i + 1));
            marks.push(PhaseMark { t: tk, name });
        }
    }
    marks
}

/// Figures from a log alone (what `eda plot` redraws): the joints, the path in the task's
/// plane (each phase in its own colours when there are several: drawing and erasing apart),
/// the coordinates and speeds over time, the contact force when the tool touched something.
/// x-intervals in `shaded` (the submovements) are shaded, and every time plot marks where each
/// phase begins (its name from `phase_names`, by index). (file name, SVG) pairs.
pub fn log_figures(
    log: &Log,
    shaded: &[(f64, f64)],
    phase_names: &[String],
) -> Vec<(String, String)> {
    let marks = phase_marks(log, phase_names);
    let mut out = Vec::new();
    let mut joints: Vec<Series> = (0..log.layout.joints())
        .map(|i| {
            let name = format!("q{}", i + 1);
            series(log, Quantity::Time, Quantity::JointPosition(i), &name, i)
        })
        .collect();
    // a joint impedance's reference q0, thin in each joint's colour
    let reference = |joint| Quantity::JointReference { element: 0, joint };
    let referenced = log.find(reference(0)).is_some();
    if referenced {
        for i in 0..log.layout.joints() {
            joints.push(Series {
                width: 1,
                ..series(
                    log,
                    Quantity::Time,
                    reference(i),
                    "q0, the reference (thin)",
                    i,
                )
            });
        }
    }
    if !joints.is_empty() {
        let title = if referenced {
            "Joint positions and their reference"
        } else {
            "Joint positions"
        };
        let svg = chart_with(title, "t (s)", "q (rad)", &joints, shaded, &marks, false);
        out.push(("joints.svg".into(), svg));
    }
    if log.find(spatial(Spatial::Position, Axis::X)).is_none() {
        return out;
    }
    let plane = plane_axes(log);
    out.push(("path.svg".into(), path_figure(log, plane, &marks)));
    out.push((
        "position.svg".into(),
        position_figure(log, plane, shaded, &marks),
    ));
    out.push((
        "velocity.svg".into(),
        velocity_figure(log, plane, shaded, &marks),
    ));
    // a flat zero line shows nothing: the force only when there was contact
    let touched = log
        .values(Quantity::ContactForce(Axis::Z))
        .iter()
        .any(|f| *f != 0.0);
    if touched {
        let fz = series(
            log,
            Quantity::Time,
            Quantity::ContactForce(Axis::Z),
            "F_z",
            0,
        );
        out.push((
            "force.svg".into(),
            chart_with(
                "Contact force of the table on the tool",
                "t (s)",
                "normal force (N)",
                &[fz],
                shaded,
                &marks,
                false,
            ),
        ));
    }
    out
}

/// The virtual and the actual path in the task's plane, to scale; with several phases, each
/// phase's pair in colours of its own, named after it.
fn path_figure(log: &Log, (a, b): (Axis, Axis), marks: &[PhaseMark]) -> String {
    let t = log.values(Quantity::Time);
    let path = |signal: Spatial, name: &str, color: usize, (from, to): (f64, f64)| {
        let (xs, ys) = (
            log.values(spatial(signal, a)),
            log.values(spatial(signal, b)),
        );
        let points = (0..t.len())
            .filter(|&k| t[k] >= from && t[k] < to)
            .map(|k| (xs[k], ys[k]))
            .collect();
        Series::line(name, points, color)
    };
    let mut series = Vec::new();
    if marks.len() <= 1 {
        let all = (f64::NEG_INFINITY, f64::INFINITY);
        series.push(path(Spatial::VirtualPosition, "virtual p0", 1, all));
        series.push(path(Spatial::Position, "actual p", 0, all));
    } else {
        for (k, m) in marks.iter().enumerate() {
            let span = (m.t, marks.get(k + 1).map_or(f64::INFINITY, |n| n.t));
            // phase k: its actual path in colour 2k, its virtual one in the next colour
            let (actual, virt) = ((2 * k) % 6, (2 * k + 1) % 6);
            let p0 = format!("p0, {}", m.name);
            series.push(path(Spatial::VirtualPosition, &p0, virt, span));
            series.push(path(
                Spatial::Position,
                &format!("p, {}", m.name),
                actual,
                span,
            ));
        }
    }
    chart(
        &format!(
            "Tool path in the {}{} plane",
            a.name().to_uppercase(),
            b.name().to_uppercase()
        ),
        &format!("{} (m)", a.name()),
        &format!("{} (m)", b.name()),
        &series,
        &[],
        true,
    )
}

/// The plane's two coordinates of p0 and p over time.
fn position_figure(
    log: &Log,
    (a, b): (Axis, Axis),
    shaded: &[(f64, f64)],
    marks: &[PhaseMark],
) -> String {
    let mut pos = Vec::new();
    for (k, axis) in [a, b].into_iter().enumerate() {
        let name = axis.name();
        let t = Quantity::Time;
        let p0 = spatial(Spatial::VirtualPosition, axis);
        pos.push(series(log, t, p0, &format!("p0 {name}"), 2 * k + 1));
        let p = spatial(Spatial::Position, axis);
        pos.push(series(log, t, p, &format!("p {name}"), 2 * k));
    }
    chart_with(
        "Position over time",
        "t (s)",
        "position (m)",
        &pos,
        shaded,
        marks,
        false,
    )
}

/// The speeds |ṗ0| and |ṗ| and the plane's two velocity coordinates over time.
fn velocity_figure(
    log: &Log,
    (a, b): (Axis, Axis),
    shaded: &[(f64, f64)],
    marks: &[PhaseMark],
) -> String {
    let t = log.values(Quantity::Time);
    let speed = |signal: Spatial| -> Vec<(f64, f64)> {
        let c = Axis::ALL.map(|axis| log.values(spatial(signal, axis)));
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
        Series::line("|ṗ0|", speed(Spatial::VirtualVelocity), 1),
        Series::line("|ṗ|", speed(Spatial::Velocity), 0),
    ];
    for (k, axis) in [a, b].into_iter().enumerate() {
        let v = spatial(Spatial::Velocity, axis);
        let name = format!("ṗ {}", axis.name());
        vel.push(series(log, Quantity::Time, v, &name, 2 + k));
    }
    let title = if shaded.is_empty() {
        "Tool velocity"
    } else {
        "Tool velocity (shaded: submovements)"
    };
    let (x, y) = ("t (s)", "velocity (m/s)");
    chart_with(title, x, y, &vel, shaded, marks, false)
}

/// All figures of a run from its log and record: the log's, with the submovements shaded,
/// plus the drawing (demonstration, DMP reproduction, ink after each phase) for runs that
/// drew.
pub fn task_figures(record: &RunRecord, log: &Log) -> Vec<(String, String)> {
    let shaded: Vec<(f64, f64)> = record
        .phases
        .iter()
        .flat_map(|p| p.submovements_s.iter().copied())
        .collect();
    let names: Vec<String> = record.phases.iter().map(|p| p.name.clone()).collect();
    let mut out = log_figures(log, &shaded, &names);
    if !record.demonstrations.is_empty() || !record.ink_after_phase.is_empty() {
        out.push(("drawing.svg".into(), drawing_figure(record)));
    }
    out
}

/// The drawing on the table seen from above: the first demonstration, its DMP reproduction
/// and the ink after each phase.
fn drawing_figure(record: &RunRecord) -> String {
    let mut s = Vec::new();
    let pts = |v: &Vec<[f64; 2]>| v.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>();
    // the demonstration wide and light under the thin DMP line: both stay visible
    for d in &record.demonstrations {
        s.push(Series {
            width: 7,
            ..Series::line("demonstration", pts(d), 6)
        });
    }
    for r in &record.reproductions {
        s.push(Series::line("DMP reproduction", pts(r), 1));
    }
    for (k, ink) in record.ink_after_phase.iter().enumerate() {
        let name = format!(
            "ink after '{}'",
            record.phases.get(k).map(|p| p.name.as_str()).unwrap_or("?")
        );
        s.push(Series {
            dots: true,
            ..Series::line(&name, pts(ink), if k == 0 { 0 } else { 2 })
        });
    }
    chart(
        "Drawing on the table (top view)",
        "x (m)",
        "y (m)",
        &s,
        &[],
        true,
    )
}

#[cfg(test)]
mod tests {
    use super::{chart, legend_per_row, tick, Series};

    /// Long legend labels take wider cells: no label runs into the next (CAL.html's four
    /// entries of up to 18 characters on a 560 px chart did).
    #[test]
    fn legend_labels_do_not_run_into_each_other() {
        let names = [
            "measured",
            "simulated, model's",
            "simulated, fitted",
            "virtual",
        ];
        let series: Vec<Series> = names
            .iter()
            .enumerate()
            .map(|(k, n)| Series::line(n, vec![(0.0, 0.0), (1.0, 1.0)], k))
            .collect();
        let per_row = legend_per_row(&series, 560);
        let cell = (560 - 80) / per_row as i32;
        assert!(
            26 + 7 * 18 + 16 <= cell,
            "a cell of {cell} px for 18 characters"
        );
        assert_eq!(
            legend_per_row(&series[..1], 760),
            4,
            "short labels: four to a row"
        );
        let svg = chart("t", "x", "y", &series, &[], true);
        assert!(svg.contains("simulated, fitted"));
    }

    /// Axes across zero, as task 3's path and velocity figures have them: no tick reads "-0"
    /// or "-0.0" (plotters' own labels did).
    #[test]
    fn charts_across_zero_have_no_negative_zero_tick() {
        for (lo, hi) in [(-0.05, 0.05), (-0.3, 0.1), (-1.0, 1.0), (-0.12, 0.37)] {
            let points: Vec<(f64, f64)> = (0..=100)
                .map(|k| {
                    let u = f64::from(k) / 100.0;
                    (lo + u * (hi - lo), hi - u * (hi - lo))
                })
                .collect();
            let svg = chart("t", "x", "y", &[Series::line("s", points, 0)], &[], true);
            let texts: Vec<&str> = svg
                .split("</text>")
                .filter_map(|t| t.rsplit('>').next())
                .map(str::trim)
                .collect();
            assert!(
                texts.iter().any(|t| *t == "0" || *t == "0.0"),
                "a zero tick: {texts:?}"
            );
            assert!(
                !texts.iter().any(|t| *t == "-0" || *t == "-0.0"),
                "{lo}..{hi}: {texts:?}"
            );
        }
    }

    #[test]
    fn tick_labels_are_short_and_never_negative_zero() {
        assert_eq!(tick(-0.0, 0.1), "0");
        assert_eq!(tick(-1e-17, 0.1), "0");
        assert_eq!(tick(-4e-10, 1e-9), "-4.00e-10");
        assert_eq!(tick(0.1 + 0.2, 1.0), "0.3");
        assert_eq!(tick(-0.05, 0.1), "-0.05");
        assert_eq!(tick(20.0, 40.0), "20");
        assert_eq!(tick(1500.0, 3000.0), "1500");
        assert_eq!(tick(-0.0000000001, 1e-9), "-1.00e-10");
    }
}
