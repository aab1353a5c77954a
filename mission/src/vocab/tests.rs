//! Tests of `vocab`.

use super::*;

fn tiny() -> Vocabulary {
    let text = include_str!("../../../sim-world/scenarios/tiny.json");
    let s = Scenario::from_json(text).expect("tiny.json parses");
    Vocabulary::from_scenario(&s)
}

fn warehouse() -> Vocabulary {
    let text = include_str!("../../../sim-world/scenarios/warehouse.json");
    let s = Scenario::from_json(text).expect("warehouse.json parses");
    Vocabulary::from_scenario(&s)
}

#[test]
fn words_split_on_punctuation_and_lowercase() {
    assert_eq!(
        words("Go to Shelf-B, please!"),
        ["go", "to", "shelf", "b", "please"]
    );
    assert_eq!(words("  \t\n"), Vec::<String>::new());
    assert_eq!(words("CAFÉ"), ["café"]);
}

#[test]
fn numbers_read_digits_and_words() {
    assert_eq!(number("two"), Some(2));
    assert_eq!(number("10"), Some(10));
    assert_eq!(number("99999999999999999999999"), Some(u64::MAX));
    assert_eq!(number("cup"), None);
    assert_eq!(number(""), None);
}

#[test]
fn plural_and_singular_round_trip() {
    assert!(plurals("box").contains(&"boxes".to_string()));
    assert!(plurals("shelf").contains(&"shelves".to_string()));
    assert!(singulars("shelves").contains(&"shelf".to_string()));
    assert!(singulars("cups").contains(&"cup".to_string()));
    assert_eq!(plural("box"), "boxes");
    assert_eq!(plural("shelf"), "shelves");
    assert_eq!(plural("cup"), "cups");
    assert_eq!(plural("battery"), "batteries");
}

#[test]
fn objects_know_their_nearest_place_and_room() {
    let v = warehouse();
    let red = v.object("cup-red").expect("cup-red");
    assert_eq!(red.nearest, "table");
    assert_eq!(red.room.as_deref(), Some("kitchen"));
    assert_eq!(red.qualifiers, ["red"]);
    assert_eq!(
        v.object("cup-blue").map(|o| o.nearest.as_str()),
        Some("shelf-b")
    );
    assert_eq!(
        v.object("crate-heavy").map(|o| o.qualifiers.clone()),
        Some(vec!["heavy".to_string()])
    );
    let door = v.door("door-exit").expect("door-exit");
    assert_eq!(door.nearest, "exit");
    assert_eq!(door.qualifiers, ["exit"]);
}

#[test]
fn locations_match_by_name_or_alias_longest_first() {
    let v = warehouse();
    let kt = v
        .match_location(&["kitchen", "table", "now"])
        .expect("kitchen table");
    assert_eq!(v.locations()[kt.0].name, "table");
    assert_eq!(kt.1, 2);
    let k = v.match_location(&["kitchen", "now"]).expect("kitchen");
    assert_eq!(v.locations()[k.0].name, "kitchen");
    assert_eq!(
        v.location("Shelf B").map(|l| l.name.as_str()),
        Some("shelf-b")
    );
    assert_eq!(
        v.location("shelf-b").map(|l| l.name.as_str()),
        Some("shelf-b")
    );
    assert!(v.location("garage").is_none());
}

#[test]
fn kinds_are_read_in_singular_and_plural() {
    let v = warehouse();
    assert_eq!(v.object_kind("boxes"), Some(("box".into(), true)));
    assert_eq!(v.object_kind("cup"), Some(("cup".into(), false)));
    assert_eq!(v.location_kind("shelves"), Some(("shelf".into(), true)));
    assert_eq!(v.object_kind("shelf"), None);
}

#[test]
fn known_words_cover_scenario_and_grammar() {
    let v = tiny();
    for w in [
        "cup", "cups", "kitchen", "yard", "door", "exit", "grab", "the", "red", "17",
    ] {
        assert!(v.is_known(w), "{w} should be known");
    }
    assert!(!v.is_known("kitchn"));
    assert!(!v.is_known("garage"));
}

#[test]
fn suggestions_name_the_closest_words() {
    let v = tiny();
    assert_eq!(
        v.suggest("kitchn").first().map(String::as_str),
        Some("kitchen")
    );
    assert!(v.suggest("grabb").contains(&"grab".to_string()));
    assert!(v.suggest("zzzzzzzzzzzzqqqq").is_empty());
    assert!(v.suggest(&"x".repeat(100)).is_empty());
}

#[test]
fn descriptions_say_what_and_where() {
    let v = warehouse();
    let red = v.object("cup-red").expect("cup-red");
    assert_eq!(v.describe_object(red), "red cup near table (27.3, 17.7)");
    let d = v.door("door-exit").expect("door");
    assert_eq!(v.describe_door(d), "door near exit (30.0, 10.0), closed");
}
