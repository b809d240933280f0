//! The variable similarity in 3-D (docs/design.md §2.1). Segments as in 2-D
//! ([`crate::fit::segments`]); a segment is used only when the second
//! singular value of its centred human points, divided by `√n`, is at least
//! 5 mm (`√(λ2/n)`, `λ2` the scatter's second eigenvalue: a nearly collinear
//! segment leaves its rotation undetermined). Each gives a 3-D similarity
//! `(c_k, R_k, γ_k)` at its first human point, `R_k` as its rotation vector
//! `ω_k`; each of `ω1, ω2, ω3, c, γ1, γ2, γ3` gets a least-squares
//! hyperplane `a·x + b·y + c·z + d` (28 parameters, minimum-norm when the
//! start points are planar). Applied: `[x y z]·c(p)·exp(ω(p))ᵀ + γ(p)`.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::similarity::{Similarity3, rotation_matrix};
use super::{Dims3, human_scatter, pseudo_inverse};
use crate::fit::moments::Moments3;
use crate::fit::small_turn::map_path;
use crate::fit::{FitError, MIN_SEGMENT_SPREAD_M, PlaneMoments, Point3};

/// The 3-D similarity fitted to one segment, at its first human point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentFit3 {
    pub start_human_m: Point3,
    pub rotation_vector_rad: [f64; 3],
    pub scale: f64,
    pub offset_m: [f64; 3],
}

impl SegmentFit3 {
    /// The seven parameters in hyperplane order: ω1, ω2, ω3, c, γ1, γ2, γ3.
    pub fn parameters(&self) -> [f64; 7] {
        let [w1, w2, w3] = self.rotation_vector_rad;
        let [g1, g2, g3] = self.offset_m;
        [w1, w2, w3, self.scale, g1, g2, g3]
    }
}

/// The segment's similarity when `√(λ2/n) ≥ 5 mm`, else `None`.
pub fn segment_fit(window: &Moments3, start_human_m: Point3) -> Option<SegmentFit3> {
    let n = window.count() as f64;
    let mut eigen: Vec<f64> = human_scatter(window)
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .collect();
    eigen.sort_by(f64::total_cmp);
    let second_m = (eigen[1].max(0.0) / n).sqrt();
    if second_m.is_nan() || second_m < MIN_SEGMENT_SPREAD_M {
        return None;
    }
    let similarity = Similarity3::fit_unchecked(window, false)?;
    Some(SegmentFit3 {
        start_human_m,
        rotation_vector_rad: similarity.rotation_vector_rad,
        scale: similarity.scale,
        offset_m: similarity.offset_m,
    })
}

/// Coefficients `[a, b, c, d]` of `p(x, y, z) = a·x + b·y + c·z + d` for each parameter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Planes3 {
    pub omega_x_rad: [f64; 4],
    pub omega_y_rad: [f64; 4],
    pub omega_z_rad: [f64; 4],
    pub scale: [f64; 4],
    pub offset_x_m: [f64; 4],
    pub offset_y_m: [f64; 4],
    pub offset_z_m: [f64; 4],
}

impl Planes3 {
    /// The seven hyperplanes in parameter order.
    pub fn rows(&self) -> [[f64; 4]; 7] {
        [
            self.omega_x_rad,
            self.omega_y_rad,
            self.omega_z_rad,
            self.scale,
            self.offset_x_m,
            self.offset_y_m,
            self.offset_z_m,
        ]
    }
}

/// A fitted 3-D variable similarity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariableSimilarity3 {
    pub dims: Dims3,
    /// Segments the hyperplanes were fitted to.
    pub segments: u64,
    pub planes: Planes3,
}

fn plane_at(plane: &[f64; 4], p: Point3) -> f64 {
    plane[0] * p.x + plane[1] * p.y + plane[2] * p.z + plane[3]
}

impl VariableSimilarity3 {
    /// Least-squares hyperplanes from the summed segment statistics.
    pub fn fit(sums: &PlaneMoments<4, 7>) -> Result<Self, FitError> {
        let used = sums.usable_segments()?;
        // Centred normal equations over the start points.
        let n = sums.uu[3][3];
        let s = Vector3::new(sums.uu[0][3], sums.uu[1][3], sums.uu[2][3]);
        let scatter = Matrix3::from_fn(|j, k| sums.uu[j][k] - s[j] * s[k] / n);
        let (inverse, rank) = pseudo_inverse(&scatter);
        if rank < 2 {
            return Err(FitError::CollinearSegments { segments: used });
        }
        let plane = |up: &[f64; 4]| -> [f64; 4] {
            let sp = up[3];
            let rhs = Vector3::new(
                up[0] - s[0] * sp / n,
                up[1] - s[1] * sp / n,
                up[2] - s[2] * sp / n,
            );
            let abc = inverse * rhs;
            [abc[0], abc[1], abc[2], (sp - abc.dot(&s)) / n]
        };
        Ok(Self {
            dims: Dims3,
            segments: used,
            planes: Planes3 {
                omega_x_rad: plane(&sums.up[0]),
                omega_y_rad: plane(&sums.up[1]),
                omega_z_rad: plane(&sums.up[2]),
                scale: plane(&sums.up[3]),
                offset_x_m: plane(&sums.up[4]),
                offset_y_m: plane(&sums.up[5]),
                offset_z_m: plane(&sums.up[6]),
            },
        })
    }

    /// The similarity in force at human position `p`.
    pub fn local_similarity(&self, p: Point3) -> Similarity3 {
        let at = |plane: &[f64; 4]| plane_at(plane, p);
        let planes = &self.planes;
        Similarity3 {
            dims: Dims3,
            scale: at(&planes.scale),
            rotation_vector_rad: [
                at(&planes.omega_x_rad),
                at(&planes.omega_y_rad),
                at(&planes.omega_z_rad),
            ],
            offset_m: [
                at(&planes.offset_x_m),
                at(&planes.offset_y_m),
                at(&planes.offset_z_m),
            ],
            reflection: false,
        }
    }

    /// `[x y z]·c(p)·exp(ω(p))ᵀ + γ(p)`.
    pub fn apply(&self, p: Point3) -> Point3 {
        let local = self.local_similarity(p);
        let r = rotation_matrix(&local.rotation_vector_rad);
        Point3::from(r * p.coords * local.scale + Vector3::from(local.offset_m))
    }

    /// [`Self::apply`] of each point of a path, appended to `out`, by
    /// Rodrigues' formula `exp(ω)·p = p + A·(ω × p) + B·(ω × (ω × p))`,
    /// `A = sin θ / θ`, `B = (1 − cos θ)/θ²`, `θ = ‖ω‖`, without a sine and
    /// cosine a point: `ω` is a hyperplane, so `θ` stays near its value at
    /// the first point of each block of 32, and `(sin θ, cos θ)` is that
    /// point's turned by the difference (as the 2-D
    /// [`crate::fit::VariableSimilarity::apply_path`]); a point whose `θ`
    /// moved more than 0.125 rad is mapped exactly. Within a few ulps of
    /// [`Self::apply`]; deterministic (the blocks start at fixed indices).
    pub fn apply_path(&self, points: &[Point3], out: &mut Vec<Point3>) {
        apply_path_of(self, points, out);
    }
}

/// [`VariableSimilarity3::apply_path`]'s loop, compiled also for AVX2 (the
/// same bits; see Cargo.toml's `multiversion`).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn apply_path_of(mapping: &VariableSimilarity3, points: &[Point3], out: &mut Vec<Point3>) {
    {
        let planes = &mapping.planes;
        map_path(
            points,
            out,
            Point3::origin(),
            |p| {
                let w = Vector3::new(
                    plane_at(&planes.omega_x_rad, p),
                    plane_at(&planes.omega_y_rad, p),
                    plane_at(&planes.omega_z_rad, p),
                );
                (w.norm(), w)
            },
            |p, w, theta, (sin, cos)| {
                let (a, b) = rodrigues_coefficients(theta, sin, cos);
                let wx = w.cross(&p.coords);
                let rotated = p.coords + wx * a + w.cross(&wx) * b;
                let c = plane_at(&planes.scale, p);
                Point3::new(
                    c * rotated.x + plane_at(&planes.offset_x_m, p),
                    c * rotated.y + plane_at(&planes.offset_y_m, p),
                    c * rotated.z + plane_at(&planes.offset_z_m, p),
                )
            },
            |p| mapping.apply(p),
        );
    }
}

/// Below this rotation angle, Rodrigues' `A` and `B` by their series, radians.
const SERIES_ANGLE_RAD: f64 = 1e-6;

/// Rodrigues' `A = sin θ / θ` and `B = (1 − cos θ)/θ²` from `θ`, `sin θ`,
/// `cos θ`: for `θ < 1e-6` their series `1 − θ²/6` and `1/2 − θ²/24`
/// (the next terms below 1e-25); `B` as `A²/(1 + cos θ)` while `cos θ > 0`,
/// which does not cancel as `1 − cos θ` does at small angles.
fn rodrigues_coefficients(theta: f64, sin: f64, cos: f64) -> (f64, f64) {
    if theta < SERIES_ANGLE_RAD {
        let t2 = theta * theta;
        return (1.0 - t2 / 6.0, 0.5 - t2 / 24.0);
    }
    let a = sin / theta;
    let b = if cos > 0.0 {
        a * a / (1.0 + cos)
    } else {
        (1.0 - cos) / (theta * theta)
    };
    (a, b)
}
