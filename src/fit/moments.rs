//! Sufficient statistics of paired samples: count, means and centred
//! co-moments of `z = (h_x, h_y, r_x, r_y)` — in 3-D (docs/design.md §2.1)
//! `z = (h_x, h_y, h_z, r_x, r_y, r_z)`: `C` components, `C/2` per position.
//!
//! Every global fit (traditional, similarity, affine) is a function of these
//! alone, so a fit on many recordings combined — or on all but one — adds or
//! subtracts [`Moments`] instead of re-reading points. Moments are kept
//! centred and merged with the pairwise update of Chan, Golub & LeVeque
//! (1979), `S = S_a + S_b + δ δᵀ · n_a n_b / n` with `δ = mean_b − mean_a`,
//! which stays accurate when the data sit far from the origin.

use std::ops::{Add, AddAssign, Sub, SubAssign};

use super::{PairsRef, Point, Point3, Position};

/// Index of a component of `z = (h_x, h_y, r_x, r_y)`.
pub const HX: usize = 0;
pub const HY: usize = 1;
pub const RX: usize = 2;
pub const RY: usize = 3;

/// Count, means and centred co-moments `S_jk = Σ (z_j − z̄_j)(z_k − z̄_k)`
/// of `C` components: 4 for planar pairs, 6 for spatial ones ([`Moments3`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments<const C: usize = 4> {
    count: u64,
    mean: [f64; C],
    comoment: [[f64; C]; C],
}

/// The moments of 3-D pairs.
pub type Moments3 = Moments<6>;

impl<const C: usize> Default for Moments<C> {
    fn default() -> Self {
        Self {
            count: 0,
            mean: [0.0; C],
            comoment: [[0.0; C]; C],
        }
    }
}

/// Pairs accumulated per lane before the lanes are combined; independent
/// lanes let the compiler keep several sums in flight (and vectorize).
const LANES: usize = 4;

impl<const C: usize> Moments<C> {
    /// Coordinates per position, `C/2`.
    pub const DIMS: usize = C / 2;

    /// The moments of nothing (the neutral element of `+`).
    pub fn empty() -> Self {
        Self::default()
    }

    /// One pass over the pairs. Sums are taken about the first pair (a shift
    /// that keeps the raw sums small), then centred.
    ///
    /// Non-finite input gives non-finite moments; [`Moments::is_finite`] tells.
    pub fn from_pairs<P: Position>(pairs: PairsRef<'_, P>) -> Self {
        Self::from_points(pairs.human_m, pairs.robot_m)
    }

    /// As [`Moments::from_pairs`], from the two point slices (equal length).
    pub fn from_points<P: Position>(human_m: &[P], robot_m: &[P]) -> Self {
        // Checked at compile time: C components are two positions of C/2 coordinates.
        const {
            assert!(
                2 * P::DIMS == C,
                "moments of C components take (C/2)-D points"
            )
        };
        let dims = C / 2;
        let n = human_m.len().min(robot_m.len());
        if n == 0 {
            return Self::empty();
        }
        let component = |h: &P, r: &P, j: usize| {
            if j < dims {
                h.coord(j)
            } else {
                r.coord(j - dims)
            }
        };
        let shift: [f64; C] = std::array::from_fn(|j| component(&human_m[0], &robot_m[0], j));

        // Raw sums of the shifted components: s1[j] = Σ d_j, s2[j][k] = Σ d_j d_k (j ≤ k).
        let mut s1 = [[0.0f64; LANES]; C];
        let mut s2 = [[[0.0f64; LANES]; C]; C];
        let mut add = |lane: usize, h: &P, r: &P| {
            let d: [f64; C] = std::array::from_fn(|j| component(h, r, j) - shift[j]);
            for j in 0..C {
                s1[j][lane] += d[j];
                for k in j..C {
                    s2[j][k][lane] += d[j] * d[k];
                }
            }
        };
        let (h_chunks, h_rest) = human_m[..n].split_at(n - n % LANES);
        let (r_chunks, r_rest) = robot_m[..n].split_at(n - n % LANES);
        for (hc, rc) in h_chunks
            .chunks_exact(LANES)
            .zip(r_chunks.chunks_exact(LANES))
        {
            for lane in 0..LANES {
                add(lane, &hc[lane], &rc[lane]);
            }
        }
        for (h, r) in h_rest.iter().zip(r_rest) {
            add(0, h, r);
        }

        let sum = |lanes: &[f64; LANES]| lanes.iter().sum::<f64>();
        let s1: [f64; C] = std::array::from_fn(|j| sum(&s1[j]));
        // Only j ≤ k was summed; the products are symmetric.
        let products =
            std::array::from_fn(|j| std::array::from_fn(|k| sum(&s2[j.min(k)][j.max(k)])));
        Self::from_shifted_sums(n as u64, shift, s1, products)
    }

    /// Moments from raw sums about a shift `s`: `sum[j] = Σ (z_j − s_j)` and
    /// `products[j][k] = Σ (z_j − s_j)(z_k − s_k)` over `count` pairs
    /// (for callers that obtain the sums another way, e.g. by correlation).
    pub fn from_shifted_sums(
        count: u64,
        shift: [f64; C],
        sum: [f64; C],
        products: [[f64; C]; C],
    ) -> Self {
        if count == 0 {
            return Self::empty();
        }
        let count_f = count as f64;
        Self {
            count,
            mean: std::array::from_fn(|j| shift[j] + sum[j] / count_f),
            comoment: std::array::from_fn(|j| {
                std::array::from_fn(|k| products[j][k] - sum[j] * sum[k] / count_f)
            }),
        }
    }

    /// Components of the flat raw sums [`Moments::from_flat_shifted_sums`]
    /// takes: the `C` first-order sums, then the `C(C+1)/2` products `j ≤ k`.
    pub const FLAT_SUMS: usize = C + C * (C + 1) / 2;

    /// [`Moments::from_shifted_sums`] from flat sums (the layout of
    /// [`Moments::FLAT_SUMS`]): `flat[j] = Σ (z_j − s_j)`, then
    /// `Σ (z_j − s_j)(z_k − s_k)` for `j ≤ k`, row by row.
    pub fn from_flat_shifted_sums(count: u64, shift: &[f64], flat: &[f64]) -> Self {
        let sum: [f64; C] = std::array::from_fn(|j| flat[j]);
        // Row a of the upper triangle starts after Σ_{i<a} (C − i) = a·C − a(a − 1)/2 entries.
        let upper = |j: usize, k: usize| {
            let (a, b) = (j.min(k), j.max(k));
            flat[C + a * C - a * a.saturating_sub(1) / 2 + (b - a)]
        };
        let products = std::array::from_fn(|j| std::array::from_fn(|k| upper(j, k)));
        Self::from_shifted_sums(count, std::array::from_fn(|j| shift[j]), sum, products)
    }

    /// The mean of component `j` (`HX` … `RY`; in 3-D human x, y, z then robot x, y, z).
    pub fn mean(&self, j: usize) -> f64 {
        self.mean[j]
    }

    /// Number of pairs.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Centred co-moment `Σ (z_j − z̄_j)(z_k − z̄_k)`, components [`HX`] … [`RY`].
    pub fn comoment(&self, j: usize, k: usize) -> f64 {
        self.comoment[j][k]
    }

    /// Sum of squared distances of the human points from their mean, m².
    pub fn human_spread_m2(&self) -> f64 {
        (1..C / 2).fold(self.comoment[0][0], |acc, j| acc + self.comoment[j][j])
    }

    /// Sum of squared distances of the robot points from their mean, m².
    pub fn robot_spread_m2(&self) -> f64 {
        let d = C / 2;
        (d + 1..C).fold(self.comoment[d][d], |acc, j| acc + self.comoment[j][j])
    }

    /// The human block of the co-moments, `Σ (h − h̄)(h − h̄)ᵀ` (row `j`, column `k`).
    pub fn human_scatter(&self, j: usize, k: usize) -> f64 {
        self.comoment[j][k]
    }

    /// The cross block, `Σ (h_j − h̄_j)(r_k − r̄_k)`.
    pub fn cross(&self, j: usize, k: usize) -> f64 {
        self.comoment[j][C / 2 + k]
    }

    /// Root-mean-square distance of the human points from their mean, metres.
    pub fn human_rms_spread_m(&self) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        (self.human_spread_m2().max(0.0) / self.count as f64).sqrt()
    }

    /// True when every mean and co-moment is finite.
    pub fn is_finite(&self) -> bool {
        self.mean
            .iter()
            .chain(self.comoment.iter().flatten())
            .all(|v| v.is_finite())
    }
}

impl Moments<4> {
    /// Mean human position, metres.
    pub fn mean_human_m(&self) -> Point {
        Point::new(self.mean[HX], self.mean[HY])
    }

    /// Mean robot position, metres.
    pub fn mean_robot_m(&self) -> Point {
        Point::new(self.mean[RX], self.mean[RY])
    }
}

impl Moments<6> {
    /// Mean human position, metres.
    pub fn mean_human_m(&self) -> Point3 {
        Point3::new(self.mean[0], self.mean[1], self.mean[2])
    }

    /// Mean robot position, metres.
    pub fn mean_robot_m(&self) -> Point3 {
        Point3::new(self.mean[3], self.mean[4], self.mean[5])
    }
}

impl<const C: usize> AddAssign for Moments<C> {
    /// Moments of the union of two disjoint sets of pairs.
    fn add_assign(&mut self, other: Self) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = other;
            return;
        }
        let (na, nb) = (self.count as f64, other.count as f64);
        let n = na + nb;
        let delta: [f64; C] = std::array::from_fn(|j| other.mean[j] - self.mean[j]);
        for j in 0..C {
            for k in 0..C {
                self.comoment[j][k] += other.comoment[j][k] + delta[j] * delta[k] * na * nb / n;
            }
            self.mean[j] += delta[j] * nb / n;
        }
        self.count += other.count;
    }
}

impl<const C: usize> SubAssign for Moments<C> {
    /// Moments of `self` with the pairs of `other` (a subset of it) removed:
    /// the inverse of `+=`. Removing everything gives [`Moments::empty`].
    fn sub_assign(&mut self, other: Self) {
        if other.count == 0 {
            return;
        }
        if other.count >= self.count {
            *self = Self::empty();
            return;
        }
        let (n, nb) = (self.count as f64, other.count as f64);
        let na = n - nb;
        let mean_a: [f64; C] =
            std::array::from_fn(|j| (n * self.mean[j] - nb * other.mean[j]) / na);
        let delta: [f64; C] = std::array::from_fn(|j| other.mean[j] - mean_a[j]);
        for j in 0..C {
            for k in 0..C {
                self.comoment[j][k] -= other.comoment[j][k] + delta[j] * delta[k] * na * nb / n;
            }
        }
        self.mean = mean_a;
        self.count -= other.count;
    }
}

impl<const C: usize> Add for Moments<C> {
    type Output = Self;
    fn add(mut self, other: Self) -> Self {
        self += other;
        self
    }
}

impl<const C: usize> Sub for Moments<C> {
    type Output = Self;
    fn sub(mut self, other: Self) -> Self {
        self -= other;
        self
    }
}

impl<const C: usize> std::iter::Sum for Moments<C> {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::empty(), |acc, m| acc + m)
    }
}
