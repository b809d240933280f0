"""`warp_grid`: the lattice of Table I and Figs. 9–11 and its image."""

import numpy as np
import pytest

import warpbench


def similarity(theta, scale, offset):
    json = (
        '{"model":"similarity","scale":%r,"theta_rad":%r,"offset_m":[%r,%r]}'
        % (scale, theta, offset[0], offset[1])
    )
    return warpbench.Mapping.from_json(json)


def test_the_default_lattice_and_a_known_image():
    theta, scale, offset = 0.4, 1.3, (0.05, -0.2)
    lattice, image = warpbench.warp_grid(similarity(theta, scale, offset))
    # x −0.4 … 0.6 and y 0 … 0.8 every 5 cm, column by column.
    assert lattice.shape == (21 * 17, 2) and image.shape == lattice.shape
    np.testing.assert_allclose(lattice[0], [-0.4, 0.0])
    np.testing.assert_allclose(lattice[16], [-0.4, 0.8])
    np.testing.assert_allclose(lattice[-1], [0.6, 0.8])
    rotation = np.array([[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]])
    np.testing.assert_allclose(image, scale * lattice @ rotation + offset, rtol=0, atol=1e-15)


def test_the_image_is_apply_of_the_lattice(demo):
    human, robot, _ = demo.recordings[0].pairs
    mapping = warpbench.fit(human, robot, "variable_similarity")
    lattice, image = warpbench.warp_grid(mapping, spacing_m=0.1, extent_m=(-0.2, 0.2, 0.1, 0.5))
    assert lattice.shape == (5 * 5, 2)
    np.testing.assert_allclose(image, mapping.apply(lattice), rtol=0, atol=1e-12)


def test_the_three_dimensional_lattice_has_three_slices():
    human, robot, _ = warpbench.demo_study(dims=3).recordings[0].pairs
    mapping = warpbench.fit(human, robot, "affine")
    lattice, image = warpbench.warp_grid(mapping)
    assert lattice.shape == (3 * 13 * 11, 3)
    assert sorted(set(lattice[:, 2].round(6))) == [-0.15, -0.05, 0.05]
    np.testing.assert_allclose(image, mapping.apply(lattice), rtol=0, atol=1e-12)


def test_bad_lattices_are_value_errors():
    mapping = similarity(0.0, 1.0, (0.0, 0.0))
    for spacing in (0.0, -0.1, float("nan")):
        with pytest.raises(ValueError, match="spacing_m"):
            warpbench.warp_grid(mapping, spacing_m=spacing)
    with pytest.raises(ValueError, match="empty"):
        warpbench.warp_grid(mapping, extent_m=(0.5, 0.1, 0.0, 0.8))
    with pytest.raises(ValueError, match="too many"):
        warpbench.warp_grid(mapping, spacing_m=1e-5)
