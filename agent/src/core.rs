//! The agent's brain, free of I/O: it takes inbound messages and clock
//! ticks (the clock is passed in as a [`Time`], never read) and composes
//! four parts with one job each:
//! - [`Membership`]: who is live, whose state was heard, sight of a
//!   quorum, the proposer, the re-sync owed after a stall or a cut;
//! - [`Allocation`]: bids, the proposer's rounds, votes;
//! - [`Execution`]: the task in hand, its controller, the dock trip;
//! - [`Guard`]: the world mirror, the motion gate, the contact latch and
//!   the audits — the only way a robot command is made.
//!
//! plus the agent's copy of the task table ([`Table`]) and its view of the
//! world ([`WorldView`]). Everything it wants sent lands in an outbox that
//! the Zenoh adapter (`node`) or a simulation drains.

use crate::allocation::{Allocation, Ctx};
use crate::clock::Time;
use crate::config::{AgentConfig, FleetConfig};
use crate::entropy::AntiEntropy;
use crate::execution::{Drive, Execution, PROGRESS_LEASE_S};
use crate::gate::GateConfig;
use crate::guard::Guard;
use crate::membership::Membership;
use crate::table::Table;
use crate::traffic::{FleetTraffic, Motion, MyAdvice};
use crate::view::WorldView;
use flotilla_protocol::alloc::{
    AgentBlocked, AgentState, AgentStatus, Bid, Commit, EStop, Proposal, TaskAnnounce, TaskDone,
    TaskState, TaskTable, TrafficIntent, Vote,
};
use flotilla_protocol::command::{DoorCommand, GripperCommand, RobotCommand};
use flotilla_protocol::event::WorldEvent;
use flotilla_protocol::geometry::Twist2;
use flotilla_protocol::ids::RobotId;
use flotilla_protocol::mission::TaskCancel;
use flotilla_protocol::safety::{AuditLog, SafetyAudit, SafetyRelease};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldState;
use flotilla_protocol::PROTOCOL_VERSION;
use std::sync::Arc;
use std::time::Duration;

/// A battery at or below this is empty: the robot cannot move.
pub const EMPTY_BATTERY: f32 = 0.001;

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
    /// A task given back by an agent is not proposed to it again for this
    /// long (others get the next try; then it may try again).
    pub returned_exclusion: Duration,
    /// Battery reserve: below it the agent takes nothing new and charges.
    pub reserve: f32,
    /// Cost of zero proficiency, in seconds of travel.
    pub proficiency_s: f64,
    /// Cost of an empty battery, in seconds of travel.
    pub battery_s: f64,
    /// A world state older than this stops the robot.
    pub world_timeout: Duration,
    /// Move between cells by the fleet's traffic step and park when idle
    /// (docs/traffic.md); false: free navigation, idle robots stay put.
    pub traffic: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            sight_window: Duration::from_millis(400),
            bid_wait: Duration::from_millis(150),
            vote_wait: Duration::from_millis(300),
            bid_refresh: Duration::from_millis(500),
            exclusion: Duration::from_secs(5),
            returned_exclusion: Duration::from_secs(20),
            reserve: 0.2,
            proficiency_s: 30.0,
            battery_s: 20.0,
            world_timeout: Duration::from_millis(500),
            traffic: true,
        }
    }
}

/// Messages the agent reacts to (already decoded and validated).
#[derive(Debug, Clone)]
pub enum Inbound {
    /// A world snapshot, shared (a simulation hands one to every agent).
    World(Arc<WorldState>),
    Scenario(Box<Scenario>),
    /// A liveliness token appeared (true) or vanished (false).
    Alive(RobotId, bool),
    /// A peer's state, shared like world snapshots.
    PeerState(Arc<AgentState>),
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

impl Inbound {
    /// Whether the message may move an allocation round on (the adapter
    /// runs [`Core::allocate`] after it). World and peer-state messages
    /// stream at 10–50 Hz and only feed the control loop.
    pub fn moves_round(&self) -> bool {
        !matches!(
            self,
            Inbound::World(_)
                | Inbound::PeerState(_)
                | Inbound::Scenario(_)
                | Inbound::WorldEvent(_)
        )
    }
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
    /// Ask one peer for its task table (anti-entropy: its digest differs).
    PullTable(RobotId),
    /// A gate decision that changed a command (`safety/audit/<id>`).
    Audit(SafetyAudit),
}

/// What the allocation sees of a core (field by field, so the table and
/// the allocation can be borrowed mutably beside it).
macro_rules! ctx {
    ($core:ident) => {
        Ctx {
            busy: $core.busy(),
            me: &$core.me,
            epoch: $core.epoch,
            params: &$core.params,
            members: &$core.members,
            view: &$core.view,
        }
    };
}

/// One agent's state machine.
pub struct Core {
    me: AgentConfig,
    params: Params,
    epoch: u64,
    view: WorldView,
    members: Membership,
    alloc: Allocation,
    exec: Execution,
    guard: Guard,
    table: Table,
    estop: bool,
    state_seq: u64,
    status: AgentStatus,
    out: Vec<Outbound>,
    traffic: FleetTraffic,
    /// The traffic intent published in this agent's state.
    intent: Option<TrafficIntent>,
    /// The peers' table digests, and when to pull their tables.
    entropy: AntiEntropy,
    /// When this incarnation starts voting on others' proposals (set by
    /// its first merge of a peer's table; see [`Core::may_vote`]).
    votes_from: Option<Time>,
}

impl Core {
    /// A new agent `me` of `fleet`; `epoch` identifies this incarnation and
    /// `seq_base` starts its command sequence (use wall-clock micros, so a
    /// restarted agent's commands are newer than its predecessor's) and
    /// floors its proposer's rounds the same way: a restarted agent that
    /// has not heard its peers' tables yet never proposes a ballot of its
    /// previous run (docs/consensus.md, "Ballots across restarts").
    pub fn new(
        me: AgentConfig,
        fleet: FleetConfig,
        params: Params,
        epoch: u64,
        seq_base: u64,
    ) -> Core {
        let members = Membership::new(me.id.clone(), fleet, params.sight_window);
        Core {
            exec: Execution::new(me.id.clone()),
            guard: Guard::new(me.id.clone(), GateConfig::default(), seq_base),
            me,
            params,
            epoch,
            view: WorldView::new(),
            members,
            alloc: Allocation::new(),
            table: {
                let mut t = Table::new();
                t.saw_round(seq_base);
                t
            },
            estop: false,
            state_seq: 0,
            status: AgentStatus::NoQuorum,
            out: Vec::new(),
            traffic: FleetTraffic::new(),
            intent: None,
            entropy: AntiEntropy::new(),
            votes_from: None,
        }
    }

    /// Whether this incarnation votes on others' proposals at `now`: only
    /// from [`Params::vote_wait`] after its first merge of a peer's table.
    /// A previous incarnation's promises are not stored; any round it
    /// promised in was opened before this one started and is tallied or
    /// abandoned within `vote_wait` of opening, and the merged table
    /// carries what those rounds committed. So what this one forgot can no
    /// longer be counted, and a lower ballot for a committed task is
    /// refused on the table's word.
    pub fn may_vote(&self, now: Time) -> bool {
        self.votes_from.is_some_and(|t| now >= t)
    }

    /// This agent's id.
    pub fn id(&self) -> &RobotId {
        &self.me.id
    }

    /// This incarnation's epoch.
    pub fn epoch(&self) -> u64 {
        self.epoch
    }

    /// Drains what should be sent.
    pub fn take_outbox(&mut self) -> Vec<Outbound> {
        self.out
            .extend(self.guard.take_audits().into_iter().map(Outbound::Audit));
        std::mem::take(&mut self.out)
    }

    /// True once the scenario is known.
    pub fn has_scenario(&self) -> bool {
        self.view.scenario().is_some()
    }

    /// The task in hand, if any (for checkers; the wire has the state).
    pub fn executing(&self) -> Option<flotilla_protocol::ids::TaskId> {
        self.exec.current().map(|(t, _)| t)
    }

    /// Drives the steps the policy covers with it (`None`: the scripted
    /// experts drive every step).
    pub fn set_policy(&mut self, policy: Option<std::sync::Arc<crate::vla::VlaSetup>>) {
        self.exec.set_policy(policy);
    }

    /// Perturbs a share of the steps the experts drive, for demonstrations
    /// (`crate::noise`; `None`: never).
    pub fn set_label_noise(&mut self, noise: Option<crate::noise::LabelNoise>) {
        self.exec.set_label_noise(noise);
    }

    /// What the task in hand's controller told the robot on its last tick
    /// (`None`: no task in hand).
    pub fn guidance(&self) -> Option<flotilla_policy::contract::Guidance> {
        self.exec.guidance()
    }

    /// What the expert would have commanded on the last tick, when the
    /// learned policy drove it instead (a demonstration's label).
    pub fn expert_label(&self) -> Option<crate::controller::Label> {
        self.exec.expert_label()
    }

    /// The agent's view of the world.
    pub fn view(&self) -> &WorldView {
        &self.view
    }

    /// Its guard (mirror, gate, latch, audits).
    pub fn guard(&self) -> &Guard {
        &self.guard
    }

    fn busy(&self) -> bool {
        self.exec.busy()
            // Committed to us but not picked up by the control loop yet:
            // bidding right after a commit must already say busy, or the
            // next round could give us a second task.
            || self.table.open_entries().any(|e| {
                matches!(&e.state, TaskState::Assigned { agent, .. } if agent == &self.me.id)
            })
            || self.estop
            || self.guard.latched().is_some()
            || self.my_battery().is_some_and(|b| b < self.params.reserve)
    }

    fn my_battery(&self) -> Option<f32> {
        self.view.robot(&self.me.id).map(|r| r.battery)
    }

    /// Handles one inbound message, then, when it may move an allocation
    /// round, runs the allocation half of a tick right away — what the
    /// Zenoh node and the simulations both call for every message.
    pub fn on_message(&mut self, now: Time, msg: Inbound) {
        let moves = msg.moves_round();
        self.handle(now, msg);
        if moves {
            self.allocate(now);
        }
    }

    /// Handles one inbound message.
    pub fn handle(&mut self, now: Time, msg: Inbound) {
        match msg {
            Inbound::World(w) => {
                self.guard.on_world(&w, now);
                self.view.set_world(w, now);
            }
            Inbound::Scenario(s) => {
                self.guard.on_scenario(&s, self.view.world());
                self.view.set_scenario(*s);
            }
            Inbound::WorldEvent(ev) => {
                if self.guard.on_world_event(&ev, &self.view, now) {
                    self.command(now, Twist2::ZERO, None, None);
                }
            }
            Inbound::Release(r) => {
                self.guard.on_release(&r, &self.view, now);
            }
            Inbound::Alive(id, up) => {
                if self.members.on_alive(id.clone(), up) {
                    tracing::info!(agent = %self.me.id, peer = %id, "peer gone");
                    self.alloc.on_peer_gone(&id);
                }
                if !up {
                    self.traffic.forget(&id);
                    self.entropy.forget(&id);
                }
            }
            Inbound::PeerState(s) => {
                self.members.on_peer_state(&s.id, now);
                self.traffic.on_peer_state(&s, now);
                if let Some(theirs) = s.table_digest.filter(|_| s.id != self.me.id) {
                    if self
                        .entropy
                        .on_digest(&s.id, theirs, self.table.digest(), now)
                    {
                        tracing::info!(agent = %self.me.id, peer = %s.id, "task tables differ: pulling the peer's table");
                        self.out.push(Outbound::PullTable(s.id.clone()));
                    }
                }
            }
            Inbound::Tasks(t) => {
                let n = self.table.announce(&t.tasks);
                if n > 0 {
                    tracing::debug!(agent = %self.me.id, added = n, "tasks announced");
                }
                if !t.done.is_empty() {
                    // The gateway's record of what is done (validated as
                    // done entries): a join, like a peer's table.
                    self.table.merge(&t.done, 0);
                    self.fence(now);
                }
            }
            Inbound::Bid(b) => {
                if self.members.is_member(&b.agent) {
                    self.alloc.on_bid(b);
                }
            }
            Inbound::Proposal(p) => {
                if p.ballot.proposer != self.me.id && !self.may_vote(now) {
                    // A new incarnation forgot what it promised before
                    // (promises are not stored): it stays silent until
                    // every round opened before it started has closed and
                    // it has merged a peer's table (issue 11, sequence 3).
                    tracing::debug!(agent = %self.me.id, ballot = %p.ballot, "not voting yet: promises of a previous incarnation may be open");
                    return;
                }
                let cx = ctx!(self);
                let vote = self.alloc.on_proposal(p, &mut self.table, &cx);
                self.out.push(Outbound::Vote(vote));
            }
            Inbound::Vote(v) => {
                // A rejection names the higher ballot the voter promised:
                // this agent's next round goes above it.
                if let Some(b) = &v.promised {
                    self.table.saw_round(b.round);
                }
                self.alloc.on_vote(v);
            }
            Inbound::Commit(c) => self.on_commit(now, &c),
            Inbound::Done(d) => {
                if d.handed_back {
                    self.alloc.on_handed_back(d.task, d.agent.clone(), now);
                }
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
                    self.command(now, Twist2::ZERO, None, None);
                }
            }
            Inbound::Cancel(c) => {
                let cancelled = self.table.cancel(&c.tasks, &c.reason);
                if self.exec.cancel(&c.tasks, &c.reason) {
                    // Stop where it stands and let go of what it holds.
                    self.command(now, Twist2::ZERO, Some(GripperCommand::Open), None);
                }
                if !cancelled.is_empty() {
                    tracing::info!(agent = %self.me.id, tasks = cancelled.len(), "tasks cancelled");
                }
            }
            Inbound::Table(t) => {
                if t.agent != self.me.id {
                    self.table.merge(&t.tasks, t.highest_round);
                    self.members.on_table_merged(&t.agent);
                    if self.votes_from.is_none() {
                        self.votes_from = Some(now + self.params.vote_wait);
                    }
                    self.fence(now);
                }
            }
        }
    }

    fn on_commit(&mut self, now: Time, c: &Commit) {
        self.table.announce(&c.tasks);
        let eff = self.table.apply_commit(c);
        if !eff.assigned.is_empty() {
            tracing::debug!(agent = %self.me.id, ballot = %c.ballot, assigned = eff.assigned.len(), "commit applied");
        }
        self.fence(now);
    }

    /// Fencing: stop executing a task now held under a newer ballot (or
    /// finished by someone else).
    fn fence(&mut self, now: Time) {
        if self.exec.fence(&self.table) {
            self.command(now, Twist2::ZERO, None, None);
        }
    }

    /// The one place a robot command is made: through the guard.
    fn command(
        &mut self,
        now: Time,
        twist: Twist2,
        gripper: Option<GripperCommand>,
        door: Option<DoorCommand>,
    ) {
        // The caps of the task in hand (its mission's verdict) hold on
        // every command while it is executed, stops and parking included.
        let limits = self
            .exec
            .current()
            .and_then(|(t, _)| self.table.get(&t))
            .map(|e| e.spec.limits)
            .unwrap_or_default();
        self.guard.set_limits(limits);
        let g = self.guard.command(&self.view, now, twist, gripper, door);
        self.out.push(Outbound::Command(g.sent));
    }

    /// Why a protective stop is latched, if one is.
    pub fn latched(&self) -> Option<&str> {
        self.guard.latched()
    }

    /// One control tick: allocation duties, then execution.
    pub fn tick(&mut self, now: Time) {
        let quorum = self.allocate(now);
        self.execute(now, quorum);
    }

    /// The allocation half of a tick: bid when the ready set changed,
    /// propose and tally when this agent is the proposer. The adapter also
    /// runs it right after every protocol message ([`Core::on_message`]),
    /// so a round moves as fast as messages arrive instead of waiting for
    /// control ticks. Returns whether the live membership holds a quorum.
    pub fn allocate(&mut self, now: Time) -> bool {
        let cx = ctx!(self);
        if let Some(c) = self.alloc.step(now, &mut self.table, &cx, &mut self.out) {
            self.on_commit(now, &c);
            self.out.push(Outbound::Commit(c));
        }
        self.members.has_quorum()
    }

    fn execute(&mut self, now: Time, quorum: bool) {
        let world_fresh = self.view.fresh(now, self.params.world_timeout);
        let sight = self.members.check_sight(now);
        if sight.stalled {
            // Frozen or starved: peers may have moved our task on while we
            // could not see it. Re-sync before moving, as after a cut.
            tracing::warn!(agent = %self.me.id, "control loop stalled: re-syncing the task table before moving");
        }
        if sight.sync {
            tracing::info!(agent = %self.me.id, "quorum in sight: re-syncing the task table before moving");
            self.out.push(Outbound::SyncTable);
        }
        let sight = sight.sees_quorum;
        self.exec.pick_up(&self.table, self.view.scenario());
        let latched = self.guard.latched().is_some();
        let resync = self.members.resyncing();
        let low = self.my_battery().is_some_and(|b| b < self.params.reserve);
        self.status = if self.estop || latched {
            AgentStatus::EStopped
        } else if !quorum || !sight || resync {
            AgentStatus::NoQuorum
        } else if self.exec.current().is_some() {
            AgentStatus::Executing
        } else if self.exec.charging() || low {
            AgentStatus::LowBattery
        } else {
            AgentStatus::Idle
        };
        // A robot that cannot act gives its task back, unless it holds the
        // mission's object (nobody else could go on with it).
        let me_state = self.view.robot(&self.me.id);
        let world_t = self.view.world().map(|w| w.sim_time);
        let stalled = world_t.map_or(0.0, |t| self.exec.stalled_for(t));
        let cannot_act = if let Some(why) = self.guard.latched() {
            Some(format!("protective stop latched ({why})"))
        } else if me_state.is_some_and(|r| r.battery <= EMPTY_BATTERY) {
            Some("battery empty".to_string())
        } else if stalled >= PROGRESS_LEASE_S {
            Some(format!("no progress toward its goal for {stalled:.0} s"))
        } else {
            None
        };
        let holds_nothing = me_state.is_some_and(|r| r.held.is_none());
        if let (Some(why), true) = (cannot_act, holds_nothing) {
            if let Some(done) = self.exec.hand_back(&why) {
                self.alloc
                    .on_handed_back(done.task, self.me.id.clone(), now);
                self.table.apply_done(&done);
                self.out.push(Outbound::Done(done));
            }
        }
        let hold = self.estop || latched || !sight || !world_fresh || resync;
        if self.view.robot(&self.me.id).is_none() {
            if self.view.world().is_none() || self.view.scenario().is_none() {
                self.command(now, Twist2::ZERO, None, None);
            }
            return;
        }
        if hold {
            // Not to be pushed while held; held time is no lack of progress.
            if let Some(t) = world_t {
                self.exec.held(t);
            }
            let _ = self.traffic_advice(now, true);
            self.command(now, Twist2::ZERO, None, None);
            return;
        }
        let to_dock = self.exec.current().is_none() && (low || self.exec.charging());
        let advice = self.traffic_advice(now, false);
        // The robots at work (the table's), for a door's closing.
        let busy: Vec<RobotId> = self
            .table
            .open_entries()
            .filter_map(|e| match &e.state {
                TaskState::Assigned { agent, .. } if *agent != self.me.id => Some(agent.clone()),
                _ => None,
            })
            .collect();
        match self
            .exec
            .drive(&self.view, self.params.reserve, advice, &busy)
        {
            Drive::Move {
                twist,
                gripper,
                door,
            } => {
                if to_dock && self.view.robot(&self.me.id).is_some_and(|r| r.charging) {
                    self.status = AgentStatus::Charging;
                }
                self.command(now, twist, gripper, door);
            }
            Drive::Finished(done) => {
                if done.handed_back {
                    self.alloc
                        .on_handed_back(done.task, self.me.id.clone(), now);
                }
                self.table.apply_done(&done);
                self.out.push(Outbound::Done(done));
                self.command(now, Twist2::ZERO, None, None);
            }
            Drive::Stop => self.command(now, Twist2::ZERO, None, None),
        }
    }

    /// This tick's traffic intent (published in the state) and, with the
    /// traffic layer on, the step's advice for this robot: `None` with
    /// traffic off, `Some(None)` while no step was computed for its goal.
    fn traffic_advice(&mut self, now: Time, held: bool) -> Option<Option<MyAdvice>> {
        if !self.params.traffic {
            self.intent = None;
            return None;
        }
        let (Some(world), Some(scenario)) = (self.view.world(), self.view.scenario()) else {
            return Some(None);
        };
        let Some(me) = world.robot(&self.me.id) else {
            return Some(None);
        };
        let here = [me.pose.x, me.pose.y];
        let home = scenario.robot(&self.me.id).map(|r| [r.pose[0], r.pose[1]]);
        let charging = me.charging;
        // Park on the centre of the home pose's cell.
        let spot = home.and_then(|h| self.traffic.cell_center(&self.view, h));
        self.exec.set_parking(spot);
        let motion = Motion {
            heading: self.exec.heading(),
            held,
            charging,
        };
        let intent = self
            .traffic
            .intent(&self.view, here, motion, self.intent, world.sim_time);
        self.intent = Some(intent);
        if held {
            return Some(None);
        }
        let table = &self.table;
        Some(self.traffic.advise_fenced(
            now,
            &self.view,
            &self.me.id,
            Some(intent),
            |task, ballot, peer| table.superseded(task, ballot, peer),
        ))
    }

    /// The state this agent publishes at `now`.
    pub fn state(&mut self, now: Time) -> AgentState {
        self.state_seq += 1;
        let stalled = self.members.stalled(now);
        let me = self.view.robot(&self.me.id);
        AgentState {
            v: PROTOCOL_VERSION,
            id: self.me.id.clone(),
            role: self.me.role,
            epoch: self.epoch,
            seq: self.state_seq,
            pose: me.map(|r| r.pose).unwrap_or_default(),
            battery: me.map_or(0.0, |r| r.battery),
            status: if stalled {
                AgentStatus::NoQuorum
            } else {
                self.status
            },
            // Holding (no sight of a quorum, e-stop, a stalled loop) is not
            // executing.
            current_task: self
                .exec
                .current()
                .filter(|_| self.status == AgentStatus::Executing && !stalled)
                .map(|(t, _)| t),
            ballot: self.exec.current().map(|(_, b)| b.clone()),
            quorum: self.status != AgentStatus::NoQuorum && !stalled,
            live: self.members.live().iter().cloned().collect(),
            proposer: self.members.proposer(),
            tasks_done: self.exec.tasks_done(),
            traffic: self.intent,
            blocked: self.blocked(),
            table_digest: Some(self.table.digest()),
        }
    }

    /// Set while this robot holds its task's object but cannot act (it
    /// keeps the task: nobody else could go on with the object).
    fn blocked(&self) -> Option<AgentBlocked> {
        let (task, _) = self.exec.current()?;
        let me = self.view.robot(&self.me.id)?;
        let held = me.held.as_ref()?;
        let (why, unblock) = if let Some(why) = self.guard.latched() {
            (
                format!("is holding {held} under a latched protective stop ({why})"),
                format!(
                    "check the area, then: flotilla release {} --by NAME --reason TEXT",
                    self.me.id
                ),
            )
        } else if me.battery <= EMPTY_BATTERY {
            (
                format!("is holding {held} with an empty battery"),
                format!("recharge {} where it stands (it cannot drive)", self.me.id),
            )
        } else if let Some(stalled) = self
            .view
            .world()
            .map(|w| self.exec.stalled_for(w.sim_time))
            .filter(|s| *s >= PROGRESS_LEASE_S)
        {
            (
                format!(
                    "is holding {held} and has made no progress toward its goal for {stalled:.0} s (at {:.1}, {:.1})",
                    me.pose.x, me.pose.y
                ),
                format!(
                    "clear the way round {} (it goes on by itself once it can move)",
                    self.me.id
                ),
            )
        } else {
            return None;
        };
        Some(AgentBlocked { task, why, unblock })
    }

    /// A text map of this agent's last traffic step (debugging jams).
    pub fn traffic_map(&self) -> Option<String> {
        self.traffic.render()
    }

    /// The last gate decisions that changed a command, oldest first.
    pub fn audit_log(&self) -> AuditLog {
        self.guard.audit_log()
    }

    /// Table pulls anti-entropy asked for so far.
    pub fn entropy_pulls(&self) -> u64 {
        self.entropy.pulls()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::FleetConfig;
    use crate::gate::testkit::{tiny, world};
    use flotilla_protocol::event::{Body, EventKind};
    use flotilla_protocol::safety::GateVerdict;

    const NOW: Time = Time::from_millis(1_000);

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
        let now = Time::from_millis(1_000);
        core.handle(now, Inbound::Scenario(Box::new(tiny())));
        core.handle(now, Inbound::World(Arc::new(world)));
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
        core.command(NOW, Twist2::new(0.8, 0.0, 0.0), None, None);
        let out = sent(&mut core);
        assert_eq!(out.len(), 1);
        assert!(
            out[0].twist.is_zero(),
            "drove toward a person: {:?}",
            out[0].twist
        );
        // NaN from a broken policy.
        core.command(NOW, Twist2::new(f32::NAN, 0.0, 0.0), None, None);
        let out = sent(&mut core);
        assert!(out[0].twist.is_zero() && out[0].twist.vx.is_finite());
        assert_eq!(core.guard.decisions(), 2);
        let log = core.audit_log();
        assert_eq!(log.records.len(), 2, "each changed decision is audited");
        assert_eq!(log.records[0].rule, "human_separation");
        assert_eq!(log.records[0].verdict, GateVerdict::Refuse);
        assert_eq!(log.records[1].rule, "finite_in_range");
        assert!(log.records[0].world_hash != 0);
        // A safe command passes unchanged.
        let mut core = core_with(world(&sc, [4.0, 2.0], &[]));
        core.command(NOW, Twist2::new(0.4, 0.0, 0.1), None, None);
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
        let now = Time::from_millis(1_000);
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
        core.command(NOW, Twist2::new(0.4, 0.0, 0.0), None, None);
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
        core.command(NOW, Twist2::new(0.4, 0.0, 0.0), None, None);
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
        let t0 = Time::from_millis(1_000);
        core.tick(t0);
        assert!(!core.members.stalled(t0 + Duration::from_millis(100)));
        let later = t0 + Duration::from_secs(2);
        assert!(core.members.stalled(later));
        let st = core.state(later);
        assert_eq!(st.status, AgentStatus::NoQuorum);
        assert!(!st.quorum && st.current_task.is_none());
        core.tick(later);
        assert!(
            !core.members.stalled(later),
            "the tick itself ends the stall"
        );
    }

    /// leader-1 started with `seq_base`, all peers alive, one navigate
    /// task announced, ticked until it proposes: the core, its first
    /// proposal and the time then.
    fn leader_proposing(seq_base: u64) -> (Core, Proposal, Time) {
        use flotilla_protocol::alloc::TaskSpec;
        use flotilla_protocol::ids::TaskId;
        let fleet = FleetConfig::load(None).unwrap();
        let me = fleet
            .agent(&RobotId::new("leader-1".to_string()).unwrap())
            .cloned()
            .unwrap();
        let sc = tiny();
        let mut core = Core::new(me, fleet.clone(), Params::default(), 1, seq_base);
        let mut now = Time::from_millis(1_000);
        core.handle(now, Inbound::Scenario(Box::new(sc.clone())));
        core.handle(now, Inbound::World(Arc::new(world(&sc, [4.0, 2.0], &[]))));
        for a in &fleet.agents {
            core.handle(now, Inbound::Alive(a.id.clone(), true));
        }
        let t = TaskSpec {
            id: TaskId::new_random(),
            mission: None,
            action: flotilla_protocol::alloc::Action::Navigate,
            target: Some("exit".into()),
            destination: None,
            capability: flotilla_protocol::alloc::Capability::Mobility,
            priority: 5,
            deps: vec![],
            same_robot_as_dep: false,
            limits: Default::default(),
        };
        core.handle(
            now,
            Inbound::Tasks(TaskAnnounce {
                v: PROTOCOL_VERSION,
                tasks: vec![t],
                done: vec![],
            }),
        );
        for _ in 0..20 {
            now = now + Duration::from_millis(50);
            core.tick(now);
            let p = core.take_outbox().into_iter().find_map(|o| match o {
                Outbound::Proposal(p) => Some(p),
                _ => None,
            });
            if let Some(p) = p {
                return (core, p, now);
            }
        }
        panic!("the leader proposes once the bid wait is over");
    }

    /// Issue 11, sequence 3: leader-1 killed and restarted before its
    /// peers answer its table query knows no round; its first ballot must
    /// still be above every ballot of its previous run (voters accept an
    /// equal ballot, replicas treat its commit as old). The agent starts
    /// its rounds from its start time in micros, as its command sequence.
    #[test]
    fn a_restarted_proposer_never_reuses_a_ballot() {
        let (_, before, _) = leader_proposing(1_000_000);
        let (_, after, _) = leader_proposing(6_000_000);
        assert!(
            after.ballot > before.ballot,
            "the restarted leader proposed {} after {}",
            after.ballot,
            before.ballot
        );
    }

    /// Issue 11, sequence 3, the voter's side: promises are not stored,
    /// so a new incarnation does not vote on another's proposal until
    /// `vote_wait` after it first merged a peer's table (every round it
    /// may have promised in before has closed by then, and the table
    /// carries what they committed).
    #[test]
    fn a_restarted_voter_stays_silent_until_the_rounds_it_forgot_have_closed() {
        use flotilla_protocol::alloc::TaskTable;
        let (_, p, now) = leader_proposing(1);
        let fleet = FleetConfig::load(None).unwrap();
        let me = fleet
            .agent(&RobotId::new("worker-1".to_string()).unwrap())
            .cloned()
            .unwrap();
        let sc = tiny();
        let mut core = Core::new(me, fleet.clone(), Params::default(), 2, 5_000_000);
        core.handle(now, Inbound::Scenario(Box::new(sc.clone())));
        core.handle(now, Inbound::World(Arc::new(world(&sc, [4.0, 2.0], &[]))));
        for a in &fleet.agents {
            core.handle(now, Inbound::Alive(a.id.clone(), true));
        }
        let votes = |core: &mut Core| {
            core.take_outbox()
                .into_iter()
                .filter(|o| matches!(o, Outbound::Vote(_)))
                .count()
        };
        core.handle(now, Inbound::Proposal(p.clone()));
        assert_eq!(votes(&mut core), 0, "voted before any table merge");
        let table = TaskTable {
            v: PROTOCOL_VERSION,
            agent: RobotId::new("leader-1".to_string()).unwrap(),
            highest_round: 1,
            tasks: vec![],
        };
        core.handle(now, Inbound::Table(Box::new(table)));
        let wait = Params::default().vote_wait;
        core.handle(now + wait / 2, Inbound::Proposal(p.clone()));
        assert_eq!(votes(&mut core), 0, "voted within vote_wait of the merge");
        core.handle(now + wait, Inbound::Proposal(p));
        assert_eq!(
            votes(&mut core),
            1,
            "votes once the forgotten rounds closed"
        );
    }

    /// Issue 11, sequence 5: a proposer paused (SIGSTOP) with a round
    /// open, its votes in, resumes 3 s later: the first message it handles
    /// must not tally those votes into a commit (the fleet has moved on:
    /// other proposers, dead members, busy robots). It abandons the round
    /// and later proposes afresh under a higher ballot.
    #[test]
    fn a_paused_proposer_does_not_tally_the_votes_of_a_round_opened_before() {
        let fleet = FleetConfig::load(None).unwrap();
        let (mut core, first, now) = leader_proposing(1);
        let vote = |id: &RobotId| {
            Inbound::Vote(Vote {
                v: PROTOCOL_VERSION,
                ballot: first.ballot.clone(),
                voter: id.clone(),
                accept: true,
                reason: None,
                rejected_tasks: vec![],
                promised: None,
            })
        };
        let others: Vec<RobotId> = fleet
            .agents
            .iter()
            .map(|a| a.id.clone())
            .filter(|id| id.as_str() != "leader-1")
            .collect();
        let (last, early) = others.split_last().unwrap();
        for id in early {
            core.handle(now, vote(id));
        }
        let _ = core.take_outbox();
        // Resumed: the last vote was queued while it was stopped.
        let mut now = now + Duration::from_secs(3);
        core.on_message(now, vote(last));
        let mut next = None;
        for _ in 0..40 {
            for o in core.take_outbox() {
                match o {
                    Outbound::Commit(c) => assert!(
                        c.ballot > first.ballot,
                        "committed {} from votes cast before the pause",
                        c.ballot
                    ),
                    Outbound::Proposal(p) if next.is_none() => next = Some(p),
                    _ => {}
                }
            }
            now = now + Duration::from_millis(50);
            core.tick(now);
        }
        let next = next.expect("it proposes again after the pause");
        assert!(
            next.ballot > first.ballot,
            "{} after {}",
            next.ballot,
            first.ballot
        );
    }

    /// A proposer whose ballot lost to one it never saw (the leader's
    /// proposal reached the voters, not it, and the leader died before
    /// committing) learns the promised ballot from the rejections and
    /// proposes above it, instead of retrying the same round forever.
    #[test]
    fn a_rejection_naming_a_higher_promise_lifts_the_next_round() {
        use flotilla_protocol::alloc::Ballot;
        let fleet = FleetConfig::load(None).unwrap();
        let (mut core, first, mut now) = leader_proposing(1);
        let proposals = |core: &mut Core| -> Vec<Proposal> {
            core.take_outbox()
                .into_iter()
                .filter_map(|o| match o {
                    Outbound::Proposal(p) => Some(p),
                    _ => None,
                })
                .collect()
        };
        let promised = Ballot {
            round: first.ballot.round + 4,
            proposer: RobotId::new("coordinator-1".to_string()).unwrap(),
        };
        for a in fleet.agents.iter().filter(|a| a.id.as_str() != "leader-1") {
            core.handle(
                now,
                Inbound::Vote(Vote {
                    v: PROTOCOL_VERSION,
                    ballot: first.ballot.clone(),
                    voter: a.id.clone(),
                    accept: false,
                    reason: Some("already promised".into()),
                    rejected_tasks: vec![],
                    promised: Some(promised.clone()),
                }),
            );
        }
        let mut next = None;
        for _ in 0..40 {
            now = now + Duration::from_millis(50);
            core.tick(now);
            if let Some(p) = proposals(&mut core).pop() {
                next = Some(p);
                break;
            }
        }
        let next = next.expect("the leader proposes again");
        assert!(
            next.ballot > promised,
            "{} is not above the promised {promised}",
            next.ballot
        );
    }

    #[test]
    fn without_a_world_only_stops_go_out() {
        let mut core = fresh_core();
        core.command(NOW, Twist2::new(0.5, 0.0, 0.0), None, None);
        assert!(sent(&mut core)[0].twist.is_zero());
    }
}
