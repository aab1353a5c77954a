//! Shared set-up of the simulation tests: the shipped warehouse and fleet.

#![allow(dead_code)]

use fleet_sim::net::LinkConfig;
use fleet_sim::{fleet, FleetSim, SimConfig};
use flotilla_agent::config::FleetConfig;
use flotilla_protocol::ids::RobotId;
use std::time::Duration;

/// The default warehouse with `agents` agents, seeded.
pub fn config(seed: u64, agents: Option<usize>) -> SimConfig {
    let scenario = sim_world::scenario_file::load(
        &sim_world::scenario_file::shipped_dir().join("warehouse.json"),
    )
    .expect("the shipped warehouse loads");
    let fleet = FleetConfig::load(None).expect("the default fleet loads");
    let (scenario, fleet) = match agents {
        Some(n) => fleet::scaled(&scenario, &fleet, n).expect("the warehouse scales"),
        None => (scenario, fleet),
    };
    SimConfig::new(scenario, fleet, seed)
}

/// A link that delays 40–440 µs (so it reorders), loses 2 % and
/// duplicates 2 %.
pub fn rough() -> LinkConfig {
    LinkConfig {
        delay: Duration::from_micros(40),
        jitter: Duration::from_micros(400),
        loss: 0.02,
        duplicate: 0.02,
    }
}

/// Runs until `at` and returns who executes a task then (the first one).
pub fn executor_at(sim: &mut FleetSim, at: Duration) -> RobotId {
    sim.run_until(at);
    let ex = sim.executors();
    assert!(!ex.is_empty(), "nobody executes anything at {at:?}");
    ex[0].0.clone()
}

/// Runs in half-second steps from `from` until a robot holds `object`
/// (by the world's state): that robot and the time (panics after 150 s).
pub fn holder_of(sim: &mut FleetSim, object: &str, from: f64) -> (RobotId, f64) {
    let mut t = from;
    loop {
        t += 0.5;
        assert!(t < 150.0, "nobody picked up {object}");
        sim.run_until(Duration::from_secs_f64(t));
        let w = sim.world().state();
        if let Some(r) = w
            .robots
            .iter()
            .find(|r| r.held.as_ref().map(|h| h.as_str()) == Some(object))
        {
            return (r.id.clone(), t);
        }
    }
}

/// Every agent of the default fleet (BRIEF.md's eight).
pub fn agents() -> Vec<RobotId> {
    FleetConfig::load(None)
        .expect("the default fleet loads")
        .agents
        .iter()
        .map(|a| a.id.clone())
        .collect()
}

pub fn rid(s: &str) -> RobotId {
    RobotId::new(s.to_string()).expect("valid id")
}

/// Navigation missions (the warehouse's grasps fail today: issue 10).
pub const NAV_MISSIONS: [&str; 3] = [
    "Go to the kitchen",
    "Go to the exit",
    "Inspect the inspection bay",
];
