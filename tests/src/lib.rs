//! Helpers for Flotilla's multi-process tests: find the built binaries,
//! start them on free loopback ports, wait for conditions under deadlines,
//! and clean up (every child is killed when its guard drops).
//!
//! The binaries are those of the workspace build in the same profile as the
//! test (`cargo test --release --workspace` builds them all).

pub mod compose;
pub mod record;
pub mod safety_suite;

use anyhow::{bail, Context, Result};
use flotilla_net::CommonArgs;
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Path of workspace binary `name`, next to the running test executable.
pub fn bin(name: &str) -> Result<PathBuf> {
    let exe = std::env::current_exe()?;
    // target/<profile>/deps/<test> → target/<profile>/<name>; a binary of
    // this crate (the bench) lives in target/<profile>/ itself.
    let mut dir = exe.parent().context("executable has no directory")?;
    if dir.file_name().is_some_and(|n| n == "deps") {
        dir = dir.parent().context("test executable has no target dir")?;
    }
    let path = dir.join(name);
    if !path.exists() {
        bail!(
            "binary {} not built; run `cargo build --release --workspace` (or the README's test command)",
            path.display()
        );
    }
    Ok(path)
}

/// One multi-process test at a time: the fleet tests share one test
/// binary (`tests/tests/fleet`), and libtest runs two tests at once on this
/// machine's two cores. Each fleet test holds this guard for its whole run,
/// so that its timing figures (failover, stop times) are measured on a
/// machine with no second fleet beside it. An async lock, since the guard
/// is held across awaits.
pub async fn alone() -> tokio::sync::MutexGuard<'static, ()> {
    static ONE: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());
    ONE.lock().await
}

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(PathBuf::from)
        .unwrap_or_default()
}

/// A shipped scenario file.
pub fn scenario(name: &str) -> PathBuf {
    workspace_root().join("sim-world/scenarios").join(name)
}

/// A free TCP port on 127.0.0.1 (bound and released; the caller retries if
/// someone takes it in between).
pub fn free_port() -> Result<u16> {
    let l = std::net::TcpListener::bind("127.0.0.1:0")?;
    Ok(l.local_addr()?.port())
}

/// A unique fleet name, so concurrent tests never hear each other.
pub fn unique_fleet(tag: &str) -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    format!("{tag}-{}-{nanos}", std::process::id())
}

/// A child process that is killed when dropped.
pub struct Proc {
    pub name: String,
    child: Child,
    pub log: PathBuf,
    lines: mpsc::Receiver<String>,
}

impl Proc {
    /// Starts `bin` with `args`; stdout lines are collected, stderr goes to a
    /// log file under `target/test-logs/`.
    pub fn spawn(name: &str, bin: &std::path::Path, args: &[String]) -> Result<Proc> {
        let logs = workspace_root().join("target/test-logs");
        std::fs::create_dir_all(&logs)?;
        let log = logs.join(format!("{name}-{}.log", unique_fleet("p")));
        let stderr = std::fs::File::create(&log)?;
        let mut cmd = Command::new(bin);
        // The harness waits for flotilla_net's "zenoh session open" line:
        // keep it whatever RUST_LOG the tests run with.
        if let Ok(filter) = std::env::var("RUST_LOG") {
            cmd.env("RUST_LOG", format!("{filter},flotilla_net=info"));
        }
        let mut child = cmd
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(stderr)
            .spawn()
            .with_context(|| format!("starting {}", bin.display()))?;
        let stdout = child.stdout.take().context("no stdout")?;
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(|l| l.ok()) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        println!(
            "--- started {name} (pid {}), log {}",
            child.id(),
            log.display()
        );
        Ok(Proc {
            name: name.to_string(),
            child,
            log,
            lines: rx,
        })
    }

    /// Waits for a stdout line containing `needle`.
    pub fn wait_line(&mut self, needle: &str, timeout: Duration) -> Result<String> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                bail!(
                    "{}: no line with {needle:?} within {timeout:?}; log: {}",
                    self.name,
                    self.tail_log()
                );
            }
            match self.lines.recv_timeout(left) {
                Ok(line) if line.contains(needle) => return Ok(line),
                Ok(_) => {}
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    bail!(
                        "{} closed stdout (exited?); log: {}",
                        self.name,
                        self.tail_log()
                    )
                }
            }
        }
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// True while the process runs.
    pub fn running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// Sends `signal` (e.g. "TERM", "KILL", "STOP", "CONT").
    pub fn signal(&self, signal: &str) -> Result<()> {
        let ok = Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(self.child.id().to_string())
            .status()?
            .success();
        if !ok {
            bail!("kill -{signal} {} failed", self.child.id());
        }
        Ok(())
    }

    /// Waits for the process to exit; returns its exit code.
    pub fn wait_exit(&mut self, timeout: Duration) -> Result<Option<i32>> {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if let Some(status) = self.child.try_wait()? {
                return Ok(status.code());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        bail!("{} did not exit within {timeout:?}", self.name)
    }

    /// The last lines of the log, for failure messages.
    pub fn tail_log(&self) -> String {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(30)..].join("\n")
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A running `sim-world` and the endpoint it listens on.
pub struct SimWorld {
    pub proc: Proc,
    pub endpoint: String,
    pub fleet: String,
}

/// Starts `sim-world` on a free loopback port with `scenario` and extra
/// flags; returns once it has printed its ready line.
pub fn start_sim_world(scenario_file: &str, fleet: &str, extra: &[&str]) -> Result<SimWorld> {
    let bin = bin("sim-world")?;
    let mut last_err = None;
    for _ in 0..3 {
        let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
        let mut args: Vec<String> = vec![
            "--scenario".into(),
            scenario(scenario_file).display().to_string(),
            "--fleet".into(),
            fleet.into(),
            "--listen".into(),
            endpoint.clone(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        let mut proc = Proc::spawn("sim-world", &bin, &args)?;
        match proc.wait_line("\"ready\"", Duration::from_secs(20)) {
            Ok(_) => {
                return Ok(SimWorld {
                    proc,
                    endpoint,
                    fleet: fleet.to_string(),
                })
            }
            Err(e) => last_err = Some(e),
        }
    }
    Err(last_err.unwrap_or_else(|| anyhow::anyhow!("sim-world did not start")))
}

/// A Zenoh peer session connected to `endpoint` (no scouting).
pub async fn session(endpoint: &str, fleet: &str) -> Result<zenoh::Session> {
    let args = CommonArgs {
        fleet: fleet.to_string(),
        connect: vec![endpoint.to_string()],
        ..CommonArgs::default()
    };
    Ok(flotilla_net::open(&args).await?)
}

/// A Zenoh peer session connected to `endpoint` that authenticates as
/// `user` with the password in `password_file` (a router that demands
/// one: the compose fleet's, the security tests').
pub async fn session_as(
    endpoint: &str,
    fleet: &str,
    user: &str,
    password_file: &std::path::Path,
) -> Result<zenoh::Session> {
    let args = CommonArgs {
        fleet: fleet.to_string(),
        connect: vec![endpoint.to_string()],
        zenoh_user: Some(user.to_string()),
        zenoh_password_file: Some(password_file.to_path_buf()),
        ..CommonArgs::default()
    };
    Ok(flotilla_net::open(&args).await?)
}

/// Polls `f` every 10 ms until it returns `Some`, or fails after `timeout`
/// saying `what` was awaited.
pub async fn wait_for<T>(what: &str, timeout: Duration, f: impl FnMut() -> Option<T>) -> Result<T> {
    match poll_until(timeout, Duration::from_millis(10), f).await {
        Some(v) => Ok(v),
        None => bail!("timed out after {timeout:?} waiting for {what}"),
    }
}

/// Calls `f` every `every` until it returns `Some` (that value), or
/// `None` once `timeout` has passed.
pub async fn poll_until<T>(
    timeout: Duration,
    every: Duration,
    mut f: impl FnMut() -> Option<T>,
) -> Option<T> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(v) = f() {
            return Some(v);
        }
        if Instant::now() >= deadline {
            return None;
        }
        tokio::time::sleep(every).await;
    }
}

/// Sends a query and returns the payload of the first OK reply, retrying
/// (a queryable that just appeared may answer nothing) until `timeout`.
pub async fn query(session: &zenoh::Session, key: &str, timeout: Duration) -> Result<Vec<u8>> {
    let deadline = Instant::now() + timeout;
    loop {
        let replies = session
            .get(key)
            .timeout(Duration::from_secs(2))
            .await
            .map_err(|e| anyhow::anyhow!("get {key}: {e}"))?;
        if let Ok(reply) = replies.recv_async().await {
            match reply.result() {
                Ok(sample) => return Ok(sample.payload().to_bytes().to_vec()),
                Err(err) => bail!(
                    "{key} answered with an error: {}",
                    String::from_utf8_lossy(&err.payload().to_bytes())
                ),
            }
        }
        if Instant::now() >= deadline {
            bail!("no reply on {key} within {timeout:?}");
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// The eight agents of the default fleet file: (id, role).
pub const FLEET: [(&str, &str); 8] = [
    ("leader-1", "leader"),
    ("coordinator-1", "coordinator"),
    ("worker-1", "worker"),
    ("worker-2", "worker"),
    ("worker-3", "worker"),
    ("worker-4", "worker"),
    ("scout-1", "scout"),
    ("specialist-1", "specialist"),
];

/// A running world and its agents.
pub struct Fleet {
    pub sim: SimWorld,
    pub agents: std::collections::BTreeMap<String, Proc>,
    /// Each agent's listen endpoint (agents started by `start_agent`).
    pub listen: std::collections::BTreeMap<String, String>,
}

impl Fleet {
    /// Starts `sim-world` with `scenario` and the eight agents.
    pub fn start(scenario_file: &str, fleet: &str) -> Result<Fleet> {
        let sim = start_sim_world(scenario_file, fleet, &[])?;
        Self::start_some(sim, FLEET.iter().map(|(id, _)| *id))
    }

    /// Starts the agents `ids` with their default flags around `sim`.
    pub fn start_some<'a>(sim: SimWorld, ids: impl IntoIterator<Item = &'a str>) -> Result<Fleet> {
        let mut f = Fleet {
            sim,
            agents: Default::default(),
            listen: Default::default(),
        };
        for id in ids {
            f.start_agent(id)?;
        }
        Ok(f)
    }

    /// Starts (or restarts) agent `id`, connected to sim-world and
    /// listening on a free loopback port (recorded in `listen`).
    /// The free port can be taken by another process before the agent
    /// binds it: the agent is awaited until its Zenoh session is open, and
    /// started again on another port if it exited instead.
    pub fn start_agent(&mut self, id: &str) -> Result<()> {
        let mut last = None;
        for _ in 0..3 {
            let listen = format!("tcp/127.0.0.1:{}", free_port()?);
            let args = vec![
                "--connect".into(),
                self.sim.endpoint.clone(),
                "--listen".into(),
                listen.clone(),
            ];
            self.start_agent_with(id, args)?;
            match self.wait_session_open(id, Duration::from_secs(20)) {
                Ok(()) => {
                    self.listen.insert(id.to_string(), listen);
                    return Ok(());
                }
                Err(e) => {
                    println!("--- {id} did not come up ({e}); retrying on another port");
                    self.agents.remove(id);
                    last = Some(e);
                }
            }
        }
        Err(last.unwrap_or_else(|| anyhow::anyhow!("{id} did not start")))
    }

    /// Waits until agent `id`'s log says its Zenoh session is open; fails
    /// if it exits first or `timeout` passes.
    fn wait_session_open(&mut self, id: &str, timeout: Duration) -> Result<()> {
        let deadline = Instant::now() + timeout;
        loop {
            let p = self.agents.get_mut(id).context("agent not started")?;
            let log = std::fs::read_to_string(&p.log).unwrap_or_default();
            if log.contains("zenoh session open") {
                return Ok(());
            }
            if !p.running() {
                bail!("{id} exited: {}", p.tail_log());
            }
            if Instant::now() >= deadline {
                bail!("{id}: no Zenoh session within {timeout:?}");
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Starts agent `id` with `net_args` (its Zenoh flags) instead of the
    /// defaults; `--id`, `--role` and `--fleet` are added here.
    pub fn start_agent_with(&mut self, id: &str, net_args: Vec<String>) -> Result<()> {
        let role = FLEET
            .iter()
            .find(|(i, _)| *i == id)
            .map(|(_, r)| *r)
            .context("unknown agent")?;
        let bin = bin("agent")?;
        let mut args: Vec<String> = vec![
            "--id".into(),
            id.into(),
            "--role".into(),
            role.into(),
            "--fleet".into(),
            self.sim.fleet.clone(),
        ];
        args.extend(net_args);
        let p = Proc::spawn(id, &bin, &args)?;
        self.agents.insert(id.to_string(), p);
        Ok(())
    }

    /// Sends `signal` (`STOP`, `CONT`, …) to agent `id`.
    pub fn signal(&self, id: &str, signal: &str) -> Result<()> {
        self.agents
            .get(id)
            .with_context(|| format!("{id} is not running"))?
            .signal(signal)
    }

    /// kill -9 agent `id`.
    pub fn kill(&mut self, id: &str) -> Result<()> {
        println!("--- kill -9 {id}");
        let mut p = self.agents.remove(id).context("no such running agent")?;
        p.signal("KILL")?;
        p.wait_exit(Duration::from_secs(5))?;
        Ok(())
    }
}

/// What a test sees of the fleet: agent states, bids, commits, completions,
/// and a running check that no task is ever claimed by two live agents.
pub mod observer {
    use flotilla_protocol::alloc::{AgentState, Ballot, Bid, Commit, TaskDone};
    use flotilla_protocol::decode;
    use flotilla_protocol::ids::{RobotId, TaskId};
    use flotilla_protocol::keys::{FleetKeys, Key};
    use flotilla_protocol::world::WorldState;
    use std::collections::{BTreeMap, BTreeSet};
    use std::fmt;
    use std::sync::{Arc, Mutex};
    use std::time::Instant;

    /// How long after the observer first saw a newer ballot for a task an
    /// agent still claiming it under an older one counts as not fenced:
    /// the old executor hears the same commit at about the same moment,
    /// drops the task on its next control tick (20 ms) and says so in its
    /// next state (100 ms), which then has to cross the router. The
    /// container suite's partition scenario failed once on that race (a
    /// task handed over between two live agents, the new one's first
    /// state a few ms ahead of the old one's last).
    pub const FENCE_GRACE_MS: u128 = 300;

    /// What an agent last said it executes.
    #[derive(Debug, Clone)]
    pub struct Claim {
        pub task: TaskId,
        pub ballot: Ballot,
        pub at: Instant,
    }

    /// Two live agents claiming one task: `agent` under `ballot` while
    /// `other`'s claim under `other_ballot` was fresh.
    #[derive(Debug, Clone)]
    pub struct DoubleClaim {
        pub at: Instant,
        pub task: TaskId,
        pub agent: RobotId,
        pub ballot: Ballot,
        pub other: RobotId,
        pub other_ballot: Ballot,
        /// How long the newer of the two ballots had been seen (ms).
        pub newer_seen_ms: u128,
    }

    impl fmt::Display for DoubleClaim {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(
                f,
                "{} (ballot {}) and {} (ballot {}) both claimed task {}, the newer ballot seen {} ms before",
                self.agent, self.ballot, self.other, self.other_ballot, self.task, self.newer_seen_ms
            )
        }
    }

    /// Everything recorded.
    #[derive(Default)]
    pub struct Seen {
        pub states: BTreeMap<RobotId, AgentState>,
        pub bids: BTreeMap<RobotId, Bid>,
        /// Every bid received, in order.
        /// When each arrived.
        pub bid_log: Vec<(Instant, Bid)>,
        pub commits: Vec<(Instant, Commit)>,
        pub dones: Vec<(Instant, TaskDone)>,
        pub world: Option<WorldState>,
        /// The task each live agent currently says it executes, under which
        /// ballot, and when it last said so. A claim older than three state
        /// periods (300 ms) does not count: the agent's control loop, which
        /// publishes its state, has stopped too (killed or frozen).
        pub claims: BTreeMap<RobotId, Claim>,
        /// When the observer first saw each (task, ballot): in a commit or
        /// in a claim. A claim under an older ballot than one seen longer
        /// than [`FENCE_GRACE_MS`] ago is an executor that was not fenced.
        pub ballots_seen: BTreeMap<(TaskId, Ballot), Instant>,
        /// (task, agent, ballot) the agent has finished or handed back (its
        /// `alloc/done`): a state of its queued before that Done and
        /// delivered after it is no claim.
        pub released: BTreeSet<(TaskId, RobotId, Ballot)>,
        /// Moments two live agents claimed the same task.
        pub double_claims: Vec<DoubleClaim>,
        /// When each agent's state was last heard.
        pub heard: BTreeMap<RobotId, Instant>,
        /// Every withdrawal of an agent's liveliness token (declared gone):
        /// when, who.
        pub gone: Vec<(Instant, RobotId)>,
        /// Agents whose token is withdrawn and not declared again: their
        /// claims do not count. A state of a killed incarnation can reach
        /// the observer after its token's withdrawal (declarations travel
        /// at a higher priority than data and may overtake a queued state).
        /// The likely cause of the container suite's one kill3 failure:
        /// worker-2's re-commit (82 ms after worker-1 was declared gone)
        /// counted as a double claim beside one worker-1 claim. A
        /// restarted, resumed or reconnected agent declares its token
        /// again first.
        pub absent: BTreeSet<RobotId>,
    }

    impl Seen {
        /// True when `id`'s state was heard within `within`.
        pub fn heard_within(&self, id: &RobotId, within: std::time::Duration) -> bool {
            self.heard.get(id).is_some_and(|t| t.elapsed() <= within)
        }

        /// True when `id`'s state was heard after `since`.
        pub fn heard_since(&self, id: &RobotId, since: Instant) -> bool {
            self.heard.get(id).is_some_and(|t| *t >= since)
        }

        fn claim(&mut self, id: &RobotId, task: Option<TaskId>, ballot: Option<Ballot>) {
            self.claim_at(id, task, ballot, Instant::now());
        }

        fn claim_at(
            &mut self,
            id: &RobotId,
            task: Option<TaskId>,
            ballot: Option<Ballot>,
            now: Instant,
        ) {
            if self.absent.contains(id) {
                return;
            }
            let (Some(t), Some(b)) = (task, ballot) else {
                self.claims.remove(id);
                return;
            };
            if self.released.contains(&(t, id.clone(), b.clone())) {
                self.claims.remove(id);
                return;
            }
            self.ballots_seen.entry((t, b.clone())).or_insert(now);
            let other = self.claims.iter().find(|(o, c)| {
                *o != id && c.task == t && now.duration_since(c.at).as_millis() <= 300
            });
            if let Some((other, c)) = other {
                // The same ballot twice is always wrong. Across ballots the
                // older claimant may not have heard the newer commit yet:
                // it is fenced when it does, within a state period or two.
                // It is a double claim once the newer ballot was seen
                // longer than the grace ago.
                let (older, newer) = if c.ballot < b {
                    (&c.ballot, &b)
                } else {
                    (&b, &c.ballot)
                };
                let newer_for = self
                    .ballots_seen
                    .get(&(t, newer.clone()))
                    .map_or(0, |at| now.duration_since(*at).as_millis());
                if older == newer || newer_for > FENCE_GRACE_MS {
                    self.double_claims.push(DoubleClaim {
                        at: now,
                        task: t,
                        agent: id.clone(),
                        ballot: b.clone(),
                        other: other.clone(),
                        other_ballot: c.ballot.clone(),
                        newer_seen_ms: newer_for,
                    });
                }
            }
            self.claims.insert(
                id.clone(),
                Claim {
                    task: t,
                    ballot: b,
                    at: now,
                },
            );
        }

        /// A commit seen: when each of its (task, ballot) was first seen.
        fn committed(&mut self, c: &Commit, now: Instant) {
            for a in &c.assignments {
                self.ballots_seen
                    .entry((a.task, c.ballot.clone()))
                    .or_insert(now);
            }
        }

        /// A completion or hand-back seen: the agent let go of the task.
        fn released(&mut self, d: &TaskDone) {
            self.released
                .insert((d.task, d.agent.clone(), d.ballot.clone()));
            if self
                .claims
                .get(&d.agent)
                .is_some_and(|c| c.task == d.task && c.ballot == d.ballot)
            {
                self.claims.remove(&d.agent);
            }
        }

        /// The agent (and proposer) of the first commit after the first
        /// `after` commits that assigns `task`.
        pub fn committed_to(&self, task: TaskId, after: usize) -> Option<(String, String)> {
            self.commits.iter().skip(after).find_map(|(_, c)| {
                c.assignments
                    .iter()
                    .find(|a| a.task == task)
                    .map(|a| (a.agent.to_string(), c.ballot.proposer.to_string()))
            })
        }

        /// True when `agent` reported `task` completed successfully.
        pub fn done_by(&self, task: TaskId, agent: &str) -> bool {
            self.dones
                .iter()
                .any(|(_, d)| d.task == task && d.success && d.agent.as_str() == agent)
        }

        /// The cost matrix of the free agents' last bids for exactly the
        /// ready set `ready` (sorted ids, as the agents publish it): one row
        /// per free bidder, one column per task, `None` where it cannot.
        pub fn bid_costs(&self, ready: &[TaskId]) -> (Vec<Vec<Option<f64>>>, Vec<RobotId>) {
            self.bid_costs_before(ready, None)
        }

        /// As [`Seen::bid_costs`], counting only bids that arrived before
        /// `before` (e.g. the commit: what the proposer could have used).
        pub fn bid_costs_before(
            &self,
            ready: &[TaskId],
            before: Option<Instant>,
        ) -> (Vec<Vec<Option<f64>>>, Vec<RobotId>) {
            let mut last: BTreeMap<&RobotId, &Bid> = BTreeMap::new();
            for (at, b) in &self.bid_log {
                if b.ready == ready && before.is_none_or(|t| *at <= t) {
                    last.insert(&b.agent, b);
                }
            }
            let mut rows = Vec::new();
            let mut who = Vec::new();
            for (id, b) in last {
                if !b.busy {
                    let m: BTreeMap<TaskId, f64> = b.costs.iter().copied().collect();
                    rows.push(ready.iter().map(|t| m.get(t).copied()).collect());
                    who.push(id.clone());
                }
            }
            (rows, who)
        }

        /// True when `agent`'s state says it sees a quorum.
        pub fn quorum(&self, agent: &str) -> bool {
            self.states
                .iter()
                .any(|(id, s)| id.as_str() == agent && s.quorum)
        }
    }

    /// A subscription set; drop it to stop observing.
    pub struct Observer {
        pub seen: Arc<Mutex<Seen>>,
        _subs: Vec<zenoh::pubsub::Subscriber<()>>,
        _alive: zenoh::pubsub::Subscriber<()>,
    }

    fn err(e: impl std::fmt::Display) -> anyhow::Error {
        anyhow::anyhow!("{e}")
    }

    impl Observer {
        /// Starts observing fleet `keys` on `session`.
        pub async fn new(session: &zenoh::Session, keys: &FleetKeys) -> anyhow::Result<Observer> {
            let seen: Arc<Mutex<Seen>> = Arc::default();
            let mut subs = Vec::new();
            let s = seen.clone();
            subs.push(
                session
                    .declare_subscriber(keys.all_agent_states())
                    .callback(move |x| {
                        if let Ok(st) = decode::<AgentState>(&x.payload().to_bytes()) {
                            let mut g = s.lock().unwrap_or_else(|e| e.into_inner());
                            g.claim(&st.id, st.current_task, st.ballot.clone());
                            g.heard.insert(st.id.clone(), Instant::now());
                            g.states.insert(st.id.clone(), st);
                        }
                    })
                    .await
                    .map_err(err)?,
            );
            let s = seen.clone();
            subs.push(
                session
                    .declare_subscriber(keys.all_bids())
                    .callback(move |x| {
                        if let Ok(b) = decode::<Bid>(&x.payload().to_bytes()) {
                            let mut g = s.lock().unwrap_or_else(|e| e.into_inner());
                            g.bid_log.push((Instant::now(), b.clone()));
                            g.bids.insert(b.agent.clone(), b);
                        }
                    })
                    .await
                    .map_err(err)?,
            );
            let s = seen.clone();
            subs.push(
                session
                    .declare_subscriber(keys.key(&Key::AllocCommit))
                    .callback(move |x| {
                        if let Ok(c) = decode::<Commit>(&x.payload().to_bytes()) {
                            let mut g = s.lock().unwrap_or_else(|e| e.into_inner());
                            g.committed(&c, Instant::now());
                            g.commits.push((Instant::now(), c));
                        }
                    })
                    .await
                    .map_err(err)?,
            );
            let s = seen.clone();
            subs.push(
                session
                    .declare_subscriber(keys.key(&Key::AllocDone))
                    .callback(move |x| {
                        if let Ok(d) = decode::<TaskDone>(&x.payload().to_bytes()) {
                            let mut g = s.lock().unwrap_or_else(|e| e.into_inner());
                            g.released(&d);
                            g.dones.push((Instant::now(), d));
                        }
                    })
                    .await
                    .map_err(err)?,
            );
            let s = seen.clone();
            subs.push(
                session
                    .declare_subscriber(keys.key(&Key::WorldState))
                    .callback(move |x| {
                        if let Ok(w) = decode::<WorldState>(&x.payload().to_bytes()) {
                            s.lock().unwrap_or_else(|e| e.into_inner()).world = Some(w);
                        }
                    })
                    .await
                    .map_err(err)?,
            );
            let s = seen.clone();
            let k = keys.clone();
            let alive = session
                .liveliness()
                .declare_subscriber(keys.all_alive())
                .callback(move |x| {
                    if let Ok(Key::Alive(id)) = k.parse(x.key_expr().as_str()) {
                        let mut g = s.lock().unwrap_or_else(|e| e.into_inner());
                        if x.kind() == zenoh::sample::SampleKind::Delete {
                            g.claim(&id, None, None);
                            g.absent.insert(id.clone());
                            g.gone.push((Instant::now(), id));
                        } else {
                            g.absent.remove(&id);
                        }
                    }
                })
                .await
                .map_err(err)?;
            Ok(Observer {
                seen,
                _subs: subs,
                _alive: alive,
            })
        }

        /// Fails the test if two live agents ever claimed the same task.
        pub fn assert_no_double_claims(&self) {
            self.with(|seen| {
                assert!(
                    seen.double_claims.is_empty(),
                    "{} double claims, first: {}",
                    seen.double_claims.len(),
                    seen.double_claims
                        .first()
                        .map(|d| d.to_string())
                        .unwrap_or_default()
                )
            })
        }

        /// Runs `f` on what has been seen.
        pub fn with<T>(&self, f: impl FnOnce(&Seen) -> T) -> T {
            f(&self.seen.lock().unwrap_or_else(|e| e.into_inner()))
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use flotilla_protocol::alloc::Assignment;
        use std::time::Duration;

        fn r(id: &str) -> RobotId {
            RobotId::new(id).unwrap_or_else(|_| unreachable!())
        }

        fn b(round: u64) -> Ballot {
            Ballot {
                round,
                proposer: r("leader-1"),
            }
        }

        fn commit(task: TaskId, to: &str, ballot: Ballot) -> Commit {
            Commit {
                v: 1,
                ballot,
                tasks: vec![],
                assignments: vec![Assignment {
                    task,
                    agent: r(to),
                    cost: 1.0,
                }],
                unassignable: vec![],
                accepted_weight: 9.5,
                live_weight: 9.5,
                fleet_weight: 9.5,
            }
        }

        #[test]
        fn a_handover_is_no_double_claim_but_an_old_executor_not_fenced_is() {
            let t = TaskId::from_bits(7);
            let t0 = Instant::now();
            let ms = |n| t0 + Duration::from_millis(n);
            let mut s = Seen::default();
            s.claim_at(&r("specialist-1"), Some(t), Some(b(1)), ms(0));
            // The task moves under ballot 2; the new executor's first state
            // arrives before the old one's next.
            s.committed(&commit(t, "worker-3", b(2)), ms(40));
            s.claim_at(&r("worker-3"), Some(t), Some(b(2)), ms(90));
            assert!(s.double_claims.is_empty(), "a handover within the grace");
            // The old executor still claims it well after the grace.
            s.claim_at(&r("worker-3"), Some(t), Some(b(2)), ms(350));
            assert!(s.double_claims.is_empty(), "the old claim aged out");
            s.claim_at(&r("specialist-1"), Some(t), Some(b(1)), ms(400));
            s.claim_at(&r("worker-3"), Some(t), Some(b(2)), ms(450));
            assert_eq!(s.double_claims.len(), 2, "not fenced: both claims count");
            assert_eq!(s.double_claims[0].other, r("worker-3"));
        }

        #[test]
        fn one_ballot_claimed_by_two_is_always_a_double_claim() {
            let t = TaskId::from_bits(8);
            let t0 = Instant::now();
            let mut s = Seen::default();
            s.claim_at(&r("worker-1"), Some(t), Some(b(3)), t0);
            s.claim_at(&r("worker-2"), Some(t), Some(b(3)), t0);
            assert_eq!(s.double_claims.len(), 1);
            assert!(s.double_claims[0].to_string().contains("both claimed"));
        }

        #[test]
        fn a_state_queued_behind_its_own_done_is_no_claim() {
            let t = TaskId::from_bits(9);
            let t0 = Instant::now();
            let ms = |n| t0 + Duration::from_millis(n);
            let mut s = Seen::default();
            s.claim_at(&r("worker-1"), Some(t), Some(b(1)), ms(0));
            s.released(&TaskDone {
                v: 1,
                task: t,
                agent: r("worker-1"),
                ballot: b(1),
                success: false,
                detail: "cannot act".into(),
                handed_back: true,
            });
            assert!(s.claims.is_empty());
            s.claim_at(&r("worker-1"), Some(t), Some(b(1)), ms(20));
            s.committed(&commit(t, "worker-2", b(2)), ms(500));
            s.claim_at(&r("worker-2"), Some(t), Some(b(2)), ms(510));
            assert!(s.double_claims.is_empty());
        }
    }
}

/// A task for tests.
pub fn task(
    action: flotilla_protocol::alloc::Action,
    target: &str,
    capability: flotilla_protocol::alloc::Capability,
    deps: Vec<flotilla_protocol::ids::TaskId>,
) -> flotilla_protocol::alloc::TaskSpec {
    flotilla_protocol::alloc::TaskSpec {
        id: flotilla_protocol::ids::TaskId::new_random(),
        mission: None,
        action,
        target: Some(target.to_string()),
        destination: None,
        capability,
        priority: 5,
        deps,
        same_robot_as_dep: false,
        limits: Default::default(),
    }
}

/// Announces `tasks` to the fleet on `alloc/tasks`.
pub async fn announce(
    s: &zenoh::Session,
    keys: &flotilla_protocol::keys::FleetKeys,
    tasks: &[flotilla_protocol::alloc::TaskSpec],
) -> Result<()> {
    let msg = flotilla_protocol::alloc::TaskAnnounce {
        v: flotilla_protocol::PROTOCOL_VERSION,
        tasks: tasks.to_vec(),
        done: vec![],
    };
    s.put(
        keys.key(&flotilla_protocol::keys::Key::AllocTasks),
        flotilla_protocol::encode(&msg)?,
    )
    .await
    .map_err(|e| anyhow::anyhow!("{e}"))
}

/// Waits until all eight agents report that they see a quorum.
pub async fn wait_all_quorum(obs: &observer::Observer) -> Result<()> {
    println!("--- wait until all eight agents see a quorum");
    wait_for("all agents with quorum", Duration::from_secs(40), || {
        obs.with(|seen| FLEET.iter().all(|(id, _)| seen.quorum(id)).then_some(()))
    })
    .await
}

/// Exhaustive optimum of an assignment problem: `costs[agent][task]`
/// (`None` = cannot). Returns (tasks assigned, total cost), maximising the
/// number assigned, then minimising the cost — the proposer's objective
/// when all tasks share one priority. Exponential: for ≤ 8 × 8.
pub fn brute_optimum(costs: &[Vec<Option<f64>>]) -> (usize, f64) {
    fn go(
        r: usize,
        c: &[Vec<Option<f64>>],
        used: &mut Vec<bool>,
        n: usize,
        acc: f64,
        best: &mut (usize, f64),
    ) {
        if r == c.len() {
            if n > best.0 || (n == best.0 && acc < best.1) {
                *best = (n, acc);
            }
            return;
        }
        go(r + 1, c, used, n, acc, best);
        for j in 0..used.len() {
            if let Some(x) = c[r][j] {
                if !used[j] {
                    used[j] = true;
                    go(r + 1, c, used, n + 1, acc + x, best);
                    used[j] = false;
                }
            }
        }
    }
    let m = costs.first().map(|r| r.len()).unwrap_or(0);
    let mut best = (0, f64::INFINITY);
    go(0, costs, &mut vec![false; m], 0, 0.0, &mut best);
    best
}

/// Percentile `p` (0–100) of `xs` by nearest rank; NaN when empty.
pub fn percentile(xs: &[f64], p: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut v = xs.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let rank = ((p / 100.0) * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brute_optimum_prefers_more_tasks_then_lower_cost() {
        let c = vec![vec![Some(1.0), Some(5.0)], vec![Some(2.0), None]];
        // a0→t1 (5) + a1→t0 (2) = 7 assigns two; a0→t0 alone costs 1.
        assert_eq!(brute_optimum(&c), (2, 7.0));
        assert_eq!(
            brute_optimum(&[]),
            (0, 0.0),
            "nothing to assign costs nothing"
        );
    }

    #[test]
    fn percentile_by_nearest_rank() {
        let xs: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&xs, 50.0), 50.0);
        assert_eq!(percentile(&xs, 99.0), 99.0);
        assert_eq!(percentile(&xs, 100.0), 100.0);
        assert_eq!(percentile(&[3.0], 99.0), 3.0);
        assert!(percentile(&[], 50.0).is_nan());
    }
}

/// A TCP relay on loopback that a test can cut and heal: the network
/// partition of the chaos tests. While cut, established connections are
/// black-holed (nothing is forwarded either way and the sockets stay open,
/// as with a pulled cable: the peers notice only by their leases) and new
/// connections are dropped at once. `heal` closes the black-holed
/// connections and forwards again, so the peers reconnect.
pub mod relay {
    use anyhow::Result;
    use std::net::SocketAddr;
    use tokio::net::{TcpListener, TcpStream};
    use tokio::sync::watch;

    /// One relay; stops when dropped.
    pub struct Relay {
        /// `tcp/127.0.0.1:<port>`: connect here instead of to the target.
        pub endpoint: String,
        cut: watch::Sender<bool>,
        task: tokio::task::JoinHandle<()>,
    }

    impl Relay {
        /// Starts relaying a free loopback port to `target` (`host:port`).
        pub async fn start(target: SocketAddr) -> Result<Relay> {
            let listener = TcpListener::bind("127.0.0.1:0").await?;
            let endpoint = format!("tcp/{}", listener.local_addr()?);
            let (cut, rx) = watch::channel(false);
            let task = tokio::spawn(async move {
                while let Ok((inbound, _)) = listener.accept().await {
                    let rx = rx.clone();
                    tokio::spawn(relay(inbound, target, rx));
                }
            });
            Ok(Relay {
                endpoint,
                cut,
                task,
            })
        }

        /// Cuts the link.
        pub fn cut(&self) {
            self.cut.send_replace(true);
        }

        /// Heals it.
        pub fn heal(&self) {
            self.cut.send_replace(false);
        }
    }

    impl Drop for Relay {
        fn drop(&mut self) {
            self.task.abort();
        }
    }

    async fn relay(mut inbound: TcpStream, target: SocketAddr, mut cut: watch::Receiver<bool>) {
        if *cut.borrow() {
            return;
        }
        let Ok(mut outbound) = TcpStream::connect(target).await else {
            return;
        };
        let _ = inbound.set_nodelay(true);
        let _ = outbound.set_nodelay(true);
        let copy = tokio::io::copy_bidirectional(&mut inbound, &mut outbound);
        tokio::pin!(copy);
        tokio::select! {
            _ = &mut copy => return,
            r = cut.wait_for(|c| *c) => if r.is_err() { return },
        }
        // Cut: stop forwarding (the copy is no longer polled), keep the
        // sockets open until healed.
        let _ = cut.wait_for(|c| !*c).await;
    }
}

/// Parses `tcp/host:port` into a socket address.
pub fn endpoint_addr(endpoint: &str) -> Result<std::net::SocketAddr> {
    let addr = endpoint
        .strip_prefix("tcp/")
        .with_context(|| format!("{endpoint} is not a tcp/ endpoint"))?;
    addr.parse()
        .with_context(|| format!("{endpoint}: not host:port"))
}

/// The eight agents wired so that any set of them can be cut off from the
/// rest: every agent pair talks through its own [`relay::Relay`] (the
/// lower-ordered agent dials the other's listener through it), gossip is
/// off so nobody learns a direct path, and each agent keeps a direct link
/// to sim-world (its robot still obeys it) and to the test's observer
/// session (which sees every agent's state throughout).
pub struct Mesh {
    pub fleet: Fleet,
    /// The test's session: connected to sim-world and to every agent.
    pub session: zenoh::Session,
    relays: Vec<((String, String), relay::Relay)>,
    /// The Zenoh configuration every member uses (no multicast, no gossip).
    pub config: PathBuf,
    /// Each agent's Zenoh flags, to restart it wired the same way.
    pub args: std::collections::BTreeMap<String, Vec<String>>,
}

impl Mesh {
    /// Starts sim-world with `scenario_file`, the relays, the eight agents
    /// and the observer session.
    pub async fn start(scenario_file: &str, fleet: &str) -> Result<Mesh> {
        let sim = start_sim_world(scenario_file, fleet, &[])?;
        let mut f = Fleet {
            sim,
            agents: Default::default(),
            listen: Default::default(),
        };
        // The agents' listen ports stay bound here while the relays bind
        // theirs, so no relay can take one (that made an agent fail with
        // "address already in use").
        let mut held = Vec::new();
        for (id, _) in FLEET {
            let l = std::net::TcpListener::bind("127.0.0.1:0")?;
            f.listen
                .insert(id.to_string(), format!("tcp/{}", l.local_addr()?));
            held.push(l);
        }
        let config = workspace_root()
            .join("target/test-logs")
            .join(format!("{fleet}-mesh.json5"));
        std::fs::create_dir_all(config.parent().context("no parent")?)?;
        std::fs::write(
            &config,
            "{ scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }\n",
        )?;
        let mut relays = Vec::new();
        for (i, (a, _)) in FLEET.iter().enumerate() {
            for (b, _) in FLEET.iter().skip(i + 1) {
                let r = relay::Relay::start(endpoint_addr(&f.listen[*b])?).await?;
                relays.push(((a.to_string(), b.to_string()), r));
            }
        }
        drop(held);
        let mut agent_args = std::collections::BTreeMap::new();
        for (id, _) in FLEET {
            let mut args = vec![
                "--zenoh-config".to_string(),
                config.display().to_string(),
                "--listen".into(),
                f.listen[id].clone(),
                "--connect".into(),
                f.sim.endpoint.clone(),
            ];
            for ((a, _), r) in &relays {
                if a == id {
                    args.push("--connect".into());
                    args.push(r.endpoint.clone());
                }
            }
            agent_args.insert(id.to_string(), args.clone());
            f.start_agent_with(id, args)?;
        }
        let mut connect = vec![f.sim.endpoint.clone()];
        connect.extend(f.listen.values().cloned());
        let args = CommonArgs {
            fleet: fleet.to_string(),
            zenoh_config: Some(config.clone()),
            connect,
            ..CommonArgs::default()
        };
        let session = flotilla_net::open(&args).await?;
        Ok(Mesh {
            fleet: f,
            session,
            relays,
            config,
            args: agent_args,
        })
    }

    /// The Zenoh flags of a process that must reach every agent directly
    /// (the gateway): sim-world and every agent's listener.
    pub fn direct_args(&self) -> Vec<String> {
        let mut out = vec![
            "--zenoh-config".to_string(),
            self.config.display().to_string(),
            "--connect".into(),
            self.fleet.sim.endpoint.clone(),
        ];
        for l in self.fleet.listen.values() {
            out.push("--connect".into());
            out.push(l.clone());
        }
        out
    }

    /// A new session like the test's, also connected to `extra` endpoints
    /// (e.g. the gateway's listener: with gossip off nobody else relays).
    pub async fn session_with(&self, extra: &[String]) -> Result<zenoh::Session> {
        let mut connect = vec![self.fleet.sim.endpoint.clone()];
        connect.extend(self.fleet.listen.values().cloned());
        connect.extend(extra.iter().cloned());
        let args = CommonArgs {
            fleet: self.fleet.sim.fleet.clone(),
            zenoh_config: Some(self.config.clone()),
            connect,
            ..CommonArgs::default()
        };
        Ok(flotilla_net::open(&args).await?)
    }

    /// Cuts the link between agents `a` and `b`; false if there is none.
    pub fn cut_pair(&self, a: &str, b: &str) -> bool {
        self.pair(a, b).map(|r| r.cut()).is_some()
    }

    /// Heals the link between agents `a` and `b`.
    pub fn heal_pair(&self, a: &str, b: &str) -> bool {
        self.pair(a, b).map(|r| r.heal()).is_some()
    }

    fn pair(&self, a: &str, b: &str) -> Option<&relay::Relay> {
        self.relays
            .iter()
            .find(|((x, y), _)| (x == a && y == b) || (x == b && y == a))
            .map(|(_, r)| r)
    }

    /// Starts agent `id` again (after a kill), wired as before.
    pub fn restart(&mut self, id: &str) -> Result<()> {
        let args = self.args.get(id).context("unknown agent")?.clone();
        self.fleet.start_agent_with(id, args)
    }

    /// Cuts every link between `side` and the other agents.
    pub fn cut(&self, side: &[&str]) {
        println!("--- partition: {side:?} | the rest");
        for ((a, b), r) in &self.relays {
            if side.contains(&a.as_str()) != side.contains(&b.as_str()) {
                r.cut();
            }
        }
    }

    /// Heals every link.
    pub fn heal(&self) {
        println!("--- heal the partition");
        for (_, r) in &self.relays {
            r.heal();
        }
    }
}

/// A running gateway (`fleet-coordinator`) and its data directory.
pub struct Gateway {
    pub proc: Proc,
    pub data_dir: PathBuf,
    /// Where it listens (`tcp/127.0.0.1:port`).
    pub endpoint: String,
}

/// Starts the gateway against sim-world at `endpoint`, storing missions in
/// `data_dir`; returns once it has printed its ready line.
pub fn start_gateway(endpoint: &str, fleet: &str, data_dir: &std::path::Path) -> Result<Gateway> {
    start_gateway_with(vec!["--connect".into(), endpoint.into()], fleet, data_dir)
}

/// [`start_gateway`] with its Zenoh flags given (e.g. [`Mesh::direct_args`]).
pub fn start_gateway_with(
    net_args: Vec<String>,
    fleet: &str,
    data_dir: &std::path::Path,
) -> Result<Gateway> {
    let bin = bin("fleet-coordinator")?;
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let mut args: Vec<String> = vec![
        "--fleet".into(),
        fleet.into(),
        "--listen".into(),
        endpoint.clone(),
        "--data-dir".into(),
        data_dir.display().to_string(),
    ];
    args.extend(net_args);
    let mut proc = Proc::spawn("fleet-coordinator", &bin, &args)?;
    proc.wait_line("\"ready\"", Duration::from_secs(60))?;
    Ok(Gateway {
        proc,
        endpoint,
        data_dir: data_dir.to_path_buf(),
    })
}

/// A fresh data directory under `target/test-data/`.
pub fn data_dir(tag: &str) -> Result<PathBuf> {
    let d = workspace_root()
        .join("target/test-data")
        .join(unique_fleet(tag));
    std::fs::create_dir_all(&d)?;
    Ok(d)
}

/// Talking to the gateway as a user would.
pub mod missions {
    use anyhow::{bail, Result};
    use flotilla_protocol::decode;
    use flotilla_protocol::ids::MissionId;
    use flotilla_protocol::keys::{FleetKeys, Key};
    use flotilla_protocol::mission::{MissionError, MissionList, MissionState, MissionView};
    use std::time::{Duration, Instant};

    /// A reply: the payload of an OK reply, or the decoded error reply.
    pub type Reply<T> = std::result::Result<T, MissionError>;

    /// An error reply: the gateway's `MissionError`, or (when it is not
    /// one) Zenoh's own words as kind "transport".
    fn error_of(b: &[u8]) -> MissionError {
        decode::<MissionError>(b).unwrap_or_else(|_| {
            MissionError::new(
                flotilla_protocol::mission::ErrorKind::Transport,
                String::from_utf8_lossy(b).to_string(),
                "",
            )
        })
    }

    async fn get_raw(
        s: &zenoh::Session,
        key: &str,
        payload: Option<Vec<u8>>,
    ) -> Result<Option<std::result::Result<Vec<u8>, Vec<u8>>>> {
        // Replies as they come (no consolidation, so nothing waits for the
        // query's final message).
        let mut g = s
            .get(key)
            .consolidation(zenoh::query::ConsolidationMode::None)
            .timeout(Duration::from_secs(5));
        if let Some(p) = payload {
            g = g.payload(p);
        }
        let replies = g.await.map_err(|e| anyhow::anyhow!("get {key}: {e}"))?;
        Ok(match replies.recv_async().await {
            Ok(reply) => Some(match reply.result() {
                Ok(s) => Ok(s.payload().to_bytes().to_vec()),
                Err(e) => Err(e.payload().to_bytes().to_vec()),
            }),
            Err(_) => None,
        })
    }

    /// Sends `payload` to the `mission` queryable; retries while nobody
    /// answers (the gateway may be starting) until `timeout`.
    pub async fn send_raw(
        s: &zenoh::Session,
        keys: &FleetKeys,
        payload: &[u8],
        timeout: Duration,
    ) -> Result<Reply<MissionView>> {
        let deadline = Instant::now() + timeout;
        let key = keys.key(&Key::Mission);
        loop {
            match get_raw(s, &key, Some(payload.to_vec())).await? {
                Some(Ok(b)) => return Ok(Ok(decode::<MissionView>(&b)?)),
                Some(Err(b)) => return Ok(Err(error_of(&b))),
                None if Instant::now() < deadline => {
                    tokio::time::sleep(Duration::from_millis(100)).await
                }
                None => bail!("no reply on {key} within {timeout:?}"),
            }
        }
    }

    /// Sends a mission in plain text.
    pub async fn send(s: &zenoh::Session, keys: &FleetKeys, text: &str) -> Result<MissionView> {
        match send_raw(s, keys, text.as_bytes(), Duration::from_secs(20)).await? {
            Ok(v) => Ok(v),
            Err(e) => bail!("mission {text:?} refused: {} ({})", e.message, e.error),
        }
    }

    /// One mission's status (None: nobody answered).
    pub async fn status(
        s: &zenoh::Session,
        keys: &FleetKeys,
        id: MissionId,
    ) -> Result<Option<Reply<MissionView>>> {
        Ok(
            match get_raw(s, &keys.key(&Key::MissionStatus(id)), None).await? {
                Some(Ok(b)) => Some(Ok(decode::<MissionView>(&b)?)),
                Some(Err(b)) => Some(Err(error_of(&b))),
                None => None,
            },
        )
    }

    /// Cancels mission `id`.
    pub async fn cancel(
        s: &zenoh::Session,
        keys: &FleetKeys,
        id: MissionId,
    ) -> Result<Reply<MissionView>> {
        match get_raw(s, &keys.key(&Key::MissionCancel(id)), None).await? {
            Some(Ok(b)) => Ok(Ok(decode::<MissionView>(&b)?)),
            Some(Err(b)) => Ok(Err(error_of(&b))),
            None => bail!("no reply to the cancel"),
        }
    }

    /// The mission list.
    pub async fn list(s: &zenoh::Session, keys: &FleetKeys) -> Result<MissionList> {
        match get_raw(s, &keys.all_missions(), None).await? {
            Some(Ok(b)) => Ok(decode::<MissionList>(&b)?),
            Some(Err(b)) => bail!("list refused: {}", String::from_utf8_lossy(&b)),
            None => bail!("no reply to the mission list"),
        }
    }

    /// Waits for mission `id` to finish, prints how it ended (time since
    /// `t0`), and fails unless it completed; returns its final view.
    pub async fn expect_completed(
        s: &zenoh::Session,
        keys: &FleetKeys,
        id: MissionId,
        t0: Instant,
        timeout: Duration,
    ) -> Result<MissionView> {
        let end = wait_finished(s, keys, id, timeout).await?;
        let reason = end.reason.as_ref().map(|r| format!(" ({r})"));
        println!(
            "    {:?}: {} after {:.1} s{}",
            end.text,
            end.state,
            t0.elapsed().as_secs_f64(),
            reason.unwrap_or_default()
        );
        if end.state != MissionState::Completed {
            bail!("{:?} ended {}: {:?}", end.text, end.state, end.reason);
        }
        Ok(end)
    }

    /// Polls mission `id` until it is finished; returns its final view.
    pub async fn wait_finished(
        s: &zenoh::Session,
        keys: &FleetKeys,
        id: MissionId,
        timeout: Duration,
    ) -> Result<MissionView> {
        let deadline = Instant::now() + timeout;
        let mut last = None;
        loop {
            if let Ok(Some(Ok(v))) = status(s, keys, id).await {
                if v.state.is_terminal() {
                    return Ok(v);
                }
                last = Some(v);
            }
            if Instant::now() >= deadline {
                let state = last
                    .map(|v| {
                        let tasks: Vec<String> = v
                            .tasks
                            .iter()
                            .map(|t| format!("{:?}/{:?}/{:?}", t.spec.action, t.progress, t.agent))
                            .collect();
                        format!("{} [{}]", v.state, tasks.join(", "))
                    })
                    .unwrap_or_else(|| "never answered".into());
                bail!("mission {id} not finished within {timeout:?}: {state}");
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    }
}
