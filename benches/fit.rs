//! Benchmarks of the fitting core: each fit on 10 000 pairs, the
//! moments' accumulation rate, the variable similarity on 1 000 000 pairs in
//! 140 recordings, a warp of a ~10 000-vertex grid, `Mapping::apply` and
//! the teleoperation loop's drive.
//!
//! Run: `cargo bench --bench fit`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use warpbench::fit::grid::{Grid, GridSpec};
use warpbench::fit::{self, ArmLengths, FitOptions, FitStats, Model, Moments, Pairs, Point};

/// A looping human path and a warped robot copy, `n` pairs at 120 Hz.
fn recording(n: usize, phase: f64) -> Pairs {
    let human: Vec<Point> = (0..n)
        .map(|i| {
            let t = i as f64 / 120.0;
            Point::new(
                0.1 + 0.2 * (2.0 * std::f64::consts::PI * 0.31 * t + phase).sin(),
                0.45 + 0.15 * (2.0 * std::f64::consts::PI * 0.47 * t + 2.0 * phase).sin(),
            )
        })
        .collect();
    let robot = human
        .iter()
        .map(|p| {
            let theta = -0.3 * p.x;
            let (s, c) = theta.sin_cos();
            Point::new(
                1.3 * (p.x * c - p.y * s) + 0.05,
                1.3 * (p.x * s + p.y * c) - 0.1 + 0.02 * p.x * p.x,
            )
        })
        .collect();
    Pairs::contiguous(human, robot).expect("equal lengths")
}

fn options() -> FitOptions {
    FitOptions {
        allow_reflection: false,
        arms: ArmLengths::new(0.62, 0.821).ok(),
    }
}

fn bench_fits(c: &mut Criterion) {
    let pairs = recording(10_000, 0.3);
    let mut group = c.benchmark_group("fit_10k_pairs");
    group.throughput(Throughput::Elements(pairs.len() as u64));
    group.bench_function("moments_only", |b| {
        b.iter(|| Moments::<4>::from_pairs(black_box(pairs.as_ref())))
    });
    for model in Model::ALL {
        group.bench_with_input(BenchmarkId::from_parameter(model), &model, |b, &model| {
            b.iter(|| {
                let stats = FitStats::from_pairs(black_box(pairs.as_ref()), 60).expect("valid");
                fit::fit(model, &stats, &options()).expect("fits")
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("moments_1m_pairs");
    let big = recording(1_000_000, 0.1);
    group.throughput(Throughput::Elements(big.len() as u64));
    group.bench_function("accumulate", |b| {
        b.iter(|| Moments::<4>::from_pairs(black_box(big.as_ref())))
    });
    group.finish();
}

fn bench_variable_similarity(c: &mut Criterion) {
    // 140 recordings of 7 143 pairs ≈ 1 000 000 pairs (≈ 60 s each at 120 Hz).
    let recordings: Vec<Pairs> = (0..140)
        .map(|i| recording(7_143, i as f64 * 0.37))
        .collect();
    let total: usize = recordings.iter().map(Pairs::len).sum();
    let mut group = c.benchmark_group("variable_similarity_1m_pairs_140_recordings");
    group.sample_size(20);
    group.throughput(Throughput::Elements(total as u64));
    group.bench_function("stats_and_fit", |b| {
        b.iter(|| {
            let stats: FitStats = recordings
                .iter()
                .map(|r| FitStats::from_pairs(r.as_ref(), 60).expect("valid"))
                .sum();
            fit::fit(Model::VariableSimilarity, &stats, &options()).expect("fits")
        })
    });
    let stats: Vec<FitStats> = recordings
        .iter()
        .map(|r| FitStats::from_pairs(r.as_ref(), 60).expect("valid"))
        .collect();
    let sum: FitStats = stats.iter().copied().sum();
    group.bench_function("leave_one_out_from_stats", |b| {
        b.iter(|| {
            stats
                .iter()
                .map(|s| {
                    fit::fit(Model::VariableSimilarity, &(sum - *s), &options()).expect("fits")
                })
                .collect::<Vec<_>>()
        })
    });
    group.finish();
}

fn bench_grid(c: &mut Criterion) {
    let spec = GridSpec {
        vertices_per_pitch: 15,
        ..GridSpec::default()
    };
    let grid = Grid::regular(&spec).expect("valid spec");
    let pairs = recording(20_000, 0.0);
    let stats = FitStats::from_pairs(pairs.as_ref(), 60).expect("valid");
    let mut group = c.benchmark_group("grid_warp");
    group.throughput(Throughput::Elements(grid.vertex_count() as u64));
    for model in [Model::Affine, Model::VariableSimilarity] {
        let mapping = fit::fit(model, &stats, &options()).expect("fits");
        group.bench_with_input(
            BenchmarkId::new(format!("{}_vertices", grid.vertex_count()), model),
            &mapping,
            |b, mapping| b.iter(|| black_box(&grid).warped(mapping)),
        );
    }
    group.finish();
}

/// `Mapping::apply` per point for each model (targets: ≤ 20 ns, ≤ 60 ns for
/// the variable similarity), and one 83 s recording's drive of the
/// teleoperation loop (`teleop::drive`, 1 kHz controller) as the real-time
/// factor's denominator.
fn bench_apply_and_drive(c: &mut Criterion) {
    let pairs = recording(10_000, 0.3);
    let stats = FitStats::from_pairs(pairs.as_ref(), 60).expect("valid");
    let mut group = c.benchmark_group("apply_10k_points");
    group.throughput(Throughput::Elements(pairs.len() as u64));
    for model in Model::ALL {
        let mapping = fit::fit(model, &stats, &options()).expect("fits");
        group.bench_with_input(BenchmarkId::from_parameter(model), &mapping, |b, m| {
            b.iter(|| {
                pairs
                    .human_m
                    .iter()
                    .map(|&p| m.apply(black_box(p)).coords.sum())
                    .sum::<f64>()
            })
        });
    }
    group.finish();
    let mapping = fit::fit(Model::VariableSimilarity, &stats, &options()).expect("fits");
    let mut group = c.benchmark_group("teleop");
    group.throughput(Throughput::Elements(pairs.len() as u64));
    group.bench_function("drive_83s_variable_similarity", |b| {
        b.iter(|| warpbench::teleop::drive(&mapping, black_box(&pairs.human_m), 120.0))
    });
    group.finish();
}

criterion_group!(
    benches,
    bench_fits,
    bench_variable_similarity,
    bench_grid,
    bench_apply_and_drive
);
criterion_main!(benches);
