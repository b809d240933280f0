//! The dimension a study is fitted in, as a value chosen at run time (a
//! flag, the panel's radio, a saved setting); [`super::Planar`] and
//! [`super::Spatial`] are the same choice as types.

use serde::{Deserialize, Serialize};

/// The paper's plane, or space with the z the sessions carry (docs/design.md §2.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Dims {
    /// [`super::Planar`]: x and y of every session, z ignored.
    #[default]
    Planar,
    /// [`super::Spatial`]: the 3-D models.
    Spatial,
}

impl Dims {
    pub const ALL: [Dims; 2] = [Dims::Planar, Dims::Spatial];

    /// 2 or 3.
    pub fn number(self) -> u8 {
        match self {
            Dims::Planar => 2,
            Dims::Spatial => 3,
        }
    }

    /// The default variable-similarity segment length, seconds.
    pub fn default_segment_s(self) -> f64 {
        match self {
            Dims::Planar => super::DEFAULT_SEGMENT_S,
            Dims::Spatial => super::DEFAULT_SEGMENT_3D_S,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Dims::Planar => "2-D (the paper)",
            Dims::Spatial => "3-D",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            Dims::Planar => "The paper's planar mappings: x and y of every session, z ignored",
            Dims::Spatial => {
                "The mappings in space (docs/design.md §2.1) with the z the sessions carry; \
                 the demo becomes the 3-D PR2 study"
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_segments_follow_the_dimension() {
        assert_eq!(Dims::Planar.number(), 2);
        assert_eq!(Dims::Spatial.number(), 3);
        assert_eq!(
            Dims::Planar.default_segment_s(),
            super::super::DEFAULT_SEGMENT_S
        );
        assert_eq!(
            Dims::Spatial.default_segment_s(),
            super::super::DEFAULT_SEGMENT_3D_S
        );
    }
}
