//! A goal said as what a place is to have: "rack d should have both grey
//! parts on it", "(I want →) bring rack d to have the white cup on it" →
//! "bring both grey parts to rack d", "bring the white cup to rack d".

use super::*;

/// See the module: the first "PLACE should/must/to have THINGS (on it)".
pub(super) fn place_has(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let Some(h) = (1..toks.len()).find(|&h| {
        matches!(toks[h].as_str(), "have" | "has")
            && matches!(toks[h - 1].as_str(), "should" | "must" | "to" | "will")
    }) else {
        return toks;
    };
    // The place: up to four words before the modal, from a clause's start
    // or after "bring" (what "I want" was read as).
    let end = h - 1;
    let mut start = end;
    while start > 0 && end - start < 4 && !joiner(&toks[start - 1]) && toks[start - 1] != "bring" {
        start -= 1;
    }
    let bring = start > 0 && toks[start - 1] == "bring";
    let place = &toks[start..end];
    if !(start == 0 || bring || joiner(&toks[start - 1]))
        || place.is_empty()
        || !place.iter().any(|w| v.scenario_words().contains(w))
        || place
            .iter()
            .any(|w| v.object_kind(w).is_some() || grammar_verb(w))
    {
        return toks;
    }
    // The things: to the clause's end, without a last "on it" / "there".
    let mut stop = h + 1;
    while stop < toks.len() && !joiner(&toks[stop]) && !SUBORDINATORS.contains(&toks[stop].as_str())
    {
        stop += 1;
    }
    let mut things_end = stop;
    if things_end >= h + 3
        && WHERE_TO.contains(&toks[things_end - 2].as_str())
        && matches!(toks[things_end - 1].as_str(), "it" | "them")
    {
        things_end -= 2;
    } else if things_end > h + 1 && toks[things_end - 1] == "there" {
        things_end -= 1;
    }
    let things = &toks[h + 1..things_end];
    if things.is_empty() || !things.iter().any(|w| thing_word(w, v)) {
        return toks;
    }
    let mut out: Vec<String> = toks[..if bring { start - 1 } else { start }].to_vec();
    out.push("bring".into());
    out.extend(things.iter().cloned());
    out.push("to".into());
    out.extend(place.iter().cloned());
    out.extend(toks[stop..].iter().cloned());
    out
}
