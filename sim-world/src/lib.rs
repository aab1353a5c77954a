//! `sim-world`: the shared rapier3d physics world every Flotilla robot lives in.
//!
//! # Layout
//! - [`world`]: the pure world model (physics, sensing, batteries, metrics),
//!   built from a [`flotilla_protocol::scenario::Scenario`]; no clock, no I/O.
//! - [`shapes`], [`mirror`] and [`camera`]: re-exported from
//!   `flotilla-world-mirror`, the crate the world and the agents share (the
//!   colliders of a scenario, an agent's rapier copy of the world for the
//!   gate's look-ahead, and each robot's egocentric colour and depth image,
//!   which the world serves and a learned policy renders for itself).
//! - [`server`]: the Zenoh adapter that steps the world in (scaled) real
//!   time, publishes its state and events, applies commands and answers
//!   queries.
//! - [`watchdog`]: stops a robot whose commands went stale (the server
//!   and the fleet simulation share it).
//! - [`scenario_file`]: loading a scenario file from disk with errors that
//!   name the file, the field and the line.

#[cfg(test)]
mod camera_tests;
pub mod scenario_file;
pub mod server;
pub mod watchdog;
pub mod world;

pub use world_mirror::{camera, mirror, shapes};

pub use world::{Applied, World, WorldError};
