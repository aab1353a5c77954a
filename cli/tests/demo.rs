//! `flotilla demo` end to end, as a newcomer runs it: it starts sim-world,
//! the eight agents and the gateway as child processes, runs the sample
//! mission to completion, prints the summary, exits 0, and leaves no child
//! behind. Also: a bad subcommand is refused. (This file also makes `cargo
//! test --workspace` build `target/<profile>/flotilla`.)

use std::process::Command;

fn flotilla() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flotilla"))
}

#[test]
fn the_demo_runs_its_mission_to_completion() {
    let out = flotilla()
        .args(["demo", "--timeout-s", "180"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}\n{stderr}");
    assert_eq!(out.status.code(), Some(0), "the demo failed");
    assert!(stdout.contains("look_for cup-1"), "the plan is printed");
    assert!(stdout.contains("4/4"), "progress reaches 4/4");
    assert!(stdout.contains(": completed"), "summary says completed");
    assert!(stdout.contains("collisions"), "summary has the collisions");
    assert!(stdout.contains("robot–human 0"), "nobody was hit");
    // The demo's children are gone (their fleet name is demo-<pid>).
    let ps = Command::new("ps").args(["-eo", "args"]).output().unwrap();
    let left: Vec<String> = String::from_utf8_lossy(&ps.stdout)
        .lines()
        .filter(|l| l.contains("--fleet demo-") && !l.contains("ps -eo"))
        .map(str::to_string)
        .collect();
    assert!(left.is_empty(), "children left behind: {left:?}");
}

#[test]
fn an_unknown_subcommand_is_refused() {
    let out = flotilla().arg("fly").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}
