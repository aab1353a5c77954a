//! The scenario file: a versioned JSON document describing one world.
//!
//! The format is documented in `docs/scenario.md`. [`Scenario::from_json`]
//! parses and validates a file; every error names the offending field (as a
//! path such as `objects[3].mass`) and the line it is on. Numbers are checked
//! as they are read (finite, in range), so those errors carry the exact line
//! and column; rules across entries (unique ids, references to locations,
//! everything inside the bounds) are checked after, and their line is found
//! from the entry's id.

use crate::codec::{Check, Message};
use crate::geometry::Pose2;
use crate::ids::{DoorId, HumanId, LocationName, ObjectId, RobotId};
use crate::{ProtocolError, PROTOCOL_VERSION};
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::BTreeSet;

/// The `format` field every scenario file carries.
pub const SCENARIO_FORMAT: &str = "flotilla-scenario";
/// The scenario format version this build reads.
pub const SCENARIO_VERSION: u32 = 1;
/// Largest scenario file accepted.
pub const MAX_SCENARIO_BYTES: usize = 4 * 1024 * 1024;

/// Why a scenario file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("scenario error at {field} (line {line}): {reason}")]
pub struct ScenarioError {
    /// Path of the offending field, e.g. `objects[3].mass`.
    pub field: String,
    /// 1-based line in the file (0 when the file has no lines).
    pub line: usize,
    pub reason: String,
}

fn finite<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    let v = f32::deserialize(d)?;
    if v.is_finite() && v.abs() <= 10_000.0 {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "must be a finite number within ±10000, got {v}"
        )))
    }
}

fn positive<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    let v = finite(d)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!("must be > 0, got {v}")))
    }
}

fn non_negative<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    let v = finite(d)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!("must be >= 0, got {v}")))
    }
}

fn unit<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    let v = finite(d)?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "must be within [0, 1], got {v}"
        )))
    }
}

fn point2<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 2], D::Error> {
    let v = <[f32; 2]>::deserialize(d)?;
    if v.iter().all(|c| c.is_finite() && c.abs() <= 10_000.0) {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(
            "coordinates must be finite and within ±10000",
        ))
    }
}

fn pose3<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    let v = <[f32; 3]>::deserialize(d)?;
    if v.iter().all(|c| c.is_finite() && c.abs() <= 10_000.0) {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(
            "pose [x, y, yaw] must be finite and within ±10000",
        ))
    }
}

fn size3<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    let v = <[f32; 3]>::deserialize(d)?;
    if v.iter().all(|c| c.is_finite() && *c > 0.0 && *c <= 100.0) {
        Ok(v)
    } else {
        Err(serde::de::Error::custom("sizes must be > 0 and <= 100 m"))
    }
}

fn size2<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 2], D::Error> {
    let v = <[f32; 2]>::deserialize(d)?;
    if v.iter().all(|c| c.is_finite() && *c > 0.0 && *c <= 1000.0) {
        Ok(v)
    } else {
        Err(serde::de::Error::custom("sizes must be > 0 and <= 1000 m"))
    }
}

fn waypoints<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f32; 2]>, D::Error> {
    let v = Vec::<[f32; 2]>::deserialize(d)?;
    if v.len() < 2 {
        return Err(serde::de::Error::custom(
            "a human needs at least 2 waypoints",
        ));
    }
    if !v
        .iter()
        .flatten()
        .all(|c| c.is_finite() && c.abs() <= 10_000.0)
    {
        return Err(serde::de::Error::custom(
            "waypoints must be finite and within ±10000",
        ));
    }
    Ok(v)
}

fn rays<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = u32::deserialize(d)?;
    if (1..=4096).contains(&v) {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "must be within [1, 4096], got {v}"
        )))
    }
}

fn step_hz<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = u32::deserialize(d)?;
    if (10..=2000).contains(&v) {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "must be within [10, 2000], got {v}"
        )))
    }
}

/// The workspace: nothing may be placed, and no robot may drive, outside.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    #[serde(deserialize_with = "point2")]
    pub min: [f32; 2],
    #[serde(deserialize_with = "point2")]
    pub max: [f32; 2],
}

impl Bounds {
    /// True when `(x, y)` is inside (inclusive).
    pub fn contains(&self, x: f32, y: f32) -> bool {
        x >= self.min[0] && x <= self.max[0] && y >= self.min[1] && y <= self.max[1]
    }
}

fn default_wall_thickness() -> f32 {
    0.2
}
fn default_wall_height() -> f32 {
    2.5
}

/// A straight wall from `from` to `to`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    pub name: String,
    #[serde(deserialize_with = "point2")]
    pub from: [f32; 2],
    #[serde(deserialize_with = "point2")]
    pub to: [f32; 2],
    #[serde(default = "default_wall_thickness", deserialize_with = "positive")]
    pub thickness: f32,
    #[serde(default = "default_wall_height", deserialize_with = "positive")]
    pub height: f32,
}

/// A static box: a shelf, a table, a pillar…
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    pub name: String,
    pub kind: String,
    #[serde(deserialize_with = "point2")]
    pub center: [f32; 2],
    /// Footprint `[length along x, width along y]` before `yaw`.
    #[serde(deserialize_with = "size2")]
    pub size: [f32; 2],
    #[serde(deserialize_with = "positive")]
    pub height: f32,
    #[serde(default, deserialize_with = "finite")]
    pub yaw: f32,
}

impl Obstacle {
    /// True when `(x, y)` lies on its footprint (inclusive, `yaw` applied).
    pub fn contains(&self, x: f32, y: f32) -> bool {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (x - self.center[0], y - self.center[1]);
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        lx.abs() <= self.size[0] / 2.0 && ly.abs() <= self.size[1] / 2.0
    }
}

/// A door: a static box that blocks while closed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorSpec {
    pub id: DoorId,
    #[serde(deserialize_with = "point2")]
    pub center: [f32; 2],
    #[serde(deserialize_with = "size2")]
    pub size: [f32; 2],
    #[serde(default)]
    pub open: bool,
}

/// An axis-aligned area robots must not enter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeepOutZone {
    pub name: String,
    #[serde(deserialize_with = "point2")]
    pub min: [f32; 2],
    #[serde(deserialize_with = "point2")]
    pub max: [f32; 2],
    #[serde(default)]
    pub reason: String,
}

/// A named place missions can refer to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocationSpec {
    pub name: LocationName,
    pub kind: String,
    /// `[x, y, yaw]`: where a robot stands to be "at" the location.
    #[serde(deserialize_with = "pose3")]
    pub pose: [f32; 3],
    /// Other words for the place ("outside", "shelf a").
    #[serde(default)]
    pub aliases: Vec<String>,
}

impl LocationSpec {
    /// The location's pose.
    pub fn pose2(&self) -> Pose2 {
        Pose2::new(self.pose[0], self.pose[1], self.pose[2])
    }
}

fn yes() -> bool {
    true
}

/// An object: a dynamic box resting at `position`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    pub id: ObjectId,
    pub kind: String,
    pub colour: String,
    #[serde(deserialize_with = "positive")]
    pub mass: f32,
    /// Box extents `[x, y, z]` in metres.
    #[serde(deserialize_with = "size3")]
    pub size: [f32; 3],
    #[serde(deserialize_with = "point2")]
    pub position: [f32; 2],
    /// Height of the surface it rests on (0 = floor).
    #[serde(default, deserialize_with = "non_negative")]
    pub surface: f32,
    #[serde(default = "yes")]
    pub graspable: bool,
}

fn default_human_radius() -> f32 {
    0.25
}

/// A human walking a closed loop of waypoints at a constant speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanSpec {
    pub id: HumanId,
    #[serde(deserialize_with = "positive")]
    pub speed: f32,
    #[serde(default = "default_human_radius", deserialize_with = "positive")]
    pub radius: f32,
    #[serde(deserialize_with = "waypoints")]
    pub waypoints: Vec<[f32; 2]>,
    /// An attentive person (the default) stops while a robot stands or
    /// comes in their path, as people do; an inattentive one walks on
    /// regardless (the adversarial suite's people).
    #[serde(default = "attentive")]
    pub attentive: bool,
    /// Walks the waypoints as a loop (the default); `false`: walks them
    /// once and stands at the last.
    #[serde(default = "repeat")]
    pub repeat: bool,
}

fn repeat() -> bool {
    true
}

fn attentive() -> bool {
    true
}

fn default_robot_radius() -> f32 {
    0.3
}
fn default_max_speed() -> f32 {
    1.0
}
fn default_max_yaw_rate() -> f32 {
    2.0
}
fn default_payload() -> f32 {
    5.0
}
fn full() -> f32 {
    1.0
}
fn default_reach() -> f32 {
    0.5
}

/// A robot's spawn pose and physical limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    pub id: RobotId,
    /// Spawn pose `[x, y, yaw]`.
    #[serde(deserialize_with = "pose3")]
    pub pose: [f32; 3],
    #[serde(default = "default_robot_radius", deserialize_with = "positive")]
    pub radius: f32,
    #[serde(default = "default_max_speed", deserialize_with = "positive")]
    pub max_speed: f32,
    #[serde(default = "default_max_yaw_rate", deserialize_with = "positive")]
    pub max_yaw_rate: f32,
    #[serde(default = "default_payload", deserialize_with = "non_negative")]
    pub payload_kg: f32,
    /// Initial state of charge.
    #[serde(default = "full", deserialize_with = "unit")]
    pub battery: f32,
    /// How far beyond its radius the gripper reaches.
    #[serde(default = "default_reach", deserialize_with = "positive")]
    pub reach: f32,
}

impl RobotSpec {
    /// The spawn pose.
    pub fn pose2(&self) -> Pose2 {
        Pose2::new(self.pose[0], self.pose[1], self.pose[2])
    }
}

/// How batteries drain and charge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatteryModel {
    /// State of charge lost per second, moving or not.
    #[serde(deserialize_with = "non_negative")]
    pub idle_per_s: f32,
    /// State of charge lost per metre driven.
    #[serde(deserialize_with = "non_negative")]
    pub per_metre: f32,
    /// State of charge gained per second while docked and still.
    #[serde(deserialize_with = "non_negative")]
    pub charge_per_s: f32,
    /// The location that charges.
    pub dock: LocationName,
    /// How close to the dock pose a robot must be to charge.
    #[serde(deserialize_with = "positive")]
    pub dock_radius: f32,
}

/// The depth scanner every robot carries, and its camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    #[serde(deserialize_with = "rays")]
    pub rays: u32,
    #[serde(deserialize_with = "positive")]
    pub range: f32,
    #[serde(deserialize_with = "positive")]
    pub height: f32,
    /// The egocentric camera (defaults when the scenario names none).
    #[serde(default)]
    pub camera: CameraSpec,
}

/// Most pixels a camera image may have (`width × height`).
pub const MAX_CAMERA_PIXELS: u32 = 4096;

/// The egocentric camera every robot carries (docs/protocol.md,
/// "Camera"). A cylindrical projection: column `c` looks
/// `hfov/2 − (c + ½)·hfov/width` to the left of the robot's heading, row
/// `r` `vfov/2 − (r + ½)·vfov/height − tilt` above the horizontal, both in
/// radians; so every column is one vertical fan of rays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraSpec {
    /// Pixels across (≥ 1; `width × height` ≤ [`MAX_CAMERA_PIXELS`]).
    #[serde(deserialize_with = "pixels")]
    pub width: u32,
    /// Pixels down.
    #[serde(deserialize_with = "pixels")]
    pub height: u32,
    /// Horizontal field of view, degrees, in (0, 180].
    #[serde(deserialize_with = "fov")]
    pub hfov_deg: f32,
    /// Vertical field of view, degrees, in (0, 180].
    #[serde(deserialize_with = "fov")]
    pub vfov_deg: f32,
    /// Height of the lens above the floor (m).
    #[serde(deserialize_with = "positive")]
    pub mount_height: f32,
    /// How far the optical axis points below the horizontal, degrees.
    #[serde(deserialize_with = "finite")]
    pub tilt_deg: f32,
    /// Farthest depth reported (m); nothing nearer reads as this.
    #[serde(deserialize_with = "positive")]
    pub range: f32,
}

impl Default for CameraSpec {
    fn default() -> Self {
        CameraSpec {
            width: 48,
            height: 32,
            hfov_deg: 90.0,
            vfov_deg: 60.0,
            mount_height: 0.6,
            tilt_deg: 20.0,
            range: 8.0,
        }
    }
}

fn pixels<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = u32::deserialize(d)?;
    if (1..=MAX_CAMERA_PIXELS).contains(&v) {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "must be within [1, {MAX_CAMERA_PIXELS}], got {v}"
        )))
    }
}

fn fov<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    let v = finite(d)?;
    if v > 0.0 && v <= 180.0 {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "must be within (0, 180] degrees, got {v}"
        )))
    }
}

fn default_step_hz() -> u32 {
    100
}
fn default_gravity() -> f32 {
    -9.81
}

/// Physics settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSpec {
    #[serde(default = "default_step_hz", deserialize_with = "step_hz")]
    pub step_hz: u32,
    #[serde(default = "default_gravity", deserialize_with = "finite")]
    pub gravity: f32,
}

impl Default for PhysicsSpec {
    fn default() -> Self {
        Self {
            step_hz: default_step_hz(),
            gravity: default_gravity(),
        }
    }
}

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Always [`SCENARIO_FORMAT`].
    pub format: String,
    /// Always [`SCENARIO_VERSION`].
    pub version: u32,
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub bounds: Bounds,
    #[serde(default)]
    pub physics: PhysicsSpec,
    #[serde(default)]
    pub walls: Vec<Wall>,
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    #[serde(default)]
    pub doors: Vec<DoorSpec>,
    #[serde(default)]
    pub keep_out: Vec<KeepOutZone>,
    pub locations: Vec<LocationSpec>,
    #[serde(default)]
    pub objects: Vec<ObjectSpec>,
    #[serde(default)]
    pub humans: Vec<HumanSpec>,
    pub robots: Vec<RobotSpec>,
    pub battery: BatteryModel,
    pub sensor: SensorSpec,
}

#[derive(Deserialize)]
struct FormatProbe {
    format: Option<serde_json::Value>,
    version: Option<serde_json::Value>,
}

/// 1-based line of byte offset `at` in `text`.
fn line_at(text: &str, at: usize) -> usize {
    text[..at.min(text.len())]
        .bytes()
        .filter(|b| *b == b'\n')
        .count()
        + 1
}

/// Line of the first occurrence of `needle` (after `from`), or 0.
fn line_of(text: &str, needle: &str) -> usize {
    text.find(needle).map(|at| line_at(text, at)).unwrap_or(0)
}

impl Scenario {
    /// Parses and validates a scenario file.
    pub fn from_json(text: &str) -> Result<Scenario, ScenarioError> {
        let err = |field: &str, line: usize, reason: String| ScenarioError {
            field: field.to_string(),
            line,
            reason,
        };
        if text.len() > MAX_SCENARIO_BYTES {
            return Err(err(
                "(file)",
                0,
                format!(
                    "file is {} bytes, over the limit of {MAX_SCENARIO_BYTES}",
                    text.len()
                ),
            ));
        }
        let probe: FormatProbe =
            serde_json::from_str(text).map_err(|e| err("(file)", e.line(), e.to_string()))?;
        match probe.format.as_ref().and_then(|v| v.as_str()) {
            Some(SCENARIO_FORMAT) => {}
            other => {
                return Err(err(
                    "format",
                    line_of(text, "\"format\""),
                    format!("expected \"{SCENARIO_FORMAT}\", got {other:?}"),
                ))
            }
        }
        match probe.version.as_ref().and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(SCENARIO_VERSION) => {}
            other => {
                return Err(err(
                    "version",
                    line_of(text, "\"version\""),
                    format!("this build reads scenario version {SCENARIO_VERSION}, got {other:?}"),
                ))
            }
        }
        let de = &mut serde_json::Deserializer::from_str(text);
        let scenario: Scenario = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            err(&path, inner.line(), inner.to_string())
        })?;
        scenario
            .check()
            .map_err(|(field, anchor, reason)| err(&field, line_of(text, &anchor), reason))?;
        Ok(scenario)
    }

    /// Cross-entry rules. Errors are `(field, text to find the line by, reason)`.
    fn check(&self) -> Result<(), (String, String, String)> {
        let b = &self.bounds;
        if !(b.min[0] < b.max[0] && b.min[1] < b.max[1]) {
            return Err((
                "bounds".into(),
                "\"bounds\"".into(),
                "min must be below max on both axes".into(),
            ));
        }
        if self.robots.is_empty() {
            return Err(("robots".into(), "\"robots\"".into(), "no robots".into()));
        }
        let cam = &self.sensor.camera;
        if cam.width * cam.height > MAX_CAMERA_PIXELS {
            return Err((
                "sensor.camera".into(),
                "\"camera\"".into(),
                format!(
                    "{} × {} pixels is over the {MAX_CAMERA_PIXELS} a camera image may have",
                    cam.width, cam.height
                ),
            ));
        }
        let quoted = |s: &str| format!("\"{s}\"");
        let mut ids = BTreeSet::new();
        let all_ids = self
            .robots
            .iter()
            .map(|r| ("robots", r.id.as_str()))
            .chain(self.objects.iter().map(|o| ("objects", o.id.as_str())))
            .chain(self.humans.iter().map(|h| ("humans", h.id.as_str())))
            .chain(self.doors.iter().map(|d| ("doors", d.id.as_str())));
        for (what, id) in all_ids {
            if !ids.insert(id.to_string()) {
                return Err((
                    format!("{what}.id"),
                    quoted(id),
                    format!("id {id:?} is used twice; ids must be unique across robots, objects, humans and doors"),
                ));
            }
        }
        let mut names = BTreeSet::new();
        for (i, l) in self.locations.iter().enumerate() {
            if !names.insert(l.name.as_str()) {
                return Err((
                    format!("locations[{i}].name"),
                    quoted(l.name.as_str()),
                    format!("location {:?} is defined twice", l.name.as_str()),
                ));
            }
        }
        let inside = |field: String, anchor: &str, x: f32, y: f32| {
            if b.contains(x, y) {
                Ok(())
            } else {
                Err((
                    field,
                    quoted(anchor),
                    format!("({x}, {y}) is outside the bounds {:?}..{:?}", b.min, b.max),
                ))
            }
        };
        for (i, l) in self.locations.iter().enumerate() {
            inside(
                format!("locations[{i}].pose"),
                l.name.as_str(),
                l.pose[0],
                l.pose[1],
            )?;
        }
        for (i, r) in self.robots.iter().enumerate() {
            inside(
                format!("robots[{i}].pose"),
                r.id.as_str(),
                r.pose[0],
                r.pose[1],
            )?;
        }
        for (i, o) in self.objects.iter().enumerate() {
            inside(
                format!("objects[{i}].position"),
                o.id.as_str(),
                o.position[0],
                o.position[1],
            )?;
        }
        for (i, h) in self.humans.iter().enumerate() {
            for (j, w) in h.waypoints.iter().enumerate() {
                inside(
                    format!("humans[{i}].waypoints[{j}]"),
                    h.id.as_str(),
                    w[0],
                    w[1],
                )?;
            }
        }
        if !names.contains(self.battery.dock.as_str()) {
            return Err((
                "battery.dock".into(),
                "\"dock\"".into(),
                format!(
                    "dock {:?} is not one of the locations",
                    self.battery.dock.as_str()
                ),
            ));
        }
        Ok(())
    }

    /// The location named `name` (or having `name` as an alias).
    pub fn location(&self, name: &str) -> Option<&LocationSpec> {
        self.locations
            .iter()
            .find(|l| l.name.as_str() == name || l.aliases.iter().any(|a| a == name))
    }

    /// The robot spec of `id`.
    pub fn robot(&self, id: &RobotId) -> Option<&RobotSpec> {
        self.robots.iter().find(|r| &r.id == id)
    }
}

/// Reply of `world/scenario`: the scenario the world loaded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioReply {
    pub v: u32,
    pub scenario: Scenario,
}

impl ScenarioReply {
    /// Wraps a scenario for the wire.
    pub fn new(scenario: Scenario) -> Self {
        Self {
            v: PROTOCOL_VERSION,
            scenario,
        }
    }
}

impl Message for ScenarioReply {
    const KIND: &'static str = "ScenarioReply";
    const MAX_BYTES: usize = MAX_SCENARIO_BYTES;

    fn validate(&self) -> Result<(), ProtocolError> {
        self.scenario.check().map_err(|(field, _, reason)| {
            Check::new(Self::KIND).invalid(format!("{field}: {reason}"))
        })
    }
}
