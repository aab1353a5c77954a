//! An agent's local rapier3d copy of the shared world, kept up to date from
//! sim-world's state stream, for the safety gate's collision look-ahead.
//!
//! It holds the scenario's fixed geometry with exactly the shapes the shared
//! world uses ([`crate::shapes`]), closed doors as they are reported, the
//! robots' hulls and the people where the latest snapshot put them, and —
//! what the shared world does not have — keep-out zones and the workspace
//! bounds as virtual walls, so the gate keeps robots out of them. Plain
//! logic: no clock, no I/O.

use crate::shapes;
use flotilla_protocol::ids::{DoorId, HumanId, RobotId};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldState;
use rapier3d::parry::shape::Cylinder;
use rapier3d::prelude::*;
use std::collections::{BTreeMap, HashMap};

/// How far behind the hull a sweep starts (m): see [`Mirror::sweep`].
pub const SWEEP_BACKOFF_M: f32 = 0.05;

/// Collision group of fixed geometry (walls, obstacles, doors, keep-out,
/// bounds).
const FIXED: Group = Group::GROUP_1;
/// Collision group of robot hulls.
const ROBOTS: Group = Group::GROUP_2;
/// Collision group of people.
const PEOPLE: Group = Group::GROUP_3;

/// A part of the mirrored world.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Part {
    Wall(String),
    Obstacle(String),
    Door(DoorId),
    KeepOut(String),
    Bound,
    Robot(RobotId),
    Human(HumanId),
}

impl Part {
    /// True for the virtual walls (keep-out zones and bounds).
    pub fn is_virtual(&self) -> bool {
        matches!(self, Part::KeepOut(_) | Part::Bound)
    }

    /// Its name in reasons and audits.
    pub fn name(&self) -> String {
        match self {
            Part::Wall(n) | Part::Obstacle(n) => n.clone(),
            Part::Door(d) => format!("door {d}"),
            Part::KeepOut(n) => format!("keep-out zone {n}"),
            Part::Bound => "the workspace bound".to_string(),
            Part::Robot(r) => r.to_string(),
            Part::Human(h) => h.to_string(),
        }
    }
}

/// What a sweep hit first.
#[derive(Debug, Clone, PartialEq)]
pub struct Hit {
    /// How far the hull travels before touching (m).
    pub distance: f32,
    pub part: Part,
    /// The contact point on the part (world frame, m).
    pub point: [f32; 2],
}

/// Which parts a sweep considers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepSet {
    /// Walls, obstacles, closed doors, keep-out zones, bounds.
    Fixed,
    /// Fixed parts and the other robots.
    FixedAndRobots,
    /// Everything but the sweeping robot itself.
    All,
}

/// The mirror.
pub struct Mirror {
    pw: PhysicsWorld,
    parts: HashMap<ColliderHandle, Part>,
    robots: BTreeMap<RobotId, (ColliderHandle, SharedShape, f32)>,
    humans: BTreeMap<HumanId, ColliderHandle>,
    doors: BTreeMap<DoorId, ColliderHandle>,
    step: Option<u64>,
}

impl Mirror {
    /// The mirror of `scenario` with everything where the scenario puts it.
    pub fn new(scenario: &Scenario) -> Mirror {
        let mut pw = PhysicsWorld::new();
        let mut parts = HashMap::new();
        let fixed = InteractionGroups::new(FIXED, Group::ALL, InteractionTestMode::And);
        let mut add = |pw: &mut PhysicsWorld, b: ColliderBuilder, part: Part| {
            let h = pw.insert_collider(b.collision_groups(fixed), None);
            parts.insert(h, part);
            h
        };
        for w in &scenario.walls {
            add(&mut pw, shapes::wall(w), Part::Wall(w.name.clone()));
        }
        for o in &scenario.obstacles {
            add(&mut pw, shapes::obstacle(o), Part::Obstacle(o.name.clone()));
        }
        let mut doors = BTreeMap::new();
        for d in &scenario.doors {
            let h = add(&mut pw, shapes::door(d), Part::Door(d.id.clone()));
            doors.insert(d.id.clone(), h);
        }
        for z in &scenario.keep_out {
            add(&mut pw, shapes::keep_out(z), Part::KeepOut(z.name.clone()));
        }
        for b in shapes::bounds(&scenario.bounds) {
            add(&mut pw, b, Part::Bound);
        }
        let mut robots = BTreeMap::new();
        for r in &scenario.robots {
            let shape = shapes::robot_shape(r.radius);
            let p = r.pose2();
            let h = pw.insert_collider(
                ColliderBuilder::new(shape.clone())
                    .position(shapes::robot_hull_at(p.x, p.y))
                    .collision_groups(InteractionGroups::new(
                        ROBOTS,
                        Group::ALL,
                        InteractionTestMode::And,
                    )),
                None,
            );
            parts.insert(h, Part::Robot(r.id.clone()));
            robots.insert(r.id.clone(), (h, shape, r.radius));
        }
        let mut humans = BTreeMap::new();
        for hs in &scenario.humans {
            let at = hs.waypoints[0];
            let mut pose = shapes::human_offset();
            pose.translation.x = at[0];
            pose.translation.y = at[1];
            let h = pw.insert_collider(
                ColliderBuilder::new(shapes::human_shape(hs.radius))
                    .position(pose)
                    .collision_groups(InteractionGroups::new(
                        PEOPLE,
                        Group::ALL,
                        InteractionTestMode::And,
                    )),
                None,
            );
            parts.insert(h, Part::Human(hs.id.clone()));
            humans.insert(hs.id.clone(), h);
        }
        pw.detect_collisions(&(), &());
        Mirror {
            pw,
            parts,
            robots,
            humans,
            doors,
            step: None,
        }
    }

    /// Moves robots and people to where `world` has them and opens or
    /// closes the doors; unknown ids are ignored (the snapshot was validated
    /// against the same scenario).
    pub fn update(&mut self, world: &WorldState) {
        for r in &world.robots {
            if let Some((h, _, _)) = self.robots.get(&r.id) {
                if let Some(c) = self.pw.colliders.get_mut(*h) {
                    c.set_position(shapes::robot_hull_at(r.pose.x, r.pose.y));
                }
            }
        }
        for p in &world.humans {
            if let Some(h) = self.humans.get(&p.id) {
                if let Some(c) = self.pw.colliders.get_mut(*h) {
                    let mut pose = shapes::human_offset();
                    pose.translation.x = p.pose.x;
                    pose.translation.y = p.pose.y;
                    c.set_position(pose);
                }
            }
        }
        for d in &world.doors {
            if let Some(h) = self.doors.get(&d.id) {
                if let Some(c) = self.pw.colliders.get_mut(*h) {
                    if c.is_enabled() == d.open {
                        c.set_enabled(!d.open);
                    }
                }
            }
        }
        self.pw.detect_collisions(&(), &());
        self.step = Some(world.step);
    }

    /// The step of the snapshot last applied.
    pub fn world_step(&self) -> Option<u64> {
        self.step
    }

    /// Sweeps robot `id`'s hull, widened by `clearance` metres, from the
    /// floor point `from` along the unit direction `dir` for up to
    /// `max_dist` metres and returns the first part of `set` it would
    /// touch. A hull already touching a part and moving away from it is
    /// not stopped by it.
    pub fn sweep(
        &self,
        id: &RobotId,
        from: [f32; 2],
        dir: [f32; 2],
        max_dist: f32,
        clearance: f32,
        set: SweepSet,
    ) -> Option<Hit> {
        let (own, _, radius) = self.robots.get(id)?;
        let hull = Cylinder::new(shapes::ROBOT_HEIGHT / 2.0, radius + clearance.max(0.0));
        if max_dist <= 0.0 {
            return None;
        }
        let mask = match set {
            SweepSet::Fixed => FIXED,
            SweepSet::FixedAndRobots => FIXED | ROBOTS,
            SweepSet::All => FIXED | ROBOTS | PEOPLE,
        };
        let q = self.pw.query_pipeline_with_filter(Self::filter(*own, mask));
        // Cast from a little behind the hull: a hull already touching a
        // part (within the clearance) is a degenerate start where rapier's
        // cast finds nothing either way, and a robot was let on into a
        // shelf's corner (a 410 N contact in the mission soak, seed 3).
        // From behind, a part ahead is met a clean `SWEEP_BACKOFF_M` away;
        // one behind the robot is left as it moves away from it.
        let back = [
            from[0] - dir[0] * SWEEP_BACKOFF_M,
            from[1] - dir[1] * SWEEP_BACKOFF_M,
        ];
        let len = max_dist + SWEEP_BACKOFF_M;
        let vel = Vector::new(dir[0] * len, dir[1] * len, 0.0);
        let opts = shapes::sweep_options();
        let (h, hit) = q.cast_shape(&shapes::robot_hull_at(back[0], back[1]), vel, &hull, opts)?;
        Some(Hit {
            distance: (hit.time_of_impact * len - SWEEP_BACKOFF_M).max(0.0),
            part: self.parts.get(&h).cloned().unwrap_or(Part::Bound),
            point: [hit.witness1.x, hit.witness1.y],
        })
    }

    /// A query over the parts in group `mask`, leaving out collider `own`.
    fn filter(own: ColliderHandle, mask: Group) -> QueryFilter<'static> {
        QueryFilter {
            groups: Some(InteractionGroups::new(
                Group::ALL,
                mask,
                InteractionTestMode::And,
            )),
            exclude_collider: Some(own),
            ..QueryFilter::default()
        }
    }

    /// The surface gap (m) from robot `id`'s hull at `at` to the nearest
    /// fixed part within `within` of it, and which part (measured level,
    /// at the hull's mid-height).
    pub fn fixed_gap(&self, id: &RobotId, at: [f32; 2], within: f32) -> Option<(f32, Part)> {
        self.fixed_contact(id, at, within).map(|(g, _, p)| (g, p))
    }

    /// [`Self::fixed_gap`] with the level unit normal from the part to the
    /// hull's centre (zero when the centre is inside the part).
    pub fn fixed_contact(
        &self,
        id: &RobotId,
        at: [f32; 2],
        within: f32,
    ) -> Option<(f32, [f32; 2], Part)> {
        let (own, _, radius) = self.robots.get(id)?;
        let q = self
            .pw
            .query_pipeline_with_filter(Self::filter(*own, FIXED));
        let c = shapes::robot_hull_at(at[0], at[1]).translation;
        let (h, proj) = q.project_point(c, radius + within.max(0.0), true)?;
        let (dx, dy) = (c.x - proj.point.x, c.y - proj.point.y);
        let d = dx.hypot(dy);
        let (gap, normal) = if proj.is_inside || d < 1e-6 {
            (0.0, [0.0, 0.0])
        } else {
            ((d - radius).max(0.0), [dx / d, dy / d])
        };
        Some((
            gap,
            normal,
            self.parts.get(&h).cloned().unwrap_or(Part::Bound),
        ))
    }

    /// Whether robot `id`'s hull at `at` overlaps a fixed part, and which.
    pub fn overlap_fixed(&self, id: &RobotId, at: [f32; 2]) -> Option<Part> {
        let (own, shape, _) = self.robots.get(id)?;
        let q = self
            .pw
            .query_pipeline_with_filter(Self::filter(*own, FIXED));
        let first = q
            .intersect_shape(shapes::robot_hull_at(at[0], at[1]), shape.as_ref())
            .next()
            .map(|(h, _)| h);
        first.and_then(|h| self.parts.get(&h).cloned())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn warehouse() -> Scenario {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../sim-world/scenarios/warehouse.json"
        ))
        .unwrap();
        Scenario::from_json(&text).unwrap()
    }

    /// A hull (widened by its clearance) already touching the corner of
    /// rack-d (east end at x = 13, north face at y = 15.5): moving on into
    /// the corner is a hit right here; backing off it, or sliding along
    /// the face, is free. The mission soak's 410 N contact came from a
    /// cast that ignored the touch either way.
    #[test]
    fn a_hull_touching_a_corner_may_back_off_but_not_go_on_into_it() {
        let m = Mirror::new(&warehouse());
        let id = RobotId::new("worker-1").unwrap();
        let r = m.robots.get(&id).unwrap().2;
        // Centre on the corner's diagonal, r + 0.005 from it (inside the
        // 0.01 clearance).
        let dir = |x: f32, y: f32| {
            let n = x.hypot(y);
            [x / n, y / n]
        };
        // The soak's case, then a fan of gaps around the clearance.
        let mut cases = vec![([13.169552, 15.759476], [0.28125933, -0.9596318])];
        for i in 0..=20 {
            let gap = 0.0 + 0.001 * i as f32;
            for (ax, ay) in [(0.55, 0.83), (0.707, 0.707), (0.83, 0.55)] {
                let d = r + gap;
                cases.push(([13.0 + ax * d, 15.5 + ay * d], dir(0.28, -0.96)));
            }
        }
        for (at, d) in cases {
            let into = m
                .sweep(&id, at, d, 0.5, 0.01, SweepSet::Fixed)
                .unwrap_or_else(|| panic!("from {at:?} toward {d:?}: no hit"));
            assert!(into.distance < 0.06, "{at:?}: {into:?}");
            assert!(
                matches!(&into.part, Part::Obstacle(n) if n == "rack-d"),
                "{into:?}"
            );
        }
        let k = (r + 0.005) / std::f32::consts::SQRT_2;
        let at = [13.0 + k, 15.5 + k];
        let away = m.sweep(&id, at, dir(1.0, 1.0), 0.5, 0.01, SweepSet::Fixed);
        assert!(away.is_none(), "backing off: {away:?}");
        // Beside the north face, 0.005 m inside the clearance: sliding
        // west along it is free.
        let beside = [10.0, 15.5 + r + 0.005];
        let slide = m.sweep(&id, beside, [-1.0, 0.0], 0.5, 0.01, SweepSet::Fixed);
        assert!(slide.is_none(), "sliding along the face: {slide:?}");
    }
}
