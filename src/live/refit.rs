//! What a slider move recomputes, through the shared core only, in the
//! order the window shows it:
//! 1. the views ([`Refitter::refit`]): the selected recording's four
//!    mappings under the selected test and the subject's four warps
//!    (Table I), from the statistics of that subject's recordings alone
//!    (test 4 trains on the other subjects and needs the whole study's);
//! 2. the selected model's warp of every subject (Figs. 9–11,
//!    [`Refitter::study_warps`]);
//! 3. the whole validation for the current segment length (the subject's
//!    per-test errors, Fig. 4, the ANOVA and Tukey table:
//!    [`Refitter::validation`]).
//!
//! [`Refitter`] caches what does not change with the selection: the
//! re-trimmed study, each recording's sufficient statistics per trim and
//! segment length ([`StatsCache`]), the validations. All run in either
//! dimension (`S`: [`Planar`], the paper, or [`fit::Spatial`],
//! docs/design.md §2.1), through the same protocol as `validate`.

use std::sync::Arc;

use crate::eval::uncertainty::SubjectUncertainty;
use crate::eval::{self, EvalSpace, StudyStats, Test, Validation};
use crate::fit::bootstrap::BootstrapOptions;
use crate::fit::{self, Model, PerModel, Planar};
use crate::live::recent::Recent;
use crate::live::stats_cache::{StatsCache, StatsKey};
use crate::prep::{PrepOptions, TrimRule};
use crate::study::Study;

/// Segment lengths a selection may ask for, seconds (the panel's slider).
pub const SEGMENT_RANGE_S: std::ops::RangeInclusive<f64> = 0.1..=3.0;
/// Trims a selection may ask for, seconds (the panel's sliders).
pub const TRIM_START_RANGE_S: std::ops::RangeInclusive<f64> = 0.0..=40.0;
pub const TRIM_END_RANGE_S: std::ops::RangeInclusive<f64> = 0.0..=10.0;

/// The part of the settings a refit depends on.
#[derive(Clone, Debug, PartialEq)]
pub struct RefitRequest {
    pub subject: String,
    pub recording: String,
    pub model: Model,
    pub test: Test,
    pub segment_s: f64,
    pub trim_start_s: f64,
    pub trim_end_s: f64,
    /// How a recording too short for the trims is trimmed.
    pub trim_rule: TrimRule,
    pub centred: bool,
    /// Bootstrap the subject's four mappings and draw their warps' node
    /// ellipses ([`Refitter::uncertainty`]).
    pub uncertainty: bool,
}

impl RefitRequest {
    /// What a workbench opens on for `subject`'s `recording`: the variable
    /// similarity under test 3, the default trims, centred, with the
    /// dimension's default segment length.
    pub fn opening(subject: &str, recording: &str, dims: fit::Dims) -> Self {
        Self {
            subject: subject.to_owned(),
            recording: recording.to_owned(),
            model: Model::VariableSimilarity,
            test: Test::OtherRecordings,
            segment_s: dims.default_segment_s(),
            trim_start_s: crate::prep::PrepOptions::default().trim_start_s,
            trim_end_s: crate::prep::PrepOptions::default().trim_end_s,
            trim_rule: TrimRule::Fixed,
            centred: true,
            uncertainty: false,
        }
    }

    /// The pre-processing of this request's trims.
    pub fn prep_options(&self) -> PrepOptions {
        PrepOptions::with_trims(self.trim_start_s, self.trim_end_s).with_rule(self.trim_rule)
    }

    /// The trims and their rule, bit for bit (the caches' key).
    pub fn trim_key(&self) -> TrimKey {
        (
            self.trim_start_s.to_bits(),
            self.trim_end_s.to_bits(),
            self.trim_rule,
        )
    }
}

/// The result of stage 1: what the views show first.
#[derive(Clone, Debug)]
pub struct Refit<S: EvalSpace = Planar> {
    pub request: RefitRequest,
    /// The study as trimmed for this request.
    pub study: Arc<Study<S::Point>>,
    /// Indices of the selected subject and recording in `study`.
    pub subject: usize,
    pub recording: usize,
    /// The four mappings validated on the selected recording in the selected test (paper order).
    pub recording_mappings: PerModel<S::Mapping>,
    /// Their errors on the test's validation pairs of that recording, metres.
    pub recording_errors_m: PerModel<f64>,
    /// The subject's own four mappings (all its recordings combined): Table I.
    pub subject_mappings: PerModel<S::Mapping>,
}

impl<S: EvalSpace> Refit<S> {
    pub fn subject_id(&self) -> &str {
        &self.study.subjects[self.subject].id
    }
}

/// The result of stage 2: the selected model's warp of every subject.
#[derive(Clone, Debug)]
pub struct StudyWarps<S: EvalSpace = Planar> {
    pub request: RefitRequest,
    /// The study as trimmed for this request.
    pub study: Arc<Study<S::Point>>,
    /// The selected model fitted to each subject's recordings combined:
    /// Figs. 9–11 (none for a subject whose recordings do not determine it:
    /// too short or too still).
    pub model_mappings: Vec<Option<S::Mapping>>,
}

/// The result of the uncertainty stage: the selected subject's four
/// mappings with their bootstrap intervals and node spreads.
#[derive(Clone, Debug)]
pub struct LiveUncertainty<S: EvalSpace = Planar> {
    pub request: RefitRequest,
    pub subject: String,
    pub models: Arc<SubjectUncertainty<S>>,
}

/// The bootstrap the window draws: the defaults (1000 resamples, 2 s blocks, seed 0).
pub const LIVE_BOOTSTRAP: BootstrapOptions = BootstrapOptions {
    resamples: fit::bootstrap::DEFAULT_RESAMPLES,
    block_s: fit::bootstrap::DEFAULT_BLOCK_S,
    seed: 0,
};

/// A trim's start and end, bit for bit, and its rule (the caches' key).
pub type TrimKey = (u64, u64, TrimRule);

/// Why a refit failed (shown in the panel; the previous result stays).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RefitError {
    /// The trims leave a recording unusable.
    #[error("trim: recording {recording}: {error}")]
    Trim {
        recording: String,
        error: crate::prep::PrepError,
    },
    /// The segment length gives no segment.
    #[error("segment: {0}")]
    Segment(fit::FitError),
    #[error("no subject {0:?} in the study")]
    UnknownSubject(String),
    #[error("subject {subject} has no recording {recording:?}")]
    UnknownRecording { subject: String, recording: String },
    /// The study's design forbids the test for the subject: the reason.
    #[error("{0}")]
    TestForbidden(String),
    /// A fit of the refit failed.
    #[error(transparent)]
    Fit(#[from] eval::ValidationError),
    /// The validation (stage 2) failed.
    #[error(transparent)]
    Validation(#[from] eval::EvalError),
    /// The bootstrap of the uncertainty stage failed.
    #[error("uncertainty: {0}")]
    Uncertainty(String),
}

/// Caches of the refit: keyed by trim, segment length and centring.
pub struct Refitter<S: EvalSpace = Planar> {
    base: Arc<Study<S::Point>>,
    trimmed: Option<(TrimKey, Arc<Study<S::Point>>)>,
    stats: StatsCache<S>,
    validations: Recent<(TrimKey, u64, bool), Arc<Validation>>,
    uncertainties: Recent<BootstrapKey, Arc<SubjectUncertainty<S>>>,
}

/// What a subject's bootstrap depends on: the trims, the segment length
/// and the subject. A bootstrap (and the ellipses logged from it) holds
/// while the key is the same.
pub type BootstrapKey = (StatsKey, String);

/// The key of `request`'s subject's bootstrap; the one rule the refitter's
/// cache and the window's logged ellipses both go by.
pub fn bootstrap_key(request: &RefitRequest) -> Result<BootstrapKey, fit::FitError> {
    let n = fit::segment_samples(request.segment_s)?;
    Ok(((request.trim_key(), n), request.subject.clone()))
}

impl<S: EvalSpace> Refitter<S> {
    /// Validations kept (each a few tens of kB), the least recently used dropped.
    pub const VALIDATIONS: usize = 64;
    /// Subjects' bootstraps kept (each about 100 kB with its node spreads).
    pub const UNCERTAINTIES: usize = 16;

    /// A refitter of `study` as loaded (with its default trim).
    pub fn new(study: Arc<Study<S::Point>>) -> Self {
        Self {
            base: study,
            trimmed: None,
            stats: StatsCache::default(),
            validations: Recent::new(Self::VALIDATIONS),
            uncertainties: Recent::new(Self::UNCERTAINTIES),
        }
    }

    pub fn study(&self) -> &Arc<Study<S::Point>> {
        &self.base
    }

    /// Drops the cached bootstraps, as a trim or segment-length move does
    /// (`bench` times cold toggles with it).
    pub fn forget_uncertainties(&mut self) {
        self.uncertainties = Recent::new(Self::UNCERTAINTIES);
    }

    fn trimmed(&mut self, request: &RefitRequest) -> Result<Arc<Study<S::Point>>, RefitError> {
        let key = request.trim_key();
        if let Some((k, study)) = &self.trimmed
            && *k == key
        {
            return Ok(study.clone());
        }
        let options = request.prep_options();
        let study = Arc::new(
            self.base
                .retrimmed(&options)
                .map_err(|(recording, error)| RefitError::Trim { recording, error })?,
        );
        self.trimmed = Some((key, study.clone()));
        Ok(study)
    }

    /// The statistics cache's key of `request`.
    fn stats_key(request: &RefitRequest) -> Result<StatsKey, RefitError> {
        let n = fit::segment_samples(request.segment_s).map_err(RefitError::Segment)?;
        Ok((request.trim_key(), n))
    }

    /// The whole study's statistics for `request`'s trim and segment length.
    fn study_stats(
        &mut self,
        request: &RefitRequest,
        study: &Study<S::Point>,
    ) -> Result<Arc<StudyStats<S>>, RefitError> {
        let key = Self::stats_key(request)?;
        Ok(self.stats.study(key, study)?)
    }

    /// Stage 1: the fits the views show first — the recording's four
    /// mappings and its errors, the subject's four warps.
    pub fn refit(&mut self, request: &RefitRequest) -> Result<Refit<S>, RefitError> {
        let study = self.trimmed(request)?;
        let key = Self::stats_key(request)?;
        let s = study
            .subjects
            .iter()
            .position(|s| s.id == request.subject)
            .ok_or_else(|| RefitError::UnknownSubject(request.subject.clone()))?;
        let subject = &study.subjects[s];
        let r = subject
            .recordings
            .iter()
            .position(|r| r.name == request.recording)
            .ok_or_else(|| RefitError::UnknownRecording {
                subject: request.subject.clone(),
                recording: request.recording.clone(),
            })?;
        if let Some(why) = eval::design_forbids(&study, request.test, s) {
            return Err(RefitError::TestForbidden(why));
        }
        let own = self.stats.subject(key, &study, s)?;
        let training = match eval::protocol::training_within_subject(
            request.test,
            &own.recordings[r],
            &own.sum,
        ) {
            Some(training) => training,
            None => self
                .study_stats(request, &study)?
                .training(request.test, s, r),
        };
        let recording = &subject.recordings[r];
        let recording_mappings = PerModel::from_fn(|model| {
            eval::protocol::fit_training(recording, request.test, model, &training, false)
        })
        .transpose()?;
        let pairs = eval::protocol::validation_pairs(request.test, recording);
        let mut scratch = eval::metric::Scratch::default();
        let recording_errors_m = PerModel::from_fn(|m| {
            S::median_error(&recording_mappings[m], pairs, request.centred, &mut scratch)
        });
        let subject_mappings =
            PerModel::from_fn(|model| eval::fit_subject_to(subject, &own.sum, model, false))
                .transpose()?;
        Ok(Refit {
            request: request.clone(),
            study: study.clone(),
            subject: s,
            recording: r,
            recording_mappings,
            recording_errors_m,
            subject_mappings,
        })
    }

    /// Stage 2: the selected model's warp of every subject (Figs. 9–11).
    pub fn study_warps(&mut self, request: &RefitRequest) -> Result<StudyWarps<S>, RefitError> {
        let study = self.trimmed(request)?;
        let stats = self.study_stats(request, &study)?;
        let model_mappings = (0..study.subjects.len())
            .map(
                |subject| match eval::fit_subject(&study, &stats, subject, request.model, false) {
                    Ok(mapping) => Ok(Some(mapping)),
                    Err(e) if e.error.is_undetermined_by_data() => Ok(None),
                    Err(e) => Err(e),
                },
            )
            .collect::<Result<Vec<_>, _>>()?;
        Ok(StudyWarps {
            request: request.clone(),
            study,
            model_mappings,
        })
    }

    /// The uncertainty stage: the selected subject's four mappings on all
    /// its recordings with their bootstrap intervals ([`LIVE_BOOTSTRAP`]) and
    /// the spreads of the warp lattice's [`EvalSpace::ellipse_nodes`]
    /// (cached per trim, segment length and subject).
    pub fn uncertainty(
        &mut self,
        request: &RefitRequest,
    ) -> Result<LiveUncertainty<S>, RefitError> {
        let study = self.trimmed(request)?;
        let key = bootstrap_key(request).map_err(RefitError::Segment)?;
        if let Some(models) = self.uncertainties.peek(&key) {
            return Ok(LiveUncertainty {
                request: request.clone(),
                subject: request.subject.clone(),
                models: models.clone(),
            });
        }
        let s = study
            .subjects
            .iter()
            .position(|s| s.id == request.subject)
            .ok_or_else(|| RefitError::UnknownSubject(request.subject.clone()))?;
        let own = self.stats.subject(key.0, &study, s)?;
        let models = eval::uncertainty::subject_uncertainty::<S>(
            &study.subjects[s],
            &own.sum,
            key.0.1,
            false,
            &LIVE_BOOTSTRAP,
            &S::ellipse_nodes(),
        )
        .map_err(|e| match e {
            eval::uncertainty::UncertaintyError::Fit(e) => RefitError::Fit(e),
            other => RefitError::Uncertainty(other.to_string()),
        })?;
        let models = Arc::new(models);
        self.uncertainties
            .get_or_insert_with(key, || models.clone());
        Ok(LiveUncertainty {
            request: request.clone(),
            subject: request.subject.clone(),
            models,
        })
    }

    /// The cached validation for `request`'s trim, segment length and centring, if computed.
    pub fn cached_validation(&self, request: &RefitRequest) -> Option<Arc<Validation>> {
        self.validations
            .peek(&Self::validation_key(request))
            .cloned()
    }

    fn validation_key(request: &RefitRequest) -> (TrimKey, u64, bool) {
        (
            request.trim_key(),
            request.segment_s.to_bits(),
            request.centred,
        )
    }

    /// Stage 3: tests 1–4, the ANOVA and Tukey-Kramer (cached).
    pub fn validation(&mut self, request: &RefitRequest) -> Result<Arc<Validation>, RefitError> {
        if let Some(v) = self.cached_validation(request) {
            return Ok(v);
        }
        let study = self.trimmed(request)?;
        let options = eval::ValidateOptions {
            segment_s: request.segment_s,
            allow_reflection: false,
            centred: request.centred,
        };
        // The cached statistics of this trim and segment length.
        let known = self.study_stats(request, &study)?;
        // After a move of the segment length alone, the linear models'
        // errors of another length's validation are this one's too.
        let key = Self::validation_key(request);
        let earlier = self
            .validations
            .find(|(trim, _, centred)| *trim == key.0 && *centred == key.2)
            .cloned();
        let (validation, _) = match earlier {
            Some(earlier) => {
                eval::validate_after_segment_move(&study, &options, Some(&known), &earlier)?
            }
            None => eval::validate_in(&study, &options, Some(&known), |_| Ok(None))?,
        };
        // The verdicts once, here, not per frame of the panel.
        let verdicts = eval::uncertainty::warp_verdicts(&validation, &LIVE_BOOTSTRAP);
        let validation = Arc::new(Validation {
            warp_verdicts: Some(verdicts),
            ..validation
        });
        self.validations
            .get_or_insert_with(Self::validation_key(request), || validation.clone());
        Ok(validation)
    }
}
