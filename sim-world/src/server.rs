//! The Zenoh adapter of the world: steps it in (scaled) real time, publishes
//! `world/state` and `world/events`, applies `robots/*/cmd`, answers the
//! `world/*` and `robots/*/obs` queries.
//!
//! Everything inbound is decoded by `flotilla_protocol::decode` in the Zenoh
//! callback; a message that fails is answered with a `command_rejected`
//! event (commands) or an error reply (queries) and goes no further. The
//! world itself is owned by one task, so no lock is held across I/O.
//!
//! Safety rule: a robot whose last command is older than
//! [`ServerConfig::cmd_timeout`] (wall-clock) is stopped, so a robot whose
//! agent vanished does not keep driving.

use crate::watchdog::CommandWatchdog;
use crate::world::{Applied, World};
use flotilla_protocol::command::RobotCommand;
use flotilla_protocol::event::EventKind;
use flotilla_protocol::ids::RobotId;
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::scenario::ScenarioReply;
use flotilla_protocol::world::{ErrorReply, LocationsReply, ObjectsReply, WorldMetrics};
use flotilla_protocol::{decode, encode, Message, PROTOCOL_VERSION};
use std::future::Future;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;
use zenoh::qos::CongestionControl;
use zenoh::query::Query;

/// Default state publish rate (Hz, wall clock).
pub const DEFAULT_PUBLISH_HZ: f64 = 50.0;
/// Default command timeout.
pub const DEFAULT_CMD_TIMEOUT: Duration = Duration::from_millis(250);
/// Most steps taken in one tick to catch up after a stall.
pub const MAX_CATCH_UP_STEPS: u64 = 20;
/// Inbound queue depth; beyond it commands are dropped (and counted).
pub const INBOUND_QUEUE: usize = 8192;

/// How the server runs.
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// State publish rate in Hz (wall clock).
    pub publish_hz: f64,
    /// Simulated seconds per wall-clock second.
    pub time_scale: f64,
    /// A robot with no command for this long (wall clock) is stopped.
    pub cmd_timeout: Duration,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self {
            publish_hz: DEFAULT_PUBLISH_HZ,
            time_scale: 1.0,
            cmd_timeout: DEFAULT_CMD_TIMEOUT,
        }
    }
}

/// Why the server stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum ServerError {
    #[error("invalid server setting: {0}")]
    Config(String),
    #[error("zenoh: {0}")]
    Zenoh(String),
}

fn zerr(e: impl std::fmt::Display) -> ServerError {
    ServerError::Zenoh(e.to_string())
}

/// What the server did, returned when it stops.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub steps: u64,
    pub sim_time: f64,
    pub wall_time: f64,
    pub states_published: u64,
    pub events_published: u64,
}

#[derive(Debug, Clone, Copy)]
enum QueryKind {
    Scenario,
    Locations,
    Objects,
    Metrics,
    Observation,
}

enum Inbound {
    Command(RobotCommand),
    Rejected {
        robot: Option<RobotId>,
        key: String,
        reason: String,
    },
    Query(QueryKind, Query),
}

fn reject(robot: Option<RobotId>, key: &str, reason: String) -> Inbound {
    Inbound::Rejected {
        robot,
        key: key.chars().take(200).collect(),
        reason,
    }
}

/// Checks one inbound command sample: key, size, schema, ranges, and that
/// the robot in the body is the robot in the key.
fn admit_command(keys: &FleetKeys, key: &str, payload: &[u8]) -> Inbound {
    let robot = match keys.parse(key) {
        Ok(Key::RobotCmd(id)) => id,
        Ok(_) | Err(_) => return reject(None, key, "not a robots/<id>/cmd key".into()),
    };
    match decode::<RobotCommand>(payload) {
        Ok(cmd) if cmd.robot == robot => Inbound::Command(cmd),
        Ok(cmd) => reject(
            Some(robot.clone()),
            key,
            format!(
                "command for robot {:?} sent on the key of robot {:?}",
                cmd.robot.as_str(),
                robot.as_str()
            ),
        ),
        Err(e) => reject(Some(robot), key, e.to_string()),
    }
}

/// A world server whose subscriber, queryables and publishers are declared:
/// once [`Server::start`] returns, commands and queries are being received.
pub struct Server {
    session: zenoh::Session,
    keys: FleetKeys,
    world: World,
    config: ServerConfig,
    rx: mpsc::Receiver<Inbound>,
    commands: zenoh::pubsub::Subscriber<()>,
    queryables: Vec<zenoh::query::Queryable<()>>,
    state_pub: zenoh::pubsub::Publisher<'static>,
    event_pub: zenoh::pubsub::Publisher<'static>,
}

impl Server {
    /// Validates `config` and declares everything on `session`.
    pub async fn start(
        session: zenoh::Session,
        keys: FleetKeys,
        world: World,
        config: ServerConfig,
    ) -> Result<Server, ServerError> {
        if !(config.publish_hz > 0.0 && config.publish_hz <= 1000.0) {
            return Err(ServerError::Config(format!(
                "publish rate {} Hz is outside (0, 1000]",
                config.publish_hz
            )));
        }
        if !(config.time_scale > 0.0 && config.time_scale <= 100.0) {
            return Err(ServerError::Config(format!(
                "time scale {} is outside (0, 100]",
                config.time_scale
            )));
        }
        let (tx, rx) = mpsc::channel::<Inbound>(INBOUND_QUEUE);

        let cmd_tx = tx.clone();
        let cmd_keys = keys.clone();
        let commands = session
            .declare_subscriber(keys.all_robot_cmds())
            .callback(move |sample| {
                let key = sample.key_expr().as_str();
                let msg = admit_command(&cmd_keys, key, &sample.payload().to_bytes());
                if cmd_tx.try_send(msg).is_err() {
                    tracing::warn!(key, "inbound queue full: command dropped");
                }
            })
            .await
            .map_err(zerr)?;

        let mut queryables = Vec::new();
        for (key, kind) in [
            (keys.key(&Key::WorldScenario), QueryKind::Scenario),
            (keys.key(&Key::WorldLocations), QueryKind::Locations),
            (keys.key(&Key::WorldObjects), QueryKind::Objects),
            (keys.key(&Key::WorldMetrics), QueryKind::Metrics),
            (keys.all_robot_obs(), QueryKind::Observation),
        ] {
            let qtx = tx.clone();
            let q = session
                .declare_queryable(key)
                .callback(move |query| {
                    if qtx.try_send(Inbound::Query(kind, query)).is_err() {
                        tracing::warn!("inbound queue full: query dropped");
                    }
                })
                .await
                .map_err(zerr)?;
            queryables.push(q);
        }

        let state_pub = session
            .declare_publisher(keys.key(&Key::WorldState))
            .await
            .map_err(zerr)?;
        let event_pub = session
            .declare_publisher(keys.key(&Key::WorldEvents))
            .congestion_control(CongestionControl::Block)
            .await
            .map_err(zerr)?;
        Ok(Server {
            session,
            keys,
            world,
            config,
            rx,
            commands,
            queryables,
            state_pub,
            event_pub,
        })
    }

    /// Runs until `shutdown` resolves, then undeclares everything and closes
    /// the session.
    pub async fn run(self, shutdown: impl Future<Output = ()>) -> Result<RunSummary, ServerError> {
        let Server {
            session,
            keys,
            mut world,
            config,
            mut rx,
            commands,
            queryables,
            state_pub,
            event_pub,
        } = self;
        let robot_ids: Vec<RobotId> = world.robot_ids().cloned().collect();
        let mut watchdog = CommandWatchdog::new(config.cmd_timeout);
        let dt = 1.0 / f64::from(world.scenario().physics.step_hz);
        let tick_period = Duration::from_secs_f64((dt / config.time_scale).max(0.001));
        let publish_period = Duration::from_secs_f64(1.0 / config.publish_hz);
        let mut tick = tokio::time::interval(tick_period);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        let start = Instant::now();
        // Step index that corresponds to `origin`: moved forward after a stall
        // so the world never races to catch up more than MAX_CATCH_UP_STEPS.
        let mut origin = (start, 0u64);
        let mut next_publish = start;
        let mut summary = RunSummary {
            steps: 0,
            sim_time: 0.0,
            wall_time: 0.0,
            states_published: 0,
            events_published: 0,
        };

        tracing::info!(
            scenario = %world.scenario().name,
            robots = robot_ids.len(),
            step_hz = world.scenario().physics.step_hz,
            publish_hz = config.publish_hz,
            time_scale = config.time_scale,
            cmd_timeout_ms = config.cmd_timeout.as_millis() as u64,
            "world server running"
        );

        tokio::pin!(shutdown);
        loop {
            tokio::select! {
                biased;
                _ = &mut shutdown => break,
                _ = tick.tick() => {
                    let now = Instant::now();
                    let due = origin.1
                        + ((now - origin.0).as_secs_f64() * config.time_scale / dt) as u64;
                    let behind = due.saturating_sub(world.step_count());
                    if behind > MAX_CATCH_UP_STEPS {
                        tracing::warn!(behind, "world fell behind real time; skipping ahead");
                        origin = (now, world.step_count() + MAX_CATCH_UP_STEPS);
                    }
                    let target = world.step_count() + behind.min(MAX_CATCH_UP_STEPS);
                    while world.step_count() < target {
                        watchdog.before_step(&mut world, now - start);
                        world.step();
                    }
                    for ev in world.take_events() {
                        if let EventKind::Collision { robot, other, kind, force_n } = &ev.event {
                            tracing::warn!(%robot, ?other, ?kind, force_n, "collision");
                        }
                        publish(&event_pub, &ev).await;
                        summary.events_published += 1;
                    }
                    if now >= next_publish {
                        next_publish += publish_period;
                        if next_publish < now {
                            next_publish = now + publish_period;
                        }
                        publish(&state_pub, &world.state()).await;
                        summary.states_published += 1;
                    }
                }
                msg = rx.recv() => {
                    let Some(msg) = msg else { break };
                    match msg {
                        Inbound::Command(cmd) => {
                            match world.apply_command(&cmd) {
                                Ok(Applied::Yes) => watchdog.applied(&cmd.robot, start.elapsed()),
                                Ok(Applied::Stale) => {
                                    tracing::debug!(robot = %cmd.robot, seq = cmd.seq, "stale command ignored");
                                }
                                Err(e) => {
                                    let key = keys.key(&Key::RobotCmd(cmd.robot.clone()));
                                    world.push_event(EventKind::CommandRejected {
                                        robot: Some(cmd.robot.clone()),
                                        key,
                                        reason: e.to_string(),
                                    });
                                }
                            }
                        }
                        Inbound::Rejected { robot, key, reason } => {
                            tracing::warn!(?robot, key, reason, "command rejected");
                            world.push_event(EventKind::CommandRejected { robot, key, reason });
                        }
                        Inbound::Query(kind, query) => {
                            answer(&keys, &world, kind, query, start).await;
                        }
                    }
                }
            }
        }

        // Publish what is left, then undeclare everything before closing.
        for ev in world.take_events() {
            publish(&event_pub, &ev).await;
            summary.events_published += 1;
        }
        summary.steps = world.step_count();
        summary.sim_time = world.sim_time();
        summary.wall_time = start.elapsed().as_secs_f64();
        drop(queryables);
        drop(commands);
        let _ = state_pub.undeclare().await;
        let _ = event_pub.undeclare().await;
        session.close().await.map_err(zerr)?;
        tracing::info!(
            steps = summary.steps,
            sim_time = summary.sim_time,
            "world server stopped"
        );
        Ok(summary)
    }
}

async fn publish<T: Message>(publisher: &zenoh::pubsub::Publisher<'_>, msg: &T) {
    match encode(msg) {
        Ok(bytes) => {
            if let Err(e) = publisher.put(bytes).await {
                tracing::warn!(error = %e, kind = T::KIND, "publish failed");
            }
        }
        Err(e) => {
            tracing::error!(error = %e, kind = T::KIND, "refusing to publish an invalid message")
        }
    }
}

async fn reply<T: Message>(query: &Query, msg: &T) {
    let result = match encode(msg) {
        Ok(bytes) => query.reply(query.key_expr().clone(), bytes).await,
        Err(e) => {
            tracing::error!(error = %e, kind = T::KIND, "cannot encode reply");
            reply_error(query, &e.to_string()).await;
            return;
        }
    };
    if let Err(e) = result {
        tracing::warn!(error = %e, "reply failed");
    }
}

async fn reply_error(query: &Query, error: &str) {
    let body = encode(&ErrorReply::new(error)).unwrap_or_default();
    if let Err(e) = query.reply_err(body).await {
        tracing::warn!(error = %e, "error reply failed");
    }
}

async fn answer(keys: &FleetKeys, world: &World, kind: QueryKind, query: Query, start: Instant) {
    match kind {
        QueryKind::Scenario => reply(&query, &ScenarioReply::new(world.scenario().clone())).await,
        QueryKind::Locations => {
            let msg = LocationsReply {
                v: PROTOCOL_VERSION,
                locations: world.locations(),
            };
            reply(&query, &msg).await
        }
        QueryKind::Objects => {
            let msg = ObjectsReply {
                v: PROTOCOL_VERSION,
                objects: world.objects(),
                doors: world.doors(),
            };
            reply(&query, &msg).await
        }
        QueryKind::Metrics => {
            let wall = start.elapsed().as_secs_f64();
            let (applied, rejected, timeouts) = world.command_counters();
            let msg = WorldMetrics {
                v: PROTOCOL_VERSION,
                step: world.step_count(),
                sim_time: world.sim_time(),
                wall_time: wall,
                time_ratio: if wall > 0.0 {
                    world.sim_time() / wall
                } else {
                    0.0
                },
                collisions: world.collisions(),
                min_human_robot_separation: world.min_human_robot_separation(),
                distance_travelled: world.distance_travelled(),
                commands_applied: applied,
                commands_rejected: rejected,
                stale_commands: world.stale_commands(),
                command_timeouts: timeouts,
            };
            reply(&query, &msg).await
        }
        QueryKind::Observation => {
            let key = query.key_expr().as_str().to_string();
            match keys.parse(&key) {
                Ok(Key::RobotObs(id)) => match world.observation(&id) {
                    Ok(obs) => reply(&query, &obs).await,
                    Err(e) => reply_error(&query, &e.to_string()).await,
                },
                _ => {
                    reply_error(
                        &query,
                        "ask for one robot's observation: robots/<id>/obs (no wildcards)",
                    )
                    .await
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flotilla_protocol::ids::FleetName;

    fn keys() -> FleetKeys {
        FleetKeys::new(FleetName::new("t").unwrap())
    }

    #[test]
    fn admits_a_good_command() {
        let body = br#"{"v":1,"robot":"worker-1","seq":1,"twist":{"vx":0.5,"vy":0,"wz":0}}"#;
        assert!(matches!(
            admit_command(&keys(), "flotilla/t/robots/worker-1/cmd", body),
            Inbound::Command(_)
        ));
    }

    #[test]
    fn rejects_nan_wrong_robot_and_junk() {
        let k = "flotilla/t/robots/worker-1/cmd";
        for body in [
            &br#"{"v":1,"robot":"worker-1","seq":1,"twist":{"vx":NaN,"vy":0,"wz":0}}"#[..],
            br#"{"v":1,"robot":"worker-2","seq":1,"twist":{"vx":0,"vy":0,"wz":0}}"#,
            br#"{"v":1,"robot":"worker-1","seq":1,"twist":{"vx":1e9,"vy":0,"wz":0}}"#,
            b"\xff\xfe",
        ] {
            match admit_command(&keys(), k, body) {
                Inbound::Rejected { reason, .. } => assert!(!reason.is_empty()),
                _ => panic!("accepted {:?}", String::from_utf8_lossy(body)),
            }
        }
    }
}
