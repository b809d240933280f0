//! `warpbench task`: target acquisition through each mapping. Runs the
//! simulated operator for the chosen subjects and mappings (each mapping
//! trained as the chosen test trains it), or scores task sessions from any
//! operator (`--report`); prints the paper-style table or the JSON, with the
//! ANOVA and Tukey-Kramer of every measure across subjects.

use crate::cli::anova_text::{Difference, PairsShown, anova_lines};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;

use super::StudyArgs;
use crate::eval::Test;
use crate::fit::{self, Model};
use crate::io::task_session;
use crate::sim::SubjectParams;
use crate::task::compare::{Comparison, MeanSe, Measure};
use crate::task::study_run::{
    OperatorModelJson, SimulatedTask, TaskReport, TaskRequest, score_recorded,
};
use crate::task::{self, BlockScore, TaskBlock, TaskSpec};

#[derive(Debug, Args)]
pub struct TaskArgs {
    #[command(flatten)]
    pub study: StudyArgs,
    /// The subject to run (metadata `subject`, e.g. 01), or all.
    #[arg(long, default_value = "all", value_name = "ID|all")]
    pub subject: String,
    /// traditional | similarity | affine | variable_similarity | all.
    #[arg(long, default_value = "all", value_name = "MODEL")]
    pub model: String,
    /// The validation test whose training gives each mapping (1 needs a
    /// study with a truth: the demo, or a simulated study's truth.json).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=4), value_name = "N")]
    pub test: u8,
    /// Ring diameters, metres.
    #[arg(long, value_delimiter = ',', default_values_t = task::ring::DEFAULT_AMPLITUDES_M.to_vec(), value_name = "A,…")]
    pub amplitudes_m: Vec<f64>,
    /// Target diameters, metres.
    #[arg(long, value_delimiter = ',', default_values_t = task::ring::DEFAULT_WIDTHS_M.to_vec(), value_name = "W,…")]
    pub widths_m: Vec<f64>,
    /// Targets per ring (odd).
    #[arg(long, default_value_t = task::ring::DEFAULT_TARGETS, value_name = "N")]
    pub targets: usize,
    /// Dwell inside a target that selects it, seconds.
    #[arg(long, default_value_t = task::ring::DEFAULT_DWELL_S, value_name = "S")]
    pub dwell_s: f64,
    /// A trial not selected within this time is an error trial, seconds.
    #[arg(long, default_value_t = task::ring::DEFAULT_TIMEOUT_S, value_name = "S")]
    pub timeout_s: f64,
    /// The simulated operator's seed: the same seed gives byte-identical output.
    #[arg(long, default_value_t = task::DEFAULT_SEED, value_name = "N")]
    pub seed: u64,
    /// Variable-similarity segment length, seconds.
    #[arg(long, default_value_t = fit::DEFAULT_SEGMENT_S, value_name = "S")]
    pub segment_s: f64,
    /// Write each block as a task session (MCAP) into this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite task sessions already in --out.
    #[arg(long)]
    pub force: bool,
    /// Score these task sessions (from any operator) instead of running the simulated one.
    #[arg(long, value_name = "FILE.mcap", num_args = 1.., conflicts_with_all = ["out", "subject", "model"])]
    pub report: Vec<PathBuf>,
    /// Also write the blocks as a Rerun recording: per block the ring, the
    /// current target, the robot and the operator's hand, each trial's path
    /// and endpoint, the movement times (60 Hz of the 120 Hz streams).
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: Option<PathBuf>,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// With --json, list every trial under its condition.
    #[arg(long, requires = "json")]
    pub trials: bool,
    /// The rings' centre for every subject, metres (robot frame); default:
    /// each subject's robot centre, or the nearest centre where the arm
    /// reaches every target.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_name = "X,Y"
    )]
    pub centre_m: Vec<f64>,
    #[command(flatten)]
    pub robot: super::robot::RobotChoiceArgs,
}

/// `warpbench task`.
pub fn task_command(args: &TaskArgs) -> Result<()> {
    if !args.report.is_empty() {
        return report_command(args);
    }
    let spec = TaskSpec {
        targets: args.targets,
        amplitudes_m: args.amplitudes_m.clone(),
        widths_m: args.widths_m.clone(),
        dwell_s: args.dwell_s,
        timeout_s: args.timeout_s,
    };
    spec.check()?;
    let test = Test::from_number(args.test).context("--test")?;
    let models = super::parse_models(&args.model)?;
    let centre_m = match args.centre_m[..] {
        [] => None,
        [x, y] if x.is_finite() && y.is_finite() => Some(fit::Point::new(x, y)),
        _ => bail!("--centre-m takes two finite numbers, X,Y (metres)"),
    };
    let run = simulate(
        &args.study,
        TaskRequest {
            spec,
            test,
            models,
            subject: &args.subject,
            seed: args.seed,
            segment_s: args.segment_s,
            robot: args.robot.robot()?,
            centre_m,
        },
    )?;
    let operator_model = OperatorModelJson::of(&run, args.seed);
    if !args.json && (args.robot.urdf.is_some() || centre_m.is_some() || run.rings_moved) {
        let centres: Vec<String> = operator_model
            .ring_centres_m
            .iter()
            .map(|(s, [x, y])| format!("{s} ({x:.3}, {y:.3})"))
            .collect();
        println!(
            "robot: {}; rings about {} m{}",
            operator_model.robot,
            centres.join(", "),
            if run.rings_moved {
                " (moved from the subjects' robot centres to where the arm reaches every target)"
            } else {
                ""
            }
        );
    }
    if let Some(out) = &args.out {
        write_blocks(out, &run.blocks, args.force)?;
    }
    write_rrd(args.rrd.as_deref(), &run.blocks)?;
    let scores = score_blocks(&run.blocks, args.trials)?;
    print_report(
        args,
        &run.options.spec,
        "simulated",
        Some(operator_model),
        Some(test),
        &scores,
    )
}

/// Loads the study and runs the simulated operator as `request` says
/// ([`task::study_run::simulate`]).
pub(crate) fn simulate(study_args: &StudyArgs, request: TaskRequest<'_>) -> Result<SimulatedTask> {
    request.spec.check()?;
    fit::segment_samples(request.segment_s).context("--segment-s")?;
    let study = super::load_study::<crate::fit::Planar>(study_args)?.study;
    let truth = load_truth_params(study_args)?;
    task::study_run::simulate(&study, truth, request).map_err(|e| match e {
        task::study_run::TaskRunError::UnknownSubject { subject, known } => {
            anyhow::anyhow!("--subject {subject}: no such subject (subjects: {known})")
        }
        other => other.into(),
    })
}

/// The synthetic subjects' true parameters ([`crate::demo::task_truth`]), its note on stderr.
fn load_truth_params(args: &StudyArgs) -> Result<Option<Vec<SubjectParams>>> {
    let (params, note) = crate::demo::task_truth(args.study.as_deref())?;
    if let Some(note) = note {
        eprintln!("note: {note}");
    }
    Ok(params)
}

/// The task session file name of a block: `task_s<subject>_<model>.mcap`.
fn block_file_name(block: &TaskBlock) -> String {
    format!("task_s{}_{}.mcap", block.meta.subject, block.meta.model)
}

/// Writes every block (checked for clashes first), each atomically.
fn write_blocks(out: &Path, blocks: &[TaskBlock], force: bool) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let paths: Vec<PathBuf> = blocks
        .iter()
        .map(|b| out.join(block_file_name(b)))
        .collect();
    if !force && let Some(existing) = paths.iter().find(|p| p.exists()) {
        bail!(
            "{}: already exists (use --force to overwrite)",
            existing.display()
        );
    }
    for (block, path) in blocks.iter().zip(&paths) {
        task_session::write_task_session(path, block)?;
        println!("{}", path.display());
    }
    Ok(())
}

/// `--rrd`: the blocks as a Rerun recording, written atomically.
fn write_rrd(path: Option<&Path>, blocks: &[TaskBlock]) -> Result<()> {
    let Some(path) = path else {
        return Ok(());
    };
    #[cfg(feature = "rerun")]
    {
        let bytes = crate::viz::rerun_task::task_rrd(blocks, 2)?;
        super::write_rrd_file(path, &bytes)?;
        Ok(())
    }
    #[cfg(not(feature = "rerun"))]
    {
        let _ = (path, blocks);
        bail!("--rrd needs the Rerun logger: build with the default features")
    }
}

/// Scores every block, keyed by subject and mapping ([`task::study_run::score_blocks`]).
pub(crate) fn score_blocks(
    blocks: &[TaskBlock],
    keep_trials: bool,
) -> Result<BTreeMap<String, BTreeMap<Model, BlockScore>>> {
    Ok(task::study_run::score_blocks(blocks, keep_trials)?)
}

/// `task --report FILE…`: task sessions from any operator, scored.
fn report_command(args: &TaskArgs) -> Result<()> {
    let mut blocks = Vec::with_capacity(args.report.len());
    for path in &args.report {
        blocks.push(task_session::read_task_session(path)?);
    }
    let names: Vec<String> = args
        .report
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    // The design and the blocks' subjects and mappings are checked before
    // anything is written; each block was checked to score when it was read.
    let recorded = score_recorded(&names, &blocks, args.trials)?;
    write_rrd(args.rrd.as_deref(), &blocks)?;
    print_report(
        args,
        &recorded.spec,
        recorded.operator,
        None,
        recorded.test,
        &recorded.scores,
    )
}

/// The table, or the JSON.
fn print_report(
    args: &TaskArgs,
    spec: &TaskSpec,
    operator: &str,
    operator_model: Option<OperatorModelJson>,
    test: Option<Test>,
    scores: &BTreeMap<String, BTreeMap<Model, BlockScore>>,
) -> Result<()> {
    let report = TaskReport::new(spec, operator, operator_model, test, scores);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    print!(
        "{}",
        report_text(spec, operator, test, scores, &report.summary, &report.anova)
    );
    Ok(())
}

/// The paper-style table: mean ± s.e. over subjects per mapping, then each
/// measure's ANOVA and its significant pairs.
fn report_text(
    spec: &TaskSpec,
    operator: &str,
    test: Option<Test>,
    scores: &BTreeMap<String, BTreeMap<Model, BlockScore>>,
    summary: &BTreeMap<&'static str, BTreeMap<&'static str, MeanSe>>,
    anova: &BTreeMap<&'static str, Comparison>,
) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let trained = test.map_or(String::new(), |t| {
        format!(
            ", mappings trained as {t} trains them ({})",
            t.description()
        )
    });
    let _ = writeln!(
        out,
        "task: {} subject(s), {} operator{trained}",
        scores.len(),
        operator
    );
    let _ = writeln!(
        out,
        "      {} conditions (A {} m × W {} m) × {} targets, dwell {} s, time-out {} s",
        spec.conditions().len(),
        join(&spec.amplitudes_m),
        join(&spec.widths_m),
        spec.targets,
        spec.dwell_s,
        spec.timeout_s
    );
    let _ = writeln!(out, "mean ± s.e. over subjects:");
    let _ = writeln!(
        out,
        "{:<20} {:>15} {:>15} {:>15} {:>15}",
        "mapping", "TP bit/s", "MT s", "errors %", "path eff."
    );
    for model in Model::ALL {
        let cell = |measure: Measure, scale: f64| {
            summary
                .get(measure.name())
                .and_then(|m| m.get(model.name()))
                .map(|v| format!("{:.3} ± {:.3}", v.mean * scale, v.se * scale))
        };
        let Some(tp) = cell(Measure::Throughput, 1.0) else {
            continue;
        };
        let _ = writeln!(
            out,
            "{:<20} {:>15} {:>15} {:>15} {:>15}",
            model.name(),
            tp,
            cell(Measure::MovementTime, 1.0).unwrap_or_default(),
            cell(Measure::ErrorRate, 100.0).unwrap_or_default(),
            cell(Measure::PathEfficiency, 1.0).unwrap_or_default(),
        );
    }
    for measure in Measure::ALL {
        match anova.get(measure.name()) {
            Some(Comparison::Ran(a)) => {
                let difference = Difference {
                    scale: 1.0,
                    decimals: 3,
                    unit: a.unit,
                };
                for line in anova_lines(
                    measure.name(),
                    &a.anova,
                    difference,
                    PairsShown::Significant,
                ) {
                    let _ = writeln!(out, "{line}");
                }
            }
            Some(Comparison::Skipped { skipped }) => {
                let _ = writeln!(out, "{}: not compared: {skipped}", measure.name());
            }
            None => {}
        }
    }
    out
}

fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}
