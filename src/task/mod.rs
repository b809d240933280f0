//! Task studies: which mapping lets a person drive the robot best. The
//! ISO 9241-9 multidirectional tapping task in the robot's workspace
//! ([`ring`]), run through a subject's fitted mappings by a simulated
//! operator ([`operator`], aiming through the person's correspondence of
//! [`correspondence`], planned per validation test by [`plan`]) or recorded
//! from a person ([`block`]: what a task session holds), both run by
//! [`live`] (the sequence, selection by dwell, time-outs), scored after
//! Soukoreff & MacKenzie 2004 ([`score`]) and compared across subjects with
//! the paper's statistics ([`compare`]). Pure: no files, no clock; blocks
//! run in parallel (rayon), each a function of its own seed.

pub mod block;
pub mod compare;
pub mod correspondence;
pub mod live;
pub mod operator;
pub mod plan;
pub mod ring;
pub mod score;
pub mod study_run;

use rayon::prelude::*;

use crate::eval::{StudyStats, Test};
use crate::fit::{FitError, Model, Point};
use crate::robot::choice::Robot;
use crate::sim::SubjectParams;
use crate::study::Study;
pub use block::{BlockMeta, EventKind, OperatorKind, TaskBlock, TaskEvent, TimedPoint, Tlx};
pub use operator::OperatorParams;
pub use ring::{Condition, TaskSpec};
pub use score::{BlockScore, ConditionScore, FittsFit, Trial};

/// Default seed of the simulated operator.
pub const DEFAULT_SEED: u64 = 9241;

/// Why a task cannot be run or scored.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TaskError {
    #[error("task design: {0}")]
    BadSpec(String),
    #[error(
        "target {target} of the {amplitude_m} m ring, at ({:.3}, {:.3}) m, is not reachable: {limit}",
        position_m[0],
        position_m[1]
    )]
    Unreachable {
        target: usize,
        amplitude_m: f64,
        position_m: [f64; 2],
        /// The limit in the way, in words.
        limit: String,
    },
    #[error("the {stream} stream, sample {index}: {problem}")]
    BadStream {
        stream: &'static str,
        index: usize,
        problem: &'static str,
    },
    #[error("the block has no selections or time-outs (an empty block)")]
    EmptyBlock,
    #[error(
        "condition {condition}: {ended} of its {expected} trials ended (an interrupted block?)"
    )]
    IncompleteCondition {
        condition: usize,
        ended: usize,
        expected: usize,
    },
    #[error("condition {condition}, trial {trial}: {problem}")]
    BadEvent {
        condition: usize,
        trial: usize,
        problem: String,
    },
    #[error("condition {condition}, trial {trial}: ends at {time_s} s, outside the robot stream")]
    OutsideStream {
        condition: usize,
        trial: usize,
        time_s: f64,
    },
    #[error(
        "test 1 trains the mapping on everything the subject recorded, so nothing is left to model \
         the operator; without a truth (a simulated study's truth.json) choose test 2, 3 or 4"
    )]
    NoHeldOutSide,
    #[error(
        "subject {subject} has {recordings} recording(s); test 3 trains on some and models the \
         operator on the others: it needs at least 2 (--test 2 trains on a recording's first half \
         and models the operator on its second)"
    )]
    TooFewRecordings { subject: String, recordings: usize },
    #[error("test 4 trains on the other subjects: the study needs at least 2")]
    TooFewSubjects,
    #[error("subject {subject}: cannot fit {what}: {error}")]
    Fit {
        subject: String,
        what: String,
        error: FitError,
    },
    #[error(
        "subject {subject}: the operator's variable similarity is singular and cannot be inverted"
    )]
    SingularOperator { subject: String },
}

/// Which subjects and mappings, trained how, run with which design and seed.
#[derive(Clone, Debug)]
pub struct TaskStudyOptions {
    pub spec: TaskSpec,
    pub test: Test,
    pub models: Vec<Model>,
    /// Indices into the study's subjects.
    pub subjects: Vec<usize>,
    pub seed: u64,
    pub params: OperatorParams,
    /// The arm the operator drives.
    pub robot: Robot,
    /// The rings' centre for every subject, metres; `None`: each subject's
    /// robot centre, or the nearest centre where the arm reaches every
    /// target ([`ring::place_rings`]).
    pub centre_m: Option<Point>,
}

/// One block's seed: SplitMix64 of the study seed, the subject and the model,
/// so a block's noise does not depend on which others run.
pub fn block_seed(seed: u64, subject: usize, model: Model) -> u64 {
    let mut z = seed;
    for label in [subject as u64, model.index() as u64] {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15).wrapping_add(label);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

/// Runs the simulated operator for every chosen subject and mapping: the
/// blocks subject by subject, mappings in the options' order. `truth` holds
/// the study's synthetic subjects (matched by id) when it has them.
pub fn run_study(
    study: &Study,
    stats: &StudyStats,
    truth: Option<&[SubjectParams]>,
    options: &TaskStudyOptions,
) -> Result<Vec<TaskBlock>, TaskError> {
    options.spec.check()?;
    let mut plans = options
        .subjects
        .iter()
        .map(|&s| {
            let id = &study.subjects[s].id;
            let params = truth.and_then(|t| t.iter().find(|p| &p.id == id));
            plan::plan_subject(study, stats, options.test, s, &options.models, params)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let centres = plans
        .par_iter()
        .map(|plan| match options.centre_m {
            Some(centre_m) => {
                ring::check_reachable(&options.spec, centre_m, &options.robot).map(|()| centre_m)
            }
            None => ring::place_rings(&options.spec, plan.centre_m, &options.robot),
        })
        // In order, so that an error names the first subject that has one.
        .collect::<Vec<_>>();
    for (plan, centre) in plans.iter_mut().zip(centres) {
        plan.centre_m = centre?;
    }
    let jobs: Vec<(&plan::SubjectPlan, usize)> = plans
        .iter()
        .flat_map(|p| (0..p.mappings.len()).map(move |m| (p, m)))
        .collect();
    jobs.par_iter()
        .map(|&(plan, m)| {
            let mapping = plan.mappings[m];
            let meta = BlockMeta {
                subject: plan.id.clone(),
                mapping_json: mapping.to_json(),
                model: mapping.model().name().to_owned(),
                operator: OperatorKind::Simulated,
                seed: Some(block_seed(options.seed, plan.subject, mapping.model())),
                test: Some(options.test.number()),
                spec: options.spec.clone(),
                centre_m: [plan.centre_m.x, plan.centre_m.y],
                tlx: None,
            };
            operator::run_block(
                meta,
                &|h| mapping.apply(h),
                &plan.operator,
                &options.params,
                &options.robot,
            )
        })
        .collect()
}
