//! `mission-stream`: the mission soak over real Zenoh with real processes.
//! Starts sim-world (the warehouse by default, its people walking), the
//! eight agents and `fleet-coordinator` on loopback, as the README's
//! `flotilla up` does, then keeps `--concurrent` missions open for
//! `--minutes` of wall-clock time: the seeded random stream of
//! `fleet-sim --soak-minutes` (`fleet_sim::soak::random_mission`, every
//! verb, every object, every location), or with `--matrix` one "pick up O
//! and place it at the L" for every graspable object O and every location
//! L of the scenario, until all are done. Missions still open
//! `--drain-minutes` later count as stuck.
//!
//! Outcomes come from the gateway (completed, failed, refused up front) and
//! are checked against the world's own record: a completed pick-up-and-place
//! must leave its object, not held, within 1.2 m of its destination (the
//! fleet simulation's `PLACE_M`) when the completion is seen; the world's
//! collision counts are read at the end.
//!
//! Prints a progress line per finished mission on stderr, then a table and
//! `figure:` lines. Needs the release binaries (`cargo build --release
//! --workspace`).

use anyhow::{Context, Result};
use clap::Parser;
use fleet_sim::rng::SplitMix64;
use flotilla_protocol::decode;
use flotilla_protocol::ids::{FleetName, MissionId};
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::mission::MissionState;
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::{WorldMetrics, WorldState};
use flotilla_tests::observer::Observer;
use flotilla_tests::{
    data_dir, missions, query, scenario, session, start_gateway, unique_fleet, wait_all_quorum,
    Fleet,
};
use std::collections::{BTreeMap, VecDeque};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A placed object this close to its destination counts as placed there
/// (m): `fleet_sim::check::PLACE_M`.
const PLACE_M: f32 = fleet_sim::check::PLACE_M;

/// Run a stream of missions through the real fleet over Zenoh.
#[derive(Debug, Parser)]
#[command(about)]
struct Cli {
    /// Scenario file (a shipped name or a path).
    #[arg(long, default_value = "warehouse.json")]
    scenario: String,
    /// Wall-clock minutes of sending (random stream).
    #[arg(long, default_value_t = 30.0)]
    minutes: f64,
    /// Minutes after the last send for open missions to finish.
    #[arg(long, default_value_t = 5.0)]
    drain_minutes: f64,
    /// Missions open at once.
    #[arg(long, default_value_t = 3)]
    concurrent: usize,
    /// Seed of the random stream.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Every graspable object to every location, once each, instead of
    /// the random stream (`--minutes` is then ignored).
    #[arg(long)]
    matrix: bool,
}

/// How a mission ended.
#[derive(Debug, Clone, PartialEq)]
enum End {
    Completed,
    /// Completed by the gateway, but the world disagrees.
    NotBorneOut(String),
    Failed(String),
    Refused(String),
    Cancelled,
    Stuck(String),
}

/// Checks a completed mission against the world: a pick-up-and-place's
/// object lies, not held, within [`PLACE_M`] of its destination.
fn borne_out(text: &str, world: &WorldState, sc: &Scenario) -> Result<(), String> {
    let Some(rest) = text.strip_prefix("Pick up ") else {
        return Ok(());
    };
    let Some((obj, loc)) = rest.split_once(" and place it at the ") else {
        return Ok(());
    };
    let o = world
        .objects
        .iter()
        .find(|o| o.id.as_str() == obj)
        .ok_or(format!("{obj} is not in the world"))?;
    let l = sc
        .locations
        .iter()
        .find(|l| l.name.as_str() == loc)
        .ok_or(format!("{loc} is not in the scenario"))?;
    if let Some(by) = &o.held_by {
        return Err(format!("{obj} is still held by {by}"));
    }
    let d = (o.position.x - l.pose[0]).hypot(o.position.y - l.pose[1]);
    if d > PLACE_M {
        return Err(format!("{obj} lies {d:.2} m from {loc}"));
    }
    Ok(())
}

/// Every graspable object to every location, in rounds: each round sends
/// every object to a different location, so missions open at once move
/// different objects.
fn matrix(sc: &Scenario) -> VecDeque<String> {
    let objects: Vec<_> = sc.objects.iter().filter(|o| o.graspable).collect();
    let n = sc.locations.len();
    let mut out = VecDeque::new();
    for round in 0..n {
        for (i, o) in objects.iter().enumerate() {
            let l = &sc.locations[(i + round) % n];
            out.push_back(format!("Pick up {} and place it at the {}", o.id, l.name));
        }
    }
    out
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> Result<()> {
    let cli = Cli::parse();
    let file = scenario(&cli.scenario);
    let sc = sim_world::scenario_file::load(&file)
        .with_context(|| format!("loading {}", file.display()))?;
    let name = unique_fleet("stream");
    eprintln!(
        "starting sim-world ({}), eight agents and the gateway (fleet {name})",
        sc.name
    );
    let fleet = Fleet::start(&file.display().to_string(), &name)?;
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let dir = data_dir("stream")?;
    let _gw = start_gateway(&fleet.sim.endpoint, &name, &dir)?;
    let s = session(&fleet.sim.endpoint, &name).await?;
    let obs = Observer::new(&s, &keys).await?;
    wait_all_quorum(&obs).await?;
    let latest: Arc<Mutex<Option<WorldState>>> = Arc::default();
    let l = latest.clone();
    let _states = s
        .declare_subscriber(keys.key(&Key::WorldState))
        .callback(move |sample| {
            if let (Ok(st), Ok(mut l)) =
                (decode::<WorldState>(&sample.payload().to_bytes()), l.lock())
            {
                *l = Some(st);
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;

    let mut queue = if cli.matrix {
        matrix(&sc)
    } else {
        VecDeque::new()
    };
    let total = queue.len();
    let mut rng = SplitMix64::new(cli.seed);
    let t0 = Instant::now();
    let send_until = t0 + Duration::from_secs_f64(cli.minutes * 60.0);
    let mut open: Vec<(MissionId, String, Instant, usize)> = Vec::new();
    let mut ends: Vec<(String, End, f64, usize)> = Vec::new();
    let mut drain_until = None;
    loop {
        let now = Instant::now();
        let sending = if cli.matrix {
            !queue.is_empty()
        } else {
            now < send_until
        };
        while sending && open.len() < cli.concurrent {
            let text = if cli.matrix {
                match queue.pop_front() {
                    Some(t) => t,
                    None => break,
                }
            } else {
                fleet_sim::soak::random_mission(&sc, &mut rng)
            };
            match missions::send_raw(&s, &keys, text.as_bytes(), Duration::from_secs(20)).await? {
                Ok(v) => open.push((v.id, text, Instant::now(), v.tasks.len())),
                Err(e) => {
                    eprintln!("  refused {text:?}: {}", e.message);
                    ends.push((text, End::Refused(e.message), 0.0, 0));
                }
            }
        }
        if !sending {
            let until =
                *drain_until.get_or_insert(now + Duration::from_secs_f64(cli.drain_minutes * 60.0));
            if open.is_empty() || now >= until {
                break;
            }
        }
        let mut still = Vec::new();
        for (id, text, sent, tasks) in open.drain(..) {
            let view = match missions::status(&s, &keys, id).await {
                Ok(Some(Ok(v))) => v,
                _ => {
                    still.push((id, text, sent, tasks));
                    continue;
                }
            };
            if !view.state.is_terminal() {
                still.push((id, text, sent, tasks));
                continue;
            }
            let took = sent.elapsed().as_secs_f64();
            let reason = view.reason.clone().unwrap_or_default();
            let end = match view.state {
                MissionState::Completed => {
                    let world = latest.lock().ok().and_then(|l| l.clone());
                    match world.map(|w| borne_out(&text, &w, &sc)) {
                        Some(Ok(())) => End::Completed,
                        Some(Err(why)) => End::NotBorneOut(why),
                        None => End::NotBorneOut("no world state heard".into()),
                    }
                }
                MissionState::Cancelled => End::Cancelled,
                _ => End::Failed(reason),
            };
            eprintln!(
                "  [{:>6.0} s] {:>3} done: {text:?} {end:?} after {took:.1} s",
                t0.elapsed().as_secs_f64(),
                ends.len() + 1
            );
            ends.push((text, end, took, tasks));
        }
        open = still;
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
    for (id, text, sent, tasks) in open {
        let state = match missions::status(&s, &keys, id).await {
            Ok(Some(Ok(v))) => v.state.to_string(),
            _ => "unanswered".into(),
        };
        let took = sent.elapsed().as_secs_f64();
        ends.push((text, End::Stuck(state), took, tasks));
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let m: WorldMetrics =
        decode(&query(&s, &keys.key(&Key::WorldMetrics), Duration::from_secs(5)).await?)?;

    let count = |f: &dyn Fn(&End) -> bool| ends.iter().filter(|(_, e, _, _)| f(e)).count();
    let completed = count(&|e| *e == End::Completed);
    let refused = count(&|e| matches!(e, End::Refused(_)));
    let failed = count(&|e| matches!(e, End::Failed(_)));
    let not_borne = count(&|e| matches!(e, End::NotBorneOut(_)));
    let stuck = count(&|e| matches!(e, End::Stuck(_)));
    let accepted = ends.len() - refused;
    let pct = 100.0 * completed as f64 / accepted.max(1) as f64;
    let tasks: usize = ends
        .iter()
        .filter(|(_, e, _, _)| *e == End::Completed)
        .map(|(_, _, _, t)| t)
        .sum();
    let per_hour = tasks as f64 * 3600.0 / wall_s;
    let mut times: Vec<f64> = ends
        .iter()
        .filter(|(_, e, _, _)| *e == End::Completed)
        .map(|(_, _, t, _)| *t)
        .collect();
    times.sort_by(f64::total_cmp);
    let p50 = times.get(times.len() / 2).copied().unwrap_or(f64::NAN);

    println!();
    let mut why: BTreeMap<String, usize> = BTreeMap::new();
    for (text, e, _, _) in &ends {
        let line = match e {
            End::Completed | End::Cancelled => continue,
            End::NotBorneOut(w) => format!("not borne out by the world: {w} ({text})"),
            End::Failed(w) => format!("failed: {w}"),
            End::Refused(w) => format!("refused: {w}"),
            End::Stuck(w) => format!("stuck ({w}): {text}"),
        };
        *why.entry(line).or_default() += 1;
    }
    for (line, n) in &why {
        println!("  {n} × {line}");
    }
    println!();
    println!("| figure | value |");
    println!("|---|---|");
    if cli.matrix {
        println!("| matrix pairs | {total} |");
    }
    println!(
        "| missions sent / refused up front | {} / {refused} |",
        ends.len()
    );
    println!("| completed (of the accepted) | {completed} of {accepted} ({pct:.1} %) |");
    println!("| failed / not borne out by the world / stuck | {failed} / {not_borne} / {stuck} |");
    println!("| completed mission time p50 | {p50:.1} s |");
    println!("| tasks of completed missions per wall-clock hour | {per_hour:.0} |");
    println!(
        "| collisions human / robot / static | {} / {} / {} |",
        m.collisions.robot_human, m.collisions.robot_robot, m.collisions.robot_static
    );
    println!(
        "| closest person to a robot (surface) | {} |",
        m.min_human_robot_separation
            .map_or("-".into(), |d| format!("{d:.2} m"))
    );
    println!("| wall time | {wall_s:.0} s |");
    println!();
    println!("figure: stream_missions_sent {} count", ends.len());
    println!("figure: stream_refused {refused} count");
    println!("figure: stream_completed_pct {pct:.1} %");
    println!("figure: stream_failed {failed} count");
    println!("figure: stream_not_borne_out {not_borne} count");
    println!("figure: stream_stuck {stuck} count");
    println!("figure: stream_mission_p50 {p50:.1} s");
    println!("figure: stream_tasks_per_hour {per_hour:.0} tasks/h");
    println!(
        "figure: stream_collisions_human {} count",
        m.collisions.robot_human
    );
    println!(
        "figure: stream_collisions_robot {} count",
        m.collisions.robot_robot
    );
    println!(
        "figure: stream_collisions_static {} count",
        m.collisions.robot_static
    );
    println!("figure: stream_wall_s {wall_s:.0} s");
    Ok(())
}
