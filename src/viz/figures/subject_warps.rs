//! Figs. 9–11: every subject's similarity, affine or variable-similarity
//! mapping as a warp of the workspace grid, small multiples (3 × 3 for the
//! paper's nine subjects) at one shared scale, so the subjects compare.

use super::panels::{self, MAP_MARGINS};
use super::svg::Svg;
use super::{FigureData, FigureError};
use crate::fit::Model;
use crate::fit::grid::Grid;

pub fn draw(data: &FigureData<'_>, model: Model, width_pt: f64) -> Result<Svg, FigureError> {
    let grid = data.grid()?;
    // The subjects whose recordings determine their mappings.
    let spreads = data.node_spreads()?;
    let (subjects, warped): (Vec<(usize, &crate::study::Subject)>, Vec<Grid>) = data
        .study
        .subjects
        .iter()
        .enumerate()
        .zip(data.subject_mappings()?)
        .filter_map(|(subject, four)| Some((subject, grid.warped(&four.as_ref().ok()?[model]))))
        .unzip();
    let count = warped.len();
    let (x, y) =
        panels::warp_bounds(grid, &warped).ok_or(FigureError::NothingToDraw("the warp grids"))?;
    let cols = (count as f64).sqrt().ceil() as usize;
    let (layout, height_pt) = panels::map_grid(width_pt, count, cols, x, y, &MAP_MARGINS);
    let mut svg = Svg::new(width_pt, height_pt);
    for (i, ((s, subject), warped)) in subjects.iter().zip(&warped).enumerate() {
        let (axes, labels) = panels::map_panel_axes(&layout, i, count, x, y);
        svg.group(&panels::panel_attrs(&subject.id), |svg| {
            panels::warp_panel(svg, &axes, grid, warped, model);
            if let Some(u) = spreads.and_then(|all| all[*s].as_ref()) {
                panels::node_ellipses(svg, &axes, &u[model].nodes);
            }
            axes.draw_frame(svg, &labels, (4, 4));
            panels::panel_title(svg, &axes.area, &format!("Subject {}", subject.id));
        });
    }
    panels::map_axis_labels(&mut svg, &layout, count, "m");
    Ok(svg)
}
