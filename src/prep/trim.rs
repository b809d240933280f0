//! Trim (DESIGN.md §2, step 4): keep pairs whose robot index satisfies
//! `round(trim_start_s·120) ≤ k ≤ (M−1) − round(trim_end_s·120)` and whose
//! human sample is not a gap.

use super::{HumanGrid, PrepError, PrepOptions};
use crate::SAMPLE_RATE_HZ;
use crate::fit::{MIN_PAIRS, Pairs, Point};

/// The aligned, trimmed pairs for offset `offset_samples` (human index of robot sample 0).
pub fn trim_pairs(
    human: &HumanGrid,
    robot_m: &[Point],
    offset_samples: i64,
    options: &PrepOptions,
) -> Result<Pairs, PrepError> {
    let m = robot_m.len() as i64;
    let k_first = (options.trim_start_s * SAMPLE_RATE_HZ).round() as i64;
    let k_last = (m - 1) - (options.trim_end_s * SAMPLE_RATE_HZ).round() as i64;
    let mut pairs = Pairs::default();
    let most = (k_last.min(m - 1) - k_first.max(0) + 1).max(0) as usize;
    pairs.human_m.reserve_exact(most);
    pairs.robot_m.reserve_exact(most);
    pairs.sample_index.reserve_exact(most);
    for k in k_first.max(0)..=k_last.min(m - 1) {
        let g = k + offset_samples;
        if g < 0 || g >= human.len() as i64 || !human.valid[g as usize] {
            continue;
        }
        pairs.human_m.push(human.positions_m[g as usize]);
        pairs.robot_m.push(robot_m[k as usize]);
        pairs.sample_index.push(k as u32);
    }
    if (pairs.len() as u64) < MIN_PAIRS {
        return Err(PrepError::TooShortForTrim {
            pairs: pairs.len(),
            duration_s: (m - 1).max(0) as f64 / SAMPLE_RATE_HZ,
            trim_start_s: options.trim_start_s,
            trim_end_s: options.trim_end_s,
        });
    }
    Ok(pairs)
}
