//! The bootstrap (block moments, coverage) and the ICCs: against refits
//! from the resampled pairs, against known truths, and against pingouin
//! (tests/reference/icc_reference.py).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;

use warpbench::eval::icc::icc;
use warpbench::fit::bootstrap::{self, Draw, RecordingBlocks};
use warpbench::fit::interval::percentile_interval;
use warpbench::fit::{
    FitOptions, FitStats, Model, Pairs, Planar, Point, Point3, SegmentCounts, Similarity, Space,
    Spatial,
};

use super::support::lissajous;

/// `n` pairs of `human` under `[x y]·c·T(θ) + γ` plus AR(1) noise of
/// stationary deviation `sigma_m` and coefficient `phi` per 120 Hz sample.
fn similarity_pairs(
    human: &[Point],
    truth: &Similarity,
    phi: f64,
    sigma_m: f64,
    rng: &mut ChaCha8Rng,
) -> Pairs {
    let innovation = Normal::new(0.0, sigma_m * (1.0 - phi * phi).sqrt()).unwrap();
    let start = Normal::new(0.0, sigma_m).unwrap();
    let mut noise = [start.sample(rng), start.sample(rng)];
    let robot = human
        .iter()
        .map(|&h| {
            for e in &mut noise {
                *e = phi * *e + innovation.sample(rng);
            }
            let r = truth.apply(h);
            Point::new(r.x + noise[0], r.y + noise[1])
        })
        .collect();
    Pairs::contiguous(human.to_vec(), robot).unwrap()
}

/// The statistics of `draw` rebuilt from the pairs themselves: the drawn
/// blocks' pairs concatenated and their moments taken afresh, each drawn
/// segment's similarity fitted again from its pairs.
fn refit_from_pairs<S: Space>(
    pairs: &warpbench::fit::PairsRef<'_, S::Point>,
    blocks: &RecordingBlocks<S>,
    draw: &Draw,
    segment_samples: usize,
) -> (S::Moments, S::PlaneSums) {
    let take = |v: &[S::Point]| -> Vec<S::Point> {
        draw.blocks
            .iter()
            .flat_map(|b| v[b.clone()].iter().copied())
            .collect()
    };
    let (human, robot) = (take(pairs.human_m), take(pairs.robot_m));
    let index: Vec<u32> = (0..human.len() as u32).collect();
    let resampled = warpbench::fit::PairsRef {
        human_m: &human,
        robot_m: &robot,
        sample_index: &index,
    };
    let moments = S::moments(resampled);
    let ranges: Vec<_> = blocks.segment_ranges().collect();
    let one = SegmentCounts {
        used: 1,
        ..SegmentCounts::default()
    };
    let mut planes = S::PlaneSums::default();
    for &k in &draw.segments {
        let range = ranges[k].clone();
        let window = pairs.slice(range.clone());
        let fit = S::segment(&S::moments(window), window.human_m[0]).unwrap();
        planes += S::plane_sums(&[fit], one, segment_samples);
    }
    (moments, planes)
}

/// Every parameter of every model fitted to `a` and `b` agrees to `tol`
/// (relative to the parameter, or absolute below 1).
fn same_fits<S: Space>(a: &FitStats<S>, b: &FitStats<S>, options: &FitOptions, tol: f64) {
    for model in Model::ALL {
        let (fa, fb) = (S::fit(model, a, options), S::fit(model, b, options));
        let (Ok(fa), Ok(fb)) = (fa, fb) else {
            panic!("{model}: one of the two fits failed");
        };
        for (pa, pb) in S::parameters(&fa).iter().zip(S::parameters(&fb)) {
            let scale = pa.value.abs().max(1.0);
            assert!(
                (pa.value - pb.value).abs() <= tol * scale,
                "{model} {}: {} vs {} (difference {:e})",
                pa.name,
                pa.value,
                pb.value,
                (pa.value - pb.value).abs()
            );
        }
    }
}

#[test]
fn resampling_through_block_moments_equals_refitting_each_resample_from_its_pairs() {
    let truth = Similarity::new(1.3, 0.4, [0.2, -0.1], false);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let recordings: Vec<Pairs> = [0.0, 1.3]
        .iter()
        .map(|&phase| similarity_pairs(&lissajous(4_000, phase), &truth, 0.98, 0.005, &mut rng))
        .collect();
    let (segment_samples, block_samples) = (60, 240);
    let blocks: Vec<RecordingBlocks<Planar>> = recordings
        .iter()
        .map(|p| RecordingBlocks::new(p.as_ref(), segment_samples, block_samples, 2.0).unwrap())
        .collect();
    let options = FitOptions {
        allow_reflection: false,
        arms: Some(warpbench::fit::ArmLengths::new(0.6, 0.7).unwrap()),
    };
    let mut draw = Draw::default();
    for r in 0..25 {
        // The library's resample, and the same draws made here one by one.
        let fast = bootstrap::resample(&blocks, 11, 3, r, &mut draw);
        let mut rng = bootstrap::resample_rng(11, 3, r);
        let mut slow = FitStats::<Planar>::default();
        let mut by_blocks = FitStats::<Planar>::default();
        for (pairs, blocks) in recordings.iter().zip(&blocks) {
            blocks.draw(&mut rng, &mut draw);
            assert_eq!(
                draw.blocks.iter().map(|b| b.len()).sum::<usize>(),
                pairs.len()
            );
            assert!(draw.blocks.iter().all(|b| b.len() <= block_samples));
            let (moments, planes) =
                refit_from_pairs(&pairs.as_ref(), blocks, &draw, segment_samples);
            slow += FitStats { moments, planes };
            by_blocks += blocks.stats(&draw);
        }
        assert_eq!(
            fast, by_blocks,
            "resample {r}: the library draws as documented"
        );
        assert_eq!(fast.moments.count(), slow.moments.count());
        same_fits(&fast, &slow, &options, 1e-12);
    }
}

#[test]
fn block_moments_equal_refits_in_space_too() {
    // A tilted helix: the 3-D fits are determined (no planar degeneracy).
    let n = 3_000;
    let human: Vec<Point3> = (0..n)
        .map(|i| {
            let t = i as f64 / 120.0;
            let (s, c) = (2.0 * std::f64::consts::PI * 0.3 * t).sin_cos();
            Point3::new(0.2 * c, 0.4 + 0.15 * s, 0.1 * (0.7 * t).sin() + 0.05 * s)
        })
        .collect();
    let robot: Vec<Point3> = human
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let w = (i as f64 * 0.37).sin() * 0.003;
            Point3::new(
                1.1 * h.x - 0.2 * h.y + w,
                0.2 * h.x + 1.1 * h.y + 0.1,
                0.9 * h.z - w,
            )
        })
        .collect();
    let pairs = Pairs::contiguous(human, robot).unwrap();
    let blocks = RecordingBlocks::<Spatial>::new(pairs.as_ref(), 360, 240, 2.0).unwrap();
    let mut draw = Draw::default();
    for r in 0..10 {
        let mut rng = bootstrap::resample_rng(1, 2, r);
        blocks.draw(&mut rng, &mut draw);
        let fast = blocks.stats(&draw);
        let (moments, _) = refit_from_pairs(&pairs.as_ref(), &blocks, &draw, 360);
        for model in [Model::Similarity, Model::Affine] {
            let a = Spatial::fit(model, &fast, &FitOptions::default()).unwrap();
            let slow = FitStats::<Spatial> {
                moments,
                planes: fast.planes,
            };
            let b = Spatial::fit(model, &slow, &FitOptions::default()).unwrap();
            for (pa, pb) in Spatial::parameters(&a).iter().zip(Spatial::parameters(&b)) {
                assert!(
                    (pa.value - pb.value).abs() <= 1e-12 * pa.value.abs().max(1.0),
                    "{model} {}: {} vs {}",
                    pa.name,
                    pa.value,
                    pb.value
                );
            }
        }
    }
}

/// Of `replicates` recordings from a known similarity with AR(1) noise,
/// the share whose bootstrap 95 % intervals (blocks of `block_samples`)
/// cover the true scale and the true rotation.
fn coverage(block_samples: usize, replicates: u64, resamples: usize) -> (f64, f64) {
    let truth = Similarity::new(1.2, 0.3, [0.1, 0.05], false);
    let human = lissajous(60 * 120, 0.0);
    let covered: Vec<(bool, bool)> = (0..replicates)
        .into_par_iter()
        .map(|replicate| {
            let mut rng = ChaCha8Rng::seed_from_u64(1000 + replicate);
            let pairs = similarity_pairs(&human, &truth, 0.98, 0.005, &mut rng);
            let blocks =
                RecordingBlocks::<Planar>::new(pairs.as_ref(), 60, block_samples, 0.0).unwrap();
            let mut draw = Draw::default();
            let (mut scales, mut thetas) = (Vec::new(), Vec::new());
            for r in 0..resamples {
                let stats =
                    bootstrap::resample(std::slice::from_ref(&blocks), 7, replicate, r, &mut draw);
                let fit = Similarity::fit(&stats.moments, false).unwrap();
                scales.push(fit.scale);
                thetas.push(fit.theta_rad());
            }
            let scale = percentile_interval(&mut scales, 0.95).unwrap();
            let theta = percentile_interval(&mut thetas, 0.95).unwrap();
            (
                scale.contains(truth.scale),
                theta.contains(truth.theta_rad()),
            )
        })
        .collect();
    let share = |f: fn(&(bool, bool)) -> bool| {
        covered.iter().filter(|c| f(c)).count() as f64 / replicates as f64
    };
    (share(|c| c.0), share(|c| c.1))
}

#[test]
fn block_intervals_cover_the_truth_and_an_iid_bootstrap_does_not() {
    // 2 000 replicates put the share within ±1 % (one standard error 0.6 %);
    // the iid bootstrap's failure shows in 400 (and costs 240 times the draws).
    let (block_scale, block_theta) = coverage(240, 2_000, 1000);
    let (iid_scale, iid_theta) = coverage(1, 400, 200);
    eprintln!(
        "coverage: 2 s blocks (2000 replicates) scale {block_scale:.3}, rotation {block_theta:.3}; \
         one-sample blocks (400) scale {iid_scale:.3}, rotation {iid_theta:.3}"
    );
    for (what, share) in [("scale", block_scale), ("rotation", block_theta)] {
        assert!(
            (0.92..=0.98).contains(&share),
            "2 s blocks cover the true {what} in {share} of the replicates"
        );
    }
    for (what, share) in [("scale", iid_scale), ("rotation", iid_theta)] {
        assert!(
            share < 0.75,
            "one-sample blocks (iid) should cover the true {what} markedly less often: {share}"
        );
    }
}

#[test]
fn a_block_longer_than_the_recording_is_an_error() {
    let pairs = Pairs::contiguous(lissajous(100, 0.0), lissajous(100, 0.1)).unwrap();
    let error = RecordingBlocks::<Planar>::new(pairs.as_ref(), 60, 240, 2.0).unwrap_err();
    let text = error.to_string();
    assert!(
        text.contains("240 samples") && text.contains("100 pairs"),
        "{text}"
    );
    let zero = bootstrap::BootstrapOptions {
        resamples: 0,
        ..Default::default()
    };
    assert!(zero.block_samples().is_err());
}

/// The window's one-subject verdict is the study's entry for that subject,
/// and a subject test 3 never saw has none.
#[test]
fn one_subjects_warp_verdict_is_its_entry_of_the_studys() {
    use warpbench::eval::uncertainty::{subject_warp_verdict, warp_verdicts};
    let options = warpbench::sim::SimOptions {
        seed: 5,
        subjects: 2,
    };
    let study = warpbench::demo::demo_study::<Planar>(
        &options,
        &Default::default(),
        &warpbench::progress::NoProgress,
    )
    .unwrap()
    .study;
    let (validation, _) =
        warpbench::eval::validate::<Planar>(&study, None, &Default::default()).unwrap();
    let bootstrap = bootstrap::BootstrapOptions {
        resamples: 200,
        ..Default::default()
    };
    let all = warp_verdicts(&validation, &bootstrap);
    assert_eq!(all.len(), 2);
    for subject in &study.subjects {
        let one = subject_warp_verdict(&validation, &subject.id, &bootstrap).unwrap();
        assert_eq!(one, all[&subject.id]);
    }
    assert!(subject_warp_verdict(&validation, "nobody", &bootstrap).is_none());
}

/// The panel and the table name a parameter without the unit its value shows.
#[test]
fn labels_drop_the_unit_the_value_shows() {
    use warpbench::eval::uncertainty::{ParameterInterval, label_text, value_text};
    let p = |name, unit| ParameterInterval {
        name,
        unit,
        value: 0.5,
        ci95: warpbench::fit::interval::Interval { lo: 0.25, hi: 1.0 },
    };
    let cases = [
        (p("theta_c_rad", "rad"), "theta_c", "28.65°"),
        (p("offset_x_c_m", "m"), "offset_x_c", "500.00 mm"),
        (p("theta_a_rad_per_m", "rad/m"), "theta_a", "0.5000 rad/m"),
        (p("scale_a_per_m", "1/m"), "scale_a", "0.5000 1/m"),
        (p("offset_x_a", ""), "offset_x_a", "0.5000"),
        // A name that does not end in its unit keeps it whole.
        (p("scale_d", "1/m"), "scale_d", "0.5000 1/m"),
    ];
    for (parameter, label, value) in cases {
        assert_eq!(label_text(&parameter), label);
        assert_eq!(value_text(&parameter, parameter.value), value);
    }
}

/// Tables and the ICCs `pingouin.intraclass_corr` gives for them
/// (tests/reference/icc_reference.py): ICC(A,1) = ICC(2,1), ICC(C,1) = ICC(3,1).
#[test]
fn iccs_equal_pingouin() {
    for case in ICC_CASES {
        let table: Vec<Vec<f64>> = case.table.iter().map(|r| r.to_vec()).collect();
        let got = icc(&table).unwrap();
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-9,
                "{}: {what} {a} vs pingouin {b}",
                case.name
            );
        };
        close(got.icc_2_1, case.icc_2_1, "ICC(2,1)");
        close(got.icc_3_1, case.icc_3_1, "ICC(3,1)");
        close(got.ci95_2_1.lo, case.ci_2_1[0], "ICC(2,1) low");
        close(got.ci95_2_1.hi, case.ci_2_1[1], "ICC(2,1) high");
        close(got.ci95_3_1.lo, case.ci_3_1[0], "ICC(3,1) low");
        close(got.ci95_3_1.hi, case.ci_3_1[1], "ICC(3,1) high");
    }
}

#[test]
fn icc_of_identical_sessions_has_no_interval_and_a_constant_shift_lowers_only_agreement() {
    let same: Vec<Vec<f64>> = (0..5).map(|i| vec![i as f64, i as f64]).collect();
    assert!(icc(&same).is_err());
    // Session 2 = session 1 + 1 + tiny noise: consistency ≈ 1, agreement lower.
    let shifted: Vec<Vec<f64>> = (0..6)
        .map(|i| {
            let v = i as f64;
            vec![v, v + 1.0 + 0.01 * ((i * 7 % 3) as f64 - 1.0)]
        })
        .collect();
    let r = icc(&shifted).unwrap();
    assert!(r.icc_3_1 > 0.999, "{r:?}");
    assert!(r.icc_2_1 < r.icc_3_1 - 0.05, "{r:?}");
    assert!(icc(&[vec![1.0, 2.0]]).is_err());
}

struct IccCase {
    name: &'static str,
    table: &'static [&'static [f64]],
    icc_2_1: f64,
    icc_3_1: f64,
    ci_2_1: [f64; 2],
    ci_3_1: [f64; 2],
}

include!("icc_cases.rs");
