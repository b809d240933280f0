//! The dimension a study is fitted in, chosen once per study (docs/design.md
//! §2.1): [`Planar`] is the paper's 2-D form, [`Spatial`] the 3-D one.
//! Everything above the solvers — pairs, statistics, segment scan, the
//! validation protocol — is written once over [`Space`].

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Sub, SubAssign};

use super::position::{Point, Point3, Position};
use super::segments::{PlaneMoments, SegmentCounts};
use super::{FitError, FitOptions, FitStats, Model, Moments, Parameter};

/// A dimension of fitting: its points, statistics, segments and mappings.
pub trait Space: Copy + Debug + Default + PartialEq + Send + Sync + 'static {
    /// 2 or 3.
    const DIMS: usize;
    /// The same dimension as a value.
    const DIMENSION: super::Dims;
    type Point: Position;
    /// [`Moments<4>`] or [`Moments<6>`].
    type Moments: Copy
        + Debug
        + Default
        + PartialEq
        + Send
        + Sync
        + AddAssign
        + SubAssign
        + Add<Output = Self::Moments>
        + Sub<Output = Self::Moments>;
    /// The similarity fitted to one variable-similarity segment.
    type Segment: Copy + Debug + PartialEq + Send + Sync;
    /// The sums of the variable similarity's least-squares (hyper)planes.
    type PlaneSums: Copy
        + Debug
        + Default
        + PartialEq
        + Send
        + Sync
        + AddAssign
        + SubAssign
        + Add<Output = Self::PlaneSums>
        + Sub<Output = Self::PlaneSums>;
    /// One segment's row of the plane sums: its start point with the
    /// trailing 1, and its parameters ([`PlaneMoments`]'s `(u, p)`).
    type PlaneRow: Copy + Debug + Send + Sync;
    /// A fitted mapping of this dimension.
    type Mapping: Clone + Debug + PartialEq + Send + Sync + serde::Serialize;

    fn moments(pairs: super::PairsRef<'_, Self::Point>) -> Self::Moments;
    fn moments_finite(moments: &Self::Moments) -> bool;
    /// The segment's similarity, or `None` when the segment is unusable
    /// (too little spread to determine its rotation).
    fn segment(window: &Self::Moments, start_human_m: Self::Point) -> Option<Self::Segment>;
    fn plane_sums(
        segments: &[Self::Segment],
        counts: SegmentCounts,
        segment_samples: usize,
    ) -> Self::PlaneSums;
    fn plane_sums_finite(sums: &Self::PlaneSums) -> bool;
    /// The segment's row of the plane sums.
    fn plane_row(segment: &Self::Segment) -> Self::PlaneRow;
    /// One more used segment of `segment_samples` in `sums`: `uu += u uᵀ`,
    /// `up += p uᵀ` (the bits [`Space::plane_sums`] of the segment alone adds).
    fn add_plane_row(sums: &mut Self::PlaneSums, row: &Self::PlaneRow, segment_samples: usize);
    /// Fits `model` to summed statistics.
    fn fit(
        model: Model,
        stats: &FitStats<Self>,
        options: &FitOptions,
    ) -> Result<Self::Mapping, FitError>;
    /// The model a mapping is of.
    fn model(mapping: &Self::Mapping) -> Model;
    /// The mapping's parameters, named, in a stable order.
    fn parameters(mapping: &Self::Mapping) -> Vec<Parameter>;
    /// Moments from flat raw sums about `shift` ([`Moments::from_flat_shifted_sums`]).
    fn moments_from_flat(count: u64, shift: &[f64], flat: &[f64]) -> Self::Moments;
    /// The means of the moments' components (human coordinates, then robot's).
    fn moments_means(moments: &Self::Moments) -> Vec<f64>;
    /// The robot position `mapping` commands for human position `p`.
    fn apply(mapping: &Self::Mapping, p: Self::Point) -> Self::Point;
    /// [`Space::apply`] to every point.
    fn apply_all(mapping: &Self::Mapping, points: &[Self::Point]) -> Vec<Self::Point> {
        points.iter().map(|&p| Self::apply(mapping, p)).collect()
    }
}

/// The paper's planar models.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Planar;

/// The 3-D models of docs/design.md §2.1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Spatial;

impl Space for Planar {
    const DIMS: usize = 2;
    const DIMENSION: super::Dims = super::Dims::Planar;
    type Point = Point;
    type Moments = Moments<4>;
    type Segment = super::SegmentFit;
    type PlaneSums = PlaneMoments<3, 4>;
    type PlaneRow = ([f64; 3], [f64; 4]);
    type Mapping = super::Mapping;

    fn moments(pairs: super::PairsRef<'_, Point>) -> Moments<4> {
        Moments::from_pairs(pairs)
    }
    fn moments_finite(moments: &Moments<4>) -> bool {
        moments.is_finite()
    }
    fn segment(window: &Moments<4>, start_human_m: Point) -> Option<super::SegmentFit> {
        super::variable::segment_fit(window, start_human_m)
    }
    fn plane_sums(
        segments: &[super::SegmentFit],
        counts: SegmentCounts,
        segment_samples: usize,
    ) -> PlaneMoments<3, 4> {
        PlaneMoments::from_rows(
            segments.iter().map(Self::plane_row),
            counts,
            segment_samples,
        )
    }
    fn plane_sums_finite(sums: &PlaneMoments<3, 4>) -> bool {
        sums.is_finite()
    }
    fn plane_row(s: &super::SegmentFit) -> ([f64; 3], [f64; 4]) {
        ([s.start_human_m.x, s.start_human_m.y, 1.0], s.parameters())
    }
    #[inline]
    fn add_plane_row(
        sums: &mut PlaneMoments<3, 4>,
        (u, p): &([f64; 3], [f64; 4]),
        segment_samples: usize,
    ) {
        sums.add_segment(u, p, segment_samples);
    }
    fn fit(
        model: Model,
        stats: &FitStats<Self>,
        options: &FitOptions,
    ) -> Result<super::Mapping, FitError> {
        super::fit(model, stats, options)
    }
    fn model(mapping: &super::Mapping) -> Model {
        mapping.model()
    }
    fn parameters(mapping: &super::Mapping) -> Vec<Parameter> {
        mapping.parameters()
    }
    fn moments_from_flat(count: u64, shift: &[f64], flat: &[f64]) -> Moments<4> {
        Moments::from_flat_shifted_sums(count, shift, flat)
    }
    fn moments_means(moments: &Moments<4>) -> Vec<f64> {
        (0..4).map(|j| moments.mean(j)).collect()
    }
    fn apply(mapping: &super::Mapping, p: Point) -> Point {
        mapping.apply(p)
    }
    fn apply_all(mapping: &super::Mapping, points: &[Point]) -> Vec<Point> {
        mapping.apply_all(points)
    }
}

impl Space for Spatial {
    const DIMS: usize = 3;
    const DIMENSION: super::Dims = super::Dims::Spatial;
    type Point = Point3;
    type Moments = Moments<6>;
    type Segment = super::spatial::SegmentFit3;
    type PlaneSums = PlaneMoments<4, 7>;
    type PlaneRow = ([f64; 4], [f64; 7]);
    type Mapping = super::spatial::Mapping3;

    fn moments(pairs: super::PairsRef<'_, Point3>) -> Moments<6> {
        Moments::from_pairs(pairs)
    }
    fn moments_finite(moments: &Moments<6>) -> bool {
        moments.is_finite()
    }
    fn segment(window: &Moments<6>, start_human_m: Point3) -> Option<Self::Segment> {
        super::spatial::segment_fit(window, start_human_m)
    }
    fn plane_sums(
        segments: &[Self::Segment],
        counts: SegmentCounts,
        segment_samples: usize,
    ) -> PlaneMoments<4, 7> {
        PlaneMoments::from_rows(
            segments.iter().map(Self::plane_row),
            counts,
            segment_samples,
        )
    }
    fn plane_sums_finite(sums: &PlaneMoments<4, 7>) -> bool {
        sums.is_finite()
    }
    fn plane_row(s: &Self::Segment) -> ([f64; 4], [f64; 7]) {
        let p = s.start_human_m;
        ([p.x, p.y, p.z, 1.0], s.parameters())
    }
    #[inline]
    fn add_plane_row(
        sums: &mut PlaneMoments<4, 7>,
        (u, p): &([f64; 4], [f64; 7]),
        segment_samples: usize,
    ) {
        sums.add_segment(u, p, segment_samples);
    }
    fn fit(
        model: Model,
        stats: &FitStats<Self>,
        options: &FitOptions,
    ) -> Result<Self::Mapping, FitError> {
        super::spatial::fit3(model, stats, options)
    }
    fn model(mapping: &super::spatial::Mapping3) -> Model {
        mapping.model()
    }
    fn parameters(mapping: &super::spatial::Mapping3) -> Vec<Parameter> {
        mapping.parameters()
    }
    fn moments_from_flat(count: u64, shift: &[f64], flat: &[f64]) -> Moments<6> {
        Moments::from_flat_shifted_sums(count, shift, flat)
    }
    fn moments_means(moments: &Moments<6>) -> Vec<f64> {
        (0..6).map(|j| moments.mean(j)).collect()
    }
    fn apply(mapping: &super::spatial::Mapping3, p: Point3) -> Point3 {
        mapping.apply(p)
    }
}
