//! The `fleet-sim` command as a user runs it: a default run on the
//! warehouse exits 0 with its summary and figures, the same seed twice
//! gives identical digests, bad input exits 2 saying what is wrong.

use std::process::{Command, Output};

fn fleet_sim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fleet-sim"))
        .args(args)
        .output()
        .expect("fleet-sim runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn a_seeded_run_repeats_and_prints_its_figures() {
    let o = fleet_sim(&[
        "--seed",
        "5",
        "--mission",
        "Go to the kitchen",
        "--faults",
        "3s kill scout-1; 5s restart scout-1",
        "--repeat",
        "2",
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("2 runs of seed 5: digests identical"), "{t}");
    assert!(t.contains("figure: sim_speed "), "{t}");
    assert!(
        t.contains("mission \"Go to the kitchen\": completed"),
        "{t}"
    );
}

#[test]
fn bad_input_exits_2_and_says_why() {
    for (args, why) in [
        (vec!["--faults", "3s explode worker-1"], "unknown fault"),
        (vec!["--faults", "3s kill nobody-9"], "not in the fleet"),
        (vec!["--agents", "1"], "at least 2 agents"),
        (vec!["--loss", "3"], "rates within 0..=1"),
        (vec!["--scenario", "/nonexistent.json"], "nonexistent"),
    ] {
        let o = fleet_sim(&args);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {t}");
        assert!(t.contains(why), "{args:?}: {t}");
    }
}

/// The soak with random faults, seed 16: a robot carrying book-1 to the
/// outside met human-1 walking the aisle toward it and, holding only when
/// the person's cells took its own cell, was herded back along the aisle
/// and round again for minutes (stranded; the same seen twice over real
/// Zenoh). Holding when they take its way on finishes every mission.
#[test]
fn a_robot_whose_way_a_person_takes_holds_and_the_soak_finishes() {
    let o = fleet_sim(&[
        "--seed",
        "16",
        "--soak-minutes",
        "10",
        "--concurrent",
        "3",
        "--random-faults",
        "8",
    ]);
    let t = text(&o);
    assert!(t.contains("figure: soak_stuck 0 count"), "{t}");
    assert!(t.contains("figure: violations 0 count"), "{t}");
}
