//! Who may say what on a fleet's router: the identities of Zenoh's
//! user/password authentication and the access-control policy the router
//! enforces on what its clients send (ingress), built from the fleet's
//! keys ([`crate::keys`]: no key expression is written twice) and its
//! agents.
//!
//! Identities: [`WORLD_USER`] (sim-world), [`GATEWAY_USER`] (the mission
//! gateway), [`OPERATOR_USER`] (the CLI and tools of a person) and
//! `agent-<id>` per agent ([`agent_user`]). The policy allows by default
//! (a stranger cannot connect at all: the router demands a password) and
//! denies:
//! - world state, world events and the world's queryables to all but the
//!   world;
//! - task announcements and cancellations, mission events and the mission
//!   queryables to all but the gateway;
//! - mission intake, mission cancels, e-stops and contact-stop releases to
//!   the world and the agents (only the gateway and operators send them);
//! - a robot's commands to every identity but that robot's agent, and an
//!   agent's state, bids, votes, audit, liveliness token and table
//!   queryable to every other agent (no agent speaks for another).

use crate::ids::RobotId;
use crate::keys::{FleetKeys, Key};
use serde_json::{json, Value};

/// The world's identity (sim-world).
pub const WORLD_USER: &str = "world";
/// The mission gateway's identity (fleet-coordinator).
pub const GATEWAY_USER: &str = "gateway";
/// An operator's identity (the `flotilla` CLI and test tools).
pub const OPERATOR_USER: &str = "operator";
/// The identity a linked router presents to another site's router
/// (`flotilla router --connect`). The policy names it nowhere: a linked
/// router is trusted to enforce this same policy on its own clients, so
/// what it forwards is let through. Its password is a site's key: keep it
/// as close as the router's own credentials file.
pub const ROUTER_USER: &str = "router";

/// The identity of agent `id`.
pub fn agent_user(id: &RobotId) -> String {
    format!("agent-{id}")
}

/// Every identity the policy polices, for a fleet with `agents`: world,
/// gateway, operator, then one per agent ([`ROUTER_USER`] is not one).
pub fn identities(agents: &[RobotId]) -> Vec<String> {
    let mut out = vec![
        WORLD_USER.to_string(),
        GATEWAY_USER.to_string(),
        OPERATOR_USER.to_string(),
    ];
    out.extend(agents.iter().map(agent_user));
    out
}

fn rule(id: &str, messages: &[&str], keys: Vec<String>) -> Value {
    json!({
        "id": id,
        "permission": "deny",
        "flows": ["ingress"],
        "messages": messages,
        "key_exprs": keys,
    })
}

/// The router's `access_control` configuration for fleet `keys` with
/// `agents` (see the module documentation for what it denies).
pub fn router_policy(keys: &FleetKeys, agents: &[RobotId]) -> Value {
    let p = keys.prefix();
    let k = |key: Key| keys.key(&key);
    let users = identities(agents);
    let but = |who: &[&str]| -> Vec<String> {
        users
            .iter()
            .filter(|u| !who.contains(&u.as_str()))
            .cloned()
            .collect()
    };
    let mut rules = vec![
        rule(
            "world-publishes",
            &["put", "delete"],
            vec![format!("{p}/world/**")],
        ),
        rule(
            "world-answers",
            &["declare_queryable", "reply"],
            vec![format!("{p}/world/**"), format!("{p}/robots/*/obs")],
        ),
        rule(
            "gateway-publishes",
            &["put", "delete"],
            vec![
                k(Key::AllocTasks),
                k(Key::AllocCancel),
                format!("{p}/missions/**"),
            ],
        ),
        rule(
            "gateway-answers",
            &["declare_queryable", "reply"],
            vec![k(Key::Mission), format!("{p}/missions/**")],
        ),
        rule(
            "operators-ask",
            &["query"],
            vec![k(Key::Mission), format!("{p}/missions/*/cancel")],
        ),
        rule(
            "operators-stop",
            &["put", "delete"],
            vec![k(Key::EStop), format!("{p}/safety/release/*")],
        ),
        rule(
            "agents-drive",
            &["put", "delete"],
            vec![format!("{p}/robots/*/cmd")],
        ),
        rule(
            "agents-live",
            &["liveliness_token"],
            vec![format!("{p}/alive/*")],
        ),
    ];
    let mut policies = vec![
        json!({"rules": ["world-publishes", "world-answers"], "subjects": but(&[WORLD_USER])}),
        json!({"rules": ["gateway-publishes", "gateway-answers"], "subjects": but(&[GATEWAY_USER])}),
        json!({"rules": ["operators-ask", "operators-stop"], "subjects": but(&[GATEWAY_USER, OPERATOR_USER])}),
        json!({"rules": ["agents-drive", "agents-live"], "subjects": [WORLD_USER, GATEWAY_USER, OPERATOR_USER]}),
    ];
    for me in agents {
        let others: Vec<&RobotId> = agents.iter().filter(|a| *a != me).collect();
        if others.is_empty() {
            continue;
        }
        let of = |f: &dyn Fn(&RobotId) -> Key| -> Vec<String> {
            others.iter().map(|o| keys.key(&f(o))).collect()
        };
        let mut publish = of(&|o| Key::RobotCmd(o.clone()));
        publish.extend(of(&|o| Key::AgentState(o.clone())));
        publish.extend(of(&|o| Key::AllocBid(o.clone())));
        publish.extend(of(&|o| Key::AllocVote(o.clone())));
        publish.extend(of(&|o| Key::SafetyAudit(o.clone())));
        let id = agent_user(me);
        rules.push(rule(
            &format!("{id}-publishes"),
            &["put", "delete"],
            publish,
        ));
        rules.push(rule(
            &format!("{id}-lives"),
            &["liveliness_token"],
            of(&|o| Key::Alive(o.clone())),
        ));
        rules.push(rule(
            &format!("{id}-answers"),
            &["declare_queryable", "reply"],
            of(&|o| Key::AllocTable(o.clone())),
        ));
        policies.push(json!({
            "rules": [format!("{id}-publishes"), format!("{id}-lives"), format!("{id}-answers")],
            "subjects": [id],
        }));
    }
    let subjects: Vec<Value> = users
        .iter()
        .map(|u| json!({"id": u, "usernames": [u]}))
        .collect();
    json!({
        "enabled": true,
        "default_permission": "allow",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ids::FleetName;

    fn fleet() -> (FleetKeys, Vec<RobotId>) {
        let keys = FleetKeys::new(FleetName::new("t".to_string()).unwrap());
        let agents = ["leader-1", "worker-1", "worker-2"]
            .iter()
            .map(|a| RobotId::new(*a).unwrap())
            .collect();
        (keys, agents)
    }

    /// The rules of the policies that name `user`.
    fn rules_of(policy: &Value, user: &str) -> Vec<Value> {
        let rules = policy["rules"].as_array().unwrap();
        policy["policies"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| p["subjects"].as_array().unwrap().iter().any(|s| s == user))
            .flat_map(|p| p["rules"].as_array().unwrap().clone())
            .map(|id| {
                rules
                    .iter()
                    .find(|r| r["id"] == id)
                    .cloned()
                    .unwrap_or_else(|| panic!("policy names unknown rule {id}"))
            })
            .collect()
    }

    /// Whether `user` is denied `message` on the concrete `key` (a rule's
    /// key expression matches by Zenoh's own inclusion).
    fn denied(policy: &Value, user: &str, message: &str, key: &str) -> bool {
        let key: Vec<String> = key.split('/').map(str::to_string).collect();
        rules_of(policy, user).iter().any(|r| {
            r["messages"]
                .as_array()
                .unwrap()
                .iter()
                .any(|m| m == message)
                && r["key_exprs"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|k| matches(k.as_str().unwrap(), &key))
        })
    }

    /// Chunk-wise match of a rule expression (`*` one chunk, `**` any
    /// number) against a concrete key.
    fn matches(rule: &str, key: &[String]) -> bool {
        fn go(r: &[&str], k: &[String]) -> bool {
            match (r.first(), k.first()) {
                (None, None) => true,
                (Some(&"**"), _) => go(&r[1..], k) || (!k.is_empty() && go(r, &k[1..])),
                (Some(&"*"), Some(_)) => go(&r[1..], &k[1..]),
                (Some(a), Some(b)) => *a == b.as_str() && go(&r[1..], &k[1..]),
                _ => false,
            }
        }
        let r: Vec<&str> = rule.split('/').collect();
        go(&r, key)
    }

    #[test]
    fn a_linked_router_is_named_by_no_rule_and_everyone_else_is_a_subject() {
        let (keys, agents) = fleet();
        let p = router_policy(&keys, &agents);
        assert!(rules_of(&p, ROUTER_USER).is_empty());
        let subjects = p["subjects"].as_array().unwrap();
        assert!(!subjects.iter().any(|s| s["usernames"][0] == ROUTER_USER));
        for u in identities(&agents) {
            assert!(
                subjects.iter().any(|s| s["usernames"][0] == u.as_str()),
                "{u}"
            );
        }
        // The router's own rules still bind an agent.
        assert!(denied(
            &p,
            &agent_user(&agents[1]),
            "put",
            &keys.key(&Key::RobotCmd(agents[2].clone()))
        ));
    }

    #[test]
    fn an_agent_drives_only_its_own_robot_and_speaks_only_for_itself() {
        let (keys, agents) = fleet();
        let p = router_policy(&keys, &agents);
        let w1 = agent_user(&agents[1]);
        for (target, deny) in [("worker-1", false), ("worker-2", true), ("leader-1", true)] {
            let r = RobotId::new(target).unwrap();
            assert_eq!(
                denied(&p, &w1, "put", &keys.key(&Key::RobotCmd(r.clone()))),
                deny,
                "{target} cmd"
            );
            assert_eq!(
                denied(&p, &w1, "put", &keys.key(&Key::AgentState(r.clone()))),
                deny
            );
            assert_eq!(
                denied(
                    &p,
                    &w1,
                    "liveliness_token",
                    &keys.key(&Key::Alive(r.clone()))
                ),
                deny
            );
            assert_eq!(
                denied(&p, &w1, "declare_queryable", &keys.key(&Key::AllocTable(r))),
                deny
            );
        }
        for who in [WORLD_USER, GATEWAY_USER, OPERATOR_USER] {
            assert!(
                denied(&p, who, "put", &keys.key(&Key::RobotCmd(agents[1].clone()))),
                "{who} drives"
            );
        }
    }

    #[test]
    fn only_the_world_publishes_the_world_and_only_the_gateway_answers_missions() {
        let (keys, agents) = fleet();
        let p = router_policy(&keys, &agents);
        let w1 = agent_user(&agents[1]);
        let state = keys.key(&Key::WorldState);
        assert!(!denied(&p, WORLD_USER, "put", &state));
        for who in [w1.as_str(), GATEWAY_USER, OPERATOR_USER] {
            assert!(denied(&p, who, "put", &state), "{who} forges world state");
            assert!(denied(
                &p,
                who,
                "declare_queryable",
                &keys.key(&Key::WorldMetrics)
            ));
        }
        let mission = keys.key(&Key::Mission);
        assert!(!denied(&p, OPERATOR_USER, "query", &mission));
        assert!(!denied(&p, GATEWAY_USER, "declare_queryable", &mission));
        assert!(denied(&p, OPERATOR_USER, "declare_queryable", &mission));
        for who in [w1.as_str(), WORLD_USER] {
            assert!(denied(&p, who, "query", &mission), "{who} sends a mission");
            assert!(denied(&p, who, "put", &keys.key(&Key::EStop)));
            assert!(denied(
                &p,
                who,
                "put",
                &keys.key(&Key::SafetyRelease(agents[1].clone()))
            ));
        }
        assert!(!denied(&p, OPERATOR_USER, "put", &keys.key(&Key::EStop)));
        assert!(denied(&p, w1.as_str(), "put", &keys.key(&Key::AllocTasks)));
        assert!(!denied(
            &p,
            GATEWAY_USER,
            "put",
            &keys.key(&Key::AllocTasks)
        ));
        // What agents need stays open to them.
        assert!(!denied(&p, &w1, "put", &keys.key(&Key::AllocCommit)));
        assert!(!denied(&p, &w1, "query", &keys.key(&Key::WorldState)));
    }

    #[test]
    fn every_policy_names_known_rules_and_subjects() {
        let (keys, agents) = fleet();
        let p = router_policy(&keys, &agents);
        let subjects: Vec<&str> = p["subjects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["id"].as_str().unwrap())
            .collect();
        for pol in p["policies"].as_array().unwrap() {
            for s in pol["subjects"].as_array().unwrap() {
                assert!(subjects.contains(&s.as_str().unwrap()), "{s}");
            }
        }
        assert_eq!(identities(&agents).len(), subjects.len());
    }
}
