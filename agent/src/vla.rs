//! The learned policy behind the [`Controller`] trait (`--policy vla`).
//!
//! Division of labour, as on a real robot with a learned policy over a
//! navigation stack: the scripted expert of the step keeps running beside
//! the policy as that stack — it plans the path and gives the next
//! waypoint, decides when the step is done or has failed (from the
//! world's own record: at the goal, holding the object), and makes the
//! recovery manoeuvres (backing away from someone it is stuck against).
//! The policy decides every command while the stack gives it a waypoint,
//! and, in a pick-up's final approach, where nothing is given, finds the
//! object in its camera, drives to it and closes the gripper. It never sees
//! an object's pose.
//!
//! The policy falls back to the expert for the rest of the step (logged,
//! counted in [`PolicyStats`]) when its uncertainty stays over the model's
//! threshold, when it stalls, or when the model fails to run. Every command
//! still passes the safety gate, whichever controller made it.

use crate::controller::{ControlInput, ControlOutput, Controller, Heading};
use flotilla_policy::contract::{self, Guidance, Primitive, TOKENS};
use flotilla_policy::model::Policy;
use flotilla_protocol::alloc::{Action, TaskSpec};
use flotilla_protocol::command::GripperCommand;
use flotilla_protocol::geometry::Twist2;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use world_mirror::camera::Camera;

/// Ticks in a row over the uncertainty threshold before falling back
/// (0.1 s at 50 Hz).
pub const UNCERTAIN_TICKS: u32 = 5;
/// Seconds the policy may drive without getting 0.3 m closer to the
/// stack's goal before falling back (the traffic step's holds and people
/// crossing make the expert wait this long too).
pub const STALL_S: f64 = 15.0;
/// Seconds of final approach without a grasp before falling back.
pub const APPROACH_STALL_S: f64 = 8.0;
/// A look-for is done when its object lies within this bearing (rad) and
/// the gripper's reach.
pub const FOUND_BEARING: f32 = 0.35;
/// A primitive is acted on at this probability or more.
pub const PRIMITIVE_P: f32 = 0.5;

/// What the policy did, for the agent's logs and the evaluation.
#[derive(Debug, Default)]
pub struct PolicyStats {
    /// Ticks the policy's command was driven.
    pub policy_ticks: AtomicU64,
    /// Of those, ticks in the final approach (no waypoint given: the
    /// object found in the camera).
    pub approach_ticks: AtomicU64,
    /// Gripper closes the policy commanded.
    pub policy_closes: AtomicU64,
    /// Of those, closes the stack withheld: the gripper would not have
    /// taken the step's object (out of reach, or another object nearer
    /// the gripper).
    pub closes_withheld: AtomicU64,
    /// Ticks the stack's own command was driven (recovery manoeuvres,
    /// working on the spot, steps the policy does not cover).
    pub stack_ticks: AtomicU64,
    /// Ticks after a fallback, driven by the expert.
    pub fallback_ticks: AtomicU64,
    /// Steps that fell back, by reason.
    pub fell_back_uncertain: AtomicU64,
    pub fell_back_stalled: AtomicU64,
    pub fell_back_error: AtomicU64,
    /// Steps the policy started.
    pub steps: AtomicU64,
    /// Total inference time (ns) and runs.
    pub infer_ns: AtomicU64,
    pub infer_runs: AtomicU64,
}

impl PolicyStats {
    /// Steps that fell back, all reasons.
    pub fn fell_back(&self) -> u64 {
        self.fell_back_uncertain.load(Ordering::Relaxed)
            + self.fell_back_stalled.load(Ordering::Relaxed)
            + self.fell_back_error.load(Ordering::Relaxed)
    }
}

/// The policy as an agent holds it: the model, its camera (built for the
/// scenario at the first step) and its counters.
#[derive(Debug)]
pub struct VlaSetup {
    pub policy: Policy,
    pub stats: PolicyStats,
    camera: Mutex<Option<Arc<Camera>>>,
}

impl VlaSetup {
    /// The setup for a loaded policy.
    pub fn new(policy: Policy) -> VlaSetup {
        VlaSetup {
            policy,
            stats: PolicyStats::default(),
            camera: Mutex::new(None),
        }
    }

    fn camera(&self, input: &ControlInput<'_>) -> Arc<Camera> {
        let mut c = self.camera.lock().unwrap_or_else(|p| p.into_inner());
        c.get_or_insert_with(|| Arc::new(Camera::new(input.scenario)))
            .clone()
    }
}

pub use crate::controller::step_name;

/// Drives a covered step with the policy, the expert beside it.
pub struct VlaController {
    expert: Box<dyn Controller>,
    action: Action,
    target: Option<String>,
    setup: Arc<VlaSetup>,
    tokens: [i64; TOKENS],
    fallback: Option<&'static str>,
    over: u32,
    best: f32,
    best_at: Option<f64>,
    approach_since: Option<f64>,
    /// The expert's command on the last tick the policy drove.
    label: Option<crate::controller::Label>,
}

impl VlaController {
    /// The policy driving a step whose expert is `expert` and whose
    /// instruction is `instruction`.
    pub fn new(
        expert: Box<dyn Controller>,
        spec: &TaskSpec,
        setup: Arc<VlaSetup>,
        instruction: &str,
    ) -> Self {
        setup.stats.steps.fetch_add(1, Ordering::Relaxed);
        let tokens = setup.policy.tokens(instruction);
        VlaController {
            expert,
            action: spec.action,
            target: spec.target.clone(),
            setup,
            tokens,
            fallback: None,
            over: 0,
            best: f32::INFINITY,
            best_at: None,
            approach_since: None,
            label: None,
        }
    }

    /// Why it fell back, if it did.
    pub fn fell_back(&self) -> Option<&'static str> {
        self.fallback
    }

    fn fall_back(&mut self, why: &'static str, input: &ControlInput<'_>) {
        let s = &self.setup.stats;
        match why {
            "uncertain" => s.fell_back_uncertain.fetch_add(1, Ordering::Relaxed),
            "stalled" => s.fell_back_stalled.fetch_add(1, Ordering::Relaxed),
            _ => s.fell_back_error.fetch_add(1, Ordering::Relaxed),
        };
        tracing::warn!(robot = %input.me.id, controller = self.expert.name(), reason = why,
            "the policy falls back to the scripted expert for the rest of this step");
        self.fallback = Some(why);
    }

    /// A look-for's end in the final approach: the named object within
    /// the gripper's reach and straight ahead (the stack judges it from
    /// the world, as a robot's object detector would).
    fn found(&self, input: &ControlInput<'_>) -> bool {
        let Some(id) = self.target.as_deref() else {
            return false;
        };
        let Some(o) = input.world.objects.iter().find(|o| o.id.as_str() == id) else {
            return false;
        };
        let p = input.me.pose;
        let (dx, dy) = (o.position.x - p.x, o.position.y - p.y);
        let bearing = (dy.atan2(dx) - p.yaw + std::f32::consts::PI)
            .rem_euclid(std::f32::consts::TAU)
            - std::f32::consts::PI;
        dx.hypot(dy) < input.radius + input.reach && bearing.abs() < FOUND_BEARING
    }

    /// Whether the policy has stopped making progress (world time `now`).
    fn stalled(&mut self, g: &Guidance, input: &ControlInput<'_>) -> bool {
        let now = input.world.sim_time;
        if g.final_approach {
            let since = *self.approach_since.get_or_insert(now);
            return now - since > APPROACH_STALL_S;
        }
        self.approach_since = None;
        let Some(goal) = g.goal else {
            return false;
        };
        let d = (goal[0] - input.me.pose.x).hypot(goal[1] - input.me.pose.y);
        let at = *self.best_at.get_or_insert(now);
        if d < self.best - 0.3 {
            self.best = d;
            self.best_at = Some(now);
            return false;
        }
        // Held by the traffic step (the waypoint is where it stands): not
        // the policy's stall.
        let held = g
            .waypoint
            .is_some_and(|w| (w[0] - input.me.pose.x).hypot(w[1] - input.me.pose.y) < 0.05);
        // Held near a person (the gate slows or stops every controller
        // there, the expert too): not the policy's stall either.
        let near_person = input.world.humans.iter().any(|h| {
            (h.pose.x - input.me.pose.x).hypot(h.pose.y - input.me.pose.y) < PERSON_HOLD_M
        });
        if held || near_person {
            self.best_at = Some(now);
            return false;
        }
        now - at > STALL_S
    }
}

/// Within this distance of a person (centre to centre, m) a step that
/// makes no progress is the gate's doing (rule 3b caps the speed within
/// 1.5 m of a person's hull), not the policy's stall.
const PERSON_HOLD_M: f32 = 2.0;

impl Controller for VlaController {
    fn name(&self) -> &'static str {
        self.expert.name()
    }

    fn heading(&self) -> Option<Heading> {
        self.expert.heading()
    }

    fn waiting(&self) -> bool {
        self.expert.waiting()
    }

    fn guidance(&self) -> Guidance {
        self.expert.guidance()
    }

    fn expert_label(&self) -> Option<crate::controller::Label> {
        self.label
    }

    fn tick(&mut self, input: &ControlInput<'_>) -> ControlOutput {
        self.label = None;
        let expert = self.expert.tick(input);
        let setup = self.setup.clone();
        let stats = &setup.stats;
        if !matches!(expert, ControlOutput::Drive { .. }) || self.expert.waiting() {
            return expert;
        }
        if self.fallback.is_some() {
            stats.fallback_ticks.fetch_add(1, Ordering::Relaxed);
            return expert;
        }
        let g = self.expert.guidance();
        if g.final_approach && self.action == Action::LookFor && self.found(input) {
            return ControlOutput::Done(format!(
                "found {} (in view, within reach)",
                self.target.as_deref().unwrap_or("")
            ));
        }
        // Holding another object than the step's (a close took the one
        // nearest the gripper): the stack sets it down first.
        let holds_other = input
            .me
            .held
            .as_ref()
            .is_some_and(|h| Some(h.as_str()) != self.target.as_deref());
        if (g.waypoint.is_none() && !g.final_approach)
            || (self.action == Action::PickUp && holds_other)
        {
            stats.stack_ticks.fetch_add(1, Ordering::Relaxed);
            return expert;
        }
        if self.stalled(&g, input) {
            if let Some(o) = self
                .target
                .as_deref()
                .and_then(|id| input.world.objects.iter().find(|o| o.id.as_str() == id))
            {
                let p = input.me.pose;
                let (dx, dy) = (o.position.x - p.x, o.position.y - p.y);
                tracing::debug!(robot = %input.me.id, final_approach = g.final_approach,
                    distance = dx.hypot(dy), bearing = (dy.atan2(dx) - p.yaw), reach = input.radius + input.reach,
                    "stalled beside the object");
            }
            self.fall_back("stalled", input);
            stats.fallback_ticks.fetch_add(1, Ordering::Relaxed);
            return expert;
        }
        let Some(k) = input.world.robots.iter().position(|r| r.id == input.me.id) else {
            return expert;
        };
        let cam = self.setup.camera(input);
        let Some(frame) = contract::observe(&cam, &input.scenario.sensor, input.world, k, &g)
        else {
            return expert;
        };
        let t0 = std::time::Instant::now();
        let act = self.setup.policy.act(&frame, &self.tokens);
        stats
            .infer_ns
            .fetch_add(t0.elapsed().as_nanos() as u64, Ordering::Relaxed);
        stats.infer_runs.fetch_add(1, Ordering::Relaxed);
        let act = match act {
            Ok(a) => a,
            Err(e) => {
                tracing::warn!(robot = %input.me.id, error = %e, "the policy failed to run");
                self.fall_back("error", input);
                return expert;
            }
        };
        if act.uncertainty > self.setup.policy.sidecar().uncertainty_threshold {
            self.over += 1;
            if self.over >= UNCERTAIN_TICKS {
                tracing::debug!(robot = %input.me.id, uncertainty = act.uncertainty, state = ?frame.state, "uncertain");
                self.fall_back("uncertain", input);
                stats.fallback_ticks.fetch_add(1, Ordering::Relaxed);
                return expert;
            }
        } else {
            self.over = 0;
        }
        stats.policy_ticks.fetch_add(1, Ordering::Relaxed);
        if let ControlOutput::Drive { twist, gripper, .. } = &expert {
            self.label = Some((*twist, *gripper));
        }
        let [vx, vy, wz] = act.chunk[0];
        let gripper = match act.primitive {
            _ if act.primitive_p < PRIMITIVE_P => None,
            Primitive::GripperOpen => Some(GripperCommand::Open),
            Primitive::GripperClose => Some(GripperCommand::Close),
            _ => None,
        };
        if g.final_approach {
            stats.approach_ticks.fetch_add(1, Ordering::Relaxed);
        }
        let mut gripper = gripper;
        if gripper == Some(GripperCommand::Close) {
            stats.policy_closes.fetch_add(1, Ordering::Relaxed);
            // A close that would take another object, or nothing, is
            // withheld: the policy drives on toward its object.
            let target = self.target.as_deref().unwrap_or("");
            if self.action == Action::PickUp
                && !crate::controller::gripper_takes(input, input.reach, target)
            {
                stats.closes_withheld.fetch_add(1, Ordering::Relaxed);
                gripper = None;
            }
        }
        ControlOutput::Drive {
            twist: Twist2::new(vx, vy, wz),
            gripper,
            door: None,
        }
    }
}
