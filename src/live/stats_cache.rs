//! The refit's statistics, cached: each recording's sufficient statistics
//! (all its pairs, and its first half) per trim and segment length, so that
//! a slider swept back and forth scans no recording twice. A move computes
//! only what it shows first (the selected subject's recordings), the rest of
//! the study when the study-wide numbers follow.
//!
//! Bounded: the statistics of the [`StatsCache::GRIDS`] (trim, segment
//! length) pairs used last are kept, the least recently used dropped.

use std::sync::Arc;

use rayon::prelude::*;

use crate::eval::protocol::{recording_stats, subject_sum};
use crate::eval::{EvalSpace, StudyStats, ValidationError};
use crate::fit::FitStats;
use crate::live::recent::Recent;
use crate::live::refit::TrimKey;
use crate::study::Study;

/// A recording's statistics: all its pairs, and its first ⌊n/2⌋ (test 2).
pub type RecordingStats<S> = (FitStats<S>, FitStats<S>);

/// What the cache is keyed by: the trim (bit for bit) and the segment length in samples.
pub type StatsKey = (TrimKey, usize);

/// One subject's statistics: its recordings', and their sum.
#[derive(Clone, Debug)]
pub struct SubjectStats<S: EvalSpace> {
    pub recordings: Vec<RecordingStats<S>>,
    pub sum: FitStats<S>,
}

/// The statistics of one (trim, segment length): per recording as far as
/// computed, and the study's once every recording's is.
struct Grid<S: EvalSpace> {
    recordings: Vec<Vec<Option<RecordingStats<S>>>>,
    study: Option<Arc<StudyStats<S>>>,
}

/// Recordings' statistics per (trim, segment length), least recently used last out.
pub struct StatsCache<S: EvalSpace> {
    grids: Recent<StatsKey, Grid<S>>,
}

impl<S: EvalSpace> Default for StatsCache<S> {
    fn default() -> Self {
        Self {
            grids: Recent::new(Self::GRIDS),
        }
    }
}

impl<S: EvalSpace> StatsCache<S> {
    /// (Trim, segment length) pairs kept: a sweep over the segment slider's
    /// 0.05 s steps from 0.1 s to 1.6 s, or over 32 trims, rescans nothing.
    pub const GRIDS: usize = 32;

    /// The grid of `key` for `study` (trimmed as `key` says), most recently used now.
    fn grid(&mut self, key: StatsKey, study: &Study<S::Point>) -> &mut Grid<S> {
        self.grids.get_or_insert_with(key, || Grid {
            recordings: study
                .subjects
                .iter()
                .map(|s| vec![None; s.recordings.len()])
                .collect(),
            study: None,
        })
    }

    /// How many (trim, segment length) grids are kept.
    pub fn len(&self) -> usize {
        self.grids.len()
    }

    /// True when nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.grids.is_empty()
    }

    /// Subject `s`'s statistics: the recordings not cached yet are scanned
    /// (in parallel), their sum taken in recording order.
    pub fn subject(
        &mut self,
        key: StatsKey,
        study: &Study<S::Point>,
        s: usize,
    ) -> Result<SubjectStats<S>, ValidationError> {
        let grid = self.grid(key, study);
        fill(grid, study, key.1, |subject| subject == s)?;
        let recordings: Vec<RecordingStats<S>> =
            grid.recordings[s].iter().flatten().copied().collect();
        let sum = subject_sum(&recordings);
        Ok(SubjectStats { recordings, sum })
    }

    /// The whole study's statistics (every recording not cached yet scanned):
    /// equal, bit for bit, to [`StudyStats::of_study`].
    pub fn study(
        &mut self,
        key: StatsKey,
        study: &Study<S::Point>,
    ) -> Result<Arc<StudyStats<S>>, ValidationError> {
        let grid = self.grid(key, study);
        if let Some(stats) = &grid.study {
            return Ok(stats.clone());
        }
        fill(grid, study, key.1, |_| true)?;
        let recordings = grid
            .recordings
            .iter()
            .map(|rs| rs.iter().flatten().copied().collect())
            .collect();
        let stats = Arc::new(StudyStats::from_recordings(recordings, key.1));
        grid.study = Some(stats.clone());
        Ok(stats)
    }
}

/// Scans the recordings of the subjects `wanted` that `grid` lacks.
fn fill<S: EvalSpace>(
    grid: &mut Grid<S>,
    study: &Study<S::Point>,
    segment_samples: usize,
    wanted: impl Fn(usize) -> bool,
) -> Result<(), ValidationError> {
    let missing: Vec<(usize, usize)> = grid
        .recordings
        .iter()
        .enumerate()
        .filter(|(s, _)| wanted(*s))
        .flat_map(|(s, rs)| {
            rs.iter()
                .enumerate()
                .filter(|(_, stats)| stats.is_none())
                .map(move |(r, _)| (s, r))
        })
        .collect();
    let scanned = missing
        .par_iter()
        .map(|&(s, r)| recording_stats::<S>(&study.subjects[s].recordings[r], segment_samples))
        // In order, so that an error names the first recording that has one.
        .collect::<Vec<_>>()
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
    for ((s, r), stats) in missing.into_iter().zip(scanned) {
        grid.recordings[s][r] = Some(stats);
    }
    Ok(())
}
