//! Paper figures (docs/design.md §4): Table I and Figs. 1, 3–11 of Pierce &
//! Kuchenbecker (2012), drawn once as SVG ([`svg`]) and converted to PDF and
//! PNG ([`export`]). Every number comes from the fitting core and `eval` —
//! the same functions the GUI and the Rerun stream call — through
//! [`FigureData`]; the figure files only lay them out.

pub mod axes;
pub mod export;
pub mod svg;

mod fig1;
mod fig3;
mod fig4;
mod panels;
mod subject_warps;
mod table1;
pub mod task;
mod trajectories;
mod warps3;

pub use warps3::{FigureData3, side_warp, slice_warp};

use std::cell::OnceCell;

use crate::eval::{self, EvalError, ValidateOptions, Validation, ValidationError};
use crate::eval::{StudyStats, Test};
use crate::fit::grid::{Grid, GridSpec};
use crate::fit::{self, Mapping, Model, PerModel};
use crate::study::{Recording, Study, Subject};

pub use export::{Format, encode};

/// One column of an IEEE two-column paper, inches.
pub const ONE_COLUMN_IN: f64 = 3.5;
/// Both columns of an IEEE paper, inches.
pub const TWO_COLUMNS_IN: f64 = 7.16;
/// Accepted figure widths, inches.
pub const WIDTH_RANGE_IN: std::ops::RangeInclusive<f64> = 2.0..=10.0;
/// The subject and motion of the paper's Figs. 5–8 (subject 6, motion 3),
/// the default when they exist in the study.
pub const PAPER_SUBJECT: &str = "06";
pub const PAPER_MOTION: &str = "3";

/// The figures, in the paper's order.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum FigureName {
    /// Table I: one subject's four warps of the workspace grid.
    Table1,
    /// Fig. 1: the directional-error field of a subject's variable similarity.
    Fig1,
    /// Fig. 3: the robot's hand paths of the eight motions.
    Fig3,
    /// Fig. 4: mean error per test × model, standard errors, Tukey marks.
    Fig4,
    /// Figs. 5–8: one recording's mapped motion under tests 1–4.
    Fig5,
    Fig6,
    Fig7,
    Fig8,
    /// Figs. 9–11: all subjects' similarity, affine and variable-similarity warps.
    Fig9,
    Fig10,
    Fig11,
    /// Task studies: throughput per mapping, mean ± s.e. over subjects, Tukey marks.
    TaskThroughput,
    /// Task studies: movement time against the index of difficulty per mapping, Fitts' lines.
    TaskFitts,
    /// Task studies: one subject's robot paths per mapping in the hardest condition.
    TaskPaths,
}

impl FigureName {
    /// The figures of a task study ([`task::draw`]), drawn from its blocks.
    pub const TASK: [FigureName; 3] = [
        FigureName::TaskThroughput,
        FigureName::TaskFitts,
        FigureName::TaskPaths,
    ];

    /// The figures a 3-D study gives ([`FigureData3`]).
    pub const ALL_3D: [FigureName; 4] = [
        FigureName::Table1,
        FigureName::Fig9,
        FigureName::Fig10,
        FigureName::Fig11,
    ];

    pub const ALL: [FigureName; 11] = [
        FigureName::Table1,
        FigureName::Fig1,
        FigureName::Fig3,
        FigureName::Fig4,
        FigureName::Fig5,
        FigureName::Fig6,
        FigureName::Fig7,
        FigureName::Fig8,
        FigureName::Fig9,
        FigureName::Fig10,
        FigureName::Fig11,
    ];

    /// The name on the command line and in file names (`table1`, `fig4`, …).
    pub fn name(self) -> &'static str {
        match self {
            FigureName::Table1 => "table1",
            FigureName::Fig1 => "fig1",
            FigureName::Fig3 => "fig3",
            FigureName::Fig4 => "fig4",
            FigureName::Fig5 => "fig5",
            FigureName::Fig6 => "fig6",
            FigureName::Fig7 => "fig7",
            FigureName::Fig8 => "fig8",
            FigureName::Fig9 => "fig9",
            FigureName::Fig10 => "fig10",
            FigureName::Fig11 => "fig11",
            FigureName::TaskThroughput => "task-throughput",
            FigureName::TaskFitts => "task-fitts",
            FigureName::TaskPaths => "task-paths",
        }
    }

    /// The name as the paper prints it.
    pub fn label(self) -> &'static str {
        match self {
            FigureName::Table1 => "Table I",
            FigureName::Fig1 => "Fig. 1",
            FigureName::Fig3 => "Fig. 3",
            FigureName::Fig4 => "Fig. 4",
            FigureName::Fig5 => "Fig. 5",
            FigureName::Fig6 => "Fig. 6",
            FigureName::Fig7 => "Fig. 7",
            FigureName::Fig8 => "Fig. 8",
            FigureName::Fig9 => "Fig. 9",
            FigureName::Fig10 => "Fig. 10",
            FigureName::Fig11 => "Fig. 11",
            FigureName::TaskThroughput => "Task throughput",
            FigureName::TaskFitts => "Task Fitts' law",
            FigureName::TaskPaths => "Task paths",
        }
    }

    /// What the figure shows, in a few words.
    pub fn description(self) -> &'static str {
        match self {
            FigureName::Table1 => "the subject's four warps of the workspace",
            FigureName::Fig1 => "directional errors over the workspace",
            FigureName::Fig3 => "the robot's hand paths of the eight motions",
            FigureName::Fig4 => "mean error per test and model",
            FigureName::Fig5 => "the recording's mapped motion, test 1",
            FigureName::Fig6 => "the recording's mapped motion, test 2",
            FigureName::Fig7 => "the recording's mapped motion, test 3",
            FigureName::Fig8 => "the recording's mapped motion, test 4",
            FigureName::Fig9 => "all subjects' similarity warps",
            FigureName::Fig10 => "all subjects' affine warps",
            FigureName::Fig11 => "all subjects' variable-similarity warps",
            FigureName::TaskThroughput => "throughput per mapping over subjects",
            FigureName::TaskFitts => "movement time against difficulty per mapping",
            FigureName::TaskPaths => "one subject's paths per mapping, hardest condition",
        }
    }

    /// The figure called `name` (any case), or an error listing the valid names.
    pub fn parse(name: &str) -> Result<Self, FigureError> {
        Self::ALL
            .into_iter()
            .chain(Self::TASK)
            .find(|f| f.name().eq_ignore_ascii_case(name))
            .ok_or_else(|| FigureError::UnknownFigure(name.to_owned()))
    }

    /// Fig. 5–8 of `test`.
    pub fn of_test(test: Test) -> Self {
        match test {
            Test::SameRecording => FigureName::Fig5,
            Test::SplitRecording => FigureName::Fig6,
            Test::OtherRecordings => FigureName::Fig7,
            Test::OtherSubjects => FigureName::Fig8,
        }
    }

    /// Width when none is asked for: Table I's row of four spans both
    /// columns, every other figure fits one.
    pub fn default_width_in(self) -> f64 {
        match self {
            FigureName::Table1 => TWO_COLUMNS_IN,
            _ => ONE_COLUMN_IN,
        }
    }
}

/// The valid `--figure` values, comma-separated.
pub fn valid_names() -> String {
    let mut names: Vec<&str> = FigureName::ALL
        .iter()
        .chain(&FigureName::TASK)
        .map(|f| f.name())
        .collect();
    names.push("all");
    names.join(", ")
}

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error("unknown figure '{0}'; valid: {valid}", valid = valid_names())]
    UnknownFigure(String),
    #[error("the study has no subjects")]
    EmptyStudy,
    #[error("{0}: nothing finite to draw")]
    NothingToDraw(&'static str),
    #[error("no subject '{id}' in the study; subjects: {valid}")]
    UnknownSubject { id: String, valid: String },
    #[error("no recording '{name}' in the study (subject {subject}); recordings: {valid}")]
    UnknownRecording {
        name: String,
        subject: String,
        valid: String,
    },
    #[error(
        "figure width {0} in: must be between 2 and 10 inches (one column 3.5, two columns 7.16)"
    )]
    Width(f64),
    #[error("PNG resolution {0} dpi: must be between 10 and 2400")]
    Dpi(f64),
    #[error(transparent)]
    Segment(fit::FitError),
    /// The study's design does not allow the figure's test (the reason).
    #[error("{0}")]
    TestNotAllowed(String),
    #[error(transparent)]
    Fit(#[from] ValidationError),
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error("{0}")]
    Grid(#[from] fit::grid::GridError),
    #[error("'{0}': the output must end in .svg, .pdf or .png")]
    Extension(String),
    #[error("rendering the SVG: {0}")]
    Render(String),
    #[error(
        "{} is drawn of 2-D studies only; of a 3-D study: table1, fig9, fig10, fig11", .0.label()
    )]
    NotIn3d(FigureName),
    #[error("{} is drawn of a task study: `warpbench figure --figure {}` runs one", .0.label(), .0.name())]
    TaskFigure(FigureName),
    #[error("{0}")]
    Task(#[from] crate::task::TaskError),
}

/// What a figure is drawn of.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureOptions {
    /// Table I, Figs. 1 and 5–8 (default: subject 06 as in the paper, else the first).
    pub subject: Option<String>,
    /// Figs. 5–8 (default: the subject's first recording of motion 3, else its first).
    pub recording: Option<String>,
    /// Figs. 5–8: only this model's panel (default: all four).
    pub model: Option<Model>,
    pub segment_s: f64,
    /// Default: [`FigureName::default_width_in`].
    pub width_in: Option<f64>,
    /// Centre before measuring (docs/design.md §2; the paper's metric). Off only
    /// for a GUI export with "centring off", so the figure shows the
    /// numbers the window shows.
    pub centred: bool,
}

impl Default for FigureOptions {
    fn default() -> Self {
        Self {
            subject: None,
            recording: None,
            model: None,
            segment_s: fit::DEFAULT_SEGMENT_S,
            width_in: None,
            centred: true,
        }
    }
}

/// A drawn figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub name: FigureName,
    pub svg: String,
    pub width_in: f64,
    pub height_in: f64,
}

/// The study, the chosen subject and recording, and what the figures share
/// (fitted once, on first use): the sufficient statistics, the subjects' own
/// mappings, the validation.
pub struct FigureData<'a> {
    pub study: &'a Study,
    pub options: FigureOptions,
    pub stats: StudyStats,
    /// Index of the chosen subject and of its chosen recording.
    pub subject: usize,
    pub recording: usize,
    subject_mappings: OnceCell<Vec<eval::SubjectFit<Mapping>>>,
    validation: OnceCell<Validation>,
    grid: OnceCell<Grid>,
}

/// Pitch of the figures' warp grids, metres.
pub const FIGURE_GRID_PITCH_M: f64 = 0.1;

/// The warp grid of the figures: over the region every subject's hand
/// covered (the study's human data, rounded out to the 10 cm pitch), where
/// the fits are supported by data — the GUI's fixed workspace rectangle
/// would let the variable similarity's extrapolated corners set the scale.
pub fn figure_grid(study: &Study) -> Result<Grid, FigureError> {
    let human = study
        .recordings()
        .flat_map(|r| r.prepared.pairs.as_ref().human_m.iter().copied());
    let (x, y) =
        axes::bounds(human).ok_or(FigureError::NothingToDraw("the study's hand positions"))?;
    figure_grid_over(grid_range(x), grid_range(y))
}

/// `range` rounded out to the figures' grid pitch, metres.
pub(crate) fn grid_range(range: axes::Range) -> (f64, f64) {
    (
        (range.min / FIGURE_GRID_PITCH_M).floor() * FIGURE_GRID_PITCH_M,
        (range.max / FIGURE_GRID_PITCH_M).ceil() * FIGURE_GRID_PITCH_M,
    )
}

/// The figures' regular grid over `x × y` (metres, on the pitch), 10 vertices a pitch.
pub(crate) fn figure_grid_over(x: (f64, f64), y: (f64, f64)) -> Result<Grid, FigureError> {
    Ok(Grid::regular(&GridSpec {
        x_min_m: x.0,
        x_max_m: x.1,
        y_min_m: y.0,
        y_max_m: y.1,
        pitch_m: FIGURE_GRID_PITCH_M,
        vertices_per_pitch: 10,
    })?)
}

/// A model's label as a figure prints it: capitalised ("Variable similarity").
pub fn model_title(model: Model) -> String {
    let label = model.label();
    let mut chars = label.chars();
    chars
        .next()
        .map(|first| first.to_uppercase().chain(chars).collect())
        .unwrap_or_default()
}

fn choose_subject<P: fit::Position>(
    study: &Study<P>,
    id: Option<&str>,
) -> Result<usize, FigureError> {
    if study.subjects.is_empty() {
        return Err(FigureError::EmptyStudy);
    }
    let find = |id: &str| study.subjects.iter().position(|s| s.id == id);
    match id {
        Some(id) => find(id).ok_or_else(|| FigureError::UnknownSubject {
            id: id.to_owned(),
            valid: study.subject_ids(),
        }),
        None => Ok(find(PAPER_SUBJECT).unwrap_or(0)),
    }
}

fn choose_recording(subject: &Subject, name: Option<&str>) -> Result<usize, FigureError> {
    match name {
        Some(name) => subject
            .recordings
            .iter()
            .position(|r| r.name == name)
            .ok_or_else(|| FigureError::UnknownRecording {
                name: name.to_owned(),
                subject: subject.id.clone(),
                valid: subject.recording_names(),
            }),
        None => Ok(subject
            .recordings
            .iter()
            .position(|r| r.meta.motion == PAPER_MOTION)
            .unwrap_or(0)),
    }
}

impl<'a> FigureData<'a> {
    /// Checks the options against the study and computes the statistics.
    /// A `--recording` without `--subject` picks that recording's subject.
    pub fn new(study: &'a Study, options: FigureOptions) -> Result<Self, FigureError> {
        if let Some(width_in) = options.width_in
            && !WIDTH_RANGE_IN.contains(&width_in)
        {
            return Err(FigureError::Width(width_in));
        }
        let subject_id = match (&options.subject, &options.recording) {
            (None, Some(name)) => study
                .recordings()
                .find(|r| &r.name == name)
                .map(|r| r.meta.subject.clone()),
            (subject, _) => subject.clone(),
        };
        let subject = choose_subject(study, subject_id.as_deref())?;
        let recording = choose_recording(&study.subjects[subject], options.recording.as_deref())?;
        let segment_samples =
            fit::segment_samples(options.segment_s).map_err(FigureError::Segment)?;
        let stats = StudyStats::new(study, segment_samples)?;
        Ok(Self {
            study,
            options,
            stats,
            subject,
            recording,
            subject_mappings: OnceCell::new(),
            validation: OnceCell::new(),
            grid: OnceCell::new(),
        })
    }

    pub fn chosen_subject(&self) -> &Subject {
        &self.study.subjects[self.subject]
    }

    pub fn chosen_recording(&self) -> &Recording {
        &self.chosen_subject().recordings[self.recording]
    }

    /// The chosen subject's four mappings (Table I, Fig. 1), or why its recordings do not determine them.
    pub fn chosen_subject_mappings(&self) -> Result<&PerModel<Mapping>, FigureError> {
        self.subject_mappings()?[self.subject]
            .as_ref()
            .map_err(|e| FigureError::Fit(e.clone()))
    }

    /// Each subject's four mappings, fitted to all its recordings (Figs. 9–11).
    pub fn subject_mappings(&self) -> Result<&Vec<eval::SubjectFit<Mapping>>, FigureError> {
        if let Some(mappings) = self.subject_mappings.get() {
            return Ok(mappings);
        }
        let mappings = eval::subject_mappings(self.study, &self.stats, false)?;
        Ok(self.subject_mappings.get_or_init(|| mappings))
    }

    /// The validation of `warpbench validate --segment-s` (Fig. 4).
    pub fn validation(&self) -> Result<&Validation, FigureError> {
        if let Some(validation) = self.validation.get() {
            return Ok(validation);
        }
        let options = ValidateOptions {
            segment_s: self.options.segment_s,
            centred: self.options.centred,
            ..ValidateOptions::default()
        };
        let (validation, _) = eval::validate::<crate::fit::Planar>(self.study, None, &options)?;
        Ok(self.validation.get_or_init(|| validation))
    }

    /// The warp grid of Table I and Figs. 9–11 ([`figure_grid`]), made once.
    pub fn grid(&self) -> Result<&Grid, FigureError> {
        if let Some(grid) = self.grid.get() {
            return Ok(grid);
        }
        let grid = figure_grid(self.study)?;
        Ok(self.grid.get_or_init(|| grid))
    }

    /// The width of `figure`: the option, or the figure's default.
    pub fn width_in(&self, figure: FigureName) -> f64 {
        self.options
            .width_in
            .unwrap_or_else(|| figure.default_width_in())
    }
}

/// A study's figures: the planar ones ([`FigureData`]) or those of a 3-D
/// study ([`FigureData3`]). What the faces draw and name a figure with.
pub trait FigureSource {
    /// Draws `figure`.
    fn draw(&self, figure: FigureName) -> Result<Figure, FigureError>;
    /// The file stem of `figure` for the chosen subject/recording, so
    /// exports of different selections do not overwrite each other.
    fn file_stem(&self, figure: FigureName) -> String;
}

impl FigureSource for FigureData<'_> {
    /// Table I, Figs. 1 and 3–11 of the planar study.
    fn draw(&self, figure: FigureName) -> Result<Figure, FigureError> {
        let data = self;
        let width_pt = data.width_in(figure) * svg::PT_PER_IN;
        let drawing = match figure {
            FigureName::Table1 => table1::draw(data, width_pt)?,
            FigureName::Fig1 => fig1::draw(data, width_pt)?,
            FigureName::Fig3 => fig3::draw(data, width_pt)?,
            FigureName::Fig4 => fig4::draw(data, width_pt)?,
            FigureName::Fig5 => trajectories::draw(data, Test::SameRecording, width_pt)?,
            FigureName::Fig6 => trajectories::draw(data, Test::SplitRecording, width_pt)?,
            FigureName::Fig7 => trajectories::draw(data, Test::OtherRecordings, width_pt)?,
            FigureName::Fig8 => trajectories::draw(data, Test::OtherSubjects, width_pt)?,
            FigureName::Fig9 => subject_warps::draw(data, Model::Similarity, width_pt)?,
            FigureName::Fig10 => subject_warps::draw(data, Model::Affine, width_pt)?,
            FigureName::Fig11 => subject_warps::draw(data, Model::VariableSimilarity, width_pt)?,
            FigureName::TaskThroughput | FigureName::TaskFitts | FigureName::TaskPaths => {
                return Err(FigureError::TaskFigure(figure));
            }
        };
        Ok(finish(figure, drawing))
    }

    /// `table1-subject06`, `fig6-<recording>`, `fig4`.
    fn file_stem(&self, figure: FigureName) -> String {
        match figure {
            FigureName::Table1 | FigureName::Fig1 => {
                format!("{}-subject{}", figure.name(), self.chosen_subject().id)
            }
            FigureName::Fig5 | FigureName::Fig6 | FigureName::Fig7 | FigureName::Fig8 => {
                let mut stem = format!("{}-{}", figure.name(), self.chosen_recording().name);
                if let Some(model) = self.options.model {
                    stem.push('-');
                    stem.push_str(model.name());
                }
                stem
            }
            _ => figure.name().to_owned(),
        }
    }
}

impl FigureSource for FigureData3<'_> {
    /// Table I and Figs. 9–11 of a 3-D study, each 3-D warp as its
    /// horizontal slices and a side view (module `warps3`).
    fn draw(&self, figure: FigureName) -> Result<Figure, FigureError> {
        let width_in = self.width_in.unwrap_or(TWO_COLUMNS_IN);
        let drawing = warps3::draw(figure, self, width_in * svg::PT_PER_IN)?;
        Ok(finish(figure, drawing))
    }

    /// Table I as `table1-subject<ID>-3d`, Figs. 9–11 as `fig9-3d` ….
    fn file_stem(&self, figure: FigureName) -> String {
        match figure {
            FigureName::Table1 => format!(
                "{}-subject{}-3d",
                figure.name(),
                self.study.subjects[self.subject].id
            ),
            _ => format!("{}-3d", figure.name()),
        }
    }
}

/// The drawing as a figure file, titled.
pub(crate) fn finish(figure: FigureName, drawing: svg::Svg) -> Figure {
    let (width_in, height_in) = (
        drawing.width_pt() / svg::PT_PER_IN,
        drawing.height_pt() / svg::PT_PER_IN,
    );
    let title = format!("{} — {}", figure.label(), figure.description());
    Figure {
        name: figure,
        svg: drawing.finish(&title),
        width_in,
        height_in,
    }
}

/// Encodes `drawn` and writes it atomically as `folder/stem.ext` (the folder made if missing).
pub fn write_into(
    folder: &std::path::Path,
    stem: &str,
    drawn: &Figure,
    format: Format,
) -> Result<(std::path::PathBuf, usize), ExportError> {
    let bytes = encode(&drawn.svg, format, export::DEFAULT_DPI)?;
    let path = folder.join(format!("{stem}.{}", format.extension()));
    std::fs::create_dir_all(folder).map_err(|source| ExportError::Io {
        path: folder.to_owned(),
        source,
    })?;
    crate::io::atomic::write_atomic(&path, &bytes).map_err(|source| ExportError::Io {
        path: path.clone(),
        source,
    })?;
    Ok((path, bytes.len()))
}

/// Why an export failed: the figure, or the file.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error(transparent)]
    Figure(#[from] FigureError),
    #[error("{}: {source}", path.display())]
    Io {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
}
