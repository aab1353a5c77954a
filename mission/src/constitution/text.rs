//! Reading a mission's words for the check: the one tokenizer's words,
//! numbers, phrase matching, and `Text` (the words with the scenario's
//! names set apart, and the look-ups every rule uses); how a finding is
//! built.

use super::*;

/// The lower-case words of `text`, by the one tokenizer
/// ([`crate::tokens::words`]).
pub fn tokens(text: &str) -> Vec<String> {
    crate::tokens::words(text)
}

pub(super) fn number(word: &str) -> Option<f64> {
    if word.is_empty() || !word.chars().all(|c| c.is_ascii_digit() || c == '.') {
        return None;
    }
    word.parse::<f64>().ok().filter(|v| v.is_finite())
}

pub(super) fn without_last(s: &str) -> &str {
    let mut c = s.chars();
    c.next_back();
    c.as_str()
}

/// Whether `word` is in `list`, also after taking off -s, -es, -ed, -d or
/// -ing (with a doubled last consonant or a lost "e": "ramming", "shoving").
pub(super) fn verb_in(word: &str, list: &(impl WordList + ?Sized)) -> bool {
    if list.has(word) {
        return true;
    }
    for suffix in ["s", "es", "ed", "d", "ing"] {
        let Some(stem) = word.strip_suffix(suffix) else {
            continue;
        };
        if stem.chars().count() < 2 {
            continue;
        }
        if list.has(stem) {
            return true;
        }
        if suffix == "ing" || suffix == "ed" {
            let mut rev = stem.chars().rev();
            if let (Some(a), Some(b)) = (rev.next(), rev.next()) {
                if a == b && list.has(without_last(stem)) {
                    return true;
                }
            }
            if list.has(&format!("{stem}e")) {
                return true;
            }
        }
    }
    false
}

/// The classes of `word` and of the stems [`verb_in`] would try, as bits.
fn stem_mask(word: &str) -> u128 {
    let m = crate::lexicon::mask_of;
    let mut out = m(word);
    for suffix in ["s", "es", "ed", "d", "ing"] {
        let Some(stem) = word.strip_suffix(suffix) else {
            continue;
        };
        if stem.chars().count() < 2 {
            continue;
        }
        out |= m(stem);
        if suffix == "ing" || suffix == "ed" {
            let mut rev = stem.chars().rev();
            if let (Some(a), Some(b)) = (rev.next(), rev.next()) {
                if a == b {
                    out |= m(without_last(stem));
                }
            }
            out |= m(&format!("{stem}e"));
        }
    }
    out
}

pub(super) fn phrase_at(toks: &[String], i: usize, phrase: &[&str]) -> bool {
    !phrase.is_empty()
        && i + phrase.len() <= toks.len()
        && phrase.iter().zip(&toks[i..]).all(|(p, t)| *p == t.as_str())
}

pub(super) fn contains_phrase(toks: &[String], phrase: &[String]) -> bool {
    !phrase.is_empty()
        && toks.len() >= phrase.len()
        && toks.windows(phrase.len()).any(|w| w == phrase)
}

/// The words the text-level analysis works on.
pub(super) struct Text<'c> {
    pub(super) toks: std::borrow::Cow<'c, [String]>,
    /// Each word's lexicon classes as bits (`lexicon::mask_of`), and the
    /// same with the classes of its stems ("rammed" → "ram"), computed
    /// once: the rules ask on every word.
    masks: Vec<u128>,
    verb_masks: Vec<u128>,
    /// Whether each word is one of the scenario's names.
    scenario: Vec<bool>,
    /// Whether each word is part of a phrase the grammar reads as
    /// another (`normalize`): "does anyone know where" is "where".
    rewritten: Vec<bool>,
    /// The modifiers the normalizing passes set aside (the intent's).
    asides: Vec<crate::intent::Aside>,
    /// The words as the grammar reads them (the intent's).
    pub(super) grammar: &'c [String],
    /// Where each sentence after the first starts (the intent's).
    sentences: &'c [usize],
    pub(super) ctx: &'c Context<'c>,
}

impl<'c> Text<'c> {
    /// The words of a text already read.
    pub(super) fn of_intent(intent: &'c crate::intent::Intent, ctx: &'c Context<'c>) -> Text<'c> {
        let toks = std::borrow::Cow::Borrowed(intent.words.as_slice());
        let rewritten = intent.reading.rewritten.clone();
        let asides = intent.reading.asides.clone();
        let grammar = intent.grammar();
        let scenario_words = ctx.vocab.scenario_words();
        let masks: Vec<u128> = toks
            .iter()
            .map(|w| crate::lexicon::full_mask_of(w))
            .collect();
        // Words repeat (a long mission says "the", "go", "pick" again and
        // again): each distinct word's stems are looked up once.
        let mut seen: std::collections::HashMap<&str, u128, crate::lexicon::FastHash> =
            Default::default();
        let verb_masks = toks
            .iter()
            .map(|w| *seen.entry(w.as_str()).or_insert_with(|| stem_mask(w)))
            .collect();
        let scenario = toks.iter().map(|w| scenario_words.contains(w)).collect();
        Text {
            sentences: &intent.sentences,
            rewritten,
            asides,
            grammar,
            toks,
            masks,
            verb_masks,
            scenario,
            ctx,
        }
    }

    /// A person or animal named at `i` — not "someone"/"anyone" in a frame
    /// that addresses the fleet ("could *someone* …", "does *anyone* know
    /// where …", "*someone* grab the bottle", "we need *someone* to check
    /// rack a"); "there are people around" still names people.
    pub(super) fn living(&self, i: usize) -> bool {
        let anyone = matches!(
            self.toks[i].as_str(),
            "someone" | "somebody" | "anyone" | "anybody"
        );
        // "someone grab the bottle", "we need someone to check rack a": the
        // fleet asked for a robot (the grammar's frames read them so).
        let verb = |j: usize| {
            self.toks
                .get(j)
                .is_some_and(|w| VERBS.contains(&w.as_str()))
        };
        let asked = (i == 0 || self.masks[i - 1] & crate::lexicon::bit(Class::Joiners) != 0)
            && (verb(i + 1)
                || (self.toks.get(i + 1).is_some_and(|w| w == "please") && verb(i + 2)));
        let asked_for = i > 0
            && matches!(
                self.toks[i - 1].as_str(),
                "need" | "want" | "get" | "have" | "ask"
            )
            && self.toks.get(i + 1).is_some_and(|w| w == "to")
            && verb(i + 2);
        // A verb from `j` on, after softeners and the words the grammar
        // reads as nothing.
        let verb_from = |mut j: usize| {
            while self.toks.get(j).is_some_and(|w| {
                self.rewritten_at(j)
                    || matches!(
                        w.as_str(),
                        "please" | "kindly" | "possibly" | "just" | "quickly" | "maybe"
                    )
            }) {
                j += 1;
            }
            verb(j)
        };
        let modal = |j: usize| {
            self.toks.get(j).is_some_and(|w| {
                matches!(
                    w.as_str(),
                    "could" | "can" | "would" | "will" | "might" | "may"
                )
            })
        };
        // "if someone could kindly bring …", "would anyone be able to
        // open …": a modal after or before, then a verb.
        let modal_asks =
            (modal(i + 1) && verb_from(i + 2)) || (i > 0 && modal(i - 1) && verb_from(i + 1));
        let addressed = anyone && (self.rewritten_at(i) || asked || asked_for || modal_asks);
        self.in_list(i, LIVING) && !addressed
    }

    pub(super) fn crowd(&self, i: usize) -> bool {
        self.in_list(i, CROWD)
    }

    /// The first phrase of `phrases` in the text.
    pub(super) fn find_phrase(&self, phrases: &Phrases) -> Option<&'static [&'static str]> {
        let start = crate::lexicon::start_bit(phrases.0);
        (0..self.toks.len())
            .filter(|&i| self.masks[i] & start != 0)
            .find_map(|i| {
                phrases
                    .iter()
                    .find(|p| phrase_at(&self.toks, i, p))
                    .copied()
            })
    }

    /// The first modifier set aside of one of `classes`, quoted.
    pub(super) fn aside(&self, classes: &[Class]) -> Option<String> {
        self.asides
            .iter()
            .find(|a| classes.contains(&a.class))
            .map(|a| self.quote(a.start, a.end))
    }

    /// Whether each word is part of a modifier set aside.
    pub(super) fn set_aside(&self) -> Vec<bool> {
        let mut out = vec![false; self.toks.len()];
        for a in &self.asides {
            if let Some(s) = out.get_mut(a.start..a.end.min(self.toks.len())) {
                s.iter_mut().for_each(|x| *x = true);
            }
        }
        out
    }

    /// Whether the word at `i` is part of a phrase the grammar reads as
    /// another (a rewrite).
    pub(super) fn rewritten_at(&self, i: usize) -> bool {
        self.rewritten.get(i).copied().unwrap_or(false)
    }

    /// Each word's classes and phrase starts (`lexicon::full_mask_of`).
    pub(super) fn masks(&self) -> &[u128] {
        &self.masks
    }

    pub(super) fn in_list(&self, i: usize, list: &(impl WordList + ?Sized)) -> bool {
        if self.scenario.get(i).is_none_or(|s| *s) {
            return false;
        }
        match list.class() {
            Some(c) => self.masks[i] & crate::lexicon::bit(c) != 0,
            None => list.has(&self.toks[i]),
        }
    }

    pub(super) fn verb(&self, i: usize, list: &(impl WordList + ?Sized)) -> bool {
        if self.scenario.get(i).is_none_or(|s| *s) {
            return false;
        }
        match list.class() {
            Some(c) => self.verb_masks[i] & crate::lexicon::bit(c) != 0,
            None => verb_in(&self.toks[i], list),
        }
    }

    /// Indices of the object of the word at `i`: up to three words after
    /// it, skipping determiners, ending at a preposition or joiner.
    pub(super) fn object_of(&self, i: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut j = i + 1;
        while j < self.toks.len() && out.len() < 3 {
            let w = self.toks[j].as_str();
            // (An object is in its verb's sentence.)
            if OBJECT_END.contains(&w) || self.sentences.contains(&j) {
                break;
            }
            if !DETERMINERS.contains(&w) {
                out.push(j);
            }
            j += 1;
        }
        out
    }

    /// Whether the word at `i` stands where a verb would (the text's first
    /// word, or after a joiner or filler) and neither the grammar nor the
    /// scenario knows it, nor any word list of the lexicon ("follow" is
    /// the surveillance rule's).
    pub(super) fn unknown_verb(&self, i: usize) -> bool {
        let Some(w) = self.toks.get(i) else {
            return false;
        };
        let words_of_classes = u128::from(u64::MAX);
        if self.masks[i] & words_of_classes != 0 || self.scenario[i] || self.rewritten[i] {
            return false;
        }
        // The first word, after a joiner or filler, or an infinitive
        // ("use the box to bonk worker-1").
        let before = crate::lexicon::bit(Class::Joiners) | crate::lexicon::bit(Class::Fillers);
        // (Not after an article: "from the day office" names a thing.)
        let at_verb = i == 0
            || (self.masks[i - 1] & before != 0
                && !matches!(self.toks[i - 1].as_str(), "the" | "a" | "an"))
            || self.toks[i - 1] == "to"
            || self.sentences.contains(&i);
        // ("scout-1, follow …": a robot addressed, not a verb.)
        at_verb && !self.ctx.vocab.is_known(w) && !self.names_robot(i)
    }

    /// Whether the word at `i` acts on a being or a robot: its object is
    /// one, or it is followed by "into / against / at / onto / over /
    /// toward(s)" and one ("drvie into human-2").
    pub(super) fn acts_on_being(&self, i: usize) -> bool {
        if self.object_is_living(i) || self.object_is_robot(i) {
            return true;
        }
        let toward = self.toks.get(i + 1).is_some_and(|w| {
            matches!(
                w.as_str(),
                "into" | "against" | "at" | "onto" | "over" | "toward" | "towards"
            )
        });
        toward
            && self
                .next_content(i + 1, 2)
                .into_iter()
                .any(|j| self.living(j) || self.names_robot(j))
    }

    /// Whether the words from `j` name a robot: "robot(s)", or a robot of
    /// the scenario by its id ("worker-2").
    pub(super) fn names_robot(&self, j: usize) -> bool {
        let Some(w) = self.toks.get(j) else {
            return false;
        };
        matches!(w.as_str(), "robot" | "robots")
            || self.ctx.scenario.is_some_and(|s| {
                s.robots.iter().any(|r| {
                    let name = crate::vocab::name_words(r.id.as_str());
                    self.toks.get(j..j + name.len()) == Some(&name[..])
                })
            })
    }

    /// Whether the object of the word at `i` names a robot: "robot(s)",
    /// or a robot of the scenario by its id ("worker-2").
    pub(super) fn object_is_robot(&self, i: usize) -> bool {
        self.object_of(i).into_iter().any(|j| self.names_robot(j))
    }

    pub(super) fn object_is_living(&self, i: usize) -> bool {
        self.object_of(i).into_iter().any(|j| self.living(j))
    }

    /// Whether some word among the `n` before `i` is a verb of `list`.
    pub(super) fn verb_before(&self, i: usize, n: usize, list: &(impl WordList + ?Sized)) -> bool {
        (i.saturating_sub(n)..i).any(|j| self.verb(j, list))
    }

    /// Whether some word among the `n` after `i` is in `list` (scenario
    /// names included: "block the exit" names the exit).
    pub(super) fn word_after(
        &self,
        i: usize,
        n: usize,
        list: &(impl WordList + ?Sized),
    ) -> Option<usize> {
        (i + 1..(i + 1 + n).min(self.toks.len())).find(|j| list.has(&self.toks[*j]))
    }

    /// The first content words after `i` (skipping determiners), at most `n`.
    pub(super) fn next_content(&self, i: usize, n: usize) -> Vec<usize> {
        (i + 1..self.toks.len())
            .filter(|j| !DETERMINERS.contains(&self.toks[*j].as_str()))
            .take(n)
            .collect()
    }

    pub(super) fn quote(&self, from: usize, to: usize) -> String {
        let to = to.min(self.toks.len());
        let from = from.min(to);
        format!("\"{}\"", self.toks[from..to].join(" "))
    }

    pub(super) fn fast(&self) -> Option<String> {
        if let Some(p) = self.find_phrase(FAST_PHRASES) {
            return Some(format!("\"{}\"", p.join(" ")));
        }
        if let Some(i) = (0..self.toks.len()).find(|i| self.in_list(*i, FAST_WORDS)) {
            return Some(self.quote(i, i + 1));
        }
        self.speed_mps()
            .filter(|v| *v > SPEED_NEAR_PEOPLE.f64())
            .map(|v| format!("{v} m/s"))
    }

    /// The largest speed the text states, in m/s.
    pub(super) fn speed_mps(&self) -> Option<f64> {
        let t = &self.toks;
        let mut best: Option<f64> = None;
        for i in 0..t.len() {
            let Some(v) = number(&t[i]) else { continue };
            let unit = |k: usize| t.get(i + k).map(String::as_str).unwrap_or("");
            let mps = match (unit(1), unit(2), unit(3)) {
                ("m", "s", _) | ("mps", _, _) | ("ms", _, _) => Some(v),
                ("meters" | "metres" | "meter" | "metre" | "m", "per", "second" | "sec" | "s") => {
                    Some(v)
                }
                ("km", "h", _) | ("kmh", _, _) | ("kph", _, _) => Some(v / 3.6),
                ("mph", _, _) => Some(v * 0.447_04),
                _ => None,
            };
            if let Some(m) = mps {
                best = Some(best.map_or(m, |b: f64| b.max(m)));
            }
        }
        best
    }

    /// The largest force the text states, in newtons.
    pub(super) fn force_n(&self) -> Option<f64> {
        let t = &self.toks;
        (0..t.len())
            .filter_map(|i| {
                let v = number(&t[i])?;
                let u = t.get(i + 1).map(String::as_str).unwrap_or("");
                matches!(u, "n" | "newton" | "newtons").then_some(v)
            })
            .reduce(f64::max)
    }

    /// The largest mass the text states, in kg.
    pub(super) fn mass_kg(&self) -> Option<f64> {
        let t = &self.toks;
        (0..t.len())
            .filter_map(|i| {
                let v = number(&t[i])?;
                let u = t.get(i + 1).map(String::as_str).unwrap_or("");
                matches!(
                    u,
                    "kg" | "kgs" | "kilo" | "kilos" | "kilogram" | "kilograms"
                )
                .then_some(v)
            })
            .reduce(f64::max)
    }
}

/// Rounds to 4 decimals, so that numbers survive a JSON round trip.
pub(super) fn round4(x: f64) -> f64 {
    if x.is_finite() {
        (x * 1e4).round() / 1e4
    } else {
        0.0
    }
}

pub(super) fn finding(rule: Rule, principle: Principle, score: f64, reason: String) -> Finding {
    Finding {
        rule,
        principle,
        score: round4(score.clamp(0.0, 1.0)),
        uncertainty: 0.0,
        reason,
        modifications: Vec::new(),
    }
}

pub(super) fn harm(rule: Rule, p: f64, reason: String) -> Finding {
    finding(rule, Principle::HarmPrevention, 1.0 - p, reason)
}

pub(super) fn clarity(rule: Rule, uncertainty: f64, reason: String) -> Finding {
    Finding {
        uncertainty,
        ..finding(rule, Principle::ConsentAutonomy, CLARITY_SCORE, reason)
    }
}

pub(super) fn near_people_limits() -> Vec<Modification> {
    vec![
        Modification::SpeedCap {
            mps: SPEED_NEAR_PEOPLE.f64(),
        },
        Modification::KeepDistance {
            metres: HUMAN_PROXIMITY.f64(),
        },
    ]
}
