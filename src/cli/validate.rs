//! `warpbench validate`: the four tests, their statistics and (with a
//! truth) the recovery, as a table or the validation JSON.

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;

use super::StudyArgs;
use super::study_source::{load_study, load_truth};
use crate::eval::retest::{Retest, retest, retest_text};
use crate::eval::uncertainty::{study_uncertainty, uncertainty_text};
use crate::eval::{EvalSpace, StudyStats, ValidateOptions};
use crate::fit::bootstrap::BootstrapOptions;
use crate::fit::{self, Dims, Planar, Spatial};
use crate::prep::{PrepOptions, SamplePosition};
use crate::report::{Trims, ValidationReport};
use crate::robot::reach_check::{BuiltinPr2, ReachCheck};
use crate::robot::urdf::Chain;
use crate::sim::Simulated;

#[derive(Debug, Args)]
pub struct ValidateArgs {
    #[command(flatten)]
    pub study: StudyArgs,
    /// Variable-similarity segment length, seconds [default: 0.5; 3 with --dims 3].
    #[arg(long, value_name = "S")]
    pub segment_s: Option<f64>,
    /// Print the validation JSON (docs/design.md §3) instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Print the time of each phase to stderr.
    #[arg(long)]
    pub timings: bool,
    #[command(flatten)]
    pub bootstrap: super::BootstrapArgs,
    /// Add the test-retest across the two viewings: each subject's mappings
    /// fitted per viewing, ICC(2,1) and ICC(3,1) per parameter.
    #[arg(long)]
    pub retest: bool,
    /// 2: the paper's planar study; 3: the 3-D study of docs/design.md §2.1 (sessions' z kept).
    #[arg(long, value_enum, default_value_t = fit::Dims::Planar, value_name = "2|3", hide_possible_values = true)]
    pub dims: fit::Dims,
    /// Add the reach table: per subject and model, the share of the
    /// subject's hand positions whose mapped target the robot reaches (the
    /// built-in PR2, or the arm of --urdf).
    #[arg(long)]
    pub reach: bool,
    /// The robot of the reach table, from its URDF (implies --reach).
    #[arg(long, value_name = "FILE.urdf")]
    pub urdf: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub chain: super::robot::ChainArgs,
}

/// [`crate::reach::study_reach::study_reach`], its error with context.
pub(super) fn reach_of<S: EvalSpace>(
    study: &crate::study::Study<S::Point>,
    segment_samples: usize,
    allow_reflection: bool,
    robot: Option<&Chain>,
) -> Result<(
    crate::reach::ReachTable,
    Vec<crate::reach::OutsideTargets<S::Point>>,
)>
where
    BuiltinPr2: ReachCheck<S::Point>,
    Chain: ReachCheck<S::Point>,
{
    Ok(crate::reach::study_reach::study_reach::<S>(
        study,
        segment_samples,
        allow_reflection,
        robot,
    )?)
}

/// `warpbench validate`: tests 1–4, ANOVA, Tukey-Kramer, recovery.
pub(super) fn validate_command(args: &ValidateArgs) -> Result<()> {
    let start = Instant::now();
    let segment_s = args.segment_s.unwrap_or(args.dims.default_segment_s());
    fit::segment_samples(segment_s).context("--segment-s")?;
    let options = ValidateOptions {
        segment_s,
        ..Default::default()
    };
    let prep = args.study.prep();
    let extras = Extras {
        bootstrap: args.bootstrap.options()?,
        retest: args.retest,
        reach: match &args.urdf {
            Some(urdf) => Some(Some(args.chain.load(urdf)?)),
            None => args.reach.then_some(None),
        },
    };
    let (loaded_times, load_wall, trims, (validation, timings), added) = match args.dims {
        Dims::Planar => validate_in::<Planar>(&args.study, &prep, &options, &extras, start)?,
        Dims::Spatial => validate_in::<Spatial>(&args.study, &prep, &options, &extras, start)?,
    };
    if args.timings {
        let read = if args.study.study.is_some() {
            "read"
        } else {
            "simulate"
        };
        eprintln!(
            "load + pre-process: {:>9.1} ms wall ({read} {:.1} ms + pre-process {:.1} ms, CPU summed over threads)",
            load_wall.as_secs_f64() * 1e3,
            loaded_times.0.as_secs_f64() * 1e3,
            loaded_times.1.as_secs_f64() * 1e3
        );
        let cache = loaded_times.2;
        if cache.hits + cache.misses > 0 {
            eprintln!(
                "pre-processed cache: {} of {} session(s) from the cache ({} rebuilt as untrusted); \
                 {} session file(s) read to hash them, the others keyed by their metadata",
                cache.hits,
                cache.hits + cache.misses,
                cache.rebuilt,
                cache.hashed
            );
        }
        for (phase, time) in [
            ("fit statistics", timings.fit_statistics),
            ("fit", timings.fit),
            ("evaluate", timings.evaluate),
            ("statistics", timings.statistics),
        ] {
            eprintln!(
                "{:<19} {:>9.1} ms",
                format!("{phase}:"),
                time.as_secs_f64() * 1e3
            );
        }
    }
    if args.json {
        println!("{}", added.json);
    } else {
        print!("{}", crate::eval::report_text(&validation));
        println!("\n{}{}.", trims[..1].to_uppercase(), &trims[1..]);
        if let Some(text) = &added.uncertainty_text {
            print!("{text}");
        }
        if let Some(retest) = &added.retest {
            print!("\n{}", retest_text(retest));
        }
        if let Some(reach) = &added.reach {
            print!("\n{}", crate::reach::reach_text(reach));
        }
    }
    Ok(())
}

/// What `--ci`, `--retest` and `--reach` ask for beside the validation.
struct Extras {
    bootstrap: Option<BootstrapOptions>,
    retest: bool,
    /// The reach table's robot: `Some(None)` the built-in PR2, `Some(Some(chain))` a URDF arm.
    reach: Option<Option<Chain>>,
}

/// The whole JSON report, and the uncertainty's text and the retest for the table.
#[derive(Default)]
struct Added {
    json: String,
    uncertainty_text: Option<String>,
    retest: Option<Retest>,
    reach: Option<crate::reach::ReachTable>,
}

/// What [`validate_in`] measured: the load's CPU times (read, pre-process)
/// and wall time, the trim summary, and the validation with its timings.
type Validated = (
    (Duration, Duration, crate::io::prep_cache::CacheUse),
    Duration,
    String,
    (crate::eval::Validation, crate::eval::Timings),
    Added,
);

/// Loads the study and its truth in space `S` and validates it.
fn validate_in<S: Simulated + EvalSpace>(
    study: &StudyArgs,
    prep: &PrepOptions,
    options: &ValidateOptions,
    extras: &Extras,
    start: Instant,
) -> Result<Validated>
where
    S::Point: SamplePosition,
    BuiltinPr2: ReachCheck<S::Point>,
    Chain: ReachCheck<S::Point>,
{
    let loaded = load_study::<S>(study)?;
    let truth = load_truth::<S>(study)?;
    let load_wall = start.elapsed();
    let result = crate::eval::validate::<S>(&loaded.study, truth.as_ref(), options)?;
    let trims = loaded.study.trim_summary(prep);
    let segment_samples = fit::segment_samples(options.segment_s)?;
    let mut added = Added::default();
    let mut uncertainty = None;
    if let Some(bootstrap) = &extras.bootstrap {
        let stats = StudyStats::<S>::of_study(&loaded.study, segment_samples)?;
        let u = study_uncertainty::<S>(
            &loaded.study,
            &stats.subjects,
            &result.0,
            segment_samples,
            options.allow_reflection,
            bootstrap,
            &super::progress::Bar::new("bootstrap", 0),
        )?;
        added.uncertainty_text = Some(uncertainty_text(&u));
        uncertainty = Some(u);
    }
    if extras.retest {
        added.retest = Some(retest::<S>(
            &loaded.study,
            segment_samples,
            options.allow_reflection,
        )?);
    }
    if let Some(robot) = &extras.reach {
        added.reach = Some(
            reach_of::<S>(
                &loaded.study,
                segment_samples,
                options.allow_reflection,
                robot.as_ref(),
            )?
            .0,
        );
    }
    added.json = serde_json::to_string_pretty(&ValidationReport {
        validation: &result.0,
        uncertainty: uncertainty.as_ref(),
        retest: added.retest.as_ref(),
        reach: added.reach.as_ref(),
        trims: Trims::of(&loaded.study, prep),
    })?;
    Ok((
        (loaded.read_cpu, loaded.prepare_cpu, loaded.cache),
        load_wall,
        trims,
        result,
        added,
    ))
}
