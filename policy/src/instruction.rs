//! The step's instruction in words, as the policy reads it and the
//! demonstrations record it: from the scenario's own names and colours.

use flotilla_protocol::alloc::{Action, TaskSpec};
use flotilla_protocol::scenario::Scenario;

/// The instruction a person would give for `spec`, in the scenario's
/// words: "pick up the blue cup", "place the blue cup at the table",
/// "go to the kitchen", "open door-exit".
pub fn instruction(spec: &TaskSpec, scenario: &Scenario) -> String {
    let target = spec.target.as_deref().unwrap_or_default();
    let object = || {
        scenario
            .objects
            .iter()
            .find(|o| o.id.as_str() == target)
            .map(|o| format!("the {} {}", o.colour, o.kind))
            .unwrap_or_else(|| target.to_string())
    };
    let place = |p: &str| format!("the {}", p.replace('_', " "));
    match spec.action {
        Action::Navigate => format!("go to {}", place(target)),
        Action::Inspect => format!("inspect {}", place(target)),
        Action::LookFor => format!("look for {}", object()),
        Action::PickUp => format!("pick up {}", object()),
        Action::Place => format!(
            "place {} at {}",
            object(),
            place(spec.destination.as_deref().unwrap_or("its destination"))
        ),
        Action::Open => format!("open {target}"),
        Action::Close => format!("close {target}"),
        Action::Charge => "go and charge".to_string(),
        Action::Return => "return to the dock".to_string(),
    }
}
