//! Figures as SVG strings, labelled with units, in the spirit of the paper's Fig. 2–4: a run's
//! joints, path, position, velocity, contact force and drawing, from its log and record (the
//! charts themselves: [`crate::chart`]).

use eda::log::{Axis, Quantity, Spatial};
use eda::run::Log;
use eda_task::RunRecord;

pub use crate::chart::{
    chart, chart_with, decimate, tick, PhaseMark, Series, MAX_DOTS, MAX_LINE_POINTS,
};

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
    let columns = |signal: Spatial| {
        (
            log.values(spatial(signal, a)),
            log.values(spatial(signal, b)),
        )
    };
    let (actual_xy, virtual_xy) = (
        columns(Spatial::Position),
        columns(Spatial::VirtualPosition),
    );
    let path =
        |(xs, ys): &(Vec<f64>, Vec<f64>), name: &str, color: usize, (from, to): (f64, f64)| {
            let points = (0..t.len())
                .filter(|&k| t[k] >= from && t[k] < to)
                .map(|k| (xs[k], ys[k]))
                .collect();
            Series::line(name, points, color)
        };
    let mut series = Vec::new();
    if marks.len() <= 1 {
        let all = (f64::NEG_INFINITY, f64::INFINITY);
        series.push(path(&virtual_xy, "virtual p0", 1, all));
        series.push(path(&actual_xy, "actual p", 0, all));
    } else {
        for (k, m) in marks.iter().enumerate() {
            let span = (m.t, marks.get(k + 1).map_or(f64::INFINITY, |n| n.t));
            // phase k: its actual path in colour 2k, its virtual one in the next colour
            let (actual, virt) = ((2 * k) % 6, (2 * k + 1) % 6);
            let p0 = format!("p0, {}", m.name);
            series.push(path(&virtual_xy, &p0, virt, span));
            series.push(path(&actual_xy, &format!("p, {}", m.name), actual, span));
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
