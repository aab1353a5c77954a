//! Network partitions with real processes: every agent pair talks through
//! its own relay, so a test can cut any set of agents off the rest (the
//! links go silent, as with a pulled cable; each robot still hears
//! sim-world).
//!
//! - The executing agent cut off alone stops its robot within 500 ms, the
//!   rest re-commit its task to another agent, and when the link heals the
//!   cut-off agent does not resume the task (fenced) — never two executors.
//! - A 4.5 | 5.0 weight split: only the heavier side commits; the lighter
//!   reports no quorum; after healing the whole fleet commits again.

use flotilla_protocol::alloc::{Action, AgentStatus, Capability};
use flotilla_protocol::ids::{FleetName, TaskId};
use flotilla_protocol::keys::FleetKeys;
use flotilla_tests::observer::{Observer, Seen};
use flotilla_tests::{announce, task, unique_fleet, wait_all_quorum, wait_for, Mesh};
use std::time::{Duration, Instant};

fn twist_zero(seen: &Seen, id: &str) -> Option<bool> {
    let w = seen.world.as_ref()?;
    let r = w.robots.iter().find(|r| r.id.as_str() == id)?;
    Some(r.twist.is_zero())
}

fn commits_of(seen: &Seen, t: TaskId) -> Vec<(String, String)> {
    seen.commits
        .iter()
        .filter_map(|(_, c)| {
            c.assignments
                .iter()
                .find(|a| a.task == t)
                .map(|a| (a.agent.to_string(), c.ballot.proposer.to_string()))
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cut_off_agent_stops_and_only_a_majority_commits() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let name = unique_fleet("partition");
    let mesh = Mesh::start("tiny.json", &name).await?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let s = &mesh.session;
    let obs = Observer::new(s, &keys).await?;
    wait_all_quorum(&obs).await?;

    println!("--- a far manipulation task; cut its executor off while it drives");
    let t = task(
        Action::Navigate,
        "exit",
        Capability::ObjectManipulation,
        vec![],
    );
    announce(s, &keys, std::slice::from_ref(&t)).await?;
    let (x, _) = wait_for("the task committed", Duration::from_secs(10), || {
        obs.with(|seen| commits_of(seen, t.id).into_iter().next())
    })
    .await?;
    wait_for("its executor driving", Duration::from_secs(10), || {
        obs.with(|seen| {
            let claims = seen.states.values().any(|st| {
                st.id.as_str() == x
                    && st.current_task == Some(t.id)
                    && st.status == AgentStatus::Executing
            });
            (claims && twist_zero(seen, &x) == Some(false)).then_some(())
        })
    })
    .await?;
    let cut_at = Instant::now();
    mesh.cut(&[x.as_str()]);
    wait_for("the cut-off robot still", Duration::from_secs(3), || {
        obs.with(|seen| twist_zero(seen, &x).filter(|z| *z).map(|_| ()))
    })
    .await?;
    let stop_ms = cut_at.elapsed().as_secs_f64() * 1e3;
    println!("    {x} cut off; its robot stopped {stop_ms:.0} ms after the cut");
    assert!(stop_ms < 500.0, "stopped {stop_ms:.0} ms after the cut");
    wait_for(
        "the cut-off agent says no quorum",
        Duration::from_secs(2),
        || {
            obs.with(|seen| {
                seen.states
                    .values()
                    .find(|st| st.id.as_str() == x)
                    .filter(|st| st.status == AgentStatus::NoQuorum && !st.quorum)
                    .map(|_| ())
            })
        },
    )
    .await?;

    let (y, proposer) = wait_for(
        "the task re-committed by the rest",
        Duration::from_secs(15),
        || obs.with(|seen| commits_of(seen, t.id).into_iter().nth(1)),
    )
    .await?;
    println!(
        "    re-committed to {y} (proposer {proposer}) {:?} after the cut",
        cut_at.elapsed()
    );
    assert_ne!(y, x);
    assert_ne!(proposer, x);
    obs.with(|seen| {
        assert_eq!(twist_zero(seen, &x), Some(true), "{x} moved while cut off");
    });

    mesh.heal();
    wait_for(
        "the healed agent sees a quorum",
        Duration::from_secs(30),
        || obs.with(|seen| seen.quorum(&x).then_some(())),
    )
    .await?;
    println!("    {x} sees a quorum again after {:?}", cut_at.elapsed());
    let mut resumed = false;
    wait_for(
        "the task done by its new executor",
        Duration::from_secs(60),
        || {
            obs.with(|seen| {
                resumed |= seen
                    .states
                    .values()
                    .any(|st| st.id.as_str() == x && st.current_task == Some(t.id));
                seen.done_by(t.id, &y).then_some(())
            })
        },
    )
    .await?;
    assert!(!resumed, "{x} resumed the task it lost");
    obs.assert_no_double_claims();

    println!("--- split 4.5 | 5.0: only the heavier side commits");
    let light = ["leader-1", "coordinator-1", "worker-1"];
    mesh.cut(&light);
    wait_for(
        "the light side reports no quorum",
        Duration::from_secs(5),
        || {
            obs.with(|seen| {
                light
                    .iter()
                    .all(|id| {
                        seen.states
                            .values()
                            .any(|st| st.id.as_str() == *id && st.status == AgentStatus::NoQuorum)
                    })
                    .then_some(())
            })
        },
    )
    .await?;
    // The heavy side must have dropped the light side from its live set
    // (lease) before it can propose: wait until its proposer is its own.
    wait_for(
        "the heavy side elects its proposer",
        Duration::from_secs(5),
        || {
            obs.with(|seen| {
                seen.states
                    .values()
                    .filter(|st| !light.contains(&st.id.as_str()))
                    .all(|st| {
                        st.quorum
                            && st
                                .proposer
                                .as_ref()
                                .is_some_and(|p| p.as_str() == "worker-2")
                    })
                    .then_some(())
            })
        },
    )
    .await?;
    let t2 = task(Action::Navigate, "kitchen", Capability::Mobility, vec![]);
    announce(s, &keys, std::slice::from_ref(&t2)).await?;
    let (agent, proposer) = wait_for("the heavy side commits", Duration::from_secs(10), || {
        obs.with(|seen| commits_of(seen, t2.id).into_iter().next())
    })
    .await?;
    println!("    committed to {agent} by {proposer}");
    assert!(
        !light.contains(&agent.as_str()),
        "{agent} is on the light side"
    );
    assert!(!light.contains(&proposer.as_str()));
    // Give the light side a fair chance to commit too (it must not).
    let none = wait_for(
        "a second commit of the task",
        Duration::from_secs(2),
        || obs.with(|seen| commits_of(seen, t2.id).into_iter().nth(1)),
    )
    .await;
    assert!(none.is_err(), "two commits during the split: {none:?}");

    mesh.heal();
    wait_all_quorum(&obs).await?;
    let t3 = task(Action::Navigate, "table", Capability::Mobility, vec![]);
    announce(s, &keys, std::slice::from_ref(&t3)).await?;
    let (_, proposer) = wait_for("the healed fleet commits", Duration::from_secs(10), || {
        obs.with(|seen| commits_of(seen, t3.id).into_iter().next())
    })
    .await?;
    println!("    healed fleet committed under {proposer}");
    assert_eq!(proposer, "leader-1");
    obs.assert_no_double_claims();
    Ok(())
}
