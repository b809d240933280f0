"""`fit` and `Mapping` against `fit --pairs`, `apply`, and the numpy
references of tests/reference/fit_reference.py on the same pairs."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import warpbench

REFERENCE = Path(__file__).resolve().parents[2] / "tests" / "reference"
MODELS = ["traditional", "similarity", "affine", "variable_similarity"]
ARMS = {"human_arm_m": 0.6, "robot_arm_m": 0.8}


@pytest.fixture(scope="module")
def pairs(demo):
    human, robot, _ = demo.recordings[3].pairs
    return human, robot


def write_pairs_csv(path, human, robot):
    """The pairs CSV of `fit --pairs`, every value at full precision (repr)."""
    axes = "xyz"[: human.shape[1]]
    header = [f"human_{a}_m" for a in axes] + [f"robot_{a}_m" for a in axes]
    lines = [",".join(header)]
    for h, r in zip(human, robot):
        lines.append(",".join(repr(float(v)) for v in (*h, *r)))
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("model", MODELS)
def test_fit_is_fit_pairs(model, pairs, cli, tmp_path):
    human, robot = pairs
    csv = tmp_path / "pairs.csv"
    write_pairs_csv(csv, human, robot)
    arms = ["--human-arm-m", "0.6", "--robot-arm-m", "0.8"] if model == "traditional" else []
    theirs = cli("fit", "--pairs", str(csv), "--model", model, *arms)
    kwargs = ARMS if model == "traditional" else {}
    ours = warpbench.fit(human, robot, model, **kwargs)
    assert ours.to_json() == theirs
    assert ours.model == model
    assert warpbench.Mapping.from_json(theirs) == ours


def test_fit_of_three_dimensional_pairs_is_fit_pairs(cli, tmp_path):
    human, robot, _ = warpbench.demo_study(dims=3).recordings[0].pairs
    csv = tmp_path / "pairs3.csv"
    write_pairs_csv(csv, human, robot)
    theirs = cli("fit", "--pairs", str(csv), "--model", "similarity", "--dims", "3")
    ours = warpbench.fit(human, robot, "similarity")
    assert ours.dims == 3
    assert ours.to_json() == theirs


@pytest.mark.parametrize("model", MODELS)
def test_apply_is_the_command_lines(model, pairs, cli, tmp_path):
    human, robot = pairs
    kwargs = ARMS if model == "traditional" else {}
    mapping = warpbench.fit(human, robot, model, **kwargs)
    path = tmp_path / "m.json"
    path.write_text(mapping.to_json())
    points = np.ascontiguousarray(human[::7])
    rows = tmp_path / "in.csv"
    rows.write_text("".join(f"{float(x)!r},{float(y)!r}\n" for x, y in points))
    theirs = np.loadtxt(cli("apply", "--mapping", str(path), "--in", str(rows)).splitlines(), delimiter=",")
    ours = mapping.apply(points)
    assert ours.shape == points.shape and ours.dtype == np.float64
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)


def test_the_numpy_references_agree(pairs):
    sys.path.insert(0, str(REFERENCE))
    import fit_reference as ref

    human, robot = pairs
    similarity = warpbench.fit(human, robot, "similarity").parameters
    expected = ref.skimage_similarity(human, robot)
    assert similarity["scale"] == pytest.approx(expected["scale"], rel=1e-9)
    assert similarity["theta_rad"] == pytest.approx(expected["theta_rad"], rel=1e-9)
    assert [similarity["offset_x_m"], similarity["offset_y_m"]] == pytest.approx(expected["offset_m"], rel=1e-9, abs=1e-12)

    affine = warpbench.fit(human, robot, "affine").parameters
    expected = ref.lstsq_affine(human, robot)
    (a, c), (b, d) = expected["matrix"]
    assert [affine[k] for k in "abcd"] == pytest.approx([a, b, c, d], rel=1e-9)

    traditional = warpbench.fit(human, robot, "traditional", **ARMS).parameters
    expected = ref.traditional(human, robot, 0.6, 0.8)
    assert traditional["scale"] == pytest.approx(expected["scale"], rel=1e-12)
    assert [traditional["offset_x_m"], traditional["offset_y_m"]] == pytest.approx(expected["offset_m"], rel=1e-9, abs=1e-12)

    variable = json.loads(warpbench.fit(human, robot, "variable_similarity").to_json())
    expected = ref.variable_similarity([("r", human, robot)], 0.5)
    assert variable["segments"] == expected["segments"]
    for name, plane in expected["planes"].items():
        assert variable["planes"][name] == pytest.approx(plane, rel=1e-9, abs=1e-12)


def test_a_known_similarity_is_recovered():
    rng = np.random.default_rng(3)
    human = np.cumsum(rng.normal(0, 0.002, (2400, 2)), axis=0)
    theta, scale, offset = 0.3, 1.7, np.array([0.2, -0.1])
    rotation = np.array([[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]])
    robot = scale * human @ rotation + offset
    mapping = warpbench.fit(human, robot, "similarity")
    p = mapping.parameters
    assert p["scale"] == pytest.approx(scale, rel=1e-12)
    assert p["theta_rad"] == pytest.approx(theta, rel=1e-12)
    np.testing.assert_allclose(mapping.apply(human), robot, rtol=0, atol=1e-12)


def test_intervals_come_with_ci(pairs, cli, tmp_path):
    human, robot = pairs
    mapping = warpbench.fit(human, robot, "affine", ci=True, resamples=80, seed=4)
    csv = tmp_path / "pairs.csv"
    write_pairs_csv(csv, human, robot)
    theirs = json.loads(cli("fit", "--pairs", str(csv), "--model", "affine", "--ci",
                            "--resamples", "80", "--seed", "4"))
    ci = mapping.ci95
    assert ci is not None and set(ci) == set(theirs["ci95"])
    for name, (lo, hi) in ci.items():
        assert [lo, hi] == theirs["ci95"][name]
        assert lo <= mapping.parameters[name] <= hi
    assert warpbench.fit(human, robot, "affine").ci95 is None


def test_fit_failures_are_fit_errors():
    still = np.zeros((600, 2))
    with pytest.raises(warpbench.FitError):
        warpbench.fit(still, still, "similarity")
    with pytest.raises(warpbench.FitError, match="not a mapping JSON"):
        warpbench.Mapping.from_json('{"model": "similarity", "scale": 1e400}')
    huge = '{"model":"similarity","scale":1e308,"theta_rad":0.0,"offset_m":[0.0,0.0]}'
    mapping = warpbench.Mapping.from_json(huge)
    with pytest.raises(warpbench.FitError, match="row 0"):
        mapping.apply(np.array([[10.0, 10.0]]))
