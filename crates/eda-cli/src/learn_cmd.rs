//! `eda learn`: learn a DMP from a demonstration, report its reproduction error.

use std::path::PathBuf;

use eda::dmp::{
    Demonstration, Differences, Dmp, DmpConfig, Preprocess, Regression, RolloutOptions,
};

use crate::Failure;

/// Arguments of `eda learn`.
#[derive(clap::Args)]
pub struct LearnArgs {
    /// Demonstration CSV: a header, a time column (s), then position columns.
    demo: PathBuf,
    /// Write the learned model here (JSON).
    #[arg(short, long, value_name = "MODEL.json")]
    output: PathBuf,
    /// Number of basis functions N.
    #[arg(long, default_value_t = 100)]
    basis: usize,
    /// α_z.
    #[arg(long, default_value_t = 1000.0, allow_negative_numbers = true)]
    alpha_z: f64,
    /// β_z.
    #[arg(long, default_value_t = 250.0, allow_negative_numbers = true)]
    beta_z: f64,
    /// α_s (canonical decay).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    alpha_s: f64,
    /// Ridge, relative to the mean diagonal of A Aᵀ.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    ridge: f64,
    /// Use locally weighted regression instead of least squares.
    #[arg(long)]
    lwr: bool,
    /// Gaussian smoothing window of velocity and acceleration (s); the paper: 0.165.
    #[arg(long, allow_negative_numbers = true)]
    smooth_window_s: Option<f64>,
    /// Central instead of the paper's forward differences.
    #[arg(long)]
    central: bool,
    /// Also write the rollout at the demonstration's time stamps (CSV; one row per row of the
    /// demonstration, the rollout interpolated linearly between its steps).
    #[arg(long, value_name = "OUT.csv")]
    rollout: Option<PathBuf>,
}

/// Run `eda learn`.
pub fn run(a: &LearnArgs) -> Result<(), Failure> {
    // no output is the demonstration (by identity: a link to it counts), nor the other output
    let inputs = eda::output::Inputs::of([&a.demo]);
    let mut outputs = vec![("-o", a.output.as_path())];
    outputs.extend(a.rollout.as_deref().map(|r| ("--rollout", r)));
    for (flag, out) in &outputs {
        crate::output::not_an_input(&inputs, flag, out)?;
    }
    eda::output::distinct_outputs(&outputs).map_err(|e| Failure::Input(e.into()))?;
    let demo = Demonstration::from_csv(&a.demo)?;
    let pre = demo.preprocess(&Preprocess {
        smooth_window_s: a.smooth_window_s,
        differences: if a.central {
            Differences::Central
        } else {
            Differences::Forward
        },
        ..Default::default()
    })?;
    let config = DmpConfig {
        n_basis: a.basis,
        alpha_z: a.alpha_z,
        beta_z: a.beta_z,
        alpha_s: a.alpha_s,
        ridge: a.ridge,
        regression: if a.lwr {
            Regression::LocallyWeighted
        } else {
            Regression::LeastSquares
        },
        ..Default::default()
    };
    let dmp = Dmp::learn(&pre, &config)?;
    for w in &dmp.warnings {
        eprintln!("warning: {w}");
    }
    let dt = pre.duration_s() / (pre.len() - 1) as f64;
    let r = dmp.rollout(&RolloutOptions {
        duration_s: Some(pre.duration_s()),
        ..RolloutOptions::at_step(dt)
    })?;
    let rms = r.rms_error(&pre);
    if !rms.is_finite() || r.positions.iter().any(|x| !x.is_finite()) {
        // the demonstration's own numbers overflow the learning (finite but huge positions,
        // time steps near zero): bad input
        return Err(Failure::Input(anyhow::anyhow!(
            "{}: the learned DMP's rollout is not finite (RMS error {rms}): the demonstration's positions are too large or its time steps too small (a step of {dt:e} s, an extent of {:e}); nothing written",
            a.demo.display(),
            pre.extent()
        )));
    }
    println!(
        "learned {} coordinates ({}) from {} samples over {:.3} s with N = {}",
        dmp.dim(),
        dmp.names.join(", "),
        pre.len(),
        dmp.tau_s,
        config.n_basis
    );
    if pre.extent() > 0.0 {
        println!(
            "reproduction error: RMS {rms:.6} ({:.4}% of the extent {:.6})",
            100.0 * rms / pre.extent(),
            pre.extent()
        );
    } else {
        println!("reproduction error: RMS {rms:.6} (the demonstration does not move)");
    }
    crate::output::write_file(&a.output, dmp.to_json().as_bytes())?;
    println!("model written to {}", a.output.display());
    if let Some(path) = &a.rollout {
        // one row per time stamp of the demonstration as given, the rollout interpolated there
        let mut text = format!("t,{}\n", dmp.names.join(","));
        for &t in &demo.times {
            let row: Vec<String> = rollout_at(&r, t - demo.times[0])
                .iter()
                .map(|x| format!("{x}"))
                .collect();
            text.push_str(&format!("{t},{}\n", row.join(",")));
        }
        crate::output::write_file(path, text.as_bytes())?;
        println!("rollout written to {}", path.display());
    }
    Ok(())
}

/// The rollout's position at time `t` (s from its start), linear between its samples and held
/// beyond its ends.
fn rollout_at(r: &eda::dmp::Rollout, t: f64) -> Vec<f64> {
    let last = r.len() - 1;
    let k = r.times.partition_point(|&s| s <= t).clamp(1, last.max(1)) - 1;
    let (a, b) = (r.position(k), r.position((k + 1).min(last)));
    let span = r.times[(k + 1).min(last)] - r.times[k];
    let w = if span > 0.0 {
        ((t - r.times[k]) / span).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a.iter().zip(b).map(|(x, y)| x + w * (y - x)).collect()
}
