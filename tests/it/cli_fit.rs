//! `warpbench fit` end to end: the binary, its output and its errors.

use std::path::Path;

use warpbench::fit::{self, FitOptions, Mapping, Model};

use crate::support::{assert_close, csv_stats, data_path, stderr, warpbench};

#[test]
fn fit_prints_the_mapping_json_of_the_core() {
    let pairs = data_path("variable_pairs.csv");
    for model in Model::ALL {
        let mut args = vec![
            "fit",
            "--pairs",
            pairs.to_str().unwrap(),
            "--model",
            model.name(),
        ];
        if model == Model::Traditional {
            args.extend(["--human-arm-m", "0.62", "--robot-arm-m", "0.821"]);
        }
        let output = warpbench(&args);
        assert!(output.status.success(), "{model}: {}", stderr(&output));
        let printed = Mapping::from_json(std::str::from_utf8(&output.stdout).unwrap()).unwrap();
        assert_eq!(printed.model(), model);
        let options = FitOptions {
            arms: Some(fit::ArmLengths::new(0.62, 0.821).unwrap()),
            ..FitOptions::default()
        };
        let direct = fit::fit(model, &csv_stats("variable_pairs.csv", 60), &options).unwrap();
        assert_eq!(printed, direct, "{model}");
    }
}

#[test]
fn mapping_json_has_the_documented_keys() {
    let pairs = data_path("similarity_pairs.csv");
    let keys = |model: &str, extra: &[&str]| -> Vec<String> {
        let mut args = vec!["fit", "--pairs", pairs.to_str().unwrap(), "--model", model];
        args.extend(extra);
        let output = warpbench(&args);
        assert!(output.status.success(), "{}", stderr(&output));
        let value: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        assert_eq!(value["model"], model);
        let mut keys: Vec<String> = value.as_object().unwrap().keys().cloned().collect();
        keys.sort();
        keys
    };
    assert_eq!(
        keys("similarity", &[]),
        ["model", "offset_m", "scale", "theta_rad"]
    );
    assert_eq!(keys("affine", &[]), ["matrix", "model", "offset_m"]);
    assert_eq!(
        keys(
            "traditional",
            &["--human-arm-m", "0.6", "--robot-arm-m", "0.8"]
        ),
        ["model", "offset_m", "scale"]
    );
    assert_eq!(
        keys("variable_similarity", &[]),
        ["model", "planes", "segments"]
    );
}

#[test]
fn segment_length_option_changes_the_segments() {
    let pairs = data_path("variable_pairs.csv");
    let out = tempfile::tempdir().unwrap();
    let file = out.path().join("mapping.json");
    let output = warpbench([
        "fit",
        "--pairs",
        pairs.to_str().unwrap(),
        "--model",
        "variable_similarity",
        "--segment-s",
        "1.0",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(
        output.stdout.is_empty(),
        "--out writes the file, not stdout"
    );
    let Mapping::VariableSimilarity(v) =
        Mapping::from_json(&std::fs::read_to_string(&file).unwrap()).unwrap()
    else {
        panic!("not a variable similarity")
    };
    assert_eq!(v.segments, 35);
    assert_close(v.planes.theta_rad[0], -0.2737037295347472, 1e-9);
}

/// Runs `fit` on `csv` and expects a failure whose message has every `needle`,
/// with no output file left behind.
fn expect_failure(csv: &str, extra: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("pairs.csv");
    std::fs::write(&input, csv).unwrap();
    let out = dir.path().join("out.json");
    let mut args = vec![
        "fit",
        "--pairs",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    if !extra.contains(&"--model") {
        args.extend(["--model", "similarity"]);
    }
    args.extend(extra);
    let output = warpbench(&args);
    let message = stderr(&output);
    assert!(!output.status.success(), "expected a failure for {csv:?}");
    assert!(!message.contains("panicked"), "{message}");
    assert!(
        message.contains("pairs.csv"),
        "the message names the file: {message}"
    );
    for needle in needles {
        assert!(message.contains(needle), "{needle:?} not in {message:?}");
    }
    assert!(!Path::new(&out).exists(), "no output on failure");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no temporary file left"
    );
}

const HEADER: &str = "recording,human_x_m,human_y_m,robot_x_m,robot_y_m\n";

#[test]
fn bad_csvs_name_the_file_line_and_column() {
    let rows = "a,0.0,0.0,0.1,0.2\na,0.1,0.0,0.2,0.2\na,0.0,0.1,0.1,0.3\n";
    expect_failure(
        &rows.replace("a,", ""),
        &[],
        &["missing column", "human_x_m"],
    );
    expect_failure(
        "recording,human_x_m,human_y_m,robot_x_m\na,1,2,3\n",
        &[],
        &["robot_y_m"],
    );
    expect_failure(
        &format!("{HEADER}a,0.0,0.0,0.1,0.2\na,0.1,0.0,zero,0.2\n"),
        &[],
        &["line 3", "robot_x_m", "zero", "not a number"],
    );
    expect_failure(
        &format!("{HEADER}a,0.0,0.0,0.1,0.2\na,0.1,NaN,0.1,0.2\na,0.2,0.0,0.1,0.2\n"),
        &[],
        &["line 3", "human_y_m", "not finite"],
    );
    expect_failure(
        &format!("{HEADER}a,0.0,0.0,0.1,0.2\na,0.1,inf,0.1,0.2\na,0.2,0.0,0.1,0.2\n"),
        &[],
        &["line 3", "human_y_m"],
    );
    expect_failure(
        &format!("{HEADER}a,0.0,0.0,0.1,0.2\n"),
        &[],
        &["1 data rows", "at least 3"],
    );
    expect_failure(HEADER, &[], &["0 data rows"]);
    expect_failure("", &[], &["missing column"]);
    expect_failure(
        &format!("{HEADER}a,0.0,0.0,0.1,0.2\na,0.1,0.0,0.1\n"),
        &[],
        &["line 3"],
    );
    expect_failure(
        &format!("{HEADER}{rows}b,0.5,0.5,0.5,0.5\na,0.3,0.3,0.3,0.3\n"),
        &[],
        &["line 6", "not contiguous", "\"a\""],
    );
    expect_failure(
        &format!("{HEADER}a,0.1,0.1,0.0,0.0\na,0.1,0.1,0.1,0.0\na,0.1,0.1,0.0,0.1\n"),
        &[],
        &["human points are equal"],
    );
    expect_failure(
        &format!("{HEADER}{rows}"),
        &["--model", "variable_similarity"],
        &["no usable segment"],
    );
}

#[test]
fn missing_file_and_unknown_model() {
    let output = warpbench([
        "fit",
        "--pairs",
        "/nonexistent/pairs.csv",
        "--model",
        "affine",
    ]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("/nonexistent/pairs.csv"),
        "{}",
        stderr(&output)
    );
    // Each cause of the chain once (the reader's message already names the
    // OS error that is also its source).
    assert_eq!(
        stderr(&output).matches("No such file or directory").count(),
        1,
        "{}",
        stderr(&output)
    );

    let pairs = data_path("similarity_pairs.csv");
    let output = warpbench([
        "fit",
        "--pairs",
        pairs.to_str().unwrap(),
        "--model",
        "spline",
    ]);
    assert_eq!(output.status.code(), Some(2), "a usage error");
    assert!(
        stderr(&output).contains("variable_similarity"),
        "{}",
        stderr(&output)
    );

    let output = warpbench([
        "fit",
        "--pairs",
        pairs.to_str().unwrap(),
        "--model",
        "affine",
        "--segment-s",
        "0",
    ]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("--segment-s: segment length 0 s: must be in 0.05..=5 s"),
        "{}",
        stderr(&output)
    );

    let output = warpbench([
        "fit",
        "--pairs",
        pairs.to_str().unwrap(),
        "--model",
        "traditional",
    ]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("--human-arm-m"),
        "{}",
        stderr(&output)
    );
    let output = warpbench([
        "fit",
        "--pairs",
        pairs.to_str().unwrap(),
        "--model",
        "traditional",
        "--human-arm-m=-1",
        "--robot-arm-m",
        "0.8",
    ]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("human arm length"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn fit_on_a_study_subject_combines_its_recordings() {
    let sessions = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let loaded = warpbench::io::study_folder::load_study(
        &sessions,
        &Default::default(),
        &warpbench::progress::NoProgress,
    )
    .unwrap();
    let subject = loaded.study.subject("01").unwrap();
    assert_eq!(subject.recordings.len(), 2);
    let stats: fit::FitStats = subject
        .recordings
        .iter()
        .map(|r| fit::FitStats::from_pairs(r.prepared.pairs.as_ref(), 60).unwrap())
        .sum();
    let arms = fit::ArmLengths::new(subject.recordings[0].meta.human_arm_m, 0.821).unwrap();
    for model in Model::ALL {
        let output = warpbench([
            "fit",
            "--study",
            sessions.to_str().unwrap(),
            "--subject",
            "01",
            "--model",
            model.name(),
        ]);
        assert!(output.status.success(), "{model}: {}", stderr(&output));
        let printed = Mapping::from_json(std::str::from_utf8(&output.stdout).unwrap()).unwrap();
        let options = FitOptions {
            arms: Some(arms),
            ..FitOptions::default()
        };
        assert_eq!(
            printed,
            fit::fit(model, &stats, &options).unwrap(),
            "{model}"
        );
    }
    let output = warpbench([
        "fit",
        "--study",
        sessions.to_str().unwrap(),
        "--subject",
        "99",
        "--model",
        "affine",
    ]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("no subject \"99\"") && stderr(&output).contains("01"),
        "{}",
        stderr(&output)
    );
    let output = warpbench(["fit", "--model", "affine"]);
    assert_eq!(
        output.status.code(),
        Some(2),
        "neither --pairs nor --study: a usage error"
    );
}
