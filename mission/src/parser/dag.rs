//! Building the task DAG: steps, their chains and dependencies, and the
//! finished plan.

use super::*;

impl<'a> Parser<'a> {
    // ---- building the DAG ----------------------------------------------------

    /// Appends a step to a chain; returns its index.
    pub(super) fn push(
        &mut self,
        c: &mut End,
        action: Action,
        target: Option<String>,
        destination: Option<String>,
        capability: Option<Capability>,
    ) -> usize {
        let idx = self.steps.len();
        let deps = dedup(std::mem::take(&mut c.deps));
        self.steps.push(Step {
            action,
            target: target.clone(),
            destination: destination.clone(),
            capability: capability.unwrap_or_else(|| capability_of(action)),
            priority: DEFAULT_PRIORITY,
            same_robot_as_dep: c.held.is_some() && !deps.is_empty(),
            deps,
            clause: String::new(),
        });
        c.deps = vec![idx];
        let loc = |n: &Option<String>| n.as_deref().and_then(|n| self.v.location_index(n));
        match action {
            Action::PickUp => {
                c.held = target
                    .as_deref()
                    .and_then(|t| self.v.objects().iter().position(|o| o.id == t));
                c.at = None;
            }
            Action::Place => {
                c.held = None;
                c.at = loc(&destination);
            }
            Action::Navigate | Action::Inspect => c.at = loc(&target),
            Action::Charge | Action::Return => c.at = self.v.dock_index(),
            Action::LookFor | Action::Open | Action::Close => c.at = None,
        }
        idx
    }

    /// A step about no object (navigate, open, inspect, charge…): one per
    /// robot carrying something (same robot), else one after everything.
    pub(super) fn solo(
        &mut self,
        action: Action,
        target: Option<String>,
        dest: Option<String>,
    ) -> Result<(), ParseError> {
        let base = std::mem::take(&mut self.ends);
        let free: Vec<usize> = base
            .iter()
            .filter(|e| e.held.is_none())
            .flat_map(|e| e.deps.iter().copied())
            .collect();
        let held: Vec<End> = base.iter().filter(|e| e.held.is_some()).cloned().collect();
        if held.is_empty() {
            let mut c = End {
                deps: free,
                held: None,
                at: None,
            };
            self.push(&mut c, action, target, dest, None);
            self.ends = vec![c];
        } else {
            let mut ends = Vec::new();
            for mut e in held {
                e.deps.extend(free.iter().copied());
                self.push(&mut e, action, target.clone(), dest.clone(), None);
                ends.push(e);
            }
            self.ends = ends;
        }
        self.check_deps()
    }

    /// One chain per object, side by side, after what came before.
    pub(super) fn object_clause(&mut self, work: Vec<(usize, Work)>) -> Result<(), ParseError> {
        let base = self.ends.clone();
        let all: Vec<usize> = base.iter().flat_map(|e| e.deps.iter().copied()).collect();
        let free: Vec<usize> = base
            .iter()
            .filter(|e| e.held.is_none())
            .flat_map(|e| e.deps.iter().copied())
            .collect();
        let mut new_ends: Vec<End> = Vec::new();
        let mut continued = BTreeSet::new();
        let mut seen = BTreeSet::new();
        let mut order = Vec::new();
        for (o, w) in work {
            if !seen.insert(o) {
                continue;
            }
            order.push(o);
            let mut c = match base.iter().find(|e| e.held == Some(o)) {
                Some(e) => {
                    continued.insert(o);
                    let mut c = e.clone();
                    c.deps.extend(free.iter().copied());
                    c
                }
                None => End {
                    deps: all.clone(),
                    held: None,
                    at: None,
                },
            };
            let id = self.v.objects()[o].id.clone();
            let holding = c.held == Some(o);
            if !holding && w != Work::Find {
                self.push(&mut c, Action::LookFor, Some(id.clone()), None, None);
                self.push(&mut c, Action::PickUp, Some(id.clone()), None, None);
            } else if !holding {
                self.push(&mut c, Action::LookFor, Some(id.clone()), None, None);
            }
            match w {
                Work::Find | Work::Fetch => {}
                Work::Carry(d) | Work::Stow(d) => {
                    let name = self.v.locations()[d].name.clone();
                    if matches!(w, Work::Carry(_)) && c.at != Some(d) {
                        self.push(&mut c, Action::Navigate, Some(name.clone()), None, None);
                    }
                    self.push(&mut c, Action::Place, Some(id), Some(name), None);
                }
            }
            new_ends.push(c);
        }
        if !order.is_empty() {
            self.last_objects = order;
        }
        let kept = base
            .into_iter()
            .filter(|e| e.held.is_some_and(|h| !continued.contains(&h)));
        self.ends = new_ends.into_iter().chain(kept).collect();
        self.check_deps()
    }

    pub(super) fn check_deps(&self) -> Result<(), ParseError> {
        if self.steps.len() > MAX_STEPS {
            return Err(ParseError::TooComplex {
                reason: format!("over {MAX_STEPS} steps"),
            });
        }
        match self.steps.iter().find(|s| s.deps.len() > MAX_DEPS) {
            Some(s) => Err(ParseError::TooComplex {
                reason: format!(
                    "a step would wait for {} others, over {MAX_DEPS}",
                    s.deps.len()
                ),
            }),
            None => Ok(()),
        }
    }

    pub(super) fn finish(mut self) -> Result<Plan, ParseError> {
        if self.urgent {
            for (i, s) in self.steps.iter_mut().enumerate() {
                if !self.template_steps.contains(&i) {
                    s.priority = URGENT_PRIORITY;
                }
            }
        }
        self.check_deps()?;
        Ok(Plan {
            steps: self.steps,
            template: self.template.map(|t| t.name.to_string()),
        })
    }
}
