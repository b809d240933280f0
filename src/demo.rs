//! The built-in demo study: the simulator's study (2-D or 3-D) run in
//! memory and pre-processed as if read from a folder. The faces choose it
//! as a study source (`cli`, `live`); `io` knows nothing of the simulator.

use rayon::prelude::*;

use std::path::{Path, PathBuf};

use crate::fit::Dims;
use crate::io::study_folder::Loaded;
use crate::prep::{PrepError, PrepOptions, SamplePosition};
use crate::progress::{CpuClock, Progress};
use crate::sim::{self, SimOptions, StudySimulator};
use crate::study::{Recording, Study};
use crate::truth::TrueWarps;

/// The built-in demo study in space `S`: its simulator
/// ([`sim::Simulated`]) run in memory, pre-processed. `read_cpu` of the
/// result is the simulation's time.
pub fn demo_study<S: sim::Simulated>(
    sim_options: &SimOptions,
    prep: &PrepOptions,
    progress: &dyn Progress,
) -> Result<Loaded<S::Point>, PrepError>
where
    S::Point: SamplePosition,
{
    simulated_study(
        || S::Simulator::new(*sim_options),
        S::Simulator::plan,
        S::Simulator::recording,
        prep,
        progress,
    )
}

/// Makes the simulator (`new`), then simulates and pre-processes every
/// recording of its `plan`, in parallel.
fn simulated_study<P: SamplePosition, Sim: Sync>(
    new: impl FnOnce() -> Sim,
    plan: impl FnOnce(&Sim) -> Vec<sim::PlannedRecording>,
    recording: impl Fn(&Sim, &sim::PlannedRecording) -> crate::session::Session + Sync,
    prep: &PrepOptions,
    progress: &dyn Progress,
) -> Result<Loaded<P>, PrepError> {
    let simulate_clock = CpuClock::default();
    let simulator = simulate_clock.time(new);
    let plan = plan(&simulator);
    let prepare_clock = CpuClock::default();
    progress.start("simulating", plan.len() as u64);
    let recordings: Result<Vec<Recording<P>>, PrepError> = plan
        .par_iter()
        .map(|planned| {
            let session = simulate_clock.time(|| recording(&simulator, planned));
            let recording =
                prepare_clock.time(|| Recording::prepare(planned.name.clone(), &session, prep));
            progress.advance(1);
            recording
        })
        .collect();
    progress.finish();
    Ok(Loaded {
        study: Study::from_recordings(recordings?),
        skipped: Vec::new(),
        read_cpu: simulate_clock.total(),
        prepare_cpu: prepare_clock.total(),
        cache: Default::default(),
        cache_warning: None,
    })
}

/// A study's ground truth, if it has one, and why one there was not used.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyTruth<P: crate::fit::Position> {
    pub warps: Option<TrueWarps<P>>,
    /// E.g. "…/truth.json is the truth of a 3-D study; its recovery needs --dims 3".
    pub note: Option<String>,
}

/// A study folder's `truth.json` that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum TruthFileError {
    #[error("{}: cannot read", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: not a warpbench {kind}truth file", path.display())]
    NotATruthFile {
        path: PathBuf,
        kind: &'static str,
        source: serde_json::Error,
    },
}

/// The ground truth of a simulated study in space `S`: `truth.json` in the
/// study folder `dir` (none, with a note, when it is the other dimension's),
/// or, without a folder, the built-in demo study's own.
pub fn study_truth<S: sim::Simulated>(
    dir: Option<&Path>,
) -> Result<StudyTruth<S::Point>, TruthFileError> {
    let Some(dir) = dir else {
        let truth = S::Simulator::truth(&SimOptions::default());
        return Ok(StudyTruth {
            warps: Some(S::Simulator::warps(&truth)),
            note: None,
        });
    };
    let none = |note: Option<String>| Ok(StudyTruth { warps: None, note });
    let path = dir.join("truth.json");
    if !path.is_file() {
        return none(None);
    }
    let text = std::fs::read_to_string(&path).map_err(|source| TruthFileError::Read {
        path: path.clone(),
        source,
    })?;
    let spatial_truth = truth_dims(&text) == Some(3);
    match S::DIMENSION {
        Dims::Planar if spatial_truth => {
            return none(Some(format!(
                "{} is the truth of a 3-D study; its recovery needs --dims 3",
                path.display()
            )));
        }
        Dims::Spatial if !spatial_truth => {
            return none(Some(format!(
                "{} is the truth of a planar study; no 3-D recovery",
                path.display()
            )));
        }
        _ => {}
    }
    let truth: <S::Simulator as StudySimulator>::Truth =
        serde_json::from_str(&text).map_err(|source| TruthFileError::NotATruthFile {
            path,
            kind: match S::DIMENSION {
                Dims::Planar => "",
                Dims::Spatial => "3-D ",
            },
            source,
        })?;
    Ok(StudyTruth {
        warps: Some(S::Simulator::warps(&truth)),
        note: None,
    })
}

/// The `"dims"` of a truth file (absent: 2).
fn truth_dims(text: &str) -> Option<u64> {
    let value: serde_json::Value = serde_json::from_str(text).ok()?;
    Some(value.get("dims").and_then(|d| d.as_u64()).unwrap_or(2))
}

/// The synthetic subjects' true parameters, which the task's simulated
/// operator is modelled on: the demo's own (no `dir`), a simulated study's
/// `truth.json`, or none (with a note when the truth is a 3-D study's).
pub fn task_truth(
    dir: Option<&Path>,
) -> Result<(Option<Vec<sim::SubjectParams>>, Option<String>), TruthFileError> {
    let Some(dir) = dir else {
        return Ok((Some(sim::subjects(&SimOptions::default())), None));
    };
    let path = dir.join("truth.json");
    if !path.is_file() {
        return Ok((None, None));
    }
    let text = std::fs::read_to_string(&path).map_err(|source| TruthFileError::Read {
        path: path.clone(),
        source,
    })?;
    if truth_dims(&text) == Some(3) {
        let note = format!(
            "{} is the truth of a 3-D study; the task is planar, so the operator is modelled from held-out recordings",
            path.display()
        );
        return Ok((None, Some(note)));
    }
    let truth: sim::Truth =
        serde_json::from_str(&text).map_err(|source| TruthFileError::NotATruthFile {
            path,
            kind: "",
            source,
        })?;
    Ok((
        Some(truth.subjects.into_values().map(|s| s.params).collect()),
        None,
    ))
}
