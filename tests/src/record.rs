//! What an outside observer checks a mission run against: the world's own
//! record (every grasp sim-world reports, where each released object came
//! to rest, the latest world state), the gateway's mission outcomes, and
//! the agents' task tables. Shared by `mission-stream` (processes on
//! loopback) and `container-chaos` (the compose fleet).

use anyhow::Result;
use flotilla_protocol::alloc::{TaskState, TaskTable};
use flotilla_protocol::decode;
use flotilla_protocol::event::{EventKind, WorldEvent};
use flotilla_protocol::ids::MissionId;
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::mission::MissionState;
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldState;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::observer::Observer;
use crate::{missions, FLEET};

/// A placed object this close to its destination counts as placed there
/// (m): `fleet_sim::check::PLACE_M`.
pub const PLACE_M: f32 = fleet_sim::check::PLACE_M;

/// Where an object came to rest when a robot let go of it: (when,
/// object, x, y).
pub type Rest = (Instant, String, [f32; 2]);

/// A grasp the world reported: (when, robot, object).
pub type Grasp = (Instant, String, String);

/// A collision the world reported.
#[derive(Debug, Clone)]
pub struct Hit {
    pub at: Instant,
    pub robot: String,
    /// The other party as the world names it.
    pub other: String,
    /// Estimated peak force (N).
    pub force_n: f32,
    /// The robot's position and speed (m, m/s) in the latest world state
    /// heard when the event came (a snapshot at most a few ticks old).
    pub pose: Option<[f32; 3]>,
}

/// A robot the world stopped because its command's snapshot outlived the
/// reaction time its gate allowed: (when, robot, snapshot age, reaction
/// time, both ms).
pub type StaleStop = (Instant, String, u64, u32);

/// A close the world did not turn into a grasp, with its reason: (when,
/// robot, reason).
pub type GraspRefusal = (Instant, String, String);

/// The world's record as heard on its streams: grasps from
/// `world/events`, rests and the latest state from `world/state`. Drop it
/// to stop listening.
pub struct WorldRecord {
    grasps: Arc<Mutex<Vec<Grasp>>>,
    /// Robots the world's command watchdog stopped: (when, robot, ms
    /// since its last command).
    timeouts: Arc<Mutex<Vec<(Instant, String, u64)>>>,
    hits: Arc<Mutex<Vec<Hit>>>,
    stale: Arc<Mutex<Vec<StaleStop>>>,
    refusals: Arc<Mutex<Vec<GraspRefusal>>>,
    rests: Arc<Mutex<Vec<Rest>>>,
    latest: Arc<Mutex<Option<WorldState>>>,
    _events: zenoh::pubsub::Subscriber<()>,
    _states: zenoh::pubsub::Subscriber<()>,
}

fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("{e}")
}

impl WorldRecord {
    /// Starts listening to fleet `keys`' world on `s`.
    pub async fn new(s: &zenoh::Session, keys: &FleetKeys) -> Result<WorldRecord> {
        let grasps: Arc<Mutex<Vec<Grasp>>> = Arc::default();
        let timeouts: Arc<Mutex<Vec<(Instant, String, u64)>>> = Arc::default();
        let hits: Arc<Mutex<Vec<Hit>>> = Arc::default();
        let stale: Arc<Mutex<Vec<StaleStop>>> = Arc::default();
        let refusals: Arc<Mutex<Vec<GraspRefusal>>> = Arc::default();
        let latest: Arc<Mutex<Option<WorldState>>> = Arc::default();
        let (g, to, hi, st, rf) = (
            grasps.clone(),
            timeouts.clone(),
            hits.clone(),
            stale.clone(),
            refusals.clone(),
        );
        let now_state = latest.clone();
        let events = s
            .declare_subscriber(keys.key(&Key::WorldEvents))
            .callback(move |sample| {
                if let (Ok(ev), Ok(mut g)) =
                    (decode::<WorldEvent>(&sample.payload().to_bytes()), g.lock())
                {
                    match ev.event {
                        EventKind::Grasped { robot, object } => {
                            g.push((Instant::now(), robot.to_string(), object.to_string()))
                        }
                        EventKind::CommandTimeout { robot, after_ms } => {
                            if let Ok(mut t) = to.lock() {
                                t.push((Instant::now(), robot.to_string(), after_ms));
                            }
                        }
                        EventKind::Collision {
                            robot,
                            other,
                            force_n,
                            ..
                        } => {
                            let pose = now_state.lock().ok().and_then(|w| {
                                let r = w.as_ref()?.robot(&robot)?.clone();
                                Some([r.pose.x, r.pose.y, r.twist.speed()])
                            });
                            if let Ok(mut h) = hi.lock() {
                                h.push(Hit {
                                    at: Instant::now(),
                                    robot: robot.to_string(),
                                    other: body_name(&other),
                                    force_n,
                                    pose,
                                });
                            }
                        }
                        EventKind::StaleCommand {
                            robot,
                            age_ms,
                            reaction_ms,
                        } => {
                            if let Ok(mut s) = st.lock() {
                                s.push((Instant::now(), robot.to_string(), age_ms, reaction_ms));
                            }
                        }
                        EventKind::GraspFailed { robot, reason } => {
                            if let Ok(mut f) = rf.lock() {
                                f.push((Instant::now(), robot.to_string(), reason));
                            }
                        }
                        _ => {}
                    }
                }
            })
            .await
            .map_err(err)?;
        let rests: Arc<Mutex<Vec<Rest>>> = Arc::default();
        let (l, r) = (latest.clone(), rests.clone());
        let states = s
            .declare_subscriber(keys.key(&Key::WorldState))
            .callback(move |sample| {
                if let (Ok(st), Ok(mut l)) =
                    (decode::<WorldState>(&sample.payload().to_bytes()), l.lock())
                {
                    if let (Some(prev), Ok(mut r)) = (l.as_ref(), r.lock()) {
                        for o in &st.objects {
                            let was_held = prev
                                .objects
                                .iter()
                                .any(|p| p.id == o.id && p.held_by.is_some());
                            if was_held && o.held_by.is_none() {
                                r.push((
                                    Instant::now(),
                                    o.id.to_string(),
                                    [o.position.x, o.position.y],
                                ));
                            }
                        }
                    }
                    *l = Some(st);
                }
            })
            .await
            .map_err(err)?;
        Ok(WorldRecord {
            grasps,
            timeouts,
            hits,
            stale,
            refusals,
            rests,
            latest,
            _events: events,
            _states: states,
        })
    }

    /// The first time after `since` the world's command watchdog stopped
    /// `robot`: (when, ms since its last command).
    pub fn command_timeout(&self, robot: &str, since: Instant) -> Option<(Instant, u64)> {
        self.timeouts.lock().ok().and_then(|t| {
            t.iter()
                .find(|(at, r, _)| *at >= since && r == robot)
                .map(|(at, _, ms)| (*at, *ms))
        })
    }

    /// The collisions the world reported after `since`, oldest first.
    pub fn collisions_since(&self, since: Instant) -> Vec<Hit> {
        self.hits
            .lock()
            .map(|h| h.iter().filter(|c| c.at >= since).cloned().collect())
            .unwrap_or_default()
    }

    /// The first stale-command stop of `robot` after `since`: (when, age of
    /// its command's snapshot in ms).
    pub fn stale_stop(&self, robot: &str, since: Instant) -> Option<(Instant, u64)> {
        self.stale.lock().ok().and_then(|s| {
            s.iter()
                .find(|(at, r, _, _)| *at >= since && r == robot)
                .map(|(at, _, age, _)| (*at, *age))
        })
    }

    /// The stale-command stops the world reported after `since`.
    pub fn stale_stops_since(&self, since: Instant) -> Vec<StaleStop> {
        self.stale
            .lock()
            .map(|s| s.iter().filter(|c| c.0 >= since).cloned().collect())
            .unwrap_or_default()
    }

    /// The closes the world refused to turn into a grasp since `since`,
    /// with its reasons.
    pub fn grasp_refusals_since(&self, since: Instant) -> Vec<GraspRefusal> {
        self.refusals
            .lock()
            .map(|f| f.iter().filter(|c| c.0 >= since).cloned().collect())
            .unwrap_or_default()
    }

    /// The grasps the world reported since `since`.
    pub fn grasps_since(&self, since: Instant) -> Vec<Grasp> {
        self.grasps
            .lock()
            .map(|g| g.iter().filter(|c| c.0 >= since).cloned().collect())
            .unwrap_or_default()
    }

    /// The latest world state heard.
    pub fn latest(&self) -> Option<WorldState> {
        self.latest.lock().ok().and_then(|l| l.clone())
    }

    /// Whether the world bears out a completed mission `text` sent at
    /// `sent`: a pick-up-and-place's object lies, not held, within
    /// [`PLACE_M`] of its destination now, or came to rest there after
    /// `sent` (another mission's robot may have picked it up again since).
    pub fn bears_out(&self, text: &str, sent: Instant, sc: &Scenario) -> Result<(), String> {
        let rested = self
            .rests
            .lock()
            .map(|r| placed_since(text, &r, sent, sc))
            .unwrap_or(false);
        match self.latest().map(|w| borne_out(text, &w, sc)) {
            Some(Ok(())) => Ok(()),
            Some(Err(_)) if rested => Ok(()),
            Some(Err(why)) => Err(why),
            None => Err("no world state heard".into()),
        }
    }

    /// The world's record of a carry mission's object, for a failure
    /// report: every grasp (by whom) and every time it came to rest (where),
    /// seconds after `t0`. Empty for a mission that carries nothing.
    pub fn object_story(&self, text: &str, t0: Instant) -> Vec<String> {
        let Some((obj, _)) = pick_and_place(text) else {
            return Vec::new();
        };
        let at = |t: &Instant| t.saturating_duration_since(t0).as_secs_f64();
        let mut lines: Vec<(f64, String)> = Vec::new();
        if let Ok(g) = self.grasps.lock() {
            lines.extend(
                g.iter()
                    .filter(|(_, _, o)| o == obj)
                    .map(|(t, r, _)| (at(t), format!("{obj} grasped by {r}"))),
            );
        }
        if let Ok(r) = self.rests.lock() {
            lines.extend(r.iter().filter(|(_, o, _)| o == obj).map(|(t, _, p)| {
                (
                    at(t),
                    format!("{obj} let go, at ({:.2}, {:.2})", p[0], p[1]),
                )
            }));
        }
        lines.sort_by(|a, b| a.0.total_cmp(&b.0));
        lines
            .into_iter()
            .map(|(t, l)| format!("[{t:>7.1} s] {l}"))
            .collect()
    }

    /// Grasps of a completed pick-up-and-place mission's object, while it
    /// was open, by a robot that executed none of the tasks of the
    /// missions moving that object then (the gateway's final view names
    /// who executed each task; the world names who grasped). Two missions
    /// may move one object one after the other while both are open; a
    /// second robot repeating a task would show here.
    pub fn grasped_twice(&self, windows: &[Window]) -> Vec<String> {
        let g = self.grasps.lock().map(|g| g.clone()).unwrap_or_default();
        let moves = |w: &Window, obj: &str| pick_and_place(&w.text).is_some_and(|(o, _)| o == obj);
        windows
            .iter()
            .filter_map(|w| {
                let (obj, _) = pick_and_place(&w.text)?;
                let strangers: BTreeSet<&str> = g
                    .iter()
                    .filter(|(t, _, o)| *t >= w.from && *t <= w.to && o == obj)
                    .filter(|(t, r, _)| {
                        !windows.iter().any(|m| {
                            moves(m, obj) && *t >= m.from && *t <= m.to && m.agents.contains(r)
                        })
                    })
                    .map(|(_, r, _)| r.as_str())
                    .collect();
                (!strangers.is_empty()).then(|| {
                    format!(
                        "{obj} grasped by {strangers:?} during {:?}, executed by {:?}",
                        w.text, w.agents
                    )
                })
            })
            .collect()
    }
}

/// "robot worker-2", "person human-1", "shelf-a" (a wall, shelf or door).
fn body_name(b: &flotilla_protocol::event::Body) -> String {
    use flotilla_protocol::event::Body;
    match b {
        Body::Robot(r) => format!("robot {r}"),
        Body::Human(h) => format!("person {h}"),
        Body::Static(s) => s.clone(),
    }
}

/// A completed mission: its text, when it was sent and seen completed,
/// and the agents the gateway's final view names for its tasks.
#[derive(Debug, Clone)]
pub struct Window {
    pub text: String,
    pub from: Instant,
    pub to: Instant,
    pub agents: BTreeSet<String>,
}

/// The object and the destination of "Pick up O and place it at the L".
pub fn pick_and_place(text: &str) -> Option<(&str, &str)> {
    text.strip_prefix("Pick up ")?
        .split_once(" and place it at the ")
}

/// Checks a completed mission against the world: a pick-up-and-place's
/// object lies, not held, within [`PLACE_M`] of its destination.
pub fn borne_out(text: &str, world: &WorldState, sc: &Scenario) -> Result<(), String> {
    let Some((obj, loc)) = pick_and_place(text) else {
        return Ok(());
    };
    let o = world
        .objects
        .iter()
        .find(|o| o.id.as_str() == obj)
        .ok_or(format!("{obj} is not in the world"))?;
    let l = sc
        .locations
        .iter()
        .find(|l| l.name.as_str() == loc)
        .ok_or(format!("{loc} is not in the scenario"))?;
    if let Some(by) = &o.held_by {
        return Err(format!("{obj} is still held by {by}"));
    }
    let d = (o.position.x - l.pose[0]).hypot(o.position.y - l.pose[1]);
    if d > PLACE_M {
        return Err(format!("{obj} lies {d:.2} m from {loc}"));
    }
    Ok(())
}

/// Whether a pick-up-and-place's object came to rest within [`PLACE_M`]
/// of its destination after `since`.
pub fn placed_since(text: &str, rests: &[Rest], since: Instant, sc: &Scenario) -> bool {
    let Some((obj, loc)) = pick_and_place(text) else {
        return false;
    };
    let Some(l) = sc.locations.iter().find(|l| l.name.as_str() == loc) else {
        return false;
    };
    rests.iter().any(|(at, o, p)| {
        *at >= since && o == obj && (p[0] - l.pose[0]).hypot(p[1] - l.pose[1]) <= PLACE_M
    })
}

/// Every agent's `alloc/table` reply, asked until all eight are identical
/// (anti-entropy repairs within seconds) or `within` passes: how many
/// replied, or the first difference.
pub async fn tables_agree(
    s: &zenoh::Session,
    keys: &FleetKeys,
    within: Duration,
) -> Result<usize, String> {
    let deadline = Instant::now() + within;
    loop {
        let replies = flotilla_net::query_all(s, &keys.all_tables(), Duration::from_secs(2)).await;
        let tables: Vec<TaskTable> = replies
            .iter()
            .filter_map(|b| decode::<TaskTable>(b).ok())
            .collect();
        let states = |t: &TaskTable| -> BTreeMap<String, TaskState> {
            t.tasks
                .iter()
                .map(|e| (e.spec.id.to_string(), e.state.clone()))
                .collect()
        };
        let verdict = match tables.first() {
            None => Err("no table replies".to_string()),
            Some(first) => {
                let base = states(first);
                let odd = tables.iter().find(|t| states(t) != base);
                match (odd, tables.len()) {
                    (Some(t), _) => {
                        let mine = states(t);
                        let id = base
                            .keys()
                            .chain(mine.keys())
                            .find(|k| base.get(*k) != mine.get(*k))
                            .cloned()
                            .unwrap_or_default();
                        Err(format!(
                            "task {id}: {} has {:?}, {} has {:?}",
                            first.agent,
                            base.get(&id),
                            t.agent,
                            mine.get(&id)
                        ))
                    }
                    (None, n) if n < FLEET.len() => Err(format!("{n} of {} replied", FLEET.len())),
                    (None, n) => Ok(n),
                }
            }
        };
        if verdict.is_ok() || Instant::now() >= deadline {
            return verdict;
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
}

/// Tasks two different robots reported done (successes).
pub fn completed_twice(obs: &Observer) -> Vec<String> {
    obs.with(|seen| {
        let mut by: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (_, d) in seen
            .dones
            .iter()
            .filter(|(_, d)| d.success && !d.handed_back)
        {
            by.entry(d.task.to_string())
                .or_default()
                .insert(d.agent.to_string());
        }
        by.into_iter()
            .filter(|(_, a)| a.len() > 1)
            .map(|(t, a)| format!("task {t} completed by {a:?}"))
            .collect()
    })
}

/// How a mission ended.
#[derive(Debug, Clone, PartialEq)]
pub enum End {
    Completed,
    /// Completed by the gateway, but the world disagrees.
    NotBorneOut(String),
    Failed(String),
    Refused(String),
    Cancelled,
    Stuck(String),
}

/// An open mission: id, text, when sent, how many tasks.
pub type Open = (MissionId, String, Instant, usize);

/// Missions sent and how they ended, judged against the world's record.
#[derive(Default)]
pub struct Tracker {
    pub open: Vec<Open>,
    /// (text, how it ended, seconds it took, tasks).
    pub ends: Vec<(String, End, f64, usize)>,
    /// Completed missions.
    pub windows: Vec<Window>,
}

impl Tracker {
    /// Sends mission `text`; a refusal is recorded as its end. Returns its
    /// id when accepted.
    pub async fn send(
        &mut self,
        s: &zenoh::Session,
        keys: &FleetKeys,
        text: &str,
    ) -> Result<Option<MissionId>> {
        match missions::send_raw(s, keys, text.as_bytes(), Duration::from_secs(20)).await? {
            Ok(v) => {
                self.open
                    .push((v.id, text.to_string(), Instant::now(), v.tasks.len()));
                Ok(Some(v.id))
            }
            Err(e) => {
                eprintln!("  refused {text:?}: {}", e.message);
                self.ends
                    .push((text.to_string(), End::Refused(e.message), 0.0, 0));
                Ok(None)
            }
        }
    }

    /// Asks the gateway about every open mission once; records those that
    /// ended (a completion is checked against `world`) and returns them.
    /// A mission the gateway does not answer for stays open.
    pub async fn poll(
        &mut self,
        s: &zenoh::Session,
        keys: &FleetKeys,
        world: &WorldRecord,
        sc: &Scenario,
    ) -> Vec<(String, End, f64)> {
        let mut still = Vec::new();
        let mut ended = Vec::new();
        for (id, text, sent, tasks) in self.open.drain(..) {
            let view = match missions::status(s, keys, id).await {
                Ok(Some(Ok(v))) if v.state.is_terminal() => v,
                _ => {
                    still.push((id, text, sent, tasks));
                    continue;
                }
            };
            let took = sent.elapsed().as_secs_f64();
            let end = match view.state {
                MissionState::Completed => {
                    self.windows.push(Window {
                        text: text.clone(),
                        from: sent,
                        to: Instant::now(),
                        agents: view
                            .tasks
                            .iter()
                            .filter_map(|t| t.agent.as_ref().map(|a| a.to_string()))
                            .collect(),
                    });
                    match world.bears_out(&text, sent, sc) {
                        Ok(()) => End::Completed,
                        Err(why) => End::NotBorneOut(why),
                    }
                }
                MissionState::Cancelled => End::Cancelled,
                _ => End::Failed(view.reason.clone().unwrap_or_default()),
            };
            ended.push((text.clone(), end.clone(), took));
            self.ends.push((text, end, took, tasks));
        }
        self.open = still;
        ended
    }

    /// Records every mission still open as stuck, with the state the
    /// gateway gives it.
    pub async fn give_up(&mut self, s: &zenoh::Session, keys: &FleetKeys) {
        for (id, text, sent, tasks) in std::mem::take(&mut self.open) {
            let state = match missions::status(s, keys, id).await {
                Ok(Some(Ok(v))) => v.state.to_string(),
                _ => "unanswered".into(),
            };
            self.ends
                .push((text, End::Stuck(state), sent.elapsed().as_secs_f64(), tasks));
        }
    }

    /// How many ends satisfy `f`.
    pub fn count(&self, f: impl Fn(&End) -> bool) -> usize {
        self.ends.iter().filter(|(_, e, _, _)| f(e)).count()
    }
}
