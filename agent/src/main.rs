//! `agent`: one robot agent of a Flotilla fleet.
//!
//! Exit codes: 0 after SIGINT/SIGTERM, 1 on a runtime error, 2 on bad
//! flags or a bad fleet file.

use clap::Parser;
use flotilla_agent::config::FleetConfig;
use flotilla_agent::core::{Core, Params};
use flotilla_agent::node::{self, NodeConfig, DEFAULT_CONTROL_HZ, DEFAULT_STATE_HZ};
use flotilla_net::CommonArgs;
use flotilla_protocol::alloc::Role;
use flotilla_protocol::ids::RobotId;
use std::path::PathBuf;
use std::process::ExitCode;

/// Agents' default link lease: a hung agent is declared gone within ~1 s.
const AGENT_LEASE_MS: u64 = 1000;

/// Run one Flotilla robot agent.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// This agent's id (must be in the fleet file).
    #[arg(long)]
    id: String,
    /// Its role (must match the fleet file).
    #[arg(long, value_parser = parse_role)]
    role: Role,
    /// Fleet file (default: the eight agents of agent/fleet.json).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Control loop rate (Hz).
    #[arg(long, default_value_t = DEFAULT_CONTROL_HZ)]
    control_hz: f64,
    /// State publish rate (Hz).
    #[arg(long, default_value_t = DEFAULT_STATE_HZ)]
    state_hz: f64,
    /// Who drives the robot: `vla` (the learned policy for the steps its
    /// model covers, the experts for the rest and as its fallback;
    /// docs/policy.md) or `scripted` (the experts alone).
    #[arg(long, default_value = "vla", value_parser = ["scripted", "vla"])]
    policy: String,
    /// The policy's sidecar (the ONNX file lies beside it). Default:
    /// `$FLOTILLA_MODEL`, else the committed `models/vla-v3.json` of the
    /// tree this binary was built from, else the container image's
    /// (`/opt/flotilla/models`).
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    #[command(flatten)]
    common: CommonArgs,
}

fn parse_role(s: &str) -> Result<Role, String> {
    serde_json::from_value(serde_json::Value::String(s.to_string())).map_err(|_| {
        format!("unknown role {s:?}: leader, coordinator, worker, scout or specialist")
    })
}

fn main() -> ExitCode {
    flotilla_net::init_tracing();
    let mut cli = Cli::parse();
    let fleet = match FleetConfig::load(cli.config.as_deref()) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("agent: {e}");
            return ExitCode::from(2);
        }
    };
    let me = match RobotId::new(cli.id.clone()) {
        Ok(id) => id,
        Err(e) => {
            eprintln!("agent: --id: {e}");
            return ExitCode::from(2);
        }
    };
    let Some(cfg) = fleet.agent(&me).cloned() else {
        eprintln!("agent: {me} is not in the fleet file");
        return ExitCode::from(2);
    };
    if cfg.role != cli.role {
        eprintln!(
            "agent: {me} is a {} in the fleet file, not a {}",
            cfg.role, cli.role
        );
        return ExitCode::from(2);
    }
    if cli.common.lease_ms.is_none() {
        cli.common.lease_ms = Some(AGENT_LEASE_MS);
    }
    let timing = flotilla_agent::timing::Timing {
        lease: cli.common.lease(),
        sight: Params::default().sight_window,
        state_hz: cli.state_hz,
        control_hz: cli.control_hz,
    };
    if let Err(e) = flotilla_agent::timing::check(&timing) {
        eprintln!("agent: {e}");
        return ExitCode::from(2);
    }
    // A missing, corrupt or mismatched model fails here, before the
    // agent joins the fleet.
    let policy = if cli.policy == "vla" {
        let model = cli
            .model
            .clone()
            .unwrap_or_else(flotilla_policy::model::default_sidecar);
        match flotilla_policy::model::Policy::load(&model) {
            Ok(p) => {
                tracing::info!(model = %model.display(), covered = ?p.sidecar().covered, "policy loaded");
                Some(std::sync::Arc::new(flotilla_agent::vla::VlaSetup::new(p)))
            }
            Err(e) => {
                eprintln!("agent: --policy vla: {e}");
                return ExitCode::from(2);
            }
        }
    } else {
        None
    };
    match run(cli, fleet, cfg, policy) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("agent: {e:#}");
            ExitCode::from(1)
        }
    }
}

#[tokio::main]
async fn run(
    cli: Cli,
    fleet: FleetConfig,
    cfg: flotilla_agent::config::AgentConfig,
    policy: Option<std::sync::Arc<flotilla_agent::vla::VlaSetup>>,
) -> anyhow::Result<()> {
    let keys = cli.common.keys()?;
    let session = flotilla_net::open(&cli.common).await?;
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    let epoch = (now.as_nanos() as u64) ^ u64::from(std::process::id());
    let mut core = Core::new(cfg, fleet, Params::default(), epoch, now.as_micros() as u64);
    core.set_policy(policy);
    let config = NodeConfig {
        control_hz: cli.control_hz,
        state_hz: cli.state_hz,
    };
    node::run(session, keys, core, config, flotilla_net::shutdown_signal()).await?;
    Ok(())
}
