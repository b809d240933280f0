//! The affine map in 3-D (docs/design.md §2.1): `[x' y' z'] = [x y z]·M + γ`,
//! ordinary least squares on `[x y z 1]` from the centred moments:
//! `C_hh·M = C_hr`, `γ = r̄ − h̄·M`. Planar human points make `C_hh`
//! rank 2: `M = C_hh⁺·C_hr` (the minimum-norm solution); collinear ones
//! (rank 1) determine no map and are an error.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{Dims3, check_fit_input, cross_scatter, human_scatter, pseudo_inverse};
use crate::fit::moments::Moments3;
use crate::fit::{FitError, Point3};

/// A fitted 3-D affine map in the row-vector convention.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Affine3 {
    pub dims: Dims3,
    /// `M`, row `j` the human axis, column `k` the robot axis:
    /// `r_k = Σ_j h_j·M[j][k] + γ_k`.
    pub matrix: [[f64; 3]; 3],
    /// `γ`, metres.
    pub offset_m: [f64; 3],
}

impl Affine3 {
    pub fn fit(moments: &Moments3) -> Result<Self, FitError> {
        check_fit_input(moments)?;
        let (inverse, rank) = pseudo_inverse(&human_scatter(moments));
        if rank < 2 {
            return Err(FitError::Collinear);
        }
        let m = inverse * cross_scatter(moments);
        let h = moments.mean_human_m().coords;
        let mapped_mean = m.transpose() * h;
        let r = moments.mean_robot_m().coords;
        Ok(Self {
            dims: Dims3,
            matrix: std::array::from_fn(|j| std::array::from_fn(|k| m[(j, k)])),
            offset_m: (r - mapped_mean).into(),
        })
    }

    pub fn apply(&self, p: Point3) -> Point3 {
        let m = &self.matrix;
        let row = |k: usize| p.x * m[0][k] + p.y * m[1][k] + p.z * m[2][k] + self.offset_m[k];
        Point3::from(Vector3::new(row(0), row(1), row(2)))
    }
}
