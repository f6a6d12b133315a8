//! The robot side of FCI around eda's simulator (the policy is in the crate's documentation).

use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::time::{Duration, Instant};

use eda::kinematics::{forward_kinematics, frame_pose};
use eda::model::Data;
use eda::robot::{Robot, RobotState};
use eda_sim::robot_side::{broken_joint_limit, PhaseFollower, PhaseLink, StateLimit};
use eda_sim::SimRobot;
use franka::wire::robot::{
    Command, ConnectRequest, ConnectResponse, ConnectStatus, ControllerMode, MotionGeneratorMode,
    MoveControllerMode, MoveMotionGeneratorMode, MoveRequest, RobotCommand, RobotMode,
    RobotState as WireState, SetCollisionBehaviorRequest, SetEEToKRequest, SetNEToEERequest,
};
use franka::wire::{HeaderLayout, ROBOT_HEADER_LEN, ROBOT_VERSION};
use franka::{MoveStatus, ERROR_NAMES};
use nalgebra::Matrix4;
use zerocopy::little_endian::{F32, U64};
use zerocopy::{FromBytes, FromZeros, IntoBytes};

mod reflexes;
mod state;

use crate::config::{
    SimFciConfig, SimFciReport, DEFAULT_COLLISION_NM, LOST_COMMANDS_IN_A_ROW, MAX_TORQUE_RATE_NM_S,
};

/// FCI's arms have seven joints.
const N: usize = 7;
/// The controller's cycle (s).
const DT: f64 = 1e-3;
/// The largest TCP message accepted (bytes; FCI's requests are a few hundred).
const MAX_REQUEST: usize = 64 * 1024;
/// An identity 4×4, column-major.
const IDENTITY: [f64; 16] = [
    1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];

/// Serve FCI with `sim` on `config.bind` (blocking; run it in a thread).
pub fn serve(sim: SimRobot, config: &SimFciConfig) -> std::io::Result<SimFciReport> {
    serve_linked(TcpListener::bind(config.bind)?, sim, config, None)
}

/// [`serve`] on a bound `listener` (its port known to the caller), following a client's task
/// phases through `link`.
pub fn serve_linked(
    listener: TcpListener,
    sim: SimRobot,
    config: &SimFciConfig,
    link: Option<PhaseLink>,
) -> std::io::Result<SimFciReport> {
    if sim.dof() != N {
        return Err(std::io::Error::new(
            ErrorKind::InvalidInput,
            format!(
                "the simulated arm has {} joints: FCI serves 7-joint arms",
                sim.dof()
            ),
        ));
    }
    listener.set_nonblocking(true)?;
    let mut c = Controller::new(sim, config, link);
    let waiting = Instant::now();
    loop {
        if config.sessions.is_some_and(|k| c.report.sessions >= k) || config.stop.is_set() {
            break;
        }
        match listener.accept() {
            Ok((stream, _)) => {
                c.report.sessions += 1;
                c.session(stream)?;
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                if config
                    .accept_timeout
                    .is_some_and(|t| c.report.sessions == 0 && waiting.elapsed() > t)
                {
                    c.report.ended = "no client connected".into();
                    break;
                }
                // an idle controller holds the arm; a client connects within a few ms
                std::thread::sleep(Duration::from_millis(2));
            }
            Err(e) => return Err(e),
        }
    }
    c.report.final_q = c.sim.q().to_vec();
    let Controller {
        sim,
        follower,
        mut report,
        ..
    } = c;
    report.ink_after_phase = follower.finish(&sim);
    Ok(report)
}

/// What the robot is doing.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Idle,
    /// A torque-control motion, started by the Move command with this id.
    Move(u32),
    /// Stopped by a reflex, until an error recovery.
    Reflex,
}

/// The controller's state across connections.
struct Controller<'a> {
    sim: SimRobot,
    config: &'a SimFciConfig,
    follower: PhaseFollower,
    report: SimFciReport,
    mode: Mode,
    errors: [bool; ERROR_NAMES.len()],
    reflex_reason: [bool; ERROR_NAMES.len()],
    /// The torque in force (N·m, without gravity).
    tau: [f64; N],
    lost_in_a_row: u32,
    /// Whether each of the last 100 cycles of the motion got its command.
    window: VecDeque<bool>,
    motion_cycle: u64,
    message_id: u64,
    collision_nm: [f64; N],
    ne_t_ee: [f64; 16],
    ee_t_k: [f64; 16],
    data: Data,
    /// Franka's flange (`link8` when the model has it, else the model's tip).
    flange: eda::model::FrameId,
    state: RobotState,
    tau_drive: Vec<f64>,
    tau_j_before: [f64; N],
    stream: Option<TcpStream>,
    inbox: Vec<u8>,
    datagram: Vec<u8>,
}

impl<'a> Controller<'a> {
    fn new(sim: SimRobot, config: &'a SimFciConfig, link: Option<PhaseLink>) -> Self {
        Self {
            data: Data::new(sim.model()),
            flange: sim
                .model()
                .frame_id("link8")
                .unwrap_or_else(|_| sim.model().tip()),
            state: RobotState::new(N),
            tau_drive: vec![0.0; N],
            follower: PhaseFollower::new(link),
            sim,
            config,
            report: SimFciReport::default(),
            mode: Mode::Idle,
            errors: [false; ERROR_NAMES.len()],
            reflex_reason: [false; ERROR_NAMES.len()],
            tau: [0.0; N],
            lost_in_a_row: 0,
            window: VecDeque::with_capacity(101),
            motion_cycle: 0,
            message_id: 0,
            collision_nm: DEFAULT_COLLISION_NM,
            ne_t_ee: IDENTITY,
            ee_t_k: IDENTITY,
            tau_j_before: [0.0; N],
            stream: None,
            inbox: Vec::new(),
            datagram: vec![0u8; 2048],
        }
    }

    /// One client connection: commands over TCP, and from its Connect on a state every
    /// millisecond over UDP, until it closes (or the stop flag).
    fn session(&mut self, stream: TcpStream) -> std::io::Result<()> {
        stream.set_nodelay(true)?;
        stream.set_nonblocking(true)?;
        let udp = UdpSocket::bind(SocketAddr::new(stream.local_addr()?.ip(), 0))?;
        let peer = stream.peer_addr()?.ip();
        self.stream = Some(stream);
        self.inbox.clear();
        let mut target: Option<SocketAddr> = None;
        let period = Duration::from_secs_f64(DT);
        let start = Instant::now();
        let mut cycle: u32 = 0;
        loop {
            if let Some(why) = self.poll_commands(peer, &mut target)? {
                self.report.ended = why;
                break;
            }
            if self.config.stop.is_set() {
                self.report.ended = "stopped by a signal".into();
                break;
            }
            let cycle_start = start + period * cycle;
            if let Some(to) = target {
                self.message_id += 1;
                let state = self.state_message();
                // a client that went away is noticed on TCP
                let _ = udp.send_to(state.as_bytes(), to);
                match self.mode {
                    Mode::Move(_) => {
                        let reply_by = cycle_start + period.mul_f64(0.9);
                        let command = self.await_command(&udp, reply_by)?;
                        self.motion_step(command);
                    }
                    Mode::Idle | Mode::Reflex => self.hold(),
                }
            }
            self.follower.follow(&mut self.sim);
            cycle += 1;
            let next = start + period * cycle;
            let now = Instant::now();
            if now < next {
                std::thread::sleep(next - now);
            }
        }
        if let Mode::Move(_) = self.mode {
            self.report
                .ended
                .push_str(" during a motion: the robot braked and stands");
            self.mode = Mode::Idle;
            self.hold();
        }
        self.stream = None;
        Ok(())
    }

    /// Read what came over TCP and answer each complete request; why the connection ended,
    /// when it did.
    fn poll_commands(
        &mut self,
        peer: std::net::IpAddr,
        target: &mut Option<SocketAddr>,
    ) -> std::io::Result<Option<String>> {
        let Some(stream) = self.stream.as_mut() else {
            return Ok(Some("no connection".into()));
        };
        let mut chunk = [0u8; 4096];
        loop {
            match stream.read(&mut chunk) {
                Ok(0) => return Ok(Some("the client closed the connection".into())),
                Ok(k) => {
                    if self.inbox.len() + k > MAX_REQUEST {
                        return Ok(Some(format!(
                            "the client sent more than {MAX_REQUEST} bytes without a complete request"
                        )));
                    }
                    self.inbox.extend_from_slice(&chunk[..k]);
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) => return Ok(Some(format!("the connection failed: {e}"))),
            }
        }
        while let Some((command, id, size)) = HeaderLayout::Robot.decode_header(&self.inbox) {
            let size = size as usize;
            if !(ROBOT_HEADER_LEN..=MAX_REQUEST).contains(&size) {
                return Ok(Some(format!(
                    "the client sent a request of {size} bytes: not FCI"
                )));
            }
            if self.inbox.len() < size {
                break;
            }
            let payload: Vec<u8> = self.inbox[ROBOT_HEADER_LEN..size].to_vec();
            self.inbox.drain(..size);
            if let Some(why) = self.answer(command, id, &payload, peer, target)? {
                return Ok(Some(why));
            }
        }
        Ok(None)
    }

    /// Send a response to request `id` of `command`.
    fn respond(&mut self, command: u32, id: u32, payload: &[u8]) -> std::io::Result<()> {
        let mut message = HeaderLayout::Robot.encode_header(command, id, payload.len());
        message.extend_from_slice(payload);
        if let Some(stream) = self.stream.as_mut() {
            stream.set_nonblocking(false)?;
            let sent = stream.write_all(&message);
            stream.set_nonblocking(true)?;
            if let Err(e) = sent {
                // the client is gone: the next read says so
                self.report.ended = format!("a response could not be sent: {e}");
            }
        }
        Ok(())
    }

    /// Answer one request.
    fn answer(
        &mut self,
        command: u32,
        id: u32,
        payload: &[u8],
        peer: std::net::IpAddr,
        target: &mut Option<SocketAddr>,
    ) -> std::io::Result<Option<String>> {
        const SUCCESS: u8 = 0;
        const REJECTED: u8 = 1;
        let Some(kind) = Command::from_u32(command) else {
            return Ok(Some(format!("the client sent unknown command {command}")));
        };
        match kind {
            Command::Connect => {
                let Ok(request) = ConnectRequest::read_from_bytes(payload) else {
                    return Ok(Some("a malformed Connect request".into()));
                };
                let version = request.version.get();
                let status = if version == ROBOT_VERSION {
                    *target = Some(SocketAddr::new(peer, request.udp_port.get()));
                    ConnectStatus::Success
                } else {
                    self.report.refused.push(format!(
                        "Connect with FCI version {version}: this controller speaks version {ROBOT_VERSION}"
                    ));
                    ConnectStatus::IncompatibleLibraryVersion
                };
                let response = ConnectResponse::new(status, ROBOT_VERSION);
                self.respond(command, id, response.as_bytes())?;
            }
            Command::GetRobotModel => {
                let mut response = vec![SUCCESS];
                response.extend_from_slice(self.config.urdf.as_bytes());
                self.respond(command, id, &response)?;
            }
            Command::Move => {
                let Ok(request) = MoveRequest::read_from_bytes(payload) else {
                    return Ok(Some("a malformed Move request".into()));
                };
                let torque_only = request.controller_mode.get()
                    == MoveControllerMode::ExternalController.to_u32()
                    && request.motion_generator_mode.get()
                        == MoveMotionGeneratorMode::None.to_u32();
                let status = if self.mode == Mode::Reflex {
                    self.report
                        .refused
                        .push("Move while the robot stands in a reflex".into());
                    MoveStatus::CommandRejectedDueToActivatedSafetyFunctions
                } else if matches!(self.mode, Mode::Move(_)) {
                    self.report.refused.push("Move while a motion runs".into());
                    MoveStatus::CommandNotPossibleRejected
                } else if !torque_only {
                    self.report.refused.push(format!(
                        "Move with controller mode {} and motion generator {}: the simulated \
                         controller runs FCI's external torque control only (controller 2, \
                         motion generator none)",
                        request.controller_mode.get(),
                        request.motion_generator_mode.get()
                    ));
                    MoveStatus::CommandNotPossibleRejected
                } else {
                    self.start_motion(id);
                    MoveStatus::MotionStarted
                };
                self.respond(command, id, &[status.to_u8()])?;
            }
            Command::StopMove => {
                let status = if let Mode::Move(motion) = self.mode {
                    self.mode = Mode::Idle;
                    self.hold();
                    self.respond(
                        Command::Move.to_u32(),
                        motion,
                        &[MoveStatus::Aborted.to_u8()],
                    )?;
                    SUCCESS
                } else {
                    REJECTED
                };
                self.respond(command, id, &[status])?;
            }
            Command::AutomaticErrorRecovery => {
                let status = match self.mode {
                    Mode::Move(_) => REJECTED,
                    Mode::Reflex => {
                        self.errors = [false; ERROR_NAMES.len()];
                        self.mode = Mode::Idle;
                        self.report.recoveries += 1;
                        SUCCESS
                    }
                    Mode::Idle => SUCCESS,
                };
                self.respond(command, id, &[status])?;
            }
            Command::SetCollisionBehavior => {
                let Ok(r) = SetCollisionBehaviorRequest::read_from_bytes(payload) else {
                    return Ok(Some("a malformed SetCollisionBehavior request".into()));
                };
                self.collision_nm = r.upper_torque_thresholds_nominal.map(|v| v.get());
                self.respond(command, id, &[SUCCESS])?;
            }
            Command::SetEEToK => {
                let Ok(r) = SetEEToKRequest::read_from_bytes(payload) else {
                    return Ok(Some("a malformed SetEEToK request".into()));
                };
                self.ee_t_k = r.EE_T_K.map(|v| v.get());
                self.respond(command, id, &[SUCCESS])?;
            }
            Command::SetNEToEE => {
                let Ok(r) = SetNEToEERequest::read_from_bytes(payload) else {
                    return Ok(Some("a malformed SetNEToEE request".into()));
                };
                self.ne_t_ee = r.NE_T_EE.map(|v| v.get());
                self.respond(command, id, &[SUCCESS])?;
            }
            // the gains of the robot's own joint and Cartesian impedance controllers: a
            // setting for motions this controller refuses (it runs external torque control)
            Command::SetJointImpedance | Command::SetCartesianImpedance => {
                self.respond(command, id, &[SUCCESS])?;
            }
            Command::SetLoad | Command::SetGuidingMode => {
                self.report.refused.push(format!(
                    "{kind:?}: not simulated (the payload and the guiding mode are the task's \
                     world and the Desk's)"
                ));
                self.respond(command, id, &[REJECTED])?;
            }
        }
        Ok(None)
    }

    fn start_motion(&mut self, id: u32) {
        self.mode = Mode::Move(id);
        self.report.motions += 1;
        self.reflex_reason = [false; ERROR_NAMES.len()];
        self.lost_in_a_row = 0;
        self.window.clear();
        self.motion_cycle = 0;
        self.tau = [0.0; N];
    }

    /// Wait until `reply_by` for the command that answers this cycle's state.
    fn await_command(
        &mut self,
        udp: &UdpSocket,
        reply_by: Instant,
    ) -> std::io::Result<Option<RobotCommand>> {
        let dropped = self
            .config
            .inject
            .drop_commands_after
            .is_some_and(|k| self.motion_cycle >= k);
        let mut first = true;
        while first || Instant::now() < reply_by {
            first = false;
            let wait = reply_by
                .saturating_duration_since(Instant::now())
                .max(Duration::from_micros(10));
            udp.set_read_timeout(Some(wait))?;
            let Ok((len, _)) = udp.recv_from(&mut self.datagram) else {
                return Ok(None);
            };
            let Ok(c) = RobotCommand::read_from_bytes(&self.datagram[..len]) else {
                continue;
            };
            if c.message_id.get() == self.message_id && !dropped {
                return Ok(Some(c));
            }
        }
        Ok(None)
    }

    /// One millisecond of a motion: take the command (or count it lost), check it, step the
    /// arm with it (the last one held over a lost command), check the arm.
    fn motion_step(&mut self, command: Option<RobotCommand>) {
        let Mode::Move(motion) = self.mode else {
            return;
        };
        self.report.motion_cycles += 1;
        self.motion_cycle += 1;
        // the motion's first state comes while the client still waits for the motion to
        // start (libfranka answers none): commands are expected from the second on
        if self.motion_cycle == 1 && command.is_none() {
            return self.step_held();
        }
        self.window.push_back(command.is_some());
        if self.window.len() > 100 {
            self.window.pop_front();
        }
        match command {
            Some(c) => {
                self.lost_in_a_row = 0;
                if c.control.torque_command_finished != 0 {
                    self.mode = Mode::Idle;
                    self.hold();
                    let _ = self.respond(
                        Command::Move.to_u32(),
                        motion,
                        &[MoveStatus::Success.to_u8()],
                    );
                    return;
                }
                let wanted = c.control.tau_J_d.map(|v| v.get());
                if let Some((name, why)) = self.broken_command(&wanted) {
                    self.reflex(name, why);
                    return;
                }
                self.tau = wanted;
            }
            None => {
                self.lost_in_a_row += 1;
                self.report.lost_commands += 1;
                if self.lost_in_a_row >= LOST_COMMANDS_IN_A_ROW {
                    let why = format!(
                        "{} commands lost in a row (the limit is {LOST_COMMANDS_IN_A_ROW})",
                        self.lost_in_a_row
                    );
                    self.reflex("communication_constraints_violation", why);
                    return;
                }
            }
        }
        self.step_held();
    }

    /// Step the arm a millisecond with the torque in force, then check it.
    fn step_held(&mut self) {
        if self.sim.command(&self.tau).is_err() {
            self.reflex(
                "instability_detected",
                "the simulated arm's state is not finite".into(),
            );
            return;
        }
        if let Some((name, why)) = self.broken_state() {
            self.reflex(name, why);
        }
    }

    /// Outside a motion the robot's own controller holds the arm where it stands.
    fn hold(&mut self) {
        let q = self.sim.q().to_vec();
        self.sim.set_state(&q, &[0.0; N]);
    }
}
