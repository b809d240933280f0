//! The robot: the PR2's right arm as the paper's study used it. Its planar
//! kinematics and joint limits ([`planar`]), the arm in space ([`spatial`]),
//! the joint controller both run under ([`controller`]) and the eight
//! motions of the paper's Fig. 3 ([`motions`]). Pure: the simulator, the
//! importer, the teleoperation loop, the task studies and the views take the
//! arm from here; [`choice::Robot`] picks it or an arm from its URDF
//! ([`urdf`]).

pub mod choice;
pub mod controller;
pub mod motions;
pub mod planar;
pub mod reach_check;
pub mod spatial;
pub mod urdf;
