//! PIBT's guarantee, checked: on graphs where every edge lies on a cycle,
//! with priorities that grow while a robot is away from its goal, every
//! robot reaches its goal; no step ever puts two robots on one cell or
//! swaps two of them. And the joint search gets robots out of a dead end
//! PIBT alone cannot clear.

use flotilla_traffic::{pibt, Cell, Distances, Graph, Robot, Traffic};
use proptest::prelude::*;

/// A `w` × `h` lattice of 1 m cells with isolated one-cell pillars (every
/// edge stays on a cycle).
fn pillared(w: usize, h: usize, pillars: &[(usize, usize)]) -> Graph {
    let blocked: Vec<(usize, usize)> = pillars
        .iter()
        .map(|&(x, y)| {
            (
                1 + 2 * (x % ((w - 1) / 2).max(1)),
                1 + 2 * (y % ((h - 1) / 2).max(1)),
            )
        })
        .filter(|&(x, y)| x + 1 < w && y + 1 < h)
        .collect();
    Graph::build([0.0, 0.0], [w as f32, h as f32], 1.0, move |p| {
        !blocked.contains(&(p[0] as usize, p[1] as usize))
    })
}

/// The property tests' seed: `PROPTEST_RNG_SEED`, else a fixed one.
fn seed() -> proptest::test_runner::RngSeed {
    std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(proptest::test_runner::RngSeed::Fixed(0x007A_FF1C))
}

/// A pillared lattice and seeded distinct starts and goals for a `share`
/// of its free cells (2 to `max` robots).
fn instance(
    w: usize,
    h: usize,
    pillars: &[(usize, usize)],
    seed: u64,
    share: f64,
    max: usize,
) -> (Graph, Vec<Cell>, Vec<Cell>) {
    let g = pillared(w, h, pillars);
    let free: Vec<Cell> = (0..g.len() as Cell).filter(|c| g.is_free(*c)).collect();
    let n = ((free.len() as f64 * share) as usize).clamp(2, max);
    let mut x = seed | 1;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let mut pick = |taken: &mut Vec<Cell>| loop {
        let c = free[(rnd() % free.len() as u64) as usize];
        if !taken.contains(&c) {
            taken.push(c);
            return c;
        }
    };
    let mut used = Vec::new();
    let starts: Vec<Cell> = (0..n).map(|_| pick(&mut used)).collect();
    let mut used = Vec::new();
    let goals: Vec<Cell> = (0..n).map(|_| pick(&mut used)).collect();
    (g, starts, goals)
}

fn check_step(prev: &[Cell], next: &[Cell], g: &Graph) {
    for a in 0..next.len() {
        assert!(
            next[a] == prev[a] || g.neighbors(prev[a]).contains(&next[a]),
            "a jump"
        );
        for b in a + 1..next.len() {
            assert_ne!(next[a], next[b], "two robots on one cell");
            assert!(!(next[a] == prev[b] && next[b] == prev[a]), "a swap");
        }
    }
}

proptest! {
    // Fixed seeds: CI sees the same cases every run (set PROPTEST_RNG_SEED
    // to another number to explore).
    #![proptest_config(ProptestConfig { cases: 48, rng_seed: seed(), ..ProptestConfig::default() })]

    #[test]
    fn every_robot_reaches_its_goal(
        w in 5usize..12, h in 5usize..10,
        pillars in proptest::collection::vec((0usize..10, 0usize..10), 0..6),
        seed in any::<u64>(), share in 0.2f64..0.6,
    ) {
        let (g, mut at, goals) = instance(w, h, &pillars, seed, share, 40);
        let n = at.len();
        let mut reached = vec![false; n];
        let mut prio = vec![0.0f64; n];
        let mut cache = Distances::new();
        for _ in 0..2000 {
            for i in 0..n {
                if at[i] == goals[i] { reached[i] = true; prio[i] = 0.0 } else { prio[i] += 1.0 }
            }
            if reached.iter().all(|r| *r) { break; }
            let movers: Vec<pibt::Mover> = (0..n).map(|i| pibt::Mover {
                rank: i as u32, at: at[i], goal: goals[i], priority: prio[i], movable: true,
            }).collect();
            let next = pibt::step(&g, &mut cache, &movers, &[]);
            check_step(&at, &next, &g);
            at = next;
        }
        let missing: Vec<usize> = (0..n).filter(|i| !reached[*i]).collect();
        prop_assert!(missing.is_empty(), "{} robots never reached their goals: {:?}", missing.len(), missing);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, rng_seed: seed(), ..ProptestConfig::default() })]

    /// The planner the agents run (no following into a cell being left,
    /// the joint search when stalled) still gets every robot to its goal.
    #[test]
    fn every_robot_reaches_its_goal_without_following(
        w in 5usize..10, h in 5usize..9,
        pillars in proptest::collection::vec((0usize..10, 0usize..10), 0..4),
        seed in any::<u64>(), share in 0.1f64..0.35,
    ) {
        let (g, starts, goals) = instance(w, h, &pillars, seed, share, 20);
        let n = starts.len();
        let mut robots: Vec<Robot> = (0..n).map(|i| Robot {
            rank: i as u32, pos: g.center(starts[i]), goal: Some(g.center(goals[i])), priority: 0.0, movable: true,
        }).collect();
        let mut t = Traffic::new(g.clone()).with_footprint(0.0);
        let mut reached = vec![false; n];
        for _ in 0..3000 {
            if reached.iter().all(|r| *r) { break; }
            let before: Vec<Cell> = robots.iter().map(|r| g.cell_at(r.pos).unwrap()).collect();
            let advice = t.step(&robots, &[]);
            let after: Vec<Cell> = advice.iter().map(|a| a.unwrap().next).collect();
            check_step(&before, &after, &g);
            for k in 0..n {
                for j in 0..n {
                    prop_assert!(j == k || after[k] == before[k] || after[k] != before[j], "followed into a cell being left");
                }
            }
            for (i, (r, a)) in robots.iter_mut().zip(&advice).enumerate() {
                let a = a.unwrap();
                if a.arrived { reached[i] = true; r.priority = 0.0 } else { r.priority += 1.0 }
                r.pos = a.to;
            }
        }
        let missing: Vec<usize> = (0..n).filter(|i| !reached[*i]).collect();
        prop_assert!(missing.is_empty(), "{} robots never reached their goals: {:?}", missing.len(), missing);
    }
}

#[test]
fn a_dead_end_pibt_shuttles_in_is_cleared_by_the_joint_search() {
    // A corridor of four cells ending in a wall, a side bay above the
    // third. Robot 0 wants the last cell; robot 1 is parked on the third.
    // PIBT pushes robot 1 into the dead end and the two shuttle for ever;
    // the joint search sends robot 1 into the bay instead.
    let g = Graph::build([0.0, 0.0], [4.0, 2.0], 1.0, |p| {
        p[1] < 1.0 || (2.0..3.0).contains(&p[0])
    });
    let mut t = Traffic::new(g);
    let mut robots = vec![
        Robot {
            rank: 0,
            pos: [1.5, 0.5],
            goal: Some([3.5, 0.5]),
            priority: 10.0,
            movable: true,
        },
        Robot {
            rank: 1,
            pos: [2.5, 0.5],
            goal: Some([2.5, 0.5]),
            priority: 0.0,
            movable: true,
        },
    ];
    let (mut reached, mut searched) = (false, false);
    for _ in 0..60 {
        let advice = t.step(&robots, &[]);
        for (r, a) in robots.iter_mut().zip(&advice) {
            let a = a.expect("on the graph");
            searched |= a.searched;
            r.priority = if a.arrived { 0.0 } else { r.priority + 1.0 };
            r.pos = a.to;
        }
        assert_ne!(robots[0].pos, robots[1].pos);
        if robots[0].pos == [3.5, 0.5] {
            reached = true;
            break;
        }
    }
    assert!(reached, "robot 0 never reached the end: {robots:?}");
    assert!(
        searched,
        "PIBT alone did it: the test no longer shows the search"
    );
}

#[test]
fn a_robot_never_enters_a_persons_predicted_cells() {
    let g = Graph::build([0.0, 0.0], [8.0, 5.0], 1.0, |_| true);
    let mut t = Traffic::new(g);
    let person = flotilla_traffic::Person {
        pos: [4.5, 2.5],
        vel: [0.0, 0.0],
        radius: 0.25,
    };
    let held = t.person_cells(&[person]);
    assert!(!held.is_empty());
    let mut r = vec![Robot {
        rank: 0,
        pos: [0.5, 2.5],
        goal: Some([7.5, 2.5]),
        priority: 1.0,
        movable: true,
    }];
    let mut reached = false;
    for _ in 0..40 {
        let a = t.step(&r, &[person])[0].expect("on the graph");
        assert!(
            !held.contains(&a.next) || a.next == a.at,
            "entered a person's cell"
        );
        r[0].pos = a.to;
        if r[0].pos == [7.5, 2.5] {
            reached = true;
            break;
        }
    }
    assert!(reached, "the robot did not go round the person");
}

/// A person walking across a robot's way, just past it: the robot does not
/// set off into the cells behind them (the way they come back if they turn
/// round, as a person pacing a cross-aisle does at its wall), and goes once
/// they are far enough on. A robot already standing behind them is not
/// pushed out. Fails without `Traffic::turn_cells`: the robot crossed
/// right behind the person.
#[test]
fn a_robot_does_not_cross_just_behind_a_walking_person() {
    let g = Graph::build([0.0, 0.0], [9.0, 9.0], 1.0, |_| true);
    let mut t = Traffic::new(g);
    // The person walks north up column 4 at 0.8 m/s, 1.0 m past row 4.
    let person = flotilla_traffic::Person {
        pos: [4.5, 5.5],
        vel: [0.0, 0.8],
        radius: 0.25,
    };
    let behind = t.turn_cells(&[person]);
    let crossing = t.graph().cell_at([4.5, 4.5]).expect("on the graph");
    assert!(behind.contains(&crossing), "the crossing is behind them");
    assert!(!t
        .person_cells(&[person])
        .contains(&t.graph().cell_at([4.5, 3.5]).expect("cell")));
    let r = vec![Robot {
        rank: 0,
        pos: [2.5, 4.5],
        goal: Some([8.5, 4.5]),
        priority: 1.0,
        movable: true,
    }];
    let a = t.step(&r, &[person])[0].expect("on the graph");
    assert!(
        !behind.contains(&a.next),
        "set off into the person's way back: {:?}",
        t.graph().center(a.next)
    );
    // A robot already on the crossing keeps its cell or moves on.
    let on = vec![Robot {
        rank: 0,
        pos: [4.5, 4.5],
        goal: Some([8.5, 4.5]),
        priority: 1.0,
        movable: true,
    }];
    let a = t.step(&on, &[person])[0].expect("on the graph");
    assert!(
        a.next == a.at || t.graph().center(a.next)[0] > 4.5,
        "pushed back: {a:?}"
    );
    // Far on (3 m past), the way behind them is open again.
    let gone = flotilla_traffic::Person {
        pos: [4.5, 8.4],
        ..person
    };
    assert!(!t.turn_cells(&[gone]).contains(&crossing));
}

/// A robot in a two-lane aisle meeting a person who walks the aisle toward
/// it, and who stops (as an attentive person does) while the robot is in
/// their way: the robot backs out of the person's cells for a moment, then
/// holds its cell instead of backing out ahead of them the length of the
/// aisle (the soak, seed 5: a robot herded up and down an aisle for 17
/// minutes by a person pacing it). Once the person has gone by, it goes on.
#[test]
fn a_robot_met_head_on_by_a_person_in_an_aisle_holds_its_ground() {
    // Racks on rows 2 and 5 from x 3 to 17: a two-lane aisle on rows 3–4,
    // with a way round by the aisles on rows 0–1 and 6.
    let g = Graph::build([0.0, 0.0], [20.0, 7.0], 1.0, |p| {
        let (x, y) = (p[0], p[1] as usize);
        !((3.0..17.0).contains(&x) && (y == 2 || y == 5))
    });
    let mut t = Traffic::new(g);
    let goal = [18.5, 3.5];
    let mut r = vec![Robot {
        rank: 0,
        pos: [8.5, 3.5],
        goal: Some(goal),
        priority: 1.0,
        movable: true,
    }];
    let mut person = flotilla_traffic::Person {
        pos: [15.0, 4.0],
        vel: [-1.0, 0.0],
        radius: 0.25,
    };
    let mut least_x = f32::MAX;
    let mut reached = false;
    let mut waited = 0;
    for _ in 0..200 {
        let a = t.step(&r, &[person])[0].expect("on the graph");
        r[0].pos = a.to;
        least_x = least_x.min(r[0].pos[0]);
        if r[0].pos == goal {
            reached = true;
            break;
        }
        // The person walks west at 1 m/s (0.5 m a step) to x 1, stopping
        // while the robot is less than 1.2 m ahead in their lane; after 3
        // steps stopped they step aside (to the far edge of the aisle) and
        // walk on past it.
        let ahead = person.pos[0] - r[0].pos[0];
        let blocked = ahead > 0.0 && ahead < 1.2 && (person.pos[1] - r[0].pos[1]).abs() < 0.8;
        if person.pos[0] <= 1.0 {
            person.vel = [0.0, 0.0];
        } else if blocked {
            person.vel = [0.0, 0.0];
            waited += 1;
            if waited >= 3 {
                person.pos[1] = 4.6;
            }
        } else {
            person.vel = [-1.0, 0.0];
            person.pos[0] -= 0.5;
        }
    }
    assert!(
        least_x >= 5.5,
        "backed out ahead of the person to x {least_x}"
    );
    assert!(reached, "never got past the person: {:?}", r[0].pos);
}
