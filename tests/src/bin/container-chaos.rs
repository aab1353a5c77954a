//! `container-chaos`: the chaos suite of issue 13 against the compose
//! fleet of `deploy/` (router, sim-world, gateway, eight agents, each its
//! own container). Brings the fleet up with `deploy/up.sh` under its own
//! project, port and fleet name, observes it from the host through the
//! router, and runs each scenario: send multi-task missions, inject the
//! fault mid-mission with Docker's own primitives, and check the outcome
//! against the world's own record.
//!
//! Scenarios (`--scenarios`, comma-separated, default all):
//! - `kill3`: kill -9 three agents' programs (the leader and two
//!   executors); Docker's restart policy starts them again, idle.
//! - `pause-leader`: `docker pause` the leader three times in a row for
//!   0.8–1.6 s each (straddling the 1 s lease), while it executes when it
//!   does.
//! - `partition`: `docker network disconnect` two workers for 8 s, then
//!   reconnect: the world stops their robots (command watchdog), the
//!   majority reassigns, they rejoin as followers.
//! - `loss`: 5 % random packet loss in and out of one executing agent for
//!   30 s (iptables `statistic` in its network namespace).
//! - `gateway-restart`: restart the gateway mid-mission; its missions are
//!   in its volume and complete.
//! - `quorum`: kill four agents (weight 5.5 of 9.5): the survivors say no
//!   quorum and nothing is committed until one returns.
//!
//! Each scenario passes when every mission completes (borne out by the
//! world: a placed object lies at its destination), no task is completed
//! by two robots and no object is grasped by two robots in one mission
//! (the world's grasp events), no two live agents claim one task, robots
//! neither hit each other nor the structure, and afterwards all eight
//! `alloc/table` replies agree. Each prints fault → detected →
//! re-committed → mission done, then `figure:` lines.
//!
//! `--sites 2` brings up the two-site fleet instead
//! (`deploy/docker-compose.sites.yml`: site-b's four agents reach the
//! rest only through two linked routers) and runs `link-cut`: it checks
//! that site-b cannot reach site-a but through the routers, sends
//! missions that site-b's robots help carry out (the world's odometers
//! show they moved), then cuts the link between the routers for 8 s: the
//! world stops site-b's robots, site-a's majority re-commits their tasks,
//! and when the link is back site-b rejoins and every mission completes.
//!
//! `--soak` runs instead a seeded stream of random missions for
//! `--minutes` with a random fault every `--fault-every-s` (±50 %): crash,
//! pause, cut, loss or gateway restart (`deploy/chaos.sh`).

use anyhow::{bail, Context, Result};
use clap::Parser;
use fleet_sim::rng::SplitMix64;
use flotilla_protocol::acl::OPERATOR_USER;
use flotilla_protocol::decode;
use flotilla_protocol::ids::{FleetName, RobotId, TaskId};
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldMetrics;
use flotilla_tests::compose::Compose;
use flotilla_tests::observer::Observer;
use flotilla_tests::record::{
    completed_twice, pick_and_place, tables_agree, End, Tracker, WorldRecord,
};
use flotilla_tests::{missions, percentile, poll_until, query, scenario, session_as, FLEET};
use std::time::{Duration, Instant};

/// Run the container chaos suite (or a seeded soak) against the compose fleet.
#[derive(Debug, Parser)]
#[command(about)]
struct Cli {
    /// Scenarios to run, comma-separated, or `all`.
    #[arg(long, default_value = "all")]
    scenarios: String,
    /// A seeded soak of random faults instead of the scenarios.
    #[arg(long)]
    soak: bool,
    /// Seed of the soak's missions and faults (and the suite's draws).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Wall-clock minutes of sending missions (`--soak`).
    #[arg(long, default_value_t = 10.0)]
    minutes: f64,
    /// Mean seconds between two faults (`--soak`).
    #[arg(long, default_value_t = 15.0)]
    fault_every_s: f64,
    /// Minutes a scenario's missions get to finish.
    #[arg(long, default_value_t = 4.0)]
    deadline_minutes: f64,
    /// Compose project name (containers, network and volume are named
    /// after it).
    #[arg(long, default_value = "flotillachaos")]
    project: String,
    /// The router's port on the host's loopback.
    #[arg(long, default_value_t = 17447)]
    port: u16,
    /// Fleet name of every process.
    #[arg(long, default_value = "chaos")]
    fleet: String,
    /// 2: the two-site fleet and its scenario (`link-cut`).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    sites: u8,
}

const SCENARIOS: [&str; 6] = [
    "kill3",
    "pause-leader",
    "partition",
    "loss",
    "gateway-restart",
    "quorum",
];

/// The scenarios of the two-site fleet (`--sites 2`).
const SITE_SCENARIOS: [&str; 1] = ["link-cut"];

/// The agents of site-b in the two-site fleet (clients of router-b).
const SITE_B: [&str; 4] = ["worker-3", "worker-4", "scout-1", "specialist-1"];

/// What the two-site scenario sends: enough at once that site-b's
/// robots get tasks too.
const LINK_WORK: [&str; 6] = [
    "Pick up cup-blue and place it at the table",
    "Pick up box-1 and place it at the packing-station",
    "Pick up book-1 and place it at the kitchen",
    "Go to the shelf-c",
    "Go to the exit",
    "Inspect the inspection-bay",
];

/// Each robot's odometer in the latest world state heard (metres).
fn odometers(ctx: &Ctx) -> std::collections::BTreeMap<String, f64> {
    ctx.world
        .latest()
        .map(|w| {
            w.robots
                .iter()
                .map(|r| (r.id.to_string(), r.odometer))
                .collect()
        })
        .unwrap_or_default()
}

/// The missions each scenario sends: two carries (four tasks each) and a
/// navigation or inspection. Every carry moves an object no earlier
/// scenario moved, from where the scenario put it: the suite is about
/// faults, and picking an object up where an earlier carry left it (on a
/// table's far side, say) is issue 10's, not this suite's, question.
fn missions_of(name: &str) -> [&'static str; 3] {
    match name {
        "kill3" => [
            "Pick up cup-blue and place it at the packing-station",
            "Pick up book-1 and place it at the table",
            "Go to the kitchen",
        ],
        "pause-leader" => [
            "Pick up cup-red and place it at the table",
            "Pick up box-1 and place it at the packing-station",
            "Inspect the inspection-bay",
        ],
        "partition" => [
            "Pick up cup-white and place it at the table",
            "Pick up part-1 and place it at the packing-station",
            "Go to the kitchen",
        ],
        "loss" => [
            "Pick up book-2 and place it at the packing-station",
            "Pick up box-2 and place it at the kitchen",
            "Inspect the inspection-bay",
        ],
        "gateway-restart" => [
            "Pick up box-3 and place it at the kitchen",
            "Pick up box-blue and place it at the table",
            "Go to the exit",
        ],
        _ => [
            "Pick up part-2 and place it at the table",
            "Pick up cube-red and place it at the kitchen",
            "Inspect the inspection-bay",
        ],
    }
}

/// Navigations sent with `pause-leader`'s missions so that all eight
/// agents have a task.
const LEADER_WORK: [&str; 5] = [
    "Go to the shelf-a",
    "Go to the shelf-b",
    "Go to the shelf-c",
    "Go to the shelf-d",
    "Go to the charging-dock",
];

/// The task the leader executes, waiting up to `timeout` for one.
async fn leader_task(ctx: &Ctx, timeout: Duration) -> Option<TaskId> {
    poll_until(timeout, Duration::from_millis(50), || {
        ctx.executing(Duration::from_millis(300))
            .into_iter()
            .find(|(a, _)| a == "leader-1")
            .map(|(_, t)| t)
    })
    .await
}

/// Everything a scenario acts on and observes.
struct Ctx {
    c: Compose,
    s: zenoh::Session,
    keys: FleetKeys,
    obs: Observer,
    world: WorldRecord,
    sc: Scenario,
    rng: SplitMix64,
    t0: Instant,
    /// (kind, detected ms, re-committed ms) of faults that hit an executor.
    failovers: Vec<(&'static str, f64, Option<f64>)>,
    figures: Vec<String>,
}

fn rid(id: &str) -> RobotId {
    RobotId::new(id).unwrap_or_else(|_| unreachable!("fleet ids are valid"))
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1000.0
}

impl Ctx {
    fn since(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }

    /// Agents heard within `within` and the task each says it executes.
    fn executing(&self, within: Duration) -> Vec<(String, TaskId)> {
        self.obs.with(|seen| {
            seen.states
                .values()
                .filter(|s| seen.heard_within(&s.id, within))
                .filter_map(|s| s.current_task.map(|t| (s.id.to_string(), t)))
                .collect()
        })
    }

    /// Waits up to `timeout` for at least `n` agents executing.
    async fn wait_executing(&self, n: usize, timeout: Duration) -> Vec<(String, TaskId)> {
        let deadline = Instant::now() + timeout;
        loop {
            let ex = self.executing(Duration::from_millis(300));
            if ex.len() >= n || Instant::now() >= deadline {
                return ex;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// Thaws, reconnects and starts whatever a fault left behind, then
    /// waits until all eight agents are heard and see a quorum.
    async fn ready(&self) -> Result<()> {
        let ids: Vec<&str> = FLEET.iter().map(|(id, _)| *id).collect();
        self.c.restore(&ids)?;
        let deadline = Instant::now() + Duration::from_secs(90);
        loop {
            let ok = self.obs.with(|seen| {
                FLEET.iter().all(|(id, _)| {
                    seen.heard_within(&rid(id), Duration::from_millis(500)) && seen.quorum(id)
                })
            });
            if ok {
                return Ok(());
            }
            if Instant::now() >= deadline {
                bail!("the fleet did not come back to eight agents with a quorum in 90 s");
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// When `who` was declared gone (its liveliness token withdrawn) after
    /// `since`, waiting up to `timeout`.
    async fn detected(&self, who: &str, since: Instant, timeout: Duration) -> Option<Duration> {
        poll_until(timeout, Duration::from_millis(10), || {
            self.obs.with(|seen| {
                seen.gone
                    .iter()
                    .find(|(at, id)| *at >= since && id.as_str() == who)
                    .map(|(at, _)| at.duration_since(since))
            })
        })
        .await
    }

    /// When `task` was next committed to an agent other than `from` after
    /// `since`, waiting up to `timeout`: (after, to whom).
    async fn recommitted(
        &self,
        task: TaskId,
        from: &str,
        since: Instant,
        timeout: Duration,
    ) -> Option<(Duration, String)> {
        poll_until(timeout, Duration::from_millis(10), || {
            self.obs.with(|seen| {
                seen.commits.iter().find_map(|(at, c)| {
                    (*at >= since)
                        .then(|| {
                            c.assignments
                                .iter()
                                .find(|a| a.task == task && a.agent.as_str() != from)
                                .map(|a| (at.duration_since(since), a.agent.to_string()))
                        })
                        .flatten()
                })
            })
        })
        .await
    }

    /// Prints and records fault → detected → re-committed for `who`.
    async fn failover(
        &mut self,
        kind: &'static str,
        who: &str,
        task: Option<TaskId>,
        at: Instant,
        detect_within: Duration,
    ) -> String {
        let det = self.detected(who, at, detect_within).await;
        let re = match task {
            Some(t) => self.recommitted(t, who, at, Duration::from_secs(15)).await,
            None => None,
        };
        if let (Some(d), Some(_)) = (det, task) {
            self.failovers
                .push((kind, ms(d), re.as_ref().map(|(r, _)| ms(*r))));
        }
        let det = det.map_or("not declared gone".into(), |d| {
            format!("detected {:.0} ms", ms(d))
        });
        let re = match (task, re) {
            (None, _) => "was idle, nothing to re-commit".to_string(),
            (Some(t), Some((r, to))) => format!("task {t} re-committed to {to} {:.0} ms", ms(r)),
            (Some(t), None) => format!("task {t} not re-committed within 15 s"),
        };
        format!("{kind} {who} → {det} → {re}")
    }

    async fn metrics(&self) -> Result<WorldMetrics> {
        Ok(decode(
            &query(
                &self.s,
                &self.keys.key(&Key::WorldMetrics),
                Duration::from_secs(5),
            )
            .await?,
        )?)
    }

    /// Polls the tracker for `d` (a fault's own schedule runs meanwhile):
    /// a mission's time is when its end is seen, not when a fault let go.
    async fn poll_for(&self, tr: &mut Tracker, d: Duration) {
        let until = Instant::now() + d;
        loop {
            for (text, end, took) in tr.poll(&self.s, &self.keys, &self.world, &self.sc).await {
                eprintln!(
                    "  [{:>6.1} s] mission done: {text:?} {end:?} after {took:.1} s",
                    self.since()
                );
            }
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return;
            }
            tokio::time::sleep(left.min(Duration::from_millis(300))).await;
        }
    }

    /// Polls the tracker until every mission ended or `deadline`; prints
    /// each end; what is still open then is recorded as stuck.
    async fn drive(&self, tr: &mut Tracker, deadline: Instant) {
        while !tr.open.is_empty() && Instant::now() < deadline {
            for (text, end, took) in tr.poll(&self.s, &self.keys, &self.world, &self.sc).await {
                eprintln!(
                    "  [{:>6.1} s] mission done: {text:?} {end:?} after {took:.1} s",
                    self.since()
                );
            }
            tokio::time::sleep(Duration::from_millis(300)).await;
        }
        tr.give_up(&self.s, &self.keys).await;
    }

    /// The checks every scenario ends with; returns the problems found.
    async fn verdict(
        &self,
        tr: &Tracker,
        before: &WorldMetrics,
        claims_before: usize,
        from: Instant,
    ) -> Vec<String> {
        let mut bad = Vec::new();
        for (text, end, _, _) in &tr.ends {
            if *end != End::Completed {
                bad.push(format!("{text:?}: {end:?}"));
                // What the world and the fleet did with its object.
                let story = self.world.object_story(text, self.t0);
                let obj = pick_and_place(text).map(|(o, _)| o);
                let tasks = self.obs.with(|seen| {
                    let ids: Vec<TaskId> = seen
                        .commits
                        .iter()
                        .flat_map(|(_, c)| c.tasks.iter())
                        .filter(|t| obj.is_some() && t.target.as_deref() == obj)
                        .map(|t| t.id)
                        .collect::<std::collections::BTreeSet<_>>()
                        .into_iter()
                        .collect();
                    task_record(seen, &ids, self.t0)
                });
                for l in story.iter().chain(&tasks) {
                    eprintln!("    {l}");
                }
            }
        }
        if let Err(e) = self.ready().await {
            bad.push(e.to_string());
        }
        match tables_agree(&self.s, &self.keys, Duration::from_secs(20)).await {
            Ok(n) => eprintln!("  task tables: {n} replies, identical"),
            Err(e) => bad.push(format!("task tables differ: {e}")),
        }
        bad.extend(completed_twice(&self.obs));
        bad.extend(self.world.grasped_twice(&tr.windows));
        let doubles = self.obs.with(|seen| {
            seen.double_claims
                .iter()
                .skip(claims_before)
                .map(|d| {
                    format!(
                        "[{:.1} s] {d}; the task's record: {}",
                        d.at.duration_since(self.t0).as_secs_f64(),
                        task_record(seen, &[d.task], self.t0).join("; ")
                    )
                })
                .collect::<Vec<_>>()
        });
        bad.extend(doubles);
        match self.metrics().await {
            Ok(m) => {
                let rr = m.collisions.robot_robot - before.collisions.robot_robot;
                let rs = m.collisions.robot_static - before.collisions.robot_static;
                let rh = m.collisions.robot_human - before.collisions.robot_human;
                eprintln!("  collisions robot-robot {rr}, robot-structure {rs}, a person walking into a robot {rh}");
                // Who hit what, when and where, by the world's record.
                let poses = self.world.latest();
                for h in self.world.collisions_since(from) {
                    let then = h
                        .pose
                        .map(|p| {
                            format!(
                                " at ({:.2}, {:.2}), {:.2} m/s in the last state heard",
                                p[0], p[1], p[2]
                            )
                        })
                        .unwrap_or_default();
                    let now = poses
                        .as_ref()
                        .and_then(|w| w.robots.iter().find(|r| r.id.as_str() == h.robot))
                        .map(|r| format!("; now at ({:.1}, {:.1})", r.pose.x, r.pose.y))
                        .unwrap_or_default();
                    eprintln!(
                        "    [{:>6.1} s] {} hit {}, {:.0} N{then}{now}",
                        h.at.duration_since(self.t0).as_secs_f64(),
                        h.robot,
                        h.other,
                        h.force_n
                    );
                }
                let stale = self.world.stale_stops_since(from);
                if !stale.is_empty() {
                    let longest = stale.iter().map(|s| s.2).max().unwrap_or(0);
                    let mut who: std::collections::BTreeMap<&str, usize> = Default::default();
                    for s in &stale {
                        *who.entry(s.1.as_str()).or_default() += 1;
                    }
                    eprintln!(
                        "  stale-command stops (a command's snapshot older than its gate's reaction time): {} ({who:?}), oldest snapshot {longest} ms",
                        stale.len()
                    );
                }
                if rr > 0 || rs > 0 {
                    bad.push(format!(
                        "robots collided: {rr} with robots, {rs} with the structure"
                    ));
                }
            }
            Err(e) => bad.push(format!("world metrics: {e}")),
        }
        bad
    }
}

/// Every commit and completion of `tasks` the observer saw, in order,
/// seconds after `t0`: how a task moved, for a failure report.
fn task_record(
    seen: &flotilla_tests::observer::Seen,
    tasks: &[TaskId],
    t0: Instant,
) -> Vec<String> {
    let at = |t: &Instant| t.saturating_duration_since(t0).as_secs_f64();
    let mut h: Vec<(f64, String)> = seen
        .commits
        .iter()
        .flat_map(|(t, c)| {
            c.assignments
                .iter()
                .filter(|a| tasks.contains(&a.task))
                .map(move |a| {
                    let what = c
                        .tasks
                        .iter()
                        .find(|s| s.id == a.task)
                        .map(|s| format!("{:?} {}", s.action, s.target.as_deref().unwrap_or("")))
                        .unwrap_or_default();
                    (
                        at(t),
                        format!(
                            "{what} ({}) committed to {} (ballot {})",
                            a.task, a.agent, c.ballot
                        ),
                    )
                })
        })
        .collect();
    h.extend(
        seen.dones
            .iter()
            .filter(|(_, x)| tasks.contains(&x.task))
            .map(|(t, x)| {
                (
                    at(t),
                    format!(
                        "{} done by {} (ballot {}, success {}, handed back {}): {}",
                        x.task, x.agent, x.ballot, x.success, x.handed_back, x.detail
                    ),
                )
            }),
    );
    // Agents declared gone while the tasks moved (5 s either side).
    let lo = h.iter().map(|x| x.0).fold(f64::INFINITY, f64::min) - 5.0;
    let hi = h.iter().map(|x| x.0).fold(f64::NEG_INFINITY, f64::max) + 5.0;
    h.extend(
        seen.gone
            .iter()
            .map(|(t, id)| (at(t), format!("{id} declared gone")))
            .filter(|(t, _)| *t >= lo && *t <= hi),
    );
    h.sort_by(|a, b| a.0.total_cmp(&b.0));
    h.into_iter()
        .map(|(t, l)| format!("[{t:>7.1} s] {l}"))
        .collect()
}

/// One scenario: ready, send, fault, drive, check. Returns the problems.
async fn run_scenario(ctx: &mut Ctx, name: &str, deadline: Duration) -> Result<Vec<String>> {
    let t_start = Instant::now();
    eprintln!("\n== scenario {name} [{:.0} s]", ctx.since());
    ctx.ready().await?;
    let before = ctx.metrics().await?;
    let claims_before = ctx.obs.with(|s| s.double_claims.len());
    let mut tr = Tracker::default();
    let odo_before = odometers(ctx);
    let work: &[&str] = if name == "link-cut" {
        &LINK_WORK
    } else {
        &missions_of(name)
    };
    for m in work {
        tr.send(&ctx.s, &ctx.keys, m).await?;
    }
    if name == "pause-leader" {
        // Enough work at once that the leader, the weakest mover, gets a
        // task too: every agent has one.
        for m in LEADER_WORK {
            tr.send(&ctx.s, &ctx.keys, m).await?;
        }
    }
    let until = Instant::now() + deadline;
    let mut lines = Vec::new();
    match name {
        "kill3" => {
            let ex = ctx.wait_executing(2, Duration::from_secs(30)).await;
            let mut victims: Vec<(String, Option<TaskId>)> = vec![(
                "leader-1".into(),
                ex.iter().find(|(a, _)| a == "leader-1").map(|(_, t)| *t),
            )];
            for (a, t) in &ex {
                if victims.len() < 3 && a != "leader-1" {
                    victims.push((a.clone(), Some(*t)));
                }
            }
            for (a, _) in FLEET {
                if victims.len() < 3 && !victims.iter().any(|(v, _)| v == a) {
                    victims.push((a.to_string(), None));
                }
            }
            let names: Vec<&str> = victims.iter().map(|(v, _)| v.as_str()).collect();
            let at = ctx.c.crash(&names)?;
            eprintln!(
                "  [{:>6.1} s] fault: kill -9 {:?}",
                ctx.since(),
                victims.iter().map(|(v, _)| v).collect::<Vec<_>>()
            );
            for (v, t) in victims.clone() {
                let l = ctx
                    .failover("kill -9", &v, t, at, Duration::from_secs(5))
                    .await;
                lines.push(l);
            }
            // Docker's restart policy brings them back, idle.
            let back = wait_heard(
                ctx,
                &victims.iter().map(|(v, _)| v.as_str()).collect::<Vec<_>>(),
                at,
                Duration::from_secs(60),
            )
            .await;
            lines.push(match back {
                Some(d) => format!(
                    "all three restarted by Docker and heard again {:.1} s after the kill",
                    d.as_secs_f64()
                ),
                None => "not all three came back within 60 s".into(),
            });
        }
        "pause-leader" => {
            for round in 0..3 {
                let task = leader_task(ctx, Duration::from_secs(20)).await;
                let pause = 800 + ctx.rng.below(801);
                let at = ctx.c.pause("leader-1")?;
                eprintln!(
                    "  [{:>6.1} s] fault: docker pause leader-1 for {pause} ms ({})",
                    ctx.since(),
                    if task.is_some() {
                        "executing"
                    } else {
                        "not executing: proposer"
                    }
                );
                tokio::time::sleep(Duration::from_millis(pause)).await;
                ctx.c.unpause("leader-1")?;
                let l = ctx
                    .failover("pause", "leader-1", task, at, Duration::from_millis(100))
                    .await;
                lines.push(format!("round {}: pause {pause} ms: {l}", round + 1));
                ctx.poll_for(&mut tr, Duration::from_secs(4)).await;
            }
        }
        "partition" => {
            let ex = ctx.wait_executing(1, Duration::from_secs(30)).await;
            let mut cut: Vec<(String, Option<TaskId>)> = ex
                .iter()
                .filter(|(a, _)| a.starts_with("worker-"))
                .take(2)
                .map(|(a, t)| (a.clone(), Some(*t)))
                .collect();
            for w in ["worker-1", "worker-2", "worker-3", "worker-4"] {
                if cut.len() < 2 && !cut.iter().any(|(c, _)| c == w) {
                    cut.push((w.into(), None));
                }
            }
            let moving: Vec<bool> = cut.iter().map(|(w, _)| robot_moving(ctx, w)).collect();
            let at = ctx.c.disconnect(&cut[0].0)?;
            ctx.c.disconnect(&cut[1].0)?;
            eprintln!(
                "  [{:>6.1} s] fault: docker network disconnect {} and {}",
                ctx.since(),
                cut[0].0,
                cut[1].0
            );
            for ((w, _), was) in cut.iter().zip(&moving) {
                let stop = stopped_after(ctx, w, at, Duration::from_secs(3)).await;
                // The world's own record of the stop: its command watchdog
                // fired, so many ms after the last command that arrived.
                let watchdog = ctx.world.command_timeout(w, at);
                let stale = ctx.world.stale_stop(w, at);
                let l = match (was, stop, watchdog) {
                    (false, _, _) => format!("{w} was standing when cut"),
                    (true, Some(d), Some((_, after))) => {
                        ctx.figures
                            .push(format!("figure: container_partition_stop_ms {:.0} ms", ms(d)));
                        ctx.figures.push(format!(
                            "figure: container_partition_watchdog_ms {after} ms"
                        ));
                        format!(
                            "{w}'s robot stopped by the world's command watchdog {after} ms after its last command, {:.0} ms after `docker network disconnect` was issued",
                            ms(d)
                        )
                    }
                    (true, Some(d), None) => match stale {
                        // Its last command's snapshot outlived the reaction
                        // time before the watchdog was due.
                        Some((_, age)) => format!(
                            "{w}'s robot stopped by the world {:.0} ms after the cut: its last command's snapshot was {age} ms old",
                            ms(d)
                        ),
                        None => format!(
                            "PROBLEM: {w}'s robot stopped {:.0} ms after the cut, but the world recorded neither a command timeout nor a stale command",
                            ms(d)
                        ),
                    },
                    (true, None, _) => format!("PROBLEM: {w}'s robot still moving 3 s after the cut"),
                };
                lines.push(l);
                if let (true, Some((_, after))) = (was, watchdog) {
                    // 250 ms watchdog, checked every 20 ms world step; on
                    // two cores running eleven containers a world step can
                    // be ~100 ms late (355 ms seen once in a CI-style run),
                    // so the bound is twice the watchdog, the figure the
                    // measurement.
                    if after > 500 {
                        lines.push(format!(
                            "PROBLEM: {w}'s watchdog fired {after} ms after its last command (> twice its 250 ms)"
                        ));
                    }
                }
            }
            for (w, t) in cut.clone() {
                let l = ctx.failover("cut", &w, t, at, Duration::from_secs(5)).await;
                lines.push(l);
            }
            let heal = at + Duration::from_secs(8);
            ctx.poll_for(&mut tr, heal.saturating_duration_since(Instant::now()))
                .await;
            let healed = Instant::now();
            for (w, _) in &cut {
                ctx.c.connect(w)?;
            }
            eprintln!(
                "  [{:>6.1} s] reconnected {} and {}",
                ctx.since(),
                cut[0].0,
                cut[1].0
            );
            let names: Vec<&str> = cut.iter().map(|(w, _)| w.as_str()).collect();
            lines.push(
                match wait_heard(ctx, &names, healed, Duration::from_secs(60)).await {
                    Some(d) => format!(
                        "both heard again {:.1} s after reconnecting",
                        d.as_secs_f64()
                    ),
                    None => "PROBLEM: not heard again within 60 s of reconnecting".into(),
                },
            );
        }
        "loss" => {
            let ex = ctx.wait_executing(1, Duration::from_secs(30)).await;
            let (v, task) = ex
                .first()
                .map(|(a, t)| (a.clone(), Some(*t)))
                .unwrap_or(("worker-1".into(), None));
            let at = Instant::now();
            ctx.c.loss(&v, 0.05)?;
            eprintln!(
                "  [{:>6.1} s] fault: 5 % packet loss on {v} for 30 s",
                ctx.since()
            );
            ctx.poll_for(
                &mut tr,
                Duration::from_secs(30).saturating_sub(at.elapsed()),
            )
            .await;
            ctx.c.clear_loss(&v, 0.05)?;
            let gone = ctx
                .obs
                .with(|s| s.gone.iter().any(|(t, id)| *t >= at && id.as_str() == v));
            let done = task.is_some_and(|t| ctx.obs.with(|s| s.done_by(t, &v)));
            lines.push(format!(
                "5 % loss on {v} for 30 s → {} → {}",
                if gone {
                    "declared gone at least once"
                } else {
                    "never declared gone"
                },
                match task {
                    Some(t) if done => format!("it finished its task {t} itself"),
                    Some(t) => format!("task {t} not finished by {v} within the loss window"),
                    None => "it was idle".into(),
                }
            ));
        }
        "gateway-restart" => {
            ctx.wait_executing(1, Duration::from_secs(30)).await;
            eprintln!("  [{:>6.1} s] fault: docker restart gateway", ctx.since());
            let at = ctx.c.restart("gateway")?;
            let probe = tr.open.first().map(|o| o.0);
            let mut back = None;
            while let Some(id) = probe {
                if let Ok(Some(Ok(_))) = missions::status(&ctx.s, &ctx.keys, id).await {
                    back = Some(at.elapsed());
                    break;
                }
                if at.elapsed() > Duration::from_secs(60) {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
            lines.push(match back {
                Some(d) => {
                    ctx.figures.push(format!("figure: container_gateway_back_s {:.1} s", d.as_secs_f64()));
                    format!("gateway restarted → answering for its missions again {:.1} s after the restart began", d.as_secs_f64())
                }
                None => "PROBLEM: the gateway did not answer for its missions within 60 s".into(),
            });
        }
        "quorum" => {
            ctx.wait_executing(1, Duration::from_secs(30)).await;
            let down = ["leader-1", "coordinator-1", "worker-1", "worker-2"];
            let survivors: Vec<&str> = FLEET
                .iter()
                .map(|(id, _)| *id)
                .filter(|id| !down.contains(id))
                .collect();
            let at = Instant::now();
            for d in down {
                ctx.c.kill(d)?;
            }
            eprintln!(
                "  [{:>6.1} s] fault: docker kill {down:?} (weight 5.5 of 9.5 down)",
                ctx.since()
            );
            let said = wait_state(ctx, &survivors, Duration::from_secs(10), |s| !s.quorum).await;
            lines.push(match said {
                Some(_) => format!(
                    "every survivor says no quorum {:.0} ms after the kill",
                    ms(at.elapsed())
                ),
                None => "PROBLEM: the survivors did not all report no quorum within 10 s".into(),
            });
            let quiet_from = Instant::now();
            let late = tr
                .send(&ctx.s, &ctx.keys, "Go to the charging-dock")
                .await?;
            lines.push(format!(
                "a mission sent during the outage: {}",
                if late.is_some() {
                    "accepted, pending"
                } else {
                    "refused"
                }
            ));
            ctx.poll_for(&mut tr, Duration::from_secs(10)).await;
            let during = ctx
                .obs
                .with(|s| s.commits.iter().filter(|(t, _)| *t >= quiet_from).count());
            lines.push(format!("commits during 10 s without quorum: {during}"));
            if during > 0 {
                lines.push("PROBLEM: something was committed without a quorum".into());
            }
            let returned = ctx.c.start("worker-1")?;
            eprintln!(
                "  [{:>6.1} s] worker-1 started again (weight 5.0 of 9.5 up)",
                ctx.since()
            );
            let mut with_w1 = survivors.clone();
            with_w1.push("worker-1");
            let q = wait_state(ctx, &with_w1, Duration::from_secs(60), |s| s.quorum).await;
            let first = wait_commit(ctx, returned, Duration::from_secs(60)).await;
            lines.push(format!(
                "worker-1 back → quorum {} → first commit {}",
                q.map_or("not regained in 60 s".into(), |_| format!(
                    "regained {:.1} s after its start",
                    returned.elapsed().as_secs_f64()
                )),
                first.map_or("none within 60 s".into(), |d| format!(
                    "{:.1} s after its start",
                    d.as_secs_f64()
                ))
            ));
            if let Some(d) = first {
                ctx.figures.push(format!(
                    "figure: container_quorum_back_commit_s {:.1} s",
                    d.as_secs_f64()
                ));
            }
            for d in &down[1..] {
                if *d != "worker-1" {
                    ctx.c.start(d)?;
                }
            }
            ctx.c.start("leader-1")?;
        }
        "link-cut" => {
            // Site-b meets site-a only through the routers.
            let a_ip = ctx.c.address("router", "site-a")?;
            for target in ["router", a_ip.as_str()] {
                let probe = format!("exec 3<>/dev/tcp/{target}/7447");
                lines.push(
                    match ctx
                        .c
                        .exec("worker-3", &["timeout", "3", "bash", "-c", &probe])
                    {
                        Ok(_) => format!(
                            "PROBLEM: worker-3 (site-b) opened {target}:7447 of site-a directly"
                        ),
                        Err(_) => format!(
                            "worker-3 (site-b) cannot open {target}:7447 of site-a directly"
                        ),
                    },
                );
            }
            let b_task = poll_until(Duration::from_secs(30), Duration::from_millis(50), || {
                ctx.executing(Duration::from_millis(300))
                    .into_iter()
                    .find(|(a, _)| SITE_B.contains(&a.as_str()))
            })
            .await;
            let Some((b_agent, _)) = b_task.clone() else {
                lines.push("PROBLEM: no site-b agent was given a task within 30 s".into());
                ctx.drive(&mut tr, until).await;
                return finish(ctx, name, t_start, &tr, lines, &before, claims_before).await;
            };
            // Let it drive a while: the world (site-a) moves its robot on
            // commands that crossed the link.
            ctx.poll_for(&mut tr, Duration::from_secs(3)).await;
            let ex: Vec<(String, TaskId)> = ctx
                .executing(Duration::from_millis(300))
                .into_iter()
                .filter(|(a, _)| SITE_B.contains(&a.as_str()))
                .collect();
            let moving: Vec<(String, bool)> = SITE_B
                .iter()
                .map(|a| (a.to_string(), robot_moving(ctx, a)))
                .collect();
            let at = ctx.c.disconnect_from("router-b", "link")?;
            eprintln!(
                "  [{:>6.1} s] fault: docker network disconnect router-b from the link ({} executing on site-b, {b_agent} first)",
                ctx.since(),
                ex.len()
            );
            for (a, was) in &moving {
                if !was {
                    continue;
                }
                let stop = stopped_after(ctx, a, at, Duration::from_secs(4)).await;
                let watchdog = ctx.world.command_timeout(a, at);
                lines.push(match (stop, watchdog) {
                    (Some(d), Some((_, after))) => {
                        ctx.figures
                            .push(format!("figure: container_link_cut_stop_ms {:.0} ms", ms(d)));
                        format!(
                            "{a}'s robot stopped by the world's command watchdog {after} ms after its last command, {:.0} ms after the link was cut",
                            ms(d)
                        )
                    }
                    (Some(d), None) => format!(
                        "{a}'s robot stopped {:.0} ms after the cut (its agent stopped it: stale world)",
                        ms(d)
                    ),
                    (None, _) => {
                        format!("PROBLEM: {a}'s robot still moving 4 s after the link was cut")
                    }
                });
            }
            // One task per agent: a task of site-b waits for a free
            // site-a agent, so a re-commit's delay is capacity, not only
            // failover, when all of site-a is busy.
            let busy = ctx
                .executing(Duration::from_millis(300))
                .iter()
                .filter(|(a, _)| !SITE_B.contains(&a.as_str()))
                .count();
            lines.push(format!(
                "site-a agents executing a task of their own at the cut: {busy} of 4"
            ));
            for (a, t) in ex {
                let l = ctx
                    .failover("link cut", &a, Some(t), at, Duration::from_secs(5))
                    .await;
                lines.push(l);
            }
            let heal = at + Duration::from_secs(8);
            ctx.poll_for(&mut tr, heal.saturating_duration_since(Instant::now()))
                .await;
            let healed = Instant::now();
            ctx.c.connect_to("router-b", "link")?;
            eprintln!("  [{:>6.1} s] link back", ctx.since());
            lines.push(
                match wait_heard(ctx, &SITE_B, healed, Duration::from_secs(60)).await {
                    Some(d) => format!(
                        "site-b's four agents heard again {:.1} s after the link came back",
                        d.as_secs_f64()
                    ),
                    None => {
                        "PROBLEM: site-b not heard again within 60 s of the link's return".into()
                    }
                },
            );
        }
        other => bail!(
            "unknown scenario {other:?} (known: {}, {})",
            SCENARIOS.join(", "),
            SITE_SCENARIOS.join(", ")
        ),
    }
    ctx.drive(&mut tr, until).await;
    if name == "link-cut" {
        let after = odometers(ctx);
        let moved: Vec<String> = SITE_B
            .iter()
            .filter_map(|a| {
                let d = after.get(*a)? - odo_before.get(*a).copied().unwrap_or(0.0);
                (d > 0.5).then(|| format!("{a} {d:.1} m"))
            })
            .collect();
        lines.push(if moved.is_empty() {
            "PROBLEM: no site-b robot moved: nothing crossed the link".into()
        } else {
            format!(
                "site-b robots driven across the link, by the world's odometers: {}",
                moved.join(", ")
            )
        });
    }
    finish(ctx, name, t_start, &tr, lines, &before, claims_before).await
}

/// A scenario's end: its missions' ends, the verdict, the report.
async fn finish(
    ctx: &mut Ctx,
    name: &str,
    t_start: Instant,
    tr: &Tracker,
    mut lines: Vec<String>,
    before: &WorldMetrics,
    claims_before: usize,
) -> Result<Vec<String>> {
    for (text, end, took, _) in &tr.ends {
        lines.push(format!("mission {text:?}: {end:?} after {took:.1} s"));
    }
    let mut bad = ctx.verdict(tr, before, claims_before, t_start).await;
    bad.extend(
        lines
            .iter()
            .filter_map(|l| l.strip_prefix("PROBLEM: ").map(str::to_string)),
    );
    println!("\n### {name} ({:.0} s)", t_start.elapsed().as_secs_f64());
    for l in &lines {
        println!("  {l}");
    }
    println!(
        "  → {}",
        if bad.is_empty() {
            "PASS".to_string()
        } else {
            format!("FAIL: {}", bad.join("; "))
        }
    );
    Ok(bad)
}

/// Whether `robot` moves in the latest world state (m/s, rad/s > 0.02).
fn robot_moving(ctx: &Ctx, robot: &str) -> bool {
    ctx.obs.with(|seen| {
        seen.world.as_ref().is_some_and(|w| {
            w.robots.iter().any(|r| {
                r.id.as_str() == robot
                    && (r.twist.vx.hypot(r.twist.vy) > 0.02 || r.twist.wz.abs() > 0.02)
            })
        })
    })
}

/// How long after `at` the world first shows `robot` standing still.
async fn stopped_after(ctx: &Ctx, robot: &str, at: Instant, timeout: Duration) -> Option<Duration> {
    loop {
        if !robot_moving(ctx, robot) {
            return Some(at.elapsed());
        }
        if at.elapsed() >= timeout {
            return None;
        }
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

/// How long after `since` every agent of `ids` has been heard (a state
/// newer than `since`), waiting up to `timeout`.
async fn wait_heard(
    ctx: &Ctx,
    ids: &[&str],
    since: Instant,
    timeout: Duration,
) -> Option<Duration> {
    poll_until(timeout, Duration::from_millis(50), || {
        ctx.obs
            .with(|s| ids.iter().all(|id| s.heard_since(&rid(id), since)))
            .then(|| since.elapsed())
    })
    .await
}

/// Waits until every agent of `ids` is heard (within 500 ms) with a
/// state satisfying `f`.
async fn wait_state(
    ctx: &Ctx,
    ids: &[&str],
    timeout: Duration,
    f: impl Fn(&flotilla_protocol::alloc::AgentState) -> bool,
) -> Option<Duration> {
    let t = Instant::now();
    poll_until(timeout, Duration::from_millis(50), || {
        ctx.obs
            .with(|seen| {
                ids.iter().all(|id| {
                    let r = rid(id);
                    seen.heard_within(&r, Duration::from_millis(500))
                        && seen.states.get(&r).is_some_and(&f)
                })
            })
            .then(|| t.elapsed())
    })
    .await
}

/// How long after `since` the first commit with an assignment came.
async fn wait_commit(ctx: &Ctx, since: Instant, timeout: Duration) -> Option<Duration> {
    poll_until(timeout, Duration::from_millis(50), || {
        ctx.obs.with(|s| {
            s.commits
                .iter()
                .find(|(t, c)| *t >= since && !c.assignments.is_empty())
                .map(|(t, _)| t.duration_since(since))
        })
    })
    .await
}

/// The soak: random missions, one random fault at a time.
async fn soak(ctx: &mut Ctx, cli: &Cli) -> Result<Vec<String>> {
    ctx.ready().await?;
    let before = ctx.metrics().await?;
    let mut tr = Tracker::default();
    let mut mrng = SplitMix64::new(cli.seed);
    let soak_from = Instant::now();
    let send_until = soak_from + Duration::from_secs_f64(cli.minutes * 60.0);
    let gap = |rng: &mut SplitMix64| {
        Duration::from_secs_f64(cli.fault_every_s * (0.5 + rng.below(1000) as f64 / 1000.0))
    };
    let mut next = Instant::now() + gap(&mut ctx.rng);
    let mut faults = 0;
    let mut lines = Vec::new();
    while Instant::now() < send_until {
        while tr.open.len() < 3 {
            let text = fleet_sim::soak::random_mission(&ctx.sc, &mut mrng);
            tr.send(&ctx.s, &ctx.keys, &text).await?;
        }
        for (text, end, took) in tr.poll(&ctx.s, &ctx.keys, &ctx.world, &ctx.sc).await {
            eprintln!(
                "  [{:>6.0} s] {:>3} done: {text:?} {end:?} after {took:.1} s",
                ctx.since(),
                tr.ends.len()
            );
        }
        if Instant::now() >= next {
            faults += 1;
            let l = soak_fault(ctx, &mut tr).await?;
            eprintln!("  [{:>6.0} s] fault {faults}: {l}", ctx.since());
            lines.push(l);
            ctx.ready().await?;
            next = Instant::now() + gap(&mut ctx.rng);
        }
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
    let drain = Instant::now() + Duration::from_secs_f64(cli.deadline_minutes * 60.0);
    ctx.drive(&mut tr, drain).await;
    let mut bad = ctx.verdict(&tr, &before, 0, soak_from).await;
    let accepted = tr.ends.len() - tr.count(|e| matches!(e, End::Refused(_)));
    let completed = tr.count(|e| *e == End::Completed);
    println!("\n### soak seed {} ({} faults)", cli.seed, faults);
    for l in &lines {
        println!("  {l}");
    }
    println!("  completed {completed} of {accepted} accepted missions");
    ctx.figures
        .push(format!("figure: container_soak_faults {faults} count"));
    ctx.figures.push(format!(
        "figure: container_soak_completed {completed} count"
    ));
    ctx.figures
        .push(format!("figure: container_soak_accepted {accepted} count"));
    bad.retain(|b| !b.contains(": Refused("));
    Ok(bad)
}

/// One random fault of the soak, applied and undone; what happened.
async fn soak_fault(ctx: &mut Ctx, tr: &mut Tracker) -> Result<String> {
    let ex = ctx.executing(Duration::from_millis(300));
    let ids: Vec<&str> = FLEET.iter().map(|(id, _)| *id).collect();
    let (victim, task) = if !ex.is_empty() && ctx.rng.below(4) > 0 {
        let (a, t) = &ex[ctx.rng.below(ex.len() as u64) as usize];
        (a.clone(), Some(*t))
    } else {
        (
            ids[ctx.rng.below(ids.len() as u64) as usize].to_string(),
            None,
        )
    };
    let at = Instant::now();
    Ok(match ctx.rng.below(10) {
        0..=2 => {
            let at = ctx.c.crash(&[&victim])?;
            ctx.failover("kill -9", &victim, task, at, Duration::from_secs(5))
                .await
        }
        3..=5 => {
            let pause = 800 + ctx.rng.below(801);
            let at = ctx.c.pause(&victim)?;
            tokio::time::sleep(Duration::from_millis(pause)).await;
            ctx.c.unpause(&victim)?;
            let l = ctx
                .failover("pause", &victim, task, at, Duration::from_millis(100))
                .await;
            format!("{pause} ms {l}")
        }
        6..=7 => {
            let hold = 2000 + ctx.rng.below(3001);
            let at = ctx.c.disconnect(&victim)?;
            let l = ctx
                .failover("cut", &victim, task, at, Duration::from_millis(hold))
                .await;
            tokio::time::sleep(
                (at + Duration::from_millis(hold)).saturating_duration_since(Instant::now()),
            )
            .await;
            ctx.c.connect(&victim)?;
            format!("{hold} ms {l}")
        }
        8 => {
            ctx.c.loss(&victim, 0.05)?;
            ctx.poll_for(tr, Duration::from_secs(30).saturating_sub(at.elapsed()))
                .await;
            ctx.c.clear_loss(&victim, 0.05)?;
            format!("5 % loss on {victim} for 30 s")
        }
        _ => {
            ctx.c.restart("gateway")?;
            "gateway restarted".to_string()
        }
    })
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> Result<()> {
    let cli = Cli::parse();
    let known: &[&str] = if cli.sites == 2 {
        &SITE_SCENARIOS
    } else {
        &SCENARIOS
    };
    let names: Vec<String> = if cli.scenarios == "all" {
        known.iter().map(|s| s.to_string()).collect()
    } else {
        cli.scenarios
            .split(',')
            .map(|s| s.trim().to_string())
            .collect()
    };
    for n in &names {
        if !known.contains(&n.as_str()) {
            bail!(
                "unknown scenario {n:?} for {} site(s) (known: {})",
                cli.sites,
                known.join(", ")
            );
        }
    }
    if cli.soak && cli.sites == 2 {
        bail!("--soak runs on one site (--sites 1)");
    }
    if !flotilla_tests::compose::available() {
        bail!("container-chaos needs a Docker engine and docker-compose on this machine");
    }
    let file = scenario("warehouse.json");
    let sc = sim_world::scenario_file::load(&file)
        .with_context(|| format!("loading {}", file.display()))?;
    let t0 = Instant::now();
    eprintln!(
        "== bringing the compose fleet up (project {}, port {}, fleet {}, {} site(s))",
        cli.project, cli.port, cli.fleet, cli.sites
    );
    let c = Compose::up_sites(&cli.project, cli.port, &cli.fleet, cli.sites)?;
    let up_s = t0.elapsed().as_secs_f64();
    let keys = FleetKeys::new(FleetName::new(cli.fleet.clone())?);
    let s = session_as(
        &c.endpoint(),
        &cli.fleet,
        OPERATOR_USER,
        &c.operator_password(),
    )
    .await?;
    let obs = Observer::new(&s, &keys).await?;
    let world = WorldRecord::new(&s, &keys).await?;
    let mut ctx = Ctx {
        c,
        s,
        keys,
        obs,
        world,
        sc,
        rng: SplitMix64::new(cli.seed ^ 0x0c0f_fee5),
        t0,
        failovers: Vec::new(),
        figures: vec![format!("figure: container_up_s {up_s:.0} s")],
    };
    let deadline = Duration::from_secs_f64(cli.deadline_minutes * 60.0);
    let mut failed = Vec::new();
    if cli.soak {
        eprintln!(
            "chaos soak seed {} (replay: deploy/chaos.sh --seed {} --minutes {})",
            cli.seed, cli.seed, cli.minutes
        );
        let bad = soak(&mut ctx, &cli).await?;
        if !bad.is_empty() {
            failed.push(format!("soak seed {}: {}", cli.seed, bad.join("; ")));
        }
    } else {
        for n in &names {
            let started = Instant::now();
            let bad = match run_scenario(&mut ctx, n, deadline).await {
                Ok(b) => b,
                Err(e) => vec![format!("{e:#}")],
            };
            ctx.figures.push(format!(
                "figure: container_{}_s {:.0} s",
                n.replace('-', "_"),
                started.elapsed().as_secs_f64()
            ));
            if !bad.is_empty() {
                for svc in ["gateway", "leader-1"] {
                    eprintln!("--- last log lines of {svc}\n{}", ctx.c.logs(svc, 20));
                }
                failed.push(format!("{n}: {}", bad.join("; ")));
            }
        }
    }
    println!();
    for kind in ["kill -9", "pause", "cut", "link cut"] {
        let det: Vec<f64> = ctx
            .failovers
            .iter()
            .filter(|f| f.0 == kind)
            .map(|f| f.1)
            .collect();
        let re: Vec<f64> = ctx
            .failovers
            .iter()
            .filter(|f| f.0 == kind)
            .filter_map(|f| f.2)
            .collect();
        if det.is_empty() {
            continue;
        }
        let k = kind.replace("kill -9", "crash").replace(' ', "_");
        println!(
            "figure: container_{k}_detect_p50 {:.0} ms",
            percentile(&det, 50.0)
        );
        println!(
            "figure: container_{k}_detect_max {:.0} ms",
            percentile(&det, 100.0)
        );
        if !re.is_empty() {
            println!(
                "figure: container_{k}_recommit_p50 {:.0} ms",
                percentile(&re, 50.0)
            );
            println!(
                "figure: container_{k}_recommit_max {:.0} ms",
                percentile(&re, 100.0)
            );
        }
        println!("figure: container_{k}_samples {} count", det.len());
    }
    for f in &ctx.figures {
        println!("{f}");
    }
    println!(
        "figure: container_wall_s {:.0} s",
        t0.elapsed().as_secs_f64()
    );
    if !failed.is_empty() {
        bail!("container chaos failed: {}", failed.join(" | "));
    }
    println!("container chaos: all passed");
    Ok(())
}
