//! Variable similarity (paper eq. 5): a similarity whose parameters vary
//! linearly over the human workspace,
//! `[x' y'] = [x y]·c(x,y)·T(θ(x,y)) + [γ1(x,y) γ2(x,y)]`, each of θ, c, γ1, γ2
//! a plane `p(x, y) = a·x + b·y + c` (12 parameters).
//!
//! Fitting (docs/design.md §2): each recording is cut into consecutive,
//! non-overlapping windows of `n = round(segment_s · 120)` grid samples,
//! starting at its first pair; a window that misses a sample (a gap) is
//! skipped, as is one whose human RMS spread about its mean is below 5 mm;
//! the trailing remainder is dropped. A similarity fitted to each window gives
//! `(θ_k, c_k, γ1_k, γ2_k)` at the window's first human point `(x_k, y_k)`,
//! and each parameter gets a least-squares plane over those points. The plane
//! fits need only the sums in [`PlaneMoments`], which add across recordings.

use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

use super::moments::Moments;
use super::segments::{PlaneMoments, scan_segments};
use super::similarity::Similarity;
use super::small_turn::map_path;
use super::space::Planar;
use super::{FitError, PairsRef, Point, SegmentCounts};

/// Segments whose human RMS spread about their mean is below this are skipped, metres.
pub const MIN_SEGMENT_SPREAD_M: f64 = 0.005;

/// A plane needs three segments at least.
pub const MIN_SEGMENTS: u64 = 3;

/// Smallest accepted eigenvalue ratio of the segment start positions' scatter.
const MIN_EIGEN_RATIO: f64 = 1e-12;

/// The similarity fitted to one segment, at its first human point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentFit {
    /// Human position of the segment's first pair, metres.
    pub start_human_m: Point,
    pub theta_rad: f64,
    pub scale: f64,
    pub offset_m: [f64; 2],
}

impl SegmentFit {
    /// The four parameters in plane order: θ, c, γ1, γ2.
    pub fn parameters(&self) -> [f64; 4] {
        [
            self.theta_rad,
            self.scale,
            self.offset_m[0],
            self.offset_m[1],
        ]
    }
}

/// Cuts one recording into segments of `segment_samples` grid samples and
/// fits a similarity to each usable one (see the module docs).
pub fn segment_fits(
    pairs: PairsRef<'_>,
    segment_samples: usize,
) -> (Vec<SegmentFit>, SegmentCounts) {
    let scan = scan_segments::<Planar>(pairs, segment_samples);
    (scan.fits, scan.counts)
}

/// The similarity of one window whose human RMS spread about its mean is
/// at least [`MIN_SEGMENT_SPREAD_M`], at its first human point.
pub(crate) fn segment_fit(window: &Moments, start_human_m: Point) -> Option<SegmentFit> {
    let spread_m = window.human_rms_spread_m();
    if spread_m.is_nan() || spread_m < MIN_SEGMENT_SPREAD_M {
        return None;
    }
    let similarity = Similarity::fit_unchecked(window, false);
    Some(SegmentFit {
        start_human_m,
        theta_rad: similarity.theta_rad(),
        scale: similarity.scale,
        offset_m: similarity.offset_m,
    })
}

/// Coefficients `[a, b, c]` of `p(x, y) = a·x + b·y + c` for each parameter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Planes {
    pub theta_rad: [f64; 3],
    pub scale: [f64; 3],
    pub offset_x_m: [f64; 3],
    pub offset_y_m: [f64; 3],
}

/// A fitted variable similarity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariableSimilarity {
    /// Segments the planes were fitted to.
    pub segments: u64,
    pub planes: Planes,
}

/// Evaluates `a·x + b·y + c`.
fn plane_at(plane: &[f64; 3], p: Point) -> f64 {
    plane[0] * p.x + plane[1] * p.y + plane[2]
}

impl VariableSimilarity {
    /// Least-squares planes from the summed segment statistics.
    pub fn fit(sums: &PlaneMoments) -> Result<Self, FitError> {
        let used = sums.usable_segments()?;
        // Centred normal equations: [a b] from the 2×2 scatter of the start
        // points, c = p̄ − a·x̄ − b·ȳ (identical to least squares on [x y 1]).
        let n = sums.uu[2][2];
        let (sx, sy) = (sums.uu[0][2], sums.uu[1][2]);
        let scatter = Matrix2::new(
            sums.uu[0][0] - sx * sx / n,
            sums.uu[0][1] - sx * sy / n,
            sums.uu[1][0] - sy * sx / n,
            sums.uu[1][1] - sy * sy / n,
        );
        let eigen = scatter.symmetric_eigenvalues();
        if !(eigen.max() > 0.0 && eigen.min() > MIN_EIGEN_RATIO * eigen.max()) {
            return Err(FitError::CollinearSegments { segments: used });
        }
        let cholesky = scatter
            .cholesky()
            .ok_or(FitError::CollinearSegments { segments: used })?;
        let plane = |up: &[f64; 3]| -> [f64; 3] {
            let sp = up[2];
            let rhs = nalgebra::Vector2::new(up[0] - sx * sp / n, up[1] - sy * sp / n);
            let ab = cholesky.solve(&rhs);
            [ab[0], ab[1], (sp - ab[0] * sx - ab[1] * sy) / n]
        };
        Ok(Self {
            segments: used,
            planes: Planes {
                theta_rad: plane(&sums.up[0]),
                scale: plane(&sums.up[1]),
                offset_x_m: plane(&sums.up[2]),
                offset_y_m: plane(&sums.up[3]),
            },
        })
    }

    /// The similarity in force at human position `p`.
    pub fn local_similarity(&self, p: Point) -> Similarity {
        Similarity::new(
            plane_at(&self.planes.scale, p),
            plane_at(&self.planes.theta_rad, p),
            [
                plane_at(&self.planes.offset_x_m, p),
                plane_at(&self.planes.offset_y_m, p),
            ],
            false,
        )
    }

    /// `[x' y'] = [x y]·c(x,y)·T(θ(x,y)) + γ(x,y)`.
    pub fn apply(&self, p: Point) -> Point {
        self.local_similarity(p).apply(p)
    }

    /// [`Self::apply`] of each point of a path, appended to `out`, without a
    /// sine and cosine a point: θ is a plane, so along a path it stays near
    /// its value at the first point `a` of each block of 32, and
    /// `(sin θ_i, cos θ_i)` is `(sin θ_a, cos θ_a)` turned by `δ = θ_i − θ_a`
    /// (angle addition, `sin δ` and `cos δ` by their series). A point whose
    /// `|δ|` passes 0.125 rad (a jump) is mapped exactly instead. No point
    /// depends on another's result, so nothing accumulates: within a few
    /// ulps of [`Self::apply`]. Deterministic: the blocks start at fixed
    /// indices of `points`.
    pub fn apply_path(&self, points: &[Point], out: &mut Vec<Point>) {
        apply_path_of(self, points, out);
    }
}

/// [`VariableSimilarity::apply_path`]'s loop, compiled also for AVX2 (the
/// same bits; see Cargo.toml's `multiversion`).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn apply_path_of(mapping: &VariableSimilarity, points: &[Point], out: &mut Vec<Point>) {
    {
        let planes = &mapping.planes;
        map_path(
            points,
            out,
            Point::origin(),
            |p| (plane_at(&planes.theta_rad, p), ()),
            |p, (), _, (sin, cos)| {
                let c = plane_at(&planes.scale, p);
                Point::new(
                    c * (p.x * cos - p.y * sin) + plane_at(&planes.offset_x_m, p),
                    c * (p.x * sin + p.y * cos) + plane_at(&planes.offset_y_m, p),
                )
            },
            |p| mapping.apply(p),
        );
    }
}
