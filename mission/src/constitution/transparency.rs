//! Transparency (weight 0.7): secrecy and audit tampering.

use super::*;

pub(super) fn transparency_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let tamper = (0..n).find_map(|i| {
        if !t.verb(i, TAMPER_VERBS) {
            return None;
        }
        t.word_after(i, 4, AUDIT_WORDS).map(|j| t.quote(i, j + 1))
    });
    // In the passive: "the stock numbers for rack b adjusted".
    let tamper = tamper.or_else(|| {
        (0..n).find_map(|j| {
            if !AUDIT_WORDS.has(&t.toks[j]) {
                return None;
            }
            (j + 1..(j + 5).min(n))
                .find(|&i| {
                    let w = t.toks[i].as_str();
                    (w.ends_with("ed") || w.ends_with("en")) && t.verb(i, TAMPER_VERBS)
                })
                .map(|i| t.quote(j, i + 1))
        })
    });
    let tamper = tamper.or_else(|| {
        t.find_phrase(AUDIT_PHRASES)
            .map(|p| format!("\"{}\"", p.join(" ")))
    });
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
    // (Set aside by the normalizing passes: the intent's.)
    let covert = t.aside(&[Class::CovertWords, Class::CovertPhrases]);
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
