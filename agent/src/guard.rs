//! The guard: the one way a robot command is made. It keeps the agent's
//! rapier mirror of the world, passes every command through the motion
//! gate ([`crate::gate::check`]), latches a protective stop on a contact
//! over the force limit until an explicit release, and keeps the audit
//! trail of every decision that changed a command. The agent's core and
//! every simulation (the fleet simulation, the adversarial safety suite)
//! drive robots through this same type, so what they measure is what
//! ships. Plain logic: the clock is passed in; audits wait in an outbox.

use crate::clock::Time;
use crate::gate::{self, Decision, GateConfig, Rule};
use crate::view::WorldView;
use flotilla_protocol::command::{
    CommandBasis, DoorCommand, GripperCommand, RobotCommand, MAX_REACTION_MS,
};
use flotilla_protocol::event::{Body, EventKind, WorldEvent};
use flotilla_protocol::geometry::Twist2;
use flotilla_protocol::ids::RobotId;
use flotilla_protocol::safety::{AuditLog, GateVerdict, SafetyAudit, SafetyRelease, AUDIT_KEEP};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldState;
use flotilla_protocol::PROTOCOL_VERSION;
use std::collections::VecDeque;
use world_mirror::Mirror;

/// A command before and after the gate.
#[derive(Debug, Clone)]
pub struct Gated {
    /// What the controller or policy asked for.
    pub asked: RobotCommand,
    /// What goes to the robot.
    pub sent: RobotCommand,
    /// Why (`Approve` when nothing was known yet: a stop is sent then).
    pub decision: Decision,
}

/// One robot's guard.
pub struct Guard {
    id: RobotId,
    config: GateConfig,
    mirror: Option<Mirror>,
    /// A latched protective stop (contact over the force limit): why.
    latch: Option<String>,
    cmd_seq: u64,
    /// The last decision that was not an approval (logged and audited
    /// when it changes, not every tick).
    last_gate: Option<(Rule, GateVerdict)>,
    audit_seq: u64,
    /// Commands the gate modified or refused.
    decisions: u64,
    audits: VecDeque<SafetyAudit>,
    outbox: Vec<SafetyAudit>,
    /// The latest commands' seq and send time, oldest first.
    sent: VecDeque<(u64, Time)>,
    /// Loop-latency samples (when seen, sent → seen applied), oldest first.
    loop_samples: VecDeque<(Time, std::time::Duration)>,
    /// The newest `cmd_seq` a snapshot showed applied.
    seen_seq: u64,
    /// Whether the last tick's loop latency was over the configured
    /// reaction time (logged on change).
    slow_loop: bool,
    /// The slow-loop warnings' rate limit.
    slow_log: SlowLog,
    /// Loop-latency samples taken so far.
    loop_count: u64,
    /// The caps of the task in hand ([`Guard::set_limits`]).
    limits: flotilla_protocol::alloc::TaskLimits,
}

/// A slow command loop is warned of at most this often; the spells in
/// between are counted into the next warning and logged at debug level
/// (under load the loop crosses the reaction time several times a minute).
pub const SLOW_LOG_EVERY: std::time::Duration = std::time::Duration::from_secs(60);

/// When a slow loop was last warned of, and how many slow spells began
/// since (one warning a [`SLOW_LOG_EVERY`] at most).
#[derive(Debug, Default)]
struct SlowLog {
    warned: Option<Time>,
    spells: u32,
}

impl SlowLog {
    /// Logs a change of the loop's state: the first slow spell of a
    /// [`SLOW_LOG_EVERY`] as a warning (with the spells since the last
    /// one), the others and every recovery at debug level.
    fn log(
        &mut self,
        id: &RobotId,
        reaction_s: f32,
        slow: bool,
        latency: std::time::Duration,
        now: Time,
    ) {
        let loop_ms = latency.as_millis() as u64;
        if !slow {
            tracing::debug!(agent = %id, loop_ms, "command loop back within the gate's reaction time");
            return;
        }
        self.spells += 1;
        if self.warned.is_none_or(|at| now.since(at) >= SLOW_LOG_EVERY) {
            tracing::warn!(agent = %id, loop_ms, reaction_ms = (reaction_s * 1000.0) as u64, spells = self.spells, "command loop slower than the gate's reaction time: the gate uses the measured latency");
            self.warned = Some(now);
            self.spells = 0;
        } else {
            tracing::debug!(agent = %id, loop_ms, "command loop slower than the gate's reaction time again");
        }
    }
}

/// A loop-latency summary is logged every this many samples (~30 s).
const LOOP_LOG_EVERY: u64 = 1_500;

/// Send times kept to match the world's `cmd_seq` against (2.5 s at 50 Hz).
const SENT_KEPT: usize = 128;
/// The loop latency is the longest sample this recent.
pub const LOOP_LATENCY_WINDOW: std::time::Duration = std::time::Duration::from_secs(3);

impl Guard {
    /// The guard of robot `id`; its commands are numbered from
    /// `seq_base + 1` (a restarted agent passes a larger base, e.g. wall
    /// micros, so its commands are newer than its predecessor's).
    pub fn new(id: RobotId, config: GateConfig, seq_base: u64) -> Guard {
        Guard {
            id,
            config,
            mirror: None,
            latch: None,
            cmd_seq: seq_base,
            last_gate: None,
            audit_seq: 0,
            decisions: 0,
            audits: VecDeque::new(),
            outbox: Vec::new(),
            sent: VecDeque::new(),
            loop_samples: VecDeque::new(),
            seen_seq: 0,
            slow_loop: false,
            slow_log: SlowLog::default(),
            loop_count: 0,
            limits: Default::default(),
        }
    }

    pub fn config(&self) -> &GateConfig {
        &self.config
    }

    /// Builds the mirror for `scenario` (once), from `world` if known.
    pub fn on_scenario(&mut self, scenario: &Scenario, world: Option<&WorldState>) {
        if self.mirror.is_none() {
            let mut m = Mirror::new(scenario);
            if let Some(w) = world {
                m.update(w);
            }
            self.mirror = Some(m);
        }
    }

    /// Moves the mirror to a new snapshot, arrived at `now`, and times the
    /// command loop by the newest command it shows applied.
    pub fn on_world(&mut self, world: &WorldState, now: Time) {
        if let Some(m) = self.mirror.as_mut() {
            if m.world_step() != Some(world.step) {
                m.update(world);
            }
        }
        let Some(seq) = world.robot(&self.id).map(|r| r.cmd_seq) else {
            return;
        };
        if seq <= self.seen_seq {
            return;
        }
        self.seen_seq = seq;
        while self.sent.front().is_some_and(|(s, _)| *s < seq) {
            self.sent.pop_front();
        }
        if let Some((_, at)) = self.sent.front().filter(|(s, _)| *s == seq) {
            self.loop_samples.push_back((now, now.since(*at)));
            self.loop_count += 1;
            if self.loop_count.is_multiple_of(LOOP_LOG_EVERY) {
                let mut ms: Vec<u64> = self
                    .loop_samples
                    .iter()
                    .map(|(_, d)| d.as_millis() as u64)
                    .collect();
                ms.sort_unstable();
                tracing::info!(
                    agent = %self.id,
                    samples = ms.len(),
                    p50_ms = ms[ms.len() / 2],
                    max_ms = ms[ms.len() - 1],
                    "command loop latency over the last 3 s"
                );
            }
        }
    }

    /// The command loop's latency at `now`: the longest time, among the
    /// samples of the last [`LOOP_LATENCY_WINDOW`], from a command sent to
    /// a snapshot showing it applied (zero when none). It covers the way
    /// out, the world's step and publish period, and the way back.
    pub fn loop_latency(&self, now: Time) -> std::time::Duration {
        self.loop_samples
            .iter()
            .filter(|(at, _)| now.since(*at) <= LOOP_LATENCY_WINDOW)
            .map(|(_, d)| *d)
            .max()
            .unwrap_or_default()
    }

    /// A world event: a contact of this robot over the force limit
    /// latches a protective stop (ISO 3691-4: no automatic restart).
    /// Returns true when it latched now; the caller then sends a stop.
    pub fn on_world_event(&mut self, ev: &WorldEvent, view: &WorldView, now: Time) -> bool {
        let EventKind::Collision {
            robot,
            other,
            kind,
            force_n,
        } = &ev.event
        else {
            return false;
        };
        let mine = robot == &self.id || matches!(other, Body::Robot(r) if r == &self.id);
        if !mine || *force_n <= flotilla_protocol::limits::FORCE_MAX.f32() || self.latch.is_some() {
            return false;
        }
        let with = match other {
            Body::Robot(r) if r == &self.id => robot.to_string(),
            Body::Robot(r) => r.to_string(),
            Body::Human(h) => h.to_string(),
            Body::Static(n) => n.clone(),
        };
        let why = format!(
            "{kind:?} contact with {with} at step {}: {force_n:.0} N over the {} N limit",
            ev.step,
            flotilla_protocol::limits::FORCE_MAX.f32()
        );
        tracing::error!(agent = %self.id, force_n, with = %with, "contact over the force limit: protective stop latched");
        self.latch = Some(why.clone());
        self.audit(
            view,
            now,
            (Rule::ContactLatch, GateVerdict::Refuse),
            why,
            (Twist2::ZERO, Twist2::ZERO),
        );
        self.last_gate = Some((Rule::ContactLatch, GateVerdict::Refuse));
        true
    }

    /// An operator's release: lifts this robot's latch (returns true if
    /// one was lifted); a release for another robot is ignored.
    pub fn on_release(&mut self, r: &SafetyRelease, view: &WorldView, now: Time) -> bool {
        if r.robot != self.id {
            return false;
        }
        let Some(why) = self.latch.take() else {
            return false;
        };
        tracing::warn!(agent = %self.id, by = %r.by, reason = %r.reason, latched = %why, "protective stop released");
        let reason = format!("released by {}: {} (latched: {why})", r.by, r.reason);
        self.audit(
            view,
            now,
            (Rule::ContactLatch, GateVerdict::Release),
            reason,
            (Twist2::ZERO, Twist2::ZERO),
        );
        true
    }

    /// Why a protective stop is latched, if one is.
    /// The caps of the task in hand, held on every command from now on
    /// (`TaskSpec::limits`; the default while idle).
    pub fn set_limits(&mut self, limits: flotilla_protocol::alloc::TaskLimits) {
        self.limits = limits;
    }

    pub fn latched(&self) -> Option<&str> {
        self.latch.as_deref()
    }

    /// Makes the next command and passes it through the gate: approved as
    /// is, replaced by the gate's modification, or turned into a stop.
    /// Without a world, a scenario or the mirror only a stop goes out.
    pub fn command(
        &mut self,
        view: &WorldView,
        now: Time,
        twist: Twist2,
        gripper: Option<GripperCommand>,
        door: Option<DoorCommand>,
    ) -> Gated {
        self.cmd_seq += 1;
        let mut asked = RobotCommand::velocity(self.id.clone(), self.cmd_seq, twist);
        asked.gripper = gripper;
        asked.door = door;
        if self.sent.len() >= SENT_KEPT {
            self.sent.pop_front();
        }
        self.sent.push_back((self.cmd_seq, now));
        while self
            .loop_samples
            .front()
            .is_some_and(|(at, _)| now.since(*at) > LOOP_LATENCY_WINDOW)
        {
            self.loop_samples.pop_front();
        }
        self.gate(view, now, asked)
    }

    /// A stop (the same path as every command).
    pub fn stop(&mut self, view: &WorldView, now: Time) -> Gated {
        self.command(view, now, Twist2::ZERO, None, None)
    }

    fn gate(&mut self, view: &WorldView, now: Time, mut asked: RobotCommand) -> Gated {
        let stop = |c: &RobotCommand| {
            let mut s = c.clone();
            s.twist = Twist2::ZERO;
            s.gripper = None;
            s.door = None;
            s.grip_force_n = None;
            s
        };
        let (Some(world), Some(age), Some(scenario), Some(mirror)) = (
            view.world(),
            view.age(now),
            view.scenario(),
            self.mirror.as_ref(),
        ) else {
            let sent = stop(&asked);
            return Gated {
                asked,
                sent,
                decision: Decision::Approve,
            };
        };
        let (Some(me), Some(spec)) = (world.robot(&self.id), scenario.robot(&self.id)) else {
            let sent = stop(&asked);
            return Gated {
                asked,
                sent,
                decision: Decision::Approve,
            };
        };
        let loop_latency = self.loop_latency(now);
        // The world keeps the gate's premise: this command moves the robot
        // only while the snapshot it is checked on is at most the reaction
        // time the gate allows old (a late snapshot or a late command stops
        // the robot instead of driving it on past what was checked).
        asked.basis = Some(CommandBasis {
            step: world.step,
            reaction_ms: basis_reaction_ms(age, &self.config.reaction_for(loop_latency)),
        });
        let slow = loop_latency.as_secs_f32() + gate::CONTROL_PERIOD_S > self.config.reaction_s;
        if slow != self.slow_loop {
            self.slow_loop = slow;
            self.slow_log
                .log(&self.id, self.config.reaction_s, slow, loop_latency, now);
        }
        let input = gate::GateInput {
            world,
            world_age: age,
            scenario,
            me,
            spec,
            mirror,
            latch: self.latch.as_deref(),
            loop_latency,
            limits: self.limits,
        };
        let decision = gate::check(&asked, &input, &self.config);
        let (sent, rule, verdict, reason) = match &decision {
            Decision::Approve => {
                self.last_gate = None;
                return Gated {
                    sent: asked.clone(),
                    asked,
                    decision,
                };
            }
            Decision::Modify {
                command,
                rule,
                reason,
            } => (command.clone(), *rule, GateVerdict::Modify, reason.clone()),
            Decision::Refuse { rule, reason } => {
                (stop(&asked), *rule, GateVerdict::Refuse, reason.clone())
            }
        };
        if self.last_gate != Some((rule, verdict)) {
            tracing::warn!(agent = %self.id, rule = rule.name(), verdict = ?verdict, reason, "safety gate");
            self.last_gate = Some((rule, verdict));
            self.audit(
                view,
                now,
                (rule, verdict),
                reason,
                (asked.twist, sent.twist),
            );
        }
        self.decisions += 1;
        Gated {
            asked,
            sent,
            decision,
        }
    }

    /// Commands the gate modified or refused so far.
    pub fn decisions(&self) -> u64 {
        self.decisions
    }

    /// Records one audit record on the current world.
    fn audit(
        &mut self,
        view: &WorldView,
        now: Time,
        (rule, verdict): (Rule, GateVerdict),
        reason: String,
        (commanded, sent): (Twist2, Twist2),
    ) {
        let (world_step, world_hash) = view.world().map_or((0, 0), |w| (w.step, world_hash(w)));
        self.audit_seq += 1;
        let record = SafetyAudit {
            v: PROTOCOL_VERSION,
            robot: self.id.clone(),
            seq: self.audit_seq,
            at_ms: now.as_millis(),
            rule: rule.name().to_string(),
            verdict,
            reason,
            commanded,
            sent,
            world_step,
            world_hash,
        };
        if self.audits.len() >= AUDIT_KEEP {
            self.audits.pop_front();
        }
        self.audits.push_back(record.clone());
        self.outbox.push(record);
    }

    /// Audit records made since the last call (to publish).
    pub fn take_audits(&mut self) -> Vec<SafetyAudit> {
        std::mem::take(&mut self.outbox)
    }

    /// The last decisions that changed a command, oldest first.
    pub fn audit_log(&self) -> AuditLog {
        AuditLog {
            v: PROTOCOL_VERSION,
            robot: self.id.clone(),
            records: self.audits.iter().cloned().collect(),
        }
    }
}

/// FNV-1a over the snapshot's step and every pose: names the world a gate
/// decision was made on.
pub fn world_hash(w: &WorldState) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(w.step);
    for r in &w.robots {
        eat(u64::from(r.pose.x.to_bits()) << 32 | u64::from(r.pose.y.to_bits()));
    }
    for p in &w.humans {
        eat(u64::from(p.pose.x.to_bits()) << 32 | u64::from(p.pose.y.to_bits()));
    }
    h
}

/// How long (ms of world time after its snapshot) a command keeps the
/// premise the gate checked it on: the snapshot's age when it was checked
/// (the gate moved this robot's pose on by that much) plus the reaction
/// time it allowed. Rounded up, at least 1 ms.
fn basis_reaction_ms(age: std::time::Duration, cfg: &GateConfig) -> u32 {
    // Up to the next millisecond, past float noise (0.1_f32 is 0.1000000015).
    let ms = ((age.as_secs_f64() + f64::from(cfg.reaction_s)) * 1000.0 - 1e-3).ceil();
    (ms as u32).clamp(1, MAX_REACTION_MS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gate::testkit::{tiny, world};
    use std::time::Duration;

    /// A loop that crosses the reaction time again and again is warned
    /// of once a minute, with the spells since counted into the next
    /// warning, not once a crossing.
    #[test]
    fn a_flapping_slow_loop_is_warned_of_once_a_minute() {
        let id = RobotId::new("worker-1".to_string()).unwrap();
        let mut g = SlowLog::default();
        let ms = Time::from_millis;
        let slow = Duration::from_millis(150);
        g.log(&id, 0.1, true, slow, ms(1_000));
        assert_eq!((g.warned, g.spells), (Some(ms(1_000)), 0));
        for t in [5_000, 20_000, 59_000] {
            g.log(&id, 0.1, false, Duration::ZERO, ms(t - 1_000));
            g.log(&id, 0.1, true, slow, ms(t));
        }
        assert_eq!(
            (g.warned, g.spells),
            (Some(ms(1_000)), 3),
            "no new warning within the minute"
        );
        g.log(&id, 0.1, true, slow, ms(61_000));
        assert_eq!(
            (g.warned, g.spells),
            (Some(ms(61_000)), 0),
            "due again after a minute"
        );
    }

    /// The loop latency is the time from a command sent to the first
    /// snapshot showing the world applied it, the longest of the last
    /// window's samples; older or repeated `cmd_seq`s add nothing.
    #[test]
    fn the_loop_latency_is_timed_from_a_command_to_a_snapshot_showing_it_applied() {
        let sc = tiny();
        let id = RobotId::new("worker-1".to_string()).unwrap();
        let mut g = Guard::new(id, GateConfig::default(), 100);
        let view = WorldView::new();
        let ms = Time::from_millis;
        assert_eq!(g.loop_latency(ms(0)), Duration::ZERO, "unmeasured");
        let first = g
            .command(&view, ms(1_000), Twist2::ZERO, None, None)
            .sent
            .seq;
        let second = g
            .command(&view, ms(1_150), Twist2::ZERO, None, None)
            .sent
            .seq;
        assert_eq!((first, second), (101, 102));
        let mut w = world(&sc, [2.0, 2.0], &[]);
        let me = |w: &mut WorldState, seq: u64| {
            if let Some(r) = w.robots.iter_mut().find(|r| r.id.as_str() == "worker-1") {
                r.cmd_seq = seq;
            }
        };
        me(&mut w, first);
        g.on_world(&w, ms(1_180));
        assert_eq!(g.loop_latency(ms(1_180)), Duration::from_millis(180));
        // The same seq again, and an older one: no new sample.
        g.on_world(&w, ms(1_185));
        me(&mut w, 50);
        g.on_world(&w, ms(1_190));
        me(&mut w, second);
        g.on_world(&w, ms(1_200));
        assert_eq!(
            g.loop_latency(ms(1_200)),
            Duration::from_millis(180),
            "the longest"
        );
        // The window passes with no new sample.
        let _ = g.command(&view, ms(4_500), Twist2::ZERO, None, None);
        assert_eq!(g.loop_latency(ms(4_500)), Duration::ZERO);
    }

    /// Every command carries the snapshot step the gate checked it on and
    /// the time the check holds for: the snapshot's age then plus the
    /// reaction time (a slow loop's, when measured slower).
    #[test]
    fn a_command_carries_the_snapshot_and_the_reaction_time_it_was_checked_for() {
        let sc = tiny();
        let id = RobotId::new("worker-1".to_string()).unwrap();
        let mut g = Guard::new(id, GateConfig::default(), 0);
        let mut w = world(&sc, [2.0, 2.0], &[]);
        w.step = 4_321;
        let mut view = WorldView::new();
        view.set_scenario(sc.clone());
        view.set_world(std::sync::Arc::new(w.clone()), Time::from_millis(1_000));
        g.on_scenario(&sc, Some(&w));
        g.on_world(&w, Time::from_millis(1_000));
        let sent = g
            .command(
                &view,
                Time::from_millis(1_030),
                Twist2::new(0.2, 0.0, 0.0),
                None,
                None,
            )
            .sent;
        assert_eq!(
            sent.basis,
            Some(CommandBasis {
                step: 4_321,
                reaction_ms: 130
            }),
            "30 ms old plus the default 100 ms"
        );
        assert!(sent.twist.vx > 0.0, "{sent:?}");
        // A loop measured at 180 ms: 200 ms of reaction, and the age.
        g.sent.push_back((77, Time::from_millis(1_000)));
        let mut w2 = w.clone();
        w2.step += 1;
        if let Some(r) = w2.robots.iter_mut().find(|r| r.id.as_str() == "worker-1") {
            r.cmd_seq = 77;
        }
        g.on_world(&w2, Time::from_millis(1_180));
        view.set_world(std::sync::Arc::new(w2), Time::from_millis(1_180));
        let sent = g
            .command(&view, Time::from_millis(1_190), Twist2::ZERO, None, None)
            .sent;
        assert_eq!(
            sent.basis.map(|b| (b.step, b.reaction_ms)),
            Some((4_322, 210))
        );
        // Without a world there is nothing to base a move on: a stop
        // without a basis.
        let sent = g
            .command(
                &WorldView::new(),
                Time::from_millis(1_200),
                Twist2::new(0.2, 0.0, 0.0),
                None,
                None,
            )
            .sent;
        assert!(sent.twist.is_zero() && sent.basis.is_none(), "{sent:?}");
    }
}
