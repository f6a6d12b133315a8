//! Every metric a phase can report, declared once ([`METRICS`]): its name in `metrics.json`,
//! its unit, what it means, what a phase needs to report it and who computes it. The task
//! files' checks, `eda tune`'s objectives and constraints, the report's tables and the table
//! in `docs/task-files.md` all come from this list (a test holds the docs to
//! [`markdown_table`]).

use crate::environment::Environment;
use crate::environment::{Contact, ToolShape};
use crate::schema::{PhaseSpec, TaskSpec};

/// The unit of a metric's value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// Metres.
    Metre,
    /// Millimetres.
    Millimetre,
    /// Radians.
    Radian,
    /// Newton metres.
    NewtonMetre,
    /// Newton metres per second.
    NewtonMetrePerSecond,
    /// Newtons.
    Newton,
    /// Joules.
    Joule,
    /// A share, 0 to 1.
    Fraction,
    /// Control ticks.
    Ticks,
    /// Cells of the canvas's grid.
    Cells,
}

impl Unit {
    /// The unit's symbol (empty for a fraction).
    pub const fn symbol(self) -> &'static str {
        match self {
            Unit::Metre => "m",
            Unit::Millimetre => "mm",
            Unit::Radian => "rad",
            Unit::NewtonMetre => "N·m",
            Unit::NewtonMetrePerSecond => "N·m/s",
            Unit::Newton => "N",
            Unit::Joule => "J",
            Unit::Fraction => "",
            Unit::Ticks => "ticks",
            Unit::Cells => "cells",
        }
    }
}

/// Who computes a metric.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// This crate, from the phase's log rows (on any robot); also over the phase's
    /// `metrics_window_s` as `window_…`.
    Log,
    /// The runner, while the phase runs (on any robot).
    Runner,
    /// The simulated world (`eda-sim`): contact and ink, over whole phases.
    Simulator,
}

/// What a phase needs for a metric to be reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Needs {
    /// Nothing: every phase reports it.
    Nothing,
    /// A position element (the first one is measured).
    PositionElement,
    /// An orientation element (the first one is measured).
    OrientationElement,
    /// A joint impedance element (the first one is measured).
    JointImpedanceElement,
    /// The task's joint-limit policy `warn`.
    WarnPolicy,
    /// A simulated table.
    Table,
    /// A simulated canvas.
    Canvas,
    /// A simulated canvas, the phase's tool a pen, and a DMP term in it or an earlier phase.
    PenOnShape,
    /// A simulated canvas, the phase's tool an eraser, and ink on the canvas at its start.
    EraserOnInk,
}

impl Needs {
    /// The need in words, for messages and the docs.
    pub const fn text(self) -> &'static str {
        match self {
            Needs::Nothing => "every phase",
            Needs::PositionElement => "a position element",
            Needs::OrientationElement => "an orientation element",
            Needs::JointImpedanceElement => "a joint impedance element",
            Needs::WarnPolicy => "joint_limits.policy = \"warn\"",
            Needs::Table => "a table (simulation)",
            Needs::Canvas => "a canvas (simulation)",
            Needs::PenOnShape => "a pen and a DMP shape so far (simulation)",
            Needs::EraserOnInk => "an eraser and ink to erase (simulation)",
        }
    }

    /// Whether phase `i` of `spec` meets the need, run in simulation or not; for
    /// [`Needs::EraserOnInk`] whether it can (the ink is known only when the phase starts).
    pub fn met_by<E: Environment>(self, spec: &TaskSpec<E>, i: usize, simulated: bool) -> bool {
        let phase = &spec.phases[i];
        let env = &spec.environment;
        let tool = || spec.tool_of(phase).map(|t| t.contact.shape());
        let table = simulated && env.table_height_m().is_some();
        let canvas = table && env.has_canvas();
        match self {
            Needs::Nothing => true,
            Needs::PositionElement => !phase.position.is_empty(),
            Needs::OrientationElement => !phase.orientation.is_empty(),
            Needs::JointImpedanceElement => !phase.joint_impedance.is_empty(),
            Needs::WarnPolicy => spec.robot.joint_limits.policy == eda::control::LimitPolicy::Warn,
            Needs::Table => table,
            Needs::Canvas => canvas,
            Needs::PenOnShape => {
                let shape = spec.phases[..=i].iter().any(has_dmp);
                canvas && matches!(tool(), Some(ToolShape::Pen)) && shape
            }
            Needs::EraserOnInk => canvas && matches!(tool(), Some(ToolShape::Eraser { .. })),
        }
    }
}

/// Whether a phase's position trajectory has a DMP term.
fn has_dmp(phase: &PhaseSpec) -> bool {
    use crate::schema::TermSpec;
    let mut terms = phase.position.iter().flat_map(|p| &p.trajectory);
    terms.any(|t| matches!(t, TermSpec::Dmp { .. }))
}

/// A metric a phase can report.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Metric {
    /// Its name in `metrics.json`, the checks and `eda tune` (the unit's suffix last).
    pub name: &'static str,
    /// A short label for tables and axes.
    pub label: &'static str,
    /// Its unit.
    pub unit: Unit,
    /// What it is.
    pub meaning: &'static str,
    /// What a phase needs to report it.
    pub needs: Needs,
    /// Who computes it.
    pub source: Source,
}

impl Metric {
    /// Its name as a key of a phase's metrics.
    pub fn key(&self) -> String {
        self.name.to_owned()
    }

    /// Whether it is also reported over a phase's `metrics_window_s` (as `window_…`).
    pub const fn windowed(&self) -> bool {
        matches!(self.source, Source::Log)
    }
}

/// A metric computed from the log ([`Source::Log`]).
const fn log(
    name: &'static str,
    label: &'static str,
    unit: Unit,
    needs: Needs,
    meaning: &'static str,
) -> Metric {
    declare(Source::Log, name, label, unit, needs, meaning)
}

/// A metric of the simulated world ([`Source::Simulator`]).
const fn sim(
    name: &'static str,
    label: &'static str,
    unit: Unit,
    needs: Needs,
    meaning: &'static str,
) -> Metric {
    declare(Source::Simulator, name, label, unit, needs, meaning)
}

const fn declare(
    source: Source,
    name: &'static str,
    label: &'static str,
    unit: Unit,
    needs: Needs,
    meaning: &'static str,
) -> Metric {
    Metric {
        name,
        label,
        unit,
        meaning,
        needs,
        source,
    }
}

/// The RMS of |p − p0| of the first position element.
pub const TRACKING_RMS: Metric = log(
    "tracking_rms_m",
    "tracking RMS",
    Unit::Metre,
    Needs::PositionElement,
    "the RMS over the phase's ticks of |p − p0|, the first position element's distance from its virtual position",
);
/// The largest |p − p0|.
pub const TRACKING_MAX: Metric = log(
    "tracking_max_m",
    "tracking max",
    Unit::Metre,
    Needs::PositionElement,
    "the largest |p − p0|",
);
/// |p − p0| at the phase's last tick.
pub const TRACKING_FINAL: Metric = log(
    "tracking_final_m",
    "tracking final",
    Unit::Metre,
    Needs::PositionElement,
    "|p − p0| at the phase's last tick",
);
/// The RMS of |q0 − q| of the first joint impedance element.
pub const JOINT_TRACKING_RMS: Metric = log(
    "joint_tracking_rms_rad",
    "joint tracking RMS",
    Unit::Radian,
    Needs::JointImpedanceElement,
    "the RMS over the phase's ticks of |q0 − q|, the distance (over all joints) of the measured configuration from the first joint impedance's reference",
);
/// The largest |q0 − q|.
pub const JOINT_TRACKING_MAX: Metric = log(
    "joint_tracking_max_rad",
    "joint tracking max",
    Unit::Radian,
    Needs::JointImpedanceElement,
    "the largest |q0 − q|",
);
/// |q0 − q| at the phase's last tick.
pub const JOINT_TRACKING_FINAL: Metric = log(
    "joint_tracking_final_rad",
    "joint tracking final",
    Unit::Radian,
    Needs::JointImpedanceElement,
    "|q0 − q| at the phase's last tick",
);
/// The first position element's position at the last tick, x, y, z.
pub const P_FINAL: [Metric; 3] = [
    log(
        "p_final_x_m",
        "final x",
        Unit::Metre,
        Needs::PositionElement,
        "the first position element's x at the phase's last tick (world)",
    ),
    log(
        "p_final_y_m",
        "final y",
        Unit::Metre,
        Needs::PositionElement,
        "its y at the last tick",
    ),
    log(
        "p_final_z_m",
        "final z",
        Unit::Metre,
        Needs::PositionElement,
        "its z at the last tick",
    ),
];
/// Its virtual position at the last tick, x, y, z.
pub const P0_FINAL: [Metric; 3] = [
    log(
        "p0_final_x_m",
        "virtual final x",
        Unit::Metre,
        Needs::PositionElement,
        "its virtual position's x at the last tick",
    ),
    log(
        "p0_final_y_m",
        "virtual final y",
        Unit::Metre,
        Needs::PositionElement,
        "its virtual position's y at the last tick",
    ),
    log(
        "p0_final_z_m",
        "virtual final z",
        Unit::Metre,
        Needs::PositionElement,
        "its virtual position's z at the last tick",
    ),
];
/// The largest orientation error of the first orientation element.
pub const ORIENTATION_ERROR_MAX: Metric = log(
    "orientation_error_max_rad",
    "orientation error max",
    Unit::Radian,
    Needs::OrientationElement,
    "the largest angle between the first orientation element's frame and its virtual orientation",
);
/// The largest commanded joint torque.
pub const TORQUE_MAX: Metric = log(
    "torque_max_nm",
    "torque max",
    Unit::NewtonMetre,
    Needs::Nothing,
    "the largest |τ| commanded to any joint",
);
/// The largest rate of a commanded joint torque.
pub const TORQUE_RATE_MAX: Metric = log(
    "torque_rate_max_nm_s",
    "torque rate max",
    Unit::NewtonMetrePerSecond,
    Needs::Nothing,
    "the largest change of any joint's commanded torque per second between two ticks",
);
/// The commanded torques' work on the arm.
pub const WORK: Metric = log(
    "work_j",
    "work",
    Unit::Joule,
    Needs::Nothing,
    "the work of the commanded torques on the arm, Σ τ·q̇ Δt (negative: the impedance absorbed energy)",
);
/// Ticks past a joint limit.
pub const JOINT_LIMIT_EXCURSIONS: Metric = declare(
    Source::Runner,
    "joint_limit_excursions",
    "joint-limit excursions",
    Unit::Ticks,
    Needs::WarnPolicy,
    "ticks with a joint past its limit",
);
/// The share of ticks in contact.
pub const CONTACT_FRACTION: Metric = sim(
    "contact_fraction",
    "contact fraction",
    Unit::Fraction,
    Needs::Table,
    "the share of the phase's ticks with the tool on the table",
);
/// The mean normal force in contact.
pub const CONTACT_FORCE_MEAN: Metric = sim(
    "contact_force_mean_n",
    "contact force mean",
    Unit::Newton,
    Needs::Table,
    "the mean normal force over the ticks in contact (none without contact)",
);
/// The largest normal force in contact.
pub const CONTACT_FORCE_MAX: Metric = sim(
    "contact_force_max_n",
    "contact force max",
    Unit::Newton,
    Needs::Table,
    "the largest normal force over the ticks in contact",
);
/// The smallest normal force in contact.
pub const CONTACT_FORCE_MIN: Metric = sim(
    "contact_force_min_n",
    "contact force min",
    Unit::Newton,
    Needs::Table,
    "the smallest normal force over the ticks in contact",
);
/// Ink on the canvas.
pub const INK_CELLS: Metric = sim(
    "ink_cells",
    "ink",
    Unit::Cells,
    Needs::Canvas,
    "ink on the canvas at the phase's end",
);
/// A pen's ink against the shapes drawn: mean distance.
pub const INK_TO_DEMO_MEAN: Metric = sim(
    "ink_to_demo_mean_mm",
    "ink to shape mean",
    Unit::Millimetre,
    Needs::PenOnShape,
    "the mean distance of the ink to the demonstrated shapes drawn so far",
);
/// The shapes' share covered by ink.
pub const DEMO_COVERED: Metric = sim(
    "demo_covered_within_2mm",
    "shape covered within 2 mm",
    Unit::Fraction,
    Needs::PenOnShape,
    "the share of the shapes' points with ink within 2 mm",
);
/// The share of the ink erased.
pub const INK_ERASED: Metric = sim(
    "ink_erased_fraction",
    "ink erased",
    Unit::Fraction,
    Needs::EraserOnInk,
    "the share of the ink at the phase's start that is gone at its end",
);

/// Every metric a phase can report, in the order of the docs' table.
pub const METRICS: &[Metric] = &[
    TRACKING_RMS,
    TRACKING_MAX,
    TRACKING_FINAL,
    P_FINAL[0],
    P_FINAL[1],
    P_FINAL[2],
    P0_FINAL[0],
    P0_FINAL[1],
    P0_FINAL[2],
    JOINT_TRACKING_RMS,
    JOINT_TRACKING_MAX,
    JOINT_TRACKING_FINAL,
    ORIENTATION_ERROR_MAX,
    TORQUE_MAX,
    TORQUE_RATE_MAX,
    WORK,
    JOINT_LIMIT_EXCURSIONS,
    CONTACT_FRACTION,
    CONTACT_FORCE_MEAN,
    CONTACT_FORCE_MAX,
    CONTACT_FORCE_MIN,
    INK_CELLS,
    INK_TO_DEMO_MEAN,
    DEMO_COVERED,
    INK_ERASED,
];

/// A metric as named by a key: the declaration, and whether it is its `window_…` form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Named {
    /// The metric.
    pub metric: &'static Metric,
    /// Whether the key is `window_…` (over the phase's `metrics_window_s`).
    pub windowed: bool,
}

impl Named {
    /// A label for tables and axes (`tracking RMS (window)`).
    pub fn label(&self) -> String {
        let label = self.metric.label;
        if self.windowed {
            format!("{label} (window)")
        } else {
            label.to_owned()
        }
    }
}

/// The metric `name` names (`window_…` for a [`Source::Log`] metric's windowed form).
pub fn lookup(name: &str) -> Option<Named> {
    let find = |n: &str| METRICS.iter().find(|m| m.name == n);
    if let Some(metric) = find(name) {
        return Some(Named {
            metric,
            windowed: false,
        });
    }
    let metric = find(name.strip_prefix("window_")?).filter(|m| m.windowed())?;
    Some(Named {
        metric,
        windowed: true,
    })
}

/// The metric `name` names; when none, the message naming it, with the nearest name. A
/// task's checks and `eda tune`'s objectives and constraints name one of these.
pub fn known_metric(name: &str) -> Result<Named, String> {
    lookup(name).ok_or_else(|| {
        let hint = eda::error::did_you_mean(name, METRICS.iter().map(|m| m.name));
        format!("'{name}' is not a metric a phase reports{hint} (docs/task-files.md lists them)")
    })
}

/// [`known_metric`] for `phase`: a `window_…` metric needs the phase's `metrics_window_s`.
pub fn known_phase_metric(phase: &PhaseSpec, name: &str) -> Result<Named, String> {
    let named = known_metric(name)?;
    if named.windowed && phase.metrics_window_s.is_none() {
        return Err(format!(
            "'{name}' is a windowed metric and phase '{}' has no metrics_window_s",
            phase.name
        ));
    }
    Ok(named)
}

/// A metric key's label and unit symbol for tables and axes; a key not declared keeps its
/// name, without a unit.
pub fn label_and_unit(name: &str) -> (String, &'static str) {
    match lookup(name) {
        Some(n) => (n.label(), n.metric.unit.symbol()),
        None => (name.replace('_', " "), ""),
    }
}

/// The docs' table of [`METRICS`] (Markdown), as `docs/task-files.md` holds it.
pub fn markdown_table() -> String {
    let mut s = String::from(
        "| metric | unit | reported with | windowed | what |\n|---|---|---|---|---|\n",
    );
    for m in METRICS {
        let unit = match m.unit.symbol() {
            "" => "–",
            u => u,
        };
        let windowed = if m.windowed() { "yes" } else { "no" };
        let meaning = m.meaning.replace('|', "\\|");
        s.push_str(&format!(
            "| `{}` | {unit} | {} | {windowed} | {meaning} |\n",
            m.name,
            m.needs.text().replace('|', "\\|")
        ));
    }
    s
}
