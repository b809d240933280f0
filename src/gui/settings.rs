//! The control panel's settings: what the user chose, persisted across
//! restarts with eframe's storage (every field `#[serde(default)]`, so an
//! older or partial saved state still loads).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::eval::Test;
use crate::fit::{self, Model};
use crate::viz::figures::{FigureName, Format};

pub use crate::fit::Dims;
pub use crate::live::source::StudySource;

/// The panel's tab: the analysis (fits, validation, exports) or the
/// teleoperation preview.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PanelTab {
    #[default]
    Analyse,
    Teleoperate,
}

impl PanelTab {
    pub const ALL: [PanelTab; 2] = [PanelTab::Analyse, PanelTab::Teleoperate];

    /// The tab's name on the command line (`gui --tab`).
    pub fn name(self) -> &'static str {
        match self {
            PanelTab::Analyse => "analyse",
            PanelTab::Teleoperate => "teleoperate",
        }
    }

    /// The tab's label.
    pub fn label(self) -> &'static str {
        match self {
            PanelTab::Analyse => "Analyse",
            PanelTab::Teleoperate => "Teleoperate",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            PanelTab::Analyse => "The four mappings, their validation and the figures",
            PanelTab::Teleoperate => {
                "The pointer is the subject's hand: the chosen mapping drives the simulated PR2 arm"
            }
        }
    }
}

/// Which figure "Export figure…" writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum FigureChoice {
    /// The figure of what the window shows: Figs. 5–8 of the chosen
    /// training split, for the chosen recording.
    #[default]
    MatchingView,
    Figure(FigureName),
}

impl FigureChoice {
    /// The figure this choice exports under `settings`.
    pub fn figure(self, settings: &Settings) -> FigureName {
        match self {
            FigureChoice::MatchingView => FigureName::of_test(settings.test),
            FigureChoice::Figure(figure) => figure,
        }
    }
}

pub use crate::live::refit::{SEGMENT_RANGE_S, TRIM_END_RANGE_S, TRIM_START_RANGE_S};
/// How many recent folders are remembered.
pub const RECENT_FOLDERS: usize = 8;

/// Everything the panel controls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    pub source: StudySource,
    /// 2-D or 3-D: the study is loaded and fitted in this dimension.
    pub dims: Dims,
    pub recent_folders: Vec<PathBuf>,
    /// Selected subject id and recording name (kept when they exist in a newly loaded study).
    pub subject: String,
    pub recording: String,
    pub model: Model,
    #[serde(with = "test_number")]
    pub test: Test,
    pub segment_s: f64,
    pub trim_start_s: f64,
    pub trim_end_s: f64,
    /// Recordings too short for the trims lose 10 % at each end instead
    /// (the auto trim rule); off: the trims for every recording.
    pub trim_auto: bool,
    /// Translate the centres together before measuring (docs/design.md §2).
    pub centred: bool,
    /// Bootstrap the subjects' mappings: node ellipses over the warps,
    /// parameter intervals and the "is the warp real?" verdict in the panel.
    pub uncertainty: bool,
    /// "Export figure…": which figure, in which format, into which folder.
    pub figure: FigureChoice,
    pub figure_format: Format,
    pub figure_folder: PathBuf,
    /// The panel's tab.
    pub tab: PanelTab,
    /// The arm the Teleoperate tab drives: `None` the built-in PR2.
    pub robot: Option<RobotSetting>,
    /// The arms chosen before, latest first (at most [`RECENT_FOLDERS`]).
    pub recent_robots: Vec<RobotSetting>,
}

/// An arm from its URDF as the chooser remembers it: the description and
/// the chain's ends (none: the defaults `robot` takes).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct RobotSetting {
    pub urdf: PathBuf,
    pub base_link: Option<String>,
    pub tip_link: Option<String>,
}

impl RobotSetting {
    /// The chain it names, read now; the error names the file and the problem.
    pub fn load(&self) -> Result<crate::robot::choice::Robot, String> {
        let spec = crate::robot::urdf::ChainSpec {
            base_link: self.base_link.clone(),
            tip_link: self.tip_link.clone(),
            ..Default::default()
        };
        crate::io::urdf::load_chain(&self.urdf, &spec)
            .map(|chain| crate::robot::choice::Robot::Chain(std::sync::Arc::new(chain)))
            .map_err(|e| e.to_string())
    }

    /// "so101_new_calib.urdf" or "pr2.urdf (torso_lift_link → r_wrist_roll_link)".
    pub fn label(&self) -> String {
        let file = self.urdf.file_name().map_or_else(
            || self.urdf.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        );
        match (&self.base_link, &self.tip_link) {
            (None, None) => file,
            (base, tip) => format!(
                "{file} ({} → {})",
                base.as_deref().unwrap_or("root"),
                tip.as_deref().unwrap_or("tip")
            ),
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            source: StudySource::Demo,
            dims: Dims::Planar,
            recent_folders: Vec::new(),
            subject: String::new(),
            recording: String::new(),
            model: Model::VariableSimilarity,
            test: Test::OtherRecordings,
            segment_s: fit::DEFAULT_SEGMENT_S,
            trim_start_s: crate::prep::PrepOptions::default().trim_start_s,
            trim_end_s: crate::prep::PrepOptions::default().trim_end_s,
            trim_auto: false,
            centred: true,
            uncertainty: false,
            figure: FigureChoice::MatchingView,
            figure_format: Format::Pdf,
            figure_folder: PathBuf::from("figures"),
            tab: PanelTab::Analyse,
            robot: None,
            recent_robots: Vec::new(),
        }
    }
}

impl Settings {
    /// The pre-processing a load uses: the paper's, with the panel's trims and rule.
    pub fn prep_options(&self) -> crate::prep::PrepOptions {
        crate::prep::PrepOptions::with_trims(self.trim_start_s, self.trim_end_s)
            .with_rule(self.trim_rule())
    }

    /// The trim rule of the "Trims that fit short recordings" box.
    pub fn trim_rule(&self) -> crate::prep::TrimRule {
        if self.trim_auto {
            crate::prep::TrimRule::Auto
        } else {
            crate::prep::TrimRule::Fixed
        }
    }

    /// Drives `robot` from now on and puts it first in the recent arms (once).
    pub fn remember_robot(&mut self, robot: RobotSetting) {
        self.recent_robots.retain(|r| r != &robot);
        self.recent_robots.insert(0, robot.clone());
        self.recent_robots.truncate(RECENT_FOLDERS);
        self.robot = Some(robot);
    }

    /// Puts `dir` first in the recent folders (once), keeping at most [`RECENT_FOLDERS`].
    pub fn remember_folder(&mut self, dir: PathBuf) {
        self.recent_folders.retain(|d| d != &dir);
        self.recent_folders.insert(0, dir);
        self.recent_folders.truncate(RECENT_FOLDERS);
    }
}

/// Tests are stored by their number (1–4).
mod test_number {
    use super::Test;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(test: &Test, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(test.number())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Test, D::Error> {
        let n = u8::deserialize(d)?;
        Test::ALL
            .into_iter()
            .find(|t| t.number() == n)
            .ok_or_else(|| serde::de::Error::custom(format!("no test {n}")))
    }
}
