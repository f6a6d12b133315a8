//! The impedance controller (paper Sec. II-A.2/3, III-A): a sum of mechanical impedances, each
//! mapped to joint torque through its Jacobian transpose; velocity estimation; safety guards.

mod barrier;
pub mod design;
mod gains;
mod guard;
mod impedance;
mod nullspace;
mod position;
pub mod stability;
mod velocity;

pub use barrier::JointLimitBarrier;
pub use gains::JointSpaceGains;
pub use guard::{Guarded, LimitPolicy, Limits};
pub use impedance::{Controller, DampingMode, ElementKind, ElementReading, OrientationReference};
pub use nullspace::NullSpacePosture;
pub use position::{PositionActuated, PositionActuation};
pub use velocity::VelocityEstimator;

use nalgebra::DMatrix;

use crate::{Error, Result};

/// Check that a gain matrix is symmetric and positive semi-definite (`definite`: strictly).
pub fn check_gain(what: &str, m: &DMatrix<f64>, definite: bool) -> Result<()> {
    let bad = |message: String| Error::InvalidValue {
        what: what.into(),
        message,
    };
    if m.iter().any(|x| !x.is_finite()) {
        return Err(bad("has NaN or infinite entries".into()));
    }
    let scale = m.amax().max(1e-300);
    if (m - m.transpose()).amax() > 1e-9 * scale {
        return Err(bad("is not symmetric".into()));
    }
    let eig = m.clone().symmetric_eigenvalues();
    let min = eig.min();
    if min < -1e-12 * scale || (definite && min <= 0.0) {
        return Err(bad(format!(
            "is not positive {}definite (smallest eigenvalue {min:.4e})",
            if definite { "" } else { "semi-" }
        )));
    }
    Ok(())
}
