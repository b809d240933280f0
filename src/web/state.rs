//! `GET /api/state`: the numbers the window's panel shows for the current
//! selection, as JSON: `{"generation":N,"selection":{…},
//! "recording_error_m":{"<model>":…},"subject_error_m":{"<test>":{"<model>":…}},
//! "busy":false, …}` plus the study's subjects and recordings (for the
//! page's choosers), the current test's ANOVA and Tukey-Kramer table, what
//! the study's design leaves out of the validation (`"skipped"`, as in
//! `validate --json`), the messages, and who changed the selection last.

use std::collections::BTreeMap;

use serde::Serialize;

use super::Shared;
use super::selection::{Catalogue, Selection};
use crate::eval::{Anova, Skipped};
use crate::fit::Model;

#[derive(Debug, Serialize)]
pub struct State {
    pub generation: u64,
    pub selection: Option<Selection>,
    /// This recording's error under each model in the chosen test, metres
    /// (the refit's, for the current selection).
    pub recording_error_m: Option<BTreeMap<&'static str, f64>>,
    /// The subject's mean error per test (`"1"`…`"4"`) and model, metres.
    pub subject_error_m: Option<BTreeMap<String, BTreeMap<&'static str, f64>>>,
    /// The chosen test's ANOVA with its Tukey-Kramer pairs (none when the
    /// test, or its statistics, did not run: see `skipped`).
    pub anova: Option<Anova>,
    /// What the validation could not run, and why (the validation's list,
    /// each with the sentence the window shows).
    pub skipped: Option<Vec<SkippedLine>>,
    /// The tests (`"3"`) the study's design does not allow for the selected
    /// subject, with the reason (the page greys them out).
    pub forbidden_tests: BTreeMap<String, String>,
    pub busy: bool,
    pub refit_error: Option<String>,
    pub validation_error: Option<String>,
    /// The client id of the last change, if a client made it.
    pub changed_by: Option<String>,
    /// The generation whose refit the stream shows, and how long after its
    /// post it was logged, milliseconds.
    pub logged_generation: u64,
    pub logged_after_ms: Option<f64>,
    pub study: Option<StudySummary>,
    /// The robot of the reach views (`POST /api/robot`, `serve --urdf`), if any.
    pub robot: Option<String>,
}

/// One entry of the validation's `skipped`, with its sentence.
#[derive(Debug, Serialize)]
pub struct SkippedLine {
    #[serde(flatten)]
    pub skipped: Skipped,
    pub sentence: String,
}

/// What the choosers offer.
#[derive(Debug, Serialize)]
pub struct StudySummary {
    pub dims: u8,
    /// Subject id → its recordings' names.
    pub subjects: BTreeMap<String, Vec<String>>,
    pub models: Vec<ModelInfo>,
    pub tests: Vec<TestInfo>,
}

#[derive(Debug, Serialize)]
pub struct ModelInfo {
    pub name: &'static str,
    pub label: &'static str,
    /// The palette's colour, `#rrggbb`.
    pub colour: String,
}

#[derive(Debug, Serialize)]
pub struct TestInfo {
    pub number: u8,
    pub description: &'static str,
}

impl State {
    pub fn of(s: &Shared) -> Self {
        // The refit shown is the current selection's only when it arrived
        // for it (a newer post may be in flight).
        let refit = s
            .refit
            .as_ref()
            .filter(|r| Some(r.request()) == s.request.as_ref());
        let recording_error_m = refit.map(|r| {
            let errors = match r {
                crate::live::dims::AnyRefit::Planar(r) => r.recording_errors_m,
                crate::live::dims::AnyRefit::Spatial(r) => r.recording_errors_m,
            };
            errors.iter().map(|(m, e)| (m.name(), *e)).collect()
        });
        let validation = s
            .validation
            .as_ref()
            .filter(|_| s.validation_generation == s.generation);
        let subject_error_m = match (validation, &s.request) {
            (Some(v), Some(request)) => Some(
                v.tests
                    .iter()
                    .filter_map(|report| {
                        let per_model = report.mean_error_m.get(&request.subject)?;
                        Some((
                            report.test.number().to_string(),
                            per_model.iter().map(|(m, e)| (m.name(), *e)).collect(),
                        ))
                    })
                    .collect(),
            ),
            _ => None,
        };
        let anova = match (validation, &s.request) {
            (Some(v), Some(request)) => v.test(request.test).and_then(|r| r.anova.clone()),
            _ => None,
        };
        let forbidden_tests = match (&s.study, &s.request) {
            (Some(study), Some(request)) => crate::eval::Test::ALL
                .into_iter()
                .filter_map(|t| {
                    let why = study.test_forbidden(&request.subject, t)?;
                    Some((t.number().to_string(), why))
                })
                .collect(),
            _ => BTreeMap::new(),
        };
        let skipped = validation.map(|v| {
            v.skipped
                .iter()
                .map(|k| SkippedLine {
                    skipped: k.clone(),
                    sentence: k.sentence(),
                })
                .collect()
        });
        Self {
            generation: s.generation,
            selection: s.request.as_ref().map(Selection::of),
            recording_error_m,
            subject_error_m,
            anova,
            skipped,
            forbidden_tests,
            busy: s.busy(),
            refit_error: s.refit_error.clone(),
            validation_error: s.validation_error.clone(),
            changed_by: s.changed_by.clone(),
            logged_generation: s.logged_generation,
            logged_after_ms: s.logged_after.map(|d| d.as_secs_f64() * 1e3),
            robot: s.robot.clone(),
            study: s.study.as_ref().map(|study| StudySummary {
                dims: study.dims().number(),
                subjects: study
                    .subjects()
                    .into_iter()
                    .map(|id| {
                        let recordings = study.recordings(&id).unwrap_or_default();
                        (id, recordings)
                    })
                    .collect(),
                models: Model::ALL
                    .into_iter()
                    .map(|m| {
                        let [r, g, b] = crate::viz::palette::model_colour(m);
                        ModelInfo {
                            name: m.name(),
                            label: m.label(),
                            colour: format!("#{r:02x}{g:02x}{b:02x}"),
                        }
                    })
                    .collect(),
                tests: crate::eval::Test::ALL
                    .into_iter()
                    .map(|t| TestInfo {
                        number: t.number(),
                        description: t.description(),
                    })
                    .collect(),
            }),
        }
    }
}
