//! The simulated network: which endpoints exist ([`Endpoint`]), how each
//! link behaves ([`LinkConfig`]: delay, jitter — which reorders —, loss,
//! duplication) and which links are cut. It decides, for every message
//! sent, whether and when copies arrive; the simulation keeps the agenda.
//! All randomness comes from the seeded [`SplitMix64`] it is given.
//!
//! The model follows what the fleet sees over Zenoh on loopback (BRIEF.md:
//! peer-to-peer pub/sub p50 34 µs, p99 49 µs): by default a link delays
//! 60 µs ± 40 µs and loses nothing. A put a process makes reaches its own
//! subscribers too (Zenoh's local delivery), so self-delivery exists and is
//! never lost or cut. A cut link delivers nothing, including what was in
//! flight when it was cut (a pulled cable).

use crate::rng::SplitMix64;
use flotilla_agent::clock::Time;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::time::Duration;

/// One process of the simulated fleet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Endpoint {
    /// The shared world (sim-world).
    World,
    /// The mission gateway and operators.
    Ops,
    /// Agent number `i` (its index in the fleet file).
    Agent(usize),
}

impl fmt::Display for Endpoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Endpoint::World => f.write_str("world"),
            Endpoint::Ops => f.write_str("ops"),
            Endpoint::Agent(i) => write!(f, "agent#{i}"),
        }
    }
}

/// How one link behaves (both directions).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinkConfig {
    /// Least one-way delay.
    pub delay: Duration,
    /// Extra delay, uniform in [0, jitter): messages sent close together
    /// can arrive out of order.
    pub jitter: Duration,
    /// Probability that a message is lost.
    pub loss: f64,
    /// Probability that a message arrives twice.
    pub duplicate: f64,
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            delay: Duration::from_micros(40),
            jitter: Duration::from_micros(40),
            loss: 0.0,
            duplicate: 0.0,
        }
    }
}

/// Counters of what the network did.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct NetStats {
    pub sent: u64,
    pub delivered: u64,
    pub lost: u64,
    pub duplicated: u64,
    /// Dropped because the link was cut (at send or while in flight).
    pub cut: u64,
}

fn pair(a: Endpoint, b: Endpoint) -> (Endpoint, Endpoint) {
    if a <= b {
        (a, b)
    } else {
        (b, a)
    }
}

/// The network between the endpoints.
#[derive(Debug, Clone)]
pub struct Net {
    rng: SplitMix64,
    default: LinkConfig,
    links: BTreeMap<(Endpoint, Endpoint), LinkConfig>,
    /// Cut links and when (a generation counter, so a notice scheduled for
    /// one cut is void after a heal).
    cut: BTreeMap<(Endpoint, Endpoint), u64>,
    generation: u64,
    pub stats: NetStats,
}

impl Net {
    pub fn new(rng: SplitMix64, default: LinkConfig) -> Net {
        Net {
            rng,
            default,
            links: BTreeMap::new(),
            cut: BTreeMap::new(),
            generation: 0,
            stats: NetStats::default(),
        }
    }

    /// The link between `a` and `b` behaves as `cfg` from now on.
    pub fn set_link(&mut self, a: Endpoint, b: Endpoint, cfg: LinkConfig) {
        self.links.insert(pair(a, b), cfg);
    }

    pub fn link(&self, a: Endpoint, b: Endpoint) -> LinkConfig {
        self.links.get(&pair(a, b)).copied().unwrap_or(self.default)
    }

    /// Cuts the link; returns the cut's generation (None if already cut).
    pub fn cut(&mut self, a: Endpoint, b: Endpoint) -> Option<u64> {
        if a == b || self.cut.contains_key(&pair(a, b)) {
            return None;
        }
        self.generation += 1;
        self.cut.insert(pair(a, b), self.generation);
        Some(self.generation)
    }

    /// Heals the link; returns whether it was cut.
    pub fn heal(&mut self, a: Endpoint, b: Endpoint) -> bool {
        self.cut.remove(&pair(a, b)).is_some()
    }

    /// Whether the link is cut (under generation `g`, if given).
    pub fn is_cut(&self, a: Endpoint, b: Endpoint, g: Option<u64>) -> bool {
        match (self.cut.get(&pair(a, b)), g) {
            (None, _) => false,
            (Some(_), None) => true,
            (Some(c), Some(g)) => *c == g,
        }
    }

    /// Every cut link.
    pub fn cuts(&self) -> BTreeSet<(Endpoint, Endpoint)> {
        self.cut.keys().copied().collect()
    }

    /// When the copies of a message sent now from `from` to `to` arrive
    /// (none: lost or cut; two: duplicated). Self-delivery is immediate
    /// but for a microsecond, and never fails.
    pub fn send(&mut self, now: Time, from: Endpoint, to: Endpoint) -> Vec<Time> {
        self.stats.sent += 1;
        if from == to {
            return vec![now + Duration::from_micros(1)];
        }
        if self.is_cut(from, to, None) {
            self.stats.cut += 1;
            return Vec::new();
        }
        let cfg = self.link(from, to);
        if self.rng.chance(cfg.loss) {
            self.stats.lost += 1;
            return Vec::new();
        }
        let mut out = vec![now + self.delay(&cfg)];
        if self.rng.chance(cfg.duplicate) {
            self.stats.duplicated += 1;
            out.push(now + self.delay(&cfg));
        }
        out
    }

    fn delay(&mut self, cfg: &LinkConfig) -> Duration {
        let j = u64::try_from(cfg.jitter.as_micros()).unwrap_or(u64::MAX);
        cfg.delay + Duration::from_micros(self.rng.below(j))
    }

    /// A copy is about to be delivered: false (and counted) if its link
    /// was cut while it was in flight.
    pub fn arrives(&mut self, from: Endpoint, to: Endpoint) -> bool {
        if from != to && self.is_cut(from, to, None) {
            self.stats.cut += 1;
            return false;
        }
        self.stats.delivered += 1;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cut_links_deliver_nothing_and_heal() {
        let mut n = Net::new(SplitMix64::new(1), LinkConfig::default());
        let (a, b) = (Endpoint::Agent(0), Endpoint::Agent(1));
        let t = Time::from_millis(10);
        assert_eq!(n.send(t, a, b).len(), 1);
        let g = n.cut(b, a).expect("cut");
        assert!(n.is_cut(a, b, Some(g)));
        assert!(n.send(t, a, b).is_empty());
        assert!(!n.arrives(a, b), "in flight when cut");
        assert_eq!(n.send(t, a, a).len(), 1, "self-delivery");
        assert!(n.heal(a, b));
        assert!(!n.is_cut(a, b, Some(g)));
        assert_eq!(n.send(t, a, b).len(), 1);
    }

    #[test]
    fn loss_and_duplication_follow_their_rates() {
        let cfg = LinkConfig {
            loss: 0.2,
            duplicate: 0.1,
            ..LinkConfig::default()
        };
        let mut n = Net::new(SplitMix64::new(3), cfg);
        let mut copies = 0;
        for i in 0..10_000 {
            copies += n
                .send(Time::from_micros(i), Endpoint::Ops, Endpoint::Agent(0))
                .len();
        }
        let lost = n.stats.lost as f64 / 10_000.0;
        assert!((0.17..0.23).contains(&lost), "{lost}");
        let dup = n.stats.duplicated as f64 / 8_000.0;
        assert!((0.07..0.13).contains(&dup), "{dup}");
        assert_eq!(copies as u64, 10_000 - n.stats.lost + n.stats.duplicated);
    }
}
