//! A robot that cannot act while it holds the mission's object keeps its
//! task (nobody else could go on with the object) and the mission shows
//! **blocked**, naming the robot and the command that unblocks it; the
//! release lets the same robot finish. Judged from the gateway's view and
//! the world's record.

use crate::common;

use fleet_sim::fault::{Fault, FaultEvent};
use fleet_sim::FleetSim;
use flotilla_protocol::mission::MissionState;
use std::time::Duration;

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}

#[test]
fn a_latched_robot_holding_the_object_blocks_its_mission_until_released() {
    let mut sim = FleetSim::new(common::config(1, None)).expect("the fleet starts");
    sim.mission_at(secs(1.0), "Pick up the red cup and place it on the table");
    let (holder, t) = common::holder_of(&mut sim, "cup-red", 1.0);
    // A person walks into it: a contact over 50 N latches its stop.
    sim.schedule(vec![FaultEvent {
        at: secs(t + 0.1),
        fault: Fault::Bump(holder.clone()),
    }])
    .expect("a known robot");
    sim.run_until(secs(t + 3.0));
    let list = sim.gateway().list();
    let m = list.missions.first().expect("the mission");
    assert_eq!(m.state, MissionState::Blocked, "{m:?}");
    let b = m.blocked.as_ref().expect("the block is named");
    assert_eq!(b.robot, holder);
    assert!(
        b.unblock.contains(&format!("flotilla release {holder}")),
        "{}",
        b.unblock
    );
    assert!(b.why.contains("cup-red"), "{}", b.why);
    // Still blocked a while later: nobody else takes the object.
    sim.run_until(secs(t + 20.0));
    assert_eq!(
        sim.gateway().list().missions[0].state,
        MissionState::Blocked
    );
    // The operator releases it: the same robot goes on and finishes.
    sim.schedule(vec![FaultEvent {
        at: secs(t + 20.5),
        fault: Fault::Release(holder.clone()),
    }])
    .expect("a known robot");
    sim.run_until_done(secs(t + 200.0), secs(3.0));
    let report = sim.report();
    let m = &report.missions[0];
    assert_eq!(m.state, MissionState::Completed, "{m:?}");
    assert!(
        report.record.releases.iter().any(|r| r.1 == holder),
        "the world saw no release by {holder}"
    );
}
