//! The world model: a rapier3d physics world built from a [`Scenario`].
//!
//! Robots are kinematic bodies driven by body-frame velocity commands (clamped
//! to each robot's limits). Each step a robot's collider is swept along its
//! motion: a robot stops at the first wall, shelf, closed door, person or
//! robot in its way, and the contact is recorded as a collision. Humans are
//! kinematic bodies walking their waypoint loops; an attentive one (the
//! default) stops while a robot is in their path ahead ([`YIELD_AHEAD_M`]),
//! steps aside after a while, and turns to their next waypoint when a
//! robot stands at the end of the leg or when robots have held them up
//! for [`PERSON_GIVES_UP_S`]; an inattentive one walks on regardless.
//! Objects are dynamic bodies; a held object follows its gripper as a
//! kinematic sensor and becomes dynamic again when placed; one the physics
//! loses (through the floor, out of the world) is put back where it lay.
//!
//! The model is pure: no clock, no I/O. The same scenario and the same
//! command sequence give bit-identical [`WorldState`]s.

use crate::shapes;
use flotilla_protocol::command::{CommandBasis, GripperCommand, RobotCommand};
use flotilla_protocol::event::{Body, CollisionKind, EventKind, WorldEvent};
use flotilla_protocol::geometry::{Point3, Pose2, Quat as WireQuat, Twist2};
use flotilla_protocol::ids::{ObjectId, RobotId};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::{
    CollisionCounts, DepthScan, DoorState, GripperState, HumanState, LocationInfo, ObjectInfo,
    ObjectState, Observation, RobotState, WorldState,
};
use flotilla_protocol::PROTOCOL_VERSION;
use rapier3d::prelude::*;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::f32::consts::PI;

pub use crate::shapes::{HUMAN_HEIGHT, ROBOT_GROUND_CLEARANCE, ROBOT_HEIGHT};
/// Mass of a robot for the contact-force model (kg).
pub const ROBOT_MASS_KG: f32 = 60.0;
/// Body mass of a person for the contact-force model (kg, ISO/TS 15066).
pub const HUMAN_MASS_KG: f32 = 75.0;
/// Stiffness of a robot's bumper for the contact-force model (N/m).
pub const BUMPER_STIFFNESS_N_PER_M: f32 = 10_000.0;
/// Gap a blocked robot keeps to what blocked it (m).
pub const CONTACT_SKIN: f32 = 0.002;
/// Height at which a held object is carried (m).
pub const CARRY_HEIGHT: f32 = 0.7;
/// An object set down on a raised surface lies at least this far inside
/// its edges, and this far from the objects already there (m).
pub const SET_DOWN_INSET_M: f32 = 0.03;
/// Distances beyond a robot's front where it may set an object down on a
/// raised surface: from the first, in steps of the second, up to its reach.
const SET_DOWN_STEPS_M: [f32; 2] = [0.15, 0.05];
/// Offsets to the side of the robot's heading tried at each distance (m).
const SET_DOWN_SIDES_M: [f32; 5] = [0.0, 0.15, -0.15, 0.3, -0.3];
pub use flotilla_protocol::reach::{DOOR_REACH, MAX_GRASP_HEIGHT};
/// An attentive person stops while a robot's hull is within this gap
/// ahead of them, across their width plus [`YIELD_SIDE_M`] (m).
pub const YIELD_AHEAD_M: f32 = 0.6;
/// Lateral slack of the path a person keeps clear (m).
pub const YIELD_SIDE_M: f32 = 0.15;
/// A person who stopped for a robot walks on only once it is this much
/// farther than [`YIELD_AHEAD_M`] (no inching toward it)…
pub const YIELD_RESUME_M: f32 = 0.3;
/// …or, after waiting this long (s), steps aside — across their path, away
/// from the robot, at half their speed — until it is out of their way.
pub const YIELD_WAIT_S: f32 = 1.5;
/// A person stepping aside goes on until they pass the robot this far
/// (surface gap across their path, m).
pub const YIELD_PASS_M: f32 = 0.5;
/// A robot slower than this at the dock charges (m/s).
pub const CHARGE_MAX_SPEED: f32 = 0.05;

/// Why a world could not be built or a command not applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    #[error("unknown robot {0:?}: the scenario has no robot with that id")]
    UnknownRobot(String),
}

/// What happened to a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Applied {
    /// The command is now in force.
    Yes,
    /// A newer command (higher `seq`) is already in force; ignored.
    Stale,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
enum Ent {
    Robot(usize),
    Human(usize),
    Static(usize),
    Door(usize),
    Object(usize),
    Floor,
}

struct Robot {
    body: RigidBodyHandle,
    id: RobotId,
    radius: f32,
    max_speed: f32,
    max_yaw_rate: f32,
    payload: f32,
    reach: f32,
    pose: Pose2,
    cmd: Twist2,
    applied: Twist2,
    last_seq: Option<u64>,
    gripper: GripperState,
    held: Option<usize>,
    battery: f32,
    empty: bool,
    charging: bool,
    cmd_timed_out: bool,
    /// The snapshot step and reaction time of the command in force.
    cmd_basis: Option<CommandBasis>,
    odometer: f64,
}

struct Human {
    body: RigidBodyHandle,
    attentive: bool,
    spec_speed: f32,
    radius: f32,
    waypoints: Vec<[f32; 2]>,
    target: usize,
    /// Walks the loop again and again (else stands at its last waypoint).
    repeat: bool,
    /// Walked its waypoints once (not `repeat`): stands where it ended.
    ended: bool,
    pose: Pose2,
    vel: [f32; 2],
    /// How long this person has been waiting for a robot (s).
    waiting: f32,
    /// Closest it has been to its current waypoint (m), and for how long
    /// it has got no closer while yielding (s).
    best: f32,
    held_up: f32,
}

/// An attentive person who has yielded this long (s) without getting any
/// closer to their waypoint (hemmed in by robots that wait for them, or
/// stepping aside one way and back as robots on both sides take turns
/// being the nearest) gives that waypoint up and heads for the next, as
/// people do where their way is taken.
pub const PERSON_GIVES_UP_S: f32 = 8.0;

impl Human {
    /// On to the next waypoint of the loop; at the last one of a walk
    /// that does not repeat, it ends there.
    fn next_waypoint(&mut self) {
        self.best = f32::INFINITY;
        self.held_up = 0.0;
        if !self.repeat && self.target + 1 == self.waypoints.len() {
            self.ended = true;
        } else {
            self.target = (self.target + 1) % self.waypoints.len();
        }
    }
}

struct Object {
    body: RigidBodyHandle,
    collider: ColliderHandle,
    half_z: f32,
    held_by: Option<usize>,
    /// Where it last lay (or was carried) inside the world, above the
    /// floor: where it is put back if the physics loses it.
    rest: [f32; 2],
}

struct Door {
    collider: ColliderHandle,
    open: bool,
}

/// The shared physics world.
pub struct World {
    scenario: Scenario,
    pw: PhysicsWorld,
    robots: Vec<Robot>,
    humans: Vec<Human>,
    objects: Vec<Object>,
    doors: Vec<Door>,
    static_names: Vec<String>,
    entities: HashMap<ColliderHandle, Ent>,
    robot_shape: Vec<SharedShape>,
    contacts: BTreeSet<(Ent, Ent)>,
    step: u64,
    dt: f32,
    events: Vec<WorldEvent>,
    next_event_seq: u64,
    collisions: CollisionCounts,
    min_separation: Option<f32>,
    commands_applied: u64,
    commands_rejected: u64,
    command_timeouts: u64,
    stale_commands: u64,
    objects_recovered: u64,
    camera: crate::camera::Camera,
}

/// An object whose centre is this far below the floor's top (m) fell
/// through it.
pub const LOST_BELOW_FLOOR_M: f32 = -0.02;

use crate::shapes::{upright, yaw_rot};

fn wrap_angle(a: f32) -> f32 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a < -PI {
        a += 2.0 * PI;
    }
    a
}

impl World {
    /// Builds the world of `scenario` (already validated by
    /// [`Scenario::from_json`]).
    pub fn new(scenario: Scenario) -> World {
        let camera = crate::camera::Camera::new(&scenario);
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vector::new(0.0, 0.0, scenario.physics.gravity);
        let dt = 1.0 / scenario.physics.step_hz as f32;
        pw.integration_parameters.dt = dt;
        let mut entities = HashMap::new();
        let mut static_names = Vec::new();

        // Floor: a slab whose top is z = 0, over the bounds plus a margin,
        // 1 m thick: an object pressed into a thin slab (between a robot's
        // body and the floor) past its middle was pushed out through its
        // bottom and fell for ever.
        let b = &scenario.bounds;
        let (cx, cy) = ((b.min[0] + b.max[0]) / 2.0, (b.min[1] + b.max[1]) / 2.0);
        let (hx, hy) = (
            (b.max[0] - b.min[0]) / 2.0 + 1.0,
            (b.max[1] - b.min[1]) / 2.0 + 1.0,
        );
        let floor = pw.insert_collider(
            ColliderBuilder::cuboid(hx, hy, 0.5).translation(Vector::new(cx, cy, -0.5)),
            None,
        );
        entities.insert(floor, Ent::Floor);

        for w in &scenario.walls {
            let h = pw.insert_collider(shapes::wall(w), None);
            entities.insert(h, Ent::Static(static_names.len()));
            static_names.push(w.name.clone());
        }
        for o in &scenario.obstacles {
            let h = pw.insert_collider(shapes::obstacle(o), None);
            entities.insert(h, Ent::Static(static_names.len()));
            static_names.push(o.name.clone());
        }
        let mut doors = Vec::new();
        for (i, d) in scenario.doors.iter().enumerate() {
            let h = pw.insert_collider(shapes::door(d), None);
            entities.insert(h, Ent::Door(i));
            doors.push(Door {
                collider: h,
                open: d.open,
            });
        }

        let mut robots = Vec::new();
        let mut robot_shape = Vec::new();
        for (i, r) in scenario.robots.iter().enumerate() {
            let pose = r.pose2();
            let body = pw.insert_body(
                RigidBodyBuilder::kinematic_position_based()
                    .can_sleep(false)
                    .pose(Pose::from_parts(
                        Vector::new(pose.x, pose.y, 0.0),
                        yaw_rot(pose.yaw),
                    )),
            );
            let shape = shapes::robot_shape(r.radius);
            let collider = pw.insert_collider(
                ColliderBuilder::new(shape.clone())
                    .position(shapes::robot_offset())
                    .active_collision_types(ActiveCollisionTypes::all()),
                Some(body),
            );
            entities.insert(collider, Ent::Robot(i));
            robot_shape.push(shape);
            robots.push(Robot {
                body,
                id: r.id.clone(),
                radius: r.radius,
                max_speed: r.max_speed,
                max_yaw_rate: r.max_yaw_rate,
                payload: r.payload_kg,
                reach: r.reach,
                pose,
                cmd: Twist2::ZERO,
                applied: Twist2::ZERO,
                last_seq: None,
                gripper: GripperState::Open,
                held: None,
                battery: r.battery,
                empty: false,
                charging: false,
                cmd_timed_out: false,
                cmd_basis: None,
                odometer: 0.0,
            });
        }

        let mut humans = Vec::new();
        for (i, h) in scenario.humans.iter().enumerate() {
            let start = h.waypoints[0];
            let body = pw.insert_body(
                RigidBodyBuilder::kinematic_position_based()
                    .can_sleep(false)
                    .translation(Vector::new(start[0], start[1], 0.0)),
            );
            let c = pw.insert_collider(
                ColliderBuilder::new(shapes::human_shape(h.radius))
                    .position(shapes::human_offset())
                    .active_collision_types(ActiveCollisionTypes::all()),
                Some(body),
            );
            entities.insert(c, Ent::Human(i));
            humans.push(Human {
                body,
                attentive: h.attentive,
                spec_speed: h.speed,
                radius: h.radius,
                waypoints: h.waypoints.clone(),
                waiting: 0.0,
                best: f32::INFINITY,
                held_up: 0.0,
                target: 1,
                repeat: h.repeat,
                ended: false,
                pose: Pose2::new(start[0], start[1], 0.0),
                vel: [0.0, 0.0],
            });
        }

        // No body sleeps (kept from an attempt to avoid a rapier 0.36.1
        // island-manager panic, island.rs:54 "note, new id"; the panic was
        // seen again with it, so `step` also recovers from it, see
        // `rebuild_physics`).
        let mut objects = Vec::new();
        for (i, o) in scenario.objects.iter().enumerate() {
            let half = [o.size[0] / 2.0, o.size[1] / 2.0, o.size[2] / 2.0];
            let body = pw.insert_body(RigidBodyBuilder::dynamic().can_sleep(false).translation(
                Vector::new(o.position[0], o.position[1], o.surface + half[2]),
            ));
            let c = pw.insert_collider(
                ColliderBuilder::cuboid(half[0], half[1], half[2])
                    .mass(o.mass)
                    .friction(0.8),
                Some(body),
            );
            entities.insert(c, Ent::Object(i));
            objects.push(Object {
                body,
                collider: c,
                half_z: half[2],
                held_by: None,
                rest: [o.position[0], o.position[1]],
            });
        }

        // Build the broad phase now so queries work before the first step.
        pw.detect_collisions(&(), &());
        World {
            scenario,
            pw,
            robots,
            humans,
            objects,
            doors,
            static_names,
            entities,
            robot_shape,
            contacts: BTreeSet::new(),
            step: 0,
            dt,
            events: Vec::new(),
            next_event_seq: 0,
            collisions: CollisionCounts::default(),
            min_separation: None,
            commands_applied: 0,
            commands_rejected: 0,
            command_timeouts: 0,
            stale_commands: 0,
            objects_recovered: 0,
            camera,
        }
    }

    /// The scenario this world was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Simulated seconds per step.
    pub fn dt(&self) -> f32 {
        self.dt
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Simulated time in seconds.
    pub fn sim_time(&self) -> f64 {
        self.step as f64 / f64::from(self.scenario.physics.step_hz)
    }

    fn robot_index(&self, id: &RobotId) -> Result<usize, WorldError> {
        self.robots
            .iter()
            .position(|r| &r.id == id)
            .ok_or_else(|| WorldError::UnknownRobot(id.to_string()))
    }

    /// Ids of the robots, in scenario order.
    pub fn robot_ids(&self) -> impl Iterator<Item = &RobotId> {
        self.robots.iter().map(|r| &r.id)
    }

    /// Records an event (stamped with this world's step and time).
    pub fn push_event(&mut self, event: EventKind) {
        if let EventKind::CommandRejected { .. } = event {
            self.commands_rejected += 1;
        }
        self.events.push(WorldEvent {
            v: PROTOCOL_VERSION,
            seq: self.next_event_seq,
            step: self.step,
            sim_time: self.sim_time(),
            event,
        });
        self.next_event_seq += 1;
    }

    /// Takes the events recorded since the last call.
    pub fn take_events(&mut self) -> Vec<WorldEvent> {
        std::mem::take(&mut self.events)
    }

    /// Applies a (decoded, validated) command. Velocities are clamped to the
    /// robot's limits; gripper and door actions take effect at once.
    pub fn apply_command(&mut self, cmd: &RobotCommand) -> Result<Applied, WorldError> {
        let i = self.robot_index(&cmd.robot)?;
        let r = &mut self.robots[i];
        if r.last_seq.is_some_and(|s| cmd.seq <= s) {
            return Ok(Applied::Stale);
        }
        r.last_seq = Some(cmd.seq);
        let mut t = cmd.twist;
        let speed = t.speed();
        if speed > r.max_speed {
            let k = r.max_speed / speed;
            t.vx *= k;
            t.vy *= k;
        }
        t.wz = t.wz.clamp(-r.max_yaw_rate, r.max_yaw_rate);
        r.cmd = t;
        r.cmd_timed_out = false;
        r.cmd_basis = cmd.basis;
        self.commands_applied += 1;
        // Decided on a snapshot already too old: the move does not start.
        self.expire_stale(i);
        if let Some(g) = cmd.gripper {
            self.gripper(i, g);
        }
        if let Some(d) = &cmd.door {
            self.door(i, d.door.as_str(), d.open);
        }
        Ok(Applied::Yes)
    }

    /// Age (ms of world time) of a command's snapshot now; a basis ahead of
    /// this world (another world's, before a restart) counts as too old.
    fn basis_age_ms(&self, b: &CommandBasis) -> u64 {
        if b.step > self.step {
            return u64::MAX;
        }
        (self.step - b.step) * 1000 / u64::from(self.scenario.physics.step_hz.max(1))
    }

    /// Stops robot `i` when the snapshot its moving command was decided on
    /// is older than the reaction time its gate allowed.
    fn expire_stale(&mut self, i: usize) {
        let r = &self.robots[i];
        let Some(b) = r.cmd_basis else {
            return;
        };
        if r.cmd.is_zero() {
            return;
        }
        let age = self.basis_age_ms(&b);
        if age <= u64::from(b.reaction_ms) {
            return;
        }
        let r = &mut self.robots[i];
        r.cmd = Twist2::ZERO;
        let robot = r.id.clone();
        self.stale_commands += 1;
        self.push_event(EventKind::StaleCommand {
            robot,
            age_ms: age.min(u64::from(u32::MAX)),
            reaction_ms: b.reaction_ms,
        });
    }

    /// Robots stopped so far because their command's snapshot outlived its
    /// reaction time.
    pub fn stale_commands(&self) -> u64 {
        self.stale_commands
    }

    /// Stops robot `id` because its commands went stale.
    pub fn command_timeout(&mut self, id: &RobotId, after_ms: u64) -> Result<(), WorldError> {
        let i = self.robot_index(id)?;
        let r = &mut self.robots[i];
        if r.cmd_timed_out {
            return Ok(());
        }
        let was_moving = !r.cmd.is_zero();
        r.cmd = Twist2::ZERO;
        r.cmd_timed_out = true;
        if was_moving {
            self.command_timeouts += 1;
            self.push_event(EventKind::CommandTimeout {
                robot: id.clone(),
                after_ms,
            });
        }
        Ok(())
    }

    fn front_point(&self, i: usize, extra: f32) -> (f32, f32) {
        let r = &self.robots[i];
        let d = r.radius + extra;
        (
            r.pose.x + d * r.pose.yaw.cos(),
            r.pose.y + d * r.pose.yaw.sin(),
        )
    }

    fn object_xy(&self, o: usize) -> Vector {
        self.pw.bodies[self.objects[o].body].translation()
    }

    /// The nearest graspable, free object within reach of robot `i`.
    fn reachable_object(&self, i: usize) -> Option<usize> {
        let r = &self.robots[i];
        let candidates = self
            .scenario
            .objects
            .iter()
            .enumerate()
            .filter(|(o, spec)| spec.graspable && self.objects[*o].held_by.is_none())
            .map(|(o, _)| {
                let p = self.object_xy(o);
                (o, [p.x, p.y, p.z])
            });
        flotilla_protocol::reach::grasp_choice(
            [r.pose.x, r.pose.y],
            r.pose.yaw,
            r.radius,
            r.reach,
            candidates,
        )
    }

    fn reachable_door(&self, i: usize) -> Option<usize> {
        let r = &self.robots[i];
        self.scenario
            .doors
            .iter()
            .enumerate()
            .map(|(k, d)| (k, (d.center[0] - r.pose.x).hypot(d.center[1] - r.pose.y)))
            .filter(|(_, dist)| *dist <= DOOR_REACH)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k)
    }

    fn gripper(&mut self, i: usize, g: GripperCommand) {
        let id = self.robots[i].id.clone();
        match g {
            GripperCommand::Close => {
                if self.robots[i].gripper == GripperState::Closed {
                    return;
                }
                self.robots[i].gripper = GripperState::Closed;
                let Some(o) = self.reachable_object(i) else {
                    self.push_event(EventKind::GraspFailed {
                        robot: id,
                        reason: "no graspable object within reach".into(),
                    });
                    return;
                };
                let spec = &self.scenario.objects[o];
                if spec.mass > self.robots[i].payload {
                    let reason = format!(
                        "{} weighs {} kg, over this robot's payload of {} kg",
                        spec.id, spec.mass, self.robots[i].payload
                    );
                    self.push_event(EventKind::GraspFailed { robot: id, reason });
                    return;
                }
                let object = spec.id.clone();
                let ob = &mut self.objects[o];
                ob.held_by = Some(i);
                let (body, collider) = (ob.body, ob.collider);
                self.pw.bodies[body].set_body_type(RigidBodyType::KinematicPositionBased, true);
                self.pw.colliders[collider].set_sensor(true);
                self.robots[i].held = Some(o);
                self.carry(i);
                self.push_event(EventKind::Grasped { robot: id, object });
            }
            GripperCommand::Open => {
                self.robots[i].gripper = GripperState::Open;
                let Some(o) = self.robots[i].held.take() else {
                    return;
                };
                let (x, y, surface) = self.set_down_point(i, o);
                let ob = &mut self.objects[o];
                ob.held_by = None;
                let (body, collider, half_z) = (ob.body, ob.collider, ob.half_z);
                let rb = &mut self.pw.bodies[body];
                rb.set_body_type(RigidBodyType::Dynamic, true);
                rb.set_position(
                    Pose::from_parts(
                        Vector::new(x, y, surface + half_z + 0.001),
                        Rotation::IDENTITY,
                    ),
                    true,
                );
                rb.set_linvel(Vector::ZERO, true);
                rb.set_angvel(Vector::ZERO, true);
                self.pw.colliders[collider].set_sensor(false);
                let object = self.scenario.objects[o].id.clone();
                self.push_event(EventKind::Released { robot: id, object });
            }
        }
    }

    /// Where robot `i` sets object `o` down as its gripper opens. On a
    /// raised surface the arm reaches (a table's or a bench's top, at most
    /// [`MAX_GRASP_HEIGHT`]) when there is one in front of it: the nearest
    /// spot, then the nearest beside it, where the object's whole footprint
    /// lies on that surface clear of the objects already there, and from
    /// where the robot could take it again. Else in front of the gripper,
    /// on the floor: a surface higher than any gripper reaches (a rack's
    /// top) is not one it could be over, so the object comes down nearer,
    /// in front of the obstacle's face.
    fn set_down_point(&self, i: usize, o: usize) -> (f32, f32, f32) {
        let r = &self.robots[i];
        let size = self.scenario.objects[o].size;
        let (hx, hy) = (
            size[0] / 2.0 + SET_DOWN_INSET_M,
            size[1] / 2.0 + SET_DOWN_INSET_M,
        );
        let (s, c) = r.pose.yaw.sin_cos();
        let range = flotilla_protocol::reach::grasp_range(r.radius, r.reach);
        let mut extra = SET_DOWN_STEPS_M[0];
        while extra <= r.reach + 1e-4 {
            for side in SET_DOWN_SIDES_M {
                let d = r.radius + extra;
                if d.hypot(side) > range - SET_DOWN_INSET_M {
                    continue;
                }
                let (x, y) = (r.pose.x + d * c - side * s, r.pose.y + d * s + side * c);
                let h = self.surface_height(x, y);
                if h <= 0.0 || h > MAX_GRASP_HEIGHT {
                    continue;
                }
                let level = [(-hx, -hy), (hx, -hy), (-hx, hy), (hx, hy)]
                    .into_iter()
                    .all(|(dx, dy)| (self.surface_height(x + dx, y + dy) - h).abs() < 0.01);
                if level && !self.footprint_taken(o, x, y) {
                    return (x, y, h);
                }
            }
            extra += SET_DOWN_STEPS_M[1];
        }
        [0.15, 0.1, 0.05, 0.0, -0.05, -0.1]
            .into_iter()
            .map(|extra| {
                let (x, y) = self.front_point(i, extra);
                (x, y, self.surface_height(x, y))
            })
            .find(|(_, _, h)| *h <= MAX_GRASP_HEIGHT)
            .unwrap_or_else(|| {
                let (x, y) = self.front_point(i, 0.15);
                (x, y, self.surface_height(x, y))
            })
    }

    /// Whether object `o`'s footprint centred at `(x, y)` would overlap a
    /// free object lying there (axis-aligned footprints, with a gap).
    fn footprint_taken(&self, o: usize, x: f32, y: f32) -> bool {
        let me = self.scenario.objects[o].size;
        self.scenario.objects.iter().enumerate().any(|(k, spec)| {
            if k == o || self.objects[k].held_by.is_some() {
                return false;
            }
            let p = self.object_xy(k);
            (p.x - x).abs() < (me[0] + spec.size[0]) / 2.0 + SET_DOWN_INSET_M
                && (p.y - y).abs() < (me[1] + spec.size[1]) / 2.0 + SET_DOWN_INSET_M
        })
    }

    /// Height of the highest static surface under `(x, y)` (0 = floor).
    fn surface_height(&self, x: f32, y: f32) -> f32 {
        let q = self
            .pw
            .query_pipeline_with_filter(QueryFilter::only_fixed().exclude_sensors());
        let ray = Ray::new(Vector::new(x, y, 3.0), Vector::new(0.0, 0.0, -1.0));
        match q.cast_ray(&ray, 4.0, true) {
            Some((_, toi)) => (3.0 - toi).max(0.0),
            None => 0.0,
        }
    }

    fn carry(&mut self, i: usize) {
        let Some(o) = self.robots[i].held else { return };
        let (x, y) = self.front_point(i, 0.05);
        let yaw = self.robots[i].pose.yaw;
        let body = self.objects[o].body;
        self.pw.bodies[body].set_next_kinematic_position(Pose::from_parts(
            Vector::new(x, y, CARRY_HEIGHT),
            yaw_rot(yaw),
        ));
    }

    fn door(&mut self, i: usize, door: &str, open: bool) {
        let robot = self.robots[i].id.clone();
        let Some(k) = self
            .scenario
            .doors
            .iter()
            .position(|d| d.id.as_str() == door)
        else {
            let door = flotilla_protocol::ids::DoorId::new(door).unwrap_or_else(|_| {
                flotilla_protocol::ids::DoorId::new("unknown").expect("literal id is valid")
            });
            self.push_event(EventKind::DoorRefused {
                robot,
                door,
                reason: "no such door in the scenario".into(),
            });
            return;
        };
        let id = self.scenario.doors[k].id.clone();
        if self.reachable_door(i) != Some(k) {
            self.push_event(EventKind::DoorRefused {
                robot,
                door: id,
                reason: format!("the door is more than {DOOR_REACH} m away"),
            });
            return;
        }
        if self.doors[k].open == open {
            return;
        }
        self.doors[k].open = open;
        self.pw.colliders[self.doors[k].collider].set_enabled(!open);
        self.push_event(EventKind::DoorChanged {
            robot,
            door: id,
            open,
        });
    }

    fn body_of(&self, e: Ent) -> Option<Body> {
        Some(match e {
            Ent::Robot(j) => Body::Robot(self.robots[j].id.clone()),
            Ent::Human(j) => Body::Human(self.scenario.humans[j].id.clone()),
            Ent::Static(j) => Body::Static(self.static_names[j].clone()),
            Ent::Door(j) => Body::Static(self.scenario.doors[j].id.to_string()),
            Ent::Object(_) | Ent::Floor => return None,
        })
    }

    /// Advances the world by one fixed step.
    pub fn step(&mut self) {
        let dt = self.dt;
        let mut touching: BTreeSet<(Ent, Ent)> = BTreeSet::new();

        // Humans walk their loops; attentive ones stop for a robot in
        // their path.
        let robots: Vec<(f32, f32, f32)> = self
            .robots
            .iter()
            .map(|r| (r.pose.x, r.pose.y, r.radius))
            .collect();
        for h in &mut self.humans {
            if h.ended {
                h.vel = [0.0, 0.0];
                continue;
            }
            let tgt = h.waypoints[h.target];
            let (dx, dy) = (tgt[0] - h.pose.x, tgt[1] - h.pose.y);
            let dist = (dx * dx + dy * dy).sqrt();
            // The nearest robot in this person's path, if any (a waiting
            // person keeps waiting until it is YIELD_RESUME_M farther).
            let waiting = h.waiting > 0.0;
            let reach = YIELD_AHEAD_M + if waiting { YIELD_RESUME_M } else { 0.0 };
            let side = if waiting { YIELD_PASS_M } else { YIELD_SIDE_M };
            let in_path = robots
                .iter()
                .filter_map(|&(rx, ry, rr)| {
                    let (ox, oy) = (rx - h.pose.x, ry - h.pose.y);
                    let ahead = (ox * dx + oy * dy) / dist.max(1e-6);
                    let cross = (ox * dy - oy * dx) / dist.max(1e-6);
                    let blocks = ahead > 0.0
                        && ahead - rr - h.radius <= reach
                        && cross.abs() <= rr + h.radius + side;
                    blocks.then_some((ahead, cross, rx, ry, rr))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            // Held up (yielding, no closer to the waypoint) for too long:
            // on to the next waypoint.
            if dist < h.best - 0.05 {
                h.best = dist;
                h.held_up = 0.0;
            } else if h.attentive && (in_path.is_some() || h.waiting > 0.0) {
                h.held_up += dt;
                if h.held_up > PERSON_GIVES_UP_S {
                    h.next_waypoint();
                    h.waiting = 0.0;
                    h.vel = [0.0, 0.0];
                    continue;
                }
            }
            if let (true, true, Some((_, cross, rx, ry, rr))) = (h.attentive, dist > 0.0, in_path) {
                // A robot standing at the end of this leg: the person turns
                // to the next waypoint there, as people do where their way
                // is taken (rather than waiting for a robot that may be
                // waiting for them).
                if (tgt[0] - rx).hypot(tgt[1] - ry) <= rr + h.radius + YIELD_AHEAD_M {
                    h.next_waypoint();
                    h.waiting = 0.0;
                    h.vel = [0.0, 0.0];
                    continue;
                }
                h.waiting += dt;
                if h.waiting < YIELD_WAIT_S {
                    h.vel = [0.0, 0.0];
                    continue;
                }
                // Step aside: across the path, away from the robot's side,
                // unless another robot stands that way (a person looks
                // where they step): then the other way, else keep waiting.
                let (ux, uy) = (dx / dist, dy / dist);
                let away = if cross >= 0.0 { 1.0 } else { -1.0 };
                let clear = |sx: f32, sy: f32| {
                    !robots.iter().any(|&(rx, ry, rr)| {
                        let (ox, oy) = (rx - h.pose.x, ry - h.pose.y);
                        let ahead = ox * sx + oy * sy;
                        let across = ox * sy - oy * sx;
                        ahead > 0.0
                            && ahead - rr - h.radius <= YIELD_AHEAD_M
                            && across.abs() <= rr + h.radius + YIELD_SIDE_M
                    })
                };
                let Some((sx, sy)) = [away, -away]
                    .into_iter()
                    .map(|a| (-uy * a, ux * a))
                    .find(|&(sx, sy)| clear(sx, sy))
                else {
                    h.vel = [0.0, 0.0];
                    continue;
                };
                let v = h.spec_speed * 0.5;
                h.pose.x += sx * v * dt;
                h.pose.y += sy * v * dt;
                h.vel = [sx * v, sy * v];
                self.pw.bodies[h.body].set_next_kinematic_position(Pose::from_parts(
                    Vector::new(h.pose.x, h.pose.y, 0.0),
                    yaw_rot(h.pose.yaw),
                ));
                continue;
            }
            h.waiting = 0.0;
            let stepd = h.spec_speed * dt;
            if dist <= stepd {
                h.pose.x = tgt[0];
                h.pose.y = tgt[1];
                h.next_waypoint();
            } else {
                h.pose.x += dx / dist * stepd;
                h.pose.y += dy / dist * stepd;
                h.pose.yaw = dy.atan2(dx);
            }
            h.vel = if dist > 0.0 {
                [dx / dist * h.spec_speed, dy / dist * h.spec_speed]
            } else {
                [0.0, 0.0]
            };
            self.pw.bodies[h.body].set_next_kinematic_position(Pose::from_parts(
                Vector::new(h.pose.x, h.pose.y, 0.0),
                yaw_rot(h.pose.yaw),
            ));
        }

        // Robots drive, blocked by whatever is in their way; not on a
        // command decided on a snapshot older than its reaction time.
        for i in 0..self.robots.len() {
            self.expire_stale(i);
        }
        for i in 0..self.robots.len() {
            let r = &self.robots[i];
            let t = if r.empty { Twist2::ZERO } else { r.cmd };
            let (s, c) = r.pose.yaw.sin_cos();
            let disp = Vector::new((t.vx * c - t.vy * s) * dt, (t.vx * s + t.vy * c) * dt, 0.0);
            // Sweep along the motion; on contact, stop at the skin and slide
            // the rest along the contact (a bumper does not push through,
            // but motion along a wall or another robot is free).
            let mut moved_vec = Vector::ZERO;
            let mut rem = disp;
            let mut pos = Vector::new(
                r.pose.x,
                r.pose.y,
                ROBOT_GROUND_CLEARANCE + ROBOT_HEIGHT / 2.0,
            );
            for _ in 0..2 {
                let len = rem.length();
                if len <= 1e-7 {
                    break;
                }
                let filter = QueryFilter::exclude_dynamic()
                    .exclude_sensors()
                    .exclude_rigid_body(r.body);
                let q = self.pw.query_pipeline_with_filter(filter);
                let opts = shapes::sweep_options();
                let shape_pos = Pose::from_parts(pos, upright());
                let Some((h, hit)) =
                    q.cast_shape(&shape_pos, rem, self.robot_shape[i].as_ref(), opts)
                else {
                    moved_vec += rem;
                    break;
                };
                if let Some(e) = self.entities.get(&h) {
                    let pair = if Ent::Robot(i) < *e {
                        (Ent::Robot(i), *e)
                    } else {
                        (*e, Ent::Robot(i))
                    };
                    touching.insert(pair);
                }
                let frac = ((hit.time_of_impact * len - CONTACT_SKIN).max(0.0)) / len;
                let step = rem * frac;
                moved_vec += step;
                pos += step;
                // Slide: keep what is left of the motion along the contact.
                // The contact normal is taken from our centre (at the time
                // of impact) toward the contact point on our shape.
                let at_impact = pos + rem * hit.time_of_impact;
                let mut n = hit.witness1 - at_impact;
                n.z = 0.0;
                let nl = n.length();
                if nl < 1e-6 {
                    break;
                }
                n /= nl;
                let left = rem - step;
                let into = left.dot(n);
                rem = if into > 0.0 { left - n * into } else { left };
            }
            let r = &mut self.robots[i];
            let moved = moved_vec.length();
            r.pose.x += moved_vec.x;
            r.pose.y += moved_vec.y;
            r.pose.yaw = wrap_angle(r.pose.yaw + t.wz * dt);
            let (wx, wy) = (moved_vec.x / dt, moved_vec.y / dt);
            r.applied = if (moved_vec - disp).length() > 1e-7 {
                Twist2::new(c * wx + s * wy, -s * wx + c * wy, t.wz)
            } else {
                t
            };
            r.odometer += f64::from(moved);
            // Battery.
            let bm = &self.scenario.battery;
            r.battery = (r.battery - bm.idle_per_s * dt - bm.per_metre * moved).max(0.0);
            let dock = self
                .scenario
                .location(bm.dock.as_str())
                .map(|l| l.pose2())
                .unwrap_or_default();
            r.charging = r.pose.distance(&dock) <= bm.dock_radius
                && r.applied.speed() < CHARGE_MAX_SPEED
                && r.battery < 1.0;
            if r.charging {
                r.battery = (r.battery + bm.charge_per_s * dt).min(1.0);
            }
            let was_empty = r.empty;
            r.empty = r.battery <= 0.0;
            let pose = Pose::from_parts(Vector::new(r.pose.x, r.pose.y, 0.0), yaw_rot(r.pose.yaw));
            let body = r.body;
            self.pw.bodies[body].set_next_kinematic_position(pose);
            if r.empty && !was_empty {
                let robot = r.id.clone();
                self.push_event(EventKind::BatteryEmpty { robot });
            }
            self.carry(i);
        }

        let stepped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.pw.step()));
        if stepped.is_err() {
            tracing::error!(
                step = self.step,
                "rapier panicked in a step: rebuilding the physics world"
            );
            self.rebuild_physics();
        }
        self.recover_lost_objects();
        self.step += 1;

        // Contacts: people walking into robots, robots overlapping anything.
        for i in 0..self.robots.len() {
            let r = &self.robots[i];
            let pos = Pose::from_parts(
                Vector::new(
                    r.pose.x,
                    r.pose.y,
                    ROBOT_GROUND_CLEARANCE + ROBOT_HEIGHT / 2.0,
                ),
                upright(),
            );
            let filter = QueryFilter::exclude_dynamic()
                .exclude_sensors()
                .exclude_rigid_body(r.body);
            let q = self.pw.query_pipeline_with_filter(filter);
            for (h, _) in q.intersect_shape(pos, self.robot_shape[i].as_ref()) {
                if let Some(e) = self.entities.get(&h) {
                    if *e == Ent::Floor {
                        continue;
                    }
                    let pair = if Ent::Robot(i) < *e {
                        (Ent::Robot(i), *e)
                    } else {
                        (*e, Ent::Robot(i))
                    };
                    touching.insert(pair);
                }
            }
        }
        let new: Vec<(Ent, Ent)> = touching.difference(&self.contacts).copied().collect();
        for (a, b) in new {
            let (robot_ent, other) = match (a, b) {
                (Ent::Robot(_), o) => (a, o),
                (o, Ent::Robot(_)) => (b, o),
                _ => continue,
            };
            let Ent::Robot(ri) = robot_ent else { continue };
            let kind = match other {
                Ent::Human(_) => CollisionKind::RobotHuman,
                Ent::Robot(_) => CollisionKind::RobotRobot,
                _ => CollisionKind::RobotStatic,
            };
            let Some(other_body) = self.body_of(other) else {
                continue;
            };
            match kind {
                CollisionKind::RobotHuman => self.collisions.robot_human += 1,
                CollisionKind::RobotRobot => self.collisions.robot_robot += 1,
                CollisionKind::RobotStatic => self.collisions.robot_static += 1,
            }
            let robot = self.robots[ri].id.clone();
            let force_n = self.contact_force(ri, other);
            self.push_event(EventKind::Collision {
                robot,
                other: other_body,
                kind,
                force_n,
            });
        }
        self.contacts = touching;

        // Human–robot separation.
        for h in &self.humans {
            for r in &self.robots {
                let d = h.pose.distance(&r.pose) - h.radius - r.radius;
                if self.min_separation.is_none_or(|m| d < m) {
                    self.min_separation = Some(d);
                }
            }
        }
    }

    /// The peak force of a new contact between robot `i` and `other`, by
    /// the transient-contact model of ISO/TS 15066 (annex A):
    /// F = v_rel · √(k · m_eff), with v_rel the closing speed along the
    /// line between them (for a fixed part, toward its nearest point),
    /// k the bumper's stiffness and m_eff the reduced mass of the two.
    fn contact_force(&self, i: usize, other: Ent) -> f32 {
        let r = &self.robots[i];
        let vel = |pose: &Pose2, t: &Twist2| {
            let (s, c) = pose.yaw.sin_cos();
            [c * t.vx - s * t.vy, s * t.vx + c * t.vy]
        };
        let vr = vel(&r.pose, &r.cmd);
        let closing = |to: [f32; 2], vo: [f32; 2]| {
            let (dx, dy) = (to[0] - r.pose.x, to[1] - r.pose.y);
            let d = dx.hypot(dy).max(1e-6);
            ((vr[0] - vo[0]) * dx / d + (vr[1] - vo[1]) * dy / d).max(0.0)
        };
        let (v, m_eff) = match other {
            Ent::Human(j) => {
                let h = &self.humans[j];
                let v = closing([h.pose.x, h.pose.y], h.vel);
                (
                    v,
                    ROBOT_MASS_KG * HUMAN_MASS_KG / (ROBOT_MASS_KG + HUMAN_MASS_KG),
                )
            }
            Ent::Robot(j) => {
                let o = &self.robots[j];
                let v = closing([o.pose.x, o.pose.y], vel(&o.pose, &o.cmd));
                (v, ROBOT_MASS_KG / 2.0)
            }
            fixed => {
                // Closing speed along the normal toward the nearest point of
                // the part: a robot sliding along a shelf presses on it only
                // with its speed into it.
                let centre = Vector::new(
                    r.pose.x,
                    r.pose.y,
                    ROBOT_GROUND_CLEARANCE + ROBOT_HEIGHT / 2.0,
                );
                let nearest = self
                    .entities
                    .iter()
                    .find(|(_, e)| **e == fixed)
                    .and_then(|(h, _)| self.pw.colliders.get(*h))
                    .map(|c| c.shape().project_point(c.position(), centre, true).point);
                let v = match nearest {
                    Some(p) => closing([p.x, p.y], [0.0, 0.0]),
                    None => vr[0].hypot(vr[1]),
                };
                (v, ROBOT_MASS_KG)
            }
        };
        v * (BUMPER_STIFFNESS_N_PER_M * m_eff).sqrt()
    }

    /// Rebuilds rapier's world from the scenario and puts every body back
    /// where it was. Bodies are inserted in the same order as at start, so
    /// every handle stays valid.
    /// An object the physics lost — below the floor (squeezed through it
    /// between a robot's body and the floor: the soak saw a cup put down
    /// beside a robot sink and then fall for ever, dragged off by the
    /// robot) or out of the world's bounds — is put back where it last
    /// lay, at rest on the surface there. Nothing is lost.
    fn recover_lost_objects(&mut self) {
        let b = &self.scenario.bounds;
        let (min, max) = (b.min, b.max);
        for o in 0..self.objects.len() {
            let body = self.objects[o].body;
            let p = self.pw.bodies[body].translation();
            let inside = p.x.is_finite()
                && p.y.is_finite()
                && p.z.is_finite()
                && p.x > min[0] - 0.5
                && p.x < max[0] + 0.5
                && p.y > min[1] - 0.5
                && p.y < max[1] + 0.5;
            let lost = !inside || p.z < LOST_BELOW_FLOOR_M;
            if !lost {
                self.objects[o].rest = [p.x, p.y];
                continue;
            }
            if self.objects[o].held_by.is_some() {
                continue;
            }
            let [x, y] = self.objects[o].rest;
            let z = self.surface_height(x, y) + self.objects[o].half_z + 0.001;
            tracing::warn!(
                step = self.step,
                object = %self.scenario.objects[o].id,
                at = ?[p.x, p.y, p.z],
                back_to = ?[x, y, z],
                "an object fell through the floor or out of the world: put back where it lay"
            );
            let rb = &mut self.pw.bodies[body];
            rb.set_position(
                Pose::from_parts(Vector::new(x, y, z), Rotation::IDENTITY),
                true,
            );
            rb.set_linvel(Vector::ZERO, true);
            rb.set_angvel(Vector::ZERO, true);
            self.objects_recovered += 1;
        }
    }

    /// Objects put back after the physics lost them, since the start.
    pub fn objects_recovered(&self) -> u64 {
        self.objects_recovered
    }

    pub fn rebuild_physics(&mut self) {
        let objects: Vec<(Pose, Vector, Vector)> = self
            .objects
            .iter()
            .map(|o| {
                let b = &self.pw.bodies[o.body];
                (*b.position(), b.linvel(), b.angvel())
            })
            .collect();
        let fresh = World::new(self.scenario.clone());
        self.pw = fresh.pw;
        for r in &self.robots {
            let pose = Pose::from_parts(Vector::new(r.pose.x, r.pose.y, 0.0), yaw_rot(r.pose.yaw));
            self.pw.bodies[r.body].set_position(pose, true);
        }
        for h in &self.humans {
            let pose = Pose::from_parts(Vector::new(h.pose.x, h.pose.y, 0.0), yaw_rot(h.pose.yaw));
            self.pw.bodies[h.body].set_position(pose, true);
        }
        for (o, (pose, lin, ang)) in self.objects.iter().zip(objects) {
            let b = &mut self.pw.bodies[o.body];
            if o.held_by.is_some() {
                b.set_body_type(RigidBodyType::KinematicPositionBased, true);
                self.pw.colliders[o.collider].set_sensor(true);
            }
            let b = &mut self.pw.bodies[o.body];
            b.set_position(pose, true);
            b.set_linvel(lin, true);
            b.set_angvel(ang, true);
        }
        for d in &self.doors {
            self.pw.colliders[d.collider].set_enabled(!d.open);
        }
        self.pw.detect_collisions(&(), &());
    }

    fn robot_state(&self, i: usize) -> RobotState {
        let r = &self.robots[i];
        RobotState {
            id: r.id.clone(),
            pose: r.pose,
            twist: r.applied,
            gripper: r.gripper,
            held: r.held.map(|o| self.scenario.objects[o].id.clone()),
            battery: r.battery,
            charging: r.charging,
            cmd_timed_out: r.cmd_timed_out,
            cmd_seq: r.last_seq.unwrap_or(0),
            odometer: r.odometer,
        }
    }

    /// The state of everything: also the world snapshot.
    pub fn state(&self) -> WorldState {
        let v3 = |v: Vector| Point3 {
            x: v.x,
            y: v.y,
            z: v.z,
        };
        WorldState {
            v: PROTOCOL_VERSION,
            step: self.step,
            sim_time: self.sim_time(),
            robots: (0..self.robots.len())
                .map(|i| self.robot_state(i))
                .collect(),
            humans: self
                .humans
                .iter()
                .zip(&self.scenario.humans)
                .map(|(h, s)| HumanState {
                    id: s.id.clone(),
                    pose: h.pose,
                    vx: h.vel[0],
                    vy: h.vel[1],
                    radius: h.radius,
                })
                .collect(),
            objects: self
                .objects
                .iter()
                .zip(&self.scenario.objects)
                .map(|(o, s)| {
                    let b = &self.pw.bodies[o.body];
                    let q = b.rotation();
                    ObjectState {
                        id: s.id.clone(),
                        position: v3(b.translation()),
                        rotation: WireQuat {
                            w: q.w,
                            x: q.x,
                            y: q.y,
                            z: q.z,
                        },
                        linvel: v3(b.linvel()),
                        angvel: v3(b.angvel()),
                        held_by: o.held_by.map(|r| self.robots[r].id.clone()),
                    }
                })
                .collect(),
            doors: self.doors(),
        }
    }

    /// Every door, open or closed.
    pub fn doors(&self) -> Vec<DoorState> {
        self.doors
            .iter()
            .zip(&self.scenario.doors)
            .map(|(d, s)| DoorState {
                id: s.id.clone(),
                open: d.open,
            })
            .collect()
    }

    /// A simulated depth scan of robot `i` in its own frame.
    fn scan(&self, i: usize) -> DepthScan {
        let r = &self.robots[i];
        let s = &self.scenario.sensor;
        let filter = QueryFilter::default()
            .exclude_sensors()
            .exclude_rigid_body(r.body);
        let q = self.pw.query_pipeline_with_filter(filter);
        let n = s.rays as usize;
        let inc = 2.0 * PI / n as f32;
        let origin = Vector::new(r.pose.x, r.pose.y, s.height);
        let ranges = (0..n)
            .map(|k| {
                let a = r.pose.yaw - PI + inc * k as f32;
                let ray = Ray::new(origin, Vector::new(a.cos(), a.sin(), 0.0));
                q.cast_ray(&ray, s.range, true)
                    .map(|(_, toi)| toi.clamp(0.0, s.range))
                    .unwrap_or(s.range)
            })
            .collect();
        DepthScan {
            angle_min: -PI,
            angle_increment: inc,
            range_max: s.range,
            height: s.height,
            ranges,
        }
    }

    /// What robot `id` senses now.
    pub fn observation(&self, id: &RobotId) -> Result<Observation, WorldError> {
        let i = self.robot_index(id)?;
        Ok(Observation {
            v: PROTOCOL_VERSION,
            step: self.step,
            sim_time: self.sim_time(),
            robot: self.robot_state(i),
            scan: self.scan(i),
            reachable_object: self
                .reachable_object(i)
                .map(|o| self.scenario.objects[o].id.clone()),
            reachable_door: self
                .reachable_door(i)
                .map(|d| self.scenario.doors[d].id.clone()),
            camera: self.camera.render(&self.state(), i),
        })
    }

    /// The named locations.
    pub fn locations(&self) -> Vec<LocationInfo> {
        self.scenario
            .locations
            .iter()
            .map(|l| LocationInfo {
                name: l.name.clone(),
                kind: l.kind.clone(),
                pose: l.pose2(),
                aliases: l.aliases.clone(),
            })
            .collect()
    }

    /// The objects with their current positions and nearest location.
    pub fn objects(&self) -> Vec<ObjectInfo> {
        self.scenario
            .objects
            .iter()
            .enumerate()
            .map(|(o, s)| {
                let p = self.object_xy(o);
                let near = self
                    .scenario
                    .locations
                    .iter()
                    .map(|l| (l, (l.pose[0] - p.x).hypot(l.pose[1] - p.y)))
                    .filter(|(_, d)| *d <= 3.0)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(l, _)| l.name.clone());
                ObjectInfo {
                    id: s.id.clone(),
                    kind: s.kind.clone(),
                    colour: s.colour.clone(),
                    mass: s.mass,
                    graspable: s.graspable,
                    position: Point3 {
                        x: p.x,
                        y: p.y,
                        z: p.z,
                    },
                    held_by: self.objects[o].held_by.map(|r| self.robots[r].id.clone()),
                    near,
                }
            })
            .collect()
    }

    /// Collision counts so far.
    pub fn collisions(&self) -> CollisionCounts {
        self.collisions
    }

    /// Smallest human–robot surface distance seen so far.
    pub fn min_human_robot_separation(&self) -> Option<f32> {
        self.min_separation
    }

    /// Distance travelled by each robot.
    pub fn distance_travelled(&self) -> BTreeMap<RobotId, f64> {
        self.robots
            .iter()
            .map(|r| (r.id.clone(), r.odometer))
            .collect()
    }

    /// `(applied, rejected, timeouts)` command counters.
    pub fn command_counters(&self) -> (u64, u64, u64) {
        (
            self.commands_applied,
            self.commands_rejected,
            self.command_timeouts,
        )
    }

    /// Id of object index `o` (for tests and tools).
    pub fn object_id(&self, o: usize) -> Option<&ObjectId> {
        self.scenario.objects.get(o).map(|s| &s.id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> Scenario {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/tiny.json"))
                .expect("the tiny scenario is shipped");
        Scenario::from_json(&text).expect("it parses")
    }

    /// An attentive person whose way is walled off by robots (a row of
    /// them across the path, nobody moving: they wait for the person, the
    /// person for them) gives that waypoint up after
    /// [`PERSON_GIVES_UP_S`] and heads for the next.
    #[test]
    fn an_attentive_person_hemmed_in_by_robots_turns_to_the_next_waypoint() {
        let mut w = World::new(tiny());
        let h = &w.humans[0];
        assert!(h.attentive && h.waypoints.len() >= 2);
        let (p, target) = ([h.pose.x, h.pose.y], h.target);
        let tgt = h.waypoints[target];
        let d = (tgt[0] - p[0]).hypot(tgt[1] - p[1]);
        assert!(d > 2.0, "the person starts next to their waypoint");
        let (ux, uy) = ((tgt[0] - p[0]) / d, (tgt[1] - p[1]) / d);
        // Every robot in a row across the path 0.9 m ahead.
        let n = w.robots.len() as f32;
        for (k, r) in w.robots.iter_mut().enumerate() {
            let across = (k as f32 - (n - 1.0) / 2.0) * 0.7;
            let (x, y) = (p[0] + ux * 0.9 - uy * across, p[1] + uy * 0.9 + ux * across);
            r.pose = Pose2::new(x, y, 0.0);
        }
        let steps = ((PERSON_GIVES_UP_S + 4.0) / w.dt) as usize;
        let mut turned = false;
        for _ in 0..steps {
            w.step();
            turned |= w.humans[0].target != target;
        }
        assert!(
            turned,
            "still waiting for the robots after {} s",
            PERSON_GIVES_UP_S + 4.0
        );
    }

    /// An object the physics lost (below the floor, or out of the world)
    /// is put back where it last lay, on the floor, at rest.
    #[test]
    fn an_object_lost_through_the_floor_is_put_back_where_it_lay() {
        let mut w = World::new(tiny());
        for _ in 0..20 {
            w.step();
        }
        let body = w.objects[0].body;
        let before = w.pw.bodies[body].translation();
        let half_z = w.objects[0].half_z;
        for lost in [
            Vector::new(before.x + 0.4, before.y, -0.6),
            Vector::new(before.x, before.y + 80.0, 0.3),
        ] {
            let rb = &mut w.pw.bodies[body];
            rb.set_translation(lost, true);
            rb.set_linvel(Vector::new(0.0, 0.9, -3.0), true);
            w.step();
            let p = w.pw.bodies[body].translation();
            assert!(
                (p.x - before.x).abs() < 0.05 && (p.y - before.y).abs() < 0.05,
                "not put back: {p:?}, it lay at {before:?}"
            );
            assert!(p.z > 0.0 && p.z < half_z + 0.05, "not on the floor: {p:?}");
            assert!(w.pw.bodies[body].linvel().length() < 0.5);
        }
        assert_eq!(w.objects_recovered(), 2);
    }
}
