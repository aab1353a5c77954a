//! `fleet-coordinator`: the Flotilla mission gateway.
//!
//! Exit codes: 0 after SIGINT/SIGTERM, 1 on a runtime error, 2 on bad
//! flags, a bad scenario file or an unusable data directory.

use clap::Parser;
use flotilla_fleet_coordinator::node::{self, NodeConfig};
use flotilla_fleet_coordinator::store::Store;
use flotilla_net::CommonArgs;
use flotilla_protocol::scenario::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Serve natural-language missions to a Flotilla fleet.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Where missions are stored (created if missing).
    #[arg(long, value_name = "DIR", default_value = "flotilla-data")]
    data_dir: PathBuf,
    /// Scenario file for the vocabulary (default: ask sim-world).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// How long to wait for sim-world's scenario at start (s).
    #[arg(long, default_value_t = 60)]
    scenario_wait_s: u64,
    /// Catch-up period (task tables, re-announce) in ms.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(50..=60000))]
    catch_up_ms: u64,
    #[command(flatten)]
    common: CommonArgs,
}

fn main() -> ExitCode {
    flotilla_net::init_tracing();
    let cli = Cli::parse();
    let scenario = match &cli.scenario {
        None => None,
        Some(p) => match std::fs::read_to_string(p)
            .map_err(|e| format!("cannot read scenario file {}: {e}", p.display()))
            .and_then(|t| Scenario::from_json(&t).map_err(|e| format!("{}: {e}", p.display())))
        {
            Ok(s) => Some(s),
            Err(e) => {
                eprintln!("fleet-coordinator: {e}");
                return ExitCode::from(2);
            }
        },
    };
    let store = match Store::open(&cli.data_dir) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("fleet-coordinator: {e}");
            return ExitCode::from(2);
        }
    };
    if let Err(e) = cli.common.keys() {
        eprintln!("fleet-coordinator: --fleet: {e}");
        return ExitCode::from(2);
    }
    match run(cli, store, scenario) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fleet-coordinator: {e:#}");
            ExitCode::from(1)
        }
    }
}

#[tokio::main]
async fn run(cli: Cli, store: Store, scenario: Option<Scenario>) -> anyhow::Result<()> {
    let keys = cli.common.keys()?;
    let session = flotilla_net::open(&cli.common).await?;
    let scenario = match scenario {
        Some(s) => s,
        None => {
            node::fetch_scenario(&session, &keys, Duration::from_secs(cli.scenario_wait_s)).await?
        }
    };
    tracing::info!(scenario = %scenario.name, "vocabulary from the scenario");
    let config = NodeConfig {
        catch_up: Duration::from_millis(cli.catch_up_ms),
    };
    node::run(
        session,
        keys,
        store,
        scenario,
        config,
        flotilla_net::shutdown_signal(),
    )
    .await?;
    Ok(())
}
