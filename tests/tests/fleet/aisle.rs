//! Two robots through one aisle in opposite directions, over real Zenoh
//! with real processes (sim-world, the eight agents, `fleet-coordinator`):
//! the fixture `tests/fixtures/one-aisle.json` joins two halls by a single
//! aisle one robot wide, with a cup at each mouth. "Bring the red cup to
//! the east station" and "bring the blue cup to the west station", sent
//! together, send a robot each way; both missions complete, and the
//! world's own record says so: each cup lies at its station, each was
//! carried through the aisle by the robot that grasped it, and nothing
//! touched anything.

use flotilla_protocol::decode;
use flotilla_protocol::ids::FleetName;
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::world::{WorldMetrics, WorldState};
use flotilla_tests::observer::Observer;
use flotilla_tests::{
    data_dir, missions, query, session, start_gateway, unique_fleet, wait_all_quorum, wait_for,
    workspace_root, Fleet,
};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The aisle's ends (x, m): the only way between the halls.
const AISLE_WEST: f32 = 8.0;
const AISLE_EAST: f32 = 16.0;

/// For each cup, the carriers seen and the least and greatest x each was
/// seen at while holding it.
type Carried = BTreeMap<String, BTreeMap<String, (f32, f32)>>;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_robots_cross_one_aisle_in_opposite_directions() -> anyhow::Result<()> {
    let _alone = flotilla_tests::alone().await;
    let name = unique_fleet("aisle");
    let file = workspace_root().join("tests/fixtures/one-aisle.json");
    let fleet = Fleet::start(&file.display().to_string(), &name)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let dir = data_dir("aisle")?;
    let _gw = start_gateway(&fleet.sim.endpoint, &name, &dir)?;
    let s = session(&fleet.sim.endpoint, &name).await?;
    let obs = Observer::new(&s, &keys).await?;
    wait_all_quorum(&obs).await?;

    let latest: Arc<Mutex<Option<WorldState>>> = Arc::default();
    let carried: Arc<Mutex<Carried>> = Arc::default();
    let (l, c) = (latest.clone(), carried.clone());
    let _states = s
        .declare_subscriber(keys.key(&Key::WorldState))
        .callback(move |sample| {
            let Ok(st) = decode::<WorldState>(&sample.payload().to_bytes()) else {
                return;
            };
            if let Ok(mut c) = c.lock() {
                for o in &st.objects {
                    let Some(by) = &o.held_by else { continue };
                    let Some(r) = st.robot(by) else { continue };
                    let e = c
                        .entry(o.id.to_string())
                        .or_default()
                        .entry(by.to_string())
                        .or_insert((r.pose.x, r.pose.x));
                    e.0 = e.0.min(r.pose.x);
                    e.1 = e.1.max(r.pose.x);
                }
            }
            if let Ok(mut l) = l.lock() {
                *l = Some(st);
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;

    let t0 = Instant::now();
    let texts = [
        "Bring the red cup to the east station",
        "Bring the blue cup to the west station",
    ];
    let mut sent = Vec::new();
    for text in texts {
        let v = missions::send(&s, &keys, text).await?;
        println!("--- {text:?} → mission {} ({})", v.id, v.state);
        sent.push(v);
    }
    for v in &sent {
        missions::expect_completed(&s, &keys, v.id, t0, Duration::from_secs(300)).await?;
    }

    println!("--- the world's record");
    let world = wait_for("a world state", Duration::from_secs(5), || {
        latest.lock().ok().and_then(|l| l.clone())
    })
    .await?;
    let carried = carried.lock().map(|c| c.clone()).unwrap_or_default();
    println!("    carried (robot: least x, greatest x): {carried:?}");
    let sc = sim_world::scenario_file::load(&file)?;
    let mut carriers = Vec::new();
    for (cup, station) in [("cup-red", "east-station"), ("cup-blue", "west-station")] {
        let o = world
            .objects
            .iter()
            .find(|o| o.id.as_str() == cup)
            .expect("the cup is in the world");
        let at = sc
            .locations
            .iter()
            .find(|l| l.name.as_str() == station)
            .map(|l| l.pose)
            .expect("the station is in the fixture");
        let d = (o.position.x - at[0]).hypot(o.position.y - at[1]);
        println!(
            "    {cup} at ({:.2}, {:.2}), {d:.2} m from {station}, held by {:?}",
            o.position.x, o.position.y, o.held_by
        );
        assert!(o.held_by.is_none(), "{cup} is still held");
        assert!(d < 1.2, "{cup} is {d:.2} m from {station}");
        // Carried all the way through the aisle by one robot.
        let through = carried.get(cup).and_then(|by| {
            by.iter()
                .find(|(_, &(lo, hi))| lo < AISLE_WEST && hi > AISLE_EAST)
                .map(|(robot, _)| robot.clone())
        });
        let Some(robot) = through else {
            panic!("{cup} was not carried through the aisle: {carried:?}");
        };
        carriers.push(robot);
    }
    assert_ne!(carriers[0], carriers[1], "one robot carried both cups");
    let m: WorldMetrics =
        decode(&query(&s, &keys.key(&Key::WorldMetrics), Duration::from_secs(5)).await?)?;
    println!(
        "    collisions: human {}, robot {}, static {}",
        m.collisions.robot_human, m.collisions.robot_robot, m.collisions.robot_static
    );
    assert_eq!(
        (
            m.collisions.robot_human,
            m.collisions.robot_robot,
            m.collisions.robot_static
        ),
        (0, 0, 0),
        "something was touched"
    );
    Ok(())
}
