//! Two missions that move one object, sent together: the second mission's
//! pick-up waits while the first robot carries it (it does not fail three
//! times against "held by"), then picks it from where the first put it.
//! Judged from the world's record of grasps and releases.

use crate::common;

use common::config;
use fleet_sim::FleetSim;
use flotilla_protocol::mission::MissionState;
use std::time::Duration;

#[test]
fn two_missions_moving_one_object_both_complete_one_after_the_other() {
    let mut sim = FleetSim::new(config(7, None)).expect("the simulation starts");
    sim.mission_at(
        Duration::from_millis(500),
        "Pick up cup-red and place it at the table",
    );
    sim.mission_at(
        Duration::from_millis(600),
        "Pick up cup-red and place it at the packing station",
    );
    sim.run_until_done(Duration::from_secs(400), Duration::from_secs(1));
    let r = sim.report();
    println!("{}", r.summary());
    let v = r.violations();
    assert!(v.is_empty(), "violations:\n{}", v.join("\n"));
    assert_eq!(r.missions.len(), 2, "{:?}", r.refused);
    for m in &r.missions {
        assert_eq!(m.state, MissionState::Completed, "{m:?}");
    }
    let grasps: Vec<_> = r
        .record
        .grasps
        .iter()
        .filter(|g| g.2.as_str() == "cup-red")
        .collect();
    let releases: Vec<_> = r
        .record
        .releases
        .iter()
        .filter(|g| g.2.as_str() == "cup-red")
        .collect();
    assert_eq!(grasps.len(), 2, "{grasps:?}");
    assert_eq!(releases.len(), 2, "{releases:?}");
    assert!(
        releases[0].0 <= grasps[1].0,
        "the second grasp waited for the first release: {grasps:?} {releases:?}"
    );
}
