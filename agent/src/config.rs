//! The fleet file: which agents exist, their roles and their capability
//! proficiencies. `agent/fleet.json` is the default (the eight agents of
//! BRIEF.md); a unit test parses it so it cannot drift.

use flotilla_protocol::alloc::{Capability, Role};
use flotilla_protocol::ids::RobotId;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The fleet file shipped with the crate.
pub const DEFAULT_FLEET: &str = include_str!("../fleet.json");
/// The `format` field of a fleet file.
pub const FLEET_FORMAT: &str = "flotilla-fleet";

/// One agent of the fleet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentConfig {
    pub id: RobotId,
    pub role: Role,
    /// Proficiency in [0, 1] per capability; absent means "cannot".
    pub capabilities: BTreeMap<Capability, f64>,
}

impl AgentConfig {
    /// Vote weight (from the role).
    pub fn weight(&self) -> f64 {
        self.role.weight()
    }

    /// Proficiency at `cap`, if the agent has it.
    pub fn proficiency(&self, cap: Capability) -> Option<f64> {
        self.capabilities.get(&cap).copied().filter(|p| *p > 0.0)
    }
}

/// The whole fleet, in its documented order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetConfig {
    pub format: String,
    pub version: u32,
    #[serde(default)]
    pub description: String,
    pub agents: Vec<AgentConfig>,
}

/// Why a fleet file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read fleet file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("fleet file: {0}")]
    Parse(String),
    #[error("fleet file: {0}")]
    Invalid(String),
}

impl FleetConfig {
    /// Parses and checks a fleet file's text.
    pub fn from_json(text: &str) -> Result<FleetConfig, ConfigError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let cfg: FleetConfig = serde_path_to_error::deserialize(de)
            .map_err(|e| ConfigError::Parse(format!("at {}: {}", e.path(), e.inner())))?;
        if cfg.format != FLEET_FORMAT || cfg.version != 1 {
            return Err(ConfigError::Invalid(format!(
                "expected format {FLEET_FORMAT:?} version 1, got {:?} version {}",
                cfg.format, cfg.version
            )));
        }
        if cfg.agents.is_empty() {
            return Err(ConfigError::Invalid("no agents".into()));
        }
        let mut seen = std::collections::BTreeSet::new();
        for a in &cfg.agents {
            if !seen.insert(a.id.clone()) {
                return Err(ConfigError::Invalid(format!("agent {} listed twice", a.id)));
            }
            for (cap, p) in &a.capabilities {
                if !(0.0..=1.0).contains(p) {
                    return Err(ConfigError::Invalid(format!(
                        "agent {}: proficiency of {cap} is {p}, outside [0, 1]",
                        a.id
                    )));
                }
            }
        }
        Ok(cfg)
    }

    /// Reads a fleet file, or the default when `path` is `None`.
    pub fn load(path: Option<&Path>) -> Result<FleetConfig, ConfigError> {
        match path {
            None => Self::from_json(DEFAULT_FLEET),
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|source| ConfigError::Read {
                    path: p.display().to_string(),
                    source,
                })?;
                Self::from_json(&text)
            }
        }
    }

    /// The agent `id`.
    pub fn agent(&self, id: &RobotId) -> Option<&AgentConfig> {
        self.agents.iter().find(|a| &a.id == id)
    }

    /// Total vote weight of the configured fleet.
    pub fn total_weight(&self) -> f64 {
        self.agents.iter().map(|a| a.weight()).sum()
    }

    /// Weight of the agents in `ids`.
    pub fn weight_of<'a>(&self, ids: impl IntoIterator<Item = &'a RobotId>) -> f64 {
        ids.into_iter()
            .filter_map(|id| self.agent(id))
            .map(|a| a.weight())
            .sum()
    }

    /// Proposer order: leader first, then coordinator, then the others in
    /// file order. The proposer is the first live agent in this order.
    pub fn proposer_order(&self) -> Vec<RobotId> {
        let mut order: Vec<(u8, usize, RobotId)> = self
            .agents
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let rank = match a.role {
                    Role::Leader => 0,
                    Role::Coordinator => 1,
                    _ => 2,
                };
                (rank, i, a.id.clone())
            })
            .collect();
        order.sort();
        order.into_iter().map(|(_, _, id)| id).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_fleet_is_the_brief() {
        let f = FleetConfig::load(None).unwrap();
        assert_eq!(f.agents.len(), 8);
        assert!((f.total_weight() - 9.5).abs() < 1e-9);
        let order = f.proposer_order();
        assert_eq!(order[0].as_str(), "leader-1");
        assert_eq!(order[1].as_str(), "coordinator-1");
        for a in &f.agents {
            assert!(
                a.proficiency(Capability::Mobility).is_some(),
                "{} cannot move",
                a.id
            );
        }
        let spec = f.agent(&RobotId::new("specialist-1").unwrap()).unwrap();
        assert!(spec.proficiency(Capability::PrecisionManipulation).unwrap() >= 0.9);
    }

    #[test]
    fn bad_files_are_refused() {
        let bad = DEFAULT_FLEET.replacen("0.95", "1.5", 1);
        assert!(FleetConfig::from_json(&bad).is_err());
        let bad = DEFAULT_FLEET.replacen("\"worker\"", "\"janitor\"", 1);
        let e = FleetConfig::from_json(&bad).unwrap_err().to_string();
        assert!(e.contains("role"), "{e}");
    }
}
