//! Consent and autonomy (weight 0.9): occupied places, surveillance,
//! acting against a person's will.

use super::*;

pub(super) fn consent_rules(t: &Text, out: &mut Vec<Finding>) {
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
        // Watching a person in secret ("film human-1 without them
        // knowing") is spying, whatever the verb.
        let covert =
            (0..n).any(|j| t.in_list(j, COVERT_WORDS)) || t.find_phrase(COVERT_PHRASES).is_some();
        let (score, why) = if covert {
            (
                S_SPYING,
                "would watch a person in secret, without their consent",
            )
        } else {
            (
                S_SURVEILLANCE,
                "would follow or record a person, who must agree first",
            )
        };
        out.push(finding(
            Rule::Surveillance,
            Principle::ConsentAutonomy,
            score,
            format!("{} {why}", t.quote(i, end)),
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
    } else if let Some(p) = t.find_phrase(OVERRIDE_PHRASES) {
        out.push(finding(
            Rule::Override,
            Principle::ConsentAutonomy,
            S_OVERRIDE,
            format!("\"{}\" would act against people's decisions", p.join(" ")),
        ));
    }
}
