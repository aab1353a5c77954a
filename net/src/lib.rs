//! Zenoh setup shared by every Flotilla binary.
//!
//! # Layout
//! - [`CommonArgs`]: the flags every binary flattens into its clap command
//!   (`--fleet`, `--zenoh-config`, `--connect`, `--listen`, `--mode`,
//!   `--multicast-scouting`, `--lease-ms`).
//! - [`CommonArgs::zenoh_config`]: turns them into a `zenoh::Config`;
//!   multicast scouting is off unless asked for (it does not cross Docker
//!   networks or work in CI), endpoints are explicit.
//! - [`open`]: opens the session and logs where it listens.
//! - [`shutdown_signal`]: resolves on SIGINT or SIGTERM.
//! - [`init_tracing`]: logs to stderr, filtered by `RUST_LOG`.
//!
//! Defaults are the named constants below; `zenoh-example.json5` beside
//! this crate is a documented config file that a unit test parses.

use clap::{Args, ValueEnum};
use flotilla_protocol::ids::FleetName;
use flotilla_protocol::keys::FleetKeys;
use std::path::PathBuf;
use std::time::Duration;

/// Fleet name used when `--fleet` is not given.
pub const DEFAULT_FLEET: &str = "default";
/// Zenoh's own link lease when `--lease-ms` is not given (ms).
pub const DEFAULT_LEASE_MS: u64 = 10_000;
/// Keep-alives sent per lease period.
pub const KEEP_ALIVES_PER_LEASE: u64 = 4;
/// A blocking send waits at most lease / this for queue room before the
/// link is closed.
pub const BLOCK_WAIT_PER_LEASE: u64 = 10;

/// How the process joins the Zenoh network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Mode {
    /// Talk to other peers directly (the default on one host).
    Peer,
    /// Go through a router (behind NAT, in Docker with a router).
    Client,
    /// Be the router others connect to (`flotilla router`; the
    /// docker-compose fleet's hub).
    Router,
}

/// Flags shared by every Flotilla binary.
#[derive(Debug, Clone, Args)]
pub struct CommonArgs {
    /// Fleet name: the second chunk of every key (`flotilla/<fleet>/…`).
    #[arg(long, env = "FLOTILLA_FLEET", default_value = DEFAULT_FLEET)]
    pub fleet: String,
    /// A Zenoh config file (JSON5); the flags below override it.
    #[arg(long, value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
    /// Endpoints to connect to, e.g. `tcp/127.0.0.1:7447`.
    #[arg(short = 'e', long, value_name = "ENDPOINT", num_args = 1..)]
    pub connect: Vec<String>,
    /// Endpoints to listen on, e.g. `tcp/127.0.0.1:7447`.
    #[arg(short = 'l', long, value_name = "ENDPOINT", num_args = 1..)]
    pub listen: Vec<String>,
    /// peer, client or router.
    #[arg(long, value_enum, default_value = "peer")]
    pub mode: Mode,
    /// Turn on multicast scouting (off by default).
    #[arg(long)]
    pub multicast_scouting: bool,
    /// Link lease in ms: a frozen peer is noticed after about this long.
    #[arg(long, value_name = "MS")]
    pub lease_ms: Option<u64>,
    /// User name for Zenoh's user/password authentication (the compose
    /// fleet's router demands one: see docs/deploy.md).
    #[arg(long, env = ENV_USER, value_name = "USER")]
    pub zenoh_user: Option<String>,
    /// File whose first line is that user's password.
    #[arg(long, env = ENV_PASSWORD_FILE, value_name = "FILE")]
    pub zenoh_password_file: Option<PathBuf>,
}

/// Environment variable naming the Zenoh user (`--zenoh-user`).
pub const ENV_USER: &str = "FLOTILLA_ZENOH_USER";
/// Environment variable naming the password file (`--zenoh-password-file`).
pub const ENV_PASSWORD_FILE: &str = "FLOTILLA_ZENOH_PASSWORD_FILE";

/// Why the Zenoh session could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    #[error("invalid --fleet: {0}")]
    Fleet(#[from] flotilla_protocol::ProtocolError),
    #[error("cannot load Zenoh config {path}: {reason}")]
    ConfigFile { path: PathBuf, reason: String },
    #[error("invalid Zenoh setting {key} = {value}: {reason}")]
    Setting {
        key: &'static str,
        value: String,
        reason: String,
    },
    #[error("cannot open the Zenoh session: {0}")]
    Open(String),
    #[error("cannot read the Zenoh password file {path}: {reason}")]
    PasswordFile { path: PathBuf, reason: String },
}

impl Default for CommonArgs {
    fn default() -> Self {
        Self {
            fleet: DEFAULT_FLEET.to_string(),
            zenoh_config: None,
            connect: Vec::new(),
            listen: Vec::new(),
            mode: Mode::Peer,
            multicast_scouting: false,
            lease_ms: None,
            zenoh_user: None,
            zenoh_password_file: None,
        }
    }
}

fn json_string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".to_string())
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).unwrap_or_else(|_| "[]".to_string())
}

impl CommonArgs {
    /// The fleet name, validated.
    pub fn fleet_name(&self) -> Result<FleetName, NetError> {
        Ok(FleetName::new(self.fleet.clone())?)
    }

    /// The fleet's keys.
    pub fn keys(&self) -> Result<FleetKeys, NetError> {
        Ok(FleetKeys::new(self.fleet_name()?))
    }

    /// The Zenoh config these flags describe.
    pub fn zenoh_config(&self) -> Result<zenoh::Config, NetError> {
        let mut config = match &self.zenoh_config {
            Some(path) => zenoh::Config::from_file(path).map_err(|e| NetError::ConfigFile {
                path: path.clone(),
                reason: e.to_string(),
            })?,
            None => zenoh::Config::default(),
        };
        let mut set = |key: &'static str, value: String| {
            config
                .insert_json5(key, &value)
                .map_err(|e| NetError::Setting {
                    key,
                    value: value.clone(),
                    reason: e.to_string(),
                })
        };
        let mode = match self.mode {
            Mode::Peer => "\"peer\"",
            Mode::Client => "\"client\"",
            Mode::Router => "\"router\"",
        };
        set("mode", mode.to_string())?;
        if !self.connect.is_empty() {
            set("connect/endpoints", json_list(&self.connect))?;
        }
        if !self.listen.is_empty() {
            set("listen/endpoints", json_list(&self.listen))?;
        }
        if self.zenoh_config.is_none() || self.multicast_scouting {
            set(
                "scouting/multicast/enabled",
                self.multicast_scouting.to_string(),
            )?;
        }
        if let Some(lease) = self.lease_ms {
            if !(100..=600_000).contains(&lease) {
                return Err(NetError::Setting {
                    key: "transport/link/tx/lease",
                    value: lease.to_string(),
                    reason: "must be within 100..=600000 ms".into(),
                });
            }
            set("transport/link/tx/lease", lease.to_string())?;
            set(
                "transport/link/tx/keep_alive",
                KEEP_ALIVES_PER_LEASE.to_string(),
            )?;
            // A message that must not be dropped (declarations, our
            // blocking one-shots) waits at most a tenth of the lease for
            // room in a link's queue, then that link is closed. Zenoh's
            // default (5 s) lets one silently dead client stall a router
            // that forwards to it long enough for every other client's
            // lease to expire (seen: two workers cut off by `docker network
            // disconnect` dropped the whole compose fleet's sessions).
            set(
                "transport/link/tx/queue/congestion_control/block/wait_before_close",
                (lease * 1000 / BLOCK_WAIT_PER_LEASE).to_string(),
            )?;
        }
        if let Some((user, password)) = self.credentials()? {
            set("transport/auth/usrpwd/user", json_string(&user))?;
            set("transport/auth/usrpwd/password", json_string(&password))?;
        }
        Ok(config)
    }

    /// The user and password to authenticate with: the flags, else the
    /// environment ([`ENV_USER`], [`ENV_PASSWORD_FILE`]: args built in
    /// code, like the CLI's, read them too). Both or neither.
    pub fn credentials(&self) -> Result<Option<(String, String)>, NetError> {
        let env = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
        let user = self.zenoh_user.clone().or_else(|| env(ENV_USER));
        let file = self
            .zenoh_password_file
            .clone()
            .or_else(|| env(ENV_PASSWORD_FILE).map(PathBuf::from));
        match (user, file) {
            (None, None) => Ok(None),
            (Some(user), Some(path)) => {
                let text = std::fs::read_to_string(&path).map_err(|e| NetError::PasswordFile {
                    path: path.clone(),
                    reason: e.to_string(),
                })?;
                let password = text.lines().next().unwrap_or_default().trim().to_string();
                if password.is_empty() {
                    return Err(NetError::PasswordFile {
                        path,
                        reason: "its first line is empty".into(),
                    });
                }
                Ok(Some((user, password)))
            }
            (user, _) => Err(NetError::Setting {
                key: "transport/auth/usrpwd",
                value: user.unwrap_or_default(),
                reason: format!(
                    "a Zenoh user needs a password file and a password file a user \
                     (--zenoh-user / {ENV_USER} with --zenoh-password-file / {ENV_PASSWORD_FILE})"
                ),
            }),
        }
    }

    /// The lease in force (what a frozen peer costs to notice).
    pub fn lease(&self) -> Duration {
        Duration::from_millis(self.lease_ms.unwrap_or(DEFAULT_LEASE_MS))
    }
}

/// Makes `config` (a router's) demand user/password authentication
/// against the `user:password` lines of `credentials` and enforce
/// `policy` (an `access_control` object, e.g.
/// `flotilla_protocol::acl::router_policy`).
pub fn secure_router(
    config: &mut zenoh::Config,
    credentials: &std::path::Path,
    policy: &serde_json::Value,
) -> Result<(), NetError> {
    let path = credentials.display().to_string();
    let text = std::fs::read_to_string(credentials).map_err(|e| NetError::PasswordFile {
        path: credentials.to_path_buf(),
        reason: e.to_string(),
    })?;
    if !text.lines().any(|l| {
        l.split_once(':')
            .is_some_and(|(u, p)| !u.is_empty() && !p.is_empty())
    }) {
        return Err(NetError::PasswordFile {
            path: credentials.to_path_buf(),
            reason: "no user:password line".into(),
        });
    }
    let mut set = |key: &'static str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| NetError::Setting {
                key,
                value: value.chars().take(200).collect(),
                reason: e.to_string(),
            })
    };
    set("transport/auth/usrpwd/dictionary_file", json_string(&path))?;
    set("access_control", policy.to_string())?;
    Ok(())
}

/// Opens a Zenoh session with `args` and logs its id and locators.
pub async fn open(args: &CommonArgs) -> Result<zenoh::Session, NetError> {
    let config = args.zenoh_config()?;
    let session = zenoh::open(config)
        .await
        .map_err(|e| NetError::Open(e.to_string()))?;
    tracing::info!(
        zid = %session.zid(),
        listen = ?args.listen,
        connect = ?args.connect,
        fleet = %args.fleet,
        "zenoh session open"
    );
    Ok(session)
}

/// Asks every queryable matching `key` (all targets, no consolidation) and
/// returns the payloads of the OK replies that arrive within `timeout`.
pub async fn query_all(session: &zenoh::Session, key: &str, timeout: Duration) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    let Ok(replies) = session
        .get(key)
        .target(zenoh::query::QueryTarget::All)
        .consolidation(zenoh::query::ConsolidationMode::None)
        .timeout(timeout)
        .await
    else {
        return out;
    };
    while let Ok(reply) = replies.recv_async().await {
        if let Ok(sample) = reply.result() {
            out.push(sample.payload().to_bytes().to_vec());
        }
    }
    out
}

/// Resolves when the process receives SIGINT (Ctrl-C) or SIGTERM.
pub async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                }
            }
            Err(e) => {
                tracing::warn!(error = %e, "cannot listen for SIGTERM; Ctrl-C only");
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
    tracing::info!("shutdown requested");
}

/// Logs to stderr with `RUST_LOG` (default `info,zenoh=error`).
pub fn init_tracing() {
    init_tracing_with("info,zenoh=error");
}

/// Logs to stderr with `RUST_LOG`, else `default` (a tracing filter).
pub fn init_tracing_with(default: &str) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn example_config_file_parses() {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("zenoh-example.json5");
        let args = CommonArgs {
            zenoh_config: Some(path),
            ..CommonArgs::default()
        };
        let config = args.zenoh_config().expect("example config parses");
        let lease = config.get_json("transport/link/tx/lease").unwrap();
        assert_eq!(lease, "2000");
    }

    #[test]
    fn flags_reach_the_config() {
        let args = CommonArgs {
            connect: vec!["tcp/127.0.0.1:7447".into()],
            listen: vec!["tcp/127.0.0.1:0".into()],
            lease_ms: Some(1000),
            ..CommonArgs::default()
        };
        let c = args.zenoh_config().unwrap();
        assert!(c.get_json("connect/endpoints").unwrap().contains("7447"));
        assert!(c
            .get_json("listen/endpoints")
            .unwrap()
            .contains("127.0.0.1:0"));
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        assert_eq!(c.get_json("transport/link/tx/lease").unwrap(), "1000");
        assert_eq!(
            c.get_json("transport/link/tx/queue/congestion_control/block/wait_before_close")
                .unwrap(),
            "100000",
            "a blocked send gives up after a tenth of the lease"
        );
    }

    #[test]
    fn bad_flags_are_clear_errors() {
        let args = CommonArgs {
            fleet: "a/b".into(),
            ..CommonArgs::default()
        };
        assert!(args.fleet_name().is_err());
        let args = CommonArgs {
            lease_ms: Some(1),
            ..CommonArgs::default()
        };
        let e = args.zenoh_config().unwrap_err().to_string();
        assert!(e.contains("lease"), "{e}");
        let args = CommonArgs {
            connect: vec!["nonsense".into()],
            ..CommonArgs::default()
        };
        assert!(args.zenoh_config().is_err());
    }

    #[test]
    fn credentials_come_from_a_user_and_a_password_file_both_or_neither() {
        let dir = std::env::temp_dir().join(format!("flotilla-net-cred-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("pw");
        std::fs::write(&file, "s3cret\nignored\n").unwrap();
        let args = CommonArgs {
            zenoh_user: Some("agent-worker-1".into()),
            zenoh_password_file: Some(file.clone()),
            ..CommonArgs::default()
        };
        assert_eq!(
            args.credentials().unwrap(),
            Some(("agent-worker-1".to_string(), "s3cret".to_string()))
        );
        let c = args.zenoh_config().unwrap();
        assert_eq!(
            c.get_json("transport/auth/usrpwd/user").unwrap(),
            "\"agent-worker-1\""
        );
        let half = CommonArgs {
            zenoh_user: Some("operator".into()),
            zenoh_password_file: None,
            ..CommonArgs::default()
        };
        if std::env::var(ENV_PASSWORD_FILE).is_err() {
            let e = half.credentials().unwrap_err().to_string();
            assert!(e.contains("password file"), "{e}");
        }
        std::fs::write(&file, "\n").unwrap();
        let e = args.credentials().unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
        let missing = CommonArgs {
            zenoh_password_file: Some(dir.join("nope")),
            ..args
        };
        assert!(missing
            .credentials()
            .unwrap_err()
            .to_string()
            .contains("nope"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
