//! The core against an independent implementation: the numbers below were
//! computed by `tests/reference/fit_reference.py` (scikit-image's
//! SimilarityTransform estimate, numpy.linalg.lstsq, numpy) on the CSVs it
//! wrote to `tests/data/`.

use warpbench::fit::{self, ArmLengths, FitOptions, Mapping, Model};

use crate::support::{assert_close, csv_stats};

const REL: f64 = 1e-9;

fn fit_csv(name: &str, model: Model, segment_s: f64, options: FitOptions) -> Mapping {
    let stats = csv_stats(name, fit::segment_samples(segment_s).unwrap());
    fit::fit(model, &stats, &options).unwrap()
}

#[track_caller]
fn check_similarity(mapping: Mapping, scale: f64, theta_rad: f64, offset_m: [f64; 2]) {
    let Mapping::Similarity(s) = mapping else {
        panic!("not a similarity: {mapping:?}")
    };
    assert_close(s.scale, scale, REL);
    assert_close(s.theta_rad(), theta_rad, REL);
    assert_close(s.offset_m[0], offset_m[0], REL);
    assert_close(s.offset_m[1], offset_m[1], REL);
    assert!(!s.reflection);
}

#[track_caller]
fn check_affine(mapping: Mapping, matrix: [[f64; 2]; 2], offset_m: [f64; 2]) {
    let Mapping::Affine(a) = mapping else {
        panic!("not an affine map: {mapping:?}")
    };
    for (row, expected_row) in a.matrix.iter().zip(matrix) {
        for (v, e) in row.iter().zip(expected_row) {
            assert_close(*v, e, REL);
        }
    }
    assert_close(a.offset_m[0], offset_m[0], REL);
    assert_close(a.offset_m[1], offset_m[1], REL);
}

#[test]
fn similarity_matches_scikit_image() {
    let options = FitOptions::default();
    check_similarity(
        fit_csv("similarity_pairs.csv", Model::Similarity, 0.5, options),
        1.3110371922538142,
        0.2099202685030544,
        [0.0542128851998359, -0.1195396540828047],
    );
    check_similarity(
        fit_csv("affine_pairs.csv", Model::Similarity, 0.5, options),
        1.2650217084172037,
        0.1971826995519795,
        [-0.05160144176632668, 0.1312364114496496],
    );
    // Three recordings combined by adding their moments.
    check_similarity(
        fit_csv("variable_pairs.csv", Model::Similarity, 0.5, options),
        1.5040976700370623,
        -0.014276373129641307,
        [-0.0013001091692484978, -0.1292765281721152],
    );
}

#[test]
fn affine_matches_numpy_lstsq() {
    let options = FitOptions::default();
    check_affine(
        fit_csv("similarity_pairs.csv", Model::Affine, 0.5, options),
        [
            [1.2812072946133866, 0.2825612460326857],
            [-0.25541106936956426, 1.2834992670834366],
        ],
        [0.04631143245397986, -0.12106069874343878],
    );
    check_affine(
        fit_csv("affine_pairs.csv", Model::Affine, 0.5, options),
        [
            [1.1304558007921306, 0.310194794326754],
            [-0.17883172110771267, 1.469416167104674],
        ],
        [-0.06981284780525979, 0.02025591417829205],
    );
    check_affine(
        fit_csv("variable_pairs.csv", Model::Affine, 0.5, options),
        [
            [1.5441976464333411, -0.018070205842855555],
            [0.01538910828264772, 1.4264373548921214],
        ],
        [-0.0020664226778246975, -0.09525427547331904],
    );
}

#[test]
fn traditional_matches_numpy() {
    let options = FitOptions {
        arms: Some(ArmLengths::new(0.62, 0.821).unwrap()),
        ..FitOptions::default()
    };
    let Mapping::Traditional(t) = fit_csv("similarity_pairs.csv", Model::Traditional, 0.5, options)
    else {
        panic!("not traditional")
    };
    assert_close(t.scale, 1.3241935483870968, REL);
    assert_close(t.offset_m[0], -0.07311986190874006, REL);
    assert_close(t.offset_m[1], -0.11037583658347455, REL);
}

#[track_caller]
fn check_variable(mapping: Mapping, segments: u64, planes: [[f64; 3]; 4]) {
    let Mapping::VariableSimilarity(v) = mapping else {
        panic!("not a variable similarity")
    };
    assert_eq!(v.segments, segments);
    let got = [
        v.planes.theta_rad,
        v.planes.scale,
        v.planes.offset_x_m,
        v.planes.offset_y_m,
    ];
    for (plane, expected) in got.iter().zip(planes) {
        for (v, e) in plane.iter().zip(expected) {
            assert_close(*v, e, REL);
        }
    }
}

#[test]
fn variable_similarity_matches_numpy_segments_and_planes() {
    let options = FitOptions::default();
    // 0.5 s = 60 samples; the pause in recording r2 removes 4 segments (spread < 5 mm).
    check_variable(
        fit_csv(
            "variable_pairs.csv",
            Model::VariableSimilarity,
            0.5,
            options,
        ),
        72,
        [
            [
                -0.4734749229410881,
                -0.0017753228397789297,
                0.03296832509532247,
            ],
            [0.04949270423238517, 0.3617656076545426, 1.3181909898799682],
            [
                -0.2519628469428604,
                -0.06684241372738284,
                0.054220788842644266,
            ],
            [
                0.04857491217272296,
                -0.1952494523501338,
                -0.022704823472405034,
            ],
        ],
    );
    check_variable(
        fit_csv(
            "variable_pairs.csv",
            Model::VariableSimilarity,
            1.0,
            options,
        ),
        35,
        [
            [
                -0.2737037295347472,
                0.00023819362766580587,
                0.017987779286902542,
            ],
            [
                0.04605520964578013,
                0.027120567880333457,
                1.4658218943030221,
            ],
            [
                -0.13936760516165597,
                -0.007847146443887364,
                0.02084278155076236,
            ],
            [
                0.012861935453349004,
                -0.022443272228252875,
                -0.09827055737678764,
            ],
        ],
    );
}

#[test]
fn spread_rule_counts_the_paused_segments() {
    let stats = csv_stats("variable_pairs.csv", 60);
    let counts = stats.planes.counts();
    assert_eq!(counts.used, 72);
    assert_eq!(counts.skipped_spread, 4);
    assert_eq!(counts.skipped_gap, 0);
}
