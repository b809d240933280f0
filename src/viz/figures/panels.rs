//! What several figures draw alike: small multiples of map panels (one
//! metre as long on x as on y, one scale for all), warp-grid panels,
//! legends, thinned polylines.

use super::axes::{
    Axes, AxisLabels, LABEL_PT, PanelGrid, Range, Rect, TICK_LENGTH_PT, TICK_PT, text_width_pt,
};
use super::svg::{Anchor, PagePoint, Stroke, Svg, TextStyle};
use crate::eval::uncertainty::NodeSpread;
use crate::fit::grid::Grid;
use crate::fit::spread::Ellipse;
use crate::fit::{Model, Point};
use crate::viz::palette;

/// Data lines, points.
pub const DATA_WIDTH_PT: f64 = 0.8;
/// Grid lines of a warp, points.
pub const GRID_WIDTH_PT: f64 = 0.45;
/// Consecutive polyline vertices closer than this on the page are merged, points.
pub const THIN_PT: f64 = 0.35;
/// The robot's path on paper: black, dashed (the paper's Figs. 5–8).
pub const ROBOT_INK: palette::Rgb = [0, 0, 0];
/// The unwarped grid under a warp on paper.
pub const ORIGINAL_GRID_INK: palette::Rgb = [0xC8, 0xC8, 0xC8];
/// The raw human path on paper: light grey.
pub const HUMAN_RAW_INK: palette::Rgb = [0xB4, 0xB4, 0xB4];

/// Margins around small multiples of map panels, points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margins {
    pub left: f64,
    pub right: f64,
    pub top: f64,
    pub bottom: f64,
    /// Between panels (a panel title sits in the vertical gap).
    pub gap_x: f64,
    pub gap_y: f64,
}

/// Left margin for metre tick labels and a y label.
pub const MAP_MARGINS: Margins = Margins {
    left: 31.0,
    right: 4.0,
    top: 11.0,
    bottom: 25.0,
    gap_x: 5.0,
    gap_y: 12.0,
};

/// `count` equal map panels in `cols` columns across `width_pt`, sized so
/// the data ranges fill them at one scale; returns the grid, the shared
/// axes ranges (widened to that scale) and the page height.
pub fn map_grid(
    width_pt: f64,
    count: usize,
    cols: usize,
    x: Range,
    y: Range,
    margins: &Margins,
) -> (PanelGrid, f64) {
    let cols = cols.clamp(1, count.max(1));
    let rows = count.div_ceil(cols).max(1);
    let panel_w_pt =
        (width_pt - margins.left - margins.right - (cols - 1) as f64 * margins.gap_x) / cols as f64;
    let panel_h_pt = (panel_w_pt * y.span() / x.span()).clamp(0.4 * panel_w_pt, 1.6 * panel_w_pt);
    let grid = PanelGrid {
        origin: (margins.left, margins.top),
        cols,
        panel_w_pt,
        panel_h_pt,
        gap_x_pt: margins.gap_x,
        gap_y_pt: margins.gap_y,
    };
    let height_pt =
        margins.top + rows as f64 * panel_h_pt + (rows - 1) as f64 * margins.gap_y + margins.bottom;
    (grid, height_pt)
}

/// The axes of panel `index` of a map grid, with the tick labels it gets
/// (left column and bottom row; [`map_axis_labels`] names the axes once).
pub fn map_panel_axes(
    grid: &PanelGrid,
    index: usize,
    count: usize,
    x: Range,
    y: Range,
) -> (Axes, AxisLabels) {
    let labels = AxisLabels {
        x_ticks: grid.is_bottom(index, count),
        y_ticks: grid.is_left(index),
        x_label: None,
        y_label: None,
    };
    (Axes::equal_aspect(grid.cell(index), x, y), labels)
}

/// "x (unit)" centred below a grid of `count` panels, "y (unit)" beside it.
pub fn map_axis_labels(svg: &mut Svg, grid: &PanelGrid, count: usize, unit: &str) {
    let cols = grid.cols.min(count.max(1));
    let rows = count.div_ceil(grid.cols).max(1);
    let first = grid.cell(0);
    let right = grid.cell(cols - 1).right();
    let bottom = grid.cell((rows - 1) * grid.cols).bottom();
    svg.text(
        (
            0.5 * (first.x_pt + right),
            bottom + TICK_LENGTH_PT + TICK_PT + LABEL_PT + 2.0,
        ),
        &format!("x ({unit})"),
        TextStyle::new(LABEL_PT, Anchor::Middle),
        &[],
    );
    svg.text(
        (LABEL_PT + 0.5, 0.5 * (first.y_pt + bottom)),
        &format!("y ({unit})"),
        TextStyle::new(LABEL_PT, Anchor::Middle).rotated(90.0),
        &[],
    );
}

/// Merges vertices closer than [`THIN_PT`] to the last one kept (the last vertex always stays).
pub fn thin(points: Vec<PagePoint>) -> Vec<PagePoint> {
    let Some(&last) = points.last() else {
        return points;
    };
    let mut kept: Vec<PagePoint> = Vec::with_capacity(points.len() / 4 + 2);
    for p in points {
        match kept.last() {
            Some(&(x, y)) if (p.0 - x).hypot(p.1 - y) < THIN_PT => {}
            _ => kept.push(p),
        }
    }
    if kept.last() != Some(&last) {
        kept.push(last);
    }
    kept
}

/// Panel titles, points.
pub const TITLE_PT: f64 = 7.0;

/// A title centred above a panel.
pub fn panel_title(svg: &mut Svg, area: &Rect, text: &str) {
    svg.text(
        (area.centre_x(), area.y_pt - 3.0),
        text,
        TextStyle::new(TITLE_PT, Anchor::Middle),
        &[],
    );
}

/// A panel: `<g class="panel" data-panel=…>`.
pub fn panel_attrs(id: &str) -> Vec<(&'static str, String)> {
    vec![("class", "panel".to_owned()), ("data-panel", id.to_owned())]
}

/// A series element's attributes.
pub fn series_attrs(name: &str) -> Vec<(&'static str, String)> {
    vec![
        ("class", "series".to_owned()),
        ("data-series", name.to_owned()),
    ]
}

/// The workspace grid (faint) and `warped`, its image under `model`'s mapping, in the model's colour.
pub fn warp_panel(svg: &mut Svg, axes: &Axes, original: &Grid, warped: &Grid, model: Model) {
    let page_lines = |grid: &Grid| -> Vec<Vec<PagePoint>> {
        grid.lines
            .iter()
            .map(|line| thin(axes.polyline(line.iter().copied())))
            .collect()
    };
    svg.polylines(
        &page_lines(original),
        &Stroke::solid(ORIGINAL_GRID_INK, GRID_WIDTH_PT),
        &series_attrs("grid/original"),
    );
    svg.polylines(
        &page_lines(warped),
        &Stroke::solid(palette::model_colour(model), GRID_WIDTH_PT),
        &series_attrs(&format!("grid/{}", model.name())),
    );
}

/// Each lattice node's 95 % ellipse ([`crate::fit::spread::Ellipse`]) about
/// its image under the mapping, at the panel's scale.
pub fn node_ellipses(svg: &mut Svg, axes: &Axes, nodes: &[NodeSpread<Point>]) {
    let lines: Vec<Vec<PagePoint>> = nodes
        .iter()
        .map(|n| {
            let ellipse = Ellipse::from_covariance(&n.covariance_m2);
            ellipse
                .outline([n.image.x, n.image.y], 32)
                .into_iter()
                .map(|[x, y]| axes.page(Point::new(x, y)))
                .collect()
        })
        .collect();
    svg.polylines(
        &lines,
        &Stroke::solid(palette::ELLIPSE_INK, 0.45),
        &series_attrs("ellipses/95"),
    );
}

/// The ranges holding a grid and its images `warped`, padded 3 %.
pub fn warp_bounds(original: &Grid, warped: &[Grid]) -> Option<(Range, Range)> {
    let vertices = std::iter::once(original)
        .chain(warped)
        .flat_map(|grid| grid.lines.iter().flatten().copied());
    let (x, y) = super::axes::bounds(vertices)?;
    Some((x.padded(0.03), y.padded(0.03)))
}

/// How a legend entry is marked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mark {
    Line(Stroke),
    Swatch(palette::Rgb),
    /// Four short lines in the four models' colours.
    Models,
}

const LEGEND_MARK_PT: f64 = 11.0;
const LEGEND_LINE_PT: f64 = TICK_PT + 3.0;

fn legend_entry_width_pt(label: &str) -> f64 {
    LEGEND_MARK_PT + 2.5 + text_width_pt(label, TICK_PT) + 7.0
}

/// The entries of a legend in lines no wider than `max_width_pt`.
fn legend_lines(entries: &[(Mark, String)], max_width_pt: f64) -> Vec<Vec<&(Mark, String)>> {
    let mut lines: Vec<Vec<&(Mark, String)>> = vec![Vec::new()];
    let mut line_w = 0.0;
    for entry in entries {
        let w = legend_entry_width_pt(&entry.1);
        if line_w + w > max_width_pt && lines.last().is_some_and(|l| !l.is_empty()) {
            lines.push(Vec::new());
            line_w = 0.0;
        }
        line_w += w;
        if let Some(line) = lines.last_mut() {
            line.push(entry);
        }
    }
    lines
}

/// The height [`legend`] takes for `entries`, points.
pub fn legend_height_pt(entries: &[(Mark, String)], max_width_pt: f64) -> f64 {
    legend_lines(entries, max_width_pt).len() as f64 * LEGEND_LINE_PT
}

/// A legend centred at `(centre_x, baseline)`; entries that do not fit
/// `max_width_pt` wrap to further lines.
pub fn legend(
    svg: &mut Svg,
    (centre_x, baseline): PagePoint,
    max_width_pt: f64,
    entries: &[(Mark, String)],
) {
    let mark_w = LEGEND_MARK_PT;
    let lines = legend_lines(entries, max_width_pt);
    svg.group(&[("class", "legend".to_owned())], |svg| {
        for (row, line) in lines.iter().enumerate() {
            let total: f64 = line
                .iter()
                .map(|e| legend_entry_width_pt(&e.1))
                .sum::<f64>()
                - 7.0;
            let mut x = centre_x - 0.5 * total;
            let y = baseline + row as f64 * LEGEND_LINE_PT;
            for (mark, label) in line {
                let mid_y = y - 0.33 * TICK_PT;
                match mark {
                    Mark::Line(stroke) => svg.line((x, mid_y), (x + mark_w, mid_y), stroke, &[]),
                    Mark::Models => {
                        for (k, model) in Model::ALL.iter().enumerate() {
                            let x0 = x + k as f64 * mark_w / 4.0;
                            svg.line(
                                (x0, mid_y),
                                (x0 + mark_w / 4.0, mid_y),
                                &Stroke::solid(palette::model_colour(*model), 1.2),
                                &[],
                            );
                        }
                    }
                    Mark::Swatch(rgb) => svg.rect(
                        (x + 2.0, mid_y - 3.0),
                        (mark_w - 4.0, 6.0),
                        Some(*rgb),
                        None,
                        &[],
                    ),
                }
                svg.text(
                    (x + mark_w + 2.5, y),
                    label,
                    TextStyle::new(TICK_PT, Anchor::Start),
                    &[],
                );
                x += legend_entry_width_pt(label);
            }
        }
    });
}

/// The legend entry of a model drawn as a line.
pub fn model_line(model: Model) -> (Mark, String) {
    (
        Mark::Line(Stroke::solid(palette::model_colour(model), 1.2)),
        super::model_title(model),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_the_ends_and_drops_near_duplicates() {
        let points = vec![(0.0, 0.0), (0.1, 0.0), (0.2, 0.0), (1.0, 0.0), (1.05, 0.0)];
        assert_eq!(thin(points), vec![(0.0, 0.0), (1.0, 0.0), (1.05, 0.0)]);
        assert!(thin(Vec::new()).is_empty());
    }

    #[test]
    fn map_grids_keep_one_scale() {
        let (grid, height) = map_grid(
            252.0,
            9,
            3,
            Range::new(0.0, 1.0),
            Range::new(0.0, 0.5),
            &MAP_MARGINS,
        );
        assert!((grid.panel_h_pt - 0.5 * grid.panel_w_pt).abs() < 1e-9);
        let last = grid.cell(8);
        assert!((height - last.bottom() - MAP_MARGINS.bottom).abs() < 1e-9);
        assert!((last.right() - (252.0 - MAP_MARGINS.right)).abs() < 1e-9);
    }
}
