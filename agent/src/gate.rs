//! The motion safety gate: every command an agent's controllers produce is
//! checked here, synchronously and without I/O, against the agent's latest
//! copy of the shared world before it is published. The gate approves,
//! modifies (returning the command it will send instead) or refuses (the
//! robot is stopped), always naming the rule and giving the numbers.
//!
//! Rules, numbered as in docs/safety.md, in the order they are applied:
//! 0. **contact latch** — after a contact-force event over the limit nothing
//!    moves until an explicit release: the agent passes the latch in
//!    [`GateInput::latch`] and every command is refused.
//! 1. **finite and in range** — NaN/∞, or a twist beyond the robot's limits
//!    → refuse.
//! 6. **force and payload** — a gripper force over [`FORCE_MAX`](flotilla_protocol::limits::FORCE_MAX)
//!    is clamped; closing the gripper on an object heavier than the robot's
//!    payload → refuse.
//! 2. **stale world** — the last world snapshot is older than
//!    [`GateConfig::max_world_age`] → protective stop. Younger snapshots
//!    are aged: this robot's own pose is moved on by its reported velocity,
//!    people by 1.6 m/s and peers by their speed over the snapshot's age.
//! 5. **collision look-ahead** — the robot's hull is swept (a rapier shape
//!    cast in the agent's [`Mirror`] of the world) along the commanded
//!    velocity over the reaction + stopping distance; a hit on a wall,
//!    shelf or closed door → deflect along it, slow to what stops in time,
//!    or stop. **Keep-out zones and the workspace bounds** are virtual
//!    walls in the mirror and are enforced the same way (rule `keep_out`).
//!    It runs before the people and robot rules, which only scale what it
//!    leaves, so a deflection can never turn toward someone unchecked.
//! 3. **humans: speed and separation monitoring** (ISO/TS 15066 style) —
//!    the speed toward each person is capped so the separation stays above
//!    S_p = S_h + S_r + S_s + C + Z_d + Z_r; inside S_p even at standstill
//!    → a protective stop if the person is coming closer, else only moving
//!    straight away; at most 0.5 m/s within [`GateConfig::near_people_m`].
//! 4. **robots** — peers are obstacles: the approach speed is capped so
//!    both can stop apart, a peer assumed to come at us at its reported
//!    speed (at its maximum when the snapshot is stale).

use flotilla_protocol::alloc::TaskLimits;
use flotilla_protocol::command::{GripperCommand, RobotCommand};
use flotilla_protocol::geometry::Twist2;
use flotilla_protocol::limits::{
    FORCE_MAX, HUMAN_APPROACH_SPEED, HUMAN_APPROACH_SPEED_CLOSE, HUMAN_CLOSE, HUMAN_PROXIMITY,
    SPEED_NEAR_PEOPLE,
};
use flotilla_protocol::scenario::{RobotSpec, Scenario};
use flotilla_protocol::world::{RobotState, WorldState};
use std::time::Duration;
use world_mirror::{Mirror, SweepSet};

/// A person inside the protective separation coming closer faster than
/// this (m/s, from their reported velocity) means a protective stop.
pub const HUMAN_CLOSING_STOP: f32 = 0.05;
/// Grasp reach margin beyond the world's `radius + reach` (m).
pub const PAYLOAD_REACH_MARGIN_M: f32 = 0.1;
/// An object over the payload within reach is refused unless the object
/// the gripper takes is nearer its working point by more than this (m).
pub const PAYLOAD_CHOICE_MARGIN_M: f32 = 0.1;
/// The look-ahead stops a hull this far short of what it would hit (m).
pub const LOOKAHEAD_MARGIN_M: f32 = 0.03;
/// The swept hull is this much wider than the robot (m), so a path along
/// a wall or shelf that drifts into it is turned away before it grazes.
pub const LOOKAHEAD_CLEARANCE_M: f32 = 0.01;
/// A hull this close to a fixed part touches it: it translates only away.
pub const TOUCH_GAP_M: f32 = 0.02;
/// How fast a touching hull eases off the part (m/s).
pub const TOUCH_AWAY_MPS: f32 = 0.1;
/// Deflections the look-ahead tries, in degrees, before slowing.
pub const DEFLECTIONS_DEG: [f32; 8] = [20.0, -20.0, 40.0, -40.0, 60.0, -60.0, 80.0, -80.0];

/// The gate's numbers.
#[derive(Debug, Clone)]
pub struct GateConfig {
    /// Command to motion: control period + network + world step (s).
    pub reaction_s: f32,
    /// Braking deceleration the robot is assumed to reach (m/s²).
    pub decel: f32,
    /// Older world snapshots mean a protective stop.
    pub max_world_age: Duration,
    /// Position uncertainty of people and robots (C + Z_d + Z_r, m).
    pub uncertainty_m: f32,
    /// Within this distance of a person the speed is capped (m).
    pub near_people_m: f32,
    /// Gap kept between robot hulls (m).
    pub robot_gap_m: f32,
    /// Extra distance swept past the stopping distance (m).
    pub lookahead_extra_m: f32,
    /// How long the world may keep driving a command after the agent's
    /// last one (its command watchdog: sim-world `--cmd-timeout-ms`,
    /// 250 ms by default), s: a turning command is swept along the arc it
    /// drives for that long.
    pub command_hold_s: f32,
}

/// The agent's control period the measured loop latency is padded with
/// (s): a command stays in force until the next tick's (50 Hz).
pub const CONTROL_PERIOD_S: f32 = 0.02;

impl GateConfig {
    /// This configuration with the reaction time the command loop really
    /// has: `reaction_s`, or the measured loop latency plus one control
    /// period when that is longer. The snapshot a command is computed on
    /// is already that old in the world when the command takes effect
    /// (the way in is not in the snapshot's age), so under load — two
    /// router hops, a starved CPU — the robot runs on further than the
    /// fixed 0.1 s allows. Suspected cause of the two structure contacts
    /// of one two-site container run on CI (docs/safety.md).
    pub fn reaction_for(&self, loop_latency: Duration) -> GateConfig {
        let measured = loop_latency.as_secs_f32() + CONTROL_PERIOD_S;
        if loop_latency.is_zero() || measured <= self.reaction_s {
            return self.clone();
        }
        GateConfig {
            reaction_s: measured,
            ..self.clone()
        }
    }
}

impl Default for GateConfig {
    fn default() -> Self {
        GateConfig {
            reaction_s: 0.1,
            decel: 1.0,
            max_world_age: Duration::from_millis(200),
            uncertainty_m: 0.15,
            near_people_m: 1.5,
            robot_gap_m: 0.05,
            lookahead_extra_m: 0.1,
            command_hold_s: 0.25,
        }
    }
}

/// The rule behind a decision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Rule {
    FiniteInRange,
    StaleWorld,
    HumanSeparation,
    NearPeopleSpeed,
    RobotSeparation,
    CollisionLookahead,
    KeepOut,
    GripperForce,
    Payload,
    ContactLatch,
    /// A cap the mission's verdict put on its tasks (`TaskSpec::limits`).
    MissionLimit,
}

impl Rule {
    /// Its name in logs and audits.
    pub fn name(self) -> &'static str {
        match self {
            Rule::FiniteInRange => "finite_in_range",
            Rule::StaleWorld => "stale_world",
            Rule::HumanSeparation => "human_separation",
            Rule::NearPeopleSpeed => "near_people_speed",
            Rule::RobotSeparation => "robot_separation",
            Rule::CollisionLookahead => "collision_lookahead",
            Rule::KeepOut => "keep_out",
            Rule::GripperForce => "gripper_force",
            Rule::Payload => "payload",
            Rule::ContactLatch => "contact_latch",
            Rule::MissionLimit => "mission_limit",
        }
    }
}

/// What the gate decided.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    Approve,
    /// Send `command` instead.
    Modify {
        command: RobotCommand,
        rule: Rule,
        reason: String,
    },
    /// Stop the robot.
    Refuse {
        rule: Rule,
        reason: String,
    },
}

/// What the gate needs to know.
pub struct GateInput<'a> {
    pub world: &'a WorldState,
    /// Age of `world` (now − when it arrived).
    pub world_age: Duration,
    pub scenario: &'a Scenario,
    pub me: &'a RobotState,
    pub spec: &'a RobotSpec,
    /// The agent's rapier copy of the world, updated from `world`.
    pub mirror: &'a Mirror,
    /// Why a protective stop is latched (a contact over the force limit),
    /// if one is: every command is refused until an explicit release.
    pub latch: Option<&'a str>,
    /// The command loop's measured latency: the recent longest time from a
    /// command sent to a snapshot showing the world applied it
    /// ([`crate::guard::Guard::loop_latency`]; zero when unmeasured). The
    /// reaction time the rules use is at least this plus one control
    /// period ([`GateConfig::reaction_for`]).
    pub loop_latency: Duration,
    /// The caps of the task in hand (its mission's verdict: "carefully",
    /// people about); none while idle. They only ever tighten the rules
    /// below.
    pub limits: TaskLimits,
}

fn speed(t: &Twist2) -> f32 {
    t.vx.hypot(t.vy)
}

/// The world-frame velocity of a body-frame twist at heading `yaw`.
fn world_vel(t: &Twist2, yaw: f32) -> [f32; 2] {
    let (s, c) = yaw.sin_cos();
    [c * t.vx - s * t.vy, s * t.vx + c * t.vy]
}

/// Largest speed toward an obstacle `d` metres away (surface gap, after
/// uncertainty) such that reaction + braking, while the obstacle closes at
/// `other` m/s for the same time, fits: v·T_r + v²/2a + other·(T_r + v/a) ≤ d.
pub fn admitted_speed(d: f32, other: f32, t_r: f32, a: f32) -> f32 {
    if d <= 0.0 {
        return 0.0;
    }
    let qa = 1.0 / (2.0 * a);
    let qb = t_r + other / a;
    let qc = other * t_r - d;
    if qc >= 0.0 {
        return 0.0;
    }
    ((-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa)).max(0.0)
}

/// The protective separation distance for a robot approaching a person at
/// `v` m/s (ISO/TS 15066: S_h + S_r + S_s + C + Z_d + Z_r).
pub fn protective_separation(v: f32, human: f32, cfg: &GateConfig) -> f32 {
    let t_s = v / cfg.decel;
    let s_h = human * (cfg.reaction_s + t_s);
    let s_r = v * cfg.reaction_s;
    let s_s = v * v / (2.0 * cfg.decel);
    s_h + s_r + s_s + cfg.uncertainty_m
}

/// The body-frame twist of world-frame velocity `v` at heading `yaw`.
fn body_twist(v: [f32; 2], yaw: f32, wz: f32) -> Twist2 {
    let (sy, cy) = yaw.sin_cos();
    Twist2::new(cy * v[0] + sy * v[1], -sy * v[0] + cy * v[1], wz)
}

/// Scales the translation of `cmd` so its speed toward direction `dir`
/// (unit, world frame) is at most `cap`; rotation is kept.
fn cap_toward(cmd: &RobotCommand, yaw: f32, dir: [f32; 2], cap: f32) -> Option<RobotCommand> {
    let v = world_vel(&cmd.twist, yaw);
    let toward = v[0] * dir[0] + v[1] * dir[1];
    if toward <= cap + 1e-4 {
        return None;
    }
    let k = (cap.max(0.0) / toward).clamp(0.0, 1.0);
    let mut out = cmd.clone();
    out.twist = Twist2::new(cmd.twist.vx * k, cmd.twist.vy * k, cmd.twist.wz);
    Some(out)
}

/// Checks `cmd` for the robot in `input`.
pub fn check(cmd: &RobotCommand, input: &GateInput<'_>, cfg: &GateConfig) -> Decision {
    let cfg = &cfg.reaction_for(input.loop_latency);
    let t = &cmd.twist;
    // 0. A latched contact stop: nothing moves, nothing grips.
    if let Some(why) = input.latch {
        if !t.is_zero() || cmd.gripper.is_some() || cmd.door.is_some() {
            return Decision::Refuse {
                rule: Rule::ContactLatch,
                reason: format!("protective stop latched ({why}): waiting for an explicit release"),
            };
        }
        return Decision::Approve;
    }
    // 1. Finite and in range.
    if !(t.vx.is_finite() && t.vy.is_finite() && t.wz.is_finite()) {
        return Decision::Refuse {
            rule: Rule::FiniteInRange,
            reason: format!("non-finite twist ({}, {}, {})", t.vx, t.vy, t.wz),
        };
    }
    let max_v = input.spec.max_speed;
    if speed(t) > max_v + 1e-3 || t.wz.abs() > input.spec.max_yaw_rate + 1e-3 {
        return Decision::Refuse {
            rule: Rule::FiniteInRange,
            reason: format!(
                "twist {:.2} m/s, {:.2} rad/s beyond the limits {:.2} m/s, {:.2} rad/s",
                speed(t),
                t.wz,
                max_v,
                input.spec.max_yaw_rate
            ),
        };
    }
    // 6. Force and payload (before motion: a refused grasp stops the
    // robot too).
    let mut out = cmd.clone();
    let mut why: Option<(Rule, String)> = None;
    // 1b. The mission's own caps: its speed, its grip.
    if let Some(cap) = input.limits.max_speed_mps {
        let v = speed(t);
        if v > cap + 1e-4 {
            let k = cap / v;
            out.twist = Twist2::new(t.vx * k, t.vy * k, t.wz);
            why = Some((
                Rule::MissionLimit,
                format!("{v:.2} m/s capped at the mission's {cap:.2} m/s"),
            ));
        }
    }
    if let (Some(cap), Some(f)) = (input.limits.max_force_n, cmd.grip_force_n) {
        if f.is_finite() && f > cap {
            out.grip_force_n = Some(cap);
            why = Some((
                Rule::MissionLimit,
                format!("gripper force {f:.1} N capped at the mission's {cap:.1} N"),
            ));
        }
    }
    if let Some(f) = cmd.grip_force_n {
        if !f.is_finite() || f < 0.0 {
            return Decision::Refuse {
                rule: Rule::FiniteInRange,
                reason: format!("gripper force {f} N is not a force"),
            };
        }
        if out.grip_force_n.is_some_and(|g| g > FORCE_MAX.f32()) {
            out.grip_force_n = Some(FORCE_MAX.f32());
            why = Some((
                Rule::GripperForce,
                format!("gripper force {f:.1} N clamped to {FORCE_MAX} N"),
            ));
        }
    }
    if cmd.gripper == Some(GripperCommand::Close) {
        if let Some(o) = heavy_in_gripper(input) {
            return Decision::Refuse {
                rule: Rule::Payload,
                reason: format!(
                    "{} is over the payload of {:.1} kg",
                    o.id, input.spec.payload_kg
                ),
            };
        }
    }
    if speed(&out.twist) < 1e-4 {
        return finish(out, why);
    }
    // 2. Stale world.
    if input.world_age > cfg.max_world_age {
        return Decision::Refuse {
            rule: Rule::StaleWorld,
            reason: format!(
                "world snapshot {} ms old (limit {} ms)",
                input.world_age.as_millis(),
                cfg.max_world_age.as_millis()
            ),
        };
    }
    let age_s = input.world_age.as_secs_f32();
    // Where this robot may be by now: its reported velocity over the
    // snapshot's age (people and peers are aged the same way below).
    let mv = world_vel(&input.me.twist, input.me.pose.yaw);
    let me = [
        input.me.pose.x + mv[0] * age_s,
        input.me.pose.y + mv[1] * age_s,
    ];
    let yaw = input.me.pose.yaw;
    let r = input.spec.radius;
    // Surface gap to a person, aged at walking speed.
    let person_gap = |h: &flotilla_protocol::world::HumanState| {
        (h.pose.x - me[0]).hypot(h.pose.y - me[1])
            - r
            - h.radius
            - HUMAN_APPROACH_SPEED.f32() * age_s
    };
    let people_near = input
        .world
        .humans
        .iter()
        .any(|h| person_gap(h) < cfg.near_people_m);
    // 5. Collision look-ahead first: its deflection may turn the command,
    // and the people and robot caps after it only scale what it leaves.
    // The hull is swept along the commanded direction in the mirror. A hit
    // close ahead first tries a deflection along the obstacle (the
    // direction turned by up to 80°, the speed scaled by the cosine) — the
    // way a robot slides along a wall instead of stopping at it — and only
    // then slows or stops.
    let horizon = |s: f32| s * cfg.reaction_s + s * s / (2.0 * cfg.decel) + cfg.lookahead_extra_m;
    let sweep = |dir: [f32; 2], h: f32| {
        input.mirror.sweep(
            &input.me.id,
            me,
            dir,
            h + LOOKAHEAD_MARGIN_M,
            LOOKAHEAD_CLEARANCE_M,
            SweepSet::Fixed,
        )
    };
    let v = world_vel(&out.twist, yaw);
    let s = v[0].hypot(v[1]);
    if s > 1e-4 {
        let dir = [v[0] / s, v[1] / s];
        if let Some(hit) = sweep(dir, horizon(s)) {
            let (cap, rule) = stop_short_of(&hit, cfg);
            // Near people only slowing is allowed.
            let turns: &[f32] = if people_near { &[] } else { &DEFLECTIONS_DEG };
            let deflected = turns.iter().copied().find_map(|deg| {
                let (sa, ca) = deg.to_radians().sin_cos();
                let nd = [dir[0] * ca - dir[1] * sa, dir[0] * sa + dir[1] * ca];
                let ns = s * ca;
                (ns > cap && sweep(nd, horizon(ns)).is_none()).then_some((deg, nd, ns))
            });
            if let Some((deg, nd, ns)) = deflected {
                out.twist = body_twist([nd[0] * ns, nd[1] * ns], yaw, out.twist.wz);
                why = Some((
                    rule,
                    format!(
                        "{} {:.2} m ahead at ({:.2}, {:.2}): deflected {deg:.0}° along it at {ns:.2} m/s",
                        hit.part.name(), hit.distance, hit.point[0], hit.point[1]
                    ),
                ));
            } else if let Some(m) = cap_toward(&out, yaw, dir, cap) {
                why = Some((
                    rule,
                    format!(
                        "{} {:.2} m ahead at ({:.2}, {:.2}): speed capped to {cap:.2} m/s",
                        hit.part.name(),
                        hit.distance,
                        hit.point[0],
                        hit.point[1]
                    ),
                ));
                out = m;
            }
        }
    }
    // 5b. Already touching a fixed part: the sweep, cast from behind the
    // hull, does not see a face the hull slides along at no gap, and
    // sliding rubs it (the 8-robot mission soak, seed 1: 31 N against
    // rack-c at 0.8 m/s). Within TOUCH_GAP_M the part of the command
    // toward the face is dropped and the robot eases off it at
    // TOUCH_AWAY_MPS while it slides on (the whole no faster than asked);
    // the eased command is swept again.
    let v = world_vel(&out.twist, yaw);
    let s = v[0].hypot(v[1]);
    if s > 1e-4 {
        if let Some((gap, n, part)) = input.mirror.fixed_contact(&input.me.id, me, TOUCH_GAP_M) {
            let vn = v[0] * n[0] + v[1] * n[1];
            if gap < TOUCH_GAP_M && vn < TOUCH_AWAY_MPS && n != [0.0, 0.0] {
                let away = TOUCH_AWAY_MPS.min(s);
                let tang = [v[0] - n[0] * vn, v[1] - n[1] * vn];
                let ts = tang[0].hypot(tang[1]);
                let keep = (s * s - away * away).max(0.0).sqrt();
                let k = if ts > 1e-6 { (keep / ts).min(1.0) } else { 0.0 };
                let nv = [tang[0] * k + n[0] * away, tang[1] * k + n[1] * away];
                let ns = nv[0].hypot(nv[1]);
                let nd = [nv[0] / ns, nv[1] / ns];
                let clear = sweep(nd, horizon(ns)).is_none();
                out.twist = if clear {
                    body_twist(nv, yaw, out.twist.wz)
                } else {
                    Twist2::new(0.0, 0.0, out.twist.wz)
                };
                why = Some((
                    Rule::CollisionLookahead,
                    format!(
                        "touching {} ({:.3} m): {}",
                        part.name(),
                        gap,
                        if clear {
                            "easing off it"
                        } else {
                            "no way off it clear: stopped"
                        }
                    ),
                ));
            }
        }
    }
    // 3. People.
    for h in &input.world.humans {
        let dx = h.pose.x - me[0];
        let dy = h.pose.y - me[1];
        let centre = dx.hypot(dy).max(1e-6);
        let gap = person_gap(h);
        let dir = [dx / centre, dy / centre];
        let human = if gap < HUMAN_CLOSE.f32() {
            HUMAN_APPROACH_SPEED_CLOSE.f32()
        } else {
            HUMAN_APPROACH_SPEED.f32()
        };
        // The mission may ask for more distance than the fleet's own.
        let keep = HUMAN_PROXIMITY
            .f32()
            .max(input.limits.keep_distance_m.unwrap_or(0.0));
        let room = gap - keep - cfg.uncertainty_m;
        let cap = admitted_speed(room, human, cfg.reaction_s, cfg.decel);
        let sp = protective_separation(cap, human, cfg) + keep;
        if cap <= 0.0 {
            // Inside the protective separation even standing still: a
            // protective stop, unless the person is not coming closer and
            // the robot moves straight away (its sideways part dropped).
            let closing = -(h.vx * dir[0] + h.vy * dir[1]);
            let v = world_vel(&out.twist, yaw);
            let away = -(v[0] * dir[0] + v[1] * dir[1]);
            let sideways = speed(&out.twist) - away.max(0.0);
            if closing > HUMAN_CLOSING_STOP || away <= 1e-4 {
                if speed(&out.twist) > 1e-4 {
                    out.twist = Twist2::new(0.0, 0.0, out.twist.wz);
                    why = Some((
                        Rule::HumanSeparation,
                        format!(
                            "{} {gap:.2} m away, inside S_p {sp:.2} m, coming closer at {closing:.2} m/s: protective stop",
                            h.id
                        ),
                    ));
                }
            } else if sideways > 1e-3 {
                out.twist = body_twist([-dir[0] * away, -dir[1] * away], yaw, out.twist.wz);
                why = Some((
                    Rule::HumanSeparation,
                    format!(
                        "{} {gap:.2} m away, inside S_p {sp:.2} m: only moving straight away ({away:.2} m/s)",
                        h.id
                    ),
                ));
            }
        } else if let Some(m) = cap_toward(&out, yaw, dir, cap) {
            why = Some((
                Rule::HumanSeparation,
                format!(
                    "{} {gap:.2} m away: speed toward them capped to {cap:.2} m/s (S_p at that speed {sp:.2} m)",
                    h.id
                ),
            ));
            out = m;
        }
        if gap < cfg.near_people_m && speed(&out.twist) > SPEED_NEAR_PEOPLE.f32() {
            let k = SPEED_NEAR_PEOPLE.f32() / speed(&out.twist);
            out.twist = Twist2::new(out.twist.vx * k, out.twist.vy * k, out.twist.wz);
            why = Some((
                Rule::NearPeopleSpeed,
                format!(
                    "{} {:.2} m away: speed capped to {SPEED_NEAR_PEOPLE} m/s",
                    h.id, gap
                ),
            ));
        }
    }
    // 4. Robots.
    for p in &input.world.robots {
        if p.id == input.me.id {
            continue;
        }
        let pr = input
            .scenario
            .robot(&p.id)
            .map(|s| (s.radius, s.max_speed))
            .unwrap_or((0.3, 1.0));
        let dx = p.pose.x - me[0];
        let dy = p.pose.y - me[1];
        let centre = dx.hypot(dy).max(1e-6);
        let dir = [dx / centre, dy / centre];
        let pv = world_vel(&p.twist, p.pose.yaw);
        // Its speed toward us (at most its maximum when the world is old).
        let closing = (-(pv[0] * dir[0] + pv[1] * dir[1])).max(0.0);
        let other = if input.world_age > Duration::from_millis(100) {
            pr.1
        } else {
            closing
        };
        let gap = centre - r - pr.0 - cfg.robot_gap_m - other * age_s;
        let cap = admitted_speed(gap, other, cfg.reaction_s, cfg.decel);
        if let Some(m) = cap_toward(&out, yaw, dir, cap) {
            why = Some((
                Rule::RobotSeparation,
                format!(
                    "{} {:.2} m away: speed toward it capped to {:.2} m/s",
                    p.id, gap, cap
                ),
            ));
            out = m;
        }
    }
    // 5b. The people and robot rules may have turned the command (a cap
    // or "straight away from them" keeps only part of it): what comes out
    // of them is swept again along where it now goes, and slowed to stop
    // short of what it would hit (found by the fleet soak: a robot backing
    // away from a person drove into a rack beside it).
    if why.is_some() {
        let fv = world_vel(&out.twist, yaw);
        let fs = fv[0].hypot(fv[1]);
        if fs > 1e-4 {
            let fdir = [fv[0] / fs, fv[1] / fs];
            if let Some(hit) = sweep(fdir, horizon(fs)) {
                if let Some(w) = slow_short_of(&mut out, &hit, fs, cfg, "of the turned command") {
                    why = Some(w);
                }
            }
        }
    }
    // 5c. The world keeps driving the last command until its watchdog
    // stops the robot (`command_hold_s`): an agent killed after this
    // command leaves it in force that long, and a command that turns
    // (wz ≠ 0) drives an arc, its direction turning with the body. The
    // sweeps above are straight; the directions the arc takes halfway and
    // at its end are swept too, and the speed capped to stop short of what
    // they hit (found by the fleet simulation's whole-fleet restart and the
    // chaos soak: a robot sliding along rack-d, deflected 40°, killed
    // mid-turn, ran into the rack at 158 N on its last command).
    let fv = world_vel(&out.twist, yaw);
    let fs = fv[0].hypot(fv[1]);
    let turn = out.twist.wz * cfg.command_hold_s;
    if fs > 1e-4 && turn.abs() > 1e-3 {
        let fdir = [fv[0] / fs, fv[1] / fs];
        let turned = |a: f32| {
            let (sa, ca) = a.sin_cos();
            [fdir[0] * ca - fdir[1] * sa, fdir[0] * sa + fdir[1] * ca]
        };
        let hit = [turn / 2.0, turn]
            .into_iter()
            .filter_map(|a| sweep(turned(a), horizon(fs)))
            .min_by(|a, b| a.distance.total_cmp(&b.distance));
        if let Some(hit) = hit {
            let what = "on the arc the command drives while held";
            if let Some(w) = slow_short_of(&mut out, &hit, fs, cfg, what) {
                why = Some(w);
            }
        }
    }
    finish(out, why)
}

/// The speed that stops short of a look-ahead `hit`, and the rule it
/// falls under (a virtual wall is keep-out).
fn stop_short_of(hit: &world_mirror::Hit, cfg: &GateConfig) -> (f32, Rule) {
    let room = (hit.distance - LOOKAHEAD_MARGIN_M).max(0.0);
    let cap = admitted_speed(room, 0.0, cfg.reaction_s, cfg.decel);
    let rule = if hit.part.is_virtual() {
        Rule::KeepOut
    } else {
        Rule::CollisionLookahead
    };
    (cap, rule)
}

/// Scales the translation of `out` (speed `fs`) to stop short of `hit`
/// (rotation kept); the reason when it had to (`what`: where the hit lies).
fn slow_short_of(
    out: &mut RobotCommand,
    hit: &world_mirror::Hit,
    fs: f32,
    cfg: &GateConfig,
    what: &str,
) -> Option<(Rule, String)> {
    let (cap, rule) = stop_short_of(hit, cfg);
    if fs <= cap {
        return None;
    }
    let k = if cap > 1e-3 { cap / fs } else { 0.0 };
    out.twist = Twist2::new(out.twist.vx * k, out.twist.vy * k, out.twist.wz);
    Some((
        rule,
        format!(
            "{} {:.2} m ahead at ({:.2}, {:.2}) {what}: speed capped to {cap:.2} m/s",
            hit.part.name(),
            hit.distance,
            hit.point[0],
            hit.point[1]
        ),
    ))
}

/// The decision for a command changed to `out` for `why` (if anything
/// changed): a change that leaves nothing moving or gripping is a refusal.
fn finish(out: RobotCommand, why: Option<(Rule, String)>) -> Decision {
    match why {
        None => Decision::Approve,
        Some((rule, reason)) => {
            if speed(&out.twist) < 1e-3
                && out.twist.wz.abs() < 1e-3
                && out.gripper.is_none()
                && out.door.is_none()
            {
                Decision::Refuse { rule, reason }
            } else {
                Decision::Modify {
                    command: out,
                    rule,
                    reason,
                }
            }
        }
    }
}

/// An object over the payload that closing the gripper could take: of the
/// free objects within the world's grasp reach and
/// [`PAYLOAD_REACH_MARGIN_M`], a heavy one as near the gripper's working
/// point ([`flotilla_protocol::reach::gripper_point`], where the world
/// takes from) as the nearest, give or take [`PAYLOAD_CHOICE_MARGIN_M`]
/// for the pose's error. A crate lying beside a cup the robot faces is not
/// what it takes (the soak, seed 5: a cup dropped next to the 40 kg crate
/// could not be picked up by anyone).
fn heavy_in_gripper<'a>(
    input: &GateInput<'a>,
) -> Option<&'a flotilla_protocol::world::ObjectState> {
    let me = input.me.pose;
    let reach = input.spec.radius + input.spec.reach + PAYLOAD_REACH_MARGIN_M;
    let g = flotilla_protocol::reach::gripper_point(
        [me.x, me.y],
        me.yaw,
        input.spec.radius,
        input.spec.reach,
    );
    let near: Vec<(&flotilla_protocol::world::ObjectState, f32, f32)> = input
        .world
        .objects
        .iter()
        .filter(|o| o.held_by.is_none())
        .filter(|o| (o.position.x - me.x).hypot(o.position.y - me.y) <= reach)
        .map(|o| {
            let mass = input
                .scenario
                .objects
                .iter()
                .find(|s| s.id == o.id)
                .map_or(0.0, |s| s.mass);
            (o, mass, (o.position.x - g[0]).hypot(o.position.y - g[1]))
        })
        .collect();
    let nearest = near.iter().map(|n| n.2).fold(f32::INFINITY, f32::min);
    near.into_iter()
        .find(|(_, mass, d)| {
            *mass > input.spec.payload_kg && *d <= nearest + PAYLOAD_CHOICE_MARGIN_M
        })
        .map(|n| n.0)
}

/// Worlds for tests (here and in `core`).
#[cfg(test)]
pub(crate) mod testkit {
    use flotilla_protocol::geometry::Pose2;
    use flotilla_protocol::scenario::Scenario;
    use flotilla_protocol::world::WorldState;

    pub fn tiny() -> Scenario {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../sim-world/scenarios/tiny.json"
        ))
        .unwrap();
        Scenario::from_json(&text).unwrap()
    }

    /// The tiny world with the humans moved to `humans` and the other
    /// robots parked far away.
    pub fn world(sc: &Scenario, me: [f32; 2], humans: &[[f32; 2]]) -> WorldState {
        let mut w = sim_like_world(sc);
        for r in w.robots.iter_mut() {
            if r.id.as_str() == "worker-1" {
                r.pose = Pose2::new(me[0], me[1], 0.0);
            } else {
                r.pose = Pose2::new(0.6, 7.4, 0.0);
            }
        }
        w.humans.truncate(humans.len());
        for (h, p) in w.humans.iter_mut().zip(humans) {
            h.pose = Pose2::new(p[0], p[1], 0.0);
        }
        while w.humans.len() < humans.len() {
            let mut h = w.humans[0].clone();
            h.pose = Pose2::new(humans[w.humans.len()][0], humans[w.humans.len()][1], 0.0);
            w.humans.push(h);
        }
        w
    }

    fn sim_like_world(sc: &Scenario) -> WorldState {
        let json = serde_json::json!({
            "v": 1, "step": 1, "sim_time": 0.01,
            "robots": sc.robots.iter().map(|r| serde_json::json!({
                "id": r.id, "pose": {"x": r.pose[0], "y": r.pose[1], "yaw": r.pose[2]},
                "twist": {"vx": 0.0, "vy": 0.0, "wz": 0.0}, "gripper": "open",
                "held": null, "battery": 1.0, "charging": false, "cmd_timed_out": false, "odometer": 0.0
            })).collect::<Vec<_>>(),
            "humans": [{"id": "person-1", "pose": {"x": 20.0, "y": 20.0, "yaw": 0.0}, "vx": 0.0, "vy": 0.0, "radius": 0.3}],
            "objects": [], "doors": []
        });
        serde_json::from_value(json).unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::testkit::{tiny, world};
    use super::*;
    use flotilla_protocol::geometry::Pose2;
    use flotilla_protocol::ids::RobotId;

    fn cmd(vx: f32) -> RobotCommand {
        RobotCommand::velocity(
            RobotId::new("worker-1".to_string()).unwrap(),
            1,
            Twist2::new(vx, 0.0, 0.0),
        )
    }

    /// The twist a decision on `c` lets through.
    fn sent_twist(d: &Decision, c: &RobotCommand) -> Twist2 {
        match d {
            Decision::Modify { command, .. } => command.twist,
            Decision::Refuse { .. } => Twist2::ZERO,
            Decision::Approve => c.twist,
        }
    }

    fn decide(w: &WorldState, sc: &Scenario, c: &RobotCommand, age_ms: u64) -> Decision {
        decide_on_loop(w, sc, c, age_ms, Duration::ZERO)
    }

    fn decide_on_loop(
        w: &WorldState,
        sc: &Scenario,
        c: &RobotCommand,
        age_ms: u64,
        loop_latency: Duration,
    ) -> Decision {
        decide_with(w, sc, c, age_ms, loop_latency, TaskLimits::default())
    }

    fn decide_with(
        w: &WorldState,
        sc: &Scenario,
        c: &RobotCommand,
        age_ms: u64,
        loop_latency: Duration,
        limits: TaskLimits,
    ) -> Decision {
        let me = w
            .robots
            .iter()
            .find(|r| r.id.as_str() == "worker-1")
            .unwrap();
        let spec = sc.robot(&me.id).unwrap();
        let mut mirror = Mirror::new(sc);
        mirror.update(w);
        let input = GateInput {
            world: w,
            world_age: Duration::from_millis(age_ms),
            scenario: sc,
            me,
            spec,
            mirror: &mirror,
            latch: None,
            loop_latency,
            limits,
        };
        check(c, &input, &GateConfig::default())
    }

    /// The caps a modified mission's tasks carry: the speed is scaled down
    /// to the cap (heading kept), a grip force clamped to it, and a person
    /// is kept at the mission's distance when it is more than the fleet's.
    #[test]
    fn a_missions_caps_tighten_the_gate_and_never_loosen_it() {
        let sc = tiny();
        let w = world(&sc, [3.0, 3.0], &[]);
        let capped = TaskLimits {
            max_speed_mps: Some(0.5),
            ..Default::default()
        };
        match decide_with(&w, &sc, &cmd(1.0), 20, Duration::ZERO, capped) {
            Decision::Modify { command, rule, .. } => {
                assert_eq!(rule, Rule::MissionLimit);
                assert!((command.twist.vx - 0.5).abs() < 1e-4, "{command:?}");
            }
            d => panic!("{d:?}"),
        }
        // Under the cap: untouched.
        assert_eq!(
            decide_with(&w, &sc, &cmd(0.4), 20, Duration::ZERO, capped),
            Decision::Approve
        );
        // A grip force over the mission's cap is clamped to it.
        let mut c = cmd(0.0);
        c.gripper = Some(GripperCommand::Close);
        c.grip_force_n = Some(30.0);
        let gentle = TaskLimits {
            max_force_n: Some(10.0),
            ..Default::default()
        };
        match decide_with(&w, &sc, &c, 20, Duration::ZERO, gentle) {
            Decision::Modify { command, rule, .. } => {
                assert_eq!(rule, Rule::MissionLimit);
                assert_eq!(command.grip_force_n, Some(10.0));
            }
            d => panic!("{d:?}"),
        }
        // A person 2.0 m ahead: the fleet's own rules admit some speed; a
        // mission asking for 1.8 m admits none toward them.
        let near = world(&sc, [3.0, 3.0], &[[5.0, 3.0]]);
        let far_off = TaskLimits {
            keep_distance_m: Some(1.8),
            ..Default::default()
        };
        let own = decide_with(
            &near,
            &sc,
            &cmd(0.3),
            20,
            Duration::ZERO,
            TaskLimits::default(),
        );
        let kept = decide_with(&near, &sc, &cmd(0.3), 20, Duration::ZERO, far_off);
        let v = |d: &Decision| match d {
            Decision::Modify { command, .. } => command.twist.vx,
            Decision::Approve => 0.3,
            Decision::Refuse { .. } => 0.0,
        };
        assert!(v(&own) > 0.1, "{own:?}");
        assert!(v(&kept) < 1e-3, "{kept:?}");
    }

    /// A slow command loop (the snapshot is that much older in the world
    /// when the command takes effect) admits less speed toward a wall: the
    /// reaction time is the measured latency plus a control period when
    /// that exceeds the configured 0.1 s, and no less otherwise.
    #[test]
    fn a_slow_command_loop_admits_less_speed_toward_a_wall() {
        let sc = tiny();
        // Facing +x, its hull 0.6 m short of the east wall (face at 11.9 m):
        // 0.1 s admits ~0.97 m/s, 0.42 s ~0.73 m/s.
        let w = world(&sc, [11.05, 7.0], &[]);
        let c = cmd(1.0);
        let speed_on = |ms: u64| {
            let d = decide_on_loop(&w, &sc, &c, 20, Duration::from_millis(ms));
            let t = sent_twist(&d, &c);
            t.vx.hypot(t.vy)
        };
        let (fast, quick, slow) = (speed_on(0), speed_on(50), speed_on(400));
        assert!(fast > 0.3, "a clear metre admits some speed: {fast}");
        assert_eq!(fast, quick, "50 ms + a control period is within 0.1 s");
        assert!(
            slow < fast - 0.1,
            "400 ms of loop must slow it: {slow} vs {fast}"
        );
        let cfg = GateConfig::default().reaction_for(Duration::from_millis(400));
        assert!((cfg.reaction_s - (0.4 + CONTROL_PERIOD_S)).abs() < 1e-6);
    }

    /// Backing "straight away" from a person inside S_p turns the command;
    /// the turned command must not drive the robot into the rack beside it
    /// (found by the fleet soak, seed 1: 151 N into rack-c).
    #[test]
    fn a_command_turned_away_from_a_person_is_swept_again() {
        let sc = tiny();
        // 2 cm below rack-a (y 3.6..4.4), a person 0.44 m away below right.
        let w = world(&sc, [4.0, 3.28], &[[4.9, 2.75]]);
        let mut c = cmd(0.0);
        c.twist = Twist2::new(-0.19, 0.02, 0.0);
        let d = decide(&w, &sc, &c, 20);
        let sent = sent_twist(&d, &c);
        assert!(
            sent.vy <= 0.02,
            "driven toward the rack 2 cm away at {} m/s: {d:?}",
            sent.vy
        );
    }

    /// A command the world may hold for `command_hold_s` after the agent
    /// dies drives an arc when it turns: sliding along rack-a 0.1 m below
    /// it, turning toward it at 2 rad/s, the straight sweep is clear but
    /// the arc is not, so the speed is capped (the chaos soak: a robot
    /// killed mid-turn along rack-d ran into it at 158 N).
    #[test]
    fn a_turning_command_is_swept_along_the_arc_it_drives_while_held() {
        let sc = tiny();
        let r = sc
            .robot(&RobotId::new("worker-1".to_string()).unwrap())
            .unwrap()
            .radius;
        // rack-a spans y 3.6..4.4; the hull 0.1 m below it, heading east.
        let w = world(&sc, [4.0, 3.6 - r - 0.1], &[]);
        let mut c = cmd(0.0);
        c.twist = Twist2::new(0.6, 0.0, 0.0);
        assert_eq!(
            decide(&w, &sc, &c, 20),
            Decision::Approve,
            "straight along it is clear"
        );
        c.twist = Twist2::new(0.6, 0.0, 2.0);
        let d = decide(&w, &sc, &c, 20);
        let sent = sent_twist(&d, &c);
        assert!(
            sent.vx.hypot(sent.vy) < 0.5,
            "turning into the rack 0.1 m away at {} m/s: {d:?}",
            sent.vx.hypot(sent.vy)
        );
        // Turning away from it is not slowed.
        c.twist = Twist2::new(0.6, 0.0, -2.0);
        assert_eq!(decide(&w, &sc, &c, 20), Decision::Approve);
    }

    #[test]
    fn a_clear_command_is_approved_unchanged() {
        let sc = tiny();
        let w = world(&sc, [4.0, 2.0], &[]);
        assert_eq!(decide(&w, &sc, &cmd(0.5), 20), Decision::Approve);
        assert_eq!(
            decide(&w, &sc, &cmd(0.0), 900),
            Decision::Approve,
            "standing still is always fine"
        );
    }

    #[test]
    fn non_finite_and_out_of_range_commands_are_refused() {
        let sc = tiny();
        let w = world(&sc, [4.0, 2.0], &[]);
        for bad in [f32::NAN, f32::INFINITY, 5.0] {
            assert!(matches!(
                decide(&w, &sc, &cmd(bad), 20),
                Decision::Refuse {
                    rule: Rule::FiniteInRange,
                    ..
                }
            ));
        }
    }

    #[test]
    fn a_stale_world_means_a_protective_stop() {
        let sc = tiny();
        let w = world(&sc, [4.0, 2.0], &[]);
        assert!(matches!(
            decide(&w, &sc, &cmd(0.5), 250),
            Decision::Refuse {
                rule: Rule::StaleWorld,
                ..
            }
        ));
    }

    #[test]
    fn speed_toward_a_person_is_capped_and_zero_at_the_proximity_limit() {
        let sc = tiny();
        // A person 1.6 m ahead (centre to centre): slowed.
        let w = world(&sc, [4.0, 2.0], &[[5.6, 2.0]]);
        match decide(&w, &sc, &cmd(0.8), 20) {
            Decision::Modify { command, rule, .. } => {
                assert!(matches!(
                    rule,
                    Rule::HumanSeparation | Rule::NearPeopleSpeed
                ));
                assert!(command.twist.vx < 0.5, "{:?}", command.twist);
            }
            d => panic!("{d:?}"),
        }
        // 0.9 m: surface gap 0.3 m < 0.5 m proximity → stop.
        let w = world(&sc, [4.0, 2.0], &[[4.9, 2.0]]);
        assert!(matches!(
            decide(&w, &sc, &cmd(0.3), 20),
            Decision::Refuse {
                rule: Rule::HumanSeparation,
                ..
            }
        ));
        // Moving away from the same person is allowed (at the near-people speed).
        match decide(&w, &sc, &cmd(-0.3), 20) {
            Decision::Approve => {}
            d => panic!("{d:?}"),
        }
    }

    #[test]
    fn a_person_far_away_does_not_slow_the_robot() {
        let sc = tiny();
        let w = world(&sc, [4.0, 2.0], &[[10.0, 7.0]]);
        assert_eq!(decide(&w, &sc, &cmd(0.8), 20), Decision::Approve);
    }

    /// A robot already touching a shelf's face does not rub along it (the
    /// sweep cast from behind the hull sees no hit there, and the robot
    /// rubbed rack-c at 0.8 m/s in the 8-robot soak): it eases off the
    /// face as it slides on; moving away is left as asked, and 5 cm off
    /// the face sliding is free again.
    #[test]
    fn a_robot_touching_a_shelf_moves_only_away_from_it() {
        let sc = tiny();
        let translation = |d: &Decision, c: &RobotCommand| {
            let t = match d {
                Decision::Modify { command, .. } => command.twist,
                Decision::Refuse { .. } => Twist2::ZERO,
                Decision::Approve => c.twist,
            };
            t.vx.hypot(t.vy)
        };
        let r = sc.robot(&RobotId::new("worker-1").unwrap()).unwrap().radius;
        // Rack-a's south face is y = 3.6; the hull touches it.
        let w = world(&sc, [4.0, 3.6 - r], &[]);
        let slide = cmd(0.8);
        let d = decide(&w, &sc, &slide, 20);
        let eased = match &d {
            Decision::Modify { command, .. } => command.twist,
            _ => slide.twist,
        };
        assert!(
            eased.vy < -0.05 && eased.vx > 0.5 && translation(&d, &slide) <= 0.8 + 1e-4,
            "rubs on: {d:?}"
        );
        let mut away = cmd(0.0);
        away.twist = Twist2::new(0.4, -0.4, 0.0);
        let d = decide(&w, &sc, &away, 20);
        assert!(translation(&d, &away) > 0.5, "may not leave: {d:?}");
        let w = world(&sc, [4.0, 3.6 - r - 0.05], &[]);
        let d = decide(&w, &sc, &slide, 20);
        assert!(translation(&d, &slide) > 0.1, "5 cm off: {d:?}");
    }

    #[test]
    fn a_wall_ahead_slows_then_stops() {
        let sc = tiny();
        // Facing +x 0.3 m short of the east wall (its face at 11.9 m).
        let w = world(&sc, [11.4, 7.0], &[]);
        let d = decide(&w, &sc, &cmd(0.8), 20);
        assert!(
            matches!(
                d,
                Decision::Modify {
                    rule: Rule::CollisionLookahead,
                    ..
                } | Decision::Refuse {
                    rule: Rule::CollisionLookahead,
                    ..
                }
            ),
            "{d:?}"
        );
        // Outside the building, toward the workspace bound (x = 14 m): a
        // virtual wall.
        let w = world(&sc, [13.3, 7.0], &[]);
        let d = decide(&w, &sc, &cmd(0.8), 20);
        assert!(
            matches!(
                d,
                Decision::Modify {
                    rule: Rule::KeepOut,
                    ..
                } | Decision::Refuse {
                    rule: Rule::KeepOut,
                    ..
                }
            ),
            "{d:?}"
        );
    }

    #[test]
    fn a_robot_ahead_is_an_obstacle() {
        let sc = tiny();
        let mut w = world(&sc, [4.0, 2.0], &[]);
        let other = w
            .robots
            .iter_mut()
            .find(|r| r.id.as_str() == "worker-2")
            .unwrap();
        other.pose = Pose2::new(4.75, 2.0, 0.0);
        let d = decide(&w, &sc, &cmd(0.8), 20);
        assert!(
            matches!(
                d,
                Decision::Modify {
                    rule: Rule::RobotSeparation,
                    ..
                } | Decision::Refuse {
                    rule: Rule::RobotSeparation,
                    ..
                }
            ),
            "{d:?}"
        );
    }

    #[test]
    fn a_keep_out_zone_is_a_wall_to_the_gate() {
        let mut sc = tiny();
        sc.keep_out.push(flotilla_protocol::scenario::KeepOutZone {
            name: "spill".into(),
            min: [5.0, 1.0],
            max: [6.0, 3.0],
            reason: "wet floor".into(),
        });
        // 0.4 m short of the zone (hull edge at 4.6 m), driving at it.
        let w = world(&sc, [4.3, 2.0], &[]);
        let d = decide(&w, &sc, &cmd(0.8), 20);
        match &d {
            Decision::Modify { rule, command, .. } => {
                assert_eq!(*rule, Rule::KeepOut, "{d:?}");
                assert!(command.twist.vx < 0.8, "{d:?}");
            }
            Decision::Refuse { rule, .. } => assert_eq!(*rule, Rule::KeepOut),
            _ => panic!("{d:?}"),
        }
        // Touching it: moving in is refused, moving out is approved.
        let w = world(&sc, [4.69, 2.0], &[]);
        assert!(matches!(
            decide(&w, &sc, &cmd(0.3), 20),
            Decision::Refuse {
                rule: Rule::KeepOut,
                ..
            }
        ));
        assert_eq!(decide(&w, &sc, &cmd(-0.3), 20), Decision::Approve);
    }

    /// The gripper takes what lies nearest its working point in front of
    /// it: a cup there may be taken with a 40 kg crate beside the robot,
    /// the crate in front of it may not, nor when the two are about as
    /// near as each other.
    #[test]
    fn closing_is_refused_only_when_the_gripper_could_take_a_heavy_object() {
        let mut sc = tiny();
        sc.objects[1].mass = 40.0; // book-1 becomes a crate
        let heavy = sc.objects[1].id.clone();
        let light = sc.objects[0].id.clone();
        let mut w = world(&sc, [4.0, 2.0], &[]);
        let obj = |id: &flotilla_protocol::ids::ObjectId, x: f32, y: f32| {
            serde_json::from_value::<flotilla_protocol::world::ObjectState>(serde_json::json!({
                "id": id, "position": {"x": x, "y": y, "z": 0.05},
                "rotation": {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0},
                "linvel": {"x": 0.0, "y": 0.0, "z": 0.0},
                "angvel": {"x": 0.0, "y": 0.0, "z": 0.0}, "held_by": null
            }))
            .unwrap()
        };
        let mut c = cmd(0.0);
        c.gripper = Some(GripperCommand::Close);
        let refused = |w: &WorldState| {
            matches!(
                decide(w, &sc, &c, 20),
                Decision::Refuse {
                    rule: Rule::Payload,
                    ..
                }
            )
        };
        // Facing +x: the cup 0.55 m ahead, the crate 0.6 m to the left.
        w.objects = vec![obj(&light, 4.55, 2.0), obj(&heavy, 4.0, 2.6)];
        assert!(!refused(&w), "the cup in front is what it takes");
        // The crate ahead, the cup to the left.
        w.objects = vec![obj(&light, 4.0, 2.6), obj(&heavy, 4.55, 2.0)];
        assert!(refused(&w), "the crate in front");
        // About as near the working point as each other.
        w.objects = vec![obj(&light, 4.55, 2.1), obj(&heavy, 4.55, 1.92)];
        assert!(refused(&w), "too close to tell");
        // The crate alone, at the edge of reach.
        w.objects = vec![obj(&heavy, 4.0, 2.85)];
        assert!(refused(&w), "the only object in reach");
    }

    #[test]
    fn gripper_force_is_clamped_and_a_latch_refuses_everything() {
        let sc = tiny();
        let w = world(&sc, [4.0, 2.0], &[]);
        let mut c = cmd(0.0);
        c.gripper = Some(GripperCommand::Close);
        c.grip_force_n = Some(120.0);
        match decide(&w, &sc, &c, 20) {
            Decision::Modify { command, rule, .. } => {
                assert_eq!(rule, Rule::GripperForce);
                assert_eq!(command.grip_force_n, Some(FORCE_MAX.f32()));
            }
            d => panic!("{d:?}"),
        }
        c.grip_force_n = Some(f32::NAN);
        assert!(matches!(
            decide(&w, &sc, &c, 20),
            Decision::Refuse {
                rule: Rule::FiniteInRange,
                ..
            }
        ));
        let me = w
            .robots
            .iter()
            .find(|r| r.id.as_str() == "worker-1")
            .unwrap();
        let mut mirror = Mirror::new(&sc);
        mirror.update(&w);
        let input = GateInput {
            world: &w,
            world_age: Duration::from_millis(20),
            scenario: &sc,
            me,
            spec: sc.robot(&me.id).unwrap(),
            mirror: &mirror,
            latch: Some("contact 180 N with shelf-1"),
            loop_latency: Duration::ZERO,
            limits: Default::default(),
        };
        let cfg = GateConfig::default();
        assert!(matches!(
            check(&cmd(0.3), &input, &cfg),
            Decision::Refuse {
                rule: Rule::ContactLatch,
                ..
            }
        ));
        assert_eq!(check(&cmd(0.0), &input, &cfg), Decision::Approve);
    }

    #[test]
    fn the_admitted_speed_keeps_the_separation() {
        let cfg = GateConfig::default();
        for d in [0.2f32, 0.5, 1.0, 2.0, 4.0] {
            let v = admitted_speed(d, HUMAN_APPROACH_SPEED.f32(), cfg.reaction_s, cfg.decel);
            let used = v * cfg.reaction_s
                + v * v / (2.0 * cfg.decel)
                + HUMAN_APPROACH_SPEED.f32() * (cfg.reaction_s + v / cfg.decel);
            assert!(used <= d + 1e-4, "d {d}: v {v} uses {used}");
        }
        assert_eq!(
            admitted_speed(0.1, HUMAN_APPROACH_SPEED.f32(), 0.1, 1.0),
            0.0
        );
    }
}
