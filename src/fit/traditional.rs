//! Traditional mapping (paper eq. 1): `[x' y'] = S·[x y] + γ` with the fixed
//! scale `S = L_robot / L_human` (arm lengths) and `γ = r̄ − S·h̄`.

use serde::{Deserialize, Serialize};

use super::moments::Moments;
use super::{FitError, Point, check_fit_input};

/// Arm lengths that fix the traditional scale, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmLengths {
    pub human_arm_m: f64,
    pub robot_arm_m: f64,
}

impl ArmLengths {
    /// Checked: both finite and positive.
    pub fn new(human_arm_m: f64, robot_arm_m: f64) -> Result<Self, FitError> {
        for (what, value) in [("human", human_arm_m), ("robot", robot_arm_m)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(FitError::InvalidArmLength { what, value });
            }
        }
        Ok(Self {
            human_arm_m,
            robot_arm_m,
        })
    }

    /// `S = L_robot / L_human`.
    pub fn scale(&self) -> f64 {
        self.robot_arm_m / self.human_arm_m
    }
}

/// A fitted traditional mapping.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Traditional {
    /// `S = L_robot / L_human`.
    pub scale: f64,
    /// `γ = r̄ − S·h̄`, metres.
    pub offset_m: [f64; 2],
}

impl Traditional {
    /// Scale from the arm lengths (for validation: the *validation* subject's),
    /// offset from the means of the training pairs.
    pub fn fit(moments: &Moments, arms: ArmLengths) -> Result<Self, FitError> {
        check_fit_input(moments)?;
        let scale = arms.scale();
        let (h, r) = (moments.mean_human_m(), moments.mean_robot_m());
        Ok(Self {
            scale,
            offset_m: [r.x - scale * h.x, r.y - scale * h.y],
        })
    }

    /// `[x' y'] = S·[x y] + γ`.
    pub fn apply(&self, p: Point) -> Point {
        Point::new(
            self.scale * p.x + self.offset_m[0],
            self.scale * p.y + self.offset_m[1],
        )
    }
}
