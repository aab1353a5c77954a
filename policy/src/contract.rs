//! The policy's I/O contract: what goes into the model each tick and what
//! comes out, in one place (docs/policy.md is its prose).
//!
//! Inputs (batch of 1, all `f32` but `tokens`):
//! - `image` `[1, 4, 32, 48]`: the egocentric camera, channels red, green,
//!   blue (÷ 255) and depth (÷ the camera's range; nothing in range = 1).
//! - `scan` `[1, 64]`: a 360° range scan at the lidar's height, the first
//!   ray straight behind, counter-clockwise, out to and ÷ [`SCAN_RANGE`].
//! - `state` `[1, 12]`: the robot's own state and the navigation stack's
//!   guidance, in the robot's frame ([`state_vector`]).
//! - `tokens` `[1, 12]` (`i64`): the instruction's words ([`crate::vocab`]).
//!
//! Outputs:
//! - `action` `[1, 4, 3]`: the next four body-frame twists (vx, vy, wz) at
//!   the recording's 10 Hz, normalised by the dataset's mean and std (the
//!   model's sidecar holds both); the first is the one driven.
//! - `primitive` `[1, 5]`: logits of [`Primitive`].
//! - `uncertainty` `[1, 1]`: the model's own estimate of its error on the
//!   first action (the std of a Gaussian, in normalised units).
//!
//! No ground-truth object pose goes in: where the step's object is must be
//! found in the image. The guidance is what a navigation stack under a
//! learned policy provides: the next waypoint of the global plan and the
//! goal it leads to, and neither in the final approach to an object.

use flotilla_protocol::command::{DoorCommand, GripperCommand};
use flotilla_protocol::scenario::{CameraSpec, SensorSpec};
use flotilla_protocol::world::{GripperState, RobotState, WorldState};
use world_mirror::camera::Camera;

/// Image channels (red, green, blue, depth).
pub const IMAGE_CHANNELS: usize = 4;
/// Image rows.
pub const IMAGE_H: usize = 32;
/// Image columns.
pub const IMAGE_W: usize = 48;
/// Rays of the policy's scan.
pub const SCAN_RAYS: usize = 64;
/// Range of the policy's scan (m), whatever the scenario's lidar has.
pub const SCAN_RANGE: f32 = 8.0;
/// Length of the state vector.
pub const STATE_DIM: usize = 12;
/// Instruction tokens (padded with 0, cut after this many).
pub const TOKENS: usize = 12;
/// Twists in the action chunk.
pub const CHUNK: usize = 4;
/// Action components (vx, vy, wz).
pub const ACTION_DIM: usize = 3;
/// Primitive classes ([`Primitive`]).
pub const PRIMITIVES: usize = 5;

/// The model's input names, in order.
pub const INPUTS: [&str; 4] = ["image", "scan", "state", "tokens"];
/// The model's output names, in order.
pub const OUTPUTS: [&str; 3] = ["action", "primitive", "uncertainty"];

/// The shape of each input, in [`INPUTS`]' order.
pub const INPUT_SHAPES: [&[usize]; 4] = [
    &[1, IMAGE_CHANNELS, IMAGE_H, IMAGE_W],
    &[1, SCAN_RAYS],
    &[1, STATE_DIM],
    &[1, TOKENS],
];
/// The shape of each output, in [`OUTPUTS`]' order.
pub const OUTPUT_SHAPES: [&[usize]; 3] = [&[1, CHUNK, ACTION_DIM], &[1, PRIMITIVES], &[1, 1]];

/// Scale of the state vector's velocities (m/s) and turn rate (rad/s).
pub const V_SCALE: f32 = 1.0;
pub const W_SCALE: f32 = 1.5;
/// Scale of the waypoint's distance (m).
pub const WAYPOINT_SCALE: f32 = 2.0;
/// Scale of the goal's distance (m).
pub const GOAL_SCALE: f32 = 10.0;

/// What the model does besides driving, one a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primitive {
    None = 0,
    GripperOpen = 1,
    GripperClose = 2,
    DoorOpen = 3,
    DoorClose = 4,
}

impl Primitive {
    /// The class of a command's gripper or door part.
    pub fn of(gripper: Option<GripperCommand>, door: Option<&DoorCommand>) -> Primitive {
        match (gripper, door) {
            (Some(GripperCommand::Open), _) => Primitive::GripperOpen,
            (Some(GripperCommand::Close), _) => Primitive::GripperClose,
            (None, Some(d)) if d.open => Primitive::DoorOpen,
            (None, Some(_)) => Primitive::DoorClose,
            (None, None) => Primitive::None,
        }
    }

    /// The class of index `i` (an argmax).
    pub fn from_index(i: usize) -> Primitive {
        match i {
            1 => Primitive::GripperOpen,
            2 => Primitive::GripperClose,
            3 => Primitive::DoorOpen,
            4 => Primitive::DoorClose,
            _ => Primitive::None,
        }
    }
}

/// What the navigation stack tells the policy, in world coordinates.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Guidance {
    /// The point the plan drives to next (a path vertex, the traffic
    /// step's cell); `None` when there is none (working on the spot, the
    /// final approach).
    pub waypoint: Option<[f32; 2]>,
    /// Where the plan ends.
    pub goal: Option<[f32; 2]>,
    /// The final approach to an object: find it in the image, drive
    /// to it (and, in a pick-up, close the gripper).
    pub final_approach: bool,
}

/// Why a world cannot be put to this model.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ContractError {
    #[error("the scenario's camera is {got_w} × {got_h}; the policy takes {IMAGE_W} × {IMAGE_H}")]
    Camera { got_w: u32, got_h: u32 },
}

/// Whether a scenario's camera gives the image this model takes.
pub fn check_camera(spec: &CameraSpec) -> Result<(), ContractError> {
    if spec.width as usize != IMAGE_W || spec.height as usize != IMAGE_H {
        return Err(ContractError::Camera {
            got_w: spec.width,
            got_h: spec.height,
        });
    }
    Ok(())
}

/// One tick's inputs, before normalisation (what a recording stores).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Red, green, blue per pixel, row by row.
    pub rgb: Vec<u8>,
    /// Depth per pixel (m), row by row.
    pub depth: Vec<f32>,
    /// The camera's range (m).
    pub depth_max: f32,
    /// [`SCAN_RAYS`] ranges (m).
    pub scan: Vec<f32>,
    /// The lidar's range (m).
    pub scan_max: f32,
    /// [`state_vector`].
    pub state: [f32; STATE_DIM],
}

impl Frame {
    /// The `image` input, channels first.
    pub fn image(&self) -> Vec<f32> {
        let n = IMAGE_H * IMAGE_W;
        let mut out = vec![0.0; IMAGE_CHANNELS * n];
        for i in 0..n.min(self.depth.len()) {
            for c in 0..3 {
                out[c * n + i] = f32::from(self.rgb.get(3 * i + c).copied().unwrap_or(0)) / 255.0;
            }
            out[3 * n + i] = (self.depth[i] / self.depth_max).clamp(0.0, 1.0);
        }
        out
    }

    /// The `scan` input.
    pub fn scan_input(&self) -> Vec<f32> {
        self.scan
            .iter()
            .map(|r| (r / self.scan_max).clamp(0.0, 1.0))
            .collect()
    }
}

/// Offset of `p` from the robot, in the robot's frame.
fn body(me: &RobotState, p: [f32; 2]) -> [f32; 2] {
    let (dx, dy) = (p[0] - me.pose.x, p[1] - me.pose.y);
    let (s, c) = me.pose.yaw.sin_cos();
    [c * dx + s * dy, -s * dx + c * dy]
}

/// The `state` input: `[vx, vy, wz, gripper closed, holding, waypoint
/// given, waypoint direction cos, sin, waypoint distance, goal distance,
/// waypoint is the goal, final approach]`: velocities ÷ [`V_SCALE`] /
/// [`W_SCALE`] clamped to ±1; the waypoint's direction in the robot's
/// frame as a unit vector and its distance ÷ [`WAYPOINT_SCALE`] (at most
/// 1); the goal's distance as √(d ÷ [`GOAL_SCALE`]) (at most 1: fine near
/// the goal, where precision matters); 1 when the waypoint lies within
/// 5 cm of the goal (the last stretch, where the robot must stop on it).
pub fn state_vector(me: &RobotState, g: &Guidance) -> [f32; STATE_DIM] {
    let unit = |v: f32| v.clamp(-1.0, 1.0);
    let mut s = [0.0; STATE_DIM];
    s[0] = unit(me.twist.vx / V_SCALE);
    s[1] = unit(me.twist.vy / V_SCALE);
    s[2] = unit(me.twist.wz / W_SCALE);
    s[3] = f32::from(u8::from(me.gripper == GripperState::Closed));
    s[4] = f32::from(u8::from(me.held.is_some()));
    if let Some(w) = g.waypoint {
        let b = body(me, w);
        let d = b[0].hypot(b[1]);
        s[5] = 1.0;
        if d > 1e-4 {
            s[6] = b[0] / d;
            s[7] = b[1] / d;
        }
        s[8] = (d / WAYPOINT_SCALE).min(1.0);
    }
    if let Some(goal) = g.goal {
        let b = body(me, goal);
        s[9] = (b[0].hypot(b[1]) / GOAL_SCALE).min(1.0).sqrt();
        if let Some(w) = g.waypoint {
            s[10] = f32::from(u8::from((w[0] - goal[0]).hypot(w[1] - goal[1]) < 0.05));
        }
    }
    s[11] = f32::from(u8::from(g.final_approach));
    s
}

/// One tick's inputs for robot `robot` (index into `world.robots`): its
/// camera and scan rendered from `world` (the shapes the camera knows),
/// its state and `guidance`. `None` when there is no such robot.
pub fn observe(
    camera: &Camera,
    sensor: &SensorSpec,
    world: &WorldState,
    robot: usize,
    guidance: &Guidance,
) -> Option<Frame> {
    let me = world.robots.get(robot)?;
    let img = camera.render(world, robot)?;
    let scan = camera.scan(world, robot, SCAN_RAYS, sensor.height, SCAN_RANGE)?;
    Some(Frame {
        rgb: img.rgb,
        depth: img.depth,
        depth_max: img.range_max,
        scan,
        scan_max: SCAN_RANGE,
        state: state_vector(me, guidance),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use flotilla_protocol::geometry::{Pose2, Twist2};
    use flotilla_protocol::ids::RobotId;

    fn robot(x: f32, y: f32, yaw: f32) -> RobotState {
        RobotState {
            id: RobotId::new("r").expect("id"),
            pose: Pose2 { x, y, yaw },
            twist: Twist2::new(0.4, 0.0, -3.0),
            gripper: GripperState::Closed,
            held: None,
            battery: 1.0,
            charging: false,
            cmd_timed_out: false,
            odometer: 0.0,
            cmd_seq: 0,
        }
    }

    #[test]
    fn the_guidance_is_given_in_the_robot_frame() {
        // Facing +y: a waypoint 1 m further along +y is 1 m straight ahead.
        let me = robot(1.0, 1.0, std::f32::consts::FRAC_PI_2);
        let g = Guidance {
            waypoint: Some([1.0, 2.0]),
            goal: Some([-1.5, 1.0]),
            final_approach: false,
        };
        let s = state_vector(&me, &g);
        assert!((s[0] - 0.4).abs() < 1e-6);
        assert_eq!(s[2], -1.0, "turn rate clamped");
        assert_eq!(s[3], 1.0);
        assert_eq!(s[5], 1.0);
        assert!((s[6] - 1.0).abs() < 1e-5 && s[7].abs() < 1e-5, "{s:?}");
        assert!((s[8] - 0.5).abs() < 1e-5, "{s:?}");
        // The goal 2.5 m away: √(2.5 / 10).
        assert!((s[9] - 0.5).abs() < 1e-5, "{s:?}");
        assert_eq!(s[10], 0.0, "the waypoint is not the goal");
        assert_eq!(s[11], 0.0);
        let last = state_vector(
            &me,
            &Guidance {
                waypoint: Some([-1.5, 1.0]),
                ..g
            },
        );
        // The goal to the robot's left, and the last stretch.
        assert!(
            last[6].abs() < 1e-5 && (last[7] - 1.0).abs() < 1e-5,
            "{last:?}"
        );
        assert_eq!(last[10], 1.0);
        let none = state_vector(&me, &Guidance::default());
        assert_eq!(&none[5..11], &[0.0; 6]);
    }

    #[test]
    fn a_camera_of_another_size_is_refused_with_both_sizes() {
        let spec = CameraSpec {
            width: 64,
            ..CameraSpec::default()
        };
        let e = check_camera(&spec).expect_err("64 wide");
        assert!(e.to_string().contains("64 × 32") && e.to_string().contains("48 × 32"));
        check_camera(&CameraSpec::default()).expect("the default camera");
    }
}
