//! One agent's copy of the fleet's task table, and the rules that keep every
//! copy converging: commits apply only upward in ballot order (fencing),
//! promises never go down, a task is done only when its current executor
//! says so under its current ballot.

use flotilla_protocol::alloc::{Action, Ballot, Commit, TaskDone, TaskEntry, TaskSpec, TaskState};
use flotilla_protocol::ids::{MissionId, RobotId, TaskId};
use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};

/// The task table.
#[derive(Debug, Clone, Default)]
pub struct Table {
    tasks: BTreeMap<TaskId, TaskEntry>,
    /// Order tasks were first seen, for stable iteration.
    order: Vec<TaskId>,
    /// The same order, without the tasks that are finished (done, failed
    /// or cancelled: those states never change again), so that the scans
    /// made every tick (is anything mine? what is ready?) do not grow
    /// with every task the fleet ever finished.
    open: Vec<TaskId>,
    highest_round: u64,
    /// Bumped by every change that can change [`Table::ready`].
    version: u64,
    /// The last [`Table::ready`] answer: (version, live set, ready).
    ready_memo: RefCell<Option<ReadyMemo>>,
    /// XOR of [`entry_digest`] over every entry: kept up to date by every
    /// change, so that comparing tables (anti-entropy) costs nothing.
    digest: u64,
}

/// The digest of one task's state (its id and state; not its spec, which
/// never changes, nor the promise, which is this voter's own).
fn entry_digest(id: &TaskId, state: &TaskState) -> u64 {
    use flotilla_protocol::digest::Fnv;
    let mut h = Fnv::default();
    h.eat(id.to_string().as_bytes());
    match serde_json::to_vec(state) {
        Ok(j) => h.eat(&j),
        Err(_) => h.u64(u64::MAX),
    }
    h.0
}

/// Where a state stands in the order the merge follows: pending, then the
/// open states by ballot (at one ballot: assigned, given back,
/// unassignable), then the finished ones (cancelled, failed, done: a
/// completion is a fact about the world, whatever ballot it came under),
/// ties broken by the names and reasons. A total order, so that any two
/// tables merged both ways end equal (the digests then agree).
fn merge_key(s: &TaskState) -> (u8, Option<&Ballot>, u8, String) {
    match s {
        TaskState::Pending => (0, None, 0, String::new()),
        TaskState::Assigned { agent, ballot } => (1, Some(ballot), 0, agent.to_string()),
        TaskState::Returned {
            agent,
            ballot,
            reason,
        } => (1, Some(ballot), 1, format!("{agent} {reason}")),
        TaskState::Unassignable { reason, ballot } => (1, ballot.as_ref(), 2, reason.clone()),
        TaskState::Cancelled { reason } => (2, None, 0, reason.clone()),
        TaskState::Failed { agent, reason } => (2, None, 1, format!("{agent} {reason}")),
        TaskState::Done { agent } => (2, None, 2, agent.to_string()),
    }
}

/// A [`Table::ready`] answer: the table version and live set it was for.
type ReadyMemo = (u64, BTreeSet<RobotId>, Vec<TaskId>);

/// Done, failed or cancelled: a state that never changes again.
fn finished(s: &TaskState) -> bool {
    matches!(
        s,
        TaskState::Done { .. } | TaskState::Failed { .. } | TaskState::Cancelled { .. }
    )
}

/// Whether a commit under `ballot` may decide a task in `state`: it is
/// open (pending, assigned, given back, unassignable) under an older
/// ballot, or under none.
fn open_below(state: &TaskState, ballot: &Ballot) -> bool {
    match state {
        TaskState::Pending => true,
        TaskState::Assigned { ballot: b, .. } | TaskState::Returned { ballot: b, .. } => b < ballot,
        TaskState::Unassignable { ballot: b, .. } => b.as_ref().is_none_or(|b| b < ballot),
        TaskState::Done { .. } | TaskState::Failed { .. } | TaskState::Cancelled { .. } => false,
    }
}

/// What applying a commit changed for one agent.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CommitEffect {
    /// Tasks newly assigned (task, agent).
    pub assigned: Vec<(TaskId, RobotId)>,
    /// Assignments ignored because a newer ballot already holds the task.
    pub stale: Vec<TaskId>,
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Highest ballot round seen in any proposal or commit.
    pub fn highest_round(&self) -> u64 {
        self.highest_round
    }

    /// Records that a ballot of `round` was seen.
    pub fn saw_round(&mut self, round: u64) {
        self.highest_round = self.highest_round.max(round);
    }

    /// Adds tasks not yet known (announces are idempotent).
    pub fn announce(&mut self, tasks: &[TaskSpec]) -> usize {
        self.version += 1;
        let mut added = 0;
        for t in tasks {
            if !self.tasks.contains_key(&t.id) {
                self.order.push(t.id);
                self.open.push(t.id);
                self.digest ^= entry_digest(&t.id, &TaskState::Pending);
                self.tasks.insert(
                    t.id,
                    TaskEntry {
                        spec: t.clone(),
                        state: TaskState::Pending,
                        promised: None,
                    },
                );
                added += 1;
            }
        }
        added
    }

    /// The entry of `id`.
    pub fn get(&self, id: &TaskId) -> Option<&TaskEntry> {
        self.tasks.get(id)
    }

    /// All entries in announce order.
    pub fn entries(&self) -> impl Iterator<Item = &TaskEntry> {
        self.order.iter().filter_map(|id| self.tasks.get(id))
    }

    /// The entries not finished, in announce order.
    pub fn open_entries(&self) -> impl Iterator<Item = &TaskEntry> {
        self.open.iter().filter_map(|id| self.tasks.get(id))
    }

    /// Drops finished tasks from the open list.
    fn prune(&mut self) {
        let tasks = &self.tasks;
        self.open
            .retain(|id| tasks.get(id).is_some_and(|e| !finished(&e.state)));
    }

    fn deps_done(&self, spec: &TaskSpec) -> bool {
        spec.deps.iter().all(|d| {
            matches!(
                self.tasks.get(d).map(|e| &e.state),
                Some(TaskState::Done { .. })
            )
        })
    }

    /// Tasks that need an allocation now: pending (or held by an agent not
    /// in `live`) with every dependency done. Sorted by id.
    pub fn ready(&self, live: &BTreeSet<RobotId>) -> Vec<TaskId> {
        // Asked on every message that may move a round: answered from the
        // memo while neither the table nor the live set changed.
        if let Some((v, l, r)) = self.ready_memo.borrow().as_ref() {
            if *v == self.version && l == live {
                return r.clone();
            }
        }
        let out = self.compute_ready(live);
        *self.ready_memo.borrow_mut() = Some((self.version, live.clone(), out.clone()));
        out
    }

    fn compute_ready(&self, live: &BTreeSet<RobotId>) -> Vec<TaskId> {
        let held = self.objects_in_hand();
        // Of the pick-ups of one object waiting, the first announced goes
        // first; the others wait for it to be put down again.
        let mut first: BTreeMap<&str, Option<MissionId>> = BTreeMap::new();
        let mut out: Vec<TaskId> = self
            .open_entries()
            .filter(|e| match &e.state {
                TaskState::Pending
                | TaskState::Returned { .. }
                | TaskState::Unassignable { .. } => true,
                TaskState::Assigned { agent, .. } => !live.contains(agent),
                _ => false,
            })
            .filter(|e| self.deps_done(&e.spec))
            .filter(|e| {
                let (Action::PickUp, Some(x)) = (e.spec.action, e.spec.target.as_deref()) else {
                    return true;
                };
                if held.get(x).is_some_and(|m| *m != e.spec.mission) {
                    return false;
                }
                *first.entry(x).or_insert(e.spec.mission) == e.spec.mission
            })
            .map(|e| e.spec.id)
            .collect();
        out.sort();
        out
    }

    /// The objects a mission has in hand, and that mission: its pick-up of
    /// the object is committed, or done with its place still open. Another
    /// mission's pick-up of such an object is not ready (two robots sent
    /// for one cup: one waits for ever, or for the other to put it down).
    fn objects_in_hand(&self) -> BTreeMap<&str, Option<MissionId>> {
        let mut out = BTreeMap::new();
        let mut picking: BTreeSet<(Option<MissionId>, &str)> = BTreeSet::new();
        for e in self.open_entries() {
            if let (Action::PickUp, Some(x)) = (e.spec.action, e.spec.target.as_deref()) {
                picking.insert((e.spec.mission, x));
                if matches!(e.state, TaskState::Assigned { .. }) {
                    out.insert(x, e.spec.mission);
                }
            }
        }
        for e in self.open_entries() {
            if let (Action::Place, Some(x)) = (e.spec.action, e.spec.target.as_deref()) {
                if !picking.contains(&(e.spec.mission, x)) {
                    out.entry(x).or_insert(e.spec.mission);
                }
            }
        }
        out
    }

    /// True when `spec` carries on what `agent` did: a step bound to its
    /// dependency's robot (`same_robot_as_dep`) whose dependency `agent`
    /// completed — the next step of a carry it is in the middle of.
    pub fn continues(&self, spec: &TaskSpec, agent: &RobotId) -> bool {
        spec.same_robot_as_dep
            && spec
                .deps
                .first()
                .and_then(|d| self.done_by(d))
                .is_some_and(|who| who == agent)
    }

    /// The agent that completed `id`, if it is done.
    pub fn done_by(&self, id: &TaskId) -> Option<&RobotId> {
        match self.tasks.get(id).map(|e| &e.state) {
            Some(TaskState::Done { agent }) => Some(agent),
            _ => None,
        }
    }

    /// The highest ballot promised for any of `tasks`.
    pub fn max_promised<'a>(&self, tasks: impl IntoIterator<Item = &'a TaskId>) -> Option<Ballot> {
        tasks
            .into_iter()
            .filter_map(|t| self.tasks.get(t).and_then(|e| e.promised.clone()))
            .max()
    }

    /// Promises `ballot` for `task` (never lowers a promise).
    pub fn promise(&mut self, task: &TaskId, ballot: &Ballot) {
        if let Some(e) = self.tasks.get_mut(task) {
            if e.promised.as_ref().is_none_or(|p| p < ballot) {
                e.promised = Some(ballot.clone());
            }
        }
    }

    /// The committed assignment of `task`, if any.
    pub fn assignment(&self, task: &TaskId) -> Option<(&RobotId, &Ballot)> {
        match self.tasks.get(task).map(|e| &e.state) {
            Some(TaskState::Assigned { agent, ballot }) => Some((agent, ballot)),
            _ => None,
        }
    }

    /// True when `task` is committed to an agent other than `holder` under
    /// a ballot newer than `ballot` (the fencing check of a peer's claim).
    pub fn superseded(&self, task: &TaskId, ballot: &Ballot, holder: &RobotId) -> bool {
        self.assignment(task)
            .is_some_and(|(agent, b)| agent != holder && b > ballot)
    }

    /// Applies a commit: each assignment takes effect only if its ballot is
    /// higher than the one the task is held under; done tasks never move.
    pub fn apply_commit(&mut self, c: &Commit) -> CommitEffect {
        self.version += 1;
        self.saw_round(c.ballot.round);
        let mut eff = CommitEffect::default();
        for a in &c.assignments {
            let Some(e) = self.tasks.get_mut(&a.task) else {
                eff.stale.push(a.task);
                continue;
            };
            if open_below(&e.state, &c.ballot) {
                self.digest ^= entry_digest(&a.task, &e.state);
                e.state = TaskState::Assigned {
                    agent: a.agent.clone(),
                    ballot: c.ballot.clone(),
                };
                self.digest ^= entry_digest(&a.task, &e.state);
                if e.promised.as_ref().is_none_or(|p| p < &c.ballot) {
                    e.promised = Some(c.ballot.clone());
                }
                eff.assigned.push((a.task, a.agent.clone()));
            } else {
                eff.stale.push(a.task);
            }
        }
        for u in &c.unassignable {
            if let Some(e) = self.tasks.get_mut(&u.task) {
                // Also a task held by an agent the committing majority
                // no longer saw live (the voters check it).
                if open_below(&e.state, &c.ballot) {
                    self.digest ^= entry_digest(&u.task, &e.state);
                    e.state = TaskState::Unassignable {
                        reason: u.reason.clone(),
                        ballot: Some(c.ballot.clone()),
                    };
                    self.digest ^= entry_digest(&u.task, &e.state);
                }
            }
        }
        eff
    }

    /// Cancels the tasks among `ids` that are not finished. Returns those
    /// it cancelled.
    pub fn cancel(&mut self, ids: &[TaskId], reason: &str) -> Vec<TaskId> {
        self.version += 1;
        let mut out = Vec::new();
        for id in ids {
            if let Some(e) = self.tasks.get_mut(id) {
                if matches!(
                    e.state,
                    TaskState::Pending
                        | TaskState::Assigned { .. }
                        | TaskState::Returned { .. }
                        | TaskState::Unassignable { .. }
                ) {
                    self.digest ^= entry_digest(id, &e.state);
                    e.state = TaskState::Cancelled {
                        reason: reason.to_string(),
                    };
                    self.digest ^= entry_digest(id, &e.state);
                    out.push(*id);
                }
            }
        }
        if !out.is_empty() {
            self.prune();
        }
        out
    }

    /// Applies a completion report if it comes from the task's current
    /// executor under its current ballot; a success also from an older
    /// ballot while the task is open (a Done lost in a cut and learnt
    /// later: the task was done in the world, whoever holds it now is
    /// fenced off). Returns true when it applied.
    pub fn apply_done(&mut self, d: &TaskDone) -> bool {
        self.version += 1;
        let Some(e) = self.tasks.get_mut(&d.task) else {
            return false;
        };
        let current = matches!(&e.state,
            TaskState::Assigned { agent, ballot } if agent == &d.agent && ballot == &d.ballot);
        let late_success = d.success && !d.handed_back && !finished(&e.state);
        if !current && !late_success {
            return false;
        }
        self.digest ^= entry_digest(&d.task, &e.state);
        e.state = if d.handed_back {
            TaskState::Returned {
                agent: d.agent.clone(),
                ballot: d.ballot.clone(),
                reason: d.detail.clone(),
            }
        } else if d.success {
            TaskState::Done {
                agent: d.agent.clone(),
            }
        } else {
            TaskState::Failed {
                agent: d.agent.clone(),
                reason: d.detail.clone(),
            }
        };
        self.digest ^= entry_digest(&d.task, &e.state);
        if finished(&e.state) {
            self.prune();
        }
        true
    }

    /// Merges a peer's table (on joining, after a cut, and whenever the
    /// digests differ): unknown tasks are added, and each known task takes
    /// whichever state is further along in [`merge_key`]'s order (terminal
    /// beats open, a higher ballot beats a lower one). A join: merging
    /// both ways leaves two tables equal.
    pub fn merge(&mut self, peer: &[TaskEntry], peer_round: u64) {
        self.version += 1;
        self.saw_round(peer_round);
        for pe in peer {
            let id = pe.spec.id;
            if !self.tasks.contains_key(&id) {
                self.order.push(id);
                if !finished(&pe.state) {
                    self.open.push(id);
                }
                let mut e = pe.clone();
                e.promised = None;
                self.digest ^= entry_digest(&id, &e.state);
                self.tasks.insert(id, e);
                continue;
            }
            let Some(e) = self.tasks.get_mut(&id) else {
                continue;
            };
            if merge_key(&pe.state) > merge_key(&e.state) {
                self.digest ^= entry_digest(&id, &e.state);
                e.state = pe.state.clone();
                self.digest ^= entry_digest(&id, &e.state);
            }
        }
        self.prune();
    }

    /// The digest of the whole table (every task's state): equal tables
    /// have equal digests. Advertised in the agent's state.
    pub fn digest(&self) -> u64 {
        self.digest
    }

    /// Every entry, for the table query.
    pub fn snapshot(&self) -> Vec<TaskEntry> {
        self.entries().cloned().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flotilla_protocol::alloc::{Action, Assignment, Capability};
    use flotilla_protocol::PROTOCOL_VERSION;

    fn rid(s: &str) -> RobotId {
        RobotId::new(s).unwrap()
    }

    fn task(deps: Vec<TaskId>) -> TaskSpec {
        TaskSpec {
            id: TaskId::new_random(),
            mission: None,
            action: Action::Navigate,
            target: Some("kitchen".into()),
            destination: None,
            capability: Capability::Mobility,
            priority: 5,
            deps,
            same_robot_as_dep: false,
            limits: Default::default(),
        }
    }

    fn ballot(round: u64, p: &str) -> Ballot {
        Ballot {
            round,
            proposer: rid(p),
        }
    }

    /// A successful completion of `task` by `agent` under `b`.
    fn done_ok(task: TaskId, agent: &str, b: Ballot) -> TaskDone {
        TaskDone {
            v: PROTOCOL_VERSION,
            task,
            agent: rid(agent),
            ballot: b,
            success: true,
            detail: String::new(),
            handed_back: false,
        }
    }

    fn commit(b: Ballot, t: TaskId, agent: &str) -> Commit {
        Commit {
            v: PROTOCOL_VERSION,
            ballot: b,
            tasks: vec![],
            assignments: vec![Assignment {
                task: t,
                agent: rid(agent),
                cost: 1.0,
            }],
            unassignable: vec![],
            accepted_weight: 9.5,
            live_weight: 9.5,
            fleet_weight: 9.5,
        }
    }

    /// Issue 11, sequence 4: a task the fleet found nobody for stays
    /// ready, so that it is proposed again when members or doors change;
    /// a commit under a newer ballot assigns it, and merges order the
    /// verdict by its ballot: a replica still showing an older assignment
    /// does not bring it back, nor does the verdict undo a newer one.
    #[test]
    fn an_unassignable_task_is_ready_again_and_ordered_by_ballot() {
        use flotilla_protocol::alloc::Unassignable;
        let mut t = Table::new();
        let a = task(vec![]);
        t.announce(std::slice::from_ref(&a));
        let live = BTreeSet::from([rid("w1")]);
        t.apply_commit(&commit(ballot(5, "l"), a.id, "w1"));
        let stale = t.snapshot();
        let nobody = Commit {
            assignments: vec![],
            unassignable: vec![Unassignable {
                task: a.id,
                reason: "no live agent has mobility".into(),
            }],
            ..commit(ballot(6, "l"), a.id, "w1")
        };
        // w1 gives it back (latched); the next round finds nobody else.
        assert!(t.apply_done(&TaskDone {
            v: PROTOCOL_VERSION,
            task: a.id,
            agent: rid("w1"),
            ballot: ballot(5, "l"),
            success: false,
            detail: "cannot act: protective stop latched".into(),
            handed_back: true,
        }));
        t.apply_commit(&nobody);
        assert!(matches!(
            t.get(&a.id).unwrap().state,
            TaskState::Unassignable { .. }
        ));
        assert_eq!(t.ready(&live), vec![a.id], "ready again");
        t.merge(&stale, 5);
        assert!(
            matches!(t.get(&a.id).unwrap().state, TaskState::Unassignable { .. }),
            "an older assignment came back in a merge"
        );
        let verdict = t.snapshot();
        // w2 joins: a newer ballot assigns it.
        t.apply_commit(&commit(ballot(7, "l"), a.id, "w2"));
        assert!(matches!(
            &t.get(&a.id).unwrap().state,
            TaskState::Assigned { agent, .. } if agent == &rid("w2")
        ));
        t.merge(&verdict, 6);
        assert!(
            matches!(t.get(&a.id).unwrap().state, TaskState::Assigned { .. }),
            "the older verdict undid the newer assignment"
        );
        // A replica that missed the verdict learns it from a merge.
        let mut other = Table::new();
        other.announce(std::slice::from_ref(&a));
        other.merge(&verdict, 6);
        assert!(matches!(
            other.get(&a.id).unwrap().state,
            TaskState::Unassignable { .. }
        ));
    }

    /// Two missions for one cup: the second one's pick-up is not ready
    /// while the first has the cup in hand (its pick-up committed, or done
    /// with its place open), so no robot is sent for a cup another robot
    /// carries; once the first put it down, the second goes.
    #[test]
    fn one_mission_at_a_time_has_an_object_in_hand() {
        let spec = |mission: MissionId, action: Action, deps: Vec<TaskId>| TaskSpec {
            mission: Some(mission),
            action,
            target: Some("cup-red".into()),
            destination: (action == Action::Place).then(|| "table".into()),
            ..task(deps)
        };
        let (ma, mb) = (MissionId::new_random(), MissionId::new_random());
        let pick_a = spec(ma, Action::PickUp, vec![]);
        let place_a = spec(ma, Action::Place, vec![pick_a.id]);
        let pick_b = spec(mb, Action::PickUp, vec![]);
        let place_b = spec(mb, Action::Place, vec![pick_b.id]);
        let other = task(vec![]);
        let mut t = Table::new();
        t.announce(&[
            pick_a.clone(),
            place_a.clone(),
            pick_b.clone(),
            place_b.clone(),
            other.clone(),
        ]);
        let live: BTreeSet<RobotId> = [rid("w1"), rid("w2")].into();
        let sorted = |mut v: Vec<TaskId>| {
            v.sort();
            v
        };
        // Both pick-ups wait; the first announced goes first.
        assert_eq!(t.ready(&live), sorted(vec![pick_a.id, other.id]));
        t.apply_commit(&commit(ballot(1, "l"), pick_a.id, "w1"));
        t.apply_commit(&commit(ballot(1, "l"), other.id, "w2"));
        assert!(t.ready(&live).is_empty(), "the cup is being fetched");
        t.apply_done(&done_ok(pick_a.id, "w1", ballot(1, "l")));
        assert_eq!(t.ready(&live), vec![place_a.id], "in w1's hand");
        t.apply_commit(&commit(ballot(2, "l"), place_a.id, "w1"));
        assert!(t.ready(&live).is_empty());
        t.apply_done(&done_ok(place_a.id, "w1", ballot(2, "l")));
        assert_eq!(t.ready(&live), vec![pick_b.id], "put down: the next one");
    }

    #[test]
    fn dependencies_gate_readiness() {
        let mut t = Table::new();
        let a = task(vec![]);
        let b = task(vec![a.id]);
        t.announce(&[a.clone(), b.clone()]);
        let live: BTreeSet<RobotId> = [rid("w1")].into();
        assert_eq!(t.ready(&live), vec![a.id]);
        t.apply_commit(&commit(ballot(1, "l"), a.id, "w1"));
        assert!(t.ready(&live).is_empty());
        let done = done_ok(a.id, "w1", ballot(1, "l"));
        assert!(t.apply_done(&done));
        assert_eq!(t.ready(&live), vec![b.id]);
    }

    /// Finished tasks leave the open list (the per-tick scans) but stay
    /// in the table (its query, its merge).
    #[test]
    fn finished_tasks_leave_the_open_list_and_stay_in_the_table() {
        let mut t = Table::new();
        let (a, b, c) = (task(vec![]), task(vec![]), task(vec![]));
        t.announce(&[a.clone(), b.clone(), c.clone()]);
        let live = BTreeSet::from([rid("w1")]);
        assert_eq!(t.ready(&live).len(), 3);
        t.apply_commit(&commit(ballot(1, "l"), a.id, "w1"));
        // The memo of ready() follows every change, and the live set.
        assert_eq!(t.ready(&live).len(), 2);
        assert_eq!(
            t.ready(&BTreeSet::new()).len(),
            3,
            "w1 gone: its task is ready"
        );
        t.apply_done(&done_ok(a.id, "w1", ballot(1, "l")));
        t.cancel(&[b.id], "mission cancelled");
        let open: Vec<TaskId> = t.open_entries().map(|e| e.spec.id).collect();
        assert_eq!(open, vec![c.id]);
        assert_eq!(t.entries().count(), 3);
        assert_eq!(t.ready(&BTreeSet::new()), vec![c.id]);
        // A peer's finished task merged in is not open either.
        let d = task(vec![]);
        let mut peer = Table::new();
        peer.announce(std::slice::from_ref(&d));
        peer.cancel(&[d.id], "gone");
        t.merge(&peer.snapshot(), 0);
        assert_eq!(t.open_entries().count(), 1);
        assert_eq!(t.entries().count(), 4);
    }

    #[test]
    fn lower_or_replayed_commits_never_move_a_task() {
        let mut t = Table::new();
        let a = task(vec![]);
        t.announce(std::slice::from_ref(&a));
        t.apply_commit(&commit(ballot(5, "l"), a.id, "w1"));
        let eff = t.apply_commit(&commit(ballot(4, "c"), a.id, "w2"));
        assert_eq!(eff.stale, vec![a.id]);
        assert_eq!(t.assignment(&a.id).unwrap().0, &rid("w1"));
        let eff = t.apply_commit(&commit(ballot(5, "l"), a.id, "w1"));
        assert!(eff.assigned.is_empty());
        t.apply_commit(&commit(ballot(6, "c"), a.id, "w2"));
        assert_eq!(t.assignment(&a.id).unwrap().0, &rid("w2"));
    }

    #[test]
    fn a_task_of_a_dead_agent_is_ready_again() {
        let mut t = Table::new();
        let a = task(vec![]);
        t.announce(std::slice::from_ref(&a));
        t.apply_commit(&commit(ballot(1, "l"), a.id, "w1"));
        let live: BTreeSet<RobotId> = [rid("w2")].into();
        assert_eq!(t.ready(&live), vec![a.id]);
    }

    /// Issue 11, sequence 2: a completion under an older ballot (its Done
    /// was lost in a cut while the others moved the task on) still
    /// finishes the task: the world has it done, and the newer holder is
    /// fenced off. A late failure or hand-back does not move it.
    #[test]
    fn a_late_success_finishes_the_task_and_a_late_failure_does_not() {
        let mut t = Table::new();
        let a = task(vec![]);
        t.announce(std::slice::from_ref(&a));
        t.apply_commit(&commit(ballot(1, "l"), a.id, "w1"));
        t.apply_commit(&commit(ballot(2, "l"), a.id, "w2"));
        let mut failed = done_ok(a.id, "w1", ballot(1, "l"));
        failed.success = false;
        assert!(!t.apply_done(&failed));
        let mut back = done_ok(a.id, "w1", ballot(1, "l"));
        back.handed_back = true;
        assert!(!t.apply_done(&back));
        assert_eq!(t.assignment(&a.id).unwrap().0, &rid("w2"));
        assert!(t.apply_done(&done_ok(a.id, "w1", ballot(1, "l"))));
        assert_eq!(t.done_by(&a.id), Some(&rid("w1")));
        // Once finished, nothing late moves it again.
        assert!(!t.apply_done(&done_ok(a.id, "w2", ballot(2, "l"))));
        assert_eq!(t.done_by(&a.id), Some(&rid("w1")));
    }

    /// Every state a task can be in, for the merge's laws.
    fn every_state() -> Vec<TaskState> {
        let b = |r| Some(ballot(r, "l"));
        vec![
            TaskState::Pending,
            TaskState::Assigned {
                agent: rid("w1"),
                ballot: ballot(1, "l"),
            },
            TaskState::Assigned {
                agent: rid("w2"),
                ballot: ballot(2, "l"),
            },
            TaskState::Returned {
                agent: rid("w1"),
                ballot: ballot(1, "l"),
                reason: "latched".into(),
            },
            TaskState::Returned {
                agent: rid("w2"),
                ballot: ballot(2, "l"),
                reason: "battery".into(),
            },
            TaskState::Unassignable {
                reason: "door".into(),
                ballot: None,
            },
            TaskState::Unassignable {
                reason: "nobody".into(),
                ballot: b(2),
            },
            TaskState::Unassignable {
                reason: "nobody".into(),
                ballot: b(3),
            },
            TaskState::Done { agent: rid("w1") },
            TaskState::Done { agent: rid("w2") },
            TaskState::Failed {
                agent: rid("w1"),
                reason: "x".into(),
            },
            TaskState::Cancelled {
                reason: "operator".into(),
            },
            TaskState::Cancelled {
                reason: "mission failed".into(),
            },
        ]
    }

    /// A table holding task `spec` in `state`.
    fn holding(spec: &TaskSpec, state: &TaskState) -> Table {
        let mut t = Table::new();
        t.merge(
            &[TaskEntry {
                spec: spec.clone(),
                state: state.clone(),
                promised: None,
            }],
            0,
        );
        t
    }

    /// Issue 11, sequence 1: the merge is a join. For every pair of
    /// states, merging either way ends in the same state, merging again
    /// changes nothing, and equal tables have equal digests — so replicas
    /// that exchange their tables whenever their digests differ converge
    /// and stop exchanging.
    #[test]
    fn the_merge_is_a_join_and_equal_tables_have_equal_digests() {
        let a = task(vec![]);
        for x in every_state() {
            for y in every_state() {
                let (mut tx, mut ty) = (holding(&a, &x), holding(&a, &y));
                assert_eq!(tx.digest() == ty.digest(), x == y, "{x:?} / {y:?}");
                let (sx, sy) = (tx.snapshot(), ty.snapshot());
                tx.merge(&sy, 0);
                ty.merge(&sx, 0);
                assert_eq!(
                    tx.get(&a.id).unwrap().state,
                    ty.get(&a.id).unwrap().state,
                    "{x:?} / {y:?}"
                );
                assert_eq!(tx.digest(), ty.digest());
                let before = tx.digest();
                tx.merge(&ty.snapshot(), 0);
                assert_eq!(tx.digest(), before);
            }
        }
    }

    /// The digest follows every change, whatever order the same changes
    /// arrive in: a replica that applied the commit and one that merged
    /// it from a peer agree; one that missed it does not.
    #[test]
    fn the_digest_tells_a_replica_that_missed_a_commit() {
        let (a, b) = (task(vec![]), task(vec![]));
        let mut x = Table::new();
        x.announce(&[a.clone(), b.clone()]);
        x.apply_commit(&commit(ballot(1, "l"), a.id, "w1"));
        x.apply_done(&done_ok(a.id, "w1", ballot(1, "l")));
        x.apply_commit(&commit(ballot(2, "l"), b.id, "w2"));
        let mut y = Table::new();
        y.announce(&[b.clone(), a.clone()]);
        y.apply_commit(&commit(ballot(1, "l"), a.id, "w1"));
        y.apply_done(&done_ok(a.id, "w1", ballot(1, "l")));
        assert_ne!(x.digest(), y.digest(), "y missed the second commit");
        y.merge(&x.snapshot(), x.highest_round());
        assert_eq!(x.digest(), y.digest());
        assert_eq!(y.assignment(&b.id).unwrap().0, &rid("w2"));
        y.cancel(&[b.id], "operator");
        assert_ne!(x.digest(), y.digest());
    }

    #[test]
    fn promises_never_go_down_and_merge_takes_the_newer_state() {
        let mut t = Table::new();
        let a = task(vec![]);
        t.announce(std::slice::from_ref(&a));
        t.promise(&a.id, &ballot(3, "l"));
        t.promise(&a.id, &ballot(2, "l"));
        assert_eq!(t.max_promised([&a.id]).unwrap().round, 3);
        let mut peer = Table::new();
        peer.announce(std::slice::from_ref(&a));
        peer.apply_commit(&commit(ballot(7, "c"), a.id, "w3"));
        t.merge(&peer.snapshot(), peer.highest_round());
        assert_eq!(t.assignment(&a.id).unwrap().0, &rid("w3"));
        assert_eq!(t.highest_round(), 7);
    }

    /// A task given back is ready again; a commit under a newer ballot
    /// takes it; a stale replica's assignment under the old ballot does
    /// not bring it back in a merge (the hand-back fences it).
    #[test]
    fn a_handed_back_task_is_ready_again_and_fenced_against_its_old_ballot() {
        let mut t = Table::new();
        let a = task(vec![]);
        t.announce(std::slice::from_ref(&a));
        t.apply_commit(&commit(ballot(1, "l"), a.id, "w1"));
        let mut stale = Table::new();
        stale.announce(std::slice::from_ref(&a));
        stale.apply_commit(&commit(ballot(1, "l"), a.id, "w1"));
        let back = TaskDone {
            v: PROTOCOL_VERSION,
            task: a.id,
            agent: rid("w1"),
            ballot: ballot(1, "l"),
            success: false,
            detail: "cannot act: protective stop latched".into(),
            handed_back: true,
        };
        assert!(t.apply_done(&back));
        let live: BTreeSet<RobotId> = [rid("w1"), rid("w2")].into();
        assert_eq!(t.ready(&live), vec![a.id], "w1 is live but gave it back");
        t.merge(&stale.snapshot(), stale.highest_round());
        assert!(
            matches!(t.get(&a.id).unwrap().state, TaskState::Returned { .. }),
            "a stale assignment came back"
        );
        // The stale replica learns the hand-back from the merge.
        stale.merge(&t.snapshot(), t.highest_round());
        assert_eq!(stale.ready(&live), vec![a.id]);
        t.apply_commit(&commit(ballot(2, "l"), a.id, "w2"));
        assert_eq!(t.assignment(&a.id).unwrap().0, &rid("w2"));
        assert!(t.ready(&live).is_empty());
    }
}
