//! The multi-process tests over real Zenoh, one test binary: each module
//! starts real processes (sim-world, the agents, the gateway) on loopback
//! ports of its own and checks one behaviour end to end.
//!
//! They were one binary per file; each of those was a release build and
//! link of zenoh, tokio and the test helpers (about 55 s of CPU apiece on
//! this machine's kind), so together they cost CI minutes. In one binary
//! libtest would run two of them at once: every test first takes
//! [`flotilla_tests::alone`], so each fleet still has the machine to itself
//! as it did in its own binary. Run one with
//! `cargo test --release --workspace --test fleet -- aisle`.
//!
//! The chaos suite in containers and the in-process safety suite stay
//! binaries of their own (`containers`, `safety_suite`): they start no
//! fleet of their own here and build in seconds.

mod aisle;
mod allocation;
mod contact_latch;
mod failover;
mod freeze;
mod gateway_input;
mod mission_chaos;
mod missions;
mod partition;
mod python_client;
mod replay;
mod security;
mod sim_world;
