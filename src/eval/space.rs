//! What the validation needs of a dimension ([`fit::Space`]) beyond the
//! fits: positions the pre-processing carries, and the error of a mapping
//! (docs/design.md §2: distances in the plane, or in space for §2.1).

use crate::fit::{self, PairsRef, Planar, Spatial};
use crate::prep::SamplePosition;

use super::metric::{self, Scratch};
use super::recovery;
use crate::study::Subject;
use crate::truth::TrueWarp;

/// A dimension the protocol runs in: [`Planar`] (the paper) or [`Spatial`].
pub trait EvalSpace: fit::Space<Point: SamplePosition> {
    /// The means of a validation set's human and robot points
    /// ([`metric::PairCentres`]), shared by the mappings evaluated on it.
    type Centres: Copy + Send + Sync;
    /// The centres of `pairs`.
    fn centres(pairs: PairsRef<'_, Self::Point>) -> Self::Centres;
    /// The centred (or uncentred) median error of `mapping` on `pairs`, metres.
    fn median_error(
        mapping: &Self::Mapping,
        pairs: PairsRef<'_, Self::Point>,
        centred: bool,
        scratch: &mut Scratch<Self::Point>,
    ) -> f64 {
        Self::median_error_at(mapping, pairs, centred, None, scratch)
    }
    /// [`EvalSpace::median_error`] with the pairs' centres known (`None`: computed).
    fn median_error_at(
        mapping: &Self::Mapping,
        pairs: PairsRef<'_, Self::Point>,
        centred: bool,
        centres: Option<&Self::Centres>,
        scratch: &mut Scratch<Self::Point>,
    ) -> f64;
    /// The per-pair distances behind [`EvalSpace::median_error`], in pair order, metres.
    fn distances_m(
        mapping: &Self::Mapping,
        pairs: PairsRef<'_, Self::Point>,
        centred: bool,
    ) -> Vec<f64>;
    /// What alone sets `mapping`'s error on given pairs, when that is less
    /// than the whole mapping: two mappings with the same key have the same
    /// error, bit for bit. In the plane, centred, an affine mapping's error
    /// is computed from its linear part alone (the offset cancels before any
    /// rounding), in space too; otherwise `None`. The key is the linear
    /// part's entries as bits (the plane's four, then zeros).
    fn error_key(mapping: &Self::Mapping, centred: bool) -> Option<[u64; 9]>;
    /// `‖f(h) − r‖²` of `mapping` = f, square metres.
    fn squared_error_m2(mapping: &Self::Mapping, h: Self::Point, r: Self::Point) -> f64;
    /// The lattice points of a true warp (and their images) in the subject's
    /// workspace, where the recovery measures: in the plane, the bounding box
    /// of the subject's human data; in space, within 5 cm of a sample (a
    /// box there is mostly empty, as the 3-D study moves in three planes).
    fn lattice_inside(
        subject: &Subject<Self::Point>,
        true_warp: &TrueWarp<Self::Point>,
    ) -> Vec<(Self::Point, Self::Point)>;
    /// The warp lattice's nodes the workbench draws uncertainty ellipses at.
    fn ellipse_nodes() -> Vec<Self::Point>;
}

impl EvalSpace for Planar {
    type Centres = metric::PairCentres<nalgebra::Vector2<f64>>;
    fn centres(pairs: PairsRef<'_>) -> Self::Centres {
        metric::pair_centres(pairs)
    }
    fn median_error_at(
        mapping: &fit::Mapping,
        pairs: PairsRef<'_>,
        centred: bool,
        centres: Option<&Self::Centres>,
        scratch: &mut Scratch,
    ) -> f64 {
        metric::median_error_at(mapping, pairs, centred, centres, scratch)
    }
    fn distances_m(mapping: &fit::Mapping, pairs: PairsRef<'_>, centred: bool) -> Vec<f64> {
        if centred {
            metric::centred_distances(mapping, pairs)
        } else {
            metric::uncentred_distances(mapping, pairs)
        }
    }
    fn error_key(mapping: &fit::Mapping, centred: bool) -> Option<[u64; 9]> {
        let m = mapping.linear_part().filter(|_| centred)?;
        let mut key = [0; 9];
        for (k, v) in key.iter_mut().zip([m[0][0], m[0][1], m[1][0], m[1][1]]) {
            *k = v.to_bits();
        }
        Some(key)
    }
    fn squared_error_m2(mapping: &fit::Mapping, h: fit::Point, r: fit::Point) -> f64 {
        (mapping.apply(h) - r).norm_squared()
    }
    fn ellipse_nodes() -> Vec<fit::Point> {
        fit::grid::planar_ellipse_nodes()
    }
    fn lattice_inside(subject: &Subject, true_warp: &TrueWarp) -> Vec<(fit::Point, fit::Point)> {
        recovery::lattice_inside(subject, true_warp)
    }
}

impl EvalSpace for Spatial {
    type Centres = metric::PairCentres<nalgebra::Vector3<f64>>;
    fn centres(pairs: PairsRef<'_, fit::Point3>) -> Self::Centres {
        metric::pair_centres3(pairs)
    }
    fn median_error_at(
        mapping: &fit::spatial::Mapping3,
        pairs: PairsRef<'_, fit::Point3>,
        centred: bool,
        centres: Option<&Self::Centres>,
        scratch: &mut Scratch<fit::Point3>,
    ) -> f64 {
        metric::median_error3_at(mapping, pairs, centred, centres, scratch)
    }
    fn distances_m(
        mapping: &fit::spatial::Mapping3,
        pairs: PairsRef<'_, fit::Point3>,
        centred: bool,
    ) -> Vec<f64> {
        metric::distances3(mapping, pairs, centred)
    }
    fn error_key(mapping: &fit::spatial::Mapping3, centred: bool) -> Option<[u64; 9]> {
        let (m, _) = mapping.affine_form().filter(|_| centred)?;
        let mut key = [0; 9];
        for (k, v) in key.iter_mut().zip(m.iter()) {
            *k = v.to_bits();
        }
        Some(key)
    }
    fn squared_error_m2(mapping: &fit::spatial::Mapping3, h: fit::Point3, r: fit::Point3) -> f64 {
        (mapping.apply(h) - r).norm_squared()
    }
    fn lattice_inside(
        subject: &Subject<fit::Point3>,
        true_warp: &TrueWarp<fit::Point3>,
    ) -> Vec<(fit::Point3, fit::Point3)> {
        recovery::lattice_inside3(subject, true_warp)
    }
    fn ellipse_nodes() -> Vec<fit::Point3> {
        fit::grid::spatial_ellipse_nodes()
    }
}
