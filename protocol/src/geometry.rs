//! Geometry on the wire. The world is z-up, metres and radians; planar
//! poses are `(x, y, yaw)` with yaw counter-clockwise from +x.

use crate::codec::Check;
use crate::ProtocolError;
use serde::{Deserialize, Serialize};

/// Largest coordinate magnitude the protocol admits, in metres.
pub const MAX_COORD_M: f64 = 10_000.0;

/// A planar pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Pose2 {
    pub x: f32,
    pub y: f32,
    pub yaw: f32,
}

impl Pose2 {
    /// A pose at `(x, y)` facing `yaw`.
    pub fn new(x: f32, y: f32, yaw: f32) -> Self {
        Self { x, y, yaw }
    }

    /// Euclidean distance between the positions of two poses.
    pub fn distance(&self, other: &Pose2) -> f32 {
        ((self.x - other.x).powi(2) + (self.y - other.y).powi(2)).sqrt()
    }

    pub(crate) fn check(&self, c: &Check, field: &str) -> Result<(), ProtocolError> {
        c.range(
            &format!("{field}.x"),
            self.x.into(),
            -MAX_COORD_M,
            MAX_COORD_M,
        )?;
        c.range(
            &format!("{field}.y"),
            self.y.into(),
            -MAX_COORD_M,
            MAX_COORD_M,
        )?;
        c.range(&format!("{field}.yaw"), self.yaw.into(), -100.0, 100.0)
    }
}

/// A planar velocity in the robot's body frame: `vx` forward, `vy` left,
/// `wz` yaw rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Twist2 {
    pub vx: f32,
    pub vy: f32,
    pub wz: f32,
}

/// Largest linear speed component the protocol admits (m/s). Robots clamp
/// to their own, much lower, limits; this bound only rejects nonsense.
pub const MAX_WIRE_SPEED: f64 = 20.0;
/// Largest yaw rate the protocol admits (rad/s).
pub const MAX_WIRE_YAW_RATE: f64 = 20.0;

impl Twist2 {
    /// Zero velocity.
    pub const ZERO: Twist2 = Twist2 {
        vx: 0.0,
        vy: 0.0,
        wz: 0.0,
    };

    /// A body-frame twist.
    pub fn new(vx: f32, vy: f32, wz: f32) -> Self {
        Self { vx, vy, wz }
    }

    /// Linear speed.
    pub fn speed(&self) -> f32 {
        (self.vx * self.vx + self.vy * self.vy).sqrt()
    }

    /// True when every component is exactly zero.
    pub fn is_zero(&self) -> bool {
        self.vx == 0.0 && self.vy == 0.0 && self.wz == 0.0
    }

    pub(crate) fn check(&self, c: &Check, field: &str) -> Result<(), ProtocolError> {
        let s = MAX_WIRE_SPEED;
        c.range(&format!("{field}.vx"), self.vx.into(), -s, s)?;
        c.range(&format!("{field}.vy"), self.vy.into(), -s, s)?;
        let w = MAX_WIRE_YAW_RATE;
        c.range(&format!("{field}.wz"), self.wz.into(), -w, w)
    }
}

/// A point in 3-D.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Point3 {
    pub x: f32,
    pub y: f32,
    pub z: f32,
}

impl Point3 {
    pub(crate) fn check(&self, c: &Check, field: &str, bound: f64) -> Result<(), ProtocolError> {
        c.range(&format!("{field}.x"), self.x.into(), -bound, bound)?;
        c.range(&format!("{field}.y"), self.y.into(), -bound, bound)?;
        c.range(&format!("{field}.z"), self.z.into(), -bound, bound)
    }
}

/// A unit quaternion `(w, x, y, z)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quat {
    pub w: f32,
    pub x: f32,
    pub y: f32,
    pub z: f32,
}

impl Default for Quat {
    fn default() -> Self {
        Quat {
            w: 1.0,
            x: 0.0,
            y: 0.0,
            z: 0.0,
        }
    }
}

impl Quat {
    pub(crate) fn check(&self, c: &Check, field: &str) -> Result<(), ProtocolError> {
        for (n, v) in [("w", self.w), ("x", self.x), ("y", self.y), ("z", self.z)] {
            c.range(&format!("{field}.{n}"), v.into(), -1.01, 1.01)?;
        }
        Ok(())
    }
}
