//! A simulated task study end to end, as `task` and the Python package run
//! it: the chosen subjects' mappings trained as a validation test trains
//! them, the simulated operator driving each through the ring task
//! ([`super::run_study`]), every block scored, and the `task --json` report.

use std::collections::BTreeMap;

use serde::Serialize;

use super::compare::{self, Comparison, MeanSe};
use super::{BlockScore, OperatorParams, TaskBlock, TaskError, TaskSpec, TaskStudyOptions};
use crate::eval::{StudyStats, Test, ValidationError};
use crate::fit::{self, Model};
use crate::sim::SubjectParams;
use crate::study::Study;

/// What a simulated task study runs: the design, the test that trains the
/// mappings, the models, `subject` (an id or `all`), the seed, the
/// variable similarity's segment, the arm and the rings' centre.
pub struct TaskRequest<'a> {
    pub spec: TaskSpec,
    pub test: Test,
    pub models: Vec<Model>,
    pub subject: &'a str,
    pub seed: u64,
    pub segment_s: f64,
    pub robot: crate::robot::choice::Robot,
    pub centre_m: Option<fit::Point>,
}

/// A simulated task study: its blocks, the subjects' true parameters if the
/// study had them, the options it ran with.
pub struct SimulatedTask {
    pub blocks: Vec<TaskBlock>,
    pub truth: Option<Vec<SubjectParams>>,
    pub options: TaskStudyOptions,
    /// Some subject's rings were placed away from its robot centre.
    pub rings_moved: bool,
}

/// Why a task study did not run.
#[derive(Debug, thiserror::Error)]
pub enum TaskRunError {
    #[error(transparent)]
    Task(Box<TaskError>),
    #[error("segment: {0}")]
    Segment(fit::FitError),
    #[error("subject {subject}: no such subject (subjects: {known})")]
    UnknownSubject { subject: String, known: String },
    #[error(transparent)]
    Fit(#[from] ValidationError),
    #[error("{0}")]
    Model(#[from] fit::UnknownModel),
    #[error("subject {subject}, {model} mapping: {error}")]
    Score {
        subject: String,
        model: String,
        error: Box<TaskError>,
    },
    #[error("no task sessions to score")]
    NoBlocks,
    #[error(
        "{name}: its task design differs from {first}'s: blocks compared together share one design"
    )]
    DesignDiffers { name: String, first: String },
    #[error("{name}: a second block of subject {subject} through the {model} mapping")]
    SecondBlock {
        name: String,
        subject: String,
        model: String,
    },
}

/// Runs the simulated operator on `study` as `request` says, each mapping
/// trained as its test trains it; `truth` the subjects' true parameters
/// (the demo's, a simulated study's), else the operator's correspondence
/// comes from held-out recordings.
pub fn simulate(
    study: &Study,
    truth: Option<Vec<SubjectParams>>,
    request: TaskRequest<'_>,
) -> Result<SimulatedTask, TaskRunError> {
    let TaskRequest {
        spec,
        test,
        models,
        subject,
        seed,
        segment_s,
        robot,
        centre_m,
    } = request;
    spec.check().map_err(|e| TaskRunError::Task(Box::new(e)))?;
    let n = fit::segment_samples(segment_s).map_err(TaskRunError::Segment)?;
    let subjects: Vec<usize> = if subject == "all" {
        (0..study.subjects.len()).collect()
    } else {
        match study.subjects.iter().position(|s| s.id == subject) {
            Some(s) => vec![s],
            None => {
                return Err(TaskRunError::UnknownSubject {
                    subject: subject.to_owned(),
                    known: study.subject_ids(),
                });
            }
        }
    };
    let stats = StudyStats::new(study, n)?;
    let options = TaskStudyOptions {
        spec,
        test,
        models,
        subjects,
        seed,
        params: OperatorParams::default(),
        robot,
        centre_m,
    };
    let blocks = super::run_study(study, &stats, truth.as_deref(), &options)
        .map_err(|e| TaskRunError::Task(Box::new(e)))?;
    let rings_moved = options.centre_m.is_none()
        && blocks.iter().any(|b| {
            study
                .subjects
                .iter()
                .position(|s| s.id == b.meta.subject)
                .is_some_and(|s| {
                    let c = super::plan::robot_centre(study, s);
                    [c.x, c.y] != b.meta.centre_m
                })
        });
    Ok(SimulatedTask {
        blocks,
        truth,
        options,
        rings_moved,
    })
}

/// Every block scored, keyed by subject and mapping.
pub fn score_blocks(
    blocks: &[TaskBlock],
    keep_trials: bool,
) -> Result<BTreeMap<String, BTreeMap<Model, BlockScore>>, TaskRunError> {
    let mut out: BTreeMap<String, BTreeMap<Model, BlockScore>> = BTreeMap::new();
    for block in blocks {
        let model: Model = block.meta.model.parse()?;
        let score =
            super::score::score_block(block, keep_trials).map_err(|error| TaskRunError::Score {
                subject: block.meta.subject.clone(),
                model: block.meta.model.clone(),
                error: Box::new(error),
            })?;
        out.entry(block.meta.subject.clone())
            .or_default()
            .insert(model, score);
    }
    Ok(out)
}

/// Recorded blocks scored together (`task --report`): their one design,
/// who operated ("mixed" for several kinds), the test that trained every
/// mapping (when they agree) and each block's score.
pub struct RecordedTask {
    pub spec: TaskSpec,
    pub operator: &'static str,
    pub test: Option<Test>,
    pub scores: BTreeMap<String, BTreeMap<Model, BlockScore>>,
}

impl RecordedTask {
    /// `task --report --json`.
    pub fn report(&self) -> TaskReport<'_> {
        TaskReport::new(&self.spec, self.operator, None, self.test, &self.scores)
    }
}

/// `blocks` (each named by `names[i]`, its file) scored together: one
/// design for all, at most one block per subject and mapping; with
/// `keep_trials` every trial under its condition.
pub fn score_recorded(
    names: &[String],
    blocks: &[TaskBlock],
    keep_trials: bool,
) -> Result<RecordedTask, TaskRunError> {
    let (Some(first), Some(first_name)) = (blocks.first(), names.first()) else {
        return Err(TaskRunError::NoBlocks);
    };
    let spec = first.meta.spec.clone();
    if let Some((name, _)) = names.iter().zip(blocks).find(|(_, b)| b.meta.spec != spec) {
        return Err(TaskRunError::DesignDiffers {
            name: name.clone(),
            first: first_name.clone(),
        });
    }
    let mut seen = std::collections::BTreeSet::new();
    for (name, block) in names.iter().zip(blocks) {
        if !seen.insert((block.meta.subject.as_str(), block.meta.model.as_str())) {
            return Err(TaskRunError::SecondBlock {
                name: name.clone(),
                subject: block.meta.subject.clone(),
                model: block.meta.model.clone(),
            });
        }
    }
    let scores = score_blocks(blocks, keep_trials)?;
    let operators: std::collections::BTreeSet<&str> =
        blocks.iter().map(|b| b.meta.operator.name()).collect();
    let operator = if operators.len() == 1 {
        first.meta.operator.name()
    } else {
        "mixed"
    };
    let tests: std::collections::BTreeSet<Option<u8>> =
        blocks.iter().map(|b| b.meta.test).collect();
    let test = if tests.len() == 1 {
        first.meta.test.and_then(Test::from_number)
    } else {
        None
    };
    Ok(RecordedTask {
        spec,
        operator,
        test,
        scores,
    })
}

/// The design as the JSON reports it.
#[derive(Serialize)]
pub struct TaskJson<'a> {
    pub targets: usize,
    pub amplitudes_m: &'a [f64],
    pub widths_m: &'a [f64],
    pub dwell_s: f64,
    pub timeout_s: f64,
}

impl<'a> TaskJson<'a> {
    pub fn of(spec: &'a TaskSpec) -> Self {
        Self {
            targets: spec.targets,
            amplitudes_m: &spec.amplitudes_m,
            widths_m: &spec.widths_m,
            dwell_s: spec.dwell_s,
            timeout_s: spec.timeout_s,
        }
    }
}

/// The simulated operator: its parameters and where its correspondence came from.
#[derive(Serialize)]
pub struct OperatorModelJson {
    pub correspondence: &'static str,
    pub seed: u64,
    /// The arm driven.
    pub robot: String,
    /// Each subject's rings' centre, metres (robot frame).
    pub ring_centres_m: BTreeMap<String, [f64; 2]>,
    #[serde(flatten)]
    pub params: OperatorParams,
}

impl OperatorModelJson {
    /// The operator of the simulated task `run` with `seed`.
    pub fn of(run: &SimulatedTask, seed: u64) -> Self {
        Self {
            correspondence: if run.truth.is_some() {
                "truth"
            } else {
                "held_out_variable_similarity"
            },
            seed,
            robot: crate::robot::reach_check::ReachCheck::<fit::Point>::robot_name(
                &run.options.robot,
            ),
            ring_centres_m: run
                .blocks
                .iter()
                .map(|b| (b.meta.subject.clone(), b.meta.centre_m))
                .collect(),
            params: run.options.params,
        }
    }
}

/// `task --json`.
#[derive(Serialize)]
pub struct TaskReport<'a> {
    pub task: TaskJson<'a>,
    pub operator: &'a str,
    /// The simulated operator's parameters and where its `g` came from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub operator_model: Option<OperatorModelJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub test: Option<u8>,
    pub subjects: &'a BTreeMap<String, BTreeMap<Model, BlockScore>>,
    /// Per measure and mapping: the mean ± s.e. over subjects.
    pub summary: BTreeMap<&'static str, BTreeMap<&'static str, MeanSe>>,
    pub anova: BTreeMap<&'static str, Comparison>,
}

impl<'a> TaskReport<'a> {
    /// The report of `scores`, with their summary and comparisons.
    pub fn new(
        spec: &'a TaskSpec,
        operator: &'a str,
        operator_model: Option<OperatorModelJson>,
        test: Option<Test>,
        scores: &'a BTreeMap<String, BTreeMap<Model, BlockScore>>,
    ) -> Self {
        Self {
            task: TaskJson::of(spec),
            operator,
            operator_model,
            test: test.map(Test::number),
            subjects: scores,
            summary: compare::summarise(scores),
            anova: compare::compare_all(scores),
        }
    }
}
