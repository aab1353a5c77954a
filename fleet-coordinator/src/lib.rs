//! `fleet-coordinator`, Flotilla's mission gateway: users send missions in
//! plain language through a Zenoh query; the gateway parses them (with
//! `flotilla-mission`), stores them durably, announces their tasks to the
//! agents, follows the fleet's commits and completions, and answers status,
//! list and cancel queries while publishing progress events.
//!
//! - [`intake`]: the gateway's logic, no I/O: a request goes one way,
//!   text → plan → verdict (`flotilla_mission::understand`) → the world's
//!   reach check → the stored mission → the reply.
//! - [`lifecycle`]: a mission's states as the fleet works on it.
//! - [`corpus`]: the mission language scored against operators' missions.
//! - [`reach`]: whether the fleet can get to a mission's places at all
//!   with the doors as they are (a refusal naming the closed door if not).
//! - [`store`]: the redb mission store.
//! - [`node`]: the Zenoh adapter.

pub mod corpus;
pub mod intake;
pub mod lifecycle;
pub mod node;
pub mod reach;
pub mod store;

/// Test helpers shared by the modules' tests.
#[cfg(test)]
pub(crate) mod testkit {
    use flotilla_protocol::scenario::Scenario;

    /// A shipped scenario of sim-world by name (`tiny`, `warehouse`).
    pub fn shipped(name: &str) -> Scenario {
        let path = format!(
            "{}/../sim-world/scenarios/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(path).expect("the shipped scenario is there");
        Scenario::from_json(&text).expect("the shipped scenario parses")
    }
}
