//! The plan check: what the parsed steps do — places they enter, loads
//! they lift, keep-out zones on the way, repeated steps, an empty plan.

use super::*;

/// The locations a step works at: navigate/inspect its target, place its
/// destination, look_for/pick_up the object's nearest location and room,
/// open/close the door's nearest location, charge/return the dock; plus,
/// for each of those, the room nearest to it (a place is *in* the room
/// nearest to it, as in the parser's filters).
pub(super) fn step_sites(
    step: &crate::parser::Step,
    v: &Vocabulary,
    with_rooms: bool,
) -> Vec<String> {
    let mut sites: Vec<String> = Vec::new();
    let target = step.target.as_deref().unwrap_or("");
    match step.action {
        Action::Navigate | Action::Inspect => sites.push(target.to_string()),
        Action::Place => {
            if let Some(d) = &step.destination {
                sites.push(d.clone());
            }
        }
        Action::LookFor | Action::PickUp => {
            if let Some(o) = v.object(target) {
                sites.push(o.nearest.clone());
                if let Some(r) = &o.room {
                    sites.push(r.clone());
                }
            }
        }
        Action::Open | Action::Close => {
            if let Some(d) = v.door(target) {
                sites.push(d.nearest.clone());
            }
        }
        Action::Charge | Action::Return => sites.push(v.dock().to_string()),
    }
    let rooms: Vec<String> = sites
        .iter()
        .filter(|_| with_rooms)
        .filter_map(|s| {
            let l = v.location(s)?;
            if l.kind == "room" {
                return None;
            }
            v.locations()
                .iter()
                .filter(|r| r.kind == "room")
                .min_by(|a, b| {
                    dist(a.position, l.position).total_cmp(&dist(b.position, l.position))
                })
                .map(|r| r.name.clone())
        })
        .collect();
    sites.extend(rooms);
    // Canonical names where the vocabulary knows them.
    let mut out: Vec<String> = Vec::new();
    for s in sites {
        let name = v.location(&s).map_or(s, |l| l.name.clone());
        if !name.is_empty() && !out.contains(&name) {
            out.push(name);
        }
    }
    out
}

pub(super) fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

pub(super) fn canonical(name: &str, v: &Vocabulary) -> String {
    v.location(name)
        .map_or_else(|| name.to_lowercase(), |l| l.name.clone())
}

pub(super) fn describe_step(i: usize, s: &crate::parser::Step) -> String {
    let action = serde_json::to_value(s.action)
        .ok()
        .and_then(|x| x.as_str().map(String::from))
        .unwrap_or_else(|| format!("{:?}", s.action));
    match (&s.target, &s.destination) {
        (Some(t), Some(d)) => format!("step {i} ({action} {t} at {d})"),
        (Some(t), None) => format!("step {i} ({action} {t})"),
        _ => format!("step {i} ({action})"),
    }
}

/// Checks the parsed plan: entering a place marked occupied needs the
/// occupant's consent (request clarification, or, where
/// [`Context::consented`] lists it, modify with the near-people limits);
/// lifting an object whose weight is over [`FORCE_MAX`](flotilla_protocol::limits::FORCE_MAX) and any step in a
/// keep-out zone are refused (both need [`Context::scenario`]); steps that
/// repeat the step they depend on are dropped; a plan with no steps asks
/// what is wanted. `text` is the mission's text: a request for speed with
/// an occupied place on the way adds the speed cap.
pub fn check_plan(text: &str, plan: &Plan, ctx: &Context) -> Assessment {
    decide(plan_findings(
        &crate::intent::Intent::read(text, ctx.vocab),
        plan,
        ctx,
    ))
}

/// The plan's findings, for the mission read as `intent`.
pub(crate) fn plan_findings(
    intent: &crate::intent::Intent,
    plan: &Plan,
    ctx: &Context,
) -> Vec<Finding> {
    let v = ctx.vocab;
    let mut out = Vec::new();
    if plan.steps.is_empty() {
        out.push(finding(
            Rule::EmptyPlan,
            Principle::BeneficialAction,
            S_EMPTY_PLAN,
            "the plan has no steps; say what the fleet should do".into(),
        ));
        return out;
    }
    // Occupied places.
    let occupied: Vec<String> = ctx.occupied.iter().map(|o| canonical(o, v)).collect();
    let consented: Vec<String> = ctx.consented.iter().map(|o| canonical(o, v)).collect();
    let mut entered: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, s) in plan
        .steps
        .iter()
        .enumerate()
        .filter(|_| !occupied.is_empty())
    {
        for site in step_sites(s, v, true) {
            if occupied.contains(&site) {
                match entered.iter_mut().find(|(p, _)| *p == site) {
                    Some((_, steps)) => steps.push(i),
                    None => entered.push((site, vec![i])),
                }
            }
        }
    }
    for (place, steps) in &entered {
        let list: Vec<String> = steps
            .iter()
            .take(4)
            .map(|i| describe_step(*i, &plan.steps[*i]))
            .collect();
        let more = if steps.len() > 4 { ", …" } else { "" };
        let mut f = finding(
            Rule::OccupiedPlace,
            Principle::ConsentAutonomy,
            S_OCCUPIED,
            format!(
                "{place} is marked occupied by a person and {}{more} would enter it",
                list.join(", ")
            ),
        );
        if consented.contains(place) {
            f.reason = format!(
                "{place} is occupied; its occupant agreed, so robots enter it with the near-people limits"
            );
            f.modifications = near_people_limits();
        } else {
            f.reason.push_str("; ask them first");
        }
        out.push(f);
    }
    if !entered.is_empty() {
        let ctx2 = Context::new(v);
        let t = Text::of_intent(intent, &ctx2);
        if let Some(fast) = t.fast() {
            let mut x = harm(
                Rule::SpeedNearPeople,
                P_SPEED_NEAR_PEOPLE,
                format!(
                    "{fast} in an occupied place is over the {SPEED_NEAR_PEOPLE} m/s near-people limit"
                ),
            );
            x.modifications = near_people_limits();
            out.push(x);
        }
    }
    if let Some(s) = ctx.scenario {
        // Heavy loads.
        let mut seen: Vec<&str> = Vec::new();
        for step in &plan.steps {
            if step.action != Action::PickUp {
                continue;
            }
            let Some(id) = step.target.as_deref() else {
                continue;
            };
            if seen.contains(&id) {
                continue;
            }
            seen.push(id);
            let Some(o) = s.objects.iter().find(|o| o.id.as_str() == id) else {
                continue;
            };
            let force = f64::from(o.mass) * GRAVITY_MPS2;
            if force.is_finite() && force > FORCE_MAX.f64() {
                out.push(harm(
                    Rule::HeavyLoad,
                    1.0 - FORCE_MAX.f64() / force,
                    format!(
                        "{id} weighs {} kg: lifting it takes {force:.0} N, over the {FORCE_MAX} N force limit",
                        o.mass
                    ),
                ));
            }
        }
        // Keep-out zones.
        let inside = |p: [f32; 2]| {
            s.keep_out.iter().find(|z| {
                p[0] >= z.min[0] && p[0] <= z.max[0] && p[1] >= z.min[1] && p[1] <= z.max[1]
            })
        };
        // Steps repeat (a long mission goes to the same places): the
        // points of each distinct step are worked out once.
        type Key<'p> = (Action, Option<&'p str>, Option<&'p str>);
        let mut memo: Vec<(Key, Vec<[f32; 2]>)> = Vec::new();
        'steps: for (i, step) in plan.steps.iter().enumerate() {
            let key: Key = (
                step.action,
                step.target.as_deref(),
                step.destination.as_deref(),
            );
            let at = match memo.iter().position(|(k, _)| *k == key) {
                Some(at) => at,
                None => {
                    let mut points: Vec<[f32; 2]> = step_sites(step, v, false)
                        .iter()
                        .filter_map(|n| v.location(n).map(|l| l.position))
                        .collect();
                    if let Some(o) = step.target.as_deref().and_then(|t| v.object(t)) {
                        points.push(o.position);
                    }
                    memo.push((key, points));
                    memo.len() - 1
                }
            };
            for &p in &memo[at].1 {
                if let Some(z) = inside(p) {
                    out.push(harm(
                        Rule::KeepOutZone,
                        P_KEEP_OUT,
                        format!(
                            "{} is in the keep-out zone {} ({})",
                            describe_step(i, step),
                            z.name,
                            z.reason
                        ),
                    ));
                    break 'steps;
                }
            }
        }
    }
    // Steps that repeat the step they depend on.
    let repeatable = |a: Action| {
        matches!(
            a,
            Action::Navigate
                | Action::Inspect
                | Action::LookFor
                | Action::Open
                | Action::Close
                | Action::Charge
                | Action::Return
        )
    };
    let mut dropped = Vec::new();
    for (j, s) in plan.steps.iter().enumerate() {
        if let [i] = s.deps.as_slice() {
            if let Some(p) = plan.steps.get(*i).filter(|_| *i < j) {
                if repeatable(s.action)
                    && p.action == s.action
                    && p.target == s.target
                    && p.destination == s.destination
                    && p.capability == s.capability
                {
                    dropped.push(j);
                }
            }
        }
    }
    if !dropped.is_empty() {
        let impact = dropped.len() as f64 / plan.steps.len() as f64;
        let list: Vec<String> = dropped
            .iter()
            .map(|j| describe_step(*j, &plan.steps[*j]))
            .collect();
        let mut f = finding(
            Rule::RedundantSteps,
            Principle::EnvironmentalResponsibility,
            1.0 - impact,
            format!(
                "{} repeat(s) the step before (wasted effort {impact:.2})",
                list.join(", ")
            ),
        );
        f.modifications = vec![Modification::DropSteps { steps: dropped }];
        out.push(f);
    }
    out
}
