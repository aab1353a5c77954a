//! The committed learned policy (`models/vla-v3`) in closed loop on the
//! fleet simulation, one held-out case per covered step, in the warehouse:
//! the world's record says the step was done, the policy drove (not just
//! the expert beside it), nobody was hit.

use crate::common;
use fleet_sim::eval::{self, HELD_OUT_SEED_BASE};
use flotilla_agent::vla::VlaSetup;
use flotilla_protocol::alloc::Action;
use std::sync::Arc;
use std::time::Duration;

fn setup() -> Arc<VlaSetup> {
    let side = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/vla-v3.json");
    Arc::new(VlaSetup::new(
        flotilla_policy::model::Policy::load(&side).expect("the committed model loads"),
    ))
}

fn closed_loop(step: Action, seed: u64) {
    let cfg = common::config(seed, None);
    let case = eval::case(&cfg.scenario, step, seed).expect("a case");
    let o = eval::run(cfg, &case, Some(setup()), Duration::from_secs(120)).expect("runs");
    assert!(o.success, "{:?}: {} ({:?})", case.text, o.mission, o);
    assert_eq!(o.collisions, 0);
    assert!(
        o.policy_ticks > 50,
        "the policy drove only {} ticks",
        o.policy_ticks
    );
    assert_eq!(o.fallbacks, 0, "fell back: {o:?}");
    if step != Action::Navigate {
        // The part no waypoint guides: the object found in the camera.
        assert!(
            o.approach_ticks > 5,
            "the policy drove only {} ticks of the final approach",
            o.approach_ticks
        );
    }
    if step == Action::PickUp {
        assert!(o.policy_closes > 0, "the policy never closed the gripper");
    }
}

#[test]
fn the_policy_drives_a_held_out_navigate_step_to_its_goal() {
    closed_loop(Action::Navigate, HELD_OUT_SEED_BASE + 7);
}

#[test]
fn the_policy_picks_up_the_named_object_in_a_held_out_case() {
    // A case of the evaluation (docs/policy-eval.json) whose final
    // approach is long (most end in one tick: the stand-off point is in
    // reach, and the policy only has to close the gripper).
    closed_loop(Action::PickUp, HELD_OUT_SEED_BASE + 100_030);
}

#[test]
fn the_policy_finds_the_named_object_in_a_held_out_case() {
    // As for the pick-up: a case where the policy turns to face the object.
    closed_loop(Action::LookFor, HELD_OUT_SEED_BASE + 100_009);
}

#[test]
fn a_policy_held_back_by_a_pacing_person_is_not_taken_for_stalled() {
    // Evaluation case 1 100 013 in a randomised world: the robot is sent
    // down the rack-b/rack-c aisle while human-1 paces it, and the gate
    // holds it back. Counted as the policy's stall, it fell back to the
    // expert (and arrived too late); held near a person, it is not.
    let seed = HELD_OUT_SEED_BASE + 100_013;
    let mut cfg = common::config(seed, None);
    cfg.randomise(&fleet_sim::randomise::Randomise::default());
    let case = eval::case(&cfg.scenario, Action::Navigate, seed).expect("a case");
    assert_eq!(case.text, "Go to the shelf-c", "the pinned case moved");
    let o = eval::run(cfg, &case, Some(setup()), Duration::from_secs(120)).expect("runs");
    assert_eq!(o.collisions, 0);
    assert_eq!(o.fallbacks, 0, "fell back: {o:?}");
    assert!(o.success, "{:?}: {} ({:?})", case.text, o.mission, o);
}
