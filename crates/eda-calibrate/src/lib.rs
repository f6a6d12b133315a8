//! # eda-calibrate: the simulated arm fitted to a real one's logs
//!
//! Each log is a measured run of an arm under the controller its task file describes. A fit
//! replays that closed loop in eda's simulator with candidate plant parameters (per-joint
//! rotor-inertia scale, viscous, Coulomb and Stribeck friction, an unmodelled payload's mass
//! and centre of mass, the torque loop's lag and delay: `[environment.sim]`'s
//! `armature_scale`, `joint_viscous_friction`, `joint_coulomb_friction`,
//! `joint_stribeck_friction`, `payload`, `torque_lag_s`, `torque_delay_s`) and minimises the
//! difference between simulated and measured joint positions (and the tool positions from them)
//! at the logged times, over all logs at once, within bounds, by Levenberg–Marquardt on
//! forward-difference Jacobians whose columns run in parallel ([`fit()`]). A candidate that faults (a joint limit, say) is
//! penalised (its residuals after the fault count 1 rad each), never an abort. Uncertainties
//! come from the Jacobian at the optimum; a parameter whose uncertainty exceeds 5 % of its
//! value (or of its typical size near zero) is reported as not excited by the logs.
//!
//! [`Measurement::replay`] puts the tool's measured, simulated and virtual paths side by side
//! (the prediction error, and the arm's own tracking error it is measured against);
//! [`report::page`] draws them per log; [`study`] asks which parameters matter for a
//! prediction.

mod clock;
mod fit;
mod folds;
mod measurement;
mod param;
pub mod report;
mod residuals;
pub mod study;

pub use fit::{fit, notes, to_toml, Fit, FitEnd, FitOptions, OnProgress, Progress, COST_TOLERANCE};
pub use folds::{choose_groups, cross_validate, Choice, Fold, Trial, AUTO_ORDER};
pub use measurement::{Measurement, Replay, VIRTUAL_TOLERANCE_M};
pub use param::Param;
pub use residuals::Weights;
