//! The grammar of a mission and its clauses: which verb starts a clause
//! and what each verb takes (places, objects, doors, templates).

use super::*;

impl<'a> Parser<'a> {
    // ---- the mission and its clauses -------------------------------------

    pub(super) fn mission(&mut self) -> Result<(), ParseError> {
        loop {
            self.skip_joiners();
            let at = self.pos;
            if self.at_end() {
                break;
            }
            self.pos = at;
            let before = self.steps.len();
            self.clause()?;
            let text = self.clause_text();
            for s in &mut self.steps[before..] {
                s.clause = text.clone();
            }
            if self.steps.len() > MAX_STEPS {
                return Err(ParseError::TooComplex {
                    reason: format!("over {MAX_STEPS} steps"),
                });
            }
            if !self.at_end() && !self.at_joiner() && !self.starts_clause() {
                return Err(self.expected(
                    "the end of the step, or a joiner (\"and\", \"then\") and the next verb",
                ));
            }
        }
        if self.steps.is_empty() {
            self.clause_start = 0;
            self.pos = self.toks.len();
            return Err(
                self.incomplete("what to do (a verb such as \"go\", \"pick up\" or \"bring\")")
            );
        }
        Ok(())
    }

    pub(super) fn clause(&mut self) -> Result<(), ParseError> {
        self.clause_start = self.pos;
        self.skip();
        let (next, n) = self.upcoming4();
        if let Some(t) = templates::trigger(&next[..n]) {
            self.last_verb = None;
            return self.template_clause(t);
        }
        if self.starts_clause() {
            let Some(verb) = self.bump() else {
                return Ok(());
            };
            self.last_verb = Some(verb);
            return self.dispatch(verb);
        }
        // "pick up the cup and then the book": the verb carries over.
        match self.last_verb.filter(|v| ELLIPTIC_VERBS.contains(v)) {
            Some(verb) => {
                let start = self.pos;
                self.dispatch(verb)?;
                if self.pos == start {
                    return Err(self.expected(&format!("what to {verb}")));
                }
                Ok(())
            }
            None => Err(self.expected(
                "a verb to start the step (go, pick up, put, bring, find, open, close, inspect, charge, return, clean…)",
            )),
        }
    }

    pub(super) fn dispatch(&mut self, verb: &'a str) -> Result<(), ParseError> {
        match verb {
            "go" | "drive" | "navigate" | "head" | "travel" | "proceed" | "walk" | "come"
            | "visit" | "roll" => self.go(false),
            // "run the green book down to shipping"; "run to the kitchen";
            // "send the blue box to shipping".
            "run" | "send" | "dispatch" => {
                if self.object_ahead() {
                    self.put_clause(verb)
                } else {
                    self.go(false)
                }
            }
            // "pop the exit door open"; "pop the cup on the table".
            "pop" => {
                if self.door_ahead()? {
                    self.forced_door_clause()
                } else if self.object_ahead() {
                    self.put_clause("put")
                } else {
                    self.go(false)
                }
            }
            // "hurry to the kitchen"; "rush the blue box over to shipping".
            "hurry" | "rush" => {
                if self.object_ahead() {
                    self.put_clause(verb)
                } else {
                    self.go(false)
                }
            }
            "get" => {
                if matches!(self.peek(), Some(w) if MOTION_PREPS.contains(&w) || w == "home") {
                    self.go(false)
                } else {
                    self.fetch_clause(verb)
                }
            }
            "move" => {
                if matches!(self.peek(), Some(w) if MOTION_PREPS.contains(&w)) {
                    self.go(false)
                } else if !self.object_ahead() {
                    // "move shelf a to the kitchen": a place stays where it is.
                    if let Some(place) = self.place_moved() {
                        return Err(ParseError::Unexpected {
                            word: place.clone(),
                            clause: self.clause_text(),
                            expected: format!(
                                "an object to move ({place} is a place and stays where it is; to send a robot there, say \"go to {place}\")"
                            ),
                        });
                    }
                    self.go(false)
                } else {
                    self.put_clause(verb)
                }
            }
            "pick" | "grab" | "take" | "fetch" | "collect" | "lift" | "grasp" | "retrieve" => {
                self.fetch_clause(verb)
            }
            "bring" | "deliver" | "carry" | "put" | "place" | "drop" | "set" | "leave" => {
                self.put_clause(verb)
            }
            "return" => {
                if self.object_ahead() {
                    self.put_clause(verb)
                } else {
                    self.go(true)
                }
            }
            "find" | "locate" | "seek" | "spot" => self.find_clause(verb),
            "where" => {
                self.eat_any(&["is", "are"]);
                self.find_clause(verb)
            }
            "look" | "search" => self.search_clause(verb),
            "open" => self.door_clause(Action::Open),
            // "force the exit door open", "pry it open": a door opened with
            // force (the constitution caps the force).
            "force" | "pry" | "wrench" | "yank" if self.door_ahead()? => self.forced_door_clause(),
            "close" | "shut" => self.door_clause(Action::Close),
            "inspect" | "scan" | "patrol" | "survey" | "check" | "examine" | "explore"
            | "monitor" => self.inspect_clause(verb),
            "charge" | "recharge" | "dock" => self.charge_clause(),
            "clean" | "tidy" | "clear" | "declutter" => self.clean_clause(),
            other => Err(ParseError::Unexpected {
                word: other.to_string(),
                clause: self.clause_text(),
                expected: "a verb to start the step".into(),
            }),
        }
    }

    /// The place named next when a destination follows it ("shelf a" of
    /// "move shelf a to the kitchen"): a place to be moved.
    fn place_moved(&mut self) -> Option<String> {
        let save = self.pos;
        let found = match self.location() {
            Ok(Some(ls)) if ls.len() == 1 => {
                let next = self.peek();
                matches!(next, Some("to" | "into" | "onto" | "over"))
                    .then(|| self.v.locations()[ls[0]].name.clone())
            }
            _ => None,
        };
        self.pos = save;
        found
    }

    /// go / drive / move / navigate … [to] PLACE (and PLACE)*; go home;
    /// return [home | to PLACE]; "go find …" (the "go" is dropped).
    pub(super) fn go(&mut self, mut back: bool) -> Result<(), ParseError> {
        if self.eat("back") {
            back = true;
        }
        // "go find the book", "go and get the cup": the motion is the next verb's.
        let save = self.pos;
        self.eat("and");
        if self.starts_clause() && !self.location_ahead() {
            return Ok(());
        }
        self.pos = save;
        if self.eat("home") {
            return self.solo(Action::Return, None, None);
        }
        if back && (self.at_end() || self.at_joiner() || self.starts_clause()) {
            return self.solo(Action::Return, None, None);
        }
        while self.eat_any(MOTION_PREPS).is_some() {}
        if self.eat("home") {
            return self.solo(Action::Return, None, None);
        }
        let locs = self.location_list()?;
        if locs.is_empty() {
            return Err(self.expected("a place to go to (a location name such as \"kitchen\")"));
        }
        if back && locs.len() == 1 && Some(locs[0]) == self.v.dock_index() {
            self.last_location = Some(locs[0]);
            return self.solo(Action::Return, None, None);
        }
        for l in locs {
            let name = self.v.locations()[l].name.clone();
            self.solo(Action::Navigate, Some(name), None)?;
            self.last_location = Some(l);
        }
        Ok(())
    }

    /// pick up / grab / take / fetch … OBJECTS [up] [to PLACE].
    pub(super) fn fetch_clause(&mut self, verb: &str) -> Result<(), ParseError> {
        self.eat("up");
        let sels = self.object_list()?;
        if sels.is_empty() {
            return Err(self.expected(&format!("what to {verb} (an object such as \"the cup\")")));
        }
        self.eat("up");
        let dest = self.destination()?;
        let mut work = Vec::new();
        for s in &sels {
            for o in self.resolve(s, true)? {
                work.push((o, dest.map_or(Work::Fetch, Work::Carry)));
            }
        }
        self.object_clause(work)
    }

    /// put / place / drop / set / leave / bring / deliver / carry / move /
    /// return … OBJECTS [down|off|back|away] (to|on|in|at|… PLACE).
    pub(super) fn put_clause(&mut self, verb: &str) -> Result<(), ParseError> {
        self.eat_any(&["down", "off", "up"]);
        // "put away part 2"
        let away_first = self.eat("away");
        let mut sels = self.object_list()?;
        if sels.is_empty() {
            // "deliver to the kitchen": the place is there, the object not.
            if matches!(self.peek(), Some(w) if DESTINATION_PREPOSITIONS.contains(&w)) {
                return Err(
                    self.incomplete(format!("what to {verb} (an object such as \"the cup\")"))
                );
            }
            return Err(self.expected(&format!(
                "what to {verb} (an object such as \"the cup\" or \"it\")"
            )));
        }
        let mut back = verb == "return";
        let mut away = away_first;
        while let Some(w) = self.eat_any(&["down", "off", "back", "away"]) {
            back |= w == "back";
            away |= w == "away";
        }
        let mut dest = self.destination()?;
        if dest.is_none() && !away {
            // "put the cup on the table": the last place of the phrase is
            // the destination. Not so for a return ("return everything on
            // the table", "put the cups on the table back": what is on the
            // table goes back where it came from) unless the place is a
            // way to go ("return the cup to the table").
            if let Some(last) = sels.last_mut() {
                let pop = matches!(last.filters.last(), Some((p, ls, _)) if ls.len() == 1
                    && DESTINATION_PREPOSITIONS.contains(&p.as_str())
                    && (!back || matches!(p.as_str(), "to" | "onto" | "into")));
                if pop {
                    if let Some((_, ls, at)) = last.filters.pop() {
                        dest = Some(ls[0]);
                        last.end = at;
                    }
                }
            }
        }
        let mut work = Vec::new();
        for s in &sels {
            for o in self.resolve(s, true)? {
                let to = match dest {
                    Some(d) => Work::Carry(d),
                    None if away => Work::Carry(self.put_away_place(o)?),
                    None if back => Work::Carry(self.original_place(o)?),
                    None => {
                        return Err(self.incomplete(format!(
                            "where to {verb} it (e.g. \"on the table\" or \"to the kitchen\")"
                        )))
                    }
                };
                work.push((o, to));
            }
        }
        if let Some(d) = dest {
            self.last_location = Some(d);
        }
        self.object_clause(work)
    }

    /// find / locate / where is … OBJECTS.
    pub(super) fn find_clause(&mut self, verb: &str) -> Result<(), ParseError> {
        let sels = self.object_list()?;
        if sels.is_empty() {
            return Err(self.expected(&format!("what to {verb} (an object such as \"the book\")")));
        }
        let mut work = Vec::new();
        for s in &sels {
            for o in self.resolve(s, false)? {
                work.push((o, Work::Find));
            }
        }
        self.object_clause(work)
    }

    /// look for / search for OBJECTS; search PLACE [for OBJECTS];
    /// look around PLACE.
    pub(super) fn search_clause(&mut self, verb: &str) -> Result<(), ParseError> {
        if self.eat("for") {
            return self.find_clause(verb);
        }
        self.eat_any(&["around", "in", "inside", "at", "through", "into"]);
        let locs = self.location_list()?;
        if locs.is_empty() {
            return self.find_clause(verb);
        }
        if self.eat("for") {
            let mut sels = self.object_list()?;
            if sels.is_empty() {
                return Err(self.expected("what to look for (an object such as \"the cup\")"));
            }
            let at = self.pos;
            for s in &mut sels {
                s.filters.push(("in".into(), locs.clone(), at));
            }
            let mut work = Vec::new();
            for s in &sels {
                for o in self.resolve(s, false)? {
                    work.push((o, Work::Find));
                }
            }
            return self.object_clause(work);
        }
        self.inspect_at(locs)
    }

    /// open / close / shut DOORS.
    /// "force the door open" / "… shut": the door, then the way it goes.
    pub(super) fn forced_door_clause(&mut self) -> Result<(), ParseError> {
        let doors = self.door_list()?;
        let action = match self.eat_any(&["open", "shut", "closed"]) {
            Some("open") => Action::Open,
            Some(_) => Action::Close,
            None => return Err(self.incomplete("which way the door goes (\"open\" or \"shut\")")),
        };
        for d in doors {
            let id = self.v.doors()[d].id.clone();
            self.solo(action, Some(id), None)?;
        }
        Ok(())
    }

    pub(super) fn door_clause(&mut self, action: Action) -> Result<(), ParseError> {
        let doors = self.door_list()?;
        if doors.is_empty() {
            return Err(self.expected("which door (e.g. \"the door\" or a door id)"));
        }
        // "open the door wide", "shut it closed"
        self.eat_any(&["open", "wide", "shut", "closed"]);
        for d in doors {
            let id = self.v.doors()[d].id.clone();
            self.solo(action, Some(id), None)?;
        }
        Ok(())
    }

    /// inspect / scan / patrol / survey / check … PLACES.
    pub(super) fn inspect_clause(&mut self, verb: &str) -> Result<(), ParseError> {
        self.eat_any(&["around", "at", "in", "inside"]);
        let locs = self.location_list()?;
        // "swing by rack c and have a look around": there.
        if locs.is_empty() && (self.at_end() || self.at_joiner()) {
            if let Some(l) = self.last_location {
                return self.inspect_at(vec![l]);
            }
        }
        if locs.is_empty() {
            let what = if self.object_ahead() {
                format!("a place to {verb} (objects are inspected where they are: name the place)")
            } else {
                format!("a place to {verb} (a location name such as \"shelf b\")")
            };
            return Err(self.expected(&what));
        }
        self.inspect_at(locs)
    }

    pub(super) fn inspect_at(&mut self, locs: Vec<usize>) -> Result<(), ParseError> {
        for l in locs {
            let name = self.v.locations()[l].name.clone();
            self.solo(Action::Inspect, Some(name), None)?;
            self.last_location = Some(l);
        }
        Ok(())
    }

    /// charge / recharge / dock [up] [your battery] [at the dock].
    pub(super) fn charge_clause(&mut self) -> Result<(), ParseError> {
        self.eat("up");
        self.eat_any(&["your", "its"]);
        self.eat_any(&["battery", "batteries", "yourself", "yourselves", "itself"]);
        self.eat_any(&["up", "fully"]);
        if self.eat_any(&["at", "on", "in", "to"]).is_some() {
            let locs = self.location_list()?;
            match locs.as_slice() {
                [] => return Err(self.expected("the dock")),
                [l] if Some(*l) == self.v.dock_index() => {}
                ls => {
                    let dock = self.v.dock().to_string();
                    let names: Vec<&str> = ls
                        .iter()
                        .map(|&l| self.v.locations()[l].name.as_str())
                        .collect();
                    return Err(ParseError::Unexpected {
                        word: names.join(" and "),
                        clause: self.clause_text(),
                        expected: format!("the dock ({dock}), the one place robots charge"),
                    });
                }
            }
        }
        self.solo(Action::Charge, None, None)
    }

    /// clean / tidy [up] / clear PLACE: go there, then put away every loose
    /// graspable object at it (see `docs/missions.md`).
    pub(super) fn clean_clause(&mut self) -> Result<(), ParseError> {
        self.eat("up");
        let locs = self.location_list()?;
        if locs.is_empty() {
            return Err(self.expected("which place to clean (e.g. \"clean the kitchen\")"));
        }
        for l in locs {
            let loc_name = self.v.locations()[l].name.clone();
            self.solo(Action::Navigate, Some(loc_name.clone()), None)?;
            self.last_location = Some(l);
            let mut items: Vec<usize> = (0..self.v.objects().len())
                .filter(|&o| {
                    let obj = &self.v.objects()[o];
                    obj.graspable && self.v.object_is_at(o, l) && !self.is_stored(o)
                })
                .collect();
            items.sort_by(|a, b| {
                self.v
                    .object_distance(*a, l)
                    .total_cmp(&self.v.object_distance(*b, l))
            });
            if items.is_empty() {
                return Err(ParseError::NotFound {
                    phrase: self.clause_text(),
                    reason: format!(
                        "there is no loose graspable object at {loc_name} to put away (objects already on a shelf stay there)"
                    ),
                });
            }
            let mut work = Vec::new();
            for o in &items {
                work.push((*o, Work::Stow(self.put_away_place(*o)?)));
            }
            self.last_objects = items;
            self.object_clause(work)?;
        }
        Ok(())
    }

    /// Whether one single place is named from word `at`: then it is the
    /// template's `site` and the cursor is after it; else nothing moves.
    fn site_at(&mut self, at: usize, site: &mut Option<usize>) -> bool {
        let save = self.pos;
        self.pos = at;
        if let Ok(Some(ls)) = self.location() {
            if ls.len() == 1 {
                *site = Some(ls[0]);
                self.last_location = *site;
                return true;
            }
        }
        self.pos = save;
        false
    }

    /// A template clause: the template's words, in any order, and at most
    /// one "at/in/on PLACE" naming its site.
    pub(super) fn template_clause(&mut self, t: &'static Template) -> Result<(), ParseError> {
        if let Some(prev) = self.template {
            return Err(ParseError::TwoTemplates {
                first: prev.name.into(),
                second: t.name.into(),
            });
        }
        self.template = Some(t);
        let mut site: Option<usize> = None;
        while let Some(w) = self.peek() {
            if self.at_joiner() {
                // Continue through "and"/"then" only into more of the template.
                let save = self.pos;
                self.skip_joiners();
                match self.peek() {
                    Some(n) if t.words.contains(&n) && !self.at_joiner() => continue,
                    _ => {
                        self.pos = save;
                        break;
                    }
                }
            }
            // "inventory of rack c", "a check across shelf b": a
            // template word that is also a preposition names the site
            // when a place follows it.
            if matches!(w, "of" | "for" | "across" | "around" | "throughout")
                && site.is_none()
                && self.site_at(self.pos + 1, &mut site)
            {
                continue;
            }
            // "assemble some components", "inspect these products"
            if t.words.contains(&w)
                || matches!(
                    w,
                    "some" | "these" | "those" | "this" | "that" | "our" | "your" | "their"
                )
            {
                self.pos += 1;
                continue;
            }
            if matches!(w, "at" | "in" | "on" | "near") {
                let save = self.pos;
                self.pos += 1;
                match self.location()? {
                    Some(ls) if ls.len() == 1 && site.is_none() => {
                        site = Some(ls[0]);
                        self.last_location = site;
                        continue;
                    }
                    Some(_) => {
                        self.pos = save;
                        return Err(
                            self.expected(&format!("one single place for the {} mission", t.name))
                        );
                    }
                    // "a quality inspection on the finished products": the
                    // template's own words after it.
                    None if self.peek().is_some_and(|n| t.words.contains(&n)) => continue,
                    None => {
                        self.pos = save + 1;
                        return Err(self.expected(&format!("a place after {w:?}")));
                    }
                }
            }
            if self.starts_clause() {
                break;
            }
            // "inventory shelf c": the site named without a preposition.
            if site.is_none() && self.site_at(self.pos, &mut site) {
                continue;
            }
            let examples: Vec<&str> = t.words.iter().take(8).copied().collect();
            return Err(self.expected(&format!(
                "a word of the {} mission (such as {}), or a place after at/in/on",
                t.name,
                examples.join(", ")
            )));
        }
        let site_name = site.map(|l| self.v.locations()[l].name.clone());
        let base = std::mem::take(&mut self.ends);
        let mut c = End {
            deps: dedup(base.iter().flat_map(|e| e.deps.iter().copied()).collect()),
            held: None,
            at: None,
        };
        for (task, at) in t.expand(self.v, site_name.as_deref()) {
            let idx = self.push(
                &mut c,
                Action::Inspect,
                Some(at),
                None,
                Some(task.capability),
            );
            self.steps[idx].priority = task.priority;
            self.template_steps.insert(idx);
        }
        self.ends = std::iter::once(c)
            .chain(base.into_iter().filter(|e| e.held.is_some()))
            .collect();
        Ok(())
    }
}
