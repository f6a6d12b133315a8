//! Charts as SVG strings (plotters): curves, shaded intervals, phase marks, a legend under the
//! plot, and tick labels without exponent noise or "-0".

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
