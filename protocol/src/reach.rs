//! What a robot can reach, as the world decides it: one definition that
//! the world applies (`sim-world`) and the agents' controllers plan by, so
//! an approach point the planner picks is one the gripper can work from.

/// Highest surface a gripper reaches (m).
pub const MAX_GRASP_HEIGHT: f32 = 1.5;
/// How far from a door's centre a robot can operate it (m).
pub const DOOR_REACH: f32 = 1.6;

/// Horizontal distance from a robot's centre within which its gripper
/// closes on an object: its radius plus its reach.
pub fn grasp_range(radius: f32, reach: f32) -> f32 {
    radius + reach
}

/// Whether a robot at `robot` (x, y) of `radius` and `reach` can grasp an
/// object whose centre is at `object` (x, y, z).
pub fn can_grasp(robot: [f32; 2], radius: f32, reach: f32, object: [f32; 3]) -> bool {
    object[2] <= MAX_GRASP_HEIGHT
        && (object[0] - robot[0]).hypot(object[1] - robot[1]) <= grasp_range(radius, reach)
}

/// Where the gripper works for a robot at `robot` facing `yaw`: half its
/// reach beyond its front.
pub fn gripper_point(robot: [f32; 2], yaw: f32, radius: f32, reach: f32) -> [f32; 2] {
    let d = radius + reach / 2.0;
    [robot[0] + d * yaw.cos(), robot[1] + d * yaw.sin()]
}

/// What a closing gripper takes: of the `candidates` (a key, the
/// object's centre; only objects that may be grasped and are not held)
/// that [`can_grasp`] allows, the one nearest the [`gripper_point`] — what
/// lies in front of the gripper, not an object beside or behind the robot
/// that happens to be nearer its centre (a cup on a table's edge could
/// not be taken while another object lay on the floor in front of the
/// table). The world grasps by this rule and a controller must make its
/// target the one it picks before closing.
pub fn grasp_choice<K>(
    robot: [f32; 2],
    yaw: f32,
    radius: f32,
    reach: f32,
    candidates: impl IntoIterator<Item = (K, [f32; 3])>,
) -> Option<K> {
    let g = gripper_point(robot, yaw, radius, reach);
    candidates
        .into_iter()
        .filter(|(_, p)| can_grasp(robot, radius, reach, *p))
        .map(|(k, p)| ((p[0] - g[0]).hypot(p[1] - g[1]), k))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, k)| k)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gripper takes the object in range nearest the point in front
    /// of the robot: facing +x the one ahead, though the one beside is
    /// nearer the robot's centre; facing +y, the one beside.
    #[test]
    fn the_gripper_takes_the_object_in_range_in_front_of_it() {
        let objs = [
            ("ahead", [0.7, 0.0, 0.5]),
            ("beside", [0.0, 0.5, 0.5]),
            ("out", [2.0, 0.0, 0.5]),
        ];
        assert_eq!(grasp_choice([0.0, 0.0], 0.0, 0.3, 0.5, objs), Some("ahead"));
        let north = std::f32::consts::FRAC_PI_2;
        assert_eq!(
            grasp_choice([0.0, 0.0], north, 0.3, 0.5, objs),
            Some("beside")
        );
        assert_eq!(grasp_choice([5.0, 5.0], 0.0, 0.3, 0.5, objs), None);
    }

    #[test]
    fn reach_is_radius_plus_arm_and_height_is_capped() {
        assert!(can_grasp([0.0, 0.0], 0.3, 0.5, [0.8, 0.0, 0.8]));
        assert!(!can_grasp([0.0, 0.0], 0.3, 0.5, [0.81, 0.0, 0.8]));
        assert!(!can_grasp([0.0, 0.0], 0.3, 0.5, [0.2, 0.0, 1.6]));
    }
}
