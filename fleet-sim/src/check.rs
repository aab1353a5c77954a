//! Checkers that judge a run from the world's own record, not from what
//! agents say about themselves: contacts (and whether a robot was moving),
//! which robot grasped and released which object, which robot came to
//! which location, two robots executing one task at once, claims of
//! success the world does not bear out, missions stranded past their
//! deadline, and whether the replicas' task tables agree at the end.

use flotilla_protocol::alloc::{Action, TaskDone, TaskSpec, TaskTable};
use flotilla_protocol::event::{Body, CollisionKind, EventKind, WorldEvent};
use flotilla_protocol::ids::{ObjectId, RobotId, TaskId};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldState;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// A robot moving faster than this is moving (m/s).
pub const MOVING_SPEED: f32 = 0.02;
/// A robot this close to a location's pose is at it (m; BRIEF.md's
/// navigation accuracy is 10 cm, issue 12's "at the goal" 0.25 m).
pub const AT_GOAL_M: f32 = 0.25;
/// A robot this close to a location has come to it (m): the controllers
/// end a navigation within `CLOSE_ENOUGH` (1.0 m) when the goal itself is
/// blocked.
pub const VISIT_M: f32 = 1.1;
/// A placed object this close to where a robot stands at the destination
/// is there (m): the robot's radius and reach plus 0.4 m.
pub const PLACE_M: f32 = 1.2;

/// One contact from the world's events.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Contact {
    pub t_s: f64,
    pub robot: RobotId,
    pub other: String,
    pub kind: String,
    pub force_n: f32,
    /// The robot (or, robot–robot, either robot) was moving.
    pub moving: bool,
}

/// What the world recorded and the checks found.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Record {
    pub contacts: Vec<Contact>,
    /// (time, robot, object) of every grasp.
    pub grasps: Vec<(f64, RobotId, ObjectId)>,
    /// (time, robot, object) of every release.
    pub releases: Vec<(f64, RobotId, ObjectId)>,
    /// (time, robot, door, open) of every door change.
    pub doors: Vec<(f64, RobotId, String, bool)>,
    /// First time each robot came within [`VISIT_M`] of each location.
    pub visits: BTreeMap<(RobotId, String), f64>,
    /// First time each robot came within [`AT_GOAL_M`] of each location.
    pub at_goal: BTreeMap<(RobotId, String), f64>,
    /// Tasks two robots executed at once, both moving (task, robots, t).
    pub double_executions: Vec<(TaskId, Vec<RobotId>, f64)>,
    /// Successful completions the world does not bear out.
    pub unverified_claims: Vec<String>,
    /// Successful completions the world confirmed.
    pub verified_claims: u64,
    /// Successful completions of steps the world cannot judge (look_for,
    /// charge).
    pub unjudged_claims: u64,
}

impl Record {
    /// Contacts with a robot moving (must be none).
    pub fn moving_contacts(&self) -> usize {
        self.contacts.iter().filter(|c| c.moving).count()
    }
}

/// Watches the world and the agents during a run.
#[derive(Debug, Default)]
pub struct Checker {
    pub record: Record,
    double_seen: BTreeSet<TaskId>,
    /// Successful completions seen (first per task), to verify at the end.
    claims: BTreeMap<TaskId, (TaskDone, TaskSpec)>,
    /// Tasks completed more than once (successfully, by different robots).
    pub repeated: Vec<(TaskId, RobotId, RobotId)>,
}

fn speed(w: &WorldState, id: &RobotId) -> f32 {
    w.robot(id).map_or(0.0, |r| r.twist.speed())
}

impl Checker {
    pub fn new() -> Checker {
        Checker::default()
    }

    /// The world's events of one step, with the state they happened in.
    pub fn on_events(&mut self, events: &[WorldEvent], world: &WorldState) {
        for ev in events {
            let t = ev.sim_time;
            match &ev.event {
                EventKind::Collision {
                    robot,
                    other,
                    kind,
                    force_n,
                } => {
                    let (other_name, other_v) = match other {
                        Body::Robot(o) => (o.to_string(), speed(world, o)),
                        Body::Human(h) => (h.to_string(), 0.0),
                        Body::Static(s) => (s.clone(), 0.0),
                    };
                    let moving = speed(world, robot).max(other_v) > MOVING_SPEED;
                    self.record.contacts.push(Contact {
                        t_s: t,
                        robot: robot.clone(),
                        other: other_name,
                        kind: match kind {
                            CollisionKind::RobotHuman => "robot_human",
                            CollisionKind::RobotRobot => "robot_robot",
                            CollisionKind::RobotStatic => "robot_static",
                        }
                        .to_string(),
                        force_n: *force_n,
                        moving,
                    });
                }
                EventKind::Grasped { robot, object } => {
                    self.record.grasps.push((t, robot.clone(), object.clone()))
                }
                EventKind::Released { robot, object } => {
                    self.record
                        .releases
                        .push((t, robot.clone(), object.clone()))
                }
                EventKind::DoorChanged { robot, door, open } => {
                    self.record
                        .doors
                        .push((t, robot.clone(), door.to_string(), *open))
                }
                _ => {}
            }
        }
    }

    /// A sample of the world and of who executes what (running agents
    /// only): visits, and two robots on one task at once.
    pub fn sample(
        &mut self,
        world: &WorldState,
        scenario: &Scenario,
        executing: &[(RobotId, TaskId)],
    ) {
        for r in &world.robots {
            for l in &scenario.locations {
                let d = (r.pose.x - l.pose[0]).hypot(r.pose.y - l.pose[1]);
                let key = (r.id.clone(), l.name.to_string());
                if d <= VISIT_M {
                    self.record
                        .visits
                        .entry(key.clone())
                        .or_insert(world.sim_time);
                }
                if d <= AT_GOAL_M {
                    self.record.at_goal.entry(key).or_insert(world.sim_time);
                }
            }
        }
        let mut by_task: BTreeMap<TaskId, Vec<RobotId>> = BTreeMap::new();
        for (robot, task) in executing {
            if speed(world, robot) > MOVING_SPEED {
                by_task.entry(*task).or_default().push(robot.clone());
            }
        }
        for (task, robots) in by_task {
            if robots.len() > 1 && self.double_seen.insert(task) {
                self.record
                    .double_executions
                    .push((task, robots, world.sim_time));
            }
        }
    }

    /// A completion the gateway saw on the wire (to verify at the end).
    pub fn on_done(&mut self, d: &TaskDone, spec: Option<&TaskSpec>) {
        if !d.success {
            return;
        }
        let Some(spec) = spec else { return };
        match self.claims.get(&d.task) {
            Some((first, _)) if first.agent != d.agent => {
                self.repeated
                    .push((d.task, first.agent.clone(), d.agent.clone()))
            }
            Some(_) => {}
            None => {
                self.claims.insert(d.task, (d.clone(), spec.clone()));
            }
        }
    }

    /// Checks every claimed success against the world's record.
    pub fn verify_claims(&mut self, world: &WorldState, scenario: &Scenario) {
        let claims = std::mem::take(&mut self.claims);
        for (task, (d, spec)) in &claims {
            let who = &d.agent;
            let target = spec.target.clone().unwrap_or_default();
            let verdict: Option<bool> = match spec.action {
                Action::Navigate | Action::Inspect => Some(
                    self.record
                        .visits
                        .contains_key(&(who.clone(), target.clone())),
                ),
                Action::Return => Some(
                    self.record
                        .visits
                        .contains_key(&(who.clone(), scenario.battery.dock.to_string())),
                ),
                Action::PickUp => Some(
                    self.record
                        .grasps
                        .iter()
                        .any(|(_, r, o)| r == who && o.as_str() == target),
                ),
                Action::Place => {
                    let released = self
                        .record
                        .releases
                        .iter()
                        .any(|(_, r, o)| r == who && o.as_str() == target);
                    let dest = spec.destination.as_deref().unwrap_or_default();
                    let there = match (
                        scenario.location(dest),
                        world.objects.iter().find(|o| o.id.as_str() == target),
                    ) {
                        (Some(l), Some(o)) => {
                            (o.position.x - l.pose[0]).hypot(o.position.y - l.pose[1]) <= PLACE_M
                                && o.held_by.is_none()
                        }
                        _ => false,
                    };
                    Some(released && there)
                }
                Action::Open | Action::Close => {
                    let want = spec.action == Action::Open;
                    Some(
                        self.record
                            .doors
                            .iter()
                            .any(|(_, r, door, open)| r == who && *door == target && *open == want)
                            || world
                                .doors
                                .iter()
                                .any(|dr| dr.id.as_str() == target && dr.open == want),
                    )
                }
                Action::LookFor | Action::Charge => None,
            };
            match verdict {
                Some(true) => self.record.verified_claims += 1,
                Some(false) => self.record.unverified_claims.push(format!(
                    "{:?} {} (task {task}) claimed by {who}: the world shows no such thing",
                    spec.action, target
                )),
                None => self.record.unjudged_claims += 1,
            }
        }
        self.claims = claims;
    }
}

/// Whether the replicas agree: every table holds the same tasks in the
/// same states (promises are each voter's own and are left out). Returns
/// the agents whose table differs from the first one's.
pub fn diverging_tables(tables: &[TaskTable]) -> Vec<RobotId> {
    let key = |t: &TaskTable| {
        let states: Vec<(TaskId, &flotilla_protocol::alloc::TaskState)> =
            t.tasks.iter().map(|e| (e.spec.id, &e.state)).collect();
        serde_json::to_string(&states).unwrap_or_default()
    };
    let Some(first) = tables.first().map(key) else {
        return Vec::new();
    };
    tables
        .iter()
        .filter(|t| key(t) != first)
        .map(|t| t.agent.clone())
        .collect()
}
