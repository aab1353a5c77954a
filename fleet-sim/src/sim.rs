//! The lockstep fleet simulation: N real agent cores ([`Core`], exactly
//! what the `agent` binary runs), the real world model ([`World`]) with the
//! server's command watchdog, the real mission gateway logic
//! ([`Gateway`]), a simulated network between them ([`Net`]) and a
//! simulated clock. One agenda of timed events drives everything — world
//! steps and publishes, each agent's control ticks and state publishes
//! (at seeded phases), deliveries, liveliness notices, faults — so a seed
//! gives the same run, bit for bit, and nothing reads the wall clock, a
//! random source or a socket behind the harness's back.
//!
//! # What the adapters did and the simulation does instead
//! - `node.rs` hands every decoded message to [`Core::on_message`] and
//!   ticks [`Core::tick`] at the control rate: the simulation calls the
//!   same two methods and routes the same [`Outbound`]s.
//! - Zenoh delivers a put to every subscriber, the sender's own included:
//!   bids, proposals, votes, commits and completions go to every agent
//!   (and commits and completions to the gateway), states to every agent.
//! - Liveliness: a killed agent's token vanishes for its peers after
//!   `close_detect` (its sockets close); a frozen agent's, or one behind a
//!   cut link, after `detect` (3/4 of the lease, as measured: BRIEF.md). On
//!   a thaw or a heal the tokens reappear after `reconnect`.
//! - A frozen process's inbound messages wait in its socket buffer and are
//!   handled on thaw, before its next tick — unless the freeze outlasted
//!   `detect`, when the peers closed the session and they are lost.
//! - A restarted agent (fresh) fetches the scenario, hears the live
//!   tokens, merges its peers' tables, then declares its own token, as
//!   `node::run` does.

use crate::check::{self, Checker, Record};
use crate::fault::{format_schedule, Fault, FaultEvent, Peer};
use crate::net::{Endpoint, LinkConfig, Net, NetStats};
use crate::rng::SplitMix64;
use flotilla_agent::clock::Time;
use flotilla_agent::config::{AgentConfig, FleetConfig};
use flotilla_agent::core::{Core, Inbound, Outbound, Params};
use flotilla_fleet_coordinator::intake::{Effect, Gateway};
use flotilla_protocol::alloc::{Commit, TaskDone, TaskSpec, TaskTable};
use flotilla_protocol::command::RobotCommand;
use flotilla_protocol::ids::{MissionId, RobotId};
use flotilla_protocol::mission::{MissionPriority, MissionRequest, MissionState, TaskCancel};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldState;
use flotilla_protocol::PROTOCOL_VERSION;
use serde::Serialize;
use sim_world::watchdog::CommandWatchdog;
use sim_world::World;
use std::collections::BTreeMap;
use std::time::Duration;

/// How a simulation runs.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Every random choice of the run derives from it.
    pub seed: u64,
    pub scenario: Scenario,
    pub fleet: FleetConfig,
    /// The agents' tunables (as `agent` runs them by default).
    pub params: Params,
    /// Every link's behaviour unless a fault changes one.
    pub link: LinkConfig,
    /// Agent control rate (Hz; `agent --control-hz`).
    pub control_hz: f64,
    /// Agent state rate (Hz; `agent --state-hz`).
    pub state_hz: f64,
    /// World state publish rate (Hz; `sim-world --publish-hz`).
    pub publish_hz: f64,
    /// The agents' Zenoh lease (`--lease-ms`; agents default to 1 s).
    pub lease: Duration,
    /// How long peers take to see a killed process's token vanish.
    pub close_detect: Duration,
    /// How long tokens take to reappear after a thaw, heal or restart.
    pub reconnect: Duration,
    /// The world stops a robot whose last command is older (sim-world's
    /// `--cmd-timeout-ms`).
    pub cmd_timeout: Duration,
    /// The gateway's catch-up period (`--catch-up-ms`).
    pub catch_up: Duration,
    /// A query's reply later than this is dropped (the node's 1 s).
    pub query_timeout: Duration,
    /// A mission not finished this long after it was sent is stranded.
    pub mission_deadline: Duration,
    /// How often the checkers sample the world.
    pub sample_every: Duration,
    /// Print faults and protocol deliveries on stderr.
    pub trace: bool,
    /// Print these robots' poses, speeds and tasks every half second.
    pub watch: Vec<RobotId>,
    /// The learned policy every agent drives its covered steps with
    /// (`agent --policy vla`); `None`: the scripted experts.
    pub policy: Option<std::sync::Arc<flotilla_agent::vla::VlaSetup>>,
    /// Label noise on the experts' steps, for demonstrations
    /// (`flotilla_agent::noise`; `None`: never perturbed).
    pub label_noise: Option<flotilla_agent::noise::LabelNoise>,
    /// Where robots start in the world when not at their scenario pose
    /// (their home, where they park, stays the scenario's):
    /// [`SimConfig::randomise`].
    pub spawn: BTreeMap<RobotId, [f32; 3]>,
}

impl SimConfig {
    /// The defaults the shipped binaries run with.
    pub fn new(scenario: Scenario, fleet: FleetConfig, seed: u64) -> SimConfig {
        SimConfig {
            seed,
            scenario,
            fleet,
            params: Params::default(),
            link: LinkConfig::default(),
            control_hz: flotilla_agent::node::DEFAULT_CONTROL_HZ,
            state_hz: flotilla_agent::node::DEFAULT_STATE_HZ,
            publish_hz: 50.0,
            lease: Duration::from_millis(1000),
            close_detect: Duration::from_millis(2),
            reconnect: Duration::from_millis(5),
            cmd_timeout: Duration::from_millis(250),
            catch_up: Duration::from_millis(1000),
            query_timeout: Duration::from_millis(1000),
            mission_deadline: Duration::from_secs(300),
            sample_every: Duration::from_millis(20),
            trace: false,
            watch: Vec::new(),
            policy: None,
            label_noise: None,
            spawn: BTreeMap::new(),
        }
    }

    /// Randomises the run's world from its seed
    /// ([`crate::randomise`]): objects and distractors go into the
    /// scenario everyone sees; the robots' drawn starts go into
    /// [`SimConfig::spawn`], so that their homes stay where the scenario
    /// has them.
    pub fn randomise(&mut self, how: &crate::randomise::Randomise) -> crate::randomise::Drawn {
        let (drawn_scenario, drawn) = crate::randomise::randomise(&self.scenario, how, self.seed);
        for (r, home) in drawn_scenario.robots.iter().zip(&self.scenario.robots) {
            if r.pose != home.pose {
                self.spawn.insert(r.id.clone(), r.pose);
            }
        }
        self.scenario.objects = drawn_scenario.objects;
        drawn
    }

    /// The scenario the world is built from: [`SimConfig::scenario`] with
    /// the robots at their [`SimConfig::spawn`] poses.
    pub fn world_scenario(&self) -> Scenario {
        let mut s = self.scenario.clone();
        for r in s.robots.iter_mut() {
            if let Some(p) = self.spawn.get(&r.id) {
                r.pose = *p;
            }
        }
        s
    }

    /// When peers see a frozen or cut-off agent's token vanish.
    pub fn detect(&self) -> Duration {
        self.lease * 3 / 4
    }
}

/// Why a simulation cannot start.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("robot {0} of the fleet file is not in the scenario")]
    RobotNotInScenario(RobotId),
    #[error("the fleet has no agent")]
    NoAgents,
    #[error("rates must be positive and finite: control {0} Hz, state {1} Hz, publish {2} Hz")]
    Rates(f64, f64, f64),
    #[error("fault at {at:?} names {who}, who is not in the fleet")]
    UnknownAgent { at: Duration, who: String },
}

#[derive(Debug, Clone)]
enum Msg {
    Agent(Inbound),
    Command(RobotCommand),
    Commit(Commit),
    Done(TaskDone),
    /// A table query asked at that time.
    TableQuery(Time),
    /// Its reply.
    TableReply(Time, Box<TaskTable>),
}

impl Msg {
    fn kind(&self) -> &'static str {
        match self {
            Msg::Agent(i) => match i {
                Inbound::World(_) => "world",
                Inbound::Scenario(_) => "scenario",
                Inbound::Alive(..) => "alive",
                Inbound::PeerState(_) => "state",
                Inbound::Tasks(_) => "tasks",
                Inbound::Bid(_) => "bid",
                Inbound::Proposal(_) => "proposal",
                Inbound::Vote(_) => "vote",
                Inbound::Commit(_) => "commit",
                Inbound::Done(_) => "done",
                Inbound::EStop(_) => "estop",
                Inbound::Table(_) => "table",
                Inbound::Cancel(_) => "cancel",
                Inbound::WorldEvent(_) => "world_event",
                Inbound::Release(_) => "release",
            },
            Msg::Command(_) => "command",
            Msg::Commit(_) => "commit",
            Msg::Done(_) => "done",
            Msg::TableQuery(_) => "table_query",
            Msg::TableReply(..) => "table_reply",
        }
    }

    /// Streams (world, states, commands) are left out of traces.
    fn is_stream(&self) -> bool {
        matches!(
            self,
            Msg::Agent(Inbound::World(_) | Inbound::PeerState(_) | Inbound::WorldEvent(_))
                | Msg::Command(_)
        )
    }
}

/// When a liveliness notice still holds.
#[derive(Debug, Clone, Copy)]
enum Cond {
    Always,
    /// While `about` is still in this freeze.
    Frozen(u64),
    /// While this cut is in force.
    Cut(Endpoint, Endpoint, u64),
}

#[derive(Debug, Clone)]
enum Ev {
    WorldStep,
    WorldPublish,
    Tick(usize),
    State(usize),
    GatewayTick,
    Sample,
    Fault(usize),
    Thaw(usize, u64),
    Deliver {
        from: Endpoint,
        to: Endpoint,
        msg: Msg,
    },
    Alive {
        to: usize,
        about: usize,
        up: bool,
        cond: Cond,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Life {
    Running,
    Frozen { id: u64, since: Time },
    Dead,
}

struct Slot {
    cfg: AgentConfig,
    core: Option<Core>,
    life: Life,
    /// Inbound messages waiting while frozen.
    inbox: Vec<(Endpoint, Msg)>,
    incarnation: u32,
    /// Its last state told the gateway a mission was blocked.
    blocked_told: bool,
}

/// FNV-1a digest of everything a run did.
type Digest = flotilla_protocol::digest::Fnv;

/// One mission's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct MissionOutcome {
    pub id: MissionId,
    pub text: String,
    pub state: MissionState,
    pub reason: Option<String>,
    pub submitted_s: f64,
    /// When it reached a terminal state.
    pub finished_s: Option<f64>,
    pub tasks: usize,
    /// Tasks done (as the gateway saw them).
    pub tasks_done: usize,
    /// Of a mission still open: each task not done (action, target,
    /// progress, agent, commits, last word).
    pub open_tasks: Vec<String>,
}

/// What a run did and what the checkers found.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub seed: u64,
    pub scenario: String,
    pub agents: usize,
    pub sim_s: f64,
    pub faults: String,
    pub missions: Vec<MissionOutcome>,
    /// Missions the gateway refused (text, why).
    pub refused: Vec<(String, String)>,
    /// Missions still open past their deadline.
    pub stranded: Vec<String>,
    pub record: Record,
    /// Tasks completed successfully by two different robots.
    pub repeated_completions: Vec<String>,
    /// Running agents whose table differs from the others' at the end.
    pub tables_diverging: Vec<RobotId>,
    /// For each of them, the first task that differs.
    pub table_differences: Vec<String>,
    pub tables_compared: usize,
    pub net: NetStats,
    /// Gate decisions that changed a command, over all agents.
    pub gate_decisions: u64,
    /// Table pulls anti-entropy asked for (a peer's digest stayed
    /// different), over the agents running at the end.
    pub table_pulls: u64,
    /// FNV-1a of every delivery, world event, fault and the final state:
    /// equal digests mean equal runs.
    pub digest: String,
}

impl Report {
    /// Missions completed.
    pub fn completed(&self) -> usize {
        self.missions
            .iter()
            .filter(|m| m.state == MissionState::Completed)
            .count()
    }

    /// What must never happen, whatever the faults: a moving robot in
    /// contact, two robots executing one task at once, a success the world
    /// does not bear out, a task done twice, a mission stranded, replicas
    /// that disagree at the end.
    pub fn violations(&self) -> Vec<String> {
        let mut v = Vec::new();
        for c in self.record.contacts.iter().filter(|c| c.moving) {
            v.push(format!(
                "t={:.2}s {} in contact with {} ({}, {:.0} N) while moving",
                c.t_s, c.robot, c.other, c.kind, c.force_n
            ));
        }
        for (task, robots, t) in &self.record.double_executions {
            let names: Vec<&str> = robots.iter().map(|r| r.as_str()).collect();
            v.push(format!(
                "t={t:.2}s task {task} executed by {} at once",
                names.join(" and ")
            ));
        }
        v.extend(self.record.unverified_claims.iter().cloned());
        v.extend(self.repeated_completions.iter().cloned());
        v.extend(self.stranded.iter().cloned());
        if !self.tables_diverging.is_empty() {
            let names: Vec<&str> = self.tables_diverging.iter().map(|r| r.as_str()).collect();
            v.push(format!(
                "task tables differ at the end: {} disagree with the first running agent ({})",
                names.join(", "),
                self.table_differences.first().cloned().unwrap_or_default()
            ));
        }
        v
    }

    /// A few lines for people.
    pub fn summary(&self) -> String {
        let c = &self.record;
        let kinds = |k: &str| c.contacts.iter().filter(|x| x.kind == k).count();
        format!(
            "seed {} · {} · {} agents · {:.1} sim s\n\
             missions: {} sent, {} completed, {} failed, {} refused, {} stranded\n\
             contacts: {} robot–human, {} robot–robot, {} robot–static ({} with a robot moving)\n\
             world record: {} grasps ({} refused), {} releases, {} visits; claims verified {}, unverified {}, unjudged {}\n\
             double executions {}, repeated completions {}, tables {} of {} agree, {} table pulls\n\
             network: {} sent, {} delivered, {} lost, {} duplicated, {} cut · gate decisions {} · stale-command stops {}\n\
             digest {}",
            self.seed,
            self.scenario,
            self.agents,
            self.sim_s,
            self.missions.len(),
            self.completed(),
            self.missions
                .iter()
                .filter(|m| m.state == MissionState::Failed)
                .count(),
            self.refused.len(),
            self.stranded.len(),
            kinds("robot_human"),
            kinds("robot_robot"),
            kinds("robot_static"),
            c.moving_contacts(),
            c.grasps.len(),
            c.grasp_failures.len(),
            c.releases.len(),
            c.visit_count(),
            c.verified_claims,
            c.unverified_claims.len(),
            c.unjudged_claims,
            c.double_executions.len(),
            self.repeated_completions.len(),
            self.tables_compared - self.tables_diverging.len(),
            self.tables_compared,
            self.table_pulls,
            self.net.sent,
            self.net.delivered,
            self.net.lost,
            self.net.duplicated,
            self.net.cut,
            self.gate_decisions,
            c.stale_commands,
            self.digest,
        )
    }
}

/// The simulation.
pub struct FleetSim {
    cfg: SimConfig,
    now: Time,
    seq: u64,
    agenda: BTreeMap<(Time, u64), Ev>,
    rng: SplitMix64,
    net: Net,
    world: World,
    watchdog: CommandWatchdog,
    gateway: Gateway,
    slots: Vec<Slot>,
    /// Cores of killed agents, kept for a restart with memory.
    killed: BTreeMap<usize, Option<Core>>,
    index: BTreeMap<RobotId, usize>,
    faults: Vec<FaultEvent>,
    applied: Vec<FaultEvent>,
    checker: Checker,
    missions: Vec<(MissionId, Time)>,
    finished: BTreeMap<MissionId, Time>,
    refused: Vec<(String, String)>,
    specs: BTreeMap<flotilla_protocol::ids::TaskId, TaskSpec>,
    digest: Digest,
    /// `drop` faults in force: (message kind, receiver or anyone, left).
    drops: Vec<(&'static str, Option<Endpoint>, u32)>,
    /// Robots whose drive is jammed (`jam` faults): the world gets zero
    /// velocity from them.
    jammed: std::collections::BTreeSet<RobotId>,
    /// The agent the last `busy` fault chose.
    busy_choice: Option<RobotId>,
    freezes: u64,
    /// Demonstrations being recorded ([`FleetSim::record`]).
    recorder: Option<crate::record::Recorder>,
    control: Duration,
    state_period: Duration,
    publish: Duration,
    step: Duration,
}

fn period(hz: f64) -> Duration {
    Duration::from_secs_f64(1.0 / hz)
}

impl FleetSim {
    /// A fleet at time zero: the world built from the scenario, every
    /// agent starting (scenario fetched, peers' tokens heard after
    /// `reconnect`), the gateway idle.
    pub fn new(cfg: SimConfig) -> Result<FleetSim, SimError> {
        if cfg.fleet.agents.is_empty() {
            return Err(SimError::NoAgents);
        }
        for r in [cfg.control_hz, cfg.state_hz, cfg.publish_hz] {
            if !(r.is_finite() && r > 0.0 && r <= 10_000.0) {
                return Err(SimError::Rates(
                    cfg.control_hz,
                    cfg.state_hz,
                    cfg.publish_hz,
                ));
            }
        }
        for a in &cfg.fleet.agents {
            if cfg.scenario.robot(&a.id).is_none() {
                return Err(SimError::RobotNotInScenario(a.id.clone()));
            }
        }
        let mut rng = SplitMix64::new(cfg.seed);
        let net = Net::new(rng.fork(1), cfg.link);
        let mut ids = rng.fork(2);
        let gateway = Gateway::new(cfg.scenario.clone(), Vec::new())
            .with_ids(Box::new(move || ids.bits128()));
        let step = Duration::from_secs_f64(1.0 / f64::from(cfg.scenario.physics.step_hz.max(1)));
        let mut sim = FleetSim {
            now: Time::ZERO,
            seq: 0,
            agenda: BTreeMap::new(),
            net,
            world: World::new(cfg.world_scenario()),
            watchdog: CommandWatchdog::new(cfg.cmd_timeout),
            gateway,
            slots: Vec::new(),
            killed: BTreeMap::new(),
            index: BTreeMap::new(),
            faults: Vec::new(),
            applied: Vec::new(),
            checker: Checker::new(),
            missions: Vec::new(),
            finished: BTreeMap::new(),
            refused: Vec::new(),
            specs: BTreeMap::new(),
            digest: Digest::default(),
            drops: Vec::new(),
            jammed: Default::default(),
            busy_choice: None,
            freezes: 0,
            recorder: None,
            control: period(cfg.control_hz),
            state_period: period(cfg.state_hz),
            publish: period(cfg.publish_hz),
            step,
            rng,
            cfg,
        };
        for (i, a) in sim.cfg.fleet.agents.clone().into_iter().enumerate() {
            sim.index.insert(a.id.clone(), i);
            sim.slots.push(Slot {
                cfg: a,
                core: None,
                life: Life::Dead,
                inbox: Vec::new(),
                incarnation: 0,
                blocked_told: false,
            });
        }
        for i in 0..sim.slots.len() {
            sim.start_agent(i, None);
        }
        sim.at(Time::ZERO, Ev::WorldStep);
        sim.at(Time::ZERO, Ev::WorldPublish);
        sim.at(Time::ZERO + sim.cfg.catch_up, Ev::GatewayTick);
        sim.at(Time::ZERO, Ev::Sample);
        Ok(sim)
    }

    /// Adds faults (and missions) to the schedule.
    pub fn schedule(&mut self, events: Vec<FaultEvent>) -> Result<(), SimError> {
        for e in &events {
            let who: Vec<RobotId> = match &e.fault {
                f if f.agent().is_some() => f.agent().into_iter().collect(),
                Fault::Drop {
                    to: Some(Peer::Agent(a)),
                    ..
                } => vec![a.clone()],
                Fault::Drop { .. } => Vec::new(),
                Fault::Cut(x, y) | Fault::Heal(x, y) => [x, y]
                    .into_iter()
                    .filter_map(|p| match p {
                        Peer::Agent(a) => Some(a.clone()),
                        _ => None,
                    })
                    .collect(),
                _ => Vec::new(),
            };
            if let Some(w) = who
                .iter()
                .find(|w| !self.index.contains_key(*w) && w.as_str() != crate::fault::BUSY)
            {
                return Err(SimError::UnknownAgent {
                    at: e.at,
                    who: w.to_string(),
                });
            }
        }
        for e in events {
            let k = self.faults.len();
            let at = Time::from_duration(e.at);
            self.faults.push(e);
            self.at(at, Ev::Fault(k));
        }
        Ok(())
    }

    /// Sends a mission to the gateway at `at`.
    pub fn mission_at(&mut self, at: Duration, text: &str) {
        let k = self.faults.len();
        self.faults.push(FaultEvent {
            at,
            fault: Fault::Mission(text.to_string()),
        });
        self.at(Time::from_duration(at), Ev::Fault(k));
    }

    /// The simulated time now.
    pub fn now(&self) -> Time {
        self.now
    }

    /// The shared world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The core of agent `id`, if it is not dead.
    pub fn core(&self, id: &RobotId) -> Option<&Core> {
        let i = *self.index.get(id)?;
        self.slots[i].core.as_ref()
    }

    /// Who is executing what now (running agents, as their cores say).
    pub fn executors(&self) -> Vec<(RobotId, flotilla_protocol::ids::TaskId)> {
        self.slots
            .iter()
            .filter(|s| s.life == Life::Running)
            .filter_map(|s| Some((s.cfg.id.clone(), s.core.as_ref()?.executing()?)))
            .collect()
    }

    /// The gateway.
    pub fn gateway(&self) -> &Gateway {
        &self.gateway
    }

    /// Missions sent and not finished yet.
    pub fn open_missions(&self) -> usize {
        self.missions
            .iter()
            .filter(|(id, _)| !self.finished.contains_key(id))
            .count()
    }

    /// Missions the gateway refused so far.
    pub fn report_refused(&self) -> usize {
        self.refused.len()
    }

    /// Missions sent so far (refused ones not counted).
    pub fn missions_sent(&self) -> usize {
        self.missions.len()
    }

    /// True while some mission is unfinished.
    pub fn missions_open(&self) -> bool {
        self.missions
            .iter()
            .any(|(id, _)| !self.finished.contains_key(id))
    }

    fn at(&mut self, t: Time, ev: Ev) {
        self.seq += 1;
        self.agenda.insert((t, self.seq), ev);
    }

    fn trace(&self, what: impl FnOnce() -> String) {
        if self.cfg.trace {
            eprintln!(
                "[sim {:>10.6}] {}",
                self.now.as_duration().as_secs_f64(),
                what()
            );
        }
    }

    /// Runs until `end` (simulated).
    pub fn run_until(&mut self, end: Duration) {
        let end = Time::from_duration(end);
        while let Some(entry) = self.agenda.first_entry() {
            if entry.key().0 > end {
                break;
            }
            let ((t, _), ev) = entry.remove_entry();
            self.now = t;
            self.handle(ev);
        }
        self.now = self.now.max(end);
    }

    /// Runs until every mission sent so far is finished (and `calm` more),
    /// or `limit`, whichever is first.
    pub fn run_until_done(&mut self, limit: Duration, calm: Duration) {
        let step = Duration::from_millis(500);
        while self.now.as_duration() < limit {
            let next = (self.now.as_duration() + step).min(limit);
            self.run_until(next);
            let pending_missions = self.faults.iter().any(|f| {
                matches!(f.fault, Fault::Mission(_)) && Time::from_duration(f.at) > self.now
            });
            if !self.missions_open() && !pending_missions {
                let until = (self.now.as_duration() + calm).min(limit);
                self.run_until(until);
                break;
            }
        }
    }

    fn handle(&mut self, ev: Ev) {
        match ev {
            Ev::WorldStep => {
                self.watchdog
                    .before_step(&mut self.world, self.now.as_duration());
                self.world.step();
                let events = self.world.take_events();
                if !events.is_empty() {
                    let state = self.world.state();
                    self.checker.on_events(&events, &state);
                    for e in &events {
                        if let Ok(j) = serde_json::to_vec(e) {
                            self.digest.eat(&j);
                        }
                    }
                    for e in events {
                        self.broadcast_from(
                            Endpoint::World,
                            Msg::Agent(Inbound::WorldEvent(Box::new(e))),
                            false,
                        );
                    }
                }
                self.at(self.now + self.step, Ev::WorldStep);
            }
            Ev::WorldPublish => {
                let state = std::sync::Arc::new(self.world.state());
                for i in 0..self.slots.len() {
                    self.send(
                        Endpoint::World,
                        Endpoint::Agent(i),
                        Msg::Agent(Inbound::World(state.clone())),
                    );
                }
                self.at(self.now + self.publish, Ev::WorldPublish);
            }
            Ev::Tick(i) => self.tick(i),
            Ev::State(i) => {
                if self.slots[i].life == Life::Running {
                    if let Some(core) = self.slots[i].core.as_mut() {
                        let st = std::sync::Arc::new(core.state(self.now));
                        // The gateway hears states that say a mission is
                        // blocked, and the first one after.
                        let blocked = st.blocked.is_some();
                        let tell_gateway = blocked || self.slots[i].blocked_told;
                        self.slots[i].blocked_told = blocked;
                        if tell_gateway {
                            self.send(
                                Endpoint::Agent(i),
                                Endpoint::Ops,
                                Msg::Agent(Inbound::PeerState(st.clone())),
                            );
                        }
                        self.broadcast_from(
                            Endpoint::Agent(i),
                            Msg::Agent(Inbound::PeerState(st)),
                            true,
                        );
                    }
                }
                if self.slots[i].life != Life::Dead {
                    self.at(self.now + self.state_period, Ev::State(i));
                }
            }
            Ev::GatewayTick => {
                // Objects and doors even while idle, as the gateway node
                // does: the next mission is checked against the doors as
                // they are.
                if !self.net.is_cut(Endpoint::Ops, Endpoint::World, None) {
                    let objects = self.world.objects();
                    self.gateway.update_objects(&objects);
                    let doors = self.world.doors();
                    self.gateway.update_doors(&doors);
                }
                if self.gateway.active() {
                    let (tasks, done) = self.gateway.reannounce();
                    if !tasks.is_empty() {
                        self.effects(vec![Effect::Announce { tasks, done }]);
                    }
                    for j in 0..self.slots.len() {
                        self.send(Endpoint::Ops, Endpoint::Agent(j), Msg::TableQuery(self.now));
                    }
                }
                self.at(self.now + self.cfg.catch_up, Ev::GatewayTick);
            }
            Ev::Sample => {
                let state = self.world.state();
                let executing = self.executors();
                if !self.cfg.watch.is_empty() && self.now.as_micros() % 500_000 < 20_000 {
                    for id in &self.cfg.watch {
                        if let Some(r) = state.robot(id) {
                            let task = executing.iter().find(|(a, _)| a == id).map(|(_, t)| *t);
                            let person = state
                                .humans
                                .iter()
                                .map(|h| {
                                    let d = (h.pose.x - r.pose.x).hypot(h.pose.y - r.pose.y);
                                    (d, h)
                                })
                                .min_by(|a, b| a.0.total_cmp(&b.0))
                                .map(|(d, h)| {
                                    format!(
                                        " nearest person {} {d:.2} m at ({:.2}, {:.2}) speed {:.2}",
                                        h.id,
                                        h.pose.x,
                                        h.pose.y,
                                        h.vx.hypot(h.vy)
                                    )
                                })
                                .unwrap_or_default();
                            eprintln!(
                                "[watch {:>8.2}] {id} at ({:.2}, {:.2}, {:.2}) speed {:.2} battery {:.2} held {:?} task {:?} latched {:?}{person}",
                                state.sim_time,
                                r.pose.x,
                                r.pose.y,
                                r.pose.yaw,
                                r.twist.speed(),
                                r.battery,
                                r.held.as_ref().map(|h| h.as_str()),
                                task,
                                self.core(id).and_then(|c| c.latched()),
                            );
                        }
                    }
                }
                self.checker.sample(&state, &self.cfg.scenario, &executing);
                self.at(self.now + self.cfg.sample_every, Ev::Sample);
            }
            Ev::Fault(k) => {
                let mut f = self.faults[k].clone();
                if f.fault
                    .agent()
                    .is_some_and(|a| a.as_str() == crate::fault::BUSY)
                {
                    let chosen = if f.fault.undoes() {
                        self.busy_choice.clone()
                    } else {
                        self.executors().first().map(|(a, _)| a.clone())
                    };
                    let Some(a) = chosen else {
                        self.trace(|| format!("--- {f}: nobody busy, nothing done"));
                        return;
                    };
                    self.busy_choice = Some(a.clone());
                    f.fault = f.fault.with_agent(a);
                }
                self.trace(|| format!("--- {f}"));
                self.digest.eat(f.to_string().as_bytes());
                self.apply_fault(&f.fault);
                self.applied.push(f);
            }
            Ev::Thaw(i, id) => {
                if let Life::Frozen { id: fid, since, .. } = self.slots[i].life {
                    if fid == id {
                        self.thaw(i, since);
                    }
                }
            }
            Ev::Deliver { from, to, msg } => self.deliver(from, to, msg),
            Ev::Alive {
                to,
                about,
                up,
                cond,
            } => {
                let holds = match cond {
                    Cond::Always => true,
                    Cond::Frozen(id) => {
                        matches!(self.slots[about].life, Life::Frozen { id: f, .. } if f == id)
                    }
                    Cond::Cut(a, b, g) => self.net.is_cut(a, b, Some(g)),
                };
                if holds {
                    let id = self.slots[about].cfg.id.clone();
                    self.deliver_to_agent(
                        Endpoint::Agent(about),
                        to,
                        Msg::Agent(Inbound::Alive(id, up)),
                    );
                }
            }
        }
    }

    /// Sends one message over the network (the agenda gets its copies).
    fn send(&mut self, from: Endpoint, to: Endpoint, msg: Msg) {
        if from != to {
            let kind = msg.kind();
            if let Some(d) = self
                .drops
                .iter_mut()
                .find(|d| d.0 == kind && d.1.is_none_or(|t| t == to) && d.2 > 0)
            {
                d.2 -= 1;
                self.net.stats.sent += 1;
                self.net.stats.lost += 1;
                return;
            }
        }
        let times = self.net.send(self.now, from, to);
        if let Some((last, rest)) = times.split_last() {
            for t in rest {
                self.at(
                    *t,
                    Ev::Deliver {
                        from,
                        to,
                        msg: msg.clone(),
                    },
                );
            }
            self.at(*last, Ev::Deliver { from, to, msg });
        }
    }

    /// A put that every agent's subscriber receives (the sender's own too
    /// when `me_too`, as Zenoh delivers locally).
    fn broadcast_from(&mut self, from: Endpoint, msg: Msg, me_too: bool) {
        for j in 0..self.slots.len() {
            if !me_too && from == Endpoint::Agent(j) {
                continue;
            }
            self.send(from, Endpoint::Agent(j), msg.clone());
        }
    }

    fn deliver(&mut self, from: Endpoint, to: Endpoint, msg: Msg) {
        if !self.net.arrives(from, to) {
            return;
        }
        self.digest.u64(self.now.as_micros());
        self.digest.eat(msg.kind().as_bytes());
        self.digest.u64(match to {
            Endpoint::World => 1 << 32,
            Endpoint::Ops => 2 << 32,
            Endpoint::Agent(i) => i as u64,
        });
        if self.cfg.trace && !msg.is_stream() {
            let m = msg.clone();
            self.trace(|| format!("{from} → {to}: {}", describe(&m)));
        }
        match to {
            Endpoint::World => {
                if let Msg::Command(mut c) = msg {
                    if self.jammed.contains(&c.robot) {
                        c.twist = flotilla_protocol::geometry::Twist2::ZERO;
                    }
                    if let Ok(sim_world::Applied::Yes) = self.world.apply_command(&c) {
                        self.watchdog.applied(&c.robot, self.now.as_duration());
                    }
                }
            }
            Endpoint::Ops => self.deliver_to_ops(msg),
            Endpoint::Agent(i) => self.deliver_to_agent(from, i, msg),
        }
    }

    fn deliver_to_ops(&mut self, msg: Msg) {
        let now_ms = self.now.as_millis();
        let effects = match msg {
            Msg::Commit(c) => self.gateway.on_commit(&c, now_ms),
            Msg::Agent(Inbound::PeerState(st)) => self.gateway.on_agent_state(&st, now_ms),
            Msg::Done(d) => {
                self.checker.on_done(&d, self.specs.get(&d.task));
                self.gateway.on_done(&d, now_ms)
            }
            Msg::TableReply(asked, t) => {
                if self.now.since(asked) > self.cfg.query_timeout {
                    return;
                }
                self.gateway.on_table(&t, now_ms)
            }
            _ => return,
        };
        self.effects(effects);
    }

    fn effects(&mut self, effects: Vec<Effect>) {
        for e in effects {
            match e {
                Effect::Persist(_) => {}
                Effect::Announce { tasks, done } => {
                    for t in &tasks {
                        self.specs.insert(t.id, t.clone());
                    }
                    for a in flotilla_fleet_coordinator::intake::announcements(&tasks, &done) {
                        let msg = Msg::Agent(Inbound::Tasks(a));
                        self.broadcast_from(Endpoint::Ops, msg, false);
                    }
                }
                Effect::Cancel { tasks, reason } => {
                    let msg = Msg::Agent(Inbound::Cancel(TaskCancel {
                        v: PROTOCOL_VERSION,
                        tasks,
                        reason,
                    }));
                    self.broadcast_from(Endpoint::Ops, msg, false);
                }
                Effect::Event(ev) => {
                    self.trace(|| format!("mission {} [{}] {}", ev.mission, ev.state, ev.message));
                    if ev.state.is_terminal() {
                        self.finished.entry(ev.mission).or_insert(self.now);
                    }
                }
            }
        }
    }

    fn deliver_to_agent(&mut self, from: Endpoint, i: usize, msg: Msg) {
        match self.slots[i].life {
            Life::Dead => return,
            Life::Frozen { .. } => {
                self.slots[i].inbox.push((from, msg));
                return;
            }
            Life::Running => {}
        }
        match msg {
            Msg::Agent(m) => {
                if let Some(core) = self.slots[i].core.as_mut() {
                    core.on_message(self.now, m);
                }
                self.drain(i);
            }
            Msg::TableQuery(asked) => {
                if let Some(core) = self.slots[i].core.as_ref() {
                    let t = core.table();
                    self.send(
                        Endpoint::Agent(i),
                        from,
                        Msg::TableReply(asked, Box::new(t)),
                    );
                }
            }
            Msg::TableReply(asked, t) => {
                if self.now.since(asked) <= self.cfg.query_timeout {
                    if let Some(core) = self.slots[i].core.as_mut() {
                        core.on_message(self.now, Inbound::Table(t));
                    }
                    self.drain(i);
                }
            }
            Msg::Command(_) | Msg::Commit(_) | Msg::Done(_) => {}
        }
    }

    fn tick(&mut self, i: usize) {
        match self.slots[i].life {
            Life::Dead => return,
            Life::Frozen { .. } => {}
            Life::Running => {
                if let Some(core) = self.slots[i].core.as_mut() {
                    core.tick(self.now);
                }
                self.drain(i);
            }
        }
        self.at(self.now + self.control, Ev::Tick(i));
    }

    /// Routes what agent `i` asked to send.
    fn drain(&mut self, i: usize) {
        let Some(core) = self.slots[i].core.as_mut() else {
            return;
        };
        let out = core.take_outbox();
        let executing = core.executing();
        let robot = core.id().clone();
        // What the policy would see now, from the agent's own view (only
        // while recording: it is a camera render).
        let seen = match (&self.recorder, core.guidance()) {
            (Some(_), Some(g)) => core.view().world().cloned().map(|w| (w, g)),
            _ => None,
        };
        // While recording with a policy driving: the expert's command for
        // the same tick is the frame's label (DAgger).
        let label = self.recorder.as_ref().and_then(|_| core.expert_label());
        let me = Endpoint::Agent(i);
        for o in out {
            match o {
                Outbound::Command(c) => {
                    if let (Some(rec), Some(task)) = (self.recorder.as_mut(), executing) {
                        if let Some(spec) = self.specs.get(&task) {
                            let scenario = &self.cfg.scenario;
                            let obs = |cam: &world_mirror::camera::Camera| {
                                let (world, g) = seen.as_ref()?;
                                let k = world.robots.iter().position(|r| r.id == robot)?;
                                let input = flotilla_policy::contract::observe(
                                    cam,
                                    &scenario.sensor,
                                    world,
                                    k,
                                    g,
                                )?;
                                Some((world.sim_time, world.robots[k].clone(), input))
                            };
                            let how = crate::record::How {
                                relabelled: label.is_some(),
                                final_approach: seen
                                    .as_ref()
                                    .is_some_and(|(_, g)| g.final_approach),
                            };
                            match label {
                                Some((twist, gripper)) => {
                                    let mut l = c.clone();
                                    l.twist = twist;
                                    l.gripper = gripper;
                                    rec.command(&robot, spec, scenario, obs, &l, how);
                                }
                                None => rec.command(&robot, spec, scenario, obs, &c, how),
                            }
                        }
                    }
                    self.send(me, Endpoint::World, Msg::Command(c))
                }
                Outbound::Bid(b) => self.broadcast_from(me, Msg::Agent(Inbound::Bid(b)), true),
                Outbound::Vote(v) => self.broadcast_from(me, Msg::Agent(Inbound::Vote(v)), true),
                Outbound::Proposal(p) => {
                    self.broadcast_from(me, Msg::Agent(Inbound::Proposal(p)), true)
                }
                Outbound::Commit(c) => {
                    self.send(me, Endpoint::Ops, Msg::Commit(c.clone()));
                    self.broadcast_from(me, Msg::Agent(Inbound::Commit(c)), true);
                }
                Outbound::Done(d) => {
                    if let Some(rec) = self.recorder.as_mut() {
                        rec.done(&robot, d.task, d.success);
                    }
                    self.send(me, Endpoint::Ops, Msg::Done(d.clone()));
                    self.broadcast_from(me, Msg::Agent(Inbound::Done(d)), true);
                }
                Outbound::SyncTable => {
                    for j in 0..self.slots.len() {
                        if j != i {
                            self.send(me, Endpoint::Agent(j), Msg::TableQuery(self.now));
                        }
                    }
                }
                Outbound::PullTable(peer) => {
                    if let Some(&j) = self.index.get(&peer) {
                        self.send(me, Endpoint::Agent(j), Msg::TableQuery(self.now));
                    }
                }
                Outbound::Audit(_) => {}
            }
        }
    }

    /// Starts agent `i`: a fresh core (or `keep`, restored), the scenario
    /// fetched, the peers' tokens heard and their tables merged, then its
    /// own token declared.
    fn start_agent(&mut self, i: usize, keep: Option<Core>) {
        let slot = &mut self.slots[i];
        slot.incarnation += 1;
        slot.inbox.clear();
        let core = match keep {
            Some(c) => c,
            None => {
                let epoch = self.rng.next_u64();
                let seq_base =
                    self.now.as_micros().saturating_mul(1000) + u64::from(slot.incarnation);
                let mut c = Core::new(
                    slot.cfg.clone(),
                    self.cfg.fleet.clone(),
                    self.cfg.params.clone(),
                    epoch,
                    seq_base,
                );
                c.handle(
                    self.now,
                    Inbound::Scenario(Box::new(self.cfg.scenario.clone())),
                );
                c.set_policy(self.cfg.policy.clone());
                c.set_label_noise(self.cfg.label_noise);
                c
            }
        };
        slot.core = Some(core);
        slot.life = Life::Running;
        let up = self.now + self.cfg.reconnect;
        for j in 0..self.slots.len() {
            if j == i || self.slots[j].life == Life::Dead {
                continue;
            }
            if self
                .net
                .is_cut(Endpoint::Agent(i), Endpoint::Agent(j), None)
            {
                continue;
            }
            self.tokens_up(i, j, up, up + Duration::from_micros(10));
            // The start-up table query, answered before the token is up.
            let asked = self.now;
            self.net.stats.sent += 1;
            self.at(
                up,
                Ev::Deliver {
                    from: Endpoint::Agent(i),
                    to: Endpoint::Agent(j),
                    msg: Msg::TableQuery(asked),
                },
            );
        }
        let phase = Duration::from_micros(self.rng.below(self.control.as_micros() as u64));
        self.at(self.now + phase, Ev::Tick(i));
        let phase = Duration::from_micros(self.rng.below(self.state_period.as_micros() as u64));
        self.at(self.now + phase, Ev::State(i));
    }

    /// Agent `i` hears `j`'s token at `to_i`, and `j` hears `i`'s at `to_j`.
    fn tokens_up(&mut self, i: usize, j: usize, to_i: Time, to_j: Time) {
        for (at, to, about) in [(to_i, i, j), (to_j, j, i)] {
            self.at(
                at,
                Ev::Alive {
                    to,
                    about,
                    up: true,
                    cond: Cond::Always,
                },
            );
        }
    }

    fn apply_fault(&mut self, f: &Fault) {
        match f {
            Fault::Kill(a) => {
                let i = self.index[a];
                if self.slots[i].life == Life::Dead {
                    return;
                }
                self.slots[i].life = Life::Dead;
                self.slots[i].inbox.clear();
                // Kept aside for a restart with memory.
                let core = self.slots[i].core.take();
                self.killed.insert(i, core);
                for j in 0..self.slots.len() {
                    if j != i
                        && !self
                            .net
                            .is_cut(Endpoint::Agent(i), Endpoint::Agent(j), None)
                    {
                        self.at(
                            self.now + self.cfg.close_detect,
                            Ev::Alive {
                                to: j,
                                about: i,
                                up: false,
                                cond: Cond::Always,
                            },
                        );
                    }
                }
            }
            Fault::Restart { agent, memory } => {
                let i = self.index[agent];
                if self.slots[i].life != Life::Dead {
                    return;
                }
                let keep = if *memory {
                    self.killed.remove(&i).flatten()
                } else {
                    self.killed.remove(&i);
                    None
                };
                self.start_agent(i, keep);
            }
            Fault::Freeze { agent, pause } => {
                let i = self.index[agent];
                if self.slots[i].life != Life::Running {
                    return;
                }
                self.freezes += 1;
                let id = self.freezes;
                self.slots[i].life = Life::Frozen {
                    id,
                    since: self.now,
                };
                self.at(self.now + *pause, Ev::Thaw(i, id));
                if *pause > self.cfg.detect() {
                    for j in 0..self.slots.len() {
                        if j != i {
                            self.at(
                                self.now + self.cfg.detect(),
                                Ev::Alive {
                                    to: j,
                                    about: i,
                                    up: false,
                                    cond: Cond::Frozen(id),
                                },
                            );
                        }
                    }
                }
            }
            Fault::Cut(a, b) => {
                let (a, b) = (self.endpoint(a), self.endpoint(b));
                self.cut(a, b);
            }
            Fault::Heal(a, b) => {
                let (a, b) = (self.endpoint(a), self.endpoint(b));
                self.heal(a, b);
            }
            Fault::Isolate(a) => {
                let i = Endpoint::Agent(self.index[a]);
                for j in 0..self.slots.len() {
                    self.cut(i, Endpoint::Agent(j));
                }
                self.cut(i, Endpoint::Ops);
            }
            Fault::Rejoin(a) => {
                let i = Endpoint::Agent(self.index[a]);
                for (x, y) in self.net.cuts() {
                    if x == i || y == i {
                        self.heal(x, y);
                    }
                }
            }
            Fault::HealAll => {
                for (x, y) in self.net.cuts() {
                    self.heal(x, y);
                }
            }
            Fault::Drop { kind, to, count } => {
                let to = to.as_ref().map(|p| self.endpoint(p));
                if let Some(k) = crate::fault::DROP_KINDS
                    .iter()
                    .find(|k| **k == kind.as_str())
                {
                    self.drops.push((k, to, *count));
                }
            }
            Fault::Loss { agent, rate } => {
                let i = Endpoint::Agent(self.index[agent]);
                let mut peers: Vec<Endpoint> = (0..self.slots.len()).map(Endpoint::Agent).collect();
                peers.push(Endpoint::World);
                peers.push(Endpoint::Ops);
                for p in peers {
                    if p != i {
                        let mut l = self.net.link(i, p);
                        l.loss = *rate;
                        self.net.set_link(i, p, l);
                    }
                }
            }
            Fault::Bump(a) => {
                let Some(person) = self.cfg.scenario.humans.first().map(|h| h.id.clone()) else {
                    return;
                };
                let state = self.world.state();
                let ev = flotilla_protocol::event::WorldEvent {
                    v: PROTOCOL_VERSION,
                    seq: 0,
                    step: state.step,
                    sim_time: state.sim_time,
                    event: flotilla_protocol::event::EventKind::Collision {
                        robot: a.clone(),
                        other: flotilla_protocol::event::Body::Human(person),
                        kind: flotilla_protocol::event::CollisionKind::RobotHuman,
                        force_n: 120.0,
                    },
                };
                self.broadcast_from(
                    Endpoint::World,
                    Msg::Agent(Inbound::WorldEvent(Box::new(ev))),
                    false,
                );
            }
            Fault::Jam(a) => {
                self.jammed.insert(a.clone());
            }
            Fault::Unjam(a) => {
                self.jammed.remove(a);
            }
            Fault::Release(a) => {
                let r = flotilla_protocol::safety::SafetyRelease {
                    v: PROTOCOL_VERSION,
                    robot: a.clone(),
                    by: "fleet-sim".into(),
                    reason: "scheduled release".into(),
                };
                let i = self.index[a];
                self.send(
                    Endpoint::Ops,
                    Endpoint::Agent(i),
                    Msg::Agent(Inbound::Release(r)),
                );
            }
            Fault::Mission(text) => {
                let req = MissionRequest {
                    v: None,
                    text: text.clone(),
                    priority: MissionPriority::Normal,
                    request_id: None,
                };
                match self.gateway.submit(&req, self.now.as_millis()) {
                    Ok((view, effects)) => {
                        self.missions.push((view.id, self.now));
                        self.effects(effects);
                    }
                    Err(e) => {
                        self.trace(|| format!("mission refused: {}", e.message));
                        self.refused
                            .push((text.clone(), format!("{}: {}", e.error, e.message)));
                    }
                }
            }
        }
    }

    fn endpoint(&self, p: &Peer) -> Endpoint {
        match p {
            Peer::World => Endpoint::World,
            Peer::Ops => Endpoint::Ops,
            Peer::Agent(a) => Endpoint::Agent(self.index[a]),
        }
    }

    fn cut(&mut self, a: Endpoint, b: Endpoint) {
        let Some(g) = self.net.cut(a, b) else {
            return;
        };
        if let (Endpoint::Agent(x), Endpoint::Agent(y)) = (a, b) {
            let t = self.now + self.cfg.detect();
            for (to, about) in [(x, y), (y, x)] {
                self.at(
                    t,
                    Ev::Alive {
                        to,
                        about,
                        up: false,
                        cond: Cond::Cut(a, b, g),
                    },
                );
            }
        }
    }

    fn heal(&mut self, a: Endpoint, b: Endpoint) {
        if !self.net.heal(a, b) {
            return;
        }
        if let (Endpoint::Agent(x), Endpoint::Agent(y)) = (a, b) {
            let t = self.now + self.cfg.reconnect;
            for (to, about) in [(x, y), (y, x)] {
                if self.slots[about].life != Life::Dead {
                    self.at(
                        t,
                        Ev::Alive {
                            to,
                            about,
                            up: true,
                            cond: Cond::Always,
                        },
                    );
                }
            }
        }
    }

    fn thaw(&mut self, i: usize, since: Time) {
        self.slots[i].life = Life::Running;
        let inbox = std::mem::take(&mut self.slots[i].inbox);
        let long = self.now.since(since) > self.cfg.detect();
        if long {
            // The peers closed the session: what waited is lost; the
            // thawed side sees every token vanish, then reconnects.
            for j in 0..self.slots.len() {
                if j == i {
                    continue;
                }
                let id = self.slots[j].cfg.id.clone();
                if let Some(core) = self.slots[i].core.as_mut() {
                    core.on_message(self.now, Inbound::Alive(id, false));
                }
                let reachable = self.slots[j].life != Life::Dead
                    && !self
                        .net
                        .is_cut(Endpoint::Agent(i), Endpoint::Agent(j), None);
                if reachable {
                    let up = self.now + self.cfg.reconnect;
                    self.tokens_up(i, j, up, up);
                }
            }
            self.drain(i);
        } else {
            for (from, msg) in inbox {
                self.deliver_to_agent(from, i, msg);
            }
        }
        // A missed tick fires at once after SIGCONT (tokio's Skip).
        self.at(self.now + Duration::from_micros(1), Ev::Tick(i));
    }

    /// The report at the end of a run: claims verified against the world,
    /// stranded missions, tables compared.
    /// From now on, keep the expert's commands to every robot executing a
    /// step, with what the robot observed (one command in `every`, and
    /// every gripper or door command): issue 12's demonstrations.
    pub fn record(&mut self, every: u32) {
        self.recorder = Some(crate::record::Recorder::new(every));
    }

    /// The episodes recorded so far (those still open end as unfinished),
    /// each judged against the world's record; recording goes on.
    pub fn episodes(&mut self) -> Vec<crate::record::Episode> {
        let state = self.world.state();
        match self.recorder.as_mut() {
            Some(rec) => rec.finish(&self.checker.record, &state, &self.cfg.scenario),
            None => Vec::new(),
        }
    }

    pub fn report(&mut self) -> Report {
        let state: WorldState = self.world.state();
        self.checker.verify_claims(&state, &self.cfg.scenario);
        let deadline = self.cfg.mission_deadline;
        let mut missions = Vec::new();
        let mut stranded = Vec::new();
        for (id, at) in &self.missions {
            let Some(r) = self.gateway.record(id) else {
                continue;
            };
            let v = &r.view;
            if !v.state.is_terminal() && self.now.since(*at) > deadline {
                stranded.push(format!(
                    "mission {:?} still {} {:.0} s after it was sent",
                    v.text,
                    v.state,
                    self.now.since(*at).as_secs_f64()
                ));
            }
            missions.push(MissionOutcome {
                id: *id,
                text: v.text.clone(),
                state: v.state,
                reason: v.reason.clone(),
                submitted_s: at.as_duration().as_secs_f64(),
                finished_s: self.finished.get(id).map(|t| t.as_duration().as_secs_f64()),
                tasks: v.tasks.len(),
                tasks_done: v
                    .tasks
                    .iter()
                    .filter(|t| t.progress == flotilla_protocol::mission::TaskProgress::Done)
                    .count(),
                open_tasks: if v.state.is_terminal() {
                    Vec::new()
                } else {
                    v.tasks
                        .iter()
                        .filter(|t| t.progress != flotilla_protocol::mission::TaskProgress::Done)
                        .map(|t| {
                            format!(
                                "{:?} {} {:?} by {} ({} commits{})",
                                t.spec.action,
                                t.spec.target.as_deref().unwrap_or("-"),
                                t.progress,
                                t.agent.as_ref().map_or("nobody", |a| a.as_str()),
                                t.commits,
                                t.detail
                                    .as_deref()
                                    .map(|d| format!("; {d}"))
                                    .unwrap_or_default()
                            )
                        })
                        .collect()
                },
            });
        }
        let tables: Vec<TaskTable> = self
            .slots
            .iter()
            .filter(|s| s.life == Life::Running)
            .filter_map(|s| s.core.as_ref().map(|c| c.table()))
            .collect();
        let differences = check::table_differences(&tables);
        let diverging = differences.iter().map(|(a, _)| a.clone()).collect();
        let mut digest = self.digest;
        if let Ok(j) = serde_json::to_vec(&state) {
            digest.eat(&j);
        }
        for t in &tables {
            if let Ok(j) = serde_json::to_vec(t) {
                digest.eat(&j);
            }
        }
        let repeated = self
            .checker
            .repeated
            .iter()
            .map(|(t, a, b)| format!("task {t} completed by {a} and again by {b}"))
            .collect();
        Report {
            seed: self.cfg.seed,
            scenario: self.cfg.scenario.name.clone(),
            agents: self.slots.len(),
            sim_s: self.now.as_duration().as_secs_f64(),
            faults: format_schedule(&self.applied),
            missions,
            refused: self.refused.clone(),
            stranded,
            record: self.checker.record.clone(),
            repeated_completions: repeated,
            tables_diverging: diverging,
            table_differences: differences.into_iter().map(|(_, d)| d).collect(),
            tables_compared: tables.len(),
            net: self.net.stats.clone(),
            gate_decisions: self
                .slots
                .iter()
                .filter_map(|s| s.core.as_ref())
                .map(|c| c.guard().decisions())
                .sum(),
            table_pulls: self
                .slots
                .iter()
                .filter_map(|s| s.core.as_ref())
                .map(|c| c.entropy_pulls())
                .sum(),
            digest: format!("{:016x}", digest.0),
        }
    }
}

fn describe(m: &Msg) -> String {
    match m {
        Msg::Agent(Inbound::Bid(b)) => format!(
            "bid {} busy={} ready={} costs={}",
            b.agent,
            b.busy,
            b.ready.len(),
            b.costs.len()
        ),
        Msg::Agent(Inbound::Proposal(p)) => format!(
            "proposal {} ({} assignments)",
            p.ballot,
            p.assignments.len()
        ),
        Msg::Agent(Inbound::Vote(v)) => {
            format!("vote {} by {} accept={}", v.ballot, v.voter, v.accept)
        }
        Msg::Agent(Inbound::Commit(c)) | Msg::Commit(c) => {
            let a: Vec<String> = c
                .assignments
                .iter()
                .map(|a| format!("{}→{}", a.task, a.agent))
                .collect();
            format!("commit {} [{}]", c.ballot, a.join(", "))
        }
        Msg::Agent(Inbound::Done(d)) | Msg::Done(d) => {
            format!(
                "done {} by {} ok={} {}",
                d.task, d.agent, d.success, d.detail
            )
        }
        Msg::Agent(Inbound::Alive(id, up)) => format!("alive {id} {up}"),
        Msg::Agent(Inbound::Tasks(t)) => format!("announce {} tasks", t.tasks.len()),
        Msg::Agent(Inbound::Cancel(c)) => format!("cancel {} tasks: {}", c.tasks.len(), c.reason),
        other => other.kind().to_string(),
    }
}
