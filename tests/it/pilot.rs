//! A lab's first study: short real captures from `../shared/data`, one
//! recording per subject, imported with robots that mimic them. It opens
//! with the trims that fit it (`--trim auto`), validates the tests its
//! design allows and says, in every face, why test 3 cannot run.

use std::path::{Path, PathBuf};

use crate::import::{
    BKIN_FLAGS, ROBOT_ORIGIN, SAMPLE02_FLAGS, TENNIS_FLAGS, import, mimicking_robot, shared_data,
    write_pose_bag,
};
use crate::support::{arg, stderr, warpbench};

/// One recording of the pilot: the capture, its import flags, the subject,
/// the robot's built offset (120 Hz samples), the fraction of the capture
/// it covers and its rotation, radians.
struct PilotRecording {
    capture: &'static str,
    flags: &'static [&'static str],
    subject: &'static str,
    offset: usize,
    fraction: f64,
    theta: f64,
}

/// Three systems, one recording per subject, 4–8 s of robot motion each:
/// the OptiTrack tennis serve (twice, two robots), the KINARM reach, the
/// c3d.org sample.
const PILOT: [PilotRecording; 4] = [
    PilotRecording {
        capture: "kinematics_tennis_serve.c3d",
        flags: &TENNIS_FLAGS,
        subject: "01",
        offset: 230,
        fraction: 0.35,
        theta: 0.3,
    },
    PilotRecording {
        capture: "kinematics_tennis_serve.c3d",
        flags: &TENNIS_FLAGS,
        subject: "02",
        offset: 900,
        fraction: 0.4,
        theta: -0.4,
    },
    PilotRecording {
        capture: "BKINtechnologies.c3d",
        flags: &BKIN_FLAGS,
        subject: "03",
        offset: 50,
        fraction: 0.8,
        theta: 0.5,
    },
    PilotRecording {
        capture: "sample02/pc_real.c3d",
        flags: &SAMPLE02_FLAGS,
        subject: "04",
        offset: 10,
        fraction: 0.8,
        theta: 0.1,
    },
];

/// Imports the pilot into `dir/pilot` (one `sNN_m1_v1.mcap` per subject); `None` without the shared data.
pub(crate) fn pilot_study(dir: &Path) -> Option<PathBuf> {
    let data = shared_data()?;
    let study = dir.join("pilot");
    std::fs::create_dir_all(&study).unwrap();
    let dummy = dir.join("dummy.mcap");
    write_pose_bag(
        &dummy,
        &[(1_000, [0.1, 0.4]), (2_000_000, [0.2, 0.5])],
        ROBOT_ORIGIN,
    );
    for r in &PILOT {
        let capture = data.join(r.capture);
        let scratch = dir.join("scratch.mcap");
        let human = import(&capture, &dummy, r.flags, [r.subject, "1", "1"], &scratch);
        let robot = mimicking_robot(&human, r.offset, r.fraction, r.theta);
        let bag = dir.join(format!("robot_{}.mcap", r.subject));
        write_pose_bag(&bag, &robot, ROBOT_ORIGIN);
        let out = study.join(format!("s{}_m1_v1.mcap", r.subject));
        import(&capture, &bag, r.flags, [r.subject, "1", "1"], &out);
    }
    Some(study)
}

/// `validate --json` of `study` with `flags`, or its error.
fn validate_json(study: &Path, flags: &[&str]) -> Result<serde_json::Value, String> {
    let mut args = vec!["validate", "--json", "--study", arg(study)];
    args.extend_from_slice(flags);
    let output = warpbench(&args);
    if !output.status.success() {
        return Err(stderr(&output));
    }
    Ok(serde_json::from_slice(&output.stdout).unwrap())
}

/// The subjects a test of the validation JSON ran on.
fn subjects_of(json: &serde_json::Value, test: u64) -> Vec<String> {
    json["tests"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["test"] == test)
        .map(|t| {
            t["mean_error_m"]
                .as_object()
                .unwrap()
                .keys()
                .cloned()
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_pilot_of_short_real_captures_validates_tests_1_2_and_4() {
    let dir = tempfile::tempdir().unwrap();
    let Some(study) = pilot_study(dir.path()) else {
        return;
    };
    // The paper's trims leave nothing of 1–9 s: a clear error that names the
    // file and says how to trim to fit.
    let error = validate_json(&study, &[]).unwrap_err();
    assert!(
        error.contains("s01_m1_v1.mcap") && error.contains("too short for the trim"),
        "{error}"
    );
    assert!(error.contains("--trim auto"), "{error}");

    // `--trim auto`: 10 % of each recording at each end, said by inspect.
    let output = warpbench([
        "inspect",
        "--json",
        "--trim",
        "auto",
        "--study",
        arg(&study),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let inspect: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    for (name, row) in inspect["recordings"].as_object().unwrap() {
        let duration_s = row["duration_s"].as_f64().unwrap();
        assert!(duration_s < 10.0, "{name}: a short capture");
        for key in ["trim_start_s", "trim_end_s"] {
            let trim_s = row[key].as_f64().unwrap();
            assert!(
                (trim_s - 0.1 * duration_s).abs() < 1e-12,
                "{name} {key}: {trim_s}"
            );
        }
    }

    let json = validate_json(&study, &["--trim", "auto"]).unwrap();
    let ran: Vec<u64> = json["tests"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["test"].as_u64().unwrap())
        .collect();
    assert_eq!(ran, [1, 2, 4]);
    let skipped = json["skipped"].as_array().unwrap();
    let test3: Vec<_> = skipped.iter().filter(|s| s["test"] == 3).collect();
    assert_eq!(test3.len(), 1, "{skipped:?}");
    assert!(test3[0].get("subject").is_none() && test3[0].get("statistic").is_none());
    assert!(
        test3[0]["reason"]
            .as_str()
            .unwrap()
            .contains("needs a second recording per subject"),
        "{skipped:?}"
    );
    // 1.2 s of the c3d.org sample holds one half-second segment: the
    // variable similarity cannot be fitted to it, so tests 1 and 2 leave it
    // out (each saying so) and test 4 validates it on the others' mappings.
    assert_eq!(subjects_of(&json, 1), ["01", "02", "03"]);
    // The KINARM reach's first 2 s hold too little motion (its segments move under 5 mm).
    assert_eq!(subjects_of(&json, 2), ["01", "02"]);
    assert_eq!(subjects_of(&json, 4), ["01", "02", "03", "04"]);
    for test in [1, 2] {
        let out = skipped
            .iter()
            .find(|s| s["test"] == test && s["recording"] == "s04_m1_v1")
            .unwrap_or_else(|| panic!("test {test} says why s04 is left out: {skipped:?}"));
        assert_eq!(out["subject"], "04");
        assert!(
            out["reason"]
                .as_str()
                .unwrap()
                .contains("no usable segment"),
            "{out}"
        );
    }
    for test in json["tests"].as_array().unwrap() {
        let anova = &test["anova"];
        assert!(
            anova["F"].is_number(),
            "two or more subjects: an ANOVA {test}"
        );
        let subjects = test["mean_error_m"].as_object().unwrap().len() as u64;
        assert_eq!(anova["df_error"].as_u64().unwrap(), 3 * (subjects - 1));
    }
    check_numbers_are_the_protocols(&study, &json);

    // The table says it in words.
    let output = warpbench(["validate", "--trim", "auto", "--study", arg(&study)]);
    assert!(output.status.success(), "{}", stderr(&output));
    let table = String::from_utf8_lossy(&output.stdout);
    for needle in [
        "Test 3     -   not run (see below)",
        "Test 3 not run: every subject has one recording; test 3 trains on the subject's other \
         recordings and needs a second recording per subject.",
        "Test 1 leaves out recording s04_m1_v1:",
        "Trims auto: 4 of 4 recordings (under 44 s) lose 10 % at each end",
    ] {
        assert!(table.contains(needle), "{needle:?} not in\n{table}");
    }
}

/// `log` and `figure` of the pilot: the subject whose 1.2 s do not determine a
/// variable similarity has no warps (said on stderr), the others do.
#[cfg(all(feature = "rerun", feature = "figures"))]
#[test]
fn the_pilot_logs_and_draws_the_subjects_it_can() {
    let dir = tempfile::tempdir().unwrap();
    let Some(study) = pilot_study(dir.path()) else {
        return;
    };
    let rrd = dir.path().join("pilot.rrd");
    let output = warpbench([
        "log",
        "--trim",
        "auto",
        "--study",
        arg(&study),
        "--rrd",
        arg(&rrd),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(
        message.contains(
            "no warps or mapped paths: subject 04, variable_similarity mapping: no usable segment"
        ),
        "{message}"
    );
    assert!(!message.contains("subject 01,"), "{message}");
    crate::support::rrd_verifies(&rrd, "the pilot's log");

    let svg = dir.path().join("fig11.svg");
    let output = warpbench([
        "figure",
        "--figure",
        "fig11",
        "--trim",
        "auto",
        "--study",
        arg(&study),
        "--out",
        arg(&svg),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = std::fs::read_to_string(&svg).unwrap();
    for subject in ["01", "02", "03"] {
        assert!(
            text.contains(&format!("data-panel=\"{subject}\"")),
            "subject {subject} drawn"
        );
    }
    assert!(
        !text.contains("data-panel=\"04\""),
        "subject 04 has no variable similarity"
    );
    // Fig. 7 is test 3: the design's reason, no file.
    let fig7 = dir.path().join("fig7.svg");
    let output = warpbench([
        "figure",
        "--figure",
        "fig7",
        "--trim",
        "auto",
        "--study",
        arg(&study),
        "--out",
        arg(&fig7),
    ]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains(
            "subject 01 has one recording; test 3 trains on the subject's other recordings"
        ),
        "{}",
        stderr(&output)
    );
    assert!(!fig7.exists());
}

/// Each subject's error in each test is its one recording's, from the
/// protocol's own functions on the same study: the fit of the test's
/// training statistics, the centred median error on its validation pairs.
fn check_numbers_are_the_protocols(dir: &Path, json: &serde_json::Value) {
    use warpbench::eval::{Test, protocol};
    use warpbench::fit::Model;
    let prep = warpbench::prep::PrepOptions::default().with_rule(warpbench::prep::TrimRule::Auto);
    let options = warpbench::io::study_folder::LoadOptions {
        prep,
        skip_bad: false,
        cache: None,
    };
    let study =
        warpbench::io::study_folder::load_study(dir, &options, &warpbench::progress::NoProgress)
            .unwrap()
            .study;
    let n = warpbench::fit::segment_samples(0.5).unwrap();
    let stats = protocol::StudyStats::new(&study, n).unwrap();
    let mut compared = 0;
    for report in json["tests"].as_array().unwrap() {
        let test = Test::from_number(report["test"].as_u64().unwrap() as u8).unwrap();
        for (s, subject) in study.subjects.iter().enumerate() {
            let Some(errors) = report["mean_error_m"].get(&subject.id) else {
                continue;
            };
            let recording = &subject.recordings[0];
            for model in Model::ALL {
                let mapping =
                    protocol::fit_unit(&study, &stats, test, (s, 0), model, false).unwrap();
                let mut scratch = warpbench::eval::metric::Scratch::default();
                let expected = warpbench::eval::metric::median_error(
                    &mapping,
                    protocol::validation_pairs(test, recording),
                    true,
                    &mut scratch,
                );
                assert_eq!(
                    errors[model.name()].as_f64().unwrap(),
                    expected,
                    "{test}, subject {}, {model}",
                    subject.id
                );
                compared += 1;
            }
        }
    }
    assert_eq!(compared, (3 + 2 + 4) * 4);
}

/// The window opens the folder, says the trims leave nothing and offers the
/// one click; after it, the panel shows numbers and why test 3 cannot run.
#[cfg(feature = "gui")]
#[test]
fn the_window_opens_the_pilot_with_one_click() {
    use crate::workbench::{folder_settings, settle, workbench_harness};
    use egui_kittest::kittest::Queryable;
    let dir = tempfile::tempdir().unwrap();
    let Some(study) = pilot_study(dir.path()) else {
        return;
    };
    let mut harness = workbench_harness(folder_settings(&study));
    settle(&mut harness);
    let wb = harness.state();
    assert!(wb.study.is_none());
    let error = wb
        .messages
        .load_error
        .as_deref()
        .expect("the trims leave nothing");
    assert!(error.contains("too short for the trim"), "{error}");
    assert!(wb.messages.offer_fitting_trims);

    harness
        .get_by_label(warpbench::gui::panel::FITTING_TRIMS_LABEL)
        .click();
    harness.run_steps(1);
    settle(&mut harness);
    let wb = harness.state();
    assert_eq!(wb.messages.load_error, None, "{:?}", wb.messages);
    assert!(wb.panel.settings.trim_auto);
    assert_eq!(wb.study.as_ref().unwrap().counts(), (4, 4));
    // Test 3 is not offered for a one-recording subject: the window opens on test 2.
    assert_eq!(
        wb.panel.settings.test,
        warpbench::eval::Test::SplitRecording
    );
    assert_eq!(wb.messages.refit_error, None, "{:?}", wb.messages);
    let validation = wb.validation.as_ref().expect("validated as far as it goes");
    let ran: Vec<u8> = validation.tests.iter().map(|r| r.test.number()).collect();
    assert_eq!(ran, [1, 2, 4]);
    assert!(
        harness
            .query_by_label_contains("Recording s01_m1_v1: error")
            .is_some()
    );
    assert!(
        harness
            .query_by_label_contains("Test 3 not run: every subject has one recording")
            .is_some()
    );
    assert!(
        harness
            .query_by_label_contains("trims auto: 4 of 4 recordings")
            .is_some()
    );
}

/// `serve --trim auto` of the pilot: the page's state has test 2's numbers,
/// the ANOVA and the reason test 3 cannot run.
#[cfg(feature = "web")]
#[test]
fn the_pilot_is_served_with_trims_that_fit() {
    let dir = tempfile::tempdir().unwrap();
    let Some(study) = pilot_study(dir.path()) else {
        return;
    };
    let served = crate::web::Served::start_with(&["--study", arg(&study), "--trim", "auto"]);
    let state = served.settled_state();
    assert_eq!(state["selection"]["test"], 2, "{state}");
    assert_eq!(state["selection"]["trim"], "auto");
    let by_test = state["subject_error_m"].as_object().expect("validated");
    assert_eq!(by_test.keys().collect::<Vec<_>>(), ["1", "2", "4"]);
    assert!(state["anova"]["F"].is_number(), "{state}");
    let skipped = state["skipped"].as_array().unwrap();
    let test3 = skipped
        .iter()
        .find(|s| s["test"] == 3)
        .expect("test 3 said");
    assert_eq!(
        test3["sentence"],
        "Test 3 not run: every subject has one recording; test 3 trains on the subject's other \
         recordings and needs a second recording per subject."
    );
    assert!(
        state["forbidden_tests"]["3"]
            .as_str()
            .unwrap()
            .contains("subject 01 has one recording"),
        "{state}"
    );
    // Asked for test 3, the page is told why, and nothing changes.
    let (status, answer) = served.json("POST", "/api/selection", r#"{"test":3}"#);
    assert_eq!(status, 400, "{answer}");
    assert!(
        answer.to_string().contains("subject 01 has one recording"),
        "{answer}"
    );
    let (_, after) = served.json("GET", "/api/state", "");
    assert_eq!(after["selection"]["test"], 2);
}
