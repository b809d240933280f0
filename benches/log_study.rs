//! Logging the whole demo study to `.rrd` (target: ≤ 2 s, a file a
//! lab can mail): the same `viz::rerun::study_rrd` that `warpbench log` runs,
//! after the study is loaded. Prints the encoded size once.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use criterion::{Criterion, criterion_group, criterion_main};
use warpbench::demo::demo_study;
use warpbench::progress::NoProgress;
use warpbench::sim::SimOptions;
use warpbench::viz::rerun::{LogOptions, study_rrd};

fn log_study(c: &mut Criterion) {
    let study = demo_study::<warpbench::fit::Planar>(
        &SimOptions::default(),
        &Default::default(),
        &NoProgress,
    )
    .expect("demo study")
    .study;
    let hidden = NoProgress;
    let (bytes, summary) =
        study_rrd::<warpbench::fit::Planar>(&study, &LogOptions::default(), &hidden).expect("logs");
    println!(
        "demo study .rrd at the default 10 Hz: {:.1} MB, {} recordings",
        bytes.len() as f64 / 1e6,
        summary.recordings
    );
    let mut group = c.benchmark_group("log");
    group.sample_size(10);
    group.bench_function("demo study to .rrd bytes (10 Hz)", |b| {
        b.iter(|| {
            study_rrd::<warpbench::fit::Planar>(&study, &LogOptions::default(), &hidden)
                .expect("logs")
        })
    });
    group.finish();
}

criterion_group!(benches, log_study);
criterion_main!(benches);
