//! Forward kinematics of a chain (the tip, every link) and the tip's
//! position Jacobian, in the base link's frame.
//!
//! `T_base→tip(q) = Π_i T_i · R(a_i, q_i)` (revolute, continuous) or
//! `· Tr(a_i·q_i)` (prismatic), then the tool offset. Jacobian column of a
//! joint: `a_iʷ × (p_tip − p_i)` (revolute, continuous) or `a_iʷ`
//! (prismatic), `a_iʷ` its axis and `p_i` its origin in the base frame; a
//! mimic joint adds `m·column` to its leader's (Siciliano et al.,
//! *Robotics*, §3.1).

use nalgebra::{Isometry3, Matrix3xX, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::chain::{Chain, ChainJoint, Drive, JointKind};
use crate::fit::{Point, Point3};

impl Chain {
    /// The value of `joint` for the degrees of freedom `q` (a missing entry
    /// counts as 0); `None` for a fixed joint.
    fn joint_value(joint: &ChainJoint, q: &[f64]) -> Option<f64> {
        let at = |dof: usize| q.get(dof).copied().unwrap_or(0.0);
        match joint.drive {
            Drive::Fixed => None,
            Drive::Own { dof } => Some(at(dof)),
            Drive::Mimic {
                dof,
                multiplier,
                offset,
            } => Some(multiplier * at(dof) + offset),
            Drive::Held { offset } => Some(offset),
        }
    }

    /// The joint's own motion for `q` applied to the frame at its origin:
    /// `R(a, q)` (revolute, continuous) or `Tr(a·q)` (prismatic).
    #[inline]
    fn advance(
        joint: &ChainJoint,
        q: &[f64],
        rotation: &mut Rotation3<f64>,
        origin: &mut Vector3<f64>,
    ) {
        if let Some(value) = Self::joint_value(joint, q) {
            match joint.kind {
                JointKind::Revolute | JointKind::Continuous => {
                    *rotation *= Rotation3::from_axis_angle(&joint.axis, value);
                }
                JointKind::Prismatic => *origin += *rotation * (joint.axis.into_inner() * value),
                JointKind::Fixed => {}
            }
        }
    }

    /// Walks the chain for `q`, calling `visit(joint, rotation, origin)`
    /// with each joint's frame in the base frame before its motion (so its
    /// axis in the base frame is `rotation · axis`), and gives the tip
    /// link's frame after the last joint.
    #[inline]
    fn walk(
        &self,
        q: &[f64],
        mut visit: impl FnMut(&ChainJoint, &Rotation3<f64>, &Vector3<f64>),
    ) -> (Rotation3<f64>, Vector3<f64>) {
        let mut rotation = Rotation3::identity();
        let mut origin = Vector3::zeros();
        for joint in &self.joints {
            origin += rotation * joint.origin_m;
            rotation *= joint.origin_rotation;
            visit(joint, &rotation, &origin);
            Self::advance(joint, q, &mut rotation, &mut origin);
        }
        (rotation, origin)
    }

    /// The tool point in the base frame for joint values `q`, metres.
    pub fn tip_position_base(&self, q: &[f64]) -> Point3 {
        let (rotation, origin) = self.walk(q, |_, _, _| {});
        Point3::from(origin + rotation * self.tool_offset_m)
    }

    /// The arm drawn in the planar study's plane for `q`: each moving
    /// joint's origin from the first (the study frame's origin), then the
    /// tool point, projected onto the plane (points that coincide there
    /// once), metres.
    pub fn polyline_planar_m(&self, q: &[f64]) -> Vec<Point> {
        let mut points: Vec<Point> = Vec::with_capacity(self.dofs.len() + 1);
        let mut push = |p: Point| {
            if points.last().is_none_or(|last| (last - p).norm() > 1e-9) {
                points.push(p);
            }
        };
        let (rotation, origin) = self.walk(q, |joint, _, origin| {
            if joint.kind.moves() {
                push(self.study_frame.to_planar(Point3::from(*origin)));
            }
        });
        push(
            self.study_frame
                .to_planar(Point3::from(origin + rotation * self.tool_offset_m)),
        );
        points
    }

    /// Every link's frame in the base frame for `q`, base first, then each
    /// joint's child link in chain order.
    pub fn link_frames_base(&self, q: &[f64]) -> Vec<(String, Isometry3<f64>)> {
        let mut frames = Vec::with_capacity(self.joints.len() + 1);
        frames.push((self.base_link.clone(), Isometry3::identity()));
        let mut rotation = Rotation3::identity();
        let mut origin = Vector3::zeros();
        for joint in &self.joints {
            origin += rotation * joint.origin_m;
            rotation *= joint.origin_rotation;
            Self::advance(joint, q, &mut rotation, &mut origin);
            frames.push((
                joint.child_link.clone(),
                Isometry3::from_parts(
                    Translation3::from(origin),
                    UnitQuaternion::from_rotation_matrix(&rotation),
                ),
            ));
        }
        frames
    }

    /// Each moving joint's child link frame in its parent link's frame for
    /// `q`, chain order: `T_i · R(a_i, q_i)` or `T_i · Tr(a_i·q_i)` — what a
    /// viewer's frame tree updates per joint (the fixed joints keep `T_i`).
    /// Composed base to tip they give [`Chain::link_frames_base`].
    pub fn joint_motions(&self, q: &[f64]) -> Vec<(&ChainJoint, Isometry3<f64>)> {
        self.joints
            .iter()
            .filter(|joint| joint.kind.moves())
            .map(|joint| {
                let mut rotation = joint.origin_rotation;
                let mut origin = joint.origin_m;
                Self::advance(joint, q, &mut rotation, &mut origin);
                let motion = Isometry3::from_parts(
                    Translation3::from(origin),
                    UnitQuaternion::from_rotation_matrix(&rotation),
                );
                (joint, motion)
            })
            .collect()
    }

    /// The tip's position Jacobian `∂p_tip/∂q` (3 × dofs, metres per radian
    /// or per metre) into `jacobian`, and the tip position, both in the
    /// base frame.
    pub fn jacobian_base(&self, q: &[f64], jacobian: &mut Matrix3xX<f64>) -> Point3 {
        if jacobian.ncols() != self.dofs.len() {
            *jacobian = Matrix3xX::zeros(self.dofs.len());
        } else {
            jacobian.fill(0.0);
        }
        // One walk keeping each driven joint's axis and origin (on the
        // stack for up to 16 of them), then the columns; a longer chain
        // walks twice instead (the tip first), still without allocating.
        let mut frames = [(Vector3::zeros(), Vector3::zeros()); 16];
        let mut count = 0;
        let (rotation, origin) = self.walk(q, |joint, rotation, at| {
            if matches!(joint.drive, Drive::Own { .. } | Drive::Mimic { .. }) {
                if let Some(slot) = frames.get_mut(count) {
                    *slot = (rotation * joint.axis.into_inner(), *at);
                }
                count += 1;
            }
        });
        let tip = origin + rotation * self.tool_offset_m;
        let mut add = |joint: &ChainJoint, axis: Vector3<f64>, at: &Vector3<f64>| {
            let (dof, scale) = match joint.drive {
                Drive::Own { dof } => (dof, 1.0),
                Drive::Mimic {
                    dof, multiplier, ..
                } => (dof, multiplier),
                Drive::Held { .. } | Drive::Fixed => return,
            };
            let column = match joint.kind {
                JointKind::Prismatic => axis,
                _ => axis.cross(&(tip - at)),
            };
            if dof < jacobian.ncols() {
                let mut target = jacobian.column_mut(dof);
                target += column * scale;
            }
        };
        if count <= frames.len() {
            let driven = self
                .joints
                .iter()
                .filter(|j| matches!(j.drive, Drive::Own { .. } | Drive::Mimic { .. }));
            for (joint, (axis, at)) in driven.zip(&frames[..count]) {
                add(joint, *axis, at);
            }
        } else {
            self.walk(q, |joint, rotation, at| {
                add(joint, rotation * joint.axis.into_inner(), at);
            });
        }
        Point3::from(tip)
    }
}
