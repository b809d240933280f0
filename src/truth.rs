//! A known warp to measure fits against: the true human → robot mapping of a
//! subject sampled on a lattice. The simulator writes it (`truth.json`), the
//! evaluation reads it ([`crate::eval::recovery`]); neither depends on the
//! other.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::fit::{Point, Position};

/// One subject's true warp: lattice points and their images, metres, as
/// coordinate arrays (`[x, y]`, or `[x, y, z]` in space).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound(
    serialize = "P::Array: Serialize",
    deserialize = "P::Array: Deserialize<'de>"
))]
pub struct TrueWarp<P: Position = Point> {
    /// Lattice points of the workspace, human frame, metres.
    pub human_m: Vec<P::Array>,
    /// Their images under the true mapping, robot frame, metres.
    pub robot_m: Vec<P::Array>,
}

impl<P: Position> TrueWarp<P> {
    /// The lattice points and their images, as positions.
    pub fn point_pairs(&self) -> impl Iterator<Item = (P, P)> + '_ {
        self.human_m
            .iter()
            .zip(&self.robot_m)
            .map(|(h, r)| (P::from_array(*h), P::from_array(*r)))
    }
}

/// The true warps of a study's subjects, by subject id.
pub type TrueWarps<P = Point> = BTreeMap<String, TrueWarp<P>>;
