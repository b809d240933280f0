//! The package's exceptions: `WarpbenchError` and one subclass per kind of
//! failure, each carrying the command line's message (the error and its
//! causes joined by ": ", as the command line prints them).

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    warpbench,
    WarpbenchError,
    PyException,
    "Any failure of warpbench's core (bad arrays raise ValueError instead)."
);
create_exception!(
    warpbench,
    StudyError,
    WarpbenchError,
    "A study that cannot be loaded or validated: a folder, a session, a trim, a test."
);
create_exception!(
    warpbench,
    FitError,
    WarpbenchError,
    "Pairs that do not determine the mapping asked for, or a mapping file that is not one."
);
create_exception!(
    warpbench,
    RobotError,
    WarpbenchError,
    "A robot description (URDF) a chain cannot be taken from."
);
create_exception!(
    warpbench,
    CaptureImportError,
    WarpbenchError,
    "A motion capture or bag that cannot be imported."
);

/// `error` and its causes, as the command line prints them: each new one
/// after ": " (a cause already in the text is not repeated).
pub fn chain_text(error: &(dyn std::error::Error + 'static)) -> String {
    let mut out = String::new();
    let mut next = Some(error);
    while let Some(cause) = next {
        let text = cause.to_string();
        if !out.contains(&text) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&text);
        }
        next = cause.source();
    }
    out
}

/// A [`StudyError`] with `error`'s text.
pub fn study_error(error: &(dyn std::error::Error + 'static)) -> PyErr {
    StudyError::new_err(chain_text(error))
}
