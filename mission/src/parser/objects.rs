//! Object phrases: noun phrases with colours, kinds, counts, places and
//! pronouns, and their resolution to the scenario's objects (or the
//! ambiguity and not-found replies).

use super::*;

impl<'a> Parser<'a> {
    // ---- objects -----------------------------------------------------------

    /// NP ((and)? NP)*.
    pub(super) fn object_list(&mut self) -> Result<Vec<Selector>, ParseError> {
        self.list(&["and"], Self::np)
    }

    /// An object phrase:
    /// pronoun | [a|any|all|every|both|NUMBER] [nearest|farthest]
    /// (OBJECT-ID | ADJECTIVE* (KIND | item | thing | one …)) FILTER*,
    /// where FILTER is (in|on|at|near|by|from|next to|…) PLACE or
    /// (nearest|closest) to PLACE.
    pub(super) fn np(&mut self) -> Result<Option<Selector>, ParseError> {
        let save = self.pos;
        let start = self.pos;
        self.skip();
        let mut sel = Selector {
            start,
            end: start,
            pronoun: None,
            count: Count::The,
            farthest: false,
            superlative: false,
            near_to: None,
            next_to: None,
            not_at: Vec::new(),
            except: Vec::new(),
            adjs: Vec::new(),
            kind: None,
            id: None,
            filters: Vec::new(),
            other: false,
        };
        // Pronouns: it, them, all/both/each of them.
        let noun_next = self.peek_at(1).is_some_and(|x| {
            self.v.object_kind(x).is_some()
                || GENERIC_NOUNS.contains(&x)
                || self.v.is_object_adjective(x)
        });
        match self.peek() {
            Some("it") => sel.pronoun = Some(Pronoun::It),
            // "those cups", "that brown box": a determiner, not a pronoun.
            Some("those" | "these" | "that" | "this") if noun_next => {
                self.pos += 1;
            }
            Some(w) if PRONOUNS.contains(&w) => sel.pronoun = Some(Pronoun::Them),
            Some(w @ ("all" | "both" | "each"))
                if self.peek_at(1) == Some("of") && self.peek_at(2) == Some("them") =>
            {
                self.bump();
                self.bump();
                sel.pronoun = Some(if w == "both" {
                    Pronoun::Both
                } else {
                    Pronoun::Them
                });
            }
            _ => {}
        }
        if sel.pronoun.is_some() {
            self.pos += 1;
            sel.end = self.pos;
            return Ok(Some(sel));
        }
        let mut quantified = false;
        while let Some(w) = self.peek() {
            if INDEFINITES.contains(&w) {
                sel.count = Count::Indef;
            } else if matches!(w, "all" | "every" | "each") {
                sel.count = Count::All;
                self.pos += 1;
                self.eat("of");
                quantified = true;
                continue;
            } else if w == "both" {
                sel.count = Count::Both;
                self.pos += 1;
                self.eat("of");
                quantified = true;
                continue;
            } else if matches!(w, "other" | "others") && !self.last_objects.is_empty() {
                sel.other = true;
            } else if SUPERLATIVES.contains(&w) && self.peek_at(1) != Some("to") {
                sel.superlative = true;
                sel.farthest = matches!(w, "farthest" | "furthest");
            } else if let Some(n) = number(w) {
                // "one" alone is a noun ("the red one"), not a count.
                let next = self.peek_at(1);
                let noun_follows = next.is_some_and(|x| {
                    self.v.object_kind(x).is_some()
                        || GENERIC_NOUNS.contains(&x)
                        || self.v.is_object_adjective(x)
                        || SUPERLATIVES.contains(&x)
                });
                if !noun_follows {
                    break;
                }
                sel.count = Count::N(n);
            } else {
                break;
            }
            quantified = true;
            self.pos += 1;
        }
        if let Some((o, n)) = self.v.match_object(&self.raw()) {
            self.pos += n;
            sel.id = Some(o);
        } else {
            while let Some(w) = self.peek() {
                if self.v.object_kind(w).is_none()
                    && self.v.is_object_adjective(w)
                    && !GENERIC_NOUNS.contains(&w)
                {
                    sel.adjs.push(w.to_string());
                    self.pos += 1;
                } else {
                    break;
                }
            }
            let w = self.peek();
            if let Some((kind, plural)) = w.and_then(|w| self.v.object_kind(w)) {
                self.pos += 1;
                sel.kind = Some(kind);
                if plural && !quantified {
                    sel.count = Count::All;
                }
            } else if let Some(g) = w.filter(|w| GENERIC_NOUNS.contains(w)) {
                self.pos += 1;
                if !quantified && (g.ends_with('s') || matches!(g, "everything" | "stuff")) {
                    sel.count = Count::All;
                }
            } else if sel.adjs.is_empty() {
                if quantified {
                    return Err(
                        self.expected("which objects (a kind such as \"cup\", or \"items\")")
                    );
                }
                self.pos = save;
                return Ok(None);
            }
            // "cup 7": a number after the kind names an id that does not exist.
            if let (Some(kind), Some(n)) = (
                &sel.kind,
                self.peek()
                    .filter(|w| w.bytes().all(|b| b.is_ascii_digit())),
            ) {
                let phrase = format!("{kind} {n}");
                let ids: Vec<&str> = self
                    .v
                    .objects()
                    .iter()
                    .filter(|o| &o.kind == kind)
                    .map(|o| o.id.as_str())
                    .collect();
                return Err(ParseError::NotFound {
                    reason: format!(
                        "there is no {kind}-{n}; the {} are {}",
                        vocab::plural(kind),
                        ids.join(", ")
                    ),
                    phrase,
                });
            }
        }
        // Filters.
        loop {
            let before = self.pos;
            let mut not = false;
            if self.eat_any(&["that", "which"]).is_some() {
                self.eat_any(&["is", "are"]);
                not = self.eat_any(&["not"]).is_some();
            }
            let at = self.pos;
            let near_to = matches!(self.peek(), Some(w) if SUPERLATIVES.contains(&w))
                && self.peek_at(1) == Some("to");
            let prep: Option<String> = if near_to {
                let w = self.bump().unwrap_or_default();
                self.bump();
                Some(w.to_string())
            } else if matches!(self.peek(), Some("next" | "close")) && self.peek_at(1) == Some("to")
            {
                self.bump();
                self.bump();
                Some("near".into())
            } else if self.peek() == Some("on")
                && self.peek_at(1) == Some("top")
                && self.peek_at(2) == Some("of")
            {
                self.bump();
                self.bump();
                self.bump();
                Some("on".into())
            } else {
                self.eat_any(FILTER_PREPOSITIONS).map(String::from)
            };
            let Some(prep) = prep else {
                // "the brown box that isn't box 3": not that object.
                if not && self.exception(&mut sel)? {
                    continue;
                }
                self.pos = before;
                break;
            };
            match self.location()? {
                Some(ls) if near_to => {
                    sel.superlative = true;
                    sel.farthest = matches!(prep.as_str(), "farthest" | "furthest");
                    sel.near_to = ls.first().copied();
                }
                Some(ls) if not => sel.not_at.push(ls),
                Some(ls) => sel.filters.push((prep, ls, at)),
                // "the book next to the bottle": near one object.
                None if sel.next_to.is_none()
                    && matches!(prep.as_str(), "near" | "by" | "beside") =>
                {
                    let inner = self.np()?;
                    match inner {
                        Some(inner) if inner.pronoun.is_none() => {
                            match self.resolve(&inner, false)?[..] {
                                [o] => sel.next_to = Some(o),
                                _ => {
                                    self.pos = before;
                                    break;
                                }
                            }
                        }
                        _ => {
                            self.pos = before;
                            break;
                        }
                    }
                }
                None => {
                    self.pos = before;
                    break;
                }
            }
        }
        // "everything on rack d except the blue box"
        if self.peek() == Some("except") {
            let before = self.pos;
            self.bump();
            if !self.exception(&mut sel)? {
                self.pos = before;
            }
        }
        sel.end = self.pos;
        Ok(Some(sel))
    }

    /// Objects left out of `sel` ("except the red one and box 2"): each
    /// phrase means every object it fits, of `sel`'s kind unless it names
    /// one. False, with nothing read, when no object phrase follows.
    fn exception(&mut self, sel: &mut Selector) -> Result<bool, ParseError> {
        let mut any = false;
        let mut back = self.pos;
        loop {
            let ex = match self.np()? {
                Some(ex) if ex.pronoun.is_none() => ex,
                _ => {
                    self.pos = back;
                    return Ok(any);
                }
            };
            let mut ex = ex;
            if ex.kind.is_none() && ex.id.is_none() {
                ex.kind = sel.kind.clone();
            }
            if ex.id.is_none() {
                ex.count = Count::All;
            }
            sel.except.extend(self.resolve(&ex, false)?);
            any = true;
            let more = matches!(self.peek(), Some("and" | "or"))
                && self
                    .peek_at(1)
                    .is_some_and(|w| !crate::vocab::VERBS.contains(&w));
            if !more {
                return Ok(true);
            }
            back = self.pos;
            self.bump();
        }
    }

    /// The objects a phrase means, or why it means none or several.
    pub(super) fn resolve(&mut self, s: &Selector, grasp: bool) -> Result<Vec<usize>, ParseError> {
        let phrase = self.span(s.start, s.end);
        let v = self.v;
        let chosen = if let Some(p) = s.pronoun {
            let mut last = self.last_objects.clone();
            // "pick up part 1, then part 2, then bring them both": "them"
            // after one object named is what is held.
            if matches!(p, Pronoun::Them | Pronoun::Both) && last.len() == 1 {
                let mut held: Vec<usize> = self.ends.iter().filter_map(|e| e.held).collect();
                // (In the order they were picked up.)
                held.sort_by_key(|&o| {
                    let id = &v.objects()[o].id;
                    self.steps
                        .iter()
                        .position(|s| s.action == Action::PickUp && s.target.as_ref() == Some(id))
                });
                if held.len() > 1 && held.contains(&last[0]) {
                    last = held;
                }
            }
            if last.is_empty() {
                return Err(
                    self.incomplete(format!("what {phrase:?} refers to (name the object first)"))
                );
            }
            match p {
                Pronoun::It if last.len() > 1 => {
                    return Err(ParseError::Ambiguous {
                        phrase,
                        candidates: last.iter().map(|&o| self.candidate(o)).collect(),
                    })
                }
                Pronoun::Both if last.len() != 2 => {
                    return Err(ParseError::NotFound {
                        phrase,
                        reason: format!(
                            "\"both\" needs two objects, the last phrase named {}",
                            last.len()
                        ),
                    })
                }
                _ => last,
            }
        } else {
            let reference = s
                .near_to
                .or_else(|| {
                    s.filters
                        .last()
                        .and_then(|(_, ls, _)| (ls.len() == 1).then(|| ls[0]))
                })
                .or_else(|| self.reference());
            // "the other one": of the kind of the objects named last, not
            // one of them.
            let last = &self.last_objects;
            let other_kind = |o: usize| {
                !s.other
                    || (!last.contains(&o)
                        && (s.kind.is_some()
                            || last
                                .iter()
                                .any(|&l| v.objects()[l].kind == v.objects()[o].kind)))
            };
            let neighbour = |a: usize, b: usize| {
                let (p, q) = (v.objects()[a].position, v.objects()[b].position);
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
            };
            let mut cands: Vec<usize> = (0..v.objects().len())
                .filter(|&o| {
                    let obj = &v.objects()[o];
                    other_kind(o)
                        && s.id.is_none_or(|i| i == o)
                        && s.kind.as_ref().is_none_or(|k| &obj.kind == k)
                        && s.adjs.iter().all(|a| {
                            vocab::same_colour(&obj.colour, a) || obj.qualifiers.contains(a)
                        })
                        && s.filters
                            .iter()
                            .all(|(_, ls, _)| ls.iter().any(|&l| v.object_is_at(o, l)))
                        && s.next_to
                            .is_none_or(|r| r != o && neighbour(o, r) <= NEIGHBOUR_M)
                        && !s
                            .not_at
                            .iter()
                            .any(|ls| ls.iter().any(|&l| v.object_is_at(o, l)))
                        && !s.except.contains(&o)
                })
                .collect();
            if let Some(r) = s.next_to {
                cands.sort_by(|a, b| neighbour(*a, r).total_cmp(&neighbour(*b, r)));
            }
            if let Some(r) = reference {
                cands.sort_by(|a, b| {
                    v.object_distance(*a, r)
                        .total_cmp(&v.object_distance(*b, r))
                });
            }
            if s.farthest {
                cands.reverse();
            }
            if cands.is_empty() {
                return Err(ParseError::NotFound {
                    reason: self.no_match(s),
                    phrase,
                });
            }
            let what = self.what(s);
            match s.count {
                _ if s.id.is_some() => cands,
                Count::The if s.superlative => cands.into_iter().take(1).collect(),
                Count::The if cands.len() == 1 => cands,
                Count::The => {
                    return Err(ParseError::Ambiguous {
                        phrase,
                        candidates: cands.iter().map(|&o| self.candidate(o)).collect(),
                    })
                }
                Count::Indef => cands.into_iter().take(1).collect(),
                Count::N(0) => {
                    return Err(ParseError::Unexpected {
                        word: phrase,
                        clause: self.clause_text(),
                        expected: "a count of at least one".into(),
                    })
                }
                Count::N(n) if (cands.len() as u64) < n => {
                    return Err(ParseError::NotFound {
                        reason: format!(
                            "asked for {n} but there {} only {} {what}",
                            if cands.len() == 1 { "is" } else { "are" },
                            cands.len()
                        ),
                        phrase,
                    })
                }
                // "the two cups" when there are three: which two?
                Count::N(n)
                    if (cands.len() as u64) > n
                        && !s.superlative
                        && [s.start.wrapping_sub(1), s.start]
                            .iter()
                            .filter_map(|&i| self.toks.get(i))
                            .any(|w| matches!(w.as_str(), "the" | "those" | "these")) =>
                {
                    return Err(ParseError::Ambiguous {
                        phrase,
                        candidates: cands.iter().map(|&o| self.candidate(o)).collect(),
                    })
                }
                Count::N(n) => cands.into_iter().take(n as usize).collect(),
                Count::All => cands,
                Count::Both if cands.len() == 2 => cands,
                Count::Both if cands.len() > 2 => {
                    return Err(ParseError::Ambiguous {
                        phrase,
                        candidates: cands.iter().map(|&o| self.candidate(o)).collect(),
                    })
                }
                Count::Both => {
                    return Err(ParseError::NotFound {
                        reason: format!("\"both\" needs two, but there is only one {what}"),
                        phrase,
                    })
                }
            }
        };
        let chosen = if grasp {
            let (ok, not): (Vec<usize>, Vec<usize>) =
                chosen.into_iter().partition(|&o| v.objects()[o].graspable);
            // A quantified phrase skips what cannot be grasped; a named object is refused.
            let quantified = s.pronoun.is_none() && s.id.is_none() && matches!(s.count, Count::All);
            match not.first() {
                Some(&o) if !quantified || ok.is_empty() => {
                    return Err(ParseError::NotGraspable {
                        object: v.objects()[o].id.clone(),
                    })
                }
                _ => ok,
            }
        } else {
            chosen
        };
        if let Some((_, ls, _)) = s.filters.last() {
            if ls.len() == 1 {
                self.last_location = Some(ls[0]);
            }
        }
        Ok(chosen)
    }

    pub(super) fn candidate(&self, o: usize) -> Candidate {
        let obj = &self.v.objects()[o];
        Candidate {
            id: obj.id.clone(),
            description: self.v.describe_object(obj),
        }
    }

    /// "red cups", "box", "objects".
    pub(super) fn what(&self, s: &Selector) -> String {
        let mut w: Vec<String> = s.adjs.clone();
        w.push(match &s.kind {
            Some(k) => vocab::plural(k),
            None => "objects".into(),
        });
        w.join(" ")
    }

    /// Why a phrase matched nothing.
    pub(super) fn no_match(&self, s: &Selector) -> String {
        let v = self.v;
        let where_ = |ls: &[usize]| -> String {
            let n: Vec<&str> = ls.iter().map(|&l| v.locations()[l].name.as_str()).collect();
            n.join(" or ")
        };
        if let Some(o) = s.id {
            let obj = &v.objects()[o];
            let f: Vec<String> = s
                .filters
                .iter()
                .map(|(p, ls, _)| format!("{p} {}", where_(ls)))
                .collect();
            return format!("{} is near {}, not {}", obj.id, obj.nearest, f.join(", "));
        }
        let mut desc: Vec<String> = s.adjs.clone();
        desc.push(s.kind.clone().unwrap_or_else(|| "object".into()));
        let mut reason = format!("there is no {}", desc.join(" "));
        if s.filters.is_empty() {
            reason.push_str(" in this scenario");
        }
        for (p, ls, _) in &s.filters {
            reason.push_str(&format!(" {p} {}", where_(ls)));
        }
        if let Some(kind) = &s.kind {
            let all: Vec<String> = v
                .objects()
                .iter()
                .filter(|o| &o.kind == kind)
                .map(|o| format!("{} ({} near {})", o.id, o.colour, o.nearest))
                .collect();
            if !all.is_empty() {
                reason.push_str(&format!(
                    "; the {} are {}",
                    vocab::plural(kind),
                    all.join(", ")
                ));
            }
        }
        reason
    }
}
