//! The robot a study's loops drive: the built-in PR2 (the paper's planar
//! arm) or an arm from its URDF. One value the teleoperation preview, the
//! task studies and the reach checks take, so each answers for either.

use std::sync::Arc;

use crate::fit::Point;

use super::planar;
use super::reach_check::{BuiltinPr2, Outside, ReachCheck};
use super::urdf::Chain;

/// The built-in PR2 or a chain from a description.
#[derive(Clone, Debug, Default)]
pub enum Robot {
    /// The PR2's right arm in the paper's plane ([`planar`]).
    #[default]
    BuiltinPr2,
    /// A serial chain of a robot's description, driven in the study's plane.
    Chain(Arc<Chain>),
}

impl PartialEq for Robot {
    /// The same robot: both the built-in PR2, or the same loaded chain.
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::BuiltinPr2, Self::BuiltinPr2) => true,
            (Self::Chain(a), Self::Chain(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

impl Robot {
    /// The arm's links drawn in the study's plane for joints `q`: the
    /// first moving joint (the study frame's origin), each later joint
    /// that moves, and the hand, metres.
    pub fn polyline_m(&self, q: &[f64]) -> Vec<Point> {
        match self {
            Self::BuiltinPr2 => {
                let q = [q[0], q[1]];
                vec![
                    Point::origin(),
                    planar::elbow_m(q),
                    planar::forward_kinematics(q),
                ]
            }
            Self::Chain(chain) => chain.polyline_planar_m(q),
        }
    }
}

impl ReachCheck<Point> for Robot {
    fn robot_name(&self) -> String {
        match self {
            Self::BuiltinPr2 => ReachCheck::<Point>::robot_name(&BuiltinPr2),
            Self::Chain(chain) => ReachCheck::<Point>::robot_name(chain.as_ref()),
        }
    }

    fn start(&self) -> Vec<f64> {
        match self {
            Self::BuiltinPr2 => ReachCheck::<Point>::start(&BuiltinPr2),
            Self::Chain(chain) => ReachCheck::<Point>::start(chain.as_ref()),
        }
    }

    fn outside(&self, target: Point, warm: &mut Vec<f64>) -> Option<Outside> {
        match self {
            Self::BuiltinPr2 => BuiltinPr2.outside(target, warm),
            Self::Chain(chain) => ReachCheck::<Point>::outside(chain.as_ref(), target, warm),
        }
    }

    fn beyond_bound_m(&self, target: Point) -> Option<f64> {
        match self {
            Self::BuiltinPr2 => BuiltinPr2.beyond_bound_m(target),
            Self::Chain(chain) => ReachCheck::<Point>::beyond_bound_m(chain.as_ref(), target),
        }
    }
}
