//! The reach figure: for one subject, a panel per model. Each panel shows
//! the robot's reachable region in the study's plane (grey cells), the
//! subject's hand paths mapped by that model's mapping (10 Hz, one line a
//! recording, the model's colour), and the mapped targets out of reach
//! (black dots). The title gives the share in reach, in per cent. One scale for every
//! panel; robot frame, metres.

use super::axes::{self, Range};
use super::panels::{self, MAP_MARGINS};
use super::svg::{PT_PER_IN, Stroke};
use super::{Figure, FigureError, FigureName, ONE_COLUMN_IN, model_title};
use crate::fit::{Model, Point};
use crate::viz::palette;

/// The reachable region's ink.
const REGION_INK: palette::Rgb = [0xDD, 0xDD, 0xDD];
/// The targets out of reach.
const OUTSIDE_INK: palette::Rgb = [0x20, 0x20, 0x20];

/// One model's panel: the mapped paths, the targets out of reach, the share.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachPanel {
    pub model: Model,
    /// Each recording's mapped hand positions, metres.
    pub paths_m: Vec<Vec<Point>>,
    pub outside_m: Vec<Point>,
    /// The share of the positions in reach, in [0, 1].
    pub share: f64,
}

/// What the reach figure draws.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachFigureData {
    pub subject: String,
    pub robot: String,
    /// The reached cell centres and the cell's side, metres.
    pub region_m: Vec<Point>,
    pub cell_m: f64,
    pub panels: Vec<ReachPanel>,
    pub width_in: Option<f64>,
}

/// The reach figure of `data`.
pub fn draw(data: &ReachFigureData) -> Result<Figure, FigureError> {
    let width_pt = data.width_in.unwrap_or(ONE_COLUMN_IN) * PT_PER_IN;
    let half = data.cell_m / 2.0;
    let everything = data
        .region_m
        .iter()
        .flat_map(|p| {
            [
                p + nalgebra::Vector2::new(-half, -half),
                p + nalgebra::Vector2::new(half, half),
            ]
        })
        .chain(
            data.panels
                .iter()
                .flat_map(|p| p.paths_m.iter().flatten().copied()),
        )
        .chain([Point::origin()]);
    let (x, y) = axes::bounds(everything).ok_or(FigureError::NothingToDraw("the reach"))?;
    let (x, y): (Range, Range) = (x.padded(0.04), y.padded(0.04));
    let count = data.panels.len().max(1);
    let (layout, height_pt) = panels::map_grid(width_pt, count, 2, x, y, &MAP_MARGINS);
    let mut svg = super::svg::Svg::new(width_pt, height_pt);
    for (i, panel) in data.panels.iter().enumerate() {
        let (axes, labels) = panels::map_panel_axes(&layout, i, count, x, y);
        svg.group(&panels::panel_attrs(panel.model.name()), |svg| {
            let side_pt = data.cell_m * axes.pt_per_unit_x();
            svg.group(&panels::series_attrs("reachable"), |svg| {
                for &c in &data.region_m {
                    let (px, py) = axes.page(c);
                    svg.rect(
                        (px - side_pt / 2.0, py - side_pt / 2.0),
                        (side_pt, side_pt),
                        Some(REGION_INK),
                        None,
                        &[],
                    );
                }
            });
            let lines: Vec<_> = panel
                .paths_m
                .iter()
                .map(|p| panels::thin(axes.polyline(p.iter().copied())))
                .collect();
            svg.polylines(
                &lines,
                &Stroke::solid(palette::model_colour(panel.model), panels::DATA_WIDTH_PT),
                &panels::series_attrs(&format!("mapped/{}", panel.model.name())),
            );
            let mut outside = panels::series_attrs("outside");
            outside.push(("data-count", panel.outside_m.len().to_string()));
            svg.group(&outside, |svg| {
                for &p in &panel.outside_m {
                    svg.circle(axes.page(p), 0.45, OUTSIDE_INK, &[]);
                }
            });
            svg.circle(axes.page(Point::origin()), 1.3, [0, 0, 0], &[]);
            axes.draw_frame(svg, &labels, (3, 3));
            panels::panel_title(
                svg,
                &axes.area,
                &format!("{}: {:.1} %", model_title(panel.model), panel.share * 100.0),
            );
        });
    }
    panels::map_axis_labels(&mut svg, &layout, count, "m");
    let mut figure = super::finish(FigureName::Reach, svg);
    figure.svg = figure.svg.replacen(
        "<svg ",
        &format!(
            "<svg data-subject=\"{}\" data-robot=\"{}\" ",
            super::svg::escape(&data.subject),
            super::svg::escape(&data.robot)
        ),
        1,
    );
    Ok(figure)
}
