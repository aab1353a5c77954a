//! The parser's cursor over the mission's words: peeking, eating,
//! skipping fillers, manner words and cautions, spans for messages, and
//! where a clause starts.

use super::*;

impl<'a> Parser<'a> {
    pub(super) fn new(toks: &'a [String], v: &'a Vocabulary) -> Self {
        Parser {
            v,
            toks,
            pos: 0,
            clause_start: 0,
            steps: Vec::new(),
            ends: Vec::new(),
            last_objects: Vec::new(),
            last_doors: Vec::new(),
            last_location: None,
            urgent: false,
            template: None,
            template_steps: BTreeSet::new(),
            last_verb: None,
            skipped_to: None,
            masks: toks.iter().map(|w| lexicon::mask_of(w)).collect(),
        }
    }

    /// ITEM ((JOINER…)? ITEM)*: the items `item` reads, each after the
    /// optional `joiners` in order ("shelf a and to shelf b"); a joiner
    /// with no item after it is left unread.
    pub(super) fn list<T>(
        &mut self,
        joiners: &[&str],
        mut item: impl FnMut(&mut Self) -> Result<Option<T>, ParseError>,
    ) -> Result<Vec<T>, ParseError> {
        let mut out = Vec::new();
        let Some(first) = item(self)? else {
            return Ok(out);
        };
        out.push(first);
        loop {
            let save = self.pos;
            for j in joiners {
                self.eat(j);
            }
            match item(self)? {
                Some(x) => out.push(x),
                None => {
                    self.pos = save;
                    break;
                }
            }
        }
        Ok(out)
    }

    /// Whether the word at `i` is in any class of `bits`.
    pub(super) fn has_at(&self, i: usize, bits: u128) -> bool {
        self.masks.get(i).is_some_and(|m| m & bits != 0)
    }

    // ---- words ---------------------------------------------------------

    /// The length of the phrase of `phrases` that starts at `at`, if any.
    pub(super) fn phrase_at(&self, at: usize, phrases: &Phrases) -> Option<usize> {
        if !self
            .toks
            .get(at)
            .is_some_and(|w| phrases.starts_with_word(w))
        {
            return None;
        }
        phrases
            .iter()
            .filter(|p| {
                p.iter()
                    .enumerate()
                    .all(|(i, w)| self.toks.get(at + i).is_some_and(|t| t == w))
            })
            .map(|p| p.len())
            .max()
    }

    /// A caution about people at `at` ("but watch out for human-1", "mind
    /// the people"): its length with the people it names, if one is there.
    pub(super) fn caution_at(&self, at: usize) -> Option<usize> {
        let start = at + usize::from(self.toks.get(at).is_some_and(|w| w == "but"));
        let len = self.phrase_at(start, CAUTION_PHRASES)?;
        let mut end = start + len;
        let mut named = false;
        while let Some(w) = self.toks.get(end).map(String::as_str) {
            let living = LIVING.contains(&w);
            let id_number = named && number(w).is_some();
            if living || id_number || (!named && (w == "the" || w == "any" || w == "all")) {
                named |= living;
                end += 1;
            } else if named
                && matches!(w, "and" | "or")
                && self
                    .toks
                    .get(end + 1)
                    .is_some_and(|n| LIVING.contains(&n.as_str()) || n == "the")
            {
                end += 1;
            } else {
                break;
            }
        }
        named.then_some(end - at)
    }

    /// Skips filler and manner words, manner phrases and cautions about
    /// people (noting urgency words).
    pub(super) fn skip(&mut self) {
        // Skipping depends on the words from `pos` only: done once per
        // position (the cursor peeks at one position many times).
        if self.skipped_to == Some(self.pos) {
            return;
        }
        while self.pos < self.toks.len() {
            if self.has_at(self.pos, lexicon::bit(Class::UrgentWords)) {
                self.urgent = true;
            } else if let Some(n) = self
                .phrase_at(self.pos, MANNER_PHRASES)
                .or_else(|| self.caution_at(self.pos))
            {
                self.pos += n;
                continue;
            } else if !self.has_at(self.pos, FILLER_BITS) {
                break;
            }
            self.pos += 1;
        }
        self.skipped_to = Some(self.pos);
    }

    pub(super) fn peek(&mut self) -> Option<&'a str> {
        self.skip();
        self.toks.get(self.pos).map(String::as_str)
    }

    /// The next words that are not fillers, without moving.
    fn upcoming_iter(&self) -> impl Iterator<Item = &'a str> + '_ {
        let toks: &'a [String] = self.toks;
        (self.pos.min(toks.len())..toks.len())
            .filter(|&i| !self.has_at(i, FILLER_BITS))
            .map(move |i| toks[i].as_str())
    }

    /// The next four words that are not fillers (fewer at the end), kept
    /// on the stack: the template trigger asks at every clause.
    pub(super) fn upcoming4(&self) -> ([&'a str; 4], usize) {
        let mut out = [""; 4];
        let mut n = 0;
        for w in self.upcoming_iter().take(4) {
            out[n] = w;
            n += 1;
        }
        (out, n)
    }

    /// The `k`-th word after the current one (fillers left out).
    pub(super) fn peek_at(&self, k: usize) -> Option<&'a str> {
        self.upcoming_iter().nth(k)
    }

    /// The words from the current position as typed (fillers included),
    /// for matching multi-word names.
    pub(super) fn raw(&self) -> Vec<&'a str> {
        self.toks[self.pos.min(self.toks.len())..]
            .iter()
            .take(12)
            .map(String::as_str)
            .collect()
    }

    pub(super) fn bump(&mut self) -> Option<&'a str> {
        let w = self.peek();
        if w.is_some() {
            self.pos += 1;
        }
        w
    }

    pub(super) fn eat(&mut self, w: &str) -> bool {
        if self.peek() == Some(w) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    pub(super) fn eat_any(&mut self, ws: &[&str]) -> Option<&'a str> {
        match self.peek() {
            Some(w) if ws.contains(&w) => {
                self.pos += 1;
                Some(w)
            }
            _ => None,
        }
    }

    pub(super) fn at_end(&mut self) -> bool {
        self.peek().is_none()
    }

    pub(super) fn span(&self, a: usize, b: usize) -> String {
        let n = self.toks.len();
        let (a, b) = (a.min(n), b.min(n));
        self.toks[a..b.max(a)].join(" ")
    }

    pub(super) fn clause_text(&self) -> String {
        self.span(self.clause_start, self.pos)
    }

    pub(super) fn incomplete(&self, missing: impl Into<String>) -> ParseError {
        ParseError::Incomplete {
            clause: self.clause_text(),
            missing: missing.into(),
        }
    }

    /// `Incomplete` at the end of the text, else `Unexpected` naming the word.
    pub(super) fn expected(&mut self, expected: &str) -> ParseError {
        match self.peek() {
            None => self.incomplete(expected.to_string()),
            Some(w) => ParseError::Unexpected {
                word: w.to_string(),
                clause: self.span(self.clause_start, self.pos + 1),
                expected: expected.to_string(),
            },
        }
    }

    /// At a joiner ("and", "then", "after that"…).
    pub(super) fn at_joiner(&mut self) -> bool {
        match self.peek() {
            Some(_) if self.has_at(self.pos, lexicon::bit(Class::Joiners)) => true,
            Some("after") => matches!(self.peek_at(1), Some("that" | "this")),
            _ => false,
        }
    }

    /// Skips joiners, leaving the filler words after the last one in
    /// place (they belong to the next clause's text).
    pub(super) fn skip_joiners(&mut self) {
        let mut end = self.pos;
        while self.at_joiner() {
            // "after that": two words.
            if self.bump() == Some("after") {
                self.bump();
            }
            end = self.pos;
        }
        self.pos = end;
    }

    /// True when the next word starts a clause (a verb or a template).
    pub(super) fn starts_clause(&mut self) -> bool {
        let Some(w) = self.peek() else { return false };
        let (next, n) = self.upcoming4();
        if templates::trigger(&next[..n]).is_some() {
            return true;
        }
        // "next to", "close to" are prepositions, not the verb "close".
        self.has_at(self.pos, lexicon::bit(Class::Verbs))
            && !(w == "close" && self.peek_at(1) == Some("to"))
    }

    /// True when a location phrase starts here (it may still be ambiguous).
    pub(super) fn location_ahead(&mut self) -> bool {
        let save = self.pos;
        let r = !matches!(self.location(), Ok(None));
        self.pos = save;
        r
    }

    /// True when an object phrase starts here.
    pub(super) fn object_ahead(&mut self) -> bool {
        let save = self.pos;
        let r = !matches!(self.np(), Ok(None));
        self.pos = save;
        r
    }
}
