//! The execution part of an agent: the task in hand and its controller,
//! the trip to the dock when the battery runs low, and fencing (a task
//! held under a newer ballot elsewhere is dropped at once). Plain logic:
//! each control tick it reads the [`WorldView`] and says what to drive;
//! the core sends that through the guard.

use crate::controller::{self, ControlInput, ControlOutput, Controller, Heading, Navigator};
use crate::table::Table;
use crate::traffic::MyAdvice;
use crate::view::WorldView;
use flotilla_protocol::alloc::{Action, Ballot, TaskDone, TaskState};
use flotilla_protocol::command::{DoorCommand, GripperCommand};
use flotilla_protocol::geometry::Twist2;
use flotilla_protocol::ids::{RobotId, TaskId};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::PROTOCOL_VERSION;

struct Exec {
    task: TaskId,
    action: Action,
    /// The object or place the task names.
    target: Option<String>,
    ballot: Ballot,
    controller: Box<dyn Controller>,
    /// The assignment lease: renewed by progress.
    progress: Progress,
}

/// An executing robot that has made no progress toward its goal for this
/// long (world s, not counting time held by the guard or the membership)
/// cannot act: it gives its task back, as a latched or flat one does
/// (the assignment lease, renewed by progress). Longer than any wait the
/// traffic step or a person makes a robot stand through (an aisle lease,
/// a person stepping aside: seconds), shorter than the gateway's patience.
pub const PROGRESS_LEASE_S: f64 = 60.0;
/// Getting this much closer to the goal than ever before in the task (m)
/// renews the lease; so does a new goal (the next phase of the task:
/// approach, grasp, carry) or working on the spot.
pub const PROGRESS_M: f32 = 0.5;

/// When the task in hand last made progress, and how close it has come.
#[derive(Debug, Clone, Copy)]
struct Progress {
    /// World time of the last progress (`None`: not yet ticked).
    since: Option<f64>,
    goal: Option<[f32; 2]>,
    best: f32,
}

impl Progress {
    const NEW: Progress = Progress {
        since: None,
        goal: None,
        best: f32::INFINITY,
    };

    /// One tick: `heading` is where the controller takes the robot at `at`.
    fn tick(&mut self, at: f64, here: [f32; 2], heading: Option<Heading>, waiting: bool) {
        let renewed = match heading {
            _ if waiting => true,
            Some(Heading::Working) => true,
            Some(Heading::To(g)) => {
                let d = (g[0] - here[0]).hypot(g[1] - here[1]);
                let moved_goal = self
                    .goal
                    .is_none_or(|o| (o[0] - g[0]).hypot(o[1] - g[1]) > PROGRESS_M);
                if moved_goal {
                    self.goal = Some(g);
                    self.best = d;
                    true
                } else if d < self.best - PROGRESS_M {
                    self.best = d;
                    true
                } else {
                    false
                }
            }
            None => false,
        };
        if renewed || self.since.is_none() {
            self.since = Some(at);
        }
    }

    /// Time held (the robot was not allowed to move) does not count.
    fn held(&mut self, at: f64) {
        if self.since.is_some() {
            self.since = Some(at);
        }
    }

    fn stalled_for(&self, at: f64) -> f64 {
        self.since.map_or(0.0, |s| (at - s).max(0.0))
    }
}

/// Whether a failed step of this kind is worth another robot's try.
pub fn retryable(action: Action) -> bool {
    !matches!(action, Action::Place)
}

/// What a control tick asks the robot to do.
#[derive(Debug, Clone, PartialEq)]
pub enum Drive {
    /// Drive as asked (a controller's or the charger's command).
    Move {
        twist: Twist2,
        gripper: Option<GripperCommand>,
        door: Option<DoorCommand>,
    },
    /// The task in hand finished (or failed): report it, then stop.
    Finished(TaskDone),
    /// Nothing to do: stand still.
    Stop,
}

/// One agent's execution state.
pub struct Execution {
    me: RobotId,
    exec: Option<Exec>,
    charger: Option<Navigator>,
    /// Opportunity charging: an idle robot below [`TOP_UP_BELOW`] on its
    /// way to (or at) a free dock; it stays available for tasks.
    top_up: Option<Navigator>,
    /// Where the robot waits when idle (with the traffic layer on), and the
    /// navigator taking it there.
    park_at: Option<[f32; 2]>,
    parker: Option<Navigator>,
    /// To the parking spot while the task in hand waits for the world
    /// (an object another robot carries): out of the way, not pinned on
    /// the spot where the wait began (a doorway, another task's approach).
    aside: Option<Navigator>,
    /// World time the robot became idle.
    idle_since: Option<f64>,
    tasks_done: u64,
    /// The learned policy for the steps it covers (`None`: scripted).
    policy: Option<std::sync::Arc<crate::vla::VlaSetup>>,
    /// Label noise for demonstrations (`None`: never perturbed).
    noise: Option<crate::noise::LabelNoise>,
}

/// An idle robot waits this long where it stopped (world s) before it
/// drives to its parking spot: a cancelled robot stands still, and one that
/// gets its next task at once does not set off home first.
pub const PARK_AFTER_S: f64 = 5.0;

/// An idle robot whose battery is below this tops up at the dock while
/// the dock is free (opportunity charging, as fleets do between jobs):
/// otherwise a fleet kept busy drifts down together until every robot
/// lies just above the reserve, too low to afford any task and too high
/// to charge.
pub const TOP_UP_BELOW: f32 = 0.5;

impl Execution {
    pub fn new(me: RobotId) -> Execution {
        Execution {
            me,
            exec: None,
            charger: None,
            top_up: None,
            park_at: None,
            parker: None,
            aside: None,
            idle_since: None,
            tasks_done: 0,
            policy: None,
            noise: None,
        }
    }

    /// Perturbs a share of the steps the experts drive (recording only:
    /// [`crate::noise`]).
    pub fn set_label_noise(&mut self, noise: Option<crate::noise::LabelNoise>) {
        self.noise = noise;
    }

    /// Drives the steps the policy covers with it (`None`: scripted).
    pub fn set_policy(&mut self, policy: Option<std::sync::Arc<crate::vla::VlaSetup>>) {
        self.policy = policy;
    }

    /// Where an idle robot parks (`None`: it stays where it finished).
    pub fn set_parking(&mut self, at: Option<[f32; 2]>) {
        if self.park_at != at {
            self.parker = None;
        }
        self.park_at = at;
    }

    /// Where the robot is being taken, and whether that is to park.
    pub fn heading(&self) -> Option<(Heading, bool)> {
        if let Some(ex) = &self.exec {
            if let Some(a) = self.aside.as_ref().filter(|_| ex.controller.waiting()) {
                return Some((Heading::To(a.goal()), true));
            }
            return ex.controller.heading().map(|h| (h, false));
        }
        if let Some(c) = self.charger.as_ref().or(self.top_up.as_ref()) {
            return Some((Heading::To(c.goal()), false));
        }
        self.parker.as_ref().map(|p| (Heading::To(p.goal()), true))
    }

    /// The task in hand and the ballot it was committed under.
    pub fn current(&self) -> Option<(TaskId, &Ballot)> {
        self.exec.as_ref().map(|e| (e.task, &e.ballot))
    }

    /// The guidance the task in hand's controller gave on its last tick.
    pub fn guidance(&self) -> Option<flotilla_policy::contract::Guidance> {
        self.exec.as_ref().map(|ex| ex.controller.guidance())
    }

    /// What the step's expert would have commanded on the last tick, when
    /// the learned policy drove it instead ([`Controller::expert_label`]).
    pub fn expert_label(&self) -> Option<crate::controller::Label> {
        self.exec
            .as_ref()
            .and_then(|ex| ex.controller.expert_label())
    }

    /// Executing or on the way to the dock.
    pub fn busy(&self) -> bool {
        self.exec.is_some() || self.charger.is_some()
    }

    /// On the way to (or at) the dock.
    pub fn charging(&self) -> bool {
        self.charger.is_some()
    }

    /// Tasks this incarnation finished (either way).
    pub fn tasks_done(&self) -> u64 {
        self.tasks_done
    }

    /// Takes up the task committed to this agent, if it has none in hand
    /// and is not charging.
    pub fn pick_up(&mut self, table: &Table, scenario: Option<&Scenario>) {
        if self.exec.is_some() || self.charger.is_some() {
            return;
        }
        let mine = table.open_entries().find_map(|e| match &e.state {
            TaskState::Assigned { agent, ballot } if agent == &self.me => {
                Some((&e.spec, ballot.clone()))
            }
            _ => None,
        });
        if let Some((spec, ballot)) = mine {
            tracing::info!(agent = %self.me, task = %spec.id, action = ?spec.action, ballot = %ballot, "executing");
            self.aside = None;
            let expert = controller::scripted(spec);
            let controller: Box<dyn Controller> = match (&self.policy, scenario) {
                (Some(p), Some(sc)) if p.policy.covers(crate::vla::step_name(spec.action)) => {
                    let text = flotilla_policy::instruction::instruction(spec, sc);
                    Box::new(crate::vla::VlaController::new(
                        expert,
                        spec,
                        p.clone(),
                        &text,
                    ))
                }
                _ => match self.noise {
                    Some(n) => {
                        let mut h = std::collections::hash_map::DefaultHasher::new();
                        std::hash::Hash::hash(&(spec.id.to_string(), self.me.as_str()), &mut h);
                        let seed = std::hash::Hasher::finish(&h);
                        Box::new(crate::noise::Perturbed::new(expert, n, seed))
                    }
                    None => expert,
                },
            };
            self.exec = Some(Exec {
                task: spec.id,
                action: spec.action,
                target: spec.target.clone(),
                controller,
                ballot,
                progress: Progress::NEW,
            });
        }
    }

    /// Fencing: drops the task in hand when the table holds it under a
    /// newer ballot (or it was finished by someone else). Returns true
    /// when it dropped one (the caller stops the robot).
    pub fn fence(&mut self, table: &Table) -> bool {
        let Some(ex) = &self.exec else {
            return false;
        };
        let still_mine = matches!(
            table.assignment(&ex.task),
            Some((agent, ballot)) if agent == &self.me && ballot == &ex.ballot
        );
        if !still_mine {
            tracing::warn!(agent = %self.me, task = %ex.task, "task moved to a newer ballot: stopping");
            self.exec = None;
        }
        !still_mine
    }

    /// Gives the task in hand back undone (this robot cannot act: `why`):
    /// the completion to publish, which returns it to the fleet.
    pub fn hand_back(&mut self, why: &str) -> Option<TaskDone> {
        let ex = self.exec.take()?;
        tracing::warn!(agent = %self.me, task = %ex.task, why, "handing the task back");
        Some(TaskDone {
            v: PROTOCOL_VERSION,
            task: ex.task,
            agent: self.me.clone(),
            ballot: ex.ballot,
            success: false,
            detail: format!("cannot act: {why}"),
            handed_back: true,
        })
    }

    /// World seconds the task in hand has made no progress toward its goal
    /// (see [`PROGRESS_LEASE_S`]); 0 with no task.
    pub fn stalled_for(&self, at: f64) -> f64 {
        self.exec
            .as_ref()
            .map_or(0.0, |e| e.progress.stalled_for(at))
    }

    /// The robot is held still at world time `at` (guard, no quorum, a
    /// re-sync): that time does not count against the progress lease.
    pub fn held(&mut self, at: f64) {
        if let Some(ex) = self.exec.as_mut() {
            ex.progress.held(at);
        }
    }

    /// Drops the task in hand if it is among `tasks` (returns whether).
    pub fn cancel(&mut self, tasks: &[TaskId], reason: &str) -> bool {
        match &self.exec {
            Some(ex) if tasks.contains(&ex.task) => {
                tracing::warn!(agent = %self.me, task = %ex.task, reason, "task cancelled: stopping and releasing");
                self.exec = None;
                true
            }
            _ => false,
        }
    }

    /// One control tick on the view: the task in hand's controller, or the
    /// way to the dock when the battery is below `reserve`, or a stop.
    pub fn drive(
        &mut self,
        view: &WorldView,
        reserve: f32,
        traffic: Option<Option<MyAdvice>>,
        busy: &[RobotId],
    ) -> Drive {
        let (Some(world), Some(scenario)) = (view.world(), view.scenario()) else {
            return Drive::Stop;
        };
        let Some(me) = world.robot(&self.me) else {
            return Drive::Stop;
        };
        let (radius, reach) = view.radius_reach(&self.me);
        let input = ControlInput {
            world,
            me,
            scenario,
            radius,
            reach,
            traffic_on: traffic.is_some(),
            traffic: traffic.flatten(),
            busy,
        };
        if let Some(ex) = self.exec.as_mut() {
            ex.progress.tick(
                world.sim_time,
                [me.pose.x, me.pose.y],
                ex.controller.heading(),
                ex.controller.waiting(),
            );
            self.parker = None;
            self.top_up = None;
            self.idle_since = None;
            let action = ex.action;
            let (success, detail) = match ex.controller.tick(&input) {
                ControlOutput::Drive { .. }
                    if ex.controller.waiting() && self.park_at.is_some() =>
                {
                    // Waiting: stand aside at the parking spot meanwhile.
                    let home = self.park_at.unwrap_or([me.pose.x, me.pose.y]);
                    let nav = self.aside.get_or_insert_with(|| Navigator::new(home));
                    return drive_by(nav, &input, &self.me, "the parking spot (standing aside)");
                }
                ControlOutput::Drive {
                    twist,
                    gripper,
                    door,
                } => {
                    self.aside = None;
                    return Drive::Move {
                        twist,
                        gripper,
                        door,
                    };
                }
                ControlOutput::Done(d) => (true, d),
                // The world's record decides: a pick-up that gave up with
                // the object in the gripper did pick it up (handing it back
                // would leave nobody able to go on with it).
                ControlOutput::Failed(d)
                    if action == Action::PickUp
                        && ex.target.is_some()
                        && me.held.as_ref().map(|h| h.as_str()) == ex.target.as_deref() =>
                {
                    (
                        true,
                        format!("holding {} ({d})", ex.target.as_deref().unwrap_or("")),
                    )
                }
                ControlOutput::Failed(d) => (false, d),
            };
            // A failure another robot may not meet is handed back (the
            // fleet tries again elsewhere; the gateway counts the tries); a
            // place that fails leaves the object with this robot: final.
            let handed_back = !success && retryable(action);
            let done = TaskDone {
                v: PROTOCOL_VERSION,
                task: ex.task,
                agent: self.me.clone(),
                ballot: ex.ballot.clone(),
                success,
                detail,
                handed_back,
            };
            tracing::info!(agent = %self.me, task = %ex.task, success, detail = %done.detail, "task finished");
            self.exec = None;
            self.tasks_done += 1;
            return Drive::Finished(done);
        }
        if me.battery < reserve || self.charger.is_some() {
            self.idle_since = None;
            self.top_up = None;
            let dock = scenario
                .location(scenario.battery.dock.as_str())
                .map_or([me.pose.x, me.pose.y], |l| [l.pose[0], l.pose[1]]);
            let nav = self.charger.get_or_insert_with(|| Navigator::new(dock));
            let twist = match nav.step(&input) {
                Ok(Some(t)) => t,
                Ok(None) => Twist2::ZERO,
                Err(e) => {
                    tracing::warn!(agent = %self.me, error = %e, "cannot reach the dock");
                    Twist2::ZERO
                }
            };
            if me.battery >= controller::CHARGED {
                self.charger = None;
            }
            return Drive::Move {
                twist,
                gripper: None,
                door: None,
            };
        }
        let since = *self.idle_since.get_or_insert(world.sim_time);
        if let Some(twist) = self.top_up(world, scenario, me, since, &input) {
            return Drive::Move {
                twist,
                gripper: None,
                door: None,
            };
        }
        if let Some(home) = self.park_at {
            // Idle: wait at the parking spot, still on the traffic graph
            // (pushed aside, it comes back).
            if self.parker.is_none() && world.sim_time - since < PARK_AFTER_S {
                return Drive::Stop;
            }
            let nav = self.parker.get_or_insert_with(|| Navigator::new(home));
            return drive_by(nav, &input, &self.me, "the parking spot");
        }
        Drive::Stop
    }

    /// Opportunity charging of an idle robot (idle since `since`): to the
    /// dock when below [`TOP_UP_BELOW`] and nobody else is on it, until
    /// charged; given up when another robot takes the dock first. Returns
    /// the twist while topping up.
    fn top_up(
        &mut self,
        world: &flotilla_protocol::world::WorldState,
        scenario: &flotilla_protocol::scenario::Scenario,
        me: &flotilla_protocol::world::RobotState,
        since: f64,
        input: &ControlInput<'_>,
    ) -> Option<Twist2> {
        let dock = scenario.location(scenario.battery.dock.as_str())?;
        let dock = [dock.pose[0], dock.pose[1]];
        let radius = scenario.battery.dock_radius;
        let taken = world.robots.iter().any(|r| {
            r.id != self.me
                && (r.charging || (r.pose.x - dock[0]).hypot(r.pose.y - dock[1]) <= radius)
        });
        match &self.top_up {
            Some(_) if me.battery >= controller::CHARGED || (taken && !me.charging) => {
                self.top_up = None;
                self.idle_since = Some(world.sim_time);
                return None;
            }
            Some(_) => {}
            None if me.battery < TOP_UP_BELOW
                && !taken
                && world.sim_time - since >= PARK_AFTER_S =>
            {
                tracing::debug!(agent = %self.me, battery = me.battery, "topping up at the free dock");
                self.top_up = Some(Navigator::new(dock));
            }
            None => return None,
        }
        let nav = self.top_up.as_mut()?;
        Some(match nav.step(input) {
            Ok(Some(t)) => t,
            Ok(None) => Twist2::ZERO,
            Err(e) => {
                tracing::debug!(agent = %self.me, error = %e, "cannot reach the dock to top up");
                self.top_up = None;
                Twist2::ZERO
            }
        })
    }
}

/// One step of `nav`: its twist, or a stop when it is there or cannot get
/// there (said at debug level, naming `goal`).
fn drive_by(nav: &mut Navigator, input: &ControlInput<'_>, me: &RobotId, goal: &str) -> Drive {
    match nav.step(input) {
        Ok(Some(twist)) => Drive::Move {
            twist,
            gripper: None,
            door: None,
        },
        Ok(None) => Drive::Stop,
        Err(e) => {
            tracing::debug!(agent = %me, error = %e, goal, "cannot reach");
            Drive::Stop
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clock::Time;
    use crate::gate::testkit::{tiny, world};
    use std::sync::Arc;

    fn view_at(battery: f32, t: f64, other_on_dock: bool) -> WorldView {
        let sc = tiny();
        let mut w = world(&sc, [4.0, 2.0], &[]);
        w.sim_time = t;
        for r in w.robots.iter_mut() {
            if r.id.as_str() == "worker-1" {
                r.battery = battery;
            } else if other_on_dock && r.id.as_str() == "worker-2" {
                r.pose.x = 1.0;
                r.pose.y = 1.0;
                r.charging = true;
            }
        }
        let mut v = WorldView::new();
        v.set_scenario(sc);
        v.set_world(Arc::new(w), Time::from_millis((t * 1000.0) as u64));
        v
    }

    /// The progress lease: renewed by getting 0.5 m closer than ever, by a
    /// new goal, by working on the spot or waiting for the world; not by
    /// moving about at the same distance; held time does not count.
    #[test]
    fn progress_renews_the_lease_and_pacing_about_does_not() {
        let goal = Some(Heading::To([10.0, 0.0]));
        let mut p = Progress::NEW;
        p.tick(0.0, [0.0, 0.0], goal, false);
        p.tick(5.0, [0.6, 0.0], goal, false);
        assert_eq!(p.stalled_for(5.0), 0.0, "0.6 m closer renews");
        // Back and forth, never closer than 9.4 m: no progress.
        for k in 0..100 {
            let x = if k % 2 == 0 { 0.0 } else { 0.5 };
            p.tick(5.0 + f64::from(k), [x, 3.0], goal, false);
        }
        assert!((p.stalled_for(104.0) - 99.0).abs() < 1e-9);
        // Held still for 30 s: that time does not count.
        p.held(134.0);
        assert_eq!(p.stalled_for(134.0), 0.0);
        // A new goal (the next phase) renews, working on the spot renews,
        // waiting for the world renews.
        p.tick(200.0, [0.0, 0.0], Some(Heading::To([0.0, 10.0])), false);
        assert_eq!(p.stalled_for(200.0), 0.0);
        p.tick(300.0, [0.0, 0.0], Some(Heading::Working), false);
        assert_eq!(p.stalled_for(300.0), 0.0);
        p.tick(400.0, [0.0, 0.0], None, true);
        assert_eq!(p.stalled_for(400.0), 0.0);
        p.tick(500.0, [0.0, 0.0], None, false);
        assert_eq!(p.stalled_for(500.0), 100.0, "no heading is no progress");
    }

    /// A pick-up whose object another robot carries stands aside at its
    /// parking spot while it waits — movable, so the traffic step can
    /// move it on — instead of staying pinned where the wait began (the
    /// 64-robot soak: such robots held the kitchen doorway for minutes);
    /// it keeps its task, and goes for the object once it is put down.
    #[test]
    fn a_pick_up_waiting_for_a_carried_object_stands_aside_at_its_parking_spot() {
        use flotilla_protocol::alloc::{Assignment, Capability, Commit, TaskSpec};
        use flotilla_protocol::geometry::{Point3, Quat};
        use flotilla_protocol::world::ObjectState;
        let sc = tiny();
        let me = RobotId::new("worker-1").unwrap();
        let park = [2.25, 6.75];
        let spec = TaskSpec {
            id: TaskId::new_random(),
            mission: None,
            action: Action::PickUp,
            target: Some("cup-1".into()),
            destination: None,
            capability: Capability::ObjectManipulation,
            priority: 5,
            deps: vec![],
            same_robot_as_dep: false,
            limits: Default::default(),
        };
        let mut table = Table::new();
        table.announce(std::slice::from_ref(&spec));
        table.apply_commit(&Commit {
            v: PROTOCOL_VERSION,
            ballot: Ballot {
                round: 1,
                proposer: RobotId::new("leader-1").unwrap(),
            },
            tasks: vec![],
            assignments: vec![Assignment {
                task: spec.id,
                agent: me.clone(),
                cost: 1.0,
            }],
            unassignable: vec![],
            accepted_weight: 9.5,
            live_weight: 9.5,
            fleet_weight: 9.5,
        });
        let view = |carried: bool, t: f64| {
            let mut w = world(&sc, [4.0, 2.0], &[]);
            w.sim_time = t;
            w.objects.push(ObjectState {
                id: flotilla_protocol::ids::ObjectId::new("cup-1").unwrap(),
                position: Point3 {
                    x: 4.7,
                    y: 3.0,
                    z: 0.8,
                },
                rotation: Quat {
                    w: 1.0,
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                },
                linvel: Point3 {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                },
                angvel: Point3 {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                },
                held_by: carried.then(|| RobotId::new("worker-2").unwrap()),
            });
            let mut v = WorldView::new();
            v.set_scenario(sc.clone());
            v.set_world(Arc::new(w), Time::from_millis((t * 1000.0) as u64));
            v
        };
        let mut ex = Execution::new(me);
        ex.set_parking(Some(park));
        ex.pick_up(&table, None);
        let mut t = 1.0;
        for _ in 0..5 {
            let _ = ex.drive(&view(true, t), 0.2, None, &[]);
            t += 0.1;
        }
        assert!(ex.busy(), "keeps its task while it waits");
        assert_eq!(
            ex.heading(),
            Some((Heading::To(park), true)),
            "waits at its parking spot, movable"
        );
        // Put down: it goes for the object again.
        let _ = ex.drive(&view(false, t), 0.2, None, &[]);
        assert!(
            matches!(ex.heading(), Some((Heading::To(g), false)) if g != park),
            "{:?}",
            ex.heading()
        );
    }

    /// Where an idle robot is heading after `secs` of idling.
    fn heading_after(battery: f32, other_on_dock: bool, secs: f64) -> Option<Heading> {
        let mut ex = Execution::new(RobotId::new("worker-1").unwrap());
        let mut t = 1.0;
        while t < 1.0 + secs {
            let v = view_at(battery, t, other_on_dock);
            let _ = ex.drive(&v, 0.2, None, &[]);
            t += 0.1;
        }
        ex.heading().map(|(h, _)| h)
    }

    /// An idle robot under [`TOP_UP_BELOW`] tops up at a free dock after
    /// waiting [`PARK_AFTER_S`], and stays available for tasks (not busy);
    /// with another robot on the dock, or charged enough, it does not go.
    #[test]
    fn an_idle_robot_low_on_battery_tops_up_at_a_free_dock() {
        let dock = Heading::To([1.0, 1.0]);
        assert_eq!(heading_after(0.4, false, 2.0), None, "waits first");
        assert_eq!(heading_after(0.4, false, PARK_AFTER_S + 1.0), Some(dock));
        assert_eq!(
            heading_after(0.4, true, PARK_AFTER_S + 1.0),
            None,
            "dock taken"
        );
        assert_eq!(
            heading_after(0.8, false, PARK_AFTER_S + 1.0),
            None,
            "charged enough"
        );
        let mut ex = Execution::new(RobotId::new("worker-1").unwrap());
        let mut t = 1.0;
        while t < 2.0 + PARK_AFTER_S {
            let _ = ex.drive(&view_at(0.4, t, false), 0.2, None, &[]);
            t += 0.1;
        }
        assert!(
            ex.heading().is_some() && !ex.busy(),
            "topping up, yet free for tasks"
        );
    }
}
