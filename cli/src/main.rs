//! `flotilla`: run the fleet demo, bring a local fleet up, send missions
//! and show status.
//!
//! Exit codes: 0 success (the demo's mission completed), 1 failure (the
//! mission failed, a process did not start), 2 bad flags or a refused
//! mission, 130 interrupted.

use anyhow::Result;
use clap::{Parser, Subcommand};
use flotilla_cli::client::{self, Answer};
use flotilla_cli::launch;
use flotilla_protocol::ids::FleetName;
use flotilla_protocol::keys::FleetKeys;
use flotilla_protocol::mission::{MissionPriority, MissionRequest, MissionState};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Flotilla: a multi-robot fleet you talk to in plain language.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Start sim-world, the eight agents and the gateway, run one mission
    /// to the end, print a summary, stop everything.
    Demo {
        /// The mission.
        #[arg(long, default_value = "Pick up the cup and place it on the table")]
        mission: String,
        /// Scenario file (default: the tiny scenario).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Give up after this long (s).
        #[arg(long, default_value_t = 300)]
        timeout_s: u64,
        /// Who drives the robots: `scripted` or `vla` (the learned policy
        /// for the steps it covers; docs/policy.md). Default: the agent's.
        #[arg(long, value_parser = ["scripted", "vla"])]
        policy: Option<String>,
        /// The policy's sidecar, with --policy vla (default: the
        /// committed model, as `agent` finds it).
        #[arg(long, value_name = "FILE")]
        model: Option<PathBuf>,
    },
    /// Start the local fleet and keep it running until Ctrl-C.
    Up {
        /// Endpoint sim-world listens on, for clients to connect to.
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        listen: String,
        /// Fleet name.
        #[arg(long, default_value = "demo")]
        fleet: String,
        /// Scenario file (default: the warehouse scenario).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Where the gateway stores missions.
        #[arg(long, default_value = "flotilla-data")]
        data_dir: PathBuf,
        /// Who drives the robots: `scripted` or `vla` (the learned policy
        /// for the steps it covers; docs/policy.md). Default: the agent's.
        #[arg(long, value_parser = ["scripted", "vla"])]
        policy: Option<String>,
        /// The policy's sidecar, with --policy vla (default: the
        /// committed model, as `agent` finds it).
        #[arg(long, value_name = "FILE")]
        model: Option<PathBuf>,
    },
    /// Send a mission to a running fleet and follow it to the end.
    Mission {
        text: String,
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        connect: String,
        #[arg(long, default_value = "demo")]
        fleet: String,
        #[arg(long, value_parser = parse_priority, default_value = "normal")]
        priority: MissionPriority,
        /// Idempotency key: the same id sent twice gives the same mission.
        #[arg(long)]
        request_id: Option<String>,
        /// Print the reply and return instead of following.
        #[arg(long)]
        no_follow: bool,
        #[arg(long, default_value_t = 600)]
        timeout_s: u64,
    },
    /// Release a robot's latched protective stop (after a contact over the
    /// force limit the robot stays stopped until someone releases it).
    Release {
        robot: String,
        /// Who releases it (kept in the robot's audit trail).
        #[arg(long)]
        by: String,
        #[arg(long, default_value = "")]
        reason: String,
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        connect: String,
        #[arg(long, default_value = "demo")]
        fleet: String,
    },
    /// Show a robot's last safety-gate decisions (modified or refused
    /// commands, latches and releases).
    Audit {
        robot: String,
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        connect: String,
        #[arg(long, default_value = "demo")]
        fleet: String,
    },
    /// Run a Zenoh router (the hub of the docker-compose fleet: every
    /// container connects to it as a client) until SIGTERM or Ctrl-C.
    Router {
        /// Endpoints to listen on.
        #[arg(long, default_value = "tcp/0.0.0.0:7447", num_args = 1..)]
        listen: Vec<String>,
        /// Link lease (ms): a client frozen this long is dropped, and its
        /// liveliness tokens with it.
        #[arg(long, default_value_t = 1000)]
        lease_ms: u64,
        /// Demand user/password authentication against this file's
        /// `user:password` lines (`deploy/secrets.sh` writes one) and
        /// enforce the fleet's access-control policy (docs/deploy.md).
        #[arg(long, value_name = "FILE")]
        credentials: Option<PathBuf>,
        /// Fleet the access-control policy is written for.
        #[arg(long, env = "FLOTILLA_FLEET", default_value = "demo")]
        fleet: String,
        /// Fleet file whose agents the policy names (`--credentials`).
        #[arg(long, value_name = "FILE", default_value = "agent/fleet.json")]
        fleet_file: PathBuf,
        /// Other routers to link to (another site's router): the fleet
        /// spans both. Where that router demands a password, this one
        /// presents the `router` identity's (`--zenoh-user router
        /// --zenoh-password-file …`, or FLOTILLA_ZENOH_USER /
        /// FLOTILLA_ZENOH_PASSWORD_FILE).
        #[arg(long, value_name = "ENDPOINT", num_args = 1..)]
        connect: Vec<String>,
        /// The identity this router presents to the routers it links to.
        #[arg(long, value_name = "USER")]
        zenoh_user: Option<String>,
        /// File whose first line is that identity's password.
        #[arg(long, value_name = "FILE")]
        zenoh_password_file: Option<PathBuf>,
    },
    /// Print a running fleet's world as it goes: a line per second (time,
    /// robots, `*` moving) and every world event.
    Watch {
        /// Seconds between state lines.
        #[arg(long, default_value = "1", value_parser = flotilla_cli::watch::parse_every)]
        every: Duration,
        /// Print whole states as JSON lines instead.
        #[arg(long)]
        json: bool,
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        connect: String,
        #[arg(long, default_value = "demo")]
        fleet: String,
    },
    /// Cancel a mission of a running fleet: its open tasks are cancelled
    /// and the robots doing them stop where they are and let go (the ids
    /// are in `flotilla status`).
    Cancel {
        /// The mission's id.
        id: String,
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        connect: String,
        #[arg(long, default_value = "demo")]
        fleet: String,
    },
    /// List the agents and the missions of a running fleet.
    Status {
        #[arg(long, default_value = "tcp/127.0.0.1:7447")]
        connect: String,
        #[arg(long, default_value = "demo")]
        fleet: String,
    },
}

fn parse_priority(s: &str) -> Result<MissionPriority, String> {
    serde_json::from_value(serde_json::Value::String(s.to_string()))
        .map_err(|_| format!("unknown priority {s:?}: normal, high or urgent"))
}

fn scenario_path(p: Option<PathBuf>, default: &str) -> PathBuf {
    p.unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../sim-world/scenarios")
            .join(default)
    })
}

fn keys(fleet: &str) -> Result<FleetKeys> {
    Ok(FleetKeys::new(FleetName::new(fleet.to_string())?))
}

fn main() -> ExitCode {
    flotilla_net::init_tracing_with("warn,zenoh=error");
    let cli = Cli::parse();
    let rt = match tokio::runtime::Runtime::new() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("flotilla: {e}");
            return ExitCode::from(1);
        }
    };
    rt.block_on(async {
        tokio::select! {
            r = run(cli.cmd) => match r {
                Ok(code) => code,
                Err(e) => {
                    eprintln!("flotilla: {e:#}");
                    ExitCode::from(1)
                }
            },
            _ = flotilla_net::shutdown_signal() => {
                eprintln!("flotilla: interrupted; stopping");
                ExitCode::from(130)
            }
        }
    })
    // Children are stopped as the fleet guard drops with the future.
}

async fn run(cmd: Cmd) -> Result<ExitCode> {
    match cmd {
        Cmd::Demo {
            mission,
            scenario,
            timeout_s,
            policy,
            model,
        } => {
            let fleet = format!("demo-{}", std::process::id());
            let tmp = std::env::temp_dir().join(format!("flotilla-demo-{}", std::process::id()));
            eprintln!("starting a local fleet ({fleet})");
            let opts = launch::Options {
                fleet: fleet.clone(),
                scenario: scenario_path(scenario, "tiny.json"),
                listen: None,
                data_dir: tmp.join("data"),
                logs: tmp.join("logs"),
                time_scale: None,
                policy,
                model,
            };
            let local = tokio::task::block_in_place(|| launch::up(&opts))?;
            let keys = keys(&fleet)?;
            let s = client::connect(&local.endpoint, &fleet).await?;
            let code = send_and_follow(
                &s,
                &keys,
                MissionRequest {
                    v: None,
                    text: mission,
                    priority: MissionPriority::Normal,
                    request_id: None,
                },
                Duration::from_secs(timeout_s),
            )
            .await?;
            let _ = s.close().await;
            drop(local);
            let _ = std::fs::remove_dir_all(&tmp);
            Ok(code)
        }
        Cmd::Router {
            listen,
            lease_ms,
            credentials,
            fleet,
            fleet_file,
            connect,
            zenoh_user,
            zenoh_password_file,
        } => {
            let args = flotilla_net::CommonArgs {
                listen,
                connect,
                fleet,
                mode: flotilla_net::Mode::Router,
                lease_ms: Some(lease_ms),
                zenoh_user,
                zenoh_password_file,
                ..flotilla_net::CommonArgs::default()
            };
            let mut config = args.zenoh_config()?;
            let secured = match &credentials {
                Some(file) => {
                    let agents = launch::fleet_agents(&fleet_file)?;
                    let policy = flotilla_protocol::acl::router_policy(&args.keys()?, &agents);
                    flotilla_net::secure_router(&mut config, file, &policy)?;
                    format!(
                        "authenticating against {}, access control for fleet {} ({} agents)",
                        file.display(),
                        args.fleet,
                        agents.len()
                    )
                }
                None => "no authentication (open to anyone who can reach it)".to_string(),
            };
            let session = zenoh::open(config)
                .await
                .map_err(|e| anyhow::anyhow!("cannot open the router: {e}"))?;
            let linked = if args.connect.is_empty() {
                String::new()
            } else {
                format!(", linked to {:?}", args.connect)
            };
            eprintln!(
                "flotilla router {} listening on {:?}{linked} (lease {lease_ms} ms); {secured}",
                session.zid(),
                args.listen
            );
            // Runs until the signal in main ends the program.
            std::future::pending::<()>().await;
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Up {
            listen,
            fleet,
            scenario,
            data_dir,
            policy,
            model,
        } => {
            let logs = data_dir.join("logs");
            let opts = launch::Options {
                fleet: fleet.clone(),
                scenario: scenario_path(scenario, "warehouse.json"),
                listen: Some(listen),
                data_dir,
                logs,
                time_scale: None,
                policy,
                model,
            };
            let mut local = tokio::task::block_in_place(|| launch::up(&opts))?;
            println!(
                "fleet {fleet} up; connect to {} (e.g. flotilla mission \"Go to the kitchen\" --connect {} --fleet {fleet}); Ctrl-C stops it",
                local.endpoint, local.endpoint
            );
            // A fleet survives losing an agent; its launcher must too: a
            // process that exits is reported once, the rest keep running
            // (a crashed agent is not restarted behind the operator's back:
            // it would rejoin idle, but who restarts it is their call).
            let mut reported = std::collections::BTreeSet::new();
            loop {
                tokio::time::sleep(Duration::from_secs(1)).await;
                for c in local.children.iter_mut() {
                    if !c.running() && reported.insert(c.name.clone()) {
                        let agents = launch::AGENTS.len();
                        let down = launch::AGENTS
                            .iter()
                            .filter(|(id, _)| reported.contains(*id))
                            .count();
                        eprintln!(
                            "flotilla: {} exited (see {}/{}.log); the fleet goes on ({} of {agents} agents running); Ctrl-C stops it",
                            c.name,
                            local.logs.display(),
                            c.name,
                            agents - down
                        );
                    }
                }
                if reported.len() == local.children.len() {
                    anyhow::bail!("every process exited; see {}", local.logs.display());
                }
            }
        }
        Cmd::Mission {
            text,
            connect,
            fleet,
            priority,
            request_id,
            no_follow,
            timeout_s,
        } => {
            let keys = keys(&fleet)?;
            let s = client::connect(&connect, &fleet).await?;
            let req = MissionRequest {
                v: None,
                text,
                priority,
                request_id,
            };
            if no_follow {
                return match client::send(&s, &keys, &req, Duration::from_secs(10)).await? {
                    Answer::Ok(v) => {
                        println!("{}", client::view_json(&v));
                        Ok(ExitCode::SUCCESS)
                    }
                    Answer::Refused(e) => {
                        eprintln!("{}", client::explain(&e));
                        Ok(ExitCode::from(2))
                    }
                };
            }
            send_and_follow(&s, &keys, req, Duration::from_secs(timeout_s)).await
        }
        Cmd::Release {
            robot,
            by,
            reason,
            connect,
            fleet,
        } => {
            let id = flotilla_protocol::ids::RobotId::new(robot)?;
            if by.trim().is_empty() {
                eprintln!("flotilla: --by must name who releases the robot");
                return Ok(ExitCode::from(2));
            }
            let keys = keys(&fleet)?;
            let s = client::connect(&connect, &fleet).await?;
            client::release(&s, &keys, &id, &by, &reason).await?;
            println!("release sent to {id}; `flotilla audit {id}` shows whether it took");
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Audit {
            robot,
            connect,
            fleet,
        } => {
            let id = flotilla_protocol::ids::RobotId::new(robot)?;
            let keys = keys(&fleet)?;
            let s = client::connect(&connect, &fleet).await?;
            let log = client::audits(&s, &keys, &id).await?;
            println!("{id}: {} audit records (oldest first)", log.records.len());
            for r in &log.records {
                println!(
                    "  #{:<4} {:<20} {:<8} step {:<7} {}",
                    r.seq,
                    r.rule,
                    format!("{:?}", r.verdict).to_lowercase(),
                    r.world_step,
                    r.reason
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Watch {
            every,
            json,
            connect,
            fleet,
        } => {
            let keys = keys(&fleet)?;
            let s = client::connect(&connect, &fleet).await?;
            flotilla_cli::watch::run(&s, &keys, every, json).await?;
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Cancel { id, connect, fleet } => {
            let Ok(mission) = id.parse::<flotilla_protocol::ids::MissionId>() else {
                eprintln!(
                    "flotilla: {id:?} is not a mission id; `flotilla status` lists the missions with their ids"
                );
                return Ok(ExitCode::from(2));
            };
            let keys = keys(&fleet)?;
            let s = client::connect(&connect, &fleet).await?;
            match client::cancel(&s, &keys, mission).await? {
                Answer::Ok(v) => {
                    println!("{} {}  {}", v.id, v.state, v.text);
                    Ok(ExitCode::SUCCESS)
                }
                Answer::Refused(e) => {
                    eprintln!("{}", client::explain(&e));
                    Ok(ExitCode::from(2))
                }
            }
        }
        Cmd::Status { connect, fleet } => {
            let keys = keys(&fleet)?;
            let s = client::connect(&connect, &fleet).await?;
            let agents = client::agents(&s, &keys, Duration::from_millis(600)).await?;
            println!("agents ({} heard):", agents.len());
            for (id, st) in &agents {
                println!(
                    "  {id:<14} {:<11} {:?} battery {:>3.0}%  task {}",
                    st.role.to_string(),
                    st.status,
                    st.battery * 100.0,
                    st.current_task
                        .map(|t| t.to_string())
                        .unwrap_or_else(|| "-".into())
                );
            }
            match client::list(&s, &keys).await? {
                Answer::Ok(l) => {
                    println!("missions ({}):", l.missions.len());
                    for m in l.missions {
                        println!(
                            "  {} {:<10} {}  {}",
                            m.id,
                            m.state.to_string(),
                            client::bar(m.done, m.tasks),
                            m.text
                        );
                        if let Some(b) = &m.blocked {
                            println!(
                                "      blocked: {} {} — to unblock: {}",
                                b.robot, b.why, b.unblock
                            );
                        }
                    }
                }
                Answer::Refused(e) => println!("missions: {}", client::explain(&e)),
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

async fn send_and_follow(
    s: &zenoh::Session,
    keys: &FleetKeys,
    req: MissionRequest,
    timeout: Duration,
) -> Result<ExitCode> {
    let t0 = Instant::now();
    println!("> {}", req.text);
    let view = match client::send(s, keys, &req, Duration::from_secs(30)).await? {
        Answer::Ok(v) => v,
        Answer::Refused(e) => {
            eprintln!("{}", client::explain(&e));
            return Ok(ExitCode::from(2));
        }
    };
    client::print_plan(&view);
    let end = client::follow(s, keys, &view, timeout).await?;
    let metrics = client::metrics(s, keys).await.ok();
    client::print_summary(&end, metrics.as_ref(), t0.elapsed().as_secs_f64());
    Ok(if end.state == MissionState::Completed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
