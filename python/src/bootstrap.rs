//! The bootstrap's options as the Python calls take them (`ci=True`,
//! `resamples`, `block_s`, `seed`), checked before any work: a bad value is
//! a `ValueError` naming its argument.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use warpbench::fit::bootstrap::{BootstrapError, BootstrapOptions};

/// `resamples` moving-block resamples of `block_s` seconds, drawn from `seed`.
pub fn bootstrap_options(resamples: usize, block_s: f64, seed: u64) -> PyResult<BootstrapOptions> {
    let options = BootstrapOptions {
        resamples,
        block_s,
        seed,
    };
    match options.block_samples() {
        Ok(_) => Ok(options),
        Err(e @ BootstrapError::Resamples(_)) => Err(PyValueError::new_err(e.to_string())),
        Err(e) => Err(PyValueError::new_err(format!("block_s: {e}"))),
    }
}
