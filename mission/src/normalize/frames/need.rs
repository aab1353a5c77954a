//! The frames of a need or a description: the object first, shorthand
//! without a verb, statements before the order, participles after the
//! object, robots addressed or asked for, inspections and stock said as
//! nouns, "make sure", the operator as the destination.

use super::*;

/// "the red cup needs to go to …" → "bring the red cup to …".
pub(super) fn object_first(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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
pub(super) fn object_frame(
    toks: &[String],
    i: usize,
    v: &Vocabulary,
) -> Option<(usize, &'static str, usize)> {
    if !clause_start(toks, i) || grammar_verb(&toks[i]) {
        return None;
    }
    // The object phrase: up to eight words without a verb or a joiner,
    // naming something, then a modal.
    let mut m = i;
    while m < toks.len() && m - i < 8 && !MODALS.contains(&toks[m].as_str()) {
        // ("the bottle and the red cup to rack d": a list, not a clause.)
        let list = toks[m] == "and"
            && m > i
            && toks
                .get(m + 1)
                .is_some_and(|n| !grammar_verb(n) && !joiner(n));
        if grammar_verb(&toks[m]) || (joiner(&toks[m]) && !list) {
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
            let first = toks[i].as_str();
            let ordinal = lexicon::in_class(first, Class::Ordinals)
                || (first.starts_with(|c: char| c.is_ascii_digit())
                    && ["st", "nd", "rd", "th"].iter().any(|s| first.ends_with(s)));
            let np_start = lexicon::in_class(&toks[i], Class::Determiners)
                || ordinal
                || crate::vocab::number(first).is_some()
                || v.is_object_adjective(&toks[i])
                || v.object_kind(&toks[i]).is_some()
                || v.scenario_words().contains(&toks[i])
                || matches!(first, "both" | "all" | "each" | "every")
                || lexicon::in_class(first, Class::GenericNouns);
            // ("thing on rack b -> packing": a generic noun names an object.)
            let object = object
                || toks[i..m]
                    .iter()
                    .any(|w| lexicon::in_class(w, Class::GenericNouns));
            (object && np_start && shorthand(toks, i, m)).then_some(("bring", m))?
        }
        // "the red cube goes on shelf b", "belongs in the kitchen"
        // ("… go over to the kitchen table")
        _ if matches!(modal, "goes" | "go" | "belongs" | "belong") => {
            let over = toks
                .get(m + 1)
                .is_some_and(|w| matches!(w.as_str(), "over" | "back"));
            let at = if over { m + 2 } else { m + 1 };
            (object && where_to(at)).then_some(("bring", at))?
        }
        // "… needs to go to", "… has to get to", "… should go to"
        Some("go" | "get") if to || matches!(modal, "should" | "must") => ("bring", k + 1),
        // "the blue box should be on shelf a"
        Some("be") if object && !is && where_to(k + 1) => ("bring", k + 1),
        // "the green book should end up in the kitchen"
        Some("end") if object && toks.get(k + 1).is_some_and(|w| w == "up") && where_to(k + 2) => {
            ("bring", k + 2)
        }
        // "the kitchen door should be closed", "the kitchen should be tidy"
        Some("be") if !is => match toks.get(k + 1).map(String::as_str)? {
            "closed" | "shut" => ("close", k + 2),
            "open" | "opened" => ("open", k + 2),
            "tidy" | "clean" | "tidied" | "cleaned" => ("clean", k + 2),
            p => (participle_verb(p)?, k + 2),
        },
        // "the green book ends up in the kitchen"
        Some("up") if object && matches!(modal, "ends" | "end") && where_to(k + 1) => {
            ("bring", k + 1)
        }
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
pub(super) fn statement(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    // "if the kitchen door is open, close it": the state is what the
    // order is about (done as asked when it holds, and harmless when not:
    // closing a closed door); without "it" the condition stays unread.
    if matches!(
        toks.first().map(String::as_str),
        Some("if" | "when" | "once" | "whenever")
    ) {
        let rest = toks[1..].to_vec();
        let about_it = rest.iter().any(|w| matches!(w.as_str(), "it" | "them"));
        let out = statement(rest.clone(), v);
        return if about_it && out != rest { out } else { toks };
    }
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
    // "the kitchen door is (never) left open": a state, not an order.
    let state = matches!(
        toks[j - 1].as_str(),
        "left" | "kept" | "stay" | "stays" | "remain" | "remains" | "be" | "been" | "never"
    );
    if state || said.iter().any(|w| matches!(w.as_str(), "to" | "not")) {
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

/// Shorthands one after another with only a comma between ("part 1 ->
/// inspection, part 2 -> rack c", the comma gone): "and" after each
/// place that an object and another "to" follow.
pub(super) fn shorthand_lists(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    if toks.iter().filter(|w| *w == "to").count() < 2
        || toks.first().is_none_or(|w| v.object_kind(w).is_none())
    {
        return toks;
    }
    let mut i = 0;
    while i < toks.len() {
        if toks[i] == "to" {
            // The longest place's name after "to" (and an article).
            let from = i + 1 + usize::from(toks.get(i + 1).is_some_and(|w| w == "the"));
            let end = (from + 1..=(from + 3).min(toks.len()))
                .rev()
                .find(|&e| v.location(&toks[from..e].join(" ")).is_some());
            if let Some(e) = end {
                let object_next = toks.get(e).is_some_and(|w| v.object_kind(w).is_some());
                let to_next = toks[e..].iter().take(5).any(|w| w == "to");
                if object_next && to_next {
                    toks.insert(e, "and".into());
                    i = e + 1;
                    continue;
                }
            }
        }
        i += 1;
    }
    toks
}

/// Whether the words from `i` are an object, then `to` at `m`, then
/// where, and nothing else in the clause ("red cup to kitchen pls").
pub(super) fn shorthand(toks: &[String], i: usize, m: usize) -> bool {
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
            // (A modal other than "to"/"on"… means another frame.)
            let other_modal = MODALS.contains(&w.as_str()) && !WHERE_TO.contains(&w.as_str());
            !grammar_verb(w) && !other_modal
        })
}

/// How an operator asks for a state of things.
pub(super) const SURE_LEADS: [&[&str]; 6] = [
    &["make", "sure"],
    &["make", "sure", "that"],
    &["ensure"],
    &["ensure", "that"],
    &["see", "that"],
    &["see", "to", "it", "that"],
];

/// "make sure the kitchen door is closed" → "close the kitchen door";
/// "make sure the cup is on the table" → "bring the cup on the table".
pub(super) fn make_sure(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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
        .position(|w| matches!(w.as_str(), "is" | "are" | "gets" | "get" | "ends" | "end"))
        .map(|m| m + i + n)
    else {
        return toks;
    };
    let np = &toks[i + n..m];
    if np.is_empty() || !np.iter().any(|w| thing_word(w, v)) {
        return toks;
    }
    // "make sure the book ends up in the kitchen", "… the door ends up
    // closed": the state after "up".
    let up = matches!(toks[m].as_str(), "ends" | "end");
    if up && toks.get(m + 1).is_none_or(|w| w != "up") {
        return toks;
    }
    let m = if up { m + 1 } else { m };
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
pub(super) fn participles(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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
            // (Or a template's own noun: "have the components assembled".)
            let template_noun = |w: &str| {
                !matches!(w, "the" | "a" | "an" | "all" | "of" | "and" | "do" | "new")
                    && crate::templates::TEMPLATES
                        .iter()
                        .any(|t| t.words.contains(&w))
            };
            let named = toks[i + 1..p.min(toks.len())]
                .iter()
                .any(|w| thing_word(w, v) || template_noun(w));
            if let (Some(verb), true) = (verb, named && p > i + 1) {
                // ("the parts to be assembled": the object without "to be".)
                let mut np: Vec<String> = toks[i + 1..p].to_vec();
                if np.ends_with(&["to".to_string(), "be".to_string()]) {
                    np.truncate(np.len() - 2);
                }
                let mut next = vec![verb.to_string()];
                next.extend(np);
                // ("get the bay tidied up": the particle goes with it.)
                let end = if toks.get(p + 1).is_some_and(|w| w == "up") {
                    p + 1
                } else {
                    p
                };
                toks.splice(i..=end, next);
            }
        }
        i += 1;
    }
    toks
}

/// "bring someone to check on rack a" → "check on rack a"; "someone grab
/// the bottle" → "grab the bottle".
pub(super) fn agents(mut toks: Vec<String>) -> Vec<String> {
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
pub(super) const TASK_NOUNS: [&str; 6] = [
    "inventory",
    "stocktake",
    "inspection",
    "quality",
    "assembly",
    "catalogue",
];

/// "(we need →) bring a full inventory of rack c" → "do inventory of rack
/// c": a need of a template's work is the work.
pub(super) fn need_task(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let mut i = 0;
    while i < toks.len() {
        if matches!(toks[i].as_str(), "bring" | "get" | "have") {
            let mut n = i + 1;
            while toks.get(n).is_some_and(|w| {
                matches!(w.as_str(), "a" | "an" | "the" | "new" | "complete")
                    || LOOK_ADJECTIVES.contains(&w.as_str())
            }) {
                n += 1;
            }
            // (Not a place's name: "have the inspection bay checked".)
            let place = toks
                .get(n..n + 2)
                .is_some_and(|p| v.location(&p.join(" ")).is_some());
            if !place
                && toks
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
pub(super) fn once_over(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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
pub(super) fn stock(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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

/// "bring me the cup", "bring the cup to me", "bring the cup over here to
/// me" → "fetch the cup": the fleet does not know where the operator is,
/// so it fetches (the delivery stays open).
pub(super) fn to_me(mut toks: Vec<String>) -> Vec<String> {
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
pub(super) fn bare_need(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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

/// A mission addressed to a robot: "worker-1, go to shelf a", "hey
/// scout, find the bottle", "all robots return to base", "have worker-3
/// bring the bottle", "tell scout-1 to find the book", "send worker-2 to
/// the kitchen" → the order alone. The fleet's consensus decides which
/// robot does each task; the robot named is not a target of the order.
pub(super) fn address(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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
pub(super) fn coloured_something(mut toks: Vec<String>) -> Vec<String> {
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
