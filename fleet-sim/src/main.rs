//! `fleet-sim`: runs the fleet — the real agent cores, world and gateway —
//! on a simulated network and clock, faster than real time and exactly
//! repeatable. Prints a summary, every violation, `figure:` lines and the
//! command that replays the run.
//!
//! Exit codes: 0 when no checker found a violation (and, with
//! `--require-complete`, every mission completed), 1 otherwise, 2 on bad
//! flags, a bad scenario or fleet file, or a bad fault schedule.

use anyhow::Context as _;
use clap::Parser;
use fleet_sim::fault::{parse_schedule, random_schedule};
use fleet_sim::net::LinkConfig;
use fleet_sim::rng::SplitMix64;
use fleet_sim::sequences::Sequence;
use fleet_sim::{fleet, FleetSim, Report, SimConfig};
use flotilla_agent::config::FleetConfig;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Missions sent when none is given (warehouse words).
const DEFAULT_MISSIONS: [&str; 3] = [
    "Pick up the red cup and place it on the table",
    "Go to the kitchen",
    "Pick up the green book and place it on the packing station",
];

/// Run the Flotilla fleet on a deterministic simulated network and clock.
#[derive(Debug, Clone, Parser)]
#[command(version, about)]
struct Cli {
    /// Scenario file (default: the shipped warehouse).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Fleet file (default: the eight agents of agent/fleet.json).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Fleet size: the fleet file cut down, or grown with more workers.
    #[arg(long)]
    agents: Option<usize>,
    /// The run's seed: every random choice derives from it.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Simulated seconds at most.
    #[arg(long, default_value_t = 120.0)]
    seconds: f64,
    /// Stop this many simulated seconds after every mission finished.
    #[arg(long, default_value_t = 3.0)]
    calm: f64,
    /// A mission, sent at 1 s, 2 s, … in the order given (repeatable).
    #[arg(long = "mission", value_name = "TEXT")]
    missions: Vec<String>,
    /// Faults, e.g. "5s kill worker-1; 8s restart worker-1" (see
    /// docs/simulation.md for the syntax).
    #[arg(long, value_name = "SCHEDULE", default_value = "")]
    faults: String,
    /// Add this many seeded random faults (kill/restart, freeze, cut,
    /// isolate) between 3 s and the end.
    #[arg(long, default_value_t = 0)]
    random_faults: usize,
    /// Every link's loss rate.
    #[arg(long, default_value_t = 0.0)]
    loss: f64,
    /// Every link's duplication rate.
    #[arg(long, default_value_t = 0.0)]
    duplicate: f64,
    /// Every link's least delay (µs).
    #[arg(long, default_value_t = 40)]
    delay_us: u64,
    /// Every link's jitter (µs): reorders messages sent close together.
    #[arg(long, default_value_t = 40)]
    jitter_us: u64,
    /// The agents' lease (ms).
    #[arg(long, default_value_t = 1000)]
    lease_ms: u64,
    /// Print faults and every protocol delivery on stderr.
    #[arg(long)]
    trace: bool,
    /// Print this robot's pose, speed and task every half second
    /// (repeatable).
    #[arg(long, value_name = "ROBOT")]
    watch: Vec<String>,
    /// Write the report as JSON.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Run the same seed this many times and check the digests agree.
    #[arg(long, default_value_t = 1)]
    repeat: usize,
    /// Count missions not completed as a failure of the run.
    #[arg(long)]
    require_complete: bool,
    /// A soak instead of fixed missions: random missions in the
    /// scenario's words (seeded) for this many simulated minutes, keeping
    /// `--concurrent` of them open at once.
    #[arg(long, value_name = "MINUTES")]
    soak_minutes: Option<f64>,
    /// Missions open at once during a soak.
    #[arg(long, default_value_t = 3)]
    concurrent: usize,
    /// After a soak's last mission is sent, simulated minutes the open
    /// ones get to finish; those still open then count as stuck.
    #[arg(long, value_name = "MINUTES", default_value_t = 5.0)]
    drain_minutes: f64,
    /// Instead of one run: simulated seconds per wall second for these
    /// fleet sizes (comma-separated), 3 runs each, median.
    #[arg(long, value_name = "SIZES", value_delimiter = ',')]
    speed: Vec<usize>,
    /// Agents drive freely instead of by the fleet's traffic step, and
    /// idle robots do not park (the layer before docs/traffic.md).
    #[arg(long)]
    no_traffic: bool,
    /// With --soak-minutes: print the first agent's traffic map (its last
    /// step: the cell graph, every robot and its goal) at these simulated
    /// seconds, on stderr (comma-separated; for debugging jams).
    #[arg(long, value_name = "SECONDS", value_delimiter = ',')]
    map_at: Vec<f64>,
    /// With --soak-minutes: run the same stream again with --no-traffic
    /// and print its figures beside (suffix `_no_traffic`).
    #[arg(long)]
    baseline: bool,
    /// Instead of one run: issue 11's fault sequences (docs/consensus.md,
    /// "Sequences across seeds"), each over `--seeds` seeds from `--seed`;
    /// `all` or a comma-separated list of names.
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    sequences: Vec<String>,
    /// With --sequences: how many consecutive seeds each sequence runs.
    #[arg(long, default_value_t = 10)]
    seeds: u64,
    /// Instead of one run: record the scripted expert's demonstrations
    /// into this folder (issue 12; docs/vla.md): runs of seeds `--seed`,
    /// `--seed`+1, … each with `--concurrent` random missions, until
    /// `--episodes` episodes (one step by one robot each) are written.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    /// With --record: how many episodes to write.
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// With --record: keep one control tick in this many (the agents'
    /// control loop runs at 50 Hz; 5 gives 10 frames a second). Gripper
    /// and door commands are always kept.
    #[arg(long, default_value_t = 5)]
    record_every: u32,
    /// Instead of one run: evaluate the learned policy whose sidecar this
    /// is (models/vla-v3.json) against the scripted expert on `--episodes`
    /// held-out seeded single-step missions per covered step, in
    /// `--scenario` (docs/policy.md, "Evaluation"); prints the table and
    /// figures, writes `--report` as JSON.
    #[arg(long, value_name = "SIDECAR")]
    eval_policy: Option<PathBuf>,
    /// With --eval-policy: only these steps (comma-separated, e.g.
    /// `pick_up`; default: every step the model covers).
    #[arg(long)]
    eval_steps: Option<String>,
    /// With --eval-policy: also time the model under onnxruntime with this
    /// Python (vla/requirements.txt), beside tract, for the report.
    #[arg(long, value_name = "PYTHON")]
    python: Option<PathBuf>,
    /// With --eval-policy: timed inferences for the report's inference
    /// figures (on the stored input, one thread).
    #[arg(long, default_value_t = 2000)]
    bench_runs: usize,
    /// With --eval-policy: where to write the JSON report.
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// Agents drive their covered steps with this policy (sidecar), as
    /// `agent --policy vla --model FILE` does.
    #[arg(long, value_name = "SIDECAR")]
    policy: Option<PathBuf>,
    /// With --record: perturb this share (0..=1) of the experts' steps and
    /// label each frame with the clean command (DART label noise;
    /// `flotilla_agent::noise`).
    #[arg(long, value_name = "SHARE")]
    label_noise: Option<f32>,
    /// Randomise each run's world from its seed (fleet_sim::randomise):
    /// robots start anywhere free facing any way, objects lie up to
    /// 0.3 m off their places, and up to 4 distractor objects of colours
    /// no object of their kind has lie among them.
    #[arg(long)]
    randomise: bool,
}

fn main() -> ExitCode {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("error"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    match run(&cli) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("fleet-sim: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn config(cli: &Cli, agents: Option<usize>, seed: u64) -> anyhow::Result<SimConfig> {
    let path = cli
        .scenario
        .clone()
        .unwrap_or_else(|| sim_world::scenario_file::shipped_dir().join("warehouse.json"));
    let scenario = sim_world::scenario_file::load(&path)?;
    let fleet = FleetConfig::load(cli.config.as_deref())?;
    let (scenario, fleet) = match agents {
        Some(n) => fleet::scaled(&scenario, &fleet, n)?,
        None => (scenario, fleet),
    };
    if !(0.0..=1.0).contains(&cli.loss) || !(0.0..=1.0).contains(&cli.duplicate) {
        anyhow::bail!("--loss and --duplicate are rates within 0..=1");
    }
    if !(cli.seconds.is_finite() && cli.seconds > 0.0 && cli.seconds <= 86_400.0) {
        anyhow::bail!("--seconds must be within (0, 86400]");
    }
    let mut cfg = SimConfig::new(scenario, fleet, seed);
    if let Some(side) = &cli.policy {
        flotilla_policy::contract::check_camera(&cfg.scenario.sensor.camera)?;
        cfg.policy = Some(Arc::new(flotilla_agent::vla::VlaSetup::new(
            flotilla_policy::model::Policy::load(side)?,
        )));
    }
    if let Some(share) = cli.label_noise {
        anyhow::ensure!(
            (0.0..=1.0).contains(&share),
            "--label-noise is a share within 0..=1"
        );
        cfg.label_noise = Some(flotilla_agent::noise::LabelNoise {
            share,
            ..Default::default()
        });
    }
    cfg.link = LinkConfig {
        delay: Duration::from_micros(cli.delay_us),
        jitter: Duration::from_micros(cli.jitter_us),
        loss: cli.loss,
        duplicate: cli.duplicate,
    };
    cfg.lease = Duration::from_millis(cli.lease_ms.max(1));
    flotilla_agent::timing::check(&flotilla_agent::timing::Timing {
        lease: cfg.lease,
        sight: cfg.params.sight_window,
        state_hz: cfg.state_hz,
        control_hz: cfg.control_hz,
    })?;
    cfg.params.traffic = !cli.no_traffic;
    cfg.trace = cli.trace;
    if cli.randomise {
        let d = cfg.randomise(&fleet_sim::randomise::Randomise::default());
        tracing::debug!(
            seed,
            robots_moved = d.robots_moved,
            objects_moved = d.objects_moved,
            distractors = d.distractors.len(),
            "world randomised"
        );
    }
    for w in &cli.watch {
        let id = flotilla_protocol::ids::RobotId::new(w.clone())?;
        if cfg.fleet.agent(&id).is_none() {
            anyhow::bail!("--watch {w}: not in the fleet");
        }
        cfg.watch.push(id);
    }
    Ok(cfg)
}

fn one_run(cli: &Cli, agents: Option<usize>, seed: u64) -> anyhow::Result<(Report, f64)> {
    let cfg = config(cli, agents, seed)?;
    let ids: Vec<_> = cfg.fleet.agents.iter().map(|a| a.id.clone()).collect();
    let mut faults = parse_schedule(&cli.faults).context("--faults")?;
    if cli.random_faults > 0 {
        let mut rng = SplitMix64::new(seed ^ 0xFA17);
        faults.extend(random_schedule(
            &mut rng,
            &ids,
            Duration::from_secs(3),
            Duration::from_secs_f64(cli.seconds * 0.7),
            cli.random_faults,
        ));
    }
    let scenario = cfg.scenario.clone();
    let mut sim = FleetSim::new(cfg)?;
    sim.schedule(faults)?;
    if let Some(minutes) = cli.soak_minutes {
        if !(minutes.is_finite() && minutes > 0.0 && minutes <= 24.0 * 60.0) {
            anyhow::bail!("--soak-minutes must be within (0, 1440]");
        }
        let started = Instant::now();
        let mut rng = SplitMix64::new(seed ^ 0x50A4_0000);
        let end = minutes * 60.0;
        let mut t = 1.0;
        let mut last_progress = 0.0;
        let mut maps: Vec<f64> = cli.map_at.clone();
        maps.sort_by(f64::total_cmp);
        maps.reverse();
        let first = ids.first().cloned();
        while t < end || maps.last().is_some_and(|m| *m <= t) {
            while maps.last().is_some_and(|m| *m <= t) {
                maps.pop();
                let map = first
                    .as_ref()
                    .and_then(|id| sim.core(id))
                    .and_then(|c| c.traffic_map());
                eprintln!(
                    "[fleet-sim] traffic map at {t:.1} s ({} missions open):\n{}",
                    sim.open_missions(),
                    map.unwrap_or_else(|| "(no traffic step yet)".into())
                );
            }
            if t >= end {
                break;
            }
            while sim.open_missions() < cli.concurrent.max(1) {
                let before = sim.missions_sent() + sim.report_refused();
                let text = fleet_sim::soak::random_mission(&scenario, &mut rng);
                sim.mission_at(Duration::from_secs_f64(t), &text);
                sim.run_until(Duration::from_secs_f64(t + 0.001));
                t += 0.001;
                if sim.missions_sent() + sim.report_refused() == before {
                    break;
                }
            }
            t += 0.5;
            sim.run_until(Duration::from_secs_f64(t));
            if t - last_progress >= 300.0 {
                last_progress = t;
                eprintln!(
                    "[fleet-sim] soak {:.0}/{:.0} sim min: {} missions sent, {} open",
                    t / 60.0,
                    minutes,
                    sim.missions_sent(),
                    sim.open_missions()
                );
            }
        }
        // No more missions: those open get `--drain-minutes` to finish.
        let drain = cli.drain_minutes.clamp(0.0, 24.0 * 60.0) * 60.0;
        sim.run_until_done(
            Duration::from_secs_f64(t + drain),
            Duration::from_secs_f64(cli.calm.min(drain)),
        );
        let wall = started.elapsed().as_secs_f64();
        return Ok((sim.report(), wall));
    }
    let missions: Vec<String> = if cli.missions.is_empty() {
        DEFAULT_MISSIONS.iter().map(|s| s.to_string()).collect()
    } else {
        cli.missions.clone()
    };
    for (k, m) in missions.iter().enumerate() {
        sim.mission_at(Duration::from_secs(1 + k as u64), m);
    }
    let started = Instant::now();
    sim.run_until_done(
        Duration::from_secs_f64(cli.seconds),
        Duration::from_secs_f64(cli.calm),
    );
    let wall = started.elapsed().as_secs_f64();
    Ok((sim.report(), wall))
}

/// The command line that replays `report`'s run exactly (the random
/// faults written out).
fn replay(cli: &Cli, report: &Report) -> String {
    let mut c = format!("fleet-sim --seed {}", report.seed);
    if let Some(p) = &cli.scenario {
        c += &format!(" --scenario {:?}", p.display().to_string());
    }
    if let Some(p) = &cli.config {
        c += &format!(" --config {:?}", p.display().to_string());
    }
    if let Some(n) = cli.agents {
        c += &format!(" --agents {n}");
    }
    if cli.randomise {
        c += " --randomise";
    }
    for m in &cli.missions {
        c += &format!(" --mission {m:?}");
    }
    if let Some(m) = cli.soak_minutes {
        c += &format!(
            " --soak-minutes {m} --concurrent {} --drain-minutes {}",
            cli.concurrent, cli.drain_minutes
        );
    }
    c += &format!(
        " --seconds {} --calm {} --loss {} --duplicate {} --delay-us {} --jitter-us {} --lease-ms {}",
        cli.seconds, cli.calm, cli.loss, cli.duplicate, cli.delay_us, cli.jitter_us, cli.lease_ms
    );
    // Missions come back from the flags above; the rest of the schedule
    // (random faults included) is written out.
    let faults: Vec<&str> = report
        .faults
        .split("; ")
        .filter(|f| !f.is_empty() && f.split_whitespace().nth(1) != Some("mission"))
        .collect();
    if !faults.is_empty() {
        c += &format!(" --faults {:?}", faults.join("; "));
    }
    c
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// `--sequences`: every named sequence over `--seeds` seeds, a table and
/// figures; false when any run failed.
fn sequences(cli: &Cli) -> anyhow::Result<bool> {
    let chosen: Vec<Sequence> = if cli.sequences.iter().any(|n| n == "all") {
        fleet_sim::sequences::all()
    } else {
        cli.sequences
            .iter()
            .map(|n| {
                fleet_sim::sequences::named(n).with_context(|| {
                    let names: Vec<&str> =
                        fleet_sim::sequences::all().iter().map(|s| s.name).collect();
                    format!("--sequences: unknown {n:?} (all, {})", names.join(", "))
                })
            })
            .collect::<anyhow::Result<_>>()?
    };
    if cli.seeds == 0 || cli.seeds > 100_000 {
        anyhow::bail!("--seeds must be within 1..=100000");
    }
    let started = Instant::now();
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    let (mut runs, mut passed_all) = (0u64, 0u64);
    for seq in &chosen {
        let mut passed = 0u64;
        let mut failed = Vec::new();
        for seed in cli.seed..cli.seed + cli.seeds {
            let cfg = config(cli, cli.agents, seed)?;
            let (report, faults) = fleet_sim::sequences::run(cfg, seq)?;
            runs += 1;
            match fleet_sim::sequences::verdict(&report) {
                None => passed += 1,
                Some(why) => {
                    eprintln!("[fleet-sim] {} seed {seed}: FAILED: {why}", seq.name);
                    failed.push(seed);
                    let missions: String = fleet_sim::sequences::MISSIONS
                        .iter()
                        .map(|m| format!(" --mission {m:?}"))
                        .collect();
                    failures.push(format!(
                        "{} seed {seed}: {why}\n  replay: fleet-sim --seed {seed}{missions} --seconds {} --faults {faults:?} --trace",
                        seq.name,
                        fleet_sim::sequences::DEADLINE_S
                    ));
                }
            }
            if (seed - cli.seed + 1).is_multiple_of(10) {
                eprintln!(
                    "[fleet-sim] {}: {} of {} seeds, {passed} passed ({:.0} s wall)",
                    seq.name,
                    seed - cli.seed + 1,
                    cli.seeds,
                    started.elapsed().as_secs_f64()
                );
            }
        }
        passed_all += passed;
        rows.push((seq.name, seq.what, passed, failed));
    }
    println!(
        "| sequence | what | seeds {}–{} passed | failing seeds |",
        cli.seed,
        cli.seed + cli.seeds - 1
    );
    println!("|---|---|---|---|");
    for (name, what, passed, failed) in &rows {
        let f: Vec<String> = failed.iter().map(|s| s.to_string()).collect();
        println!(
            "| {name} | {what} | {passed} of {} | {} |",
            cli.seeds,
            if f.is_empty() {
                "—".into()
            } else {
                f.join(", ")
            }
        );
    }
    for f in &failures {
        println!("FAILED {f}");
    }
    for (name, _, passed, _) in &rows {
        println!(
            "figure: sequence_{}_passed {passed} count",
            name.replace('-', "_")
        );
    }
    println!("figure: sequence_runs {runs} count");
    println!(
        "figure: sequence_pass_rate {:.1} %",
        100.0 * passed_all as f64 / runs.max(1) as f64
    );
    eprintln!(
        "[fleet-sim] {runs} runs in {:.0} s wall",
        started.elapsed().as_secs_f64()
    );
    Ok(passed_all == runs)
}

/// `--record`: runs seeded simulations with random missions, recording
/// every step executed until `--episodes` are written; prints a line per
/// run and the figures.
fn record(cli: &Cli, dir: &std::path::Path) -> anyhow::Result<bool> {
    use fleet_sim::record::Writer;
    anyhow::ensure!(
        (1..=1_000_000).contains(&cli.episodes),
        "--episodes must be within 1..=1000000"
    );
    anyhow::ensure!(
        (1..=100).contains(&cli.record_every),
        "--record-every must be within 1..=100"
    );
    let probe = config(cli, None, cli.seed)?;
    let cam = probe.scenario.sensor.camera.clone();
    let rays = flotilla_policy::contract::SCAN_RAYS as u32;
    let fps = probe.control_hz / f64::from(cli.record_every);
    let mut w = Writer::create(dir, cam.width, cam.height, rays, fps)?;
    let started = Instant::now();
    let (mut written, mut ok, mut frames, mut runs) = (0usize, 0usize, 0usize, 0u64);
    let mut relabelled = 0usize;
    let mut by_action: std::collections::BTreeMap<String, (usize, usize)> = Default::default();
    while written < cli.episodes {
        let seed = cli.seed.wrapping_add(runs);
        runs += 1;
        let cfg = config(cli, None, seed)?;
        let scenario = cfg.scenario.clone();
        let mut sim = FleetSim::new(cfg)?;
        sim.record(cli.record_every);
        let mut rng = SplitMix64::new(seed ^ 0x0DE3_0000);
        for k in 0..cli.concurrent.max(1) {
            let text = fleet_sim::soak::random_mission(&scenario, &mut rng);
            sim.mission_at(Duration::from_secs(1 + k as u64), &text);
        }
        sim.run_until_done(
            Duration::from_secs_f64(cli.seconds),
            Duration::from_secs_f64(cli.calm),
        );
        let mut kept = 0;
        for ep in sim.episodes() {
            if written >= cli.episodes || ep.frames.is_empty() {
                continue;
            }
            w.episode(seed, &ep)?;
            written += 1;
            kept += 1;
            frames += ep.frames.len();
            relabelled += ep.relabelled_frames;
            let e = by_action
                .entry(format!("{:?}", ep.spec.action))
                .or_default();
            e.0 += 1;
            if ep.succeeded() {
                ok += 1;
                e.1 += 1;
            }
        }
        eprintln!(
            "[{:6.1} s] run seed {seed}: {kept} episodes; {written}/{} written, {frames} frames",
            started.elapsed().as_secs_f64(),
            cli.episodes
        );
    }
    println!("| step | episodes | succeeded |");
    println!("|---|---|---|");
    for (a, (n, s)) in &by_action {
        println!("| {a} | {n} | {s} |");
    }
    println!("recorded into {}", dir.display());
    println!("figure: record_episodes {written} count");
    println!("figure: record_frames {frames} count");
    if cli.policy.is_some() || cli.label_noise.is_some() {
        // DAgger and label noise: frames driven by the policy or by a
        // perturbed expert, labelled with the expert's clean command.
        println!("figure: record_relabelled_frames {relabelled} count");
    }
    println!(
        "figure: record_success_pct {:.1} %",
        100.0 * ok as f64 / written.max(1) as f64
    );
    println!("figure: record_runs {runs} count");
    println!(
        "figure: record_wall_s {:.1} s",
        started.elapsed().as_secs_f64()
    );
    Ok(true)
}

/// `--eval-policy`: the policy against the expert, case by case.
fn eval_policy(cli: &Cli, sidecar: &std::path::Path) -> anyhow::Result<bool> {
    use fleet_sim::eval::{self, HELD_OUT_SEED_BASE};
    use flotilla_protocol::alloc::Action;
    anyhow::ensure!(
        (1..=100_000).contains(&cli.episodes),
        "--episodes must be within 1..=100000"
    );
    let setup = Arc::new(flotilla_agent::vla::VlaSetup::new(
        flotilla_policy::model::Policy::load(sidecar)?,
    ));
    let probe = config(cli, None, cli.seed)?;
    flotilla_policy::contract::check_camera(&probe.scenario.sensor.camera)?;
    let started = Instant::now();
    let mut outcomes = Vec::new();
    let wanted: Option<Vec<String>> = cli
        .eval_steps
        .as_ref()
        .map(|s| s.split(',').map(|w| w.trim().to_string()).collect());
    if let Some(w) = &wanted {
        for name in w {
            anyhow::ensure!(
                setup.policy.covers(name),
                "--eval-steps: the model does not cover {name:?} (it covers {:?})",
                setup.policy.sidecar().covered
            );
        }
    }
    let steps: Vec<Action> = [Action::Navigate, Action::LookFor, Action::PickUp]
        .into_iter()
        .filter(|a| setup.policy.covers(flotilla_agent::vla::step_name(*a)))
        .filter(|a| {
            wanted
                .as_ref()
                .is_none_or(|w| w.iter().any(|n| n == flotilla_agent::vla::step_name(*a)))
        })
        .collect();
    let mut refused = 0usize;
    for step in &steps {
        let (mut accepted, mut k) = (0usize, 0u64);
        while accepted < cli.episodes && k < 4 * cli.episodes as u64 {
            let seed = HELD_OUT_SEED_BASE + cli.seed.wrapping_mul(100_000) + k;
            k += 1;
            // The seed's own world: randomised, it has its own objects.
            let Some(case) = eval::case(&config(cli, None, seed)?.scenario, *step, seed) else {
                anyhow::bail!("the scenario has nothing to {step:?}");
            };
            for policy in [None, Some(setup.clone())] {
                let cfg = config(cli, None, seed)?;
                let o = eval::run(cfg, &case, policy, Duration::from_secs_f64(cli.seconds))?;
                // A case the gateway refuses up front (behind a closed
                // door, too heavy, ambiguous) tests no controller.
                if o.mission == "not sent" {
                    eprintln!(
                        "[{:7.1} s] {} seed {seed} {:?}: refused up front, not counted",
                        started.elapsed().as_secs_f64(),
                        case.step,
                        case.text
                    );
                    refused += 1;
                    break;
                }
                if o.controller == "vla" {
                    accepted += 1;
                }
                eprintln!(
                    "[{:7.1} s] {} {:>6} seed {seed} {:?}: {} ({}), {:.1} s, fallbacks {}",
                    started.elapsed().as_secs_f64(),
                    case.step,
                    o.controller,
                    case.text,
                    if o.success { "success" } else { "FAILED" },
                    o.mission,
                    o.time_s.unwrap_or(f64::NAN),
                    o.fallbacks
                );
                outcomes.push(o);
            }
        }
    }
    let runs = setup
        .stats
        .infer_runs
        .load(std::sync::atomic::Ordering::Relaxed);
    let ns = setup
        .stats
        .infer_ns
        .load(std::sync::atomic::Ordering::Relaxed);
    println!("| step | controller | episodes | success | 95 % interval | median time | collisions | gate changes | fallbacks (steps) | policy (of it final approach) / stack / fallback ticks |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut figures = Vec::new();
    let mut ok = true;
    for step in &steps {
        let name = flotilla_agent::vla::step_name(*step);
        let mut rates = Vec::new();
        for ctl in ["expert", "vla"] {
            let mine: Vec<&eval::Outcome> = outcomes
                .iter()
                .filter(|o| o.case.step == name && o.controller == ctl)
                .collect();
            let n = mine.len();
            let k = mine.iter().filter(|o| o.success).count();
            let (lo, hi) = eval::wilson(k, n);
            let times: Vec<f64> = mine
                .iter()
                .filter(|o| o.success)
                .filter_map(|o| o.time_s)
                .collect();
            let coll: usize = mine.iter().map(|o| o.collisions).sum();
            let gate: u64 = mine.iter().map(|o| o.gate_changes).sum();
            let fb: u64 = mine.iter().map(|o| o.fallbacks).sum();
            let t = |f: fn(&eval::Outcome) -> u64| mine.iter().map(|o| f(o)).sum::<u64>();
            let rate = 100.0 * k as f64 / n.max(1) as f64;
            // Fallbacks count as failures for the policy's figure.
            let strict = if ctl == "vla" {
                let k2 = mine
                    .iter()
                    .filter(|o| o.success && o.fallbacks == 0)
                    .count();
                100.0 * k2 as f64 / n.max(1) as f64
            } else {
                rate
            };
            rates.push(strict);
            println!(
                "| {name} | {ctl} | {n} | {rate:.1} % | {lo:.1}–{hi:.1} % | {:.1} s | {coll} | {gate} | {fb} | {} ({}) / {} / {} |",
                median(times.clone()),
                t(|o| o.policy_ticks),
                t(|o| o.approach_ticks),
                t(|o| o.stack_ticks),
                t(|o| o.fallback_ticks)
            );
            figures.push(format!("figure: eval_{name}_{ctl}_success {rate:.1} %"));
            if ctl == "vla" {
                figures.push(format!(
                    "figure: eval_{name}_vla_success_without_fallback {strict:.1} %"
                ));
            }
            figures.push(format!("figure: eval_{name}_{ctl}_collisions {coll} count"));
            if ctl == "vla" && name == "pick_up" {
                figures.push(format!(
                    "figure: eval_pick_up_vla_closes {} count",
                    t(|o| o.policy_closes)
                ));
                figures.push(format!(
                    "figure: eval_pick_up_vla_closes_withheld {} count",
                    t(|o| o.closes_withheld)
                ));
            }
            ok &= coll == 0;
        }
        if let [e, v] = rates[..] {
            figures.push(format!(
                "figure: eval_{name}_vla_over_expert {:.1} %",
                100.0 * v / e.max(1e-9)
            ));
        }
    }
    figures.push(format!(
        "figure: eval_cases_refused_up_front {refused} count"
    ));
    figures.push(format!(
        "figure: eval_inference_mean {:.1} us",
        ns as f64 / runs.max(1) as f64 / 1000.0
    ));
    // Inference on one thread, tract and (with --python) onnxruntime in
    // the same run; the held-out frames' figures from the sidecar.
    anyhow::ensure!(
        (1..=1_000_000).contains(&cli.bench_runs),
        "--bench-runs must be within 1..=1000000"
    );
    let tract = flotilla_policy::bench::tract(&setup.policy, sidecar, cli.bench_runs)?;
    figures.push(format!(
        "figure: eval_tract_infer_p50 {:.1} us",
        tract.p50_us
    ));
    figures.push(format!(
        "figure: eval_tract_infer_p99 {:.1} us",
        tract.p99_us
    ));
    let ort = match &cli.python {
        Some(py) => {
            let (o, _) = flotilla_policy::bench::onnxruntime(py, sidecar, cli.bench_runs)?;
            figures.push(format!("figure: eval_ort_infer_p50 {:.1} us", o.p50_us));
            figures.push(format!("figure: eval_ort_infer_p99 {:.1} us", o.p99_us));
            figures.push(format!(
                "figure: eval_tract_over_ort_p50 {:.2} x",
                tract.p50_us / o.p50_us
            ));
            figures.push(format!(
                "figure: eval_tract_over_ort_p99 {:.2} x",
                tract.p99_us / o.p99_us
            ));
            Some(o)
        }
        None => None,
    };
    let held_out: serde_json::Value = std::fs::read_to_string(sidecar)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .map(|v| v["metrics"].clone())
        .unwrap_or(serde_json::Value::Null);
    for (k, name, unit) in [
        ("val_action_mse", "eval_held_out_action_mse", "(m/s)^2"),
        ("val_action_cosine", "eval_held_out_action_cosine", "cosine"),
    ] {
        if let Some(x) = held_out[k].as_f64() {
            figures.push(format!("figure: {name} {x:.4} {unit}"));
        }
    }
    for f in &figures {
        println!("{f}");
    }
    if let Some(path) = &cli.report {
        let json = serde_json::json!({
            "sidecar": sidecar.display().to_string(),
            "scenario": probe.scenario.name,
            "randomised": cli.randomise,
            "episodes_per_step": cli.episodes,
            "outcomes": outcomes,
            "inference": { "tract": tract, "onnxruntime": ort, "threads": 1 },
            "held_out_frames": held_out,
            "figures": figures,
        });
        std::fs::write(path, serde_json::to_string_pretty(&json)?)?;
        println!("report written to {}", path.display());
    }
    Ok(ok)
}

fn run(cli: &Cli) -> anyhow::Result<bool> {
    if !cli.sequences.is_empty() {
        return sequences(cli);
    }
    if let Some(dir) = &cli.record {
        return record(cli, dir);
    }
    if let Some(side) = &cli.eval_policy {
        return eval_policy(cli, side);
    }
    if !cli.speed.is_empty() {
        println!("| agents | sim s | wall s (median of 3) | sim s per wall s | digests equal |");
        println!("|---|---|---|---|---|");
        let mut figures = Vec::new();
        for &n in &cli.speed {
            let mut walls = Vec::new();
            let mut digests = Vec::new();
            let mut sim_s = 0.0;
            for _ in 0..3 {
                let (r, wall) = one_run(cli, Some(n), cli.seed)?;
                eprintln!(
                    "[fleet-sim] {n} agents: {:.1} sim s in {wall:.2} s",
                    r.sim_s
                );
                sim_s = r.sim_s;
                walls.push(wall);
                digests.push(r.digest);
            }
            let w = median(walls);
            let same = digests.windows(2).all(|d| d[0] == d[1]);
            println!("| {n} | {sim_s:.1} | {w:.2} | {:.1} | {same} |", sim_s / w);
            figures.push(format!("figure: sim_speed_{n}_agents {:.1} x", sim_s / w));
        }
        for f in figures {
            println!("{f}");
        }
        return Ok(true);
    }
    let mut digests = Vec::new();
    let mut last = None;
    for k in 0..cli.repeat.max(1) {
        let (r, wall) = one_run(cli, cli.agents, cli.seed)?;
        eprintln!(
            "[fleet-sim] run {}: {:.1} sim s in {wall:.2} s wall ({:.0}× real time), digest {}",
            k + 1,
            r.sim_s,
            r.sim_s / wall.max(1e-9),
            r.digest
        );
        digests.push(r.digest.clone());
        last = Some((r, wall));
    }
    let Some((report, wall)) = last else {
        return Ok(false);
    };
    println!("{}", report.summary());
    for m in &report.missions {
        println!(
            "  mission {:?}: {}{} ({} tasks, sent {:.1} s{})",
            m.text,
            m.state,
            m.reason
                .as_deref()
                .map(|r| format!(" — {r}"))
                .unwrap_or_default(),
            m.tasks,
            m.submitted_s,
            m.finished_s
                .map(|f| format!(", finished {f:.1} s"))
                .unwrap_or_default()
        );
        for t in &m.open_tasks {
            println!("    open: {t}");
        }
    }
    for (text, why) in &report.refused {
        println!("  refused {text:?}: {why}");
    }
    let violations = report.violations();
    for v in &violations {
        println!("VIOLATION: {v}");
    }
    let same = digests.windows(2).all(|d| d[0] == d[1]);
    if cli.repeat > 1 {
        println!(
            "{} runs of seed {}: digests {}",
            digests.len(),
            cli.seed,
            if same { "identical" } else { "DIFFER" }
        );
    }
    println!("figure: sim_speed {:.1} x", report.sim_s / wall.max(1e-9));
    if cli.soak_minutes.is_some() {
        soak_figures(&report, "");
        if cli.baseline {
            let mut base = cli.clone();
            base.no_traffic = true;
            eprintln!("[fleet-sim] the same stream without the traffic layer");
            let (r, _) = one_run(&base, cli.agents, cli.seed)?;
            println!("{} (without traffic)", r.summary());
            soak_figures(&r, "_no_traffic");
        }
    }
    println!("figure: missions_completed {} count", report.completed());
    println!("figure: violations {} count", violations.len());
    if let Some(path) = &cli.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let complete = report.completed() == report.missions.len() && report.refused.is_empty();
    let ok = violations.is_empty() && same && (!cli.require_complete || complete);
    if !ok {
        println!("replay: {} --trace", replay(cli, &report));
    }
    Ok(ok)
}

/// The soak's figures of `report`, names ending in `sfx`.
fn soak_figures(report: &Report, sfx: &str) {
    let sent = report.missions.len();
    let failed = report
        .missions
        .iter()
        .filter(|m| m.state == flotilla_protocol::mission::MissionState::Failed)
        .count();
    let open = report
        .missions
        .iter()
        .filter(|m| !m.state.is_terminal())
        .count();
    let tasks: usize = report.missions.iter().map(|m| m.tasks_done).sum();
    let mut reasons: std::collections::BTreeMap<String, usize> = Default::default();
    for m in &report.missions {
        if let Some(r) = &m.reason {
            let short: String = r.split(':').take(2).collect::<Vec<_>>().join(":");
            *reasons.entry(short).or_default() += 1;
        }
    }
    for (r, n) in &reasons {
        println!("  {n} × {r}");
    }
    println!("figure: soak_missions_sent{sfx} {sent} count");
    println!(
        "figure: soak_missions_refused{} {} count",
        sfx,
        report.refused.len()
    );
    println!(
        "figure: soak_completed_pct{} {:.1} %",
        sfx,
        100.0 * report.completed() as f64 / sent.max(1) as f64
    );
    println!("figure: soak_failed{sfx} {failed} count");
    println!("figure: soak_stuck{sfx} {open} count");
    println!(
        "figure: soak_tasks_per_hour{} {:.0} tasks/h",
        sfx,
        tasks as f64 / (report.sim_s / 3600.0)
    );
}
