//! Rerun logging of a teleoperation replay (issue 15, `teleop --rrd`): per
//! model, the arm's links (`LineStrips2D`) and joints (`Points2D`) moving on
//! [`TIMELINE`], the commanded and the reached hand, the robot path the
//! subject mimicked (static), and the tracking error as `Scalars`; with a
//! blueprint of one 2-D view and one time series.

use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, SelectionPanel, Spatial2DView, TimePanel,
    TimeSeriesView, Vertical,
};
use rerun::components::Radius;
use rerun::{Color, LineStrips2D, Points2D, Scalars, SeriesLines, TimeColumn};

use super::entities::{APPLICATION_ID, TIMELINE};
use super::palette;
use super::rerun::{LogError, colour};
use crate::fit::{Model, Point};
use crate::sim::pr2;
use crate::teleop::TeleopStep;

/// Root of the replay's entities.
pub const TELEOP_PATH: &str = "teleop";

fn xy(p: Point) -> [f32; 2] {
    [p.x as f32, p.y as f32]
}

/// One model's replay: every `step`-th sample, at `times_s` (robot time).
pub struct ModelRun<'a> {
    pub model: Model,
    pub steps: &'a [TeleopStep],
}

/// The replay of `recording` as an in-memory `.rrd`: `robot_m` is the
/// mimicked robot path (one point per step, aligned), `times_s` their
/// robot times; every `stride`-th sample is logged.
pub fn teleop_rrd(
    recording: &str,
    robot_m: &[Point],
    times_s: &[f64],
    runs: &[ModelRun<'_>],
    stride: usize,
) -> Result<Vec<u8>, LogError> {
    let (rec, storage) = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_name(format!("teleop {recording}"))
        .with_blueprint(blueprint(recording, runs))
        .memory()?;
    let base = format!("{TELEOP_PATH}/{recording}");
    // +y (forward) up in the 2-D view, as the study's views.
    rec.log_static(
        TELEOP_PATH,
        &rerun::Transform3D::from_scale([1.0, -1.0, 1.0]),
    )?;
    let kept: Vec<usize> = (0..robot_m.len()).step_by(stride.max(1)).collect();
    let time = || TimeColumn::new_duration_secs(TIMELINE, kept.iter().map(|&i| times_s[i]));
    rec.log_static(
        format!("{base}/robot_path"),
        &LineStrips2D::new([robot_m.iter().map(|&p| xy(p)).collect::<Vec<_>>()])
            .with_colors([colour(palette::ROBOT)])
            .with_radii([Radius::new_ui_points(0.75)]),
    )?;
    for run in runs {
        let path = format!("{base}/{}", run.model.name());
        let rgb = palette::model_colour(run.model);
        let arms: Vec<Vec<[f32; 2]>> = kept
            .iter()
            .map(|&i| {
                let q = run.steps[i].joints_rad;
                let elbow =
                    Point::new(pr2::UPPER_ARM_M * q[0].cos(), pr2::UPPER_ARM_M * q[0].sin());
                vec![[0.0, 0.0], xy(elbow), xy(pr2::forward_kinematics(q))]
            })
            .collect();
        rec.log_static(
            format!("{path}/arm"),
            &LineStrips2D::update_fields()
                .with_colors([colour(rgb)])
                .with_radii([Radius::new_ui_points(2.0)]),
        )?;
        rec.send_columns(
            format!("{path}/arm"),
            [time()],
            LineStrips2D::update_fields()
                .with_strips(arms.iter().cloned())
                .columns_of_unit_batches()?,
        )?;
        let joints: Vec<Vec<[f32; 2]>> = arms.iter().map(|a| a[..2].to_vec()).collect();
        rec.log_static(
            format!("{path}/joints"),
            &Points2D::update_fields()
                .with_colors([colour(rgb)])
                .with_radii([Radius::new_ui_points(5.0)]),
        )?;
        rec.send_columns(
            format!("{path}/joints"),
            [time()],
            Points2D::update_fields()
                .with_positions(joints.into_iter().flatten())
                .columns(std::iter::repeat_n(2, kept.len()))?,
        )?;
        for (name, point, ink) in [
            (
                "commanded",
                (|s: &TeleopStep| s.commanded_m) as fn(&TeleopStep) -> Point,
                Color::from_rgb(0xE0, 0x60, 0x50),
            ),
            ("reached", |s: &TeleopStep| s.reached_m, colour(rgb)),
        ] {
            rec.log_static(
                format!("{path}/{name}"),
                &Points2D::update_fields()
                    .with_colors([ink])
                    .with_radii([Radius::new_ui_points(4.0)]),
            )?;
            rec.send_columns(
                format!("{path}/{name}"),
                [time()],
                Points2D::update_fields()
                    .with_positions(kept.iter().map(|&i| xy(point(&run.steps[i]))))
                    .columns_of_unit_batches()?,
            )?;
        }
        let error_path = format!("{base}/tracking_error/{}", run.model.name());
        rec.log_static(
            error_path.as_str(),
            &SeriesLines::new()
                .with_colors([colour(rgb)])
                .with_names([format!("{} (m)", run.model.label())]),
        )?;
        rec.send_columns(
            error_path.as_str(),
            [time()],
            Scalars::new(
                kept.iter()
                    .map(|&i| (run.steps[i].reached_m - robot_m[i]).norm()),
            )
            .columns_of_unit_batches()?,
        )?;
        rec.send_columns(
            format!("{path}/clamped"),
            [time()],
            Scalars::new(
                kept.iter()
                    .map(|&i| f64::from(u8::from(run.steps[i].clamped))),
            )
            .columns_of_unit_batches()?,
        )?;
    }
    rec.flush_blocking()
        .map_err(|e| LogError::Encode(e.to_string()))?;
    storage
        .drain_as_bytes()
        .map_err(|e| LogError::Encode(e.to_string()))
}

/// One 2-D view of the arm(s) over the mimicked path; the tracking errors below.
fn blueprint(recording: &str, runs: &[ModelRun<'_>]) -> Blueprint {
    let base = format!("{TELEOP_PATH}/{recording}");
    let mut contents = vec![format!("+ /{base}/robot_path")];
    contents.extend(
        runs.iter()
            .map(|r| format!("+ /{base}/{}/**", r.model.name())),
    );
    let view: ContainerLike =
        Spatial2DView::new(format!("{recording}: the arm driven through the mapping"))
            .with_origin("/")
            .with_contents(contents)
            .into();
    let errors: ContainerLike = TimeSeriesView::new("tracking error, m")
        .with_origin(format!("/{base}/tracking_error"))
        .into();
    Blueprint::new(Vertical::new([view, errors]).with_row_shares([3.0, 1.0]))
        .with_blueprint_panel(BlueprintPanel::from_state(
            rerun::blueprint::components::PanelState::Collapsed,
        ))
        .with_selection_panel(SelectionPanel::from_state(
            rerun::blueprint::components::PanelState::Collapsed,
        ))
        .with_time_panel(
            TimePanel::new()
                .with_state(rerun::blueprint::components::PanelState::Expanded)
                .with_timeline(TIMELINE),
        )
}
