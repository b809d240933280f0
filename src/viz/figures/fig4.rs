//! Fig. 4: the mean error of each model in each test, over subjects, with
//! standard-error whiskers ([`crate::eval::TestReport::model_summary`], the
//! numbers of `warpbench validate`), and the Tukey-Kramer comparisons that
//! differ at α = 0.05 as brackets over the bars (`*` p < 0.05, `**` < 0.01,
//! `***` < 0.001), drawn only where the test's ANOVA is significant; "n.s."
//! marks a test whose ANOVA is not, "n = 1" a test with too few subjects
//! for one. Only the tests the study's design allows are drawn.

use super::axes::{self, Axes, AxisLabels, LABEL_PT, Range, Rect, TICK_PT};
use super::panels::{self, Mark};
use super::svg::{Anchor, Stroke, Svg, TextStyle};
use super::{FigureData, FigureError};
use crate::eval::{ModelSummary, TestReport, stats::ALPHA};
use crate::fit::Model;
use crate::viz::palette;

/// Space between the bars and a bracket, between stacked brackets, points.
const BRACKET_GAP_PT: f64 = 2.5;
/// A bracket's legs, points.
const BRACKET_LEG_PT: f64 = 2.0;
/// Height a bracket's stars take above its line, points.
const STARS_PT: f64 = 5.0;

/// The stars of a p value.
pub fn stars(p: f64) -> &'static str {
    if p < 0.001 {
        "***"
    } else if p < 0.01 {
        "**"
    } else {
        "*"
    }
}

/// Whether the test's ANOVA finds the models' errors different at α.
fn anova_significant(report: &TestReport) -> bool {
    report.anova.as_ref().is_some_and(|a| a.p < ALPHA)
}

/// The mark over a test whose bars carry no brackets: "n.s.", or "n = 1" without an ANOVA.
fn plain_mark(report: &TestReport) -> Option<String> {
    match &report.anova {
        Some(a) if a.p < ALPHA => None,
        Some(_) => Some("n.s.".to_owned()),
        None => Some(format!("n = {}", report.subject_count())),
    }
}

/// A bracket between bars `from` and `to` (model indices) at `level_pt` above the baseline.
struct Bracket {
    from: usize,
    to: usize,
    p: f64,
    level_pt: f64,
}

/// The significant pairs of a test, stacked: shortest spans first, each
/// above whatever already stands under its span (bars or brackets).
fn stack_brackets(report: &TestReport, bar_tops_pt: &[f64; 4]) -> Vec<Bracket> {
    let Some(anova) = report.anova.as_ref().filter(|_| anova_significant(report)) else {
        return Vec::new();
    };
    let mut pairs: Vec<(usize, usize, f64)> = anova
        .tukey
        .iter()
        .filter(|pair| pair.significant)
        .map(|pair| {
            let (a, b) = (pair.a.index(), pair.b.index());
            (a.min(b), a.max(b), pair.p)
        })
        .collect();
    pairs.sort_by_key(|a| (a.1 - a.0, a.0));
    let mut skyline = *bar_tops_pt;
    pairs
        .into_iter()
        .map(|(from, to, p)| {
            let level_pt = skyline[from..=to]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max)
                + BRACKET_GAP_PT
                + BRACKET_LEG_PT;
            for top in &mut skyline[from..=to] {
                *top = level_pt + STARS_PT;
            }
            Bracket {
                from,
                to,
                p,
                level_pt,
            }
        })
        .collect()
}

/// The highest point (bars, whiskers, brackets, "n.s.") of a test above the baseline, points.
fn top_pt(report: &TestReport, bar_tops_pt: &[f64; 4]) -> f64 {
    let bars = bar_tops_pt.iter().copied().fold(0.0, f64::max);
    let brackets = stack_brackets(report, bar_tops_pt)
        .iter()
        .map(|b| b.level_pt + STARS_PT)
        .fold(0.0, f64::max);
    let ns = if anova_significant(report) {
        0.0
    } else {
        bars + BRACKET_GAP_PT + TICK_PT
    };
    bars.max(brackets).max(ns)
}

fn bar_tops_pt(summary: &[ModelSummary; 4], pt_per_mm: f64) -> [f64; 4] {
    summary.map(|s| (s.mean_m + s.standard_error_m) * 1000.0 * pt_per_mm)
}

pub fn draw(data: &FigureData<'_>, width_pt: f64) -> Result<Svg, FigureError> {
    let validation = data.validation()?;
    let reports: Vec<&TestReport> = validation.tests.iter().collect();
    // The whiskers: ± s.e., or with the uncertainty on the 95 % t-interval
    // over subjects (t(0.975, n − 1)·s.e.).
    let with_intervals = data.options.uncertainty.is_some();
    let summaries: Vec<[ModelSummary; 4]> = reports
        .iter()
        .map(|r| {
            let factor = if with_intervals {
                crate::eval::stats::t_quantile(0.975, r.subject_count() as f64 - 1.0)
            } else {
                1.0
            };
            r.model_summary().0.map(|s| ModelSummary {
                mean_m: s.mean_m,
                standard_error_m: s.standard_error_m * factor,
            })
        })
        .collect();
    let whisker_key = if with_intervals {
        "data-ci95-half-width-m"
    } else {
        "data-standard-error-m"
    };
    let entries: Vec<(Mark, String)> = Model::ALL
        .iter()
        .map(|&m| {
            (
                Mark::Swatch(palette::model_colour(m)),
                super::model_title(m),
            )
        })
        .collect();
    let (left, right, top) = (34.0, 4.0, 6.0);
    let bottom = axes::TICK_LENGTH_PT
        + LABEL_PT
        + 5.0
        + panels::legend_height_pt(&entries, width_pt - 8.0)
        + 3.0;
    let plot_w = width_pt - left - right;
    let plot_h = (0.5 * plot_w).clamp(110.0, 220.0);
    let area = Rect::new(left, top, plot_w, plot_h);
    let highest_mm = summaries
        .iter()
        .flatten()
        .map(|s| (s.mean_m + s.standard_error_m) * 1000.0)
        .fold(0.0, f64::max);
    if highest_mm.is_nan() || highest_mm <= 0.0 {
        return Err(FigureError::NothingToDraw("the mean errors"));
    }
    // The largest scale at which every bar, whisker and bracket fits.
    let mut pt_per_mm = 0.92 * plot_h / highest_mm;
    for _ in 0..100 {
        let fits = reports
            .iter()
            .zip(&summaries)
            .all(|(r, s)| top_pt(r, &bar_tops_pt(s, pt_per_mm)) <= plot_h);
        if fits {
            break;
        }
        pt_per_mm *= 0.95;
    }
    let axes = Axes::new(
        area,
        Range::new(0.0, reports.len() as f64),
        Range::new(0.0, plot_h / pt_per_mm),
    );
    let mut svg = Svg::new(width_pt, top + plot_h + bottom);
    let group_w = plot_w / reports.len().max(1) as f64;
    let bar_w = 0.8 * group_w / 4.0;
    let whisker = Stroke::solid([0, 0, 0], 0.6);
    for (t, (report, summary)) in reports.iter().zip(&summaries).enumerate() {
        let bar_x = |m: usize| area.x_pt + (t as f64 + 0.1) * group_w + m as f64 * bar_w;
        svg.group(
            &panels::panel_attrs(&format!("test{}", report.test.number())),
            |svg| {
                for (m, (model, s)) in Model::ALL.iter().zip(summary).enumerate() {
                    let (mean_mm, se_mm) = (s.mean_m * 1000.0, s.standard_error_m * 1000.0);
                    let top_y = axes.page_y(mean_mm);
                    let mut attrs = panels::series_attrs(&format!(
                        "bar/test{}/{}",
                        report.test.number(),
                        model.name()
                    ));
                    attrs.extend([
                        ("data-test", report.test.number().to_string()),
                        ("data-model", model.name().to_owned()),
                        ("data-mean-m", format!("{:?}", s.mean_m)),
                        (whisker_key, format!("{:?}", s.standard_error_m)),
                    ]);
                    svg.rect(
                        (bar_x(m), top_y),
                        (bar_w, area.bottom() - top_y),
                        Some(palette::model_colour(*model)),
                        None,
                        &attrs,
                    );
                    let cx = bar_x(m) + 0.5 * bar_w;
                    let (low, high) = (axes.page_y(mean_mm - se_mm), axes.page_y(mean_mm + se_mm));
                    let cap = 0.25 * bar_w;
                    svg.polylines(
                        &[
                            vec![(cx, low), (cx, high)],
                            vec![(cx - cap, high), (cx + cap, high)],
                            vec![(cx - cap, low), (cx + cap, low)],
                        ],
                        &whisker,
                        &[("class", "whisker".to_owned())],
                    );
                }
                let tops = bar_tops_pt(summary, pt_per_mm);
                for bracket in stack_brackets(report, &tops) {
                    let x_of = |m: usize| bar_x(m) + 0.5 * bar_w;
                    let y = area.bottom() - bracket.level_pt;
                    let (a, b) = (Model::ALL[bracket.from], Model::ALL[bracket.to]);
                    svg.group(
                        &[
                            ("class", "tukey".to_owned()),
                            ("data-a", a.name().to_owned()),
                            ("data-b", b.name().to_owned()),
                            ("data-p", format!("{:?}", bracket.p)),
                        ],
                        |svg| {
                            svg.polylines(
                                &[vec![
                                    (x_of(bracket.from), y + BRACKET_LEG_PT),
                                    (x_of(bracket.from), y),
                                    (x_of(bracket.to), y),
                                    (x_of(bracket.to), y + BRACKET_LEG_PT),
                                ]],
                                &whisker,
                                &[],
                            );
                            svg.text(
                                // An asterisk sits ~0.4–0.76 em above the
                                // baseline: its foot ~1 pt above the line.
                                (
                                    0.5 * (x_of(bracket.from) + x_of(bracket.to)),
                                    y + 0.2 * TICK_PT - 2.0,
                                ),
                                stars(bracket.p),
                                TextStyle::new(TICK_PT, Anchor::Middle),
                                &[],
                            );
                        },
                    );
                }
                if let Some(mark) = plain_mark(report) {
                    let bars = tops.iter().copied().fold(0.0, f64::max);
                    svg.text(
                        (
                            area.x_pt + (t as f64 + 0.5) * group_w,
                            area.bottom() - bars - BRACKET_GAP_PT,
                        ),
                        &mark,
                        TextStyle::new(TICK_PT, Anchor::Middle),
                        &[("class", "not-significant".to_owned())],
                    );
                }
                svg.text(
                    (
                        area.x_pt + (t as f64 + 0.5) * group_w,
                        area.bottom() + axes::TICK_LENGTH_PT + LABEL_PT + 0.5,
                    ),
                    &format!("Test {}", report.test.number()),
                    TextStyle::new(LABEL_PT, Anchor::Middle),
                    &[],
                );
            },
        );
    }
    // The frame with the y axis only (the tests label the x axis).
    let labels = AxisLabels {
        x_ticks: false,
        y_ticks: true,
        x_label: None,
        y_label: Some("Mean error (mm)".to_owned()),
    };
    axes.draw_frame(&mut svg, &labels, (0, 6));
    panels::legend(
        &mut svg,
        (
            0.5 * width_pt,
            area.bottom() + axes::TICK_LENGTH_PT + LABEL_PT + 6.0 + TICK_PT,
        ),
        width_pt - 8.0,
        &entries,
    );
    Ok(svg)
}
