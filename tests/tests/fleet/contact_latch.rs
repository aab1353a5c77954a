//! A contact over the force limit latches a protective stop that only an
//! explicit release lifts. A person in the tiny world walks a loop through
//! worker-1's parking spot; the real sim-world reports the contact with its
//! force (ISO/TS 15066 transient model), the real agent latches, reports
//! itself stopped (`e_stopped`) and audits `contact_latch`. It stays so
//! after the person has walked away (no automatic restart), and a
//! `safety/release/worker-1` message from an operator lifts it.

use flotilla_protocol::alloc::{AgentState, AgentStatus};
use flotilla_protocol::ids::{FleetName, RobotId};
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::safety::{GateVerdict, SafetyAudit, SafetyRelease};
use flotilla_protocol::world::WorldState;
use flotilla_protocol::{decode, encode, PROTOCOL_VERSION};
use flotilla_tests::{session, start_sim_world, unique_fleet, wait_for, workspace_root, Fleet};
use std::sync::{Arc, Mutex};
use std::time::Duration;

#[derive(Default)]
struct Seen {
    states: Vec<AgentStatus>,
    audits: Vec<SafetyAudit>,
    /// Distance from worker-1 to the person (centre to centre, m).
    person_gap: Option<f32>,
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_contact_latches_until_an_explicit_release() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    // The tiny world, the person's loop passing through worker-1's spot
    // (3.9, 1.2) about 14 s after the start, so the agent is up by then.
    let text = std::fs::read_to_string(workspace_root().join("sim-world/scenarios/tiny.json"))?;
    let mut sc: serde_json::Value = serde_json::from_str(&text)?;
    sc["humans"][0]["waypoints"] =
        serde_json::json!([[7.0, 6.0], [2.0, 6.0], [2.0, 1.2], [7.0, 1.2]]);
    // An inattentive person: an attentive one stops for the parked robot.
    sc["humans"][0]["attentive"] = serde_json::json!(false);
    let dir = std::env::temp_dir().join(format!("flotilla-latch-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let file = dir.join("tiny-walk-through.json");
    std::fs::write(&file, serde_json::to_vec_pretty(&sc)?)?;

    let name = unique_fleet("latch");
    let sim = start_sim_world(&file.display().to_string(), &name, &[])?;
    let fleet = Fleet::start_some(sim, ["worker-1"])?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let me = RobotId::new("worker-1")?;
    let s = session(&fleet.sim.endpoint, &name).await?;
    let seen: Arc<Mutex<Seen>> = Arc::default();
    let lock = |m: &Arc<Mutex<Seen>>| m.lock().unwrap_or_else(|e| e.into_inner()).person_gap;
    let g = seen.clone();
    let _st = s
        .declare_subscriber(keys.key(&Key::AgentState(me.clone())))
        .callback(move |x| {
            if let Ok(st) = decode::<AgentState>(&x.payload().to_bytes()) {
                g.lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .states
                    .push(st.status);
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let g = seen.clone();
    let _au = s
        .declare_subscriber(keys.key(&Key::SafetyAudit(me.clone())))
        .callback(move |x| {
            if let Ok(a) = decode::<SafetyAudit>(&x.payload().to_bytes()) {
                g.lock().unwrap_or_else(|e| e.into_inner()).audits.push(a);
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let g = seen.clone();
    let id = me.clone();
    let _w = s
        .declare_subscriber(keys.key(&Key::WorldState))
        .callback(move |x| {
            if let Ok(w) = decode::<WorldState>(&x.payload().to_bytes()) {
                let mut g = g.lock().unwrap_or_else(|e| e.into_inner());
                if let (Some(r), Some(h)) = (w.robot(&id), w.humans.first()) {
                    g.person_gap = Some(r.pose.distance(&h.pose));
                }
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;

    // The agent is up and not latched before the person arrives.
    wait_for("worker-1's state", Duration::from_secs(20), || {
        let g = seen.lock().unwrap_or_else(|e| e.into_inner());
        (!g.states.is_empty()).then_some(())
    })
    .await?;
    assert!(
        seen.lock()
            .unwrap_or_else(|e| e.into_inner())
            .audits
            .iter()
            .all(|a| a.rule != "contact_latch"),
        "latched before any contact"
    );

    // The person walks into the parked robot: latched, stopped, audited.
    let latch = wait_for("a contact_latch audit", Duration::from_secs(45), || {
        let g = seen.lock().unwrap_or_else(|e| e.into_inner());
        g.audits
            .iter()
            .find(|a| a.rule == "contact_latch" && a.verdict == GateVerdict::Refuse)
            .cloned()
    })
    .await?;
    assert!(latch.reason.contains("N over the 50 N limit"), "{latch:?}");
    wait_for(
        "worker-1 reporting e_stopped",
        Duration::from_secs(2),
        || {
            let g = seen.lock().unwrap_or_else(|e| e.into_inner());
            (g.states.last() == Some(&AgentStatus::EStopped)).then_some(())
        },
    )
    .await?;

    // No automatic restart: the person walks on, more than 2 m away, and
    // the robot still reports itself stopped for 25 more states.
    wait_for("the person 2 m away", Duration::from_secs(20), || {
        lock(&seen).filter(|d| *d > 2.0)
    })
    .await?;
    let from = seen.lock().unwrap_or_else(|e| e.into_inner()).states.len();
    wait_for("25 more states", Duration::from_secs(10), || {
        let g = seen.lock().unwrap_or_else(|e| e.into_inner());
        (g.states.len() >= from + 25).then_some(())
    })
    .await?;
    {
        let g = seen.lock().unwrap_or_else(|e| e.into_inner());
        assert!(
            g.states[from..].iter().all(|s| *s == AgentStatus::EStopped),
            "the latch let go by itself: {:?}",
            &g.states[from..]
        );
    }

    // A release with no name is refused at the protocol (not sent); one
    // naming another robot is ignored; a proper one lifts the latch.
    let other = SafetyRelease {
        v: PROTOCOL_VERSION,
        robot: RobotId::new("worker-2")?,
        by: "test".into(),
        reason: "wrong robot".into(),
    };
    assert!(encode(&SafetyRelease {
        by: " ".into(),
        ..other.clone()
    })
    .is_err());
    s.put(keys.key(&Key::SafetyRelease(me.clone())), encode(&other)?)
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let release = SafetyRelease {
        robot: me.clone(),
        reason: "area checked".into(),
        ..other
    };
    s.put(keys.key(&Key::SafetyRelease(me.clone())), encode(&release)?)
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let rel = wait_for("a release audit", Duration::from_secs(5), || {
        let g = seen.lock().unwrap_or_else(|e| e.into_inner());
        g.audits
            .iter()
            .find(|a| a.verdict == GateVerdict::Release)
            .cloned()
    })
    .await?;
    // The first release audit is the proper one's: the one naming
    // worker-2 was ignored.
    assert!(
        rel.reason.contains("released by test: area checked"),
        "{rel:?}"
    );
    wait_for("worker-1 no longer stopped", Duration::from_secs(3), || {
        let g = seen.lock().unwrap_or_else(|e| e.into_inner());
        (g.states.last().is_some_and(|s| *s != AgentStatus::EStopped)).then_some(())
    })
    .await?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
