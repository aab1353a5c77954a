//! The chaos suite in containers (issue 13): `container-chaos` brings the
//! compose fleet of `deploy/` up (its own project, port and fleet name),
//! runs every scenario (kill -9 three agents, pause the leader, cut two
//! workers off the network, 5 % packet loss, restart the gateway, break
//! the quorum) and fails when any mission is lost, any task is done twice
//! as the world saw it, robots collide or the task tables disagree. Its
//! timeline and `figure:` lines go to the test's output.
//!
//! Needs a Docker engine and docker-compose (CI has both). Where there is
//! none, `FLOTILLA_SKIP_DOCKER=1` skips it and says so; without that
//! variable a missing engine fails the test.

use anyhow::{ensure, Result};
use std::process::{Command, Stdio};
use std::time::Instant;

#[test]
fn the_compose_fleet_survives_the_chaos_suite() -> Result<()> {
    if std::env::var("FLOTILLA_SKIP_DOCKER").is_ok_and(|v| v == "1") {
        eprintln!("FLOTILLA_SKIP_DOCKER=1: the container chaos suite is skipped");
        return Ok(());
    }
    ensure!(
        flotilla_tests::compose::available(),
        "no Docker engine or docker-compose here (set FLOTILLA_SKIP_DOCKER=1 to skip this test)"
    );
    let bin = flotilla_tests::bin("container-chaos")?;
    let port = flotilla_tests::free_port()?;
    let t0 = Instant::now();
    let status = Command::new(bin)
        .args(["--project", "flotillatest", "--fleet", "ctest"])
        .args(["--port", &port.to_string()])
        .stdin(Stdio::null())
        .status()?;
    println!(
        "container chaos suite: {status} after {:.0} s",
        t0.elapsed().as_secs_f64()
    );
    ensure!(
        status.success(),
        "the container chaos suite failed ({status})"
    );
    Ok(())
}
