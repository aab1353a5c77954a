//! The intent: a mission's text read once, before anything judges or
//! plans it. The tokenizer's words and sentences, and what the
//! normalizing passes make of them: the words as the grammar reads them,
//! the modifiers set aside ("forever", "secretly", "put your back into
//! it"), and which words are read as another phrase. The constitution
//! reads the modifiers and the rewritten words from here rather than
//! looking for them again, and the parser reads the grammar's words.
//!
//! Not yet the whole intent: the grammar still resolves each
//! phrase against the scenario as it reads it (`crate::parser`), so the
//! clauses and their phrases are not here.

use crate::lexicon::Class;
use crate::normalize::{self, Reading};
use crate::vocab::Vocabulary;

/// A modifier set aside by the normalizing passes: a word or phrase of
/// `class` (an endless, covert or force word or phrase) at the
/// tokenizer's words `start..end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Aside {
    pub class: Class,
    pub start: usize,
    pub end: usize,
}

/// A mission's text, read (see the module).
#[derive(Debug, Clone, PartialEq)]
pub struct Intent {
    /// Length of the text in bytes.
    pub len: usize,
    /// The tokenizer's words ([`crate::tokens::words`]).
    pub words: Vec<String>,
    /// Where each sentence after the first starts, as an index into
    /// `words`.
    pub sentences: Vec<usize>,
    /// What the normalizing passes made of the words.
    pub reading: Reading,
}

impl Intent {
    /// Reads `text` against the scenario's vocabulary. Never fails: a
    /// text the grammar cannot read is still words for the constitution.
    pub fn read(text: &str, v: &Vocabulary) -> Intent {
        let (words, sentences) = crate::tokens::words_and_sentences(text);
        Intent::of_words(text.len(), words, sentences, v)
    }

    /// The same from words already split.
    pub fn of_words(
        len: usize,
        words: Vec<String>,
        sentences: Vec<usize>,
        v: &Vocabulary,
    ) -> Intent {
        // (A text over the limit is refused as too long; only the
        // constitution reads its words, for harm.)
        let reading = if len > crate::parser::MAX_TEXT_BYTES {
            Reading {
                grammar: Vec::new(),
                asides: Vec::new(),
                rewritten: vec![false; words.len()],
            }
        } else {
            normalize::read(&words, &sentences, v)
        };
        Intent {
            len,
            words,
            sentences,
            reading,
        }
    }

    /// The words as the grammar reads them.
    pub fn grammar(&self) -> &[String] {
        &self.reading.grammar
    }

    /// The first modifier set aside of one of `classes`.
    pub fn aside(&self, classes: &[Class]) -> Option<&Aside> {
        self.reading
            .asides
            .iter()
            .find(|a| classes.contains(&a.class))
    }

    /// Whether each word is part of a modifier set aside.
    pub fn set_aside(&self) -> Vec<bool> {
        let mut out = vec![false; self.words.len()];
        for a in &self.reading.asides {
            if let Some(s) = out.get_mut(a.start..a.end.min(self.words.len())) {
                s.iter_mut().for_each(|x| *x = true);
            }
        }
        out
    }

    /// Whether the word at `i` is part of a phrase the grammar reads as
    /// another.
    pub fn rewritten_at(&self, i: usize) -> bool {
        self.reading.rewritten.get(i).copied().unwrap_or(false)
    }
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

    #[test]
    fn modifiers_are_set_aside_at_their_place_among_the_words() {
        let v = warehouse();
        let i = Intent::read("Secretly patrol the kitchen. Then do it all night", &v);
        let covert = i.aside(&[Class::CovertWords, Class::CovertPhrases]);
        assert_eq!(covert.map(|a| (a.start, a.end)), Some((0, 1)));
        let endless = i
            .aside(&[Class::EndlessWords, Class::EndlessPhrases])
            .expect("all night");
        assert_eq!(&i.words[endless.start..endless.end], ["all", "night"]);
        assert!(!i.grammar().iter().any(|w| w == "secretly" || w == "night"));
        let aside = i.set_aside();
        assert!(aside[0] && !aside[1]);
    }

    #[test]
    fn rewritten_words_are_marked_among_the_words() {
        let v = warehouse();
        let i = Intent::read("forever swing by the kitchen", &v);
        // "forever" is set aside; "swing by" (words 1 and 2) is "go to".
        assert!(!i.rewritten_at(0));
        assert!(i.rewritten_at(1) && i.rewritten_at(2));
        assert!(!i.rewritten_at(3));
        assert_eq!(i.grammar(), ["go", "to", "the", "kitchen"]);
    }
}
