//! Affine mapping (paper eq. 4): `[x' y'] = [x y]·[[a, c], [b, d]] + γ`.
//!
//! Ordinary least squares on `[x y 1]`, solved from the centred moments:
//! `C_hh·M = C_hr` with `C_hh = Σ (h − h̄)ᵀ(h − h̄)`, `C_hr = Σ (h − h̄)ᵀ(r − r̄)`
//! (row vectors), and `γ = r̄ − h̄·M`.

use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

use super::moments::{HX, HY, Moments, RX, RY};
use super::{FitError, Point, check_fit_input};

/// Smallest accepted ratio of the eigenvalues of `C_hh`; below it the human
/// points are collinear for all numerical purposes.
const MIN_EIGEN_RATIO: f64 = 1e-12;

/// A fitted affine map in the row-vector convention.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Affine {
    /// `M = [[a, c], [b, d]]`: `x' = a·x + b·y + γ1`, `y' = c·x + d·y + γ2`.
    pub matrix: [[f64; 2]; 2],
    /// `γ`, metres.
    pub offset_m: [f64; 2],
}

impl Affine {
    /// Least-squares affine map from the moments of the training pairs.
    pub fn fit(moments: &Moments) -> Result<Self, FitError> {
        check_fit_input(moments)?;
        let s = |j, k| moments.comoment(j, k);
        let c_hh = Matrix2::new(s(HX, HX), s(HX, HY), s(HY, HX), s(HY, HY));
        let eigen = c_hh.symmetric_eigenvalues();
        let (lo, hi) = (eigen.min(), eigen.max());
        if !(hi > 0.0 && lo > MIN_EIGEN_RATIO * hi) {
            return Err(FitError::Collinear);
        }
        let c_hr = Matrix2::new(s(HX, RX), s(HX, RY), s(HY, RX), s(HY, RY));
        let m = c_hh.cholesky().ok_or(FitError::Collinear)?.solve(&c_hr);
        let (h, r) = (moments.mean_human_m(), moments.mean_robot_m());
        Ok(Self {
            matrix: [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]],
            offset_m: [
                r.x - (h.x * m[(0, 0)] + h.y * m[(1, 0)]),
                r.y - (h.x * m[(0, 1)] + h.y * m[(1, 1)]),
            ],
        })
    }

    /// `[x' y'] = [x y]·M + γ`.
    pub fn apply(&self, p: Point) -> Point {
        let m = &self.matrix;
        Point::new(
            p.x * m[0][0] + p.y * m[1][0] + self.offset_m[0],
            p.x * m[0][1] + p.y * m[1][1] + self.offset_m[1],
        )
    }
}
