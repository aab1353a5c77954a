//! What the agent knows of the world: the scenario (fixed once known) and
//! the latest world snapshot with the time it arrived. Shared read-only
//! by the allocation (bids), the execution (controllers) and the guard
//! (the gate); only the core writes it.

use crate::clock::Time;
use flotilla_protocol::ids::RobotId;
use flotilla_protocol::scenario::{RobotSpec, Scenario};
use flotilla_protocol::world::{RobotState, WorldState};
use std::sync::Arc;
use std::time::Duration;

/// The agent's view of the world.
#[derive(Debug, Clone, Default)]
pub struct WorldView {
    scenario: Option<Scenario>,
    world: Option<(Arc<WorldState>, Time)>,
}

impl WorldView {
    /// Nothing known yet.
    pub fn new() -> WorldView {
        WorldView::default()
    }

    /// Keeps the first scenario given; returns whether it was taken.
    pub fn set_scenario(&mut self, s: Scenario) -> bool {
        if self.scenario.is_some() {
            return false;
        }
        self.scenario = Some(s);
        true
    }

    /// The newest snapshot, arrived at `at`.
    pub fn set_world(&mut self, w: Arc<WorldState>, at: Time) {
        self.world = Some((w, at));
    }

    pub fn scenario(&self) -> Option<&Scenario> {
        self.scenario.as_ref()
    }

    pub fn world(&self) -> Option<&WorldState> {
        self.world.as_ref().map(|(w, _)| w.as_ref())
    }

    /// How old the snapshot is at `now` (None: none yet).
    pub fn age(&self, now: Time) -> Option<Duration> {
        self.world.as_ref().map(|(_, at)| now.since(*at))
    }

    /// A snapshot no older than `timeout` at `now`.
    pub fn fresh(&self, now: Time, timeout: Duration) -> bool {
        self.age(now).is_some_and(|a| a <= timeout)
    }

    /// Robot `id` in the snapshot.
    pub fn robot(&self, id: &RobotId) -> Option<&RobotState> {
        self.world().and_then(|w| w.robot(id))
    }

    /// Robot `id` in the scenario.
    pub fn spec(&self, id: &RobotId) -> Option<&RobotSpec> {
        self.scenario().and_then(|s| s.robot(id))
    }

    /// Robot `id`'s (radius, reach), with the defaults the controllers use.
    pub fn radius_reach(&self, id: &RobotId) -> (f32, f32) {
        self.spec(id).map_or((0.3, 0.5), |r| (r.radius, r.reach))
    }
}
