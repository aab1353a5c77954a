//! The Zenoh adapter of an agent: declares its liveliness token, decodes
//! everything inbound (through `flotilla_protocol::decode`) into
//! [`Inbound`] messages for the [`Core`], ticks it at the control rate,
//! publishes what it asks for, and answers `alloc/table/<id>`.

use crate::clock::MonotonicClock;
use crate::core::{Core, Inbound, Outbound};
use flotilla_protocol::alloc::{
    AgentState, Bid, Commit, EStop, Proposal, TaskAnnounce, TaskDone, TaskTable, Vote,
};
use flotilla_protocol::event::WorldEvent;
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::mission::TaskCancel;
use flotilla_protocol::safety::SafetyRelease;
use flotilla_protocol::scenario::ScenarioReply;
use flotilla_protocol::world::WorldState;
use flotilla_protocol::{decode, encode, Message};
use std::future::Future;
use std::time::Duration;
use tokio::sync::mpsc;
use zenoh::query::Query;
use zenoh::sample::SampleKind;

/// Default control loop rate (Hz).
pub const DEFAULT_CONTROL_HZ: f64 = 50.0;
/// Default state publish rate (Hz).
pub const DEFAULT_STATE_HZ: f64 = 10.0;
/// How long an agent waits for the world's scenario at start.
pub const SCENARIO_WAIT: Duration = Duration::from_secs(60);

/// How the node runs.
#[derive(Debug, Clone)]
pub struct NodeConfig {
    pub control_hz: f64,
    pub state_hz: f64,
}

impl Default for NodeConfig {
    fn default() -> Self {
        Self {
            control_hz: DEFAULT_CONTROL_HZ,
            state_hz: DEFAULT_STATE_HZ,
        }
    }
}

/// Why the node stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error("zenoh: {0}")]
    Zenoh(String),
    #[error("no scenario from sim-world within {0:?}: is it running and reachable?")]
    NoScenario(Duration),
    #[error("invalid setting: {0}")]
    Config(String),
}

fn zerr(e: impl std::fmt::Display) -> NodeError {
    NodeError::Zenoh(e.to_string())
}

enum Event {
    Msg(Inbound),
    TableQuery(Query),
    AuditQuery(Query),
}

fn forward<T: Message>(
    tx: &mpsc::Sender<Event>,
    wrap: impl Fn(T) -> Inbound + Send + Sync + 'static,
) -> impl Fn(zenoh::sample::Sample) + Send + Sync + 'static {
    let tx = tx.clone();
    move |sample| match decode::<T>(&sample.payload().to_bytes()) {
        Ok(m) => {
            if tx.try_send(Event::Msg(wrap(m))).is_err() {
                tracing::warn!(kind = T::KIND, "inbound queue full: message dropped");
            }
        }
        Err(e) => tracing::warn!(key = %sample.key_expr(), error = %e, "rejected inbound message"),
    }
}

async fn query_once(session: &zenoh::Session, key: &str) -> Vec<Vec<u8>> {
    flotilla_net::query_all(session, key, Duration::from_millis(1000)).await
}

/// Runs the agent until `shutdown` resolves.
pub async fn run(
    session: zenoh::Session,
    keys: FleetKeys,
    mut core: Core,
    config: NodeConfig,
    shutdown: impl Future<Output = ()>,
) -> Result<(), NodeError> {
    if !(1.0..=1000.0).contains(&config.control_hz) || !(1.0..=100.0).contains(&config.state_hz) {
        return Err(NodeError::Config(format!(
            "control rate {} Hz must be within 1..=1000 and state rate {} Hz within 1..=100",
            config.control_hz, config.state_hz
        )));
    }
    let me = core.id().clone();
    let (tx, mut rx) = mpsc::channel::<Event>(16384);
    let clock = MonotonicClock::start();

    // Where the world is and what it looks like.
    let started = clock.now();
    let scenario_key = keys.key(&Key::WorldScenario);
    loop {
        if let Some(bytes) = query_once(&session, &scenario_key).await.into_iter().next() {
            match decode::<ScenarioReply>(&bytes) {
                Ok(r) => {
                    tracing::info!(agent = %me, scenario = %r.scenario.name, "scenario received");
                    core.handle(clock.now(), Inbound::Scenario(Box::new(r.scenario)));
                    break;
                }
                Err(e) => tracing::warn!(error = %e, "bad scenario reply"),
            }
        }
        if clock.now().since(started) > SCENARIO_WAIT {
            return Err(NodeError::NoScenario(SCENARIO_WAIT));
        }
        tracing::info!(agent = %me, "waiting for sim-world's scenario");
        tokio::time::sleep(Duration::from_millis(200)).await;
    }

    let mut subs = Vec::new();
    macro_rules! sub {
        ($key:expr, $ty:ty, $wrap:expr) => {
            subs.push(
                session
                    .declare_subscriber($key)
                    .callback(forward::<$ty>(&tx, $wrap))
                    .await
                    .map_err(zerr)?,
            )
        };
    }
    sub!(keys.key(&Key::WorldState), WorldState, |m| Inbound::World(
        std::sync::Arc::new(m)
    ));
    sub!(keys.all_agent_states(), AgentState, |m| Inbound::PeerState(
        std::sync::Arc::new(m)
    ));
    sub!(keys.key(&Key::AllocTasks), TaskAnnounce, Inbound::Tasks);
    sub!(keys.all_bids(), Bid, Inbound::Bid);
    sub!(keys.key(&Key::AllocProposal), Proposal, Inbound::Proposal);
    sub!(keys.all_votes(), Vote, Inbound::Vote);
    sub!(keys.key(&Key::AllocCommit), Commit, Inbound::Commit);
    sub!(keys.key(&Key::AllocDone), TaskDone, Inbound::Done);
    sub!(keys.key(&Key::EStop), EStop, Inbound::EStop);
    sub!(keys.key(&Key::AllocCancel), TaskCancel, Inbound::Cancel);
    sub!(keys.key(&Key::WorldEvents), WorldEvent, |m| {
        Inbound::WorldEvent(Box::new(m))
    });
    sub!(
        keys.key(&Key::SafetyRelease(me.clone())),
        SafetyRelease,
        Inbound::Release
    );

    let ltx = tx.clone();
    let lkeys = keys.clone();
    let _alive_sub = session
        .liveliness()
        .declare_subscriber(keys.all_alive())
        .history(true)
        .callback(move |sample| {
            if let Ok(Key::Alive(id)) = lkeys.parse(sample.key_expr().as_str()) {
                let up = sample.kind() == SampleKind::Put;
                let _ = ltx.try_send(Event::Msg(Inbound::Alive(id, up)));
            }
        })
        .await
        .map_err(zerr)?;
    let qtx = tx.clone();
    let _table_q = session
        .declare_queryable(keys.key(&Key::AllocTable(me.clone())))
        .callback(move |q| {
            let _ = qtx.try_send(Event::TableQuery(q));
        })
        .await
        .map_err(zerr)?;

    let qtx = tx.clone();
    let audit_key = keys.key(&Key::SafetyAudit(me.clone()));
    let _audit_q = session
        .declare_queryable(&audit_key)
        .callback(move |q| {
            let _ = qtx.try_send(Event::AuditQuery(q));
        })
        .await
        .map_err(zerr)?;

    // Rejoin: take the table from whoever is already running.
    for bytes in query_once(&session, &keys.all_tables()).await {
        match decode::<TaskTable>(&bytes) {
            Ok(t) if t.agent != me => {
                tracing::info!(agent = %me, from = %t.agent, tasks = t.tasks.len(), "merged a peer's task table");
                core.handle(clock.now(), Inbound::Table(Box::new(t)));
            }
            Ok(_) => {}
            Err(e) => tracing::warn!(error = %e, "bad task table reply"),
        }
    }

    let token = session
        .liveliness()
        .declare_token(keys.key(&Key::Alive(me.clone())))
        .await
        .map_err(zerr)?;

    let cmd_pub = session
        .declare_publisher(keys.key(&Key::RobotCmd(me.clone())))
        .await
        .map_err(zerr)?;
    let state_pub = session
        .declare_publisher(keys.key(&Key::AgentState(me.clone())))
        .await
        .map_err(zerr)?;
    let bid_key = keys.key(&Key::AllocBid(me.clone()));
    let vote_key = keys.key(&Key::AllocVote(me.clone()));
    let proposal_key = keys.key(&Key::AllocProposal);
    let commit_key = keys.key(&Key::AllocCommit);
    let done_key = keys.key(&Key::AllocDone);
    let sync_tx = tx.clone();
    drop(tx);

    let mut control = tokio::time::interval(Duration::from_secs_f64(1.0 / config.control_hz));
    control.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut states = tokio::time::interval(Duration::from_secs_f64(1.0 / config.state_hz));
    states.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    tracing::info!(agent = %me, control_hz = config.control_hz, "agent running");
    println!(
        "{}",
        serde_json::json!({"ready": "agent", "id": me.as_str()})
    );

    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            biased;
            _ = &mut shutdown => break,
            ev = rx.recv() => {
                let Some(ev) = ev else { break };
                match ev {
                    Event::Msg(m) => core.on_message(clock.now(), m),
                    Event::AuditQuery(q) => match encode(&core.audit_log()) {
                        Ok(bytes) => {
                            if let Err(e) = q.reply(q.key_expr().clone(), bytes).await {
                                tracing::warn!(error = %e, "audit reply failed");
                            }
                        }
                        Err(e) => tracing::error!(error = %e, "cannot encode the audit log"),
                    },
                    Event::TableQuery(q) => {
                        match encode(&core.table()) {
                            Ok(bytes) => {
                                if let Err(e) = q.reply(q.key_expr().clone(), bytes).await {
                                    tracing::warn!(error = %e, "table reply failed");
                                }
                            }
                            Err(e) => tracing::error!(error = %e, "cannot encode the task table"),
                        }
                    }
                }
            }
            _ = control.tick() => core.tick(clock.now()),
            _ = states.tick() => {
                let st = core.state(clock.now());
                put(&state_pub, &st).await;
                // Our own state counts for our own sight of the quorum.
            }
        }
        for out in core.take_outbox() {
            match out {
                Outbound::Command(c) => put(&cmd_pub, &c).await,
                Outbound::Audit(a) => put_key(&session, &audit_key, &a).await,
                Outbound::Bid(b) => put_key(&session, &bid_key, &b).await,
                Outbound::Vote(v) => put_key(&session, &vote_key, &v).await,
                Outbound::Proposal(p) => put_key(&session, &proposal_key, &p).await,
                // One-shot messages that matter wait for room in a full
                // send buffer rather than being dropped (anti-entropy
                // repairs what is lost all the same).
                Outbound::Commit(c) => put_block(&session, &commit_key, &c).await,
                Outbound::Done(d) => put_block(&session, &done_key, &d).await,
                Outbound::SyncTable => pull_tables(&session, keys.all_tables(), &sync_tx, &me),
                Outbound::PullTable(peer) => {
                    pull_tables(&session, keys.key(&Key::AllocTable(peer)), &sync_tx, &me)
                }
            }
        }
    }

    // Leave cleanly: the token goes first, so peers see us gone at once.
    let _ = token.undeclare().await;
    drop(subs);
    session.close().await.map_err(zerr)?;
    tracing::info!(agent = %me, "agent stopped");
    Ok(())
}

async fn put<T: Message>(publisher: &zenoh::pubsub::Publisher<'_>, msg: &T) {
    match encode(msg) {
        Ok(bytes) => {
            if let Err(e) = publisher.put(bytes).await {
                tracing::warn!(error = %e, kind = T::KIND, "publish failed");
            }
        }
        Err(e) => {
            tracing::error!(error = %e, kind = T::KIND, "refusing to send an invalid message")
        }
    }
}

/// Asks `key` (every agent's table, or one peer's) in the background; the
/// answers come back as [`Inbound::Table`].
fn pull_tables(
    session: &zenoh::Session,
    key: String,
    tx: &mpsc::Sender<Event>,
    me: &flotilla_protocol::ids::RobotId,
) {
    let (session, tx, me) = (session.clone(), tx.clone(), me.clone());
    tokio::spawn(async move {
        for bytes in query_once(&session, &key).await {
            match decode::<TaskTable>(&bytes) {
                Ok(t) if t.agent != me => {
                    let _ = tx.try_send(Event::Msg(Inbound::Table(Box::new(t))));
                }
                Ok(_) => {}
                Err(e) => tracing::warn!(error = %e, "bad task table reply"),
            }
        }
    });
}

/// A put with blocking congestion control (commits and completions).
async fn put_block<T: Message>(session: &zenoh::Session, key: &str, msg: &T) {
    match encode(msg) {
        Ok(bytes) => {
            let put = session
                .put(key, bytes)
                .congestion_control(zenoh::qos::CongestionControl::Block);
            if let Err(e) = put.await {
                tracing::warn!(error = %e, kind = T::KIND, "publish failed");
            }
        }
        Err(e) => {
            tracing::error!(error = %e, kind = T::KIND, "refusing to send an invalid message")
        }
    }
}

async fn put_key<T: Message>(session: &zenoh::Session, key: &str, msg: &T) {
    match encode(msg) {
        Ok(bytes) => {
            if let Err(e) = session.put(key, bytes).await {
                tracing::warn!(error = %e, kind = T::KIND, "publish failed");
            }
        }
        Err(e) => {
            tracing::error!(error = %e, kind = T::KIND, "refusing to send an invalid message")
        }
    }
}
