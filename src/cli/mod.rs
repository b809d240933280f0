//! The command line (docs/design.md §4): clap definitions and subcommand handlers.
//! Handlers turn library errors into `anyhow` errors with context; `main`
//! prints them and exits non-zero.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

use crate::fit::{Dims, Model, UnknownModel};
use crate::prep::{PrepOptions, TrimRule};

mod anova_text;
mod apply;
#[cfg(feature = "gui")]
mod bench;
mod cache;
#[cfg(feature = "figures")]
mod figure;
mod fit;
pub mod import;
mod inspect;
pub mod progress;
pub mod robot;
mod simulate;
#[cfg(feature = "rerun")]
mod stream;
pub mod study_source;
mod task;
pub(crate) mod teleop;
mod validate;

#[cfg(feature = "rerun")]
pub(crate) use study_source::write_rrd_file;
pub use study_source::{load_study, load_truth};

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
    Fit(fit::FitArgs),
    /// Stream rows x,y (x,y,z) through a mapping JSON, as a controller would.
    Apply(apply::ApplyArgs),
    /// Replay a recording's human stream through a mapping into the simulated arm.
    Teleop(teleop::TeleopArgs),
    /// Target acquisition through each mapping (ISO 9241-9): a simulated
    /// operator per subject, or task sessions scored; throughput and the statistics.
    Task(Box<task::TaskArgs>),
    /// Write a synthetic study (PR2 + synthetic subjects) as MCAP sessions and truth.json.
    Simulate(simulate::SimulateArgs),
    /// One row per recording: alignment offset and cost, pairs kept, duration.
    Inspect(inspect::InspectArgs),
    /// The four validation tests, the ANOVA and Tukey-Kramer (and, with truth.json, the recovery).
    Validate(validate::ValidateArgs),
    /// Raw recordings into sessions: the person's capture (C3D, TRC, Motive,
    /// Qualisys, Nexus) or bag, and the robot's bag or text log.
    Import(Box<import::ImportArgs>),
    /// What a capture (C3D, TRC, Motive, Qualisys, Nexus), a ROS 2 bag or a
    /// robot's log holds: markers, bodies, rate, frames, topics, columns.
    Markers(import::MarkersArgs),
    /// A robot's chain from its URDF: joints, limits, reach, workspace; `--fk`, `--ik`.
    Robot(robot::RobotArgs),
    /// The pre-processed cache: where it is and its size; `--clear` empties it.
    Cache(cache::CacheCommandArgs),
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
    #[arg(long, value_enum, value_name = "2|3", hide_possible_values = true)]
    pub dims: Option<Dims>,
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
    /// Open with the Uncertainty toggle on: each warp node's 95 % bootstrap
    /// ellipse, the parameters' intervals and the "is the warp real?" verdict.
    #[arg(long)]
    pub uncertainty: bool,
    #[command(flatten)]
    pub cache: CacheArgs,
    /// The arm the Teleoperate tab drives, from its URDF (with the chain
    /// flags); default the built-in PR2.
    #[command(flatten)]
    pub robot: robot::RobotChoiceArgs,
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
    #[command(flatten)]
    pub cache: CacheArgs,
}

/// The bootstrap's intervals (`--ci`) and how it resamples.
#[derive(Debug, Args)]
pub struct BootstrapArgs {
    /// Add 95 % bootstrap intervals (moving blocks within each recording;
    /// whole segments for the variable similarity; docs/uncertainty.md). In
    /// figures: each warp node's 95 % ellipse, and Fig. 4's 95 % intervals.
    #[arg(long, visible_alias = "uncertainty")]
    pub ci: bool,
    /// Bootstrap resamples.
    #[arg(long, default_value_t = crate::fit::bootstrap::DEFAULT_RESAMPLES, value_name = "N", requires = "ci")]
    pub resamples: usize,
    /// Bootstrap block length, seconds (whole 120 Hz samples).
    #[arg(long, default_value_t = crate::fit::bootstrap::DEFAULT_BLOCK_S, value_name = "S", requires = "ci")]
    pub block_s: f64,
    /// Seed of the bootstrap's generator: the same seed gives the same intervals.
    #[arg(long, default_value_t = 0, value_name = "N", requires = "ci")]
    pub seed: u64,
}

impl BootstrapArgs {
    /// The bootstrap's options, checked; `None` without `--ci`.
    pub fn options(&self) -> anyhow::Result<Option<crate::fit::bootstrap::BootstrapOptions>> {
        if !self.ci {
            return Ok(None);
        }
        let options = crate::fit::bootstrap::BootstrapOptions {
            resamples: self.resamples,
            block_s: self.block_s,
            seed: self.seed,
        };
        options.block_samples().map_err(|e| {
            let flag = match e {
                crate::fit::bootstrap::BootstrapError::Resamples(_) => "--resamples",
                _ => "--block-s",
            };
            anyhow::anyhow!("{flag}: {e}")
        })?;
        Ok(Some(options))
    }
}

/// Where pre-processed sessions are kept between runs.
#[derive(Debug, Args)]
pub struct CacheArgs {
    /// Keep pre-processed sessions in DIR (default: the user's cache folder,
    /// $XDG_CACHE_HOME/warpbench/prep, i.e. ~/.cache/warpbench/prep).
    #[arg(long, value_name = "DIR")]
    pub cache_dir: Option<PathBuf>,
    /// Read and pre-process every session, neither using nor filling the cache.
    #[arg(long, conflicts_with = "cache_dir")]
    pub no_cache: bool,
    /// Keep the cache within MB MiB: after a load stores sessions, the least
    /// recently used are deleted until the rest fit.
    #[arg(long, default_value_t = crate::io::prep_cache::DEFAULT_MAX_BYTES >> 20, value_name = "MB")]
    pub cache_max_mb: u64,
}

impl CacheArgs {
    /// The cache these flags name (none with `--no-cache`, or without a home folder).
    pub fn cache(&self) -> Option<crate::io::prep_cache::PrepCache> {
        crate::io::prep_cache::PrepCache::chosen(self.no_cache, self.cache_dir.as_deref())
            .map(|cache| cache.with_max_bytes(self.cache_max_mb.saturating_mul(1 << 20)))
    }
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

/// `--dims`: the dimensions by their command-line names, 2 and 3.
impl clap::ValueEnum for Dims {
    fn value_variants<'a>() -> &'a [Self] {
        &Dims::ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(match self {
            Dims::Planar => "2",
            Dims::Spatial => "3",
        }))
    }
}

fn parse_model(text: &str) -> Result<Model, UnknownModel> {
    text.parse()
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
        Some(Command::Fit(args)) => fit::fit_command(&args),
        Some(Command::Simulate(args)) => simulate::simulate_command(&args),
        Some(Command::Inspect(args)) => inspect::inspect_command(&args),
        Some(Command::Validate(args)) => validate::validate_command(&args),
        Some(Command::Import(args)) => import::import_command(&args),
        Some(Command::Markers(args)) => import::markers_command(&args),
        Some(Command::Robot(args)) => robot::robot_command(&args),
        Some(Command::Cache(args)) => cache::cache_command(&args),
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
            dims: args.dims,
            uncertainty: args.uncertainty,
            no_cache: args.cache.no_cache,
            cache_dir: args.cache.cache_dir,
            cache_max_mb: Some(args.cache.cache_max_mb),
            robot: args.robot.robot()?,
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
