//! The calibration file (`robot.calibration`, written by `eda calibrate`): the simulated arm's
//! fitted parameters as `[environment.sim]` keys, one typed struct that both writes the file
//! and merges it into a task ([`Scene`](crate::Scene)'s [`Environment::calibrate`](eda_task::Environment::calibrate)). A parameter the fit
//! gains is a field here and in [`SimSpec`]; the merge and the file's format follow from the
//! field.

use eda_task::load::{line_col, TaskError};
use serde::{Deserialize, Serialize};

use crate::settings::{Payload, SimSpec};

/// The keys of `[environment.sim]` a calibration file may set; each given replaces the
/// task's own.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibrated {
    /// Per joint, the rotor inertia as a factor of the model's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub armature_scale: Option<Vec<f64>>,
    /// Per joint, the rotor inertia (kg·m²), replacing the model's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_armature: Option<Vec<f64>>,
    /// Per joint, viscous friction (N·m·s/rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_viscous_friction: Option<Vec<f64>>,
    /// Per joint, Coulomb friction (N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_coulomb_friction: Option<Vec<f64>>,
    /// Per joint, Stribeck friction: static friction's excess over Coulomb's at rest (N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_stribeck_friction: Option<Vec<f64>>,
    /// The Stribeck friction's velocity scale (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stribeck_velocity_rad_s: Option<f64>,
    /// Per joint, the Coulomb level's cosine term in the joint's angle (N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_coulomb_friction_cos: Option<Vec<f64>>,
    /// Per joint, the Coulomb level's sine term in the joint's angle (N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_coulomb_friction_sin: Option<Vec<f64>>,
    /// The torque loop's first-order lag (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_lag_s: Option<f64>,
    /// The torque command's pure delay (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_delay_s: Option<f64>,
    /// A payload at the tip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<Payload>,
    /// Per joint, the torque loop's constant offset (N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_torque_offset: Option<Vec<f64>>,
    /// Per joint, the elasticity between rotor and link (N·m/rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_elasticity_nm_per_rad: Option<Vec<f64>>,
}

/// How a fit ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitEnd {
    /// A step no longer lowered the cost by a relative 1e-9, or no step lowered it.
    Converged,
    /// It ran its iterations without converging.
    IterationLimit,
    /// It ran out of its time without converging.
    TimeLimit,
    /// A signal stopped it: the values are the best so far, not converged.
    Interrupted,
}

impl FitEnd {
    /// Its name in the calibration file's `[fit]` table.
    pub fn name(self) -> &'static str {
        match self {
            FitEnd::Converged => "converged",
            FitEnd::IterationLimit => "iteration_limit",
            FitEnd::TimeLimit => "time_limit",
            FitEnd::Interrupted => "interrupted",
        }
    }
}

/// How the fit that wrote a calibration file ended (its `[fit]` table; a hand-written file
/// need not have one).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitRecord {
    /// How it ended: `"converged"`, `"iteration_limit"`, `"time_limit"` or `"interrupted"`.
    pub ended: FitEnd,
    /// Levenberg–Marquardt iterations run.
    pub iterations: usize,
    /// Use the file although its fit did not converge (the user's choice: a file whose fit
    /// did not converge is refused otherwise).
    #[serde(default)]
    pub accept: bool,
    /// What the fitted values made worse than the model's, when the file was written anyway
    /// (`eda calibrate --force`): every run on the file names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forced: Option<String>,
}

impl FitRecord {
    /// What a run on the file should say of it: written with `--force` although worse on
    /// what `forced` names, or used although its fit did not converge (`accept = true`).
    /// `None`: a converged fit written without `--force`.
    pub fn caveat(&self) -> Option<String> {
        let mut said = Vec::new();
        if let Some(worse) = &self.forced {
            said.push(format!(
                "written with --force although worse than the model's values on {worse}"
            ));
        }
        if self.ended != FitEnd::Converged {
            said.push(format!(
                "its fit did not converge (it ended: {}, after {} iterations) and the file is accepted anyway",
                self.ended.name().replace('_', " "),
                self.iterations
            ));
        }
        (!said.is_empty()).then(|| said.join("; "))
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fit: Option<FitRecord>,
    environment: FileEnvironment,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileEnvironment {
    sim: Calibrated,
}

impl Calibrated {
    /// What `sim` sets of the calibrated keys: the per-joint lists and the payload it gives,
    /// the Stribeck velocity with a Stribeck list, a lag or a delay above zero.
    pub fn of(sim: &SimSpec) -> Self {
        Self {
            armature_scale: sim.armature_scale.clone(),
            joint_armature: sim.joint_armature.clone(),
            joint_viscous_friction: sim.joint_viscous_friction.clone(),
            joint_coulomb_friction: sim.joint_coulomb_friction.clone(),
            joint_stribeck_friction: sim.joint_stribeck_friction.clone(),
            stribeck_velocity_rad_s: sim
                .joint_stribeck_friction
                .as_ref()
                .map(|_| sim.stribeck_velocity_rad_s),
            joint_coulomb_friction_cos: sim.joint_coulomb_friction_cos.clone(),
            joint_coulomb_friction_sin: sim.joint_coulomb_friction_sin.clone(),
            torque_lag_s: (sim.torque_lag_s > 0.0).then_some(sim.torque_lag_s),
            torque_delay_s: (sim.torque_delay_s > 0.0).then_some(sim.torque_delay_s),
            payload: sim.payload,
            joint_torque_offset: sim.joint_torque_offset.clone(),
            joint_elasticity_nm_per_rad: sim.joint_elasticity_nm_per_rad.clone(),
        }
    }

    /// The keys this gives (under `[environment.sim]`).
    pub fn keys(&self) -> Vec<String> {
        match toml::Value::try_from(self) {
            Ok(toml::Value::Table(t)) => t.keys().cloned().collect(),
            _ => Vec::new(),
        }
    }

    /// Replace `sim`'s values by every one this gives.
    pub fn apply(self, sim: &mut SimSpec) {
        let Self {
            armature_scale,
            joint_armature,
            joint_viscous_friction,
            joint_coulomb_friction,
            joint_stribeck_friction,
            stribeck_velocity_rad_s,
            joint_coulomb_friction_cos,
            joint_coulomb_friction_sin,
            torque_lag_s,
            torque_delay_s,
            payload,
            joint_torque_offset,
            joint_elasticity_nm_per_rad,
        } = self;
        let replace = |to: &mut Option<Vec<f64>>, v: Option<Vec<f64>>| {
            if v.is_some() {
                *to = v;
            }
        };
        replace(&mut sim.armature_scale, armature_scale);
        replace(&mut sim.joint_armature, joint_armature);
        replace(&mut sim.joint_viscous_friction, joint_viscous_friction);
        replace(&mut sim.joint_coulomb_friction, joint_coulomb_friction);
        replace(&mut sim.joint_stribeck_friction, joint_stribeck_friction);
        replace(
            &mut sim.joint_coulomb_friction_cos,
            joint_coulomb_friction_cos,
        );
        replace(
            &mut sim.joint_coulomb_friction_sin,
            joint_coulomb_friction_sin,
        );
        replace(&mut sim.joint_torque_offset, joint_torque_offset);
        replace(
            &mut sim.joint_elasticity_nm_per_rad,
            joint_elasticity_nm_per_rad,
        );
        sim.stribeck_velocity_rad_s =
            stribeck_velocity_rad_s.unwrap_or(sim.stribeck_velocity_rad_s);
        sim.torque_lag_s = torque_lag_s.unwrap_or(sim.torque_lag_s);
        sim.torque_delay_s = torque_delay_s.unwrap_or(sim.torque_delay_s);
        sim.payload = payload.or(sim.payload);
    }

    /// Parse a calibration file's text (`shown` names the file in errors, with the line
    /// and the key). Refused: a value outside its key's physical range
    /// (the scene's ranges), and a file whose fit did not converge (its `[fit]` table's
    /// `ended`) unless that table says `accept = true`.
    pub fn parse(text: &str, shown: &str) -> Result<Self, TaskError> {
        Self::parse_with_fit(text, shown).map(|(c, _)| c)
    }

    /// [`Calibrated::parse`], with the file's `[fit]` table when it has one.
    pub fn parse_with_fit(text: &str, shown: &str) -> Result<(Self, Option<FitRecord>), TaskError> {
        let file: File = toml::from_str(text).map_err(|e| TaskError::Parse {
            path: shown.to_owned(),
            line: e.span().map_or(1, |s| line_col(text, s.start).0),
            column: 1,
            message: e.message().to_owned(),
        })?;
        let invalid = |key: String, message: String| TaskError::Invalid {
            path: shown.to_owned(),
            key,
            message,
        };
        if let Some(fit) = &file.fit {
            if fit.ended != FitEnd::Converged && !fit.accept {
                return Err(invalid(
                    "fit.ended".into(),
                    format!(
                        "the fit that wrote this file did not converge (it ended: {}, after {} iterations): its values are not a calibration; fit again (more --iterations), or set `accept = true` in its [fit] table to use it anyway",
                        fit.ended.name().replace('_', " "),
                        fit.iterations
                    ),
                ));
            }
        }
        let value = toml::Value::try_from(&file.environment.sim)
            .map_err(|e| invalid("environment.sim".into(), e.to_string()))?;
        match eda_task::ranges::outside_of(crate::keys::RANGES, &value, "environment.sim") {
            Some((key, why)) => Err(invalid(key, why)),
            None => Ok((file.environment.sim, file.fit)),
        }
    }

    /// The file's text: `[fit]` when `fit` is given, and `[environment.sim]` with every key
    /// this gives.
    pub fn to_toml(&self, fit: Option<&FitRecord>) -> String {
        let file = File {
            fit: fit.cloned(),
            environment: FileEnvironment { sim: self.clone() },
        };
        toml::to_string(&file).expect("plain numbers and lists serialise")
    }
}
