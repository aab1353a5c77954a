//! Events the world publishes on `world/events`: collisions, rejected and
//! timed-out commands, grasps, releases and doors.

use crate::codec::{Check, Message};
use crate::ids::{DoorId, HumanId, ObjectId, RobotId};
use crate::ProtocolError;
use serde::{Deserialize, Serialize};

/// The other party of a collision.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "type", content = "id")]
pub enum Body {
    Robot(RobotId),
    Human(HumanId),
    /// A wall, shelf, closed door or other static obstacle, by name.
    Static(String),
}

/// Which kind of collision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionKind {
    RobotHuman,
    RobotRobot,
    RobotStatic,
}

/// What happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "type")]
pub enum EventKind {
    /// A robot came into contact with something.
    Collision {
        robot: RobotId,
        other: Body,
        kind: CollisionKind,
        /// Estimated peak contact force (N, ISO/TS 15066 transient
        /// contact model); agents latch a protective stop above 50 N.
        #[serde(default)]
        force_n: f32,
    },
    /// A command was refused; `robot` is the id named in the key, when it
    /// parsed.
    CommandRejected {
        robot: Option<RobotId>,
        key: String,
        reason: String,
    },
    /// No command for longer than the timeout: the robot was stopped.
    CommandTimeout {
        robot: RobotId,
        after_ms: u64,
    },
    /// The snapshot a robot's moving command was decided on grew older (in
    /// world time) than the reaction time its gate allowed: the robot was
    /// stopped until a command decided on a newer one arrives.
    StaleCommand {
        robot: RobotId,
        age_ms: u64,
        reaction_ms: u32,
    },
    Grasped {
        robot: RobotId,
        object: ObjectId,
    },
    GraspFailed {
        robot: RobotId,
        reason: String,
    },
    Released {
        robot: RobotId,
        object: ObjectId,
    },
    DoorChanged {
        robot: RobotId,
        door: DoorId,
        open: bool,
    },
    DoorRefused {
        robot: RobotId,
        door: DoorId,
        reason: String,
    },
    /// The battery ran flat: the robot cannot move until charged.
    BatteryEmpty {
        robot: RobotId,
    },
}

/// One world event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldEvent {
    pub v: u32,
    /// Event sequence number, from 0, without gaps.
    pub seq: u64,
    pub step: u64,
    pub sim_time: f64,
    pub event: EventKind,
}

impl Message for WorldEvent {
    const KIND: &'static str = "WorldEvent";
    const MAX_BYTES: usize = 16 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        c.range("sim_time", self.sim_time, 0.0, 1e12)
    }
}
