//! The reachable workspace of a chain, sampled once: the tip at quasi-random
//! configurations within the limits, in the study frame. The configurations
//! are a Kronecker sequence,
//! `q_i(k) = lower_i + (upper_i − lower_i)·frac((k + 1)·√p_i)` with `p_i`
//! the i-th prime (Niederreiter, *Random Number Generation and Quasi-Monte
//! Carlo Methods*, 1992, §5).

use super::chain::Chain;
use crate::fit::Point3;

/// Configurations sampled.
pub const SAMPLES: usize = 4096;

/// The primes whose square roots drive the sequence, one a joint (a chain of
/// more joints reuses them, shifted).
const PRIMES: [f64; 16] = [
    2.0, 3.0, 5.0, 7.0, 11.0, 13.0, 17.0, 19.0, 23.0, 29.0, 31.0, 37.0, 41.0, 43.0, 47.0, 53.0,
];

/// `frac((k + 1)·√p_i)`: the `k`-th point of the Kronecker sequence in
/// coordinate `i`, in `[0, 1)`.
pub fn kronecker(k: usize, i: usize) -> f64 {
    let alpha = PRIMES[i % PRIMES.len()].sqrt() + (i / PRIMES.len()) as f64 * 0.5;
    let x = (k as f64 + 1.0) * alpha;
    x - x.floor()
}

/// The `k`-th quasi-random configuration of `chain` within its limits
/// (continuous joints over `[−π, π]`).
pub fn quasi_random_configuration(chain: &Chain, k: usize) -> Vec<f64> {
    chain
        .dofs
        .iter()
        .enumerate()
        .map(|(i, dof)| {
            let [lower, upper] = dof.sampled_range();
            lower + (upper - lower) * kronecker(k, i)
        })
        .collect()
}

/// The `k`-th configuration of a slow sweep about the limits' middle:
/// joint `j` at `middle + 0.15·range·sin(0.002·k·(1 + 0.2·j))` — a
/// path of targets each near the last (the warm-started solver's
/// benchmark).
pub fn swept_configuration(chain: &Chain, k: usize) -> Vec<f64> {
    let t = k as f64 * 0.002;
    chain
        .dofs
        .iter()
        .enumerate()
        .map(|(j, dof)| {
            let [lower, upper] = dof.sampled_range();
            0.5 * (lower + upper) + 0.15 * (upper - lower) * (t * (1.0 + 0.2 * j as f64)).sin()
        })
        .collect()
}

/// The sampled tip positions and what they span.
#[derive(Clone, Debug, PartialEq)]
pub struct Workspace {
    /// The tip at each sampled configuration, study frame, metres.
    pub points_m: Vec<Point3>,
    /// The smallest and largest coordinates, study frame, metres.
    pub min_m: [f64; 3],
    pub max_m: [f64; 3],
    /// The largest distance from the study frame's origin, metres.
    pub reach_m: f64,
}

impl Workspace {
    /// The tip at [`SAMPLES`] quasi-random configurations, and the home one.
    pub fn sample(chain: &Chain) -> Self {
        let mut points_m = Vec::with_capacity(SAMPLES + 1);
        points_m.push(
            chain
                .study_frame
                .to_study(chain.tip_position_base(&chain.home())),
        );
        for k in 0..SAMPLES {
            let q = quasi_random_configuration(chain, k);
            points_m.push(chain.study_frame.to_study(chain.tip_position_base(&q)));
        }
        let mut min_m = [f64::INFINITY; 3];
        let mut max_m = [f64::NEG_INFINITY; 3];
        let mut reach_m: f64 = 0.0;
        for p in &points_m {
            for ((lo, hi), &c) in min_m.iter_mut().zip(&mut max_m).zip(p.coords.iter()) {
                *lo = lo.min(c);
                *hi = hi.max(c);
            }
            reach_m = reach_m.max(p.coords.norm());
        }
        Self {
            points_m,
            min_m,
            max_m,
            reach_m,
        }
    }
}
