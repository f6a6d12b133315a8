//! A joint's elasticity between its rotor and its link (`joint_elasticity_nm_per_rad`): the
//! rotor, which carries the joint's rotor inertia B (moved off the link), drives the link
//! through τ_s = K (θ − q) + D (θ̇ − q̇). The drives' torque, their offset, the gravity
//! compensation (computed, as a real controller does, at the encoders' θ) and the friction act
//! on the rotor, B θ̈ = τ − τ_f(θ̇) − τ_s; the link sees τ_s and the contact. The encoders read
//! the rotor: what the controller measures is θ.

use eda::dynamics::gravity_torques;

use super::SimRobot;

/// The largest ω h a joint's rotor-link oscillation may have in one physics step (ω = √(K/B)):
/// semi-implicit Euler resolves it below 2; half a radian keeps its phase error small.
const MAX_OMEGA_STEP: f64 = 0.5;

/// The rotors' state and the springs between them and the links.
#[derive(Debug)]
pub(super) struct Elastic {
    k: Vec<f64>,
    d: Vec<f64>,
    b: Vec<f64>,
    pub(super) theta: Vec<f64>,
    pub(super) theta_dot: Vec<f64>,
    accel: Vec<f64>,
}

impl Elastic {
    /// The rotors' kinetic energy, ½ Σ B θ̇² (J).
    pub(super) fn rotor_energy(&self) -> f64 {
        0.5 * self
            .b
            .iter()
            .zip(&self.theta_dot)
            .map(|(b, w)| b * w * w)
            .sum::<f64>()
    }

    /// The springs' energy at link angles `q`, ½ Σ K (θ − q)² (J).
    pub(super) fn spring_energy(&self, q: &[f64]) -> f64 {
        0.5 * self
            .k
            .iter()
            .zip(self.theta.iter().zip(q))
            .map(|(k, (t, q))| k * (t - q) * (t - q))
            .sum::<f64>()
    }

    /// Springs `k` and dampers `d` (zero when `None`) on rotors of inertia `b`, for a physics
    /// step of `h` s: refused where a joint has no rotor inertia, or oscillates faster than
    /// the step resolves.
    /// `links` is each link's smallest effective inertia at the start, 1 / (M⁻¹)ᵢᵢ of the
    /// links without their rotors: the spring between a rotor and a light link oscillates at
    /// ω = √(K (1/B + 1/I)).
    pub(super) fn new(
        k: &[f64],
        d: Option<&[f64]>,
        b: Vec<f64>,
        links: &[f64],
        h: f64,
    ) -> eda::Result<Self> {
        let bad = |message: String| eda::Error::InvalidValue {
            what: "sim".into(),
            message,
        };
        for (i, (k, b)) in k.iter().zip(&b).enumerate() {
            if *b <= 0.0 {
                return Err(bad(format!(
                    "joint_elasticity_nm_per_rad[{i}]: joint {} has no rotor inertia to put on the motor side (give joint_armature, or armature = true)",
                    i + 1
                )));
            }
            let omega = (k * (1.0 / b + 1.0 / links[i])).sqrt();
            if omega * h > MAX_OMEGA_STEP {
                return Err(bad(format!(
                    "joint_elasticity_nm_per_rad[{i}] = {k} between a rotor of {b:.4} kg·m² and a link of {:.4} kg·m² oscillates at {omega:.0} rad/s: a physics step of {:.3} ms resolves at most {:.0} rad/s; raise substeps",
                    links[i],
                    h * 1e3,
                    MAX_OMEGA_STEP / h
                )));
            }
        }
        let n = k.len();
        Ok(Self {
            k: k.to_vec(),
            d: d.map_or(vec![0.0; n], <[f64]>::to_vec),
            b,
            theta: vec![0.0; n],
            theta_dot: vec![0.0; n],
            accel: vec![0.0; n],
        })
    }
}

/// Each link's smallest effective inertia at `q`: 1 / (M⁻¹)ᵢᵢ (the other joints free).
pub(super) fn effective_link_inertia(plant: &eda::Model, q: &[f64]) -> eda::Result<Vec<f64>> {
    let mut data = eda::Data::new(plant);
    eda::dynamics::mass_matrix(plant, &mut data, q);
    let inverse = data
        .mass_matrix
        .clone()
        .try_inverse()
        .ok_or_else(|| eda::Error::InvalidValue {
            what: "sim".into(),
            message: "the links' mass matrix without their rotors is singular: a joint moves no mass of its own".into(),
        })?;
    Ok((0..q.len()).map(|i| 1.0 / inverse[(i, i)]).collect())
}

impl SimRobot {
    /// The rotors at `theta`, `theta_dot` (what the encoders read) and the links where the
    /// springs hold them under gravity: q = θ − g(θ)/K (with the compensation on, the springs
    /// carry the links' weight).
    pub(super) fn place_elastic(&mut self, theta: &[f64], theta_dot: &[f64]) {
        let Some(e) = self.elastic.as_mut() else {
            return;
        };
        e.theta.copy_from_slice(theta);
        e.theta_dot.copy_from_slice(theta_dot);
        self.qd.copy_from_slice(theta_dot);
        if self.config.gravity_compensation {
            gravity_torques(&self.compensation, &mut self.compensation_data, theta);
            for i in 0..theta.len() {
                self.q[i] = theta[i] - self.compensation_data.gravity[i] / e.k[i];
            }
        } else {
            self.q.copy_from_slice(theta);
        }
    }

    /// One substep's torques: the rotors' accelerations, and the links' torques (the springs
    /// and the contact) into `tau_total`.
    pub(super) fn elastic_torques(&mut self) {
        let Some(e) = self.elastic.as_mut() else {
            return;
        };
        if self.config.gravity_compensation {
            gravity_torques(&self.compensation, &mut self.compensation_data, &e.theta);
        }
        let (eps, v_s) = (
            self.config.coulomb_velocity_rad_s,
            self.config.stribeck_velocity_rad_s,
        );
        for i in 0..e.theta.len() {
            let w = e.theta_dot[i];
            let mut motor =
                self.drives
                    .less_friction(i, self.drives.tau_applied[i], e.theta[i], w, eps, v_s);
            if self.config.gravity_compensation {
                motor += self.compensation_data.gravity[i];
            }
            let spring = e.k[i] * (e.theta[i] - self.q[i]) + e.d[i] * (w - self.qd[i]);
            e.accel[i] = (motor - spring) / e.b[i];
            self.tau_total[i] = spring + self.contact.tau[i];
        }
    }

    /// The rotors' semi-implicit Euler step.
    pub(super) fn elastic_integrate(&mut self, h: f64) {
        if let Some(e) = self.elastic.as_mut() {
            for i in 0..e.theta.len() {
                e.theta_dot[i] += h * e.accel[i];
                e.theta[i] += h * e.theta_dot[i];
            }
        }
    }
}
