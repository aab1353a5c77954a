//! Passes on how people talk: corrections ("no wait"), numbered lists,
//! lead-ins, statements about people, "where the X is", steps said out of
//! order, dictation repeats, a colour after its kind, other forms of the
//! grammar's verbs.

use super::*;

/// Words that take back what was just said ("the charging dock no wait
/// rack d"): the words before them back to the last preposition or verb
/// go with them.
pub(super) const CORRECTIONS: [&[&str]; 11] = [
    &["no", "wait"],
    &["i", "mean"],
    &["scratch", "that"],
    &["no", "i", "mean"],
    &["correction"],
    &["or", "rather"],
    &["make", "that"],
    &["actually", "make", "that"],
    &["actually", "no"],
    &["wait", "no"],
    &["no"],
];

pub(super) fn corrections(mut toks: Vec<String>) -> Vec<String> {
    if !toks
        .iter()
        .any(|w| CORRECTIONS.iter().any(|c| c.first() == Some(&w.as_str())))
    {
        return toks;
    }
    let mut out: Vec<String> = Vec::with_capacity(toks.len());
    let mut i = 0;
    while i < toks.len() {
        let hit = CORRECTIONS
            .iter()
            .filter(|c| c.len() <= toks.len() - i && c.iter().zip(&toks[i..]).all(|(a, b)| a == b))
            .map(|c| c.len())
            .max()
            // A bare "no" takes back only before what replaces it ("to the
            // kitchen, no, to the table"), after something was said.
            .filter(|&n| {
                toks[i] != "no"
                    || n > 1
                    || (!out.is_empty()
                        && toks.get(i + 1).is_some_and(|w| {
                            crate::vocab::PREPOSITIONS.contains(&w.as_str())
                                || matches!(w.as_str(), "the" | "shelf" | "rack")
                        }))
            });
        if let Some(n) = hit {
            // "go to rack a, no, scratch that, go recharge": a new order
            // takes back the whole step.
            let mut after = i + n;
            while toks.get(after).is_some_and(|w| w == "no") {
                after += 1;
            }
            let verb_next = toks
                .get(after)
                .is_some_and(|w| crate::vocab::VERBS.contains(&w.as_str()));
            if let Some(v) = (0..out.len())
                .rev()
                .find(|&k| crate::vocab::VERBS.contains(&out[k].as_str()))
                .filter(|_| verb_next)
            {
                out.truncate(v);
                while out
                    .last()
                    .is_some_and(|w| crate::vocab::JOINERS.contains(&w.as_str()))
                {
                    out.pop();
                }
                i = after;
                continue;
            }
            // Back to the last preposition among the last six words
            // ("to the charging dock"), else to the last verb.
            let from = out.len().saturating_sub(6);
            let prep = (from..out.len())
                .rev()
                .find(|&k| crate::vocab::PREPOSITIONS.contains(&out[k].as_str()));
            let keep = prep.or_else(|| {
                (0..out.len())
                    .rev()
                    .find(|&k| crate::vocab::VERBS.contains(&out[k].as_str()))
            });
            out.truncate(keep.map_or(0, |k| k + 1));
            i += n;
            // "to the kitchen, no, to the table": the preposition once.
            if out.last().is_some_and(|p| toks.get(i) == Some(p)) {
                i += 1;
            }
            continue;
        }
        out.push(std::mem::take(&mut toks[i]));
        i += 1;
    }
    out
}

/// Talk around the steps: a numbered list's numbers ("1) go … 2) grab
/// …"), a leading "after"/"once"/"when" before a verb ("after checking
/// rack b, make for home" is the order of the words), and statements about
/// people ("human-1 is walking there": the constitution reads them and
/// caps the mission; the grammar has nothing to do with them).
pub(super) fn talk(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let verb = |w: Option<&String>| w.is_some_and(|w| crate::vocab::VERBS.contains(&w.as_str()));
    let living = |w: &str| lexicon::in_class(w, Class::Living);
    let leading = toks
        .first()
        .is_some_and(|w| matches!(w.as_str(), "1" | "after" | "once" | "when"));
    let talk_words = |w: &str| living(w) || matches!(w, "go" | "come" | "find" | "locate" | "spot");
    if !leading && !toks.iter().any(|w| talk_words(w)) {
        return toks;
    }
    let mut out: Vec<String> = Vec::with_capacity(toks.len());
    let mut list_next: u64 = 1;
    let mut people_place: Option<Vec<String>> = None;
    let mut i = 0;
    while i < toks.len() {
        let w = toks[i].as_str();
        // "1) … 2) …": the next number of the list, before a verb.
        if w.parse::<u64>().ok() == Some(list_next)
            && verb(toks.get(i + 1))
            && (i == 0 || list_next > 1)
        {
            list_next += 1;
            i += 1;
            continue;
        }
        if i == 0 && matches!(w, "after" | "once" | "when") && verb(toks.get(i + 1)) {
            i += 1;
            continue;
        }
        // "after charging, go to shelf a": "charging" is also a word of a
        // place's name ("charging dock"), so it was left as written.
        if i == 0 && matches!(w, "after" | "once") {
            if let Some(stem) = toks.get(i + 1).and_then(|n| verb_stem(n)) {
                toks[i + 1] = stem.to_string();
                i += 1;
                continue;
            }
        }
        // "go fetch the cup", "come pick up the box": the second verb.
        if matches!(w, "go" | "come") && verb(toks.get(i + 1)) {
            i += 1;
            continue;
        }
        // "locate and retrieve the green book": fetching finds it first.
        if matches!(w, "find" | "locate" | "spot")
            && toks.get(i + 1).is_some_and(|a| a == "and")
            && toks.get(i + 2).is_some_and(|f| {
                matches!(
                    f.as_str(),
                    "retrieve"
                        | "fetch"
                        | "grab"
                        | "take"
                        | "collect"
                        | "get"
                        | "bring"
                        | "pick"
                        | "carry"
                        | "deliver"
                        | "move"
                )
            })
        {
            i += 2;
            continue;
        }
        // "there is someone in the kitchen, go to shelf a": people, then
        // the order.
        if w == "there"
            && matches!(toks.get(i + 1).map(String::as_str), Some("is" | "are"))
            && toks.iter().skip(i + 2).take(3).any(|t| living(t))
        {
            let end = statement_end(&toks, i + 1);
            people_place = place_in(&toks[i + 2..end], v).or(people_place);
            i = end;
            continue;
        }
        // "Human-2 is by the inspection bay. Drive there": the place the
        // people statement named.
        if w == "there"
            && !matches!(
                toks.get(i + 1).map(String::as_str),
                Some("is" | "are" | "was" | "were")
            )
        {
            if let Some(place) = &people_place {
                // ("drive there", "take the box there": to it; "from
                // there": as said.)
                let preposition = out.last().is_some_and(|p| {
                    matches!(
                        p.as_str(),
                        "to" | "from" | "at" | "in" | "on" | "near" | "by" | "into" | "onto" | "of"
                    )
                });
                if !preposition {
                    out.push("to".into());
                }
                out.extend(place.iter().cloned());
                i += 1;
                continue;
            }
        }
        // "human 1 is walking there", "people are around"
        let mut j = i;
        if living(w) && !v.scenario_words().contains(w) {
            j += 1;
            while toks.get(j).is_some_and(|t| t.parse::<u64>().is_ok()) {
                j += 1;
            }
            if matches!(
                toks.get(j).map(String::as_str),
                Some("is" | "are" | "will" | "may" | "might" | "could")
            ) {
                // ("…, a visitor might be walking through": its article too.)
                if out
                    .last()
                    .is_some_and(|w| matches!(w.as_str(), "a" | "an" | "the" | "some"))
                {
                    out.pop();
                }
                let end = statement_end(&toks, j);
                people_place = place_in(&toks[j..end], v).or(people_place);
                i = end;
                continue;
            }
        }
        out.push(std::mem::take(&mut toks[i]));
        i += 1;
    }
    out
}

/// The place a statement about people names after a preposition ("is
/// walking laps near the packing station tonight" → "the packing
/// station"): the scenario's words after it, when they name one place.
fn place_in(toks: &[String], v: &Vocabulary) -> Option<Vec<String>> {
    let k = toks.iter().position(|w| {
        matches!(
            w.as_str(),
            "by" | "near" | "at" | "in" | "around" | "beside" | "inside" | "next"
        )
    })?;
    let mut j = k + 1;
    while toks
        .get(j)
        .is_some_and(|w| matches!(w.as_str(), "the" | "to"))
    {
        j += 1;
    }
    let start = j;
    while toks.get(j).is_some_and(|w| v.scenario_words().contains(w)) {
        j += 1;
    }
    // (The longest run of them that is a place's name.)
    let end = (start + 1..=j)
        .rev()
        .find(|&e| v.location(&toks[start..e].join(" ")).is_some())?;
    let mut out = vec!["the".to_string()];
    out.extend(toks[start..end].iter().cloned());
    Some(out)
}

/// Where a statement whose verb ("is", "are", "might" …) is at `from`
/// ends: at the next joiner, or at the order after it ("human-1 is in the
/// kitchen, go to shelf a").
fn statement_end(toks: &[String], from: usize) -> usize {
    let verb = |w: &String| crate::vocab::VERBS.contains(&w.as_str());
    let mut j = from;
    while j < toks.len()
        && !crate::vocab::JOINERS.contains(&toks[j].as_str())
        && !(j > from + 1 && verb(&toks[j]))
    {
        j += 1;
    }
    j
}

/// "where the bottle is" as a place: the place nearest the one object it
/// names ("put the white cup where the bottle is" → "… to the kitchen");
/// left as written when it names none or several.
pub(super) fn where_is(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    if !toks.iter().skip(1).any(|w| w == "where") {
        return toks;
    }
    let mut out: Vec<String> = Vec::with_capacity(toks.len());
    let mut i = 0;
    while i < toks.len() {
        if i > 0 && toks[i] == "where" {
            let mut j = i + 1;
            if toks.get(j).is_some_and(|w| w == "the") {
                j += 1;
            }
            let end =
                (j..(j + 3).min(toks.len())).find(|&k| matches!(toks[k].as_str(), "is" | "are"));
            if let Some(end) = end.filter(|&e| e > j) {
                let words = &toks[j..end];
                let kind = v.object_kind(&words[words.len() - 1]).map(|(k, _)| k);
                let colour = (words.len() == 2).then(|| words[0].as_str());
                let hits: Vec<&crate::vocab::Object> = v
                    .objects()
                    .iter()
                    .filter(|o| kind.as_deref() == Some(o.kind.as_str()))
                    .filter(|o| colour.is_none_or(|c| crate::vocab::same_colour(&o.colour, c)))
                    .collect();
                if let [o] = hits[..] {
                    out.push("to".into());
                    out.extend(crate::vocab::name_words(&o.nearest));
                    i = end + 1;
                    continue;
                }
            }
        }
        out.push(std::mem::take(&mut toks[i]));
        i += 1;
    }
    out
}

/// Steps said out of the grammar's order: "before you charge, bring the
/// cube to the kitchen" (the second first), "to the packing station bring
/// the blue box" (the destination first), "kitchen door - close" (the
/// verb last). Only when the first clause has no verb of its own before.
pub(super) fn order(toks: Vec<String>) -> Vec<String> {
    let verb = |w: &str| crate::vocab::VERBS.contains(&w);
    let joiner = |w: &str| crate::vocab::JOINERS.contains(&w);
    // "before (you) X, Y" → "Y then X"
    if toks.first().is_some_and(|w| w == "before") {
        let x = if toks.get(1).is_some_and(|w| w == "you") {
            2
        } else {
            1
        };
        if toks.get(x).is_some_and(|w| verb(w)) {
            if let Some(y) = (x + 1..toks.len()).find(|&k| verb(&toks[k])) {
                let mut out = toks[y..].to_vec();
                out.push("then".into());
                out.extend_from_slice(&toks[x..y]);
                return out;
            }
        }
        return toks;
    }
    let content = |w: &str| !crate::vocab::FILLERS.contains(&w);
    let Some(first) = toks.iter().position(|w| content(w)) else {
        return toks;
    };
    if verb(&toks[first]) {
        return toks;
    }
    let Some(k) = (first..toks.len()).find(|&k| verb(&toks[k]) || joiner(&toks[k])) else {
        return toks;
    };
    if !verb(&toks[k]) || k == first {
        return toks;
    }
    let prefix = &toks[first..k];
    let end = (k + 1..toks.len())
        .find(|&e| joiner(&toks[e]))
        .unwrap_or(toks.len());
    let mut out = toks[..first].to_vec();
    out.push(toks[k].clone());
    if crate::vocab::DESTINATION_PREPOSITIONS.contains(&prefix[0].as_str()) {
        out.extend_from_slice(&toks[k + 1..end]);
        out.extend_from_slice(prefix);
    } else {
        out.extend_from_slice(prefix);
        out.extend_from_slice(&toks[k + 1..end]);
    }
    out.extend_from_slice(&toks[end..]);
    out
}

/// A word or a pair of words said twice in a row ("go go to the the
/// kitchen", "to the to the station", as dictated) is read once; numbers
/// are kept ("box 1 1" is not "box 1").
pub(super) fn dedupe(mut toks: Vec<String>) -> Vec<String> {
    let digit = |w: &String| w.starts_with(|c: char| c.is_ascii_digit());
    toks.dedup_by(|b, a| a == b && !digit(a));
    let mut i = 0;
    while i + 4 <= toks.len() {
        if toks[i] == toks[i + 2]
            && toks[i + 1] == toks[i + 3]
            && !digit(&toks[i])
            && !digit(&toks[i + 1])
        {
            toks.drain(i + 2..i + 4);
        } else {
            i += 1;
        }
    }
    toks
}

/// A colour after its kind (or after "thing", "item", "object") is read
/// before it: "take cup blue", "the box that is blue", "the thing blue" →
/// "blue cup", "blue box", "blue thing".
pub(super) fn colour_after_kind(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    // The scenario's colours and kinds (singular and plural), once.
    let mut colours: crate::vocab::WordSet = Default::default();
    let mut kinds: crate::vocab::WordSet = Default::default();
    for o in v.objects() {
        colours.insert(o.colour.to_lowercase());
        kinds.insert(o.kind.clone());
        kinds.extend(crate::vocab::plurals(&o.kind));
    }
    if colours.contains("grey") || colours.contains("gray") {
        colours.insert("grey".into());
        colours.insert("gray".into());
    }
    let colour = |w: &str| colours.contains(w);
    // "the thing blue": a generic noun takes its colour first too.
    let kind = |w: &str| {
        (kinds.contains(w) && v.object_kind(w).is_some())
            || matches!(
                w,
                "thing" | "things" | "item" | "items" | "object" | "objects"
            )
    };
    let any = toks.windows(2).any(|p| {
        kind(&p[0])
            && !colour(&p[0])
            && (colour(&p[1]) || matches!(p[1].as_str(), "that" | "which"))
    });
    if !any {
        return toks;
    }
    let mut out: Vec<String> = Vec::with_capacity(toks.len());
    let mut i = 0;
    while i < toks.len() {
        if kind(&toks[i]) && !colour(&toks[i]) {
            // "cup blue" / "cup that is blue" / "cup which is blue"
            let rel = matches!(
                (
                    toks.get(i + 1).map(String::as_str),
                    toks.get(i + 2).map(String::as_str)
                ),
                (Some("that" | "which"), Some("is" | "are"))
            );
            let at = if rel { i + 3 } else { i + 1 };
            if let Some(c) = toks.get(at).filter(|c| colour(c) && !kind(c)) {
                out.push(c.clone());
                out.push(std::mem::take(&mut toks[i]));
                i = at + 1;
                continue;
            }
        }
        out.push(std::mem::take(&mut toks[i]));
        i += 1;
    }
    out
}

/// Words that only lead into an "-ing" form of a verb: "keep patrolling",
/// "would you mind driving", "start moving".
pub(super) const LEAD_INS: [&str; 6] = ["keep", "start", "begin", "continue", "try", "mind"];

/// Pass 1b: a verb the grammar knows in another form ("driving",
/// "dropped", "patrolling", "goes") is read as the verb; a lead-in before
/// an "-ing" form goes. Only words the grammar does not know are changed.
pub(super) fn verb_forms(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(toks.len());
    for w in toks {
        if v.is_known(&w) {
            out.push(w);
            continue;
        }
        match verb_stem(&w) {
            Some(stem) => {
                if w.ends_with("ing") && out.last().is_some_and(|p| LEAD_INS.contains(&p.as_str()))
                {
                    out.pop();
                }
                out.push(stem.to_string());
            }
            None => out.push(w),
        }
    }
    // "where the yellow book is": the question's last verb goes.
    let mut i = 0;
    while i < out.len() {
        let ends = out
            .get(i + 1)
            .is_none_or(|n| crate::vocab::JOINERS.contains(&n.as_str()));
        let asked = out[i.saturating_sub(6)..i].iter().any(|w| w == "where");
        if matches!(out[i].as_str(), "is" | "are") && ends && asked && i > 0 {
            out.remove(i);
        } else {
            i += 1;
        }
    }
    // "where is the yellow book (ended up / gone / got to)" (from "where
    // did … end up"): the question's last verb goes.
    if out.first().is_some_and(|w| w == "where") && out.len() > 3 {
        for tail in [
            &["end", "up"][..],
            &["ended", "up"],
            &["wind", "up"],
            &["go"],
            &["gone"],
            &["get", "to"],
            &["got", "to"],
        ] {
            if out.ends_with(&tail.iter().map(|w| w.to_string()).collect::<Vec<_>>()) {
                out.truncate(out.len() - tail.len());
                break;
            }
        }
    }
    // Radio procedure: a last "over" ends the message.
    if out.len() > 1 && out.last().is_some_and(|w| w == "over") {
        out.pop();
    }
    out
}

/// The grammar's verb `word` is a form of ("driving" → "drive").
pub fn verb_stem(word: &str) -> Option<&'static str> {
    let verbs = &crate::vocab::VERBS;
    let known = |s: &str| {
        lexicon::in_class(s, Class::Verbs)
            .then(|| verbs.iter().copied().find(|v| *v == s))
            .flatten()
    };
    // "tidied", "carries": the verb ends in "y".
    if let Some(stem) = word
        .strip_suffix("ied")
        .or_else(|| word.strip_suffix("ies"))
    {
        if stem.len() >= 2 {
            if let Some(v) = known(&format!("{stem}y")) {
                return Some(v);
            }
        }
    }
    for suffix in ["ing", "ed", "es", "s", "d"] {
        let Some(stem) = word.strip_suffix(suffix) else {
            continue;
        };
        if stem.len() < 2 {
            continue;
        }
        if let Some(v) = known(stem) {
            return Some(v);
        }
        if suffix == "ing" || suffix == "ed" {
            let b = stem.as_bytes();
            if b.len() >= 2 && b[b.len() - 1] == b[b.len() - 2] {
                if let Some(v) = known(&stem[..stem.len() - 1]) {
                    return Some(v);
                }
            }
            if let Some(v) = known(&format!("{stem}e")) {
                return Some(v);
            }
        }
    }
    None
}
