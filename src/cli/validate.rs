//! `warpbench validate`: the four tests, their statistics and (with a
//! truth) the recovery, as a table or the validation JSON.

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;

use super::StudyArgs;
use super::study_source::{load_study, load_truth};
use crate::eval::{EvalSpace, ValidateOptions};
use crate::fit::{self, Dims, Planar, Spatial};
use crate::prep::{PrepOptions, SamplePosition};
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
    /// 2: the paper's planar study; 3: the 3-D study of docs/design.md §2.1 (sessions' z kept).
    #[arg(long, value_enum, default_value_t = fit::Dims::Planar, value_name = "2|3", hide_possible_values = true)]
    pub dims: fit::Dims,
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
    let (loaded_times, load_wall, trims, (validation, timings)) = match args.dims {
        Dims::Planar => validate_in::<Planar>(&args.study, &prep, &options, start)?,
        Dims::Spatial => validate_in::<Spatial>(&args.study, &prep, &options, start)?,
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
                "pre-processed cache: {} of {} session(s) from the cache ({} rebuilt as untrusted)",
                cache.hits,
                cache.hits + cache.misses,
                cache.rebuilt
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
        println!("{}", serde_json::to_string_pretty(&validation)?);
    } else {
        print!("{}", crate::eval::report_text(&validation));
        println!("\n{}{}.", trims[..1].to_uppercase(), &trims[1..]);
    }
    Ok(())
}

/// What [`validate_in`] measured: the load's CPU times (read, pre-process)
/// and wall time, the trim summary, and the validation with its timings.
type Validated = (
    (Duration, Duration, crate::io::prep_cache::CacheUse),
    Duration,
    String,
    (crate::eval::Validation, crate::eval::Timings),
);

/// Loads the study and its truth in space `S` and validates it.
fn validate_in<S: Simulated + EvalSpace>(
    study: &StudyArgs,
    prep: &PrepOptions,
    options: &ValidateOptions,
    start: Instant,
) -> Result<Validated>
where
    S::Point: SamplePosition,
{
    let loaded = load_study::<S>(study)?;
    let truth = load_truth::<S>(study)?;
    let load_wall = start.elapsed();
    let result = crate::eval::validate::<S>(&loaded.study, truth.as_ref(), options)?;
    let trims = loaded.study.trim_summary(prep);
    Ok((
        (loaded.read_cpu, loaded.prepare_cpu, loaded.cache),
        load_wall,
        trims,
        result,
    ))
}
