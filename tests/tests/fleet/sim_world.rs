//! The real `sim-world` process over real Zenoh on loopback: a velocity
//! command moves a robot in the published state; a stale command stops it;
//! a NaN command is rejected with an error event while the server keeps
//! running; queries answer; SIGTERM shuts it down cleanly.

use anyhow::Context;
use flotilla_protocol::command::RobotCommand;
use flotilla_protocol::event::{EventKind, WorldEvent};
use flotilla_protocol::geometry::Twist2;
use flotilla_protocol::ids::{FleetName, RobotId};
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::scenario::ScenarioReply;
use flotilla_protocol::world::{Observation, WorldMetrics, WorldState};
use flotilla_protocol::{decode, encode};
use flotilla_tests::{query, session, start_sim_world, unique_fleet, wait_for};
use std::sync::{Arc, Mutex};
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn commands_move_robots_and_bad_commands_are_rejected() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let fleet = unique_fleet("simworld");
    let mut sim = start_sim_world("tiny.json", &fleet, &[])?;
    let keys = FleetKeys::new(FleetName::new(fleet.clone())?);
    let s = session(&sim.endpoint, &fleet).await?;

    let latest: Arc<Mutex<Option<WorldState>>> = Arc::default();
    let l = latest.clone();
    let _states = s
        .declare_subscriber(keys.key(&Key::WorldState))
        .callback(move |sample| {
            if let Ok(st) = decode::<WorldState>(&sample.payload().to_bytes()) {
                *l.lock().unwrap() = Some(st);
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let events: Arc<Mutex<Vec<WorldEvent>>> = Arc::default();
    let ev = events.clone();
    let _events = s
        .declare_subscriber(keys.key(&Key::WorldEvents))
        .callback(move |sample| {
            if let Ok(e) = decode::<WorldEvent>(&sample.payload().to_bytes()) {
                ev.lock().unwrap().push(e);
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;

    let robot = RobotId::new("worker-1")?;
    println!("--- wait for the first world state");
    let first = wait_for("a world state", Duration::from_secs(10), || {
        latest.lock().unwrap().clone()
    })
    .await?;
    let x0 = first.robot(&robot).expect("worker-1 in state").pose.x;

    println!("--- drive worker-1 forward");
    let cmd_key = keys.key(&Key::RobotCmd(robot.clone()));
    let publisher = s
        .declare_publisher(cmd_key.clone())
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut seq = 0;
    let moved = loop {
        seq += 1;
        let cmd = RobotCommand::velocity(robot.clone(), seq, Twist2::new(0.5, 0.0, 0.0));
        publisher
            .put(encode(&cmd)?)
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let x = latest
            .lock()
            .unwrap()
            .as_ref()
            .and_then(|st| st.robot(&robot).map(|r| r.pose.x));
        if x.is_some_and(|x| x > x0 + 0.2) {
            break true;
        }
        if seq > 200 {
            break false;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    assert!(moved, "worker-1 did not move in the published state");

    println!("--- stop sending: the command timeout must stop the robot");
    let stopped = wait_for(
        "worker-1 stopped by the command timeout",
        Duration::from_secs(5),
        || {
            latest
                .lock()
                .unwrap()
                .as_ref()
                .and_then(|st| st.robot(&robot).cloned())
                .filter(|r| r.cmd_timed_out && r.twist.is_zero())
        },
    )
    .await?;
    println!("    stopped at x = {}", stopped.pose.x);

    println!("--- send a NaN command");
    let nan = format!(
        r#"{{"v":1,"robot":"worker-1","seq":{},"twist":{{"vx":NaN,"vy":0,"wz":0}}}}"#,
        seq + 1
    );
    publisher
        .put(nan.into_bytes())
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let rejected = wait_for("a command_rejected event", Duration::from_secs(5), || {
        events.lock().unwrap().iter().find_map(|e| match &e.event {
            EventKind::CommandRejected {
                robot: Some(r),
                reason,
                ..
            } if r == &robot => Some(reason.clone()),
            _ => None,
        })
    })
    .await?;
    println!("    rejected: {rejected}");
    assert!(rejected.contains("malformed"), "{rejected}");

    println!("--- the server keeps running and stepping");
    let step_then = latest.lock().unwrap().as_ref().map(|s| s.step).unwrap_or(0);
    wait_for("a newer world state", Duration::from_secs(5), || {
        latest
            .lock()
            .unwrap()
            .as_ref()
            .filter(|s| s.step > step_then + 10)
            .map(|_| ())
    })
    .await?;
    assert!(
        sim.proc.running(),
        "sim-world died: {}",
        sim.proc.tail_log()
    );

    println!("--- queries answer");
    let m: WorldMetrics =
        decode(&query(&s, &keys.key(&Key::WorldMetrics), Duration::from_secs(5)).await?)?;
    assert!(m.commands_rejected >= 1 && m.commands_applied >= 1, "{m:?}");
    assert_eq!(m.collisions.total(), 0);
    assert!(m.time_ratio > 0.5 && m.time_ratio < 1.5, "{m:?}");
    let obs: Observation = decode(
        &query(
            &s,
            &keys.key(&Key::RobotObs(robot.clone())),
            Duration::from_secs(5),
        )
        .await?,
    )?;
    assert_eq!(obs.scan.ranges.len(), 64);
    assert!(obs.robot.pose.x > x0 + 0.2);
    // Its camera crossed the wire whole: 48 × 32 depths and colours, the
    // floor in view below the horizon.
    let cam = obs
        .camera
        .as_ref()
        .context("the observation carries a camera image")?;
    assert_eq!((cam.width, cam.height), (48, 32));
    assert_eq!(cam.depth.len(), 48 * 32);
    assert_eq!(cam.rgb.len(), 3 * 48 * 32);
    let bottom = (31 * 48 + 24) as usize;
    assert!(
        cam.depth[bottom] < 1.5,
        "the floor just ahead: {}",
        cam.depth[bottom]
    );
    let sc: ScenarioReply =
        decode(&query(&s, &keys.key(&Key::WorldScenario), Duration::from_secs(5)).await?)?;
    assert_eq!(sc.scenario.name, "tiny");
    let ghost = keys.key(&Key::RobotObs(RobotId::new("ghost")?));
    let err = query(&s, &ghost, Duration::from_secs(5))
        .await
        .unwrap_err()
        .to_string();
    assert!(err.contains("unknown robot"), "{err}");

    println!("--- SIGTERM: clean exit 0");
    s.close().await.map_err(|e| anyhow::anyhow!("{e}"))?;
    sim.proc.signal("TERM")?;
    let code = sim.proc.wait_exit(Duration::from_secs(10))?;
    assert_eq!(code, Some(0), "{}", sim.proc.tail_log());
    Ok(())
}
