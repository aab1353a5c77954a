//! A test publisher that replays, reorders and forges protocol messages
//! (old commits, lower-ballot commits and proposals for a task that is
//! executing) causes no double commit and no second executor.

use flotilla_protocol::alloc::{
    Action, Assignment, Ballot, Capability, Proposal, TaskAnnounce, TaskSpec, TaskState, TaskTable,
};
use flotilla_protocol::ids::{FleetName, RobotId};
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::{decode, encode, PROTOCOL_VERSION};
use flotilla_tests::observer::Observer;
use flotilla_tests::{session, task, unique_fleet, wait_all_quorum, wait_for, Fleet, FLEET};
use std::time::Duration;

fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("{e}")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn replayed_and_forged_messages_cause_no_double_commit() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let name = unique_fleet("replay");
    let fleet = Fleet::start("tiny.json", &name)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let s = session(&fleet.sim.endpoint, &name).await?;
    let obs = Observer::new(&s, &keys).await?;
    wait_all_quorum(&obs).await?;

    let first: Vec<TaskSpec> = ["kitchen", "shelf-a"]
        .iter()
        .map(|l| task(Action::Navigate, l, Capability::Mobility, vec![]))
        .collect();
    let x = task(Action::Navigate, "exit", Capability::Mobility, vec![]);
    let announce = |tasks: Vec<TaskSpec>| {
        encode(&TaskAnnounce {
            v: PROTOCOL_VERSION,
            tasks,
            done: vec![],
        })
    };
    s.put(keys.key(&Key::AllocTasks), announce(first.clone())?)
        .await
        .map_err(err)?;
    wait_for("first tasks committed", Duration::from_secs(10), || {
        obs.with(|seen| (!seen.commits.is_empty()).then_some(()))
    })
    .await?;
    s.put(keys.key(&Key::AllocTasks), announce(vec![x.clone()])?)
        .await
        .map_err(err)?;
    let (holder, ballot) = wait_for("x committed", Duration::from_secs(10), || {
        obs.with(|seen| {
            seen.commits.iter().find_map(|(_, c)| {
                c.assignments
                    .iter()
                    .find(|a| a.task == x.id)
                    .map(|a| (a.agent.clone(), c.ballot.clone()))
            })
        })
    })
    .await?;
    println!("--- x held by {holder} under {ballot}; replaying and forging");
    let other = RobotId::new(if holder.as_str() == "scout-1" {
        "worker-3"
    } else {
        "scout-1"
    })?;
    let recorded: Vec<_> = obs.with(|seen| seen.commits.iter().map(|(_, c)| c.clone()).collect());
    for round in 0..3 {
        // Replays, newest first (reordered).
        for c in recorded.iter().rev() {
            s.put(keys.key(&Key::AllocCommit), encode(c)?)
                .await
                .map_err(err)?;
        }
        // A forged commit and proposal moving x under a lower ballot.
        let low = Ballot {
            round: ballot.round.saturating_sub(1),
            proposer: RobotId::new("coordinator-1")?,
        };
        let mut forged = recorded.last().cloned().ok_or_else(|| err("no commit"))?;
        forged.ballot = low.clone();
        forged.tasks = vec![x.clone()];
        forged.assignments = vec![Assignment {
            task: x.id,
            agent: other.clone(),
            cost: 1.0,
        }];
        forged.unassignable = vec![];
        s.put(keys.key(&Key::AllocCommit), encode(&forged)?)
            .await
            .map_err(err)?;
        let p = Proposal {
            v: PROTOCOL_VERSION,
            ballot: low,
            tasks: vec![x.clone()],
            assignments: forged.assignments.clone(),
            unassignable: vec![],
            members: FLEET
                .iter()
                .map(|(id, _)| RobotId::new(*id))
                .collect::<Result<_, _>>()?,
        };
        s.put(keys.key(&Key::AllocProposal), encode(&p)?)
            .await
            .map_err(err)?;
        println!("    replay round {round} sent");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }

    wait_for("x done", Duration::from_secs(60), || {
        obs.with(|seen| {
            seen.dones
                .iter()
                .any(|(_, d)| d.task == x.id && d.success)
                .then_some(())
        })
    })
    .await?;
    obs.with(|seen| {
        let doers: Vec<&RobotId> = seen
            .dones
            .iter()
            .filter(|(_, d)| d.task == x.id)
            .map(|(_, d)| &d.agent)
            .collect();
        assert_eq!(doers, vec![&holder], "x completed by {doers:?}");
        for (id, st) in &seen.states {
            assert!(
                st.current_task != Some(x.id) || id == &holder,
                "{id} claims x"
            );
        }
    });
    obs.assert_no_double_claims();
    // Every agent's table agrees: x done by its holder.
    let replies = s
        .get(keys.all_tables())
        .target(zenoh::query::QueryTarget::All)
        .consolidation(zenoh::query::ConsolidationMode::None)
        .timeout(Duration::from_secs(2))
        .await
        .map_err(err)?;
    let mut tables = 0;
    while let Ok(r) = replies.recv_async().await {
        let Ok(sample) = r.result() else { continue };
        let t: TaskTable = decode(&sample.payload().to_bytes())?;
        let e = t
            .tasks
            .iter()
            .find(|e| e.spec.id == x.id)
            .ok_or_else(|| err("x missing"))?;
        assert_eq!(
            e.state,
            TaskState::Done {
                agent: holder.clone()
            },
            "table of {}",
            t.agent
        );
        tables += 1;
    }
    assert_eq!(tables, 8, "every agent answered its table");
    Ok(())
}
