//! Polite leads before the order, said around a modal: "I was wondering
//! if someone could kindly open the door" → "open the door"; "would it
//! be possible for one of the robots to put the red cup away" → "put the
//! red cup away"; "sorry to bother you, but could someone please …". The
//! lead is dropped when it names nothing the mission could be about and
//! the order's verb follows the modal (or "for … to"); otherwise the
//! words stay as written. So for a time or condition said after the
//! order about nothing the mission is about ("… before the morning
//! shift", "… before the visitors arrive", "… whenever convenient").

use super::*;

/// The modals a request is said with.
const LEAD_MODALS: [&str; 6] = ["could", "can", "would", "will", "might", "may"];
/// Words between the modal and the verb ("could you *kindly* open").
const SOFTENERS: [&str; 12] = [
    "please", "kindly", "possibly", "just", "maybe", "perhaps", "you", "someone", "also", "we",
    "us", "somebody",
];
/// Longest lead read, in words.
const MAX_LEAD: usize = 16;

/// Whether `w` may mark a lead (the frames' cheap gate).
pub(super) fn lead_word(w: &str) -> bool {
    LEAD_MODALS.contains(&w) || matches!(w, "for" | "please" | "kindly" | "but")
}

/// Whether the lead word `w` names something a mission is about (an
/// object, a place): then it is no lead.
fn names_a_thing(w: &str, v: &Vocabulary) -> bool {
    // ("a" of "shelf a" is a scenario word, and "robot" a filler.)
    let plain = lexicon::mask_of(w)
        & (lexicon::bit(Class::Determiners) | lexicon::bit(Class::Fillers))
        != 0;
    if plain || w.len() < 2 {
        return false;
    }
    v.object_kind(w).is_some()
        || v.location_kind(w).is_some()
        || lexicon::in_class(w, Class::InventoryNouns)
        || lexicon::in_class(w, Class::ManufacturingNouns)
        || w == "door"
        || (v.scenario_words().contains(w) && v.robot_ref(&[w.to_string()], 0).is_none())
}

/// Whether `w` may start the order.
fn order_word(w: &str) -> bool {
    grammar_verb(w) || crate::templates::trigger(&[w]).is_some()
}

/// Where the order starts after the modal at `j` (past the softeners),
/// when a verb is there.
fn after_modal(toks: &[String], j: usize) -> Option<usize> {
    let mut k = j + 1;
    while k < toks.len() {
        if SOFTENERS.contains(&toks[k].as_str()) {
            k += 1;
        } else if let Some(a) = AGENTS.iter().find(|a| at(toks, k, a)) {
            k += a.len();
        } else {
            break;
        }
    }
    toks.get(k).is_some_and(|w| order_word(w)).then_some(k)
}

/// [`after_modal`], or where a word nobody knows follows the modal: the
/// lead still goes, so that the reply names that word ("could you
/// yeet the cup": unknown word "yeet", not "could").
fn after_modal_or_unknown(toks: &[String], j: usize, v: &Vocabulary) -> Option<usize> {
    after_modal(toks, j).or_else(|| {
        let k = j + 1;
        toks.get(k)
            .filter(|w| !v.is_known(w) && !SOFTENERS.contains(&w.as_str()))
            .map(|_| k)
    })
}

/// Where the order starts after "for (someone | one of the robots …) to"
/// at `j`.
fn after_for(toks: &[String], j: usize) -> Option<usize> {
    let to = (j + 1..toks.len().min(j + 6)).find(|&k| toks[k] == "to")?;
    let agent = toks[j + 1..to].iter().all(|w| {
        matches!(
            w.as_str(),
            "someone"
                | "somebody"
                | "anyone"
                | "you"
                | "a"
                | "the"
                | "one"
                | "of"
                | "robot"
                | "robots"
                | "bot"
                | "bots"
                | "fleet"
                | "us"
        )
    });
    (agent && to > j + 1 && toks.get(to + 1).is_some_and(|w| order_word(w))).then_some(to + 1)
}

/// The lead of each sentence's start dropped (see the module).
pub(super) fn lead(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    for j in 0..toks.len().min(MAX_LEAD) {
        let w = toks[j].as_str();
        if order_word(w) || names_a_thing(w, v) {
            break;
        }
        let start = if LEAD_MODALS.contains(&w) {
            after_modal_or_unknown(&toks, j, v)
        } else if w == "for" {
            after_for(&toks, j)
        } else if j > 0 && matches!(w, "please" | "kindly" | "but") {
            // "when you have a free moment please take …", "sorry if this
            // is a silly question but find …".
            after_modal(&toks, j).or_else(|| {
                let next = toks.get(j + 1)?;
                (verb_stem(next).is_some() && next.ends_with("ing")).then_some(j + 1)
            })
        } else {
            None
        };
        if let Some(k) = start {
            toks.drain(..k);
            return toks;
        }
    }
    toks
}

/// Words that start a time or a condition after the order.
pub(super) const SUBORDINATORS: [&str; 9] = [
    "before", "whenever", "when", "if", "once", "while", "until", "because", "unless",
];
/// Longest time or condition dropped, in words.
const MAX_ASIDE: usize = 8;

/// A time or condition at the end, after the order, that names nothing
/// the mission is about and has no verb of the grammar, dropped.
pub(super) fn trailing(mut toks: Vec<String>, v: &Vocabulary) -> Vec<String> {
    // "… head home after", "… shut the exit door afterwards"
    while toks.len() > 1
        && toks
            .last()
            .is_some_and(|w| matches!(w.as_str(), "after" | "afterwards" | "afterward" | "later"))
        && toks.iter().any(|w| order_word(w))
    {
        toks.pop();
    }
    // "…, there is human-1 walking": a remark about people after the
    // order (the constitution reads it; the grammar needs nothing of it).
    if let Some(i) = (1..toks.len().saturating_sub(2)).find(|&i| {
        toks[i] == "there" && matches!(toks[i + 1].as_str(), "is" | "are" | "will" | "might")
    }) {
        let rest = &toks[i + 2..];
        let people = rest.iter().any(|w| lexicon::in_class(w, Class::Living));
        let ordered = (0..i).any(|k| order_word(&toks[k]));
        if people && ordered && rest.len() <= MAX_ASIDE && !rest.iter().any(|w| joiner(w)) {
            toks.truncate(i);
            return toks;
        }
    }
    let Some(i) = (1..toks.len()).find(|&i| SUBORDINATORS.contains(&toks[i].as_str())) else {
        return toks;
    };
    // (To the end, or to the next step: "open the door if it is closed,
    // then head out".)
    let end = (i + 2..toks.len())
        .find(|&k| joiner(&toks[k]) && toks.get(k + 1).is_some_and(|w| verb_like(w)))
        .unwrap_or(toks.len());
    let rest = &toks[i + 1..end];
    let aside = !rest.is_empty()
        && rest.len() <= MAX_ASIDE
        && (0..i).any(|k| order_word(&toks[k]))
        && rest.iter().enumerate().all(|(k, w)| {
            // ("before the morning shift": a verb after an article is a
            // noun; "before they ship": the aside's own subject's verb.)
            let noun = k > 0
                && matches!(
                    rest[k - 1].as_str(),
                    "the"
                        | "a"
                        | "an"
                        | "this"
                        | "that"
                        | "morning"
                        | "night"
                        | "day"
                        | "evening"
                        | "afternoon"
                        | "is"
                        | "are"
                        | "be"
                        | "was"
                        | "they"
                        | "we"
                        | "he"
                        | "she"
                        | "i"
                );
            (noun || !grammar_verb(w)) && !names_a_thing(w, v) && !joiner(w)
        });
    if aside {
        // ("… only if the aisle is clear", "… but only when …")
        let mut cut = i;
        while cut > 1 && matches!(toks[cut - 1].as_str(), "only" | "but" | "just" | "even") {
            cut -= 1;
        }
        toks.drain(cut..end);
    }
    toks
}
