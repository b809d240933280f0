//! Warp grids: the regular grid's geometry and its image under mappings.

use warpbench::fit::grid::{Grid, GridSpec};
use warpbench::fit::{Affine, Mapping, Point, Similarity};

#[test]
fn default_grid_covers_the_workspace_at_5_cm() {
    let grid = Grid::regular(&GridSpec::default()).unwrap();
    // 21 lines x = const (−0.4 … 0.6), 17 lines y = const (0.0 … 0.8).
    assert_eq!(grid.lines.len(), 21 + 17);
    let (vertical, horizontal) = grid.lines.split_at(21);
    for (i, line) in vertical.iter().enumerate() {
        let x = -0.4 + 0.05 * i as f64;
        assert_eq!(line.len(), 16 * 8 + 1);
        assert!(line.iter().all(|p| (p.x - x).abs() < 1e-12));
        assert!((line[0].y - 0.0).abs() < 1e-12 && (line[line.len() - 1].y - 0.8).abs() < 1e-12);
    }
    for (j, line) in horizontal.iter().enumerate() {
        let y = 0.05 * j as f64;
        assert_eq!(line.len(), 20 * 8 + 1);
        assert!(line.iter().all(|p| (p.y - y).abs() < 1e-12));
        // Densified: neighbouring vertices 5 cm / 8 apart.
        assert!(
            line.windows(2)
                .all(|w| ((w[1] - w[0]).norm() - 0.05 / 8.0).abs() < 1e-12)
        );
    }
    assert_eq!(grid.vertex_count(), 21 * 129 + 17 * 161);
}

#[test]
fn warping_applies_the_mapping_to_every_vertex() {
    let grid = Grid::regular(&GridSpec::default()).unwrap();
    let affine = Affine {
        matrix: [[1.2, 0.1], [-0.3, 0.9]],
        offset_m: [0.05, -0.02],
    };
    let warped = grid.warped(&Mapping::Affine(affine));
    assert_eq!(warped.vertex_count(), grid.vertex_count());
    for (line, warped_line) in grid.lines.iter().zip(&warped.lines) {
        for (p, q) in line.iter().zip(warped_line) {
            let expected = Point::new(1.2 * p.x - 0.3 * p.y + 0.05, 0.1 * p.x + 0.9 * p.y - 0.02);
            assert!((q - expected).norm() < 1e-12);
        }
    }
    let identity = Mapping::Similarity(Similarity::new(1.0, 0.0, [0.0, 0.0], false));
    assert_eq!(grid.warped(&identity), grid);
}

#[test]
fn bad_grid_specs_are_errors() {
    let base = GridSpec::default();
    for bad in [
        GridSpec {
            pitch_m: 0.0,
            ..base
        },
        GridSpec {
            pitch_m: f64::NAN,
            ..base
        },
        GridSpec {
            x_max_m: -0.4,
            ..base
        },
        GridSpec {
            vertices_per_pitch: 0,
            ..base
        },
        GridSpec {
            pitch_m: 1e-9,
            ..base
        },
    ] {
        assert!(Grid::regular(&bad).is_err(), "{bad:?}");
    }
}
