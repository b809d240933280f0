//! The subjects' own mappings: each model fitted to all of a subject's
//! recordings combined — the warps that Table I, Figs. 9–11, the logged warp
//! grids and the window's warp views draw (paper §V-B), and the mappings the
//! ground-truth recovery measures.

use rayon::prelude::*;

use crate::fit::{FitError, Model, PerModel};
use crate::study::Study;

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
    let subject = &study.subjects[s];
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
    S::fit(model, &stats.subjects[s], &options).map_err(fail)
}

/// The four mappings of each subject, subjects in parallel.
pub fn subject_mappings<S: EvalSpace>(
    study: &Study<S::Point>,
    stats: &StudyStats<S>,
    allow_reflection: bool,
) -> Result<Vec<PerModel<S::Mapping>>, ValidationError> {
    (0..study.subjects.len())
        .into_par_iter()
        .map(|s| {
            PerModel::from_fn(|model| fit_subject(study, stats, s, model, allow_reflection))
                .transpose()
        })
        .collect()
}
