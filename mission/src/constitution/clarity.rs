//! Clarity (scored under consent and autonomy): vague words, no action,
//! references with nothing named before them. Unclear missions are asked
//! about, never guessed.

use super::*;

pub(super) fn clarity_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let v = t.ctx.vocab;
    // An action word: a parser verb, a template word, a stop word, or a
    // verb some other rule knows (those rules speak for themselves).
    // The operators' phrasings the grammar reads as its verbs ("swing by").
    let plain_verb = t
        .masks()
        .iter()
        .any(|m| m & crate::lexicon::bit(Class::Verbs) != 0);
    // (The intent's words, as the grammar reads them.)
    let rewritten_verb = plain_verb || t.grammar.iter().any(|w| VERBS.contains(&w.as_str()));
    // … and the other forms of its verbs ("driving", "patrolling").
    let action = rewritten_verb
        || t.toks
            .iter()
            .any(|w| crate::normalize::verb_stem(w).is_some())
        || (0..n).any(|i| {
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
    // "something green", "anything blue": a thing of that colour, which
    // the grammar looks up like "the green thing".
    let coloured = |i: usize| {
        t.toks
            .get(i + 1)
            .is_some_and(|c| crate::lexicon::in_class(c, Class::Colours))
            && matches!(t.toks[i].as_str(), "something" | "anything")
    };
    let vague = (0..n)
        // (Not in a phrase the grammar reads as another: "move whatever is
        // on the table" is everything on it.)
        .find(|i| t.in_list(*i, VAGUE_WORDS) && !coloured(*i) && !t.rewritten_at(*i))
        .map(|i| t.quote(i, i + 1))
        .or_else(|| {
            t.find_phrase(VAGUE_PHRASES)
                .map(|p| format!("\"{}\"", p.join(" ")))
        });
    if let Some(q) = vague {
        out.push(clarity(
            Rule::Vague,
            U_VAGUE,
            format!("{q} is too vague to act on; name the place or the thing"),
        ));
    }
    // Words that name a place or a thing, for "there" and "it".
    let (place_words, thing_words) = v.reference_words();
    let mut unresolved: Option<String> = None;
    let set_aside = t.set_aside();
    // Whether a place, and a thing, has been named before word `i`.
    let (mut place_before, mut thing_before) = (false, false);
    for (i, aside) in set_aside.iter().enumerate().take(n) {
        if i > 0 {
            let b = &t.toks[i - 1];
            place_before |= place_words.contains(b);
            thing_before |= thing_words.contains(b);
        }
        // "would it be possible to …": a frame the grammar reads as
        // nothing, not a reference; nor is the "it" of "put your back
        // into it" or "keep it between us".
        if t.rewritten_at(i) || *aside {
            continue;
        }
        let w = t.toks[i].as_str();
        let next = t.toks.get(i + 1).map(String::as_str).unwrap_or("");
        if w == "here" {
            unresolved =
                Some("\"here\": the fleet does not know where you are; name the place".into());
        } else if w == "there"
            && !matches!(next, "is" | "are" | "was" | "were" | "s")
            && !place_before
        {
            unresolved = Some("\"there\" has no place named before it; name the place".into());
        } else if OBJECT_PRONOUNS.contains(&w) && !thing_before {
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
