//! The allocation protocol on `alloc/**`, agent states on `agents/<id>/state`
//! and the fleet e-stop on `estop`. The protocol itself (who sends what,
//! when, and why it is safe) is described in `docs/consensus.md`.

use crate::codec::{Check, Message};
use crate::geometry::Pose2;
use crate::ids::{MissionId, ObjectId, RobotId, TaskId};
use crate::{ProtocolError, PROTOCOL_VERSION};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Most tasks one message may carry.
pub const MAX_TASKS: usize = 1024;

/// A robot's role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    Leader,
    Coordinator,
    Worker,
    Scout,
    Specialist,
}

impl Role {
    /// Vote weight of the role (BRIEF.md: leader 2.0, coordinator 1.5, others 1.0).
    pub fn weight(self) -> f64 {
        match self {
            Role::Leader => 2.0,
            Role::Coordinator => 1.5,
            Role::Worker | Role::Scout | Role::Specialist => 1.0,
        }
    }
}

impl fmt::Display for Role {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Role::Leader => "leader",
            Role::Coordinator => "coordinator",
            Role::Worker => "worker",
            Role::Scout => "scout",
            Role::Specialist => "specialist",
        };
        f.write_str(s)
    }
}

/// A capability a task can require (BRIEF.md's vocabulary).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Capability {
    MissionPlanning,
    ResourceAllocation,
    ConflictResolution,
    PerformanceMonitoring,
    StrategicDecisionMaking,
    TaskScheduling,
    CommunicationHub,
    LoadBalancing,
    StatusAggregation,
    WorkflowOptimization,
    ObjectManipulation,
    Mobility,
    TaskExecution,
    StatusReporting,
    AdaptiveBehavior,
    EnvironmentMapping,
    Pathfinding,
    AnomalyDetection,
    PerimeterMonitoring,
    Reconnaissance,
    PrecisionManipulation,
    QualityAssessment,
    TechnicalAnalysis,
    SpecializedTools,
    ComplexProblemSolving,
}

impl fmt::Display for Capability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = serde_json::to_string(self).unwrap_or_default();
        f.write_str(s.trim_matches('"'))
    }
}

/// What a task does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    Navigate,
    LookFor,
    PickUp,
    Place,
    Open,
    Close,
    Inspect,
    Charge,
    Return,
}

/// One task of a mission's DAG.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    pub id: TaskId,
    #[serde(default)]
    pub mission: Option<MissionId>,
    pub action: Action,
    /// A location name, object id or door id, depending on `action`.
    #[serde(default)]
    pub target: Option<String>,
    /// Where to put an object (`place`), or the last waypoint.
    #[serde(default)]
    pub destination: Option<String>,
    /// Capability the executor must have.
    pub capability: Capability,
    /// 1 (lowest) to 10 (highest).
    pub priority: u8,
    /// Tasks that must complete before this one may start.
    #[serde(default)]
    pub deps: Vec<TaskId>,
    /// Tasks that must run on the same robot as this one's dependency
    /// (e.g. `place` after `pick_up`): the executor of `deps[0]`.
    #[serde(default)]
    pub same_robot_as_dep: bool,
    /// Limits the mission's verdict puts on its robots while they execute
    /// this task ("carefully", people about: docs/constitution.md); the
    /// executing agent holds them on every command.
    #[serde(default, skip_serializing_if = "TaskLimits::is_none")]
    pub limits: TaskLimits,
}

/// Limits a modified mission's tasks carry to their executors: each is
/// a cap on top of the fleet's own (the safety gate keeps its rules; a cap
/// can only make a robot slower, further from people, gentler).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskLimits {
    /// Drive no faster than this (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_mps: Option<f32>,
    /// Keep at least this far from every person (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keep_distance_m: Option<f32>,
    /// Apply no more than this force (N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_force_n: Option<f32>,
}

impl TaskLimits {
    /// No limit set.
    pub fn is_none(&self) -> bool {
        *self == TaskLimits::default()
    }

    /// The limits of a verdict's modifications (the tightest of each kind).
    pub fn of(mods: &[crate::verdict::Modification]) -> TaskLimits {
        use crate::verdict::Modification as M;
        let tighter = |a: Option<f32>, b: f64, lower: bool| {
            let b = b as f32;
            Some(match a {
                Some(a) if lower => a.min(b),
                Some(a) => a.max(b),
                None => b,
            })
        };
        let mut l = TaskLimits::default();
        for m in mods {
            match m {
                M::SpeedCap { mps } => l.max_speed_mps = tighter(l.max_speed_mps, *mps, true),
                M::KeepDistance { metres } => {
                    l.keep_distance_m = tighter(l.keep_distance_m, *metres, false)
                }
                M::ForceCap { newtons } => l.max_force_n = tighter(l.max_force_n, *newtons, true),
                M::DropSteps { .. } | M::RunOnce | M::Disclose => {}
            }
        }
        l
    }

    pub(crate) fn check(&self, c: &Check, field: &str) -> Result<(), ProtocolError> {
        if let Some(v) = self.max_speed_mps {
            c.range(&format!("{field}.max_speed_mps"), v.into(), 0.01, 10.0)?;
        }
        if let Some(v) = self.keep_distance_m {
            c.range(&format!("{field}.keep_distance_m"), v.into(), 0.0, 20.0)?;
        }
        if let Some(v) = self.max_force_n {
            c.range(&format!("{field}.max_force_n"), v.into(), 0.1, 1000.0)?;
        }
        Ok(())
    }
}

impl TaskSpec {
    pub(crate) fn check(&self, c: &Check, field: &str) -> Result<(), ProtocolError> {
        self.limits.check(c, &format!("{field}.limits"))?;
        c.range(
            &format!("{field}.priority"),
            self.priority.into(),
            1.0,
            10.0,
        )?;
        if self.deps.len() > 64 {
            return Err(c.invalid(format!("{field}.deps has more than 64 entries")));
        }
        if self.deps.contains(&self.id) {
            return Err(c.invalid(format!("{field} depends on itself")));
        }
        for s in [&self.target, &self.destination].into_iter().flatten() {
            if s.len() > 128 {
                return Err(c.invalid(format!("{field} has a target over 128 characters")));
            }
        }
        Ok(())
    }
}

/// New tasks for the fleet, on `alloc/tasks` (from the gateway or a test).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskAnnounce {
    pub v: u32,
    pub tasks: Vec<TaskSpec>,
    /// Tasks of unfinished missions already done, with who did them (the
    /// gateway's catch-up): a fleet restarted whole learns them, so the
    /// open tasks that depend on them are ready and a carry step goes to
    /// the robot that holds the object. Every entry is `done`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub done: Vec<TaskEntry>,
}

impl Message for TaskAnnounce {
    const KIND: &'static str = "TaskAnnounce";
    const MAX_BYTES: usize = 1024 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        if self.tasks.len() > MAX_TASKS {
            return Err(c.invalid(format!("{} tasks, over {MAX_TASKS}", self.tasks.len())));
        }
        for (i, t) in self.tasks.iter().enumerate() {
            t.check(&c, &format!("tasks[{i}]"))?;
        }
        if self.done.len() > MAX_TASKS {
            return Err(c.invalid(format!("{} done tasks, over {MAX_TASKS}", self.done.len())));
        }
        for (i, e) in self.done.iter().enumerate() {
            e.spec.check(&c, &format!("done[{i}].spec"))?;
            if !matches!(e.state, TaskState::Done { .. }) {
                return Err(c.invalid(format!("done[{i}] is not done")));
            }
        }
        Ok(())
    }
}

/// A proposal number: higher rounds win, ties broken by proposer id.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ballot {
    pub round: u64,
    pub proposer: RobotId,
}

impl fmt::Display for Ballot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.round, self.proposer)
    }
}

/// One agent's costs for the ready tasks it can do, on `alloc/bids/<id>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bid {
    pub v: u32,
    pub agent: RobotId,
    /// The agent's incarnation (random per process start).
    pub epoch: u64,
    /// The ready tasks this bid was made for (sorted).
    pub ready: Vec<TaskId>,
    /// True when the agent cannot take a task now (executing, charging,
    /// low battery, e-stopped); `costs` is then empty.
    pub busy: bool,
    /// `(task, cost in seconds)`; ready tasks the agent cannot do are absent.
    pub costs: Vec<(TaskId, f64)>,
    /// The object the agent's robot carries for an open task (between a
    /// pick-up and its place): it bids on the next steps of its carry
    /// only, since a robot sent on another pick-up would put the object
    /// down on the way. A task it left out is no sign that nobody can do
    /// it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holding: Option<ObjectId>,
}

impl Message for Bid {
    const KIND: &'static str = "Bid";
    const MAX_BYTES: usize = 256 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        if self.costs.len() > MAX_TASKS || self.ready.len() > MAX_TASKS {
            return Err(c.invalid("too many tasks"));
        }
        for (i, (_, cost)) in self.costs.iter().enumerate() {
            c.range(&format!("costs[{i}]"), *cost, 0.0, 1e9)?;
        }
        Ok(())
    }
}

/// A task given to an agent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Assignment {
    pub task: TaskId,
    pub agent: RobotId,
    pub cost: f64,
}

/// A task nobody live can do, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Unassignable {
    pub task: TaskId,
    pub reason: String,
}

/// A proposed allocation of ready tasks, on `alloc/proposal`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Proposal {
    pub v: u32,
    pub ballot: Ballot,
    /// The specs of the tasks involved, so an agent that missed an
    /// announce still learns them.
    pub tasks: Vec<TaskSpec>,
    pub assignments: Vec<Assignment>,
    pub unassignable: Vec<Unassignable>,
    /// Live members the proposer counted (their weight is the denominator).
    pub members: Vec<RobotId>,
}

fn check_assignments(c: &Check, a: &[Assignment]) -> Result<(), ProtocolError> {
    if a.len() > MAX_TASKS {
        return Err(c.invalid("too many assignments"));
    }
    for (i, x) in a.iter().enumerate() {
        c.range(&format!("assignments[{i}].cost"), x.cost, 0.0, 1e9)?;
    }
    Ok(())
}

impl Message for Proposal {
    const KIND: &'static str = "Proposal";
    const MAX_BYTES: usize = 256 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        for (i, t) in self.tasks.iter().enumerate() {
            t.check(&c, &format!("tasks[{i}]"))?;
        }
        check_assignments(&c, &self.assignments)
    }
}

/// An agent's vote on a proposal, on `alloc/votes/<id>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vote {
    pub v: u32,
    pub ballot: Ballot,
    pub voter: RobotId,
    pub accept: bool,
    /// Why not, in words, when rejecting.
    pub reason: Option<String>,
    /// The assignments this voter objects to (the proposer drops them).
    pub rejected_tasks: Vec<TaskId>,
    /// On a rejection for an older ballot: the higher ballot this voter
    /// promised, so the proposer's next round goes above it (a proposer
    /// that missed the proposal it lost to would otherwise retry the same
    /// round forever).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub promised: Option<Ballot>,
}

impl Message for Vote {
    const KIND: &'static str = "Vote";
    const MAX_BYTES: usize = 64 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        Ok(())
    }
}

/// A committed allocation, on `alloc/commit`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Commit {
    pub v: u32,
    pub ballot: Ballot,
    /// The specs of the tasks involved (see [`Proposal::tasks`]).
    pub tasks: Vec<TaskSpec>,
    pub assignments: Vec<Assignment>,
    pub unassignable: Vec<Unassignable>,
    /// Weight that accepted, and the weights it was measured against.
    pub accepted_weight: f64,
    pub live_weight: f64,
    pub fleet_weight: f64,
}

impl Message for Commit {
    const KIND: &'static str = "Commit";
    const MAX_BYTES: usize = 256 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        for (i, t) in self.tasks.iter().enumerate() {
            t.check(&c, &format!("tasks[{i}]"))?;
        }
        check_assignments(&c, &self.assignments)?;
        c.range("accepted_weight", self.accepted_weight, 0.0, 1e6)?;
        c.range("live_weight", self.live_weight, 0.0, 1e6)?;
        c.range("fleet_weight", self.fleet_weight, 0.0, 1e6)
    }
}

/// A task finished (or failed) on its executor, on `alloc/done`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskDone {
    pub v: u32,
    pub task: TaskId,
    pub agent: RobotId,
    pub ballot: Ballot,
    pub success: bool,
    pub detail: String,
    /// The executor gives the task back undone — it cannot act (a latched
    /// protective stop, an empty battery) or its attempt failed in a way
    /// another robot may not (`detail` says why): the fleet proposes it
    /// again, to another agent; the gateway counts the attempts.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub handed_back: bool,
}

impl Message for TaskDone {
    const KIND: &'static str = "TaskDone";
    const MAX_BYTES: usize = 16 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        Ok(())
    }
}

/// Where a task stands in an agent's copy of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "state")]
pub enum TaskState {
    /// Waiting for dependencies or an allocation.
    Pending,
    /// Nobody live can do it now (`reason`), as decided by the commit
    /// under `ballot`. Ready again: re-proposed when members or the world
    /// change, and a commit under a newer ballot takes it.
    Unassignable {
        reason: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        ballot: Option<Ballot>,
    },
    /// Committed to `agent` under `ballot`.
    Assigned {
        agent: RobotId,
        ballot: Ballot,
    },
    /// Given back undone by `agent`, who held it under `ballot` (`reason`
    /// says why): ready to be proposed again, to another agent. A commit
    /// under a newer ballot takes it; an assignment under `ballot` or an
    /// older one does not come back in a merge.
    Returned {
        agent: RobotId,
        ballot: Ballot,
        reason: String,
    },
    Done {
        agent: RobotId,
    },
    Failed {
        agent: RobotId,
        reason: String,
    },
    /// Cancelled (its mission was): nobody takes it.
    Cancelled {
        reason: String,
    },
}

/// One row of the task table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskEntry {
    pub spec: TaskSpec,
    pub state: TaskState,
    /// Highest ballot this agent has accepted for the task.
    pub promised: Option<Ballot>,
}

/// An agent's copy of the task table, answered on `alloc/table/<id>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskTable {
    pub v: u32,
    pub agent: RobotId,
    pub highest_round: u64,
    pub tasks: Vec<TaskEntry>,
}

impl Message for TaskTable {
    const KIND: &'static str = "TaskTable";
    const MAX_BYTES: usize = 4 * 1024 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        for (i, t) in self.tasks.iter().enumerate() {
            t.spec.check(&c, &format!("tasks[{i}].spec"))?;
        }
        Ok(())
    }
}

/// What an agent is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AgentStatus {
    Idle,
    Executing,
    /// Battery below the reserve: finishing nothing new, going to charge.
    LowBattery,
    Charging,
    /// Cannot see a quorum: holding still, committing nothing.
    NoQuorum,
    EStopped,
}

/// An agent's state, on `agents/<id>/state` (≥ 5 Hz).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentState {
    pub v: u32,
    pub id: RobotId,
    pub role: Role,
    pub epoch: u64,
    pub seq: u64,
    pub pose: Pose2,
    pub battery: f32,
    pub status: AgentStatus,
    pub current_task: Option<TaskId>,
    pub ballot: Option<Ballot>,
    /// True while this agent sees a quorum.
    pub quorum: bool,
    /// Live members this agent counts, itself included.
    pub live: Vec<RobotId>,
    /// The proposer this agent believes in.
    pub proposer: Option<RobotId>,
    pub tasks_done: u64,
    /// Where this agent's robot is heading, for the fleet's traffic step
    /// (docs/traffic.md); absent when it publishes none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traffic: Option<TrafficIntent>,
    /// Set while this agent holds its task's object but cannot act: the
    /// gateway shows the mission as blocked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocked: Option<AgentBlocked>,
    /// The digest of this agent's task table (anti-entropy: a peer whose
    /// digest stays different pulls this agent's table, docs/consensus.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table_digest: Option<u64>,
}

/// An agent that cannot act while it holds its task's object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentBlocked {
    pub task: TaskId,
    pub why: String,
    /// The operator command that unblocks it.
    pub unblock: String,
}

/// An agent's traffic intent, read by every agent's traffic step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrafficIntent {
    /// The point the robot is driving to (world frame, m).
    pub goal: [f32; 2],
    /// World sim time the goal was set (s): older goals go first.
    pub since: f64,
    /// True when the goal is a parking spot (an idle robot): lowest
    /// priority, pushed aside by any robot at work.
    #[serde(default)]
    pub parking: bool,
    /// True when the robot must not be pushed (at work on the spot,
    /// latched, stopped): others go round it.
    #[serde(default)]
    pub pinned: bool,
}

impl Message for AgentState {
    const KIND: &'static str = "AgentState";
    const MAX_BYTES: usize = 64 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        self.pose.check(&c, "pose")?;
        if let Some(t) = &self.traffic {
            for (i, g) in t.goal.iter().enumerate() {
                let m = crate::geometry::MAX_COORD_M;
                c.range(&format!("traffic.goal[{i}]"), (*g).into(), -m, m)?;
            }
            c.range("traffic.since", t.since, 0.0, 1e9)?;
        }
        if let Some(b) = &self.blocked {
            crate::mission::check_block_text(&c, &b.why, &b.unblock)?;
        }
        c.range("battery", self.battery.into(), 0.0, 1.0)
    }
}

/// Fleet-wide emergency stop on `estop`: engaged until a put with
/// `engaged: false`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EStop {
    pub v: u32,
    pub engaged: bool,
    pub by: String,
}

impl EStop {
    /// An e-stop (or release) message.
    pub fn new(engaged: bool, by: impl Into<String>) -> Self {
        Self {
            v: PROTOCOL_VERSION,
            engaged,
            by: by.into(),
        }
    }
}

impl Message for EStop {
    const KIND: &'static str = "EStop";
    const MAX_BYTES: usize = 4 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        Ok(())
    }
}
