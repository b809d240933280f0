//! The moving-block bootstrap of a fit's statistics (Künsch 1989; Politis &
//! Romano 1994 for its blocks), docs/uncertainty.md.
//!
//! The 120 Hz pairs of a recording are strongly autocorrelated, so a
//! resample draws *blocks* of `b = round(block_s · 120)` consecutive pairs
//! with replacement within each recording: `⌈n/b⌉` blocks whose starts are
//! uniform in `0 … n − b`, the last cut so the resample has `n` pairs again.
//! The variable similarity's planes are resampled by whole segments: as many
//! of the recording's usable segments as it has, with replacement.
//!
//! Every fit is a function of summed statistics, so a resample is a sum of
//! block statistics, never a refit from points: prefix sums of the pairs'
//! raw moments (about the recording's mean, which keeps them small) give any
//! block's sums as a difference, and each segment's plane sums are kept.
//! Pure and serial; the caller runs resamples in parallel, each with its own
//! generator ([`resample_rng`]), so the result does not depend on threads.

use std::ops::Range;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::segments::{SegmentCounts, scan_segments};
use super::{FitError, FitStats, PairsRef, Position, Space};
use crate::SAMPLE_RATE_HZ;

/// Resamples by default.
pub const DEFAULT_RESAMPLES: usize = 1000;

/// Block length by default, seconds (about five correlation times of a
/// subject's arm at 120 Hz; docs/uncertainty.md).
pub const DEFAULT_BLOCK_S: f64 = 2.0;

/// Most resamples accepted (the intervals settle long before).
pub const MAX_RESAMPLES: usize = 100_000;

/// How a bootstrap resamples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BootstrapOptions {
    pub resamples: usize,
    /// Block length, seconds (whole 120 Hz samples: `round(block_s · 120)`).
    pub block_s: f64,
    pub seed: u64,
}

impl Default for BootstrapOptions {
    fn default() -> Self {
        Self {
            resamples: DEFAULT_RESAMPLES,
            block_s: DEFAULT_BLOCK_S,
            seed: 0,
        }
    }
}

/// Why a bootstrap cannot run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BootstrapError {
    #[error("resamples: {0}; the bootstrap needs 1 to {MAX_RESAMPLES}")]
    Resamples(usize),
    #[error("block length {0} s: must be a finite number of seconds of at least one 120 Hz sample")]
    BlockLength(f64),
    #[error(
        "a block of {block_samples} samples ({block_s} s) is longer than the recording's {pairs} pairs: \
         choose a shorter block"
    )]
    BlockLongerThanRecording {
        block_samples: usize,
        block_s: f64,
        pairs: usize,
    },
    #[error(transparent)]
    Fit(#[from] FitError),
}

impl BootstrapOptions {
    /// The block length in pairs, `round(block_s · 120)`, after checking the options.
    pub fn block_samples(&self) -> Result<usize, BootstrapError> {
        if self.resamples == 0 || self.resamples > MAX_RESAMPLES {
            return Err(BootstrapError::Resamples(self.resamples));
        }
        let samples = (self.block_s * SAMPLE_RATE_HZ).round();
        if !(self.block_s.is_finite() && samples >= 1.0 && samples <= u32::MAX as f64) {
            return Err(BootstrapError::BlockLength(self.block_s));
        }
        Ok(samples as usize)
    }
}

/// One recording, ready to be resampled: prefix sums of its pairs' raw
/// moments and each usable segment's plane sums.
#[derive(Clone, Debug)]
pub struct RecordingBlocks<S: Space> {
    pairs: usize,
    block_samples: usize,
    /// The recording's mean of each component: the shift of the raw sums.
    shift: Vec<f64>,
    /// `(pairs + 1) × flat` prefix sums: row `i` sums pairs `0 … i − 1`.
    prefix: Vec<f64>,
    /// Sums per row ([`super::Moments::FLAT_SUMS`]).
    flat: usize,
    /// Plane sums of each usable segment, and its pairs.
    segments: Vec<(S::PlaneSums, Range<usize>)>,
}

/// What one resample drew from one recording: its blocks (pair ranges,
/// in drawing order) and its segments (indices into the recording's usable ones).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Draw {
    pub blocks: Vec<Range<usize>>,
    pub segments: Vec<usize>,
}

impl<S: Space> RecordingBlocks<S> {
    /// Prefix sums and segments of one recording (checked as
    /// [`FitStats::from_pairs`] checks it); blocks of `block_samples` pairs.
    pub fn new(
        pairs: PairsRef<'_, S::Point>,
        segment_samples: usize,
        block_samples: usize,
        block_s: f64,
    ) -> Result<Self, BootstrapError> {
        pairs.validate_layout()?;
        if let Some(pair) = pairs.first_non_finite() {
            return Err(FitError::NonFinite { pair: Some(pair) }.into());
        }
        let n = pairs.len();
        if block_samples == 0 || block_samples > n {
            return Err(BootstrapError::BlockLongerThanRecording {
                block_samples,
                block_s,
                pairs: n,
            });
        }
        let dims = S::Point::DIMS;
        let components = 2 * dims;
        let flat = components + components * (components + 1) / 2;
        let component = |i: usize, j: usize| {
            if j < dims {
                pairs.human_m[i].coord(j)
            } else {
                pairs.robot_m[i].coord(j - dims)
            }
        };
        let shift: Vec<f64> = (0..components)
            .map(|j| (0..n).map(|i| component(i, j)).sum::<f64>() / n as f64)
            .collect();
        let mut prefix = vec![0.0; (n + 1) * flat];
        let mut d = vec![0.0; components];
        for i in 0..n {
            for (j, dj) in d.iter_mut().enumerate() {
                *dj = component(i, j) - shift[j];
            }
            let (done, rest) = prefix.split_at_mut((i + 1) * flat);
            let (previous, row) = (&done[i * flat..], &mut rest[..flat]);
            for j in 0..components {
                row[j] = previous[j] + d[j];
            }
            let mut at = components;
            for j in 0..components {
                for k in j..components {
                    row[at] = previous[at] + d[j] * d[k];
                    at += 1;
                }
            }
        }
        let scan = scan_segments::<S>(pairs, segment_samples);
        let one = SegmentCounts {
            used: 1,
            ..SegmentCounts::default()
        };
        let segments = scan
            .fits
            .iter()
            .zip(scan.ranges)
            .map(|(fit, range)| {
                (
                    S::plane_sums(std::slice::from_ref(fit), one, segment_samples),
                    range,
                )
            })
            .collect();
        Ok(Self {
            pairs: n,
            block_samples,
            shift,
            prefix,
            flat,
            segments,
        })
    }
}

impl<S: Space> RecordingBlocks<S> {
    /// Pairs in the recording (and in each of its resamples).
    pub fn pairs(&self) -> usize {
        self.pairs
    }

    /// The usable segments' pairs, in order.
    pub fn segment_ranges(&self) -> impl Iterator<Item = Range<usize>> + '_ {
        self.segments.iter().map(|(_, range)| range.clone())
    }

    /// Draws one resample's blocks and segments into `draw` (cleared first).
    pub fn draw(&self, rng: &mut impl Rng, draw: &mut Draw) {
        draw.blocks.clear();
        draw.segments.clear();
        let (n, b) = (self.pairs, self.block_samples);
        let mut taken = 0;
        while taken < n {
            let len = b.min(n - taken);
            // Circular: a block that runs past the end goes on at the start.
            let start = rng.random_range(0..n);
            let end = start + len;
            if end <= n {
                draw.blocks.push(start..end);
            } else {
                draw.blocks.push(start..n);
                draw.blocks.push(0..end - n);
            }
            taken += len;
        }
        let k = self.segments.len();
        draw.segments.extend((0..k).map(|_| rng.random_range(0..k)));
    }

    /// The statistics of the resample `draw`: block sums from the prefix
    /// sums, and the drawn segments' plane sums.
    pub fn stats(&self, draw: &Draw) -> FitStats<S> {
        let f = self.flat;
        let mut sums = [0.0f64; 27];
        let sums = &mut sums[..f];
        let mut count = 0u64;
        for block in &draw.blocks {
            let (lo, hi) = (
                &self.prefix[block.start * f..],
                &self.prefix[block.end * f..],
            );
            for t in 0..f {
                sums[t] += hi[t] - lo[t];
            }
            count += block.len() as u64;
        }
        let moments = S::moments_from_flat(count, &self.shift, sums);
        let mut planes = S::PlaneSums::default();
        for &segment in &draw.segments {
            planes += self.segments[segment].0;
        }
        FitStats { moments, planes }
    }
}

/// The generator of resample `resample` of stream `stream` (a subject, say)
/// under `seed`: ChaCha8 with its own stream and word position, so any
/// resample can be drawn alone, on any thread, and always alike.
pub fn resample_rng(seed: u64, stream: u64, resample: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    // 2^32 words a resample: far more than any resample draws.
    rng.set_word_pos((resample as u128) << 32);
    rng
}

/// Resample `resample` of some recordings (a subject's, say): each resampled
/// within itself ([`RecordingBlocks::draw`]), their statistics summed in order.
pub fn resample<S: Space>(
    recordings: &[RecordingBlocks<S>],
    seed: u64,
    stream: u64,
    resample: usize,
    draw: &mut Draw,
) -> FitStats<S> {
    let mut rng = resample_rng(seed, stream, resample);
    let mut total = FitStats::<S>::default();
    for recording in recordings {
        recording.draw(&mut rng, draw);
        total += recording.stats(draw);
    }
    total
}
