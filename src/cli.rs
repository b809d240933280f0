//! The command line (DESIGN.md §4): clap definitions and subcommand handlers.
//! Handlers turn library errors into `anyhow` errors with context; `main`
//! prints them and exits non-zero.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use crate::fit::{self, ArmLengths, FitOptions, FitStats, Model};
use crate::io::atomic::write_atomic;
use crate::io::pairs_csv::read_pairs_csv;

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
}

#[derive(Debug, Args)]
pub struct FitArgs {
    /// Pairs CSV: recording,human_x_m,human_y_m,robot_x_m,robot_y_m (recording optional; 120 Hz).
    #[arg(long, value_name = "FILE.csv")]
    pub pairs: PathBuf,
    /// The mapping to fit.
    #[arg(long, value_parser = parse_model, value_name = "MODEL",
          help = "traditional | similarity | affine | variable_similarity")]
    pub model: Model,
    /// Variable-similarity segment length, seconds (n = round(S·120) samples).
    #[arg(long, default_value_t = fit::DEFAULT_SEGMENT_S, value_name = "S")]
    pub segment_s: f64,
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
}

fn parse_model(text: &str) -> Result<Model, String> {
    text.parse().map_err(|e: fit::UnknownModel| e.to_string())
}

/// Parses the command line, runs it, prints any error; the process exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Fit(args)) => fit_command(&args),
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
    let path = &args.pairs;
    let segment_samples = fit::segment_samples(args.segment_s).context("--segment-s")?;
    let arms = match (args.human_arm_m, args.robot_arm_m) {
        (Some(human), Some(robot)) => Some(ArmLengths::new(human, robot)?),
        _ if args.model == Model::Traditional => {
            bail!("the traditional model needs --human-arm-m and --robot-arm-m")
        }
        _ => None,
    };
    let recordings = read_pairs_csv(path)?;
    let mut stats = FitStats::default();
    for recording in &recordings {
        stats += FitStats::from_pairs(recording.pairs.as_ref(), segment_samples)
            .with_context(|| format!("{}: recording {:?}", path.display(), recording.name))?;
    }
    let options = FitOptions {
        allow_reflection: args.allow_reflection,
        arms,
    };
    let mapping = fit::fit(args.model, &stats, &options)
        .with_context(|| format!("{}: cannot fit the {} mapping", path.display(), args.model))?;
    let json = format!("{}\n", mapping.to_json());
    match &args.out {
        Some(out) => write_output(out, json.as_bytes()),
        None => {
            print!("{json}");
            Ok(())
        }
    }
}

fn write_output(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, bytes).with_context(|| format!("{}: cannot write", path.display()))
}
