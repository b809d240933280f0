//! `fit --ci`, `validate --ci` and `validate --retest` on the command line:
//! deterministic under a seed, readable by `apply`, clear on bad input.

use serde_json::Value;

use super::support::{arg, lissajous, stderr, warpbench};

/// `validate` on the built-in demo with `extra`, its stdout as JSON.
fn validate_json(extra: &[&str]) -> (String, Value) {
    let mut args = vec!["validate", "--json"];
    args.extend_from_slice(extra);
    let out = warpbench(&args);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let json = serde_json::from_str(&text).unwrap();
    (text, json)
}

#[test]
fn validate_ci_is_the_same_under_a_seed_and_changes_with_it() {
    let ci = ["--ci", "--resamples", "120"];
    let (first, json) = validate_json(&ci);
    let (second, _) = validate_json(&ci);
    assert_eq!(first, second, "the same seed gives byte-identical JSON");
    let (other, _) = validate_json(&[&ci[..], &["--seed", "7"]].concat());
    assert_ne!(first, other, "another seed draws other resamples");

    let (plain, plain_json) = validate_json(&[]);
    assert!(plain_json.get("uncertainty").is_none());
    // The validation itself is untouched by --ci: the JSON without the new key.
    let mut without = json.clone();
    without.as_object_mut().unwrap().remove("uncertainty");
    assert_eq!(without, plain_json);
    // …and byte for byte: the plain JSON up to its closing brace comes first.
    let body = plain.trim_end();
    assert!(first.starts_with(body[..body.len() - 1].trim_end()));

    let u = &json["uncertainty"];
    assert_eq!(u["resamples"], 120);
    assert_eq!(u["block_s"], 2.0);
    let subjects = u["subjects"].as_object().unwrap();
    assert_eq!(subjects.len(), 9);
    for (id, models) in subjects {
        let similarity = &models["similarity"];
        let [lo, hi] = [0, 1].map(|i| similarity["ci95"]["scale"][i].as_f64().unwrap());
        let scale = similarity["mapping"]["scale"].as_f64().unwrap();
        assert!(
            lo < hi && lo > 0.5 && hi < 2.0,
            "{id}: scale interval [{lo}, {hi}]"
        );
        assert!(
            (lo - scale).abs() < 0.1 && (hi - scale).abs() < 0.1,
            "{id}: {scale}"
        );
        // Every fitted parameter of the variable similarity has its interval.
        assert_eq!(
            models["variable_similarity"]["ci95"]
                .as_object()
                .unwrap()
                .len(),
            12
        );
        assert_eq!(models["traditional"]["ci95"].as_object().unwrap().len(), 2);
    }
    // Per test and model: the mean over subjects inside its interval.
    for test in ["test1", "test2", "test3", "test4"] {
        for (model, m) in u["mean_error_m"][test].as_object().unwrap() {
            let (mean, lo, hi) = (
                m["mean"].as_f64().unwrap(),
                m["ci95"][0].as_f64().unwrap(),
                m["ci95"][1].as_f64().unwrap(),
            );
            assert!(
                lo < mean && mean < hi,
                "{test} {model}: {mean} in [{lo}, {hi}]"
            );
        }
    }
    // Is the warp real? One verdict per subject, consistent with its interval.
    let verdicts = u["warp_real"].as_object().unwrap();
    assert_eq!(verdicts.len(), 9);
    for (id, v) in verdicts {
        let lo = v["ci95_m"][0].as_f64().unwrap();
        assert_eq!(v["supported"].as_bool().unwrap(), lo > 0.0, "{id}");
        assert_eq!(v["recordings"], 14);
        assert!(
            v["sentence"]
                .as_str()
                .unwrap()
                .starts_with(&format!("subject {id}:"))
        );
    }
}

#[test]
fn the_table_says_the_intervals_and_the_verdicts() {
    let out = warpbench(["validate", "--ci", "--resamples", "60", "--retest"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "Uncertainty: 60 bootstrap resamples, blocks of 2 s",
        "Mean error over subjects",
        "Is the warp real?",
        "subject 09: the variable similarity's held-out error (test 3)",
        "Test-retest: each subject's mappings fitted on viewing 1 and on viewing 2",
        "ICC(2,1)",
    ] {
        assert!(text.contains(needle), "{needle:?} missing from:\n{text}");
    }
}

#[test]
fn retest_json_has_both_viewings_of_every_subject_and_iccs() {
    let (_, json) = validate_json(&["--retest"]);
    let retest = &json["retest"];
    assert_eq!(retest["viewings"], serde_json::json!(["1", "2"]));
    let theta = &retest["retest"]["similarity"]["theta_rad"];
    let by_subject = theta["by_subject"].as_object().unwrap();
    assert_eq!(by_subject.len(), 9);
    // The ICCs of the printed values, recomputed here, are the printed ICCs.
    let table: Vec<Vec<f64>> = by_subject
        .values()
        .map(|v| vec![v[0].as_f64().unwrap(), v[1].as_f64().unwrap()])
        .collect();
    let icc = warpbench::eval::icc::icc(&table).unwrap();
    assert!((theta["icc_2_1"].as_f64().unwrap() - icc.icc_2_1).abs() < 1e-15);
    assert!((theta["icc_3_1"].as_f64().unwrap() - icc.icc_3_1).abs() < 1e-15);
    let [lo, hi] = [0, 1].map(|i| theta["ci95_2_1"][i].as_f64().unwrap());
    assert!(lo < icc.icc_2_1 && icc.icc_2_1 < hi);
    for model in ["traditional", "similarity", "affine", "variable_similarity"] {
        assert!(
            !retest["retest"][model].as_object().unwrap().is_empty(),
            "{model}"
        );
    }
    assert_eq!(retest["left_out"], serde_json::json!([]));
}

/// A pairs CSV of one recording from a known similarity, written into `dir`.
fn pairs_csv(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("pairs.csv");
    let mut text = String::from("recording,human_x_m,human_y_m,robot_x_m,robot_y_m\n");
    for (i, h) in lissajous(3_600, 0.2).iter().enumerate() {
        let wobble = 0.002 * (i as f64 * 0.01).sin();
        let (x, y) = (
            1.1 * h.x - 0.2 * h.y + 0.1 + wobble,
            0.2 * h.x + 1.1 * h.y - wobble,
        );
        text.push_str(&format!("r1,{},{},{x},{y}\n", h.x, h.y));
    }
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn fit_ci_adds_intervals_and_the_file_still_applies() {
    let dir = tempfile::tempdir().unwrap();
    let csv = pairs_csv(dir.path());
    let fit = |extra: &[&str]| {
        let mut args = vec!["fit", "--pairs", arg(&csv), "--model", "similarity"];
        args.extend_from_slice(extra);
        let out = warpbench(&args);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        String::from_utf8(out.stdout).unwrap()
    };
    let plain = fit(&[]);
    let with_ci = fit(&["--ci", "--resamples", "200", "--seed", "3"]);
    assert_eq!(with_ci, fit(&["--ci", "--resamples", "200", "--seed", "3"]));
    let json: Value = serde_json::from_str(&with_ci).unwrap();
    let plain_json: Value = serde_json::from_str(&plain).unwrap();
    for key in ["model", "scale", "theta_rad", "offset_m"] {
        assert_eq!(json[key], plain_json[key], "{key}");
    }
    for parameter in ["scale", "theta_rad", "offset_x_m", "offset_y_m"] {
        let [lo, hi] = [0, 1].map(|i| json["ci95"][parameter][i].as_f64().unwrap());
        assert!(lo < hi, "{parameter}: [{lo}, {hi}]");
    }
    assert_eq!(json["bootstrap"]["resamples"], 200);
    assert_eq!(json["bootstrap"]["failed_resamples"], 0);

    // `apply` reads the mapping with its intervals as the plain mapping.
    let mapping = dir.path().join("m.json");
    let plain_mapping = dir.path().join("plain.json");
    std::fs::write(&mapping, &with_ci).unwrap();
    std::fs::write(&plain_mapping, &plain).unwrap();
    let apply = |m: &std::path::Path| {
        let out = super::apply::apply_stdin(&["--mapping", arg(m)], "x_m,y_m\n0.1,0.4\n0.2,0.5\n");
        assert!(out.status.success(), "{}", stderr(&out));
        out.stdout
    };
    assert_eq!(apply(&mapping), apply(&plain_mapping));
}

#[test]
fn bad_bootstrap_input_is_a_clear_error() {
    let fails = |args: &[&str], needles: &[&str]| {
        let out = warpbench(args);
        assert!(!out.status.success(), "{args:?} should fail");
        let err = stderr(&out);
        for needle in needles {
            assert!(
                err.contains(needle),
                "{args:?}: {needle:?} missing from {err}"
            );
        }
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            out.stdout.is_empty(),
            "no half output: {}",
            String::from_utf8_lossy(&out.stdout)
        );
    };
    fails(
        &["validate", "--ci", "--resamples", "0"],
        &["--resamples", "1 to 100000"],
    );
    fails(
        &["validate", "--ci", "--block-s", "0"],
        &["--block-s", "at least one 120 Hz sample"],
    );
    fails(
        &["validate", "--ci", "--block-s", "300"],
        &[
            "recording s01_",
            "longer than the recording's",
            "choose a shorter block",
        ],
    );
    fails(&["validate", "--resamples", "10"], &["--ci"]);

    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("one");
    let out = warpbench(["simulate", "--subjects", "1", "--out", arg(&study)]);
    assert!(out.status.success(), "{}", stderr(&out));
    fails(
        &["validate", "--retest", "--study", arg(&study)],
        &["test-retest needs at least 2 subjects with both viewings, got 1"],
    );
}
