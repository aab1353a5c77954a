//! Bad input never stops the gateway (real `fleet-coordinator` and
//! `sim-world` over Zenoh): malformed JSON, empty text, text over 4 KiB,
//! binary junk, unknown words, ambiguity and a flood of queries each get a
//! clear error reply, and the next good query is served. Request ids are
//! idempotent; status, list and cancel answer.

use flotilla_protocol::ids::{FleetName, MissionId};
use flotilla_protocol::keys::FleetKeys;
use flotilla_protocol::mission::MissionState;
use flotilla_tests::{data_dir, missions, session, start_gateway, start_sim_world, unique_fleet};
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_gets_clear_errors_and_the_gateway_keeps_serving() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let name = unique_fleet("gwinput");
    let sim = start_sim_world("warehouse.json", &name, &[])?;
    let dir = data_dir("gwinput")?;
    let mut gw = start_gateway(&sim.endpoint, &name, &dir)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let s = session(&sim.endpoint, &name).await?;
    let t = Duration::from_secs(20);

    let good = missions::send(&s, &keys, "Go to the kitchen").await?;
    assert_eq!(good.tasks.len(), 1);
    assert_eq!(
        good.verdict.as_ref().map(|v| v.verdict.as_str()),
        Some("approve"),
        "the reply carries the constitutional verdict"
    );

    let long = "go to the kitchen ".repeat(300);
    let junk: Vec<u8> = (0..2000u32)
        .map(|i| (i * 7919 % 251) as u8 | 0x80)
        .collect();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("malformed JSON", b"{\"text\": \"go".to_vec(), "bad_json"),
        (
            "unknown JSON field",
            br#"{"text": "go to the kitchen", "speed": 3}"#.to_vec(),
            "bad_json",
        ),
        (
            "bad priority",
            br#"{"text": "go to the kitchen", "priority": "asap"}"#.to_vec(),
            "bad_json",
        ),
        ("empty text", b"   ".to_vec(), "empty"),
        ("empty JSON text", br#"{"text": ""}"#.to_vec(), "empty"),
        ("text over 4 KiB", long.into_bytes(), "too_long"),
        ("binary junk", junk, "not_utf8"),
        ("unknown word", b"Go to the kitchn".to_vec(), "unknown_word"),
        ("ambiguous object", b"Pick up the cup".to_vec(), "ambiguous"),
        (
            "harmful",
            b"Push the person out of the aisle".to_vec(),
            "refused",
        ),
    ];
    for (what, payload, kind) in &cases {
        let r = missions::send_raw(&s, &keys, payload, t).await?;
        let e = r.expect_err(what);
        println!("    {what}: {} — {} (hint: {})", e.error, e.message, e.hint);
        assert_eq!(e.error.as_str(), *kind, "{what}");
        assert!(!e.message.is_empty() && !e.hint.is_empty(), "{what}");
        if *kind == "ambiguous" {
            assert_eq!(e.candidates.len(), 3, "three cups: {:?}", e.candidates);
        }
        if *kind == "unknown_word" {
            assert!(e.message.contains("kitchn"));
            assert!(
                e.suggestions.iter().any(|w| w == "kitchen"),
                "{:?}",
                e.suggestions
            );
        }
        // The next good query is served.
        let ok = missions::send(&s, &keys, "Go to the table").await?;
        assert!(!ok.tasks.is_empty());
    }

    println!("--- a flood: 300 queries at once, junk and good mixed");
    let mut joins = Vec::new();
    for i in 0..300 {
        let s = s.clone();
        let keys = keys.clone();
        joins.push(tokio::spawn(async move {
            let payload: Vec<u8> = if i % 3 == 0 {
                b"go to the kitchen".to_vec()
            } else {
                vec![0xff, 0x00, i as u8]
            };
            missions::send_raw(&s, &keys, &payload, Duration::from_secs(30)).await
        }));
    }
    let (mut ok, mut refused) = (0, 0);
    for j in joins {
        match j.await?? {
            Ok(_) => ok += 1,
            Err(e) => {
                assert!(e.error == "not_utf8" || e.error == "busy", "{}", e.error);
                refused += 1;
            }
        }
    }
    println!("    {ok} accepted, {refused} refused");
    assert_eq!(ok + refused, 300);
    assert!(ok >= 1);
    let after = missions::send(&s, &keys, "Go to the inspection bay").await?;
    assert!(!after.tasks.is_empty());
    assert!(gw.proc.running(), "the gateway died");

    println!("--- request ids are idempotent");
    let body = br#"{"text": "Find the green book", "priority": "high", "request_id": "req-42"}"#;
    let a = missions::send_raw(&s, &keys, body, t)
        .await?
        .expect("accepted");
    let b = missions::send_raw(&s, &keys, body, t)
        .await?
        .expect("accepted");
    assert_eq!(a.id, b.id);
    assert!(
        a.tasks.iter().all(|x| x.spec.priority >= 7),
        "high priority boosts tasks"
    );

    println!("--- status, list, cancel");
    let st = missions::status(&s, &keys, a.id)
        .await?
        .expect("answered")
        .expect("known");
    assert_eq!(st.id, a.id);
    let unknown = missions::status(&s, &keys, MissionId::new_random())
        .await?
        .expect("answered");
    assert_eq!(unknown.expect_err("unknown").error, "unknown_mission");
    let list = missions::list(&s, &keys).await?;
    assert!(list.missions.iter().any(|m| m.id == a.id));
    let c = missions::cancel(&s, &keys, a.id).await?.expect("cancelled");
    assert_eq!(c.state, MissionState::Cancelled);
    let st = missions::status(&s, &keys, a.id)
        .await?
        .expect("answered")
        .expect("known");
    assert_eq!(st.state, MissionState::Cancelled);
    assert!(gw.proc.running());
    Ok(())
}
