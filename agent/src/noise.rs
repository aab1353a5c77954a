//! Label noise for demonstrations (DART): while the fleet simulation
//! records the scripted experts, a share of the steps is driven with the
//! expert's command perturbed, and each frame is labelled with the
//! expert's clean command for the state the perturbation led to. A policy
//! trained on such frames has seen how to come back from the small errors
//! it will make itself (compounding error), which clean demonstrations
//! never show.
//!
//! Only recordings use it (`fleet-sim --record --label-noise`): the
//! perturbed command still passes the safety gate like every other, and an
//! agent never perturbs its commands otherwise.

use crate::controller::{ControlInput, ControlOutput, Controller, Heading};
use flotilla_policy::contract::Guidance;
use flotilla_protocol::geometry::Twist2;

/// How a perturbation is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelNoise {
    /// Share of steps perturbed (0..=1).
    pub share: f32,
    /// Standard deviation of the perturbation of vx and vy (m/s) and of
    /// wz (rad/s).
    pub sigma_v: f32,
    pub sigma_w: f32,
    /// Seconds one perturbation is held before the next is drawn (a
    /// drift the expert must correct, not jitter it can ignore).
    pub hold_s: f64,
}

impl Default for LabelNoise {
    fn default() -> Self {
        LabelNoise {
            share: 0.5,
            sigma_v: 0.1,
            sigma_w: 0.3,
            hold_s: 0.5,
        }
    }
}

/// SplitMix64: small, seeded, the same everywhere.
fn next(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A standard normal draw (Box–Muller).
fn normal(state: &mut u64) -> f32 {
    let u1 = ((next(state) >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let u2 = (next(state) >> 11) as f64 / (1u64 << 53) as f64;
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

/// An expert whose driving commands are perturbed; [`Controller::expert_label`]
/// gives the clean command.
pub struct Perturbed {
    inner: Box<dyn Controller>,
    noise: LabelNoise,
    rng: u64,
    on: bool,
    current: Twist2,
    drawn_at: Option<f64>,
    label: Option<crate::controller::Label>,
}

impl Perturbed {
    /// Wraps `inner`; `seed` decides (deterministically) whether this step
    /// is perturbed at all and the draws.
    pub fn new(inner: Box<dyn Controller>, noise: LabelNoise, seed: u64) -> Self {
        let mut rng = seed;
        let on = ((next(&mut rng) >> 40) as f32 / (1u64 << 24) as f32) < noise.share;
        Perturbed {
            inner,
            noise,
            rng,
            on,
            current: Twist2::ZERO,
            drawn_at: None,
            label: None,
        }
    }

    /// Whether this step is perturbed.
    pub fn perturbed(&self) -> bool {
        self.on
    }
}

impl Controller for Perturbed {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn heading(&self) -> Option<Heading> {
        self.inner.heading()
    }

    fn waiting(&self) -> bool {
        self.inner.waiting()
    }

    fn guidance(&self) -> Guidance {
        self.inner.guidance()
    }

    fn expert_label(&self) -> Option<crate::controller::Label> {
        self.label
    }

    fn tick(&mut self, input: &ControlInput<'_>) -> ControlOutput {
        self.label = None;
        let out = self.inner.tick(input);
        let ControlOutput::Drive {
            twist,
            gripper,
            door,
        } = out
        else {
            return out;
        };
        let g = self.inner.guidance();
        // Only where a policy would drive, and never while the robot works
        // a gripper or a door, or stands still on purpose.
        let drives = g.waypoint.is_some() || g.final_approach;
        if !self.on || !drives || gripper.is_some() || door.is_some() || twist.is_zero() {
            return ControlOutput::Drive {
                twist,
                gripper,
                door,
            };
        }
        let now = input.world.sim_time;
        if self
            .drawn_at
            .is_none_or(|t| now - t >= self.noise.hold_s || now < t)
        {
            self.current = Twist2::new(
                self.noise.sigma_v * normal(&mut self.rng),
                self.noise.sigma_v * normal(&mut self.rng),
                self.noise.sigma_w * normal(&mut self.rng),
            );
            self.drawn_at = Some(now);
        }
        self.label = Some((twist, gripper));
        ControlOutput::Drive {
            twist: Twist2::new(
                twist.vx + self.current.vx,
                twist.vy + self.current.vy,
                twist.wz + self.current.wz,
            ),
            gripper,
            door,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_standard_normal_and_deterministic() {
        let mut a = 7u64;
        let xs: Vec<f32> = (0..20_000).map(|_| normal(&mut a)).collect();
        let mean = xs.iter().sum::<f32>() / xs.len() as f32;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f32>() / xs.len() as f32;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
        let mut b = 7u64;
        assert_eq!(normal(&mut b), xs[0]);
    }

    #[test]
    fn the_share_of_perturbed_steps_follows_the_setting() {
        struct Still;
        impl Controller for Still {
            fn name(&self) -> &'static str {
                "still"
            }
            fn tick(&mut self, _: &ControlInput<'_>) -> ControlOutput {
                ControlOutput::Done("done".into())
            }
        }
        let noise = LabelNoise::default();
        let on = (0..2000u64)
            .filter(|s| Perturbed::new(Box::new(Still), noise, s * 7919).perturbed())
            .count();
        assert!((850..1150).contains(&on), "{on} of 2000 perturbed");
        let none = LabelNoise {
            share: 0.0,
            ..noise
        };
        assert!(!(0..100u64).any(|s| Perturbed::new(Box::new(Still), none, s).perturbed()));
    }
}
