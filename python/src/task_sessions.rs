//! `task_report`: recorded task sessions (any operator's: the simulated
//! one's, the window's pointer, a lab's own rig) scored together, as
//! `task --report FILE… --json` prints them.

use std::path::PathBuf;

use pyo3::prelude::*;

use warpbench::io::task_session::read_task_session;
use warpbench::task::study_run::score_recorded;

use crate::errors::{StudyError, chain_text};

/// Scores the task sessions `paths` together: per subject and mapping each
/// block's throughput (ISO 9241-9, effective width), movement time, error
/// rate and path measures, their means ± s.e. over subjects and each
/// measure's ANOVA and Tukey-Kramer comparisons; `trials=True` lists every
/// trial under its condition. The blocks share one design and hold at most
/// one block per subject and mapping; a file that is not a task session,
/// or breaks either rule, raises `StudyError` naming it.
#[pyfunction]
#[pyo3(signature = (paths, trials = false))]
pub fn task_report<'py>(
    py: Python<'py>,
    paths: Vec<PathBuf>,
    trials: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let json = py
        .detach(|| -> Result<String, String> {
            let blocks = paths
                .iter()
                .map(|path| read_task_session(path).map_err(|e| chain_text(&e)))
                .collect::<Result<Vec<_>, _>>()?;
            let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
            let recorded = score_recorded(&names, &blocks, trials).map_err(|e| chain_text(&e))?;
            serde_json::to_string(&recorded.report()).map_err(|e| e.to_string())
        })
        .map_err(StudyError::new_err)?;
    py.import("json")?.call_method1("loads", (json,))
}
