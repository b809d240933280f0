//! The four validation tests of the paper (§V, DESIGN.md §2). The unit of
//! validation is one recording; a subject's error in a test is the mean over
//! its validation recordings.
//!
//! Training sets come from the core's sufficient statistics, never from
//! points again: test 3 subtracts a recording from its subject's sum, test 4
//! a subject from the study's sum.

use rayon::prelude::*;

use crate::fit::{self, ArmLengths, FitError, FitOptions, FitStats, Mapping, Model, PairsRef};
use crate::study::{Recording, Study};

use super::metric::median_error;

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

    pub fn number(self) -> u8 {
        self as u8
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

/// A fit that failed inside a test, with where.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("test {test}, recording {recording}, {model} mapping: {error}")]
pub struct ValidationError {
    pub test: u8,
    pub recording: String,
    pub model: Model,
    pub error: FitError,
}

/// Sufficient statistics of every recording, its first half, each subject and the study.
#[derive(Clone, Debug)]
pub struct StudyStats {
    /// `[subject][recording]`: statistics of all pairs and of the first ⌊n/2⌋.
    pub recordings: Vec<Vec<(FitStats, FitStats)>>,
    pub subjects: Vec<FitStats>,
    pub total: FitStats,
    pub segment_samples: usize,
}

fn recording_stats(
    recording: &Recording,
    segment_samples: usize,
) -> Result<(FitStats, FitStats), ValidationError> {
    let pairs = recording.prepared.pairs.as_ref();
    let wrap = |error| ValidationError {
        test: 0,
        recording: recording.name.clone(),
        model: Model::Similarity,
        error,
    };
    let full = FitStats::from_pairs(pairs, segment_samples).map_err(wrap)?;
    let (first, _) = pairs.split_at(pairs.len() / 2);
    let half = FitStats::from_pairs(first, segment_samples).map_err(wrap)?;
    Ok((full, half))
}

impl StudyStats {
    /// One pass over every recording (in parallel), then sums.
    pub fn new(study: &Study, segment_samples: usize) -> Result<Self, ValidationError> {
        let recordings = study
            .subjects
            .par_iter()
            .map(|s| {
                s.recordings
                    .iter()
                    .map(|r| recording_stats(r, segment_samples))
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<Vec<_>, _>>()?;
        let subjects: Vec<FitStats> = recordings
            .iter()
            .map(|rs| rs.iter().map(|(full, _)| *full).sum())
            .collect();
        let total = subjects.iter().copied().sum();
        Ok(Self {
            recordings,
            subjects,
            total,
            segment_samples,
        })
    }

    /// The training statistics of `test` for recording `r` of subject `s`.
    pub fn training(&self, test: Test, s: usize, r: usize) -> FitStats {
        match test {
            Test::SameRecording => self.recordings[s][r].0,
            Test::SplitRecording => self.recordings[s][r].1,
            Test::OtherRecordings => self.subjects[s] - self.recordings[s][r].0,
            Test::OtherSubjects => self.total - self.subjects[s],
        }
    }
}

/// The validation pairs of `test` for a recording.
pub fn validation_pairs(test: Test, recording: &Recording) -> PairsRef<'_> {
    let pairs = recording.prepared.pairs.as_ref();
    match test {
        Test::SplitRecording => pairs.split_at(pairs.len() / 2).1,
        _ => pairs,
    }
}

/// Fit options for validating on `recording`: the traditional scale uses the
/// *validation* subject's arm lengths.
pub fn options_for(recording: &Recording, allow_reflection: bool) -> Result<FitOptions, FitError> {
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
pub fn fit_unit(
    study: &Study,
    stats: &StudyStats,
    test: Test,
    (s, r): (usize, usize),
    model: Model,
    allow_reflection: bool,
) -> Result<Mapping, ValidationError> {
    let recording = &study.subjects[s].recordings[r];
    let fail = |error| ValidationError {
        test: test.number(),
        recording: recording.name.clone(),
        model,
        error,
    };
    let options = options_for(recording, allow_reflection).map_err(fail)?;
    fit::fit(model, &stats.training(test, s, r), &options).map_err(fail)
}

/// Fits `model` to all recordings of subject `s` combined (the subject's own
/// mapping, drawn as its warp grid), with that subject's arm lengths.
pub fn fit_subject(
    study: &Study,
    stats: &StudyStats,
    s: usize,
    model: Model,
    allow_reflection: bool,
) -> Result<Mapping, ValidationError> {
    let subject = &study.subjects[s];
    let fail = |error| ValidationError {
        test: 0,
        recording: format!("subject {}", subject.id),
        model,
        error,
    };
    let first = subject
        .recordings
        .first()
        .ok_or(FitError::TooFewPairs { needed: 1, got: 0 })
        .map_err(fail)?;
    let options = options_for(first, allow_reflection).map_err(fail)?;
    fit::fit(model, &stats.subjects[s], &options).map_err(fail)
}

/// The four models' mappings, in the paper's order, from `fit_one(model)`;
/// the first failure is returned.
pub fn four_models<E>(
    mut fit_one: impl FnMut(Model) -> Result<Mapping, E>,
) -> Result<[Mapping; 4], E> {
    let [a, b, c, d] = Model::ALL.map(&mut fit_one);
    Ok([a?, b?, c?, d?])
}

/// The four mappings of each subject, fitted to all its recordings combined
/// (the warps of Table I and Figs. 9–11), subjects in parallel.
pub fn subject_mappings(
    study: &Study,
    stats: &StudyStats,
    allow_reflection: bool,
) -> Result<Vec<[Mapping; 4]>, ValidationError> {
    (0..study.subjects.len())
        .into_par_iter()
        .map(|s| four_models(|model| fit_subject(study, stats, s, model, allow_reflection)))
        .collect()
}

/// The mappings of one test: `[subject][recording][model]`.
pub type TestMappings = Vec<Vec<[Mapping; 4]>>;

/// Fits the four models for every validation recording of `test`.
pub fn fit_test(
    study: &Study,
    stats: &StudyStats,
    test: Test,
    allow_reflection: bool,
) -> Result<TestMappings, ValidationError> {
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
                    four_models(|model| {
                        fit_unit(study, stats, test, (s, r), model, allow_reflection)
                    })
                })
                .collect()
        })
        .collect()
}

/// Errors of one test, metres: `[subject][recording][model]`.
pub type TestErrors = Vec<Vec<[f64; 4]>>;

/// The centred median error of every mapping on its validation recording.
pub fn evaluate_test(
    study: &Study,
    test: Test,
    mappings: &TestMappings,
    centred: bool,
) -> TestErrors {
    study
        .subjects
        .par_iter()
        .zip(mappings)
        .map(|(subject, subject_mappings)| {
            let mut scratch = super::metric::Scratch::default();
            subject
                .recordings
                .iter()
                .zip(subject_mappings)
                .map(|(recording, four)| {
                    let pairs = validation_pairs(test, recording);
                    std::array::from_fn(|m| median_error(&four[m], pairs, centred, &mut scratch))
                })
                .collect()
        })
        .collect()
}

/// A subject's error per model: the mean over its validation recordings.
pub fn subject_means(errors: &TestErrors) -> Vec<[f64; 4]> {
    errors
        .iter()
        .map(|recordings| {
            let n = recordings.len() as f64;
            std::array::from_fn(|m| recordings.iter().map(|e| e[m]).sum::<f64>() / n)
        })
        .collect()
}

/// One test × model over the whole study — what a GUI refit needs when one
/// slider moves: the mapping and its error for every validation recording,
/// `[subject][recording]`, recordings in parallel.
pub fn run_one(
    study: &Study,
    stats: &StudyStats,
    test: Test,
    model: Model,
    allow_reflection: bool,
    centred: bool,
) -> Result<Vec<Vec<(Mapping, f64)>>, ValidationError> {
    let units: Vec<(usize, usize)> = study
        .subjects
        .iter()
        .enumerate()
        .flat_map(|(s, subject)| (0..subject.recordings.len()).map(move |r| (s, r)))
        .collect();
    let results: Vec<(Mapping, f64)> = units
        .par_iter()
        .map_init(super::metric::Scratch::default, |scratch, &(s, r)| {
            let recording = &study.subjects[s].recordings[r];
            let mapping = fit_unit(study, stats, test, (s, r), model, allow_reflection)?;
            let error = median_error(
                &mapping,
                validation_pairs(test, recording),
                centred,
                scratch,
            );
            Ok((mapping, error))
        })
        .collect::<Result<_, ValidationError>>()?;
    let mut results = results.into_iter();
    Ok(study
        .subjects
        .iter()
        .map(|subject| results.by_ref().take(subject.recordings.len()).collect())
        .collect())
}
