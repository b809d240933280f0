//! Trim (docs/design.md §2, step 4): keep pairs whose robot index satisfies
//! `round(trim_start_s·120) ≤ k ≤ (M−1) − round(trim_end_s·120)` and whose
//! human sample is not a gap.
//!
//! The trims are the paper's 20 s + 2 s unless set; under [`TrimRule::Auto`]
//! a recording they would leave with less than half of its length (shorter
//! than `2·(start + end)`: 44 s for the paper's) loses
//! [`AUTO_TRIM_FRACTION`] of its length at each end instead.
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

/// How the trim window of a recording is chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum TrimRule {
    /// The set trims for every recording; one they leave too short is an error.
    #[default]
    Fixed,
    /// The set trims where they leave at least half of a recording; a shorter
    /// recording loses [`AUTO_TRIM_FRACTION`] of its length at each end
    /// (never more than the set trims).
    Auto,
}

impl TrimRule {
    /// The rule on the command line (`--trim fixed|auto`).
    pub fn name(self) -> &'static str {
        match self {
            TrimRule::Fixed => "fixed",
            TrimRule::Auto => "auto",
        }
    }
}

/// The fraction of a short recording's length [`TrimRule::Auto`] trims at each end.
pub const AUTO_TRIM_FRACTION: f64 = 0.1;

/// The trims one recording gets, seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AppliedTrim {
    pub start_s: f64,
    pub end_s: f64,
    /// True when [`TrimRule::Auto`] replaced the set trims for a short recording.
    pub shortened: bool,
}

impl PrepOptions {
    /// The trims of a recording of `duration_s` seconds of robot motion:
    /// the set ones, or under [`TrimRule::Auto`], when they would keep less
    /// than half (`duration_s < 2·(start + end)`), `AUTO_TRIM_FRACTION · duration_s`
    /// at each end, at most the set trim.
    pub fn trims_for(&self, duration_s: f64) -> AppliedTrim {
        let set = AppliedTrim {
            start_s: self.trim_start_s,
            end_s: self.trim_end_s,
            shortened: false,
        };
        let keeps_half = duration_s >= 2.0 * (self.trim_start_s + self.trim_end_s);
        if self.trim_rule == TrimRule::Fixed || keeps_half {
            return set;
        }
        let each_s = AUTO_TRIM_FRACTION * duration_s;
        AppliedTrim {
            start_s: each_s.min(self.trim_start_s),
            end_s: each_s.min(self.trim_end_s),
            shortened: true,
        }
    }

    /// The trim rule in words, for the faces that show it.
    pub fn trim_description(&self) -> String {
        let set = format!(
            "{} s at the start, {} s at the end",
            self.trim_start_s, self.trim_end_s
        );
        match self.trim_rule {
            TrimRule::Fixed => set,
            TrimRule::Auto => format!(
                "auto: {set} where that keeps at least half of a recording, \
                 else {:.0} % of its length at each end",
                AUTO_TRIM_FRACTION * 100.0
            ),
        }
    }
}

impl PrepOptions {
    /// What the trims did to recordings of `durations_s` seconds of robot
    /// motion, in one line: "trims 20 s + 2 s", or under the auto rule
    /// "trims auto: 3 of 4 recordings (under 44 s) lose 10 % at each end
    /// (0.5–0.7 s), the others 20 s + 2 s".
    pub fn trim_summary(&self, durations_s: &[f64]) -> String {
        let set = format!("{} s + {} s", self.trim_start_s, self.trim_end_s);
        if self.trim_rule == TrimRule::Fixed {
            return format!("trims {set}");
        }
        let shortened: Vec<f64> = durations_s
            .iter()
            .map(|&d| self.trims_for(d))
            .filter(|t| t.shortened)
            .map(|t| t.start_s.max(t.end_s))
            .collect();
        if shortened.is_empty() {
            return format!("trims auto: every recording takes {set}");
        }
        let (low, high) = shortened
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
        let span = if high - low < 0.05 {
            format!("{low:.1} s")
        } else {
            format!("{low:.1}–{high:.1} s")
        };
        let rest = if shortened.len() == durations_s.len() {
            String::new()
        } else {
            format!(", the others {set}")
        };
        format!(
            "trims auto: {} of {} recordings (under {} s) lose {:.0} % at each end ({span}){rest}",
            shortened.len(),
            durations_s.len(),
            2.0 * (self.trim_start_s + self.trim_end_s),
            AUTO_TRIM_FRACTION * 100.0
        )
    }
}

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
        let duration_s = (m - 1).max(0) as f64 / SAMPLE_RATE_HZ;
        let trim = options.trims_for(duration_s);
        let k_first = (trim.start_s * SAMPLE_RATE_HZ).round() as i64;
        let k_last = (m - 1) - (trim.end_s * SAMPLE_RATE_HZ).round() as i64;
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
                duration_s,
                trim_start_s: trim.start_s,
                trim_end_s: trim.end_s,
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
