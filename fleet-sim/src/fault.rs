//! Faults as first-class events of a simulation: what can happen to an
//! agent or a link, when, written and parsed in one plain syntax so that a
//! failing schedule can be pasted back on the command line:
//!
//! ```text
//! 5s kill worker-1          8s restart worker-1        9s restart worker-2 memory
//! 5s freeze leader-1 1.2s   3s cut worker-1 worker-2   6s heal worker-1 worker-2
//! 3s isolate worker-3       7s rejoin worker-3         7s heal-all
//! 4s loss worker-2 0.05     2s mission Pick up the cup and place it on the table
//! 6s bump worker-3          9s release worker-3        2s drop commit all 1
//! ```
//!
//! `cut`/`heal` take two endpoints (an agent id, `world` or `ops`);
//! `isolate` cuts an agent from every other agent and the gateway (it still
//! hears the world, as in the partition test); `loss` sets the loss rate of
//! all of an agent's links; `drop KIND TO N` loses the next N messages of
//! one kind (`commit`, `done`, `cancel`, `tasks`, `bid`, `proposal`,
//! `vote`, `state`, `table_reply`) sent to `TO` (an endpoint, or `all`:
//! every receiver but the sender itself) — the one-shot losses of issue
//! 11, sequence 1. Times are `12s`, `1500ms` or `1.5s`.

use crate::rng::SplitMix64;
use flotilla_protocol::ids::RobotId;
use serde::Serialize;
use std::fmt;
use std::time::Duration;

/// One end of a link, by name.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Peer {
    World,
    Ops,
    Agent(RobotId),
}

impl fmt::Display for Peer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Peer::World => f.write_str("world"),
            Peer::Ops => f.write_str("ops"),
            Peer::Agent(id) => f.write_str(id.as_str()),
        }
    }
}

/// What happens.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Fault {
    /// kill -9: the process is gone, its sockets close.
    Kill(RobotId),
    /// Start a killed agent again: a fresh core (`memory: false`, a new
    /// incarnation that knows nothing) or the one it had (`memory: true`,
    /// as if restored from what it had kept).
    Restart { agent: RobotId, memory: bool },
    /// SIGSTOP for a while, then SIGCONT.
    Freeze { agent: RobotId, pause: Duration },
    /// The link between two endpoints goes silent.
    Cut(Peer, Peer),
    /// The link is back.
    Heal(Peer, Peer),
    /// Cut an agent from every other agent and the gateway.
    Isolate(RobotId),
    /// Heal every link of an agent.
    Rejoin(RobotId),
    /// Heal every link.
    HealAll,
    /// All of an agent's links lose this share of messages.
    Loss { agent: RobotId, rate: f64 },
    /// The next `count` messages of `kind` sent to `to` (None: to anyone
    /// but the sender) are lost.
    Drop {
        kind: String,
        to: Option<Peer>,
        count: u32,
    },
    /// The gateway receives a mission.
    Mission(String),
    /// A person bumps into the robot: the world reports a contact over the
    /// force limit to the agents (not to the checkers: it is staged), so
    /// the robot's guard latches a protective stop.
    Bump(RobotId),
    /// The robot's drive jams (a wheel caught, a cable wound round it):
    /// the world ignores its velocity commands, it can still see, talk,
    /// grip and open doors. Alive and able to think, unable to move.
    Jam(RobotId),
    /// The jam is cleared.
    Unjam(RobotId),
    /// An operator releases the robot's latched stop (`flotilla release`).
    Release(RobotId),
}

/// An agent named `busy` in a fault is chosen when the fault fires: the
/// first running agent (fleet order) executing a task then. A later
/// `unjam busy`, `rejoin busy` or `restart busy` names the agent the last
/// `busy` fault chose. With nobody busy the fault does nothing. The
/// report records the agent chosen.
pub const BUSY: &str = "busy";

impl Fault {
    /// The agent this fault names, if it names exactly one.
    pub fn agent(&self) -> Option<RobotId> {
        self.clone().agent_mut().cloned()
    }

    /// The same fault naming `to` instead of its agent.
    pub fn with_agent(&self, to: RobotId) -> Fault {
        let mut f = self.clone();
        if let Some(a) = f.agent_mut() {
            *a = to;
        }
        f
    }

    fn agent_mut(&mut self) -> Option<&mut RobotId> {
        match self {
            Fault::Kill(a)
            | Fault::Restart { agent: a, .. }
            | Fault::Freeze { agent: a, .. }
            | Fault::Isolate(a)
            | Fault::Rejoin(a)
            | Fault::Bump(a)
            | Fault::Release(a)
            | Fault::Jam(a)
            | Fault::Unjam(a)
            | Fault::Loss { agent: a, .. } => Some(a),
            _ => None,
        }
    }

    /// Whether this fault undoes an earlier one (its `busy` is the agent
    /// chosen before, not one chosen now).
    pub fn undoes(&self) -> bool {
        matches!(
            self,
            Fault::Unjam(_) | Fault::Rejoin(_) | Fault::Restart { .. } | Fault::Release(_)
        )
    }
}

/// A fault at a time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultEvent {
    pub at: Duration,
    pub fault: Fault,
}

/// A schedule that cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("fault {index} ({text:?}): {why}")]
pub struct FaultError {
    pub index: usize,
    pub text: String,
    pub why: String,
}

fn fmt_secs(d: Duration) -> String {
    let ms = d.as_millis();
    if ms.is_multiple_of(1000) {
        format!("{}s", ms / 1000)
    } else {
        format!("{ms}ms")
    }
}

impl fmt::Display for FaultEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ", fmt_secs(self.at))?;
        match &self.fault {
            Fault::Kill(a) => write!(f, "kill {a}"),
            Fault::Restart { agent, memory } => {
                write!(f, "restart {agent}{}", if *memory { " memory" } else { "" })
            }
            Fault::Freeze { agent, pause } => write!(f, "freeze {agent} {}", fmt_secs(*pause)),
            Fault::Cut(a, b) => write!(f, "cut {a} {b}"),
            Fault::Heal(a, b) => write!(f, "heal {a} {b}"),
            Fault::Isolate(a) => write!(f, "isolate {a}"),
            Fault::Rejoin(a) => write!(f, "rejoin {a}"),
            Fault::HealAll => f.write_str("heal-all"),
            Fault::Loss { agent, rate } => write!(f, "loss {agent} {rate}"),
            Fault::Drop { kind, to, count } => match to {
                Some(p) => write!(f, "drop {kind} {p} {count}"),
                None => write!(f, "drop {kind} all {count}"),
            },
            Fault::Mission(t) => write!(f, "mission {t}"),
            Fault::Bump(a) => write!(f, "bump {a}"),
            Fault::Release(a) => write!(f, "release {a}"),
            Fault::Jam(a) => write!(f, "jam {a}"),
            Fault::Unjam(a) => write!(f, "unjam {a}"),
        }
    }
}

/// Parses `12s`, `1500ms`, `1.5s`.
pub fn parse_duration(s: &str) -> Result<Duration, String> {
    let bad = || format!("{s:?} is not a time (write 12s, 1500ms or 1.5s)");
    let (num, scale) = if let Some(n) = s.strip_suffix("ms") {
        (n, 0.001)
    } else if let Some(n) = s.strip_suffix('s') {
        (n, 1.0)
    } else {
        return Err(bad());
    };
    let v: f64 = num.parse().map_err(|_| bad())?;
    if !v.is_finite() || !(0.0..=1.0e6).contains(&v) {
        return Err(bad());
    }
    Ok(Duration::from_secs_f64(v * scale))
}

/// The message kinds a `drop` fault may name.
pub const DROP_KINDS: [&str; 9] = [
    "commit",
    "done",
    "cancel",
    "tasks",
    "bid",
    "proposal",
    "vote",
    "state",
    "table_reply",
];

fn robot(s: &str) -> Result<RobotId, String> {
    RobotId::new(s.to_string()).map_err(|e| format!("{s:?}: {e}"))
}

fn peer(s: &str) -> Result<Peer, String> {
    match s {
        "world" => Ok(Peer::World),
        "ops" | "gateway" => Ok(Peer::Ops),
        _ => robot(s).map(Peer::Agent),
    }
}

fn parse_one(text: &str) -> Result<FaultEvent, String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let (Some(at), Some(verb)) = (words.first(), words.get(1)) else {
        return Err("write a time and a fault, e.g. \"5s kill worker-1\"".into());
    };
    let at = parse_duration(at)?;
    let args = &words[2..];
    let need = |n: usize| {
        if args.len() == n {
            Ok(())
        } else {
            Err(format!("{verb} takes {n} argument(s), got {}", args.len()))
        }
    };
    let fault = match *verb {
        "kill" => {
            need(1)?;
            Fault::Kill(robot(args[0])?)
        }
        "restart" => {
            let memory = match args.get(1) {
                None => false,
                Some(&"memory") => true,
                Some(w) => return Err(format!("restart takes an agent and optionally \"memory\", not {w:?}")),
            };
            if args.is_empty() || args.len() > 2 {
                return Err("restart takes an agent and optionally \"memory\"".into());
            }
            Fault::Restart {
                agent: robot(args[0])?,
                memory,
            }
        }
        "freeze" => {
            need(2)?;
            Fault::Freeze {
                agent: robot(args[0])?,
                pause: parse_duration(args[1])?,
            }
        }
        "cut" => {
            need(2)?;
            Fault::Cut(peer(args[0])?, peer(args[1])?)
        }
        "heal" => {
            need(2)?;
            Fault::Heal(peer(args[0])?, peer(args[1])?)
        }
        "isolate" => {
            need(1)?;
            Fault::Isolate(robot(args[0])?)
        }
        "rejoin" => {
            need(1)?;
            Fault::Rejoin(robot(args[0])?)
        }
        "heal-all" => {
            need(0)?;
            Fault::HealAll
        }
        "loss" => {
            need(2)?;
            let rate: f64 = args[1]
                .parse()
                .ok()
                .filter(|r: &f64| (0.0..=1.0).contains(r))
                .ok_or_else(|| format!("loss rate {:?} must be within 0..=1", args[1]))?;
            Fault::Loss {
                agent: robot(args[0])?,
                rate,
            }
        }
        "drop" => {
            need(3)?;
            if !DROP_KINDS.contains(&args[0]) {
                return Err(format!(
                    "drop: unknown message kind {:?} (one of {})",
                    args[0],
                    DROP_KINDS.join(", ")
                ));
            }
            let count: u32 = args[2]
                .parse()
                .ok()
                .filter(|n| *n > 0)
                .ok_or_else(|| format!("drop: {:?} is not a count of messages", args[2]))?;
            Fault::Drop {
                kind: args[0].to_string(),
                to: if args[1] == "all" { None } else { Some(peer(args[1])?) },
                count,
            }
        }
        "bump" => {
            need(1)?;
            Fault::Bump(robot(args[0])?)
        }
        "release" => {
            need(1)?;
            Fault::Release(robot(args[0])?)
        }
        "jam" => {
            need(1)?;
            Fault::Jam(robot(args[0])?)
        }
        "unjam" => {
            need(1)?;
            Fault::Unjam(robot(args[0])?)
        }
        "mission" => {
            if args.is_empty() {
                return Err("mission takes its text".into());
            }
            Fault::Mission(args.join(" "))
        }
        other => {
            return Err(format!(
                "unknown fault {other:?}: kill, restart, freeze, cut, heal, isolate, rejoin, heal-all, loss, drop, bump, release, jam, unjam, mission"
            ))
        }
    };
    Ok(FaultEvent { at, fault })
}

/// Parses a schedule: faults separated by `;` or new lines, sorted by time
/// (stable, so faults at one time keep their order).
pub fn parse_schedule(text: &str) -> Result<Vec<FaultEvent>, FaultError> {
    let mut out = Vec::new();
    for (index, part) in text
        .split([';', '\n'])
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .enumerate()
    {
        let ev = parse_one(part).map_err(|why| FaultError {
            index: index + 1,
            text: part.to_string(),
            why,
        })?;
        out.push(ev);
    }
    out.sort_by_key(|e| e.at);
    Ok(out)
}

/// Writes a schedule back in the syntax [`parse_schedule`] reads.
pub fn format_schedule(events: &[FaultEvent]) -> String {
    events
        .iter()
        .map(|e| e.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

/// A seeded random schedule over `agents` between `from` and `to`:
/// `n` faults drawn from kill → restart (fresh, 1–3 s later), freeze for
/// 0.8–1.6 s (straddling a 1 s lease), a 1.5 s single-pair cut, and an
/// isolation healed 2 s later. Never more than one agent down at once, so
/// the fleet keeps its quorum.
pub fn random_schedule(
    rng: &mut SplitMix64,
    agents: &[RobotId],
    from: Duration,
    to: Duration,
    n: usize,
) -> Vec<FaultEvent> {
    let mut out = Vec::new();
    if agents.len() < 2 || to <= from || n == 0 {
        return out;
    }
    let span = (to - from).as_secs_f64();
    let slot = span / n as f64;
    for k in 0..n {
        let at = from + Duration::from_secs_f64(slot * k as f64 + slot * 0.1);
        let a = agents[rng.below(agents.len() as u64) as usize].clone();
        let mut b = agents[rng.below(agents.len() as u64) as usize].clone();
        if b == a {
            b = agents[(agents.iter().position(|x| x == &a).unwrap_or(0) + 1) % agents.len()]
                .clone();
        }
        let budget = slot * 0.8;
        match rng.below(4) {
            0 => {
                let back = (1.0 + 2.0 * rng.unit()).min(budget);
                out.push(FaultEvent {
                    at,
                    fault: Fault::Kill(a.clone()),
                });
                out.push(FaultEvent {
                    at: at + Duration::from_secs_f64(back),
                    fault: Fault::Restart {
                        agent: a,
                        memory: false,
                    },
                });
            }
            1 => out.push(FaultEvent {
                at,
                fault: Fault::Freeze {
                    agent: a,
                    pause: Duration::from_millis(800 + rng.below(801)),
                },
            }),
            2 => {
                out.push(FaultEvent {
                    at,
                    fault: Fault::Cut(Peer::Agent(a.clone()), Peer::Agent(b.clone())),
                });
                out.push(FaultEvent {
                    at: at + Duration::from_secs_f64(1.5f64.min(budget)),
                    fault: Fault::Heal(Peer::Agent(a), Peer::Agent(b)),
                });
            }
            _ => {
                out.push(FaultEvent {
                    at,
                    fault: Fault::Isolate(a.clone()),
                });
                out.push(FaultEvent {
                    at: at + Duration::from_secs_f64(2.0f64.min(budget)),
                    fault: Fault::Rejoin(a),
                });
            }
        }
    }
    // Whole milliseconds, so the schedule's text replays it exactly.
    for e in &mut out {
        e.at = Duration::from_millis(u64::try_from(e.at.as_millis()).unwrap_or(u64::MAX));
    }
    out.sort_by_key(|e| e.at);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schedule_round_trips_through_its_text() {
        let text = "5s kill worker-1; 8s restart worker-1; 9s restart worker-2 memory; 1500ms freeze leader-1 1200ms; 3s cut worker-1 world; 6s heal worker-1 world; 3s isolate worker-3; 7s rejoin worker-3; 7s heal-all; 4s loss worker-2 0.05; 2s mission Go to the kitchen; 6s bump worker-3; 9s release worker-3; 2s drop commit all 1; 3s drop done worker-2 2";
        let s = parse_schedule(text).unwrap();
        assert_eq!(s.len(), 15);
        assert_eq!(s[0].at, Duration::from_millis(1500), "sorted by time");
        let again = parse_schedule(&format_schedule(&s)).unwrap();
        assert_eq!(s, again);
    }

    #[test]
    fn bad_faults_say_which_and_why() {
        let e = parse_schedule("5s kill worker-1; 6s explode worker-2").unwrap_err();
        assert_eq!(e.index, 2);
        assert!(e.why.contains("unknown fault"), "{e}");
        let e = parse_schedule("soon kill worker-1").unwrap_err();
        assert!(e.why.contains("not a time"), "{e}");
        let e = parse_schedule("1s loss worker-1 2").unwrap_err();
        assert!(e.why.contains("0..=1"), "{e}");
        let e = parse_schedule("1s freeze worker-1").unwrap_err();
        assert!(e.why.contains("2 argument"), "{e}");
        let e = parse_schedule("1s drop telegram all 1").unwrap_err();
        assert!(e.why.contains("unknown message kind"), "{e}");
    }

    #[test]
    fn random_schedules_repeat_per_seed() {
        let agents: Vec<RobotId> = ["a-1", "a-2", "a-3"]
            .iter()
            .map(|s| RobotId::new(s.to_string()).unwrap())
            .collect();
        let s = |seed| {
            random_schedule(
                &mut SplitMix64::new(seed),
                &agents,
                Duration::from_secs(2),
                Duration::from_secs(30),
                6,
            )
        };
        assert_eq!(s(4), s(4));
        assert_eq!(
            parse_schedule(&format_schedule(&s(4))).unwrap(),
            s(4),
            "text replays"
        );
        assert_ne!(s(4), s(5));
        assert!(s(4).len() >= 6);
    }
}
