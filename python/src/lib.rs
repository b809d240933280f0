//! `warpbench._warpbench`: the compiled half of the `warpbench` Python
//! package (python/warpbench/ is the other). A face over the pure core, as
//! the command line is: arrays and paths in, the core's numbers out, its
//! errors raised as exceptions with the command line's messages.

mod arrays;
mod bootstrap;
mod capture_import;
mod errors;
mod mapping;
mod progress;
mod rrd;
mod study;
mod task_sessions;
mod warp;

use pyo3::prelude::*;

#[pymodule]
fn _warpbench(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("WarpbenchError", py.get_type::<errors::WarpbenchError>())?;
    m.add("StudyError", py.get_type::<errors::StudyError>())?;
    m.add("FitError", py.get_type::<errors::FitError>())?;
    m.add("RobotError", py.get_type::<errors::RobotError>())?;
    m.add(
        "CaptureImportError",
        py.get_type::<errors::CaptureImportError>(),
    )?;
    m.add_class::<mapping::Mapping>()?;
    m.add_function(wrap_pyfunction!(mapping::fit, m)?)?;
    m.add_class::<study::Study>()?;
    m.add_class::<study::Recording>()?;
    m.add_class::<study::Validation>()?;
    m.add_function(wrap_pyfunction!(study::load_study, m)?)?;
    m.add_function(wrap_pyfunction!(study::demo_study, m)?)?;
    m.add_function(wrap_pyfunction!(warp::warp_grid, m)?)?;
    m.add_function(wrap_pyfunction!(capture_import::import_capture, m)?)?;
    m.add_function(wrap_pyfunction!(task_sessions::task_report, m)?)?;
    m.add("HAS_RRD", rrd::AVAILABLE)?;
    m.add("SAMPLE_RATE_HZ", warpbench::SAMPLE_RATE_HZ)?;
    Ok(())
}
