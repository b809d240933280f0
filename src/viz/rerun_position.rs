//! What the Rerun logger needs of a position: the archetypes it is drawn
//! with. Paths, cursors, lattices and warps are logged once over
//! [`RerunPosition`]: `LineStrips2D`/`Points2D` in the plane,
//! `LineStrips3D`/`Points3D` in space.

use rerun::components::Radius;
use rerun::{
    AsComponents, Color, LineStrips2D, LineStrips3D, Points2D, Points3D, SerializedComponentColumn,
};

use super::rerun::LogError;
use crate::fit::{Point, Point3, Position};

/// A position Rerun draws.
pub trait RerunPosition: Position {
    /// Polylines in one colour and width. `draw_order` stacks 2-D paths
    /// (a 3-D view draws by depth and has none).
    fn line_strips(
        strips: impl IntoIterator<Item = Vec<Self>>,
        color: Color,
        radius: Radius,
        draw_order: Option<f32>,
    ) -> impl AsComponents;
    /// The colour and size of a cursor, without its positions (static).
    fn cursor_style(color: Color, radius: Radius) -> impl AsComponents;
    /// A cursor's positions as columns, one row a position.
    fn cursor_columns(points: Vec<Self>) -> Result<Vec<SerializedComponentColumn>, LogError>;
    /// Points in one colour and size.
    fn points(points: Vec<Self>, color: Color, radius: Radius) -> impl AsComponents;
}

fn xy(points: impl IntoIterator<Item = Point>) -> Vec<[f32; 2]> {
    points
        .into_iter()
        .map(|p| [p.x as f32, p.y as f32])
        .collect()
}

fn xyz(points: impl IntoIterator<Item = Point3>) -> Vec<[f32; 3]> {
    points
        .into_iter()
        .map(|p| [p.x as f32, p.y as f32, p.z as f32])
        .collect()
}

impl RerunPosition for Point {
    fn line_strips(
        strips: impl IntoIterator<Item = Vec<Point>>,
        color: Color,
        radius: Radius,
        draw_order: Option<f32>,
    ) -> impl AsComponents {
        let strips = LineStrips2D::new(strips.into_iter().map(xy))
            .with_colors([color])
            .with_radii([radius]);
        match draw_order {
            Some(order) => strips.with_draw_order(order),
            None => strips,
        }
    }
    fn cursor_style(color: Color, radius: Radius) -> impl AsComponents {
        Points2D::update_fields()
            .with_colors([color])
            .with_radii([radius])
    }
    fn cursor_columns(points: Vec<Point>) -> Result<Vec<SerializedComponentColumn>, LogError> {
        Ok(Points2D::update_fields()
            .with_positions(xy(points))
            .columns_of_unit_batches()?
            .collect())
    }
    fn points(points: Vec<Point>, color: Color, radius: Radius) -> impl AsComponents {
        Points2D::new(xy(points))
            .with_colors([color])
            .with_radii([radius])
    }
}

impl RerunPosition for Point3 {
    fn line_strips(
        strips: impl IntoIterator<Item = Vec<Point3>>,
        color: Color,
        radius: Radius,
        _draw_order: Option<f32>,
    ) -> impl AsComponents {
        LineStrips3D::new(strips.into_iter().map(xyz))
            .with_colors([color])
            .with_radii([radius])
    }
    fn cursor_style(color: Color, radius: Radius) -> impl AsComponents {
        Points3D::update_fields()
            .with_colors([color])
            .with_radii([radius])
    }
    fn cursor_columns(points: Vec<Point3>) -> Result<Vec<SerializedComponentColumn>, LogError> {
        Ok(Points3D::update_fields()
            .with_positions(xyz(points))
            .columns_of_unit_batches()?
            .collect())
    }
    fn points(points: Vec<Point3>, color: Color, radius: Radius) -> impl AsComponents {
        Points3D::new(xyz(points))
            .with_colors([color])
            .with_radii([radius])
    }
}
