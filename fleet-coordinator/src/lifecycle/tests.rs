//! Tests of the mission lifecycle.

use super::*;
use flotilla_protocol::alloc::{Assignment, Ballot, Capability, Unassignable};
use flotilla_protocol::scenario::Scenario;

fn spec(action: Action, target: &str, deps: Vec<TaskId>) -> TaskSpec {
    TaskSpec {
        id: TaskId::new_random(),
        mission: None,
        action,
        target: Some(target.to_string()),
        destination: None,
        capability: Capability::Mobility,
        priority: 5,
        deps,
        same_robot_as_dep: false,
        limits: Default::default(),
    }
}

fn rid(s: &str) -> RobotId {
    RobotId::new(s.to_string()).unwrap()
}

fn ballot(round: u64) -> Ballot {
    Ballot {
        round,
        proposer: rid("leader-1"),
    }
}

fn commit(assign: &[(TaskId, &str)], unassignable: &[(TaskId, &str)]) -> Commit {
    commit_at(3, assign, unassignable)
}

fn commit_at(round: u64, assign: &[(TaskId, &str)], unassignable: &[(TaskId, &str)]) -> Commit {
    Commit {
        v: PROTOCOL_VERSION,
        ballot: ballot(round),
        tasks: Vec::new(),
        assignments: assign
            .iter()
            .map(|(t, a)| Assignment {
                task: *t,
                agent: rid(a),
                cost: 1.0,
            })
            .collect(),
        unassignable: unassignable
            .iter()
            .map(|(t, r)| Unassignable {
                task: *t,
                reason: r.to_string(),
            })
            .collect(),
        accepted_weight: 9.5,
        live_weight: 9.5,
        fleet_weight: 9.5,
    }
}

fn done(t: TaskId, agent: &str, success: bool) -> TaskDone {
    TaskDone {
        v: PROTOCOL_VERSION,
        task: t,
        agent: rid(agent),
        ballot: ballot(3),
        success,
        detail: if success {
            String::new()
        } else {
            "dropped it".into()
        },
        handed_back: false,
    }
}

fn record() -> (MissionRecord, TaskId, TaskId) {
    let a = spec(Action::Navigate, "kitchen", vec![]);
    let b = spec(Action::Navigate, "table", vec![a.id]);
    let (ida, idb) = (a.id, b.id);
    let (r, ch) = MissionRecord::new(
        MissionId::new_random(),
        "go to the kitchen then the table",
        MissionPriority::Normal,
        None,
        None,
        vec![(a, "kitchen".into(), 3.0), (b, "table".into(), 2.0)],
        1,
    );
    assert_eq!(ch.kind, MissionEventKind::Accepted);
    (r, ida, idb)
}

#[test]
fn a_block_by_the_holder_shows_and_lifts() {
    let (mut r, a, b) = record();
    r.announced(2);
    r.on_commit(&commit(&[(a, "worker-1")], &[]), 3);
    let block = AgentBlocked {
        task: a,
        why: "is holding cup-1 under a latched protective stop".into(),
        unblock: "flotilla release worker-1 --by NAME --reason TEXT".into(),
    };
    let ch = r.on_blocked(&rid("worker-1"), Some(&block), 4);
    assert_eq!(ch[0].kind, MissionEventKind::Blocked);
    assert!(
        ch[0].message.contains("flotilla release worker-1"),
        "{}",
        ch[0].message
    );
    assert_eq!(r.view.state, MissionState::Blocked);
    assert_eq!(
        r.view.blocked.as_ref().map(|b| b.robot.as_str()),
        Some("worker-1")
    );
    // The same block again says nothing new; another robot's state
    // does not lift it.
    assert!(r.on_blocked(&rid("worker-1"), Some(&block), 5).is_empty());
    assert!(r.on_blocked(&rid("worker-2"), None, 5).is_empty());
    // A task of another mission is not ours.
    let other = AgentBlocked {
        task: TaskId::new_random(),
        ..block.clone()
    };
    assert!(r.on_blocked(&rid("worker-3"), Some(&other), 5).is_empty());
    assert_eq!(r.view.state, MissionState::Blocked);
    // Released: executing again, and on to completion.
    let ch = r.on_blocked(&rid("worker-1"), None, 6);
    assert_eq!(ch[0].kind, MissionEventKind::Unblocked);
    assert_eq!(r.view.state, MissionState::Executing);
    assert!(r.view.blocked.is_none());
    r.on_done(&done(a, "worker-1", true), 7);
    r.on_commit(&commit(&[(b, "worker-2")], &[]), 8);
    r.on_done(&done(b, "worker-2", true), 9);
    assert_eq!(r.view.state, MissionState::Completed);
}

#[test]
fn a_mission_runs_through_to_completed() {
    let (mut r, a, b) = record();
    assert_eq!(r.view.state, MissionState::Pending);
    r.announced(2);
    assert_eq!(r.view.state, MissionState::Allocating);
    let ch = r.on_commit(&commit(&[(a, "worker-1")], &[]), 3);
    assert_eq!(ch[0].kind, MissionEventKind::TaskAssigned);
    assert_eq!(r.view.state, MissionState::Executing);
    r.on_done(&done(a, "worker-1", true), 4);
    assert_eq!(r.view.state, MissionState::Executing);
    r.on_commit(&commit(&[(b, "worker-2")], &[]), 5);
    let ch = r.on_done(&done(b, "worker-2", true), 6);
    assert_eq!(r.view.state, MissionState::Completed);
    assert!(ch.iter().any(|c| c.kind == MissionEventKind::State));
    assert_eq!(r.view.done(), 2);
    // Nothing moves a finished mission.
    assert!(r.on_done(&done(b, "worker-2", false), 7).is_empty());
}

#[test]
fn a_reassigned_task_counts_its_commits_and_ignores_the_old_executor() {
    let (mut r, a, _) = record();
    r.announced(1);
    r.on_commit(&commit(&[(a, "worker-1")], &[]), 2);
    let ch = r.on_commit(&commit_at(4, &[(a, "worker-3")], &[]), 3);
    assert!(ch[0].message.contains("re-committed"), "{}", ch[0].message);
    assert_eq!(r.view.task(a).unwrap().commits, 2);
    // The old executor's failure does not fail the mission.
    assert!(r.on_done(&done(a, "worker-1", false), 4).is_empty());
    assert_eq!(r.view.task(a).unwrap().progress, TaskProgress::Assigned);
    r.on_done(
        &TaskDone {
            ballot: ballot(4),
            ..done(a, "worker-3", true)
        },
        5,
    );
    assert_eq!(r.view.task(a).unwrap().progress, TaskProgress::Done);
}

/// Issue 11, sequence 6: the gateway follows ballots, as the agents'
/// tables do. A commit or a table entry older than the commit a task
/// follows does not move it back; a failure or hand-back counts only
/// from the current executor under the current ballot; a success
/// counts from whoever did it (a Done learnt late: the world has it).
#[test]
fn the_gateway_follows_ballots_and_believes_every_success() {
    let (mut r, a, b) = record();
    r.announced(1);
    r.on_commit(&commit_at(5, &[(a, "worker-3")], &[]), 2);
    assert!(r
        .on_commit(&commit_at(4, &[(a, "worker-1")], &[]), 3)
        .is_empty());
    let stale = TaskEntry {
        spec: r.view.task(a).unwrap().spec.clone(),
        state: TaskState::Assigned {
            agent: rid("worker-1"),
            ballot: ballot(4),
        },
        promised: None,
    };
    assert!(r.on_table_entry(&stale, 4).is_empty());
    assert_eq!(r.view.task(a).unwrap().agent, Some(rid("worker-3")));
    // worker-3's hand-back under a ballot it does not hold: nothing.
    let back = TaskDone {
        handed_back: true,
        ballot: ballot(4),
        ..done(a, "worker-3", false)
    };
    assert!(r.on_done(&back, 5).is_empty());
    // A duplicate of the commit it follows changes nothing either.
    assert!(r
        .on_commit(&commit_at(5, &[(a, "worker-3")], &[]), 6)
        .is_empty());
    // worker-1 did it after all, under ballot 4: done.
    r.on_done(
        &TaskDone {
            ballot: ballot(4),
            ..done(a, "worker-1", true)
        },
        7,
    );
    let t = r.view.task(a).unwrap();
    assert_eq!(
        (t.progress.clone(), t.agent.clone()),
        (TaskProgress::Done, Some(rid("worker-1")))
    );
    assert_eq!(r.view.task(b).unwrap().progress, TaskProgress::Pending);
}

#[test]
fn unassignable_and_failed_tasks_fail_the_mission_with_the_reason() {
    // Issue 11, sequence 4: nobody for a task is not final at once (a
    // door closed for a moment, the only capable agent restarting):
    // the mission waits, saying why, and fails only if it lasts.
    let (mut r, a, b) = record();
    r.announced(1);
    let ch = r.on_commit(
        &commit(&[], &[(a, "no live agent has precision_manipulation")]),
        2,
    );
    assert_eq!(ch[0].kind, MissionEventKind::TaskUnassignable);
    assert!(ch[0].message.contains("waiting up to 60 s"), "{ch:?}");
    assert!(!r.view.state.is_terminal(), "failed at once");
    // The same verdict again (a table catch-up) says nothing new.
    let again = r.on_commit(
        &commit(&[], &[(a, "no live agent has precision_manipulation")]),
        3,
    );
    assert!(again.is_empty(), "{again:?}");
    assert!(r.tick(2 + UNASSIGNABLE_GRACE_MS - 1).is_empty());
    r.tick(2 + UNASSIGNABLE_GRACE_MS);
    assert_eq!(r.view.state, MissionState::Failed);
    let why = r.view.reason.as_deref().unwrap();
    assert!(
        why.contains("no live agent has precision_manipulation") && why.contains("for 60 s"),
        "{why}"
    );
    assert_eq!(r.view.task(b).unwrap().progress, TaskProgress::Cancelled);

    // The capable agent is back within the grace: it goes on.
    let (mut r, a, _) = record();
    r.announced(1);
    r.on_commit(
        &commit(&[], &[(a, "no live agent has precision_manipulation")]),
        2,
    );
    r.on_commit(&commit(&[(a, "specialist-1")], &[]), 10_000);
    assert_eq!(r.view.task(a).unwrap().progress, TaskProgress::Assigned);
    assert!(r.tick(2 + 2 * UNASSIGNABLE_GRACE_MS).is_empty());
    assert!(!r.view.state.is_terminal());

    let (mut r, a, _) = record();
    r.announced(1);
    r.on_commit(&commit(&[(a, "worker-1")], &[]), 2);
    r.on_done(&done(a, "worker-1", false), 3);
    assert_eq!(r.view.state, MissionState::Failed);
    assert!(r.view.reason.as_deref().unwrap().contains("dropped it"));
}

#[test]
fn hand_backs_return_the_task_until_the_third_fails_the_mission_with_every_try() {
    let (mut r, a, _) = record();
    r.announced(1);
    let back = |agent: &str, round: u64| TaskDone {
        handed_back: true,
        detail: format!("could not reach it ({agent})"),
        ballot: ballot(round),
        ..done(a, agent, false)
    };
    for (k, agent) in ["worker-1", "worker-2"].into_iter().enumerate() {
        let round = 3 + k as u64;
        r.on_commit(&commit_at(round, &[(a, agent)], &[]), 2 + k as u64);
        let ch = r.on_done(&back(agent, round), 3 + k as u64);
        assert_eq!(ch[0].kind, MissionEventKind::TaskHandedBack, "{ch:?}");
        let t = r.view.task(a).unwrap();
        assert_eq!(
            (t.progress.clone(), t.agent.clone()),
            (TaskProgress::Pending, None)
        );
        assert_eq!(r.view.state, MissionState::Executing);
    }
    // A hand-back from a robot that no longer holds it changes nothing.
    assert!(r.on_done(&back("worker-1", 3), 6).is_empty());
    r.on_commit(&commit_at(5, &[(a, "worker-3")], &[]), 7);
    r.on_done(&back("worker-3", 5), 8);
    assert_eq!(r.view.state, MissionState::Failed);
    let why = r.view.reason.clone().unwrap_or_default();
    assert!(why.contains("after 3 tries"), "{why}");
    for w in ["worker-1", "worker-2", "worker-3"] {
        assert!(why.contains(&format!("{w}: could not reach it")), "{why}");
    }
}

#[test]
fn cancel_names_the_open_tasks_and_is_final() {
    let (mut r, a, b) = record();
    r.announced(1);
    r.on_commit(&commit(&[(a, "worker-1")], &[]), 2);
    r.on_done(&done(a, "worker-1", true), 3);
    let (ch, open) = r.cancel("user asked", 4);
    assert_eq!(open, vec![b]);
    assert_eq!(r.view.state, MissionState::Cancelled);
    assert_eq!(ch.len(), 1);
    assert!(r.cancel("again", 5).1.is_empty());
    assert!(r.on_commit(&commit(&[(b, "worker-2")], &[]), 6).is_empty());
}

#[test]
fn catch_up_from_a_task_table() {
    let (mut r, a, b) = record();
    r.announced(1);
    let entry = |id: TaskId, state: TaskState| TaskEntry {
        spec: spec(Action::Navigate, "kitchen", vec![]).with_id(id),
        state,
        promised: None,
    };
    r.on_table_entry(
        &entry(
            a,
            TaskState::Done {
                agent: rid("worker-1"),
            },
        ),
        2,
    );
    r.on_table_entry(
        &entry(
            b,
            TaskState::Assigned {
                agent: rid("worker-2"),
                ballot: ballot(4),
            },
        ),
        3,
    );
    assert_eq!(r.view.task(a).unwrap().progress, TaskProgress::Done);
    assert_eq!(r.view.task(b).unwrap().agent, Some(rid("worker-2")));
    assert_eq!(r.view.state, MissionState::Executing);
    r.on_table_entry(
        &entry(
            b,
            TaskState::Done {
                agent: rid("worker-2"),
            },
        ),
        4,
    );
    assert_eq!(r.view.state, MissionState::Completed);
}

trait WithId {
    fn with_id(self, id: TaskId) -> Self;
}
impl WithId for TaskSpec {
    fn with_id(mut self, id: TaskId) -> Self {
        self.id = id;
        self
    }
}

#[test]
fn estimates_follow_the_dependency_chain() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sim-world/scenarios/tiny.json"
    ))
    .unwrap();
    let sc = Scenario::from_json(&text).unwrap();
    let a = spec(Action::Navigate, "kitchen", vec![]);
    let b = spec(Action::Navigate, "kitchen", vec![a.id]);
    let e = estimates(&[a, b], &sc);
    // dock (1,1) → kitchen (10,5.5): 10.06 m × 1.3 / 0.8 ≈ 16.3 s.
    assert!((e[0] - 16.3).abs() < 0.2, "{e:?}");
    assert_eq!(e[1], 0.0);
}
