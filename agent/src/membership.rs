//! Membership and sight: who is live (liveliness tokens), whose state was
//! heard within the sight window, whether this agent sees a quorum, who
//! proposes, and the re-sync an agent owes the fleet after it regains
//! sight of a quorum or its control loop stalled. Plain logic, clock
//! passed in.

use crate::clock::Time;
use crate::config::FleetConfig;
use crate::consensus;
use flotilla_protocol::ids::RobotId;
use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;

/// A re-sync still unanswered after this is asked for again.
pub const RESYNC_RETRY: Duration = Duration::from_secs(1);

/// What a control tick learns from [`Membership::check_sight`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sight {
    /// A quorum's states were heard within the sight window.
    pub sees_quorum: bool,
    /// Ask the peers for their tables now.
    pub sync: bool,
    /// The loop had stalled for longer than the sight window.
    pub stalled: bool,
}

/// One agent's view of the membership.
#[derive(Debug, Clone)]
pub struct Membership {
    me: RobotId,
    fleet: FleetConfig,
    /// Each member's vote weight (lookups on every message and tick).
    weights: BTreeMap<RobotId, f64>,
    total_weight: f64,
    /// Weight of `live`, kept as it changes.
    live_weight: f64,
    order: Vec<RobotId>,
    sight_window: Duration,
    live: BTreeSet<RobotId>,
    last_heard: BTreeMap<RobotId, Time>,
    /// Whether the last tick saw a quorum.
    had_sight: bool,
    /// When the control half of the last tick ran.
    last_exec: Option<Time>,
    /// Since when a table re-sync has been awaited (after regaining
    /// sight), and the peers whose tables were merged since: the agent
    /// holds still until those peers and itself weigh a quorum, so a commit
    /// it missed while frozen or cut off fences it first. One peer is not
    /// enough: a peer cut off on the same side of a partition is as stale
    /// as this agent, and only a quorum's tables are sure to meet the side
    /// that could commit.
    resync: Option<(Time, BTreeSet<RobotId>)>,
}

impl Membership {
    /// `me` alone is live.
    pub fn new(me: RobotId, fleet: FleetConfig, sight_window: Duration) -> Membership {
        let order = fleet.proposer_order();
        let weights: BTreeMap<RobotId, f64> = fleet
            .agents
            .iter()
            .map(|a| (a.id.clone(), a.weight()))
            .collect();
        let mut live = BTreeSet::new();
        live.insert(me.clone());
        Membership {
            total_weight: fleet.total_weight(),
            live_weight: weights.get(&me).copied().unwrap_or(0.0),
            weights,
            me,
            fleet,
            order,
            sight_window,
            live,
            last_heard: BTreeMap::new(),
            had_sight: false,
            last_exec: None,
            resync: None,
        }
    }

    pub fn fleet(&self) -> &FleetConfig {
        &self.fleet
    }

    /// Whether `id` is in the fleet file.
    pub fn is_member(&self, id: &RobotId) -> bool {
        self.weights.contains_key(id)
    }

    /// The live set (liveliness tokens seen), this agent included.
    pub fn live(&self) -> &BTreeSet<RobotId> {
        &self.live
    }

    /// A liveliness token appeared (`up`) or vanished; returns true when a
    /// peer left.
    pub fn on_alive(&mut self, id: RobotId, up: bool) -> bool {
        if id == self.me {
            return false;
        }
        let w = self.weights.get(&id).copied().unwrap_or(0.0);
        if up {
            if self.live.insert(id) {
                self.live_weight += w;
            }
            false
        } else {
            let gone = self.live.remove(&id);
            if gone {
                self.live_weight -= w;
            }
            gone
        }
    }

    /// A peer's state arrived at `now`.
    pub fn on_peer_state(&mut self, id: &RobotId, now: Time) {
        if *id != self.me && self.is_member(id) {
            self.last_heard.insert(id.clone(), now);
        }
    }

    /// Peer `from`'s table was merged: the re-sync is answered once the
    /// peers merged since it began and this agent weigh a quorum.
    pub fn on_table_merged(&mut self, from: &RobotId) {
        let Some((_, merged)) = self.resync.as_mut() else {
            return;
        };
        if *from != self.me && self.weights.contains_key(from) {
            merged.insert(from.clone());
        }
        let mine = self.weights.get(&self.me).copied().unwrap_or(0.0);
        let w = mine
            + merged
                .iter()
                .filter_map(|id| self.weights.get(id))
                .sum::<f64>();
        if consensus::membership_quorum(w, self.total_weight) {
            self.resync = None;
        }
    }

    /// Whether a re-sync is still awaited.
    pub fn resyncing(&self) -> bool {
        self.resync.is_some()
    }

    /// The live membership holds a quorum of the fleet's weight.
    pub fn has_quorum(&self) -> bool {
        consensus::membership_quorum(self.live_weight, self.total_weight)
    }

    /// Peers heard from within the sight window, plus this agent, hold a
    /// quorum.
    pub fn sees_quorum(&self, now: Time) -> bool {
        let mine = self.weights.get(&self.me).copied().unwrap_or(0.0);
        let w = mine
            + self
                .last_heard
                .iter()
                .filter(|(id, t)| {
                    *id != &self.me
                        && now.since(**t) <= self.sight_window
                        && self.live.contains(*id)
                })
                .filter_map(|(id, _)| self.weights.get(id))
                .sum::<f64>();
        consensus::membership_quorum(w, self.total_weight)
    }

    /// The first live agent in the proposer order.
    pub fn proposer(&self) -> Option<RobotId> {
        consensus::proposer(&self.order, &self.live)
    }

    /// True when the control loop has not run for longer than the sight
    /// window (the process was frozen or starved): what it last knew may
    /// be stale, so it neither claims its task nor moves until re-synced.
    pub fn stalled(&self, now: Time) -> bool {
        self.last_exec
            .is_some_and(|t| now.since(t) > self.sight_window)
    }

    /// The sight check of a control tick at `now`: a stalled loop counts
    /// as lost sight; regaining sight of a quorum starts a re-sync (and an
    /// unanswered one is asked again every [`RESYNC_RETRY`]).
    pub fn check_sight(&mut self, now: Time) -> Sight {
        let sees_quorum = self.sees_quorum(now);
        let stalled = self.stalled(now);
        if stalled {
            self.had_sight = false;
        }
        self.last_exec = Some(now);
        let mut sync = false;
        if sees_quorum && !self.had_sight {
            self.resync = Some((now, BTreeSet::new()));
            sync = true;
        } else if let Some((t, _)) = self.resync.as_mut() {
            // Asked again; the tables merged so far still count.
            if now.since(*t) > RESYNC_RETRY {
                *t = now;
                sync = true;
            }
        }
        self.had_sight = sees_quorum;
        Sight {
            sees_quorum,
            sync,
            stalled,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fleet() -> FleetConfig {
        FleetConfig::load(None).unwrap()
    }

    fn rid(s: &str) -> RobotId {
        RobotId::new(s).unwrap()
    }

    /// A scout cut off with three others of a partition regains sight of
    /// the fleet: its three fellows' tables (4.0 of 9.5 with its own
    /// weight) do not end its re-sync, a table of the side that could
    /// commit does.
    #[test]
    fn a_re_sync_ends_only_when_a_quorum_s_tables_were_merged() {
        let me = rid("scout-1");
        let mut m = Membership::new(me.clone(), fleet(), Duration::from_millis(400));
        let t0 = Time::from_millis(1_000);
        for a in m.fleet().agents.clone() {
            m.on_alive(a.id.clone(), true);
            m.on_peer_state(&a.id, t0);
        }
        let s = m.check_sight(t0);
        assert!(s.sees_quorum && s.sync && m.resyncing());
        for fellow in ["worker-3", "worker-4", "specialist-1"] {
            m.on_table_merged(&rid(fellow));
            assert!(
                m.resyncing(),
                "after {fellow}'s table: 4.0 of 9.5 is no quorum"
            );
        }
        m.on_table_merged(&me);
        assert!(m.resyncing(), "its own table does not count");
        // Asked again after a second: what was merged still counts.
        // Control ticks every 100 ms, peers heard at each.
        let mut t = t0;
        let mut asked = false;
        while t < t0 + RESYNC_RETRY + Duration::from_millis(150) {
            t = t + Duration::from_millis(100);
            for a in m.fleet().agents.clone() {
                m.on_peer_state(&a.id, t);
            }
            asked |= m.check_sight(t).sync;
        }
        assert!(asked && m.resyncing());
        m.on_table_merged(&rid("worker-1"));
        assert!(
            !m.resyncing(),
            "5.0 of 9.5 is a quorum: the re-sync is answered"
        );
    }
}
