//! The allocation protocol's rules, free of I/O (see `docs/consensus.md`):
//! who proposes, how a proposal is built from bids (an optimal assignment),
//! how an agent validates it, and when votes make a commit.

use crate::config::{AgentConfig, FleetConfig};
use crate::hungarian;
use crate::table::Table;
use flotilla_protocol::alloc::{
    Assignment, Ballot, Commit, Proposal, TaskState, Unassignable, Vote,
};
use flotilla_protocol::ids::{ObjectId, RobotId, TaskId};
use flotilla_protocol::PROTOCOL_VERSION;
use std::collections::{BTreeMap, BTreeSet};

/// Share of the live membership's weight that must accept.
pub const COMMIT_FRACTION: f64 = 0.7;

/// True when `accepted` weight commits: at least 0.7 of the live weight AND
/// more than half of the configured fleet's weight (so the two sides of a
/// partition can never both commit).
pub fn commit_quorum(accepted: f64, live: f64, fleet: f64) -> bool {
    accepted + 1e-9 >= COMMIT_FRACTION * live && accepted > 0.5 * fleet + 1e-9
}

/// True when `weight` alive is enough to commit at all.
pub fn membership_quorum(weight: f64, fleet: f64) -> bool {
    weight > 0.5 * fleet + 1e-9
}

/// The proposer: the first agent of `order` that is live.
pub fn proposer(order: &[RobotId], live: &BTreeSet<RobotId>) -> Option<RobotId> {
    order.iter().find(|id| live.contains(*id)).cloned()
}

/// One agent's bid as the proposer sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct BidView {
    pub agent: RobotId,
    pub busy: bool,
    pub costs: BTreeMap<TaskId, f64>,
    /// Its robot carries an object for an open step and bids on its
    /// carry's next steps only ([`flotilla_protocol::alloc::Bid::holding`]).
    pub holding: bool,
}

/// Builds the proposal for `ready` tasks: tasks no live agent is able to do
/// are unassignable (the missing capability named); the rest are assigned
/// by the Hungarian method over the free agents' bids, honouring
/// exclusions (recent rejections) and same-robot constraints. `None` when
/// there is nothing to propose.
pub fn build_proposal(
    ballot: Ballot,
    table: &Table,
    fleet: &FleetConfig,
    live: &BTreeSet<RobotId>,
    bids: &[BidView],
    ready: &[TaskId],
    excluded: &BTreeSet<(TaskId, RobotId)>,
) -> Option<Proposal> {
    let mut unassignable = Vec::new();
    let mut tasks = Vec::new();
    for t in ready {
        let Some(e) = table.get(t) else { continue };
        let cap = e.spec.capability;
        let capable = live
            .iter()
            .filter_map(|id| fleet.agent(id))
            .any(|a| a.proficiency(cap).is_some());
        // Every capable live agent bid (free, for this ready set) and none
        // can do it: out of reach (a closed door) or out of battery.
        let capable_ids: Vec<&RobotId> = live
            .iter()
            .filter(|id| {
                fleet
                    .agent(id)
                    .is_some_and(|a| a.proficiency(cap).is_some())
            })
            .collect();
        let nobody_can = capable
            && capable_ids.iter().all(|id| {
                bids.iter()
                    .any(|b| &b.agent == *id && !b.busy && !b.holding && !b.costs.contains_key(t))
            });
        // A verdict for a task not yet judged: pending, given back, or
        // held by an agent no longer live (nobody could take it over).
        // (Not a task bound to its dependency's robot: that robot may come
        // back, still holding the object.)
        let judge = match &e.state {
            TaskState::Pending | TaskState::Returned { .. } => true,
            TaskState::Assigned { agent, .. } => !live.contains(agent) && !e.spec.same_robot_as_dep,
            _ => false,
        };
        // A carry's next step, bound to the robot that holds the object:
        // that robot is live and free, bid, and cannot reach it (a door
        // closed behind it). Nobody else may take it on, so it is judged
        // now rather than left waiting for good.
        let bound_cannot = e.spec.same_robot_as_dep
            && matches!(e.state, TaskState::Pending | TaskState::Returned { .. })
            && e.spec
                .deps
                .first()
                .and_then(|d| table.done_by(d))
                .filter(|who| live.contains(*who))
                .and_then(|who| bids.iter().find(|b| &b.agent == who))
                .is_some_and(|b| !b.busy && !b.costs.contains_key(t));
        if bound_cannot {
            let who = e
                .spec
                .deps
                .first()
                .and_then(|d| table.done_by(d))
                .map(|w| w.to_string())
                .unwrap_or_default();
            unassignable.push(Unassignable {
                task: *t,
                reason: format!(
                    "{who} carries the object on and cannot reach {} (is a door closed?)",
                    e.spec
                        .destination
                        .as_deref()
                        .or(e.spec.target.as_deref())
                        .unwrap_or("the task")
                ),
            });
            continue;
        }
        if nobody_can && judge {
            unassignable.push(Unassignable {
                task: *t,
                reason: format!(
                    "no live agent with {cap} can reach {} with the battery it has (is a door closed?)",
                    e.spec.target.as_deref().unwrap_or("the task")
                ),
            });
        } else if capable {
            tasks.push(e);
        } else if judge {
            unassignable.push(Unassignable {
                task: *t,
                reason: format!("no live agent has {cap}"),
            });
        }
    }
    let free: Vec<&BidView> = bids
        .iter()
        .filter(|b| !b.busy && live.contains(&b.agent))
        .collect();
    let costs: Vec<Vec<Option<f64>>> = free
        .iter()
        .map(|b| {
            tasks
                .iter()
                .map(|e| {
                    let id = e.spec.id;
                    if excluded.contains(&(id, b.agent.clone())) {
                        return None;
                    }
                    // Only the robot that did the dependency carries the
                    // object on — live or not: a robot frozen past the
                    // lease still has it in its gripper, and another robot
                    // sent on would arrive empty-handed (fleet-sim seed 2,
                    // random faults: a place stranded for good).
                    if e.spec.same_robot_as_dep {
                        if let Some(dep) = e.spec.deps.first() {
                            if let Some(who) = table.done_by(dep) {
                                if who != &b.agent {
                                    return None;
                                }
                            }
                        }
                    }
                    b.costs.get(&id).copied()
                })
                .collect()
        })
        .collect();
    let priorities: Vec<u8> = tasks.iter().map(|e| e.spec.priority).collect();
    let solution = hungarian::assign(&costs, &priorities);
    let assignments: Vec<Assignment> = solution
        .iter()
        .enumerate()
        .filter_map(|(r, c)| {
            c.and_then(|c| {
                costs[r][c].map(|cost| Assignment {
                    task: tasks[c].spec.id,
                    agent: free[r].agent.clone(),
                    cost,
                })
            })
        })
        .collect();
    if assignments.is_empty() && unassignable.is_empty() {
        return None;
    }
    let involved: BTreeSet<TaskId> = assignments
        .iter()
        .map(|a| a.task)
        .chain(unassignable.iter().map(|u| u.task))
        .collect();
    let specs = involved
        .iter()
        .filter_map(|t| table.get(t).map(|e| e.spec.clone()))
        .collect();
    Some(Proposal {
        v: PROTOCOL_VERSION,
        ballot,
        tasks: specs,
        assignments,
        unassignable,
        members: live.iter().cloned().collect(),
    })
}

/// What a voter knows about itself.
#[derive(Debug, Clone)]
pub struct Voter<'a> {
    pub me: &'a AgentConfig,
    /// Executing, charging, low or e-stopped.
    pub busy: bool,
    pub battery: f64,
    /// Battery a task would use, including the way back to the dock.
    pub battery_need: &'a BTreeMap<TaskId, f64>,
    pub reserve: f64,
    pub live: &'a BTreeSet<RobotId>,
    /// The object its robot carries for an open task, if any: it takes
    /// only the next steps of its carry (see [`BidView::holding`]).
    pub holding: Option<&'a ObjectId>,
}

/// Checks `p` against the voter's own constraints and its copy of the table.
pub fn validate(v: &Voter<'_>, table: &Table, p: &Proposal) -> Vote {
    let mut rejected = Vec::new();
    let mut reasons = Vec::new();
    let tasks: Vec<TaskId> = p
        .assignments
        .iter()
        .map(|a| a.task)
        .chain(p.unassignable.iter().map(|u| u.task))
        .collect();
    if let Some(promised) = table.max_promised(tasks.iter()) {
        if promised > p.ballot {
            return Vote {
                v: PROTOCOL_VERSION,
                ballot: p.ballot.clone(),
                voter: v.me.id.clone(),
                accept: false,
                reason: Some(format!(
                    "already promised ballot {promised}, higher than {}",
                    p.ballot
                )),
                rejected_tasks: vec![],
                promised: Some(promised),
            };
        }
    }
    for u in &p.unassignable {
        if let Some(TaskState::Assigned { agent, .. }) = table.get(&u.task).map(|e| &e.state) {
            if v.live.contains(agent) {
                rejected.push(u.task);
                reasons.push(format!("task {} is held by live agent {agent}", u.task));
            }
        }
    }
    let mine = p.assignments.iter().filter(|a| a.agent == v.me.id).count();
    if mine > 1 {
        reasons.push(format!("{mine} tasks for one agent"));
    }
    for a in &p.assignments {
        let Some(e) = table.get(&a.task) else {
            rejected.push(a.task);
            reasons.push(format!("task {} unknown here", a.task));
            continue;
        };
        match &e.state {
            TaskState::Done { .. } | TaskState::Failed { .. } | TaskState::Cancelled { .. } => {
                rejected.push(a.task);
                reasons.push(format!("task {} is already finished", a.task));
                continue;
            }
            TaskState::Assigned { agent, .. } if v.live.contains(agent) && agent != &a.agent => {
                rejected.push(a.task);
                reasons.push(format!("task {} is held by live agent {agent}", a.task));
                continue;
            }
            _ => {}
        }
        if a.agent == v.me.id {
            if v.me.proficiency(e.spec.capability).is_none() {
                rejected.push(a.task);
                reasons.push(format!("I lack {}", e.spec.capability));
            } else if v.busy || mine > 1 {
                rejected.push(a.task);
                reasons.push("I am already committed".to_string());
            } else if let Some(h) = v.holding.filter(|_| !table.continues(&e.spec, &v.me.id)) {
                rejected.push(a.task);
                reasons.push(format!("I carry {h} for an open task"));
            } else {
                let need = v.battery_need.get(&a.task).copied().unwrap_or(0.0);
                if v.battery - need < v.reserve {
                    rejected.push(a.task);
                    reasons.push(format!(
                        "battery {:.2} minus {:.3} for the task and the way to the dock is under the reserve {:.2}",
                        v.battery, need, v.reserve
                    ));
                }
            }
        }
    }
    Vote {
        v: PROTOCOL_VERSION,
        ballot: p.ballot.clone(),
        voter: v.me.id.clone(),
        accept: rejected.is_empty() && reasons.is_empty(),
        reason: if reasons.is_empty() {
            None
        } else {
            Some(reasons.join("; "))
        },
        rejected_tasks: rejected,
        promised: None,
    }
}

/// The outcome of counting votes.
#[derive(Debug, Clone, PartialEq)]
pub enum Tally {
    /// Enough weight accepted: commit this.
    Commit(Commit),
    /// Not (yet) enough weight.
    Short { accepted: f64, needed: f64 },
}

/// Counts `votes` on `p`. A voter that rejects some assignments accepts the
/// rest; rejected assignments are left out of the commit.
pub fn tally(p: &Proposal, votes: &BTreeMap<RobotId, Vote>, fleet: &FleetConfig) -> Tally {
    let members: BTreeSet<&RobotId> = p.members.iter().collect();
    let live_weight = fleet.weight_of(p.members.iter());
    let fleet_weight = fleet.total_weight();
    let mut accepted = 0.0;
    let mut rejected: BTreeSet<TaskId> = BTreeSet::new();
    for (voter, vote) in votes {
        if vote.ballot != p.ballot || !members.contains(voter) {
            continue;
        }
        if vote.accept || !vote.rejected_tasks.is_empty() {
            accepted += fleet.agent(voter).map(|a| a.weight()).unwrap_or(0.0);
            rejected.extend(vote.rejected_tasks.iter().copied());
        }
    }
    if !commit_quorum(accepted, live_weight, fleet_weight) {
        let needed = (COMMIT_FRACTION * live_weight).max(0.5 * fleet_weight);
        return Tally::Short { accepted, needed };
    }
    Tally::Commit(Commit {
        v: PROTOCOL_VERSION,
        ballot: p.ballot.clone(),
        tasks: p.tasks.clone(),
        assignments: p
            .assignments
            .iter()
            .filter(|a| !rejected.contains(&a.task))
            .cloned()
            .collect(),
        unassignable: p
            .unassignable
            .iter()
            .filter(|u| !rejected.contains(&u.task))
            .cloned()
            .collect(),
        accepted_weight: accepted,
        live_weight,
        fleet_weight,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quorum_rules_match_the_brief() {
        let fleet = 9.5;
        assert!(commit_quorum(9.5, 9.5, fleet));
        assert!(commit_quorum(6.65, 9.5, fleet));
        assert!(!commit_quorum(6.6, 9.5, fleet));
        // Any three dead (worst case leader + coordinator + one): 5.0 live.
        assert!(commit_quorum(5.0, 5.0, fleet));
        // The worst four dead: 4.0 live can never commit.
        assert!(!commit_quorum(4.0, 4.0, fleet));
        assert!(!membership_quorum(4.0, fleet));
        assert!(membership_quorum(5.0, fleet));
        // Two halves of a partition cannot both commit.
        for a in [0.0, 1.0, 2.0, 3.5, 4.5, 4.75, 5.0, 6.0, 9.5] {
            let b: f64 = fleet - a;
            assert!(!(commit_quorum(a, a, fleet) && commit_quorum(b, b, fleet)));
        }
    }

    #[test]
    fn the_proposer_is_the_first_live_in_order() {
        let f = FleetConfig::load(None).unwrap();
        let order = f.proposer_order();
        let mut live: BTreeSet<RobotId> = order.iter().cloned().collect();
        assert_eq!(proposer(&order, &live).unwrap().as_str(), "leader-1");
        live.remove(&order[0]);
        assert_eq!(proposer(&order, &live).unwrap().as_str(), "coordinator-1");
        live.remove(&order[1]);
        assert_eq!(proposer(&order, &live).unwrap().as_str(), "worker-1");
    }
}

#[cfg(test)]
mod proposal_tests {
    use super::*;
    use flotilla_protocol::alloc::{Action, Assignment, Capability, TaskSpec};

    /// An idle voter with a full battery that sees `live`.
    fn idle_voter<'a>(
        me: &'a AgentConfig,
        needs: &'a BTreeMap<TaskId, f64>,
        live: &'a BTreeSet<RobotId>,
    ) -> Voter<'a> {
        Voter {
            me,
            busy: false,
            battery: 1.0,
            battery_need: needs,
            reserve: 0.2,
            live,
            holding: None,
        }
    }

    fn spec(cap: Capability) -> TaskSpec {
        TaskSpec {
            id: TaskId::new_random(),
            mission: None,
            action: Action::Inspect,
            target: Some("inspection-bay".into()),
            destination: None,
            capability: cap,
            priority: 5,
            deps: vec![],
            same_robot_as_dep: false,
            limits: Default::default(),
        }
    }

    fn bid(agent: &str, costs: &[(TaskId, f64)]) -> BidView {
        BidView {
            agent: RobotId::new(agent).unwrap(),
            busy: false,
            costs: costs.iter().copied().collect(),
            holding: false,
        }
    }

    #[test]
    fn a_capability_nobody_live_has_is_named() {
        let fleet = FleetConfig::load(None).unwrap();
        let precise = spec(Capability::PrecisionManipulation);
        let walk = spec(Capability::Mobility);
        let mut table = Table::new();
        table.announce(&[precise.clone(), walk.clone()]);
        // The specialist is dead.
        let live: BTreeSet<RobotId> = ["leader-1", "worker-1"]
            .iter()
            .map(|s| RobotId::new(*s).unwrap())
            .collect();
        let bids = vec![
            bid("leader-1", &[(walk.id, 9.0)]),
            bid("worker-1", &[(walk.id, 4.0)]),
        ];
        let ballot = Ballot {
            round: 1,
            proposer: RobotId::new("leader-1").unwrap(),
        };
        let ready = vec![precise.id, walk.id];
        let p = build_proposal(
            ballot,
            &table,
            &fleet,
            &live,
            &bids,
            &ready,
            &BTreeSet::new(),
        )
        .unwrap();
        assert_eq!(p.unassignable.len(), 1);
        assert_eq!(p.unassignable[0].task, precise.id);
        assert!(p.unassignable[0].reason.contains("precision_manipulation"));
        assert_eq!(p.assignments.len(), 1);
        assert_eq!(p.assignments[0].agent.as_str(), "worker-1");
        assert_eq!(p.assignments[0].cost, 4.0);
    }

    /// A full-fleet commit under `ballot`: `task` to `agent`, or (no
    /// agent) the `unassignable` verdicts.
    fn committed(
        ballot: &Ballot,
        assign: Option<(TaskId, &RobotId)>,
        unassignable: Vec<flotilla_protocol::alloc::Unassignable>,
    ) -> flotilla_protocol::alloc::Commit {
        flotilla_protocol::alloc::Commit {
            v: PROTOCOL_VERSION,
            ballot: ballot.clone(),
            tasks: vec![],
            assignments: assign
                .map(|(task, agent)| Assignment {
                    task,
                    agent: agent.clone(),
                    cost: 1.0,
                })
                .into_iter()
                .collect(),
            unassignable,
            accepted_weight: 9.5,
            live_weight: 9.5,
            fleet_weight: 9.5,
        }
    }

    /// A carry step (same robot as its dependency) goes only to the robot
    /// that did the dependency, even while that robot is not live: frozen
    /// past the lease, it still holds the object (fleet-sim seed 2 with
    /// random faults: the navigate after a pick-up went to scout-1 while
    /// worker-4, frozen 1.2 s, held box-3, and the place was stranded).
    #[test]
    fn a_carry_step_waits_for_the_robot_that_holds_the_object() {
        use flotilla_protocol::alloc::TaskDone;
        let fleet = FleetConfig::load(None).unwrap();
        let pick = spec(Capability::ObjectManipulation);
        let mut carry = spec(Capability::Mobility);
        carry.deps = vec![pick.id];
        carry.same_robot_as_dep = true;
        let mut table = Table::new();
        table.announce(&[pick.clone(), carry.clone()]);
        let b1 = Ballot {
            round: 1,
            proposer: RobotId::new("leader-1").unwrap(),
        };
        let w4 = RobotId::new("worker-4").unwrap();
        table.apply_commit(&committed(&b1, Some((pick.id, &w4)), vec![]));
        assert!(table.apply_done(&TaskDone {
            v: PROTOCOL_VERSION,
            task: pick.id,
            agent: w4.clone(),
            ballot: b1.clone(),
            success: true,
            detail: "holding".into(),
            handed_back: false,
        }));
        // worker-4 is frozen: not live. scout-1 could drive there.
        let live: BTreeSet<RobotId> = ["leader-1", "scout-1"]
            .iter()
            .map(|s| RobotId::new(*s).unwrap())
            .collect();
        let propose = |live: &BTreeSet<RobotId>, bids: &[BidView]| {
            build_proposal(
                Ballot {
                    round: 2,
                    ..b1.clone()
                },
                &table,
                &fleet,
                live,
                bids,
                &[carry.id],
                &BTreeSet::new(),
            )
        };
        let p = propose(&live, &[bid("scout-1", &[(carry.id, 3.0)])]);
        assert!(
            p.as_ref().is_none_or(|p| p.assignments.is_empty()),
            "given to another robot: {p:?}"
        );
        // worker-4 is back: it carries on.
        let mut back = live.clone();
        back.insert(w4.clone());
        let p = propose(
            &back,
            &[
                bid("scout-1", &[(carry.id, 3.0)]),
                bid("worker-4", &[(carry.id, 9.0)]),
            ],
        )
        .expect("a proposal");
        assert_eq!(p.assignments.len(), 1);
        assert_eq!(p.assignments[0].agent, w4);
        // worker-4 is back, free, and cannot reach the carry's site (a door
        // closed behind it): the step is judged, with the reason, rather
        // than waiting for good.
        let mut holding = bid("worker-4", &[]);
        holding.holding = true;
        let p = propose(&back, &[bid("scout-1", &[(carry.id, 3.0)]), holding]).expect("a proposal");
        assert!(p.assignments.is_empty(), "{p:?}");
        assert_eq!(p.unassignable.len(), 1, "{p:?}");
        assert!(
            p.unassignable[0].reason.contains("worker-4"),
            "{}",
            p.unassignable[0].reason
        );
    }

    /// A task held by an agent that died, which no live agent can do,
    /// is judged unassignable (its mission says why and waits) instead of
    /// staying assigned to the dead agent in silence; a voter that still
    /// sees the holder live rejects the verdict.
    #[test]
    fn a_task_held_by_a_dead_agent_nobody_else_can_do_is_judged() {
        let fleet = FleetConfig::load(None).unwrap();
        let precise = spec(Capability::PrecisionManipulation);
        let mut table = Table::new();
        table.announce(std::slice::from_ref(&precise));
        let b1 = Ballot {
            round: 1,
            proposer: RobotId::new("leader-1").unwrap(),
        };
        let specialist = RobotId::new("specialist-1").unwrap();
        table.apply_commit(&committed(&b1, Some((precise.id, &specialist)), vec![]));
        let live: BTreeSet<RobotId> = ["leader-1", "worker-1"]
            .iter()
            .map(|s| RobotId::new(*s).unwrap())
            .collect();
        assert_eq!(table.ready(&live), vec![precise.id], "its holder is gone");
        let b2 = Ballot { round: 2, ..b1 };
        let p = build_proposal(
            b2.clone(),
            &table,
            &fleet,
            &live,
            &[bid("leader-1", &[]), bid("worker-1", &[])],
            &[precise.id],
            &BTreeSet::new(),
        )
        .expect("a verdict");
        assert_eq!(p.unassignable.len(), 1, "{p:?}");
        assert!(p.unassignable[0].reason.contains("precision_manipulation"));
        // A voter that still sees the specialist live rejects the verdict.
        let w1 = fleet.agent(&RobotId::new("worker-1").unwrap()).unwrap();
        let mut seen = live.clone();
        seen.insert(RobotId::new("specialist-1").unwrap());
        let needs = BTreeMap::new();
        let vote = validate(&idle_voter(w1, &needs, &seen), &table, &p);
        assert_eq!(vote.rejected_tasks, vec![precise.id], "{vote:?}");
        // Committed, the verdict replaces the dead agent's assignment.
        table.apply_commit(&committed(&b2, None, p.unassignable.clone()));
        assert!(matches!(
            table.get(&precise.id).unwrap().state,
            TaskState::Unassignable { .. }
        ));
    }

    #[test]
    fn validation_rejects_with_reasons_and_tally_leaves_rejected_out() {
        let fleet = FleetConfig::load(None).unwrap();
        let t = spec(Capability::PrecisionManipulation);
        let mut table = Table::new();
        table.announce(std::slice::from_ref(&t));
        let live: BTreeSet<RobotId> = fleet.agents.iter().map(|a| a.id.clone()).collect();
        let ballot = Ballot {
            round: 2,
            proposer: RobotId::new("leader-1").unwrap(),
        };
        let p = Proposal {
            v: PROTOCOL_VERSION,
            ballot: ballot.clone(),
            tasks: vec![t.clone()],
            assignments: vec![Assignment {
                task: t.id,
                agent: RobotId::new("worker-1").unwrap(),
                cost: 1.0,
            }],
            unassignable: vec![],
            members: live.iter().cloned().collect(),
        };
        let w1 = fleet.agent(&RobotId::new("worker-1").unwrap()).unwrap();
        let needs = BTreeMap::new();
        let v = validate(&idle_voter(w1, &needs, &live), &table, &p);
        assert!(!v.accept);
        assert!(v
            .reason
            .as_deref()
            .unwrap()
            .contains("lack precision_manipulation"));
        let mut votes = BTreeMap::new();
        for a in &fleet.agents {
            let mut vote = v.clone();
            vote.voter = a.id.clone();
            if a.id.as_str() != "worker-1" {
                vote.accept = true;
                vote.rejected_tasks.clear();
            }
            votes.insert(a.id.clone(), vote);
        }
        match tally(&p, &votes, &fleet) {
            Tally::Commit(c) => assert!(c.assignments.is_empty()),
            other => panic!("{other:?}"),
        }
        // A lower ballot than one promised is refused outright.
        table.promise(
            &t.id,
            &Ballot {
                round: 9,
                proposer: ballot.proposer.clone(),
            },
        );
        let v = validate(&idle_voter(w1, &needs, &live), &table, &p);
        assert!(!v.accept && v.reason.unwrap().contains("promised"));
    }

    /// A robot carrying an object for an open place takes only its carry's
    /// next steps:
    /// a pick-up elsewhere would open its gripper first and its place
    /// would find it empty-handed (the two-site container test: "place
    /// cup-blue → table failed on worker-2: not holding cup-blue"). Its
    /// bid leaving a task out is no verdict that nobody can do it.
    #[test]
    fn a_robot_carrying_an_object_takes_only_its_carry_s_next_steps() {
        let fleet = FleetConfig::load(None).unwrap();
        let mut pick = spec(Capability::ObjectManipulation);
        pick.action = Action::PickUp;
        pick.target = Some("box-1".into());
        let mut table = Table::new();
        table.announce(std::slice::from_ref(&pick));
        let live: BTreeSet<RobotId> = ["leader-1", "worker-2"]
            .iter()
            .map(|s| RobotId::new(*s).unwrap())
            .collect();
        let ballot = Ballot {
            round: 3,
            proposer: RobotId::new("leader-1").unwrap(),
        };
        // The only free capable robot carries cup-blue: no verdict.
        let mut carrying = bid("worker-2", &[]);
        carrying.holding = true;
        let leader_busy = BidView {
            busy: true,
            ..bid("leader-1", &[])
        };
        let p = build_proposal(
            ballot.clone(),
            &table,
            &fleet,
            &live,
            &[leader_busy, carrying],
            &[pick.id],
            &BTreeSet::new(),
        );
        assert!(p.is_none(), "nothing to propose yet: {p:?}");
        // Proposed to it all the same (an older bid), it refuses.
        let p = Proposal {
            v: PROTOCOL_VERSION,
            ballot,
            tasks: vec![pick.clone()],
            assignments: vec![Assignment {
                task: pick.id,
                agent: RobotId::new("worker-2").unwrap(),
                cost: 1.0,
            }],
            unassignable: vec![],
            members: live.iter().cloned().collect(),
        };
        let w2 = fleet.agent(&RobotId::new("worker-2").unwrap()).unwrap();
        let needs = BTreeMap::new();
        let mut voter = idle_voter(w2, &needs, &live);
        let cup = ObjectId::new("cup-blue").unwrap();
        voter.holding = Some(&cup);
        let v = validate(&voter, &table, &p);
        assert_eq!(v.rejected_tasks, vec![pick.id], "{v:?}");
        assert!(v.reason.unwrap().contains("carry cup-blue"));
        // The next step of its own carry it takes: the place after the
        // pick-up it completed.
        let mut took = spec(Capability::ObjectManipulation);
        took.action = Action::PickUp;
        took.target = Some("cup-blue".into());
        let mut place = spec(Capability::ObjectManipulation);
        place.action = Action::Place;
        place.target = Some("cup-blue".into());
        place.deps = vec![took.id];
        place.same_robot_as_dep = true;
        table.announce(&[took.clone(), place.clone()]);
        let w2_id = RobotId::new("worker-2").unwrap();
        let b1 = Ballot {
            round: 1,
            proposer: RobotId::new("leader-1").unwrap(),
        };
        table.apply_commit(&committed(&b1, Some((took.id, &w2_id)), vec![]));
        table.apply_done(&flotilla_protocol::alloc::TaskDone {
            v: PROTOCOL_VERSION,
            task: took.id,
            agent: w2_id.clone(),
            ballot: b1,
            success: true,
            detail: "holding cup-blue".into(),
            handed_back: false,
        });
        let p = Proposal {
            assignments: vec![Assignment {
                task: place.id,
                agent: w2_id,
                cost: 1.0,
            }],
            tasks: vec![place.clone()],
            ..p
        };
        let v = validate(&voter, &table, &p);
        assert!(v.accept, "{v:?}");
    }
}
