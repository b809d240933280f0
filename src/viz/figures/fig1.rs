//! Fig. 1: the directional-error field, after Ghez et al.'s figure the
//! paper reprints — from a subject's own variable-similarity fit. At each
//! point `p` of a 5 cm lattice over the region the subject's hand covered
//! (human shoulder frame), a grey line points straight ahead (+y, the
//! direction of a forward robot motion) and an arrow points where the
//! subject's hand goes for it: the robot's direction turned by the inverse
//! of the mapping's local rotation, `R(−θ(p))·ŷ` (paper eq. 4's θ plane).
//! Angles are drawn true to size.

use super::axes::{self, Axes, AxisLabels, Range, Rect};
use super::panels;
use super::svg::{PagePoint, Stroke, Svg};
use super::{FigureData, FigureError};
use crate::fit::{Mapping, Model, Point};
use crate::viz::palette;

/// Lattice pitch, metres.
const PITCH_M: f64 = 0.05;
/// Arrow length, metres.
const ARROW_M: f64 = 0.035;
/// Margin around the data's bounding box, metres.
const MARGIN_M: f64 = 0.04;

/// The lattice points in `x` × `y`, on multiples of [`PITCH_M`].
fn lattice(x: Range, y: Range) -> Vec<Point> {
    let steps = |r: Range| {
        let first = (r.min / PITCH_M).ceil() as i64;
        let last = (r.max / PITCH_M).floor() as i64;
        (first..=last).map(|i| i as f64 * PITCH_M)
    };
    steps(y)
        .flat_map(|py| steps(x).map(move |px| Point::new(px, py)))
        .collect()
}

/// The direction the hand moves for a straight-ahead robot motion where
/// the mapping turns by `theta_rad`: `R(−θ)·ŷ = (sin θ, cos θ)`.
fn hand_direction(theta_rad: f64) -> nalgebra::Vector2<f64> {
    nalgebra::Vector2::new(theta_rad.sin(), theta_rad.cos())
}

/// `+12°` / `−3°`, with a true minus sign.
fn signed_deg(value_deg: f64) -> String {
    format!("{value_deg:+.0}°").replace('-', "\u{2212}")
}

/// An arrowhead at `tip` pointing along the page direction `(ux, uy)`.
fn head(tip: PagePoint, (ux, uy): (f64, f64)) -> Vec<PagePoint> {
    let (length, half) = (3.0, 1.4);
    vec![
        tip,
        (
            tip.0 - ux * length - uy * half,
            tip.1 - uy * length + ux * half,
        ),
        (
            tip.0 - ux * length + uy * half,
            tip.1 - uy * length - ux * half,
        ),
    ]
}

pub fn draw(data: &FigureData<'_>, width_pt: f64) -> Result<Svg, FigureError> {
    let mapping = data.chosen_subject_mappings()?[Model::VariableSimilarity];
    let Mapping::VariableSimilarity(variable) = mapping else {
        return Err(FigureError::Render(
            "the subject's variable similarity is missing".to_owned(),
        ));
    };
    let subject = data.chosen_subject();
    let human = subject
        .recordings
        .iter()
        .flat_map(|r| r.prepared.pairs.as_ref().human_m.iter().copied());
    let (x, y) =
        axes::bounds(human).ok_or(FigureError::NothingToDraw("the subject's hand positions"))?;
    let (x, y) = (
        Range::new(x.min - MARGIN_M, x.max + MARGIN_M),
        Range::new(y.min - MARGIN_M, y.max + MARGIN_M),
    );
    // Lattice points whose arrows stay inside the frame.
    let points = lattice(
        Range::new(x.min + 0.5 * ARROW_M, x.max - 0.5 * ARROW_M),
        Range::new(y.min, y.max - ARROW_M),
    );
    let (left, right, top, bottom) = (31.0, 4.0, 12.0, 25.0);
    let plot_w = width_pt - left - right;
    let plot_h = (plot_w * y.span() / x.span()).clamp(0.5 * plot_w, 1.3 * plot_w);
    let axes = Axes::equal_aspect(Rect::new(left, top, plot_w, plot_h), x, y);
    let mut svg = Svg::new(width_pt, top + plot_h + bottom);
    let colour = palette::model_colour(Model::VariableSimilarity);
    let mut references = Vec::with_capacity(points.len());
    let mut shafts = Vec::with_capacity(points.len());
    let mut heads = Vec::with_capacity(points.len());
    let mut errors_deg = Vec::with_capacity(points.len());
    for &p in &points {
        let theta_rad = variable.local_similarity(p).theta_rad();
        errors_deg.push((-theta_rad).to_degrees());
        let direction = hand_direction(theta_rad);
        let start = axes.page(p);
        references.push(vec![start, axes.page(p + nalgebra::Vector2::y() * ARROW_M)]);
        let tip = axes.page(p + direction * ARROW_M);
        shafts.push(vec![start, tip]);
        let (dx, dy) = (tip.0 - start.0, tip.1 - start.1);
        let length = dx.hypot(dy).max(1e-9);
        heads.push(head(tip, (dx / length, dy / length)));
    }
    let error_deg =
        Range::of(errors_deg).ok_or(FigureError::NothingToDraw("the directional errors"))?;
    let mut attrs = panels::panel_attrs("directional-error");
    attrs.push(("data-subject", subject.id.clone()));
    attrs.push(("data-error-min-deg", format!("{:.2}", error_deg.min)));
    attrs.push(("data-error-max-deg", format!("{:.2}", error_deg.max)));
    svg.group(&attrs, |svg| {
        svg.polylines(
            &references,
            &Stroke::solid(panels::ORIGINAL_GRID_INK, 0.6),
            &panels::series_attrs("straight-ahead"),
        );
        svg.polylines(
            &shafts,
            &Stroke::solid(colour, 0.7),
            &panels::series_attrs("hand-direction"),
        );
        svg.group(&[("class", "arrowheads".to_owned())], |svg| {
            for h in &heads {
                svg.polygon(h, colour, &[]);
            }
        });
        if x.min <= 0.0 && x.max >= 0.0 && y.min <= 0.0 && y.max >= 0.0 {
            let (sx, sy) = axes.page(Point::origin());
            svg.polylines(
                &[
                    vec![(sx - 3.0, sy), (sx + 3.0, sy)],
                    vec![(sx, sy - 3.0), (sx, sy + 3.0)],
                ],
                &Stroke::solid([0, 0, 0], 0.6),
                &panels::series_attrs("shoulder"),
            );
        }
        axes.draw_frame(svg, &AxisLabels::full("x (m)", "y (m)"), (6, 6));
        panels::panel_title(
            svg,
            &axes.area,
            &format!(
                "Subject {}: directional error {} to {} (counter-clockwise +)",
                subject.id,
                signed_deg(error_deg.min),
                signed_deg(error_deg.max)
            ),
        );
    });
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::Similarity;

    /// Mapping the drawn hand direction through a similarity of rotation θ
    /// gives the robot's straight-ahead direction back.
    #[test]
    fn the_hand_direction_maps_to_straight_ahead() {
        for theta_deg in [-25.0f64, -3.0, 0.0, 10.0, 40.0] {
            let similarity = Similarity::new(1.3, theta_deg.to_radians(), [0.2, -0.1], false);
            let d = hand_direction(similarity.theta_rad());
            let moved = similarity.apply(Point::from(d)) - similarity.apply(Point::origin());
            let unit = moved / moved.norm();
            assert!(
                (unit - nalgebra::Vector2::y()).norm() < 1e-12,
                "{theta_deg}"
            );
            // A counter-clockwise mapping means the hand went clockwise of ahead (x > 0).
            assert_eq!(d.x > 0.0, theta_deg > 0.0);
        }
    }
}
