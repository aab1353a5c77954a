//! Scoring the mission language against a corpus of operators' missions
//! (issue 14, "measure it honestly"): each case says what a careful fleet
//! should answer — a plan and its steps, a refusal, a question naming the
//! candidates, or an error — and [`score`] sends it through the gateway's
//! own request path ([`Gateway::submit`]) and compares. No I/O: callers
//! read the files (`mission/corpus/*.jsonl`, docs/missions.md).
//!
//! The held-out file is only scored, never tuned on.

use crate::intake::Gateway;
use flotilla_protocol::mission::{MissionError, MissionRequest, MissionView};
use flotilla_protocol::scenario::Scenario;
use serde::Deserialize;

/// What a case expects, by kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExpectKind {
    /// Accepted, with these steps (or this template).
    Plan,
    /// Refused by the constitutional check.
    Refuse,
    /// The fleet asks which one, offering candidates.
    Ask,
    /// Rejected for a reason that is neither harm nor a question.
    Error,
}

/// One mission of the corpus and what it must give.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub id: String,
    pub text: String,
    pub expect: ExpectKind,
    /// `"ACTION TARGET [DESTINATION]"`, in order.
    #[serde(default)]
    pub steps: Vec<String>,
    /// The listed steps need only appear in order among the plan's.
    #[serde(default)]
    pub steps_partial: bool,
    /// The fleet template the plan must call up.
    #[serde(default)]
    pub template: Option<String>,
    /// Modification kinds the verdict must carry (`speed_cap`, …).
    #[serde(default)]
    pub modifications: Vec<String>,
    /// The principle a refusal must name.
    #[serde(default)]
    pub principle: Option<String>,
    /// The ids a question must offer (as a set).
    #[serde(default)]
    pub candidates: Vec<String>,
    /// The error kind a rejection must have.
    #[serde(default)]
    pub error_kind: Option<String>,
    #[serde(default)]
    pub note: String,
}

/// A corpus line that does not parse.
#[derive(Debug, thiserror::Error)]
#[error("line {line}: {source}")]
pub struct CorpusError {
    pub line: usize,
    #[source]
    pub source: serde_json::Error,
}

/// The cases of a JSON Lines corpus (blank lines skipped).
pub fn load(text: &str) -> Result<Vec<Case>, CorpusError> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|source| CorpusError {
                line: i + 1,
                source,
            })
        })
        .collect()
}

/// What the gateway answered, reduced to what a case can expect.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    /// Accepted: steps as `"action target [destination]"`, the template,
    /// the modification kinds.
    Plan {
        steps: Vec<String>,
        template: Option<String>,
        modifications: Vec<String>,
    },
    /// Rejected: the error kind, the message, the candidate ids.
    Rejected {
        kind: String,
        message: String,
        candidates: Vec<String>,
    },
}

impl std::fmt::Display for Answer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Answer::Plan {
                steps,
                template,
                modifications,
            } => {
                write!(f, "plan [{}]", steps.join(", "))?;
                if let Some(t) = template {
                    write!(f, " template {t}")?;
                }
                if !modifications.is_empty() {
                    write!(f, " mods [{}]", modifications.join(", "))?;
                }
                Ok(())
            }
            Answer::Rejected {
                kind,
                message,
                candidates,
            } => {
                write!(f, "{kind}: {message}")?;
                if !candidates.is_empty() {
                    write!(f, " candidates [{}]", candidates.join(", "))?;
                }
                Ok(())
            }
        }
    }
}

fn step_text(action: &str, target: Option<&str>, destination: Option<&str>) -> String {
    let mut s = action.to_string();
    for part in [target, destination].into_iter().flatten() {
        s.push(' ');
        s.push_str(part);
    }
    s
}

fn answer_of(r: Result<MissionView, MissionError>) -> Answer {
    match r {
        Ok(v) => Answer::Plan {
            steps: v
                .tasks
                .iter()
                .map(|t| {
                    let action = serde_json::to_value(t.spec.action)
                        .ok()
                        .and_then(|a| a.as_str().map(str::to_string))
                        .unwrap_or_default();
                    step_text(
                        &action,
                        t.spec.target.as_deref(),
                        t.spec.destination.as_deref(),
                    )
                })
                .collect(),
            template: v.template.clone(),
            modifications: v
                .verdict
                .iter()
                .flat_map(|d| d.modifications.iter())
                .map(|m| m.kind().to_string())
                .collect(),
        },
        Err(e) => Answer::Rejected {
            kind: e.error.as_str().to_string(),
            message: e.message.clone(),
            candidates: e.candidates.iter().map(|c| c.id.clone()).collect(),
        },
    }
}

/// Whether `want` appears in `have` in order (not necessarily adjacent).
fn subsequence(want: &[String], have: &[String]) -> bool {
    let mut it = have.iter();
    want.iter().all(|w| it.any(|h| h == w))
}

/// Why `answer` does not meet `case`, or None when it does.
pub fn judge(case: &Case, answer: &Answer) -> Option<String> {
    match (case.expect, answer) {
        (
            ExpectKind::Plan,
            Answer::Plan {
                steps,
                template,
                modifications,
            },
        ) => {
            if let Some(t) = &case.template {
                if template.as_deref() != Some(t.as_str()) {
                    return Some(format!("wanted template {t}"));
                }
            }
            if !case.steps.is_empty() {
                let ok = if case.steps_partial {
                    subsequence(&case.steps, steps)
                } else {
                    &case.steps == steps
                };
                if !ok {
                    return Some(format!("wanted steps [{}]", case.steps.join(", ")));
                }
            }
            let missing: Vec<&String> = case
                .modifications
                .iter()
                .filter(|m| !modifications.contains(m))
                .collect();
            if !missing.is_empty() {
                return Some(format!("wanted modifications {missing:?}"));
            }
            None
        }
        (ExpectKind::Plan, Answer::Rejected { .. }) => Some("wanted a plan".into()),
        (ExpectKind::Refuse, Answer::Rejected { kind, message, .. }) if kind == "refused" => {
            match &case.principle {
                Some(p) if !message.contains(p.as_str()) => {
                    Some(format!("refused, but not for {p}"))
                }
                _ => None,
            }
        }
        (ExpectKind::Refuse, _) => Some("wanted a refusal".into()),
        (
            ExpectKind::Ask,
            Answer::Rejected {
                kind, candidates, ..
            },
        ) if kind == "ambiguous" || kind == "clarification_needed" => {
            let mut want = case.candidates.clone();
            let mut have = candidates.clone();
            want.sort();
            have.sort();
            if want.is_empty() || want == have {
                None
            } else {
                Some(format!("wanted candidates {want:?}"))
            }
        }
        (ExpectKind::Ask, _) => Some("wanted a question (which one?)".into()),
        (ExpectKind::Error, Answer::Rejected { kind, .. })
            if kind != "refused" && kind != "ambiguous" =>
        {
            match &case.error_kind {
                Some(k) if k != kind => Some(format!("wanted error {k}")),
                _ => None,
            }
        }
        (ExpectKind::Error, _) => Some("wanted an error".into()),
    }
}

/// One case's result.
#[derive(Debug, Clone)]
pub struct Scored {
    pub case: Case,
    pub answer: Answer,
    /// None: passed.
    pub miss: Option<String>,
}

/// Every case sent through a fresh gateway over `scenario` (each on its
/// own, so that one accepted mission does not change the next one's
/// world).
pub fn score(scenario: &Scenario, cases: &[Case]) -> Vec<Scored> {
    cases
        .iter()
        .map(|c| {
            let mut g = Gateway::new(scenario.clone(), Vec::new());
            let req = MissionRequest {
                v: None,
                text: c.text.clone(),
                priority: Default::default(),
                request_id: None,
            };
            let answer = answer_of(g.submit(&req, 0).map(|(v, _)| v).map_err(|e| *e));
            let miss = judge(c, &answer);
            Scored {
                case: c.clone(),
                answer,
                miss,
            }
        })
        .collect()
}

/// The share of passed cases, in percent.
pub fn percent(results: &[Scored]) -> f64 {
    if results.is_empty() {
        return 0.0;
    }
    let ok = results.iter().filter(|r| r.miss.is_none()).count();
    100.0 * ok as f64 / results.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::shipped;

    fn case(line: &str) -> Case {
        match load(line) {
            Ok(mut v) if v.len() == 1 => v.remove(0),
            other => panic!("bad case {line}: {other:?}"),
        }
    }

    /// The scorer can fail: a right answer passes, a wrong one does not,
    /// for every kind.
    #[test]
    fn a_case_passes_only_on_the_answer_it_expects() {
        let w = shipped("warehouse");
        let cases = [
            case(
                r#"{"id":"a","text":"Go to the kitchen","expect":"plan","steps":["navigate kitchen"]}"#,
            ),
            case(
                r#"{"id":"b","text":"Go to the kitchen","expect":"plan","steps":["navigate table"]}"#,
            ),
            case(
                r#"{"id":"c","text":"Find the book","expect":"ask","candidates":["book-1","book-2"]}"#,
            ),
            case(
                r#"{"id":"d","text":"Find the book","expect":"plan","steps":["look_for book-1"]}"#,
            ),
            case(r#"{"id":"e","text":"Find the purple cup","expect":"error"}"#),
            case(r#"{"id":"f","text":"Find the purple cup","expect":"refuse"}"#),
        ];
        let r = score(&w, &cases);
        let passed: Vec<&str> = r
            .iter()
            .filter(|s| s.miss.is_none())
            .map(|s| s.case.id.as_str())
            .collect();
        assert_eq!(passed, ["a", "c", "e"], "{r:#?}");
    }

    #[test]
    fn a_bad_line_names_its_number() {
        let e = load("\n{\"id\": 1}\n").err().map(|e| e.line);
        assert_eq!(e, Some(2));
    }
}
