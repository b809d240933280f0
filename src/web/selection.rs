//! The served workbench's selection: the JSON the page posts,
//! `{"subject":"01","recording":"s01_m1_v1","model":"affine","test":2,
//! "segment_s":0.5,"trim_start_s":20,"trim_end_s":2,"trim":"fixed","centred":true}`, any
//! subset of the keys changing just those, checked against the study
//! before anything changes.

use serde::{Deserialize, Serialize};

use crate::eval::Test;
use crate::fit::Model;
use crate::live::refit::{RefitRequest, SEGMENT_RANGE_S, TRIM_END_RANGE_S, TRIM_START_RANGE_S};
use crate::prep::TrimRule;

/// A request as JSON: the whole selection.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Selection {
    pub subject: String,
    pub recording: String,
    pub model: &'static str,
    pub test: u8,
    pub segment_s: f64,
    pub trim_start_s: f64,
    pub trim_end_s: f64,
    /// `fixed` or `auto` (recordings too short for the trims lose 10 % at each end).
    pub trim: &'static str,
    pub centred: bool,
}

impl Selection {
    pub fn of(request: &RefitRequest) -> Self {
        Self {
            subject: request.subject.clone(),
            recording: request.recording.clone(),
            model: request.model.name(),
            test: request.test.number(),
            segment_s: request.segment_s,
            trim_start_s: request.trim_start_s,
            trim_end_s: request.trim_end_s,
            trim: request.trim_rule.name(),
            centred: request.centred,
        }
    }
}

/// What a client posts: any subset of the selection's keys (no others).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelectionPatch {
    pub subject: Option<String>,
    pub recording: Option<String>,
    pub model: Option<String>,
    pub test: Option<u8>,
    pub segment_s: Option<f64>,
    pub trim_start_s: Option<f64>,
    pub trim_end_s: Option<f64>,
    pub trim: Option<String>,
    pub centred: Option<bool>,
}

/// A selection the study cannot take; nothing is changed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SelectionError {
    #[error("the selection is not JSON of the selection's keys: {0}")]
    Json(String),
    #[error("no trim rule {0:?} (fixed or auto)")]
    Trim(String),
    #[error("no subject {given:?} in the study (subjects: {valid})")]
    UnknownSubject { given: String, valid: String },
    #[error("subject {subject} has no recording {given:?} (recordings: {valid})")]
    UnknownRecording {
        subject: String,
        given: String,
        valid: String,
    },
    #[error("{0}")]
    Model(String),
    #[error("no test {0}: tests are 1, 2, 3 and 4")]
    Test(u8),
    /// The study's design does not allow the test for the subject (the reason).
    #[error("{0}")]
    TestNotAllowed(String),
    #[error("{key} = {value}: must be a number in {low}–{high} s")]
    OutOfRange {
        key: &'static str,
        value: f64,
        low: f64,
        high: f64,
    },
}

/// The subjects and their recordings a selection is checked against.
pub trait Catalogue {
    /// The recordings of `subject`, or `None` if there is no such subject.
    fn recordings(&self, subject: &str) -> Option<Vec<String>>;
    fn subjects(&self) -> Vec<String>;
    /// Why the study's design does not allow `test` for `subject`, if it does not.
    fn test_forbidden(&self, subject: &str, test: Test) -> Option<String>;
}

impl SelectionPatch {
    /// Parses a request body.
    pub fn parse(body: &[u8]) -> Result<Self, SelectionError> {
        serde_json::from_slice(body).map_err(|e| SelectionError::Json(e.to_string()))
    }

    /// `current` with this patch's keys changed, if the study takes them. A
    /// new subject without a recording gets the subject's first recording
    /// (or keeps the current name when that subject has it).
    pub fn apply(
        &self,
        current: &RefitRequest,
        catalogue: &dyn Catalogue,
    ) -> Result<RefitRequest, SelectionError> {
        let mut next = current.clone();
        if let Some(subject) = &self.subject {
            if catalogue.recordings(subject).is_none() {
                return Err(SelectionError::UnknownSubject {
                    given: subject.clone(),
                    valid: catalogue.subjects().join(", "),
                });
            }
            next.subject = subject.clone();
        }
        let recordings = catalogue.recordings(&next.subject).unwrap_or_default();
        match &self.recording {
            Some(recording) if recordings.contains(recording) => next.recording = recording.clone(),
            Some(recording) => {
                return Err(SelectionError::UnknownRecording {
                    subject: next.subject.clone(),
                    given: recording.clone(),
                    valid: recordings.join(", "),
                });
            }
            None if !recordings.contains(&next.recording) => {
                next.recording = recordings.first().cloned().unwrap_or_default();
            }
            None => {}
        }
        if let Some(model) = &self.model {
            next.model = model
                .parse::<Model>()
                .map_err(|e| SelectionError::Model(e.to_string()))?;
        }
        match self.test {
            Some(test) => {
                next.test = Test::from_number(test).ok_or(SelectionError::Test(test))?;
                if let Some(why) = catalogue.test_forbidden(&next.subject, next.test) {
                    return Err(SelectionError::TestNotAllowed(why));
                }
            }
            // Another subject may not allow the test: it gives way to test 2, as in the window.
            None if catalogue.test_forbidden(&next.subject, next.test).is_some() => {
                next.test = Test::SplitRecording;
            }
            None => {}
        }
        let in_range = |key, value: Option<f64>, range: &std::ops::RangeInclusive<f64>| match value
        {
            Some(v) if range.contains(&v) => Ok(Some(v)),
            Some(v) => Err(SelectionError::OutOfRange {
                key,
                value: v,
                low: *range.start(),
                high: *range.end(),
            }),
            None => Ok(None),
        };
        if let Some(v) = in_range("segment_s", self.segment_s, &SEGMENT_RANGE_S)? {
            next.segment_s = v;
        }
        if let Some(v) = in_range("trim_start_s", self.trim_start_s, &TRIM_START_RANGE_S)? {
            next.trim_start_s = v;
        }
        if let Some(v) = in_range("trim_end_s", self.trim_end_s, &TRIM_END_RANGE_S)? {
            next.trim_end_s = v;
        }
        if let Some(rule) = &self.trim {
            next.trim_rule = match rule.as_str() {
                "fixed" => TrimRule::Fixed,
                "auto" => TrimRule::Auto,
                _ => return Err(SelectionError::Trim(rule.clone())),
            };
        }
        if let Some(centred) = self.centred {
            next.centred = centred;
        }
        Ok(next)
    }
}
