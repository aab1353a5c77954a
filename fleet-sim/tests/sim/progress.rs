//! Issue 11, sequence 4: an alive agent that cannot act does not keep its
//! task forever. Its assignment is a lease renewed by progress toward the
//! task's goal: a robot whose drive jammed (it sees, talks and thinks, the
//! world ignores its wheels) gives the task back after
//! `PROGRESS_LEASE_S` and another robot does it. One holding the mission's
//! object keeps its task and the mission shows **blocked**, naming it.
//! Judged from the world's record (who reached where) and the gateway's
//! view.

use crate::common;

use fleet_sim::fault::{Fault, FaultEvent};
use fleet_sim::FleetSim;
use flotilla_agent::execution::PROGRESS_LEASE_S;
use flotilla_protocol::mission::MissionState;
use std::time::Duration;

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}

#[test]
fn a_jammed_robot_gives_its_task_back_and_another_robot_does_it() {
    let mut sim = FleetSim::new(common::config(41, None)).expect("the fleet starts");
    sim.mission_at(secs(1.0), "Go to the exit");
    let jammed = common::executor_at(&mut sim, secs(3.0));
    sim.schedule(vec![FaultEvent {
        at: secs(3.1),
        fault: Fault::Jam(jammed.clone()),
    }])
    .expect("a known robot");
    sim.run_until_done(secs(3.0 + PROGRESS_LEASE_S + 120.0), secs(3.0));
    let report = sim.report();
    let m = &report.missions[0];
    assert_eq!(m.state, MissionState::Completed, "{m:?}");
    let reached: Vec<_> = report
        .record
        .at_goal
        .iter()
        .filter(|(_, at)| at.contains_key("exit"))
        .map(|(r, _)| r.clone())
        .collect();
    assert!(
        !reached.is_empty() && !reached.contains(&jammed),
        "the exit was reached by {reached:?}, the jammed robot is {jammed}"
    );
    let list = sim.gateway().list();
    let record = sim
        .gateway()
        .record(&list.missions[0].id)
        .expect("the mission's record");
    let tries: Vec<&String> = record
        .view
        .tasks
        .iter()
        .flat_map(|t| t.attempts.iter())
        .collect();
    assert!(
        tries
            .iter()
            .any(|a| a.starts_with(jammed.as_str()) && a.contains("no progress")),
        "the hand-back names the jammed robot and why: {tries:?}"
    );
    assert!(report.violations().is_empty(), "{:?}", report.violations());
}

#[test]
fn a_jammed_robot_holding_the_object_blocks_its_mission_and_goes_on_when_freed() {
    let mut sim = FleetSim::new(common::config(42, None)).expect("the fleet starts");
    // From the table in the kitchen across the warehouse.
    sim.mission_at(
        secs(1.0),
        "Pick up the red cup and place it at the packing station",
    );
    let (holder, t) = common::holder_of(&mut sim, "cup-red", 1.0);
    sim.schedule(vec![FaultEvent {
        at: secs(t + 0.1),
        fault: Fault::Jam(holder.clone()),
    }])
    .expect("a known robot");
    // Not judged before the lease runs out: the carry is not handed back.
    sim.run_until(secs(t + PROGRESS_LEASE_S - 10.0));
    let m = &sim.gateway().list().missions[0];
    assert_eq!(m.state, MissionState::Executing, "{m:?}");
    sim.run_until(secs(t + PROGRESS_LEASE_S + 10.0));
    let m = sim.gateway().list().missions[0].clone();
    assert_eq!(m.state, MissionState::Blocked, "{m:?}");
    let b = m.blocked.as_ref().expect("the block is named");
    assert_eq!(b.robot, holder);
    assert!(b.why.contains("no progress"), "{}", b.why);
    assert!(b.why.contains("cup-red"), "{}", b.why);
    // Freed, the same robot goes on and finishes.
    sim.schedule(vec![FaultEvent {
        at: secs(t + PROGRESS_LEASE_S + 15.0),
        fault: Fault::Unjam(holder.clone()),
    }])
    .expect("a known robot");
    sim.run_until_done(secs(t + PROGRESS_LEASE_S + 200.0), secs(3.0));
    let report = sim.report();
    let m = &report.missions[0];
    assert_eq!(m.state, MissionState::Completed, "{m:?}");
    assert!(
        report
            .record
            .releases
            .iter()
            .any(|r| r.1 == holder && r.2.as_str() == "cup-red"),
        "the world saw {holder} put the cup down"
    );
    assert!(report.violations().is_empty(), "{:?}", report.violations());
}
