//! Every object of the default warehouse can be picked from where it lies
//! and placed (issue 10, item 1), on the simulated fleet: object i goes to
//! location i (mod the number of locations), so every object and every
//! destination is tried once. Judged from the world (the checkers verify
//! each grasp and release); a mission the fleet cannot do must be refused
//! up front (too heavy; a place behind a closed door) or fail saying why —
//! never stall.

use crate::common;

use common::config;
use fleet_sim::FleetSim;
use flotilla_protocol::mission::MissionState;
use std::time::Duration;

#[test]
fn every_object_is_picked_and_placed_or_refused_with_the_reason() {
    let cfg = config(31, None);
    let objects: Vec<String> = cfg
        .scenario
        .objects
        .iter()
        .map(|o| o.id.to_string())
        .collect();
    let locations: Vec<String> = cfg
        .scenario
        .locations
        .iter()
        .map(|l| l.name.to_string())
        .collect();
    let mut outcomes = Vec::new();
    for (i, o) in objects.iter().enumerate() {
        let l = &locations[i % locations.len()];
        let text = format!("Pick up {o} and place it at the {l}");
        let mut sim = FleetSim::new(config(31 + i as u64, None)).expect("the simulation starts");
        sim.mission_at(Duration::from_millis(500), &text);
        sim.run_until_done(Duration::from_secs(300), Duration::from_secs(1));
        let r = sim.report();
        let v = r.violations();
        assert!(v.is_empty(), "{text}: {v:?}");
        let outcome = match (r.missions.first(), r.refused.first()) {
            (Some(m), _) => format!(
                "{}{}",
                m.state,
                m.reason
                    .as_deref()
                    .map(|w| format!(" ({w})"))
                    .unwrap_or_default()
            ),
            (None, Some((_, why))) => format!("refused ({why})"),
            (None, None) => "nothing".into(),
        };
        println!("--- {text}: {outcome}");
        match r.missions.first() {
            Some(m) if m.state == MissionState::Completed => {
                assert!(
                    r.record.grasps.iter().any(|(_, _, g)| g.as_str() == o),
                    "{text}: no grasp"
                );
            }
            Some(m) => {
                assert_eq!(m.state, MissionState::Failed, "{text}: stalled ({outcome})");
                assert!(
                    m.reason.as_deref().is_some_and(|w| w.contains("door")),
                    "{text}: failed for a reason other than a closed door: {outcome}"
                );
            }
            None => assert!(
                r.refused
                    .first()
                    .is_some_and(|(_, why)| why.contains("kg") || why.contains("door")),
                "{text}: {outcome}"
            ),
        }
        outcomes.push(outcome);
    }
    let done = outcomes
        .iter()
        .filter(|o| o.starts_with("completed"))
        .count();
    println!("{done} of {} completed", outcomes.len());
    assert!(done >= objects.len() - 2, "{outcomes:#?}");
}
