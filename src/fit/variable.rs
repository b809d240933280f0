//! Variable similarity (paper eq. 5): a similarity whose parameters vary
//! linearly over the human workspace,
//! `[x' y'] = [x y]·c(x,y)·T(θ(x,y)) + [γ1(x,y) γ2(x,y)]`, each of θ, c, γ1, γ2
//! a plane `p(x, y) = a·x + b·y + c` (12 parameters).
//!
//! Fitting (DESIGN.md §2): each recording is cut into consecutive,
//! non-overlapping windows of `n = round(segment_s · 120)` grid samples,
//! starting at its first pair; a window that misses a sample (a gap) is
//! skipped, as is one whose human RMS spread about its mean is below 5 mm;
//! the trailing remainder is dropped. A similarity fitted to each window gives
//! `(θ_k, c_k, γ1_k, γ2_k)` at the window's first human point `(x_k, y_k)`,
//! and each parameter gets a least-squares plane over those points. The plane
//! fits need only the sums in [`PlaneMoments`], which add across recordings.

use std::ops::{Add, AddAssign, Sub, SubAssign};

use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

use super::moments::Moments;
use super::similarity::Similarity;
use super::{FitError, PairsRef, Point};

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

/// How a recording's windows were used.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SegmentCounts {
    pub used: u64,
    pub skipped_spread: u64,
    pub skipped_gap: u64,
}

/// Cuts one recording into segments of `segment_samples` grid samples and
/// fits a similarity to each usable one (see the module docs).
pub fn segment_fits(
    pairs: PairsRef<'_>,
    segment_samples: usize,
) -> (Vec<SegmentFit>, SegmentCounts) {
    let scan = scan_segments(pairs, segment_samples);
    (scan.fits, scan.counts)
}

/// What one pass over a recording yields: the moments of all its pairs
/// (merged window by window), the segment fits and their counts.
pub(crate) struct SegmentScan {
    pub moments: Moments,
    pub fits: Vec<SegmentFit>,
    pub counts: SegmentCounts,
}

/// One pass over a recording. Shared by [`segment_fits`] and
/// [`super::FitStats::from_pairs`] so a recording is read once.
pub(crate) fn scan_segments(pairs: PairsRef<'_>, segment_samples: usize) -> SegmentScan {
    scan_segments_with_prefix(pairs, segment_samples, pairs.len()).0
}

/// As [`scan_segments`], and the scan of the first `prefix` pairs
/// (`prefix ≤ len`) taken on the way: its windows are the whole scan's
/// windows that end by the prefix's last sample, so both scans come out of
/// one pass, bit for bit what two passes give. The prefix's fits are the
/// first `prefix_fits` of the whole scan's.
pub(crate) fn scan_segments_with_prefix(
    pairs: PairsRef<'_>,
    segment_samples: usize,
    prefix: usize,
) -> (SegmentScan, (Moments, usize, SegmentCounts)) {
    let mut total = Moments::empty();
    let mut fits = Vec::new();
    let mut counts = SegmentCounts::default();
    let (Some(&first_k), Some(&last_k)) = (pairs.sample_index.first(), pairs.sample_index.last())
    else {
        let empty = SegmentScan {
            moments: total,
            fits,
            counts,
        };
        return (empty, (Moments::empty(), 0, counts));
    };
    let prefix = prefix.min(pairs.len());
    let prefix_last_k = prefix
        .checked_sub(1)
        .map(|i| u64::from(pairs.sample_index[i]));
    // Taken when the first window past the prefix's last sample comes (or at the end).
    let mut prefix_scan = (prefix == 0).then(|| (Moments::empty(), 0, SegmentCounts::default()));
    let n = segment_samples as u64;
    let mut pair = 0usize;
    let mut window_start = u64::from(first_k);
    while n > 0 && window_start + n - 1 <= u64::from(last_k) {
        if prefix_scan.is_none() && prefix_last_k.is_some_and(|k| window_start + n - 1 > k) {
            let rest = Moments::from_pairs(pairs.slice(pair..prefix));
            prefix_scan = Some((total + rest, fits.len(), counts));
        }
        let window_end = window_start + n;
        let first_pair = pair;
        while pair < pairs.len() && u64::from(pairs.sample_index[pair]) < window_end {
            pair += 1;
        }
        window_start = window_end;
        let window = pairs.slice(first_pair..pair);
        let moments = Moments::from_pairs(window);
        total += moments;
        if (pair - first_pair) as u64 != n {
            counts.skipped_gap += 1;
            continue;
        }
        let spread_m = moments.human_rms_spread_m();
        if spread_m.is_nan() || spread_m < MIN_SEGMENT_SPREAD_M {
            counts.skipped_spread += 1;
            continue;
        }
        let similarity = Similarity::fit_unchecked(&moments, false);
        counts.used += 1;
        fits.push(SegmentFit {
            start_human_m: window.human_m[0],
            theta_rad: similarity.theta_rad,
            scale: similarity.scale,
            offset_m: similarity.offset_m,
        });
    }
    let prefix_scan = prefix_scan.unwrap_or_else(|| {
        let rest = Moments::from_pairs(pairs.slice(pair.min(prefix)..prefix));
        (total + rest, fits.len(), counts)
    });
    // The trailing remainder: no segment, but part of the recording.
    total += Moments::from_pairs(pairs.slice(pair..pairs.len()));
    let scan = SegmentScan {
        moments: total,
        fits,
        counts,
    };
    (scan, prefix_scan)
}

/// Sums for the four least-squares planes over segment start points `u = (x, y, 1)`:
/// `Σ u uᵀ` and `Σ u·p_j` for `p = (θ, c, γ1, γ2)`. Add and subtract like [`Moments`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlaneMoments {
    /// Grid samples per segment these sums were built with (0 when empty).
    segment_samples: usize,
    counts: SegmentCounts,
    uu: [[f64; 3]; 3],
    up: [[f64; 3]; 4],
}

impl PlaneMoments {
    pub fn empty() -> Self {
        Self::default()
    }

    /// Sums over segments fitted with `segment_samples` samples each.
    pub fn from_segments(
        segments: &[SegmentFit],
        counts: SegmentCounts,
        segment_samples: usize,
    ) -> Self {
        let mut sums = Self {
            segment_samples,
            counts,
            ..Self::default()
        };
        for segment in segments {
            let u = [segment.start_human_m.x, segment.start_human_m.y, 1.0];
            let p = segment.parameters();
            for j in 0..3 {
                for k in 0..3 {
                    sums.uu[j][k] += u[j] * u[k];
                }
                for (param, up) in p.iter().zip(sums.up.iter_mut()) {
                    up[j] += u[j] * param;
                }
            }
        }
        sums
    }

    pub fn counts(&self) -> SegmentCounts {
        self.counts
    }

    pub fn segment_samples(&self) -> usize {
        self.segment_samples
    }

    /// True when every sum is finite.
    pub fn is_finite(&self) -> bool {
        self.uu
            .iter()
            .flatten()
            .chain(self.up.iter().flatten())
            .all(|v| v.is_finite())
    }

    fn combine(&mut self, other: &Self, sign: f64) {
        debug_assert!(
            self.segment_samples == 0
                || other.segment_samples == 0
                || self.segment_samples == other.segment_samples,
            "plane moments of different segment lengths combined"
        );
        if self.segment_samples == 0 {
            self.segment_samples = other.segment_samples;
        }
        for j in 0..3 {
            for k in 0..3 {
                self.uu[j][k] += sign * other.uu[j][k];
            }
            for p in 0..4 {
                self.up[p][j] += sign * other.up[p][j];
            }
        }
    }
}

impl AddAssign for PlaneMoments {
    fn add_assign(&mut self, other: Self) {
        self.combine(&other, 1.0);
        self.counts.used += other.counts.used;
        self.counts.skipped_spread += other.counts.skipped_spread;
        self.counts.skipped_gap += other.counts.skipped_gap;
    }
}

impl SubAssign for PlaneMoments {
    fn sub_assign(&mut self, other: Self) {
        self.combine(&other, -1.0);
        self.counts.used = self.counts.used.saturating_sub(other.counts.used);
        self.counts.skipped_spread = self
            .counts
            .skipped_spread
            .saturating_sub(other.counts.skipped_spread);
        self.counts.skipped_gap = self
            .counts
            .skipped_gap
            .saturating_sub(other.counts.skipped_gap);
        if self.counts.used == 0 {
            self.uu = [[0.0; 3]; 3];
            self.up = [[0.0; 3]; 4];
        }
    }
}

impl Add for PlaneMoments {
    type Output = Self;
    fn add(mut self, other: Self) -> Self {
        self += other;
        self
    }
}

impl Sub for PlaneMoments {
    type Output = Self;
    fn sub(mut self, other: Self) -> Self {
        self -= other;
        self
    }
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
        let used = sums.counts.used;
        if used < MIN_SEGMENTS {
            return Err(FitError::TooFewSegments {
                usable: used,
                needed: MIN_SEGMENTS,
                counts: sums.counts,
            });
        }
        if !sums.is_finite() {
            return Err(FitError::NonFinite { pair: None });
        }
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
        Similarity {
            scale: plane_at(&self.planes.scale, p),
            theta_rad: plane_at(&self.planes.theta_rad, p),
            offset_m: [
                plane_at(&self.planes.offset_x_m, p),
                plane_at(&self.planes.offset_y_m, p),
            ],
            reflection: false,
        }
    }

    /// `[x' y'] = [x y]·c(x,y)·T(θ(x,y)) + γ(x,y)`.
    pub fn apply(&self, p: Point) -> Point {
        self.local_similarity(p).apply(p)
    }
}
