//! `warpbench teleop`: a recording's human stream drives the simulated arm
//! through the mapping a validation test trains for it (issue 15, replay of
//! one recording; the study-wide form, `--rrd` and the window's tab are to come).

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Serialize;

use super::StudyArgs;
use crate::eval::{self, StudyStats, Test};
use crate::fit::{self, Model, Point};
use crate::teleop;

#[derive(Debug, Args)]
pub struct TeleopArgs {
    #[command(flatten)]
    pub study: StudyArgs,
    /// The recording (file stem) to replay.
    #[arg(long, value_name = "NAME")]
    pub recording: String,
    /// traditional | similarity | affine | variable_similarity | all.
    #[arg(long, default_value = "all", value_name = "MODEL")]
    pub model: String,
    /// The validation test whose training gives the mapping (1–4).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=4), value_name = "N")]
    pub test: u8,
    /// Variable-similarity segment length, seconds.
    #[arg(long, default_value_t = fit::DEFAULT_SEGMENT_S, value_name = "S")]
    pub segment_s: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// A median and a 95th percentile, metres.
#[derive(Clone, Copy, Debug, Serialize)]
struct Spread {
    median: f64,
    p95: f64,
}

/// What a replay under one model gives.
#[derive(Clone, Debug, Serialize)]
struct ModelReplay {
    /// Teleoperated hand against the robot path the subject mimicked.
    tracking_error_m: Spread,
    /// The same after both paths' means are moved together.
    centred_tracking_error_m: Spread,
    /// Fraction of the samples whose command was out of reach or past a limit.
    clamped_fraction: f64,
    /// Peak shoulder and elbow speeds, rad/s.
    peak_joint_speed_rad_s: [f64; 2],
    /// `validate`'s error of the same recording, test and model (centred median), metres.
    validation_error_m: f64,
}

#[derive(Debug, Serialize)]
struct Replay {
    recording: String,
    test: u8,
    models: std::collections::BTreeMap<&'static str, ModelReplay>,
}

/// The median and 95th percentile (nearest rank) of `values`.
fn spread(mut values: Vec<f64>) -> Spread {
    values.sort_by(f64::total_cmp);
    let at =
        |q: f64| values[((q * values.len() as f64).ceil() as usize).clamp(1, values.len()) - 1];
    Spread {
        median: at(0.5),
        p95: at(0.95),
    }
}

fn centred(points: &[Point]) -> Vec<Point> {
    let mean = points
        .iter()
        .map(|p| p.coords)
        .sum::<nalgebra::Vector2<f64>>()
        / points.len() as f64;
    points
        .iter()
        .map(|p| Point::from(p.coords - mean))
        .collect()
}

/// `warpbench teleop`.
pub fn teleop_command(args: &TeleopArgs) -> Result<()> {
    let models: Vec<Model> = if args.model == "all" {
        Model::ALL.to_vec()
    } else {
        vec![
            super::parse_model(&args.model)
                .map_err(anyhow::Error::msg)
                .context("--model")?,
        ]
    };
    let test = Test::from_number(args.test).context("--test")?;
    let n = fit::segment_samples(args.segment_s).context("--segment-s")?;
    let study = super::load_study(&args.study)?.study;
    let Some((s, r)) = study.subjects.iter().enumerate().find_map(|(s, subject)| {
        subject
            .recordings
            .iter()
            .position(|rec| rec.name == args.recording)
            .map(|r| (s, r))
    }) else {
        let names: Vec<&str> = study.recordings().map(|r| r.name.as_str()).collect();
        bail!(
            "--recording {}: no such recording in the study; recordings: {}",
            args.recording,
            names.join(", ")
        );
    };
    let recording = &study.subjects[s].recordings[r];
    let pairs = recording.prepared.pairs.as_ref();
    if pairs.len() < crate::SAMPLE_RATE_HZ as usize {
        bail!(
            "recording {}: {} samples, under one second of human stream",
            recording.name,
            pairs.len()
        );
    }
    let stats = StudyStats::new(&study, n)?;
    let mut scratch = eval::metric::Scratch::default();
    let mut out = std::collections::BTreeMap::new();
    for model in models {
        let mapping = eval::protocol::fit_unit(&study, &stats, test, (s, r), model, false)?;
        let steps = teleop::drive(&mapping, pairs.human_m, crate::SAMPLE_RATE_HZ);
        let reached: Vec<Point> = steps.iter().map(|s| s.reached_m).collect();
        let distances = |a: &[Point], b: &[Point]| -> Vec<f64> {
            a.iter().zip(b).map(|(p, q)| (p - q).norm()).collect()
        };
        let peak = |j: usize| {
            steps
                .iter()
                .map(|s| s.joint_speeds_rad_s[j].abs())
                .fold(0.0, f64::max)
        };
        out.insert(
            model.name(),
            ModelReplay {
                tracking_error_m: spread(distances(&reached, pairs.robot_m)),
                centred_tracking_error_m: spread(distances(
                    &centred(&reached),
                    &centred(pairs.robot_m),
                )),
                clamped_fraction: steps.iter().filter(|s| s.clamped).count() as f64
                    / steps.len() as f64,
                peak_joint_speed_rad_s: [peak(0), peak(1)],
                validation_error_m: eval::metric::median_error(
                    &mapping,
                    eval::protocol::validation_pairs(test, recording),
                    true,
                    &mut scratch,
                ),
            },
        );
    }
    let replay = Replay {
        recording: recording.name.clone(),
        test: test.number(),
        models: out,
    };
    if args.json {
        println!("{}", serde_json::to_string(&replay)?);
    } else {
        println!(
            "recording {} under test {} ({}), mm",
            replay.recording,
            replay.test,
            test.description()
        );
        println!(
            "{:<20} {:>9} {:>9} {:>9} {:>9} {:>8} {:>10}",
            "model", "track p50", "track p95", "centred", "validate", "clamped", "peak rad/s"
        );
        for (name, m) in &replay.models {
            println!(
                "{:<20} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>7.1}% {:>10.2}",
                name,
                m.tracking_error_m.median * 1e3,
                m.tracking_error_m.p95 * 1e3,
                m.centred_tracking_error_m.median * 1e3,
                m.validation_error_m * 1e3,
                m.clamped_fraction * 100.0,
                m.peak_joint_speed_rad_s[0].max(m.peak_joint_speed_rad_s[1])
            );
        }
    }
    Ok(())
}
