//! Can the fleet get there at all? The gateway's check, before it accepts
//! a mission, that every place the plan sends a robot to can be reached
//! from where the fleet's robots are, with the doors as they are — so that
//! "place it outside" behind a closed door is refused at once, naming the
//! door, instead of failing minutes later with a cup already picked up.
//!
//! "Reached" means what it means to the agents when they give up on a task
//! ("no live agent … can reach …"): a path on the same occupancy grid
//! ([`world_mirror::grid`], the widest robot's inflation, the closed doors
//! blocking) from a robot to the point it would drive to: the place itself,
//! or for an object (look for, pick up) a free point of the ring at grasp
//! distance around it, for a door (open, close) one 0.9 m from its centre.
//! The doors a plan opens or closes count from the step after.

use crate::lifecycle::site_of;
use flotilla_mission::parser::Step;
use flotilla_protocol::alloc::Action;
use flotilla_protocol::scenario::Scenario;
use std::collections::BTreeSet;
use world_mirror::grid::{approach_ring, Grid, Reach};

/// How far from a door's centre a robot stands to open or close it (m),
/// as the agents' controllers do.
pub const DOOR_APPROACH_M: f32 = 0.9;
/// The share of its reach beyond its radius at which a robot stands from
/// an object to take or look at it, as the agents' bids measure.
pub const GRASP_REACH_SHARE: f32 = 0.6;
/// Grids kept for the door sets last asked about.
const CACHED_GRIDS: usize = 8;

/// A step of a plan no robot can get to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unreachable {
    /// Index of the step in the plan.
    pub step: usize,
    /// The place, object or door it goes to (`outside`, `cup-red`).
    pub place: String,
    /// The closed doors in the way: each one alone opens the way (any of
    /// them will do) when `all_needed` is false; else all of them together
    /// do. Empty when opening doors would not help.
    pub doors: Vec<String>,
    /// True when no single door is enough: all of `doors` must open.
    pub all_needed: bool,
}

/// The reachability check of one scenario: its robots' start poses, the
/// widest robot's grid per set of closed doors (a few kept).
pub struct Reachability {
    radius: f32,
    grasp: Vec<f32>,
    starts: Vec<[f32; 2]>,
    grids: Vec<(BTreeSet<String>, Grid, Reach)>,
}

impl Reachability {
    /// The check for `scenario`, from its robots' start poses.
    pub fn new(scenario: &Scenario) -> Reachability {
        let radius = scenario
            .robots
            .iter()
            .map(|r| r.radius)
            .fold(0.0f32, f32::max);
        let mut grasp: Vec<f32> = scenario
            .robots
            .iter()
            .map(|r| r.radius + r.reach * GRASP_REACH_SHARE)
            .collect();
        grasp.sort_by(f32::total_cmp);
        grasp.dedup();
        Reachability {
            radius,
            grasp,
            starts: scenario
                .robots
                .iter()
                .map(|r| [r.pose[0], r.pose[1]])
                .collect(),
            grids: Vec::new(),
        }
    }

    /// The grid and what the robots reach on it with `closed` closed.
    fn grid(
        &mut self,
        scenario: &Scenario,
        closed: &BTreeSet<String>,
    ) -> &(BTreeSet<String>, Grid, Reach) {
        let at = match self.grids.iter().position(|(c, _, _)| c == closed) {
            Some(i) => i,
            None => {
                if self.grids.len() >= CACHED_GRIDS {
                    self.grids.remove(0);
                }
                let refs: Vec<&str> = closed.iter().map(String::as_str).collect();
                let grid = Grid::new(scenario, self.radius, &refs);
                let reach = grid.reach_from(&self.starts);
                self.grids.push((closed.clone(), grid, reach));
                self.grids.len() - 1
            }
        };
        &self.grids[at]
    }

    /// True when a robot can get to do `step` with `closed` closed (or
    /// when the step has no site the scenario knows: not this check's
    /// business).
    fn reaches(&mut self, scenario: &Scenario, closed: &BTreeSet<String>, step: &Step) -> bool {
        let Some(site) = site_of(
            step.action,
            step.target.as_deref(),
            step.destination.as_deref(),
            scenario,
        ) else {
            return true;
        };
        let site = [site[0] as f32, site[1] as f32];
        let rings: Vec<f32> = match step.action {
            Action::LookFor | Action::PickUp => self.grasp.clone(),
            Action::Open | Action::Close => vec![DOOR_APPROACH_M],
            Action::Navigate
            | Action::Inspect
            | Action::Place
            | Action::Charge
            | Action::Return => Vec::new(),
        };
        let (_, grid, reach) = self.grid(scenario, closed);
        if rings.is_empty() {
            return grid.reaches(reach, site);
        }
        rings
            .iter()
            .any(|r| approach_ring(site, *r).any(|p| grid.is_free(p) && grid.reaches(reach, p)))
    }

    /// The first step of `steps` no robot can get to, from where the
    /// robots are with the doors of `scenario` as they are, the doors the
    /// plan opens or closes counting from the step after; and which closed
    /// doors are in its way.
    pub fn check(&mut self, scenario: &Scenario, steps: &[Step]) -> Result<(), Unreachable> {
        let mut closed: BTreeSet<String> = scenario
            .doors
            .iter()
            .filter(|d| !d.open)
            .map(|d| d.id.as_str().to_string())
            .collect();
        for (i, step) in steps.iter().enumerate() {
            if !self.reaches(scenario, &closed, step) {
                return Err(self.why(scenario, &closed, i, step));
            }
            if let Some(door) = step.target.as_ref() {
                match step.action {
                    Action::Open => {
                        closed.remove(door);
                    }
                    Action::Close => {
                        closed.insert(door.clone());
                    }
                    _ => {}
                }
            }
        }
        Ok(())
    }

    /// Which closed doors keep `step` out of reach.
    fn why(
        &mut self,
        scenario: &Scenario,
        closed: &BTreeSet<String>,
        i: usize,
        step: &Step,
    ) -> Unreachable {
        let place = match step.action {
            Action::Place => step.destination.as_ref().or(step.target.as_ref()).cloned(),
            Action::Charge | Action::Return => Some(scenario.battery.dock.as_str().to_string()),
            _ => step.target.clone(),
        }
        .unwrap_or_else(|| "the place".to_string());
        let mut doors = Vec::new();
        for d in closed {
            let mut fewer = closed.clone();
            fewer.remove(d);
            if self.reaches(scenario, &fewer, step) {
                doors.push(d.clone());
            }
        }
        let mut all_needed = false;
        if doors.is_empty() && self.reaches(scenario, &BTreeSet::new(), step) {
            doors = closed.iter().cloned().collect();
            all_needed = true;
        }
        Unreachable {
            step: i,
            place,
            doors,
            all_needed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flotilla_mission::parser::parse;
    use flotilla_mission::vocab::Vocabulary;

    fn warehouse() -> Scenario {
        crate::testkit::shipped("warehouse")
    }

    fn check(s: &Scenario, text: &str) -> Result<(), Unreachable> {
        let plan = parse(text, &Vocabulary::from_scenario(s)).unwrap();
        Reachability::new(s).check(s, &plan.steps)
    }

    #[test]
    fn the_closed_exit_is_named_for_the_step_that_goes_outside() {
        let s = warehouse();
        let e = check(&s, "pick up the red cup and place it outside").unwrap_err();
        assert_eq!(e.place, "outside");
        // look_for, pick_up, navigate outside, place: the pick-up is fine,
        // the way out is not.
        assert_eq!(e.step, 2, "the pick-up is fine, the way out is not");
        assert_eq!(e.doors, vec!["door-exit".to_string()]);
        assert!(!e.all_needed);
    }

    #[test]
    fn every_inside_place_object_and_door_is_reached() {
        let s = warehouse();
        for text in [
            "go to the kitchen",
            "go to the exit",
            "pick up the red cup and place it on the table",
            "open door-exit",
            "close door-kitchen",
            "inspect the inspection bay",
            "charge",
        ] {
            assert_eq!(check(&s, text), Ok(()), "{text}");
        }
    }

    #[test]
    fn a_door_the_plan_opens_or_closes_counts_from_the_next_step() {
        let s = warehouse();
        assert_eq!(check(&s, "open door-exit and go outside"), Ok(()));
        let e = check(&s, "open door-exit, close door-exit and go outside").unwrap_err();
        assert_eq!((e.step, e.doors), (2, vec!["door-exit".to_string()]));
        let e = check(&s, "Open door-kitchen and go to the outside").unwrap_err();
        assert_eq!((e.step, e.doors), (1, vec!["door-exit".to_string()]));
    }

    #[test]
    fn in_the_shipped_scenarios_only_the_closed_exit_keeps_robots_out() {
        for name in ["tiny", "warehouse"] {
            let path = format!(
                "{}/../sim-world/scenarios/{name}.json",
                env!("CARGO_MANIFEST_DIR")
            );
            let mut s = Scenario::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
            let mut texts: Vec<String> = s
                .locations
                .iter()
                .map(|l| format!("go to the {}", l.name))
                .collect();
            texts.extend(
                s.objects
                    .iter()
                    .filter(|o| o.graspable)
                    .map(|o| format!("pick up {}", o.id)),
            );
            texts.extend(s.doors.iter().map(|d| format!("open {}", d.id)));
            let refused: Vec<(&String, Unreachable)> = texts
                .iter()
                .filter_map(|t| check(&s, t).err().map(|e| (t, e)))
                .collect();
            assert_eq!(refused.len(), 1, "{name}: {refused:?}");
            assert_eq!(refused[0].0, "go to the outside", "{name}");
            assert_eq!(refused[0].1.doors, vec!["door-exit".to_string()]);
            for d in &mut s.doors {
                d.open = true;
            }
            for text in &texts {
                assert_eq!(check(&s, text), Ok(()), "{name}, doors open: {text}");
            }
        }
    }

    #[test]
    fn an_open_door_in_the_scenario_opens_the_way() {
        let mut s = warehouse();
        for d in &mut s.doors {
            d.open = true;
        }
        assert_eq!(check(&s, "go outside"), Ok(()));
    }
}
