//! The plant parameters a fit can vary, by their `[environment.sim]` keys.

use eda_sim::scene::{Payload, SimSpec};

/// Every group `--params` names.
pub const GROUPS: &[&str] = &[
    "armature",
    "armature_all",
    "viscous",
    "viscous_all",
    "coulomb",
    "coulomb_all",
    "stribeck",
    "coulomb_position",
    "payload",
    "payload_com",
    "lag",
    "delay",
    "offset",
    "elasticity_all",
];

/// The mean of a per-joint list, `all` without one.
fn mean(v: &Option<Vec<f64>>, all: f64) -> f64 {
    v.as_ref()
        .filter(|v| !v.is_empty())
        .map_or(all, |v| v.iter().sum::<f64>() / v.len() as f64)
}

/// One fitted parameter of the simulated arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// Joint i's rotor inertia as a factor of the model's.
    Armature(usize),
    /// Joint i's viscous friction (N·m·s/rad).
    Viscous(usize),
    /// Joint i's Coulomb friction (N·m).
    Coulomb(usize),
    /// Joint i's Stribeck friction: static friction's excess over Coulomb at rest (N·m).
    Stribeck(usize),
    /// Joint i's position-dependent Coulomb level: its cosine term in the joint's angle (N·m).
    CoulombCos(usize),
    /// Joint i's position-dependent Coulomb level: its sine term (N·m).
    CoulombSin(usize),
    /// The payload's mass (kg), at the tip frame's origin unless the task's sim gives its place.
    PayloadMass,
    /// The payload's centre of mass along axis 0, 1, 2 of the tip frame (m).
    PayloadCom(usize),
    /// The torque loop's first-order lag (s).
    TorqueLag,
    /// The torque command's pure delay (s).
    TorqueDelay,
    /// Joint i's torque-loop offset (N·m).
    TorqueOffset(usize),
    /// Every joint's compliance between rotor and link (rad/(N·m), 1/K; 0: rigid), tied.
    ComplianceAll,
    /// Every joint's rotor inertia by one factor of the model's (tied).
    ArmatureAll,
    /// Every joint's viscous friction, one value (tied).
    ViscousAll,
    /// Every joint's Coulomb friction, one value (tied).
    CoulombAll,
}

impl Param {
    /// Its name (`armature_scale[2]`, `joint_viscous_friction[0]`, `payload.mass_kg`).
    pub fn name(&self) -> String {
        match self {
            Param::Armature(i) => format!("armature_scale[{i}]"),
            Param::Viscous(i) => format!("joint_viscous_friction[{i}]"),
            Param::Coulomb(i) => format!("joint_coulomb_friction[{i}]"),
            Param::Stribeck(i) => format!("joint_stribeck_friction[{i}]"),
            Param::CoulombCos(i) => format!("joint_coulomb_friction_cos[{i}]"),
            Param::CoulombSin(i) => format!("joint_coulomb_friction_sin[{i}]"),
            Param::PayloadMass => "payload.mass_kg".into(),
            Param::PayloadCom(a) => format!("payload.com_m[{a}]"),
            Param::TorqueLag => "torque_lag_s".into(),
            Param::TorqueDelay => "torque_delay_s".into(),
            Param::TorqueOffset(i) => format!("joint_torque_offset[{i}]"),
            Param::ComplianceAll => "1 / joint_elasticity_nm_per_rad[*]".into(),
            Param::ArmatureAll => "armature_scale[*]".into(),
            Param::ViscousAll => "joint_viscous_friction[*]".into(),
            Param::CoulombAll => "joint_coulomb_friction[*]".into(),
        }
    }

    /// The width of its prior around the task's value, before `--prior-width` scales it: an
    /// iiwa-sized arm's plausible spread, eda's choice (not a datasheet's). Rotor inertia is
    /// uncertain to about half the model's; friction to a few N·m(·s/rad), a tenth of the
    /// wrist's torque; a payload to 2 kg at 5 cm; the drives' lag and delay to 5 ms.
    pub fn prior_sigma(&self) -> f64 {
        match self {
            Param::Armature(_) | Param::ArmatureAll => 0.5,
            Param::Viscous(_) | Param::ViscousAll => 2.0,
            Param::Coulomb(_) | Param::CoulombAll | Param::Stribeck(_) => 2.0,
            // a position-dependent level varies by less than the level itself
            Param::CoulombCos(_) | Param::CoulombSin(_) => 1.0,
            Param::PayloadMass => 2.0,
            Param::PayloadCom(_) => 0.05,
            Param::TorqueLag | Param::TorqueDelay => 5e-3,
            Param::TorqueOffset(_) => 1.0,
            // rigid is the model's; 2e-4 rad/(N·m) is a 5 000 N·m/rad joint
            Param::ComplianceAll => 2e-4,
        }
    }

    /// A size below which the parameter counts as near zero (for steps and the excitation
    /// test).
    pub fn typical(&self) -> f64 {
        match self {
            Param::TorqueLag | Param::TorqueDelay => 1e-3,
            Param::ComplianceAll => 1e-5,
            Param::PayloadCom(_) => 0.01,
            _ => 0.1,
        }
    }

    /// The range searched.
    pub fn bounds(&self) -> (f64, f64) {
        match self {
            Param::Armature(_) | Param::ArmatureAll => (0.05, 10.0),
            Param::Viscous(_)
            | Param::Coulomb(_)
            | Param::Stribeck(_)
            | Param::ViscousAll
            | Param::CoulombAll => (0.0, 100.0),
            Param::CoulombCos(_) | Param::CoulombSin(_) => (-100.0, 100.0),
            Param::PayloadMass => (0.0, 50.0),
            Param::PayloadCom(_) => (-0.5, 0.5),
            Param::TorqueLag | Param::TorqueDelay => (0.0, 0.1),
            Param::TorqueOffset(_) => (-20.0, 20.0),
            Param::ComplianceAll => (0.0, 1e-2),
        }
    }

    /// Its value in `sim` for an arm of n joints.
    pub fn get(&self, sim: &SimSpec) -> f64 {
        let at = |v: &Option<Vec<f64>>, i: usize, all: f64| v.as_ref().map_or(all, |v| v[i]);
        match *self {
            Param::Armature(i) => at(&sim.armature_scale, i, 1.0),
            Param::Viscous(i) => at(&sim.joint_viscous_friction, i, sim.viscous_friction),
            Param::Coulomb(i) => at(&sim.joint_coulomb_friction, i, sim.coulomb_friction),
            Param::Stribeck(i) => at(&sim.joint_stribeck_friction, i, 0.0),
            Param::CoulombCos(i) => at(&sim.joint_coulomb_friction_cos, i, 0.0),
            Param::CoulombSin(i) => at(&sim.joint_coulomb_friction_sin, i, 0.0),
            Param::PayloadMass => sim.payload.map_or(0.0, |p| p.mass_kg),
            Param::PayloadCom(a) => sim.payload.map_or(0.0, |p| p.com_m[a]),
            Param::TorqueLag => sim.torque_lag_s,
            Param::TorqueDelay => sim.torque_delay_s,
            Param::TorqueOffset(i) => at(&sim.joint_torque_offset, i, 0.0),
            Param::ComplianceAll => sim.joint_elasticity_nm_per_rad.as_ref().map_or(0.0, |k| {
                k.iter().map(|k| 1.0 / k).sum::<f64>() / k.len() as f64
            }),
            Param::ArmatureAll => mean(&sim.armature_scale, 1.0),
            Param::ViscousAll => mean(&sim.joint_viscous_friction, sim.viscous_friction),
            Param::CoulombAll => mean(&sim.joint_coulomb_friction, sim.coulomb_friction),
        }
    }

    /// Set it in `sim` for an arm of n joints.
    pub fn set(&self, sim: &mut SimSpec, n: usize, x: f64) {
        let put = |v: &mut Option<Vec<f64>>, i: usize, all: f64| {
            v.get_or_insert_with(|| vec![all; n])[i] = x;
        };
        let payload = sim.payload.unwrap_or(Payload {
            mass_kg: 0.0,
            com_m: [0.0; 3],
        });
        match *self {
            Param::Armature(i) => put(&mut sim.armature_scale, i, 1.0),
            Param::Viscous(i) => put(&mut sim.joint_viscous_friction, i, sim.viscous_friction),
            Param::Coulomb(i) => put(&mut sim.joint_coulomb_friction, i, sim.coulomb_friction),
            Param::Stribeck(i) => put(&mut sim.joint_stribeck_friction, i, 0.0),
            Param::CoulombCos(i) => put(&mut sim.joint_coulomb_friction_cos, i, 0.0),
            Param::CoulombSin(i) => put(&mut sim.joint_coulomb_friction_sin, i, 0.0),
            Param::PayloadMass => {
                sim.payload = Some(Payload {
                    mass_kg: x,
                    ..payload
                })
            }
            Param::PayloadCom(a) => {
                let mut com_m = payload.com_m;
                com_m[a] = x;
                sim.payload = Some(Payload { com_m, ..payload });
            }
            Param::TorqueLag => sim.torque_lag_s = x,
            Param::TorqueDelay => sim.torque_delay_s = x,
            Param::TorqueOffset(i) => put(&mut sim.joint_torque_offset, i, 0.0),
            Param::ComplianceAll => {
                // a compliance under 1e-6 rad/(N·m) (over 1e6 N·m/rad) is a rigid joint
                sim.joint_elasticity_nm_per_rad = (x >= 1e-6).then(|| vec![1.0 / x; n]);
            }
            Param::ArmatureAll => sim.armature_scale = Some(vec![x; n]),
            Param::ViscousAll => sim.joint_viscous_friction = Some(vec![x; n]),
            Param::CoulombAll => sim.joint_coulomb_friction = Some(vec![x; n]),
        }
    }

    /// The value a fit starts from: the task's own, but a lag or a delay at least one control
    /// period (far below a substep the cost is flat: a lag that short is no lag).
    pub fn start(&self, sim: &SimSpec, period_s: f64) -> f64 {
        match self {
            Param::TorqueLag | Param::TorqueDelay => self.get(sim).max(period_s),
            // from a soft 2 500 N·m/rad joint: at rigid the cost is flat in it, and a stiffer
            // start may be more than the physics step resolves
            Param::ComplianceAll => self.get(sim).max(4e-4),
            _ => self.get(sim),
        }
    }

    /// The parameters of every group in `names` ([`Param::group`]; names it does not know
    /// give none: these come from [`GROUPS`] or [`crate::AUTO_ORDER`]).
    pub fn groups(names: &[&str], n: usize) -> Vec<Param> {
        names
            .iter()
            .flat_map(|g| Param::group(g, n).unwrap_or_default())
            .collect()
    }

    /// Refuse a group named twice in `names` (it would fit one parameter twice: a degenerate
    /// problem).
    pub fn once_each(names: &[String]) -> Result<(), String> {
        let given = |g: &str| names.iter().any(|h| h.trim() == g);
        for base in ["armature", "viscous", "coulomb"] {
            let tied = format!("{base}_all");
            if given(base) && given(&tied) {
                return Err(format!(
                    "`{base}` and `{tied}` fit the same joints twice; give one of them"
                ));
            }
        }
        for (k, g) in names.iter().enumerate() {
            if names[..k].iter().any(|h| h.trim() == g.trim()) {
                return Err(format!(
                    "`{}` is given twice; give each group once",
                    g.trim()
                ));
            }
        }
        Ok(())
    }

    /// The parameters of a group: `armature`, `viscous`, `coulomb`, `stribeck` (one per
    /// joint), `coulomb_position` (the Coulomb level's cosine and sine terms in the joint's
    /// angle, two per joint: all cosines, then all sines), `armature_all`, `viscous_all`, `coulomb_all` (one for every joint), `payload`
    /// (its mass), `payload_com` (its centre of mass, three), `lag`, `delay`, `offset` (the
    /// torque loop's constant offset, one per joint), `elasticity_all` (one compliance
    /// between rotor and link for every joint).
    pub fn group(name: &str, n: usize) -> Result<Vec<Param>, String> {
        Ok(match name {
            "armature" => (0..n).map(Param::Armature).collect(),
            "viscous" => (0..n).map(Param::Viscous).collect(),
            "coulomb" => (0..n).map(Param::Coulomb).collect(),
            "stribeck" => (0..n).map(Param::Stribeck).collect(),
            "coulomb_position" => (0..n)
                .map(Param::CoulombCos)
                .chain((0..n).map(Param::CoulombSin))
                .collect(),
            "payload" => vec![Param::PayloadMass],
            "payload_com" => (0..3).map(Param::PayloadCom).collect(),
            "lag" => vec![Param::TorqueLag],
            "delay" => vec![Param::TorqueDelay],
            "armature_all" => vec![Param::ArmatureAll],
            "viscous_all" => vec![Param::ViscousAll],
            "coulomb_all" => vec![Param::CoulombAll],
            "offset" => (0..n).map(Param::TorqueOffset).collect(),
            "elasticity_all" => vec![Param::ComplianceAll],
            other => return Err(format!("'{other}' is not one of {}", GROUPS.join(", "))),
        })
    }
}
