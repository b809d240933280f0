//! Degenerate input gives a typed error, never NaN or a panic.

use warpbench::fit::{
    self, ArmLengths, FitError, FitOptions, FitStats, Mapping, Model, Pairs, Planar, Point,
    segment_fits,
};

use crate::support::{lissajous, pairs_from};

fn options() -> FitOptions {
    FitOptions {
        arms: Some(ArmLengths::new(0.6, 0.82).unwrap()),
        ..FitOptions::default()
    }
}

fn fit_pairs(model: Model, pairs: &Pairs) -> Result<Mapping, FitError> {
    let stats = FitStats::from_pairs(pairs.as_ref(), 60)?;
    fit::fit(model, &stats, &options())
}

#[test]
fn fewer_than_three_pairs() {
    let two = pairs_from(&[((0.0, 0.0), (0.0, 0.0)), ((1.0, 0.0), (1.0, 1.0))]);
    for model in Model::ALL {
        assert_eq!(
            fit_pairs(model, &two),
            Err(FitError::TooFewPairs { got: 2, needed: 3 }),
            "{model}"
        );
    }
    assert_eq!(
        fit::fit(Model::Affine, &FitStats::default(), &options()),
        Err(FitError::TooFewPairs { got: 0, needed: 3 })
    );
}

#[test]
fn all_human_points_equal() {
    let pairs = pairs_from(&[
        ((0.2, 0.3), (0.0, 0.0)),
        ((0.2, 0.3), (1.0, 0.0)),
        ((0.2, 0.3), (0.0, 1.0)),
    ]);
    for model in Model::ALL {
        assert_eq!(
            fit_pairs(model, &pairs),
            Err(FitError::HumanPointsEqual),
            "{model}"
        );
    }
}

#[test]
fn all_robot_points_equal() {
    let pairs = pairs_from(&[
        ((0.0, 0.0), (0.5, 0.5)),
        ((1.0, 0.0), (0.5, 0.5)),
        ((0.0, 1.0), (0.5, 0.5)),
    ]);
    assert_eq!(
        fit_pairs(Model::Similarity, &pairs),
        Err(FitError::RobotPointsEqual)
    );
}

#[test]
fn collinear_points_for_affine() {
    let pairs = pairs_from(&[
        ((0.0, 0.0), (0.0, 0.1)),
        ((0.1, 0.2), (0.3, 0.1)),
        ((0.2, 0.4), (0.5, 0.3)),
        ((0.3, 0.6), (0.6, 0.2)),
    ]);
    assert_eq!(fit_pairs(Model::Affine, &pairs), Err(FitError::Collinear));
    // The similarity is still determined by collinear points.
    assert!(fit_pairs(Model::Similarity, &pairs).is_ok());
}

#[test]
fn non_finite_values_name_the_pair() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut human = lissajous(100, 0.0);
        let robot = human.clone();
        human[41] = Point::new(0.1, bad);
        let pairs = Pairs::contiguous(human, robot).unwrap();
        assert_eq!(
            FitStats::<Planar>::from_pairs(pairs.as_ref(), 60),
            Err(FitError::NonFinite { pair: Some(41) })
        );
    }
}

#[test]
fn no_usable_segment_when_the_hand_rests() {
    // 10 s of a hand moving only 1 mm: every segment is below the 5 mm spread.
    let human: Vec<Point> = lissajous(1200, 0.0)
        .iter()
        .map(|p| Point::new(0.1 + 0.005 * (p.x - 0.1), 0.4 + 0.005 * (p.y - 0.45)))
        .collect();
    let robot = lissajous(1200, 0.5);
    let pairs = Pairs::contiguous(human, robot).unwrap();
    let error = fit_pairs(Model::VariableSimilarity, &pairs).unwrap_err();
    let FitError::TooFewSegments { usable, counts, .. } = error else {
        panic!("{error:?}")
    };
    assert_eq!(usable, 0);
    assert_eq!(counts.skipped_spread, 20);
    // The global models still fit.
    assert!(fit_pairs(Model::Similarity, &pairs).is_ok());
}

#[test]
fn collinear_segment_starts() {
    // The hand moves only along y = 0.4: every segment starts on that line.
    let human: Vec<Point> = (0..1200)
        .map(|i| Point::new(0.2 * (i as f64 * 0.05).sin(), 0.4))
        .collect();
    let robot: Vec<Point> = human.iter().map(|p| Point::new(1.2 * p.x, 0.1)).collect();
    let pairs = Pairs::contiguous(human, robot).unwrap();
    assert!(matches!(
        fit_pairs(Model::VariableSimilarity, &pairs),
        Err(FitError::CollinearSegments { .. })
    ));
}

#[test]
fn segments_skip_gaps_and_never_cross_recordings() {
    let human = lissajous(600, 0.0);
    let robot = lissajous(600, 0.2);
    // Grid indices 0..600 with sample 130 missing (a gap in window 2 of 0..60, 60..120, 120..180, …).
    let keep: Vec<usize> = (0..600).filter(|&k| k != 130).collect();
    let pairs = Pairs::new(
        keep.iter().map(|&k| human[k]).collect(),
        keep.iter().map(|&k| robot[k]).collect(),
        keep.iter().map(|&k| k as u32).collect(),
    )
    .unwrap();
    let (fits, counts) = segment_fits(pairs.as_ref(), 60);
    assert_eq!(
        (counts.used, counts.skipped_gap, counts.skipped_spread),
        (9, 1, 0)
    );
    // Each segment starts at a multiple of 60 from the first pair; window 120..180 is skipped.
    let starts: Vec<Point> = fits.iter().map(|f| f.start_human_m).collect();
    let expected: Vec<Point> = [0, 60, 180, 240, 300, 360, 420, 480, 540]
        .iter()
        .map(|&k| human[k])
        .collect();
    assert_eq!(starts, expected);

    // Two recordings of 90 samples each: one segment of 60 each, never one across the boundary.
    let first = Pairs::contiguous(human[..90].to_vec(), robot[..90].to_vec()).unwrap();
    let (_, counts) = segment_fits(first.as_ref(), 60);
    assert_eq!(counts.used, 1);
    // The trailing remainder (samples 60..90) is dropped, not padded.
    let (fits, _) = segment_fits(pairs.as_ref().slice(0..59), 60);
    assert!(fits.is_empty());
}

#[test]
fn bad_layouts_and_options() {
    assert!(matches!(
        Pairs::new(lissajous(3, 0.0), lissajous(3, 0.0), vec![0, 2, 2]),
        Err(FitError::UnorderedSamples { pair: 2 })
    ));
    assert!(matches!(
        Pairs::contiguous(lissajous(3, 0.0), lissajous(4, 0.0)),
        Err(FitError::LengthMismatch { .. })
    ));
    for bad in [0.0, 0.01, 0.049, 5.01, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                fit::segment_samples(bad),
                Err(FitError::InvalidSegmentLength { .. })
            ),
            "{bad}"
        );
    }
    assert_eq!(fit::segment_samples(0.5), Ok(60));
    assert_eq!(fit::segment_samples(0.1), Ok(12));
    assert_eq!(fit::segment_samples(0.05), Ok(6));
    assert_eq!(fit::segment_samples(5.0), Ok(600));
    for bad in [0.0, -0.6, f64::NAN] {
        assert!(matches!(
            ArmLengths::new(bad, 0.8),
            Err(FitError::InvalidArmLength { what: "human", .. })
        ));
        assert!(matches!(
            ArmLengths::new(0.6, bad),
            Err(FitError::InvalidArmLength { what: "robot", .. })
        ));
    }
    let pairs = Pairs::contiguous(lissajous(100, 0.0), lissajous(100, 1.0)).unwrap();
    let stats = FitStats::from_pairs(pairs.as_ref(), 60).unwrap();
    assert_eq!(
        fit::fit(Model::Traditional, &stats, &FitOptions::default()),
        Err(FitError::MissingArmLengths)
    );
}

#[test]
fn mapping_json_rejects_foreign_and_incomplete_input() {
    for bad in [
        "",
        "[]",
        r#"{"model":"similarity","scale":1.0}"#,
        r#"{"model":"spline","scale":1.0,"offset_m":[0,0]}"#,
        r#"{"model":"affine","matrix":[[1,0],[0]],"offset_m":[0,0]}"#,
        r#"{"model":"traditional","scale":1e999,"offset_m":[0,0]}"#,
    ] {
        assert!(Mapping::from_json(bad).is_err(), "{bad}");
    }
}
