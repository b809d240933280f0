//! Pre-processing: the grid, resampling, trim, and the accelerated
//! alignment against the plain exhaustive search.

use proptest::prelude::*;
use warpbench::fit::{Point, Similarity};
use warpbench::prep::{self, HumanGrid, PrepError, PrepOptions};
use warpbench::session::StampedPoint;

fn stamped(stamp_ns: i64, x: f64, y: f64) -> StampedPoint {
    StampedPoint {
        stamp_ns,
        position_m: Point::new(x, y),
        z_m: 0.0,
    }
}

#[test]
fn human_samples_land_on_the_rounded_grid() {
    // 0, 8.3 ms (→ 1), 25.1 ms (→ 3): index 2 is a gap.
    let grid = prep::human_grid::<Point>(&[
        stamped(1_000, 0.0, 0.0),
        stamped(1_000 + 8_300_000, 1.0, 0.0),
        stamped(1_000 + 25_100_000, 3.0, 0.0),
    ])
    .unwrap();
    assert_eq!(grid.valid, [true, true, false, true]);
    assert_eq!(grid.positions_m[3], Point::new(3.0, 0.0));
    let error = prep::human_grid::<Point>(&[stamped(0, 0.0, 0.0), stamped(1_000_000, 1.0, 0.0)])
        .unwrap_err();
    assert_eq!(
        error,
        PrepError::DuplicateHumanSample {
            first: 0,
            second: 1,
            grid_index: 0
        }
    );
}

#[test]
fn robot_is_interpolated_at_exact_120_hz_times() {
    // x = t in seconds, sampled irregularly: the resampled x must be k/120.
    let stamps = [
        0i64, 3_000_000, 4_100_000, 9_999_999, 20_000_000, 30_000_000, 41_700_000,
    ];
    let samples: Vec<StampedPoint> = stamps
        .iter()
        .map(|&ns| stamped(5_000_000_000 + ns, ns as f64 * 1e-9, 1.0))
        .collect();
    let robot = prep::resample_robot::<Point>(&samples).unwrap();
    // floor(0.0417 s · 120) + 1 = 6 samples.
    assert_eq!(robot.len(), 6);
    for (k, p) in robot.iter().enumerate() {
        assert!((p.x - k as f64 / 120.0).abs() < 1e-12, "{k}: {p:?}");
        assert_eq!(p.y, 1.0);
    }
}

#[test]
fn trim_keeps_the_documented_index_range() {
    let human = HumanGrid {
        positions_m: vec![Point::new(0.1, 0.2); 3000],
        valid: vec![true; 3000],
    };
    let robot = vec![Point::new(0.0, 0.0); 2900];
    let trimmed = prep::trim_pairs(&human, &robot, 10, &PrepOptions::default()).unwrap();
    let pairs = trimmed.as_ref();
    // 20·120 ≤ k ≤ 2899 − 240.
    assert_eq!(pairs.sample_index[0], 2400);
    assert_eq!(*pairs.sample_index.last().unwrap(), 2659);
    assert_eq!(pairs.len(), 260);
}

/// A small random recording: a looping robot path, a human copy with a
/// similarity, noise, a delay and gaps.
fn recording(seed: u64, m: usize, lead: usize, gaps: &[(usize, usize)]) -> (HumanGrid, Vec<Point>) {
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut noise = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.004
    };
    let path = |t: f64| {
        Point::new(
            0.2 * (t * 0.9).cos() + 0.05 * (t * 2.3).sin(),
            0.5 + 0.15 * (t * 1.3).sin(),
        )
    };
    let robot: Vec<Point> = (0..m).map(|k| path(k as f64 / 20.0)).collect();
    let s = Similarity::new(0.8, 0.2, [0.01, -0.02], false);
    let g_len = m + lead + 30;
    let mut human = HumanGrid {
        positions_m: Vec::new(),
        valid: Vec::new(),
    };
    for g in 0..g_len {
        let t = (g as f64 - lead as f64) / 20.0;
        let p = s.apply(path(t.clamp(0.0, (m - 1) as f64 / 20.0)));
        human
            .positions_m
            .push(Point::new(p.x + noise(), p.y + noise()));
        human
            .valid
            .push(!gaps.iter().any(|&(a, b)| (a..b).contains(&g)));
    }
    (human, robot)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn accelerated_alignment_equals_the_plain_search(
        seed in any::<u64>(), m in 120usize..300, lead in 0usize..40,
        gaps in prop::collection::vec((0usize..300, 1usize..12), 0..4),
        min_overlap in prop::sample::select(vec![0.5, 0.8, 0.9, 1.0]),
    ) {
        let gaps: Vec<(usize, usize)> = gaps.iter().map(|&(a, len)| (a, a + len)).collect();
        let (human, robot) = recording(seed, m, lead, &gaps);
        let fast = prep::align(&human, &robot, min_overlap).unwrap();
        let plain = prep::align_direct(&human, &robot, min_overlap).unwrap();
        prop_assert_eq!(fast.offset_samples, plain.offset_samples);
        prop_assert!((fast.cost_m - plain.cost_m).abs() <= 1e-12 * plain.cost_m.max(1e-6));
        prop_assert_eq!(fast.offsets_searched, plain.offsets_searched);
        let expected = prep::alignment_cost(&human, &robot, fast.offset_samples).unwrap();
        prop_assert!((fast.cost_m - expected).abs() <= 1e-12 * expected.max(1e-6));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// A re-trim (a range of the shared untrimmed pairs) keeps exactly the
    /// pairs the definition keeps: `round(a·120) ≤ k ≤ M−1−round(b·120)`, human valid.
    #[test]
    fn retrim_keeps_exactly_the_defined_pairs(
        seed in any::<u64>(), m in 200usize..400, offset in -30i64..30,
        gaps in prop::collection::vec((0usize..400, 1usize..12), 0..4),
        start_s in 0.0f64..1.2, end_s in 0.0f64..1.2,
    ) {
        let gaps: Vec<(usize, usize)> = gaps.iter().map(|&(a, len)| (a, a + len)).collect();
        let (human, robot) = recording(seed, m, 10, &gaps);
        let zero = PrepOptions { trim_start_s: 0.0, trim_end_s: 0.0, ..PrepOptions::default() };
        let options = PrepOptions { trim_start_s: start_s, trim_end_s: end_s, ..PrepOptions::default() };
        let k_first = (start_s * 120.0).round() as i64;
        let k_last = m as i64 - 1 - (end_s * 120.0).round() as i64;
        let expected: Vec<(u32, Point, Point)> = (0..m as i64)
            .filter(|&k| k >= k_first && k <= k_last)
            .filter_map(|k| {
                let g = k + offset;
                let valid = g >= 0 && (g as usize) < human.len() && human.valid[g as usize];
                valid.then(|| (k as u32, human.positions_m[g as usize], robot[k as usize]))
            })
            .collect();
        let untrimmed = prep::trim_pairs(&human, &robot, offset, &zero).unwrap();
        match untrimmed.retrim(robot.len(), &options) {
            Ok(trimmed) => {
                let p = trimmed.as_ref();
                let got: Vec<(u32, Point, Point)> = (0..p.len())
                    .map(|i| (p.sample_index[i], p.human_m[i], p.robot_m[i]))
                    .collect();
                prop_assert_eq!(&got, &expected);
                prop_assert_eq!(trimmed, prep::trim_pairs(&human, &robot, offset, &options).unwrap());
            }
            Err(PrepError::TooShortForTrim { pairs, .. }) => {
                prop_assert_eq!(pairs, expected.len());
                prop_assert!((pairs as u64) < warpbench::fit::MIN_PAIRS);
            }
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}

#[test]
fn alignment_finds_the_planted_delay() {
    let (human, robot) = recording(3, 400, 23, &[(50, 55)]);
    assert_eq!(prep::align(&human, &robot, 0.9).unwrap().offset_samples, 23);
}

proptest! {
    /// A path in a plane tilted less than 40° from a coordinate plane is
    /// aligned in that coordinate plane, whatever its in-plane shape.
    #[test]
    fn the_alignment_plane_is_the_coordinate_plane_nearest_the_path(
        axis in 0usize..3,
        tilt_rad in -0.7f64..0.7,
        turn_rad in -3.1f64..3.1,
        seed in any::<u64>(),
    ) {
        use rand::{Rng, SeedableRng};
        use warpbench::fit::Point3;
        use warpbench::prep::AlignmentPlane;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        // In-plane points (u, v) of a 2-D cloud, put in the plane across `axis`.
        let normal_axis = nalgebra::Vector3::ith(axis, 1.0);
        let tilt = nalgebra::Rotation3::from_axis_angle(
            &nalgebra::Unit::new_normalize(nalgebra::Vector3::ith((axis + 1) % 3, 1.0)),
            tilt_rad,
        ) * nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(normal_axis), turn_rad);
        let (e1, e2) = (nalgebra::Vector3::ith((axis + 1) % 3, 1.0), nalgebra::Vector3::ith((axis + 2) % 3, 1.0));
        let points: Vec<Point3> = (0..200)
            .map(|_| {
                let (u, v) = (rng.random_range(-0.2..0.2), rng.random_range(-0.05..0.05));
                Point3::from(tilt * (e1 * u + e2 * v) + nalgebra::Vector3::new(0.1, 0.4, -0.1))
            })
            .collect();
        let expected = [AlignmentPlane::Sagittal, AlignmentPlane::Frontal, AlignmentPlane::Horizontal][axis];
        prop_assert_eq!(AlignmentPlane::of_points(&points), expected);
    }
}

#[test]
fn a_planar_path_is_aligned_from_above() {
    use warpbench::fit::Point3;
    use warpbench::prep::AlignmentPlane;
    let points: Vec<Point3> = (0..50)
        .map(|i| Point3::new((i as f64 * 0.3).sin(), (i as f64 * 0.7).cos(), 0.0))
        .collect();
    assert_eq!(
        AlignmentPlane::of_points(&points),
        AlignmentPlane::Horizontal
    );
    assert_eq!(
        AlignmentPlane::of_points(&points[..2]),
        AlignmentPlane::Horizontal
    );
    assert_eq!(
        AlignmentPlane::Frontal.project(Point3::new(1.0, 2.0, 3.0)),
        Point::new(1.0, 3.0)
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// The auto rule: the set trims wherever they keep at least half of the
    /// recording (`d ≥ 2·(a + b)`), else 10 % of `d` at each end, never more
    /// than the set trim; the fixed rule: the set trims always. The trimmed
    /// pairs are exactly those of the fixed rule with the trims it chose.
    #[test]
    fn auto_trims_fit_a_short_recording_by_the_stated_rule(
        seed in any::<u64>(), m in 40usize..3000,
        start_s in 0.0f64..25.0, end_s in 0.0f64..5.0,
    ) {
        let duration_s = (m - 1) as f64 / 120.0;
        let fixed = PrepOptions::with_trims(start_s, end_s);
        let auto = fixed.with_rule(prep::TrimRule::Auto);
        prop_assert_eq!(
            fixed.trims_for(duration_s),
            prep::AppliedTrim { start_s, end_s, shortened: false }
        );
        let chosen = auto.trims_for(duration_s);
        if duration_s >= 2.0 * (start_s + end_s) {
            prop_assert_eq!(chosen, prep::AppliedTrim { start_s, end_s, shortened: false });
        } else {
            prop_assert!(chosen.shortened);
            prop_assert_eq!(chosen.start_s, (0.1 * duration_s).min(start_s));
            prop_assert_eq!(chosen.end_s, (0.1 * duration_s).min(end_s));
        }
        let (human, robot) = recording(seed, m, 0, &[]);
        let as_chosen = PrepOptions::with_trims(chosen.start_s, chosen.end_s);
        match (
            prep::trim_pairs(&human, &robot, 0, &auto),
            prep::trim_pairs(&human, &robot, 0, &as_chosen),
        ) {
            (Ok(a), Ok(b)) => prop_assert_eq!(a, b),
            (Err(a), Err(b)) => prop_assert_eq!(a, b),
            (a, b) => prop_assert!(false, "auto {a:?}, as chosen {b:?}"),
        }
    }
}

/// The auto rule in words, and what it did to a study's recordings.
#[test]
fn the_trim_summary_says_what_the_rule_did() {
    let fixed = PrepOptions::default();
    assert_eq!(fixed.trim_summary(&[7.4, 93.0]), "trims 20 s + 2 s");
    let auto = fixed.with_rule(prep::TrimRule::Auto);
    assert_eq!(
        auto.trim_summary(&[93.0, 60.0]),
        "trims auto: every recording takes 20 s + 2 s"
    );
    assert_eq!(
        auto.trim_summary(&[7.4, 5.0, 93.0]),
        "trims auto: 2 of 3 recordings (under 44 s) lose 10 % at each end (0.5–0.7 s), the others 20 s + 2 s"
    );
    assert_eq!(
        auto.trim_summary(&[8.0, 8.0]),
        "trims auto: 2 of 2 recordings (under 44 s) lose 10 % at each end (0.8 s)"
    );
}
