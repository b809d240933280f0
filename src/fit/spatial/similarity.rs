//! The similarity in 3-D (docs/design.md §2.1): `[x' y' z'] = [x y z]·c·T + γ`,
//! `T = Rᵀ`, `R ∈ SO(3)` the column-vector rotation — least squares after
//! Umeyama (1991): with `C_rh = Σ (r − r̄)(h − h̄)ᵀ = U·D·Vᵀ` (SVD),
//! `R = U·S·Vᵀ`, `S = diag(1, 1, det(U)·det(V))` (a proper rotation; `S = I`
//! when reflections are allowed and `det < 0`), `c = tr(D·S)/Σ‖h − h̄‖²`,
//! `γ = r̄ − c·R·h̄`. The rotation is stored as its rotation vector
//! (axis × angle, angle in [0, π]).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::{Dims3, MIN_EIGEN_RATIO, check_fit_input, cross_scatter, human_scatter};
use crate::fit::moments::Moments3;
use crate::fit::{FitError, MIN_SPREAD_M, Point3};

/// A fitted 3-D similarity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Similarity3 {
    pub dims: Dims3,
    /// Uniform scale `c` (robot metres per human metre).
    pub scale: f64,
    /// Rotation vector of `R` (axis × angle), radians; on planar data `(0, 0, θ)`.
    pub rotation_vector_rad: [f64; 3],
    /// `γ`, metres.
    pub offset_m: [f64; 3],
    /// True when the human's z is mirrored before the rotation (only fitted
    /// with reflections allowed).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub reflection: bool,
}

/// The rotation vector of a proper rotation matrix, angle in [0, π]:
/// `ω = 2·atan2(|v|, w)·v/|v|` of its unit quaternion `(w, v)`, `w ≥ 0`
/// (accurate at small angles, where `acos` of the trace is not).
pub fn rotation_vector(rotation: &Matrix3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rotation));
    let (mut w, mut v) = (q.scalar(), q.vector().into_owned());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let sin_half = v.norm();
    if sin_half == 0.0 {
        return Vector3::zeros();
    }
    v * (2.0 * sin_half.atan2(w) / sin_half)
}

/// `exp(ω)`: the rotation matrix of rotation vector `ω`.
pub fn rotation_matrix(rotation_vector_rad: &[f64; 3]) -> Matrix3<f64> {
    Rotation3::from_scaled_axis(Vector3::from(*rotation_vector_rad)).into_inner()
}

impl Similarity3 {
    /// Least-squares 3-D similarity from the moments of the training pairs.
    /// Human points on one line leave the rotation about it undetermined: an error.
    pub fn fit(moments: &Moments3, allow_reflection: bool) -> Result<Self, FitError> {
        check_fit_input(moments)?;
        if moments.robot_spread_m2().max(0.0).sqrt() <= MIN_SPREAD_M {
            return Err(FitError::RobotPointsEqual);
        }
        let eigen = human_scatter(moments).symmetric_eigenvalues();
        let mut sorted: Vec<f64> = eigen.iter().copied().collect();
        sorted.sort_by(f64::total_cmp);
        if sorted[1].is_nan() || sorted[1] <= MIN_EIGEN_RATIO * sorted[2] {
            return Err(FitError::RotationUndetermined);
        }
        Self::fit_unchecked(moments, allow_reflection).ok_or(FitError::NonFinite { pair: None })
    }

    /// Umeyama's closed form without the degeneracy checks (per segment the
    /// variable similarity screens segments by its own rule); `None` when
    /// the SVD gives no singular vectors (non-finite moments), never NaN.
    pub(crate) fn fit_unchecked(moments: &Moments3, allow_reflection: bool) -> Option<Self> {
        let c_rh = cross_scatter(moments).transpose();
        let svd = c_rh.svd(true, true);
        let (u, v_t) = (svd.u?, svd.v_t?);
        let d = svd.singular_values;
        let smallest = d.imin();
        let improper = u.determinant() * v_t.determinant() < 0.0;
        // A zero smallest singular value (planar data) makes both signs equally
        // good: the proper rotation is taken.
        let tie = d[smallest] <= MIN_EIGEN_RATIO.sqrt() * d.max();
        let reflection = allow_reflection && improper && !tie;
        let mut signs = Vector3::new(1.0, 1.0, 1.0);
        if improper && !reflection {
            signs[smallest] = -1.0;
        }
        let rotation = u * Matrix3::from_diagonal(&signs) * v_t;
        let scale = d.dot(&signs) / moments.human_spread_m2();
        // With a reflection, R = R'·F (F mirrors z): store the proper R'.
        let proper = if reflection {
            rotation * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))
        } else {
            rotation
        };
        let mut fitted = Self {
            dims: Dims3,
            scale,
            rotation_vector_rad: rotation_vector(&proper).into(),
            offset_m: [0.0; 3],
            reflection,
        };
        let mapped_mean = fitted.apply(moments.mean_human_m());
        let robot_mean = moments.mean_robot_m();
        fitted.offset_m = (robot_mean - mapped_mean).into();
        Some(fitted)
    }

    /// The column-vector linear part `c·R·F` (`F` the z mirror when reflected).
    fn column_matrix(&self) -> Matrix3<f64> {
        let mut m = rotation_matrix(&self.rotation_vector_rad) * self.scale;
        if self.reflection {
            m.column_mut(2).neg_mut();
        }
        m
    }

    /// `[x' y' z'] = [x y z]·c·T + γ` (column form `c·R·h + γ`).
    pub fn apply(&self, p: Point3) -> Point3 {
        Point3::from(self.column_matrix() * p.coords + Vector3::from(self.offset_m))
    }

    /// The row-vector matrix `A = c·T` of `[x' y' z'] = [x y z]·A + γ`.
    pub fn matrix(&self) -> Matrix3<f64> {
        self.column_matrix().transpose()
    }
}
