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
use flotilla_protocol::command::{DoorCommand, GripperCommand, RobotCommand};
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
}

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

    /// Moves the mirror to a new snapshot.
    pub fn on_world(&mut self, world: &WorldState) {
        if let Some(m) = self.mirror.as_mut() {
            if m.world_step() != Some(world.step) {
                m.update(world);
            }
        }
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
        if !mine || *force_n <= gate::CONTACT_FORCE_MAX_N || self.latch.is_some() {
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
            gate::CONTACT_FORCE_MAX_N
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
        self.gate(view, now, asked)
    }

    /// A stop (the same path as every command).
    pub fn stop(&mut self, view: &WorldView, now: Time) -> Gated {
        self.command(view, now, Twist2::ZERO, None, None)
    }

    fn gate(&mut self, view: &WorldView, now: Time, asked: RobotCommand) -> Gated {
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
        let input = gate::GateInput {
            world,
            world_age: age,
            scenario,
            me,
            spec,
            mirror,
            latch: self.latch.as_deref(),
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
