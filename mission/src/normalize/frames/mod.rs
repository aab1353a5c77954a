//! Passes on missions said as a need or a description rather than as an
//! order, each turned into the grammar's own order (verb first):
//!
//! - the object first: "the red cup needs to go to the packing station",
//!   "the book has to be brought to the table", "the crate is to be moved"
//!   → "bring the red cup to …", "bring the book to …", "move the crate";
//! - a participle after the object: "(we need →) bring the crate moved to
//!   the bay", "get the warehouse organized", "have the door opened" →
//!   "move the crate to the bay", "organize the warehouse", "open the door";
//! - a mission addressed to a robot: "worker-1, go to shelf a", "have
//!   worker-3 bring the bottle" → the order alone (the fleet decides who);
//! - the fleet asked to find a robot: "(we need →) bring someone to check
//!   on rack a", "get a robot to fetch the cup" → "check on rack a",
//!   "fetch the cup";
//! - an inspection said as a noun: "give the packing station a (quick)
//!   once-over / look / check" → "inspect the packing station";
//! - a template's work as needed: "(we need →) bring a full inventory of
//!   rack c" → "do inventory of rack c";
//! - the destination first: "replenish / restock rack c with part 2" →
//!   "bring part 2 to rack c";
//! - a statement before the order: "the exit door is stuck, open it" →
//!   "open the exit door";
//! - "make sure the kitchen door is closed" → "close the kitchen door";
//! - shorthand without a verb: "red cup to kitchen pls" → "bring red cup
//!   to kitchen"; "the red cube goes on shelf b", "the box should be on
//!   shelf a" → "bring …";
//! - steps in order: "first go to A, second go to B", "go to A before
//!   going to B", "go to B after you go to A" → A then B;
//! - "put the components together" → "assemble …", "get the orders
//!   ready" → "prepare …";
//! - what not to do, beside what to do, goes: "go to shelf a, not shelf
//!   b", "don't go to the kitchen, go to shelf a instead";
//! - a measure of how goes ("drive at 0.5 m/s": the constitution reads
//!   it);
//! - "the cube, the red one" → "the red cube";
//! - "something green" → "the green thing";
//! - "look for the grey part there" → "… the grey part at there" (where
//!   it is: the place just named);
//! - a joiner left at the very end ("… to shelf b but") goes.
//!
//! Each needs its whole frame; anything else is left as written, so a
//! word the grammar does not know still stops the parse.

use super::*;

mod goal;
mod lead;
mod need;
mod order;

use goal::*;
use lead::*;
use need::*;
use order::*;

/// Words after an object that say what must happen to it.
pub(super) const MODALS: [&str; 16] = [
    "needs", "need", "has", "have", "must", "should", "ought", "is", "are", "goes", "go",
    "belongs", "belong", "to", "onto", "ends",
];

/// Where a thing is to be, after "is"/"should be"/"goes"/"belongs".
pub(super) const WHERE_TO: [&str; 6] = ["to", "on", "in", "at", "into", "onto"];

/// Participles with no regular ending, with the verb each is a form of.
pub(super) const IRREGULAR: [(&str, &str); 8] = [
    ("brought", "bring"),
    ("taken", "take"),
    ("sent", "bring"),
    ("gone", "bring"),
    ("found", "find"),
    ("shut", "close"),
    ("swept", "inspect"),
    ("put", "put"),
];

/// Who the fleet is asked to find ("we need *someone* to …").
pub(super) const AGENTS: [&[&str]; 11] = [
    &["someone"],
    &["somebody"],
    &["anyone"],
    &["anybody"],
    &["a", "robot"],
    &["a", "bot"],
    &["one", "robot"],
    &["one", "of", "the", "robots"],
    &["one", "of", "you"],
    &["the", "robots"],
    &["a", "worker"],
];

/// Nouns of an inspection ("give it a once-over").
pub(super) const LOOKS: [&[&str]; 10] = [
    &["once", "over"],
    &["onceover"],
    &["look", "over"],
    &["going", "over"],
    &["look"],
    &["check"],
    &["checkup"],
    &["inspection"],
    &["sweep"],
    &["scan"],
];

/// Words that may stand between "a" and the noun of an inspection.
pub(super) const LOOK_ADJECTIVES: [&str; 10] = [
    "quick", "good", "thorough", "proper", "full", "final", "careful", "brief", "close", "visual",
];

/// Verbs of filling a place with goods, destination first.
pub(super) const STOCK_VERBS: [&str; 5] = ["replenish", "restock", "refill", "resupply", "stock"];

/// The grammar's verb (or a template's) a participle is a form of:
/// "moved" → move, "brought" → bring, "organized" → organize.
pub(super) fn participle_verb(w: &str) -> Option<&'static str> {
    if let Some((_, v)) = IRREGULAR.iter().find(|(p, _)| *p == w) {
        return Some(v);
    }
    if !w.ends_with("ed") {
        return None;
    }
    if let Some(v) = verb_stem(w) {
        return Some(v);
    }
    // A template's own verb ("organized", "assembled", "catalogued").
    let stem_d = &w[..w.len() - 1];
    let stem_ed = &w[..w.len() - 2];
    crate::templates::TEMPLATES
        .iter()
        .flat_map(|t| t.words.iter().copied())
        .find(|t| *t == stem_d || *t == stem_ed)
}

pub(super) fn at(toks: &[String], i: usize, phrase: &[&str]) -> bool {
    i + phrase.len() <= toks.len() && phrase.iter().zip(&toks[i..]).all(|(p, t)| p == t)
}

pub(super) fn joiner(w: &str) -> bool {
    crate::vocab::JOINERS.contains(&w) || w == "but"
}

pub(super) fn grammar_verb(w: &str) -> bool {
    crate::vocab::VERBS.contains(&w)
}

/// Whether `w` names something a mission can be about: an object's kind
/// or id word, a generic noun ("thing"), a pronoun, or a place's word.
pub(super) fn thing_word(w: &str, v: &Vocabulary) -> bool {
    lexicon::in_class(w, Class::InventoryNouns)
        || lexicon::in_class(w, Class::ManufacturingNouns)
        || v.object_kind(w).is_some()
        || lexicon::in_class(w, Class::GenericNouns)
        || lexicon::in_class(w, Class::Pronouns)
        || v.scenario_words().contains(w)
}

/// All of this module's passes, in order.
pub(super) fn frames(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let cheap = toks.iter().any(|w| {
        MODALS.contains(&w.as_str())
            || w.ends_with("ed")
            || IRREGULAR.iter().any(|(p, _)| p == w)
            || matches!(
                w.as_str(),
                "give"
                    | "bring"
                    | "get"
                    | "have"
                    | "want"
                    | "need"
                    | "someone"
                    | "somebody"
                    | "something"
                    | "anything"
                    | "sure"
                    | "ensure"
                    | "see"
            )
            || STOCK_VERBS.contains(&w.as_str())
            || AGENTS.iter().any(|a| a[a.len() - 1] == w)
            || joiner(w)
            || matches!(
                w.as_str(),
                "there"
                    | "before"
                    | "after"
                    | "together"
                    | "ready"
                    | "seems"
                    | "looks"
                    | "all"
                    | "one"
            )
            || lexicon::in_class(w, Class::Ordinals)
            || w.starts_with(|c: char| c.is_ascii_digit())
            || matches!(
                w.as_str(),
                "not" | "never" | "instead" | "skip" | "count" | "many" | "is" | "are"
            )
            || matches!(
                w.as_str(),
                "tell" | "ask" | "let" | "hey" | "another" | "me" | "back" | "needs" | "wants"
            )
            || lead_word(w)
            || SUBORDINATORS.contains(&w.as_str())
            || v.robot_ref(std::slice::from_ref(w), 0).is_some()
    });
    if !cheap {
        return toks;
    }
    let toks = address(lead(toks, v), v);
    let toks = place_has(make_sure(coloured_something(toks), v), v);
    let toks = statement(object_first(shorthand_lists(toks, v), v), v);
    // (A lead before a participle frame: "can we have the warehouse
    // organised" → "can we organise the warehouse" → the order.)
    let toks = lead(participles(toks, v), v);
    let toks = agents(toks);
    let toks = need_task(toks, v);
    let toks = once_over(toks, v);
    let toks = apposition(all_n(together_ready(sequence(measures(negation(toks))))), v);
    let toks = dislocation(toks, v);
    let toks = find_is(counting(to_me(bare_need(toks, v))));
    let mut toks = elided_it(trailing(there_after_object(stock(toks, v)), v));
    while toks.len() > 1 && toks.last().is_some_and(|w| joiner(w)) {
        toks.pop();
    }
    toks
}

/// The frames that read across sentences, run again on the sentences
/// joined: what not to do in one and what to do in the next ("Do not
/// enter the kitchen; instead fetch the green book").
pub(super) fn across_sentences(toks: Vec<String>) -> Vec<String> {
    negation(toks)
}

/// Whether `w` is a verb of the grammar in any form ("go", "going").
pub(super) fn verb_like(w: &str) -> bool {
    grammar_verb(w) || verb_stem(w).is_some()
}

/// Where each clause starts: the first word and every word after a joiner.
pub(super) fn clause_start(toks: &[String], i: usize) -> bool {
    i == 0 || joiner(&toks[i - 1])
}
