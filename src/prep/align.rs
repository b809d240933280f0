//! Exhaustive time alignment (docs/design.md §2, step 3).
//!
//! For every integer offset `j` (the human grid index of robot sample 0)
//! whose index overlap `|{k < M : 0 ≤ k + j < G}|` is at least
//! `min_overlap · M`, fit a similarity (the core's [`Similarity::fit`]) to the
//! valid overlapping pairs and take the mean Euclidean distance after the
//! fit; the offset with the smallest cost wins (the first on ties).
//!
//! Fast and still exact: the moments of every offset come at once from
//! FFT cross-correlations (`Σ_k a[k+j]·b[k]` for all `j`) and prefix sums;
//! the offsets are then costed in order of their least-squares residual, and
//! a cost pass stops as soon as its running sum of non-negative distances
//! exceeds the best complete cost — which cannot change the answer.
//! [`align_direct`] is the plain exhaustive search, kept as the reference.

use std::cmp::Ordering;

use realfft::RealFftPlanner;

use super::{HumanGrid, PrepError};
use crate::fit::{Moments, Point, Similarity};

/// The chosen offset and its cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Alignment {
    /// Human grid index of robot sample 0 (may be negative).
    pub offset_samples: i64,
    /// Mean distance between the fitted human and the robot points, metres.
    pub cost_m: f64,
    /// Offsets that met the overlap rule.
    pub offsets_searched: usize,
}

/// Offsets `j` that meet the overlap rule, as a range.
fn offset_range(human_len: usize, robot_len: usize, min_overlap: f64) -> Vec<i64> {
    let (g, m) = (human_len as i64, robot_len as i64);
    let needed = min_overlap * robot_len as f64;
    (-(m - 1)..g)
        .filter(|&j| {
            let overlap = (m.min(g - j) - (-j).max(0)).max(0);
            overlap as f64 >= needed
        })
        .collect()
}

/// The window of robot indices `k` overlapping the human grid at offset `j`.
fn window(human_len: usize, robot_len: usize, j: i64) -> (usize, usize) {
    let k_start = (-j).max(0) as usize;
    let k_end = (robot_len as i64).min(human_len as i64 - j).max(0) as usize;
    (k_start, k_end.max(k_start))
}

/// Mean distance after the similarity fit at offset `j` — the plain
/// definition, one pass to fit and one to measure. `None` when the overlap
/// has no usable fit.
pub fn alignment_cost(human: &HumanGrid, robot_m: &[Point], j: i64) -> Option<f64> {
    let (k_start, k_end) = window(human.len(), robot_m.len(), j);
    let (mut h, mut r) = (Vec::new(), Vec::new());
    for (k, &robot) in robot_m.iter().enumerate().take(k_end).skip(k_start) {
        let g = (k as i64 + j) as usize;
        if human.valid[g] {
            h.push(human.positions_m[g]);
            r.push(robot);
        }
    }
    let similarity = Similarity::fit(&Moments::from_points(&h, &r), false).ok()?;
    let total: f64 = h
        .iter()
        .zip(&r)
        .map(|(&hp, rp)| (similarity.apply(hp) - rp).norm())
        .sum();
    Some(total / h.len() as f64)
}

/// The straightforward exhaustive search: [`alignment_cost`] at every offset.
pub fn align_direct(
    human: &HumanGrid,
    robot_m: &[Point],
    min_overlap: f64,
) -> Result<Alignment, PrepError> {
    let offsets = offset_range(human.len(), robot_m.len(), min_overlap);
    let mut best: Option<(f64, i64)> = None;
    for &j in &offsets {
        if let Some(cost) = alignment_cost(human, robot_m, j)
            && best.is_none_or(|(b, _)| cost < b)
        {
            best = Some((cost, j));
        }
    }
    let (cost_m, offset_samples) = best.ok_or(PrepError::NoAlignment {
        min_overlap_percent: min_overlap * 100.0,
    })?;
    Ok(Alignment {
        offset_samples,
        cost_m,
        offsets_searched: offsets.len(),
    })
}

/// Cross-correlations `c[j] = Σ_k a[k+j]·b[k]` of several pairs of signals by FFT.
struct Correlator {
    len: usize,
    forward: std::sync::Arc<dyn realfft::RealToComplex<f64>>,
    inverse: std::sync::Arc<dyn realfft::ComplexToReal<f64>>,
}

impl Correlator {
    fn new(min_len: usize) -> Self {
        let len = min_len.next_power_of_two();
        let mut planner = RealFftPlanner::<f64>::new();
        Self {
            len,
            forward: planner.plan_fft_forward(len),
            inverse: planner.plan_fft_inverse(len),
        }
    }

    fn spectrum(
        &self,
        signal: impl Iterator<Item = f64>,
    ) -> Vec<realfft::num_complex::Complex<f64>> {
        let mut input = vec![0.0; self.len];
        for (slot, v) in input.iter_mut().zip(signal) {
            *slot = v;
        }
        let mut output = self.forward.make_output_vec();
        // Lengths come from the plan itself: the transform cannot fail.
        let _ = self.forward.process(&mut input, &mut output);
        output
    }

    /// `c[j mod len]` for the spectra of `a` and `b`.
    fn correlate(
        &self,
        a: &[realfft::num_complex::Complex<f64>],
        b: &[realfft::num_complex::Complex<f64>],
    ) -> Vec<f64> {
        let mut product: Vec<_> = a.iter().zip(b).map(|(x, y)| x * y.conj()).collect();
        // The imaginary parts of the DC and Nyquist bins of a real signal's product are zero.
        if let Some(first) = product.first_mut() {
            first.im = 0.0;
        }
        if let Some(last) = product.last_mut() {
            last.im = 0.0;
        }
        let mut out = self.inverse.make_output_vec();
        let _ = self.inverse.process(&mut product, &mut out);
        let scale = 1.0 / self.len as f64;
        out.iter_mut().for_each(|v| *v *= scale);
        out
    }
}

/// The exhaustive search, accelerated (see the module docs); same answer as [`align_direct`].
pub fn align(
    human: &HumanGrid,
    robot_m: &[Point],
    min_overlap: f64,
) -> Result<Alignment, PrepError> {
    let no_alignment = PrepError::NoAlignment {
        min_overlap_percent: min_overlap * 100.0,
    };
    let (g_len, m_len) = (human.len(), robot_m.len());
    let offsets = offset_range(g_len, m_len, min_overlap);
    let valid_count = human.valid_count();
    if offsets.is_empty() || valid_count == 0 {
        return Err(no_alignment);
    }

    // Shift both streams to their means so the sums stay small and exact.
    let mean = |points: &mut dyn Iterator<Item = Point>, n: usize| {
        let s = points.fold(nalgebra::Vector2::zeros(), |acc, p| acc + p.coords);
        s / n as f64
    };
    let h_mean = mean(
        &mut human
            .positions_m
            .iter()
            .zip(&human.valid)
            .filter(|(_, v)| **v)
            .map(|(p, _)| *p),
        valid_count,
    );
    let r_mean = mean(&mut robot_m.iter().copied(), m_len);
    let shift = [h_mean.x, h_mean.y, r_mean.x, r_mean.y];
    let mask: Vec<f64> = human
        .valid
        .iter()
        .map(|&v| if v { 1.0 } else { 0.0 })
        .collect();
    let hx: Vec<f64> = human
        .positions_m
        .iter()
        .zip(&mask)
        .map(|(p, m)| (p.x - shift[0]) * m)
        .collect();
    let hy: Vec<f64> = human
        .positions_m
        .iter()
        .zip(&mask)
        .map(|(p, m)| (p.y - shift[1]) * m)
        .collect();
    let rx: Vec<f64> = robot_m.iter().map(|p| p.x - shift[2]).collect();
    let ry: Vec<f64> = robot_m.iter().map(|p| p.y - shift[3]).collect();

    // Human sums over a window of grid indices: prefix sums.
    let elementwise =
        |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).collect::<Vec<f64>>();
    let p_m = prefix_sums(&mask);
    let p_hx = prefix_sums(&hx);
    let p_hy = prefix_sums(&hy);
    let p_hxx = prefix_sums(&elementwise(&hx, &hx));
    let p_hyy = prefix_sums(&elementwise(&hy, &hy));
    let p_hxy = prefix_sums(&elementwise(&hx, &hy));

    // Robot sums over the pairs with a valid human sample, and the cross
    // sums: correlations with the mask and the masked human signals.
    let fft = Correlator::new(g_len + m_len - 1);
    let (s_m, s_hx, s_hy) = (
        fft.spectrum(mask.iter().copied()),
        fft.spectrum(hx.iter().copied()),
        fft.spectrum(hy.iter().copied()),
    );
    let (s_rx, s_ry) = (
        fft.spectrum(rx.iter().copied()),
        fft.spectrum(ry.iter().copied()),
    );
    let s_rxx = fft.spectrum(rx.iter().map(|v| v * v));
    let s_ryy = fft.spectrum(ry.iter().map(|v| v * v));
    let s_rxy = fft.spectrum(rx.iter().zip(&ry).map(|(a, b)| a * b));
    let c_rx = fft.correlate(&s_m, &s_rx);
    let c_ry = fft.correlate(&s_m, &s_ry);
    let c_rxx = fft.correlate(&s_m, &s_rxx);
    let c_ryy = fft.correlate(&s_m, &s_ryy);
    let c_rxy = fft.correlate(&s_m, &s_rxy);
    let c_hxrx = fft.correlate(&s_hx, &s_rx);
    let c_hxry = fft.correlate(&s_hx, &s_ry);
    let c_hyrx = fft.correlate(&s_hy, &s_rx);
    let c_hyry = fft.correlate(&s_hy, &s_ry);

    // Fit every offset from its moments; order the offsets by residual.
    struct Candidate {
        j: i64,
        similarity: Similarity,
        pairs: f64,
        residual: f64,
    }
    let mut candidates: Vec<Candidate> = Vec::with_capacity(offsets.len());
    for &j in &offsets {
        let (k_start, k_end) = window(g_len, m_len, j);
        let (g_start, g_end) = ((k_start as i64 + j) as usize, (k_end as i64 + j) as usize);
        let w = |p: &[f64]| p[g_end] - p[g_start];
        let count = w(&p_m).round();
        if count < 3.0 {
            continue;
        }
        let c = (j.rem_euclid(fft.len as i64)) as usize;
        let sum = [w(&p_hx), w(&p_hy), c_rx[c], c_ry[c]];
        let (hxx, hyy, hxy) = (w(&p_hxx), w(&p_hyy), w(&p_hxy));
        let products = [
            [hxx, hxy, c_hxrx[c], c_hxry[c]],
            [hxy, hyy, c_hyrx[c], c_hyry[c]],
            [c_hxrx[c], c_hyrx[c], c_rxx[c], c_rxy[c]],
            [c_hxry[c], c_hyry[c], c_rxy[c], c_ryy[c]],
        ];
        let moments = Moments::from_shifted_sums(count as u64, shift, sum, products);
        let Ok(similarity) = Similarity::fit(&moments, false) else {
            continue;
        };
        let residual = (moments.robot_spread_m2()
            - similarity.scale.powi(2) * moments.human_spread_m2())
            / count;
        candidates.push(Candidate {
            j,
            similarity,
            pairs: count,
            residual,
        });
    }
    candidates.sort_by(|a, b| {
        a.residual
            .partial_cmp(&b.residual)
            .unwrap_or(Ordering::Equal)
            .then(a.j.cmp(&b.j))
    });

    // Exact costs, each pass abandoned once it cannot win. Structure of
    // arrays (gaps zeroed and masked) so the distance loop vectorizes.
    let hx_raw: Vec<f64> = human
        .positions_m
        .iter()
        .zip(&mask)
        .map(|(p, m)| p.x * m)
        .collect();
    let hy_raw: Vec<f64> = human
        .positions_m
        .iter()
        .zip(&mask)
        .map(|(p, m)| p.y * m)
        .collect();
    let rx_raw: Vec<f64> = robot_m.iter().map(|p| p.x).collect();
    let ry_raw: Vec<f64> = robot_m.iter().map(|p| p.y).collect();
    let bounds = BlockBounds::new(human, robot_m, &p_m, &hx_raw, &hy_raw, &rx_raw, &ry_raw);
    let mut scratch = Vec::new();
    const BLOCK: usize = 512;
    let mut best: Option<(f64, i64)> = None;
    for candidate in &candidates {
        let j = candidate.j;
        let (k_start, k_end) = window(g_len, m_len, j);
        let limit = best.map_or(f64::INFINITY, |(cost, _)| {
            cost * candidate.pairs * (1.0 + 1e-12)
        });
        let m = candidate.similarity.matrix();
        let t = candidate.similarity.offset_m;
        // Cheap exact lower bounds first: Σ‖e_i‖ ≥ Σ_blocks ‖Σ_block e_i‖.
        if limit.is_finite()
            && BOUND_BLOCKS.iter().any(|&b| {
                bounds.lower_bound(j, k_start, k_end, b, m, t, &mut scratch) > limit * (1.0 + 1e-9)
            })
        {
            continue;
        }
        let g_start = (k_start as i64 + j) as usize;
        let len = k_end - k_start;
        let (hx, hy, valid) = (
            &hx_raw[g_start..g_start + len],
            &hy_raw[g_start..g_start + len],
            &mask[g_start..g_start + len],
        );
        let (rx, ry) = (&rx_raw[k_start..k_end], &ry_raw[k_start..k_end]);
        let mut lanes = [0.0f64; 4];
        let mut abandoned = false;
        let mut start = 0;
        while start < len {
            let end = (start + BLOCK).min(len);
            distance_sums(
                &mut lanes,
                m,
                t,
                &hx[start..end],
                &hy[start..end],
                &valid[start..end],
                &rx[start..end],
                &ry[start..end],
            );
            if (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) > limit {
                abandoned = true;
                break;
            }
            start = end;
        }
        if abandoned {
            continue;
        }
        let cost = ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3])) / candidate.pairs;
        let better = match best {
            None => true,
            Some((b, bj)) => cost < b || (cost == b && j < bj),
        };
        if better {
            best = Some((cost, j));
        }
    }
    let (cost_m, offset_samples) = best.ok_or(no_alignment)?;
    Ok(Alignment {
        offset_samples,
        cost_m,
        offsets_searched: offsets.len(),
    })
}

/// Adds `valid_i · ‖[h_i]·M + t − r_i‖` into four lanes (independent sums the
/// compiler can keep in vector registers).
#[allow(clippy::too_many_arguments)]
#[inline]
fn distance_sums(
    lanes: &mut [f64; 4],
    m: [[f64; 2]; 2],
    t: [f64; 2],
    hx: &[f64],
    hy: &[f64],
    valid: &[f64],
    rx: &[f64],
    ry: &[f64],
) {
    let n = hx.len();
    // Equal lengths up front: the loop below then runs without bounds checks.
    let (hy, valid, rx, ry) = (&hy[..n], &valid[..n], &rx[..n], &ry[..n]);
    let chunks = n / 4;
    let [m00, m01] = m[0];
    let [m10, m11] = m[1];
    let mut acc = *lanes;
    for c in 0..chunks {
        for (lane, sum) in acc.iter_mut().enumerate() {
            let i = c * 4 + lane;
            let dx = hx[i] * m00 + hy[i] * m10 + t[0] - rx[i];
            let dy = hx[i] * m01 + hy[i] * m11 + t[1] - ry[i];
            *sum += valid[i] * (dx * dx + dy * dy).sqrt();
        }
    }
    *lanes = acc;
    for i in chunks * 4..n {
        let dx = hx[i] * m[0][0] + hy[i] * m[1][0] + t[0] - rx[i];
        let dy = hx[i] * m[0][1] + hy[i] * m[1][1] + t[1] - ry[i];
        lanes[i % 4] += valid[i] * (dx * dx + dy * dy).sqrt();
    }
}

/// Block sizes of the lower bounds tried before an exact cost pass, coarse
/// first: each a quarter of the last, so a far offset is turned away by the
/// cheapest bound that can (the demo study's load 1.46–1.51 → 1.23–1.36 s
/// against `[64, 8]`; any sizes give the same answer, only sooner or later).
const BOUND_BLOCKS: [usize; 4] = [512, 128, 32, 8];

/// Prefix sums for the lower bound `Σ_blocks ‖Σ_{i ∈ block} e_i‖ ≤ Σ_i ‖e_i‖`
/// (the triangle inequality), with `e_i = h_i·M + t − r_i` over valid pairs.
/// Residuals of a wrong offset are coherent over short blocks, so the bound
/// is close to the cost and rules most offsets out without a pass.
struct BlockBounds<'a> {
    /// Prefix sums over the human grid of the (gap-zeroed) positions and of validity.
    human_x: Vec<f64>,
    human_y: Vec<f64>,
    human_count: &'a [f64],
    /// Prefix sums over the robot samples.
    robot_x: Vec<f64>,
    robot_y: Vec<f64>,
    /// Grid indices of the human gaps, ascending.
    gaps: Vec<usize>,
    robot_m: &'a [Point],
}

fn prefix_sums(values: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(values.len() + 1);
    out.push(0.0);
    let mut acc = 0.0;
    for v in values {
        acc += v;
        out.push(acc);
    }
    out
}

impl<'a> BlockBounds<'a> {
    /// `human_count` is the prefix sum of the validity mask, which the caller already has.
    fn new(
        human: &HumanGrid,
        robot_m: &'a [Point],
        human_count: &'a [f64],
        hx: &[f64],
        hy: &[f64],
        rx: &[f64],
        ry: &[f64],
    ) -> Self {
        Self {
            human_x: prefix_sums(hx),
            human_y: prefix_sums(hy),
            human_count,
            robot_x: prefix_sums(rx),
            robot_y: prefix_sums(ry),
            gaps: human
                .valid
                .iter()
                .enumerate()
                .filter(|(_, v)| !**v)
                .map(|(g, _)| g)
                .collect(),
            robot_m,
        }
    }

    /// The lower bound on the summed distance at offset `j` with blocks of `block` samples.
    #[allow(clippy::too_many_arguments)]
    fn lower_bound(
        &self,
        j: i64,
        k_start: usize,
        k_end: usize,
        block: usize,
        m: [[f64; 2]; 2],
        t: [f64; 2],
        robot_sums: &mut Vec<[f64; 3]>,
    ) -> f64 {
        let blocks = (k_end - k_start).div_ceil(block);
        // Robot sums per block over all samples, then the pairs whose human sample is a gap removed.
        robot_sums.clear();
        for b in 0..blocks {
            let (k0, k1) = (k_start + b * block, (k_start + (b + 1) * block).min(k_end));
            robot_sums.push([
                self.robot_x[k1] - self.robot_x[k0],
                self.robot_y[k1] - self.robot_y[k0],
                0.0,
            ]);
        }
        let (g_start, g_end) = ((k_start as i64 + j) as usize, (k_end as i64 + j) as usize);
        let first_gap = self.gaps.partition_point(|&g| g < g_start);
        for &g in self.gaps[first_gap..].iter().take_while(|&&g| g < g_end) {
            let k = (g as i64 - j) as usize;
            let sums = &mut robot_sums[(k - k_start) / block];
            sums[0] -= self.robot_m[k].x;
            sums[1] -= self.robot_m[k].y;
        }
        let mut bound = 0.0;
        for (b, sums) in robot_sums.iter().enumerate() {
            let (g0, g1) = (g_start + b * block, (g_start + (b + 1) * block).min(g_end));
            let n = self.human_count[g1] - self.human_count[g0];
            let (hx, hy) = (
                self.human_x[g1] - self.human_x[g0],
                self.human_y[g1] - self.human_y[g0],
            );
            let ex = hx * m[0][0] + hy * m[1][0] + n * t[0] - sums[0];
            let ey = hx * m[0][1] + hy * m[1][1] + n * t[1] - sums[1];
            bound += (ex * ex + ey * ey).sqrt();
        }
        bound
    }
}
