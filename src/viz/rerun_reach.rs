//! Rerun logging of a reach table (`log --reach` / `log --urdf`): the table
//! as a text document at [`REACH_PATH`], and per subject and model the
//! mapped targets the robot does not reach, drawn apart in the subject's
//! views at `subject/<id>/reach/<model>/outside` (static, the model's
//! colour, larger than the paths' points).

use rerun::RecordingStream;
use rerun::components::Radius;

use super::entities::SUBJECTS_PATH;
use super::palette;
use super::rerun::{LogError, colour};
use super::rerun_position::RerunPosition;
use crate::reach::{OutsideTargets, ReachTable, reach_text};

/// The reach table's text document.
pub const REACH_PATH: &str = "study/reach";
/// Under each subject: the targets out of reach per model.
pub const REACH: &str = "reach";

/// Logs `table` and each subject's targets out of reach.
pub fn log_reach<P: RerunPosition>(
    rec: &RecordingStream,
    table: &ReachTable,
    outside: &[OutsideTargets<P>],
) -> Result<(), LogError> {
    rec.log_static(REACH_PATH, &rerun::TextDocument::new(reach_text(table)))?;
    for cell in outside {
        let Some(subject) = table.subjects.get(cell.subject) else {
            continue;
        };
        rec.log_static(
            format!(
                "{SUBJECTS_PATH}/{subject}/{REACH}/{}/outside",
                cell.model.name()
            ),
            &P::points(
                cell.targets_m.clone(),
                colour(palette::model_colour(cell.model)),
                Radius::new_ui_points(3.0),
            ),
        )?;
    }
    Ok(())
}
