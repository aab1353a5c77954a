//! Issue 11, sequences 1 and 2: a one-shot message (a commit, a Done)
//! lost on its way is repaired by anti-entropy — every agent advertises
//! its table's digest, and a peer whose digest stays different has its
//! table pulled and merged. Without it these runs strand their missions:
//! the proposer's replica holds a commit nobody else heard (the assignee
//! never executes, the task is never proposed again), or the executor's
//! replica holds a Done nobody else heard (its mission never goes on).
//! Judged from the world's record and the replicas at the end.

use crate::common;

use common::{config, NAV_MISSIONS};
use fleet_sim::fault::parse_schedule;
use fleet_sim::{FleetSim, Report};
use flotilla_protocol::mission::MissionState;
use std::time::Duration;

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}

/// The navigation missions with `faults`, run to the end and checked:
/// no violation, every mission completed, the replicas equal.
fn run(seed: u64, faults: &str) -> Report {
    let mut sim = FleetSim::new(config(seed, None)).expect("the simulation starts");
    for (k, m) in NAV_MISSIONS.iter().enumerate() {
        sim.mission_at(Duration::from_millis(500 + 100 * k as u64), m);
    }
    sim.schedule(parse_schedule(faults).expect("schedule"))
        .expect("schedule");
    sim.run_until_done(secs(90.0), secs(3.0));
    let r = sim.report();
    println!(
        "{}\nreplay: fleet-sim --seed {seed} --faults \"{faults}\" --trace",
        r.summary()
    );
    let v = r.violations();
    assert!(v.is_empty(), "violations:\n{}", v.join("\n"));
    for m in &r.missions {
        assert_eq!(m.state, MissionState::Completed, "{m:?}");
    }
    assert_eq!(r.tables_diverging.len(), 0);
    r
}

/// The first commit reaches nobody but its proposer (seven agents and the
/// gateway miss it): the others learn it from the proposer's table.
#[test]
fn a_commit_only_its_proposer_heard_is_learnt_and_carried_out() {
    let r = run(31, "0s drop commit all 8");
    assert_eq!(r.net.lost, 8, "exactly the commit's eight copies were lost");
    assert!(r.table_pulls > 0, "repaired by anti-entropy pulls");
}

/// The first completion reaches nobody but its executor: the others, and
/// the gateway, learn it from the executor's table.
#[test]
fn a_done_only_its_executor_heard_is_learnt_and_the_mission_goes_on() {
    let r = run(32, "0s drop done all 8");
    assert_eq!(r.net.lost, 8);
    assert!(r.table_pulls > 0);
}

/// Every agent's links lose 5 % of everything for the whole run (bids,
/// votes, commits, Done, states): the missions still complete and the
/// replicas agree at the end.
#[test]
fn five_percent_loss_on_every_link_loses_no_mission() {
    let events: Vec<String> = common::agents()
        .iter()
        .map(|a| format!("0s loss {a} 0.05"))
        .collect();
    let r = run(33, &events.join("; "));
    assert!(r.net.lost > 0);
}
