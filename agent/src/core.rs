//! The agent's brain, free of I/O: it takes inbound messages and clock
//! ticks (the clock is passed in, never read), keeps the agent's copy of
//! the task table, runs the allocation protocol (bidding, proposing when it
//! is the proposer, voting, committing) and executes its committed task
//! through a [`Controller`]. Everything it wants sent lands in an outbox
//! that the Zenoh adapter (`node`) drains.

use crate::config::{AgentConfig, FleetConfig};
use crate::consensus::{self, BidView, Tally, Voter};
use crate::controller::{self, ControlInput, ControlOutput, Controller, Navigator};
use crate::planner::Grid;
use crate::table::Table;
use flotilla_protocol::alloc::{
    AgentState, AgentStatus, Ballot, Bid, Commit, EStop, Proposal, TaskAnnounce, TaskDone,
    TaskState, TaskTable, Vote,
};
use flotilla_protocol::command::RobotCommand;
use flotilla_protocol::event::{Body, EventKind, WorldEvent};
use flotilla_protocol::geometry::Twist2;
use flotilla_protocol::ids::{RobotId, TaskId};
use flotilla_protocol::mission::TaskCancel;
use flotilla_protocol::safety::{AuditLog, GateVerdict, SafetyAudit, SafetyRelease, AUDIT_KEEP};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldState;
use flotilla_protocol::PROTOCOL_VERSION;
use sim_world::mirror::Mirror;
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

/// Tunables of the agent, with their documented defaults.
#[derive(Debug, Clone)]
pub struct Params {
    /// A peer not heard from for this long does not count toward the
    /// quorum this agent needs to keep moving.
    pub sight_window: Duration,
    /// How long the proposer waits for every live agent's bid.
    pub bid_wait: Duration,
    /// How long the proposer waits for every member's vote.
    pub vote_wait: Duration,
    /// Bids are re-sent this often while tasks wait.
    pub bid_refresh: Duration,
    /// A rejected (task, agent) pair is not proposed again for this long.
    pub exclusion: Duration,
    /// Battery reserve: below it the agent takes nothing new and charges.
    pub reserve: f32,
    /// Cost of zero proficiency, in seconds of travel.
    pub proficiency_s: f64,
    /// Cost of an empty battery, in seconds of travel.
    pub battery_s: f64,
    /// A world state older than this stops the robot.
    pub world_timeout: Duration,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            sight_window: Duration::from_millis(400),
            bid_wait: Duration::from_millis(150),
            vote_wait: Duration::from_millis(300),
            bid_refresh: Duration::from_millis(500),
            exclusion: Duration::from_secs(5),
            reserve: 0.2,
            proficiency_s: 30.0,
            battery_s: 20.0,
            world_timeout: Duration::from_millis(500),
        }
    }
}

/// Messages the agent reacts to (already decoded and validated).
#[derive(Debug, Clone)]
pub enum Inbound {
    World(Box<WorldState>),
    Scenario(Box<Scenario>),
    /// A liveliness token appeared (true) or vanished (false).
    Alive(RobotId, bool),
    PeerState(Box<AgentState>),
    Tasks(TaskAnnounce),
    Bid(Bid),
    Proposal(Proposal),
    Vote(Vote),
    Commit(Commit),
    Done(TaskDone),
    EStop(EStop),
    Table(Box<TaskTable>),
    /// Tasks cancelled by the gateway.
    Cancel(TaskCancel),
    /// Something happened in the world (`world/events`).
    WorldEvent(Box<WorldEvent>),
    /// An operator released this robot's latched contact stop.
    Release(SafetyRelease),
}

/// Messages the agent wants sent.
#[derive(Debug, Clone)]
pub enum Outbound {
    Bid(Bid),
    Proposal(Proposal),
    Vote(Vote),
    Commit(Commit),
    Done(TaskDone),
    Command(RobotCommand),
    /// Ask the peers for their task tables (answered as `Inbound::Table`).
    SyncTable,
    /// A gate decision that changed a command (`safety/audit/<id>`).
    Audit(SafetyAudit),
}

enum Round {
    Idle,
    Voting {
        proposal: Proposal,
        started: Instant,
        votes: BTreeMap<RobotId, Vote>,
    },
}

struct Exec {
    task: TaskId,
    ballot: Ballot,
    controller: Box<dyn Controller>,
}

/// One agent's state machine.
pub struct Core {
    me: AgentConfig,
    fleet: FleetConfig,
    order: Vec<RobotId>,
    params: Params,
    epoch: u64,
    scenario: Option<Scenario>,
    grid: Option<(Vec<String>, Grid)>,
    world: Option<(WorldState, Instant)>,
    live: BTreeSet<RobotId>,
    last_heard: BTreeMap<RobotId, Instant>,
    table: Table,
    round: Round,
    ready_since: Option<(Vec<TaskId>, Instant)>,
    bids: BTreeMap<RobotId, Bid>,
    excluded: BTreeMap<(TaskId, RobotId), Instant>,
    last_bid: Option<(Vec<TaskId>, bool, Instant)>,
    exec: Option<Exec>,
    charger: Option<Navigator>,
    estop: bool,
    cmd_seq: u64,
    state_seq: u64,
    tasks_done: u64,
    status: AgentStatus,
    /// Whether the last tick saw a quorum.
    had_sight: bool,
    /// When the control half of the last tick ran.
    last_exec: Option<Instant>,
    /// The latest time the core was told (tick or message).
    clock: Instant,
    /// The gate's rapier copy of the world, built with the scenario and
    /// updated with every world snapshot.
    mirror: Option<Mirror>,
    /// A latched protective stop (contact over the force limit): why.
    latch: Option<String>,
    gate_config: crate::gate::GateConfig,
    /// The last gate decision that was not an approval (for logging).
    last_gate: Option<(crate::gate::Rule, GateVerdict)>,
    /// Audit records made by this incarnation.
    audit_seq: u64,
    /// Commands the gate modified or refused.
    gate_decisions: u64,
    /// The last audit records, for the audit query.
    audits: std::collections::VecDeque<SafetyAudit>,
    /// Since when a table re-sync has been awaited (after regaining sight):
    /// the agent holds still until a peer's table has been merged, so a
    /// commit it missed while frozen or cut off fences it first.
    resync: Option<Instant>,
    out: Vec<Outbound>,
}

impl Core {
    /// A new agent `me` of `fleet`; `epoch` identifies this incarnation and
    /// `seq_base` starts its command sequence (use wall-clock micros, so a
    /// restarted agent's commands are newer than its predecessor's).
    pub fn new(
        me: AgentConfig,
        fleet: FleetConfig,
        params: Params,
        epoch: u64,
        seq_base: u64,
    ) -> Core {
        let order = fleet.proposer_order();
        let mut live = BTreeSet::new();
        live.insert(me.id.clone());
        Core {
            me,
            fleet,
            order,
            params,
            epoch,
            scenario: None,
            grid: None,
            world: None,
            live,
            last_heard: BTreeMap::new(),
            table: Table::new(),
            round: Round::Idle,
            ready_since: None,
            bids: BTreeMap::new(),
            excluded: BTreeMap::new(),
            last_bid: None,
            exec: None,
            charger: None,
            estop: false,
            cmd_seq: seq_base,
            state_seq: 0,
            tasks_done: 0,
            status: AgentStatus::NoQuorum,
            had_sight: false,
            last_exec: None,
            clock: Instant::now(),
            mirror: None,
            latch: None,
            gate_config: crate::gate::GateConfig::default(),
            last_gate: None,
            audit_seq: 0,
            gate_decisions: 0,
            audits: std::collections::VecDeque::new(),
            resync: None,
            out: Vec::new(),
        }
    }

    /// This agent's id.
    pub fn id(&self) -> &RobotId {
        &self.me.id
    }

    /// Drains what should be sent.
    pub fn take_outbox(&mut self) -> Vec<Outbound> {
        std::mem::take(&mut self.out)
    }

    /// True once the scenario is known.
    pub fn has_scenario(&self) -> bool {
        self.scenario.is_some()
    }

    fn live_weight(&self) -> f64 {
        self.fleet.weight_of(self.live.iter())
    }

    fn has_membership_quorum(&self) -> bool {
        consensus::membership_quorum(self.live_weight(), self.fleet.total_weight())
    }

    /// Peers heard from within the sight window, plus this agent.
    fn sees_quorum(&self, now: Instant) -> bool {
        let w = self.me.weight()
            + self
                .last_heard
                .iter()
                .filter(|(id, t)| {
                    *id != &self.me.id
                        && self.live.contains(*id)
                        && now.saturating_duration_since(**t) <= self.params.sight_window
                })
                .filter_map(|(id, _)| self.fleet.agent(id))
                .map(|a| a.weight())
                .sum::<f64>();
        consensus::membership_quorum(w, self.fleet.total_weight())
    }

    fn proposer(&self) -> Option<RobotId> {
        consensus::proposer(&self.order, &self.live)
    }

    fn busy(&self) -> bool {
        self.exec.is_some()
            // Committed to us but not picked up by the control loop yet:
            // bidding right after a commit must already say busy, or the
            // next round could give us a second task.
            || self.table.entries().any(|e| {
                matches!(&e.state, TaskState::Assigned { agent, .. } if agent == &self.me.id)
            })
            || self.charger.is_some()
            || self.estop
            || self.latch.is_some()
            || self.my_battery().is_some_and(|b| b < self.params.reserve)
    }

    fn my_battery(&self) -> Option<f32> {
        self.world
            .as_ref()
            .and_then(|(w, _)| w.robot(&self.me.id))
            .map(|r| r.battery)
    }

    /// Handles one inbound message.
    pub fn handle(&mut self, now: Instant, msg: Inbound) {
        self.clock = now;
        match msg {
            Inbound::World(w) => {
                if let Some(m) = self.mirror.as_mut() {
                    m.update(&w);
                }
                self.world = Some((*w, now));
            }
            Inbound::Scenario(s) => {
                if self.scenario.is_none() {
                    let mut m = Mirror::new(&s);
                    if let Some((w, _)) = &self.world {
                        m.update(w);
                    }
                    self.mirror = Some(m);
                    self.scenario = Some(*s);
                }
            }
            Inbound::WorldEvent(ev) => self.on_world_event(&ev),
            Inbound::Release(r) => {
                if r.robot == self.me.id {
                    if let Some(why) = self.latch.take() {
                        tracing::warn!(agent = %self.me.id, by = %r.by, reason = %r.reason, latched = %why, "protective stop released");
                        let reason = format!("released by {}: {} (latched: {why})", r.by, r.reason);
                        self.audit(
                            crate::gate::Rule::ContactLatch,
                            GateVerdict::Release,
                            reason,
                            Twist2::ZERO,
                            Twist2::ZERO,
                        );
                    }
                }
            }
            Inbound::Alive(id, up) => {
                if id == self.me.id {
                    return;
                }
                if up {
                    self.live.insert(id);
                } else {
                    tracing::info!(agent = %self.me.id, peer = %id, "peer gone");
                    self.live.remove(&id);
                    self.bids.remove(&id);
                }
            }
            Inbound::PeerState(s) => {
                if s.id != self.me.id && self.fleet.agent(&s.id).is_some() {
                    self.last_heard.insert(s.id.clone(), now);
                }
            }
            Inbound::Tasks(t) => {
                let n = self.table.announce(&t.tasks);
                if n > 0 {
                    tracing::debug!(agent = %self.me.id, added = n, "tasks announced");
                }
            }
            Inbound::Bid(b) => {
                if self.fleet.agent(&b.agent).is_some() {
                    self.bids.insert(b.agent.clone(), b);
                }
            }
            Inbound::Proposal(p) => self.on_proposal(p),
            Inbound::Vote(v) => {
                if let Round::Voting {
                    proposal, votes, ..
                } = &mut self.round
                {
                    if v.ballot == proposal.ballot {
                        votes.insert(v.voter.clone(), v);
                    }
                }
            }
            Inbound::Commit(c) => self.on_commit(&c),
            Inbound::Done(d) => {
                if self.table.apply_done(&d) {
                    tracing::debug!(agent = %self.me.id, task = %d.task, by = %d.agent, ok = d.success, "task finished");
                }
            }
            Inbound::EStop(e) => {
                if e.engaged != self.estop {
                    tracing::warn!(agent = %self.me.id, engaged = e.engaged, by = %e.by, "e-stop");
                }
                self.estop = e.engaged;
                if self.estop {
                    // Within the same tick the message arrived in.
                    self.command(Twist2::ZERO, None, None);
                }
            }
            Inbound::Cancel(c) => {
                let cancelled = self.table.cancel(&c.tasks, &c.reason);
                if let Some(ex) = &self.exec {
                    if c.tasks.contains(&ex.task) {
                        // Stop where it stands and let go of what it holds.
                        tracing::warn!(agent = %self.me.id, task = %ex.task, reason = %c.reason, "task cancelled: stopping and releasing");
                        self.exec = None;
                        self.command(
                            Twist2::ZERO,
                            Some(flotilla_protocol::command::GripperCommand::Open),
                            None,
                        );
                    }
                }
                if !cancelled.is_empty() {
                    tracing::info!(agent = %self.me.id, tasks = cancelled.len(), "tasks cancelled");
                }
            }
            Inbound::Table(t) => {
                if t.agent != self.me.id {
                    self.table.merge(&t.tasks, t.highest_round);
                    self.resync = None;
                    self.fence();
                }
            }
        }
    }

    fn on_proposal(&mut self, p: Proposal) {
        self.table.saw_round(p.ballot.round);
        self.table.announce(&p.tasks);
        let mine: Vec<TaskId> = p
            .assignments
            .iter()
            .filter(|a| a.agent == self.me.id)
            .map(|a| a.task)
            .collect();
        let need = self.battery_needs(mine.into_iter());
        let battery = f64::from(self.my_battery().unwrap_or(0.0));
        let voter = Voter {
            me: &self.me,
            busy: self.busy(),
            battery,
            battery_need: &need,
            reserve: f64::from(self.params.reserve),
            live: &self.live,
        };
        let vote = consensus::validate(&voter, &self.table, &p);
        if vote.accept || !vote.rejected_tasks.is_empty() {
            for a in &p.assignments {
                if !vote.rejected_tasks.contains(&a.task) {
                    self.table.promise(&a.task, &p.ballot);
                }
            }
            for u in &p.unassignable {
                self.table.promise(&u.task, &p.ballot);
            }
        }
        if !vote.accept {
            tracing::info!(agent = %self.me.id, ballot = %p.ballot, reason = ?vote.reason, "rejecting");
        }
        if let Round::Voting {
            proposal, votes, ..
        } = &mut self.round
        {
            if proposal.ballot == vote.ballot {
                votes.insert(vote.voter.clone(), vote.clone());
            }
        }
        self.out.push(Outbound::Vote(vote));
    }

    fn on_commit(&mut self, c: &Commit) {
        self.table.announce(&c.tasks);
        let eff = self.table.apply_commit(c);
        if !eff.assigned.is_empty() {
            tracing::debug!(agent = %self.me.id, ballot = %c.ballot, assigned = eff.assigned.len(), "commit applied");
        }
        self.fence();
    }

    /// Fencing: stop executing a task now held under a newer ballot (or
    /// finished by someone else).
    fn fence(&mut self) {
        if let Some(ex) = &self.exec {
            let still_mine = matches!(
                self.table.assignment(&ex.task),
                Some((agent, ballot)) if agent == &self.me.id && ballot == &ex.ballot
            );
            if !still_mine {
                tracing::warn!(agent = %self.me.id, task = %ex.task, "task moved to a newer ballot: stopping");
                self.exec = None;
                self.command(Twist2::ZERO, None, None);
            }
        }
    }

    /// The static occupancy grid inflated by this robot's radius, rebuilt
    /// when the set of closed doors changes (the planner's and the bids').
    fn grid(&mut self) -> Option<&Grid> {
        let scenario = self.scenario.as_ref()?;
        let radius = scenario.robot(&self.me.id).map(|r| r.radius).unwrap_or(0.3);
        let closed: Vec<String> = self
            .world
            .as_ref()
            .map(|(w, _)| {
                w.doors
                    .iter()
                    .filter(|d| !d.open)
                    .map(|d| d.id.to_string())
                    .collect()
            })
            .unwrap_or_default();
        let slot = &mut self.grid;
        let stale = slot.as_ref().is_none_or(|(c, _)| c != &closed);
        if stale {
            let refs: Vec<&str> = closed.iter().map(|s| s.as_str()).collect();
            *slot = Some((closed.clone(), Grid::new(scenario, radius, &refs)));
        }
        slot.as_ref().map(|(_, g)| g)
    }

    /// Path length from here to each task's site.
    fn path_lengths(&mut self, tasks: &[TaskId]) -> BTreeMap<TaskId, (f64, [f32; 2])> {
        let mut out = BTreeMap::new();
        let Some((world, _)) = self.world.clone() else {
            return out;
        };
        let Some(me) = world.robot(&self.me.id).cloned() else {
            return out;
        };
        let Some(scenario) = self.scenario.clone() else {
            return out;
        };
        let specs: Vec<_> = tasks
            .iter()
            .filter_map(|t| self.table.get(t).map(|e| e.spec.clone()))
            .collect();
        let (radius, reach) = scenario
            .robot(&self.me.id)
            .map(|r| (r.radius, r.reach))
            .unwrap_or((0.3, 0.5));
        let Some(grid) = self.grid() else { return out };
        for spec in specs {
            let from = [me.pose.x, me.pose.y];
            let Ok(site) =
                controller::goal_point(&spec, &scenario, &world, grid, radius + reach * 0.6, from)
            else {
                continue;
            };
            if let Some(path) = grid.plan([me.pose.x, me.pose.y], site) {
                out.insert(spec.id, (f64::from(path.length), site));
            }
        }
        out
    }

    fn battery_needs(&mut self, tasks: impl Iterator<Item = TaskId>) -> BTreeMap<TaskId, f64> {
        let tasks: Vec<TaskId> = tasks.collect();
        let lengths = self.path_lengths(&tasks);
        let Some(s) = self.scenario.as_ref() else {
            return BTreeMap::new();
        };
        let dock = s
            .location(s.battery.dock.as_str())
            .map(|l| [l.pose[0], l.pose[1]])
            .unwrap_or([0.0, 0.0]);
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

    fn make_bid(&mut self, ready: &[TaskId]) -> Bid {
        let busy = self.busy();
        let mut costs = Vec::new();
        if !busy {
            let battery = f64::from(self.my_battery().unwrap_or(0.0));
            let speed = self
                .scenario
                .as_ref()
                .and_then(|s| s.robot(&self.me.id))
                .map(|r| f64::from(r.max_speed.min(controller::CRUISE_SPEED)))
                .unwrap_or(0.8);
            let caps: Vec<(TaskId, f64)> = ready
                .iter()
                .filter_map(|t| {
                    let e = self.table.get(t)?;
                    Some((*t, self.me.proficiency(e.spec.capability)?))
                })
                .collect();
            let ids: Vec<TaskId> = caps.iter().map(|(t, _)| *t).collect();
            let lengths = self.path_lengths(&ids);
            let needs = self.battery_needs(ids.iter().copied());
            for (t, prof) in caps {
                let Some((len, _)) = lengths.get(&t) else {
                    continue;
                };
                let need = needs.get(&t).copied().unwrap_or(0.0);
                if battery - need < f64::from(self.params.reserve) {
                    continue;
                }
                let cost = len / speed
                    + self.params.proficiency_s * (1.0 - prof)
                    + self.params.battery_s * (1.0 - battery);
                costs.push((t, (cost * 1000.0).round() / 1000.0));
            }
        }
        Bid {
            v: PROTOCOL_VERSION,
            agent: self.me.id.clone(),
            epoch: self.epoch,
            ready: ready.to_vec(),
            busy,
            costs,
        }
    }

    fn command(
        &mut self,
        twist: Twist2,
        gripper: Option<flotilla_protocol::command::GripperCommand>,
        door: Option<flotilla_protocol::command::DoorCommand>,
    ) {
        self.cmd_seq += 1;
        let mut c = RobotCommand::velocity(self.me.id.clone(), self.cmd_seq, twist);
        c.gripper = gripper;
        c.door = door;
        let c = self.gated(c);
        self.out.push(Outbound::Command(c));
    }

    /// Every command passes the motion gate (`gate.rs`) before it is
    /// sent: approved as is, replaced by the gate's modification, or
    /// turned into a stop. Without a world and a scenario only a stop
    /// goes out.
    fn gated(&mut self, c: RobotCommand) -> RobotCommand {
        let stop = |c: &RobotCommand| {
            let mut s = c.clone();
            s.twist = Twist2::ZERO;
            s.gripper = None;
            s.door = None;
            s.grip_force_n = None;
            s
        };
        let (Some((world, at)), Some(scenario), Some(mirror)) = (
            self.world.as_ref(),
            self.scenario.as_ref(),
            self.mirror.as_ref(),
        ) else {
            return stop(&c);
        };
        let (Some(me), Some(spec)) = (world.robot(&self.me.id), scenario.robot(&self.me.id)) else {
            return stop(&c);
        };
        let input = crate::gate::GateInput {
            world,
            world_age: self.clock.saturating_duration_since(*at),
            scenario,
            me,
            spec,
            mirror,
            latch: self.latch.as_deref(),
        };
        let decision = crate::gate::check(&c, &input, &self.gate_config);
        let (out, rule, verdict, reason) = match decision {
            crate::gate::Decision::Approve => {
                self.last_gate = None;
                return c;
            }
            crate::gate::Decision::Modify {
                command,
                rule,
                reason,
            } => (command, rule, GateVerdict::Modify, reason),
            crate::gate::Decision::Refuse { rule, reason } => {
                (stop(&c), rule, GateVerdict::Refuse, reason)
            }
        };
        // Log and audit a decision when it changes, not every tick.
        if self.last_gate != Some((rule, verdict)) {
            tracing::warn!(agent = %self.me.id, rule = rule.name(), verdict = ?verdict, reason, "safety gate");
            self.last_gate = Some((rule, verdict));
            self.audit(rule, verdict, reason, c.twist, out.twist);
        }
        self.gate_decisions += 1;
        out
    }

    /// Records (and publishes) one audit record on the current world.
    fn audit(
        &mut self,
        rule: crate::gate::Rule,
        verdict: GateVerdict,
        reason: String,
        commanded: Twist2,
        sent: Twist2,
    ) {
        let (world_step, world_hash) = self
            .world
            .as_ref()
            .map(|(w, _)| (w.step, world_hash(w)))
            .unwrap_or((0, 0));
        self.audit_seq += 1;
        let record = SafetyAudit {
            v: PROTOCOL_VERSION,
            robot: self.me.id.clone(),
            seq: self.audit_seq,
            at_ms: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_millis() as u64)
                .unwrap_or(0),
            rule: rule.name().to_string(),
            verdict,
            reason,
            commanded,
            sent,
            world_step,
            world_hash,
        };
        if self.audits.len() >= AUDIT_KEEP {
            self.audits.pop_front();
        }
        self.audits.push_back(record.clone());
        self.out.push(Outbound::Audit(record));
    }

    /// A contact of this robot over the force limit latches a protective
    /// stop: the robot stops now and stays stopped until an explicit
    /// release (`safety/release/<id>`), never restarting by itself.
    fn on_world_event(&mut self, ev: &WorldEvent) {
        let EventKind::Collision {
            robot,
            other,
            kind,
            force_n,
        } = &ev.event
        else {
            return;
        };
        let mine = robot == &self.me.id || matches!(other, Body::Robot(r) if r == &self.me.id);
        if !mine || *force_n <= crate::gate::CONTACT_FORCE_MAX_N || self.latch.is_some() {
            return;
        }
        let with = match other {
            Body::Robot(r) if r == &self.me.id => robot.to_string(),
            Body::Robot(r) => r.to_string(),
            Body::Human(h) => h.to_string(),
            Body::Static(n) => n.clone(),
        };
        let why = format!(
            "{kind:?} contact with {with} at step {}: {force_n:.0} N over the {} N limit",
            ev.step,
            crate::gate::CONTACT_FORCE_MAX_N
        );
        tracing::error!(agent = %self.me.id, force_n, with = %with, "contact over the force limit: protective stop latched");
        self.latch = Some(why.clone());
        self.audit(
            crate::gate::Rule::ContactLatch,
            GateVerdict::Refuse,
            why,
            Twist2::ZERO,
            Twist2::ZERO,
        );
        self.last_gate = Some((crate::gate::Rule::ContactLatch, GateVerdict::Refuse));
        self.command(Twist2::ZERO, None, None);
    }

    /// Why a protective stop is latched, if one is.
    pub fn latched(&self) -> Option<&str> {
        self.latch.as_deref()
    }

    /// One control tick: allocation duties, then execution.
    pub fn tick(&mut self, now: Instant) {
        self.clock = now;
        let quorum = self.allocate(now);
        self.execute(now, quorum);
    }

    /// The allocation half of a tick: bid when the ready set changed,
    /// propose and tally when this agent is the proposer. The adapter also
    /// runs it right after every protocol message, so a round moves as fast
    /// as messages arrive instead of waiting for control ticks. Returns
    /// whether the live membership holds a quorum.
    pub fn allocate(&mut self, now: Instant) -> bool {
        self.excluded
            .retain(|_, t| now.saturating_duration_since(*t) < self.params.exclusion);
        let quorum = self.has_membership_quorum();
        let ready = if quorum {
            self.table.ready(&self.live)
        } else {
            Vec::new()
        };
        if self.scenario.is_some() && self.world.is_some() {
            self.bidding(now, &ready);
            if self.proposer().as_ref() == Some(&self.me.id) && quorum {
                self.proposing(now, &ready);
            } else {
                self.round = Round::Idle;
            }
        }
        quorum
    }

    fn bidding(&mut self, now: Instant, ready: &[TaskId]) {
        let busy = self.busy();
        let due = match &self.last_bid {
            None => true,
            Some((r, b, at)) => {
                r.as_slice() != ready
                    || *b != busy
                    || (!ready.is_empty()
                        && now.saturating_duration_since(*at) >= self.params.bid_refresh)
            }
        };
        if !due {
            return;
        }
        let bid = self.make_bid(ready);
        self.last_bid = Some((ready.to_vec(), busy, now));
        self.bids.insert(self.me.id.clone(), bid.clone());
        self.out.push(Outbound::Bid(bid));
    }

    fn proposing(&mut self, now: Instant, ready: &[TaskId]) {
        match &self.round {
            Round::Voting {
                proposal,
                started,
                votes,
            } => {
                let all_in = proposal.members.iter().all(|m| votes.contains_key(m));
                if !all_in && now.saturating_duration_since(*started) < self.params.vote_wait {
                    return;
                }
                let result = consensus::tally(proposal, votes, &self.fleet);
                let proposal = proposal.clone();
                let votes = votes.clone();
                self.round = Round::Idle;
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
                            agent = %self.me.id,
                            ballot = %c.ballot,
                            tasks = c.assignments.len(),
                            unassignable = c.unassignable.len(),
                            accepted = c.accepted_weight,
                            "commit"
                        );
                        self.on_commit(&c);
                        self.out.push(Outbound::Commit(c));
                    }
                    Tally::Short { accepted, needed } => {
                        tracing::warn!(agent = %self.me.id, ballot = %proposal.ballot, accepted, needed, "not enough votes; will retry");
                        self.ready_since = Some((ready.to_vec(), now));
                    }
                }
            }
            Round::Idle => {
                if ready.is_empty() {
                    self.ready_since = None;
                    return;
                }
                let since = match &self.ready_since {
                    Some((r, t)) if r.as_slice() == ready => *t,
                    _ => {
                        self.ready_since = Some((ready.to_vec(), now));
                        now
                    }
                };
                let fresh: Vec<BidView> = self
                    .live
                    .iter()
                    .filter_map(|id| self.bids.get(id))
                    .filter(|b| b.ready.as_slice() == ready)
                    .map(|b| BidView {
                        agent: b.agent.clone(),
                        busy: b.busy,
                        costs: b.costs.iter().copied().collect(),
                    })
                    .collect();
                let all_bid = fresh.len() == self.live.len();
                if !all_bid && now.saturating_duration_since(since) < self.params.bid_wait {
                    return;
                }
                let ballot = Ballot {
                    round: self.table.highest_round() + 1,
                    proposer: self.me.id.clone(),
                };
                let excluded: BTreeSet<(TaskId, RobotId)> = self.excluded.keys().cloned().collect();
                let Some(p) = consensus::build_proposal(
                    ballot,
                    &self.table,
                    &self.fleet,
                    &self.live,
                    &fresh,
                    ready,
                    &excluded,
                ) else {
                    return;
                };
                self.table.saw_round(p.ballot.round);
                tracing::debug!(agent = %self.me.id, ballot = %p.ballot, assignments = p.assignments.len(), "propose");
                self.round = Round::Voting {
                    proposal: p.clone(),
                    started: now,
                    votes: BTreeMap::new(),
                };
                self.out.push(Outbound::Proposal(p.clone()));
                self.on_proposal(p);
            }
        }
    }

    fn execute(&mut self, now: Instant, quorum: bool) {
        let world_fresh = self
            .world
            .as_ref()
            .is_some_and(|(_, t)| now.saturating_duration_since(*t) <= self.params.world_timeout);
        let sight = self.sees_quorum(now);
        if self.stalled(now) {
            // Frozen or starved: peers may have moved our task on while we
            // could not see it. Re-sync before moving, as after a cut.
            tracing::warn!(agent = %self.me.id, "control loop stalled: re-syncing the task table before moving");
            self.had_sight = false;
        }
        self.last_exec = Some(now);
        if sight && !self.had_sight {
            tracing::info!(agent = %self.me.id, "quorum in sight: re-syncing the task table before moving");
            self.resync = Some(now);
            self.out.push(Outbound::SyncTable);
        } else if let Some(t) = self.resync {
            if now.saturating_duration_since(t) > Duration::from_secs(1) {
                self.resync = Some(now);
                self.out.push(Outbound::SyncTable);
            }
        }
        self.had_sight = sight;
        // Pick up a committed task.
        if self.exec.is_none() && self.charger.is_none() {
            let mine = self.table.entries().find_map(|e| match &e.state {
                TaskState::Assigned { agent, ballot } if agent == &self.me.id => {
                    Some((e.spec.clone(), ballot.clone()))
                }
                _ => None,
            });
            if let Some((spec, ballot)) = mine {
                tracing::info!(agent = %self.me.id, task = %spec.id, action = ?spec.action, ballot = %ballot, "executing");
                self.exec = Some(Exec {
                    task: spec.id,
                    controller: controller::scripted(&spec),
                    ballot,
                });
            }
        }
        self.status = if self.estop || self.latch.is_some() {
            AgentStatus::EStopped
        } else if !quorum || !sight || self.resync.is_some() {
            AgentStatus::NoQuorum
        } else if self.exec.is_some() {
            AgentStatus::Executing
        } else if self.charger.is_some()
            || self.my_battery().is_some_and(|b| b < self.params.reserve)
        {
            AgentStatus::LowBattery
        } else {
            AgentStatus::Idle
        };
        let hold =
            self.estop || self.latch.is_some() || !sight || !world_fresh || self.resync.is_some();
        let (Some((world, _)), Some(scenario)) = (self.world.clone(), self.scenario.clone()) else {
            self.command(Twist2::ZERO, None, None);
            return;
        };
        let Some(me) = world.robot(&self.me.id).cloned() else {
            return;
        };
        if hold {
            self.command(Twist2::ZERO, None, None);
            return;
        }
        let spec = scenario.robot(&self.me.id);
        let input = ControlInput {
            world: &world,
            me: &me,
            scenario: &scenario,
            radius: spec.map(|r| r.radius).unwrap_or(0.3),
            reach: spec.map(|r| r.reach).unwrap_or(0.5),
        };
        if let Some(ex) = self.exec.as_mut() {
            match ex.controller.tick(&input) {
                ControlOutput::Drive {
                    twist,
                    gripper,
                    door,
                } => self.command(twist, gripper, door),
                out => {
                    let (success, detail) = match out {
                        ControlOutput::Done(d) => (true, d),
                        ControlOutput::Failed(d) => (false, d),
                        ControlOutput::Drive { .. } => (true, String::new()),
                    };
                    let done = TaskDone {
                        v: PROTOCOL_VERSION,
                        task: ex.task,
                        agent: self.me.id.clone(),
                        ballot: ex.ballot.clone(),
                        success,
                        detail: detail.clone(),
                    };
                    tracing::info!(agent = %self.me.id, task = %ex.task, success, detail, "task finished");
                    self.exec = None;
                    self.tasks_done += 1;
                    self.table.apply_done(&done);
                    self.out.push(Outbound::Done(done));
                    self.command(Twist2::ZERO, None, None);
                }
            }
            return;
        }
        // Low battery: go charge, take nothing new.
        if me.battery < self.params.reserve || self.charger.is_some() {
            let dock = scenario
                .location(scenario.battery.dock.as_str())
                .map(|l| [l.pose[0], l.pose[1]])
                .unwrap_or([me.pose.x, me.pose.y]);
            let nav = self.charger.get_or_insert_with(|| Navigator::new(dock));
            let twist = match nav.step(&input) {
                Ok(Some(t)) => t,
                Ok(None) => Twist2::ZERO,
                Err(e) => {
                    tracing::warn!(agent = %self.me.id, error = %e, "cannot reach the dock");
                    Twist2::ZERO
                }
            };
            if me.battery >= controller::CHARGED {
                self.charger = None;
            }
            if me.charging {
                self.status = AgentStatus::Charging;
            }
            self.command(twist, None, None);
            return;
        }
        self.command(Twist2::ZERO, None, None);
    }

    /// True when the control loop has not run for longer than the sight
    /// window (the process was frozen or starved): what it last knew may
    /// be stale, so it neither claims its task nor moves until re-synced.
    fn stalled(&self, now: Instant) -> bool {
        self.last_exec
            .is_some_and(|t| now.saturating_duration_since(t) > self.params.sight_window)
    }

    /// The state this agent publishes at `now`.
    pub fn state(&mut self, now: Instant) -> AgentState {
        self.state_seq += 1;
        let stalled = self.stalled(now);
        let me = self
            .world
            .as_ref()
            .and_then(|(w, _)| w.robot(&self.me.id).cloned());
        AgentState {
            v: PROTOCOL_VERSION,
            id: self.me.id.clone(),
            role: self.me.role,
            epoch: self.epoch,
            seq: self.state_seq,
            pose: me.as_ref().map(|r| r.pose).unwrap_or_default(),
            battery: me.as_ref().map(|r| r.battery).unwrap_or(0.0),
            status: if stalled {
                AgentStatus::NoQuorum
            } else {
                self.status
            },
            // Holding (no sight of a quorum, e-stop, a stalled loop) is not
            // executing.
            current_task: self
                .exec
                .as_ref()
                .filter(|_| self.status == AgentStatus::Executing && !stalled)
                .map(|e| e.task),
            ballot: self.exec.as_ref().map(|e| e.ballot.clone()),
            quorum: self.status != AgentStatus::NoQuorum && !stalled,
            live: self.live.iter().cloned().collect(),
            proposer: self.proposer(),
            tasks_done: self.tasks_done,
        }
    }

    /// The last gate decisions that changed a command, oldest first.
    pub fn audit_log(&self) -> AuditLog {
        AuditLog {
            v: PROTOCOL_VERSION,
            robot: self.me.id.clone(),
            records: self.audits.iter().cloned().collect(),
        }
    }

    /// This agent's copy of the task table.
    pub fn table(&self) -> TaskTable {
        TaskTable {
            v: PROTOCOL_VERSION,
            agent: self.me.id.clone(),
            highest_round: self.table.highest_round(),
            tasks: self.table.snapshot(),
        }
    }
}

/// FNV-1a over the snapshot's step and every pose: names the world a gate
/// decision was made on.
fn world_hash(w: &WorldState) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(w.step);
    for r in &w.robots {
        eat(u64::from(r.pose.x.to_bits()) << 32 | u64::from(r.pose.y.to_bits()));
    }
    for p in &w.humans {
        eat(u64::from(p.pose.x.to_bits()) << 32 | u64::from(p.pose.y.to_bits()));
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::FleetConfig;
    use crate::gate::testkit::{tiny, world};

    /// worker-1 of the default fleet, knowing nothing yet.
    fn fresh_core() -> Core {
        let fleet = FleetConfig::load(None).unwrap();
        let me = fleet
            .agent(&RobotId::new("worker-1".to_string()).unwrap())
            .cloned()
            .unwrap();
        Core::new(me, fleet, Params::default(), 1, 1)
    }

    fn core_with(world: WorldState) -> Core {
        let mut core = fresh_core();
        let now = Instant::now();
        core.handle(now, Inbound::Scenario(Box::new(tiny())));
        core.handle(now, Inbound::World(Box::new(world)));
        core.take_outbox();
        core
    }

    fn sent(core: &mut Core) -> Vec<RobotCommand> {
        core.take_outbox()
            .into_iter()
            .filter_map(|o| match o {
                Outbound::Command(c) => Some(c),
                _ => None,
            })
            .collect()
    }

    /// `command` is the only place a robot command is made, and it passes
    /// the gate: an unsafe twist from a controller never goes out as is.
    #[test]
    fn an_unsafe_controller_command_is_never_published_unchanged() {
        let sc = tiny();
        // A person 0.9 m ahead of worker-1.
        let mut core = core_with(world(&sc, [4.0, 2.0], &[[4.9, 2.0]]));
        core.command(Twist2::new(0.8, 0.0, 0.0), None, None);
        let out = sent(&mut core);
        assert_eq!(out.len(), 1);
        assert!(
            out[0].twist.is_zero(),
            "drove toward a person: {:?}",
            out[0].twist
        );
        // NaN from a broken policy.
        core.command(Twist2::new(f32::NAN, 0.0, 0.0), None, None);
        let out = sent(&mut core);
        assert!(out[0].twist.is_zero() && out[0].twist.vx.is_finite());
        assert_eq!(core.gate_decisions, 2);
        let log = core.audit_log();
        assert_eq!(log.records.len(), 2, "each changed decision is audited");
        assert_eq!(log.records[0].rule, "human_separation");
        assert_eq!(log.records[0].verdict, GateVerdict::Refuse);
        assert_eq!(log.records[1].rule, "finite_in_range");
        assert!(log.records[0].world_hash != 0);
        // A safe command passes unchanged.
        let mut core = core_with(world(&sc, [4.0, 2.0], &[]));
        core.command(Twist2::new(0.4, 0.0, 0.1), None, None);
        assert_eq!(sent(&mut core)[0].twist, Twist2::new(0.4, 0.0, 0.1));
    }

    /// A contact over 50 N latches: nothing moves until a release naming
    /// this robot arrives; a light touch or another robot's contact does
    /// not latch.
    #[test]
    fn a_hard_contact_latches_until_released() {
        let sc = tiny();
        let mut core = core_with(world(&sc, [4.0, 2.0], &[]));
        let me = RobotId::new("worker-1".to_string()).unwrap();
        let other = RobotId::new("worker-2".to_string()).unwrap();
        let contact = |robot: &RobotId, with: Body, force_n: f32| {
            Inbound::WorldEvent(Box::new(WorldEvent {
                v: PROTOCOL_VERSION,
                seq: 1,
                step: 10,
                sim_time: 0.1,
                event: EventKind::Collision {
                    robot: robot.clone(),
                    other: with,
                    kind: flotilla_protocol::event::CollisionKind::RobotStatic,
                    force_n,
                },
            }))
        };
        let now = Instant::now();
        core.handle(now, contact(&me, Body::Static("rack-a".into()), 20.0));
        core.handle(now, contact(&other, Body::Static("rack-a".into()), 500.0));
        assert!(core.latched().is_none(), "light or someone else's contact");
        core.take_outbox();
        // Hit by worker-2 (the event names the other robot first).
        core.handle(now, contact(&other, Body::Robot(me.clone()), 300.0));
        let why = core.latched().expect("latched").to_string();
        assert!(why.contains("300 N"), "{why}");
        assert!(sent(&mut core).iter().all(|c| c.twist.is_zero()));
        assert!(core.busy(), "a latched robot takes no task");
        core.command(Twist2::new(0.4, 0.0, 0.0), None, None);
        assert!(sent(&mut core)[0].twist.is_zero(), "moved while latched");
        let release = |robot: &RobotId| SafetyRelease {
            v: PROTOCOL_VERSION,
            robot: robot.clone(),
            by: "ops".into(),
            reason: "checked".into(),
        };
        core.handle(now, Inbound::Release(release(&other)));
        assert!(
            core.latched().is_some(),
            "released by a message for another robot"
        );
        core.handle(now, Inbound::Release(release(&me)));
        assert!(core.latched().is_none());
        core.command(Twist2::new(0.4, 0.0, 0.0), None, None);
        assert_eq!(sent(&mut core)[0].twist, Twist2::new(0.4, 0.0, 0.0));
        let log = core.audit_log();
        let rules: Vec<(&str, GateVerdict)> = log
            .records
            .iter()
            .map(|r| (r.rule.as_str(), r.verdict))
            .collect();
        assert!(
            rules.contains(&("contact_latch", GateVerdict::Refuse)),
            "{rules:?}"
        );
        assert!(
            rules.contains(&("contact_latch", GateVerdict::Release)),
            "{rules:?}"
        );
    }

    /// A control loop that did not run for longer than the sight window
    /// (SIGSTOP, starvation) neither claims a task nor reports a quorum in
    /// the state it publishes first (its next tick re-syncs the table).
    #[test]
    fn a_stalled_loop_claims_nothing_until_it_has_re_synced() {
        let sc = tiny();
        let mut core = core_with(world(&sc, [4.0, 2.0], &[]));
        let t0 = Instant::now();
        core.tick(t0);
        assert!(!core.stalled(t0 + Duration::from_millis(100)));
        let later = t0 + Duration::from_secs(2);
        assert!(core.stalled(later));
        let st = core.state(later);
        assert_eq!(st.status, AgentStatus::NoQuorum);
        assert!(!st.quorum && st.current_task.is_none());
        core.tick(later);
        assert!(!core.stalled(later), "the tick itself ends the stall");
    }

    #[test]
    fn without_a_world_only_stops_go_out() {
        let mut core = fresh_core();
        core.command(Twist2::new(0.5, 0.0, 0.0), None, None);
        assert!(sent(&mut core)[0].twist.is_zero());
    }
}
