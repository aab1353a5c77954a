//! Guards the simulation's one promise: the same seed gives the same run,
//! bit for bit — network jitter, loss and duplication, faults and
//! missions included — and a different seed gives a different one.

use crate::common;

use common::{config, rough, NAV_MISSIONS};
use fleet_sim::fault::parse_schedule;
use fleet_sim::{FleetSim, Report};
use std::time::Duration;

const FAULTS: &str = "4s kill worker-1; 7s restart worker-1; 9s freeze leader-1 1200ms; \
                      11s isolate worker-2; 13s rejoin worker-2; 15s cut worker-3 worker-4; \
                      16500ms heal worker-3 worker-4";

fn run(seed: u64) -> Report {
    let mut cfg = config(seed, None);
    cfg.link = rough();
    let mut sim = FleetSim::new(cfg).expect("the simulation starts");
    sim.schedule(parse_schedule(FAULTS).expect("the schedule parses"))
        .expect("the schedule names fleet agents");
    for (k, m) in NAV_MISSIONS.iter().enumerate() {
        sim.mission_at(Duration::from_secs(1 + k as u64), m);
    }
    sim.run_until(Duration::from_secs(40));
    sim.report()
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_another() {
    let a = run(11);
    let b = run(11);
    println!("{}", a.summary());
    assert!(
        a.net.lost > 0 && a.net.duplicated > 0 && a.net.cut > 0,
        "{:?}",
        a.net
    );
    assert_eq!(a.digest, b.digest, "same seed, different runs");
    let ja = serde_json::to_string(&a).expect("report encodes");
    let jb = serde_json::to_string(&b).expect("report encodes");
    assert_eq!(ja, jb, "same seed, different reports");
    let c = run(12);
    assert_ne!(a.digest, c.digest, "another seed gave the same run");
}
