//! The error of a mapping on a validation set (docs/design.md §2):
//! `median_i ‖(f(h_i) − mean f(h)) − (r_i − mean r)‖` — the centres are
//! translated together first (proprioceptive drift), then the median
//! Cartesian distance; for an even count the mean of the two middle values.
//!
//! The medians select among the squared distances and take the root of the
//! one or two chosen ([`median_of_roots`]): the same number as the median
//! of the distances, without a root per pair. An affine
//! mapping commutes with the mean, `f(h) − mean f = M·(h − mean h)`, so its
//! centred error needs no mapped points, and the pairs' centres
//! ([`PairCentres`]) serve every affine mapping on the same pairs. Another
//! mapping's is `‖d_i − mean d‖` with `d_i = f(h_i) − r_i` (the same
//! difference, one pass over the pairs, no centres). The
//! per-pair distances (`*_distances`) are the roots of the same squares.

use nalgebra::{Vector2, Vector3};

use crate::fit::median::median_of_roots;
use crate::fit::spatial::Mapping3;
use crate::fit::{Mapping, PairsRef, Point, Point3};

/// Buffers reused between calls of the medians.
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

/// The means of a validation set's human and robot points, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairCentres<V> {
    pub human_m: V,
    pub robot_m: V,
}

/// The centres of `pairs` in the plane (zero for no pairs).
pub fn pair_centres(pairs: PairsRef<'_>) -> PairCentres<Vector2<f64>> {
    PairCentres {
        human_m: mean2(pairs.human_m),
        robot_m: mean2(pairs.robot_m),
    }
}

/// The centres of `pairs` in space (zero for no pairs).
pub fn pair_centres3(pairs: PairsRef<'_, Point3>) -> PairCentres<Vector3<f64>> {
    PairCentres {
        human_m: mean3(pairs.human_m),
        robot_m: mean3(pairs.robot_m),
    }
}

/// The mean of points in the plane ([`lane_mean`]).
#[inline(always)]
fn mean2(points: &[Point]) -> Vector2<f64> {
    lane_mean(points)
}

/// The mean of points in space ([`lane_mean`]).
#[inline(always)]
fn mean3(points: &[Point3]) -> Vector3<f64> {
    lane_mean(points)
}

/// Points summed at a time into each lane of a mean.
const MEAN_LANES: usize = 4;

/// `Σ p_i / n`, zero for no points. Point `i` is added to lane `i mod 4`,
/// and the lanes as `(l0 + l1) + (l2 + l3)`: four chains of additions instead
/// of one, so the sum runs at the speed of the loads, not of an addition's
/// latency. A fixed order, so the same points give the same bits. Inlined
/// into the AVX2 clones of its callers.
#[inline(always)]
fn lane_mean<const D: usize>(points: &[nalgebra::Point<f64, D>]) -> nalgebra::SVector<f64, D> {
    if points.is_empty() {
        return nalgebra::SVector::zeros();
    }
    let mut lanes = [nalgebra::SVector::<f64, D>::zeros(); MEAN_LANES];
    let chunks = points.chunks_exact(MEAN_LANES);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (lane, p) in lanes.iter_mut().zip(chunk) {
            *lane += p.coords;
        }
    }
    for (lane, p) in lanes.iter_mut().zip(rest) {
        *lane += p.coords;
    }
    let sum = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
    sum / points.len() as f64
}

/// What is made of a validation set's squared distances, in pair order.
trait SquaresSink {
    type Out;
    fn take(self, squares: impl ExactSizeIterator<Item = f64>) -> Self::Out;
}

/// Their median's root ([`median_of_roots`]), the squares held in the buffer.
struct MedianRoot<'a>(&'a mut Vec<u64>);

impl SquaresSink for MedianRoot<'_> {
    type Out = f64;
    // Inlined, so the loop over the pairs is compiled in the AVX2 clone
    // of the caller ([`median_error_at`]), not in a generic `extend`.
    #[inline(always)]
    fn take(self, squares: impl ExactSizeIterator<Item = f64>) -> f64 {
        let bits = self.0;
        bits.clear();
        bits.resize(squares.len(), 0);
        for (bits, square) in bits.iter_mut().zip(squares) {
            *bits = square.to_bits();
        }
        median_of_roots(bits)
    }
}

/// Each one's root, in pair order.
struct Roots;

impl SquaresSink for Roots {
    type Out = Vec<f64>;
    fn take(self, squares: impl ExactSizeIterator<Item = f64>) -> Vec<f64> {
        squares.map(f64::sqrt).collect()
    }
}

/// The squared distances of `mapping` on `pairs` in the plane, given to `sink`:
/// centred `‖(f(h_i) − mean f) − (r_i − mean r)‖²` (an affine map as
/// `‖M·(h_i − mean h) − (r_i − mean r)‖²`, from `centres`), or `‖f(h_i) − r_i‖²`.
#[inline(always)]
fn squares2<K: SquaresSink>(
    mapping: &Mapping,
    pairs: PairsRef<'_>,
    centred: bool,
    centres: Option<&PairCentres<Vector2<f64>>>,
    mapped: &mut Vec<Point>,
    sink: K,
) -> K::Out {
    let n = pairs.len();
    let (human, robot) = (&pairs.human_m[..n], &pairs.robot_m[..n]);
    if !centred {
        mapped.clear();
        mapping.apply_path(human, mapped);
        let mapped = &mapped[..n];
        return sink.take(
            mapped
                .iter()
                .zip(robot)
                .map(|(f, r)| (f - r).norm_squared()),
        );
    }
    match mapping.linear_part() {
        Some(m) => {
            let own;
            let centres = match centres {
                Some(c) => c,
                None => {
                    own = pair_centres(pairs);
                    &own
                }
            };
            let (hc, rc) = (centres.human_m, centres.robot_m);
            sink.take(human.iter().zip(robot).map(|(h, r)| {
                let (dx, dy) = (h.x - hc.x, h.y - hc.y);
                let ex = dx * m[0][0] + dy * m[1][0] - (r.x - rc.x);
                let ey = dx * m[0][1] + dy * m[1][1] - (r.y - rc.y);
                ex * ex + ey * ey
            }))
        }
        None => {
            mapped.clear();
            mapping.apply_path(human, mapped);
            sink.take(centred_squares(&mut mapped[..n], robot))
        }
    }
}

/// The centred squares of a mapping that is not affine, from its images
/// `mapped` of the human points (overwritten):
/// `(f_i − mean f) − (r_i − mean r)` as `d_i − mean d` with
/// `d_i = f_i − r_i`, so the pairs are read once and need no centres.
#[inline(always)]
fn centred_squares<'a, const D: usize>(
    mapped: &'a mut [nalgebra::Point<f64, D>],
    robot: &[nalgebra::Point<f64, D>],
) -> impl ExactSizeIterator<Item = f64> + 'a {
    for (d, r) in mapped.iter_mut().zip(robot) {
        d.coords -= r.coords;
    }
    let md = lane_mean(mapped);
    mapped.iter().map(move |d| (d.coords - md).norm_squared())
}

/// [`squares2`] in space.
#[inline(always)]
fn squares3<K: SquaresSink>(
    mapping: &Mapping3,
    pairs: PairsRef<'_, Point3>,
    centred: bool,
    centres: Option<&PairCentres<Vector3<f64>>>,
    mapped: &mut Vec<Point3>,
    sink: K,
) -> K::Out {
    let n = pairs.len();
    let (human, robot) = (&pairs.human_m[..n], &pairs.robot_m[..n]);
    if !centred {
        mapped.clear();
        mapping.apply_path(human, mapped);
        let mapped = &mapped[..n];
        return sink.take(
            mapped
                .iter()
                .zip(robot)
                .map(|(f, r)| (f - r).norm_squared()),
        );
    }
    match mapping.affine_form() {
        Some((m, _)) => {
            let own;
            let centres = match centres {
                Some(c) => c,
                None => {
                    own = pair_centres3(pairs);
                    &own
                }
            };
            let (hc, rc) = (centres.human_m, centres.robot_m);
            sink.take(
                human
                    .iter()
                    .zip(robot)
                    .map(|(h, r)| (m * (h.coords - hc) - (r.coords - rc)).norm_squared()),
            )
        }
        None => {
            mapped.clear();
            mapping.apply_path(human, mapped);
            sink.take(centred_squares(&mut mapped[..n], robot))
        }
    }
}

/// The error in 3-D (docs/design.md §2.1): as [`median_error`], distances in space,
/// `median_i ‖(f(h_i) − mean f(h)) − (r_i − mean r)‖` (or `‖f(h_i) − r_i‖`).
pub fn median_error3(
    mapping: &Mapping3,
    pairs: PairsRef<'_, Point3>,
    centred: bool,
    scratch: &mut Scratch<Point3>,
) -> f64 {
    median_error3_at(mapping, pairs, centred, None, scratch)
}

/// [`median_error3`] with the pairs' centres known (`None`: computed here if
/// the mapping is affine; another needs none).
///
/// Compiled also for AVX2 (the same bits; see Cargo.toml's `multiversion`;
/// the pairs' lifetime is named, as the clones cannot take `'_`).
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn median_error3_at<'p>(
    mapping: &Mapping3,
    pairs: PairsRef<'p, Point3>,
    centred: bool,
    centres: Option<&PairCentres<Vector3<f64>>>,
    scratch: &mut Scratch<Point3>,
) -> f64 {
    let Scratch {
        squares_bits,
        mapped_m,
    } = scratch;
    squares3(
        mapping,
        pairs,
        centred,
        centres,
        mapped_m,
        MedianRoot(squares_bits),
    )
}

/// The per-pair distances behind [`median_error3`], in pair order, metres.
pub fn distances3(mapping: &Mapping3, pairs: PairsRef<'_, Point3>, centred: bool) -> Vec<f64> {
    squares3(mapping, pairs, centred, None, &mut Vec::new(), Roots)
}

/// The centred median error of `mapping` on `pairs`, metres (NaN for no pairs).
pub fn centred_median_error(mapping: &Mapping, pairs: PairsRef<'_>, scratch: &mut Scratch) -> f64 {
    median_error_at(mapping, pairs, true, None, scratch)
}

/// The median error without the centring: `median_i ‖f(h_i) − r_i‖`, metres
/// (the GUI's "centring off"; it includes the proprioceptive drift).
pub fn uncentred_median_error(
    mapping: &Mapping,
    pairs: PairsRef<'_>,
    scratch: &mut Scratch,
) -> f64 {
    median_error_at(mapping, pairs, false, None, scratch)
}

/// The centred (docs/design.md §2) or the uncentred median error.
pub fn median_error(
    mapping: &Mapping,
    pairs: PairsRef<'_>,
    centred: bool,
    scratch: &mut Scratch,
) -> f64 {
    median_error_at(mapping, pairs, centred, None, scratch)
}

/// [`median_error`] with the pairs' centres known (`None`: computed here if
/// the mapping is linear; another needs none).
///
/// Compiled also for AVX2 (the same bits; see Cargo.toml's `multiversion`;
/// the pairs' lifetime is named, as the clones cannot take `'_`).
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn median_error_at<'p>(
    mapping: &Mapping,
    pairs: PairsRef<'p>,
    centred: bool,
    centres: Option<&PairCentres<Vector2<f64>>>,
    scratch: &mut Scratch,
) -> f64 {
    let Scratch {
        squares_bits,
        mapped_m,
    } = scratch;
    squares2(
        mapping,
        pairs,
        centred,
        centres,
        mapped_m,
        MedianRoot(squares_bits),
    )
}

/// The per-pair distances behind the error, in pair order, metres:
/// `‖(f(h_i) − mean f(h)) − (r_i − mean r)‖` (what the Rerun `error/<model>` series shows).
pub fn centred_distances(mapping: &Mapping, pairs: PairsRef<'_>) -> Vec<f64> {
    squares2(mapping, pairs, true, None, &mut Vec::new(), Roots)
}

/// The per-pair distances without the centring, `‖f(h_i) − r_i‖`, metres.
pub fn uncentred_distances(mapping: &Mapping, pairs: PairsRef<'_>) -> Vec<f64> {
    squares2(mapping, pairs, false, None, &mut Vec::new(), Roots)
}

/// The mapped human path as the error sees it: `f(h_i) − mean f(h) + mean r`,
/// translated so its centre is the robot's (Figs. 5–8 draw it so); uncentred, `f(h_i)`.
pub fn mapped_path(mapping: &Mapping, pairs: PairsRef<'_>, centred: bool) -> Vec<Point> {
    let mapped = mapping.apply_all(pairs.human_m);
    if !centred || mapped.is_empty() {
        return mapped;
    }
    let shift = mean2(pairs.robot_m) - mean2(&mapped);
    mapped.into_iter().map(|p| p + shift).collect()
}

/// The median by selection (numpy's median; the fitting core's).
pub use crate::fit::median::median_by_selection;
