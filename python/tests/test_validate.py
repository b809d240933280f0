"""`Study.validate()` against `validate --json`: the same JSON, number for number."""

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

import warpbench


def test_the_demo_validation_is_the_command_lines(demo, cli):
    ours = demo.validate().to_dict()
    theirs = json.loads(cli("validate", "--json"))
    assert ours == theirs


def test_a_folder_validation_is_the_command_lines(folder, cli):
    study = warpbench.load_study(folder, cache=False)
    assert study.subjects == ["01", "02"]
    assert len(study.recordings) == 8
    ours = study.validate().to_dict()
    theirs = json.loads(cli("validate", "--json", "--study", str(folder), "--no-cache"))
    assert ours == theirs
    # truth.json beside the sessions gives the recovery, as the command line's.
    assert set(ours["recovery_mm"]) == {"01", "02"}


def test_the_intervals_are_the_command_lines(folder, cli):
    study = warpbench.load_study(folder, cache=False)
    ours = study.validate(ci=True, resamples=60, seed=7).to_dict()
    theirs = json.loads(
        cli("validate", "--json", "--ci", "--resamples", "60", "--seed", "7",
            "--study", str(folder), "--no-cache")
    )
    assert ours == theirs
    assert "uncertainty" in ours


def test_trims_and_segments_reach_the_core(folder, cli):
    study = warpbench.load_study(folder, trim="auto", trim_start_s=10.0, trim_end_s=1.0, cache=False)
    ours = study.validate(segment_s=0.75).to_dict()
    theirs = json.loads(
        cli("validate", "--json", "--study", str(folder), "--no-cache", "--trim", "auto",
            "--trim-start-s", "10", "--trim-end-s", "1", "--segment-s", "0.75")
    )
    assert ours == theirs
    assert ours["trims"]["trim_start_s"] == 10.0


def test_the_table_holds_every_mean_error(demo):
    validation = demo.validate()
    table = validation.table()
    tests = validation.to_dict()["tests"]
    expected = sum(len(per_model) for t in tests for per_model in t["mean_error_m"].values())
    assert len(table["test"]) == len(table["subject"]) == len(table["model"]) == expected
    assert table["mean_error_m"].shape == (expected,)
    row = 5
    test = next(t for t in tests if t["test"] == table["test"][row])
    assert test["mean_error_m"][table["subject"][row]][table["model"][row]] == table["mean_error_m"][row]


def test_uncentred_errors_include_the_drift(demo):
    centred = demo.validate().to_dict()["tests"][0]["mean_error_m"]
    uncentred = demo.validate(centred=False).to_dict()["tests"][0]["mean_error_m"]
    # Translating the centres together can only help the median in the mean over subjects.
    mean = lambda d: np.mean([v for s in d.values() for v in s.values()])  # noqa: E731
    assert mean(uncentred) > mean(centred)


def test_the_three_dimensional_demo_validates(cli):
    study = warpbench.demo_study(dims=3)
    assert study.dims == 3
    ours = study.validate().to_dict()
    theirs = json.loads(cli("validate", "--json", "--dims", "3"))
    assert ours == theirs


def test_bad_studies_raise_study_errors(tmp_path):
    with pytest.raises(warpbench.StudyError, match="no session files"):
        warpbench.load_study(tmp_path, cache=False)
    (tmp_path / "broken.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(warpbench.StudyError, match="broken.mcap"):
        warpbench.load_study(tmp_path, cache=False)
    with pytest.raises(warpbench.StudyError, match="not a folder"):
        warpbench.load_study(tmp_path / "broken.mcap", cache=False)
    assert issubclass(warpbench.StudyError, warpbench.WarpbenchError)
    assert not issubclass(warpbench.StudyError, (OSError, ValueError))


def test_bad_options_are_value_errors(demo):
    with pytest.raises(ValueError, match="dims"):
        warpbench.demo_study(dims=4)
    with pytest.raises(ValueError, match="trim"):
        warpbench.demo_study(trim="sometimes")
    with pytest.raises(ValueError, match="trim_start_s"):
        warpbench.demo_study(trim_start_s=math.nan)
    with pytest.raises(ValueError, match="segment_s"):
        demo.validate(segment_s=0.0)


def test_the_retest_is_the_command_lines(folder, cli):
    study = warpbench.load_study(folder, cache=False)
    theirs = json.loads(cli("validate", "--json", "--retest", "--study", str(folder), "--no-cache"))
    assert study.retest() == theirs["retest"]


def test_a_retest_needs_two_viewings(folder, tmp_path):
    for session in folder.glob("*_v1.mcap"):
        (tmp_path / session.name).write_bytes(session.read_bytes())
    with pytest.raises(warpbench.StudyError, match="viewing"):
        warpbench.load_study(tmp_path, cache=False).retest()


def test_skipped_recordings_are_warnings(folder, tmp_path):
    for session in folder.glob("*.mcap"):
        (tmp_path / session.name).write_bytes(session.read_bytes())
    (tmp_path / "s09_m1_v1.mcap").write_bytes(b"truncated")
    with pytest.warns(UserWarning, match="skipped: .*s09_m1_v1"):
        study = warpbench.load_study(tmp_path, cache=False, skip_bad=True)
    assert len(study.recordings) == 8


def test_inspect_is_the_command_lines(folder, cli):
    study = warpbench.load_study(folder, trim="auto", trim_start_s=15.0, cache=False)
    theirs = json.loads(cli("inspect", "--json", "--study", str(folder), "--no-cache",
                            "--trim", "auto", "--trim-start-s", "15"))
    assert study.inspect() == theirs
    row = theirs["recordings"]["s01_m1_v1"]
    recording = next(r for r in study.recordings if r.name == "s01_m1_v1")
    assert row["offset_samples"] == recording.offset_samples
    assert row["pairs"] == len(recording.pairs[0])


def test_the_task_study_is_the_command_lines(folder, cli):
    study = warpbench.load_study(folder, cache=False)
    ours = study.task(subject="01", test=2, seed=5)
    theirs = json.loads(cli("task", "--json", "--study", str(folder), "--no-cache",
                            "--subject", "01", "--test", "2", "--seed", "5"))
    assert ours == theirs
    assert ours["operator_model"]["correspondence"] == "truth"
    with_trials = study.task(subject="01", model="affine", trials=True)
    assert set(with_trials["subjects"]["01"]) == {"affine"}


def shared_robots():
    """../shared/robots beside the checkout (CI has it; a user's clone may not)."""
    robots = Path(__file__).resolve().parents[3] / "shared" / "robots"
    if not robots.is_dir():
        message = f"no {robots} (the real robot descriptions)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return robots


def test_a_task_with_a_urdf_arm_is_the_command_lines(folder, cli):
    urdf = shared_robots() / "so101" / "so101_new_calib.urdf"
    study = warpbench.load_study(folder, cache=False)
    ours = study.task(subject="01", model="similarity", urdf=urdf)
    theirs = json.loads(cli("task", "--json", "--study", str(folder), "--no-cache", "--subject", "01",
                            "--model", "similarity", "--urdf", str(urdf)))
    assert ours == theirs
    assert "gripper_link" in ours["operator_model"]["robot"]
    # The chain's flags and a ring centre reach the core, as the command line's.
    ours = study.task(subject="01", model="similarity", urdf=urdf, tool_offset_m=(0.0, 0.0, 0.02),
                      centre_m=(0.0, 0.2))
    theirs = json.loads(cli("task", "--json", "--study", str(folder), "--no-cache", "--subject", "01",
                            "--model", "similarity", "--urdf", str(urdf), "--tool-offset-m", "0,0,0.02",
                            "--centre-m", "0,0.2"))
    assert ours == theirs
    assert ours["operator_model"]["ring_centres_m"]["01"] == [0.0, 0.2]


def test_a_task_of_a_bad_robot_raises(folder, tmp_path):
    study = warpbench.load_study(folder, cache=False)
    bad = tmp_path / "arm.urdf"
    bad.write_text("<robot name='x'><link name='a'/></robo")
    with pytest.raises(warpbench.RobotError, match="arm.urdf"):
        study.task(urdf=bad)
    with pytest.raises(warpbench.RobotError, match="no_such_link"):
        study.task(urdf=shared_robots() / "so101" / "so101_new_calib.urdf", tip_link="no_such_link")
    with pytest.raises(ValueError, match="centre_m"):
        study.task(centre_m=(float("nan"), 0.0))


def test_a_task_of_a_bad_request_raises(folder):
    study = warpbench.load_study(folder, cache=False)
    with pytest.raises(warpbench.StudyError, match="no such subject"):
        study.task(subject="77")
    with pytest.raises(warpbench.StudyError, match="targets"):
        study.task(targets=4)
    with pytest.raises(ValueError, match="test"):
        study.task(test=5)
    with pytest.raises(warpbench.StudyError, match="planar"):
        warpbench.demo_study(dims=3).task()


def test_recorded_task_sessions_score_as_the_command_lines(folder, cli, tmp_path):
    out = tmp_path / "tasks"
    cli("task", "--study", str(folder), "--no-cache", "--subject", "all", "--model", "similarity",
        "--out", str(out))
    paths = sorted(out.glob("*.mcap"))
    assert len(paths) == 2  # one block per subject
    ours = warpbench.task_report(paths)
    theirs = json.loads(cli("task", "--json", "--report", *map(str, paths)))
    assert ours == theirs
    assert set(ours["subjects"]) == {"01", "02"}
    with_trials = warpbench.task_report(paths, trials=True)
    assert with_trials == json.loads(cli("task", "--json", "--trials", "--report", *map(str, paths)))
    # The same block twice, and a file that is not a task session.
    with pytest.raises(warpbench.StudyError, match="a second block of subject"):
        warpbench.task_report([paths[0], paths[0]])
    with pytest.raises(warpbench.StudyError, match="not-a-session.mcap"):
        bad = tmp_path / "not-a-session.mcap"
        bad.write_bytes(b"\x89MCAP0\r\n truncated")
        warpbench.task_report([bad])
    with pytest.raises(warpbench.StudyError, match="no task sessions"):
        warpbench.task_report([])
