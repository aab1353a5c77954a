//! A frozen executor (SIGSTOP): the fleet notices within its 1 s lease and
//! re-commits the task; when the agent is thawed it does not resume the
//! task (fenced by the newer ballot), and no task is ever claimed by two
//! live agents.

use flotilla_protocol::alloc::{Action, Capability};
use flotilla_protocol::ids::{FleetName, TaskId};
use flotilla_protocol::keys::FleetKeys;
use flotilla_tests::observer::Observer;
use flotilla_tests::{announce, session, task, unique_fleet, wait_all_quorum, wait_for, Fleet};
use std::time::{Duration, Instant};

fn holder(obs: &Observer, t: TaskId, after: usize) -> Option<String> {
    obs.with(|seen| seen.committed_to(t, after).map(|(agent, _)| agent))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_frozen_executor_is_replaced_and_fenced() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let name = unique_fleet("freeze");
    let fleet = Fleet::start("tiny.json", &name)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let s = session(&fleet.sim.endpoint, &name).await?;
    let obs = Observer::new(&s, &keys).await?;
    wait_all_quorum(&obs).await?;

    let t = task(
        Action::Navigate,
        "exit",
        Capability::ObjectManipulation,
        vec![],
    );
    announce(&s, &keys, std::slice::from_ref(&t)).await?;
    let first = wait_for("committed", Duration::from_secs(10), || {
        holder(&obs, t.id, 0)
    })
    .await?;
    wait_for("executing", Duration::from_secs(10), || {
        obs.with(|seen| seen.claims.values().any(|c| c.task == t.id).then_some(()))
    })
    .await?;
    let n = obs.with(|seen| seen.commits.len());
    println!("--- kill -STOP {first}");
    let frozen_at = Instant::now();
    fleet.agents[&first].signal("STOP")?;
    let second = wait_for("re-committed", Duration::from_secs(10), || {
        holder(&obs, t.id, n)
    })
    .await?;
    println!(
        "    re-committed to {second} after {:?}",
        frozen_at.elapsed()
    );
    assert_ne!(first, second);
    println!("--- kill -CONT {first}");
    fleet.agents[&first].signal("CONT")?;
    wait_for("done by the new holder", Duration::from_secs(60), || {
        obs.with(|seen| seen.done_by(t.id, &second).then_some(()))
    })
    .await?;
    obs.with(|seen| {
        assert!(
            !seen
                .dones
                .iter()
                .any(|(_, d)| d.task == t.id && d.agent.as_str() == first),
            "the thawed agent finished the task too"
        );
    });
    obs.assert_no_double_claims();
    Ok(())
}
