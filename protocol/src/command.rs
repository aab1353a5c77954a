//! Commands an agent sends to its robot on `robots/<id>/cmd`.

use crate::codec::{Check, Message};
use crate::geometry::Twist2;
use crate::ids::{DoorId, RobotId};
use crate::{ProtocolError, PROTOCOL_VERSION};
use serde::{Deserialize, Serialize};

/// The largest grip force the wire accepts (N); the gate's own limit is
/// far lower.
pub const MAX_GRIP_FORCE_N: f64 = 1000.0;

/// What the gripper should do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperCommand {
    /// Open: releases (places) a held object.
    Open,
    /// Close: grasps the graspable object within reach, if any.
    Close,
}

/// Open or close a door within reach.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorCommand {
    pub door: DoorId,
    pub open: bool,
}

/// One command to one robot. The velocity holds until the next command or
/// until the world's command timeout (default 250 ms) stops the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotCommand {
    pub v: u32,
    /// Must equal the robot named in the key the command was sent on.
    pub robot: RobotId,
    /// Sender's sequence number; the world ignores commands older than the
    /// newest it applied for this robot.
    pub seq: u64,
    /// Body-frame velocity, clamped by the world to the robot's limits.
    pub twist: Twist2,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<GripperCommand>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub door: Option<DoorCommand>,
    /// Squeeze force of a gripper command (N); the world's default grip
    /// when absent. The agent's gate clamps it to 50 N (BRIEF.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grip_force_n: Option<f32>,
    /// What the sender's safety gate decided on: the world step of its
    /// snapshot and the reaction time it allowed. The world moves the
    /// robot on this command only while the snapshot is at most
    /// `reaction_ms` old in world time, so the gate's reaction time is a
    /// bound the world keeps, however late the snapshot arrived or the
    /// command left. Absent: no such bound (tools, tests).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub basis: Option<CommandBasis>,
}

/// The snapshot a command was decided on, and how long the decision holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandBasis {
    /// `WorldState::step` of the snapshot the gate checked.
    pub step: u64,
    /// The reaction time the gate allowed (ms): the command is in force
    /// until its snapshot is this old.
    pub reaction_ms: u32,
}

/// The longest reaction time a command may claim (ms).
pub const MAX_REACTION_MS: u32 = 10_000;

impl RobotCommand {
    /// A velocity-only command.
    pub fn velocity(robot: RobotId, seq: u64, twist: Twist2) -> Self {
        Self {
            v: PROTOCOL_VERSION,
            robot,
            seq,
            twist,
            gripper: None,
            door: None,
            grip_force_n: None,
            basis: None,
        }
    }
}

impl Message for RobotCommand {
    const KIND: &'static str = "RobotCommand";
    const MAX_BYTES: usize = 4 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        self.twist.check(&c, "twist")?;
        if let Some(f) = self.grip_force_n {
            c.range("grip_force_n", f64::from(f), 0.0, MAX_GRIP_FORCE_N)?;
        }
        if let Some(b) = &self.basis {
            c.range(
                "basis.reaction_ms",
                f64::from(b.reaction_ms),
                1.0,
                f64::from(MAX_REACTION_MS),
            )?;
        }
        Ok(())
    }
}
