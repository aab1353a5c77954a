//! Errors of the validating decoder: each says what was wrong in words a
//! sender can act on.

use thiserror::Error;

/// Why an inbound message was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProtocolError {
    /// The payload is larger than this message family allows.
    #[error("{kind} message is {size} bytes, over the limit of {limit} bytes")]
    TooLarge {
        kind: &'static str,
        size: usize,
        limit: usize,
    },
    /// The payload is not valid UTF-8 JSON of the expected shape.
    #[error("malformed {kind} message: {detail}")]
    Malformed { kind: &'static str, detail: String },
    /// The payload has no `v` field.
    #[error("{kind} message has no protocol version field \"v\" (expected \"v\": {expected})")]
    MissingVersion { kind: &'static str, expected: u32 },
    /// The payload was written for another protocol version.
    #[error("{kind} message has protocol version {got}, this build speaks version {expected}")]
    WrongVersion {
        kind: &'static str,
        got: u64,
        expected: u32,
    },
    /// A number is NaN or infinite.
    #[error("{kind}.{field} is not a finite number")]
    NotFinite { kind: &'static str, field: String },
    /// A number is outside the range the protocol admits.
    #[error("{kind}.{field} = {value} is out of range [{min}, {max}]")]
    OutOfRange {
        kind: &'static str,
        field: String,
        value: f64,
        min: f64,
        max: f64,
    },
    /// An identifier is empty, too long or has characters a key expression
    /// cannot carry.
    #[error("invalid {what} {value:?}: {reason}")]
    InvalidId {
        what: &'static str,
        value: String,
        reason: &'static str,
    },
    /// A semantic rule across fields is broken (e.g. a robot id in the body
    /// that differs from the one in the key).
    #[error("invalid {kind} message: {detail}")]
    Invalid { kind: &'static str, detail: String },
}
