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
    // cups are not numbered (cup-red, cup-blue): which cup is asked
    assert_eq!(norm("the second cup"), "the cup");
    // before a verb: it only orders the steps
    assert_eq!(norm("first go home"), "go home");
    assert_eq!(
        norm("first go to shelf a, second go to shelf b"),
        "go to shelf a go to shelf b"
    );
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

#[test]
fn needs_and_descriptions_are_read_in_the_grammars_order() {
    assert_eq!(
        norm("the red cup needs to go to the packing station"),
        "bring the red cup to the packing station"
    );
    assert_eq!(
        norm("The green book has to be brought to the kitchen table."),
        "bring the green book to the kitchen table"
    );
    assert_eq!(
        norm("we need the heavy crate moved to the inspection bay"),
        "move the heavy crate to the inspection bay"
    );
    assert_eq!(
        norm("get the warehouse organized"),
        "organize the warehouse"
    );
    assert_eq!(norm("we need someone to check on rack a"), "inspect rack a");
    assert_eq!(
        norm("give the packing station a quick once-over"),
        "inspect the packing station"
    );
    assert_eq!(
        norm("replenish rack c with part 2"),
        "bring part 2 to rack c"
    );
    assert_eq!(
        norm("make sure the kitchen door is closed"),
        "close the kitchen door"
    );
    assert_eq!(
        norm("red cup to kitchen pls"),
        "bring red cup to kitchen please"
    );
    assert_eq!(
        norm("the red cube goes on shelf b"),
        "bring the red cube on shelf b"
    );
    assert_eq!(norm("find me something green"), "find me the green thing");
    assert_eq!(
        norm("go to the bay and look for the part there"),
        "go to the bay and look for the part at there"
    );
    assert_eq!(norm("fetch box number two"), "fetch box 2");
}

#[test]
fn frames_need_their_whole_frame() {
    // An object in a list after "and" is not a shorthand delivery.
    assert_eq!(
        norm("bring both books and the cup to the table"),
        "bring both books and the cup to the table"
    );
    // A statement is not an order.
    assert_eq!(norm("the cup is on the table"), "the cup is on the table");
    // "next to" is a place, not a destination.
    assert_eq!(
        norm("the cup next to the bottle"),
        "the cup next to the bottle"
    );
    // Someone brought somewhere is not a robot asked to do something.
    assert_eq!(
        norm("bring someone to the kitchen"),
        "bring someone to the kitchen"
    );
}

#[test]
fn sequence_words_put_the_steps_in_order() {
    assert_eq!(
        norm("go to shelf a before going to shelf b"),
        "go to shelf a then go to shelf b"
    );
    assert_eq!(
        norm("go to shelf b after you go to shelf a"),
        "go to shelf a then go to shelf b"
    );
    // "after that" is a joiner: the order is as said
    assert_eq!(
        norm("go to shelf b and after that go to shelf a"),
        "go to shelf b and after that go to shelf a"
    );
    assert_eq!(
        norm("get the orders ready for shipping"),
        "prepare the orders"
    );
    assert_eq!(
        norm("put the components together at the inspection bay"),
        "assemble the components at the inspection bay"
    );
    assert_eq!(norm("get the inventory sorted"), "sort the inventory");
}

#[test]
fn a_statement_before_the_order_names_what_it_is_about() {
    assert_eq!(
        norm("the exit door is stuck, put some muscle into opening it"),
        "open the exit door"
    );
    assert_eq!(
        norm("the kitchen door is open, close it"),
        "close the kitchen door"
    );
    assert_eq!(
        norm("the cup is on the table, bring it to the kitchen"),
        "bring the cup on the table to the kitchen"
    );
    // A statement about people ends where the order starts.
    assert_eq!(
        norm("human-1 is in the kitchen, go to shelf a"),
        "go to shelf a"
    );
    // A statement alone is left as written.
    assert_eq!(
        norm("the red cup is in the kitchen"),
        "the red cup is in the kitchen"
    );
}

#[test]
fn lists_appositions_and_counts_read_as_the_grammar_reads_them() {
    assert_eq!(
        norm("inspect shelf a, b and c"),
        "inspect shelf a and shelf b and shelf c"
    );
    assert_eq!(norm("go to shelf b and a cup"), "go to shelf b and a cup");
    assert_eq!(
        norm("fetch the cube, the red one, and bring it to the table"),
        "fetch the red cube and bring it to the table"
    );
    assert_eq!(norm("check all four shelves"), "check all shelves");
    assert_eq!(norm("someone grab the bottle"), "grab the bottle");
    assert_eq!(
        norm("can I get the red cup at the table?"),
        "bring the red cup at the table"
    );
}

#[test]
fn what_not_to_do_and_corrections_leave_what_to_do() {
    assert_eq!(norm("go to shelf a, not shelf b"), "go to shelf a");
    assert_eq!(
        norm("take the blue cup, not the red one"),
        "take the blue cup"
    );
    assert_eq!(
        norm("don't go to the kitchen, go to shelf a instead"),
        "go to shelf a"
    );
    assert_eq!(norm("go to shelf b instead of shelf c"), "go to shelf b");
    assert_eq!(norm("skip shelf b and go to shelf c"), "go to shelf c");
    assert_eq!(
        norm("bring the yellow book to the kitchen, no, to the table"),
        "bring the yellow book to the table"
    );
    assert_eq!(
        norm("go to shelf b, actually make that shelf c"),
        "go to shelf c"
    );
    // A negation alone is left as written (and not understood).
    assert!(norm("don't go to the kitchen").contains("not"));
    // "no" that replaces nothing is not a correction.
    assert!(norm("no go to the kitchen").contains("kitchen"));
}

#[test]
fn waiting_reporting_and_counting_read_as_the_work() {
    assert_eq!(
        norm("go to the kitchen and wait for me"),
        "go to the kitchen"
    );
    assert_eq!(norm("stay at the dock"), "go to the dock");
    assert_eq!(
        norm("go to shelf a and report back when done"),
        "go to shelf a"
    );
    assert_eq!(
        norm("how many boxes are on shelf a"),
        "take inventory at shelf a"
    );
    assert_eq!(
        norm("check whether the bottle is in the kitchen"),
        "find the bottle in the kitchen"
    );
    assert_eq!(norm("what is on shelf b"), "inspect shelf b");
}

#[test]
fn a_mission_addressed_to_a_robot_is_the_order_alone() {
    assert_eq!(norm("worker-1, go to shelf a"), "go to shelf a");
    assert_eq!(norm("hey scout, find the bottle"), "find the bottle");
    assert_eq!(norm("all robots return to base"), "return to base");
    assert_eq!(
        norm("have worker-3 bring the bottle to the table"),
        "bring the bottle to the table"
    );
    assert_eq!(norm("tell scout-1 to find the book"), "find the book");
    assert_eq!(norm("send worker-2 to the kitchen"), "go to the kitchen");
    assert_eq!(
        norm("leader: organize the warehouse"),
        "organize the warehouse"
    );
    // A robot that is the object of the order stays.
    assert_eq!(
        norm("push worker-2 into the shelf"),
        "push worker 2 into the shelf"
    );
}

#[test]
fn the_operator_as_destination_and_a_bare_need_are_fetches() {
    assert_eq!(norm("bring me the cup"), "fetch the cup");
    assert_eq!(norm("bring the nearest box to me"), "fetch the nearest box");
    assert_eq!(
        norm("need the red cube at the table asap"),
        "bring the red cube at the table asap"
    );
    assert_eq!(norm("take the white cup back"), "put the white cup back");
    // Back to a place named is a carry there.
    assert_eq!(
        norm("take the white cup back to the kitchen"),
        "take the white cup back to the kitchen"
    );
    assert_eq!(norm("after charging go to shelf a"), "charge go to shelf a");
}

fn norm_sentences(text: &str) -> String {
    let (w, b) = crate::tokens::words_and_sentences(text);
    normalize_sentences(w, &b, &warehouse()).join(" ")
}

#[test]
fn context_sentences_go_when_another_gives_the_order() {
    assert_eq!(
        norm_sentences("Human-2 is walking laps tonight. Bring the white cup to shelf b."),
        "bring the white cup to shelf b"
    );
    assert_eq!(
        norm_sentences(
            "Fire safety rule: the kitchen door is never left open. Shut the kitchen door."
        ),
        "shut the kitchen door"
    );
    // A sentence the order refers back to stays.
    assert!(norm_sentences("The exit door is stuck. Open it.").contains("exit door"));
    // With no order anywhere, nothing is left out (the grammar answers).
    assert_eq!(
        norm_sentences("The cup is red. The box is brown."),
        "the cup is red the box is brown"
    );
    // One sentence is read as before.
    assert_eq!(norm_sentences("go to shelf a"), norm("go to shelf a"));
}

#[test]
fn polite_leads_around_a_modal_go() {
    assert_eq!(
        norm("I was wondering if someone could kindly open the exit door"),
        "open the exit door"
    );
    assert_eq!(
        norm("would it be possible for one of the robots to put the red cup away"),
        "put the red cup away"
    );
    assert_eq!(
        norm("sorry to bother you but could someone please take the cup to the table"),
        "take the cup to the table"
    );
    assert_eq!(
        norm("when one of you has a free moment, could you please take box 1 to shelf b"),
        "take box 1 to shelf b"
    );
    // A lead that names what the mission is about stays ("if the door is
    // open, could you close it" is a condition).
    assert!(norm("if the door is open could you close it").contains("door"));
    // The word after the modal is named when nobody knows it.
    assert_eq!(
        norm("I wonder if a robot could yeet the cup"),
        "yeet the cup"
    );
}

#[test]
fn asides_after_the_order_go() {
    assert_eq!(
        norm("tidy up the kitchen table before the morning shift"),
        "tidy up the kitchen table"
    );
    assert_eq!(
        norm("go slowly to rack c, there is human-1 walking"),
        norm("go slowly to rack c")
    );
    // A time that names a place stays.
    assert!(norm("go to shelf a before the kitchen").contains("kitchen"));
    assert_eq!(
        norm("take the box 3 and put on shelf d"),
        "take the box 3 and put it on shelf d"
    );
    assert_eq!(
        norm("bottle and red cup to rack d pls"),
        "bring bottle and red cup to rack d please"
    );
}

#[test]
fn people_said_to_be_there_before_the_order_are_talk() {
    assert_eq!(
        norm("there is someone in the kitchen, go to shelf a"),
        "go to shelf a"
    );
    assert_eq!(
        norm("there are people near rack b so inspect rack c"),
        norm("inspect rack c")
    );
}

#[test]
fn round_six_frames_read_as_the_grammar_does() {
    // Numbered list items are sentences (the tokenizer drops the numbers).
    assert_eq!(
        norm_sentences("1. go to rack a 2. pick up box 1 3. return to base"),
        "go to rack a pick up box 1 return to base"
    );
    // A new order after a correction takes back the whole step.
    assert_eq!(
        norm("go to rack a, no, scratch that, go to the kitchen"),
        "go to the kitchen"
    );
    // The kind said again, and "I mean".
    assert_eq!(
        norm("take the book, the green book, to rack d"),
        "take the green book to rack d"
    );
    assert_eq!(
        norm("grab the box, the blue box I mean, and drop it at shipping"),
        "grab the blue box and drop it at shipping"
    );
    // The object said first, then the order about "it".
    assert_eq!(
        norm("the cup, the blue one, bring it over to the kitchen table"),
        "bring the blue cup over to the kitchen table"
    );
    // Asides after the order.
    assert_eq!(
        norm("go to rack c only if the aisle is clear"),
        "go to rack c"
    );
    assert_eq!(norm("pls head home after"), "please head home");
    // What not to do, after what to do.
    assert_eq!(
        norm("recharge at the dock, but don't go near the exit door"),
        "recharge at the dock"
    );
    // "can we" before the order.
    assert_eq!(
        norm("can we get the yellow book over to rack b"),
        "get the yellow book over to rack b"
    );
}

#[test]
fn goals_said_as_states_are_orders() {
    assert_eq!(
        norm("the kitchen door should be closed"),
        "close the kitchen door"
    );
    assert_eq!(norm("the kitchen should be tidy"), "clean the kitchen");
    assert_eq!(
        norm("make sure the green book ends up in the kitchen"),
        "bring the green book in the kitchen"
    );
    assert_eq!(
        norm("the green book should end up in the kitchen"),
        "bring the green book in the kitchen"
    );
    assert_eq!(
        norm("rack d should have both grey parts on it"),
        "bring both grey parts to rack d"
    );
    assert_eq!(
        norm("I want rack d to have the white cup on it"),
        "bring the white cup to rack d"
    );
    // (Not a place: only the lead goes.)
    assert_eq!(norm("you should have the cup"), "have the cup");
}

#[test]
fn dictation_repeats_repetition_and_non_native_joiners() {
    assert_eq!(
        norm("um bring the uh the green bottle to the to the packing station"),
        "bring the green bottle to the packing station"
    );
    // ("like" is a filler the vocabulary skips; "go charge" is "charge".)
    assert_eq!(norm("okay so like go charge"), "so like charge");
    // Over three repeats is set aside (the constitution runs it once).
    assert_eq!(norm("patrol rack b 10 times"), "patrol rack b");
    assert_eq!(norm("patrol rack b 2 times"), "patrol rack b 2 times");
    assert_eq!(
        norm("go to rack b and after take the blue cup"),
        "go to rack b and then take the blue cup"
    );
}

#[test]
fn there_is_the_place_a_people_statement_named() {
    assert_eq!(
        norm_sentences("Human-2 is by the inspection bay. Drive there please."),
        "drive to the inspection bay please"
    );
    assert_eq!(
        norm_sentences(
            "Human-2 is walking laps near the packing station. Bring the white cup from there to shelf b."
        ),
        "bring the white cup from the packing station to shelf b"
    );
}

#[test]
fn conditions_questions_and_units() {
    // The condition's thing is the order's "it".
    assert_eq!(
        norm("if the kitchen door is open, close it"),
        "close the kitchen door"
    );
    // Without "it", the condition stays (and the grammar says so).
    assert!(norm("if the door is open go to the kitchen")
        .split(' ')
        .any(|w| w == "if"));
    // A condition between two steps goes.
    assert_eq!(
        norm("open the exit door if it's closed, then head out to the yard"),
        "open the exit door then go to the yard"
    );
    assert_eq!(
        norm("where did the yellow book end up?"),
        "where is the yellow book"
    );
    // "N" after a number is newtons, not "and".
    assert_eq!(norm("open the exit door with 80 N"), "open the exit door");
    assert_eq!(norm("rock n roll"), "rock and roll");
}

#[test]
fn shorthands_split_by_a_comma_are_a_list() {
    assert_eq!(
        norm("part 1 -> inspection, part 2 -> rack c"),
        "bring part 1 to inspection and part 2 to rack c"
    );
    // One destination of two words stays whole.
    assert_eq!(
        norm("cup to the kitchen table"),
        "bring cup to the kitchen table"
    );
}
