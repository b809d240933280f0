//! The figures of a task study, drawn from its blocks' measures
//! ([`crate::task::score`], [`crate::task::compare`], the numbers
//! `warpbench task` prints):
//! - `task-throughput`: each mapping's throughput, mean ± standard error
//!   over subjects, with the Tukey-Kramer pairs that differ (α = 0.05) as
//!   brackets when the ANOVA does, as Fig. 4 marks them;
//! - `task-fitts`: each condition's movement time (mean over subjects)
//!   against its nominal index of difficulty, per mapping, with the mapping's
//!   least-squares line `MT = a + b·ID`;
//! - `task-paths`: one subject's robot paths through each mapping in the
//!   hardest condition (largest amplitude, smallest width), over the ring's
//!   targets.

use std::collections::BTreeMap;

use super::axes::{self, Axes, AxisLabels, LABEL_PT, Range, Rect, TICK_PT};
use super::panels::{self, Mark};
use super::svg::{Anchor, Stroke, Svg, TextStyle};
use super::{Figure, FigureError, FigureName, ONE_COLUMN_IN, TWO_COLUMNS_IN};
use crate::eval::stats::ALPHA;
use crate::fit::{Model, Point};
use crate::task::compare::{Comparison, MeanSe, Measure};
use crate::task::score::{self, BlockScore};
use crate::task::{TaskBlock, TaskSpec};
use crate::viz::palette;

/// What the task figures are drawn of.
pub struct TaskFigureData<'a> {
    /// `[subject][mapping]` measures.
    pub scores: &'a BTreeMap<String, BTreeMap<Model, BlockScore>>,
    /// Per measure, the mean ± s.e. over subjects per mapping name.
    pub summary: &'a BTreeMap<&'static str, BTreeMap<&'static str, MeanSe>>,
    pub anova: &'a BTreeMap<&'static str, Comparison>,
    pub spec: &'a TaskSpec,
    /// The blocks of the subject whose paths `task-paths` draws, one per mapping.
    pub subject_blocks: Vec<&'a TaskBlock>,
    pub width_in: Option<f64>,
}

/// The mappings the data hold, in the paper's order.
fn models(data: &TaskFigureData<'_>) -> Vec<Model> {
    Model::ALL
        .into_iter()
        .filter(|m| data.scores.values().any(|per| per.contains_key(m)))
        .collect()
}

/// Draws a task figure.
pub fn draw(figure: FigureName, data: &TaskFigureData<'_>) -> Result<Figure, FigureError> {
    let default_in = match figure {
        FigureName::TaskPaths => TWO_COLUMNS_IN,
        _ => ONE_COLUMN_IN,
    };
    let width_pt = data.width_in.unwrap_or(default_in) * super::svg::PT_PER_IN;
    let drawing = match figure {
        FigureName::TaskThroughput => throughput(data, width_pt)?,
        FigureName::TaskFitts => fitts(data, width_pt)?,
        FigureName::TaskPaths => paths(data, width_pt)?,
        other => return Err(FigureError::TaskFigure(other)),
    };
    Ok(super::finish(figure, drawing))
}

fn legend_entries(models: &[Model], swatch: bool) -> Vec<(Mark, String)> {
    models
        .iter()
        .map(|&m| {
            if swatch {
                (
                    Mark::Swatch(palette::model_colour(m)),
                    super::model_title(m),
                )
            } else {
                panels::model_line(m)
            }
        })
        .collect()
}

/// Throughput bars with whiskers and Tukey brackets.
fn throughput(data: &TaskFigureData<'_>, width_pt: f64) -> Result<Svg, FigureError> {
    let models = models(data);
    let bars: Vec<(Model, MeanSe)> = models
        .iter()
        .filter_map(|&m| {
            data.summary
                .get(Measure::Throughput.name())
                .and_then(|per| per.get(m.name()))
                .map(|v| (m, *v))
        })
        .collect();
    let top_value = bars
        .iter()
        .map(|(_, v)| v.mean + if v.se.is_finite() { v.se } else { 0.0 })
        .fold(0.0, f64::max);
    if !(top_value.is_finite() && top_value > 0.0) {
        return Err(FigureError::NothingToDraw("the throughputs"));
    }
    let pairs: Vec<(usize, usize, f64)> = match data.anova.get(Measure::Throughput.name()) {
        Some(Comparison::Ran(a)) if a.anova.p < ALPHA => a
            .anova
            .tukey
            .iter()
            .filter(|t| t.significant)
            .filter_map(|t| {
                let i = bars.iter().position(|(m, _)| *m == t.a)?;
                let j = bars.iter().position(|(m, _)| *m == t.b)?;
                Some((i.min(j), i.max(j), t.p))
            })
            .collect(),
        _ => Vec::new(),
    };
    let entries = legend_entries(&models, true);
    let (left, right, top) = (34.0, 4.0, 6.0);
    let bottom = axes::TICK_LENGTH_PT
        + LABEL_PT
        + 2.0
        + panels::legend_height_pt(&entries, width_pt - 8.0)
        + 3.0;
    let plot_w = width_pt - left - right;
    let plot_h = (0.6 * plot_w).clamp(100.0, 200.0);
    let area = Rect::new(left, top, plot_w, plot_h);
    // Room above the bars for one bracket level each.
    let bracket_pt = 9.0;
    let y_max = top_value * plot_h / (plot_h - bracket_pt * pairs.len() as f64 - 4.0).max(20.0);
    let axes = Axes::new(
        area,
        Range::new(0.0, bars.len() as f64),
        Range::new(0.0, y_max),
    );
    let mut svg = Svg::new(width_pt, top + plot_h + bottom);
    let slot = plot_w / bars.len().max(1) as f64;
    let bar_w = 0.6 * slot;
    let whisker = Stroke::solid([0, 0, 0], 0.6);
    let centre = |i: usize| area.x_pt + (i as f64 + 0.5) * slot;
    for (i, (model, v)) in bars.iter().enumerate() {
        let top_y = axes.page_y(v.mean);
        let mut attrs = panels::series_attrs(&format!("bar/{}", model.name()));
        attrs.extend([
            ("data-model", model.name().to_owned()),
            ("data-mean-bps", format!("{:?}", v.mean)),
            ("data-standard-error-bps", format!("{:?}", v.se)),
        ]);
        svg.rect(
            (centre(i) - 0.5 * bar_w, top_y),
            (bar_w, area.bottom() - top_y),
            Some(palette::model_colour(*model)),
            None,
            &attrs,
        );
        if v.se.is_finite() {
            let (low, high) = (axes.page_y(v.mean - v.se), axes.page_y(v.mean + v.se));
            let cap = 0.2 * bar_w;
            svg.polylines(
                &[
                    vec![(centre(i), low), (centre(i), high)],
                    vec![(centre(i) - cap, high), (centre(i) + cap, high)],
                    vec![(centre(i) - cap, low), (centre(i) + cap, low)],
                ],
                &whisker,
                &[("class", "whisker".to_owned())],
            );
        }
    }
    let mut sorted = pairs;
    sorted.sort_by_key(|&(a, b, _)| (b - a, a));
    for (level, (a, b, p)) in sorted.into_iter().enumerate() {
        let y = axes.page_y(top_value) - 4.0 - bracket_pt * level as f64;
        svg.group(
            &[
                ("class", "tukey".to_owned()),
                ("data-a", bars[a].0.name().to_owned()),
                ("data-b", bars[b].0.name().to_owned()),
                ("data-p", format!("{p:?}")),
            ],
            |svg| {
                svg.polylines(
                    &[vec![
                        (centre(a), y + 2.0),
                        (centre(a), y),
                        (centre(b), y),
                        (centre(b), y + 2.0),
                    ]],
                    &whisker,
                    &[],
                );
                svg.text(
                    (0.5 * (centre(a) + centre(b)), y + 0.2 * TICK_PT - 2.0),
                    super::fig4::stars(p),
                    TextStyle::new(TICK_PT, Anchor::Middle),
                    &[],
                );
            },
        );
    }
    let labels = AxisLabels {
        x_ticks: false,
        y_ticks: true,
        x_label: None,
        y_label: Some("Throughput (bit/s)".to_owned()),
    };
    axes.draw_frame(&mut svg, &labels, (0, 6));
    panels::legend(
        &mut svg,
        (
            0.5 * width_pt,
            area.bottom() + axes::TICK_LENGTH_PT + LABEL_PT,
        ),
        width_pt - 8.0,
        &entries,
    );
    Ok(svg)
}

/// Movement time against nominal ID per mapping, with the fitted lines.
fn fitts(data: &TaskFigureData<'_>, width_pt: f64) -> Result<Svg, FigureError> {
    let models = models(data);
    let conditions = data.spec.conditions();
    let ids: Vec<f64> = conditions.iter().map(|c| c.nominal_id_bits()).collect();
    // Per mapping, each condition's mean over subjects of its mean MT.
    let series: Vec<(Model, Vec<f64>)> = models
        .iter()
        .map(|&m| {
            let rows: Vec<&BlockScore> = data.scores.values().filter_map(|p| p.get(&m)).collect();
            let means = (0..conditions.len())
                .map(|c| {
                    rows.iter()
                        .map(|s| s.conditions[c].movement_time_s)
                        .sum::<f64>()
                        / rows.len() as f64
                })
                .collect();
            (m, means)
        })
        .collect();
    let x = Range::of(ids.iter().copied())
        .ok_or(FigureError::NothingToDraw("the conditions"))?
        .padded(0.08);
    let y = Range::of(series.iter().flat_map(|(_, v)| v.iter().copied()))
        .ok_or(FigureError::NothingToDraw("the movement times"))?;
    let y = Range::new(0.0, y.max * 1.1);
    let entries = legend_entries(&models, false);
    let (left, right, top) = (34.0, 6.0, 6.0);
    // Below the frame: tick labels, the axis label, then the legend.
    let legend_top = axes::TICK_LENGTH_PT + TICK_PT + LABEL_PT + 10.0;
    let bottom = legend_top + panels::legend_height_pt(&entries, width_pt - 8.0) + 3.0;
    let plot_w = width_pt - left - right;
    let plot_h = (0.7 * plot_w).clamp(100.0, 220.0);
    let area = Rect::new(left, top, plot_w, plot_h);
    let axes = Axes::new(area, x, y);
    let mut svg = Svg::new(width_pt, top + plot_h + bottom);
    for (model, means) in &series {
        let colour = palette::model_colour(*model);
        let fit = score::fitts_regression(&ids, means);
        svg.group(
            &[
                ("class", "series".to_owned()),
                ("data-model", model.name().to_owned()),
                ("data-a-s", format!("{:?}", fit.a_s)),
                ("data-b-s-per-bit", format!("{:?}", fit.b_s_per_bit)),
                ("data-r2", format!("{:?}", fit.r2)),
            ],
            |svg| {
                if fit.a_s.is_finite() && fit.b_s_per_bit.is_finite() {
                    let line = |id: f64| Point::new(id, fit.a_s + fit.b_s_per_bit * id);
                    svg.polylines(
                        &[axes.polyline([line(x.min), line(x.max)])],
                        &Stroke::solid(colour, panels::DATA_WIDTH_PT),
                        &[("class", "fitts-line".to_owned())],
                    );
                }
                for (&id, &mt) in ids.iter().zip(means) {
                    svg.circle(axes.page(Point::new(id, mt)), 1.6, colour, &[]);
                }
            },
        );
    }
    axes.draw_frame(
        &mut svg,
        &AxisLabels::full(
            "Index of difficulty log₂(A/W + 1) (bits)",
            "Movement time (s)",
        ),
        (6, 6),
    );
    panels::legend(
        &mut svg,
        (0.5 * width_pt, area.bottom() + legend_top),
        width_pt - 8.0,
        &entries,
    );
    Ok(svg)
}

/// A circle of `radius_m` about `centre` as a closed polyline.
fn circle(centre: Point, radius_m: f64) -> Vec<Point> {
    (0..=48)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 48.0;
            centre + nalgebra::Vector2::new(a.cos(), a.sin()) * radius_m
        })
        .collect()
}

/// One subject's paths per mapping in the hardest condition.
fn paths(data: &TaskFigureData<'_>, width_pt: f64) -> Result<Svg, FigureError> {
    let conditions = data.spec.conditions();
    let (hardest, condition) = conditions
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.nominal_id_bits().total_cmp(&b.1.nominal_id_bits()))
        .ok_or(FigureError::NothingToDraw("the conditions"))?;
    let mut panels_data = Vec::new();
    for block in &data.subject_blocks {
        let model: Model = block
            .meta
            .model
            .parse()
            .map_err(|_| FigureError::NothingToDraw("a block's mapping"))?;
        let trials: Vec<_> = score::trial_paths(block)?
            .into_iter()
            .filter(|(t, _)| t.condition == hardest)
            .collect();
        panels_data.push((model, trials));
    }
    panels_data.sort_by_key(|(m, _)| m.index());
    if panels_data.is_empty() {
        return Err(FigureError::NothingToDraw("the subject's blocks"));
    }
    let points = panels_data.iter().flat_map(|(_, trials)| {
        trials
            .iter()
            .flat_map(|(_, p)| p.iter().map(|s| s.position_m))
    });
    let centre = data
        .subject_blocks
        .first()
        .map(|b| Point::new(b.meta.centre_m[0], b.meta.centre_m[1]))
        .unwrap_or_else(Point::origin);
    let ring = circle(centre, 0.5 * (condition.amplitude_m + condition.width_m));
    let (x, y) = axes::bounds(points.chain(ring.iter().copied()))
        .ok_or(FigureError::NothingToDraw("the paths"))?;
    let (x, y) = (x.padded(0.05), y.padded(0.05));
    let n = panels_data.len();
    let (gap, left, top, title) = (6.0, 30.0, 4.0, panels::TITLE_PT + 3.0);
    let panel_w = (width_pt - left - gap * (n as f64 - 1.0) - 4.0) / n as f64;
    let panel_h = panel_w * y.span() / x.span();
    // Below the frames: tick labels, the axis labels, then the caption.
    let caption_at = axes::TICK_LENGTH_PT + TICK_PT + LABEL_PT + 10.0;
    let bottom = caption_at + 3.0;
    let mut svg = Svg::new(width_pt, top + title + panel_h + bottom);
    let targets = crate::task::ring::ring_targets(centre, condition.amplitude_m, data.spec.targets);
    for (k, (model, trials)) in panels_data.iter().enumerate() {
        let area = Rect::new(
            left + k as f64 * (panel_w + gap),
            top + title,
            panel_w,
            panel_h,
        );
        let axes = Axes::equal_aspect(area, x, y);
        svg.group(&panels::panel_attrs(model.name()), |svg| {
            let target_ink = Stroke::solid(panels::ORIGINAL_GRID_INK, panels::THIN_PT);
            let outlines: Vec<Vec<(f64, f64)>> = targets
                .iter()
                .map(|&t| axes.polyline(circle(t, 0.5 * condition.width_m)))
                .collect();
            svg.polylines(&outlines, &target_ink, &[("class", "targets".to_owned())]);
            let lines: Vec<Vec<(f64, f64)>> = trials
                .iter()
                .map(|(_, path)| panels::thin(axes.polyline(path.iter().map(|s| s.position_m))))
                .collect();
            let mut attrs = panels::series_attrs(&format!("paths/{}", model.name()));
            attrs.push(("data-trials", trials.len().to_string()));
            svg.polylines(
                &lines,
                &Stroke::solid(palette::model_colour(*model), panels::DATA_WIDTH_PT),
                &attrs,
            );
            let labels = AxisLabels {
                x_ticks: true,
                y_ticks: k == 0,
                x_label: Some("x (m)".to_owned()),
                y_label: (k == 0).then(|| "y (m)".to_owned()),
            };
            axes.draw_frame(svg, &labels, (3, 4));
            panels::panel_title(svg, &area, &super::model_title(*model));
        });
    }
    svg.text(
        (0.5 * width_pt, top + title + panel_h + caption_at),
        &format!(
            "A = {} m, W = {} m (ID {:.2} bits), subject {}",
            condition.amplitude_m,
            condition.width_m,
            condition.nominal_id_bits(),
            data.subject_blocks
                .first()
                .map_or("", |b| b.meta.subject.as_str())
        ),
        TextStyle::new(TICK_PT, Anchor::Middle),
        &[("class", "caption".to_owned())],
    );
    Ok(svg)
}
