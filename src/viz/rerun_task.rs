//! Rerun logging of task blocks (`task --rrd`): for each block, under
//! `task/<subject>/<model>/`, the current target (a disc of its width,
//! from each onset), the reached robot hand moving on [`TIMELINE`] (block
//! time, seconds), each finished trial's robot path and endpoint (at its
//! selection or time-out), the operator's hand (its own frame, in a view of
//! its own) and each trial's movement time as `Scalars`; with a blueprint
//! of one 2-D view a block and the subjects' hands and times below.

use rerun::blueprint::{Blueprint, ContainerLike, Grid, Spatial2DView, TimeSeriesView, Vertical};
use rerun::components::Radius;
use rerun::{Color, LineStrips2D, Points2D, Scalars, SeriesPoints, TimeColumn};

use super::entities::{APPLICATION_ID, ENDPOINT, HAND, RING, ROBOT, TARGET, TIMELINE, TRIAL_PATH};
use super::palette;
use super::rerun::{LogError, colour};
use crate::fit::{Model, Point};
use crate::task::{EventKind, TaskBlock, TaskError, score};

/// Root of the task's entities.
pub const TASK_PATH: &str = "task";

fn xy(p: Point) -> [f32; 2] {
    [p.x as f32, p.y as f32]
}

/// Why a task recording could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TaskLogError {
    #[error(transparent)]
    Log(#[from] LogError),
    #[error(transparent)]
    Task(#[from] TaskError),
}

impl From<rerun::RecordingStreamError> for TaskLogError {
    fn from(e: rerun::RecordingStreamError) -> Self {
        TaskLogError::Log(e.into())
    }
}

impl From<rerun::SerializationError> for TaskLogError {
    fn from(e: rerun::SerializationError) -> Self {
        TaskLogError::Log(e.into())
    }
}

/// The block's entity path.
pub fn block_path(block: &TaskBlock) -> String {
    format!("{TASK_PATH}/{}/{}", block.meta.subject, block.meta.model)
}

fn block_model(block: &TaskBlock) -> Option<Model> {
    block.meta.model.parse().ok()
}

/// The blocks as an in-memory `.rrd`; every `stride`-th sample of the
/// streams is logged (the events and trials all).
pub fn task_rrd(blocks: &[TaskBlock], stride: usize) -> Result<Vec<u8>, TaskLogError> {
    let (rec, storage) = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_name("task study")
        .with_blueprint(blueprint(blocks))
        .memory()
        .map_err(LogError::from)?;
    // +y (forward) up in the 2-D views, as the study's views.
    rec.log_static(TASK_PATH, &rerun::Transform3D::from_scale([1.0, -1.0, 1.0]))?;
    for block in blocks {
        log_block(&rec, block, stride.max(1))?;
    }
    rec.flush_blocking()
        .map_err(|e| LogError::Encode(e.to_string()))?;
    Ok(storage
        .drain_as_bytes()
        .map_err(|e| LogError::Encode(e.to_string()))?)
}

fn log_block(
    rec: &rerun::RecordingStream,
    block: &TaskBlock,
    stride: usize,
) -> Result<(), TaskLogError> {
    let base = block_path(block);
    let rgb = colour(block_model(block).map_or(palette::ROBOT, palette::model_colour));
    let conditions = block.meta.spec.conditions();
    // The ring of every condition, faint, static.
    let centre = Point::new(block.meta.centre_m[0], block.meta.centre_m[1]);
    let rings: Vec<[f32; 2]> = block
        .meta
        .spec
        .amplitudes_m
        .iter()
        .flat_map(|&a| crate::task::ring::ring_targets(centre, a, block.meta.spec.targets))
        .map(xy)
        .collect();
    rec.log_static(
        format!("{base}/{RING}"),
        &Points2D::new(rings)
            .with_colors([colour(palette::ROBOT)])
            .with_radii([Radius::new_ui_points(1.5)]),
    )?;
    // The current target: a disc of the condition's width from each onset.
    let onsets: Vec<_> = block
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Onset)
        .collect();
    rec.send_columns(
        format!("{base}/{TARGET}"),
        [TimeColumn::new_duration_secs(
            TIMELINE,
            onsets.iter().map(|e| e.time_s),
        )],
        Points2D::update_fields()
            .with_positions(onsets.iter().map(|e| xy(e.target_m)))
            .with_radii(onsets.iter().map(|e| {
                let width = conditions.get(e.condition).map_or(0.01, |c| c.width_m);
                Radius::new_scene_units((width / 2.0) as f32)
            }))
            .with_colors(
                onsets
                    .iter()
                    .map(|_| Color::from_unmultiplied_rgba(0xE0, 0xA0, 0x40, 0x90)),
            )
            .columns_of_unit_batches()?,
    )?;
    // The reached robot hand and the operator's hand, moving.
    for (name, stream, radius) in [(ROBOT, &block.robot, 4.0), (HAND, &block.hand, 3.0)] {
        let kept: Vec<_> = stream.iter().step_by(stride).collect();
        rec.log_static(
            format!("{base}/{name}"),
            &Points2D::update_fields()
                .with_colors([rgb])
                .with_radii([Radius::new_ui_points(radius)]),
        )?;
        rec.send_columns(
            format!("{base}/{name}"),
            [TimeColumn::new_duration_secs(
                TIMELINE,
                kept.iter().map(|s| s.time_s),
            )],
            Points2D::update_fields()
                .with_positions(kept.iter().map(|s| xy(s.position_m)))
                .columns_of_unit_batches()?,
        )?;
    }
    // Each finished trial: its robot path and endpoint, at its end.
    let trials = score::trial_paths(block)?;
    let ends: Vec<f64> = trials
        .iter()
        .map(|(_, path)| path.last().map_or(0.0, |s| s.time_s))
        .collect();
    rec.send_columns(
        format!("{base}/{TRIAL_PATH}"),
        [TimeColumn::new_duration_secs(
            TIMELINE,
            ends.iter().copied(),
        )],
        LineStrips2D::update_fields()
            .with_strips(
                trials
                    .iter()
                    .map(|(_, path)| path.iter().map(|s| xy(s.position_m)).collect::<Vec<_>>()),
            )
            .with_colors(trials.iter().map(|_| rgb))
            .columns_of_unit_batches()?,
    )?;
    rec.send_columns(
        format!("{base}/{ENDPOINT}"),
        [TimeColumn::new_duration_secs(
            TIMELINE,
            ends.iter().copied(),
        )],
        Points2D::update_fields()
            .with_positions(trials.iter().map(|(t, _)| xy(t.endpoint_m)))
            .with_colors(trials.iter().map(|(t, _)| {
                if t.selected {
                    rgb
                } else {
                    Color::from_rgb(0xE0, 0x60, 0x50)
                }
            }))
            .with_radii(trials.iter().map(|_| Radius::new_ui_points(3.0)))
            .with_labels(trials.iter().map(|(t, _)| {
                if t.selected {
                    format!("{:.2} s", t.movement_time_s)
                } else {
                    "time-out".to_owned()
                }
            }))
            .columns_of_unit_batches()?,
    )?;
    let times_path = format!(
        "{TASK_PATH}/movement_time/{}/{}",
        block.meta.subject, block.meta.model
    );
    rec.log_static(
        times_path.as_str(),
        &SeriesPoints::new().with_colors([rgb]).with_names([format!(
            "subject {} {} (s)",
            block.meta.subject, block.meta.model
        )]),
    )?;
    rec.send_columns(
        times_path.as_str(),
        [TimeColumn::new_duration_secs(
            TIMELINE,
            ends.iter().copied(),
        )],
        Scalars::new(trials.iter().map(|(t, _)| t.movement_time_s)).columns_of_unit_batches()?,
    )?;
    Ok(())
}

/// A 2-D view a block (its ring, target, robot hand, trials), the
/// operator's hands, and the movement times.
fn blueprint(blocks: &[TaskBlock]) -> Blueprint {
    let views = blocks.iter().map(|b| {
        let base = block_path(b);
        ContainerLike::from(
            Spatial2DView::new(format!("subject {}: {}", b.meta.subject, b.meta.model))
                .with_origin("/")
                .with_contents([
                    format!("+ /{base}/{RING}"),
                    format!("+ /{base}/{TARGET}"),
                    format!("+ /{base}/{ROBOT}"),
                    format!("+ /{base}/{TRIAL_PATH}"),
                    format!("+ /{base}/{ENDPOINT}"),
                ]),
        )
    });
    let columns = (blocks.len() as f64).sqrt().ceil().max(1.0) as u32;
    let grid: ContainerLike = Grid::new(views)
        .with_grid_columns(columns)
        .with_name("the robot through each mapping")
        .into();
    let hands: ContainerLike = Spatial2DView::new("the operators' hands (human shoulder frame)")
        .with_origin("/")
        .with_contents(blocks.iter().map(|b| format!("+ /{}/hand", block_path(b))))
        .into();
    let times: ContainerLike = TimeSeriesView::new("movement time per trial, s")
        .with_origin(format!("/{TASK_PATH}/movement_time"))
        .into();
    super::blueprint::quiet_panels(
        Blueprint::new(
            Vertical::new([
                grid,
                ContainerLike::from(rerun::blueprint::Horizontal::new([hands, times])),
            ])
            .with_row_shares([3.0, 1.0]),
        ),
        rerun::blueprint::components::PanelState::Expanded,
    )
}
