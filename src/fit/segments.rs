//! Variable-similarity segments, the same in 2-D and 3-D (docs/design.md §2,
//! §2.1): each recording is cut into consecutive, non-overlapping windows
//! of `n = round(segment_s · 120)` grid samples starting at its first pair;
//! a window that misses a sample (a gap) is skipped, as is one whose rotation
//! the dimension's rule finds undetermined; the trailing remainder is
//! dropped. The usable windows' similarities become sums for the
//! least-squares planes ([`PlaneMoments`]), which add across recordings.

use std::ops::{Add, AddAssign, Sub, SubAssign};

use super::PairsRef;
use super::space::Space;

/// How a recording's windows were used.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SegmentCounts {
    pub used: u64,
    pub skipped_spread: u64,
    pub skipped_gap: u64,
}

/// Pairs a block of [`blocked_moments`]: the moments are summed within
/// blocks, then the blocks' sums, so no sum runs over a whole recording.
const MOMENT_BLOCK_PAIRS: usize = 64;

/// The moments of `pairs`, summed in blocks of 64 pairs from the first: the
/// same bits whatever the segment length, so the fits that use no segments
/// (traditional, similarity, affine) do not move with it.
pub(crate) fn blocked_moments<S: Space>(pairs: PairsRef<'_, S::Point>) -> S::Moments {
    let mut total = S::Moments::default();
    let mut start = 0;
    while start < pairs.len() {
        let end = (start + MOMENT_BLOCK_PAIRS).min(pairs.len());
        total += S::moments(pairs.slice(start..end));
        start = end;
    }
    total
}

/// What a scan of a recording yields: the moments of all its pairs
/// ([`blocked_moments`]), the segment fits and their counts.
pub(crate) struct SegmentScan<S: Space> {
    pub moments: S::Moments,
    pub fits: Vec<S::Segment>,
    /// The pairs of each fit, in the same order.
    pub ranges: Vec<std::ops::Range<usize>>,
    pub counts: SegmentCounts,
}

/// One pass over a recording. Shared by [`super::segment_fits`] and
/// [`super::FitStats::from_pairs`] so a recording is read once.
pub(crate) fn scan_segments<S: Space>(
    pairs: PairsRef<'_, S::Point>,
    segment_samples: usize,
) -> SegmentScan<S> {
    scan_segments_with_prefix::<S>(pairs, segment_samples, pairs.len()).0
}

/// As [`scan_segments`], and the scan of the first `prefix` pairs
/// (`prefix ≤ len`) taken on the way: its windows are the whole scan's
/// windows that end by the prefix's last sample, so both scans come out of
/// one pass, bit for bit what two passes give. The prefix's fits are the
/// first `prefix_fits` of the whole scan's.
pub(crate) fn scan_segments_with_prefix<S: Space>(
    pairs: PairsRef<'_, S::Point>,
    segment_samples: usize,
    prefix: usize,
) -> (SegmentScan<S>, (S::Moments, usize, SegmentCounts)) {
    let total = blocked_moments::<S>(pairs);
    let mut fits = Vec::new();
    let mut ranges = Vec::new();
    let mut counts = SegmentCounts::default();
    let (Some(&first_k), Some(&last_k)) = (pairs.sample_index.first(), pairs.sample_index.last())
    else {
        let empty = SegmentScan {
            moments: total,
            fits,
            ranges,
            counts,
        };
        return (empty, (S::Moments::default(), 0, counts));
    };
    let prefix = prefix.min(pairs.len());
    let prefix_last_k = prefix
        .checked_sub(1)
        .map(|i| u64::from(pairs.sample_index[i]));
    // Taken when the first window past the prefix's last sample comes (or at the end).
    let mut prefix_scan =
        (prefix == 0).then(|| (S::Moments::default(), 0, SegmentCounts::default()));
    let n = segment_samples as u64;
    let mut pair = 0usize;
    let mut window_start = u64::from(first_k);
    while n > 0 && window_start + n - 1 <= u64::from(last_k) {
        if prefix_scan.is_none() && prefix_last_k.is_some_and(|k| window_start + n - 1 > k) {
            let moments = blocked_moments::<S>(pairs.slice(0..prefix));
            prefix_scan = Some((moments, fits.len(), counts));
        }
        let window_end = window_start + n;
        let first_pair = pair;
        while pair < pairs.len() && u64::from(pairs.sample_index[pair]) < window_end {
            pair += 1;
        }
        window_start = window_end;
        let window = pairs.slice(first_pair..pair);
        let moments = S::moments(window);
        if (pair - first_pair) as u64 != n {
            counts.skipped_gap += 1;
            continue;
        }
        match S::segment(&moments, window.human_m[0]) {
            Some(fit) => {
                counts.used += 1;
                fits.push(fit);
                ranges.push(first_pair..pair);
            }
            None => counts.skipped_spread += 1,
        }
    }
    let prefix_scan = prefix_scan.unwrap_or_else(|| {
        let moments = blocked_moments::<S>(pairs.slice(0..prefix));
        (moments, fits.len(), counts)
    });
    let scan = SegmentScan {
        moments: total,
        fits,
        ranges,
        counts,
    };
    (scan, prefix_scan)
}

/// Sums for the least-squares (hyper)planes over segment start points `u`:
/// `Σ u uᵀ` and `Σ u·p_j`. In 2-D `u = (x, y, 1)` and `p = (θ, c, γ1, γ2)`
/// (`U = 3`, `P = 4`); in 3-D `u = (x, y, z, 1)` and
/// `p = (ω1, ω2, ω3, c, γ1, γ2, γ3)` (`U = 4`, `P = 7`). Add and subtract like
/// [`super::Moments`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneMoments<const U: usize = 3, const P: usize = 4> {
    /// Grid samples per segment these sums were built with (0 when empty).
    pub(crate) segment_samples: usize,
    pub(crate) counts: SegmentCounts,
    pub(crate) uu: [[f64; U]; U],
    pub(crate) up: [[f64; U]; P],
}

impl<const U: usize, const P: usize> Default for PlaneMoments<U, P> {
    fn default() -> Self {
        Self {
            segment_samples: 0,
            counts: SegmentCounts::default(),
            uu: [[0.0; U]; U],
            up: [[0.0; U]; P],
        }
    }
}

impl<const U: usize, const P: usize> PlaneMoments<U, P> {
    pub fn empty() -> Self {
        Self::default()
    }

    /// Sums over segments fitted with `segment_samples` samples each, given
    /// as rows `(u, p)`: start point (with the trailing 1) and parameters.
    pub fn from_rows(
        rows: impl Iterator<Item = ([f64; U], [f64; P])>,
        counts: SegmentCounts,
        segment_samples: usize,
    ) -> Self {
        let mut sums = Self {
            segment_samples,
            counts,
            ..Self::default()
        };
        for (u, p) in rows {
            sums.add_row(&u, &p);
        }
        sums
    }

    /// `uu += u uᵀ`, `up[q] += p_q u`.
    #[inline]
    fn add_row(&mut self, u: &[f64; U], p: &[f64; P]) {
        for j in 0..U {
            for k in 0..U {
                self.uu[j][k] += u[j] * u[k];
            }
            for (param, up) in p.iter().zip(self.up.iter_mut()) {
                up[j] += u[j] * param;
            }
        }
    }

    /// One more used segment of `segment_samples` samples, its row `(u, p)`
    /// added: the sums [`Self::from_rows`] of that row alone would add
    /// (a bootstrap's drawn segments, which keep their rows, a third of the
    /// bytes of their sums).
    #[inline]
    pub fn add_segment(&mut self, u: &[f64; U], p: &[f64; P], segment_samples: usize) {
        debug_assert!(self.segment_samples == 0 || self.segment_samples == segment_samples);
        self.segment_samples = segment_samples;
        self.add_row(u, p);
        self.counts.used += 1;
    }

    /// The usable segments' count, or why the planes cannot be fitted:
    /// fewer than [`super::MIN_SEGMENTS`], or non-finite sums.
    pub(crate) fn usable_segments(&self) -> Result<u64, super::FitError> {
        let used = self.counts.used;
        if used < super::MIN_SEGMENTS {
            return Err(super::FitError::TooFewSegments {
                usable: used,
                needed: super::MIN_SEGMENTS,
                counts: self.counts,
            });
        }
        if !self.is_finite() {
            return Err(super::FitError::NonFinite { pair: None });
        }
        Ok(used)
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
        // Element by element over the arrays as laid out, so the loops run
        // several lanes wide (a bootstrap adds a subject's segments a
        // thousand times).
        let add = |mine: &mut [f64], theirs: &[f64]| {
            for (m, t) in mine.iter_mut().zip(theirs) {
                *m += sign * t;
            }
        };
        add(self.uu.as_flattened_mut(), other.uu.as_flattened());
        add(self.up.as_flattened_mut(), other.up.as_flattened());
    }
}

impl<const U: usize, const P: usize> AddAssign for PlaneMoments<U, P> {
    fn add_assign(&mut self, other: Self) {
        self.combine(&other, 1.0);
        self.counts.used += other.counts.used;
        self.counts.skipped_spread += other.counts.skipped_spread;
        self.counts.skipped_gap += other.counts.skipped_gap;
    }
}

impl<const U: usize, const P: usize> SubAssign for PlaneMoments<U, P> {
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
            self.uu = [[0.0; U]; U];
            self.up = [[0.0; U]; P];
        }
    }
}

impl<const U: usize, const P: usize> Add for PlaneMoments<U, P> {
    type Output = Self;
    fn add(mut self, other: Self) -> Self {
        self += other;
        self
    }
}

impl<const U: usize, const P: usize> Sub for PlaneMoments<U, P> {
    type Output = Self;
    fn sub(mut self, other: Self) -> Self {
        self -= other;
        self
    }
}
