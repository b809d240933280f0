//! The control panel beside the viewer: study source, selection, model,
//! training split, segment length, trim, centring, 2-D or 3-D; the numbers of the
//! current refit (this recording's errors, the subject's errors per test,
//! Fig. 4 as a bar chart, the ANOVA/Tukey table); session actions.
//!
//! [`ControlPanel::ui`] only edits [`Settings`] and returns what the user
//! asked for; the app runs it. That keeps the panel testable on its own.

use std::path::PathBuf;

use egui::{Color32, RichText};

use crate::eval::{EvalSpace, Skipped, Test, Validation};
use crate::fit::{self, Model, Planar};
use crate::gui::import_form::{ImportAction, ImportForm, ImportUpdate};
use crate::gui::settings::{
    Dims, FigureChoice, SEGMENT_RANGE_S, Settings, StudySource, TRIM_END_RANGE_S,
    TRIM_START_RANGE_S,
};
use crate::gui::workbench::Messages;
use crate::gui::{ERROR_RED, NOTICE_GREEN, REPORT_AMBER};
use crate::live::dims::AnyUncertainty;
use crate::live::refit::{Refit, RefitRequest};
use crate::prep::TrimRule;
use crate::study::Study;
use crate::viz::figures::{FigureName, Format};
use crate::viz::palette;

/// What the panel shows besides the settings, in the study's dimension `S`.
pub struct PanelView<'a, S: EvalSpace = Planar> {
    /// The loaded study (for the subject and recording lists).
    pub study: Option<&'a Study<S::Point>>,
    pub refit: Option<&'a Refit<S>>,
    pub validation: Option<&'a Validation>,
    /// The validation shown is an earlier selection's; the current one's follows.
    pub validation_updating: bool,
    pub loading: bool,
    pub refitting: bool,
    /// The workbench's messages (problems in red, skipped files in amber,
    /// confirmations in green).
    pub messages: Option<&'a Messages>,
    /// The selected subject's bootstrap, with the Uncertainty toggle on.
    pub uncertainty: Option<&'a AnyUncertainty>,
}

impl<S: EvalSpace> Default for PanelView<'_, S> {
    fn default() -> Self {
        Self {
            study: None,
            refit: None,
            validation: None,
            validation_updating: false,
            loading: false,
            refitting: false,
            messages: None,
            uncertainty: None,
        }
    }
}

/// A request from the panel to the app.
#[derive(Clone, Debug, PartialEq)]
pub enum PanelAction {
    Load(StudySource),
    /// The settings a refit depends on changed.
    Refit,
    SaveRrd(PathBuf),
    /// Write a paper figure of the current selection into a folder.
    ExportFigure {
        figure: FigureName,
        format: Format,
        folder: PathBuf,
    },
    /// From the "Import…" form.
    Import(ImportAction),
}

/// The panel's state: the persisted settings and two text fields.
#[derive(Clone, Debug)]
pub struct ControlPanel {
    pub settings: Settings,
    pub folder_text: String,
    pub rrd_path_text: String,
    pub figure_folder_text: String,
    /// "Import…": raw recordings into a session of the open study.
    pub import: ImportForm,
}

impl ControlPanel {
    pub fn new(settings: Settings) -> Self {
        let folder_text = match &settings.source {
            StudySource::Folder(dir) => dir.display().to_string(),
            StudySource::Demo => String::new(),
        };
        Self {
            figure_folder_text: settings.figure_folder.display().to_string(),
            settings,
            folder_text,
            rrd_path_text: "warpbench-session.rrd".to_owned(),
            import: ImportForm::default(),
        }
    }

    /// The refit request of the current settings.
    pub fn request(&self) -> RefitRequest {
        let s = &self.settings;
        RefitRequest {
            subject: s.subject.clone(),
            recording: s.recording.clone(),
            model: s.model,
            test: s.test,
            segment_s: s.segment_s,
            trim_start_s: s.trim_start_s,
            trim_end_s: s.trim_end_s,
            trim_rule: s.trim_rule(),
            centred: s.centred,
            uncertainty: s.uncertainty,
        }
    }

    /// Shows the outcome of an import action; a written session asks for
    /// its folder to be (re)loaded and is selected.
    pub fn apply_import(&mut self, update: ImportUpdate) -> Option<PanelAction> {
        let reload = match &update {
            ImportUpdate::Imported(Ok(path)) => {
                // Show the new recording once the folder has loaded.
                if let Some(stem) = path.file_stem() {
                    self.settings.subject = self.import.subject.trim().to_owned();
                    self.settings.recording = stem.to_string_lossy().into_owned();
                }
                path.parent()
                    .map(|dir| PanelAction::Load(StudySource::Folder(dir.to_owned())))
            }
            _ => None,
        };
        self.import.apply(update);
        reload
    }

    /// Keeps the selected subject and recording if `study` has them, else the first.
    pub fn select_valid<P: fit::Position>(&mut self, study: &Study<P>) {
        let s = &mut self.settings;
        let subject = study.subject(&s.subject).or_else(|| study.subjects.first());
        if let Some(subject) = subject {
            s.subject = subject.id.clone();
            if !subject.recordings.iter().any(|r| r.name == s.recording) {
                s.recording = subject
                    .recordings
                    .first()
                    .map(|r| r.name.clone())
                    .unwrap_or_default();
            }
        }
        self.keep_test_allowed(study);
    }

    /// A training split the study's design does not allow for the selected
    /// subject (test 3 with one recording, test 4 with one subject) gives way to test 2.
    fn keep_test_allowed<P>(&mut self, study: &Study<P>) {
        let s = &mut self.settings;
        if let Some(index) = study.subjects.iter().position(|x| x.id == s.subject) {
            s.test = crate::eval::protocol::allowed_test(study, index, s.test);
        }
    }

    /// Draws the panel; returns what the user asked for this frame.
    pub fn ui<S: EvalSpace>(
        &mut self,
        ui: &mut egui::Ui,
        view: &PanelView<'_, S>,
    ) -> Vec<PanelAction> {
        let mut actions = Vec::new();
        egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .show(ui, |ui| {
                ui.heading("warpbench");
                ui.label("The natural mapping from a person's arm motion to a robot's.");
                ui.separator();
                self.source_ui(ui, view, &mut actions);
                if let Some(messages) = view.messages {
                    self.messages_ui(ui, messages, &mut actions);
                }
                ui.separator();
                self.selection_ui(ui, view, &mut actions);
                ui.separator();
                numbers_ui(ui, &self.settings, view);
                ui.separator();
                self.session_ui(ui, &mut actions);
            });
        actions
    }

    fn source_ui<S: EvalSpace>(
        &mut self,
        ui: &mut egui::Ui,
        view: &PanelView<'_, S>,
        actions: &mut Vec<PanelAction>,
    ) {
        ui.strong("Study");
        ui.horizontal(|ui| {
            ui.label(self.settings.source.label());
            if view.loading {
                ui.add(egui::Spinner::new());
            }
        });
        if let Some(study) = view.study {
            ui.label(format!(
                "{} subjects, {} recordings",
                study.subjects.len(),
                study.recordings().count()
            ));
        }
        ui.horizontal(|ui| {
            ui.label("Dimensions");
            for dims in Dims::ALL {
                let chosen = ui
                    .radio_value(&mut self.settings.dims, dims, dims.label())
                    .on_hover_text(dims.description());
                if chosen.changed() {
                    // The study is fitted anew in the other dimension, with its
                    // default segment length (3-D segments must bend: docs/design.md §2.1).
                    self.settings.segment_s = dims.default_segment_s();
                    actions.push(PanelAction::Load(self.settings.source.clone()));
                }
            }
        });
        ui.horizontal(|ui| {
            if ui.button("Demo study").clicked() {
                actions.push(PanelAction::Load(StudySource::Demo));
            }
            ui.add(
                egui::TextEdit::singleline(&mut self.folder_text)
                    .hint_text("folder of .mcap sessions")
                    .desired_width(150.0),
            )
            .labelled_by(ui.label("Folder").id);
            if ui.button("Open").clicked() && !self.folder_text.trim().is_empty() {
                actions.push(PanelAction::Load(StudySource::Folder(PathBuf::from(
                    self.folder_text.trim(),
                ))));
            }
        });
        ui.collapsing("Import…", |ui| {
            if self.import.folder.is_empty() {
                self.import.folder = match &self.settings.source {
                    StudySource::Folder(dir) => dir.display().to_string(),
                    StudySource::Demo => "imported".to_owned(),
                };
            }
            if let Some(action) = self.import.ui(ui) {
                actions.push(PanelAction::Import(action));
            }
        });
        if !self.settings.recent_folders.is_empty() {
            ui.collapsing("Recent folders", |ui| {
                for dir in self.settings.recent_folders.clone() {
                    if ui.link(dir.display().to_string()).clicked() {
                        self.folder_text = dir.display().to_string();
                        actions.push(PanelAction::Load(StudySource::Folder(dir)));
                    }
                }
            });
        }
    }

    /// The subject and recording choosers.
    fn recording_ui<S: EvalSpace>(&mut self, ui: &mut egui::Ui, view: &PanelView<'_, S>) {
        let s = &mut self.settings;
        if let Some(study) = view.study {
            egui::ComboBox::from_label("Subject")
                .selected_text(s.subject.clone())
                .show_ui(ui, |ui| {
                    for subject in &study.subjects {
                        ui.selectable_value(&mut s.subject, subject.id.clone(), &subject.id);
                    }
                });
            if let Some(subject) = study.subject(&s.subject)
                && !subject.recordings.iter().any(|r| r.name == s.recording)
            {
                s.recording = subject
                    .recordings
                    .first()
                    .map(|r| r.name.clone())
                    .unwrap_or_default();
            }
            egui::ComboBox::from_label("Recording")
                .selected_text(s.recording.clone())
                .show_ui(ui, |ui| {
                    if let Some(subject) = study.subject(&s.subject) {
                        for r in &subject.recordings {
                            let label = format!(
                                "{} (motion {}, viewing {})",
                                r.name, r.meta.motion, r.meta.viewing
                            );
                            ui.selectable_value(&mut s.recording, r.name.clone(), label);
                        }
                    }
                });
        }
    }

    /// The teleoperation tab's choosers: the recording, model and training
    /// split whose mapping drives the arm (the analysis tab's, shared); true
    /// when one changed.
    pub fn teleop_selection_ui<S: EvalSpace>(
        &mut self,
        ui: &mut egui::Ui,
        view: &PanelView<'_, S>,
    ) -> bool {
        let before = self.request();
        self.recording_ui(ui, view);
        let s = &mut self.settings;
        egui::ComboBox::from_label("Model")
            .selected_text(s.model.label())
            .show_ui(ui, |ui| {
                for model in Model::ALL {
                    ui.selectable_value(&mut s.model, model, model.label());
                }
            });
        egui::ComboBox::from_label("Training split")
            .selected_text(format!(
                "Test {}: {}",
                s.test.number(),
                s.test.description()
            ))
            .width(230.0)
            .show_ui(ui, |ui| {
                for test in Test::ALL {
                    let label = format!("Test {}: {}", test.number(), test.description());
                    ui.selectable_value(&mut s.test, test, label);
                }
            });
        if view.refitting {
            ui.horizontal(|ui| {
                ui.add(egui::Spinner::new());
                ui.label("refitting…");
            });
        }
        self.request() != before
    }

    /// The controls a refit depends on: a change asks for a refit (or, for
    /// the trim rule, a new load).
    fn selection_ui<S: EvalSpace>(
        &mut self,
        ui: &mut egui::Ui,
        view: &PanelView<'_, S>,
        actions: &mut Vec<PanelAction>,
    ) {
        let before = self.request();
        let mut reload = false;
        self.recording_ui(ui, view);
        if let Some(study) = view.study {
            self.keep_test_allowed(study);
        }
        let subject_index = view.study.and_then(|study| {
            study
                .subjects
                .iter()
                .position(|x| x.id == self.settings.subject)
        });
        let s = &mut self.settings;
        ui.add_space(4.0);
        ui.strong("Model");
        let spatial = s.dims == Dims::Spatial;
        let describe = |model: Model| {
            if spatial {
                model.description3()
            } else {
                model.description()
            }
        };
        for model in Model::ALL {
            let [r, g, b] = palette::model_colour(model);
            ui.horizontal(|ui| {
                ui.radio_value(&mut s.model, model, model.label());
                ui.colored_label(Color32::from_rgb(r, g, b), "■");
            })
            .response
            .on_hover_text(describe(model));
        }
        ui.label(RichText::new(describe(s.model)).small().weak());
        ui.add_space(4.0);
        ui.strong("Training split");
        for test in Test::ALL {
            let forbidden = view
                .study
                .zip(subject_index)
                .and_then(|(study, index)| crate::eval::design_forbids(study, test, index));
            let label = format!("Test {}: {}", test.number(), test.description());
            let radio = ui.add_enabled(
                forbidden.is_none(),
                egui::RadioButton::new(s.test == test, label),
            );
            if radio.clicked() {
                s.test = test;
            }
            if let Some(why) = forbidden {
                radio.on_disabled_hover_text(why);
            }
        }
        ui.add_space(4.0);
        ui.add(
            egui::Slider::new(&mut s.segment_s, SEGMENT_RANGE_S)
                .text("Segment length (s)")
                .step_by(0.05),
        );
        ui.add(
            egui::Slider::new(&mut s.trim_start_s, TRIM_START_RANGE_S)
                .text("Trim start (s)")
                .step_by(0.5),
        );
        ui.add(
            egui::Slider::new(&mut s.trim_end_s, TRIM_END_RANGE_S)
                .text("Trim end (s)")
                .step_by(0.5),
        );
        let auto = ui
            .checkbox(&mut s.trim_auto, "Trims that fit short recordings")
            .on_hover_text(
                s.prep_options()
                    .with_rule(TrimRule::Auto)
                    .trim_description(),
            );
        if auto.changed() {
            // Recordings the old rule left out are only read by a new load.
            reload = true;
        }
        if s.trim_auto
            && let Some(study) = view.study
        {
            let summary = study.trim_summary(&s.prep_options());
            ui.label(RichText::new(summary).small().weak());
        }
        ui.checkbox(
            &mut s.centred,
            "Centring (translate the centres together first)",
        );
        ui.checkbox(&mut s.uncertainty, "Uncertainty (95 % bootstrap)")
            .on_hover_text(
                "Resamples each recording in 2 s blocks (1000 times) and draws each warp node's \
                 95 % ellipse over Table I and Figs. 9–11; the panel shows the parameters' \
                 intervals and whether the variable similarity's warp is real.",
            );
        ui.horizontal(|ui| {
            if view.refitting {
                ui.add(egui::Spinner::new());
                ui.label("refitting…");
            }
        });
        if reload {
            actions.push(PanelAction::Load(self.settings.source.clone()));
        } else if self.request() != before {
            actions.push(PanelAction::Refit);
        }
    }

    fn session_ui(&mut self, ui: &mut egui::Ui, actions: &mut Vec<PanelAction>) {
        ui.strong("Session");
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.rrd_path_text).desired_width(170.0))
                .labelled_by(ui.label("File").id);
            if ui.button("Save session as .rrd").clicked() {
                actions.push(PanelAction::SaveRrd(PathBuf::from(
                    self.rrd_path_text.trim(),
                )));
            }
        });
        ui.add_space(4.0);
        ui.strong("Paper figure");
        self.figure_ui(ui, actions);
    }

    /// "Export figure…": the figure (by default the one matching the view),
    /// its format and folder.
    fn figure_ui(&mut self, ui: &mut egui::Ui, actions: &mut Vec<PanelAction>) {
        let settings = &mut self.settings;
        let matching = FigureChoice::MatchingView.figure(settings);
        let label = |choice: FigureChoice| match choice {
            FigureChoice::MatchingView => format!("{} (matches the view)", matching.label()),
            FigureChoice::Figure(figure) => {
                format!("{} — {}", figure.label(), figure.description())
            }
        };
        egui::ComboBox::from_label("Figure")
            .width(200.0)
            .selected_text(label(settings.figure))
            .show_ui(ui, |ui| {
                let choices = std::iter::once(FigureChoice::MatchingView)
                    .chain(FigureName::ALL.map(FigureChoice::Figure));
                for choice in choices {
                    ui.selectable_value(&mut settings.figure, choice, label(choice));
                }
            });
        ui.horizontal(|ui| {
            for format in Format::ALL {
                let text = format.extension().to_uppercase();
                ui.selectable_value(&mut settings.figure_format, format, text);
            }
        });
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.figure_folder_text).desired_width(170.0))
                .labelled_by(ui.label("Folder").id);
            if ui.button("Export figure…").clicked() {
                let folder = PathBuf::from(self.figure_folder_text.trim());
                settings.figure_folder = folder.clone();
                actions.push(PanelAction::ExportFigure {
                    figure: settings.figure.figure(settings),
                    format: settings.figure_format,
                    folder,
                });
            }
        });
    }
}

impl ControlPanel {
    /// The load, refit and action messages (the validation's stands with its
    /// numbers); when the trims left recordings too short, the one click
    /// that reopens the study with trims that fit them.
    pub fn messages_ui(
        &mut self,
        ui: &mut egui::Ui,
        messages: &Messages,
        actions: &mut Vec<PanelAction>,
    ) {
        plain_messages_ui(ui, messages);
        if messages.offer_fitting_trims && !self.settings.trim_auto {
            let rule = self.settings.prep_options().with_rule(TrimRule::Auto);
            let button = ui
                .button(FITTING_TRIMS_LABEL)
                .on_hover_text(format!("Reopen with trims {}", rule.trim_description()));
            if button.clicked() {
                self.settings.trim_auto = true;
                actions.push(PanelAction::Load(self.settings.source.clone()));
            }
        }
    }
}

/// The button that reopens a study of short recordings with trims that fit them.
pub const FITTING_TRIMS_LABEL: &str = "Use trims that fit these recordings";

fn plain_messages_ui(ui: &mut egui::Ui, messages: &Messages) {
    let refit_error = messages.refit_error.as_ref().map(|e| e.to_string());
    for error in [&messages.load_error, &refit_error, &messages.action_error]
        .into_iter()
        .flatten()
    {
        ui.colored_label(ERROR_RED, error);
    }
    if let Some(report) = &messages.load_report {
        ui.colored_label(REPORT_AMBER, report);
    }
    if let Some(notice) = &messages.notice {
        ui.colored_label(NOTICE_GREEN, notice);
    }
}

fn mm(value_m: f64) -> String {
    format!("{:.2}", value_m * 1e3)
}

/// This recording's errors, the subject's errors per test, Fig. 4 and the ANOVA table.
fn numbers_ui<S: EvalSpace>(ui: &mut egui::Ui, settings: &Settings, view: &PanelView<'_, S>) {
    let Some(refit) = view.refit else {
        ui.label("No fit yet.");
        return;
    };
    let test = refit.request.test;
    ui.strong(format!(
        "Recording {}: error {} mm ({}, test {})",
        refit.request.recording,
        mm(refit.recording_errors_m[settings.model]),
        settings.model.label(),
        test.number()
    ));
    egui::Grid::new("recording_errors")
        .striped(true)
        .show(ui, |ui| {
            for (model, error_m) in refit.recording_errors_m.iter() {
                ui.label(model.label());
                ui.label(format!("{} mm", mm(*error_m)));
                ui.end_row();
            }
        });
    let Some(validation) = view.validation else {
        match view.messages.and_then(|m| m.validation_error.as_ref()) {
            Some(why) => {
                ui.colored_label(REPORT_AMBER, format!("Not validated: {why}"));
            }
            None => {
                ui.horizontal(|ui| {
                    ui.add(egui::Spinner::new());
                    ui.label("validating…");
                });
            }
        }
        return;
    };
    ui.add_space(4.0);
    if view.validation_updating {
        // The views are this selection's already; the numbers below follow.
        ui.horizontal(|ui| {
            ui.add(egui::Spinner::new());
            ui.label(RichText::new("updating the study's numbers…").color(REPORT_AMBER));
        })
        .response
        .on_hover_text(
            "The errors per test, Fig. 4 and the ANOVA below are still the previous \
             selection's; this selection's validation is on its way.",
        );
    }
    if settings.uncertainty {
        uncertainty_ui(
            ui,
            settings,
            refit.subject_id(),
            view.uncertainty,
            validation,
        );
        ui.add_space(4.0);
    }
    ui.strong(format!(
        "Subject {}: mean error per test, mm",
        refit.subject_id()
    ));
    egui::Grid::new("subject_errors")
        .striped(true)
        .show(ui, |ui| {
            ui.label("");
            for model in Model::ALL {
                ui.label(RichText::new(model.label()).small());
            }
            ui.end_row();
            for test in Test::ALL {
                ui.label(format!("Test {}", test.number()));
                let errors = validation
                    .test(test)
                    .and_then(|report| report.mean_error_m.get(refit.subject_id()));
                match errors {
                    Some(per_model) => {
                        for error_m in per_model.values() {
                            ui.label(mm(*error_m));
                        }
                    }
                    None => {
                        ui.label(RichText::new("not run").color(REPORT_AMBER))
                            .on_hover_text(not_run_reason(validation, test, refit.subject_id()));
                    }
                }
                ui.end_row();
            }
        });
    ui.add_space(4.0);
    ui.strong("Fig. 4: error per test, mean ± s.e. over subjects");
    fig4_ui(ui, validation);
    ui.add_space(4.0);
    ui.strong(format!("Test {}: ANOVA and Tukey-Kramer", test.number()));
    match validation
        .test(test)
        .and_then(|r| r.anova.as_ref().map(|a| (r, a)))
    {
        Some((report, a)) => {
            ui.label(format!(
                "F({},{}) = {:.2}, p = {:.4}, η² = {:.3}, partial η² = {:.3}",
                a.df_model, a.df_error, a.f, a.p, a.eta_squared, a.partial_eta_squared
            ));
            egui::Grid::new("tukey").striped(true).show(ui, |ui| {
                for label in ["pair", "diff mm", "q", "p", ""] {
                    ui.label(RichText::new(label).small());
                }
                ui.end_row();
                for t in &a.tukey {
                    ui.label(format!("{} – {}", t.a.label(), t.b.label()));
                    ui.label(mm(t.diff_m));
                    ui.label(format!("{:.2}", t.q));
                    ui.label(format!("{:.4}", t.p));
                    ui.label(if t.significant { "*" } else { "" });
                    ui.end_row();
                }
            });
            ui.label(RichText::new(crate::eval::test_sentence(report)).small());
        }
        None => {
            let why = validation
                .skipped_in(test)
                .find(|s| s.is_whole_test() || s.statistic.is_some())
                .map_or_else(|| "not computed".to_owned(), |s| s.sentence());
            ui.colored_label(REPORT_AMBER, why);
        }
    }
    if !validation.skipped.is_empty() {
        ui.add_space(4.0);
        ui.strong("What this study cannot validate");
        for skipped in &validation.skipped {
            ui.colored_label(REPORT_AMBER, skipped.sentence());
        }
    }
}

/// With the Uncertainty toggle: the selected model's parameters with their
/// 95 % intervals and the subject's "is the warp real?" verdict (test 3).
fn uncertainty_ui(
    ui: &mut egui::Ui,
    settings: &Settings,
    subject: &str,
    uncertainty: Option<&AnyUncertainty>,
    validation: &Validation,
) {
    let model = settings.model;
    ui.strong(format!(
        "Subject {subject}, {}: 95 % bootstrap intervals",
        model.label()
    ));
    match uncertainty {
        Some(u) => {
            let (parameters, failed) = u.parameters(model);
            egui::Grid::new("parameter_intervals")
                .striped(true)
                .show(ui, |ui| {
                    for p in parameters {
                        ui.label(RichText::new(crate::eval::uncertainty::label_text(p)).small());
                        ui.label(crate::eval::uncertainty::value_text(p, p.value));
                        ui.label(format!(
                            "[{}, {}]",
                            crate::eval::uncertainty::value_text(p, p.ci95.lo),
                            crate::eval::uncertainty::value_text(p, p.ci95.hi)
                        ));
                        ui.end_row();
                    }
                });
            if failed > 0 {
                ui.colored_label(
                    REPORT_AMBER,
                    format!("{failed} resamples did not determine the model"),
                );
            }
        }
        None => {
            ui.horizontal(|ui| {
                ui.add(egui::Spinner::new());
                ui.label("bootstrapping…");
            });
        }
    }
    // Computed once with the validation (a thousand means of each subject's
    // recordings); computed here only for a validation that came without.
    let verdict = match &validation.warp_verdicts {
        Some(verdicts) => verdicts.get(subject).cloned(),
        None => crate::eval::uncertainty::subject_warp_verdict(
            validation,
            subject,
            &crate::live::refit::LIVE_BOOTSTRAP,
        ),
    };
    match verdict {
        Some(v) => {
            let colour = if v.supported {
                egui::Color32::from_rgb(0x1b, 0x7f, 0x3b)
            } else {
                REPORT_AMBER
            };
            ui.label(RichText::new("Is the warp real?").strong());
            ui.colored_label(colour, &v.sentence);
        }
        None => {
            ui.label(
                RichText::new("Is the warp real? Test 3 did not run for this subject.").small(),
            );
        }
    }
}

/// Why `subject` has no errors in `test`: the test's, the subject's or its recordings' reason.
fn not_run_reason(validation: &Validation, test: Test, subject: &str) -> String {
    let reasons: Vec<String> = validation
        .skipped_in(test)
        .filter(|s| s.statistic.is_none())
        .filter(|s| s.subject.as_deref().is_none_or(|id| id == subject))
        .map(Skipped::sentence)
        .collect();
    if reasons.is_empty() {
        "not computed".to_owned()
    } else {
        reasons.join("\n")
    }
}

/// Grouped bars (test × model) with standard-error whiskers.
fn fig4_ui(ui: &mut egui::Ui, validation: &Validation) {
    use egui_plot::{Bar, BarChart, Line, Plot, PlotPoints};
    let width = 0.18;
    Plot::new("fig4")
        .height(170.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .y_axis_label("error, mm")
        .x_axis_formatter(|mark, _| {
            let t = mark.value.round();
            if (mark.value - t).abs() < 1e-6 && (1.0..=4.0).contains(&t) {
                format!("Test {t}")
            } else {
                String::new()
            }
        })
        .show(ui, |plot| {
            for (m, model) in Model::ALL.into_iter().enumerate() {
                let [r, g, b] = palette::model_colour(model);
                let colour = Color32::from_rgb(r, g, b);
                let mut bars = Vec::new();
                for report in &validation.tests {
                    let summary = report.model_summary()[model];
                    let x = f64::from(report.test.number()) + (m as f64 - 1.5) * width;
                    bars.push(Bar::new(x, summary.mean_m * 1e3).width(width * 0.9));
                    let (lo, hi) = (
                        (summary.mean_m - summary.standard_error_m) * 1e3,
                        (summary.mean_m + summary.standard_error_m) * 1e3,
                    );
                    plot.line(
                        Line::new("", PlotPoints::from(vec![[x, lo], [x, hi]]))
                            .color(Color32::GRAY),
                    );
                }
                plot.bar_chart(BarChart::new(model.label(), bars).color(colour));
            }
        });
}
