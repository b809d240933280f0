//! The workbench's state without the window: the panel, the worker, the
//! current study, refit and validation, the jobs in flight and the messages.
//! [`super::app::WorkbenchApp`] wraps it with the Rerun viewer (and logs
//! what [`Workbench::take_to_log`] hands over); tests drive it directly.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use crate::eval::Validation;
use crate::gui::import_form::{self, ImportAction, ImportUpdate};
use crate::gui::panel::{ControlPanel, PanelAction, PanelView};
use crate::gui::settings::{PanelTab, Settings, StudySource};
use crate::gui::teleop_tab::{TeleopTab, TeleopView};
use crate::live::dims::{AnyRefit, AnyStudy, AnyStudyWarps, AnyUncertainty};
use crate::live::refit::RefitError;
use crate::live::worker::{Job, Outcome, Worker};
use crate::viz::figures::{self, FigureName, Format};

/// What the panel tells the user, one slot per cause; each stays until its
/// cause changes (a new load, refit, validation or action).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Messages {
    /// The study could not be opened.
    pub load_error: Option<String>,
    /// The study opened, but some files were skipped: which and why.
    pub load_report: Option<String>,
    /// The current selection could not be refitted.
    pub refit_error: Option<RefitError>,
    /// Why the validation (Fig. 4, the ANOVA) cannot run on this study.
    pub validation_error: Option<RefitError>,
    /// The fixed trims left recordings too short: offer trims that fit them.
    pub offer_fitting_trims: bool,
    /// A save, export, import or viewer log failed.
    pub action_error: Option<String>,
    /// The last confirmation (file saved, exported).
    pub notice: Option<String>,
}

impl Messages {
    /// Any problem at all (the screenshot stops waiting for a refit).
    pub fn has_error(&self) -> bool {
        self.load_error.is_some()
            || self.refit_error.is_some()
            || self.validation_error.is_some()
            || self.action_error.is_some()
    }
}

/// What arrived from the worker and is not in the viewer yet: the newest of each.
#[derive(Clone, Debug, Default)]
pub struct ToLog {
    /// Stage 1: the recording's fits and the subject's warps.
    pub refit: Option<AnyRefit>,
    /// Stage 2: every subject's warp under the selected model.
    pub warps: Option<AnyStudyWarps>,
    /// Stage 3: the validation (the errors table).
    pub validation: Option<Arc<Validation>>,
    /// With the Uncertainty toggle: subjects' bootstraps (their node ellipses), in order.
    pub uncertainty: Vec<AnyUncertainty>,
}

/// Skipped files named in the load report; the rest are counted.
pub const SKIPPED_SHOWN: usize = 12;

/// The panel, its worker and what they produced.
pub struct Workbench {
    pub panel: ControlPanel,
    worker: Worker,
    pub study: Option<AnyStudy>,
    pub loading: bool,
    generation: u64,
    /// The generation whose validation (or its failure) arrived last.
    validated_generation: u64,
    pub refit_in_flight: bool,
    pub refit: Option<AnyRefit>,
    pub validation: Option<Arc<Validation>>,
    /// The selected subject's bootstrap (with the Uncertainty toggle on).
    pub uncertainty: Option<AnyUncertainty>,
    pub messages: Messages,
    /// A new study arrived (the viewer's static entities must be re-logged).
    pub study_changed: bool,
    /// Results not yet logged to the viewer.
    to_log: ToLog,
    /// Saves and exports running on their own threads: each sends its
    /// confirmation or error once.
    background: Vec<Receiver<Result<String, JobError>>>,
    /// Reads and imports of the "Import…" form, each answering once.
    imports: Vec<Receiver<ImportUpdate>>,
    /// The "Teleoperate" tab and its loop.
    pub teleop: TeleopTab,
}

impl Workbench {
    /// Starts the worker and the load of `settings.source`; `wake` is
    /// called whenever a result arrives (a repaint request).
    pub fn new(
        settings: Settings,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> std::io::Result<Self> {
        Self::with_cache(settings, None, wake)
    }

    /// [`Workbench::new`], folders opened through the pre-processed `cache`.
    pub fn with_cache(
        settings: Settings,
        cache: Option<crate::io::prep_cache::PrepCache>,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> std::io::Result<Self> {
        let wake = Arc::new(wake);
        let teleop_wake = wake.clone();
        let worker = Worker::spawn_with_cache(cache, move || wake())?;
        worker.send(Job::Load(
            settings.source.clone(),
            settings.dims,
            settings.prep_options(),
        ));
        Ok(Self {
            panel: ControlPanel::new(settings),
            worker,
            study: None,
            loading: true,
            generation: 0,
            validated_generation: 0,
            refit_in_flight: false,
            refit: None,
            validation: None,
            uncertainty: None,
            messages: Messages::default(),
            study_changed: false,
            to_log: ToLog::default(),
            background: Vec::new(),
            imports: Vec::new(),
            teleop: TeleopTab::new(move || teleop_wake())?,
        })
    }

    /// Nothing in flight: no load, refit, save, export or import.
    pub fn is_idle(&self) -> bool {
        !self.loading
            && !self.refit_in_flight
            && self.background.is_empty()
            && self.imports.is_empty()
    }

    /// Polls until idle and the current request's validation (or the
    /// reason it cannot run) has arrived, or `timeout`; true when settled.
    pub fn wait_idle(&mut self, timeout: Duration) -> bool {
        let start = Instant::now();
        loop {
            self.poll();
            let validated = self.refit.is_none()
                || self.messages.refit_error.is_some()
                || self.validated_generation == self.generation;
            if self.is_idle() && validated {
                return true;
            }
            if start.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Draws the panel (the tab chosen) and runs what the user asked for.
    pub fn panel_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            for tab in PanelTab::ALL {
                ui.selectable_value(&mut self.panel.settings.tab, tab, tab.label())
                    .on_hover_text(tab.description());
            }
        });
        ui.separator();
        let (loading, refitting) = (self.loading, self.refit_in_flight);
        let validation_updating = self.validation_updating();
        let validation = self.validation.as_deref();
        let messages = Some(&self.messages);
        let refit = self.refit.as_ref();
        let teleoperate = self.panel.settings.tab == PanelTab::Teleoperate;
        // The panel in the loaded study's dimension (2-D before any study).
        let actions = match &self.study {
            Some(AnyStudy::Spatial(study)) => {
                let view = PanelView {
                    study: Some(study),
                    refit: refit.and_then(AnyRefit::spatial).map(|r| &**r),
                    validation,
                    validation_updating,
                    loading,
                    refitting,
                    messages,
                    uncertainty: self.uncertainty.as_ref(),
                };
                if teleoperate {
                    teleop_ui(ui, &mut self.panel, &mut self.teleop, &view, None)
                } else {
                    self.panel.ui(ui, &view)
                }
            }
            study => {
                let view = PanelView {
                    study: study.as_ref().and_then(AnyStudy::planar).map(|s| &**s),
                    refit: refit.and_then(AnyRefit::planar).map(|r| &**r),
                    validation,
                    validation_updating,
                    loading,
                    refitting,
                    messages,
                    uncertainty: self.uncertainty.as_ref(),
                };
                if teleoperate {
                    let planar = view.refit;
                    teleop_ui(ui, &mut self.panel, &mut self.teleop, &view, planar)
                } else {
                    self.panel.ui(ui, &view)
                }
            }
        };
        self.handle(actions);
    }

    /// What arrived since the last call, for the viewer.
    pub fn take_to_log(&mut self) -> ToLog {
        std::mem::take(&mut self.to_log)
    }

    /// Everything arrived is logged.
    pub fn all_logged(&self) -> bool {
        self.to_log.refit.is_none()
            && self.to_log.warps.is_none()
            && self.to_log.validation.is_none()
            && self.to_log.uncertainty.is_empty()
    }

    /// The validation shown is an earlier selection's: the current one's is
    /// on its way (the panel marks the study-wide numbers as updating).
    pub fn validation_updating(&self) -> bool {
        self.validation.is_some()
            && self.messages.refit_error.is_none()
            && self.validated_generation != self.generation
    }

    fn request_refit(&mut self) {
        if self.study.is_none() {
            return;
        }
        self.generation += 1;
        self.refit_in_flight = true;
        // An earlier selection's warps are not this one's.
        self.to_log.warps = None;
        let request = self.panel.request();
        // Nor its bootstrap, unless only the model, split, recording or centring moved.
        let same_bootstrap = |u: &AnyUncertainty| {
            let r = u.request();
            request.uncertainty
                && r.subject == request.subject
                && r.trim_key() == request.trim_key()
                && r.segment_s.to_bits() == request.segment_s.to_bits()
        };
        if !self.uncertainty.as_ref().is_some_and(same_bootstrap) {
            self.uncertainty = None;
        }
        self.worker.send(Job::Refit {
            generation: self.generation,
            request,
        });
    }

    /// Takes what the worker and the jobs finished.
    pub fn poll(&mut self) {
        while let Ok(outcome) = self.worker.outcomes.try_recv() {
            self.apply(outcome);
        }
        let finished = finished_jobs(&mut self.background, || Err(JobError::Stopped));
        for result in finished {
            match result {
                Ok(notice) => {
                    self.messages.notice = Some(notice);
                    self.messages.action_error = None;
                }
                Err(error) => self.messages.action_error = Some(error.to_string()),
            }
        }
        let updates = finished_jobs(&mut self.imports, || {
            ImportUpdate::Imported(Err(import_form::ImportFormError::Stopped))
        });
        for update in updates {
            // A written session: its folder is reloaded so it shows up.
            if let Some(reload) = self.panel.apply_import(update) {
                self.messages.notice = Some("imported; reloading the study".to_owned());
                self.handle(vec![reload]);
            }
        }
    }

    fn apply(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Loaded {
                source,
                study,
                skipped,
                too_short_for_trims,
            } => {
                self.loading = false;
                self.messages.load_error = None;
                self.messages.offer_fitting_trims = too_short_for_trims > 0;
                self.messages.load_report = (!skipped.is_empty()).then(|| {
                    // The first few, so a folder of thousands stays readable.
                    let shown = skipped.len().min(SKIPPED_SHOWN);
                    let more = match skipped.len() - shown {
                        0 => String::new(),
                        n => format!("\n… and {n} more"),
                    };
                    format!(
                        "opened {}, skipping {} bad file(s):\n{}{more}",
                        source.label(),
                        skipped.len(),
                        skipped[..shown].join("\n")
                    )
                });
                self.messages.refit_error = None;
                self.messages.validation_error = None;
                if let StudySource::Folder(dir) = &source {
                    self.panel.settings.remember_folder(dir.clone());
                }
                self.panel.settings.source = source;
                match &study {
                    AnyStudy::Planar(s) => self.panel.select_valid(s),
                    AnyStudy::Spatial(s) => self.panel.select_valid(s),
                }
                self.panel.settings.dims = study.dims();
                self.study = Some(study);
                self.study_changed = true;
                self.refit = None;
                self.validation = None;
                self.request_refit();
            }
            Outcome::LoadFailed { source, error } => {
                self.loading = false;
                self.messages.offer_fitting_trims = error.too_short_for_trims();
                let kept = if self.study.is_some() {
                    "; the current study stays open"
                } else {
                    ""
                };
                self.messages.load_error =
                    Some(format!("could not open {}: {error}{kept}", source.label()));
            }
            Outcome::Refit { generation, result } if generation == self.generation => {
                self.refit_in_flight = false;
                match result {
                    Ok(refit) => {
                        self.messages.refit_error = None;
                        self.to_log.refit = Some(refit.clone());
                        self.refit = Some(refit);
                    }
                    Err(message) => self.messages.refit_error = Some(message),
                }
            }
            Outcome::Validation { generation, result } if generation == self.generation => {
                self.validated_generation = generation;
                match result {
                    Ok(validation) => {
                        self.messages.validation_error = None;
                        self.to_log.validation = Some(validation.clone());
                        self.validation = Some(validation);
                    }
                    Err(message) => {
                        self.validation = None;
                        self.messages.validation_error = Some(message);
                    }
                }
            }
            Outcome::StudyWarps { generation, result } if generation == self.generation => {
                match result {
                    Ok(warps) => self.to_log.warps = Some(warps),
                    // The validation fails on the same statistics and says why.
                    Err(error) => self.messages.validation_error = Some(error),
                }
            }
            Outcome::Uncertainty { generation, result } if generation == self.generation => {
                match result {
                    Ok(u) => {
                        if u.request().subject == self.panel.settings.subject {
                            self.uncertainty = Some(u.clone());
                        }
                        self.to_log.uncertainty.push(u);
                    }
                    Err(error) => self.messages.refit_error = Some(error),
                }
            }
            // A stale refit, warps, bootstrap or validation: a newer request supersedes it.
            Outcome::Refit { .. }
            | Outcome::StudyWarps { .. }
            | Outcome::Validation { .. }
            | Outcome::Uncertainty { .. } => {}
        }
    }

    /// Runs the panel's requests.
    pub fn handle(&mut self, actions: Vec<PanelAction>) {
        for action in actions {
            match action {
                PanelAction::Load(source) => {
                    self.loading = true;
                    let settings = &self.panel.settings;
                    self.worker
                        .send(Job::Load(source, settings.dims, settings.prep_options()));
                }
                PanelAction::Refit => self.request_refit(),
                PanelAction::SaveRrd(path) => self.save_rrd(path),
                PanelAction::ExportFigure {
                    figure,
                    format,
                    folder,
                } => self.export_figure(figure, format, folder),
                PanelAction::Import(action) => self.import(action),
            }
        }
    }

    /// "Save session as .rrd": what `warpbench log` (`--dims 3` for a 3-D
    /// study) writes, on a thread.
    pub fn save_rrd(&mut self, path: PathBuf) {
        let Some(refit) = &self.refit else {
            self.messages.action_error =
                Some("nothing to save yet: the study is still loading".to_owned());
            return;
        };
        let refit = refit.clone();
        self.messages.notice = Some(format!("saving {} …", path.display()));
        self.in_background(move || {
            let bytes = crate::live::views::study_rrd_of(&refit)?;
            crate::io::atomic::write_atomic(&path, &bytes).map_err(|source| JobError::Write {
                path: path.clone(),
                source,
            })?;
            Ok(format!(
                "saved {} ({:.1} MB)",
                path.display(),
                bytes.len() as f64 / 1e6
            ))
        });
    }

    /// "Export figure…": `figure` of the current study, selection, segment
    /// length and trim (the refit's), drawn and written on a thread.
    pub fn export_figure(&mut self, figure: FigureName, format: Format, folder: PathBuf) {
        let Some(refit) = self.refit.clone() else {
            self.messages.action_error =
                Some("nothing to export yet: the study is still loading".to_owned());
            return;
        };
        let spatial = matches!(refit, AnyRefit::Spatial(_));
        if spatial && !FigureName::ALL_3D.contains(&figure) {
            self.messages.action_error = Some(format!(
                "{}: {}; switch Dimensions to 2-D for it",
                figure.label(),
                figures::FigureError::NotIn3d(figure)
            ));
            return;
        }
        self.messages.notice = Some(format!(
            "exporting {}{} …",
            figure.label(),
            if spatial { " (3-D)" } else { "" }
        ));
        self.in_background(move || {
            let (stem, drawn) = crate::live::figure_export::draw_for_refit(&refit, figure)
                .map_err(|e| JobError::Figure {
                    figure,
                    error: e.into(),
                })?;
            exported(figure, figures::write_into(&folder, &stem, &drawn, format))
        });
    }

    /// The "Import…" form's reads and imports, on a thread each.
    fn import(&mut self, action: ImportAction) {
        match spawn_job("warpbench-import", move || import_form::run(&action)) {
            Ok(rx) => self.imports.push(rx),
            Err(e) => self.panel.import.apply(ImportUpdate::Imported(Err(
                import_form::ImportFormError::Thread(e),
            ))),
        }
    }

    /// Runs `job` on its own thread; its result becomes the notice or the error.
    fn in_background(&mut self, job: impl FnOnce() -> Result<String, JobError> + Send + 'static) {
        match spawn_job("warpbench-background", job) {
            Ok(rx) => self.background.push(rx),
            Err(e) => self.messages.action_error = Some(format!("cannot start a thread: {e}")),
        }
    }
}

/// The panel's confirmation of an export (the absolute path and the size), or its error.
/// The "Teleoperate" tab: the study, the messages, the choosers of the
/// mapping, the pad.
fn teleop_ui<S: crate::eval::EvalSpace>(
    ui: &mut egui::Ui,
    panel: &mut ControlPanel,
    teleop: &mut TeleopTab,
    view: &PanelView<'_, S>,
    planar: Option<&crate::live::refit::Refit>,
) -> Vec<PanelAction> {
    let mut actions = Vec::new();
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.label(panel.settings.source.label());
                if view.loading {
                    ui.add(egui::Spinner::new());
                }
            });
            if let Some(messages) = view.messages {
                panel.messages_ui(ui, messages, &mut actions);
            }
            if panel.teleop_selection_ui(ui, view) {
                actions.push(PanelAction::Refit);
            }
            ui.separator();
            teleop.chooser_ui(ui, &mut panel.settings);
            teleop.ui(
                ui,
                &TeleopView {
                    refit: planar,
                    model: panel.settings.model,
                    spatial: panel.settings.dims == crate::fit::Dims::Spatial,
                    tasks_dir: match &panel.settings.source {
                        crate::live::source::StudySource::Folder(dir) => {
                            Some(dir.join(crate::io::study_folder::TASKS_FOLDER))
                        }
                        crate::live::source::StudySource::Demo => None,
                    },
                },
            );
        });
    actions
}

fn exported(
    figure: FigureName,
    result: Result<(PathBuf, usize), figures::ExportError>,
) -> Result<String, JobError> {
    let (path, bytes) = result.map_err(|error| JobError::Figure { figure, error })?;
    let path = std::fs::canonicalize(&path).unwrap_or(path);
    Ok(format!(
        "exported {} to {} ({:.0} kB)",
        figure.label(),
        path.display(),
        bytes as f64 / 1e3
    ))
}

/// Why a save or an export the window ran on a thread failed.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    #[error(transparent)]
    Log(#[from] crate::viz::rerun::LogError),
    #[error("{}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {error}", figure.label())]
    Figure {
        figure: FigureName,
        error: figures::ExportError,
    },
    #[error("a background job stopped without a result")]
    Stopped,
}

/// Runs `job` on a thread of its own; its one result arrives on the receiver.
fn spawn_job<T: Send + 'static>(
    name: &str,
    job: impl FnOnce() -> T + Send + 'static,
) -> std::io::Result<Receiver<T>> {
    let (tx, rx) = channel();
    std::thread::Builder::new()
        .name(name.to_owned())
        .spawn(move || {
            let _ = tx.send(job());
        })?;
    Ok(rx)
}

/// The results of the jobs that finished (each answers once and is then
/// dropped); a job that ended without answering gives `lost()`.
fn finished_jobs<T>(jobs: &mut Vec<Receiver<T>>, lost: impl Fn() -> T) -> Vec<T> {
    let mut done = Vec::new();
    jobs.retain(|job| match job.try_recv() {
        Ok(result) => {
            done.push(result);
            false
        }
        Err(std::sync::mpsc::TryRecvError::Empty) => true,
        Err(std::sync::mpsc::TryRecvError::Disconnected) => {
            done.push(lost());
            false
        }
    });
    done
}
