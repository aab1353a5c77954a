//! The colliders of a scenario's fixed geometry and of its robots and
//! people, built in one place so the shared world (`sim_world::World`) and
//! every agent's local copy of it ([`crate::mirror`]) have exactly the same
//! shapes.

use flotilla_protocol::scenario::{Bounds, DoorSpec, KeepOutZone, Obstacle, Wall};
use rapier3d::parry::query::ShapeCastOptions;
use rapier3d::prelude::*;
use std::f32::consts::FRAC_PI_2;

/// Height of a robot's body (m).
pub const ROBOT_HEIGHT: f32 = 0.5;
/// Clearance between a robot's body and the floor (m).
pub const ROBOT_GROUND_CLEARANCE: f32 = 0.02;
/// Height of a human's body (m).
pub const HUMAN_HEIGHT: f32 = 1.7;
/// Height of the virtual walls that stand for keep-out zones and the
/// workspace bounds in an agent's mirror (m).
pub const VIRTUAL_WALL_HEIGHT: f32 = 3.0;
/// Thickness of a workspace-bound wall (m).
pub const BOUND_THICKNESS: f32 = 0.2;

/// A cylinder's axis is y; this stands it on the floor.
pub fn upright() -> Rotation {
    Rotation::from_rotation_x(FRAC_PI_2)
}

/// A rotation about the vertical.
pub fn yaw_rot(yaw: f32) -> Rotation {
    Rotation::from_rotation_z(yaw)
}

/// A wall segment with its thickness, capped at both ends.
pub fn wall(w: &Wall) -> ColliderBuilder {
    let (dx, dy) = (w.to[0] - w.from[0], w.to[1] - w.from[1]);
    let len = (dx * dx + dy * dy).sqrt();
    let c = Vector::new(
        (w.from[0] + w.to[0]) / 2.0,
        (w.from[1] + w.to[1]) / 2.0,
        w.height / 2.0,
    );
    ColliderBuilder::cuboid(
        len / 2.0 + w.thickness / 2.0,
        w.thickness / 2.0,
        w.height / 2.0,
    )
    .position(Pose::from_parts(c, yaw_rot(dy.atan2(dx))))
}

/// A shelf, rack, pillar or bench.
pub fn obstacle(o: &Obstacle) -> ColliderBuilder {
    let c = Vector::new(o.center[0], o.center[1], o.height / 2.0);
    ColliderBuilder::cuboid(o.size[0] / 2.0, o.size[1] / 2.0, o.height / 2.0)
        .position(Pose::from_parts(c, yaw_rot(o.yaw)))
}

/// A door leaf (enabled while the door is closed).
pub fn door(d: &DoorSpec) -> ColliderBuilder {
    ColliderBuilder::cuboid(d.size[0] / 2.0, d.size[1] / 2.0, 1.0)
        .translation(Vector::new(d.center[0], d.center[1], 1.0))
        .enabled(!d.open)
}

/// A keep-out zone as a virtual block (mirror only: the shared world lets
/// robots drive in, the gate does not).
pub fn keep_out(z: &KeepOutZone) -> ColliderBuilder {
    let (hx, hy) = ((z.max[0] - z.min[0]) / 2.0, (z.max[1] - z.min[1]) / 2.0);
    ColliderBuilder::cuboid(hx, hy, VIRTUAL_WALL_HEIGHT / 2.0).translation(Vector::new(
        z.min[0] + hx,
        z.min[1] + hy,
        VIRTUAL_WALL_HEIGHT / 2.0,
    ))
}

/// The four virtual walls just outside the workspace bounds.
pub fn bounds(b: &Bounds) -> [ColliderBuilder; 4] {
    let t = BOUND_THICKNESS / 2.0;
    let h = VIRTUAL_WALL_HEIGHT / 2.0;
    let (w, d) = (b.max[0] - b.min[0], b.max[1] - b.min[1]);
    let (cx, cy) = ((b.min[0] + b.max[0]) / 2.0, (b.min[1] + b.max[1]) / 2.0);
    [
        ColliderBuilder::cuboid(w / 2.0 + 2.0 * t, t, h).translation(Vector::new(
            cx,
            b.min[1] - t,
            h,
        )),
        ColliderBuilder::cuboid(w / 2.0 + 2.0 * t, t, h).translation(Vector::new(
            cx,
            b.max[1] + t,
            h,
        )),
        ColliderBuilder::cuboid(t, d / 2.0 + 2.0 * t, h).translation(Vector::new(
            b.min[0] - t,
            cy,
            h,
        )),
        ColliderBuilder::cuboid(t, d / 2.0 + 2.0 * t, h).translation(Vector::new(
            b.max[0] + t,
            cy,
            h,
        )),
    ]
}

/// A robot's hull: an upright cylinder of its radius.
pub fn robot_shape(radius: f32) -> SharedShape {
    SharedShape::cylinder(ROBOT_HEIGHT / 2.0, radius)
}

/// Where a robot's hull sits relative to its floor point.
pub fn robot_offset() -> Pose {
    Pose::from_parts(
        Vector::new(0.0, 0.0, ROBOT_GROUND_CLEARANCE + ROBOT_HEIGHT / 2.0),
        upright(),
    )
}

/// The world pose of a robot hull whose floor point is `(x, y)`.
pub fn robot_hull_at(x: f32, y: f32) -> Pose {
    Pose::from_parts(
        Vector::new(x, y, ROBOT_GROUND_CLEARANCE + ROBOT_HEIGHT / 2.0),
        upright(),
    )
}

/// A person: an upright cylinder of their radius.
pub fn human_shape(radius: f32) -> SharedShape {
    SharedShape::cylinder(HUMAN_HEIGHT / 2.0, radius)
}

/// Where a person's body sits relative to their floor point.
pub fn human_offset() -> Pose {
    Pose::from_parts(
        Vector::new(0.0, 0.0, HUMAN_HEIGHT / 2.0 + ROBOT_GROUND_CLEARANCE),
        upright(),
    )
}

/// How every hull sweep is cast (the world's motion and the mirror's
/// look-ahead alike): the motion is the cast velocity over one time unit;
/// a hull already touching something and moving away is not stopped.
pub fn sweep_options() -> ShapeCastOptions {
    ShapeCastOptions {
        max_time_of_impact: 1.0,
        target_distance: 0.0,
        stop_at_penetration: false,
        compute_impact_geometry_on_penetration: true,
    }
}
