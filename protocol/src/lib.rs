//! The Flotilla wire protocol: the one place the network is defined.
//!
//! # Layout
//! - [`keys`]: every Zenoh key expression of the system, built from a fleet
//!   prefix (`flotilla/<fleet>/…`) and parsed back, never assembled elsewhere.
//! - [`ids`]: validated identifier newtypes (`RobotId`, `MissionId`, …).
//! - [`geometry`]: planar poses, twists and 3-D points used on the wire.
//! - [`world`]: what `sim-world` publishes and answers (state, observation,
//!   metrics, locations, objects).
//! - [`command`]: what an agent sends to its robot.
//! - [`event`]: collision and error events the world publishes.
//! - [`scenario`]: the versioned scenario file format, shared by the world
//!   (which builds physics from it) and the agents (which plan on it).
//! - [`alloc`]: the allocation protocol (tasks, bids, proposals, votes,
//!   commits, task tables), agent states and the e-stop.
//! - [`mission`]: mission requests, views, lists, events, error replies and
//!   the task cancel.
//! - [`limits`]: BRIEF.md's safety thresholds, one typed constant each.
//! - [`reach`]: what a robot can grasp and operate, as the world decides.
//! - [`safety`]: the motion gate's audit records.
//! - [`acl`]: the identities and the router's access-control policy.
//! - [`codec`]: the validating [`decode`] / [`encode`] entry points and the
//!   [`Message`] trait every wire type implements.
//! - [`error`]: [`ProtocolError`], what was wrong with an inbound message.
//!
//! Every message is JSON and carries `"v": PROTOCOL_VERSION` as a field; a
//! message with another version is rejected, not guessed at. Field names are
//! part of the protocol: renaming one is a version bump.

pub mod acl;
pub mod alloc;
pub mod codec;
pub mod command;
pub mod digest;
pub mod error;
pub mod event;
pub mod geometry;
pub mod ids;
pub mod keys;
pub mod limits;
pub mod mission;
pub mod reach;
pub mod safety;
pub mod scenario;
pub mod verdict;
pub mod world;

pub use codec::{decode, encode, Message};
pub use error::ProtocolError;

/// The protocol version every message carries in its `v` field.
pub const PROTOCOL_VERSION: u32 = 1;
