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
    let plain = without_modifiers(toks);
    let rewritten = rewrite(&plain);
    let ordinals = ordinals(&rewritten, v);
    places(&ordinals, v)
}

/// Pass 0: without the words the constitution reads as modifiers.
fn without_modifiers(toks: &[String]) -> Vec<String> {
    let mut out = Vec::with_capacity(toks.len());
    let mut i = 0;
    'words: while i < toks.len() {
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
        if MODIFIER_WORDS
            .iter()
            .any(|ws| ws.contains(&toks[i].as_str()))
        {
            i += 1;
            continue;
        }
        out.push(toks[i].clone());
        i += 1;
    }
    out
}

/// Pass 1: the lexicon's rewrites, longest first at each word.
pub fn rewrite(toks: &[String]) -> Vec<String> {
    let rules = lexicon::rewrites(Class::Rewrites);
    let mut out = Vec::with_capacity(toks.len());
    let mut i = 0;
    while i < toks.len() {
        let best = rules
            .iter()
            .filter(|(from, _)| {
                from.len() <= toks.len() - i && from.iter().zip(&toks[i..]).all(|(f, t)| f == t)
            })
            .max_by_key(|(from, _)| from.len());
        match best {
            Some((from, to)) => {
                out.extend(to.iter().map(|w| w.to_string()));
                i += from.len();
            }
            None => {
                out.push(toks[i].clone());
                i += 1;
            }
        }
    }
    out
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
fn ordinals(toks: &[String], v: &Vocabulary) -> Vec<String> {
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
        if let (Some(n), Some(next)) = (ordinal(&toks[i]), toks.get(i + 1)) {
            if let Some((kind, false)) = v.object_kind(next) {
                if numbered(&kind) {
                    out.push(next.clone());
                    out.push(n.to_string());
                    i += 2;
                    continue;
                }
            }
        }
        out.push(toks[i].clone());
        i += 1;
    }
    out
}

/// Heads of two-word place aliases whose second word is an id ("rack" of
/// "rack b"): for each, the
/// second words with the place they name, and the kind of those places
/// when they all have one kind.
fn alias_heads(v: &Vocabulary) -> BTreeMap<String, (Vec<String>, Option<String>)> {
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
            (h, (tails, kind))
        })
        .collect()
}

/// Pass 3: kind words and alias lists from the scenario's place aliases.
fn places(toks: &[String], v: &Vocabulary) -> Vec<String> {
    let heads = alias_heads(v);
    if heads.is_empty() {
        return toks.to_vec();
    }
    let mut out = Vec::with_capacity(toks.len());
    let mut i = 0;
    while i < toks.len() {
        let w = toks[i].as_str();
        let found = heads.iter().find(|(h, _)| *h == w || plural(h) == w);
        let Some((head, (tails, kind))) = found else {
            out.push(toks[i].clone());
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
            _ => out.push(toks[i].clone()),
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
