//! Fig. 3: the robot's hand paths of the eight motions (practice, 1–7),
//! one panel each at one scale, robot shoulder frame. A motion recorded in
//! the study is drawn as recorded (its first recording's robot path after
//! pre-processing); one that is not — the practice motion, never recorded
//! — from the motion program (`assets/motions.json`). A dot marks the
//! start, an arrowhead the direction.

use super::axes::{self, Axes, Range};
use super::panels::{self, MAP_MARGINS};
use super::svg::{Stroke, Svg};
use super::{FigureData, FigureError};
use crate::fit::Point;
use crate::robot::motions::{self, Motion};

/// Vertices of a programmed path (one loop).
const PROGRAM_VERTICES: usize = 400;
/// The arrowhead sits this far along the path from the start, metres.
const ARROW_AT_M: f64 = 0.04;

/// A motion's path and where it came from.
struct MotionPath {
    motion: Motion,
    points_m: Vec<Point>,
    recorded: bool,
}

fn paths(data: &FigureData<'_>) -> Vec<MotionPath> {
    motions::motions()
        .into_iter()
        .map(|motion| {
            let recorded = data
                .study
                .recordings()
                .find(|r| r.meta.motion == motion.id)
                .map(|r| r.prepared.pairs.as_ref().robot_m.to_vec());
            match recorded {
                Some(points_m) if points_m.len() >= 2 => MotionPath {
                    motion,
                    points_m,
                    recorded: true,
                },
                _ => {
                    let path = motion.path();
                    let points_m = (0..=PROGRAM_VERTICES)
                        .map(|i| path.point_at(i as f64 / PROGRAM_VERTICES as f64))
                        .collect();
                    MotionPath {
                        motion,
                        points_m,
                        recorded: false,
                    }
                }
            }
        })
        .collect()
}

fn title(motion: &Motion) -> String {
    match motion.id.parse::<u32>() {
        Ok(number) => format!("Motion {number}"),
        Err(_) => "Practice".to_owned(),
    }
}

/// A dot at the start and an arrowhead [`ARROW_AT_M`] along the path.
fn start_marks(svg: &mut Svg, axes: &Axes, points_m: &[Point]) {
    let Some(&start) = points_m.first() else {
        return;
    };
    svg.circle(axes.page(start), 1.3, [0, 0, 0], &[]);
    let Some(i) = points_m
        .iter()
        .position(|p| (p - start).norm() >= ARROW_AT_M)
    else {
        return;
    };
    let tip = axes.page(points_m[i]);
    let back = axes.page(points_m[i.saturating_sub(1)]);
    let (dx, dy) = (tip.0 - back.0, tip.1 - back.1);
    let length = dx.hypot(dy);
    if length <= 0.0 {
        return;
    }
    let (ux, uy) = (dx / length, dy / length);
    let (size, half) = (3.2, 1.6);
    svg.polygon(
        &[
            (tip.0 + ux * size * 0.5, tip.1 + uy * size * 0.5),
            (
                tip.0 - ux * size * 0.5 - uy * half,
                tip.1 - uy * size * 0.5 + ux * half,
            ),
            (
                tip.0 - ux * size * 0.5 + uy * half,
                tip.1 - uy * size * 0.5 - ux * half,
            ),
        ],
        [0, 0, 0],
        &[],
    );
}

pub fn draw(data: &FigureData<'_>, width_pt: f64) -> Result<Svg, FigureError> {
    let paths = paths(data);
    let (x, y) = axes::bounds(paths.iter().flat_map(|p| p.points_m.iter().copied()))
        .ok_or(FigureError::NothingToDraw("the motions' paths"))?;
    // Square panels around the union, padded: every shape at one scale.
    let span = x.span().max(y.span()) * 1.1;
    let centre = |r: Range| 0.5 * (r.min + r.max);
    let x = Range::new(centre(x) - 0.5 * span, centre(x) + 0.5 * span);
    let y = Range::new(centre(y) - 0.5 * span, centre(y) + 0.5 * span);
    let count = paths.len();
    let cols = if width_pt < 300.0 { 4 } else { 8 }.min(count);
    let (layout, height_pt) = panels::map_grid(width_pt, count, cols, x, y, &MAP_MARGINS);
    let mut svg = Svg::new(width_pt, height_pt);
    let stroke = Stroke::solid([0, 0, 0], panels::DATA_WIDTH_PT);
    for (i, path) in paths.iter().enumerate() {
        let (axes, labels) = panels::map_panel_axes(&layout, i, count, x, y);
        let mut attrs = panels::panel_attrs(&path.motion.id);
        attrs.push(("data-name", path.motion.name.clone()));
        svg.group(&attrs, |svg| {
            let mut series = panels::series_attrs(&format!("robot/{}", path.motion.id));
            series.push((
                "data-source",
                if path.recorded {
                    "recorded"
                } else {
                    "programmed"
                }
                .to_owned(),
            ));
            svg.polylines(
                &[panels::thin(axes.polyline(path.points_m.iter().copied()))],
                &stroke,
                &series,
            );
            start_marks(svg, &axes, &path.points_m);
            axes.draw_frame(svg, &labels, (3, 3));
            panels::panel_title(svg, &axes.area, &title(&path.motion));
        });
    }
    panels::map_axis_labels(&mut svg, &layout, count, "m");
    Ok(svg)
}
