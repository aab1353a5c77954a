//! Place and door phrases, resolved against the scenario's vocabulary:
//! names and aliases, kinds, "there", destinations, and which door a
//! phrase means (with the pragmatic rule of `docs/missions.md`).

use super::*;

impl<'a> Parser<'a> {
    // ---- places ----------------------------------------------------------

    /// Where the robot's reference point is for "nearest": the last place
    /// the mission named, else the dock.
    pub(super) fn reference(&self) -> Option<usize> {
        self.last_location.or_else(|| self.v.dock_index())
    }

    /// A location phrase ([`Self::one_location`]), less the places after
    /// "except" when it means several ("every rack except rack b").
    pub(super) fn location(&mut self) -> Result<Option<Vec<usize>>, ParseError> {
        let Some(mut ls) = self.one_location()? else {
            return Ok(None);
        };
        if ls.len() > 1 && self.peek() == Some("except") {
            let save = self.pos;
            self.bump();
            match self.one_location()? {
                Some(out) => ls.retain(|l| !out.contains(l)),
                None => self.pos = save,
            }
            // "except rack b and rack c", "except rack a, rack b"
            while self.pos > save {
                let before = self.pos;
                self.eat("and");
                match self.one_location()? {
                    Some(out) => ls.retain(|l| !out.contains(l)),
                    None => {
                        self.pos = before;
                        break;
                    }
                }
            }
        }
        if ls.is_empty() {
            return Err(ParseError::NotFound {
                phrase: self.clause_text(),
                reason: "every place it names is left out".into(),
            });
        }
        Ok(Some(ls))
    }

    /// A location phrase: a name or alias (longest match), "there",
    /// "home"/"base" (the dock), or a kind ("the shelf": unique, or
    /// `ambiguous`; "a shelf"/"the nearest shelf": nearest to the
    /// reference; "the shelves"/"all shelves": every one).
    fn one_location(&mut self) -> Result<Option<Vec<usize>>, ParseError> {
        let save = self.pos;
        self.skip();
        let start = self.pos;
        let (mut indef, mut all, mut sup, mut far) = (false, false, false, false);
        let mut both = false;
        loop {
            match self.peek() {
                Some(w)
                    if INDEFINITES.contains(&w) && self.v.match_location(&self.raw()).is_none() =>
                {
                    indef = true;
                }
                Some("all" | "every" | "each") => {
                    all = true;
                    self.pos += 1;
                    self.eat("of");
                    continue;
                }
                Some("both") => {
                    all = true;
                    both = true;
                    self.pos += 1;
                    self.eat("of");
                    continue;
                }
                Some(w) if SUPERLATIVES.contains(&w) => {
                    sup = true;
                    far = matches!(w, "farthest" | "furthest");
                }
                _ => break,
            }
            self.pos += 1;
        }
        let Some(w) = self.peek() else {
            self.pos = save;
            return Ok(None);
        };
        if let Some((l, n)) = self.v.match_location(&self.raw()) {
            self.pos += n;
            return Ok(Some(vec![l]));
        }
        match w {
            "there" => {
                self.pos += 1;
                return match self.last_location {
                    Some(l) => Ok(Some(vec![l])),
                    None => {
                        Err(self.incomplete("which place \"there\" is (name the place before)"))
                    }
                };
            }
            "home" | "base" => {
                self.pos += 1;
                return match self.v.dock_index() {
                    Some(l) => Ok(Some(vec![l])),
                    None => Err(ParseError::NotFound {
                        phrase: w.into(),
                        reason: "the scenario has no dock".into(),
                    }),
                };
            }
            "here" => {
                return Err(ParseError::NotFound {
                    phrase: "here".into(),
                    reason: "the fleet does not know where you are".into(),
                })
            }
            _ => {}
        }
        if let Some((kind, plural)) = self.v.location_kind(w) {
            self.pos += 1;
            let mut ls: Vec<usize> = (0..self.v.locations().len())
                .filter(|&l| self.v.locations()[l].kind == kind)
                .collect();
            if both && ls.len() != 2 {
                return Err(ParseError::NotFound {
                    phrase: self.span(start, self.pos),
                    reason: format!(
                        "\"both\" means two, and the scenario has {} {}",
                        ls.len(),
                        crate::vocab::plural(&kind)
                    ),
                });
            }
            if all || (plural && !indef && !sup) {
                return Ok(Some(ls));
            }
            if indef || sup {
                if let Some(r) = self.reference() {
                    ls.sort_by(|a, b| {
                        self.v
                            .location_distance(*a, r)
                            .total_cmp(&self.v.location_distance(*b, r))
                    });
                }
                if far {
                    ls.reverse();
                }
                return Ok(Some(ls.into_iter().take(1).collect()));
            }
            if ls.len() == 1 {
                return Ok(Some(ls));
            }
            return Err(ParseError::Ambiguous {
                phrase: self.span(start, self.pos),
                candidates: self.location_candidates(&ls),
            });
        }
        self.pos = save;
        Ok(None)
    }

    /// PLACE ((and)? PLACE)*.
    /// The places `ls` as the candidates of an ambiguity reply.
    pub(super) fn location_candidates(&self, ls: &[usize]) -> Vec<Candidate> {
        ls.iter()
            .map(|&l| {
                let loc = &self.v.locations()[l];
                Candidate {
                    id: loc.name.clone(),
                    description: self.v.describe_location(loc),
                }
            })
            .collect()
    }

    pub(super) fn location_list(&mut self) -> Result<Vec<usize>, ParseError> {
        Ok(self
            .list(&["and", "to"], Self::location)?
            .into_iter()
            .flatten()
            .collect())
    }

    /// Where a carried object goes: (to|onto|into|on|in|at|…) PLACE, or
    /// "there"/"home"/"outside" alone.
    pub(super) fn destination(&mut self) -> Result<Option<usize>, ParseError> {
        let save = self.pos;
        self.eat("back");
        let prep = if self.peek() == Some("next") && self.peek_at(1) == Some("to") {
            self.bump();
            self.bump();
            Some("next to")
        } else if self.peek() == Some("on")
            && self.peek_at(1) == Some("top")
            && self.peek_at(2) == Some("of")
        {
            self.bump();
            self.bump();
            self.bump();
            Some("on top of")
        } else {
            self.eat("over");
            self.eat_any(DESTINATION_PREPOSITIONS)
        };
        if prep.is_none() && !matches!(self.peek(), Some("there" | "home" | "base")) {
            // "place it outside": a place that needs no preposition, when
            // the scenario has one by that name.
            if matches!(self.peek(), Some("outside" | "outdoors")) {
                if let Some([l]) = self.location()?.as_deref() {
                    return Ok(Some(*l));
                }
            }
            self.pos = save;
            return Ok(None);
        }
        let phrase_start = self.pos;
        match self.location()? {
            Some(ls) if ls.len() == 1 => Ok(Some(ls[0])),
            Some(ls) => Err(ParseError::Ambiguous {
                phrase: self.span(phrase_start, self.pos),
                candidates: self.location_candidates(&ls),
            }),
            None => Err(self.expected(&format!("a place after {:?}", prep.unwrap_or("to")))),
        }
    }

    /// A shelf counts as storage: an object whose nearest place is a
    /// shelf is already put away.
    pub(super) fn is_stored(&self, o: usize) -> bool {
        let obj = &self.v.objects()[o];
        self.v
            .location(&obj.nearest)
            .is_some_and(|l| l.kind == "shelf")
    }

    /// Where "put away" and "clean" put an object: the shelf nearest to it.
    pub(super) fn put_away_place(&self, o: usize) -> Result<usize, ParseError> {
        self.v
            .nearest_location(self.v.objects()[o].position, Some("shelf"))
            .ok_or_else(|| ParseError::NotFound {
                phrase: "a shelf".into(),
                reason: "the scenario has no location of kind shelf to put things away on".into(),
            })
    }

    /// Where "put it back" puts an object: its place in the scenario.
    pub(super) fn original_place(&self, o: usize) -> Result<usize, ParseError> {
        let obj = &self.v.objects()[o];
        self.v
            .location_index(&obj.nearest)
            .ok_or_else(|| ParseError::NotFound {
                phrase: obj.id.clone(),
                reason: "the scenario has no location to put it back at".into(),
            })
    }

    // ---- doors -----------------------------------------------------------

    /// DOOR ((and)? DOOR)*.
    pub(super) fn door_list(&mut self) -> Result<Vec<usize>, ParseError> {
        let mut out = Vec::new();
        while let Some(ds) = self.door()? {
            for d in ds {
                if !out.contains(&d) {
                    out.push(d);
                }
            }
            let save = self.pos;
            self.eat("and");
            if matches!(self.door_ahead(), Ok(false)) {
                self.pos = save;
                break;
            }
        }
        if !out.is_empty() {
            self.last_doors = out.clone();
        }
        Ok(out)
    }

    pub(super) fn door_ahead(&mut self) -> Result<bool, ParseError> {
        let save = self.pos;
        let r = self.door().map(|d| d.is_some());
        self.pos = save;
        r
    }

    /// A door phrase: a door id ("door-exit"), "[qualifier] door [to|near|
    /// of… PLACE]" ("the exit door", "the door to the kitchen"), "all (the)
    /// doors", or "it"/"them" (the last doors named).
    pub(super) fn door(&mut self) -> Result<Option<Vec<usize>>, ParseError> {
        let save = self.pos;
        self.skip();
        let start = self.pos;
        if !self.last_doors.is_empty() && self.eat_any(&["it", "them"]).is_some() {
            return Ok(Some(self.last_doors.clone()));
        }
        let mut all = false;
        let mut indef = false;
        loop {
            match self.peek() {
                Some("all" | "every" | "each" | "both") => all = true,
                Some(w) if INDEFINITES.contains(&w) => indef = true,
                _ => break,
            }
            self.pos += 1;
            self.eat("of");
        }
        if let Some((d, n)) = self.v.match_door(&self.raw()) {
            self.pos += n;
            return Ok(Some(vec![d]));
        }
        let mut quals = Vec::new();
        while let Some(w) = self.peek() {
            if w != "door" && w != "doors" && self.v.is_door_qualifier(w) {
                quals.push(w);
                self.pos += 1;
            } else {
                break;
            }
        }
        let plural = match self.eat_any(&["door", "doors"]) {
            Some(w) => w == "doors",
            // "open the exit", "close the kitchen": the one door whose id
            // has those words.
            None if !quals.is_empty() => {
                let by: Vec<usize> = (0..self.v.doors().len())
                    .filter(|&d| {
                        let door = &self.v.doors()[d];
                        quals.iter().all(|q| door.qualifiers.iter().any(|x| x == q))
                    })
                    .collect();
                if let [d] = by[..] {
                    return Ok(Some(vec![d]));
                }
                self.pos = save;
                return Ok(None);
            }
            None => {
                self.pos = save;
                return Ok(None);
            }
        };
        let mut near: Option<Vec<usize>> = None;
        let save_prep = self.pos;
        let prep = if self.eat("leading") {
            self.eat("to").then_some("to")
        } else if self.peek() == Some("next") && self.peek_at(1) == Some("to") {
            self.bump();
            self.bump();
            Some("near")
        } else {
            self.eat_any(&[
                "to", "near", "by", "of", "at", "into", "in", "from", "beside",
            ])
        };
        if prep.is_some() {
            match self.location()? {
                Some(ls) => near = Some(ls),
                None => self.pos = save_prep,
            }
        }
        // "close the door behind you": the door by the place just gone to.
        let mut behind = false;
        if self.peek() == Some("behind")
            && matches!(
                self.toks.get(self.pos + 1).map(String::as_str),
                Some("you" | "yourself" | "yourselves" | "it" | "them" | "me" | "us")
            )
        {
            self.pos += 2;
            behind = true;
        }
        let phrase = self.span(start, self.pos);
        let all_doors: Vec<usize> = (0..self.v.doors().len()).collect();
        let mut cands: Vec<usize> = (0..self.v.doors().len())
            .filter(|&d| {
                let door = &self.v.doors()[d];
                quals.iter().all(|q| door.qualifiers.iter().any(|x| x == q))
                    && near.as_ref().is_none_or(|ls| {
                        ls.iter().any(|&l| {
                            let loc = &self.v.locations()[l];
                            door.nearest == loc.name
                                || vocab::name_words(&loc.name)
                                    .iter()
                                    .any(|w| door.qualifiers.contains(w))
                        })
                    })
            })
            .collect();
        // "the door to the yard": no door is named for the yard, but one
        // is clearly by it.
        if cands.is_empty() && quals.is_empty() {
            if let Some(d) = near
                .iter()
                .flatten()
                .find_map(|&l| self.door_by_place(l, &all_doors))
            {
                cands.push(d);
            }
        }
        if cands.is_empty() {
            return Err(ParseError::NotFound {
                phrase,
                reason: if self.v.doors().is_empty() {
                    "the scenario has no doors".into()
                } else {
                    let ids: Vec<&str> = self.v.doors().iter().map(|d| d.id.as_str()).collect();
                    format!("no such door; the doors are {}", ids.join(", "))
                },
            });
        }
        if all || plural {
            return Ok(Some(cands));
        }
        if cands.len() == 1 {
            return Ok(Some(cands));
        }
        if indef {
            if let Some(r) = self.reference() {
                let rp = self.v.locations()[r].position;
                let d = |i: usize| {
                    let c = self.v.doors()[i].center;
                    (c[0] - rp[0]).hypot(c[1] - rp[1])
                };
                cands.sort_by(|a, b| d(*a).total_cmp(&d(*b)));
            }
            return Ok(Some(cands.into_iter().take(1).collect()));
        }
        if behind {
            if let Some(d) = self
                .last_location
                .and_then(|l| self.door_by_place(l, &cands))
            {
                return Ok(Some(vec![d]));
            }
        }
        if let Some(d) = self.door_by_place_ahead(&cands) {
            return Ok(Some(vec![d]));
        }
        Err(ParseError::Ambiguous {
            phrase,
            candidates: cands
                .iter()
                .map(|&d| {
                    let door = &self.v.doors()[d];
                    Candidate {
                        id: door.id.clone(),
                        description: self.v.describe_door(door),
                    }
                })
                .collect(),
        })
    }

    /// Pragmatics: of several doors one phrase fits, the door by the place
    /// the mission names next ("open the door and head outside": the door
    /// to the yard), when the scenario makes it clearly that one (see
    /// [`Self::door_by_place`]). Otherwise `None`, and the parser asks.
    pub(super) fn door_by_place_ahead(&self, cands: &[usize]) -> Option<usize> {
        let words: Vec<&str> = self.toks.iter().map(String::as_str).collect();
        let place = (self.pos..words.len())
            .find_map(|i| self.v.match_location(&words[i..]).map(|(l, _)| l))?;
        self.door_by_place(place, cands)
    }

    /// Of `cands`, the door by `place`: within [`DOOR_BY_PLACE_M`] of it,
    /// and any other door at least twice as far.
    pub(super) fn door_by_place(&self, place: usize, cands: &[usize]) -> Option<usize> {
        let p = self.v.locations()[place].position;
        let mut by: Vec<(f32, usize)> = cands
            .iter()
            .map(|&d| {
                let c = self.v.doors()[d].center;
                ((c[0] - p[0]).hypot(c[1] - p[1]), d)
            })
            .collect();
        by.sort_by(|a, b| a.0.total_cmp(&b.0));
        match by.as_slice() {
            [(near, d)] if *near <= DOOR_BY_PLACE_M => Some(*d),
            [(near, d), (next, _), ..] if *near <= DOOR_BY_PLACE_M && next >= &(2.0 * near) => {
                Some(*d)
            }
            _ => None,
        }
    }
}
