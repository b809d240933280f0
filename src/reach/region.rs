//! The robot's reachable region in the planar study's plane, on a grid:
//! the cell centres whose point the arm reaches (inside every limit), for
//! the reach figure. Rows in parallel; along a row each check is
//! warm-started from the last.

use rayon::prelude::*;

use crate::fit::Point;
use crate::robot::reach_check::ReachCheck;

/// The reached cell centres of the square grid of `cells` × `cells` cells
/// over `[−half_m, half_m]²`, and the cell's side, metres.
pub fn reachable_cells(
    robot: &dyn ReachCheck<Point>,
    half_m: f64,
    cells: usize,
) -> (Vec<Point>, f64) {
    let cells = cells.max(1);
    let side_m = 2.0 * half_m / cells as f64;
    let centre = |i: usize| -half_m + (i as f64 + 0.5) * side_m;
    let rows: Vec<Vec<Point>> = (0..cells)
        .into_par_iter()
        .map(|j| {
            let mut warm = robot.start();
            (0..cells)
                .map(|i| Point::new(centre(i), centre(j)))
                .filter(|&p| {
                    robot.beyond_bound_m(p).is_none() && robot.outside(p, &mut warm).is_none()
                })
                .collect()
        })
        .collect();
    (rows.into_iter().flatten().collect(), side_m)
}
