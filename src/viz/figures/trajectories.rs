//! Figs. 5–8: one recording's transformed human motion (the model's colour)
//! over the robot's (black, dashed) and the raw human motion (light grey),
//! for the mappings of test 1, 2, 3 or 4 — one panel a model (or only
//! `--model`'s). Each mapping is the one the test validates on this
//! recording ([`crate::eval::protocol::fit_unit`]), drawn on the test's
//! validation pairs and centred on the robot's path as the error measures it
//! ([`crate::eval::metric::mapped_path`]; uncentred with centring off); each
//! panel gives that error, the number the GUI shows.

use super::axes::{self, TICK_PT};
use super::panels::{self, DATA_WIDTH_PT, HUMAN_RAW_INK, MAP_MARGINS, Mark, ROBOT_INK};
use super::svg::{Anchor, Stroke, Svg, TextStyle};
use super::{FigureData, FigureError};
use crate::eval::metric::{self, Scratch};
use crate::eval::{Test, protocol};
use crate::fit::{Model, Point};
use crate::viz::entities::{HUMAN_MAPPED, HUMAN_RAW, ROBOT};

/// The robot's path over one loop of its motion (the robot repeats it, and
/// overlaid loops would hide the dashes): the motion program's period at
/// 120 Hz from the first pair; the whole path for a motion not in the program.
fn one_loop<'p>(robot_m: &'p [Point], motion_id: &str) -> &'p [Point] {
    let period_samples = crate::robot::motions::motions()
        .iter()
        .find(|m| m.id == motion_id)
        .map(|m| {
            (m.duration_s / f64::from(m.repetitions.max(1)) * crate::SAMPLE_RATE_HZ).round()
                as usize
        });
    match period_samples {
        Some(n) if n >= 2 => &robot_m[..robot_m.len().min(n + 1)],
        _ => robot_m,
    }
}

pub fn draw(data: &FigureData<'_>, test: Test, width_pt: f64) -> Result<Svg, FigureError> {
    let recording = data.chosen_recording();
    if let Some(why) = protocol::design_forbids(data.study, test, data.subject) {
        return Err(FigureError::TestNotAllowed(why));
    }
    let pairs = protocol::validation_pairs(test, recording);
    let models: Vec<Model> = match data.options.model {
        Some(model) => vec![model],
        None => Model::ALL.to_vec(),
    };
    let mut scratch = Scratch::default();
    let mut panels_data = Vec::with_capacity(models.len());
    for &model in &models {
        let mapping = protocol::fit_unit(
            data.study,
            &data.stats,
            test,
            (data.subject, data.recording),
            model,
            false,
        )?;
        let centred = data.options.centred;
        let error_m = metric::median_error(&mapping, pairs, centred, &mut scratch);
        panels_data.push((
            model,
            metric::mapped_path(&mapping, pairs, centred),
            error_m,
        ));
    }
    let everything = pairs
        .robot_m
        .iter()
        .chain(pairs.human_m)
        .chain(panels_data.iter().flat_map(|(_, path, _)| path))
        .copied();
    let (x, y) =
        axes::bounds(everything).ok_or(FigureError::NothingToDraw("the recording's paths"))?;
    let (x, y) = (x.padded(0.04), y.padded(0.04));
    let count = panels_data.len();
    let cols = if count == 1 { 1 } else { 2 };
    let mapped_mark = match models.as_slice() {
        [model] => panels::model_line(*model).0,
        _ => Mark::Models,
    };
    let robot_stroke = Stroke::dashed(ROBOT_INK, DATA_WIDTH_PT, [2.4, 1.6]);
    let human_stroke = Stroke::solid(HUMAN_RAW_INK, DATA_WIDTH_PT);
    let entries = [
        (Mark::Line(robot_stroke), "robot".to_owned()),
        (Mark::Line(human_stroke), "human, raw".to_owned()),
        (
            mapped_mark,
            if data.options.centred {
                "human, mapped and centred"
            } else {
                "human, mapped"
            }
            .to_owned(),
        ),
    ];
    let margins = panels::Margins {
        bottom: MAP_MARGINS.bottom + panels::legend_height_pt(&entries, width_pt - 8.0) + 2.0,
        ..MAP_MARGINS
    };
    let (layout, height_pt) = panels::map_grid(width_pt, count, cols, x, y, &margins);
    let mut svg = Svg::new(width_pt, height_pt);
    let page = |axes: &axes::Axes, points: &[Point]| {
        vec![panels::thin(axes.polyline(points.iter().copied()))]
    };
    for (i, (model, mapped, error_m)) in panels_data.iter().enumerate() {
        let (axes, labels) = panels::map_panel_axes(&layout, i, count, x, y);
        let mut attrs = panels::panel_attrs(model.name());
        attrs.push(("data-error-m", format!("{error_m:?}")));
        svg.group(&attrs, |svg| {
            svg.polylines(
                &page(&axes, pairs.human_m),
                &human_stroke,
                &panels::series_attrs(HUMAN_RAW),
            );
            svg.polylines(
                &page(&axes, mapped),
                &Stroke::solid(crate::viz::palette::model_colour(*model), DATA_WIDTH_PT),
                &panels::series_attrs(&format!("{HUMAN_MAPPED}/{}", model.name())),
            );
            svg.polylines(
                &page(&axes, one_loop(pairs.robot_m, &recording.meta.motion)),
                &robot_stroke,
                &panels::series_attrs(ROBOT),
            );
            axes.draw_frame(svg, &labels, (4, 4));
            panels::panel_title(svg, &axes.area, &super::model_title(*model));
            svg.text(
                (axes.area.x_pt + 2.5, axes.area.y_pt + TICK_PT + 1.5),
                &format!("{:.1} mm", error_m * 1000.0),
                TextStyle::new(TICK_PT, Anchor::Start),
                &[("class", "error".to_owned())],
            );
        });
    }
    panels::legend(
        &mut svg,
        (
            0.5 * width_pt,
            height_pt - margins.bottom + MAP_MARGINS.bottom + TICK_PT,
        ),
        width_pt - 8.0,
        &entries,
    );
    panels::map_axis_labels(&mut svg, &layout, count, "m");
    Ok(svg)
}
