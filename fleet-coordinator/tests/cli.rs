//! The `fleet-coordinator` binary refuses bad flags, a bad scenario file
//! and an unusable data directory with a clear message and exit 2. (Being
//! an integration test of this package, this also makes `cargo test
//! --workspace` build `target/<profile>/fleet-coordinator`, which the
//! multi-process tests start.)

use std::process::Command;

fn gateway() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fleet-coordinator"))
}

#[test]
fn an_unusable_data_dir_is_refused() {
    let out = gateway()
        .args(["--data-dir", "/proc/flotilla/cannot"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/proc/flotilla/cannot"), "{err}");
}

#[test]
fn a_bad_scenario_file_is_refused() {
    let out = gateway()
        .args(["--scenario", "/nonexistent/s.json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/s.json"));
}

#[test]
fn a_bad_fleet_name_is_refused() {
    let dir = std::env::temp_dir().join(format!("flotilla-gw-cli-{}", std::process::id()));
    let out = gateway()
        .args(["--fleet", "no/slashes"])
        .arg("--data-dir")
        .arg(&dir)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--fleet"));
}
