//! Fleet traffic, decentralised like the allocation: every agent builds the
//! same [`Graph`] of the free space from the scenario and, at each traffic
//! step, computes the same next cell for every robot from the same inputs
//! (the world's positions, each agent's published goal and priority, the
//! people the world shows). Each agent then drives only its own robot to
//! its cell; the safety gate stays the last word on every command.
//!
//! - [`graph`]: cells about a robot's footprint, edges a robot can drive,
//!   breadth-first distance tables per goal.
//! - [`pibt`]: one PIBT step (priority inheritance with backtracking).
//! - [`lease`]: one-lane corridors and bays, and the all-or-nothing
//!   direction leases that keep robots from meeting head-on in them.
//! - [`Traffic`]: the stateful planner an agent keeps: people's predicted
//!   cells become cells nobody enters, and when a robot has made no progress
//!   for [`STALL_STEPS`] steps the robots it waits for (the wait-for cycle,
//!   or the chain ending at a robot that cannot move) are moved by a
//!   complete breadth-first search over their joint cells instead of
//!   waiting.
//!
//! Plain logic, no I/O, no clock: the caller passes everything in.

pub mod graph;
pub mod lease;
pub mod pibt;

pub use graph::{Cell, Distances, Graph, FAR};
pub use lease::{Entries, Segment, Segments};
pub use pibt::Mover;

use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::collections::VecDeque;

/// Steps without getting closer to its goal before a robot is stalled.
pub const STALL_STEPS: u64 = 6;
/// Robots a joint search moves at most.
pub const SEARCH_ROBOTS: usize = 3;
/// Joint configurations a search expands at most.
pub const SEARCH_BUDGET: usize = 1_500;
/// Joint searches per step at most (the highest-priority stalled robots).
pub const SEARCHES_PER_STEP: usize = 1;
/// How far ahead a person's path is reserved (s), and at which instants.
pub const PERSON_HORIZON_S: [f32; 4] = [0.0, 0.5, 1.0, 1.5];
/// How far back along their path a walking person's way is kept clear, at
/// which instants (s): where they would be, had they turned round now.
pub const PERSON_TURN_S: [f32; 3] = [0.5, 1.0, 1.5];
/// Added to the priority of a robot inside a one-lane segment on its way.
pub const DRAIN_BOOST: f64 = 1.0e9;
/// Robots closer than this to a person or to a robot that cannot be
/// pushed (m) route round their cells.
pub const NEAR_PERSON_M: f32 = 4.0;
/// Clearance around a person's predicted position within which a cell's
/// centre is reserved for them (m, beyond the person's radius).
pub const PERSON_CLEARANCE_M: f32 = 0.45;
/// A robot that has not got closer to its goal for this many steps while
/// a person comes at it along its way (or stands in its way) holds its
/// cell instead of backing out ahead of them ([`Traffic::step`]).
pub const HOLD_STEPS: u64 = 4;
/// How near such a person is (m, centre to centre).
pub const HOLD_NEAR_M: f32 = 3.0;
/// A person slower than this (m/s) is standing.
const STANDING_MPS: f32 = 0.1;

/// A robot as an agent reports it for a step.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Stable tie-break (index in the scenario's robot list).
    pub rank: u32,
    /// Position from the world's snapshot.
    pub pos: [f32; 2],
    /// Where it is heading; `None` to stay.
    pub goal: Option<[f32; 2]>,
    /// Larger goes first.
    pub priority: f64,
    /// False: not to be pushed (at work, latched, agent gone).
    pub movable: bool,
}

/// A person as the world shows them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Person {
    pub pos: [f32; 2],
    pub vel: [f32; 2],
    pub radius: f32,
}

/// What one robot is told for this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Advice {
    /// The cell it stands on.
    pub at: Cell,
    /// The cell it may drive to (its own: wait there).
    pub next: Cell,
    /// The centre of `next`.
    pub to: [f32; 2],
    /// True when its own cell is its goal's cell (it may leave the lattice
    /// and drive to the exact goal point).
    pub arrived: bool,
    /// True when the joint search, not PIBT, chose `next`.
    pub searched: bool,
    /// True when it waits at the mouth of a one-lane segment leased the
    /// other way (or to another robot): every cell that would take it
    /// closer to its goal is a closed entry.
    pub leased_out: bool,
}

/// What a joint search must keep clear of.
#[derive(Clone, Copy)]
struct Around<'a> {
    movers: &'a [Mover],
    preset: &'a [Option<Cell>],
    forbidden: &'a [Cell],
    held: &'a [(Cell, usize)],
    entries: &'a Entries,
}

/// What the last step cost, for benches and traces: the searches it ran
/// and the distance tables it built.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepStats {
    /// Tables to goals built (one breadth-first search of the graph each).
    pub tables_built: u64,
    /// Tables round people and unpushable robots built.
    pub around_built: u32,
    /// Joint searches run, those that found no way within the budget, and
    /// the configurations they reached together.
    pub searches: u32,
    pub searches_failed: u32,
    pub search_configs: u32,
}

/// The planner one agent keeps between steps.
#[derive(Debug, Clone)]
pub struct Traffic {
    graph: Graph,
    cache: Distances,
    /// Per rank: best distance to the current goal, the goal, and the step
    /// it was reached at.
    progress: HashMap<u32, (u32, Cell, u64)>,
    steps: u64,
    /// A robot's radius plus a margin (m): the cells it holds.
    footprint: f32,
    /// The graph's one-lane corridors and bays.
    segments: Segments,
    /// Ranks of the robots holding their cell in front of a person.
    holding: HashSet<u32>,
    /// The last step's costs.
    stats: StepStats,
}

/// Default footprint: a 0.3 m robot and 5 cm.
pub const FOOTPRINT_M: f32 = 0.35;

impl Traffic {
    /// A planner over `graph`.
    pub fn new(graph: Graph) -> Traffic {
        Traffic {
            segments: Segments::of_graph(&graph),
            graph,
            cache: Distances::new(),
            progress: HashMap::default(),
            steps: 0,
            footprint: FOOTPRINT_M,
            holding: HashSet::default(),
            stats: StepStats::default(),
        }
    }

    /// The same planner for robots of this footprint radius (m).
    pub fn with_footprint(mut self, radius: f32) -> Traffic {
        self.footprint = radius.max(0.0);
        self
    }

    /// The graph it plans on.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// Replace the graph (a door opened or closed); tables are rebuilt.
    pub fn set_graph(&mut self, graph: Graph) {
        self.segments = Segments::of_graph(&graph);
        self.graph = graph;
        self.cache.clear();
        self.progress.clear();
        self.holding.clear();
    }

    /// Steps computed so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// What the last step cost.
    pub fn last_stats(&self) -> StepStats {
        self.stats
    }

    /// The graph's one-lane corridors and bays.
    pub fn segments(&self) -> &Segments {
        &self.segments
    }

    /// The cells reserved for `people` over [`PERSON_HORIZON_S`].
    pub fn person_cells(&self, people: &[Person]) -> Vec<Cell> {
        self.cells_along(people, &PERSON_HORIZON_S, 1.0)
    }

    /// The cells a walking person would take were they to turn round now
    /// and walk back over [`PERSON_TURN_S`] (a person pacing a line turns
    /// at its ends; a robot that sets off across just behind them is in
    /// their way when they come back). Nobody enters them; a robot already
    /// on one is not pushed out ([`Traffic::step`]).
    pub fn turn_cells(&self, people: &[Person]) -> Vec<Cell> {
        let walking: Vec<Person> = people
            .iter()
            .filter(|p| p.vel[0].hypot(p.vel[1]) >= STANDING_MPS)
            .copied()
            .collect();
        self.cells_along(&walking, &PERSON_TURN_S, -1.0)
    }

    /// The free cells whose centre lies within a person's radius,
    /// [`PERSON_CLEARANCE_M`] and half a cell of where they are at each of
    /// `times` walking `sign` × their velocity.
    fn cells_along(&self, people: &[Person], times: &[f32], sign: f32) -> Vec<Cell> {
        let mut out = HashSet::default();
        let reach = (self.graph.cell_size() / 2.0).ceil() as i32 + 1;
        for p in people {
            for &t in times {
                let q = [
                    p.pos[0] + sign * p.vel[0] * t,
                    p.pos[1] + sign * p.vel[1] * t,
                ];
                let r = p.radius + PERSON_CLEARANCE_M;
                let s = self.graph.cell_size();
                for dy in -reach..=reach {
                    for dx in -reach..=reach {
                        let probe = [q[0] + dx as f32 * s, q[1] + dy as f32 * s];
                        if let Some(c) = self.graph.raw_cell(probe) {
                            let m = self.graph.center(c);
                            if self.graph.is_free(c)
                                && (m[0] - q[0]).hypot(m[1] - q[1]) <= r + s * 0.5
                            {
                                out.insert(c);
                            }
                        }
                    }
                }
            }
        }
        let mut v: Vec<Cell> = out.into_iter().collect();
        v.sort_unstable();
        v
    }

    /// One step for every robot (in the order given); `None` for a robot
    /// off the graph (it is then an obstacle the step does not know).
    pub fn step(&mut self, robots: &[Robot], people: &[Person]) -> Vec<Option<Advice>> {
        self.steps += 1;
        let built = self.cache.built();
        self.stats = StepStats::default();
        let mut movers = Vec::with_capacity(robots.len());
        let mut index = Vec::with_capacity(robots.len());
        for (i, r) in robots.iter().enumerate() {
            let Some(at) = self.graph.cell_at(r.pos) else {
                continue;
            };
            let goal = r
                .goal
                .and_then(|g| self.graph.cell_at(g))
                .filter(|g| self.cache.to(&self.graph, *g)[at as usize] != FAR)
                .unwrap_or(at);
            movers.push(Mover {
                rank: r.rank,
                at,
                goal,
                priority: r.priority,
                movable: r.movable,
            });
            index.push(i);
        }
        let mut forbidden = self.person_cells(people);
        let held = self.held_cells(robots, &index, &movers);
        let base: Vec<std::sync::Arc<Vec<u32>>> = movers
            .iter()
            .map(|m| self.cache.to(&self.graph, m.goal))
            .collect();
        // Direction leases of one-lane corridors and bays.
        let entries = self.segments.entries(&movers, &base, &held);
        // Robots inside a segment on their way go first: they drain it
        // rather than wait for a robot standing at its mouth.
        for (m, d) in movers.iter_mut().zip(&entries.draining) {
            if *d {
                m.priority += DRAIN_BOOST;
            }
        }
        let leased_out: Vec<bool> = movers
            .iter()
            .zip(&base)
            .map(|(m, d)| m.movable && self.leased_out(m, d, &entries))
            .collect();
        // Progress: a robot stalls when its distance has not improved for
        // STALL_STEPS steps (not while it waits for a lease: the robots in
        // the segment are on their way).
        let mut stalled = Vec::new();
        for (k, m) in movers.iter().enumerate() {
            let d = base[k][m.at as usize];
            let e = self
                .progress
                .entry(m.rank)
                .or_insert((d, m.goal, self.steps));
            if e.1 != m.goal || d < e.0 || d == 0 {
                *e = (d, m.goal, self.steps);
            } else if leased_out[k] {
                e.2 = self.steps;
            } else if m.movable && self.steps - e.2 >= STALL_STEPS {
                stalled.push(k);
            }
        }
        // Held back by a person coming along its way: hold the cell (the
        // person's cells no longer push it out) rather than back out ahead
        // of them. An attentive person stops, steps aside and passes; a
        // robot that kept backing out in front of one pacing an aisle was
        // herded up and down it for 17 minutes (soak seed 5).
        let holds: Vec<bool> = movers
            .iter()
            .enumerate()
            .map(|(k, m)| self.holds(m, &base[k], robots[index[k]].pos, people, &forbidden))
            .collect();
        self.holding = movers
            .iter()
            .zip(&holds)
            .filter(|(_, h)| **h)
            .map(|(m, _)| m.rank)
            .collect();
        if holds.iter().any(|h| *h) {
            let mine: HashSet<Cell> = movers
                .iter()
                .zip(&holds)
                .filter(|(_, h)| **h)
                .map(|(m, _)| m.at)
                .collect();
            forbidden.retain(|c| !mine.contains(c));
            stalled.retain(|k| !holds[*k]);
        }
        // Behind a walking person: nobody sets off into the way they
        // would come back by (a robot already there stays; the cells a
        // robot stands on or reaches into are its own).
        let turn = self.turn_cells(people);
        if !turn.is_empty() {
            let taken: HashSet<Cell> = movers
                .iter()
                .map(|m| m.at)
                .chain(held.iter().map(|(c, _)| *c))
                .collect();
            forbidden.extend(turn.into_iter().filter(|c| !taken.contains(c)));
            forbidden.sort_unstable();
            forbidden.dedup();
        }
        stalled.sort_by(|&a, &b| {
            movers[b]
                .priority
                .total_cmp(&movers[a].priority)
                .then(movers[a].rank.cmp(&movers[b].rank))
        });
        // Stalled robots and those they wait for move by joint search;
        // PIBT then moves everyone else around those moves.
        let mut preset: Vec<Option<Cell>> = vec![None; movers.len()];
        let mut searches = 0;
        for s in stalled {
            if preset[s].is_some() || searches == SEARCHES_PER_STEP {
                continue;
            }
            searches += 1;
            self.stats.searches += 1;
            let involved: Vec<usize> = self
                .waiting_for(s, &movers)
                .into_iter()
                .filter(|k| preset[*k].is_none())
                .collect();
            if involved.first() != Some(&s) {
                continue;
            }
            // Beat the best it ever did, not where it was pushed to.
            let best = self.progress.get(&movers[s].rank).map_or(FAR, |p| p.0);
            match self.search(
                s,
                best,
                &involved,
                Around {
                    movers: &movers,
                    preset: &preset,
                    forbidden: &forbidden,
                    held: &held,
                    entries: &entries,
                },
            ) {
                Some(cells) => {
                    for (k, c) in involved.iter().zip(cells) {
                        preset[*k] = Some(c);
                    }
                }
                None => {
                    self.stats.searches_failed += 1;
                    // No way out within the budget: wait another stall
                    // period before searching again.
                    if let Some(p) = self.progress.get_mut(&movers[s].rank) {
                        p.2 = self.steps;
                    }
                }
            }
        }
        // Near people and robots that cannot be pushed, a robot's
        // distances route round their cells (else it would shuttle beside a
        // person, or a dead robot, standing in its way).
        let mut avoid = vec![false; self.graph.len()];
        let mut obstacles: Vec<[f32; 2]> = people.iter().map(|h| h.pos).collect();
        for &c in &forbidden {
            avoid[c as usize] = true;
        }
        for (k, m) in movers.iter().enumerate() {
            if !m.movable {
                avoid[m.at as usize] = true;
                obstacles.push(robots[index[k]].pos);
            }
        }
        for &(c, k) in &held {
            if !movers[k].movable {
                avoid[c as usize] = true;
            }
        }
        let mut around_tables: HashMap<Cell, std::sync::Arc<Vec<u32>>> = HashMap::default();
        let dist: Vec<std::sync::Arc<Vec<u32>>> = movers
            .iter()
            .zip(&index)
            .zip(&holds)
            .map(|((m, &i), &hold)| {
                if hold {
                    return self.cache.to(&self.graph, m.goal);
                }
                let p = robots[i].pos;
                let near = obstacles
                    .iter()
                    .any(|o| (o[0] - p[0]).hypot(o[1] - p[1]) < NEAR_PERSON_M);
                let around = m.movable && near && !avoid[m.goal as usize];
                if around {
                    let t = around_tables
                        .entry(m.goal)
                        .or_insert_with(|| {
                            std::sync::Arc::new(self.graph.distances_avoiding(m.goal, &avoid))
                        })
                        .clone();
                    if t[m.at as usize] != FAR || avoid[m.at as usize] {
                        return t;
                    }
                }
                self.cache.to(&self.graph, m.goal)
            })
            .collect();
        self.stats.around_built = around_tables.len() as u32;
        let next = pibt::step_with(
            &self.graph,
            &dist,
            &movers,
            pibt::Rules {
                forbidden: &forbidden,
                preset: &preset,
                held: &held,
                entries: Some(&entries),
                follow: false,
            },
        );
        self.stats.tables_built = self.cache.built() - built;
        let searched: Vec<bool> = preset.iter().map(|p| p.is_some()).collect();
        let mut out = vec![None; robots.len()];
        for (k, m) in movers.iter().enumerate() {
            out[index[k]] = Some(Advice {
                at: m.at,
                next: next[k],
                to: self.graph.center(next[k]),
                arrived: m.at == m.goal,
                searched: searched[k],
                leased_out: leased_out[k] && next[k] == m.at,
            });
        }
        out
    }

    /// A text map of the graph with `robots` on it, north up: `#` no
    /// floor, `.` a free cell, `=` a one-lane segment's cell, `+` a
    /// robot's goal, and each robot by its rank (`0`–`9`, `a`–`z`, `A`–`Z`,
    /// then `@`); then a legend line (cell, goal cell, priority; `!` for a
    /// robot that may not be pushed). For debugging jams
    /// (`fleet-sim --map-at`).
    pub fn render(&self, robots: &[Robot]) -> String {
        let g = &self.graph;
        let (w, h) = g.dims();
        let mut grid: Vec<Vec<char>> = (0..h)
            .map(|y| {
                (0..w)
                    .map(|x| {
                        let c = (y * w + x) as Cell;
                        if !g.is_free(c) {
                            '#'
                        } else if self.segments.segment_of(c).is_some() {
                            '='
                        } else {
                            '.'
                        }
                    })
                    .collect()
            })
            .collect();
        let glyph = |rank: u32| {
            const G: &[u8] = b"0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ";
            G.get(rank as usize).map_or('@', |b| *b as char)
        };
        let mut put = |c: Cell, ch: char| {
            let (x, y) = (c as usize % w, c as usize / w);
            if let Some(v) = grid.get_mut(y).and_then(|r| r.get_mut(x)) {
                *v = ch;
            }
        };
        for r in robots {
            if let Some(c) = r.goal.and_then(|p| g.cell_at(p)) {
                put(c, '+');
            }
        }
        let mut legend = Vec::new();
        for r in robots {
            if let Some(c) = g.cell_at(r.pos) {
                put(c, glyph(r.rank));
            }
            let goal = r.goal.and_then(|p| g.cell_at(p));
            let at = g.cell_at(r.pos);
            // Off the lattice (its own cell is not free): where it is.
            let off = if std::env::var_os("FLOTILLA_MAP_POS").is_some()
                || (at.is_some() && g.raw_cell(r.pos) != at)
            {
                format!("({:.2},{:.2})", r.pos[0], r.pos[1])
            } else {
                String::new()
            };
            legend.push(format!(
                "{}{}@{}{off}->{} p{:.0}",
                if r.movable { "" } else { "!" },
                glyph(r.rank),
                at.map_or("-".into(), |c| c.to_string()),
                goal.map_or("-".into(), |c| c.to_string()),
                r.priority
            ));
        }
        let mut out: String = grid
            .iter()
            .rev()
            .map(|row| row.iter().collect::<String>() + "\n")
            .collect();
        out.push_str(&legend.join("  "));
        out.push('\n');
        out
    }

    /// Whether `m` (at `pos`, distances `d` to its goal) holds its cell in
    /// front of a person: it is in a person's reserved cells or its way on
    /// (the neighbour closest to its goal) is, it has not got closer to its
    /// goal for [`HOLD_STEPS`] steps, and a person within [`HOLD_NEAR_M`]
    /// ahead on its way walks toward it or stands. Once holding, it holds
    /// until it gets closer, or nobody is that near.
    ///
    /// "Or its way on is": without it a robot whose way a person coming
    /// toward it had taken was herded back along the aisle the person
    /// walked, to its end and back, for minutes (the soak with random
    /// faults, seed 16, and the same twice over real Zenoh).
    fn holds(
        &self,
        m: &Mover,
        d: &[u32],
        pos: [f32; 2],
        people: &[Person],
        forbidden: &[Cell],
    ) -> bool {
        if !m.movable || m.at == m.goal {
            return false;
        }
        // Its way: toward the neighbour closest to its goal.
        let Some(next) = self
            .graph
            .neighbors(m.at)
            .iter()
            .filter(|c| d[**c as usize] < d[m.at as usize])
            .min_by_key(|c| d[**c as usize])
            .copied()
        else {
            return false;
        };
        let taken = |c: Cell| forbidden.binary_search(&c).is_ok();
        if !taken(m.at) && !taken(next) {
            return false;
        }
        let Some(&(_, goal, since)) = self.progress.get(&m.rank) else {
            return false;
        };
        if goal != m.goal || self.steps - since < HOLD_STEPS {
            return false;
        }
        let near: Vec<&Person> = people
            .iter()
            .filter(|p| (p.pos[0] - pos[0]).hypot(p.pos[1] - pos[1]) < HOLD_NEAR_M)
            .collect();
        if near.is_empty() {
            return false;
        }
        if self.holding.contains(&m.rank) {
            return true;
        }
        let here = self.graph.center(m.at);
        let c = self.graph.center(next);
        let len = (c[0] - here[0]).hypot(c[1] - here[1]).max(1e-6);
        let way = [(c[0] - here[0]) / len, (c[1] - here[1]) / len];
        near.iter().any(|p| {
            let ahead = (p.pos[0] - pos[0]) * way[0] + (p.pos[1] - pos[1]) * way[1];
            let speed = p.vel[0].hypot(p.vel[1]);
            let along = p.vel[0] * way[0] + p.vel[1] * way[1];
            ahead > 0.0 && (speed < STANDING_MPS || along < -0.5 * speed)
        })
    }

    /// Whether every cell that would take `m` closer to its goal (`d`) is
    /// an entry closed to it (and there is one).
    fn leased_out(&self, m: &Mover, d: &[u32], entries: &Entries) -> bool {
        let here = d[m.at as usize];
        let mut closer = self
            .graph
            .neighbors(m.at)
            .iter()
            .filter(|c| d[**c as usize] < here)
            .peekable();
        closer.peek().is_some() && closer.all(|c| !entries.may_enter(m.at, *c))
    }

    /// `(cell, mover)` for every cell a robot's body reaches into beyond
    /// the one it stands on (a robot between two cells holds both).
    fn held_cells(
        &self,
        robots: &[Robot],
        index: &[usize],
        movers: &[Mover],
    ) -> Vec<(Cell, usize)> {
        let half = self.graph.cell_size() / 2.0;
        let mut out = Vec::new();
        for (k, m) in movers.iter().enumerate() {
            let p = robots[index[k]].pos;
            for dy in [-1.0f32, 0.0, 1.0] {
                for dx in [-1.0f32, 0.0, 1.0] {
                    let probe = [p[0] + dx * self.footprint, p[1] + dy * self.footprint];
                    let Some(c) = self.graph.raw_cell(probe) else {
                        continue;
                    };
                    if c == m.at || !self.graph.is_free(c) {
                        continue;
                    }
                    // The body reaches the cell's square.
                    let q = self.graph.center(c);
                    let ex = ((p[0] - q[0]).abs() - half).max(0.0);
                    let ey = ((p[1] - q[1]).abs() - half).max(0.0);
                    if ex.hypot(ey) < self.footprint && !out.contains(&(c, k)) {
                        out.push((c, k));
                    }
                }
            }
        }
        out
    }

    /// The robots `s` waits for: whoever stands on its best next cell, and
    /// whoever that one waits for, and so on (the strongly connected
    /// component when the chain closes into a cycle), at most
    /// [`SEARCH_ROBOTS`], `s` first.
    fn waiting_for(&mut self, s: usize, movers: &[Mover]) -> Vec<usize> {
        let on: HashMap<Cell, usize> = movers.iter().enumerate().map(|(k, m)| (m.at, k)).collect();
        let mut wants: HashMap<usize, usize> = HashMap::default();
        for (k, m) in movers.iter().enumerate() {
            let d = self.cache.to(&self.graph, m.goal);
            let best = self
                .graph
                .neighbors(m.at)
                .iter()
                .copied()
                .filter(|c| d[*c as usize] < d[m.at as usize])
                .min_by_key(|c| (d[*c as usize], *c));
            if let Some(o) = best.and_then(|c| on.get(&c)) {
                wants.insert(k, *o);
            }
        }
        let cycle =
            pathfinding::directed::strongly_connected_components::strongly_connected_component(
                &s,
                |k| wants.get(k).copied(),
            );
        let mut involved = vec![s];
        if cycle.len() > 1 {
            let mut rest: Vec<usize> = cycle.into_iter().filter(|k| *k != s).collect();
            rest.sort_by_key(|k| movers[*k].rank);
            involved.extend(rest);
        } else {
            let mut k = s;
            while let Some(&o) = wants.get(&k) {
                if involved.contains(&o) {
                    break;
                }
                involved.push(o);
                k = o;
            }
        }
        // Movable neighbours give the search room to step aside.
        let at = movers[s].at;
        let mut near: Vec<usize> = movers
            .iter()
            .enumerate()
            .filter(|(k, m)| !involved.contains(k) && m.movable && self.hops_within(at, m.at, 2))
            .map(|(k, _)| k)
            .collect();
        near.sort_by_key(|k| movers[*k].rank);
        involved.extend(near);
        involved.retain(|k| movers[*k].movable);
        involved.truncate(SEARCH_ROBOTS);
        involved
    }

    fn hops_within(&self, a: Cell, b: Cell, hops: u32) -> bool {
        let mut frontier = vec![a];
        let mut seen: HashSet<_> = [a].into_iter().collect();
        for _ in 0..hops {
            let mut next = Vec::new();
            for c in frontier {
                for &n in self.graph.neighbors(c) {
                    if n == b {
                        return true;
                    }
                    if seen.insert(n) {
                        next.push(n);
                    }
                }
            }
            frontier = next;
        }
        a == b
    }

    /// Breadth-first search over the joint cells of `involved` (everyone
    /// else stays where it stands, or goes where an earlier search sent it)
    /// for the shortest joint plan after
    /// which `s` is closer to its goal than `best`; returns the plan's first joint
    /// move. Complete within [`SEARCH_BUDGET`] configurations.
    fn search(
        &mut self,
        s: usize,
        best: u32,
        involved: &[usize],
        around: Around<'_>,
    ) -> Option<Vec<Cell>> {
        let Around {
            movers,
            preset,
            forbidden,
            held,
            entries,
        } = around;
        let ds = self.cache.to(&self.graph, movers[s].goal);
        let start: Vec<Cell> = involved.iter().map(|k| movers[*k].at).collect();
        let target = ds[start[0] as usize].min(best);
        if self.graph.len() >= 1 << 21 || involved.len() > SEARCH_ROBOTS {
            return None;
        }
        let mut blocked = vec![false; self.graph.len()];
        for (k, m) in movers.iter().enumerate() {
            if !involved.contains(&k) {
                blocked[m.at as usize] = true;
                if let Some(c) = preset[k] {
                    blocked[c as usize] = true;
                }
            }
        }
        for &c in forbidden {
            blocked[c as usize] = true;
        }
        for &(c, k) in held {
            if !involved.contains(&k) {
                blocked[c as usize] = true;
            }
        }
        // A joint configuration packed into one word: 21 bits a robot.
        let n = start.len();
        let pack = |cells: &[Cell]| cells.iter().fold(0u64, |k, &c| (k << 21) | c as u64);
        let unpack_into = |key: u64, out: &mut [Cell]| {
            for (i, r) in (0..n).rev().enumerate() {
                out[i] = ((key >> (21 * r)) & 0x1f_ffff) as Cell;
            }
        };
        let unpack = |key: u64| -> Vec<Cell> {
            let mut v = vec![0 as Cell; n];
            unpack_into(key, &mut v);
            v
        };
        let start_key = pack(&start);
        let mut parent: HashMap<u64, u64> =
            HashMap::with_capacity_and_hasher(SEARCH_BUDGET * 2, Default::default());
        let mut queue = VecDeque::from([start_key]);
        parent.insert(start_key, start_key);
        let mut options: Vec<Vec<Cell>> = vec![Vec::with_capacity(5); n];
        let mut cand = vec![0 as Cell; n];
        let mut cur = vec![0 as Cell; n];
        let mut pick = vec![0usize; n];
        while let Some(key) = queue.pop_front() {
            unpack_into(key, &mut cur);
            if ds[cur[0] as usize] < target {
                self.stats.search_configs += parent.len() as u32;
                // Walk back to the first move.
                let mut c = key;
                loop {
                    let p = parent[&c];
                    if p == start_key {
                        return Some(unpack(c));
                    }
                    c = p;
                }
            }
            if parent.len() > SEARCH_BUDGET {
                self.stats.search_configs += parent.len() as u32;
                return None;
            }
            for (r, (o, &c)) in options.iter_mut().zip(&cur).enumerate() {
                o.clear();
                o.push(c);
                // The robots moved out of its way are not moved into a
                // room's door (the stalled robot itself may go in).
                o.extend(self.graph.neighbors(c).iter().copied().filter(|x| {
                    !blocked[*x as usize]
                        && entries.may_enter(c, *x)
                        && (r == 0 || !entries.no_push(c, *x))
                }));
            }
            pick.iter_mut().for_each(|p| *p = 0);
            'joint: loop {
                for r in 0..n {
                    cand[r] = options[r][pick[r]];
                }
                // No two on a cell, and (bodies move at their own pace)
                // nobody enters a cell another leaves in the same move.
                let valid = (0..n)
                    .all(|a| (0..n).all(|b| a == b || (cand[a] != cand[b] && cand[a] != cur[b])));
                if valid {
                    let k = pack(&cand);
                    parent.entry(k).or_insert_with(|| {
                        queue.push_back(k);
                        key
                    });
                }
                for r in 0..n {
                    pick[r] += 1;
                    if pick[r] < options[r].len() {
                        continue 'joint;
                    }
                    pick[r] = 0;
                }
                break;
            }
        }
        self.stats.search_configs += parent.len() as u32;
        None
    }
}
