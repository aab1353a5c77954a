//! A fleet that lets no stranger in (issue 13): the real `flotilla router
//! --credentials` on a free loopback port, with the fleet's access-control
//! policy (`flotilla_protocol::acl`), and real Zenoh sessions that
//! authenticate as the fleet's identities.
//!
//! - A client without a password, or with a wrong one, is refused.
//! - An agent drives its own robot and no other; operators and the
//!   gateway drive none.
//! - Only the world publishes world state.
//! - Only the gateway and operators send missions and e-stops; only the
//!   gateway answers the mission intake.
//!
//! Every "cannot" is checked against a "can" sent in the same loop and seen
//! by an operator subscribed to the whole fleet, so a test that sees
//! nothing at all fails instead of passing.

use anyhow::{bail, ensure, Result};
use flotilla_net::{CommonArgs, Mode};
use flotilla_protocol::acl::{agent_user, identities, GATEWAY_USER, OPERATOR_USER, WORLD_USER};
use flotilla_protocol::ids::{FleetName, RobotId};
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_tests::{bin, data_dir, free_port, unique_fleet, workspace_root, Proc, FLEET};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Writes `credentials` and `<user>.password` for every identity.
fn write_secrets(dir: &Path, users: &[String]) -> Result<PathBuf> {
    let mut dict = String::new();
    for (i, u) in users.iter().enumerate() {
        let pw = format!("pw-{i}-{}", std::process::id());
        std::fs::write(dir.join(format!("{u}.password")), format!("{pw}\n"))?;
        dict.push_str(&format!("{u}:{pw}\n"));
    }
    let cred = dir.join("credentials");
    std::fs::write(&cred, dict)?;
    Ok(cred)
}

/// Opens a client-mode session (it fails when the router refuses it).
async fn client(
    endpoint: &str,
    fleet: &str,
    user: Option<(&str, &Path)>,
) -> Result<zenoh::Session> {
    let args = CommonArgs {
        fleet: fleet.to_string(),
        connect: vec![endpoint.to_string()],
        mode: Mode::Client,
        zenoh_user: user.map(|(u, _)| u.to_string()),
        zenoh_password_file: user.map(|(_, p)| p.to_path_buf()),
        ..CommonArgs::default()
    };
    let mut config = args.zenoh_config()?;
    config
        .insert_json5("connect/timeout_ms", "3000")
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    zenoh::open(config)
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_router_refuses_strangers_and_enforces_who_may_say_what() -> Result<()> {
    let _alone = flotilla_tests::alone().await;
    let fleet = unique_fleet("acl");
    let keys = FleetKeys::new(FleetName::new(fleet.clone())?);
    let agents: Vec<RobotId> = FLEET
        .iter()
        .map(|(id, _)| RobotId::new(*id))
        .collect::<Result<_, _>>()?;
    let dir = data_dir("acl")?;
    let cred = write_secrets(&dir, &identities(&agents))?;
    let pw = |u: &str| dir.join(format!("{u}.password"));
    let port = free_port()?;
    let ep = format!("tcp/127.0.0.1:{port}");
    let fleet_file = workspace_root().join("agent/fleet.json");
    let _router = Proc::spawn(
        "router",
        &bin("flotilla")?,
        &[
            "router".into(),
            "--listen".into(),
            ep.clone(),
            "--credentials".into(),
            cred.display().to_string(),
            "--fleet".into(),
            fleet.clone(),
            "--fleet-file".into(),
            fleet_file.display().to_string(),
        ],
    )?;
    let deadline = Instant::now() + Duration::from_secs(20);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        ensure!(
            Instant::now() < deadline,
            "the router did not listen in 20 s"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }

    println!("--- strangers are refused");
    let t = Instant::now();
    match client(&ep, &fleet, None).await {
        Ok(_) => bail!("a client without a password was let in"),
        Err(e) => println!("    no password: refused after {:?} ({e})", t.elapsed()),
    }
    let wrong = dir.join("wrong.password");
    std::fs::write(&wrong, "not-the-password\n")?;
    match client(&ep, &fleet, Some((OPERATOR_USER, &wrong))).await {
        Ok(_) => bail!("a client with a wrong password was let in"),
        Err(e) => println!("    wrong password: refused ({e})"),
    }

    // Client sessions, as in the compose fleet (a zenoh >= 1.9 router does
    // not relay between peers). The observer is a session of its own: a
    // session hears its own puts locally, past the router.
    let as_ = |u: &str| (u.to_string(), pw(u));
    let open = |(u, p): (String, PathBuf)| {
        let (ep, fleet) = (ep.clone(), fleet.clone());
        async move { client(&ep, &fleet, Some((&u, &p))).await }
    };
    let world = open(as_(WORLD_USER)).await?;
    let gateway = open(as_(GATEWAY_USER)).await?;
    let operator = open(as_(OPERATOR_USER)).await?;
    let observer = open(as_(OPERATOR_USER)).await?;
    let w1_user = agent_user(&agents[2]);
    let w1 = open(as_(&w1_user)).await?;
    assert_eq!(agents[2].as_str(), "worker-1");

    // The operator hears every key of the fleet.
    let heard: Arc<Mutex<BTreeSet<String>>> = Arc::default();
    let h = heard.clone();
    let _sub = observer
        .declare_subscriber(format!("{}/**", keys.prefix()))
        .callback(move |s| {
            if let Ok(mut h) = h.lock() {
                h.insert(s.key_expr().to_string());
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let seen = |k: &str| heard.lock().map(|h| h.contains(k)).unwrap_or(false);

    let cmd = |id: &str| {
        keys.key(&Key::RobotCmd(
            RobotId::new(id).unwrap_or_else(|_| unreachable!()),
        ))
    };
    let state = keys.key(&Key::WorldState);
    let estop = keys.key(&Key::EStop);
    let release = keys.key(&Key::SafetyRelease(agents[3].clone()));
    // (session, key, allowed?) — sent together until every allowed one is
    // heard, then the denied ones must still be unheard.
    let sends: Vec<(&zenoh::Session, &str, String, bool)> = vec![
        (&w1, "worker-1 drives worker-1", cmd("worker-1"), true),
        (&w1, "worker-1 drives worker-2", cmd("worker-2"), false),
        (
            &operator,
            "the operator drives worker-3",
            cmd("worker-3"),
            false,
        ),
        (
            &gateway,
            "the gateway drives worker-4",
            cmd("worker-4"),
            false,
        ),
        (&world, "the world publishes its state", state.clone(), true),
        (
            &operator,
            "the operator sends an e-stop",
            estop.clone(),
            true,
        ),
        (&w1, "worker-1 releases worker-2", release.clone(), false),
    ];
    // World state forged by an agent: a key only the world may publish.
    let events = keys.key(&Key::WorldEvents);
    let deadline = Instant::now() + Duration::from_secs(15);
    loop {
        for (s, _, k, _) in &sends {
            s.put(k.as_str(), "x")
                .await
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        w1.put(events.as_str(), "forged")
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        tokio::time::sleep(Duration::from_millis(100)).await;
        if sends.iter().filter(|s| s.3).all(|(_, _, k, _)| seen(k)) || Instant::now() >= deadline {
            break;
        }
    }
    // The denied ones had the whole run (and a last grace period) to arrive.
    tokio::time::sleep(Duration::from_millis(500)).await;
    for (_, what, k, allowed) in &sends {
        println!(
            "    {what}: {}",
            if seen(k) { "delivered" } else { "denied" }
        );
        assert_eq!(seen(k), *allowed, "{what} ({k})");
    }
    assert!(!seen(&events), "an agent forged world events");

    println!("--- only the gateway answers the mission intake; agents cannot send missions");
    let mission = keys.key(&Key::Mission);
    let _intake = gateway
        .declare_queryable(mission.as_str())
        .callback(|q| {
            let key = q.key_expr().clone();
            tokio::spawn(async move {
                let _ = q.reply(key, "accepted").await;
            });
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let ask = |s: &zenoh::Session| {
        let s = s.clone();
        let m = mission.clone();
        async move {
            let replies = s
                .get(m.as_str())
                .payload("Go to the kitchen")
                .timeout(Duration::from_secs(1))
                .await
                .ok()?;
            replies.recv_async().await.ok().map(|r| r.result().is_ok())
        }
    };
    // The queryable's declaration takes a moment to reach the router.
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut answered = None;
    while answered.is_none() && Instant::now() < deadline {
        answered = ask(&operator).await;
    }
    ensure!(
        answered == Some(true),
        "the operator's mission got no answer"
    );
    println!("    the operator's mission: answered");
    for (who, s) in [("worker-1", &w1), ("the world", &world)] {
        let r = ask(s).await;
        println!(
            "    {who}'s mission: {}",
            if r.is_some() { "answered" } else { "denied" }
        );
        ensure!(r.is_none(), "{who} sent a mission and got an answer");
    }
    // Nobody but the gateway may answer for missions.
    let _fake = operator
        .declare_queryable(keys.key(&Key::MissionList).as_str())
        .callback(|q| {
            let key = q.key_expr().clone();
            tokio::spawn(async move {
                let _ = q.reply(key, "fake").await;
            });
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let replies = w1
        .get(keys.key(&Key::MissionList).as_str())
        .timeout(Duration::from_secs(1))
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    ensure!(
        replies.recv_async().await.is_err(),
        "an operator answered on the gateway's mission list"
    );
    println!("    an operator posing as the gateway: denied");
    Ok(())
}
