//! `fleet-bench`: the allocation benchmark. Starts sim-world (tiny
//! scenario) and the eight agents as real processes on loopback, then
//!
//! 1. runs `--kills` failovers: a manipulation task is committed, its
//!    executor is killed with SIGKILL while driving, and the time to the
//!    task's re-commit to another agent is measured; the killed agent is
//!    restarted and the task completed before the next kill (a task that
//!    finishes before its executor could be killed is tried again); then
//!    `--stops` failovers the same way for a crash *without* socket close:
//!    the executor is frozen with SIGSTOP (its TCP connections stay open,
//!    so only the Zenoh lease can tell it is gone), resumed with SIGCONT
//!    once its task is re-committed — it must not go on with it;
//! 2. runs `--rounds` allocation rounds: each announces a batch of 1..=3
//!    navigation tasks to distinct places once enough agents are idle, and
//!    measures announce → commit latency (at this observer), the committed
//!    total cost against the brute-force optimum of the agents' own bids,
//!    and the protocol messages (`alloc/**`) per committed task.
//!
//! 3. runs `--busy-rounds` rounds under load: a task is announced as soon
//!    as one agent is free, while the earlier rounds' tasks keep the
//!    others executing (their states, bids refused as busy, Done messages
//!    all in flight), and announce → commit is measured the same way.
//!
//! Prints a table and `figure: <name> <value> <unit>` lines. Needs the
//! release binaries: `cargo build --release --workspace` first.

use anyhow::{bail, Context, Result};
use clap::Parser;
use flotilla_protocol::alloc::{Action, AgentStatus, Capability, TaskSpec};
use flotilla_protocol::ids::{FleetName, TaskId};
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::scenario::Scenario;
use flotilla_tests::observer::{Observer, Seen};
use flotilla_tests::{
    announce, brute_optimum, percentile, session, task, unique_fleet, wait_all_quorum, wait_for,
    Fleet,
};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Run the Flotilla allocation benchmark.
#[derive(Debug, Parser)]
#[command(about)]
struct Cli {
    /// Allocation rounds (each one announce → one commit).
    #[arg(long, default_value_t = 200)]
    rounds: usize,
    /// kill -9 → re-commit measurements.
    #[arg(long, default_value_t = 20)]
    kills: usize,
    /// SIGSTOP → re-commit measurements (a crash without socket close).
    #[arg(long, default_value_t = 20)]
    stops: usize,
    /// Largest batch per round (batches cycle 1, 2, …, this).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=6))]
    max_batch: u8,
    /// Seed of the place choice.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Rounds under load: one task announced as soon as one agent is free,
    /// while the tasks of the rounds before keep the others driving.
    #[arg(long, default_value_t = 0)]
    busy_rounds: usize,
}

/// Reachable places of the tiny scenario.
const PLACES: [&str; 7] = [
    "shelf-a",
    "packing-station",
    "kitchen",
    "table",
    "inspection-bay",
    "exit",
    "charging-dock",
];

/// Places for the failover tasks (far enough that the executor is still
/// driving when it is killed).
const FAR: [&str; 5] = [
    "exit",
    "kitchen",
    "packing-station",
    "charging-dock",
    "table",
];

struct Lcg(u64);
impl Lcg {
    fn next(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) % n as u64) as usize
    }
}

/// Agents free for a new task: idle in their last state, and not holding a
/// task committed since (states lag commits by up to a state period).
fn idle(seen: &Seen, fleet: &Fleet) -> usize {
    let mut holding: std::collections::BTreeMap<TaskId, &str> = Default::default();
    for (_, c) in &seen.commits {
        for a in &c.assignments {
            holding.insert(a.task, a.agent.as_str());
        }
    }
    for (_, d) in &seen.dones {
        holding.remove(&d.task);
    }
    seen.states
        .values()
        .filter(|st| {
            fleet.agents.contains_key(st.id.as_str())
                && st.status == AgentStatus::Idle
                && st.quorum
                && st.current_task.is_none()
                && !holding.values().any(|a| *a == st.id.as_str())
        })
        .count()
}

fn commits_of(seen: &Seen, t: TaskId, after: usize) -> Option<(Instant, String)> {
    seen.commits.iter().skip(after).find_map(|(at, c)| {
        c.assignments
            .iter()
            .find(|a| a.task == t)
            .map(|a| (*at, a.agent.to_string()))
    })
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> Result<()> {
    let cli = Cli::parse();
    let name = unique_fleet("bench");
    eprintln!("starting sim-world and eight agents (fleet {name})");
    // The tiny scenario with battery drain off: a round then measures the
    // protocol, not robots that must charge first (battery rules have
    // their own tests).
    let mut doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(
        flotilla_tests::scenario("tiny.json"),
    )?)?;
    doc["battery"]["idle_per_s"] = serde_json::json!(0.0);
    doc["battery"]["per_metre"] = serde_json::json!(0.0);
    let bench_scenario =
        flotilla_tests::workspace_root().join(format!("target/test-logs/{name}.json"));
    std::fs::create_dir_all(bench_scenario.parent().context("no parent")?)?;
    std::fs::write(&bench_scenario, serde_json::to_string_pretty(&doc)?)?;
    let mut fleet = Fleet::start(&bench_scenario.display().to_string(), &name)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let s = session(&fleet.sim.endpoint, &name).await?;
    let obs = Observer::new(&s, &keys).await?;
    // Every protocol message, by family.
    let counts: Arc<Mutex<BTreeMap<String, u64>>> = Arc::default();
    let c = counts.clone();
    let k = keys.clone();
    let _count = s
        .declare_subscriber(keys.all_alloc())
        .callback(move |x| {
            let family = match k.parse(x.key_expr().as_str()) {
                Ok(Key::AllocTasks) => "tasks",
                Ok(Key::AllocBid(_)) => "bids",
                Ok(Key::AllocProposal) => "proposals",
                Ok(Key::AllocVote(_)) => "votes",
                Ok(Key::AllocCommit) => "commits",
                Ok(Key::AllocDone) => "dones",
                Ok(Key::AllocTable(_)) => "tables",
                _ => "other",
            };
            *c.lock()
                .unwrap_or_else(|e| e.into_inner())
                .entry(family.to_string())
                .or_default() += 1;
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    wait_all_quorum(&obs).await?;

    // 1. kill -9 → re-commit, then SIGSTOP → re-commit.
    let scenario = Scenario::from_json(&std::fs::read_to_string(flotilla_tests::scenario(
        "tiny.json",
    ))?)?;
    let mut failovers: Vec<(&str, Vec<f64>)> = Vec::new();
    for (crash, wanted) in [("kill -9", cli.kills), ("SIGSTOP", cli.stops)] {
        eprintln!("{wanted} {crash} failovers");
        let mut recommit_ms = Vec::new();
        let mut skipped = 0usize;
        let mut i = 0;
        while recommit_ms.len() < wanted && skipped < wanted {
            i += 1;
            wait_for("two idle agents", Duration::from_secs(120), || {
                obs.with(|seen| (idle(seen, &fleet) >= 2).then_some(()))
            })
            .await?;
            // The far place farthest from every robot, so the executor is
            // still driving when it is killed.
            let place = obs.with(|seen| {
                let robots: Vec<[f32; 2]> = seen
                    .world
                    .as_ref()
                    .map(|w| w.robots.iter().map(|r| [r.pose.x, r.pose.y]).collect())
                    .unwrap_or_default();
                FAR.iter()
                    .filter_map(|name| scenario.location(name).map(|l| (*name, l.pose)))
                    .map(|(name, p)| {
                        let near = robots
                            .iter()
                            .map(|r| (r[0] - p[0]).hypot(r[1] - p[1]))
                            .fold(f32::INFINITY, f32::min);
                        (name, near)
                    })
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(name, _)| name)
                    .unwrap_or(FAR[i % FAR.len()])
            });
            let t = task(
                Action::Navigate,
                place,
                Capability::ObjectManipulation,
                vec![],
            );
            let n0 = obs.with(|seen| seen.commits.len());
            announce(&s, &keys, std::slice::from_ref(&t)).await?;
            let (_, victim) = wait_for("the task committed", Duration::from_secs(10), || {
                obs.with(|seen| commits_of(seen, t.id, n0))
            })
            .await?;
            let driving = wait_for("its executor driving", Duration::from_secs(10), || {
                obs.with(|seen| {
                    if seen.dones.iter().any(|(_, d)| d.task == t.id) {
                        return Some(false);
                    }
                    seen.states
                        .values()
                        .any(|st| st.id.as_str() == victim && st.current_task == Some(t.id))
                        .then_some(true)
                })
            })
            .await;
            match driving {
                Ok(true) => {}
                Ok(false) => {
                    eprintln!(
                        "  {crash} {:>2}: {victim} finished before it could be stopped; again",
                        i + 1
                    );
                    skipped += 1;
                    continue;
                }
                Err(e) => {
                    let st = obs.with(|seen| {
                        seen.states
                            .values()
                            .find(|st| st.id.as_str() == victim)
                            .map(|st| {
                                format!(
                                    "{:?} task {:?} battery {:.2}",
                                    st.status, st.current_task, st.battery
                                )
                            })
                    });
                    bail!("{e}: {victim} is {st:?}");
                }
            }
            let n1 = obs.with(|seen| seen.commits.len());
            let t0 = Instant::now();
            if crash == "kill -9" {
                fleet.kill(&victim)?;
            } else {
                fleet.signal(&victim, "STOP")?;
            }
            let (at, heir) = wait_for("the re-commit", Duration::from_secs(10), || {
                obs.with(|seen| commits_of(seen, t.id, n1))
            })
            .await?;
            if heir == victim {
                bail!("{victim} re-committed to itself while dead");
            }
            recommit_ms.push((at - t0).as_secs_f64() * 1e3);
            eprintln!(
                "  {crash} {:>2}/{wanted}: {victim} → {heir} in {:.0} ms",
                recommit_ms.len(),
                recommit_ms.last().copied().unwrap_or_default()
            );
            if crash == "kill -9" {
                fleet.start_agent(&victim)?;
            } else {
                // Resumed: its task is another's now; it must drop it (the
                // observer fails the bench if both claim it).
                fleet.signal(&victim, "CONT")?;
            }
            wait_for("the task done", Duration::from_secs(90), || {
                obs.with(|seen| seen.done_by(t.id, &heir).then_some(()))
            })
            .await
            .context("the re-committed task did not complete")?;
            wait_for("the restarted agent back", Duration::from_secs(30), || {
                obs.with(|seen| seen.quorum(&victim).then_some(()))
            })
            .await?;
        }
        failovers.push((crash, recommit_ms));
    }

    // 2. Allocation rounds.
    eprintln!("{} allocation rounds", cli.rounds);
    let mut rng = Lcg(cli.seed);
    let mut latency_ms = Vec::new();
    let mut gaps = Vec::new();
    let mut committed = 0usize;
    counts.lock().unwrap_or_else(|e| e.into_inner()).clear();
    let started = Instant::now();
    for round in 0..cli.rounds {
        let k = 1 + round % cli.max_batch as usize;
        wait_for(
            &format!("{k} idle agents (round {round})"),
            Duration::from_secs(120),
            || obs.with(|seen| (idle(seen, &fleet) >= k).then_some(())),
        )
        .await?;
        let mut places: Vec<&str> = Vec::new();
        while places.len() < k {
            let p = PLACES[rng.next(PLACES.len())];
            if !places.contains(&p) {
                places.push(p);
            }
        }
        let batch: Vec<TaskSpec> = places
            .iter()
            .map(|p| task(Action::Navigate, p, Capability::Mobility, vec![]))
            .collect();
        let n0 = obs.with(|seen| seen.commits.len());
        let t0 = Instant::now();
        announce(&s, &keys, &batch).await?;
        let at = wait_for(
            &format!("commit of round {round}"),
            Duration::from_secs(10),
            || {
                obs.with(|seen| {
                    let ats: Option<Vec<Instant>> = batch
                        .iter()
                        .map(|t| commits_of(seen, t.id, n0).map(|(at, _)| at))
                        .collect();
                    ats.and_then(|v| v.into_iter().max())
                })
            },
        )
        .await?;
        latency_ms.push((at - t0).as_secs_f64() * 1e3);
        committed += batch.len();
        // Cost against the optimum of the bids for exactly this ready set.
        let mut ready: Vec<TaskId> = batch.iter().map(|t| t.id).collect();
        ready.sort();
        let (costs, got) = obs.with(|seen| {
            // The bids the proposer could have used: those in before the
            // first commit of the batch.
            let first = seen
                .commits
                .iter()
                .skip(n0)
                .find(|(_, c)| c.assignments.iter().any(|a| ready.contains(&a.task)))
                .map(|(t, _)| *t);
            let (costs, _) = seen.bid_costs_before(&ready, first);
            let got: f64 = seen
                .commits
                .iter()
                .skip(n0)
                .flat_map(|(_, c)| c.assignments.iter())
                .filter(|a| ready.contains(&a.task))
                .map(|a| a.cost)
                .sum();
            (costs, got)
        });
        let (n, best) = brute_optimum(&costs);
        if n == batch.len() && best > 0.0 {
            gaps.push((got - best) / best * 100.0);
        }
        if (round + 1) % 20 == 0 {
            eprintln!(
                "  round {:>4}/{}: commit p50 {:.1} ms, {:.0} s elapsed",
                round + 1,
                cli.rounds,
                percentile(&latency_ms, 50.0),
                started.elapsed().as_secs_f64()
            );
        }
    }
    let msgs = counts.lock().unwrap_or_else(|e| e.into_inner()).clone();
    let total_msgs: u64 = msgs.values().sum();

    // 3. Rounds under load.
    let mut busy_ms = Vec::new();
    let mut executing = Vec::new();
    if cli.busy_rounds > 0 {
        eprintln!("{} rounds under load", cli.busy_rounds);
    }
    for round in 0..cli.busy_rounds {
        wait_for(
            &format!("an idle agent (round {round} under load)"),
            Duration::from_secs(120),
            || obs.with(|seen| (idle(seen, &fleet) >= 1).then_some(())),
        )
        .await?;
        let busy = obs.with(|seen| {
            seen.states
                .values()
                .filter(|st| {
                    fleet.agents.contains_key(st.id.as_str()) && st.status == AgentStatus::Executing
                })
                .count()
        });
        executing.push(busy as f64);
        let p = FAR[rng.next(FAR.len())];
        let t = task(Action::Navigate, p, Capability::Mobility, vec![]);
        let n0 = obs.with(|seen| seen.commits.len());
        let t0 = Instant::now();
        announce(&s, &keys, std::slice::from_ref(&t)).await?;
        let (at, _) = wait_for(
            &format!("commit of round {round} under load"),
            Duration::from_secs(10),
            || obs.with(|seen| commits_of(seen, t.id, n0)),
        )
        .await?;
        busy_ms.push((at - t0).as_secs_f64() * 1e3);
        if (round + 1) % 20 == 0 {
            eprintln!(
                "  round {:>4}/{} under load: commit p50 {:.1} ms, {} executing",
                round + 1,
                cli.busy_rounds,
                percentile(&busy_ms, 50.0),
                busy
            );
        }
    }

    let doubles = obs.with(|seen| seen.double_claims.len());

    println!();
    println!("| figure | value |");
    println!("|---|---|");
    println!(
        "| rounds / tasks committed | {} / {committed} |",
        latency_ms.len()
    );
    println!(
        "| announce → commit p50 / p99 / max | {:.1} / {:.1} / {:.1} ms |",
        percentile(&latency_ms, 50.0),
        percentile(&latency_ms, 99.0),
        percentile(&latency_ms, 100.0)
    );
    println!(
        "| alloc messages per committed task | {:.1} ({}) |",
        total_msgs as f64 / committed.max(1) as f64,
        msgs.iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "| cost gap to optimum mean / max (over {} batches) | {:.3} / {:.3} % |",
        gaps.len(),
        gaps.iter().sum::<f64>() / gaps.len().max(1) as f64,
        percentile(&gaps, 100.0)
    );
    for (crash, ms) in failovers.iter().filter(|(_, ms)| !ms.is_empty()) {
        println!(
            "| {crash} → re-commit p50 / p99 (over {}) | {:.0} / {:.0} ms |",
            ms.len(),
            percentile(ms, 50.0),
            percentile(ms, 99.0)
        );
    }
    if !busy_ms.is_empty() {
        println!(
            "| under load: announce → commit p50 / p99 (over {}; agents executing at announce, median {:.0}) | {:.1} / {:.1} ms |",
            busy_ms.len(),
            percentile(&executing, 50.0),
            percentile(&busy_ms, 50.0),
            percentile(&busy_ms, 99.0)
        );
    }
    println!("| double executors seen | {doubles} |");
    println!();
    println!("figure: commit_p50 {:.1} ms", percentile(&latency_ms, 50.0));
    println!("figure: commit_p99 {:.1} ms", percentile(&latency_ms, 99.0));
    println!(
        "figure: messages_per_task {:.1} msgs",
        total_msgs as f64 / committed.max(1) as f64
    );
    println!("figure: cost_gap_max {:.3} %", percentile(&gaps, 100.0));
    for (crash, ms) in failovers.iter().filter(|(_, ms)| !ms.is_empty()) {
        let tag = if *crash == "kill -9" { "" } else { "_stop" };
        println!("figure: recommit{tag}_p50 {:.0} ms", percentile(ms, 50.0));
        println!("figure: recommit{tag}_p99 {:.0} ms", percentile(ms, 99.0));
    }
    if !busy_ms.is_empty() {
        println!(
            "figure: commit_busy_p50 {:.1} ms",
            percentile(&busy_ms, 50.0)
        );
        println!(
            "figure: commit_busy_p99 {:.1} ms",
            percentile(&busy_ms, 99.0)
        );
        println!(
            "figure: busy_agents_median {:.0} count",
            percentile(&executing, 50.0)
        );
    }
    println!("figure: double_executors {doubles} count");
    if doubles > 0 {
        bail!("{doubles} double claims seen");
    }
    Ok(())
}
