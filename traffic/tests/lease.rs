//! Direction leases: robots never meet head-on in a one-lane corridor,
//! robots going one way follow each other in, a robot waiting at the far
//! end gets its turn, and a bay holds one robot at a time.

use flotilla_traffic::{Cell, Graph, Robot, Traffic};

/// Two 4 m × 4 m halls joined by a corridor one cell wide and 6 m long
/// (y ∈ [1, 2]).
fn halls() -> Graph {
    Graph::build([0.0, 0.0], [14.0, 4.0], 1.0, |p| {
        p[0] < 4.0 || p[0] > 10.0 || (1.0..2.0).contains(&p[1])
    })
}

fn in_corridor(p: [f32; 2]) -> bool {
    (4.0..10.0).contains(&p[0])
}

fn robot(rank: u32, pos: [f32; 2], goal: [f32; 2]) -> Robot {
    Robot {
        rank,
        pos,
        goal: Some(goal),
        priority: 1.0e4,
        movable: true,
    }
}

/// Steps `robots` to their advice until all arrive (at most `steps`),
/// calling `each` after every step; returns the steps taken.
fn run(
    t: &mut Traffic,
    robots: &mut [Robot],
    steps: usize,
    mut each: impl FnMut(&[Robot], &[flotilla_traffic::Advice]),
) -> Option<usize> {
    for s in 0..steps {
        let advice: Vec<_> = t
            .step(robots, &[])
            .into_iter()
            .map(|a| a.expect("on the graph"))
            .collect();
        let mut all = true;
        for (r, a) in robots.iter_mut().zip(&advice) {
            r.pos = a.to;
            if a.arrived && a.next == a.at {
                r.priority = 0.0;
            } else {
                all = false;
                r.priority += 1.0;
            }
        }
        each(robots, &advice);
        if all {
            return Some(s + 1);
        }
    }
    None
}

#[test]
fn the_corridor_is_found_with_its_mouths() {
    let g = halls();
    let t = Traffic::new(g.clone());
    let segs = t.segments().list();
    assert_eq!(segs.len(), 1, "{segs:?}");
    let s = &segs[0];
    assert_eq!(s.cells.len(), 6);
    assert!(!s.is_bay());
    let mouths: Vec<[f32; 2]> = s.mouths.iter().map(|m| g.center(m.unwrap())).collect();
    assert!(
        mouths.contains(&[3.5, 1.5]) && mouths.contains(&[10.5, 1.5]),
        "{mouths:?}"
    );
    // An open floor and a one-cell notch have none; a bulge robots can
    // go round is no corridor.
    let open = Graph::build([0.0, 0.0], [6.0, 5.0], 1.0, |_| true);
    assert!(Traffic::new(open).segments().list().is_empty());
    let bulge = Graph::build([0.0, 0.0], [6.0, 3.0], 1.0, |p| {
        !((1.0..5.0).contains(&p[0]) && (1.0..2.0).contains(&p[1]))
    });
    assert!(
        Traffic::new(bulge).segments().list().is_empty(),
        "a ring two cells round is a corridor"
    );
}

#[test]
fn robots_never_meet_head_on_in_a_corridor() {
    let mut t = Traffic::new(halls());
    let mut robots = vec![
        robot(0, [1.5, 1.5], [12.5, 1.5]),
        robot(1, [12.5, 1.5], [1.5, 1.5]),
    ];
    let mut leased_out = false;
    let steps = run(&mut t, &mut robots, 200, |rs, advice| {
        leased_out |= advice.iter().any(|a| a.leased_out);
        assert!(
            !(in_corridor(rs[0].pos) && in_corridor(rs[1].pos)),
            "both in the corridor: {rs:?}"
        );
    });
    assert!(steps.is_some(), "not both arrived: {robots:?}");
    assert!(
        leased_out,
        "nobody waited for a lease: the test shows nothing"
    );
}

#[test]
fn robots_going_one_way_follow_each_other_in() {
    let mut t = Traffic::new(halls());
    let mut robots = vec![
        robot(0, [3.5, 1.5], [12.5, 1.5]),
        robot(1, [2.5, 1.5], [12.5, 2.5]),
        robot(2, [1.5, 1.5], [11.5, 1.5]),
    ];
    let mut most_inside = 0;
    let steps = run(&mut t, &mut robots, 200, |rs, _| {
        most_inside = most_inside.max(rs.iter().filter(|r| in_corridor(r.pos)).count());
    });
    assert!(steps.is_some(), "not all arrived: {robots:?}");
    assert!(
        most_inside >= 3,
        "at most {most_inside} in the corridor at once: no convoy"
    );
}

#[test]
fn a_robot_at_the_far_end_gets_its_turn_against_a_stream() {
    // A stream of robots going east, two in the corridor already, one
    // robot waiting to go west with a higher priority (it has waited
    // longer).
    let mut t = Traffic::new(halls());
    let starts = [
        [5.5, 1.5],
        [4.5, 1.5],
        [3.5, 1.5],
        [2.5, 1.5],
        [2.5, 0.5],
        [2.5, 2.5],
    ];
    let mut robots: Vec<Robot> = starts
        .iter()
        .enumerate()
        .map(|(k, &p)| {
            let k = k as u32;
            robot(k, p, [13.5 - (k % 3) as f32, 0.5 + (k / 3) as f32 * 3.0])
        })
        .collect();
    let mut west = robot(6, [11.5, 3.5], [0.5, 3.5]);
    west.priority = 2.0e4;
    robots.push(west);
    // Steps at which each robot first entered the corridor.
    let mut entered: Vec<Option<usize>> = vec![None; robots.len()];
    let mut step = 0;
    let steps = run(&mut t, &mut robots, 400, |rs, _| {
        step += 1;
        for (k, r) in rs.iter().enumerate() {
            if entered[k].is_none() && in_corridor(r.pos) {
                entered[k] = Some(step);
            }
        }
        let east = rs[..6].iter().any(|r| in_corridor(r.pos));
        assert!(!(east && in_corridor(rs[6].pos)), "met head-on: {rs:?}");
    });
    assert!(steps.is_some(), "not all arrived: {robots:?}");
    let west = entered[6].expect("the west-bound robot went through");
    let after: Vec<usize> = (0..6)
        .filter(|k| entered[*k].is_some_and(|s| s > west))
        .collect();
    assert!(
        !after.is_empty(),
        "the west-bound robot went in after the whole stream ({entered:?}): it waited for every follower"
    );
}

#[test]
fn a_bay_holds_one_robot_at_a_time() {
    // A hall with a bay 1 cell wide and 4 deep off its east side.
    let g = Graph::build([0.0, 0.0], [8.0, 4.0], 1.0, |p| {
        p[0] < 4.0 || (1.0..2.0).contains(&p[1])
    });
    let mut t = Traffic::new(g.clone());
    let segs = t.segments().list().to_vec();
    assert_eq!(segs.len(), 1);
    assert!(segs[0].is_bay());
    let bay: Vec<Cell> = segs[0].cells.clone();
    let mut robots = vec![
        robot(0, [1.5, 1.5], [7.5, 1.5]),
        robot(1, [1.5, 2.5], [6.5, 1.5]),
    ];
    // Robot 0 goes to the back of the bay; robot 1 wants in too: it waits
    // at the mouth until robot 0 is in and (once it heads out) gone.
    let mut together = 0;
    for _ in 0..40 {
        let advice = t.step(&robots, &[]);
        for (r, a) in robots.iter_mut().zip(&advice) {
            let a = a.expect("on the graph");
            r.pos = a.to;
            r.priority = if a.arrived { 0.0 } else { r.priority + 1.0 };
        }
        let inside = robots
            .iter()
            .filter(|r| g.cell_at(r.pos).is_some_and(|c| bay.contains(&c)))
            .filter(|r| r.priority > 0.0)
            .count();
        if inside > 1 {
            together += 1;
        }
    }
    assert_eq!(together, 0, "two robots on their way in the bay at once");
    assert_eq!(robots[0].pos, [7.5, 1.5], "robot 0 never got to the back");
}

/// A 10 × 4 m hall (y < 4) and, behind a wall with a one-cell doorway at
/// x ∈ [4, 5], a 6 × 3 m room (x ∈ [2, 8], y ∈ [5, 8]): 18 cells, room
/// for 6 robots at once.
fn hall_and_room() -> Graph {
    Graph::build([0.0, 0.0], [10.0, 8.0], 1.0, |p| {
        p[1] < 4.0
            || ((4.0..5.0).contains(&p[0]) && p[1] < 5.0)
            || ((2.0..8.0).contains(&p[0]) && p[1] >= 5.0)
    })
}

/// Ten robots in the hall each go to a cell of the room, work there 20
/// steps (not to be pushed) and come back out. The room admits robots on
/// their way or at work only up to its capacity: the others wait in the
/// hall (without the admission all ten are in at once and the last ones
/// in block those that want out), and every robot gets in and out.
#[test]
fn a_room_behind_a_doorway_admits_robots_up_to_its_capacity() {
    let g = hall_and_room();
    let mut t = Traffic::new(g.clone());
    let rooms = t.segments().rooms().to_vec();
    assert_eq!(rooms.len(), 1, "{rooms:?}");
    let room = &rooms[0];
    assert_eq!(room.cells.len(), 18);
    assert_eq!(room.capacity, 6);
    let inside = |p: [f32; 2]| p[1] >= 4.0;
    let room_goals: Vec<[f32; 2]> = (0..10)
        .map(|k| [2.5 + (k % 6) as f32, 5.5 + (k / 6) as f32 * 2.0])
        .collect();
    let hall: Vec<[f32; 2]> = (0..10).map(|k| [0.5 + k as f32, 0.5]).collect();
    let mut robots: Vec<Robot> = (0..10)
        .map(|k| robot(k as u32, [0.5 + k as f32, 2.5], room_goals[k]))
        .collect();
    // Per robot: 0 on its way in, 1..=20 at work, 21 on its way out, 22 out.
    let mut phase = [0u32; 10];
    let mut most = 0;
    for _ in 0..2000 {
        let advice: Vec<_> = t
            .step(&robots, &[])
            .into_iter()
            .map(|a| a.expect("on the graph"))
            .collect();
        for (k, (r, a)) in robots.iter_mut().zip(&advice).enumerate() {
            r.pos = a.to;
            let on_goal = r.goal.is_some_and(|gl| g.cell_at(gl) == Some(a.next));
            match phase[k] {
                0 if on_goal => {
                    phase[k] = 1;
                    r.movable = false;
                }
                1..=19 => phase[k] += 1,
                20 => {
                    phase[k] = 21;
                    r.movable = true;
                    r.goal = Some(hall[k]);
                    r.priority = 1.0e4;
                }
                21 if on_goal => {
                    phase[k] = 22;
                    r.priority = 0.0;
                }
                _ => r.priority += 1.0,
            }
        }
        let busy = robots
            .iter()
            .zip(&phase)
            .filter(|(r, p)| inside(r.pos) && **p < 22 && (**p > 0 || !on_cell(&g, r)))
            .count();
        most = most.max(busy);
        if phase.iter().all(|p| *p == 22) {
            break;
        }
    }
    assert!(
        phase.iter().all(|p| *p == 22),
        "not all in and out: {phase:?}\n{}",
        t.render(&robots)
    );
    assert!(
        most <= room.capacity,
        "{most} robots on their way or at work in a room for {}",
        room.capacity
    );
}

/// Whether `r` stands on its goal's cell.
fn on_cell(g: &Graph, r: &Robot) -> bool {
    r.goal.and_then(|p| g.cell_at(p)) == g.cell_at(r.pos)
}
