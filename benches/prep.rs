//! Benchmarks of reading and pre-processing: one ~90 s session
//! read from MCAP, its robot stream resampled, its exhaustive alignment; and
//! the whole paper-sized study (9 × 14 recordings) read + pre-processed.
//!
//! Run: `cargo bench --bench prep` (writes a simulated study to a temp folder first).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use warpbench::fit::Point;
use warpbench::io::mcap::{Compression, parse_session, session_bytes};
use warpbench::io::study_folder::{self as study, LoadOptions};
use warpbench::prep::{self, PrepOptions};
use warpbench::progress::NoProgress;
use warpbench::sim::{self, SimOptions};

fn bench_one_recording(c: &mut Criterion) {
    let options = SimOptions::default();
    let simulator = sim::Simulator::new(options);
    let planned = &simulator.plan()[4];
    let session = simulator.recording(planned);
    let bytes = session_bytes(&session, Compression::Zstd).expect("encodes");
    let path = std::path::Path::new("bench.mcap");
    let human = prep::human_grid::<Point>(&session.human).expect("valid");
    let robot = prep::resample_robot::<Point>(&session.robot).expect("valid");

    let mut group = c.benchmark_group("one_recording_90s");
    group.bench_function("read_mcap", |b| {
        b.iter(|| parse_session(path, black_box(&bytes)).expect("reads"))
    });
    group.bench_function("resample", |b| {
        b.iter(|| {
            (
                prep::human_grid::<Point>(&session.human).expect("valid"),
                prep::resample_robot::<Point>(&session.robot).expect("valid"),
            )
        })
    });
    group.bench_function("align", |b| {
        b.iter(|| prep::align(black_box(&human), &robot, 0.9).expect("aligns"))
    });
    group.bench_function("simulate", |b| b.iter(|| simulator.recording(planned)));
    group.finish();
}

fn bench_study(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let options = SimOptions::default();
    let simulator = sim::Simulator::new(options);
    for planned in simulator.plan() {
        let session = simulator.recording(&planned);
        warpbench::io::mcap::write_session(
            &dir.path().join(format!("{}.mcap", planned.name)),
            &session,
            Compression::Zstd,
        )
        .expect("writes");
    }
    let mut group = c.benchmark_group("study_9x14");
    group.sample_size(10);
    group.bench_function("read_and_prepare", |b| {
        b.iter(|| {
            study::load_study(dir.path(), &LoadOptions::default(), &NoProgress).expect("loads")
        })
    });
    group.bench_function("demo_in_memory", |b| {
        b.iter(|| {
            warpbench::demo::demo_study::<warpbench::fit::Planar>(
                &options,
                &PrepOptions::default(),
                &NoProgress,
            )
            .expect("simulates")
        })
    });
    group.finish();
}

criterion_group!(benches, bench_one_recording, bench_study);
criterion_main!(benches);
