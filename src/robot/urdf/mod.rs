//! Any arm from its URDF: a serial chain picked out of the robot's
//! description ([`chain`]), its forward kinematics and position Jacobian
//! ([`kinematics`]), damped-least-squares inverse kinematics within the
//! joint limits ([`ik`]), the limit a target lies past ([`reach`]), the
//! study's frame on the robot ([`study_frame`]) and the sampled reachable
//! workspace ([`workspace`]). Pure: the description comes in parsed
//! (`urdf_rs::Robot`); `io::urdf` reads the file.
//!
//! The chain (docs/design.md, "Robots from their description"): joint `i`
//! has its fixed origin `T_i` (xyz, then roll-pitch-yaw as URDF's fixed-axis
//! X-Y-Z), its unit axis `a_i` and value `q_i`;
//! `T_base→tip(q) = Π_i T_i · R(a_i, q_i)` (revolute, continuous) or
//! `· Tr(a_i·q_i)` (prismatic); fixed joints contribute `T_i` alone; a
//! mimic joint takes `m·q_leader + offset`.

pub mod chain;
pub mod ik;
pub mod kinematics;
pub mod reach;
pub mod study_frame;
pub mod workspace;

pub use chain::{Chain, ChainError, ChainJoint, ChainSpec, Dof, Drive, JointKind};
pub use ik::{IkOptions, IkSolution};
pub use reach::{ChainReachLimit, ReachOutcome};
pub use study_frame::StudyFrame;
pub use workspace::Workspace;
