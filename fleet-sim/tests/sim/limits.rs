//! A modified mission's caps are held by the robots that execute it
//! (issue 14: the verdict's modifications travel typed in every task,
//! `TaskSpec::limits`, and the agent's gate holds them on every command).
//! In the warehouse, "go to shelf c but watch out for human-1" is modified
//! with a 0.5 m/s speed cap; the world's own record of the executing
//! robot's speed stays under it, while the same trip asked plainly, same
//! seed, drives faster (so the test can fail).

use fleet_sim::{FleetSim, SimConfig};
use flotilla_agent::config::FleetConfig;
use flotilla_protocol::mission::MissionState;
use flotilla_protocol::verdict::{Modification, Verdict};
use std::time::Duration;

/// Runs `text` alone; the executing robots' highest speed in the world's
/// record, and the mission's final view.
fn run(text: &str) -> (f32, flotilla_protocol::mission::MissionView) {
    let scenario = sim_world::scenario_file::load(
        &sim_world::scenario_file::shipped_dir().join("warehouse.json"),
    )
    .expect("the shipped warehouse loads");
    let fleet = FleetConfig::load(None).expect("the default fleet loads");
    let mut sim = FleetSim::new(SimConfig::new(scenario, fleet, 3)).expect("the simulation starts");
    sim.mission_at(Duration::from_millis(1000), text);
    let mut t = Duration::ZERO;
    let mut fastest = 0.0f32;
    while t < Duration::from_secs(120) && (t < Duration::from_secs(3) || sim.missions_open()) {
        t += Duration::from_millis(50);
        sim.run_until(t);
        let executing: Vec<_> = sim.executors().into_iter().map(|(r, _)| r).collect();
        for r in &sim.world().state().robots {
            if executing.contains(&r.id) {
                fastest = fastest.max(r.twist.vx.hypot(r.twist.vy));
            }
        }
    }
    let list = sim.gateway().list();
    let id = list.missions.first().expect("the mission was accepted").id;
    let view = sim
        .gateway()
        .record(&id)
        .expect("the gateway keeps it")
        .view
        .clone();
    (fastest, view)
}

#[test]
fn a_speed_cap_of_the_verdict_holds_on_the_robot_that_executes_the_mission() {
    let (plain, view) = run("Go to shelf c");
    assert_eq!(view.state, MissionState::Completed, "{view:?}");
    assert!(plain > 0.7, "the plain trip drove at most {plain:.2} m/s");

    let (capped, view) = run("go to shelf c but watch out for human-1");
    assert_eq!(view.state, MissionState::Completed, "{view:?}");
    let verdict = view.verdict.as_ref().expect("a verdict");
    assert_eq!(verdict.verdict, Verdict::Modify, "{verdict:?}");
    let cap = verdict
        .modifications
        .iter()
        .find_map(|m| match m {
            Modification::SpeedCap { mps } => Some(*mps as f32),
            _ => None,
        })
        .expect("a speed cap");
    for t in &view.tasks {
        assert_eq!(t.spec.limits.max_speed_mps, Some(cap), "{:?}", t.spec);
    }
    // The world integrates the command it was given; a little slack for
    // the physics step.
    assert!(
        capped <= cap + 0.02,
        "the executing robot drove {capped:.2} m/s under a {cap} m/s cap"
    );
}
