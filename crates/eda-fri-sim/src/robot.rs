//! The robot side of FRI around eda's simulator, for testing clients without a robot.
//!
//! Every send period it sends a monitoring message, waits (up to 90 % of the period) for the
//! reply, and in COMMANDING_ACTIVE steps the simulation one period with the commanded torque
//! (its own gravity compensation added, as the real controller does; the last torque is held
//! over a missed reply). It walks IDLE → MONITORING_WAIT → MONITORING_READY → COMMANDING_WAIT →
//! COMMANDING_ACTIVE and ends with an IDLE message.
//!
//! In POSITION client command mode the arm is an ideal position-controlled one: it is at the
//! commanded joint position a period later (no contact). With a [`PhaseLink`] it follows the
//! client's task phases: mounting each phase's tool and keeping the ink at each phase's end.
//!
//! The robot's time follows its own send period (the simulation advances one send period per
//! cycle, with physics substeps no longer than the task's), whatever the client's period.
//! Monitoring carries what a KUKA controller sends: the measured joint position, the measured
//! torque (ideal sensors at the drives: the commanded torque plus the gravity compensation),
//! the commanded torque and joint position (as the client last sent them), the external torque
//! (the simulated contact's), a time stamp (wall clock at the session's start plus the robot's
//! time), and the interpolator's position.
//!
//! Limits stop the robot as a KUKA controller's safety does: a commanded torque above a joint's
//! effort limit, or a joint past its position or velocity limit after a cycle, brakes the arm
//! (an ideal brake: it stands where it is, at rest), leaves COMMANDING_ACTIVE and ends the
//! session; the report names the joint and the limit. A client that sends a Cartesian wrench
//! ends the session too: only TORQUE and POSITION client command modes are simulated.
//!
//! Connection-quality policy (KUKA's thresholds are not public): over the last 100 cycles, a
//! cycle is *missed* when no reply reflecting its sequence counter arrived within 90 % of the
//! period (a late reply is a missed one). EXCELLENT: no miss; GOOD: at most 2; FAIR: at most 10; POOR: more. Commanding needs
//! GOOD or better (`SimFriConfig::min_commanding_quality`): below it the session drops from
//! COMMANDING_ACTIVE to MONITORING_WAIT and the run is over.

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use eda_sim::SimRobot;
use prost::Message;

use crate::config::snapshot;
pub use crate::config::{Injection, PhaseLink, SimFriConfig, SimFriReport};
use crate::messages::*;

/// Serve one session with `sim` (blocking; run it in a thread).
pub fn serve(sim: SimRobot, config: &SimFriConfig) -> std::io::Result<SimFriReport> {
    serve_linked(sim, config, None)
}

/// [`serve`], following the client's phases through `link`.
pub fn serve_linked(
    sim: SimRobot,
    config: &SimFriConfig,
    link: Option<PhaseLink>,
) -> std::io::Result<SimFriReport> {
    if config.client_command_mode != ClientCommandMode::Torque
        && config.client_command_mode != ClientCommandMode::Position
    {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "the {:?} client command mode is not simulated (TORQUE or POSITION are)",
                config.client_command_mode
            ),
        ));
    }
    let mut sim = sim;
    // the robot's time follows its own send period
    sim.set_period(f64::from(config.send_period_ms.max(1)) * 1e-3)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string()))?;
    let socket = UdpSocket::bind(config.bind)?;
    // the application's joint impedance under a TORQUE overlay, its damping from the arm's
    // inertia where the session starts
    let impedance = if config.client_command_mode == ClientCommandMode::Torque {
        let mut data = eda::Data::new(sim.model());
        eda::dynamics::mass_matrix(sim.model(), &mut data, sim.q());
        let inertia: Vec<f64> = (0..sim.model().dof())
            .map(|i| data.mass_matrix[(i, i)])
            .collect();
        let (k, d) = config
            .joint_impedance
            .gains(&inertia)
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
        k.iter().any(|k| *k > 0.0).then_some((k, d))
    } else {
        None
    };
    let mut s = crate::session::Session::new(sim, config, link, impedance);
    let period = Duration::from_micros(config.send_period_ms.max(1) as u64 * 1000);
    let start = Instant::now();
    loop {
        let deadline = start + period * (s.cycle as u32 + 1);
        let msg = s.monitoring_message();
        let active_cycle = s.report.active_cycles;
        let bytes = if s.session == SessionState::CommandingActive
            && config.inject.malformed_at == Some(active_cycle)
        {
            vec![0xff, 0x01, 0x02]
        } else {
            msg.encode_to_vec()
        };
        let lost = s.session == SessionState::CommandingActive
            && config
                .inject
                .lose_monitoring
                .is_some_and(|(a, n)| (a..a + n).contains(&active_cycle));
        if !lost {
            socket.send_to(&bytes, config.client)?;
        }
        let expects_reply = (s.cycle + 1).is_multiple_of(config.receive_multiplier.max(1) as u64);
        let got = expects_reply && !lost && s.await_reply(&socket, period, active_cycle)?;
        if expects_reply {
            s.window.push_back(!got);
            if s.window.len() > 100 {
                s.window.pop_front();
            }
        }
        s.follow_phase();
        s.record(expects_reply && !got);
        if s.session == SessionState::CommandingActive && !s.step(expects_reply && !got) {
            break;
        }
        s.advance();
        if config.stop.is_set() {
            s.report.ended = "stopped by a signal".into();
            s.close(&socket, msg, false);
            break;
        }
        if let Some(silent) = s.finished() {
            s.close(&socket, msg, silent);
            break;
        }
        let now = Instant::now();
        if now < deadline {
            std::thread::sleep(deadline - now);
        }
    }
    s.report.final_q = s.sim.q().to_vec();
    if s.link.is_some() {
        snapshot(&s.sim, &mut s.report);
    }
    Ok(s.report)
}
