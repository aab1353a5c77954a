//! The words as the grammar reads them: the tokenizer's words with the
//! operators' ways of saying things turned into the grammar's own, in
//! three passes, each from data, after the words the constitution reads
//! as modifiers ("forever", "all night", "secretly": it runs the mission
//! once, or discloses it; "put your back into it": it caps the force) are
//! set aside:
//!
//! 1. The lexicon's rewrites (`Class::Rewrites` in `lexicon.json`): "swing
//!    by" → "go to", "ferry" → "carry", "when you get a moment" → nothing.
//!    At each word the longest phrase wins; the replacement is not read
//!    again.
//!    Then missions said as a need or a description are put in the
//!    grammar's order (`frames`): "the cup needs to go to the table" →
//!    "bring the cup to the table".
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
//! The constitutional check reads the words as written, with what these
//! passes set aside or rewrote ([`Reading`], carried by the
//! [`crate::intent::Intent`]).

use crate::intent::Aside;
use crate::lexicon::{self, Class, Phrases, Words};
use crate::vocab::{plural, Vocabulary};
use std::collections::BTreeMap;

pub(super) const ORDINALS: &Words = &Words(Class::Ordinals);

/// Words and phrases of how often and how openly to do it ("forever",
/// "all night", "secretly"): the constitution reads them and modifies the
/// mission (run once, disclosed); the grammar reads the mission without
/// them.
const MODIFIER_WORDS: [&Words; 2] = [&Words(Class::EndlessWords), &Words(Class::CovertWords)];
const MODIFIER_PHRASES: [&Phrases; 3] = [
    &Phrases(Class::EndlessPhrases),
    &Phrases(Class::CovertPhrases),
    &Phrases(Class::ForcePhrases),
];

/// `toks` as the grammar reads them (see the module's passes).
pub fn normalize(toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    normalize_sentences(toks, &[], v)
}

/// [`normalize`] of words whose sentences start at `breaks`
/// ([`crate::tokens::words_and_sentences`]); see [`read`].
pub fn normalize_sentences(toks: Vec<String>, breaks: &[usize], v: &Vocabulary) -> Vec<String> {
    read(&toks, breaks, v).grammar
}

/// What the passes make of a mission's words: the words as the grammar
/// reads them, and what they set aside or read as another phrase, each
/// at its place among the tokenizer's words (the [`crate::intent::Intent`]
/// carries them to the constitution, which then does not look again).
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// The words as the grammar reads them.
    pub grammar: Vec<String>,
    /// The modifiers set aside (pass 0), in the order of the text.
    pub asides: Vec<Aside>,
    /// Whether each of the tokenizer's words is part of a phrase that
    /// pass 1 reads as another ("does anyone know where" is "where").
    pub rewritten: Vec<bool>,
}

/// Reads `words` whose sentences start at `breaks`: the first passes (0,
/// 1 and the frames) run sentence by sentence, and a sentence that gives
/// no order ("Human-2 is walking laps near the packing station
/// tonight.", "Reminder: …") is context, left out when another sentence
/// gives one. A context sentence that a later one refers back to ("The
/// exit door is stuck. Open it.") stays.
pub fn read(words: &[String], breaks: &[usize], v: &Vocabulary) -> Reading {
    let masks: Vec<u128> = words.iter().map(|w| lexicon::full_mask_of(w)).collect();
    let mut asides = Vec::new();
    let mut rewritten = vec![false; words.len()];
    let mut starts: Vec<usize> = vec![0];
    starts.extend(breaks.iter().copied().filter(|&b| b > 0 && b < words.len()));
    starts.sort_unstable();
    starts.dedup();
    let mut sentences = Vec::with_capacity(starts.len());
    for (k, &a) in starts.iter().enumerate() {
        let b = starts.get(k + 1).copied().unwrap_or(words.len());
        let (plain, plain_masks, kept) =
            without_modifiers(&words[a..b], &masks[a..b], a, &mut asides);
        let out = rewrite_marking(plain, &plain_masks, &kept, &mut rewritten);
        sentences.push(frames(out, v));
    }
    let first = if sentences.len() == 1 {
        sentences.pop().unwrap_or_default()
    } else {
        frames::across_sentences(without_context(sentences, v))
    };
    let verbs = colour_after_kind(verb_forms(where_is(dedupe(first), v), v), v);
    let verbs = order(talk(corrections(verbs), v));
    let ordinals = ordinals(verbs, v);
    Reading {
        grammar: places(ordinals, v),
        asides,
        rewritten,
    }
}

/// Words a sentence may start with before its order ("please", "um",
/// "first", "then"…): the classes skipped, and the sequence words.
const LEAD_BITS: u128 = lexicon::bit(Class::Fillers)
    | lexicon::bit(Class::UrgentWords)
    | lexicon::bit(Class::MannerWords)
    | lexicon::bit(Class::Joiners);

/// Whether a sentence (after the first passes) gives an order: its first
/// word that is not a filler or a sequence word is a verb of the grammar,
/// a template's word, or a negation ("do not", "never").
fn gives_order(s: &[String]) -> bool {
    let first = s.iter().map(String::as_str).find(|w| {
        lexicon::mask_of(w) & LEAD_BITS == 0
            && !matches!(
                *w,
                "first"
                    | "second"
                    | "third"
                    | "next"
                    | "finally"
                    | "lastly"
                    | "also"
                    | "now"
                    | "so"
                    | "ok"
                    | "okay"
                    | "alright"
                    | "right"
            )
    });
    match first {
        None => false,
        Some(w) => {
            frames::grammar_verb(w)
                || matches!(w, "do" | "never")
                || crate::templates::trigger(&[w]).is_some()
        }
    }
}

/// Whether a sentence refers back to one before it ("open it", "put them
/// away", "bring the cup from there"): "there", or a pronoun before
/// anything the sentence names itself ("pick up the book and put it on
/// rack d" refers to its own book).
fn refers_back(s: &[String], v: &Vocabulary) -> bool {
    let mut named = false;
    for (k, w) in s.iter().enumerate() {
        match w.as_str() {
            "it" | "them" | "those" | "these" if !named => return true,
            // "from there", "put it there" (not "there is …")
            "there"
                if !s
                    .get(k + 1)
                    .is_some_and(|n| matches!(n.as_str(), "is" | "are" | "was" | "were")) =>
            {
                return true
            }
            w if v.scenario_words().contains(w) || v.object_kind(w).is_some() => named = true,
            _ => {}
        }
    }
    false
}

/// The sentences joined, without the context ones when some sentence
/// gives an order (see [`normalize_sentences`]).
fn without_context(sentences: Vec<Vec<String>>, v: &Vocabulary) -> Vec<String> {
    let orders: Vec<bool> = sentences.iter().map(|s| gives_order(s)).collect();
    let any_order = orders.iter().any(|o| *o);
    let mut out = Vec::with_capacity(sentences.iter().map(Vec::len).sum());
    for (k, s) in sentences.iter().enumerate() {
        let next_refers = sentences.get(k + 1).is_some_and(|n| refers_back(n, v));
        if !any_order || orders[k] || next_refers {
            out.extend(s.iter().cloned());
        }
    }
    out
}

/// Pass 0: without the words the constitution reads as modifiers; the
/// words kept (cloned), their masks and their places among the
/// tokenizer's words (`offset` is the first's). Each modifier set aside
/// is pushed to `asides`.
fn without_modifiers(
    toks: &[String],
    masks: &[u128],
    offset: usize,
    asides: &mut Vec<Aside>,
) -> (Vec<String>, Vec<u128>, Vec<usize>) {
    let word_bits = MODIFIER_WORDS.iter().fold(0, |b, w| b | lexicon::bit(w.0));
    let start_bits = MODIFIER_PHRASES
        .iter()
        .fold(0, |b, p| b | lexicon::start_bit(p.0));
    let mut out = Vec::with_capacity(toks.len());
    let mut out_masks = Vec::with_capacity(toks.len());
    let mut kept = Vec::with_capacity(toks.len());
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
                    asides.push(Aside {
                        class: ps.0,
                        start: offset + i,
                        end: offset + i + p.len(),
                    });
                    i += p.len();
                    continue 'words;
                }
            }
        }
        // "inspect rack b 10 times": over `MAX_REPEATS` repeats is endless
        // (the constitution runs it once); the grammar reads the step.
        if toks.get(i + 1).is_some_and(|w| w == "times")
            && crate::vocab::number(&toks[i])
                .is_some_and(|n| n as f64 > crate::constitution::MAX_REPEATS)
        {
            asides.push(Aside {
                class: Class::EndlessPhrases,
                start: offset + i,
                end: offset + i + 2,
            });
            i += 2;
            continue;
        }
        if masks[i] & word_bits != 0 {
            if let Some(w) = MODIFIER_WORDS
                .iter()
                .find(|w| masks[i] & lexicon::bit(w.0) != 0)
            {
                asides.push(Aside {
                    class: w.0,
                    start: offset + i,
                    end: offset + i + 1,
                });
            }
            i += 1;
            continue;
        }
        out.push(toks[i].clone());
        out_masks.push(masks[i]);
        kept.push(offset + i);
        i += 1;
    }
    (out, out_masks, kept)
}

/// Pass 1 on owned words: unchanged words move, replacements are new; the
/// tokenizer's words a rewrite replaces (`kept` maps each word to its
/// place there) are marked in `rewritten`.
fn rewrite_marking(
    mut toks: Vec<String>,
    masks: &[u128],
    kept: &[usize],
    rewritten: &mut [bool],
) -> Vec<String> {
    let start = lexicon::start_bit(Class::Rewrites);
    let mut out = Vec::with_capacity(toks.len());
    let mut i = 0;
    while i < toks.len() {
        let may = !as_written(out.last(), &toks[i]) && masks.get(i).is_some_and(|m| m & start != 0);
        match may.then(|| longest_rewrite(&toks, i)).flatten() {
            Some((from, to)) => {
                out.extend(to.iter().map(|w| w.to_string()));
                for k in &kept[i..i + from.len()] {
                    if let Some(r) = rewritten.get_mut(*k) {
                        *r = true;
                    }
                }
                i += from.len();
            }
            None => {
                out.push(std::mem::take(&mut toks[i]));
                i += 1;
            }
        }
    }
    out
}

/// Whether `word` after `prev` is read as written, not as a rewrite's
/// phrase: a unit after a number ("80 N" is newtons, not "80 and"), and
/// "wait" in the correction "no wait" ("at rack c no wait at the bay" is
/// no "wait at").
fn as_written(prev: Option<&String>, word: &str) -> bool {
    prev.is_some_and(|p| match word {
        "n" => p.starts_with(|c: char| c.is_ascii_digit()),
        "wait" => p == "no",
        _ => false,
    })
}

/// The longest rewrite whose phrase starts at word `i`.
fn longest_rewrite(toks: &[String], i: usize) -> Option<&'static lexicon::Rewrite> {
    lexicon::rewrites_from(Class::Rewrites, &toks[i])
        .iter()
        .find(|(from, _)| {
            from.len() <= toks.len() - i && from.iter().zip(&toks[i..]).all(|(f, t)| f == t)
        })
}

mod frames;
mod names;
mod talk;

use frames::frames;
pub use names::ordinal;
use names::*;
pub use talk::verb_stem;
use talk::*;

#[cfg(test)]
mod tests;
