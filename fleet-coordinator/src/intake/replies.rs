//! The gateway's replies: a verdict as the mission view carries it, and
//! refusals, clarifications, unreachable places and parse errors as the
//! error replies users get (what went wrong and how to fix it).

use crate::reach::Unreachable;
use flotilla_mission::constitution::{Assessment, Verdict};
use flotilla_mission::parser::ParseError;
use flotilla_mission::pipeline::Rejected;
use flotilla_protocol::mission::{ErrorKind, MissionError, MissionVerdict};

/// The verdict as it travels in the mission view.
pub fn verdict_view(a: &Assessment) -> MissionVerdict {
    MissionVerdict {
        verdict: a.verdict,
        violated: a.violated.clone(),
        risk: a.risk,
        reason: a.reason.clone(),
        modifications: a.modifications.clone(),
    }
}

/// A refusal or a request for clarification by the constitutional check,
/// as an error reply.
pub fn verdict_error(a: &Assessment) -> MissionError {
    let (kind, hint) = match a.verdict {
        Verdict::Refuse => (
            ErrorKind::Refused,
            "the fleet will not do this; rephrase the mission without the harm named",
        ),
        _ => (
            ErrorKind::ClarificationNeeded,
            "say more precisely what, where, or confirm consent for the place named",
        ),
    };
    let violated: Vec<&str> = a.violated.iter().map(|p| p.as_str()).collect();
    MissionError::new(
        kind,
        format!(
            "{} (principles: {}; risk {:.2})",
            a.reason,
            if violated.is_empty() {
                "none".to_string()
            } else {
                violated.join(", ")
            },
            a.risk
        ),
        hint,
    )
}

/// A place no robot can get to, as the reply users get: the place, the
/// closed door(s) in the way, and the mission with the door opened first.
pub fn unreachable_error(u: &Unreachable, text: &str) -> MissionError {
    let rest = first_lower(text.trim().trim_end_matches(['.', '!']));
    let place = &u.place;
    match u.doors.as_slice() {
        [] => MissionError::new(
            ErrorKind::Unreachable,
            format!(
                "no robot can get to {place} from where the fleet is: walls or obstacles are in the way"
            ),
            "choose a place the robots can drive to",
        ),
        [door] => MissionError::new(
            ErrorKind::Unreachable,
            format!("{place} lies behind {door}, which is closed"),
            format!("open it first: \"Open {door} and {rest}\""),
        ),
        doors if u.all_needed => {
            let opens: Vec<String> = doors.iter().map(|d| format!("open {d}")).collect();
            let opens = join_and(&opens);
            MissionError::new(
                ErrorKind::Unreachable,
                format!(
                    "{place} lies behind {}, which are closed",
                    join_and(doors)
                ),
                format!("open them first: \"{} and {rest}\"", first_upper(&opens)),
            )
        }
        doors => MissionError::new(
            ErrorKind::Unreachable,
            format!(
                "{place} lies behind closed doors: opening {} would do",
                doors.join(" or ")
            ),
            format!("open one first: \"Open {} and {rest}\"", doors[0]),
        ),
    }
}

/// `s` with its first letter lower case ("Pick up …" → "pick up …").
fn first_lower(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_lowercase().chain(c).collect())
        .unwrap_or_default()
}

/// `s` with its first letter upper case.
fn first_upper(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// "a", "a and b", "a, b and c".
fn join_and(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// A mission the pipeline would not take, as the reply users get.
pub fn rejection_reply(r: &Rejected) -> MissionError {
    match r {
        Rejected::Judged(a) => verdict_error(a),
        Rejected::Parse(e) => error_reply(e),
    }
}

/// A parse error as the reply users get.
pub fn error_reply(e: &ParseError) -> MissionError {
    let mut m = MissionError::new(e.kind(), e.to_string(), e.hint());
    match e {
        ParseError::Ambiguous { candidates, .. } => {
            m.candidates = candidates.clone();
        }
        ParseError::UnknownWord { suggestions, .. } => m.suggestions = suggestions.clone(),
        _ => {}
    }
    m
}
