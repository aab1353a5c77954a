//! Identifier newtypes. String ids are validated so that every id can be a
//! single chunk of a Zenoh key expression: 1–64 characters from
//! `[A-Za-z0-9_.-]`. Ids of things created at run time are UUIDs.

use crate::ProtocolError;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Longest string id accepted anywhere in the protocol.
pub const MAX_ID_LEN: usize = 64;

/// Checks that `value` can be used as an id (and a key-expression chunk).
pub fn validate_id(what: &'static str, value: &str) -> Result<(), ProtocolError> {
    let reason = if value.is_empty() {
        Some("it is empty")
    } else if value.len() > MAX_ID_LEN {
        Some("it is longer than 64 characters")
    } else if !value
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_' || b == b'.')
    {
        Some("only letters, digits, '-', '_' and '.' are allowed")
    } else if value == "." || value == ".." {
        Some("it cannot be a path dot")
    } else {
        None
    };
    match reason {
        Some(reason) => Err(ProtocolError::InvalidId {
            what,
            value: value.chars().take(80).collect(),
            reason,
        }),
        None => Ok(()),
    }
}

macro_rules! string_id {
    ($(#[$doc:meta])* $name:ident, $what:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
        #[serde(try_from = "String", into = "String")]
        pub struct $name(String);

        impl $name {
            /// Validates and wraps `value`.
            pub fn new(value: impl Into<String>) -> Result<Self, ProtocolError> {
                let value = value.into();
                validate_id($what, &value)?;
                Ok(Self(value))
            }
            /// The id as text.
            pub fn as_str(&self) -> &str {
                &self.0
            }
        }

        impl TryFrom<String> for $name {
            type Error = ProtocolError;
            fn try_from(value: String) -> Result<Self, Self::Error> {
                Self::new(value)
            }
        }

        impl From<$name> for String {
            fn from(id: $name) -> String {
                id.0
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(&self.0)
            }
        }

        impl std::str::FromStr for $name {
            type Err = ProtocolError;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Self::new(s)
            }
        }
    };
}

string_id!(
    /// The name of a fleet: the second chunk of every key (`flotilla/<fleet>/…`).
    FleetName,
    "fleet name"
);
string_id!(
    /// A robot (and its agent), e.g. `worker-2`.
    RobotId,
    "robot id"
);
string_id!(
    /// An object in the world, e.g. `cup-1`.
    ObjectId,
    "object id"
);
string_id!(
    /// A scripted human in the world.
    HumanId,
    "human id"
);
string_id!(
    /// A door in the world.
    DoorId,
    "door id"
);
string_id!(
    /// A named location (`kitchen`, `shelf-a`, …).
    LocationName,
    "location name"
);

macro_rules! uuid_id {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
        #[serde(transparent)]
        pub struct $name(pub uuid::Uuid);

        impl $name {
            /// A fresh random id.
            pub fn new_random() -> Self {
                Self(uuid::Uuid::new_v4())
            }

            /// The id with these 128 bits, marked as a random (version 4)
            /// UUID: what a seeded simulation uses instead of the OS's
            /// random source.
            pub fn from_bits(bits: u128) -> Self {
                Self(uuid::Builder::from_random_bytes(bits.to_le_bytes()).into_uuid())
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                self.0.fmt(f)
            }
        }

        impl std::str::FromStr for $name {
            type Err = ProtocolError;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                uuid::Uuid::parse_str(s).map(Self).map_err(|_| ProtocolError::InvalidId {
                    what: stringify!($name),
                    value: s.chars().take(80).collect(),
                    reason: "not a UUID",
                })
            }
        }
    };
}

uuid_id!(
    /// A mission accepted by the gateway.
    MissionId
);
uuid_id!(
    /// A task of a mission's DAG.
    TaskId
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_key_safe_ids() {
        for ok in ["worker-2", "a", "shelf_a.1", &"x".repeat(64)] {
            assert!(RobotId::new(ok).is_ok(), "{ok}");
        }
    }

    #[test]
    fn rejects_ids_that_would_break_a_key() {
        for bad in [
            "",
            "a/b",
            "*",
            "**",
            "a b",
            "$x",
            "é",
            "..",
            &"x".repeat(65),
        ] {
            assert!(RobotId::new(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn deserialize_validates() {
        assert!(serde_json::from_str::<RobotId>("\"ok-1\"").is_ok());
        assert!(serde_json::from_str::<RobotId>("\"a/b\"").is_err());
    }

    #[test]
    fn uuid_ids_parse() {
        let id = MissionId::new_random();
        let back: MissionId = id.to_string().parse().unwrap();
        assert_eq!(id, back);
        assert!("nope".parse::<TaskId>().is_err());
    }
}
