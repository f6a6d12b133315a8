//! The run loop: at every control period read the robot, estimate q̇, step the controller,
//! command the robot and record one log row. Nothing in the loop allocates once the log's
//! capacity is reserved.

use std::io::Write;

use crate::control::{Controller, VelocityEstimator};
use crate::robot::{Fault, Robot, RobotState};

/// One row per control tick, in named columns with units in the names.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Log {
    /// Column names, e.g. `t_s`, `q1_rad`, `p_x_m`.
    pub columns: Vec<String>,
    /// Row-major values.
    pub data: Vec<f64>,
}

impl Log {
    /// The columns for a controller's elements and a robot's signals.
    pub fn for_run(controller: &Controller, robot: &dyn Robot) -> Self {
        let n = robot.dof();
        let mut c = vec!["t_s".to_owned(), "phase".to_owned()];
        for (prefix, unit) in [("q", "rad"), ("qd", "rad_s"), ("tau", "nm")] {
            c.extend((1..=n).map(|i| format!("{prefix}{i}_{unit}")));
        }
        let (mut np, mut nr) = (0, 0);
        for kind in controller.element_kinds() {
            match kind {
                'p' => {
                    let tag = if np == 0 {
                        String::new()
                    } else {
                        np.to_string()
                    };
                    for (name, unit) in [("p", "m"), ("p0", "m"), ("v", "m_s"), ("v0", "m_s")] {
                        c.extend(
                            ["x", "y", "z"]
                                .iter()
                                .map(|a| format!("{name}{tag}_{a}_{unit}")),
                        );
                    }
                    np += 1;
                }
                'r' => {
                    let tag = if nr == 0 {
                        String::new()
                    } else {
                        nr.to_string()
                    };
                    c.push(format!("rot_err{tag}_rad"));
                    nr += 1;
                }
                _ => {}
            }
        }
        c.extend(robot.signal_names());
        Self {
            columns: c,
            data: Vec::new(),
        }
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.columns.len()
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.len() / self.width()
        }
    }

    /// One row.
    pub fn row(&self, k: usize) -> &[f64] {
        let w = self.width();
        &self.data[k * w..(k + 1) * w]
    }

    /// The index of a column.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// A column's values (empty when it does not exist).
    pub fn column(&self, name: &str) -> Vec<f64> {
        match self.index(name) {
            Some(i) => (0..self.rows()).map(|k| self.row(k)[i]).collect(),
            None => Vec::new(),
        }
    }

    /// Write as CSV with a header (units are in the column names).
    pub fn write_csv(&self, mut w: impl Write) -> std::io::Result<()> {
        writeln!(w, "{}", self.columns.join(","))?;
        let mut line = String::new();
        for k in 0..self.rows() {
            line.clear();
            for (i, v) in self.row(k).iter().enumerate() {
                if i > 0 {
                    line.push(',');
                }
                line.push_str(&format!("{v}"));
            }
            writeln!(w, "{line}")?;
        }
        w.flush()
    }
}

/// Where the controller's q̇ comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VelocitySource {
    /// First-order finite difference of q at the control period, low-pass α (1 = none): the
    /// paper's robot.
    FiniteDifference {
        /// Filter coefficient in (0, 1].
        alpha: f64,
    },
    /// The robot's measured q̇ when it reports one (finite differences otherwise).
    Measured,
}

/// How one run (one phase of a task) goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// How long (s).
    pub duration_s: f64,
    /// The phase number written to the log.
    pub phase: usize,
    /// q̇ source.
    pub velocity: VelocitySource,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOutcome {
    /// Ticks completed.
    pub ticks: usize,
    /// Robot time at the end (s).
    pub end_time_s: f64,
    /// The fault that stopped it, if any.
    pub fault: Option<Fault>,
}

/// Run `controller` on `robot` for `options.duration_s`; the controller sees time since the
/// start of this run. Appends rows to `log` (its columns from [`Log::for_run`]).
pub fn run(
    robot: &mut dyn Robot,
    controller: &mut Controller,
    options: &RunOptions,
    log: &mut Log,
) -> crate::Result<RunOutcome> {
    let n = robot.dof();
    if controller.model().dof() != n {
        return Err(crate::Error::DimensionMismatch {
            what: "controller model joints".into(),
            got: controller.model().dof(),
            expected: n,
        });
    }
    crate::primitives::check_positive("run duration_s", options.duration_s)?;
    let alpha = match options.velocity {
        VelocitySource::FiniteDifference { alpha } => alpha,
        VelocitySource::Measured => 1.0,
    };
    // a real robot reports its period with its first message: count ticks after that read
    let mut estimator = VelocityEstimator::new(n, robot.period_s(), alpha)?;
    let mut state = RobotState::new(n);
    let mut t0 = None;
    let mut end = 0.0;
    let mut ticks = usize::MAX;
    let mut k = 0;
    while k < ticks {
        if let Err(f) = robot.read(&mut state) {
            return Ok(RunOutcome {
                ticks: k,
                end_time_s: end,
                fault: Some(f),
            });
        }
        if k == 0 {
            let period = robot.period_s();
            ticks = (options.duration_s / period).round() as usize;
            estimator = VelocityEstimator::new(n, period, alpha)?;
            log.data.reserve(ticks * log.width());
        }
        let start = *t0.get_or_insert(state.time_s);
        let t = state.time_s - start;
        end = state.time_s;
        let estimated = estimator.update(&state.q);
        let qd: &[f64] =
            if matches!(options.velocity, VelocitySource::Measured) && state.has_velocity {
                &state.qd
            } else {
                estimated
            };
        let tau = controller.step(t, &state.q, qd);
        // record before commanding, so that a fault still leaves this tick in the log
        log.data.push(state.time_s);
        log.data.push(options.phase as f64);
        log.data.extend_from_slice(&state.q);
        log.data.extend_from_slice(qd);
        log.data.extend_from_slice(tau);
        for (kind, r) in controller.element_kinds_iter().zip(controller.readings()) {
            match kind {
                'p' => {
                    for v in [
                        &r.position,
                        &r.reference,
                        &r.velocity,
                        &r.reference_velocity,
                    ] {
                        log.data.extend_from_slice(v.as_slice());
                    }
                }
                'r' => log.data.push(r.orientation_error_rad),
                _ => {}
            }
        }
        log.data.extend_from_slice(robot.signals());
        let tau = controller.last_torque();
        if let Err(f) = robot.command(tau) {
            return Ok(RunOutcome {
                ticks: k + 1,
                end_time_s: end,
                fault: Some(f),
            });
        }
        k += 1;
    }
    Ok(RunOutcome {
        ticks: k,
        end_time_s: end,
        fault: None,
    })
}

impl Log {
    /// Read a log written by [`Log::write_csv`]; `origin` names it in errors.
    pub fn from_csv_str(text: &str, origin: &str) -> crate::Result<Self> {
        let err = |line: usize, message: String| crate::Error::Csv {
            path: origin.to_owned(),
            line,
            message,
        };
        let mut lines = text.lines().enumerate();
        let (_, header) = lines.next().ok_or_else(|| err(1, "empty log".into()))?;
        let columns: Vec<String> = header.split(',').map(|s| s.trim().to_owned()).collect();
        if columns.first().map(String::as_str) != Some("t_s") {
            return Err(err(
                1,
                format!("the header must start with t_s, found '{header}'"),
            ));
        }
        let mut data = Vec::new();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != columns.len() {
                return Err(err(
                    i + 1,
                    format!("{} values for {} columns", fields.len(), columns.len()),
                ));
            }
            for (f, c) in fields.iter().zip(&columns) {
                data.push(
                    f.trim()
                        .parse::<f64>()
                        .map_err(|_| err(i + 1, format!("column '{c}': '{f}' is not a number")))?,
                );
            }
        }
        Ok(Self { columns, data })
    }
}
