//! Two robots sent through the one-lane aisle of `tests/fixtures/one-aisle.json`
//! in opposite directions (the real agent cores on the simulated network):
//! both missions complete, and the world never shows two robots inside the
//! aisle at once (they go opposite ways: the aisle's direction lease keeps the
//! second robot at the mouth until the first is through). Fails without
//! the lease: both drive in and meet head-on, and one has to back out.

use fleet_sim::{FleetSim, SimConfig};
use flotilla_agent::config::FleetConfig;
use flotilla_protocol::mission::MissionState;
use flotilla_protocol::scenario::Scenario;
use std::time::Duration;

/// The aisle: x 8–16 between the two shelf blocks, y 4.3–5.6.
fn in_aisle(x: f32, y: f32) -> bool {
    (8.0..16.0).contains(&x) && (4.3..5.6).contains(&y)
}

#[test]
fn robots_sent_both_ways_through_a_one_lane_aisle_never_meet_in_it() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/one-aisle.json"
    ))
    .expect("the fixture is there");
    let scenario = Scenario::from_json(&text).expect("the fixture parses");
    let fleet = FleetConfig::load(None).expect("the default fleet loads");
    let mut sim = FleetSim::new(SimConfig::new(scenario, fleet, 1)).expect("the simulation starts");
    sim.mission_at(
        Duration::from_millis(1000),
        "Bring the red cup to the east station",
    );
    sim.mission_at(
        Duration::from_millis(2000),
        "Bring the blue cup to the west station",
    );
    let mut t = Duration::ZERO;
    let mut met = Vec::new();
    let mut both_ways_seen = [false, false];
    while t < Duration::from_secs(150) && (t < Duration::from_secs(3) || sim.missions_open()) {
        t += Duration::from_millis(100);
        sim.run_until(t);
        let w = sim.world().state();
        let inside: Vec<(f32, f32)> = w
            .robots
            .iter()
            .filter(|r| in_aisle(r.pose.x, r.pose.y))
            .map(|r| {
                (
                    r.pose.x,
                    r.twist.vx * r.pose.yaw.cos() - r.twist.vy * r.pose.yaw.sin(),
                )
            })
            .collect();
        for (_, vx) in &inside {
            if vx.abs() > 0.05 {
                both_ways_seen[usize::from(*vx > 0.0)] = true;
            }
        }
        if inside.len() > 1 {
            met.push(format!("{:.1} s: {inside:?}", w.sim_time));
        }
    }
    let r = sim.report();
    println!("{}", r.summary());
    let v = r.violations();
    assert!(v.is_empty(), "violations:\n{}", v.join("\n"));
    assert_eq!(r.missions.len(), 2, "{:?}", r.refused);
    for m in &r.missions {
        println!("{} {:?} {:?}", m.text, m.state, m.finished_s);
        assert_eq!(m.state, MissionState::Completed, "{m:?}");
    }
    assert_eq!(
        both_ways_seen,
        [true, true],
        "robots did not drive the aisle both ways: the test shows nothing"
    );
    assert!(
        met.is_empty(),
        "two robots in the aisle at once at {} of the 100 ms checks (first {:?})",
        met.len(),
        met.first()
    );
}
