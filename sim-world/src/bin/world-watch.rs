//! `world-watch`: prints a fleet's world state and events as they arrive,
//! so a person can see what `sim-world` is doing.
//!
//! `world-watch --connect tcp/127.0.0.1:7447` prints one summary line per
//! second (time, robots and where they are, collisions) and every event.

use anyhow::Context;
use clap::Parser;
use flotilla_net::CommonArgs;
use flotilla_protocol::decode;
use flotilla_protocol::event::WorldEvent;
use flotilla_protocol::keys::Key;
use flotilla_protocol::world::WorldState;
use std::time::{Duration, Instant};

/// Watch a Flotilla world: state summaries and events.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Seconds between state summaries.
    #[arg(long, default_value_t = 1.0)]
    every: f64,
    /// Print whole states as JSON lines instead of summaries.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    common: CommonArgs,
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    flotilla_net::init_tracing();
    let cli = Cli::parse();
    anyhow::ensure!(cli.every > 0.0, "--every must be > 0");
    let keys = cli.common.keys()?;
    let session = flotilla_net::open(&cli.common).await?;
    let states = session
        .declare_subscriber(keys.key(&Key::WorldState))
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))
        .context("subscribing to the world state")?;
    let events = session
        .declare_subscriber(keys.key(&Key::WorldEvents))
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))
        .context("subscribing to world events")?;
    eprintln!("watching {} (Ctrl-C to stop)", keys.prefix());
    let every = Duration::from_secs_f64(cli.every);
    let mut last = Instant::now() - every;
    let shutdown = flotilla_net::shutdown_signal();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            s = states.recv_async() => {
                let Ok(s) = s else { break };
                if last.elapsed() < every { continue; }
                last = Instant::now();
                match decode::<WorldState>(&s.payload().to_bytes()) {
                    Ok(st) if cli.json => println!("{}", serde_json::to_string(&st)?),
                    Ok(st) => {
                        let robots: Vec<String> = st.robots.iter().map(|r| {
                            format!("{}@({:.1},{:.1}){}", r.id, r.pose.x, r.pose.y,
                                if r.twist.is_zero() { "" } else { "*" })
                        }).collect();
                        println!("t={:7.2}s step={} {}", st.sim_time, st.step, robots.join(" "));
                    }
                    Err(e) => eprintln!("bad state: {e}"),
                }
            }
            e = events.recv_async() => {
                let Ok(e) = e else { break };
                match decode::<WorldEvent>(&e.payload().to_bytes()) {
                    Ok(ev) => println!("event #{} t={:.2}s {}", ev.seq, ev.sim_time, serde_json::to_string(&ev.event)?),
                    Err(e) => eprintln!("bad event: {e}"),
                }
            }
        }
    }
    session.close().await.map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}
