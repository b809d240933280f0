//! What a planar study's figures are drawn of: the chosen subject and
//! recording, and the statistics, mappings and validation they share
//! (fitted once, on first use).

use std::cell::OnceCell;

use crate::eval::uncertainty::{SubjectUncertainty, every_subject_uncertainty};
use crate::eval::{self, StudyStats, ValidateOptions, Validation};
use crate::fit::bootstrap::BootstrapOptions;
use crate::fit::grid::{Grid, GridSpec, lattice_nodes};
use crate::fit::{self, Mapping, Model, PerModel, Planar};
use crate::study::{Recording, Study, Subject};

use super::*;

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
    /// Table I, Figs. 9–11: each lattice node's 95 % ellipse from this
    /// bootstrap; Fig. 4: 95 % intervals instead of standard errors.
    pub uncertainty: Option<BootstrapOptions>,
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
            uncertainty: None,
        }
    }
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
    /// Per subject, its four models' node spreads (with `uncertainty`).
    spreads: OnceCell<Vec<Option<SubjectUncertainty<Planar>>>>,
}

/// Pitch of the figures' warp grids, metres.
pub const FIGURE_GRID_PITCH_M: f64 = 0.1;

/// The warp grid of the figures: over the region every subject's hand
/// covered (the study's human data, rounded out to the 10 cm pitch), where
/// the fits are supported by data — the GUI's fixed workspace rectangle
/// would let the variable similarity's extrapolated corners set the scale.
pub fn figure_grid(study: &Study) -> Result<Grid, FigureError> {
    Ok(Grid::regular(&figure_grid_spec(study)?)?)
}

/// The [`GridSpec`] of [`figure_grid`].
pub fn figure_grid_spec(study: &Study) -> Result<GridSpec, FigureError> {
    let human = study
        .recordings()
        .flat_map(|r| r.prepared.pairs.as_ref().human_m.iter().copied());
    let (x, y) =
        axes::bounds(human).ok_or(FigureError::NothingToDraw("the study's hand positions"))?;
    Ok(figure_grid_spec_over(grid_range(x), grid_range(y)))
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
    Ok(Grid::regular(&figure_grid_spec_over(x, y))?)
}

fn figure_grid_spec_over(x: (f64, f64), y: (f64, f64)) -> GridSpec {
    GridSpec {
        x_min_m: x.0,
        x_max_m: x.1,
        y_min_m: y.0,
        y_max_m: y.1,
        pitch_m: FIGURE_GRID_PITCH_M,
        vertices_per_pitch: 10,
    }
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

pub(crate) fn choose_subject<P: fit::Position>(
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
            spreads: OnceCell::new(),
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

    /// With `uncertainty`: each subject's four models with the spreads of
    /// the figure grid's nodes (`None` for a subject without mappings);
    /// without it, no spreads at all.
    pub fn node_spreads(
        &self,
    ) -> Result<Option<&Vec<Option<SubjectUncertainty<Planar>>>>, FigureError> {
        let Some(bootstrap) = &self.options.uncertainty else {
            return Ok(None);
        };
        if let Some(spreads) = self.spreads.get() {
            return Ok(Some(spreads));
        }
        let nodes = lattice_nodes(&figure_grid_spec(self.study)?);
        let spreads = every_subject_uncertainty::<Planar>(
            self.study,
            &self.stats.subjects,
            self.stats.segment_samples,
            bootstrap,
            &nodes,
        )
        .map_err(|e| FigureError::Uncertainty(e.to_string()))?;
        Ok(Some(self.spreads.get_or_init(|| spreads)))
    }

    /// The width of `figure`: the option, or the figure's default.
    pub fn width_in(&self, figure: FigureName) -> f64 {
        self.options
            .width_in
            .unwrap_or_else(|| figure.default_width_in())
    }
}
