//! The frames of order and of what the grammar sets aside: sequence
//! words, what not to do, counting, "check whether … is", measures of
//! how, appositions, "all four", "put together" / "get ready" / "take
//! back", "there" after the object.

use super::*;

/// The order of steps said with sequence words: "first go to A, second
/// go to B" (an ordinal before a verb only counts), "go to A before going
/// to B" (A then B), "go to B after you go to A" (A then B).
pub(super) fn sequence(mut toks: Vec<String>) -> Vec<String> {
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
    // "… and to prepare the items": "and" and the verb.
    let mut i = 1;
    while i + 1 < toks.len() {
        if toks[i] == "to"
            && toks[i - 1] == "and"
            && (grammar_verb(&toks[i + 1])
                || crate::templates::trigger(&[toks[i + 1].as_str()]).is_some())
        {
            toks.remove(i);
        }
        i += 1;
    }
    // "go to rack b and after take the cup": "and after" before a verb is
    // "and then", as non-native speakers say it.
    for i in 1..toks.len().saturating_sub(1) {
        if toks[i] == "after"
            && toks[i - 1] == "and"
            && crate::vocab::VERBS.contains(&toks[i + 1].as_str())
        {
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
pub(super) fn negation(mut toks: Vec<String>) -> Vec<String> {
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
            ("never", Some(v)) if verb_like(v) && clause_start(&toks, i) => Some(i + 2),
            // "skip shelf b and go to shelf c"
            ("skip", Some(_)) if clause_start(&toks, i) => Some(i + 1),
            _ => None,
        };
        if let Some(after) = negated_verb {
            let end = clause_end(&toks, after);
            // (Also at the end, after what to do: "recharge at the dock,
            // but don't go near the exit door".)
            let ordered_before = (0..i).any(|k| grammar_verb(&toks[k]));
            if end < toks.len() || ordered_before {
                let end = if toks.get(end).is_some_and(|w| joiner(w)) {
                    end + 1
                } else {
                    end
                };
                toks.drain(i..end);
                continue;
            }
        }
        // "…, not shelf b", "instead of shelf c": after what to do.
        let instead_of = w == "instead" && next == Some("of");
        // ("the cup that is not in the kitchen": a filter, the parser's.)
        let relative = i >= 2
            && matches!(toks[i - 1].as_str(), "is" | "are")
            && matches!(toks[i - 2].as_str(), "that" | "which");
        if (w == "not" && i > 0 && !relative && !next.is_some_and(verb_like)) || instead_of {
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
pub(super) fn counting(toks: Vec<String>) -> Vec<String> {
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
pub(super) fn find_is(mut toks: Vec<String>) -> Vec<String> {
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
pub(super) const UNITS: [&[&str]; 14] = [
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
pub(super) fn measures(mut toks: Vec<String>) -> Vec<String> {
    let mut i = 0;
    while i < toks.len() {
        let number = toks[i].starts_with(|c: char| c.is_ascii_digit())
            && toks[i].bytes().all(|b| b.is_ascii_digit() || b == b'.');
        if let Some(u) = UNITS.iter().find(|u| number && at(&toks, i + 1, u)) {
            let from = if i > 0
                && matches!(
                    toks[i - 1].as_str(),
                    "at" | "with" | "of" | "under" | "below" | "than" | "about" | "max"
                ) {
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
pub(super) fn apposition(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let mut i = 0;
    while i + 3 < toks.len() {
        if toks[i + 1] == "the" && matches!(v.object_kind(&toks[i]), Some((_, false))) {
            let mut k = i + 2;
            while k < toks.len() && k - i < 6 && v.is_object_adjective(&toks[k]) {
                k += 1;
            }
            // "the book, the green book": the kind said again.
            let again = toks.get(k).is_some_and(|w| *w == toks[i]);
            if k > i + 2 && (again || toks.get(k).is_some_and(|w| w == "one")) {
                let adjs: Vec<String> = toks[i + 2..k].to_vec();
                // ("the box, the blue box I mean")
                let end = if at(&toks, k + 1, &["i", "mean"]) {
                    k + 2
                } else {
                    k
                };
                toks.drain(i + 1..=end);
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
pub(super) fn all_n(mut toks: Vec<String>) -> Vec<String> {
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

/// "put the components together" → "assemble the components"; "get the
/// orders ready (for shipping)" → "prepare the orders …".
pub(super) fn together_ready(mut toks: Vec<String>) -> Vec<String> {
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
pub(super) const FIND_OR_TAKE: [&str; 13] = [
    "find", "look", "locate", "search", "seek", "spot", "pick", "grab", "fetch", "collect",
    "retrieve", "lift", "grasp",
];

/// "… and look for the grey part there" → "… the grey part at there": a
/// "there" right after the object of a clause that finds or takes it, at
/// the clause's end, is where the object is (the place named before).
pub(super) fn there_after_object(mut toks: Vec<String>) -> Vec<String> {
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

/// "take the box and put on shelf d": the object of a put said once, in
/// the clause before, is "it".
pub(super) fn elided_it(mut toks: Vec<String>) -> Vec<String> {
    let mut i = 1;
    while i + 1 < toks.len() {
        let put = matches!(toks[i].as_str(), "put" | "place" | "set" | "leave" | "drop");
        if put
            && matches!(toks[i - 1].as_str(), "and" | "then")
            && matches!(
                toks[i + 1].as_str(),
                "on" | "in" | "at" | "onto" | "into" | "inside" | "down"
            )
        {
            toks.insert(i + 1, "it".into());
        }
        i += 1;
    }
    toks
}

/// "the red cup, take it to the kitchen" → "take the red cup to the
/// kitchen": an object said first, then the order about "it".
pub(super) fn dislocation(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let Some(j) = toks.iter().take(9).position(|w| grammar_verb(w)) else {
        return toks;
    };
    let np = &toks[..j];
    let object = np.iter().any(|w| v.object_kind(w).is_some());
    let plain = !np
        .iter()
        .any(|w| joiner(w) || MODALS.contains(&w.as_str()) || w == "it");
    if j == 0 || !object || !plain {
        return toks;
    }
    let Some(p) =
        (j + 1..toks.len().min(j + 4)).find(|&k| matches!(toks[k].as_str(), "it" | "them"))
    else {
        return toks;
    };
    let np: Vec<String> = toks.drain(..j).collect();
    let p = p - j;
    toks.splice(p..=p, np);
    toks
}
