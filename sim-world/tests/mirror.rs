//! The agent's mirror against the shared world it mirrors: the same
//! shapes, the bounds as walls, a snapshot moving the robots.

use flotilla_protocol::scenario::Scenario;
use sim_world::World;
use world_mirror::{Mirror, Part, SweepSet};

fn tiny() -> Scenario {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/tiny.json"))
        .unwrap();
    Scenario::from_json(&text).unwrap()
}

#[test]
fn a_sweep_toward_the_bound_hits_it_and_away_does_not() {
    let sc = tiny();
    let m = Mirror::new(&sc);
    let b = &sc.bounds;
    let r = sc.robots[0].radius;
    let from = [b.max[0] - r - 0.5, (b.min[1] + b.max[1]) / 2.0];
    let hit = m
        .sweep(
            &sc.robots[0].id,
            from,
            [1.0, 0.0],
            2.0,
            0.0,
            SweepSet::Fixed,
        )
        .expect("the east side is closed");
    assert!(hit.distance <= 0.5 + 1e-3, "{hit:?}");
    assert!(matches!(hit.part, Part::Bound | Part::Wall(_)), "{hit:?}");
    assert!(m
        .sweep(
            &sc.robots[0].id,
            from,
            [-1.0, 0.0],
            0.3,
            0.0,
            SweepSet::Fixed
        )
        .is_none());
}

#[test]
fn the_mirror_follows_the_world() {
    let sc = tiny();
    let world = World::new(sc.clone());
    let mut m = Mirror::new(&sc);
    let a = sc.robots[0].id.clone();
    let b = sc.robots[1].id.clone();
    // Put robot b 1 m in front of robot a (in the snapshot).
    let mut state = world.state();
    let pa = state.robot(&a).unwrap().pose;
    let pb = state.robots.iter_mut().find(|r| r.id == b).unwrap();
    pb.pose.x = pa.x + 1.0;
    pb.pose.y = pa.y;
    m.update(&state);
    assert_eq!(m.world_step(), Some(state.step));
    let hit = m
        .sweep(
            &a,
            [pa.x, pa.y],
            [1.0, 0.0],
            2.0,
            0.0,
            SweepSet::FixedAndRobots,
        )
        .expect("robot b is in the way");
    assert_eq!(hit.part, Part::Robot(b.clone()));
    let gap = 1.0 - sc.robots[0].radius - sc.robots[1].radius;
    assert!((hit.distance - gap).abs() < 0.02, "{hit:?} vs {gap}");
    assert!(
        m.sweep(&a, [pa.x, pa.y], [1.0, 0.0], 2.0, 0.0, SweepSet::Fixed)
            .is_none_or(|h| h.part != Part::Robot(b.clone())),
        "robots are left out of a fixed-only sweep"
    );
}
