//! The allocation part of an agent: its bids (path cost, proficiency,
//! battery), the proposer's round (wait for bids, propose the optimal
//! assignment, wait for votes, tally), and its own votes on proposals.
//! Plain logic over the agent's [`Table`], [`Membership`] and
//! [`WorldView`], clock passed in; what it wants sent is pushed to the
//! core's outbox.

use crate::clock::Time;
use crate::config::AgentConfig;
use crate::consensus::{self, BidView, Tally, Voter};
use crate::controller;
use crate::core::{Outbound, Params};
use crate::membership::Membership;
use crate::planner::Grid;
use crate::table::Table;
use crate::view::WorldView;
use flotilla_protocol::alloc::{Ballot, Bid, Commit, Proposal, Vote};
use flotilla_protocol::ids::{ObjectId, RobotId, TaskId};
use flotilla_protocol::PROTOCOL_VERSION;
use std::collections::{BTreeMap, BTreeSet};

/// What the allocation needs to know of the rest of the agent.
pub struct Ctx<'a> {
    pub me: &'a AgentConfig,
    pub epoch: u64,
    pub params: &'a Params,
    pub members: &'a Membership,
    pub view: &'a WorldView,
    /// Executing, committed to, charging, e-stopped, latched or low.
    pub busy: bool,
}

impl Ctx<'_> {
    fn battery(&self) -> f64 {
        f64::from(self.view.robot(&self.me.id).map_or(0.0, |r| r.battery))
    }
}

enum Round {
    Idle,
    Voting {
        proposal: Proposal,
        started: Time,
        votes: BTreeMap<RobotId, Vote>,
    },
}

/// One agent's allocation state.
pub struct Allocation {
    round: Round,
    ready_since: Option<(Vec<TaskId>, Time)>,
    bids: BTreeMap<RobotId, Bid>,
    excluded: BTreeMap<(TaskId, RobotId), Time>,
    /// (task, agent) pairs given back, and when: not proposed again for
    /// `Params::returned_exclusion`.
    returned: BTreeMap<(TaskId, RobotId), Time>,
    last_bid: Option<(Vec<TaskId>, bool, Time)>,
    /// The static grid inflated by this robot's radius, keyed by the set
    /// of closed doors it was built with.
    grid: Option<(Vec<String>, Grid)>,
    /// Path lengths of the last bids: task → (from, site, length), reused
    /// while the robot stands within [`PATH_REUSE_M`] of `from` and the
    /// site stays (an idle robot re-bids whenever the ready set changes;
    /// planning every ready task afresh each time dominated large fleets).
    paths: BTreeMap<TaskId, ([f32; 2], [f32; 2], f64)>,
}

/// A bid's path length is planned again once the robot moved this far (m).
pub const PATH_REUSE_M: f32 = 0.5;

impl Default for Allocation {
    fn default() -> Self {
        Self::new()
    }
}

impl Allocation {
    pub fn new() -> Allocation {
        Allocation {
            round: Round::Idle,
            ready_since: None,
            bids: BTreeMap::new(),
            excluded: BTreeMap::new(),
            returned: BTreeMap::new(),
            last_bid: None,
            grid: None,
            paths: BTreeMap::new(),
        }
    }

    /// A bid from a fleet member.
    pub fn on_bid(&mut self, b: Bid) {
        self.bids.insert(b.agent.clone(), b);
    }

    /// `agent` gave `task` back: others get the next try.
    pub fn on_handed_back(&mut self, task: TaskId, agent: RobotId, now: Time) {
        self.returned.insert((task, agent), now);
    }

    /// A peer left: its bid no longer counts.
    pub fn on_peer_gone(&mut self, id: &RobotId) {
        self.bids.remove(id);
    }

    /// A vote on the round this agent has open, if it is for it.
    pub fn on_vote(&mut self, v: Vote) {
        if let Round::Voting {
            proposal, votes, ..
        } = &mut self.round
        {
            if v.ballot == proposal.ballot {
                votes.insert(v.voter.clone(), v);
            }
        }
    }

    /// Validates a proposal against this agent's constraints, promises the
    /// tasks it accepts and votes.
    pub fn on_proposal(&mut self, p: Proposal, table: &mut Table, cx: &Ctx<'_>) -> Vote {
        table.saw_round(p.ballot.round);
        table.announce(&p.tasks);
        let mine: Vec<TaskId> = p
            .assignments
            .iter()
            .filter(|a| a.agent == cx.me.id)
            .map(|a| a.task)
            .collect();
        let need = self.battery_needs(&mine, table, cx);
        let holding = carrying(table, cx);
        let voter = Voter {
            me: cx.me,
            busy: cx.busy,
            battery: cx.battery(),
            battery_need: &need,
            reserve: f64::from(cx.params.reserve),
            live: cx.members.live(),
            holding: holding.as_ref(),
        };
        let vote = consensus::validate(&voter, table, &p);
        if let Some(b) = &vote.promised {
            table.saw_round(b.round);
        }
        if vote.accept || !vote.rejected_tasks.is_empty() {
            for a in &p.assignments {
                if !vote.rejected_tasks.contains(&a.task) {
                    table.promise(&a.task, &p.ballot);
                }
            }
            for u in &p.unassignable {
                table.promise(&u.task, &p.ballot);
            }
        }
        if !vote.accept {
            tracing::info!(agent = %cx.me.id, ballot = %p.ballot, reason = ?vote.reason, "rejecting");
        }
        self.on_vote(vote.clone());
        vote
    }

    /// The allocation half of a tick: bid when the ready set changed,
    /// propose and tally when this agent is the proposer. Returns a commit
    /// this agent reached as proposer (the core applies and sends it).
    pub fn step(
        &mut self,
        now: Time,
        table: &mut Table,
        cx: &Ctx<'_>,
        out: &mut Vec<Outbound>,
    ) -> Option<Commit> {
        let exclusion = cx.params.exclusion;
        self.excluded.retain(|_, t| now.since(*t) < exclusion);
        let returned = cx.params.returned_exclusion;
        self.returned.retain(|_, t| now.since(*t) < returned);
        let quorum = cx.members.has_quorum();
        let ready = if quorum {
            table.ready(cx.members.live())
        } else {
            Vec::new()
        };
        if cx.view.scenario().is_none() || cx.view.world().is_none() {
            return None;
        }
        if cx.members.stalled(now) || cx.members.resyncing() {
            // Paused (SIGSTOP), starved, or re-syncing after either: the
            // round it had open was opened seconds ago and its votes, like
            // the peers' bids queued meanwhile, describe a fleet that has
            // moved on (issue 11, sequence 5). Abandon both and start over
            // once the table is synced: fresh bids, a new ballot.
            if let Round::Voting { proposal, .. } = &self.round {
                tracing::warn!(agent = %cx.me.id, ballot = %proposal.ballot, "abandoning a round opened before a stall");
            }
            self.round = Round::Idle;
            self.ready_since = None;
            self.bids.retain(|id, _| id == &cx.me.id);
            return None;
        }
        self.bidding(now, &ready, table, cx, out);
        if cx.members.proposer().as_ref() == Some(&cx.me.id) && quorum {
            self.proposing(now, &ready, table, cx, out)
        } else {
            self.round = Round::Idle;
            None
        }
    }

    fn bidding(
        &mut self,
        now: Time,
        ready: &[TaskId],
        table: &Table,
        cx: &Ctx<'_>,
        out: &mut Vec<Outbound>,
    ) {
        let due = match &self.last_bid {
            None => true,
            Some((r, b, at)) => {
                r.as_slice() != ready
                    || *b != cx.busy
                    || (!ready.is_empty() && now.since(*at) >= cx.params.bid_refresh)
            }
        };
        if !due {
            return;
        }
        let bid = self.make_bid(ready, table, cx);
        self.last_bid = Some((ready.to_vec(), cx.busy, now));
        self.bids.insert(cx.me.id.clone(), bid.clone());
        out.push(Outbound::Bid(bid));
    }

    fn proposing(
        &mut self,
        now: Time,
        ready: &[TaskId],
        table: &mut Table,
        cx: &Ctx<'_>,
        out: &mut Vec<Outbound>,
    ) -> Option<Commit> {
        match &self.round {
            Round::Voting {
                proposal,
                started,
                votes,
            } => {
                let all_in = proposal.members.iter().all(|m| votes.contains_key(m));
                if !all_in && now.since(*started) < cx.params.vote_wait {
                    return None;
                }
                let result = consensus::tally(proposal, votes, cx.members.fleet());
                let Round::Voting {
                    proposal, votes, ..
                } = std::mem::replace(&mut self.round, Round::Idle)
                else {
                    return None;
                };
                match result {
                    Tally::Commit(c) => {
                        for v in votes.values() {
                            for t in &v.rejected_tasks {
                                if let Some(a) = proposal.assignments.iter().find(|a| &a.task == t)
                                {
                                    self.excluded.insert((*t, a.agent.clone()), now);
                                }
                            }
                        }
                        tracing::info!(
                            agent = %cx.me.id,
                            ballot = %c.ballot,
                            tasks = c.assignments.len(),
                            unassignable = c.unassignable.len(),
                            accepted = c.accepted_weight,
                            "commit"
                        );
                        Some(c)
                    }
                    Tally::Short { accepted, needed } => {
                        tracing::warn!(agent = %cx.me.id, ballot = %proposal.ballot, accepted, needed, "not enough votes; will retry");
                        self.ready_since = Some((ready.to_vec(), now));
                        None
                    }
                }
            }
            Round::Idle => {
                if ready.is_empty() {
                    self.ready_since = None;
                    return None;
                }
                let since = match &self.ready_since {
                    Some((r, t)) if r.as_slice() == ready => *t,
                    _ => {
                        self.ready_since = Some((ready.to_vec(), now));
                        now
                    }
                };
                let live = cx.members.live();
                let fresh: Vec<BidView> = live
                    .iter()
                    .filter_map(|id| self.bids.get(id))
                    .filter(|b| b.ready.as_slice() == ready)
                    .map(|b| BidView {
                        agent: b.agent.clone(),
                        busy: b.busy,
                        costs: b.costs.iter().copied().collect(),
                        holding: b.holding.is_some(),
                    })
                    .collect();
                let all_bid = fresh.len() == live.len();
                if !all_bid && now.since(since) < cx.params.bid_wait {
                    return None;
                }
                let ballot = Ballot {
                    round: table.highest_round() + 1,
                    proposer: cx.me.id.clone(),
                };
                let excluded: BTreeSet<(TaskId, RobotId)> = self
                    .excluded
                    .keys()
                    .chain(self.returned.keys())
                    .cloned()
                    .collect();
                let p = consensus::build_proposal(
                    ballot,
                    table,
                    cx.members.fleet(),
                    live,
                    &fresh,
                    ready,
                    &excluded,
                )?;
                table.saw_round(p.ballot.round);
                tracing::debug!(agent = %cx.me.id, ballot = %p.ballot, assignments = p.assignments.len(), "propose");
                self.round = Round::Voting {
                    proposal: p.clone(),
                    started: now,
                    votes: BTreeMap::new(),
                };
                out.push(Outbound::Proposal(p.clone()));
                let vote = self.on_proposal(p, table, cx);
                out.push(Outbound::Vote(vote));
                None
            }
        }
    }

    /// The static occupancy grid inflated by this robot's radius, rebuilt
    /// when the set of closed doors changes (the bids' planner).
    fn grid(&mut self, cx: &Ctx<'_>) -> Option<&Grid> {
        let scenario = cx.view.scenario()?;
        let (radius, _) = cx.view.radius_reach(&cx.me.id);
        let closed: Vec<String> = cx
            .view
            .world()
            .map(|w| {
                w.doors
                    .iter()
                    .filter(|d| !d.open)
                    .map(|d| d.id.to_string())
                    .collect()
            })
            .unwrap_or_default();
        let stale = self.grid.as_ref().is_none_or(|(c, _)| c != &closed);
        if stale {
            let refs: Vec<&str> = closed.iter().map(|s| s.as_str()).collect();
            let g = Grid::new(scenario, radius, &refs);
            self.grid = Some((closed, g));
            self.paths.clear();
        }
        self.grid.as_ref().map(|(_, g)| g)
    }

    /// Path length from here to each task's site, and the site.
    fn path_lengths(
        &mut self,
        tasks: &[TaskId],
        table: &Table,
        cx: &Ctx<'_>,
    ) -> BTreeMap<TaskId, (f64, [f32; 2])> {
        let mut out = BTreeMap::new();
        let (Some(world), Some(scenario)) = (cx.view.world(), cx.view.scenario()) else {
            return out;
        };
        let Some(me) = world.robot(&cx.me.id) else {
            return out;
        };
        let from = [me.pose.x, me.pose.y];
        let (radius, reach) = cx.view.radius_reach(&cx.me.id);
        if self.grid(cx).is_none() {
            return out;
        }
        let Some((_, grid)) = self.grid.as_ref() else {
            return out;
        };
        let near = |a: [f32; 2], b: [f32; 2], m: f32| (a[0] - b[0]).hypot(a[1] - b[1]) < m;
        for t in tasks {
            let Some(spec) = table.get(t).map(|e| &e.spec) else {
                continue;
            };
            let Ok(site) =
                controller::goal_point(spec, scenario, world, grid, radius + reach * 0.6, from)
            else {
                continue;
            };
            match self.paths.get(&spec.id) {
                Some((f, s, len)) if near(*f, from, PATH_REUSE_M) && near(*s, site, 0.01) => {
                    out.insert(spec.id, (*len, site));
                }
                _ => {
                    if let Some(path) = grid.plan(from, site) {
                        let len = f64::from(path.length);
                        self.paths.insert(spec.id, (from, site, len));
                        out.insert(spec.id, (len, site));
                    }
                }
            }
        }
        // Forget tasks no longer asked about (bounded by the ready set).
        if self.paths.len() > 4 * tasks.len().max(16) {
            self.paths.retain(|t, _| tasks.contains(t));
        }
        out
    }

    fn battery_needs(
        &mut self,
        tasks: &[TaskId],
        table: &Table,
        cx: &Ctx<'_>,
    ) -> BTreeMap<TaskId, f64> {
        let lengths = self.path_lengths(tasks, table, cx);
        battery_needs(lengths, cx.view)
    }

    fn make_bid(&mut self, ready: &[TaskId], table: &Table, cx: &Ctx<'_>) -> Bid {
        let mut costs = Vec::new();
        let holding = carrying(table, cx);
        if !cx.busy {
            let battery = cx.battery();
            let speed = cx.view.spec(&cx.me.id).map_or(0.8, |r| {
                f64::from(r.max_speed.min(controller::CRUISE_SPEED))
            });
            let caps: Vec<(TaskId, f64)> = ready
                .iter()
                .filter_map(|t| {
                    let e = table.get(t)?;
                    if holding.is_some() && !table.continues(&e.spec, &cx.me.id) {
                        return None;
                    }
                    Some((*t, cx.me.proficiency(e.spec.capability)?))
                })
                .collect();
            let ids: Vec<TaskId> = caps.iter().map(|(t, _)| *t).collect();
            let lengths = self.path_lengths(&ids, table, cx);
            let needs = battery_needs(lengths.clone(), cx.view);
            for (t, prof) in caps {
                let Some((len, _)) = lengths.get(&t) else {
                    continue;
                };
                let need = needs.get(&t).copied().unwrap_or(0.0);
                if battery - need < f64::from(cx.params.reserve) {
                    continue;
                }
                let cost = len / speed
                    + cx.params.proficiency_s * (1.0 - prof)
                    + cx.params.battery_s * (1.0 - battery);
                costs.push((t, (cost * 1000.0).round() / 1000.0));
            }
        }
        Bid {
            v: PROTOCOL_VERSION,
            agent: cx.me.id.clone(),
            epoch: cx.epoch,
            ready: ready.to_vec(),
            busy: cx.busy,
            costs,
            holding,
        }
    }
}

/// The object this agent's robot holds while an open step carries on from
/// what it did (the place after its pick-up, a navigation with the object
/// on board): the robot takes only those steps, or it would put the
/// object down on the way (a pick-up opens the gripper first) and its
/// place would find it empty-handed. A robot holding an object no open
/// step needs is not held back.
fn carrying(table: &Table, cx: &Ctx<'_>) -> Option<ObjectId> {
    let held = cx.view.robot(&cx.me.id)?.held.as_ref()?;
    table
        .open_entries()
        .any(|e| table.continues(&e.spec, &cx.me.id))
        .then(|| held.clone())
}

/// Battery a task would use: its path, the way back to the dock (×1.5)
/// and idle drain over the trip plus a minute of handling.
fn battery_needs(
    lengths: BTreeMap<TaskId, (f64, [f32; 2])>,
    view: &WorldView,
) -> BTreeMap<TaskId, f64> {
    let Some(s) = view.scenario() else {
        return BTreeMap::new();
    };
    let dock = s
        .location(s.battery.dock.as_str())
        .map_or([0.0, 0.0], |l| [l.pose[0], l.pose[1]]);
    let per_m = f64::from(s.battery.per_metre);
    let idle = f64::from(s.battery.idle_per_s);
    lengths
        .into_iter()
        .map(|(t, (len, site))| {
            let back = f64::from((site[0] - dock[0]).hypot(site[1] - dock[1])) * 1.5;
            let dist = len + back;
            (
                t,
                per_m * dist + idle * (dist / f64::from(controller::CRUISE_SPEED) + 60.0),
            )
        })
        .collect()
}
