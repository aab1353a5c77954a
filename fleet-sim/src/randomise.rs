//! Seeded randomisation of a scenario for demonstrations and evaluation
//! (issue 12, §2): robots start anywhere free and facing any way, objects
//! lie a little off their scenario positions, and distractor objects of
//! colours no object of their kind has lie among them.
//!
//! Plain logic over a [`Scenario`]: every draw comes from the seed, so a
//! randomised run replays from its seed like any other. Every placement is
//! checked against the scenario's own free space
//! ([`flotilla_world_mirror::grid::Grid`], the grid the agents plan on):
//! a robot's start must be clear and connected to the original starts
//! with the doors as they are; an object must be clear of structures and
//! other objects and keep a free, reachable spot within a gripper's reach.
//! A draw that finds no such place keeps the scenario's own.

use crate::rng::SplitMix64;
use flotilla_protocol::ids::ObjectId;
use flotilla_protocol::scenario::{ObjectSpec, Scenario};
use std::collections::BTreeSet;
use std::f32::consts::PI;
use world_mirror::grid::{approach_ring, Grid, Reach};

/// What to randomise, and by how much.
#[derive(Debug, Clone, PartialEq)]
pub struct Randomise {
    /// Robots start at a free spot drawn over the whole workspace.
    pub start_poses: bool,
    /// Floor objects move by up to this much along x and y (m); objects on
    /// a surface by half of it, staying on the surface.
    pub jitter_m: f32,
    /// Distractor objects added, up to this many.
    pub distractors: usize,
}

impl Default for Randomise {
    fn default() -> Self {
        Randomise {
            start_poses: true,
            jitter_m: 0.3,
            distractors: 4,
        }
    }
}

/// Colours a distractor may take (the camera's palette,
/// `flotilla_world_mirror::camera::colour_of`).
const PALETTE: [&str; 10] = [
    "red", "blue", "green", "white", "black", "yellow", "orange", "brown", "grey", "purple",
];

/// Clearance kept beyond a robot's radius at its start (m).
const START_CLEARANCE: f32 = 0.35;
/// Least distance between two robots' starts, centre to centre (m).
const START_SPACING: f32 = 1.2;
/// Least gap between two objects' footprints (m).
const OBJECT_GAP: f32 = 0.25;
/// Least distance from a distractor to a location's pose, where robots
/// stand (m).
const LOCATION_GAP: f32 = 0.8;
/// Least distance from a distractor to a person's path (m).
const PATH_GAP: f32 = 0.7;
/// Least distance from a distractor to a door's centre (m).
const DOOR_GAP: f32 = 1.5;
/// Tries per draw before the scenario's own placement is kept.
const TRIES: usize = 200;

/// How the randomisation went (for the run's progress line).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Drawn {
    pub robots_moved: usize,
    pub objects_moved: usize,
    pub distractors: Vec<ObjectId>,
}

/// Half the diagonal of an object's footprint.
fn half_diag(o: &ObjectSpec) -> f32 {
    0.5 * (o.size[0].hypot(o.size[1]))
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The distance from `p` to the nearest person's path.
fn to_paths(s: &Scenario, p: [f32; 2]) -> f32 {
    let mut best = f32::INFINITY;
    for h in &s.humans {
        let n = h.waypoints.len();
        for i in 0..n {
            let a = h.waypoints[i];
            let b = if h.repeat || i + 1 < n {
                h.waypoints[(i + 1) % n]
            } else {
                a
            };
            best = best.min(crate::fleet::segment_distance(p, a, b));
        }
    }
    best
}

/// The obstacle whose top an object at `p` on `surface` rests on, as
/// `(centre, half extents along its axes, yaw)`.
fn support(s: &Scenario, p: [f32; 2], surface: f32) -> Option<([f32; 2], [f32; 2], f32)> {
    s.obstacles
        .iter()
        .filter(|o| (o.height - surface).abs() < 0.05)
        .map(|o| (o.center, [o.size[0] / 2.0, o.size[1] / 2.0], o.yaw))
        .find(|(c, half, yaw)| {
            let l = local(p, *c, *yaw);
            l[0].abs() <= half[0] && l[1].abs() <= half[1]
        })
}

/// `p` in the frame of a box at `c` turned by `yaw`.
fn local(p: [f32; 2], c: [f32; 2], yaw: f32) -> [f32; 2] {
    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
    let (sn, cs) = yaw.sin_cos();
    [cs * dx + sn * dy, -sn * dx + cs * dy]
}

/// The free-space checks one randomisation draws against.
struct Space<'a> {
    s: &'a Scenario,
    /// A robot's centre may be here (the agents' own grid).
    robot: Grid,
    /// Where robots can get to from the scenario's starts.
    reach: Reach,
    /// A robot's centre may be here with a start's extra clearance.
    start: Grid,
    /// Stand-off from an object's centre at which a robot can grasp it.
    grasp_r: f32,
}

impl<'a> Space<'a> {
    fn new(s: &'a Scenario) -> Space<'a> {
        let radius = s.robots.iter().map(|r| r.radius).fold(0.3f32, f32::max);
        let reach_m = s
            .robots
            .iter()
            .map(|r| r.reach)
            .fold(f32::INFINITY, f32::min);
        let reach_m = if reach_m.is_finite() { reach_m } else { 0.5 };
        let closed: Vec<&str> = s
            .doors
            .iter()
            .filter(|d| !d.open)
            .map(|d| d.id.as_str())
            .collect();
        let robot = Grid::new(s, radius, &closed);
        let starts: Vec<[f32; 2]> = s.robots.iter().map(|r| [r.pose[0], r.pose[1]]).collect();
        let reach = robot.reach_from(&starts);
        let start = Grid::new(s, radius + START_CLEARANCE, &closed);
        Space {
            s,
            robot,
            reach,
            start,
            grasp_r: radius + 0.5 * reach_m,
        }
    }

    fn inside(&self, p: [f32; 2], margin: f32) -> bool {
        let b = &self.s.bounds;
        p[0] >= b.min[0] + margin
            && p[0] <= b.max[0] - margin
            && p[1] >= b.min[1] + margin
            && p[1] <= b.max[1] - margin
    }

    /// A robot can stand somewhere within grasping distance of `p`.
    fn graspable_at(&self, p: [f32; 2]) -> bool {
        approach_ring(p, self.grasp_r)
            .any(|q| self.robot.is_free(q) && self.robot.reaches(&self.reach, q))
    }

    /// An object of half diagonal `r` on the floor at `p` is clear of
    /// every structure (walls, shelves, doors, keep-out zones): no
    /// structure lies within a robot's inflation of `p`, which is more
    /// than `r` for every graspable object.
    fn floor_clear(&self, p: [f32; 2], r: f32) -> bool {
        self.inside(p, r + 0.1) && self.robot.is_free(p)
    }

    /// A structure lies within about a metre of `p`: clutter lies against
    /// shelves, tables and walls, not in the middle of an aisle.
    fn against_structure(&self, p: [f32; 2]) -> bool {
        (0..8).any(|k| {
            let a = k as f32 * PI / 4.0;
            !self
                .start
                .is_free([p[0] + 0.45 * a.cos(), p[1] + 0.45 * a.sin()])
        })
    }

    /// Distance from `p` to the nearest door.
    fn to_doors(&self, p: [f32; 2]) -> f32 {
        self.s
            .doors
            .iter()
            .map(|d| dist(d.center, p))
            .fold(f32::INFINITY, f32::min)
    }
}

/// A new scenario drawn from `s` with `seed`, and what was changed.
pub fn randomise(s: &Scenario, how: &Randomise, seed: u64) -> (Scenario, Drawn) {
    let mut rng = SplitMix64::new(seed ^ 0x5EED_0F0B_1EC7);
    let space = Space::new(s);
    let mut out = s.clone();
    let mut drawn = Drawn::default();

    if how.start_poses {
        let mut taken: Vec<[f32; 2]> = Vec::new();
        for r in out.robots.iter_mut() {
            let b = &s.bounds;
            let found = (0..TRIES).find_map(|_| {
                let p = [rng.range(b.min[0], b.max[0]), rng.range(b.min[1], b.max[1])];
                let ok = space.start.is_free(p)
                    && space.robot.reaches(&space.reach, p)
                    && taken.iter().all(|q| dist(*q, p) >= START_SPACING)
                    && s.objects
                        .iter()
                        .all(|o| dist(o.position, p) >= r.radius + half_diag(o) + 0.3)
                    && s.locations
                        .iter()
                        .all(|l| dist([l.pose[0], l.pose[1]], p) >= LOCATION_GAP)
                    && to_paths(s, p) >= r.radius + 0.5;
                ok.then_some(p)
            });
            if let Some(p) = found {
                r.pose = [p[0], p[1], rng.range(-PI, PI)];
                taken.push(p);
                drawn.robots_moved += 1;
            } else {
                taken.push([r.pose[0], r.pose[1]]);
            }
        }
    }

    let starts: Vec<[f32; 2]> = out.robots.iter().map(|r| [r.pose[0], r.pose[1]]).collect();
    let clear_of_starts = |p: [f32; 2], r: f32| starts.iter().all(|q| dist(*q, p) >= r + 0.8);
    let clear_of = |objs: &[ObjectSpec], skip: usize, p: [f32; 2], r: f32| {
        objs.iter()
            .enumerate()
            .all(|(j, o)| j == skip || dist(o.position, p) >= r + half_diag(o) + OBJECT_GAP)
    };

    if how.jitter_m > 0.0 {
        for i in 0..out.objects.len() {
            let o = out.objects[i].clone();
            let r = half_diag(&o);
            let on = (o.surface > 0.0)
                .then(|| support(s, o.position, o.surface))
                .flatten();
            if o.surface > 0.0 && on.is_none() {
                continue;
            }
            let j = if on.is_some() {
                how.jitter_m / 2.0
            } else {
                how.jitter_m
            };
            let found = (0..TRIES).find_map(|_| {
                let p = [
                    o.position[0] + rng.range(-j, j),
                    o.position[1] + rng.range(-j, j),
                ];
                let placed = match on {
                    Some((c, half, yaw)) => {
                        let l = local(p, c, yaw);
                        l[0].abs() <= half[0] - r - 0.05 && l[1].abs() <= half[1] - r - 0.05
                    }
                    None => space.floor_clear(p, r),
                };
                let ok = placed
                    && clear_of(&out.objects, i, p, r)
                    && clear_of_starts(p, r)
                    && (!o.graspable || space.graspable_at(p));
                ok.then_some(p)
            });
            if let Some(p) = found {
                out.objects[i].position = p;
                drawn.objects_moved += 1;
            }
        }
    }

    // Distractors: a kind of the scenario's graspable objects in a colour
    // no object of that kind has, so that every mission's words still name
    // one object; laid near another floor object, as clutter lies.
    let kinds: Vec<ObjectSpec> = {
        let mut seen = BTreeSet::new();
        s.objects
            .iter()
            .filter(|o| o.graspable && o.mass <= 5.0 && seen.insert(o.kind.clone()))
            .cloned()
            .collect()
    };
    let floor: Vec<[f32; 2]> = out
        .objects
        .iter()
        .filter(|o| o.surface == 0.0)
        .map(|o| o.position)
        .collect();
    if !kinds.is_empty() && !floor.is_empty() {
        for k in 0..how.distractors {
            let like = &kinds[rng.below(kinds.len() as u64) as usize];
            let used: BTreeSet<&str> = out
                .objects
                .iter()
                .filter(|o| o.kind == like.kind)
                .map(|o| o.colour.as_str())
                .collect();
            let free: Vec<&str> = PALETTE
                .iter()
                .copied()
                .filter(|c| !used.contains(c))
                .collect();
            if free.is_empty() {
                continue;
            }
            let colour = free[rng.below(free.len() as u64) as usize];
            let Ok(id) = ObjectId::new(format!("distractor-{k}-{colour}-{}", like.kind)) else {
                continue;
            };
            let r = half_diag(like);
            let found = (0..TRIES).find_map(|_| {
                let near = floor[rng.below(floor.len() as u64) as usize];
                let a = rng.range(-PI, PI);
                let d = rng.range(0.6, 1.4);
                let p = [near[0] + d * a.cos(), near[1] + d * a.sin()];
                let ok = space.floor_clear(p, r)
                    && space.against_structure(p)
                    && space.to_doors(p) >= DOOR_GAP
                    && clear_of(&out.objects, usize::MAX, p, r.max(0.25))
                    && clear_of_starts(p, r)
                    && s.locations
                        .iter()
                        .all(|l| dist([l.pose[0], l.pose[1]], p) >= LOCATION_GAP)
                    && to_paths(s, p) >= PATH_GAP
                    && space.graspable_at(p);
                ok.then_some(p)
            });
            if let Some(p) = found {
                out.objects.push(ObjectSpec {
                    id: id.clone(),
                    kind: like.kind.clone(),
                    colour: colour.to_string(),
                    mass: like.mass,
                    size: like.size,
                    position: p,
                    surface: 0.0,
                    graspable: true,
                });
                drawn.distractors.push(id);
            }
        }
    }
    (out, drawn)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::testkit::warehouse;

    #[test]
    fn a_randomised_warehouse_repeats_per_seed_and_differs_between_seeds() {
        let s = warehouse();
        let how = Randomise::default();
        let (a, da) = randomise(&s, &how, 3);
        let (b, _) = randomise(&s, &how, 3);
        let (c, _) = randomise(&s, &how, 4);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(da.robots_moved, s.robots.len(), "{da:?}");
        assert!(da.objects_moved >= s.objects.len() - 1, "{da:?}");
        assert!(!da.distractors.is_empty(), "{da:?}");
    }

    #[test]
    fn every_draw_keeps_the_world_consistent_and_every_mission_unambiguous() {
        let s = warehouse();
        let space = Space::new(&s);
        for seed in 0..40 {
            let (r, d) = randomise(&s, &Randomise::default(), seed);
            // Still a valid scenario file.
            let text = serde_json::to_string(&r).unwrap();
            flotilla_protocol::scenario::Scenario::from_json(&text)
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            for rb in &r.robots {
                let p = [rb.pose[0], rb.pose[1]];
                assert!(
                    space.robot.is_free(p),
                    "seed {seed}: {} starts in a structure",
                    rb.id
                );
                assert!(
                    space.robot.reaches(&space.reach, p),
                    "seed {seed}: {} shut in",
                    rb.id
                );
            }
            for (i, o) in r.objects.iter().enumerate() {
                for p in &r.objects[i + 1..] {
                    let gap = dist(o.position, p.position) - half_diag(o) - half_diag(p);
                    assert!(gap > 0.2, "seed {seed}: {} and {} touch", o.id, p.id);
                }
                if o.graspable && o.surface == 0.0 {
                    assert!(
                        space.graspable_at(o.position),
                        "seed {seed}: {} out of reach",
                        o.id
                    );
                }
                if o.surface > 0.0 {
                    assert!(
                        support(&s, o.position, o.surface).is_some(),
                        "seed {seed}: {} fell",
                        o.id
                    );
                }
                let same = r
                    .objects
                    .iter()
                    .filter(|p| p.kind == o.kind && p.colour == o.colour)
                    .count();
                assert!(
                    same == 1 || !d.distractors.contains(&o.id),
                    "seed {seed}: distractor {} shares its words",
                    o.id
                );
            }
        }
    }

    #[test]
    fn nothing_asked_changes_nothing() {
        let s = warehouse();
        let none = Randomise {
            start_poses: false,
            jitter_m: 0.0,
            distractors: 0,
        };
        assert_eq!(randomise(&s, &none, 9).0, s);
    }
}
