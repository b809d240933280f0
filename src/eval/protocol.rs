//! The validation protocol of the paper (§V, docs/design.md §2): the four tests'
//! training and validation sets, their fits and errors. The unit of
//! validation is one recording; a subject's error in a test is the mean over
//! its validation recordings.
//!
//! Training sets come from the core's sufficient statistics, never from
//! points again: test 3 subtracts a recording from its subject's sum, test 4
//! a subject from the study's sum.

use rayon::prelude::*;

use std::fmt;
use std::ops::Index;

use serde::ser::{Serialize, SerializeSeq, Serializer};

use crate::fit::{ArmLengths, FitError, FitOptions, FitStats, Model, PairsRef, PerModel, Planar};
use crate::study::{Recording, Study};

use super::space::EvalSpace;

/// A validation test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Test {
    /// Fit and validate on the same recording.
    SameRecording = 1,
    /// Fit on the first ⌊n/2⌋ pairs of a recording, validate on the rest.
    SplitRecording = 2,
    /// Fit on the subject's other recordings combined.
    OtherRecordings = 3,
    /// Fit on all recordings of all other subjects combined.
    OtherSubjects = 4,
}

impl Test {
    pub const ALL: [Test; 4] = [
        Test::SameRecording,
        Test::SplitRecording,
        Test::OtherRecordings,
        Test::OtherSubjects,
    ];

    /// 1–4, as the paper numbers the tests.
    pub fn number(self) -> u8 {
        self as u8
    }

    /// The test numbered `number` (1–4).
    pub fn from_number(number: u8) -> Option<Test> {
        Test::ALL.into_iter().find(|t| t.number() == number)
    }

    /// The position in [`Test::ALL`].
    pub fn index(self) -> usize {
        usize::from(self.number()) - 1
    }

    /// How the paper describes the training set.
    pub fn description(self) -> &'static str {
        match self {
            Test::SameRecording => "trained and validated on the same recording",
            Test::SplitRecording => {
                "trained on the first half of a recording, validated on the second"
            }
            Test::OtherRecordings => "trained on the subject's other recordings",
            Test::OtherSubjects => "trained on all other subjects (leave one subject out)",
        }
    }
}

impl fmt::Display for Test {
    /// "test 3".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "test {}", self.number())
    }
}

/// In JSON a test is its number.
impl Serialize for Test {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u8(self.number())
    }
}

/// One value per test, in the paper's order; serialised as a JSON array.
#[derive(Clone, Debug, PartialEq)]
pub struct PerTest<T>(pub [T; 4]);

impl<T> PerTest<T> {
    /// `(test, value)` for tests 1–4.
    pub fn iter(&self) -> impl Iterator<Item = (Test, &T)> {
        Test::ALL.into_iter().zip(&self.0)
    }

    /// The values for tests 1–4.
    pub fn values(&self) -> impl Iterator<Item = &T> {
        self.0.iter()
    }
}

impl<T> Index<Test> for PerTest<T> {
    type Output = T;
    fn index(&self, test: Test) -> &T {
        &self.0[test.index()]
    }
}

impl<T: Serialize> Serialize for PerTest<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut seq = serializer.serialize_seq(Some(4))?;
        for value in &self.0 {
            seq.serialize_element(value)?;
        }
        seq.end()
    }
}

/// What a fit that failed was fitted for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FitUnit {
    /// One recording (its statistics, or a test's fit validated on it).
    Recording(String),
    /// A subject's recordings combined (its own mapping, its warp).
    Subject(String),
}

impl fmt::Display for FitUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FitUnit::Recording(name) => write!(f, "recording {name}"),
            FitUnit::Subject(id) => write!(f, "subject {id}"),
        }
    }
}

/// A fit that failed, with where: the test (none for a subject's own
/// mapping), the recording or subject, the model (none when the recording's
/// statistics themselves failed).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", validation_error_message(self))]
pub struct ValidationError {
    pub test: Option<Test>,
    pub unit: FitUnit,
    pub model: Option<Model>,
    pub error: FitError,
}

fn validation_error_message(e: &ValidationError) -> String {
    let mut out = String::new();
    if let Some(test) = e.test {
        out.push_str(&format!("{test}, "));
    }
    out.push_str(&e.unit.to_string());
    if let Some(model) = e.model {
        out.push_str(&format!(", {model} mapping"));
    }
    format!("{out}: {}", e.error)
}

/// Sufficient statistics of every recording, its first half, each subject and the study.
#[derive(Clone, Debug)]
pub struct StudyStats<S: EvalSpace = Planar> {
    /// `[subject][recording]`: statistics of all pairs and of the first ⌊n/2⌋.
    pub recordings: Vec<Vec<(FitStats<S>, FitStats<S>)>>,
    pub subjects: Vec<FitStats<S>>,
    pub total: FitStats<S>,
    pub segment_samples: usize,
}

/// The statistics of one recording: all its pairs, and its first ⌊n/2⌋ (test 2).
pub fn recording_stats<S: EvalSpace>(
    recording: &Recording<S::Point>,
    segment_samples: usize,
) -> Result<(FitStats<S>, FitStats<S>), ValidationError> {
    let pairs = recording.prepared.pairs.as_ref();
    let wrap = |error| ValidationError {
        test: None,
        unit: FitUnit::Recording(recording.name.clone()),
        model: None,
        error,
    };
    FitStats::<S>::from_pairs_and_prefix(pairs, pairs.len() / 2, segment_samples).map_err(wrap)
}

/// A subject's statistics: the sum of its recordings' (all pairs), in recording order.
pub fn subject_sum<S: EvalSpace>(recordings: &[(FitStats<S>, FitStats<S>)]) -> FitStats<S> {
    recordings.iter().map(|(full, _)| *full).sum()
}

/// The training statistics of tests 1–3, which train within a subject, for
/// a recording with statistics `recording` (all, first half) of a subject
/// with `subject`'s; `None` for test 4 (it trains on the other subjects).
pub fn training_within_subject<S: EvalSpace>(
    test: Test,
    recording: &(FitStats<S>, FitStats<S>),
    subject: &FitStats<S>,
) -> Option<FitStats<S>> {
    match test {
        Test::SameRecording => Some(recording.0),
        Test::SplitRecording => Some(recording.1),
        Test::OtherRecordings => Some(*subject - recording.0),
        Test::OtherSubjects => None,
    }
}

impl StudyStats {
    /// The statistics of a 2-D study (see [`StudyStats::of_study`]).
    pub fn new(study: &Study, segment_samples: usize) -> Result<Self, ValidationError> {
        Self::of_study(study, segment_samples)
    }
}

impl<S: EvalSpace> StudyStats<S> {
    /// One pass over every recording (recordings in parallel), then sums.
    pub fn of_study(
        study: &Study<S::Point>,
        segment_samples: usize,
    ) -> Result<Self, ValidationError> {
        let all: Vec<&Recording<S::Point>> = study.recordings().collect();
        let mut stats = all
            .par_iter()
            .map(|r| recording_stats::<S>(r, segment_samples))
            // In order, so that an error names the first recording that has one.
            .collect::<Vec<_>>()
            .into_iter()
            .collect::<Result<Vec<_>, _>>()?
            .into_iter();
        let recordings: Vec<Vec<(FitStats<S>, FitStats<S>)>> = study
            .subjects
            .iter()
            .map(|s| stats.by_ref().take(s.recordings.len()).collect())
            .collect();
        Ok(Self::from_recordings(recordings, segment_samples))
    }

    /// The sums of the recordings' statistics, `[subject][recording]`: each
    /// subject's in recording order, the study's in subject order.
    pub fn from_recordings(
        recordings: Vec<Vec<(FitStats<S>, FitStats<S>)>>,
        segment_samples: usize,
    ) -> Self {
        let subjects: Vec<FitStats<S>> = recordings.iter().map(|rs| subject_sum(rs)).collect();
        let total = subjects.iter().copied().sum();
        Self {
            recordings,
            subjects,
            total,
            segment_samples,
        }
    }

    /// The training statistics of `test` for recording `r` of subject `s`.
    pub fn training(&self, test: Test, s: usize, r: usize) -> FitStats<S> {
        training_within_subject(test, &self.recordings[s][r], &self.subjects[s])
            .unwrap_or_else(|| self.total - self.subjects[s])
    }
}

/// Which of a recording's `pairs` pairs `test` validates on: the second
/// half for test 2, all of them otherwise.
pub fn validation_range(test: Test, pairs: usize) -> std::ops::Range<usize> {
    match test {
        Test::SplitRecording => pairs / 2..pairs,
        _ => 0..pairs,
    }
}

/// The validation pairs of `test` for a recording ([`validation_range`]).
pub fn validation_pairs<P>(test: Test, recording: &Recording<P>) -> PairsRef<'_, P> {
    let pairs = recording.prepared.pairs.as_ref();
    pairs.split_at(validation_range(test, pairs.len()).start).1
}

/// Fit options for validating on `recording`: the traditional scale uses the
/// *validation* subject's arm lengths.
pub fn options_for<P>(
    recording: &Recording<P>,
    allow_reflection: bool,
) -> Result<FitOptions, FitError> {
    Ok(FitOptions {
        allow_reflection,
        arms: Some(ArmLengths::new(
            recording.meta.human_arm_m,
            recording.meta.robot_arm_m,
        )?),
    })
}

/// Fits `model` for validating on recording `r` of subject `s` in `test`:
/// the test's training statistics, the validation subject's arm lengths.
pub fn fit_unit<S: EvalSpace>(
    study: &Study<S::Point>,
    stats: &StudyStats<S>,
    test: Test,
    (s, r): (usize, usize),
    model: Model,
    allow_reflection: bool,
) -> Result<S::Mapping, ValidationError> {
    let recording = &study.subjects[s].recordings[r];
    fit_training(
        recording,
        test,
        model,
        &stats.training(test, s, r),
        allow_reflection,
    )
}

/// Fits `model` to `training`, the statistics of `test`'s training set for
/// validating on `recording` (with its subject's arm lengths).
pub fn fit_training<S: EvalSpace>(
    recording: &Recording<S::Point>,
    test: Test,
    model: Model,
    training: &FitStats<S>,
    allow_reflection: bool,
) -> Result<S::Mapping, ValidationError> {
    let fail = |error| ValidationError {
        test: Some(test),
        unit: FitUnit::Recording(recording.name.clone()),
        model: Some(model),
        error,
    };
    let options = options_for(recording, allow_reflection).map_err(fail)?;
    S::fit(model, training, &options).map_err(fail)
}

/// A test, a subject's or a recording's part of one, or a test's statistics
/// that the study's design does not allow, and why.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Skipped {
    pub test: Test,
    /// The subject left out of the test (none: the whole test, or its statistics).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub subject: Option<String>,
    /// The recording left out of the test.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recording: Option<String>,
    /// `"anova"`: the test ran, its ANOVA and Tukey-Kramer comparisons did not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub statistic: Option<&'static str>,
    pub reason: String,
}

impl Skipped {
    /// The whole of `test`, for `reason`.
    pub fn test(test: Test, reason: String) -> Self {
        Self {
            test,
            subject: None,
            recording: None,
            statistic: None,
            reason,
        }
    }

    /// True when the whole test did not run.
    pub fn is_whole_test(&self) -> bool {
        self.subject.is_none() && self.recording.is_none() && self.statistic.is_none()
    }

    /// "Test 3 not run: …", "Test 2 leaves out recording x: …", "Test 1, statistics: …".
    pub fn sentence(&self) -> String {
        let test = self.test.number();
        match (&self.recording, &self.subject, self.statistic) {
            (_, _, Some(_)) => format!("Test {test}, statistics: {}.", self.reason),
            (Some(recording), _, _) => {
                format!(
                    "Test {test} leaves out recording {recording}: {}.",
                    self.reason
                )
            }
            (None, Some(subject), _) => {
                format!("Test {test} leaves out subject {subject}: {}.", self.reason)
            }
            (None, None, None) => format!("Test {test} not run: {}.", self.reason),
        }
    }
}

/// Which subjects a test can validate by the study's design, and what it leaves out.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignVerdict {
    /// Per subject (study order): true when the test validates its recordings.
    pub subjects: Vec<bool>,
    pub skipped: Vec<Skipped>,
}

/// Why the design of `study` does not allow `test` for subject `s`, if it does not:
/// test 3 trains on the subject's other recordings (it needs two), test 4 on
/// the other subjects (it needs two subjects).
pub fn design_forbids<P>(study: &Study<P>, test: Test, s: usize) -> Option<String> {
    match test {
        Test::SameRecording | Test::SplitRecording => None,
        Test::OtherRecordings => {
            let subject = &study.subjects[s];
            (subject.recordings.len() < 2).then(|| {
                format!(
                    "subject {} has one recording; test 3 trains on the subject's other \
                     recordings and needs a second recording per subject",
                    subject.id
                )
            })
        }
        Test::OtherSubjects => (study.subjects.len() < 2).then(|| {
            "the study has one subject; test 4 trains on the other subjects and needs a \
             second subject"
                .to_owned()
        }),
    }
}

/// `wanted` when the design allows it for subject `s`, else test 2 (the
/// held-out half of the same recording, which every design allows).
pub fn allowed_test<P>(study: &Study<P>, s: usize, wanted: Test) -> Test {
    if design_forbids(study, wanted, s).is_none() {
        wanted
    } else {
        Test::SplitRecording
    }
}

/// The subjects `test` can validate ([`design_forbids`]); a test no subject
/// allows is skipped whole, with the reason.
pub fn design_allows<P>(study: &Study<P>, test: Test) -> DesignVerdict {
    let reasons: Vec<Option<String>> = (0..study.subjects.len())
        .map(|s| design_forbids(study, test, s))
        .collect();
    let subjects: Vec<bool> = reasons.iter().map(Option::is_none).collect();
    let skipped = if subjects.iter().any(|&ok| ok) {
        study
            .subjects
            .iter()
            .zip(&reasons)
            .filter_map(|(subject, reason)| {
                Some(Skipped {
                    subject: Some(subject.id.clone()),
                    ..Skipped::test(test, reason.clone()?)
                })
            })
            .collect()
    } else {
        let reason = match test {
            Test::OtherRecordings if study.subjects.len() > 1 => {
                "every subject has one recording; test 3 trains on the subject's other \
                 recordings and needs a second recording per subject"
                    .to_owned()
            }
            _ => reasons.into_iter().flatten().next().unwrap_or_default(),
        };
        vec![Skipped::test(test, reason)]
    };
    DesignVerdict { subjects, skipped }
}

/// One validation unit's four mappings: none where the design leaves the
/// subject out; the error where the training pairs do not determine a model
/// ([`FitError::is_undetermined_by_data`]: too short, too still).
pub type UnitMappings<M> = Option<Result<PerModel<M>, ValidationError>>;

/// The mappings of one test: `[subject][recording]`.
pub type TestMappings<M = crate::fit::Mapping> = Vec<Vec<UnitMappings<M>>>;

/// Fits the four models for every validation recording of `test` of the
/// subjects `allowed` (by [`design_allows`]). A fit its training pairs do
/// not determine leaves that recording out of the test; any other failure is an error.
pub fn fit_test<S: EvalSpace>(
    study: &Study<S::Point>,
    stats: &StudyStats<S>,
    test: Test,
    allowed: &[bool],
    allow_reflection: bool,
) -> Result<TestMappings<S::Mapping>, ValidationError> {
    study
        .subjects
        .par_iter()
        .enumerate()
        .map(|(s, subject)| {
            subject
                .recordings
                .iter()
                .enumerate()
                .map(|(r, _)| {
                    if !allowed[s] {
                        return Ok(None);
                    }
                    let four = PerModel::from_fn(|model| {
                        fit_unit(study, stats, test, (s, r), model, allow_reflection)
                    })
                    .transpose();
                    match four {
                        Ok(four) => Ok(Some(Ok(four))),
                        Err(e) if e.error.is_undetermined_by_data() => Ok(Some(Err(e))),
                        Err(e) => Err(e),
                    }
                })
                .collect()
        })
        .collect()
}

/// Errors of one test, metres: `[subject][recording][model]`, none where it did not validate.
pub type TestErrors = Vec<Vec<Option<PerModel<f64>>>>;

/// The centred median error of every mapping on its validation recording,
/// for several tests at once, recording by recording: a recording's errors under mappings whose error is the same number
/// ([`EvalSpace::error_key`]: the traditional mapping's of tests 1, 3 and
/// 4, which share its scale and its validation pairs) are computed once.
///
/// `known(test, subject, recording, model)` gives an error already known
/// (the linear models' after a segment move); it is taken as is.
pub fn evaluate_tests<S: EvalSpace>(
    study: &Study<S::Point>,
    tests: &[(Test, &TestMappings<S::Mapping>)],
    centred: bool,
    known: impl Fn(Test, usize, usize, Model) -> Option<f64> + Sync,
) -> Vec<TestErrors> {
    // Per recording (in parallel): its errors in each test.
    let per_recording: Vec<Vec<Option<PerModel<f64>>>> = study
        .units()
        .par_iter()
        .map_init(
            super::metric::Scratch::<S::Point>::default,
            |scratch, &(s, r)| {
                let recording = &study.subjects[s].recordings[r];
                // (validation start, error key) → error, for this recording.
                let mut seen: Vec<((usize, [u64; 9]), f64)> = Vec::new();
                // The validation sets' centres by start (tests 1, 3 and 4 share theirs).
                let mut centres: Vec<(usize, S::Centres)> = Vec::new();
                tests
                    .iter()
                    .map(|(test, mappings)| {
                        let four = mappings[s][r].as_ref()?.as_ref().ok()?;
                        let pairs = validation_pairs(*test, recording);
                        let start = validation_range(*test, recording.prepared.pairs.len()).start;
                        // Only the centred error uses them.
                        let centre =
                            centred.then(|| match centres.iter().find(|(at, _)| *at == start) {
                                Some(&(_, c)) => c,
                                None => {
                                    let c = S::centres(pairs);
                                    centres.push((start, c));
                                    c
                                }
                            });
                        Some(PerModel::from_fn(|m| {
                            if let Some(error) = known(*test, s, r, m) {
                                return error;
                            }
                            let key = S::error_key(&four[m], centred).map(|k| (start, k));
                            let shared = key.and_then(|k| seen.iter().find(|(x, _)| *x == k));
                            if let Some(&(_, error)) = shared {
                                return error;
                            }
                            let error = S::median_error_at(
                                &four[m],
                                pairs,
                                centred,
                                centre.as_ref(),
                                scratch,
                            );
                            if let Some(k) = key {
                                seen.push((k, error));
                            }
                            error
                        }))
                    })
                    .collect()
            },
        )
        .collect();
    (0..tests.len())
        .map(|t| {
            let mut rows = per_recording.iter().map(|errors| errors[t]);
            study
                .subjects
                .iter()
                .map(|subject| rows.by_ref().take(subject.recordings.len()).collect())
                .collect()
        })
        .collect()
}

/// Each subject's error per model, the mean over its validated recordings:
/// `(subject index, means)` for the subjects with at least one.
pub fn subject_means(errors: &TestErrors) -> Vec<(usize, PerModel<f64>)> {
    errors
        .iter()
        .enumerate()
        .filter_map(|(s, recordings)| {
            let validated: Vec<&PerModel<f64>> = recordings.iter().flatten().collect();
            let n = validated.len() as f64;
            (!validated.is_empty()).then(|| {
                (
                    s,
                    PerModel::from_fn(|m| validated.iter().map(|e| e[m]).sum::<f64>() / n),
                )
            })
        })
        .collect()
}

/// Each validation unit's mapping and error, `[subject][recording]`.
pub type UnitResults<M> = Vec<Vec<(M, f64)>>;

/// One test × model over the whole study — what a GUI refit needs when one
/// slider moves: the mapping and its error for every validation recording,
/// `[subject][recording]`, recordings in parallel.
pub fn run_one<S: EvalSpace>(
    study: &Study<S::Point>,
    stats: &StudyStats<S>,
    test: Test,
    model: Model,
    allow_reflection: bool,
    centred: bool,
) -> Result<UnitResults<S::Mapping>, ValidationError> {
    let units = study.units();
    let results: Vec<(S::Mapping, f64)> = units
        .par_iter()
        .map_init(
            super::metric::Scratch::<S::Point>::default,
            |scratch, &(s, r)| {
                let recording = &study.subjects[s].recordings[r];
                let mapping = fit_unit(study, stats, test, (s, r), model, allow_reflection)?;
                let error = S::median_error(
                    &mapping,
                    validation_pairs(test, recording),
                    centred,
                    scratch,
                );
                Ok((mapping, error))
            },
        )
        // In order, so that an error names the first unit that has one.
        .collect::<Vec<_>>()
        .into_iter()
        .collect::<Result<_, ValidationError>>()?;
    let mut results = results.into_iter();
    Ok(study
        .subjects
        .iter()
        .map(|subject| results.by_ref().take(subject.recordings.len()).collect())
        .collect())
}
