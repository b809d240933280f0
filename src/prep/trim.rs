//! Trim (docs/design.md §2, step 4): keep pairs whose robot index satisfies
//! `round(trim_start_s·120) ≤ k ≤ (M−1) − round(trim_end_s·120)` and whose
//! human sample is not a gap.
//!
//! The pairs of every trim window are one contiguous run of the untrimmed
//! pairs (those with `0 ≤ k ≤ M−1`), so a recording keeps its untrimmed
//! pairs once, shared, and a trim is a range found by binary search: a trim
//! slider move copies no points.

use std::ops::Range;
use std::sync::Arc;

use super::{HumanGrid, PrepError, PrepOptions};
use crate::SAMPLE_RATE_HZ;
use crate::fit::{MIN_PAIRS, Pairs, PairsRef, Point, Position};

/// The trimmed pairs of one recording: a range of its shared untrimmed pairs.
#[derive(Clone, Debug)]
pub struct TrimmedPairs<P = Point> {
    untrimmed: Arc<Pairs<P>>,
    range: Range<usize>,
}

impl<P: PartialEq> PartialEq for TrimmedPairs<P> {
    fn eq(&self, other: &Self) -> bool {
        let (a, b) = (self.as_ref(), other.as_ref());
        a.human_m == b.human_m && a.robot_m == b.robot_m && a.sample_index == b.sample_index
    }
}

impl<P> TrimmedPairs<P> {
    pub fn as_ref(&self) -> PairsRef<'_, P> {
        Pairs::as_ref(&self.untrimmed).slice(self.range.clone())
    }

    pub fn len(&self) -> usize {
        self.range.len()
    }

    pub fn is_empty(&self) -> bool {
        self.range.is_empty()
    }
}

impl<P: Position> TrimmedPairs<P> {
    /// The untrimmed pairs for offset `offset_samples` (human index of robot sample 0).
    pub fn untrimmed(human: &HumanGrid<P>, robot_m: &[P], offset_samples: i64) -> Arc<Pairs<P>> {
        let mut pairs = Pairs::default();
        for (k, &robot) in robot_m.iter().enumerate() {
            let g = k as i64 + offset_samples;
            if g < 0 || g >= human.len() as i64 || !human.valid[g as usize] {
                continue;
            }
            pairs.human_m.push(human.positions_m[g as usize]);
            pairs.robot_m.push(robot);
            pairs.sample_index.push(k as u32);
        }
        Arc::new(pairs)
    }

    /// The pairs of `untrimmed` (of a robot stream of `robot_samples` samples) inside the
    /// trim window of `options`; too few left is an error.
    pub fn trim(
        untrimmed: Arc<Pairs<P>>,
        robot_samples: usize,
        options: &PrepOptions,
    ) -> Result<Self, PrepError> {
        let m = robot_samples as i64;
        let k_first = (options.trim_start_s * SAMPLE_RATE_HZ).round() as i64;
        let k_last = (m - 1) - (options.trim_end_s * SAMPLE_RATE_HZ).round() as i64;
        let index = &untrimmed.sample_index;
        let start = index.partition_point(|&k| i64::from(k) < k_first);
        let end = index
            .partition_point(|&k| i64::from(k) <= k_last)
            .max(start);
        let trimmed = Self {
            untrimmed,
            range: start..end,
        };
        if (trimmed.len() as u64) < MIN_PAIRS {
            return Err(PrepError::TooShortForTrim {
                pairs: trimmed.len(),
                duration_s: (m - 1).max(0) as f64 / SAMPLE_RATE_HZ,
                trim_start_s: options.trim_start_s,
                trim_end_s: options.trim_end_s,
            });
        }
        Ok(trimmed)
    }

    /// The same recording trimmed anew (shares the untrimmed pairs).
    pub fn retrim(&self, robot_samples: usize, options: &PrepOptions) -> Result<Self, PrepError> {
        Self::trim(self.untrimmed.clone(), robot_samples, options)
    }
}

/// The aligned, trimmed pairs for offset `offset_samples` (human index of robot sample 0).
pub fn trim_pairs<P: Position>(
    human: &HumanGrid<P>,
    robot_m: &[P],
    offset_samples: i64,
    options: &PrepOptions,
) -> Result<TrimmedPairs<P>, PrepError> {
    TrimmedPairs::trim(
        TrimmedPairs::untrimmed(human, robot_m, offset_samples),
        robot_m.len(),
        options,
    )
}
