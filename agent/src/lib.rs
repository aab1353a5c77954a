//! A Flotilla robot agent: weighted-consensus task allocation over Zenoh
//! and execution of the committed task through a controller.
//!
//! # Layout
//! - [`config`]: the fleet file (roles, weights, proficiencies).
//! - [`hungarian`]: the optimal assignment solver proposals use.
//! - [`consensus`]: quorum rules, proposer choice, proposal building,
//!   validation and vote counting — pure functions.
//! - [`table`]: one agent's copy of the task table and its merge rules.
//! - [`entropy`]: anti-entropy, a pull when a peer's table digest differs.
//! - [`planner`]: occupancy grid and A* over the scenario's free space.
//! - [`controller`]: the [`controller::Controller`] trait and the scripted
//!   expert controllers.
//! - [`vla`]: the learned policy (`--policy vla`) behind the same trait,
//!   the expert beside it as its navigation stack and fallback.
//! - [`clock`]: [`clock::Time`], the time every part is told (never reads).
//! - [`view`]: the agent's view of the world (scenario, latest snapshot).
//! - [`membership`]: liveliness, sight of a quorum, proposer, re-sync.
//! - [`allocation`]: bids, the proposer's rounds, votes.
//! - [`execution`]: the task in hand and its controller, the dock trip.
//! - [`gate`]: the motion safety gate, a pure function of a command and
//!   the world.
//! - [`guard`]: mirror + gate + contact latch + audits: the one way a
//!   robot command is made (the agent and every simulation use it).
//! - [`core`]: the agent's state machine composing the parts above (clock
//!   passed in, no I/O).
//! - [`node`]: the Zenoh adapter around the core.
//!
//! The protocol is written up in `docs/consensus.md`.

pub mod allocation;
pub mod clock;
pub mod config;
pub mod consensus;
pub mod controller;
pub mod core;
pub mod entropy;
pub mod execution;
pub mod gate;
pub mod guard;
pub mod hungarian;
pub mod membership;
pub mod node;
pub mod noise;
pub mod planner;
pub mod table;
pub mod timing;
pub mod traffic;
pub mod view;
pub mod vla;
