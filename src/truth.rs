//! A known warp to measure fits against: the true human → robot mapping of a
//! subject sampled on a lattice. The simulator writes it (`truth.json`), the
//! evaluation reads it ([`crate::eval::recovery`]); neither depends on the
//! other.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// One subject's true warp: lattice points and their images, metres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrueWarp {
    /// Lattice points of the workspace, human frame, metres.
    pub human_m: Vec<[f64; 2]>,
    /// Their images under the true mapping, robot frame, metres.
    pub robot_m: Vec<[f64; 2]>,
}

/// The true warps of a study's subjects, by subject id.
pub type TrueWarps = BTreeMap<String, TrueWarp>;

/// One subject's true warp in 3-D (docs/design.md §2.1): lattice points and their images, metres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrueWarp3 {
    pub human_m: Vec<[f64; 3]>,
    pub robot_m: Vec<[f64; 3]>,
}

/// The 3-D true warps of a study's subjects, by subject id.
pub type TrueWarps3 = BTreeMap<String, TrueWarp3>;
