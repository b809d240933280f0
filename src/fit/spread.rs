//! The spread of a point's bootstrap images: their sample covariance (two
//! passes, the mean then the deviations from it, as `numpy.cov` takes it),
//! and the 95 % ellipse (2-D) or ellipsoid (3-D) it gives,
//! `x: (x − μ)ᵀ Σ⁻¹ (x − μ) ≤ χ²_d(0.95)` — radius √χ²₂(0.95) = 2.4477
//! standard deviations in the plane, √χ²₃(0.95) = 2.7955 in space.

use nalgebra::{Matrix2, Matrix3, SymmetricEigen};

/// `√χ²₂(0.95) = √(−2 ln 0.05)`: a 95 % ellipse's radius in standard deviations.
pub const RADIUS_95_2D: f64 = 2.447_746_830_680_816;

/// `√χ²₃(0.95)`: a 95 % ellipsoid's radius in standard deviations.
pub const RADIUS_95_3D: f64 = 2.795_483_482_915_107;

/// The most coordinates a point of [`sample_covariance`] has (the plane's 2, space's 3).
pub const MAX_DIMS: usize = 3;

/// The sample covariance (divisor `n − 1`) of the first `dims` (≤
/// [`MAX_DIMS`]) coordinates of `points`, row-major `dims × dims`, m²:
/// `Σ (x − x̄)(x − x̄)ᵀ / (n − 1)`; zeros below two points.
pub fn sample_covariance(points: &[[f64; MAX_DIMS]], dims: usize) -> Vec<f64> {
    assert!(dims <= MAX_DIMS, "a spread of {dims} coordinates");
    let mut covariance = vec![0.0; dims * dims];
    if points.len() < 2 {
        return covariance;
    }
    let n = points.len() as f64;
    let mut mean = [0.0; MAX_DIMS];
    for p in points {
        for (m, x) in mean.iter_mut().zip(p) {
            *m += x;
        }
    }
    for m in &mut mean {
        *m /= n;
    }
    let mut comoment = [[0.0; MAX_DIMS]; MAX_DIMS];
    for p in points {
        let d = [p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]];
        for (row, dj) in comoment.iter_mut().zip(d) {
            for (c, dk) in row.iter_mut().zip(d) {
                *c += dj * dk;
            }
        }
    }
    for (j, row) in covariance.chunks_exact_mut(dims).enumerate() {
        for (k, c) in row.iter_mut().enumerate() {
            *c = comoment[j][k] / (n - 1.0);
        }
    }
    covariance
}

/// A 95 % ellipse: semi-axes (major first) along unit directions, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse {
    pub semi_axes_m: [f64; 2],
    /// The major axis's angle from +x, radians.
    pub angle_rad: f64,
}

impl Ellipse {
    /// The 95 % ellipse of a 2×2 covariance (row-major), m².
    pub fn from_covariance(covariance: &[f64]) -> Self {
        let m = Matrix2::new(covariance[0], covariance[1], covariance[2], covariance[3]);
        let eigen = SymmetricEigen::new(0.5 * (m + m.transpose()));
        let (major, minor) = if eigen.eigenvalues[0] >= eigen.eigenvalues[1] {
            (0, 1)
        } else {
            (1, 0)
        };
        let axis = |i: usize| RADIUS_95_2D * eigen.eigenvalues[i].max(0.0).sqrt();
        let v = eigen.eigenvectors.column(major);
        Self {
            semi_axes_m: [axis(major), axis(minor)],
            angle_rad: v[1].atan2(v[0]),
        }
    }

    /// `points` points around the ellipse centred on `centre`, closed (the
    /// first repeated at the end).
    pub fn outline(&self, centre: [f64; 2], points: usize) -> Vec<[f64; 2]> {
        let (s, c) = self.angle_rad.sin_cos();
        (0..=points)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / points as f64;
                let (a, b) = (self.semi_axes_m[0] * t.cos(), self.semi_axes_m[1] * t.sin());
                [centre[0] + a * c - b * s, centre[1] + a * s + b * c]
            })
            .collect()
    }
}

/// A 95 % ellipsoid: its three semi-axes as vectors (longest first), metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipsoid {
    pub axes_m: [[f64; 3]; 3],
}

impl Ellipsoid {
    /// The 95 % ellipsoid of a 3×3 covariance (row-major), m².
    pub fn from_covariance(covariance: &[f64]) -> Self {
        let m = Matrix3::from_row_slice(&covariance[..9]);
        let eigen = SymmetricEigen::new(0.5 * (m + m.transpose()));
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let axes_m = order.map(|i| {
            let v = eigen.eigenvectors.column(i)
                * (RADIUS_95_3D * eigen.eigenvalues[i].max(0.0).sqrt());
            [v[0], v[1], v[2]]
        });
        Self { axes_m }
    }

    /// The semi-axes' lengths (longest first), metres.
    pub fn semi_axes_m(&self) -> [f64; 3] {
        self.axes_m
            .map(|a| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt())
    }

    /// The three principal ellipses (each through two axes), `points` points
    /// each, closed, around `centre`.
    pub fn outlines(&self, centre: [f64; 3], points: usize) -> [Vec<[f64; 3]>; 3] {
        let ring = |a: [f64; 3], b: [f64; 3]| {
            (0..=points)
                .map(|i| {
                    let t = std::f64::consts::TAU * i as f64 / points as f64;
                    let (c, s) = (t.cos(), t.sin());
                    std::array::from_fn(|j| centre[j] + a[j] * c + b[j] * s)
                })
                .collect()
        };
        let [a, b, c] = self.axes_m;
        [ring(a, b), ring(b, c), ring(c, a)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use statrs::distribution::{ChiSquared, ContinuousCDF};

    #[test]
    fn the_radii_are_the_chi_square_quantiles() -> Result<(), Box<dyn std::error::Error>> {
        // χ²₂'s quantile in closed form; χ²₃'s from scipy.stats.chi2.ppf(0.95, 3)
        // = 7.814727903251178, and statrs's (a bisection, good to ~1e-10).
        assert!(((-2.0 * 0.05f64.ln()).sqrt() - RADIUS_95_2D).abs() < 1e-15);
        assert!((7.814_727_903_251_178f64.sqrt() - RADIUS_95_3D).abs() < 1e-15);
        let r3 = ChiSquared::new(3.0)?.inverse_cdf(0.95).sqrt();
        assert!((r3 - RADIUS_95_3D).abs() < 1e-8, "{r3}");
        Ok(())
    }

    #[test]
    fn the_spread_of_known_points_is_their_covariance() {
        // np.cov([[1, 2, 4], [0, 1, 5]]) = [[2.3333, 4], [4, 7]]
        let points = [[1.0, 0.0, 9.0], [2.0, 1.0, 9.0], [4.0, 5.0, 9.0]];
        let c = sample_covariance(&points, 2);
        for (got, want) in c.iter().zip([7.0 / 3.0, 4.0, 4.0, 7.0]) {
            assert!((got - want).abs() < 1e-12, "{c:?}");
        }
        // A micrometre's spread a kilometre from the origin, to the inputs'
        // own rounding (~1e-7 of it); a one-pass Σx² − n·x̄² would lose all of it.
        let far: Vec<[f64; 3]> = points
            .iter()
            .map(|p| [1e3 + 1e-6 * p[0], -1e3 + 1e-6 * p[1], 1e-6 * p[0] - 2e3])
            .collect();
        let c = sample_covariance(&far, 3);
        let want = [
            7.0 / 3.0,
            4.0,
            7.0 / 3.0,
            4.0,
            7.0,
            4.0,
            7.0 / 3.0,
            4.0,
            7.0 / 3.0,
        ];
        for (got, want) in c.iter().zip(want) {
            assert!((got - want * 1e-12).abs() < 1e-18, "{c:?}");
        }
        assert_eq!(sample_covariance(&points[..1], 2), vec![0.0; 4]);
    }

    #[test]
    fn an_axis_aligned_ellipse_has_the_deviations_as_axes() {
        let e = Ellipse::from_covariance(&[0.0, 0.0, 0.0, 4.0]);
        assert!((e.semi_axes_m[0] - 2.0 * RADIUS_95_2D).abs() < 1e-12);
        assert!(e.semi_axes_m[1].abs() < 1e-12);
        assert!((e.angle_rad.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let outline = e.outline([1.0, 1.0], 4);
        // t = 0 is the end of the major axis: straight above or below the centre.
        assert!((outline[0][0] - 1.0).abs() < 1e-9);
        assert!(((outline[0][1] - 1.0).abs() - 2.0 * RADIUS_95_2D).abs() < 1e-9);
        assert_eq!(outline.len(), 5);
        assert_eq!(outline[0], outline[4]);
        let e3 = Ellipsoid::from_covariance(&[9.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 4.0]);
        let axes = e3.semi_axes_m();
        for (got, sd) in axes.iter().zip([3.0, 2.0, 1.0]) {
            assert!((got - sd * RADIUS_95_3D).abs() < 1e-12, "{axes:?}");
        }
    }
}
