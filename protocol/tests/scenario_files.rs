//! The shipped scenarios load; bad files name the field and the line.

use flotilla_protocol::scenario::Scenario;

fn shipped(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/../sim-world/scenarios/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

#[test]
fn warehouse_has_what_missions_talk_about() {
    let s = Scenario::from_json(&shipped("warehouse.json")).unwrap();
    for loc in [
        "shelf-a",
        "shelf-b",
        "shelf-c",
        "shelf-d",
        "packing-station",
        "charging-dock",
        "kitchen",
        "table",
        "inspection-bay",
        "exit",
    ] {
        assert!(s.location(loc).is_some(), "missing location {loc}");
    }
    assert!(s.objects.len() >= 12);
    assert_eq!(s.robots.len(), 8);
    assert!(s.humans.len() >= 2);
    assert!(!s.doors.is_empty());
    for kind in ["cup", "book", "box"] {
        assert!(s.objects.iter().any(|o| o.kind == kind), "no {kind}");
    }
    assert!(s
        .objects
        .iter()
        .any(|o| o.kind == "cube" && o.colour == "red"));
    assert!(s
        .objects
        .iter()
        .any(|o| o.kind == "box" && o.colour == "blue"));
}

#[test]
fn tiny_loads() {
    let s = Scenario::from_json(&shipped("tiny.json")).unwrap();
    assert_eq!(s.robots.len(), 8);
}

fn error_for(edit: impl Fn(&str) -> String) -> flotilla_protocol::scenario::ScenarioError {
    let text = edit(&shipped("tiny.json"));
    Scenario::from_json(&text).expect_err("edited scenario must be refused")
}

#[test]
fn bad_number_names_field_and_line() {
    let e = error_for(|t| t.replacen("\"mass\": 0.3", "\"mass\": -0.3", 1));
    assert_eq!(e.field, "objects[0].mass", "{e}");
    let text = shipped("tiny.json");
    let want = text
        .lines()
        .position(|l| l.contains("\"mass\": 0.3"))
        .unwrap()
        + 1;
    assert_eq!(e.line, want, "{e}");
    assert!(e.to_string().contains("must be > 0"), "{e}");
}

#[test]
fn unknown_field_is_named() {
    let e = error_for(|t| t.replacen("\"colour\": \"red\"", "\"color\": \"red\"", 1));
    assert!(e.to_string().contains("color"), "{e}");
    assert!(e.line > 1, "{e}");
}

#[test]
fn duplicate_id_names_the_id_and_its_line() {
    let e = error_for(|t| t.replacen("\"id\": \"book-1\"", "\"id\": \"cup-1\"", 1));
    assert!(e.to_string().contains("cup-1"), "{e}");
    assert!(e.line > 1, "{e}");
}

#[test]
fn dangling_dock_is_refused() {
    let e = error_for(|t| t.replacen("\"dock\": \"charging-dock\"", "\"dock\": \"moon\"", 1));
    assert_eq!(e.field, "battery.dock");
}

#[test]
fn outside_bounds_is_refused() {
    let e = error_for(|t| {
        t.replacen(
            "\"position\": [\n        4.7",
            "\"position\": [\n        400.7",
            1,
        )
    });
    assert!(e.field.starts_with("objects[0]"), "{e}");
}

#[test]
fn wrong_format_and_version() {
    let e = error_for(|t| t.replacen("\"version\": 1", "\"version\": 9", 1));
    assert_eq!(e.field, "version");
    assert_eq!(e.line, 3);
    let e = error_for(|t| t.replacen("flotilla-scenario", "something-else", 1));
    assert_eq!(e.field, "format");
    let e = Scenario::from_json("{ not json").unwrap_err();
    assert_eq!(e.line, 1);
}
