//! A real client nobody here wrote: the `eclipse-zenoh` Python package
//! from PyPI sends a mission with its `get` to the real gateway and fleet,
//! checks the reply, and follows the completion events
//! (`tests/python/client.py`).
//!
//! The Python interpreter with `eclipse-zenoh` installed is
//! `$FLOTILLA_PYTHON`, or `target/py-venv/bin/python` (what `.ci/run`
//! installs: `python3 -m venv target/py-venv && target/py-venv/bin/pip
//! install eclipse-zenoh==1.10.2`). Without it the test fails and says so.

use flotilla_protocol::ids::FleetName;
use flotilla_protocol::keys::FleetKeys;
use flotilla_tests::observer::Observer;
use flotilla_tests::{
    data_dir, session, start_gateway, unique_fleet, wait_all_quorum, workspace_root, Fleet,
};
use std::process::Command;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_python_zenoh_client_sends_a_mission_and_sees_it_complete() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let python = std::env::var("FLOTILLA_PYTHON")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|_| workspace_root().join("target/py-venv/bin/python"));
    let probe = Command::new(&python).args(["-c", "import zenoh"]).output();
    match probe {
        Ok(o) if o.status.success() => {}
        _ => anyhow::bail!(
            "{} cannot import zenoh: run `python3 -m venv target/py-venv && target/py-venv/bin/pip install eclipse-zenoh==1.10.2` (what .ci/run does) or set FLOTILLA_PYTHON",
            python.display()
        ),
    }
    let name = unique_fleet("python");
    let fleet = Fleet::start("tiny.json", &name)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let dir = data_dir("python")?;
    let _gw = start_gateway(&fleet.sim.endpoint, &name, &dir)?;
    let s = session(&fleet.sim.endpoint, &name).await?;
    let obs = Observer::new(&s, &keys).await?;
    wait_all_quorum(&obs).await?;

    let script = workspace_root().join("tests/python/client.py");
    let out = tokio::task::spawn_blocking(move || {
        Command::new(python)
            .arg(script)
            .arg(&fleet.sim.endpoint)
            .arg(&name)
            .arg("Go to the kitchen")
            .output()
    })
    .await??;
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}");
    println!("{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(0), "the Python client failed");
    assert!(stdout.contains("reply: mission"), "{stdout}");
    assert!(
        stdout.contains("event "),
        "no events reached Python: {stdout}"
    );
    assert!(stdout.contains("completed"), "{stdout}");
    Ok(())
}
