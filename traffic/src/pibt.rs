//! One synchronous step of PIBT (priority inheritance with backtracking,
//! Okumura et al., 2019): every robot picks its next cell, highest
//! priority first, preferring cells closer to its goal; a robot that wants
//! a cell someone stands on lends that someone its priority and pushes it
//! on first; a pushed robot that finds no way out makes its pusher try the
//! next cell. Deterministic: the same movers give the same cells, so every
//! agent computes the same step.
//!
//! The guarantee (with priorities that grow while a robot is away from its
//! goal): on a graph where every edge lies on a cycle, every robot reaches
//! its goal in finite time. Fixed robots (pinned at work, dead, latched)
//! and people's reserved cells are holes in the graph; where they cut it,
//! the guarantee is for the part each robot is in, and [`crate::Traffic`]
//! falls back on a joint search when progress stops.

use crate::graph::{Cell, Distances, Graph, FAR};
use crate::lease::Entries;
use std::sync::Arc;

/// No agent / no cell.
const NONE: u32 = u32::MAX;

/// A robot as the step sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Mover {
    /// Stable tie-break, smaller first at equal priority (the robot's index
    /// in the scenario).
    pub rank: u32,
    /// The cell it stands on.
    pub at: Cell,
    /// The cell it is heading for (its own cell when it has nowhere to go).
    pub goal: Cell,
    /// Larger goes first.
    pub priority: f64,
    /// False: it stays where it is and cannot be pushed (working at a
    /// shelf, latched, its agent dead).
    pub movable: bool,
}

/// Scratch state of one step.
struct Step<'a> {
    graph: &'a Graph,
    movers: &'a [Mover],
    dist: Vec<Arc<Vec<u32>>>,
    /// Mover standing on a cell now (the first one, if several).
    occupant: Vec<u32>,
    /// Mover that reserved a cell for the next step.
    reserved: Vec<u32>,
    /// Cells nobody may enter (people's predicted cells).
    forbidden: Vec<bool>,
    /// Cells a mover's body reaches into beyond its own: only it may enter.
    held_by: Vec<u32>,
    /// Segment ends closed by a direction lease.
    entries: Option<&'a Entries>,
    next: Vec<u32>,
    /// Movers whose [`Step::pibt`] call is on the stack: not to be pushed
    /// again (without following, a robot pushes before it reserves a cell,
    /// and four robots on a 2 × 2 block each wanting the next cell round
    /// pushed each other for ever: a stack overflow at 64 robots).
    busy: Vec<bool>,
    /// Classic PIBT: a robot may follow into a cell its occupant leaves in
    /// the same step. Off: it pushes the occupant on and waits a step
    /// (bodies that move at their own pace never meet in a cell).
    follow: bool,
}

/// The next cell of every mover, in the order given. `forbidden` cells
/// (a person's present and predicted cells) are never entered; a robot
/// already on one leaves it if it can.
pub fn step(
    graph: &Graph,
    cache: &mut Distances,
    movers: &[Mover],
    forbidden: &[Cell],
) -> Vec<Cell> {
    let dist: Vec<Arc<Vec<u32>>> = movers.iter().map(|m| cache.to(graph, m.goal)).collect();
    step_with(
        graph,
        &dist,
        movers,
        Rules {
            forbidden,
            follow: true,
            ..Rules::default()
        },
    )
}

/// What constrains a step besides the graph and the movers.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rules<'a> {
    /// Cells nobody enters (a person's present and predicted cells); a
    /// robot already on one leaves it if it can.
    pub forbidden: &'a [Cell],
    /// `preset[i]`: the cell mover `i` goes to, decided beforehand (e.g. by
    /// a joint search): nobody else takes those cells, pushes those movers
    /// or swaps with them.
    pub preset: &'a [Option<Cell>],
    /// `(cell, mover)`: a cell the mover's body reaches into although it
    /// stands on another (between two cells); nobody else enters it.
    pub held: &'a [(Cell, usize)],
    /// Segment ends closed to robots outside by a direction lease.
    pub entries: Option<&'a Entries>,
    /// Classic PIBT: a robot may follow into a cell its occupant leaves in
    /// the same step.
    pub follow: bool,
}

/// [`step`] with each mover's distance table given (`dist[i]`, e.g. one
/// that routes round people) and the [`Rules`] of the step.
pub fn step_with(
    graph: &Graph,
    dist: &[Arc<Vec<u32>>],
    movers: &[Mover],
    rules: Rules<'_>,
) -> Vec<Cell> {
    let Rules {
        forbidden,
        preset,
        held,
        entries,
        follow,
    } = rules;
    let n = graph.len();
    let mut s = Step {
        graph,
        movers,
        dist: dist.to_vec(),
        occupant: vec![NONE; n],
        reserved: vec![NONE; n],
        forbidden: vec![false; n],
        held_by: vec![NONE; n],
        entries,
        next: vec![NONE; movers.len()],
        busy: vec![false; movers.len()],
        follow,
    };
    for &(c, i) in held {
        if let Some(h) = s.held_by.get_mut(c as usize) {
            *h = i as u32;
        }
    }
    for &c in forbidden {
        if let Some(f) = s.forbidden.get_mut(c as usize) {
            *f = true;
        }
    }
    for (i, m) in movers.iter().enumerate() {
        if let Some(o) = s.occupant.get_mut(m.at as usize) {
            if *o == NONE {
                *o = i as u32;
            }
        }
    }
    // Fixed robots hold their cells first, preset moves are made.
    for (i, m) in movers.iter().enumerate() {
        let c = match preset.get(i).copied().flatten() {
            Some(c) => c,
            None if !m.movable => m.at,
            None => continue,
        };
        s.next[i] = c;
        if let Some(r) = s.reserved.get_mut(c as usize) {
            *r = i as u32;
        }
    }
    let mut order: Vec<usize> = (0..movers.len()).collect();
    order.sort_by(|&a, &b| {
        movers[b]
            .priority
            .total_cmp(&movers[a].priority)
            .then(movers[a].rank.cmp(&movers[b].rank))
    });
    for i in order {
        if s.next[i] == NONE {
            s.pibt(i, None);
        }
    }
    s.next
}

impl Step<'_> {
    fn d(&self, i: usize, c: Cell) -> u32 {
        self.dist[i].get(c as usize).copied().unwrap_or(FAR)
    }

    /// Candidate cells of `i`: its neighbours and its own cell, closest to
    /// its goal first; at equal distance an empty cell before an occupied
    /// one, then the lower cell index.
    fn candidates(&self, i: usize, pushed: bool) -> Vec<Cell> {
        let at = self.movers[i].at;
        let mut c: Vec<Cell> = self.graph.neighbors(at).to_vec();
        c.push(at);
        // Without following, a pushed robot that picks an occupied cell
        // does not clear its own: empty cells first.
        let empty_first = pushed && !self.follow;
        c.sort_by_key(|&v| {
            let occupied = self.occupant[v as usize] != NONE && v != at;
            (empty_first && occupied, self.d(i, v), occupied, v)
        });
        c
    }

    fn take(&mut self, i: usize, c: Cell) {
        self.next[i] = c;
        if let Some(r) = self.reserved.get_mut(c as usize) {
            *r = i as u32;
        }
    }

    /// Finds a next cell for `i`, pushed by `parent` (whose cell it may not
    /// take: no swaps). False when `i` has to stay.
    fn pibt(&mut self, i: usize, parent: Option<usize>) -> bool {
        self.busy[i] = true;
        let moved = self.pibt_inner(i, parent);
        self.busy[i] = false;
        moved
    }

    fn pibt_inner(&mut self, i: usize, parent: Option<usize>) -> bool {
        let at = self.movers[i].at;
        for v in self.candidates(i, parent.is_some()) {
            if (v as usize) >= self.reserved.len() || self.reserved[v as usize] != NONE {
                continue;
            }
            if let Some(p) = parent {
                if v == self.movers[p].at {
                    continue;
                }
            }
            if self.forbidden[v as usize] && v != at {
                continue;
            }
            if self.entries.is_some_and(|e| !e.may_enter(at, v)) {
                continue;
            }
            // Pushed into a room's door, not on its own way in: no.
            if parent.is_some()
                && self.d(i, v) >= self.d(i, at)
                && self.entries.is_some_and(|e| e.no_push(at, v))
            {
                continue;
            }
            let h = self.held_by[v as usize];
            if h != NONE && h as usize != i && v != at {
                continue;
            }
            let o = self.occupant[v as usize];
            if o != NONE && o as usize != i && self.next[o as usize] == at {
                // Its occupant is already coming to our cell: a swap.
                continue;
            }
            if v == at && (parent.is_some() || self.forbidden[v as usize]) {
                // Staying is the fallback, not a choice, when pushed or
                // standing where a person is about to be.
                continue;
            }
            let occupied = o != NONE && o as usize != i;
            if occupied && !self.follow {
                // Push the occupant on and wait here for the cell.
                let moving = match self.next[o as usize] {
                    NONE if self.busy[o as usize] => false,
                    NONE => self.pibt(o as usize, Some(i)),
                    n => n != v,
                };
                if !moving {
                    continue;
                }
                if self.reserved[at as usize] == NONE || self.reserved[at as usize] == i as u32 {
                    self.take(i, at);
                    return true;
                }
                continue;
            }
            self.take(i, v);
            if occupied
                && self.next[o as usize] == NONE
                && (self.busy[o as usize] || !self.pibt(o as usize, Some(i)))
            {
                continue;
            }
            return true;
        }
        if self
            .reserved
            .get(at as usize)
            .is_some_and(|r| *r == NONE || *r == i as u32)
        {
            self.take(i, at);
        } else {
            // Someone already took our cell (two robots on one cell, or a
            // failed push): stay anyway; the gate keeps the bodies apart.
            self.next[i] = at;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open(w: f32, h: f32) -> Graph {
        Graph::build([0.0, 0.0], [w, h], 1.0, |_| true)
    }

    fn cell(g: &Graph, x: f32, y: f32) -> Cell {
        g.cell_at([x, y]).unwrap()
    }

    fn m(rank: u32, at: Cell, goal: Cell, priority: f64) -> Mover {
        Mover {
            rank,
            at,
            goal,
            priority,
            movable: true,
        }
    }

    #[test]
    fn no_two_robots_take_one_cell_and_none_swap() {
        // A corridor 5 × 1: two robots head-on.
        let g = open(5.0, 1.0);
        let mut cache = Distances::new();
        let a = m(0, cell(&g, 1.5, 0.5), cell(&g, 4.5, 0.5), 2.0);
        let b = m(1, cell(&g, 2.5, 0.5), cell(&g, 0.5, 0.5), 1.0);
        let next = step(&g, &mut cache, &[a.clone(), b.clone()], &[]);
        assert_ne!(next[0], next[1]);
        assert!(!(next[0] == b.at && next[1] == a.at), "a swap");
        // The higher priority goes on, the other is pushed back.
        assert_eq!(next[0], b.at);
        assert_eq!(next[1], cell(&g, 3.5, 0.5));
    }

    /// Four robots on a full 2 × 2 block, each wanting the next cell
    /// round: without following nobody can move, and the step says so
    /// (it used to push round the ring for ever and overflow the stack).
    #[test]
    fn a_ring_of_robots_each_pushing_the_next_waits_instead_of_recursing_for_ever() {
        let g = open(2.0, 2.0);
        let ring = [
            cell(&g, 0.5, 0.5),
            cell(&g, 1.5, 0.5),
            cell(&g, 1.5, 1.5),
            cell(&g, 0.5, 1.5),
        ];
        let movers: Vec<Mover> = (0..4)
            .map(|k| m(k as u32, ring[k], ring[(k + 1) % 4], 10.0 - k as f64))
            .collect();
        let mut cache = Distances::new();
        let dist: Vec<Arc<Vec<u32>>> = movers.iter().map(|m| cache.to(&g, m.goal)).collect();
        let next = step_with(
            &g,
            &dist,
            &movers,
            Rules {
                follow: false,
                ..Rules::default()
            },
        );
        assert_eq!(next, ring.to_vec(), "someone moved into a cell being left");
        // Textbook PIBT (following) turns the ring.
        let turned = step(&g, &mut cache, &movers, &[]);
        let want: Vec<Cell> = (0..4).map(|k| ring[(k + 1) % 4]).collect();
        assert_eq!(turned, want);
    }

    #[test]
    fn a_fixed_robot_is_never_pushed_and_forbidden_cells_are_left() {
        let g = open(3.0, 3.0);
        let mut cache = Distances::new();
        let mut blocker = m(1, cell(&g, 1.5, 1.5), cell(&g, 1.5, 1.5), 0.0);
        blocker.movable = false;
        let a = m(0, cell(&g, 0.5, 1.5), cell(&g, 2.5, 1.5), 5.0);
        let next = step(&g, &mut cache, &[a.clone(), blocker.clone()], &[]);
        assert_eq!(next[1], blocker.at);
        assert_ne!(next[0], blocker.at);
        // A robot on a person's cell moves off it.
        let idle = m(2, cell(&g, 0.5, 0.5), cell(&g, 0.5, 0.5), 0.0);
        let next = step(&g, &mut cache, std::slice::from_ref(&idle), &[idle.at]);
        assert_ne!(next[0], idle.at);
    }
}
