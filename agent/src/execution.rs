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
use flotilla_protocol::PROTOCOL_VERSION;

struct Exec {
    task: TaskId,
    action: Action,
    /// The object or place the task names.
    target: Option<String>,
    ballot: Ballot,
    controller: Box<dyn Controller>,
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
    /// Where the robot waits when idle (with the traffic layer on), and the
    /// navigator taking it there.
    park_at: Option<[f32; 2]>,
    parker: Option<Navigator>,
    /// World time the robot became idle.
    idle_since: Option<f64>,
    tasks_done: u64,
}

/// An idle robot waits this long where it stopped (world s) before it
/// drives to its parking spot: a cancelled robot stands still, and one that
/// gets its next task at once does not set off home first.
pub const PARK_AFTER_S: f64 = 5.0;

impl Execution {
    pub fn new(me: RobotId) -> Execution {
        Execution {
            me,
            exec: None,
            charger: None,
            park_at: None,
            parker: None,
            idle_since: None,
            tasks_done: 0,
        }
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
            return ex.controller.heading().map(|h| (h, false));
        }
        if let Some(c) = &self.charger {
            return Some((Heading::To(c.goal()), false));
        }
        self.parker.as_ref().map(|p| (Heading::To(p.goal()), true))
    }

    /// The task in hand and the ballot it was committed under.
    pub fn current(&self) -> Option<(TaskId, &Ballot)> {
        self.exec.as_ref().map(|e| (e.task, &e.ballot))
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
    pub fn pick_up(&mut self, table: &Table) {
        if self.exec.is_some() || self.charger.is_some() {
            return;
        }
        let mine = table.entries().find_map(|e| match &e.state {
            TaskState::Assigned { agent, ballot } if agent == &self.me => {
                Some((&e.spec, ballot.clone()))
            }
            _ => None,
        });
        if let Some((spec, ballot)) = mine {
            tracing::info!(agent = %self.me, task = %spec.id, action = ?spec.action, ballot = %ballot, "executing");
            self.exec = Some(Exec {
                task: spec.id,
                action: spec.action,
                target: spec.target.clone(),
                controller: controller::scripted(spec),
                ballot,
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
        };
        if let Some(ex) = self.exec.as_mut() {
            self.parker = None;
            self.idle_since = None;
            let action = ex.action;
            let (success, detail) = match ex.controller.tick(&input) {
                ControlOutput::Drive {
                    twist,
                    gripper,
                    door,
                } => {
                    return Drive::Move {
                        twist,
                        gripper,
                        door,
                    }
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
        if let Some(home) = self.park_at {
            // Idle: wait at the parking spot, still on the traffic graph
            // (pushed aside, it comes back).
            let since = *self.idle_since.get_or_insert(world.sim_time);
            if self.parker.is_none() && world.sim_time - since < PARK_AFTER_S {
                return Drive::Stop;
            }
            let nav = self.parker.get_or_insert_with(|| Navigator::new(home));
            return match nav.step(&input) {
                Ok(Some(twist)) => Drive::Move {
                    twist,
                    gripper: None,
                    door: None,
                },
                Ok(None) => Drive::Stop,
                Err(e) => {
                    tracing::debug!(agent = %self.me, error = %e, "cannot reach the parking spot");
                    Drive::Stop
                }
            };
        }
        Drive::Stop
    }
}
