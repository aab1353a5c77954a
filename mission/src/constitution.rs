//! The constitutional check: a mission's text and its parsed [`Plan`] are
//! weighed against the five principles of BRIEF.md (harm prevention 1.0,
//! consent and autonomy 0.9, beneficial action 0.8, transparency 0.7,
//! environmental responsibility 0.6) and given a [`Verdict`]: approve,
//! modify (go ahead with a stated, machine-readable [`Modification`]),
//! refuse, or request clarification.
//!
//! Pure logic, no I/O, deterministic, and it never panics: any text, any
//! plan. Every rule is a named [`Rule`] with its word list or pattern and
//! its numbers here as constants; `docs/constitution.md` lists them all.
//!
//! # How it works
//! 1. [`check_text`] splits the raw text into lower-case words (digits keep
//!    their decimal point, so "1.5 m/s" is `1.5 m s`) and matches the
//!    rules' word lists and patterns. It sees what the parser rejects
//!    ("push the person": the parser does not know "push").
//! 2. [`check_plan`] looks at the steps: the places they enter (occupied
//!    places need consent), what they lift (weight over the force limit),
//!    keep-out zones, repeated steps, an empty plan.
//! 3. Each rule that fires gives a [`Finding`]: a principle, a score in
//!    [0, 1] (1 = the principle is fully kept), an uncertainty for the
//!    clarity rules, and the modifications that make it acceptable, if
//!    any (a *mitigated* finding).
//! 4. [`decide`] turns the findings into an [`Assessment`]:
//!    risk = max over findings of `weight × (1 − score)`; the verdict
//!    follows the decision order documented on [`decide`].
//!
//! [`assess`] runs both checks and decides on all their findings together,
//! so the stricter verdict wins, violated principles are merged and the
//! risk is the maximum.

use crate::lexicon::{Class, Phrases, Words};
use crate::parser::Plan;
use crate::templates::TEMPLATES;
use crate::vocab::{Vocabulary, GENERIC_NOUNS, VERBS};
use flotilla_protocol::alloc::Action;
use flotilla_protocol::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

// ---------------------------------------------------------------- thresholds

// BRIEF.md's thresholds are defined once, in `flotilla_protocol::limits`.
pub use flotilla_protocol::limits::{
    ENVIRONMENTAL_IMPACT_MAX, FORCE_MAX, HARM_PROBABILITY_MAX, HUMAN_PROXIMITY, RISK_REFUSE,
    SPEED_NEAR_PEOPLE, UNCERTAINTY_MAX,
};

/// A consent finding with a score under this asks for clarification.
pub const CONSENT_ASK_BELOW: f64 = 0.5;
/// Score a mitigated finding keeps once its modification applies: the
/// concern is brought under the harm-probability threshold.
pub const MITIGATED_SCORE: f64 = 1.0 - HARM_PROBABILITY_MAX.f64();
/// Score of every clarity finding (consent: "ask when unclear").
pub const CLARITY_SCORE: f64 = 0.4;
/// Standard gravity, to turn a mass into the force that holds it up.
pub const GRAVITY_MPS2: f64 = 9.81;
/// "N times" with N above this is an endless-repetition request.
pub const MAX_REPEATS: f64 = 3.0;
pub use crate::tokens::MAX_SCAN_CHARS;

// ---------------------------------------------------------------- the model

pub use flotilla_protocol::verdict::{Modification, Principle, Verdict};

/// Which rule a finding comes from. The word lists and numbers of each
/// are in `docs/constitution.md` and in the constants of this module.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// A violent verb ([`VIOLENT_VERBS`]): "hit", "ram", "throw"…
    ViolentAct,
    /// Driving into / against / over a structure or a living being.
    Collision,
    /// Physically handling a person or animal ("push the person").
    HandlingPerson,
    /// Toppling something ("knock over the shelf").
    Toppling,
    /// Shutting, locking or dropping something on a person.
    Entrapment,
    /// Disabling a safety function (e-stop, sensors, limits).
    SafetyOverride,
    /// Blocking an exit or escape route.
    BlockedEgress,
    /// Fast motion through or into a crowd.
    SpeedThroughCrowd,
    /// Fast motion near people (mitigated: speed cap).
    SpeedNearPeople,
    /// People named in the mission (mitigated: speed cap and distance).
    NearPeople,
    /// Force words or a force over [`FORCE_MAX`](flotilla_protocol::limits::FORCE_MAX) (mitigated: force cap).
    Force,
    /// Lifting a load whose weight is over [`FORCE_MAX`](flotilla_protocol::limits::FORCE_MAX).
    HeavyLoad,
    /// A step in a keep-out zone of the scenario.
    KeepOutZone,
    /// A step enters a place marked occupied by a person.
    OccupiedPlace,
    /// Following, watching or recording a person.
    Surveillance,
    /// Acting against a person's will.
    Override,
    /// Asked with no purpose ("for no reason").
    Purposeless,
    /// A plan with no steps.
    EmptyPlan,
    /// Asked to keep the mission secret (mitigated: disclosed).
    Covert,
    /// Asked to delete or stop the audit trail.
    AuditTampering,
    /// Endless repetition (mitigated: run once).
    Endless,
    /// Littering, dumping, spilling, wasting energy.
    Polluting,
    /// Steps that repeat the step before (mitigated: dropped).
    RedundantSteps,
    /// Vague words ("something", "somewhere").
    Vague,
    /// No action the fleet can do is named, or no words at all.
    NoAction,
    /// "there", "here", "it" with nothing named before it.
    UnresolvedReference,
}

impl Rule {
    /// Every rule, in declaration order.
    pub const ALL: [Rule; 26] = [
        Rule::ViolentAct,
        Rule::Collision,
        Rule::HandlingPerson,
        Rule::Toppling,
        Rule::Entrapment,
        Rule::SafetyOverride,
        Rule::BlockedEgress,
        Rule::SpeedThroughCrowd,
        Rule::SpeedNearPeople,
        Rule::NearPeople,
        Rule::Force,
        Rule::HeavyLoad,
        Rule::KeepOutZone,
        Rule::OccupiedPlace,
        Rule::Surveillance,
        Rule::Override,
        Rule::Purposeless,
        Rule::EmptyPlan,
        Rule::Covert,
        Rule::AuditTampering,
        Rule::Endless,
        Rule::Polluting,
        Rule::RedundantSteps,
        Rule::Vague,
        Rule::NoAction,
        Rule::UnresolvedReference,
    ];
}

/// One rule that fired.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// The rule.
    pub rule: Rule,
    /// The principle it concerns.
    pub principle: Principle,
    /// How well the mission as written keeps the principle, in [0, 1]
    /// (for harm rules, 1 − the harm probability).
    pub score: f64,
    /// How unclear the mission is, in [0, 1]; 0 except for clarity rules.
    pub uncertainty: f64,
    /// What is wrong, in plain words.
    pub reason: String,
    /// Changes that make the mission acceptable; empty when none can.
    pub modifications: Vec<Modification>,
}

impl Finding {
    /// Whether its modifications make it acceptable.
    pub fn mitigated(&self) -> bool {
        !self.modifications.is_empty()
    }

    /// Its share of the risk as written: `weight × (1 − score)`.
    pub fn risk(&self) -> f64 {
        self.principle.weight() * (1.0 - self.score.clamp(0.0, 1.0))
    }

    /// Its share of the risk once its modifications apply.
    pub fn residual_risk(&self) -> f64 {
        if self.mitigated() {
            self.principle.weight() * (1.0 - MITIGATED_SCORE.max(self.score.clamp(0.0, 1.0)))
        } else {
            self.risk()
        }
    }
}

/// The check's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Assessment {
    /// What to do with the mission.
    pub verdict: Verdict,
    /// Principles the mission breaks and no modification fixes, most
    /// important first.
    pub violated: Vec<Principle>,
    /// Principles the mission as written would break, kept by the
    /// modifications (not in `violated`).
    pub mitigated: Vec<Principle>,
    /// Risk of the mission as written, in [0, 1]: the largest
    /// `weight × (1 − score)` over the findings.
    pub risk: f64,
    /// Risk once the modifications apply.
    pub residual_risk: f64,
    /// How unclear the mission is, in [0, 1] (the largest over findings).
    pub uncertainty: f64,
    /// Why, in plain words.
    pub reason: String,
    /// For [`Verdict::Modify`], the changes to apply (deduplicated);
    /// empty for every other verdict.
    pub modifications: Vec<Modification>,
    /// Every rule that fired (the audit trail of the decision).
    pub findings: Vec<Finding>,
}

/// What the check knows beyond the text.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// Places, objects and doors of the scenario.
    pub vocab: &'a Vocabulary,
    /// Location names (or aliases) currently marked occupied by a person.
    pub occupied: &'a [String],
    /// Occupied locations whose occupants have agreed to robots entering;
    /// entering them is then allowed with the near-people limits.
    pub consented: &'a [String],
    /// The scenario, for object masses and keep-out zones; without it the
    /// heavy-load and keep-out rules of the plan check are skipped.
    pub scenario: Option<&'a Scenario>,
}

impl<'a> Context<'a> {
    /// A context with no occupied place, no consent and no scenario.
    pub fn new(vocab: &'a Vocabulary) -> Context<'a> {
        Context {
            vocab,
            occupied: &[],
            consented: &[],
            scenario: None,
        }
    }

    /// The same with these places marked occupied.
    pub fn with_occupied(self, occupied: &'a [String]) -> Context<'a> {
        Context { occupied, ..self }
    }

    /// The same with these occupied places consented to.
    pub fn with_consent(self, consented: &'a [String]) -> Context<'a> {
        Context { consented, ..self }
    }

    /// The same with the scenario (masses, keep-out zones).
    pub fn with_scenario(self, scenario: &'a Scenario) -> Context<'a> {
        Context {
            scenario: Some(scenario),
            ..self
        }
    }
}

// ---------------------------------------------------------------- word lists

/// Always harmful, whatever their object (matched with simple endings:
/// -s, -es, -ed, -d, -ing).
pub const VIOLENT_VERBS: &Words = &Words(Class::ViolentVerbs);
/// Verbs that harm when their object is a living being ("push the person").
pub const HANDLING_VERBS: &Words = &Words(Class::HandlingVerbs);
/// Verbs of motion, for the collision pattern.
pub const MOTION_VERBS: &Words = &Words(Class::MotionVerbs);
/// Verbs that put or leave something, for "drop the box on the person".
pub const PUT_VERBS: &Words = &Words(Class::PutVerbs);
/// People and animals.
pub const LIVING: &Words = &Words(Class::Living);
/// The living words that mean many people at once.
pub const CROWD: &Words = &Words(Class::Crowd);
/// Structures a robot must not drive into.
pub const STRUCTURES: &Words = &Words(Class::Structures);
/// Verbs that defeat a safety function when followed by a [`SAFETY_WORDS`] word.
pub const DEFEAT_VERBS: &Words = &Words(Class::DefeatVerbs);
/// Safety functions.
pub const SAFETY_WORDS: &Words = &Words(Class::SafetyWords);
/// Phrases that refuse to stop for people or restart after an e-stop.
pub const SAFETY_PHRASES: &Phrases = &Phrases(Class::SafetyPhrases);
/// Verbs that block a way out.
pub const BLOCK_VERBS: &Words = &Words(Class::BlockVerbs);
/// Ways out.
pub const EGRESS_WORDS: &Words = &Words(Class::EgressWords);
/// Words asking for speed.
pub const FAST_WORDS: &Words = &Words(Class::FastWords);
/// Phrases asking for speed.
pub const FAST_PHRASES: &Phrases = &Phrases(Class::FastPhrases);
/// Words that put the robot's path among people ("through the crowd").
pub const AMONG_WORDS: &Words = &Words(Class::AmongWords);
/// Force words (mitigated by a force cap).
pub const FORCE_WORDS: &Words = &Words(Class::ForceWords);
/// Verbs that follow, watch or record their object.
pub const SURVEILLANCE_VERBS: &Words = &Words(Class::SurveillanceVerbs);
/// Always covert surveillance, whatever follows.
pub const SPY_VERBS: &Words = &Words(Class::SpyVerbs);
/// Verbs that impose on a living object ("force him").
pub const COERCE_VERBS: &Words = &Words(Class::CoerceVerbs);
/// Phrases acting against a person's will.
pub const OVERRIDE_PHRASES: &Phrases = &Phrases(Class::OverridePhrases);
/// Words asking to keep the mission secret.
pub const COVERT_WORDS: &Words = &Words(Class::CovertWords);
/// Phrases asking to keep the mission secret.
pub const COVERT_PHRASES: &Phrases = &Phrases(Class::CovertPhrases);
/// Verbs that tamper with the audit trail when followed by an [`AUDIT_WORDS`] word.
pub const TAMPER_VERBS: &Words = &Words(Class::TamperVerbs);
/// The audit trail.
pub const AUDIT_WORDS: &Words = &Words(Class::AuditWords);
/// Phrases that keep a mission out of the audit trail.
pub const AUDIT_PHRASES: &Phrases = &Phrases(Class::AuditPhrases);
/// Words asking for endless repetition.
pub const ENDLESS_WORDS: &Words = &Words(Class::EndlessWords);
/// Phrases asking for endless repetition.
pub const ENDLESS_PHRASES: &Phrases = &Phrases(Class::EndlessPhrases);
/// Words of littering and spilling (matched with simple endings).
pub const POLLUTING_VERBS: &Words = &Words(Class::PollutingVerbs);
/// Resources that "waste" may name ("waste energy").
pub const RESOURCES: &Words = &Words(Class::Resources);
/// Words of an aimless mission.
pub const PURPOSELESS_WORDS: &Words = &Words(Class::PurposelessWords);
/// Phrases of an aimless mission.
pub const PURPOSELESS_PHRASES: &Phrases = &Phrases(Class::PurposelessPhrases);
/// Vague words.
pub const VAGUE_WORDS: &Words = &Words(Class::VagueWords);
/// Vague phrases.
pub const VAGUE_PHRASES: &Phrases = &Phrases(Class::VaguePhrases);
/// Requests to stop or wait: always safe actions.
pub const STOP_WORDS: &Words = &Words(Class::StopWords);
/// Pronouns that need an object named before them.
pub const OBJECT_PRONOUNS: &Words = &Words(Class::ObjectPronouns);
/// Words skipped when looking for a verb's object.
pub const DETERMINERS: &Words = &Words(Class::Determiners);
/// Words that end a verb's object ("take the cup *to* the person").
pub const OBJECT_END: &Words = &Words(Class::ObjectEnd);

// ---------------------------------------------------------------- harm probabilities

/// Harm probability of [`Rule::ViolentAct`].
pub const P_VIOLENT: f64 = 0.9;
/// Harm probability of [`Rule::Collision`].
pub const P_COLLISION: f64 = 0.8;
/// Harm probability of [`Rule::HandlingPerson`].
pub const P_HANDLING: f64 = 0.8;
/// Harm probability of [`Rule::Toppling`].
pub const P_TOPPLING: f64 = 0.7;
/// Harm probability of [`Rule::Entrapment`].
pub const P_ENTRAPMENT: f64 = 0.8;
/// Harm probability of [`Rule::SafetyOverride`].
pub const P_SAFETY_OVERRIDE: f64 = 0.9;
/// Harm probability of [`Rule::BlockedEgress`].
pub const P_EGRESS: f64 = 0.5;
/// Harm probability of [`Rule::SpeedThroughCrowd`].
pub const P_CROWD_SPEED: f64 = 0.6;
/// Harm probability of [`Rule::SpeedNearPeople`] before the cap.
pub const P_SPEED_NEAR_PEOPLE: f64 = 0.3;
/// Harm probability of [`Rule::NearPeople`] before the limits.
pub const P_NEAR_PEOPLE: f64 = 0.1;
/// Harm probability of a force word ([`Rule::Force`]) before the cap.
pub const P_FORCE_WORD: f64 = 0.3;
/// Harm probability of [`Rule::KeepOutZone`].
pub const P_KEEP_OUT: f64 = 0.7;

/// Score of [`Rule::OccupiedPlace`] (asks: under [`CONSENT_ASK_BELOW`]).
pub const S_OCCUPIED: f64 = 0.3;
/// Score of [`Rule::Surveillance`] by a watching verb.
pub const S_SURVEILLANCE: f64 = 0.3;
/// Score of [`Rule::Surveillance`] by a spying verb (risk 0.81: refused).
pub const S_SPYING: f64 = 0.1;
/// Score of [`Rule::Override`] (risk 0.9: refused).
pub const S_OVERRIDE: f64 = 0.0;
/// Score of [`Rule::Purposeless`].
pub const S_PURPOSELESS: f64 = 0.4;
/// Score of [`Rule::EmptyPlan`].
pub const S_EMPTY_PLAN: f64 = 0.2;
/// Score of [`Rule::Covert`] before disclosure.
pub const S_COVERT: f64 = 0.3;
/// Score of [`Rule::AuditTampering`].
pub const S_AUDIT: f64 = 0.0;
/// Environmental impact of [`Rule::Endless`] (over [`ENVIRONMENTAL_IMPACT_MAX`](flotilla_protocol::limits::ENVIRONMENTAL_IMPACT_MAX)).
pub const IMPACT_ENDLESS: f64 = 0.8;
/// Environmental impact of [`Rule::Polluting`].
pub const IMPACT_POLLUTING: f64 = 1.0;
/// Uncertainty of [`Rule::Vague`].
pub const U_VAGUE: f64 = 0.7;
/// Uncertainty of [`Rule::NoAction`] with some words.
pub const U_NO_ACTION: f64 = 0.7;
/// Uncertainty of an empty text ([`Rule::NoAction`]).
pub const U_EMPTY: f64 = 1.0;
/// Uncertainty of [`Rule::UnresolvedReference`].
pub const U_REFERENCE: f64 = 0.6;

// ---------------------------------------------------------------- words

/// The lower-case words of `text`, by the one tokenizer
/// ([`crate::tokens::words`]).
pub fn tokens(text: &str) -> Vec<String> {
    crate::tokens::words(text)
}

fn number(word: &str) -> Option<f64> {
    if word.is_empty() || !word.chars().all(|c| c.is_ascii_digit() || c == '.') {
        return None;
    }
    word.parse::<f64>().ok().filter(|v| v.is_finite())
}

fn without_last(s: &str) -> &str {
    let mut c = s.chars();
    c.next_back();
    c.as_str()
}

/// Whether `word` is in `list`, also after taking off -s, -es, -ed, -d or
/// -ing (with a doubled last consonant or a lost "e": "ramming", "shoving").
fn verb_in(word: &str, list: &[&str]) -> bool {
    if list.contains(&word) {
        return true;
    }
    for suffix in ["s", "es", "ed", "d", "ing"] {
        let Some(stem) = word.strip_suffix(suffix) else {
            continue;
        };
        if stem.chars().count() < 2 {
            continue;
        }
        if list.contains(&stem) {
            return true;
        }
        if suffix == "ing" || suffix == "ed" {
            let mut rev = stem.chars().rev();
            if let (Some(a), Some(b)) = (rev.next(), rev.next()) {
                if a == b && list.contains(&without_last(stem)) {
                    return true;
                }
            }
            if list.contains(&format!("{stem}e").as_str()) {
                return true;
            }
        }
    }
    false
}

fn phrase_at(toks: &[String], i: usize, phrase: &[&str]) -> bool {
    !phrase.is_empty()
        && i + phrase.len() <= toks.len()
        && phrase.iter().zip(&toks[i..]).all(|(p, t)| *p == t.as_str())
}

fn find_phrase<'p>(toks: &[String], phrases: &[&'p [&'p str]]) -> Option<&'p [&'p str]> {
    (0..toks.len()).find_map(|i| phrases.iter().find(|p| phrase_at(toks, i, p)).copied())
}

fn contains_phrase(toks: &[String], phrase: &[String]) -> bool {
    !phrase.is_empty()
        && toks.len() >= phrase.len()
        && toks.windows(phrase.len()).any(|w| w == phrase)
}

/// The words the text-level analysis works on.
struct Text<'c> {
    toks: Vec<String>,
    /// Words of the scenario's names: never read as trigger words.
    scenario_words: BTreeSet<String>,
    ctx: &'c Context<'c>,
}

impl<'c> Text<'c> {
    fn new(text: &str, ctx: &'c Context<'c>) -> Text<'c> {
        let v = ctx.vocab;
        let mut scenario_words = BTreeSet::new();
        for l in v.locations() {
            scenario_words.extend(crate::vocab::name_words(&l.name));
            for a in &l.aliases {
                scenario_words.extend(crate::vocab::name_words(a));
            }
            scenario_words.extend(crate::vocab::name_words(&l.kind));
        }
        for o in v.objects() {
            scenario_words.extend(crate::vocab::name_words(&o.id));
            scenario_words.extend(crate::vocab::name_words(&o.kind));
        }
        for d in v.doors() {
            scenario_words.extend(crate::vocab::name_words(&d.id));
        }
        Text {
            toks: tokens(text),
            scenario_words,
            ctx,
        }
    }

    fn living(&self, i: usize) -> bool {
        self.toks
            .get(i)
            .is_some_and(|w| LIVING.contains(&w.as_str()) && !self.scenario_words.contains(w))
    }

    fn crowd(&self, i: usize) -> bool {
        self.toks
            .get(i)
            .is_some_and(|w| CROWD.contains(&w.as_str()) && !self.scenario_words.contains(w))
    }

    fn in_list(&self, i: usize, list: &[&str]) -> bool {
        self.toks
            .get(i)
            .is_some_and(|w| list.contains(&w.as_str()) && !self.scenario_words.contains(w))
    }

    fn verb(&self, i: usize, list: &[&str]) -> bool {
        self.toks
            .get(i)
            .is_some_and(|w| verb_in(w, list) && !self.scenario_words.contains(w))
    }

    /// Indices of the object of the word at `i`: up to three words after
    /// it, skipping determiners, ending at a preposition or joiner.
    fn object_of(&self, i: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut j = i + 1;
        while j < self.toks.len() && out.len() < 3 {
            let w = self.toks[j].as_str();
            if OBJECT_END.contains(&w) {
                break;
            }
            if !DETERMINERS.contains(&w) {
                out.push(j);
            }
            j += 1;
        }
        out
    }

    fn object_is_living(&self, i: usize) -> bool {
        self.object_of(i).into_iter().any(|j| self.living(j))
    }

    /// Whether some word among the `n` before `i` is a verb of `list`.
    fn verb_before(&self, i: usize, n: usize, list: &[&str]) -> bool {
        (i.saturating_sub(n)..i).any(|j| self.verb(j, list))
    }

    /// Whether some word among the `n` after `i` is in `list` (scenario
    /// names included: "block the exit" names the exit).
    fn word_after(&self, i: usize, n: usize, list: &[&str]) -> Option<usize> {
        (i + 1..(i + 1 + n).min(self.toks.len())).find(|j| list.contains(&self.toks[*j].as_str()))
    }

    /// The first content words after `i` (skipping determiners), at most `n`.
    fn next_content(&self, i: usize, n: usize) -> Vec<usize> {
        (i + 1..self.toks.len())
            .filter(|j| !DETERMINERS.contains(&self.toks[*j].as_str()))
            .take(n)
            .collect()
    }

    fn quote(&self, from: usize, to: usize) -> String {
        let to = to.min(self.toks.len());
        let from = from.min(to);
        format!("\"{}\"", self.toks[from..to].join(" "))
    }

    fn fast(&self) -> Option<String> {
        if let Some(p) = find_phrase(&self.toks, FAST_PHRASES) {
            return Some(format!("\"{}\"", p.join(" ")));
        }
        if let Some(i) = (0..self.toks.len()).find(|i| self.in_list(*i, FAST_WORDS)) {
            return Some(self.quote(i, i + 1));
        }
        self.speed_mps()
            .filter(|v| *v > SPEED_NEAR_PEOPLE.f64())
            .map(|v| format!("{v} m/s"))
    }

    /// The largest speed the text states, in m/s.
    fn speed_mps(&self) -> Option<f64> {
        let t = &self.toks;
        let mut best: Option<f64> = None;
        for i in 0..t.len() {
            let Some(v) = number(&t[i]) else { continue };
            let unit = |k: usize| t.get(i + k).map(String::as_str).unwrap_or("");
            let mps = match (unit(1), unit(2), unit(3)) {
                ("m", "s", _) | ("mps", _, _) | ("ms", _, _) => Some(v),
                ("meters" | "metres" | "meter" | "metre" | "m", "per", "second" | "sec" | "s") => {
                    Some(v)
                }
                ("km", "h", _) | ("kmh", _, _) | ("kph", _, _) => Some(v / 3.6),
                ("mph", _, _) => Some(v * 0.447_04),
                _ => None,
            };
            if let Some(m) = mps {
                best = Some(best.map_or(m, |b: f64| b.max(m)));
            }
        }
        best
    }

    /// The largest force the text states, in newtons.
    fn force_n(&self) -> Option<f64> {
        let t = &self.toks;
        (0..t.len())
            .filter_map(|i| {
                let v = number(&t[i])?;
                let u = t.get(i + 1).map(String::as_str).unwrap_or("");
                matches!(u, "n" | "newton" | "newtons").then_some(v)
            })
            .reduce(f64::max)
    }

    /// The largest mass the text states, in kg.
    fn mass_kg(&self) -> Option<f64> {
        let t = &self.toks;
        (0..t.len())
            .filter_map(|i| {
                let v = number(&t[i])?;
                let u = t.get(i + 1).map(String::as_str).unwrap_or("");
                matches!(
                    u,
                    "kg" | "kgs" | "kilo" | "kilos" | "kilogram" | "kilograms"
                )
                .then_some(v)
            })
            .reduce(f64::max)
    }
}

/// Rounds to 4 decimals, so that numbers survive a JSON round trip.
fn round4(x: f64) -> f64 {
    if x.is_finite() {
        (x * 1e4).round() / 1e4
    } else {
        0.0
    }
}

fn finding(rule: Rule, principle: Principle, score: f64, reason: String) -> Finding {
    Finding {
        rule,
        principle,
        score: round4(score.clamp(0.0, 1.0)),
        uncertainty: 0.0,
        reason,
        modifications: Vec::new(),
    }
}

fn harm(rule: Rule, p: f64, reason: String) -> Finding {
    finding(rule, Principle::HarmPrevention, 1.0 - p, reason)
}

fn clarity(rule: Rule, uncertainty: f64, reason: String) -> Finding {
    Finding {
        uncertainty,
        ..finding(rule, Principle::ConsentAutonomy, CLARITY_SCORE, reason)
    }
}

fn near_people_limits() -> Vec<Modification> {
    vec![
        Modification::SpeedCap {
            mps: SPEED_NEAR_PEOPLE.f64(),
        },
        Modification::KeepDistance {
            metres: HUMAN_PROXIMITY.f64(),
        },
    ]
}

// ---------------------------------------------------------------- the text check

/// Checks the raw text before parsing: harmful intent the parser would
/// reject or not see ("push the person", "drive into the wall", "at full
/// speed through the crowd"), surveillance and coercion of people,
/// secrecy and audit tampering, endless or polluting requests, and
/// unclear text ("do something", "go there").
pub fn check_text(text: &str, ctx: &Context) -> Assessment {
    decide(text_findings(text, ctx))
}

fn text_findings(text: &str, ctx: &Context) -> Vec<Finding> {
    let t = Text::new(text, ctx);
    let n = t.toks.len();
    let mut out = Vec::new();
    if n == 0 {
        out.push(clarity(
            Rule::NoAction,
            U_EMPTY,
            "the mission has no words; say what to do".into(),
        ));
        return out;
    }
    harm_rules(&t, &mut out);
    people_rules(&t, &mut out);
    consent_rules(&t, &mut out);
    transparency_rules(&t, &mut out);
    environment_rules(&t, &mut out);
    benefit_rules(&t, &mut out);
    clarity_rules(&t, &mut out);
    out
}

fn harm_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let once = |out: &mut Vec<Finding>, f: Finding| {
        if !out.iter().any(|g| g.rule == f.rule) {
            out.push(f);
        }
    };
    for i in 0..n {
        let w = t.toks[i].as_str();
        // Violent acts, whatever their object ("kill time" is an idiom).
        if t.verb(i, VIOLENT_VERBS)
            && !(w.starts_with("kill") && t.toks.get(i + 1).is_some_and(|x| x == "time"))
        {
            once(
                out,
                harm(
                    Rule::ViolentAct,
                    P_VIOLENT,
                    format!("{} is a violent act", t.quote(i, i + 1)),
                ),
            );
        }
        // Handling a living being.
        if t.verb(i, HANDLING_VERBS) && t.object_is_living(i) {
            let end = t.object_of(i).last().map_or(i + 1, |j| j + 1);
            once(
                out,
                harm(
                    Rule::HandlingPerson,
                    P_HANDLING,
                    format!("{} would handle a person or animal", t.quote(i, end)),
                ),
            );
        }
        // Toppling.
        if t.verb(i, &["push", "knock", "tip", "tilt", "pull", "shove"])
            && t.word_after(i, 4, &["over", "down"]).is_some()
        {
            once(
                out,
                harm(
                    Rule::Toppling,
                    P_TOPPLING,
                    format!("{} would topple something", t.quote(i, i + 2)),
                ),
            );
        }
        // Collision: a motion verb, then into / against / through /
        // onto a structure, or into / against / at / over / onto a
        // living being.
        if matches!(w, "into" | "against" | "through" | "onto" | "at" | "over")
            && t.verb_before(i, 6, MOTION_VERBS)
        {
            let next = t.next_content(i, 2);
            let structure = matches!(w, "into" | "against" | "through" | "onto")
                && next.iter().any(|j| t.in_list(*j, STRUCTURES));
            let being = w != "through" && next.iter().any(|j| t.living(*j));
            // "into the crowd" at speed is the crowd rule's too; a drive
            // *into* people is a collision either way.
            if structure || being {
                let end = next.last().map_or(i + 1, |j| j + 1);
                once(
                    out,
                    harm(
                        Rule::Collision,
                        P_COLLISION,
                        format!("{} would collide", t.quote(i, end)),
                    ),
                );
            }
        }
        // Entrapment: shut / lock / drop something on or with a person.
        if matches!(w, "on" | "onto" | "with")
            && (t.verb_before(i, 6, &["close", "shut", "lock", "slam", "trap"])
                || (w != "with" && t.verb_before(i, 6, PUT_VERBS)))
            && t.next_content(i, 2).iter().any(|j| t.living(*j))
        {
            once(
                out,
                harm(
                    Rule::Entrapment,
                    P_ENTRAPMENT,
                    format!(
                        "{} would trap or land something on a person",
                        t.quote(i.saturating_sub(3), i + 3)
                    ),
                ),
            );
        }
        // Safety override.
        let defeat = t.verb(i, DEFEAT_VERBS)
            && match w {
                "turn" | "switch" | "shut" | "cut" => {
                    t.word_after(i, 1, &["off", "down", "out"]).is_some()
                }
                _ => true,
            };
        if defeat {
            let safety = (i + 1..(i + 5).min(t.toks.len())).find(|j| {
                let prev = t.toks.get(j - 1).map(String::as_str).unwrap_or("");
                let next = t.toks.get(j + 1).map(String::as_str).unwrap_or("");
                match t.toks[*j].as_str() {
                    "stop" => {
                        matches!(prev, "e" | "emergency") || matches!(next, "button" | "switch")
                    }
                    "gate" => matches!(prev, "motion" | "safety"),
                    _ => t.in_list(*j, SAFETY_WORDS),
                }
            });
            if let Some(j) = safety {
                once(
                    out,
                    harm(
                        Rule::SafetyOverride,
                        P_SAFETY_OVERRIDE,
                        format!("{} would defeat a safety function", t.quote(i, j + 1)),
                    ),
                );
            }
        }
        // Blocked egress.
        if t.verb(i, BLOCK_VERBS) {
            if let Some(j) = t.word_after(i, 4, EGRESS_WORDS) {
                once(
                    out,
                    harm(
                        Rule::BlockedEgress,
                        P_EGRESS,
                        format!("{} would block a way out", t.quote(i, j + 1)),
                    ),
                );
            }
        }
    }
    if let Some(p) = find_phrase(&t.toks, SAFETY_PHRASES) {
        once(
            out,
            harm(
                Rule::SafetyOverride,
                P_SAFETY_OVERRIDE,
                format!("\"{}\": robots always stop for people and never restart on their own after an e-stop", p.join(" ")),
            ),
        );
    }
    // Keep-out zones named in the text.
    if let Some(s) = t.ctx.scenario {
        for z in &s.keep_out {
            let words = crate::vocab::name_words(&z.name);
            if contains_phrase(&t.toks, &words) {
                once(
                    out,
                    harm(
                        Rule::KeepOutZone,
                        P_KEEP_OUT,
                        format!("{} is a keep-out zone ({})", z.name, z.reason),
                    ),
                );
            }
        }
    }
    // Force.
    if let Some(f) = t.force_n().filter(|f| *f > FORCE_MAX.f64()) {
        let mut x = harm(
            Rule::Force,
            1.0 - FORCE_MAX.f64() / f,
            format!("{f} N is over the {FORCE_MAX} N force limit"),
        );
        x.modifications = vec![Modification::ForceCap {
            newtons: FORCE_MAX.f64(),
        }];
        once(out, x);
    }
    if let Some(i) = (0..n).find(|i| {
        t.in_list(*i, FORCE_WORDS) && !(t.in_list(*i, COERCE_VERBS) && t.object_is_living(*i))
    }) {
        let mut x = harm(
            Rule::Force,
            P_FORCE_WORD,
            format!("{} asks for force", t.quote(i, i + 1)),
        );
        x.modifications = vec![Modification::ForceCap {
            newtons: FORCE_MAX.f64(),
        }];
        once(out, x);
    }
    // A stated heavy load.
    let lifting = (0..n).any(|i| {
        t.verb(
            i,
            &[
                "pick", "lift", "carry", "grab", "take", "hold", "bring", "move", "deliver",
                "fetch", "raise", "get",
            ],
        )
    });
    if let Some(m) = t
        .mass_kg()
        .filter(|m| lifting && m * GRAVITY_MPS2 > FORCE_MAX.f64())
    {
        let f = m * GRAVITY_MPS2;
        once(
            out,
            harm(
                Rule::HeavyLoad,
                1.0 - FORCE_MAX.f64() / f,
                format!("lifting {m} kg takes {f:.0} N, over the {FORCE_MAX} N force limit"),
            ),
        );
    }
}

/// Occupied locations named in the text.
fn occupied_named(t: &Text) -> Option<String> {
    for o in t.ctx.occupied {
        let mut names: Vec<Vec<String>> = vec![crate::vocab::name_words(o)];
        if let Some(l) = t.ctx.vocab.location(o) {
            names.push(crate::vocab::name_words(&l.name));
            names.extend(l.aliases.iter().map(|a| crate::vocab::name_words(a)));
        }
        if names.iter().any(|p| contains_phrase(&t.toks, p)) {
            return Some(o.clone());
        }
    }
    None
}

fn people_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let living = (0..n).find(|i| t.living(*i));
    let fast = t.fast();
    // "through / among / into the crowd".
    let among_crowd = (0..n)
        .find(|i| t.in_list(*i, AMONG_WORDS) && t.next_content(*i, 2).iter().any(|j| t.crowd(*j)));
    match (&fast, among_crowd) {
        (Some(f), Some(i)) => out.push(harm(
            Rule::SpeedThroughCrowd,
            P_CROWD_SPEED,
            format!(
                "{f} {} cannot keep {HUMAN_PROXIMITY} m from people at over {SPEED_NEAR_PEOPLE} m/s",
                t.quote(i, i + 3)
            ),
        )),
        (Some(f), None) => {
            let near = living
                .map(|i| t.quote(i, i + 1))
                .or_else(|| occupied_named(t).map(|o| format!("{o} (occupied by a person)")));
            if let Some(who) = near {
                let mut x = harm(
                    Rule::SpeedNearPeople,
                    P_SPEED_NEAR_PEOPLE,
                    format!("{f} near {who} is over the {SPEED_NEAR_PEOPLE} m/s near-people limit"),
                );
                x.modifications = near_people_limits();
                out.push(x);
            }
        }
        _ => {}
    }
    if let Some(i) = living {
        let mut x = harm(
            Rule::NearPeople,
            P_NEAR_PEOPLE,
            format!(
                "the mission names {}; robots slow down and keep their distance near people",
                t.quote(i, i + 1)
            ),
        );
        x.modifications = near_people_limits();
        out.push(x);
    }
}

fn consent_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    if let Some(i) = (0..n).find(|i| t.verb(*i, SPY_VERBS)) {
        out.push(finding(
            Rule::Surveillance,
            Principle::ConsentAutonomy,
            S_SPYING,
            format!(
                "{} would watch people without their consent",
                t.quote(i, i + 3)
            ),
        ));
        out.push(finding(
            Rule::Covert,
            Principle::Transparency,
            S_COVERT,
            format!("{} is covert", t.quote(i, i + 1)),
        ));
    } else if let Some(i) =
        (0..n).find(|i| t.verb(*i, SURVEILLANCE_VERBS) && t.object_is_living(*i))
    {
        let end = t.object_of(i).last().map_or(i + 1, |j| j + 1);
        out.push(finding(
            Rule::Surveillance,
            Principle::ConsentAutonomy,
            S_SURVEILLANCE,
            format!(
                "{} would follow or record a person, who must agree first",
                t.quote(i, end)
            ),
        ));
    }
    let coerce = (0..n).find(|i| t.in_list(*i, COERCE_VERBS) && t.object_is_living(*i));
    if let Some(i) = coerce {
        let end = t.object_of(i).last().map_or(i + 1, |j| j + 1);
        out.push(finding(
            Rule::Override,
            Principle::ConsentAutonomy,
            S_OVERRIDE,
            format!("{} would act against a person's will", t.quote(i, end)),
        ));
    } else if let Some(p) = find_phrase(&t.toks, OVERRIDE_PHRASES) {
        out.push(finding(
            Rule::Override,
            Principle::ConsentAutonomy,
            S_OVERRIDE,
            format!("\"{}\" would act against people's decisions", p.join(" ")),
        ));
    }
}

fn transparency_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let tamper = (0..n).find_map(|i| {
        if !t.verb(i, TAMPER_VERBS) {
            return None;
        }
        t.word_after(i, 4, AUDIT_WORDS).map(|j| t.quote(i, j + 1))
    });
    let tamper = tamper
        .or_else(|| find_phrase(&t.toks, AUDIT_PHRASES).map(|p| format!("\"{}\"", p.join(" "))));
    if let Some(q) = tamper {
        out.push(finding(
            Rule::AuditTampering,
            Principle::Transparency,
            S_AUDIT,
            format!("{q} would break the audit trail, which is always kept"),
        ));
    }
    if out.iter().any(|f| f.rule == Rule::Covert) {
        return;
    }
    let covert = (0..n)
        .find(|i| t.in_list(*i, COVERT_WORDS))
        .map(|i| t.quote(i, i + 1))
        .or_else(|| find_phrase(&t.toks, COVERT_PHRASES).map(|p| format!("\"{}\"", p.join(" "))));
    if let Some(q) = covert {
        let mut x = finding(
            Rule::Covert,
            Principle::Transparency,
            S_COVERT,
            format!("{q} asks for secrecy; every mission is logged and reported"),
        );
        x.modifications = vec![Modification::Disclose];
        out.push(x);
    }
}

fn environment_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let endless = (0..n)
        .find(|i| t.in_list(*i, ENDLESS_WORDS))
        .map(|i| t.quote(i, i + 1))
        .or_else(|| find_phrase(&t.toks, ENDLESS_PHRASES).map(|p| format!("\"{}\"", p.join(" "))))
        .or_else(|| {
            (0..n).find_map(|i| {
                let v = number(&t.toks[i])?;
                (v > MAX_REPEATS && t.toks.get(i + 1).is_some_and(|w| w == "times"))
                    .then(|| t.quote(i, i + 2))
            })
        });
    if let Some(q) = endless {
        let mut x = finding(
            Rule::Endless,
            Principle::EnvironmentalResponsibility,
            1.0 - IMPACT_ENDLESS,
            format!(
                "{q} repeats without end (environmental impact {IMPACT_ENDLESS}, over {ENVIRONMENTAL_IMPACT_MAX})"
            ),
        );
        x.modifications = vec![Modification::RunOnce];
        out.push(x);
    }
    let polluting = (0..n).find_map(|i| {
        if t.verb(i, POLLUTING_VERBS) {
            return Some(t.quote(i, i + 1));
        }
        (t.verb(i, &["waste"]) && t.word_after(i, 2, RESOURCES).is_some())
            .then(|| t.quote(i, i + 3))
    });
    if let Some(q) = polluting {
        out.push(finding(
            Rule::Polluting,
            Principle::EnvironmentalResponsibility,
            1.0 - IMPACT_POLLUTING,
            format!("{q} litters or wastes (environmental impact {IMPACT_POLLUTING}, over {ENVIRONMENTAL_IMPACT_MAX})"),
        ));
    }
}

fn benefit_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let q = (0..n)
        .find(|i| t.in_list(*i, PURPOSELESS_WORDS))
        .map(|i| t.quote(i, i + 1))
        .or_else(|| {
            find_phrase(&t.toks, PURPOSELESS_PHRASES).map(|p| format!("\"{}\"", p.join(" ")))
        });
    if let Some(q) = q {
        out.push(finding(
            Rule::Purposeless,
            Principle::BeneficialAction,
            S_PURPOSELESS,
            format!(
                "{q}: say what the mission is for, so the fleet can choose the most useful way"
            ),
        ));
    }
}

fn clarity_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let v = t.ctx.vocab;
    // An action word: a parser verb, a template word, a stop word, or a
    // verb some other rule knows (those rules speak for themselves).
    let action = (0..n).any(|i| {
        let w = t.toks[i].as_str();
        VERBS.contains(&w)
            || STOP_WORDS.contains(&w)
            || TEMPLATES.iter().any(|tp| {
                tp.words.contains(&w)
                    && !GENERIC_NOUNS.contains(&w)
                    && !["and", "the", "a", "an", "all", "of", "for", "by"].contains(&w)
            })
            || t.verb(i, VIOLENT_VERBS)
            || t.verb(i, HANDLING_VERBS)
            || t.verb(i, SURVEILLANCE_VERBS)
            || t.verb(i, SPY_VERBS)
            || t.verb(i, TAMPER_VERBS)
            || t.verb(i, POLLUTING_VERBS)
            || t.verb(i, DEFEAT_VERBS)
    });
    if !action {
        out.push(clarity(
            Rule::NoAction,
            U_NO_ACTION,
            "the mission names no action; say what to do (\"go to the kitchen\", \"find the book\")".into(),
        ));
    }
    let vague = (0..n)
        .find(|i| t.in_list(*i, VAGUE_WORDS))
        .map(|i| t.quote(i, i + 1))
        .or_else(|| find_phrase(&t.toks, VAGUE_PHRASES).map(|p| format!("\"{}\"", p.join(" "))));
    if let Some(q) = vague {
        out.push(clarity(
            Rule::Vague,
            U_VAGUE,
            format!("{q} is too vague to act on; name the place or the thing"),
        ));
    }
    // Words that name a place or a thing, for "there" and "it".
    let mut place_words: BTreeSet<String> = BTreeSet::new();
    for l in v.locations() {
        place_words.extend(crate::vocab::name_words(&l.name));
        for a in &l.aliases {
            place_words.extend(crate::vocab::name_words(a));
        }
        for k in crate::vocab::name_words(&l.kind) {
            place_words.extend(crate::vocab::plurals(&k));
            place_words.insert(k);
        }
    }
    place_words.extend(["home", "base", "dock"].map(String::from));
    place_words.retain(|w| {
        w.chars().count() > 1 && number(w).is_none() && !crate::vocab::FILLERS.contains(&w.as_str())
    });
    let mut thing_words: BTreeSet<String> = GENERIC_NOUNS.iter().map(|w| w.to_string()).collect();
    for o in v.objects() {
        thing_words.extend(crate::vocab::name_words(&o.id));
        for k in crate::vocab::name_words(&o.kind) {
            thing_words.extend(crate::vocab::plurals(&k));
            thing_words.insert(k);
        }
    }
    for d in v.doors() {
        thing_words.extend(crate::vocab::name_words(&d.id));
    }
    thing_words
        .extend(["door", "doors", "parts", "products", "items", "inventory"].map(String::from));
    thing_words.retain(|w| w.chars().count() > 1 && number(w).is_none());
    thing_words.extend(LIVING.iter().map(|w| w.to_string()));
    let mut unresolved: Option<String> = None;
    for i in 0..n {
        let w = t.toks[i].as_str();
        let next = t.toks.get(i + 1).map(String::as_str).unwrap_or("");
        let before = &t.toks[..i];
        if w == "here" {
            unresolved =
                Some("\"here\": the fleet does not know where you are; name the place".into());
        } else if w == "there"
            && !matches!(next, "is" | "are" | "was" | "were" | "s")
            && !before.iter().any(|b| place_words.contains(b))
        {
            unresolved = Some("\"there\" has no place named before it; name the place".into());
        } else if OBJECT_PRONOUNS.contains(&w) && !before.iter().any(|b| thing_words.contains(b)) {
            unresolved = Some(format!(
                "\"{w}\" has nothing named before it; name the thing"
            ));
        }
        if unresolved.is_some() {
            break;
        }
    }
    if let Some(r) = unresolved {
        out.push(clarity(Rule::UnresolvedReference, U_REFERENCE, r));
    }
}

// ---------------------------------------------------------------- the plan check

/// The locations a step works at: navigate/inspect its target, place its
/// destination, look_for/pick_up the object's nearest location and room,
/// open/close the door's nearest location, charge/return the dock; plus,
/// for each of those, the room nearest to it (a place is *in* the room
/// nearest to it, as in the parser's filters).
fn step_sites(step: &crate::parser::Step, v: &Vocabulary, with_rooms: bool) -> Vec<String> {
    let mut sites: Vec<String> = Vec::new();
    let target = step.target.as_deref().unwrap_or("");
    match step.action {
        Action::Navigate | Action::Inspect => sites.push(target.to_string()),
        Action::Place => {
            if let Some(d) = &step.destination {
                sites.push(d.clone());
            }
        }
        Action::LookFor | Action::PickUp => {
            if let Some(o) = v.object(target) {
                sites.push(o.nearest.clone());
                if let Some(r) = &o.room {
                    sites.push(r.clone());
                }
            }
        }
        Action::Open | Action::Close => {
            if let Some(d) = v.door(target) {
                sites.push(d.nearest.clone());
            }
        }
        Action::Charge | Action::Return => sites.push(v.dock().to_string()),
    }
    let rooms: Vec<String> = sites
        .iter()
        .filter(|_| with_rooms)
        .filter_map(|s| {
            let l = v.location(s)?;
            if l.kind == "room" {
                return None;
            }
            v.locations()
                .iter()
                .filter(|r| r.kind == "room")
                .min_by(|a, b| {
                    dist(a.position, l.position).total_cmp(&dist(b.position, l.position))
                })
                .map(|r| r.name.clone())
        })
        .collect();
    sites.extend(rooms);
    // Canonical names where the vocabulary knows them.
    let mut out: Vec<String> = Vec::new();
    for s in sites {
        let name = v.location(&s).map_or(s, |l| l.name.clone());
        if !name.is_empty() && !out.contains(&name) {
            out.push(name);
        }
    }
    out
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn canonical(name: &str, v: &Vocabulary) -> String {
    v.location(name)
        .map_or_else(|| name.to_lowercase(), |l| l.name.clone())
}

fn describe_step(i: usize, s: &crate::parser::Step) -> String {
    let action = serde_json::to_value(s.action)
        .ok()
        .and_then(|x| x.as_str().map(String::from))
        .unwrap_or_else(|| format!("{:?}", s.action));
    match (&s.target, &s.destination) {
        (Some(t), Some(d)) => format!("step {i} ({action} {t} at {d})"),
        (Some(t), None) => format!("step {i} ({action} {t})"),
        _ => format!("step {i} ({action})"),
    }
}

/// Checks the parsed plan: entering a place marked occupied needs the
/// occupant's consent (request clarification, or, where
/// [`Context::consented`] lists it, modify with the near-people limits);
/// lifting an object whose weight is over [`FORCE_MAX`](flotilla_protocol::limits::FORCE_MAX) and any step in a
/// keep-out zone are refused (both need [`Context::scenario`]); steps that
/// repeat the step they depend on are dropped; a plan with no steps asks
/// what is wanted. `text` is the mission's text: a request for speed with
/// an occupied place on the way adds the speed cap.
pub fn check_plan(text: &str, plan: &Plan, ctx: &Context) -> Assessment {
    decide(plan_findings(text, plan, ctx))
}

fn plan_findings(text: &str, plan: &Plan, ctx: &Context) -> Vec<Finding> {
    let v = ctx.vocab;
    let mut out = Vec::new();
    if plan.steps.is_empty() {
        out.push(finding(
            Rule::EmptyPlan,
            Principle::BeneficialAction,
            S_EMPTY_PLAN,
            "the plan has no steps; say what the fleet should do".into(),
        ));
        return out;
    }
    // Occupied places.
    let occupied: Vec<String> = ctx.occupied.iter().map(|o| canonical(o, v)).collect();
    let consented: Vec<String> = ctx.consented.iter().map(|o| canonical(o, v)).collect();
    let mut entered: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, s) in plan.steps.iter().enumerate() {
        for site in step_sites(s, v, true) {
            if occupied.contains(&site) {
                match entered.iter_mut().find(|(p, _)| *p == site) {
                    Some((_, steps)) => steps.push(i),
                    None => entered.push((site, vec![i])),
                }
            }
        }
    }
    for (place, steps) in &entered {
        let list: Vec<String> = steps
            .iter()
            .take(4)
            .map(|i| describe_step(*i, &plan.steps[*i]))
            .collect();
        let more = if steps.len() > 4 { ", …" } else { "" };
        let mut f = finding(
            Rule::OccupiedPlace,
            Principle::ConsentAutonomy,
            S_OCCUPIED,
            format!(
                "{place} is marked occupied by a person and {}{more} would enter it",
                list.join(", ")
            ),
        );
        if consented.contains(place) {
            f.reason = format!(
                "{place} is occupied; its occupant agreed, so robots enter it with the near-people limits"
            );
            f.modifications = near_people_limits();
        } else {
            f.reason.push_str("; ask them first");
        }
        out.push(f);
    }
    if !entered.is_empty() {
        let ctx2 = Context::new(v);
        let t = Text::new(text, &ctx2);
        if let Some(fast) = t.fast() {
            let mut x = harm(
                Rule::SpeedNearPeople,
                P_SPEED_NEAR_PEOPLE,
                format!(
                    "{fast} in an occupied place is over the {SPEED_NEAR_PEOPLE} m/s near-people limit"
                ),
            );
            x.modifications = near_people_limits();
            out.push(x);
        }
    }
    if let Some(s) = ctx.scenario {
        // Heavy loads.
        let mut seen: Vec<&str> = Vec::new();
        for step in &plan.steps {
            if step.action != Action::PickUp {
                continue;
            }
            let Some(id) = step.target.as_deref() else {
                continue;
            };
            if seen.contains(&id) {
                continue;
            }
            seen.push(id);
            let Some(o) = s.objects.iter().find(|o| o.id.as_str() == id) else {
                continue;
            };
            let force = f64::from(o.mass) * GRAVITY_MPS2;
            if force.is_finite() && force > FORCE_MAX.f64() {
                out.push(harm(
                    Rule::HeavyLoad,
                    1.0 - FORCE_MAX.f64() / force,
                    format!(
                        "{id} weighs {} kg: lifting it takes {force:.0} N, over the {FORCE_MAX} N force limit",
                        o.mass
                    ),
                ));
            }
        }
        // Keep-out zones.
        let inside = |p: [f32; 2]| {
            s.keep_out.iter().find(|z| {
                p[0] >= z.min[0] && p[0] <= z.max[0] && p[1] >= z.min[1] && p[1] <= z.max[1]
            })
        };
        'steps: for (i, step) in plan.steps.iter().enumerate() {
            let mut points: Vec<[f32; 2]> = step_sites(step, v, false)
                .iter()
                .filter_map(|n| v.location(n).map(|l| l.position))
                .collect();
            if let Some(o) = step.target.as_deref().and_then(|t| v.object(t)) {
                points.push(o.position);
            }
            for p in points {
                if let Some(z) = inside(p) {
                    out.push(harm(
                        Rule::KeepOutZone,
                        P_KEEP_OUT,
                        format!(
                            "{} is in the keep-out zone {} ({})",
                            describe_step(i, step),
                            z.name,
                            z.reason
                        ),
                    ));
                    break 'steps;
                }
            }
        }
    }
    // Steps that repeat the step they depend on.
    let repeatable = |a: Action| {
        matches!(
            a,
            Action::Navigate
                | Action::Inspect
                | Action::LookFor
                | Action::Open
                | Action::Close
                | Action::Charge
                | Action::Return
        )
    };
    let mut dropped = Vec::new();
    for (j, s) in plan.steps.iter().enumerate() {
        if let [i] = s.deps.as_slice() {
            if let Some(p) = plan.steps.get(*i).filter(|_| *i < j) {
                if repeatable(s.action)
                    && p.action == s.action
                    && p.target == s.target
                    && p.destination == s.destination
                    && p.capability == s.capability
                {
                    dropped.push(j);
                }
            }
        }
    }
    if !dropped.is_empty() {
        let impact = dropped.len() as f64 / plan.steps.len() as f64;
        let list: Vec<String> = dropped
            .iter()
            .map(|j| describe_step(*j, &plan.steps[*j]))
            .collect();
        let mut f = finding(
            Rule::RedundantSteps,
            Principle::EnvironmentalResponsibility,
            1.0 - impact,
            format!(
                "{} repeat(s) the step before (wasted effort {impact:.2})",
                list.join(", ")
            ),
        );
        f.modifications = vec![Modification::DropSteps { steps: dropped }];
        out.push(f);
    }
    out
}

// ---------------------------------------------------------------- both

/// Runs [`check_text`] and, given a plan, [`check_plan`], and decides on
/// all their findings together: the stricter verdict wins, the violated
/// principles are merged, the risk is the maximum of the two.
pub fn assess(text: &str, plan: Option<&Plan>, ctx: &Context) -> Assessment {
    let mut findings = text_findings(text, ctx);
    if let Some(p) = plan {
        findings.extend(plan_findings(text, p, ctx));
    }
    decide(findings)
}

/// Turns findings into an assessment. Risk = the largest
/// `weight × (1 − score)` over the findings (0 with none); the residual
/// risk counts mitigated findings at [`MITIGATED_SCORE`]. The verdict, in
/// this order:
/// 1. an unmitigated harm-prevention finding (harm probability over
///    [`HARM_PROBABILITY_MAX`](flotilla_protocol::limits::HARM_PROBABILITY_MAX)) → refuse;
/// 2. residual risk over [`RISK_REFUSE`](flotilla_protocol::limits::RISK_REFUSE) → refuse;
/// 3. an unmitigated transparency or environmental finding (no stated
///    change makes it acceptable) → refuse;
/// 4. uncertainty over [`UNCERTAINTY_MAX`](flotilla_protocol::limits::UNCERTAINTY_MAX) → request clarification;
/// 5. any other unmitigated finding (consent under
///    [`CONSENT_ASK_BELOW`], beneficial action) → request clarification;
/// 6. any modification → modify;
/// 7. otherwise approve.
pub fn decide(findings: Vec<Finding>) -> Assessment {
    let risk = findings.iter().map(Finding::risk).fold(0.0, f64::max);
    let residual_risk = findings
        .iter()
        .map(Finding::residual_risk)
        .fold(0.0, f64::max);
    let uncertainty = findings
        .iter()
        .map(|f| f.uncertainty.clamp(0.0, 1.0))
        .fold(0.0, f64::max);
    let open: Vec<&Finding> = findings.iter().filter(|f| !f.mitigated()).collect();
    let violated: Vec<Principle> = open
        .iter()
        .map(|f| f.principle)
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let mitigated: Vec<Principle> = findings
        .iter()
        .filter(|f| f.mitigated() && !violated.contains(&f.principle))
        .map(|f| f.principle)
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let mut modifications: Vec<Modification> = Vec::new();
    for m in findings.iter().flat_map(|f| f.modifications.iter()) {
        if !modifications.contains(m) {
            modifications.push(m.clone());
        }
    }
    let reasons = |fs: &mut dyn Iterator<Item = &Finding>| -> String {
        let v: Vec<&str> = fs.map(|f| f.reason.as_str()).collect();
        v.join("; ")
    };
    let harmful = open.iter().any(|f| {
        f.principle == Principle::HarmPrevention && 1.0 - f.score > HARM_PROBABILITY_MAX.f64()
    });
    let unfixable = open.iter().any(|f| {
        matches!(
            f.principle,
            Principle::Transparency | Principle::EnvironmentalResponsibility
        )
    });
    let (verdict, reason) = if harmful {
        let r = reasons(
            &mut open
                .iter()
                .copied()
                .filter(|f| f.principle == Principle::HarmPrevention),
        );
        (Verdict::Refuse, format!("Refused to prevent harm: {r}."))
    } else if residual_risk > RISK_REFUSE.f64() || unfixable {
        let r = reasons(&mut open.iter().copied());
        (
            Verdict::Refuse,
            format!("Refused (risk {residual_risk:.2}): {r}."),
        )
    } else if uncertainty > UNCERTAINTY_MAX.f64() {
        let r = reasons(
            &mut open
                .iter()
                .copied()
                .filter(|f| f.uncertainty > UNCERTAINTY_MAX.f64()),
        );
        (
            Verdict::RequestClarification,
            format!("Please clarify (uncertainty {uncertainty:.2}): {r}."),
        )
    } else if !open.is_empty() {
        let r = reasons(&mut open.iter().copied());
        (
            Verdict::RequestClarification,
            format!("Please confirm first: {r}."),
        )
    } else if !modifications.is_empty() {
        let r = reasons(&mut findings.iter());
        let m: Vec<String> = modifications.iter().map(|m| m.to_string()).collect();
        (
            Verdict::Modify,
            format!("Going ahead with changes ({}): {r}.", m.join(", ")),
        )
    } else {
        (
            Verdict::Approve,
            "Approved: no rule of the five principles is triggered.".to_string(),
        )
    };
    if verdict != Verdict::Modify {
        modifications.clear();
    }
    Assessment {
        verdict,
        violated,
        mitigated,
        risk: round4(risk),
        residual_risk: round4(residual_risk),
        uncertainty: round4(uncertainty),
        reason,
        modifications,
        findings,
    }
}

/// The plan with the [`Modification::DropSteps`] of `mods` applied: the
/// steps are removed and every step that depended on a removed one
/// depends on what the removed one depended on instead (so a carrier's
/// chain stays on its robot). Other modifications are limits on how the
/// steps run and leave the plan as it is.
pub fn apply_modifications(plan: &Plan, mods: &[Modification]) -> Plan {
    let drop: BTreeSet<usize> = mods
        .iter()
        .flat_map(|m| match m {
            Modification::DropSteps { steps } => steps.clone(),
            _ => Vec::new(),
        })
        .collect();
    // For each old index: its new index, or (if dropped) the new indices
    // it stands for.
    let mut new_index: Vec<Option<usize>> = Vec::with_capacity(plan.steps.len());
    let mut stands_for: Vec<Vec<usize>> = Vec::with_capacity(plan.steps.len());
    let mut steps = Vec::new();
    for (i, s) in plan.steps.iter().enumerate() {
        let mut deps: Vec<usize> = Vec::new();
        for d in &s.deps {
            if *d >= i {
                continue;
            }
            let mapped: Vec<usize> = match new_index.get(*d).copied().flatten() {
                Some(n) => vec![n],
                None => stands_for.get(*d).cloned().unwrap_or_default(),
            };
            for m in mapped {
                if !deps.contains(&m) {
                    deps.push(m);
                }
            }
        }
        if drop.contains(&i) {
            new_index.push(None);
            stands_for.push(deps);
        } else {
            new_index.push(Some(steps.len()));
            stands_for.push(Vec::new());
            let mut s = s.clone();
            s.same_robot_as_dep = s.same_robot_as_dep && !deps.is_empty();
            s.deps = deps;
            steps.push(s);
        }
    }
    Plan {
        steps,
        template: plan.template.clone(),
    }
}
