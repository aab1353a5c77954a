//! The mission lifecycle, as plain logic: a [`MissionRecord`] (what the
//! gateway stores) moves pending → allocating → executing → completed |
//! failed | cancelled as the fleet's commits, completions and task tables
//! arrive. Every call returns the [`Change`]s it made, which the gateway
//! publishes as events; nothing here does I/O. The gateway owns it: the
//! mission crate reads text into a plan and a verdict, and this module
//! follows what the fleet does with the plan.

use flotilla_protocol::alloc::{
    Action, AgentBlocked, Ballot, Commit, TaskDone, TaskEntry, TaskSpec, TaskState,
};
use flotilla_protocol::ids::{MissionId, RobotId, TaskId};
use flotilla_protocol::mission::{
    MissionBlock, MissionEventKind, MissionPriority, MissionState, MissionTask, MissionView,
    TaskProgress,
};
use flotilla_protocol::PROTOCOL_VERSION;
use serde::{Deserialize, Serialize};

mod estimate;
pub use estimate::{estimates, handling_s, site_of, task_site, ESTIMATE_SPEED, PATH_FACTOR};

/// A task given back undone this many times fails its mission, with
/// what was tried.
pub const MAX_ATTEMPTS: usize = 3;
/// How long a task may stay unassignable (nobody live can do it or reach
/// it: a door closed for a moment, the only capable agent restarting)
/// before its mission fails (ms). The fleet re-proposes it meanwhile.
pub const UNASSIGNABLE_GRACE_MS: u64 = 60_000;

/// A mission as stored: the view users see plus the event counter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionRecord {
    pub view: MissionView,
    /// Events published so far (the next one is `seq + 1`).
    pub seq: u64,
    /// Tasks the fleet found nobody for, and since when (ms): the mission
    /// fails only if one stays so for [`UNASSIGNABLE_GRACE_MS`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unassignable_since: Vec<(TaskId, u64)>,
}

/// One thing that happened to a mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    pub kind: MissionEventKind,
    pub task: Option<TaskId>,
    pub action: Option<Action>,
    pub agent: Option<RobotId>,
    pub message: String,
}

impl Change {
    fn mission(kind: MissionEventKind, message: String) -> Change {
        Change {
            kind,
            task: None,
            action: None,
            agent: None,
            message,
        }
    }
}

impl MissionRecord {
    /// A new, pending mission with `tasks` (already carrying the mission id
    /// and priorities) and the clause each came from.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        id: MissionId,
        text: &str,
        priority: MissionPriority,
        request_id: Option<String>,
        template: Option<String>,
        tasks: Vec<(TaskSpec, String, f64)>,
        now_ms: u64,
    ) -> (MissionRecord, Change) {
        let n = tasks.len();
        let view = MissionView {
            v: PROTOCOL_VERSION,
            id,
            text: text.to_string(),
            priority,
            request_id,
            template,
            state: MissionState::Pending,
            reason: None,
            verdict: None,
            created_ms: now_ms,
            updated_ms: now_ms,
            tasks: tasks
                .into_iter()
                .map(|(spec, clause, estimate_s)| MissionTask {
                    spec,
                    clause,
                    estimate_s,
                    progress: TaskProgress::Pending,
                    agent: None,
                    commits: 0,
                    ballot: None,
                    detail: None,
                    attempts: Vec::new(),
                })
                .collect(),
            blocked: None,
        };
        (
            MissionRecord {
                view,
                seq: 0,
                unassignable_since: Vec::new(),
            },
            Change::mission(
                MissionEventKind::Accepted,
                format!("mission accepted: {n} tasks"),
            ),
        )
    }

    /// The ids of the mission's tasks.
    pub fn task_ids(&self) -> Vec<TaskId> {
        self.view.tasks.iter().map(|t| t.spec.id).collect()
    }

    /// True when `task` belongs to this mission.
    pub fn has(&self, task: TaskId) -> bool {
        self.view.tasks.iter().any(|t| t.spec.id == task)
    }

    /// The tasks not yet finished (what a cancel must reach).
    pub fn open_tasks(&self) -> Vec<TaskId> {
        self.view
            .tasks
            .iter()
            .filter(|t| matches!(t.progress, TaskProgress::Pending | TaskProgress::Assigned))
            .map(|t| t.spec.id)
            .collect()
    }

    /// The tasks were announced to the fleet.
    pub fn announced(&mut self, now_ms: u64) -> Vec<Change> {
        if self.view.state != MissionState::Pending {
            return Vec::new();
        }
        let mut out = vec![Change::mission(
            MissionEventKind::Announced,
            format!("{} tasks announced to the fleet", self.view.tasks.len()),
        )];
        out.extend(self.set_state(MissionState::Allocating, None, now_ms));
        out
    }

    /// A commit from the fleet: the mission's assignments and unassignable
    /// tasks.
    pub fn on_commit(&mut self, c: &Commit, now_ms: u64) -> Vec<Change> {
        let assigned: Vec<(TaskId, RobotId, &Ballot, String)> = c
            .assignments
            .iter()
            .map(|a| {
                (
                    a.task,
                    a.agent.clone(),
                    &c.ballot,
                    format!("ballot {}, cost {:.1} s", c.ballot, a.cost),
                )
            })
            .collect();
        let unassignable: Vec<(TaskId, String)> = c
            .unassignable
            .iter()
            .map(|u| (u.task, u.reason.clone()))
            .collect();
        self.apply(&assigned, &unassignable, now_ms)
    }

    /// Assignments under their ballots (each taken only if newer than the
    /// one the task follows) and verdicts of nobody.
    fn apply(
        &mut self,
        assigned: &[(TaskId, RobotId, &Ballot, String)],
        unassignable: &[(TaskId, String)],
        now_ms: u64,
    ) -> Vec<Change> {
        if self.view.state.is_terminal() {
            return Vec::new();
        }
        let mut out = Vec::new();
        for (task, agent, ballot, how) in assigned {
            let Some(t) = self.task_mut(*task) else {
                continue;
            };
            if t.ballot.as_ref().is_some_and(|b| b >= *ballot) {
                continue;
            }
            let open = matches!(t.progress, TaskProgress::Pending | TaskProgress::Assigned);
            if open {
                t.ballot = Some((*ballot).clone());
            }
            self.unassignable_since.retain(|(x, _)| x != task);
            if let Some(t) = self.task_mut(*task) {
                if open && t.agent.as_ref() != Some(agent) {
                    t.progress = TaskProgress::Assigned;
                    t.agent = Some(agent.clone());
                    t.commits += 1;
                    let again = if t.commits > 1 { "re-" } else { "" };
                    out.push(Change {
                        kind: MissionEventKind::TaskAssigned,
                        task: Some(*task),
                        action: Some(t.spec.action),
                        agent: Some(agent.clone()),
                        message: format!(
                            "{} {again}committed to {agent} ({how})",
                            describe(&t.spec)
                        ),
                    });
                }
            }
        }
        for (task, reason) in unassignable {
            let known = self.unassignable_since.iter().any(|(t, _)| t == task);
            let mut waits = false;
            if let Some(t) = self.task_mut(*task) {
                if t.progress == TaskProgress::Pending && !known {
                    waits = true;
                    t.detail = Some(reason.clone());
                    let what = describe(&t.spec);
                    out.push(Change {
                        kind: MissionEventKind::TaskUnassignable,
                        task: Some(*task),
                        action: Some(t.spec.action),
                        agent: None,
                        message: format!(
                            "{what}: {reason} (waiting up to {} s for the fleet or the doors to change)",
                            UNASSIGNABLE_GRACE_MS / 1000
                        ),
                    });
                }
            }
            if waits {
                self.unassignable_since.push((*task, now_ms));
            }
        }
        if !out.is_empty() {
            self.view.updated_ms = now_ms;
            out.extend(self.settle(now_ms));
        }
        out
    }

    /// A completion from the fleet. A success counts from whoever did it
    /// under whatever ballot (the world has it done: a Done lost in a cut
    /// and learnt late, as the agents' tables take it); a failure or a
    /// hand-back only from the executor of the commit the task follows,
    /// under that commit's ballot.
    pub fn on_done(&mut self, d: &TaskDone, now_ms: u64) -> Vec<Change> {
        self.on_done_under(d, Some(&d.ballot), now_ms)
    }

    /// [`Self::on_done`], with the ballot unknown (`None`: a failure read
    /// from a task table, which keeps no ballot for it).
    fn on_done_under(&mut self, d: &TaskDone, ballot: Option<&Ballot>, now_ms: u64) -> Vec<Change> {
        if self.view.state.is_terminal() {
            return Vec::new();
        }
        let Some(t) = self.task_mut(d.task) else {
            return Vec::new();
        };
        if !matches!(t.progress, TaskProgress::Pending | TaskProgress::Assigned) {
            return Vec::new();
        }
        let success = d.success && !d.handed_back;
        let current = t.agent.as_ref().is_none_or(|a| a == &d.agent)
            && match (ballot, &t.ballot) {
                (Some(b), Some(mine)) => b == mine,
                _ => true,
            };
        if !success && !current {
            return Vec::new();
        }
        if d.handed_back {
            // Given back undone: the fleet proposes it again, to another
            // robot; after MAX_ATTEMPTS the mission fails with the tries.
            if t.progress != TaskProgress::Assigned {
                return Vec::new();
            }
            t.progress = TaskProgress::Pending;
            t.agent = None;
            t.attempts.push(format!("{}: {}", d.agent, d.detail));
            t.detail = Some(d.detail.clone());
            let what = describe(&t.spec);
            let action = t.spec.action;
            let tried = t.attempts.join("; ");
            let n = t.attempts.len();
            let mut out = vec![Change {
                kind: MissionEventKind::TaskHandedBack,
                task: Some(d.task),
                action: Some(action),
                agent: Some(d.agent.clone()),
                message: format!(
                    "{what} handed back ({n} of {MAX_ATTEMPTS} tries): {}",
                    d.detail
                ),
            }];
            self.view.updated_ms = now_ms;
            if n >= MAX_ATTEMPTS {
                out.extend(self.fail(format!("{what} failed after {n} tries: {tried}"), now_ms));
            }
            return out;
        }
        t.agent = Some(d.agent.clone());
        t.detail = (!d.detail.is_empty()).then(|| d.detail.clone());
        let what = describe(&t.spec);
        let action = t.spec.action;
        let mut out = Vec::new();
        if d.success {
            t.progress = TaskProgress::Done;
            out.push(Change {
                kind: MissionEventKind::TaskDone,
                task: Some(d.task),
                action: Some(action),
                agent: Some(d.agent.clone()),
                message: format!("{what} done by {}", d.agent),
            });
            self.view.updated_ms = now_ms;
            out.extend(self.settle(now_ms));
        } else {
            t.progress = TaskProgress::Failed;
            out.push(Change {
                kind: MissionEventKind::TaskFailed,
                task: Some(d.task),
                action: Some(action),
                agent: Some(d.agent.clone()),
                message: format!("{what} failed on {}: {}", d.agent, d.detail),
            });
            out.extend(self.fail(
                format!("{what} failed on {}: {}", d.agent, d.detail),
                now_ms,
            ));
        }
        out
    }

    /// Catches up from an agent's task-table entry (after a gateway
    /// restart: the agents kept working while it was down).
    pub fn on_table_entry(&mut self, e: &TaskEntry, now_ms: u64) -> Vec<Change> {
        match &e.state {
            TaskState::Pending | TaskState::Cancelled { .. } => Vec::new(),
            TaskState::Returned {
                agent,
                ballot,
                reason,
            } => {
                let d = TaskDone {
                    v: PROTOCOL_VERSION,
                    task: e.spec.id,
                    agent: agent.clone(),
                    ballot: ballot.clone(),
                    success: false,
                    detail: reason.clone(),
                    handed_back: true,
                };
                self.on_done(&d, now_ms)
            }
            TaskState::Assigned { agent, ballot } => self.apply(
                &[(
                    e.spec.id,
                    agent.clone(),
                    ballot,
                    format!("ballot {ballot}, from a task table"),
                )],
                &[],
                now_ms,
            ),
            TaskState::Unassignable { reason, .. } => {
                self.apply(&[], &[(e.spec.id, reason.clone())], now_ms)
            }
            TaskState::Done { agent } | TaskState::Failed { agent, .. } => {
                let (success, detail) = match &e.state {
                    TaskState::Failed { reason, .. } => (false, reason.clone()),
                    _ => (true, String::new()),
                };
                let d = TaskDone {
                    v: PROTOCOL_VERSION,
                    task: e.spec.id,
                    agent: agent.clone(),
                    ballot: flotilla_protocol::alloc::Ballot {
                        round: 0,
                        proposer: agent.clone(),
                    },
                    success,
                    detail,
                    handed_back: false,
                };
                // A success counts whoever did it; a failure only from
                // the executor the gateway follows (no ballot to compare).
                self.on_done_under(&d, None, now_ms)
            }
        }
    }

    /// Cancels the mission (a user asked). Returns the changes and the
    /// tasks the agents must drop.
    pub fn cancel(&mut self, reason: &str, now_ms: u64) -> (Vec<Change>, Vec<TaskId>) {
        if self.view.state.is_terminal() {
            return (Vec::new(), Vec::new());
        }
        let open = self.open_tasks();
        for t in self.view.tasks.iter_mut() {
            if open.contains(&t.spec.id) {
                t.progress = TaskProgress::Cancelled;
            }
        }
        let out = self.set_state(MissionState::Cancelled, Some(reason.to_string()), now_ms);
        (out, open)
    }

    /// Time passing at `now_ms`: a task unassignable for
    /// [`UNASSIGNABLE_GRACE_MS`] and still waiting fails the mission, with
    /// the reason the fleet gave.
    pub fn tick(&mut self, now_ms: u64) -> Vec<Change> {
        if self.unassignable_since.is_empty() {
            return Vec::new();
        }
        if self.view.state.is_terminal() {
            self.unassignable_since.clear();
            return Vec::new();
        }
        let tasks = &self.view.tasks;
        self.unassignable_since.retain(|(id, _)| {
            tasks
                .iter()
                .any(|t| t.spec.id == *id && t.progress == TaskProgress::Pending)
        });
        let expired = self
            .unassignable_since
            .iter()
            .find(|(_, since)| now_ms.saturating_sub(*since) >= UNASSIGNABLE_GRACE_MS)
            .and_then(|(id, _)| self.view.tasks.iter().find(|t| t.spec.id == *id))
            .map(|t| {
                format!(
                    "{}: {} (for {} s)",
                    describe(&t.spec),
                    t.detail.as_deref().unwrap_or("nobody can do it"),
                    UNASSIGNABLE_GRACE_MS / 1000
                )
            });
        match expired {
            Some(reason) => {
                self.unassignable_since.clear();
                self.fail(reason, now_ms)
            }
            None => Vec::new(),
        }
    }

    fn fail(&mut self, reason: String, now_ms: u64) -> Vec<Change> {
        for t in self.view.tasks.iter_mut() {
            if matches!(t.progress, TaskProgress::Pending | TaskProgress::Assigned) {
                t.progress = TaskProgress::Cancelled;
            }
        }
        self.set_state(MissionState::Failed, Some(reason), now_ms)
    }

    /// `robot` reported it cannot act while holding one of this mission's
    /// objects (`block`), or no longer (`None`): the mission is blocked,
    /// naming the robot and what unblocks it, or goes on executing.
    pub fn on_blocked(
        &mut self,
        robot: &RobotId,
        block: Option<&AgentBlocked>,
        now_ms: u64,
    ) -> Vec<Change> {
        if self.view.state.is_terminal() {
            return Vec::new();
        }
        match block {
            Some(b) if self.has(b.task) => {
                let same = self
                    .view
                    .blocked
                    .as_ref()
                    .is_some_and(|m| m.robot == *robot && m.task == b.task && m.why == b.why);
                if same {
                    return Vec::new();
                }
                self.view.blocked = Some(MissionBlock {
                    robot: robot.clone(),
                    task: b.task,
                    why: b.why.clone(),
                    unblock: b.unblock.clone(),
                });
                let mut out = vec![Change::mission(
                    MissionEventKind::Blocked,
                    format!("blocked: {robot} {} — to unblock: {}", b.why, b.unblock),
                )];
                out.extend(self.set_state(
                    MissionState::Blocked,
                    Some(format!("{robot} {}", b.why)),
                    now_ms,
                ));
                out
            }
            _ => {
                if self.view.blocked.as_ref().is_none_or(|m| m.robot != *robot) {
                    return Vec::new();
                }
                self.view.blocked = None;
                let mut out = vec![Change::mission(
                    MissionEventKind::Unblocked,
                    format!("unblocked: {robot} can act again"),
                )];
                self.view.reason = None;
                out.extend(self.set_state(MissionState::Executing, None, now_ms));
                out.extend(self.settle(now_ms));
                out
            }
        }
    }

    /// The state the tasks imply (not failure: that is set explicitly).
    fn settle(&mut self, now_ms: u64) -> Vec<Change> {
        let all_done = self
            .view
            .tasks
            .iter()
            .all(|t| t.progress == TaskProgress::Done);
        let any_started = self
            .view
            .tasks
            .iter()
            .any(|t| matches!(t.progress, TaskProgress::Assigned | TaskProgress::Done));
        let next = if all_done {
            self.view.blocked = None;
            MissionState::Completed
        } else if self.view.blocked.is_some() {
            return Vec::new();
        } else if any_started {
            MissionState::Executing
        } else {
            return Vec::new();
        };
        self.set_state(next, None, now_ms)
    }

    fn set_state(
        &mut self,
        next: MissionState,
        reason: Option<String>,
        now_ms: u64,
    ) -> Vec<Change> {
        if self.view.state == next || self.view.state.is_terminal() {
            return Vec::new();
        }
        let from = self.view.state;
        self.view.state = next;
        self.view.reason = reason.clone();
        self.view.updated_ms = now_ms;
        let why = reason.map(|r| format!(": {r}")).unwrap_or_default();
        vec![Change::mission(
            MissionEventKind::State,
            format!("mission {from} → {next}{why}"),
        )]
    }

    fn task_mut(&mut self, id: TaskId) -> Option<&mut MissionTask> {
        self.view.tasks.iter_mut().find(|t| t.spec.id == id)
    }
}

/// "pick_up cup-1", "navigate kitchen", "place cup-1 on table".
pub fn describe(spec: &TaskSpec) -> String {
    let action = serde_json::to_value(spec.action)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{:?}", spec.action));
    match (&spec.target, &spec.destination) {
        (Some(t), Some(d)) => format!("{action} {t} → {d}"),
        (Some(t), None) => format!("{action} {t}"),
        (None, Some(d)) => format!("{action} → {d}"),
        (None, None) => action,
    }
}

#[cfg(test)]
mod tests;
