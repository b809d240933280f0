//! What a warpbench Rerun stream holds and what its views show: the entity
//! paths, the timeline and the view selection. The logger
//! (`super::rerun`) writes these paths and the blueprint
//! (`super::blueprint`) lays views over them; both take them from here.
//!
//! Entities (one timeline, [`TIMELINE`], in seconds of robot time `k/120`):
//! - `subject/<id>/<recording>/robot`, `…/human_raw`, `…/human_mapped/<model>`:
//!   the whole path as a static LineStrips2D and a Points2D cursor over time;
//! - `subject/<id>/<recording>/error/<model>`: Scalars over time, the per-pair
//!   distance after centring (eval::metric), styled by a static SeriesLines;
//! - `subject/<id>/warp/<model>`: the subject's warp of the workspace grid
//!   (mapping fitted to all its recordings combined), `…/warp/original` the
//!   unwarped grid, faint; all static;
//! - `study/errors`: the validation table as a markdown TextDocument.
//!
//! A static flip `diag(1, −1)` on `subject` makes the chest's forward
//! direction point up in Rerun's 2D views (which draw +y downwards).

use crate::fit::Model;
use crate::study::{Study, Subject};

/// Application id of every recording warpbench writes or streams.
pub const APPLICATION_ID: &str = "warpbench";
/// The one timeline: seconds of robot time after resampling (`k/120`).
pub const TIMELINE: &str = "time";
/// The validation table.
pub const ERRORS_PATH: &str = "study/errors";
/// The root of every subject's entities (carries the axis flip).
pub const SUBJECTS_PATH: &str = "subject";
/// The unwarped grid under each subject's warps.
pub const ORIGINAL_GRID: &str = "original";

/// A recording's leaves: the robot's path, the raw and the mapped human
/// paths (`human_mapped/<model>`), the per-pair errors (`error/<model>`).
pub const ROBOT: &str = "robot";
pub const HUMAN_RAW: &str = "human_raw";
pub const HUMAN_MAPPED: &str = "human_mapped";
pub const ERROR: &str = "error";
/// A teleoperation replay's leaves (under `teleop/<recording>`): the
/// mimicked path, and per model its arm and the tracking error.
pub const ROBOT_PATH: &str = "robot_path";
pub const TRACKING_ERROR: &str = "tracking_error";
/// A task block's leaves (under `task/<block>`): the ring, the current
/// target, the robot's and the operator's hand ([`ROBOT`], [`HAND`]), each
/// trial's path and endpoint.
pub const RING: &str = "ring";
pub const HAND: &str = "hand";
pub const TARGET: &str = "target";
pub const TRIAL_PATH: &str = "trial_path";
pub const ENDPOINT: &str = "endpoint";

/// `subject/<id>/<recording>`.
pub fn recording_path(subject: &str, recording: &str) -> String {
    format!("{SUBJECTS_PATH}/{subject}/{recording}")
}

/// `subject/<id>/warp`.
pub fn warp_path(subject: &str) -> String {
    format!("{SUBJECTS_PATH}/{subject}/warp")
}

/// The tab that opens in front on the right.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FrontTab {
    /// Table I: the subject's four warps.
    #[default]
    TableI,
    /// Figs. 9–11: the model's warps of every subject.
    Subjects,
    /// The validation table.
    Validation,
}

impl FrontTab {
    pub const ALL: [FrontTab; 3] = [FrontTab::TableI, FrontTab::Subjects, FrontTab::Validation];

    /// The name on the command line (`--view`).
    pub fn name(self) -> &'static str {
        match self {
            FrontTab::TableI => "table-i",
            FrontTab::Subjects => "subjects",
            FrontTab::Validation => "validation",
        }
    }

    /// What the tab shows, for help texts.
    pub fn description(self) -> &'static str {
        match self {
            FrontTab::TableI => "Table I: the subject's four warps",
            FrontTab::Subjects => "Figs. 9–11: the model's warps of every subject",
            FrontTab::Validation => "the validation table",
        }
    }
}

/// What the views show: one recording, one subject's four warps, one model's
/// warps of all subjects.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ViewSelection {
    pub subject: String,
    pub recording: String,
    pub model: Model,
    /// Every subject, for the small multiples.
    pub subjects: Vec<String>,
    pub front: FrontTab,
}

impl ViewSelection {
    /// The view a study opens on: `subject`'s first recording, the variable
    /// similarity for the all-subjects grids, Table I in front.
    pub fn opening<P>(study: &Study<P>, subject: &Subject<P>) -> Self {
        Self {
            subject: subject.id.clone(),
            recording: subject
                .recordings
                .first()
                .map(|r| r.name.clone())
                .unwrap_or_default(),
            model: Model::VariableSimilarity,
            subjects: study.subjects.iter().map(|s| s.id.clone()).collect(),
            front: FrontTab::default(),
        }
    }
}
