"""The package against the independent implementations in tests/reference/
(numpy, scipy, scikit-image, statsmodels), on the inputs each was run on or
on inputs built here, at the tolerances the Rust tests hold them to."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import warpbench

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "reference"))


def close(reference, ours, path="", counted=None):
    """Same keys, same strings and booleans, numbers within 1e-6 relative;
    returns how many numbers were compared."""
    counted = [0] if counted is None else counted
    if isinstance(reference, dict):
        assert sorted(reference) == sorted(ours), f"keys at {path}"
        for k, v in reference.items():
            close(v, ours[k], f"{path}/{k}", counted)
    elif isinstance(reference, list):
        assert len(reference) == len(ours), f"length at {path}"
        for i, (x, y) in enumerate(zip(reference, ours)):
            close(x, y, f"{path}[{i}]", counted)
    elif isinstance(reference, (int, float)) and not isinstance(reference, bool):
        assert abs(reference - ours) <= 1e-6 * abs(reference) + 1e-12, f"{path}: {reference} vs {ours}"
        counted[0] += 1
    else:
        assert reference == ours, f"at {path}"
    return counted[0]


def test_the_validation_is_validate_references(cli, tmp_path):
    # The study validate_reference.py (tests 1-4, statsmodels' AnovaRM,
    # scipy's studentized range, the recovery) was run on: seed 31, three
    # subjects, two recordings each. Its output is stored beside the Rust tests.
    names = ["s01_m2_v1", "s01_m6_v2", "s02_m1_v2", "s02_m4_v1", "s03_m3_v1", "s03_m7_v2"]
    cli("simulate", "--out", str(tmp_path), "--seed", "31", "--subjects", "3", "--only", *names)
    ours = warpbench.load_study(tmp_path, cache=False).validate().to_dict()
    del ours["trims"]  # the run's settings, not a number the reference computes
    reference = json.loads((ROOT / "tests" / "data" / "validate_reference_seed31.json").read_text())
    assert close(reference, ours) > 150


def path3(rng, n):
    """A wandering 3-D hand path, metres."""
    return np.cumsum(rng.normal(0.0, 0.002, (n, 3)), axis=0) + [0.3, 0.1, 0.2]


def test_3d_fits_are_fit3_references():
    import fit3_reference as ref

    rng = np.random.default_rng(5)
    human = path3(rng, 3600)
    # A warp that is not a similarity, and noise.
    robot = (1.2 * human + 0.3 * human[:, [1, 2, 0]] ** 2 + [0.05, -0.02, 0.1]
             + rng.normal(0.0, 0.001, human.shape))

    similarity = warpbench.fit(human, robot, "similarity").parameters
    expected = ref.skimage_similarity(human, robot)
    assert similarity["scale"] == pytest.approx(expected["scale"], rel=1e-9)
    omega = [similarity[f"rotation_{a}_rad"] for a in "xyz"]
    assert omega == pytest.approx(expected["rotation_vector_rad"], rel=1e-7, abs=1e-12)
    assert omega == pytest.approx(ref.scipy_rotation(human, robot), rel=1e-7, abs=1e-12)
    assert [similarity[f"offset_{a}_m"] for a in "xyz"] == pytest.approx(expected["offset_m"], rel=1e-9, abs=1e-12)

    affine = json.loads(warpbench.fit(human, robot, "affine").to_json())
    expected = ref.lstsq_affine(human, robot)
    # Row vectors, as numpy's coefficients: robot = human · matrix + offset.
    assert np.allclose(affine["matrix"], expected["matrix"], rtol=1e-9, atol=1e-12)
    assert affine["offset_m"] == pytest.approx(expected["offset_m"], rel=1e-9, abs=1e-12)

    variable = json.loads(warpbench.fit(human, robot, "variable_similarity", segment_s=3.0).to_json())
    expected = ref.variable_similarity([("r", human, robot)], 3.0)
    assert variable["segments"] == expected["segments"]
    for name, plane in expected["planes"].items():
        assert variable["planes"][name] == pytest.approx(plane, rel=1e-7, abs=1e-10)


def test_the_bootstrap_agrees_with_bootstrap_references_to_its_monte_carlo_error():
    import bootstrap_reference as ref

    rng = np.random.default_rng(11)
    human = np.cumsum(rng.normal(0.0, 0.002, (6000, 2)), axis=0)
    theta = 0.3
    rotation = np.array([[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]])
    noise = np.zeros_like(human)
    for i in range(1, len(human)):  # AR(1): the errors are correlated in time
        noise[i] = 0.98 * noise[i - 1] + rng.normal(0.0, 0.001, 2)
    robot = 1.1 * human @ rotation + [0.05, -0.02] + noise

    resamples = 1000
    ours = warpbench.fit(human, robot, "similarity", ci=True, resamples=resamples).ci95
    draws = ref.bootstrap([np.hstack([human, robot])], resamples, 2.0)
    names = ["scale", "theta_rad", "offset_x_m", "offset_y_m"]
    lo, hi = np.percentile(draws, [2.5, 97.5], axis=0)
    assert ours is not None
    for name, a, b in zip(names, lo, hi):
        width = b - a
        assert width > 0
        # Two generators, 1000 resamples each: endpoints within a fifth of the width.
        assert ours[name][0] == pytest.approx(a, abs=0.2 * width), name
        assert ours[name][1] == pytest.approx(b, abs=0.2 * width), name
