//! The chaos suite in containers (issue 13): `container-chaos` brings the
//! compose fleet of `deploy/` up (its own project, port and fleet name),
//! runs every scenario (kill -9 three agents, pause the leader, cut two
//! workers off the network, 5 % packet loss, restart the gateway, break
//! the quorum) and fails when any mission is lost, any task is done twice
//! as the world saw it, robots collide or the task tables disagree. Its
//! timeline and `figure:` lines go to the test's output. A second test
//! runs the two-site fleet (`--sites 2`: linked routers, a cut link). On
//! failure the error names the scenarios that failed and why, so that the
//! end of a CI log is enough to know what broke.
//!
//! Needs a Docker engine and docker-compose (CI has both). Where there is
//! none, `FLOTILLA_SKIP_DOCKER=1` skips it and says so; without that
//! variable a missing engine fails the test.

use anyhow::{ensure, Context, Result};
use std::io::{BufRead, BufReader, Read};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Echoes every line of `from` to the test's output and keeps the ones a
/// failure report needs (verdicts, problems, errors).
fn relay(
    from: impl Read + Send + 'static,
    keep: Arc<Mutex<Vec<String>>>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        for line in BufReader::new(from).lines().map_while(Result::ok) {
            println!("{line}");
            let t = line.trim_start();
            if t.starts_with("###")
                || t.starts_with("→ FAIL")
                || t.starts_with("PROBLEM")
                || t.starts_with("Error")
                || t.starts_with("container chaos failed")
            {
                if let Ok(mut k) = keep.lock() {
                    k.push(line);
                }
            }
        }
    })
}

/// One compose fleet at a time: the two tests share the engine, the two
/// cores and `deploy/secrets/`.
static ENGINE: Mutex<()> = Mutex::new(());

/// Runs `container-chaos` with `args` on a fresh project and port, its
/// output relayed; fails with the failed scenarios' verdicts.
fn suite(project: &str, args: &[&str]) -> Result<()> {
    if std::env::var("FLOTILLA_SKIP_DOCKER").is_ok_and(|v| v == "1") {
        eprintln!("FLOTILLA_SKIP_DOCKER=1: the container chaos suite is skipped");
        return Ok(());
    }
    ensure!(
        flotilla_tests::compose::available(),
        "no Docker engine or docker-compose here (set FLOTILLA_SKIP_DOCKER=1 to skip this test)"
    );
    let _one = ENGINE.lock().unwrap_or_else(|p| p.into_inner());
    let bin = flotilla_tests::bin("container-chaos")?;
    let port = flotilla_tests::free_port()?;
    let t0 = Instant::now();
    let mut child = Command::new(bin)
        .args(["--project", project, "--fleet", "ctest"])
        .args(["--port", &port.to_string()])
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    let keep = Arc::new(Mutex::new(Vec::new()));
    let out = relay(child.stdout.take().context("no stdout")?, keep.clone());
    let err = relay(child.stderr.take().context("no stderr")?, keep.clone());
    let status = child.wait()?;
    let _ = out.join();
    let _ = err.join();
    println!(
        "container-chaos {args:?}: {status} after {:.0} s",
        t0.elapsed().as_secs_f64()
    );
    sweep(project, args);
    let report = keep.lock().map(|k| k.join("\n")).unwrap_or_default();
    ensure!(
        status.success(),
        "container-chaos {args:?} failed ({status}):\n{report}"
    );
    Ok(())
}

/// Makes sure `project`'s fleet is gone once `container-chaos` exited:
/// its own teardown (`Compose`'s drop) once left the one-site fleet
/// running after a passing suite, eleven containers loading the two cores
/// for the rest of the run. Says so when it finds any, then runs
/// `deploy/down.sh -v` for the project (not with `FLOTILLA_KEEP=1`).
fn sweep(project: &str, args: &[&str]) {
    if std::env::var("FLOTILLA_KEEP").is_ok_and(|v| v == "1") {
        return;
    }
    let label = format!("label=com.docker.compose.project={project}");
    let left = Command::new("docker")
        .args(["ps", "-q", "--filter", &label])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).lines().count())
        .unwrap_or(0);
    if left == 0 {
        return;
    }
    println!("container-chaos left {left} containers of {project} running: tearing them down");
    let sites = if args.contains(&"2") { "2" } else { "1" };
    let down = flotilla_tests::workspace_root().join("deploy/down.sh");
    match Command::new("bash")
        .arg(down)
        .arg("-v")
        .env("FLOTILLA_PROJECT", project)
        .env("FLOTILLA_SITES", sites)
        .status()
    {
        Ok(s) if s.success() => {}
        other => println!("deploy/down.sh for {project}: {other:?}"),
    }
}

#[test]
fn the_compose_fleet_survives_the_chaos_suite() -> Result<()> {
    suite("flotillatest", &[])
}

/// Issue 13 §4: two sites on separate Docker networks, joined only through
/// two linked routers; missions cross them, and a cut link heals.
#[test]
fn a_fleet_on_two_sites_joined_by_linked_routers_survives_a_cut_link() -> Result<()> {
    suite("flotillasites", &["--sites", "2"])
}
