//! `warpbench simulate`: a synthetic study, planar or in space, as session
//! files with its `truth.json` (and, planar, the raw captures a lab would have).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use rayon::prelude::*;

use super::import;
use super::progress::Bar;
use super::study_source::write_output;
use crate::fit::{self, Dims, Planar, Spatial};
use crate::io::mcap::{Compression, write_session};
use crate::progress::Progress as _;
use crate::sim::{self, SimOptions, Simulated, StudySimulator};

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
    #[arg(long, value_enum, default_value_t = fit::Dims::Planar, value_name = "2|3", hide_possible_values = true)]
    pub dims: fit::Dims,
    /// The robot the subjects mimic, from its URDF (with the chain flags):
    /// the same plan and subjects, the motions placed and scaled inside its
    /// reach in the study's plane and driven through its inverse kinematics;
    /// default the built-in PR2.
    #[arg(long, value_name = "FILE.urdf")]
    pub urdf: Option<PathBuf>,
    #[command(flatten)]
    pub chain: super::robot::ChainArgs,
}

/// `warpbench simulate`: the synthetic study as session files plus `truth.json`.
pub(super) fn simulate_command(args: &SimulateArgs) -> Result<()> {
    let options = SimOptions {
        seed: args.seed,
        subjects: usize::from(args.subjects),
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create", args.out.display()))?;
    if let Some(urdf) = &args.urdf {
        if args.dims == Dims::Spatial {
            bail!("--urdf simulates the planar study; it does not go with --dims 3 yet");
        }
        if args.raw.is_some() {
            bail!("--raw writes the built-in PR2's raw captures; it does not go with --urdf yet");
        }
        let chain = std::sync::Arc::new(args.chain.load(urdf)?);
        return simulate_on_chain(args, options, urdf, chain);
    }
    match args.dims {
        Dims::Planar => simulate_in::<Planar>(args, options),
        Dims::Spatial => simulate_in::<Spatial>(args, options),
    }
}

/// [`simulate_command`] in space `S`: the sessions (in space, z kept), the
/// raw captures (planar only) and `S`'s `truth.json`.
fn simulate_in<S: Simulated>(args: &SimulateArgs, options: SimOptions) -> Result<()> {
    if args.raw.is_some() && S::DIMENSION == Dims::Spatial {
        bail!("--raw writes the planar study's raw captures; it does not go with --dims 3 yet");
    }
    let simulator = S::Simulator::new(options);
    let plan = only(simulator.plan(), &args.only, S::Simulator::EXAMPLE_NAMES)?;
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
    let truth = serde_json::to_string_pretty(&S::Simulator::truth(&options))? + "\n";
    write_output(&args.out.join("truth.json"), truth.as_bytes())?;
    let kind = match S::DIMENSION {
        Dims::Planar => "",
        Dims::Spatial => "3-D ",
    };
    eprintln!(
        "wrote {} {kind}sessions and truth.json to {}",
        plan.len(),
        args.out.display()
    );
    Ok(())
}

/// The planned recordings `--only` keeps (all without it); an unknown name is an error.
/// The planar study on an arm from its URDF: the placement said, then the
/// sessions and the placed truth.
fn simulate_on_chain(
    args: &SimulateArgs,
    options: SimOptions,
    urdf: &std::path::Path,
    chain: std::sync::Arc<crate::robot::urdf::Chain>,
) -> Result<()> {
    let name = chain.chain_name();
    let simulator = sim::chain::ChainSimulator::new(options, chain)
        .with_context(|| urdf.display().to_string())?;
    let placement = simulator.placement;
    eprintln!(
        "{name}: the motions placed at ({:+.3}, {:+.3}) m in its study frame, at {:.3} of the PR2's size",
        placement.centre_m[0], placement.centre_m[1], placement.scale
    );
    let plan = only(simulator.plan(), &args.only, sim::Simulator::EXAMPLE_NAMES)?;
    write_sessions(args, &plan, |planned| Ok(simulator.recording(planned)))?;
    let truth = serde_json::to_string_pretty(&simulator.truth())? + "\n";
    write_output(&args.out.join("truth.json"), truth.as_bytes())?;
    eprintln!(
        "wrote {} sessions of {name} and truth.json to {}",
        plan.len(),
        args.out.display()
    );
    Ok(())
}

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
