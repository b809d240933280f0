//! Table I: one subject's four mappings — traditional, similarity, affine,
//! variable similarity — as warps of the workspace grid (the subject's own
//! fits to all its recordings, [`crate::eval::subject_mappings`]),
//! the unwarped grid faint beneath; one scale for the four panels.

use super::panels::{self, MAP_MARGINS};
use super::svg::Svg;
use super::{FigureData, FigureError};
use crate::fit::grid::Grid;

/// Below this width the four panels go 2 × 2 instead of 1 × 4, points.
const ONE_ROW_MIN_PT: f64 = 360.0;

pub fn draw(data: &FigureData<'_>, width_pt: f64) -> Result<Svg, FigureError> {
    let grid = data.grid()?;
    let four = data.chosen_subject_mappings()?;
    let warped: Vec<Grid> = four.values().map(|m| grid.warped(m)).collect();
    let (x, y) =
        panels::warp_bounds(grid, &warped).ok_or(FigureError::NothingToDraw("the warp grids"))?;
    let cols = if width_pt < ONE_ROW_MIN_PT { 2 } else { 4 };
    let (layout, height_pt) = panels::map_grid(width_pt, 4, cols, x, y, &MAP_MARGINS);
    let spreads = data
        .node_spreads()?
        .and_then(|all| all[data.subject].as_ref());
    let mut svg = Svg::new(width_pt, height_pt);
    for (i, mapping) in four.values().enumerate() {
        let model = mapping.model();
        let (axes, labels) = panels::map_panel_axes(&layout, i, 4, x, y);
        svg.group(&panels::panel_attrs(model.name()), |svg| {
            panels::warp_panel(svg, &axes, grid, &warped[i], model);
            if let Some(spreads) = spreads {
                panels::node_ellipses(svg, &axes, &spreads[model].nodes);
            }
            axes.draw_frame(svg, &labels, (5, 5));
            panels::panel_title(svg, &axes.area, &super::model_title(model));
        });
    }
    panels::map_axis_labels(&mut svg, &layout, 4, "m");
    Ok(svg)
}
