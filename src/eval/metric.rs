//! The error of a mapping on a validation set (docs/design.md §2):
//! `median_i ‖(f(h_i) − mean f(h)) − (r_i − mean r)‖` — the centres are
//! translated together first (proprioceptive drift), then the median
//! Cartesian distance; for an even count the mean of the two middle values.
//!
//! The medians select among the squared distances and take the root of the
//! one or two chosen ([`median_of_roots`]): the same number as the median of
//! the distances, without a root per pair. The per-pair distances
//! (`*_distances`) are the roots of the same squares.

use crate::fit::median::median_of_roots;
use crate::fit::spatial::Mapping3;
use crate::fit::{Mapping, PairsRef, Point, Point3};

/// Buffers reused between calls of [`centred_median_error`].
#[derive(Clone, Debug)]
pub struct Scratch<P = Point> {
    /// Squared distances, square metres, as `f64` bits ([`median_of_roots`]).
    squares_bits: Vec<u64>,
    mapped_m: Vec<P>,
}

impl<P> Default for Scratch<P> {
    fn default() -> Self {
        Self {
            squares_bits: Vec::new(),
            mapped_m: Vec::new(),
        }
    }
}

/// The roots of squared distances held as bits, metres.
fn roots(squares_bits: &[u64]) -> Vec<f64> {
    squares_bits
        .iter()
        .map(|&b| f64::from_bits(b).sqrt())
        .collect()
}

/// The error in 3-D (docs/design.md §2.1): as [`median_error`], distances in space,
/// `median_i ‖(f(h_i) − mean f(h)) − (r_i − mean r)‖` (or `‖f(h_i) − r_i‖`).
pub fn median_error3(
    mapping: &Mapping3,
    pairs: PairsRef<'_, Point3>,
    centred: bool,
    scratch: &mut Scratch<Point3>,
) -> f64 {
    squares3_into(mapping, pairs, centred, scratch);
    median_of_roots(&mut scratch.squares_bits)
}

/// The per-pair distances behind [`median_error3`], in pair order, metres.
pub fn distances3(mapping: &Mapping3, pairs: PairsRef<'_, Point3>, centred: bool) -> Vec<f64> {
    let mut scratch = Scratch::default();
    squares3_into(mapping, pairs, centred, &mut scratch);
    roots(&scratch.squares_bits)
}

fn squares3_into(
    mapping: &Mapping3,
    pairs: PairsRef<'_, Point3>,
    centred: bool,
    scratch: &mut Scratch<Point3>,
) {
    let Scratch {
        squares_bits: squares,
        mapped_m: mapped,
    } = scratch;
    mapped.clear();
    match mapping.affine_form() {
        Some((m, t)) => mapped.extend(pairs.human_m.iter().map(|h| Point3::from(m * h.coords + t))),
        None => mapped.extend(pairs.human_m.iter().map(|&h| mapping.apply(h))),
    }
    squares.clear();
    let n = mapped.len();
    if n == 0 {
        return;
    }
    let mean = |points: &[Point3]| {
        points
            .iter()
            .fold(nalgebra::Vector3::zeros(), |acc, p| acc + p.coords)
            / n as f64
    };
    let shift = if centred {
        mean(pairs.robot_m) - mean(mapped)
    } else {
        nalgebra::Vector3::zeros()
    };
    squares.extend(
        mapped
            .iter()
            .zip(pairs.robot_m)
            .map(|(f, r)| (f + shift - r).norm_squared().to_bits()),
    );
}

/// The centred median error of `mapping` on `pairs`, metres (NaN for no pairs).
pub fn centred_median_error(mapping: &Mapping, pairs: PairsRef<'_>, scratch: &mut Scratch) -> f64 {
    centred_squares_into(mapping, pairs, scratch);
    median_of_roots(&mut scratch.squares_bits)
}

/// The median error without the centring: `median_i ‖f(h_i) − r_i‖`, metres
/// (the GUI's "centring off"; it includes the proprioceptive drift).
pub fn uncentred_median_error(
    mapping: &Mapping,
    pairs: PairsRef<'_>,
    scratch: &mut Scratch,
) -> f64 {
    let Scratch {
        squares_bits: squares,
        mapped_m: mapped,
    } = scratch;
    mapped.clear();
    mapping.apply_path(pairs.human_m, mapped);
    squares.clear();
    squares.extend(
        mapped
            .iter()
            .zip(pairs.robot_m)
            .map(|(f, r)| (f - r).norm_squared().to_bits()),
    );
    median_of_roots(squares)
}

/// The centred (docs/design.md §2) or the uncentred median error.
pub fn median_error(
    mapping: &Mapping,
    pairs: PairsRef<'_>,
    centred: bool,
    scratch: &mut Scratch,
) -> f64 {
    if centred {
        centred_median_error(mapping, pairs, scratch)
    } else {
        uncentred_median_error(mapping, pairs, scratch)
    }
}

/// The per-pair distances behind the error, in pair order, metres:
/// `‖(f(h_i) − mean f(h)) − (r_i − mean r)‖` (what the Rerun `error/<model>` series shows).
pub fn centred_distances(mapping: &Mapping, pairs: PairsRef<'_>) -> Vec<f64> {
    let mut scratch = Scratch::default();
    centred_squares_into(mapping, pairs, &mut scratch);
    roots(&scratch.squares_bits)
}

/// The per-pair distances without the centring, `‖f(h_i) − r_i‖`, metres.
pub fn uncentred_distances(mapping: &Mapping, pairs: PairsRef<'_>) -> Vec<f64> {
    mapping
        .apply_all(pairs.human_m)
        .iter()
        .zip(pairs.robot_m)
        .map(|(f, r)| (f - r).norm())
        .collect()
}

/// The mapped human path as the error sees it: `f(h_i) − mean f(h) + mean r`,
/// translated so its centre is the robot's (Figs. 5–8 draw it so); uncentred, `f(h_i)`.
pub fn mapped_path(mapping: &Mapping, pairs: PairsRef<'_>, centred: bool) -> Vec<Point> {
    let mapped = mapping.apply_all(pairs.human_m);
    if !centred || mapped.is_empty() {
        return mapped;
    }
    let n = mapped.len() as f64;
    let centre = |points: &[Point]| {
        points
            .iter()
            .fold(nalgebra::Vector2::zeros(), |acc, p| acc + p.coords)
            / n
    };
    let shift = centre(pairs.robot_m) - centre(&mapped);
    mapped.into_iter().map(|p| p + shift).collect()
}

fn centred_squares_into(mapping: &Mapping, pairs: PairsRef<'_>, scratch: &mut Scratch) {
    let n = pairs.len();
    let Scratch {
        squares_bits: squares,
        mapped_m: mapped,
    } = scratch;
    squares.clear();
    if n == 0 {
        return;
    }
    // Summed in order, as a plain loop (a `dyn Iterator` cost a call a point).
    let mean = |points: &[Point]| {
        let sum = points
            .iter()
            .fold(nalgebra::Vector2::zeros(), |acc, p| acc + p.coords);
        sum / n as f64
    };
    let robot_mean = mean(pairs.robot_m);
    match mapping.linear_part() {
        // An affine map commutes with the mean: f(h) − mean f = M·(h − h̄).
        Some(m) => {
            let human_mean = mean(pairs.human_m);
            squares.extend(pairs.human_m.iter().zip(pairs.robot_m).map(|(h, r)| {
                let (dx, dy) = (h.x - human_mean.x, h.y - human_mean.y);
                let ex = dx * m[0][0] + dy * m[1][0] - (r.x - robot_mean.x);
                let ey = dx * m[0][1] + dy * m[1][1] - (r.y - robot_mean.y);
                (ex * ex + ey * ey).to_bits()
            }));
        }
        None => {
            mapped.clear();
            mapping.apply_path(pairs.human_m, mapped);
            let mapped_mean = mean(mapped);
            squares.extend(mapped.iter().zip(pairs.robot_m).map(|(f, r)| {
                ((f.coords - mapped_mean) - (r.coords - robot_mean))
                    .norm_squared()
                    .to_bits()
            }));
        }
    }
}

/// The median by selection (numpy's median; the fitting core's).
pub use crate::fit::median::median_by_selection;
