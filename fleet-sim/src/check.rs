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
    /// (time, robot, object, where the object came to rest: x, y) of every
    /// release.
    pub releases: Vec<(f64, RobotId, ObjectId, [f32; 2])>,
    /// (time, robot, why) of every grasp the world refused.
    pub grasp_failures: Vec<(f64, RobotId, String)>,
    /// (time, robot, door, open) of every door change.
    pub doors: Vec<(f64, RobotId, String, bool)>,
    /// First time each robot came within [`VISIT_M`] of each location.
    pub visits: BTreeMap<RobotId, BTreeMap<String, f64>>,
    /// First time each robot came within [`AT_GOAL_M`] of each location.
    pub at_goal: BTreeMap<RobotId, BTreeMap<String, f64>>,
    /// Tasks two robots executed at once, both moving (task, robots, t).
    pub double_executions: Vec<(TaskId, Vec<RobotId>, f64)>,
    /// Successful completions the world does not bear out.
    pub unverified_claims: Vec<String>,
    /// Successful completions the world confirmed.
    pub verified_claims: u64,
    /// Successful completions of steps the world cannot judge (look_for,
    /// charge).
    pub unjudged_claims: u64,
    /// Robots the world stopped because their command's snapshot outlived
    /// the reaction time their gate allowed.
    pub stale_commands: u64,
}

impl Record {
    /// Whether `robot` came to `location`.
    pub fn visited(&self, robot: &RobotId, location: &str) -> bool {
        self.visits
            .get(robot)
            .is_some_and(|m| m.contains_key(location))
    }

    /// (robot, location) pairs visited.
    pub fn visit_count(&self) -> usize {
        self.visits.values().map(BTreeMap::len).sum()
    }

    /// Whether the world's record shows `spec` done by `who`: `None` for a
    /// step the world cannot judge (look_for, charge).
    pub fn bears_out(
        &self,
        who: &RobotId,
        spec: &TaskSpec,
        world: &WorldState,
        scenario: &Scenario,
    ) -> Option<bool> {
        let target = spec.target.clone().unwrap_or_default();
        match spec.action {
            Action::Navigate | Action::Inspect => Some(self.visited(who, &target)),
            Action::Return => Some(self.visited(who, scenario.battery.dock.as_str())),
            Action::PickUp => Some(
                self.grasps
                    .iter()
                    .any(|(_, r, o)| r == who && o.as_str() == target),
            ),
            Action::Place => {
                // Released by the claimant where the destination is
                // (judged where it came to rest then: a later mission
                // may move it again).
                let dest = spec.destination.as_deref().unwrap_or_default();
                Some(scenario.location(dest).is_some_and(|l| {
                    self.releases.iter().any(|(_, r, o, at)| {
                        r == who
                            && o.as_str() == target
                            && (at[0] - l.pose[0]).hypot(at[1] - l.pose[1]) <= PLACE_M
                    })
                }))
            }
            Action::Open | Action::Close => {
                let want = spec.action == Action::Open;
                Some(
                    self.doors
                        .iter()
                        .any(|(_, r, door, open)| r == who && *door == target && *open == want)
                        || world
                            .doors
                            .iter()
                            .any(|dr| dr.id.as_str() == target && dr.open == want),
                )
            }
            Action::LookFor | Action::Charge => None,
        }
    }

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
                EventKind::GraspFailed { robot, reason } => {
                    self.record
                        .grasp_failures
                        .push((t, robot.clone(), reason.clone()))
                }
                EventKind::Released { robot, object } => {
                    let at = world
                        .objects
                        .iter()
                        .find(|o| &o.id == object)
                        .map_or([f32::NAN, f32::NAN], |o| [o.position.x, o.position.y]);
                    self.record
                        .releases
                        .push((t, robot.clone(), object.clone(), at))
                }
                EventKind::DoorChanged { robot, door, open } => {
                    self.record
                        .doors
                        .push((t, robot.clone(), door.to_string(), *open))
                }
                EventKind::StaleCommand { .. } => self.record.stale_commands += 1,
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
                for (limit, log) in [
                    (VISIT_M, &mut self.record.visits),
                    (AT_GOAL_M, &mut self.record.at_goal),
                ] {
                    if d <= limit {
                        log.entry(r.id.clone())
                            .or_default()
                            .entry(l.name.to_string())
                            .or_insert(world.sim_time);
                    }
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
            let verdict = self.record.bears_out(who, spec, world, scenario);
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
    table_differences(tables)
        .into_iter()
        .map(|(a, _)| a)
        .collect()
}

/// For each agent whose table differs from the first one's: the first
/// task that differs, with both states.
pub fn table_differences(tables: &[TaskTable]) -> Vec<(RobotId, String)> {
    use flotilla_protocol::alloc::TaskState;
    let states = |t: &TaskTable| -> BTreeMap<TaskId, TaskState> {
        t.tasks
            .iter()
            .map(|e| (e.spec.id, e.state.clone()))
            .collect()
    };
    let Some(first) = tables.first() else {
        return Vec::new();
    };
    let base = states(first);
    let mut out = Vec::new();
    for t in &tables[1..] {
        let mine = states(t);
        if mine == base {
            continue;
        }
        let ids: BTreeSet<&TaskId> = base.keys().chain(mine.keys()).collect();
        let what = ids
            .into_iter()
            .find(|id| base.get(id) != mine.get(id))
            .map(|id| {
                format!(
                    "task {id}: {} has {:?}, {} has {:?}",
                    first.agent,
                    base.get(id),
                    t.agent,
                    mine.get(id)
                )
            })
            .unwrap_or_default();
        out.push((t.agent.clone(), what));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use flotilla_protocol::alloc::{Ballot, Capability, TaskEntry, TaskState};
    use flotilla_protocol::PROTOCOL_VERSION;

    fn warehouse() -> (Scenario, WorldState) {
        let s = sim_world::scenario_file::load(
            &sim_world::scenario_file::shipped_dir().join("warehouse.json"),
        )
        .unwrap();
        let w = sim_world::World::new(s.clone()).state();
        (s, w)
    }

    fn rid(s: &str) -> RobotId {
        RobotId::new(s.to_string()).unwrap()
    }

    fn spec(action: Action, target: &str) -> TaskSpec {
        TaskSpec {
            id: TaskId::from_bits(7),
            mission: None,
            action,
            target: Some(target.into()),
            destination: None,
            capability: Capability::Mobility,
            priority: 5,
            deps: Vec::new(),
            same_robot_as_dep: false,
            limits: Default::default(),
        }
    }

    fn done(task: TaskId, agent: &str) -> TaskDone {
        TaskDone {
            v: PROTOCOL_VERSION,
            task,
            agent: rid(agent),
            ballot: Ballot {
                round: 1,
                proposer: rid("leader-1"),
            },
            success: true,
            detail: String::new(),
            handed_back: false,
        }
    }

    #[test]
    fn a_contact_with_a_moving_robot_is_flagged_and_a_stopped_one_is_not() {
        let (_, mut w) = warehouse();
        let r = w.robots[0].id.clone();
        let ev = |t| WorldEvent {
            v: PROTOCOL_VERSION,
            seq: 1,
            step: 1,
            sim_time: t,
            event: EventKind::Collision {
                robot: r.clone(),
                other: Body::Static("rack-a".into()),
                kind: CollisionKind::RobotStatic,
                force_n: 80.0,
            },
        };
        let mut c = Checker::new();
        c.on_events(&[ev(1.0)], &w);
        assert_eq!(c.record.moving_contacts(), 0);
        w.robots[0].twist.vx = 0.5;
        c.on_events(&[ev(2.0)], &w);
        assert_eq!(c.record.moving_contacts(), 1);
        assert_eq!(c.record.contacts.len(), 2);
    }

    #[test]
    fn two_moving_robots_on_one_task_are_a_double_execution() {
        let (sc, mut w) = warehouse();
        let (a, b) = (w.robots[0].id.clone(), w.robots[1].id.clone());
        let t = TaskId::from_bits(1);
        let mut c = Checker::new();
        c.sample(&w, &sc, &[(a.clone(), t), (b.clone(), t)]);
        assert!(c.record.double_executions.is_empty(), "both stand still");
        w.robots[0].twist.vx = 0.3;
        w.robots[1].twist.vy = 0.3;
        c.sample(&w, &sc, &[(a, t), (b, t)]);
        assert_eq!(c.record.double_executions.len(), 1);
    }

    #[test]
    fn a_claim_the_world_does_not_bear_out_is_unverified() {
        let (sc, mut w) = warehouse();
        let mut c = Checker::new();
        // worker-1 claims a pick-up nobody saw and a navigation it did not make.
        let pick = spec(Action::PickUp, "cup-red");
        c.on_done(&done(pick.id, "worker-1"), Some(&pick));
        let mut nav = spec(Action::Navigate, "kitchen");
        nav.id = TaskId::from_bits(8);
        c.on_done(&done(nav.id, "worker-1"), Some(&nav));
        c.verify_claims(&w, &sc);
        assert_eq!(c.record.unverified_claims.len(), 2, "{:?}", c.record);
        // Once the world shows them, they are verified.
        let mut c2 = Checker::new();
        c2.on_done(&done(pick.id, "worker-1"), Some(&pick));
        c2.on_done(&done(nav.id, "worker-1"), Some(&nav));
        let k = sc.location("kitchen").unwrap().pose;
        let me = w
            .robots
            .iter_mut()
            .find(|r| r.id.as_str() == "worker-1")
            .unwrap();
        me.pose.x = k[0];
        me.pose.y = k[1];
        c2.sample(&w, &sc, &[]);
        c2.record.grasps.push((
            1.0,
            rid("worker-1"),
            ObjectId::new("cup-red".to_string()).unwrap(),
        ));
        c2.verify_claims(&w, &sc);
        assert!(c2.record.unverified_claims.is_empty(), "{:?}", c2.record);
        assert_eq!(c2.record.verified_claims, 2);
        // A second robot completing the same task is a repetition.
        c2.on_done(&done(pick.id, "worker-2"), Some(&pick));
        assert_eq!(c2.repeated.len(), 1);
    }

    #[test]
    fn tables_that_differ_in_a_state_diverge_but_promises_do_not_count() {
        let entry = |state: TaskState, promised: Option<u64>| TaskEntry {
            spec: spec(Action::Navigate, "kitchen"),
            state,
            promised: promised.map(|round| Ballot {
                round,
                proposer: rid("leader-1"),
            }),
        };
        let table = |agent: &str, e: TaskEntry| TaskTable {
            v: PROTOCOL_VERSION,
            agent: rid(agent),
            highest_round: 1,
            tasks: vec![e],
        };
        let done = TaskState::Done {
            agent: rid("worker-1"),
        };
        let a = table("worker-1", entry(done.clone(), Some(1)));
        let b = table("worker-2", entry(done, Some(2)));
        let c = table("worker-3", entry(TaskState::Pending, None));
        assert!(diverging_tables(&[a.clone(), b.clone()]).is_empty());
        assert_eq!(diverging_tables(&[a, b, c]), vec![rid("worker-3")]);
    }
}
