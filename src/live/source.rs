//! Where a study comes from and the dimension it is fitted in: what the
//! window's panel and the served workbench both choose.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// Where the study comes from.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum StudySource {
    /// The built-in synthetic study (9 subjects × 14 recordings).
    #[default]
    Demo,
    /// A folder of session files.
    Folder(PathBuf),
}

impl StudySource {
    pub fn label(&self) -> String {
        match self {
            StudySource::Demo => "built-in demo study".to_owned(),
            StudySource::Folder(dir) => dir.display().to_string(),
        }
    }
}

/// The dimension a study is fitted in (docs/design.md §2.1): the paper's plane,
/// or space with the z the sessions carry.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum StudyDims {
    #[default]
    Planar,
    Spatial,
}

impl StudyDims {
    pub const ALL: [StudyDims; 2] = [StudyDims::Planar, StudyDims::Spatial];

    /// 2 or 3.
    pub fn number(self) -> u8 {
        match self {
            StudyDims::Planar => 2,
            StudyDims::Spatial => 3,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            StudyDims::Planar => "2-D (the paper)",
            StudyDims::Spatial => "3-D",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            StudyDims::Planar => "The paper's planar mappings: x and y of every session, z ignored",
            StudyDims::Spatial => {
                "The mappings in space (docs/design.md §2.1) with the z the sessions carry; \
                 the demo becomes the 3-D PR2 study"
            }
        }
    }
}
