//! Tests of `intake`.

use super::*;
use flotilla_mission::constitution::Verdict;
use flotilla_protocol::alloc::{Assignment, Ballot};
use flotilla_protocol::ids::RobotId;
use flotilla_protocol::mission::{MissionEventKind, MissionPriority};
use flotilla_protocol::Message;

fn tiny() -> Scenario {
    crate::testkit::shipped("tiny")
}

fn warehouse() -> Scenario {
    crate::testkit::shipped("warehouse")
}

fn door(id: &str, open: bool) -> DoorState {
    DoorState {
        id: flotilla_protocol::ids::DoorId::new(id).unwrap(),
        open,
    }
}

fn req(text: &str, id: Option<&str>) -> MissionRequest {
    MissionRequest {
        v: None,
        text: text.into(),
        priority: MissionPriority::Normal,
        request_id: id.map(str::to_string),
    }
}

/// leader-1's commit of `task` to `agent` under round `round`.
fn commit_to(task: TaskId, agent: &RobotId, round: u64) -> Commit {
    Commit {
        v: PROTOCOL_VERSION,
        ballot: Ballot {
            round,
            proposer: RobotId::new("leader-1".to_string()).unwrap(),
        },
        tasks: vec![],
        assignments: vec![Assignment {
            task,
            agent: agent.clone(),
            cost: 3.0,
        }],
        unassignable: vec![],
        accepted_weight: 9.5,
        live_weight: 9.5,
        fleet_weight: 9.5,
    }
}

fn events(e: &[Effect]) -> Vec<&MissionEvent> {
    e.iter()
        .filter_map(|x| match x {
            Effect::Event(ev) => Some(ev),
            _ => None,
        })
        .collect()
}

#[test]
fn a_mission_is_stored_announced_then_published() {
    let mut g = Gateway::new(tiny(), Vec::new());
    let (view, eff) = g.submit(&req("Go to the kitchen", None), 10).unwrap();
    assert_eq!(view.state, MissionState::Allocating);
    assert_eq!(view.tasks.len(), 1);
    assert!(matches!(eff[0], Effect::Persist(_)));
    assert!(matches!(eff[1], Effect::Announce { ref tasks, .. } if tasks.len() == 1));
    let evs = events(&eff);
    assert_eq!(evs[0].kind, MissionEventKind::Accepted);
    assert_eq!(evs[0].seq, 1);
    assert!(evs.windows(2).all(|w| w[1].seq == w[0].seq + 1));
    assert_eq!(g.reannounce().0.len(), 1);
    assert!(view.tasks[0].estimate_s > 0.0);
}

#[test]
fn the_same_request_id_gives_the_same_mission() {
    let mut g = Gateway::new(tiny(), Vec::new());
    let (a, _) = g.submit(&req("Go to the kitchen", Some("r1")), 1).unwrap();
    let (b, eff) = g.submit(&req("Go to the kitchen", Some("r1")), 2).unwrap();
    assert_eq!(a.id, b.id);
    assert!(eff.is_empty());
    let (c, _) = g.submit(&req("Go to the kitchen", Some("r2")), 3).unwrap();
    assert_ne!(a.id, c.id);
    assert_eq!(g.list().missions.len(), 2);
    // And after a restart from the stored records.
    let records: Vec<MissionRecord> = g.missions.values().cloned().collect();
    let mut g2 = Gateway::new(tiny(), records);
    let (d, _) = g2.submit(&req("Go to the kitchen", Some("r1")), 4).unwrap();
    assert_eq!(d.id, a.id);
}

#[test]
fn the_constitutional_check_refuses_harm_and_stamps_the_verdict() {
    let mut g = Gateway::new(tiny(), Vec::new());
    for harmful in ["Drive into the wall", "Push the person out of the aisle"] {
        let e = g.submit(&req(harmful, None), 1).unwrap_err();
        assert_eq!(e.error, "refused", "{harmful}: {}", e.message);
        assert!(e.message.contains("harm prevention"), "{}", e.message);
    }
    assert!(g.list().missions.is_empty(), "nothing refused is stored");
    let (v, _) = g.submit(&req("Go to the kitchen", None), 2).unwrap();
    let verdict = v.verdict.expect("a verdict");
    assert_eq!(verdict.verdict, Verdict::Approve);
    assert!(verdict.violated.is_empty());
}

#[test]
fn unknown_words_get_an_error_reply() {
    let mut g = Gateway::new(tiny(), Vec::new());
    let e = g.submit(&req("Go to the kitchn", None), 1).unwrap_err();
    assert_eq!(e.error, "unknown_word");
    assert!(e.message.contains("kitchn"), "{}", e.message);
    assert!(!e.hint.is_empty());
    assert!(g.list().missions.is_empty());
}

#[test]
fn commits_and_dones_complete_a_mission_and_failures_cancel_the_rest() {
    let mut g = Gateway::new(tiny(), Vec::new());
    let (v, _) = g.submit(&req("Go to the kitchen", None), 1).unwrap();
    let t = v.tasks[0].spec.id;
    let w = RobotId::new("worker-1".to_string()).unwrap();
    let c = commit_to(t, &w, 1);
    let ballot = c.ballot.clone();
    let eff = g.on_commit(&c, 2);
    assert_eq!(events(&eff)[0].kind, MissionEventKind::TaskAssigned);
    let d = TaskDone {
        v: PROTOCOL_VERSION,
        task: t,
        agent: w,
        ballot,
        success: true,
        detail: String::new(),
        handed_back: false,
    };
    let eff = g.on_done(&d, 3);
    assert!(events(&eff)
        .iter()
        .any(|e| e.state == MissionState::Completed && e.done == 1));
    assert!(!g.active());
    let (v, eff) = g.cancel(v.id, 4).unwrap();
    assert_eq!(v.state, MissionState::Completed);
    assert!(eff.is_empty());
    assert_eq!(
        g.cancel(MissionId::new_random(), 5).unwrap_err().error,
        "unknown_mission"
    );
}

/// Issue 11, sequence 6: the catch-up announces committed but
/// unfinished tasks again, not only pending ones (a fleet restarted
/// whole has forgotten them), with the done ones as done entries; and
/// a task table still showing a task of a cancelled mission open gets
/// the cancel sent again.
#[test]
fn the_catch_up_re_announces_committed_tasks_and_re_sends_lost_cancels() {
    let mut g = Gateway::new(warehouse(), Vec::new());
    let (v, _) = g
        .submit(&req("Go to the kitchen then go to the exit", None), 1)
        .unwrap();
    let (first, second) = (v.tasks[0].spec.id, v.tasks[1].spec.id);
    let w = RobotId::new("worker-1".to_string()).unwrap();
    let commit = |task: TaskId, round: u64| commit_to(task, &w, round);
    let ballot = commit(first, 1).ballot;
    g.on_commit(&commit(first, 1), 2);
    g.on_done(
        &TaskDone {
            v: PROTOCOL_VERSION,
            task: first,
            agent: w.clone(),
            ballot: ballot.clone(),
            success: true,
            detail: String::new(),
            handed_back: false,
        },
        3,
    );
    g.on_commit(&commit(second, 2), 4);
    let (tasks, done) = g.reannounce();
    assert_eq!(tasks.iter().map(|t| t.id).collect::<Vec<_>>(), vec![second]);
    assert_eq!(done.len(), 1);
    assert_eq!(done[0].spec.id, first);
    assert_eq!(done[0].state, TaskState::Done { agent: w.clone() });
    let msgs = announcements(&tasks, &done);
    assert!(msgs.iter().all(|m| m.validate().is_ok()));

    // Cancelled; one agent missed the cancel.
    let (_, eff) = g.cancel(v.id, 5).unwrap();
    assert!(eff
        .iter()
        .any(|e| matches!(e, Effect::Cancel { tasks, .. } if tasks == &vec![second])));
    let table = TaskTable {
        v: PROTOCOL_VERSION,
        agent: w.clone(),
        highest_round: 2,
        tasks: vec![TaskEntry {
            spec: v.tasks[1].spec.clone(),
            state: TaskState::Assigned {
                agent: w.clone(),
                ballot: Ballot {
                    round: 2,
                    ..ballot.clone()
                },
            },
            promised: None,
        }],
    };
    let eff = g.on_table(&table, 6);
    assert!(
        eff.iter()
            .any(|e| matches!(e, Effect::Cancel { tasks, .. } if tasks == &vec![second])),
        "{eff:?}"
    );
    assert!(g.reannounce().0.is_empty());
}

#[test]
fn a_place_behind_a_closed_door_is_refused_naming_the_door() {
    let mut g = Gateway::new(warehouse(), Vec::new());
    let text = "Pick up the red cup and place it outside";
    let e = g.submit(&req(text, None), 1).unwrap_err();
    assert_eq!(e.error, "unreachable", "{}", e.message);
    assert_eq!(e.message, "outside lies behind door-exit, which is closed");
    assert_eq!(
        e.hint,
        "open it first: \"Open door-exit and pick up the red cup and place it outside\""
    );
    assert!(g.list().missions.is_empty(), "nothing refused is stored");
    // The mission the hint suggests goes through.
    let fixed = e.hint.split('"').nth(1).unwrap();
    let (v, _) = g.submit(&req(fixed, None), 2).unwrap();
    let actions: Vec<Action> = v.tasks.iter().map(|t| t.spec.action).collect();
    assert_eq!(
        actions,
        [
            Action::Open,
            Action::LookFor,
            Action::PickUp,
            Action::Navigate,
            Action::Place
        ]
    );
}

#[test]
fn a_mission_that_opens_the_door_first_is_accepted() {
    let mut g = Gateway::new(warehouse(), Vec::new());
    let (v, _) = g
        .submit(&req("open door-exit and go outside", None), 1)
        .unwrap();
    assert_eq!(v.tasks.len(), 2);
    // Places inside are not the closed door's business.
    g.submit(
        &req("Pick up the red cup and place it on the table", None),
        2,
    )
    .unwrap();
}

#[test]
fn the_doors_as_the_world_reports_them_decide() {
    let mut g = Gateway::new(warehouse(), Vec::new());
    assert_eq!(
        g.submit(&req("go outside", None), 1).unwrap_err().error,
        "unreachable"
    );
    g.update_doors(&[door("door-exit", true), door("door-kitchen", true)]);
    g.submit(&req("go outside", None), 2).unwrap();
    g.update_doors(&[door("door-exit", false)]);
    let e = g.submit(&req("go outside", None), 3).unwrap_err();
    assert!(e.message.contains("door-exit"), "{}", e.message);
}

#[test]
fn a_door_a_mission_opened_lets_the_next_one_through() {
    let mut g = Gateway::new(warehouse(), Vec::new());
    let (v, _) = g.submit(&req("open door-exit", None), 1).unwrap();
    let w = RobotId::new("worker-1".to_string()).unwrap();
    let done = |task, success| TaskDone {
        v: PROTOCOL_VERSION,
        task,
        agent: w.clone(),
        ballot: Ballot {
            round: 1,
            proposer: RobotId::new("leader-1".to_string()).unwrap(),
        },
        success,
        detail: String::new(),
        handed_back: false,
    };
    // A failed attempt opens nothing.
    g.on_done(&done(v.tasks[0].spec.id, false), 2);
    assert!(g.submit(&req("go outside", None), 3).is_err());
    let (v, _) = g.submit(&req("open door-exit", None), 4).unwrap();
    g.on_done(&done(v.tasks[0].spec.id, true), 5);
    g.submit(&req("go outside", None), 6).unwrap();
}
