//! Issue 11's fault sequences (`fleet_sim::sequences`), each over a few
//! seeds here; `fleet-sim --sequences all --seeds 200` runs them across
//! hundreds (docs/consensus.md, "Sequences across seeds"). A run passes
//! when the world's record shows no violation, every mission completed and
//! the eight replicas agree.

use crate::common;

use fleet_sim::sequences;

#[test]
fn every_sequence_passes_on_three_seeds() {
    let mut failed = Vec::new();
    for seq in sequences::all() {
        for seed in 1..=3 {
            let (report, faults) =
                sequences::run(common::config(seed, None), &seq).expect("the run starts");
            if let Some(why) = sequences::verdict(&report) {
                failed.push(format!("{} seed {seed}: {why} (faults {faults})", seq.name));
            }
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

/// `busy` names whoever executes when the fault fires, and the report
/// records that agent (so the replay names it).
#[test]
fn a_busy_fault_names_the_executing_agent() {
    let seq = sequences::named("jammed").expect("the jammed sequence");
    let (report, faults) = sequences::run(common::config(5, None), &seq).expect("the run starts");
    assert!(faults.contains("jam busy"), "{faults}");
    let agents = common::agents();
    let jammed = report
        .faults
        .split("; ")
        .find_map(|f| f.split_once(" jam ").map(|(_, a)| a.to_string()))
        .expect("a jam was applied");
    assert!(
        agents.iter().any(|a| a.as_str() == jammed),
        "jam names {jammed:?}, not an agent ({})",
        report.faults
    );
    assert!(
        sequences::verdict(&report).is_none(),
        "{:?}",
        sequences::verdict(&report)
    );
}
