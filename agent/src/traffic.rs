//! The agent's side of fleet traffic (docs/traffic.md): it keeps the
//! [`flotilla_traffic::Traffic`] planner on the scenario's cell graph,
//! the traffic intents its peers publish in their states, and at every
//! traffic step (each [`STEP_S`] of world time) computes the fleet's PIBT
//! step from the world's snapshot (positions, doors, people) and those
//! intents — the same inputs every agent has, so every agent computes the
//! same step — and keeps the advice for its own robot. Plain logic: no
//! I/O, the clock passed in.

use crate::clock::Time;
use crate::controller::Heading;
use crate::planner::Grid;
use crate::view::WorldView;
use flotilla_protocol::alloc::{AgentState, Ballot, TrafficIntent};
use flotilla_protocol::ids::{RobotId, TaskId};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldState;
use flotilla_traffic::{Advice, Graph, Person, Robot, Traffic};
use std::collections::HashMap;
use std::time::Duration;

/// World time between traffic steps (s).
pub const STEP_S: f64 = 0.5;
/// Cell edge (m): a robot's footprint (0.6 m) and the gap the gate
/// wants beside a robot in the next cell (0.3 m between centred robots).
pub const CELL_M: f32 = 0.9;
/// A peer's intent older than this is not used: its robot is an obstacle
/// that cannot be pushed (its agent may be dead or cut off).
pub const INTENT_FRESH: Duration = Duration::from_millis(1000);
/// Priority of a robot sitting on its goal's cell or parking: below any
/// robot on its way.
const SETTLED: f64 = 0.0;
/// Priority base of a robot on its way to work (plus the seconds since its
/// goal was set).
const WORKING: f64 = 1.0e4;
/// Priority base of a robot on its way to park.
const PARKING: f64 = 1.0;

/// What the robot is doing, as the traffic intent needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Where its controller takes it, and whether it is parking.
    pub heading: Option<(Heading, bool)>,
    /// Held by an e-stop, a latch or a lost quorum.
    pub held: bool,
    /// On the charger.
    pub charging: bool,
}

/// The traffic advice for this agent's robot, for the goal it was computed
/// for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MyAdvice {
    pub goal: [f32; 2],
    pub advice: Advice,
}

/// What a peer last said of its robot's traffic.
#[derive(Debug, Clone)]
struct Peer {
    intent: TrafficIntent,
    heard: Time,
    /// The task it says it executes and the ballot it holds it under:
    /// the fencing token of its intent.
    claim: Option<(TaskId, Ballot)>,
}

/// The agent's traffic state.
#[derive(Debug, Default)]
pub struct FleetTraffic {
    planner: Option<Traffic>,
    /// Closed doors the graph was built with.
    doors: Vec<String>,
    peers: HashMap<RobotId, Peer>,
    last_step: Option<i64>,
    mine: Option<MyAdvice>,
    /// The robots of the last step, as it saw them (for [`Self::render`]).
    last_robots: Vec<Robot>,
}

impl FleetTraffic {
    /// No planner yet (built on the first step with a scenario).
    pub fn new() -> FleetTraffic {
        FleetTraffic::default()
    }

    /// A peer's state arrived: keep its intent, fenced by the task and
    /// ballot it says it executes.
    pub fn on_peer_state(&mut self, s: &AgentState, now: Time) {
        let claim = s.current_task.zip(s.ballot.clone());
        self.hear(&s.id, s.traffic, claim, now);
    }

    /// A peer's traffic intent heard at `now` (`None`: it publishes none,
    /// its robot is an obstacle).
    pub fn on_peer_intent(&mut self, id: &RobotId, intent: Option<TrafficIntent>, now: Time) {
        self.hear(id, intent, None, now);
    }

    fn hear(
        &mut self,
        id: &RobotId,
        intent: Option<TrafficIntent>,
        claim: Option<(TaskId, Ballot)>,
        now: Time,
    ) {
        match intent {
            Some(intent) => {
                self.peers.insert(
                    id.clone(),
                    Peer {
                        intent,
                        heard: now,
                        claim,
                    },
                );
            }
            None => {
                self.peers.remove(id);
            }
        }
    }

    /// This robot's traffic intent at `here`, from where its controller is
    /// taking it (`heading`: the point and whether it is parking) and its
    /// `previous` intent (whose `since` is kept while the goal stays):
    ///
    /// - `held` (e-stop, latch, lost quorum), on the charger with nowhere
    ///   to go, working on the spot, or with nothing to do yet (a task just
    ///   taken): pinned where it stands;
    /// - on its goal's cell for work: pinned for the final approach (two
    ///   robots sent to one cell would push each other off it in turn; the
    ///   other waits beside it);
    /// - otherwise its goal, movable.
    pub fn intent(
        &mut self,
        view: &WorldView,
        here: [f32; 2],
        motion: Motion,
        previous: Option<TrafficIntent>,
        sim_time: f64,
    ) -> TrafficIntent {
        let (goal, parking, pinned) = match motion.heading {
            _ if motion.held => (here, false, true),
            None if motion.charging => (here, false, true),
            Some((Heading::Working, _)) => (here, false, true),
            Some((Heading::To(g), parking)) => {
                let settling = !parking && self.same_cell(view, here, g);
                (g, parking, settling)
            }
            None => (here, false, true),
        };
        let since = match previous {
            Some(i) if (i.goal[0] - goal[0]).hypot(i.goal[1] - goal[1]) < 0.01 => i.since,
            _ => sim_time,
        };
        TrafficIntent {
            goal,
            since,
            parking,
            pinned,
        }
    }

    /// A peer's liveliness token vanished: its robot is an obstacle now.
    pub fn forget(&mut self, id: &RobotId) {
        self.peers.remove(id);
    }

    /// Builds the graph on first use and again when the doors change.
    fn ensure_graph(&mut self, world: &WorldState, scenario: &Scenario) {
        let mut closed: Vec<String> = world
            .doors
            .iter()
            .filter(|d| !d.open)
            .map(|d| d.id.to_string())
            .collect();
        closed.sort();
        if self.planner.is_none() || closed != self.doors {
            // Every agent builds the same graph: the widest robot's
            // inflation, whatever its own size.
            let radius = scenario
                .robots
                .iter()
                .map(|r| r.radius)
                .fold(0.0f32, f32::max);
            let refs: Vec<&str> = closed.iter().map(|s| s.as_str()).collect();
            let grid = Grid::new(scenario, radius, &refs);
            let b = &scenario.bounds;
            let graph = Graph::build(b.min, b.max, CELL_M, |p| grid.is_free(p));
            match self.planner.as_mut() {
                Some(p) => p.set_graph(graph),
                None => self.planner = Some(Traffic::new(graph).with_footprint(radius + 0.05)),
            }
            self.doors = closed;
        }
    }

    /// The centre of the cell `p` lies on: where a robot waits so that its
    /// neighbours' cells stay clear of it (a parking spot).
    pub fn cell_center(&mut self, view: &WorldView, p: [f32; 2]) -> Option<[f32; 2]> {
        let (world, scenario) = (view.world()?, view.scenario()?);
        self.ensure_graph(world, scenario);
        let g = self.planner.as_ref()?.graph();
        g.cell_at(p).map(|c| g.center(c))
    }

    /// Whether `a` and `b` lie on one cell.
    pub fn same_cell(&mut self, view: &WorldView, a: [f32; 2], b: [f32; 2]) -> bool {
        let (Some(world), Some(scenario)) = (view.world(), view.scenario()) else {
            return false;
        };
        self.ensure_graph(world, scenario);
        self.planner.as_ref().is_some_and(|p| {
            let g = p.graph();
            g.cell_at(a).is_some() && g.cell_at(a) == g.cell_at(b)
        })
    }

    /// A text map of the last step: the graph and every robot on it as
    /// this agent saw them ([`Traffic::render`]); `None` before a step.
    pub fn render(&self) -> Option<String> {
        let p = self.planner.as_ref()?;
        (!self.last_robots.is_empty()).then(|| p.render(&self.last_robots))
    }

    /// Steps computed so far.
    pub fn steps(&self) -> u64 {
        self.planner.as_ref().map_or(0, |p| p.steps())
    }

    /// The advice for this robot heading by `mine`: a new step when a step
    /// boundary of world time passed or this robot's goal changed, else the
    /// step's advice kept. `None` without a world, a scenario, an intent,
    /// or when the robot stands off the graph.
    pub fn advise(
        &mut self,
        now: Time,
        view: &WorldView,
        me: &RobotId,
        mine: Option<TrafficIntent>,
    ) -> Option<MyAdvice> {
        self.advise_fenced(now, view, me, mine, |_, _, _| false)
    }

    /// [`FleetTraffic::advise`], with the peers' intents fenced:
    /// `superseded(task, ballot, peer)` is true when this agent's table
    /// has `task` committed to another agent under a newer ballot than the
    /// one `peer` says it holds it under. Such a peer (paused, cut off,
    /// driving on a task it lost) gets no say: its robot is an obstacle
    /// nobody pushes and that holds no lease, like a dead one.
    pub fn advise_fenced(
        &mut self,
        now: Time,
        view: &WorldView,
        me: &RobotId,
        mine: Option<TrafficIntent>,
        superseded: impl Fn(&TaskId, &Ballot, &RobotId) -> bool,
    ) -> Option<MyAdvice> {
        let mine = mine?;
        let (world, scenario) = (view.world()?, view.scenario()?);
        let step = (world.sim_time / STEP_S).floor() as i64;
        let same_goal = self.mine.is_some_and(|m| m.goal == mine.goal);
        if self.last_step == Some(step) && same_goal {
            return self.mine;
        }
        self.last_step = Some(step);
        self.ensure_graph(world, scenario);
        let planner = self.planner.as_mut()?;
        let mut robots = Vec::with_capacity(world.robots.len());
        let mut my_index = None;
        for r in &world.robots {
            let Some(rank) = scenario.robots.iter().position(|s| s.id == r.id) else {
                continue;
            };
            let intent = if r.id == *me {
                my_index = Some(robots.len());
                Some(mine)
            } else {
                self.peers
                    .get(&r.id)
                    .filter(|p| now.since(p.heard) <= INTENT_FRESH)
                    .filter(|p| {
                        !p.claim
                            .as_ref()
                            .is_some_and(|(t, b)| superseded(t, b, &r.id))
                    })
                    .map(|p| p.intent)
            };
            let pos = [r.pose.x, r.pose.y];
            let robot = match intent {
                Some(t) => {
                    let on_goal = planner.graph().cell_at(pos) == planner.graph().cell_at(t.goal);
                    let waited = (world.sim_time - t.since).max(0.0);
                    let priority = if on_goal {
                        SETTLED
                    } else if t.parking {
                        PARKING + waited * 1e-3
                    } else {
                        WORKING + waited
                    };
                    Robot {
                        rank: rank as u32,
                        pos,
                        goal: Some(t.goal),
                        priority,
                        movable: !t.pinned,
                    }
                }
                // No fresh intent: an obstacle nobody pushes.
                None => Robot {
                    rank: rank as u32,
                    pos,
                    goal: None,
                    priority: SETTLED,
                    movable: false,
                },
            };
            robots.push(robot);
        }
        let people: Vec<Person> = world
            .humans
            .iter()
            .map(|h| Person {
                pos: [h.pose.x, h.pose.y],
                vel: [h.vx, h.vy],
                radius: h.radius,
            })
            .collect();
        let advice = planner.step(&robots, &people);
        self.last_robots = robots;
        self.mine = my_index
            .and_then(|i| advice.get(i).copied().flatten())
            .map(|advice| MyAdvice {
                goal: mine.goal,
                advice,
            });
        if let Some(m) = &self.mine {
            tracing::trace!(agent = %me, at = m.advice.at, next = m.advice.next, arrived = m.advice.arrived, searched = m.advice.searched, "traffic step");
        }
        self.mine
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flotilla_protocol::geometry::Pose2;
    use flotilla_traffic::FAR;
    use std::sync::Arc;

    /// A peer whose claim is fenced (its task moved on to another agent
    /// under a newer ballot) has no say in the step: its robot is an
    /// obstacle nobody pushes, so a robot behind it goes round instead of
    /// pushing it on.
    #[test]
    fn a_peer_on_a_task_it_lost_is_an_obstacle_nobody_pushes() {
        let sc = crate::gate::testkit::tiny();
        let (here, there, goal) = ([6.1, 1.75], [7.0, 1.75], [9.7, 1.75]);
        let mut w = crate::gate::testkit::world(&sc, here, &[]);
        for r in w.robots.iter_mut() {
            if r.id.as_str() == "worker-2" {
                r.pose = Pose2::new(there[0], there[1], 0.0);
            }
        }
        let now = Time::from_millis(1000);
        let mut view = WorldView::new();
        view.set_scenario(sc.clone());
        view.set_world(Arc::new(w), now);
        let me = RobotId::new("worker-1").unwrap();
        let peer = RobotId::new("worker-2").unwrap();
        let claim = (
            TaskId::from_bits(7),
            Ballot {
                round: 1,
                proposer: RobotId::new("leader-1").unwrap(),
            },
        );
        let mut next = Vec::new();
        for fenced in [false, true] {
            let mut ft = FleetTraffic::new();
            let parked = TrafficIntent {
                goal: there,
                since: 0.0,
                parking: false,
                pinned: false,
            };
            ft.hear(&peer, Some(parked), Some(claim.clone()), now);
            let mine = TrafficIntent {
                goal,
                since: 0.0,
                parking: false,
                pinned: false,
            };
            let a = ft
                .advise_fenced(now, &view, &me, Some(mine), |t, b, p| {
                    fenced && *t == claim.0 && *b == claim.1 && *p == peer
                })
                .expect("advice")
                .advice;
            next.push(a);
        }
        // Not fenced: it pushes the parked peer on and waits for the cell.
        assert_eq!(next[0].next, next[0].at, "{:?}", next[0]);
        // Fenced: the peer cannot be pushed; it goes round.
        assert_ne!(next[1].next, next[1].at, "{:?}", next[1]);
    }

    /// The shipped warehouse and the graph every agent builds of it.
    fn warehouse_graph() -> (Scenario, Graph) {
        let sc = sim_world::scenario_file::load(
            &sim_world::scenario_file::shipped_dir().join("warehouse.json"),
        )
        .expect("the shipped warehouse loads");
        let radius = sc.robots.iter().map(|r| r.radius).fold(0.0f32, f32::max);
        let closed: Vec<&str> = sc
            .doors
            .iter()
            .filter(|d| !d.open)
            .map(|d| d.id.as_str())
            .collect();
        let grid = Grid::new(&sc, radius, &closed);
        let g = Graph::build(sc.bounds.min, sc.bounds.max, CELL_M, |p| grid.is_free(p));
        (sc, g)
    }

    /// The warehouse's one-lane segments: the kitchen's doorway (one cell
    /// through its south wall, the only way in) and nothing else (its
    /// aisles are three cells wide).
    #[test]
    fn the_warehouse_kitchen_doorway_is_its_one_lane_segment() {
        let (_, g) = warehouse_graph();
        let t = Traffic::new(g.clone());
        let segs = t.segments().list();
        assert_eq!(segs.len(), 1, "{segs:?}");
        assert_eq!(segs[0].cells.len(), 1);
        assert!(!segs[0].is_bay());
        let c = g.center(segs[0].cells[0]);
        assert!(
            (c[0] - 26.0).abs() < 0.9 && (c[1] - 14.0).abs() < 0.9,
            "the segment is at {c:?}, not door-kitchen (26, 14)"
        );
    }

    /// The warehouse's parking cells (the home poses' cells) are distinct,
    /// on the graph, on no location's cell, and leave every location
    /// reachable from every other when all eight robots are parked.
    #[test]
    fn warehouse_parking_blocks_no_path() {
        let (sc, g) = warehouse_graph();
        let parks: Vec<_> = sc
            .robots
            .iter()
            .map(|r| {
                g.cell_at([r.pose[0], r.pose[1]])
                    .expect("a home on the graph")
            })
            .collect();
        let mut sorted = parks.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), parks.len(), "two robots park on one cell");
        let mut avoid = vec![false; g.len()];
        for &p in &parks {
            avoid[p as usize] = true;
        }
        let cells: Vec<(String, u32)> = sc
            .locations
            .iter()
            .filter_map(|l| {
                g.cell_at([l.pose[0], l.pose[1]])
                    .map(|c| (l.name.to_string(), c))
            })
            .collect();
        for (name, c) in &cells {
            assert!(!parks.contains(c), "a robot parks on {name}'s cell");
        }
        for (a, ca) in &cells {
            let free = g.distances_to(*ca);
            let parked = g.distances_avoiding(*ca, &avoid);
            for (b, cb) in &cells {
                if free[*cb as usize] != FAR {
                    assert_ne!(
                        parked[*cb as usize], FAR,
                        "parked robots cut {b} off from {a}"
                    );
                }
            }
        }
    }
}
