//! How sure the numbers are (docs/uncertainty.md): bootstrap intervals of a
//! subject's four mappings and of their warps' lattice nodes
//! ([`crate::fit::bootstrap`]), the per-test mean errors' 95 % intervals
//! over subjects, and per subject whether the variable similarity's warp is
//! real: the interval of its held-out gain over the similarity in test 3.

use std::collections::BTreeMap;

use rand::Rng;
use rayon::prelude::*;
use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

use super::protocol::{Test, ValidationError, options_for};
use super::space::EvalSpace;
use super::{Validation, stats};
use crate::fit::bootstrap::{self, BootstrapError, BootstrapOptions, Draw, RecordingBlocks};
use crate::fit::interval::{Interval, percentile_interval, unwrap_angle_rad};
use crate::fit::spread::{MAX_DIMS, sample_covariance};
use crate::fit::{FitOptions, FitStats, Model, PerModel, Position};
use crate::progress::{NoProgress, Progress};
use crate::study::{Recording, Subject};

/// The level of every interval here.
pub const LEVEL: f64 = 0.95;

/// Why the intervals could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UncertaintyError {
    #[error("{unit}: {error}")]
    Bootstrap { unit: String, error: BootstrapError },
    #[error(transparent)]
    Fit(#[from] ValidationError),
}

/// One parameter's point estimate and its bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ParameterInterval {
    #[serde(skip)]
    pub name: &'static str,
    #[serde(skip)]
    pub unit: &'static str,
    pub value: f64,
    pub ci95: Interval,
}

/// A lattice node's image under the point estimate and the covariance of
/// its bootstrap images (row-major, `dims × dims`), square metres.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeSpread<P> {
    pub node: P,
    pub image: P,
    pub covariance_m2: Vec<f64>,
}

/// One model's mapping (fitted to all the pairs), its parameters'
/// intervals, its nodes' spreads, and how many resamples it could not fit.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelUncertainty<M, P> {
    pub mapping: M,
    pub parameters: Vec<ParameterInterval>,
    pub nodes: Vec<NodeSpread<P>>,
    pub failed_resamples: usize,
}

impl<M: Serialize, P> Serialize for ModelUncertainty<M, P> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(3))?;
        map.serialize_entry("mapping", &self.mapping)?;
        map.serialize_entry("ci95", &Ci95(&self.parameters))?;
        map.serialize_entry("failed_resamples", &self.failed_resamples)?;
        map.end()
    }
}

/// Parameters' intervals as `{"<name>": [lo, hi], …}` in the parameters' order.
pub struct Ci95<'a>(pub &'a [ParameterInterval]);

impl Serialize for Ci95<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for p in self.0 {
            map.serialize_entry(p.name, &p.ci95)?;
        }
        map.end()
    }
}

/// A subject's four models with their uncertainty.
pub type SubjectUncertainty<S> =
    PerModel<ModelUncertainty<<S as crate::fit::Space>::Mapping, <S as crate::fit::Space>::Point>>;

/// The bootstrap stream of a subject: the same intervals for it in every
/// command and whatever other subjects the study holds.
pub fn subject_stream(id: &str) -> u64 {
    xxhash_rust::xxh3::xxh3_64(id.as_bytes())
}

/// The recordings, ready to be resampled (in parallel, kept in order); an
/// error names the first recording that has one.
pub fn recording_blocks<'a, S: EvalSpace>(
    recordings: impl IntoIterator<Item = (&'a str, crate::fit::PairsRef<'a, S::Point>)>,
    segment_samples: usize,
    options: &BootstrapOptions,
) -> Result<Vec<RecordingBlocks<S>>, UncertaintyError> {
    let block_samples = options
        .block_samples()
        .map_err(|error| UncertaintyError::Bootstrap {
            unit: "the bootstrap".to_owned(),
            error,
        })?;
    let recordings: Vec<_> = recordings.into_iter().collect();
    recordings
        .par_iter()
        .map(|&(name, pairs)| {
            RecordingBlocks::new(pairs, segment_samples, block_samples, options.block_s).map_err(
                |error| UncertaintyError::Bootstrap {
                    unit: format!("recording {name}"),
                    error,
                },
            )
        })
        .collect::<Vec<_>>()
        .into_iter()
        .collect()
}

/// `models` fitted to each resample of `blocks` (`[resample][model]`,
/// `None` where a resample does not determine the model). Resamples run in
/// parallel, each from its own generator: the result is the same on any
/// number of threads. Each fitted resample advances `progress` by one.
pub fn resampled_mappings<S: EvalSpace>(
    blocks: &[RecordingBlocks<S>],
    models: &[Model],
    fit_options: &FitOptions,
    options: &BootstrapOptions,
    stream: u64,
    progress: &dyn Progress,
) -> Vec<Vec<Option<S::Mapping>>> {
    (0..options.resamples)
        .into_par_iter()
        .map_init(Draw::default, |draw, r| {
            let stats = bootstrap::resample(blocks, options.seed, stream, r, draw);
            let fitted = models
                .iter()
                .map(|&model| S::fit(model, &stats, fit_options).ok())
                .collect();
            progress.advance(1);
            fitted
        })
        .collect()
}

/// Parameters that get no interval: counts and flags, and the traditional
/// scale, which is set by the arm lengths rather than fitted.
pub(crate) fn is_fitted_parameter(model: Model, name: &str) -> bool {
    !(name == "segments" || name == "reflection" || model == Model::Traditional && name == "scale")
}

/// `point`'s parameters with their percentile intervals over `resampled`
/// (angles unwrapped about the point estimate), and the spreads of the
/// images of `nodes`.
pub fn model_uncertainty<S: EvalSpace>(
    point: S::Mapping,
    resampled: &[&S::Mapping],
    failed_resamples: usize,
    nodes: &[S::Point],
) -> ModelUncertainty<S::Mapping, S::Point> {
    let model = S::model(&point);
    let resampled_parameters: Vec<Vec<crate::fit::Parameter>> =
        resampled.iter().map(|m| S::parameters(m)).collect();
    let parameters = S::parameters(&point)
        .into_iter()
        .enumerate()
        .filter(|(_, p)| is_fitted_parameter(model, p.name))
        .filter_map(|(i, p)| {
            let mut values: Vec<f64> = resampled_parameters
                .iter()
                .map(|parameters| {
                    let v = parameters[i].value;
                    if p.unit == "rad" && p.name.starts_with("theta") {
                        unwrap_angle_rad(v, p.value)
                    } else {
                        v
                    }
                })
                .collect();
            let ci95 = percentile_interval(&mut values, LEVEL)?;
            Some(ParameterInterval {
                name: p.name,
                unit: p.unit,
                value: p.value,
                ci95,
            })
        })
        .collect();
    let dims = S::Point::DIMS;
    // The nodes in parallel; each node's images in resample order.
    let nodes = nodes
        .par_iter()
        .map_init(Vec::new, |images, &node| {
            images.clear();
            images.extend(resampled.iter().map(|m| {
                let image = S::apply(m, node);
                let mut coords = [0.0; MAX_DIMS];
                for (j, c) in coords.iter_mut().enumerate().take(dims) {
                    *c = image.coord(j);
                }
                coords
            }));
            NodeSpread {
                node,
                image: S::apply(&point, node),
                covariance_m2: sample_covariance(images, dims),
            }
        })
        .collect();
    ModelUncertainty {
        mapping: point,
        parameters,
        nodes,
        failed_resamples,
    }
}

/// A subject's four mappings on all its recordings (`subject_stats`, their
/// summed statistics) with their bootstrap intervals and the spreads of
/// `nodes` (none: no spreads).
pub fn subject_uncertainty<S: EvalSpace>(
    subject: &Subject<S::Point>,
    subject_stats: &FitStats<S>,
    segment_samples: usize,
    allow_reflection: bool,
    options: &BootstrapOptions,
    nodes: &[S::Point],
) -> Result<SubjectUncertainty<S>, UncertaintyError> {
    subject_uncertainty_in::<S>(
        subject,
        subject_stats,
        segment_samples,
        allow_reflection,
        options,
        nodes,
        &NoProgress,
    )
}

/// [`subject_uncertainty`], each resample reported to `progress` as it is fitted.
fn subject_uncertainty_in<S: EvalSpace>(
    subject: &Subject<S::Point>,
    subject_stats: &FitStats<S>,
    segment_samples: usize,
    allow_reflection: bool,
    options: &BootstrapOptions,
    nodes: &[S::Point],
    progress: &dyn Progress,
) -> Result<SubjectUncertainty<S>, UncertaintyError> {
    let point = PerModel::from_fn(|model| {
        super::fit_subject_to::<S>(subject, subject_stats, model, allow_reflection)
    })
    .transpose()?;
    let blocks = recording_blocks::<S>(
        subject
            .recordings
            .iter()
            .map(|r: &Recording<S::Point>| (r.name.as_str(), r.prepared.pairs.as_ref())),
        segment_samples,
        options,
    )?;
    let fit_options = subject
        .recordings
        .first()
        .map(|r| options_for(r, allow_reflection))
        .transpose()
        .map_err(|error| ValidationError {
            test: None,
            unit: super::FitUnit::Subject(subject.id.clone()),
            model: None,
            error,
        })?
        .unwrap_or_default();
    let resamples = resampled_mappings(
        &blocks,
        &Model::ALL,
        &fit_options,
        options,
        subject_stream(&subject.id),
        progress,
    );
    Ok(PerModel::from_fn(|model| {
        let fitted: Vec<&S::Mapping> = resamples
            .iter()
            .filter_map(|four| four[model.index()].as_ref())
            .collect();
        let failed = resamples.len() - fitted.len();
        model_uncertainty::<S>(point[model].clone(), &fitted, failed, nodes)
    }))
}

/// Every subject's [`subject_uncertainty`] at `nodes` (subjects in
/// parallel), `subject_stats[s]` subject `s`'s summed statistics; `None`
/// for a subject whose recordings do not determine its mappings.
pub fn every_subject_uncertainty<S: EvalSpace>(
    study: &crate::study::Study<S::Point>,
    subject_stats: &[FitStats<S>],
    segment_samples: usize,
    options: &BootstrapOptions,
    nodes: &[S::Point],
) -> Result<Vec<Option<SubjectUncertainty<S>>>, UncertaintyError> {
    study
        .subjects
        .par_iter()
        .zip(subject_stats)
        .map(|(subject, stats)| {
            match subject_uncertainty::<S>(subject, stats, segment_samples, false, options, nodes) {
                Ok(u) => Ok(Some(u)),
                Err(UncertaintyError::Fit(_)) => Ok(None),
                Err(e) => Err(e),
            }
        })
        // In order, so that an error names the first subject that has one.
        .collect::<Vec<_>>()
        .into_iter()
        .collect()
}

/// The mean over subjects of one model's error in a test and its 95 %
/// t-interval, `mean ± t(0.975, n − 1)·sd/√n`, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeanInterval {
    pub mean: f64,
    pub ci95: Interval,
}

/// Is the warp real? A subject's test-3 held-out error of the similarity
/// minus the variable similarity's (the mean over its recordings, each
/// fitted on the subject's other recordings), with the percentile interval
/// of that mean over resamples of its recordings — the unit of validation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WarpVerdict {
    pub difference_m: f64,
    pub ci95_m: Interval,
    pub recordings: usize,
    /// The interval lies above 0: the variable similarity predicts held-out motion better.
    pub supported: bool,
    pub sentence: String,
}

/// The verdict's words for subject `id`.
fn verdict_sentence(id: &str, difference_m: f64, ci: Interval, recordings: usize) -> String {
    let mm = |m: f64| format!("{:.2}", m * 1e3);
    let (how, what) = if ci.lo > 0.0 {
        (
            "lower",
            "the warp is real (the interval excludes 0)".to_owned(),
        )
    } else if ci.hi < 0.0 {
        (
            "higher",
            "the similarity does better (the interval excludes 0)".to_owned(),
        )
    } else {
        (
            if difference_m >= 0.0 {
                "lower"
            } else {
                "higher"
            },
            "no evidence of a warp beyond the similarity (the interval includes 0)".to_owned(),
        )
    };
    format!(
        "subject {id}: the variable similarity's held-out error (test 3) is {} mm {how} than the \
         similarity's (95 % interval of the difference {} to {} mm over {recordings} recordings): {what}.",
        mm(difference_m.abs()),
        mm(ci.lo),
        mm(ci.hi)
    )
}

/// The verdict from a subject's per-recording differences (similarity −
/// variable similarity, metres): their mean and its percentile interval over
/// `options.resamples` resamples of the recordings.
pub fn warp_verdict(
    id: &str,
    differences_m: &[f64],
    options: &BootstrapOptions,
) -> Option<WarpVerdict> {
    let n = differences_m.len();
    if n < 2 {
        return None;
    }
    let mean = |v: &mut dyn Iterator<Item = f64>| v.sum::<f64>() / n as f64;
    let difference_m = mean(&mut differences_m.iter().copied());
    // A stream of its own: the recordings' draws never reuse the pairs' numbers.
    let stream = subject_stream(id) ^ 0x7761_7270_7265_616c;
    let mut means: Vec<f64> = (0..options.resamples)
        .map(|r| {
            let mut rng = bootstrap::resample_rng(options.seed, stream, r);
            mean(&mut (0..n).map(|_| differences_m[rng.random_range(0..n)]))
        })
        .collect();
    let ci95_m = percentile_interval(&mut means, LEVEL)?;
    Some(WarpVerdict {
        difference_m,
        ci95_m,
        recordings: n,
        supported: ci95_m.lo > 0.0,
        sentence: verdict_sentence(id, difference_m, ci95_m, n),
    })
}

/// A whole study's uncertainty: `validate --ci`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(bound(serialize = "M: Serialize"))]
pub struct StudyUncertainty<M: Serialize, P> {
    pub resamples: usize,
    pub block_s: f64,
    pub seed: u64,
    /// `[subject][model]`: the mapping on all the subject's recordings and its intervals.
    pub subjects: BTreeMap<String, PerModel<ModelUncertainty<M, P>>>,
    /// `[test][model]`: the mean error over subjects and its 95 % interval, metres.
    pub mean_error_m: BTreeMap<String, PerModel<MeanInterval>>,
    /// `[subject]`: is the warp real (test 3)?
    pub warp_real: BTreeMap<String, WarpVerdict>,
}

/// The per-test mean errors' intervals over subjects.
pub fn mean_error_intervals(validation: &Validation) -> BTreeMap<String, PerModel<MeanInterval>> {
    validation
        .tests
        .iter()
        .filter_map(|report| {
            let per_model = PerModel::from_fn(|model| {
                let values: Vec<f64> = report.mean_error_m.values().map(|m| m[model]).collect();
                stats::t_interval(&values, LEVEL).map(|(mean, ci95)| MeanInterval { mean, ci95 })
            })
            .0;
            let [a, b, c, d] = per_model;
            Some((
                format!("test{}", report.test.number()),
                PerModel([a?, b?, c?, d?]),
            ))
        })
        .collect()
}

/// Test 3's held-out error differences similarity − variable similarity of
/// each subject's recordings, metres.
fn warp_differences_m(validation: &Validation) -> BTreeMap<&str, Vec<f64>> {
    let mut by_subject: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    let Some(report) = validation.test(Test::OtherRecordings) else {
        return by_subject;
    };
    for (name, errors) in &report.recording_errors_m {
        if let Some(recording) = validation.recordings.get(name) {
            by_subject
                .entry(recording.subject.as_str())
                .or_default()
                .push(errors[Model::Similarity] - errors[Model::VariableSimilarity]);
        }
    }
    by_subject
}

/// Each subject's "is the warp real?" from test 3's per-recording errors.
pub fn warp_verdicts(
    validation: &Validation,
    options: &BootstrapOptions,
) -> BTreeMap<String, WarpVerdict> {
    warp_differences_m(validation)
        .into_iter()
        .filter_map(|(id, d)| Some((id.to_owned(), warp_verdict(id, &d, options)?)))
        .collect()
}

/// One subject's "is the warp real?" (the same as its entry of [`warp_verdicts`]).
pub fn subject_warp_verdict(
    validation: &Validation,
    subject: &str,
    options: &BootstrapOptions,
) -> Option<WarpVerdict> {
    let differences_m = warp_differences_m(validation).remove(subject)?;
    warp_verdict(subject, &differences_m, options)
}

/// `validate --ci`: every subject's four mappings with their intervals
/// (subjects in parallel), the per-test mean errors' intervals and the
/// warp verdicts. `subject_stats[s]` are subject `s`'s summed statistics.
/// `progress` counts the resamples fitted, over all subjects.
pub fn study_uncertainty<S: EvalSpace>(
    study: &crate::study::Study<S::Point>,
    subject_stats: &[FitStats<S>],
    validation: &Validation,
    segment_samples: usize,
    allow_reflection: bool,
    options: &BootstrapOptions,
    progress: &dyn Progress,
) -> Result<StudyUncertainty<S::Mapping, S::Point>, UncertaintyError> {
    let kept = study
        .subjects
        .iter()
        .filter(|subject| validation_has(validation, &subject.id))
        .count();
    progress.start("bootstrap", (kept * options.resamples) as u64);
    let subjects = study
        .subjects
        .par_iter()
        .zip(subject_stats)
        .filter(|(subject, _)| validation_has(validation, &subject.id))
        .map(|(subject, stats)| {
            subject_uncertainty_in::<S>(
                subject,
                stats,
                segment_samples,
                allow_reflection,
                options,
                &[],
                progress,
            )
            .map(|u| (subject.id.clone(), u))
        })
        // In subject order, so that an error names the first subject that has one.
        .collect::<Vec<_>>()
        .into_iter()
        .collect::<Result<BTreeMap<_, _>, _>>();
    progress.finish();
    let subjects = subjects?;
    Ok(StudyUncertainty {
        resamples: options.resamples,
        block_s: options.block_s,
        seed: options.seed,
        subjects,
        mean_error_m: mean_error_intervals(validation),
        warp_real: warp_verdicts(validation, options),
    })
}

/// True when some test ran on subject `id` (a subject left out of every
/// test has no mappings to bootstrap).
fn validation_has(validation: &Validation, id: &str) -> bool {
    validation
        .tests
        .iter()
        .any(|t| t.mean_error_m.contains_key(id))
}

/// `value` of parameter `p` in readable units: metres as mm, radians as degrees.
pub fn value_text(p: &ParameterInterval, value: f64) -> String {
    let (factor, unit, digits) = match p.unit {
        "m" => (1e3, " mm".to_owned(), 2),
        "rad" => (180.0 / std::f64::consts::PI, "°".to_owned(), 2),
        "" => (1.0, String::new(), 4),
        other => (1.0, format!(" {other}"), 4),
    };
    format!("{:.*}{unit}", digits, value * factor)
}

/// `p`'s name without the unit suffix its [`value_text`] already shows
/// (`theta_c_rad` → `theta_c`, `scale_a_per_m` → `scale_a`).
pub fn label_text(p: &ParameterInterval) -> &'static str {
    let suffix = match p.unit {
        "m" => "_m",
        "rad" => "_rad",
        "1/m" => "_per_m",
        "rad/m" => "_rad_per_m",
        _ => return p.name,
    };
    p.name.strip_suffix(suffix).unwrap_or(p.name)
}

/// A parameter's value and interval in readable units ([`value_text`]).
fn parameter_text(p: &ParameterInterval) -> String {
    let bare = |v: f64| {
        let text = value_text(p, v);
        text.split(' ')
            .next()
            .unwrap_or_default()
            .trim_end_matches('°')
            .to_owned()
    };
    format!(
        "{} {} [{}, {}]",
        label_text(p),
        value_text(p, p.value),
        bare(p.ci95.lo),
        bare(p.ci95.hi)
    )
}

/// `validate --ci` as text: the per-test intervals, each subject's
/// parameters with theirs, and the warp verdicts' sentences.
pub fn uncertainty_text<M: Serialize, P>(u: &StudyUncertainty<M, P>) -> String {
    let mut out = format!(
        "\nUncertainty: {} bootstrap resamples, blocks of {} s within each recording (whole \
         segments for the variable similarity), seed {}; 95 % intervals in brackets.\n",
        u.resamples, u.block_s, u.seed
    );
    out.push_str("\nMean error over subjects (t-interval over subjects):\n");
    for (test, models) in &u.mean_error_m {
        let cells: Vec<String> = models
            .iter()
            .map(|(model, m)| {
                format!(
                    "{} {:.2} mm [{:.2}, {:.2}]",
                    model.label(),
                    m.mean * 1e3,
                    m.ci95.lo * 1e3,
                    m.ci95.hi * 1e3
                )
            })
            .collect();
        out.push_str(&format!("  {test}: {}\n", cells.join("; ")));
    }
    out.push_str("\nEach subject's mappings on all its recordings:\n");
    for (id, models) in &u.subjects {
        out.push_str(&format!("  subject {id}\n"));
        for (model, m) in models.iter() {
            let failed = if m.failed_resamples > 0 {
                format!(" ({} resamples not determined)", m.failed_resamples)
            } else {
                String::new()
            };
            let texts: Vec<String> = m.parameters.iter().map(parameter_text).collect();
            // Four to a line: the variable similarity's twelve take three.
            for (i, chunk) in texts.chunks(4).enumerate() {
                let head = if i == 0 {
                    format!("{}:", model.label())
                } else {
                    String::new()
                };
                out.push_str(&format!("    {head:<21} {}", chunk.join("; ")));
                out.push_str(if i == 0 { &failed } else { "" });
                out.push('\n');
            }
        }
    }
    if !u.warp_real.is_empty() {
        out.push_str("\nIs the warp real? (test 3, held-out error of the similarity minus the variable similarity's)\n");
        for verdict in u.warp_real.values() {
            out.push_str(&format!("  {}\n", verdict.sentence));
        }
    }
    out
}
