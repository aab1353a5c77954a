//! Tests of `normalize`.

use super::*;
use flotilla_protocol::scenario::Scenario;

fn warehouse() -> Vocabulary {
    let s = Scenario::from_json(include_str!("../../../sim-world/scenarios/warehouse.json"))
        .expect("warehouse.json parses");
    Vocabulary::from_scenario(&s)
}

fn norm(text: &str) -> String {
    normalize(crate::tokens::words(text), &warehouse()).join(" ")
}

#[test]
fn rewrites_take_the_longest_phrase_and_may_drop_words() {
    assert_eq!(norm("swing by the kitchen"), "go to the kitchen");
    assert_eq!(norm("I need you to go home"), "go home");
    assert_eq!(
        norm("I need the cup at the table"),
        "bring the cup at the table"
    );
    assert_eq!(norm("Hi team, thanks!"), "team");
    assert_eq!(norm("ferry part 2 to rack b"), "carry part 2 to rack b");
    assert_eq!(
        norm("secretly patrol the kitchen all night"),
        "patrol the kitchen"
    );
}

#[test]
fn other_forms_of_the_grammars_verbs_are_read_as_the_verbs() {
    assert_eq!(
        norm("would you mind driving to shelf c"),
        "drive to shelf c"
    );
    assert_eq!(norm("you mind driving over"), "you drive");
    assert_eq!(norm("keep patrolling shelf c"), "patrol shelf c");
    assert_eq!(norm("dropped it"), "drop it");
    assert_eq!(norm("proceed to packing, over"), "proceed to packing");
    // words the grammar knows stay as they are
    assert_eq!(norm("the packing station"), "the packing station");
}

#[test]
fn corrections_lists_and_remarks_about_people_are_talk() {
    assert_eq!(
        norm("go to the um the charging dock no wait rack d sorry"),
        "go to rack d"
    );
    assert_eq!(
        norm("1) go to the packing station 2) grab the white cup"),
        "go to the packing station grab the white cup"
    );
    assert_eq!(
        norm("take part 1 to the kitchen, human 1 is walking there"),
        "take part 1 to the kitchen"
    );
    assert_eq!(
        norm("after checking rack b, make for home"),
        "check rack b go to home"
    );
}

#[test]
fn a_verb_before_a_verb_is_talk() {
    assert_eq!(norm("go fetch the cup"), "fetch the cup");
    assert_eq!(norm("locate and retrieve the book"), "retrieve the book");
}

#[test]
fn steps_said_out_of_order_are_read_in_order() {
    assert_eq!(
        norm("before you charge, bring the cube to the kitchen"),
        "bring the cube to the kitchen then charge"
    );
    assert_eq!(
        norm("to the packing station bring the box that's blue"),
        "bring the blue box to the packing station"
    );
    assert_eq!(
        norm("kitchen door - close pls"),
        "close kitchen door please"
    );
    assert_eq!(
        norm("put the white cup where the bottle is"),
        "put the white cup to kitchen"
    );
}

#[test]
fn dictation_and_word_order_are_read_as_meant() {
    assert_eq!(norm("go go to the the kitchen"), "go to the kitchen");
    assert_eq!(norm("take cup blue"), "take blue cup");
    assert_eq!(norm("the box that is blue"), "the blue box");
    assert_eq!(norm("pls thx"), "please");
}

#[test]
fn ordinals_before_a_numbered_kind_name_its_number() {
    assert_eq!(ordinal("second"), Some(2));
    assert_eq!(ordinal("2nd"), Some(2));
    assert_eq!(ordinal("11th"), None);
    assert_eq!(ordinal("3th"), None);
    assert_eq!(norm("take the second book"), "take the book 2");
    assert_eq!(norm("the 1st box"), "the box 1");
    // cups are not numbered (cup-red, cup-blue): left as written
    assert_eq!(norm("the second cup"), "the second cup");
    // not before a kind: a filler, as before
    assert_eq!(norm("first go home"), "first go home");
}

#[test]
fn alias_heads_mean_their_kind_and_plural_heads_list_aliases() {
    assert_eq!(norm("go to the rack"), "go to the shelf");
    assert_eq!(norm("go to rack b"), "go to rack b");
    assert_eq!(norm("examine racks b and d"), "examine rack b and rack d");
    assert_eq!(norm("inspect all racks"), "inspect all shelves");
    assert_eq!(
        norm("inspect shelves a and c"),
        "inspect shelf a and shelf c"
    );
    assert_eq!(
        norm("survey racks a to c"),
        "survey rack a and rack b and rack c"
    );
}

#[test]
fn every_rewrite_reads_as_words_the_grammar_knows() {
    let v = warehouse();
    for (from, to) in lexicon::rewrites(Class::Rewrites) {
        for w in *to {
            assert!(
                v.is_known(w),
                "{from:?} → {to:?}: {w:?} is not a grammar word"
            );
        }
    }
}
