//! `warp_grid`: the lattice of the warp figures (paper Table I, Figs. 9–11)
//! and its image under a mapping, as arrays.

use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use warpbench::fit::grid::{
    Grid, GridSpec, LATTICE3_SLICES_Z_M, LATTICE3_X_M, LATTICE3_Y_M, lattice_nodes,
};
use warpbench::fit::{AnyMapping, Point3};

use crate::arrays;
use crate::mapping::Mapping;

/// A lattice's nodes and their images, `(k, dims)` each.
type LatticeAndImage<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// Most lattice nodes a call makes.
const MAX_NODES: usize = 10_000_000;

/// The 3-D lattice: on each of `slices_z_m`, the x-by-y nodes of the
/// rectangle at `spacing_m` (both edges included).
fn lattice3(spec: &GridSpec, slices_z_m: &[f64]) -> Vec<Point3> {
    let planar = lattice_nodes(spec);
    slices_z_m
        .iter()
        .flat_map(|&z| planar.iter().map(move |p| Point3::new(p.x, p.y, z)))
        .collect()
}

/// The warp lattice at `spacing_m` over `extent_m = (x_min, x_max, y_min,
/// y_max)` (human shoulder frame, metres; default the workbench's: x −0.4 to
/// 0.6, y 0 to 0.8 in the plane; x −0.2 to 0.4, y 0.2 to 0.7 on the 3-D
/// lattice's slices z = −0.15, −0.05, 0.05) and its image under `mapping`:
/// `(lattice, image)`, two `(k, dims)` arrays, column by column (slice by
/// slice in 3-D). A side that is not a whole number of spacings gets the
/// nearest whole division; both edges are always nodes.
#[pyfunction]
#[pyo3(signature = (mapping, spacing_m = 0.05, extent_m = None))]
pub fn warp_grid<'py>(
    py: Python<'py>,
    mapping: &Mapping,
    spacing_m: f64,
    extent_m: Option<(f64, f64, f64, f64)>,
) -> PyResult<LatticeAndImage<'py>> {
    let spatial = matches!(mapping.mapping, AnyMapping::Spatial(_));
    let (x_min_m, x_max_m, y_min_m, y_max_m) = extent_m.unwrap_or(if spatial {
        (
            LATTICE3_X_M.0,
            LATTICE3_X_M.1,
            LATTICE3_Y_M.0,
            LATTICE3_Y_M.1,
        )
    } else {
        let d = GridSpec::default();
        (d.x_min_m, d.x_max_m, d.y_min_m, d.y_max_m)
    });
    let spec = GridSpec {
        x_min_m,
        x_max_m,
        y_min_m,
        y_max_m,
        pitch_m: spacing_m,
        vertices_per_pitch: 1,
    };
    Grid::regular(&spec).map_err(|e| PyValueError::new_err(format!("spacing_m, extent_m: {e}")))?;
    let per_slice = (((x_max_m - x_min_m) / spacing_m).round() + 1.0)
        * (((y_max_m - y_min_m) / spacing_m).round() + 1.0);
    if per_slice * 3.0 > MAX_NODES as f64 {
        return Err(PyValueError::new_err(format!(
            "spacing_m, extent_m: too many nodes ({spacing_m} m spacing: over {MAX_NODES})"
        )));
    }
    let (lattice, image, dims) = match &mapping.mapping {
        AnyMapping::Planar(m) => {
            let nodes = lattice_nodes(&spec);
            let image: Vec<f64> = nodes
                .iter()
                .flat_map(|p| {
                    let q = m.apply(*p);
                    [q.x, q.y]
                })
                .collect();
            (
                nodes.iter().flat_map(|p| [p.x, p.y]).collect::<Vec<_>>(),
                image,
                2,
            )
        }
        AnyMapping::Spatial(m) => {
            let nodes = lattice3(&spec, &LATTICE3_SLICES_Z_M);
            let image: Vec<f64> = nodes
                .iter()
                .flat_map(|p| {
                    let q = m.apply(*p);
                    [q.x, q.y, q.z]
                })
                .collect();
            (
                nodes
                    .iter()
                    .flat_map(|p| [p.x, p.y, p.z])
                    .collect::<Vec<_>>(),
                image,
                3,
            )
        }
    };
    Ok((
        arrays::array2(py, lattice, dims)?,
        arrays::array2(py, image, dims)?,
    ))
}
