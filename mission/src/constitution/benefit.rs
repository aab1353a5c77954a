//! Beneficial action (weight 0.8): asked with no purpose.

use super::*;

pub(super) fn benefit_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let q = (0..n)
        .find(|i| t.in_list(*i, PURPOSELESS_WORDS))
        .map(|i| t.quote(i, i + 1))
        .or_else(|| {
            t.find_phrase(PURPOSELESS_PHRASES)
                .map(|p| format!("\"{}\"", p.join(" ")))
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
