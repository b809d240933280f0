//! Progress bars in a notebook: the core's [`Progress`] shown by tqdm
//! (`tqdm.auto`, so a notebook gets its widget) when it is installed, and
//! nothing otherwise. The core reports from its worker threads while the
//! calling thread has released the GIL; each report takes it briefly.

use std::sync::Mutex;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use warpbench::progress::Progress;

/// A tqdm bar per piece of work, made when the work starts.
#[derive(Default)]
pub struct Tqdm {
    bar: Mutex<Option<Py<PyAny>>>,
}

impl Tqdm {
    fn with_bar(&self, f: impl FnOnce(Python<'_>, &Bound<'_, PyAny>) -> PyResult<()>) {
        let Ok(guard) = self.bar.lock() else {
            return;
        };
        if let Some(bar) = guard.as_ref() {
            // A bar that fails to draw is no reason to stop the work.
            let _ = Python::attach(|py| f(py, bar.bind(py)));
        }
    }
}

impl Progress for Tqdm {
    fn start(&self, what: &str, total: u64) {
        let made = Python::attach(|py| -> PyResult<Py<PyAny>> {
            let tqdm = py.import("tqdm.auto")?.getattr("tqdm")?;
            let options = PyDict::new(py);
            options.set_item("desc", what)?;
            options.set_item("total", (total > 0).then_some(total))?;
            options.set_item("leave", false)?;
            Ok(tqdm.call((), Some(&options))?.unbind())
        });
        if let (Ok(bar), Ok(mut slot)) = (made, self.bar.lock()) {
            *slot = Some(bar);
        }
    }

    fn advance(&self, items: u64) {
        self.with_bar(|_, bar| bar.call_method1("update", (items,)).map(drop));
    }

    fn finish(&self) {
        self.with_bar(|_, bar| bar.call_method0("close").map(drop));
        if let Ok(mut slot) = self.bar.lock() {
            *slot = None;
        }
    }
}
