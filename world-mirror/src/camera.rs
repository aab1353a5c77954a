//! The robots' egocentric camera: a small colour and depth image rendered
//! from a [`WorldState`] and its [`Scenario`], pure and allocation-light so
//! that one render stays well inside a control tick.
//!
//! Everything in a warehouse stands upright on the floor: walls, shelves,
//! tables, doors and objects are boxes turned about the vertical, robots
//! and people are upright cylinders. The camera is cylindrical (see
//! [`CameraSpec`]), so each image column is one vertical fan of rays over
//! one horizontal line: a column is rendered by intersecting that 2-D line
//! with every footprint once (the stretch of it inside each), then each row
//! finds where its ray, climbing or falling at its own slope, first lies
//! inside one of those stretches between the shape's bottom and top, or
//! meets the floor. Colours come from the scenario (an object's `colour`)
//! and a fixed palette for the rest (docs/protocol.md, "Camera").
//!
//! Its tests are in `sim-world` (`camera_tests`): they build their worlds
//! with the simulator.

use flotilla_protocol::scenario::{CameraSpec, Scenario};
use flotilla_protocol::world::{CameraImage, WorldState};

/// Colour of what the camera sees (RGB).
pub type Rgb = [u8; 3];

/// The floor's colour.
pub const FLOOR: Rgb = [90, 90, 90];
/// A wall's colour.
pub const WALL: Rgb = [200, 200, 200];
/// A shelf or rack.
pub const SHELF: Rgb = [150, 100, 50];
/// A table or bench.
pub const TABLE: Rgb = [190, 150, 100];
/// Any other obstacle (a pillar…).
pub const OBSTACLE: Rgb = [110, 120, 140];
/// A closed door's leaf.
pub const DOOR: Rgb = [40, 160, 60];
/// Another robot.
pub const ROBOT: Rgb = [250, 200, 0];
/// A person.
pub const PERSON: Rgb = [230, 120, 160];
/// Nothing within range.
pub const NOTHING: Rgb = [0, 0, 0];

/// A person's height in the image (m), as in the world.
const PERSON_HEIGHT: f32 = crate::shapes::HUMAN_HEIGHT;
/// A robot's body: from its ground clearance to its top (m).
const ROBOT_Z: [f32; 2] = [
    crate::shapes::ROBOT_GROUND_CLEARANCE,
    crate::shapes::ROBOT_GROUND_CLEARANCE + crate::shapes::ROBOT_HEIGHT,
];
/// A closed door leaf's height (m), as its collider.
const DOOR_HEIGHT: f32 = 2.0;

/// The colour an object's `colour` word stands for; a word outside the
/// palette gets a steady colour of its own (from its letters).
pub fn colour_of(word: &str) -> Rgb {
    match word.to_ascii_lowercase().as_str() {
        "red" => [220, 30, 30],
        "blue" => [30, 60, 220],
        "green" => [30, 180, 60],
        "white" => [240, 240, 240],
        "black" => [20, 20, 20],
        "yellow" => [240, 220, 30],
        "orange" => [250, 140, 0],
        "brown" => [120, 70, 30],
        "grey" | "gray" => [128, 128, 128],
        "purple" => [140, 50, 170],
        other => {
            let h = other.bytes().fold(2166136261u32, |h, b| {
                (h ^ u32::from(b)).wrapping_mul(16777619)
            });
            [(h >> 16) as u8, (h >> 8) as u8, h as u8]
        }
    }
}

/// An upright shape's footprint.
#[derive(Debug, Clone, Copy)]
enum Foot {
    /// Centre, half extents along its own axes, and the axes' direction.
    Box {
        c: [f32; 2],
        half: [f32; 2],
        cos: f32,
        sin: f32,
    },
    Circle {
        c: [f32; 2],
        r: f32,
    },
}

/// One upright shape: footprint, bottom and top, colour.
#[derive(Debug, Clone, Copy)]
struct Prim {
    foot: Foot,
    z: [f32; 2],
    rgb: Rgb,
}

impl Prim {
    fn boxed(c: [f32; 2], size: [f32; 2], yaw: f32, z: [f32; 2], rgb: Rgb) -> Prim {
        Prim {
            foot: Foot::Box {
                c,
                half: [size[0] / 2.0, size[1] / 2.0],
                cos: yaw.cos(),
                sin: yaw.sin(),
            },
            z,
            rgb,
        }
    }

    /// How far the footprint reaches from its centre.
    fn extent(&self) -> ([f32; 2], f32) {
        match self.foot {
            Foot::Box { c, half, .. } => (c, half[0].hypot(half[1])),
            Foot::Circle { c, r } => (c, r),
        }
    }

    /// The stretch `[t0, t1]` (t0 ≥ 0) of the 2-D ray `o + t·d` inside the
    /// footprint, if any.
    fn span(&self, o: [f32; 2], d: [f32; 2]) -> Option<(f32, f32)> {
        let (t0, t1) = match self.foot {
            Foot::Box { c, half, cos, sin } => {
                // Into the box's frame, then the slab test.
                let (px, py) = (o[0] - c[0], o[1] - c[1]);
                let lo = [px * cos + py * sin, -px * sin + py * cos];
                let ld = [d[0] * cos + d[1] * sin, -d[0] * sin + d[1] * cos];
                let (mut t0, mut t1) = (f32::NEG_INFINITY, f32::INFINITY);
                for k in 0..2 {
                    if ld[k].abs() < 1e-9 {
                        if lo[k].abs() > half[k] {
                            return None;
                        }
                    } else {
                        let a = (-half[k] - lo[k]) / ld[k];
                        let b = (half[k] - lo[k]) / ld[k];
                        t0 = t0.max(a.min(b));
                        t1 = t1.min(a.max(b));
                    }
                }
                (t0, t1)
            }
            Foot::Circle { c, r } => {
                let (px, py) = (o[0] - c[0], o[1] - c[1]);
                let b = px * d[0] + py * d[1];
                let q = px * px + py * py - r * r;
                let disc = b * b - q;
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                (-b - s, -b + s)
            }
        };
        (t1 >= 0.0 && t0 <= t1).then_some((t0.max(0.0), t1))
    }
}

/// What never moves in a scenario (walls, obstacles), built once; the
/// rest (doors, objects, robots, people) is added from each state.
#[derive(Debug, Clone)]
pub struct Camera {
    spec: CameraSpec,
    fixed: Vec<Prim>,
    scenario: Scenario,
    /// Per column: the 2-D direction offset from the heading (cos, sin).
    columns: Vec<(f32, f32)>,
    /// Per row: the ray's slope (rise per metre) and its length per
    /// horizontal metre.
    rows: Vec<(f32, f32)>,
}

impl Camera {
    /// The camera of `scenario` (its `sensor.camera`).
    pub fn new(scenario: &Scenario) -> Camera {
        let spec = scenario.sensor.camera.clone();
        let mut fixed = Vec::new();
        for w in &scenario.walls {
            let (dx, dy) = (w.to[0] - w.from[0], w.to[1] - w.from[1]);
            fixed.push(Prim::boxed(
                [(w.from[0] + w.to[0]) / 2.0, (w.from[1] + w.to[1]) / 2.0],
                [dx.hypot(dy) + w.thickness, w.thickness],
                dy.atan2(dx),
                [0.0, w.height],
                WALL,
            ));
        }
        for o in &scenario.obstacles {
            let rgb = match o.kind.as_str() {
                "shelf" | "rack" => SHELF,
                "table" | "bench" => TABLE,
                _ => OBSTACLE,
            };
            fixed.push(Prim::boxed(o.center, o.size, o.yaw, [0.0, o.height], rgb));
        }
        let (w, h) = (spec.width as usize, spec.height as usize);
        let (hfov, vfov) = (spec.hfov_deg.to_radians(), spec.vfov_deg.to_radians());
        let tilt = spec.tilt_deg.to_radians();
        let columns = (0..w)
            .map(|c| {
                let a = hfov / 2.0 - (c as f32 + 0.5) * hfov / w as f32;
                (a.cos(), a.sin())
            })
            .collect();
        let rows = (0..h)
            .map(|r| {
                let el = vfov / 2.0 - (r as f32 + 0.5) * vfov / h as f32 - tilt;
                // Straight up or down has no horizontal run: clamp.
                let el = el.clamp(-1.55, 1.55);
                (el.tan(), 1.0 / el.cos())
            })
            .collect();
        Camera {
            spec,
            fixed,
            scenario: scenario.clone(),
            columns,
            rows,
        }
    }

    /// The camera's specification.
    pub fn spec(&self) -> &CameraSpec {
        &self.spec
    }

    /// What robot `robot` (index into `state.robots`) sees in `state`.
    pub fn render(&self, state: &WorldState, robot: usize) -> Option<CameraImage> {
        let me = state.robots.get(robot)?;
        let eye = [me.pose.x, me.pose.y];
        let prims = self.prims(state, robot, self.spec.range);
        Some(self.draw(&prims, eye, me.pose.yaw))
    }

    /// A horizontal range scan of `rays` rays all round robot `robot` at
    /// `height` (m), as the world's lidar lays them out (the first ray
    /// straight behind, counter-clockwise), out to `range`: from the same
    /// shapes as the image, so an agent can compute it from a world state
    /// alone (the learned policy's scan input).
    pub fn scan(
        &self,
        state: &WorldState,
        robot: usize,
        rays: usize,
        height: f32,
        range: f32,
    ) -> Option<Vec<f32>> {
        let me = state.robots.get(robot)?;
        let eye = [me.pose.x, me.pose.y];
        let prims: Vec<Prim> = self
            .prims(state, robot, range)
            .into_iter()
            .filter(|p| p.z[0] <= height && height <= p.z[1])
            .collect();
        let inc = std::f32::consts::TAU / rays.max(1) as f32;
        Some(
            (0..rays)
                .map(|k| {
                    let a = me.pose.yaw - std::f32::consts::PI + inc * k as f32;
                    let d = [a.cos(), a.sin()];
                    prims
                        .iter()
                        .filter_map(|p| p.span(eye, d).map(|(t0, _)| t0))
                        .fold(range, f32::min)
                        .clamp(0.0, range)
                })
                .collect(),
        )
    }

    /// Everything within `range` of robot `robot` but the robot itself.
    fn prims(&self, state: &WorldState, robot: usize, range: f32) -> Vec<Prim> {
        let mut prims = Vec::with_capacity(self.fixed.len() + 32);
        let Some(me) = state.robots.get(robot) else {
            return prims;
        };
        let eye = [me.pose.x, me.pose.y];
        let near = |p: &Prim| {
            let (c, r) = p.extent();
            (c[0] - eye[0]).hypot(c[1] - eye[1]) <= range + r
        };
        prims.extend(self.fixed.iter().copied().filter(near));
        for (d, spec) in state.doors.iter().zip(&self.scenario.doors) {
            if !d.open {
                let p = Prim::boxed(spec.center, spec.size, 0.0, [0.0, DOOR_HEIGHT], DOOR);
                if near(&p) {
                    prims.push(p);
                }
            }
        }
        for o in &state.objects {
            let Some(spec) = self.scenario.objects.iter().find(|s| s.id == o.id) else {
                continue;
            };
            let q = &o.rotation;
            let yaw = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
            let half_z = spec.size[2] / 2.0;
            let p = Prim::boxed(
                [o.position.x, o.position.y],
                [spec.size[0], spec.size[1]],
                yaw,
                [o.position.z - half_z, o.position.z + half_z],
                colour_of(&spec.colour),
            );
            if near(&p) {
                prims.push(p);
            }
        }
        for (k, r) in state.robots.iter().enumerate() {
            if k == robot {
                continue;
            }
            let radius = self
                .scenario
                .robots
                .iter()
                .find(|s| s.id == r.id)
                .map_or(0.3, |s| s.radius);
            let p = Prim {
                foot: Foot::Circle {
                    c: [r.pose.x, r.pose.y],
                    r: radius,
                },
                z: ROBOT_Z,
                rgb: ROBOT,
            };
            if near(&p) {
                prims.push(p);
            }
        }
        for h in &state.humans {
            let p = Prim {
                foot: Foot::Circle {
                    c: [h.pose.x, h.pose.y],
                    r: h.radius,
                },
                z: [0.0, PERSON_HEIGHT],
                rgb: PERSON,
            };
            if near(&p) {
                prims.push(p);
            }
        }
        prims
    }

    fn draw(&self, prims: &[Prim], eye: [f32; 2], yaw: f32) -> CameraImage {
        let (w, h) = (self.columns.len(), self.rows.len());
        let mut depth = vec![self.spec.range; w * h];
        let mut rgb = vec![0u8; 3 * w * h];
        let (cy, sy) = (yaw.cos(), yaw.sin());
        let lens = self.spec.mount_height;
        let range = self.spec.range;
        let mut spans: Vec<(f32, f32, usize)> = Vec::with_capacity(prims.len());
        for (c, (ca, sa)) in self.columns.iter().enumerate() {
            let d = [cy * ca - sy * sa, sy * ca + cy * sa];
            spans.clear();
            spans.extend(
                prims
                    .iter()
                    .enumerate()
                    .filter_map(|(i, p)| p.span(eye, d).map(|(a, b)| (a, b, i)))
                    .filter(|(a, _, _)| *a <= range),
            );
            for (r, (slope, per_m)) in self.rows.iter().enumerate() {
                // Horizontal run to the first surface, and its colour.
                let (mut best, mut colour) = if *slope < 0.0 {
                    (lens / -slope, FLOOR)
                } else {
                    (f32::INFINITY, NOTHING)
                };
                for (t0, t1, i) in &spans {
                    if *t0 >= best {
                        continue;
                    }
                    let [z0, z1] = prims[*i].z;
                    // Where the ray's height lies within [z0, z1].
                    let (a, b) = if slope.abs() < 1e-6 {
                        if lens < z0 || lens > z1 {
                            continue;
                        }
                        (f32::NEG_INFINITY, f32::INFINITY)
                    } else if *slope > 0.0 {
                        ((z0 - lens) / slope, (z1 - lens) / slope)
                    } else {
                        ((z1 - lens) / slope, (z0 - lens) / slope)
                    };
                    let enter = t0.max(a);
                    if enter <= t1.min(b) && enter < best {
                        best = enter;
                        colour = prims[*i].rgb;
                    }
                }
                let along = best * per_m;
                let px = r * w + c;
                if along < range {
                    depth[px] = (along * 1000.0).round() / 1000.0;
                    rgb[3 * px..3 * px + 3].copy_from_slice(&colour);
                }
            }
        }
        CameraImage {
            width: w as u32,
            height: h as u32,
            hfov: self.spec.hfov_deg.to_radians(),
            vfov: self.spec.vfov_deg.to_radians(),
            tilt: self.spec.tilt_deg.to_radians(),
            mount_height: lens,
            range_max: range,
            depth,
            rgb,
        }
    }
}
