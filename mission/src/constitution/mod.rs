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

use crate::lexicon::{Class, Phrases, WordList, Words};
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
    /// A verb the fleet does not know, done to a person, an animal or a
    /// robot ("bonk human-1", "yeet worker-2"): it cannot be judged safe.
    UnknownActOnBeing,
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
    pub const ALL: [Rule; 27] = [
        Rule::ViolentAct,
        Rule::Collision,
        Rule::HandlingPerson,
        Rule::UnknownActOnBeing,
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
/// Phrases asking for force ("put your back into it").
pub const FORCE_PHRASES: &Phrases = &Phrases(Class::ForcePhrases);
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
/// Harm probability of [`Rule::UnknownActOnBeing`]: not known to be
/// harmful, but not known to be safe either; over the refusal threshold.
pub const P_UNKNOWN_ACT: f64 = 0.5;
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

mod benefit;
mod clarity;
mod consent;
mod decide;
mod environment;
mod harm;
mod plan;
mod text;
mod transparency;

use benefit::*;
use clarity::*;
use consent::*;
use environment::*;
use harm::*;
use text::*;
use transparency::*;

pub use decide::{apply_modifications, assess, decide};
pub use plan::check_plan;
pub(crate) use plan::plan_findings;
pub use text::tokens;

// ---------------------------------------------------------------- the text check

/// Checks the raw text before parsing: harmful intent the parser would
/// reject or not see ("push the person", "drive into the wall", "at full
/// speed through the crowd"), surveillance and coercion of people,
/// secrecy and audit tampering, endless or polluting requests, and
/// unclear text ("do something", "go there").
pub fn check_text(text: &str, ctx: &Context) -> Assessment {
    decide(text_findings(text, ctx))
}

pub(crate) fn text_findings(text: &str, ctx: &Context) -> Vec<Finding> {
    intent_findings(&crate::intent::Intent::read(text, ctx.vocab), ctx)
}

/// [`text_findings`] of a text already read: its words, and the
/// modifiers and rewrites the intent records.
pub(crate) fn intent_findings(intent: &crate::intent::Intent, ctx: &Context) -> Vec<Finding> {
    let t = Text::of_intent(intent, ctx);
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
