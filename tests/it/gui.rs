//! The workbench (issue 6): the control panel driven through AccessKit by
//! label (egui_kittest), refitting through the same `Refitter` the window's
//! worker runs; a wgpu-rendered snapshot of the panel; the real binary under
//! Xvfb taking its own screenshot.

use std::sync::{Arc, OnceLock};

use egui::accesskit;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT as _, Queryable as _};

use warpbench::eval::{Test, Validation};
use warpbench::fit::Model;
use warpbench::gui::panel::{ControlPanel, PanelAction, PanelView};
use warpbench::gui::refit::{Refit, Refitter};
use warpbench::gui::settings::Settings;
use warpbench::sim::SimOptions;
use warpbench::study::{Study, demo_study};

/// A three-subject study, simulated once for all tests of this module.
fn study() -> Arc<Study> {
    static STUDY: OnceLock<Arc<Study>> = OnceLock::new();
    STUDY
        .get_or_init(|| {
            let options = SimOptions {
                seed: 7,
                subjects: 3,
            };
            Arc::new(demo_study(&options, &Default::default()).unwrap().study)
        })
        .clone()
}

/// The panel plus what the app would do with its actions (synchronously).
struct Bench {
    panel: ControlPanel,
    study: Arc<Study>,
    refitter: Refitter,
    refit: Option<Refit>,
    validation: Option<Arc<Validation>>,
    refits: usize,
    /// The other actions the panel asked for, in order.
    requested: Vec<PanelAction>,
}

impl Bench {
    fn new() -> Self {
        let study = study();
        let mut panel = ControlPanel::new(Settings::default());
        panel.select_valid(&study);
        let mut bench = Self {
            panel,
            refitter: Refitter::new(study.clone()),
            study,
            refit: None,
            validation: None,
            refits: 0,
            requested: Vec::new(),
        };
        bench.refit();
        bench
    }

    fn refit(&mut self) {
        let request = self.panel.request();
        self.refit = Some(self.refitter.refit(&request).expect("refits"));
        self.validation = Some(self.refitter.validation(&request).expect("validates"));
        self.refits += 1;
    }

    fn ui(&mut self, ui: &mut egui::Ui) {
        let view = PanelView {
            study: Some(&self.study),
            refit: self.refit.as_ref(),
            validation: self.validation.as_deref(),
            ..Default::default()
        };
        let actions = self.panel.ui(ui, &view);
        for action in actions {
            match action {
                PanelAction::Refit => self.refit(),
                other => self.requested.push(other),
            }
        }
    }
}

/// Tall enough for the whole panel (clicks land on what is on screen).
const PANEL_SIZE: [f32; 2] = [420.0, 1600.0];

fn harness() -> Harness<'static, Bench> {
    Harness::builder()
        .with_size(PANEL_SIZE)
        .build_ui_state(|ui, bench: &mut Bench| bench.ui(ui), Bench::new())
}

fn set_slider(harness: &Harness<'_, Bench>, label: &str, value: f64) {
    let node = harness.get_by_role_and_label(accesskit::Role::Slider, label);
    let (target_node, target_tree) = node.accesskit_node().locate();
    harness.event(egui::Event::AccessKitActionRequest(
        accesskit::ActionRequest {
            action: accesskit::Action::SetValue,
            target_node,
            target_tree,
            data: Some(accesskit::ActionData::NumericValue(value)),
        },
    ));
}

#[test]
fn changing_the_model_refits_the_model_grids() {
    let mut harness = harness();
    harness.run();
    let before = harness.state().refit.clone().unwrap();
    assert_eq!(before.request.model, Model::VariableSimilarity);
    assert!(
        before
            .model_mappings
            .iter()
            .all(|m| m.model() == Model::VariableSimilarity)
    );

    harness
        .get_by_role_and_label(accesskit::Role::RadioButton, "affine")
        .click();
    harness.run();
    let bench = harness.state();
    assert_eq!(bench.panel.settings.model, Model::Affine);
    let after = bench.refit.as_ref().unwrap();
    assert_eq!(after.request.model, Model::Affine);
    assert_eq!(after.model_mappings.len(), 3);
    assert!(
        after
            .model_mappings
            .iter()
            .all(|m| m.model() == Model::Affine)
    );
    // Table I does not depend on the model: the same four mappings.
    assert_eq!(after.subject_mappings, before.subject_mappings);
    // The panel reports this recording's affine error.
    let label = format!(
        "error {:.2} mm (affine, test 3)",
        after.recording_errors_m[2] * 1e3
    );
    assert!(harness.query_by_label_contains(&label).is_some(), "{label}");
}

#[test]
fn changing_the_split_changes_the_recordings_fits_and_errors() {
    let mut harness = harness();
    harness.run();
    let before = harness.state().refit.clone().unwrap();
    assert_eq!(before.request.test, Test::OtherRecordings);

    harness
        .get_by_label_contains("Test 1: trained and validated on the same recording")
        .click();
    harness.run();
    let after = harness.state().refit.clone().unwrap();
    assert_eq!(after.request.test, Test::SameRecording);
    // Trained on the validation recording itself: a fit at least as good in
    // least squares, and different mappings.
    assert_ne!(after.recording_mappings, before.recording_mappings);
    for m in 1..3 {
        assert!(
            after.recording_errors_m[m] < before.recording_errors_m[m],
            "model {m}: {} vs {}",
            after.recording_errors_m[m],
            before.recording_errors_m[m]
        );
    }
    // The subject's own mappings (Table I) do not depend on the split.
    assert_eq!(after.subject_mappings, before.subject_mappings);
}

#[test]
fn the_segment_slider_refits_variable_similarity_only() {
    let mut harness = harness();
    harness.run();
    let before = harness.state().refit.clone().unwrap();
    let refits = harness.state().refits;
    set_slider(&harness, "Segment length (s)", 1.5);
    harness.run();
    let bench = harness.state();
    assert!((bench.panel.settings.segment_s - 1.5).abs() < 1e-9);
    assert_eq!(bench.refits, refits + 1, "one refit per change");
    let after = bench.refit.as_ref().unwrap();
    assert_eq!(after.request.segment_s, bench.panel.settings.segment_s);
    // Segments change only the variable similarity (index 3); the other
    // three agree to rounding (their moments are summed segment-wise).
    for m in 0..3 {
        let (a, b) = (&after.subject_mappings[m], &before.subject_mappings[m]);
        for (p, q) in a.parameters().iter().zip(b.parameters()) {
            assert!(
                (p.value - q.value).abs() <= 1e-12 * q.value.abs().max(1.0),
                "{p:?} {q:?}"
            );
        }
    }
    assert_ne!(after.subject_mappings[3], before.subject_mappings[3]);
    // And the validation followed the segment length.
    assert_eq!(
        bench.validation.as_ref().unwrap().segment_s,
        after.request.segment_s
    );
}

#[test]
fn centring_off_reports_the_uncentred_error() {
    let mut harness = harness();
    harness.run();
    let before = harness.state().refit.clone().unwrap();
    harness
        .get_by_label_contains("Centring (translate the centres together first)")
        .click();
    harness.run();
    let after = harness.state().refit.clone().unwrap();
    assert!(!after.request.centred);
    // Same fits, another metric: every error changes.
    assert_eq!(after.recording_mappings, before.recording_mappings);
    for m in 0..4 {
        assert_ne!(after.recording_errors_m[m], before.recording_errors_m[m]);
    }
}

/// "Export figure…" asks for the figure matching the view (Figs. 5–8 of the
/// chosen split) or the one chosen, and the app's export of it (the same
/// library call, on the refit's study and selection) writes that figure,
/// named after the recording, into the folder.
#[test]
fn export_figure_writes_the_figure_matching_the_view() {
    use warpbench::viz::figures::{self, FigureName, FigureOptions, Format};
    let mut harness = harness();
    harness.run();
    harness
        .get_by_label_contains("Test 2: trained on the first half of a recording")
        .click();
    harness.run();
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("exports");
    harness.state_mut().panel.figure_folder_text = folder.display().to_string();
    harness
        .get_by_role_and_label(accesskit::Role::Button, "SVG")
        .click();
    harness.run();
    harness
        .get_by_role_and_label(accesskit::Role::Button, "Export figure…")
        .click();
    harness.run();
    let state = harness.state();
    assert_eq!(
        state.requested,
        vec![PanelAction::ExportFigure {
            figure: FigureName::Fig6,
            format: Format::Svg,
            folder: folder.clone(),
        }]
    );
    let refit = state.refit.as_ref().unwrap();
    let options = FigureOptions {
        subject: Some(refit.request.subject.clone()),
        recording: Some(refit.request.recording.clone()),
        segment_s: refit.request.segment_s,
        ..FigureOptions::default()
    };
    let (path, bytes) = figures::export_to_folder(
        &state.study,
        options,
        FigureName::Fig6,
        Format::Svg,
        &folder,
    )
    .unwrap();
    assert_eq!(
        path,
        folder.join(format!("fig6-{}.svg", refit.request.recording))
    );
    let svg = std::fs::read_to_string(&path).unwrap();
    assert_eq!(svg.len(), bytes);
    assert_eq!(svg.matches("class=\"panel\"").count(), 4);
}

/// A rendered snapshot of the panel (wgpu on software Vulkan): the numbers,
/// the Fig. 4 bars and the ANOVA table are drawn.
#[test]
fn panel_snapshot() {
    let mut harness = Harness::builder()
        .with_size(PANEL_SIZE)
        .wgpu()
        .build_ui_state(|ui, bench: &mut Bench| bench.ui(ui), Bench::new());
    harness.run();
    harness.snapshot("control_panel");
}

/// The real binary in a real window under Xvfb: it loads the demo study,
/// refits, saves a PNG of its own window and exits 0.
#[test]
fn the_window_opens_and_screenshots_itself_under_xvfb() {
    if std::process::Command::new("xvfb-run")
        .arg("--help")
        .output()
        .is_err()
    {
        assert!(
            std::env::var_os("CI").is_none(),
            "Xvfb must be installed in CI (scripts/system-deps test)"
        );
        eprintln!("skipped: no xvfb-run");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("window.png");
    let output = std::process::Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1400x900x24"])
        .arg(env!("CARGO_BIN_EXE_warpbench"))
        .args(["gui", "--window-size", "1200x800", "--screenshot-to"])
        .arg(&png)
        .env("HOME", dir.path())
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((width, height), (1200, 800));
}

/// Saved settings load back; a saved state from an older version (fields
/// missing) fills in the defaults instead of failing.
#[test]
fn settings_persist_and_tolerate_missing_fields() {
    let mut settings = Settings {
        model: Model::Affine,
        test: Test::OtherSubjects,
        segment_s: 1.25,
        ..Settings::default()
    };
    settings.remember_folder("/data/a".into());
    settings.remember_folder("/data/b".into());
    settings.remember_folder("/data/a".into());
    assert_eq!(
        settings.recent_folders,
        vec![std::path::PathBuf::from("/data/a"), "/data/b".into()]
    );
    let text = serde_json::to_string(&settings).unwrap();
    let back: Settings = serde_json::from_str(&text).unwrap();
    assert_eq!(back, settings);
    let partial: Settings = serde_json::from_str(r#"{"segment_s": 2.0, "test": 2}"#).unwrap();
    assert_eq!(partial.segment_s, 2.0);
    assert_eq!(partial.test, Test::SplitRecording);
    assert_eq!(partial.model, Settings::default().model);
    assert!(serde_json::from_str::<Settings>(r#"{"test": 9}"#).is_err());
}

/// Opening a folder without sessions, or with a bad one, is an error that
/// names the folder or file (the window shows it and keeps its study).
#[test]
fn opening_a_bad_folder_names_the_problem() {
    use warpbench::gui::settings::StudySource;
    use warpbench::gui::worker::load;
    let empty = tempfile::tempdir().unwrap();
    let error = load(&StudySource::Folder(empty.path().to_owned())).unwrap_err();
    assert!(error.contains("no session files"), "{error}");
    assert!(
        error.contains(&empty.path().display().to_string()),
        "{error}"
    );

    let bad = tempfile::tempdir().unwrap();
    std::fs::write(bad.path().join("s01_m1_v1.mcap"), b"not an mcap file").unwrap();
    let error = load(&StudySource::Folder(bad.path().to_owned())).unwrap_err();
    assert!(error.contains("s01_m1_v1.mcap"), "{error}");
}
