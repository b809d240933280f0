//! `fit --within-reach`: a mapping shrunk about the image of the mean hand
//! position until a share of the hand positions is in reach. Checked on a
//! construction whose answer is known: hand positions on a circle mapped
//! onto a circle about a point inside the PR2's reach stay reachable while
//! the mapped circle fits inside the arm's outer reach, so with every
//! position kept the scale is `min(L1 + L2 − d, d − r_in) / ρ` for a
//! circle of radius `ρ` whose centre lies `d` from the shoulder, where
//! `r_in = |L1 + L2·e^{i·q2_max}|` is the nearest the hand comes with the
//! elbow at its flex limit (the shoulder's limits do not bind in front).

use std::f64::consts::TAU;

use proptest::prelude::*;

use warpbench::fit::{Mapping, Point, Traditional};
use warpbench::reach::within::{WithinReachError, share_in_reach, within_reach};
use warpbench::robot::planar;
use warpbench::robot::reach_check::BuiltinPr2;

use crate::support::{arg, stderr, warpbench};

/// `n` hand positions on a circle of radius `radius_m` about `centre_m`.
fn circle(centre_m: Point, radius_m: f64, n: usize) -> Vec<Point> {
    (0..n)
        .map(|i| {
            let a = TAU * i as f64 / n as f64;
            centre_m + nalgebra::Vector2::new(a.cos(), a.sin()) * radius_m
        })
        .collect()
}

fn similarity(scale: f64, theta_rad: f64, offset_m: [f64; 2]) -> Mapping {
    Mapping::from_json(&format!(
        r#"{{"model":"similarity","scale":{scale},"theta_rad":{theta_rad},"offset_m":[{},{}]}}"#,
        offset_m[0], offset_m[1]
    ))
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Any similarity: the mapped circle's centre is the anchor, so the
    /// scale that keeps every position is `min(ARM_M − d, d − r_in) / ρ`,
    /// and the shrunk mapping keeps the anchor fixed.
    #[test]
    fn every_position_kept_fits_the_circle_in_the_annulus(
        scale in 1.0f64..3.0,
        theta in -3.0f64..3.0,
        x in -0.15f64..0.15,
        y in 0.45f64..0.6,
    ) {
        let hand_centre = Point::new(0.05, -0.1);
        let radius_m = 0.3;
        let fitted = similarity(scale, theta, [0.0, 0.0]);
        // The offset that puts the mapped centre at (x, y).
        let image = fitted.apply(hand_centre);
        let mapping = similarity(scale, theta, [x - image.x, y - image.y]);
        let anchor = Point::new(x, y);
        let (l1, l2) = (planar::UPPER_ARM_M, planar::FOREARM_M);
        let flex = planar::ELBOW_LIMITS_RAD[1];
        let inner_m = (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * flex.cos()).sqrt();
        let d = anchor.coords.norm();
        let expected = (planar::ARM_M - d).min(d - inner_m) / radius_m;
        prop_assume!(expected < scale * 0.95);
        let paths = vec![circle(hand_centre, radius_m, 720)];
        let found = within_reach(&mapping, &paths, &BuiltinPr2, 1.0).unwrap();
        prop_assert!((found.anchor_m - anchor).norm() < 1e-12);
        prop_assert!(
            (found.scale - expected).abs() < 1e-4 * expected + 2e-5,
            "scale {} vs {expected}", found.scale
        );
        prop_assert!((found.scale_ratio * scale - found.scale).abs() < 1e-12);
        prop_assert_eq!(found.share, 1.0);
        prop_assert!(found.fitted_share < 1.0);
        prop_assert!((found.mapping.apply(hand_centre) - anchor).norm() < 1e-12);
        prop_assert_eq!(share_in_reach(&found.mapping, &paths, &BuiltinPr2), 1.0);
    }
}

/// A mapping already in reach keeps its scale; a share out of (0, 1], an
/// affine mapping, an anchor out of reach are refused.
#[test]
fn within_reach_keeps_a_mapping_in_reach_and_refuses_what_it_cannot_do() {
    let paths = vec![circle(Point::new(0.0, 0.0), 0.05, 100)];
    let inside = similarity(1.0, 0.0, [0.1, 0.5]);
    let found = within_reach(&inside, &paths, &BuiltinPr2, 0.99).unwrap();
    assert_eq!(found.scale_ratio, 1.0);
    assert_eq!(found.mapping, inside);
    assert!(matches!(
        within_reach(&inside, &paths, &BuiltinPr2, 0.0),
        Err(WithinReachError::BadShare(_))
    ));
    assert!(matches!(
        within_reach(&inside, &[], &BuiltinPr2, 0.5),
        Err(WithinReachError::NoPositions)
    ));
    let far = Mapping::Traditional(Traditional {
        scale: 1.0,
        offset_m: [0.0, 1.5],
    });
    let error = within_reach(&far, &paths, &BuiltinPr2, 0.99).unwrap_err();
    assert!(
        error.to_string().contains("beyond the arm's reach"),
        "{error}"
    );
    let affine = Mapping::from_json(
        r#"{"model":"affine","matrix":[[1.0,0.0],[0.0,1.0]],"offset_m":[0.1,0.5]}"#,
    )
    .unwrap();
    assert!(matches!(
        within_reach(&affine, &paths, &BuiltinPr2, 0.99),
        Err(WithinReachError::Model(_))
    ));
}

/// `fit --within-reach` on a demo subject: the JSON is a mapping `apply`
/// reads, with the shares and scales; the share it reports holds when the
/// library recomputes it; shrinking costs error; the refusals are clear.
#[test]
fn fit_within_reach_reports_the_scale_and_what_it_costs() {
    let dir = tempfile::tempdir().unwrap();
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let out_json = dir.path().join("within.json");
    let output = warpbench([
        "fit",
        "--study",
        arg(&sessions),
        "--subject",
        "01",
        "--model",
        "similarity",
        "--within-reach",
        "--reach-share",
        "0.999",
        "--out",
        arg(&out_json),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = std::fs::read_to_string(&out_json).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let entry = &value["within_reach"];
    let number = |key: &str| entry[key].as_f64().unwrap();
    assert!(number("share") >= 0.999, "{entry}");
    assert!(number("scale") <= number("fitted_scale"), "{entry}");
    assert!((number("scale") / number("fitted_scale") - number("scale_ratio")).abs() < 1e-12);
    assert_eq!(value["scale"].as_f64().unwrap(), number("scale"));
    if number("scale_ratio") < 1.0 {
        assert!(number("fitted_share") < 0.999, "{entry}");
        assert!(number("error_m") > number("fitted_error_m"), "{entry}");
    }
    let mapping = Mapping::from_json(&text).unwrap();
    let study = crate::support::sample_study();
    let paths: Vec<Vec<Point>> = study
        .subject("01")
        .unwrap()
        .recordings
        .iter()
        .map(|r| warpbench::reach::checked_positions(r.prepared.pairs.as_ref().human_m))
        .collect();
    let share = share_in_reach(&mapping, &paths, &BuiltinPr2);
    assert!(
        (share - number("share")).abs() < 1e-12,
        "{share} vs {entry}"
    );
    assert_eq!(
        entry["checked"].as_u64().unwrap() as usize,
        paths.iter().map(Vec::len).sum::<usize>()
    );

    for (flags, expected) in [
        (
            &["--model", "affine", "--within-reach"][..],
            "not the affine",
        ),
        (
            &["--model", "similarity", "--urdf", "x.urdf"][..],
            "add --within-reach",
        ),
        (
            &["--model", "similarity", "--within-reach", "--dims", "3"][..],
            "drop --dims 3",
        ),
        (
            &[
                "--model",
                "similarity",
                "--within-reach",
                "--reach-share",
                "1.5",
            ][..],
            "(0, 1]",
        ),
    ] {
        let mut args = vec!["fit", "--study", arg(&sessions), "--subject", "01"];
        args.extend_from_slice(flags);
        let output = warpbench(args);
        assert!(!output.status.success(), "{flags:?}");
        assert!(
            stderr(&output).contains(expected),
            "{flags:?}: {}",
            stderr(&output)
        );
    }
}
