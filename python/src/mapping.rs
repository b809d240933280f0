//! `fit` and `Mapping`: one mapping fitted to two paths, applied to points,
//! read and written as the mapping JSON of `fit --out` and `apply`.

use numpy::{PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};
use rayon::prelude::*;

use warpbench::eval::EvalSpace;
use warpbench::eval::uncertainty::{
    ParameterInterval, model_uncertainty, recording_blocks, resampled_mappings, subject_stream,
};
use warpbench::fit::bootstrap::BootstrapOptions;
use warpbench::fit::{
    AnyMapping, ArmLengths, Dims, FitOptions, FitStats, Model, Pairs, Planar, Position, Space,
    Spatial,
};

use crate::arrays;
use crate::errors::FitError;
use warpbench::progress::Progress as _;

/// A fitted mapping robot ← human (2-D or 3-D), immutable.
#[pyclass(module = "warpbench", frozen)]
pub struct Mapping {
    pub(crate) mapping: AnyMapping,
    /// With `ci=True`: each fitted parameter's interval.
    ci95: Option<Vec<ParameterInterval>>,
}

impl Mapping {
    pub(crate) fn of(mapping: AnyMapping) -> Self {
        Self {
            mapping,
            ci95: None,
        }
    }
}

/// A model by its command-line name, or a `ValueError` listing them.
pub fn parse_model(name: &str) -> PyResult<Model> {
    name.parse::<Model>()
        .map_err(|e| PyValueError::new_err(format!("model: {e}")))
}

/// Points mapped per piece of [`images_into`]: a multiple of the
/// variable similarity's anchor spacing (32), so the pieces give the bits
/// of one call over all the points.
const PIECE_POINTS: usize = 8192;

/// Images under `mapping` of the points of `flat` (row after row, `P::DIMS`
/// a row), metres, written to `out` (as long as `flat`): the core's
/// `apply_path` (within a few ulps of a point-by-point apply), pieces in
/// parallel. The first value of `out` that is not finite, if any.
fn images_into<P: Position + Send + Sync>(
    flat: &[f64],
    out: &mut [f64],
    apply_path: impl Fn(&[P], &mut Vec<P>) + Sync,
) -> Option<usize> {
    let dims = P::DIMS;
    let piece = PIECE_POINTS * dims;
    flat.par_chunks(piece)
        .zip(out.par_chunks_mut(piece))
        .enumerate()
        .map_init(
            || {
                (
                    Vec::with_capacity(PIECE_POINTS),
                    Vec::with_capacity(PIECE_POINTS),
                )
            },
            |(points, mapped), (k, (from, to))| {
                points.clear();
                points.extend(from.chunks_exact(dims).map(P::from_coords));
                mapped.clear();
                apply_path(points, mapped);
                for (p, row) in mapped.iter().zip(to.chunks_exact_mut(dims)) {
                    for (i, c) in row.iter_mut().enumerate() {
                        *c = p.coord(i);
                    }
                }
                to.iter()
                    .position(|v| !v.is_finite())
                    .map(|at| k * piece + at)
            },
        )
        .flatten()
        .min()
}

/// [`images_into`] for either dimension.
fn images(mapping: &AnyMapping, flat: &[f64], out: &mut [f64]) -> Option<usize> {
    match mapping {
        AnyMapping::Planar(m) => images_into(flat, out, |p, o| m.apply_path(p, o)),
        AnyMapping::Spatial(m) => images_into(flat, out, |p, o| m.apply_path(p, o)),
    }
}

#[pymethods]
impl Mapping {
    /// The model's name: "traditional", "similarity", "affine" or "variable_similarity".
    #[getter]
    fn model(&self) -> &'static str {
        match &self.mapping {
            AnyMapping::Planar(m) => Planar::model(m).name(),
            AnyMapping::Spatial(m) => Spatial::model(m).name(),
        }
    }

    /// Coordinates a point has: 2 (the paper's plane) or 3.
    #[getter]
    fn dims(&self) -> usize {
        self.mapping.dims()
    }

    /// The parameters by name, units in the names (`theta_rad`,
    /// `offset_x_m`; a scale or matrix entry has none), in a stable order.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let parameters = match &self.mapping {
            AnyMapping::Planar(m) => Planar::parameters(m),
            AnyMapping::Spatial(m) => Spatial::parameters(m),
        };
        let dict = PyDict::new(py);
        for p in parameters {
            dict.set_item(p.name, p.value)?;
        }
        Ok(dict)
    }

    /// With `fit(..., ci=True)`: each fitted parameter's 95 % percentile
    /// interval over the block bootstrap, `{name: (lo, hi)}`; else None.
    #[getter]
    fn ci95<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(ci) = &self.ci95 else {
            return Ok(None);
        };
        let dict = PyDict::new(py);
        for p in ci {
            dict.set_item(p.name, (p.ci95.lo, p.ci95.hi))?;
        }
        Ok(Some(dict))
    }

    /// The robot positions for human positions `points`, shape `(n, dims)`,
    /// metres. A point whose image is not finite raises `FitError` naming
    /// its row: no controller is handed one.
    fn apply<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let dims = self.mapping.dims();
        let checked = arrays::points("points", points, Some(dims))?;
        let flat = checked.flat()?;
        let mapping = self.mapping;
        let image = PyArray2::<f64>::zeros(py, [checked.len(), dims], false);
        {
            let mut written = image.readwrite();
            let out = written
                .as_slice_mut()
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            let bad = py.detach(|| images(&mapping, flat, out));
            if let Some(at) = bad {
                let row = at / dims;
                return Err(FitError::new_err(format!(
                    "points: the mapping sends row {row} {:?} to a non-finite position {:?}",
                    &flat[row * dims..(row + 1) * dims],
                    &out[row * dims..(row + 1) * dims]
                )));
            }
        }
        Ok(image)
    }

    /// The mapping JSON, as `fit --out` writes it (one line and a newline).
    fn to_json(&self) -> PyResult<String> {
        let text = match &self.mapping {
            AnyMapping::Planar(m) => serde_json::to_string(m),
            AnyMapping::Spatial(m) => serde_json::to_string(m),
        }
        .map_err(|e| FitError::new_err(e.to_string()))?;
        Ok(format!("{text}\n"))
    }

    /// A mapping read from its JSON (a `fit --out` file's text), as `apply`
    /// reads it; every parameter must be finite.
    #[classmethod]
    fn from_json(_cls: &Bound<'_, PyType>, text: &str) -> PyResult<Self> {
        AnyMapping::from_json(text).map(Mapping::of).map_err(|e| {
            FitError::new_err(format!(
                "not a mapping JSON: {}",
                crate::errors::chain_text(&e)
            ))
        })
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.mapping == other.mapping
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!("Mapping({})", self.to_json()?.trim_end()))
    }
}

/// What `fit` was asked for, checked.
struct FitRequest {
    model: Model,
    segment_samples: usize,
    options: FitOptions,
    bootstrap: Option<BootstrapOptions>,
}

/// The mapping of `request` in space `S` fitted to one recording's pairs
/// `human`, `robot` (flat, consecutive 120 Hz samples), with its intervals.
fn fit_in<S: EvalSpace>(
    human: &[f64],
    robot: &[f64],
    request: &FitRequest,
) -> Result<(S::Mapping, Option<Vec<ParameterInterval>>), String> {
    let dims = S::DIMS;
    let pairs = Pairs::<S::Point> {
        human_m: human
            .chunks_exact(dims)
            .map(Position::from_coords)
            .collect(),
        robot_m: robot
            .chunks_exact(dims)
            .map(Position::from_coords)
            .collect(),
        sample_index: (0..human.len() / dims)
            .map(|i| u32::try_from(i).unwrap_or(u32::MAX))
            .collect(),
    };
    let stats = FitStats::<S>::from_pairs(pairs.as_ref(), request.segment_samples)
        .map_err(|e| crate::errors::chain_text(&e))?;
    let mapping = S::fit(request.model, &stats, &request.options).map_err(|e| {
        format!(
            "cannot fit the {} mapping: {}",
            request.model,
            crate::errors::chain_text(&e)
        )
    })?;
    let Some(bootstrap) = &request.bootstrap else {
        return Ok((mapping, None));
    };
    let blocks = recording_blocks::<S>(
        [("the pairs", pairs.as_ref())],
        request.segment_samples,
        bootstrap,
    )
    .map_err(|e| crate::errors::chain_text(&e))?;
    let progress = crate::progress::Tqdm::default();
    progress.start("bootstrap", bootstrap.resamples as u64);
    let resamples = resampled_mappings(
        &blocks,
        &[request.model],
        &request.options,
        bootstrap,
        subject_stream(""),
        &progress,
    );
    progress.finish();
    let fitted: Vec<&S::Mapping> = resamples.iter().filter_map(|m| m[0].as_ref()).collect();
    let failed = resamples.len() - fitted.len();
    let uncertainty = model_uncertainty::<S>(mapping.clone(), &fitted, failed, &[]);
    Ok((mapping, Some(uncertainty.parameters)))
}

/// Fits `model` to one recording: `human[i]` and `robot[i]` are the hand
/// positions of pair `i`, shape `(n, 2)` or `(n, 3)`, metres, consecutive
/// samples at `rate_hz` (the core's grid: 120 Hz).
///
/// As `fit --pairs` of a CSV of these pairs: the least-squares fits of the
/// paper (Pierce & Kuchenbecker 2012, eqs. 2–5; docs/design.md §2);
/// `segment_s` is the variable similarity's segment length (default 0.5 s,
/// 3 s in 3-D); the traditional model needs `human_arm_m` and `robot_arm_m`.
/// `ci=True` adds 95 % moving-block bootstrap intervals (`resamples`,
/// `block_s`, `seed`), as `fit --ci`.
#[pyfunction]
#[pyo3(signature = (human, robot, model = "affine", segment_s = None, rate_hz = 120.0,
    human_arm_m = None, robot_arm_m = None, allow_reflection = false, ci = false,
    resamples = 1000, block_s = 2.0, seed = 0))]
#[allow(clippy::too_many_arguments)]
pub fn fit(
    py: Python<'_>,
    human: &Bound<'_, PyAny>,
    robot: &Bound<'_, PyAny>,
    model: &str,
    segment_s: Option<f64>,
    rate_hz: f64,
    human_arm_m: Option<f64>,
    robot_arm_m: Option<f64>,
    allow_reflection: bool,
    ci: bool,
    resamples: usize,
    block_s: f64,
    seed: u64,
) -> PyResult<Mapping> {
    let model = parse_model(model)?;
    let human = arrays::points("human", human, None)?;
    let robot = arrays::points("robot", robot, Some(human.dims))?;
    if human.len() != robot.len() {
        return Err(PyValueError::new_err(format!(
            "human and robot: {} and {} rows; a pair is one row of each",
            human.len(),
            robot.len()
        )));
    }
    if rate_hz != warpbench::SAMPLE_RATE_HZ {
        return Err(PyValueError::new_err(format!(
            "rate_hz: {rate_hz}; the pairs must be samples of the core's 120 Hz grid \
             (resample them first)"
        )));
    }
    let dims = if human.dims == 3 {
        Dims::Spatial
    } else {
        Dims::Planar
    };
    let segment_s = segment_s.unwrap_or(dims.default_segment_s());
    let segment_samples = warpbench::fit::segment_samples(segment_s)
        .map_err(|e| PyValueError::new_err(format!("segment_s: {e}")))?;
    let arms = match (human_arm_m, robot_arm_m) {
        (Some(h), Some(r)) => Some(
            ArmLengths::new(h, r)
                .map_err(|e| PyValueError::new_err(format!("arm lengths: {e}")))?,
        ),
        (None, None) => None,
        _ => {
            return Err(PyValueError::new_err(
                "human_arm_m and robot_arm_m: give both or neither",
            ));
        }
    };
    if model == Model::Traditional && arms.is_none() {
        return Err(PyValueError::new_err(
            "the traditional model needs human_arm_m and robot_arm_m",
        ));
    }
    let request = FitRequest {
        model,
        segment_samples,
        options: FitOptions {
            allow_reflection,
            arms,
        },
        bootstrap: ci
            .then(|| crate::bootstrap::bootstrap_options(resamples, block_s, seed))
            .transpose()?,
    };
    let (h, r) = (human.flat()?, robot.flat()?);
    let fitted = py.detach(|| match dims {
        Dims::Planar => fit_in::<Planar>(h, r, &request).map(|(m, ci)| (AnyMapping::Planar(m), ci)),
        Dims::Spatial => {
            fit_in::<Spatial>(h, r, &request).map(|(m, ci)| (AnyMapping::Spatial(m), ci))
        }
    });
    let (mapping, ci95) = fitted.map_err(FitError::new_err)?;
    Ok(Mapping { mapping, ci95 })
}
