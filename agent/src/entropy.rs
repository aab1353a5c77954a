//! Anti-entropy for the task table (issue 11, sequence 1): every agent
//! advertises its table's digest in its state; when a peer's digest stays
//! different from this agent's for [`DIFFER_FOR`], this agent pulls that
//! peer's table and merges it (the merge is a join, [`crate::table`]). The
//! peer sees the same difference and pulls this agent's table, so each
//! side's newer entries reach the other: the push is the peer's pull. A
//! commit, Done or cancel that one replica missed is thus learnt within
//! about a second and a half, whoever missed it — the assignee itself
//! included. Plain logic: told the time and the digests, no I/O.

use crate::clock::Time;
use flotilla_protocol::ids::RobotId;
use std::collections::BTreeMap;
use std::time::Duration;

/// How long a peer's digest must stay different before a pull: long
/// enough that a commit still on its way (milliseconds) never triggers
/// one, short enough that a lost one is repaired before a person waits.
pub const DIFFER_FOR: Duration = Duration::from_millis(1000);

/// At most one pull from a peer this often, while the difference lasts.
pub const PULL_EVERY: Duration = Duration::from_millis(2000);

/// What this agent knows of each peer's digest.
#[derive(Debug, Clone, Default)]
pub struct AntiEntropy {
    peers: BTreeMap<RobotId, Track>,
    pulls: u64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Track {
    /// Since when every digest heard from the peer differed from ours.
    differs_since: Option<Time>,
    /// The last pull from the peer.
    pulled: Option<Time>,
}

impl AntiEntropy {
    /// Nothing heard yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// `peer` advertised `theirs` while this agent's digest is `mine`.
    /// True: pull `peer`'s table now.
    pub fn on_digest(&mut self, peer: &RobotId, theirs: u64, mine: u64, now: Time) -> bool {
        let t = self.peers.entry(peer.clone()).or_default();
        if theirs == mine {
            t.differs_since = None;
            return false;
        }
        let since = *t.differs_since.get_or_insert(now);
        if now.since(since) < DIFFER_FOR || t.pulled.is_some_and(|p| now.since(p) < PULL_EVERY) {
            return false;
        }
        t.pulled = Some(now);
        self.pulls += 1;
        true
    }

    /// `peer` is gone: a rejoining incarnation starts afresh.
    pub fn forget(&mut self, peer: &RobotId) {
        self.peers.remove(peer);
    }

    /// Pulls asked for so far (a figure of the simulation's report).
    pub fn pulls(&self) -> u64 {
        self.pulls
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(ms: u64) -> Time {
        Time::from_millis(ms)
    }

    /// A difference shorter than DIFFER_FOR (a commit on its way) pulls
    /// nothing; one that lasts pulls once, then at most every PULL_EVERY;
    /// equal digests in between start the wait again.
    #[test]
    fn only_a_lasting_difference_pulls_and_not_too_often() {
        let p = RobotId::new("worker-2").unwrap();
        let mut ae = AntiEntropy::new();
        let mut pulls = Vec::new();
        // 100 ms states: different for 0.5 s, equal, then different for good.
        for k in 0..60u64 {
            let ms = k * 100;
            let theirs = if (5..8).contains(&k) { 1 } else { 2 };
            let theirs = if k < 5 {
                1 + u64::from(k % 2 == 0)
            } else {
                theirs
            };
            if ae.on_digest(&p, theirs, 1, at(ms)) {
                pulls.push(ms);
            }
        }
        // Equal from 0.5 to 0.7 s; different from 0.8 s on: pulls at
        // 1.8 s, 3.8 s, 5.8 s.
        assert_eq!(pulls, vec![1800, 3800, 5800]);
        assert_eq!(ae.pulls(), 3);
        // Equal digests never pull.
        let mut calm = AntiEntropy::new();
        assert!((0..100).all(|k| !calm.on_digest(&p, 7, 7, at(k * 100))));
    }
}
