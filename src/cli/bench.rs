//! `warpbench bench`: DESIGN.md §5's targets measured by the binary itself
//! (no criterion build needed), on the paper-sized demo study (9 × 14
//! recordings). Each slider is moved through the window's own refit path
//! (`gui::refit::Refitter`) and re-logged the way the window logs it
//! (`gui::app::log_refit_views`) into an in-memory Rerun stream feeding a
//! viewer log channel, then flushed — everything between a slider move and
//! the viewer's next ingest, without a window.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;

use crate::eval::{self, StudyStats, Test, ValidateOptions};
use crate::fit::grid::{Grid, GridSpec};
use crate::fit::{Mapping, Model, Point};
use crate::gui::app::log_refit_views;
use crate::gui::refit::{RefitRequest, Refitter};
use crate::io::mcap::{Compression, write_session};
use crate::io::study_folder::{self, LoadOptions};
use crate::progress::NoProgress;
use crate::sim::{self, SimOptions};
use crate::study::Study;
use crate::viz::entities::APPLICATION_ID;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Print `{"profile":…,"targets":[…]}` instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Moves per slider (p50/p95 over them).
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u32).range(5..=10_000))]
    pub moves: u32,
    /// An existing study folder for `load/study` (default: the demo study, written to a temporary folder).
    #[arg(long, value_name = "DIR")]
    pub study: Option<PathBuf>,
}

/// One measured target.
#[derive(Clone, Debug, Serialize)]
struct Target {
    name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    p50_ms: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    p95_ms: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ms: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    target_ms: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ns_per_point: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    target_ns: Option<f64>,
    holds: bool,
}

#[derive(Serialize)]
struct Report {
    profile: &'static str,
    targets: Vec<Target>,
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// p50/p95 of `times` against `target_ms` (the p95 must hold).
fn spread(name: &str, mut times: Vec<Duration>, target_ms: f64) -> Target {
    times.sort();
    let (p50, p95) = (ms(percentile(&times, 0.5)), ms(percentile(&times, 0.95)));
    Target {
        name: name.to_owned(),
        p50_ms: Some(p50),
        p95_ms: Some(p95),
        ms: None,
        target_ms: Some(target_ms),
        ns_per_point: None,
        target_ns: None,
        holds: p95 <= target_ms,
    }
}

/// The best of `runs` wall times of `work`, against `target_ms`.
fn best_of(name: &str, runs: usize, target_ms: f64, mut work: impl FnMut()) -> Target {
    let best = (0..runs)
        .map(|_| {
            let start = Instant::now();
            work();
            start.elapsed()
        })
        .min()
        .unwrap_or_default();
    Target {
        name: name.to_owned(),
        p50_ms: None,
        p95_ms: None,
        ms: Some(ms(best)),
        target_ms: Some(target_ms),
        ns_per_point: None,
        target_ns: None,
        holds: ms(best) <= target_ms,
    }
}

/// A request that changes one slider, move `i`.
type Move = fn(&RefitRequest, &Study, usize) -> RefitRequest;

fn sliders() -> Vec<(&'static str, Move)> {
    vec![
        ("slider/model", |b, _, i| RefitRequest {
            model: Model::ALL[i % 4],
            ..b.clone()
        }),
        ("slider/split", |b, _, i| RefitRequest {
            test: Test::ALL[i % 4],
            ..b.clone()
        }),
        ("slider/segment_s", |b, _, i| RefitRequest {
            segment_s: 0.3 + 0.05 * (i % 20) as f64,
            ..b.clone()
        }),
        ("slider/trim_start_s", |b, _, i| RefitRequest {
            trim_start_s: 10.0 + (i % 20) as f64,
            ..b.clone()
        }),
        ("slider/trim_end_s", |b, _, i| RefitRequest {
            trim_end_s: 0.5 * (i % 10) as f64,
            ..b.clone()
        }),
        ("slider/centring", |b, _, i| RefitRequest {
            centred: i % 2 == 0,
            ..b.clone()
        }),
        ("slider/subject", |b, study, i| {
            let subject = &study.subjects[i % study.subjects.len()];
            RefitRequest {
                subject: subject.id.clone(),
                recording: subject.recordings[0].name.clone(),
                ..b.clone()
            }
        }),
        ("slider/recording", |b, study, i| {
            let subject = study.subject(&b.subject).unwrap_or(&study.subjects[0]);
            RefitRequest {
                recording: subject.recordings[i % subject.recordings.len()]
                    .name
                    .clone(),
                ..b.clone()
            }
        }),
    ]
}

/// Each slider moved `moves` times through the window's refit and re-log.
fn slider_targets(study: &Arc<Study>, moves: usize) -> Result<Vec<Target>> {
    let (sender, receiver) = re_log_channel::log_channel(re_log_channel::LogSource::Sdk);
    let rec = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .buffered()
        .context("an in-memory stream")?;
    rec.set_sink(Box::new(rerun::sink::CallbackSink::new(move |msgs| {
        for msg in msgs {
            let _ = sender.send(msg.clone().into());
        }
    })));
    // Drained as the viewer would, so the channel never backs up.
    std::thread::spawn(move || while receiver.recv().is_ok() {});
    let grid = Grid::regular(&GridSpec::default())?;
    let first = &study.subjects[0];
    let base = RefitRequest {
        subject: first.id.clone(),
        recording: first.recordings[0].name.clone(),
        model: Model::VariableSimilarity,
        test: Test::OtherRecordings,
        segment_s: 0.5,
        trim_start_s: 20.0,
        trim_end_s: 2.0,
        centred: true,
    };
    let mut targets = Vec::new();
    for (name, change) in sliders() {
        let mut refitter = Refitter::new(study.clone());
        refitter.refit(&base).map_err(anyhow::Error::msg)?;
        let mut times = Vec::with_capacity(moves);
        for i in 0..moves {
            let request = change(&base, study, i + 1);
            let start = Instant::now();
            let refit = refitter.refit(&request).map_err(anyhow::Error::msg)?;
            log_refit_views(&rec, &refit, &grid)?;
            rec.flush_blocking()?;
            times.push(start.elapsed());
        }
        targets.push(spread(name, times, 16.0));
    }
    Ok(targets)
}

/// ns per point of `Mapping::apply` over `points`.
fn apply_ns(mapping: &Mapping, points: &[Point]) -> f64 {
    let rounds = 20;
    let best = (0..rounds)
        .map(|_| {
            let start = Instant::now();
            let mut sum = 0.0;
            for &p in points {
                let q = mapping.apply(std::hint::black_box(p));
                sum += q.x + q.y;
            }
            std::hint::black_box(sum);
            start.elapsed()
        })
        .min()
        .unwrap_or_default();
    best.as_secs_f64() * 1e9 / points.len() as f64
}

/// `warpbench bench`.
pub fn bench_command(args: &BenchArgs) -> Result<()> {
    let profile = if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    };
    if profile == "debug" {
        eprintln!("bench: a debug build; the targets are for the release binary");
    }
    let mut targets = Vec::new();

    // load/study: read + pre-process of the study on disk.
    let sim_options = SimOptions::default();
    let written;
    let dir = match &args.study {
        Some(dir) => dir.clone(),
        None => {
            eprintln!("bench: writing the demo study (9 × 14 sessions) to a temporary folder …");
            written = tempfile::tempdir().context("a temporary folder")?;
            let simulator = sim::Simulator::new(sim_options);
            let plan = simulator.plan();
            use rayon::prelude::*;
            plan.par_iter().try_for_each(|planned| {
                write_session(
                    &written.path().join(format!("{}.mcap", planned.name)),
                    &simulator.recording(planned),
                    Compression::Zstd,
                )
            })?;
            written.path().to_owned()
        }
    };
    let mut loaded = None;
    let load = best_of("load/study", 3, 2000.0, || {
        loaded = Some(study_folder::load_study(
            &dir,
            &LoadOptions::default(),
            &NoProgress,
        ));
    });
    let study = Arc::new(
        loaded
            .context("loaded")?
            .with_context(|| format!("{}", dir.display()))?
            .study,
    );
    targets.push(load);

    // validate/4x4 after loading.
    targets.push(best_of("validate/4x4", 5, 100.0, || {
        let _ = eval::validate(&study, None, &ValidateOptions::default());
    }));

    // run_one: one test × model over the whole study.
    let stats = StudyStats::new(&study, 60)?;
    for (test, model) in [
        (Test::SameRecording, Model::VariableSimilarity),
        (Test::OtherRecordings, Model::Affine),
        (Test::OtherSubjects, Model::Similarity),
    ] {
        let name = format!("run_one/test{}/{}", test.number(), model.name());
        targets.push(best_of(&name, 5, 10.0, || {
            let _ = eval::protocol::run_one(&study, &stats, test, model, false, true);
        }));
    }

    targets.extend(slider_targets(&study, args.moves as usize)?);

    // apply: ns per point on a recording's human path.
    let mappings = eval::subject_mappings(&study, &stats, false)?;
    let points = &study.subjects[0].recordings[0].prepared.pairs.human_m;
    for (model, mapping) in mappings[0].iter() {
        let ns = apply_ns(mapping, points);
        let target_ns = if model == Model::VariableSimilarity {
            60.0
        } else {
            20.0
        };
        targets.push(Target {
            name: format!("apply/{}", model.name()),
            p50_ms: None,
            p95_ms: None,
            ms: None,
            target_ms: None,
            ns_per_point: Some(ns),
            target_ns: Some(target_ns),
            holds: ns <= target_ns,
        });
    }

    let report = Report { profile, targets };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "{:<32} {:>10} {:>10} {:>10}  holds ({} build)",
            "target", "measured", "p95", "target", report.profile
        );
        for t in &report.targets {
            let (measured, p95, target) = match (t.ms, t.p50_ms, t.ns_per_point) {
                (Some(v), _, _) => (
                    format!("{v:.2} ms"),
                    String::new(),
                    format!("{:.0} ms", t.target_ms.unwrap_or(0.0)),
                ),
                (_, Some(p50), _) => (
                    format!("{p50:.2} ms"),
                    format!("{:.2} ms", t.p95_ms.unwrap_or(0.0)),
                    format!("{:.0} ms", t.target_ms.unwrap_or(0.0)),
                ),
                (_, _, Some(ns)) => (
                    format!("{ns:.1} ns/pt"),
                    String::new(),
                    format!("{:.0} ns/pt", t.target_ns.unwrap_or(0.0)),
                ),
                _ => Default::default(),
            };
            println!(
                "{:<32} {measured:>10} {p95:>10} {target:>10}  {}",
                t.name,
                if t.holds { "yes" } else { "NO" }
            );
        }
    }
    Ok(())
}
