//! The command line (docs/design.md §4): clap definitions and subcommand handlers.
//! Handlers turn library errors into `anyhow` errors with context; `main`
//! prints them and exits non-zero.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use rayon::prelude::*;
use serde::Serialize;

use crate::fit::{self, ArmLengths, FitOptions, FitStats, Model};
use crate::io::atomic::write_atomic;
use crate::io::mcap::{Compression, write_session};
use crate::io::pairs_csv::{CsvPosition, read_pairs_csv_of};
use crate::io::study_folder::{self, LoadOptions, Loaded, StudyError};
use crate::prep::{PrepOptions, TrimRule};
use crate::progress::Progress as _;
use crate::sim::{self, SimOptions};
use crate::truth::TrueWarps;
use progress::Bar;

mod apply;
#[cfg(feature = "gui")]
mod bench;
#[cfg(feature = "figures")]
mod figure;
pub mod import;
pub mod progress;
#[cfg(feature = "rerun")]
mod stream;
mod task;
pub(crate) mod teleop;

/// warpbench — find the natural mapping from a person's arm motion to a robot's.
#[derive(Debug, Parser)]
#[command(name = "warpbench", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Fit one mapping to paired samples and print its JSON.
    Fit(FitArgs),
    /// Stream rows x,y (x,y,z) through a mapping JSON, as a controller would.
    Apply(apply::ApplyArgs),
    /// Replay a recording's human stream through a mapping into the simulated arm.
    Teleop(teleop::TeleopArgs),
    /// Target acquisition through each mapping (ISO 9241-9): a simulated
    /// operator per subject, or task sessions scored; throughput and the statistics.
    Task(Box<task::TaskArgs>),
    /// Write a synthetic study (PR2 + synthetic subjects) as MCAP sessions and truth.json.
    Simulate(SimulateArgs),
    /// One row per recording: alignment offset and cost, pairs kept, duration.
    Inspect(InspectArgs),
    /// The four validation tests, the ANOVA and Tukey-Kramer (and, with truth.json, the recovery).
    Validate(ValidateArgs),
    /// Raw recordings (C3D/TRC capture + ROS 2 bag of the robot) into sessions.
    Import(Box<import::ImportArgs>),
    /// What a capture (C3D, TRC) or a ROS 2 bag holds: labels, rate, frames, topics.
    Markers(import::MarkersArgs),
    /// Paper figures (Table I, Figs. 1, 3–11) as SVG, PDF or PNG.
    #[cfg(feature = "figures")]
    Figure(figure::FigureArgs),
    /// The workbench window (the default without a subcommand).
    #[cfg(feature = "gui")]
    Gui(GuiArgs),
    /// The study, its fits and warp grids as a Rerun recording (.rrd) with a ready layout.
    #[cfg(feature = "rerun")]
    Log(stream::LogArgs),
    /// The workbench in a browser: the panel's controls beside Rerun's web
    /// viewer, refitting live on this machine; prints the URL to open.
    #[cfg(feature = "web")]
    Serve(stream::ServeArgs),
    /// docs/design.md §5's targets measured by this binary: load, validation, sliders, apply.
    #[cfg(feature = "gui")]
    Bench(bench::BenchArgs),
}

#[cfg(feature = "gui")]
#[derive(Debug, Args)]
pub struct GuiArgs {
    /// Folder of session files to open (default: the last one used, or the demo study).
    #[arg(long, value_name = "DIR")]
    pub study: Option<PathBuf>,
    /// Save a PNG of the window once the study and the first refit are drawn, then exit.
    #[arg(long, value_name = "FILE.png")]
    pub screenshot_to: Option<PathBuf>,
    /// Window size in points.
    #[arg(long, value_name = "WxH", value_parser = crate::gui::parse_window_size)]
    pub window_size: Option<[f32; 2]>,
    /// The viewer tab in front on the right.
    #[arg(long, value_enum, default_value_t = crate::viz::entities::FrontTab::TableI)]
    pub view: crate::viz::entities::FrontTab,
    /// 2: the paper's planar mappings; 3: their 3-D form (docs/design.md §2.1)
    /// [default: the last one used, else 2]
    #[arg(long, value_name = "2|3", value_parser = clap::value_parser!(u8).range(2..=3))]
    pub dims: Option<u8>,
    /// The panel's tab: `teleoperate` opens the teleoperation pad
    /// (with --screenshot-to, a replay of the chosen recording under way)
    /// [default: the last one used, else analyse]
    #[arg(long, value_enum)]
    pub tab: Option<crate::gui::settings::PanelTab>,
    /// With --tab teleoperate: `task` opens the Task mode (with
    /// --screenshot-to, a block started and the pointer on its first target).
    #[arg(long, value_enum, requires = "tab")]
    pub teleop_mode: Option<crate::gui::teleop_tab::TeleopMode>,
    /// Seconds trimmed at the start of each recording [default: the last one used, else 20].
    #[arg(long, value_name = "S")]
    pub trim_start_s: Option<f64>,
    /// Seconds trimmed at the end of each recording [default: the last one used, else 2].
    #[arg(long, value_name = "S")]
    pub trim_end_s: Option<f64>,
    /// `auto`: a recording the trims would leave with less than half of its
    /// length loses 10 % of it at each end instead; `fixed`: the trims for
    /// every recording [default: the last one used, else fixed].
    #[arg(long, value_enum, value_name = "fixed|auto")]
    pub trim: Option<TrimRule>,
}

/// `--tab`: the panel's tabs by their command-line names.
#[cfg(feature = "gui")]
impl clap::ValueEnum for crate::gui::settings::PanelTab {
    fn value_variants<'a>() -> &'a [Self] {
        &Self::ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()).help(self.description()))
    }
}

/// `--view`: the tabs by their command-line names.
impl clap::ValueEnum for crate::viz::entities::FrontTab {
    fn value_variants<'a>() -> &'a [Self] {
        &Self::ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()).help(self.description()))
    }
}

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
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3), value_name = "2|3")]
    pub dims: u8,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Folder to write the sessions and truth.json into (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Seed of the generator: the same seed writes byte-identical files.
    #[arg(long, default_value_t = crate::sim::DEFAULT_SEED)]
    pub seed: u64,
    /// Number of subjects.
    #[arg(long, default_value_t = 9, value_parser = clap::value_parser!(u16).range(1..=99))]
    pub subjects: u16,
    /// Only these recordings (file stems, e.g. s01_m1_v1); default: all 14 per subject.
    #[arg(long, value_name = "STEM", num_args = 1..)]
    pub only: Vec<String>,
    /// Leave out the optional /robot/joint_states topic (smaller files).
    #[arg(long)]
    pub no_joint_states: bool,
    /// Also write each recording as a lab would have it: a C3D capture and a
    /// ROS 2 bag of the robot, plus manifest.csv for `warpbench import`.
    #[arg(long, value_name = "DIR")]
    pub raw: Option<PathBuf>,
    /// The raw captures' frame rate, Hz (120: the round trip is exact to float32).
    #[arg(long, default_value_t = 120.0, value_name = "HZ", requires = "raw")]
    pub raw_rate_hz: f64,
    /// 2: the planar PR2 study of the paper; 3: the PR2 arm in space, motions in a
    /// horizontal and a vertical plane (recordings s01_mh5_v1 …, s01_mv5_v1 …).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3), value_name = "2|3")]
    pub dims: u8,
}

/// Where a study comes from, and how it is pre-processed.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Folder of session files (searched recursively); default: the built-in demo study.
    #[arg(long, value_name = "DIR")]
    pub study: Option<PathBuf>,
    /// Report and skip bad recordings instead of failing on the first.
    #[arg(long)]
    pub skip_bad: bool,
    #[command(flatten)]
    pub trims: TrimArgs,
}

/// How each recording of a study is trimmed.
#[derive(Debug, Args)]
pub struct TrimArgs {
    /// Seconds trimmed at the start of each recording (learning transient).
    #[arg(long, default_value_t = 20.0, value_name = "S")]
    pub trim_start_s: f64,
    /// Seconds trimmed at the end of each recording.
    #[arg(long, default_value_t = 2.0, value_name = "S")]
    pub trim_end_s: f64,
    /// `auto`: a recording these trims would leave with less than half of
    /// its length loses 10 % of it at each end instead (at most the trims);
    /// `fixed`: these trims for every recording.
    #[arg(long, value_enum, default_value_t = TrimRule::Fixed, value_name = "fixed|auto")]
    pub trim: TrimRule,
}

impl TrimArgs {
    /// The pre-processing of the trim flags.
    pub fn prep(&self) -> PrepOptions {
        PrepOptions::with_trims(self.trim_start_s, self.trim_end_s).with_rule(self.trim)
    }
}

impl StudyArgs {
    /// The pre-processing of the trim flags.
    pub fn prep(&self) -> PrepOptions {
        self.trims.prep()
    }
}

/// `--trim`: the trim rules by their command-line names.
impl clap::ValueEnum for TrimRule {
    fn value_variants<'a>() -> &'a [Self] {
        &[TrimRule::Fixed, TrimRule::Auto]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()))
    }
}

#[derive(Debug, Args)]
pub struct InspectArgs {
    #[command(flatten)]
    pub study: StudyArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// 2: every recording seen from above (x, y); 3: each 3-D recording aligned in
    /// its own coordinate plane, as `validate --dims 3` and the 3-D window align it.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3), value_name = "2|3")]
    pub dims: u8,
}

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
    /// 2: the paper's planar mappings; 3: their 3-D form (docs/design.md §2.1).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3), value_name = "2|3")]
    pub dims: u8,
}

fn parse_model(text: &str) -> Result<Model, String> {
    text.parse().map_err(|e: fit::UnknownModel| e.to_string())
}

/// `--model M|all`: the one model, or all four in the paper's order.
fn parse_models(text: &str) -> Result<Vec<Model>> {
    if text == "all" {
        return Ok(Model::ALL.to_vec());
    }
    Ok(vec![
        parse_model(text)
            .map_err(anyhow::Error::msg)
            .context("--model")?,
    ])
}

/// Parses the command line, runs it, prints any error; the process exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {}", error_text(&error));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, `: `-separated, each once: a cause whose text
/// its wrapper already printed (thiserror's `{0}` beside `#[source]`) is
/// not repeated.
pub fn error_text(error: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in error.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Fit(args)) => fit_command(&args),
        Some(Command::Simulate(args)) => simulate_command(&args),
        Some(Command::Inspect(args)) => inspect_command(&args),
        Some(Command::Validate(args)) => validate_command(&args),
        Some(Command::Import(args)) => import::import_command(&args),
        Some(Command::Markers(args)) => import::markers_command(&args),
        Some(Command::Apply(args)) => apply::apply_command(&args),
        Some(Command::Teleop(args)) => teleop::teleop_command(&args),
        Some(Command::Task(args)) => task::task_command(&args),
        #[cfg(feature = "figures")]
        Some(Command::Figure(args)) => figure::figure_command(&args),
        #[cfg(feature = "rerun")]
        Some(Command::Log(args)) => stream::log_command(&args),
        #[cfg(feature = "web")]
        Some(Command::Serve(args)) => stream::serve_command(&args),
        #[cfg(feature = "gui")]
        Some(Command::Bench(args)) => bench::bench_command(&args),
        #[cfg(feature = "gui")]
        Some(Command::Gui(args)) => crate::gui::run(crate::gui::GuiOptions {
            study: args.study,
            screenshot_to: args.screenshot_to,
            window_size: args.window_size,
            front: args.view,
            tab: args.tab,
            teleop_mode: args.teleop_mode,
            trim_start_s: args.trim_start_s,
            trim_end_s: args.trim_end_s,
            trim: args.trim,
            dims: args.dims.map(|d| {
                if d == 3 {
                    crate::gui::settings::StudyDims::Spatial
                } else {
                    crate::gui::settings::StudyDims::Planar
                }
            }),
        }),
        #[cfg(feature = "gui")]
        None => crate::gui::run(crate::gui::GuiOptions::default()),
        #[cfg(not(feature = "gui"))]
        None => {
            use clap::CommandFactory;
            Cli::command().print_help()?;
            println!();
            Ok(())
        }
    }
}

/// `warpbench fit --pairs …`: the mapping JSON of the pairs.
fn fit_command(args: &FitArgs) -> Result<()> {
    let segment_s = args.segment_s.unwrap_or(fit::default_segment_s(args.dims));
    let segment_samples = fit::segment_samples(segment_s).context("--segment-s")?;
    let arms = match (args.human_arm_m, args.robot_arm_m) {
        (Some(human), Some(robot)) => Some(ArmLengths::new(human, robot)?),
        _ => None,
    };
    let json = if args.dims == 3 {
        let (stats, arms, source) = source_stats::<fit::Spatial>(args, arms, segment_samples)?;
        fitted_json::<fit::Spatial>(args, &stats, arms, &source)?
    } else {
        let (stats, arms, source) = source_stats::<fit::Planar>(args, arms, segment_samples)?;
        fitted_json::<fit::Planar>(args, &stats, arms, &source)?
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
fn source_stats<S: crate::eval::EvalSpace>(
    args: &FitArgs,
    mut arms: Option<ArmLengths>,
    segment_samples: usize,
) -> Result<(FitStats<S>, Option<ArmLengths>, String)>
where
    S::Point: CsvPosition,
{
    let mut stats = FitStats::<S>::default();
    let source = if let (Some(dir), Some(id)) = (&args.study, &args.subject) {
        let prep = args.trims.prep();
        let options = LoadOptions {
            prep,
            skip_bad: false,
        };
        let study = study_folder::load_study_as::<S::Point>(dir, &options, &Bar::new("loading", 0))
            .map_err(|e| with_skip_bad_hint(e, prep.trim_rule))?
            .study;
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
        path.display().to_string()
    } else {
        bail!("give --pairs FILE.csv or --study DIR --subject ID");
    };
    Ok((stats, arms, source))
}

/// The mapping JSON of `args.model` fitted to `stats` in space `S`.
fn fitted_json<S: fit::Space>(
    args: &FitArgs,
    stats: &FitStats<S>,
    arms: Option<ArmLengths>,
    source: &str,
) -> Result<String> {
    if args.model == Model::Traditional && arms.is_none() {
        bail!("the traditional model needs --human-arm-m and --robot-arm-m");
    }
    let options = FitOptions {
        allow_reflection: args.allow_reflection,
        arms,
    };
    let mapping = S::fit(args.model, stats, &options)
        .with_context(|| format!("{source}: cannot fit the {} mapping", args.model))?;
    Ok(format!("{}\n", serde_json::to_string(&mapping)?))
}

fn write_output(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, bytes).with_context(|| format!("{}: cannot write", path.display()))
}

/// `warpbench simulate`: the synthetic study as session files plus `truth.json`.
fn simulate_command(args: &SimulateArgs) -> Result<()> {
    let options = SimOptions {
        seed: args.seed,
        subjects: usize::from(args.subjects),
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create", args.out.display()))?;
    if args.dims == 3 {
        return simulate3_command(args, options);
    }
    let simulator = sim::Simulator::new(options);
    let plan = only(simulator.plan(), &args.only, "s01_m1_v1")?;
    if !(args.raw_rate_hz.is_finite() && (1.0..=10_000.0).contains(&args.raw_rate_hz)) {
        bail!(
            "--raw-rate-hz {}: give a rate from 1 to 10000 Hz",
            args.raw_rate_hz
        );
    }
    write_sessions(args, &plan, |planned| {
        let session = simulator.recording(planned);
        if let Some(raw) = &args.raw {
            import::write_raw_recording(raw, planned, &session, args.raw_rate_hz)?;
        }
        Ok(session)
    })?;
    if let Some(raw) = &args.raw {
        import::write_raw_manifest(raw, &simulator, &plan)?;
    }
    let truth = serde_json::to_string_pretty(&sim::truth(&options))? + "\n";
    write_output(&args.out.join("truth.json"), truth.as_bytes())?;
    eprintln!(
        "wrote {} sessions and truth.json to {}",
        plan.len(),
        args.out.display()
    );
    Ok(())
}

/// The planned recordings `--only` keeps (all without it); an unknown name is an error.
fn only(
    mut plan: Vec<sim::PlannedRecording>,
    only: &[String],
    example: &str,
) -> Result<Vec<sim::PlannedRecording>> {
    if let Some(unknown) = only
        .iter()
        .find(|name| !plan.iter().any(|p| &p.name == *name))
    {
        bail!("--only {unknown}: no such recording (names look like {example})");
    }
    if !only.is_empty() {
        plan.retain(|p| only.contains(&p.name));
    }
    Ok(plan)
}

/// Simulates and writes every planned recording as `<out>/<name>.mcap`, in parallel.
fn write_sessions(
    args: &SimulateArgs,
    plan: &[sim::PlannedRecording],
    recording: impl Fn(&sim::PlannedRecording) -> Result<crate::session::Session> + Sync,
) -> Result<()> {
    let bar = Bar::new("simulating", plan.len() as u64);
    plan.par_iter().try_for_each(|planned| -> Result<()> {
        let mut session = recording(planned)?;
        if args.no_joint_states {
            session.joints = None;
        }
        write_session(
            &args.out.join(format!("{}.mcap", planned.name)),
            &session,
            Compression::Zstd,
        )?;
        bar.advance(1);
        Ok(())
    })?;
    bar.finish();
    Ok(())
}

/// `warpbench simulate --dims 3`: the 3-D study's sessions (z kept) and its 3-D `truth.json`.
fn simulate3_command(args: &SimulateArgs, options: SimOptions) -> Result<()> {
    if args.raw.is_some() {
        bail!("--raw writes the planar study's raw captures; it does not go with --dims 3 yet");
    }
    let simulator = sim::spatial::Simulator3::new(options);
    let plan = only(simulator.plan(), &args.only, "s01_mh5_v1 or s01_mv6_v2")?;
    write_sessions(args, &plan, |planned| Ok(simulator.recording(planned)))?;
    let truth = serde_json::to_string_pretty(&sim::spatial::truth3(&options))? + "\n";
    write_output(&args.out.join("truth.json"), truth.as_bytes())?;
    eprintln!(
        "wrote {} 3-D sessions and truth.json to {}",
        plan.len(),
        args.out.display()
    );
    Ok(())
}

/// The ground truth of a simulated study: `truth.json` in the study folder,
/// or the demo study's own.
pub fn load_truth(args: &StudyArgs) -> Result<Option<TrueWarps>> {
    let Some(dir) = &args.study else {
        return Ok(Some(sim::truth(&SimOptions::default()).warps()));
    };
    let path = dir.join("truth.json");
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    if truth_dims(&text) == Some(3) {
        eprintln!(
            "note: {} is the truth of a 3-D study; its recovery needs --dims 3",
            path.display()
        );
        return Ok(None);
    }
    let truth: sim::Truth = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a warpbench truth file", path.display()))?;
    Ok(Some(truth.warps()))
}

/// The `"dims"` of a truth file (absent: 2).
fn truth_dims(text: &str) -> Option<u64> {
    let value: serde_json::Value = serde_json::from_str(text).ok()?;
    Some(value.get("dims").and_then(|d| d.as_u64()).unwrap_or(2))
}

/// The 3-D ground truth: `truth.json` of a 3-D study, or the 3-D demo study's own.
fn load_truth3(args: &StudyArgs) -> Result<Option<crate::truth::TrueWarps3>> {
    let Some(dir) = &args.study else {
        return Ok(Some(sim::spatial::truth3(&SimOptions::default()).warps()));
    };
    let path = dir.join("truth.json");
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    if truth_dims(&text) != Some(3) {
        eprintln!(
            "note: {} is the truth of a planar study; no 3-D recovery",
            path.display()
        );
        return Ok(None);
    }
    let truth: sim::spatial::Truth3 = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a warpbench 3-D truth file", path.display()))?;
    Ok(Some(truth.warps()))
}

/// Loads the 3-D study of `--study` (the sessions' z kept), or the 3-D demo
/// study; says once when every z is 0.
pub(crate) fn load_study3(args: &StudyArgs) -> Result<Loaded<crate::fit::Point3>> {
    let loaded = load_study_in(args, |prep| {
        crate::demo::demo_study3(&SimOptions::default(), prep, &Bar::new("simulating", 0))
            .context("the built-in 3-D demo study")
    })?;
    let planar = loaded.study.recordings().all(|r| {
        let pairs = r.prepared.pairs.as_ref();
        pairs
            .human_m
            .iter()
            .chain(pairs.robot_m)
            .all(|p| p.z == 0.0)
    });
    if planar {
        eprintln!(
            "note: every session's z is 0 (a planar study): the 3-D models then predict what \
             the 2-D ones do; --dims 2 gives the paper's"
        );
    }
    Ok(loaded)
}

/// Writes an `.rrd` atomically (a temporary file, then a rename) and says
/// so on stderr: "wrote PATH (N MB)".
#[cfg(feature = "rerun")]
pub(crate) fn write_rrd_file(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    crate::io::atomic::write_atomic(path, bytes)
        .with_context(|| format!("{}: cannot write", path.display()))?;
    eprintln!(
        "wrote {} ({:.1} MB)",
        path.display(),
        bytes.len() as f64 / 1e6
    );
    Ok(())
}

/// Loads the study of `--study`, or the built-in demo study.
pub fn load_study(args: &StudyArgs) -> Result<Loaded> {
    load_study_in(args, |prep| {
        crate::demo::demo_study(&SimOptions::default(), prep, &Bar::new("simulating", 0))
            .context("the built-in demo study")
    })
}

/// The study of `--study` with positions `P` (skipped recordings reported),
/// or `demo` without it; both pre-processed with the trim flags.
fn load_study_in<P: crate::prep::SamplePosition>(
    args: &StudyArgs,
    demo: impl FnOnce(&PrepOptions) -> Result<Loaded<P>>,
) -> Result<Loaded<P>> {
    let prep = args.prep();
    let Some(dir) = &args.study else {
        return demo(&prep);
    };
    let options = LoadOptions {
        prep,
        skip_bad: args.skip_bad,
    };
    let loaded = study_folder::load_study_as::<P>(dir, &options, &Bar::new("loading", 0))
        .map_err(|e| with_skip_bad_hint(e, prep.trim_rule))?;
    for skipped in &loaded.skipped {
        eprintln!("skipped: {skipped}");
    }
    Ok(loaded)
}

/// A bad recording stopped the load: say how to skip it, or, when the
/// fixed trims left it too short, how to trim it to fit.
fn with_skip_bad_hint(error: StudyError, rule: TrimRule) -> anyhow::Error {
    let too_short = match &error {
        StudyError::Recording(e) | StudyError::AllBad { first: e, .. } => {
            e.is_too_short_for_trim() && rule == TrimRule::Fixed
        }
        _ => false,
    };
    let fit_hint = "use --trim auto for trims that fit short recordings, or lower \
                    --trim-start-s and --trim-end-s";
    match error {
        StudyError::Recording(_) if too_short => anyhow::anyhow!(
            "{} ({fit_hint}; --skip-bad reports and skips bad recordings)",
            error_text(&error.into())
        ),
        StudyError::Recording(_) => anyhow::anyhow!(
            "{} (use --skip-bad to report and skip bad recordings)",
            error_text(&error.into())
        ),
        other if too_short => anyhow::anyhow!("{} ({fit_hint})", error_text(&other.into())),
        other => other.into(),
    }
}

/// One row of `inspect --json`.
#[derive(Serialize)]
struct InspectRow<'a> {
    subject: &'a str,
    motion: &'a str,
    viewing: &'a str,
    /// The coordinate plane the recording was aligned in (`prep::AlignmentPlane`).
    alignment_plane: &'static str,
    offset_samples: i64,
    offset_s: f64,
    alignment_cost_m: f64,
    pairs: usize,
    duration_s: f64,
    /// The trims this recording got (the auto rule shortens them for a short one).
    trim_start_s: f64,
    trim_end_s: f64,
}

/// `warpbench inspect`: alignment and pairs per recording.
fn inspect_command(args: &InspectArgs) -> Result<()> {
    let prep = args.study.prep();
    if args.dims == 3 {
        print_inspection(&load_study3(&args.study)?.study, &prep, args.json)
    } else {
        print_inspection(&load_study(&args.study)?.study, &prep, args.json)
    }
}

/// `inspect`'s table or JSON of a loaded study.
fn print_inspection<P: crate::prep::SamplePosition>(
    study: &crate::study::Study<P>,
    prep: &PrepOptions,
    json: bool,
) -> Result<()> {
    let rows: Vec<(&str, InspectRow)> = study
        .recordings()
        .map(|r| {
            let a = &r.prepared.alignment;
            let trim = prep.trims_for(r.prepared.duration_s());
            let row = InspectRow {
                subject: &r.meta.subject,
                motion: &r.meta.motion,
                viewing: &r.meta.viewing,
                alignment_plane: P::alignment_plane(&r.prepared.robot_m).name(),
                offset_samples: a.offset_samples,
                offset_s: a.offset_samples as f64 / crate::SAMPLE_RATE_HZ,
                alignment_cost_m: a.cost_m,
                pairs: r.prepared.pairs.len(),
                duration_s: r.prepared.duration_s(),
                trim_start_s: trim.start_s,
                trim_end_s: trim.end_s,
            };
            (r.name.as_str(), row)
        })
        .collect();
    if json {
        let rows: std::collections::BTreeMap<&str, InspectRow> = rows.into_iter().collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "recordings": rows }))?
        );
        return Ok(());
    }
    println!("{}", study.trim_summary(prep));
    println!(
        "{:<16} {:>7} {:>6} {:>7} {:>10} {:>8} {:>9} {:>10} {:>7} {:>10}",
        "recording",
        "subject",
        "motion",
        "viewing",
        "plane",
        "offset",
        "offset_s",
        "cost_mm",
        "pairs",
        "duration_s"
    );
    for (name, row) in rows {
        println!(
            "{:<16} {:>7} {:>6} {:>7} {:>10} {:>8} {:>9.3} {:>10.2} {:>7} {:>10.1}",
            name,
            row.subject,
            row.motion,
            row.viewing,
            row.alignment_plane,
            row.offset_samples,
            row.offset_s,
            row.alignment_cost_m * 1000.0,
            row.pairs,
            row.duration_s
        );
    }
    Ok(())
}

/// `warpbench validate`: tests 1–4, ANOVA, Tukey-Kramer, recovery.
fn validate_command(args: &ValidateArgs) -> Result<()> {
    let start = std::time::Instant::now();
    let segment_s = args.segment_s.unwrap_or(fit::default_segment_s(args.dims));
    fit::segment_samples(segment_s).context("--segment-s")?;
    let options = crate::eval::ValidateOptions {
        segment_s,
        ..Default::default()
    };
    let prep = args.study.prep();
    let (loaded_times, load_wall, trims, (validation, timings)) = if args.dims == 3 {
        let loaded = load_study3(&args.study)?;
        let truth = load_truth3(&args.study)?;
        let load_wall = start.elapsed();
        let result = crate::eval::validate3(&loaded.study, truth.as_ref(), &options)?;
        let trims = loaded.study.trim_summary(&prep);
        (
            (loaded.read_cpu, loaded.prepare_cpu),
            load_wall,
            trims,
            result,
        )
    } else {
        let loaded = load_study(&args.study)?;
        let truth = load_truth(&args.study)?;
        let load_wall = start.elapsed();
        let result = crate::eval::validate(&loaded.study, truth.as_ref(), &options)?;
        let trims = loaded.study.trim_summary(&prep);
        (
            (loaded.read_cpu, loaded.prepare_cpu),
            load_wall,
            trims,
            result,
        )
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
