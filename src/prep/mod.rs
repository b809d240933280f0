//! Pre-processing of one recording (docs/design.md §2): human samples onto the
//! 120 Hz grid, robot stream resampled to 120 Hz, exhaustive time alignment,
//! trim. Pure: a [`Session`] in, aligned and trimmed pairs ([`TrimmedPairs`]) out.

pub mod align;
pub mod capture_rate;
pub mod resample;
pub mod shoulder;
pub mod trim;

use crate::fit::Point;
use crate::session::Session;

pub use align::{Alignment, align, align_direct, alignment_cost};
pub use resample::{AlignmentPlane, HumanGrid, SamplePosition, human_grid, resample_robot};
pub use trim::{AUTO_TRIM_FRACTION, AppliedTrim, TrimRule, TrimmedPairs, trim_pairs};

/// Options of the pre-processing; the defaults are the paper's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrepOptions {
    /// Seconds dropped at the start of the robot stream (learning transient).
    pub trim_start_s: f64,
    /// Seconds dropped at the end (subjects stop shortly before the end).
    pub trim_end_s: f64,
    /// Fewest robot samples an alignment offset must overlap, as a fraction of M.
    pub min_overlap: f64,
    /// How a recording too short for the trims is trimmed ([`TrimRule`]).
    pub trim_rule: TrimRule,
}

impl Default for PrepOptions {
    fn default() -> Self {
        Self {
            trim_start_s: 20.0,
            trim_end_s: 2.0,
            min_overlap: 0.9,
            trim_rule: TrimRule::Fixed,
        }
    }
}

impl PrepOptions {
    /// The paper's pre-processing with these trims (the CLI's `--trim-*`
    /// flags, the window's Trim sliders).
    pub fn with_trims(trim_start_s: f64, trim_end_s: f64) -> Self {
        Self {
            trim_start_s,
            trim_end_s,
            ..Self::default()
        }
    }

    /// These options with the trim rule `rule`.
    pub fn with_rule(self, trim_rule: TrimRule) -> Self {
        Self { trim_rule, ..self }
    }
}

/// Why a recording could not be pre-processed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PrepError {
    #[error("the {stream} stream has {got} samples; at least {needed} are needed")]
    TooFewSamples {
        stream: &'static str,
        got: usize,
        needed: usize,
    },
    #[error("human samples {first} and {second} fall on the same 120 Hz grid index {grid_index}")]
    DuplicateHumanSample {
        first: usize,
        second: usize,
        grid_index: i64,
    },
    #[error(
        "the {stream} stream spans {span_s:.1} s, more than warpbench handles in one recording"
    )]
    TooLong { stream: &'static str, span_s: f64 },
    #[error(
        "no alignment offset overlaps {min_overlap_percent:.0} % of the robot stream with a usable fit"
    )]
    NoAlignment { min_overlap_percent: f64 },
    #[error(
        "recording too short for the trim: {pairs} pairs remain after dropping {trim_start_s} s at the start and \
         {trim_end_s} s at the end of {duration_s:.1} s of robot motion"
    )]
    TooShortForTrim {
        pairs: usize,
        duration_s: f64,
        trim_start_s: f64,
        trim_end_s: f64,
    },
    #[error("invalid option: {0}")]
    InvalidOption(&'static str),
}

/// One recording after pre-processing.
///
/// `P` is [`Point`] (the paper's planar pipeline) or [`crate::fit::Point3`]
/// (docs/design.md §2.1: z kept; the alignment compares the streams in the
/// coordinate plane of the robot path, [`AlignmentPlane`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Prepared<P = Point> {
    pub alignment: Alignment,
    /// Trimmed pairs; `sample_index` is the robot sample index `k` (time `k/120` s).
    /// A range of the recording's untrimmed pairs, shared by every re-trim.
    pub pairs: TrimmedPairs<P>,
    /// The robot stream resampled at 120 Hz (M samples); shared, so a
    /// re-trimmed study (a trim slider move) does not copy it.
    pub robot_m: std::sync::Arc<[P]>,
    /// The human stream on its 120 Hz grid (shared likewise).
    pub human: std::sync::Arc<HumanGrid<P>>,
}

impl<P> Prepared<P> {
    /// Robot motion time covered, seconds: `(M − 1)/120`.
    pub fn duration_s(&self) -> f64 {
        self.robot_m.len().saturating_sub(1) as f64 / crate::SAMPLE_RATE_HZ
    }
}

/// Resample, align and trim one session.
pub fn prepare<P: SamplePosition>(
    session: &Session,
    options: &PrepOptions,
) -> Result<Prepared<P>, PrepError> {
    let aligned = align_session::<P>(session, options)?;
    Prepared::trimmed(aligned, options)
}

/// A session resampled and aligned, before the trims: what the
/// pre-processed cache keeps.
pub type Aligned<P> = (Alignment, std::sync::Arc<[P]>, std::sync::Arc<HumanGrid<P>>);

/// The pre-processing up to the trims: both streams onto the 120 Hz grid,
/// and the alignment (the options checked, the trims' included).
pub fn align_session<P: SamplePosition>(
    session: &Session,
    options: &PrepOptions,
) -> Result<Aligned<P>, PrepError> {
    check_options(options)?;
    let human = human_grid::<P>(&session.human)?;
    let robot_m = resample_robot::<P>(&session.robot)?;
    let plane = P::alignment_plane(&robot_m);
    let alignment = align(
        &P::grid_in_plane(&human, plane),
        &P::stream_in_plane(&robot_m, plane),
        options.min_overlap,
    )?;
    Ok((alignment, robot_m.into(), std::sync::Arc::new(human)))
}

/// The options' own errors: negative trims, an overlap outside (0, 1].
pub fn check_options(options: &PrepOptions) -> Result<(), PrepError> {
    if !(options.trim_start_s >= 0.0 && options.trim_end_s >= 0.0) {
        return Err(PrepError::InvalidOption(
            "trim lengths must be non-negative seconds",
        ));
    }
    if !(options.min_overlap > 0.0 && options.min_overlap <= 1.0) {
        return Err(PrepError::InvalidOption(
            "the minimum overlap must be in (0, 1]",
        ));
    }
    Ok(())
}

impl<P: SamplePosition> Prepared<P> {
    /// An aligned session trimmed with `options` (step 4 of the pre-processing).
    pub fn trimmed(
        (alignment, robot_m, human): Aligned<P>,
        options: &PrepOptions,
    ) -> Result<Self, PrepError> {
        check_options(options)?;
        let pairs = trim_pairs(&human, &robot_m, alignment.offset_samples, options)?;
        Ok(Prepared {
            alignment,
            pairs,
            robot_m,
            human,
        })
    }
}
