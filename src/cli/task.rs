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
use serde::Serialize;

use super::StudyArgs;
use crate::eval::{StudyStats, Test};
use crate::fit::{self, Model};
use crate::io::task_session;
use crate::sim::{self, SimOptions, SubjectParams};
use crate::task::compare::{self, Comparison, MeanSe, Measure};
use crate::task::{self, BlockScore, OperatorParams, TaskBlock, TaskSpec, TaskStudyOptions};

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

/// The design as the JSON reports it.
#[derive(Serialize)]
struct TaskJson<'a> {
    targets: usize,
    amplitudes_m: &'a [f64],
    widths_m: &'a [f64],
    dwell_s: f64,
    timeout_s: f64,
}

/// `task --json`.
#[derive(Serialize)]
struct Report<'a> {
    task: TaskJson<'a>,
    operator: &'a str,
    /// The simulated operator's parameters and where its `g` came from.
    #[serde(skip_serializing_if = "Option::is_none")]
    operator_model: Option<OperatorModelJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    test: Option<u8>,
    subjects: &'a BTreeMap<String, BTreeMap<Model, BlockScore>>,
    /// Per measure and mapping: the mean ± s.e. over subjects.
    summary: BTreeMap<&'static str, BTreeMap<&'static str, MeanSe>>,
    anova: BTreeMap<&'static str, Comparison>,
}

#[derive(Serialize)]
struct OperatorModelJson {
    correspondence: &'static str,
    seed: u64,
    /// The arm driven.
    robot: String,
    /// Each subject's rings' centre, metres (robot frame).
    ring_centres_m: BTreeMap<String, [f64; 2]>,
    #[serde(flatten)]
    params: OperatorParams,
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
    let (blocks, truth, options) = (run.blocks, run.truth, run.options);
    let robot = crate::robot::reach_check::ReachCheck::<fit::Point>::robot_name(&options.robot);
    let ring_centres_m: BTreeMap<String, [f64; 2]> = blocks
        .iter()
        .map(|b| (b.meta.subject.clone(), b.meta.centre_m))
        .collect();
    if !args.json && (args.robot.urdf.is_some() || centre_m.is_some() || run.rings_moved) {
        let centres: Vec<String> = ring_centres_m
            .iter()
            .map(|(s, [x, y])| format!("{s} ({x:.3}, {y:.3})"))
            .collect();
        println!(
            "robot: {robot}; rings about {} m{}",
            centres.join(", "),
            if run.rings_moved {
                " (moved from the subjects' robot centres to where the arm reaches every target)"
            } else {
                ""
            }
        );
    }
    if let Some(out) = &args.out {
        write_blocks(out, &blocks, args.force)?;
    }
    write_rrd(args.rrd.as_deref(), &blocks)?;
    let scores = score_blocks(&blocks, args.trials)?;
    let correspondence = if truth.is_some() {
        "truth"
    } else {
        "held_out_variable_similarity"
    };
    print_report(
        args,
        &options.spec,
        "simulated",
        Some(OperatorModelJson {
            correspondence,
            seed: args.seed,
            robot,
            ring_centres_m,
            params: options.params,
        }),
        Some(test),
        &scores,
    )
}

/// A simulated task study: its blocks, whether the study had a truth, the options it ran with.
pub(crate) struct SimulatedTask {
    pub blocks: Vec<TaskBlock>,
    pub truth: Option<Vec<SubjectParams>>,
    pub options: TaskStudyOptions,
    /// Some subject's rings were placed away from its robot centre.
    pub rings_moved: bool,
}

/// What a simulated task study runs: the design, the test that trains the
/// mappings, the models, `subject` (an id or `all`), the seed, the
/// variable similarity's segment, the arm and the rings' centre.
pub(crate) struct TaskRequest<'a> {
    pub spec: TaskSpec,
    pub test: Test,
    pub models: Vec<Model>,
    pub subject: &'a str,
    pub seed: u64,
    pub segment_s: f64,
    pub robot: crate::robot::choice::Robot,
    pub centre_m: Option<fit::Point>,
}

/// Loads the study and runs the simulated operator as `request` says, each
/// mapping trained as its test trains it.
pub(crate) fn simulate(study_args: &StudyArgs, request: TaskRequest<'_>) -> Result<SimulatedTask> {
    let TaskRequest {
        spec,
        test,
        models,
        subject,
        seed,
        segment_s,
        robot,
        centre_m,
    } = request;
    spec.check()?;
    let n = fit::segment_samples(segment_s).context("--segment-s")?;
    let study = super::load_study::<crate::fit::Planar>(study_args)?.study;
    let subjects: Vec<usize> = if subject == "all" {
        (0..study.subjects.len()).collect()
    } else {
        match study.subjects.iter().position(|s| s.id == subject) {
            Some(s) => vec![s],
            None => bail!(
                "--subject {subject}: no such subject (subjects: {})",
                study.subject_ids()
            ),
        }
    };
    let truth = load_truth_params(study_args)?;
    let stats = StudyStats::new(&study, n)?;
    let options = TaskStudyOptions {
        spec,
        test,
        models,
        subjects,
        seed,
        params: OperatorParams::default(),
        robot,
        centre_m,
    };
    let blocks = task::run_study(&study, &stats, truth.as_deref(), &options)?;
    let rings_moved = options.centre_m.is_none()
        && blocks.iter().any(|b| {
            study
                .subjects
                .iter()
                .position(|s| s.id == b.meta.subject)
                .is_some_and(|s| {
                    let c = task::plan::robot_centre(&study, s);
                    [c.x, c.y] != b.meta.centre_m
                })
        });
    Ok(SimulatedTask {
        blocks,
        truth,
        options,
        rings_moved,
    })
}

/// The synthetic subjects' true parameters: the demo's own, or a simulated
/// study's `truth.json`; `None` for a study without one.
fn load_truth_params(args: &StudyArgs) -> Result<Option<Vec<SubjectParams>>> {
    let Some(dir) = &args.study else {
        return Ok(Some(sim::subjects(&SimOptions::default())));
    };
    let path = dir.join("truth.json");
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a warpbench truth file", path.display()))?;
    if value.get("dims").and_then(|d| d.as_u64()) == Some(3) {
        eprintln!(
            "note: {} is the truth of a 3-D study; the task is planar, so the operator is modelled from held-out recordings",
            path.display()
        );
        return Ok(None);
    }
    let truth: sim::Truth = serde_json::from_value(value)
        .with_context(|| format!("{}: not a warpbench truth file", path.display()))?;
    Ok(Some(
        truth.subjects.into_values().map(|s| s.params).collect(),
    ))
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

/// Scores every block, keyed by subject and mapping.
pub(crate) fn score_blocks(
    blocks: &[TaskBlock],
    keep_trials: bool,
) -> Result<BTreeMap<String, BTreeMap<Model, BlockScore>>> {
    let mut out: BTreeMap<String, BTreeMap<Model, BlockScore>> = BTreeMap::new();
    for block in blocks {
        let model: Model = block
            .meta
            .model
            .parse()
            .map_err(|e: fit::UnknownModel| anyhow::anyhow!("{e}"))?;
        let score = task::score::score_block(block, keep_trials).with_context(|| {
            format!(
                "subject {}, {} mapping",
                block.meta.subject, block.meta.model
            )
        })?;
        out.entry(block.meta.subject.clone())
            .or_default()
            .insert(model, score);
    }
    Ok(out)
}

/// `task --report FILE…`: task sessions from any operator, scored.
fn report_command(args: &TaskArgs) -> Result<()> {
    let mut blocks = Vec::with_capacity(args.report.len());
    for path in &args.report {
        blocks.push(task_session::read_task_session(path)?);
    }
    let spec = blocks[0].meta.spec.clone();
    if let Some((path, _)) = args
        .report
        .iter()
        .zip(&blocks)
        .find(|(_, b)| b.meta.spec != spec)
    {
        bail!(
            "{}: its task design differs from {}'s: blocks compared together share one design",
            path.display(),
            args.report[0].display()
        );
    }
    let mut seen = std::collections::BTreeSet::new();
    for (path, block) in args.report.iter().zip(&blocks) {
        if !seen.insert((block.meta.subject.clone(), block.meta.model.clone())) {
            bail!(
                "{}: a second block of subject {} through the {} mapping",
                path.display(),
                block.meta.subject,
                block.meta.model
            );
        }
    }
    write_rrd(args.rrd.as_deref(), &blocks)?;
    // Each block was checked to score when it was read.
    let scores = score_blocks(&blocks, args.trials)?;
    let operators: std::collections::BTreeSet<&str> =
        blocks.iter().map(|b| b.meta.operator.name()).collect();
    let operator = if operators.len() == 1 {
        blocks[0].meta.operator.name()
    } else {
        "mixed"
    };
    let tests: std::collections::BTreeSet<Option<u8>> =
        blocks.iter().map(|b| b.meta.test).collect();
    let test = if tests.len() == 1 {
        blocks[0].meta.test.and_then(Test::from_number)
    } else {
        None
    };
    print_report(args, &spec, operator, None, test, &scores)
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
    let summary = compare::summarise(scores);
    let anova = compare::compare_all(scores);
    if args.json {
        let report = Report {
            task: TaskJson {
                targets: spec.targets,
                amplitudes_m: &spec.amplitudes_m,
                widths_m: &spec.widths_m,
                dwell_s: spec.dwell_s,
                timeout_s: spec.timeout_s,
            },
            operator,
            operator_model,
            test: test.map(Test::number),
            subjects: scores,
            summary,
            anova,
        };
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    print!(
        "{}",
        report_text(spec, operator, test, scores, &summary, &anova)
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
