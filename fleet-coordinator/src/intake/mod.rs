//! The gateway's logic, free of I/O: mission intake (request → parse →
//! stored record), idempotent request ids, the fleet's commits,
//! completions and task tables applied to the missions they belong to,
//! cancels, and the [`Effect`]s the Zenoh adapter must carry out (store,
//! announce, cancel, publish) in that order.

use crate::lifecycle::{estimates, Change, MissionRecord};
use crate::reach::Reachability;
use flotilla_mission::constitution::Context;
use flotilla_mission::pipeline::{understand, Understood};
use flotilla_mission::vocab::Vocabulary;
use flotilla_protocol::alloc::{
    Action, AgentState, Commit, TaskAnnounce, TaskDone, TaskEntry, TaskLimits, TaskSpec, TaskState,
    TaskTable,
};
use flotilla_protocol::ids::{MissionId, TaskId};
use flotilla_protocol::mission::{
    ErrorKind, MissionError, MissionEvent, MissionList, MissionRequest, MissionState,
    MissionSummary, MissionView, TaskProgress, MAX_MISSION_TASKS,
};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::{DoorState, ObjectInfo};
use flotilla_protocol::PROTOCOL_VERSION;
use std::collections::{BTreeMap, HashMap};

mod replies;
pub use replies::{error_reply, rejection_reply, unreachable_error, verdict_error, verdict_view};

/// What the adapter must do, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// Write these missions to the store (before anything below goes out).
    Persist(Vec<MissionId>),
    /// Announce tasks to the fleet on `alloc/tasks`, with those of their
    /// missions already done (the catch-up's; none on a first announce).
    Announce {
        tasks: Vec<TaskSpec>,
        done: Vec<TaskEntry>,
    },
    /// Cancel tasks in the fleet on `alloc/cancel`.
    Cancel { tasks: Vec<TaskId>, reason: String },
    /// Publish on `missions/<id>/events`.
    Event(MissionEvent),
}

/// The `alloc/tasks` messages of an announce: the tasks, then the done
/// entries, each within the message's limit.
pub fn announcements(tasks: &[TaskSpec], done: &[TaskEntry]) -> Vec<TaskAnnounce> {
    let max = flotilla_protocol::alloc::MAX_TASKS;
    let mut out: Vec<TaskAnnounce> = tasks
        .chunks(max)
        .map(|c| TaskAnnounce {
            v: PROTOCOL_VERSION,
            tasks: c.to_vec(),
            done: Vec::new(),
        })
        .collect();
    for c in done.chunks(max) {
        out.push(TaskAnnounce {
            v: PROTOCOL_VERSION,
            tasks: Vec::new(),
            done: c.to_vec(),
        });
    }
    out
}

/// Where the gateway's mission and task ids come from: 128 bits a call.
pub type IdSource = Box<dyn FnMut() -> u128 + Send>;

/// The gateway's state: every mission, indexed by task and request id.
pub struct Gateway {
    /// None: the OS's random source (`new_random`).
    ids: Option<IdSource>,
    /// The scenario with its objects where they are now and its doors as
    /// they are now (`update_objects`, `update_doors`).
    scenario: Scenario,
    vocab: Vocabulary,
    reach: Reachability,
    missions: BTreeMap<MissionId, MissionRecord>,
    by_task: HashMap<TaskId, MissionId>,
    by_request: HashMap<String, MissionId>,
}

impl Gateway {
    /// A gateway over `scenario` with the stored `records`.
    pub fn new(scenario: Scenario, records: Vec<MissionRecord>) -> Gateway {
        let vocab = Vocabulary::from_scenario(&scenario);
        let reach = Reachability::new(&scenario);
        let mut g = Gateway {
            ids: None,
            scenario,
            vocab,
            reach,
            missions: BTreeMap::new(),
            by_task: HashMap::new(),
            by_request: HashMap::new(),
        };
        for r in records {
            g.index(r);
        }
        g
    }

    /// Draws mission and task ids from `ids` instead of the OS's random
    /// source (a seeded simulation).
    pub fn with_ids(mut self, ids: IdSource) -> Gateway {
        self.ids = Some(ids);
        self
    }

    fn next_mission_id(&mut self) -> MissionId {
        match self.ids.as_mut() {
            Some(f) => MissionId::from_bits(f()),
            None => MissionId::new_random(),
        }
    }

    fn index(&mut self, r: MissionRecord) {
        let id = r.view.id;
        for t in r.task_ids() {
            self.by_task.insert(t, id);
        }
        if let Some(req) = &r.view.request_id {
            self.by_request.insert(req.clone(), id);
        }
        self.missions.insert(id, r);
    }

    /// Objects move: refresh where they are (from `world/objects`), so
    /// "the cup in the kitchen" means where it is now.
    pub fn update_objects(&mut self, objects: &[ObjectInfo]) {
        let mut changed = false;
        for o in objects {
            if let Some(s) = self.scenario.objects.iter_mut().find(|s| s.id == o.id) {
                let p = [o.position.x, o.position.y];
                if s.position != p {
                    s.position = p;
                    changed = true;
                }
            }
        }
        if changed {
            self.vocab = Vocabulary::from_scenario(&self.scenario);
        }
    }

    /// Doors open and close: refresh which are open (from `world/objects`),
    /// so that a place behind a door opened since counts as reachable.
    pub fn update_doors(&mut self, doors: &[DoorState]) {
        let mut changed = false;
        for d in doors {
            changed |= self.set_door(d.id.as_str(), d.open);
        }
        if changed {
            // The vocabulary describes doors as open or closed.
            self.vocab = Vocabulary::from_scenario(&self.scenario);
        }
    }

    /// Door `id` is `open` (or closed) now: true when that is news.
    fn set_door(&mut self, id: &str, open: bool) -> bool {
        match self.scenario.doors.iter_mut().find(|s| s.id.as_str() == id) {
            Some(s) if s.open != open => {
                s.open = open;
                true
            }
            _ => false,
        }
    }

    /// A mission request: the stored mission for a known `request_id`,
    /// else a new one (parsed, stored, announced), or the error reply.
    pub fn submit(
        &mut self,
        req: &MissionRequest,
        now_ms: u64,
    ) -> Result<(MissionView, Vec<Effect>), Box<MissionError>> {
        if let Some(id) = req.request_id.as_ref().and_then(|r| self.by_request.get(r)) {
            if let Some(r) = self.missions.get(id) {
                return Ok((r.view.clone(), Vec::new()));
            }
        }
        // One way through: text → plan → verdict → the plan as modified
        // (flotilla_mission::pipeline), then the world's checks below.
        let ctx = Context::new(&self.vocab).with_scenario(&self.scenario);
        let Understood {
            plan,
            assessment: judged,
        } = understand(&req.text, &ctx).map_err(|r| Box::new(rejection_reply(&r)))?;
        if plan.steps.is_empty() {
            return Err(Box::new(MissionError::new(
                ErrorKind::NothingToDo,
                "the mission has no steps",
                "say what the fleet should do, e.g. \"Go to the kitchen\"",
            )));
        }
        if plan.steps.len() > MAX_MISSION_TASKS {
            return Err(Box::new(MissionError::new(
                ErrorKind::TooManyTasks,
                format!(
                    "the mission expands into {} tasks, over {MAX_MISSION_TASKS}",
                    plan.steps.len()
                ),
                "split it into several missions",
            )));
        }
        // Every place the plan goes to must be within reach with the doors
        // as they are (or as the plan itself leaves them), else the fleet
        // would only fail it later, half done.
        if let Err(u) = self.reach.check(&self.scenario, &plan.steps) {
            let step = plan.steps.get(u.step);
            let site = step.and_then(|s| {
                crate::lifecycle::site_of(
                    s.action,
                    s.target.as_deref(),
                    s.destination.as_deref(),
                    &self.scenario,
                )
            });
            tracing::info!(text = %req.text, place = %u.place, ?site, doors = ?u.doors, "mission refused: out of reach");
            return Err(Box::new(unreachable_error(&u, &req.text)));
        }
        let id = self.next_mission_id();
        let mut tasks = match self.ids.as_mut() {
            Some(f) => plan.to_tasks_with(id, req.priority.boost(), &mut || TaskId::from_bits(f())),
            None => plan.to_tasks(id, req.priority.boost()),
        };
        // The verdict's caps travel in every task; the executors hold them.
        let limits = TaskLimits::of(&judged.modifications);
        for t in &mut tasks {
            t.limits = limits;
        }
        let est = estimates(&tasks, &self.scenario);
        let rows = tasks
            .into_iter()
            .zip(plan.steps.iter())
            .zip(est)
            .map(|((t, s), e)| (t, s.clause.clone(), e))
            .collect();
        let (mut rec, accepted) = MissionRecord::new(
            id,
            &req.text,
            req.priority,
            req.request_id.clone(),
            plan.template.clone(),
            rows,
            now_ms,
        );
        rec.view.verdict = Some(verdict_view(&judged));
        let mut changes = vec![accepted];
        changes.extend(rec.announced(now_ms));
        let announce: Vec<TaskSpec> = rec.view.tasks.iter().map(|t| t.spec.clone()).collect();
        let reply = rec.view.clone();
        self.index(rec);
        let mut effects = self.finish(id, changes, now_ms);
        // Announce after the record is stored, before the events go out.
        effects.insert(
            1,
            Effect::Announce {
                tasks: announce,
                done: Vec::new(),
            },
        );
        tracing::info!(mission = %id, tasks = reply.tasks.len(), text = %req.text, "mission accepted");
        Ok((reply, effects))
    }

    /// Turns changes to mission `id` into effects: persist, cancel what a
    /// failure left open, then the events.
    fn finish(&mut self, id: MissionId, changes: Vec<Change>, now_ms: u64) -> Vec<Effect> {
        let Some(rec) = self.missions.get_mut(&id) else {
            return Vec::new();
        };
        if changes.is_empty() {
            return Vec::new();
        }
        let total = rec.view.tasks.len();
        let done = rec.view.done();
        let mut events = Vec::new();
        let mut cancel = None;
        for c in changes {
            rec.seq += 1;
            if c.kind == flotilla_protocol::mission::MissionEventKind::State
                && rec.view.state == MissionState::Failed
            {
                let open: Vec<TaskId> = rec
                    .view
                    .tasks
                    .iter()
                    .filter(|t| t.progress == TaskProgress::Cancelled)
                    .map(|t| t.spec.id)
                    .collect();
                if !open.is_empty() {
                    cancel = Some(Effect::Cancel {
                        tasks: open,
                        reason: format!(
                            "mission {id} failed: {}",
                            rec.view.reason.clone().unwrap_or_default()
                        ),
                    });
                }
            }
            events.push(Effect::Event(MissionEvent {
                v: PROTOCOL_VERSION,
                mission: id,
                seq: rec.seq,
                at_ms: now_ms,
                kind: c.kind,
                state: rec.view.state,
                task: c.task,
                action: c.action,
                agent: c.agent,
                done,
                total,
                message: c.message,
            }));
        }
        let mut out = vec![Effect::Persist(vec![id])];
        out.extend(cancel);
        out.extend(events);
        out
    }

    fn route(
        &mut self,
        tasks: impl IntoIterator<Item = TaskId>,
        now_ms: u64,
        mut f: impl FnMut(&mut MissionRecord) -> Vec<Change>,
    ) -> Vec<Effect> {
        let mut ids: Vec<MissionId> = tasks
            .into_iter()
            .filter_map(|t| self.by_task.get(&t).copied())
            .collect();
        ids.sort();
        ids.dedup();
        let mut out = Vec::new();
        for id in ids {
            let changes = match self.missions.get_mut(&id) {
                Some(r) => f(r),
                None => continue,
            };
            out.extend(self.finish(id, changes, now_ms));
        }
        out
    }

    /// A commit from the fleet.
    pub fn on_commit(&mut self, c: &Commit, now_ms: u64) -> Vec<Effect> {
        let tasks: Vec<TaskId> = c
            .assignments
            .iter()
            .map(|a| a.task)
            .chain(c.unassignable.iter().map(|u| u.task))
            .collect();
        self.route(tasks, now_ms, |r| r.on_commit(c, now_ms))
    }

    /// An agent's state: a mission whose object it holds while it cannot
    /// act is blocked (naming the robot and what unblocks it); when the
    /// block lifts, the mission goes on.
    pub fn on_agent_state(&mut self, st: &AgentState, now_ms: u64) -> Vec<Effect> {
        let mut out = self.tick(now_ms);
        out.extend(self.agent_state(st, now_ms));
        out
    }

    /// Time passing (each agent state, 10 Hz an agent): a mission whose
    /// task has been unassignable for
    /// [`crate::lifecycle::UNASSIGNABLE_GRACE_MS`] fails.
    pub fn tick(&mut self, now_ms: u64) -> Vec<Effect> {
        let waiting: Vec<MissionId> = self
            .missions
            .iter()
            .filter(|(_, r)| !r.unassignable_since.is_empty())
            .map(|(id, _)| *id)
            .collect();
        let mut out = Vec::new();
        for id in waiting {
            let changes = match self.missions.get_mut(&id) {
                Some(r) => r.tick(now_ms),
                None => continue,
            };
            out.extend(self.finish(id, changes, now_ms));
        }
        out
    }

    fn agent_state(&mut self, st: &AgentState, now_ms: u64) -> Vec<Effect> {
        if let Some(b) = &st.blocked {
            return self.route([b.task], now_ms, |r| r.on_blocked(&st.id, Some(b), now_ms));
        }
        if !self.missions.values().any(|r| r.view.blocked.is_some()) {
            return Vec::new();
        }
        let blocked: Vec<MissionId> = self
            .missions
            .iter()
            .filter(|(_, r)| r.view.blocked.as_ref().is_some_and(|b| b.robot == st.id))
            .map(|(id, _)| *id)
            .collect();
        let mut out = Vec::new();
        for id in blocked {
            let changes = match self.missions.get_mut(&id) {
                Some(r) => r.on_blocked(&st.id, None, now_ms),
                None => continue,
            };
            out.extend(self.finish(id, changes, now_ms));
        }
        out
    }

    /// A completion from the fleet. A door a mission opened or closed is
    /// taken as open or closed from now on (before the next look at the
    /// world confirms it), so a mission sent right after can go through it.
    pub fn on_done(&mut self, d: &TaskDone, now_ms: u64) -> Vec<Effect> {
        if d.success {
            self.door_done(d.task);
        }
        self.route([d.task], now_ms, |r| r.on_done(d, now_ms))
    }

    /// The door task `task` of a mission worked on, if it is one.
    fn door_done(&mut self, task: TaskId) {
        let Some(spec) = self
            .by_task
            .get(&task)
            .and_then(|m| self.missions.get(m))
            .and_then(|r| r.view.tasks.iter().find(|t| t.spec.id == task))
            .map(|t| &t.spec)
        else {
            return;
        };
        let open = match spec.action {
            Action::Open => true,
            Action::Close => false,
            _ => return,
        };
        let Some(door) = spec.target.clone() else {
            return;
        };
        if self.set_door(&door, open) {
            self.vocab = Vocabulary::from_scenario(&self.scenario);
        }
    }

    /// An agent's task table (catch-up after a restart, and a periodic
    /// check that nothing was missed). Entries move unfinished missions on
    /// (under their ballots: a stale table moves nothing back); a task of
    /// a finished mission that the table still shows open means a cancel
    /// was lost: it is sent again.
    pub fn on_table(&mut self, t: &TaskTable, now_ms: u64) -> Vec<Effect> {
        let mut out = Vec::new();
        let mut uncancelled: BTreeMap<MissionId, Vec<TaskId>> = BTreeMap::new();
        for e in &t.tasks {
            let Some(id) = self.by_task.get(&e.spec.id).copied() else {
                continue;
            };
            let changes = match self.missions.get_mut(&id) {
                Some(r) if !r.view.state.is_terminal() => r.on_table_entry(e, now_ms),
                Some(r) => {
                    let open = matches!(
                        e.state,
                        TaskState::Pending
                            | TaskState::Assigned { .. }
                            | TaskState::Returned { .. }
                            | TaskState::Unassignable { .. }
                    );
                    let cancelled = r
                        .view
                        .task(e.spec.id)
                        .is_some_and(|t| t.progress == TaskProgress::Cancelled);
                    if open && cancelled {
                        uncancelled.entry(id).or_default().push(e.spec.id);
                    }
                    continue;
                }
                None => continue,
            };
            out.extend(self.finish(id, changes, now_ms));
        }
        for (id, tasks) in uncancelled {
            tracing::info!(mission = %id, agent = %t.agent, tasks = tasks.len(), "a cancel was lost: sending it again");
            out.push(Effect::Cancel {
                tasks,
                reason: format!("mission {id} is over"),
            });
        }
        out
    }

    /// Cancels mission `id`.
    pub fn cancel(
        &mut self,
        id: MissionId,
        now_ms: u64,
    ) -> Result<(MissionView, Vec<Effect>), Box<MissionError>> {
        let Some(r) = self.missions.get_mut(&id) else {
            return Err(Box::new(MissionError::new(
                ErrorKind::UnknownMission,
                format!("no mission {id}"),
                "list the missions with a query on missions/**",
            )));
        };
        if r.view.state.is_terminal() {
            return Ok((r.view.clone(), Vec::new()));
        }
        let (changes, open) = r.cancel("cancelled by request", now_ms);
        let view = r.view.clone();
        let mut effects = self.finish(id, changes, now_ms);
        if !open.is_empty() {
            effects.insert(
                1,
                Effect::Cancel {
                    tasks: open,
                    reason: format!("mission {id} cancelled"),
                },
            );
        }
        Ok((view, effects))
    }

    /// Mission `id`.
    pub fn record(&self, id: &MissionId) -> Option<&MissionRecord> {
        self.missions.get(id)
    }

    /// Every mission, newest first.
    pub fn list(&self) -> MissionList {
        let mut missions: Vec<MissionSummary> = self
            .missions
            .values()
            .map(|r| MissionSummary {
                id: r.view.id,
                text: r.view.text.clone(),
                state: r.view.state,
                tasks: r.view.tasks.len(),
                done: r.view.done(),
                created_ms: r.view.created_ms,
                blocked: r.view.blocked.clone(),
            })
            .collect();
        missions.sort_by_key(|m| std::cmp::Reverse(m.created_ms));
        MissionList {
            v: PROTOCOL_VERSION,
            missions,
        }
    }

    /// What the catch-up announces again (agents ignore tasks they know):
    /// every open task of an unfinished mission, pending or committed, so
    /// that a lost announce, a fleet started after the gateway or a fleet
    /// restarted whole (that lost its committed but unfinished tasks)
    /// still gets them; and, as done entries, the tasks of those missions
    /// already done, with who did them, so that what depends on them is
    /// ready and a carry step goes to the robot holding the object.
    pub fn reannounce(&self) -> (Vec<TaskSpec>, Vec<TaskEntry>) {
        let mut open = Vec::new();
        let mut done = Vec::new();
        for t in self
            .missions
            .values()
            .filter(|r| !r.view.state.is_terminal())
            .flat_map(|r| r.view.tasks.iter())
        {
            match (&t.progress, &t.agent) {
                (TaskProgress::Pending | TaskProgress::Assigned, _) => open.push(t.spec.clone()),
                (TaskProgress::Done, Some(agent)) => done.push(TaskEntry {
                    spec: t.spec.clone(),
                    state: TaskState::Done {
                        agent: agent.clone(),
                    },
                    promised: None,
                }),
                _ => {}
            }
        }
        if open.is_empty() {
            done.clear();
        }
        (open, done)
    }

    /// True while some mission is not finished.
    pub fn active(&self) -> bool {
        self.missions.values().any(|r| !r.view.state.is_terminal())
    }
}

#[cfg(test)]
mod tests;
