//! `warpbench fit`: one mapping fitted to a pairs CSV or to a subject of a
//! study, printed (or written) as its JSON.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;

use super::progress::Bar;
use super::study_source::{with_skip_bad_hint, write_output};
use super::{TrimArgs, parse_model};
use crate::eval::EvalSpace;
use crate::eval::uncertainty::{
    Ci95, model_uncertainty, recording_blocks, resampled_mappings, subject_stream,
};
use crate::fit::bootstrap::{BootstrapOptions, RecordingBlocks};
use crate::fit::{self, ArmLengths, Dims, FitOptions, FitStats, Model, Planar, Spatial};
use crate::io::pairs_csv::{CsvPosition, read_pairs_csv_of};
use crate::io::study_folder::{self, LoadOptions};
use crate::progress::Progress as _;

#[derive(Debug, Args)]
pub struct FitArgs {
    /// Pairs CSV: recording,human_x_m,human_y_m,robot_x_m,robot_y_m (recording optional; 120 Hz);
    /// with --dims 3 also human_z_m and robot_z_m.
    #[arg(
        long,
        value_name = "FILE.csv",
        required_unless_present = "study",
        conflicts_with = "study"
    )]
    pub pairs: Option<PathBuf>,
    /// A study folder instead of a CSV: fit one subject's recordings combined (with --subject).
    #[arg(long, value_name = "DIR", requires = "subject")]
    pub study: Option<PathBuf>,
    /// The subject of --study (metadata `subject`, e.g. 01).
    #[arg(long, value_name = "ID", requires = "study")]
    pub subject: Option<String>,
    /// With --study: how each recording is trimmed.
    #[command(flatten)]
    pub trims: TrimArgs,
    /// With --study: where its pre-processed sessions are kept.
    #[command(flatten)]
    pub cache: super::CacheArgs,
    /// The mapping to fit.
    #[arg(long, value_parser = parse_model, value_name = "MODEL",
          help = "traditional | similarity | affine | variable_similarity")]
    pub model: Model,
    /// Variable-similarity segment length, seconds (n = round(S·120) samples)
    /// [default: 0.5; 3 with --dims 3].
    #[arg(long, value_name = "S")]
    pub segment_s: Option<f64>,
    /// Human arm length, metres (traditional model).
    #[arg(long, value_name = "A", requires = "robot_arm_m")]
    pub human_arm_m: Option<f64>,
    /// Robot arm length, metres (traditional model).
    #[arg(long, value_name = "B", requires = "human_arm_m")]
    pub robot_arm_m: Option<f64>,
    /// Let the similarity include a reflection (default: proper rotations only).
    #[arg(long)]
    pub allow_reflection: bool,
    /// Write the mapping JSON here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub bootstrap: super::BootstrapArgs,
    /// 2: the paper's planar mappings; 3: their 3-D form (docs/design.md §2.1).
    #[arg(long, value_enum, default_value_t = fit::Dims::Planar, value_name = "2|3", hide_possible_values = true)]
    pub dims: fit::Dims,
    /// Shrink the fitted similarity or traditional mapping, about the image
    /// of the mean hand position, to the largest scale (not above the
    /// fitted one) that keeps --reach-share of the hand positions (10 Hz)
    /// in the robot's reach (the built-in PR2, or --urdf); the mapping JSON
    /// gets a `within_reach` entry with the scale, the shares and the error
    /// it costs.
    #[arg(long, conflicts_with = "ci")]
    pub within_reach: bool,
    /// The share of hand positions --within-reach keeps in reach.
    #[arg(
        long,
        default_value_t = 0.99,
        value_name = "SHARE",
        requires = "within_reach"
    )]
    pub reach_share: f64,
    #[command(flatten)]
    pub robot: super::robot::RobotChoiceArgs,
}

/// `warpbench fit --pairs …`: the mapping JSON of the pairs.
pub(super) fn fit_command(args: &FitArgs) -> Result<()> {
    let segment_s = args.segment_s.unwrap_or(args.dims.default_segment_s());
    let segment_samples = fit::segment_samples(segment_s).context("--segment-s")?;
    let arms = match (args.human_arm_m, args.robot_arm_m) {
        (Some(human), Some(robot)) => Some(ArmLengths::new(human, robot)?),
        _ => None,
    };
    if args.robot.urdf.is_some() && !args.within_reach {
        bail!("--urdf names the robot of --within-reach: add --within-reach");
    }
    let json = match (args.dims, args.within_reach) {
        (Dims::Planar, true) => within_reach_json(args, arms, segment_samples)?,
        (Dims::Spatial, true) => bail!("--within-reach shrinks a planar mapping: drop --dims 3"),
        (Dims::Planar, false) => fitted_json::<Planar>(args, arms, segment_samples)?,
        (Dims::Spatial, false) => fitted_json::<Spatial>(args, arms, segment_samples)?,
    };
    match &args.out {
        Some(out) => write_output(out, json.as_bytes()),
        None => {
            print!("{json}");
            Ok(())
        }
    }
}

/// The summed statistics of a CSV's recordings, each error naming the file and recording.
fn pairs_stats<'a, S: fit::Space>(
    path: &Path,
    recordings: impl Iterator<Item = (&'a String, fit::PairsRef<'a, S::Point>)>,
    segment_samples: usize,
) -> Result<FitStats<S>> {
    let mut stats = FitStats::<S>::default();
    for (name, pairs) in recordings {
        stats += FitStats::<S>::from_pairs(pairs, segment_samples)
            .with_context(|| format!("{}: recording {name:?}", path.display()))?;
    }
    Ok(stats)
}

/// The statistics in space `S` of `fit`'s source (a pairs CSV or a subject
/// of a study), the arm lengths (a study subject's own unless given) and the
/// source's name.
fn source_stats<S: EvalSpace>(
    args: &FitArgs,
    mut arms: Option<ArmLengths>,
    segment_samples: usize,
    bootstrap: Option<&BootstrapOptions>,
) -> Result<Source<S>>
where
    S::Point: CsvPosition + Clone,
{
    let keep = |pairs: fit::PairsRef<'_, S::Point>| -> Option<fit::Pairs<S::Point>> {
        args.within_reach.then(|| fit::Pairs {
            human_m: pairs.human_m.to_vec(),
            robot_m: pairs.robot_m.to_vec(),
            sample_index: pairs.sample_index.to_vec(),
        })
    };
    let mut recordings_kept = Vec::new();
    let mut stats = FitStats::<S>::default();
    let mut blocks = Vec::new();
    let mut stream = subject_stream("");
    let source = if let (Some(dir), Some(id)) = (&args.study, &args.subject) {
        let prep = args.trims.prep();
        let options = LoadOptions {
            prep,
            skip_bad: false,
            cache: args.cache.cache(),
        };
        let loaded =
            study_folder::load_study_as::<S::Point>(dir, &options, &Bar::new("loading", 0))
                .map_err(|e| with_skip_bad_hint(e, prep.trim_rule))?;
        if let Some(warning) = &loaded.cache_warning {
            eprintln!("warning: {warning}");
        }
        let study = loaded.study;
        let Some(subject) = study.subject(id) else {
            let known: Vec<&str> = study.subjects.iter().map(|s| s.id.as_str()).collect();
            bail!(
                "{}: no subject {id:?} (subjects: {})",
                dir.display(),
                known.join(", ")
            );
        };
        for recording in &subject.recordings {
            stats += FitStats::<S>::from_pairs(recording.prepared.pairs.as_ref(), segment_samples)
                .with_context(|| format!("{}: recording {}", dir.display(), recording.name))?;
            recordings_kept.extend(keep(recording.prepared.pairs.as_ref()));
        }
        if let Some(options) = bootstrap {
            stream = subject_stream(id);
            blocks = recording_blocks::<S>(
                subject
                    .recordings
                    .iter()
                    .map(|r| (r.name.as_str(), r.prepared.pairs.as_ref())),
                segment_samples,
                options,
            )
            .with_context(|| dir.display().to_string())?;
        }
        if arms.is_none()
            && let Some(first) = subject.recordings.first()
        {
            arms = Some(ArmLengths::new(
                first.meta.human_arm_m,
                first.meta.robot_arm_m,
            )?);
        }
        format!("{}: subject {id}", dir.display())
    } else if let Some(path) = &args.pairs {
        let recordings = read_pairs_csv_of::<S::Point>(path)?;
        stats = pairs_stats::<S>(
            path,
            recordings.iter().map(|r| (&r.name, r.pairs.as_ref())),
            segment_samples,
        )?;
        recordings_kept.extend(recordings.iter().filter_map(|r| keep(r.pairs.as_ref())));
        if let Some(options) = bootstrap {
            blocks = recording_blocks::<S>(
                recordings
                    .iter()
                    .map(|r| (r.name.as_str(), r.pairs.as_ref())),
                segment_samples,
                options,
            )
            .with_context(|| path.display().to_string())?;
        }
        path.display().to_string()
    } else {
        bail!("give --pairs FILE.csv or --study DIR --subject ID");
    };
    Ok(Source {
        stats,
        arms,
        name: source,
        blocks,
        stream,
        recordings: recordings_kept,
    })
}

/// What `fit` fits: the summed statistics, the arm lengths (a study
/// subject's own unless given), the source's name, and with `--ci` each
/// recording ready to be resampled and the bootstrap's stream.
struct Source<S: EvalSpace> {
    stats: FitStats<S>,
    arms: Option<ArmLengths>,
    name: String,
    blocks: Vec<RecordingBlocks<S>>,
    stream: u64,
    /// With `--within-reach`, each recording's pairs.
    recordings: Vec<fit::Pairs<S::Point>>,
}

/// The mapping JSON of `args.model` fitted in space `S` to `fit`'s source.
fn fitted_json<S: EvalSpace>(
    args: &FitArgs,
    arms: Option<ArmLengths>,
    segment_samples: usize,
) -> Result<String>
where
    S::Point: CsvPosition,
{
    let bootstrap = args.bootstrap.options()?;
    let source = source_stats::<S>(args, arms, segment_samples, bootstrap.as_ref())?;
    if args.model == Model::Traditional && source.arms.is_none() {
        bail!("the traditional model needs --human-arm-m and --robot-arm-m");
    }
    let options = FitOptions {
        allow_reflection: args.allow_reflection,
        arms: source.arms,
    };
    let mapping = S::fit(args.model, &source.stats, &options)
        .with_context(|| format!("{}: cannot fit the {} mapping", source.name, args.model))?;
    let Some(bootstrap) = bootstrap else {
        return Ok(format!("{}\n", serde_json::to_string(&mapping)?));
    };
    let bar = Bar::new("bootstrap", bootstrap.resamples as u64);
    let resamples = resampled_mappings(
        &source.blocks,
        &[args.model],
        &options,
        &bootstrap,
        source.stream,
        &bar,
    );
    bar.finish();
    let fitted: Vec<&S::Mapping> = resamples.iter().filter_map(|m| m[0].as_ref()).collect();
    let failed = resamples.len() - fitted.len();
    let uncertainty = model_uncertainty::<S>(mapping, &fitted, failed, &[]);
    let with_ci = MappingWithCi {
        mapping: &uncertainty.mapping,
        ci95: Ci95(&uncertainty.parameters),
        bootstrap: BootstrapSummary {
            resamples: bootstrap.resamples,
            block_s: bootstrap.block_s,
            seed: bootstrap.seed,
            failed_resamples: failed,
        },
    };
    Ok(format!("{}\n", serde_json::to_string(&with_ci)?))
}

/// `fit --within-reach`: the fitted mapping shrunk into the robot's reach,
/// its JSON with a `within_reach` entry.
fn within_reach_json(
    args: &FitArgs,
    arms: Option<ArmLengths>,
    segment_samples: usize,
) -> Result<String> {
    use crate::reach::within;
    if !matches!(args.model, Model::Similarity | Model::Traditional) {
        bail!(
            "--within-reach shrinks the similarity or the traditional mapping, not the {}",
            args.model
        );
    }
    let source = source_stats::<Planar>(args, arms, segment_samples, None)?;
    if args.model == Model::Traditional && source.arms.is_none() {
        bail!("the traditional model needs --human-arm-m and --robot-arm-m");
    }
    let options = FitOptions {
        allow_reflection: args.allow_reflection,
        arms: source.arms,
    };
    let mapping = <Planar as fit::Space>::fit(args.model, &source.stats, &options)
        .with_context(|| format!("{}: cannot fit the {} mapping", source.name, args.model))?;
    let robot = args.robot.robot()?;
    let paths: Vec<Vec<fit::Point>> = source
        .recordings
        .iter()
        .map(|r| crate::reach::checked_positions(&r.human_m))
        .collect();
    let found = within::within_reach(&mapping, &paths, &robot, args.reach_share)
        .with_context(|| format!("{}: --within-reach", source.name))?;
    // The error as `validate` measures it (the centred median), averaged
    // over the recordings.
    let mut scratch = crate::eval::metric::Scratch::default();
    let mut error = |m: &fit::Mapping| {
        source
            .recordings
            .iter()
            .map(|r| crate::eval::metric::median_error(m, r.as_ref(), true, &mut scratch))
            .sum::<f64>()
            / source.recordings.len() as f64
    };
    let entry = WithinReachJson {
        robot: crate::robot::reach_check::ReachCheck::<fit::Point>::robot_name(&robot),
        reach_share: args.reach_share,
        fitted_scale: found.fitted_scale,
        scale: found.scale,
        scale_ratio: found.scale_ratio,
        fitted_share: found.fitted_share,
        share: found.share,
        fitted_error_m: error(&mapping),
        error_m: error(&found.mapping),
        anchor_m: [found.anchor_m.x, found.anchor_m.y],
        checked: found.checked,
    };
    Ok(format!(
        "{}\n",
        serde_json::to_string(&WithReach {
            mapping: &found.mapping,
            within_reach: entry,
        })?
    ))
}

/// The shrunk mapping JSON with what it kept and cost beside it.
#[derive(serde::Serialize)]
struct WithReach<'a> {
    #[serde(flatten)]
    mapping: &'a fit::Mapping,
    within_reach: WithinReachJson,
}

/// `within_reach` of `fit --within-reach`.
#[derive(serde::Serialize)]
struct WithinReachJson {
    robot: String,
    /// The share asked for.
    reach_share: f64,
    fitted_scale: f64,
    scale: f64,
    /// `scale / fitted_scale`.
    scale_ratio: f64,
    /// The share of the hand positions the fitted mapping keeps in reach.
    fitted_share: f64,
    /// The share the shrunk mapping keeps.
    share: f64,
    /// The centred median error (as `validate`'s), mean over the
    /// recordings, of the fitted and of the shrunk mapping, metres.
    fitted_error_m: f64,
    error_m: f64,
    /// The image of the mean hand position the mapping is shrunk about, metres.
    anchor_m: [f64; 2],
    /// Hand positions checked.
    checked: usize,
}

/// The mapping JSON with its parameters' intervals beside it (`apply`
/// reads the mapping and ignores the rest).
#[derive(serde::Serialize)]
struct MappingWithCi<'a, M: serde::Serialize> {
    #[serde(flatten)]
    mapping: &'a M,
    ci95: Ci95<'a>,
    bootstrap: BootstrapSummary,
}

/// How the intervals were made.
#[derive(serde::Serialize)]
struct BootstrapSummary {
    resamples: usize,
    block_s: f64,
    seed: u64,
    /// Resamples that did not determine the model (left out of the intervals).
    failed_resamples: usize,
}
