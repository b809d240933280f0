//! The subjects' own mappings: each model fitted to all of a subject's
//! recordings combined — the warps that Table I, Figs. 9–11, the logged warp
//! grids and the window's warp views draw (paper §V-B), and the mappings the
//! ground-truth recovery measures.

use rayon::prelude::*;

use crate::fit::{FitError, FitStats, Model, PerModel};
use crate::study::{Study, Subject};

use super::space::EvalSpace;

use super::protocol::{FitUnit, StudyStats, ValidationError, options_for};

/// Fits `model` to all recordings of subject `s` combined, with that
/// subject's arm lengths (those of its first recording).
pub fn fit_subject<S: EvalSpace>(
    study: &Study<S::Point>,
    stats: &StudyStats<S>,
    s: usize,
    model: Model,
    allow_reflection: bool,
) -> Result<S::Mapping, ValidationError> {
    fit_subject_to(
        &study.subjects[s],
        &stats.subjects[s],
        model,
        allow_reflection,
    )
}

/// Fits `model` to `stats`, the statistics of all of `subject`'s recordings
/// combined, with its arm lengths (those of its first recording).
pub fn fit_subject_to<S: EvalSpace>(
    subject: &Subject<S::Point>,
    stats: &FitStats<S>,
    model: Model,
    allow_reflection: bool,
) -> Result<S::Mapping, ValidationError> {
    let fail = |error| ValidationError {
        test: None,
        unit: FitUnit::Subject(subject.id.clone()),
        model: Some(model),
        error,
    };
    let first = subject
        .recordings
        .first()
        .ok_or(FitError::TooFewPairs { needed: 1, got: 0 })
        .map_err(fail)?;
    let options = options_for(first, allow_reflection).map_err(fail)?;
    S::fit(model, stats, &options).map_err(fail)
}

/// A subject's four own mappings, or why its recordings do not determine
/// one of them (too short or too still: [`FitError::is_undetermined_by_data`]).
pub type SubjectFit<M> = Result<PerModel<M>, ValidationError>;

/// The four mappings of each subject, subjects in parallel. A subject whose
/// recordings do not determine a model is its own entry's error; any other
/// failure (bad input) is the error of the whole.
pub fn subject_mappings<S: EvalSpace>(
    study: &Study<S::Point>,
    stats: &StudyStats<S>,
    allow_reflection: bool,
) -> Result<Vec<SubjectFit<S::Mapping>>, ValidationError> {
    (0..study.subjects.len())
        .into_par_iter()
        .map(|s| {
            let four =
                PerModel::from_fn(|model| fit_subject(study, stats, s, model, allow_reflection))
                    .transpose();
            match four {
                Err(e) if !e.error.is_undetermined_by_data() => Err(e),
                fit => Ok(fit),
            }
        })
        // In order, so that an error names the first subject that has one.
        .collect::<Vec<_>>()
        .into_iter()
        .collect()
}
