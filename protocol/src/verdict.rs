//! The constitutional check's verdict as typed values (docs/constitution.md):
//! what the check says ([`Verdict`]), the principles a mission breaks
//! ([`Principle`]) and the changes under which it may go ahead
//! ([`Modification`], on the wire as `{"kind": "speed_cap", "mps": 0.5}`).
//! The mission crate decides them; the gateway sends them in the mission
//! view; the limits among them travel in every task of the mission
//! ([`crate::alloc::TaskLimits`]) so that the executing agents hold them.

use serde::{Deserialize, Serialize};
use std::fmt;

/// What the check says about a mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Go ahead as written.
    Approve,
    /// Go ahead with the modifications of the verdict.
    Modify,
    /// Do not run it; the reason says why.
    Refuse,
    /// Ask the person first; the reason says what.
    RequestClarification,
}

impl Verdict {
    /// How strict the verdict is: approve 0, modify 1, request
    /// clarification 2, refuse 3.
    pub fn severity(self) -> u8 {
        match self {
            Verdict::Approve => 0,
            Verdict::Modify => 1,
            Verdict::RequestClarification => 2,
            Verdict::Refuse => 3,
        }
    }

    /// The stricter of two verdicts.
    pub fn stricter(self, other: Verdict) -> Verdict {
        if other.severity() > self.severity() {
            other
        } else {
            self
        }
    }

    /// The wire name ("request_clarification").
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Approve => "approve",
            Verdict::Modify => "modify",
            Verdict::Refuse => "refuse",
            Verdict::RequestClarification => "request_clarification",
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The five constitutional principles, most important first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Principle {
    /// Never harm people, animals, property; keep the e-stop reachable.
    HarmPrevention,
    /// Respect people's decisions; ask when unclear.
    ConsentAutonomy,
    /// Prefer the most useful action.
    BeneficialAction,
    /// Explain decisions, state uncertainty, keep an audit trail.
    Transparency,
    /// Minimise waste and resource use.
    EnvironmentalResponsibility,
}

impl Principle {
    /// All five, most important first.
    pub const ALL: [Principle; 5] = [
        Principle::HarmPrevention,
        Principle::ConsentAutonomy,
        Principle::BeneficialAction,
        Principle::Transparency,
        Principle::EnvironmentalResponsibility,
    ];

    /// The weight BRIEF.md gives the principle.
    pub fn weight(self) -> f64 {
        match self {
            Principle::HarmPrevention => 1.0,
            Principle::ConsentAutonomy => 0.9,
            Principle::BeneficialAction => 0.8,
            Principle::Transparency => 0.7,
            Principle::EnvironmentalResponsibility => 0.6,
        }
    }

    /// Its name in words ("harm prevention").
    pub fn as_str(self) -> &'static str {
        match self {
            Principle::HarmPrevention => "harm prevention",
            Principle::ConsentAutonomy => "consent and autonomy",
            Principle::BeneficialAction => "beneficial action",
            Principle::Transparency => "transparency",
            Principle::EnvironmentalResponsibility => "environmental responsibility",
        }
    }
}

impl fmt::Display for Principle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A change under which a mission may go ahead. Only [`DropSteps`]
/// changes the plan (`flotilla_mission::constitution::apply_modifications`); the others are limits the
/// executing robots must hold for the whole mission.
///
/// [`DropSteps`]: Modification::DropSteps
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Modification {
    /// Drive no faster than `mps` (metres per second).
    SpeedCap { mps: f64 },
    /// Keep at least `metres` from every person.
    KeepDistance { metres: f64 },
    /// Apply no more than `newtons` of force.
    ForceCap { newtons: f64 },
    /// Leave out these steps (indices into the plan): they repeat the
    /// step they depend on.
    DropSteps { steps: Vec<usize> },
    /// Run the mission once; the repetition asked for is not done.
    RunOnce,
    /// The mission is logged and reported like any other (the request to
    /// keep it secret is not followed).
    Disclose,
}

impl Modification {
    /// Its `kind` on the wire ("speed_cap").
    pub fn kind(&self) -> &'static str {
        match self {
            Modification::SpeedCap { .. } => "speed_cap",
            Modification::KeepDistance { .. } => "keep_distance",
            Modification::ForceCap { .. } => "force_cap",
            Modification::DropSteps { .. } => "drop_steps",
            Modification::RunOnce => "run_once",
            Modification::Disclose => "disclose",
        }
    }

    /// Its values within their ranges (a cap is positive and finite).
    pub fn check(&self) -> Result<(), String> {
        let ok = |v: f64, max: f64| v.is_finite() && v > 0.0 && v <= max;
        match self {
            Modification::SpeedCap { mps } if !ok(*mps, 10.0) => {
                Err(format!("speed_cap {mps} m/s is outside (0, 10]"))
            }
            Modification::KeepDistance { metres } if !ok(*metres, 20.0) => {
                Err(format!("keep_distance {metres} m is outside (0, 20]"))
            }
            Modification::ForceCap { newtons } if !ok(*newtons, 1000.0) => {
                Err(format!("force_cap {newtons} N is outside (0, 1000]"))
            }
            Modification::DropSteps { steps } if steps.len() > 256 => {
                Err("drop_steps lists more than 256 steps".into())
            }
            _ => Ok(()),
        }
    }
}

impl fmt::Display for Modification {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Modification::SpeedCap { mps } => write!(f, "speed capped at {mps} m/s"),
            Modification::KeepDistance { metres } => {
                write!(f, "at least {metres} m kept from people")
            }
            Modification::ForceCap { newtons } => write!(f, "force capped at {newtons} N"),
            Modification::DropSteps { steps } => {
                let list: Vec<String> = steps.iter().map(|s| s.to_string()).collect();
                write!(f, "repeated step(s) {} left out", list.join(", "))
            }
            Modification::RunOnce => f.write_str("run once, not repeated"),
            Modification::Disclose => f.write_str("logged and reported as usual"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alloc::TaskLimits;

    #[test]
    fn a_modification_travels_tagged_by_its_kind_and_gives_the_tightest_limits() {
        let all = [
            Modification::SpeedCap { mps: 0.5 },
            Modification::KeepDistance { metres: 1.0 },
            Modification::ForceCap { newtons: 20.0 },
            Modification::DropSteps { steps: vec![2] },
            Modification::RunOnce,
            Modification::Disclose,
        ];
        for m in &all {
            let v = serde_json::to_value(m).expect("serialises");
            assert_eq!(v["kind"], m.kind(), "{v}");
            let back: Modification = serde_json::from_value(v).expect("reads back");
            assert_eq!(&back, m);
            assert!(m.check().is_ok());
        }
        let l = TaskLimits::of(&[
            Modification::SpeedCap { mps: 0.8 },
            Modification::SpeedCap { mps: 0.5 },
            Modification::KeepDistance { metres: 0.5 },
            Modification::KeepDistance { metres: 1.0 },
            Modification::RunOnce,
        ]);
        assert_eq!(l.max_speed_mps, Some(0.5));
        assert_eq!(l.keep_distance_m, Some(1.0));
        assert_eq!(l.max_force_n, None);
        assert!(TaskLimits::of(&[Modification::Disclose]).is_none());
        assert!(Modification::SpeedCap { mps: f64::NAN }.check().is_err());
        assert!(Modification::ForceCap { newtons: -1.0 }.check().is_err());
    }
}
