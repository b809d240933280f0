//! Benchmarks of an arm from its URDF (the shared PR2 and SO-101
//! descriptions): forward kinematics per configuration, warm-started
//! inverse kinematics along a slowly moving path (its p95 printed), one
//! demo recording driven through the SO-101 (times real time printed), the
//! demo study's reach table and its simulated task study on the SO-101.
//! Skips, saying so, without `../shared/robots` beside the checkout.
//!
//! Run: `cargo bench --no-default-features --bench robot`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use warpbench::demo::demo_study;
use warpbench::eval::protocol::{StudyStats, Test, fit_unit};
use warpbench::fit::{Model, Planar, Point3};
use warpbench::prep::PrepOptions;
use warpbench::progress::NoProgress;
use warpbench::robot::choice::Robot;
use warpbench::robot::urdf::workspace::{quasi_random_configuration, swept_configuration};
use warpbench::robot::urdf::{Chain, ChainSpec, IkOptions};
use warpbench::sim::SimOptions;

fn chain(file: &str, base: Option<&str>, tip: Option<&str>) -> Option<Chain> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/robots")
        .join(file);
    if !path.is_file() {
        eprintln!(
            "skipped: no {} (the shared robot descriptions)",
            path.display()
        );
        return None;
    }
    let spec = ChainSpec {
        base_link: base.map(str::to_owned),
        tip_link: tip.map(str::to_owned),
        ..Default::default()
    };
    Some(warpbench::io::urdf::load_chain(&path, &spec).unwrap())
}

/// The tip along a slow sweep of the joints ([`swept_configuration`]).
fn slow_path(chain: &Chain) -> Vec<Point3> {
    (0..2000)
        .map(|k| {
            let q = swept_configuration(chain, k);
            chain.study_frame.to_study(chain.tip_position_base(&q))
        })
        .collect()
}

fn bench_kinematics(c: &mut Criterion) {
    let (Some(pr2), Some(so101)) = (
        chain(
            "pr2/pr2.urdf",
            Some("torso_lift_link"),
            Some("r_wrist_roll_link"),
        ),
        chain("so101/so101_new_calib.urdf", None, None),
    ) else {
        return;
    };
    let mut group = c.benchmark_group("robot");
    for (name, chain) in [("pr2_7_joint", &pr2), ("so101_5_joint", &so101)] {
        let configurations: Vec<Vec<f64>> = (0..1024)
            .map(|k| quasi_random_configuration(chain, k))
            .collect();
        group.throughput(Throughput::Elements(configurations.len() as u64));
        group.bench_function(format!("fk/{name}"), |b| {
            b.iter(|| {
                configurations
                    .iter()
                    .map(|q| chain.tip_position_base(black_box(q)).x)
                    .sum::<f64>()
            })
        });
        let path = slow_path(chain);
        let options = IkOptions::default();
        group.throughput(Throughput::Elements(path.len() as u64));
        group.bench_function(format!("ik_warm_path/{name}"), |b| {
            b.iter(|| {
                let mut q = chain.home();
                for target in &path {
                    q = chain.ik_study(black_box(*target), &q, &options).q;
                }
                q
            })
        });
        // The p95 of one warm solve (the first ten walk from home).
        let mut q = chain.home();
        let mut times: Vec<Duration> = path
            .iter()
            .map(|target| {
                let start = Instant::now();
                q = chain.ik_study(*target, &q, &options).q;
                start.elapsed()
            })
            .skip(10)
            .collect();
        times.sort();
        eprintln!(
            "robot/ik_warm_path/{name}: p95 {:.1} µs a target",
            times[times.len() * 95 / 100].as_secs_f64() * 1e6
        );
    }
    group.finish();
}

fn bench_study(c: &mut Criterion) {
    let Some(so101) = chain("so101/so101_new_calib.urdf", None, None) else {
        return;
    };
    let chain = Arc::new(so101);
    let study = demo_study::<Planar>(&SimOptions::default(), &PrepOptions::default(), &NoProgress)
        .unwrap()
        .study;
    let stats = StudyStats::new(&study, 60).unwrap();
    let mapping = fit_unit(
        &study,
        &stats,
        Test::OtherRecordings,
        (0, 0),
        Model::VariableSimilarity,
        false,
    )
    .unwrap();
    let human_m = study.subjects[0].recordings[0]
        .prepared
        .pairs
        .as_ref()
        .human_m;
    let robot = Robot::Chain(chain.clone());
    let mut group = c.benchmark_group("robot");
    group.sample_size(10);
    let recording_s = human_m.len() as f64 / warpbench::SAMPLE_RATE_HZ;
    group.bench_function("teleop/so101_one_recording", |b| {
        b.iter(|| warpbench::teleop::drive_robot(&robot, &mapping, black_box(human_m), 120.0))
    });
    let start = Instant::now();
    let _ = warpbench::teleop::drive_robot(&robot, &mapping, human_m, 120.0);
    eprintln!(
        "robot/teleop/so101_one_recording: {recording_s:.1} s of recording, {:.0}× real time",
        recording_s / start.elapsed().as_secs_f64()
    );
    let mappings: Vec<_> = warpbench::eval::subject_mappings(&study, &stats, false)
        .unwrap()
        .into_iter()
        .map(Result::ok)
        .collect();
    group.bench_function("reach_table/so101_demo", |b| {
        b.iter(|| warpbench::reach::reach_table::<Planar>(&study, &mappings, chain.as_ref()))
    });
    let options = warpbench::task::TaskStudyOptions {
        spec: warpbench::task::TaskSpec::default(),
        test: Test::OtherRecordings,
        models: Model::ALL.to_vec(),
        subjects: (0..study.subjects.len()).collect(),
        seed: warpbench::task::DEFAULT_SEED,
        params: warpbench::task::OperatorParams::default(),
        robot: robot.clone(),
        centre_m: None,
    };
    let truth = warpbench::sim::subjects(&SimOptions::default());
    group.bench_function("task/so101_demo", |b| {
        b.iter(|| warpbench::task::run_study(&study, &stats, Some(&truth), &options).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench_kinematics, bench_study);
criterion_main!(benches);
