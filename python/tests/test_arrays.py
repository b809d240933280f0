"""Bad arrays raise ValueError naming the argument and what is wrong."""

import numpy as np
import pytest

import warpbench

GOOD = np.column_stack([np.linspace(0, 0.3, 600), np.sin(np.linspace(0, 6, 600)) * 0.2])


def check(match, human, robot=None):
    with pytest.raises(ValueError, match=match):
        warpbench.fit(human, GOOD if robot is None else robot, "affine")


def test_wrong_shapes():
    check(r"human: a 1-D array of shape \[600\]", GOOD[:, 0])
    check(r"human: shape \(600, 4\)", np.hstack([GOOD, GOOD]))
    check(r"robot: shape \(600, 3\); expected \(n, 2\)", GOOD, np.hstack([GOOD, GOOD[:, :1]]))
    check(r"human and robot: 599 and 600 rows", GOOD[:-1])


def test_non_finite_values_name_their_row():
    bad = GOOD.copy()
    bad[17, 1] = np.nan
    check(r"human: row 17 is not finite", bad)
    bad[17, 1] = np.inf
    check(r"robot: row 17 is not finite", GOOD, bad)


def test_empty_arrays():
    check(r"human: no rows", np.empty((0, 2)))


def test_other_dtypes_are_refused_not_converted():
    check(r"human: dtype float32; expected float64 \(refused, not converted", GOOD.astype(np.float32))
    check(r"human: dtype int64", (GOOD * 1000).astype(np.int64))


def test_non_contiguous_and_non_arrays():
    check(r"human: not C-contiguous", np.asfortranarray(GOOD))
    check(r"human: not C-contiguous", np.hstack([GOOD, GOOD])[:, ::2])
    check(r"human: a list, not a numpy array", GOOD.tolist())


def test_apply_checks_its_points():
    mapping = warpbench.fit(GOOD, GOOD * 2.0, "similarity")
    with pytest.raises(ValueError, match=r"points: shape \(3, 3\); expected \(n, 2\)"):
        mapping.apply(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="points: no rows"):
        mapping.apply(np.zeros((0, 2)))
    assert mapping.apply(GOOD[:1]).shape == (1, 2)


def test_bad_options():
    with pytest.raises(ValueError, match="model: unknown model"):
        warpbench.fit(GOOD, GOOD, "projective")
    with pytest.raises(ValueError, match="rate_hz"):
        warpbench.fit(GOOD, GOOD, rate_hz=100.0)
    with pytest.raises(ValueError, match="traditional model needs"):
        warpbench.fit(GOOD, GOOD, "traditional")
    with pytest.raises(ValueError, match="give both or neither"):
        warpbench.fit(GOOD, GOOD, "traditional", human_arm_m=0.6)
