//! Rerun logging of a teleoperation replay (`teleop --rrd`): per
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

use super::blueprint::Layout;
use super::entities::{APPLICATION_ID, ROBOT_PATH, TIMELINE, TRACKING_ERROR};
use super::palette;
use super::rerun::{LogError, colour};
use crate::fit::{Model, Point};
use crate::robot::choice::Robot;
use crate::robot::planar;
use crate::teleop::TeleopStep;

/// Root of the replay's entities.
pub const TELEOP_PATH: &str = "teleop";

fn xy(p: Point) -> [f32; 2] {
    [p.x as f32, p.y as f32]
}

/// One model's replay: every `step`-th sample, at `times_s` (robot time).
pub struct ModelRun<'a> {
    pub model: Model,
    pub steps: &'a [Step],
}

/// A step with its joints, of either robot.
type Step = TeleopStep<Vec<f64>>;

/// The replay of `recording` as an in-memory `.rrd`: `robot_m` is the
/// mimicked robot path (one point per step, aligned), `times_s` their
/// robot times; every `stride`-th sample is logged.
pub fn teleop_rrd(
    recording: &str,
    robot: &Robot,
    robot_m: &[Point],
    times_s: &[f64],
    runs: &[ModelRun<'_>],
    stride: usize,
) -> Result<Vec<u8>, LogError> {
    let (rec, storage) = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_name(format!("teleop {recording}"))
        .memory()?;
    blueprint(recording, robot, runs)
        .send(&rec, rerun::blueprint::BlueprintActivation::default())?;
    let base = format!("{TELEOP_PATH}/{recording}");
    // +y (forward) up in the 2-D view, as the study's views.
    rec.log_static(
        TELEOP_PATH,
        &rerun::Transform3D::from_scale([1.0, -1.0, 1.0]),
    )?;
    let kept: Vec<usize> = (0..robot_m.len()).step_by(stride.max(1)).collect();
    let time = || TimeColumn::new_duration_secs(TIMELINE, kept.iter().map(|&i| times_s[i]));
    rec.log_static(
        format!("{base}/{ROBOT_PATH}"),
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
                robot
                    .polyline_m(&run.steps[i].joints_rad)
                    .into_iter()
                    .map(xy)
                    .collect()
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
        // Every joint drawn: the points but the hand.
        let joints: Vec<Vec<[f32; 2]>> = arms.iter().map(|a| a[..a.len() - 1].to_vec()).collect();
        let joint_counts: Vec<usize> = joints.iter().map(Vec::len).collect();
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
                .columns(joint_counts)?,
        )?;
        for (name, point, ink) in [
            (
                "commanded",
                (|s: &Step| s.commanded_m) as fn(&Step) -> Point,
                Color::from_rgb(0xE0, 0x60, 0x50),
            ),
            ("reached", |s: &Step| s.reached_m, colour(rgb)),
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
        let error_path = format!("{base}/{TRACKING_ERROR}/{}", run.model.name());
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
    if let (Robot::Chain(chain), Some(first)) = (robot, runs.first()) {
        log_meshes_driven(&rec, chain, robot_m, &kept, time, first)?;
    }
    rec.flush_blocking()
        .map_err(|e| LogError::Encode(e.to_string()))?;
    storage
        .drain_as_bytes()
        .map_err(|e| LogError::Encode(e.to_string()))
}

pub use super::rerun_robot::MODEL_PATH;
use super::rerun_robot::meshes_view;

/// The arm from its meshes driven by `run`'s joints at the kept samples,
/// with the mimicked path and the reached hand in its base frame; each mesh
/// not on disk named once on stderr.
fn log_meshes_driven(
    rec: &rerun::RecordingStream,
    chain: &crate::robot::urdf::Chain,
    robot_m: &[Point],
    kept: &[usize],
    time: impl Fn() -> TimeColumn,
    run: &ModelRun<'_>,
) -> Result<(), LogError> {
    use super::rerun_robot;
    let Some(first) = kept.first() else {
        return Ok(());
    };
    let missing =
        rerun_robot::log_robot_model(rec, chain, MODEL_PATH, &run.steps[*first].joints_rad)?;
    for mesh in &missing {
        eprintln!("robot drawn without a mesh: {mesh}");
    }
    let qs: Vec<&[f64]> = kept
        .iter()
        .map(|&i| run.steps[i].joints_rad.as_slice())
        .collect();
    rerun_robot::send_robot_joints(rec, chain, MODEL_PATH, &time, &qs)?;
    let mimicked = format!("{MODEL_PATH}/{ROBOT_PATH}");
    rerun_robot::log_in_base_frame(rec, chain, &mimicked)?;
    rec.log_static(
        mimicked.as_str(),
        &rerun::LineStrips3D::new([rerun_robot::in_base_frame(chain, robot_m)])
            .with_colors([colour(palette::ROBOT)])
            .with_radii([Radius::new_ui_points(0.75)]),
    )?;
    let reached = format!("{MODEL_PATH}/reached");
    rerun_robot::log_in_base_frame(rec, chain, &reached)?;
    rec.log_static(
        reached.as_str(),
        &rerun::Points3D::update_fields()
            .with_colors([colour(palette::model_colour(run.model))])
            .with_radii([Radius::new_ui_points(5.0)]),
    )?;
    let hands: Vec<Point> = kept.iter().map(|&i| run.steps[i].reached_m).collect();
    rec.send_columns(
        reached.as_str(),
        [time()],
        rerun::Points3D::update_fields()
            .with_positions(rerun_robot::in_base_frame(chain, &hands))
            .columns_of_unit_batches()?,
    )?;
    Ok(())
}

/// One 2-D view of the arm(s) over the mimicked path (beside it, an arm
/// from its URDF in 3-D from its meshes); the tracking errors below.
fn blueprint(recording: &str, robot: &Robot, runs: &[ModelRun<'_>]) -> Layout {
    let base = format!("{TELEOP_PATH}/{recording}");
    let mut contents = vec![format!("+ /{base}/{ROBOT_PATH}")];
    contents.extend(
        runs.iter()
            .map(|r| format!("+ /{base}/{}/**", r.model.name())),
    );
    let view: ContainerLike =
        Spatial2DView::new(format!("{recording}: the arm driven through the mapping"))
            .with_origin("/")
            .with_contents(contents)
            .into();
    let mut eye = None;
    let view = match (robot, runs.first()) {
        (Robot::Chain(chain), Some(first)) => {
            let (meshes, path) = meshes_view(
                chain,
                format!(
                    "{}: driven by the {} mapping",
                    chain.chain_name(),
                    first.model.label()
                ),
            );
            eye = Some((path, super::rerun_robot::robot_eye(chain)));
            rerun::blueprint::Horizontal::new([view, meshes]).into()
        }
        _ => view,
    };
    let errors: ContainerLike = TimeSeriesView::new("tracking error, m")
        .with_origin(format!("/{base}/{TRACKING_ERROR}"))
        .into();
    let layout = Layout::from(super::blueprint::quiet_panels(
        Blueprint::new(Vertical::new([view, errors]).with_row_shares([3.0, 1.0])),
        rerun::blueprint::components::PanelState::Expanded,
    ));
    match eye {
        Some((path, eye)) => layout.with_eye(path, eye),
        None => layout,
    }
}

/// Root of the window's live arm (the "Teleoperate" tab).
pub const LIVE_PATH: &str = "teleop/live";

/// The live arm at one frame, robot shoulder frame, metres.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveArm<'a> {
    pub model: Model,
    /// The arm: its first moving joint, each joint, the hand.
    pub arm_m: &'a [Point],
    pub reached_m: Point,
    pub commanded_m: Point,
    pub clamped: bool,
    /// The reached hand over the last frames, oldest first.
    pub trail_m: &'a [Point],
    /// During a replay: where the robot the subject mimicked was.
    pub mimicked_m: Option<Point>,
}

/// What stays while teleoperating: the axis flip (+y forward up) and the
/// arm's reach, faint. The built-in PR2's is the annulus `|L1 − L2| … L1 +
/// L2` and the shoulder's limit rays
/// ([`crate::robot::planar::SHOULDER_LIMITS_RAD`]); an arm from its URDF
/// shows the cells of its reachable region (60 × 60 over its reach bound).
pub fn log_live_frame(rec: &rerun::RecordingStream, robot: &Robot) -> Result<(), LogError> {
    rec.log_static(
        TELEOP_PATH,
        &rerun::Transform3D::from_scale([1.0, -1.0, 1.0]),
    )?;
    if let Robot::Chain(chain) = robot {
        let missing = super::rerun_robot::log_robot_model(rec, chain, MODEL_PATH, &chain.home())?;
        for mesh in &missing {
            eprintln!("robot drawn without a mesh: {mesh}");
        }
        for entity in ["commanded", "reached"] {
            super::rerun_robot::log_in_base_frame(rec, chain, &format!("{MODEL_PATH}/{entity}"))?;
        }
        let (cells, side_m) =
            crate::reach::region::reachable_cells(robot, chain.reach_bound_m(), 60);
        rec.log_static(
            format!("{LIVE_PATH}/reach"),
            &Points2D::new(cells.into_iter().map(xy))
                .with_colors([Color::from_unmultiplied_rgba(0x88, 0x88, 0x88, 0x40)])
                .with_radii([Radius::new_scene_units(side_m as f32 / 2.0)]),
        )?;
        return Ok(());
    }
    // The built-in arm has no meshes: a URDF's drawn before goes.
    rec.log_static(MODEL_PATH, &rerun::Clear::recursive())?;
    let circle = |radius_m: f64| -> Vec<[f32; 2]> {
        (0..=180)
            .map(|i| {
                let a = f64::from(i) * std::f64::consts::TAU / 180.0;
                xy(Point::new(radius_m * a.cos(), radius_m * a.sin()))
            })
            .collect()
    };
    let limits = crate::robot::planar::SHOULDER_LIMITS_RAD.map(|a| {
        vec![
            [0.0, 0.0],
            xy(Point::new(planar::ARM_M * a.cos(), planar::ARM_M * a.sin())),
        ]
    });
    let faint = Color::from_unmultiplied_rgba(0x88, 0x88, 0x88, 0x90);
    rec.log_static(
        format!("{LIVE_PATH}/reach"),
        &LineStrips2D::new(
            [
                circle(planar::ARM_M),
                circle((planar::UPPER_ARM_M - planar::FOREARM_M).abs()),
            ]
            .into_iter()
            .chain(limits),
        )
        .with_colors([faint])
        .with_radii([Radius::new_ui_points(0.75)]),
    )?;
    Ok(())
}

/// The arm now: links and joints, the command (red and labelled when
/// clamped), the reached hand and its trail, the mimicked robot during a
/// replay. Static, so the view always shows the latest.
pub fn log_live(rec: &rerun::RecordingStream, arm: &LiveArm<'_>) -> Result<(), LogError> {
    let rgb = colour(palette::model_colour(arm.model));
    let links: Vec<[f32; 2]> = arm.arm_m.iter().map(|&p| xy(p)).collect();
    rec.log_static(
        format!("{LIVE_PATH}/arm"),
        &LineStrips2D::new([links.clone()])
            .with_colors([rgb])
            .with_radii([Radius::new_ui_points(3.0)]),
    )?;
    rec.log_static(
        format!("{LIVE_PATH}/joints"),
        &Points2D::new(links[..links.len().saturating_sub(1)].iter().copied())
            .with_colors([rgb])
            .with_radii([Radius::new_ui_points(6.0)]),
    )?;
    rec.log_static(
        format!("{LIVE_PATH}/reached"),
        &Points2D::new([xy(arm.reached_m)])
            .with_colors([rgb])
            .with_radii([Radius::new_ui_points(5.0)]),
    )?;
    let commanded = Points2D::new([xy(arm.commanded_m)]).with_radii([Radius::new_ui_points(5.0)]);
    let commanded = if arm.clamped {
        commanded
            .with_colors([Color::from_rgb(0xE0, 0x60, 0x50)])
            .with_labels(["commanded: clamped"])
    } else {
        commanded
            .with_colors([Color::from_rgb(0xE0, 0xA0, 0x40)])
            .with_labels([""])
    };
    rec.log_static(format!("{LIVE_PATH}/commanded"), &commanded)?;
    rec.log_static(
        format!("{LIVE_PATH}/trail"),
        &LineStrips2D::new([arm.trail_m.iter().map(|&p| xy(p)).collect::<Vec<_>>()])
            .with_colors([rgb])
            .with_radii([Radius::new_ui_points(1.0)]),
    )?;
    match arm.mimicked_m {
        Some(p) => rec.log_static(
            format!("{LIVE_PATH}/mimicked"),
            &Points2D::new([xy(p)])
                .with_colors([colour(palette::ROBOT)])
                .with_radii([Radius::new_ui_points(4.0)])
                .with_labels(["robot (mimicked)"]),
        )?,
        None => rec.log_static(format!("{LIVE_PATH}/mimicked"), &rerun::Clear::flat())?,
    }
    Ok(())
}

/// The Task mode's ring (faint) and current target (a disc of its width),
/// static; none clears them.
pub fn log_live_task(
    rec: &rerun::RecordingStream,
    task: Option<(&[Point], Point, f64)>,
) -> Result<(), LogError> {
    let (ring_path, target_path) = (format!("{LIVE_PATH}/ring"), format!("{LIVE_PATH}/target"));
    match task {
        Some((ring, target, width_m)) => {
            rec.log_static(
                ring_path,
                &Points2D::new(ring.iter().map(|&p| xy(p)))
                    .with_colors([colour(palette::ROBOT)])
                    .with_radii([Radius::new_scene_units((width_m / 2.0) as f32)]),
            )?;
            rec.log_static(
                target_path,
                &Points2D::new([xy(target)])
                    .with_colors([Color::from_unmultiplied_rgba(0xE0, 0xA0, 0x40, 0xB0)])
                    .with_radii([Radius::new_scene_units((width_m / 2.0) as f32)])
                    .with_labels(["target"]),
            )?;
        }
        None => {
            rec.log_static(ring_path, &rerun::Clear::flat())?;
            rec.log_static(target_path, &rerun::Clear::flat())?;
        }
    }
    Ok(())
}

/// An arm from its URDF now, from its meshes: its joints, the command (red
/// when clamped) and the reached hand in its base frame. Static.
pub fn log_live_meshes(
    rec: &rerun::RecordingStream,
    chain: &crate::robot::urdf::Chain,
    arm: &LiveArm<'_>,
    joints_rad: &[f64],
) -> Result<(), LogError> {
    use super::rerun_robot::{in_base_frame, log_robot_joints};
    log_robot_joints(rec, chain, MODEL_PATH, joints_rad)?;
    let command_ink = if arm.clamped {
        Color::from_rgb(0xE0, 0x40, 0x30)
    } else {
        Color::from_rgb(0xE0, 0x60, 0x50)
    };
    rec.log_static(
        format!("{MODEL_PATH}/commanded"),
        &rerun::Points3D::new(in_base_frame(chain, &[arm.commanded_m]))
            .with_colors([command_ink])
            .with_radii([Radius::new_ui_points(5.0)]),
    )?;
    rec.log_static(
        format!("{MODEL_PATH}/reached"),
        &rerun::Points3D::new(in_base_frame(chain, &[arm.reached_m]))
            .with_colors([colour(palette::model_colour(arm.model))])
            .with_radii([Radius::new_ui_points(5.0)]),
    )?;
    Ok(())
}

/// The robot path of the recording being replayed (static), or none.
pub fn log_live_robot_path(
    rec: &rerun::RecordingStream,
    robot_m: Option<&[Point]>,
) -> Result<(), LogError> {
    let path = format!("{LIVE_PATH}/robot_path");
    match robot_m {
        Some(robot_m) => rec.log_static(
            path,
            &LineStrips2D::new([robot_m.iter().map(|&p| xy(p)).collect::<Vec<_>>()])
                .with_colors([colour(palette::ROBOT)])
                .with_radii([Radius::new_ui_points(0.75)]),
        )?,
        None => rec.log_static(path, &rerun::Clear::flat())?,
    }
    Ok(())
}

/// The window's layout while teleoperating: one 2-D view of the live arm
/// (`robot` names it: "the PR2 arm", "so101_new_calib (base_link → gripper_link)").
pub fn live_blueprint(model: Model, robot: &Robot) -> Layout {
    let arm = match robot {
        Robot::BuiltinPr2 => "the PR2 arm".to_owned(),
        Robot::Chain(chain) => chain.chain_name(),
    };
    let view = Spatial2DView::new(format!(
        "teleoperation: {arm} driven through the {} mapping",
        model.label()
    ))
    .with_origin("/")
    .with_contents([format!("+ /{LIVE_PATH}/**")]);
    let mut eye = None;
    let view: ContainerLike = match robot {
        Robot::BuiltinPr2 => view.into(),
        Robot::Chain(chain) => {
            let (meshes, path) =
                meshes_view(chain, format!("{}: from its meshes", chain.robot_name));
            eye = Some((path, super::rerun_robot::robot_eye(chain)));
            rerun::blueprint::Horizontal::new([view.into(), meshes]).into()
        }
    };
    let layout = Layout::from(
        Blueprint::new(Vertical::new([view]))
            .with_blueprint_panel(BlueprintPanel::from_state(
                rerun::blueprint::components::PanelState::Collapsed,
            ))
            .with_selection_panel(SelectionPanel::from_state(
                rerun::blueprint::components::PanelState::Collapsed,
            ))
            .with_time_panel(
                TimePanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
            ),
    );
    match eye {
        Some((path, eye)) => layout.with_eye(path, eye),
        None => layout,
    }
}
