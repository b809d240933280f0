//! The teleoperation loop: commands within reach are reached exactly by the
//! inverse kinematics and closely by the 1 kHz controller; commands out of
//! reach or past a joint limit are flagged and land inside the limits.

use proptest::prelude::*;
use warpbench::fit::{Mapping, Point};
use warpbench::robot::planar as pr2;
use warpbench::robot::planar::{ELBOW_LIMITS_RAD, SHOULDER_LIMITS_RAD, reachable_joints};
use warpbench::teleop::drive;

fn within(q: f64, [lo, hi]: [f64; 2]) -> bool {
    q >= lo - 1e-12 && q <= hi + 1e-12
}

proptest! {
    /// Whatever is commanded, the joints are inside the URDF limits; an
    /// unflagged command is reached exactly; a flagged one was out of the
    /// arm's annulus or needed a joint past its limit.
    #[test]
    fn every_command_gives_joints_inside_the_limits(x in -1.5f64..1.5, y in -1.5f64..1.5) {
        let command = Point::new(x, y);
        let ([q1, q2], clamped) = reachable_joints(command);
        prop_assert!(within(q2, ELBOW_LIMITS_RAD), "elbow {q2}");
        let q1_ok = within(q1, SHOULDER_LIMITS_RAD);
        prop_assert!(q1_ok, "shoulder {q1}");
        let reached = pr2::forward_kinematics([q1, q2]);
        let r = command.coords.norm();
        let in_annulus = r > pr2::UPPER_ARM_M - pr2::FOREARM_M && r < pr2::ARM_M;
        if clamped {
            let needs_limit = pr2::inverse_kinematics(command).is_some_and(|[a, b]| {
                let a = (a - SHOULDER_LIMITS_RAD[0]).rem_euclid(std::f64::consts::TAU)
                    + SHOULDER_LIMITS_RAD[0];
                !within(a, SHOULDER_LIMITS_RAD) || !within(b, ELBOW_LIMITS_RAD)
            });
            prop_assert!(!in_annulus || needs_limit, "{command} flagged without cause");
        } else {
            prop_assert!((reached - command).norm() < 1e-9, "{command} → {reached}");
        }
    }
}

#[test]
fn a_command_too_far_goes_to_the_edge_of_reach_along_its_direction() {
    let ([q1, q2], clamped) = reachable_joints(Point::new(0.0, 2.0));
    assert!(clamped);
    let reached = pr2::forward_kinematics([q1, q2]);
    assert!(
        (reached - Point::new(0.0, pr2::ARM_M)).norm() < 1e-5,
        "{reached}"
    );
}

#[test]
fn a_command_behind_the_shoulder_is_flagged_and_stays_inside_the_limits() {
    let ([q1, q2], clamped) = reachable_joints(Point::new(-0.1, -0.5));
    assert!(clamped);
    assert!(within(q1, SHOULDER_LIMITS_RAD) && within(q2, ELBOW_LIMITS_RAD));
}

#[test]
fn the_controller_follows_a_slow_circle_and_the_offset_is_applied() {
    let mapping = Mapping::from_json(
        r#"{"model":"similarity","scale":1.0,"theta_rad":0.0,"offset_m":[0.05,0.0]}"#,
    )
    .unwrap();
    // A 0.1 m circle about (0.05, 0.5) once in 5 s, 120 Hz.
    let human: Vec<Point> = (0..600)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 600.0;
            Point::new(0.1 * a.cos(), 0.5 + 0.1 * a.sin())
        })
        .collect();
    let steps = drive(&mapping, &human, 120.0);
    assert_eq!(steps.len(), 600);
    for (step, h) in steps.iter().zip(&human) {
        assert_eq!(step.commanded_m, Point::new(h.x + 0.05, h.y));
        assert!(!step.clamped, "{step:?}");
    }
    // After the first second, the hand tracks within 5 mm.
    let worst = steps[120..]
        .iter()
        .map(|s| (s.reached_m - s.commanded_m).norm())
        .fold(0.0, f64::max);
    assert!(worst < 0.005, "worst tracking error {worst} m");
    assert!(worst > 0.0, "a real controller lags");
}

#[test]
fn commands_out_of_reach_are_flagged_and_the_hand_stays_in_reach() {
    let mapping = Mapping::from_json(
        r#"{"model":"similarity","scale":3.0,"theta_rad":0.0,"offset_m":[0.0,0.0]}"#,
    )
    .unwrap();
    // Commands from 0.6 m ahead (the elbow well inside its limit) to 1.3 m.
    let human: Vec<Point> = (0..240)
        .map(|i| Point::new(0.0, 0.2 + 0.002 * i as f64))
        .collect();
    let steps = drive(&mapping, &human, 120.0);
    // 3 × 0.274 m = 0.821 m: beyond that the command is out of reach, and only there.
    let flagged = steps.iter().filter(|s| s.clamped).count();
    assert!(flagged > 0 && flagged < steps.len(), "{flagged}");
    for s in &steps {
        assert_eq!(
            s.clamped,
            s.commanded_m.coords.norm() >= pr2::ARM_M * (1.0 - 1e-12),
            "{s:?}"
        );
        assert!(s.reached_m.coords.norm() <= pr2::ARM_M + 1e-3, "{s:?}");
    }
}

/// `warpbench teleop --json` on the sample sessions: every model's replay,
/// its tracking error within a few millimetres of the validation error of
/// the same recording and test (the controller lags a little, the arm
/// seldom clamps), and an unknown recording named with the valid ones.
#[test]
fn teleop_replays_a_recording_under_every_model() {
    use crate::support::{arg, stderr, warpbench};
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let first = std::fs::read_dir(&sessions)
        .unwrap()
        .filter_map(|e| {
            let path = e.unwrap().path();
            (path.extension()? == "mcap")
                .then(|| path.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .min()
        .unwrap();
    let out = warpbench([
        "teleop",
        "--study",
        arg(&sessions),
        "--recording",
        &first,
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(value["recording"], first.as_str());
    assert_eq!(value["test"], 1);
    let models = value["models"].as_object().unwrap();
    assert_eq!(models.len(), 4);
    for (model, m) in models {
        let tracking = m["tracking_error_m"]["median"].as_f64().unwrap();
        let p95 = m["tracking_error_m"]["p95"].as_f64().unwrap();
        let validation = m["validation_error_m"].as_f64().unwrap();
        let clamped = m["clamped_fraction"].as_f64().unwrap();
        assert!(tracking > 0.0 && tracking <= p95, "{model}: {m}");
        assert!((tracking - validation).abs() < 0.01, "{model}: {m}");
        // Measured 0–5.3 % here (the traditional map sends the line's ends past reach).
        assert!((0.0..0.2).contains(&clamped), "{model}: {m}");
        assert!(
            m["peak_joint_speed_rad_s"][0].as_f64().unwrap() > 0.0,
            "{model}: {m}"
        );
    }
    let out = warpbench(["teleop", "--study", arg(&sessions), "--recording", "nope"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("no such recording") && stderr(&out).contains(&first),
        "{}",
        stderr(&out)
    );
    // The demo's 126 recordings: a few named, the count, where the rest are.
    let out = warpbench(["teleop", "--recording", "nope"]);
    assert!(!out.status.success());
    let message = stderr(&out);
    assert!(
        message.contains("s01_m1_v1")
            && message.contains("(126 in all; `warpbench inspect` lists them)"),
        "{message}"
    );
    assert!(message.len() < 300, "{message}");
}

/// `teleop` without `--recording`: every recording of a two-subject study;
/// the per-subject validation errors beside the tracking errors are exactly
/// `validate`'s test-1 table, the tracking errors close to them, and the
/// statistics `validate`'s two-way ANOVA with its six Tukey pairs.
#[test]
fn teleop_of_a_study_reports_per_subject_means_and_the_statistics() {
    use crate::support::{arg, stderr, warpbench};
    let dir = tempfile::tempdir().unwrap();
    crate::support::two_subject_study(dir.path());
    let out = warpbench(["teleop", "--study", arg(dir.path()), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let teleop: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let out = warpbench(["validate", "--study", arg(dir.path()), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let validate: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let table = validate["tests"][0]["mean_error_m"].as_object().unwrap();
    assert_eq!(table.len(), 2);
    for (subject, per_model) in table {
        for (model, expected) in per_model.as_object().unwrap() {
            let expected = expected.as_f64().unwrap();
            let beside = teleop["mean_validation_error_m"][subject][model]
                .as_f64()
                .unwrap();
            assert!((beside - expected).abs() < 1e-12, "{subject} {model}");
            let tracking = teleop["mean_centred_tracking_error_m"][subject][model]
                .as_f64()
                .unwrap();
            assert!(
                (tracking - expected).abs() < 0.01,
                "{subject} {model}: {tracking} vs {expected}"
            );
        }
    }
    assert_eq!(teleop["anova"]["df_model"], 3);
    assert_eq!(teleop["anova"]["tukey"].as_array().unwrap().len(), 6);
}

/// `teleop --test 2`: the arm is driven through the whole recording, and
/// the tracking is measured where test 2 validates — the second half —
/// so it stands beside `validate`'s error of the same samples.
#[test]
fn teleop_under_test_2_measures_the_second_half() {
    use crate::support::{arg, stderr, warpbench};
    use warpbench::eval::{StudyStats, Test, protocol};
    use warpbench::fit::Model;
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let study = crate::support::sample_study();
    let recording = &study.subjects[0].recordings[0];
    let out = warpbench([
        "teleop",
        "--study",
        arg(&sessions),
        "--recording",
        &recording.name,
        "--model",
        "affine",
        "--test",
        "2",
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let reported = &value["models"]["affine"];

    let stats = StudyStats::new(
        &study,
        warpbench::fit::segment_samples(warpbench::fit::DEFAULT_SEGMENT_S).unwrap(),
    )
    .unwrap();
    let mapping = protocol::fit_unit(
        &study,
        &stats,
        Test::SplitRecording,
        (0, 0),
        Model::Affine,
        false,
    )
    .unwrap();
    let pairs = recording.prepared.pairs.as_ref();
    let steps = warpbench::teleop::drive(&mapping, pairs.human_m, warpbench::SAMPLE_RATE_HZ);
    let half = pairs.len() / 2;
    let expected = warpbench::teleop::Tracking::of(&steps[half..], &pairs.robot_m[half..]);
    let whole = warpbench::teleop::Tracking::of(&steps, pairs.robot_m);
    let median = |key: &str| reported[key]["median"].as_f64().unwrap();
    assert_eq!(median("tracking_error_m"), expected.tracking_error_m.median);
    assert_eq!(
        median("centred_tracking_error_m"),
        expected.centred_tracking_error_m.median
    );
    assert_ne!(
        median("centred_tracking_error_m"),
        whole.centred_tracking_error_m.median,
        "the second half, not the whole recording"
    );
    let validation = reported["validation_error_m"].as_f64().unwrap();
    assert!(
        (median("centred_tracking_error_m") - validation).abs() < 0.005,
        "{reported}"
    );
}
