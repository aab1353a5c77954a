//! Safety audit records: every command an agent's motion gate modified or
//! refused, published on `safety/audit/<id>` and kept (the last
//! [`AUDIT_KEEP`]) for a query on the same key.

use crate::codec::{Check, Message};
use crate::geometry::Twist2;
use crate::ids::RobotId;
use crate::ProtocolError;
use serde::{Deserialize, Serialize};

/// Records an agent keeps for the audit query.
pub const AUDIT_KEEP: usize = 100;

/// What the gate did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GateVerdict {
    Modify,
    Refuse,
}

/// One gate decision that changed a command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyAudit {
    pub v: u32,
    pub robot: RobotId,
    /// Per agent incarnation, from 1.
    pub seq: u64,
    /// Milliseconds since the Unix epoch.
    pub at_ms: u64,
    /// The rule (`human_separation`, `stale_world`, …; docs/safety.md).
    pub rule: String,
    pub verdict: GateVerdict,
    /// In words, with the numbers.
    pub reason: String,
    /// What the controller asked for, and what was sent.
    pub commanded: Twist2,
    pub sent: Twist2,
    /// The world snapshot the decision used: its step and a hash of it.
    pub world_step: u64,
    pub world_hash: u64,
}

impl Message for SafetyAudit {
    const KIND: &'static str = "SafetyAudit";
    const MAX_BYTES: usize = 16 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        if self.reason.len() > 4096 || self.rule.len() > 64 {
            return Err(Check::new(Self::KIND).invalid("rule or reason too long"));
        }
        Ok(())
    }
}

/// The answer to a query on `safety/audit/<id>`: the agent's last records,
/// oldest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AuditLog {
    pub v: u32,
    pub robot: RobotId,
    pub records: Vec<SafetyAudit>,
}

impl Message for AuditLog {
    const KIND: &'static str = "AuditLog";
    const MAX_BYTES: usize = 2 * 1024 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        if self.records.len() > AUDIT_KEEP {
            return Err(Check::new(Self::KIND).invalid("too many records"));
        }
        for r in &self.records {
            r.validate()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{decode, encode, PROTOCOL_VERSION};

    #[test]
    fn audits_round_trip_and_refuse_junk() {
        let a = SafetyAudit {
            v: PROTOCOL_VERSION,
            robot: RobotId::new("worker-1".to_string()).unwrap(),
            seq: 1,
            at_ms: 2,
            rule: "human_separation".into(),
            verdict: GateVerdict::Modify,
            reason: "person-1 0.9 m away".into(),
            commanded: Twist2::new(0.8, 0.0, 0.0),
            sent: Twist2::new(0.2, 0.0, 0.0),
            world_step: 7,
            world_hash: 99,
        };
        assert_eq!(decode::<SafetyAudit>(&encode(&a).unwrap()).unwrap(), a);
        let log = AuditLog {
            v: PROTOCOL_VERSION,
            robot: a.robot.clone(),
            records: vec![a.clone()],
        };
        assert_eq!(decode::<AuditLog>(&encode(&log).unwrap()).unwrap(), log);
        assert!(decode::<SafetyAudit>(br#"{"v":1,"robot":"worker-1"}"#).is_err());
        let mut long = a;
        long.reason = "x".repeat(5000);
        assert!(encode(&long).is_err());
    }
}
