//! `warpbench teleop`: a recording's human stream drives the simulated arm
//! through the mapping a validation test trains for it: one
//! recording under each model, or every recording of the study with the
//! per-subject means and `validate`'s ANOVA and Tukey-Kramer tests on the
//! tracking error; `--rrd` logs one recording's replay for Rerun. (The
//! window's tab is to come.)

use crate::cli::anova_text::{Difference, PairsShown, anova_lines};
use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Serialize;

use super::StudyArgs;
use crate::eval::{self, StudyStats, Test};
use crate::fit::{self, Model, PerModel};
use crate::robot::choice::Robot;
use crate::teleop;

#[derive(Debug, Args)]
pub struct TeleopArgs {
    #[command(flatten)]
    pub study: StudyArgs,
    /// The recording (file stem) to replay; without it, every recording of
    /// the study, summarised per subject with the statistics.
    #[arg(long, value_name = "NAME")]
    pub recording: Option<String>,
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
    /// Also write the replay as a Rerun recording (with --recording): the
    /// arm per model, commanded and reached hand, the mimicked path, the
    /// tracking error over time.
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub robot: super::robot::RobotChoiceArgs,
}

/// What a replay under one model gives: the tracking, and `validate`'s
/// error of the same recording, test and model (centred median), metres.
#[derive(Clone, Debug, Serialize)]
struct ModelReplay {
    #[serde(flatten)]
    tracking: teleop::Tracking,
    validation_error_m: f64,
}

#[derive(Debug, Serialize)]
struct Replay {
    recording: String,
    test: u8,
    models: std::collections::BTreeMap<&'static str, ModelReplay>,
}

/// A step with its joints, of either robot.
type Step = teleop::TeleopStep<Vec<f64>>;

/// Replays recording `(s, r)` under `model`: the report and the drive's steps.
fn replay_one(
    robot: &Robot,
    study: &crate::study::Study,
    stats: &StudyStats,
    test: Test,
    (s, r): (usize, usize),
    model: Model,
) -> Result<(ModelReplay, Vec<Step>)> {
    let recording = &study.subjects[s].recordings[r];
    let pairs = recording.prepared.pairs.as_ref();
    if pairs.len() < crate::SAMPLE_RATE_HZ as usize {
        bail!(
            "recording {}: {} samples, under one second of human stream",
            recording.name,
            pairs.len()
        );
    }
    let mapping = eval::protocol::fit_unit(study, stats, test, (s, r), model, false)?;
    let steps = teleop::drive_robot(robot, &mapping, pairs.human_m, crate::SAMPLE_RATE_HZ);
    // Measured on the samples the test validates on (the second half for
    // test 2; the arm is driven through the whole recording).
    let range = eval::protocol::validation_range(test, pairs.len());
    let mut scratch = eval::metric::Scratch::default();
    let replay = ModelReplay {
        tracking: teleop::Tracking::of(&steps[range.clone()], &pairs.robot_m[range]),
        validation_error_m: eval::metric::median_error(
            &mapping,
            eval::protocol::validation_pairs(test, recording),
            true,
            &mut scratch,
        ),
    };
    Ok((replay, steps))
}

/// The study form: every recording under every model.
#[derive(Debug, Serialize)]
pub(crate) struct StudyReplay {
    test: u8,
    /// `[subject][model]`: the mean over the subject's recordings of the
    /// recording's median tracking error, metres.
    mean_tracking_error_m: std::collections::BTreeMap<String, PerModel<f64>>,
    /// The same, centred: what the statistics are run on.
    mean_centred_tracking_error_m: std::collections::BTreeMap<String, PerModel<f64>>,
    /// `validate`'s error of the same recordings, test and models.
    mean_validation_error_m: std::collections::BTreeMap<String, PerModel<f64>>,
    mean_clamped_fraction: std::collections::BTreeMap<String, PerModel<f64>>,
    /// `validate`'s two-way ANOVA and Tukey-Kramer on the centred tracking error.
    anova: crate::eval::stats::Anova,
}

pub(crate) fn study_replay(
    robot: &Robot,
    study: &crate::study::Study,
    stats: &StudyStats,
    test: Test,
) -> Result<StudyReplay> {
    use rayon::prelude::*;
    let units = study.units();
    let replays: Vec<PerModel<ModelReplay>> = units
        .par_iter()
        .map(|&unit| {
            PerModel::from_fn(|model| {
                replay_one(robot, study, stats, test, unit, model).map(|(m, _)| m)
            })
            .transpose()
        })
        // In order, so that an error names the first unit that has one.
        .collect::<Vec<_>>()
        .into_iter()
        .collect::<Result<_>>()?;
    let mean = |value: &dyn Fn(&ModelReplay) -> f64| {
        study
            .subjects
            .iter()
            .enumerate()
            .map(|(s, subject)| {
                let rows: Vec<&PerModel<ModelReplay>> = units
                    .iter()
                    .zip(&replays)
                    .filter(|((us, _), _)| *us == s)
                    .map(|(_, m)| m)
                    .collect();
                let per_model = PerModel::from_fn(|model| {
                    rows.iter().map(|m| value(&m[model])).sum::<f64>() / rows.len() as f64
                });
                (subject.id.clone(), per_model)
            })
            .collect::<std::collections::BTreeMap<_, _>>()
    };
    let centred = mean(&|m| m.tracking.centred_tracking_error_m.median);
    let table: Vec<PerModel<f64>> = centred.values().copied().collect();
    let anova = crate::eval::stats::anova_two_way(&table)
        .context("the statistics need at least two subjects")?;
    Ok(StudyReplay {
        test: test.number(),
        mean_tracking_error_m: mean(&|m| m.tracking.tracking_error_m.median),
        mean_centred_tracking_error_m: centred,
        mean_validation_error_m: mean(&|m| m.validation_error_m),
        mean_clamped_fraction: mean(&|m| m.tracking.clamped_fraction),
        anova,
    })
}

/// `warpbench teleop`.
pub fn teleop_command(args: &TeleopArgs) -> Result<()> {
    let models = super::parse_models(&args.model)?;
    let test = Test::from_number(args.test).context("--test")?;
    let n = fit::segment_samples(args.segment_s).context("--segment-s")?;
    let study = super::load_study::<crate::fit::Planar>(&args.study)?.study;
    let stats = StudyStats::new(&study, n)?;
    let robot = args.robot.robot()?;
    if args.rrd.is_some() && args.recording.is_none() {
        bail!("--rrd logs one recording's replay: give --recording NAME");
    }
    let Some(name) = &args.recording else {
        let replay = study_replay(&robot, &study, &stats, test)?;
        if args.json {
            println!("{}", serde_json::to_string(&replay)?);
        } else {
            println!(
                "every recording under test {} ({}): mean tracking error (centred) per subject, mm",
                replay.test,
                test.description()
            );
            print!("{:<8}", "subject");
            for model in Model::ALL {
                print!(" {:>20}", model.name());
            }
            println!();
            for (subject, per_model) in &replay.mean_centred_tracking_error_m {
                print!("{subject:<8}");
                for value in per_model.values() {
                    print!(" {:>20.2}", value * 1e3);
                }
                println!();
            }
            let difference = Difference {
                scale: 1e3,
                decimals: 2,
                unit: "mm",
            };
            for line in anova_lines("ANOVA", &replay.anova, difference, PairsShown::All) {
                println!("{line}");
            }
        }
        return Ok(());
    };
    let Some((s, r)) = study.subjects.iter().enumerate().find_map(|(s, subject)| {
        subject
            .recordings
            .iter()
            .position(|rec| &rec.name == name)
            .map(|r| (s, r))
    }) else {
        let names: Vec<&str> = study.recordings().map(|r| r.name.as_str()).collect();
        // A few names show the form; `inspect` lists them all.
        const SHOWN: usize = 8;
        let shown = names[..names.len().min(SHOWN)].join(", ");
        let more = if names.len() > SHOWN {
            format!(
                ", … ({} in all; `warpbench inspect` lists them)",
                names.len()
            )
        } else {
            String::new()
        };
        bail!("--recording {name}: no such recording in the study; recordings: {shown}{more}");
    };
    // Each model fitted and driven once: the report, and the steps `--rrd` logs.
    let mut out = std::collections::BTreeMap::new();
    let mut driven = Vec::new();
    for &model in &models {
        let (replay, steps) = replay_one(&robot, &study, &stats, test, (s, r), model)?;
        out.insert(model.name(), replay);
        driven.push((model, steps));
    }
    #[cfg(feature = "rerun")]
    if let Some(path) = &args.rrd {
        let pairs = study.subjects[s].recordings[r].prepared.pairs.as_ref();
        let runs: Vec<crate::viz::rerun_teleop::ModelRun<'_>> = driven
            .iter()
            .map(|(model, steps)| crate::viz::rerun_teleop::ModelRun {
                model: *model,
                steps,
            })
            .collect();
        let times_s: Vec<f64> = pairs
            .sample_index
            .iter()
            .map(|&k| f64::from(k) / crate::SAMPLE_RATE_HZ)
            .collect();
        // 60 Hz in the viewer, as the window logs.
        let bytes =
            crate::viz::rerun_teleop::teleop_rrd(name, &robot, pairs.robot_m, &times_s, &runs, 2)?;
        super::write_rrd_file(path, &bytes)?;
    }
    #[cfg(not(feature = "rerun"))]
    if args.rrd.is_some() {
        bail!("--rrd needs the Rerun logger: build with the default features");
    }
    #[cfg(not(feature = "rerun"))]
    drop(driven);
    let replay = Replay {
        recording: name.clone(),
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
                m.tracking.tracking_error_m.median * 1e3,
                m.tracking.tracking_error_m.p95 * 1e3,
                m.tracking.centred_tracking_error_m.median * 1e3,
                m.validation_error_m * 1e3,
                m.tracking.clamped_fraction * 100.0,
                m.tracking
                    .peak_joint_speed_rad_s
                    .iter()
                    .fold(0.0, |a: f64, &b| a.max(b))
            );
        }
    }
    Ok(())
}
