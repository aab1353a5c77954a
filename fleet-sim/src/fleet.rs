//! Scenarios and fleets of any size for the simulation: the shipped
//! warehouse with its eight robots cut down to fewer, or grown to 16, 32,
//! 64… by adding workers (the fleet file's first worker copied: role,
//! proficiencies, robot spec) on free floor that blocks no location, keeps
//! clear of the people's walks, the keep-out zones and the other robots.

use flotilla_agent::config::{AgentConfig, FleetConfig};
use flotilla_agent::planner::Grid;
use flotilla_protocol::alloc::Role;
use flotilla_protocol::ids::RobotId;
use flotilla_protocol::scenario::Scenario;

/// Spacing of the lattice new robots are placed on (m).
pub const SPACING_M: f32 = 1.4;
/// A new robot stands at least this far from every location (m).
pub const LOCATION_CLEAR_M: f32 = 1.5;
/// …and from every leg of a person's walk (m).
pub const WALK_CLEAR_M: f32 = 1.5;

/// Why a fleet of that size cannot be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScaleError {
    #[error("a fleet needs at least 2 agents, not {0}")]
    TooFew(usize),
    #[error("the fleet file has no worker to copy")]
    NoWorker,
    #[error("the scenario has room for {room} more robots, not {wanted}")]
    NoRoom { room: usize, wanted: usize },
}

/// Distance from `p` to the segment `a`–`b`.
pub(crate) fn segment_distance(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// `scenario` and `fleet` with exactly `n` agents and robots.
pub fn scaled(
    scenario: &Scenario,
    fleet: &FleetConfig,
    n: usize,
) -> Result<(Scenario, FleetConfig), ScaleError> {
    if n < 2 {
        return Err(ScaleError::TooFew(n));
    }
    let mut sc = scenario.clone();
    let mut fl = fleet.clone();
    if n <= fl.agents.len() {
        fl.agents.truncate(n);
        sc.robots
            .retain(|r| fl.agents.iter().any(|a| a.id == r.id) || fleet.agent(&r.id).is_none());
        return Ok((sc, fl));
    }
    let worker: AgentConfig = fl
        .agents
        .iter()
        .find(|a| a.role == Role::Worker)
        .cloned()
        .ok_or(ScaleError::NoWorker)?;
    let spec = sc.robot(&worker.id).cloned().ok_or(ScaleError::NoWorker)?;
    let grid = Grid::new(&sc, spec.radius + 0.2, &[]);
    let b = &sc.bounds;
    let mut spots = Vec::new();
    let mut y = b.min[1] + SPACING_M;
    while y < b.max[1] - SPACING_M * 0.5 {
        let mut x = b.min[0] + SPACING_M;
        while x < b.max[0] - SPACING_M * 0.5 {
            let p = [x, y];
            let clear_of = |q: [f32; 2], d: f32| (p[0] - q[0]).hypot(p[1] - q[1]) >= d;
            let ok = grid.is_free(p)
                && sc
                    .locations
                    .iter()
                    .all(|l| clear_of([l.pose[0], l.pose[1]], LOCATION_CLEAR_M))
                && sc.humans.iter().all(|h| {
                    let w = &h.waypoints;
                    (0..w.len())
                        .all(|k| segment_distance(p, w[k], w[(k + 1) % w.len()]) >= WALK_CLEAR_M)
                })
                && sc.keep_out.iter().all(|k| {
                    p[0] < k.min[0] - 0.5
                        || p[0] > k.max[0] + 0.5
                        || p[1] < k.min[1] - 0.5
                        || p[1] > k.max[1] + 0.5
                })
                && sc
                    .robots
                    .iter()
                    .all(|r| clear_of([r.pose[0], r.pose[1]], SPACING_M));
            if ok {
                spots.push(p);
            }
            x += SPACING_M;
        }
        y += SPACING_M;
    }
    let wanted = n - fl.agents.len();
    if spots.len() < wanted {
        return Err(ScaleError::NoRoom {
            room: spots.len(),
            wanted,
        });
    }
    // Spread the new robots over the floor rather than filling one corner.
    let stride = spots.len() / wanted;
    let mut k = 0;
    let mut number = 1;
    while fl.agents.len() < n {
        let id = loop {
            let candidate = format!("worker-x{number}");
            number += 1;
            if let Ok(id) = RobotId::new(candidate) {
                if sc.robot(&id).is_none() {
                    break id;
                }
            }
        };
        let p = spots[(k * stride).min(spots.len() - 1)];
        k += 1;
        let mut r = spec.clone();
        r.id = id.clone();
        r.pose = [p[0], p[1], 0.0];
        sc.robots.push(r);
        let mut a = worker.clone();
        a.id = id;
        fl.agents.push(a);
    }
    Ok((sc, fl))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn warehouse() -> (Scenario, FleetConfig) {
        let s = sim_world::scenario_file::load(
            &sim_world::scenario_file::shipped_dir().join("warehouse.json"),
        )
        .unwrap();
        (s, FleetConfig::load(None).unwrap())
    }

    #[test]
    fn the_warehouse_grows_to_64_and_shrinks_to_4() {
        let (s, f) = warehouse();
        let (s64, f64_) = scaled(&s, &f, 64).unwrap();
        assert_eq!(f64_.agents.len(), 64);
        assert_eq!(s64.robots.len(), 64);
        for a in &f64_.agents {
            assert!(s64.robot(&a.id).is_some(), "{} has a robot", a.id);
        }
        // Nobody stands on anybody.
        for (i, a) in s64.robots.iter().enumerate() {
            for b in &s64.robots[i + 1..] {
                let d = (a.pose[0] - b.pose[0]).hypot(a.pose[1] - b.pose[1]);
                assert!(d >= 2.0 * a.radius + 0.1, "{} and {}: {d}", a.id, b.id);
            }
        }
        let (s4, f4) = scaled(&s, &f, 4).unwrap();
        assert_eq!((s4.robots.len(), f4.agents.len()), (4, 4));
        assert_eq!(scaled(&s, &f, 1).unwrap_err(), ScaleError::TooFew(1));
        assert!(matches!(
            scaled(&s, &f, 100_000).unwrap_err(),
            ScaleError::NoRoom { .. }
        ));
    }
}
