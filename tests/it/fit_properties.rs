//! Identities the core must satisfy for any input (proptest): known
//! transforms are recovered, statistics add and subtract, JSON round-trips.

use proptest::prelude::*;
use warpbench::fit::{
    self, Affine, FitOptions, FitStats, Mapping, Model, Moments, Pairs, Planes, Point, Similarity,
    VariableSimilarity,
};

use crate::support::lissajous;

const TOL: f64 = 1e-9;

fn point() -> impl Strategy<Value = Point> {
    (-1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y)| Point::new(x, y))
}

fn points(min: usize, max: usize) -> impl Strategy<Value = Vec<Point>> {
    prop::collection::vec(point(), min..max)
}

fn similarity() -> impl Strategy<Value = Similarity> {
    (
        0.2f64..3.0,
        -3.1f64..3.1,
        -1.0f64..1.0,
        -1.0f64..1.0,
        any::<bool>(),
    )
        .prop_map(|(scale, theta_rad, gx, gy, reflection)| {
            Similarity::new(scale, theta_rad, [gx, gy], reflection)
        })
}

fn stats_of(human: &[Point], robot: &[Point]) -> FitStats {
    let pairs = Pairs::contiguous(human.to_vec(), robot.to_vec()).unwrap();
    FitStats::from_pairs(pairs.as_ref(), 60).unwrap()
}

/// Human points with a real 2-D spread (the affine fit needs one).
fn spread_out(points: &[Point]) -> bool {
    let m = Moments::<4>::from_points(points, points);
    let (sxx, sxy, syy) = (m.comoment(0, 0), m.comoment(0, 1), m.comoment(1, 1));
    let n = points.len() as f64;
    (sxx * syy - sxy * sxy) / (n * n) > 1e-4
}

fn angle_difference(a: f64, b: f64) -> f64 {
    (a - b).sin().atan2((a - b).cos()).abs()
}

proptest! {
    #[test]
    fn a_known_similarity_is_recovered(truth in similarity(), human in points(3, 200)) {
        prop_assume!(Moments::<4>::from_points(&human, &human).human_rms_spread_m() > 1e-3);
        let robot: Vec<Point> = human.iter().map(|&p| truth.apply(p)).collect();
        let options = FitOptions { allow_reflection: true, ..FitOptions::default() };
        let Mapping::Similarity(fitted) = fit::fit(Model::Similarity, &stats_of(&human, &robot), &options).unwrap() else {
            unreachable!()
        };
        prop_assert_eq!(fitted.reflection, truth.reflection);
        prop_assert!((fitted.scale - truth.scale).abs() < TOL * truth.scale);
        prop_assert!(angle_difference(fitted.theta_rad(), truth.theta_rad()) < TOL);
        prop_assert!((fitted.offset_m[0] - truth.offset_m[0]).abs() < TOL);
        prop_assert!((fitted.offset_m[1] - truth.offset_m[1]).abs() < TOL);
    }

    #[test]
    fn proper_rotation_is_the_default(truth in similarity(), human in points(10, 100)) {
        prop_assume!(spread_out(&human));
        let robot: Vec<Point> = human.iter().map(|&p| truth.apply(p)).collect();
        let Mapping::Similarity(fitted) = fit::fit(Model::Similarity, &stats_of(&human, &robot), &FitOptions::default()).unwrap() else {
            unreachable!()
        };
        prop_assert!(!fitted.reflection);
        if !truth.reflection {
            prop_assert!(angle_difference(fitted.theta_rad(), truth.theta_rad()) < TOL);
        }
    }

    #[test]
    fn a_known_affine_map_is_recovered(
        m in prop::array::uniform4(-2.0f64..2.0),
        g in prop::array::uniform2(-1.0f64..1.0),
        human in points(4, 200),
    ) {
        prop_assume!(spread_out(&human));
        let truth = Affine { matrix: [[m[0], m[1]], [m[2], m[3]]], offset_m: g };
        let robot: Vec<Point> = human.iter().map(|&p| truth.apply(p)).collect();
        let Mapping::Affine(fitted) = fit::fit(Model::Affine, &stats_of(&human, &robot), &FitOptions::default()).unwrap() else {
            unreachable!()
        };
        for i in 0..2 {
            for j in 0..2 {
                prop_assert!((fitted.matrix[i][j] - truth.matrix[i][j]).abs() < 1e-8, "{:?} vs {:?}", fitted, truth);
            }
            prop_assert!((fitted.offset_m[i] - truth.offset_m[i]).abs() < 1e-8);
        }
    }

    #[test]
    fn moments_of_a_union_are_the_sum_and_subtraction_undoes_it(
        a in points(1, 100), b in points(1, 100), shift in -50.0f64..50.0,
    ) {
        // Robot points: a shifted copy, so the moments sit far from the origin.
        let robot_of = |h: &[Point]| h.iter().map(|p| Point::new(p.y + shift, p.x - shift)).collect::<Vec<_>>();
        let (ra, rb) = (robot_of(&a), robot_of(&b));
        let ma = Moments::<4>::from_points(&a, &ra);
        let mb = Moments::<4>::from_points(&b, &rb);
        let union_h: Vec<Point> = a.iter().chain(&b).copied().collect();
        let union_r: Vec<Point> = ra.iter().chain(&rb).copied().collect();
        let mu = Moments::<4>::from_points(&union_h, &union_r);
        let sum = ma + mb;
        let back = sum - mb;
        prop_assert_eq!(sum.count(), mu.count());
        prop_assert_eq!(back.count(), ma.count());
        let scale = 1.0 + shift.abs();
        for j in 0..4 {
            for k in 0..4 {
                prop_assert!((sum.comoment(j, k) - mu.comoment(j, k)).abs() < 1e-9 * mu.count() as f64);
                prop_assert!((back.comoment(j, k) - ma.comoment(j, k)).abs() < 1e-9 * mu.count() as f64 * scale);
            }
        }
        prop_assert!((sum.mean_robot_m() - mu.mean_robot_m()).norm() < 1e-12 * scale);
        prop_assert!((back.mean_human_m() - ma.mean_human_m()).norm() < 1e-9 * scale);
    }

    #[test]
    fn mapping_json_round_trips_exactly(truth in similarity(), m in prop::array::uniform4(-2.0f64..2.0), n in 3u64..1000) {
        let planes = Planes { theta_rad: [m[0], m[1], m[2]], scale: [m[1], m[2], m[3]], offset_x_m: [m[2], m[3], m[0]], offset_y_m: [m[3], m[0], m[1]] };
        for mapping in [
            Mapping::Similarity(truth),
            Mapping::Affine(Affine { matrix: [[m[0], m[1]], [m[2], m[3]]], offset_m: truth.offset_m }),
            Mapping::Traditional(fit::Traditional { scale: truth.scale, offset_m: truth.offset_m }),
            Mapping::VariableSimilarity(VariableSimilarity { segments: n, planes }),
        ] {
            let back = Mapping::from_json(&mapping.to_json()).unwrap();
            prop_assert_eq!(back, mapping);
        }
    }

    #[test]
    fn constant_planes_apply_as_the_similarity(truth in similarity(), p in point()) {
        let truth = Similarity::new(truth.scale, truth.theta_rad(), truth.offset_m, false);
        let constant = VariableSimilarity {
            segments: 3,
            planes: Planes {
                theta_rad: [0.0, 0.0, truth.theta_rad()],
                scale: [0.0, 0.0, truth.scale],
                offset_x_m: [0.0, 0.0, truth.offset_m[0]],
                offset_y_m: [0.0, 0.0, truth.offset_m[1]],
            },
        };
        prop_assert!((constant.apply(p) - truth.apply(p)).norm() < 1e-12);
    }
}

/// Small integer lattices (repeated, collinear, equal points): every fit
/// either fails with a typed error or returns finite parameters — and a fair
/// share of the cases do fit, per model, so the finite check is exercised.
#[test]
fn fits_never_return_nan() {
    use proptest::test_runner::{Config, TestRunner};
    use std::cell::Cell;
    const CASES: u32 = 2000;
    let fitted = Model::ALL.map(|_| Cell::new(0u32));
    let tried = Model::ALL.map(|_| Cell::new(0u32));
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        prop::collection::vec((0i32..3, 0i32..3, 0i32..3, 0i32..3), 0..8),
        prop::sample::select(Model::ALL.to_vec()),
    );
    runner
        .run(&strategy, |(lattice, model)| {
            let human: Vec<Point> = lattice
                .iter()
                .map(|&(a, b, _, _)| Point::new(a.into(), b.into()))
                .collect();
            let robot: Vec<Point> = lattice
                .iter()
                .map(|&(_, _, c, d)| Point::new(c.into(), d.into()))
                .collect();
            let options = FitOptions {
                arms: Some(fit::ArmLengths::new(0.6, 0.8).unwrap()),
                ..FitOptions::default()
            };
            tried[model.index()].set(tried[model.index()].get() + 1);
            if let Ok(mapping) = fit::fit(model, &stats_of(&human, &robot), &options) {
                fitted[model.index()].set(fitted[model.index()].get() + 1);
                prop_assert!(
                    mapping.parameters().iter().all(|p| p.value.is_finite()),
                    "{:?}",
                    mapping
                );
            }
            Ok(())
        })
        .unwrap();
    // The global models fit most lattices of ≥ 3 distinct points; the
    // variable similarity (≥ 3 segments of 60 samples) never fits 8 points.
    for model in [Model::Traditional, Model::Similarity, Model::Affine] {
        let (ok, all) = (fitted[model.index()].get(), tried[model.index()].get());
        assert!(ok * 5 >= all, "{model}: {ok} of {all} cases fitted");
    }
}

/// Exact similarity data: every segment fits the same similarity, so the
/// planes are constant and the variable similarity equals the similarity fit.
#[test]
fn variable_similarity_of_similarity_data_is_the_similarity() {
    let truth = Similarity::new(1.37, -0.4, [0.12, -0.3], false);
    let recordings: Vec<FitStats> = [0.0, 1.1, 2.3]
        .iter()
        .map(|&phase| {
            let human = lissajous(1200, phase);
            let robot: Vec<Point> = human.iter().map(|&p| truth.apply(p)).collect();
            stats_of(&human, &robot)
        })
        .collect();
    let stats: FitStats = recordings.iter().copied().sum();
    let options = FitOptions::default();
    let Mapping::VariableSimilarity(variable) =
        fit::fit(Model::VariableSimilarity, &stats, &options).unwrap()
    else {
        unreachable!()
    };
    let Mapping::Similarity(similarity) = fit::fit(Model::Similarity, &stats, &options).unwrap()
    else {
        unreachable!()
    };
    assert_eq!(variable.segments, 3 * 20);
    let planes = [
        variable.planes.theta_rad,
        variable.planes.scale,
        variable.planes.offset_x_m,
        variable.planes.offset_y_m,
    ];
    let constants = [
        similarity.theta_rad(),
        similarity.scale,
        similarity.offset_m[0],
        similarity.offset_m[1],
    ];
    for (plane, constant) in planes.iter().zip(constants) {
        assert!(plane[0].abs() < 1e-9 && plane[1].abs() < 1e-9, "{plane:?}");
        assert!(
            (plane[2] - constant).abs() < 1e-9,
            "{plane:?} vs {constant}"
        );
    }
    for p in lissajous(50, 0.3) {
        assert!((variable.apply(p) - similarity.apply(p)).norm() < 1e-9);
    }
}

/// Leave-one-out by subtraction equals the fit on the others' points.
#[test]
fn subtracting_a_recording_equals_fitting_the_rest() {
    let truth = Similarity::new(0.9, 0.3, [0.0, 0.2], false);
    let make = |phase: f64, wobble: f64| {
        let human = lissajous(900, phase);
        let robot: Vec<Point> = human
            .iter()
            .map(|&p| truth.apply(p) + nalgebra::Vector2::new(wobble * p.y * p.y, -wobble * p.x))
            .collect();
        (human, robot)
    };
    let sets: Vec<_> = [(0.0, 0.05), (0.9, -0.03), (2.0, 0.08)]
        .iter()
        .map(|&(p, w)| make(p, w))
        .collect();
    let stats: Vec<FitStats> = sets.iter().map(|(h, r)| stats_of(h, r)).collect();
    let total: FitStats = stats.iter().copied().sum();
    let without_first = total - stats[0];
    let direct = stats[1] + stats[2];
    for model in [Model::Similarity, Model::Affine, Model::VariableSimilarity] {
        let a = fit::fit(model, &without_first, &FitOptions::default()).unwrap();
        let b = fit::fit(model, &direct, &FitOptions::default()).unwrap();
        for (pa, pb) in a.parameters().iter().zip(b.parameters()) {
            assert!(
                (pa.value - pb.value).abs() < 1e-9 * (1.0 + pb.value.abs()),
                "{model}: {pa:?} vs {pb:?}"
            );
        }
    }
}

proptest! {
    /// The path Figs. 5–8 draw is the one the error measures: its median
    /// distance to the robot is the centred median error, its centre is the
    /// robot's, and uncentred it is the mapping applied.
    #[test]
    fn the_drawn_mapped_path_is_the_measured_one(
        mapping in similarity(),
        human in points(1, 120),
        robot_shift in point(),
    ) {
        use warpbench::eval::metric;
        let robot: Vec<Point> = human.iter().map(|&h| Point::new(0.8 * h.y, 0.7 * h.x) + robot_shift.coords).collect();
        let pairs = Pairs::contiguous(human.clone(), robot.clone()).unwrap();
        let mapping = Mapping::Similarity(mapping);
        let drawn = metric::mapped_path(&mapping, pairs.as_ref(), true);
        let mut distances: Vec<f64> = drawn.iter().zip(&robot).map(|(d, r)| (d - r).norm()).collect();
        let expected = metric::centred_median_error(&mapping, pairs.as_ref(), &mut metric::Scratch::default());
        prop_assert!((metric::median_by_selection(&mut distances) - expected).abs() < TOL);
        let centre = |p: &[Point]| p.iter().fold(nalgebra::Vector2::zeros(), |a, q| a + q.coords) / p.len() as f64;
        prop_assert!((centre(&drawn) - centre(&robot)).norm() < TOL);
        // Uncentred, the path is the mapped points; centring moves them all
        // by the one vector that takes their centre onto the robot's, and
        // the uncentred error is the median distance of the raw path.
        let raw = metric::mapped_path(&mapping, pairs.as_ref(), false);
        prop_assert_eq!(raw.len(), human.len());
        let shift = centre(&robot) - centre(&raw);
        for (d, r) in drawn.iter().zip(&raw) {
            prop_assert!((d - r - shift).norm() < TOL);
        }
        let mut raw_distances: Vec<f64> = raw.iter().zip(&robot).map(|(d, r)| (d - r).norm()).collect();
        let uncentred = metric::uncentred_median_error(&mapping, pairs.as_ref(), &mut metric::Scratch::default());
        prop_assert!((metric::median_by_selection(&mut raw_distances) - uncentred).abs() < TOL);
        // And the similarity's own formula, by hand: s·R(θ)·h + γ.
        let Mapping::Similarity(s) = &mapping else { unreachable!() };
        let (sin, cos) = s.theta_rad().sin_cos();
        let flip = if s.reflection { -1.0 } else { 1.0 };
        let h = human[0];
        let by_hand = Point::new(
            s.scale * (cos * h.x - sin * flip * h.y) + s.offset_m[0],
            s.scale * (sin * h.x + cos * flip * h.y) + s.offset_m[1],
        );
        prop_assert!((raw[0] - by_hand).norm() < TOL, "{:?} vs {:?}", raw[0], by_hand);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]
    /// One pass for a recording and its training half (test 2) gives, bit for
    /// bit, what two separate passes give — with gaps and any prefix length.
    #[test]
    fn one_pass_prefix_statistics_equal_two_passes(
        human in points(0, 400),
        steps in prop::collection::vec(prop::sample::select(vec![1u32, 1, 1, 1, 1, 2, 7]), 400),
        prefix_fraction in 0.0f64..=1.0,
        segment_samples in prop::sample::select(vec![3usize, 10, 60]),
    ) {
        let robot: Vec<Point> = human.iter().map(|h| Point::new(0.9 * h.y + 0.1, 1.1 * h.x)).collect();
        let mut k = 5u32;
        let index: Vec<u32> = steps.iter().take(human.len()).map(|s| { k += s; k }).collect();
        let pairs = Pairs::new(human.clone(), robot, index).unwrap();
        let prefix = (prefix_fraction * human.len() as f64) as usize;
        let (whole, first) = FitStats::<fit::Planar>::from_pairs_and_prefix(pairs.as_ref(), prefix, segment_samples).unwrap();
        let expected_whole = FitStats::from_pairs(pairs.as_ref(), segment_samples).unwrap();
        let expected_first = FitStats::from_pairs(pairs.as_ref().slice(0..prefix), segment_samples).unwrap();
        prop_assert_eq!(whole, expected_whole);
        prop_assert_eq!(first, expected_first);
    }
}

proptest! {
    /// The error's median through the squares is the median of the
    /// distances, bit for bit: odd and even counts, ties, zeros, below and
    /// above the size where the selection samples (1 024), sorted runs.
    #[test]
    fn the_median_of_roots_is_the_median_of_the_distances(
        mut values in proptest::collection::vec(
            prop_oneof![Just(0.0f64), 0.0f64..1e-3, 0.0f64..2.0, Just(0.25f64)],
            1..4000,
        ),
        sorted_run in 0usize..4000,
    ) {
        // A sorted stretch: a strided sample may then misjudge the bracket.
        let run = sorted_run.min(values.len());
        values[..run].sort_by(f64::total_cmp);
        let mut roots: Vec<f64> = values.iter().map(|v| v.sqrt()).collect();
        let mut bits: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
        let expected = warpbench::fit::median::median_by_selection(&mut roots);
        let got = warpbench::fit::median::median_of_roots(&mut bits);
        prop_assert_eq!(got.to_bits(), expected.to_bits());
    }
}

proptest! {
    /// The variable similarity along a path (its rotation carried from
    /// point to point) is its map point by point, to 1e-13 m, over smooth
    /// walks with jumps between them.
    #[test]
    fn the_variable_similarity_along_a_path_is_its_map_point_by_point(
        theta in prop::array::uniform3(-3.0f64..3.0),
        scale in prop::array::uniform3(-0.5f64..0.5),
        gx in prop::array::uniform3(-0.5f64..0.5),
        gy in prop::array::uniform3(-0.5f64..0.5),
        start in point(),
        steps in prop::collection::vec((-0.02f64..0.02, -0.02f64..0.02, 0u8..40), 1..400),
    ) {
        let vs = VariableSimilarity {
            segments: 3,
            planes: Planes {
                theta_rad: theta,
                scale: [scale[0], scale[1], 1.0 + scale[2]],
                offset_x_m: gx,
                offset_y_m: gy,
            },
        };
        let mut path = vec![start];
        for &(dx, dy, jump) in &steps {
            let last = *path.last().unwrap();
            // One step in 40 a jump of up to a metre (a gap in the stream).
            let k = if jump == 0 { 40.0 } else { 1.0 };
            path.push(Point::new(last.x + k * dx, last.y + k * dy));
        }
        let mut along = Vec::new();
        vs.apply_path(&path, &mut along);
        prop_assert_eq!(along.len(), path.len());
        for (p, q) in path.iter().zip(&along) {
            let exact = vs.apply(*p);
            prop_assert!((exact - q).norm() <= 1e-13, "{exact:?} vs {q:?}");
        }
        let mapping = Mapping::VariableSimilarity(vs);
        prop_assert_eq!(mapping.apply_all(&path), along);
    }
}
