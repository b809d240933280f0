//! Benchmarks of the validation on the paper-sized demo study
//! (9 subjects × 14 recordings), after loading: the full validation (4 tests
//! × 4 models, statistics included) and a single test × model; one table's
//! Tukey-Kramer p-values.
//!
//! Run: `cargo bench --bench validate`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use warpbench::demo::demo_study;
use warpbench::eval::metric::{Scratch, centred_median_error};
use warpbench::eval::protocol::{StudyStats, Test, options_for, run_one, validation_pairs};
use warpbench::eval::{ValidateOptions, validate};
use warpbench::fit::{self, Model};
use warpbench::prep::PrepOptions;
use warpbench::progress::NoProgress;
use warpbench::sim::{self, SimOptions};

fn bench_validate(c: &mut Criterion) {
    let study = demo_study::<warpbench::fit::Planar>(
        &SimOptions::default(),
        &PrepOptions::default(),
        &NoProgress,
    )
    .expect("demo study")
    .study;
    let truth = sim::truth(&SimOptions::default()).warps();
    let mut group = c.benchmark_group("validate_demo_9x14");
    group.sample_size(20);
    group.bench_function("full_4_tests_x_4_models", |b| {
        b.iter(|| {
            validate::<warpbench::fit::Planar>(black_box(&study), None, &ValidateOptions::default())
                .expect("validates")
        })
    });
    group.bench_function("full_with_recovery", |b| {
        b.iter(|| {
            validate::<warpbench::fit::Planar>(
                black_box(&study),
                Some(&truth),
                &ValidateOptions::default(),
            )
            .expect("validates")
        })
    });
    // A move of the segment length alone (1.5 → 2 s): the linear models'
    // errors taken from the earlier validation, the statistics known.
    let earlier = validate::<warpbench::fit::Planar>(
        &study,
        None,
        &ValidateOptions {
            segment_s: 1.5,
            ..ValidateOptions::default()
        },
    )
    .expect("validates")
    .0;
    let stats_2s = StudyStats::new(&study, 240).expect("stats");
    let at_2s = ValidateOptions {
        segment_s: 2.0,
        ..ValidateOptions::default()
    };
    group.bench_function("after_segment_move", |b| {
        b.iter(|| {
            warpbench::eval::validate_after_segment_move::<warpbench::fit::Planar>(
                black_box(&study),
                &at_2s,
                Some(&stats_2s),
                &earlier,
            )
            .expect("validates")
        })
    });
    group.bench_function("full_known_statistics", |b| {
        b.iter(|| {
            warpbench::eval::validate_in::<warpbench::fit::Planar>(
                black_box(&study),
                &at_2s,
                Some(&stats_2s),
                |_| Ok(None),
            )
            .expect("validates")
        })
    });
    let stats = StudyStats::new(&study, 60).expect("stats");
    for (test, model) in [
        (Test::OtherSubjects, Model::Similarity),
        (Test::SameRecording, Model::VariableSimilarity),
    ] {
        // One thread: the cost of the work itself.
        group.bench_function(
            format!("single_test{}_{}_one_thread", test.number(), model.name()),
            |b| {
                b.iter(|| {
                    let mut scratch = Scratch::default();
                    let mut total = 0.0;
                    for (s, subject) in study.subjects.iter().enumerate() {
                        for (r, recording) in subject.recordings.iter().enumerate() {
                            let options = options_for(recording, false).expect("arms");
                            let mapping = fit::fit(model, &stats.training(test, s, r), &options)
                                .expect("fits");
                            total += centred_median_error(
                                &mapping,
                                validation_pairs(test, recording),
                                &mut scratch,
                            );
                        }
                    }
                    total
                })
            },
        );
        // The refit path of the GUI: subjects in parallel.
        group.bench_function(
            format!("single_test{}_{}_run_one", test.number(), model.name()),
            |b| {
                b.iter(|| {
                    run_one(black_box(&study), &stats, test, model, false, true).expect("runs")
                })
            },
        );
    }
    group.bench_function("fit_statistics_all_recordings", |b| {
        b.iter(|| StudyStats::new(black_box(&study), 60).expect("stats"))
    });
    group.finish();
}

/// The 3-D demo study (9 subjects × 12 recordings): the full validation and
/// the recordings' statistics at the 3-D segment length.
fn bench_validate3(c: &mut Criterion) {
    let study = demo_study::<warpbench::fit::Spatial>(
        &SimOptions::default(),
        &PrepOptions::default(),
        &NoProgress,
    )
    .expect("3-D demo study")
    .study;
    let options = ValidateOptions {
        segment_s: fit::DEFAULT_SEGMENT_3D_S,
        ..ValidateOptions::default()
    };
    let mut group = c.benchmark_group("validate3_demo_9x12");
    group.sample_size(20);
    group.bench_function("full_4_tests_x_4_models", |b| {
        b.iter(|| {
            validate::<warpbench::fit::Spatial>(black_box(&study), None, &options)
                .expect("validates")
        })
    });
    let samples = fit::segment_samples(fit::DEFAULT_SEGMENT_3D_S).expect("segment");
    group.bench_function("fit_statistics_all_recordings", |b| {
        b.iter(|| {
            StudyStats::<warpbench::fit::Spatial>::of_study(black_box(&study), samples)
                .expect("stats")
        })
    });
    group.finish();
}

/// One ANOVA table's Tukey-Kramer p-values: 4 groups, 6 pairs, at the error
/// df of a 2-subject study (3) and of a large one (10⁴).
fn bench_tukey(c: &mut Criterion) {
    let mut group = c.benchmark_group("tukey_table_4_groups");
    for df in [3.0, 24.0, 1e4] {
        group.bench_function(format!("df{df}"), |b| {
            b.iter(|| {
                let range = warpbench::eval::stats::StudentizedRange::new(4.0, black_box(df));
                range
                    .sf_each(&[0.5, 1.5, 2.5, 3.5, 5.0, 8.0])
                    .iter()
                    .sum::<f64>()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_validate, bench_validate3, bench_tukey);
criterion_main!(benches);
