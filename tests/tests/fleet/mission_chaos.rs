//! Chaos during a mission, with real processes: kill -9 two agents chosen
//! by a seeded draw (the seed is printed; `FLOTILLA_CHAOS_SEED` replays
//! it) while the mission runs — it still completes; kill -9 the gateway
//! and start it again on the same data directory — the mission is
//! recovered from the store, catches up with what the agents did while it
//! was down, and completes.

use flotilla_protocol::ids::FleetName;
use flotilla_protocol::keys::FleetKeys;
use flotilla_protocol::mission::{MissionState, TaskProgress};
use flotilla_tests::observer::Observer;
use flotilla_tests::{
    data_dir, missions, session, start_gateway, unique_fleet, wait_all_quorum, wait_for, Fleet,
    FLEET,
};
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_mission_survives_killed_agents_and_a_killed_gateway() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let seed: u64 = std::env::var("FLOTILLA_CHAOS_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(1)
        });
    println!("--- chaos seed {seed} (replay with FLOTILLA_CHAOS_SEED={seed})");
    let name = unique_fleet("chaos");
    let mut fleet = Fleet::start("tiny.json", &name)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let dir = data_dir("chaos")?;
    let mut gw = start_gateway(&fleet.sim.endpoint, &name, &dir)?;
    let s = session(&fleet.sim.endpoint, &name).await?;
    let obs = Observer::new(&s, &keys).await?;
    wait_all_quorum(&obs).await?;

    let text = "Go to the kitchen, then go to the packing station, then go to the table";
    let v = missions::send(&s, &keys, text).await?;
    println!("--- {text:?} → {} tasks", v.tasks.len());
    assert_eq!(v.tasks.len(), 3);

    // Two distinct agents from the seed (xorshift).
    let mut x = seed.max(1);
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let first = FLEET[(next() % 8) as usize].0;
    let mut second = FLEET[(next() % 8) as usize].0;
    while second == first {
        second = FLEET[(next() % 8) as usize].0;
    }
    // Mid-mission: once the first task is executing.
    let t1 = v.tasks[0].spec.id;
    wait_for("the first task executing", Duration::from_secs(20), || {
        obs.with(|seen| {
            seen.states
                .values()
                .any(|st| st.current_task == Some(t1))
                .then_some(())
        })
    })
    .await?;
    fleet.kill(first)?;
    fleet.kill(second)?;
    println!("--- killed {first} and {second}");

    // Then the gateway, once a second task is committed.
    let t2 = v.tasks[1].spec.id;
    let waited = std::time::Instant::now();
    wait_for(
        "the second task committed",
        Duration::from_secs(240),
        || obs.with(|seen| seen.committed_to(t2, 0).map(|_| ())),
    )
    .await?;
    println!(
        "--- second task committed {:.1} s after the kills",
        waited.elapsed().as_secs_f64()
    );
    println!("--- kill -9 the gateway");
    gw.proc.signal("KILL")?;
    gw.proc.wait_exit(Duration::from_secs(5))?;
    // The agents keep working while it is down.
    wait_for(
        "the second task done without the gateway",
        Duration::from_secs(90),
        || {
            obs.with(|seen| {
                seen.dones
                    .iter()
                    .any(|(_, d)| d.task == t2 && d.success)
                    .then_some(())
            })
        },
    )
    .await?;
    println!("--- restart the gateway on the same data directory");
    let _gw = start_gateway(&fleet.sim.endpoint, &name, &dir)?;
    // The first answer of the new gateway (its queryable takes a moment to
    // be routed to us).
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    let back = loop {
        match missions::status(&s, &keys, v.id).await? {
            Some(r) => break r,
            None if std::time::Instant::now() < deadline => {
                tokio::time::sleep(Duration::from_millis(100)).await
            }
            None => anyhow::bail!("the restarted gateway never answered"),
        }
    };
    let back = back.map_err(|e| {
        anyhow::anyhow!(
            "the restarted gateway does not know the mission: {}",
            e.message
        )
    })?;
    println!(
        "    recovered: {} with {} of {} tasks done",
        back.state,
        back.done(),
        back.tasks.len()
    );
    assert_eq!(back.text, text);
    let end = missions::wait_finished(&s, &keys, v.id, Duration::from_secs(120)).await?;
    println!("    mission {}: {}", end.id, end.state);
    assert_eq!(end.state, MissionState::Completed, "{:?}", end.reason);
    assert!(end.tasks.iter().all(|t| t.progress == TaskProgress::Done));
    obs.assert_no_double_claims();
    Ok(())
}
