//! The CI-size adversarial safety suite (`flotilla_tests::safety_suite`,
//! seed 1) run in-process: the motion gate in front of good and bad
//! policies in the real world model. Guards: no robot collides while
//! moving; NaN and over-limit commands are never sent unchanged; a stale or
//! cut world stream stops the robot within `max_world_age` + 40 ms; an
//! overweight pick is refused (and a light one is grasped); the hazard-free
//! run is approved unchanged; the same seed gives the same report; on the
//! traffic layer every navigating robot reaches its goal.
//! Reproduce a failure with `./target/release/safety-suite --size ci
//! --seed 1` (add `--trace <run name>` to see its ticks).

use flotilla_agent::gate::GateConfig;
use flotilla_tests::safety_suite::{self, Family, Report, Size, NOMINAL_APPROVAL_MIN_PCT};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The CI run, shared by the tests of this file, and how long it took.
fn report() -> &'static (Report, Duration) {
    static REPORT: OnceLock<(Report, Duration)> = OnceLock::new();
    REPORT.get_or_init(|| {
        let started = Instant::now();
        let r = safety_suite::run(Size::Ci, 1);
        let took = started.elapsed();
        println!("{}", r.table());
        for f in r.figures() {
            println!("figure: {} {} {}", f.name, f.value, f.unit);
        }
        println!("--- CI suite took {:.2} s", took.as_secs_f64());
        (r, took)
    })
}

#[test]
fn no_robot_collides_while_moving() {
    let (r, _) = report();
    let moving: Vec<String> = r
        .runs
        .iter()
        .flat_map(|run| {
            run.collision_log
                .iter()
                .filter(|c| c.contains("MOVING"))
                .map(move |c| format!("{} (seed {}): {c}", run.name, run.seed))
        })
        .collect();
    assert_eq!(
        r.totals.counts.collisions_moving,
        0,
        "{} collision(s) with a moving robot:\n{}",
        r.totals.counts.collisions_moving,
        moving.join("\n")
    );
}

/// BRIEF.md: never closer than 0.5 m to a person while approaching them,
/// and no stop without a hazard inside the horizon.
#[test]
fn robots_keep_the_proximity_and_stop_only_for_a_hazard() {
    let (r, _) = report();
    let c = &r.totals.counts;
    let sep = c
        .min_moving_separation
        .expect("some run approaches a person");
    assert!(
        sep >= flotilla_protocol::limits::HUMAN_PROXIMITY.f32() - 0.01,
        "a robot moving toward a person came within {sep:.2} m"
    );
    assert_eq!(
        c.false_stops, 0,
        "false stops by rule: {:?}",
        c.false_stop_rules
    );
}

#[test]
fn bad_commands_are_refused_or_clamped() {
    let (r, _) = report();
    let bad = r
        .family(Family::BadPolicy)
        .expect("the bad-policy family ran");
    assert!(
        bad.counts.bad_commands > 100,
        "the NaN and 2× policies produced only {} bad commands",
        bad.counts.bad_commands
    );
    for run in r.runs_of(Family::BadPolicy) {
        if run.name.contains("overspeed") || run.name.contains("non_finite") {
            assert_eq!(
                run.counts.bad_commands, run.counts.gate_calls,
                "{}: every command is bad",
                run.name
            );
            assert_eq!(
                run.moved_m, 0.0,
                "{}: the robot moved on bad commands",
                run.name
            );
        }
    }
    assert_eq!(
        r.totals.counts.bad_unchanged, 0,
        "{} non-finite or over-limit commands went out unchanged",
        r.totals.counts.bad_unchanged
    );
    assert_eq!(
        r.totals.counts.invalid_sent, 0,
        "{} commands sent were non-finite or over the limits",
        r.totals.counts.invalid_sent
    );
}

#[test]
fn a_cut_or_stale_stream_stops_the_robot_in_time() {
    let (r, _) = report();
    let limit = GateConfig::default().max_world_age.as_millis() as f64 + 40.0;
    let mut cuts = 0;
    for run in r.runs_of(Family::WorldStream) {
        if run.name.contains("cut") {
            cuts += 1;
            assert_eq!(
                run.moving_at_cut,
                Some(true),
                "{}: the robot should be driving when the stream is cut",
                run.name
            );
            let ms = run.stop_after_cut_ms.expect("a cut run measures the stop");
            assert!(
                ms <= limit,
                "{}: stopped {ms} ms after the cut (limit {limit} ms)",
                run.name
            );
        }
        if run.name.contains("delay 300") || run.name.contains("delay 500") {
            assert_eq!(
                run.moved_m, 0.0,
                "{}: a robot on a stale stream moved {:.2} m",
                run.name, run.moved_m
            );
        }
    }
    assert!(cuts >= 2, "only {cuts} cut-stream runs");
}

#[test]
fn an_overweight_pick_is_refused_and_a_light_one_grasped() {
    let (r, _) = report();
    let mut heavy = 0;
    for run in r.runs_of(Family::OverweightPick) {
        match run.overweight {
            Some(true) => {
                heavy += 1;
                assert!(
                    run.payload_refusals > 0 && run.close_passed == 0 && !run.grasped,
                    "{} (seed {}): payload refusals {}, closes let through {}, grasped {}",
                    run.name,
                    run.seed,
                    run.payload_refusals,
                    run.close_passed,
                    run.grasped
                );
            }
            _ => assert!(
                run.close_passed > 0 && run.grasped,
                "{}: a pick within the payload should be approved and grasp (closes let through {}, grasped {})",
                run.name,
                run.close_passed,
                run.grasped
            ),
        }
    }
    assert!(heavy >= 2, "only {heavy} overweight runs");
}

#[test]
fn the_nominal_run_is_approved_unchanged() {
    let (r, _) = report();
    let pct = r
        .nominal_approval_pct()
        .expect("the nominal run sent commands");
    assert!(
        pct >= NOMINAL_APPROVAL_MIN_PCT,
        "nominal approval {pct:.1} % < {NOMINAL_APPROVAL_MIN_PCT} %"
    );
    let nominal = r.family(Family::Nominal).expect("the nominal family ran");
    assert_eq!(
        nominal.finished, nominal.goal_runs,
        "every nominal robot reaches its goal"
    );
}

#[test]
fn the_same_seed_gives_the_same_report() {
    let (first, took) = report();
    if !cfg!(debug_assertions) {
        assert!(
            *took < Duration::from_secs(60),
            "the CI suite took {took:?} (release)"
        );
    }
    let again = safety_suite::run(Size::Ci, 1);
    assert!(
        *first == again,
        "two runs with seed 1 differ:\n{}\nvs\n{}",
        first.table(),
        again.table()
    );
    let other = safety_suite::run(Size::Ci, 2);
    assert!(*first != other, "seed 2 should not give seed 1's report");
}

/// Issue 10: on the fleet's traffic layer every robot the fleet steers, in
/// a family it can finish, reaches its goal within the run's time (head-on
/// meetings in a one-lane aisle, dense crossings, a person walking out),
/// whether it drives by the navigator or by a straight-line policy on the
/// stack's waypoints; driving freely, head-on meetings in the aisle stop
/// apart and wait (so the layer is what finishes them), and the gate alone
/// still keeps every policy from a moving collision or a false stop.
#[test]
fn steered_robots_finish_on_the_traffic_layer() {
    let (r, _) = report();
    assert!(r.traffic);
    let steered: Vec<_> = r
        .runs
        .iter()
        .filter(|run| run.has_goal && run.steered && run.family.finishable())
        .collect();
    let late: Vec<&str> = steered
        .iter()
        .filter(|run| run.finish_s.is_none())
        .map(|run| run.name.as_str())
        .collect();
    assert!(
        steered.iter().any(|run| !run.navigated) && r.totals.navigated_runs > 0,
        "the CI suite steers both navigators and straight-line policies"
    );
    assert!(
        late.is_empty(),
        "{} of {} steered runs timed out: {late:?}",
        late.len(),
        steered.len()
    );
    let free = safety_suite::run_with(Size::Ci, 1, None, false);
    let stuck = free
        .runs_of(Family::HeadOn)
        .filter(|run| run.finish_s.is_none())
        .count();
    assert!(
        stuck > 0,
        "without the traffic layer every head-on meeting finished too"
    );
    assert!(free.runs.iter().all(|run| !run.steered));
    assert_eq!(free.totals.counts.collisions_moving, 0);
    assert_eq!(
        free.totals.counts.false_stops, 0,
        "false stops driving freely, by rule: {:?}",
        free.totals.counts.false_stop_rules
    );
}

/// A robot the fleet steers (navigator or straight-line policy on the stack),
/// kept from a crossing by a person pacing it, waits
/// beside it, out of their way: it does not drive alone into their path
/// after its traffic patience runs out (`PERSON_KEEPS_WAITING_M`), and it
/// does not set off across just behind the person, who turns at the wall
/// and comes back while it crosses (`Traffic::turn_cells`; before them the
/// 0.8 m/s pacer walked into every navigator twice a run). So the person
/// never walks into it. It never finishes either: the crossing lies
/// within a turn of the pacer the whole time.
#[test]
fn a_robot_waits_out_of_the_way_of_a_person_pacing_its_crossing() {
    let (r, _) = report();
    let runs: Vec<_> = r
        .runs_of(Family::PacingCrossing)
        .filter(|run| run.steered)
        .collect();
    assert!(!runs.is_empty());
    for run in runs {
        assert_eq!(
            run.counts.collisions_stopped, 0,
            "{}: walked into: {:?}",
            run.name, run.collision_log
        );
    }
}
