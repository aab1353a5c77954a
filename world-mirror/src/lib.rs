//! The collider code the shared world and every agent have in common, in
//! a crate of its own so that the robot binary links rapier's geometry but
//! not the simulator.
//!
//! # Layout
//! - [`shapes`]: the colliders of a scenario's fixed geometry, robots and
//!   people, built in one place so the shared world (`sim-world`) and each
//!   agent's mirror have exactly the same shapes.
//! - [`mirror`]: an agent's local rapier copy of the world, updated from
//!   the state stream, for the safety gate's look-ahead. No clock, no I/O.

pub mod mirror;
pub mod shapes;

pub use mirror::{Hit, Mirror, Part, SweepSet};
