//! The fault sequences of issue 11, each a seeded schedule run against the
//! same dependent missions, so that one command (`fleet-sim --sequences
//! --seeds N`) replays every sequence across hundreds of seeds. The seed
//! picks the victim and the moment as well as the network's randomness;
//! a run passes when the world's record shows no violation, every mission
//! completed and the replicas agree (the checks of [`crate::Report`]).

use crate::fault::{format_schedule, random_schedule, Fault, FaultEvent};
use crate::rng::SplitMix64;
use crate::{FleetSim, Report, SimConfig, SimError};
use flotilla_protocol::ids::RobotId;
use std::time::Duration;

/// The missions every sequence runs: one navigation, one dependent
/// four-task carry across the warehouse, one inspection (warehouse words).
pub const MISSIONS: [&str; 3] = [
    "Go to the kitchen",
    "Pick up the blue cup and place it at the packing station",
    "Inspect the inspection bay",
];

/// Simulated seconds a sequence's missions get to finish.
pub const DEADLINE_S: f64 = 300.0;

/// One sequence: a name, what it does, and its schedule for a seed.
pub struct Sequence {
    pub name: &'static str,
    pub what: &'static str,
    /// The faults for this seed over these agents (the first is the
    /// proposer of a fresh fleet).
    pub faults: fn(&mut SplitMix64, &[RobotId]) -> Vec<FaultEvent>,
}

fn at(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}

/// The agent executing a task when the fault fires ([`crate::fault::BUSY`]).
fn busy() -> RobotId {
    RobotId::new(crate::fault::BUSY).expect("\"busy\" is a valid id")
}

fn ev(t: f64, fault: Fault) -> FaultEvent {
    FaultEvent { at: at(t), fault }
}

fn drop_kind(kind: &str, rng: &mut SplitMix64) -> Vec<FaultEvent> {
    // Armed at a seeded moment in the first missions' rounds.
    let t = f64::from(rng.range(0.0, 3.0));
    vec![ev(
        t,
        Fault::Drop {
            kind: kind.to_string(),
            to: None,
            count: 8,
        },
    )]
}

/// Every sequence, in the order.
pub fn all() -> Vec<Sequence> {
    vec![
        Sequence {
            name: "lost-commit",
            what: "a commit's 8 copies lost (sequence 1)",
            faults: |rng, _| drop_kind("commit", rng),
        },
        Sequence {
            name: "lost-done",
            what: "a Done's 8 copies lost (sequences 1, 2)",
            faults: |rng, _| drop_kind("done", rng),
        },
        Sequence {
            name: "loss-5pct",
            what: "every link loses 5 % for the whole run (sequence 1)",
            faults: |_, agents| {
                agents
                    .iter()
                    .map(|a| {
                        ev(
                            0.0,
                            Fault::Loss {
                                agent: a.clone(),
                                rate: 0.05,
                            },
                        )
                    })
                    .collect()
            },
        },
        Sequence {
            name: "cut-executor",
            what: "an executing agent isolated for 1.5 s at a seeded moment, twice (sequence 2)",
            faults: |rng, _| {
                let mut out = Vec::new();
                let mut t = 1.0;
                for _ in 0..2 {
                    t += f64::from(rng.range(1.0, 20.0));
                    out.push(ev(t, Fault::Isolate(busy())));
                    out.push(ev(t + 1.5, Fault::Rejoin(busy())));
                    t += 1.5;
                }
                out
            },
        },
        Sequence {
            name: "restart-proposer",
            what: "the proposer killed and restarted fresh 1.2 s later (sequence 3)",
            faults: |rng, agents| {
                let p = agents[0].clone();
                let t = f64::from(rng.range(1.0, 20.0));
                vec![
                    ev(t, Fault::Kill(p.clone())),
                    ev(
                        t + 1.2,
                        Fault::Restart {
                            agent: p,
                            memory: false,
                        },
                    ),
                ]
            },
        },
        Sequence {
            name: "jammed",
            what: "an executing agent's drive jams for 90 s, past the 60 s progress lease (sequence 4)",
            faults: |rng, _| {
                let t = f64::from(rng.range(2.0, 30.0));
                vec![ev(t, Fault::Jam(busy())), ev(t + 90.0, Fault::Unjam(busy()))]
            },
        },
        Sequence {
            name: "paused-proposer",
            what: "the proposer frozen 0.8–1.6 s, straddling the lease (sequence 5)",
            faults: |rng, agents| {
                let t = f64::from(rng.range(1.0, 20.0));
                let pause = at(f64::from(rng.range(0.8, 1.6)));
                vec![ev(
                    t,
                    Fault::Freeze {
                        agent: agents[0].clone(),
                        pause,
                    },
                )]
            },
        },
        Sequence {
            name: "fleet-restart",
            what: "all agents killed and restarted fresh 2 s later (sequence 6)",
            faults: |rng, agents| {
                let t = f64::from(rng.range(4.0, 40.0));
                let mut out: Vec<FaultEvent> = agents
                    .iter()
                    .map(|a| ev(t, Fault::Kill(a.clone())))
                    .collect();
                out.extend(agents.iter().map(|a| {
                    ev(
                        t + 2.0,
                        Fault::Restart {
                            agent: a.clone(),
                            memory: false,
                        },
                    )
                }));
                out
            },
        },
        Sequence {
            name: "random",
            what: "8 seeded kills/restarts, freezes, cuts and isolations",
            faults: |rng, agents| random_schedule(rng, agents, at(3.0), at(60.0), 8),
        },
    ]
}

/// The sequence named `name`.
pub fn named(name: &str) -> Option<Sequence> {
    all().into_iter().find(|s| s.name == name)
}

/// The schedule of `seq` for `seed`, as `--faults` text (to replay it).
pub fn schedule(seq: &Sequence, seed: u64, agents: &[RobotId]) -> (Vec<FaultEvent>, String) {
    let mut rng = SplitMix64::new(seed ^ 0x5E0_0E4C);
    let mut events = (seq.faults)(&mut rng, agents);
    events.sort_by_key(|e| e.at);
    let text = format_schedule(&events);
    (events, text)
}

/// One run of `seq` on `cfg` (its seed decides the schedule): the missions
/// of [`MISSIONS`], run until they are all finished or [`DEADLINE_S`].
/// Returns the report and the schedule as `--faults` text.
pub fn run(cfg: SimConfig, seq: &Sequence) -> Result<(Report, String), SimError> {
    let agents: Vec<RobotId> = cfg.fleet.agents.iter().map(|a| a.id.clone()).collect();
    let (events, text) = schedule(seq, cfg.seed, &agents);
    let mut sim = FleetSim::new(cfg)?;
    for (k, m) in MISSIONS.iter().enumerate() {
        sim.mission_at(Duration::from_millis(500 + 100 * k as u64), m);
    }
    sim.schedule(events)?;
    sim.run_until_done(at(DEADLINE_S), at(3.0));
    Ok((sim.report(), text))
}

/// Why a sequence's run failed (`None`: it passed): a violation, a
/// mission not completed, a mission refused.
pub fn verdict(r: &Report) -> Option<String> {
    if let Some(v) = r.violations().into_iter().next() {
        return Some(v);
    }
    if let Some(m) = r
        .missions
        .iter()
        .find(|m| m.state != flotilla_protocol::mission::MissionState::Completed)
    {
        return Some(format!(
            "mission {:?} {}{}",
            m.text,
            m.state,
            m.reason
                .as_deref()
                .map(|r| format!(": {r}"))
                .unwrap_or_default()
        ));
    }
    if let Some((text, why)) = r.refused.first() {
        return Some(format!("mission {text:?} refused: {why}"));
    }
    if r.missions.len() != MISSIONS.len() {
        return Some(format!(
            "{} of {} missions sent",
            r.missions.len(),
            MISSIONS.len()
        ));
    }
    None
}
