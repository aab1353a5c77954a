//! Path planning on the scenario's free space: an occupancy grid (walls,
//! shelves, closed doors, keep-out zones) inflated by the robot's radius,
//! searched with A* (8-connected, octile heuristic), then shortened by
//! line-of-sight. Path length, not straight-line distance, is what bids use.
//!
//! Plain logic over a [`Scenario`], no rapier: the agents plan and bid on
//! it, and the mission gateway asks it whether a mission's places can be
//! reached at all with the doors as they are ([`Grid::reach_from`], the
//! same answer as [`Grid::plan`] from the same starts).

use flotilla_protocol::scenario::Scenario;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Grid cell size (m).
pub const RESOLUTION: f32 = 0.1;
/// Clearance kept beyond the robot's radius (m).
pub const MARGIN: f32 = 0.05;

/// An occupancy grid of one scenario for one robot size.
#[derive(Debug, Clone)]
pub struct Grid {
    origin: [f32; 2],
    w: usize,
    h: usize,
    blocked: Vec<bool>,
}

/// The cells reachable from some starts on one [`Grid`]
/// ([`Grid::reach_from`]; ask it with [`Grid::reaches`]).
#[derive(Debug, Clone)]
pub struct Reach {
    seen: Vec<bool>,
}

/// The eight moves of the search: 4 straight, 4 diagonal.
const STEPS: [(isize, isize); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// A planned path: waypoints from start to goal, and its length.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    pub points: Vec<[f32; 2]>,
    pub length: f32,
}

#[derive(Copy, Clone, PartialEq)]
struct Node {
    f: f32,
    idx: usize,
}
impl Eq for Node {}
impl Ord for Node {
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f).then_with(|| o.idx.cmp(&self.idx))
    }
}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// A rectangle `(center, half extents, yaw)` to rasterise.
fn mark_box(grid: &mut Grid, c: [f32; 2], half: [f32; 2], yaw: f32, inflate: f32) {
    let (s, co) = yaw.sin_cos();
    let (hx, hy) = (half[0] + inflate, half[1] + inflate);
    let r = (hx * hx + hy * hy).sqrt();
    let (x0, y0) = grid.cell_of([c[0] - r, c[1] - r]);
    let (x1, y1) = grid.cell_of([c[0] + r, c[1] + r]);
    for gy in y0..=y1 {
        for gx in x0..=x1 {
            let p = grid.center(gx, gy);
            let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
            let (lx, ly) = (co * dx + s * dy, -s * dx + co * dy);
            if lx.abs() <= hx && ly.abs() <= hy {
                let i = gy * grid.w + gx;
                grid.blocked[i] = true;
            }
        }
    }
}

impl Grid {
    /// The grid of `scenario` for a robot of `radius`, with the doors whose
    /// ids are in `closed_doors` blocking.
    pub fn new(scenario: &Scenario, radius: f32, closed_doors: &[&str]) -> Grid {
        let b = &scenario.bounds;
        let w = (((b.max[0] - b.min[0]) / RESOLUTION).ceil() as usize).max(1);
        let h = (((b.max[1] - b.min[1]) / RESOLUTION).ceil() as usize).max(1);
        let mut g = Grid {
            origin: b.min,
            w,
            h,
            blocked: vec![false; w * h],
        };
        let inf = radius + MARGIN;
        for wall in &scenario.walls {
            let (dx, dy) = (wall.to[0] - wall.from[0], wall.to[1] - wall.from[1]);
            let len = (dx * dx + dy * dy).sqrt();
            let c = [
                (wall.from[0] + wall.to[0]) / 2.0,
                (wall.from[1] + wall.to[1]) / 2.0,
            ];
            mark_box(
                &mut g,
                c,
                [len / 2.0 + wall.thickness / 2.0, wall.thickness / 2.0],
                dy.atan2(dx),
                inf,
            );
        }
        for o in &scenario.obstacles {
            mark_box(
                &mut g,
                o.center,
                [o.size[0] / 2.0, o.size[1] / 2.0],
                o.yaw,
                inf,
            );
        }
        for d in &scenario.doors {
            if closed_doors.contains(&d.id.as_str()) {
                mark_box(
                    &mut g,
                    d.center,
                    [d.size[0] / 2.0, d.size[1] / 2.0],
                    0.0,
                    inf,
                );
            }
        }
        for z in &scenario.keep_out {
            let c = [(z.min[0] + z.max[0]) / 2.0, (z.min[1] + z.max[1]) / 2.0];
            let half = [(z.max[0] - z.min[0]) / 2.0, (z.max[1] - z.min[1]) / 2.0];
            mark_box(&mut g, c, half, 0.0, inf);
        }
        // The bounds themselves.
        for gy in 0..h {
            for gx in 0..w {
                let p = g.center(gx, gy);
                if p[0] < b.min[0] + radius
                    || p[1] < b.min[1] + radius
                    || p[0] > b.max[0] - radius
                    || p[1] > b.max[1] - radius
                {
                    g.blocked[gy * w + gx] = true;
                }
            }
        }
        g
    }

    /// Marks a disc of radius `r` around `c` as blocked (e.g. another
    /// robot, already inflated by the caller).
    pub fn block_disc(&mut self, c: [f32; 2], r: f32) {
        let (x0, y0) = self.cell_of([c[0] - r, c[1] - r]);
        let (x1, y1) = self.cell_of([c[0] + r, c[1] + r]);
        for gy in y0..=y1 {
            for gx in x0..=x1 {
                let p = self.center(gx, gy);
                if (p[0] - c[0]).hypot(p[1] - c[1]) <= r {
                    self.blocked[gy * self.w + gx] = true;
                }
            }
        }
    }

    fn cell_of(&self, p: [f32; 2]) -> (usize, usize) {
        let x = ((p[0] - self.origin[0]) / RESOLUTION).floor();
        let y = ((p[1] - self.origin[1]) / RESOLUTION).floor();
        (
            (x.max(0.0) as usize).min(self.w - 1),
            (y.max(0.0) as usize).min(self.h - 1),
        )
    }

    fn center(&self, gx: usize, gy: usize) -> [f32; 2] {
        [
            self.origin[0] + (gx as f32 + 0.5) * RESOLUTION,
            self.origin[1] + (gy as f32 + 0.5) * RESOLUTION,
        ]
    }

    /// True when a robot centred at `p` is clear of everything.
    pub fn is_free(&self, p: [f32; 2]) -> bool {
        let (x, y) = self.cell_of(p);
        !self.blocked[y * self.w + x]
    }

    /// The free cell nearest to `p` (within 1.5 m), for starts and goals
    /// that sit inside an inflated obstacle.
    fn nearest_free(&self, p: [f32; 2]) -> Option<(usize, usize)> {
        let (cx, cy) = self.cell_of(p);
        if !self.blocked[cy * self.w + cx] {
            return Some((cx, cy));
        }
        let max_r = (1.5 / RESOLUTION) as isize;
        let mut best: Option<(f32, (usize, usize))> = None;
        for dy in -max_r..=max_r {
            for dx in -max_r..=max_r {
                let (x, y) = (cx as isize + dx, cy as isize + dy);
                if x < 0 || y < 0 || x >= self.w as isize || y >= self.h as isize {
                    continue;
                }
                let (x, y) = (x as usize, y as usize);
                if self.blocked[y * self.w + x] {
                    continue;
                }
                let d = (dx * dx + dy * dy) as f32;
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, (x, y)));
                }
            }
        }
        best.map(|(_, c)| c)
    }

    /// The cell one step `(dx, dy)` from cell `i`, when a robot may move
    /// there: inside the grid, free, and not cutting a blocked corner.
    fn step(&self, i: usize, dx: isize, dy: isize) -> Option<usize> {
        let (x, y) = ((i % self.w) as isize, (i / self.w) as isize);
        let (nx, ny) = (x + dx, y + dy);
        if nx < 0 || ny < 0 || nx >= self.w as isize || ny >= self.h as isize {
            return None;
        }
        let j = ny as usize * self.w + nx as usize;
        if self.blocked[j] {
            return None;
        }
        if dx != 0 && dy != 0 {
            // No corner cutting.
            let a = y as usize * self.w + nx as usize;
            let b = ny as usize * self.w + x as usize;
            if self.blocked[a] || self.blocked[b] {
                return None;
            }
        }
        Some(j)
    }

    /// Every cell a robot can drive to from one of `starts` (each snapped
    /// to its nearest free cell as [`Grid::plan`] does): `reach_from(&[s])
    /// .contains(g)` is true exactly when `plan(s, g)` finds a path.
    pub fn reach_from(&self, starts: &[[f32; 2]]) -> Reach {
        let mut seen = vec![false; self.w * self.h];
        let mut todo: Vec<usize> = starts
            .iter()
            .filter_map(|p| self.nearest_free(*p))
            .map(|(x, y)| y * self.w + x)
            .collect();
        for &i in &todo {
            seen[i] = true;
        }
        while let Some(i) = todo.pop() {
            for (dx, dy) in STEPS {
                if let Some(j) = self.step(i, dx, dy) {
                    if !seen[j] {
                        seen[j] = true;
                        todo.push(j);
                    }
                }
            }
        }
        Reach { seen }
    }

    /// True when a robot centred at `p` can be reached in `reach` (`p`
    /// snapped to its nearest free cell within 1.5 m, as a goal of
    /// [`Grid::plan`] is). `reach` must come from this grid.
    pub fn reaches(&self, reach: &Reach, p: [f32; 2]) -> bool {
        self.nearest_free(p)
            .is_some_and(|(x, y)| reach.seen.get(y * self.w + x).copied().unwrap_or(false))
    }

    fn line_free(&self, a: [f32; 2], b: [f32; 2]) -> bool {
        let d = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = (d / (RESOLUTION * 0.5)).ceil().max(1.0) as usize;
        (0..=n).all(|i| {
            let t = i as f32 / n as f32;
            self.is_free([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t])
        })
    }

    /// Plans from `start` to `goal`; `None` when no path exists.
    pub fn plan(&self, start: [f32; 2], goal: [f32; 2]) -> Option<Path> {
        let s = self.nearest_free(start)?;
        let g = self.nearest_free(goal)?;
        let idx = |c: (usize, usize)| c.1 * self.w + c.0;
        let (si, gi) = (idx(s), idx(g));
        let n = self.w * self.h;
        let mut cost = vec![f32::INFINITY; n];
        let mut prev = vec![usize::MAX; n];
        let mut open = BinaryHeap::new();
        let hfun = |i: usize| {
            let (x, y) = ((i % self.w) as f32, (i / self.w) as f32);
            let (dx, dy) = ((x - g.0 as f32).abs(), (y - g.1 as f32).abs());
            (dx.max(dy) + (std::f32::consts::SQRT_2 - 1.0) * dx.min(dy)) * RESOLUTION
        };
        cost[si] = 0.0;
        open.push(Node {
            f: hfun(si),
            idx: si,
        });
        while let Some(Node { idx: i, .. }) = open.pop() {
            if i == gi {
                break;
            }
            for (dx, dy) in STEPS {
                let Some(j) = self.step(i, dx, dy) else {
                    continue;
                };
                let step = if dx != 0 && dy != 0 {
                    std::f32::consts::SQRT_2 * RESOLUTION
                } else {
                    RESOLUTION
                };
                let c = cost[i] + step;
                if c < cost[j] {
                    cost[j] = c;
                    prev[j] = i;
                    open.push(Node {
                        f: c + hfun(j),
                        idx: j,
                    });
                }
            }
        }
        if !cost[gi].is_finite() {
            return None;
        }
        let mut cells = vec![gi];
        let mut cur = gi;
        while cur != si {
            cur = prev[cur];
            cells.push(cur);
        }
        cells.reverse();
        let mut raw: Vec<[f32; 2]> = cells
            .iter()
            .map(|&i| self.center(i % self.w, i / self.w))
            .collect();
        raw[0] = if self.is_free(start) { start } else { raw[0] };
        let last = raw.len() - 1;
        if self.is_free(goal) {
            raw[last] = goal;
        }
        // Line-of-sight shortcut.
        let mut pts = vec![raw[0]];
        let mut k = 0;
        while k < raw.len() - 1 {
            let mut far = k + 1;
            for j in (k + 1..raw.len()).rev() {
                if self.line_free(raw[k], raw[j]) {
                    far = j;
                    break;
                }
            }
            pts.push(raw[far]);
            k = far;
        }
        let length = pts
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .sum();
        Some(Path {
            points: pts,
            length,
        })
    }
}

/// The points a robot may stand on to reach something at `target` from
/// `r` away: 24 around it, every 15°, from due east (the candidates the
/// agents' controllers choose an approach point among; only the free ones
/// are any use).
pub fn approach_ring(target: [f32; 2], r: f32) -> impl Iterator<Item = [f32; 2]> {
    (0..24).map(move |k| {
        let a = k as f32 * std::f32::consts::TAU / 24.0;
        [target[0] + r * a.cos(), target[1] + r * a.sin()]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> Scenario {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../sim-world/scenarios/tiny.json"
        ))
        .unwrap();
        Scenario::from_json(&text).unwrap()
    }

    #[test]
    fn goes_around_the_rack_not_through_it() {
        let s = tiny();
        let g = Grid::new(&s, 0.3, &["door-exit"]);
        // Below the rack (y 3.6..4.4) to above it.
        let p = g.plan([4.0, 2.5], [4.0, 5.5]).unwrap();
        assert!(p.length > 3.0 + 0.5, "{p:?}");
        for w in p.points.windows(2) {
            assert!(g.line_free(w[0], w[1]));
        }
    }

    #[test]
    fn a_closed_door_closes_the_way_out() {
        let s = tiny();
        let closed = Grid::new(&s, 0.3, &["door-exit"]);
        let open = Grid::new(&s, 0.3, &[]);
        let start = [11.0, 4.0];
        let outside = [13.2, 4.0];
        // The closed door snaps the goal to the nearest free cell inside.
        let p = closed.plan(start, outside);
        assert!(p.is_none_or(|p| p.points.last().unwrap()[0] < 12.0));
        let p = open.plan(start, outside).unwrap();
        assert!((p.points.last().unwrap()[0] - 13.2).abs() < 1e-3);
    }

    #[test]
    fn straight_line_when_clear() {
        let s = tiny();
        let g = Grid::new(&s, 0.3, &[]);
        let p = g.plan([1.5, 1.2], [9.0, 1.5]).unwrap();
        assert_eq!(p.points.len(), 2, "{p:?}");
        assert!((p.length - 7.506).abs() < 0.01);
    }
}

#[cfg(test)]
mod robot_tests {
    use super::*;

    #[test]
    fn a_blocked_disc_is_avoided() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../sim-world/scenarios/tiny.json"
        ))
        .unwrap();
        let s = Scenario::from_json(&text).unwrap();
        let mut g = Grid::new(&s, 0.3, &["door-exit"]);
        g.block_disc([5.1, 5.5], 0.65);
        let p = g.plan([3.9, 5.5], [10.0, 5.5]).unwrap();
        println!("{p:?}");
        for pt in &p.points {
            assert!((pt[0] - 5.1).hypot(pt[1] - 5.5) >= 0.6, "{p:?}");
        }
        assert!(p.points.len() > 2, "{p:?}");
    }
}

#[cfg(test)]
mod reach_tests {
    use super::*;

    fn load(name: &str) -> Scenario {
        let path = format!(
            "{}/../sim-world/scenarios/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(path).unwrap();
        Scenario::from_json(&text).unwrap()
    }

    /// A few hundred points spread over the bounds, the same every run.
    fn points(s: &Scenario) -> Vec<[f32; 2]> {
        let (min, max) = (s.bounds.min, s.bounds.max);
        let mut seed = 0x9e37_79b9_u32;
        (0..300)
            .map(|_| {
                let mut next = || {
                    seed ^= seed << 13;
                    seed ^= seed >> 17;
                    seed ^= seed << 5;
                    (seed % 10_000) as f32 / 10_000.0
                };
                [
                    min[0] + (max[0] - min[0]) * next(),
                    min[1] + (max[1] - min[1]) * next(),
                ]
            })
            .collect()
    }

    #[test]
    fn reach_agrees_with_plan() {
        for name in ["tiny", "warehouse"] {
            let s = load(name);
            for closed in [vec!["door-exit"], vec![]] {
                let g = Grid::new(&s, 0.3, &closed);
                let start = [s.robots[0].pose[0], s.robots[0].pose[1]];
                let reach = g.reach_from(&[start]);
                for p in points(&s) {
                    assert_eq!(
                        g.reaches(&reach, p),
                        g.plan(start, p).is_some(),
                        "{name} {closed:?} {p:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn outside_is_cut_off_by_the_closed_exit() {
        let s = load("warehouse");
        let outside = s.location("outside").unwrap().pose;
        let starts: Vec<[f32; 2]> = s.robots.iter().map(|r| [r.pose[0], r.pose[1]]).collect();
        let closed = Grid::new(&s, 0.3, &["door-exit"]);
        assert!(!closed.reaches(&closed.reach_from(&starts), [outside[0], outside[1]]));
        let open = Grid::new(&s, 0.3, &[]);
        assert!(open.reaches(&open.reach_from(&starts), [outside[0], outside[1]]));
        // Nothing reaches anything from nowhere.
        assert!(!open.reaches(&open.reach_from(&[]), [outside[0], outside[1]]));
    }

    #[test]
    fn the_ring_is_24_points_at_r() {
        let pts: Vec<[f32; 2]> = approach_ring([1.0, 2.0], 0.9).collect();
        assert_eq!(pts.len(), 24);
        for p in &pts {
            assert!(((p[0] - 1.0).hypot(p[1] - 2.0) - 0.9).abs() < 1e-5);
        }
        assert!((pts[0][0] - 1.9).abs() < 1e-5);
    }
}
