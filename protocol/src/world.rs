//! What `sim-world` publishes and answers: the world state stream, a robot's
//! observation (what a policy sees), named locations, objects and metrics.

use crate::codec::{Check, Message};
use crate::geometry::{Point3, Pose2, Quat, Twist2, MAX_COORD_M};
use crate::ids::{DoorId, HumanId, LocationName, ObjectId, RobotId};
use crate::{ProtocolError, PROTOCOL_VERSION};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Most robots, humans or objects a world message may list.
pub const MAX_ENTITIES: usize = 4096;

/// Gripper state of a robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GripperState {
    #[default]
    Open,
    Closed,
}

/// One robot in the world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotState {
    pub id: RobotId,
    pub pose: Pose2,
    /// Body-frame velocity applied during the last step.
    pub twist: Twist2,
    pub gripper: GripperState,
    pub held: Option<ObjectId>,
    /// State of charge in [0, 1].
    pub battery: f32,
    /// True while the robot is recharging at the dock.
    pub charging: bool,
    /// True when the world stopped the robot because its commands went stale.
    pub cmd_timed_out: bool,
    /// Distance travelled since the world started, metres.
    pub odometer: f64,
    /// `seq` of the newest command the world applied for this robot (0:
    /// none yet). An agent times its command loop by it: sent → seen
    /// applied in a snapshot (docs/safety.md, the measured reaction time).
    #[serde(default)]
    pub cmd_seq: u64,
}

impl RobotState {
    fn check(&self, c: &Check, field: &str) -> Result<(), ProtocolError> {
        self.pose.check(c, &format!("{field}.pose"))?;
        self.twist.check(c, &format!("{field}.twist"))?;
        c.range(&format!("{field}.battery"), self.battery.into(), 0.0, 1.0)?;
        c.range(&format!("{field}.odometer"), self.odometer, 0.0, 1e9)
    }
}

/// One scripted human.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanState {
    pub id: HumanId,
    pub pose: Pose2,
    /// World-frame velocity (m/s).
    pub vx: f32,
    pub vy: f32,
    pub radius: f32,
}

/// One object (dynamic body or held).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectState {
    pub id: ObjectId,
    pub position: Point3,
    pub rotation: Quat,
    pub linvel: Point3,
    pub angvel: Point3,
    pub held_by: Option<RobotId>,
}

/// One door.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorState {
    pub id: DoorId,
    pub open: bool,
}

/// The world state stream on `world/state` (default 50 Hz). Also the world
/// snapshot: two worlds with bit-identical `WorldState` are in the same state
/// as far as any observer can tell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldState {
    pub v: u32,
    /// Physics steps taken since start.
    pub step: u64,
    /// Simulated seconds since start.
    pub sim_time: f64,
    pub robots: Vec<RobotState>,
    pub humans: Vec<HumanState>,
    pub objects: Vec<ObjectState>,
    pub doors: Vec<DoorState>,
}

impl WorldState {
    /// The state of robot `id`, if it exists.
    pub fn robot(&self, id: &RobotId) -> Option<&RobotState> {
        self.robots.iter().find(|r| &r.id == id)
    }
}

fn check_count(c: &Check, field: &str, n: usize) -> Result<(), ProtocolError> {
    if n > MAX_ENTITIES {
        Err(c.invalid(format!("{field} lists {n} entries, over {MAX_ENTITIES}")))
    } else {
        Ok(())
    }
}

impl Message for WorldState {
    const KIND: &'static str = "WorldState";
    const MAX_BYTES: usize = 4 * 1024 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        c.range("sim_time", self.sim_time, 0.0, 1e12)?;
        check_count(&c, "robots", self.robots.len())?;
        check_count(&c, "humans", self.humans.len())?;
        check_count(&c, "objects", self.objects.len())?;
        for (i, r) in self.robots.iter().enumerate() {
            r.check(&c, &format!("robots[{i}]"))?;
        }
        for (i, h) in self.humans.iter().enumerate() {
            h.pose.check(&c, &format!("humans[{i}].pose"))?;
            c.range(&format!("humans[{i}].vx"), h.vx.into(), -20.0, 20.0)?;
            c.range(&format!("humans[{i}].vy"), h.vy.into(), -20.0, 20.0)?;
            c.range(&format!("humans[{i}].radius"), h.radius.into(), 0.0, 10.0)?;
        }
        for (i, o) in self.objects.iter().enumerate() {
            o.position
                .check(&c, &format!("objects[{i}].position"), MAX_COORD_M)?;
            o.rotation.check(&c, &format!("objects[{i}].rotation"))?;
            o.linvel
                .check(&c, &format!("objects[{i}].linvel"), 1000.0)?;
            o.angvel
                .check(&c, &format!("objects[{i}].angvel"), 1000.0)?;
        }
        Ok(())
    }
}

/// A simulated planar depth scan in the robot frame: ray `i` points at
/// `angle_min + i * angle_increment` radians from the robot's heading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthScan {
    pub angle_min: f32,
    pub angle_increment: f32,
    /// Range reported for a ray that hits nothing.
    pub range_max: f32,
    /// Height of the scan plane above the floor.
    pub height: f32,
    pub ranges: Vec<f32>,
}

/// Most rays a scan may carry.
pub const MAX_SCAN_RAYS: usize = 4096;

/// What one robot senses: the observation a controller or policy acts on.
/// Answered on `robots/<id>/obs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observation {
    pub v: u32,
    pub step: u64,
    pub sim_time: f64,
    pub robot: RobotState,
    pub scan: DepthScan,
    /// The nearest graspable object within reach of the gripper, if any.
    pub reachable_object: Option<ObjectId>,
    /// The nearest door within reach, if any.
    pub reachable_door: Option<DoorId>,
    /// What the robot's camera sees (docs/protocol.md, "Camera").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraImage>,
}

/// One egocentric camera image ([`crate::scenario::CameraSpec`] says the
/// projection): `width × height` pixels, row-major from the top left.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraImage {
    pub width: u32,
    pub height: u32,
    /// Fields of view and tilt (radians), lens height and range (m).
    pub hfov: f32,
    pub vfov: f32,
    pub tilt: f32,
    pub mount_height: f32,
    pub range_max: f32,
    /// Metres along each pixel's ray to the first surface it meets, to
    /// the millimetre; `range_max` where nothing is nearer.
    pub depth: Vec<f32>,
    /// Red, green, blue of each pixel (3 bytes a pixel): the colour of
    /// what it sees (docs/protocol.md lists the palette); black where
    /// nothing is within range.
    pub rgb: Vec<u8>,
}

impl CameraImage {
    fn check(&self, c: &Check) -> Result<(), ProtocolError> {
        let n = self.width as usize * self.height as usize;
        if n > crate::scenario::MAX_CAMERA_PIXELS as usize {
            return Err(c.invalid(format!("camera has {n} pixels, over the maximum")));
        }
        if self.depth.len() != n || self.rgb.len() != 3 * n {
            return Err(c.invalid(format!(
                "camera {}×{} carries {} depths and {} colour bytes",
                self.width,
                self.height,
                self.depth.len(),
                self.rgb.len()
            )));
        }
        c.range("camera.range_max", self.range_max.into(), 0.0, 1000.0)?;
        for (i, d) in self.depth.iter().enumerate() {
            c.range(
                &format!("camera.depth[{i}]"),
                (*d).into(),
                0.0,
                self.range_max.into(),
            )?;
        }
        Ok(())
    }
}

impl Message for Observation {
    const KIND: &'static str = "Observation";
    const MAX_BYTES: usize = 128 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        c.range("sim_time", self.sim_time, 0.0, 1e12)?;
        self.robot.check(&c, "robot")?;
        let s = &self.scan;
        if s.ranges.len() > MAX_SCAN_RAYS {
            return Err(c.invalid(format!(
                "scan has {} rays, over {MAX_SCAN_RAYS}",
                s.ranges.len()
            )));
        }
        c.range("scan.range_max", s.range_max.into(), 0.0, 1000.0)?;
        c.range("scan.angle_min", s.angle_min.into(), -7.0, 7.0)?;
        c.range("scan.angle_increment", s.angle_increment.into(), 0.0, 7.0)?;
        for (i, r) in s.ranges.iter().enumerate() {
            c.range(
                &format!("scan.ranges[{i}]"),
                (*r).into(),
                0.0,
                s.range_max.into(),
            )?;
        }
        if let Some(cam) = &self.camera {
            cam.check(&c)?;
        }
        Ok(())
    }
}

/// A named location: where missions can send robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocationInfo {
    pub name: LocationName,
    pub kind: String,
    pub pose: Pose2,
    pub aliases: Vec<String>,
}

/// Reply of `world/locations`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocationsReply {
    pub v: u32,
    pub locations: Vec<LocationInfo>,
}

impl Message for LocationsReply {
    const KIND: &'static str = "LocationsReply";
    const MAX_BYTES: usize = 1024 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        check_count(&c, "locations", self.locations.len())?;
        for (i, l) in self.locations.iter().enumerate() {
            l.pose.check(&c, &format!("locations[{i}].pose"))?;
        }
        Ok(())
    }
}

/// An object as listed by `world/objects`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectInfo {
    pub id: ObjectId,
    pub kind: String,
    pub colour: String,
    pub mass: f32,
    pub graspable: bool,
    pub position: Point3,
    pub held_by: Option<RobotId>,
    /// The named location nearest to the object, if one is within 3 m.
    pub near: Option<LocationName>,
}

/// Reply of `world/objects`: the objects, and the doors (whether a place
/// behind one can be reached; absent from older worlds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectsReply {
    pub v: u32,
    pub objects: Vec<ObjectInfo>,
    #[serde(default)]
    pub doors: Vec<DoorState>,
}

impl Message for ObjectsReply {
    const KIND: &'static str = "ObjectsReply";
    const MAX_BYTES: usize = 1024 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        check_count(&c, "objects", self.objects.len())?;
        check_count(&c, "doors", self.doors.len())?;
        for (i, o) in self.objects.iter().enumerate() {
            c.range(&format!("objects[{i}].mass"), o.mass.into(), 0.0, 10_000.0)?;
            o.position
                .check(&c, &format!("objects[{i}].position"), MAX_COORD_M)?;
        }
        Ok(())
    }
}

/// Collision counts by kind (onsets of contact, not contact steps).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CollisionCounts {
    pub robot_human: u64,
    pub robot_robot: u64,
    pub robot_static: u64,
}

impl CollisionCounts {
    /// All collisions.
    pub fn total(&self) -> u64 {
        self.robot_human + self.robot_robot + self.robot_static
    }
}

/// Reply of `world/metrics`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldMetrics {
    pub v: u32,
    pub step: u64,
    pub sim_time: f64,
    /// Wall-clock seconds the server has been stepping.
    pub wall_time: f64,
    /// `sim_time / wall_time`: 1.0 is real time (times `--time-scale`).
    pub time_ratio: f64,
    pub collisions: CollisionCounts,
    /// Smallest surface-to-surface distance between a human and a robot seen
    /// so far (m); `None` in a world without humans.
    pub min_human_robot_separation: Option<f32>,
    pub distance_travelled: BTreeMap<RobotId, f64>,
    pub commands_applied: u64,
    pub commands_rejected: u64,
    pub command_timeouts: u64,
    /// Robots stopped because their command's snapshot outlived the
    /// reaction time their gate allowed ([`crate::command::CommandBasis`]).
    #[serde(default)]
    pub stale_commands: u64,
}

impl Message for WorldMetrics {
    const KIND: &'static str = "WorldMetrics";
    const MAX_BYTES: usize = 1024 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        c.range("sim_time", self.sim_time, 0.0, 1e12)?;
        c.range("wall_time", self.wall_time, 0.0, 1e12)?;
        c.finite("time_ratio", self.time_ratio)
    }
}

/// An error reply to a query (`query.reply_err`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorReply {
    pub v: u32,
    pub error: String,
}

impl ErrorReply {
    /// An error reply saying `error`.
    pub fn new(error: impl Into<String>) -> Self {
        Self {
            v: PROTOCOL_VERSION,
            error: error.into(),
        }
    }
}

impl Message for ErrorReply {
    const KIND: &'static str = "ErrorReply";
    const MAX_BYTES: usize = 64 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        Ok(())
    }
}
