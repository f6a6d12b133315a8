//! What a tuning run varies and what it asks: `KEY=LO..HI[:log]` ranges, objectives
//! (`PHASE.METRIC`, `max:PHASE.METRIC`) and constraints (`PHASE.METRIC<=X`, `>=X`).

use crate::keypath::{KeyError, KeyPath};

/// How a range is sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Evenly in the value.
    Linear,
    /// Evenly in its logarithm (stiffnesses, dampings).
    Log,
}

/// One varied key.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// The task-file key.
    pub key: KeyPath,
    /// The range's ends.
    pub lo: f64,
    /// The range's upper end.
    pub hi: f64,
    /// Linear or logarithmic.
    pub scale: Scale,
}

/// A bad argument, with what was given.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SpaceError {
    /// A key path that does not parse or apply.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// Anything else.
    #[error("`{given}`: {message}")]
    Invalid {
        /// The argument.
        given: String,
        /// Why.
        message: String,
    },
}

fn invalid(given: &str, message: impl Into<String>) -> SpaceError {
    SpaceError::Invalid {
        given: given.into(),
        message: message.into(),
    }
}

impl Vary {
    /// `KEY=LO..HI` or `KEY=LO..HI:log`.
    pub fn parse(s: &str) -> Result<Self, SpaceError> {
        let (key, range) = s
            .split_once('=')
            .ok_or_else(|| invalid(s, "give KEY=LO..HI (or KEY=LO..HI:log)"))?;
        let (range, scale) = match range.strip_suffix(":log") {
            Some(r) => (r, Scale::Log),
            None => (range.strip_suffix(":lin").unwrap_or(range), Scale::Linear),
        };
        let (lo, hi) = range
            .split_once("..")
            .ok_or_else(|| invalid(s, "the range is LO..HI"))?;
        let num = |t: &str| {
            t.trim()
                .parse::<f64>()
                .map_err(|_| invalid(s, format!("`{t}` is not a number")))
        };
        let (lo, hi) = (num(lo)?, num(hi)?);
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(invalid(s, "needs finite LO < HI"));
        }
        if scale == Scale::Log && lo <= 0.0 {
            return Err(invalid(s, "a logarithmic range needs LO > 0"));
        }
        Ok(Self {
            key: KeyPath::parse(key.trim())?,
            lo,
            hi,
            scale,
        })
    }

    /// The value at u ∈ [0, 1] of the range.
    pub fn at(&self, u: f64) -> f64 {
        match self.scale {
            Scale::Linear => self.lo + u * (self.hi - self.lo),
            Scale::Log => (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp(),
        }
    }
}

/// A metric of a run: `PHASE.METRIC` (a phase's, as in `metrics.json`), `stability_margin`
/// (the worst stability margin over the phases at the start), or a varied key's path (its
/// value: "the lowest stiffness" is the objective `phases[draw].position[0].stiffness`).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct MetricRef(pub String);

/// What to minimise or maximise.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Objective {
    /// The metric.
    pub metric: MetricRef,
    /// Maximise instead of minimise.
    pub maximise: bool,
}

impl Objective {
    /// `METRIC` (minimised) or `max:METRIC` (`min:METRIC` too).
    pub fn parse(s: &str) -> Result<Self, SpaceError> {
        let (maximise, m) = match s.split_once(':') {
            Some(("max", m)) => (true, m),
            Some(("min", m)) => (false, m),
            Some(_) => return Err(invalid(s, "give METRIC, min:METRIC or max:METRIC")),
            None => (false, s),
        };
        Ok(Self {
            metric: metric(s, m)?,
            maximise,
        })
    }

    /// The value to minimise.
    pub fn cost(&self, x: f64) -> f64 {
        if self.maximise {
            -x
        } else {
            x
        }
    }
}

fn metric(given: &str, m: &str) -> Result<MetricRef, SpaceError> {
    let m = m.trim();
    let ok = !m.is_empty()
        && m.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.[]".contains(c));
    if !ok {
        return Err(invalid(
            given,
            "a metric is PHASE.METRIC, stability_margin or a varied key",
        ));
    }
    Ok(MetricRef(m.into()))
}

/// A bound a candidate must meet.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Constraint {
    /// The metric.
    pub metric: MetricRef,
    /// The lowest passing value.
    pub min: Option<f64>,
    /// The highest passing value.
    pub max: Option<f64>,
}

impl Constraint {
    /// `METRIC<=X`, `METRIC>=X` or `METRIC=LO..HI`.
    pub fn parse(s: &str) -> Result<Self, SpaceError> {
        let num = |t: &str| {
            let x = t
                .trim()
                .parse::<f64>()
                .map_err(|_| invalid(s, format!("`{t}` is not a number")))?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(invalid(s, "bounds are finite"))
            }
        };
        if let Some((m, x)) = s.split_once("<=") {
            return Ok(Self {
                metric: metric(s, m)?,
                min: None,
                max: Some(num(x)?),
            });
        }
        if let Some((m, x)) = s.split_once(">=") {
            return Ok(Self {
                metric: metric(s, m)?,
                min: Some(num(x)?),
                max: None,
            });
        }
        if let Some((m, r)) = s.split_once('=') {
            if let Some((a, b)) = r.split_once("..") {
                let (a, b) = (num(a)?, num(b)?);
                if a > b {
                    return Err(invalid(s, "LO..HI with LO ≤ HI"));
                }
                return Ok(Self {
                    metric: metric(s, m)?,
                    min: Some(a),
                    max: Some(b),
                });
            }
        }
        Err(invalid(s, "give METRIC<=X, METRIC>=X or METRIC=LO..HI"))
    }

    /// Whether x passes (NaN never does).
    pub fn passes(&self, x: f64) -> bool {
        self.min.is_none_or(|a| x >= a) && self.max.is_none_or(|b| x <= b)
    }

    /// How far x misses, relative to the bound it misses (|x − bound| / max(|bound|, 1e-9));
    /// 0 when it passes, infinite for NaN.
    pub fn violation(&self, x: f64) -> f64 {
        if x.is_nan() {
            return f64::INFINITY;
        }
        let miss = |bound: f64| (x - bound).abs() / bound.abs().max(1e-9);
        match (self.min, self.max) {
            (Some(a), _) if x < a => miss(a),
            (_, Some(b)) if x > b => miss(b),
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments_parse_and_bad_ones_are_refused() {
        let v = Vary::parse("phases[draw].position[0].stiffness=100..1000:log").unwrap();
        assert_eq!((v.lo, v.hi, v.scale), (100.0, 1000.0, Scale::Log));
        assert!((v.at(0.5) - (1e5f64).sqrt()).abs() < 1e-9);
        assert_eq!(Vary::parse("a=1..3").unwrap().at(0.5), 2.0);
        for bad in ["a", "a=1", "a=3..1", "a=0..1:log", "a=x..2", "a=1..inf"] {
            assert!(Vary::parse(bad).is_err(), "{bad}");
        }
        let o = Objective::parse("max:draw.ink_erased_fraction").unwrap();
        assert!(o.maximise && o.cost(2.0) == -2.0);
        let c = Constraint::parse("draw.contact_force_mean_n=3..15").unwrap();
        assert!(c.passes(3.0) && c.passes(15.0) && !c.passes(2.9) && !c.passes(f64::NAN));
        assert_eq!(c.violation(10.0), 0.0);
        assert!((c.violation(1.5) - 0.5).abs() < 1e-12 && (c.violation(30.0) - 1.0).abs() < 1e-12);
        assert_eq!(c.violation(f64::NAN), f64::INFINITY);
        let c = Constraint::parse("draw.ink_to_demo_mean_mm<=5").unwrap();
        assert!(c.passes(4.0) && !c.passes(6.0));
        for bad in ["x", "m<=y", "m=5..3", "m<=nan", "a b<=1"] {
            assert!(Constraint::parse(bad).is_err(), "{bad}");
        }
    }
}
