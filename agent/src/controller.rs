//! Controllers turn a committed task into robot commands, tick by tick.
//!
//! [`Controller`] is the seam: this module ships the scripted experts
//! (navigate, look_for, pick_up, place, open/close, inspect, charge,
//! return); a learned policy can stand behind the same trait later, with
//! these as its teacher and fallback. A controller sees only what the world
//! provides ([`ControlInput`]: the world state and the scenario) and keeps
//! nothing else.

use crate::planner::{Grid, Path};
use crate::traffic::MyAdvice;
use flotilla_policy::contract::Guidance;
use flotilla_protocol::alloc::{Action, TaskSpec};
use flotilla_protocol::command::{DoorCommand, GripperCommand};
use flotilla_protocol::geometry::{Pose2, Twist2};
use flotilla_protocol::ids::{DoorId, RobotId};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::{RobotState, WorldState};

/// A step that goes to an object (look_for, pick_up) gives a learned
/// policy no waypoint once the navigation has brought the robot to its
/// stand-off point beside the object, while the object lies in view: that
/// final approach (facing the object, creeping into reach, the grasp) is
/// found in the camera. The object counts as in view within this bearing
/// (rad; the camera sees ±45°).
pub const FINAL_VIEW_RAD: f32 = 0.7;
/// A look-for at its object turns until the object lies within this
/// bearing (rad)…
pub const FACED_RAD: f32 = 0.12;
/// …for at most this long (s).
pub const FACE_S: f64 = 3.0;
/// Cruise speed of the scripted navigator (m/s).
pub const CRUISE_SPEED: f32 = 0.8;
/// Distance at which a goal counts as reached (m).
pub const GOAL_TOLERANCE: f32 = 0.12;
/// Sim seconds without progress before replanning.
pub const STUCK_AFTER_S: f64 = 1.5;
/// A stuck robot this close to its goal (blocked by a robot on it) counts
/// as arrived (m).
pub const CLOSE_ENOUGH: f32 = 1.0;
/// A stuck robot closer than this to another robot (hull to hull, m)
/// backs away from it before replanning.
pub const BACK_OFF_GAP: f32 = 0.25;
/// Backing-away speed (m/s).
pub const BACK_OFF_SPEED: f32 = 0.2;
/// A stuck robot closer than this to a person (surface gap, m) backs out
/// of their way: people wait for a robot standing in their path.
pub const BACK_OFF_PERSON_GAP: f32 = 1.2;
/// Battery level at which charging is complete.
pub const CHARGED: f32 = 0.95;
/// A pick-up that arrived out of the gripper's range creeps straight at
/// the object this fast (m/s; the gate keeps the hull off the furniture)…
pub const CREEP_SPEED: f32 = 0.15;
/// …for at most this long (sim s) before approaching from another side.
pub const CREEP_S: f64 = 4.0;
/// Approaches a pick-up makes before it fails.
pub const MAX_APPROACHES: u32 = 3;
/// A pick-up whose object another robot carries (another mission moving
/// it) waits this long (world s) for it to be put down, then picks it up
/// from where it lies; it fails only if it is still carried then.
pub const HELD_WAIT_S: f64 = 180.0;

/// How long a door's closing waits for a robot it would shut in (one
/// holding an object or executing a task, cut off from the dock by the
/// closed door) to come out, in seconds; then the step fails with the
/// reason.
pub const SHUT_IN_WAIT_S: f64 = 180.0;
/// Margin kept inside the world's grasp range (m).
pub const GRASP_MARGIN: f32 = 0.05;
/// World seconds a pick-up waits before it believes a grasp it did not
/// make: the snapshot its first tick saw may predate the previous task's
/// last gripper command (a place's open), so "already holding it" is
/// believed only on a snapshot this much later. Covers the gate's 200 ms
/// `max_world_age` plus the command's way to the world.
pub const HOLD_CONFIRM_S: f64 = 0.5;

/// What a controller sees each tick.
pub struct ControlInput<'a> {
    pub world: &'a WorldState,
    pub me: &'a RobotState,
    pub scenario: &'a Scenario,
    pub radius: f32,
    pub reach: f32,
    /// True when the fleet's traffic layer moves this robot between cells
    /// (docs/traffic.md); false: free navigation as before.
    pub traffic_on: bool,
    /// This step's traffic advice, for the goal it was computed for.
    pub traffic: Option<MyAdvice>,
    /// The other robots executing a task now (the task table's): a door
    /// is not closed on them.
    pub busy: &'a [RobotId],
}

/// Where a controller is taking its robot, for the traffic layer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Heading {
    /// Driving to this point.
    To([f32; 2]),
    /// Working on the spot (grasping, placing, a door, a turn): not to be
    /// pushed.
    Working,
}

/// What a controller asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum ControlOutput {
    Drive {
        twist: Twist2,
        gripper: Option<GripperCommand>,
        door: Option<DoorCommand>,
    },
    Done(String),
    Failed(String),
}

impl ControlOutput {
    fn drive(twist: Twist2) -> Self {
        ControlOutput::Drive {
            twist,
            gripper: None,
            door: None,
        }
    }
}

/// An expert's command for a tick that something else drove: the twist
/// and the gripper command (a demonstration's label).
pub type Label = (Twist2, Option<GripperCommand>);

/// Executes one task.
pub trait Controller: Send {
    /// A short name for logs.
    fn name(&self) -> &'static str;
    /// One control tick.
    fn tick(&mut self, input: &ControlInput<'_>) -> ControlOutput;
    /// Where it is taking the robot (`None`: nowhere yet).
    fn heading(&self) -> Option<Heading> {
        None
    }
    /// True while it waits for the world to change (an object another
    /// robot carries): meanwhile the robot may stand aside.
    fn waiting(&self) -> bool {
        false
    }
    /// What its navigation told the robot on its last tick (the learned
    /// policy's guidance, and what the demonstrations record).
    fn guidance(&self) -> Guidance {
        Guidance::default()
    }
    /// When a learned policy drove the last tick instead of this step's
    /// expert: what the expert would have commanded (a demonstration's
    /// label for the state the policy led to, as in DAgger).
    fn expert_label(&self) -> Option<Label> {
        None
    }
}

/// Whether a person's surface is within `gap` of this robot's.
fn person_within(input: &ControlInput<'_>, gap: f32) -> bool {
    let p = input.me.pose;
    input
        .world
        .humans
        .iter()
        .any(|h| (h.pose.x - p.x).hypot(h.pose.y - p.y) - h.radius - input.radius < gap)
}

fn closed_doors(world: &WorldState) -> Vec<&str> {
    world
        .doors
        .iter()
        .filter(|d| !d.open)
        .map(|d| d.id.as_str())
        .collect()
}

/// Follows a planned path to a goal point; replans when stuck or when the
/// doors change.
#[derive(Debug, Clone)]
pub struct Navigator {
    goal: [f32; 2],
    path: Option<Path>,
    next: usize,
    doors: Vec<String>,
    best: f32,
    best_at: f64,
    /// Since when the traffic layer gave no advice for this goal.
    unadvised: Option<f64>,
    /// The closed doors the goal was last found reachable with (traffic).
    checked: Option<Vec<String>>,
    /// Since when the traffic step has brought it no closer, and until
    /// when it drives alone.
    kept_since: f64,
    alone_until: f64,
    /// The point its last tick drove to (`None`: backing away, or not yet
    /// ticked): the policy's waypoint.
    aim: Option<[f32; 2]>,
}

/// Without getting closer under the traffic step for this long (s), a
/// navigator drives alone for [`ALONE_S`].
pub const TRAFFIC_PATIENCE_S: f64 = 10.0;
/// How long it then drives alone (s).
pub const ALONE_S: f64 = 6.0;

/// A robot kept waiting with a person this close (surface gap, m) keeps
/// waiting instead of driving alone: the person's reserved cells are what
/// holds it, and driving alone would take it into their path (a person
/// pacing a crossing walked into robots that did).
pub const PERSON_KEEPS_WAITING_M: f32 = 3.0;

/// Without traffic advice for this long (s), a navigator drives alone.
pub const NO_ADVICE_S: f64 = 2.0;

impl Navigator {
    /// A navigator to `goal`.
    pub fn new(goal: [f32; 2]) -> Self {
        Self {
            goal,
            path: None,
            next: 1,
            doors: Vec::new(),
            best: f32::INFINITY,
            best_at: 0.0,
            unadvised: None,
            checked: None,
            kept_since: f64::NEG_INFINITY,
            alone_until: f64::NEG_INFINITY,
            aim: None,
        }
    }

    /// The point its last tick drove to (`None`: backing away from
    /// someone, or not ticked yet).
    pub fn aim(&self) -> Option<[f32; 2]> {
        self.aim
    }

    /// The point it drives to.
    pub fn goal(&self) -> [f32; 2] {
        self.goal
    }

    /// Distance left to the goal (straight line).
    pub fn remaining(&self, pose: &Pose2) -> f32 {
        (self.goal[0] - pose.x).hypot(self.goal[1] - pose.y)
    }

    /// Steps toward the goal: `Ok(None)` when arrived.
    pub fn step(&mut self, input: &ControlInput<'_>) -> Result<Option<Twist2>, String> {
        self.aim = None;
        self.drive(input)
    }

    fn drive(&mut self, input: &ControlInput<'_>) -> Result<Option<Twist2>, String> {
        let p = input.me.pose;
        let d = self.remaining(&p);
        let now = input.world.sim_time;
        if input.traffic_on && d > GOAL_TOLERANCE {
            // Reachable at all (walls, shelves, closed doors)? Checked
            // again when the doors change; the cells come from the step.
            let doors: Vec<String> = closed_doors(input.world)
                .iter()
                .map(|s| s.to_string())
                .collect();
            if self.checked.as_ref() != Some(&doors) {
                let refs: Vec<&str> = doors.iter().map(|s| s.as_str()).collect();
                reachable(
                    &Grid::new(input.scenario, input.radius, &refs),
                    [p.x, p.y],
                    self.goal,
                )?;
                self.checked = Some(doors);
            }
        }
        // Kept waiting by the traffic step too long (a dead robot or a
        // person on the only cells of a doorway): drive alone for a while,
        // the gate keeping it safe, then rejoin.
        let alone = now < self.alone_until;
        if input.traffic_on && !alone {
            match input.traffic.filter(|a| a.goal == self.goal) {
                // No step for this goal yet: hold until the next one (at
                // most NO_ADVICE_S, then drive on alone: a robot off the
                // graph still gets home).
                None if d > GOAL_TOLERANCE
                    && now - *self.unadvised.get_or_insert(now) < NO_ADVICE_S =>
                {
                    self.best_at = now;
                    self.aim = Some([p.x, p.y]);
                    return Ok(Some(Twist2::ZERO));
                }
                // Between cells: drive to the cell the step gave us (our
                // own: wait on it), not along our own path.
                Some(a) if !a.advice.arrived || a.advice.next != a.advice.at => {
                    self.unadvised = None;
                    self.best_at = now;
                    self.path = None;
                    let to = a.advice.to;
                    let n = (to[0] - p.x).hypot(to[1] - p.y);
                    let waiting = a.advice.next == a.advice.at;
                    // Patience is measured in progress to the goal.
                    if d < self.best - 0.05 {
                        self.best = d;
                        self.kept_since = now;
                    } else if a.advice.leased_out {
                        // Waiting its turn at a one-lane aisle's mouth:
                        // the robots in it are on their way out; driving
                        // alone would meet them head-on in it.
                        self.kept_since = now;
                    } else if now - self.kept_since > TRAFFIC_PATIENCE_S
                        && !person_within(input, PERSON_KEEPS_WAITING_M)
                    {
                        tracing::debug!(goal = ?self.goal, "kept waiting by traffic: driving alone for a while");
                        self.alone_until = now + ALONE_S;
                        self.kept_since = now + ALONE_S;
                    }
                    self.aim = Some(to);
                    if waiting && n < 0.05 {
                        return Ok(Some(Twist2::ZERO));
                    }
                    let speed = if waiting {
                        CRUISE_SPEED.min(0.1 + 1.0 * n)
                    } else {
                        CRUISE_SPEED.min(0.2 + 1.2 * d)
                    };
                    return Ok(Some(toward(&p, to, speed)));
                }
                // On the goal's cell: free navigation to the exact point.
                _ => {}
            }
        }
        if d <= GOAL_TOLERANCE {
            return Ok(None);
        }
        let doors: Vec<String> = closed_doors(input.world)
            .iter()
            .map(|s| s.to_string())
            .collect();
        if d < self.best - 0.05 {
            self.best = d;
            self.best_at = now;
        }
        let stuck = now - self.best_at > STUCK_AFTER_S;
        if stuck && d < CLOSE_ENOUGH {
            return Ok(None);
        }
        // Stuck against another robot (the safety gate stops us short of
        // it) or a person (who waits for us to clear their path): back away
        // first, then the replanned path goes round.
        if stuck {
            let robots = input
                .world
                .robots
                .iter()
                .filter(|r| r.id != input.me.id)
                .map(|r| {
                    let other = input.scenario.robot(&r.id).map(|s| s.radius).unwrap_or(0.3);
                    let gap = (r.pose.x - p.x).hypot(r.pose.y - p.y) - other - input.radius;
                    (gap, BACK_OFF_GAP, r.pose.x, r.pose.y)
                });
            let people = input.world.humans.iter().map(|h| {
                let gap = (h.pose.x - p.x).hypot(h.pose.y - p.y) - h.radius - input.radius;
                (gap, BACK_OFF_PERSON_GAP, h.pose.x, h.pose.y)
            });
            let nearest = robots
                .chain(people)
                .filter(|(gap, limit, _, _)| gap < limit)
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(gap, _, x, y)| (gap, x, y));
            if let Some((_, ox, oy)) = nearest {
                {
                    let (ax, ay) = (p.x - ox, p.y - oy);
                    let n = ax.hypot(ay).max(1e-6);
                    let (wx, wy) = (ax / n * BACK_OFF_SPEED, ay / n * BACK_OFF_SPEED);
                    let (s, c) = p.yaw.sin_cos();
                    return Ok(Some(Twist2::new(c * wx + s * wy, -s * wx + c * wy, 0.0)));
                }
            }
        }
        if self.path.is_none() || doors != self.doors || stuck {
            let refs: Vec<&str> = doors.iter().map(|s| s.as_str()).collect();
            let base = Grid::new(input.scenario, input.radius, &refs);
            // Reachable at all (walls, shelves, closed doors)?
            let static_path = reachable(&base, [p.x, p.y], self.goal)?;
            // Other robots are obstacles where they stand now, people with a
            // wider berth; a blocked robot replans around them.
            let mut grid = base;
            for r in &input.world.robots {
                if r.id != input.me.id {
                    let other = input.scenario.robot(&r.id).map(|s| s.radius).unwrap_or(0.3);
                    grid.block_disc([r.pose.x, r.pose.y], other + input.radius + 0.1);
                }
            }
            for h in &input.world.humans {
                grid.block_disc([h.pose.x, h.pose.y], h.radius + input.radius + 0.3);
            }
            self.path = grid.plan([p.x, p.y], self.goal).or(Some(static_path));
            self.doors = doors;
            self.next = 1;
            self.best_at = now;
            self.best = d;
        }
        let Some(path) = &self.path else {
            return Err("no path".into());
        };
        // Follow the polyline vertex by vertex: its segments are clear of
        // every inflated obstacle, so staying on them stays clear.
        while self.next + 1 < path.points.len() {
            let v = path.points[self.next];
            if (v[0] - p.x).hypot(v[1] - p.y) > 0.15 {
                break;
            }
            self.next += 1;
        }
        let target = path.points[self.next.min(path.points.len() - 1)];
        self.aim = Some(target);
        let n = (target[0] - p.x).hypot(target[1] - p.y).max(1e-6);
        let speed = CRUISE_SPEED.min(0.2 + 1.2 * d).min(0.15 + 1.5 * n);
        Ok(Some(toward(&p, target, speed)))
    }
}

/// The static path from `from` to `goal` on `grid`, or why there is none.
fn reachable(grid: &Grid, from: [f32; 2], goal: [f32; 2]) -> Result<Path, String> {
    let Some(path) = grid.plan(from, goal) else {
        return Err(format!(
            "no path from ({:.1}, {:.1}) to ({:.1}, {:.1})",
            from[0], from[1], goal[0], goal[1]
        ));
    };
    let end = path.points.last().copied().unwrap_or(goal);
    if (end[0] - goal[0]).hypot(end[1] - goal[1]) > 0.3 {
        return Err(format!(
            "({:.1}, {:.1}) cannot be reached from here (a closed door or an obstacle is in the way)",
            goal[0], goal[1]
        ));
    }
    Ok(path)
}

/// The body-frame twist that drives from `p` straight at `target` at
/// `speed`, turning to face it.
fn toward(p: &Pose2, target: [f32; 2], speed: f32) -> Twist2 {
    let (ex, ey) = (target[0] - p.x, target[1] - p.y);
    let n = ex.hypot(ey).max(1e-6);
    let (wx, wy) = (ex / n * speed, ey / n * speed);
    let (s, c) = p.yaw.sin_cos();
    let heading_err = wrap(ey.atan2(ex) - p.yaw);
    Twist2::new(
        c * wx + s * wy,
        -s * wx + c * wy,
        (2.0 * heading_err).clamp(-1.5, 1.5),
    )
}

fn wrap(a: f32) -> f32 {
    let mut a = a;
    while a > std::f32::consts::PI {
        a -= 2.0 * std::f32::consts::PI;
    }
    while a < -std::f32::consts::PI {
        a += 2.0 * std::f32::consts::PI;
    }
    a
}

/// A free point at distance `r` from `target`, nearest to `from`.
pub fn approach_point(grid: &Grid, target: [f32; 2], r: f32, from: [f32; 2]) -> Option<[f32; 2]> {
    approach_point_avoiding(grid, target, r, from, &[])
}

/// [`approach_point`], leaving out points within 0.3 m of `avoid` (the
/// approaches already tried).
pub fn approach_point_avoiding(
    grid: &Grid,
    target: [f32; 2],
    r: f32,
    from: [f32; 2],
    avoid: &[[f32; 2]],
) -> Option<[f32; 2]> {
    approach_point_preferring(grid, target, r, from, avoid, &[])
}

/// [`approach_point_avoiding`], preferring points from which `target` is
/// nearer than every point of `others` (the other objects a closing
/// gripper could take instead: the world's gripper takes the nearest);
/// any free point when none is.
pub fn approach_point_preferring(
    grid: &Grid,
    target: [f32; 2],
    r: f32,
    from: [f32; 2],
    avoid: &[[f32; 2]],
    others: &[[f32; 2]],
) -> Option<[f32; 2]> {
    let dist = |a: [f32; 2], b: [f32; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let free: Vec<[f32; 2]> = (0..24)
        .map(|k| {
            let a = k as f32 * std::f32::consts::TAU / 24.0;
            [target[0] + r * a.cos(), target[1] + r * a.sin()]
        })
        .filter(|p| grid.is_free(*p))
        .filter(|p| avoid.iter().all(|q| dist(*p, *q) > 0.3))
        .collect();
    let target_nearest = |p: &[f32; 2]| {
        let d = dist(*p, target);
        others.iter().all(|o| dist(*p, *o) > d + NEAREST_MARGIN)
    };
    let nearest = |c: &mut dyn Iterator<Item = [f32; 2]>| {
        c.min_by(|a, b| dist(*a, from).total_cmp(&dist(*b, from)))
    };
    nearest(&mut free.iter().copied().filter(target_nearest))
        .or_else(|| nearest(&mut free.iter().copied()))
}

/// How much nearer the target must be than any other object from an
/// approach point (m).
const NEAREST_MARGIN: f32 = 0.05;

/// Where the robot must stand to do `spec`, coming from `from`: next to
/// the object (`grasp_r` from it) or the door (0.9 m, on the near side),
/// else the task's site. Bids measure the path to this point, the
/// controllers drive to it.
pub fn goal_point(
    spec: &TaskSpec,
    scenario: &Scenario,
    world: &WorldState,
    grid: &Grid,
    grasp_r: f32,
    from: [f32; 2],
) -> Result<[f32; 2], String> {
    goal_point_avoiding(spec, scenario, world, grid, grasp_r, from, &[])
}

/// [`goal_point`] avoiding the approach points in `avoid`.
pub fn goal_point_avoiding(
    spec: &TaskSpec,
    scenario: &Scenario,
    world: &WorldState,
    grid: &Grid,
    grasp_r: f32,
    from: [f32; 2],
    avoid: &[[f32; 2]],
) -> Result<[f32; 2], String> {
    let site = task_site(spec, scenario, world)?;
    Ok(match spec.action {
        Action::LookFor => approach_point_avoiding(grid, site, grasp_r, from, avoid)
            .ok_or("no free spot next to the object")?,
        Action::PickUp => {
            // Objects placed at the same location lie side by side: stand
            // where the target is the nearest, so the gripper takes it.
            let target = spec.target.as_deref().unwrap_or("");
            let others: Vec<[f32; 2]> = world
                .objects
                .iter()
                .filter(|o| o.held_by.is_none() && o.id.as_str() != target)
                .filter(|o| scenario.objects.iter().any(|s| s.id == o.id && s.graspable))
                .map(|o| [o.position.x, o.position.y])
                .filter(|o| (o[0] - site[0]).hypot(o[1] - site[1]) < 2.0 * grasp_r + 1.0)
                .collect();
            approach_point_preferring(grid, site, grasp_r, from, avoid, &others)
                .ok_or("no free spot next to the object")?
        }
        // Closing from the dock's side: from the far side the robot would
        // shut itself in (and the steps after it with it).
        Action::Close => {
            let far = far_side(spec, scenario, world, site);
            approach_point_avoiding(grid, site, 0.9, from, &far)
                .or_else(|| approach_point(grid, site, 0.9, from))
                .ok_or("no free spot next to the door")?
        }
        Action::Open => {
            approach_point(grid, site, 0.9, from).ok_or("no free spot next to the door")?
        }
        _ => site,
    })
}

/// The points around door `spec.target` at `site` (0.9 m, as approached)
/// that the dock cannot reach once the door is closed: the far side.
fn far_side(
    spec: &TaskSpec,
    scenario: &Scenario,
    world: &WorldState,
    site: [f32; 2],
) -> Vec<[f32; 2]> {
    let mut closed = closed_doors(world);
    closed.push(spec.target.as_deref().unwrap_or(""));
    // (A nominal radius: only which side a point lies on matters.)
    let Some((g, reach)) = dock_reach(scenario, 0.3, &closed) else {
        return Vec::new();
    };
    crate::planner::approach_ring(site, 0.9)
        .filter(|p| g.is_free(*p) && !g.reaches(&reach, *p))
        .collect()
}

/// The grid for a robot of `radius` with `closed` doors shut, and what
/// of it the dock reaches; `None` when the scenario has no dock.
fn dock_reach(
    scenario: &Scenario,
    radius: f32,
    closed: &[&str],
) -> Option<(Grid, crate::planner::Reach)> {
    let dock = scenario.location(scenario.battery.dock.as_str())?;
    let g = Grid::new(scenario, radius, closed);
    let reach = g.reach_from(&[[dock.pose[0], dock.pose[1]]]);
    Some((g, reach))
}

/// The heading of location `name` when a work surface lies ahead of it:
/// a fixed obstacle no higher than a gripper reaches
/// ([`flotilla_protocol::reach::MAX_GRASP_HEIGHT`]) under the point where
/// the gripper works for a robot of `radius` and `reach` standing at the
/// location's pose (a table's or a bench's top). `None` elsewhere.
pub fn work_surface_heading(
    scenario: &Scenario,
    name: &str,
    radius: f32,
    reach: f32,
) -> Option<f32> {
    use flotilla_protocol::reach::{gripper_point, MAX_GRASP_HEIGHT};
    let l = scenario.location(name)?;
    let [px, py] = gripper_point([l.pose[0], l.pose[1]], l.pose[2], radius, reach);
    scenario
        .obstacles
        .iter()
        .any(|o| o.height <= MAX_GRASP_HEIGHT && o.contains(px, py))
        .then_some(l.pose[2])
}

/// Where a task happens (for bids and navigation).
pub fn task_site(
    spec: &TaskSpec,
    scenario: &Scenario,
    world: &WorldState,
) -> Result<[f32; 2], String> {
    let loc = |name: &str| {
        scenario
            .location(name)
            .map(|l| [l.pose[0], l.pose[1]])
            .ok_or_else(|| format!("unknown location {name:?}"))
    };
    let target = spec.target.as_deref();
    match spec.action {
        Action::Navigate | Action::Inspect => loc(target.ok_or("navigate needs a target")?),
        Action::Charge | Action::Return => loc(scenario.battery.dock.as_str()),
        Action::Place => loc(spec
            .destination
            .as_deref()
            .or(target)
            .ok_or("place needs a destination")?),
        Action::LookFor | Action::PickUp => {
            let id = target.ok_or("this task needs an object")?;
            world
                .objects
                .iter()
                .find(|o| o.id.as_str() == id)
                .map(|o| [o.position.x, o.position.y])
                .ok_or_else(|| format!("unknown object {id:?}"))
        }
        Action::Open | Action::Close => {
            let id = target.ok_or("this task needs a door")?;
            scenario
                .doors
                .iter()
                .find(|d| d.id.as_str() == id)
                .map(|d| d.center)
                .ok_or_else(|| format!("unknown door {id:?}"))
        }
    }
}

/// Goes to a point, then does what its kind says.
struct Scripted {
    name: &'static str,
    spec: TaskSpec,
    nav: Option<Navigator>,
    phase: u8,
    since: f64,
    turned: f32,
    /// Approach points tried (pick-up), and how many.
    tried: Vec<[f32; 2]>,
    /// When the gripper was first told to close on the object in range.
    closing_since: Option<f64>,
    /// The closest the robot came to the object (pick-up), for the failure.
    closest: f32,
    /// Since when the object has been seen in another robot's gripper.
    held_since: Option<f64>,
    /// Since when closing the door would shut in a robot holding an
    /// object, and the last check (time, robot).
    shut_in_since: Option<f64>,
    shut_in_check: Option<(f64, Option<String>)>,
    /// World time of the first snapshot this task saw.
    started: Option<f64>,
    /// Whether the step's object lay in the camera's view at the last tick.
    in_view: bool,
}

impl Scripted {
    fn plan_goal(&mut self, input: &ControlInput<'_>) -> Result<(), String> {
        if self.nav.is_some() {
            return Ok(());
        }
        let me = [input.me.pose.x, input.me.pose.y];
        let grid = Grid::new(input.scenario, input.radius, &closed_doors(input.world));
        let goal = goal_point_avoiding(
            &self.spec,
            input.scenario,
            input.world,
            &grid,
            input.radius + input.reach * 0.6,
            me,
            &self.tried,
        )?;
        if matches!(self.spec.action, Action::PickUp) {
            self.tried.push(goal);
        }
        self.nav = Some(Navigator::new(goal));
        Ok(())
    }

    fn object_id(&self) -> &str {
        self.spec.target.as_deref().unwrap_or("")
    }

    /// Another robot holding an object or executing a task that closing
    /// this step's door would cut off from the dock (it can reach the dock now, and could
    /// not with the door closed), checked at most once a second.
    fn shut_in(&mut self, input: &ControlInput<'_>, now: f64) -> Option<String> {
        if let Some((at, who)) = &self.shut_in_check {
            if now - at < 1.0 {
                return who.clone();
            }
        }
        let who = shut_in_by(input, self.object_id());
        self.shut_in_check = Some((now, who.clone()));
        who
    }
}

/// See [`Scripted::shut_in`].
fn shut_in_by(input: &ControlInput<'_>, door: &str) -> Option<String> {
    let loaded: Vec<&RobotState> = input
        .world
        .robots
        .iter()
        .filter(|r| r.id != input.me.id && (r.held.is_some() || input.busy.contains(&r.id)))
        .collect();
    if loaded.is_empty() {
        return None;
    }
    let now_closed = closed_doors(input.world);
    let mut then_closed = now_closed.clone();
    then_closed.push(door);
    let (open, reach_open) = dock_reach(input.scenario, input.radius, &now_closed)?;
    let (closed, reach_closed) = dock_reach(input.scenario, input.radius, &then_closed)?;
    loaded
        .iter()
        .find(|r| {
            let p = [r.pose.x, r.pose.y];
            open.reaches(&reach_open, p) && !closed.reaches(&reach_closed, p)
        })
        .map(|r| r.id.to_string())
}

impl Controller for Scripted {
    fn name(&self) -> &'static str {
        self.name
    }

    fn waiting(&self) -> bool {
        self.held_since.is_some()
    }

    fn heading(&self) -> Option<Heading> {
        if self.phase == 0 {
            self.nav.as_ref().map(|n| Heading::To(n.goal()))
        } else {
            Some(Heading::Working)
        }
    }

    fn guidance(&self) -> Guidance {
        let to_object = matches!(self.spec.action, Action::LookFor | Action::PickUp);
        match (&self.nav, self.phase) {
            (Some(n), 0) => Guidance {
                waypoint: n.aim(),
                goal: Some(n.goal()),
                final_approach: false,
            },
            // At the object, the work is found by eye, not given (the
            // stack turns the robot until the object is in view).
            _ => Guidance {
                final_approach: to_object && self.phase == 1 && self.in_view,
                ..Guidance::default()
            },
        }
    }

    fn tick(&mut self, input: &ControlInput<'_>) -> ControlOutput {
        let now = input.world.sim_time;
        self.started.get_or_insert(now);
        let id = self.spec.target.as_deref().unwrap_or("");
        self.in_view = input
            .world
            .objects
            .iter()
            .find(|o| o.id.as_str() == id)
            .is_some_and(|o| {
                let p = input.me.pose;
                let b = wrap((o.position.y - p.y).atan2(o.position.x - p.x) - p.yaw);
                b.abs() < FINAL_VIEW_RAD
            });
        if self.spec.action == Action::PickUp {
            let id = self.object_id().to_string();
            let holder = input
                .world
                .objects
                .iter()
                .find(|o| o.id.as_str() == id)
                .and_then(|o| o.held_by.clone())
                .filter(|h| *h != input.me.id);
            if let Some(holder) = holder {
                // Another robot carries it: wait where we are (no chasing
                // the carrier), then go to where it was put down.
                let since = *self.held_since.get_or_insert(now);
                if now - since > HELD_WAIT_S {
                    return ControlOutput::Failed(format!(
                        "{id} is held by {holder} (waited {HELD_WAIT_S:.0} s for it to be put down)"
                    ));
                }
                self.nav = None;
                self.phase = 0;
                return ControlOutput::drive(Twist2::ZERO);
            }
            self.held_since = None;
        }
        if self.phase == 0 {
            // A door already as wanted: nothing to drive to.
            if matches!(self.spec.action, Action::Open | Action::Close) {
                let want_open = self.spec.action == Action::Open;
                let id = self.object_id();
                if let Some(d) = input.world.doors.iter().find(|d| d.id.as_str() == id) {
                    if d.open == want_open {
                        return ControlOutput::Done(format!(
                            "door {id} already {}",
                            if want_open { "open" } else { "closed" }
                        ));
                    }
                }
            }
            if self.spec.action == Action::Place
                && input.me.held.as_ref().map(|h| h.as_str()) != Some(self.object_id())
                && !self.object_id().is_empty()
                && self.spec.destination.is_some()
            {
                return ControlOutput::Failed(format!("not holding {}", self.object_id()));
            }
            if let Err(e) = self.plan_goal(input) {
                return ControlOutput::Failed(e);
            }
            let Some(nav) = self.nav.as_mut() else {
                return ControlOutput::Failed("no goal".into());
            };
            match nav.step(input) {
                Ok(Some(t)) => return ControlOutput::drive(t),
                Ok(None) => {
                    self.phase = 1;
                    self.since = now;
                }
                Err(e) => return ControlOutput::Failed(e),
            }
        }
        let waited = now - self.since;
        match self.spec.action {
            Action::Navigate | Action::Return => ControlOutput::Done("arrived".into()),
            Action::LookFor => self.face_object(input, waited),
            Action::Inspect => {
                // One full turn on the spot at 1 rad/s, looking around.
                self.turned = waited as f32;
                if self.turned >= std::f32::consts::TAU {
                    ControlOutput::Done("inspected".into())
                } else {
                    ControlOutput::drive(Twist2::new(0.0, 0.0, 1.0))
                }
            }
            Action::Charge => {
                if input.me.battery >= CHARGED {
                    ControlOutput::Done(format!("charged to {:.2}", input.me.battery))
                } else if waited > 600.0 {
                    ControlOutput::Failed("not charging at the dock".into())
                } else {
                    ControlOutput::drive(Twist2::ZERO)
                }
            }
            Action::PickUp => self.pick_up(input, waited),
            Action::Place => self.place(input, waited),
            Action::Open | Action::Close => {
                let want_open = self.spec.action == Action::Open;
                // Not on a robot that carries something for another step:
                // it would be stuck behind the door (it waits, then fails).
                if !want_open {
                    if let Some(who) = self.shut_in(input, now) {
                        let since = *self.shut_in_since.get_or_insert(now);
                        if now - since > SHUT_IN_WAIT_S {
                            return ControlOutput::Failed(format!(
                                "closing {} would shut in {who}, which is carrying or working (waited {SHUT_IN_WAIT_S:.0} s)",
                                self.object_id()
                            ));
                        }
                        self.since = now;
                        return ControlOutput::drive(Twist2::ZERO);
                    }
                    self.shut_in_since = None;
                }
                let id = self.object_id();
                let state = input.world.doors.iter().find(|d| d.id.as_str() == id);
                match state {
                    Some(d) if d.open == want_open => ControlOutput::Done("door done".into()),
                    Some(_) if waited > 2.0 => {
                        ControlOutput::Failed(format!("door {id} did not move"))
                    }
                    Some(_) => match DoorId::new(id) {
                        Ok(door) => ControlOutput::Drive {
                            twist: Twist2::ZERO,
                            gripper: None,
                            door: Some(DoorCommand {
                                door,
                                open: want_open,
                            }),
                        },
                        Err(e) => ControlOutput::Failed(e.to_string()),
                    },
                    None => ControlOutput::Failed(format!("unknown door {id}")),
                }
            }
        }
    }
}

impl Scripted {
    /// A look-for once at the object: turn to face it (the object centred
    /// in view), at most [`FACE_S`].
    fn face_object(&mut self, input: &ControlInput<'_>, waited: f64) -> ControlOutput {
        let id = self.object_id();
        let Some(o) = input.world.objects.iter().find(|o| o.id.as_str() == id) else {
            return ControlOutput::Failed(format!("unknown object {id}"));
        };
        let p = input.me.pose;
        let bearing = wrap((o.position.y - p.y).atan2(o.position.x - p.x) - p.yaw);
        if bearing.abs() < FACED_RAD || waited > FACE_S {
            return ControlOutput::Done(format!("found {id}"));
        }
        ControlOutput::drive(Twist2::new(0.0, 0.0, (2.0 * bearing).clamp(-1.0, 1.0)))
    }

    /// The place once at the location: turned to the location's heading
    /// first when a work surface lies ahead of it ([`work_surface_heading`]:
    /// the world sets the object down on it only if the arm is over it),
    /// at most [`FACE_S`]; then the gripper opens.
    fn place(&mut self, input: &ControlInput<'_>, waited: f64) -> ControlOutput {
        if input.me.held.is_none() {
            return ControlOutput::Done("placed".into());
        }
        let mut waited = waited;
        if self.phase == 1 {
            let at = self
                .spec
                .destination
                .as_deref()
                .or(self.spec.target.as_deref());
            let bearing = at
                .and_then(|l| work_surface_heading(input.scenario, l, input.radius, input.reach))
                .map(|yaw| wrap(yaw - input.me.pose.yaw));
            if let Some(b) = bearing.filter(|b| b.abs() >= FACED_RAD && waited <= FACE_S) {
                return ControlOutput::drive(Twist2::new(0.0, 0.0, (2.0 * b).clamp(-1.0, 1.0)));
            }
            // Faced (or nothing to face): the release's timer starts now.
            self.phase = 2;
            self.since = input.world.sim_time;
            waited = 0.0;
        }
        if waited > 1.0 {
            ControlOutput::Failed("could not release".into())
        } else {
            ControlOutput::Drive {
                twist: Twist2::ZERO,
                gripper: Some(GripperCommand::Open),
                door: None,
            }
        }
    }

    /// The pick-up once the approach ended: in the world's grasp range
    /// ([`flotilla_protocol::reach`]) close the gripper (opening it first
    /// if an earlier try left it closed on nothing); out of range creep
    /// straight at the object, then approach again from another side, at
    /// most [`MAX_APPROACHES`] times; the failure says what was tried.
    fn pick_up(&mut self, input: &ControlInput<'_>, waited: f64) -> ControlOutput {
        use flotilla_protocol::reach::{grasp_range, MAX_GRASP_HEIGHT};
        let id = self.object_id().to_string();
        if input.me.held.as_ref().map(|h| h.as_str()) == Some(id.as_str()) {
            // Believed once the world has run HOLD_CONFIRM_S since this
            // task began: an older snapshot may still show the object a
            // place just let go of.
            let started = self.started.unwrap_or(input.world.sim_time);
            if input.world.sim_time - started >= HOLD_CONFIRM_S {
                return ControlOutput::Done(format!("holding {id}"));
            }
            return ControlOutput::drive(Twist2::ZERO);
        }
        // Holding another object (a close took the one nearest the gripper
        // as the world saw it): set it down again before anything else, so
        // that it is not carried off with another mission's object.
        if let Some(other) = input.me.held.as_ref().filter(|h| h.as_str() != id) {
            tracing::warn!(robot = %input.me.id, holding = %other, target = %id,
                "holding another object than the one to pick up: setting it down");
            self.closing_since = None;
            return ControlOutput::Drive {
                twist: Twist2::ZERO,
                gripper: Some(GripperCommand::Open),
                door: None,
            };
        }
        let Some(obj) = input.world.objects.iter().find(|o| o.id.as_str() == id) else {
            return ControlOutput::Failed(format!("unknown object {id}"));
        };
        if let Some(holder) = obj.held_by.as_ref().filter(|h| **h != input.me.id) {
            return ControlOutput::Failed(format!("{id} is held by {holder}"));
        }
        if obj.position.z > MAX_GRASP_HEIGHT {
            return ControlOutput::Failed(format!(
                "{id} is {:.2} m up, above the gripper's {MAX_GRASP_HEIGHT} m",
                obj.position.z
            ));
        }
        let (p, o) = (input.me.pose, obj.position);
        let d = (o.x - p.x).hypot(o.y - p.y);
        self.closest = self.closest.min(d);
        let range = grasp_range(input.radius, input.reach);
        // In range, and the one the gripper would take (the graspable
        // object nearest the gripper, in front of the robot: the world's
        // rule) both within the margin and with the world's full reach (an
        // object just beyond the margin but nearer the gripper would be
        // taken instead); else it creeps at the target, turning to face it.
        let in_range = gripper_takes(input, input.reach - GRASP_MARGIN, &id)
            && gripper_takes(input, input.reach, &id);
        if !in_range && self.closing_since.is_none() {
            if waited < CREEP_S {
                let v = CREEP_SPEED.min(d - range + GRASP_MARGIN * 2.0).max(0.05);
                let (wx, wy) = ((o.x - p.x) / d.max(1e-6) * v, (o.y - p.y) / d.max(1e-6) * v);
                let (s, c) = p.yaw.sin_cos();
                let heading_err = wrap((o.y - p.y).atan2(o.x - p.x) - p.yaw);
                return ControlOutput::drive(Twist2::new(
                    c * wx + s * wy,
                    -s * wx + c * wy,
                    (2.0 * heading_err).clamp(-1.0, 1.0),
                ));
            }
            if (self.tried.len() as u32) < MAX_APPROACHES {
                // Approach again from another side.
                self.nav = None;
                self.phase = 0;
                return ControlOutput::drive(Twist2::ZERO);
            }
            return ControlOutput::Failed(format!(
                "could not reach {id}: {} approaches, closest {:.2} m, grasp range {range:.2} m",
                self.tried.len(),
                self.closest
            ));
        }
        // In range but off to the side: face it before closing, so that the
        // grasp is made with the object in view (where a learned policy,
        // which finds it in the camera, makes it).
        let bearing = wrap((o.y - p.y).atan2(o.x - p.x) - p.yaw);
        if self.closing_since.is_none() && bearing.abs() > FINAL_VIEW_RAD {
            return ControlOutput::drive(Twist2::new(0.0, 0.0, (2.0 * bearing).clamp(-1.0, 1.0)));
        }
        let now = input.world.sim_time;
        let since = *self.closing_since.get_or_insert(now);
        if now - since > 1.0 {
            return ControlOutput::Failed(format!(
                "could not grasp {id}: the gripper closed {d:.2} m from it and did not hold it"
            ));
        }
        // A gripper left closed by an earlier try must open before it can
        // close on the object.
        let gripper = if input.me.gripper == flotilla_protocol::world::GripperState::Closed {
            GripperCommand::Open
        } else {
            GripperCommand::Close
        };
        ControlOutput::Drive {
            twist: Twist2::ZERO,
            gripper: Some(gripper),
            door: None,
        }
    }
}

/// Whether a gripper closing now, with `reach`, would take `target` by the
/// world's rule ([`flotilla_protocol::reach::grasp_choice`]: of the objects
/// the scenario lets be grasped that nobody else holds, the one in reach
/// nearest the gripper), judged from the robot's snapshot. The pick-up
/// closes by it, and the stack checks a learned policy's close by it.
pub fn gripper_takes(input: &ControlInput<'_>, reach: f32, target: &str) -> bool {
    let graspable = |id: &flotilla_protocol::ids::ObjectId| {
        input
            .scenario
            .objects
            .iter()
            .any(|s| &s.id == id && s.graspable)
    };
    let p = input.me.pose;
    flotilla_protocol::reach::grasp_choice(
        [p.x, p.y],
        p.yaw,
        input.radius,
        reach,
        input
            .world
            .objects
            .iter()
            .filter(|o| (o.held_by.is_none() || o.id.as_str() == target) && graspable(&o.id))
            .map(|o| (o.id.as_str(), [o.position.x, o.position.y, o.position.z])),
    ) == Some(target)
}

/// A step kind's name, as logs and a policy's `covered` list spell it.
pub fn step_name(action: Action) -> &'static str {
    match action {
        Action::Navigate => "navigate",
        Action::LookFor => "look_for",
        Action::PickUp => "pick_up",
        Action::Place => "place",
        Action::Open => "open",
        Action::Close => "close",
        Action::Inspect => "inspect",
        Action::Charge => "charge",
        Action::Return => "return",
    }
}

/// The scripted expert for `spec`.
pub fn scripted(spec: &TaskSpec) -> Box<dyn Controller> {
    let name = step_name(spec.action);
    Box::new(Scripted {
        name,
        spec: spec.clone(),
        nav: None,
        phase: 0,
        since: 0.0,
        turned: 0.0,
        tried: Vec::new(),
        closing_since: None,
        closest: f32::INFINITY,
        held_since: None,
        shut_in_since: None,
        shut_in_check: None,
        started: None,
        in_view: false,
    })
}

/// Finds robot `id` in the world state.
pub fn my_state<'a>(world: &'a WorldState, id: &RobotId) -> Option<&'a RobotState> {
    world.robot(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A door is closed from the dock's side: a robot that comes to close
    /// it from beyond goes round to the near side, and does not shut
    /// itself in.
    #[test]
    fn a_door_is_closed_from_the_docks_side() {
        let sc = crate::gate::testkit::tiny();
        let mut w = crate::gate::testkit::world(&sc, [13.2, 4.0], &[]);
        w.doors = vec![flotilla_protocol::world::DoorState {
            id: flotilla_protocol::ids::DoorId::new("door-exit").expect("an id"),
            open: true,
        }];
        let close = TaskSpec {
            action: Action::Close,
            target: Some("door-exit".into()),
            ..pick_cup()
        };
        let grid = Grid::new(&sc, 0.3, &closed_doors(&w));
        for from in [[13.2, 4.0], [11.0, 4.0]] {
            let p = goal_point(&close, &sc, &w, &grid, 0.6, from).expect("a goal");
            assert!(p[0] < 12.0, "from {from:?} it closes from {p:?}");
        }
        // Opening needs no side: the nearer one.
        let open = TaskSpec {
            action: Action::Open,
            ..close
        };
        let p = goal_point(&open, &sc, &w, &grid, 0.6, [13.2, 4.0]).expect("a goal");
        assert!(p[0] > 12.0, "{p:?}");
    }

    /// Closing a door waits for a robot holding an object that the door
    /// would cut off from the dock (a robot that picked up a book in the
    /// kitchen while another mission closes the kitchen door), and not
    /// for one that holds nothing or stands on the dock's side.
    #[test]
    fn closing_a_door_does_not_shut_in_a_loaded_robot() {
        let sc = crate::gate::testkit::tiny();
        let me_at = [11.0, 4.0];
        // (where the other robot is, holding, at work, shut in)
        let cases = [
            ([13.2, 4.0], true, false, true),
            ([13.2, 4.0], false, false, false),
            ([13.2, 4.0], false, true, true),
            ([6.0, 4.0], true, true, false),
        ];
        for (other_at, holding, working, shut_in) in cases {
            let mut w = crate::gate::testkit::world(&sc, me_at, &[]);
            let other = w
                .robots
                .iter_mut()
                .find(|r| r.id.as_str() != "worker-1")
                .expect("a second robot");
            other.pose = Pose2::new(other_at[0], other_at[1], 0.0);
            other.held =
                holding.then(|| flotilla_protocol::ids::ObjectId::new("cup-red").expect("an id"));
            let other_id = other.id.to_string();
            let busy = if working {
                vec![other.id.clone()]
            } else {
                vec![]
            };
            let id = RobotId::new("worker-1").expect("an id");
            let me = w.robot(&id).expect("worker-1").clone();
            let input = ControlInput {
                world: &w,
                me: &me,
                scenario: &sc,
                radius: 0.3,
                reach: 0.5,
                traffic_on: false,
                traffic: None,
                busy: &busy,
            };
            assert_eq!(
                shut_in_by(&input, "door-exit"),
                shut_in.then_some(other_id),
                "other at {other_at:?}, holding {holding}, working {working}"
            );
        }
    }

    /// Kept waiting by the traffic step past its patience, a navigator
    /// drives alone for a while (a dead robot on a doorway's one cell) —
    /// but not with a person within [`PERSON_KEEPS_WAITING_M`]: their
    /// reserved cells are what holds it, and driving alone took robots into
    /// the path of a person pacing a crossing; nor while it waits its turn
    /// at the mouth of a one-lane aisle leased the other way.
    #[test]
    fn a_navigator_kept_waiting_beside_a_person_does_not_drive_alone() {
        let sc = crate::gate::testkit::tiny();
        let (here, goal) = ([6.0, 1.5], [9.0, 1.5]);
        let id = flotilla_protocol::ids::RobotId::new("worker-1").unwrap();
        let cases = [
            (vec![], false, true),
            (vec![[7.5, 2.2]], false, false),
            (vec![], true, false),
        ];
        for (humans, leased_out, drives_alone) in cases {
            let mut w = crate::gate::testkit::world(&sc, here, &humans);
            let mut nav = Navigator::new(goal);
            let mut moved_at = None;
            // 14 s of control ticks at 50 Hz, told to wait on its cell.
            for k in 0..700 {
                w.sim_time = 0.01 + k as f64 * 0.02;
                let me = w.robot(&id).unwrap().clone();
                let wait = flotilla_traffic::Advice {
                    at: 0,
                    next: 0,
                    to: here,
                    arrived: false,
                    searched: false,
                    leased_out,
                };
                let input = ControlInput {
                    world: &w,
                    me: &me,
                    scenario: &sc,
                    radius: 0.3,
                    reach: 0.5,
                    traffic_on: true,
                    traffic: Some(MyAdvice { goal, advice: wait }),
                    busy: &[],
                };
                let t = nav.step(&input).unwrap().unwrap_or(Twist2::ZERO);
                if t.speed() > 0.05 && moved_at.is_none() {
                    moved_at = Some(w.sim_time);
                }
            }
            if drives_alone {
                let at = moved_at.expect("it drives alone after its patience");
                assert!(at > TRAFFIC_PATIENCE_S, "it drove at {at} s");
            } else {
                assert_eq!(
                    moved_at, None,
                    "it drove off (person {humans:?}, leased out {leased_out})"
                );
            }
        }
    }

    /// Two objects side by side (placed at the same location): the
    /// approach point for one is where it, not its neighbour, is the
    /// nearest, even when that is the far side.
    #[test]
    fn an_approach_point_makes_the_target_the_nearest_object() {
        let sc = crate::gate::testkit::tiny();
        let grid = Grid::new(&sc, 0.3, &[]);
        let (target, other, from) = ([4.0, 3.5], [4.1, 3.5], [6.0, 3.5]);
        let d = |a: [f32; 2], b: [f32; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        let plain = approach_point(&grid, target, 0.6, from).unwrap();
        assert!(
            d(plain, other) < d(plain, target),
            "the nearest point is east"
        );
        let p = approach_point_preferring(&grid, target, 0.6, from, &[], &[other]).unwrap();
        assert!(
            d(p, target) + NEAREST_MARGIN < d(p, other),
            "{p:?}: target {} m, neighbour {} m",
            d(p, target),
            d(p, other)
        );
    }

    /// The tiny scenario with only `cup-1` lying at `cup_at` (held by
    /// worker-1 when `held`), worker-1 at `me`, world time `t`.
    fn cup_world(sc: &Scenario, cup_at: [f32; 2], held: bool, t: f64, me: Pose2) -> WorldState {
        use flotilla_protocol::ids::ObjectId;
        use flotilla_protocol::world::{GripperState, ObjectState};
        let id = RobotId::new("worker-1").unwrap();
        let cup = ObjectId::new("cup-1").unwrap();
        let mut w = crate::gate::testkit::world(sc, [me.x, me.y], &[]);
        w.sim_time = t;
        let mut o: ObjectState = serde_json::from_value(serde_json::json!({
            "id": "cup-1", "position": {"x": cup_at[0], "y": cup_at[1], "z": 0.04},
            "rotation": {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0},
            "linvel": {"x": 0.0, "y": 0.0, "z": 0.0},
            "angvel": {"x": 0.0, "y": 0.0, "z": 0.0}, "held_by": null
        }))
        .unwrap();
        if held {
            o.held_by = Some(id.clone());
        }
        w.objects = vec![o];
        for r in w.robots.iter_mut().filter(|r| r.id == id) {
            r.pose = me;
            r.held = held.then(|| cup.clone());
            r.gripper = if held {
                GripperState::Closed
            } else {
                GripperState::Open
            };
        }
        w
    }

    /// Where a pick-up of the cup at `cup_at` ends its approach, and the
    /// heading that faces the cup from there (asked of a controller of its
    /// own, starting at (2, 3.5)).
    fn cup_approach(sc: &Scenario, spec: &TaskSpec, cup_at: [f32; 2]) -> ([f32; 2], f32) {
        let mut probe = scripted(spec);
        tick_on(
            &mut probe,
            sc,
            &cup_world(sc, cup_at, false, 9.0, Pose2::new(2.0, 3.5, 0.0)),
        );
        let Some(Heading::To(g)) = probe.heading() else {
            panic!("the pick-up heads for its approach point first");
        };
        (g, (cup_at[1] - g[1]).atan2(cup_at[0] - g[0]))
    }

    fn pick_cup() -> TaskSpec {
        TaskSpec {
            id: flotilla_protocol::ids::TaskId::new_random(),
            mission: None,
            action: Action::PickUp,
            target: Some("cup-1".into()),
            destination: None,
            capability: flotilla_protocol::alloc::Capability::ObjectManipulation,
            priority: 5,
            deps: vec![],
            same_robot_as_dep: false,
            limits: Default::default(),
        }
    }

    fn tick_on(c: &mut Box<dyn Controller>, sc: &Scenario, w: &WorldState) -> ControlOutput {
        let id = RobotId::new("worker-1").unwrap();
        let me = w.robot(&id).unwrap().clone();
        c.tick(&ControlInput {
            world: w,
            me: &me,
            scenario: sc,
            radius: 0.3,
            reach: 0.5,
            traffic_on: false,
            traffic: None,
            busy: &[],
        })
    }

    /// A pick-up in reach of its object but facing 60° away from it turns
    /// on the spot to face it before closing the gripper, so that the grasp
    /// is made with the object in view; meanwhile it gives no final
    /// approach (the stack drives), then, in view, it does.
    #[test]
    fn a_pick_up_faces_the_object_before_closing() {
        let sc = crate::gate::testkit::tiny();
        let cup_at = [4.55_f32, 3.5_f32];
        let spec = pick_cup();
        // Standing on the approach point the controller picks, turned 60°
        // to the left of the cup.
        let (g, facing) = cup_approach(&sc, &spec, cup_at);
        let mut me = Pose2::new(g[0], g[1], facing + 60f32.to_radians());
        let mut c = scripted(&spec);
        let mut closed_at = None;
        for k in 0..250 {
            let t = 10.0 + k as f64 * 0.02;
            let out = tick_on(&mut c, &sc, &cup_world(&sc, cup_at, false, t, me));
            let bearing = wrap((cup_at[1] - me.y).atan2(cup_at[0] - me.x) - me.yaw);
            match out {
                ControlOutput::Drive {
                    gripper: Some(GripperCommand::Close),
                    ..
                } => {
                    assert!(
                        bearing.abs() < FINAL_VIEW_RAD,
                        "closed with the cup {bearing:.2} rad off"
                    );
                    assert!(c.guidance().final_approach, "in view: the final approach");
                    closed_at = Some(t);
                    break;
                }
                ControlOutput::Drive { twist, .. } => {
                    if bearing.abs() > FINAL_VIEW_RAD {
                        assert!(
                            !c.guidance().final_approach,
                            "out of view, yet a final approach"
                        );
                    }
                    me.x += (twist.vx * me.yaw.cos() - twist.vy * me.yaw.sin()) * 0.02;
                    me.y += (twist.vx * me.yaw.sin() + twist.vy * me.yaw.cos()) * 0.02;
                    me.yaw += twist.wz * 0.02;
                }
                other => panic!("{other:?} at {t:.2} s"),
            }
        }
        assert!(closed_at.is_some(), "it never closed the gripper");
    }

    fn place_cup(at: &str) -> TaskSpec {
        TaskSpec {
            action: Action::Place,
            destination: Some(at.into()),
            ..pick_cup()
        }
    }

    /// A place at a table's location, the robot arrived facing along the
    /// table's edge, turns to face the table before the gripper opens: the
    /// world sets the object down on the table's top only with the arm
    /// over it (else on the floor in front, in the way of every robot that
    /// comes for an object on the table). At a room (no surface ahead) it
    /// opens at once.
    #[test]
    fn a_place_at_a_table_faces_the_table_before_opening() {
        let sc = crate::gate::testkit::tiny();
        let north = std::f32::consts::FRAC_PI_2;
        for (at, turns) in [("table", true), ("kitchen", false)] {
            let l = sc.location(at).unwrap().pose;
            let mut me = Pose2::new(l[0], l[1], 0.0);
            let mut c = scripted(&place_cup(at));
            let mut opened = None;
            for k in 0..300 {
                let t = 10.0 + k as f64 * 0.02;
                let w = cup_world(&sc, [l[0] + 0.5, l[1]], true, t, me);
                match tick_on(&mut c, &sc, &w) {
                    ControlOutput::Drive {
                        gripper: Some(GripperCommand::Open),
                        ..
                    } => {
                        opened = Some(me.yaw);
                        break;
                    }
                    ControlOutput::Drive { twist, .. } => {
                        assert!(twist.vx == 0.0 && twist.vy == 0.0, "{at}: drove {twist:?}");
                        me.yaw += twist.wz * 0.02;
                    }
                    other => panic!("{at}: {other:?} at {t:.2} s"),
                }
            }
            let yaw = opened.unwrap_or_else(|| panic!("{at}: never opened"));
            if turns {
                assert!(
                    (yaw - north).abs() < FACED_RAD,
                    "{at}: opened at {yaw:.2} rad"
                );
            } else {
                assert_eq!(yaw, 0.0, "{at}: turned before opening");
            }
        }
    }

    /// A work surface lies ahead of the warehouse's table and packing
    /// station, not of a room, nor of a rack (taller than a gripper reaches).
    #[test]
    fn work_surfaces_lie_ahead_of_the_table_and_the_bench_only() {
        let sc =
            Scenario::from_json(include_str!("../../sim-world/scenarios/warehouse.json")).unwrap();
        for (at, surface) in [
            ("table", true),
            ("packing-station", true),
            ("kitchen", false),
            ("shelf-a", false),
        ] {
            let h = work_surface_heading(&sc, at, 0.3, 0.5);
            assert_eq!(h.is_some(), surface, "{at}: {h:?}");
        }
    }

    /// `w` with `book-1` lying at `at` (held by worker-1 when `held`).
    fn with_book(mut w: WorldState, at: [f32; 2], held: bool) -> WorldState {
        use flotilla_protocol::ids::ObjectId;
        use flotilla_protocol::world::GripperState;
        let mut book = w.objects[0].clone();
        book.id = ObjectId::new("book-1").unwrap();
        book.position.x = at[0];
        book.position.y = at[1];
        let me = RobotId::new("worker-1").unwrap();
        book.held_by = held.then(|| me.clone());
        w.objects.push(book);
        if held {
            for r in w.robots.iter_mut().filter(|r| r.id == me) {
                r.held = Some(ObjectId::new("book-1").unwrap());
                r.gripper = GripperState::Closed;
            }
        }
        w
    }

    /// A pick-up closes only when the world's rule, with the gripper's
    /// full reach, would take its object: another object lying just beyond
    /// the controller's margin but nearer the gripper (here straight ahead
    /// of a robot turned 35° from its cup, still in view) would be taken
    /// instead, and the robot, left holding it, closed on it again and
    /// again (three tries, "did not hold it", over real Zenoh). And a robot
    /// holding another object sets it down before anything else.
    #[test]
    fn a_pick_up_closes_only_when_the_gripper_would_take_its_object() {
        use flotilla_protocol::reach::grasp_choice;
        let sc = crate::gate::testkit::tiny();
        let cup_at = [4.55_f32, 3.5_f32];
        let spec = pick_cup();
        let (g, facing) = cup_approach(&sc, &spec, cup_at);
        let mut me = Pose2::new(g[0], g[1], facing + 35f32.to_radians());
        let book_at = [g[0] + 0.77 * me.yaw.cos(), g[1] + 0.77 * me.yaw.sin()];
        let world =
            |me: Pose2, t: f64| with_book(cup_world(&sc, cup_at, false, t, me), book_at, false);
        let taken = |w: &WorldState, me: Pose2| {
            grasp_choice(
                [me.x, me.y],
                me.yaw,
                0.3,
                0.5,
                w.objects.iter().map(|o| {
                    (
                        o.id.as_str().to_string(),
                        [o.position.x, o.position.y, o.position.z],
                    )
                }),
            )
        };
        assert_eq!(
            taken(&world(me, 10.0), me).as_deref(),
            Some("book-1"),
            "the set-up: the world would take the book here"
        );
        let mut c = scripted(&spec);
        let mut closed = false;
        for k in 0..400 {
            let t = 10.0 + k as f64 * 0.02;
            let w = world(me, t);
            match tick_on(&mut c, &sc, &w) {
                ControlOutput::Drive {
                    gripper: Some(GripperCommand::Close),
                    ..
                } => {
                    assert_eq!(
                        taken(&w, me).as_deref(),
                        Some("cup-1"),
                        "closed at {t:.2} s where the world takes another object"
                    );
                    closed = true;
                    break;
                }
                ControlOutput::Drive { twist, .. } => {
                    me.x += (twist.vx * me.yaw.cos() - twist.vy * me.yaw.sin()) * 0.02;
                    me.y += (twist.vx * me.yaw.sin() + twist.vy * me.yaw.cos()) * 0.02;
                    me.yaw += twist.wz * 0.02;
                }
                other => panic!("{other:?} at {t:.2} s"),
            }
        }
        assert!(closed, "it never closed the gripper on the cup");
        // Holding the book: it sets it down first.
        let mut c = scripted(&spec);
        let me = Pose2::new(g[0], g[1], facing);
        let w = with_book(cup_world(&sc, cup_at, false, 10.0, me), book_at, true);
        tick_on(&mut c, &sc, &cup_world(&sc, cup_at, false, 9.9, me));
        let out = tick_on(&mut c, &sc, &w);
        assert!(
            matches!(
                out,
                ControlOutput::Drive {
                    gripper: Some(GripperCommand::Open),
                    ..
                }
            ),
            "holding the book, a pick-up of the cup: {out:?}"
        );
    }

    /// A pick-up that starts on a snapshot still showing the object in the
    /// gripper (a place let go of it an instant before) does not report
    /// "holding" at once: over real Zenoh that finished a pick-up of an
    /// object lying on the floor. Only a hold seen [`HOLD_CONFIRM_S`] of
    /// world time later counts; when the next snapshot shows the object
    /// let go, the pick-up goes on to grasp it.
    #[test]
    fn a_pick_up_does_not_believe_a_hold_on_a_snapshot_older_than_the_task() {
        let sc = crate::gate::testkit::tiny();
        let cup_at = [4.55_f32, 3.5_f32];
        let world = |held: bool, t: f64, me: Pose2| cup_world(&sc, cup_at, held, t, me);
        let spec = pick_cup();
        let tick = |c: &mut Box<dyn Controller>, w: &WorldState| tick_on(c, &sc, w);
        // Where the approach ends: the goal a controller picks, facing the
        // cup (asked of a controller of its own: the one tested starts
        // there, its first snapshot the stale one).
        let at_goal = || {
            let mut c = scripted(&spec);
            tick(&mut c, &world(false, 9.0, Pose2::new(2.0, 3.5, 0.0)));
            let Some(Heading::To(g)) = c.heading() else {
                panic!("the pick-up heads for its approach point first");
            };
            Pose2::new(g[0], g[1], (cup_at[1] - g[1]).atan2(cup_at[0] - g[0]))
        };
        // Arrived on a snapshot still showing the cup in the gripper for
        // 0.4 s, then the world shows it let go.
        let me = at_goal();
        let mut c = scripted(&spec);
        let mut closed = false;
        for k in 0..150 {
            let t = 10.0 + k as f64 * 0.02;
            let out = tick(&mut c, &world(t < 10.4, t, me));
            assert!(
                !matches!(out, ControlOutput::Done(_)),
                "done at {t:.2} s on a stale hold: {out:?}"
            );
            if let ControlOutput::Drive {
                gripper: Some(GripperCommand::Close),
                ..
            } = out
            {
                closed = true;
                break;
            }
        }
        assert!(closed, "it never closed the gripper on the cup");
        // A hold that lasts is believed, HOLD_CONFIRM_S after the start.
        let me = at_goal();
        let mut c = scripted(&spec);
        let mut done_at = None;
        for k in 0..100 {
            let t = 10.0 + k as f64 * 0.02;
            if let ControlOutput::Done(_) = tick(&mut c, &world(true, t, me)) {
                done_at = Some(t);
                break;
            }
        }
        let t = done_at.expect("a lasting hold is believed");
        assert!(t - 10.0 >= HOLD_CONFIRM_S - 1e-9, "believed at {t}");
    }
}
