//! The operators' mission corpus (issue 14): both files load, every id
//! they name exists in the warehouse, the held-out file is a third of the
//! whole, and the language's score on each does not fall below the score
//! measured before the language was changed (a floor that only rises).
//! `mission-score` prints the misses and the figures.

use flotilla_fleet_coordinator::corpus::{self, Case, ExpectKind};
use flotilla_protocol::scenario::Scenario;
use std::collections::BTreeSet;

/// Scores measured when the corpus was written were 71.4 % and 69.7 %,
/// before any change to the language; these are the latest, on the
/// corpus with its eighth round (595 of 603, 237 of 311, rounded down). A
/// new round lowers them to what the language scores on it; a change to
/// the language may raise them, never lower them.
const FLOOR_TUNING: f64 = 98.6;
const FLOOR_HELDOUT: f64 = 76.2;

fn read(rel: &str) -> String {
    let p = format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

fn warehouse() -> Scenario {
    Scenario::from_json(&read("sim-world/scenarios/warehouse.json"))
        .unwrap_or_else(|e| panic!("the warehouse does not parse: {e}"))
}

fn cases(rel: &str) -> Vec<Case> {
    corpus::load(&read(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Every id a case names (steps, candidates) is one the warehouse has.
fn unknown_ids(sc: &Scenario, cases: &[Case]) -> Vec<String> {
    let mut known: BTreeSet<String> = BTreeSet::new();
    known.extend(sc.objects.iter().map(|o| o.id.to_string()));
    known.extend(sc.locations.iter().map(|l| l.name.to_string()));
    known.extend(sc.doors.iter().map(|d| d.id.to_string()));
    let actions = [
        "navigate", "look_for", "pick_up", "place", "open", "close", "inspect", "charge", "return",
    ];
    let mut bad = Vec::new();
    for c in cases {
        for s in &c.steps {
            let mut w = s.split(' ');
            if !w.next().is_some_and(|a| actions.contains(&a)) {
                bad.push(format!("{}: step {s:?}", c.id));
            }
            bad.extend(
                w.filter(|x| !known.contains(*x))
                    .map(|x| format!("{}: {x}", c.id)),
            );
        }
        bad.extend(
            c.candidates
                .iter()
                .filter(|x| !known.contains(*x))
                .map(|x| format!("{}: candidate {x}", c.id)),
        );
        if c.expect == ExpectKind::Plan && c.steps.is_empty() && c.template.is_none() {
            bad.push(format!("{}: a plan with neither steps nor template", c.id));
        }
    }
    bad
}

#[test]
fn the_corpus_names_only_what_the_warehouse_has_and_holds_a_third_out() {
    let sc = warehouse();
    let tuning = cases("mission/corpus/tuning.jsonl");
    let heldout = cases("mission/corpus/heldout.jsonl");
    let total = tuning.len() + heldout.len();
    assert!(total >= 150, "{total} cases, under 150");
    assert!(
        3 * heldout.len() >= total,
        "held out {} of {total}",
        heldout.len()
    );
    let mut ids = BTreeSet::new();
    for c in tuning.iter().chain(&heldout) {
        assert!(ids.insert(c.id.clone()), "id {} twice", c.id);
    }
    let bad = unknown_ids(
        &sc,
        &tuning.iter().chain(&heldout).cloned().collect::<Vec<_>>(),
    );
    assert!(bad.is_empty(), "unknown names: {bad:?}");
}

#[test]
fn the_language_scores_no_lower_than_when_the_corpus_was_written() {
    let sc = warehouse();
    for (rel, floor) in [
        ("mission/corpus/tuning.jsonl", FLOOR_TUNING),
        ("mission/corpus/heldout.jsonl", FLOOR_HELDOUT),
    ] {
        let r = corpus::score(&sc, &cases(rel));
        let pct = corpus::percent(&r);
        let missed: Vec<String> = r
            .iter()
            .filter_map(|s| {
                s.miss
                    .as_ref()
                    .map(|m| format!("{} {:?}: {m}; got {}", s.case.id, s.case.text, s.answer))
            })
            .collect();
        println!("{rel}: {pct:.1} % ({} missed)", missed.len());
        assert!(
            pct + 1e-9 >= floor,
            "{rel}: {pct:.1} %, under the floor of {floor} %; missed:\n{}",
            missed.join("\n")
        );
    }
}
