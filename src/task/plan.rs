//! Which mapping a subject drives through, and who the simulated person is,
//! for a validation test. The mapping is trained on the test's training
//! side; the person's correspondence `g` is the study's truth when it has
//! one, otherwise the inverse of the subject's variable similarity fitted
//! to the test's held-out side, so the mapping under test never saw the
//! data that models the person:
//!
//! | test | mapping trained on | `g` without a truth from |
//! |---|---|---|
//! | 1 | all the subject's recordings | — (no held-out side: refused) |
//! | 2 | the first halves of the subject's recordings | their second halves |
//! | 3 | the subject's 1st, 3rd, 5th … recordings (name order) | its 2nd, 4th … |
//! | 4 | every other subject's recordings | the subject's own |

use super::TaskError;
use super::correspondence::{Correspondence, InverseMapping};
use crate::eval::{StudyStats, Test};
use crate::fit::{self, ArmLengths, FitOptions, FitStats, Mapping, Model, PairsRef, Point};
use crate::sim::SubjectParams;
use crate::study::Study;

/// The person the simulated operator models.
#[derive(Clone, Debug)]
pub enum OperatorModel {
    /// A synthetic subject's own perception (the study's truth).
    Truth(SubjectParams),
    /// The inverse of a variable similarity fitted to held-out recordings.
    Inverse(InverseMapping),
}

impl OperatorModel {
    /// Where `g` comes from, for reports.
    pub fn source(&self) -> &'static str {
        match self {
            OperatorModel::Truth(_) => "truth",
            OperatorModel::Inverse(_) => "held_out_variable_similarity",
        }
    }
}

impl Correspondence for OperatorModel {
    fn hand_for(&self, robot_m: Point) -> Point {
        match self {
            OperatorModel::Truth(params) => params.hand_for(robot_m),
            OperatorModel::Inverse(inverse) => inverse.hand_for(robot_m),
        }
    }
}

/// One subject's blocks to run: the ring centre, the person, a mapping per model.
#[derive(Clone, Debug)]
pub struct SubjectPlan {
    pub subject: usize,
    pub id: String,
    /// The centre of the subject's recorded robot paths, metres.
    pub centre_m: Point,
    pub operator: OperatorModel,
    pub mappings: Vec<Mapping>,
}

/// The training and held-out statistics of subject `s` under `test`.
fn split(
    study: &Study,
    stats: &StudyStats,
    test: Test,
    s: usize,
) -> Result<(FitStats, Option<FitStats>), TaskError> {
    let subject = &study.subjects[s];
    let recordings = &stats.recordings[s];
    let fit_error = |error| TaskError::Fit {
        subject: subject.id.clone(),
        what: "the held-out side".to_owned(),
        error,
    };
    Ok(match test {
        Test::SameRecording => (stats.subjects[s], None),
        Test::SplitRecording => {
            let train = recordings.iter().map(|(_, first_half)| *first_half).sum();
            let mut held = FitStats::default();
            for recording in &subject.recordings {
                let pairs = recording.prepared.pairs.as_ref();
                let (_, second) = pairs.split_at(pairs.len() / 2);
                held += FitStats::from_pairs(second, stats.segment_samples).map_err(fit_error)?;
            }
            (train, Some(held))
        }
        Test::OtherRecordings => {
            if recordings.len() < 2 {
                return Err(TaskError::TooFewRecordings {
                    subject: subject.id.clone(),
                    recordings: recordings.len(),
                });
            }
            let side = |parity| {
                recordings
                    .iter()
                    .enumerate()
                    .filter(|(r, _)| r % 2 == parity)
                    .map(|(_, (full, _))| *full)
                    .sum::<FitStats>()
            };
            (side(0), Some(side(1)))
        }
        Test::OtherSubjects => {
            if study.subjects.len() < 2 {
                return Err(TaskError::TooFewSubjects);
            }
            (stats.total - stats.subjects[s], Some(stats.subjects[s]))
        }
    })
}

/// The rings' centre for subject `s`: the mean of its recorded robot paths, metres.
pub fn robot_centre(study: &Study, s: usize) -> Point {
    mean_position(study, s, |p| p.robot_m)
}

/// The mean of one side of subject `s`'s pairs (`human_m` or `robot_m`), metres.
fn mean_position(study: &Study, s: usize, side: fn(PairsRef<'_>) -> &[Point]) -> Point {
    let (sum, n) = study.subjects[s]
        .recordings
        .iter()
        .flat_map(|r| side(r.prepared.pairs.as_ref()).iter())
        .fold((nalgebra::Vector2::zeros(), 0usize), |(sum, n), p| {
            (sum + p.coords, n + 1)
        });
    Point::from(sum / n.max(1) as f64)
}

/// Subject `s`'s plan under `test` for `models`; `truth` the subject's true
/// parameters when the study has them.
pub fn plan_subject(
    study: &Study,
    stats: &StudyStats,
    test: Test,
    s: usize,
    models: &[Model],
    truth: Option<&SubjectParams>,
) -> Result<SubjectPlan, TaskError> {
    let subject = &study.subjects[s];
    if truth.is_none() && test == Test::SameRecording {
        return Err(TaskError::NoHeldOutSide);
    }
    let (train, held_out) = split(study, stats, test, s)?;
    let first = subject
        .recordings
        .first()
        .ok_or(TaskError::TooFewRecordings {
            subject: subject.id.clone(),
            recordings: 0,
        })?;
    let fit_error = |what: String| {
        let id = subject.id.clone();
        move |error| TaskError::Fit {
            subject: id,
            what,
            error,
        }
    };
    let arms = ArmLengths::new(first.meta.human_arm_m, first.meta.robot_arm_m)
        .map_err(fit_error("the arm lengths".to_owned()))?;
    let options = FitOptions {
        allow_reflection: false,
        arms: Some(arms),
    };
    let mappings = models
        .iter()
        .map(|&model| {
            fit::fit(model, &train, &options)
                .map_err(fit_error(format!("the {model} mapping ({test})")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let operator = match (truth, held_out) {
        (Some(params), _) => OperatorModel::Truth(params.clone()),
        (None, Some(held)) => {
            let what = format!("the operator's variable similarity ({test}, held-out side)");
            let g =
                fit::fit(Model::VariableSimilarity, &held, &options).map_err(fit_error(what))?;
            let inverse = InverseMapping::new(g, mean_position(study, s, |p| p.human_m))
                .ok_or_else(|| TaskError::SingularOperator {
                    subject: subject.id.clone(),
                })?;
            OperatorModel::Inverse(inverse)
        }
        (None, None) => return Err(TaskError::NoHeldOutSide),
    };
    Ok(SubjectPlan {
        subject: s,
        id: subject.id.clone(),
        // The centre of the subject's recorded robot paths.
        centre_m: robot_centre(study, s),
        operator,
        mappings,
    })
}

/// The order of `n` blocks for the subject at `subject_index`: row
/// `subject_index mod n` of a Williams Latin square (Williams 1949). Its
/// first row is `0, 1, n−1, 2, n−2, …` and row `r` adds `r` modulo `n`, so
/// over `n` subjects every block comes once in each position and, for an
/// even `n`, every block follows every other exactly once.
pub fn block_order(subject_index: usize, n: usize) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let first: Vec<usize> = (0..n)
        .map(|j| {
            if j == 0 {
                0
            } else if j % 2 == 1 {
                j.div_ceil(2)
            } else {
                n - j / 2
            }
        })
        .collect();
    let r = subject_index % n;
    first.into_iter().map(|b| (b + r) % n).collect()
}
