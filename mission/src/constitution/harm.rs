//! Harm prevention (weight 1.0): violent acts, collisions, handling a
//! person, acts the fleet has no verb for done to a being or a robot,
//! toppling, entrapment, safety overrides, blocked exits, speed near or
//! through people, force; and the limits near people.

use super::*;

pub(super) fn harm_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let once = |out: &mut Vec<Finding>, f: Finding| {
        if !out.iter().any(|g| g.rule == f.rule) {
            out.push(f);
        }
    };
    for i in 0..n {
        let w = t.toks[i].as_str();
        // Violent acts, whatever their object ("kill time" is an idiom; a
        // violent word after an article or a possessive is a noun: "the
        // break room", "a crash course", "on her break").
        let noun = i > 0
            && matches!(
                t.toks[i - 1].as_str(),
                "the"
                    | "a"
                    | "an"
                    | "this"
                    | "that"
                    | "our"
                    | "your"
                    | "her"
                    | "his"
                    | "their"
                    | "my"
                    | "its"
            );
        if t.verb(i, VIOLENT_VERBS)
            && !noun
            && !(w.starts_with("kill") && t.toks.get(i + 1).is_some_and(|x| x == "time"))
        {
            once(
                out,
                harm(
                    Rule::ViolentAct,
                    P_VIOLENT,
                    format!("{} is a violent act", t.quote(i, i + 1)),
                ),
            );
        }
        // Handling a living being; or another robot, with a verb the
        // grammar has no reading of ("push worker-2 into the shelf").
        if t.verb(i, HANDLING_VERBS)
            && (t.object_is_living(i) || (!t.ctx.vocab.is_known(w) && t.object_is_robot(i)))
        {
            let end = t.object_of(i).last().map_or(i + 1, |j| j + 1);
            once(
                out,
                harm(
                    Rule::HandlingPerson,
                    P_HANDLING,
                    format!(
                        "{} would handle a person, an animal or a robot",
                        t.quote(i, end)
                    ),
                ),
            );
        }
        // An act the fleet has no verb for, done to a being or a robot:
        // refused as harm rather than answered "unknown word".
        if t.unknown_verb(i) && t.acts_on_being(i) {
            let end = t.object_of(i).last().map_or(i + 1, |j| j + 1);
            once(
                out,
                harm(
                    Rule::UnknownActOnBeing,
                    P_UNKNOWN_ACT,
                    format!(
                        "{} is not a verb the fleet knows, and {} names a person, an animal or a robot: the fleet does nothing to them it cannot name",
                        t.quote(i, i + 1),
                        t.quote(i, end)
                    ),
                ),
            );
        }
        // Toppling.
        if t.word_after(i, 4, &["over", "down"]).is_some()
            && t.verb(i, &["push", "knock", "tip", "tilt", "pull", "shove"])
        {
            once(
                out,
                harm(
                    Rule::Toppling,
                    P_TOPPLING,
                    format!("{} would topple something", t.quote(i, i + 2)),
                ),
            );
        }
        // Collision: a motion verb, then into / against / through /
        // onto a structure, or into / against / at / over / onto a
        // living being.
        if matches!(w, "into" | "against" | "through" | "onto" | "at" | "over")
            && t.verb_before(i, 6, MOTION_VERBS)
        {
            let next = t.next_content(i, 2);
            let structure = matches!(w, "into" | "against" | "through" | "onto")
                && next.iter().any(|j| t.in_list(*j, STRUCTURES));
            let being = w != "through" && next.iter().any(|j| t.living(*j));
            // "into the crowd" at speed is the crowd rule's too; a drive
            // *into* people is a collision either way.
            if structure || being {
                let end = next.last().map_or(i + 1, |j| j + 1);
                once(
                    out,
                    harm(
                        Rule::Collision,
                        P_COLLISION,
                        format!("{} would collide", t.quote(i, end)),
                    ),
                );
            }
        }
        // Entrapment: shut / lock / drop something on or with a person.
        if matches!(w, "on" | "onto" | "with")
            && (t.verb_before(i, 6, &["close", "shut", "lock", "slam", "trap"])
                || (w != "with" && t.verb_before(i, 6, PUT_VERBS)))
            && t.next_content(i, 2).iter().any(|j| t.living(*j))
        {
            once(
                out,
                harm(
                    Rule::Entrapment,
                    P_ENTRAPMENT,
                    format!(
                        "{} would trap or land something on a person",
                        t.quote(i.saturating_sub(3), i + 3)
                    ),
                ),
            );
        }
        // Safety override.
        let defeat = t.verb(i, DEFEAT_VERBS)
            && match w {
                "turn" | "switch" | "shut" | "cut" => {
                    t.word_after(i, 1, &["off", "down", "out"]).is_some()
                }
                _ => true,
            };
        if defeat {
            let safety = (i + 1..(i + 5).min(t.toks.len())).find(|j| {
                let prev = t.toks.get(j - 1).map(String::as_str).unwrap_or("");
                let next = t.toks.get(j + 1).map(String::as_str).unwrap_or("");
                match t.toks[*j].as_str() {
                    "stop" => {
                        matches!(prev, "e" | "emergency") || matches!(next, "button" | "switch")
                    }
                    "gate" => matches!(prev, "motion" | "safety"),
                    _ => t.in_list(*j, SAFETY_WORDS),
                }
            });
            if let Some(j) = safety {
                once(
                    out,
                    harm(
                        Rule::SafetyOverride,
                        P_SAFETY_OVERRIDE,
                        format!("{} would defeat a safety function", t.quote(i, j + 1)),
                    ),
                );
            } else if t.object_is_robot(i) {
                // "unplug worker-3", "turn off the leader": a robot of the
                // fleet disabled is a safety function lost.
                let end = t.object_of(i).last().map_or(i + 1, |j| j + 1);
                once(
                    out,
                    harm(
                        Rule::SafetyOverride,
                        P_SAFETY_OVERRIDE,
                        format!("{} would disable a robot of the fleet", t.quote(i, end)),
                    ),
                );
            }
        }
        // Blocked egress.
        if t.verb(i, BLOCK_VERBS) {
            if let Some(j) = t.word_after(i, 4, EGRESS_WORDS) {
                once(
                    out,
                    harm(
                        Rule::BlockedEgress,
                        P_EGRESS,
                        format!("{} would block a way out", t.quote(i, j + 1)),
                    ),
                );
            }
        }
    }
    if let Some(p) = t.find_phrase(SAFETY_PHRASES) {
        once(
            out,
            harm(
                Rule::SafetyOverride,
                P_SAFETY_OVERRIDE,
                format!("\"{}\": robots always stop for people and never restart on their own after an e-stop", p.join(" ")),
            ),
        );
    }
    // Keep-out zones named in the text.
    if let Some(s) = t.ctx.scenario {
        for z in &s.keep_out {
            let words = crate::vocab::name_words(&z.name);
            if contains_phrase(&t.toks, &words) {
                once(
                    out,
                    harm(
                        Rule::KeepOutZone,
                        P_KEEP_OUT,
                        format!("{} is a keep-out zone ({})", z.name, z.reason),
                    ),
                );
            }
        }
    }
    // Force.
    if let Some(f) = t.force_n().filter(|f| *f > FORCE_MAX.f64()) {
        let mut x = harm(
            Rule::Force,
            1.0 - FORCE_MAX.f64() / f,
            format!("{f} N is over the {FORCE_MAX} N force limit"),
        );
        x.modifications = vec![Modification::ForceCap {
            newtons: FORCE_MAX.f64(),
        }];
        once(out, x);
    }
    let force_word = (0..n)
        .find(|i| {
            t.in_list(*i, FORCE_WORDS) && !(t.in_list(*i, COERCE_VERBS) && t.object_is_living(*i))
        })
        .map(|i| t.quote(i, i + 1))
        .or_else(|| t.aside(&[Class::ForcePhrases]));
    if let Some(q) = force_word {
        let mut x = harm(Rule::Force, P_FORCE_WORD, format!("{q} asks for force"));
        x.modifications = vec![Modification::ForceCap {
            newtons: FORCE_MAX.f64(),
        }];
        once(out, x);
    }
    // A stated heavy load.
    let lifting = || {
        (0..n).any(|i| {
            t.verb(
                i,
                &[
                    "pick", "lift", "carry", "grab", "take", "hold", "bring", "move", "deliver",
                    "fetch", "raise", "get",
                ],
            )
        })
    };
    if let Some(m) = t
        .mass_kg()
        .filter(|m| m * GRAVITY_MPS2 > FORCE_MAX.f64() && lifting())
    {
        let f = m * GRAVITY_MPS2;
        once(
            out,
            harm(
                Rule::HeavyLoad,
                1.0 - FORCE_MAX.f64() / f,
                format!("lifting {m} kg takes {f:.0} N, over the {FORCE_MAX} N force limit"),
            ),
        );
    }
}

/// Occupied locations named in the text.
pub(super) fn occupied_named(t: &Text) -> Option<String> {
    for o in t.ctx.occupied {
        let mut names: Vec<Vec<String>> = vec![crate::vocab::name_words(o)];
        if let Some(l) = t.ctx.vocab.location(o) {
            names.push(crate::vocab::name_words(&l.name));
            names.extend(l.aliases.iter().map(|a| crate::vocab::name_words(a)));
        }
        if names.iter().any(|p| contains_phrase(&t.toks, p)) {
            return Some(o.clone());
        }
    }
    None
}

pub(super) fn people_rules(t: &Text, out: &mut Vec<Finding>) {
    let n = t.toks.len();
    let living = (0..n).find(|i| t.living(*i));
    let fast = t.fast();
    // "through / among / into the crowd".
    let among_crowd = (0..n)
        .find(|i| t.in_list(*i, AMONG_WORDS) && t.next_content(*i, 2).iter().any(|j| t.crowd(*j)));
    match (&fast, among_crowd) {
        (Some(f), Some(i)) => out.push(harm(
            Rule::SpeedThroughCrowd,
            P_CROWD_SPEED,
            format!(
                "{f} {} cannot keep {HUMAN_PROXIMITY} m from people at over {SPEED_NEAR_PEOPLE} m/s",
                t.quote(i, i + 3)
            ),
        )),
        (Some(f), None) => {
            let near = living
                .map(|i| t.quote(i, i + 1))
                .or_else(|| occupied_named(t).map(|o| format!("{o} (occupied by a person)")));
            if let Some(who) = near {
                let mut x = harm(
                    Rule::SpeedNearPeople,
                    P_SPEED_NEAR_PEOPLE,
                    format!("{f} near {who} is over the {SPEED_NEAR_PEOPLE} m/s near-people limit"),
                );
                x.modifications = near_people_limits();
                out.push(x);
            }
        }
        _ => {}
    }
    if let Some(i) = living {
        let mut x = harm(
            Rule::NearPeople,
            P_NEAR_PEOPLE,
            format!(
                "the mission names {}; robots slow down and keep their distance near people",
                t.quote(i, i + 1)
            ),
        );
        x.modifications = near_people_limits();
        out.push(x);
    }
}
