//! `sim-world`: the shared rapier3d physics world every Flotilla robot lives in.
//!
//! # Layout
//! - [`world`]: the pure world model (physics, sensing, batteries, metrics),
//!   built from a [`flotilla_protocol::scenario::Scenario`]; no clock, no I/O.
//! - [`server`]: the Zenoh adapter that steps the world in (scaled) real
//!   time, publishes its state and events, applies commands and answers
//!   queries.
//! - [`scenario_file`]: loading a scenario file from disk with errors that
//!   name the file, the field and the line.

pub mod scenario_file;
pub mod server;
pub mod world;

pub use world::{Applied, World, WorldError};
