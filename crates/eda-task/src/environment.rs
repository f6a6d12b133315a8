//! A world's section of a task file: what `[environment]` holds and what a tool's `contact`
//! table says, owned by the world that gives them meaning. [`crate::TaskSpec`] is generic over
//! it, so that one strict parse still names the file, the line and the key of every error
//! while this crate knows no simulator: `eda_sim::Scene` is the simulated world's section (a
//! table, a canvas, the simulator's settings, a calibration file's merge), [`NoEnvironment`] a
//! real robot's (nothing: a task that gives one is refused, naming the key).

use std::fmt::Debug;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::TaskError;
use crate::limits::KeyRange;

/// How a tool is drawn in a replay, and which tool-dependent metrics a phase can report.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum ToolShape {
    /// Nothing in contact.
    None,
    /// A point at the tool frame's origin (a pen).
    Pen,
    /// A rectangular pad in the tool frame's xy plane (an eraser).
    Eraser {
        /// Along the frame's x (m).
        length_m: f64,
        /// Along the frame's y (m).
        width_m: f64,
    },
}

impl ToolShape {
    /// What a replay's script calls it, and its width (m; an eraser's, else 0).
    pub fn replay_kind(&self) -> (&'static str, f64) {
        match self {
            ToolShape::Pen => ("pen", 0.0),
            ToolShape::Eraser { width_m, .. } => ("eraser", *width_m),
            ToolShape::None => ("none", 0.0),
        }
    }
}

/// A tool's contact geometry in a world (the tool's `contact` table).
pub trait Contact:
    Clone + Debug + Default + PartialEq + Serialize + DeserializeOwned + Send + Sync + 'static
{
    /// Its shape, as a replay draws it.
    fn shape(&self) -> ToolShape;

    /// Check what parsing cannot (the message names the sub-key).
    fn validate(&self) -> eda::Result<()>;
}

/// An invalid value of a world's section: the key from the file's root, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WorldError {
    /// The key (`environment.sim`).
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl WorldError {
    /// `key` is wrong, as `e` says.
    pub fn new(key: &str, e: impl std::fmt::Display) -> Self {
        Self {
            key: key.to_owned(),
            message: e.to_string(),
        }
    }
}

/// A world's section of a task file (`[environment]`), and the contact its tools carry.
pub trait Environment:
    Clone + Debug + Default + PartialEq + Serialize + DeserializeOwned + Send + Sync + 'static
{
    /// What a tool's `contact` table holds in this world.
    type Contact: Contact;

    /// The physical range of each numeric key of this section and of a tool's contact (paths
    /// from the file's root, as [`crate::ranges::RANGES`] gives the task's own).
    const RANGES: &'static [KeyRange];

    /// Check what parsing cannot, before anything is built.
    fn validate(&self) -> Result<(), WorldError>;

    /// Check every per-joint value against the arm's `dof` joints.
    fn check_joints(&self, dof: usize) -> Result<(), WorldError>;

    /// Merge a calibration file's `text` (`shown` names it in errors) into this section, and
    /// say which keys it gave and what a run on it should know.
    fn calibrate(&mut self, text: &str, shown: &str) -> Result<Applied, TaskError>;

    /// The height of a surface the tools touch (m), when the world has one: contact metrics
    /// need it, and the record keeps it.
    fn table_height_m(&self) -> Option<f64>;

    /// Whether the world makes ink where a pen presses (ink metrics need it).
    fn has_canvas(&self) -> bool;

    /// The world's arm's rotor inertia per joint (kg·m²) when it differs from the model's
    /// `own` (a calibrated simulated arm): the stability check closes the loop through it.
    /// `None`: the model's.
    fn plant_armature(&self, own: &[f64]) -> Option<Vec<f64>> {
        let _ = own;
        None
    }
}

/// What a calibration file gave a world's section ([`Environment::calibrate`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Applied {
    /// The keys it gave (paths from the file's root).
    pub keys: Vec<String>,
    /// What every run on it says of it (a file written with `--force` although worse, or
    /// one whose fit did not converge), when anything.
    pub caveat: Option<String>,
}

/// A real robot's section: nothing. Its surroundings are the lab's, its tools' contact is not
/// modelled, and no calibration file applies to it; a task that gives an `environment` key,
/// a tool's `contact` or `robot.calibration` is refused for it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoEnvironment;

/// A real robot's tool contact: none (a `contact` table is refused).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoContact;

const NO_ENVIRONMENT: &str = "`environment` describes a simulated world (a table, a canvas, the simulator's settings); a task for a real robot has none: run it in simulation, or leave the section out";
const NO_CONTACT: &str = "a tool's `contact` is its geometry in a simulated world; a task for a real robot has none: leave it out";

/// Serialises as an empty table; deserialises from an empty table only, refusing any key
/// with `message`.
macro_rules! empty_section {
    ($t:ty, $message:expr) => {
        impl Serialize for $t {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                use serde::ser::SerializeMap;
                s.serialize_map(Some(0))?.end()
            }
        }

        impl<'de> Deserialize<'de> for $t {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct Empty;
                impl<'de> serde::de::Visitor<'de> for Empty {
                    type Value = $t;
                    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                        f.write_str("nothing")
                    }
                    fn visit_map<A: serde::de::MapAccess<'de>>(
                        self,
                        mut map: A,
                    ) -> Result<$t, A::Error> {
                        match map.next_key::<serde::de::IgnoredAny>()? {
                            None => Ok(<$t>::default()),
                            Some(_) => Err(serde::de::Error::custom($message)),
                        }
                    }
                }
                d.deserialize_map(Empty)
            }
        }
    };
}

empty_section!(NoEnvironment, NO_ENVIRONMENT);
empty_section!(NoContact, NO_CONTACT);

impl Contact for NoContact {
    fn shape(&self) -> ToolShape {
        ToolShape::None
    }

    fn validate(&self) -> eda::Result<()> {
        Ok(())
    }
}

impl Environment for NoEnvironment {
    type Contact = NoContact;
    const RANGES: &'static [KeyRange] = &[];

    fn validate(&self) -> Result<(), WorldError> {
        Ok(())
    }

    fn check_joints(&self, _dof: usize) -> Result<(), WorldError> {
        Ok(())
    }

    fn calibrate(&mut self, _text: &str, shown: &str) -> Result<Applied, TaskError> {
        Err(TaskError::Invalid {
            path: shown.to_owned(),
            key: "robot.calibration".into(),
            message: "a calibration file fits the simulated arm; a task for a real robot has none"
                .into(),
        })
    }

    fn table_height_m(&self) -> Option<f64> {
        None
    }

    fn has_canvas(&self) -> bool {
        false
    }
}
