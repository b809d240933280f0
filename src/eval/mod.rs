//! Evaluation (paper §V, docs/design.md §2): the centred median error, the four
//! validation tests, the statistics and the ground-truth recovery. Pure: a
//! study in, numbers out; [`validate`] runs it all.

pub mod icc;
pub mod metric;
pub mod protocol;
pub mod recovery;
pub mod retest;
pub mod space;
pub mod stats;
pub mod studentized_range;
pub mod uncertainty;
pub mod warps;

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::fit::{self, Model, PerModel};
use crate::study::Study;
use crate::truth::TrueWarps;
pub use protocol::{
    DesignVerdict, FitUnit, PerTest, Skipped, StudyStats, Test, ValidationError, design_allows,
    design_forbids,
};
pub use space::EvalSpace;
pub use stats::{Anova, StatsError, TukeyPair};
pub use warps::{SubjectFit, fit_subject, fit_subject_to, subject_mappings};

/// Options of a validation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidateOptions {
    pub segment_s: f64,
    pub allow_reflection: bool,
    /// Centre before measuring (docs/design.md §2); off only in the GUI's "centring off".
    pub centred: bool,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        Self {
            segment_s: fit::DEFAULT_SEGMENT_S,
            allow_reflection: false,
            centred: true,
        }
    }
}

/// Why a validation could not be completed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EvalError {
    #[error(transparent)]
    Segment(fit::FitError),
    #[error(transparent)]
    Fit(#[from] ValidationError),
    #[error("{test}: {error}")]
    Stats { test: Test, error: StatsError },
    /// No test can run on the study: every reason, joined.
    #[error("no validation test can run: {0}")]
    NothingToValidate(String),
}

/// One recording in the validation JSON.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RecordingSummary {
    pub subject: String,
    pub offset_samples: i64,
    pub pairs: usize,
}

/// One test in the validation JSON.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TestReport {
    pub test: Test,
    /// `mean_error_m[subject][model]`, for the subjects the test ran on.
    pub mean_error_m: BTreeMap<String, PerModel<f64>>,
    /// None when fewer than two subjects have the test's errors (see [`Skipped`]).
    pub anova: Option<Anova>,
    /// Per recording and model, metres (not in the JSON).
    #[serde(skip)]
    pub recording_errors_m: BTreeMap<String, PerModel<f64>>,
}

/// Mean and standard error over subjects of one model's error in a test, metres (Fig. 4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelSummary {
    pub mean_m: f64,
    /// `sd / √n`, the sample standard deviation over the n subjects (0 for one subject).
    pub standard_error_m: f64,
}

impl TestReport {
    /// Fig. 4's bars: per model (paper order), the mean of the subjects' errors and its standard error.
    pub fn model_summary(&self) -> PerModel<ModelSummary> {
        PerModel::from_fn(|model| {
            let values: Vec<f64> = self.mean_error_m.values().map(|m| m[model]).collect();
            let n = values.len() as f64;
            let mean_m = values.iter().sum::<f64>() / n;
            let variance =
                values.iter().map(|v| (v - mean_m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
            ModelSummary {
                mean_m,
                standard_error_m: variance.sqrt() / n.sqrt(),
            }
        })
    }

    /// The subjects the test ran on.
    pub fn subject_count(&self) -> usize {
        self.mean_error_m.len()
    }
}

/// The validation of a study: docs/design.md §3's JSON, plus `recovery_mm` with a truth.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Validation {
    pub segment_s: f64,
    pub recordings: BTreeMap<String, RecordingSummary>,
    /// The tests that ran, in the paper's order.
    pub tests: Vec<TestReport>,
    /// What the study's design did not allow, and why (empty for a full study).
    pub skipped: Vec<Skipped>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recovery_mm: Option<BTreeMap<String, PerModel<f64>>>,
    /// Each subject's "is the warp real?" when the producer computed them
    /// once with the validation (the window's refit does; not in the JSON:
    /// `validate --ci` reports them with the intervals).
    #[serde(skip)]
    pub warp_verdicts: Option<BTreeMap<String, uncertainty::WarpVerdict>>,
}

impl Validation {
    /// The subjects of the study.
    pub fn subject_count(&self) -> usize {
        let subjects: std::collections::BTreeSet<&str> = self
            .recordings
            .values()
            .map(|r| r.subject.as_str())
            .collect();
        subjects.len()
    }

    /// The report of `test`, when it ran.
    pub fn test(&self, test: Test) -> Option<&TestReport> {
        self.tests.iter().find(|r| r.test == test)
    }

    /// Why `test` did not run at all, when it did not.
    pub fn why_not(&self, test: Test) -> Option<&Skipped> {
        self.skipped
            .iter()
            .find(|s| s.test == test && s.is_whole_test())
    }

    /// What the study left out of `test` (the whole test, a part of it, its statistics).
    pub fn skipped_in(&self, test: Test) -> impl Iterator<Item = &Skipped> {
        self.skipped.iter().filter(move |s| s.test == test)
    }
}

/// Time spent in each phase of [`validate`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    pub fit_statistics: Duration,
    pub fit: Duration,
    pub evaluate: Duration,
    pub statistics: Duration,
}

/// Runs tests 1–4 for the four models, their statistics, and (with a truth)
/// the recovery, in space `S`: distances in the plane, or in space.
pub fn validate<S: EvalSpace>(
    study: &Study<S::Point>,
    truth: Option<&TrueWarps<S::Point>>,
    options: &ValidateOptions,
) -> Result<(Validation, Timings), EvalError> {
    validate_in::<S>(study, options, None, |stats| {
        truth
            .map(|t| recovery::recovery_mm(study, stats, t, options.allow_reflection))
            .transpose()
    })
}

/// The recovery of a validation: `recovery_mm[subject][model]`, when a truth is known.
type Recovery = Option<BTreeMap<String, PerModel<f64>>>;

/// Tests 1–4, their statistics, and `recovery` (given the study's statistics)
/// in space `S`, as far as the study's design allows
/// ([`protocol::design_allows`]; test 2 also leaves out a recording whose
/// first half cannot be fitted); what could not run is in
/// [`Validation::skipped`]. `known` are this study's statistics when the
/// caller has them already (used when their segment length is the options';
/// computed otherwise).
pub fn validate_in<S: EvalSpace>(
    study: &Study<S::Point>,
    options: &ValidateOptions,
    known: Option<&StudyStats<S>>,
    recovery: impl FnOnce(&StudyStats<S>) -> Result<Recovery, ValidationError>,
) -> Result<(Validation, Timings), EvalError> {
    validate_with(study, options, known, None, recovery)
}

/// [`validate_in`] after a move of the segment length alone: `earlier` is a
/// validation of the same study, trims and centring under another segment
/// length, whose errors of the traditional, similarity and affine mappings
/// are taken recording by recording (their fits use no segments, so their
/// errors do not depend on its length; a recording `earlier` lacks is
/// evaluated). Only the variable similarity's errors are computed anew.
pub fn validate_after_segment_move<S: EvalSpace>(
    study: &Study<S::Point>,
    options: &ValidateOptions,
    known: Option<&StudyStats<S>>,
    earlier: &Validation,
) -> Result<(Validation, Timings), EvalError> {
    validate_with(study, options, known, Some(earlier), |_| Ok(None))
}

fn validate_with<S: EvalSpace>(
    study: &Study<S::Point>,
    options: &ValidateOptions,
    known: Option<&StudyStats<S>>,
    earlier: Option<&Validation>,
    recovery: impl FnOnce(&StudyStats<S>) -> Result<Recovery, ValidationError>,
) -> Result<(Validation, Timings), EvalError> {
    let mut timings = Timings::default();
    let segment_samples = fit::segment_samples(options.segment_s).map_err(EvalError::Segment)?;
    let mut skipped = Vec::new();
    // Each test's units as far as the design allows: [test][subject] → recordings.
    let allowed: Vec<Vec<bool>> = Test::ALL
        .iter()
        .map(|&test| {
            let verdicts = protocol::design_allows(study, test);
            skipped.extend(verdicts.skipped);
            verdicts.subjects
        })
        .collect();
    if study.recordings().next().is_none() {
        return Err(EvalError::NothingToValidate(
            "the study has no recordings".to_owned(),
        ));
    }
    let start = Instant::now();
    let computed;
    let stats = match known {
        Some(stats) if stats.segment_samples == segment_samples => stats,
        _ => {
            computed = StudyStats::<S>::of_study(study, segment_samples)?;
            &computed
        }
    };
    timings.fit_statistics = start.elapsed();

    let start = Instant::now();
    let fitted = Test::ALL
        .iter()
        .map(|&test| {
            protocol::fit_test(
                study,
                stats,
                test,
                &allowed[test.index()],
                options.allow_reflection,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let recovery = recovery(stats)?;
    timings.fit = start.elapsed();

    // Recordings whose training pairs do not determine a model (test 2: a
    // first half too short), said per recording, or for the whole test.
    let mut ran = [true; 4];
    for (test, mappings) in Test::ALL.iter().zip(&fitted) {
        let mut units = 0;
        let mut failures = Vec::new();
        for (subject, recordings) in study.subjects.iter().zip(mappings) {
            for (recording, unit) in subject.recordings.iter().zip(recordings) {
                match unit {
                    None => {}
                    Some(Ok(_)) => units += 1,
                    Some(Err(e)) => {
                        units += 1;
                        failures.push((subject, recording, e));
                    }
                }
            }
        }
        if units == 0 {
            ran[test.index()] = false;
        } else if failures.len() == units {
            ran[test.index()] = false;
            let (_, recording, error) = failures[0];
            let what = match test {
                Test::SplitRecording => "no recording's first half can be fitted",
                _ => "no recording's training set can be fitted",
            };
            skipped.push(Skipped::test(
                *test,
                format!(
                    "{what} (recording {}: {})",
                    recording.name,
                    unit_failure(error)
                ),
            ));
        } else {
            for (subject, recording, error) in failures {
                skipped.push(Skipped {
                    subject: Some(subject.id.clone()),
                    recording: Some(recording.name.clone()),
                    ..Skipped::test(
                        *test,
                        match test {
                            Test::SplitRecording => format!(
                                "its first half ({} pairs) does not determine the {}",
                                recording.prepared.pairs.len() / 2,
                                unit_failure(error)
                            ),
                            _ => format!(
                                "its training pairs do not determine the {}",
                                unit_failure(error)
                            ),
                        },
                    )
                });
            }
        }
    }

    let start = Instant::now();
    let tests: Vec<(Test, &protocol::TestMappings<S::Mapping>)> =
        Test::ALL.into_iter().zip(&fitted).collect();
    // The linear models' errors of an earlier segment length, when given.
    let earlier_error = |test: Test, s: usize, r: usize, model: Model| -> Option<f64> {
        if model == Model::VariableSimilarity {
            return None;
        }
        let name = &study.subjects[s].recordings[r].name;
        Some(earlier?.test(test)?.recording_errors_m.get(name)?[model])
    };
    let errors = protocol::evaluate_tests::<S>(study, &tests, options.centred, earlier_error);
    timings.evaluate = start.elapsed();

    let start = Instant::now();
    let report = |test: Test| -> Result<Option<TestReport>, EvalError> {
        if !ran[test.index()] {
            return Ok(None);
        }
        let errors = &errors[test.index()];
        // Subjects with at least one validated recording, and their means.
        let subjects: Vec<(usize, PerModel<f64>)> = protocol::subject_means(errors);
        let table: Vec<PerModel<f64>> = subjects.iter().map(|(_, m)| *m).collect();
        let anova = if table.len() < 2 {
            None
        } else {
            Some(stats::anova_two_way(&table).map_err(|error| EvalError::Stats { test, error })?)
        };
        let mean_error_m = subjects
            .iter()
            .map(|(s, m)| (study.subjects[*s].id.clone(), *m))
            .collect();
        let recording_errors_m = study
            .subjects
            .iter()
            .zip(errors)
            .flat_map(|(s, e)| {
                s.recordings
                    .iter()
                    .zip(e)
                    .filter_map(|(r, e)| e.map(|e| (r.name.clone(), e)))
            })
            .collect();
        Ok(Some(TestReport {
            test,
            mean_error_m,
            anova,
            recording_errors_m,
        }))
    };
    // The four tests' statistics (their Tukey p-values are quadratures) in parallel.
    let [one, two, three, four] = Test::ALL;
    let ((t1, t2), (t3, t4)) = rayon::join(
        || rayon::join(|| report(one), || report(two)),
        || rayon::join(|| report(three), || report(four)),
    );
    let reports: Vec<TestReport> = [t1?, t2?, t3?, t4?].into_iter().flatten().collect();
    timings.statistics = start.elapsed();
    for report in &reports {
        if report.anova.is_none() {
            skipped.push(Skipped {
                statistic: Some("anova"),
                ..Skipped::test(
                    report.test,
                    format!(
                        "the ANOVA and Tukey-Kramer comparisons need at least 2 subjects with \
                         every model's error; {} has {}",
                        report.test,
                        report.subject_count()
                    ),
                )
            });
        }
    }
    if reports.is_empty() {
        let reasons: Vec<String> = skipped.iter().map(Skipped::sentence).collect();
        return Err(EvalError::NothingToValidate(reasons.join(" ")));
    }
    skipped.sort_by_key(|s| (s.test, s.statistic.is_some()));

    let recordings = study
        .recordings()
        .map(|r| {
            let summary = RecordingSummary {
                subject: r.meta.subject.clone(),
                offset_samples: r.prepared.alignment.offset_samples,
                pairs: r.prepared.pairs.len(),
            };
            (r.name.clone(), summary)
        })
        .collect();
    Ok((
        Validation {
            segment_s: options.segment_s,
            recordings,
            tests: reports,
            skipped,
            recovery_mm: recovery,
            warp_verdicts: None,
        },
        timings,
    ))
}

/// "variable similarity mapping: no usable segment …".
fn unit_failure(error: &ValidationError) -> String {
    match error.model {
        Some(model) => format!("{} mapping: {}", model.label(), error.error),
        None => error.error.to_string(),
    }
}

fn join_and(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

fn p_text(p: f64) -> String {
    if p < 0.0001 {
        "p < 0.0001".to_owned()
    } else {
        format!("p = {p:.4}")
    }
}

/// One sentence in the style of the paper's §V for a test's statistics
/// (a test without them says so).
pub fn test_sentence(report: &TestReport) -> String {
    let test = report.test;
    let Some(a) = &report.anova else {
        return format!(
            "Test {} ({}): validated on {} subject(s), too few for the ANOVA.",
            test.number(),
            test.description(),
            report.subject_count()
        );
    };
    let stats = format!(
        "F({},{}) = {:.2}, {}, η² = {:.4}",
        a.df_model,
        a.df_error,
        a.f,
        p_text(a.p),
        a.eta_squared
    );
    if a.p >= stats::ALPHA {
        return format!(
            "Test {} ({}): the four mappings did not differ significantly ({stats}).",
            test.number(),
            test.description()
        );
    }
    // Group the significant differences by the worse model.
    let mut clauses = Vec::new();
    for worse in Model::ALL {
        let better: Vec<String> = a
            .tukey
            .iter()
            .filter(|t| t.significant)
            .filter_map(|t| {
                let (lower, higher) = if t.diff_m < 0.0 {
                    (t.a, t.b)
                } else {
                    (t.b, t.a)
                };
                (higher == worse).then(|| lower.label().to_owned())
            })
            .collect();
        if !better.is_empty() {
            let noun = if better.len() == 1 {
                "mapping"
            } else {
                "mappings"
            };
            clauses.push(format!(
                "the {} {noun} produced significantly lower error than the {} mapping",
                join_and(&better),
                worse.label()
            ));
        }
    }
    let body = if clauses.is_empty() {
        "the mappings differed overall, but no pair differed significantly in the Tukey-Kramer test"
            .to_owned()
    } else {
        clauses.join("; ")
    };
    format!(
        "Test {} ({}): {body} ({stats}).",
        test.number(),
        test.description()
    )
}

/// The readable report: errors in mm per test × model (mean ± standard error
/// over the subjects the test ran on, like Fig. 4), a sentence per test, what
/// the study's design left out and why, and the recovery.
pub fn report_text(validation: &Validation) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let subjects = validation.subject_count();
    let _ = writeln!(
        out,
        "Validation errors, mm (mean ± s.e. over the n subjects a test ran on, of {subjects}; \
         segment {} s)",
        validation.segment_s
    );
    let _ = write!(out, "{:<8} {:>3}", "test", "n");
    for model in Model::ALL {
        let _ = write!(out, " {:>21}", model.label());
    }
    let _ = writeln!(out);
    for test in Test::ALL {
        let _ = write!(out, "{:<8}", format!("Test {}", test.number()));
        let Some(report) = validation.test(test) else {
            let _ = writeln!(out, " {:>3} {:>21}", "-", "not run (see below)");
            continue;
        };
        let _ = write!(out, " {:>3}", report.subject_count());
        for summary in report.model_summary().values() {
            let (mean, se) = (summary.mean_m * 1000.0, summary.standard_error_m * 1000.0);
            // One subject has no standard error.
            let cell = if report.subject_count() > 1 {
                format!("{mean:.2} ± {se:.2}")
            } else {
                format!("{mean:.2}")
            };
            let _ = write!(out, " {cell:>21}");
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(out);
    for report in &validation.tests {
        if report.anova.is_some() {
            let _ = writeln!(out, "{}", test_sentence(report));
        }
    }
    for skipped in &validation.skipped {
        let _ = writeln!(out, "{}", skipped.sentence());
    }
    if let Some(recovery) = &validation.recovery_mm {
        let _ = writeln!(
            out,
            "\nRecovery of the true warp: RMS distance to the truth over the subject's workspace, mm"
        );
        let _ = write!(out, "{:<8}", "subject");
        for model in Model::ALL {
            let _ = write!(out, " {:>21}", model.label());
        }
        let _ = writeln!(out);
        for (subject, per_model) in recovery {
            let _ = write!(out, "{subject:<8}");
            for value in per_model.values() {
                let _ = write!(out, " {value:>21.2}");
            }
            let _ = writeln!(out);
        }
    }
    out
}
