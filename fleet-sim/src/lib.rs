//! Flotilla's deterministic fleet simulation: the shipped agent cores, the
//! real rapier world and the real gateway logic, run in lockstep over a
//! seeded simulated network and clock. The same seed gives the same run,
//! bit for bit; a failing seed replays with a trace. Faults (kill,
//! restart with or without memory, freeze, cut, heal, loss) are events of
//! the run, and checkers judge it from the world's own record.
//!
//! # Layout
//! - [`rng`]: the run's one random source (SplitMix64).
//! - [`net`]: the simulated network — endpoints, per-link delay, jitter
//!   (reordering), loss, duplication, cuts.
//! - [`fault`]: faults as events, their text syntax and seeded schedules.
//! - [`check`]: checkers over the world's record (contacts, grasps,
//!   visits, double execution, claims, converged tables).
//! - [`fleet`]: scenarios and fleets scaled to N agents.
//! - [`sim`]: the simulation itself ([`sim::FleetSim`]) and its report.
//! - [`soak`]: a seeded stream of random missions in a scenario's words.
//! - [`sequences`]: issue 11's fault sequences as seeded schedules, to
//!   run across many seeds.
//! - [`record`]: the scripted expert's demonstrations (observation,
//!   instruction, command, outcome) for the learned policy, and their files.
//! - [`eval`]: the learned policy against the expert on held-out seeded
//!   single-step missions, judged from the world's record.
//!
//! The harness is written up in `docs/simulation.md`.

pub mod check;
pub mod eval;
pub mod fault;
pub mod fleet;
pub mod net;
pub mod randomise;
pub mod record;
pub mod rng;
pub mod sequences;
pub mod sim;
pub mod soak;

pub use sim::{FleetSim, Report, SimConfig, SimError};

/// Helpers the unit tests share.
#[cfg(test)]
pub(crate) mod testkit {
    use flotilla_protocol::scenario::Scenario;

    /// The shipped warehouse.
    pub fn warehouse() -> Scenario {
        sim_world::scenario_file::load(
            &sim_world::scenario_file::shipped_dir().join("warehouse.json"),
        )
        .expect("the shipped warehouse loads")
    }
}
