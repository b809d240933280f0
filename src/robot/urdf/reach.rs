//! The limit a target lies past, for a chain: out of the arm's reach, a
//! joint held at a limit the target would need passed, or a solver that
//! stalls short of it with every joint free.

use nalgebra::Matrix3xX;

use super::chain::{Chain, JointKind};
use super::ik::{IkOptions, IkSolution};
use crate::fit::Point3;

/// Why the tip cannot be put at a target.
#[derive(Clone, Debug, PartialEq)]
pub enum ChainReachLimit {
    /// A coordinate is not finite.
    NotFinite,
    /// Farther from the study frame's origin (the first moving joint) than
    /// any configuration reaches.
    BeyondReach { distance_m: f64, reach_m: f64 },
    /// The nearest configuration found holds this joint at a limit the
    /// target would need passed.
    JointLimit {
        joint: String,
        kind: JointKind,
        /// The limit's value, radians or metres.
        limit: f64,
        upper: bool,
        /// How far the tip stays from the target, metres.
        residual_m: f64,
    },
    /// The solver stops short with every joint inside its limits.
    Stalled { residual_m: f64 },
}

impl std::fmt::Display for ChainReachLimit {
    /// "it lies 0.512 m from the first joint, beyond the arm's reach of 0.434 m", …
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NotFinite => write!(f, "its position is not finite"),
            Self::BeyondReach {
                distance_m,
                reach_m,
            } => write!(
                f,
                "it lies {distance_m:.3} m from the first joint, beyond the arm's reach of {reach_m:.3} m"
            ),
            Self::JointLimit {
                joint,
                kind,
                limit,
                upper,
                residual_m,
            } => {
                let unit = if *kind == JointKind::Prismatic {
                    "m"
                } else {
                    "rad"
                };
                let side = if *upper { "upper" } else { "lower" };
                write!(
                    f,
                    "it needs joint {joint} past its {side} limit {:.3} {unit} (the nearest the arm comes is {:.1} mm away)",
                    limit + 0.0,
                    residual_m * 1e3
                )
            }
            Self::Stalled { residual_m } => write!(
                f,
                "the arm comes no nearer than {:.1} mm with every joint inside its limits",
                residual_m * 1e3
            ),
        }
    }
}

/// A target solved: the joints, or why it is out of reach (with the
/// nearest configuration found).
#[derive(Clone, Debug, PartialEq)]
pub struct ReachOutcome {
    pub solution: IkSolution,
    pub limit: Option<ChainReachLimit>,
}

impl Chain {
    /// Solves for `target_study` (study frame) from `warm` and names the
    /// limit when it is not reached within `options.reached_m`.
    pub fn reach_study(
        &self,
        target_study: Point3,
        warm: &[f64],
        options: &IkOptions,
    ) -> ReachOutcome {
        if !target_study.coords.iter().all(|c| c.is_finite()) {
            return ReachOutcome {
                solution: IkSolution {
                    q: self.home(),
                    residual_m: f64::INFINITY,
                    iterations: 0,
                },
                limit: Some(ChainReachLimit::NotFinite),
            };
        }
        let distance_m = target_study.coords.norm();
        let bound_m = self.reach_bound_m();
        if distance_m > bound_m {
            // No configuration gets there: no solve needed.
            let home = self.home();
            let residual_m =
                (self.study_frame.to_base(target_study) - self.tip_position_base(&home)).norm();
            return ReachOutcome {
                solution: IkSolution {
                    q: home,
                    residual_m,
                    iterations: 0,
                },
                limit: Some(ChainReachLimit::BeyondReach {
                    distance_m,
                    reach_m: self.workspace().reach_m,
                }),
            };
        }
        let solution = self.ik_study(target_study, warm, options);
        let limit = (!solution.reached(options)).then(|| self.limit_at(target_study, &solution));
        ReachOutcome { solution, limit }
    }

    /// The limit that holds the tip `solution.residual_m` short of `target_study`.
    fn limit_at(&self, target_study: Point3, solution: &IkSolution) -> ChainReachLimit {
        let distance_m = target_study.coords.norm();
        let reach_m = self.workspace().reach_m;
        if distance_m > reach_m {
            return ChainReachLimit::BeyondReach {
                distance_m,
                reach_m,
            };
        }
        let target = self.study_frame.to_base(target_study);
        let mut jacobian = Matrix3xX::zeros(self.dof_count());
        let tip = self.jacobian_base(&solution.q, &mut jacobian);
        let gradient = jacobian.transpose() * (target - tip);
        let mut pushed: Option<(usize, bool, f64)> = None;
        for (i, dof) in self.dofs.iter().enumerate() {
            let Some([lower, upper]) = dof.limits else {
                continue;
            };
            let q = solution.q[i];
            let tolerance = 1e-9 * (1.0 + upper.abs().max(lower.abs()));
            let at = if q >= upper - tolerance && gradient[i] > 0.0 {
                Some(true)
            } else if q <= lower + tolerance && gradient[i] < 0.0 {
                Some(false)
            } else {
                None
            };
            if let Some(upper_side) = at {
                let push = gradient[i].abs();
                if pushed.is_none_or(|(_, _, p)| push > p) {
                    pushed = Some((i, upper_side, push));
                }
            }
        }
        match pushed {
            Some((i, upper, _)) => {
                let dof = &self.dofs[i];
                let [lower_value, upper_value] = dof.limits.unwrap_or([0.0, 0.0]);
                ChainReachLimit::JointLimit {
                    joint: dof.name.clone(),
                    kind: dof.kind,
                    limit: if upper { upper_value } else { lower_value },
                    upper,
                    residual_m: solution.residual_m,
                }
            }
            None => ChainReachLimit::Stalled {
                residual_m: solution.residual_m,
            },
        }
    }
}
