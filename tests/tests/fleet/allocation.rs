//! Eight real agent processes and sim-world over real Zenoh (tiny
//! scenario): batches are committed at the optimal total cost, capability
//! rules hold, dependencies order execution, tasks complete, the e-stop
//! stops every robot.

use flotilla_protocol::alloc::{Action, Capability, EStop, TaskSpec};
use flotilla_protocol::encode;
use flotilla_protocol::ids::{FleetName, RobotId, TaskId};
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_tests::observer::Observer;
use flotilla_tests::{
    announce, brute_optimum, session, task, unique_fleet, wait_all_quorum, wait_for, Fleet,
};
use std::collections::BTreeSet;
use std::time::{Duration, Instant};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn allocation_is_optimal_capable_ordered_and_completes() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let fleet_name = unique_fleet("alloc");
    let mut fleet = Fleet::start("tiny.json", &fleet_name)?;
    let keys = FleetKeys::new(FleetName::new(fleet_name.clone())?);
    let s = session(&fleet.sim.endpoint, &fleet_name).await?;
    let obs = Observer::new(&s, &keys).await?;

    wait_all_quorum(&obs).await?;

    println!("--- a batch of four navigation tasks");
    let batch: Vec<TaskSpec> = ["kitchen", "table", "inspection-bay", "packing-station"]
        .iter()
        .map(|loc| task(Action::Navigate, loc, Capability::Mobility, vec![]))
        .collect();
    let ids: BTreeSet<TaskId> = batch.iter().map(|t| t.id).collect();
    let t0 = Instant::now();
    announce(&s, &keys, &batch).await?;
    let commit = wait_for("a commit of the batch", Duration::from_secs(10), || {
        obs.with(|seen| {
            seen.commits
                .iter()
                .find(|(_, c)| c.assignments.iter().any(|a| ids.contains(&a.task)))
                .map(|(t, c)| (*t, c.clone()))
        })
    })
    .await?;
    println!(
        "    committed in {:?}: {:?}",
        commit.0 - t0,
        commit.1.assignments
    );
    assert_eq!(commit.1.assignments.len(), 4, "all four in one commit");
    let agents: BTreeSet<&RobotId> = commit.1.assignments.iter().map(|a| &a.agent).collect();
    assert_eq!(agents.len(), 4, "one task per agent");
    // The optimum from the agents' own bids for this ready set.
    let ready: Vec<TaskId> = ids.iter().copied().collect();
    let (costs, bidders) = obs.with(|seen| seen.bid_costs(&ready));
    assert_eq!(bidders.len(), 8, "every agent bid: {bidders:?}");
    let (n, best) = brute_optimum(&costs);
    let got: f64 = commit.1.assignments.iter().map(|a| a.cost).sum();
    println!("    total cost {got:.3} s, brute-force optimum {best:.3} s over {n} tasks");
    assert_eq!(n, 4);
    assert!((got - best).abs() < 1e-6, "committed {got}, optimum {best}");

    println!("--- the batch completes");
    let r = wait_for("all four done", Duration::from_secs(60), || {
        obs.with(|seen| {
            let done: BTreeSet<TaskId> = seen
                .dones
                .iter()
                .filter(|(_, d)| d.success)
                .map(|(_, d)| d.task)
                .collect();
            ids.is_subset(&done).then_some(())
        })
    })
    .await;
    if r.is_err() {
        obs.with(|seen| {
            for r in seen
                .world
                .as_ref()
                .map(|w| w.robots.clone())
                .unwrap_or_default()
            {
                println!("    {} at {:?} twist {:?}", r.id, r.pose, r.twist);
            }
        });
    }
    r?;

    println!("--- precision work goes to the specialist; a dependent task waits");
    let precise = task(
        Action::Inspect,
        "inspection-bay",
        Capability::PrecisionManipulation,
        vec![],
    );
    let after = task(
        Action::Navigate,
        "kitchen",
        Capability::Mobility,
        vec![precise.id],
    );
    announce(&s, &keys, &[precise.clone(), after.clone()]).await?;
    let spec_commit = wait_for("precision task committed", Duration::from_secs(10), || {
        obs.with(|seen| {
            seen.commits.iter().find_map(|(_, c)| {
                c.assignments
                    .iter()
                    .find(|a| a.task == precise.id)
                    .map(|a| a.agent.clone())
            })
        })
    })
    .await?;
    assert_eq!(spec_commit.as_str(), "specialist-1");
    wait_for("dependent task done", Duration::from_secs(60), || {
        obs.with(|seen| {
            seen.dones
                .iter()
                .any(|(_, d)| d.task == after.id && d.success)
                .then_some(())
        })
    })
    .await?;
    obs.with(|seen| {
        let done_at = seen
            .dones
            .iter()
            .find(|(_, d)| d.task == precise.id)
            .map(|(t, _)| *t);
        let committed_at = seen
            .commits
            .iter()
            .find(|(_, c)| c.assignments.iter().any(|a| a.task == after.id))
            .map(|(t, _)| *t);
        let (Some(d), Some(c)) = (done_at, committed_at) else {
            panic!("missing done or commit");
        };
        assert!(
            c >= d,
            "dependent task committed before its dependency completed"
        );
    });

    println!("--- e-stop: every robot stops within 100 ms");
    let far = task(Action::Navigate, "exit", Capability::Mobility, vec![]);
    let far2 = task(
        Action::Navigate,
        "charging-dock",
        Capability::Mobility,
        vec![],
    );
    announce(&s, &keys, &[far.clone(), far2.clone()]).await?;
    wait_for("a robot moving", Duration::from_secs(10), || {
        obs.with(|seen| {
            seen.world
                .as_ref()
                .filter(|w| w.robots.iter().any(|r| !r.twist.is_zero()))
                .map(|_| ())
        })
    })
    .await?;
    let t_stop = Instant::now();
    s.put(keys.key(&Key::EStop), encode(&EStop::new(true, "test"))?)
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    wait_for("all robots still", Duration::from_secs(2), || {
        obs.with(|seen| {
            seen.world
                .as_ref()
                .filter(|w| w.robots.iter().all(|r| r.twist.is_zero()))
                .map(|_| ())
        })
    })
    .await?;
    let stop_ms = t_stop.elapsed().as_secs_f64() * 1e3;
    println!("    all robots stopped {stop_ms:.0} ms after the e-stop");
    assert!(
        stop_ms < 100.0 + 20.0,
        "e-stop took {stop_ms} ms (world publishes every 20 ms)"
    );
    s.put(keys.key(&Key::EStop), encode(&EStop::new(false, "test"))?)
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    wait_for(
        "the far tasks done after release",
        Duration::from_secs(60),
        || {
            obs.with(|seen| {
                let ok = |t: &TaskId| seen.dones.iter().any(|(_, d)| &d.task == t && d.success);
                (ok(&far.id) && ok(&far2.id)).then_some(())
            })
        },
    )
    .await?;

    println!("--- a place behind a closed door is reported unassignable with a reason");
    let behind = task(Action::Navigate, "outside", Capability::Mobility, vec![]);
    announce(&s, &keys, std::slice::from_ref(&behind)).await?;
    let why = wait_for(
        "the task behind the door reported",
        Duration::from_secs(20),
        || {
            obs.with(|seen| {
                seen.commits.iter().find_map(|(_, c)| {
                    c.unassignable
                        .iter()
                        .find(|u| u.task == behind.id)
                        .map(|u| u.reason.clone())
                })
            })
        },
    )
    .await?;
    println!("    unassignable: {why}");
    assert!(why.contains("door"), "{why}");

    println!("--- the specialist dies: precision work is unassignable, the capability named");
    fleet.kill("specialist-1")?;
    wait_for(
        "the leader no longer sees the specialist",
        Duration::from_secs(5),
        || {
            obs.with(|seen| {
                seen.states
                    .get(&RobotId::new("leader-1".to_string()).ok()?)
                    .filter(|st| !st.live.iter().any(|id| id.as_str() == "specialist-1"))
                    .map(|_| ())
            })
        },
    )
    .await?;
    let precise = task(
        Action::Inspect,
        "inspection-bay",
        Capability::PrecisionManipulation,
        vec![],
    );
    announce(&s, &keys, std::slice::from_ref(&precise)).await?;
    let why = wait_for(
        "the precision task reported",
        Duration::from_secs(10),
        || {
            obs.with(|seen| {
                seen.commits.iter().find_map(|(_, c)| {
                    c.unassignable
                        .iter()
                        .find(|u| u.task == precise.id)
                        .map(|u| u.reason.clone())
                })
            })
        },
    )
    .await?;
    println!("    unassignable: {why}");
    assert_eq!(why, "no live agent has precision_manipulation");

    obs.assert_no_double_claims();
    Ok(())
}
