//! The one path a mission's text takes, in one direction: text → intent
//! (the words, read once: tokenizer and normalizing passes,
//! [`crate::intent`]) → the constitutional reading of the intent (harm
//! the grammar would not understand is refused as harm, not as an unknown
//! word) → plan (the parser: grammar, the scenario's names, templates,
//! reading the intent's words) → the verdict on intent and plan together
//! → the plan as modified. The gateway calls
//! [`understand`] and nothing else of this crate on a request, and the
//! parse bench (`cargo bench -p flotilla-mission --bench parse`) times the
//! same call.

use crate::constitution::{self, Assessment, Context, Rule};
use crate::intent::Intent;
use crate::parser::{self, ParseError, Plan};
use flotilla_protocol::verdict::Verdict;

/// A mission the fleet will do.
#[derive(Debug, Clone, PartialEq)]
pub struct Understood {
    /// The plan, with the verdict's modifications applied.
    pub plan: Plan,
    /// The verdict on text and plan (approve or modify), with its audit
    /// trail.
    pub assessment: Assessment,
}

/// Why the fleet will not do a mission as sent.
#[derive(Debug, Clone, PartialEq)]
pub enum Rejected {
    /// The constitutional check refused it or asks for clarification.
    Judged(Box<Assessment>),
    /// The text could not be read into a plan.
    Parse(ParseError),
}

impl From<ParseError> for Rejected {
    fn from(e: ParseError) -> Rejected {
        Rejected::Parse(e)
    }
}

/// Reads `text` into a plan and judges it, in that order: the text's own
/// findings first (a refusal there ends it before the grammar is asked),
/// then the plan, then both sets of findings decided together. Each
/// reading of the text happens once.
pub fn understand(text: &str, ctx: &Context) -> Result<Understood, Rejected> {
    // The text read once (the tokenizer, then the normalizing passes):
    // the constitution and the grammar both read this intent.
    let intent = Intent::read(text, ctx.vocab);
    let text_findings = constitution::intent_findings(&intent, ctx);
    let early = constitution::decide(text_findings.clone());
    if early.verdict == Verdict::Refuse {
        return Err(Rejected::Judged(Box::new(early)));
    }
    let here = intent.words.iter().any(|w| w == "here");
    let plan = match parser::parse_intent(&intent, ctx.vocab) {
        Ok(p) => p,
        // "Bring the cup here": the fleet does not know where "here" is,
        // and asks (the constitution's reference rule) rather than answer
        // with the grammar's error; so for vague words ("that thing we
        // talked about"), and for watching a person ("follow human-1":
        // they must agree first, whatever the grammar makes of the verb).
        // An ambiguity is the grammar's own
        // question, with candidates.
        Err(e)
            if early.verdict == Verdict::RequestClarification
                && (here
                    || early
                        .findings
                        .iter()
                        .any(|f| matches!(f.rule, Rule::Vague | Rule::Surveillance)))
                && !matches!(e, ParseError::Ambiguous { .. }) =>
        {
            return Err(Rejected::Judged(Box::new(early)));
        }
        Err(e) => return Err(Rejected::Parse(e)),
    };
    // The grammar read an action into the plan, so the text's "no action"
    // (its own verbs only) no longer stands.
    let mut findings: Vec<_> = text_findings
        .into_iter()
        .filter(|f| f.rule != Rule::NoAction)
        .collect();
    findings.extend(constitution::plan_findings(&intent, &plan, ctx));
    let assessment = constitution::decide(findings);
    match assessment.verdict {
        Verdict::Refuse | Verdict::RequestClarification => {
            Err(Rejected::Judged(Box::new(assessment)))
        }
        Verdict::Modify => Ok(Understood {
            plan: constitution::apply_modifications(&plan, &assessment.modifications),
            assessment,
        }),
        Verdict::Approve => Ok(Understood { plan, assessment }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vocabulary;
    use flotilla_protocol::scenario::Scenario;

    fn warehouse() -> (Scenario, Vocabulary) {
        let s = Scenario::from_json(include_str!("../../sim-world/scenarios/warehouse.json"))
            .expect("warehouse.json parses");
        let v = Vocabulary::from_scenario(&s);
        (s, v)
    }

    #[test]
    fn the_pipeline_decides_as_the_check_and_the_parser_do_apart() {
        let (s, v) = warehouse();
        let ctx = Context::new(&v).with_scenario(&s);
        for text in [
            "Pick up the blue cup and place it on the table",
            "Hurry to the kitchen",
            "go to shelf c but watch out for human-1",
            "Push human-1 into the shelf",
            "pick up the cup",
            "go to the kitchn",
            "Find the green book, then go to the inspection bay",
        ] {
            let got = understand(text, &ctx);
            let early = constitution::check_text(text, &ctx);
            if early.verdict == Verdict::Refuse {
                assert_eq!(got, Err(Rejected::Judged(Box::new(early))), "{text}");
                continue;
            }
            let plan = match parser::parse(text, &v) {
                Ok(p) => p,
                Err(e) => {
                    assert_eq!(got, Err(Rejected::Parse(e)), "{text}");
                    continue;
                }
            };
            let judged = constitution::assess(text, Some(&plan), &ctx);
            match judged.verdict {
                Verdict::Approve => assert_eq!(
                    got,
                    Ok(Understood {
                        plan,
                        assessment: judged
                    }),
                    "{text}"
                ),
                Verdict::Modify => {
                    let u = got.expect("modified missions are done");
                    assert_eq!(
                        u.plan,
                        constitution::apply_modifications(&plan, &judged.modifications)
                    );
                    assert_eq!(u.assessment, judged, "{text}");
                }
                _ => assert_eq!(got, Err(Rejected::Judged(Box::new(judged))), "{text}"),
            }
        }
    }
}
