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
//! - [`grid`]: the occupancy grid of a scenario's free space and its A*
//!   planner (the agents' paths and bids, the gateway's "can the fleet get
//!   there at all"). No rapier: the only module without the `rapier`
//!   feature.
//! - [`camera`]: each robot's egocentric colour and depth image, rendered
//!   from a world state and its scenario (pure; its sizes are the shapes'):
//!   the shared world serves it, an agent's learned policy renders its own.

#[cfg(feature = "rapier")]
pub mod camera;
pub mod grid;
#[cfg(feature = "rapier")]
pub mod mirror;
#[cfg(feature = "rapier")]
pub mod shapes;

#[cfg(feature = "rapier")]
pub use mirror::{Hit, Mirror, Part, SweepSet};
