//! A Flotilla robot agent: weighted-consensus task allocation over Zenoh
//! and execution of the committed task through a controller.
//!
//! # Layout
//! - [`config`]: the fleet file (roles, weights, proficiencies).
//! - [`hungarian`]: the optimal assignment solver proposals use.
//! - [`consensus`]: quorum rules, proposer choice, proposal building,
//!   validation and vote counting — pure functions.
//! - [`table`]: one agent's copy of the task table and its merge rules.
//! - [`planner`]: occupancy grid and A* over the scenario's free space.
//! - [`controller`]: the [`controller::Controller`] trait and the scripted
//!   expert controllers.
//! - [`core`]: the agent's state machine (clock passed in, no I/O).
//! - [`node`]: the Zenoh adapter around the core.
//!
//! The protocol is written up in `docs/consensus.md`.

pub mod config;
pub mod consensus;
pub mod controller;
pub mod core;
pub mod gate;
pub mod hungarian;
pub mod node;
pub mod planner;
pub mod table;
