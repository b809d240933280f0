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
pub mod reach;
mod subject_warps;
mod table1;
pub mod task;
mod trajectories;
mod warps3;

mod data;
mod error;
mod name;

pub use data::{
    FIGURE_GRID_PITCH_M, FigureData, FigureOptions, figure_grid, figure_grid_spec, model_title,
};
pub(crate) use data::{choose_subject, figure_grid_over, grid_range};
pub use error::{ExportError, FigureError};
pub use name::{FigureName, valid_names};

pub use warps3::{FigureData3, side_warp, slice_warp};

use crate::eval::Test;
use crate::fit::Model;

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

/// A drawn figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub name: FigureName,
    pub svg: String,
    pub width_in: f64,
    pub height_in: f64,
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
            FigureName::TaskThroughput
            | FigureName::TaskFitts
            | FigureName::TaskPaths
            | FigureName::Reach => {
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
