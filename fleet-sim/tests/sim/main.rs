//! The fleet simulation's tests, one test binary (each file was its own,
//! and each a release build and link of the agent, the world and rapier):
//! determinism, faults, anti-entropy, progress leases, blocked robots,
//! issue 11's sequences, every warehouse object carried, the aisle lease
//! and the `fleet-sim` command line. Every run is simulated time on a
//! seeded network, so two at once (libtest's default here) cannot disturb
//! each other's figures. One module:
//! `cargo test --release --workspace --test sim -- faults::`.

mod common;

mod aisle;
mod blocked;
mod cli;
mod determinism;
mod entropy;
mod every_object;
mod faults;
mod limits;
mod policy;
mod progress;
mod same_object;
mod sequences;
