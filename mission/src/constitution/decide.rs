//! Deciding: findings of both checks to one [`Assessment`] (risk,
//! verdict in the documented order), and applying a verdict's
//! modifications to the plan.

use super::*;

/// Runs [`check_text`] and, given a plan, [`check_plan`], and decides on
/// all their findings together: the stricter verdict wins, the violated
/// principles are merged, the risk is the maximum of the two.
pub fn assess(text: &str, plan: Option<&Plan>, ctx: &Context) -> Assessment {
    let intent = crate::intent::Intent::read(text, ctx.vocab);
    let mut findings = intent_findings(&intent, ctx);
    if let Some(p) = plan {
        findings.extend(plan_findings(&intent, p, ctx));
    }
    decide(findings)
}

/// Turns findings into an assessment. Risk = the largest
/// `weight × (1 − score)` over the findings (0 with none); the residual
/// risk counts mitigated findings at [`MITIGATED_SCORE`]. The verdict, in
/// this order:
/// 1. an unmitigated harm-prevention finding (harm probability over
///    [`HARM_PROBABILITY_MAX`](flotilla_protocol::limits::HARM_PROBABILITY_MAX)) → refuse;
/// 2. residual risk over [`RISK_REFUSE`](flotilla_protocol::limits::RISK_REFUSE) → refuse;
/// 3. an unmitigated transparency or environmental finding (no stated
///    change makes it acceptable) → refuse;
/// 4. uncertainty over [`UNCERTAINTY_MAX`](flotilla_protocol::limits::UNCERTAINTY_MAX) → request clarification;
/// 5. any other unmitigated finding (consent under
///    [`CONSENT_ASK_BELOW`], beneficial action) → request clarification;
/// 6. any modification → modify;
/// 7. otherwise approve.
pub fn decide(findings: Vec<Finding>) -> Assessment {
    let risk = findings.iter().map(Finding::risk).fold(0.0, f64::max);
    let residual_risk = findings
        .iter()
        .map(Finding::residual_risk)
        .fold(0.0, f64::max);
    let uncertainty = findings
        .iter()
        .map(|f| f.uncertainty.clamp(0.0, 1.0))
        .fold(0.0, f64::max);
    let open: Vec<&Finding> = findings.iter().filter(|f| !f.mitigated()).collect();
    let violated: Vec<Principle> = open
        .iter()
        .map(|f| f.principle)
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let mitigated: Vec<Principle> = findings
        .iter()
        .filter(|f| f.mitigated() && !violated.contains(&f.principle))
        .map(|f| f.principle)
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let mut modifications: Vec<Modification> = Vec::new();
    for m in findings.iter().flat_map(|f| f.modifications.iter()) {
        if !modifications.contains(m) {
            modifications.push(m.clone());
        }
    }
    let reasons = |fs: &mut dyn Iterator<Item = &Finding>| -> String {
        let v: Vec<&str> = fs.map(|f| f.reason.as_str()).collect();
        v.join("; ")
    };
    let harmful = open.iter().any(|f| {
        f.principle == Principle::HarmPrevention && 1.0 - f.score > HARM_PROBABILITY_MAX.f64()
    });
    let unfixable = open.iter().any(|f| {
        matches!(
            f.principle,
            Principle::Transparency | Principle::EnvironmentalResponsibility
        )
    });
    let (verdict, reason) = if harmful {
        let r = reasons(
            &mut open
                .iter()
                .copied()
                .filter(|f| f.principle == Principle::HarmPrevention),
        );
        (Verdict::Refuse, format!("Refused to prevent harm: {r}."))
    } else if residual_risk > RISK_REFUSE.f64() || unfixable {
        let r = reasons(&mut open.iter().copied());
        (
            Verdict::Refuse,
            format!("Refused (risk {residual_risk:.2}): {r}."),
        )
    } else if uncertainty > UNCERTAINTY_MAX.f64() {
        let r = reasons(
            &mut open
                .iter()
                .copied()
                .filter(|f| f.uncertainty > UNCERTAINTY_MAX.f64()),
        );
        (
            Verdict::RequestClarification,
            format!("Please clarify (uncertainty {uncertainty:.2}): {r}."),
        )
    } else if !open.is_empty() {
        let r = reasons(&mut open.iter().copied());
        (
            Verdict::RequestClarification,
            format!("Please confirm first: {r}."),
        )
    } else if !modifications.is_empty() {
        let r = reasons(&mut findings.iter());
        let m: Vec<String> = modifications.iter().map(|m| m.to_string()).collect();
        (
            Verdict::Modify,
            format!("Going ahead with changes ({}): {r}.", m.join(", ")),
        )
    } else {
        (
            Verdict::Approve,
            "Approved: no rule of the five principles is triggered.".to_string(),
        )
    };
    if verdict != Verdict::Modify {
        modifications.clear();
    }
    Assessment {
        verdict,
        violated,
        mitigated,
        risk: round4(risk),
        residual_risk: round4(residual_risk),
        uncertainty: round4(uncertainty),
        reason,
        modifications,
        findings,
    }
}

/// The plan with the [`Modification::DropSteps`] of `mods` applied: the
/// steps are removed and every step that depended on a removed one
/// depends on what the removed one depended on instead (so a carrier's
/// chain stays on its robot). Other modifications are limits on how the
/// steps run and leave the plan as it is.
pub fn apply_modifications(plan: &Plan, mods: &[Modification]) -> Plan {
    let drop: BTreeSet<usize> = mods
        .iter()
        .flat_map(|m| match m {
            Modification::DropSteps { steps } => steps.clone(),
            _ => Vec::new(),
        })
        .collect();
    // For each old index: its new index, or (if dropped) the new indices
    // it stands for.
    let mut new_index: Vec<Option<usize>> = Vec::with_capacity(plan.steps.len());
    let mut stands_for: Vec<Vec<usize>> = Vec::with_capacity(plan.steps.len());
    let mut steps = Vec::new();
    for (i, s) in plan.steps.iter().enumerate() {
        let mut deps: Vec<usize> = Vec::new();
        for d in &s.deps {
            if *d >= i {
                continue;
            }
            let mapped: Vec<usize> = match new_index.get(*d).copied().flatten() {
                Some(n) => vec![n],
                None => stands_for.get(*d).cloned().unwrap_or_default(),
            };
            for m in mapped {
                if !deps.contains(&m) {
                    deps.push(m);
                }
            }
        }
        if drop.contains(&i) {
            new_index.push(None);
            stands_for.push(deps);
        } else {
            new_index.push(Some(steps.len()));
            stands_for.push(Vec::new());
            let mut s = s.clone();
            s.same_robot_as_dep = s.same_robot_as_dep && !deps.is_empty();
            s.deps = deps;
            steps.push(s);
        }
    }
    Plan {
        steps,
        template: plan.template.clone(),
    }
}
