//! The natural-language mission parser: a mission's text in, a [`Plan`]
//! (a DAG of steps) out, or a [`ParseError`] that says what was wrong and
//! how to fix it.
//!
//! The text is split into words ([`crate::vocab::words`]); a word the
//! [`Vocabulary`] does not know stops the parse with `unknown_word`. The
//! words are then read clause by clause, each clause starting with a verb
//! ("go", "pick up", "bring", "open"…, or a template's words). Every word
//! is consumed by the grammar or is a filler word; nothing is dropped
//! silently. The grammar, the rules for dependencies and the meaning of
//! each error are in `docs/missions.md`.
//!
//! Dependencies: steps of one clause about one object form a chain (each
//! depends on the one before); chains of one clause about several objects
//! run side by side; the first steps of a clause depend on the last steps
//! of the clause before. A step is `same_robot_as_dep` exactly when the
//! robot doing it is carrying an object picked up earlier in the chain.
//!
//! The parser's parts, in the order a mission's words meet them:
//! `cursor` (the words and what is skipped), `clauses` (the grammar of
//! each verb), `places` and `objects` (phrases resolved against the
//! scenario's vocabulary, or the ambiguity and not-found replies), `dag`
//! (steps, chains and dependencies). The grammar still resolves each
//! phrase as it reads it; `crate::pipeline` runs it between the two
//! readings of the constitutional check.

use crate::lexicon::{self, Class, Phrases, Words};
use crate::templates::{self, Template};
use crate::vocab::{
    self, number, Vocabulary, DESTINATION_PREPOSITIONS, FILTER_PREPOSITIONS, GENERIC_NOUNS,
    INDEFINITES, PRONOUNS, SUPERLATIVES,
};
use flotilla_protocol::alloc::{Action, Capability, TaskSpec};
use flotilla_protocol::ids::{MissionId, TaskId};
use flotilla_protocol::mission::ErrorKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// Longest mission text accepted, in bytes.
pub const MAX_TEXT_BYTES: usize = 4096;
/// A door phrase that fits several doors means the one within this many
/// metres of the place the mission names next, when every other door is
/// at least twice as far (`docs/missions.md`, pragmatic resolution).
pub const DOOR_BY_PLACE_M: f32 = 6.0;
/// Most steps one plan may have.
pub const MAX_STEPS: usize = 256;
/// Most dependencies one step may have (the wire limit of a task).
pub const MAX_DEPS: usize = 64;
/// Priority of a plain (non-template) step.
pub const DEFAULT_PRIORITY: u8 = 5;
/// Priority of plain steps when the mission says "urgent(ly)",
/// "immediately" or "asap".
pub const URGENT_PRIORITY: u8 = 8;

/// A parsed mission: steps in an order where every dependency comes first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The steps; `deps` index into this list.
    pub steps: Vec<Step>,
    /// The fleet template the mission called up (`"warehouse/organize"`…).
    pub template: Option<String>,
}

/// One step of a plan; it becomes one task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// What the step does.
    pub action: Action,
    /// A location name (navigate, inspect), an object id (look_for,
    /// pick_up, place) or a door id (open, close); none for charge/return.
    pub target: Option<String>,
    /// Where `place` puts the object.
    pub destination: Option<String>,
    /// The capability the executing robot needs.
    pub capability: Capability,
    /// 1 (lowest) to 10.
    pub priority: u8,
    /// Indices of earlier steps that must complete first.
    pub deps: Vec<usize>,
    /// Must run on the robot that did `deps[0]` (it is carrying something).
    pub same_robot_as_dep: bool,
    /// The words of the clause the step came from.
    pub clause: String,
}

impl Plan {
    /// The plan as tasks of `mission`, with fresh task ids, dependencies
    /// mapped to those ids (an index that is not an earlier step is left
    /// out) and priority `min(10, step.priority + priority_boost)`.
    pub fn to_tasks(&self, mission: MissionId, priority_boost: u8) -> Vec<TaskSpec> {
        self.to_tasks_with(mission, priority_boost, &mut TaskId::new_random)
    }

    /// [`Plan::to_tasks`] with task ids drawn from `next_id` (a seeded
    /// simulation passes its own source so that a run replays exactly).
    pub fn to_tasks_with(
        &self,
        mission: MissionId,
        priority_boost: u8,
        next_id: &mut dyn FnMut() -> TaskId,
    ) -> Vec<TaskSpec> {
        let ids: Vec<TaskId> = self.steps.iter().map(|_| next_id()).collect();
        self.steps
            .iter()
            .enumerate()
            .map(|(i, s)| TaskSpec {
                id: ids[i],
                mission: Some(mission),
                action: s.action,
                target: s.target.clone(),
                destination: s.destination.clone(),
                capability: s.capability,
                priority: s.priority.saturating_add(priority_boost).clamp(1, 10),
                deps: s.deps.iter().filter(|d| **d < i).map(|d| ids[*d]).collect(),
                same_robot_as_dep: s.same_robot_as_dep,
                limits: Default::default(),
            })
            .collect()
    }

    /// The actions of the steps, in order (handy in tests and logs).
    pub fn actions(&self) -> Vec<Action> {
        self.steps.iter().map(|s| s.action).collect()
    }
}

/// One thing an ambiguous phrase could mean (the protocol's type: the
/// reply carries it as built here).
pub use flotilla_protocol::mission::Candidate;

/// Why a mission's text was refused. `Display` says what was wrong;
/// [`ParseError::hint`] says how to fix it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParseError {
    /// No words at all (empty, whitespace or punctuation only).
    #[error("the mission is empty")]
    Empty,
    /// Over [`MAX_TEXT_BYTES`].
    #[error("the mission is {len} bytes long, over the limit of {max}")]
    TooLong { len: usize, max: usize },
    /// A word neither the grammar nor the scenario knows; `suggestions`
    /// are the closest known words, best first.
    #[error("unknown word {word:?}{}", did_you_mean(.suggestions))]
    UnknownWord {
        word: String,
        suggestions: Vec<String>,
    },
    /// A phrase that fits several things; the reply asks which one.
    /// Candidates come nearest-first (see `docs/missions.md`).
    #[error("{phrase:?} is ambiguous: it could be {}", list_candidates(.candidates))]
    Ambiguous {
        phrase: String,
        candidates: Vec<Candidate>,
    },
    /// A phrase that fits nothing in the scenario ("the purple cup",
    /// "four cups" when there are three).
    #[error("{phrase:?} not found: {reason}")]
    NotFound { phrase: String, reason: String },
    /// A clause that stops short ("place it" without where, "go to").
    #[error("{clause:?} is incomplete: it does not say {missing}")]
    Incomplete { clause: String, missing: String },
    /// A known word where the grammar cannot use it ("go to the cup").
    #[error("in {clause:?}: expected {expected}, found {word:?}")]
    Unexpected {
        word: String,
        clause: String,
        expected: String,
    },
    /// A named object the scenario marks as not graspable.
    #[error("{object} cannot be picked up (it is not graspable)")]
    NotGraspable { object: String },
    /// More than one fleet template in one mission.
    #[error("the mission calls up two fleet templates, {first} and {second}; one mission may call up one")]
    TwoTemplates { first: String, second: String },
    /// "stop", "cancel", "pause"…: a command about missions or robots,
    /// not a mission (missions are cancelled with `flotilla cancel`).
    #[error("{word:?} is a command to the fleet, not a mission")]
    Control { word: String },
    /// Over [`MAX_STEPS`] steps, or a step over [`MAX_DEPS`] dependencies.
    #[error("the mission is too complex: {reason}")]
    TooComplex { reason: String },
}

fn did_you_mean(s: &[String]) -> String {
    if s.is_empty() {
        String::new()
    } else {
        let q: Vec<String> = s.iter().map(|w| format!("{w:?}")).collect();
        format!(" (did you mean {}?)", q.join(" or "))
    }
}

fn list_candidates(c: &[Candidate]) -> String {
    let l: Vec<String> = c
        .iter()
        .map(|c| format!("{} ({})", c.id, c.description))
        .collect();
    l.join(", ")
}

impl ParseError {
    /// The error kind, as the reply names it.
    pub fn kind(&self) -> ErrorKind {
        match self {
            ParseError::Empty => ErrorKind::Empty,
            ParseError::TooLong { .. } => ErrorKind::TooLong,
            ParseError::UnknownWord { .. } => ErrorKind::UnknownWord,
            ParseError::Ambiguous { .. } => ErrorKind::Ambiguous,
            ParseError::NotFound { .. } => ErrorKind::NotFound,
            ParseError::Incomplete { .. } => ErrorKind::Incomplete,
            ParseError::Unexpected { .. } => ErrorKind::Unexpected,
            ParseError::NotGraspable { .. } => ErrorKind::NotGraspable,
            ParseError::TwoTemplates { .. } => ErrorKind::TwoTemplates,
            ParseError::TooComplex { .. } => ErrorKind::TooComplex,
            ParseError::Control { .. } => ErrorKind::Unexpected,
        }
    }

    /// How to fix the mission.
    pub fn hint(&self) -> String {
        match self {
            ParseError::Empty => {
                "say what the fleet should do, e.g. \"go to the kitchen\" or \"bring the cup to the table\"".into()
            }
            ParseError::TooLong { max, .. } => {
                format!("shorten the mission to at most {max} bytes, or send it as several missions")
            }
            ParseError::UnknownWord { suggestions, .. } => match suggestions.first() {
                Some(s) => format!(
                    "check the spelling: did you mean {s:?}? Missions use the scenario's places, objects and doors and the verbs listed in docs/missions.md"
                ),
                None => "use the scenario's places, objects and doors and the verbs listed in docs/missions.md".into(),
            },
            ParseError::Ambiguous { candidates, .. } => {
                let ways: Vec<String> = settle_phrases(candidates);
                format!("say which one, e.g. {}", ways.join(" or "))
            }
            ParseError::NotFound { .. } => {
                "name something the scenario has (an id, a colour and kind, or a place it is at); the ambiguity and not-found replies list what there is".into()
            }
            ParseError::Incomplete { missing, .. } => format!("add {missing}"),
            ParseError::Unexpected { word, expected, .. } => {
                format!("in place of {word:?} say {expected}, or rephrase the step (see docs/missions.md)")
            }
            ParseError::NotGraspable { object } => {
                format!("leave {object} out: only graspable objects can be picked up, carried or placed")
            }
            ParseError::TwoTemplates { .. } => "send each fleet mission (organize, inventory, assemble, inspect) on its own".into(),
            ParseError::Control { .. } => "a mission says what the fleet should do (e.g. \"go to the kitchen\"); to cancel a running mission, run `flotilla cancel <mission-id>` (`flotilla status` lists the ids); to stop every robot at once, use the fleet's e-stop".into(),
            ParseError::TooComplex { .. } => {
                format!("split the mission into smaller ones (at most {MAX_STEPS} steps, {MAX_DEPS} dependencies per step)")
            }
        }
    }
}

/// Ways to say which candidate is meant: by colour when colours differ
/// (the description starts with it), else by id.
fn settle_phrases(c: &[Candidate]) -> Vec<String> {
    let first_words: Vec<&str> = c
        .iter()
        .map(|c| c.description.split(' ').next().unwrap_or(""))
        .collect();
    let distinct: BTreeSet<&str> = first_words.iter().copied().collect();
    let by_colour = distinct.len() == c.len()
        && c.iter()
            .all(|c| vocab::COLOURS.contains(&c.description.split(' ').next().unwrap_or("")));
    c.iter()
        .zip(first_words)
        .map(|(c, w)| {
            if by_colour {
                let kind = c.description.split(' ').nth(1).unwrap_or("one");
                format!("\"the {w} {kind}\"")
            } else {
                format!("{:?}", c.id)
            }
        })
        .collect()
}

/// Parses a mission's text against a scenario's vocabulary.
pub fn parse(text: &str, vocab: &Vocabulary) -> Result<Plan, ParseError> {
    let (words, sentences) = crate::tokens::words_and_sentences(text);
    parse_sentences(text.len(), words, &sentences, vocab)
}

/// [`parse`] of a text of `len` bytes already split into `words`
/// ([`vocab::words`]), read as one sentence.
pub fn parse_words(len: usize, words: Vec<String>, vocab: &Vocabulary) -> Result<Plan, ParseError> {
    parse_sentences(len, words, &[], vocab)
}

/// [`parse_words`] with the index of the first word of each sentence
/// after the first ([`crate::tokens::words_and_sentences`]).
pub fn parse_sentences(
    len: usize,
    words: Vec<String>,
    sentences: &[usize],
    vocab: &Vocabulary,
) -> Result<Plan, ParseError> {
    if len > MAX_TEXT_BYTES {
        return Err(ParseError::TooLong {
            len,
            max: MAX_TEXT_BYTES,
        });
    }
    parse_intent(
        &crate::intent::Intent::of_words(len, words, sentences.to_vec(), vocab),
        vocab,
    )
}

/// The plan of a text already read ([`crate::intent::Intent`]): the
/// grammar reads the intent's words.
pub fn parse_intent(
    intent: &crate::intent::Intent,
    vocab: &Vocabulary,
) -> Result<Plan, ParseError> {
    if intent.len > MAX_TEXT_BYTES {
        return Err(ParseError::TooLong {
            len: intent.len,
            max: MAX_TEXT_BYTES,
        });
    }
    let words = &intent.words;
    let toks = intent.grammar();
    let lead = words.iter().position(|w| w != "please").unwrap_or(0);
    let negated = match words.get(lead).map(String::as_str) {
        Some("never") => true,
        Some("do") => words.get(lead + 1).is_some_and(|w| w == "not"),
        _ => false,
    };
    if toks.is_empty() {
        return Err(ParseError::Empty);
    }
    // "stop what you are doing", "cancel the inventory": not a mission.
    if CONTROL_WORDS.contains(&toks[0].as_str()) {
        return Err(ParseError::Control {
            word: toks[0].clone(),
        });
    }
    // "don't go to the kitchen" alone: what not to do, and nothing to do
    // (beside an order, `normalize` has taken the negated clause out).
    if negated && toks.iter().any(|w| w == "not" || w == "never") {
        return Err(ParseError::Incomplete {
            clause: words.join(" ").chars().take(120).collect(),
            missing: "what to do (it says only what not to do; e.g. \"go to shelf a\")".into(),
        });
    }
    if let Some(at) = toks.iter().position(|w| !vocab.is_known(w)) {
        let w = &toks[at];
        // "to the mezzanine": a word nobody can take for another, where a
        // place stands, is a place the scenario does not have.
        let after_place_prep = toks[..at]
            .iter()
            .rev()
            .find(|p| p.as_str() != "the")
            .is_some_and(|p| DESTINATION_PREPOSITIONS.contains(&p.as_str()));
        let suggestions = vocab.suggest(w);
        if after_place_prep && suggestions.is_empty() && at + 1 == toks.len() {
            let names: Vec<&str> = vocab.locations().iter().map(|l| l.name.as_str()).collect();
            return Err(ParseError::NotFound {
                phrase: w.chars().take(64).collect(),
                reason: format!(
                    "no place is called that; the places are {}",
                    names.join(", ")
                ),
            });
        }
        let mut word: String = w.chars().take(64).collect();
        if word.len() < w.len() {
            word.push('…');
        }
        return Err(ParseError::UnknownWord { suggestions, word });
    }
    let mut p = Parser::new(toks, vocab);
    p.mission()?;
    p.finish()
}

/// What a plain step does to its chain's object.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Work {
    Find,
    Fetch,
    /// Carry to a location (look for and pick up first unless held).
    Carry(usize),
    /// Put away (clean): look for, pick up, place — no separate navigate.
    Stow(usize),
}

/// The end of a chain of steps: what the next step depends on.
#[derive(Debug, Clone, PartialEq)]
struct End {
    /// Steps the next step of the chain depends on; `deps[0]` is the
    /// chain's own last step when it is carrying.
    deps: Vec<usize>,
    /// Object the chain's robot carries.
    held: Option<usize>,
    /// Location the chain's robot is at, when known.
    at: Option<usize>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Count {
    The,
    Indef,
    N(u64),
    All,
    Both,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Pronoun {
    It,
    Them,
    Both,
}

/// An object phrase, read but not yet resolved.
#[derive(Debug, Clone, PartialEq)]
struct Selector {
    start: usize,
    end: usize,
    pronoun: Option<Pronoun>,
    count: Count,
    farthest: bool,
    superlative: bool,
    near_to: Option<usize>,
    adjs: Vec<String>,
    kind: Option<String>,
    id: Option<usize>,
    /// `(preposition, locations, index of the preposition's word)`.
    filters: Vec<(String, Vec<usize>, usize)>,
    /// "the other one": not the objects named last, and of their kind.
    other: bool,
    /// "the book next to the bottle": an object within
    /// [`NEIGHBOUR_M`] of this one, nearest first.
    next_to: Option<usize>,
    /// "the cup that isn't in the kitchen": places it is not at.
    not_at: Vec<Vec<usize>>,
    /// "all the cups except the red one": objects left out.
    except: Vec<usize>,
}

/// How near an object is to another to be "next to" it, in metres.
pub const NEIGHBOUR_M: f32 = 2.0;

struct Parser<'a> {
    v: &'a Vocabulary,
    toks: &'a [String],
    pos: usize,
    clause_start: usize,
    steps: Vec<Step>,
    ends: Vec<End>,
    last_objects: Vec<usize>,
    last_doors: Vec<usize>,
    last_location: Option<usize>,
    urgent: bool,
    template: Option<&'static Template>,
    template_steps: BTreeSet<usize>,
    /// The verb of the last plain clause, for "… and then the book".
    last_verb: Option<&'a str>,
    /// The position `skip` last left the cursor at (nothing to skip there).
    skipped_to: Option<usize>,
    /// Each word's lexicon classes as bits (`lexicon::mask_of`).
    masks: Vec<u128>,
}

/// The classes the cursor skips word by word.
const FILLER_BITS: u128 = lexicon::bit(Class::Fillers)
    | lexicon::bit(Class::UrgentWords)
    | lexicon::bit(Class::MannerWords);

/// Words that start a command to the fleet rather than a mission.
const CONTROL_WORDS: &Words = &Words(Class::ControlWords);

/// Verbs that carry over to a following clause without one ("… and
/// then the book", "… and then the table").
const ELLIPTIC_VERBS: &Words = &Words(Class::EllipticVerbs);

/// Prepositions of motion an elliptic clause takes after its carried-over verb.
const MOTION_PREPS: &Words = &Words(Class::MotionPreps);
/// Manner phrases ("at full speed"): skipped like fillers.
const MANNER_PHRASES: &Phrases = &Phrases(Class::MannerPhrases);
/// Cautions about people ("watch out for"), skipped with the people named.
const CAUTION_PHRASES: &Phrases = &Phrases(Class::CautionPhrases);
/// People and animals (the constitution's living words).
const LIVING: &Words = &Words(Class::Living);

fn dedup(v: Vec<usize>) -> Vec<usize> {
    let mut seen = BTreeSet::new();
    v.into_iter().filter(|x| seen.insert(*x)).collect()
}

fn capability_of(action: Action) -> Capability {
    match action {
        Action::PickUp | Action::Place | Action::Open | Action::Close => {
            Capability::ObjectManipulation
        }
        Action::Navigate | Action::LookFor | Action::Inspect | Action::Charge | Action::Return => {
            Capability::Mobility
        }
    }
}

mod clauses;
mod cursor;
mod dag;
mod objects;
mod places;
#[cfg(test)]
mod tests;
