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
//! Each full block's difference is kept too, one row for each start, so a
//! resample reads one row a block instead of two: the rows lie scattered
//! over megabytes, and reading them, not adding them, is a resample's time.
//! Pure and serial; the caller runs resamples in parallel, each with its own
//! generator ([`resample_rng`]), so the result does not depend on threads.

use std::ops::Range;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::segments::scan_segments;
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

/// Eight sums on one cache line.
#[derive(Clone, Copy, Debug, Default)]
#[repr(align(64))]
struct Line([f64; 8]);

/// Most lines a row of sums takes (27 sums in 3-D).
const MAX_LINES: usize = 4;

/// Rows of sums, each starting on a cache line: a row of 14 (2-D) or 27
/// (3-D) sums spans 2 or 4 lines, never one more. Zero past the sums a row holds.
#[derive(Clone, Debug)]
struct Rows {
    lines: Vec<Line>,
    lines_per_row: usize,
}

impl Rows {
    /// No rows yet, room for `rows` of `lines_per_row` lines.
    fn with_capacity(rows: usize, lines_per_row: usize) -> Self {
        debug_assert!(lines_per_row <= MAX_LINES);
        Self {
            lines: Vec::with_capacity(rows * lines_per_row),
            lines_per_row,
        }
    }

    fn push(&mut self, row: &[Line]) {
        self.lines.extend_from_slice(&row[..self.lines_per_row]);
    }

    #[inline]
    fn row(&self, i: usize) -> &[Line] {
        let r = self.lines_per_row;
        &self.lines[i * r..(i + 1) * r]
    }
}

/// Sum `t` of a row.
#[inline]
fn sum_mut(row: &mut [Line], t: usize) -> &mut f64 {
    &mut row[t / 8].0[t % 8]
}

/// One recording, ready to be resampled: prefix sums of its pairs' raw
/// moments, each full block's sums, and each usable segment's plane sums.
#[derive(Clone, Debug)]
pub struct RecordingBlocks<S: Space> {
    pairs: usize,
    block_samples: usize,
    /// The recording's mean of each component: the shift of the raw sums.
    shift: Vec<f64>,
    /// `pairs + 1` rows of prefix sums: row `i` sums pairs `0 … i − 1`.
    prefix: Rows,
    /// `pairs − block_samples + 1` rows: row `s` sums the block of pairs
    /// `s … s + block_samples − 1` (prefix row `s + b` minus row `s`, the
    /// difference a block would take, so the same bits).
    windows: Rows,
    /// Sums per row ([`super::Moments::FLAT_SUMS`]).
    flat: usize,
    segment_samples: usize,
    /// Each usable segment's row of the plane sums, and its pairs.
    segment_rows: Vec<S::PlaneRow>,
    segment_ranges: Vec<Range<usize>>,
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
        let lines = flat.div_ceil(8);
        let mut prefix = Rows::with_capacity(n + 1, lines);
        // The running sums, pushed after each pair.
        let mut row = [Line::default(); MAX_LINES];
        prefix.push(&row);
        let mut d = vec![0.0; components];
        for i in 0..n {
            for (j, dj) in d.iter_mut().enumerate() {
                *dj = component(i, j) - shift[j];
            }
            for (j, &dj) in d.iter().enumerate() {
                *sum_mut(&mut row, j) += dj;
            }
            let mut at = components;
            for j in 0..components {
                for k in j..components {
                    *sum_mut(&mut row, at) += d[j] * d[k];
                    at += 1;
                }
            }
            prefix.push(&row);
        }
        // Every full block that does not wrap (a wrapping one is drawn as two cut blocks).
        let b = block_samples;
        let mut windows = Rows::with_capacity(n - b + 1, lines);
        let mut window = [Line::default(); MAX_LINES];
        for s in 0..=n - b {
            let (lo, hi) = (prefix.row(s), prefix.row(s + b));
            for ((w, lo), hi) in window.iter_mut().zip(lo).zip(hi) {
                for ((w, l), h) in w.0.iter_mut().zip(&lo.0).zip(&hi.0) {
                    *w = h - l;
                }
            }
            windows.push(&window);
        }
        let scan = scan_segments::<S>(pairs, segment_samples);
        let segment_rows = scan.fits.iter().map(S::plane_row).collect();
        Ok(Self {
            pairs: n,
            block_samples,
            shift,
            prefix,
            windows,
            flat,
            segment_samples,
            segment_rows,
            segment_ranges: scan.ranges,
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
        self.segment_ranges.iter().cloned()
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
        let k = self.segment_rows.len();
        draw.segments.extend((0..k).map(|_| rng.random_range(0..k)));
    }

    /// The statistics of the resample `draw`: a full block's sums its row
    /// of `windows`, a cut block's the difference of two prefix rows (both
    /// the same bits), and the drawn segments' plane sums.
    pub fn stats(&self, draw: &Draw) -> FitStats<S> {
        let lines = self.prefix.lines_per_row;
        let mut sums = [Line::default(); MAX_LINES];
        let sums = &mut sums[..lines];
        let mut count = 0u64;
        for block in &draw.blocks {
            if block.len() == self.block_samples {
                for (sum, line) in sums.iter_mut().zip(self.windows.row(block.start)) {
                    for (s, w) in sum.0.iter_mut().zip(&line.0) {
                        *s += w;
                    }
                }
            } else {
                let (lo, hi) = (self.prefix.row(block.start), self.prefix.row(block.end));
                for ((sum, lo), hi) in sums.iter_mut().zip(lo).zip(hi) {
                    for ((s, l), h) in sum.0.iter_mut().zip(&lo.0).zip(&hi.0) {
                        *s += h - l;
                    }
                }
            }
            count += block.len() as u64;
        }
        let mut flat = [0.0f64; 8 * MAX_LINES];
        for (chunk, sum) in flat.chunks_exact_mut(8).zip(sums.iter()) {
            chunk.copy_from_slice(&sum.0);
        }
        let moments = S::moments_from_flat(count, &self.shift, &flat[..self.flat]);
        let mut planes = S::PlaneSums::default();
        for &segment in &draw.segments {
            S::add_plane_row(
                &mut planes,
                &self.segment_rows[segment],
                self.segment_samples,
            );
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::segments::SegmentCounts;
    use crate::fit::{Pairs, Planar, Point};

    /// A wandering hand and a robot that follows it with a turn that grows across the plane.
    fn pairs(n: usize) -> Pairs {
        let human: Vec<Point> = (0..n)
            .map(|i| {
                let t = i as f64 / 120.0;
                Point::new(0.3 * (0.7 * t).sin(), 0.5 + 0.2 * (1.1 * t + 0.4).cos())
            })
            .collect();
        let robot = human
            .iter()
            .map(|h| {
                let (s, c) = (0.2 + 0.5 * h.x).sin_cos();
                Point::new(1.2 * (c * h.x - s * h.y), 1.2 * (s * h.x + c * h.y) + 0.1)
            })
            .collect();
        Pairs::contiguous(human, robot).unwrap()
    }

    #[test]
    fn the_kept_block_rows_give_the_bits_of_two_prefix_rows_and_of_the_segments_own_sums() {
        let (segment_samples, block_samples) = (60, 240);
        let pairs = pairs(5_000);
        let blocks =
            RecordingBlocks::<Planar>::new(pairs.as_ref(), segment_samples, block_samples, 2.0)
                .unwrap();
        let fits = scan_segments::<Planar>(pairs.as_ref(), segment_samples).fits;
        let one = SegmentCounts {
            used: 1,
            ..SegmentCounts::default()
        };
        let mut draw = Draw::default();
        let mut full_blocks = 0;
        for r in 0..40 {
            blocks.draw(&mut resample_rng(3, 1, r), &mut draw);
            let got = blocks.stats(&draw);
            // Every block, full or cut, as the difference of two prefix rows.
            let mut sums = [0.0; 14];
            for block in &draw.blocks {
                full_blocks += usize::from(block.len() == block_samples);
                for (t, sum) in sums.iter_mut().enumerate() {
                    let row = |i: usize| blocks.prefix.row(i)[t / 8].0[t % 8];
                    *sum += row(block.end) - row(block.start);
                }
            }
            let moments = Planar::moments_from_flat(
                draw.blocks.iter().map(|b| b.len() as u64).sum(),
                &blocks.shift,
                &sums,
            );
            // Each drawn segment's own plane sums, added.
            let mut planes = <Planar as Space>::PlaneSums::default();
            for &k in &draw.segments {
                planes += Planar::plane_sums(&fits[k..=k], one, segment_samples);
            }
            assert_eq!(got.moments, moments, "resample {r}");
            assert_eq!(got.planes, planes, "resample {r}");
        }
        assert!(full_blocks > 40 * 15, "{full_blocks} full blocks");
    }
}
