//! `sim-world`: the shared rapier3d physics world every Flotilla robot lives in.
//!
//! # Layout
//! - [`world`]: the pure world model (physics, sensing, batteries, metrics),
//!   built from a [`flotilla_protocol::scenario::Scenario`]; no clock, no I/O.
//! - [`shapes`]: the colliders of a scenario, shared by the world and the
//!   mirror.
//! - [`mirror`]: an agent's local rapier copy of the world, updated from
//!   the state stream, for the safety gate's look-ahead.
//! - [`server`]: the Zenoh adapter that steps the world in (scaled) real
//!   time, publishes its state and events, applies commands and answers
//!   queries.
//! - [`scenario_file`]: loading a scenario file from disk with errors that
//!   name the file, the field and the line.

pub mod mirror;
pub mod scenario_file;
pub mod server;
pub mod shapes;
pub mod world;

pub use world::{Applied, World, WorldError};
