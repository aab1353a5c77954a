//! Passes on the scenario's names: ordinals before numbered kinds, "X of
//! Y" names, place aliases' heads as kinds and lists.

use super::*;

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

/// Number words, one to ten, by position.
const NUMBER_WORDS: &Words = &Words(Class::NumberWords);

/// Pass 2: an ordinal before a kind whose objects are numbered, or a
/// number word after one ("box two" is box 2).
pub(super) fn ordinals(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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
        // "box two" (or "box number two"): a number word after a numbered
        // kind is the object's number.
        let number_next = toks
            .get(i + 1)
            .filter(|n| NUMBER_WORDS.contains(&n.as_str()))
            .and_then(|n| NUMBER_WORDS.iter().position(|w| w == n));
        if let (Some(n), Some((kind, false))) = (
            number_next,
            number_next.and_then(|_| v.object_kind(&toks[i])),
        ) {
            let before_kind = toks.get(i + 2).is_some_and(|w| v.object_kind(w).is_some());
            if numbered(&kind) && !before_kind {
                out.push(std::mem::take(&mut toks[i]));
                out.push((n + 1).to_string());
                i += 2;
                continue;
            }
        }
        if let (Some(n), Some(next)) = (maybe.then(|| ordinal(&toks[i])).flatten(), toks.get(i + 1))
        {
            if let Some((kind, false)) = v.object_kind(next) {
                if numbered(&kind) {
                    out.push(std::mem::take(&mut toks[i + 1]));
                    out.push(n.to_string());
                    i += 2;
                    continue;
                }
                // "the third cup" when cups have no numbers: which one is
                // asked (the ordinal says nothing the fleet can use).
                if n > 1 {
                    i += 1;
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
pub(super) fn alias_heads(
    v: &Vocabulary,
) -> BTreeMap<String, (Vec<String>, Option<String>, String)> {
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
pub(super) fn places(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    places_by_heads(of_names(toks, v), v)
}

/// "station of packing" → "packing station": a two-word name said the
/// other way round with "of (the)".
pub(super) fn of_names(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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

pub(super) fn places_by_heads(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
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
        // A tail, not the article of an object after it ("shelf b and a
        // cup").
        let tail_at = |j: usize| {
            toks.get(j).is_some_and(|t| tails.contains(t))
                && !toks.get(j + 1).is_some_and(|n| {
                    v.object_kind(n).is_some() || lexicon::in_class(n, Class::GenericNouns)
                })
        };
        // "shelf a, b and c": a singular head before a list of tails too.
        let listed = tail_at(i + 1)
            && (tail_at(i + 2)
                || (matches!(toks.get(i + 2).map(String::as_str), Some("and" | "or"))
                    && tail_at(i + 3)
                    && !matches!(toks.get(i + 4).map(String::as_str), Some(h) if h == head.as_str())));
        if (is_plural || listed) && tail_at(i + 1) {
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
            loop {
                if matches!(toks.get(j).map(String::as_str), Some("and" | "or")) && tail_at(j + 1) {
                    out.push(toks[j].clone());
                    out.push(head.clone());
                    out.push(toks[j + 1].clone());
                    j += 2;
                } else if tail_at(j) {
                    // "racks a, b and c": the comma left no joiner.
                    out.push("and".to_string());
                    out.push(head.clone());
                    out.push(toks[j].clone());
                    j += 1;
                } else {
                    break;
                }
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
