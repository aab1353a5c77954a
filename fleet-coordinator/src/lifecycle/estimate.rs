//! How long a mission's tasks will take, as the gateway estimates it for
//! the mission view: where each task happens ([`site_of`], the agents'
//! own mapping), travel from the site before it at [`ESTIMATE_SPEED`]
//! stretched by [`PATH_FACTOR`], plus the handling time of its kind.

use flotilla_protocol::alloc::{Action, TaskSpec};
use flotilla_protocol::scenario::Scenario;

/// Cruise speed the estimates assume (m/s), as the agents' bids do.
pub const ESTIMATE_SPEED: f64 = 0.8;
/// Paths are longer than straight lines; estimates stretch them by this.
pub const PATH_FACTOR: f64 = 1.3;

/// Where a task happens, if the scenario says.
pub fn task_site(spec: &TaskSpec, scenario: &Scenario) -> Option<[f64; 2]> {
    site_of(
        spec.action,
        spec.target.as_deref(),
        spec.destination.as_deref(),
        scenario,
    )
}

/// Where an `action` on `target` (to `destination`) happens, if the
/// scenario says: the location (navigate, inspect, place), the dock
/// (charge, return), the object (look for, pick up) or the door (open,
/// close). The same mapping as the agents' own.
pub fn site_of(
    action: Action,
    target: Option<&str>,
    destination: Option<&str>,
    scenario: &Scenario,
) -> Option<[f64; 2]> {
    let loc = |name: &str| {
        scenario
            .location(name)
            .map(|l| [f64::from(l.pose[0]), f64::from(l.pose[1])])
    };
    match action {
        Action::Navigate | Action::Inspect => loc(target?),
        Action::Charge | Action::Return => loc(scenario.battery.dock.as_str()),
        Action::Place => loc(destination.or(target)?),
        Action::LookFor | Action::PickUp => scenario
            .objects
            .iter()
            .find(|o| Some(o.id.as_str()) == target)
            .map(|o| [f64::from(o.position[0]), f64::from(o.position[1])]),
        Action::Open | Action::Close => scenario
            .doors
            .iter()
            .find(|d| Some(d.id.as_str()) == target)
            .map(|d| [f64::from(d.center[0]), f64::from(d.center[1])]),
    }
}

/// Time a task takes once started, besides travel (s).
pub fn handling_s(action: Action) -> f64 {
    match action {
        Action::Navigate | Action::Return => 0.0,
        Action::LookFor => 2.0,
        Action::PickUp | Action::Place => 3.0,
        Action::Open | Action::Close => 3.0,
        Action::Inspect => 8.0,
        Action::Charge => 60.0,
    }
}

/// Duration estimates for `tasks` (in order): travel from the site of the
/// task's first dependency (or the dock) at [`ESTIMATE_SPEED`], stretched by
/// [`PATH_FACTOR`], plus [`handling_s`].
pub fn estimates(tasks: &[TaskSpec], scenario: &Scenario) -> Vec<f64> {
    let dock = scenario
        .location(scenario.battery.dock.as_str())
        .map(|l| [f64::from(l.pose[0]), f64::from(l.pose[1])])
        .unwrap_or([0.0, 0.0]);
    let sites: Vec<Option<[f64; 2]>> = tasks.iter().map(|t| task_site(t, scenario)).collect();
    tasks
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let from = t
                .deps
                .first()
                .and_then(|d| tasks.iter().position(|x| x.id == *d))
                .and_then(|j| sites[j])
                .unwrap_or(dock);
            let travel = sites[i]
                .map(|s| (s[0] - from[0]).hypot(s[1] - from[1]) * PATH_FACTOR / ESTIMATE_SPEED)
                .unwrap_or(0.0);
            ((travel + handling_s(t.action)) * 10.0).round() / 10.0
        })
        .collect()
}
