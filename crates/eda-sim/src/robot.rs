use crate::scene::{CanvasConfig, SimSpec, Table, Tool};
use eda::dynamics::{
    forward_dynamics_after_kinematics, gravity_torques, kinetic_energy, potential_energy,
};
use eda::kinematics::{forward_kinematics, frame_jacobian, frame_pose, frame_velocity};
use eda::log::{Axis, Quantity};
use eda::model::RigidInertia;
use eda::robot::{Fault, Robot, RobotState};
use eda::{Data, FrameId, Jacobian, Model};
use nalgebra::Vector3;

use crate::canvas::Canvas;

mod drives;
use drives::Drives;
mod elastic;
use crate::contact::table_force;

/// How the simulated robot behaves: the control period, the table, and the task file's
/// simulator settings ([`SimSpec`]: friction, noise, substeps, servo; read through `Deref`).
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Control period (s): torque is held constant (zero-order hold) over it.
    pub period_s: f64,
    /// The table, if any.
    pub table: Option<Table>,
    /// The task file's `[environment.sim]` settings.
    pub spec: SimSpec,
}

impl std::ops::Deref for SimConfig {
    type Target = SimSpec;
    fn deref(&self) -> &SimSpec {
        &self.spec
    }
}

impl Default for SimConfig {
    /// 1 ms, no table, the default settings.
    fn default() -> Self {
        Self {
            period_s: 0.001,
            table: None,
            spec: SimSpec::default(),
        }
    }
}

impl SimConfig {
    /// A period of `period_s` with the default settings and no table.
    pub fn with_period(period_s: f64) -> Self {
        Self {
            period_s,
            ..Default::default()
        }
    }

    /// Check the values: a positive period, the settings' and the table's own.
    pub fn validate(&self) -> eda::Result<()> {
        crate::scene::check_value("sim", "period_s", self.period_s, false)?;
        self.spec.validate()?;
        if let Some(t) = &self.table {
            t.validate()?;
        }
        Ok(())
    }
}

/// The simulator's per-tick signals: the table's force on the tool and whether it touches.
const SIGNALS: [Quantity; 4] = [
    Quantity::ContactForce(Axis::X),
    Quantity::ContactForce(Axis::Y),
    Quantity::ContactForce(Axis::Z),
    Quantity::Contact,
];

/// A simulated torque-controlled arm with a table and a tool.
#[derive(Debug)]
pub struct SimRobot {
    plant: Model,
    compensation: Model,
    plant_data: Data,
    compensation_data: Data,
    /// The plant's gravity and the built-in compensation cancel exactly (no payload mismatch):
    /// both are left out, which is the same dynamics for less work.
    gravity_cancels: bool,
    config: SimConfig,
    q: Vec<f64>,
    qd: Vec<f64>,
    /// The time (s): `time_base_s + ticks · period`, exact at every tick (a sum of periods
    /// drifts: 2.4999999999998357 s after 2 500 ms).
    time_s: f64,
    time_base_s: f64,
    ticks: u64,
    /// The sum of the joint torques over a substep.
    tau_total: Vec<f64>,
    /// What the drives do with commands: friction, the torque loop's delay and lag, the
    /// position servo's last command.
    drives: Drives,
    /// The tool, and the table's push on it.
    contact: ToolContact,
    /// The canvas on the table, when there is one.
    canvas: Option<Canvas>,
    /// The per-tick signals and the sensor noise's generator.
    sensors: Sensors,
    /// The rotors and their springs, when the joints are elastic (the rotors' inertia then off
    /// the links).
    elastic: Option<elastic::Elastic>,
    /// The q at which `plant_data`'s poses were last computed (NaN: none): the canvas computes
    /// them at the end of a period, and the next substep, at the same q, reuses them.
    kinematics_q: Vec<f64>,
}

/// The tool on its frame and the table's push on it over the last substep.
#[derive(Debug)]
struct ToolContact {
    frame: Option<FrameId>,
    tool: Tool,
    /// The tool's contact points in its frame.
    points: Vec<Vector3<f64>>,
    jacobian: Jacobian,
    /// The contact force and moment on the tool (world).
    force: Vector3<f64>,
    moment: Vector3<f64>,
    /// Their joint torques.
    tau: Vec<f64>,
}

/// The per-tick signals (the contact force and whether the tool touches) and the state of
/// the joint sensors' noise.
#[derive(Debug)]
struct Sensors {
    signals: [f64; 4],
    rng: u64,
}

impl SimRobot {
    /// A robot of `model` at rest at `q0`, with `tool` on `tool_frame` (tool frames must exist
    /// in the model).
    pub fn new(model: Model, q0: &[f64], config: SimConfig) -> eda::Result<Self> {
        model.check_vector("initial q", q0)?;
        config.validate()?;
        let n = model.dof();
        config.spec.check_joints(n)?;
        let mut plant = model.clone();
        let per_joint = |v: &Option<Vec<f64>>, all: f64| v.clone().unwrap_or_else(|| vec![all; n]);
        let viscous = per_joint(&config.joint_viscous_friction, config.viscous_friction);
        let coulomb = per_joint(&config.joint_coulomb_friction, config.coulomb_friction);
        let stribeck = config.joint_stribeck_friction.clone();
        let coulomb_position = (config.joint_coulomb_friction_cos.is_some()
            || config.joint_coulomb_friction_sin.is_some())
        .then(|| {
            let a = per_joint(&config.joint_coulomb_friction_cos, 0.0);
            let b = per_joint(&config.joint_coulomb_friction_sin, 0.0);
            a.into_iter().zip(b).map(|(a, b)| [a, b]).collect()
        });
        let offset = config.joint_torque_offset.clone();
        let scale = per_joint(&config.armature_scale, 1.0);
        let own: Vec<f64> = plant.joints().iter().map(|j| j.armature).collect();
        let base = config.joint_armature.clone().unwrap_or(own);
        let delay_slots = drives::delay_slots(config.torque_delay_s, config.period_s);
        let armature: Vec<f64> = base.iter().zip(&scale).map(|(a, s)| a * s).collect();
        // elastic joints: the rotors' inertia is on the motor side, not the link's
        let elastic = match &config.joint_elasticity_nm_per_rad {
            Some(k) => {
                let h = config.period_s / config.substeps as f64;
                let d = config.joint_elasticity_damping_nms_per_rad.as_deref();
                plant.set_armature(&vec![0.0; n])?;
                let links = elastic::effective_link_inertia(&plant, q0)?;
                Some(elastic::Elastic::new(k, d, armature, &links, h)?)
            }
            None => {
                plant.set_armature(&armature)?;
                None
            }
        };
        if let Some(p) = config.payload {
            let point = eda::model::RigidInertia::from_com(
                p.mass_kg,
                Vector3::from(p.com_m),
                nalgebra::Matrix3::zeros(),
            );
            plant.add_payload(plant.tip(), point)?;
        }
        // an unmodelled payload's weight is not compensated: then gravity acts on the plant
        // (on elastic joints the springs carry the links' weight: it deflects them)
        let gravity_cancels =
            config.gravity_compensation && config.payload.is_none() && elastic.is_none();
        if gravity_cancels {
            plant.gravity = Vector3::zeros();
        }
        let mut robot = Self {
            plant_data: Data::new(&plant),
            compensation_data: Data::new(&model),
            plant,
            compensation: model,
            gravity_cancels,
            q: q0.to_vec(),
            qd: vec![0.0; n],
            time_s: 0.0,
            time_base_s: 0.0,
            ticks: 0,
            tau_total: vec![0.0; n],
            drives: Drives {
                viscous,
                coulomb,
                offset,
                stribeck,
                coulomb_position,
                tau_command: vec![0.0; n],
                tau_applied: vec![0.0; n],
                delay_ring: vec![0.0; delay_slots * n],
                delay_slots,
                commands: 0,
                tau_delayed: vec![0.0; n],
                q_cmd_prev: None,
            },
            contact: ToolContact {
                frame: None,
                tool: Tool::None,
                points: Vec::new(),
                jacobian: Jacobian::zeros(n),
                force: Vector3::zeros(),
                moment: Vector3::zeros(),
                tau: vec![0.0; n],
            },
            canvas: None,
            sensors: Sensors {
                signals: [0.0; 4],
                rng: config.seed,
            },
            kinematics_q: vec![f64::NAN; n],
            elastic,
            config,
        };
        robot.place_elastic(q0, &vec![0.0; n]);
        Ok(robot)
    }

    /// Put `tool` on `frame` (a pen, an eraser; swapped between phases). Its values are the
    /// caller's to check ([`Tool::validate`]; the task runner does).
    pub fn set_tool(&mut self, frame: FrameId, tool: Tool) {
        self.contact.points = tool.points();
        self.contact.tool = tool;
        self.contact.frame = Some(frame);
    }

    /// Lay a canvas on the table.
    pub fn set_canvas(&mut self, config: CanvasConfig) -> eda::Result<()> {
        self.canvas = Some(Canvas::new(config)?);
        Ok(())
    }

    /// The canvas, if any.
    pub fn canvas(&self) -> Option<&Canvas> {
        self.canvas.as_ref()
    }

    /// A payload on `frame` that the built-in gravity compensation does not know about (to
    /// study model error).
    pub fn add_unmodelled_payload(
        &mut self,
        frame: FrameId,
        payload: RigidInertia,
    ) -> eda::Result<()> {
        self.plant.add_payload(frame, payload)?;
        self.kinematics_q.fill(f64::NAN);
        if self.gravity_cancels {
            self.gravity_cancels = false;
            self.plant.gravity = self.compensation.gravity;
        }
        Ok(())
    }

    /// The true joint positions (rad), without sensor noise, as the encoders read them (on
    /// elastic joints the rotors').
    pub fn q(&self) -> &[f64] {
        self.elastic.as_ref().map_or(&self.q, |e| &e.theta)
    }

    /// The true joint velocities (rad/s), as [`SimRobot::q`].
    pub fn qd(&self) -> &[f64] {
        self.elastic.as_ref().map_or(&self.qd, |e| &e.theta_dot)
    }

    /// Set the state (rad, rad/s) as the encoders read it (on elastic joints the links where
    /// the springs hold them).
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) {
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        self.place_elastic(q, qd);
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The contact force of the table on the tool at the last substep (N, world).
    pub fn contact_force(&self) -> Vector3<f64> {
        self.contact.force
    }

    /// The plant model.
    pub fn model(&self) -> &Model {
        &self.plant
    }

    /// Kinetic energy of the arm (J), rotors included (on elastic joints, the rotors'
    /// ½ B θ̇² beside the links').
    pub fn kinetic_energy(&mut self) -> f64 {
        let links = kinetic_energy(&self.plant, &mut self.plant_data, &self.q, &self.qd);
        links + self.elastic.as_ref().map_or(0.0, |e| e.rotor_energy())
    }

    /// The arm's mechanical energy (J): its kinetic energy, the springs' ½ K (θ − q)² on
    /// elastic joints, and the potential of the gravity the simulated links feel (none where
    /// the built-in compensation cancels it). Only the drives, friction, dampers and contact
    /// change it.
    pub fn mechanical_energy(&mut self) -> f64 {
        let springs = self
            .elastic
            .as_ref()
            .map_or(0.0, |e| e.spring_energy(&self.q));
        let gravity = potential_energy(&self.plant, &mut self.plant_data, &self.q);
        self.kinetic_energy() + springs + gravity
    }

    fn noise(&mut self) -> f64 {
        // SplitMix64 → two uniforms → Box–Muller
        let mut next = || {
            self.sensors.rng = self.sensors.rng.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.sensors.rng;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let (u1, u2) = (next().max(1e-300), next());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// Contact wrench on the tool and its joint torques J_pᵀ f + J_rᵀ m into `tau_contact`.
    fn table_contact(&mut self) {
        self.contact.tau.fill(0.0);
        self.contact.force = Vector3::zeros();
        self.contact.moment = Vector3::zeros();
        let (Some(table), Some(frame)) = (self.config.table, self.contact.frame) else {
            return;
        };
        if self.contact.points.is_empty() {
            return;
        }
        let x = frame_pose(&self.plant, &self.plant_data, frame);
        // above the table no point feels a force: the Jacobian is not needed
        if self
            .contact
            .points
            .iter()
            .all(|pt| (x.translation + x.rotation * pt).z >= table.height_m)
        {
            return;
        }
        frame_jacobian(
            &self.plant,
            &self.plant_data,
            frame,
            &mut self.contact.jacobian,
        );
        let twist = frame_velocity(&self.contact.jacobian, &self.qd);
        let (v, w) = (twist.linear, twist.angular);
        // the table's stiffness and damping are per tool: a pad's points share them
        let share = 1.0 / self.contact.points.len() as f64;
        let (mut f, mut m) = (Vector3::zeros(), Vector3::zeros());
        for pt in &self.contact.points {
            let r = x.rotation * pt;
            let p = x.translation + r;
            let force = table_force(&table, &p, &(v + w.cross(&r))) * share;
            f += force;
            m += r.cross(&force);
        }
        if f == Vector3::zeros() {
            return;
        }
        for j in 0..self.q.len() {
            self.contact.tau[j] = self.contact.jacobian.fixed_view::<3, 1>(0, j).dot(&f)
                + self.contact.jacobian.fixed_view::<3, 1>(3, j).dot(&m);
        }
        self.contact.force = f;
        self.contact.moment = m;
    }

    /// The plant's poses at the current q, computed unless they already are.
    fn kinematics(&mut self) {
        if self.kinematics_q != self.q {
            forward_kinematics(&self.plant, &mut self.plant_data, &self.q);
            self.kinematics_q.copy_from_slice(&self.q);
        }
    }

    /// Advance one physics substep of length h with the held command.
    fn substep(&mut self, h: f64) {
        let n = self.q.len();
        self.kinematics();
        self.table_contact();
        if self.config.gravity_compensation && !self.gravity_cancels && self.elastic.is_none() {
            gravity_torques(&self.compensation, &mut self.compensation_data, &self.q);
        }
        let eps = self.config.coulomb_velocity_rad_s;
        // the drives' delay, then their first-order lag, exact over the substep (neither: the
        // command at once)
        let command = if self.drives.delay_slots > 0 {
            &self.drives.tau_delayed
        } else {
            &self.drives.tau_command
        };
        let lag = self.config.torque_lag_s;
        if lag > 0.0 {
            let follow = 1.0 - (-h / lag).exp();
            for i in 0..n {
                self.drives.tau_applied[i] += follow * (command[i] - self.drives.tau_applied[i]);
            }
        } else {
            self.drives.tau_applied.copy_from_slice(command);
        }
        if self.elastic.is_some() {
            self.elastic_torques();
        } else {
            let v_s = self.config.stribeck_velocity_rad_s;
            for i in 0..n {
                let start = self.drives.tau_applied[i] + self.contact.tau[i];
                let mut t = self
                    .drives
                    .less_friction(i, start, self.q[i], self.qd[i], eps, v_s);
                if self.config.gravity_compensation && !self.gravity_cancels {
                    t += self.compensation_data.gravity[i];
                }
                self.tau_total[i] = t;
            }
        }
        // the kinematics at q are the ones computed above for the contact
        forward_dynamics_after_kinematics(
            &self.plant,
            &mut self.plant_data,
            &self.qd,
            &self.tau_total,
        );
        for i in 0..n {
            self.qd[i] += h * self.plant_data.ddq[i];
            self.q[i] += h * self.qd[i];
        }
        self.elastic_integrate(h);
    }

    fn update_canvas(&mut self) {
        let (true, Some(frame)) = (self.canvas.is_some(), self.contact.frame) else {
            return;
        };
        self.kinematics();
        let x = frame_pose(&self.plant, &self.plant_data, frame);
        let Some(canvas) = self.canvas.as_mut() else {
            return;
        };
        let fz = self.contact.force.z;
        match self.contact.tool {
            Tool::Pen => canvas.pen(&x.translation, fz),
            Tool::Eraser {
                length_m, width_m, ..
            } => {
                let axis: Vector3<f64> = x.rotation.matrix().column(0).into_owned();
                canvas.erase(&x.translation, &axis, length_m, width_m, fz)
            }
            Tool::None => {}
        }
    }
}

impl Robot for SimRobot {
    fn dof(&self) -> usize {
        self.q.len()
    }

    fn period_s(&self) -> f64 {
        self.config.period_s
    }

    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault> {
        state.time_s = self.time_s;
        state.has_velocity = false;
        for i in 0..self.q.len() {
            let noise = if self.config.q_noise_rad > 0.0 {
                self.config.q_noise_rad * self.noise()
            } else {
                0.0
            };
            state.q[i] = self.q()[i] + noise;
            state.qd[i] = 0.0;
            state.tau_measured[i] = self.drives.tau_applied[i];
            state.tau_external[i] = self.contact.tau[i];
        }
        Ok(())
    }

    fn command(&mut self, tau: &[f64]) -> Result<(), Fault> {
        for (i, t) in tau.iter().enumerate() {
            self.drives.tau_command[i] = self.limit(i, *t);
        }
        let n = self.q.len();
        if self.drives.delay_slots > 0 {
            let slot = (self.drives.commands % self.drives.delay_slots as u64) as usize;
            self.drives.delay_ring[slot * n..(slot + 1) * n]
                .copy_from_slice(&self.drives.tau_command);
        }
        let steps = self.config.substeps;
        let h = self.config.period_s / steps as f64;
        for s in 0..steps {
            if self.drives.delay_slots > 0 {
                self.delayed_command(s, steps);
            }
            self.substep(h);
        }
        self.drives.commands += 1;
        self.finish_period()
    }
    fn signal_quantities(&self) -> &[Quantity] {
        &SIGNALS
    }

    fn signals(&self) -> &[f64] {
        &self.sensors.signals
    }

    /// The plant's poses at the q they were computed at (the end of every period, for the next
    /// substep's contact and dynamics): the controller's kinematics when it reads that q (no
    /// noise, rigid joints; the run loop compares).
    fn body_poses(&self) -> Option<eda::robot::BodyPoses<'_>> {
        Some(eda::robot::BodyPoses {
            model: &self.plant,
            q: &self.kinematics_q,
            poses: &self.plant_data.body_pose,
        })
    }
}

impl SimRobot {
    fn limit(&self, joint: usize, tau: f64) -> f64 {
        let e = self.plant.joints()[joint].effort_limit;
        if self.config.torque_limits {
            tau.clamp(-e, e)
        } else {
            tau
        }
    }

    /// After a period's substeps: time, canvas, signals, and the finiteness check.
    fn finish_period(&mut self) -> Result<(), Fault> {
        self.ticks += 1;
        self.time_s = self.time_base_s + self.ticks as f64 * self.config.period_s;
        // the next substep's kinematics now, for the controller to share (`body_poses`)
        self.kinematics();
        self.update_canvas();
        let f = self.contact.force;
        self.sensors.signals = [f.x, f.y, f.z, if f.z > 0.0 { 1.0 } else { 0.0 }];
        if self.q.iter().chain(&self.qd).any(|x| !x.is_finite()) {
            return Err(Fault::NonFinite {
                joint: self.q.iter().position(|x| !x.is_finite()).unwrap_or(0),
            });
        }
        Ok(())
    }
}
