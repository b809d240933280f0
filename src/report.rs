//! The validation's JSON report: what `validate --json` prints and the
//! Python package's `Validation.to_dict()` returns — the validation, the
//! trims, and the bootstrap, retest and reach tables when asked for.

use crate::eval::retest::Retest;
use crate::prep::PrepOptions;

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
