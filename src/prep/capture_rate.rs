//! An imported capture's hand at 120 Hz (docs/design.md §3 "Import", *Times*):
//! resample at `t_0 + k/120`, `k = 0 … floor((t_last − t_0)·120)`, `t_0` and
//! `t_last` the first and last valid samples. A grid time on a valid sample
//! takes it; one strictly between two consecutive (adjacent) source samples
//! that are both valid interpolates them linearly; any other is a gap (not
//! written). Stamps are `round(t·1e9)` ns. Pure.

use crate::SAMPLE_RATE_HZ;

/// A resampled point: stamp (ns) and position (metres).
pub type Resampled = (i64, [f64; 3]);

fn lerp(a: [f64; 3], b: [f64; 3], w: f64) -> [f64; 3] {
    [
        a[0] + (b[0] - a[0]) * w,
        a[1] + (b[1] - a[1]) * w,
        a[2] + (b[2] - a[2]) * w,
    ]
}

/// Regular frames at `source_rate_hz` on a grid at `target_rate_hz`, from
/// the first valid frame `i_0` to the last `i_last`: grid point `k` (`0 …
/// floor((i_last − i_0)·target/source)`) at source position
/// `i_0 + k·source/target`, computed in frames (not from times) so grid and
/// frames coincide exactly where they should; on a frame it takes that frame,
/// between two adjacent valid frames it interpolates them, else `None`.
/// Returns `i_0` and the grid.
pub fn frames_on_grid(
    samples: &[Option<[f64; 3]>],
    source_rate_hz: f64,
    target_rate_hz: f64,
) -> (usize, Vec<Option<[f64; 3]>>) {
    let (Some(i0), Some(i_last)) = (
        samples.iter().position(Option::is_some),
        samples.iter().rposition(Option::is_some),
    ) else {
        return (0, Vec::new());
    };
    let count = ((i_last - i0) as f64 * target_rate_hz / source_rate_hz).floor() as usize;
    let grid = (0..=count)
        .map(|k| {
            let offset = k as f64 * source_rate_hz / target_rate_hz;
            let whole = offset.floor();
            let a = i0 + whole as usize;
            if offset == whole {
                samples.get(a).copied().flatten()
            } else {
                match (samples.get(a), samples.get(a + 1)) {
                    (Some(Some(p)), Some(Some(q))) => Some(lerp(*p, *q, offset - whole)),
                    _ => None,
                }
            }
        })
        .collect();
    (i0, grid)
}

/// Frames at `(F − 1 + i)/rate` (C3D) at 120 Hz ([`frames_on_grid`]), stamped
/// `round(t·1e9)` with `t = (F − 1 + i_0)/rate + k/120`; gaps left out.
pub fn resample_frames(
    samples: &[Option<[f64; 3]>],
    first_frame: u32,
    rate_hz: f64,
) -> Vec<Resampled> {
    let (i0, grid) = frames_on_grid(samples, rate_hz, SAMPLE_RATE_HZ);
    let t0_s = (f64::from(first_frame) - 1.0 + i0 as f64) / rate_hz;
    grid.into_iter()
        .enumerate()
        .filter_map(|(k, point)| {
            let t_s = t0_s + k as f64 / SAMPLE_RATE_HZ;
            point.map(|p| ((t_s * 1e9).round() as i64, p))
        })
        .collect()
}

/// How a stamped source is sampled, from its median step `T` between
/// consecutive stamps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spacing {
    /// A grid time this close to a stamp is *on* that sample: `T/100`, at
    /// least half a nanosecond. Stamps are rounded — to whole nanoseconds in
    /// bags, to the printed decimals in TRC — so exact equality would turn
    /// the sample before every dropout into a gap; `T/100` is far below the
    /// spacing of true near-coincidences at the common capture rates (`T/6`
    /// at 50 or 100 Hz, `T/3` at 1 kHz).
    pub on_sample_ns: f64,
    /// Two consecutive samples further apart than this (`1.5·T`) have a
    /// dropout between them (a bag marks one by a missing message): the
    /// grid times between them are gaps, not interpolated.
    pub max_step_ns: f64,
}

impl Spacing {
    pub fn of(samples: &[(i64, Option<[f64; 3]>)]) -> Self {
        let mut steps: Vec<i64> = samples
            .windows(2)
            .map(|w| w[1].0 - w[0].0)
            .filter(|&d| d > 0)
            .collect();
        let median = if steps.is_empty() {
            0.0
        } else {
            let mid = steps.len() / 2;
            *steps.select_nth_unstable(mid).1 as f64
        };
        Self {
            on_sample_ns: (median * 0.01).max(0.5),
            max_step_ns: median * 1.5,
        }
    }
}

/// Samples with their own stamps (TRC, bags), sorted by stamp, on the grid
/// as [`Spacing`] says (`Spacing::of(samples)` is the usual one).
pub fn resample_stamped(samples: &[(i64, Option<[f64; 3]>)], spacing: Spacing) -> Vec<Resampled> {
    let on = spacing.on_sample_ns;
    let (Some(first), Some(last)) = (
        samples.iter().find(|s| s.1.is_some()),
        samples.iter().rev().find(|s| s.1.is_some()),
    ) else {
        return Vec::new();
    };
    let t0 = first.0;
    // A last grid time within the tolerance of `t_last` is on it.
    let span_ns = (last.0 - t0) as f64 + on;
    let count = (span_ns * SAMPLE_RATE_HZ / 1e9).floor() as usize;
    let mut out = Vec::with_capacity(count + 1);
    // `j`: the last source sample at or before the grid time.
    let mut j = samples.iter().position(|s| s.0 == t0).unwrap_or(0);
    for k in 0..=count {
        let offset_ns = k as f64 * 1e9 / SAMPLE_RATE_HZ;
        let at = |i: usize| (samples[i].0 - t0) as f64;
        while j + 1 < samples.len() && at(j + 1) <= offset_ns + on {
            j += 1;
        }
        let point = if (at(j) - offset_ns).abs() <= on {
            samples[j].1
        } else {
            match (samples[j].1, samples.get(j + 1).and_then(|s| s.1)) {
                (Some(p), Some(q))
                    if at(j + 1) > at(j) && at(j + 1) - at(j) <= spacing.max_step_ns =>
                {
                    Some(lerp(p, q, (offset_ns - at(j)) / (at(j + 1) - at(j))))
                }
                _ => None,
            }
        };
        if let Some(p) = point {
            out.push((t0 + offset_ns.round() as i64, p));
        }
    }
    out
}
