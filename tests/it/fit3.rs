//! The 3-D core (docs/design.md §2.1): against an independent implementation
//! (`tests/reference/fit3_reference.py`: scikit-image's 3-D
//! SimilarityTransform, scipy's Rotation.align_vectors, numpy.linalg.lstsq,
//! a numpy variable similarity), against transforms the tests construct, on
//! planar data against the 2-D models, and on degenerate data.

use proptest::prelude::*;
use warpbench::fit::spatial::{Mapping3, Similarity3};
use warpbench::fit::{
    self, ArmLengths, FitError, FitOptions, FitStats, Mapping, Model, Pairs, Planar, Point, Point3,
    Spatial,
};
use warpbench::io::pairs_csv::read_pairs_csv_of;

use crate::support::{arg, assert_close, data_path, stderr, warpbench};

const REL: f64 = 1e-9;

fn csv_stats3(name: &str, segment_samples: usize) -> FitStats<Spatial> {
    read_pairs_csv_of::<Point3>(&data_path(name))
        .expect("reference CSV reads")
        .iter()
        .map(|r| FitStats::<Spatial>::from_pairs(r.pairs.as_ref(), segment_samples).unwrap())
        .sum()
}

fn fit_csv3(name: &str, model: Model, options: FitOptions) -> Mapping3 {
    let stats = csv_stats3(name, fit::segment_samples(0.5).unwrap());
    fit::spatial::fit3(model, &stats, &options).unwrap()
}

#[track_caller]
fn check_all(actual: &[f64], expected: &[f64], rel: f64) {
    assert_eq!(actual.len(), expected.len());
    for (a, e) in actual.iter().zip(expected) {
        assert_close(*a, *e, rel);
    }
}

#[track_caller]
fn check_similarity(m: Mapping3, scale: f64, rotation_vector: [f64; 3], offset_m: [f64; 3]) {
    let Mapping3::Similarity(s) = m else {
        panic!("not a similarity: {m:?}")
    };
    assert_close(s.scale, scale, REL);
    check_all(&s.rotation_vector_rad, &rotation_vector, REL);
    check_all(&s.offset_m, &offset_m, REL);
    assert!(!s.reflection);
}

#[track_caller]
fn check_affine(m: Mapping3, matrix: [[f64; 3]; 3], offset_m: [f64; 3]) {
    let Mapping3::Affine(a) = m else {
        panic!("not an affine map: {m:?}")
    };
    check_all(a.matrix.as_flattened(), matrix.as_flattened(), REL);
    check_all(&a.offset_m, &offset_m, REL);
}

#[test]
fn similarity3_matches_scikit_image_and_scipy() {
    let m = fit_csv3(
        "similarity3_pairs.csv",
        Model::Similarity,
        FitOptions::default(),
    );
    check_similarity(
        m,
        1.3081250106195488,
        [
            0.14846513709261216,
            -0.32206823411279145,
            0.47515494713551426,
        ],
        [
            0.0511551330236244,
            -0.12004544413997226,
            0.30119188514349937,
        ],
    );
    // scipy's Rotation.align_vectors on the centred points: the same rotation.
    let Mapping3::Similarity(s) = m else {
        unreachable!()
    };
    check_all(
        &s.rotation_vector_rad,
        &[0.1484651370926122, -0.3220682341127916, 0.47515494713551426],
        REL,
    );
}

#[test]
fn affine3_matches_numpy_lstsq() {
    check_affine(
        fit_csv3(
            "similarity3_pairs.csv",
            Model::Affine,
            FitOptions::default(),
        ),
        [
            [1.0984145228398268, 0.560755854333407, 0.4440935974768457],
            [-0.6049914232294739, 1.1490569062448401, 0.08740849392483441],
            [
                -0.34901835744411586,
                -0.28110715346553317,
                1.2311077811585553,
            ],
        ],
        [
            0.04634735798143159,
            -0.11988671232777197,
            0.30040638208183384,
        ],
    );
    check_affine(
        fit_csv3("variable3_pairs.csv", Model::Affine, FitOptions::default()),
        [
            [
                1.5464113273223492,
                -0.018872351755856602,
                0.11633577379032273,
            ],
            [
                -0.0004962194026311845,
                1.4298591214800689,
                -0.04835958370961312,
            ],
            [
                -0.08836794232633016,
                -0.03626254853431384,
                1.402000649487387,
            ],
        ],
        [
            0.004943827288128237,
            -0.09749177067207719,
            0.11926368108455583,
        ],
    );
}

#[test]
fn traditional3_matches_numpy_means() {
    let options = FitOptions {
        allow_reflection: false,
        arms: Some(ArmLengths::new(0.62, 0.821).unwrap()),
    };
    let Mapping3::Traditional(t) = fit_csv3("similarity3_pairs.csv", Model::Traditional, options)
    else {
        panic!("not traditional")
    };
    assert_close(t.scale, 1.3241935483870968, REL);
    check_all(
        &t.offset_m,
        &[
            -0.23069617635783568,
            -0.1262226388894086,
            0.39031695915900644,
        ],
        REL,
    );
}

#[test]
fn variable_similarity3_matches_the_numpy_implementation() {
    // Three recordings, one with a 2 s pause its still segments are skipped for.
    let m = fit_csv3(
        "variable3_pairs.csv",
        Model::VariableSimilarity,
        FitOptions::default(),
    );
    let Mapping3::VariableSimilarity(v) = m else {
        panic!("not a variable similarity")
    };
    assert_eq!(v.segments, 54);
    let expected: [[f64; 4]; 7] = [
        [
            -0.2577579344274051,
            0.09868410666734068,
            0.07401288867655124,
            -0.03944949204898626,
        ],
        [
            0.05158123671899622,
            0.32061337582094146,
            -0.03373191094866953,
            -0.22773706006248892,
        ],
        [
            -0.4754371289451351,
            0.07142713023938532,
            -0.12840152067848218,
            -0.005227053950181568,
        ],
        [
            0.027375267783424778,
            0.4016643547924328,
            -0.10077348158859381,
            1.2968255193149931,
        ],
        [
            -0.2294768222667402,
            -0.004596860402565767,
            -0.05448888162608021,
            0.023139952682029345,
        ],
        [
            0.06708306886201092,
            -0.22804200697878002,
            -6.735799364901693e-06,
            -0.005670957333258031,
        ],
        [
            0.17087200382994816,
            0.006802885707628048,
            -0.1300664673414059,
            0.09285229909769845,
        ],
    ];
    // Plane coefficients are differences of large sums: 1e-7 relative.
    for (row, expected) in v.planes.rows().iter().zip(expected) {
        for (a, e) in row.iter().zip(expected) {
            assert!((a - e).abs() <= 1e-7 * e.abs().max(1e-2), "{a} vs {e}");
        }
    }
    // The global similarity of all three recordings, too.
    check_similarity(
        fit_csv3(
            "variable3_pairs.csv",
            Model::Similarity,
            FitOptions::default(),
        ),
        1.4934963377216037,
        [
            -0.012487565373620033,
            -0.07039456034894509,
            -0.011105638980604779,
        ],
        [
            0.0012156714424152726,
            -0.12329796799340442,
            0.11080963921500822,
        ],
    );
}

#[test]
fn fit_dims_3_reads_the_3d_csv_and_writes_the_3d_json() {
    let csv = data_path("similarity3_pairs.csv");
    let out = warpbench([
        "fit",
        "--pairs",
        arg(&csv),
        "--dims",
        "3",
        "--model",
        "similarity",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with(r#"{"model":"similarity","dims":3,"scale":1.30812501061954"#),
        "{text}"
    );
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(value["rotation_vector_rad"].as_array().unwrap().len(), 3);
    assert_eq!(value["offset_m"].as_array().unwrap().len(), 3);
    let read = Mapping3::from_json(&text).unwrap();
    assert_eq!(read.model(), Model::Similarity);

    let out = warpbench([
        "fit",
        "--pairs",
        arg(&csv),
        "--dims",
        "3",
        "--model",
        "variable_similarity",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(value["dims"], 3);
    for plane in ["omega_x_rad", "scale", "offset_z_m"] {
        assert_eq!(
            value["planes"][plane].as_array().unwrap().len(),
            4,
            "{plane}"
        );
    }

    // A 2-D CSV under --dims 3 names the file and the missing column.
    let planar = data_path("similarity_pairs.csv");
    let out = warpbench([
        "fit",
        "--pairs",
        arg(&planar),
        "--dims",
        "3",
        "--model",
        "affine",
    ]);
    assert!(!out.status.success());
    let message = stderr(&out);
    assert!(message.contains("similarity_pairs.csv"), "{message}");
    assert!(message.contains("human_z_m"), "{message}");
    let out = warpbench([
        "fit",
        "--pairs",
        arg(&csv),
        "--dims",
        "4",
        "--model",
        "affine",
    ]);
    assert!(!out.status.success());
}

#[test]
fn a_3d_json_is_not_read_as_2d_and_dims_must_be_3() {
    let text = r#"{"model":"similarity","dims":3,"scale":1.0,"rotation_vector_rad":[0,0,0.5],"offset_m":[0,0,0]}"#;
    assert!(Mapping3::from_json(text).is_ok());
    assert!(Mapping::from_json(text).is_err());
    let two = text.replace("\"dims\":3", "\"dims\":2");
    assert!(Mapping3::from_json(&two).is_err());
    let nan = text.replace("1.0", "1e999");
    assert!(Mapping3::from_json(&nan).is_err());
}

fn rotation(v: [f64; 3]) -> nalgebra::Matrix3<f64> {
    nalgebra::Rotation3::from_scaled_axis(nalgebra::Vector3::from(v)).into_inner()
}

/// A well-spread 3-D path.
fn path3(n: usize, phase: f64) -> Vec<Point3> {
    (0..n)
        .map(|i| {
            let t = i as f64 / 120.0;
            let w = |f: f64, p: f64| (2.0 * std::f64::consts::PI * f * t + p).sin();
            Point3::new(
                0.1 + 0.2 * w(0.31, phase),
                0.45 + 0.15 * w(0.47, 2.0 * phase),
                -0.1 + 0.1 * w(0.23, 0.5 * phase + 1.0),
            )
        })
        .collect()
}

fn stats3(human: Vec<Point3>, robot: Vec<Point3>, segment_samples: usize) -> FitStats<Spatial> {
    let pairs = Pairs::contiguous(human, robot).unwrap();
    FitStats::<Spatial>::from_pairs(pairs.as_ref(), segment_samples).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// A 3-D similarity the test constructs (any rotation, including angles near π) is recovered.
    #[test]
    fn an_exact_3d_similarity_is_recovered(
        axis in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), angle in 0.0f64..3.1,
        scale in 0.3f64..3.0, offset in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
        phase in 0.0f64..6.0,
    ) {
        let axis = nalgebra::Vector3::new(axis.0, axis.1, axis.2);
        prop_assume!(axis.norm() > 0.1);
        let omega: [f64; 3] = (axis.normalize() * angle).into();
        let r = rotation(omega);
        let t = nalgebra::Vector3::new(offset.0, offset.1, offset.2);
        let human = path3(600, phase);
        let robot: Vec<Point3> = human.iter().map(|h| Point3::from(r * h.coords * scale + t)).collect();
        let stats = stats3(human.clone(), robot.clone(), 60);
        let fitted = Similarity3::fit(&stats.moments, false).unwrap();
        prop_assert!((fitted.scale - scale).abs() < 1e-9 * scale);
        let back = rotation(fitted.rotation_vector_rad);
        prop_assert!((back - r).abs().max() < 1e-9, "{back} vs {r}");
        for (h, want) in human.iter().zip(&robot).step_by(37) {
            prop_assert!((fitted.apply(*h) - want).norm() < 1e-9);
        }
        // The affine map recovers the same linear map; the variable
        // similarity's hyperplanes are constant: every segment's similarity is it.
        let Mapping3::Affine(a) = fit::spatial::fit3(Model::Affine, &stats, &FitOptions::default()).unwrap() else { unreachable!() };
        for (h, want) in human.iter().zip(&robot).step_by(41) {
            prop_assert!((a.apply(*h) - want).norm() < 1e-9);
        }
        let vs = fit::spatial::fit3(Model::VariableSimilarity, &stats, &FitOptions::default()).unwrap();
        for (h, want) in human.iter().zip(&robot).step_by(43) {
            prop_assert!((vs.apply(*h) - want).norm() < 1e-8);
        }
    }

    /// On planar data (human in a plane z = z_h, robot in z = z_r) every 3-D
    /// model predicts what its 2-D form does, to 1e-9 m.
    #[test]
    fn on_planar_data_every_3d_model_predicts_what_the_2d_model_does(
        theta in -3.0f64..3.0, scale in 0.5f64..2.0, warp in -0.3f64..0.3,
        z_human in -0.5f64..0.5, z_robot in -0.5f64..0.5,
        phase in 0.0f64..6.0, noise_seed in any::<u64>(),
    ) {
        let mut state = noise_seed | 1;
        let mut noise = move || {
            state ^= state << 13; state ^= state >> 7; state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2e-3 - 1e-3
        };
        let human2: Vec<Point> = (0..900).map(|i| {
            let t = i as f64 / 120.0;
            // An ellipse whose size breathes: every 0.5 s segment is an arc of
            // 3 rad (the 3-D segment rule also skips nearly straight
            // segments; see fit::spatial).
            let size = 1.0 + 0.3 * (0.7 * t + phase).sin();
            Point::new(0.1 + 0.2 * size * (6.0 * t + phase).cos(), 0.45 + 0.15 * size * (6.0 * t + phase).sin())
        }).collect();
        // A position-dependent similarity (so the variable similarity has work) plus noise.
        let robot2: Vec<Point> = human2.iter().map(|h| {
            let (s, c) = (theta + warp * h.x).sin_cos();
            let k = scale * (1.0 + warp * h.y);
            Point::new(k * (c * h.x - s * h.y) + 0.05 + noise(), k * (s * h.x + c * h.y) - 0.1 + noise())
        }).collect();
        let lift = |p: &[Point], z: f64| p.iter().map(|q| Point3::new(q.x, q.y, z)).collect::<Vec<_>>();
        let (human3, robot3) = (lift(&human2, z_human), lift(&robot2, z_robot));
        let pairs2 = Pairs::contiguous(human2.clone(), robot2).unwrap();
        let stats2 = FitStats::<Planar>::from_pairs(pairs2.as_ref(), 60).unwrap();
        let stats3 = stats3(human3.clone(), robot3, 60);
        let options = FitOptions { allow_reflection: false, arms: Some(ArmLengths::new(0.6, 0.8).unwrap()) };
        let segments = |m: Mapping3| match m { Mapping3::VariableSimilarity(v) => v.segments, _ => 0 };
        let Mapping::VariableSimilarity(v2) = fit::fit(Model::VariableSimilarity, &stats2, &options).unwrap() else { unreachable!() };
        prop_assert_eq!(segments(fit::spatial::fit3(Model::VariableSimilarity, &stats3, &options).unwrap()), v2.segments);
        for model in Model::ALL {
            let m2 = fit::fit(model, &stats2, &options).unwrap();
            let m3 = fit::spatial::fit3(model, &stats3, &options).unwrap();
            for (h2, h3) in human2.iter().zip(&human3).step_by(29) {
                let (p2, p3) = (m2.apply(*h2), m3.apply(*h3));
                prop_assert!((p2.x - p3.x).abs() < 1e-9 && (p2.y - p3.y).abs() < 1e-9,
                    "{model}: 2-D {p2} vs 3-D {p3}");
                prop_assert!((p3.z - z_robot).abs() < 1e-9, "{model}: z {} vs {z_robot}", p3.z);
            }
        }
        // On planar data the similarity's rotation vector is (0, 0, θ).
        let Mapping3::Similarity(s3) = fit::spatial::fit3(Model::Similarity, &stats3, &options).unwrap() else { unreachable!() };
        let Mapping::Similarity(s2) = fit::fit(Model::Similarity, &stats2, &options).unwrap() else { unreachable!() };
        prop_assert!(s3.rotation_vector_rad[0].abs() < 1e-9 && s3.rotation_vector_rad[1].abs() < 1e-9);
        prop_assert!((s3.rotation_vector_rad[2] - s2.theta_rad()).abs() < 1e-9);
    }
}

#[test]
fn degenerate_3d_data_is_a_typed_error_never_nan() {
    // Human points on one line: no rotation about it, no affine map.
    let human: Vec<Point3> = (0..400)
        .map(|i| {
            let s = (i as f64 / 40.0).sin();
            Point3::new(0.1 + 0.2 * s, 0.3 - 0.1 * s, 0.05 * s)
        })
        .collect();
    let robot: Vec<Point3> = human
        .iter()
        .map(|h| Point3::new(1.2 * h.x, 1.2 * h.y + 0.1, h.z))
        .collect();
    let stats = stats3(human, robot, 60);
    let options = FitOptions::default();
    assert_eq!(
        fit::spatial::fit3(Model::Similarity, &stats, &options),
        Err(FitError::RotationUndetermined)
    );
    assert_eq!(
        fit::spatial::fit3(Model::Affine, &stats, &options),
        Err(FitError::Collinear)
    );
    // Every segment is collinear too: none is usable.
    assert!(matches!(
        fit::spatial::fit3(Model::VariableSimilarity, &stats, &options),
        Err(FitError::TooFewSegments { usable: 0, .. })
    ));
    // A NaN names its pair.
    let mut human = path3(200, 0.3);
    human[17].z = f64::NAN;
    let pairs = Pairs::contiguous(human.clone(), human).unwrap();
    assert_eq!(
        FitStats::<Spatial>::from_pairs(pairs.as_ref(), 60),
        Err(FitError::NonFinite { pair: Some(17) })
    );
}

#[test]
fn fit_dims_3_reports_degenerate_input_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("line.csv");
    let mut text =
        String::from("recording,human_x_m,human_y_m,human_z_m,robot_x_m,robot_y_m,robot_z_m\n");
    for i in 0..300 {
        let s = i as f64 / 300.0;
        text += &format!("a,{s},{},{},{},{},0\n", 2.0 * s, 3.0 * s, s, s);
    }
    std::fs::write(&path, text).unwrap();
    let out = warpbench([
        "fit",
        "--pairs",
        arg(&path),
        "--dims",
        "3",
        "--model",
        "similarity",
    ]);
    assert!(!out.status.success());
    let message = stderr(&out);
    assert!(message.contains("line.csv"), "{message}");
    assert!(
        message.contains("rotation about it is not determined"),
        "{message}"
    );
    assert!(!message.contains("panicked"), "{message}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    /// The 3-D variable similarity along a path (Rodrigues' formula, the
    /// angle's sine and cosine carried from the block's first point) is its
    /// map point by point, to 1e-13 m: rotation angles from 0 (the series)
    /// through π and beyond, smooth walks with jumps between them.
    #[test]
    fn the_3d_variable_similarity_along_a_path_is_its_map_point_by_point(
        omega in prop::collection::vec(-2.0f64..2.0, 12),
        tiny in any::<bool>(),
        scale in prop::array::uniform4(-0.5f64..0.5),
        offset in prop::collection::vec(-0.5f64..0.5, 12),
        start in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
        steps in prop::collection::vec((-0.02f64..0.02, -0.02f64..0.02, -0.02f64..0.02, 0u8..40), 1..300),
    ) {
        use warpbench::fit::spatial::{Dims3, Planes3, VariableSimilarity3};
        // Half the cases a rotation of at most a few µrad (Rodrigues' series).
        let k = if tiny { 1e-6 } else { 1.0 };
        let plane = |v: &[f64], k: f64| [k * v[0], k * v[1], k * v[2], k * v[3]];
        let vs = VariableSimilarity3 {
            dims: Dims3,
            segments: 3,
            planes: Planes3 {
                omega_x_rad: plane(&omega[0..4], k),
                omega_y_rad: plane(&omega[4..8], k),
                omega_z_rad: plane(&omega[8..12], k),
                scale: [scale[0], scale[1], scale[2], 1.0 + scale[3]],
                offset_x_m: plane(&offset[0..4], 1.0),
                offset_y_m: plane(&offset[4..8], 1.0),
                offset_z_m: plane(&offset[8..12], 1.0),
            },
        };
        let mut path = vec![Point3::new(start.0, start.1, start.2)];
        for &(dx, dy, dz, jump) in &steps {
            let last = *path.last().unwrap();
            // One step in 40 a jump of up to a metre (a gap in the stream).
            let k = if jump == 0 { 40.0 } else { 1.0 };
            path.push(last + nalgebra::Vector3::new(dx, dy, dz) * k);
        }
        let mut along = Vec::new();
        vs.apply_path(&path, &mut along);
        prop_assert_eq!(along.len(), path.len());
        for (p, q) in path.iter().zip(&along) {
            let exact = vs.apply(*p);
            prop_assert!((exact - q).norm() <= 1e-13, "{exact:?} vs {q:?}");
        }
        let mut again = vec![Point3::origin()];
        Mapping3::VariableSimilarity(vs).apply_path(&path, &mut again);
        prop_assert_eq!(&again[1..], &along[..]);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// The 3-D centred error as the metric computes it (an affine map as
    /// `M·(h − h̄)`, a variable similarity along its path; squares selected
    /// as bits) is the definition computed plainly: every point mapped,
    /// both centres subtracted, the distances sorted, the middle one (or
    /// the mean of the two) — to 1e-12 relative; uncentred likewise.
    #[test]
    fn the_3d_error_is_its_definition(
        matrix in prop::collection::vec(-2.0f64..2.0, 9),
        offset in prop::array::uniform3(-1.0f64..1.0),
        omega in prop::collection::vec(-0.5f64..0.5, 12),
        n in 1usize..1500,
        seed in any::<u64>(),
    ) {
        use warpbench::eval::metric::{Scratch, median_error3};
        use warpbench::fit::spatial::{Affine3, Dims3, Planes3, VariableSimilarity3};
        let mut state = seed | 1;
        let mut next = move || {
            state ^= state << 13; state ^= state >> 7; state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let human: Vec<Point3> = (0..n).map(|i| {
            let t = i as f64 / 120.0;
            Point3::new(0.3 * t.sin() + 0.01 * next(), 0.2 * (1.3 * t).cos() + 0.01 * next(), 0.1 * next())
        }).collect();
        let robot: Vec<Point3> = human.iter().map(|h| h + nalgebra::Vector3::new(next(), next(), next()) * 0.1).collect();
        let pairs = Pairs::contiguous(human.clone(), robot.clone()).unwrap();
        let m = |r: usize| [matrix[3 * r], matrix[3 * r + 1], matrix[3 * r + 2]];
        let plane = |v: &[f64]| [v[0], v[1], v[2], v[3]];
        let mappings = [
            Mapping3::Affine(Affine3 { dims: Dims3, matrix: [m(0), m(1), m(2)], offset_m: offset }),
            Mapping3::VariableSimilarity(VariableSimilarity3 {
                dims: Dims3,
                segments: 3,
                planes: Planes3 {
                    omega_x_rad: plane(&omega[0..4]),
                    omega_y_rad: plane(&omega[4..8]),
                    omega_z_rad: plane(&omega[8..12]),
                    scale: [0.2, -0.1, 0.3, 1.1],
                    offset_x_m: [0.1, 0.0, 0.0, offset[0]],
                    offset_y_m: [0.0, 0.1, 0.0, offset[1]],
                    offset_z_m: [0.0, 0.0, 0.1, offset[2]],
                },
            }),
        ];
        for mapping in &mappings {
            for centred in [true, false] {
                let mapped: Vec<Point3> = human.iter().map(|&h| mapping.apply(h)).collect();
                let mean = |p: &[Point3]| p.iter().fold(nalgebra::Vector3::zeros(), |a, q| a + q.coords) / n as f64;
                let shift = if centred { mean(&robot) - mean(&mapped) } else { nalgebra::Vector3::zeros() };
                let mut d: Vec<f64> = mapped.iter().zip(&robot).map(|(f, r)| (f + shift - r).norm()).collect();
                d.sort_by(f64::total_cmp);
                let plain = if n % 2 == 1 { d[n / 2] } else { 0.5 * (d[n / 2 - 1] + d[n / 2]) };
                let got = median_error3(mapping, pairs.as_ref(), centred, &mut Scratch::default());
                prop_assert!((got - plain).abs() <= 1e-12 * plain.max(1e-3), "{got} vs {plain}");
            }
        }
    }
}
