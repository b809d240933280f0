//! The study's frame on a robot from its description: the frame the
//! study's robot paths are in (X right, Y forward, Z up, as the shoulder
//! frame of the human side), placed at the first joint that moves the tip.
//! A URDF base follows ROS REP 103 (x forward, y left, z up), so a point
//! turns a quarter about z: `p_study = R_z(90°)·(p_base − o)`, i.e.
//! `(x, y, z) ↦ (−(y − o_y), x − o_x, z − o_z)`. In a planar study the
//! plane is the base's horizontal plane through `o` (`z_study = 0`).

use nalgebra::Vector3;

use super::chain::{ChainJoint, Drive};
use crate::fit::{Point, Point3};

/// The study frame's origin in the base frame; its axes are the base's
/// turned a quarter about z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StudyFrame {
    /// The first joint that moves the tip, in the base frame, metres.
    pub origin_base_m: Vector3<f64>,
}

impl StudyFrame {
    /// The frame at the first moving joint of `joints` (its origin does not
    /// depend on any joint value: only fixed joints come before it).
    pub fn of_joints(joints: &[ChainJoint]) -> Self {
        let mut rotation = nalgebra::Rotation3::identity();
        let mut origin = Vector3::zeros();
        for joint in joints {
            origin += rotation * joint.origin_m;
            rotation *= joint.origin_rotation;
            if joint.kind.moves() && !matches!(joint.drive, Drive::Held { .. }) {
                break;
            }
        }
        Self {
            origin_base_m: origin,
        }
    }

    /// A base-frame point in the study frame.
    pub fn to_study(&self, p_base: Point3) -> Point3 {
        let d = p_base.coords - self.origin_base_m;
        Point3::new(-d.y, d.x, d.z)
    }

    /// A study-frame point in the base frame.
    pub fn to_base(&self, p_study: Point3) -> Point3 {
        Point3::from(self.origin_base_m + Vector3::new(p_study.y, -p_study.x, p_study.z))
    }

    /// A study-frame direction in the base frame.
    pub fn direction_to_base(&self, v_study: Vector3<f64>) -> Vector3<f64> {
        Vector3::new(v_study.y, -v_study.x, v_study.z)
    }

    /// A point of the planar study in the base frame: on the plane `z_study = 0`.
    pub fn planar_to_base(&self, p: Point) -> Point3 {
        self.to_base(Point3::new(p.x, p.y, 0.0))
    }

    /// A base-frame point projected onto the planar study's plane.
    pub fn to_planar(&self, p_base: Point3) -> Point {
        let p = self.to_study(p_base);
        Point::new(p.x, p.y)
    }
}
