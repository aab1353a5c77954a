//! The `sim-world` binary refuses bad input with a clear message and exit 2.

use std::process::Command;

fn sim_world() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim-world"))
}

#[test]
fn a_bad_scenario_names_the_field_and_line() {
    let dir = std::env::temp_dir().join(format!("flotilla-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.json");
    let good =
        std::fs::read_to_string(sim_world::scenario_file::shipped_dir().join("tiny.json")).unwrap();
    std::fs::write(&path, good.replacen("\"speed\": 0.8", "\"speed\": -2", 1)).unwrap();
    let out = sim_world().arg("--scenario").arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("humans[0].speed"), "{err}");
    assert!(err.contains("line "), "{err}");
    assert!(err.contains("bad.json"), "{err}");
}

#[test]
fn a_missing_scenario_file_is_reported() {
    let out = sim_world()
        .args(["--scenario", "/nonexistent/w.json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read scenario file"));
}

#[test]
fn help_lists_the_common_flags() {
    let out = sim_world().arg("--help").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for flag in [
        "--fleet",
        "--connect",
        "--listen",
        "--mode",
        "--zenoh-config",
        "--time-scale",
    ] {
        assert!(text.contains(flag), "missing {flag} in\n{text}");
    }
}
