//! The two streams onto the 120 Hz grid (DESIGN.md §2, steps 1–2).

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
    /// The horizontal part (x, y): what the time alignment compares.
    fn planar(&self) -> Point;
    /// The horizontal part of a grid (borrowed when it is one already).
    fn planar_grid(grid: &HumanGrid<Self>) -> Cow<'_, HumanGrid<Point>>;
    /// The horizontal part of a stream (borrowed when it is one already).
    fn planar_stream(points: &[Self]) -> Cow<'_, [Point]>;
}

impl SamplePosition for Point {
    fn from_sample(sample: &StampedPoint) -> Self {
        sample.position_m
    }
    fn lerp(a: Self, b: Self, w: f64) -> Self {
        a + (b - a) * w
    }
    fn planar(&self) -> Point {
        *self
    }
    fn planar_grid(grid: &HumanGrid<Self>) -> Cow<'_, HumanGrid<Point>> {
        Cow::Borrowed(grid)
    }
    fn planar_stream(points: &[Self]) -> Cow<'_, [Point]> {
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
    fn planar(&self) -> Point {
        Point::new(self.x, self.y)
    }
    fn planar_grid(grid: &HumanGrid<Self>) -> Cow<'_, HumanGrid<Point>> {
        Cow::Owned(HumanGrid {
            positions_m: grid.positions_m.iter().map(Self::planar).collect(),
            valid: grid.valid.clone(),
        })
    }
    fn planar_stream(points: &[Self]) -> Cow<'_, [Point]> {
        Cow::Owned(points.iter().map(Self::planar).collect())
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
