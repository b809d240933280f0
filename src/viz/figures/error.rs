//! Why a figure could not be drawn, or not written.

use crate::eval::{EvalError, ValidationError};
use crate::fit;

use super::*;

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
    #[error("{} is drawn on its own: `warpbench figure --figure {}` draws it", .0.label(), .0.name())]
    TaskFigure(FigureName),
    #[error("{0}")]
    Task(#[from] crate::task::TaskError),
    /// The bootstrap behind the uncertainty drawings could not run.
    #[error("the uncertainty: {0}")]
    Uncertainty(String),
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
