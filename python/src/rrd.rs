//! `Study.to_rrd`: the study's Rerun recording, as `warpbench log` writes
//! it (the layout, every recording's paths and errors, the fits, each
//! subject's warp grids; with `ci` their node ellipses). It needs the Rerun
//! SDK, which the package leaves out unless it is built with the `rrd`
//! feature (the SDK is some 350 crates more than the core).

use std::path::Path;

use pyo3::prelude::*;
use pyo3::types::PyDict;

#[cfg(feature = "rrd")]
use pyo3::exceptions::{PyOSError, PyValueError};
#[cfg(feature = "rrd")]
use warpbench::viz::rerun::{LogOptions, study_rrd};

#[cfg(feature = "rrd")]
use crate::errors::StudyError;
use crate::study::AnyLoaded;

/// What a study's recording is asked to hold: `log`'s options.
#[cfg_attr(not(feature = "rrd"), allow(dead_code))]
pub struct RrdRequest {
    pub subject: Option<String>,
    /// None: the dimension's default (0.5 s in the plane, 3 s in 3-D).
    pub segment_s: Option<f64>,
    pub rate_hz: f64,
    pub bootstrap: Option<warpbench::fit::bootstrap::BootstrapOptions>,
}

// `Study.to_rrd`'s default `rate_hz` is `log`'s.
#[cfg(feature = "rrd")]
const _: () = assert!(warpbench::viz::rerun::DEFAULT_RATE_HZ == 10.0);

/// Whether this build can write recordings.
pub const AVAILABLE: bool = cfg!(feature = "rrd");

/// Why this build cannot: the message `to_rrd` raises without the feature.
#[cfg(not(feature = "rrd"))]
pub const MISSING: &str = "Study.to_rrd needs the Rerun SDK, which this build of warpbench \
    leaves out; rebuild the package with it: \
    pip install ./python --config-settings build-args=\"--features rrd\" \
    (or write the recording with `warpbench log --rrd FILE`)";

/// `loaded`'s recording written to `path`, and what `log` would report.
/// A bad option is a `ValueError` naming it, a study that cannot be logged
/// a `StudyError`, a file that cannot be written an `OSError`.
#[cfg(feature = "rrd")]
pub fn to_rrd<'py>(
    py: Python<'py>,
    loaded: &AnyLoaded,
    request: &RrdRequest,
    path: &Path,
) -> PyResult<Bound<'py, PyDict>> {
    use warpbench::fit::{Dims, Planar, Spatial};
    let dims = match loaded {
        AnyLoaded::Planar(_) => Dims::Planar,
        AnyLoaded::Spatial(_) => Dims::Spatial,
    };
    let options = log_options(request, dims)?;
    let progress = crate::progress::Tqdm::default();
    let (bytes, summary) = py
        .detach(|| match loaded {
            AnyLoaded::Planar(l) => study_rrd::<Planar>(&l.study, &options, &progress),
            AnyLoaded::Spatial(l) => study_rrd::<Spatial>(&l.study, &options, &progress),
        })
        .map_err(|e| StudyError::new_err(crate::errors::chain_text(&e)))?;
    py.detach(|| warpbench::io::atomic::write_atomic(path, &bytes))
        .map_err(|e| PyOSError::new_err(format!("writing {}: {e}", path.display())))?;
    let out = PyDict::new(py);
    out.set_item("path", path)?;
    out.set_item("bytes", bytes.len())?;
    out.set_item("recordings", summary.recordings)?;
    out.set_item("subjects", summary.subjects)?;
    out.set_item("left_out", summary.left_out)?;
    out.set_item("validation", summary.validation.is_some())?;
    Ok(out)
}

/// Without the SDK: the error saying how to get it.
#[cfg(not(feature = "rrd"))]
pub fn to_rrd<'py>(
    _py: Python<'py>,
    _loaded: &AnyLoaded,
    _request: &RrdRequest,
    _path: &Path,
) -> PyResult<Bound<'py, PyDict>> {
    Err(crate::errors::WarpbenchError::new_err(MISSING))
}

/// `log`'s options from the request, each checked as `log` checks its flag.
#[cfg(feature = "rrd")]
fn log_options(request: &RrdRequest, dims: warpbench::fit::Dims) -> PyResult<LogOptions> {
    let text = |e: &(dyn std::error::Error + 'static)| crate::errors::chain_text(e);
    let segment_s = request.segment_s.unwrap_or(dims.default_segment_s());
    warpbench::fit::segment_samples(segment_s)
        .map_err(|e| PyValueError::new_err(format!("segment_s: {}", text(&e))))?;
    let options = LogOptions {
        segment_s,
        subject: request.subject.clone(),
        rate_hz: request.rate_hz,
        allow_reflection: false,
        uncertainty: request.bootstrap,
    };
    options
        .step()
        .map_err(|e| PyValueError::new_err(format!("rate_hz: {}", text(&e))))?;
    Ok(options)
}
