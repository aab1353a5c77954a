//! Safety audit records: every command an agent's motion gate modified or
//! refused, published on `safety/audit/<id>` and kept (the last
//! [`AUDIT_KEEP`]) for a query on the same key; and the explicit release of
//! a latched contact stop (`safety/release/<id>`).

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
    /// A latched protective stop was released by an operator.
    Release,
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

/// Releases a robot's latched protective stop (after a contact over the
/// force limit). Sent by an operator; the agent never releases itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyRelease {
    pub v: u32,
    /// Must equal the robot named in the key.
    pub robot: RobotId,
    /// Who released it (a name for the audit trail).
    pub by: String,
    #[serde(default)]
    pub reason: String,
}

impl Message for SafetyRelease {
    const KIND: &'static str = "SafetyRelease";
    const MAX_BYTES: usize = 4 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        if self.by.trim().is_empty() || self.by.len() > 128 {
            return Err(c.invalid("`by` must name who releases (1–128 bytes)"));
        }
        if self.reason.len() > 1024 {
            return Err(c.invalid("reason too long"));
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

    #[test]
    fn a_release_names_who_released() {
        let ok = br#"{"v":1,"robot":"worker-1","by":"ops","reason":"checked"}"#;
        let r = decode::<SafetyRelease>(ok).unwrap();
        assert_eq!(r.by, "ops");
        assert!(decode::<SafetyRelease>(br#"{"v":1,"robot":"worker-1","by":" "}"#).is_err());
        assert!(decode::<SafetyRelease>(br#"{"v":1,"robot":"worker-1"}"#).is_err());
    }
}
