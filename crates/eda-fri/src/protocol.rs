//! The FRI 1.x enumerations a client reads and writes, with their wire values.

/// FRISessionState.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(i32)]
pub enum SessionState {
    /// No session.
    #[default]
    Idle = 0,
    /// Monitoring, connection quality not yet good enough.
    MonitoringWait = 1,
    /// Monitoring, ready for commanding.
    MonitoringReady = 2,
    /// Commanding starts: the client mirrors the interpolator.
    CommandingWait = 3,
    /// The client commands the robot.
    CommandingActive = 4,
}

/// FRIConnectionQuality.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(i32)]
pub enum ConnectionQuality {
    /// Commanding impossible.
    #[default]
    Poor = 0,
    /// Commanding impossible.
    Fair = 1,
    /// Commanding possible.
    Good = 2,
    /// Commanding possible.
    Excellent = 3,
}

/// ClientCommandMode (CARTESIAN_POSE = 4 exists in 2.x only).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(i32)]
pub enum ClientCommandMode {
    /// Monitoring only.
    #[default]
    NoCommandMode = 0,
    /// Joint positions.
    Position = 1,
    /// A Cartesian wrench on top of joint positions.
    Wrench = 2,
    /// Joint torques on top of joint positions.
    Torque = 3,
    /// A Cartesian pose (FRI 2.x).
    CartesianPose = 4,
}

/// A wire value no variant has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownValue(pub i32);

macro_rules! from_wire {
    ($t:ty, $($v:ident),+) => {
        impl TryFrom<i32> for $t {
            type Error = UnknownValue;
            fn try_from(v: i32) -> Result<Self, UnknownValue> {
                $(if v == <$t>::$v as i32 {
                    return Ok(<$t>::$v);
                })+
                Err(UnknownValue(v))
            }
        }
    };
}

from_wire!(
    SessionState,
    Idle,
    MonitoringWait,
    MonitoringReady,
    CommandingWait,
    CommandingActive
);
from_wire!(ConnectionQuality, Poor, Fair, Good, Excellent);
from_wire!(
    ClientCommandMode,
    NoCommandMode,
    Position,
    Wrench,
    Torque,
    CartesianPose
);
