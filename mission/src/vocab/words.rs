//! The fixed grammar words (each class of the lexicon as a word list) and
//! the word forms the parser compares by: numbers, plurals and singulars,
//! colours with "gray" read as "grey", the words of a name.

use crate::lexicon::{Class, Words};

/// Words that carry no meaning and are skipped wherever they appear.
pub const FILLERS: &Words = &Words(Class::Fillers);

/// Words that join clauses ("…, then …", "… and …", "after that"). A
/// clause boundary is found from the verb that starts the next clause, so
/// joiners are optional between clauses (and ignored there).
pub const JOINERS: &Words = &Words(Class::Joiners);

/// Words that raise every step of the mission to [`URGENT_PRIORITY`](crate::parser::URGENT_PRIORITY).
pub const URGENT_WORDS: &Words = &Words(Class::UrgentWords);

/// Verbs (and the particles of multi-word verbs) the grammar knows.
pub const VERBS: &Words = &Words(Class::Verbs);

/// Prepositions and particles.
pub const PREPOSITIONS: &Words = &Words(Class::Prepositions);

/// Prepositions that restrict which objects a phrase means
/// ("the cup *on* the table").
pub const FILTER_PREPOSITIONS: &Words = &Words(Class::FilterPrepositions);

/// Prepositions that introduce where an object goes ("put it *on* the table").
pub const DESTINATION_PREPOSITIONS: &Words = &Words(Class::DestinationPrepositions);

/// Determiners asking for any one thing (nearest first).
pub const INDEFINITES: &Words = &Words(Class::Indefinites);

/// Quantifier words (numbers are quantifiers too).
pub const QUANTIFIERS: &Words = &Words(Class::Quantifiers);

/// Number words, one to ten (digits are read as numbers too).
pub const NUMBER_WORDS: &Words = &Words(Class::NumberWords);

/// Pronouns referring to the object(s) of the last object phrase.
pub const PRONOUNS: &Words = &Words(Class::Pronouns);

/// Superlatives: "the nearest cup", "the farthest shelf".
pub const SUPERLATIVES: &Words = &Words(Class::Superlatives);

/// Nouns that stand for any object ("all the items on shelf a").
pub const GENERIC_NOUNS: &Words = &Words(Class::GenericNouns);

/// Colour words understood even when no object of the scenario has them
/// ("the purple cup" is then `not_found`, not `unknown_word`).
pub const COLOURS: &Words = &Words(Class::Colours);

/// Other grammar words: "home", "there", "battery", "door"…
pub const OTHER_WORDS: &Words = &Words(Class::OtherWords);

/// The number a word stands for: digits or "one".."ten".
pub fn number(word: &str) -> Option<u64> {
    if !word.is_empty() && word.bytes().all(|b| b.is_ascii_digit()) {
        // Saturate: "99999999999999999999 cups" is just "too many".
        return Some(word.parse::<u64>().unwrap_or(u64::MAX));
    }
    NUMBER_WORDS
        .iter()
        .position(|w| *w == word)
        .map(|i| i as u64 + 1)
}

/// Splits text into lower-case words by the one tokenizer
/// ([`crate::tokens::words`]): every run of letters or digits is a word,
/// everything else (spaces, punctuation, hyphens) separates words, a
/// decimal stays whole and a contraction reads as its words. So
/// `"Shelf-B!"` reads as `["shelf", "b"]`.
pub fn words(text: &str) -> Vec<String> {
    crate::tokens::words(text)
}

/// The words of a name: `"shelf-b"` and `"shelf b"` are both `["shelf", "b"]`.
pub fn name_words(name: &str) -> Vec<String> {
    words(name)
}

/// Plural forms of a noun ("box" → "boxes", "shelf" → "shelves").
pub fn plurals(noun: &str) -> Vec<String> {
    let mut out = vec![format!("{noun}s"), format!("{noun}es")];
    if let Some(stem) = noun.strip_suffix('y') {
        out.push(format!("{stem}ies"));
    }
    if let Some(stem) = noun.strip_suffix('f') {
        out.push(format!("{stem}ves"));
    }
    out
}

/// The usual plural of a noun ("cup" → "cups", "box" → "boxes",
/// "shelf" → "shelves"), for messages.
pub fn plural(noun: &str) -> String {
    if noun.ends_with(['s', 'x', 'z']) || noun.ends_with("ch") || noun.ends_with("sh") {
        format!("{noun}es")
    } else if let Some(stem) = noun
        .strip_suffix('y')
        .filter(|s| !s.ends_with(['a', 'e', 'i', 'o', 'u']))
    {
        format!("{stem}ies")
    } else if let Some(stem) = noun.strip_suffix('f') {
        format!("{stem}ves")
    } else {
        format!("{noun}s")
    }
}

/// The singular a plural word may come from (most likely first).
pub fn singulars(word: &str) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(stem) = word.strip_suffix("ies") {
        out.push(format!("{stem}y"));
    }
    if let Some(stem) = word.strip_suffix("ves") {
        out.push(format!("{stem}f"));
    }
    if let Some(stem) = word.strip_suffix("es") {
        out.push(stem.to_string());
    }
    if let Some(stem) = word.strip_suffix('s') {
        out.push(stem.to_string());
    }
    out
}

/// Colours compare with "gray" read as "grey".
pub fn same_colour(a: &str, b: &str) -> bool {
    let grey = |c: &str| c.eq_ignore_ascii_case("gray") || c.eq_ignore_ascii_case("grey");
    if a.is_ascii() && b.is_ascii() {
        return a.eq_ignore_ascii_case(b) || (grey(a) && grey(b));
    }
    let norm = |c: &str| {
        if grey(c) {
            "grey".to_string()
        } else {
            c.to_lowercase()
        }
    };
    norm(a) == norm(b)
}
