//! The workbench window: the control panel on the left, the Rerun viewer
//! (in-process) filling the rest. Refits run on the worker; their results
//! are logged here, on the UI thread, into the viewer's channel.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use re_viewer::external::re_viewer_context::{SystemCommand, SystemCommandSender as _};
use rerun::RecordingStream;

use crate::eval::Validation;
use crate::fit::grid::{Grid, GridSpec};
use crate::gui::import_form::{self, ImportAction, ImportUpdate};
use crate::gui::panel::{ControlPanel, PanelAction, PanelView};
use crate::gui::refit::Refit;
use crate::gui::settings::{Settings, StudySource};
use crate::gui::worker::{Job, Outcome, Worker};
use crate::study::Study;
use crate::viz::blueprint::{FrontTab, ViewSelection, blueprint};
use crate::viz::figures::{self, FigureName, FigureOptions, Format};
use crate::viz::rerun::{self as rr, LogOptions};

/// eframe storage key of the panel settings.
pub const SETTINGS_KEY: &str = "warpbench_settings";
/// Pairs per logged sample in the window: 60 Hz paths, cursors and error series.
pub const GUI_STEP: usize = 2;

/// `--screenshot-to`: wait for the study and the first refit, then let the
/// viewer draw for a moment, take the shot, save it, close.
struct ScreenshotPlan {
    path: PathBuf,
    ready_at: Option<Instant>,
    requested: bool,
    /// When `gui::run` started; the plan reports the first frame and the
    /// first drawn refit relative to it (start-up time, on stderr).
    started: Instant,
    first_frame_reported: bool,
}

/// The app.
pub struct WorkbenchApp {
    viewer: re_viewer::App,
    rec: RecordingStream,
    panel: ControlPanel,
    worker: Worker,
    grid: Grid,
    study: Option<Arc<Study>>,
    loading: bool,
    generation: u64,
    refit_in_flight: bool,
    refit: Option<Arc<Refit>>,
    validation: Option<Arc<Validation>>,
    /// Logged after the viewer's next `logic` (so an entity drop runs first).
    to_log: Option<Arc<Refit>>,
    validation_to_log: Option<Arc<Validation>>,
    /// The recording whose time series are in the viewer now.
    logged_recording: Option<String>,
    logged_selection: Option<ViewSelection>,
    /// The axis flip and the subjects' unwarped grids are in the viewer (static, once per study).
    statics_logged: bool,
    error: Option<String>,
    notice: Option<String>,
    /// Saves and exports running on their own threads: each sends its
    /// confirmation or error once.
    background: Vec<Receiver<Result<String, String>>>,
    /// Reads and imports of the "Import…" form, each answering once.
    imports: Vec<Receiver<ImportUpdate>>,
    screenshot: Option<ScreenshotPlan>,
    /// Set when `--screenshot-to` failed; `gui::run` then returns the error.
    screenshot_error: Arc<std::sync::Mutex<Option<String>>>,
    persist: bool,
    /// The right-hand tab in front.
    front: FrontTab,
}

/// How the app runs besides its settings.
pub struct AppOptions {
    /// `--screenshot-to`: take the shot and close.
    pub screenshot_to: Option<PathBuf>,
    /// Read and write eframe storage (off for screenshots).
    pub persist: bool,
    /// Where a failed screenshot leaves its error for `gui::run`.
    pub screenshot_error: Arc<std::sync::Mutex<Option<String>>>,
    /// When `gui::run` started.
    pub started: Instant,
    /// The right-hand tab in front.
    pub front: FrontTab,
}

impl WorkbenchApp {
    pub fn new(
        ctx: &egui::Context,
        viewer: re_viewer::App,
        rec: RecordingStream,
        settings: Settings,
        options: AppOptions,
    ) -> std::io::Result<Self> {
        let AppOptions {
            screenshot_to,
            persist,
            screenshot_error,
            started,
            front,
        } = options;
        let wake_ctx = ctx.clone();
        let worker = Worker::spawn(move || wake_ctx.request_repaint())?;
        let source = settings.source.clone();
        worker.send(Job::Load(source));
        Ok(Self {
            viewer,
            rec,
            panel: ControlPanel::new(settings),
            worker,
            grid: Grid::regular(&GridSpec::default()).map_err(std::io::Error::other)?,
            study: None,
            loading: true,
            generation: 0,
            refit_in_flight: false,
            refit: None,
            validation: None,
            to_log: None,
            validation_to_log: None,
            logged_recording: None,
            logged_selection: None,
            statics_logged: false,
            error: None,
            notice: None,
            background: Vec::new(),
            imports: Vec::new(),
            screenshot: screenshot_to.map(|path| ScreenshotPlan {
                path,
                ready_at: None,
                requested: false,
                started,
                first_frame_reported: false,
            }),
            screenshot_error,
            persist,
            front,
        })
    }

    fn request_refit(&mut self) {
        if self.study.is_none() {
            return;
        }
        self.generation += 1;
        self.refit_in_flight = true;
        self.worker.send(Job::Refit {
            generation: self.generation,
            request: self.panel.request(),
        });
    }

    fn poll_worker(&mut self) {
        while let Ok(outcome) = self.worker.outcomes.try_recv() {
            match outcome {
                Outcome::Loaded {
                    source,
                    study,
                    skipped,
                } => {
                    self.loading = false;
                    self.error = (!skipped.is_empty()).then(|| {
                        format!(
                            "skipped {} bad recording(s):\n{}",
                            skipped.len(),
                            skipped.join("\n")
                        )
                    });
                    if let StudySource::Folder(dir) = &source {
                        self.panel.settings.remember_folder(dir.clone());
                    }
                    self.panel.settings.source = source;
                    self.panel.select_valid(&study);
                    self.study = Some(study);
                    self.statics_logged = false;
                    self.validation = None;
                    self.request_refit();
                }
                Outcome::LoadFailed { source, message } => {
                    self.loading = false;
                    let kept = if self.study.is_some() {
                        "; the current study stays open"
                    } else {
                        ""
                    };
                    self.error = Some(format!(
                        "could not open {}: {message}{kept}",
                        source.label()
                    ));
                }
                Outcome::Refit { generation, result } if generation == self.generation => {
                    self.refit_in_flight = false;
                    match result {
                        Ok(refit) => {
                            self.to_log = Some(refit.clone());
                            self.refit = Some(refit);
                        }
                        Err(message) => self.error = Some(message),
                    }
                }
                Outcome::Validation { generation, result } if generation == self.generation => {
                    match result {
                        Ok(validation) => {
                            self.validation_to_log = Some(validation.clone());
                            self.validation = Some(validation);
                        }
                        Err(message) => self.error = Some(message),
                    }
                }
                // A stale refit or validation: a newer request supersedes it.
                Outcome::Refit { .. } | Outcome::Validation { .. } => {}
            }
        }
        let finished = finished_jobs(&mut self.background, || {
            Err("a background job stopped without a result".to_owned())
        });
        for result in finished {
            match result {
                Ok(notice) => self.notice = Some(notice),
                Err(message) => self.error = Some(message),
            }
        }
        let updates = finished_jobs(&mut self.imports, || {
            ImportUpdate::Imported(Err("the import stopped without a result".to_owned()))
        });
        for update in updates {
            // A written session: its folder is reloaded so it shows up.
            if let Some(reload) = self.panel.apply_import(update) {
                self.notice = Some("imported; reloading the study".to_owned());
                self.handle(vec![reload]);
            }
        }
    }

    /// Before the viewer ingests: drop the time series about to be re-logged.
    fn drop_stale_entities(&mut self) {
        if self.to_log.is_none() {
            return;
        }
        let Some(store_id) = self.rec.store_info().map(|info| info.store_id) else {
            return;
        };
        if let Some(path) = self.logged_recording.take() {
            self.viewer
                .command_sender
                .send_system(SystemCommand::DropEntity(store_id, path.into()));
        }
    }

    /// After the viewer ingested: log the new refit and validation.
    fn log_pending(&mut self) {
        if let Some(refit) = self.to_log.take()
            && let Err(e) = self.log_refit(&refit)
        {
            self.error = Some(format!("logging to the viewer: {e}"));
        }
        if let Some(validation) = self.validation_to_log.take()
            && let Err(e) = rr::log_errors_table(&self.rec, Ok(&validation))
        {
            self.error = Some(format!("logging to the viewer: {e}"));
        }
    }

    fn log_refit(&mut self, refit: &Refit) -> Result<(), rr::LogError> {
        if !self.statics_logged {
            rr::log_view_flip(&self.rec)?;
            for subject in &refit.study.subjects {
                rr::log_original_grid(&self.rec, &subject.id, &self.grid)?;
            }
            self.statics_logged = true;
        }
        let subject = refit.subject_id();
        let recording = &refit.study.subjects[refit.subject].recordings[refit.recording];
        rr::log_recording(
            &self.rec,
            subject,
            recording,
            &refit.recording_mappings,
            GUI_STEP,
            refit.request.centred,
        )?;
        self.logged_recording = Some(rr::recording_path(subject, &recording.name));
        rr::log_subject_warps(&self.rec, subject, &refit.subject_mappings, &self.grid)?;
        for (other, mapping) in refit.study.subjects.iter().zip(&refit.model_mappings) {
            if other.id != subject {
                rr::log_subject_warps(
                    &self.rec,
                    &other.id,
                    std::slice::from_ref(mapping),
                    &self.grid,
                )?;
            }
        }
        let selection = ViewSelection {
            subject: subject.to_owned(),
            recording: recording.name.clone(),
            model: refit.request.model,
            subjects: refit.study.subjects.iter().map(|s| s.id.clone()).collect(),
            front: self.front,
        };
        if self.logged_selection.as_ref() != Some(&selection) {
            blueprint(&selection)
                .send(&self.rec, rerun::blueprint::BlueprintActivation::default())?;
            self.logged_selection = Some(selection);
        }
        Ok(())
    }

    fn handle(&mut self, actions: Vec<PanelAction>) {
        for action in actions {
            match action {
                PanelAction::Load(source) => {
                    self.loading = true;
                    self.error = None;
                    self.worker.send(Job::Load(source));
                }
                PanelAction::Refit => {
                    self.error = None;
                    self.request_refit();
                }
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

    /// "Save session as .rrd": what `warpbench log` writes, on a thread.
    fn save_rrd(&mut self, path: PathBuf) {
        let Some(refit) = &self.refit else {
            self.error = Some("nothing to save yet: the study is still loading".to_owned());
            return;
        };
        let study = refit.study.clone();
        let options = LogOptions {
            segment_s: refit.request.segment_s,
            ..LogOptions::default()
        };
        self.notice = Some(format!("saving {} …", path.display()));
        self.in_background(move || {
            let (bytes, _) = rr::study_rrd(&study, &options, &indicatif::ProgressBar::hidden())
                .map_err(|e| e.to_string())?;
            crate::io::atomic::write_atomic(&path, &bytes)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            Ok(format!(
                "saved {} ({:.1} MB)",
                path.display(),
                bytes.len() as f64 / 1e6
            ))
        });
    }

    /// "Export figure…": `figure` of the current study, selection, segment
    /// length and trim (the refit's), drawn and written on a thread.
    fn export_figure(&mut self, figure: FigureName, format: Format, folder: PathBuf) {
        let Some(refit) = &self.refit else {
            self.error = Some("nothing to export yet: the study is still loading".to_owned());
            return;
        };
        let study = refit.study.clone();
        let request = &refit.request;
        let options = FigureOptions {
            subject: Some(request.subject.clone()),
            recording: Some(request.recording.clone()),
            model: None,
            segment_s: request.segment_s,
            width_in: None,
            centred: request.centred,
        };
        self.notice = Some(format!("exporting {} …", figure.label()));
        self.in_background(move || {
            let (path, bytes) = figures::export_to_folder(&study, options, figure, format, &folder)
                .map_err(|e| format!("{}: {e}", figure.label()))?;
            let path = std::fs::canonicalize(&path).unwrap_or(path);
            Ok(format!(
                "exported {} to {} ({:.0} kB)",
                figure.label(),
                path.display(),
                bytes as f64 / 1e3
            ))
        });
    }

    /// The "Import…" form's reads and imports, on a thread each.
    fn import(&mut self, action: ImportAction) {
        match spawn_job("warpbench-import", move || import_form::run(&action)) {
            Ok(rx) => self.imports.push(rx),
            Err(e) => self.panel.import.apply(ImportUpdate::Imported(Err(format!(
                "cannot start a thread: {e}"
            )))),
        }
    }

    /// Runs `job` on its own thread; its result becomes the notice or the error.
    fn in_background(&mut self, job: impl FnOnce() -> Result<String, String> + Send + 'static) {
        match spawn_job("warpbench-background", job) {
            Ok(rx) => self.background.push(rx),
            Err(e) => self.error = Some(format!("cannot start a thread: {e}")),
        }
    }

    /// The screenshot plan: request once everything is drawn, save, close.
    fn screenshot_ui(&mut self, ui: &egui::Ui) {
        let Some(plan) = &mut self.screenshot else {
            return;
        };
        let ctx = ui.ctx();
        ctx.request_repaint();
        let drawn = self.refit.is_some()
            && self.validation.is_some()
            && self.to_log.is_none()
            && self.validation_to_log.is_none();
        if !plan.first_frame_reported {
            plan.first_frame_reported = true;
            eprintln!(
                "first frame after {:.0} ms",
                plan.started.elapsed().as_secs_f64() * 1e3
            );
        }
        if (drawn || self.error.is_some() && !self.loading) && plan.ready_at.is_none() {
            plan.ready_at = Some(Instant::now());
            eprintln!(
                "study loaded, first refit and validation logged after {:.0} ms",
                plan.started.elapsed().as_secs_f64() * 1e3
            );
        }
        let timed_out = plan.started.elapsed() > Duration::from_secs(120);
        let settled = plan
            .ready_at
            .is_some_and(|t| t.elapsed() > Duration::from_millis(2500));
        if !plan.requested && (settled || timed_out) {
            plan.requested = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(egui::UserData::default()));
        }
        let image = ui.input(|i| {
            i.raw.events.iter().find_map(|e| match e {
                egui::Event::Screenshot { image, .. } => Some(image.clone()),
                _ => None,
            })
        });
        if let Some(image) = image {
            let result = save_png(&plan.path, &image);
            if let Err(e) = result {
                *self
                    .screenshot_error
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(e);
            } else if timed_out && !settled {
                *self.screenshot_error.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(
                    "the study or its first refit did not finish within 120 s; saved what was drawn"
                        .to_owned(),
                );
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }
}

/// Encodes the renderer's image as PNG and writes it atomically.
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

fn save_png(path: &std::path::Path, image: &egui::ColorImage) -> Result<(), String> {
    let [w, h] = image.size;
    let mut rgba = Vec::with_capacity(w * h * 4);
    for pixel in &image.pixels {
        rgba.extend_from_slice(&pixel.to_srgba_unmultiplied());
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgba, w as u32, h as u32, image::ExtendedColorType::Rgba8)
        .map_err(|e| format!("{}: encoding the PNG: {e}", path.display()))?;
    crate::io::atomic::write_atomic(path, &png).map_err(|e| format!("{}: {e}", path.display()))
}

use image::ImageEncoder as _;

impl eframe::App for WorkbenchApp {
    fn logic(&mut self, ctx: &egui::Context, frame: &mut eframe::Frame) {
        self.poll_worker();
        self.drop_stale_entities();
        self.viewer.logic(ctx, frame);
        self.log_pending();
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let view = PanelView {
            study: self.study.as_deref(),
            refit: self.refit.as_deref(),
            validation: self.validation.as_deref(),
            loading: self.loading,
            refitting: self.refit_in_flight,
            error: self.error.as_deref(),
            notice: self.notice.as_deref(),
        };
        let mut actions = Vec::new();
        egui::Panel::left("warpbench_panel")
            .default_size(370.0)
            .show(ui, |ui| {
                actions = self.panel.ui(ui, &view);
            });
        self.viewer.ui(ui, frame);
        self.handle(actions);
        self.screenshot_ui(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if self.persist {
            eframe::set_value(storage, SETTINGS_KEY, &self.panel.settings);
            self.viewer.save(storage);
        }
    }
}
