//! Missions end to end through the real gateway and the real fleet
//! (sim-world, eight agents, `fleet-coordinator`, tiny scenario): the
//! demo's mission and five more from the suite, sent together, all
//! complete; nothing is touched; the list shows them; a mission cancelled
//! while it executes stops its executor.

use flotilla_protocol::ids::FleetName;
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::mission::{MissionState, TaskProgress};
use flotilla_protocol::world::WorldMetrics;
use flotilla_tests::observer::Observer;
use flotilla_tests::{
    data_dir, missions, query, session, start_gateway, unique_fleet, wait_all_quorum, wait_for,
    Fleet,
};
use std::time::{Duration, Instant};

const MISSIONS: [&str; 6] = [
    "Pick up the cup and place it on the table",
    "Go to the kitchen",
    "Find the book",
    "Open the door and go outside",
    "Go to the packing station, then go to the charging dock",
    "Inspect the inspection bay",
];

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn six_missions_complete_together() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let name = unique_fleet("missions");
    let fleet = Fleet::start("tiny.json", &name)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let dir = data_dir("missions")?;
    let _gw = start_gateway(&fleet.sim.endpoint, &name, &dir)?;
    let s = session(&fleet.sim.endpoint, &name).await?;
    let obs = Observer::new(&s, &keys).await?;
    wait_all_quorum(&obs).await?;

    let t0 = Instant::now();
    let mut sent = Vec::new();
    for text in MISSIONS {
        let v = missions::send(&s, &keys, text).await?;
        println!(
            "--- {text:?} → mission {} with {} tasks ({})",
            v.id,
            v.tasks.len(),
            v.state
        );
        assert!(!v.tasks.is_empty());
        assert!(matches!(
            v.state,
            MissionState::Pending | MissionState::Allocating
        ));
        sent.push(v);
    }
    for v in &sent {
        let end = missions::expect_completed(&s, &keys, v.id, t0, Duration::from_secs(240)).await?;
        assert!(end.tasks.iter().all(|t| t.progress == TaskProgress::Done));
        assert!(end.tasks.iter().all(|t| t.agent.is_some()));
    }
    let list = missions::list(&s, &keys).await?;
    assert_eq!(list.missions.len(), MISSIONS.len());
    assert!(list
        .missions
        .iter()
        .all(|m| m.state == MissionState::Completed && m.done == m.tasks));
    let m: WorldMetrics = flotilla_protocol::decode(
        &query(&s, &keys.key(&Key::WorldMetrics), Duration::from_secs(5)).await?,
    )?;
    println!(
        "    collisions: human {}, robot {}, static {}",
        m.collisions.robot_human, m.collisions.robot_robot, m.collisions.robot_static
    );
    assert_eq!(m.collisions.robot_human, 0, "a person was hit");
    // The gate's look-ahead sweeps each hull in the agent's mirror of the
    // world: no robot touches a wall, a shelf or another robot either.
    assert_eq!(
        (m.collisions.robot_robot, m.collisions.robot_static),
        (0, 0),
        "robots touched something"
    );

    println!("--- every agent answers its safety audit");
    let mut logs = Vec::new();
    for (id, _) in flotilla_tests::FLEET {
        let rid = flotilla_protocol::ids::RobotId::new(id.to_string())?;
        let bytes = query(
            &s,
            &keys.key(&Key::SafetyAudit(rid)),
            Duration::from_secs(5),
        )
        .await?;
        let log: flotilla_protocol::safety::AuditLog = flotilla_protocol::decode(&bytes)?;
        assert_eq!(log.robot.as_str(), id);
        logs.push(log);
    }
    let mut rules: std::collections::BTreeMap<String, usize> = Default::default();
    for r in logs.iter().flat_map(|l| l.records.iter()) {
        *rules.entry(r.rule.clone()).or_default() += 1;
        assert!(r.world_step > 0 && !r.reason.is_empty());
    }
    println!("    gate decisions audited, by rule: {rules:?}");

    println!("--- cancel a mission while its task executes: the executor stops");
    let v = missions::send(&s, &keys, "Go to the exit, then go to the charging dock").await?;
    let t1 = v.tasks[0].spec.id;
    let who = wait_for("the first task executing", Duration::from_secs(20), || {
        obs.with(|seen| {
            seen.states
                .values()
                .find(|st| st.current_task == Some(t1))
                .map(|st| st.id.to_string())
        })
    })
    .await?;
    let c = missions::cancel(&s, &keys, v.id).await?.expect("cancelled");
    assert_eq!(c.state, MissionState::Cancelled);
    let stopped_at = Instant::now();
    wait_for(
        "the executor stopped and idle",
        Duration::from_secs(2),
        || {
            obs.with(|seen| {
                let idle = seen
                    .states
                    .values()
                    .any(|st| st.id.as_str() == who && st.current_task.is_none());
                let still = seen
                    .world
                    .as_ref()
                    .and_then(|w| w.robots.iter().find(|r| r.id.as_str() == who))
                    .is_some_and(|r| r.twist.is_zero());
                (idle && still).then_some(())
            })
        },
    )
    .await?;
    println!(
        "    {who} stopped {:?} after the cancel",
        stopped_at.elapsed()
    );
    let done = wait_for(
        "no completion of a cancelled task",
        Duration::from_secs(2),
        || obs.with(|seen| seen.dones.iter().any(|(_, d)| d.task == t1).then_some(())),
    )
    .await;
    assert!(done.is_err(), "the cancelled task was completed");
    obs.assert_no_double_claims();
    Ok(())
}
