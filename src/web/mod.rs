//! The served workbench: `warpbench serve` gives a page with the
//! panel's controls beside Rerun's web viewer. Every control change posts
//! the selection; the server refits through the window's own path
//! ([`crate::live`]: the worker, newest request wins), logs the result to
//! the stream the viewer shows ([`crate::live::views`], each fit of a
//! recording under its own path since a served stream cannot drop
//! entities) and answers with the panel's numbers. One selection for every
//! client: a shared workbench, as one window.

pub mod selection;
pub mod server;
pub mod state;

use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

use rerun::RecordingStream;

use crate::eval::Validation;
use crate::live::dims::{AnyRefit, AnyStudy};
use crate::live::refit::RefitRequest;
use crate::live::source::StudySource;
use crate::live::views::AnyLoggedViews;
use crate::live::worker::{Job, JobSender, Outcome, Worker};
use crate::viz::entities::FrontTab;
use selection::{Catalogue, SelectionError, SelectionPatch};

/// The layout's last tab, made anew each time the layout is sent (the
/// served reach views: `serve --urdf`, or the page's robot).
pub type ExtraTabFn = Arc<dyn Fn() -> crate::viz::blueprint::ExtraTab + Send + Sync>;

/// What every client sees.
#[derive(Default)]
pub struct Shared {
    pub study: Option<AnyStudy>,
    /// The selection (none before the study is in).
    pub request: Option<RefitRequest>,
    /// Counts selection changes.
    pub generation: u64,
    /// The generation of the refit (or refit error) that arrived last.
    pub refit_generation: u64,
    pub refit: Option<AnyRefit>,
    pub refit_error: Option<String>,
    /// The generation of the validation (or its error) that arrived last.
    pub validation_generation: u64,
    pub validation: Option<Arc<Validation>>,
    pub validation_error: Option<String>,
    /// The generation whose refit is logged to the stream.
    pub logged_generation: u64,
    /// Who made the last change (the page's client id), if anyone.
    pub changed_by: Option<String>,
    /// When the last change was posted and when its refit was logged.
    pub posted_at: Option<Instant>,
    pub logged_after: Option<Duration>,
    /// Counts every change of the above (a cached answer is good while it holds).
    pub version: u64,
    /// `GET /api/state`'s answer for `.0`, serialised once for every poller.
    pub state_answer: Option<(u64, Arc<Vec<u8>>)>,
    /// The robot of the reach views (none: no reach views).
    pub robot: Option<String>,
    /// The layout's reach tab, and how many times it changed.
    pub extra_tab: Option<ExtraTabFn>,
    pub extra_tab_version: u64,
    /// The selection the layout was last sent for.
    pub layout_selection: Option<(crate::fit::Dims, crate::viz::entities::ViewSelection)>,
}

impl Shared {
    /// A refit or its validation of the current selection is still to come.
    pub fn busy(&self) -> bool {
        self.request.is_some()
            && (self.refit_generation < self.generation
                || (self.refit_error.is_none() && self.validation_generation < self.generation))
    }
}

impl Catalogue for AnyStudy {
    fn recordings(&self, subject: &str) -> Option<Vec<String>> {
        match self {
            AnyStudy::Planar(s) => s.subject(subject).map(|s| s.recording_list()),
            AnyStudy::Spatial(s) => s.subject(subject).map(|s| s.recording_list()),
        }
    }

    fn subjects(&self) -> Vec<String> {
        match self {
            AnyStudy::Planar(s) => s.subjects.iter().map(|s| s.id.clone()).collect(),
            AnyStudy::Spatial(s) => s.subjects.iter().map(|s| s.id.clone()).collect(),
        }
    }

    fn test_forbidden(&self, subject: &str, test: crate::eval::Test) -> Option<String> {
        fn forbidden<P>(
            study: &crate::study::Study<P>,
            subject: &str,
            test: crate::eval::Test,
        ) -> Option<String> {
            let s = study.subjects.iter().position(|x| x.id == subject)?;
            crate::eval::design_forbids(study, test, s)
        }
        match self {
            AnyStudy::Planar(s) => forbidden(s, subject, test),
            AnyStudy::Spatial(s) => forbidden(s, subject, test),
        }
    }
}

/// The workbench the server serves: the shared state, the worker's sending
/// half; a thread takes the worker's outcomes and logs them to `rec`.
pub struct WebWorkbench {
    shared: Arc<(Mutex<Shared>, Condvar)>,
    jobs: JobSender,
    rec: RecordingStream,
}

/// How long a selection post waits for its refit before answering busy.
const REFIT_WAIT: Duration = Duration::from_secs(30);

impl WebWorkbench {
    /// Starts the worker on `study` (loaded already) with `request` as the
    /// first selection, and the thread that logs its results to `rec`.
    pub fn start(
        source: StudySource,
        study: AnyStudy,
        request: RefitRequest,
        rec: RecordingStream,
    ) -> std::io::Result<Self> {
        let shared = Arc::new((Mutex::new(Shared::default()), Condvar::new()));
        let (jobs, outcomes) = Worker::spawn(|| {})?.split();
        {
            let mut s = lock(&shared.0);
            s.study = Some(study.clone());
            s.request = Some(request.clone());
            s.generation = 1;
            s.posted_at = Some(Instant::now());
        }
        jobs.send(Job::Adopt(source, study));
        jobs.send(Job::Refit {
            generation: 1,
            request,
        });
        let logged = shared.clone();
        let log_rec = rec.clone();
        std::thread::Builder::new()
            .name("warpbench-web-log".to_owned())
            .spawn(move || log_outcomes(&outcomes, &logged, &log_rec))?;
        Ok(Self { shared, jobs, rec })
    }

    /// The reach views of the built-in PR2 (`None`) or `chain` for the
    /// current study, replacing any before: the table, each subject's
    /// targets out of reach, the arm from its meshes, the layout's Reach
    /// tab. Gives the robot's name, or why not (nothing changes then).
    pub fn set_robot(&self, chain: Option<crate::robot::urdf::Chain>) -> Result<String, String> {
        use crate::viz::rerun_reach::{log_reach_robot, reach_tab};
        let (study, segment_s, subjects) = {
            let s = self.lock();
            let (Some(study), Some(request)) = (s.study.clone(), &s.request) else {
                return Err("the study is still loading".to_owned());
            };
            let subjects = Catalogue::subjects(&study);
            (study, request.segment_s, subjects)
        };
        let segment_samples = crate::fit::segment_samples(segment_s).map_err(|e| e.to_string())?;
        let chain = chain.map(Arc::new);
        let rec = &self.rec;
        let logged = (|| -> Result<String, String> {
            let clear = |rec: &RecordingStream| -> Result<(), crate::viz::rerun::LogError> {
                rec.log_static(
                    crate::viz::rerun_robot::MODEL_PATH,
                    &rerun::Clear::recursive(),
                )?;
                for subject in &subjects {
                    rec.log_static(
                        format!(
                            "{}/{subject}/{}",
                            crate::viz::entities::SUBJECTS_PATH,
                            crate::viz::rerun_reach::REACH
                        ),
                        &rerun::Clear::recursive(),
                    )?;
                }
                Ok(())
            };
            let name = match &study {
                AnyStudy::Planar(study) => {
                    reach_logged::<crate::fit::Planar>(rec, study, segment_samples, &chain, clear)
                }
                AnyStudy::Spatial(study) => {
                    reach_logged::<crate::fit::Spatial>(rec, study, segment_samples, &chain, clear)
                }
            }?;
            if let Some(chain) = &chain {
                log_reach_robot(rec, chain).map_err(|e| e.to_string())?;
            }
            Ok(name)
        })()?;
        let tab: ExtraTabFn = {
            let (name, chain) = (logged.clone(), chain.clone());
            Arc::new(move || reach_tab(&name, chain.as_deref()))
        };
        let mut s = self.lock();
        s.robot = Some(logged.clone());
        s.extra_tab = Some(tab.clone());
        s.extra_tab_version += 1;
        s.version += 1;
        if let Some((dims, selection)) = s.layout_selection.clone() {
            drop(s);
            let layout = crate::viz::blueprint::blueprint_with(&selection, dims, Some(tab()));
            let _ = layout.send(rec, rerun::blueprint::BlueprintActivation::default());
            let _ = rec.flush_blocking();
        }
        Ok(logged)
    }

    /// The state under the lock.
    pub fn lock(&self) -> MutexGuard<'_, Shared> {
        lock(&self.shared.0)
    }

    /// Applies a posted selection: checked against the study (nothing
    /// changes on an error), then refitted; waits for the refit (or a newer
    /// one; the stream is logged right after) and returns with the state locked.
    pub fn post(
        &self,
        patch: &SelectionPatch,
        client: Option<String>,
    ) -> Result<MutexGuard<'_, Shared>, SelectionError> {
        let mut s = self.lock();
        let (Some(study), Some(current)) = (&s.study, &s.request) else {
            return Ok(s);
        };
        let next = patch.apply(current, study)?;
        if &next == current {
            return Ok(s);
        }
        s.generation += 1;
        let generation = s.generation;
        s.request = Some(next.clone());
        s.changed_by = client;
        s.posted_at = Some(Instant::now());
        s.version += 1;
        self.jobs.send(Job::Refit {
            generation,
            request: next,
        });
        let (s, _) = self
            .shared
            .1
            .wait_timeout_while(s, REFIT_WAIT, |s| s.refit_generation < generation)
            .unwrap_or_else(PoisonError::into_inner);
        Ok(s)
    }

    /// Waits until nothing is pending (or `timeout`); true when settled.
    pub fn wait_idle(&self, timeout: Duration) -> bool {
        let (s, result) = self
            .shared
            .1
            .wait_timeout_while(self.lock(), timeout, |s| s.busy())
            .unwrap_or_else(PoisonError::into_inner);
        drop(s);
        !result.timed_out()
    }
}

/// `study`'s reach on the built-in PR2 or `chain`, logged after `clear`:
/// the robot's name.
fn reach_logged<S: crate::viz::views::ViewSpace>(
    rec: &RecordingStream,
    study: &crate::study::Study<S::Point>,
    segment_samples: usize,
    chain: &Option<Arc<crate::robot::urdf::Chain>>,
    clear: impl Fn(&RecordingStream) -> Result<(), crate::viz::rerun::LogError>,
) -> Result<String, String>
where
    crate::robot::reach_check::BuiltinPr2: crate::robot::reach_check::ReachCheck<S::Point>,
    crate::robot::urdf::Chain: crate::robot::reach_check::ReachCheck<S::Point>,
{
    let (table, outside) = crate::reach::study_reach::study_reach::<S>(
        study,
        segment_samples,
        false,
        chain.as_deref(),
    )
    .map_err(|e| e.to_string())?;
    clear(rec).map_err(|e| e.to_string())?;
    crate::viz::rerun_reach::log_reach(rec, &table, &outside).map_err(|e| e.to_string())?;
    Ok(table.robot)
}

fn lock(mutex: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The worker's outcomes into the shared state and the stream: a refit of
/// the current selection is logged (then its generation marked logged), a
/// validation's table too; stale results are dropped.
fn log_outcomes(
    outcomes: &std::sync::mpsc::Receiver<Outcome>,
    shared: &(Mutex<Shared>, Condvar),
    rec: &RecordingStream,
) {
    let mut views: Option<AnyLoggedViews> = None;
    let mut layout = None;
    let mut study_logged = false;
    while let Ok(outcome) = outcomes.recv() {
        match outcome {
            // The page has no Uncertainty toggle: its requests never ask for a bootstrap.
            Outcome::Loaded { .. } | Outcome::LoadFailed { .. } | Outcome::Uncertainty { .. } => {}
            Outcome::Refit { generation, result } => {
                if generation < lock(&shared.0).generation {
                    continue;
                }
                // The numbers first (a waiting post answers), then the stream.
                {
                    let mut s = lock(&shared.0);
                    s.refit_generation = s.refit_generation.max(generation);
                    match &result {
                        Ok(refit) => {
                            s.refit = Some(refit.clone());
                            s.refit_error = None;
                        }
                        Err(error) => s.refit_error = Some(error.to_string()),
                    }
                    s.version += 1;
                    shared.1.notify_all();
                }
                let mut error = None;
                if let Ok(refit) = &result {
                    let logged = match views.take() {
                        Some(v) => Ok(v),
                        None => AnyLoggedViews::keyed(refit),
                    }
                    .and_then(|mut v| {
                        let out = v.log(rec, refit, !study_logged, FrontTab::TableI);
                        views = Some(v);
                        out
                    });
                    match logged {
                        Ok((_, selection)) => {
                            study_logged = true;
                            let (extra_tab, tab_version) = {
                                let mut s = lock(&shared.0);
                                s.layout_selection = Some(selection.clone());
                                (s.extra_tab.clone(), s.extra_tab_version)
                            };
                            let wanted = (selection, tab_version);
                            if layout.as_ref() != Some(&wanted) {
                                let views = crate::viz::blueprint::blueprint_with(
                                    &wanted.0.1,
                                    wanted.0.0,
                                    extra_tab.map(|f| f()),
                                );
                                let _ = views
                                    .send(rec, rerun::blueprint::BlueprintActivation::default());
                                layout = Some(wanted);
                            }
                            let _ = rec.flush_blocking();
                        }
                        Err(e) => error = Some(format!("logging to the stream: {e}")),
                    }
                }
                let mut s = lock(&shared.0);
                s.logged_generation = s.logged_generation.max(generation);
                s.logged_after = s.posted_at.map(|t| t.elapsed());
                if error.is_some() {
                    s.refit_error = error;
                }
                s.version += 1;
                shared.1.notify_all();
            }
            Outcome::StudyWarps { generation, result } => {
                if generation < lock(&shared.0).generation {
                    continue;
                }
                let logged = match (&result, views.as_mut()) {
                    (Ok(warps), Some(views)) => {
                        let logged = views.log_study_warps(rec, warps);
                        // Flushed as a refit is: the page's viewer shows them next.
                        let _ = rec.flush_blocking();
                        logged
                    }
                    _ => Ok(()),
                };
                if let Err(e) = logged {
                    let mut s = lock(&shared.0);
                    s.refit_error = Some(format!("logging to the stream: {e}"));
                    s.version += 1;
                    shared.1.notify_all();
                }
            }
            Outcome::Validation { generation, result } => {
                if generation < lock(&shared.0).generation {
                    continue;
                }
                let table = match &result {
                    Ok(validation) => crate::viz::rerun::log_errors_table(rec, Ok(validation)),
                    Err(error) => crate::viz::rerun::log_errors_table(rec, Err(&error.to_string())),
                };
                let mut s = lock(&shared.0);
                s.validation_generation = s.validation_generation.max(generation);
                match result {
                    Ok(validation) => {
                        s.validation = Some(validation);
                        s.validation_error = table.err().map(|e| e.to_string());
                    }
                    Err(error) => {
                        s.validation = None;
                        s.validation_error = Some(error.to_string());
                    }
                }
                s.version += 1;
                shared.1.notify_all();
            }
        }
    }
}
