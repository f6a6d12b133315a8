package eda.kuka;

import java.util.concurrent.TimeUnit;
import java.util.concurrent.TimeoutException;

import javax.inject.Inject;

import com.kuka.connectivity.fastRobotInterface.ClientCommandMode;
import com.kuka.connectivity.fastRobotInterface.FRIChannelInformation;
import com.kuka.connectivity.fastRobotInterface.FRIConfiguration;
import com.kuka.connectivity.fastRobotInterface.FRIJointOverlay;
import com.kuka.connectivity.fastRobotInterface.FRISession;
import com.kuka.roboticsAPI.applicationModel.RoboticsAPIApplication;
import com.kuka.roboticsAPI.deviceModel.LBR;
import com.kuka.roboticsAPI.motionModel.PositionHold;
import com.kuka.roboticsAPI.motionModel.controlModeModel.IMotionControlMode;
import com.kuka.roboticsAPI.motionModel.controlModeModel.JointImpedanceControlMode;
import com.kuka.roboticsAPI.motionModel.controlModeModel.PositionControlMode;

/**
 * The robot side of an eda session over FRI: opens an FRI session to the computer that runs
 * {@code eda run TASK.toml --robot fri:ADDR:PORT}, waits for it, and holds the arm where it
 * stands under a joint overlay that eda commands, until eda stops answering, the hold's time
 * runs out or the operator stops the application. The session is closed in every case.
 *
 * <p>The settings are the constants below (robot/kuka/README.md, step 3). In TORQUE mode the
 * arm runs a joint impedance controller under the overlay; its stiffness is 0 by default, so
 * that the torque eda sends (without gravity: the controller compensates it with the load
 * data of the mounted tool) is all that acts. A stiffness above 0 adds the controller's own
 * spring toward the joint position eda sends with its torque (the measured one): eda's
 * {@code eda sim-robot --joint-stiffness} simulates the same. In POSITION mode the arm is
 * position controlled and follows the joint positions eda sends (a task with
 * {@code actuation = "position"}).
 */
public class EdaFriApplication extends RoboticsAPIApplication {
    /** The IP address of the computer that runs eda (its network card on the KONI port). */
    private static final String CLIENT_IP = "192.170.10.200";
    /** The UDP port eda listens on ({@code --robot fri:0.0.0.0:30200}). */
    private static final int CLIENT_PORT = 30200;
    /** The FRI send period (ms): 1 for eda's 1 ms tasks (a task's control_period_s). */
    private static final int SEND_PERIOD_MS = 1;
    /** One reply from eda is expected every this many messages: 1 for eda. */
    private static final int RECEIVE_MULTIPLIER = 1;
    /** TORQUE (eda's default actuation) or POSITION (a task with actuation = "position"). */
    private static final ClientCommandMode MODE = ClientCommandMode.TORQUE;
    /** TORQUE mode: the joint impedance controller's stiffness under the overlay (N·m/rad). */
    private static final double JOINT_STIFFNESS_NM_PER_RAD = 0.0;
    /** TORQUE mode: its damping (Lehr's damping ratio, 0.1 to 1; no effect at stiffness 0). */
    private static final double JOINT_DAMPING_RATIO = 0.7;
    /** How long the application waits for eda to answer before it gives up (s). */
    private static final long SESSION_TIMEOUT_S = 10;
    /** The longest session: the hold ends after this long whatever eda does (s). */
    private static final long MAX_SESSION_S = 3600;

    @Inject
    private LBR lbr;

    @Override
    public void run() {
        FRIConfiguration config = FRIConfiguration.createRemoteConfiguration(lbr, CLIENT_IP);
        config.setPortOnRemote(CLIENT_PORT);
        config.setSendPeriodMilliSec(SEND_PERIOD_MS);
        config.setReceiveMultiplier(RECEIVE_MULTIPLIER);
        getLogger().info("eda: opening an FRI session to " + config.getHostName() + ":"
                + CLIENT_PORT + ", send period " + config.getSendPeriodMilliSec() + " ms, "
                + MODE + " mode");
        FRISession session = new FRISession(config);
        try {
            try {
                session.await(SESSION_TIMEOUT_S, TimeUnit.SECONDS);
            } catch (TimeoutException e) {
                getLogger().error("eda: no answer from " + CLIENT_IP + ":" + CLIENT_PORT
                        + " within " + SESSION_TIMEOUT_S + " s (is eda run waiting?)");
                return;
            }
            FRIChannelInformation channel = session.getFRIChannelInformation();
            getLogger().info("eda: connected, quality " + channel.getQuality() + ", latency "
                    + channel.getLatency() + " ms, jitter " + channel.getJitter() + " ms");
            FRIJointOverlay overlay = new FRIJointOverlay(session, MODE);
            PositionHold hold = new PositionHold(controlMode(), MAX_SESSION_S, TimeUnit.SECONDS);
            // returns when the hold's time is over; a session that drops out of commanding
            // (eda stopped answering, or the quality fell) ends the motion with an error
            lbr.move(hold.addMotionOverlay(overlay));
            getLogger().info("eda: the hold ended");
        } catch (RuntimeException e) {
            getLogger().warn("eda: the session ended: " + e.getMessage());
        } finally {
            session.close();
            getLogger().info("eda: FRI session closed");
        }
    }

    /** The controller under the overlay: joint impedance for torques, position for positions. */
    private static IMotionControlMode controlMode() {
        if (MODE == ClientCommandMode.TORQUE) {
            JointImpedanceControlMode mode = new JointImpedanceControlMode(
                    JOINT_STIFFNESS_NM_PER_RAD, JOINT_STIFFNESS_NM_PER_RAD,
                    JOINT_STIFFNESS_NM_PER_RAD, JOINT_STIFFNESS_NM_PER_RAD,
                    JOINT_STIFFNESS_NM_PER_RAD, JOINT_STIFFNESS_NM_PER_RAD,
                    JOINT_STIFFNESS_NM_PER_RAD);
            mode.setDampingForAllJoints(JOINT_DAMPING_RATIO);
            return mode;
        }
        return new PositionControlMode();
    }
}
