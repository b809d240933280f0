//! Sines and cosines along a path without a call a point: an angle that is
//! a plane over the workspace stays near its value at a nearby point `a`, so
//! `(sin θ, cos θ)` is `(sin θ_a, cos θ_a)` turned by `δ = θ − θ_a` (angle
//! addition), `sin δ` and `cos δ` by their Taylor series. The variable
//! similarities' `apply_path` (2-D and 3-D) use it.

/// Along a path, an exact sine and cosine every this many points …
const ANCHOR_EVERY: usize = 32;
/// … and wherever the angle is further than this from the last exact one, radians.
const MAX_TURN_RAD: f64 = 0.125;

/// A turn the series below do not cover (or NaN).
#[inline]
fn beyond_series(turn_rad: f64) -> bool {
    turn_rad.is_nan() || turn_rad.abs() > MAX_TURN_RAD
}

/// `(sin δ, cos δ)` for `|δ| ≤ MAX_TURN_RAD` by their Taylor series
/// to `δ⁹` and `δ¹⁰`: the remainders, `δ¹¹/11!` and `δ¹²/12!`, are below
/// 3e-18 (a fifth of an ulp of `sin δ` at its largest).
#[inline]
fn small_sin_cos(d: f64) -> (f64, f64) {
    let d2 = d * d;
    let sin = d + d
        * d2
        * (-1.0 / 6.0 + d2 * (1.0 / 120.0 + d2 * (-1.0 / 5_040.0 + d2 * (1.0 / 362_880.0))));
    let cos = 1.0
        + d2 * (-0.5
            + d2 * (1.0 / 24.0
                + d2 * (-1.0 / 720.0 + d2 * (1.0 / 40_320.0 + d2 * (-1.0 / 3_628_800.0)))));
    (sin, cos)
}

/// `(sin θ, cos θ)` from the anchor's `(sin θ_a, cos θ_a)` and the turn
/// `δ = θ − θ_a` (`|δ| ≤ MAX_TURN_RAD`): `sin(θ_a + δ)`, `cos(θ_a + δ)`.
#[inline]
fn turned((anchor_sin, anchor_cos): (f64, f64), turn_rad: f64) -> (f64, f64) {
    let (sd, cd) = small_sin_cos(turn_rad);
    (
        anchor_sin * cd + anchor_cos * sd,
        anchor_cos * cd - anchor_sin * sd,
    )
}

/// Each point `p` of a path mapped, appended to `out`, through an angle
/// that changes slowly along it: `angle(p)` gives the angle (with what
/// else `map` needs of `p`), `map(p, that, angle, (sin, cos))` the image,
/// `(sin, cos)` of the angle turned from the first point of each block of
/// [`ANCHOR_EVERY`] ([`turned`]); a point whose angle moved more than
/// [`MAX_TURN_RAD`] from its block's first (or is NaN) is `exact(p)`
/// instead. Deterministic: the blocks start at fixed indices of `points`.
#[inline]
pub(crate) fn map_path<P: Copy, T, Q: Copy>(
    points: &[P],
    out: &mut Vec<Q>,
    fill: Q,
    angle: impl Fn(P) -> (f64, T),
    map: impl Fn(P, T, f64, (f64, f64)) -> Q,
    exact: impl Fn(P) -> Q,
) {
    let start = out.len();
    out.resize(start + points.len(), fill);
    let mapped = &mut out[start..];
    for (block, mapped) in points
        .chunks(ANCHOR_EVERY)
        .zip(mapped.chunks_mut(ANCHOR_EVERY))
    {
        let anchor_angle = angle(block[0]).0;
        let anchor = anchor_angle.sin_cos();
        let mut jumped = false;
        for (&p, f) in block.iter().zip(mapped.iter_mut()) {
            let (a, with) = angle(p);
            let turn = a - anchor_angle;
            jumped |= beyond_series(turn);
            *f = map(p, with, a, turned(anchor, turn));
        }
        if jumped {
            for (&p, f) in block.iter().zip(mapped.iter_mut()) {
                if beyond_series(angle(p).0 - anchor_angle) {
                    *f = exact(p);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_series_agree_with_sin_cos_over_their_range() {
        for i in -1000..=1000 {
            let d = f64::from(i) / 1000.0 * MAX_TURN_RAD;
            let (s, c) = small_sin_cos(d);
            assert!((s - d.sin()).abs() <= 2.3e-16 * d.abs(), "sin {d}");
            assert!((c - d.cos()).abs() <= 2.3e-16, "cos {d}");
        }
    }

    #[test]
    fn a_turned_anchor_is_the_angle_sum() {
        for a in [-3.0, -0.7, 0.0, 0.4, 2.9] {
            for d in [-MAX_TURN_RAD, -0.01, 0.0, 0.003, MAX_TURN_RAD] {
                let (s, c) = turned(f64::sin_cos(a), d);
                let (es, ec) = (a + d).sin_cos();
                assert!(
                    (s - es).abs() <= 4.5e-16 && (c - ec).abs() <= 4.5e-16,
                    "{a} + {d}"
                );
            }
        }
    }
}
