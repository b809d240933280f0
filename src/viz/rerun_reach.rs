//! Rerun logging of a reach table (`log --reach` / `log --urdf`): the table
//! as a text document at [`REACH_PATH`], and per subject and model the
//! mapped targets the robot does not reach, drawn apart in the subject's
//! views at `subject/<id>/reach/<model>/outside` (static, the model's
//! colour, larger than the paths' points); in a tab of its own, with an arm
//! from its URDF drawn from its meshes over its sampled workspace.

use rerun::RecordingStream;
use rerun::blueprint::{ContainerLike, Horizontal, TextDocumentView, Vertical};
use rerun::components::Radius;

use super::blueprint::ExtraTab;

use super::entities::SUBJECTS_PATH;
use super::palette;
use super::rerun::{LogError, colour};
use super::rerun_position::RerunPosition;
use crate::reach::{OutsideTargets, ReachTable, reach_text};

/// The reach table's text document.
pub const REACH_PATH: &str = "study/reach";
/// Under each subject: the targets out of reach per model.
pub const REACH: &str = "reach";

/// Logs `table` and each subject's targets out of reach.
pub fn log_reach<P: RerunPosition>(
    rec: &RecordingStream,
    table: &ReachTable,
    outside: &[OutsideTargets<P>],
) -> Result<(), LogError> {
    rec.log_static(REACH_PATH, &rerun::TextDocument::new(reach_text(table)))?;
    for cell in outside {
        let Some(subject) = table.subjects.get(cell.subject) else {
            continue;
        };
        rec.log_static(
            format!(
                "{SUBJECTS_PATH}/{subject}/{REACH}/{}/outside",
                cell.model.name()
            ),
            &P::points(
                cell.targets_m.clone(),
                colour(palette::model_colour(cell.model)),
                Radius::new_ui_points(3.0),
            ),
        )?;
    }
    Ok(())
}

/// Under [`super::rerun_robot::MODEL_PATH`]: the arm's sampled reachable
/// workspace, in its base frame.
const WORKSPACE: &str = "workspace";

/// The layout's reach tab: the table, and for an arm from its URDF the arm
/// from its meshes at home over its sampled workspace.
pub fn reach_tab(robot_name: &str, chain: Option<&crate::robot::urdf::Chain>) -> ExtraTab {
    let table: ContainerLike = TextDocumentView::new("reach")
        .with_origin(format!("/{REACH_PATH}"))
        .into();
    let Some(chain) = chain else {
        return ExtraTab {
            tab: Vertical::new([table])
                .with_name(format!("Reach: {robot_name}"))
                .into(),
            eye: None,
        };
    };
    let (meshes, path) = super::rerun_robot::meshes_view(
        chain,
        format!("{}: at home over its reachable workspace", chain.robot_name),
    );
    ExtraTab {
        tab: Horizontal::new([table, meshes])
            .with_column_shares([2.0, 3.0])
            .with_name(format!("Reach: {robot_name}"))
            .into(),
        eye: Some((path, super::rerun_robot::robot_eye(chain))),
    }
}

/// The arm of `chain` from its meshes at home, and its sampled reachable
/// workspace (faint points, base frame); each mesh not on disk named once
/// on stderr.
pub fn log_reach_robot(
    rec: &RecordingStream,
    chain: &crate::robot::urdf::Chain,
) -> Result<(), LogError> {
    use super::rerun_robot::{MODEL_PATH, log_in_base_frame, log_robot_model};
    for mesh in log_robot_model(rec, chain, MODEL_PATH, &chain.home())? {
        eprintln!("robot drawn without a mesh: {mesh}");
    }
    let entity = format!("{MODEL_PATH}/{WORKSPACE}");
    log_in_base_frame(rec, chain, &entity)?;
    let points: Vec<[f32; 3]> = chain
        .workspace()
        .points_m
        .iter()
        .map(|&p| {
            let b = chain.study_frame.to_base(p);
            [b.x as f32, b.y as f32, b.z as f32]
        })
        .collect();
    rec.log_static(
        entity,
        &rerun::Points3D::new(points)
            .with_colors([rerun::Color::from_unmultiplied_rgba(0x88, 0x88, 0x88, 0x60)])
            .with_radii([Radius::new_ui_points(1.5)]),
    )?;
    Ok(())
}
