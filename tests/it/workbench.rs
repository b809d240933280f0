//! The workbench as the window runs it — its worker, its messages, its own
//! export path — driven without the viewer (`gui::workbench::Workbench`).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use egui::accesskit;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use warpbench::gui::settings::{Dims, Settings, StudySource};
use warpbench::gui::workbench::Workbench;
use warpbench::live::dims::AnyStudy;
use warpbench::live::refit::RefitRequest;
use warpbench::live::worker::{Job, Outcome, Worker};

use crate::support::{arg, simulated_study3, stderr, warpbench};

const WAIT: Duration = Duration::from_secs(120);

/// `simulate` of `stems` (one subject unless the stems say otherwise) into `dir`.
fn simulated_folder(dir: &Path, subjects: u16, stems: &[&str]) {
    let output = warpbench(
        [
            "simulate",
            "--out",
            arg(dir),
            "--subjects",
            &subjects.to_string(),
            "--no-joint-states",
            "--only",
        ]
        .into_iter()
        .chain(stems.iter().copied()),
    );
    assert!(output.status.success(), "{}", stderr(&output));
}

pub(crate) fn folder_settings(dir: &Path) -> Settings {
    Settings {
        source: StudySource::Folder(dir.to_owned()),
        ..Settings::default()
    }
}

pub(crate) fn workbench_harness(settings: Settings) -> Harness<'static, Workbench> {
    let workbench = Workbench::new(settings, || {}).expect("worker starts");
    Harness::builder()
        .with_size([420.0, 1600.0])
        .build_ui_state(|ui, wb: &mut Workbench| wb.panel_ui(ui), workbench)
}

pub(crate) fn settle(harness: &mut Harness<'_, Workbench>) {
    assert!(harness.state_mut().wait_idle(WAIT), "the workbench settles");
    harness.run_steps(2);
}

/// Two good sessions of one subject and a broken file: the window opens the
/// two, says which file it skipped and why, and says why it cannot validate
/// (one subject) instead of spinning — each message in its own place.
#[test]
fn a_one_subject_folder_with_a_broken_file_reports_each_problem() {
    let dir = tempfile::tempdir().unwrap();
    simulated_folder(dir.path(), 1, &["s01_m1_v1", "s01_m2_v1"]);
    std::fs::write(dir.path().join("s01_m3_v1.mcap"), b"not an mcap file").unwrap();

    let mut harness = workbench_harness(folder_settings(dir.path()));
    settle(&mut harness);
    let wb = harness.state();
    let study = wb.study.as_ref().expect("the good sessions open");
    assert_eq!(study.counts(), (1, 2));
    assert!(wb.refit.is_some(), "{:?}", wb.messages);
    let report = wb.messages.load_report.as_deref().expect("a load report");
    assert!(
        report.contains("s01_m3_v1.mcap") && report.contains("1 bad file"),
        "{report}"
    );
    // One subject validates tests 1–3; test 4 and the ANOVA say why not.
    let validation = wb.validation.as_ref().expect("validated as far as it goes");
    assert_eq!(validation.tests.len(), 3);
    assert_eq!(wb.messages.validation_error, None);
    assert_eq!(wb.messages.refit_error, None);
    assert_eq!(wb.messages.load_error, None);

    // On screen: the skipped file, the reasons, and no spinner.
    assert!(harness.query_by_label_contains("s01_m3_v1.mcap").is_some());
    assert!(
        harness
            .query_by_label_contains("Test 4 not run: the study has one subject")
            .is_some()
    );
    assert!(
        harness.query_by_label("not run").is_some(),
        "the subject row of test 4"
    );
    assert!(harness.query_by_label_contains("validating…").is_none());
    // The recording's own numbers are there all the same.
    assert!(
        harness
            .query_by_label_contains("Recording s01_m1_v1: error")
            .is_some()
    );

    // A refit that fails (a trim longer than the recordings) is reported in
    // its own slot; the load report stays.
    harness.state_mut().panel.settings.trim_start_s = 500.0;
    harness
        .state_mut()
        .handle(vec![warpbench::gui::panel::PanelAction::Refit]);
    settle(&mut harness);
    let messages = &harness.state().messages;
    assert!(
        matches!(
            &messages.refit_error,
            Some(warpbench::live::refit::RefitError::Trim { recording, .. })
                if recording.starts_with("s0")
        ),
        "{messages:?}"
    );
    assert!(messages.load_report.is_some());
}

/// "Export figure…" in the panel runs the workbench's own export: the file
/// lands in the folder, named after the recording, and the panel confirms.
#[test]
fn the_panels_export_button_writes_the_figure_through_the_workbench() {
    let dir = tempfile::tempdir().unwrap();
    simulated_folder(dir.path(), 1, &["s01_m1_v1", "s01_m2_v1"]);
    let out = tempfile::tempdir().unwrap();
    let folder: PathBuf = out.path().join("exports");
    let mut harness = workbench_harness(folder_settings(dir.path()));
    settle(&mut harness);
    harness
        .get_by_label_contains("Test 2: trained on the first half of a recording")
        .click();
    harness.run_steps(2);
    settle(&mut harness);
    harness.state_mut().panel.figure_folder_text = folder.display().to_string();
    harness
        .get_by_role_and_label(accesskit::Role::Button, "SVG")
        .click();
    harness.run_steps(2);
    harness
        .get_by_role_and_label(accesskit::Role::Button, "Export figure…")
        .click();
    harness.run_steps(2);
    settle(&mut harness);
    let path = folder.join("fig6-s01_m1_v1.svg");
    let svg = std::fs::read_to_string(&path).expect("the export wrote the file");
    assert_eq!(svg.matches("class=\"panel\"").count(), 4);
    let notice = harness.state().messages.notice.clone().unwrap_or_default();
    assert!(notice.contains("fig6-s01_m1_v1.svg"), "{notice}");
    assert_eq!(harness.state().messages.action_error, None);
}

fn request(study: &warpbench::study::Study, segment_s: f64) -> RefitRequest {
    let subject = &study.subjects[0];
    RefitRequest {
        subject: subject.id.clone(),
        recording: subject.recordings[0].name.clone(),
        model: warpbench::fit::Model::Affine,
        test: warpbench::eval::Test::OtherSubjects,
        segment_s,
        trim_start_s: 20.0,
        trim_end_s: 2.0,
        trim_rule: warpbench::prep::TrimRule::Fixed,
        centred: true,
        uncertainty: false,
    }
}

/// Requests queued while the worker is busy: only the newest refit runs,
/// and only its validation is computed.
/// A worker that has loaded the 2-D study in `dir`, and the study.
fn loaded_worker(dir: &Path) -> (Worker, Arc<warpbench::study::Study>) {
    let worker = Worker::spawn(|| {}).unwrap();
    worker.send(Job::Load(
        StudySource::Folder(dir.to_owned()),
        Dims::Planar,
        warpbench::prep::PrepOptions::default(),
    ));
    let study = match worker.outcomes.recv_timeout(WAIT).unwrap() {
        Outcome::Loaded {
            study: AnyStudy::Planar(study),
            ..
        } => study,
        _ => panic!("the load answers first"),
    };
    (worker, study)
}

#[test]
fn the_worker_runs_only_the_newest_of_queued_refits() {
    let dir = tempfile::tempdir().unwrap();
    simulated_folder(
        dir.path(),
        2,
        &["s01_m1_v1", "s01_m2_v1", "s02_m1_v1", "s02_m2_v1"],
    );
    let (worker, study) = loaded_worker(dir.path());
    // Five refits sent at once, behind a second load of the same folder:
    // the worker is busy reading the sessions while they queue, so all are
    // queued before it looks, however the threads are scheduled.
    worker.send(Job::Load(
        StudySource::Folder(dir.path().to_owned()),
        Dims::Planar,
        warpbench::prep::PrepOptions::default(),
    ));
    let segments = [0.3, 0.4, 0.6, 0.8, 1.0];
    for (generation, segment_s) in (1..).zip(segments) {
        worker.send(Job::Refit {
            generation,
            request: request(&study, segment_s),
        });
    }
    let mut refits = Vec::new();
    let mut warps = Vec::new();
    let mut validations = Vec::new();
    while validations.is_empty() {
        match worker.outcomes.recv_timeout(WAIT).unwrap() {
            Outcome::Loaded { .. } => {}
            Outcome::Refit { generation, result } => {
                refits.push((generation, result.unwrap().request().segment_s))
            }
            Outcome::StudyWarps { generation, result } => {
                warps.push((generation, result.unwrap().request().segment_s))
            }
            Outcome::Validation { generation, result } => {
                validations.push((generation, result.unwrap().segment_s))
            }
            _ => panic!("no other outcome"),
        }
    }
    assert!(refits.len() < segments.len(), "{refits:?}");
    assert_eq!(refits.last(), Some(&(5, 1.0)), "{refits:?}");
    // The views first; every subject's warps and the validation only for the newest.
    assert_eq!(warps, vec![(5, 1.0)]);
    assert_eq!(validations, vec![(5, 1.0)]);
}

/// The workbench keeps the newest request's results: a refit answered after
/// a newer one was asked for is dropped, and so is its validation.
#[test]
fn the_workbench_drops_stale_refits() {
    let dir = tempfile::tempdir().unwrap();
    simulated_folder(
        dir.path(),
        2,
        &["s01_m1_v1", "s01_m2_v1", "s02_m1_v1", "s02_m2_v1"],
    );
    let mut wb = Workbench::new(folder_settings(dir.path()), || {}).unwrap();
    assert!(wb.wait_idle(WAIT));
    for segment_s in [0.7, 1.2, 2.5] {
        wb.panel.settings.segment_s = segment_s;
        wb.handle(vec![warpbench::gui::panel::PanelAction::Refit]);
    }
    assert!(wb.wait_idle(WAIT));
    let refit = wb.refit.clone().unwrap();
    assert_eq!(refit.request().segment_s, 2.5, "{:?}", wb.messages);
    assert_eq!(wb.validation.as_ref().unwrap().segment_s, 2.5);
    let logged = wb.take_to_log();
    let refit = refit.planar().unwrap().clone();
    assert!(Arc::ptr_eq(logged.refit.unwrap().planar().unwrap(), &refit));
    // Only the newest request's warps and validation are to be logged.
    assert_eq!(logged.warps.unwrap().request().segment_s, 2.5);
    assert_eq!(logged.validation.unwrap().segment_s, 2.5);
}

/// The panel's 2-D / 3-D switch: the same folder is reloaded and refitted
/// in space (3-D mappings, the 3-D segment length, the validation `validate
/// --dims 3` prints), and back in the plane.
#[test]
fn the_dimensions_switch_refits_the_study_in_space_and_back() {
    use warpbench::live::dims::AnyRefit;
    let dir = tempfile::tempdir().unwrap();
    let study = simulated_study3(dir.path());
    let mut harness = workbench_harness(folder_settings(&study));
    settle(&mut harness);
    assert!(matches!(harness.state().study, Some(AnyStudy::Planar(_))));

    harness.get_by_label("3-D").click();
    harness.run_steps(2);
    settle(&mut harness);
    let wb = harness.state();
    assert_eq!(wb.messages, Default::default(), "no message at all");
    // 3 s (the slider keeps it on its 0.05 s steps: 60 × 0.05 = 3.0000000000000004).
    assert!((wb.panel.settings.segment_s - 3.0).abs() < 1e-9);
    let Some(AnyRefit::Spatial(refit)) = &wb.refit else {
        panic!(
            "a 3-D refit: {:?}",
            wb.refit.as_ref().map(AnyRefit::request)
        );
    };
    assert_eq!(refit.study.subjects.len(), 2);
    let recording = &refit.study.subjects[refit.subject].recordings[refit.recording];
    assert!(
        recording
            .prepared
            .pairs
            .as_ref()
            .human_m
            .iter()
            .any(|p| p.z != 0.0)
    );
    for mapping in refit.recording_mappings.values() {
        assert!(
            mapping.to_json().contains("\"dims\":3"),
            "{}",
            mapping.to_json()
        );
    }
    // The subject's errors per test are `validate --dims 3`'s.
    let out = warpbench(["validate", "--dims", "3", "--json", "--study", arg(&study)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let cli: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let validation = wb.validation.as_ref().expect("validated in 3-D");
    for (t, report) in validation.tests.iter().enumerate() {
        for (model, error_m) in report.mean_error_m["01"].iter() {
            let expected = cli["tests"][t]["mean_error_m"]["01"][model.name()]
                .as_f64()
                .unwrap();
            assert!(
                (error_m - expected).abs() < 1e-12,
                "test {t} {model}: {error_m} vs {expected}"
            );
        }
    }
    assert!(harness.query_by_label_contains("(28 parameters)").is_some());

    // Table I exports in 3-D (slices and a side view); Fig. 4 is 2-D only, and the panel says so.
    use warpbench::viz::figures::{FigureName, Format};
    let figures = dir.path().join("figures");
    harness
        .state_mut()
        .export_figure(FigureName::Table1, Format::Svg, figures.clone());
    settle(&mut harness);
    let svg = std::fs::read_to_string(figures.join("table1-subject01-3d.svg")).unwrap();
    assert_eq!(svg.matches("class=\"panel\"").count(), 16);
    harness
        .state_mut()
        .export_figure(FigureName::Fig4, Format::Svg, figures.clone());
    let error = harness
        .state()
        .messages
        .action_error
        .clone()
        .unwrap_or_default();
    assert!(error.contains("switch Dimensions to 2-D"), "{error}");
    assert!(!figures.join("fig4.svg").exists());

    harness.get_by_label("2-D (the paper)").click();
    harness.run_steps(2);
    settle(&mut harness);
    let wb = harness.state();
    assert!(
        matches!(wb.refit, Some(AnyRefit::Planar(_))),
        "{:?}",
        wb.messages
    );
    assert!((wb.panel.settings.segment_s - 0.5).abs() < 1e-9);
    assert!(harness.query_by_label_contains("(12 parameters)").is_some());
}

/// Steps the harness until `done` holds of the teleoperation state (the
/// loop runs in real time on its own thread), or 120 s (a hang guard).
fn step_until(
    harness: &mut Harness<'_, Workbench>,
    done: impl Fn(&warpbench::gui::teleop_loop::LoopState) -> bool,
) -> warpbench::gui::teleop_loop::LoopState {
    let start = std::time::Instant::now();
    loop {
        harness.step();
        let state = harness.state().teleop.state.clone();
        if done(&state) || start.elapsed() > Duration::from_secs(120) {
            return state;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The Teleoperate tab: the pointer on the pad is the subject's hand; the
/// panel's mapping turns it into the command, and the arm (on the loop's
/// thread) comes to it. A move of the pointer moves the reached point; at
/// the pad's corner, outside the workspace, the command is out of reach:
/// flagged, the arm at its full reach toward it, and the tab still works.
/// (The similarity: a global map, so the corner's command is far; the
/// variable similarity's fields, fitted on one other recording, may fold
/// far from the data.)
#[test]
fn the_pointer_on_the_teleoperate_pad_drives_the_arm_and_is_clamped_outside() {
    use warpbench::gui::teleop_tab::PAD_LABEL;
    use warpbench::robot::planar as pr2;
    let dir = tempfile::tempdir().unwrap();
    simulated_folder(dir.path(), 1, &["s01_m1_v1", "s01_m2_v1"]);
    let mut harness = workbench_harness(Settings {
        model: warpbench::fit::Model::Similarity,
        ..folder_settings(dir.path())
    });
    settle(&mut harness);
    harness.get_by_label("Teleoperate").click();
    harness.run_steps(3);
    let pad = harness.get_by_label(PAD_LABEL).rect();
    let wb = harness.state();
    let refit = wb
        .refit
        .as_ref()
        .and_then(|r| r.planar())
        .expect("a 2-D refit");
    let mapping = refit.recording_mappings[wb.panel.settings.model];
    assert_eq!(
        wb.teleop.mapping(),
        Some(&mapping),
        "the panel's mapping drives"
    );
    let workspace = wb.teleop.workspace().expect("the pad's workspace").clone();

    let settled = |hand: warpbench::fit::Point| {
        move |s: &warpbench::gui::teleop_loop::LoopState| {
            s.hand_m.is_some_and(|h| (h - hand).norm() < 1e-9)
                && s.reached_m
                    .zip(s.commanded_m)
                    .is_some_and(|(r, c)| s.clamped || (r - c).norm() < 1e-4)
        }
    };
    // The pad's centre is the workspace's centre.
    harness.hover_at(pad.center());
    let hand = workspace.to_metres(pad, pad.center());
    assert!((hand - workspace.centre_m).norm() < 1e-6);
    let at_centre = step_until(&mut harness, settled(hand));
    assert_eq!(at_centre.hand_m, Some(hand));
    let commanded = at_centre.commanded_m.expect("a command");
    assert!((commanded - mapping.apply(hand)).norm() < 1e-12);
    assert!(!at_centre.clamped, "the workspace's centre is in reach");
    let reached = at_centre.reached_m.unwrap();
    assert!(
        (reached - commanded).norm() < 1e-4,
        "{reached} vs {commanded}"
    );

    // 60 points right: the hand, the command and the reached point move.
    let right = pad.center() + egui::vec2(60.0, 0.0);
    harness.hover_at(right);
    let hand_right = workspace.to_metres(pad, right);
    let moved = step_until(&mut harness, settled(hand_right));
    let reached_right = moved.reached_m.unwrap();
    assert!(!moved.clamped);
    assert!((reached_right - mapping.apply(hand_right)).norm() < 1e-4);
    assert!(
        (reached_right - reached).norm() > 0.05,
        "the arm moved with the pointer: {reached} → {reached_right}"
    );

    // The pad's far corner, forward and to the right of the workspace: out of reach.
    let corner = pad.right_top() + egui::vec2(-2.0, 2.0);
    harness.hover_at(corner);
    let hand_out = workspace.to_metres(pad, corner);
    let commanded_out = mapping.apply(hand_out);
    assert!(commanded_out.coords.norm() > pr2::ARM_M, "{commanded_out}");
    let toward = commanded_out.coords.normalize() * pr2::ARM_M;
    let clamped = step_until(&mut harness, |s| {
        s.clamped
            && s.reached_m
                .is_some_and(|r| (r.coords - toward).norm() < 1e-4)
    });
    assert!(clamped.clamped, "flagged: {clamped:?}");
    assert_eq!(clamped.commanded_m, Some(commanded_out));
    let reached_out = clamped.reached_m.unwrap();
    assert!(
        (reached_out.coords - toward).norm() < 1e-3,
        "at full reach toward the command: {reached_out} vs {toward}"
    );
    assert!(
        harness
            .query_by_label_contains("clamped: the command")
            .is_some()
    );
    // And back inside: the flag clears.
    harness.hover_at(pad.center());
    let back = step_until(&mut harness, settled(hand));
    assert!(!back.clamped);

    // "Replay recording": the recording's drive (`warpbench teleop`'s) at
    // real speed, sample for sample; the pointer does not drive meanwhile.
    harness.get_by_label("Replay recording").click();
    let playing = step_until(&mut harness, |s| {
        s.replay.as_ref().is_some_and(|r| r.sample >= 30)
    });
    let progress = playing.replay.as_ref().expect("a replay under way");
    let wb = harness.state();
    let refit = wb.refit.as_ref().and_then(|r| r.planar()).unwrap();
    let recording = &refit.study.subjects[refit.subject].recordings[refit.recording];
    assert_eq!(progress.recording, recording.name);
    let pairs = recording.prepared.pairs.as_ref();
    assert_eq!(progress.samples, pairs.len());
    let steps = warpbench::teleop::drive(&mapping, pairs.human_m, warpbench::SAMPLE_RATE_HZ);
    let step = &steps[progress.sample];
    assert_eq!(playing.hand_m, Some(pairs.human_m[progress.sample]));
    assert_eq!(playing.reached_m, Some(step.reached_m));
    assert_eq!(playing.commanded_m, Some(step.commanded_m));
    assert_eq!(progress.mimicked_m, pairs.robot_m[progress.sample]);
    harness.hover_at(corner);
    harness.run_steps(2);
    assert!(harness.state().teleop.state.hand_m != Some(hand_out));
    harness.get_by_label("Stop replay").click();
    let stopped = step_until(&mut harness, |s| s.replay.is_none());
    assert_eq!(stopped.replay, None);
}

/// The window under faults (worker level): the study's
/// folder deleted after loading — refits go on from memory, a reload says
/// the folder cannot be opened and keeps the study; the folder back with a
/// session replaced by garbage and 2 000 tiny bad files — it opens the good
/// sessions, counts the bad ones and names the first few.
#[test]
fn the_workbench_keeps_working_when_its_folder_goes_and_comes_back_broken() {
    use warpbench::gui::panel::PanelAction;
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("study");
    simulated_folder(&folder, 1, &["s01_m1_v1", "s01_m2_v1"]);
    let mut harness = workbench_harness(folder_settings(&folder));
    settle(&mut harness);
    assert!(harness.state().refit.is_some());

    std::fs::remove_dir_all(&folder).unwrap();
    harness.state_mut().panel.settings.segment_s = 1.0;
    harness.state_mut().handle(vec![PanelAction::Refit]);
    settle(&mut harness);
    let wb = harness.state();
    assert_eq!(wb.messages.refit_error, None, "refits run from memory");
    assert_eq!(wb.refit.as_ref().unwrap().request().segment_s, 1.0);

    let source = StudySource::Folder(folder.clone());
    harness
        .state_mut()
        .handle(vec![PanelAction::Load(source.clone())]);
    settle(&mut harness);
    let wb = harness.state();
    let error = wb.messages.load_error.as_deref().expect("the reload fails");
    assert!(
        error.contains(&folder.display().to_string())
            && error.contains("the current study stays open"),
        "{error}"
    );
    assert_eq!(wb.study.as_ref().unwrap().counts(), (1, 2));

    simulated_folder(&folder, 1, &["s01_m1_v1", "s01_m2_v1", "s01_m3_v1"]);
    std::fs::write(folder.join("s01_m2_v1.mcap"), b"garbage, not a session").unwrap();
    for i in 0..2000 {
        std::fs::write(folder.join(format!("s02_m{i}_v1.mcap")), [i as u8; 16]).unwrap();
    }
    let start = std::time::Instant::now();
    harness.state_mut().handle(vec![PanelAction::Load(source)]);
    settle(&mut harness);
    eprintln!("a folder of 2 003 files opened in {:?}", start.elapsed());
    let wb = harness.state();
    assert_eq!(wb.messages.load_error, None);
    assert_eq!(
        wb.study.as_ref().unwrap().counts(),
        (1, 2),
        "the two good sessions"
    );
    let report = wb.messages.load_report.as_deref().unwrap();
    assert!(
        report.contains("skipping 2001 bad file(s)"),
        "{report:.300}"
    );
    assert!(report.contains("… and 1989 more"), "{report:.300}");
    assert!(
        report.lines().count() <= 14,
        "{} lines",
        report.lines().count()
    );
    assert!(wb.refit.is_some() && wb.messages.refit_error.is_none());
    assert!(harness.query_by_label_contains("1989 more").is_some());
}

/// A study of 2 000 small sessions (100 subjects × 20 recordings of 20 s:
/// the hand at its 120 Hz, the robot thinned to 100 Hz), cut from four
/// simulated ones. Under the paper's trims the window says how to open it;
/// trimmed by 1 s at each end it opens it whole, refits, and validates all
/// four tests over the 100 subjects.
#[test]
#[ignore = "heavy: a folder of 2 003 sessions"]
fn a_study_of_2000_small_sessions_opens_refits_and_validates() {
    use warpbench::io::mcap::{Compression, read_session, session_bytes};
    use warpbench::session::Session;
    let dir = tempfile::tempdir().unwrap();
    let sources = dir.path().join("sources");
    simulated_folder(
        &sources,
        2,
        &["s01_m1_v1", "s01_m5_v1", "s02_m1_v1", "s02_m5_v1"],
    );
    let originals: Vec<Session> = ["s01_m1_v1", "s01_m5_v1", "s02_m1_v1", "s02_m5_v1"]
        .iter()
        .map(|stem| read_session(&sources.join(format!("{stem}.mcap"))).unwrap())
        .collect();
    // 30–50 s into a stream (past the start, where the subject barely
    // moves), at most one sample per `spacing_ns`.
    let cut = |stream: &[warpbench::session::StampedPoint], spacing_ns: i64| {
        let t0 = stream[0].stamp_ns + 30_000_000_000;
        let mut next = t0;
        stream
            .iter()
            .filter(|s| (t0..t0 + 20_000_000_000).contains(&s.stamp_ns))
            .filter(|s| {
                let take = s.stamp_ns >= next;
                if take {
                    next = s.stamp_ns + spacing_ns;
                }
                take
            })
            .copied()
            .collect::<Vec<_>>()
    };
    let folder = dir.path().join("study");
    std::fs::create_dir(&folder).unwrap();
    let mut bytes = Vec::new();
    let written = std::time::Instant::now();
    for k in 0..2000 {
        let mut session = originals[k % 4].clone();
        session.human = cut(&session.human, 0);
        session.robot = cut(&session.robot, 10_000_000);
        let (motion, viewing) = ((k % 20) / 2 + 1, k % 2 + 1);
        session.meta.subject = format!("{:03}", k / 20 + 1);
        session.meta.motion = motion.to_string();
        session.meta.viewing = viewing.to_string();
        let path = folder.join(format!(
            "s{}_m{motion}_v{viewing}.mcap",
            session.meta.subject
        ));
        // Written plainly: the atomic writer's fsync per file is not under test.
        let data = session_bytes(&session, Compression::Zstd).unwrap();
        std::fs::write(&path, &data).unwrap();
        bytes.push(data.len());
    }
    eprintln!(
        "2 000 sessions of {}–{} B written in {:.2?}",
        bytes.iter().min().unwrap(),
        bytes.iter().max().unwrap(),
        written.elapsed()
    );

    // Opened with the paper's trims (20 s + 2 s) it cannot open, and says
    // what to do; with the trims lowered and the folder opened again, it does.
    let mut harness = workbench_harness(folder_settings(&folder));
    settle(&mut harness);
    let error = harness.state().messages.load_error.clone().unwrap();
    assert!(
        error.contains("too short for the trim") && error.contains("lower Trim start"),
        "{error}"
    );
    let start = std::time::Instant::now();
    let settings = &mut harness.state_mut().panel.settings;
    (settings.trim_start_s, settings.trim_end_s) = (1.0, 1.0);
    harness
        .state_mut()
        .handle(vec![warpbench::gui::panel::PanelAction::Load(
            StudySource::Folder(folder.clone()),
        )]);
    settle(&mut harness);
    eprintln!(
        "2 000 small sessions loaded, refitted and validated in {:.2?}",
        start.elapsed()
    );
    let wb = harness.state();
    assert_eq!(wb.messages.load_error, None);
    assert_eq!(wb.messages.load_report, None, "no file skipped");
    assert_eq!(wb.study.as_ref().unwrap().counts(), (100, 2000));
    assert_eq!(wb.messages.refit_error, None);
    assert!(wb.refit.is_some());
    assert_eq!(wb.messages.validation_error, None);
    let validation = wb.validation.as_ref().expect("the validation arrived");
    assert_eq!(validation.subject_count(), 100);
    assert_eq!(validation.recordings.len(), 2000);
}

/// The Teleoperate tab's Task mode, one pointer block end to end: the
/// pointer brings the arm (through the block's mapping, on the loop's
/// thread) into each target the viewer would show, the dwell selects it,
/// the block ends with the NASA-TLX form, and "Save block" writes a task
/// session into the study's `tasks/` folder that scores to every trial
/// selected; the running comparison lists it, and the study still opens.
#[test]
fn a_pointer_block_of_the_task_mode_runs_end_to_end_and_is_saved() {
    use warpbench::fit::{Model, PerModel};
    use warpbench::gui::task_mode::TaskState;
    use warpbench::gui::teleop_tab::{PAD_LABEL, TeleopMode};
    use warpbench::task::correspondence::{Correspondence, InverseMapping};
    let dir = tempfile::tempdir().unwrap();
    simulated_folder(dir.path(), 1, &["s01_m1_v1", "s01_m2_v1"]);
    let mut harness = workbench_harness(Settings {
        model: Model::Similarity,
        ..folder_settings(dir.path())
    });
    settle(&mut harness);
    harness.get_by_label("Teleoperate").click();
    harness.run_steps(3);
    harness.get_by_label("Task").click();
    harness.run_steps(2);
    assert_eq!(harness.state().teleop.mode, TeleopMode::Task);
    // A short design and one mapping, so the block takes seconds.
    {
        let task = &mut harness.state_mut().teleop.task;
        task.spec = warpbench::task::TaskSpec {
            targets: 3,
            amplitudes_m: vec![0.1],
            widths_m: vec![0.04],
            dwell_s: 0.3,
            timeout_s: 6.0,
        };
        task.chosen = PerModel([false, true, false, false]);
    }
    harness.run_steps(1);
    harness.get_by_label("Start task").click();
    harness.run_steps(2);
    let mapping = harness
        .state()
        .teleop
        .task
        .mapping()
        .expect("a block under way");
    let refit_mapping = {
        let wb = harness.state();
        wb.refit
            .as_ref()
            .and_then(|r| r.planar())
            .unwrap()
            .recording_mappings[Model::Similarity]
    };
    assert_eq!(
        mapping, refit_mapping,
        "the block drives through the subject's similarity"
    );
    let pad = harness.get_by_label(PAD_LABEL).rect();
    let workspace = harness.state().teleop.workspace().unwrap().clone();
    let inverse = InverseMapping::new(mapping, workspace.centre_m).unwrap();
    let start = std::time::Instant::now();
    let mut targets_seen = std::collections::BTreeSet::new();
    loop {
        if let Some((ring, target, width)) = harness.state().teleop.task.target() {
            assert_eq!(ring.len(), 3);
            assert_eq!(width, 0.04);
            targets_seen.insert(format!("{:.6},{:.6}", target.x, target.y));
            harness.hover_at(workspace.to_screen(pad, inverse.hand_for(target)));
        }
        harness.step();
        if matches!(harness.state().teleop.task.state, TaskState::Form { .. }) {
            break;
        }
        // A hang guard: three trials end within 3 × 6 s (their timeout).
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the block did not finish: {:?}",
            harness.state().teleop.task.target()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(targets_seen.len(), 3, "every target of the ring was shown");
    assert!(harness.query_by_label_contains("How was it?").is_some());
    harness.get_by_label("Save block").click();
    harness.run_steps(3);
    let saved = dir.path().join("tasks").join("task_s01_similarity.mcap");
    let block = warpbench::io::task_session::read_task_session(&saved).unwrap();
    assert_eq!(block.meta.operator, warpbench::task::OperatorKind::Pointer);
    assert_eq!(block.meta.tlx.map(|t| t.mental), Some(50.0));
    assert_eq!(block.meta.model, "similarity");
    let trials = warpbench::task::score::trials(&block).unwrap();
    assert_eq!(trials.len(), 3);
    assert!(trials.iter().all(|t| t.selected), "{trials:?}");
    // Each selection held the reached hand in the target for the dwell.
    for t in &trials {
        assert!((t.endpoint_m - t.target_m).norm() <= 0.02, "{t:?}");
        assert!(t.movement_time_s >= 0.3, "{t:?}");
    }
    assert!(matches!(
        harness.state().teleop.task.state,
        TaskState::Setup
    ));
    assert!(
        harness
            .query_by_label_contains("1 block(s) finished")
            .is_some()
    );
    // The study folder with its tasks/ still opens as the same two recordings.
    let loaded = warpbench::io::study_folder::load_study(
        dir.path(),
        &warpbench::io::study_folder::LoadOptions::default(),
        &warpbench::progress::NoProgress,
    )
    .unwrap();
    assert_eq!(loaded.study.recordings().count(), 2);
}

/// A slider move fits its views from the selected subject's statistics
/// alone (the whole study's for test 4), and a sweep back and forth finds
/// them cached: every mapping and error is, bit for bit, what the protocol
/// gives from the whole study's statistics, and the validation what
/// `validate` gives.
#[test]
fn staged_and_cached_refits_equal_the_protocol_on_the_whole_study() {
    use warpbench::eval::{self, StudyStats, Test, protocol};
    use warpbench::fit::{Model, PerModel, Planar};
    use warpbench::live::refit::Refitter;
    use warpbench::live::stats_cache::StatsCache;
    let dir = tempfile::tempdir().unwrap();
    simulated_folder(
        dir.path(),
        2,
        &["s01_m1_v1", "s01_m2_v1", "s02_m1_v1", "s02_m2_v1"],
    );
    let options = warpbench::io::study_folder::LoadOptions::default();
    let study = Arc::new(
        warpbench::io::study_folder::load_study(
            dir.path(),
            &options,
            &warpbench::progress::NoProgress,
        )
        .unwrap()
        .study,
    );
    let mut refitter = Refitter::<Planar>::new(study.clone());
    // Two sweeps over the segment lengths, and over the tests, models and recordings.
    for sweep in 0..2 {
        for segment_s in [0.3, 0.5, 0.7, 0.5, 0.3] {
            let segment_samples = warpbench::fit::segment_samples(segment_s).unwrap();
            let stats = StudyStats::<Planar>::of_study(&study, segment_samples).unwrap();
            for test in Test::ALL {
                for (s, r) in [(0, 1), (1, 0)] {
                    let mut req = request(&study, segment_s);
                    req.subject = study.subjects[s].id.clone();
                    req.recording = study.subjects[s].recordings[r].name.clone();
                    req.test = test;
                    req.model = Model::ALL[(s + r + sweep) % 4];
                    let refit = refitter.refit(&req).unwrap();
                    let expected = PerModel::from_fn(|m| {
                        protocol::fit_unit(&study, &stats, test, (s, r), m, false).unwrap()
                    });
                    assert_eq!(
                        refit.recording_mappings, expected,
                        "{test} {s} {r} {segment_s}"
                    );
                    let own = PerModel::from_fn(|m| {
                        eval::fit_subject(&study, &stats, s, m, false).unwrap()
                    });
                    assert_eq!(refit.subject_mappings, own);
                    let warps = refitter.study_warps(&req).unwrap();
                    for (i, warp) in warps.model_mappings.iter().enumerate() {
                        let fitted =
                            eval::fit_subject(&study, &stats, i, req.model, false).unwrap();
                        assert_eq!(warp.as_ref(), Some(&fitted));
                    }
                }
            }
            let validation = refitter.validation(&request(&study, segment_s)).unwrap();
            let options = eval::ValidateOptions {
                segment_s,
                ..Default::default()
            };
            let (mut expected, _) = eval::validate::<Planar>(&study, None, &options).unwrap();
            // The window's validation carries the warp verdicts, computed once.
            expected.warp_verdicts = Some(eval::uncertainty::warp_verdicts(
                &expected,
                &warpbench::live::refit::LIVE_BOOTSTRAP,
            ));
            assert_eq!(*validation, expected);
        }
    }
    // The cache holds at most its bound of (trim, segment length) grids.
    let mut cache = StatsCache::<Planar>::default();
    let trim = request(&study, 0.5).trim_key();
    for n in 10..10 + StatsCache::<Planar>::GRIDS + 5 {
        let whole = cache.study((trim, n), &study).unwrap();
        assert_eq!(
            whole.total,
            StudyStats::<Planar>::of_study(&study, n).unwrap().total
        );
    }
    assert_eq!(cache.len(), StatsCache::<Planar>::GRIDS);
}

/// The Uncertainty toggle: the worker answers the views, then the selected
/// subject's bootstrap, then every other subject's; each equals the
/// library's bootstrap of that subject on the same statistics, at the
/// workbench's nodes; the panel gets the selected subject's.
#[test]
fn the_uncertainty_toggle_bootstraps_the_subject_then_the_others() {
    use warpbench::eval::uncertainty::subject_uncertainty;
    use warpbench::eval::{EvalSpace, StudyStats};
    use warpbench::fit::Planar;
    use warpbench::live::dims::AnyUncertainty;
    use warpbench::live::refit::LIVE_BOOTSTRAP;
    let dir = tempfile::tempdir().unwrap();
    simulated_folder(
        dir.path(),
        2,
        &["s01_m1_v1", "s01_m2_v1", "s02_m1_v1", "s02_m2_v1"],
    );
    let (worker, study) = loaded_worker(dir.path());
    let mut on = request(&study, 0.5);
    on.uncertainty = true;
    worker.send(Job::Refit {
        generation: 1,
        request: on.clone(),
    });
    let mut order = Vec::new();
    let mut bootstraps = Vec::new();
    loop {
        match worker.outcomes.recv_timeout(WAIT).unwrap() {
            Outcome::Refit { .. } => order.push("views"),
            Outcome::Uncertainty { result, .. } => {
                let AnyUncertainty::Planar(u) = result.unwrap() else {
                    panic!("a 2-D study's bootstrap")
                };
                order.push(if u.subject == on.subject {
                    "subject"
                } else {
                    "other"
                });
                bootstraps.push(u);
            }
            Outcome::StudyWarps { .. } => order.push("warps"),
            Outcome::Validation { .. } => order.push("validation"),
            _ => panic!("no other outcome"),
        }
        if order.len() == 5 {
            break;
        }
    }
    // The other subjects' bootstraps last: they delay neither a view nor
    // the study-wide numbers.
    assert_eq!(order, ["views", "subject", "warps", "validation", "other"]);
    let stats = StudyStats::<Planar>::of_study(&study, 60).unwrap();
    let nodes = Planar::ellipse_nodes();
    assert_eq!(nodes.len(), 11 * 9, "the 1 m × 0.8 m grid at 10 cm");
    for u in &bootstraps {
        let s = study
            .subjects
            .iter()
            .position(|s| s.id == u.subject)
            .unwrap();
        let expected = subject_uncertainty::<Planar>(
            &study.subjects[s],
            &stats.subjects[s],
            60,
            false,
            &LIVE_BOOTSTRAP,
            &nodes,
        )
        .unwrap();
        assert_eq!(*u.models, expected, "subject {}", u.subject);
    }
    // The workbench shows the selected subject's, and drops it with the toggle off.
    let mut settings = folder_settings(dir.path());
    settings.uncertainty = true;
    let mut wb = Workbench::new(settings, || {}).unwrap();
    assert!(wb.wait_idle(WAIT));
    let shown = wb
        .uncertainty
        .clone()
        .expect("the subject's bootstrap arrived");
    assert_eq!(shown.request().subject, wb.panel.settings.subject);
    // The other subject's bootstrap comes after the validation, in the
    // background of the views: wait for it.
    let mut logged = 0;
    let start = std::time::Instant::now();
    while logged < 2 && start.elapsed() < WAIT {
        wb.poll();
        logged += wb.take_to_log().uncertainty.len();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert_eq!(logged, 2, "both subjects' ellipses to log");
    wb.panel.settings.uncertainty = false;
    wb.handle(vec![warpbench::gui::panel::PanelAction::Refit]);
    assert!(wb.wait_idle(WAIT));
    assert!(wb.uncertainty.is_none());
    assert!(wb.take_to_log().uncertainty.is_empty());
}

/// The panel's Uncertainty checkbox, clicked: the selected model's
/// parameters with their intervals and the subject's warp verdict appear.
#[test]
fn the_uncertainty_checkbox_shows_intervals_and_the_verdict() {
    let dir = tempfile::tempdir().unwrap();
    simulated_folder(
        dir.path(),
        2,
        &["s01_m1_v1", "s01_m2_v1", "s02_m1_v1", "s02_m2_v1"],
    );
    let mut harness = workbench_harness(folder_settings(dir.path()));
    settle(&mut harness);
    assert!(
        harness
            .query_by_label_contains("Is the warp real?")
            .is_none()
    );
    harness
        .get_by_label_contains("Uncertainty (95 % bootstrap)")
        .click();
    harness.run_steps(2);
    settle(&mut harness);
    assert!(harness.state().panel.settings.uncertainty);
    assert!(
        harness
            .query_by_label_contains("95 % bootstrap intervals")
            .is_some()
    );
    // The variable similarity's twelve plane coefficients, each with its
    // interval, named without the unit their values show.
    assert!(harness.query_by_label("theta_a").is_some());
    assert!(harness.query_by_label("offset_y_c").is_some());
    assert!(harness.query_by_label("theta_a_rad_per_m").is_none());
    assert!(harness.query_by_label("Is the warp real?").is_some());
    assert!(
        harness
            .query_by_label_contains("subject 01: the variable similarity's held-out error")
            .is_some()
    );
}

/// The Teleoperate tab's robot chooser: a remembered arm from its URDF is
/// driven once chosen (its joints in the loop, the settings remembering it
/// first), a description that cannot be read is shown and the arm driven
/// stays, and the built-in PR2 comes back.
#[test]
fn the_robot_chooser_drives_an_arm_from_its_urdf_and_survives_a_bad_one() {
    use warpbench::gui::settings::RobotSetting;
    use warpbench::robot::choice::Robot;
    let dir = tempfile::tempdir().unwrap();
    simulated_folder(dir.path(), 1, &["s01_m1_v1", "s01_m2_v1"]);
    let urdf = dir.path().join("planar_pr2.urdf");
    std::fs::write(&urdf, crate::robot_loops::planar_pr2_urdf()).unwrap();
    let written = RobotSetting {
        urdf: urdf.clone(),
        ..Default::default()
    };
    let broken = RobotSetting {
        urdf: dir.path().join("gone.urdf"),
        ..Default::default()
    };
    let mut harness = workbench_harness(Settings {
        recent_robots: vec![written.clone(), broken.clone()],
        ..folder_settings(dir.path())
    });
    settle(&mut harness);
    harness.get_by_label("Teleoperate").click();
    harness.run_steps(3);
    assert_eq!(harness.state().teleop.robot(), &Robot::BuiltinPr2);

    harness.get_by_label("Robot").click();
    harness.run_steps(2);
    harness.get_by_label("planar_pr2.urdf").click();
    harness.run_steps(3);
    match harness.state().teleop.robot() {
        Robot::Chain(chain) => assert_eq!(chain.robot_name, "planar_pr2"),
        Robot::BuiltinPr2 => panic!("the chosen arm is driven"),
    }
    let settings = &harness.state().panel.settings;
    assert_eq!(settings.robot.as_ref(), Some(&written));
    assert_eq!(settings.recent_robots[0], written);

    harness.get_by_label("Robot").click();
    harness.run_steps(2);
    harness.get_by_label("gone.urdf").click();
    harness.run_steps(3);
    assert!(
        harness
            .query_by_label_contains("gone.urdf: cannot read")
            .is_some(),
        "the error is shown"
    );
    assert!(matches!(harness.state().teleop.robot(), Robot::Chain(_)));
    assert_eq!(
        harness.state().panel.settings.robot.as_ref(),
        Some(&written)
    );

    harness.get_by_label("Robot").click();
    harness.run_steps(2);
    harness.get_by_label("the built-in PR2").click();
    harness.run_steps(3);
    assert_eq!(harness.state().teleop.robot(), &Robot::BuiltinPr2);
    assert_eq!(harness.state().panel.settings.robot, None);
}
