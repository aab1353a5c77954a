//! The words as the grammar reads them: the tokenizer's words with the
//! operators' ways of saying things turned into the grammar's own, in
//! three passes, each from data, after the words the constitution reads
//! as modifiers ("forever", "all night", "secretly": it runs the mission
//! once, or discloses it) are set aside:
//!
//! 1. The lexicon's rewrites (`Class::Rewrites` in `lexicon.json`): "swing
//!    by" → "go to", "ferry" → "carry", "when you get a moment" → nothing.
//!    At each word the longest phrase wins; the replacement is not read
//!    again.
//! 2. Ordinals before a numbered kind (`Class::Ordinals`): "the second
//!    book" → "the book 2" when the scenario's objects of that kind are
//!    numbered (`book-1`, `book-2`), so it means the object of that number
//!    ("the fifth box" is then `not_found`: there is no box-5). "2nd" is
//!    read as "second".
//! 3. The scenario's names of places: a head word its aliases share
//!    ("rack" of "rack a" … "rack d") means their kind ("the rack" → "the
//!    shelf", "all racks" → "all shelves"), and a plural head before a
//!    list of the aliases' second words is the list of aliases ("racks b
//!    and d" → "rack b and rack d").
//!
//! The constitutional check reads the words as written, not these.

use crate::lexicon::{self, Class, Phrases, Words};
use crate::vocab::{plural, Vocabulary};
use std::collections::BTreeMap;

const ORDINALS: &Words = &Words(Class::Ordinals);

/// Words and phrases of how often and how openly to do it ("forever",
/// "all night", "secretly"): the constitution reads them and modifies the
/// mission (run once, disclosed); the grammar reads the mission without
/// them.
const MODIFIER_WORDS: [&Words; 2] = [&Words(Class::EndlessWords), &Words(Class::CovertWords)];
const MODIFIER_PHRASES: [&Phrases; 2] = [
    &Phrases(Class::EndlessPhrases),
    &Phrases(Class::CovertPhrases),
];

/// `toks` as the grammar reads them (see the module's passes).
pub fn normalize(toks: &[String], v: &Vocabulary) -> Vec<String> {
    let masks: Vec<u128> = toks.iter().map(|w| lexicon::full_mask_of(w)).collect();
    let (plain, plain_masks) = without_modifiers(toks, &masks);
    let mut rewritten = Vec::with_capacity(plain.len());
    rewrite_each_masked(&plain, &plain_masks, |w| rewritten.push(w.to_string()));
    let verbs = colour_after_kind(verb_forms(where_is(dedupe(rewritten), v), v), v);
    let verbs = order(talk(corrections(verbs), v));
    let ordinals = ordinals(verbs, v);
    places(ordinals, v)
}

/// Pass 0: without the words the constitution reads as modifiers (and
/// their masks).
fn without_modifiers(toks: &[String], masks: &[u128]) -> (Vec<String>, Vec<u128>) {
    let word_bits = MODIFIER_WORDS.iter().fold(0, |b, w| b | lexicon::bit(w.0));
    let start_bits = MODIFIER_PHRASES
        .iter()
        .fold(0, |b, p| b | lexicon::start_bit(p.0));
    let mut out = Vec::with_capacity(toks.len());
    let mut out_masks = Vec::with_capacity(toks.len());
    let mut i = 0;
    'words: while i < toks.len() {
        if masks[i] & start_bits != 0 {
            for ps in MODIFIER_PHRASES {
                if let Some(p) = ps
                    .iter()
                    .filter(|p| {
                        p.len() <= toks.len() - i && p.iter().zip(&toks[i..]).all(|(a, b)| a == b)
                    })
                    .max_by_key(|p| p.len())
                {
                    i += p.len();
                    continue 'words;
                }
            }
        }
        if masks[i] & word_bits != 0 {
            i += 1;
            continue;
        }
        out.push(toks[i].clone());
        out_masks.push(masks[i]);
        i += 1;
    }
    (out, out_masks)
}

/// Pass 1: the lexicon's rewrites, longest first at each word.
pub fn rewrite(toks: &[String]) -> Vec<String> {
    let mut out = Vec::with_capacity(toks.len());
    rewrite_each(toks, |w| out.push(w.to_string()));
    out
}

/// Which words a rewrite of pass 1 replaces ("does" of "does anyone know
/// where"), given each word's `lexicon::full_mask_of`.
pub fn rewritten(toks: &[String], masks: &[u128]) -> Vec<bool> {
    let start = lexicon::start_bit(Class::Rewrites);
    let mut out = vec![false; toks.len()];
    let mut i = 0;
    while i < toks.len() {
        let len = if masks.get(i).is_some_and(|m| m & start != 0) {
            longest_rewrite(toks, i).map(|(from, _)| from.len())
        } else {
            None
        };
        match len {
            Some(n) => {
                out[i..i + n].iter_mut().for_each(|c| *c = true);
                i += n;
            }
            None => i += 1,
        }
    }
    out
}

/// The longest rewrite whose phrase starts at word `i`.
fn longest_rewrite(toks: &[String], i: usize) -> Option<&'static lexicon::Rewrite> {
    lexicon::rewrites_from(Class::Rewrites, &toks[i])
        .iter()
        .find(|(from, _)| {
            from.len() <= toks.len() - i && from.iter().zip(&toks[i..]).all(|(f, t)| f == t)
        })
}

/// Pass 1 word by word: `emit` is called with each word of the result.
pub fn rewrite_each<'t>(toks: &'t [String], emit: impl FnMut(&'t str)) {
    let masks: Vec<u128> = toks.iter().map(|w| lexicon::full_mask_of(w)).collect();
    rewrite_each_masked(toks, &masks, emit)
}

/// [`rewrite_each`] with each word's `lexicon::full_mask_of` known.
pub fn rewrite_each_masked<'t>(toks: &'t [String], masks: &[u128], mut emit: impl FnMut(&'t str)) {
    let start = lexicon::start_bit(Class::Rewrites);
    let mut i = 0;
    while i < toks.len() {
        let may = masks.get(i).is_some_and(|m| m & start != 0);
        match may.then(|| longest_rewrite(toks, i)).flatten() {
            Some((from, to)) => {
                to.iter().for_each(|w| emit(w));
                i += from.len();
            }
            None => {
                emit(&toks[i]);
                i += 1;
            }
        }
    }
}

/// Words that take back what was just said ("the charging dock no wait
/// rack d"): the words before them back to the last preposition or verb
/// go with them.
const CORRECTIONS: [&[&str]; 6] = [
    &["no", "wait"],
    &["i", "mean"],
    &["scratch", "that"],
    &["no", "i", "mean"],
    &["correction"],
    &["or", "rather"],
];

fn corrections(toks: Vec<String>) -> Vec<String> {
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
            .max();
        if let Some(n) = hit {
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
            continue;
        }
        out.push(toks[i].clone());
        i += 1;
    }
    out
}

/// Talk around the steps: a numbered list's numbers ("1) go … 2) grab
/// …"), a leading "after"/"once"/"when" before a verb ("after checking
/// rack b, make for home" is the order of the words), and statements about
/// people ("human-1 is walking there": the constitution reads them and
/// caps the mission; the grammar has nothing to do with them).
fn talk(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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
        // "human 1 is walking there", "people are around"
        let mut j = i;
        if living(w) && !v.scenario_words().contains(w) {
            j += 1;
            while toks.get(j).is_some_and(|t| t.parse::<u64>().is_ok()) {
                j += 1;
            }
            if matches!(
                toks.get(j).map(String::as_str),
                Some("is" | "are" | "will" | "may")
            ) {
                while j < toks.len() && !crate::vocab::JOINERS.contains(&toks[j].as_str()) {
                    j += 1;
                }
                i = j;
                continue;
            }
        }
        out.push(toks[i].clone());
        i += 1;
    }
    out
}

/// "where the bottle is" as a place: the place nearest the one object it
/// names ("put the white cup where the bottle is" → "… to the kitchen");
/// left as written when it names none or several.
fn where_is(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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
        out.push(toks[i].clone());
        i += 1;
    }
    out
}

/// Steps said out of the grammar's order: "before you charge, bring the
/// cube to the kitchen" (the second first), "to the packing station bring
/// the blue box" (the destination first), "kitchen door - close" (the
/// verb last). Only when the first clause has no verb of its own before.
fn order(toks: Vec<String>) -> Vec<String> {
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

/// A word said twice in a row ("go go to the the kitchen", as dictated)
/// is read once; numbers are kept ("box 1 1" is not "box 1").
fn dedupe(mut toks: Vec<String>) -> Vec<String> {
    toks.dedup_by(|b, a| a == b && !a.starts_with(|c: char| c.is_ascii_digit()));
    toks
}

/// A colour after its kind is read before it: "take cup blue", "the box
/// that is blue" → "blue cup", "blue box".
fn colour_after_kind(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let colour = |w: &str| {
        v.objects()
            .iter()
            .any(|o| crate::vocab::same_colour(&o.colour, w))
    };
    let kind = |w: &str| v.object_kind(w).is_some();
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
                out.push(toks[i].clone());
                i = at + 1;
                continue;
            }
        }
        out.push(toks[i].clone());
        i += 1;
    }
    out
}

/// Words that only lead into an "-ing" form of a verb: "keep patrolling",
/// "would you mind driving", "start moving".
const LEAD_INS: [&str; 6] = ["keep", "start", "begin", "continue", "try", "mind"];

/// Pass 1b: a verb the grammar knows in another form ("driving",
/// "dropped", "patrolling", "goes") is read as the verb; a lead-in before
/// an "-ing" form goes. Only words the grammar does not know are changed.
fn verb_forms(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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

/// The value of an ordinal word ("second" → 2, "2nd" → 2), up to ten.
pub fn ordinal(word: &str) -> Option<u64> {
    if let Some(i) = ORDINALS.iter().position(|w| *w == word) {
        return Some(i as u64 + 1);
    }
    let digits = word.trim_end_matches(|c: char| c.is_ascii_alphabetic());
    let suffix = &word[digits.len()..];
    let n: u64 = digits.parse().ok()?;
    let want = match (n % 100, n % 10) {
        (11..=13, _) => "th",
        (_, 1) => "st",
        (_, 2) => "nd",
        (_, 3) => "rd",
        _ => "th",
    };
    (suffix == want && (1..=10).contains(&n)).then_some(n)
}

/// Pass 2: an ordinal before a kind whose objects are numbered.
fn ordinals(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let numbered = |kind: &str| {
        v.objects().iter().any(|o| {
            o.kind == kind
                && o.id
                    .strip_prefix(kind)
                    .and_then(|r| r.strip_prefix('-'))
                    .is_some_and(|n| n.parse::<u64>().is_ok())
        })
    };
    let mut out = Vec::with_capacity(toks.len());
    let mut i = 0;
    while i < toks.len() {
        let maybe = toks[i].starts_with(|c: char| c.is_ascii_digit())
            || lexicon::in_class(&toks[i], Class::Ordinals);
        if let (Some(n), Some(next)) = (maybe.then(|| ordinal(&toks[i])).flatten(), toks.get(i + 1))
        {
            if let Some((kind, false)) = v.object_kind(next) {
                if numbered(&kind) {
                    out.push(std::mem::take(&mut toks[i + 1]));
                    out.push(n.to_string());
                    i += 2;
                    continue;
                }
            }
        }
        out.push(std::mem::take(&mut toks[i]));
        i += 1;
    }
    out
}

/// Heads of two-word place aliases whose second word is an id ("rack" of
/// "rack b"): for each, the
/// second words with the place they name, and the kind of those places
/// when they all have one kind.
fn alias_heads(v: &Vocabulary) -> BTreeMap<String, (Vec<String>, Option<String>, String)> {
    let mut heads: BTreeMap<String, (Vec<String>, Vec<String>)> = BTreeMap::new();
    for l in v.locations() {
        for a in &l.aliases {
            let words: Vec<&str> = a.split_whitespace().collect();
            // Only ids as second words ("rack b", "dock 2"): "kitchen
            // table" is a name, not a kind "kitchen" of tables.
            let id_like = |t: &str| t.len() <= 2 && t.chars().all(|c| c.is_ascii_alphanumeric());
            if let [head, tail] = words[..] {
                if !id_like(tail) {
                    continue;
                }
                let e = heads.entry(head.to_string()).or_default();
                e.0.push(tail.to_string());
                if !e.1.contains(&l.kind) {
                    e.1.push(l.kind.clone());
                }
            }
        }
    }
    heads
        .into_iter()
        .map(|(h, (tails, kinds))| {
            let kind = match kinds.as_slice() {
                [k] => Some(k.clone()),
                _ => None,
            };
            let p = plural(&h);
            (h, (tails, kind, p))
        })
        .collect()
}

/// Pass 3: kind words and alias lists from the scenario's place aliases.
fn places(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    places_by_heads(of_names(toks, v), v)
}

/// "station of packing" → "packing station": a two-word name said the
/// other way round with "of (the)".
fn of_names(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    if !toks.iter().any(|w| w == "of") {
        return toks;
    }
    let pairs: Vec<(String, String)> = v
        .locations()
        .iter()
        .flat_map(|l| l.aliases.iter())
        .filter_map(|a| match a.split_whitespace().collect::<Vec<_>>()[..] {
            [x, y] => Some((x.to_string(), y.to_string())),
            _ => None,
        })
        .collect();
    let mut out: Vec<String> = Vec::with_capacity(toks.len());
    let mut i = 0;
    while i < toks.len() {
        let the = usize::from(toks.get(i + 2).is_some_and(|w| w == "the"));
        if toks.get(i + 1).is_some_and(|w| w == "of") {
            if let Some(x) = toks.get(i + 2 + the) {
                if let Some((a, b)) = pairs.iter().find(|(a, b)| a == x && *b == toks[i]) {
                    out.push(a.clone());
                    out.push(b.clone());
                    i += 3 + the;
                    continue;
                }
            }
        }
        out.push(toks[i].clone());
        i += 1;
    }
    out
}

fn places_by_heads(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    let heads = alias_heads(v);
    if heads.is_empty()
        || !toks
            .iter()
            .any(|w| heads.iter().any(|(h, (_, _, p))| h == w || p == w))
    {
        return toks;
    }
    let mut out = Vec::with_capacity(toks.len());
    let mut i = 0;
    while i < toks.len() {
        let w = toks[i].as_str();
        let found = heads.iter().find(|(h, (_, _, p))| *h == w || p == w);
        let Some((head, (tails, kind, _))) = found else {
            out.push(std::mem::take(&mut toks[i]));
            i += 1;
            continue;
        };
        let is_plural = w != head;
        let tail_at = |j: usize| toks.get(j).is_some_and(|t| tails.contains(t));
        if is_plural && tail_at(i + 1) {
            // "racks b and d" → "rack b and rack d"
            out.push(head.clone());
            out.push(toks[i + 1].clone());
            let mut j = i + 2;
            // "racks a to c": every alias from the first to the last.
            if matches!(
                toks.get(j).map(String::as_str),
                Some("to" | "through" | "thru")
            ) && tail_at(j + 1)
            {
                let mut sorted = tails.clone();
                sorted.sort();
                let from = sorted.iter().position(|t| *t == toks[i + 1]);
                let to = sorted.iter().position(|t| *t == toks[j + 1]);
                if let (Some(a), Some(b)) = (from, to) {
                    if a < b {
                        for t in &sorted[a + 1..=b] {
                            out.push("and".to_string());
                            out.push(head.clone());
                            out.push(t.clone());
                        }
                        i = j + 2;
                        continue;
                    }
                }
            }
            while matches!(toks.get(j).map(String::as_str), Some("and" | "or")) && tail_at(j + 1) {
                out.push(toks[j].clone());
                out.push(head.clone());
                out.push(toks[j + 1].clone());
                j += 2;
            }
            i = j;
            continue;
        }
        match kind {
            // "the rack" → "the shelf" (unless it is "rack b", an alias)
            Some(k) if k != head && !tail_at(i + 1) => {
                out.push(if is_plural { plural(k) } else { k.clone() });
            }
            _ => out.push(std::mem::take(&mut toks[i])),
        }
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use flotilla_protocol::scenario::Scenario;

    fn warehouse() -> Vocabulary {
        let s = Scenario::from_json(include_str!("../../sim-world/scenarios/warehouse.json"))
            .expect("warehouse.json parses");
        Vocabulary::from_scenario(&s)
    }

    fn norm(text: &str) -> String {
        normalize(&crate::tokens::words(text), &warehouse()).join(" ")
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
}
