//! The instruction's words as the model reads them: lower case, split at
//! every character that is not a letter or a digit ("door-exit" is two
//! words), each looked up in the vocabulary that travels with the model;
//! id 0 pads, id 1 stands for a word the vocabulary lacks. The Python side
//! (`vla/flotilla_vla/vocab.py`) does the same; the model's sidecar holds
//! examples that both must reproduce.

use crate::contract::TOKENS;
use std::collections::HashMap;

/// Padding id.
pub const PAD: i64 = 0;
/// Unknown-word id.
pub const UNK: i64 = 1;

/// Why a vocabulary cannot be used.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum VocabError {
    #[error("a vocabulary starts with \"<pad>\" and \"<unk>\"")]
    Reserved,
    #[error("the word {0:?} appears twice in the vocabulary")]
    Duplicate(String),
}

/// Words to ids.
#[derive(Debug, Clone)]
pub struct Vocab {
    index: HashMap<String, i64>,
    len: usize,
}

/// The words of `text`, as the model splits them.
pub fn words(text: &str) -> Vec<String> {
    text.to_lowercase()
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_string)
        .collect()
}

impl Vocab {
    /// The vocabulary whose word `i` has id `i` (`<pad>`, `<unk>`, then
    /// the rest).
    pub fn new(list: &[String]) -> Result<Vocab, VocabError> {
        if list.len() < 2 || list[0] != "<pad>" || list[1] != "<unk>" {
            return Err(VocabError::Reserved);
        }
        let mut index = HashMap::new();
        for (i, w) in list.iter().enumerate() {
            if index.insert(w.clone(), i as i64).is_some() {
                return Err(VocabError::Duplicate(w.clone()));
            }
        }
        Ok(Vocab {
            index,
            len: list.len(),
        })
    }

    /// How many ids there are.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True for a vocabulary of the two reserved words only.
    pub fn is_empty(&self) -> bool {
        self.len <= 2
    }

    /// The `tokens` input for `text`: its first [`TOKENS`] words, padded.
    pub fn encode(&self, text: &str) -> [i64; TOKENS] {
        let mut out = [PAD; TOKENS];
        for (slot, w) in out.iter_mut().zip(words(text)) {
            *slot = self.index.get(&w).copied().unwrap_or(UNK);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vocab(ws: &[&str]) -> Result<Vocab, VocabError> {
        let mut list = vec!["<pad>".to_string(), "<unk>".to_string()];
        list.extend(ws.iter().map(|w| w.to_string()));
        Vocab::new(&list)
    }

    #[test]
    fn words_are_split_lowered_and_padded() {
        let v = vocab(&["pick", "up", "the", "red", "cup", "door", "exit"]).expect("vocab");
        let t = v.encode("Pick up the RED cup, door-exit now");
        assert_eq!(&t[..8], &[2, 3, 4, 5, 6, 7, 8, UNK]);
        assert!(t[8..].iter().all(|&x| x == PAD));
        let long = v.encode(&"cup ".repeat(40));
        assert_eq!(long, [6; TOKENS]);
    }

    #[test]
    fn a_vocabulary_without_its_reserved_words_or_with_a_twin_is_refused() {
        assert_eq!(
            Vocab::new(&["cup".to_string()]).err(),
            Some(VocabError::Reserved)
        );
        assert_eq!(
            vocab(&["cup", "cup"]).err(),
            Some(VocabError::Duplicate("cup".into()))
        );
    }
}
