//! The learned policy against the scripted expert (issue 12, §5): the same
//! seeded single-step missions run on the fleet simulation twice, once with
//! every agent on the expert and once with the policy, each judged by
//! checks written apart from both controllers, from the world's own
//! record:
//! - navigate: a robot came within [`crate::check::AT_GOAL_M`] (0.25 m)
//!   of the named location;
//! - look_for: when the mission ended, a robot had the named object less
//!   than 1 m in front of it, within 30° of straight ahead;
//! - pick_up: the world shows the named object in a robot's gripper at
//!   the end.
//!
//! Held-out by construction: the seeds are drawn from a range the
//! recordings never use (`--record` runs seeds from `--seed` upward; the
//! evaluation from [`HELD_OUT_SEED_BASE`]), and a second scenario can be
//! named that no recording came from.

use crate::rng::SplitMix64;
use crate::{FleetSim, SimConfig};
use flotilla_agent::vla::VlaSetup;
use flotilla_protocol::alloc::Action;
use flotilla_protocol::scenario::Scenario;
use serde::Serialize;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

/// Evaluation seeds start here.
pub const HELD_OUT_SEED_BASE: u64 = 1_000_000;

/// One evaluation case: a step, its mission text, what it names.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    pub step: &'static str,
    pub seed: u64,
    pub text: String,
    pub target: String,
}

/// The case of `step` for `seed` in `scenario` (a random location or
/// graspable object of it).
pub fn case(scenario: &Scenario, step: Action, seed: u64) -> Option<Case> {
    let mut rng = SplitMix64::new(seed ^ 0xE7A1_0000);
    match step {
        Action::Navigate => {
            let n = scenario.locations.len();
            let l = scenario
                .locations
                .get(rng.below(n.max(1) as u64) as usize)?;
            Some(Case {
                step: "navigate",
                seed,
                text: format!("Go to the {}", l.name),
                target: l.name.to_string(),
            })
        }
        Action::PickUp | Action::LookFor => {
            let objs: Vec<_> = scenario.objects.iter().filter(|o| o.graspable).collect();
            let o = objs.get(rng.below(objs.len().max(1) as u64) as usize)?;
            let (step, verb) = if step == Action::PickUp {
                ("pick_up", "Pick up")
            } else {
                ("look_for", "Find")
            };
            Some(Case {
                step,
                seed,
                text: format!("{verb} the {} {}", o.colour, o.kind),
                target: o.id.to_string(),
            })
        }
        _ => None,
    }
}

/// One case run with one controller, as the world recorded it.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub case: Case,
    /// `"vla"` or `"expert"`.
    pub controller: &'static str,
    pub success: bool,
    /// Mission time (sim s), when it ended.
    pub time_s: Option<f64>,
    /// What the gateway said of the mission.
    pub mission: String,
    /// Contacts with a robot moving (must be 0).
    pub collisions: usize,
    /// Gate decisions that changed a command.
    pub gate_changes: u64,
    /// Steps of this case that fell back to the expert (vla only).
    pub fallbacks: u64,
    /// Ticks the policy drove, the stack drove, fallen back.
    pub policy_ticks: u64,
    pub stack_ticks: u64,
    pub fallback_ticks: u64,
    /// Of the policy's ticks, those in the final approach (no waypoint).
    pub approach_ticks: u64,
    /// Gripper closes the policy commanded, and those the stack withheld
    /// (the gripper would not have taken the step's object).
    pub policy_closes: u64,
    pub closes_withheld: u64,
}

fn counters(s: &Option<Arc<VlaSetup>>) -> [u64; 7] {
    s.as_ref().map_or([0; 7], |s| {
        let st = &s.stats;
        [
            st.fell_back(),
            st.policy_ticks.load(Ordering::Relaxed),
            st.stack_ticks.load(Ordering::Relaxed),
            st.fallback_ticks.load(Ordering::Relaxed),
            st.approach_ticks.load(Ordering::Relaxed),
            st.policy_closes.load(Ordering::Relaxed),
            st.closes_withheld.load(Ordering::Relaxed),
        ]
    })
}

/// Runs `case` on `cfg` (its scenario and fleet) with the policy in
/// `policy` (`None`: the expert), for at most `limit`.
pub fn run(
    mut cfg: SimConfig,
    case: &Case,
    policy: Option<Arc<VlaSetup>>,
    limit: Duration,
) -> Result<Outcome, crate::SimError> {
    cfg.seed = case.seed;
    cfg.policy = policy.clone();
    let before = counters(&policy);
    let mut sim = FleetSim::new(cfg)?;
    sim.mission_at(Duration::from_secs(1), &case.text);
    sim.run_until_done(limit, Duration::from_secs(1));
    let report = sim.report();
    let after = counters(&policy);
    let world = sim.world().state();
    let success = match case.step {
        "navigate" => report
            .record
            .at_goal
            .values()
            .any(|m| m.contains_key(&case.target)),
        "look_for" => found_at_end(&sim, &case.target),
        _ => world
            .objects
            .iter()
            .any(|o| o.id.as_str() == case.target && o.held_by.is_some()),
    };
    let m = report.missions.first();
    Ok(Outcome {
        case: case.clone(),
        controller: if policy.is_some() { "vla" } else { "expert" },
        success,
        time_s: m.and_then(|m| m.finished_s.map(|f| f - m.submitted_s)),
        mission: m.map_or_else(
            || "not sent".to_string(),
            |m| match &m.reason {
                Some(r) => format!("{:?}: {r}", m.state),
                None => format!("{:?}", m.state),
            },
        ),
        collisions: report.record.contacts.iter().filter(|c| c.moving).count(),
        gate_changes: report.gate_decisions,
        fallbacks: after[0] - before[0],
        policy_ticks: after[1] - before[1],
        stack_ticks: after[2] - before[2],
        fallback_ticks: after[3] - before[3],
        approach_ticks: after[4] - before[4],
        policy_closes: after[5] - before[5],
        closes_withheld: after[6] - before[6],
    })
}

/// Whether, when the mission ended, a robot had `object` within 1 m of
/// its front (surface to centre) and within 30° of straight ahead: the
/// object in view, within reach.
fn found_at_end(sim: &FleetSim, object: &str) -> bool {
    let w = sim.world().state();
    let Some(o) = w.objects.iter().find(|o| o.id.as_str() == object) else {
        return false;
    };
    w.robots.iter().any(|r| {
        let radius = sim
            .world()
            .scenario()
            .robot(&r.id)
            .map_or(0.3, |s| s.radius);
        let (dx, dy) = (o.position.x - r.pose.x, o.position.y - r.pose.y);
        let bearing = (dy.atan2(dx) - r.pose.yaw + std::f32::consts::PI)
            .rem_euclid(std::f32::consts::TAU)
            - std::f32::consts::PI;
        dx.hypot(dy) - radius < 1.0 && bearing.abs() < 30f32.to_radians()
    })
}

/// The Wilson 95 % interval of `k` successes in `n`, in percent.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 100.0);
    }
    let (k, n, z) = (k as f64, n as f64, 1.96f64);
    let p = k / n;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z * ((p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt()) / d;
    (100.0 * (c - h).max(0.0), 100.0 * (c + h).min(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wilson_interval_brackets_the_rate() {
        let (lo, hi) = wilson(90, 100);
        assert!(
            lo > 82.0 && lo < 84.0 && hi > 94.0 && hi < 95.5,
            "{lo} {hi}"
        );
        assert_eq!(wilson(0, 0), (0.0, 100.0));
        let (lo, hi) = wilson(10, 10);
        assert!(lo > 69.0 && hi == 100.0);
    }

    #[test]
    fn cases_name_what_the_scenario_has_and_repeat_per_seed() {
        let s = sim_world::scenario_file::load(
            &sim_world::scenario_file::shipped_dir().join("warehouse.json"),
        )
        .expect("warehouse");
        let a = case(&s, Action::PickUp, HELD_OUT_SEED_BASE).expect("a pick-up");
        assert_eq!(
            Some(a.clone()),
            case(&s, Action::PickUp, HELD_OUT_SEED_BASE)
        );
        assert!(s
            .objects
            .iter()
            .any(|o| o.id.as_str() == a.target && o.graspable));
        let n = case(&s, Action::Navigate, HELD_OUT_SEED_BASE + 1).expect("a navigate");
        assert!(s.location(&n.target).is_some());
        assert_eq!(case(&s, Action::Place, 1), None);
    }
}
