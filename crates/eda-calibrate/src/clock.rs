//! A log's clock against the task's, from the tool's path alone: a log without virtual
//! positions whose path matches the task's replay far better a few tenths of a second earlier
//! or later was logged on a clock that does not start at phase 0's first tick.

use eda::log::Quantity;

use crate::measurement::Tool;
use crate::Measurement;

/// The largest clock offset looked for (s).
const SEARCH_S: f64 = 0.5;

impl Measurement {
    /// With no virtual positions in the log, the clock offset δ (s) at which the measured tool
    /// path best matches the task replayed with the model's values (the first position
    /// element's frame of phase 0, the tip without one), searched over ±0.5 s in control
    /// periods. An offset of more than two periods that halves the RMS distance at δ = 0 is
    /// refused: the log's clock is offset. Nothing to check with virtual positions
    /// ([`Measurement::check_virtual`] checks those) or a replay that faults.
    pub fn check_clock(&self) -> Result<(), String> {
        if self.x0.is_some() {
            return Ok(());
        }
        let Some(run) = self.simulate(&[], &[]) else {
            return Ok(());
        };
        if run.fault.is_some() {
            return Ok(());
        }
        let model = eda_task::build::build_model(&self.spec).map_err(|e| e.to_string())?;
        let frame = self.spec.phases[0]
            .position
            .first()
            .and_then(|e| model.frame_id(&e.frame).ok());
        let mut tool = Tool::new(&model);
        let mut at = |q: &[f64]| tool.at(q, frame);
        let (t_col, q0) = (
            run.log.find(Quantity::Time),
            run.log.find(Quantity::JointPosition(0)),
        );
        let (Some(t_col), Some(q0)) = (t_col, q0) else {
            return Ok(());
        };
        let t0 = run.log.row(0)[t_col];
        let times: Vec<f64> = (0..run.log.rows())
            .map(|k| run.log.row(k)[t_col] - t0)
            .collect();
        let path: Vec<[f64; 3]> = (0..run.log.rows())
            .map(|k| at(&run.log.row(k)[q0..q0 + self.n]))
            .collect();
        let measured: Vec<[f64; 3]> = (0..self.times.len())
            .map(|k| at(&self.q[k * self.n..(k + 1) * self.n]))
            .collect();
        let (start, end) = (times[0] - 1e-9, times[times.len() - 1] + 1e-9);
        // over the logged samples that fall in the replay when shifted (at least 80 % of them)
        let rms_at = |delta: f64| -> Option<f64> {
            let (mut s, mut count) = (0.0, 0usize);
            for (t, m) in self.times.iter().zip(&measured) {
                let t = t + delta;
                if t < start || t > end || times.len() < 2 {
                    continue;
                }
                let j = times.partition_point(|&x| x < t).clamp(1, times.len() - 1);
                let w = ((t - times[j - 1]) / (times[j] - times[j - 1])).clamp(0.0, 1.0);
                let (a, b) = (path[j - 1], path[j]);
                s += (0..3)
                    .map(|d| (a[d] + w * (b[d] - a[d]) - m[d]).powi(2))
                    .sum::<f64>();
                count += 1;
            }
            (count * 5 >= self.times.len() * 4).then(|| (s / count as f64).sqrt())
        };
        let period = self.spec.control_period_s;
        let steps = (SEARCH_S / period).round() as i64;
        let zero = rms_at(0.0).unwrap_or(f64::INFINITY);
        let best = (-steps..=steps)
            .filter_map(|k| rms_at(k as f64 * period).map(|r| (k, r)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match best {
            Some((k, r)) if k.abs() > 2 && r < 0.5 * zero => Err(format!(
                "its tool path matches the task's {:.0} ms {} (RMS {:.1} mm there, {:.1} mm as logged): its clock is offset; t counts from phase 0's first tick (shift the log's clock)",
                (k as f64 * period * 1e3).abs(),
                if k > 0 { "later" } else { "earlier" },
                r * 1e3,
                zero * 1e3
            )),
            _ => Ok(()),
        }
    }
}
