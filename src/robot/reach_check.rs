//! Whether a robot reaches targets in the study frame, one after another
//! along a path (each check warm-started from the last): the one question
//! reach tables ask of the built-in PR2 and of an arm from its URDF alike.

use crate::fit::{Point, Point3};

use super::urdf::{Chain, ChainReachLimit, IkOptions};
use super::{planar, spatial};

/// A target the arm does not reach: how far the nearest configuration
/// found leaves the tip from it, and the limit in the way.
#[derive(Clone, Debug, PartialEq)]
pub struct Outside {
    /// Metres from the target to the nearest tip position found.
    pub distance_m: f64,
    /// The limit, in words ("it lies 0.9 m from the shoulder, beyond …").
    pub limit: String,
}

/// A robot's reach of targets `P` (study frame, metres).
pub trait ReachCheck<P>: Sync {
    /// The robot's name for tables ("the built-in PR2", "so101 base_link → gripper_link").
    fn robot_name(&self) -> String;
    /// The state a path's first check starts from.
    fn start(&self) -> Vec<f64>;
    /// `None` when the arm reaches `target` within its limits; else how
    /// far outside it lies. `warm` is the last check's joints, replaced by
    /// this one's.
    fn outside(&self, target: P, warm: &mut Vec<f64>) -> Option<Outside>;
    /// How far `target` lies beyond a hard bound of the reach, metres,
    /// when it does (so it is out of reach, known without a solve): a
    /// quick rejection before [`Self::outside`]. `None` when unsure.
    fn beyond_bound_m(&self, target: P) -> Option<f64> {
        let _ = target;
        None
    }
}

/// The built-in PR2 (the paper's arm): planar, or in space.
#[derive(Clone, Copy, Debug, Default)]
pub struct BuiltinPr2;

impl ReachCheck<Point> for BuiltinPr2 {
    fn robot_name(&self) -> String {
        "the built-in PR2 (planar)".to_owned()
    }

    fn start(&self) -> Vec<f64> {
        Vec::new()
    }

    fn outside(&self, target: Point, _warm: &mut Vec<f64>) -> Option<Outside> {
        let limit = planar::reach_limit(target)?;
        let (q, _) = planar::reachable_joints(target);
        let distance_m = (planar::forward_kinematics(q) - target).norm();
        Some(Outside {
            distance_m: if distance_m.is_finite() {
                distance_m
            } else {
                f64::INFINITY
            },
            limit: limit.to_string(),
        })
    }
}

impl ReachCheck<Point3> for BuiltinPr2 {
    fn robot_name(&self) -> String {
        "the built-in PR2 (in space)".to_owned()
    }

    fn start(&self) -> Vec<f64> {
        Vec::new()
    }

    fn outside(&self, target: Point3, _warm: &mut Vec<f64>) -> Option<Outside> {
        if !target.coords.iter().all(|c| c.is_finite()) {
            return Some(Outside {
                distance_m: f64::INFINITY,
                limit: "its position is not finite".to_owned(),
            });
        }
        let (q, clamped) = spatial::inverse_kinematics(target);
        let distance_m = (spatial::forward_kinematics(q) - target).norm();
        // The closed form clamps at 1e-12 of the boundary: only a real miss counts.
        (clamped && distance_m > 1e-9).then(|| Outside {
            distance_m,
            limit: if target.coords.norm() > spatial::ARM_M {
                format!(
                    "it lies {:.3} m from the shoulder, beyond the arm's reach of {:.3} m",
                    target.coords.norm(),
                    spatial::ARM_M
                )
            } else {
                "it needs a joint past its limits".to_owned()
            },
        })
    }
}

impl Chain {
    /// How far outside `target` (study frame) lies, warm-started from `warm`.
    fn outside_study(&self, target: Point3, warm: &mut Vec<f64>) -> Option<Outside> {
        let options = IkOptions::default();
        let outcome = if target.coords.norm() > self.reach_bound_m()
            && target.coords.iter().all(|c| c.is_finite())
        {
            // Certainly outside: a warm solve for the distance (the tip
            // stretched towards the target), no restarts.
            let short = IkOptions {
                restarts: 0,
                ..options
            };
            let solution = self.ik_study(target, warm, &short);
            let limit = ChainReachLimit::BeyondReach {
                distance_m: target.coords.norm(),
                reach_m: self.workspace().reach_m,
            };
            super::urdf::reach::ReachOutcome {
                solution,
                limit: Some(limit),
            }
        } else {
            self.reach_study(target, warm, &options)
        };
        let distance_m = outcome.solution.residual_m;
        if outcome.solution.residual_m.is_finite() {
            warm.clone_from(&outcome.solution.q);
        }
        outcome.limit.map(|limit| Outside {
            distance_m,
            limit: limit.to_string(),
        })
    }

    /// The chain's name for tables: the robot and its chain.
    pub fn chain_name(&self) -> String {
        format!(
            "{} ({} → {})",
            self.robot_name, self.base_link, self.tip_link
        )
    }
}

impl ReachCheck<Point> for Chain {
    fn robot_name(&self) -> String {
        self.chain_name()
    }

    fn start(&self) -> Vec<f64> {
        self.home()
    }

    /// In the planar study's plane (`z_study = 0`).
    fn outside(&self, target: Point, warm: &mut Vec<f64>) -> Option<Outside> {
        self.outside_study(Point3::new(target.x, target.y, 0.0), warm)
    }

    fn beyond_bound_m(&self, target: Point) -> Option<f64> {
        let excess = target.coords.norm() - self.reach_bound_m();
        (excess > 0.0).then_some(excess)
    }
}

impl ReachCheck<Point3> for Chain {
    fn robot_name(&self) -> String {
        self.chain_name()
    }

    fn start(&self) -> Vec<f64> {
        self.home()
    }

    fn outside(&self, target: Point3, warm: &mut Vec<f64>) -> Option<Outside> {
        self.outside_study(target, warm)
    }

    fn beyond_bound_m(&self, target: Point3) -> Option<f64> {
        let excess = target.coords.norm() - self.reach_bound_m();
        (excess > 0.0).then_some(excess)
    }
}
