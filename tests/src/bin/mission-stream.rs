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
use flotilla_protocol::ids::FleetName;
use flotilla_protocol::keys::{FleetKeys, Key};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldMetrics;
use flotilla_tests::observer::Observer;
use flotilla_tests::record::{completed_twice, tables_agree, End, Tracker, WorldRecord};
use flotilla_tests::{
    data_dir, query, scenario, session, start_gateway, start_gateway_with, unique_fleet,
    wait_all_quorum, Fleet, Mesh, FLEET,
};
use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};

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
    // The world's record (grasps, rests, latest state) and the missions.
    let world = WorldRecord::new(&s, &keys).await?;
    let mut queue = if cli.matrix {
        matrix(&sc)
    } else {
        VecDeque::new()
    };
    let total = queue.len();
    let mut rng = SplitMix64::new(cli.seed);
    let t0 = Instant::now();
    let send_until = t0 + Duration::from_secs_f64(cli.minutes * 60.0);
    let mut tr = Tracker::default();
    let mut drain_until = None;
    loop {
        let now = Instant::now();
        let sending = if cli.matrix {
            !queue.is_empty()
        } else {
            now < send_until
        };
        while sending && tr.open.len() < cli.concurrent {
            let text = if cli.matrix {
                match queue.pop_front() {
                    Some(t) => t,
                    None => break,
                }
            } else {
                fleet_sim::soak::random_mission(&sc, &mut rng)
            };
            tr.send(&s, &keys, &text).await?;
        }
        if !sending {
            let until =
                *drain_until.get_or_insert(now + Duration::from_secs_f64(cli.drain_minutes * 60.0));
            if tr.open.is_empty() || now >= until {
                break;
            }
        }
        for (text, end, took) in tr.poll(&s, &keys, &world, &sc).await {
            eprintln!(
                "  [{:>6.0} s] {:>3} done: {text:?} {end:?} after {took:.1} s",
                t0.elapsed().as_secs_f64(),
                tr.ends.len()
            );
            // A failed mission: what the world said of every close refused
            // while it was open, the grasps it saw meanwhile and who holds
            // what now (the agents' own words are in `end`).
            if matches!(end, End::Failed(_)) {
                let since = Instant::now()
                    .checked_sub(Duration::from_secs_f64(took))
                    .unwrap_or(t0);
                for (_, robot, reason) in world.grasp_refusals_since(since) {
                    eprintln!("             the world refused {robot}'s grasp: {reason}");
                }
                for (at, robot, object) in world.grasps_since(since) {
                    eprintln!(
                        "             the world saw {robot} grasp {object} ({:.0} s)",
                        at.duration_since(t0).as_secs_f64()
                    );
                }
                if let Some(w) = world.latest() {
                    for r in w.robots.iter().filter(|r| r.held.is_some()) {
                        eprintln!(
                            "             {} holds {} now",
                            r.id,
                            r.held.as_ref().map(|o| o.as_str()).unwrap_or("")
                        );
                    }
                }
            }
        }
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
    tr.give_up(&s, &keys).await;
    let wall_s = t0.elapsed().as_secs_f64();
    let m: WorldMetrics =
        decode(&query(&s, &keys.key(&Key::WorldMetrics), Duration::from_secs(5)).await?)?;
    let tables = tables_agree(&s, &keys, Duration::from_secs(20)).await;
    let twice = completed_twice(&obs);
    let grasped_twice = world.grasped_twice(&tr.windows);
    let ends = &tr.ends;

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
    for (text, e, _, _) in ends {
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
