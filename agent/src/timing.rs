//! The agent's timing parameters checked against each other at start-up:
//! the inequalities the safety argument of docs/consensus.md rests on
//! ("At most one executor"), so that a flag can never quietly break it.
//! Plain logic: the binaries call [`check`] and exit 2 with its message.

use std::time::Duration;

/// States a peer publishes within one sight window, at least: fewer, and
/// a live peer drops out of sight between two of its states (one late or
/// lost state message is enough).
pub const STATES_PER_SIGHT: f64 = 3.0;
/// The share of the link lease after which a frozen or cut-off peer may
/// already be dropped: Zenoh sends 4 keep-alives per lease, so the last
/// one heard can be a quarter of a lease old when the cut comes.
pub const LEASE_DROP_SHARE: f64 = 0.75;

/// The timing an agent runs with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// The Zenoh link lease (`--lease-ms`).
    pub lease: Duration,
    /// The sight window (`Params::sight_window`).
    pub sight: Duration,
    /// State publish rate (`--state-hz`).
    pub state_hz: f64,
    /// Control loop rate (`--control-hz`).
    pub control_hz: f64,
}

/// A timing that would break the safety argument, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// A rate that is not a positive, finite number.
    #[error("--{flag} {value} is not a rate: give a positive number of Hz")]
    NotARate { flag: &'static str, value: f64 },
    /// States too rare for the sight window.
    #[error(
        "--state-hz {state_hz} is too slow for the {sight_ms} ms sight window: a live peer would \
         drop out of sight between two of its states; use at least {min_hz:.1} Hz \
         ({STATES_PER_SIGHT} states per window)"
    )]
    StatesTooRare {
        state_hz: f64,
        sight_ms: u128,
        min_hz: f64,
    },
    /// A lease too short for a cut-off agent to stop before its peers
    /// move its task.
    #[error(
        "--lease-ms {lease_ms} is too short: a cut-off agent stops within the sight window plus \
         a control period ({stop_ms} ms), and that must come before its peers can drop it and \
         move its task ({LEASE_DROP_SHARE} of the lease, {drop_ms} ms); use more than {min_ms} ms"
    )]
    LeaseTooShort {
        lease_ms: u128,
        stop_ms: u128,
        drop_ms: u128,
        min_ms: u128,
    },
}

/// Checks, in order:
/// 1. both rates are positive and finite;
/// 2. `sight ≥ STATES_PER_SIGHT / state_hz` (peers stay in sight);
/// 3. `sight + 1 / control_hz < LEASE_DROP_SHARE · lease` (a cut-off
///    executor holds still before its peers can drop it and re-propose
///    its task: at most one executor).
pub fn check(t: &Timing) -> Result<(), TimingError> {
    for (flag, value) in [("state-hz", t.state_hz), ("control-hz", t.control_hz)] {
        if !value.is_finite() || value <= 0.0 {
            return Err(TimingError::NotARate { flag, value });
        }
    }
    let sight = t.sight.as_secs_f64();
    if sight * t.state_hz < STATES_PER_SIGHT - 1e-9 {
        return Err(TimingError::StatesTooRare {
            state_hz: t.state_hz,
            sight_ms: t.sight.as_millis(),
            min_hz: STATES_PER_SIGHT / sight.max(1e-9),
        });
    }
    let stop = sight + 1.0 / t.control_hz;
    let drop = LEASE_DROP_SHARE * t.lease.as_secs_f64();
    if stop >= drop {
        return Err(TimingError::LeaseTooShort {
            lease_ms: t.lease.as_millis(),
            stop_ms: (stop * 1000.0).round() as u128,
            drop_ms: (drop * 1000.0).round() as u128,
            min_ms: (stop / LEASE_DROP_SHARE * 1000.0).round() as u128,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timing(lease_ms: u64, state_hz: f64, control_hz: f64) -> Timing {
        Timing {
            lease: Duration::from_millis(lease_ms),
            sight: Duration::from_millis(400),
            state_hz,
            control_hz,
        }
    }

    #[test]
    fn the_shipped_timing_passes() {
        assert_eq!(check(&timing(1000, 10.0, 50.0)), Ok(()));
    }

    /// The two examples: a 100 ms lease, a 1 Hz state rate.
    #[test]
    fn a_short_lease_or_rare_states_are_refused_with_the_bound() {
        let e = check(&timing(100, 10.0, 50.0)).unwrap_err();
        assert!(
            matches!(e, TimingError::LeaseTooShort { min_ms: 560, .. }),
            "{e}"
        );
        assert!(e.to_string().contains("use more than 560 ms"), "{e}");
        let e = check(&timing(1000, 1.0, 50.0)).unwrap_err();
        assert!(e.to_string().contains("at least 7.5 Hz"), "{e}");
        assert_eq!(check(&timing(1000, 7.5, 50.0)), Ok(()));
        assert!(check(&timing(559, 10.0, 50.0)).is_err());
        assert_eq!(check(&timing(562, 10.0, 50.0)), Ok(()));
        // A slow control loop adds its period to the stop.
        assert!(check(&timing(1000, 10.0, 2.0)).is_err());
        assert!(matches!(
            check(&timing(1000, f64::NAN, 50.0)),
            Err(TimingError::NotARate { .. })
        ));
        assert!(check(&timing(1000, 10.0, 0.0)).is_err());
    }
}
