//! The command watchdog of the shared world: a robot whose last applied
//! command is older than the timeout is stopped (its agent hung, died or
//! was cut off). Plain logic over times the caller passes in (the server:
//! wall-clock time since start; a simulation: simulated time), so the
//! server and the fleet simulation stop robots by the same rule.

use crate::world::World;
use flotilla_protocol::ids::RobotId;
use std::collections::BTreeMap;
use std::time::Duration;

/// Stops robots whose commands went stale.
#[derive(Debug, Clone)]
pub struct CommandWatchdog {
    timeout: Duration,
    last: BTreeMap<RobotId, Duration>,
}

impl CommandWatchdog {
    /// A watchdog with `timeout` (the server's `--cmd-timeout-ms`).
    pub fn new(timeout: Duration) -> CommandWatchdog {
        CommandWatchdog {
            timeout,
            last: BTreeMap::new(),
        }
    }

    /// A command for `robot` was applied at `now`.
    pub fn applied(&mut self, robot: &RobotId, now: Duration) {
        self.last.insert(robot.clone(), now);
    }

    /// Before a world step at `now`: stops every robot whose last command
    /// is older than the timeout (the world records one timeout event per
    /// silence).
    pub fn before_step(&self, world: &mut World, now: Duration) {
        for (id, t) in &self.last {
            let age = now.saturating_sub(*t);
            if age > self.timeout {
                let _ =
                    world.command_timeout(id, u64::try_from(age.as_millis()).unwrap_or(u64::MAX));
            }
        }
    }
}
