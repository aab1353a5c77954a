//! The validating decoder and the encoder.
//!
//! [`decode`] is the one entry point for every inbound message family: it
//! checks the size limit of the family, the JSON syntax, the protocol version,
//! the schema (unknown fields are refused) and then the family's own rules
//! ([`Message::validate`]: finite numbers, ranges, cross-field rules). Nothing
//! acts on a message before `decode` has accepted it.

use crate::{ProtocolError, PROTOCOL_VERSION};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

/// A message family of the protocol.
pub trait Message: Serialize + DeserializeOwned {
    /// The name of the family, used in error messages.
    const KIND: &'static str;
    /// The largest encoded size accepted, in bytes.
    const MAX_BYTES: usize;
    /// The family's own checks, run after the schema is accepted.
    fn validate(&self) -> Result<(), ProtocolError>;
}

#[derive(Deserialize)]
struct VersionProbe {
    v: Option<serde_json::Value>,
}

/// Decodes and validates one message of family `T` from `bytes`.
pub fn decode<T: Message>(bytes: &[u8]) -> Result<T, ProtocolError> {
    if bytes.len() > T::MAX_BYTES {
        return Err(ProtocolError::TooLarge {
            kind: T::KIND,
            size: bytes.len(),
            limit: T::MAX_BYTES,
        });
    }
    let malformed = |detail: String| ProtocolError::Malformed {
        kind: T::KIND,
        detail,
    };
    let probe: VersionProbe =
        serde_json::from_slice(bytes).map_err(|e| malformed(describe_json_error(bytes, &e)))?;
    match probe.v {
        None => {
            return Err(ProtocolError::MissingVersion {
                kind: T::KIND,
                expected: PROTOCOL_VERSION,
            })
        }
        Some(v) => match v.as_u64() {
            Some(got) if got == u64::from(PROTOCOL_VERSION) => {}
            Some(got) => {
                return Err(ProtocolError::WrongVersion {
                    kind: T::KIND,
                    got,
                    expected: PROTOCOL_VERSION,
                })
            }
            None => {
                return Err(malformed(format!(
                    "field \"v\" must be an integer, got {v}"
                )))
            }
        },
    }
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let msg: T = serde_path_to_error::deserialize(&mut *de)
        .map_err(|e| malformed(describe_path_error(&e)))?;
    de.end()
        .map_err(|e| malformed(format!("trailing bytes after the message: {e}")))?;
    msg.validate()?;
    Ok(msg)
}

fn describe_path_error(e: &serde_path_to_error::Error<serde_json::Error>) -> String {
    let path = e.path().to_string();
    if path.is_empty() || path == "." {
        e.inner().to_string()
    } else {
        format!("at {path}: {}", e.inner())
    }
}

fn describe_json_error(bytes: &[u8], e: &serde_json::Error) -> String {
    if std::str::from_utf8(bytes).is_err() {
        return "payload is not UTF-8 text (expected a JSON object)".to_string();
    }
    e.to_string()
}

/// Encodes a message after checking it against the same rules `decode` uses,
/// so that a sender learns of a bad message before the network does.
pub fn encode<T: Message>(msg: &T) -> Result<Vec<u8>, ProtocolError> {
    msg.validate()?;
    let bytes = serde_json::to_vec(msg).map_err(|e| ProtocolError::Malformed {
        kind: T::KIND,
        detail: e.to_string(),
    })?;
    if bytes.len() > T::MAX_BYTES {
        return Err(ProtocolError::TooLarge {
            kind: T::KIND,
            size: bytes.len(),
            limit: T::MAX_BYTES,
        });
    }
    Ok(bytes)
}

/// Field checks shared by the message families' `validate`.
pub struct Check {
    kind: &'static str,
}

impl Check {
    /// Checks for family `kind`.
    pub fn new(kind: &'static str) -> Self {
        Self { kind }
    }

    /// `value` must be finite.
    pub fn finite(&self, field: &str, value: f64) -> Result<(), ProtocolError> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(ProtocolError::NotFinite {
                kind: self.kind,
                field: field.to_string(),
            })
        }
    }

    /// `value` must be finite and within `[min, max]`.
    pub fn range(&self, field: &str, value: f64, min: f64, max: f64) -> Result<(), ProtocolError> {
        self.finite(field, value)?;
        if (min..=max).contains(&value) {
            Ok(())
        } else {
            Err(ProtocolError::OutOfRange {
                kind: self.kind,
                field: field.to_string(),
                value,
                min,
                max,
            })
        }
    }

    /// A cross-field rule is broken.
    pub fn invalid(&self, detail: impl Into<String>) -> ProtocolError {
        ProtocolError::Invalid {
            kind: self.kind,
            detail: detail.into(),
        }
    }
}
