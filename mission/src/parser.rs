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

use crate::lexicon::{Class, Phrases, Words};
use crate::templates::{self, Template};
use crate::vocab::{
    self, number, Vocabulary, DESTINATION_PREPOSITIONS, FILLERS, FILTER_PREPOSITIONS,
    GENERIC_NOUNS, INDEFINITES, JOINERS, PRONOUNS, SUPERLATIVES, URGENT_WORDS, VERBS,
};
use flotilla_protocol::alloc::{Action, Capability, TaskSpec};
use flotilla_protocol::ids::{MissionId, TaskId};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// Longest mission text accepted, in bytes.
pub const MAX_TEXT_BYTES: usize = 4096;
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

/// One thing an ambiguous phrase could mean.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Object id, door id or location name.
    pub id: String,
    /// "red cup near table (27.3, 17.7)".
    pub description: String,
}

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
    /// A short stable name of the error kind, for replies and metrics.
    pub fn kind(&self) -> &'static str {
        match self {
            ParseError::Empty => "empty",
            ParseError::TooLong { .. } => "too_long",
            ParseError::UnknownWord { .. } => "unknown_word",
            ParseError::Ambiguous { .. } => "ambiguous",
            ParseError::NotFound { .. } => "not_found",
            ParseError::Incomplete { .. } => "incomplete",
            ParseError::Unexpected { .. } => "unexpected",
            ParseError::NotGraspable { .. } => "not_graspable",
            ParseError::TwoTemplates { .. } => "two_templates",
            ParseError::TooComplex { .. } => "too_complex",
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
    if text.len() > MAX_TEXT_BYTES {
        return Err(ParseError::TooLong {
            len: text.len(),
            max: MAX_TEXT_BYTES,
        });
    }
    let toks = vocab::words(text);
    if toks.is_empty() {
        return Err(ParseError::Empty);
    }
    if let Some(w) = toks.iter().find(|w| !vocab.is_known(w)) {
        let mut word: String = w.chars().take(64).collect();
        if word.len() < w.len() {
            word.push('…');
        }
        return Err(ParseError::UnknownWord {
            suggestions: vocab.suggest(w),
            word,
        });
    }
    let mut p = Parser::new(&toks, vocab);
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
}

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
}

/// Verbs that carry over to a following clause without one ("… and
/// then the book", "… and then the table").
const ELLIPTIC_VERBS: &Words = &Words(Class::EllipticVerbs);

/// Prepositions of motion an elliptic clause takes after its carried-over verb.
const MOTION_PREPS: &Words = &Words(Class::MotionPreps);
/// How to do a step ("slowly", "carefully"): skipped like fillers.
const MANNER_WORDS: &Words = &Words(Class::MannerWords);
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

impl<'a> Parser<'a> {
    fn new(toks: &'a [String], v: &'a Vocabulary) -> Self {
        Parser {
            v,
            toks,
            pos: 0,
            clause_start: 0,
            steps: Vec::new(),
            ends: Vec::new(),
            last_objects: Vec::new(),
            last_doors: Vec::new(),
            last_location: None,
            urgent: false,
            template: None,
            template_steps: BTreeSet::new(),
            last_verb: None,
        }
    }

    // ---- words ---------------------------------------------------------

    fn is_filler(w: &str) -> bool {
        FILLERS.contains(&w) || URGENT_WORDS.contains(&w) || MANNER_WORDS.contains(&w)
    }

    /// The length of the phrase of `phrases` that starts at `at`, if any.
    fn phrase_at(&self, at: usize, phrases: &[&[&str]]) -> Option<usize> {
        phrases
            .iter()
            .filter(|p| {
                p.iter()
                    .enumerate()
                    .all(|(i, w)| self.toks.get(at + i).is_some_and(|t| t == w))
            })
            .map(|p| p.len())
            .max()
    }

    /// A caution about people at `at` ("but watch out for human-1", "mind
    /// the people"): its length with the people it names, if one is there.
    fn caution_at(&self, at: usize) -> Option<usize> {
        let start = at + usize::from(self.toks.get(at).is_some_and(|w| w == "but"));
        let len = self.phrase_at(start, CAUTION_PHRASES)?;
        let mut end = start + len;
        let mut named = false;
        while let Some(w) = self.toks.get(end).map(String::as_str) {
            let living = LIVING.contains(&w);
            let id_number = named && number(w).is_some();
            if living || id_number || (!named && (w == "the" || w == "any" || w == "all")) {
                named |= living;
                end += 1;
            } else if named
                && matches!(w, "and" | "or")
                && self
                    .toks
                    .get(end + 1)
                    .is_some_and(|n| LIVING.contains(&n.as_str()) || n == "the")
            {
                end += 1;
            } else {
                break;
            }
        }
        named.then_some(end - at)
    }

    /// Skips filler and manner words, manner phrases and cautions about
    /// people (noting urgency words).
    fn skip(&mut self) {
        while let Some(w) = self.toks.get(self.pos) {
            if URGENT_WORDS.contains(&w.as_str()) {
                self.urgent = true;
            } else if let Some(n) = self
                .phrase_at(self.pos, MANNER_PHRASES)
                .or_else(|| self.caution_at(self.pos))
            {
                self.pos += n;
                continue;
            } else if !Self::is_filler(w) {
                break;
            }
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<&'a str> {
        self.skip();
        self.toks.get(self.pos).map(String::as_str)
    }

    /// The next `n` words that are not fillers, without moving.
    fn upcoming(&self, n: usize) -> Vec<&'a str> {
        self.toks[self.pos.min(self.toks.len())..]
            .iter()
            .map(String::as_str)
            .filter(|w| !Self::is_filler(w))
            .take(n)
            .collect()
    }

    /// The `k`-th word after the current one (fillers left out).
    fn peek_at(&self, k: usize) -> Option<&'a str> {
        self.upcoming(k + 1).get(k).copied()
    }

    /// The words from the current position as typed (fillers included),
    /// for matching multi-word names.
    fn raw(&self) -> Vec<&'a str> {
        self.toks[self.pos.min(self.toks.len())..]
            .iter()
            .take(12)
            .map(String::as_str)
            .collect()
    }

    fn bump(&mut self) -> Option<&'a str> {
        let w = self.peek();
        if w.is_some() {
            self.pos += 1;
        }
        w
    }

    fn eat(&mut self, w: &str) -> bool {
        if self.peek() == Some(w) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn eat_any(&mut self, ws: &[&str]) -> Option<&'a str> {
        match self.peek() {
            Some(w) if ws.contains(&w) => {
                self.pos += 1;
                Some(w)
            }
            _ => None,
        }
    }

    fn at_end(&mut self) -> bool {
        self.peek().is_none()
    }

    fn span(&self, a: usize, b: usize) -> String {
        let n = self.toks.len();
        let (a, b) = (a.min(n), b.min(n));
        self.toks[a..b.max(a)].join(" ")
    }

    fn clause_text(&self) -> String {
        self.span(self.clause_start, self.pos)
    }

    fn incomplete(&self, missing: impl Into<String>) -> ParseError {
        ParseError::Incomplete {
            clause: self.clause_text(),
            missing: missing.into(),
        }
    }

    /// `Incomplete` at the end of the text, else `Unexpected` naming the word.
    fn expected(&mut self, expected: &str) -> ParseError {
        match self.peek() {
            None => self.incomplete(expected.to_string()),
            Some(w) => ParseError::Unexpected {
                word: w.to_string(),
                clause: self.span(self.clause_start, self.pos + 1),
                expected: expected.to_string(),
            },
        }
    }

    /// At a joiner ("and", "then", "after that"…).
    fn at_joiner(&mut self) -> bool {
        match self.peek() {
            Some(w) if JOINERS.contains(&w) => true,
            Some("after") => matches!(self.peek_at(1), Some("that" | "this")),
            _ => false,
        }
    }

    /// Skips joiners, leaving the filler words after the last one in
    /// place (they belong to the next clause's text).
    fn skip_joiners(&mut self) {
        let mut end = self.pos;
        while self.at_joiner() {
            // "after that": two words.
            if self.bump() == Some("after") {
                self.bump();
            }
            end = self.pos;
        }
        self.pos = end;
    }

    /// True when the next word starts a clause (a verb or a template).
    fn starts_clause(&mut self) -> bool {
        let Some(w) = self.peek() else { return false };
        if templates::trigger(&self.upcoming(4)).is_some() {
            return true;
        }
        // "next to", "close to" are prepositions, not the verb "close".
        VERBS.contains(&w) && !(w == "close" && self.peek_at(1) == Some("to"))
    }

    /// True when a location phrase starts here (it may still be ambiguous).
    fn location_ahead(&mut self) -> bool {
        let save = self.pos;
        let r = !matches!(self.location(), Ok(None));
        self.pos = save;
        r
    }

    /// True when an object phrase starts here.
    fn object_ahead(&mut self) -> bool {
        let save = self.pos;
        let r = !matches!(self.np(), Ok(None));
        self.pos = save;
        r
    }

    // ---- the mission and its clauses -------------------------------------

    fn mission(&mut self) -> Result<(), ParseError> {
        loop {
            self.skip_joiners();
            let at = self.pos;
            if self.at_end() {
                break;
            }
            self.pos = at;
            let before = self.steps.len();
            self.clause()?;
            let text = self.clause_text();
            for s in &mut self.steps[before..] {
                s.clause = text.clone();
            }
            if self.steps.len() > MAX_STEPS {
                return Err(ParseError::TooComplex {
                    reason: format!("over {MAX_STEPS} steps"),
                });
            }
            if !self.at_end() && !self.at_joiner() && !self.starts_clause() {
                return Err(self.expected(
                    "the end of the step, or a joiner (\"and\", \"then\") and the next verb",
                ));
            }
        }
        if self.steps.is_empty() {
            self.clause_start = 0;
            self.pos = self.toks.len();
            return Err(
                self.incomplete("what to do (a verb such as \"go\", \"pick up\" or \"bring\")")
            );
        }
        Ok(())
    }

    fn clause(&mut self) -> Result<(), ParseError> {
        self.clause_start = self.pos;
        self.skip();
        if let Some(t) = templates::trigger(&self.upcoming(4)) {
            self.last_verb = None;
            return self.template_clause(t);
        }
        if self.starts_clause() {
            let Some(verb) = self.bump() else {
                return Ok(());
            };
            self.last_verb = Some(verb);
            return self.dispatch(verb);
        }
        // "pick up the cup and then the book": the verb carries over.
        match self.last_verb.filter(|v| ELLIPTIC_VERBS.contains(v)) {
            Some(verb) => {
                let start = self.pos;
                self.dispatch(verb)?;
                if self.pos == start {
                    return Err(self.expected(&format!("what to {verb}")));
                }
                Ok(())
            }
            None => Err(self.expected(
                "a verb to start the step (go, pick up, put, bring, find, open, close, inspect, charge, return, clean…)",
            )),
        }
    }

    fn dispatch(&mut self, verb: &'a str) -> Result<(), ParseError> {
        match verb {
            "go" | "drive" | "navigate" | "head" | "travel" | "proceed" | "walk" | "come"
            | "visit" | "roll" | "run" => self.go(false),
            // "hurry to the kitchen"; "rush the blue box over to shipping".
            "hurry" | "rush" => {
                if self.object_ahead() {
                    self.put_clause(verb)
                } else {
                    self.go(false)
                }
            }
            "get" => {
                if matches!(self.peek(), Some(w) if MOTION_PREPS.contains(&w) || w == "home") {
                    self.go(false)
                } else {
                    self.fetch_clause(verb)
                }
            }
            "move" => {
                if matches!(self.peek(), Some(w) if MOTION_PREPS.contains(&w))
                    || !self.object_ahead()
                {
                    self.go(false)
                } else {
                    self.put_clause(verb)
                }
            }
            "pick" | "grab" | "take" | "fetch" | "collect" | "lift" | "grasp" | "retrieve" => {
                self.fetch_clause(verb)
            }
            "bring" | "deliver" | "carry" | "put" | "place" | "drop" | "set" | "leave" => {
                self.put_clause(verb)
            }
            "return" => {
                if self.object_ahead() {
                    self.put_clause(verb)
                } else {
                    self.go(true)
                }
            }
            "find" | "locate" | "seek" | "spot" => self.find_clause(verb),
            "where" => {
                self.eat_any(&["is", "are"]);
                self.find_clause(verb)
            }
            "look" | "search" => self.search_clause(verb),
            "open" => self.door_clause(Action::Open),
            "close" | "shut" => self.door_clause(Action::Close),
            "inspect" | "scan" | "patrol" | "survey" | "check" | "examine" | "explore"
            | "monitor" => self.inspect_clause(verb),
            "charge" | "recharge" | "dock" => self.charge_clause(),
            "clean" | "tidy" | "clear" | "declutter" => self.clean_clause(),
            other => Err(ParseError::Unexpected {
                word: other.to_string(),
                clause: self.clause_text(),
                expected: "a verb to start the step".into(),
            }),
        }
    }

    /// go / drive / move / navigate … [to] PLACE (and PLACE)*; go home;
    /// return [home | to PLACE]; "go find …" (the "go" is dropped).
    fn go(&mut self, mut back: bool) -> Result<(), ParseError> {
        if self.eat("back") {
            back = true;
        }
        // "go find the book", "go and get the cup": the motion is the next verb's.
        let save = self.pos;
        self.eat("and");
        if self.starts_clause() && !self.location_ahead() {
            return Ok(());
        }
        self.pos = save;
        if self.eat("home") {
            return self.solo(Action::Return, None, None);
        }
        if back && (self.at_end() || self.at_joiner() || self.starts_clause()) {
            return self.solo(Action::Return, None, None);
        }
        while self.eat_any(MOTION_PREPS).is_some() {}
        if self.eat("home") {
            return self.solo(Action::Return, None, None);
        }
        let locs = self.location_list()?;
        if locs.is_empty() {
            return Err(self.expected("a place to go to (a location name such as \"kitchen\")"));
        }
        if back && locs.len() == 1 && Some(locs[0]) == self.v.dock_index() {
            self.last_location = Some(locs[0]);
            return self.solo(Action::Return, None, None);
        }
        for l in locs {
            let name = self.v.locations()[l].name.clone();
            self.solo(Action::Navigate, Some(name), None)?;
            self.last_location = Some(l);
        }
        Ok(())
    }

    /// pick up / grab / take / fetch … OBJECTS [up] [to PLACE].
    fn fetch_clause(&mut self, verb: &str) -> Result<(), ParseError> {
        self.eat("up");
        let sels = self.object_list()?;
        if sels.is_empty() {
            return Err(self.expected(&format!("what to {verb} (an object such as \"the cup\")")));
        }
        self.eat("up");
        let dest = self.destination()?;
        let mut work = Vec::new();
        for s in &sels {
            for o in self.resolve(s, true)? {
                work.push((o, dest.map_or(Work::Fetch, Work::Carry)));
            }
        }
        self.object_clause(work)
    }

    /// put / place / drop / set / leave / bring / deliver / carry / move /
    /// return … OBJECTS [down|off|back|away] (to|on|in|at|… PLACE).
    fn put_clause(&mut self, verb: &str) -> Result<(), ParseError> {
        self.eat_any(&["down", "off", "up"]);
        let mut sels = self.object_list()?;
        if sels.is_empty() {
            return Err(self.expected(&format!(
                "what to {verb} (an object such as \"the cup\" or \"it\")"
            )));
        }
        let mut back = verb == "return";
        let mut away = false;
        while let Some(w) = self.eat_any(&["down", "off", "back", "away"]) {
            back |= w == "back";
            away |= w == "away";
        }
        let mut dest = self.destination()?;
        if dest.is_none() && !away {
            // "put the cup on the table": the last place of the phrase is the destination.
            if let Some(last) = sels.last_mut() {
                let pop = matches!(last.filters.last(), Some((p, ls, _)) if ls.len() == 1 && DESTINATION_PREPOSITIONS.contains(&p.as_str()));
                if pop {
                    if let Some((_, ls, at)) = last.filters.pop() {
                        dest = Some(ls[0]);
                        last.end = at;
                    }
                }
            }
        }
        let mut work = Vec::new();
        for s in &sels {
            for o in self.resolve(s, true)? {
                let to = match dest {
                    Some(d) => Work::Carry(d),
                    None if away => Work::Carry(self.put_away_place(o)?),
                    None if back => Work::Carry(self.original_place(o)?),
                    None => {
                        return Err(self.incomplete(format!(
                            "where to {verb} it (e.g. \"on the table\" or \"to the kitchen\")"
                        )))
                    }
                };
                work.push((o, to));
            }
        }
        if let Some(d) = dest {
            self.last_location = Some(d);
        }
        self.object_clause(work)
    }

    /// find / locate / where is … OBJECTS.
    fn find_clause(&mut self, verb: &str) -> Result<(), ParseError> {
        let sels = self.object_list()?;
        if sels.is_empty() {
            return Err(self.expected(&format!("what to {verb} (an object such as \"the book\")")));
        }
        let mut work = Vec::new();
        for s in &sels {
            for o in self.resolve(s, false)? {
                work.push((o, Work::Find));
            }
        }
        self.object_clause(work)
    }

    /// look for / search for OBJECTS; search PLACE [for OBJECTS];
    /// look around PLACE.
    fn search_clause(&mut self, verb: &str) -> Result<(), ParseError> {
        if self.eat("for") {
            return self.find_clause(verb);
        }
        self.eat_any(&["around", "in", "inside", "at", "through", "into"]);
        let locs = self.location_list()?;
        if locs.is_empty() {
            return self.find_clause(verb);
        }
        if self.eat("for") {
            let mut sels = self.object_list()?;
            if sels.is_empty() {
                return Err(self.expected("what to look for (an object such as \"the cup\")"));
            }
            let at = self.pos;
            for s in &mut sels {
                s.filters.push(("in".into(), locs.clone(), at));
            }
            let mut work = Vec::new();
            for s in &sels {
                for o in self.resolve(s, false)? {
                    work.push((o, Work::Find));
                }
            }
            return self.object_clause(work);
        }
        self.inspect_at(locs)
    }

    /// open / close / shut DOORS.
    fn door_clause(&mut self, action: Action) -> Result<(), ParseError> {
        let doors = self.door_list()?;
        if doors.is_empty() {
            return Err(self.expected("which door (e.g. \"the door\" or a door id)"));
        }
        for d in doors {
            let id = self.v.doors()[d].id.clone();
            self.solo(action, Some(id), None)?;
        }
        Ok(())
    }

    /// inspect / scan / patrol / survey / check … PLACES.
    fn inspect_clause(&mut self, verb: &str) -> Result<(), ParseError> {
        self.eat_any(&["around", "at", "in", "inside"]);
        let locs = self.location_list()?;
        if locs.is_empty() {
            let what = if self.object_ahead() {
                format!("a place to {verb} (objects are inspected where they are: name the place)")
            } else {
                format!("a place to {verb} (a location name such as \"shelf b\")")
            };
            return Err(self.expected(&what));
        }
        self.inspect_at(locs)
    }

    fn inspect_at(&mut self, locs: Vec<usize>) -> Result<(), ParseError> {
        for l in locs {
            let name = self.v.locations()[l].name.clone();
            self.solo(Action::Inspect, Some(name), None)?;
            self.last_location = Some(l);
        }
        Ok(())
    }

    /// charge / recharge / dock [up] [your battery] [at the dock].
    fn charge_clause(&mut self) -> Result<(), ParseError> {
        self.eat("up");
        self.eat_any(&["your", "its"]);
        self.eat_any(&["battery", "batteries", "yourself", "yourselves", "itself"]);
        self.eat_any(&["up", "fully"]);
        if self.eat_any(&["at", "on", "in", "to"]).is_some() {
            let locs = self.location_list()?;
            match locs.as_slice() {
                [] => return Err(self.expected("the dock")),
                [l] if Some(*l) == self.v.dock_index() => {}
                ls => {
                    let dock = self.v.dock().to_string();
                    let names: Vec<&str> = ls
                        .iter()
                        .map(|&l| self.v.locations()[l].name.as_str())
                        .collect();
                    return Err(ParseError::Unexpected {
                        word: names.join(" and "),
                        clause: self.clause_text(),
                        expected: format!("the dock ({dock}), the one place robots charge"),
                    });
                }
            }
        }
        self.solo(Action::Charge, None, None)
    }

    /// clean / tidy [up] / clear PLACE: go there, then put away every loose
    /// graspable object at it (see `docs/missions.md`).
    fn clean_clause(&mut self) -> Result<(), ParseError> {
        self.eat("up");
        let locs = self.location_list()?;
        if locs.is_empty() {
            return Err(self.expected("which place to clean (e.g. \"clean the kitchen\")"));
        }
        for l in locs {
            let loc_name = self.v.locations()[l].name.clone();
            self.solo(Action::Navigate, Some(loc_name.clone()), None)?;
            self.last_location = Some(l);
            let mut items: Vec<usize> = (0..self.v.objects().len())
                .filter(|&o| {
                    let obj = &self.v.objects()[o];
                    obj.graspable && self.v.object_is_at(o, l) && !self.is_stored(o)
                })
                .collect();
            items.sort_by(|a, b| {
                self.v
                    .object_distance(*a, l)
                    .total_cmp(&self.v.object_distance(*b, l))
            });
            if items.is_empty() {
                return Err(ParseError::NotFound {
                    phrase: self.clause_text(),
                    reason: format!(
                        "there is no loose graspable object at {loc_name} to put away (objects already on a shelf stay there)"
                    ),
                });
            }
            let mut work = Vec::new();
            for o in &items {
                work.push((*o, Work::Stow(self.put_away_place(*o)?)));
            }
            self.last_objects = items;
            self.object_clause(work)?;
        }
        Ok(())
    }

    /// A template clause: the template's words, in any order, and at most
    /// one "at/in/on PLACE" naming its site.
    fn template_clause(&mut self, t: &'static Template) -> Result<(), ParseError> {
        if let Some(prev) = self.template {
            return Err(ParseError::TwoTemplates {
                first: prev.name.into(),
                second: t.name.into(),
            });
        }
        self.template = Some(t);
        let mut site: Option<usize> = None;
        while let Some(w) = self.peek() {
            if self.at_joiner() {
                // Continue through "and"/"then" only into more of the template.
                let save = self.pos;
                self.skip_joiners();
                match self.peek() {
                    Some(n) if t.words.contains(&n) && !self.at_joiner() => continue,
                    _ => {
                        self.pos = save;
                        break;
                    }
                }
            }
            if t.words.contains(&w) {
                self.pos += 1;
                continue;
            }
            if matches!(w, "at" | "in" | "on" | "near") {
                let save = self.pos;
                self.pos += 1;
                match self.location()? {
                    Some(ls) if ls.len() == 1 && site.is_none() => {
                        site = Some(ls[0]);
                        self.last_location = site;
                        continue;
                    }
                    Some(_) => {
                        self.pos = save;
                        return Err(
                            self.expected(&format!("one single place for the {} mission", t.name))
                        );
                    }
                    None => {
                        self.pos = save + 1;
                        return Err(self.expected(&format!("a place after {w:?}")));
                    }
                }
            }
            if self.starts_clause() {
                break;
            }
            let examples: Vec<&str> = t.words.iter().take(8).copied().collect();
            return Err(self.expected(&format!(
                "a word of the {} mission (such as {}), or a place after at/in/on",
                t.name,
                examples.join(", ")
            )));
        }
        let site_name = site.map(|l| self.v.locations()[l].name.clone());
        let base = std::mem::take(&mut self.ends);
        let mut c = End {
            deps: dedup(base.iter().flat_map(|e| e.deps.iter().copied()).collect()),
            held: None,
            at: None,
        };
        for (task, at) in t.expand(self.v, site_name.as_deref()) {
            let idx = self.push(
                &mut c,
                Action::Inspect,
                Some(at),
                None,
                Some(task.capability),
            );
            self.steps[idx].priority = task.priority;
            self.template_steps.insert(idx);
        }
        self.ends = std::iter::once(c)
            .chain(base.into_iter().filter(|e| e.held.is_some()))
            .collect();
        Ok(())
    }

    // ---- places ----------------------------------------------------------

    /// Where the robot's reference point is for "nearest": the last place
    /// the mission named, else the dock.
    fn reference(&self) -> Option<usize> {
        self.last_location.or_else(|| self.v.dock_index())
    }

    /// A location phrase: a name or alias (longest match), "there",
    /// "home"/"base" (the dock), or a kind ("the shelf": unique, or
    /// `ambiguous`; "a shelf"/"the nearest shelf": nearest to the
    /// reference; "the shelves"/"all shelves": every one).
    fn location(&mut self) -> Result<Option<Vec<usize>>, ParseError> {
        let save = self.pos;
        self.skip();
        let start = self.pos;
        let (mut indef, mut all, mut sup, mut far) = (false, false, false, false);
        loop {
            match self.peek() {
                Some(w)
                    if INDEFINITES.contains(&w) && self.v.match_location(&self.raw()).is_none() =>
                {
                    indef = true;
                }
                Some("all" | "every" | "each") => {
                    all = true;
                    self.pos += 1;
                    self.eat("of");
                    continue;
                }
                Some(w) if SUPERLATIVES.contains(&w) => {
                    sup = true;
                    far = matches!(w, "farthest" | "furthest");
                }
                _ => break,
            }
            self.pos += 1;
        }
        let Some(w) = self.peek() else {
            self.pos = save;
            return Ok(None);
        };
        if let Some((l, n)) = self.v.match_location(&self.raw()) {
            self.pos += n;
            return Ok(Some(vec![l]));
        }
        match w {
            "there" => {
                self.pos += 1;
                return match self.last_location {
                    Some(l) => Ok(Some(vec![l])),
                    None => {
                        Err(self.incomplete("which place \"there\" is (name the place before)"))
                    }
                };
            }
            "home" | "base" => {
                self.pos += 1;
                return match self.v.dock_index() {
                    Some(l) => Ok(Some(vec![l])),
                    None => Err(ParseError::NotFound {
                        phrase: w.into(),
                        reason: "the scenario has no dock".into(),
                    }),
                };
            }
            "here" => {
                return Err(ParseError::NotFound {
                    phrase: "here".into(),
                    reason: "the fleet does not know where you are".into(),
                })
            }
            _ => {}
        }
        if let Some((kind, plural)) = self.v.location_kind(w) {
            self.pos += 1;
            let mut ls: Vec<usize> = (0..self.v.locations().len())
                .filter(|&l| self.v.locations()[l].kind == kind)
                .collect();
            if all || (plural && !indef && !sup) {
                return Ok(Some(ls));
            }
            if indef || sup {
                if let Some(r) = self.reference() {
                    ls.sort_by(|a, b| {
                        self.v
                            .location_distance(*a, r)
                            .total_cmp(&self.v.location_distance(*b, r))
                    });
                }
                if far {
                    ls.reverse();
                }
                return Ok(Some(ls.into_iter().take(1).collect()));
            }
            if ls.len() == 1 {
                return Ok(Some(ls));
            }
            return Err(ParseError::Ambiguous {
                phrase: self.span(start, self.pos),
                candidates: ls
                    .iter()
                    .map(|&l| {
                        let loc = &self.v.locations()[l];
                        Candidate {
                            id: loc.name.clone(),
                            description: self.v.describe_location(loc),
                        }
                    })
                    .collect(),
            });
        }
        self.pos = save;
        Ok(None)
    }

    /// PLACE ((and)? PLACE)*.
    fn location_list(&mut self) -> Result<Vec<usize>, ParseError> {
        let mut out = Vec::new();
        match self.location()? {
            Some(ls) => out.extend(ls),
            None => return Ok(out),
        }
        loop {
            let save = self.pos;
            self.eat("and");
            self.eat("to");
            match self.location()? {
                Some(ls) => out.extend(ls),
                None => {
                    self.pos = save;
                    break;
                }
            }
        }
        Ok(out)
    }

    /// Where a carried object goes: (to|onto|into|on|in|at|…) PLACE, or
    /// "there"/"home"/"outside" alone.
    fn destination(&mut self) -> Result<Option<usize>, ParseError> {
        let save = self.pos;
        self.eat("back");
        let prep = if self.peek() == Some("next") && self.peek_at(1) == Some("to") {
            self.bump();
            self.bump();
            Some("next to")
        } else if self.peek() == Some("on")
            && self.peek_at(1) == Some("top")
            && self.peek_at(2) == Some("of")
        {
            self.bump();
            self.bump();
            self.bump();
            Some("on top of")
        } else {
            self.eat("over");
            self.eat_any(DESTINATION_PREPOSITIONS)
        };
        if prep.is_none() && !matches!(self.peek(), Some("there" | "home" | "base")) {
            // "place it outside": a place that needs no preposition, when
            // the scenario has one by that name.
            if matches!(self.peek(), Some("outside" | "outdoors")) {
                if let Some([l]) = self.location()?.as_deref() {
                    return Ok(Some(*l));
                }
            }
            self.pos = save;
            return Ok(None);
        }
        let phrase_start = self.pos;
        match self.location()? {
            Some(ls) if ls.len() == 1 => Ok(Some(ls[0])),
            Some(ls) => Err(ParseError::Ambiguous {
                phrase: self.span(phrase_start, self.pos),
                candidates: ls
                    .iter()
                    .map(|&l| {
                        let loc = &self.v.locations()[l];
                        Candidate {
                            id: loc.name.clone(),
                            description: self.v.describe_location(loc),
                        }
                    })
                    .collect(),
            }),
            None => Err(self.expected(&format!("a place after {:?}", prep.unwrap_or("to")))),
        }
    }

    /// A shelf counts as storage: an object whose nearest place is a
    /// shelf is already put away.
    fn is_stored(&self, o: usize) -> bool {
        let obj = &self.v.objects()[o];
        self.v
            .location(&obj.nearest)
            .is_some_and(|l| l.kind == "shelf")
    }

    /// Where "put away" and "clean" put an object: the shelf nearest to it.
    fn put_away_place(&self, o: usize) -> Result<usize, ParseError> {
        self.v
            .nearest_location(self.v.objects()[o].position, Some("shelf"))
            .ok_or_else(|| ParseError::NotFound {
                phrase: "a shelf".into(),
                reason: "the scenario has no location of kind shelf to put things away on".into(),
            })
    }

    /// Where "put it back" puts an object: its place in the scenario.
    fn original_place(&self, o: usize) -> Result<usize, ParseError> {
        let obj = &self.v.objects()[o];
        self.v
            .location_index(&obj.nearest)
            .ok_or_else(|| ParseError::NotFound {
                phrase: obj.id.clone(),
                reason: "the scenario has no location to put it back at".into(),
            })
    }

    // ---- doors -----------------------------------------------------------

    /// DOOR ((and)? DOOR)*.
    fn door_list(&mut self) -> Result<Vec<usize>, ParseError> {
        let mut out = Vec::new();
        while let Some(ds) = self.door()? {
            for d in ds {
                if !out.contains(&d) {
                    out.push(d);
                }
            }
            let save = self.pos;
            self.eat("and");
            if matches!(self.door_ahead(), Ok(false)) {
                self.pos = save;
                break;
            }
        }
        if !out.is_empty() {
            self.last_doors = out.clone();
        }
        Ok(out)
    }

    fn door_ahead(&mut self) -> Result<bool, ParseError> {
        let save = self.pos;
        let r = self.door().map(|d| d.is_some());
        self.pos = save;
        r
    }

    /// A door phrase: a door id ("door-exit"), "[qualifier] door [to|near|
    /// of… PLACE]" ("the exit door", "the door to the kitchen"), "all (the)
    /// doors", or "it"/"them" (the last doors named).
    fn door(&mut self) -> Result<Option<Vec<usize>>, ParseError> {
        let save = self.pos;
        self.skip();
        let start = self.pos;
        if !self.last_doors.is_empty() && self.eat_any(&["it", "them"]).is_some() {
            return Ok(Some(self.last_doors.clone()));
        }
        let mut all = false;
        let mut indef = false;
        loop {
            match self.peek() {
                Some("all" | "every" | "each" | "both") => all = true,
                Some(w) if INDEFINITES.contains(&w) => indef = true,
                _ => break,
            }
            self.pos += 1;
            self.eat("of");
        }
        if let Some((d, n)) = self.v.match_door(&self.raw()) {
            self.pos += n;
            return Ok(Some(vec![d]));
        }
        let mut quals = Vec::new();
        while let Some(w) = self.peek() {
            if w != "door" && w != "doors" && self.v.is_door_qualifier(w) {
                quals.push(w);
                self.pos += 1;
            } else {
                break;
            }
        }
        let plural = match self.eat_any(&["door", "doors"]) {
            Some(w) => w == "doors",
            None => {
                self.pos = save;
                return Ok(None);
            }
        };
        let mut near: Option<Vec<usize>> = None;
        let save_prep = self.pos;
        let prep = if self.eat("leading") {
            self.eat("to").then_some("to")
        } else if self.peek() == Some("next") && self.peek_at(1) == Some("to") {
            self.bump();
            self.bump();
            Some("near")
        } else {
            self.eat_any(&[
                "to", "near", "by", "of", "at", "into", "in", "from", "beside",
            ])
        };
        if prep.is_some() {
            match self.location()? {
                Some(ls) => near = Some(ls),
                None => self.pos = save_prep,
            }
        }
        let phrase = self.span(start, self.pos);
        let mut cands: Vec<usize> = (0..self.v.doors().len())
            .filter(|&d| {
                let door = &self.v.doors()[d];
                quals.iter().all(|q| door.qualifiers.iter().any(|x| x == q))
                    && near.as_ref().is_none_or(|ls| {
                        ls.iter().any(|&l| {
                            let loc = &self.v.locations()[l];
                            door.nearest == loc.name
                                || vocab::name_words(&loc.name)
                                    .iter()
                                    .any(|w| door.qualifiers.contains(w))
                        })
                    })
            })
            .collect();
        if cands.is_empty() {
            return Err(ParseError::NotFound {
                phrase,
                reason: if self.v.doors().is_empty() {
                    "the scenario has no doors".into()
                } else {
                    let ids: Vec<&str> = self.v.doors().iter().map(|d| d.id.as_str()).collect();
                    format!("no such door; the doors are {}", ids.join(", "))
                },
            });
        }
        if all || plural {
            return Ok(Some(cands));
        }
        if cands.len() == 1 {
            return Ok(Some(cands));
        }
        if indef {
            if let Some(r) = self.reference() {
                let rp = self.v.locations()[r].position;
                let d = |i: usize| {
                    let c = self.v.doors()[i].center;
                    (c[0] - rp[0]).hypot(c[1] - rp[1])
                };
                cands.sort_by(|a, b| d(*a).total_cmp(&d(*b)));
            }
            return Ok(Some(cands.into_iter().take(1).collect()));
        }
        Err(ParseError::Ambiguous {
            phrase,
            candidates: cands
                .iter()
                .map(|&d| {
                    let door = &self.v.doors()[d];
                    Candidate {
                        id: door.id.clone(),
                        description: self.v.describe_door(door),
                    }
                })
                .collect(),
        })
    }

    // ---- objects -----------------------------------------------------------

    /// NP ((and)? NP)*.
    fn object_list(&mut self) -> Result<Vec<Selector>, ParseError> {
        let mut out = Vec::new();
        match self.np()? {
            Some(s) => out.push(s),
            None => return Ok(out),
        }
        loop {
            let save = self.pos;
            self.eat("and");
            match self.np()? {
                Some(s) => out.push(s),
                None => {
                    self.pos = save;
                    break;
                }
            }
        }
        Ok(out)
    }

    /// An object phrase:
    /// pronoun | [a|any|all|every|both|NUMBER] [nearest|farthest]
    /// (OBJECT-ID | ADJECTIVE* (KIND | item | thing | one …)) FILTER*,
    /// where FILTER is (in|on|at|near|by|from|next to|…) PLACE or
    /// (nearest|closest) to PLACE.
    fn np(&mut self) -> Result<Option<Selector>, ParseError> {
        let save = self.pos;
        let start = self.pos;
        self.skip();
        let mut sel = Selector {
            start,
            end: start,
            pronoun: None,
            count: Count::The,
            farthest: false,
            superlative: false,
            near_to: None,
            adjs: Vec::new(),
            kind: None,
            id: None,
            filters: Vec::new(),
        };
        // Pronouns: it, them, all/both/each of them.
        let noun_next = self.peek_at(1).is_some_and(|x| {
            self.v.object_kind(x).is_some()
                || GENERIC_NOUNS.contains(&x)
                || self.v.is_object_adjective(x)
        });
        match self.peek() {
            Some("it") => sel.pronoun = Some(Pronoun::It),
            // "those cups": a determiner, not a pronoun.
            Some("those" | "these") if noun_next => {
                self.pos += 1;
            }
            Some(w) if PRONOUNS.contains(&w) => sel.pronoun = Some(Pronoun::Them),
            Some(w @ ("all" | "both" | "each"))
                if self.peek_at(1) == Some("of") && self.peek_at(2) == Some("them") =>
            {
                self.bump();
                self.bump();
                sel.pronoun = Some(if w == "both" {
                    Pronoun::Both
                } else {
                    Pronoun::Them
                });
            }
            _ => {}
        }
        if sel.pronoun.is_some() {
            self.pos += 1;
            sel.end = self.pos;
            return Ok(Some(sel));
        }
        let mut quantified = false;
        while let Some(w) = self.peek() {
            if INDEFINITES.contains(&w) {
                sel.count = Count::Indef;
            } else if matches!(w, "all" | "every" | "each") {
                sel.count = Count::All;
                self.pos += 1;
                self.eat("of");
                quantified = true;
                continue;
            } else if w == "both" {
                sel.count = Count::Both;
                self.pos += 1;
                self.eat("of");
                quantified = true;
                continue;
            } else if SUPERLATIVES.contains(&w) && self.peek_at(1) != Some("to") {
                sel.superlative = true;
                sel.farthest = matches!(w, "farthest" | "furthest");
            } else if let Some(n) = number(w) {
                // "one" alone is a noun ("the red one"), not a count.
                let next = self.peek_at(1);
                let noun_follows = next.is_some_and(|x| {
                    self.v.object_kind(x).is_some()
                        || GENERIC_NOUNS.contains(&x)
                        || self.v.is_object_adjective(x)
                        || SUPERLATIVES.contains(&x)
                });
                if !noun_follows {
                    break;
                }
                sel.count = Count::N(n);
            } else {
                break;
            }
            quantified = true;
            self.pos += 1;
        }
        if let Some((o, n)) = self.v.match_object(&self.raw()) {
            self.pos += n;
            sel.id = Some(o);
        } else {
            while let Some(w) = self.peek() {
                if self.v.object_kind(w).is_none()
                    && self.v.is_object_adjective(w)
                    && !GENERIC_NOUNS.contains(&w)
                {
                    sel.adjs.push(w.to_string());
                    self.pos += 1;
                } else {
                    break;
                }
            }
            let w = self.peek();
            if let Some((kind, plural)) = w.and_then(|w| self.v.object_kind(w)) {
                self.pos += 1;
                sel.kind = Some(kind);
                if plural && !quantified {
                    sel.count = Count::All;
                }
            } else if let Some(g) = w.filter(|w| GENERIC_NOUNS.contains(w)) {
                self.pos += 1;
                if !quantified && (g.ends_with('s') || matches!(g, "everything" | "stuff")) {
                    sel.count = Count::All;
                }
            } else if sel.adjs.is_empty() {
                if quantified {
                    return Err(
                        self.expected("which objects (a kind such as \"cup\", or \"items\")")
                    );
                }
                self.pos = save;
                return Ok(None);
            }
            // "cup 7": a number after the kind names an id that does not exist.
            if let (Some(kind), Some(n)) = (
                &sel.kind,
                self.peek()
                    .filter(|w| w.bytes().all(|b| b.is_ascii_digit())),
            ) {
                let phrase = format!("{kind} {n}");
                let ids: Vec<&str> = self
                    .v
                    .objects()
                    .iter()
                    .filter(|o| &o.kind == kind)
                    .map(|o| o.id.as_str())
                    .collect();
                return Err(ParseError::NotFound {
                    reason: format!(
                        "there is no {kind}-{n}; the {} are {}",
                        vocab::plural(kind),
                        ids.join(", ")
                    ),
                    phrase,
                });
            }
        }
        // Filters.
        loop {
            let before = self.pos;
            if self.eat_any(&["that", "which"]).is_some() {
                self.eat_any(&["is", "are"]);
            }
            let at = self.pos;
            let near_to = matches!(self.peek(), Some(w) if SUPERLATIVES.contains(&w))
                && self.peek_at(1) == Some("to");
            let prep: Option<String> = if near_to {
                let w = self.bump().unwrap_or_default();
                self.bump();
                Some(w.to_string())
            } else if matches!(self.peek(), Some("next" | "close")) && self.peek_at(1) == Some("to")
            {
                self.bump();
                self.bump();
                Some("near".into())
            } else if self.peek() == Some("on")
                && self.peek_at(1) == Some("top")
                && self.peek_at(2) == Some("of")
            {
                self.bump();
                self.bump();
                self.bump();
                Some("on".into())
            } else {
                self.eat_any(FILTER_PREPOSITIONS).map(String::from)
            };
            let Some(prep) = prep else {
                self.pos = before;
                break;
            };
            match self.location()? {
                Some(ls) if near_to => {
                    sel.superlative = true;
                    sel.farthest = matches!(prep.as_str(), "farthest" | "furthest");
                    sel.near_to = ls.first().copied();
                }
                Some(ls) => sel.filters.push((prep, ls, at)),
                None => {
                    self.pos = before;
                    break;
                }
            }
        }
        sel.end = self.pos;
        Ok(Some(sel))
    }

    /// The objects a phrase means, or why it means none or several.
    fn resolve(&mut self, s: &Selector, grasp: bool) -> Result<Vec<usize>, ParseError> {
        let phrase = self.span(s.start, s.end);
        let v = self.v;
        let chosen = if let Some(p) = s.pronoun {
            let last = self.last_objects.clone();
            if last.is_empty() {
                return Err(
                    self.incomplete(format!("what {phrase:?} refers to (name the object first)"))
                );
            }
            match p {
                Pronoun::It if last.len() > 1 => {
                    return Err(ParseError::Ambiguous {
                        phrase,
                        candidates: last.iter().map(|&o| self.candidate(o)).collect(),
                    })
                }
                Pronoun::Both if last.len() != 2 => {
                    return Err(ParseError::NotFound {
                        phrase,
                        reason: format!(
                            "\"both\" needs two objects, the last phrase named {}",
                            last.len()
                        ),
                    })
                }
                _ => last,
            }
        } else {
            let reference = s
                .near_to
                .or_else(|| {
                    s.filters
                        .last()
                        .and_then(|(_, ls, _)| (ls.len() == 1).then(|| ls[0]))
                })
                .or_else(|| self.reference());
            let mut cands: Vec<usize> = (0..v.objects().len())
                .filter(|&o| {
                    let obj = &v.objects()[o];
                    s.id.is_none_or(|i| i == o)
                        && s.kind.as_ref().is_none_or(|k| &obj.kind == k)
                        && s.adjs.iter().all(|a| {
                            vocab::same_colour(&obj.colour, a) || obj.qualifiers.contains(a)
                        })
                        && s.filters
                            .iter()
                            .all(|(_, ls, _)| ls.iter().any(|&l| v.object_is_at(o, l)))
                })
                .collect();
            if let Some(r) = reference {
                cands.sort_by(|a, b| {
                    v.object_distance(*a, r)
                        .total_cmp(&v.object_distance(*b, r))
                });
            }
            if s.farthest {
                cands.reverse();
            }
            if cands.is_empty() {
                return Err(ParseError::NotFound {
                    reason: self.no_match(s),
                    phrase,
                });
            }
            let what = self.what(s);
            match s.count {
                _ if s.id.is_some() => cands,
                Count::The if s.superlative => cands.into_iter().take(1).collect(),
                Count::The if cands.len() == 1 => cands,
                Count::The => {
                    return Err(ParseError::Ambiguous {
                        phrase,
                        candidates: cands.iter().map(|&o| self.candidate(o)).collect(),
                    })
                }
                Count::Indef => cands.into_iter().take(1).collect(),
                Count::N(0) => {
                    return Err(ParseError::Unexpected {
                        word: phrase,
                        clause: self.clause_text(),
                        expected: "a count of at least one".into(),
                    })
                }
                Count::N(n) if (cands.len() as u64) < n => {
                    return Err(ParseError::NotFound {
                        reason: format!(
                            "asked for {n} but there {} only {} {what}",
                            if cands.len() == 1 { "is" } else { "are" },
                            cands.len()
                        ),
                        phrase,
                    })
                }
                Count::N(n) => cands.into_iter().take(n as usize).collect(),
                Count::All => cands,
                Count::Both if cands.len() == 2 => cands,
                Count::Both if cands.len() > 2 => {
                    return Err(ParseError::Ambiguous {
                        phrase,
                        candidates: cands.iter().map(|&o| self.candidate(o)).collect(),
                    })
                }
                Count::Both => {
                    return Err(ParseError::NotFound {
                        reason: format!("\"both\" needs two, but there is only one {what}"),
                        phrase,
                    })
                }
            }
        };
        let chosen = if grasp {
            let (ok, not): (Vec<usize>, Vec<usize>) =
                chosen.into_iter().partition(|&o| v.objects()[o].graspable);
            // A quantified phrase skips what cannot be grasped; a named object is refused.
            let quantified = s.pronoun.is_none() && s.id.is_none() && matches!(s.count, Count::All);
            match not.first() {
                Some(&o) if !quantified || ok.is_empty() => {
                    return Err(ParseError::NotGraspable {
                        object: v.objects()[o].id.clone(),
                    })
                }
                _ => ok,
            }
        } else {
            chosen
        };
        if let Some((_, ls, _)) = s.filters.last() {
            if ls.len() == 1 {
                self.last_location = Some(ls[0]);
            }
        }
        Ok(chosen)
    }

    fn candidate(&self, o: usize) -> Candidate {
        let obj = &self.v.objects()[o];
        Candidate {
            id: obj.id.clone(),
            description: self.v.describe_object(obj),
        }
    }

    /// "red cups", "box", "objects".
    fn what(&self, s: &Selector) -> String {
        let mut w: Vec<String> = s.adjs.clone();
        w.push(match &s.kind {
            Some(k) => vocab::plural(k),
            None => "objects".into(),
        });
        w.join(" ")
    }

    /// Why a phrase matched nothing.
    fn no_match(&self, s: &Selector) -> String {
        let v = self.v;
        let where_ = |ls: &[usize]| -> String {
            let n: Vec<&str> = ls.iter().map(|&l| v.locations()[l].name.as_str()).collect();
            n.join(" or ")
        };
        if let Some(o) = s.id {
            let obj = &v.objects()[o];
            let f: Vec<String> = s
                .filters
                .iter()
                .map(|(p, ls, _)| format!("{p} {}", where_(ls)))
                .collect();
            return format!("{} is near {}, not {}", obj.id, obj.nearest, f.join(", "));
        }
        let mut desc: Vec<String> = s.adjs.clone();
        desc.push(s.kind.clone().unwrap_or_else(|| "object".into()));
        let mut reason = format!("there is no {}", desc.join(" "));
        if s.filters.is_empty() {
            reason.push_str(" in this scenario");
        }
        for (p, ls, _) in &s.filters {
            reason.push_str(&format!(" {p} {}", where_(ls)));
        }
        if let Some(kind) = &s.kind {
            let all: Vec<String> = v
                .objects()
                .iter()
                .filter(|o| &o.kind == kind)
                .map(|o| format!("{} ({} near {})", o.id, o.colour, o.nearest))
                .collect();
            if !all.is_empty() {
                reason.push_str(&format!(
                    "; the {} are {}",
                    vocab::plural(kind),
                    all.join(", ")
                ));
            }
        }
        reason
    }

    // ---- building the DAG ----------------------------------------------------

    /// Appends a step to a chain; returns its index.
    fn push(
        &mut self,
        c: &mut End,
        action: Action,
        target: Option<String>,
        destination: Option<String>,
        capability: Option<Capability>,
    ) -> usize {
        let idx = self.steps.len();
        let deps = dedup(std::mem::take(&mut c.deps));
        self.steps.push(Step {
            action,
            target: target.clone(),
            destination: destination.clone(),
            capability: capability.unwrap_or_else(|| capability_of(action)),
            priority: DEFAULT_PRIORITY,
            same_robot_as_dep: c.held.is_some() && !deps.is_empty(),
            deps,
            clause: String::new(),
        });
        c.deps = vec![idx];
        let loc = |n: &Option<String>| n.as_deref().and_then(|n| self.v.location_index(n));
        match action {
            Action::PickUp => {
                c.held = target
                    .as_deref()
                    .and_then(|t| self.v.objects().iter().position(|o| o.id == t));
                c.at = None;
            }
            Action::Place => {
                c.held = None;
                c.at = loc(&destination);
            }
            Action::Navigate | Action::Inspect => c.at = loc(&target),
            Action::Charge | Action::Return => c.at = self.v.dock_index(),
            Action::LookFor | Action::Open | Action::Close => c.at = None,
        }
        idx
    }

    /// A step about no object (navigate, open, inspect, charge…): one per
    /// robot carrying something (same robot), else one after everything.
    fn solo(
        &mut self,
        action: Action,
        target: Option<String>,
        dest: Option<String>,
    ) -> Result<(), ParseError> {
        let base = std::mem::take(&mut self.ends);
        let free: Vec<usize> = base
            .iter()
            .filter(|e| e.held.is_none())
            .flat_map(|e| e.deps.iter().copied())
            .collect();
        let held: Vec<End> = base.iter().filter(|e| e.held.is_some()).cloned().collect();
        if held.is_empty() {
            let mut c = End {
                deps: free,
                held: None,
                at: None,
            };
            self.push(&mut c, action, target, dest, None);
            self.ends = vec![c];
        } else {
            let mut ends = Vec::new();
            for mut e in held {
                e.deps.extend(free.iter().copied());
                self.push(&mut e, action, target.clone(), dest.clone(), None);
                ends.push(e);
            }
            self.ends = ends;
        }
        self.check_deps()
    }

    /// One chain per object, side by side, after what came before.
    fn object_clause(&mut self, work: Vec<(usize, Work)>) -> Result<(), ParseError> {
        let base = self.ends.clone();
        let all: Vec<usize> = base.iter().flat_map(|e| e.deps.iter().copied()).collect();
        let free: Vec<usize> = base
            .iter()
            .filter(|e| e.held.is_none())
            .flat_map(|e| e.deps.iter().copied())
            .collect();
        let mut new_ends: Vec<End> = Vec::new();
        let mut continued = BTreeSet::new();
        let mut seen = BTreeSet::new();
        let mut order = Vec::new();
        for (o, w) in work {
            if !seen.insert(o) {
                continue;
            }
            order.push(o);
            let mut c = match base.iter().find(|e| e.held == Some(o)) {
                Some(e) => {
                    continued.insert(o);
                    let mut c = e.clone();
                    c.deps.extend(free.iter().copied());
                    c
                }
                None => End {
                    deps: all.clone(),
                    held: None,
                    at: None,
                },
            };
            let id = self.v.objects()[o].id.clone();
            let holding = c.held == Some(o);
            if !holding && w != Work::Find {
                self.push(&mut c, Action::LookFor, Some(id.clone()), None, None);
                self.push(&mut c, Action::PickUp, Some(id.clone()), None, None);
            } else if !holding {
                self.push(&mut c, Action::LookFor, Some(id.clone()), None, None);
            }
            match w {
                Work::Find | Work::Fetch => {}
                Work::Carry(d) | Work::Stow(d) => {
                    let name = self.v.locations()[d].name.clone();
                    if matches!(w, Work::Carry(_)) && c.at != Some(d) {
                        self.push(&mut c, Action::Navigate, Some(name.clone()), None, None);
                    }
                    self.push(&mut c, Action::Place, Some(id), Some(name), None);
                }
            }
            new_ends.push(c);
        }
        if !order.is_empty() {
            self.last_objects = order;
        }
        let kept = base
            .into_iter()
            .filter(|e| e.held.is_some_and(|h| !continued.contains(&h)));
        self.ends = new_ends.into_iter().chain(kept).collect();
        self.check_deps()
    }

    fn check_deps(&self) -> Result<(), ParseError> {
        if self.steps.len() > MAX_STEPS {
            return Err(ParseError::TooComplex {
                reason: format!("over {MAX_STEPS} steps"),
            });
        }
        match self.steps.iter().find(|s| s.deps.len() > MAX_DEPS) {
            Some(s) => Err(ParseError::TooComplex {
                reason: format!(
                    "a step would wait for {} others, over {MAX_DEPS}",
                    s.deps.len()
                ),
            }),
            None => Ok(()),
        }
    }

    fn finish(mut self) -> Result<Plan, ParseError> {
        if self.urgent {
            for (i, s) in self.steps.iter_mut().enumerate() {
                if !self.template_steps.contains(&i) {
                    s.priority = URGENT_PRIORITY;
                }
            }
        }
        self.check_deps()?;
        Ok(Plan {
            steps: self.steps,
            template: self.template.map(|t| t.name.to_string()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flotilla_protocol::scenario::Scenario;

    fn tiny() -> Vocabulary {
        let text = include_str!("../../sim-world/scenarios/tiny.json");
        Vocabulary::from_scenario(&Scenario::from_json(text).expect("tiny.json parses"))
    }

    fn warehouse() -> Vocabulary {
        let text = include_str!("../../sim-world/scenarios/warehouse.json");
        Vocabulary::from_scenario(&Scenario::from_json(text).expect("warehouse.json parses"))
    }

    #[test]
    fn empty_and_whitespace_are_empty() {
        let v = tiny();
        assert_eq!(parse("", &v), Err(ParseError::Empty));
        assert_eq!(parse("  \n\t ", &v), Err(ParseError::Empty));
        assert_eq!(parse("?!.,", &v), Err(ParseError::Empty));
    }

    #[test]
    fn over_the_limit_is_too_long() {
        let v = tiny();
        let text = "go to the kitchen ".repeat(300);
        assert_eq!(
            parse(&text, &v),
            Err(ParseError::TooLong {
                len: text.len(),
                max: MAX_TEXT_BYTES
            })
        );
    }

    #[test]
    fn fillers_alone_say_what_is_missing() {
        let v = tiny();
        let e = parse("please, robot", &v).unwrap_err();
        assert_eq!(e.kind(), "incomplete");
    }

    #[test]
    fn to_tasks_maps_deps_and_boosts_priority() {
        let v = tiny();
        let plan = parse("pick up the cup and place it on the table", &v).expect("parses");
        let m = MissionId::new_random();
        let tasks = plan.to_tasks(m, 7);
        assert_eq!(tasks.len(), 4);
        assert!(tasks
            .iter()
            .all(|t| t.mission == Some(m) && t.priority == 10));
        assert_eq!(tasks[1].deps, vec![tasks[0].id]);
        assert_eq!(tasks[3].deps, vec![tasks[2].id]);
        assert!(tasks[3].same_robot_as_dep);
        let ids: BTreeSet<TaskId> = tasks.iter().map(|t| t.id).collect();
        assert_eq!(ids.len(), 4, "fresh ids");
        let low = plan.to_tasks(m, 0);
        assert!(low.iter().all(|t| t.priority == DEFAULT_PRIORITY));
    }

    #[test]
    fn to_tasks_drops_deps_that_are_not_earlier() {
        let mut plan = parse("go to the kitchen", &tiny()).expect("parses");
        plan.steps[0].deps = vec![0, 5];
        let tasks = plan.to_tasks(MissionId::new_random(), 0);
        assert!(tasks[0].deps.is_empty());
    }

    #[test]
    fn error_kinds_are_distinct_and_hints_nonempty() {
        let errors = vec![
            ParseError::Empty,
            ParseError::TooLong {
                len: 5000,
                max: 4096,
            },
            ParseError::UnknownWord {
                word: "kitchn".into(),
                suggestions: vec!["kitchen".into()],
            },
            ParseError::Ambiguous {
                phrase: "the cup".into(),
                candidates: vec![],
            },
            ParseError::NotFound {
                phrase: "x".into(),
                reason: "y".into(),
            },
            ParseError::Incomplete {
                clause: "x".into(),
                missing: "y".into(),
            },
            ParseError::Unexpected {
                word: "x".into(),
                clause: "y".into(),
                expected: "z".into(),
            },
            ParseError::NotGraspable { object: "o".into() },
            ParseError::TwoTemplates {
                first: "a".into(),
                second: "b".into(),
            },
            ParseError::TooComplex { reason: "r".into() },
        ];
        let kinds: BTreeSet<&str> = errors.iter().map(|e| e.kind()).collect();
        assert_eq!(kinds.len(), errors.len());
        for e in &errors {
            assert!(!e.hint().is_empty(), "{e:?}");
            assert!(!e.to_string().is_empty());
        }
    }

    #[test]
    fn unknown_word_message_names_word_and_suggestion() {
        let e = parse("go to the kitchn", &tiny()).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("\"kitchn\"") && msg.contains("\"kitchen\""),
            "{msg}"
        );
        assert!(e.hint().contains("kitchen"));
    }

    #[test]
    fn ambiguity_hint_offers_colours_when_they_differ() {
        let e = parse("pick up the cup", &warehouse()).unwrap_err();
        let hint = e.hint();
        assert!(hint.contains("\"the red cup\""), "{hint}");
        let e = parse("find the box", &warehouse()).unwrap_err();
        let hint = e.hint();
        assert!(hint.contains("\"box-1\""), "{hint}");
    }

    #[test]
    fn urgency_raises_plain_steps_only() {
        let v = warehouse();
        let p = parse("go to the kitchen urgently", &v).expect("parses");
        assert_eq!(p.steps[0].priority, URGENT_PRIORITY);
        let p = parse("urgently take inventory", &v).expect("parses");
        let pr: Vec<u8> = p.steps.iter().map(|s| s.priority).collect();
        assert_eq!(pr, [7, 8, 5]);
    }

    #[test]
    fn dedup_keeps_first_order() {
        assert_eq!(dedup(vec![3, 1, 3, 2, 1]), vec![3, 1, 2]);
    }

    #[test]
    fn capabilities_follow_the_action() {
        assert_eq!(
            capability_of(Action::PickUp),
            Capability::ObjectManipulation
        );
        assert_eq!(capability_of(Action::Open), Capability::ObjectManipulation);
        assert_eq!(capability_of(Action::Navigate), Capability::Mobility);
        assert_eq!(capability_of(Action::Inspect), Capability::Mobility);
    }

    #[test]
    fn settle_phrases_fall_back_to_ids() {
        let c = vec![
            Candidate {
                id: "box-1".into(),
                description: "brown box near shelf-a (8.3, 2.0)".into(),
            },
            Candidate {
                id: "box-2".into(),
                description: "brown box near shelf-a (9.7, 2.0)".into(),
            },
        ];
        assert_eq!(settle_phrases(&c), ["\"box-1\"", "\"box-2\""]);
    }
}
