//! Unit tests of the parser's types, errors and helpers.

use super::*;
use flotilla_protocol::scenario::Scenario;

fn tiny() -> Vocabulary {
    let text = include_str!("../../../sim-world/scenarios/tiny.json");
    Vocabulary::from_scenario(&Scenario::from_json(text).expect("tiny.json parses"))
}

/// The objects a plan picks up, in order.
fn picked(plan: &Plan) -> Vec<&str> {
    plan.steps
        .iter()
        .filter(|s| s.action == Action::PickUp)
        .filter_map(|s| s.target.as_deref())
        .collect()
}

fn warehouse() -> Vocabulary {
    let text = include_str!("../../../sim-world/scenarios/warehouse.json");
    Vocabulary::from_scenario(&Scenario::from_json(text).expect("warehouse.json parses"))
}

#[test]
fn empty_and_whitespace_are_empty() {
    let v = tiny();
    assert_eq!(parse("", &v), Err(ParseError::Empty));
    assert_eq!(parse("  \n\t ", &v), Err(ParseError::Empty));
    assert_eq!(parse("?!.,", &v), Err(ParseError::Empty));
}

#[test]
fn over_the_limit_is_too_long() {
    let v = tiny();
    let text = "go to the kitchen ".repeat(300);
    assert_eq!(
        parse(&text, &v),
        Err(ParseError::TooLong {
            len: text.len(),
            max: MAX_TEXT_BYTES
        })
    );
}

#[test]
fn fillers_alone_say_what_is_missing() {
    let v = tiny();
    let e = parse("please, robot", &v).unwrap_err();
    assert_eq!(e.kind(), "incomplete");
}

#[test]
fn to_tasks_maps_deps_and_boosts_priority() {
    let v = tiny();
    let plan = parse("pick up the cup and place it on the table", &v).expect("parses");
    let m = MissionId::new_random();
    let tasks = plan.to_tasks(m, 7);
    assert_eq!(tasks.len(), 4);
    assert!(tasks
        .iter()
        .all(|t| t.mission == Some(m) && t.priority == 10));
    assert_eq!(tasks[1].deps, vec![tasks[0].id]);
    assert_eq!(tasks[3].deps, vec![tasks[2].id]);
    assert!(tasks[3].same_robot_as_dep);
    let ids: BTreeSet<TaskId> = tasks.iter().map(|t| t.id).collect();
    assert_eq!(ids.len(), 4, "fresh ids");
    let low = plan.to_tasks(m, 0);
    assert!(low.iter().all(|t| t.priority == DEFAULT_PRIORITY));
}

#[test]
fn to_tasks_drops_deps_that_are_not_earlier() {
    let mut plan = parse("go to the kitchen", &tiny()).expect("parses");
    plan.steps[0].deps = vec![0, 5];
    let tasks = plan.to_tasks(MissionId::new_random(), 0);
    assert!(tasks[0].deps.is_empty());
}

#[test]
fn error_kinds_are_distinct_and_hints_nonempty() {
    let errors = vec![
        ParseError::Empty,
        ParseError::TooLong {
            len: 5000,
            max: 4096,
        },
        ParseError::UnknownWord {
            word: "kitchn".into(),
            suggestions: vec!["kitchen".into()],
        },
        ParseError::Ambiguous {
            phrase: "the cup".into(),
            candidates: vec![],
        },
        ParseError::NotFound {
            phrase: "x".into(),
            reason: "y".into(),
        },
        ParseError::Incomplete {
            clause: "x".into(),
            missing: "y".into(),
        },
        ParseError::Unexpected {
            word: "x".into(),
            clause: "y".into(),
            expected: "z".into(),
        },
        ParseError::NotGraspable { object: "o".into() },
        ParseError::TwoTemplates {
            first: "a".into(),
            second: "b".into(),
        },
        ParseError::TooComplex { reason: "r".into() },
    ];
    let kinds: BTreeSet<&str> = errors.iter().map(|e| e.kind().as_str()).collect();
    assert_eq!(kinds.len(), errors.len());
    for e in &errors {
        assert!(!e.hint().is_empty(), "{e:?}");
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn unknown_word_message_names_word_and_suggestion() {
    let e = parse("go to the kitchn", &tiny()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("\"kitchn\"") && msg.contains("\"kitchen\""),
        "{msg}"
    );
    assert!(e.hint().contains("kitchen"));
}

#[test]
fn ambiguity_hint_offers_colours_when_they_differ() {
    let e = parse("pick up the cup", &warehouse()).unwrap_err();
    let hint = e.hint();
    assert!(hint.contains("\"the red cup\""), "{hint}");
    let e = parse("find the box", &warehouse()).unwrap_err();
    let hint = e.hint();
    assert!(hint.contains("\"box-1\""), "{hint}");
}

#[test]
fn urgency_raises_plain_steps_only() {
    let v = warehouse();
    let p = parse("go to the kitchen urgently", &v).expect("parses");
    assert_eq!(p.steps[0].priority, URGENT_PRIORITY);
    let p = parse("urgently take inventory", &v).expect("parses");
    let pr: Vec<u8> = p.steps.iter().map(|s| s.priority).collect();
    assert_eq!(pr, [7, 8, 5]);
}

#[test]
fn dedup_keeps_first_order() {
    assert_eq!(dedup(vec![3, 1, 3, 2, 1]), vec![3, 1, 2]);
}

#[test]
fn capabilities_follow_the_action() {
    assert_eq!(
        capability_of(Action::PickUp),
        Capability::ObjectManipulation
    );
    assert_eq!(capability_of(Action::Open), Capability::ObjectManipulation);
    assert_eq!(capability_of(Action::Navigate), Capability::Mobility);
    assert_eq!(capability_of(Action::Inspect), Capability::Mobility);
}

#[test]
fn settle_phrases_fall_back_to_ids() {
    let c = vec![
        Candidate {
            id: "box-1".into(),
            description: "brown box near shelf-a (8.3, 2.0)".into(),
        },
        Candidate {
            id: "box-2".into(),
            description: "brown box near shelf-a (9.7, 2.0)".into(),
        },
    ];
    assert_eq!(settle_phrases(&c), ["\"box-1\"", "\"box-2\""]);
}

#[test]
fn the_two_of_three_is_asked_and_two_of_three_is_the_nearest_two() {
    let v = warehouse();
    match parse("take the two cups to the kitchen table", &v) {
        Err(ParseError::Ambiguous { candidates, .. }) => {
            let mut ids: Vec<String> = candidates.into_iter().map(|c| c.id).collect();
            ids.sort();
            assert_eq!(ids, ["cup-blue", "cup-red", "cup-white"]);
        }
        other => panic!("the two cups of three must be asked about: {other:?}"),
    }
    let plan = parse("take two cups to the kitchen table", &v).expect("two cups parse");
    assert_eq!(plan.steps.len(), 8, "two carries of four steps");
    assert!(parse("fetch the three cups", &v).is_ok());
}

#[test]
fn the_other_one_is_of_the_kind_named_last_and_not_it() {
    let v = warehouse();
    let plan = parse(
        "bring the yellow book to the kitchen and the other one to shelf a",
        &v,
    )
    .expect("parses");
    let picked = picked(&plan);
    assert_eq!(picked, ["book-2", "book-1"]);
    // Two cups are left after the blue one: which?
    match parse("pick up the blue cup, then the other one", &v) {
        Err(ParseError::Ambiguous { candidates, .. }) => {
            let mut ids: Vec<String> = candidates.into_iter().map(|c| c.id).collect();
            ids.sort();
            assert_eq!(ids, ["cup-red", "cup-white"]);
        }
        other => panic!("the other cup of two must be asked about: {other:?}"),
    }
}

#[test]
fn what_is_on_a_place_goes_back_where_it_came_from() {
    let v = warehouse();
    // "on the table" says which objects, not where they go: each goes
    // back to its own place (docs/missions.md, return).
    let plan = parse("return everything on the table", &v).expect("parses");
    let picked = picked(&plan);
    assert!(!picked.is_empty(), "{plan:?}");
    assert!(!picked.contains(&"crate-heavy"), "{picked:?}");
    for s in plan.steps.iter().filter(|s| s.action == Action::Place) {
        let o = v
            .objects()
            .iter()
            .find(|o| Some(o.id.as_str()) == s.target.as_deref())
            .expect("a scenario object");
        assert_eq!(s.destination.as_deref(), Some(o.nearest.as_str()), "{s:?}");
    }
    // A way to go is still a destination.
    let to = parse("return the red cup to the kitchen", &v).expect("parses");
    assert_eq!(
        to.steps.last().and_then(|s| s.destination.as_deref()),
        Some("kitchen")
    );
    // "put … on the table" without "back" puts it there, as before.
    let put = parse("put the red cup on the table", &v).expect("parses");
    assert_eq!(
        put.steps.last().and_then(|s| s.destination.as_deref()),
        Some("table")
    );
}

#[test]
fn a_place_is_not_moved() {
    let v = warehouse();
    let e = parse("move shelf a to the kitchen", &v).unwrap_err();
    assert_eq!(e.kind(), "unexpected", "{e}");
    assert!(e.to_string().contains("shelf-a"), "{e}");
    // Moving to a place is still going there.
    let go = parse("move to shelf a", &v).expect("parses");
    assert_eq!(go.actions(), vec![Action::Navigate]);
}

#[test]
fn stop_and_cancel_are_commands_not_missions() {
    let v = warehouse();
    for text in ["stop what you are doing", "cancel the inventory", "pause"] {
        let e = parse(text, &v).unwrap_err();
        assert!(matches!(e, ParseError::Control { .. }), "{text}: {e:?}");
        assert_eq!(e.kind(), "unexpected");
        assert!(e.hint().contains("flotilla cancel"), "{}", e.hint());
    }
    // "stop by" is a way to go.
    assert!(parse("stop by the kitchen", &v).is_ok());
}

#[test]
fn only_what_not_to_do_is_incomplete() {
    let v = warehouse();
    for text in ["don't go to the kitchen", "never open the exit door"] {
        let e = parse(text, &v).unwrap_err();
        assert_eq!(e.kind(), "incomplete", "{text}: {e}");
        assert!(e.to_string().contains("only what not to do"), "{e}");
        assert!(!e.to_string().contains("open never"), "{e}");
    }
    // Beside an order, the negated clause goes.
    let p = parse("don't go to the kitchen, go to shelf a instead", &v).expect("parses");
    assert_eq!(p.steps[0].target.as_deref(), Some("shelf-a"));
}

#[test]
fn them_after_one_object_is_what_is_held() {
    let v = warehouse();
    let plan = parse(
        "pick up part 1, then part 2, then bring them both to the packing station",
        &v,
    )
    .expect("parses");
    let placed: Vec<&str> = plan
        .steps
        .iter()
        .filter(|s| s.action == Action::Place)
        .filter_map(|s| s.target.as_deref())
        .collect();
    assert_eq!(placed.len(), 2, "{plan:?}");
    assert!(placed.contains(&"part-1") && placed.contains(&"part-2"));
    // One object held: "it" is that one.
    let plan = parse("pick up the red cup, then bring it to the kitchen", &v).expect("parses");
    assert_eq!(picked(&plan), ["cup-red"]);
}

#[test]
fn objects_named_by_a_neighbour_or_by_where_they_are_not() {
    let v = warehouse();
    let plan = parse(
        "bring the thing next to the red cube to the packing station",
        &v,
    )
    .expect("parses");
    assert_eq!(picked(&plan), ["box-blue"]);
    let plan = parse("pick up the box near the blue cup", &v).expect("parses");
    assert_eq!(picked(&plan), ["box-3"]);
    // Nothing within reach of the neighbour: not found.
    assert!(matches!(
        parse("pick up the cup next to the heavy crate", &v),
        Err(ParseError::NotFound { .. })
    ));
    let plan = parse("pick up the book which is not on rack c", &v).expect("parses");
    assert_eq!(picked(&plan), ["book-2"]);
    match parse("pick up the cup that is not on rack b", &v) {
        Err(ParseError::Ambiguous { candidates, .. }) => {
            let ids: Vec<&str> = candidates.iter().map(|c| c.id.as_str()).collect();
            assert_eq!(ids, ["cup-white", "cup-red"]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn exceptions_leave_objects_and_places_out() {
    let v = warehouse();
    let plan = parse("take all the cups except the red one to rack c", &v).expect("parses");
    assert_eq!(picked(&plan), ["cup-blue", "cup-white"]);
    let plan = parse(
        "bring everything on rack d except the blue box to the kitchen",
        &v,
    )
    .expect("parses");
    assert_eq!(picked(&plan), ["cube-red"]);
    let plan = parse("inspect every rack except rack b and rack c", &v).expect("parses");
    let targets: Vec<&str> = plan
        .steps
        .iter()
        .filter_map(|s| s.target.as_deref())
        .collect();
    assert_eq!(targets, ["shelf-a", "shelf-d"]);
    // Leaving every place out is an error that says so.
    assert!(matches!(
        parse(
            "inspect every rack except rack a, rack b, rack c and rack d",
            &v
        ),
        Err(ParseError::NotFound { .. })
    ));
    // An exception that names nothing there is not found.
    assert!(matches!(
        parse("take all the cups except the purple one to rack c", &v),
        Err(ParseError::NotFound { .. })
    ));
}
