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

/// Words after an object that say what must happen to it.
const MODALS: [&str; 15] = [
    "needs", "need", "has", "have", "must", "should", "ought", "is", "are", "goes", "go",
    "belongs", "belong", "to", "onto",
];

/// Where a thing is to be, after "is"/"should be"/"goes"/"belongs".
const WHERE_TO: [&str; 6] = ["to", "on", "in", "at", "into", "onto"];

/// Participles with no regular ending, with the verb each is a form of.
const IRREGULAR: [(&str, &str); 8] = [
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
const AGENTS: [&[&str]; 11] = [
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
const LOOKS: [&[&str]; 10] = [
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
const LOOK_ADJECTIVES: [&str; 10] = [
    "quick", "good", "thorough", "proper", "full", "final", "careful", "brief", "close", "visual",
];

/// Verbs of filling a place with goods, destination first.
const STOCK_VERBS: [&str; 5] = ["replenish", "restock", "refill", "resupply", "stock"];

/// The grammar's verb (or a template's) a participle is a form of:
/// "moved" → move, "brought" → bring, "organized" → organize.
fn participle_verb(w: &str) -> Option<&'static str> {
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

fn at(toks: &[String], i: usize, phrase: &[&str]) -> bool {
    i + phrase.len() <= toks.len() && phrase.iter().zip(&toks[i..]).all(|(p, t)| p == t)
}

fn joiner(w: &str) -> bool {
    crate::vocab::JOINERS.contains(&w) || w == "but"
}

fn grammar_verb(w: &str) -> bool {
    crate::vocab::VERBS.contains(&w)
}

/// Whether `w` names something a mission can be about: an object's kind
/// or id word, a generic noun ("thing"), a pronoun, or a place's word.
fn thing_word(w: &str, v: &Vocabulary) -> bool {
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
            || v.robot_ref(std::slice::from_ref(w), 0).is_some()
    });
    if !cheap {
        return toks;
    }
    let toks = address(toks, v);
    let toks = make_sure(coloured_something(toks), v);
    let toks = statement(object_first(toks, v), v);
    let toks = participles(toks, v);
    let toks = agents(toks);
    let toks = need_task(toks);
    let toks = once_over(toks, v);
    let toks = apposition(all_n(together_ready(sequence(measures(negation(toks))))), v);
    let toks = find_is(counting(to_me(bare_need(toks, v))));
    let mut toks = there_after_object(stock(toks, v));
    while toks.len() > 1 && toks.last().is_some_and(|w| joiner(w)) {
        toks.pop();
    }
    toks
}

/// A mission addressed to a robot: "worker-1, go to shelf a", "hey
/// scout, find the bottle", "all robots return to base", "have worker-3
/// bring the bottle", "tell scout-1 to find the book", "send worker-2 to
/// the kitchen" → the order alone. The fleet's consensus decides which
/// robot does each task; the robot named is not a target of the order.
fn address(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let mut i = 0;
    while i < toks.len() {
        if clause_start(&toks, i) {
            let mut j = i;
            while toks.get(j).is_some_and(|w| {
                matches!(
                    w.as_str(),
                    "hey" | "ok" | "okay" | "yo" | "attention" | "can" | "could" | "would" | "will"
                )
            }) {
                j += 1;
            }
            // "one robot go to a and another go to b"
            let another = toks.get(j).is_some_and(|w| w == "another").then(|| {
                1 + usize::from(
                    toks.get(j + 1)
                        .is_some_and(|w| matches!(w.as_str(), "robot" | "one")),
                )
            });
            if let Some(n) = v.robot_ref(&toks, j).or(another) {
                let mut k = j + n;
                while toks.get(k).is_some_and(|w| w == "please") {
                    k += 1;
                }
                let order = |w: &String| {
                    grammar_verb(w) || crate::templates::trigger(&[w.as_str()]).is_some()
                };
                if toks.get(k).is_some_and(order) {
                    toks.drain(j..j + n);
                    i = j + 1;
                    continue;
                }
            }
        }
        if matches!(
            toks[i].as_str(),
            "have" | "get" | "tell" | "ask" | "send" | "let"
        ) {
            if let Some(n) = v.robot_ref(&toks, i + 1) {
                let k = i + 1 + n;
                let to = toks.get(k).is_some_and(|w| w == "to");
                let k2 = k + usize::from(to);
                if toks.get(k2).is_some_and(|w| grammar_verb(w)) {
                    toks.drain(i..k2);
                    continue;
                }
                if toks[i] == "send" && to {
                    toks.splice(i..k, ["go".to_string()]);
                    continue;
                }
            }
        }
        i += 1;
    }
    toks
}

/// "something green" → "the green thing" (a thing of that colour; alone,
/// "something" stays too vague to act on).
fn coloured_something(mut toks: Vec<String>) -> Vec<String> {
    let mut i = 0;
    while i + 1 < toks.len() {
        if matches!(toks[i].as_str(), "something" | "anything")
            && lexicon::in_class(&toks[i + 1], Class::Colours)
        {
            let colour = std::mem::take(&mut toks[i + 1]);
            toks.splice(i..i + 2, ["the".to_string(), colour, "thing".to_string()]);
            i += 3;
            continue;
        }
        i += 1;
    }
    toks
}

/// Whether `w` is a verb of the grammar in any form ("go", "going").
fn verb_like(w: &str) -> bool {
    grammar_verb(w) || verb_stem(w).is_some()
}

/// The order of steps said with sequence words: "first go to A, second
/// go to B" (an ordinal before a verb only counts), "go to A before going
/// to B" (A then B), "go to B after you go to A" (A then B).
fn sequence(mut toks: Vec<String>) -> Vec<String> {
    // Ordinals before a verb.
    let mut i = 0;
    while i + 1 < toks.len() {
        // (Every ordinal, "first" to "tenth", ends so.)
        let w = toks[i].as_str();
        let ordinal =
            (w.ends_with("st") || w.ends_with("nd") || w.ends_with("rd") || w.ends_with("th"))
                && lexicon::in_class(w, Class::Ordinals);
        if ordinal && verb_like(&toks[i + 1]) {
            toks.remove(i);
            continue;
        }
        i += 1;
    }
    // "A before B": A then B.
    for i in 1..toks.len().saturating_sub(1) {
        if toks[i] == "before" && verb_like(&toks[i + 1]) {
            toks[i] = "then".into();
        }
    }
    // "B after you A": A then B (not "after that", a joiner).
    let after = (1..toks.len()).find(|&i| {
        toks[i] == "after"
            && !matches!(
                toks.get(i + 1).map(String::as_str),
                Some("that" | "this" | "which")
            )
            && toks[i + 1..].iter().take(3).any(|w| verb_like(w))
    });
    if let Some(i) = after {
        let mut tail = toks.split_off(i);
        tail.remove(0);
        while tail
            .first()
            .is_some_and(|w| matches!(w.as_str(), "you" | "we" | "having" | "have"))
        {
            tail.remove(0);
        }
        let end = tail.iter().position(|w| joiner(w)).unwrap_or(tail.len());
        let rest = tail.split_off(end);
        tail.push("then".into());
        tail.extend(toks);
        tail.extend(rest);
        return tail;
    }
    toks
}

/// What not to do, said beside what to do: "go to shelf a, not shelf b",
/// "take the blue cup, not the red one", "don't go to the kitchen, go to
/// shelf a instead", "go to b instead of c" → only what to do. A negation
/// with nothing else to do is left as written (and not understood).
fn negation(mut toks: Vec<String>) -> Vec<String> {
    let clause_end = |toks: &[String], from: usize| {
        (from..toks.len())
            .find(|&j| grammar_verb(&toks[j]) || joiner(&toks[j]))
            .unwrap_or(toks.len())
    };
    let mut i = 0;
    while i < toks.len() {
        let w = toks[i].as_str();
        let next = toks.get(i + 1).map(String::as_str);
        // "do not go to the kitchen (,) go to shelf a": the negated clause
        // goes when an order follows it.
        let negated_verb = match (w, next) {
            ("do", Some("not")) => toks.get(i + 2).filter(|v| verb_like(v)).map(|_| i + 3),
            ("never", Some(v)) if verb_like(v) => Some(i + 2),
            // "skip shelf b and go to shelf c"
            ("skip", Some(_)) if clause_start(&toks, i) => Some(i + 1),
            _ => None,
        };
        if let Some(after) = negated_verb {
            let end = clause_end(&toks, after);
            if end < toks.len() {
                let end = if joiner(&toks[end]) { end + 1 } else { end };
                toks.drain(i..end);
                continue;
            }
        }
        // "…, not shelf b", "instead of shelf c": after what to do.
        let instead_of = w == "instead" && next == Some("of");
        if (w == "not" && i > 0 && !next.is_some_and(verb_like)) || instead_of {
            let from = if instead_of { i + 2 } else { i + 1 };
            let end = clause_end(&toks, from);
            if end > from && (i > 0 || end < toks.len()) {
                toks.drain(i..end);
                continue;
            }
        }
        if w == "instead" {
            toks.remove(i);
            continue;
        }
        i += 1;
    }
    toks
}

/// "count the boxes on shelf a", "how many boxes are on shelf a" → "take
/// inventory at shelf a": counting what is at a place is its inventory.
fn counting(toks: Vec<String>) -> Vec<String> {
    let Some(i) = toks.iter().position(|w| w == "count").or_else(|| {
        toks.windows(2)
            .position(|w| w[0] == "how" && w[1] == "many")
    }) else {
        return toks;
    };
    if !clause_start(&toks, i) {
        return toks;
    }
    let Some(p) = toks[i..]
        .iter()
        .take(8)
        .position(|w| matches!(w.as_str(), "on" | "in" | "at"))
        .map(|p| p + i)
    else {
        return toks;
    };
    let mut out: Vec<String> = toks[..i].to_vec();
    out.extend(["take", "inventory", "at"].map(String::from));
    out.extend(toks[p + 1..].iter().cloned());
    out
}

/// "find the bottle is in the kitchen" (from "check whether the bottle is
/// in the kitchen") → "find the bottle in the kitchen".
fn find_is(mut toks: Vec<String>) -> Vec<String> {
    let mut i = 1;
    while i + 1 < toks.len() {
        if matches!(toks[i].as_str(), "is" | "are")
            && lexicon::in_class(&toks[i + 1], Class::FilterPrepositions)
        {
            let verb = toks[..i]
                .iter()
                .rev()
                .take_while(|w| !joiner(w))
                .find(|w| grammar_verb(w));
            if verb.is_some_and(|w| matches!(w.as_str(), "find" | "look" | "locate" | "where")) {
                toks.remove(i);
                continue;
            }
        }
        i += 1;
    }
    toks
}

/// Units of a speed or a force, as the tokenizer splits them ("m/s" is
/// "m s").
const UNITS: [&[&str]; 14] = [
    &["m", "s"],
    &["mps"],
    &["m", "per", "s"],
    &["metres", "per", "second"],
    &["meters", "per", "second"],
    &["metre", "per", "second"],
    &["meter", "per", "second"],
    &["km", "h"],
    &["kph"],
    &["kmh"],
    &["mph"],
    &["n"],
    &["newtons"],
    &["newton"],
];

/// "drive at 0.5 m/s", "push with 20 N": a measure of how (the
/// constitution reads it and caps it); the grammar reads the mission
/// without it.
fn measures(mut toks: Vec<String>) -> Vec<String> {
    let mut i = 0;
    while i < toks.len() {
        let number = toks[i].starts_with(|c: char| c.is_ascii_digit())
            && toks[i].bytes().all(|b| b.is_ascii_digit() || b == b'.');
        if let Some(u) = UNITS.iter().find(|u| number && at(&toks, i + 1, u)) {
            let from = if i > 0 && matches!(toks[i - 1].as_str(), "at" | "with" | "of") {
                i - 1
            } else {
                i
            };
            toks.drain(from..i + 1 + u.len());
            i = from;
            continue;
        }
        i += 1;
    }
    toks
}

/// "the cube, the red one" → "the red cube": a second phrase that only
/// says which one, after the kind.
fn apposition(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let mut i = 0;
    while i + 3 < toks.len() {
        if toks[i + 1] == "the" && matches!(v.object_kind(&toks[i]), Some((_, false))) {
            let mut k = i + 2;
            while k < toks.len() && k - i < 6 && v.is_object_adjective(&toks[k]) {
                k += 1;
            }
            if k > i + 2 && toks.get(k).is_some_and(|w| w == "one") {
                let adjs: Vec<String> = toks[i + 2..k].to_vec();
                toks.drain(i + 1..=k);
                let n = adjs.len();
                toks.splice(i..i, adjs);
                i += n + 1;
                continue;
            }
        }
        i += 1;
    }
    toks
}

/// "all four shelves" → "all shelves": the count after "all" says nothing
/// more.
fn all_n(mut toks: Vec<String>) -> Vec<String> {
    let mut i = 0;
    while i + 1 < toks.len() {
        let count = |w: &str| {
            lexicon::in_class(w, Class::NumberWords) || w.bytes().all(|b| b.is_ascii_digit())
        };
        if toks[i] == "all" && count(&toks[i + 1]) {
            toks.remove(i + 1);
        }
        i += 1;
    }
    toks
}

/// "bring me the cup", "bring the cup to me", "bring the cup over here to
/// me" → "fetch the cup": the fleet does not know where the operator is,
/// so it fetches (the delivery stays open).
fn to_me(mut toks: Vec<String>) -> Vec<String> {
    let Some(b) = toks
        .iter()
        .position(|w| matches!(w.as_str(), "bring" | "carry" | "take"))
    else {
        return toks;
    };
    if toks.get(b + 1).is_some_and(|w| w == "me") {
        toks[b] = "fetch".into();
        toks.remove(b + 1);
        return toks;
    }
    let end = toks[b + 1..]
        .iter()
        .position(|w| joiner(w) || grammar_verb(w))
        .map_or(toks.len(), |e| e + b + 1);
    if let Some(t) =
        (b + 1..end.saturating_sub(1)).find(|&t| toks[t] == "to" && toks[t + 1] == "me")
    {
        let from = if t > b + 1 && matches!(toks[t - 1].as_str(), "over" | "back") {
            t - 1
        } else {
            t
        };
        toks.drain(from..t + 2);
        toks[b] = "fetch".into();
    }
    toks
}

/// "need the red cube at the table" (the subject left out) → "bring …".
fn bare_need(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    if toks
        .first()
        .is_some_and(|w| matches!(w.as_str(), "need" | "want" | "needs" | "wants"))
        && toks
            .get(1)
            .is_some_and(|w| lexicon::in_class(w, Class::Determiners) || thing_word(w, v))
    {
        toks[0] = "bring".into();
    }
    toks
}

/// "put the components together" → "assemble the components"; "get the
/// orders ready (for shipping)" → "prepare the orders …".
fn together_ready(mut toks: Vec<String>) -> Vec<String> {
    for (verbs, particle, verb) in [
        (
            &["put", "bring", "fit", "piece"][..],
            "together",
            "assemble",
        ),
        (&["get", "make"][..], "ready", "prepare"),
        // "take the white cup back": to its own place.
        (&["take"][..], "back", "put back"),
    ] {
        let Some(p) = toks.iter().position(|w| w == particle) else {
            continue;
        };
        let Some(v) = toks[..p]
            .iter()
            .rposition(|w| verbs.contains(&w.as_str()))
            .filter(|v| p - v <= 6)
        else {
            continue;
        };
        // (Only at the end of its clause: "take the cup back to the
        // kitchen" goes to the kitchen.)
        let last = toks.get(p + 1).is_none_or(|w| joiner(w));
        if particle == "back" && !last {
            continue;
        }
        toks.remove(p);
        let mut words = verb.split(' ');
        toks[v] = words.next().unwrap_or(verb).into();
        if let Some(back) = words.next() {
            toks.insert(p, back.into());
        }
    }
    toks
}

/// Verbs whose object may be followed by "there" meaning "at the place
/// just named" ("look for the grey part there").
const FIND_OR_TAKE: [&str; 13] = [
    "find", "look", "locate", "search", "seek", "spot", "pick", "grab", "fetch", "collect",
    "retrieve", "lift", "grasp",
];

/// "… and look for the grey part there" → "… the grey part at there": a
/// "there" right after the object of a clause that finds or takes it, at
/// the clause's end, is where the object is (the place named before).
fn there_after_object(mut toks: Vec<String>) -> Vec<String> {
    let mut i = 1;
    while i < toks.len() {
        if toks[i] != "there" {
            i += 1;
            continue;
        }
        let end = toks.get(i + 1).is_none_or(|n| joiner(n));
        let after_noun = !lexicon::in_class(&toks[i - 1], Class::Prepositions)
            && !lexicon::in_class(&toks[i - 1], Class::MotionPreps)
            && !grammar_verb(&toks[i - 1]);
        if end && after_noun {
            let verb = toks[..i]
                .iter()
                .rev()
                .take_while(|w| !joiner(w))
                .find(|w| grammar_verb(w));
            if verb.is_some_and(|w| FIND_OR_TAKE.contains(&w.as_str())) {
                toks.insert(i, "at".into());
                i += 1;
            }
        }
        i += 1;
    }
    toks
}

/// Where each clause starts: the first word and every word after a joiner.
fn clause_start(toks: &[String], i: usize) -> bool {
    i == 0 || joiner(&toks[i - 1])
}

/// "the red cup needs to go to …" → "bring the red cup to …".
fn object_first(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let found = (0..toks.len()).find_map(|i| object_frame(&toks, i, v).map(|f| (i, f)));
    let Some((i, (m, verb, rest))) = found else {
        return toks;
    };
    // The clauses after it are read as written.
    let tail = toks.split_off(rest.max(m));
    let mut np = toks.split_off(i);
    np.truncate(m - i);
    toks.push(verb.to_string());
    toks.extend(np);
    toks.extend(tail);
    toks
}

/// The frame of [`object_first`] at word `i`: where its object phrase ends
/// (`m`), the verb it means, and where the rest of the clause starts.
fn object_frame(toks: &[String], i: usize, v: &Vocabulary) -> Option<(usize, &'static str, usize)> {
    if !clause_start(toks, i) || grammar_verb(&toks[i]) {
        return None;
    }
    // The object phrase: up to eight words without a verb or a joiner,
    // naming something, then a modal.
    let mut m = i;
    while m < toks.len() && m - i < 8 && !MODALS.contains(&toks[m].as_str()) {
        if grammar_verb(&toks[m]) || joiner(&toks[m]) {
            break;
        }
        m += 1;
    }
    if m == i || m >= toks.len() || !MODALS.contains(&toks[m].as_str()) {
        return None;
    }
    if !toks[i..m].iter().any(|w| thing_word(w, v)) {
        return None;
    }
    let is = matches!(toks[m].as_str(), "is" | "are");
    let mut k = m + 1;
    if toks.get(k).is_some_and(|w| w == "got") {
        k += 1;
    }
    let to = toks.get(k).is_some_and(|w| w == "to");
    if to {
        k += 1;
    }
    let modal = toks[m].as_str();
    let object = toks[i..m].iter().any(|w| v.object_kind(w).is_some());
    let where_to = |j: usize| toks.get(j).is_some_and(|w| WHERE_TO.contains(&w.as_str()));
    let (verb, rest) = match toks.get(k).map(String::as_str) {
        // Shorthand, no verb at all: "red cup to kitchen pls", "bottle ->
        // inspection bay" (an object, then where).
        _ if matches!(modal, "to" | "onto") => {
            // (The phrase starts as an object phrase does: "push the crate
            // to shelf b" is not one.)
            let np_start = lexicon::in_class(&toks[i], Class::Determiners)
                || v.is_object_adjective(&toks[i])
                || v.object_kind(&toks[i]).is_some()
                || v.scenario_words().contains(&toks[i]);
            (object && np_start && shorthand(toks, i, m)).then_some(("bring", m))?
        }
        // "the red cube goes on shelf b", "belongs in the kitchen"
        _ if matches!(modal, "goes" | "go" | "belongs" | "belong") => {
            (object && where_to(m + 1)).then_some(("bring", m + 1))?
        }
        // "… needs to go to", "… has to get to", "… should go to"
        Some("go" | "get") if to || matches!(modal, "should" | "must") => ("bring", k + 1),
        // "the blue box should be on shelf a"
        Some("be") if object && !is && where_to(k + 1) => ("bring", k + 1),
        // "… has to be brought to", "… is to be moved"
        Some("be" | "get") if to || !is => (participle_verb(toks.get(k + 1)?)?, k + 2),
        // "… needs moving"
        Some(p) if !to && !is && p.ends_with("ing") => (verb_stem(p)?, k + 1),
        _ => return None,
    };
    Some((m, verb, rest))
}

/// A statement before the order, about what the order is about: "the
/// exit door is stuck, open it" → "open the exit door"; "the cup is on
/// the table, bring it here" → "bring the cup on the table here". The
/// first "it"/"them" of the order is the thing stated about; with none,
/// the statement goes. Statements about people are `talk`'s.
fn statement(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let Some(m) = toks
        .iter()
        .take(8)
        .position(|w| matches!(w.as_str(), "is" | "are" | "seems" | "looks"))
    else {
        return toks;
    };
    let np = &toks[..m];
    let about = np.iter().any(|w| thing_word(w, v) || w == "door");
    let living = np.iter().any(|w| lexicon::in_class(w, Class::Living));
    if m == 0 || !about || living || np.iter().any(|w| verb_like(w) || joiner(w)) {
        return toks;
    }
    // The order starts at the first verb after the statement.
    // ("the door is open, close it": the word after "is" is what is said.)
    let order_verb = |w: &str| grammar_verb(w) || (w.ends_with("ing") && verb_stem(w).is_some());
    let Some(j) = (m + 2..toks.len().min(m + 12)).find(|&j| order_verb(&toks[j])) else {
        return toks;
    };
    let said = &toks[m + 1..j];
    if said.iter().any(|w| matches!(w.as_str(), "to" | "not")) {
        return toks;
    }
    // "… is on the table": where it is, as the object phrase's filter.
    let mut thing: Vec<String> = np.to_vec();
    if said
        .first()
        .is_some_and(|w| lexicon::in_class(w, Class::FilterPrepositions))
    {
        thing.extend(said.iter().filter(|w| !joiner(w)).cloned());
    }
    let mut order = toks.split_off(j);
    if let Some(p) = order
        .iter()
        .position(|w| matches!(w.as_str(), "it" | "them"))
    {
        order.splice(p..=p, thing);
    }
    order
}

/// Whether the words from `i` are an object, then `to` at `m`, then
/// where, and nothing else in the clause ("red cup to kitchen pls").
fn shorthand(toks: &[String], i: usize, m: usize) -> bool {
    let linked = toks[m - 1..=m]
        .iter()
        .any(|w| matches!(w.as_str(), "next" | "close" | "due"));
    let clause = toks[m..].iter().take_while(|w| !joiner(w));
    // After "and" an object is more likely one of a list ("bring both
    // books and the cup to the table").
    let own_clause = i == 0 || toks[i - 1] != "and";
    own_clause
        && !linked
        && !toks[i..m].iter().any(|w| w == "from")
        && clause.clone().all(|w| {
            !grammar_verb(w) && !(MODALS.contains(&w.as_str()) && !WHERE_TO.contains(&w.as_str()))
        })
}

/// How an operator asks for a state of things.
const SURE_LEADS: [&[&str]; 6] = [
    &["make", "sure"],
    &["make", "sure", "that"],
    &["ensure"],
    &["ensure", "that"],
    &["see", "that"],
    &["see", "to", "it", "that"],
];

/// "make sure the kitchen door is closed" → "close the kitchen door";
/// "make sure the cup is on the table" → "bring the cup on the table".
fn make_sure(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let lead = (0..toks.len()).find_map(|i| {
        SURE_LEADS
            .iter()
            .filter(|l| at(&toks, i, l))
            .map(|l| l.len())
            .max()
            .map(|n| (i, n))
    });
    let Some((i, n)) = lead else {
        return toks;
    };
    let Some(m) = toks[i + n..]
        .iter()
        .take(8)
        .position(|w| matches!(w.as_str(), "is" | "are" | "gets" | "get"))
        .map(|m| m + i + n)
    else {
        return toks;
    };
    let np = &toks[i + n..m];
    if np.is_empty() || !np.iter().any(|w| thing_word(w, v)) {
        return toks;
    }
    let state = toks.get(m + 1).map(String::as_str);
    let (verb, rest) = match state {
        Some("closed" | "shut") => ("close", m + 2),
        Some("open" | "opened") => ("open", m + 2),
        Some(w) if WHERE_TO.contains(&w) => ("bring", m + 1),
        _ => return toks,
    };
    let mut out: Vec<String> = toks[..i].to_vec();
    out.push(verb.into());
    out.extend(np.iter().cloned());
    out.extend(toks[rest..].iter().cloned());
    out
}

/// "bring the crate moved to …" → "move the crate to …"; "get the
/// warehouse organized" → "organize the warehouse".
fn participles(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let mut i = 0;
    while i < toks.len() {
        if matches!(toks[i].as_str(), "bring" | "get" | "have" | "want" | "need") {
            let mut p = i + 1;
            while p < toks.len() && p - i <= 8 {
                let w = toks[p].as_str();
                if joiner(w) || grammar_verb(w) {
                    break;
                }
                if w != "put" && participle_verb(w).is_some() {
                    break;
                }
                p += 1;
            }
            let verb = toks
                .get(p)
                .filter(|w| *w != "put")
                .and_then(|w| participle_verb(w));
            let named = toks[i + 1..p.min(toks.len())]
                .iter()
                .any(|w| thing_word(w, v));
            if let (Some(verb), true) = (verb, named && p > i + 1) {
                let np: Vec<String> = toks[i + 1..p].to_vec();
                let mut next = vec![verb.to_string()];
                next.extend(np);
                toks.splice(i..=p, next);
            }
        }
        i += 1;
    }
    toks
}

/// "bring someone to check on rack a" → "check on rack a"; "someone grab
/// the bottle" → "grab the bottle".
fn agents(mut toks: Vec<String>) -> Vec<String> {
    let mut i = 0;
    while i < toks.len() {
        if clause_start(&toks, i) {
            if let Some(a) = AGENTS.iter().find(|a| at(&toks, i, a)) {
                if toks.get(i + a.len()).is_some_and(|w| grammar_verb(w)) {
                    toks.drain(i..i + a.len());
                    continue;
                }
            }
        }
        if matches!(
            toks[i].as_str(),
            "bring" | "get" | "have" | "need" | "want" | "ask" | "tell" | "send"
        ) {
            if let Some(a) = AGENTS.iter().find(|a| at(&toks, i + 1, a)) {
                let to = i + 1 + a.len();
                let verb = toks.get(to + 1).is_some_and(|w| grammar_verb(w));
                if toks.get(to).is_some_and(|w| w == "to") && verb {
                    toks.drain(i..=to);
                    continue;
                }
            }
        }
        i += 1;
    }
    toks
}

/// Nouns of a fleet template's work, as needed ("we need a full stock
/// count of rack c", "I want an inspection of the products").
const TASK_NOUNS: [&str; 6] = [
    "inventory",
    "stocktake",
    "inspection",
    "quality",
    "assembly",
    "catalogue",
];

/// "(we need →) bring a full inventory of rack c" → "do inventory of rack
/// c": a need of a template's work is the work.
fn need_task(mut toks: Vec<String>) -> Vec<String> {
    let mut i = 0;
    while i < toks.len() {
        if toks[i] == "bring" {
            let mut n = i + 1;
            while toks.get(n).is_some_and(|w| {
                matches!(w.as_str(), "a" | "an" | "the" | "new" | "complete")
                    || LOOK_ADJECTIVES.contains(&w.as_str())
            }) {
                n += 1;
            }
            if toks
                .get(n)
                .is_some_and(|w| TASK_NOUNS.contains(&w.as_str()))
            {
                toks.splice(i..n, ["do".to_string()]);
            }
        }
        i += 1;
    }
    toks
}

/// "give the packing station a quick once-over" → "inspect the packing
/// station".
fn once_over(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let mut i = 0;
    while i < toks.len() {
        if toks[i] == "give" {
            let mut a = i + 1;
            while a < toks.len() && a - i <= 8 && !matches!(toks[a].as_str(), "a" | "an") {
                a += 1;
            }
            let mut n = a + 1;
            while toks
                .get(n)
                .is_some_and(|w| LOOK_ADJECTIVES.contains(&w.as_str()))
            {
                n += 1;
            }
            let look = LOOKS.iter().find(|l| at(&toks, n, l));
            let named = toks[i + 1..a.min(toks.len())]
                .iter()
                .any(|w| thing_word(w, v));
            if let (Some(l), true) = (look, a < toks.len() && a > i + 1 && named) {
                let mut next = vec!["inspect".to_string()];
                next.extend(toks[i + 1..a].iter().cloned());
                toks.splice(i..n + l.len(), next);
            }
        }
        i += 1;
    }
    toks
}

/// "replenish rack c with part 2" → "bring part 2 to rack c".
fn stock(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let Some(i) = toks.iter().position(|w| STOCK_VERBS.contains(&w.as_str())) else {
        return toks;
    };
    let Some(w) = toks[i..].iter().position(|w| w == "with").map(|w| w + i) else {
        return toks;
    };
    let end = toks[w..]
        .iter()
        .position(|t| joiner(t))
        .map_or(toks.len(), |e| e + w);
    let place = &toks[i + 1..w];
    let goods = &toks[w + 1..end];
    let is_place = place.iter().any(|p| v.scenario_words().contains(p))
        && !place.iter().any(|p| v.object_kind(p).is_some());
    if !is_place || goods.is_empty() || w - i > 6 {
        return toks;
    }
    let mut out: Vec<String> = toks[..i].to_vec();
    out.push("bring".into());
    out.extend(goods.iter().cloned());
    out.push("to".into());
    out.extend(place.iter().cloned());
    out.extend(toks[end..].iter().cloned());
    out
}
