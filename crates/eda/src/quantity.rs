//! What a log's column holds: a typed [`Quantity`] with its unit, and the names it takes in a
//! CSV header (`q1_rad`, `p0_x_m`, `fz_n`). A module of its own so that robots, controllers and
//! logs all name signals without importing each other.

use std::fmt;

/// A world axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Axis {
    /// World x.
    X,
    /// World y.
    Y,
    /// World z.
    Z,
}

impl Axis {
    /// x, y, z in order.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        self as usize
    }

    /// `"x"`, `"y"` or `"z"`.
    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self as usize]
    }

    pub(crate) fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == s)
    }
}

/// A task-space signal of a position element.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Spatial {
    /// The frame's position p (m).
    Position,
    /// The virtual position p0 (m).
    VirtualPosition,
    /// The frame's velocity ṗ (m/s).
    Velocity,
    /// The virtual velocity ṗ0 (m/s).
    VirtualVelocity,
}

impl Spatial {
    pub(crate) const ALL: [Spatial; 4] = [
        Spatial::Position,
        Spatial::VirtualPosition,
        Spatial::Velocity,
        Spatial::VirtualVelocity,
    ];

    fn prefix(self) -> &'static str {
        match self {
            Spatial::Position => "p",
            Spatial::VirtualPosition => "p0",
            Spatial::Velocity => "v",
            Spatial::VirtualVelocity => "v0",
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Spatial::Position | Spatial::VirtualPosition => "m",
            Spatial::Velocity | Spatial::VirtualVelocity => "m_s",
        }
    }
}

/// What one log column holds. Joints and elements count from 0 here; names count joints from
/// 1 and tag the second and later position or orientation elements with their index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Quantity {
    /// Robot time (s): `t_s`.
    Time,
    /// The task phase index: `phase`.
    Phase,
    /// Measured joint position (rad): `q1_rad`.
    JointPosition(usize),
    /// Joint velocity the controller used (rad/s): `qd1_rad_s`.
    JointVelocity(usize),
    /// Commanded joint torque (N·m, without gravity): `tau1_nm`.
    JointTorque(usize),
    /// A position element's signal along an axis: `p_x_m`, `p01_y_m`, `v_z_m_s`.
    Spatial {
        /// Which signal.
        signal: Spatial,
        /// The position element (0 for the first).
        element: usize,
        /// The axis.
        axis: Axis,
    },
    /// A joint impedance element's reference q0 of a joint (rad): `q0_1_rad`, the second
    /// element's `q01_1_rad`.
    JointReference {
        /// The joint impedance element (0 for the first).
        element: usize,
        /// The joint (0 for the first).
        joint: usize,
    },
    /// An orientation element's error angle |Log(Rᵀ R0)| (rad): `rot_err_rad`.
    OrientationError {
        /// The orientation element (0 for the first).
        element: usize,
    },
    /// The contact force of the environment on the tool (N, world): `fx_n`.
    ContactForce(Axis),
    /// 1 while the tool touches the environment, else 0: `contact`.
    Contact,
    /// 1 while a robot link is in a dropout and commands damping alone, else 0: `dropout`.
    Dropout,
}

fn tag(element: usize) -> String {
    if element == 0 {
        String::new()
    } else {
        element.to_string()
    }
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Quantity::Time => write!(f, "t_s"),
            Quantity::Phase => write!(f, "phase"),
            Quantity::JointPosition(i) => write!(f, "q{}_rad", i + 1),
            Quantity::JointVelocity(i) => write!(f, "qd{}_rad_s", i + 1),
            Quantity::JointTorque(i) => write!(f, "tau{}_nm", i + 1),
            Quantity::Spatial {
                signal,
                element,
                axis,
            } => write!(
                f,
                "{}{}_{}_{}",
                signal.prefix(),
                tag(element),
                axis.name(),
                signal.unit()
            ),
            Quantity::JointReference { element, joint } => {
                write!(f, "q0{}_{}_rad", tag(element), joint + 1)
            }
            Quantity::OrientationError { element } => write!(f, "rot_err{}_rad", tag(element)),
            Quantity::ContactForce(a) => write!(f, "f{}_n", a.name()),
            Quantity::Contact => write!(f, "contact"),
            Quantity::Dropout => write!(f, "dropout"),
        }
    }
}

impl Quantity {
    /// The quantity a column name stands for (the inverse of its `Display`), if eda knows it.
    pub fn parse(name: &str) -> Option<Self> {
        let index = |s: &str| -> Option<usize> {
            let i: usize = s.parse().ok()?;
            (i >= 1 && !s.starts_with('0')).then(|| i - 1)
        };
        let element = |s: &str| -> Option<usize> {
            match s {
                "" => Some(0),
                s if s.starts_with('0') => None,
                s => s.parse().ok().filter(|&e| e >= 1),
            }
        };
        match name {
            "t_s" => return Some(Quantity::Time),
            "phase" => return Some(Quantity::Phase),
            "contact" => return Some(Quantity::Contact),
            "dropout" => return Some(Quantity::Dropout),
            _ => {}
        }
        if let Some(a) = name
            .strip_prefix('f')
            .and_then(|s| s.strip_suffix("_n"))
            .and_then(Axis::parse)
        {
            return Some(Quantity::ContactForce(a));
        }
        if let Some((e, j)) = name
            .strip_prefix("q0")
            .and_then(|s| s.strip_suffix("_rad"))
            .and_then(|s| s.split_once('_'))
        {
            return Some(Quantity::JointReference {
                element: element(e)?,
                joint: index(j)?,
            });
        }
        if let Some(e) = name
            .strip_prefix("rot_err")
            .and_then(|s| s.strip_suffix("_rad"))
        {
            return element(e).map(|element| Quantity::OrientationError { element });
        }
        for (prefix, unit, make) in [
            (
                "qd",
                "_rad_s",
                Quantity::JointVelocity as fn(usize) -> Quantity,
            ),
            ("q", "_rad", Quantity::JointPosition),
            ("tau", "_nm", Quantity::JointTorque),
        ] {
            if let Some(i) = name
                .strip_prefix(prefix)
                .and_then(|s| s.strip_suffix(unit))
                .and_then(index)
            {
                return Some(make(i));
            }
        }
        // p{tag}_{axis}_m, p0{tag}_…, v{tag}_{axis}_m_s, v0{tag}_…: the longest prefix first
        for signal in [
            Spatial::VirtualPosition,
            Spatial::VirtualVelocity,
            Spatial::Position,
            Spatial::Velocity,
        ] {
            let Some(rest) = name
                .strip_prefix(signal.prefix())
                .and_then(|s| s.strip_suffix(signal.unit()))
                .and_then(|s| s.strip_suffix('_'))
            else {
                continue;
            };
            let Some((e, a)) = rest.rsplit_once('_') else {
                continue;
            };
            if let (Some(element), Some(axis)) = (element(e), Axis::parse(a)) {
                let q = Quantity::Spatial {
                    signal,
                    element,
                    axis,
                };
                // "p01_x_m" is p0 of element 1, never p of element 01
                if q.to_string() == name {
                    return Some(q);
                }
            }
        }
        None
    }
}
