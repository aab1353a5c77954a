//! The gateway's Zenoh adapter: the `mission` and `missions/**`
//! queryables, the fleet's commits and completions, a periodic catch-up
//! (task tables and re-announce while a mission is unfinished; object
//! positions and door states always), and carrying out the
//! [`Effect`]s of [`Gateway`] — store first, then the wire.

use crate::intake::{announcements, Effect, Gateway};
use crate::store::Store;
use flotilla_net::query_all;
use flotilla_protocol::alloc::{AgentState, Commit, TaskDone, TaskTable};
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::mission::{ErrorKind, MissionError, MissionRequest, TaskCancel};
use flotilla_protocol::scenario::{Scenario, ScenarioReply};
use flotilla_protocol::world::ObjectsReply;
use flotilla_protocol::{decode, encode, Message, PROTOCOL_VERSION};
use std::future::Future;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use zenoh::Wait;

/// Queries waiting to be served at most; more get a "busy" reply at once.
pub const QUEUE: usize = 1024;

/// What stopped the gateway.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error("zenoh: {0}")]
    Zenoh(String),
    #[error("no scenario from sim-world within {0:?}: is it running and reachable? (or pass --scenario)")]
    NoScenario(Duration),
    #[error(transparent)]
    Store(#[from] crate::store::StoreError),
}

fn zerr(e: impl std::fmt::Display) -> NodeError {
    NodeError::Zenoh(e.to_string())
}

/// Tunables.
#[derive(Debug, Clone)]
pub struct NodeConfig {
    /// Period of the catch-up (task tables, re-announce, objects).
    pub catch_up: Duration,
}

impl Default for NodeConfig {
    fn default() -> Self {
        NodeConfig {
            catch_up: Duration::from_secs(1),
        }
    }
}

enum Event {
    Intake(zenoh::query::Query),
    Missions(zenoh::query::Query),
    Commit(Commit),
    State(Box<AgentState>),
    Done(TaskDone),
    Table(Box<TaskTable>),
    Objects(ObjectsReply),
}

/// Milliseconds since the Unix epoch.
pub fn now_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_millis() as u64)
        .unwrap_or(0)
}

/// The scenario sim-world is running, asked for until `within`.
pub async fn fetch_scenario(
    session: &zenoh::Session,
    keys: &FleetKeys,
    within: Duration,
) -> Result<Scenario, NodeError> {
    let key = keys.key(&Key::WorldScenario);
    let start = Instant::now();
    let mut said = Instant::now() - Duration::from_secs(10);
    loop {
        for bytes in query_all(session, &key, Duration::from_millis(1000)).await {
            match decode::<ScenarioReply>(&bytes) {
                Ok(r) => return Ok(r.scenario),
                Err(e) => tracing::warn!(error = %e, "bad scenario reply"),
            }
        }
        if start.elapsed() > within {
            return Err(NodeError::NoScenario(within));
        }
        if said.elapsed() > Duration::from_secs(3) {
            tracing::info!("waiting for sim-world's scenario on {key}");
            said = Instant::now();
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// An error reply from a Zenoh callback (the queue is full): blocking.
fn reply_err_now(q: &zenoh::query::Query, e: &MissionError) {
    let bytes = encode(e).unwrap_or_else(|_| e.message.clone().into_bytes());
    if let Err(err) = q.reply_err(bytes).wait() {
        tracing::warn!(error = %err, "error reply failed");
    }
}

async fn reply_err(q: &zenoh::query::Query, e: &MissionError) {
    let bytes = encode(e).unwrap_or_else(|_| e.message.clone().into_bytes());
    if let Err(err) = q.reply_err(bytes).await {
        tracing::warn!(error = %err, "error reply failed");
    }
}

async fn reply_ok<T: Message>(q: &zenoh::query::Query, key: &str, msg: &T) {
    match encode(msg) {
        Ok(bytes) => {
            if let Err(e) = q.reply(key, bytes).await {
                tracing::warn!(error = %e, "reply failed");
            }
        }
        Err(e) => {
            tracing::error!(error = %e, "refusing to send an invalid reply");
            reply_err(
                q,
                &MissionError::new(ErrorKind::Internal, e.to_string(), "report this"),
            )
            .await;
        }
    }
}

struct Io<'a> {
    session: &'a zenoh::Session,
    keys: &'a FleetKeys,
    store: &'a Store,
}

impl Io<'_> {
    /// Carries out `effects` in order. Returns false when the store failed
    /// (nothing after the failed write goes out).
    async fn apply(&self, g: &Gateway, effects: Vec<Effect>) -> bool {
        for e in effects {
            match e {
                Effect::Persist(ids) => {
                    let recs: Vec<_> = ids.iter().filter_map(|id| g.record(id)).collect();
                    if let Err(err) = self.store.save(&recs) {
                        tracing::error!(error = %err, "cannot store missions");
                        return false;
                    }
                }
                Effect::Announce { tasks, done } => {
                    for msg in announcements(&tasks, &done) {
                        self.put(&self.keys.key(&Key::AllocTasks), &msg).await;
                    }
                }
                Effect::Cancel { tasks, reason } => {
                    tracing::info!(tasks = tasks.len(), %reason, "cancelling tasks");
                    let msg = TaskCancel {
                        v: PROTOCOL_VERSION,
                        tasks,
                        reason,
                    };
                    self.put(&self.keys.key(&Key::AllocCancel), &msg).await;
                }
                Effect::Event(ev) => {
                    tracing::info!(mission = %ev.mission, seq = ev.seq, state = %ev.state, "{}", ev.message);
                    self.put(&self.keys.key(&Key::MissionEvents(ev.mission)), &ev)
                        .await;
                }
            }
        }
        true
    }

    /// Announces, cancels and mission events are one-shot: sent with
    /// blocking congestion control, so a full send buffer delays them
    /// instead of dropping them.
    async fn put<T: Message>(&self, key: &str, msg: &T) {
        match encode(msg) {
            Ok(bytes) => {
                let put = self
                    .session
                    .put(key, bytes)
                    .congestion_control(zenoh::qos::CongestionControl::Block);
                if let Err(e) = put.await {
                    tracing::warn!(error = %e, kind = T::KIND, "publish failed");
                }
            }
            Err(e) => tracing::error!(error = %e, kind = T::KIND, "refusing to send"),
        }
    }
}

/// Runs the gateway until `shutdown` resolves.
pub async fn run(
    session: zenoh::Session,
    keys: FleetKeys,
    store: Store,
    scenario: Scenario,
    config: NodeConfig,
    shutdown: impl Future<Output = ()>,
) -> Result<(), NodeError> {
    let (records, bad) = store.load_all()?;
    let unfinished = records
        .iter()
        .filter(|r| !r.view.state.is_terminal())
        .count();
    tracing::info!(
        store = %store.path().display(),
        missions = records.len(),
        unfinished,
        unreadable = bad,
        "missions recovered from the store"
    );
    let mut gateway = Gateway::new(scenario, records);
    let (tx, mut rx) = tokio::sync::mpsc::channel::<Event>(QUEUE);

    let qtx = tx.clone();
    let _intake = session
        .declare_queryable(keys.key(&Key::Mission))
        .callback(move |q| {
            if let Err(tokio::sync::mpsc::error::TrySendError::Full(Event::Intake(q))) =
                qtx.try_send(Event::Intake(q))
            {
                reply_err_now(
                    &q,
                    &MissionError::new(ErrorKind::Busy, "the gateway is busy", "retry in a moment"),
                );
            }
        })
        .await
        .map_err(zerr)?;
    let qtx = tx.clone();
    let _missions = session
        .declare_queryable(keys.all_missions())
        .callback(move |q| {
            if let Err(tokio::sync::mpsc::error::TrySendError::Full(Event::Missions(q))) =
                qtx.try_send(Event::Missions(q))
            {
                reply_err_now(
                    &q,
                    &MissionError::new(ErrorKind::Busy, "the gateway is busy", "retry in a moment"),
                );
            }
        })
        .await
        .map_err(zerr)?;
    let ctx = tx.clone();
    let _commits = session
        .declare_subscriber(keys.key(&Key::AllocCommit))
        .callback(move |s| match decode::<Commit>(&s.payload().to_bytes()) {
            Ok(c) => {
                let _ = ctx.try_send(Event::Commit(c));
            }
            Err(e) => tracing::warn!(error = %e, "bad commit"),
        })
        .await
        .map_err(zerr)?;
    let dtx = tx.clone();
    let _dones = session
        .declare_subscriber(keys.key(&Key::AllocDone))
        .callback(move |s| match decode::<TaskDone>(&s.payload().to_bytes()) {
            Ok(d) => {
                let _ = dtx.try_send(Event::Done(d));
            }
            Err(e) => tracing::warn!(error = %e, "bad completion"),
        })
        .await
        .map_err(zerr)?;

    let stx = tx.clone();
    let _states = session
        .declare_subscriber(keys.all_agent_states())
        .callback(
            move |s| match decode::<AgentState>(&s.payload().to_bytes()) {
                // The gateway acts only on a block or the lifting of one.
                Ok(st) => {
                    let _ = stx.try_send(Event::State(Box::new(st)));
                }
                Err(e) => tracing::debug!(error = %e, "bad agent state"),
            },
        )
        .await
        .map_err(zerr)?;
    let io = Io {
        session: &session,
        keys: &keys,
        store: &store,
    };
    let mut catch_up = tokio::time::interval(config.catch_up);
    catch_up.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    println!(
        "{}",
        serde_json::json!({"ready": "fleet-coordinator", "missions": gateway.list().missions.len()})
    );
    tracing::info!(key = %keys.key(&Key::Mission), "gateway serving missions");

    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            biased;
            _ = &mut shutdown => break,
            ev = rx.recv() => {
                let Some(ev) = ev else { break };
                let now = now_ms();
                match ev {
                    Event::Intake(q) => {
                        let bytes = q.payload().map(|p| p.to_bytes().to_vec()).unwrap_or_default();
                        let req = match MissionRequest::from_payload(&bytes) {
                            Ok(r) => r,
                            Err(e) => {
                                reply_err(&q, &MissionError::new(e.kind(), e.to_string(), e.hint())).await;
                                continue;
                            }
                        };
                        match gateway.submit(&req, now) {
                            Ok((view, effects)) => {
                                let (first, rest) = split_persist(effects);
                                if !io.apply(&gateway, first).await {
                                    reply_err(&q, &MissionError::new(ErrorKind::StoreFailed, "the mission could not be stored", "retry; see the gateway's log")).await;
                                    continue;
                                }
                                reply_ok(&q, &keys.key(&Key::Mission), &view).await;
                                drop(q);
                                io.apply(&gateway, rest).await;
                            }
                            Err(e) => reply_err(&q, &e).await,
                        }
                    }
                    Event::Missions(q) => {
                        let k = q.key_expr().as_str().to_string();
                        tracing::debug!(key = %k, "missions query");
                        match keys.parse(&k) {
                            Ok(Key::MissionStatus(id)) => match gateway.record(&id) {
                                Some(r) => reply_ok(&q, &k, &r.view).await,
                                None => reply_err(&q, &MissionError::new(ErrorKind::UnknownMission, format!("no mission {id}"), "list the missions with a query on missions/**")).await,
                            },
                            Ok(Key::MissionCancel(id)) => match gateway.cancel(id, now) {
                                Ok((view, effects)) => {
                                    let (first, rest) = split_persist(effects);
                                    if io.apply(&gateway, first).await {
                                        reply_ok(&q, &k, &view).await;
                                    } else {
                                        reply_err(&q, &MissionError::new(ErrorKind::StoreFailed, "the cancel could not be stored", "retry")).await;
                                    }
                                    drop(q);
                                    io.apply(&gateway, rest).await;
                                }
                                Err(e) => reply_err(&q, &e).await,
                            },
                            Ok(Key::MissionList) => reply_ok(&q, &k, &gateway.list()).await,
                            _ if k.contains('*') => {
                                reply_ok(&q, &keys.key(&Key::MissionList), &gateway.list()).await
                            }
                            _ => reply_err(&q, &MissionError::new(ErrorKind::BadKey, format!("{k} is not a mission key"), "query missions/<id>, missions/<id>/cancel or missions/**")).await,
                        }
                    }
                    Event::Commit(c) => {
                        let e = gateway.on_commit(&c, now);
                        io.apply(&gateway, e).await;
                    }
                    Event::Done(d) => {
                        let e = gateway.on_done(&d, now);
                        io.apply(&gateway, e).await;
                    }
                    Event::State(st) => {
                        let e = gateway.on_agent_state(&st, now);
                        io.apply(&gateway, e).await;
                    }
                    Event::Table(t) => {
                        let e = gateway.on_table(&t, now);
                        io.apply(&gateway, e).await;
                    }
                    Event::Objects(o) => {
                        gateway.update_objects(&o.objects);
                        gateway.update_doors(&o.doors);
                    }
                }
            }
            _ = catch_up.tick() => {
                // Objects and doors even while idle: the next mission is
                // checked against the doors as they are now (one opened by
                // the last mission lets the next one through).
                let active = gateway.active();
                if active {
                    let (tasks, done) = gateway.reannounce();
                    if !tasks.is_empty() {
                        io.apply(&gateway, vec![Effect::Announce { tasks, done }]).await;
                    }
                }
                let (session, tables, objects, tx) = (
                    session.clone(),
                    keys.all_tables(),
                    keys.key(&Key::WorldObjects),
                    tx.clone(),
                );
                tokio::spawn(async move {
                    for bytes in query_all(&session, &objects, Duration::from_millis(500)).await {
                        if let Ok(o) = decode::<ObjectsReply>(&bytes) {
                            let _ = tx.send(Event::Objects(o)).await;
                        }
                    }
                    if !active {
                        return;
                    }
                    for bytes in query_all(&session, &tables, Duration::from_millis(1000)).await {
                        match decode::<TaskTable>(&bytes) {
                            Ok(t) => {
                                let _ = tx.send(Event::Table(Box::new(t))).await;
                            }
                            Err(e) => tracing::warn!(error = %e, "bad task table"),
                        }
                    }
                });
            }
        }
    }
    session.close().await.map_err(zerr)?;
    tracing::info!("gateway stopped");
    Ok(())
}

/// The leading `Persist` (what must be durable before the reply) and the
/// rest.
fn split_persist(mut effects: Vec<Effect>) -> (Vec<Effect>, Vec<Effect>) {
    let n = effects
        .iter()
        .take_while(|e| matches!(e, Effect::Persist(_)))
        .count();
    let rest = effects.split_off(n);
    (effects, rest)
}
