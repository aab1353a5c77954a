//! Every key expression of Flotilla, defined once.
//!
//! All keys live under `flotilla/<fleet>/`, so several fleets can share one
//! Zenoh network. [`Key`] is the closed set of concrete keys: it is formatted
//! with [`FleetKeys::key`] and parsed back with [`FleetKeys::parse`]; the
//! wildcard selectors that subscribers and queriers use are methods of
//! [`FleetKeys`]. No other module builds a key with `format!`.
//! The whole key space, with direction, rate and payload of each key, is
//! documented in `docs/protocol.md`.

use crate::ids::{FleetName, MissionId, RobotId};

/// First chunk of every Flotilla key.
pub const ROOT: &str = "flotilla";

/// A concrete (wildcard-free) Flotilla key.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Key {
    /// `world/state`: the world state stream (sim-world → all).
    WorldState,
    /// `world/events`: collisions, rejected commands, grasps (sim-world → all).
    WorldEvents,
    /// `world/scenario`: queryable, the loaded scenario.
    WorldScenario,
    /// `world/locations`: queryable, named locations and their poses.
    WorldLocations,
    /// `world/objects`: queryable, objects and where they are.
    WorldObjects,
    /// `world/metrics`: queryable, collision counts, separations, distances.
    WorldMetrics,
    /// `robots/<id>/cmd`: velocity and gripper commands (agent → sim-world).
    RobotCmd(RobotId),
    /// `robots/<id>/obs`: queryable, one robot's observation.
    RobotObs(RobotId),
    /// `agents/<id>/state`: an agent's published state.
    AgentState(RobotId),
    /// `alive/<id>`: an agent's liveliness token.
    Alive(RobotId),
    /// `alloc/tasks`: new tasks for the fleet (`TaskAnnounce`).
    AllocTasks,
    /// `alloc/bids/<id>`: an agent's bids.
    AllocBid(RobotId),
    /// `alloc/proposal`: the proposer's proposals.
    AllocProposal,
    /// `alloc/votes/<id>`: an agent's votes.
    AllocVote(RobotId),
    /// `alloc/commit`: committed allocations.
    AllocCommit,
    /// `alloc/done`: finished and failed tasks.
    AllocDone,
    /// `alloc/table/<id>`: queryable, an agent's copy of the task table.
    AllocTable(RobotId),
    /// `alloc/cancel`: tasks cancelled (gateway → agents).
    AllocCancel,
    /// `estop`: fleet-wide emergency stop.
    EStop,
    /// `mission`: queryable, mission intake.
    Mission,
    /// `missions/list`: the key the gateway answers wildcard mission
    /// queries (`missions/**`) on, with the list of missions.
    MissionList,
    /// `missions/<id>`: queryable, one mission's status.
    MissionStatus(MissionId),
    /// `missions/<id>/events`: a mission's progress events.
    MissionEvents(MissionId),
    /// `missions/<id>/cancel`: queryable, cancels a mission.
    MissionCancel(MissionId),
    /// `safety/audit/<id>`: an agent's safety-gate audit records.
    SafetyAudit(RobotId),
    /// `safety/release/<id>`: the explicit release of a robot's latched
    /// contact stop (an operator's word; no automatic restart).
    SafetyRelease(RobotId),
}

/// Why a key could not be parsed as a Flotilla key of this fleet.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("key {key:?} is not a key of fleet {fleet:?}: {reason}")]
pub struct KeyError {
    pub key: String,
    pub fleet: String,
    pub reason: &'static str,
}

/// Builds and parses the keys of one fleet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FleetKeys {
    fleet: FleetName,
    prefix: String,
}

impl FleetKeys {
    /// The keys of `fleet`.
    pub fn new(fleet: FleetName) -> Self {
        let prefix = [ROOT, fleet.as_str()].join("/");
        Self { fleet, prefix }
    }

    /// The fleet these keys belong to.
    pub fn fleet(&self) -> &FleetName {
        &self.fleet
    }

    /// `flotilla/<fleet>`.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    fn join(&self, parts: &[&str]) -> String {
        let mut out = self.prefix.clone();
        for p in parts {
            out.push('/');
            out.push_str(p);
        }
        out
    }

    /// The key expression of `key` in this fleet.
    pub fn key(&self, key: &Key) -> String {
        match key {
            Key::WorldState => self.join(&["world", "state"]),
            Key::WorldEvents => self.join(&["world", "events"]),
            Key::WorldScenario => self.join(&["world", "scenario"]),
            Key::WorldLocations => self.join(&["world", "locations"]),
            Key::WorldObjects => self.join(&["world", "objects"]),
            Key::WorldMetrics => self.join(&["world", "metrics"]),
            Key::RobotCmd(id) => self.join(&["robots", id.as_str(), "cmd"]),
            Key::RobotObs(id) => self.join(&["robots", id.as_str(), "obs"]),
            Key::AgentState(id) => self.join(&["agents", id.as_str(), "state"]),
            Key::Alive(id) => self.join(&["alive", id.as_str()]),
            Key::AllocTasks => self.join(&["alloc", "tasks"]),
            Key::AllocBid(id) => self.join(&["alloc", "bids", id.as_str()]),
            Key::AllocProposal => self.join(&["alloc", "proposal"]),
            Key::AllocVote(id) => self.join(&["alloc", "votes", id.as_str()]),
            Key::AllocCommit => self.join(&["alloc", "commit"]),
            Key::AllocDone => self.join(&["alloc", "done"]),
            Key::AllocTable(id) => self.join(&["alloc", "table", id.as_str()]),
            Key::AllocCancel => self.join(&["alloc", "cancel"]),
            Key::EStop => self.join(&["estop"]),
            Key::Mission => self.join(&["mission"]),
            Key::MissionList => self.join(&["missions", "list"]),
            Key::MissionStatus(id) => self.join(&["missions", &id.to_string()]),
            Key::MissionEvents(id) => self.join(&["missions", &id.to_string(), "events"]),
            Key::MissionCancel(id) => self.join(&["missions", &id.to_string(), "cancel"]),
            Key::SafetyAudit(id) => self.join(&["safety", "audit", id.as_str()]),
            Key::SafetyRelease(id) => self.join(&["safety", "release", id.as_str()]),
        }
    }

    /// Parses a concrete key of this fleet.
    pub fn parse(&self, key: &str) -> Result<Key, KeyError> {
        let err = |reason| KeyError {
            key: key.chars().take(200).collect(),
            fleet: self.fleet.to_string(),
            reason,
        };
        let rest = key
            .strip_prefix(self.prefix.as_str())
            .and_then(|r| r.strip_prefix('/'))
            .ok_or_else(|| err("it does not start with the fleet prefix"))?;
        let parts: Vec<&str> = rest.split('/').collect();
        let robot = |s: &str| RobotId::new(s).map_err(|_| err("bad robot id"));
        let mission = |s: &str| s.parse::<MissionId>().map_err(|_| err("bad mission id"));
        Ok(match parts.as_slice() {
            ["world", "state"] => Key::WorldState,
            ["world", "events"] => Key::WorldEvents,
            ["world", "scenario"] => Key::WorldScenario,
            ["world", "locations"] => Key::WorldLocations,
            ["world", "objects"] => Key::WorldObjects,
            ["world", "metrics"] => Key::WorldMetrics,
            ["robots", id, "cmd"] => Key::RobotCmd(robot(id)?),
            ["robots", id, "obs"] => Key::RobotObs(robot(id)?),
            ["agents", id, "state"] => Key::AgentState(robot(id)?),
            ["alive", id] => Key::Alive(robot(id)?),
            ["alloc", "tasks"] => Key::AllocTasks,
            ["alloc", "bids", id] => Key::AllocBid(robot(id)?),
            ["alloc", "proposal"] => Key::AllocProposal,
            ["alloc", "votes", id] => Key::AllocVote(robot(id)?),
            ["alloc", "commit"] => Key::AllocCommit,
            ["alloc", "done"] => Key::AllocDone,
            ["alloc", "table", id] => Key::AllocTable(robot(id)?),
            ["alloc", "cancel"] => Key::AllocCancel,
            ["estop"] => Key::EStop,
            ["mission"] => Key::Mission,
            ["missions", "list"] => Key::MissionList,
            ["missions", id] => Key::MissionStatus(mission(id)?),
            ["missions", id, "events"] => Key::MissionEvents(mission(id)?),
            ["missions", id, "cancel"] => Key::MissionCancel(mission(id)?),
            ["safety", "audit", id] => Key::SafetyAudit(robot(id)?),
            ["safety", "release", id] => Key::SafetyRelease(robot(id)?),
            _ => return Err(err("no such key in the Flotilla key space")),
        })
    }

    /// `robots/*/cmd`: what sim-world subscribes to.
    pub fn all_robot_cmds(&self) -> String {
        self.join(&["robots", "*", "cmd"])
    }

    /// `robots/*/obs`: what sim-world answers.
    pub fn all_robot_obs(&self) -> String {
        self.join(&["robots", "*", "obs"])
    }

    /// `agents/*/state`.
    pub fn all_agent_states(&self) -> String {
        self.join(&["agents", "*", "state"])
    }

    /// `alive/*`: the liveliness tokens of all agents.
    pub fn all_alive(&self) -> String {
        self.join(&["alive", "*"])
    }

    /// `alloc/**`.
    pub fn all_alloc(&self) -> String {
        self.join(&["alloc", "**"])
    }

    /// `alloc/bids/*`.
    pub fn all_bids(&self) -> String {
        self.join(&["alloc", "bids", "*"])
    }

    /// `alloc/votes/*`.
    pub fn all_votes(&self) -> String {
        self.join(&["alloc", "votes", "*"])
    }

    /// `alloc/table/*`: every agent's task table.
    pub fn all_tables(&self) -> String {
        self.join(&["alloc", "table", "*"])
    }

    /// `missions/**`: status list and all mission events.
    pub fn all_missions(&self) -> String {
        self.join(&["missions", "**"])
    }

    /// `missions/*/events`.
    pub fn all_mission_events(&self) -> String {
        self.join(&["missions", "*", "events"])
    }

    /// `**`: everything of this fleet.
    pub fn everything(&self) -> String {
        self.join(&["**"])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys() -> FleetKeys {
        FleetKeys::new(FleetName::new("f1").unwrap())
    }

    #[test]
    fn every_key_round_trips() {
        let r = RobotId::new("worker-2").unwrap();
        let m = MissionId::new_random();
        let all = [
            Key::WorldState,
            Key::WorldEvents,
            Key::WorldScenario,
            Key::WorldLocations,
            Key::WorldObjects,
            Key::WorldMetrics,
            Key::RobotCmd(r.clone()),
            Key::RobotObs(r.clone()),
            Key::AgentState(r.clone()),
            Key::Alive(r.clone()),
            Key::AllocTasks,
            Key::AllocBid(r.clone()),
            Key::AllocProposal,
            Key::AllocVote(r.clone()),
            Key::AllocCommit,
            Key::AllocDone,
            Key::AllocTable(r.clone()),
            Key::AllocCancel,
            Key::EStop,
            Key::Mission,
            Key::MissionList,
            Key::MissionStatus(m),
            Key::MissionEvents(m),
            Key::MissionCancel(m),
            Key::SafetyAudit(r.clone()),
            Key::SafetyRelease(r),
        ];
        for k in all {
            let s = keys().key(&k);
            assert!(s.starts_with("flotilla/f1/"), "{s}");
            assert_eq!(keys().parse(&s).unwrap(), k, "{s}");
        }
    }

    #[test]
    fn formats_documented_shapes() {
        let r = RobotId::new("scout-1").unwrap();
        assert_eq!(
            keys().key(&Key::RobotCmd(r)),
            "flotilla/f1/robots/scout-1/cmd"
        );
        assert_eq!(keys().all_robot_cmds(), "flotilla/f1/robots/*/cmd");
    }

    #[test]
    fn rejects_foreign_and_malformed_keys() {
        for bad in [
            "flotilla/other/world/state",
            "flotilla/f1/world/nope",
            "flotilla/f1/robots/a b/cmd",
            "flotilla/f1/missions/not-a-uuid",
            "flotilla/f1",
            "flotilla/f1x/world/state",
            "",
        ] {
            assert!(keys().parse(bad).is_err(), "{bad}");
        }
    }
}
