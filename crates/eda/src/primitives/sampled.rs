use nalgebra::SVector;

use super::{check_finite, check_positive, Primitive, Sample};
use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Interpolation {
    /// Natural cubic spline through the positions (C²); `acc` holds the knot second derivatives.
    Cubic,
    /// Quintic Hermite through positions, velocities and accelerations (C²).
    Quintic,
}

/// A trajectory given as samples, interpolated smoothly (C²) with analytic derivatives: a
/// recorded path, a rollout computed elsewhere, a DMP rollout.
///
/// Played back from `start_s` at `speed` (1 = as recorded; 2 = twice as fast): the result at t
/// is the curve at t₀ + speed·(t − start_s), velocities scaled by speed and accelerations by
/// speed². Before the first and after the last sample it holds the end positions at rest.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledTrajectory<const D: usize> {
    times: Vec<f64>,
    pos: Vec<SVector<f64, D>>,
    vel: Vec<SVector<f64, D>>,
    acc: Vec<SVector<f64, D>>,
    kind: Interpolation,
    start_s: f64,
    speed: f64,
}

/// The k with times[k] ≤ u < times[k + 1], for strictly increasing times and
/// times[0] < u < times[n − 1]: the binary search's answer, found from the mean spacing first
/// (a rollout's samples are evenly spaced: at most a step away), searched only when the guess
/// is more than a few samples off.
#[inline]
fn segment(times: &[f64], u: f64) -> usize {
    let n = times.len();
    let (t0, t1) = (times[0], times[n - 1]);
    let guess = ((u - t0) / (t1 - t0) * (n - 1) as f64) as usize;
    let mut k = guess.min(n - 2);
    for _ in 0..4 {
        if times[k] > u {
            k -= 1;
        } else if times[k + 1] <= u {
            k += 1;
        } else {
            return k;
        }
    }
    times.partition_point(|&t| t <= u).clamp(1, n - 1) - 1
}

fn check_times(times: &[f64]) -> Result<()> {
    if times.len() < 2 {
        return Err(Error::InvalidValue {
            what: "sampled trajectory".into(),
            message: format!("needs at least 2 samples, got {}", times.len()),
        });
    }
    check_finite("sample times", times.iter().copied())?;
    if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
        return Err(Error::InvalidValue {
            what: "sample times".into(),
            message: format!("not strictly increasing at sample {}", k + 1),
        });
    }
    Ok(())
}

impl<const D: usize> SampledTrajectory<D> {
    /// A natural cubic spline through positions at strictly increasing times (s).
    pub fn from_positions(times: Vec<f64>, pos: Vec<SVector<f64, D>>) -> Result<Self> {
        check_times(&times)?;
        if pos.len() != times.len() {
            return Err(Error::DimensionMismatch {
                what: "sample positions".into(),
                got: pos.len(),
                expected: times.len(),
            });
        }
        check_finite("sample positions", pos.iter().flatten().copied())?;
        let n = times.len();
        // Tridiagonal system for the knot second derivatives M (natural: M₀ = M_{n−1} = 0),
        // solved by the Thomas algorithm.
        let mut m = vec![SVector::<f64, D>::zeros(); n];
        if n > 2 {
            let mut c_prime = vec![0.0; n];
            let mut d_prime = vec![SVector::<f64, D>::zeros(); n];
            for i in 1..n - 1 {
                let h0 = times[i] - times[i - 1];
                let h1 = times[i + 1] - times[i];
                let a = h0 / 6.0;
                let b = (h0 + h1) / 3.0;
                let c = h1 / 6.0;
                let d = (pos[i + 1] - pos[i]) / h1 - (pos[i] - pos[i - 1]) / h0;
                let denom = b - a * c_prime[i - 1];
                c_prime[i] = c / denom;
                d_prime[i] = (d - d_prime[i - 1] * a) / denom;
            }
            for i in (1..n - 1).rev() {
                m[i] = d_prime[i] - m[i + 1] * c_prime[i];
            }
        }
        Ok(Self {
            times,
            pos,
            vel: Vec::new(),
            acc: m,
            kind: Interpolation::Cubic,
            start_s: 0.0,
            speed: 1.0,
        })
    }

    /// A quintic Hermite curve through positions, velocities and accelerations (a DMP rollout).
    pub fn from_states(
        times: Vec<f64>,
        pos: Vec<SVector<f64, D>>,
        vel: Vec<SVector<f64, D>>,
        acc: Vec<SVector<f64, D>>,
    ) -> Result<Self> {
        check_times(&times)?;
        for (what, v) in [
            ("positions", &pos),
            ("velocities", &vel),
            ("accelerations", &acc),
        ] {
            if v.len() != times.len() {
                return Err(Error::DimensionMismatch {
                    what: format!("sample {what}"),
                    got: v.len(),
                    expected: times.len(),
                });
            }
            check_finite(&format!("sample {what}"), v.iter().flatten().copied())?;
        }
        Ok(Self {
            times,
            pos,
            vel,
            acc,
            kind: Interpolation::Quintic,
            start_s: 0.0,
            speed: 1.0,
        })
    }

    /// Play back from `start_s` (s) at `speed` (> 0).
    pub fn played(mut self, start_s: f64, speed: f64) -> Result<Self> {
        check_finite("playback start_s", [start_s])?;
        check_positive("playback speed", speed)?;
        self.start_s = start_s;
        self.speed = speed;
        Ok(self)
    }

    /// Duration of the recording (s), before speed scaling.
    pub fn recorded_duration_s(&self) -> f64 {
        self.times[self.times.len() - 1] - self.times[0]
    }

    /// The first sample's position.
    pub fn first(&self) -> SVector<f64, D> {
        self.pos[0]
    }

    /// The last sample's position.
    pub fn last(&self) -> SVector<f64, D> {
        self.pos[self.pos.len() - 1]
    }

    /// The samples' times and positions.
    pub fn samples(&self) -> (&[f64], &[SVector<f64, D>]) {
        (&self.times, &self.pos)
    }

    /// The curve at its own time u (s), unscaled.
    fn curve(&self, u: f64) -> Sample<D> {
        let n = self.times.len();
        if u <= self.times[0] {
            return Sample::at_rest(self.pos[0]);
        }
        if u >= self.times[n - 1] {
            return Sample::at_rest(self.pos[n - 1]);
        }
        let k = segment(&self.times, u);
        let h = self.times[k + 1] - self.times[k];
        let (p0, p1) = (self.pos[k], self.pos[k + 1]);
        match self.kind {
            Interpolation::Cubic => {
                let (m0, m1) = (self.acc[k], self.acc[k + 1]);
                let b = (u - self.times[k]) / h;
                let a = 1.0 - b;
                Sample {
                    position: p0 * a
                        + p1 * b
                        + (m0 * (a * a * a - a) + m1 * (b * b * b - b)) * (h * h / 6.0),
                    velocity: (p1 - p0) / h
                        + (m1 * (3.0 * b * b - 1.0) - m0 * (3.0 * a * a - 1.0)) * (h / 6.0),
                    acceleration: m0 * a + m1 * b,
                }
            }
            Interpolation::Quintic => {
                let s = (u - self.times[k]) / h;
                let (v0, v1) = (self.vel[k] * h, self.vel[k + 1] * h);
                let (a0, a1) = (self.acc[k] * (h * h), self.acc[k + 1] * (h * h));
                let (s2, s3) = (s * s, s * s * s);
                let (s4, s5) = (s3 * s, s3 * s2);
                // quintic Hermite basis functions and their derivatives in s
                let h00 = [
                    1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5,
                    -30.0 * s2 + 60.0 * s3 - 30.0 * s4,
                    -60.0 * s + 180.0 * s2 - 120.0 * s3,
                ];
                let h10 = [
                    s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
                    1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4,
                    -36.0 * s + 96.0 * s2 - 60.0 * s3,
                ];
                let h20 = [
                    0.5 * (s2 - 3.0 * s3 + 3.0 * s4 - s5),
                    0.5 * (2.0 * s - 9.0 * s2 + 12.0 * s3 - 5.0 * s4),
                    0.5 * (2.0 - 18.0 * s + 36.0 * s2 - 20.0 * s3),
                ];
                let h01 = [
                    10.0 * s3 - 15.0 * s4 + 6.0 * s5,
                    30.0 * s2 - 60.0 * s3 + 30.0 * s4,
                    60.0 * s - 180.0 * s2 + 120.0 * s3,
                ];
                let h11 = [
                    -4.0 * s3 + 7.0 * s4 - 3.0 * s5,
                    -12.0 * s2 + 28.0 * s3 - 15.0 * s4,
                    -24.0 * s + 84.0 * s2 - 60.0 * s3,
                ];
                let h21 = [
                    0.5 * (s3 - 2.0 * s4 + s5),
                    0.5 * (3.0 * s2 - 8.0 * s3 + 5.0 * s4),
                    0.5 * (6.0 * s - 24.0 * s2 + 20.0 * s3),
                ];
                let at = |d: usize| {
                    p0 * h00[d]
                        + v0 * h10[d]
                        + a0 * h20[d]
                        + p1 * h01[d]
                        + v1 * h11[d]
                        + a1 * h21[d]
                };
                Sample {
                    position: at(0),
                    velocity: at(1) / h,
                    acceleration: at(2) / (h * h),
                }
            }
        }
    }
}

impl<const D: usize> Primitive<D> for SampledTrajectory<D> {
    fn eval(&self, t: f64) -> Sample<D> {
        let u = self.times[0] + self.speed * (t - self.start_s);
        let mut s = self.curve(u);
        s.velocity *= self.speed;
        s.acceleration *= self.speed * self.speed;
        s
    }
    fn span(&self) -> (f64, f64) {
        (
            self.start_s,
            self.start_s + self.recorded_duration_s() / self.speed,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::segment;

    #[test]
    fn segment_is_the_binary_search_on_even_and_uneven_samples() {
        let even: Vec<f64> = (0..7001).map(|k| k as f64 * 1e-3).collect();
        // uneven: gaps from 1 to 50 units, then a long flat stretch
        let mut uneven = vec![0.0];
        for k in 1..400_u32 {
            let gap = if k < 300 {
                1.0 + (k * 37 % 50) as f64
            } else {
                0.01
            };
            uneven.push(uneven[k as usize - 1] + gap);
        }
        for times in [even, uneven] {
            let (t0, t1) = (times[0], times[times.len() - 1]);
            for j in 1..20_000 {
                let u = t0 + (t1 - t0) * j as f64 / 20_000.0;
                let k = times.partition_point(|&t| t <= u).clamp(1, times.len() - 1) - 1;
                assert_eq!(segment(&times, u), k, "u = {u}");
            }
            // on the samples themselves
            for &u in &times[1..times.len() - 1] {
                let k = times.partition_point(|&t| t <= u) - 1;
                assert_eq!(segment(&times, u), k, "u = {u}");
            }
        }
    }
}
