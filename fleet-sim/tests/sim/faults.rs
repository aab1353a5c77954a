//! Faults on the simulated fleet, judged from the world's record: a killed,
//! frozen or cut-off executor's task is done by another robot, the robot
//! that lost sight stops, nobody executes a task twice at once, every
//! success is borne out by the world, and the replicas agree at the end.
//! Each test prints the command that replays it with a trace.

use crate::common;

use common::{config, executor_at, NAV_MISSIONS};
use fleet_sim::fault::{Fault, FaultEvent, Peer};
use fleet_sim::{FleetSim, Report};
use flotilla_protocol::mission::MissionState;
use std::time::Duration;

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}

fn with_missions(seed: u64, agents: Option<usize>) -> FleetSim {
    let mut sim = FleetSim::new(config(seed, agents)).expect("the simulation starts");
    for (k, m) in NAV_MISSIONS.iter().enumerate() {
        sim.mission_at(Duration::from_millis(500 + 100 * k as u64), m);
    }
    sim
}

fn finish(mut sim: FleetSim, replay: &str) -> Report {
    sim.run_until_done(secs(120.0), secs(3.0));
    let r = sim.report();
    println!("{}\nreplay: fleet-sim {replay} --trace", r.summary());
    let v = r.violations();
    assert!(v.is_empty(), "violations:\n{}", v.join("\n"));
    for m in &r.missions {
        assert_eq!(m.state, MissionState::Completed, "{m:?}");
    }
    r
}

fn at(s: f64, fault: Fault) -> FaultEvent {
    FaultEvent { at: secs(s), fault }
}

#[test]
fn a_killed_executor_s_task_is_done_by_another_robot() {
    let mut sim = with_missions(21, None);
    let victim = executor_at(&mut sim, secs(3.0));
    println!("--- kill -9 {victim} at 3 s");
    sim.schedule(vec![
        at(3.0, Fault::Kill(victim.clone())),
        at(
            10.0,
            Fault::Restart {
                agent: victim.clone(),
                memory: false,
            },
        ),
    ])
    .expect("schedule");
    sim.run_until(secs(3.1));
    let now: Vec<_> = sim.executors().into_iter().map(|(r, _)| r).collect();
    assert!(!now.contains(&victim), "a killed agent still executes");
    let r = finish(
        sim,
        &format!("--seed 21 --faults \"3s kill {victim}; 10s restart {victim}\""),
    );
    assert!(r.record.verified_claims >= 3);
}

#[test]
fn a_frozen_executor_is_replaced_and_does_not_resume_its_task() {
    let mut sim = with_missions(22, None);
    let victim = executor_at(&mut sim, secs(3.0));
    println!("--- SIGSTOP {victim} for 2 s (over the 750 ms detection)");
    sim.schedule(vec![at(
        3.0,
        Fault::Freeze {
            agent: victim.clone(),
            pause: secs(2.0),
        },
    )])
    .expect("schedule");
    sim.run_until(secs(5.5));
    let r = finish(
        sim,
        &format!("--seed 22 --faults \"3s freeze {victim} 2s\""),
    );
    assert!(r.record.double_executions.is_empty());
}

#[test]
fn an_isolated_executor_stops_within_half_a_second_and_rejoins_as_a_follower() {
    let mut sim = with_missions(23, None);
    let victim = executor_at(&mut sim, secs(3.0));
    println!("--- isolate {victim} at 3 s, rejoin at 6 s");
    sim.schedule(vec![
        at(3.0, Fault::Isolate(victim.clone())),
        at(6.0, Fault::Rejoin(victim.clone())),
    ])
    .expect("schedule");
    sim.run_until(secs(3.5));
    let speed = sim
        .world()
        .state()
        .robot(&victim)
        .map(|r| r.twist.speed())
        .expect("the robot exists");
    assert!(
        speed < 0.02,
        "{victim} still moves at {speed} m/s 0.5 s after the cut"
    );
    let r = finish(
        sim,
        &format!("--seed 23 --faults \"3s isolate {victim}; 6s rejoin {victim}\""),
    );
    assert_eq!(r.tables_compared, 8);
}

#[test]
fn a_cut_between_two_peers_and_lossy_links_lose_no_mission() {
    let mut cfg = config(24, None);
    cfg.link.loss = 0.01;
    let mut sim = FleetSim::new(cfg).expect("the simulation starts");
    for (k, m) in NAV_MISSIONS.iter().enumerate() {
        sim.mission_at(Duration::from_millis(500 + 100 * k as u64), m);
    }
    sim.schedule(vec![
        at(
            2.0,
            Fault::Cut(
                Peer::Agent(common::rid("leader-1")),
                Peer::Agent(common::rid("worker-2")),
            ),
        ),
        at(
            3.5,
            Fault::Heal(
                Peer::Agent(common::rid("leader-1")),
                Peer::Agent(common::rid("worker-2")),
            ),
        ),
    ])
    .expect("schedule");
    finish(sim, "--seed 24 --loss 0.01 --faults \"2s cut leader-1 worker-2; 3500ms heal leader-1 worker-2\"");
}

#[test]
fn a_fleet_of_32_runs_the_same_missions_without_a_violation() {
    let sim = with_missions(25, Some(32));
    let r = finish(sim, "--seed 25 --agents 32");
    assert_eq!(r.agents, 32);
}

#[test]
fn a_latched_executor_hands_its_task_back_and_another_robot_does_it() {
    let mut sim = with_missions(26, None);
    let victim = executor_at(&mut sim, secs(3.0));
    println!("--- a person bumps {victim} at 3 s (its stop latches until an operator comes)");
    sim.schedule(vec![at(3.0, Fault::Bump(victim.clone()))])
        .expect("schedule");
    sim.run_until(secs(3.2));
    assert!(
        sim.core(&victim).and_then(|c| c.latched()).is_some(),
        "{victim} did not latch"
    );
    assert!(
        sim.executors().iter().all(|(r, _)| r != &victim),
        "a latched robot still holds its task"
    );
    finish(sim, &format!("--seed 26 --faults \"3s bump {victim}\""));
}

#[test]
fn a_step_nobody_can_do_fails_its_mission_after_three_tries_saying_what_was_tried() {
    let mut cfg = config(27, None);
    // The red cup on a 1.8 m shelf: above every gripper.
    let cup = cfg
        .scenario
        .objects
        .iter_mut()
        .find(|o| o.id.as_str() == "cup-red")
        .expect("the warehouse has a red cup");
    cup.surface = 1.8;
    let mut sim = FleetSim::new(cfg).expect("the simulation starts");
    sim.mission_at(secs(0.5), "Pick up the red cup");
    sim.run_until_done(secs(400.0), secs(1.0));
    let r = sim.report();
    println!("{}", r.summary());
    let m = &r.missions[0];
    assert_eq!(m.state, MissionState::Failed, "{m:?}");
    let why = m.reason.clone().unwrap_or_default();
    assert!(why.contains("after 3 tries"), "{why}");
    assert_eq!(why.matches("above the gripper").count(), 3, "{why}");
    let robots: std::collections::BTreeSet<&str> = why
        .split("; ")
        .filter_map(|t| {
            t.rsplit(": ")
                .nth(1)
                .and_then(|x| x.split_whitespace().last())
        })
        .collect();
    assert!(robots.len() >= 2, "the same robot tried every time: {why}");
    assert!(r.violations().is_empty(), "{:?}", r.violations());
}

/// Issue 11, sequence 6: the whole fleet killed at once while a robot
/// carries the red cup, and started again 2 s later with no memory. The
/// gateway's catch-up announces the committed but unfinished tasks again
/// (not only the pending ones) with the done ones and who did them, so
/// the new incarnations learn them, the carry step goes to the robot
/// still holding the cup, and every mission completes — nothing done
/// twice, every success borne out by the world.
#[test]
fn a_fleet_restarted_whole_mid_mission_finishes_its_missions() {
    let mut sim = with_missions(28, None);
    sim.mission_at(
        secs(0.5),
        "Pick up the red cup and place it at the packing station",
    );
    let mut t = 1.0;
    let holder = loop {
        sim.run_until(secs(t));
        let held = sim
            .world()
            .state()
            .objects
            .iter()
            .find(|o| o.id.as_str() == "cup-red")
            .and_then(|o| o.held_by.clone());
        if let Some(h) = held {
            break h;
        }
        t += 0.1;
        assert!(t < 90.0, "nobody picked up the red cup");
    };
    println!(
        "--- {holder} holds the red cup at {t:.1} s: the whole fleet is killed, then restarted"
    );
    let agents = common::agents();
    let t = (t * 10.0).round() / 10.0;
    let mut faults: Vec<FaultEvent> = agents
        .iter()
        .map(|a| at(t + 0.05, Fault::Kill(a.clone())))
        .collect();
    faults.extend(agents.iter().map(|a| {
        at(
            t + 2.1,
            Fault::Restart {
                agent: a.clone(),
                memory: false,
            },
        )
    }));
    let replay = fleet_sim::fault::format_schedule(&faults);
    sim.schedule(faults).expect("schedule");
    let r = finish(sim, &format!("--seed 28 --faults \"{replay}\""));
    assert_eq!(r.missions.len(), 4);
    assert!(
        r.record
            .releases
            .iter()
            .any(|(at, robot, ..)| *robot == holder && *at > t + 2.0),
        "{holder} did not put the cup down after the restart"
    );
}
