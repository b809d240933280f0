//! The GUI's slider path on the demo study: refit through the core
//! (`gui::refit::Refitter`) and re-log the views into an in-process Rerun
//! stream whose sink feeds a viewer log channel — what the window does
//! between a slider move and the next frame, minus the viewer's own ingest
//! and paint. Reports p50/p95 over many moves (criterion reports means and
//! medians only, so this bench times itself).
//!
//! `cargo bench --bench gui_refit`

use std::time::{Duration, Instant};

use warpbench::eval::Test;
use warpbench::fit::Model;
use warpbench::fit::grid::{Grid, GridSpec};
use warpbench::gui::refit::{RefitRequest, Refitter};
use warpbench::sim::SimOptions;
use warpbench::study::demo_study;
use warpbench::viz::rerun as rr;

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let study = std::sync::Arc::new(
        demo_study(&SimOptions::default(), &Default::default())
            .expect("demo study")
            .study,
    );
    let (sender, receiver) = re_log_channel::log_channel(re_log_channel::LogSource::Sdk);
    let rec = rerun::RecordingStreamBuilder::new(rr::APPLICATION_ID)
        .buffered()
        .expect("stream");
    rec.set_sink(Box::new(rerun::sink::CallbackSink::new(move |msgs| {
        for msg in msgs {
            let _ = sender.send(msg.clone().into());
        }
    })));
    // Drain the channel as the viewer would, so it never backs up.
    std::thread::spawn(move || while receiver.recv().is_ok() {});
    let grid = Grid::regular(&GridSpec::default()).expect("grid");
    let mut refitter = Refitter::new(study.clone());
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
    refitter.refit(&base).expect("warm-up");

    type Change = Box<dyn Fn(&RefitRequest, usize) -> RefitRequest>;
    let scenarios: Vec<(&str, Change, bool)> = vec![
        (
            "segment-length slider (new statistics every move)",
            Box::new(|b, i| RefitRequest {
                segment_s: 0.3 + 0.05 * (i % 20) as f64,
                ..b.clone()
            }),
            true,
        ),
        (
            "model (nine-subject grids re-logged)",
            Box::new(|b, i| RefitRequest {
                model: Model::ALL[i % 4],
                ..b.clone()
            }),
            true,
        ),
        (
            "training split (single-subject views)",
            Box::new(|b, i| RefitRequest {
                test: Test::ALL[i % 4],
                ..b.clone()
            }),
            false,
        ),
    ];
    for (name, change, nine) in scenarios {
        let mut times = Vec::new();
        for i in 0..200 {
            let request = change(&base, i + 1);
            let start = Instant::now();
            let refit = refitter.refit(&request).expect("refit");
            let subject = refit.subject_id().to_owned();
            let recording = &refit.study.subjects[refit.subject].recordings[refit.recording];
            rr::log_recording(
                &rec,
                &subject,
                recording,
                &refit.recording_mappings,
                2,
                true,
            )
            .expect("log");
            rr::log_subject_warps(&rec, &subject, &refit.subject_mappings, &grid).expect("log");
            if nine {
                for (s, mapping) in refit.study.subjects.iter().zip(&refit.model_mappings) {
                    rr::log_subject_warps(&rec, &s.id, std::slice::from_ref(mapping), &grid)
                        .expect("log");
                }
            }
            rec.flush_blocking().expect("flush");
            times.push(start.elapsed());
        }
        times.sort();
        println!(
            "{name:<52} p50 {:>6.2} ms   p95 {:>6.2} ms   max {:>6.2} ms",
            percentile(&times, 0.5).as_secs_f64() * 1e3,
            percentile(&times, 0.95).as_secs_f64() * 1e3,
            times.last().expect("runs").as_secs_f64() * 1e3
        );
    }
    let start = Instant::now();
    let validation = refitter
        .validation(&RefitRequest {
            segment_s: 0.55,
            ..base.clone()
        })
        .expect("validation");
    println!(
        "{:<52} {:>6.2} ms (stage 2, {} tests)",
        "validation for a new segment length",
        start.elapsed().as_secs_f64() * 1e3,
        validation.tests.len()
    );
}
