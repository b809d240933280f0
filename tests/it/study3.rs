//! The 3-D study end to end (docs/design.md §2.1): the PR2's arm in space, the
//! 3-D subjects, `simulate --dims 3` → `validate --dims 3`.

use proptest::prelude::*;
use warpbench::fit::Point3;
use warpbench::robot::spatial::{self as pr2_spatial, LIMITS_RAD};
use warpbench::sim::spatial::truth3;
use warpbench::sim::{SimOptions, spatial};

use crate::support::{arg, simulated_study3, stderr, warpbench};

#[test]
fn the_arm_at_zero_points_forward_at_full_length() {
    let p = pr2_spatial::forward_kinematics([0.0, 0.0, 0.0]);
    assert!(
        (p - Point3::new(0.0, pr2_spatial::ARM_M, 0.0)).norm() < 1e-12,
        "{p}"
    );
    // Lift positive is down (URDF); pan positive turns to the left (−X).
    assert!(pr2_spatial::forward_kinematics([0.0, 0.5, 0.0]).z < 0.0);
    assert!(pr2_spatial::forward_kinematics([0.5, 0.0, 0.0]).x < 0.0);
    // A hand out of reach is flagged and goes to the nearest stretch.
    let (_, clamped) = pr2_spatial::inverse_kinematics(Point3::new(0.0, 2.0, 0.0));
    assert!(clamped);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Inverse kinematics undoes forward kinematics inside the joint limits,
    /// and always stays inside them.
    #[test]
    fn inverse_kinematics_inverts_forward_kinematics(
        pan in LIMITS_RAD[0][0]..LIMITS_RAD[0][1],
        lift in LIMITS_RAD[1][0]..LIMITS_RAD[1][1],
        elbow in LIMITS_RAD[2][0]..-0.05,
        target in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
    ) {
        let q = [pan, lift, elbow];
        let p = pr2_spatial::forward_kinematics(q);
        let (back, clamped) = pr2_spatial::inverse_kinematics(p);
        prop_assert!(!clamped, "{q:?} → {p} flagged");
        prop_assert!((pr2_spatial::forward_kinematics(back) - p).norm() < 1e-9);
        let (any, _) = pr2_spatial::inverse_kinematics(Point3::new(target.0, target.1, target.2));
        for (angle, [lower, upper]) in any.iter().zip(LIMITS_RAD) {
            prop_assert!((lower..=upper).contains(angle));
        }
    }

    /// The truth is the subject's perception inverted: `W(D(r)) = r`.
    #[test]
    fn the_true_warp_inverts_the_subjects_perception(
        seed in any::<u64>(), x in -0.1f64..0.4, y in 0.35f64..0.75, z in -0.25f64..0.1,
    ) {
        let options = SimOptions { seed, subjects: 1 };
        let truth = truth3(&options);
        let subject = &truth.subjects["01"].params;
        let r = Point3::new(x, y, z);
        let back = subject.true_mapping3(subject.perceive3(r));
        prop_assert!((back - r).norm() < 1e-9, "{r} → {back}");
    }
}

#[test]
fn the_3d_plan_has_three_planes_and_only_curved_motions() {
    let plan = warpbench::sim::plan_motions(
        &SimOptions {
            seed: 1,
            subjects: 1,
        },
        &spatial::motions(),
    );
    let names: Vec<&str> = plan.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "s01_mh5_v1",
            "s01_mh5_v2",
            "s01_mh6_v1",
            "s01_mh6_v2",
            "s01_ml5_v1",
            "s01_ml5_v2",
            "s01_ml6_v1",
            "s01_ml6_v2",
            "s01_mv5_v1",
            "s01_mv5_v2",
            "s01_mv6_v1",
            "s01_mv6_v2"
        ]
    );
}

/// Every waypoint of every 3-D motion, in its plane, is reached without
/// clamping and inside each URDF joint limit by what `PATH_SCALE` and
/// `LOW_Z_M` promise (0.3 rad; 0.12 rad in the low plane), and sits in its plane.
#[test]
fn every_3d_path_point_is_reachable_well_inside_the_joint_limits() {
    let plan = warpbench::sim::plan_motions(
        &SimOptions {
            seed: 1,
            subjects: 1,
        },
        &spatial::motions(),
    );
    for planned in plan.iter().filter(|p| p.viewing == 1) {
        let id = &planned.motion.id;
        for &[x, y] in &planned.motion.waypoints_m {
            let p = spatial::embed(id, warpbench::fit::Point::new(x, y));
            let expected_plane = match id.as_bytes()[0] {
                b'h' => (p.z - spatial::HORIZONTAL_Z_M).abs(),
                b'l' => (p.z - spatial::LOW_Z_M).abs(),
                _ => (p.y - spatial::VERTICAL_Y_M).abs(),
            };
            assert!(expected_plane < 1e-12, "{id}: {p}");
            let (q, clamped) = pr2_spatial::inverse_kinematics(p);
            assert!(!clamped, "{id}: {p} out of reach");
            let margin = if id.starts_with('l') { 0.12 } else { 0.3 };
            for (j, &[lo, hi]) in pr2_spatial::LIMITS_RAD.iter().enumerate() {
                assert!(
                    q[j] >= lo + margin && q[j] <= hi - margin,
                    "{id}: joint {j} at {} rad, limits {lo}..{hi}",
                    q[j]
                );
            }
        }
    }
}

#[test]
fn simulate_and_validate_in_3d() {
    let dir = tempfile::tempdir().unwrap();
    let study = simulated_study3(dir.path());
    // The sessions carry z: the horizontal plane's robot hand stays at its height.
    let session = warpbench::io::mcap::read_session(&study.join("s01_mh5_v1.mcap")).unwrap();
    let z = spatial::HORIZONTAL_Z_M;
    assert!(session.robot.iter().all(|p| (p.z_m - z).abs() < 0.01));
    assert!(session.human.iter().any(|p| p.z_m != 0.0));

    let out = warpbench(["validate", "--dims", "3", "--json", "--study", arg(&study)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(value["segment_s"], 3.0);
    assert_eq!(value["tests"].as_array().unwrap().len(), 4);
    let recovery = value["recovery_mm"].as_object().unwrap();
    assert_eq!(recovery.len(), 2);
    for (subject, models) in recovery {
        for (model, rms) in models.as_object().unwrap() {
            let rms = rms.as_f64().unwrap();
            assert!(rms.is_finite() && rms > 0.0, "{subject} {model}: {rms} mm");
            // Every model recovers the warp to within the subjects' drift
            // (49–82 mm here). Seen from above, subject 01's vertical figure
            // eights aligned half a period off and its variable similarity
            // missed by 363 mm.
            assert!(rms < 120.0, "{subject} {model}: {rms} mm");
        }
    }
    let test1 = &value["tests"][0]["mean_error_m"]["01"];
    assert!(test1["affine"].as_f64().unwrap() < 0.06, "{test1}");

    // `fit --study --dims 3`: subject 01's recordings combined, as the library fits them.
    let out = warpbench([
        "fit",
        "--dims",
        "3",
        "--study",
        arg(&study),
        "--subject",
        "01",
        "--model",
        "similarity",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json = String::from_utf8(out.stdout).unwrap();
    let from_cli = warpbench::fit::spatial::Mapping3::from_json(&json).unwrap();
    let loaded = warpbench::io::study_folder::load_study_as::<Point3>(
        &study,
        &Default::default(),
        &warpbench::progress::NoProgress,
    )
    .unwrap();
    // Each recording aligns where the subject started: the motion capture
    // leads the robot by 3–6 s and the subject lags it by 0.2–0.5 s (the
    // simulator's ranges), so the offset is 3.2–6.5 s of 120 Hz samples.
    // The vertical planes' paths are aligned in the frontal plane; seen from
    // above they are lines, and s01_mv6_v1/v2 and s02_mv5_v1 aligned 6–12 s off.
    for recording in loaded.study.subjects.iter().flat_map(|s| &s.recordings) {
        let offset = recording.prepared.alignment.offset_samples;
        if recording.name.contains("_mv") {
            assert!(
                (384..=780).contains(&offset),
                "{}: offset {offset} samples",
                recording.name
            );
        }
    }
    // `inspect --dims 3` reports the library's offsets and the plane each was
    // found in; `inspect` sees every recording from above, and the horizontal
    // ones align there exactly as in 3-D.
    let inspect = |dims: &str| {
        let out = warpbench(["inspect", "--json", "--dims", dims, "--study", arg(&study)]);
        assert!(out.status.success(), "{}", stderr(&out));
        let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        value["recordings"].as_object().unwrap().clone()
    };
    let (rows3, rows2) = (inspect("3"), inspect("2"));
    assert_eq!(rows3.len(), loaded.study.recordings().count());
    for recording in loaded.study.recordings() {
        let (row3, row2) = (&rows3[&recording.name], &rows2[&recording.name]);
        let offset = recording.prepared.alignment.offset_samples;
        assert_eq!(row3["offset_samples"], offset, "{}", recording.name);
        assert_eq!(row2["alignment_plane"], "horizontal", "{}", recording.name);
        let vertical = recording.name.contains("_mv");
        let plane = if vertical { "frontal" } else { "horizontal" };
        assert_eq!(row3["alignment_plane"], plane, "{}", recording.name);
        if !vertical {
            assert_eq!(row2["offset_samples"], offset, "{}", recording.name);
        }
    }
    let n = warpbench::fit::segment_samples(warpbench::fit::DEFAULT_SEGMENT_3D_S).unwrap();
    let stats: warpbench::fit::FitStats<warpbench::fit::Spatial> = loaded.study.subjects[0]
        .recordings
        .iter()
        .map(|r| warpbench::fit::FitStats::from_pairs(r.prepared.pairs.as_ref(), n).unwrap())
        .sum();
    let direct = warpbench::fit::spatial::fit3(
        warpbench::fit::Model::Similarity,
        &stats,
        &Default::default(),
    )
    .unwrap();
    assert_eq!(from_cli, direct);

    // In 2-D the same folder validates in the plane and says why there is no recovery.
    let out = warpbench(["validate", "--study", arg(&study)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("recovery needs --dims 3"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_planar_study_under_dims_3_works_and_says_so_once() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("study");
    let out = warpbench([
        "simulate",
        "--subjects",
        "2",
        "--no-joint-states",
        "--out",
        arg(&study),
        "--only",
        "s01_m5_v1",
        "s01_m6_v1",
        "s02_m5_v1",
        "s02_m6_v1",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = warpbench(["validate", "--dims", "3", "--json", "--study", arg(&study)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let message = stderr(&out);
    assert_eq!(
        message.matches("every session's z is 0").count(),
        1,
        "{message}"
    );
    assert!(message.contains("--dims 2"), "{message}");
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(value.get("recovery_mm").is_none());
}

/// `log --dims 3`: 3-D paths (the robot's at the horizontal plane's height)
/// and 3-D warp lattices, a file the official CLI verifies.
#[cfg(feature = "rerun")]
#[test]
fn log_dims_3_writes_3d_entities_rerun_verifies() {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::LogMsg;

    let dir = tempfile::tempdir().unwrap();
    let study = simulated_study3(dir.path());
    let rrd = dir.path().join("study3.rrd");
    let out = warpbench([
        "log",
        "--dims",
        "3",
        "--study",
        arg(&study),
        "--rrd",
        arg(&rrd),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let bytes = std::fs::read(&rrd).unwrap();
    let msgs: Vec<LogMsg> = DecoderApp::decode_lazy(bytes.as_slice())
        .collect::<Result<_, _>>()
        .expect("the .rrd decodes");
    let chunks = crate::rerun_log::recording_chunks(msgs);
    let positions = |path: &str| -> Vec<[f32; 3]> {
        let component = rerun::Points3D::descriptor_positions().component;
        chunks[path]
            .iter()
            .flat_map(|c| c.iter_component::<rerun::components::Position3D>(component))
            .flat_map(|batch| {
                batch
                    .iter()
                    .map(|p| [p.x(), p.y(), p.z()])
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let robot = positions("subject/01/s01_mh5_v1/robot");
    assert!(robot.len() > 100);
    let z = spatial::HORIZONTAL_Z_M as f32;
    assert!(
        robot.iter().all(|p| (p[2] - z).abs() < 0.01),
        "{:?}",
        &robot[..3]
    );
    // The vertical plane's robot moves in z.
    let vertical = positions("subject/02/s02_mv6_v1/robot");
    let (lo, hi) = vertical.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        (lo.min(p[2]), hi.max(p[2]))
    });
    assert!(hi - lo > 0.1, "{lo}..{hi}");
    let strips = rerun::LineStrips3D::descriptor_strips().component;
    for path in [
        "subject/01/warp/original",
        "subject/01/warp/variable_similarity",
    ] {
        let lines: usize = chunks[path]
            .iter()
            .flat_map(|c| c.iter_component::<rerun::components::LineStrip3D>(strips))
            .map(|batch| batch.len())
            .sum();
        assert_eq!(
            lines,
            warpbench::viz::rerun_spatial::lattice_lines().len(),
            "{path}"
        );
    }
    assert!(chunks.contains_key("subject/01/s01_mv5_v2/error/affine"));
    assert!(chunks.contains_key("study/errors"));

    crate::support::rrd_verifies(&rrd, "the 3-D study");
}

/// The 3-D figures' projections: a slice at height z sends the grid vertex
/// (x, y) to the (x, y) of f(x, y, z); the side view at x sends (y, z) to
/// the (y, z) of f(x, y, z). An affine map with nine distinct entries
/// catches any swapped axis.
#[cfg(feature = "figures")]
#[test]
fn the_3d_figure_slices_and_side_view_project_the_warp_onto_their_planes() {
    use warpbench::fit::grid::{Grid, GridSpec};
    use warpbench::fit::spatial::Mapping3;
    use warpbench::viz::figures::{side_warp, slice_warp};
    let m = [[1.1, 0.2, -0.3], [0.05, 0.9, 0.4], [-0.15, 0.25, 1.3]];
    let g = [0.01, -0.02, 0.03];
    let mapping = Mapping3::from_json(&format!(
        r#"{{"model":"affine","dims":3,"matrix":{m:?},"offset_m":{g:?}}}"#
    ))
    .unwrap();
    let image = |h: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|k| (0..3).map(|j| h[j] * m[j][k]).sum::<f64>() + g[k])
    };
    let grid = Grid::regular(&GridSpec {
        x_min_m: -0.2,
        x_max_m: 0.3,
        y_min_m: 0.1,
        y_max_m: 0.5,
        pitch_m: 0.1,
        vertices_per_pitch: 2,
    })
    .unwrap();
    let (z, x) = (0.3, -0.15);
    let slice = slice_warp(&grid, &mapping, z);
    let side = side_warp(&grid, &mapping, x);
    for ((line, s_line), side_line) in grid.lines.iter().zip(&slice.lines).zip(&side.lines) {
        for ((p, s), q) in line.iter().zip(s_line).zip(side_line) {
            let above = image([p.x, p.y, z]);
            assert!((s.x - above[0]).abs() < 1e-12 && (s.y - above[1]).abs() < 1e-12);
            let beside = image([x, p.x, p.y]);
            assert!((q.x - beside[1]).abs() < 1e-12 && (q.y - beside[2]).abs() < 1e-12);
        }
    }
}

/// `figure --dims 3`: Table I and Figs. 9–11 as slices plus a side view
/// (four panels a mapping); the 2-D-only figures are refused by name and
/// nothing is written for them.
#[cfg(feature = "figures")]
#[test]
fn figure_dims_3_draws_table_i_and_figs_9_to_11_as_slices_and_a_side_view() {
    let dir = tempfile::tempdir().unwrap();
    let study = simulated_study3(dir.path());
    let out = dir.path().join("figures");
    let output = warpbench([
        "figure",
        "--dims",
        "3",
        "--study",
        arg(&study),
        "--figure",
        "all",
        "--out",
        &format!("{}/", out.display()),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let mut written: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    assert_eq!(written.len(), 12, "{written:?}");
    let table1 = std::fs::read_to_string(out.join("table1.svg")).unwrap();
    assert_eq!(table1.matches("class=\"panel\"").count(), 16);
    for model in ["Traditional", "Similarity", "Affine", "Variable similarity"] {
        assert!(
            table1.contains(&format!("data-panel=\"{model}/side\"")),
            "{model}"
        );
    }
    let fig11 = std::fs::read_to_string(out.join("fig11.svg")).unwrap();
    assert_eq!(fig11.matches("class=\"panel\"").count(), 8);
    assert!(fig11.contains("data-panel=\"Subject 02/side\""));
    assert!(fig11.contains("grid/variable_similarity"));

    let fig4 = dir.path().join("fig4.svg");
    let output = warpbench([
        "figure",
        "--dims",
        "3",
        "--study",
        arg(&study),
        "--figure",
        "fig4",
        "--out",
        arg(&fig4),
    ]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("drawn of 2-D studies only"),
        "{}",
        stderr(&output)
    );
    assert!(!fig4.exists());
}
