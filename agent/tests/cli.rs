//! The `agent` binary refuses bad flags and bad fleet files with a clear
//! message and exit 2. (Being an integration test of this package, this file
//! also makes `cargo test --workspace` build `target/<profile>/agent`, which
//! the fleet tests in `tests/` start as real processes.)

use std::process::Command;

fn agent() -> Command {
    Command::new(env!("CARGO_BIN_EXE_agent"))
}

#[test]
fn an_unknown_agent_id_is_refused() {
    let out = agent()
        .args(["--id", "worker-9", "--role", "worker"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("worker-9 is not in the fleet file"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_role_that_disagrees_with_the_fleet_file_is_refused() {
    let out = agent()
        .args(["--id", "worker-1", "--role", "scout"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("is a worker in the fleet file"), "{err}");
}

#[test]
fn an_unknown_role_is_refused() {
    let out = agent()
        .args(["--id", "worker-1", "--role", "pilot"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown role"));
}

#[test]
fn a_missing_fleet_file_is_reported() {
    let out = agent()
        .args(["--id", "worker-1", "--role", "worker"])
        .args(["--config", "/nonexistent/fleet.json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/fleet.json"), "{err}");
}

/// The timing flags are checked against each other (docs/consensus.md,
/// "Timing assumptions"): a lease a cut-off agent could not stop within,
/// or states too rare for the sight window, are refused naming the bound.
#[test]
fn a_timing_that_breaks_the_safety_argument_is_refused() {
    for (flag, value, says) in [
        ("--lease-ms", "100", "use more than 560 ms"),
        ("--state-hz", "1", "use at least 7.5 Hz"),
        ("--control-hz", "0", "is not a rate"),
    ] {
        let out = agent()
            .args(["--id", "worker-1", "--role", "worker", flag, value])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{flag} {value}: {err}");
    }
}
