//! The reach of a whole study: each subject's own mappings fitted (as
//! `validate` fits them), then their mapped targets checked on the robot.

use crate::eval::protocol::StudyStats;
use crate::eval::{EvalSpace, ValidationError};
use crate::robot::reach_check::{BuiltinPr2, ReachCheck};
use crate::robot::urdf::Chain;
use crate::study::Study;

use super::{OutsideTargets, ReachTable, reach_table_and_outside};

/// A study's reach: the table and, per subject and model, the targets out of reach.
pub type StudyReach<P> = (ReachTable, Vec<OutsideTargets<P>>);

/// The reach of each subject's own mappings (fitted with `segment_samples`)
/// on the built-in PR2 (`robot` `None`) or a chain: the table and the
/// targets out of reach.
pub fn study_reach<S: EvalSpace>(
    study: &Study<S::Point>,
    segment_samples: usize,
    allow_reflection: bool,
    robot: Option<&Chain>,
) -> Result<StudyReach<S::Point>, ValidationError>
where
    BuiltinPr2: ReachCheck<S::Point>,
    Chain: ReachCheck<S::Point>,
{
    let stats = StudyStats::<S>::of_study(study, segment_samples)?;
    let mappings: Vec<_> = crate::eval::subject_mappings::<S>(study, &stats, allow_reflection)?
        .into_iter()
        .map(Result::ok)
        .collect();
    let check: &dyn ReachCheck<S::Point> = match robot {
        Some(chain) => chain,
        None => &BuiltinPr2,
    };
    Ok(reach_table_and_outside::<S>(study, &mappings, check))
}
