//! The compose fleet of `deploy/` as a test fixture: brought up by
//! `deploy/up.sh` under its own project name, host port and fleet name
//! (so it never meets a user's fleet), torn down when dropped, and the
//! chaos primitives that act on its containers from the host: a crash
//! (kill -9 of the program's host PID, so the restart policy fires), a
//! manual kill (stays down), `docker pause`, a network cut
//! (`docker network disconnect`), random packet loss (iptables
//! `statistic` in the container's network namespace; the kernel here has
//! no netem) and a restart. With two sites
//! (`deploy/docker-compose.sites.yml`) the fleet is split over two
//! networks joined only by two linked routers; a site's link can be cut.

use anyhow::{bail, Context, Result};
use std::path::PathBuf;
use std::process::{Command, Stdio};

use crate::workspace_root;

/// A compose fleet started by `deploy/up.sh`.
pub struct Compose {
    /// The compose project (names its containers, network and volume).
    pub project: String,
    /// The router's port on the host's loopback.
    pub port: u16,
    /// The fleet name every process runs under.
    pub fleet: String,
    /// 1, or 2 for the two-site fleet of `deploy/docker-compose.sites.yml`.
    pub sites: u8,
    files: Vec<PathBuf>,
    /// Services with a packet-loss rule in force.
    lossy: std::sync::Mutex<Vec<String>>,
    keep: bool,
}

/// Runs `cmd`, failing with its stderr when it fails; returns stdout.
/// How often [`Compose::pause`] tries to freeze a container.
pub const PAUSE_TRIES: u32 = 5;

fn run(cmd: &mut Command) -> Result<String> {
    let out = cmd
        .stdin(Stdio::null())
        .output()
        .with_context(|| format!("running {cmd:?}"))?;
    if !out.status.success() {
        bail!(
            "{cmd:?} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The base image the fleet's image is built on: `FLOTILLA_BASE`, else
/// `debian:bookworm-slim` when the engine has it, else the local base
/// `deploy/base-image.sh` builds (what `deploy/up.sh` picks, without its
/// one pull attempt: a test never reaches for a registry).
pub fn base() -> String {
    if let Ok(b) = std::env::var("FLOTILLA_BASE") {
        if !b.is_empty() {
            return b;
        }
    }
    let has = Command::new("docker")
        .args(["image", "inspect", "debian:bookworm-slim"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if has {
        "debian:bookworm-slim".into()
    } else {
        "flotilla/bookworm-base:local".into()
    }
}

/// Whether a Docker engine and docker-compose answer here.
pub fn available() -> bool {
    let ok = |c: &mut Command| {
        c.stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    ok(Command::new("docker").args(["info", "--format", "{{.ServerVersion}}"]))
        && ok(Command::new("docker-compose").arg("version"))
}

impl Compose {
    /// Brings the fleet up with `deploy/up.sh` (stage the binaries, build
    /// the image on a local base where nothing can be pulled, start, wait
    /// for a quorum of the eight agents). Its output goes to stderr.
    /// `FLOTILLA_KEEP=1` leaves the fleet running after the test.
    pub fn up(project: &str, port: u16, fleet: &str) -> Result<Compose> {
        Compose::up_sites(project, port, fleet, 1)
    }

    /// [`Compose::up`] of the fleet on `sites` sites: 1, or 2 for the
    /// two-site fleet (`FLOTILLA_SITES=2 deploy/up.sh`).
    pub fn up_sites(project: &str, port: u16, fleet: &str, sites: u8) -> Result<Compose> {
        let root = workspace_root();
        let mut files = vec![root.join("deploy/docker-compose.yml")];
        match sites {
            1 => {}
            2 => files.push(root.join("deploy/docker-compose.sites.yml")),
            n => bail!("a compose fleet has 1 or 2 sites, not {n}"),
        }
        let c = Compose {
            project: project.to_string(),
            port,
            fleet: fleet.to_string(),
            sites,
            files,
            lossy: Default::default(),
            keep: std::env::var("FLOTILLA_KEEP").is_ok_and(|v| v == "1"),
        };
        let status = Command::new("bash")
            .arg(root.join("deploy/up.sh"))
            .env("FLOTILLA_PROJECT", project)
            .env("FLOTILLA_PORT", port.to_string())
            .env("FLOTILLA_FLEET", fleet)
            .env("FLOTILLA_BASE", base())
            .env("FLOTILLA_SITES", sites.to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::inherit())
            .stderr(Stdio::inherit())
            .status()
            .context("running deploy/up.sh")?;
        if !status.success() {
            let _ = c
                .compose(&["logs", "--tail", "30"])
                .map(|l| eprintln!("{l}"));
            bail!("deploy/up.sh failed ({status})");
        }
        Ok(c)
    }

    /// The operator's password file (`deploy/secrets.sh` writes it; the
    /// host speaks to the fleet as the operator).
    pub fn operator_password(&self) -> PathBuf {
        workspace_root().join("deploy/secrets/operator.password")
    }

    /// The router's endpoint on the host.
    pub fn endpoint(&self) -> String {
        format!("tcp/127.0.0.1:{}", self.port)
    }

    /// Runs docker-compose on this project.
    pub fn compose(&self, args: &[&str]) -> Result<String> {
        let mut cmd = Command::new("docker-compose");
        for f in &self.files {
            cmd.arg("-f").arg(f);
        }
        run(cmd
            .args(["-p", &self.project])
            .args(args)
            .env("FLOTILLA_PORT", self.port.to_string())
            .env("FLOTILLA_FLEET", &self.fleet)
            .env("FLOTILLA_BASE", base()))
    }

    /// The container id of `service` (stopped ones included), by the
    /// labels docker-compose puts on it: one `docker ps`, not a compose run.
    pub fn container(&self, service: &str) -> Result<String> {
        let id = run(Command::new("docker").args([
            "ps",
            "-aq",
            "--filter",
            &format!("label=com.docker.compose.project={}", self.project),
            "--filter",
            &format!("label=com.docker.compose.service={service}"),
        ]))?;
        match id.lines().next() {
            Some(id) if !id.is_empty() => Ok(id.to_string()),
            _ => bail!("service {service} has no container"),
        }
    }

    /// The host PID of the container's init (its network namespace's
    /// owner).
    fn init_pid(&self, service: &str) -> Result<String> {
        run(Command::new("docker").args([
            "inspect",
            "-f",
            "{{.State.Pid}}",
            &self.container(service)?,
        ]))
    }

    /// The host PID of the program `service` runs (the child of the
    /// container's init).
    pub fn program_pid(&self, service: &str) -> Result<u32> {
        let init = self.init_pid(service)?;
        let children = run(Command::new("pgrep").args(["-P", &init]))?;
        children
            .lines()
            .next()
            .and_then(|p| p.trim().parse().ok())
            .with_context(|| format!("{service}: no program under init {init}"))
    }

    /// A crash: kill -9 of the services' programs from the host, all in
    /// one `kill` once their PIDs are known. Docker sees each container
    /// exit on its own, so the restart policy fires. Returns when the
    /// signal was sent.
    pub fn crash(&self, services: &[&str]) -> Result<std::time::Instant> {
        let pids: Vec<String> = services
            .iter()
            .map(|s| self.program_pid(s).map(|p| p.to_string()))
            .collect::<Result<_>>()?;
        let at = std::time::Instant::now();
        run(Command::new("kill").arg("-KILL").args(&pids))?;
        Ok(at)
    }

    /// Runs `docker VERB… <container>`; returns when it was started (the
    /// container looked up first, so the instant is the fault's).
    fn docker(&self, verb: &[&str], service: &str) -> Result<std::time::Instant> {
        let id = self.container(service)?;
        let at = std::time::Instant::now();
        run(Command::new("docker").args(verb).arg(&id))?;
        Ok(at)
    }

    /// `docker kill -s KILL`: a manual stop, the container stays down.
    pub fn kill(&self, service: &str) -> Result<std::time::Instant> {
        self.docker(&["kill", "-s", "KILL"], service)
    }

    /// Starts a stopped service's container again.
    pub fn start(&self, service: &str) -> Result<std::time::Instant> {
        self.docker(&["start"], service)
    }

    /// Freezes every process of the service (cgroup freezer). The kernel
    /// may fail to freeze a cgroup in time under load ("OCI runtime pause
    /// failed: unable to freeze", seen on CI); runc thaws it again then,
    /// so the pause is tried up to [`PAUSE_TRIES`] times. Returns when the
    /// pause that took was started.
    pub fn pause(&self, service: &str) -> Result<std::time::Instant> {
        let id = self.container(service)?;
        let mut last = None;
        for attempt in 1..=PAUSE_TRIES {
            let at = std::time::Instant::now();
            match run(Command::new("docker").arg("pause").arg(&id)) {
                Ok(_) => return Ok(at),
                Err(e) => {
                    let paused = run(Command::new("docker").args([
                        "inspect",
                        "-f",
                        "{{.State.Paused}}",
                        &id,
                    ]));
                    if paused.as_deref().is_ok_and(|p| p == "true") {
                        return Ok(at);
                    }
                    eprintln!(
                        "  docker pause {service} failed (try {attempt} of {PAUSE_TRIES}): {e}"
                    );
                    last = Some(e);
                    std::thread::sleep(std::time::Duration::from_millis(200));
                }
            }
        }
        Err(last.unwrap_or_else(|| anyhow::anyhow!("docker pause {service}: no try made")))
    }

    /// Thaws a paused service.
    pub fn unpause(&self, service: &str) -> Result<std::time::Instant> {
        self.docker(&["unpause"], service)
    }

    /// Restarts the service's container (SIGTERM, then SIGKILL after 2 s).
    pub fn restart(&self, service: &str) -> Result<std::time::Instant> {
        self.docker(&["restart", "-t", "2"], service)
    }

    /// The Docker name of the project's compose network `network`.
    fn network(&self, network: &str) -> String {
        format!("{}_{network}", self.project)
    }

    /// Cuts the service off the fleet's network (one site).
    pub fn disconnect(&self, service: &str) -> Result<std::time::Instant> {
        self.disconnect_from(service, "default")
    }

    /// Joins the service to the fleet's network again, under its name.
    pub fn connect(&self, service: &str) -> Result<()> {
        self.connect_to(service, "default")
    }

    /// Cuts the service off the compose network `network` (`link`,
    /// `site-a`, … of the two-site fleet).
    pub fn disconnect_from(&self, service: &str, network: &str) -> Result<std::time::Instant> {
        let id = self.container(service)?;
        let at = std::time::Instant::now();
        run(Command::new("docker").args(["network", "disconnect", &self.network(network), &id]))?;
        Ok(at)
    }

    /// Joins the service to the compose network `network` again, under
    /// its name.
    pub fn connect_to(&self, service: &str, network: &str) -> Result<()> {
        let id = self.container(service)?;
        run(Command::new("docker").args([
            "network",
            "connect",
            "--alias",
            service,
            &self.network(network),
            &id,
        ]))?;
        Ok(())
    }

    /// The service's address on the compose network `network`.
    pub fn address(&self, service: &str, network: &str) -> Result<String> {
        let ip = run(Command::new("docker").args([
            "inspect",
            "-f",
            &format!(
                "{{{{(index .NetworkSettings.Networks \"{}\").IPAddress}}}}",
                self.network(network)
            ),
            &self.container(service)?,
        ]))?;
        if ip.is_empty() || ip == "<no value>" {
            bail!("{service} has no address on {network}");
        }
        Ok(ip)
    }

    /// Runs `argv` inside the service's container (`docker exec`);
    /// fails when it exits non-zero.
    pub fn exec(&self, service: &str, argv: &[&str]) -> Result<String> {
        run(Command::new("docker")
            .arg("exec")
            .arg(self.container(service)?)
            .args(argv))
    }

    fn iptables(&self, service: &str, op: &str, probability: f64) -> Result<()> {
        let init = self.init_pid(service)?;
        for chain in ["INPUT", "OUTPUT"] {
            run(Command::new("nsenter").args([
                "-t",
                &init,
                "-n",
                "iptables",
                op,
                chain,
                "-m",
                "statistic",
                "--mode",
                "random",
                "--probability",
                &format!("{probability}"),
                "-j",
                "DROP",
            ]))?;
        }
        Ok(())
    }

    /// Drops each packet in and out of the service with `probability`.
    pub fn loss(&self, service: &str, probability: f64) -> Result<()> {
        self.iptables(service, "-A", probability)?;
        if let Ok(mut l) = self.lossy.lock() {
            l.push(format!("{service}={probability}"));
        }
        Ok(())
    }

    /// Removes the loss rules of [`Compose::loss`].
    pub fn clear_loss(&self, service: &str, probability: f64) -> Result<()> {
        self.iptables(service, "-D", probability)?;
        if let Ok(mut l) = self.lossy.lock() {
            l.retain(|s| s != &format!("{service}={probability}"));
        }
        Ok(())
    }

    /// Undoes whatever a fault left behind: thaws paused containers,
    /// clears loss rules, reconnects cut ones and starts stopped ones
    /// (`docker-compose up -d`).
    pub fn restore(&self, services: &[&str]) -> Result<()> {
        let lossy = self.lossy.lock().map(|l| l.clone()).unwrap_or_default();
        for l in lossy {
            if let Some((s, p)) = l.split_once('=') {
                let p: f64 = p.parse().unwrap_or(0.05);
                let _ = self.clear_loss(s, p);
            }
        }
        for s in services {
            let id = self.container(s)?;
            let state = run(Command::new("docker").args([
                "inspect",
                "-f",
                "{{.State.Paused}} {{len .NetworkSettings.Networks}}",
                &id,
            ]))?;
            if state.starts_with("true") {
                self.unpause(s)?;
            }
            if state.ends_with(" 0") && self.sites == 1 {
                self.connect(s)?;
            }
        }
        self.compose(&["up", "-d", "--no-build"])?;
        Ok(())
    }

    /// The last `n` log lines of `service`.
    pub fn logs(&self, service: &str, n: usize) -> String {
        self.compose(&["logs", "--no-color", "--tail", &n.to_string(), service])
            .unwrap_or_else(|e| e.to_string())
    }
}

impl Drop for Compose {
    fn drop(&mut self) {
        if self.keep {
            eprintln!(
                "FLOTILLA_KEEP=1: the fleet stays up (FLOTILLA_SITES={} FLOTILLA_PROJECT={} deploy/down.sh -v)",
                self.sites, self.project
            );
            return;
        }
        if let Err(e) = self.compose(&["down", "-v", "-t", "2"]) {
            eprintln!("tearing down {}: {e}", self.project);
        }
    }
}
