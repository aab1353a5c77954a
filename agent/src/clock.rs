//! The agent's clock as a plain value: every part of the core is told the
//! time, none reads it. The Zenoh node makes [`Time`]s from a monotonic
//! clock anchored at the Unix epoch ([`MonotonicClock`]); a simulation
//! makes them from its own simulated clock, so a run replays exactly.

use std::ops::{Add, Sub};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// A point in time: the duration since an origin the caller chooses (the
/// node: the Unix epoch; a simulation: its start). Totally ordered,
/// `Copy`, free of the platform clock.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Time(Duration);

impl Time {
    /// The origin.
    pub const ZERO: Time = Time(Duration::ZERO);

    /// `d` after the origin.
    pub const fn from_duration(d: Duration) -> Time {
        Time(d)
    }

    /// `ms` milliseconds after the origin.
    pub const fn from_millis(ms: u64) -> Time {
        Time(Duration::from_millis(ms))
    }

    /// `us` microseconds after the origin.
    pub const fn from_micros(us: u64) -> Time {
        Time(Duration::from_micros(us))
    }

    /// How long after `earlier` this is (zero if it is not later).
    pub fn since(self, earlier: Time) -> Duration {
        self.0.saturating_sub(earlier.0)
    }

    /// The duration since the origin.
    pub fn as_duration(self) -> Duration {
        self.0
    }

    /// Milliseconds since the origin (audit time stamps).
    pub fn as_millis(self) -> u64 {
        u64::try_from(self.0.as_millis()).unwrap_or(u64::MAX)
    }

    /// Microseconds since the origin.
    pub fn as_micros(self) -> u64 {
        u64::try_from(self.0.as_micros()).unwrap_or(u64::MAX)
    }
}

impl Add<Duration> for Time {
    type Output = Time;
    fn add(self, d: Duration) -> Time {
        Time(self.0.saturating_add(d))
    }
}

impl Sub<Duration> for Time {
    type Output = Time;
    fn sub(self, d: Duration) -> Time {
        Time(self.0.saturating_sub(d))
    }
}

impl std::fmt::Display for Time {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.3}s", self.0.as_secs_f64())
    }
}

/// The node's clock: monotonic (an [`Instant`] underneath, so it never
/// steps back) and anchored at the wall-clock time it was made, so audit
/// stamps read as Unix milliseconds. Only adapters own one; the core is
/// handed its readings.
#[derive(Debug, Clone, Copy)]
pub struct MonotonicClock {
    origin: Duration,
    started: Instant,
}

impl MonotonicClock {
    /// A clock reading the wall-clock time now, then counting monotonically.
    pub fn start() -> MonotonicClock {
        MonotonicClock {
            origin: SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .unwrap_or_default(),
            started: Instant::now(),
        }
    }

    /// The time now.
    pub fn now(&self) -> Time {
        Time(self.origin.saturating_add(self.started.elapsed()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn since_saturates_and_adds_back() {
        let a = Time::from_millis(1500);
        let b = a + Duration::from_millis(250);
        assert_eq!(b.since(a), Duration::from_millis(250));
        assert_eq!(a.since(b), Duration::ZERO);
        assert_eq!((b - Duration::from_millis(250)), a);
        assert_eq!(Time::ZERO - Duration::from_secs(1), Time::ZERO);
        assert_eq!(b.as_millis(), 1750);
    }

    #[test]
    fn the_monotonic_clock_never_steps_back() {
        let c = MonotonicClock::start();
        let t0 = c.now();
        let t1 = c.now();
        assert!(t1 >= t0);
        assert!(t0.as_millis() > 1_600_000_000_000, "anchored at the epoch");
    }
}
