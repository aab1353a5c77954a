//! Direction leases for one-lane aisles and dead-end bays.
//!
//! A **segment** is a chain of cells one robot wide (every cell with at
//! most two neighbours) of at least two cells:
//!
//! - a **corridor** when both ends open onto wider floor (its *mouths*)
//!   and going round it is more than [`BYPASS_HOPS`] hops longer than
//!   going through (else it is a bulge two robots can pass round);
//! - a **bay** when one end leads nowhere.
//!
//! Two robots that meet head-on inside a segment cannot pass: one has to
//! back out. A lease is all or nothing, so they never meet there:
//!
//! - a corridor's lease runs in one direction, taken by the robots inside
//!   (their direction from their goal): robots may follow them in from the
//!   same end (a convoy), nobody enters from the other end; robots inside
//!   going both ways close both ends;
//! - a free corridor is leased to the highest-priority robot waiting at a
//!   mouth to enter (ties: rank), and its other end is closed that step;
//! - a robot waiting at the closed end with a higher priority than every
//!   robot waiting to follow the convoy closes the open end too: the
//!   convoy drains and the lease turns (no robot waits for ever behind a
//!   stream going the other way, as priorities grow while robots wait);
//! - a bay is one robot's at a time: a robot in it on its way, at work or
//!   that cannot be pushed closes its mouth (a robot parked in a bay does
//!   not: a robot that needs the bay pushes it on).
//!
//! Leases are computed, like the step, from the snapshot every agent
//! shares: there is nothing to hand over. A dead agent's robot is an
//! obstacle nobody pushes: it holds no lease (its future ones are
//! released), and the cells it stands on stay blocked for as long as the
//! world shows it there. Which robots count at all is the caller's
//! fencing (the agents drop a peer whose task was moved on under a newer
//! ballot: docs/traffic.md).

use crate::graph::{Cell, Graph, FAR};
use crate::pibt::Mover;
use std::collections::VecDeque;
use std::sync::Arc;

/// No segment.
pub const NO_SEGMENT: u32 = u32::MAX;
/// A one-lane chain whose way round is at most this many hops longer than
/// the way through is a bulge, not a corridor.
pub const BYPASS_HOPS: u32 = 3;

/// A room's capacity: one robot on its way or at work for this many of
/// its cells (the rest is room to pass and to turn).
pub const ROOM_CELLS_PER_ROBOT: usize = 3;
/// A side of a corridor is a room when it holds at most this share of the
/// graph's free cells (two halls of a size are not rooms of each other).
pub const ROOM_SHARE: f64 = 1.0 / 3.0;

/// The cells behind a corridor or doorway that is their only way in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Room {
    /// The segment that leads in.
    pub door: u32,
    /// Which of its ends (0 first, 1 last) opens into the room.
    pub inner: usize,
    /// The room's cells (the segment's not included).
    pub cells: Vec<Cell>,
    /// Robots on their way or at work it admits at once (the segment's
    /// included).
    pub capacity: usize,
}

/// A one-lane chain of cells.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Segment {
    /// Its cells from one end to the other.
    pub cells: Vec<Cell>,
    /// The cells outside its first and its last end (`None`: that end
    /// leads nowhere).
    pub mouths: [Option<Cell>; 2],
    /// The cells next to each mouth (outside the segment): where robots
    /// wait to come in.
    pub beside: [Vec<Cell>; 2],
}

impl Segment {
    /// True for a bay (one end leads nowhere).
    pub fn is_bay(&self) -> bool {
        self.mouths.iter().any(|m| m.is_none())
    }
}

/// The segments of one graph.
#[derive(Debug, Clone, Default)]
pub struct Segments {
    list: Vec<Segment>,
    rooms: Vec<Room>,
    /// Per cell: its room, or [`NO_SEGMENT`].
    room_of: Vec<u32>,
    /// Per cell: its segment, or [`NO_SEGMENT`] (shared with each step's
    /// [`Entries`]).
    of: Arc<Vec<u32>>,
    /// Per cell: its place in its segment's `cells`.
    place: Vec<u32>,
}

/// Which entries are closed this step.
#[derive(Debug, Clone, Default)]
pub struct Entries {
    /// `(mouth, end)`: robots on the mouth may not drive onto the end
    /// cell (the segment is leased the other way, or to another robot).
    closed: Vec<(Cell, Cell)>,
    /// Per mover: inside a segment on its way (it goes before anyone
    /// outside: the segment drains instead of being plugged at its mouth
    /// by a robot waiting to come in).
    pub draining: Vec<bool>,
    /// `(mouth, end)`: the outer entries of rooms' doors. Nobody is pushed
    /// in there (it would only have to come out again past the robots
    /// waiting to go in); a robot enters only on its own way in.
    no_push: Vec<(Cell, Cell)>,
}

impl Entries {
    /// No entry closed.
    pub fn open() -> Entries {
        Entries::default()
    }

    /// Whether a robot on `from` may drive to `to`.
    pub fn may_enter(&self, from: Cell, to: Cell) -> bool {
        !self.closed.contains(&(from, to))
    }

    /// Whether a robot pushed from `from` to `to` would be pushed into a
    /// room's door.
    pub fn no_push(&self, from: Cell, to: Cell) -> bool {
        self.no_push.contains(&(from, to))
    }

    /// The closed entries, `(mouth, end)`.
    pub fn closed(&self) -> &[(Cell, Cell)] {
        &self.closed
    }
}

impl Segments {
    /// The one-lane corridors and bays of `g`.
    pub fn of_graph(g: &Graph) -> Segments {
        let n = g.len();
        let narrow: Vec<bool> = (0..n as Cell)
            .map(|c| g.is_free(c) && g.neighbors(c).len() <= 2)
            .collect();
        let narrow_nb = |c: Cell| -> Vec<Cell> {
            g.neighbors(c)
                .iter()
                .copied()
                .filter(|x| narrow[*x as usize])
                .collect()
        };
        let mut seen = vec![false; n];
        let mut of = vec![NO_SEGMENT; n];
        let mut out = Segments {
            list: Vec::new(),
            rooms: Vec::new(),
            room_of: vec![NO_SEGMENT; n],
            of: Arc::new(Vec::new()),
            place: vec![0; n],
        };
        for start in 0..n as Cell {
            if !narrow[start as usize] || seen[start as usize] {
                continue;
            }
            // The chain's component.
            let mut comp = vec![start];
            seen[start as usize] = true;
            let mut i = 0;
            while i < comp.len() {
                for x in narrow_nb(comp[i]) {
                    if !seen[x as usize] {
                        seen[x as usize] = true;
                        comp.push(x);
                    }
                }
                i += 1;
            }
            // One cell between two opposite neighbours (a doorway through
            // a wall) is a segment too; another lone cell (a corner) is not.
            let doorway = comp.len() == 1 && {
                let nb = g.neighbors(start);
                nb.len() == 2 && {
                    let (a, b, c) = (g.center(nb[0]), g.center(nb[1]), g.center(start));
                    ((a[0] - c[0]) + (b[0] - c[0])).abs() < 1e-3
                        && ((a[1] - c[1]) + (b[1] - c[1])).abs() < 1e-3
                }
            };
            if comp.len() < 2 && !doorway {
                continue;
            }
            // Walk it from an end (a ring has none: no segment).
            let Some(&end) = comp.iter().min_by_key(|c| (narrow_nb(**c).len(), **c)) else {
                continue;
            };
            if narrow_nb(end).len() >= 2 {
                continue;
            }
            let mut cells = vec![end];
            let mut prev = None;
            let mut cur = end;
            while let Some(nx) = narrow_nb(cur).into_iter().find(|x| Some(*x) != prev) {
                if cells.contains(&nx) {
                    break;
                }
                cells.push(nx);
                prev = Some(cur);
                cur = nx;
            }
            if cells.len() != comp.len() {
                continue;
            }
            let mouth = |c: Cell| {
                g.neighbors(c)
                    .iter()
                    .copied()
                    .find(|x| !narrow[*x as usize])
            };
            let last = cells[cells.len() - 1];
            let mouths = if doorway {
                let nb = g.neighbors(start);
                [Some(nb[0]), Some(nb[1])]
            } else {
                [mouth(cells[0]), mouth(last)]
            };
            match mouths {
                [None, None] => continue,
                [Some(a), Some(b)] => {
                    // A bulge robots can go round is no corridor.
                    let mut avoid = vec![false; n];
                    for &c in &cells {
                        avoid[c as usize] = true;
                    }
                    let round = bfs_avoiding(g, a, b, &avoid);
                    let through = cells.len() as u32 + 1;
                    if round != FAR && round <= through + BYPASS_HOPS {
                        continue;
                    }
                }
                _ => {}
            }
            let id = out.list.len() as u32;
            for (k, &c) in cells.iter().enumerate() {
                of[c as usize] = id;
                out.place[c as usize] = k as u32;
            }
            let beside = mouths.map(|m| {
                m.map(|m| {
                    g.neighbors(m)
                        .iter()
                        .copied()
                        .filter(|x| !cells.contains(x))
                        .collect()
                })
                .unwrap_or_default()
            });
            out.list.push(Segment {
                cells,
                mouths,
                beside,
            });
        }
        out.of = Arc::new(of);
        out.find_rooms(g);
        out
    }

    /// The rooms behind corridors that are their only way in.
    fn find_rooms(&mut self, g: &Graph) {
        let n = g.len();
        let free = g.free_cells().max(1);
        for (s, seg) in self.list.iter().enumerate() {
            let [Some(a), Some(b)] = seg.mouths else {
                continue;
            };
            let mut avoid = vec![false; n];
            for &c in &seg.cells {
                avoid[c as usize] = true;
            }
            // Both sides, each reached from its mouth without the segment.
            let sides = [a, b].map(|m| reach_avoiding(g, m, &avoid));
            if sides[0].contains(&b) {
                continue; // there is a way round: no room
            }
            let inner = usize::from(sides[1].len() < sides[0].len());
            let cells = sides[inner].clone();
            // A room is floor (some cell with three neighbours or more),
            // not more one-lane chains (the adversarial suite's aisles),
            // with room for at least two robots, on the small side.
            let open_floor = cells.iter().any(|c| g.neighbors(*c).len() >= 3);
            if !open_floor
                || cells.len() < 2 * ROOM_CELLS_PER_ROBOT
                || cells.len() as f64 > free as f64 * ROOM_SHARE
                || cells
                    .iter()
                    .any(|c| self.room_of[*c as usize] != NO_SEGMENT)
            {
                continue;
            }
            let id = self.rooms.len() as u32;
            for &c in &cells {
                self.room_of[c as usize] = id;
            }
            self.rooms.push(Room {
                door: s as u32,
                inner,
                capacity: (cells.len() / ROOM_CELLS_PER_ROBOT).max(1),
                cells,
            });
        }
    }

    /// The rooms (behind a corridor or doorway that is their only way in).
    pub fn rooms(&self) -> &[Room] {
        &self.rooms
    }

    /// Every segment.
    pub fn list(&self) -> &[Segment] {
        &self.list
    }

    /// The segment `c` lies in.
    pub fn segment_of(&self, c: Cell) -> Option<u32> {
        self.of
            .get(c as usize)
            .copied()
            .filter(|s| *s != NO_SEGMENT)
    }

    /// This step's closed entries for `movers` (`dist[k]`: mover `k`'s
    /// distance table, `held`: `(cell, mover)` for cells a body reaches
    /// into beyond its own).
    pub fn entries(
        &self,
        movers: &[Mover],
        dist: &[Arc<Vec<u32>>],
        held: &[(Cell, usize)],
    ) -> Entries {
        let mut e = Entries {
            closed: Vec::new(),
            draining: vec![false; movers.len()],
            no_push: Vec::new(),
        };
        for room in &self.rooms {
            let seg = &self.list[room.door as usize];
            let outer = 1 - room.inner;
            let end = if outer == 0 {
                seg.cells[0]
            } else {
                seg.cells[seg.cells.len() - 1]
            };
            if let Some(m) = seg.mouths[outer] {
                e.no_push.push((m, end));
            }
        }
        if self.list.is_empty() {
            // Nothing to lease: no entry is closed.
            return e;
        }
        // Who is in which segment, at which place.
        let mut inside: Vec<Vec<(usize, u32)>> = vec![Vec::new(); self.list.len()];
        let mut put = |c: Cell, k: usize| {
            if let Some(s) = self.segment_of(c) {
                let v = &mut inside[s as usize];
                if !v.iter().any(|(j, _)| *j == k) {
                    v.push((k, self.place[c as usize]));
                }
            }
        };
        for (k, m) in movers.iter().enumerate() {
            put(m.at, k);
        }
        for &(c, k) in held {
            put(c, k);
        }
        let d = |k: usize, c: Cell| dist[k].get(c as usize).copied().unwrap_or(FAR);
        // Rooms at capacity: their door's outer end is closed, and nobody
        // waits there for a lease.
        let mut full = vec![None; self.list.len()];
        for (r, room) in self.rooms.iter().enumerate() {
            let busy = |m: &Mover| !m.movable || m.at != m.goal;
            let within = |c: Cell| {
                self.room_of.get(c as usize) == Some(&(r as u32))
                    || self.segment_of(c) == Some(room.door)
            };
            let mut counted = vec![false; movers.len()];
            for (k, m) in movers.iter().enumerate() {
                counted[k] = busy(m) && within(m.at);
            }
            for &(c, k) in held {
                if busy(&movers[k]) && within(c) {
                    counted[k] = true;
                }
            }
            if counted.iter().filter(|c| **c).count() >= room.capacity {
                full[room.door as usize] = Some(1 - room.inner);
            }
        }
        for (s, seg) in self.list.iter().enumerate() {
            let s32 = s as u32;
            let first = seg.cells[0];
            let last = seg.cells[seg.cells.len() - 1];
            // Closes the end `i` (0 first, 1 last) to robots on its mouth.
            let ends = [first, last];
            let close = |e: &mut Entries, i: usize| {
                if let Some(m) = seg.mouths[i] {
                    if !e.closed.contains(&(m, ends[i])) {
                        e.closed.push((m, ends[i]));
                    }
                }
            };
            for &(k, _) in &inside[s] {
                let m = &movers[k];
                e.draining[k] |= m.movable && m.at != m.goal;
            }
            // Robots waiting at or beside a mouth to come in: the best
            // (priority, rank) by end.
            let mut waiting: [Option<(f64, u32)>; 2] = [None, None];
            if let Some(outer) = full[s] {
                close(&mut e, outer);
            }
            for (end, (mouth, cell)) in seg.mouths.iter().zip([first, last]).enumerate() {
                let Some(mouth) = *mouth else { continue };
                if full[s] == Some(end) {
                    continue;
                }
                for (k, m) in movers.iter().enumerate() {
                    let near = m.at == mouth || seg.beside[end].contains(&m.at);
                    if near && m.movable && d(k, cell) < d(k, m.at) {
                        let w = (m.priority, m.rank);
                        if waiting[end].is_none_or(|b| better(w, b)) {
                            waiting[end] = Some(w);
                        }
                    }
                }
            }
            if seg.is_bay() {
                let holder = inside[s]
                    .iter()
                    .any(|&(k, _)| !movers[k].movable || movers[k].at != movers[k].goal);
                if holder {
                    close(&mut e, 0);
                    close(&mut e, 1);
                }
                continue;
            }
            // Directions of the robots on their way inside: 0 towards the
            // first end, 1 towards the last.
            let mut ways = [false; 2];
            for &(k, at) in &inside[s] {
                let m = &movers[k];
                if !m.movable || m.at == m.goal {
                    continue;
                }
                let way = match self.segment_of(m.goal) {
                    Some(g) if g == s32 => {
                        let gp = self.place[m.goal as usize];
                        (gp != at).then_some(usize::from(gp > at))
                    }
                    _ => {
                        // Out by the mouth nearer its goal.
                        let at_mouth = |i: usize| seg.mouths[i].map_or(FAR, |c| d(k, c));
                        let (a, b) = (at_mouth(0), at_mouth(1));
                        (a != b).then_some(usize::from(b < a))
                    }
                };
                match way {
                    Some(w) => ways[w] = true,
                    None => ways = [true, true],
                }
            }
            // Way 1 (towards the last end) enters at the first end (0).
            let entry = [1, 0];
            match ways {
                [true, true] => {
                    close(&mut e, 0);
                    close(&mut e, 1);
                }
                [false, false] => {
                    // Free: leased to the best robot waiting to come in.
                    match waiting {
                        [Some(a), Some(b)] => close(&mut e, if better(a, b) { 1 } else { 0 }),
                        [Some(_), None] => close(&mut e, 1),
                        [None, Some(_)] => close(&mut e, 0),
                        [None, None] => {}
                    }
                }
                [a, _] => {
                    // One way: a robot going it may follow in from its
                    // entry end; the far end is closed.
                    let way = usize::from(!a);
                    close(&mut e, entry[1 - way]);
                    // The far end's waiter outranks every follower: drain.
                    let (follow_end, far_end) = if way == 1 { (0, 1) } else { (1, 0) };
                    if let Some(w) = waiting[far_end] {
                        if waiting[follow_end].is_none_or(|f| better(w, f)) {
                            close(&mut e, entry[way]);
                        }
                    }
                }
            }
        }
        e
    }
}

/// Higher priority first, then the lower rank.
fn better(a: (f64, u32), b: (f64, u32)) -> bool {
    a.0 > b.0 || (a.0 == b.0 && a.1 < b.1)
}

/// The cells reached from `a` through no cell in `avoid`.
fn reach_avoiding(g: &Graph, a: Cell, avoid: &[bool]) -> Vec<Cell> {
    let mut seen = vec![false; g.len()];
    seen[a as usize] = true;
    let mut out = vec![a];
    let mut i = 0;
    while i < out.len() {
        for &x in g.neighbors(out[i]) {
            if !seen[x as usize] && !avoid[x as usize] {
                seen[x as usize] = true;
                out.push(x);
            }
        }
        i += 1;
    }
    out
}

/// Hops from `a` to `b` through no cell in `avoid`.
fn bfs_avoiding(g: &Graph, a: Cell, b: Cell, avoid: &[bool]) -> u32 {
    let mut d = vec![FAR; g.len()];
    d[a as usize] = 0;
    let mut q = VecDeque::from([a]);
    while let Some(c) = q.pop_front() {
        if c == b {
            return d[c as usize];
        }
        for &x in g.neighbors(c) {
            if d[x as usize] == FAR && !avoid[x as usize] {
                d[x as usize] = d[c as usize] + 1;
                q.push_back(x);
            }
        }
    }
    FAR
}
