//! `mission-bench`: the gateway benchmark. Starts sim-world (tiny
//! scenario), the eight agents and `fleet-coordinator` as real processes on
//! loopback, then
//!
//! 1. sends `--first` missions one at a time and measures the time from
//!    the query to the first task of the mission committed (its first
//!    `task_assigned` event), cancelling each mission afterwards;
//! 2. sends `--queries` mission queries back to back and measures query →
//!    reply latency (parse, durable store, reply), cancelling each.
//!
//! Prints a table and `figure:` lines. Needs the release binaries
//! (`cargo build --release --workspace`).

use anyhow::{bail, Result};
use clap::Parser;
use flotilla_protocol::decode;
use flotilla_protocol::ids::FleetName;
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::mission::{MissionEvent, MissionEventKind};
use flotilla_tests::observer::Observer;
use flotilla_tests::{
    data_dir, missions, percentile, session, start_gateway, unique_fleet, wait_all_quorum, Fleet,
};
use std::time::{Duration, Instant};

/// Run the Flotilla mission-gateway benchmark.
#[derive(Debug, Parser)]
#[command(about)]
struct Cli {
    /// Mission queries for the reply latency.
    #[arg(long, default_value_t = 500)]
    queries: usize,
    /// Missions for the query → first commit time.
    #[arg(long, default_value_t = 50)]
    first: usize,
}

const PLACES: [&str; 5] = [
    "the kitchen",
    "the table",
    "the packing station",
    "the inspection bay",
    "shelf a",
];

/// Cancels mission `id`; a cancel that gets no answer is counted and sent
/// again (cancels are idempotent).
async fn cancel(
    s: &zenoh::Session,
    keys: &FleetKeys,
    id: flotilla_protocol::ids::MissionId,
    failures: &mut usize,
) -> Result<()> {
    for _ in 0..3 {
        match missions::cancel(s, keys, id).await? {
            Ok(_) => return Ok(()),
            Err(e) => {
                eprintln!("  cancel of {id} unanswered: {} {}", e.error, e.message);
                *failures += 1;
            }
        }
    }
    bail!("cancel of {id} failed three times")
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> Result<()> {
    let cli = Cli::parse();
    let name = unique_fleet("mbench");
    eprintln!("starting sim-world, eight agents and the gateway (fleet {name})");
    let fleet = Fleet::start("tiny.json", &name)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let dir = data_dir("mbench")?;
    let _gw = start_gateway(&fleet.sim.endpoint, &name, &dir)?;
    let s = session(&fleet.sim.endpoint, &name).await?;
    let obs = Observer::new(&s, &keys).await?;
    wait_all_quorum(&obs).await?;
    let events = s
        .declare_subscriber(keys.all_mission_events())
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    // Warm up: the first query also routes the queryable to us.
    missions::send(&s, &keys, "go to the kitchen").await?;

    eprintln!("{} missions: query → first task committed", cli.first);
    let mut first_ms = Vec::new();
    let mut cancel_failures = 0usize;
    for i in 0..cli.first {
        while events.try_recv().ok().flatten().is_some() {}
        let text = format!("go to {}", PLACES[i % PLACES.len()]);
        let t0 = Instant::now();
        let v = missions::send(&s, &keys, &text).await?;
        let deadline = t0 + Duration::from_secs(10);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                bail!("mission {} not committed within 10 s", v.id);
            }
            match tokio::time::timeout(left, events.recv_async()).await {
                Ok(Ok(sample)) => {
                    if let Ok(ev) = decode::<MissionEvent>(&sample.payload().to_bytes()) {
                        if ev.mission == v.id && ev.kind == MissionEventKind::TaskAssigned {
                            first_ms.push(t0.elapsed().as_secs_f64() * 1e3);
                            break;
                        }
                    }
                }
                _ => bail!("mission {} not committed within 10 s", v.id),
            }
        }
        cancel(&s, &keys, v.id, &mut cancel_failures).await?;
        if (i + 1) % 10 == 0 {
            eprintln!(
                "  {:>4}/{}: first commit p50 {:.1} ms",
                i + 1,
                cli.first,
                percentile(&first_ms, 50.0)
            );
        }
    }

    // Nobody reads mission events below: a full subscriber queue would
    // stall this session's reception.
    drop(events);
    eprintln!("{} mission queries: query → reply", cli.queries);
    let mut reply_ms = Vec::new();
    let key = keys.key(&Key::Mission);
    for i in 0..cli.queries {
        let text = format!("go to {}", PLACES[i % PLACES.len()]);
        let t0 = Instant::now();
        let replies = s
            .get(&key)
            .payload(text.into_bytes())
            .timeout(Duration::from_secs(5))
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let reply = replies
            .recv_async()
            .await
            .map_err(|e| anyhow::anyhow!("no reply: {e}"))?;
        let dt = t0.elapsed().as_secs_f64() * 1e3;
        let view: flotilla_protocol::mission::MissionView = match reply.result() {
            Ok(sample) => decode(&sample.payload().to_bytes())?,
            Err(e) => bail!(
                "refused: {}",
                String::from_utf8_lossy(&e.payload().to_bytes())
            ),
        };
        reply_ms.push(dt);
        drop(replies);
        cancel(&s, &keys, view.id, &mut cancel_failures).await?;
        if (i + 1) % 100 == 0 {
            eprintln!(
                "  {:>4}/{}: reply p50 {:.2} ms",
                i + 1,
                cli.queries,
                percentile(&reply_ms, 50.0)
            );
        }
    }
    let list = missions::list(&s, &keys).await?;

    println!();
    println!("| figure | value |");
    println!("|---|---|");
    println!(
        "| mission query → reply p50 / p99 / max (over {}) | {:.2} / {:.2} / {:.2} ms |",
        reply_ms.len(),
        percentile(&reply_ms, 50.0),
        percentile(&reply_ms, 99.0),
        percentile(&reply_ms, 100.0)
    );
    println!(
        "| query → first task committed p50 / p99 (over {}) | {:.1} / {:.1} ms |",
        first_ms.len(),
        percentile(&first_ms, 50.0),
        percentile(&first_ms, 99.0)
    );
    println!("| missions stored | {} |", list.missions.len());
    println!("| cancels unanswered (then retried) | {cancel_failures} |");
    println!();
    println!(
        "figure: mission_reply_p50 {:.2} ms",
        percentile(&reply_ms, 50.0)
    );
    println!(
        "figure: mission_reply_p99 {:.2} ms",
        percentile(&reply_ms, 99.0)
    );
    println!(
        "figure: first_commit_p50 {:.1} ms",
        percentile(&first_ms, 50.0)
    );
    println!(
        "figure: first_commit_p99 {:.1} ms",
        percentile(&first_ms, 99.0)
    );
    Ok(())
}
