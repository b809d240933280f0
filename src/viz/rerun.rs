//! Rerun logging of a study (docs/design.md §3): the one code path behind
//! `warpbench log`, `warpbench serve` and the GUI's embedded viewer. What
//! goes where is [`super::entities`].
//!
//! Positions are logged in metres as measured. Rerun's 2D views draw +y
//! downwards; a static flip `diag(1, −1)` on `subject` makes the chest's
//! forward direction point up on screen, as in the paper's figures. The
//! logged components keep the measured coordinates (the selection panel
//! shows them); the viewer's "hover position" is in the flipped view space.

use rayon::prelude::*;
use rerun::components::Radius;
use rerun::{Color, RecordingStream, Scalars, SeriesLines, TextDocument, TimeColumn, Transform3D};

use super::rerun_position::RerunPosition;
use super::views::ViewSpace;
use crate::eval::{self, EvalError, EvalSpace, Validation, ValidationError};
use crate::fit::grid::GridError;
use crate::fit::{self, Model, Space};
use crate::progress::Progress;
use crate::study::{Recording, Study};
use crate::viz::entities::{
    APPLICATION_ID, ERROR, ERRORS_PATH, HUMAN_MAPPED, HUMAN_RAW, ORIGINAL_GRID, ROBOT,
    SUBJECTS_PATH, TIMELINE, ViewSelection, recording_path, warp_path,
};
use crate::viz::palette::{self, Rgb};

/// Default rate of the logged paths, cursors and error series, Hz (every 12th
/// pair): keeps the demo study's `.rrd` near 35 MB, since every logged
/// sample of a time series costs a row id and a time besides its value.
pub const DEFAULT_RATE_HZ: f64 = 10.0;

/// What to log.
#[derive(Clone, Debug, PartialEq)]
pub struct LogOptions {
    pub segment_s: f64,
    /// Only this subject's recordings (all subjects' warps are always logged:
    /// the nine-subject grids need them).
    pub subject: Option<String>,
    /// Samples per second of the paths, cursors and error series (≤ 120: every pair).
    pub rate_hz: f64,
    pub allow_reflection: bool,
    /// Each subject's node ellipses from this bootstrap (`log --ci`).
    pub uncertainty: Option<crate::fit::bootstrap::BootstrapOptions>,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            segment_s: fit::DEFAULT_SEGMENT_S,
            subject: None,
            rate_hz: DEFAULT_RATE_HZ,
            allow_reflection: false,
            uncertainty: None,
        }
    }
}

impl LogOptions {
    /// Every `step`-th pair is logged: `round(120 / rate_hz)`, at least 1.
    pub fn step(&self) -> Result<usize, LogError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(LogError::Rate(self.rate_hz));
        }
        Ok(((crate::SAMPLE_RATE_HZ / self.rate_hz).round() as usize).max(1))
    }
}

/// Why a study could not be logged.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("no subject {wanted:?} in the study (subjects: {known})")]
    UnknownSubject { wanted: String, known: String },
    #[error("logging rate {0} Hz: must be a positive number of samples per second")]
    Rate(f64),
    #[error(transparent)]
    Segment(fit::FitError),
    #[error("the study has no subjects")]
    EmptyStudy,
    #[error(transparent)]
    Fit(#[from] ValidationError),
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error("the workspace grid: {0}")]
    Grid(#[from] GridError),
    #[error("rerun: {0}")]
    Stream(#[from] rerun::RecordingStreamError),
    #[error("rerun: {0}")]
    Serialize(#[from] rerun::SerializationError),
    #[error("encoding the .rrd: {0}")]
    Encode(String),
    #[error("the uncertainty: {0}")]
    Uncertainty(String),
    #[error(transparent)]
    Robot(#[from] crate::io::urdf::RobotFileError),
}

/// What [`log_study`] logged.
#[derive(Clone, Debug, PartialEq)]
pub struct LogSummary {
    pub recordings: usize,
    /// Subjects whose recordings do not determine their mappings (no warps,
    /// no mapped paths), one sentence each.
    pub left_out: Vec<String>,
    pub subjects: usize,
    /// The validation shown in `study/errors` (None when the study is too small for it).
    pub validation: Option<Validation>,
    /// The view the blueprint opens on.
    pub selection: ViewSelection,
}

pub(crate) fn colour(rgb: Rgb) -> Color {
    Color::from_rgb(rgb[0], rgb[1], rgb[2])
}

/// Static axis flip so that +y (forward) points up in Rerun's 2D views.
pub fn log_view_flip(rec: &RecordingStream) -> Result<(), LogError> {
    rec.log_static(SUBJECTS_PATH, &Transform3D::from_scale([1.0, -1.0, 1.0]))?;
    Ok(())
}

/// A path: the whole of it static, a cursor moving along it on [`TIMELINE`].
/// `draw_order` puts the robot, the reference, above the mapped paths (in
/// the plane; a 3-D view draws by depth).
fn log_path<P: RerunPosition>(
    rec: &RecordingStream,
    path: &str,
    points: Vec<P>,
    rgb: Rgb,
    draw_order: f32,
    time: TimeColumn,
) -> Result<(), LogError> {
    rec.log_static(
        path,
        &P::line_strips(
            [points.clone()],
            colour(rgb),
            Radius::new_ui_points(0.75),
            Some(draw_order),
        ),
    )?;
    rec.log_static(
        path,
        &P::cursor_style(colour(rgb), Radius::new_ui_points(4.0)),
    )?;
    rec.send_columns(path, [time], P::cursor_columns(points)?)?;
    Ok(())
}

/// Logs one recording: robot, raw human and the human mapped by each of
/// `mappings`, with their cursors, and each mapping's per-pair error series
/// (after centring, docs/design.md §2, unless `centred` is false), in the
/// plane or in space. Every `step`-th pair is logged, in columns (one chunk
/// per entity).
pub fn log_recording<S: EvalSpace<Point: RerunPosition>>(
    rec: &RecordingStream,
    subject: &str,
    recording: &Recording<S::Point>,
    mappings: &[S::Mapping],
    step: usize,
    centred: bool,
) -> Result<(), LogError> {
    let base = recording_path(subject, &recording.name);
    let pairs = recording.prepared.pairs.as_ref();
    let kept: Vec<usize> = (0..pairs.len()).step_by(step.max(1)).collect();
    let times_s: Vec<f64> = kept
        .iter()
        .map(|&i| f64::from(pairs.sample_index[i]) / crate::SAMPLE_RATE_HZ)
        .collect();
    let time = || TimeColumn::new_duration_secs(TIMELINE, times_s.iter().copied());
    let pick = |points: &[S::Point]| kept.iter().map(|&i| points[i]).collect::<Vec<_>>();

    log_path(
        rec,
        &format!("{base}/{ROBOT}"),
        pick(pairs.robot_m),
        palette::ROBOT,
        30.0,
        time(),
    )?;
    log_path(
        rec,
        &format!("{base}/{HUMAN_RAW}"),
        pick(pairs.human_m),
        palette::HUMAN_RAW,
        10.0,
        time(),
    )?;
    for mapping in mappings {
        let model = S::model(mapping);
        let rgb = palette::model_colour(model);
        let mapped = kept
            .iter()
            .map(|&i| S::apply(mapping, pairs.human_m[i]))
            .collect();
        log_path(
            rec,
            &format!("{base}/{HUMAN_MAPPED}/{}", model.name()),
            mapped,
            rgb,
            20.0,
            time(),
        )?;
        let distances_m = S::distances_m(mapping, pairs, centred);
        log_error_series(
            rec,
            &base,
            model,
            time(),
            kept.iter().map(|&i| distances_m[i]),
        )?;
    }
    Ok(())
}

/// One model's per-pair error series under `<base>/error/<model>`, metres.
pub(crate) fn log_error_series(
    rec: &RecordingStream,
    base: &str,
    model: Model,
    time: TimeColumn,
    distances_m: impl IntoIterator<Item = f64>,
) -> Result<(), LogError> {
    let error_path = format!("{base}/{ERROR}/{}", model.name());
    rec.log_static(
        error_path.as_str(),
        &SeriesLines::new()
            .with_colors([colour(palette::model_colour(model))])
            .with_names([format!("{} (m)", model.label())])
            .with_widths([1.5]),
    )?;
    rec.send_columns(
        error_path.as_str(),
        [time],
        Scalars::new(distances_m).columns_of_unit_batches()?,
    )?;
    Ok(())
}

/// Logs the unwarped lattice under a subject's warps, faint (static, so
/// once per study is enough): the workspace grid's lines in the plane, the
/// 3-D lattice's in space.
pub fn log_original_lattice<P: RerunPosition>(
    rec: &RecordingStream,
    subject: &str,
    lines: &[Vec<P>],
) -> Result<(), LogError> {
    let [r, g, b] = palette::GRID;
    rec.log_static(
        format!("{}/{ORIGINAL_GRID}", warp_path(subject)),
        &P::line_strips(
            lines.iter().cloned(),
            Color::from_unmultiplied_rgba(r, g, b, 110),
            Radius::new_ui_points(0.5),
            None,
        ),
    )?;
    Ok(())
}

/// Logs a subject's warps: the lattice `lines` warped by each of `mappings`.
pub fn log_subject_warps<S: Space<Point: RerunPosition>>(
    rec: &RecordingStream,
    subject: &str,
    mappings: &[S::Mapping],
    lines: &[Vec<S::Point>],
) -> Result<(), LogError> {
    let base = warp_path(subject);
    for mapping in mappings {
        let model = S::model(mapping);
        rec.log_static(
            format!("{base}/{}", model.name()),
            &S::Point::line_strips(
                lines.iter().map(|line| S::apply_all(mapping, line)),
                colour(palette::model_colour(model)),
                Radius::new_ui_points(0.75),
                None,
            ),
        )?;
    }
    Ok(())
}

/// `subject/<id>/warp/ellipses/<model>`: the model's node ellipses.
pub fn ellipses_path(subject: &str, model: Model) -> String {
    format!("{}/ellipses/{}", warp_path(subject), model.name())
}

/// The validation table as markdown: Fig. 4's means ± s.e. per test × model,
/// the paper-style sentence of each test, and each subject's errors.
pub fn validation_markdown(validation: &Validation) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let header = |out: &mut String, first: &str| {
        let _ = write!(out, "| {first} |");
        for model in Model::ALL {
            let _ = write!(out, " {} |", model.label());
        }
        let _ = writeln!(out);
        let _ = writeln!(out, "|---|---:|---:|---:|---:|");
    };
    let subjects = validation.subject_count();
    let _ = writeln!(
        out,
        "# Validation errors\n\nMedian error after centring, mm: mean ± s.e. over the n subjects \
         each test ran on, of {subjects} (segment {} s).\n",
        validation.segment_s
    );
    header(&mut out, "test");
    for report in &validation.tests {
        let _ = write!(
            out,
            "| Test {} (n = {}) |",
            report.test.number(),
            report.subject_count()
        );
        for s in report.model_summary().values() {
            let _ = write!(
                out,
                " {:.2} ± {:.2} |",
                s.mean_m * 1e3,
                s.standard_error_m * 1e3
            );
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(out);
    for report in &validation.tests {
        let _ = writeln!(out, "- {}", eval::test_sentence(report));
    }
    for skipped in &validation.skipped {
        let _ = writeln!(out, "- {}", skipped.sentence());
    }
    for report in &validation.tests {
        let test = report.test;
        let _ = writeln!(out, "\n## Test {}: {}\n", test.number(), test.description());
        header(&mut out, "subject");
        for (subject, per_model) in &report.mean_error_m {
            let _ = write!(out, "| {subject} |");
            for value in per_model.values() {
                let _ = write!(out, " {:.2} |", value * 1e3);
            }
            let _ = writeln!(out);
        }
    }
    out
}

/// Logs the table of a validation's outcome (a study too small to validate
/// says why) and returns the validation; other failures are errors.
pub(crate) fn log_validation(
    rec: &RecordingStream,
    outcome: Result<(Validation, eval::Timings), EvalError>,
) -> Result<Option<Validation>, LogError> {
    match outcome {
        Ok((validation, _)) => {
            log_errors_table(rec, Ok(&validation))?;
            Ok(Some(validation))
        }
        Err(EvalError::NothingToValidate(why)) => {
            log_errors_table(rec, Err(&why))?;
            Ok(None)
        }
        Err(other) => Err(other.into()),
    }
}

/// Logs the validation table (or, for a study too small to validate, why not).
pub fn log_errors_table(
    rec: &RecordingStream,
    validation: Result<&Validation, &str>,
) -> Result<(), LogError> {
    let text = match validation {
        Ok(validation) => validation_markdown(validation),
        Err(why) => format!("# Validation errors\n\nNot computed: {why}.\n"),
    };
    rec.log_static(ERRORS_PATH, &TextDocument::from_markdown(text))?;
    Ok(())
}

/// Logs a whole study to `rec`: every subject's warps, the recordings (all,
/// or one subject's) with each subject's own four mappings, and the
/// validation table; `progress` counts recordings. The blueprint is the
/// caller's (see [`super::blueprint`]), opened on the returned selection.
pub fn log_study<S: ViewSpace>(
    rec: &RecordingStream,
    study: &Study<S::Point>,
    options: &LogOptions,
    progress: &dyn Progress,
) -> Result<LogSummary, LogError> {
    super::views::log_study_in::<S>(rec, study, options, progress)
}

/// Runs `log` on every recording of the `selected` subjects, in parallel,
/// `progress` counting them; returns how many.
pub(crate) fn log_each_recording<P: Send + Sync>(
    study: &Study<P>,
    selected: &[usize],
    progress: &dyn Progress,
    log: impl Fn(usize, &Recording<P>) -> Result<(), LogError> + Sync,
) -> Result<usize, LogError> {
    let units: Vec<(usize, &Recording<P>)> = selected
        .iter()
        .flat_map(|&s| study.subjects[s].recordings.iter().map(move |r| (s, r)))
        .collect();
    progress.start("logging", units.len() as u64);
    units.par_iter().try_for_each(|&(s, recording)| {
        log(s, recording)?;
        progress.advance(1);
        Ok::<_, LogError>(())
    })?;
    progress.finish();
    Ok(units.len())
}

/// Indices of the subjects whose recordings are logged.
pub(crate) fn selected_subjects<P: fit::Position>(
    study: &Study<P>,
    options: &LogOptions,
) -> Result<Vec<usize>, LogError> {
    match &options.subject {
        None => Ok((0..study.subjects.len()).collect()),
        Some(wanted) => {
            let s = study
                .subjects
                .iter()
                .position(|s| &s.id == wanted)
                .ok_or_else(|| LogError::UnknownSubject {
                    wanted: wanted.clone(),
                    known: study.subject_ids(),
                })?;
            Ok(vec![s])
        }
    }
}

/// The view a logged study opens on: the first logged subject's first
/// recording, the variable similarity for the nine-subject grids.
pub fn default_selection<P: fit::Position>(
    study: &Study<P>,
    options: &LogOptions,
) -> Result<ViewSelection, LogError> {
    let first = selected_subjects(study, options)?
        .first()
        .map(|&s| &study.subjects[s])
        .ok_or(LogError::EmptyStudy)?;
    Ok(ViewSelection::opening(study, first))
}

/// The whole `.rrd` of a study, in memory: its blueprint first (so the
/// viewer opens on the layout while the data streams in), then the stream of
/// [`log_study`], encoded as Rerun writes files (what `warpbench log` and the
/// GUI's "Save session as .rrd" write, atomically, to disk).
pub fn study_rrd<S: ViewSpace>(
    study: &Study<S::Point>,
    options: &LogOptions,
    progress: &dyn Progress,
) -> Result<(Vec<u8>, LogSummary), LogError> {
    study_rrd_with::<S>(study, options, progress, None, |_| Ok(()))
}

/// [`study_rrd`] with `extra` as the layout's last tab, then `more` logged
/// into the same recording.
pub fn study_rrd_with<S: ViewSpace>(
    study: &Study<S::Point>,
    options: &LogOptions,
    progress: &dyn Progress,
    extra: Option<super::blueprint::ExtraTab>,
    more: impl FnOnce(&RecordingStream) -> Result<(), LogError>,
) -> Result<(Vec<u8>, LogSummary), LogError> {
    let selection = default_selection(study, options)?;
    let layout = match extra {
        None => S::blueprint(&selection),
        Some(extra) => super::blueprint::blueprint_with(&selection, S::DIMENSION, Some(extra)),
    };
    rrd_bytes(layout, |rec| {
        let summary = log_study::<S>(rec, study, options, progress)?;
        more(rec)?;
        Ok(summary)
    })
}

/// An in-memory `.rrd`: `layout` first, then what `log` writes.
pub(crate) fn rrd_bytes(
    layout: super::blueprint::Layout,
    log: impl FnOnce(&RecordingStream) -> Result<LogSummary, LogError>,
) -> Result<(Vec<u8>, LogSummary), LogError> {
    let (rec, storage) = rerun::RecordingStreamBuilder::new(APPLICATION_ID).memory()?;
    layout.send(&rec, rerun::blueprint::BlueprintActivation::default())?;
    let summary = log(&rec)?;
    let bytes = storage
        .drain_as_bytes()
        .map_err(|e| LogError::Encode(e.to_string()))?;
    Ok((bytes, summary))
}
