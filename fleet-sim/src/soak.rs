//! A seeded stream of random missions over a scenario's own words, for
//! soaks: every verb the planner knows (navigate, look_for, pick_up and
//! place, inspect, open a door by its id) over every object and location, drawn from the
//! run's seed. What is drawn may be impossible (a heavy crate, a place
//! behind a closed door): the gateway refuses it or the fleet fails it,
//! and the soak counts that as it is.

use crate::rng::SplitMix64;
use flotilla_protocol::scenario::Scenario;

/// One random mission for `scenario`.
pub fn random_mission(scenario: &Scenario, rng: &mut SplitMix64) -> String {
    let pick = |rng: &mut SplitMix64, n: usize| rng.below(n as u64) as usize;
    let locations: Vec<&str> = scenario.locations.iter().map(|l| l.name.as_str()).collect();
    let objects: Vec<&str> = scenario
        .objects
        .iter()
        .filter(|o| o.graspable)
        .map(|o| o.id.as_str())
        .collect();
    let loc = |rng: &mut SplitMix64| locations[pick(rng, locations.len())];
    let obj = |rng: &mut SplitMix64| objects[pick(rng, objects.len())];
    if locations.is_empty() {
        return "Inspect the room".into();
    }
    let kinds = if objects.is_empty() { 2 } else { 6 };
    match pick(rng, kinds) {
        0 => format!("Go to the {}", loc(rng)),
        1 => format!("Inspect the {}", loc(rng)),
        2 | 3 => format!("Pick up {} and place it at the {}", obj(rng), loc(rng)),
        4 => format!("Find {}", obj(rng)),
        _ if !scenario.doors.is_empty() => {
            let door = &scenario.doors[pick(rng, scenario.doors.len())].id;
            format!("Open {door} and go to the {}", loc(rng))
        }
        _ => format!("Go to the {}", loc(rng)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_repeats_per_seed_and_uses_every_verb() {
        let s = sim_world::scenario_file::load(
            &sim_world::scenario_file::shipped_dir().join("warehouse.json"),
        )
        .unwrap();
        let draw = |seed| {
            let mut r = SplitMix64::new(seed);
            (0..200)
                .map(|_| random_mission(&s, &mut r))
                .collect::<Vec<_>>()
        };
        assert_eq!(draw(3), draw(3));
        let all = draw(3).join("\n");
        for verb in ["Go to", "Inspect", "Pick up", "Find", "Open door-"] {
            assert!(all.contains(verb), "{verb} never drawn");
        }
    }
}
