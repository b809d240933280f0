//! `warpbench figure`: paper figures as SVG, PDF and PNG.

use std::collections::BTreeMap;
use std::collections::btree_map::Entry;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use rayon::prelude::*;

use super::progress::Bar;
use super::{StudyArgs, parse_model};
use crate::fit::{self, Model};
use crate::io::atomic::write_atomic;
use crate::progress::Progress as _;
use crate::viz::figures::{
    self, FigureData, FigureData3, FigureName, FigureOptions, FigureSource, Format, export,
};

#[derive(Debug, Args)]
pub struct FigureArgs {
    #[command(flatten)]
    pub study: StudyArgs,
    /// table1, fig1, fig3, fig4, fig5 … fig8, fig9, fig10, fig11, or all
    /// (with --dims 3: table1, fig9, fig10, fig11); the task study's
    /// task-throughput, task-fitts, task-paths; reach (the subject's mapped
    /// paths in the robot's reach, with --urdf for an arm of your own).
    #[arg(long, value_name = "NAME")]
    pub figure: String,
    /// FILE.svg, FILE.pdf or FILE.png; or a folder (DIR/) for the figure in
    /// all three formats (with --figure all: every figure, NAME.svg|pdf|png).
    #[arg(long, value_name = "FILE|DIR/")]
    pub out: PathBuf,
    /// Subject of Table I and Figs. 1, 5–8 (default: 06 as in the paper, else the first).
    #[arg(long, value_name = "ID")]
    pub subject: Option<String>,
    /// Recording (file stem) of Figs. 5–8 (default: the subject's first of motion 3).
    #[arg(long, value_name = "NAME")]
    pub recording: Option<String>,
    /// Figs. 5–8: only this model's panel (default: all four).
    #[arg(long, value_parser = parse_model, value_name = "MODEL",
          help = "traditional | similarity | affine | variable_similarity")]
    pub model: Option<Model>,
    /// Variable-similarity segment length, seconds [default: 0.5; 3 with --dims 3].
    #[arg(long, value_name = "S")]
    pub segment_s: Option<f64>,
    /// Figure width, inches: 3.5 (one IEEE column) or 7.16 (two); default per
    /// figure (Table I two columns, the others one).
    #[arg(long, value_name = "IN")]
    pub width_in: Option<f64>,
    /// PNG resolution, dots per inch.
    #[arg(long, default_value_t = export::DEFAULT_DPI, value_name = "DPI")]
    pub dpi: f64,
    /// The task figures (task-throughput, task-fitts, task-paths): the
    /// validation test whose training gives each mapping of the simulated
    /// task study (as `warpbench task --test`).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=4), value_name = "N")]
    pub test: u8,
    /// 2: the paper's figures; 3: Table I and Figs. 9–11 of a 3-D study, each
    /// warp as horizontal slices and a side view (docs/design.md §2.1).
    #[arg(long, value_enum, default_value_t = fit::Dims::Planar, value_name = "2|3", hide_possible_values = true)]
    pub dims: fit::Dims,
    #[command(flatten)]
    pub bootstrap: super::BootstrapArgs,
    /// The reach figure's robot (`--figure reach`): the built-in PR2, or this arm.
    #[command(flatten)]
    pub robot: super::robot::RobotChoiceArgs,
}

/// One file to write.
struct Output {
    figure: FigureName,
    format: Format,
    path: PathBuf,
}

/// The files `--figure` and `--out` ask for.
fn outputs(figures: &[FigureName], out: &Path, all: bool) -> Result<Vec<Output>> {
    let is_dir = out.is_dir() || out.as_os_str().to_string_lossy().ends_with('/');
    if !is_dir {
        if all {
            bail!(
                "--figure all writes many files: --out must be a folder (e.g. {}/)",
                out.display()
            );
        }
        let format = Format::of_path(out)?;
        return Ok(figures
            .iter()
            .map(|&figure| Output {
                figure,
                format,
                path: out.to_path_buf(),
            })
            .collect());
    }
    Ok(figures
        .iter()
        .flat_map(|&figure| {
            Format::ALL.into_iter().map(move |format| Output {
                figure,
                format,
                path: out.join(format!("{}.{}", figure.name(), format.extension())),
            })
        })
        .collect())
}

/// What `render` made: every output's bytes, or why its figure could not be drawn.
struct Rendered {
    bytes: Vec<Option<Vec<u8>>>,
    /// Figures the study cannot give (with `--figure all`), and why.
    failed: Vec<(FigureName, String)>,
}

/// Draws the figures of `outputs` and encodes every output, in memory. A
/// figure that cannot be drawn is an error — except with `keep_going`
/// (`--figure all`), where it is left out and reported.
fn render(
    draw: impl Fn(FigureName) -> Result<figures::Figure, figures::FigureError>,
    outputs: &[Output],
    dpi: f64,
    keep_going: bool,
) -> Result<Rendered> {
    let mut drawn = BTreeMap::new();
    let mut failed = Vec::new();
    for output in outputs {
        if let Entry::Vacant(entry) = drawn.entry(output.figure) {
            match draw(output.figure) {
                Ok(figure) => {
                    entry.insert(Some(figure.svg));
                }
                Err(error) if keep_going => {
                    failed.push((output.figure, error.to_string()));
                    entry.insert(None);
                }
                Err(error) => return Err(error).context(output.figure.label()),
            }
        }
    }
    let progress = Bar::new("figures", outputs.len() as u64);
    let bytes = outputs
        .par_iter()
        .map(|output| {
            let bytes = drawn
                .get(&output.figure)
                .and_then(Option::as_ref)
                .map(|svg| {
                    figures::encode(svg, output.format, dpi).with_context(|| {
                        format!("{}: {}", output.path.display(), output.figure.label())
                    })
                })
                .transpose();
            progress.advance(1);
            bytes
        })
        // In order, so that an error names the first figure that has one.
        .collect::<Vec<_>>()
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
    progress.finish();
    Ok(Rendered { bytes, failed })
}

/// A task figure: the simulated task study of `warpbench task` (every
/// subject and mapping, the chosen test, the default design and seed), its
/// paths of `--subject` (default the first).
fn render_task(args: &FigureArgs, segment_s: f64, outputs: &[Output]) -> Result<Rendered> {
    use crate::task::{self, TaskSpec, compare};
    if args.dims == fit::Dims::Spatial {
        bail!("the task figures are of the planar task: drop --dims 3");
    }
    let test = crate::eval::Test::from_number(args.test).context("--test")?;
    let run = super::task::simulate(
        &args.study,
        crate::task::study_run::TaskRequest {
            spec: TaskSpec::default(),
            test,
            models: Model::ALL.to_vec(),
            subject: "all",
            seed: task::DEFAULT_SEED,
            segment_s,
            robot: crate::robot::choice::Robot::BuiltinPr2,
            centre_m: None,
        },
    )?;
    let scores = super::task::score_blocks(&run.blocks, false)?;
    let summary = compare::summarise(&scores);
    let anova = compare::compare_all(&scores);
    let subject = match &args.subject {
        Some(id) => id.clone(),
        None => run
            .blocks
            .first()
            .map(|b| b.meta.subject.clone())
            .unwrap_or_default(),
    };
    let subject_blocks: Vec<&task::TaskBlock> = run
        .blocks
        .iter()
        .filter(|b| b.meta.subject == subject)
        .collect();
    if subject_blocks.is_empty() {
        bail!(
            "--subject {subject}: no such subject in the task study (subjects: {})",
            scores.keys().cloned().collect::<Vec<_>>().join(", ")
        );
    }
    let data = figures::task::TaskFigureData {
        scores: &scores,
        summary: &summary,
        anova: &anova,
        spec: &run.options.spec,
        subject_blocks,
        width_in: args.width_in,
    };
    render(|f| figures::task::draw(f, &data), outputs, args.dpi, false)
}

/// The reach figure of `--subject` (default the first): its mapped hand
/// paths per model over the reachable region of `--urdf` (or the built-in
/// PR2), the region on an 80 × 80 grid over the arm's reach bound.
fn render_reach(args: &FigureArgs, segment_s: f64, outputs: &[Output]) -> Result<Rendered> {
    use crate::reach::{self, region};
    use crate::robot::choice::Robot;
    use crate::robot::reach_check::ReachCheck;
    use crate::viz::figures::reach::{ReachFigureData, ReachPanel};
    if args.dims == fit::Dims::Spatial {
        bail!("the reach figure is of the planar study: drop --dims 3");
    }
    let study = super::load_study::<crate::fit::Planar>(&args.study)?.study;
    let s = match &args.subject {
        Some(id) => study
            .subjects
            .iter()
            .position(|s| &s.id == id)
            .with_context(|| {
                format!(
                    "--subject {id}: no such subject (subjects: {})",
                    study.subject_ids()
                )
            })?,
        None => 0,
    };
    let robot = args.robot.robot()?;
    let segment_samples = fit::segment_samples(segment_s)?;
    let stats = crate::eval::StudyStats::<crate::fit::Planar>::of_study(&study, segment_samples)?;
    let mappings = crate::eval::subject_mappings::<crate::fit::Planar>(&study, &stats, false)?;
    let subject = &study.subjects[s];
    let four = mappings[s]
        .clone()
        .with_context(|| format!("subject {}: its mappings cannot be fitted", subject.id))?;
    let one: Vec<Option<fit::PerModel<fit::Mapping>>> = (0..study.subjects.len())
        .map(|i| (i == s).then_some(four))
        .collect();
    let (table, outside) =
        reach::reach_table_and_outside::<crate::fit::Planar>(&study, &one, &robot);
    let half_m = match &robot {
        Robot::BuiltinPr2 => crate::robot::planar::ARM_M,
        Robot::Chain(chain) => chain.reach_bound_m(),
    };
    let (region_m, cell_m) = region::reachable_cells(&robot, half_m, 80);
    let panels = Model::ALL
        .into_iter()
        .map(|model| {
            let mapping = &four[model];
            ReachPanel {
                model,
                paths_m: subject
                    .recordings
                    .iter()
                    .map(|r| {
                        reach::checked_positions(r.prepared.pairs.as_ref().human_m)
                            .into_iter()
                            .map(|h| mapping.apply(h))
                            .collect()
                    })
                    .collect(),
                outside_m: outside
                    .iter()
                    .find(|o| o.subject == s && o.model == model)
                    .map(|o| o.targets_m.clone())
                    .unwrap_or_default(),
                share: table.by_model[model][s]
                    .as_ref()
                    .map_or(f64::NAN, |r| r.share),
            }
        })
        .collect();
    let data = ReachFigureData {
        subject: subject.id.clone(),
        robot: robot.robot_name(),
        region_m,
        cell_m,
        panels,
        width_in: args.width_in,
    };
    render(|_| figures::reach::draw(&data), outputs, args.dpi, false)
}

/// `warpbench figure`: renders everything first, then writes each file
/// atomically and prints its path. With `--figure all`, figures the study
/// cannot give (Fig. 4 and 8 need two subjects) are reported on stderr and
/// the exit status is non-zero, after the others are written.
pub fn figure_command(args: &FigureArgs) -> Result<()> {
    let all = args.figure.eq_ignore_ascii_case("all");
    let figures: Vec<FigureName> = if all && args.dims == fit::Dims::Spatial {
        FigureName::ALL_3D.to_vec()
    } else if all {
        FigureName::ALL.to_vec()
    } else {
        vec![FigureName::parse(&args.figure)?]
    };
    if !export::DPI_RANGE.contains(&args.dpi) {
        return Err(figures::FigureError::Dpi(args.dpi)).context("--dpi");
    }
    if let Some(width_in) = args.width_in
        && !figures::WIDTH_RANGE_IN.contains(&width_in)
    {
        return Err(figures::FigureError::Width(width_in)).context("--width-in");
    }
    let segment_s = args.segment_s.unwrap_or(args.dims.default_segment_s());
    fit::segment_samples(segment_s).context("--segment-s")?;
    if args.robot.urdf.is_some() && figures[0] != FigureName::Reach {
        bail!("--urdf names the robot of --figure reach");
    }
    let outputs = outputs(&figures, &args.out, all)?;
    let rendered = if figures[0] == FigureName::Reach {
        render_reach(args, segment_s, &outputs)?
    } else if FigureName::TASK.contains(&figures[0]) && !all {
        render_task(args, segment_s, &outputs)?
    } else if args.dims == fit::Dims::Spatial {
        if args.bootstrap.ci {
            bail!(
                "--uncertainty draws the node ellipses of 2-D figures; the 3-D figures have none"
            );
        }
        let study = super::load_study::<crate::fit::Spatial>(&args.study)?.study;
        let data = FigureData3::new(&study, args.subject.as_deref(), segment_s, args.width_in)?;
        render(|f| data.draw(f), &outputs, args.dpi, all)?
    } else {
        let study = super::load_study::<crate::fit::Planar>(&args.study)?.study;
        let options = FigureOptions {
            subject: args.subject.clone(),
            recording: args.recording.clone(),
            model: args.model,
            segment_s,
            width_in: args.width_in,
            centred: true,
            uncertainty: args.bootstrap.options()?,
        };
        let data = FigureData::new(&study, options)?;
        render(|f| data.draw(f), &outputs, args.dpi, all)?
    };
    if let Some(dir) = outputs.first().and_then(|o| o.path.parent())
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    }
    for (output, bytes) in outputs.iter().zip(rendered.bytes) {
        if let Some(bytes) = bytes {
            write_atomic(&output.path, &bytes)
                .with_context(|| format!("{}: cannot write", output.path.display()))?;
            println!("{}", output.path.display());
        }
    }
    if !rendered.failed.is_empty() {
        let reasons: Vec<String> = rendered
            .failed
            .iter()
            .map(|(figure, why)| format!("{} ({}): {why}", figure.label(), figure.name()))
            .collect();
        bail!(
            "{} of {} figures could not be drawn from this study (the others were written):\n  {}",
            reasons.len(),
            figures.len(),
            reasons.join("\n  ")
        );
    }
    Ok(())
}
