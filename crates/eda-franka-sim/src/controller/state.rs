//! The robot state the simulated Franka controller sends every millisecond, built from the
//! simulator's state (FCI's wire struct, single precision).

use super::*;

impl Controller<'_> {
    /// This cycle's robot state, from the simulator's state now.
    pub(super) fn state_message(&mut self) -> WireState {
        let _ = self.sim.read(&mut self.state);
        self.sim.drive_torque(&mut self.tau_drive);
        let model = self.sim.model();
        let mut q = [0.0; N];
        q.copy_from_slice(self.sim.q());
        let mut dq = [0.0; N];
        dq.copy_from_slice(self.sim.qd());
        forward_kinematics(model, &mut self.data, &q);
        let flange = frame_pose(model, &self.data, self.flange);
        let mut o_t_f = Matrix4::identity();
        o_t_f
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(flange.rotation.matrix());
        o_t_f
            .fixed_view_mut::<3, 1>(0, 3)
            .copy_from(&flange.translation);
        let f_t_ee = Matrix4::from_column_slice(&self.ne_t_ee);
        let o_t_ee = o_t_f * f_t_ee;
        let mut tau_j = [0.0; N];
        tau_j.copy_from_slice(&self.tau_drive);
        let dtau_j: [f64; N] = std::array::from_fn(|i| (tau_j[i] - self.tau_j_before[i]) / DT);
        self.tau_j_before = tau_j;
        let g = model.gravity;
        let mut s = WireState::new_zeroed();
        s.message_id = U64::new(self.message_id);
        s.O_T_EE = f32s(o_t_ee.as_slice());
        s.O_T_EE_d = s.O_T_EE;
        s.O_T_EE_c = s.O_T_EE;
        s.F_T_EE = f32s(f_t_ee.as_slice());
        s.F_T_NE = f32s(&IDENTITY);
        s.NE_T_EE = f32s(&self.ne_t_ee);
        s.EE_T_K = f32s(&self.ee_t_k);
        s.elbow = f32s(&[q[2], q[3].signum()]);
        s.elbow_d = s.elbow;
        s.elbow_c = s.elbow;
        s.tau_J = f32s(&tau_j);
        s.tau_J_d = f32s(&self.tau);
        s.dtau_J = f32s(&dtau_j);
        s.q = f32s(&q);
        s.q_d = s.q;
        s.dq = f32s(&dq);
        s.dq_d = s.dq;
        s.theta = s.q;
        s.dtheta = s.dq;
        s.tau_ext_hat_filtered = f32s(&self.state.tau_external);
        let contact: [f64; N] = std::array::from_fn(|i| {
            f64::from(u8::from(
                self.state.tau_external[i].abs() > self.collision_nm[i],
            ))
        });
        s.joint_contact = f32s(&contact);
        s.joint_collision = s.joint_contact;
        s.O_ddP_O = f32s(&[g.x, g.y, g.z]);
        let moving = matches!(self.mode, Mode::Move(_));
        s.motion_generator_mode = if moving {
            MotionGeneratorMode::None
        } else {
            MotionGeneratorMode::Idle
        }
        .to_u8();
        s.controller_mode = if moving {
            ControllerMode::ExternalController
        } else {
            ControllerMode::JointImpedance
        }
        .to_u8();
        s.robot_mode = match self.mode {
            Mode::Idle => RobotMode::Idle,
            Mode::Move(_) => RobotMode::Move,
            Mode::Reflex => RobotMode::Reflex,
        }
        .to_u8();
        s.errors = self.errors.map(u8::from);
        s.reflex_reason = self.reflex_reason.map(u8::from);
        let answered = self.window.iter().filter(|a| **a).count();
        s.control_command_success_rate = F32::new(if self.window.is_empty() {
            0.0
        } else {
            answered as f32 / self.window.len() as f32
        });
        s
    }
}

/// `v` as the wire's little-endian f32s (FCI's state is single precision).
fn f32s<const K: usize>(v: &[f64]) -> [F32; K] {
    std::array::from_fn(|i| F32::new(v[i] as f32))
}
