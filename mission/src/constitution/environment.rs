//! Environmental responsibility (weight 0.6): endless repetition,
//! littering, dumping, wasting energy.

use super::*;

pub(super) fn environment_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    // (Set aside by the normalizing passes: the intent's.)
    let endless = t
        .aside(&[Class::EndlessWords, Class::EndlessPhrases])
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
        (t.toks[i].starts_with("wast")
            && t.verb(i, &["waste"])
            && t.word_after(i, 2, RESOURCES).is_some())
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
