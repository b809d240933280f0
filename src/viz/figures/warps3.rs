//! Table I and Figs. 9–11 of a 3-D study (docs/design.md §2.1): each
//! 3-D mapping drawn as its horizontal slices — the workspace grid at three
//! heights, warped and seen from above, one panel per height — plus a side
//! view, the grid of the (y, z) plane through the workspace's middle x,
//! warped and seen from the side. One row per mapping: a subject's four
//! (Table I) or one model of every subject (Figs. 9–11).

use super::axes::{Axes, AxisLabels, LABEL_PT, PanelGrid, Range, TICK_LENGTH_PT, TICK_PT};
use super::panels::{self, MAP_MARGINS};
use super::svg::{Anchor, Svg, TextStyle};
use super::{FigureError, FigureName};
use crate::eval::{self, StudyStats};
use crate::fit::grid::Grid;
use crate::fit::spatial::Mapping3;
use crate::fit::{self, Model, Point, Point3, Spatial};
use crate::study::Study;

/// Slices per mapping.
const SLICES: usize = 3;

/// What the 3-D figures are drawn of: the study's subjects' four 3-D
/// mappings and the grids around its hand positions.
pub struct FigureData3<'a> {
    pub study: &'a Study<Point3>,
    /// The subject of Table I.
    pub subject: usize,
    /// Each subject's four mappings, or why its recordings do not determine them.
    pub mappings: Vec<eval::SubjectFit<Mapping3>>,
    /// The horizontal grid (x, y) and the slice heights, metres.
    pub slice_grid: Grid,
    pub slices_z_m: [f64; SLICES],
    /// The side grid in (y, z) and the x it stands at, metres.
    pub side_grid: Grid,
    pub side_x_m: f64,
    pub width_in: Option<f64>,
}

impl<'a> FigureData3<'a> {
    /// Fits every subject's four mappings with `segment_s` segments and lays
    /// the grids over the study's hand positions.
    pub fn new(
        study: &'a Study<Point3>,
        subject: Option<&str>,
        segment_s: f64,
        width_in: Option<f64>,
    ) -> Result<Self, FigureError> {
        if let Some(w) = width_in
            && !super::WIDTH_RANGE_IN.contains(&w)
        {
            return Err(FigureError::Width(w));
        }
        let subject = super::choose_subject(study, subject)?;
        let n = fit::segment_samples(segment_s).map_err(FigureError::Segment)?;
        let stats = StudyStats::<Spatial>::of_study(study, n)?;
        let mappings = eval::subject_mappings(study, &stats, false)?;
        let human: Vec<Point3> = study
            .recordings()
            .flat_map(|r| r.prepared.pairs.as_ref().human_m.iter().copied())
            .collect();
        let nothing = || FigureError::NothingToDraw("the study's hand positions");
        let (x, y) =
            super::axes::bounds(human.iter().map(|p| Point::new(p.x, p.y))).ok_or_else(nothing)?;
        let z = Range::of(human.iter().map(|p| p.z)).ok_or_else(nothing)?;
        let (x, y, z) = (
            super::grid_range(x),
            super::grid_range(y),
            super::grid_range(z),
        );
        // Evenly inside the data's heights, to the centimetre.
        let slices_z_m = std::array::from_fn(|i| {
            let f = (2 * i + 1) as f64 / (2 * SLICES) as f64;
            ((z.0 + (z.1 - z.0) * f) * 100.0).round() / 100.0
        });
        let side_x_m = ((x.0 + x.1) * 50.0).round() / 100.0;
        Ok(Self {
            study,
            subject,
            mappings,
            slice_grid: super::figure_grid_over(x, y)?,
            slices_z_m,
            side_grid: super::figure_grid_over(y, z)?,
            side_x_m,
            width_in,
        })
    }
}

/// The slice at `z_m` of `mapping`'s warp, seen from above: each grid
/// vertex `(x, y)` goes to the (x, y) of `mapping(x, y, z)`.
pub fn slice_warp(grid: &Grid, mapping: &Mapping3, z_m: f64) -> Grid {
    warp_by(grid, |p| {
        let q = mapping.apply(Point3::new(p.x, p.y, z_m));
        Point::new(q.x, q.y)
    })
}

/// The side view at `x_m`: each vertex `(y, z)` of the side grid goes to the
/// (y, z) of `mapping(x, y, z)`.
pub fn side_warp(grid: &Grid, mapping: &Mapping3, x_m: f64) -> Grid {
    warp_by(grid, |p| {
        let q = mapping.apply(Point3::new(x_m, p.x, p.y));
        Point::new(q.y, q.z)
    })
}

fn warp_by(grid: &Grid, f: impl Fn(Point) -> Point) -> Grid {
    Grid {
        lines: grid
            .lines
            .iter()
            .map(|line| line.iter().map(|&p| f(p)).collect())
            .collect(),
    }
}

/// One row to draw: its label, model and mapping.
struct Row<'m> {
    label: String,
    model: Model,
    mapping: &'m Mapping3,
}

/// Draws Table I (`figure` = `Table1`) or Figs. 9–11 of a 3-D study.
pub fn draw(figure: FigureName, data: &FigureData3<'_>, width_pt: f64) -> Result<Svg, FigureError> {
    let rows: Vec<Row<'_>> = match figure {
        FigureName::Table1 => data.mappings[data.subject]
            .as_ref()
            .map_err(|e| FigureError::Fit(e.clone()))?
            .iter()
            .map(|(model, mapping)| Row {
                label: super::model_title(model),
                model,
                mapping,
            })
            .collect(),
        FigureName::Fig9 | FigureName::Fig10 | FigureName::Fig11 => {
            let model = match figure {
                FigureName::Fig9 => Model::Similarity,
                FigureName::Fig10 => Model::Affine,
                _ => Model::VariableSimilarity,
            };
            data.study
                .subjects
                .iter()
                .zip(&data.mappings)
                .filter_map(|(subject, four)| {
                    Some(Row {
                        label: format!("Subject {}", subject.id),
                        model,
                        mapping: &four.as_ref().ok()?[model],
                    })
                })
                .collect()
        }
        other => return Err(FigureError::NotIn3d(other)),
    };
    let slices: Vec<Vec<Grid>> = rows
        .iter()
        .map(|row| {
            data.slices_z_m
                .iter()
                .map(|&z| slice_warp(&data.slice_grid, row.mapping, z))
                .collect()
        })
        .collect();
    let sides: Vec<Grid> = rows
        .iter()
        .map(|row| side_warp(&data.side_grid, row.mapping, data.side_x_m))
        .collect();
    let nothing = || FigureError::NothingToDraw("the warp grids");
    let (x, y) = panels::warp_bounds(&data.slice_grid, &slices.concat()).ok_or_else(nothing)?;
    let (side_y, side_z) = panels::warp_bounds(&data.side_grid, &sides).ok_or_else(nothing)?;

    let cols = SLICES + 1;
    let count = rows.len() * cols;
    let (layout, height_pt) = panels::map_grid(width_pt, count, cols, x, y, &MAP_MARGINS);
    let mut svg = Svg::new(width_pt, height_pt);
    for (r, row) in rows.iter().enumerate() {
        let from_above = data.slices_z_m.iter().zip(&slices[r]).map(|(z, warped)| {
            (
                (x, y),
                &data.slice_grid,
                warped,
                format!("z = {z:.2} m"),
                format!("{}/z{z:.2}", row.label),
            )
        });
        let from_side = std::iter::once((
            (side_y, side_z),
            &data.side_grid,
            &sides[r],
            format!("side, at x = {:.2} m", data.side_x_m),
            format!("{}/side", row.label),
        ));
        for (c, ((h, v), original, warped, title, id)) in from_above.chain(from_side).enumerate() {
            let index = r * cols + c;
            let labels = AxisLabels {
                x_ticks: layout.is_bottom(index, count),
                y_ticks: layout.is_left(index),
                x_label: None,
                y_label: None,
            };
            let axes = Axes::equal_aspect(layout.cell(index), h, v);
            // The row's name leads its first panel's title.
            let title = if c == 0 {
                format!("{} · {title}", row.label)
            } else {
                title
            };
            svg.group(&panels::panel_attrs(&id), |svg| {
                panels::warp_panel(svg, &axes, original, warped, row.model);
                axes.draw_frame(svg, &labels, (4, 4));
                panels::panel_title(svg, &axes.area, &title);
            });
        }
    }
    axis_labels(&mut svg, &layout, rows.len(), cols);
    Ok(svg)
}

/// The axes' names once: below the grid (x from above, y from the side),
/// beside it (y from above, z from the side).
fn axis_labels(svg: &mut Svg, layout: &PanelGrid, rows: usize, cols: usize) {
    let first = layout.cell(0);
    let right = layout.cell(cols - 1).right();
    let bottom = layout.cell((rows - 1) * cols).bottom();
    let style = TextStyle::new(LABEL_PT, Anchor::Middle);
    svg.text(
        (
            0.5 * (first.x_pt + right),
            bottom + TICK_LENGTH_PT + TICK_PT + LABEL_PT + 2.0,
        ),
        "x (m) in the slices from above; y (m) in the side view",
        style,
        &[],
    );
    svg.text(
        (LABEL_PT + 0.5, 0.5 * (first.y_pt + bottom)),
        "y (m) from above; z (m) from the side",
        style.rotated(90.0),
        &[],
    );
}
