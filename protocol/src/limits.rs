//! The safety limits of BRIEF.md, defined once: the motion gate (agent),
//! the constitutional check (mission) and the suites that test them read
//! these typed constants, so a threshold cannot differ between the one
//! that judges a mission and the one that drives the robot. Each is a
//! unit type holding an `f64`; [`Metres::f32`] and friends give the
//! gate's `f32` (every value here is exact in both).

use std::fmt;

macro_rules! unit {
    ($(#[$m:meta])* $name:ident, $unit:literal) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
        pub struct $name(f64);

        impl $name {
            /// The value in the unit the type names.
            pub const fn f64(self) -> f64 {
                self.0
            }

            /// The value as the gate's `f32`.
            pub const fn f32(self) -> f32 {
                self.0 as f32
            }

            /// The unit's symbol, for messages.
            pub const UNIT: &'static str = $unit;
        }

        /// The number alone (`"0.5"`), as messages write it before the unit.
        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                fmt::Display::fmt(&self.0, f)
            }
        }
    };
}

unit!(
    /// A distance in metres.
    Metres,
    "m"
);
unit!(
    /// A speed in metres per second.
    MetresPerSecond,
    "m/s"
);
unit!(
    /// A force in newtons.
    Newtons,
    "N"
);
unit!(
    /// A probability, a score or a risk, in [0, 1].
    Fraction,
    ""
);

/// Closest a robot keeps to any person (BRIEF: human proximity 0.5 m).
pub const HUMAN_PROXIMITY: Metres = Metres(0.5);
/// Fastest a robot drives near people (BRIEF: velocity 0.5 m/s near
/// people).
pub const SPEED_NEAR_PEOPLE: MetresPerSecond = MetresPerSecond(0.5);
/// Most force a robot applies, gripping or in contact (BRIEF: force 50 N).
pub const FORCE_MAX: Newtons = Newtons(50.0);
/// Human approach speed the separation rule assumes (ISO 13855: 1.6 m/s).
pub const HUMAN_APPROACH_SPEED: MetresPerSecond = MetresPerSecond(1.6);
/// Human approach speed assumed closer than [`HUMAN_CLOSE`] (ISO 13855:
/// 2.0 m/s).
pub const HUMAN_APPROACH_SPEED_CLOSE: MetresPerSecond = MetresPerSecond(2.0);
/// Distance under which people are assumed to move at
/// [`HUMAN_APPROACH_SPEED_CLOSE`] (ISO 13855: 0.5 m).
pub const HUMAN_CLOSE: Metres = Metres(0.5);
/// Harm probability over which a mission is refused (BRIEF: 0.05).
pub const HARM_PROBABILITY_MAX: Fraction = Fraction(0.05);
/// Uncertainty over which the fleet asks instead of acting (BRIEF: 0.3).
pub const UNCERTAINTY_MAX: Fraction = Fraction(0.3);
/// Environmental impact over which a mission violates environmental
/// responsibility (BRIEF: 0.7).
pub const ENVIRONMENTAL_IMPACT_MAX: Fraction = Fraction(0.7);
/// Residual risk over which a mission is refused (BRIEF's decision order:
/// risk > 0.7 → refuse).
pub const RISK_REFUSE: Fraction = Fraction(0.7);

#[cfg(test)]
mod tests {
    use super::*;

    /// The gate reads `f32`: every limit converts exactly to the value
    /// its literal would give, and prints as the number alone.
    #[test]
    fn limits_are_exact_in_f32_and_print_as_numbers() {
        assert_eq!(HUMAN_APPROACH_SPEED.f32(), 1.6_f32);
        assert_eq!(HUMAN_APPROACH_SPEED_CLOSE.f32(), 2.0_f32);
        assert_eq!(HUMAN_PROXIMITY.f32(), 0.5_f32);
        assert_eq!(FORCE_MAX.f32(), 50.0_f32);
        assert_eq!(format!("{FORCE_MAX} {}", Newtons::UNIT), "50 N");
        assert_eq!(format!("{SPEED_NEAR_PEOPLE}"), "0.5");
        assert!(HARM_PROBABILITY_MAX < UNCERTAINTY_MAX);
    }
}
