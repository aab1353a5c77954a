//! Failures with real processes: kill -9 the executing worker (its task is
//! re-committed to another capable agent and completed, never with two
//! executors), kill -9 the leader (the coordinator takes over), kill three
//! (still commits), kill the worst four (no quorum, nothing commits),
//! restart one (it resumes).

use flotilla_protocol::alloc::{Action, AgentStatus, Capability};
use flotilla_protocol::ids::{FleetName, TaskId};
use flotilla_protocol::keys::FleetKeys;
use flotilla_tests::observer::Observer;
use flotilla_tests::{announce, session, task, unique_fleet, wait_all_quorum, wait_for, Fleet};
use std::time::{Duration, Instant};

fn committed_to(obs: &Observer, t: TaskId, after: usize) -> Option<(String, String)> {
    obs.with(|seen| seen.committed_to(t, after))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killed_executor_and_killed_leader_are_replaced() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let name = unique_fleet("failover");
    let mut fleet = Fleet::start("tiny.json", &name)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let s = session(&fleet.sim.endpoint, &name).await?;
    let obs = Observer::new(&s, &keys).await?;
    wait_all_quorum(&obs).await?;

    println!("--- a manipulation task far away; kill -9 its executor mid-task");
    let t = task(
        Action::Navigate,
        "exit",
        Capability::ObjectManipulation,
        vec![],
    );
    announce(&s, &keys, std::slice::from_ref(&t)).await?;
    let (first, _) = wait_for("the task committed", Duration::from_secs(10), || {
        committed_to(&obs, t.id, 0)
    })
    .await?;
    wait_for("its executor moving", Duration::from_secs(10), || {
        obs.with(|seen| {
            seen.states
                .values()
                .find(|st| st.id.as_str() == first && st.current_task == Some(t.id))
                .map(|_| ())
        })
    })
    .await?;
    let n_commits = obs.with(|seen| seen.commits.len());
    let killed_at = Instant::now();
    fleet.kill(&first)?;
    let (second, _) = wait_for("the task re-committed", Duration::from_secs(10), || {
        committed_to(&obs, t.id, n_commits)
    })
    .await?;
    let recommit = killed_at.elapsed();
    println!("    {first} killed; re-committed to {second} after {recommit:?}");
    assert_ne!(first, second);
    assert!(
        [
            "worker-1",
            "worker-2",
            "worker-3",
            "worker-4",
            "specialist-1"
        ]
        .contains(&second.as_str()),
        "{second} cannot manipulate"
    );
    wait_for(
        "the task completed by the new executor",
        Duration::from_secs(60),
        || obs.with(|seen| seen.done_by(t.id, &second).then_some(())),
    )
    .await?;

    println!("--- kill -9 the leader, then announce at once: the coordinator proposes");
    let batch = vec![
        task(Action::Navigate, "kitchen", Capability::Mobility, vec![]),
        task(Action::Navigate, "shelf-a", Capability::Mobility, vec![]),
    ];
    let n_commits = obs.with(|seen| seen.commits.len());
    // Killed first: bids take milliseconds, so a leader killed after the
    // announce may already have committed (the test would then prove
    // nothing). The announce follows at once, before the others may have
    // seen the leader's token vanish. A leader killed between its proposal
    // and its commit is the core's unit test
    // `a_rejection_naming_a_higher_promise_lifts_the_next_round`.
    fleet.kill("leader-1")?;
    announce(&s, &keys, &batch).await?;
    for b in &batch {
        let (_, proposer) = wait_for("batch committed", Duration::from_secs(10), || {
            committed_to(&obs, b.id, n_commits)
        })
        .await?;
        println!("    {} committed under proposer {proposer}", b.id);
        assert_eq!(
            proposer, "coordinator-1",
            "the next proposer after the leader"
        );
    }
    wait_for("batch done", Duration::from_secs(60), || {
        obs.with(|seen| {
            batch
                .iter()
                .all(|b| seen.dones.iter().any(|(_, d)| d.task == b.id && d.success))
                .then_some(())
        })
    })
    .await?;

    println!("--- three dead (leader, coordinator, {first}): still commits");
    fleet.kill("coordinator-1")?;
    let t3 = task(Action::Navigate, "table", Capability::Mobility, vec![]);
    let n_commits = obs.with(|seen| seen.commits.len());
    announce(&s, &keys, std::slice::from_ref(&t3)).await?;
    let (_, proposer) = wait_for("committed with three dead", Duration::from_secs(10), || {
        committed_to(&obs, t3.id, n_commits)
    })
    .await?;
    println!("    committed under proposer {proposer}");
    assert_ne!(proposer, "leader-1");
    assert_ne!(proposer, "coordinator-1");

    println!("--- a fourth dead: no quorum, nothing commits");
    let fourth = ["worker-1", "worker-2", "worker-3", "worker-4"]
        .into_iter()
        .find(|w| *w != first && *w != second)
        .unwrap_or("worker-4");
    fleet.kill(fourth)?;
    wait_for(
        "every live agent reports no quorum",
        Duration::from_secs(5),
        || {
            obs.with(|seen| {
                let live: Vec<_> = seen
                    .states
                    .values()
                    .filter(|st| fleet.agents.contains_key(st.id.as_str()))
                    .collect();
                live.iter()
                    .all(|st| st.status == AgentStatus::NoQuorum && !st.quorum)
                    .then_some(())
            })
        },
    )
    .await?;
    let t4 = task(Action::Navigate, "kitchen", Capability::Mobility, vec![]);
    let n_commits = obs.with(|seen| seen.commits.len());
    announce(&s, &keys, std::slice::from_ref(&t4)).await?;
    let none = wait_for("a commit without quorum", Duration::from_secs(3), || {
        committed_to(&obs, t4.id, n_commits)
    })
    .await;
    assert!(none.is_err(), "committed without a quorum: {none:?}");

    println!("--- restart {fourth}: it rejoins, the fleet resumes");
    fleet.start_agent(fourth)?;
    let (who, _) = wait_for("commit after the restart", Duration::from_secs(30), || {
        committed_to(&obs, t4.id, n_commits)
    })
    .await?;
    println!("    committed to {who}");
    obs.assert_no_double_claims();
    Ok(())
}
