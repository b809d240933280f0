//! Axes of the figures: data ranges, "nice" ticks, the map from data (x to
//! the right, y up, metres or millimetres) to the page (points, y down),
//! and frames with their tick labels and axis labels.

use super::svg::{Anchor, PagePoint, Stroke, Svg, TextStyle};
use crate::fit::Point;

/// Tick labels, points.
pub const TICK_PT: f64 = 6.5;
/// Axis labels, legends and panel titles, points.
pub const LABEL_PT: f64 = 7.5;
/// Frame and tick lines, points.
pub const FRAME_WIDTH_PT: f64 = 0.5;
/// Tick length, points (outwards).
pub const TICK_LENGTH_PT: f64 = 2.5;
/// Width of a digit of DejaVu Sans, em (its digits are 1303/2048 em wide).
pub const DIGIT_EM: f64 = 0.64;

/// A closed interval of data values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

impl Range {
    pub fn new(min: f64, max: f64) -> Self {
        Self { min, max }
    }

    /// The smallest range holding every finite value (`None` when there is none).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        values
            .into_iter()
            .filter(|v| v.is_finite())
            .fold(None, |range: Option<Range>, v| {
                Some(match range {
                    None => Range::new(v, v),
                    Some(r) => Range::new(r.min.min(v), r.max.max(v)),
                })
            })
    }

    pub fn span(&self) -> f64 {
        self.max - self.min
    }

    pub fn union(self, other: Range) -> Range {
        Range::new(self.min.min(other.min), self.max.max(other.max))
    }

    /// Widened by `fraction` of its span on each side (a zero span by ±`fraction`).
    pub fn padded(self, fraction: f64) -> Range {
        let pad = if self.span() > 0.0 {
            self.span() * fraction
        } else {
            fraction
        };
        Range::new(self.min - pad, self.max + pad)
    }

    /// The range of the same centre and `span`.
    fn with_span(self, span: f64) -> Range {
        let centre = 0.5 * (self.min + self.max);
        Range::new(centre - 0.5 * span, centre + 0.5 * span)
    }
}

/// The x and y ranges of 2-D points, in one pass (`None` when no point is finite).
pub fn bounds(points: impl IntoIterator<Item = Point>) -> Option<(Range, Range)> {
    points
        .into_iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .fold(None, |acc: Option<(Range, Range)>, p| {
            let here = (Range::new(p.x, p.x), Range::new(p.y, p.y));
            Some(match acc {
                None => here,
                Some((x, y)) => (x.union(here.0), y.union(here.1)),
            })
        })
}

/// A rectangle on the page, points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub x_pt: f64,
    pub y_pt: f64,
    pub w_pt: f64,
    pub h_pt: f64,
}

impl Rect {
    pub fn new(x_pt: f64, y_pt: f64, w_pt: f64, h_pt: f64) -> Self {
        Self {
            x_pt,
            y_pt,
            w_pt,
            h_pt,
        }
    }

    pub fn right(&self) -> f64 {
        self.x_pt + self.w_pt
    }

    pub fn bottom(&self) -> f64 {
        self.y_pt + self.h_pt
    }

    pub fn centre_x(&self) -> f64 {
        self.x_pt + 0.5 * self.w_pt
    }
}

/// Ticks every 1, 2 or 5 × 10ᵏ, at most `max_count` of them inside `range`.
pub fn nice_ticks(range: Range, max_count: usize) -> (Vec<f64>, f64) {
    let span = range.span();
    if span.is_nan() || span <= 0.0 || max_count < 2 {
        return (vec![range.min], 1.0);
    }
    let rough = span / (max_count - 1) as f64;
    let power = 10f64.powf(rough.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * power)
        .find(|&s| ((span / s).floor() as usize) < max_count)
        .unwrap_or(10.0 * power);
    let first = (range.min / step - 1e-9).ceil() as i64;
    let last = (range.max / step + 1e-9).floor() as i64;
    ((first..=last).map(|i| i as f64 * step).collect(), step)
}

/// A tick value with as many decimals as its step needs and a true minus sign.
pub fn tick_label(value: f64, step: f64) -> String {
    let decimals = (-step.log10() - 1e-9).ceil().max(0.0) as usize;
    let decimals = if (step * 10f64.powi(decimals as i32)).fract().abs() > 1e-6 {
        decimals + 1
    } else {
        decimals
    };
    let value = if value.abs() < step * 1e-6 {
        0.0
    } else {
        value
    };
    format!("{value:.decimals$}").replace('-', "\u{2212}")
}

/// Which tick labels and axis labels a frame gets (small multiples label only the outer panels).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AxisLabels {
    pub x_ticks: bool,
    pub y_ticks: bool,
    pub x_label: Option<String>,
    pub y_label: Option<String>,
}

impl AxisLabels {
    /// Tick labels and axis labels on both axes.
    pub fn full(x_label: &str, y_label: &str) -> Self {
        Self {
            x_ticks: true,
            y_ticks: true,
            x_label: Some(x_label.to_owned()),
            y_label: Some(y_label.to_owned()),
        }
    }
}

/// Data (x right, y up) mapped into a page rectangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes {
    pub area: Rect,
    pub x: Range,
    pub y: Range,
}

impl Axes {
    pub fn new(area: Rect, x: Range, y: Range) -> Self {
        Self { area, x, y }
    }

    /// One unit is as long on x as on y: the slack axis's range is widened
    /// about its centre so the data fill `area` in the other direction.
    pub fn equal_aspect(area: Rect, x: Range, y: Range) -> Self {
        let pt_per_unit = (area.w_pt / x.span()).min(area.h_pt / y.span());
        Self {
            area,
            x: x.with_span(area.w_pt / pt_per_unit),
            y: y.with_span(area.h_pt / pt_per_unit),
        }
    }

    /// Points per data unit along x.
    pub fn pt_per_unit_x(&self) -> f64 {
        self.area.w_pt / self.x.span()
    }

    /// Points per data unit along y.
    pub fn pt_per_unit_y(&self) -> f64 {
        self.area.h_pt / self.y.span()
    }

    pub fn page_x(&self, x: f64) -> f64 {
        self.area.x_pt + (x - self.x.min) * self.pt_per_unit_x()
    }

    pub fn page_y(&self, y: f64) -> f64 {
        self.area.bottom() - (y - self.y.min) * self.pt_per_unit_y()
    }

    pub fn page(&self, p: Point) -> PagePoint {
        (self.page_x(p.x), self.page_y(p.y))
    }

    /// The page polyline of data points.
    pub fn polyline(&self, points: impl IntoIterator<Item = Point>) -> Vec<PagePoint> {
        points.into_iter().map(|p| self.page(p)).collect()
    }

    /// The frame, outward ticks on the left and bottom (at most `max_ticks`
    /// each, 0 for none), and the labels `labels` asks for.
    pub fn draw_frame(&self, svg: &mut Svg, labels: &AxisLabels, max_ticks: (usize, usize)) {
        let frame = Stroke::solid([0, 0, 0], FRAME_WIDTH_PT);
        let a = self.area;
        svg.rect((a.x_pt, a.y_pt), (a.w_pt, a.h_pt), None, Some(&frame), &[]);
        let ticks = |range: Range, count: usize| match count {
            0 => (Vec::new(), 1.0),
            _ => nice_ticks(range, count),
        };
        let (x_ticks, x_step) = ticks(self.x, max_ticks.0);
        let mut tick_lines = Vec::new();
        for &x in &x_ticks {
            let px = self.page_x(x);
            tick_lines.push(vec![(px, a.bottom()), (px, a.bottom() + TICK_LENGTH_PT)]);
            // A label that would stick out past the frame's sides would run
            // into the neighbouring panel's: left out.
            let text = tick_label(x, x_step);
            let half_pt = 0.5 * text_width_pt(&text, TICK_PT);
            let inside = px - half_pt >= a.x_pt - 1.5 && px + half_pt <= a.right() + 1.5;
            if labels.x_ticks && inside {
                svg.text(
                    (px, a.bottom() + TICK_LENGTH_PT + TICK_PT + 0.5),
                    &text,
                    TextStyle::new(TICK_PT, Anchor::Middle),
                    &[],
                );
            }
        }
        let (y_ticks, y_step) = ticks(self.y, max_ticks.1);
        let mut widest_label_pt: f64 = 0.0;
        for &y in &y_ticks {
            let py = self.page_y(y);
            tick_lines.push(vec![(a.x_pt - TICK_LENGTH_PT, py), (a.x_pt, py)]);
            if labels.y_ticks {
                let text = tick_label(y, y_step);
                widest_label_pt = widest_label_pt.max(text_width_pt(&text, TICK_PT));
                svg.text(
                    (a.x_pt - TICK_LENGTH_PT - 1.5, py + 0.35 * TICK_PT),
                    &text,
                    TextStyle::new(TICK_PT, Anchor::End),
                    &[],
                );
            }
        }
        svg.polylines(&tick_lines, &frame, &[]);
        if let Some(label) = &labels.x_label {
            svg.text(
                (
                    a.centre_x(),
                    a.bottom() + TICK_LENGTH_PT + TICK_PT + LABEL_PT + 2.0,
                ),
                label,
                TextStyle::new(LABEL_PT, Anchor::Middle),
                &[],
            );
        }
        if let Some(label) = &labels.y_label {
            let x = a.x_pt - TICK_LENGTH_PT - 3.5 - widest_label_pt - 0.3 * LABEL_PT;
            svg.text(
                (x, a.y_pt + 0.5 * a.h_pt),
                label,
                TextStyle::new(LABEL_PT, Anchor::Middle).rotated(90.0),
                &[],
            );
        }
    }
}

/// The approximate width of a text in DejaVu Sans, points (digits exact,
/// letters on average), for laying out labels.
pub fn text_width_pt(text: &str, size_pt: f64) -> f64 {
    text.chars()
        .map(|c| match c {
            '0'..='9' | '\u{2212}' | '+' | '=' => DIGIT_EM,
            '.' | ',' | ':' | ' ' | 'i' | 'l' | 'j' | '(' | ')' | '|' => 0.33,
            'm' | 'w' | 'M' | 'W' => 0.9,
            _ => 0.6,
        })
        .sum::<f64>()
        * size_pt
}

/// A grid of equal panels, left to right then top to bottom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PanelGrid {
    pub origin: PagePoint,
    pub cols: usize,
    pub panel_w_pt: f64,
    pub panel_h_pt: f64,
    /// Space between neighbouring panels, points.
    pub gap_x_pt: f64,
    pub gap_y_pt: f64,
}

impl PanelGrid {
    /// The area of panel `index`.
    pub fn cell(&self, index: usize) -> Rect {
        let (row, col) = (index / self.cols, index % self.cols);
        Rect::new(
            self.origin.0 + col as f64 * (self.panel_w_pt + self.gap_x_pt),
            self.origin.1 + row as f64 * (self.panel_h_pt + self.gap_y_pt),
            self.panel_w_pt,
            self.panel_h_pt,
        )
    }

    /// Whether panel `index` of `count` is in the left column / has no panel below it.
    pub fn is_left(&self, index: usize) -> bool {
        index.is_multiple_of(self.cols)
    }

    pub fn is_bottom(&self, index: usize, count: usize) -> bool {
        index + self.cols >= count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ticks_are_round_and_inside() {
        let (ticks, step) = nice_ticks(Range::new(-0.43, 0.61), 6);
        assert!((step - 0.2).abs() < 1e-12);
        let expected = [-0.4, -0.2, 0.0, 0.2, 0.4, 0.6];
        assert_eq!(ticks.len(), expected.len());
        assert!(
            ticks
                .iter()
                .zip(expected)
                .all(|(a, b)| (a - b).abs() < 1e-12)
        );
        let (ticks, _) = nice_ticks(Range::new(-0.43, 0.61), 3);
        assert_eq!(ticks, vec![0.0, 0.5]);
        let (ticks, step) = nice_ticks(Range::new(0.0, 48.0), 6);
        assert_eq!(step, 10.0);
        assert_eq!(ticks.len(), 5);
    }

    #[test]
    fn tick_labels_use_the_steps_decimals_and_a_minus_sign() {
        assert_eq!(tick_label(-0.2, 0.2), "\u{2212}0.2");
        assert_eq!(tick_label(0.25, 0.25), "0.25");
        assert_eq!(tick_label(20.0, 10.0), "20");
        assert_eq!(tick_label(-1e-17, 0.1), "0.0");
    }

    #[test]
    fn equal_aspect_keeps_one_scale() {
        let axes = Axes::equal_aspect(
            Rect::new(0.0, 0.0, 200.0, 100.0),
            Range::new(0.0, 1.0),
            Range::new(0.0, 1.0),
        );
        assert!((axes.pt_per_unit_x() - axes.pt_per_unit_y()).abs() < 1e-12);
        assert_eq!(axes.page(Point::new(0.5, 0.5)), (100.0, 50.0));
        assert_eq!(axes.page(Point::new(0.5, 1.0)), (100.0, 0.0));
    }
}
