//! The reports the faces print: the validation's JSON (what `validate
//! --json` prints and the Python package's `Validation.to_dict()` returns —
//! the validation, the trims, and the bootstrap, retest and reach tables
//! when asked for), and `inspect`'s row per recording.

use crate::eval::retest::Retest;
use crate::prep::{PrepOptions, SamplePosition};

/// The validation JSON and its `"trims"`, with `"uncertainty"` (`--ci`),
/// `"retest"` (`--retest`) and `"reach"` after them.
#[derive(serde::Serialize)]
pub struct ValidationReport<'a, U: serde::Serialize> {
    #[serde(flatten)]
    pub validation: &'a crate::eval::Validation,
    pub trims: Trims,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<&'a U>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub retest: Option<&'a Retest>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reach: Option<&'a crate::reach::ReachTable>,
}

/// `"trims"`: the rule, the set trims and each recording's applied ones.
#[derive(serde::Serialize)]
pub struct Trims {
    pub rule: &'static str,
    pub trim_start_s: f64,
    pub trim_end_s: f64,
    pub recordings: std::collections::BTreeMap<String, RecordingTrim>,
}

/// One recording's trims, seconds; `shortened`: the auto rule replaced the set ones.
#[derive(serde::Serialize)]
pub struct RecordingTrim {
    pub start_s: f64,
    pub end_s: f64,
    pub shortened: bool,
}

impl Trims {
    /// The trims `prep` sets and those each recording of `study` got.
    pub fn of<P: crate::fit::Position>(study: &crate::study::Study<P>, prep: &PrepOptions) -> Self {
        Self {
            rule: prep.trim_rule.name(),
            trim_start_s: prep.trim_start_s,
            trim_end_s: prep.trim_end_s,
            recordings: study
                .recordings()
                .map(|r| {
                    let applied = prep.trims_for(r.prepared.duration_s());
                    (
                        r.name.clone(),
                        RecordingTrim {
                            start_s: applied.start_s,
                            end_s: applied.end_s,
                            shortened: applied.shortened,
                        },
                    )
                })
                .collect(),
        }
    }
}

/// One recording's row of `inspect`: its metadata, alignment, pairs and trims.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct InspectRow {
    pub subject: String,
    pub motion: String,
    pub viewing: String,
    /// The coordinate plane the recording was aligned in (`prep::AlignmentPlane`).
    pub alignment_plane: &'static str,
    pub offset_samples: i64,
    pub offset_s: f64,
    pub alignment_cost_m: f64,
    pub pairs: usize,
    pub duration_s: f64,
    /// The trims this recording got (the auto rule shortens them for a short one).
    pub trim_start_s: f64,
    pub trim_end_s: f64,
}

/// `inspect`'s rows of `study` pre-processed with `prep`: `(recording, row)`
/// in the study's order.
pub fn inspection<P: SamplePosition>(
    study: &crate::study::Study<P>,
    prep: &PrepOptions,
) -> Vec<(String, InspectRow)> {
    study
        .recordings()
        .map(|r| {
            let a = &r.prepared.alignment;
            let trim = prep.trims_for(r.prepared.duration_s());
            let row = InspectRow {
                subject: r.meta.subject.clone(),
                motion: r.meta.motion.clone(),
                viewing: r.meta.viewing.clone(),
                alignment_plane: P::alignment_plane(&r.prepared.robot_m).name(),
                offset_samples: a.offset_samples,
                offset_s: a.offset_samples as f64 / crate::SAMPLE_RATE_HZ,
                alignment_cost_m: a.cost_m,
                pairs: r.prepared.pairs.len(),
                duration_s: r.prepared.duration_s(),
                trim_start_s: trim.start_s,
                trim_end_s: trim.end_s,
            };
            (r.name.clone(), row)
        })
        .collect()
}
