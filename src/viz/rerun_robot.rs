//! A robot from its URDF drawn from its own meshes: the description logged
//! once, static, by Rerun's URDF loader (`log_file_from_contents`: the
//! meshes under `{prefix}/{robot}`, every joint at rest on `tf_static`),
//! then each moving joint of the chain as a `Transform3D` from its parent
//! link's frame to its child's ([`Chain::joint_motions`]), one entity a
//! joint under `{prefix}/joints`, as Rerun's URDF guide animates a robot.
//! The frames are the links' names, so the meshes follow the joints.

use std::borrow::Cow;

use rerun::blueprint::ContainerLike;
use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
use rerun::{TimeColumn, Transform3D};

use super::rerun::LogError;
use crate::fit::Point;
use crate::io::urdf::{MissingMesh, description_for_viewer};
use crate::robot::urdf::{Chain, ChainJoint};

/// Root of an arm from its URDF drawn from its meshes (a replay's first
/// model drives it; the window's live arm; `log --urdf` at home).
pub const MODEL_PATH: &str = "robot_model";

/// Where the joints' transforms go below the model's prefix.
const JOINTS: &str = "joints";

/// The model's root entity below `prefix`: Rerun's loader puts the robot
/// under its name.
pub fn model_root(prefix: &str, chain: &Chain) -> String {
    format!("{prefix}/{}", chain.robot_name)
}

/// Logs `chain`'s description under `prefix`, static, with the joints of
/// the chain at `q`; gives the meshes that are not on disk (the robot is
/// drawn without them). A chain not read from a file draws nothing.
pub fn log_robot_model(
    rec: &rerun::RecordingStream,
    chain: &Chain,
    prefix: &str,
    q: &[f64],
) -> Result<Vec<MissingMesh>, LogError> {
    let Some(path) = &chain.description_path else {
        return Ok(Vec::new());
    };
    let (text, missing) = description_for_viewer(path)?;
    rec.log_file_from_contents(
        path,
        Cow::Owned(text.into_bytes()),
        Some(prefix.into()),
        true,
    )?;
    for (joint, motion) in chain.joint_motions(q) {
        rec.log_static(joint_path(prefix, joint), &transform(joint, &motion))?;
    }
    Ok(missing)
}

/// The joints of `chain` at `q`, now (the window's live arm).
pub fn log_robot_joints(
    rec: &rerun::RecordingStream,
    chain: &Chain,
    prefix: &str,
    q: &[f64],
) -> Result<(), LogError> {
    for (joint, motion) in chain.joint_motions(q) {
        rec.log_static(joint_path(prefix, joint), &transform(joint, &motion))?;
    }
    Ok(())
}

/// The joints of `chain` over a replay: `qs[k]` at `time()`'s `k`-th time.
pub fn send_robot_joints(
    rec: &rerun::RecordingStream,
    chain: &Chain,
    prefix: &str,
    time: impl Fn() -> TimeColumn,
    qs: &[&[f64]],
) -> Result<(), LogError> {
    let per_time: Vec<_> = qs.iter().map(|q| chain.joint_motions(q)).collect();
    let Some(first) = per_time.first() else {
        return Ok(());
    };
    for (j, (joint, _)) in first.iter().enumerate() {
        let motions = || per_time.iter().map(move |m| m[j].1);
        let times = per_time.len();
        rec.send_columns(
            joint_path(prefix, joint),
            [time()],
            Transform3D::update_fields()
                .with_many_translation(motions().map(|m| {
                    let t = m.translation.vector;
                    [t.x as f32, t.y as f32, t.z as f32]
                }))
                .with_many_quaternion(motions().map(quaternion))
                .with_many_parent_frame(vec![joint.parent_link.clone(); times])
                .with_many_child_frame(vec![joint.child_link.clone(); times])
                .columns_of_unit_batches()?,
        )?;
    }
    Ok(())
}

/// Points of the planar study's plane in `chain`'s base frame, metres (the
/// commanded and the reached hand beside the meshes).
pub fn in_base_frame(chain: &Chain, points_m: &[Point]) -> Vec<[f32; 3]> {
    points_m
        .iter()
        .map(|&p| {
            let b = chain.study_frame.planar_to_base(p);
            [b.x as f32, b.y as f32, b.z as f32]
        })
        .collect()
}

/// Places `entity` in `chain`'s base link frame (static).
pub fn log_in_base_frame(
    rec: &rerun::RecordingStream,
    chain: &Chain,
    entity: &str,
) -> Result<(), LogError> {
    rec.log_static(
        entity,
        &rerun::CoordinateFrame::new(chain.base_link.clone()),
    )?;
    Ok(())
}

/// The eye on an arm from its meshes: in front of it, to its right and
/// above (base frame, z up), about three reaches away, looking at the study
/// frame's origin (the viewer's default eye sits inside the meshes).
pub fn robot_eye(chain: &Chain) -> EyeControls3D {
    let o = chain.study_frame.origin_base_m;
    let r = chain.reach_bound_m();
    let at = |x: f64, y: f64, z: f64| [(o.x + x) as f32, (o.y + y) as f32, (o.z + z) as f32];
    EyeControls3D::new()
        .with_position(at(2.2 * r, -1.8 * r, 1.4 * r))
        .with_look_target(at(0.3 * r, 0.0, 0.0))
        .with_eye_up([0.0, 0.0, 1.0])
}

/// The 3-D view of an arm from its meshes logged under [`MODEL_PATH`], in
/// its base link's frame, and its blueprint path (where its eye goes).
pub fn meshes_view(chain: &Chain, title: String) -> (ContainerLike, String) {
    let view = rerun::blueprint::Spatial3DView::new(title)
        .with_origin(format!("/{}", model_root(MODEL_PATH, chain)))
        .with_contents([format!("+ /{MODEL_PATH}/**")]);
    let view = ContainerLike::from(view);
    let path = match &view {
        ContainerLike::View(v) => v.blueprint_path().to_string(),
        _ => String::new(),
    };
    (view, path)
}

fn joint_path(prefix: &str, joint: &ChainJoint) -> String {
    format!("{prefix}/{JOINTS}/{}", joint.name)
}

fn quaternion(motion: nalgebra::Isometry3<f64>) -> rerun::Quaternion {
    let q = motion.rotation.coords;
    // nalgebra keeps [i, j, k, w]: Rerun's xyzw.
    rerun::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32])
}

fn transform(joint: &ChainJoint, motion: &nalgebra::Isometry3<f64>) -> Transform3D {
    let t = motion.translation.vector;
    Transform3D::update_fields()
        .with_translation([t.x as f32, t.y as f32, t.z as f32])
        .with_quaternion(quaternion(*motion))
        .with_parent_frame(joint.parent_link.clone())
        .with_child_frame(joint.child_link.clone())
}
