//! Validation and statistics against independent implementations.

use warpbench::eval::{self, stats};
use warpbench::fit::{Mapping, Model, PerModel, Point, Similarity};
use warpbench::io::mcap::{Compression, write_session};
use warpbench::sim::{self, SimOptions};

use crate::support::{arg, assert_close, data_path, stderr, warpbench};

/// scipy.stats.studentized_range.sf (tests/reference/stats_reference.py).
#[test]
fn studentized_range_matches_scipy() {
    for (q, k, df, expected) in [
        (0.5, 4.0, 24.0, 0.9844705163088711),
        (2.0, 4.0, 24.0, 0.5030457197938089),
        (3.9, 4.0, 24.0, 0.05009525685624072),
        (5.5, 4.0, 24.0, 0.003637482515160606),
        (3.0, 3.0, 10.0, 0.13498341518956258),
        (4.2, 6.0, 60.0, 0.0468041901749896),
        (1.2, 2.0, 5.0, 0.43487462709598756),
        (7.0, 4.0, 35.0, 0.00010615964015903145),
        // Few error df and large q: where R's interval lengths lose digits.
        (8.30383857096378, 4.0, 6.0, 0.004369846106373254),
        (12.0, 4.0, 6.0, 0.0006085706716644212),
        (2.0, 4.0, 3.0, 0.5685837015341626),
    ] {
        let p = stats::studentized_range_survival(q, k, df);
        assert!(
            (p - expected).abs() <= 1e-9,
            "q {q}, k {k}, df {df}: {p} vs {expected}"
        );
    }
}

/// scipy.stats.f.sf.
#[test]
fn f_distribution_matches_scipy() {
    for (x, d1, d2, expected) in [
        (1.58, 3.0, 24.0, 0.22019230173753043),
        (26.96, 3.0, 24.0, 7.377799950866534e-08),
        (4.76, 3.0, 35.0, 0.006918109309016845),
        (0.3, 2.0, 7.0, 0.7498865550474875),
    ] {
        assert_close(stats::f_survival(x, d1, d2), expected, 1e-9);
    }
}

/// statsmodels AnovaRM on a 5 subjects × 4 models table.
#[test]
fn anova_matches_statsmodels() {
    let table = [
        [0.041, 0.024, 0.022, 0.019],
        [0.036, 0.027, 0.025, 0.024],
        [0.052, 0.031, 0.030, 0.026],
        [0.047, 0.030, 0.028, 0.031],
        [0.039, 0.022, 0.021, 0.020],
    ]
    .map(PerModel);
    let a = stats::anova_two_way(&table).unwrap();
    assert_eq!((a.df_model, a.df_error), (3, 12));
    assert_close(a.f, 60.56743002544526, 1e-9);
    assert_close(a.p, 1.6131795010865426e-07, 1e-7);
    assert_eq!(a.tukey.len(), 6);
    assert_eq!(
        (a.tukey[0].a, a.tukey[0].b),
        (Model::Traditional, Model::Similarity)
    );
    assert!(a.tukey[0].significant && a.tukey[0].diff_m > 0.0);
    assert_eq!(
        stats::anova_two_way(&table[..1]),
        Err(stats::StatsError::TooSmall { subjects: 1 })
    );
    let mut with_nan = table;
    with_nan[2][Model::Affine] = f64::NAN;
    assert_eq!(
        stats::anova_two_way(&with_nan),
        Err(stats::StatsError::NonFinite)
    );
}

#[test]
fn median_by_selection_is_numpys_median() {
    let mut odd = [5.0, 1.0, 4.0, 2.0, 3.0];
    assert_eq!(eval::metric::median_by_selection(&mut odd), 3.0);
    let mut even = [5.0, 1.0, 4.0, 2.0, 3.0, 10.0];
    assert_eq!(eval::metric::median_by_selection(&mut even), 3.5);
}

#[test]
fn centred_error_ignores_translation_and_measures_the_rest() {
    let human: Vec<Point> = crate::support::lissajous(500, 0.2);
    let truth = Similarity::new(1.2, 0.3, [0.1, 0.0], false);
    let robot: Vec<Point> = human.iter().map(|&h| truth.apply(h)).collect();
    let pairs = warpbench::fit::Pairs::contiguous(human, robot).unwrap();
    let shifted = Mapping::Similarity(Similarity::new(
        truth.scale,
        truth.theta_rad(),
        [5.0, -3.0],
        false,
    ));
    let mut scratch = eval::metric::Scratch::default();
    assert!(eval::metric::centred_median_error(&shifted, pairs.as_ref(), &mut scratch) < 1e-12);
    // A 10 % scale error: each centred distance is 0.1·c·‖h − h̄‖.
    let scaled = Mapping::Similarity(Similarity::new(
        1.2 * 1.1,
        truth.theta_rad(),
        truth.offset_m,
        false,
    ));
    let h_mean = pairs
        .human_m
        .iter()
        .fold(nalgebra::Vector2::zeros(), |a, p| a + p.coords)
        / 500.0;
    let mut expected: Vec<f64> = pairs
        .human_m
        .iter()
        .map(|h| 0.12 * (h.coords - h_mean).norm())
        .collect();
    let expected = eval::metric::median_by_selection(&mut expected);
    assert_close(
        eval::metric::centred_median_error(&scaled, pairs.as_ref(), &mut scratch),
        expected,
        1e-9,
    );
}

/// `validate --json` on a study the code was not tuned on (seed 31, three
/// subjects, two recordings each) against `tests/reference/validate_reference.py`,
/// a plain numpy/scipy/statsmodels implementation of docs/design.md §2, whose
/// output is `tests/data/validate_reference_seed31.json`.
#[test]
fn validate_json_matches_the_independent_implementation() {
    let dir = tempfile::tempdir().unwrap();
    let options = SimOptions {
        seed: 31,
        subjects: 3,
    };
    let simulator = sim::Simulator::new(options);
    let names = [
        "s01_m2_v1",
        "s01_m6_v2",
        "s02_m1_v2",
        "s02_m4_v1",
        "s03_m3_v1",
        "s03_m7_v2",
    ];
    for planned in sim::plan(&options)
        .iter()
        .filter(|p| names.contains(&p.name.as_str()))
    {
        let session = simulator.recording(planned);
        write_session(
            &dir.path().join(format!("{}.mcap", planned.name)),
            &session,
            Compression::Zstd,
        )
        .unwrap();
    }
    let truth = serde_json::to_string(&sim::truth(&options)).unwrap();
    std::fs::write(dir.path().join("truth.json"), truth).unwrap();

    let output = warpbench(["validate", "--json", "--study", arg(dir.path())]);
    assert!(output.status.success(), "{}", stderr(&output));
    let mut ours: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    // The trims are the run's settings, not a number the reference computes
    // (`validate_json_carries_each_recordings_trims` checks them).
    assert!(ours.as_object_mut().unwrap().remove("trims").is_some());
    let reference: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(data_path("validate_reference_seed31.json")).unwrap(),
    )
    .unwrap();
    let mut compared = 0;
    compare(&reference, &ours, "", &mut compared);
    assert!(compared > 150, "compared {compared} numbers");

    // The readable table: Fig. 4's errors in mm and one sentence per test.
    let output = warpbench(["validate", "--study", arg(dir.path())]);
    let table = String::from_utf8_lossy(&output.stdout);
    let traditional_mm = reference["tests"][0]["mean_error_m"]["01"]["traditional"]
        .as_f64()
        .unwrap()
        * 1000.0;
    assert!(traditional_mm > 1.0);
    for needle in [
        "Validation errors, mm",
        "Test 1 (trained and validated on the same recording)",
        "F(3,6) = ",
        "η² = ",
        "Recovery of the true warp",
    ] {
        assert!(table.contains(needle), "{needle:?} not in\n{table}");
    }
    assert_eq!(
        table
            .lines()
            .filter(|l| l.starts_with("Test ") && l.contains("F(3,6)"))
            .count(),
        4,
        "{table}"
    );
}

/// Same keys, same strings and booleans, numbers within 1e-6 relative.
fn compare(
    reference: &serde_json::Value,
    ours: &serde_json::Value,
    path: &str,
    compared: &mut usize,
) {
    use serde_json::Value;
    match (reference, ours) {
        (Value::Object(a), Value::Object(b)) => {
            let (ka, kb): (Vec<_>, Vec<_>) = (a.keys().collect(), b.keys().collect());
            assert_eq!(ka, kb, "keys at {path}");
            for (k, v) in a {
                compare(v, &b[k], &format!("{path}/{k}"), compared);
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            assert_eq!(a.len(), b.len(), "length at {path}");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                compare(x, y, &format!("{path}[{i}]"), compared);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-6 * x.abs() + 1e-12,
                "{path}: reference {x}, ours {y}"
            );
            *compared += 1;
        }
        (x, y) => assert_eq!(x, y, "at {path}"),
    }
}

#[test]
fn a_single_subject_validates_tests_1_to_3_and_says_why_not_test_4() {
    let study = data_path("python_sessions");
    let output = warpbench(["validate", "--json", "--study", arg(&study)]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let tests: Vec<u64> = json["tests"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["test"].as_u64().unwrap())
        .collect();
    assert_eq!(tests, [1, 2, 3]);
    for test in json["tests"].as_array().unwrap() {
        assert!(test["anova"].is_null(), "one subject, no ANOVA: {test}");
        assert_eq!(test["mean_error_m"].as_object().unwrap().len(), 1);
    }
    let skipped = json["skipped"].as_array().unwrap();
    assert_eq!(skipped.len(), 4, "{skipped:?}");
    assert_eq!(skipped[3]["test"], 4);
    assert!(skipped[3].get("statistic").is_none());
    assert!(
        skipped[3]["reason"]
            .as_str()
            .unwrap()
            .contains("the study has one subject"),
        "{skipped:?}"
    );
    for (entry, test) in skipped[..3].iter().zip(1..) {
        assert_eq!(
            (entry["test"].as_u64(), entry["statistic"].as_str()),
            (Some(test), Some("anova"))
        );
    }

    // The table says the same in words, with no standard error for one subject.
    let output = warpbench(["validate", "--study", arg(&study)]);
    assert!(output.status.success(), "{}", stderr(&output));
    let table = String::from_utf8_lossy(&output.stdout);
    assert!(
        table.contains("Test 4     -   not run (see below)"),
        "{table}"
    );
    assert!(
        table.contains(
            "Test 4 not run: the study has one subject; test 4 trains on the other subjects"
        ),
        "{table}"
    );
    let test1 = table.lines().find(|l| l.starts_with("Test 1 ")).unwrap();
    assert!(
        !test1.contains('±'),
        "one subject has no standard error: {test1}"
    );
}

/// The one-test-one-model path (the GUI's refit) gives exactly the numbers of the full validation.
#[test]
fn run_one_agrees_with_the_full_validation() {
    let options = SimOptions {
        seed: 5,
        subjects: 2,
    };
    let study = warpbench::demo::demo_study::<warpbench::fit::Planar>(
        &options,
        &Default::default(),
        &warpbench::progress::NoProgress,
    )
    .unwrap()
    .study;
    assert_eq!(study.subjects.len(), 2);
    let (validation, _) =
        eval::validate::<warpbench::fit::Planar>(&study, None, &Default::default()).unwrap();
    let stats = eval::StudyStats::new(&study, 60).unwrap();
    for test in eval::Test::ALL {
        for model in Model::ALL {
            let one = eval::protocol::run_one(&study, &stats, test, model, false, true).unwrap();
            for (subject, results) in study.subjects.iter().zip(&one) {
                for (recording, (mapping, error)) in subject.recordings.iter().zip(results) {
                    assert_eq!(mapping.model(), model);
                    assert_eq!(
                        *error,
                        validation.test(test).unwrap().recording_errors_m[&recording.name][model],
                        "{test:?} {model}"
                    );
                }
            }
        }
    }
}

/// The demo study of `subjects` subjects (seed 5).
fn demo(subjects: usize) -> warpbench::study::Study {
    let options = SimOptions { seed: 5, subjects };
    warpbench::demo::demo_study::<warpbench::fit::Planar>(
        &options,
        &Default::default(),
        &warpbench::progress::NoProgress,
    )
    .unwrap()
    .study
}

/// `study` with only the first `keep` recordings of each subject.
fn first_recordings(study: &warpbench::study::Study, keep: usize) -> warpbench::study::Study {
    warpbench::study::Study {
        subjects: study
            .subjects
            .iter()
            .map(|s| warpbench::study::Subject {
                id: s.id.clone(),
                recordings: s.recordings[..keep].to_vec(),
            })
            .collect(),
    }
}

/// One recording per subject: tests 1, 2 and 4 run, test 3 is skipped with
/// its reason. Tests 1 and 2 of a recording do not depend on the others, so
/// their errors equal the full study's bit for bit; test 4's equal the
/// protocol's one-test path on the same study.
#[test]
fn one_recording_subjects_validate_tests_1_2_and_4_and_skip_test_3() {
    let full = demo(3);
    let pilot = first_recordings(&full, 1);
    let (all, _) =
        eval::validate::<warpbench::fit::Planar>(&full, None, &Default::default()).unwrap();
    let (partial, _) =
        eval::validate::<warpbench::fit::Planar>(&pilot, None, &Default::default()).unwrap();
    let ran: Vec<u8> = partial.tests.iter().map(|r| r.test.number()).collect();
    assert_eq!(ran, [1, 2, 4]);
    assert_eq!(partial.skipped.len(), 1, "{:?}", partial.skipped);
    let skipped = &partial.skipped[0];
    assert!(skipped.is_whole_test() && skipped.test == eval::Test::OtherRecordings);
    assert!(
        skipped
            .reason
            .contains("needs a second recording per subject"),
        "{}",
        skipped.reason
    );
    assert_eq!(partial.why_not(eval::Test::OtherRecordings), Some(skipped));
    for test in [eval::Test::SameRecording, eval::Test::SplitRecording] {
        let (mine, theirs) = (partial.test(test).unwrap(), all.test(test).unwrap());
        assert_eq!(mine.recording_errors_m.len(), 3);
        for (name, errors) in &mine.recording_errors_m {
            assert_eq!(errors, &theirs.recording_errors_m[name], "{test} {name}");
        }
        // One recording a subject: its mean is that recording's error.
        for (subject, means) in &mine.mean_error_m {
            let name = &pilot.subject(subject).unwrap().recordings[0].name;
            assert_eq!(means, &mine.recording_errors_m[name]);
        }
        assert_eq!(mine.anova.as_ref().unwrap().df_error, 6);
    }
    let stats = eval::StudyStats::new(&pilot, 60).unwrap();
    let test4 = partial.test(eval::Test::OtherSubjects).unwrap();
    for model in Model::ALL {
        let one = eval::protocol::run_one(
            &pilot,
            &stats,
            eval::Test::OtherSubjects,
            model,
            false,
            true,
        )
        .unwrap();
        for (subject, results) in pilot.subjects.iter().zip(&one) {
            assert_eq!(test4.mean_error_m[&subject.id][model], results[0].1);
        }
    }
    // The JSON keeps its schema and lists what was skipped.
    let json = serde_json::to_value(&partial).unwrap();
    assert_eq!(json["tests"].as_array().unwrap().len(), 3);
    assert_eq!(
        json["skipped"],
        serde_json::json!([{"test": 3, "reason": skipped.reason}])
    );
}

/// One subject: tests 1–3 run (test 3 as in the full study: it trains on the
/// subject's own recordings), test 4 and every ANOVA are skipped with reasons.
#[test]
fn one_subject_skips_test_4_and_the_anova() {
    let full = demo(2);
    let alone = warpbench::study::Study {
        subjects: vec![full.subjects[0].clone()],
    };
    let (all, _) =
        eval::validate::<warpbench::fit::Planar>(&full, None, &Default::default()).unwrap();
    let (one, _) =
        eval::validate::<warpbench::fit::Planar>(&alone, None, &Default::default()).unwrap();
    let ran: Vec<u8> = one.tests.iter().map(|r| r.test.number()).collect();
    assert_eq!(ran, [1, 2, 3]);
    for report in &one.tests {
        assert!(report.anova.is_none());
        let theirs = all.test(report.test).unwrap();
        for (name, errors) in &report.recording_errors_m {
            assert_eq!(
                errors, &theirs.recording_errors_m[name],
                "{} {name}",
                report.test
            );
        }
    }
    let whole: Vec<u8> = one
        .skipped
        .iter()
        .filter(|s| s.is_whole_test())
        .map(|s| s.test.number())
        .collect();
    assert_eq!(whole, [4]);
    let statistics: Vec<u8> = one
        .skipped
        .iter()
        .filter(|s| s.statistic == Some("anova"))
        .map(|s| s.test.number())
        .collect();
    assert_eq!(statistics, [1, 2, 3]);
    let text = eval::report_text(&one);
    assert!(
        text.contains("Test 4 not run: the study has one subject; test 4 trains on the other subjects and needs a second subject."),
        "{text}"
    );
}

/// A subject with one recording among others: test 3 runs on the others,
/// leaves that subject out and names it; the rest of the study is unchanged.
#[test]
fn a_one_recording_subject_is_left_out_of_test_3_only() {
    let full = demo(3);
    let mut mixed = full.clone();
    mixed.subjects[1].recordings.truncate(1);
    let (partial, _) =
        eval::validate::<warpbench::fit::Planar>(&mixed, None, &Default::default()).unwrap();
    assert_eq!(partial.tests.len(), 4);
    let test3 = partial.test(eval::Test::OtherRecordings).unwrap();
    let subjects: Vec<&String> = test3.mean_error_m.keys().collect();
    assert_eq!(subjects, ["01", "03"]);
    assert_eq!(partial.skipped.len(), 1);
    let skipped = &partial.skipped[0];
    assert_eq!(
        (
            skipped.test,
            skipped.subject.as_deref(),
            skipped.recording.as_deref()
        ),
        (eval::Test::OtherRecordings, Some("02"), None)
    );
    assert_eq!(
        skipped.sentence(),
        "Test 3 leaves out subject 02: subject 02 has one recording; test 3 trains on the \
         subject's other recordings and needs a second recording per subject."
    );
    // Test 3's ANOVA is over the two subjects it ran on.
    assert_eq!(test3.anova.as_ref().unwrap().df_error, 3);
}

#[test]
fn a_study_without_recordings_is_an_error() {
    let empty = warpbench::study::Study { subjects: vec![] };
    let error =
        eval::validate::<warpbench::fit::Planar>(&empty, None, &Default::default()).unwrap_err();
    assert!(
        error.to_string().contains("no validation test can run"),
        "{error}"
    );
}

/// `validate --json` carries the trims: the rule, the set trims and each
/// recording's applied ones — the set trims for every recording under
/// `fixed`, and under `auto` the library's `trims_for` of the recording's
/// length (a short pilot recording shortened, saying so).
#[test]
fn validate_json_carries_each_recordings_trims() {
    use warpbench::prep::{PrepOptions, TrimRule};
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let run = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["validate", "--study", arg(&sessions), "--json"];
        args.extend_from_slice(extra);
        let out = warpbench(args);
        assert!(out.status.success(), "{}", stderr(&out));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let fixed = run(&["--trim-start-s", "5"]);
    let trims = &fixed["trims"];
    assert_eq!(trims["rule"], "fixed");
    assert_eq!(trims["trim_start_s"], 5.0);
    let recordings = trims["recordings"].as_object().unwrap();
    assert_eq!(recordings.len(), 2);
    for (name, t) in recordings {
        assert_eq!(t["start_s"], 5.0, "{name}");
        assert_eq!(t["end_s"], 2.0, "{name}");
        assert_eq!(t["shortened"], false, "{name}");
    }
    // Trims longer than half of every recording: the auto rule shortens each.
    let auto = run(&[
        "--trim",
        "auto",
        "--trim-start-s",
        "40",
        "--trim-end-s",
        "10",
    ]);
    let study = warpbench::io::study_folder::load_study(
        &sessions,
        &Default::default(),
        &warpbench::progress::NoProgress,
    )
    .unwrap()
    .study;
    let prep = PrepOptions::with_trims(40.0, 10.0).with_rule(TrimRule::Auto);
    for recording in study.recordings() {
        let expected = prep.trims_for(recording.prepared.duration_s());
        let t = &auto["trims"]["recordings"][&recording.name];
        assert!(expected.shortened, "{}", recording.name);
        assert_eq!(t["shortened"], true);
        assert!((t["start_s"].as_f64().unwrap() - expected.start_s).abs() < 1e-12);
        assert!((t["end_s"].as_f64().unwrap() - expected.end_s).abs() < 1e-12);
    }
}

/// After a move of the segment length alone, the validation that takes the
/// linear models' errors from the earlier length's is the validation
/// computed anew, number for number; and it does take them (a tampered
/// earlier validation shows through), computing only the variable
/// similarity's.
#[test]
fn a_segment_move_reuses_the_linear_models_errors_and_changes_nothing() {
    let study = demo(3);
    let options = |segment_s| eval::ValidateOptions {
        segment_s,
        ..eval::ValidateOptions::default()
    };
    let (earlier, _) =
        eval::validate::<warpbench::fit::Planar>(&study, None, &options(1.5)).unwrap();
    let (fresh, _) = eval::validate::<warpbench::fit::Planar>(&study, None, &options(2.5)).unwrap();
    let (reused, _) = eval::validate_after_segment_move::<warpbench::fit::Planar>(
        &study,
        &options(2.5),
        None,
        &earlier,
    )
    .unwrap();
    assert_eq!(reused, fresh);
    // The segment length did move the variable similarity.
    let t1 = |v: &eval::Validation| v.test(eval::Test::SameRecording).unwrap().clone();
    let some_recording = t1(&fresh).recording_errors_m.keys().next().unwrap().clone();
    assert_ne!(
        t1(&earlier).recording_errors_m[&some_recording][Model::VariableSimilarity],
        t1(&fresh).recording_errors_m[&some_recording][Model::VariableSimilarity]
    );

    let mut tampered = earlier.clone();
    for report in &mut tampered.tests {
        for errors in report.recording_errors_m.values_mut() {
            errors[Model::Affine] += 1.0;
            errors[Model::VariableSimilarity] += 1.0;
        }
    }
    let (shown, _) = eval::validate_after_segment_move::<warpbench::fit::Planar>(
        &study,
        &options(2.5),
        None,
        &tampered,
    )
    .unwrap();
    for (got, want) in shown.tests.iter().zip(&fresh.tests) {
        for (name, errors) in &got.recording_errors_m {
            let want = want.recording_errors_m[name];
            assert_eq!(errors[Model::Affine], want[Model::Affine] + 1.0, "{name}");
            assert_eq!(errors[Model::Similarity], want[Model::Similarity], "{name}");
            assert_eq!(
                errors[Model::VariableSimilarity],
                want[Model::VariableSimilarity],
                "{name}"
            );
        }
    }
}
