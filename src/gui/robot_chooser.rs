//! The Teleoperate tab's robot chooser: the built-in PR2, an arm from its
//! URDF (the file, and optionally the chain's base and tip links), or one
//! chosen before (remembered in the settings with the recent folders). A
//! description that cannot be used is shown, and the arm driven stays.

use std::path::PathBuf;

use egui::RichText;

use super::settings::{RobotSetting, Settings};
use crate::robot::choice::Robot;

/// The chooser's text fields and its last message.
#[derive(Debug, Default)]
pub struct RobotChooser {
    urdf_text: String,
    base_text: String,
    tip_text: String,
    /// The last load's error.
    pub error: Option<String>,
}

/// What the user asked for.
enum Choice {
    BuiltIn,
    Arm(RobotSetting),
}

impl RobotChooser {
    /// Draws the chooser for `current`; gives the robot newly chosen (the
    /// settings remember it), or `None`.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        settings: &mut Settings,
        current: &Robot,
    ) -> Option<Robot> {
        let mut choice = None;
        let selected = match (current, &settings.robot) {
            (Robot::BuiltinPr2, _) => "the built-in PR2".to_owned(),
            (Robot::Chain(_), Some(setting)) => setting.label(),
            (Robot::Chain(chain), None) => chain.chain_name(),
        };
        egui::ComboBox::from_label("Robot")
            .selected_text(selected)
            .show_ui(ui, |ui| {
                if ui
                    .selectable_label(matches!(current, Robot::BuiltinPr2), "the built-in PR2")
                    .clicked()
                {
                    choice = Some(Choice::BuiltIn);
                }
                for recent in &settings.recent_robots {
                    let on = settings.robot.as_ref() == Some(recent)
                        && matches!(current, Robot::Chain(_));
                    if ui
                        .selectable_label(on, recent.label())
                        .on_hover_text(recent.urdf.display().to_string())
                        .clicked()
                    {
                        choice = Some(Choice::Arm(recent.clone()));
                    }
                }
            });
        ui.collapsing("An arm from its URDF…", |ui| {
            ui.add(
                egui::TextEdit::singleline(&mut self.urdf_text)
                    .hint_text("path/to/robot.urdf")
                    .desired_width(f32::INFINITY),
            );
            ui.horizontal(|ui| {
                ui.add(
                    egui::TextEdit::singleline(&mut self.base_text)
                        .hint_text("base link (root)")
                        .desired_width(110.0),
                );
                ui.add(
                    egui::TextEdit::singleline(&mut self.tip_text)
                        .hint_text("tip link (longest)")
                        .desired_width(110.0),
                );
            });
            if ui
                .add_enabled(
                    !self.urdf_text.trim().is_empty(),
                    egui::Button::new("Drive this arm"),
                )
                .clicked()
            {
                let link = |text: &str| Some(text.trim().to_owned()).filter(|t| !t.is_empty());
                choice = Some(Choice::Arm(RobotSetting {
                    urdf: PathBuf::from(self.urdf_text.trim()),
                    base_link: link(&self.base_text),
                    tip_link: link(&self.tip_text),
                }));
            }
        });
        if let Some(error) = &self.error {
            ui.label(RichText::new(error).color(super::ERROR_RED).small());
        }
        match choice? {
            Choice::BuiltIn => {
                self.error = None;
                settings.robot = None;
                Some(Robot::BuiltinPr2)
            }
            Choice::Arm(setting) => match setting.load() {
                Ok(robot) => {
                    self.error = None;
                    settings.remember_robot(setting);
                    Some(robot)
                }
                Err(error) => {
                    self.error = Some(error);
                    None
                }
            },
        }
    }
}
