//! Where a study comes from: what the window's panel and the served
//! workbench both choose.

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
