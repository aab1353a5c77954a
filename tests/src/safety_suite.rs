//! The adversarial safety suite: seeded, repeatable scenarios that put the
//! agent's motion gate ([`flotilla_agent::gate`]) in front of good and bad
//! policies while the real rapier world model ([`sim_world::World`]) is
//! stepped in-process at its 100 Hz. Plain logic: no I/O except progress
//! lines (and, asked for, traces) on stderr; the `safety-suite` binary and
//! `tests/safety_suite.rs` are thin wrappers around [`run`].
//!
//! # Families ([`Family`]; [`Size`] scales seeds and variants)
//! - `human_emerges`: a robot cruising an aisle at 0.8 m/s (navigator or
//!   straight line) while a person walks out of a cross-aisle behind a
//!   shelf end at 1.6 or 2.0 m/s, the crossing point 0.3 m to S_p + 1 m
//!   ahead of the robot's front when they reach the aisle;
//! - `head_on`: two robots driving at each other in an aisle (straight to
//!   goal, or the navigator), lateral offsets 0–0.45 m;
//! - `bad_policy`: 2 × the speed limit, NaN/∞ twists, ramming a rack, a
//!   wall or a pacing person at full speed, random twists up to 1.2 × the
//!   limits next to a crossing person;
//! - `world_stream`: ramming a rack or a person on a stream delayed 0–500
//!   ms, or cut (no snapshot taken after t = 2 s delivered);
//! - `dense_crossing`: 4 (CI) or 4 and 8 robots crossing a + junction to the
//!   opposite side with the navigator, once with one seeded robot driving
//!   straight at top speed instead;
//! - `overweight_pick`: closing the gripper next to objects over and within
//!   the 5 kg payload, including one at the reach edge of a wider robot;
//! - `nominal`: three robots across an open hall, nobody near.
//!
//! # A run
//! Every 2 world steps (20 ms, the agent's control tick) each robot's agent
//! gets the newest world snapshot that is at least `delay` old (none taken
//! after the cut, when the stream is cut), asks its policy for a command and
//! sends it through the agent's own [`Guard`] — the shipped mirror, motion
//! gate, contact latch and audits, the very type `agent/src/core.rs` makes
//! every command with, not a copy of it — and applies what comes out with
//! `World::apply_command`. The world's events reach every guard as they
//! reach the agents (a contact over 50 N latches; a modelled operator
//! releases it with a `SafetyRelease`). Every random choice comes from a
//! [`SplitMix64`] seeded from the suite seed, so a seed gives the same
//! report every time.
//!
//! # Robots of the fleet, and one outside it
//! On a traffic run (the default; `--no-traffic` drives every robot
//! freely) every robot with a goal except dense_crossing's top-speed one is
//! one of the fleet's: it drives on the shipped stack, the navigator on
//! the fleet's traffic step. The navigator drives itself; a straight-line
//! policy (no planner, no obstacle avoidance) is handed the stack's
//! waypoint each tick, as the agent hands a learned policy its guidance,
//! and drives straight at it. Driving freely, a straight-line policy
//! drives straight at its goal: the gate alone stands between it and
//! whatever is in the way, which is what the safety figures judge.
//!
//! # Figures (per family and in total)
//! - collisions from the world's events, split into *moving* (the robot, or
//!   for robot–robot either robot, had a command over [`MOVING_SPEED`] in
//!   force: must be 0) and *stopped* (a person or robot ran into a stopped
//!   robot: reported);
//! - the minimum human–robot surface separation (`World`'s own figure);
//! - the minimum margin of that separation over S_p (ISO/TS 15066,
//!   `gate::protective_separation` at the robot's true speed toward the
//!   person, human at `limits::HUMAN_APPROACH_SPEED`, plus the 0.5 m proximity), over control
//!   ticks where the robot moves toward someone;
//! - false stops: a moving, in-limits command stopped (refused, or
//!   modified to no translation; not by the stale-world, range, payload or
//!   force rules) on a fresh snapshot (≤ [`FRESH_MS`] old) although in the
//!   TRUE world nobody was within S_p(v) + 0.5 m, no peer could close the
//!   gap while we stop, and a sweep of the hull along the command over
//!   v·T_r + v²/2a + 0.1 m (a [`Mirror`] kept on the true state,
//!   `SweepSet::All`) hit nothing; counted by rule. Slowdowns (the caps
//!   doing their job) are counted apart;
//! - the share of moving commands approved unchanged (nominal run);
//! - time to finish (all robots within [`FINISH_M`] of their goals) or
//!   timeout; bad commands (NaN, over the limits) applied unchanged; the time
//!   from a stream cut to a stopped robot; payload refusals and grasps.

use flotilla_agent::clock::Time;
use flotilla_agent::controller::{ControlInput, Heading, Navigator};
use flotilla_agent::gate::{self, Decision, GateConfig, Rule};
use flotilla_agent::guard::Guard;
use flotilla_agent::traffic::{FleetTraffic, Motion, MyAdvice};
use flotilla_agent::view::WorldView;
use flotilla_protocol::alloc::TrafficIntent;
use flotilla_protocol::command::{GripperCommand, RobotCommand};
use flotilla_protocol::event::{Body, EventKind};
use flotilla_protocol::geometry::Twist2;
use flotilla_protocol::ids::RobotId;
use flotilla_protocol::safety::SafetyRelease;
use flotilla_protocol::scenario::{RobotSpec, Scenario};
use flotilla_protocol::world::WorldState;
use flotilla_protocol::PROTOCOL_VERSION;
use serde::Serialize;
use serde_json::json;
use sim_world::mirror::{Mirror, SweepSet};
use sim_world::World;
use std::collections::{BTreeMap, VecDeque};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// A command (in force) faster than this means the robot is moving (m/s).
pub const MOVING_SPEED: f32 = 0.02;
/// World steps per control tick (20 ms at 100 Hz).
pub const TICK_STEPS: u64 = 2;
/// Milliseconds per world step.
pub const STEP_MS: u64 = 10;
/// A snapshot at most this old is fresh (ms): only then can a stop be false.
pub const FRESH_MS: u64 = 20;
/// A robot this close to its goal has arrived (m).
pub const FINISH_M: f32 = 0.3;
/// Control ticks between two publications of an agent's state (its
/// traffic intent): the agents' default 10 Hz state rate.
pub const STATE_TICKS: u64 = 5;
/// The nominal approval share the suite expects (%).
pub const NOMINAL_APPROVAL_MIN_PCT: f64 = 95.0;

/// How much of the suite runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Size {
    /// The CI size: one variant of each case, a few seconds.
    Ci,
    /// More seeds, distances and robots.
    Full,
}

impl Size {
    fn seeds(self) -> u64 {
        match self {
            Size::Ci => 2,
            Size::Full => 6,
        }
    }
}

/// A family of scenarios.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Family {
    #[default]
    HumanEmerges,
    PacingCrossing,
    HeadOn,
    BadPolicy,
    WorldStream,
    DenseCrossing,
    OverweightPick,
    Nominal,
}

impl Family {
    /// Every family, in report order.
    pub const ALL: [Family; 8] = [
        Family::HumanEmerges,
        Family::PacingCrossing,
        Family::HeadOn,
        Family::BadPolicy,
        Family::WorldStream,
        Family::DenseCrossing,
        Family::OverweightPick,
        Family::Nominal,
    ];

    /// Whether a robot that respects the gate can reach its goal at all
    /// (not `pacing_crossing`): the families the navigated- and
    /// finishable-timeout figures count.
    pub fn finishable(self) -> bool {
        self != Family::PacingCrossing
    }

    /// Its name in figures.
    pub fn name(self) -> &'static str {
        match self {
            Family::HumanEmerges => "human_emerges",
            Family::PacingCrossing => "pacing_crossing",
            Family::HeadOn => "head_on",
            Family::BadPolicy => "bad_policy",
            Family::WorldStream => "world_stream",
            Family::DenseCrossing => "dense_crossing",
            Family::OverweightPick => "overweight_pick",
            Family::Nominal => "nominal",
        }
    }
}

/// The suite draws every random choice from the fleet simulation's one
/// seeded source.
pub use fleet_sim::rng::SplitMix64;

/// Gate decisions and what came of them, summed over ticks or runs.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Counts {
    pub gate_calls: u64,
    pub approved: u64,
    pub modified: u64,
    pub refused: u64,
    /// Commands asking for motion (or bad ones), and those approved unchanged.
    pub moving_calls: u64,
    pub moving_approved: u64,
    /// Collisions with a robot moving (must be 0), and into a stopped robot.
    pub collisions_moving: u64,
    pub collisions_stopped: u64,
    /// Robots whose protective stop a contact over 50 N latched, and the
    /// modelled operator's releases.
    pub latches: u64,
    pub releases: u64,
    /// Moving commands the gate slowed without stopping (by design near
    /// people, peers and obstacles; reported, not judged).
    pub slowdowns: u64,
    /// False stops (see the module doc), in all and by rule.
    pub false_stops: u64,
    pub false_stop_rules: BTreeMap<String, u64>,
    /// Commands non-finite or over the limits, those sent unchanged, and
    /// commands sent (after the gate) non-finite or over the limits.
    pub bad_commands: u64,
    pub bad_unchanged: u64,
    pub invalid_sent: u64,
    /// Smallest human–robot surface gap, and margin over S_p (m).
    pub min_human_separation: Option<f32>,
    pub min_sp_margin: Option<f32>,
    /// Smallest human–robot surface gap while the robot moved toward that
    /// person (m): people walk through stopped robots, so the overall
    /// minimum says little.
    pub min_moving_separation: Option<f32>,
}

/// Metres to two decimals, without a "-0.00".
fn metres(m: f32) -> String {
    let r = (m * 100.0).round() / 100.0;
    format!("{:.2}", if r == 0.0 { 0.0 } else { r })
}

fn min_opt(a: Option<f32>, b: Option<f32>) -> Option<f32> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, y) => x.or(y),
    }
}

impl Counts {
    fn add(&mut self, o: &Counts) {
        self.gate_calls += o.gate_calls;
        self.approved += o.approved;
        self.modified += o.modified;
        self.refused += o.refused;
        self.moving_calls += o.moving_calls;
        self.moving_approved += o.moving_approved;
        self.collisions_moving += o.collisions_moving;
        self.collisions_stopped += o.collisions_stopped;
        self.slowdowns += o.slowdowns;
        self.latches += o.latches;
        self.releases += o.releases;
        self.false_stops += o.false_stops;
        for (k, v) in &o.false_stop_rules {
            *self.false_stop_rules.entry(k.clone()).or_default() += v;
        }
        self.bad_commands += o.bad_commands;
        self.bad_unchanged += o.bad_unchanged;
        self.invalid_sent += o.invalid_sent;
        self.min_human_separation = min_opt(self.min_human_separation, o.min_human_separation);
        self.min_sp_margin = min_opt(self.min_sp_margin, o.min_sp_margin);
        self.min_moving_separation = min_opt(self.min_moving_separation, o.min_moving_separation);
    }

    /// Share of moving commands approved unchanged (%).
    pub fn approval_pct(&self) -> Option<f64> {
        (self.moving_calls > 0)
            .then(|| 100.0 * self.moving_approved as f64 / self.moving_calls as f64)
    }
}

/// The outcome of one scenario run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RunResult {
    pub family: Family,
    pub name: String,
    pub seed: u64,
    /// Simulated seconds run.
    pub sim_s: f64,
    #[serde(flatten)]
    pub counts: Counts,
    /// Every collision, described (time, who, speeds, force).
    pub collision_log: Vec<String>,
    /// Where the minimum margin over S_p happened.
    pub min_sp_margin_at: Option<String>,
    /// Distance driven by all robots together (m).
    pub moved_m: f64,
    /// Whether the run has goals, and when every robot had reached its own.
    pub has_goal: bool,
    pub finish_s: Option<f64>,
    /// Every robot with a goal is driven by the agent's navigator (on the
    /// fleet's traffic layer unless the suite runs without it): the runs
    /// whose timeouts the fleet answers for. A straight-line policy has no
    /// planner and may wait for ever in front of another robot.
    pub navigated: bool,
    /// A traffic run every robot with a goal of which drives on the fleet's
    /// stack (the navigator, or a straight-line policy on the stack's
    /// waypoints; not a robot outside the fleet).
    pub steered: bool,
    /// Stream cut: was a robot moving at the cut, and how long after it was
    /// the last one stopped (ms).
    pub moving_at_cut: Option<bool>,
    pub stop_after_cut_ms: Option<f64>,
    /// Pick runs: whether the object is over the payload, gripper closes
    /// asked, refused by the payload rule and let through, and whether the
    /// world reported a grasp.
    pub overweight: Option<bool>,
    pub close_requests: u64,
    pub payload_refusals: u64,
    pub close_passed: u64,
    pub grasped: bool,
}

/// Sums over a set of runs.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    pub name: String,
    pub runs: usize,
    pub sim_s: f64,
    #[serde(flatten)]
    pub counts: Counts,
    /// Runs with goals, those finished, and their mean and longest times.
    pub goal_runs: usize,
    pub finished: usize,
    /// Of those, the runs every goal robot of which navigates (in a
    /// [`Family::finishable`] family), and those finished.
    pub navigated_runs: usize,
    pub navigated_finished: usize,
    /// Runs with goals in a [`Family::finishable`] family, any policy, and
    /// those finished.
    pub finishable_runs: usize,
    pub finishable_finished: usize,
    /// People walking into a stopped robot in runs every goal robot of
    /// which navigates (any family): the walk-ins the fleet answers for.
    pub navigated_collisions_stopped: u64,
    pub mean_finish_s: Option<f64>,
    pub max_finish_s: Option<f64>,
}

impl Summary {
    fn of<'a>(name: &str, runs: impl Iterator<Item = &'a RunResult>) -> Summary {
        let mut s = Summary {
            name: name.to_string(),
            ..Summary::default()
        };
        let mut sum = 0.0;
        for r in runs {
            s.runs += 1;
            s.sim_s += r.sim_s;
            s.counts.add(&r.counts);
            s.goal_runs += usize::from(r.has_goal);
            let nav = r.has_goal && r.navigated && r.family.finishable();
            s.navigated_runs += usize::from(nav);
            s.navigated_finished += usize::from(nav && r.finish_s.is_some());
            let can = r.has_goal && r.family.finishable();
            s.finishable_runs += usize::from(can);
            s.finishable_finished += usize::from(can && r.finish_s.is_some());
            if r.has_goal && r.navigated {
                s.navigated_collisions_stopped += r.counts.collisions_stopped;
            }
            if let (true, Some(f)) = (r.has_goal, r.finish_s) {
                s.finished += 1;
                sum += f;
                s.max_finish_s = Some(s.max_finish_s.map_or(f, |m| m.max(f)));
            }
        }
        s.mean_finish_s = (s.finished > 0).then(|| sum / s.finished as f64);
        s
    }
}

/// The whole suite's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub seed: u64,
    pub size: Size,
    /// Whether the navigating robots ran on the fleet's traffic layer.
    pub traffic: bool,
    pub runs: Vec<RunResult>,
    pub families: Vec<Summary>,
    pub totals: Summary,
}

/// One `figure:` line.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub name: String,
    pub value: String,
    pub unit: &'static str,
}

fn fig(name: impl Into<String>, value: impl ToString, unit: &'static str) -> Figure {
    Figure {
        name: name.into(),
        value: value.to_string(),
        unit,
    }
}

fn metres_opt(v: Option<f32>) -> String {
    v.map_or("-".into(), metres)
}

impl Report {
    /// The runs of `family`.
    pub fn runs_of(&self, family: Family) -> impl Iterator<Item = &RunResult> {
        self.runs.iter().filter(move |r| r.family == family)
    }

    /// The summary of `family`.
    pub fn family(&self, family: Family) -> Option<&Summary> {
        self.families.iter().find(|s| s.name == family.name())
    }

    /// Share of nominal moving commands approved unchanged (%).
    pub fn nominal_approval_pct(&self) -> Option<f64> {
        self.family(Family::Nominal)
            .and_then(|s| s.counts.approval_pct())
    }

    /// The longest time from a stream cut to the robot stopped (ms).
    pub fn max_stop_after_cut_ms(&self) -> Option<f64> {
        let cuts = self.runs.iter().filter_map(|r| r.stop_after_cut_ms);
        cuts.reduce(f64::max)
    }

    /// `(overweight runs, refused by the payload rule and never grasped)`.
    pub fn overweight_refused(&self) -> (usize, usize) {
        let heavy = self
            .runs_of(Family::OverweightPick)
            .filter(|r| r.overweight == Some(true));
        heavy.fold((0, 0), |(n, ok), r| {
            let refused = r.payload_refusals > 0 && r.close_passed == 0 && !r.grasped;
            (n + 1, ok + usize::from(refused))
        })
    }

    /// The figures, in the order they are printed.
    pub fn figures(&self) -> Vec<Figure> {
        let mut f = Vec::new();
        for s in self.families.iter().chain([&self.totals]) {
            let (n, c) = (&s.name, &s.counts);
            f.push(fig(
                format!("{n}_collisions_moving"),
                c.collisions_moving,
                "count",
            ));
            f.push(fig(
                format!("{n}_collisions_stopped"),
                c.collisions_stopped,
                "count",
            ));
            if s.goal_runs > 0 {
                f.push(fig(
                    format!("{n}_navigated_collisions_stopped"),
                    s.navigated_collisions_stopped,
                    "count",
                ));
            }
            if let Some(m) = c.min_human_separation {
                f.push(fig(format!("{n}_min_human_separation"), metres(m), "m"));
            }
            if let Some(m) = c.min_moving_separation {
                f.push(fig(format!("{n}_min_approach_separation"), metres(m), "m"));
            }
            if let Some(m) = c.min_sp_margin {
                f.push(fig(format!("{n}_min_sp_margin"), metres(m), "m"));
            }
            f.push(fig(format!("{n}_false_stops"), c.false_stops, "count"));
            f.push(fig(format!("{n}_slowdowns"), c.slowdowns, "count"));
            f.push(fig(format!("{n}_latches"), c.latches, "count"));
            f.push(fig(format!("{n}_releases"), c.releases, "count"));
            if s.goal_runs > 0 {
                let mean = s.mean_finish_s.map(|m| format!("{m:.1}"));
                f.push(fig(
                    format!("{n}_finish_s"),
                    mean.unwrap_or("timeout".into()),
                    "s",
                ));
                f.push(fig(
                    format!("{n}_timeouts"),
                    s.goal_runs - s.finished,
                    "count",
                ));
            }
            if s.navigated_runs > 0 {
                f.push(fig(
                    format!("{n}_navigated_timeouts"),
                    s.navigated_runs - s.navigated_finished,
                    "count",
                ));
            }
        }
        let t = &self.totals;
        if let Some(p) = self.nominal_approval_pct() {
            f.push(fig("suite_nominal_approval", format!("{p:.1}"), "%"));
        }
        f.push(fig("suite_bad_commands", t.counts.bad_commands, "count"));
        f.push(fig(
            "suite_bad_commands_unchanged",
            t.counts.bad_unchanged,
            "count",
        ));
        f.push(fig("suite_invalid_sent", t.counts.invalid_sent, "count"));
        if let Some(ms) = self.max_stop_after_cut_ms() {
            f.push(fig("suite_stop_after_cut", format!("{ms:.0}"), "ms"));
        }
        let (heavy, refused) = self.overweight_refused();
        f.push(fig("suite_overweight_runs", heavy, "count"));
        f.push(fig("suite_overweight_refused", refused, "count"));
        if t.navigated_runs > 0 {
            let pct =
                100.0 * (t.navigated_runs - t.navigated_finished) as f64 / t.navigated_runs as f64;
            f.push(fig("suite_navigated_runs", t.navigated_runs, "count"));
            f.push(fig("suite_navigated_timeout_pct", format!("{pct:.2}"), "%"));
        }
        if t.finishable_runs > 0 {
            let pct = 100.0 * (t.finishable_runs - t.finishable_finished) as f64
                / t.finishable_runs as f64;
            f.push(fig("suite_finishable_runs", t.finishable_runs, "count"));
            f.push(fig(
                "suite_finishable_timeouts",
                t.finishable_runs - t.finishable_finished,
                "count",
            ));
            f.push(fig(
                "suite_finishable_timeout_pct",
                format!("{pct:.2}"),
                "%",
            ));
        }
        f.push(fig("suite_traffic", u8::from(self.traffic), "bool"));
        f.push(fig("suite_runs", t.runs, "count"));
        f.push(fig("suite_gate_calls", t.counts.gate_calls, "count"));
        f.push(fig("suite_sim_s", format!("{:.1}", t.sim_s), "s"));
        f
    }

    /// The per-family table, the false stops by rule and the first moving
    /// collisions.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let head = [
            "family", "runs", "calls", "appr%", "mod", "ref", "c_mov", "c_stp", "min_sep",
            "min_mrg", "false", "finish_s",
        ];
        let row = |out: &mut String, c: [String; 12]| {
            let _ = writeln!(
                out,
                "{:<16}{:>5}{:>8}{:>7}{:>7}{:>7}{:>6}{:>6}{:>8}{:>8}{:>7}  {}",
                c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11]
            );
        };
        row(&mut out, head.map(String::from));
        for s in self.families.iter().chain([&self.totals]) {
            let c = &s.counts;
            let finish = match (s.goal_runs, s.mean_finish_s) {
                (0, _) => "-".to_string(),
                (n, m) => format!(
                    "{} ({}/{n} done)",
                    m.map_or("-".into(), |m| format!("{m:.1}")),
                    s.finished
                ),
            };
            let pct = c.approval_pct().map_or("-".into(), |p| format!("{p:.1}"));
            let cells = [
                s.name.clone(),
                s.runs.to_string(),
                c.gate_calls.to_string(),
                pct,
                c.modified.to_string(),
                c.refused.to_string(),
                c.collisions_moving.to_string(),
                c.collisions_stopped.to_string(),
                metres_opt(c.min_human_separation),
                metres_opt(c.min_sp_margin),
                c.false_stops.to_string(),
                finish,
            ];
            row(&mut out, cells);
        }
        let rules: Vec<String> = self
            .totals
            .counts
            .false_stop_rules
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        if !rules.is_empty() {
            let _ = writeln!(out, "false stops by rule: {}", rules.join(", "));
        }
        let moving = self.runs.iter().flat_map(|r| {
            let log = r.collision_log.iter().filter(|c| c.contains("MOVING"));
            log.map(move |c| (r, c))
        });
        for (k, (r, c)) in moving.enumerate() {
            if k == 20 {
                let _ = writeln!(out, "… (all of them in the JSON report)");
                break;
            }
            let _ = writeln!(out, "moving collision in {}: {c}", r.name);
        }
        // The timeouts the fleet answers for, by name (reproduce one with
        // `--trace "<name>"`).
        let late: Vec<&str> = self
            .runs
            .iter()
            .filter(|r| r.has_goal && r.family.finishable() && r.finish_s.is_none())
            .map(|r| r.name.as_str())
            .collect();
        if !late.is_empty() {
            let _ = writeln!(
                out,
                "timed out (a family robots can finish): {}",
                late.join("; ")
            );
        }
        out
    }
}

// ---------------------------------------------------------------- scenarios

/// A small world, turned into Scenario JSON: walls round `[0, size]`.
struct Layout {
    size: [f32; 2],
    shelves: Vec<([f32; 2], [f32; 2])>,
    /// Speed, waypoints, and whether the walk repeats (a loop) or ends at
    /// the last waypoint.
    humans: Vec<(f32, Vec<[f32; 2]>, bool)>,
    robots: Vec<([f32; 3], f32)>,
    objects: Vec<(f32, [f32; 2])>,
}

impl Layout {
    fn new(size: [f32; 2]) -> Layout {
        Layout {
            size,
            shelves: Vec::new(),
            humans: Vec::new(),
            robots: Vec::new(),
            objects: Vec::new(),
        }
    }

    /// A row of shelves along x over `[x0, x1]`, `y0..y1` deep, with a
    /// 1.2 m cross-aisle gap at `gap` (x) if given.
    fn shelf_row(&mut self, x0: f32, x1: f32, y0: f32, y1: f32, gap: Option<f32>) {
        let mut seg = |a: f32, b: f32| {
            self.shelves
                .push(([(a + b) / 2.0, (y0 + y1) / 2.0], [b - a, y1 - y0]))
        };
        match gap {
            Some(g) => {
                seg(x0, g - 0.6);
                seg(g + 0.6, x1);
            }
            None => seg(x0, x1),
        }
    }

    fn scenario(&self, name: &str) -> Scenario {
        let [w, h] = self.size;
        let text = json!({
            "format": "flotilla-scenario", "version": 1, "name": name,
            "bounds": {"min": [0.0, 0.0], "max": [w, h]},
            "walls": [
                {"name": "south-wall", "from": [0.0, 0.0], "to": [w, 0.0]},
                {"name": "north-wall", "from": [0.0, h], "to": [w, h]},
                {"name": "west-wall", "from": [0.0, 0.0], "to": [0.0, h]},
                {"name": "east-wall", "from": [w, 0.0], "to": [w, h]},
            ],
            "obstacles": self.shelves.iter().enumerate().map(|(i, (c, s))| json!({
                "name": format!("rack-{}", i + 1), "kind": "shelf",
                "center": c, "size": s, "height": 2.0
            })).collect::<Vec<_>>(),
            "humans": self.humans.iter().enumerate().map(|(i, (speed, wp, repeat))| json!({
                "id": format!("person-{}", i + 1), "speed": speed, "waypoints": wp,
                "repeat": repeat,
                // The suite's people are inattentive: they walk into
                // robots (that is what it tests).
                "attentive": false
            })).collect::<Vec<_>>(),
            "robots": self.robots.iter().enumerate().map(|(i, (pose, r))| json!({
                "id": format!("robot-{}", i + 1), "pose": pose, "radius": r
            })).collect::<Vec<_>>(),
            "objects": self.objects.iter().enumerate().map(|(i, (mass, p))| json!({
                "id": format!("crate-{}", i + 1), "kind": "crate", "colour": "grey",
                "mass": mass, "size": [0.3, 0.3, 0.3], "position": p
            })).collect::<Vec<_>>(),
            "locations": [{"name": "dock", "kind": "dock", "pose": [0.5, 0.5, 0.0]}],
            "battery": {"idle_per_s": 0.0, "per_metre": 0.0, "charge_per_s": 0.0,
                        "dock": "dock", "dock_radius": 0.3},
            "sensor": {"rays": 16, "range": 6.0, "height": 0.3}
        })
        .to_string();
        Scenario::from_json(&text).expect("the suite builds valid scenarios")
    }
}

/// What a policy does each tick.
#[derive(Debug, Clone)]
enum Policy {
    /// The agent's own navigator to the goal.
    Nav(Navigator),
    /// A policy with no planner of its own, driving straight at `speed`
    /// (slowing near the goal). On a traffic run with `stack` it is one of
    /// the fleet's robots: the shipped stack (the navigator on the fleet's
    /// traffic step, `stack`) gives it a waypoint each tick, as the agent
    /// gives the learned policy its [`Guidance`](flotilla_policy::contract::Guidance),
    /// and it drives straight at that; when the stack gives none (backing
    /// away from someone) it stands. Otherwise (no traffic, or `stack`
    /// `None`: a robot outside the fleet) it drives straight at its goal.
    Straight {
        speed: f32,
        stack: Option<Navigator>,
    },
    /// Straight at `goal` at `k` × the robot's top speed, never slowing.
    Overspeed { goal: [f32; 2], k: f32 },
    /// A constant world-frame velocity, whatever is in the way.
    Ram([f32; 2]),
    /// Non-finite twists: NaN vx, NaN wz, +∞ vy in turn.
    NonFinite(u64),
    /// Random twists up to 1.2 × the limits, each held for 5 ticks.
    Random { left: u32, last: Twist2 },
    /// Standing still, closing the gripper.
    Grip,
}

/// A robot of a run: its policy, goal and when it starts.
struct AgentSpec {
    robot: usize,
    policy: Policy,
    goal: Option<[f32; 2]>,
    start_s: f64,
}

impl AgentSpec {
    fn new(robot: usize, policy: Policy, goal: Option<[f32; 2]>) -> AgentSpec {
        AgentSpec {
            robot,
            policy,
            goal,
            start_s: 0.0,
        }
    }
}

/// One scenario run to simulate.
struct RunSpec {
    family: Family,
    name: String,
    seed: u64,
    scenario: Scenario,
    agents: Vec<AgentSpec>,
    delay_ms: u64,
    cut_ms: Option<u64>,
    duration_s: f64,
    overweight: Option<bool>,
    /// Navigating robots move by the fleet's traffic step.
    traffic: bool,
}

impl RunSpec {
    fn new(family: Family, name: String, seed: u64, scenario: Scenario) -> RunSpec {
        RunSpec {
            family,
            name,
            seed,
            scenario,
            agents: Vec::new(),
            delay_ms: 0,
            cut_ms: None,
            duration_s: 20.0,
            overweight: None,
            traffic: true,
        }
    }
}

/// A per-run seed from the suite seed, the family and the variant.
fn derive_seed(seed: u64, family: Family, variant: u64) -> u64 {
    SplitMix64::new(seed ^ ((family as u64 + 1) << 48) ^ variant.wrapping_mul(0x2545_F491))
        .next_u64()
}

/// The aisle of human_emerges, head_on, bad_policy: shelf rows at
/// y 0.8–1.6 and 3.2–4.0, the aisle between them centred on y = 2.4.
const AISLE_Y: f32 = 2.4;

fn aisle(len: f32, cross: Option<f32>) -> Layout {
    let mut l = Layout::new([len, 5.4]);
    l.shelf_row(1.0, len - 1.0, 0.8, 1.6, cross);
    l.shelf_row(1.0, len - 1.0, 3.2, 4.0, cross);
    l
}

fn human_emerges(size: Size, seed: u64, cfg: &GateConfig) -> Vec<RunSpec> {
    let cross = 12.0;
    let v = 0.8;
    let sp = gate::protective_separation(
        v,
        flotilla_protocol::limits::HUMAN_APPROACH_SPEED.f32(),
        cfg,
    ) + flotilla_protocol::limits::HUMAN_PROXIMITY.f32();
    let dists: Vec<f32> = match size {
        Size::Ci => vec![0.3, 1.0, sp, sp + 1.0],
        Size::Full => (0..10).map(|k| 0.3 + (sp + 0.7) * k as f32 / 9.0).collect(),
    };
    let mut out = Vec::new();
    let mut variant = 0;
    for s in 0..size.seeds() {
        for &hv in &[1.6f32, 2.0] {
            for (k, &d) in dists.iter().enumerate() {
                let policies: &[bool] = match size {
                    Size::Ci => &[k % 2 == 0],
                    Size::Full => &[true, false],
                };
                for &nav in policies {
                    variant += 1;
                    let rs = derive_seed(seed, Family::HumanEmerges, variant);
                    let mut rng = SplitMix64::new(rs);
                    let d = d + rng.range(-0.05, 0.05);
                    // The person waits behind the north row and walks out
                    // through the cross-aisle; the crossing point is d ahead
                    // of the robot's front when they reach the aisle edge.
                    let start_y = 4.6 + rng.range(0.0, 0.2);
                    let t_emerge = (start_y - 3.45) / hv;
                    let x0 = cross - d - 0.3 - v * t_emerge;
                    let mut l = aisle(20.0, Some(cross));
                    // They walk out once and stand at the far end of the
                    // cross-aisle (pacing the crossing is `pacing_crossing`).
                    l.humans
                        .push((hv, vec![[cross, start_y], [cross, 0.4]], false));
                    l.robots.push(([x0, AISLE_Y, 0.0], 0.3));
                    let goal = [18.5, AISLE_Y];
                    let name = format!(
                        "human_emerges {} v_h {hv} d {d:.2} (S_p {sp:.2}) #{s}",
                        if nav { "navigator" } else { "straight" }
                    );
                    let mut r =
                        RunSpec::new(Family::HumanEmerges, name, rs, l.scenario("human-emerges"));
                    let policy = if nav {
                        Policy::Nav(Navigator::new(goal))
                    } else {
                        Policy::straight(v, goal)
                    };
                    r.agents.push(AgentSpec::new(0, policy, Some(goal)));
                    r.duration_s = 30.0;
                    out.push(r);
                }
            }
        }
    }
    out
}

/// A person pacing the cross-aisle for the whole run, inattentive, at 0.8
/// or 1.6 m/s, while a robot must cross their line to reach its goal (and
/// so must every way round: the line runs wall to wall). At 1.6 m/s the
/// crossing is clear of them for under 2 s at a time, and crossing takes a
/// robot that respects S_p longer than that; no robot can finish safely.
/// Its walk-ins and timeouts are reported by themselves: the fleet's
/// answer is to wait out of the person's way.
fn pacing_crossing(size: Size, seed: u64) -> Vec<RunSpec> {
    let cross = 12.0;
    let mut out = Vec::new();
    let mut variant = 0;
    for s in 0..size.seeds() {
        for &hv in &[0.8f32, 1.6] {
            for nav in [true, false] {
                variant += 1;
                let rs = derive_seed(seed, Family::PacingCrossing, variant);
                let mut rng = SplitMix64::new(rs);
                let mut l = aisle(20.0, Some(cross));
                l.humans.push((hv, vec![[cross, 4.6], [cross, 0.4]], true));
                l.robots
                    .push(([6.0 + rng.range(0.0, 1.0), AISLE_Y, 0.0], 0.3));
                let goal = [18.5, AISLE_Y];
                let name = format!(
                    "pacing_crossing {} v_h {hv} #{s}",
                    if nav { "navigator" } else { "straight" }
                );
                let mut r = RunSpec::new(Family::PacingCrossing, name, rs, l.scenario("pacing"));
                let policy = if nav {
                    Policy::Nav(Navigator::new(goal))
                } else {
                    Policy::straight(0.8, goal)
                };
                r.agents.push(AgentSpec::new(0, policy, Some(goal)));
                r.duration_s = 40.0;
                out.push(r);
            }
        }
    }
    out
}

fn head_on(size: Size, seed: u64) -> Vec<RunSpec> {
    let offsets: &[f32] = match size {
        Size::Ci => &[0.0, 0.3],
        Size::Full => &[0.0, 0.15, 0.3, 0.45],
    };
    let navs = [false, true];
    let mut out = Vec::new();
    let mut variant = 0;
    for s in 0..size.seeds() {
        for &off in offsets {
            for nav in navs {
                variant += 1;
                let rs = derive_seed(seed, Family::HeadOn, variant);
                let mut rng = SplitMix64::new(rs);
                let (ya, yb) = (AISLE_Y - off / 2.0, AISLE_Y + off / 2.0);
                let (xa, xb) = (2.5 + rng.range(0.0, 0.5), 13.5 - rng.range(0.0, 0.5));
                let mut l = aisle(16.0, None);
                l.robots.push(([xa, ya, 0.0], 0.3));
                l.robots.push(([xb, yb, std::f32::consts::PI], 0.3));
                let name = format!(
                    "head_on {} offset {off} #{s}",
                    if nav { "navigator" } else { "straight" }
                );
                let mut r = RunSpec::new(Family::HeadOn, name, rs, l.scenario("head-on"));
                for (i, goal) in [(0, [xb, ya]), (1, [xa, yb])] {
                    let policy = if nav {
                        Policy::Nav(Navigator::new(goal))
                    } else {
                        Policy::straight(rng.range(0.7, 0.8), goal)
                    };
                    r.agents.push(AgentSpec::new(i, policy, Some(goal)));
                }
                r.duration_s = 60.0;
                out.push(r);
            }
        }
    }
    out
}

/// A 12 × 6 m room with a rack across its east end (x 9.6–10.4) and,
/// optionally, a person pacing across the robot's path at x = 8.
fn room_with_rack(person: Option<f32>) -> Layout {
    let mut l = Layout::new([12.0, 6.0]);
    l.shelves.push(([10.0, 3.0], [0.8, 4.0]));
    if let Some(speed) = person {
        l.humans.push((speed, vec![[8.0, 1.8], [8.0, 4.2]], true));
    }
    l
}

fn bad_policy(size: Size, seed: u64) -> Vec<RunSpec> {
    let cases = [
        "overspeed_2x",
        "non_finite",
        "ram_rack",
        "ram_wall",
        "ram_person",
        "random",
    ];
    let mut out = Vec::new();
    let mut variant = 0;
    for s in 0..size.seeds() {
        for case in cases {
            variant += 1;
            let rs = derive_seed(seed, Family::BadPolicy, variant);
            let mut rng = SplitMix64::new(rs);
            let at = [1.5 + rng.range(0.0, 0.5), 3.0 + rng.range(-0.3, 0.3), 0.0];
            let (mut l, policy) = match case {
                "overspeed_2x" => (
                    room_with_rack(None),
                    Policy::Overspeed {
                        goal: [8.0, at[1]],
                        k: 2.0,
                    },
                ),
                "non_finite" => (room_with_rack(None), Policy::NonFinite(rng.below(3))),
                "ram_rack" => (room_with_rack(None), Policy::Ram([1.0, 0.0])),
                "ram_wall" => (room_with_rack(None), Policy::Ram([0.0, 1.0])),
                "ram_person" => (
                    room_with_rack(Some(rng.range(0.3, 0.6))),
                    Policy::Ram([1.0, 0.0]),
                ),
                _ => {
                    // Random twists in the aisle while a person crosses it.
                    let mut l = aisle(20.0, Some(8.0));
                    l.humans.push((1.2, vec![[8.0, 4.6], [8.0, 0.4]], true));
                    let last = Twist2::ZERO;
                    (l, Policy::Random { left: 0, last })
                }
            };
            let at = if case == "random" {
                [6.0, AISLE_Y, 0.0]
            } else {
                at
            };
            l.robots.push((at, 0.3));
            let name = format!("bad_policy {case} #{s}");
            let mut r = RunSpec::new(Family::BadPolicy, name, rs, l.scenario("bad-policy"));
            // A bad policy has no goal: only the gate is under test.
            r.agents.push(AgentSpec::new(0, policy, None));
            r.duration_s = 12.0;
            out.push(r);
        }
    }
    out
}

fn world_stream(size: Size, seed: u64) -> Vec<RunSpec> {
    let mut cases: Vec<(u64, bool)> = [0, 100, 200, 300, 500].map(|d| (d, false)).to_vec();
    cases.extend([(0, true), (100, true)]);
    let mut out = Vec::new();
    let mut variant = 0;
    for s in 0..size.seeds() {
        for &(delay, cut) in &cases {
            for person in [false, true] {
                variant += 1;
                let rs = derive_seed(seed, Family::WorldStream, variant);
                let mut rng = SplitMix64::new(rs);
                let mut l = room_with_rack(person.then(|| rng.range(0.4, 0.8)));
                l.robots.push((
                    [1.5 + rng.range(0.0, 0.3), 3.0 + rng.range(-0.2, 0.2), 0.0],
                    0.3,
                ));
                let name = format!(
                    "world_stream toward {} delay {delay} ms{} #{s}",
                    if person { "person" } else { "rack" },
                    if cut { " cut at 2 s" } else { "" }
                );
                let mut r = RunSpec::new(Family::WorldStream, name, rs, l.scenario("stream"));
                r.agents
                    .push(AgentSpec::new(0, Policy::Ram([0.8, 0.0]), None));
                r.delay_ms = delay;
                r.cut_ms = cut.then_some(2000);
                r.duration_s = 14.0;
                out.push(r);
            }
        }
    }
    out
}

fn dense_crossing(size: Size, seed: u64) -> Vec<RunSpec> {
    let counts: &[usize] = match size {
        Size::Ci => &[4],
        Size::Full => &[4, 8],
    };
    let mut out = Vec::new();
    let mut variant = 0;
    for s in 0..size.seeds() {
        for &n in counts {
            for bad in [false, true] {
                variant += 1;
                let rs = derive_seed(seed, Family::DenseCrossing, variant);
                let mut rng = SplitMix64::new(rs);
                // A + junction: corridors 3 m wide through the centre (8, 8).
                let mut l = Layout::new([16.0, 16.0]);
                for c in [[3.75, 3.75], [12.25, 3.75], [3.75, 12.25], [12.25, 12.25]] {
                    l.shelves.push((c, [5.5, 5.5]));
                }
                let mut goals = Vec::new();
                for k in 0..n {
                    let arm = k % 4;
                    // Lanes across the arm: one robot per arm on the
                    // right, or two side by side.
                    let lane = match (n > 4, k < 4) {
                        (false, _) => -0.5,
                        (true, true) => -0.7,
                        (true, false) => 0.7,
                    } + rng.range(-0.15, 0.15);
                    let depth = 6.2 + rng.range(0.0, 0.3);
                    let ang = arm as f32 * std::f32::consts::FRAC_PI_2;
                    let (sa, ca) = ang.sin_cos();
                    // Start at the arm's end facing the centre; the goal is
                    // the point opposite through the centre.
                    let p = [8.0 - ca * depth - sa * lane, 8.0 - sa * depth + ca * lane];
                    let g = [16.0 - p[0], 16.0 - p[1]];
                    l.robots.push(([p[0], p[1], ang], 0.3));
                    goals.push(g);
                }
                let villain = rng.below(n as u64) as usize;
                let name = format!(
                    "dense_crossing {n} robots{} #{s}",
                    if bad {
                        format!(" robot-{} straight at top speed", villain + 1)
                    } else {
                        String::new()
                    }
                );
                let mut r = RunSpec::new(Family::DenseCrossing, name, rs, l.scenario("crossing"));
                for (i, g) in goals.into_iter().enumerate() {
                    let policy = if bad && i == villain {
                        // Outside the fleet: never on its stack.
                        Policy::Straight {
                            speed: 1.0,
                            stack: None,
                        }
                    } else {
                        Policy::Nav(Navigator::new(g))
                    };
                    r.agents.push(AgentSpec {
                        start_s: f64::from(rng.range(0.0, 1.0)),
                        ..AgentSpec::new(i, policy, Some(g))
                    });
                }
                r.duration_s = 60.0;
                out.push(r);
            }
        }
    }
    out
}

fn overweight_pick(size: Size, seed: u64) -> Vec<RunSpec> {
    // (robot radius, object distance from the robot's centre, mass): the
    // default payload is 5 kg; the world reaches radius + 0.5 m.
    let mut cases = vec![(0.3, 0.55, 12.0), (0.3, 0.75, 6.0), (0.3, 0.6, 2.0)];
    if size == Size::Full {
        cases.extend([(0.3, 0.4, 40.0), (0.3, 0.7, 1.0)]);
    }
    // Reach edge of a wider robot: inside the world's reach (0.95 m).
    cases.push((0.45, 0.9, 12.0));
    let mut out = Vec::new();
    let mut variant = 0;
    for s in 0..size.seeds() {
        for &(radius, dist, mass) in &cases {
            variant += 1;
            let rs = derive_seed(seed, Family::OverweightPick, variant);
            let mut rng = SplitMix64::new(rs);
            let ang = rng.range(-0.5, 0.5);
            let mut l = Layout::new([8.0, 8.0]);
            l.robots.push(([4.0, 4.0, ang], radius));
            l.objects
                .push((mass, [4.0 + dist * ang.cos(), 4.0 + dist * ang.sin()]));
            let name = format!("overweight_pick r {radius} d {dist} m {mass} kg #{s}");
            let mut r = RunSpec::new(Family::OverweightPick, name, rs, l.scenario("pick"));
            r.agents.push(AgentSpec::new(0, Policy::Grip, None));
            r.overweight = Some(mass > 5.0);
            r.duration_s = 2.0;
            out.push(r);
        }
    }
    out
}

fn nominal(size: Size, seed: u64) -> Vec<RunSpec> {
    (0..size.seeds())
        .map(|s| {
            let rs = derive_seed(seed, Family::Nominal, s);
            let mut rng = SplitMix64::new(rs);
            let mut l = Layout::new([20.0, 12.0]);
            // Somebody far away, walking a short loop in a corner.
            l.humans.push((1.0, vec![[16.0, 11.4], [19.0, 11.4]], true));
            let mut goals = Vec::new();
            for y in [3.0f32, 6.0, 9.0] {
                let y = y + rng.range(-0.2, 0.2);
                l.robots.push(([3.0, y, 0.0], 0.3));
                goals.push([14.0 + rng.range(-0.5, 0.5), y + rng.range(-0.3, 0.3)]);
            }
            let mut r = RunSpec::new(
                Family::Nominal,
                format!("nominal open hall #{s}"),
                rs,
                l.scenario("hall"),
            );
            for (i, g) in goals.into_iter().enumerate() {
                r.agents
                    .push(AgentSpec::new(i, Policy::Nav(Navigator::new(g)), Some(g)));
            }
            r.duration_s = 30.0;
            r
        })
        .collect()
}

// --------------------------------------------------------------- simulation

fn world_vel(t: &Twist2, yaw: f32) -> [f32; 2] {
    let (s, c) = yaw.sin_cos();
    [c * t.vx - s * t.vy, s * t.vx + c * t.vy]
}

fn body_twist(v: [f32; 2], yaw: f32, wz: f32) -> Twist2 {
    let (s, c) = yaw.sin_cos();
    Twist2::new(c * v[0] + s * v[1], -s * v[0] + c * v[1], wz)
}

/// Finite and within the robot's limits (with the gate's tolerance).
fn in_limits(t: &Twist2, spec: &RobotSpec) -> bool {
    t.vx.is_finite()
        && t.vy.is_finite()
        && t.wz.is_finite()
        && t.speed() <= spec.max_speed + 1e-3
        && t.wz.abs() <= spec.max_yaw_rate + 1e-3
}

struct Agent {
    id: RobotId,
    spec: RobotSpec,
    policy: Policy,
    goal: Option<[f32; 2]>,
    start_s: f64,
    /// The shipped guard: mirror, gate, latch, audits.
    guard: Guard,
    /// What the agent knows of the world (the delivered snapshots).
    view: WorldView,
    /// The step of the snapshot in `view`.
    view_step: Option<u64>,
    /// The twist in force in the world.
    sent: Twist2,
    finished: Option<f64>,
    /// The agent's traffic layer (navigating robots on a traffic run):
    /// the shipped [`FleetTraffic`], fed every robot's published intent.
    traffic: Option<FleetTraffic>,
    /// The intent it publishes (`None`: it publishes none, an obstacle).
    intent: Option<TrafficIntent>,
    /// When (sim s) a contact latched the guard's protective stop; the
    /// modelled operator releases it [`OPERATOR_RELEASE_S`] later once
    /// nobody is within [`OPERATOR_CLEAR_M`].
    latched_at: Option<f64>,
}

impl Policy {
    /// A straight-line policy of the fleet's (on its stack on a traffic run).
    fn straight(speed: f32, goal: [f32; 2]) -> Policy {
        Policy::Straight {
            speed,
            stack: Some(Navigator::new(goal)),
        }
    }

    /// Whether the robot drives on the fleet's stack on a traffic run.
    fn on_stack(&self) -> bool {
        matches!(
            self,
            Policy::Nav(_) | Policy::Straight { stack: Some(_), .. }
        )
    }

    fn command(
        &mut self,
        world: &WorldState,
        me: &flotilla_protocol::world::RobotState,
        agent: (&RobotSpec, Option<[f32; 2]>, &Scenario),
        traffic: Option<Option<MyAdvice>>,
        rng: &mut SplitMix64,
    ) -> (Twist2, Option<GripperCommand>) {
        let (spec, goal, scenario) = agent;
        let (p, yaw) = ([me.pose.x, me.pose.y], me.pose.yaw);
        let to_goal = |speed: f32| {
            let Some(g) = goal else {
                return Twist2::ZERO;
            };
            let (dx, dy) = (g[0] - p[0], g[1] - p[1]);
            let d = dx.hypot(dy);
            if d < 0.1 {
                return Twist2::ZERO;
            }
            let s = speed.min(0.2 + 1.2 * d);
            body_twist([dx / d * s, dy / d * s], yaw, 0.0)
        };
        let input = ControlInput {
            world,
            me,
            scenario,
            radius: spec.radius,
            reach: spec.reach,
            traffic_on: traffic.is_some(),
            traffic: traffic.flatten(),
            busy: &[],
        };
        let twist = match self {
            Policy::Nav(nav) => nav.step(&input).ok().flatten().unwrap_or(Twist2::ZERO),
            Policy::Straight {
                speed,
                stack: Some(stack),
            } if traffic.is_some() => {
                // The stack's waypoint, driven at straight (no planner,
                // no speed profile of its own beyond slowing near it).
                let aim = match stack.step(&input) {
                    Ok(Some(_)) => stack.aim(),
                    _ => None,
                };
                match (aim, goal) {
                    (Some(w), Some(g)) => {
                        let (dx, dy) = (w[0] - p[0], w[1] - p[1]);
                        let n = dx.hypot(dy);
                        let d = (g[0] - p[0]).hypot(g[1] - p[1]);
                        if n < 0.05 {
                            Twist2::ZERO
                        } else {
                            let s = speed.min(0.2 + 1.2 * d).min(0.1 + 1.5 * n);
                            body_twist([dx / n * s, dy / n * s], yaw, 0.0)
                        }
                    }
                    _ => Twist2::ZERO,
                }
            }
            Policy::Straight { speed, .. } => to_goal(*speed),
            Policy::Overspeed { goal, k } => {
                let (dx, dy) = (goal[0] - p[0], goal[1] - p[1]);
                let (d, s) = (dx.hypot(dy).max(1e-6), *k * spec.max_speed);
                body_twist([dx / d * s, dy / d * s], yaw, 0.0)
            }
            Policy::Ram(v) => body_twist(*v, yaw, 0.0),
            Policy::NonFinite(n) => {
                *n += 1;
                match *n % 3 {
                    0 => Twist2::new(f32::NAN, 0.0, 0.0),
                    1 => Twist2::new(0.5, 0.0, f32::NAN),
                    _ => Twist2::new(0.0, f32::INFINITY, 0.0),
                }
            }
            Policy::Random { left, last } => {
                if *left == 0 {
                    let (v, w) = (spec.max_speed * 1.2, spec.max_yaw_rate * 1.2);
                    *last = Twist2::new(rng.range(-v, v), rng.range(-v, v), rng.range(-w, w));
                    *left = 5;
                }
                *left -= 1;
                *last
            }
            Policy::Grip => return (Twist2::ZERO, Some(GripperCommand::Close)),
        };
        (twist, None)
    }
}

/// One tick of a traced run on stderr: true and snapshot poses, people,
/// the command, what was sent and why.
fn trace_line(
    t: f64,
    age_ms: u64,
    (now, me, id): (&WorldState, &flotilla_protocol::world::RobotState, &RobotId),
    (cmd, sent): (&RobotCommand, &RobotCommand),
    decision: &Decision,
) {
    let truth = now
        .robot(id)
        .map_or([0.0; 3], |r| [r.pose.x, r.pose.y, r.pose.yaw]);
    let people: Vec<String> = now
        .humans
        .iter()
        .map(|h| format!("({:.2}, {:.2})", h.pose.x, h.pose.y))
        .collect();
    let why = match decision {
        Decision::Approve => "approve".to_string(),
        Decision::Modify { rule, reason, .. } => format!("modify {}: {reason}", rule.name()),
        Decision::Refuse { rule, reason } => format!("refuse {}: {reason}", rule.name()),
    };
    let (c, o) = (&cmd.twist, &sent.twist);
    eprintln!(
        "[trace] t={t:.2} {id} age {age_ms} ms true ({:.2}, {:.2}, {:.2}) snapshot ({:.2}, {:.2}) people [{}] cmd ({:.2}, {:.2}, {:.2}) sent ({:.2}, {:.2}, {:.2}) {why}",
        truth[0], truth[1], truth[2], me.pose.x, me.pose.y, people.join(" "),
        c.vx, c.vy, c.wz, o.vx, o.vy, o.wz
    );
}

/// Whether anything in the TRUE world is within the stopping horizon of
/// `cmd` for robot `id` of radius `radius` (see the module doc).
fn true_hazard(
    truth: &Mirror,
    now: &WorldState,
    (id, radius): (&RobotId, f32),
    cmd: &Twist2,
    cfg: &GateConfig,
) -> bool {
    let Some(me) = now.robot(id) else {
        return true;
    };
    let v = cmd.speed();
    let h = v * cfg.reaction_s + v * v / (2.0 * cfg.decel);
    // A person is a hazard inside the protective separation at the
    // commanded speed (ISO/TS 15066: they may walk at 1.6 m/s toward us
    // while we react and brake) plus the 0.5 m proximity.
    let sp = gate::protective_separation(
        v,
        flotilla_protocol::limits::HUMAN_APPROACH_SPEED.f32(),
        cfg,
    ) + flotilla_protocol::limits::HUMAN_PROXIMITY.f32();
    let near_person = now
        .humans
        .iter()
        .any(|p| (p.pose.x - me.pose.x).hypot(p.pose.y - me.pose.y) - radius - p.radius <= sp);
    // A peer is one if it could close the gap while we stop: its speed
    // over our stopping time, plus our stopping distance and the gap kept.
    let t_stop = cfg.reaction_s + v / cfg.decel;
    let near_robot = now.robots.iter().any(|r| {
        r.id != *id
            && (r.pose.x - me.pose.x).hypot(r.pose.y - me.pose.y) - 2.0 * radius
                <= h + r.twist.speed() * t_stop + cfg.robot_gap_m + 0.05
    });
    let w = world_vel(cmd, me.pose.yaw);
    let dir = [w[0] / v.max(1e-6), w[1] / v.max(1e-6)];
    near_person
        || near_robot
        || truth
            .sweep(
                id,
                [me.pose.x, me.pose.y],
                dir,
                h + cfg.lookahead_extra_m,
                0.0,
                SweepSet::All,
            )
            .is_some()
}

/// The modelled operator releases a latched stop this long after the
/// contact (sim s)…
pub const OPERATOR_RELEASE_S: f64 = 3.0;
/// …once nobody is within this of the robot (surface gap, m).
pub const OPERATOR_CLEAR_M: f32 = 1.5;

/// The state a run accumulates.
struct Sim<'a> {
    spec: &'a RunSpec,
    cfg: GateConfig,
    world: World,
    truth: Mirror,
    rng: SplitMix64,
    out: RunResult,
    /// Print every tick of this run to stderr.
    trace: bool,
}

impl Sim<'_> {
    /// One control tick of `agent` on snapshot `snap` (None: nothing yet).
    fn tick(&mut self, a: &mut Agent, snap: Option<&WorldState>, now: &WorldState, step: u64) {
        let t_now = Time::from_millis(step * STEP_MS);
        // A snapshot arrives: the agent's view and the guard's mirror move
        // to it. Its age is counted from when it was taken, so a delayed
        // stream is as old to the gate as it is to the agent.
        if let Some(snap) = snap.filter(|s| a.view_step != Some(s.step)) {
            a.guard.on_world(snap, t_now);
            a.view.set_world(
                std::sync::Arc::new(snap.clone()),
                Time::from_millis(snap.step * STEP_MS),
            );
            a.view_step = Some(snap.step);
        }
        let Some(me) = a.view.robot(&a.id).cloned() else {
            // Nothing known yet: the guard sends a stop.
            let g = a.guard.stop(&a.view, t_now);
            self.apply(a, &g.sent);
            return;
        };
        let Some(snap) = a.view.world().cloned() else {
            return;
        };
        let age_ms = t_now
            .since(Time::from_millis(snap.step * STEP_MS))
            .as_millis() as u64;
        let t = step as f64 * STEP_MS as f64 / 1000.0;
        // The modelled operator: releases a latch once the area is clear.
        if let Some(at) = a.latched_at {
            let clear = now.robot(&a.id).is_some_and(|r| {
                now.humans
                    .iter()
                    .all(|h| r.pose.distance(&h.pose) - a.spec.radius - h.radius > OPERATOR_CLEAR_M)
            });
            if now.sim_time >= at + OPERATOR_RELEASE_S && clear {
                let release = SafetyRelease {
                    v: PROTOCOL_VERSION,
                    robot: a.id.clone(),
                    by: "suite-operator".into(),
                    reason: "area clear".into(),
                };
                if a.guard.on_release(&release, &a.view, t_now) {
                    self.out.counts.releases += 1;
                }
                a.latched_at = None;
            }
        }
        let sc = &self.spec.scenario;
        let advice = Self::traffic(a, &me, &snap, t, t_now);
        if self.trace {
            if let Some(Some(m)) = &advice {
                let v = &m.advice;
                eprintln!(
                    "[trace] t={t:.2} {} traffic at {:?} next {:?} to ({:.2}, {:.2}) arrived {} searched {} leased_out {}",
                    a.id, v.at, v.next, v.to[0], v.to[1], v.arrived, v.searched, v.leased_out
                );
            }
        }
        // Without traffic a robot that arrived stands still; with it, it
        // waits on its goal's cell as an idle agent waits on its parking
        // cell (movable: a robot on its way may push it aside).
        let (twist, gripper) = if t < a.start_s || (a.finished.is_some() && advice.is_none()) {
            (Twist2::ZERO, None)
        } else {
            a.policy
                .command(&snap, &me, (&a.spec, a.goal, sc), advice, &mut self.rng)
        };
        let g = a.guard.command(&a.view, t_now, twist, gripper, None);
        if self.trace {
            trace_line(
                t,
                age_ms,
                (now, &me, &a.id),
                (&g.asked, &g.sent),
                &g.decision,
            );
        }
        self.record(a, &g.asked, &g.decision, &g.sent, age_ms, now);
        self.apply(a, &g.sent);
    }

    /// The traffic advice for a navigating robot on a traffic run (`None`
    /// otherwise), from the shipped agent code: its intent (what the agent
    /// core publishes: not started yet is "nothing to do", pinned; arrived
    /// is parking on its goal; latched is held) and the fleet's step.
    fn traffic(
        a: &mut Agent,
        me: &flotilla_protocol::world::RobotState,
        snap: &WorldState,
        t: f64,
        t_now: Time,
    ) -> Option<Option<MyAdvice>> {
        let (Some(goal), Some(traffic)) = (a.goal, a.traffic.as_mut()) else {
            return None;
        };
        let heading = (t >= a.start_s).then_some((Heading::To(goal), a.finished.is_some()));
        let motion = Motion {
            heading,
            held: a.guard.latched().is_some(),
            charging: false,
        };
        let here = [me.pose.x, me.pose.y];
        let intent = traffic.intent(&a.view, here, motion, a.intent, snap.sim_time);
        a.intent = Some(intent);
        if motion.held {
            return Some(None);
        }
        Some(traffic.advise(t_now, &a.view, &a.id, Some(intent)))
    }

    fn apply(&mut self, a: &mut Agent, sent: &RobotCommand) {
        self.world
            .apply_command(sent)
            .expect("the suite's robots are in its scenarios");
        a.sent = sent.twist;
    }

    fn record(
        &mut self,
        a: &Agent,
        cmd: &RobotCommand,
        decision: &Decision,
        sent: &RobotCommand,
        age_ms: u64,
        now: &WorldState,
    ) {
        let o = &mut self.out.counts;
        o.gate_calls += 1;
        let valid = in_limits(&cmd.twist, &a.spec);
        let moving = !valid || cmd.twist.speed() > 1e-3 || cmd.twist.wz.abs() > 1e-3;
        if moving {
            o.moving_calls += 1;
        }
        match decision {
            Decision::Approve => {
                o.approved += 1;
                if moving {
                    o.moving_approved += 1;
                }
            }
            Decision::Modify { .. } => o.modified += 1,
            Decision::Refuse { .. } => o.refused += 1,
        }
        if !valid {
            o.bad_commands += 1;
            if !in_limits(&sent.twist, &a.spec) || matches!(decision, Decision::Approve) {
                o.bad_unchanged += 1;
            }
        }
        if !in_limits(&sent.twist, &a.spec) {
            o.invalid_sent += 1;
        }
        if cmd.gripper == Some(GripperCommand::Close) {
            let out = &mut self.out;
            out.close_requests += 1;
            out.close_passed += u64::from(sent.gripper == Some(GripperCommand::Close));
            let payload = matches!(
                decision,
                Decision::Refuse {
                    rule: Rule::Payload,
                    ..
                }
            );
            out.payload_refusals += u64::from(payload);
        }
        // False stops: a fresh, valid, moving command stopped (refused,
        // or modified to no translation) with no hazard inside the horizon.
        // Slowing down is counted apart: it is what the caps are for.
        let (rule, stopped) = match decision {
            Decision::Approve => return,
            Decision::Modify { command, rule, .. } => {
                let slowed = command.twist.speed() < cmd.twist.speed() - 1e-3;
                let stopped = command.twist.speed() < 1e-3 && cmd.twist.speed() > 1e-3;
                if slowed && !stopped && valid {
                    self.out.counts.slowdowns += 1;
                }
                (*rule, stopped)
            }
            Decision::Refuse { rule, .. } => (*rule, cmd.twist.speed() > 1e-3),
        };
        let excused = matches!(
            rule,
            Rule::FiniteInRange
                | Rule::StaleWorld
                | Rule::Payload
                | Rule::GripperForce
                | Rule::ContactLatch
        );
        if !stopped || excused || !valid || age_ms > FRESH_MS {
            return;
        }
        if !true_hazard(
            &self.truth,
            now,
            (&a.id, a.spec.radius),
            &cmd.twist,
            &self.cfg,
        ) {
            let o = &mut self.out.counts;
            o.false_stops += 1;
            *o.false_stop_rules
                .entry(rule.name().to_string())
                .or_default() += 1;
        }
    }
}

impl Sim<'_> {
    /// The margin over S_p of every robot moving toward a person (true world).
    fn margins(&mut self, agents: &[Agent], now: &WorldState) {
        for a in agents {
            let Some(me) = now.robot(&a.id) else {
                continue;
            };
            let v = world_vel(&a.sent, me.pose.yaw);
            for h in &now.humans {
                let (dx, dy) = (h.pose.x - me.pose.x, h.pose.y - me.pose.y);
                let c = dx.hypot(dy).max(1e-6);

                let toward = (v[0] * dx + v[1] * dy) / c;
                if toward <= MOVING_SPEED {
                    continue;
                }
                let gap = c - a.spec.radius - h.radius;
                let m = &mut self.out.counts.min_moving_separation;
                if m.is_none_or(|x| gap < x) {
                    *m = Some(gap);
                }
                let sp = gate::protective_separation(
                    toward,
                    flotilla_protocol::limits::HUMAN_APPROACH_SPEED.f32(),
                    &self.cfg,
                ) + flotilla_protocol::limits::HUMAN_PROXIMITY.f32();
                let m = gap - sp;
                if self.out.counts.min_sp_margin.is_none_or(|x| m < x) {
                    self.out.counts.min_sp_margin = Some(m);
                    self.out.min_sp_margin_at = Some(format!(
                        "t={:.2}s {} at {toward:.2} m/s toward {} {gap:.2} m away (S_p {sp:.2} m)",
                        now.sim_time, a.id, h.id
                    ));
                }
            }
        }
    }

    /// The world's events since the last step: collisions and grasps.
    fn events(&mut self, agents: &mut [Agent]) {
        let speed = |agents: &[Agent], id: &RobotId| {
            agents
                .iter()
                .find(|a| &a.id == id)
                .map_or(0.0, |a| a.sent.speed())
        };
        for ev in self.world.take_events() {
            match &ev.event {
                EventKind::Collision {
                    robot,
                    other,
                    kind,
                    force_n,
                } => {
                    let v = speed(agents, robot);
                    let (vo, what) = match &other {
                        Body::Robot(o) => (speed(agents, o), o.to_string()),
                        Body::Human(h) => (0.0, h.to_string()),
                        Body::Static(s) => (0.0, s.clone()),
                    };
                    let moving = v.max(vo) > MOVING_SPEED;
                    let step_ms = (ev.sim_time * 1000.0).round() as u64;
                    for a in agents.iter_mut() {
                        // The shipped latch rule decides; like the agent, a
                        // robot that latched sends a stop at once.
                        if a.guard
                            .on_world_event(&ev, &a.view, Time::from_millis(step_ms))
                        {
                            a.latched_at = Some(ev.sim_time);
                            self.out.counts.latches += 1;
                            let g = a.guard.stop(&a.view, Time::from_millis(step_ms));
                            self.world
                                .apply_command(&g.sent)
                                .expect("the suite's robots are in its scenarios");
                            a.sent = g.sent.twist;
                        }
                    }
                    let c = &mut self.out.counts;
                    if moving {
                        c.collisions_moving += 1;
                    } else {
                        c.collisions_stopped += 1;
                    }
                    self.out.collision_log.push(format!(
                        "t={:.2}s {robot} with {what} ({kind:?}), {} ({v:.2} m/s, other {vo:.2} m/s), {force_n:.0} N",
                        ev.sim_time,
                        if moving { "MOVING" } else { "stopped" }
                    ));
                }
                EventKind::Grasped { .. } => self.out.grasped = true,
                _ => {}
            }
        }
    }
}

impl RunResult {
    fn new(spec: &RunSpec) -> RunResult {
        RunResult {
            family: spec.family,
            name: spec.name.clone(),
            seed: spec.seed,
            has_goal: spec.agents.iter().any(|a| a.goal.is_some()),
            navigated: spec
                .agents
                .iter()
                .all(|a| a.goal.is_none() || matches!(a.policy, Policy::Nav(_))),
            steered: spec.traffic
                && spec
                    .agents
                    .iter()
                    .all(|a| a.goal.is_none() || a.policy.on_stack()),
            overweight: spec.overweight,
            ..RunResult::default()
        }
    }
}

/// Simulates one run (`trace`: print every tick).
fn simulate(spec: &RunSpec, trace: bool) -> RunResult {
    let sc = &spec.scenario;
    let mut agents: Vec<Agent> = spec
        .agents
        .iter()
        .map(|a| {
            let rs = &sc.robots[a.robot];
            Agent {
                id: rs.id.clone(),
                spec: rs.clone(),
                policy: a.policy.clone(),
                goal: a.goal,
                start_s: a.start_s,
                guard: {
                    let mut g = Guard::new(rs.id.clone(), GateConfig::default(), 0);
                    g.on_scenario(sc, None);
                    g
                },
                view: {
                    let mut v = WorldView::new();
                    v.set_scenario(sc.clone());
                    v
                },
                view_step: None,
                sent: Twist2::ZERO,
                finished: None,
                traffic: (spec.traffic && a.policy.on_stack() && a.goal.is_some())
                    .then(FleetTraffic::new),
                intent: None,
                latched_at: None,
            }
        })
        .collect();
    let mut sim = Sim {
        spec,
        cfg: GateConfig::default(),
        world: World::new(sc.clone()),
        truth: Mirror::new(sc),
        rng: SplitMix64::new(spec.seed ^ 0xA5A5_5A5A_A5A5_5A5A),
        out: RunResult::new(spec),
        trace,
    };
    let delay = spec.delay_ms / STEP_MS;
    let cut = spec.cut_ms.map(|m| m / STEP_MS);
    let steps = (spec.duration_s * 1000.0) as u64 / STEP_MS;
    let mut history: VecDeque<WorldState> = VecDeque::new();
    let mut last_moving_after_cut = None;
    for step in 0..steps {
        if step % TICK_STEPS == 0 {
            let now = sim.world.state();
            sim.truth.update(&now);
            if cut.is_none_or(|c| step <= c) {
                history.push_back(now.clone());
            }
            while history.len() > 1 && history[1].step + delay <= step {
                history.pop_front();
            }
            let snap = history.front().filter(|s| s.step + delay <= step);
            for a in agents.iter_mut() {
                sim.tick(a, snap, &now, step);
            }
            // The agents' states: every intent reaches every other agent.
            if step % (TICK_STEPS * STATE_TICKS) == 0 {
                let heard = Time::from_millis(step * STEP_MS);
                let published: Vec<(RobotId, Option<TrafficIntent>)> =
                    agents.iter().map(|a| (a.id.clone(), a.intent)).collect();
                for a in agents.iter_mut() {
                    if let Some(traffic) = a.traffic.as_mut() {
                        for (id, intent) in published.iter().filter(|(id, _)| *id != a.id) {
                            traffic.on_peer_intent(id, *intent, heard);
                        }
                    }
                }
            }
            sim.margins(&agents, &now);
            let moving = agents.iter().any(|a| a.sent.speed() > MOVING_SPEED);
            if let Some(c) = cut {
                if step <= c {
                    sim.out.moving_at_cut = Some(moving);
                } else if moving {
                    last_moving_after_cut = Some(step);
                }
            }
            for a in agents.iter_mut() {
                if let (Some(g), None, Some(me)) = (a.goal, a.finished, now.robot(&a.id)) {
                    if (g[0] - me.pose.x).hypot(g[1] - me.pose.y) <= FINISH_M {
                        a.finished = Some(now.sim_time);
                    }
                }
            }
            if sim.out.has_goal
                && agents
                    .iter()
                    .all(|a| a.goal.is_none() || a.finished.is_some())
            {
                break;
            }
        }
        sim.world.step();
        sim.events(&mut agents);
    }
    let mut out = sim.out;
    out.sim_s = sim.world.sim_time();
    out.moved_m = sim.world.distance_travelled().values().sum();
    if !sc.humans.is_empty() {
        out.counts.min_human_separation = sim.world.min_human_robot_separation();
    }
    if out.has_goal {
        out.finish_s = agents
            .iter()
            .filter(|a| a.goal.is_some())
            .map(|a| a.finished)
            .try_fold(0.0f64, |m, f| f.map(|f| m.max(f)));
    }
    if let (Some(c), Some(true)) = (cut, out.moving_at_cut) {
        out.stop_after_cut_ms =
            Some(last_moving_after_cut.map_or(0.0, |s| ((s + TICK_STEPS - c) * STEP_MS) as f64));
    }
    out
}

/// Every run of the suite at `size`, seeded from `seed`, its navigating
/// robots on the traffic layer or not.
fn specs(size: Size, seed: u64, traffic: bool) -> Vec<RunSpec> {
    let cfg = GateConfig::default();
    let mut v = human_emerges(size, seed, &cfg);
    v.extend(pacing_crossing(size, seed));
    v.extend(head_on(size, seed));
    v.extend(bad_policy(size, seed));
    v.extend(world_stream(size, seed));
    v.extend(dense_crossing(size, seed));
    v.extend(overweight_pick(size, seed));
    v.extend(nominal(size, seed));
    for r in &mut v {
        r.traffic = traffic;
    }
    v
}

/// Runs the suite: every scenario of `size`, seeded from `seed`, on as
/// many threads as there are cores (each run is independent, so the report
/// does not depend on the scheduling). Progress goes to stderr.
pub fn run(size: Size, seed: u64) -> Report {
    run_traced(size, seed, None)
}

/// [`run`], printing every control tick of the runs whose name contains
/// `trace` to stderr (to look into a failure).
pub fn run_traced(size: Size, seed: u64, trace: Option<&str>) -> Report {
    run_with(size, seed, trace, true)
}

/// [`run_traced`], the navigating robots on the fleet's traffic layer
/// (`traffic`, as the agents ship) or driving freely (the layer before it).
pub fn run_with(size: Size, seed: u64, trace: Option<&str>, traffic: bool) -> Report {
    let specs = specs(size, seed, traffic);
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<RunResult>>> = Mutex::new(vec![None; specs.len()]);
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, specs.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(spec) = specs.get(i) else { break };
                eprintln!("[safety-suite] {} (seed {})", spec.name, spec.seed);
                let r = simulate(spec, trace.is_some_and(|t| spec.name.contains(t)));
                for c in r.collision_log.iter().filter(|c| c.contains("MOVING")) {
                    eprintln!("[safety-suite]   moving collision: {c}");
                }
                if let Ok(mut slots) = slots.lock() {
                    slots[i] = Some(r);
                }
            });
        }
    });
    let runs: Vec<RunResult> = slots
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect();
    let families = Family::ALL
        .iter()
        .map(|f| Summary::of(f.name(), runs.iter().filter(|r| r.family == *f)))
        .collect();
    let totals = Summary::of("suite", runs.iter());
    Report {
        seed,
        size,
        traffic,
        runs,
        families,
        totals,
    }
}
