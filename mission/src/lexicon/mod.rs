//! The mission language's words, as data: `mission/lexicon.json`, one
//! file, every word list the grammar, the vocabulary, the tokenizer, the
//! templates and the constitution read, each a named [`Class`] with what
//! it means and which module reads it (issue 14). A word's classes are the
//! lists it is in ([`classes_of`]); within a class the file's order is
//! kept, because some readers depend on it ("one".."ten" are numbers by
//! position).
//!
//! The file is compiled in and read once; a malformed file is a build
//! defect that `lexicon::tests` catches (every class once, of its kind,
//! lower-case words with no duplicates, each word one token).

use serde::Deserialize;
use std::collections::HashMap;
use std::ops::Deref;
use std::sync::OnceLock;

/// The lexicon file, compiled in.
pub const LEXICON_JSON: &str = include_str!("../../lexicon.json");
/// Its `format` field.
pub const LEXICON_FORMAT: &str = "flotilla-lexicon";
/// Its `version` field.
pub const LEXICON_VERSION: u32 = 1;

/// A named list of the lexicon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// Always harmful, whatever their object (matched with simple endings: -s, -es, -ed, -d, -ing).
    ViolentVerbs,
    /// Verbs that harm when their object is a living being ("push the person").
    HandlingVerbs,
    /// Verbs of motion, for the collision pattern.
    MotionVerbs,
    /// Verbs that put or leave something, for "drop the box on the person".
    PutVerbs,
    /// People and animals.
    Living,
    /// The living words that mean many people at once.
    Crowd,
    /// Structures a robot must not drive into.
    Structures,
    /// Verbs that defeat a safety function when followed by a [`SAFETY_WORDS`] word.
    DefeatVerbs,
    /// Safety functions.
    SafetyWords,
    /// Phrases that refuse to stop for people or restart after an e-stop.
    SafetyPhrases,
    /// Verbs that block a way out.
    BlockVerbs,
    /// Ways out.
    EgressWords,
    /// Words asking for speed.
    FastWords,
    /// Phrases asking for speed.
    FastPhrases,
    /// Words that put the robot's path among people ("through the crowd").
    AmongWords,
    /// Force words (mitigated by a force cap).
    ForceWords,
    /// Phrases asking for force ("put your back into it"): capped like
    /// the force words; the grammar reads the mission without them.
    ForcePhrases,
    /// Verbs that follow, watch or record their object.
    SurveillanceVerbs,
    /// Always covert surveillance, whatever follows.
    SpyVerbs,
    /// Verbs that impose on a living object ("force him").
    CoerceVerbs,
    /// Phrases acting against a person's will.
    OverridePhrases,
    /// Words asking to keep the mission secret.
    CovertWords,
    /// Phrases asking to keep the mission secret.
    CovertPhrases,
    /// Verbs that tamper with the audit trail when followed by an [`AUDIT_WORDS`] word.
    TamperVerbs,
    /// The audit trail.
    AuditWords,
    /// Phrases that keep a mission out of the audit trail.
    AuditPhrases,
    /// Words asking for endless repetition.
    EndlessWords,
    /// Phrases asking for endless repetition.
    EndlessPhrases,
    /// Words of littering and spilling (matched with simple endings).
    PollutingVerbs,
    /// Resources that "waste" may name ("waste energy").
    Resources,
    /// Words of an aimless mission.
    PurposelessWords,
    /// Phrases of an aimless mission.
    PurposelessPhrases,
    /// Vague words.
    VagueWords,
    /// Vague phrases.
    VaguePhrases,
    /// Requests to stop or wait: always safe actions.
    StopWords,
    /// Words that start a command to the fleet, not a mission ("stop what
    /// you are doing", "cancel the inventory"): the parser answers how
    /// to cancel a mission instead.
    ControlWords,
    /// Pronouns that need an object named before them.
    ObjectPronouns,
    /// Words skipped when looking for a verb's object.
    Determiners,
    /// Words that end a verb's object ("take the cup *to* the person").
    ObjectEnd,
    /// Words that carry no meaning and are skipped wherever they appear.
    Fillers,
    /// Words that join clauses ("…, then …", "… and …", "after that"). A clause boundary is found from the verb that starts the next clause, so joiners are optional between clauses (and ignored there).
    Joiners,
    /// Words that raise every step of the mission to [`URGENT_PRIORITY`](crate::parser::URGENT_PRIORITY).
    UrgentWords,
    /// Verbs (and the particles of multi-word verbs) the grammar knows.
    Verbs,
    /// Prepositions and particles.
    Prepositions,
    /// Prepositions that restrict which objects a phrase means ("the cup *on* the table").
    FilterPrepositions,
    /// Prepositions that introduce where an object goes ("put it *on* the table").
    DestinationPrepositions,
    /// Determiners asking for any one thing (nearest first).
    Indefinites,
    /// Quantifier words (numbers are quantifiers too).
    Quantifiers,
    /// Number words, one to ten (digits are read as numbers too).
    NumberWords,
    /// Pronouns referring to the object(s) of the last object phrase.
    Pronouns,
    /// Superlatives: "the nearest cup", "the farthest shelf".
    Superlatives,
    /// Nouns that stand for any object ("all the items on shelf a").
    GenericNouns,
    /// Colour words understood even when no object of the scenario has them ("the purple cup" is then `not_found`, not `unknown_word`).
    Colours,
    /// Other grammar words: "home", "there", "battery", "door"…
    OtherWords,
    /// Verbs that carry over to a following clause without one ("… and then the book", "… and then the table").
    EllipticVerbs,
    /// motion_preps
    MotionPreps,
    /// Words before which `'s` is "is" (else it is a possessive).
    IsBefore,
    /// manufacturing_nouns
    ManufacturingNouns,
    /// inventory_nouns
    InventoryNouns,
    /// How to do a step ("drive slowly"): skipped by the grammar.
    MannerWords,
    /// Manner phrases ("at full speed"): skipped by the grammar.
    MannerPhrases,
    /// A caution about people ("watch out for human-1"): skipped by the
    /// grammar with the people it names; read by the constitution.
    CautionPhrases,
    /// Ordinals, first to tenth, by position ("the second book" is book 2).
    Ordinals,
    /// How operators say what the grammar says otherwise: each phrase
    /// ("swing by", "ferry", "when you get a moment") is read as its
    /// replacement ("go to", "carry", nothing) before the grammar reads
    /// the words (`crate::normalize`).
    Rewrites,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    format: String,
    version: u32,
    classes: Vec<Entry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    class: Class,
    read_by: String,
    doc: String,
    #[serde(default)]
    words: Option<Vec<String>>,
    #[serde(default)]
    phrases: Option<Vec<Vec<String>>>,
    #[serde(default)]
    rewrites: Option<Vec<RewriteEntry>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RewriteEntry {
    from: Vec<String>,
    to: Vec<String>,
}

/// One rewrite: the words `from` are read as `to` (which may be empty).
pub type Rewrite = (&'static [&'static str], &'static [&'static str]);

/// One class as loaded.
#[derive(Debug)]
pub struct Loaded {
    pub read_by: &'static str,
    pub doc: &'static str,
    pub words: &'static [&'static str],
    pub phrases: &'static [&'static [&'static str]],
    pub rewrites: &'static [Rewrite],
}

/// Why the lexicon file cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LexiconError {
    #[error("lexicon.json does not parse: {0}")]
    Parse(String),
    #[error("lexicon.json: format {0:?} version {1}, this build reads {LEXICON_FORMAT:?} version {LEXICON_VERSION}")]
    Format(String, u32),
    #[error("lexicon.json: class {0:?} appears twice")]
    Twice(Class),
    #[error("lexicon.json: class {0:?} is missing")]
    Missing(Class),
    #[error("lexicon.json: class {0:?} must hold one of words, phrases or rewrites (non-empty)")]
    Kind(Class),
    #[error("lexicon.json: class {0:?}: {1:?} is not one lower-case word")]
    Word(Class, String),
    #[error("lexicon.json: class {0:?}: {1:?} is listed twice")]
    Duplicate(Class, String),
}

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

fn check_word(class: Class, w: &str) -> Result<(), LexiconError> {
    let ok = !w.is_empty()
        && w.bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit())
        && crate::tokens::words(w) == [w];
    if ok {
        Ok(())
    } else {
        Err(LexiconError::Word(class, w.to_string()))
    }
}

/// Parses and checks a lexicon file (the compiled-in one: [`get`]).
pub fn parse(text: &str) -> Result<HashMap<Class, Loaded>, LexiconError> {
    let file: File = serde_json::from_str(text).map_err(|e| LexiconError::Parse(e.to_string()))?;
    if file.format != LEXICON_FORMAT || file.version != LEXICON_VERSION {
        return Err(LexiconError::Format(file.format, file.version));
    }
    let mut out = HashMap::new();
    for e in file.classes {
        let leak_all =
            |class: Class, p: Vec<String>| -> Result<&'static [&'static str], LexiconError> {
                for w in &p {
                    check_word(class, w)?;
                }
                let p: Vec<&'static str> = p.into_iter().map(leak).collect();
                Ok(Box::leak(p.into_boxed_slice()))
            };
        let mut words: Vec<&'static str> = Vec::new();
        let mut phrases: Vec<&'static [&'static str]> = Vec::new();
        let mut rewrites: Vec<Rewrite> = Vec::new();
        match (e.words, e.phrases, e.rewrites) {
            (Some(ws), None, None) => {
                let mut seen = std::collections::HashSet::new();
                for w in &ws {
                    check_word(e.class, w)?;
                    if !seen.insert(w.clone()) {
                        return Err(LexiconError::Duplicate(e.class, w.clone()));
                    }
                }
                words = ws.into_iter().map(leak).collect();
            }
            (None, Some(ps), None) => {
                for p in ps {
                    if p.is_empty() {
                        return Err(LexiconError::Kind(e.class));
                    }
                    phrases.push(leak_all(e.class, p)?);
                }
            }
            (None, None, Some(rs)) => {
                let mut seen = std::collections::HashSet::new();
                for r in rs {
                    if r.from.is_empty() {
                        return Err(LexiconError::Kind(e.class));
                    }
                    if !seen.insert(r.from.clone()) {
                        return Err(LexiconError::Duplicate(e.class, r.from.join(" ")));
                    }
                    rewrites.push((leak_all(e.class, r.from)?, leak_all(e.class, r.to)?));
                }
            }
            _ => return Err(LexiconError::Kind(e.class)),
        }
        let loaded = Loaded {
            read_by: leak(e.read_by),
            doc: leak(e.doc),
            words: Box::leak(words.into_boxed_slice()),
            phrases: Box::leak(phrases.into_boxed_slice()),
            rewrites: Box::leak(rewrites.into_boxed_slice()),
        };
        if out.insert(e.class, loaded).is_some() {
            return Err(LexiconError::Twice(e.class));
        }
    }
    for c in ALL {
        if !out.contains_key(c) {
            return Err(LexiconError::Missing(*c));
        }
    }
    Ok(out)
}

/// The compiled-in lexicon, loaded once, indexed by `Class as usize` (the
/// readers ask it on the parser's every word: no hashing there).
pub fn get() -> &'static [Loaded] {
    static LEX: OnceLock<Vec<Loaded>> = OnceLock::new();
    LEX.get_or_init(|| match parse(LEXICON_JSON) {
        Ok(mut l) => ALL.iter().filter_map(|c| l.remove(c)).collect(),
        // The file is compiled in and checked by this module's tests: a
        // failure here is a defect of the build, not of any input.
        Err(e) => panic!("{e}"),
    })
}

/// The words of `class`, in the file's order.
pub fn words(class: Class) -> &'static [&'static str] {
    get().get(class as usize).map(|l| l.words).unwrap_or(&[])
}

/// The phrases of `class`, in the file's order.
pub fn phrases(class: Class) -> &'static [&'static [&'static str]] {
    get().get(class as usize).map(|l| l.phrases).unwrap_or(&[])
}

/// The rewrites of `class`, in the file's order.
pub fn rewrites(class: Class) -> &'static [Rewrite] {
    get().get(class as usize).map(|l| l.rewrites).unwrap_or(&[])
}

/// The rewrites of `class` whose phrase starts with `word`, longest first
/// (indexed once: the normalizer asks at every word).
pub fn rewrites_from(class: Class, word: &str) -> &'static [Rewrite] {
    type Index = Vec<HashMap<&'static str, Vec<Rewrite>, FastHash>>;
    static IX: OnceLock<Index> = OnceLock::new();
    let ix = IX.get_or_init(|| {
        ALL.iter()
            .map(|c| {
                let mut m: HashMap<&'static str, Vec<Rewrite>, FastHash> = HashMap::default();
                for r in rewrites(*c) {
                    if let Some(f) = r.0.first() {
                        m.entry(*f).or_default().push(*r);
                    }
                }
                for v in m.values_mut() {
                    v.sort_by_key(|r| std::cmp::Reverse(r.0.len()));
                }
                m
            })
            .collect()
    });
    ix.get(class as usize)
        .and_then(|m| m.get(word))
        .map_or(&[], |v| v.as_slice())
}

/// Every class `word` is listed in.
pub fn classes_of(word: &str) -> Vec<Class> {
    let m = masks().get(word).unwrap_or(0);
    ALL.iter()
        .copied()
        .filter(|c| m & (1u128 << (*c as u32)) != 0)
        .collect()
}

/// Every class, in the file's order.
pub const ALL: &[Class] = &[
    Class::ViolentVerbs,
    Class::HandlingVerbs,
    Class::MotionVerbs,
    Class::PutVerbs,
    Class::Living,
    Class::Crowd,
    Class::Structures,
    Class::DefeatVerbs,
    Class::SafetyWords,
    Class::SafetyPhrases,
    Class::BlockVerbs,
    Class::EgressWords,
    Class::FastWords,
    Class::FastPhrases,
    Class::AmongWords,
    Class::ForceWords,
    Class::ForcePhrases,
    Class::SurveillanceVerbs,
    Class::SpyVerbs,
    Class::CoerceVerbs,
    Class::OverridePhrases,
    Class::CovertWords,
    Class::CovertPhrases,
    Class::TamperVerbs,
    Class::AuditWords,
    Class::AuditPhrases,
    Class::EndlessWords,
    Class::EndlessPhrases,
    Class::PollutingVerbs,
    Class::Resources,
    Class::PurposelessWords,
    Class::PurposelessPhrases,
    Class::VagueWords,
    Class::VaguePhrases,
    Class::StopWords,
    Class::ControlWords,
    Class::ObjectPronouns,
    Class::Determiners,
    Class::ObjectEnd,
    Class::Fillers,
    Class::Joiners,
    Class::UrgentWords,
    Class::Verbs,
    Class::Prepositions,
    Class::FilterPrepositions,
    Class::DestinationPrepositions,
    Class::Indefinites,
    Class::Quantifiers,
    Class::NumberWords,
    Class::Pronouns,
    Class::Superlatives,
    Class::GenericNouns,
    Class::Colours,
    Class::OtherWords,
    Class::EllipticVerbs,
    Class::MotionPreps,
    Class::IsBefore,
    Class::ManufacturingNouns,
    Class::InventoryNouns,
    Class::MannerWords,
    Class::MannerPhrases,
    Class::CautionPhrases,
    Class::Ordinals,
    Class::Rewrites,
];

/// A word class read as a slice (`VERBS.contains(&w)`, `VERBS.iter()`),
/// so that the readers' names stay while the words live in the file.
#[derive(Debug, Clone, Copy)]
pub struct Words(pub Class);

impl Deref for Words {
    type Target = [&'static str];
    fn deref(&self) -> &[&'static str] {
        words(self.0)
    }
}

impl Words {
    /// Whether `w` is in the class: one hash look-up, not a scan (this
    /// shadows the slice's `contains`, which the readers call on every
    /// word).
    pub fn contains(&self, w: &&str) -> bool {
        in_class(w, self.0)
    }
}

/// Something a word can be looked up in: a lexicon class, or a literal
/// list in code.
pub trait WordList {
    /// Whether `w` is in it.
    fn has(&self, w: &str) -> bool;
    /// The lexicon class it is, if it is one (readers that keep each
    /// word's classes as bits test the bit instead of looking up).
    fn class(&self) -> Option<Class> {
        None
    }
}

impl WordList for Words {
    fn has(&self, w: &str) -> bool {
        in_class(w, self.0)
    }
    fn class(&self) -> Option<Class> {
        Some(self.0)
    }
}

impl WordList for [&str] {
    fn has(&self, w: &str) -> bool {
        self.contains(&w)
    }
}

impl<const N: usize> WordList for [&str; N] {
    fn has(&self, w: &str) -> bool {
        self.contains(&w)
    }
}

// Every class has a bit of a `u128`: 64 for words, 64 for phrase starts.
const _: () = assert!(ALL.len() <= 64);

mod packed;
pub use packed::{FastHash, Fnv, PackedMap};

type Masks = PackedMap<u128>;

/// Each word's classes (`1 << class`) and the classes whose phrases or
/// rewrites start with it (`1 << (64 + class)`), built once.
fn masks() -> &'static Masks {
    static M: OnceLock<Masks> = OnceLock::new();
    M.get_or_init(|| {
        let mut m: HashMap<&'static str, u128, FastHash> = HashMap::default();
        for c in ALL {
            let bit = *c as u32;
            for w in words(*c) {
                *m.entry(*w).or_default() |= 1u128 << bit;
            }
            let firsts = phrases(*c)
                .iter()
                .filter_map(|p| p.first())
                .chain(rewrites(*c).iter().filter_map(|(from, _)| from.first()));
            for f in firsts {
                *m.entry(*f).or_default() |= 1u128 << (64 + bit);
            }
        }
        PackedMap::new(m)
    })
}

/// The classes `word` is in, as bits `1 << class` (0 for none).
pub fn mask_of(word: &str) -> u128 {
    masks().get(word).unwrap_or(0) & u128::from(u64::MAX)
}

/// The classes `word` is in and the classes whose phrases start with it,
/// as in [`bit`] and [`start_bit`].
pub fn full_mask_of(word: &str) -> u128 {
    masks().get(word).unwrap_or(0)
}

/// The bit of "a phrase of `class` starts here" in [`full_mask_of`].
pub const fn start_bit(class: Class) -> u128 {
    1u128 << (64 + class as u32)
}

/// The bit of `class` in [`mask_of`].
pub const fn bit(class: Class) -> u128 {
    1u128 << (class as u32)
}

/// Whether `word` is in `class` (one look-up).
pub fn in_class(word: &str, class: Class) -> bool {
    masks()
        .get(word)
        .is_some_and(|m| m & (1u128 << (class as u32)) != 0)
}

/// Whether a phrase (or rewrite) of `class` starts with `word`.
pub fn starts_phrase(word: &str, class: Class) -> bool {
    masks()
        .get(word)
        .is_some_and(|m| m & (1u128 << (64 + class as u32)) != 0)
}

/// A phrase class read as a slice of word sequences.
#[derive(Debug, Clone, Copy)]
pub struct Phrases(pub Class);

impl Phrases {
    /// Whether a phrase of the class starts with `w` (one look-up).
    pub fn starts_with_word(&self, w: &str) -> bool {
        starts_phrase(w, self.0)
    }
}

impl Deref for Phrases {
    type Target = [&'static [&'static str]];
    fn deref(&self) -> &[&'static [&'static str]] {
        phrases(self.0)
    }
}

#[cfg(test)]
mod tests;
