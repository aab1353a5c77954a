//! The mission parser against the shipped scenarios: a table of missions
//! with the plans (or errors) they must give, and property tests that the
//! parser never panics and that every plan it returns is executable.

use flotilla_mission::parser::{parse, ParseError, Plan, MAX_TEXT_BYTES};
use flotilla_mission::templates;
use flotilla_mission::vocab::Vocabulary;
use flotilla_protocol::alloc::{Action, Capability};
use flotilla_protocol::scenario::Scenario;
use proptest::prelude::*;
use std::sync::OnceLock;

const TINY: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sim-world/scenarios/tiny.json"
));
const WAREHOUSE: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sim-world/scenarios/warehouse.json"
));

fn vocab(text: &str) -> Vocabulary {
    match Scenario::from_json(text) {
        Ok(s) => Vocabulary::from_scenario(&s),
        Err(e) => panic!("shipped scenario does not parse: {e}"),
    }
}

fn tiny() -> &'static Vocabulary {
    static V: OnceLock<Vocabulary> = OnceLock::new();
    V.get_or_init(|| vocab(TINY))
}

fn warehouse() -> &'static Vocabulary {
    static V: OnceLock<Vocabulary> = OnceLock::new();
    V.get_or_init(|| vocab(WAREHOUSE))
}

use Action::{Charge, Close, Inspect, LookFor, Navigate, Open, PickUp, Place, Return};
const M: Capability = Capability::Mobility;
const O: Capability = Capability::ObjectManipulation;

/// An expected step: action, target, destination ("" = none), capability,
/// deps, same_robot_as_dep.
type S = (
    Action,
    &'static str,
    &'static str,
    Capability,
    &'static [usize],
    bool,
);

#[derive(Debug)]
enum Expect {
    /// The steps, and the template named (if any).
    Plan(Vec<S>, Option<&'static str>),
    /// `ambiguous`, with exactly these candidate ids (in this order).
    Ambiguous(&'static [&'static str]),
    /// `unknown_word` naming the word, with this first suggestion.
    Unknown(&'static str, &'static str),
    /// An error of this kind whose message contains the text.
    Error(&'static str, &'static str),
}

#[derive(Clone, Copy, Debug)]
enum Sc {
    Tiny,
    Ware,
}

use Expect::*;
use Sc::{Tiny, Ware};

fn plan(steps: Vec<S>) -> Expect {
    Plan(steps, None)
}

/// Static one-element slices `[i]`, for chains built by [`carry`].
const IDX: [usize; 32] = {
    let mut a = [0; 32];
    let mut i = 0;
    while i < 32 {
        a[i] = i;
        i += 1;
    }
    a
};

fn one(i: usize) -> &'static [usize] {
    &IDX[i..i + 1]
}

/// look_for, pick_up, navigate, place of one object, its first step at
/// index `at`, after `deps`.
fn carry(obj: &'static str, to: &'static str, at: usize, deps: &'static [usize]) -> Vec<S> {
    vec![
        (LookFor, obj, "", M, deps, false),
        (PickUp, obj, "", O, one(at), false),
        (Navigate, to, "", M, one(at + 1), true),
        (Place, obj, to, O, one(at + 2), true),
    ]
}

fn cases() -> Vec<(Sc, &'static str, Expect)> {
    vec![
        // ---- the five capstones, on tiny (every object unique) ----
        (Tiny, "Go to the kitchen", plan(vec![(Navigate, "kitchen", "", M, &[], false)])),
        (Tiny, "Find the book", plan(vec![(LookFor, "book-1", "", M, &[], false)])),
        (
            Tiny,
            "Pick up the cup and place it on the table",
            plan(vec![
                (LookFor, "cup-1", "", M, &[], false),
                (PickUp, "cup-1", "", O, &[0], false),
                (Navigate, "table", "", M, &[1], true),
                (Place, "cup-1", "table", O, &[2], true),
            ]),
        ),
        (
            Tiny,
            "Clean the room",
            plan(vec![
                (Navigate, "kitchen", "", M, &[], false),
                (LookFor, "book-1", "", M, &[0], false),
                (PickUp, "book-1", "", O, &[1], false),
                (Place, "book-1", "shelf-a", O, &[2], true),
                (LookFor, "box-1", "", M, &[0], false),
                (PickUp, "box-1", "", O, &[4], false),
                (Place, "box-1", "shelf-a", O, &[5], true),
            ]),
        ),
        (
            Tiny,
            "Open the door and go outside",
            plan(vec![
                (Open, "door-exit", "", O, &[], false),
                (Navigate, "outside", "", M, &[0], false),
            ]),
        ),
        // ---- verbs and synonyms ----
        (Tiny, "drive to the yard", plan(vec![(Navigate, "outside", "", M, &[], false)])),
        (Tiny, "Navigate to the inspection bay!", plan(vec![(Navigate, "inspection-bay", "", M, &[], false)])),
        (Tiny, "please robot, move to shelf-a", plan(vec![(Navigate, "shelf-a", "", M, &[], false)])),
        (Tiny, "locate the box", plan(vec![(LookFor, "box-1", "", M, &[], false)])),
        (Tiny, "look for the cup", plan(vec![(LookFor, "cup-1", "", M, &[], false)])),
        (Tiny, "search for the book", plan(vec![(LookFor, "book-1", "", M, &[], false)])),
        (Tiny, "where is the box?", plan(vec![(LookFor, "box-1", "", M, &[], false)])),
        (
            Tiny,
            "grab the book",
            plan(vec![(LookFor, "book-1", "", M, &[], false), (PickUp, "book-1", "", O, &[0], false)]),
        ),
        (
            Tiny,
            "fetch the cup",
            plan(vec![(LookFor, "cup-1", "", M, &[], false), (PickUp, "cup-1", "", O, &[0], false)]),
        ),
        (
            Tiny,
            "pick the box up",
            plan(vec![(LookFor, "box-1", "", M, &[], false), (PickUp, "box-1", "", O, &[0], false)]),
        ),
        (Tiny, "bring the book to the kitchen", plan(carry("book-1", "kitchen", 0, &[]))),
        (Tiny, "deliver the box to the table", plan(carry("box-1", "table", 0, &[]))),
        (Tiny, "take the cup to the packing station", plan(carry("cup-1", "packing-station", 0, &[]))),
        (Tiny, "drop off the book at the yard", plan(carry("book-1", "outside", 0, &[]))),
        (Tiny, "pick up the book and place it outside", plan(carry("book-1", "outside", 0, &[]))),
        (Ware, "take the green book outdoors", plan(carry("book-1", "outside", 0, &[]))),
        (Tiny, "put the book away", plan(carry("book-1", "shelf-a", 0, &[]))),
        (Tiny, "close the door", plan(vec![(Close, "door-exit", "", O, &[], false)])),
        (Tiny, "shut door-exit", plan(vec![(Close, "door-exit", "", O, &[], false)])),
        (Tiny, "inspect the kitchen", plan(vec![(Inspect, "kitchen", "", M, &[], false)])),
        (Tiny, "scan the yard", plan(vec![(Inspect, "outside", "", M, &[], false)])),
        (Tiny, "search the kitchen", plan(vec![(Inspect, "kitchen", "", M, &[], false)])),
        (Tiny, "recharge your battery", plan(vec![(Charge, "", "", M, &[], false)])),
        (Tiny, "go home", plan(vec![(Return, "", "", M, &[], false)])),
        (Tiny, "return to the dock", plan(vec![(Return, "", "", M, &[], false)])),
        (Tiny, "go to the dock", plan(vec![(Navigate, "charging-dock", "", M, &[], false)])),
        (Tiny, "go find the book", plan(vec![(LookFor, "book-1", "", M, &[], false)])),
        // ---- several clauses ----
        (
            Tiny,
            "pick up the cup, then go to the kitchen, then put it on the table",
            plan(vec![
                (LookFor, "cup-1", "", M, &[], false),
                (PickUp, "cup-1", "", O, &[0], false),
                (Navigate, "kitchen", "", M, &[1], true),
                (Navigate, "table", "", M, &[2], true),
                (Place, "cup-1", "table", O, &[3], true),
            ]),
        ),
        (
            Tiny,
            "go to the yard, after that come back",
            plan(vec![(Navigate, "outside", "", M, &[], false), (Return, "", "", M, &[0], false)]),
        ),
        (
            Tiny,
            "open the door, go outside and close the door",
            plan(vec![
                (Open, "door-exit", "", O, &[], false),
                (Navigate, "outside", "", M, &[0], false),
                (Close, "door-exit", "", O, &[1], false),
            ]),
        ),
        (
            Tiny,
            "survey the kitchen and the yard then go home",
            plan(vec![
                (Inspect, "kitchen", "", M, &[], false),
                (Inspect, "outside", "", M, &[0], false),
                (Return, "", "", M, &[1], false),
            ]),
        ),
        (
            Tiny,
            "take the cup to the kitchen and charge at the dock",
            plan({
                let mut v = carry("cup-1", "kitchen", 0, &[]);
                v.push((Charge, "", "", M, &[3], false));
                v
            }),
        ),
        (
            Tiny,
            "Bring the book to the kitchen. Then bring it back.",
            plan({
                let mut v = carry("book-1", "kitchen", 0, &[]);
                v.extend(carry("book-1", "inspection-bay", 4, &[3]));
                v
            }),
        ),
        (
            Tiny,
            "pick up the box and go to the table and drop it there",
            plan(vec![
                (LookFor, "box-1", "", M, &[], false),
                (PickUp, "box-1", "", O, &[0], false),
                (Navigate, "table", "", M, &[1], true),
                // Already at the table: no second navigate.
                (Place, "box-1", "table", O, &[2], true),
            ]),
        ),
        (
            Tiny,
            "pick up the cup and the book and put them on the table",
            plan(vec![
                (LookFor, "cup-1", "", M, &[], false),
                (PickUp, "cup-1", "", O, &[0], false),
                (LookFor, "book-1", "", M, &[], false),
                (PickUp, "book-1", "", O, &[2], false),
                (Navigate, "table", "", M, &[1], true),
                (Place, "cup-1", "table", O, &[4], true),
                (Navigate, "table", "", M, &[3], true),
                (Place, "book-1", "table", O, &[6], true),
            ]),
        ),
        (
            Tiny,
            "go to the kitchen pick up the cup",
            plan(vec![
                (Navigate, "kitchen", "", M, &[], false),
                (LookFor, "cup-1", "", M, &[0], false),
                (PickUp, "cup-1", "", O, &[1], false),
            ]),
        ),
        (Tiny, "return the cup", plan(carry("cup-1", "shelf-a", 0, &[]))),
        (Ware, "search the kitchen for the bottle", plan(vec![(LookFor, "bottle-1", "", M, &[], false)])),
        // ---- a verb carries over to a clause without one ----
        (
            Tiny,
            "pick up the cup and then the book",
            plan(vec![
                (LookFor, "cup-1", "", M, &[], false),
                (PickUp, "cup-1", "", O, &[0], false),
                (LookFor, "book-1", "", M, &[1], false),
                (PickUp, "book-1", "", O, &[2], false),
            ]),
        ),
        (
            Ware,
            "go to the kitchen and then shelf b",
            plan(vec![(Navigate, "kitchen", "", M, &[], false), (Navigate, "shelf-b", "", M, &[0], false)]),
        ),
        (Tiny, "charge, then the cup", Error("unexpected", "a verb to start the step")),
        // ---- ambiguity, answered not guessed (warehouse: 3 cups, 2 books) ----
        (Ware, "pick up the cup", Ambiguous(&["cup-blue", "cup-white", "cup-red"])),
        (Ware, "Find the book", Ambiguous(&["book-1", "book-2"])),
        (Ware, "bring the cup to the table", Ambiguous(&["cup-blue", "cup-white", "cup-red"])),
        (Ware, "open the door", Ambiguous(&["door-exit", "door-kitchen"])),
        // the place named next does not single out a door (both over 6 m)
        (Ware, "open the door and go to the inspection bay", Ambiguous(&["door-exit", "door-kitchen"])),
        (Ware, "go to the shelf", Ambiguous(&["shelf-a", "shelf-b", "shelf-c", "shelf-d"])),
        (Ware, "find the blue one", Ambiguous(&["box-blue", "cup-blue"])),
        (Ware, "bring both cups to the table", Ambiguous(&["cup-blue", "cup-white", "cup-red"])),
        (Ware, "find the box on shelf a", Ambiguous(&["box-1", "box-2"])),
        // ---- settled ambiguity ----
        (
            Ware,
            "pick up the red cup",
            plan(vec![(LookFor, "cup-red", "", M, &[], false), (PickUp, "cup-red", "", O, &[0], false)]),
        ),
        (Ware, "pick up the cup in the kitchen and place it on shelf b", plan(carry("cup-red", "shelf-b", 0, &[]))),
        (Ware, "put the cup on the table on shelf b", plan(carry("cup-red", "shelf-b", 0, &[]))),
        (Ware, "find the cup near shelf b", plan(vec![(LookFor, "cup-blue", "", M, &[], false)])),
        (Ware, "find the nearest cup", plan(vec![(LookFor, "cup-blue", "", M, &[], false)])),
        (
            Ware,
            "go to the packing station and pick up the nearest cup",
            plan(vec![
                (Navigate, "packing-station", "", M, &[], false),
                (LookFor, "cup-white", "", M, &[0], false),
                (PickUp, "cup-white", "", O, &[1], false),
            ]),
        ),
        (Ware, "find the cup closest to the kitchen", plan(vec![(LookFor, "cup-red", "", M, &[], false)])),
        (Ware, "find the yellow book", plan(vec![(LookFor, "book-2", "", M, &[], false)])),
        (Ware, "find book 2", plan(vec![(LookFor, "book-2", "", M, &[], false)])),
        (Ware, "find the heavy crate", plan(vec![(LookFor, "crate-heavy", "", M, &[], false)])),
        (Ware, "find a cup", plan(vec![(LookFor, "cup-blue", "", M, &[], false)])),
        (Ware, "move box 1 to shelf c", plan(carry("box-1", "shelf-c", 0, &[]))),
        (
            Ware,
            "open the exit door and go outside, then return home",
            plan(vec![
                (Open, "door-exit", "", O, &[], false),
                (Navigate, "outside", "", M, &[0], false),
                (Return, "", "", M, &[1], false),
            ]),
        ),
        (
            Ware,
            "open the kitchen door and close it",
            plan(vec![(Open, "door-kitchen", "", O, &[], false), (Close, "door-kitchen", "", O, &[0], false)]),
        ),
        (Ware, "close the door to the kitchen", plan(vec![(Close, "door-kitchen", "", O, &[], false)])),
        // pragmatics: the door by the place the mission goes to next
        (
            Ware,
            "open the door and head outside",
            plan(vec![(Open, "door-exit", "", O, &[], false), (Navigate, "outside", "", M, &[0], false)]),
        ),
        (
            Ware,
            "open the door, then bring the red cup to the kitchen table",
            plan([vec![(Open, "door-kitchen", "", O, &[] as &[usize], false)], carry("cup-red", "table", 1, &[0])].concat()),
        ),
        (Ware, "go to the kitchen table", plan(vec![(Navigate, "table", "", M, &[], false)])),
        (Ware, "go to rack b", plan(vec![(Navigate, "shelf-b", "", M, &[], false)])),
        (Ware, "go to the nearest shelf", plan(vec![(Navigate, "shelf-d", "", M, &[], false)])),
        // ---- plurals and quantifiers ----
        (
            Ware,
            "bring all the boxes on shelf a to the packing station",
            plan({
                let mut v = carry("box-1", "packing-station", 0, &[]);
                v.extend(carry("box-2", "packing-station", 4, &[]));
                v
            }),
        ),
        (
            Ware,
            "bring two cups to the table",
            plan({
                let mut v = carry("cup-blue", "table", 0, &[]);
                v.extend(carry("cup-white", "table", 4, &[]));
                v
            }),
        ),
        (
            Ware,
            "find all items on shelf d",
            plan(vec![(LookFor, "box-blue", "", M, &[], false), (LookFor, "cube-red", "", M, &[], false)]),
        ),
        (
            Ware,
            "collect 2 boxes from shelf a",
            plan(vec![
                (LookFor, "box-1", "", M, &[], false),
                (PickUp, "box-1", "", O, &[0], false),
                (LookFor, "box-2", "", M, &[], false),
                (PickUp, "box-2", "", O, &[2], false),
            ]),
        ),
        (
            Ware,
            "pick up both boxes on shelf a and put them on the packing station",
            plan(vec![
                (LookFor, "box-1", "", M, &[], false),
                (PickUp, "box-1", "", O, &[0], false),
                (LookFor, "box-2", "", M, &[], false),
                (PickUp, "box-2", "", O, &[2], false),
                (Navigate, "packing-station", "", M, &[1], true),
                (Place, "box-1", "packing-station", O, &[4], true),
                (Navigate, "packing-station", "", M, &[3], true),
                (Place, "box-2", "packing-station", O, &[6], true),
            ]),
        ),
        (
            Ware,
            "inspect all the shelves",
            plan(vec![
                (Inspect, "shelf-a", "", M, &[], false),
                (Inspect, "shelf-b", "", M, &[0], false),
                (Inspect, "shelf-c", "", M, &[1], false),
                (Inspect, "shelf-d", "", M, &[2], false),
            ]),
        ),
        (
            Ware,
            "open all doors",
            plan(vec![(Open, "door-exit", "", O, &[], false), (Open, "door-kitchen", "", O, &[0], false)]),
        ),
        (Ware, "pick up four cups", Error("not_found", "only 3 cups")),
        (Ware, "find the boxes on the table", Error("not_found", "no box on table")),
        // ---- clean, per item ----
        (
            Ware,
            "clean the kitchen",
            plan(vec![
                (Navigate, "kitchen", "", M, &[], false),
                (LookFor, "book-2", "", M, &[0], false),
                (PickUp, "book-2", "", O, &[1], false),
                (Place, "book-2", "shelf-d", O, &[2], true),
                (LookFor, "bottle-1", "", M, &[0], false),
                (PickUp, "bottle-1", "", O, &[4], false),
                (Place, "bottle-1", "shelf-d", O, &[5], true),
                (LookFor, "cup-red", "", M, &[0], false),
                (PickUp, "cup-red", "", O, &[7], false),
                (Place, "cup-red", "shelf-d", O, &[8], true),
            ]),
        ),
        (
            Ware,
            "clean the room",
            plan(vec![
                (Navigate, "room", "", M, &[], false),
                (LookFor, "part-2", "", M, &[0], false),
                (PickUp, "part-2", "", O, &[1], false),
                (Place, "part-2", "shelf-c", O, &[2], true),
                (LookFor, "cup-white", "", M, &[0], false),
                (PickUp, "cup-white", "", O, &[4], false),
                (Place, "cup-white", "shelf-a", O, &[5], true),
            ]),
        ),
        (Ware, "clean shelf b", Error("not_found", "no loose graspable object at shelf-b")),
        // ---- templates ----
        (
            Ware,
            "Organize the warehouse inventory by priority and prepare high-priority items for shipping",
            Plan(
                vec![
                    (Inspect, "shelf-a", "", O, &[], false),
                    (Inspect, "inspection-bay", "", Capability::TechnicalAnalysis, &[0], false),
                    (Inspect, "packing-station", "", O, &[1], false),
                ],
                Some("warehouse/organize"),
            ),
        ),
        (
            Ware,
            "take inventory of the warehouse, then go home",
            Plan(
                vec![
                    (Inspect, "shelf-a", "", Capability::EnvironmentMapping, &[], false),
                    (Inspect, "inspection-bay", "", Capability::QualityAssessment, &[0], false),
                    (Inspect, "inspection-bay", "", Capability::TechnicalAnalysis, &[1], false),
                    (Return, "", "", M, &[2], false),
                ],
                Some("warehouse/inventory"),
            ),
        ),
        (
            Ware,
            "assemble the parts and inspect the products",
            Plan(
                vec![
                    (Inspect, "shelf-a", "", O, &[], false),
                    (Inspect, "inspection-bay", "", Capability::PrecisionManipulation, &[0], false),
                    (Inspect, "inspection-bay", "", Capability::QualityAssessment, &[1], false),
                ],
                Some("manufacturing/assemble"),
            ),
        ),
        (
            Ware,
            "run a visual inspection of the products at the packing station",
            Plan(
                vec![
                    (Inspect, "packing-station", "", Capability::AnomalyDetection, &[], false),
                    (Inspect, "packing-station", "", Capability::PrecisionManipulation, &[0], false),
                    (Inspect, "packing-station", "", Capability::TechnicalAnalysis, &[1], false),
                ],
                Some("manufacturing/inspect"),
            ),
        ),
        (
            Ware,
            "go to the kitchen and then scan and catalog all items on shelf b",
            Plan(
                vec![
                    (Navigate, "kitchen", "", M, &[], false),
                    (Inspect, "shelf-b", "", Capability::EnvironmentMapping, &[0], false),
                    (Inspect, "inspection-bay", "", Capability::QualityAssessment, &[1], false),
                    (Inspect, "inspection-bay", "", Capability::TechnicalAnalysis, &[2], false),
                ],
                Some("warehouse/inventory"),
            ),
        ),
        (Ware, "organize the warehouse and take inventory", Error("two_templates", "warehouse/inventory")),
        (Ware, "organize the cups", Error("unexpected", "\"cups\"")),
        // ---- unknown words ----
        (Ware, "go to the kitchn", Unknown("kitchn", "kitchen")),
        (Ware, "grabb the red cup", Unknown("grabb", "grab")),
        (Tiny, "pik up the cup", Unknown("pik", "pick")),
        (Tiny, "bring the book to the shelv", Unknown("shelv", "shelf")),
        (Tiny, "go to the kitchen and opne the door", Unknown("opne", "open")),
        // ---- errors ----
        (Tiny, "", Error("empty", "empty")),
        (Tiny, "   \n\t ", Error("empty", "empty")),
        (Tiny, "place it on the table", Error("incomplete", "what \"it\" refers to")),
        (Tiny, "place the cup", Error("incomplete", "where to place it")),
        (Tiny, "go to", Error("incomplete", "a place to go to")),
        (Tiny, "pick up", Error("incomplete", "what to pick")),
        (Tiny, "clean up", Error("incomplete", "which place to clean")),
        (Tiny, "go to the cup", Error("unexpected", "\"cup\"")),
        (Tiny, "the cup", Error("unexpected", "a verb")),
        (Tiny, "charge at the kitchen", Error("unexpected", "the dock (charging-dock)")),
        (Tiny, "grab the blue cup", Error("not_found", "no blue cup")),
        (Ware, "pick up the cup 7", Error("not_found", "no cup-7")),
        (Ware, "find the purple cup", Error("not_found", "no purple cup")),
        (Ware, "inspect the cup", Error("unexpected", "a place to inspect")),
        (Tiny, "go to the kitchen and here", Error("not_found", "does not know where you are")),
    ]
}

fn check(sc: Sc, text: &str, want: &Expect) -> Result<(), String> {
    let v = match sc {
        Tiny => tiny(),
        Ware => warehouse(),
    };
    let got = parse(text, v);
    let fail = |why: String| Err(format!("{text:?} on {sc:?}: {why}\n  got {got:#?}"));
    match (want, &got) {
        (Plan(steps, template), Ok(plan)) => {
            let actual: Vec<(Action, String, String, Capability, Vec<usize>, bool)> = plan
                .steps
                .iter()
                .map(|s| {
                    (
                        s.action,
                        s.target.clone().unwrap_or_default(),
                        s.destination.clone().unwrap_or_default(),
                        s.capability,
                        s.deps.clone(),
                        s.same_robot_as_dep,
                    )
                })
                .collect();
            let expected: Vec<(Action, String, String, Capability, Vec<usize>, bool)> = steps
                .iter()
                .map(|(a, t, d, c, deps, same)| {
                    (*a, t.to_string(), d.to_string(), *c, deps.to_vec(), *same)
                })
                .collect();
            if actual != expected {
                return fail(format!(
                    "steps differ\n  want {expected:#?}\n  have {actual:#?}"
                ));
            }
            if plan.template.as_deref() != *template {
                return fail(format!("template {:?}, want {template:?}", plan.template));
            }
            if plan.steps.iter().any(|s| s.clause.is_empty()) {
                return fail("a step without its clause".into());
            }
            Ok(())
        }
        (Ambiguous(ids), Err(ParseError::Ambiguous { candidates, .. })) => {
            let got_ids: Vec<&str> = candidates.iter().map(|c| c.id.as_str()).collect();
            if got_ids != *ids {
                return fail(format!("candidates {got_ids:?}, want {ids:?}"));
            }
            if candidates.iter().any(|c| !c.description.contains('(')) {
                return fail("a candidate description without its position".into());
            }
            Ok(())
        }
        (
            Unknown(word, first),
            Err(
                e @ ParseError::UnknownWord {
                    word: w,
                    suggestions,
                },
            ),
        ) => {
            if w != word || suggestions.first().map(String::as_str) != Some(*first) {
                return fail(format!("want {word:?} with first suggestion {first:?}"));
            }
            let msg = e.to_string();
            if !msg.contains(&format!("{word:?}")) || !msg.contains(&format!("{first:?}")) {
                return fail(format!("message {msg:?} does not name both words"));
            }
            Ok(())
        }
        (Error(kind, text_part), Err(e)) => {
            if e.kind() != *kind {
                return fail(format!("kind {}, want {kind}", e.kind()));
            }
            if !e.to_string().contains(text_part) {
                return fail(format!("message {:?} lacks {text_part:?}", e.to_string()));
            }
            if e.hint().is_empty() {
                return fail("no hint".into());
            }
            Ok(())
        }
        _ => fail(format!("want {want:?}")),
    }
}

#[test]
fn mission_table() {
    let cases = cases();
    assert!(cases.len() >= 40, "the table has {} cases", cases.len());
    let failures: Vec<String> = cases
        .iter()
        .filter_map(|(sc, text, want)| check(*sc, text, want).err())
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// tiny.json changed by `edit` (a JSON value edit).
fn tiny_with(edit: impl FnOnce(&mut serde_json::Value)) -> Vocabulary {
    let mut v: serde_json::Value = serde_json::from_str(TINY).expect("tiny.json is JSON");
    edit(&mut v);
    vocab(&v.to_string())
}

#[test]
fn objects_that_cannot_be_grasped_are_refused_by_name_and_skipped_in_quantities() {
    let v = tiny_with(|s| s["objects"][1]["graspable"] = serde_json::Value::Bool(false));
    assert_eq!(
        parse("pick up the book", &v),
        Err(ParseError::NotGraspable {
            object: "book-1".into()
        })
    );
    let found = parse("find the book", &v).expect("finding needs no grasp");
    assert_eq!(found.steps[0].target.as_deref(), Some("book-1"));
    let all = parse("pick up everything", &v).expect("parses");
    let targets: Vec<&str> = all
        .steps
        .iter()
        .filter_map(|s| s.target.as_deref())
        .collect();
    assert!(!targets.contains(&"book-1"), "{targets:?}");
    assert!(
        targets.contains(&"cup-1") && targets.contains(&"box-1"),
        "{targets:?}"
    );
    let clean = parse("clean the room", &v).expect("parses");
    assert!(clean
        .steps
        .iter()
        .all(|s| s.target.as_deref() != Some("book-1")));
}

#[test]
fn without_shelves_put_away_is_not_found_and_templates_fall_back_to_the_dock() {
    let v = tiny_with(|s| {
        if let Some(locs) = s["locations"].as_array_mut() {
            locs.retain(|l| l["kind"] != "shelf");
        }
    });
    let e = parse("put the book away", &v).unwrap_err();
    assert_eq!(e.kind(), "not_found");
    assert!(e.to_string().contains("shelf"), "{e}");
    let plan = parse("take inventory", &v).expect("parses");
    assert_eq!(plan.steps[0].target.as_deref(), Some("charging-dock"));
    assert_eq!(plan.steps[1].target.as_deref(), Some("inspection-bay"));
}

#[test]
fn a_mission_over_the_step_limit_is_too_complex() {
    let text = "find all items and ".repeat(19);
    let e = parse(&text, warehouse()).unwrap_err();
    assert_eq!(e.kind(), "too_complex", "{e}");
    assert!(parse(&"find all items and ".repeat(18), warehouse()).is_ok());
}

#[test]
fn too_long_is_refused_with_the_length() {
    let text = "go to the kitchen and ".repeat(200);
    assert!(text.len() > MAX_TEXT_BYTES);
    assert_eq!(
        parse(&text, tiny()),
        Err(ParseError::TooLong {
            len: text.len(),
            max: MAX_TEXT_BYTES
        })
    );
    // Right at the limit it is read (and fine).
    let mut ok = "go to the kitchen and ".repeat(185);
    ok.push_str("go home");
    assert!(ok.len() <= MAX_TEXT_BYTES);
    assert!(parse(&ok, tiny()).is_ok());
}

#[test]
fn case_and_punctuation_do_not_matter() {
    let a = parse("PICK UP THE CUP; and... place it ON the TABLE!!!", tiny());
    let b = parse("pick up the cup and place it on the table", tiny());
    let strip = |p: Result<Plan, ParseError>| {
        p.map(|p| {
            p.steps
                .into_iter()
                .map(|s| (s.action, s.target, s.destination, s.deps))
                .collect::<Vec<_>>()
        })
    };
    assert_eq!(strip(a), strip(b));
}

#[test]
fn ambiguity_lists_where_each_candidate_is() {
    let Err(ParseError::Ambiguous { phrase, candidates }) = parse("pick up the cup", warehouse())
    else {
        panic!("expected ambiguous");
    };
    assert_eq!(phrase, "the cup");
    let red = candidates
        .iter()
        .find(|c| c.id == "cup-red")
        .map(|c| c.description.as_str());
    assert_eq!(red, Some("red cup near table (27.3, 17.7)"));
}

#[test]
fn clause_text_is_kept_per_step() {
    let plan = parse("Go to the kitchen, then find the book", tiny()).expect("parses");
    let clauses: Vec<&str> = plan.steps.iter().map(|s| s.clause.as_str()).collect();
    assert_eq!(clauses, ["go to the kitchen", "find the book"]);
}

#[test]
fn templates_carry_brief_priorities() {
    for t in templates::TEMPLATES {
        let plan = parse(t.example, warehouse()).unwrap_or_else(|e| panic!("{}: {e}", t.example));
        assert_eq!(plan.template.as_deref(), Some(t.name));
        let pri: Vec<u8> = plan.steps.iter().map(|s| s.priority).collect();
        let want: Vec<u8> = t.tasks.iter().map(|k| k.priority).collect();
        assert_eq!(pri, want, "{}", t.name);
        for (i, s) in plan.steps.iter().enumerate() {
            assert_eq!(
                s.deps,
                if i == 0 { vec![] } else { vec![i - 1] },
                "{}",
                t.name
            );
        }
    }
}

#[test]
fn plan_round_trips_through_json() {
    let plan = parse("bring the book to the kitchen", tiny()).expect("parses");
    let json = serde_json::to_string(&plan).expect("serializes");
    let back: Plan = serde_json::from_str(&json).expect("deserializes");
    assert_eq!(back, plan);
    assert!(
        json.contains("\"look_for\"") && json.contains("\"object_manipulation\""),
        "{json}"
    );
}

/// Every plan the parser returns can be executed by the agents.
fn assert_executable(plan: &Plan, v: &Vocabulary) -> Result<(), TestCaseError> {
    prop_assert!(!plan.steps.is_empty());
    for (i, s) in plan.steps.iter().enumerate() {
        prop_assert!(
            s.deps.iter().all(|d| *d < i),
            "step {} depends on a later one",
            i
        );
        prop_assert!((1..=10).contains(&s.priority));
        prop_assert!(!s.same_robot_as_dep || !s.deps.is_empty());
        let t = s.target.as_deref();
        match s.action {
            Action::Navigate | Action::Inspect => {
                prop_assert!(t.and_then(|t| v.location(t)).is_some())
            }
            Action::LookFor | Action::PickUp => prop_assert!(t.and_then(|t| v.object(t)).is_some()),
            Action::Place => {
                prop_assert!(t.and_then(|t| v.object(t)).is_some());
                prop_assert!(s
                    .destination
                    .as_deref()
                    .and_then(|d| v.location(d))
                    .is_some());
                prop_assert!(s.same_robot_as_dep);
            }
            Action::Open | Action::Close => prop_assert!(t.and_then(|t| v.door(t)).is_some()),
            Action::Charge | Action::Return => prop_assert!(t.is_none()),
        }
    }
    Ok(())
}

fn known_words() -> Vec<String> {
    warehouse().known_words().map(String::from).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    #[test]
    fn never_panics_on_any_text(text in "\\PC{0,300}") {
        let _ = parse(&text, warehouse());
        let _ = parse(&text, tiny());
    }

    #[test]
    fn known_word_salad_never_panics_and_plans_are_executable(
        words in prop::collection::vec(prop::sample::select(known_words()), 0..24)
    ) {
        let text = words.join(" ");
        match parse(&text, warehouse()) {
            Ok(plan) => assert_executable(&plan, warehouse())?,
            Err(e) => {
                prop_assert!(!e.to_string().is_empty());
                prop_assert!(!e.hint().is_empty());
            }
        }
    }

    #[test]
    fn mission_shaped_text_gives_executable_plans(
        verb in prop::sample::select(vec!["go to", "find", "pick up", "bring", "put", "inspect", "open", "clean", "fetch", "return"]),
        what in prop::sample::select(vec!["the red cup", "the cup", "it", "all the boxes on shelf a", "two cups", "the kitchen", "shelf b", "the exit door", "the nearest book"]),
        to in prop::sample::select(vec!["", " to the table", " on shelf c", " to the packing station", " there"]),
        joiner in prop::sample::select(vec![" and ", ", then ", " after that ", " "]),
        then in prop::sample::select(vec!["go home", "charge", "put it away", "close the exit door", "take inventory"]),
    ) {
        let text = format!("{verb} {what}{to}{joiner}{then}");
        if let Ok(plan) = parse(&text, warehouse()) {
            assert_executable(&plan, warehouse())?;
        }
    }
}
