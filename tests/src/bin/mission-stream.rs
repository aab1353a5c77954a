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
//! With `--chaos` (issue 11's soak) the agents are wired through one relay
//! per pair (`flotilla_tests::Mesh`) and, every `--fault-every-s` seconds
//! (±50 %), one fault drawn from the seed is applied and undone: SIGSTOP
//! of the executing leader (else the proposer, else an executing agent)
//! for 0.8–1.6 s, straddling the 750 ms lease; a cut of one agent pair's
//! link for 1.5 s; kill -9 of an agent, restarted 3 s later. Afterwards
//! every agent's `alloc/table` reply must be identical, no task may be
//! completed by two robots (their Done reports), and no object may be
//! grasped by two robots while one mission moving it was open (the
//! world's events). The seed is printed; `--seed` replays the draw.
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
    data_dir, missions, query, scenario, session, start_gateway, start_gateway_with, unique_fleet,
    wait_all_quorum, Fleet, Mesh, FLEET,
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
    /// Inject faults while the stream runs (see above).
    #[arg(long)]
    chaos: bool,
    /// Mean seconds between two faults (`--chaos`).
    #[arg(long, default_value_t = 10.0)]
    fault_every_s: f64,
}

/// What undoes a fault, and when.
enum Undo {
    Cont(String),
    Heal(String, String),
    Restart(String),
}

/// The seeded fault injector of `--chaos`: one fault at a time.
struct Chaos {
    rng: SplitMix64,
    every: f64,
    next: Instant,
    undo: Option<(Instant, Undo)>,
    /// (seconds since the start, what) of every fault applied.
    log: Vec<(f64, String)>,
}

impl Chaos {
    fn new(seed: u64, every: f64) -> Chaos {
        let mut rng = SplitMix64::new(seed ^ 0x00c4_a05c_4a05);
        let first = every * (0.5 + rng.below(1000) as f64 / 1000.0);
        Chaos {
            rng,
            every,
            next: Instant::now() + Duration::from_secs_f64(first),
            undo: None,
            log: Vec::new(),
        }
    }

    /// Undoes the fault in force when its time has come, or applies the
    /// next one when its time has come.
    fn step(&mut self, mesh: &mut Mesh, obs: &Observer, t0: Instant) -> Result<()> {
        let now = Instant::now();
        if let Some((at, _)) = &self.undo {
            if now < *at {
                return Ok(());
            }
            if let Some((_, u)) = self.undo.take() {
                match u {
                    Undo::Cont(id) => mesh.fleet.signal(&id, "CONT")?,
                    Undo::Heal(a, b) => {
                        mesh.heal_pair(&a, &b);
                    }
                    Undo::Restart(id) => mesh.restart(&id)?,
                }
            }
            let gap = self.every * (0.5 + self.rng.below(1000) as f64 / 1000.0);
            self.next = now + Duration::from_secs_f64(gap);
            return Ok(());
        }
        if now < self.next {
            return Ok(());
        }
        let ids: Vec<&str> = FLEET.iter().map(|(id, _)| *id).collect();
        let pick = |rng: &mut SplitMix64| ids[rng.below(ids.len() as u64) as usize].to_string();
        let t = t0.elapsed().as_secs_f64();
        let (what, undo) = match self.rng.below(3) {
            0 => {
                let (executing, proposer) = obs
                    .with(|seen| {
                        let executing: Vec<String> = seen
                            .states
                            .values()
                            .filter(|s| s.current_task.is_some())
                            .map(|s| s.id.to_string())
                            .collect();
                        let proposer = seen
                            .states
                            .get(&flotilla_protocol::ids::RobotId::new("leader-1").ok()?)
                            .and_then(|s| s.proposer.clone())
                            .map(|p| p.to_string());
                        Some((executing, proposer))
                    })
                    .unwrap_or_default();
                let target = if executing.iter().any(|e| e == "leader-1") {
                    "leader-1".to_string()
                } else if let Some(p) = proposer {
                    p
                } else if !executing.is_empty() {
                    executing[self.rng.below(executing.len() as u64) as usize].clone()
                } else {
                    pick(&mut self.rng)
                };
                let pause = 800 + self.rng.below(801);
                mesh.fleet.signal(&target, "STOP")?;
                (
                    format!("SIGSTOP {target} for {pause} ms"),
                    (Duration::from_millis(pause), Undo::Cont(target)),
                )
            }
            1 => {
                let a = pick(&mut self.rng);
                let mut b = pick(&mut self.rng);
                while b == a {
                    b = pick(&mut self.rng);
                }
                mesh.cut_pair(&a, &b);
                (
                    format!("cut {a} | {b} for 1.5 s"),
                    (Duration::from_millis(1500), Undo::Heal(a, b)),
                )
            }
            _ => {
                let id = pick(&mut self.rng);
                mesh.fleet.kill(&id)?;
                (
                    format!("kill -9 {id}, restarted 3 s later"),
                    (Duration::from_secs(3), Undo::Restart(id)),
                )
            }
        };
        eprintln!("  [{t:>6.0} s] fault: {what}");
        self.log.push((t, what));
        self.undo = Some((now + undo.0, undo.1));
        Ok(())
    }

    /// Undoes what is still in force and applies nothing more (the end
    /// of the run).
    fn finish(&mut self, mesh: &mut Mesh, obs: &Observer, t0: Instant) -> Result<()> {
        if let Some(at) = self.undo.as_ref().map(|(at, _)| *at) {
            std::thread::sleep(at.saturating_duration_since(Instant::now()));
            self.step(mesh, obs, t0)?;
        }
        self.next = Instant::now() + Duration::from_secs(365 * 24 * 3600);
        Ok(())
    }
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

/// Where an object came to rest when a robot let go of it: (when,
/// object, x, y).
type Rest = (Instant, String, [f32; 2]);

/// Whether a pick-up-and-place's object came to rest within [`PLACE_M`]
/// of its destination after `since` (the world's record of a release; the
/// object may have been picked up again since by another mission).
fn placed_since(text: &str, rests: &[Rest], since: Instant, sc: &Scenario) -> bool {
    let Some((obj, loc)) = text
        .strip_prefix("Pick up ")
        .and_then(|r| r.split_once(" and place it at the "))
    else {
        return false;
    };
    let Some(l) = sc.locations.iter().find(|l| l.name.as_str() == loc) else {
        return false;
    };
    rests.iter().any(|(at, o, p)| {
        *at >= since && o == obj && (p[0] - l.pose[0]).hypot(p[1] - l.pose[1]) <= PLACE_M
    })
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

/// Every agent's `alloc/table` reply, asked until all eight are identical
/// (anti-entropy repairs within seconds) or 20 s pass: how many replied,
/// or the first difference.
async fn tables_agree(s: &zenoh::Session, keys: &FleetKeys) -> Result<usize, String> {
    use flotilla_protocol::alloc::{TaskState, TaskTable};
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let replies = flotilla_net::query_all(s, &keys.all_tables(), Duration::from_secs(2)).await;
        let tables: Vec<TaskTable> = replies
            .iter()
            .filter_map(|b| decode::<TaskTable>(b).ok())
            .collect();
        let states = |t: &TaskTable| -> BTreeMap<String, TaskState> {
            t.tasks
                .iter()
                .map(|e| (e.spec.id.to_string(), e.state.clone()))
                .collect()
        };
        let verdict = match tables.first() {
            None => Err("no table replies".to_string()),
            Some(first) => {
                let base = states(first);
                let odd = tables.iter().find(|t| states(t) != base);
                match (odd, tables.len()) {
                    (Some(t), _) => {
                        let mine = states(t);
                        let id = base
                            .keys()
                            .chain(mine.keys())
                            .find(|k| base.get(*k) != mine.get(*k))
                            .cloned()
                            .unwrap_or_default();
                        Err(format!(
                            "task {id}: {} has {:?}, {} has {:?}",
                            first.agent,
                            base.get(&id),
                            t.agent,
                            mine.get(&id)
                        ))
                    }
                    (None, n) if n < FLEET.len() => Err(format!("{n} of {} replied", FLEET.len())),
                    (None, n) => Ok(n),
                }
            }
        };
        if verdict.is_ok() || Instant::now() >= deadline {
            return verdict;
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
}

/// Tasks two different robots reported done (successes).
fn completed_twice(obs: &Observer) -> Vec<String> {
    obs.with(|seen| {
        let mut by: BTreeMap<String, std::collections::BTreeSet<String>> = BTreeMap::new();
        for (_, d) in seen
            .dones
            .iter()
            .filter(|(_, d)| d.success && !d.handed_back)
        {
            by.entry(d.task.to_string())
                .or_default()
                .insert(d.agent.to_string());
        }
        by.into_iter()
            .filter(|(_, a)| a.len() > 1)
            .map(|(t, a)| format!("task {t} completed by {a:?}"))
            .collect()
    })
}

/// Completed pick-up-and-place missions whose object the world saw
/// grasped by two robots while the mission was open.
fn grasped_twice(
    windows: &[(String, Instant, Instant)],
    grasps: &Mutex<Vec<(Instant, String, String)>>,
) -> Vec<String> {
    let g = grasps.lock().map(|g| g.clone()).unwrap_or_default();
    windows
        .iter()
        .filter_map(|(text, from, to)| {
            let rest = text.strip_prefix("Pick up ")?;
            let (obj, _) = rest.split_once(" and place it at the ")?;
            let robots: std::collections::BTreeSet<&str> = g
                .iter()
                .filter(|(t, _, o)| t >= from && t <= to && o == obj)
                .map(|(_, r, _)| r.as_str())
                .collect();
            (robots.len() > 1).then(|| format!("{obj} grasped by {robots:?} in {text:?}"))
        })
        .collect()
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
    let keys = FleetKeys::new(FleetName::new(name.clone())?);
    let dir = data_dir("stream")?;
    // Plain: everyone connected to sim-world. Chaos: a relay per agent
    // pair (so one link can be cut), the gateway wired to every agent.
    let (mut mesh, _plain, _gw, s) = if cli.chaos {
        let m = Mesh::start(&file.display().to_string(), &name).await?;
        let gw = start_gateway_with(m.direct_args(), &name, &dir)?;
        let s = m.session_with(std::slice::from_ref(&gw.endpoint)).await?;
        (Some(m), None, gw, s)
    } else {
        let f = Fleet::start(&file.display().to_string(), &name)?;
        let gw = start_gateway(&f.sim.endpoint, &name, &dir)?;
        let s = session(&f.sim.endpoint, &name).await?;
        (None, Some(f), gw, s)
    };
    let obs = Observer::new(&s, &keys).await?;
    wait_all_quorum(&obs).await?;
    if cli.chaos {
        eprintln!(
            "chaos seed {} (replay: mission-stream --chaos --seed {} --minutes {} --concurrent {})",
            cli.seed, cli.seed, cli.minutes, cli.concurrent
        );
    }
    let mut chaos = cli.chaos.then(|| Chaos::new(cli.seed, cli.fault_every_s));
    // Every grasp the world reports: (when, robot, object).
    let grasps: Arc<Mutex<Vec<(Instant, String, String)>>> = Arc::default();
    let g = grasps.clone();
    let _events = s
        .declare_subscriber(keys.key(&Key::WorldEvents))
        .callback(move |sample| {
            if let (Ok(ev), Ok(mut g)) = (
                decode::<flotilla_protocol::event::WorldEvent>(&sample.payload().to_bytes()),
                g.lock(),
            ) {
                if let flotilla_protocol::event::EventKind::Grasped { robot, object } = ev.event {
                    g.push((Instant::now(), robot.to_string(), object.to_string()));
                }
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let latest: Arc<Mutex<Option<WorldState>>> = Arc::default();
    let l = latest.clone();
    // Where each object came to rest each time a robot let go of it
    // (when, object, x, y), from the world's own stream: a completed place
    // is borne out by the rest it made, even if another mission's robot
    // has picked the object up again since.
    let rests: Arc<Mutex<Vec<Rest>>> = Arc::default();
    let r = rests.clone();
    let _states = s
        .declare_subscriber(keys.key(&Key::WorldState))
        .callback(move |sample| {
            if let (Ok(st), Ok(mut l)) =
                (decode::<WorldState>(&sample.payload().to_bytes()), l.lock())
            {
                if let (Some(prev), Ok(mut r)) = (l.as_ref(), r.lock()) {
                    for o in &st.objects {
                        let was_held = prev
                            .objects
                            .iter()
                            .any(|p| p.id == o.id && p.held_by.is_some());
                        if was_held && o.held_by.is_none() {
                            r.push((
                                Instant::now(),
                                o.id.to_string(),
                                [o.position.x, o.position.y],
                            ));
                        }
                    }
                }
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
    // Completed missions: (text, sent, seen completed).
    let mut windows: Vec<(String, Instant, Instant)> = Vec::new();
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
                    windows.push((text.clone(), sent, Instant::now()));
                    let world = latest.lock().ok().and_then(|l| l.clone());
                    let rested = rests
                        .lock()
                        .map(|r| placed_since(&text, &r, sent, &sc))
                        .unwrap_or(false);
                    match world.map(|w| borne_out(&text, &w, &sc)) {
                        Some(Ok(())) => End::Completed,
                        Some(Err(_)) if rested => End::Completed,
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
        // A poll every 500 ms; the fault injector every 100 ms.
        for _ in 0..5 {
            if let (Some(m), Some(c)) = (mesh.as_mut(), chaos.as_mut()) {
                c.step(m, &obs, t0)?;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }
    if let (Some(m), Some(c)) = (mesh.as_mut(), chaos.as_mut()) {
        c.finish(m, &obs, t0)?;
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
    let tables = tables_agree(&s, &keys).await;
    let twice = completed_twice(&obs);
    let grasped_twice = grasped_twice(&windows, &grasps);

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
    println!(
        "| task tables of the eight agents | {} |",
        match &tables {
            Ok(n) => format!("{n} replies, identical"),
            Err(e) => format!("differ: {e}"),
        }
    );
    println!(
        "| tasks completed by two robots / objects grasped by two robots in one mission | {} / {} |",
        twice.len(),
        grasped_twice.len()
    );
    for w in twice.iter().chain(&grasped_twice) {
        println!("|   {w} | |");
    }
    if let Some(c) = &chaos {
        println!("| faults applied | {} |", c.log.len());
    }
    println!("| wall time | {wall_s:.0} s |");
    println!();
    println!("figure: stream_missions_sent {} count", ends.len());
    println!(
        "figure: stream_tables_identical {} bool",
        u8::from(tables.is_ok())
    );
    println!("figure: stream_completed_twice {} count", twice.len());
    println!("figure: stream_grasped_twice {} count", grasped_twice.len());
    if let Some(c) = &chaos {
        println!("figure: stream_faults {} count", c.log.len());
    }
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
    if cli.chaos {
        let mut bad = Vec::new();
        if completed != accepted {
            bad.push(format!(
                "{} of {accepted} missions did not complete",
                accepted - completed
            ));
        }
        if let Err(e) = &tables {
            bad.push(format!("task tables differ: {e}"));
        }
        if !twice.is_empty() || !grasped_twice.is_empty() {
            bad.push("a task was done twice".into());
        }
        if m.collisions.robot_robot > 0 || m.collisions.robot_static > 0 {
            bad.push("robots collided".into());
        }
        if !bad.is_empty() {
            anyhow::bail!(
                "chaos seed {}: {} (replay: mission-stream --chaos --seed {} --minutes {} --concurrent {})",
                cli.seed,
                bad.join("; "),
                cli.seed,
                cli.minutes,
                cli.concurrent
            );
        }
    }
    Ok(())
}
