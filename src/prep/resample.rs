//! The two streams onto the 120 Hz grid (docs/design.md §2, steps 1–2).

use std::borrow::Cow;

use super::PrepError;
use crate::fit::{Point, Point3, Position};
use crate::session::StampedPoint;

/// A position the pre-processing carries: [`Point`] (the paper's x, y; z
/// ignored) or [`Point3`] (x, y and the session's z).
pub trait SamplePosition: Position + Default {
    /// The position of a session sample.
    fn from_sample(sample: &StampedPoint) -> Self;
    /// `a + (b − a)·w`, coordinate by coordinate.
    fn lerp(a: Self, b: Self, w: f64) -> Self;
    /// The coordinate plane the time alignment compares a recording in,
    /// chosen from its resampled robot stream.
    fn alignment_plane(robot_m: &[Self]) -> AlignmentPlane;
    /// The position seen in `plane`.
    fn in_plane(&self, plane: AlignmentPlane) -> Point;
    /// A grid seen in `plane` (borrowed when it is planar already).
    fn grid_in_plane(grid: &HumanGrid<Self>, plane: AlignmentPlane) -> Cow<'_, HumanGrid<Point>>;
    /// A stream seen in `plane` (borrowed when it is planar already).
    fn stream_in_plane(points: &[Self], plane: AlignmentPlane) -> Cow<'_, [Point]>;
}

/// A coordinate plane of the shoulder frame, as the time alignment sees a
/// recording: a 2-D similarity (proper rotation) is fitted to the two
/// streams' orthographic projections onto it (docs/design.md §2, step 3).
///
/// A 3-D recording is seen in the coordinate plane most nearly parallel to
/// its robot path: the plane across the axis with the largest component of
/// the path's normal (its covariance's least eigenvector). Any plane would
/// let the fit rotate; this one keeps a mirror a mirror. Seen from above, a
/// path in a vertical plane is a line, on which a half-turn looks like a
/// mirror, so a figure eight shifted by half its period fits as well as the
/// true offset (measured: 3 of the 3-D demo's 36 vertical recordings
/// aligned 6–12 s off when every recording was seen from above).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AlignmentPlane {
    /// x, y: from above (the paper's plane; every planar recording).
    Horizontal,
    /// x, z: from the front (a path in a vertical plane facing the subject).
    Frontal,
    /// y, z: from the side.
    Sagittal,
}

impl AlignmentPlane {
    /// The plane across the largest component of `normal`; ties go to the
    /// earlier plane in the order horizontal, frontal, sagittal.
    pub fn across(normal: nalgebra::Vector3<f64>) -> Self {
        let [x, y, z] = [normal.x.abs(), normal.y.abs(), normal.z.abs()];
        if z >= x && z >= y {
            Self::Horizontal
        } else if y >= x {
            Self::Frontal
        } else {
            Self::Sagittal
        }
    }

    /// The plane most nearly parallel to `points`: across the least
    /// eigenvector of their covariance (horizontal for fewer than 3 points).
    pub fn of_points(points: &[Point3]) -> Self {
        if points.len() < 3 {
            return Self::Horizontal;
        }
        let n = points.len() as f64;
        let mean = points
            .iter()
            .map(|p| p.coords)
            .sum::<nalgebra::Vector3<f64>>()
            / n;
        let covariance = points
            .iter()
            .map(|p| (p.coords - mean) * (p.coords - mean).transpose())
            .sum::<nalgebra::Matrix3<f64>>()
            / n;
        let eigen = covariance.symmetric_eigen();
        let least = eigen.eigenvalues.imin();
        if !eigen.eigenvalues.iter().all(|v| v.is_finite()) {
            return Self::Horizontal;
        }
        Self::across(eigen.eigenvectors.column(least).into_owned())
    }

    /// The plane's name as `inspect` prints it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Horizontal => "horizontal",
            Self::Frontal => "frontal",
            Self::Sagittal => "sagittal",
        }
    }

    /// `p` projected onto the plane.
    pub fn project(self, p: Point3) -> Point {
        match self {
            Self::Horizontal => Point::new(p.x, p.y),
            Self::Frontal => Point::new(p.x, p.z),
            Self::Sagittal => Point::new(p.y, p.z),
        }
    }
}

impl SamplePosition for Point {
    fn from_sample(sample: &StampedPoint) -> Self {
        sample.position_m
    }
    fn lerp(a: Self, b: Self, w: f64) -> Self {
        a + (b - a) * w
    }
    fn alignment_plane(_: &[Self]) -> AlignmentPlane {
        AlignmentPlane::Horizontal
    }
    fn in_plane(&self, _: AlignmentPlane) -> Point {
        *self
    }
    fn grid_in_plane(grid: &HumanGrid<Self>, _: AlignmentPlane) -> Cow<'_, HumanGrid<Point>> {
        Cow::Borrowed(grid)
    }
    fn stream_in_plane(points: &[Self], _: AlignmentPlane) -> Cow<'_, [Point]> {
        Cow::Borrowed(points)
    }
}

impl SamplePosition for Point3 {
    fn from_sample(sample: &StampedPoint) -> Self {
        Point3::new(sample.position_m.x, sample.position_m.y, sample.z_m)
    }
    fn lerp(a: Self, b: Self, w: f64) -> Self {
        a + (b - a) * w
    }
    fn alignment_plane(robot_m: &[Self]) -> AlignmentPlane {
        AlignmentPlane::of_points(robot_m)
    }
    fn in_plane(&self, plane: AlignmentPlane) -> Point {
        plane.project(*self)
    }
    fn grid_in_plane(grid: &HumanGrid<Self>, plane: AlignmentPlane) -> Cow<'_, HumanGrid<Point>> {
        Cow::Owned(HumanGrid {
            positions_m: grid.positions_m.iter().map(|p| p.in_plane(plane)).collect(),
            valid: grid.valid.clone(),
        })
    }
    fn stream_in_plane(points: &[Self], plane: AlignmentPlane) -> Cow<'_, [Point]> {
        Cow::Owned(points.iter().map(|p| p.in_plane(plane)).collect())
    }
}

const NS_PER_S: i128 = 1_000_000_000;
const RATE_HZ: i128 = 120;

/// Longest stream accepted, seconds (a day: far beyond any session).
const MAX_SPAN_S: i128 = 86_400;

/// The human stream on its 120 Hz grid: sample `i` sits at index
/// `round((t_i − t_0)·120)`; an index no sample hit is a gap.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HumanGrid<P = Point> {
    /// Positions, metres (gaps hold the origin; see `valid`).
    pub positions_m: Vec<P>,
    pub valid: Vec<bool>,
}

impl<P> HumanGrid<P> {
    pub fn len(&self) -> usize {
        self.positions_m.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions_m.is_empty()
    }

    /// Number of grid indices with a sample.
    pub fn valid_count(&self) -> usize {
        self.valid.iter().filter(|&&v| v).count()
    }
}

/// Places human samples on the grid. Stamps must not decrease (the reader
/// checks); two samples on one index are an error.
pub fn human_grid<P: SamplePosition>(samples: &[StampedPoint]) -> Result<HumanGrid<P>, PrepError> {
    let Some(first) = samples.first() else {
        return Err(PrepError::TooFewSamples {
            stream: "human",
            got: 0,
            needed: 2,
        });
    };
    let span_ns = i128::from(samples[samples.len() - 1].stamp_ns - first.stamp_ns);
    if span_ns > MAX_SPAN_S * NS_PER_S {
        return Err(PrepError::TooLong {
            stream: "human",
            span_s: span_ns as f64 / 1e9,
        });
    }
    // round(Δt·120) with Δt ≥ 0, in exact integer arithmetic (halves round up).
    let grid_index = |s: &StampedPoint| -> i64 {
        let delta_ns = i128::from(s.stamp_ns - first.stamp_ns);
        ((delta_ns * RATE_HZ + NS_PER_S / 2) / NS_PER_S) as i64
    };
    let len = grid_index(&samples[samples.len() - 1]) as usize + 1;
    let mut grid = HumanGrid {
        positions_m: vec![P::default(); len],
        valid: vec![false; len],
    };
    let mut owner = vec![usize::MAX; len];
    for (i, sample) in samples.iter().enumerate() {
        let g = grid_index(sample);
        let slot = g as usize;
        if grid.valid[slot] {
            return Err(PrepError::DuplicateHumanSample {
                first: owner[slot],
                second: i,
                grid_index: g,
            });
        }
        grid.positions_m[slot] = P::from_sample(sample);
        grid.valid[slot] = true;
        owner[slot] = i;
    }
    Ok(grid)
}

/// The robot stream linearly interpolated at `t_0 + k/120`,
/// `k = 0 … floor((t_last − t_0)·120)`. Samples with equal stamps: the later wins.
pub fn resample_robot<P: SamplePosition>(samples: &[StampedPoint]) -> Result<Vec<P>, PrepError> {
    if samples.len() < 2 {
        return Err(PrepError::TooFewSamples {
            stream: "robot",
            got: samples.len(),
            needed: 2,
        });
    }
    let t0 = samples[0].stamp_ns;
    let span_ns = i128::from(samples[samples.len() - 1].stamp_ns - t0);
    if span_ns > MAX_SPAN_S * NS_PER_S {
        return Err(PrepError::TooLong {
            stream: "robot",
            span_s: span_ns as f64 / 1e9,
        });
    }
    let count = (span_ns * RATE_HZ / NS_PER_S) as usize + 1;
    let seconds = |s: &StampedPoint| (s.stamp_ns - t0) as f64 * 1e-9;
    let mut out = Vec::with_capacity(count);
    let mut i = 0usize;
    for k in 0..count {
        let t_s = k as f64 / 120.0;
        // Advance to the last sample at or before t (ties: the later sample).
        while i + 1 < samples.len() && seconds(&samples[i + 1]) <= t_s {
            i += 1;
        }
        if i + 1 == samples.len() {
            out.push(P::from_sample(&samples[i]));
            continue;
        }
        let (a, b) = (&samples[i], &samples[i + 1]);
        let (ta, tb) = (seconds(a), seconds(b));
        let w = (t_s - ta) / (tb - ta);
        out.push(P::lerp(P::from_sample(a), P::from_sample(b), w));
    }
    Ok(out)
}
