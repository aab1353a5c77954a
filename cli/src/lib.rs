//! The `flotilla` command's library: [`launch`] starts a local fleet
//! (sim-world, the eight agents, the gateway) as child processes on
//! loopback with explicit endpoints; [`client`] sends missions, follows
//! their events and prints progress and summaries.

/// Starting and stopping a local fleet.
pub mod launch {
    use anyhow::{bail, Context, Result};
    use std::io::{BufRead, BufReader};
    use std::path::{Path, PathBuf};
    use std::process::{Child, Command, Stdio};
    use std::time::{Duration, Instant};

    /// The eight agents of the default fleet file: (id, role).
    pub const AGENTS: [(&str, &str); 8] = [
        ("leader-1", "leader"),
        ("coordinator-1", "coordinator"),
        ("worker-1", "worker"),
        ("worker-2", "worker"),
        ("worker-3", "worker"),
        ("worker-4", "worker"),
        ("scout-1", "scout"),
        ("specialist-1", "specialist"),
    ];

    /// The agent ids of fleet file `path` (`agent/fleet.json`'s format:
    /// `{"agents": [{"id": …}, …]}`), validated.
    pub fn fleet_agents(path: &Path) -> Result<Vec<flotilla_protocol::ids::RobotId>> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading the fleet file {}", path.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{} is not JSON", path.display()))?;
        let agents = v["agents"]
            .as_array()
            .with_context(|| format!("{} has no \"agents\" list", path.display()))?;
        agents
            .iter()
            .map(|a| {
                let id = a["id"].as_str().context("an agent without an \"id\"")?;
                flotilla_protocol::ids::RobotId::new(id)
                    .with_context(|| format!("agent id {id:?} in {}", path.display()))
            })
            .collect()
    }

    /// A sibling binary of the running `flotilla` (same build directory).
    pub fn sibling(name: &str) -> Result<PathBuf> {
        let exe = std::env::current_exe()?;
        let dir = exe.parent().context("flotilla has no directory")?;
        let p = dir.join(name);
        if !p.exists() {
            bail!(
                "{} not found next to {}: build the workspace first (`cargo build --release --workspace`)",
                name,
                exe.display()
            );
        }
        Ok(p)
    }

    /// A free TCP port on 127.0.0.1.
    pub fn free_port() -> Result<u16> {
        let l = std::net::TcpListener::bind("127.0.0.1:0")?;
        Ok(l.local_addr()?.port())
    }

    /// A child process, stopped (SIGTERM, then SIGKILL) when dropped.
    pub struct Process {
        pub name: String,
        child: Child,
    }

    impl Process {
        /// Is it still running?
        pub fn running(&mut self) -> bool {
            matches!(self.child.try_wait(), Ok(None))
        }
    }

    impl Drop for Process {
        fn drop(&mut self) {
            let pid = self.child.id().to_string();
            let _ = Command::new("kill").args(["-TERM", &pid]).status();
            let deadline = Instant::now() + Duration::from_secs(3);
            while Instant::now() < deadline {
                if let Ok(Some(_)) = self.child.try_wait() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }

    /// Starts `bin args`, logs stderr to `logs/<name>.log`, waits for its
    /// `"ready"` line on stdout.
    pub fn start(
        name: &str,
        bin: &Path,
        args: &[String],
        logs: &Path,
        timeout: Duration,
    ) -> Result<Process> {
        std::fs::create_dir_all(logs)?;
        let log = logs.join(format!("{name}.log"));
        let stderr = std::fs::File::create(&log)?;
        let mut child = Command::new(bin)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(stderr)
            .spawn()
            .with_context(|| format!("starting {}", bin.display()))?;
        let stdout = child.stdout.take().context("no stdout")?;
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(|l| l.ok()) {
                if line.contains("\"ready\"") {
                    let _ = tx.send(());
                }
            }
        });
        let c = Process {
            name: name.to_string(),
            child,
        };
        if rx.recv_timeout(timeout).is_err() {
            bail!(
                "{name} did not start within {timeout:?}; see {}",
                log.display()
            );
        }
        Ok(c)
    }

    /// A local fleet: sim-world, eight agents and the gateway.
    pub struct LocalFleet {
        /// Where to connect (`tcp/127.0.0.1:<port>`): sim-world's listener.
        pub endpoint: String,
        pub fleet: String,
        pub logs: PathBuf,
        /// Stopped in reverse order on drop.
        pub children: Vec<Process>,
    }

    impl Drop for LocalFleet {
        fn drop(&mut self) {
            while let Some(c) = self.children.pop() {
                drop(c);
            }
        }
    }

    /// What to start.
    pub struct Options {
        pub fleet: String,
        pub scenario: PathBuf,
        pub listen: Option<String>,
        pub data_dir: PathBuf,
        pub logs: PathBuf,
        pub time_scale: Option<f64>,
        /// Who drives the robots, passed on as `agent --policy`
        /// (`scripted` or `vla`; `None`: the agent's default).
        pub policy: Option<String>,
        /// The learned policy's sidecar, passed on as `agent --model`
        /// (`None`: the agent's default, the committed model).
        pub model: Option<PathBuf>,
    }

    /// Starts the fleet, printing a line per process.
    pub fn up(o: &Options) -> Result<LocalFleet> {
        let endpoint = match &o.listen {
            Some(e) => e.clone(),
            None => format!("tcp/127.0.0.1:{}", free_port()?),
        };
        let mut f = LocalFleet {
            endpoint: endpoint.clone(),
            fleet: o.fleet.clone(),
            logs: o.logs.clone(),
            children: Vec::new(),
        };
        let t0 = Instant::now();
        let mut sim_args: Vec<String> = vec![
            "--scenario".into(),
            o.scenario.display().to_string(),
            "--fleet".into(),
            o.fleet.clone(),
            "--listen".into(),
            endpoint.clone(),
        ];
        if let Some(ts) = o.time_scale {
            sim_args.push("--time-scale".into());
            sim_args.push(ts.to_string());
        }
        f.children.push(start(
            "sim-world",
            &sibling("sim-world")?,
            &sim_args,
            &o.logs,
            Duration::from_secs(30),
        )?);
        eprintln!(
            "  sim-world up on {endpoint} ({:.1} s)",
            t0.elapsed().as_secs_f64()
        );
        let agent = sibling("agent")?;
        for (id, role) in AGENTS {
            let mut args = vec![
                "--id".into(),
                id.into(),
                "--role".into(),
                role.into(),
                "--fleet".into(),
                o.fleet.clone(),
                "--connect".into(),
                endpoint.clone(),
                "--listen".into(),
                format!("tcp/127.0.0.1:{}", free_port()?),
            ];
            if let Some(p) = &o.policy {
                args.extend(["--policy".into(), p.clone()]);
            }
            if let Some(m) = &o.model {
                args.extend(["--model".into(), m.display().to_string()]);
            }
            f.children
                .push(start(id, &agent, &args, &o.logs, Duration::from_secs(30))?);
            eprintln!("  {id} ({role}) up");
        }
        let args = vec![
            "--fleet".into(),
            o.fleet.clone(),
            "--connect".into(),
            endpoint.clone(),
            "--data-dir".into(),
            o.data_dir.display().to_string(),
        ];
        f.children.push(start(
            "fleet-coordinator",
            &sibling("fleet-coordinator")?,
            &args,
            &o.logs,
            Duration::from_secs(60),
        )?);
        eprintln!(
            "  gateway up (missions stored in {}); all up in {:.1} s; logs in {}",
            o.data_dir.display(),
            t0.elapsed().as_secs_f64(),
            o.logs.display()
        );
        Ok(f)
    }
}

/// Talking to a running fleet.
pub mod client {
    use anyhow::{bail, Result};
    use flotilla_net::CommonArgs;
    use flotilla_protocol::alloc::AgentState;
    use flotilla_protocol::keys::{FleetKeys, Key};
    use flotilla_protocol::mission::{
        MissionError, MissionEvent, MissionList, MissionRequest, MissionView,
    };
    use flotilla_protocol::world::WorldMetrics;
    use flotilla_protocol::{decode, encode};
    use std::collections::BTreeMap;
    use std::time::{Duration, Instant};

    /// A peer session connected to `endpoint` (no scouting).
    pub async fn connect(endpoint: &str, fleet: &str) -> Result<zenoh::Session> {
        let args = CommonArgs {
            fleet: fleet.to_string(),
            connect: vec![endpoint.to_string()],
            ..CommonArgs::default()
        };
        Ok(flotilla_net::open(&args).await?)
    }

    /// The gateway's answer to a mission or status query.
    pub enum Answer<T> {
        Ok(T),
        Refused(MissionError),
    }

    async fn get<T: flotilla_protocol::Message>(
        s: &zenoh::Session,
        key: &str,
        payload: Option<Vec<u8>>,
        timeout: Duration,
    ) -> Result<Answer<T>> {
        let deadline = Instant::now() + timeout;
        loop {
            let mut g = s.get(key).timeout(Duration::from_secs(5));
            if let Some(p) = &payload {
                g = g.payload(p.clone());
            }
            let replies = g.await.map_err(|e| anyhow::anyhow!("get {key}: {e}"))?;
            if let Ok(reply) = replies.recv_async().await {
                return match reply.result() {
                    Ok(sample) => Ok(Answer::Ok(decode::<T>(&sample.payload().to_bytes())?)),
                    Err(err) => {
                        let bytes = err.payload().to_bytes();
                        match decode::<MissionError>(&bytes) {
                            Ok(e) => Ok(Answer::Refused(e)),
                            Err(_) => bail!("{key}: {}", String::from_utf8_lossy(&bytes)),
                        }
                    }
                };
            }
            if Instant::now() >= deadline {
                bail!("no gateway answered on {key} within {timeout:?}: is the fleet up?");
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    }

    /// Sends a mission.
    pub async fn send(
        s: &zenoh::Session,
        keys: &FleetKeys,
        req: &MissionRequest,
        timeout: Duration,
    ) -> Result<Answer<MissionView>> {
        let payload = serde_json::to_vec(req)?;
        get(s, &keys.key(&Key::Mission), Some(payload), timeout).await
    }

    /// One mission's status.
    pub async fn status(
        s: &zenoh::Session,
        keys: &FleetKeys,
        id: flotilla_protocol::ids::MissionId,
    ) -> Result<Answer<MissionView>> {
        get(
            s,
            &keys.key(&Key::MissionStatus(id)),
            None,
            Duration::from_secs(5),
        )
        .await
    }

    /// Cancels mission `id` (the gateway's `missions/<id>/cancel`).
    pub async fn cancel(
        s: &zenoh::Session,
        keys: &FleetKeys,
        id: flotilla_protocol::ids::MissionId,
    ) -> Result<Answer<MissionView>> {
        get(
            s,
            &keys.key(&Key::MissionCancel(id)),
            None,
            Duration::from_secs(5),
        )
        .await
    }

    /// Every mission.
    pub async fn list(s: &zenoh::Session, keys: &FleetKeys) -> Result<Answer<MissionList>> {
        get(s, &keys.all_missions(), None, Duration::from_secs(5)).await
    }

    /// The world's metrics.
    pub async fn metrics(s: &zenoh::Session, keys: &FleetKeys) -> Result<WorldMetrics> {
        match get::<WorldMetrics>(
            s,
            &keys.key(&Key::WorldMetrics),
            None,
            Duration::from_secs(5),
        )
        .await?
        {
            Answer::Ok(m) => Ok(m),
            Answer::Refused(e) => bail!("{}", e.message),
        }
    }

    /// Agent states heard within `window`.
    pub async fn agents(
        s: &zenoh::Session,
        keys: &FleetKeys,
        window: Duration,
    ) -> Result<BTreeMap<String, AgentState>> {
        let sub = s
            .declare_subscriber(keys.all_agent_states())
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut out = BTreeMap::new();
        let deadline = Instant::now() + window;
        while let Ok(Ok(sample)) = tokio::time::timeout_at(deadline.into(), sub.recv_async()).await
        {
            if let Ok(st) = decode::<AgentState>(&sample.payload().to_bytes()) {
                out.insert(st.id.to_string(), st);
            }
        }
        Ok(out)
    }

    /// Releases a robot's latched protective stop (`safety/release/<id>`).
    pub async fn release(
        s: &zenoh::Session,
        keys: &FleetKeys,
        robot: &flotilla_protocol::ids::RobotId,
        by: &str,
        reason: &str,
    ) -> Result<()> {
        let msg = flotilla_protocol::safety::SafetyRelease {
            v: flotilla_protocol::PROTOCOL_VERSION,
            robot: robot.clone(),
            by: by.to_string(),
            reason: reason.to_string(),
        };
        let bytes = flotilla_protocol::encode(&msg)?;
        s.put(keys.key(&Key::SafetyRelease(robot.clone())), bytes)
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(())
    }

    /// A robot's last safety-gate audit records.
    pub async fn audits(
        s: &zenoh::Session,
        keys: &FleetKeys,
        robot: &flotilla_protocol::ids::RobotId,
    ) -> Result<flotilla_protocol::safety::AuditLog> {
        let key = keys.key(&Key::SafetyAudit(robot.clone()));
        let replies = s
            .get(&key)
            .timeout(Duration::from_secs(3))
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        while let Ok(reply) = replies.recv_async().await {
            if let Ok(sample) = reply.result() {
                return Ok(decode(&sample.payload().to_bytes())?);
            }
        }
        bail!("{robot} did not answer on {key}: is its agent running?")
    }

    /// A refusal, for people.
    pub fn explain(e: &MissionError) -> String {
        let mut s = format!("refused ({}): {}\n  hint: {}", e.error, e.message, e.hint);
        for c in &e.candidates {
            s.push_str(&format!("\n  - {}: {}", c.id, c.description));
        }
        if !e.suggestions.is_empty() {
            s.push_str(&format!("\n  did you mean: {}", e.suggestions.join(", ")));
        }
        s
    }

    /// A text progress bar.
    pub fn bar(done: usize, total: usize) -> String {
        let width = 20;
        let filled = (done * width).checked_div(total).unwrap_or(0).min(width);
        format!(
            "[{}{}] {done}/{total}",
            "#".repeat(filled),
            "-".repeat(width - filled)
        )
    }

    /// Prints the plan of `view`.
    pub fn print_plan(view: &MissionView) {
        println!(
            "mission {} ({} tasks, {}):",
            view.id,
            view.tasks.len(),
            view.priority
        );
        for (i, t) in view.tasks.iter().enumerate() {
            let deps: Vec<String> = t
                .spec
                .deps
                .iter()
                .filter_map(|d| view.tasks.iter().position(|x| x.spec.id == *d))
                .map(|j| format!("#{}", j + 1))
                .collect();
            println!(
                "  #{:<2} {:<36} needs {:<22} est {:>5.1} s{}",
                i + 1,
                flotilla_protocol_describe(&t.spec),
                t.spec.capability.to_string(),
                t.estimate_s,
                if deps.is_empty() {
                    String::new()
                } else {
                    format!("  after {}", deps.join(", "))
                }
            );
        }
        // A modified mission: what the constitutional check changed, and
        // the caps the robots hold while they do it.
        if let Some(v) = view
            .verdict
            .as_ref()
            .filter(|v| v.verdict == flotilla_protocol::verdict::Verdict::Modify)
        {
            println!("  {}", v.reason);
        }
    }

    fn flotilla_protocol_describe(spec: &flotilla_protocol::alloc::TaskSpec) -> String {
        let action = serde_json::to_value(spec.action)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        match (&spec.target, &spec.destination) {
            (Some(t), Some(d)) => format!("{action} {t} → {d}"),
            (Some(t), None) => format!("{action} {t}"),
            (None, _) => action,
        }
    }

    /// Follows mission `view` on its events until it ends (or `timeout`),
    /// printing each event with a progress bar. Returns its final view.
    pub async fn follow(
        s: &zenoh::Session,
        keys: &FleetKeys,
        view: &MissionView,
        timeout: Duration,
    ) -> Result<MissionView> {
        let sub = s
            .declare_subscriber(keys.key(&Key::MissionEvents(view.id)))
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let t0 = Instant::now();
        let deadline = t0 + timeout;
        let mut poll = tokio::time::interval(Duration::from_secs(2));
        loop {
            tokio::select! {
                r = tokio::time::timeout_at(deadline.into(), sub.recv_async()) => {
                    match r {
                        Err(_) => bail!("mission {} not finished within {timeout:?}", view.id),
                        Ok(Err(e)) => bail!("event stream closed: {e}"),
                        Ok(Ok(sample)) => {
                            let Ok(ev) = decode::<MissionEvent>(&sample.payload().to_bytes()) else {
                                continue;
                            };
                            println!(
                                "[{:>6.1} s] {} {}",
                                t0.elapsed().as_secs_f64(),
                                bar(ev.done, ev.total),
                                ev.message
                            );
                            if ev.state.is_terminal() {
                                break;
                            }
                        }
                    }
                }
                // Events are pub/sub: poll the status too, so a missed one
                // (or a gateway restart) never leaves us waiting.
                _ = poll.tick() => {
                    if let Ok(Answer::Ok(v)) = status(s, keys, view.id).await {
                        if v.state.is_terminal() {
                            break;
                        }
                    }
                }
            }
        }
        match status(s, keys, view.id).await? {
            Answer::Ok(v) => Ok(v),
            Answer::Refused(e) => bail!("{}", explain(&e)),
        }
    }

    /// Prints the end of a mission with the world's figures.
    pub fn print_summary(v: &MissionView, m: Option<&WorldMetrics>, wall_s: f64) {
        println!();
        println!(
            "mission {}: {}{}",
            v.id,
            v.state,
            v.reason
                .as_ref()
                .map(|r| format!(" ({r})"))
                .unwrap_or_default()
        );
        println!("  tasks done      {}/{}", v.done(), v.tasks.len());
        println!("  time            {wall_s:.1} s");
        let reassigned: u32 = v.tasks.iter().map(|t| t.commits.saturating_sub(1)).sum();
        println!("  reassignments   {reassigned}");
        if let Some(m) = m {
            let dist: f64 = m.distance_travelled.values().sum();
            println!("  distance        {dist:.1} m (all robots)");
            println!(
                "  collisions      {} (robot–human {}, robot–robot {}, robot–static {})",
                m.collisions.total(),
                m.collisions.robot_human,
                m.collisions.robot_robot,
                m.collisions.robot_static
            );
            if let Some(sep) = m.min_human_robot_separation {
                println!("  closest person  {sep:.2} m");
            }
        }
    }

    /// Encodes a view as JSON.
    pub fn view_json(v: &MissionView) -> String {
        encode(v)
            .map(|b| String::from_utf8_lossy(&b).to_string())
            .unwrap_or_default()
    }
}

/// `flotilla watch`: a fleet's world state and events as they arrive, so a
/// person can see what `sim-world` is doing (it was the `world-watch`
/// binary; one release binary fewer to build).
pub mod watch {
    use anyhow::{anyhow, Context, Result};
    use flotilla_protocol::decode;
    use flotilla_protocol::event::WorldEvent;
    use flotilla_protocol::keys::{FleetKeys, Key};
    use flotilla_protocol::world::WorldState;
    use std::io::Write;
    use std::time::{Duration, Instant};

    /// Prints one summary line per `every` (time, robots and where they
    /// are, `*` for one moving), or each state whole as a JSON line with
    /// `json`, and every world event, until the session ends or Ctrl-C.
    pub async fn run(
        s: &zenoh::Session,
        keys: &FleetKeys,
        every: Duration,
        json: bool,
    ) -> Result<()> {
        let states = s
            .declare_subscriber(keys.key(&Key::WorldState))
            .await
            .map_err(|e| anyhow!("{e}"))
            .context("subscribing to the world state")?;
        let events = s
            .declare_subscriber(keys.key(&Key::WorldEvents))
            .await
            .map_err(|e| anyhow!("{e}"))
            .context("subscribing to world events")?;
        eprintln!("watching {} (Ctrl-C to stop)", keys.prefix());
        let mut last: Option<Instant> = None;
        let mut out = std::io::stdout();
        loop {
            tokio::select! {
                st = states.recv_async() => {
                    let Ok(st) = st else { break };
                    if last.is_some_and(|l| l.elapsed() < every) {
                        continue;
                    }
                    last = Some(Instant::now());
                    let line = match decode::<WorldState>(&st.payload().to_bytes()) {
                        Ok(st) if json => serde_json::to_string(&st)?,
                        Ok(st) => summary(&st),
                        Err(e) => {
                            eprintln!("bad state: {e}");
                            continue;
                        }
                    };
                    // A closed pipe (`| head`) ends the watch, not a panic.
                    if writeln!(out, "{line}").and_then(|()| out.flush()).is_err() {
                        break;
                    }
                }
                ev = events.recv_async() => {
                    let Ok(ev) = ev else { break };
                    let line = match decode::<WorldEvent>(&ev.payload().to_bytes()) {
                        Ok(ev) => format!(
                            "event #{} t={:.2}s {}",
                            ev.seq,
                            ev.sim_time,
                            serde_json::to_string(&ev.event)?
                        ),
                        Err(e) => {
                            eprintln!("bad event: {e}");
                            continue;
                        }
                    };
                    if writeln!(out, "{line}").and_then(|()| out.flush()).is_err() {
                        break;
                    }
                }
            }
        }
        Ok(())
    }

    /// One state as a line: time, step, each robot where it stands.
    pub fn summary(st: &WorldState) -> String {
        let robots: Vec<String> = st
            .robots
            .iter()
            .map(|r| {
                format!(
                    "{}@({:.1},{:.1}){}",
                    r.id,
                    r.pose.x,
                    r.pose.y,
                    if r.twist.is_zero() { "" } else { "*" }
                )
            })
            .collect();
        format!(
            "t={:7.2}s step={} {}",
            st.sim_time,
            st.step,
            robots.join(" ")
        )
    }

    /// `--every`: seconds, finite and > 0.
    pub fn parse_every(s: &str) -> Result<Duration, String> {
        match s.parse::<f64>() {
            Ok(x) if x > 0.0 && x.is_finite() && x <= 3600.0 => Ok(Duration::from_secs_f64(x)),
            _ => Err(format!(
                "{s:?} is not a number of seconds (more than 0, at most 3600)"
            )),
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn every_takes_positive_seconds_only() {
            assert_eq!(parse_every("0.5"), Ok(Duration::from_millis(500)));
            for bad in ["0", "-1", "nan", "inf", "soon", "7200"] {
                assert!(parse_every(bad).is_err(), "{bad} accepted");
            }
        }
    }
}
