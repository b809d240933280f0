//! The refit worker: one thread that loads studies and refits, so the UI
//! never blocks. Requests queue up; the worker takes them all at once and
//! runs only the newest load and the newest refit (latest request wins).
//! A refit answers in three outcomes — the views first, then every
//! subject's warp, then the validation (with the Uncertainty toggle on, the
//! subject's bootstrap comes right after the views) — and the later ones are skipped
//! when a newer request already waits (moves faster than the worker
//! coalesce). Results carry the request's generation; the app drops stale ones.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};

use crate::eval::Validation;
use crate::fit::{Dims, Planar, Spatial};
use crate::io::prep_cache::PrepCache;
use crate::io::study_folder::{self, LoadOptions};
use crate::live::dims::{AnyRefit, AnyRefitter, AnyStudy, AnyStudyWarps, AnyUncertainty};
use crate::live::refit::{RefitError, RefitRequest};
use crate::live::source::StudySource;
use crate::prep::{PrepOptions, SamplePosition, TrimRule};
use crate::progress::NoProgress;
use crate::sim::{SimOptions, Simulated};
use crate::study::Study;

/// A request to the worker.
pub enum Job {
    /// Load a study in a dimension, pre-processed with these options (the
    /// panel's trims: recordings shorter than the default 22 s of trims open
    /// when the panel trims less).
    Load(StudySource, Dims, PrepOptions),
    /// Refit this study, loaded already (it answers as a load does).
    Adopt(StudySource, AnyStudy),
    Refit {
        generation: u64,
        request: RefitRequest,
    },
}

/// What the worker sends back.
pub enum Outcome {
    Loaded {
        source: StudySource,
        study: AnyStudy,
        /// Recordings skipped as bad, one line each.
        skipped: Vec<String>,
        /// How many of them the fixed trims left too short (trims that fit would open them).
        too_short_for_trims: usize,
    },
    LoadFailed {
        source: StudySource,
        error: LoadFailure,
    },
    /// Stage 1: what the views show first.
    Refit {
        generation: u64,
        result: Result<AnyRefit, RefitError>,
    },
    /// With the Uncertainty toggle on, after stage 1: the subject's
    /// bootstrap (its mappings' intervals and node ellipses).
    Uncertainty {
        generation: u64,
        result: Result<AnyUncertainty, RefitError>,
    },
    /// Stage 2: every subject's warp under the selected model (after a
    /// successful stage 1, unless a newer request already waits).
    StudyWarps {
        generation: u64,
        result: Result<AnyStudyWarps, RefitError>,
    },
    /// Stage 3: the study's validation (likewise).
    Validation {
        generation: u64,
        result: Result<Arc<Validation>, RefitError>,
    },
}

/// The handle the app keeps.
pub struct Worker {
    sender: JobSender,
    pub outcomes: Receiver<Outcome>,
}

/// Sends jobs to the worker (a handle that can be shared between threads).
#[derive(Clone)]
pub struct JobSender {
    jobs: Sender<Job>,
    /// The newest refit generation sent (the worker skips stage 2 of older ones).
    latest: Arc<AtomicU64>,
}

impl JobSender {
    pub fn send(&self, job: Job) {
        if let Job::Refit { generation, .. } = &job {
            self.latest.fetch_max(*generation, Ordering::SeqCst);
        }
        // The thread only ends when every sender is dropped.
        let _ = self.jobs.send(job);
    }
}

/// Why a load failed, and whether trims that fit would open the study.
#[derive(Debug, thiserror::Error)]
pub enum LoadFailure {
    /// The built-in demo study could not be pre-processed with these trims.
    #[error("the built-in demo study: {0}")]
    Demo(crate::prep::PrepError),
    /// The folder could not be loaded; `too_short_for_trims` when the fixed
    /// trims left every recording too short (the message then says what to do).
    #[error("{}", folder_message(error, *too_short_for_trims))]
    Folder {
        error: study_folder::StudyError,
        too_short_for_trims: bool,
    },
}

impl LoadFailure {
    /// True when trims that fit would open the study.
    pub fn too_short_for_trims(&self) -> bool {
        matches!(
            self,
            LoadFailure::Folder {
                too_short_for_trims: true,
                ..
            }
        )
    }
}

/// A folder's load error, with what to do when every recording was too
/// short for the trims (they apply when a study is opened).
fn folder_message(error: &study_folder::StudyError, too_short: bool) -> String {
    if too_short {
        format!(
            "{error} (the trims apply when a study is opened: use trims that fit these \
             recordings, or lower Trim start and Trim end and open the folder again)"
        )
    } else {
        error.to_string()
    }
}

/// A folder's load error as a [`LoadFailure`].
fn load_error(prep: PrepOptions) -> impl Fn(study_folder::StudyError) -> LoadFailure {
    move |error| {
        let too_short_for_trims = matches!(
            &error,
            study_folder::StudyError::AllBad { first, .. } if first.is_too_short_for_trim()
        ) && prep.trim_rule == TrimRule::Fixed;
        LoadFailure::Folder {
            error,
            too_short_for_trims,
        }
    }
}

/// A study as loaded: it, its skipped recordings (one line each), and how
/// many of those the fixed trims left too short.
pub type LoadedStudy = (AnyStudy, Vec<String>, usize);

/// Loads a study in `dims`, pre-processed with `prep`: the demo in memory
/// (the 3-D demo in 3-D), or a folder (bad recordings skipped and reported;
/// through `cache` when given).
pub fn load(
    source: &StudySource,
    dims: Dims,
    prep: PrepOptions,
    cache: Option<&PrepCache>,
) -> Result<LoadedStudy, LoadFailure> {
    Ok(match dims {
        Dims::Planar => {
            let (study, skipped, too_short) = load_in::<Planar>(source, prep, cache)?;
            (AnyStudy::Planar(Arc::new(study)), skipped, too_short)
        }
        Dims::Spatial => {
            let (study, skipped, too_short) = load_in::<Spatial>(source, prep, cache)?;
            (AnyStudy::Spatial(Arc::new(study)), skipped, too_short)
        }
    })
}

/// A study in space `S` as loaded: it, its skipped recordings (one line
/// each), and how many of those the fixed trims left too short.
type LoadedIn<S> = (Study<<S as crate::fit::Space>::Point>, Vec<String>, usize);

/// [`load`] in space `S`.
fn load_in<S: Simulated>(
    source: &StudySource,
    prep: PrepOptions,
    cache: Option<&PrepCache>,
) -> Result<LoadedIn<S>, LoadFailure>
where
    S::Point: SamplePosition,
{
    let dir = match source {
        StudySource::Demo => {
            let loaded = crate::demo::demo_study::<S>(&SimOptions::default(), &prep, &NoProgress)
                .map_err(LoadFailure::Demo)?;
            return Ok((loaded.study, Vec::new(), 0));
        }
        StudySource::Folder(dir) => dir,
    };
    let options = LoadOptions {
        prep,
        skip_bad: true,
        cache: cache.cloned(),
    };
    let loaded = study_folder::load_study_as::<S::Point>(dir, &options, &NoProgress)
        .map_err(load_error(prep))?;
    let too_short = if prep.trim_rule == TrimRule::Fixed {
        loaded
            .skipped
            .iter()
            .filter(|e| e.is_too_short_for_trim())
            .count()
    } else {
        0
    };
    let mut skipped: Vec<String> = loaded.skipped.iter().map(|e| e.to_string()).collect();
    // The window lists the cache's warning with the skipped recordings.
    skipped.extend(loaded.cache_warning.map(|w| format!("warning: {w}")));
    Ok((loaded.study, skipped, too_short))
}

impl Worker {
    /// Starts the thread; `wake` is called after every outcome (a repaint
    /// request). Folders load without the pre-processed cache.
    pub fn spawn(wake: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        Self::spawn_with_cache(None, wake)
    }

    /// [`Worker::spawn`], folders loaded through `cache`.
    pub fn spawn_with_cache(
        cache: Option<PrepCache>,
        wake: impl Fn() + Send + 'static,
    ) -> std::io::Result<Self> {
        let (jobs, job_rx) = channel::<Job>();
        let (out_tx, outcomes) = channel::<Outcome>();
        let latest = Arc::new(AtomicU64::new(0));
        let latest_seen = latest.clone();
        std::thread::Builder::new()
            .name("warpbench-refit".to_owned())
            .spawn(move || run(&job_rx, &out_tx, &latest_seen, cache.as_ref(), &wake))?;
        Ok(Self {
            sender: JobSender { jobs, latest },
            outcomes,
        })
    }

    pub fn send(&self, job: Job) {
        self.sender.send(job);
    }

    /// The sending half and the outcomes, for a caller that reads the
    /// outcomes on another thread than the one sending.
    pub fn split(self) -> (JobSender, Receiver<Outcome>) {
        (self.sender, self.outcomes)
    }
}

fn run(
    jobs: &Receiver<Job>,
    out: &Sender<Outcome>,
    latest: &AtomicU64,
    cache: Option<&PrepCache>,
    wake: &dyn Fn(),
) {
    let mut refitter: Option<AnyRefitter> = None;
    let send = |outcome| {
        let _ = out.send(outcome);
        wake();
    };
    while let Ok(first) = jobs.recv() {
        // Everything queued: the newest load, the newest refit.
        let (mut load_job, mut refit_job) = (None, None);
        let mut take = |job| match job {
            Job::Load(source, dims, prep) => load_job = Some(Err((source, dims, prep))),
            Job::Adopt(source, study) => load_job = Some(Ok((source, study))),
            Job::Refit {
                generation,
                request,
            } => refit_job = Some((generation, request)),
        };
        take(first);
        loop {
            match jobs.try_recv() {
                Ok(job) => take(job),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => return,
            }
        }
        if let Some(job) = load_job {
            let (source, loaded) = match job {
                Ok((source, study)) => (source, Ok((study, Vec::new(), 0))),
                Err((source, dims, prep)) => {
                    let loaded = load(&source, dims, prep, cache);
                    (source, loaded)
                }
            };
            match loaded {
                Ok((study, skipped, too_short_for_trims)) => {
                    refitter = Some(AnyRefitter::new(&study));
                    send(Outcome::Loaded {
                        source,
                        study,
                        skipped,
                        too_short_for_trims,
                    });
                }
                Err(error) => send(Outcome::LoadFailed { source, error }),
            }
        }
        let (Some((generation, request)), Some(refitter)) = (refit_job, refitter.as_mut()) else {
            continue;
        };
        let result = refitter.refit(&request);
        let ok = result.is_ok();
        send(Outcome::Refit { generation, result });
        // Stages 2 and 3 only while nothing newer waits (they would be stale at once).
        let newest = || latest.load(Ordering::SeqCst) == generation;
        if !ok || !newest() {
            continue;
        }
        if request.uncertainty {
            let result = refitter.uncertainty(&request);
            send(Outcome::Uncertainty { generation, result });
            if !newest() {
                continue;
            }
        }
        let result = refitter.study_warps(&request);
        send(Outcome::StudyWarps { generation, result });
        let cached = refitter.cached_validation(&request);
        if cached.is_some() || newest() {
            let result = match cached {
                Some(v) => Ok(v),
                None => refitter.validation(&request),
            };
            send(Outcome::Validation { generation, result });
        }
        if request.uncertainty {
            // Last, so that they delay no view and no study-wide number:
            // every other subject's ellipses for Figs. 9–11, one by one,
            // until a newer request comes (a subject its recordings do not
            // determine has none).
            for id in refitter.subject_ids() {
                if !newest() {
                    break;
                }
                if id == request.subject {
                    continue;
                }
                let other = RefitRequest {
                    subject: id,
                    ..request.clone()
                };
                if let Ok(u) = refitter.uncertainty(&other) {
                    send(Outcome::Uncertainty {
                        generation,
                        result: Ok(u),
                    });
                }
            }
        }
    }
}
