//! The free space as a graph of square cells about a robot's footprint:
//! a cell is a vertex when a robot can stand at its centre, two
//! 4-neighbours are joined when a robot can drive from one centre to the
//! other. Built from a predicate ("can a robot's centre be here?") so that
//! the caller's occupancy grid, inflated by the robot's radius, decides.
//! Distances to a goal are breadth-first tables, cached per goal.

use rustc_hash::FxHashMap as HashMap;
use std::collections::VecDeque;
use std::sync::Arc;

/// A vertex of the graph (index into the cell array).
pub type Cell = u32;

/// Unreachable in a distance table.
pub const FAR: u32 = u32::MAX;

/// The free-space graph.
#[derive(Debug, Clone)]
pub struct Graph {
    origin: [f32; 2],
    size: f32,
    w: usize,
    h: usize,
    free: Vec<bool>,
    /// 4-neighbours (east, north, west, south) joined by an edge.
    adj: Vec<Vec<Cell>>,
}

impl Graph {
    /// Cells of `size` metres over `[min, max]`; `free(p)` says whether a
    /// robot's centre may be at `p` (the caller's inflated occupancy).
    pub fn build(
        min: [f32; 2],
        max: [f32; 2],
        size: f32,
        free: impl Fn([f32; 2]) -> bool,
    ) -> Graph {
        let size = size.max(0.05);
        let w = (((max[0] - min[0]) / size).floor() as usize).max(1);
        let h = (((max[1] - min[1]) / size).floor() as usize).max(1);
        // Centre the lattice in the bounds.
        let origin = [
            min[0] + ((max[0] - min[0]) - w as f32 * size) / 2.0,
            min[1] + ((max[1] - min[1]) - h as f32 * size) / 2.0,
        ];
        let mut g = Graph {
            origin,
            size,
            w,
            h,
            free: vec![false; w * h],
            adj: vec![Vec::new(); w * h],
        };
        for i in 0..w * h {
            g.free[i] = free(g.center(i as Cell));
        }
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if !g.free[i] {
                    continue;
                }
                let mut nb = Vec::with_capacity(4);
                let cand = [
                    (x + 1 < w).then(|| i + 1),
                    (y + 1 < h).then(|| i + w),
                    (x > 0).then(|| i - 1),
                    (y > 0).then(|| i - w),
                ];
                for j in cand.into_iter().flatten() {
                    if !g.free[j] {
                        continue;
                    }
                    let (a, b) = (g.center(i as Cell), g.center(j as Cell));
                    // The straight drive between the two centres stays free.
                    let clear = (1..8).all(|k| {
                        let t = k as f32 / 8.0;
                        free([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t])
                    });
                    if clear {
                        nb.push(j as Cell);
                    }
                }
                g.adj[i] = nb;
            }
        }
        g
    }

    /// Cell edge length (m).
    pub fn cell_size(&self) -> f32 {
        self.size
    }

    /// Lattice width and height (cells); cell `y * width + x`.
    pub fn dims(&self) -> (usize, usize) {
        (self.w, self.h)
    }

    /// Number of cells (free or not).
    pub fn len(&self) -> usize {
        self.free.len()
    }

    /// True when the graph has no cell.
    pub fn is_empty(&self) -> bool {
        self.free.is_empty()
    }

    /// Number of free cells.
    pub fn free_cells(&self) -> usize {
        self.free.iter().filter(|f| **f).count()
    }

    /// Whether `c` is a vertex.
    pub fn is_free(&self, c: Cell) -> bool {
        self.free.get(c as usize).copied().unwrap_or(false)
    }

    /// The centre of `c`.
    pub fn center(&self, c: Cell) -> [f32; 2] {
        let (x, y) = (c as usize % self.w, c as usize / self.w);
        [
            self.origin[0] + (x as f32 + 0.5) * self.size,
            self.origin[1] + (y as f32 + 0.5) * self.size,
        ]
    }

    /// The neighbours of `c` a robot can drive to.
    pub fn neighbors(&self, c: Cell) -> &[Cell] {
        self.adj
            .get(c as usize)
            .map(|v| v.as_slice())
            .unwrap_or(&[])
    }

    /// The lattice cell containing `p` (free or not), if inside.
    pub fn raw_cell(&self, p: [f32; 2]) -> Option<Cell> {
        let fx = ((p[0] - self.origin[0]) / self.size).floor();
        let fy = ((p[1] - self.origin[1]) / self.size).floor();
        if !(fx.is_finite() && fy.is_finite()) || fx < 0.0 || fy < 0.0 {
            return None;
        }
        let (x, y) = (fx as usize, fy as usize);
        (x < self.w && y < self.h).then(|| (y * self.w + x) as Cell)
    }

    /// The vertex a robot at `p` stands on: its own cell when free, else the
    /// free cell with the nearest centre within two cells (a robot pressed
    /// against a shelf belongs to the aisle cell beside it).
    pub fn cell_at(&self, p: [f32; 2]) -> Option<Cell> {
        let fx = ((p[0] - self.origin[0]) / self.size).floor() as i64;
        let fy = ((p[1] - self.origin[1]) / self.size).floor() as i64;
        if let Some(c) = self.raw_cell(p) {
            if self.free[c as usize] {
                return Some(c);
            }
        }
        let mut best: Option<(f32, Cell)> = None;
        for dy in -2..=2i64 {
            for dx in -2..=2i64 {
                let (x, y) = (fx + dx, fy + dy);
                if x < 0 || y < 0 || x >= self.w as i64 || y >= self.h as i64 {
                    continue;
                }
                let c = (y as usize * self.w + x as usize) as Cell;
                if !self.free[c as usize] {
                    continue;
                }
                let q = self.center(c);
                let d = (q[0] - p[0]).hypot(q[1] - p[1]);
                if best.is_none_or(|(bd, bc)| d < bd || (d == bd && c < bc)) {
                    best = Some((d, c));
                }
            }
        }
        best.map(|(_, c)| c)
    }

    /// Breadth-first hop counts from every cell to `goal` ([`FAR`] where
    /// unreachable).
    pub fn distances_to(&self, goal: Cell) -> Vec<u32> {
        self.distances_avoiding(goal, &[])
    }

    /// [`Graph::distances_to`] through no cell marked in `avoid` (indexed
    /// by cell; shorter or empty means none).
    pub fn distances_avoiding(&self, goal: Cell, avoid: &[bool]) -> Vec<u32> {
        let mut d = vec![FAR; self.free.len()];
        if !self.is_free(goal) {
            return d;
        }
        let mut q = VecDeque::new();
        d[goal as usize] = 0;
        q.push_back(goal);
        while let Some(c) = q.pop_front() {
            let next = d[c as usize] + 1;
            for &n in self.neighbors(c) {
                if d[n as usize] == FAR && !avoid.get(n as usize).copied().unwrap_or(false) {
                    d[n as usize] = next;
                    q.push_back(n);
                }
            }
        }
        d
    }
}

/// Distance tables per goal, kept between steps (goals change seldom).
///
/// At most [`Distances::capacity`] tables are kept; when a new goal finds
/// the cache full, the quarter used longest ago is dropped (not the whole
/// cache: starting again empty made the next step build a table for every
/// robot at once, a 64-robot step's slowest case).
#[derive(Debug, Default, Clone)]
pub struct Distances {
    tables: HashMap<Cell, (Arc<Vec<u32>>, u64)>,
    /// Lookups so far: a table's last use.
    clock: u64,
    /// Tables built so far.
    built: u64,
}

/// Memory the tables may take together (bytes), whatever the graph's size.
const TABLE_BYTES: usize = 16 << 20;
/// Tables kept at least, and at most.
const MIN_TABLES: usize = 128;
const MAX_TABLES: usize = 4096;

impl Distances {
    /// An empty cache.
    pub fn new() -> Distances {
        Distances::default()
    }

    /// How many tables of `graph` the cache keeps: as many as fit in
    /// 16 MiB, within 128 to 4096 (every free cell of the warehouse's
    /// lattice fits).
    pub fn capacity(graph: &Graph) -> usize {
        (TABLE_BYTES / (4 * graph.len().max(1))).clamp(MIN_TABLES, MAX_TABLES)
    }

    /// The table to `goal`, computed on first use.
    pub fn to(&mut self, graph: &Graph, goal: Cell) -> Arc<Vec<u32>> {
        self.clock += 1;
        let now = self.clock;
        if let Some((t, used)) = self.tables.get_mut(&goal) {
            *used = now;
            return t.clone();
        }
        let cap = Distances::capacity(graph);
        if self.tables.len() >= cap {
            let mut uses: Vec<u64> = self.tables.values().map(|(_, u)| *u).collect();
            let cut = uses.len() / 4;
            let (_, oldest, _) = uses.select_nth_unstable(cut);
            let oldest = *oldest;
            self.tables.retain(|_, (_, u)| *u > oldest);
        }
        self.built += 1;
        let t = Arc::new(graph.distances_to(goal));
        self.tables.insert(goal, (t.clone(), now));
        t
    }

    /// Tables built so far (each a breadth-first search of the graph).
    pub fn built(&self) -> u64 {
        self.built
    }

    /// Tables held now.
    pub fn len(&self) -> usize {
        self.tables.len()
    }

    /// Whether no table is held.
    pub fn is_empty(&self) -> bool {
        self.tables.is_empty()
    }

    /// Forget every table (the graph changed: a door opened or closed).
    pub fn clear(&mut self) {
        self.tables.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wall_splits_the_lattice_and_a_gap_joins_it() {
        // 4 m × 2 m, a wall at x = 2 with a gap at y ∈ [1.2, 1.8].
        let g = Graph::build([0.0, 0.0], [4.0, 2.0], 0.5, |p| {
            !(1.8..2.2).contains(&p[0]) || (1.2..1.8).contains(&p[1])
        });
        let a = g.cell_at([0.25, 0.25]).unwrap();
        let b = g.cell_at([3.75, 0.25]).unwrap();
        let d = g.distances_to(b);
        assert!(d[a as usize] != FAR, "the gap joins the halves");
        // Through the gap: further than the straight 7 hops.
        assert!(d[a as usize] > 7, "{}", d[a as usize]);
        let closed = Graph::build([0.0, 0.0], [4.0, 2.0], 0.5, |p| !(1.8..2.2).contains(&p[0]));
        let d = closed.distances_to(b);
        assert_eq!(d[a as usize], FAR);
    }

    #[test]
    fn a_point_in_a_blocked_cell_belongs_to_the_nearest_free_one() {
        let g = Graph::build([0.0, 0.0], [3.0, 3.0], 1.0, |p| p[0] < 2.0);
        let c = g.cell_at([2.2, 1.5]).unwrap();
        assert_eq!(g.center(c), [1.5, 1.5]);
        assert!(g.cell_at([-5.0, 1.0]).is_none());
    }

    #[test]
    fn a_full_cache_drops_the_tables_used_longest_ago() {
        // 200 m × 100 m at 0.5 m: 80 000 cells of 320 kB tables.
        let g = Graph::build([0.0, 0.0], [200.0, 100.0], 0.5, |_| true);
        let cap = Distances::capacity(&g);
        assert_eq!(cap, 128, "80 000 cells: 16 MiB holds 52, the floor is 128");
        let mut d = Distances::new();
        let keep = 7 as Cell;
        for goal in 0..cap as Cell {
            d.to(&g, goal);
            d.to(&g, keep);
        }
        assert_eq!(d.built(), cap as u64);
        // One more goal: a quarter goes, the table in use stays.
        d.to(&g, cap as Cell);
        assert!(d.len() <= cap - cap / 4 + 1, "held {}", d.len());
        let built = d.built();
        d.to(&g, keep);
        assert_eq!(d.built(), built, "the table used last was kept");
        d.to(&g, 0);
        assert_eq!(d.built(), built + 1, "the table used first was dropped");
    }
}
