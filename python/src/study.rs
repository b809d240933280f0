//! `load_study`, `demo_study`, `Study`, `Recording` and `Validation`: a
//! study as the command line loads it, its recordings' pairs as arrays,
//! and its validation as `validate --json` prints it.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use warpbench::eval::uncertainty::study_uncertainty;
use warpbench::eval::{EvalSpace, StudyStats, ValidateOptions};
use warpbench::fit::bootstrap::BootstrapOptions;
use warpbench::fit::{Dims, Planar, Point, Point3, Position, Spatial};
use warpbench::io::prep_cache::PrepCache;
use warpbench::io::study_folder::{self, LoadOptions};
use warpbench::prep::{PrepOptions, SamplePosition, TrimRule};
use warpbench::report::{Trims, ValidationReport};
use warpbench::sim::{SimOptions, Simulated};
use warpbench::truth::TrueWarps;

use crate::arrays;
use crate::bootstrap::bootstrap_options;
use crate::errors::{RobotError, StudyError, study_error};
use crate::progress::Tqdm;

/// A loaded study of one dimension, and its ground truth if it has one.
pub(crate) struct Loaded<P: Position> {
    pub(crate) study: Arc<warpbench::study::Study<P>>,
    truth: Option<TrueWarps<P>>,
    /// What the command line prints on stderr: skipped recordings, the
    /// cache's warning, the truth's note (Python warnings here).
    notes: Vec<String>,
}

pub(crate) enum AnyLoaded {
    Planar(Loaded<Point>),
    Spatial(Loaded<Point3>),
}

/// A study: subjects, their recordings' aligned and trimmed pairs, and how
/// they were trimmed. Immutable; `load_study` or `demo_study` make one.
#[pyclass(module = "warpbench", frozen)]
pub struct Study {
    loaded: Arc<AnyLoaded>,
    prep: PrepOptions,
    /// The study folder (none: the built-in demo).
    path: Option<PathBuf>,
}

/// The trims' rule by its command-line name.
fn parse_trim(name: &str) -> PyResult<TrimRule> {
    match name {
        "fixed" => Ok(TrimRule::Fixed),
        "auto" => Ok(TrimRule::Auto),
        other => Err(PyValueError::new_err(format!(
            "trim: {other:?}; expected \"fixed\" or \"auto\""
        ))),
    }
}

fn parse_dims(dims: u8) -> PyResult<Dims> {
    match dims {
        2 => Ok(Dims::Planar),
        3 => Ok(Dims::Spatial),
        other => Err(PyValueError::new_err(format!(
            "dims: {other}; expected 2 (the paper's plane) or 3"
        ))),
    }
}

/// The study of `dir` (or the demo) in space `S`, and its truth.
fn load_in<S: Simulated>(
    dir: Option<&std::path::Path>,
    options: &LoadOptions,
) -> Result<Loaded<S::Point>, PyErr>
where
    S::Point: SamplePosition,
{
    let mut notes = Vec::new();
    let study = match dir {
        Some(dir) => {
            let loaded = study_folder::load_study_as::<S::Point>(dir, options, &Tqdm::default())
                .map_err(|e| study_error(&e))?;
            notes.extend(loaded.skipped.iter().map(|e| format!("skipped: {e}")));
            notes.extend(loaded.cache_warning);
            loaded.study
        }
        None => {
            warpbench::demo::demo_study::<S>(
                &SimOptions::default(),
                &options.prep,
                &Tqdm::default(),
            )
            .map_err(|e| {
                StudyError::new_err(format!(
                    "the built-in demo study: {}",
                    crate::errors::chain_text(&e)
                ))
            })?
            .study
        }
    };
    let truth = warpbench::demo::study_truth::<S>(dir).map_err(|e| study_error(&e))?;
    notes.extend(truth.note);
    Ok(Loaded {
        study: Arc::new(study),
        truth: truth.warps,
        notes,
    })
}

/// What `load_study` and `demo_study` were asked for.
struct StudyRequest<'a> {
    /// None: the built-in demo.
    path: Option<PathBuf>,
    dims: u8,
    trim: &'a str,
    trim_start_s: f64,
    trim_end_s: f64,
    cache: bool,
    skip_bad: bool,
}

fn load(py: Python<'_>, request: StudyRequest<'_>) -> PyResult<Study> {
    let StudyRequest {
        path,
        dims,
        trim,
        trim_start_s,
        trim_end_s,
        cache,
        skip_bad,
    } = request;
    let dims = parse_dims(dims)?;
    for (name, value) in [("trim_start_s", trim_start_s), ("trim_end_s", trim_end_s)] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "{name}: {value}; expected seconds ≥ 0"
            )));
        }
    }
    let prep = PrepOptions::with_trims(trim_start_s, trim_end_s).with_rule(parse_trim(trim)?);
    let options = LoadOptions {
        prep,
        skip_bad,
        cache: PrepCache::chosen(!cache, None),
    };
    let dir = path.as_deref();
    let loaded = py.detach(|| match dims {
        Dims::Planar => load_in::<Planar>(dir, &options).map(AnyLoaded::Planar),
        Dims::Spatial => load_in::<Spatial>(dir, &options).map(AnyLoaded::Spatial),
    })?;
    let notes = match &loaded {
        AnyLoaded::Planar(l) => &l.notes,
        AnyLoaded::Spatial(l) => &l.notes,
    };
    let warnings = py.import("warnings")?;
    for note in notes {
        warnings.call_method1("warn", (note.as_str(),))?;
    }
    Ok(Study {
        loaded: Arc::new(loaded),
        prep,
        path,
    })
}

/// Loads the study folder `path` (session files, searched recursively), as
/// `validate --study` does: each recording resampled to 120 Hz, aligned and
/// trimmed (`trim`: "fixed" or "auto"; seconds at each end). `dims=3` keeps
/// the sessions' z. `cache=True` keeps pre-processed sessions in the user's
/// cache folder, as the command line does. A bad recording raises
/// `StudyError` unless `skip_bad`.
#[pyfunction]
#[pyo3(signature = (path, dims = 2, trim = "fixed", trim_start_s = 20.0, trim_end_s = 2.0,
    cache = true, skip_bad = false))]
#[allow(clippy::too_many_arguments)]
pub fn load_study(
    py: Python<'_>,
    path: PathBuf,
    dims: u8,
    trim: &str,
    trim_start_s: f64,
    trim_end_s: f64,
    cache: bool,
    skip_bad: bool,
) -> PyResult<Study> {
    load(
        py,
        StudyRequest {
            path: Some(path),
            dims,
            trim,
            trim_start_s,
            trim_end_s,
            cache,
            skip_bad,
        },
    )
}

/// The built-in demo study (simulated subjects, the command line's default
/// study), pre-processed with these trims.
#[pyfunction]
#[pyo3(signature = (dims = 2, trim = "fixed", trim_start_s = 20.0, trim_end_s = 2.0))]
pub fn demo_study(
    py: Python<'_>,
    dims: u8,
    trim: &str,
    trim_start_s: f64,
    trim_end_s: f64,
) -> PyResult<Study> {
    load(
        py,
        StudyRequest {
            path: None,
            dims,
            trim,
            trim_start_s,
            trim_end_s,
            cache: false,
            skip_bad: false,
        },
    )
}

/// `validate --json` of `loaded` in space `S` (the validation, its trims,
/// and with `bootstrap` the intervals), and its table's rows.
fn validation_json<S: EvalSpace>(
    loaded: &Loaded<S::Point>,
    prep: &PrepOptions,
    options: &ValidateOptions,
    bootstrap: Option<&BootstrapOptions>,
) -> Result<Validation, String> {
    let text = |e: &(dyn std::error::Error + 'static)| crate::errors::chain_text(e);
    let study = &loaded.study;
    let (validation, _) = warpbench::eval::validate::<S>(study, loaded.truth.as_ref(), options)
        .map_err(|e| text(&e))?;
    let uncertainty = match bootstrap {
        Some(bootstrap) => {
            let segment_samples =
                warpbench::fit::segment_samples(options.segment_s).map_err(|e| text(&e))?;
            let stats = StudyStats::<S>::of_study(study, segment_samples).map_err(|e| text(&e))?;
            Some(
                study_uncertainty::<S>(
                    study,
                    &stats.subjects,
                    &validation,
                    segment_samples,
                    options.allow_reflection,
                    bootstrap,
                    &Tqdm::default(),
                )
                .map_err(|e| text(&e))?,
            )
        }
        None => None,
    };
    let json = serde_json::to_string_pretty(&ValidationReport {
        validation: &validation,
        trims: Trims::of(study, prep),
        uncertainty: uncertainty.as_ref(),
        retest: None,
        reach: None,
    })
    .map_err(|e| e.to_string())?;
    Ok(Validation {
        json,
        rows: table_rows(&validation),
    })
}

/// One row of [`Validation::table`] per test, subject and model, in the
/// JSON's order (tests as run, subjects and models by name).
fn table_rows(validation: &warpbench::eval::Validation) -> Vec<TableRow> {
    let mut rows = Vec::new();
    for test in &validation.tests {
        for (subject, errors) in &test.mean_error_m {
            for (model, &mean_error_m) in errors.iter_by_name() {
                rows.push(TableRow {
                    test: test.test.number(),
                    subject: subject.clone(),
                    model: model.name(),
                    mean_error_m,
                });
            }
        }
    }
    rows
}

#[pymethods]
impl Study {
    /// 2 or 3.
    #[getter]
    fn dims(&self) -> u8 {
        match &*self.loaded {
            AnyLoaded::Planar(_) => 2,
            AnyLoaded::Spatial(_) => 3,
        }
    }

    /// The subjects' ids, in the study's order.
    #[getter]
    fn subjects(&self) -> Vec<String> {
        match &*self.loaded {
            AnyLoaded::Planar(l) => subjects_of(&l.study),
            AnyLoaded::Spatial(l) => subjects_of(&l.study),
        }
    }

    /// Every recording, subject by subject.
    #[getter]
    fn recordings(&self) -> Vec<Recording> {
        let counts: Vec<usize> = match &*self.loaded {
            AnyLoaded::Planar(l) => recording_counts(&l.study),
            AnyLoaded::Spatial(l) => recording_counts(&l.study),
        };
        counts
            .iter()
            .enumerate()
            .flat_map(|(s, &n)| (0..n).map(move |r| (s, r)))
            .map(|index| Recording {
                loaded: self.loaded.clone(),
                index,
            })
            .collect()
    }

    /// The four tests, their ANOVA and Tukey-Kramer comparisons (and the
    /// recovery, for a simulated study), as `validate --json`: the
    /// result's `to_dict()` is that JSON, number for number. `ci=True`
    /// adds the bootstrap intervals of `validate --ci` (`resamples`,
    /// `block_s`, `seed`). `centred=False` measures without translating
    /// the centres together (the window's "centring off").
    #[pyo3(signature = (segment_s = None, centred = true, ci = false, resamples = 1000,
        block_s = 2.0, seed = 0))]
    #[allow(clippy::too_many_arguments)]
    fn validate(
        &self,
        py: Python<'_>,
        segment_s: Option<f64>,
        centred: bool,
        ci: bool,
        resamples: usize,
        block_s: f64,
        seed: u64,
    ) -> PyResult<Validation> {
        let dims = parse_dims(self.dims())?;
        let segment_s = segment_s.unwrap_or(dims.default_segment_s());
        warpbench::fit::segment_samples(segment_s)
            .map_err(|e| PyValueError::new_err(format!("segment_s: {e}")))?;
        let options = ValidateOptions {
            segment_s,
            centred,
            ..ValidateOptions::default()
        };
        let bootstrap = ci
            .then(|| bootstrap_options(resamples, block_s, seed))
            .transpose()?;
        let loaded = self.loaded.clone();
        let prep = self.prep;
        py.detach(|| match &*loaded {
            AnyLoaded::Planar(l) => {
                validation_json::<Planar>(l, &prep, &options, bootstrap.as_ref())
            }
            AnyLoaded::Spatial(l) => {
                validation_json::<Spatial>(l, &prep, &options, bootstrap.as_ref())
            }
        })
        .map_err(StudyError::new_err)
    }

    /// The study's Rerun recording, as `warpbench log --rrd path` writes it:
    /// the viewer's layout, every recording's paths (`rate_hz` samples per
    /// second, `log`'s 10 by default; 120 logs every pair) and errors, the fits and each subject's warp grids; with
    /// `ci=True` each warp node's 95 % bootstrap ellipse. `subject` keeps
    /// one subject's recordings. Written atomically; returns what `log`
    /// reports (bytes, recordings, subjects, those left out). Needs the
    /// package built with the `rrd` feature (`warpbench.HAS_RRD`).
    #[pyo3(signature = (path, subject = None, segment_s = None, rate_hz = 10.0, ci = false,
        resamples = 1000, block_s = 2.0, seed = 0))]
    #[allow(clippy::too_many_arguments)]
    fn to_rrd<'py>(
        &self,
        py: Python<'py>,
        path: PathBuf,
        subject: Option<String>,
        segment_s: Option<f64>,
        rate_hz: f64,
        ci: bool,
        resamples: usize,
        block_s: f64,
        seed: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let bootstrap = ci
            .then(|| bootstrap_options(resamples, block_s, seed))
            .transpose()?;
        let request = crate::rrd::RrdRequest {
            subject,
            segment_s,
            rate_hz,
            bootstrap,
        };
        crate::rrd::to_rrd(py, &self.loaded, &request, &path)
    }

    /// Which mapping a person drives best: the simulated operator of
    /// `task` (ISO 9241-9 rings; Pierce & Kuchenbecker 2012's mappings each
    /// trained as validation test `test` trains it) for `subject` ("all" or
    /// an id) and `model` ("all" or a name), every block scored, and the
    /// measures' ANOVA and Tukey-Kramer across subjects: `task --json`
    /// (with `trials=True`, `task --json --trials`). A planar study only.
    /// `urdf` drives that arm instead of the built-in PR2 (`base_link`,
    /// `tip_link`, `tool_offset_m` and `plane_origin_m` pick its chain, as
    /// `task --urdf` and its flags); `centre_m` puts every subject's rings
    /// there (robot frame, metres) instead of where the arm reaches them.
    #[pyo3(signature = (model = "all", test = 3, subject = "all", seed = 9241, segment_s = 0.5,
        targets = 13, amplitudes_m = vec![0.1, 0.2], widths_m = vec![0.01, 0.02, 0.04],
        dwell_s = 0.3, timeout_s = 6.0, trials = false, urdf = None, base_link = None,
        tip_link = None, tool_offset_m = None, plane_origin_m = None, centre_m = None))]
    #[allow(clippy::too_many_arguments)]
    fn task<'py>(
        &self,
        py: Python<'py>,
        model: &str,
        test: u8,
        subject: &str,
        seed: u64,
        segment_s: f64,
        targets: usize,
        amplitudes_m: Vec<f64>,
        widths_m: Vec<f64>,
        dwell_s: f64,
        timeout_s: f64,
        trials: bool,
        urdf: Option<PathBuf>,
        base_link: Option<String>,
        tip_link: Option<String>,
        tool_offset_m: Option<[f64; 3]>,
        plane_origin_m: Option<[f64; 3]>,
        centre_m: Option<[f64; 2]>,
    ) -> PyResult<Bound<'py, PyAny>> {
        use warpbench::task::study_run::{self, OperatorModelJson, TaskReport, TaskRequest};
        let AnyLoaded::Planar(loaded) = &*self.loaded else {
            return Err(StudyError::new_err(
                "the task is planar: load the study with dims=2",
            ));
        };
        let test = warpbench::eval::Test::from_number(test)
            .ok_or_else(|| PyValueError::new_err(format!("test: {test}; expected 1–4")))?;
        let models = match model {
            "all" => warpbench::fit::Model::ALL.to_vec(),
            name => vec![crate::mapping::parse_model(name)?],
        };
        let spec = warpbench::task::TaskSpec {
            targets,
            amplitudes_m,
            widths_m,
            dwell_s,
            timeout_s,
        };
        let (truth, note) =
            warpbench::demo::task_truth(self.path.as_deref()).map_err(|e| study_error(&e))?;
        if let Some(note) = note {
            py.import("warnings")?.call_method1("warn", (note,))?;
        }
        let robot = match urdf {
            None => warpbench::robot::choice::Robot::BuiltinPr2,
            Some(path) => {
                let spec = warpbench::robot::urdf::ChainSpec {
                    base_link,
                    tip_link,
                    tool_offset_m: tool_offset_m.unwrap_or([0.0; 3]),
                    plane_origin_m,
                };
                let chain = py
                    .detach(|| warpbench::io::urdf::load_chain(&path, &spec))
                    .map_err(|e| RobotError::new_err(crate::errors::chain_text(&e)))?;
                warpbench::robot::choice::Robot::Chain(Arc::new(chain))
            }
        };
        let centre_m = match centre_m {
            None => None,
            Some([x, y]) if x.is_finite() && y.is_finite() => Some(Point::new(x, y)),
            Some(other) => {
                return Err(PyValueError::new_err(format!(
                    "centre_m: {other:?}; expected two finite numbers, metres"
                )));
            }
        };
        let study = loaded.study.clone();
        let json = py
            .detach(|| {
                let text = |e: &(dyn std::error::Error + 'static)| crate::errors::chain_text(e);
                let run = study_run::simulate(
                    &study,
                    truth,
                    TaskRequest {
                        spec,
                        test,
                        models,
                        subject,
                        seed,
                        segment_s,
                        robot,
                        centre_m,
                    },
                )
                .map_err(|e| text(&e))?;
                let scores = study_run::score_blocks(&run.blocks, trials).map_err(|e| text(&e))?;
                let report = TaskReport::new(
                    &run.options.spec,
                    "simulated",
                    Some(OperatorModelJson::of(&run, seed)),
                    Some(test),
                    &scores,
                );
                serde_json::to_string(&report).map_err(|e| e.to_string())
            })
            .map_err(StudyError::new_err)?;
        py.import("json")?.call_method1("loads", (json,))
    }

    /// One row per recording — its metadata, alignment (offset, cost, the
    /// plane it was aligned in), pairs, duration and trims — as `inspect
    /// --json` gives it: `{"recordings": {name: row}}`.
    fn inspect<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let rows = match &*self.loaded {
            AnyLoaded::Planar(l) => warpbench::report::inspection(&l.study, &self.prep),
            AnyLoaded::Spatial(l) => warpbench::report::inspection(&l.study, &self.prep),
        };
        let rows: std::collections::BTreeMap<&str, &warpbench::report::InspectRow> = rows
            .iter()
            .map(|(name, row)| (name.as_str(), row))
            .collect();
        let json = serde_json::to_string(&serde_json::json!({ "recordings": rows }))
            .map_err(|e| StudyError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (json,))
    }

    /// The test–retest across the two viewings, as `validate --retest`
    /// gives it (its JSON's `"retest"`): each subject's mappings fitted per
    /// viewing, and per parameter ICC(2,1) and ICC(3,1) (Shrout & Fleiss
    /// 1979) with their 95 % intervals.
    #[pyo3(signature = (segment_s = None))]
    fn retest<'py>(&self, py: Python<'py>, segment_s: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
        let dims = parse_dims(self.dims())?;
        let segment_s = segment_s.unwrap_or(dims.default_segment_s());
        let segment_samples = warpbench::fit::segment_samples(segment_s)
            .map_err(|e| PyValueError::new_err(format!("segment_s: {e}")))?;
        let loaded = self.loaded.clone();
        let json = py
            .detach(|| {
                let retest = match &*loaded {
                    AnyLoaded::Planar(l) => {
                        warpbench::eval::retest::retest::<Planar>(&l.study, segment_samples, false)
                    }
                    AnyLoaded::Spatial(l) => {
                        warpbench::eval::retest::retest::<Spatial>(&l.study, segment_samples, false)
                    }
                }
                .map_err(|e| crate::errors::chain_text(&e))?;
                serde_json::to_string(&retest).map_err(|e| e.to_string())
            })
            .map_err(StudyError::new_err)?;
        py.import("json")?.call_method1("loads", (json,))
    }

    fn __repr__(&self) -> String {
        let place = match &self.path {
            Some(path) => path.display().to_string(),
            None => "the built-in demo".to_owned(),
        };
        format!(
            "Study({place}: {} subjects, {} recordings, {}-D)",
            self.subjects().len(),
            self.recordings().len(),
            self.dims()
        )
    }
}

/// How many recordings each subject has, in the study's order.
fn recording_counts<P>(study: &warpbench::study::Study<P>) -> Vec<usize> {
    study.subjects.iter().map(|s| s.recordings.len()).collect()
}

/// The recording at `(subject, recording)`.
fn recording_at<P>(
    study: &warpbench::study::Study<P>,
    (s, r): (usize, usize),
) -> Option<&warpbench::study::Recording<P>> {
    study.subjects.get(s)?.recordings.get(r)
}

fn subjects_of<P>(study: &warpbench::study::Study<P>) -> Vec<String> {
    study.subjects.iter().map(|s| s.id.clone()).collect()
}

/// A recording's `repr`, without copying its pairs (as `pairs` does).
fn describe<P>(r: &warpbench::study::Recording<P>) -> String {
    format!(
        "Recording({}: subject {}, {} pairs, offset {} samples)",
        r.name,
        r.meta.subject,
        r.prepared.pairs.len(),
        r.prepared.alignment.offset_samples
    )
}

/// A recording's pairs: human and robot positions, and robot sample indices.
type PairArrays<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, numpy::PyArray1<u32>>,
);

/// One recording of a study: its metadata, its aligned and trimmed pairs.
#[pyclass(module = "warpbench", frozen)]
pub struct Recording {
    loaded: Arc<AnyLoaded>,
    /// Its subject's place in the study, and its place among the subject's recordings.
    index: (usize, usize),
}

/// A recording's pairs, flat, whatever its dimension.
struct RecordingView {
    human_m: Vec<f64>,
    robot_m: Vec<f64>,
    sample_index: Vec<u32>,
    dims: usize,
}

fn view_of<P: Position>(
    study: &warpbench::study::Study<P>,
    index: (usize, usize),
) -> Option<RecordingView> {
    let recording = recording_at(study, index)?;
    let pairs = recording.prepared.pairs.as_ref();
    let flat = |points: &[P]| -> Vec<f64> {
        points
            .iter()
            .flat_map(|p| (0..P::DIMS).map(|i| p.coord(i)).collect::<Vec<_>>())
            .collect()
    };
    Some(RecordingView {
        human_m: flat(pairs.human_m),
        robot_m: flat(pairs.robot_m),
        sample_index: pairs.sample_index.to_vec(),
        dims: P::DIMS,
    })
}

impl Recording {
    fn view(&self) -> PyResult<RecordingView> {
        match &*self.loaded {
            AnyLoaded::Planar(l) => view_of(&l.study, self.index),
            AnyLoaded::Spatial(l) => view_of(&l.study, self.index),
        }
        .ok_or_else(|| StudyError::new_err("the recording is not in its study"))
    }

    fn with_meta<T>(
        &self,
        f: impl Fn(&warpbench::study::Recording<Point>) -> T,
        g: impl Fn(&warpbench::study::Recording<Point3>) -> T,
    ) -> PyResult<T> {
        let found = match &*self.loaded {
            AnyLoaded::Planar(l) => recording_at(&l.study, self.index).map(f),
            AnyLoaded::Spatial(l) => recording_at(&l.study, self.index).map(g),
        };
        found.ok_or_else(|| StudyError::new_err("the recording is not in its study"))
    }
}

#[pymethods]
impl Recording {
    /// The session file's stem (the simulator's name in the demo).
    #[getter]
    fn name(&self) -> PyResult<String> {
        self.with_meta(|r| r.name.clone(), |r| r.name.clone())
    }

    /// The subject's id.
    #[getter]
    fn subject(&self) -> PyResult<String> {
        self.with_meta(|r| r.meta.subject.clone(), |r| r.meta.subject.clone())
    }

    /// The robot motion the subject mimicked.
    #[getter]
    fn motion(&self) -> PyResult<String> {
        self.with_meta(|r| r.meta.motion.clone(), |r| r.meta.motion.clone())
    }

    /// The viewing (e.g. "v1", "v2": the test–retest's two).
    #[getter]
    fn viewing(&self) -> PyResult<String> {
        self.with_meta(|r| r.meta.viewing.clone(), |r| r.meta.viewing.clone())
    }

    /// The subject's arm length, metres.
    #[getter]
    fn human_arm_m(&self) -> PyResult<f64> {
        self.with_meta(|r| r.meta.human_arm_m, |r| r.meta.human_arm_m)
    }

    /// The robot's arm length, metres.
    #[getter]
    fn robot_arm_m(&self) -> PyResult<f64> {
        self.with_meta(|r| r.meta.robot_arm_m, |r| r.meta.robot_arm_m)
    }

    /// The alignment: the human grid's index of robot sample 0 (120 Hz samples).
    #[getter]
    fn offset_samples(&self) -> PyResult<i64> {
        self.with_meta(
            |r| r.prepared.alignment.offset_samples,
            |r| r.prepared.alignment.offset_samples,
        )
    }

    /// The pairs as `(human, robot, sample_index)`: two `(n, dims)` arrays
    /// in metres (human: shoulder frame; robot: its base frame) and each
    /// pair's robot sample index `k` (time `k / 120` s).
    #[getter]
    fn pairs<'py>(&self, py: Python<'py>) -> PyResult<PairArrays<'py>> {
        let view = self.view()?;
        Ok((
            arrays::array2(py, view.human_m, view.dims)?,
            arrays::array2(py, view.robot_m, view.dims)?,
            numpy::PyArray1::from_vec(py, view.sample_index),
        ))
    }

    fn __repr__(&self) -> PyResult<String> {
        self.with_meta(describe::<Point>, describe::<Point3>)
    }
}

/// A study's validation: the JSON of `validate --json`, as a dict
/// (`to_dict`), a table of columns (`table`) or the JSON text (`to_json`).
#[pyclass(module = "warpbench", frozen)]
pub struct Validation {
    json: String,
    rows: Vec<TableRow>,
}

/// A subject's mean error under one model in one test, metres.
struct TableRow {
    test: u8,
    subject: String,
    model: &'static str,
    mean_error_m: f64,
}

#[pymethods]
impl Validation {
    /// The validation JSON as Python objects: equal to `json.loads` of
    /// `validate --json`'s output for the same study and options.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (&self.json,))
    }

    /// The JSON text `validate --json` prints (without its final newline).
    fn to_json(&self) -> String {
        self.json.clone()
    }

    /// Each test's subjects' mean errors as columns of equal length:
    /// `{"test": [...], "subject": [...], "model": [...], "mean_error_m": [...]}`
    /// (no pandas needed; `pandas.DataFrame(v.table())` makes a frame).
    fn table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = &self.rows;
        let tests: Vec<u8> = rows.iter().map(|r| r.test).collect();
        let subjects: Vec<&str> = rows.iter().map(|r| r.subject.as_str()).collect();
        let models: Vec<&str> = rows.iter().map(|r| r.model).collect();
        let errors: Vec<f64> = rows.iter().map(|r| r.mean_error_m).collect();
        let table = PyDict::new(py);
        table.set_item("test", PyList::new(py, tests)?)?;
        table.set_item("subject", PyList::new(py, subjects)?)?;
        table.set_item("model", PyList::new(py, models)?)?;
        table.set_item("mean_error_m", numpy::PyArray1::from_vec(py, errors))?;
        Ok(table)
    }

    fn __repr__(&self) -> String {
        format!("Validation({} bytes of JSON)", self.json.len())
    }
}
