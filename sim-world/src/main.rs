//! `sim-world`: serves the shared physics world of a fleet over Zenoh.
//!
//! Exit codes: 0 after a clean shutdown (SIGINT/SIGTERM), 1 on a runtime
//! error, 2 on bad flags or a bad scenario file.

use anyhow::Context;
use clap::Parser;
use flotilla_net::CommonArgs;
use sim_world::server::{ServerConfig, DEFAULT_PUBLISH_HZ};
use sim_world::{scenario_file, World};
use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

/// Serve a Flotilla world: physics, sensing, commands, metrics.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Scenario file (JSON, see docs/scenario.md).
    #[arg(long, env = "FLOTILLA_SCENARIO", default_value_os_t = scenario_file::shipped_dir().join("warehouse.json"))]
    scenario: PathBuf,
    /// World state publish rate (Hz, wall clock).
    #[arg(long, default_value_t = DEFAULT_PUBLISH_HZ)]
    publish_hz: f64,
    /// Simulated seconds per wall-clock second (tests run faster than life).
    #[arg(long, default_value_t = 1.0)]
    time_scale: f64,
    /// Stop a robot whose last command is older than this (ms, wall clock).
    #[arg(long, default_value_t = 250)]
    cmd_timeout_ms: u64,
    #[command(flatten)]
    common: CommonArgs,
}

fn main() -> std::process::ExitCode {
    flotilla_net::init_tracing();
    let cli = Cli::parse();
    let scenario = match scenario_file::load(&cli.scenario) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("sim-world: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    match run(cli, scenario) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sim-world: {e:#}");
            std::process::ExitCode::from(1)
        }
    }
}

#[tokio::main]
async fn run(cli: Cli, scenario: flotilla_protocol::scenario::Scenario) -> anyhow::Result<()> {
    let keys = cli.common.keys()?;
    let session = flotilla_net::open(&cli.common).await?;
    let name = scenario.name.clone();
    let world = World::new(scenario);
    let config = ServerConfig {
        publish_hz: cli.publish_hz,
        time_scale: cli.time_scale,
        cmd_timeout: Duration::from_millis(cli.cmd_timeout_ms),
    };
    let server = sim_world::server::Server::start(session, keys.clone(), world, config).await?;
    // One line on stdout for whoever started us (tests, `flotilla demo`).
    let ready = serde_json::json!({
        "ready": "sim-world",
        "fleet": keys.fleet().as_str(),
        "scenario": name,
        "listen": cli.common.listen,
        "state_key": keys.key(&flotilla_protocol::keys::Key::WorldState),
    });
    let mut out = std::io::stdout().lock();
    writeln!(out, "{ready}").context("writing the ready line")?;
    out.flush().ok();
    drop(out);
    let summary = server.run(flotilla_net::shutdown_signal()).await?;
    tracing::info!(?summary, "bye");
    Ok(())
}
