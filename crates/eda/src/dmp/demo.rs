//! Demonstrations: loading a CSV (a time column and named position columns), resampling to a
//! uniform step, finite differences and MATLAB-compatible Gaussian smoothing (paper Sec. IV-C).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The fewest samples a demonstration may have.
pub const MIN_SAMPLES: usize = 5;

/// How velocities and accelerations are estimated from samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Differences {
    /// First-order forward differences, (x_{k+1} − x_k)/Δt, the last value repeated: the paper's.
    #[default]
    Forward,
    /// Central differences in the interior, one-sided at the ends (second-order accurate).
    Central,
}

/// Preprocessing of a demonstration before learning.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Preprocess {
    /// Resample to this step (s); `None` resamples to the mean step only when the steps are not
    /// uniform (to 1e-6 relative). The span is divided into equal steps as close to this as
    /// divide it (the number of steps rounded when within 1e-6 of a whole number, else rounded
    /// up), so that the first and the last sample are always kept.
    pub resample_dt_s: Option<f64>,
    /// The finite-difference scheme.
    pub differences: Differences,
    /// Gaussian smoothing window (s) applied to velocity and acceleration, as MATLAB's
    /// `smoothdata(x, 'gaussian', window)`; the paper's is 0.165 s. `None`: no smoothing.
    pub smooth_window_s: Option<f64>,
}

impl Default for Preprocess {
    fn default() -> Self {
        Self {
            resample_dt_s: None,
            differences: Differences::Forward,
            smooth_window_s: None,
        }
    }
}

/// A demonstration: P samples of D named coordinates at uniform time steps, with velocities
/// and accelerations.
#[derive(Clone, Debug, PartialEq)]
pub struct Demonstration {
    /// Coordinate names (the CSV header after the time column).
    pub names: Vec<String>,
    /// Sample times (s), uniform after [`Demonstration::preprocess`].
    pub times: Vec<f64>,
    /// positions[k][d].
    pub positions: Vec<Vec<f64>>,
    /// velocities[k][d] (per s); empty until preprocessed.
    pub velocities: Vec<Vec<f64>>,
    /// accelerations[k][d] (per s²); empty until preprocessed.
    pub accelerations: Vec<Vec<f64>>,
}

impl Demonstration {
    /// Load a CSV with a header line. Columns are found by their names: time (s) is the one
    /// named `t`, `time`, `t_s` or `time_s` (in any place), the others are positions, in the
    /// order x, y, z when they are so named (else in the header's order). A header without a
    /// time column, or with a name twice, is refused. Lines starting with `#` and blank lines
    /// are skipped. Errors name the file, line and column.
    pub fn from_csv(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = crate::io::read_text(path, crate::io::MAX_INPUT_BYTES)?;
        Self::from_csv_str(&text, &path.display().to_string())
    }

    /// Parse CSV text; `origin` names it in errors.
    pub fn from_csv_str(text: &str, origin: &str) -> Result<Self> {
        let err = |line: usize, message: String| Error::Csv {
            path: origin.to_owned(),
            line,
            message,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let (hline, header) = lines
            .next()
            .ok_or_else(|| err(1, "empty file: expected a header such as 't,x,y'".into()))?;
        let (cols, time, order) = header_columns(header, hline + 1, origin)?;
        let mut times = Vec::new();
        let mut positions = Vec::new();
        for (i, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != cols.len() {
                return Err(err(
                    i + 1,
                    format!(
                        "{} values, but the header has {} columns ({})",
                        fields.len(),
                        cols.len(),
                        cols.join(", ")
                    ),
                ));
            }
            let mut row = Vec::with_capacity(cols.len());
            for (f, c) in fields.iter().zip(&cols) {
                let v: f64 = f
                    .parse()
                    .map_err(|_| err(i + 1, format!("column '{c}': '{f}' is not a number")))?;
                if !v.is_finite() {
                    return Err(err(i + 1, format!("column '{c}': {f} is not finite")));
                }
                row.push(v);
            }
            if let Some(&prev) = times.last() {
                if row[time] <= prev {
                    return Err(err(
                        i + 1,
                        format!(
                            "column '{}': time {} does not increase (previous {prev})",
                            cols[time], row[time]
                        ),
                    ));
                }
            }
            times.push(row[time]);
            positions.push(order.iter().map(|&k| row[k]).collect());
        }
        if times.len() < MIN_SAMPLES {
            return Err(err(
                hline + 1,
                format!(
                    "{} samples; a demonstration needs at least {MIN_SAMPLES}",
                    times.len()
                ),
            ));
        }
        Ok(Self {
            names: order.iter().map(|&k| cols[k].clone()).collect(),
            times,
            positions,
            velocities: Vec::new(),
            accelerations: Vec::new(),
        })
    }

    /// From samples in memory.
    pub fn from_samples(
        names: Vec<String>,
        times: Vec<f64>,
        positions: Vec<Vec<f64>>,
    ) -> Result<Self> {
        let bad = |m: String| Error::InvalidValue {
            what: "demonstration".into(),
            message: m,
        };
        if times.len() < MIN_SAMPLES || positions.len() != times.len() {
            return Err(bad(format!(
                "{} times and {} positions; need at least {MIN_SAMPLES} of each, equal in number",
                times.len(),
                positions.len()
            )));
        }
        if positions.iter().any(|p| p.len() != names.len()) {
            return Err(bad(
                "every sample needs one value per named coordinate".into()
            ));
        }
        if times
            .iter()
            .chain(positions.iter().flatten())
            .any(|x| !x.is_finite())
        {
            return Err(bad("NaN or infinite value".into()));
        }
        if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(bad(format!("time does not increase at sample {}", k + 1)));
        }
        Ok(Self {
            names,
            times,
            positions,
            velocities: Vec::new(),
            accelerations: Vec::new(),
        })
    }

    /// Number of coordinates D.
    pub fn dim(&self) -> usize {
        self.names.len()
    }

    /// Number of samples P.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there are no samples (never true for a loaded demonstration).
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Duration (s).
    pub fn duration_s(&self) -> f64 {
        self.times[self.len() - 1] - self.times[0]
    }

    /// The extent (max − min) of each coordinate.
    pub fn extents(&self) -> Vec<f64> {
        (0..self.dim())
            .map(|d| {
                let (lo, hi) = self
                    .positions
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                        (a.min(p[d]), b.max(p[d]))
                    });
                hi - lo
            })
            .collect()
    }

    /// The largest extent over the coordinates, for relative error figures.
    pub fn extent(&self) -> f64 {
        self.extents().into_iter().fold(0.0, f64::max)
    }

    /// Multiply positions by `factor` (e.g. 0.001 for mm → m) and add `offset` per coordinate.
    pub fn scaled(mut self, factor: f64, offset: &[f64]) -> Self {
        for p in &mut self.positions {
            for (d, x) in p.iter_mut().enumerate() {
                *x = *x * factor + offset.get(d).copied().unwrap_or(0.0);
            }
        }
        for v in self
            .velocities
            .iter_mut()
            .chain(self.accelerations.iter_mut())
        {
            for x in v.iter_mut() {
                *x *= factor;
            }
        }
        self
    }

    /// Resample (when needed), then compute velocities and accelerations, smoothed if asked.
    pub fn preprocess(&self, options: &Preprocess) -> Result<Self> {
        let mut out = self.clone();
        let n = self.len();
        let mean_dt = self.duration_s() / (n - 1) as f64;
        let uniform = self
            .times
            .windows(2)
            .all(|w| ((w[1] - w[0]) - mean_dt).abs() <= 1e-6 * mean_dt);
        let dt = match options.resample_dt_s {
            Some(dt) => {
                crate::primitives::check_positive("resample_dt_s", dt)?;
                Some(dt)
            }
            None if !uniform => Some(mean_dt),
            None => None,
        };
        if let Some(dt) = dt {
            let steps = resample_steps(self.duration_s(), dt)?;
            let (t0, t1) = (self.times[0], self.times[n - 1]);
            let step = (t1 - t0) / steps as f64;
            // the first and the last sample stay where they are
            out.times = (0..=steps)
                .map(|k| if k == steps { t1 } else { t0 + k as f64 * step })
                .collect();
            out.positions = out.times.iter().map(|&t| self.interpolate(t)).collect();
        }
        let step = (out.times[out.len() - 1] - out.times[0]) / (out.len() - 1) as f64;
        let mut vel = differentiate(&out.positions, step, options.differences);
        if let Some(w) = options.smooth_window_s {
            crate::primitives::check_positive("smooth_window_s", w)?;
            let span = out.times[out.len() - 1] - out.times[0];
            if w > span {
                return Err(Error::InvalidValue {
                    what: "smooth_window_s".into(),
                    message: format!("{w:e} s is longer than the demonstration ({span} s)"),
                });
            }
            vel = smooth_gaussian(&vel, window_samples(w, step));
        }
        let mut acc = differentiate(&vel, step, options.differences);
        if let Some(w) = options.smooth_window_s {
            acc = smooth_gaussian(&acc, window_samples(w, step));
        }
        out.velocities = vel;
        out.accelerations = acc;
        Ok(out)
    }

    /// Linear interpolation of the positions at time t (clamped).
    fn interpolate(&self, t: f64) -> Vec<f64> {
        let n = self.len();
        let k = self.times.partition_point(|&s| s <= t).clamp(1, n - 1) - 1;
        let a = ((t - self.times[k]) / (self.times[k + 1] - self.times[k])).clamp(0.0, 1.0);
        self.positions[k]
            .iter()
            .zip(&self.positions[k + 1])
            .map(|(x0, x1)| x0 + a * (x1 - x0))
            .collect()
    }
}

/// The most samples a resampled demonstration may have.
pub const MAX_RESAMPLED: usize = 10_000_000;

/// The number of equal steps into which a span of `duration_s` is resampled at about `dt`
/// (see [`Preprocess::resample_dt_s`]), bounded by [`MAX_RESAMPLED`].
fn resample_steps(duration_s: f64, dt: f64) -> Result<usize> {
    let k = duration_s / dt;
    let steps = if (k - k.round()).abs() <= 1e-6 * k.max(1.0) {
        k.round()
    } else {
        k.ceil()
    };
    if !(steps.is_finite() && steps < MAX_RESAMPLED as f64) {
        return Err(Error::InvalidValue {
            what: "resample_dt_s".into(),
            message: format!("{duration_s} s at {dt} s steps is more than {MAX_RESAMPLED} samples"),
        });
    }
    Ok((steps as usize).max(1))
}

/// The window length in samples for a window of `window_s` seconds at step `dt`.
pub fn window_samples(window_s: f64, dt: f64) -> usize {
    ((window_s / dt).round() as usize).max(1)
}

/// Finite differences of rows x[k][d] at step dt.
pub fn differentiate(x: &[Vec<f64>], dt: f64, scheme: Differences) -> Vec<Vec<f64>> {
    let n = x.len();
    let diff = |a: &[f64], b: &[f64], h: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(p, q)| (q - p) / h).collect()
    };
    (0..n)
        .map(|k| match scheme {
            Differences::Forward => {
                if k + 1 < n {
                    diff(&x[k], &x[k + 1], dt)
                } else {
                    diff(&x[n - 2], &x[n - 1], dt)
                }
            }
            Differences::Central => {
                if k == 0 {
                    diff(&x[0], &x[1], dt)
                } else if k + 1 == n {
                    diff(&x[n - 2], &x[n - 1], dt)
                } else {
                    diff(&x[k - 1], &x[k + 1], 2.0 * dt)
                }
            }
        })
        .collect()
}

/// Gaussian smoothing as MATLAB's `smoothdata(x, 'gaussian', w)`: a window of w samples
/// (for even w, w/2 before and w/2 − 1 after the centre), σ = w/5, truncated at the ends and
/// renormalised over the samples that exist.
pub fn smooth_gaussian(x: &[Vec<f64>], w: usize) -> Vec<Vec<f64>> {
    if w <= 1 || x.is_empty() {
        return x.to_vec();
    }
    let before = w / 2;
    let after = w - 1 - before;
    let sigma = w as f64 / 5.0;
    let kernel: Vec<f64> = (0..w)
        .map(|i| {
            let k = i as f64 - before as f64;
            (-0.5 * (k / sigma).powi(2)).exp()
        })
        .collect();
    let n = x.len();
    let d = x[0].len();
    (0..n)
        .map(|k| {
            let lo = k.saturating_sub(before);
            let hi = (k + after).min(n - 1);
            let mut acc = vec![0.0; d];
            let mut wsum = 0.0;
            for j in lo..=hi {
                let wk = kernel[j + before - k];
                wsum += wk;
                for (a, v) in acc.iter_mut().zip(&x[j]) {
                    *a += wk * v;
                }
            }
            acc.iter_mut().for_each(|a| *a /= wsum);
            acc
        })
        .collect()
}

/// A demonstration's header (`line` of `origin`): its column names, the time column, and the
/// position columns in order (x, y, z when so named, else as in the header).
fn header_columns(
    header: &str,
    line: usize,
    origin: &str,
) -> Result<(Vec<String>, usize, Vec<usize>)> {
    let err = |line: usize, message: String| Error::Csv {
        path: origin.to_owned(),
        line,
        message,
    };
    let cols: Vec<String> = header.split(',').map(|c| c.trim().to_owned()).collect();
    if cols.len() < 2 {
        return Err(err(
            line,
            format!("header '{header}' needs a time column and at least one position column"),
        ));
    }
    if cols.iter().any(|c| c.parse::<f64>().is_ok()) {
        return Err(err(
            line,
            format!("the first line '{header}' must be a header of column names, not numbers"),
        ));
    }
    if let Some((k, c)) = cols
        .iter()
        .enumerate()
        .find(|(k, c)| cols[..*k].contains(c))
    {
        return Err(err(
            line,
            format!(
                "column {} is named '{c}' as an earlier one: each column needs a name of its own",
                k + 1
            ),
        ));
    }
    let is_time = |c: &str| {
        ["t", "time", "t_s", "time_s"]
            .iter()
            .any(|n| c.eq_ignore_ascii_case(n))
    };
    let timed: Vec<usize> = (0..cols.len()).filter(|&k| is_time(&cols[k])).collect();
    let time = match timed.as_slice() {
        [k] => *k,
        [] => {
            return Err(err(
                line,
                format!("header '{header}' has no time column: name it t (or time, t_s, time_s); columns are found by their names"),
            ))
        }
        _ => {
            return Err(err(
                line,
                format!("header '{header}' has more than one time column"),
            ))
        }
    };
    // the position columns: x, y, z in that order when so named, else as in the header
    let mut order: Vec<usize> = (0..cols.len()).filter(|&k| k != time).collect();
    let axis = |c: &str| {
        ["x", "y", "z"]
            .iter()
            .position(|a| c.eq_ignore_ascii_case(a))
    };
    if order.iter().all(|&k| axis(&cols[k]).is_some()) {
        order.sort_by_key(|&k| axis(&cols[k]));
    }
    Ok((cols, time, order))
}
