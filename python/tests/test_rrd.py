"""`Study.to_rrd()` against `warpbench log --rrd`: the same recording, as the
official Rerun CLI compares them (`rerun rrd compare`, which ignores the
recordings' ids and wall-clock times), and a valid one (`rerun rrd verify`)."""

import os
import shutil
import subprocess

import pytest

import warpbench

needs_rrd = pytest.mark.skipif(
    not warpbench.HAS_RRD, reason="this build has no Rerun SDK (the `rrd` feature)"
)


@pytest.fixture(scope="session")
def rerun():
    """Runs the official `rerun` CLI; returns its exit code and output."""
    path = shutil.which("rerun")
    if path is None:
        message = "no `rerun` CLI on the PATH (scripts/test installs rerun-sdk)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)

    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([path, *args], capture_output=True, text=True)

    return run


def same_recording(rerun, a, b) -> bool:
    done = rerun("rrd", "compare", "--unordered", str(a), str(b))
    return done.returncode == 0


@needs_rrd
def test_the_recording_is_the_log_commands(folder, cli, rerun, tmp_path):
    study = warpbench.load_study(folder, cache=False)
    ours, theirs = tmp_path / "ours.rrd", tmp_path / "theirs.rrd"
    summary = study.to_rrd(ours)
    cli("log", "--study", str(folder), "--no-cache", "--rrd", str(theirs))
    assert os.fspath(summary["path"]) == os.fspath(ours)
    assert summary["bytes"] == ours.stat().st_size > 0
    assert (summary["recordings"], summary["subjects"]) == (8, 2)
    assert summary["validation"] is True and summary["left_out"] == []
    verified = rerun("rrd", "verify", str(ours))
    assert verified.returncode == 0, verified.stderr
    assert same_recording(rerun, ours, theirs)
    # The comparison can fail: one subject's recording is another recording.
    one = tmp_path / "one.rrd"
    assert study.to_rrd(one, subject="01")["recordings"] == 4
    assert not same_recording(rerun, one, theirs)


@needs_rrd
def test_options_reach_the_recording(folder, cli, rerun, tmp_path):
    study = warpbench.load_study(folder, dims=3, cache=False)
    ours, theirs = tmp_path / "ours3.rrd", tmp_path / "theirs3.rrd"
    study.to_rrd(ours, subject="02", rate_hz=30.0, ci=True, resamples=20, seed=3)
    cli("log", "--study", str(folder), "--no-cache", "--dims", "3", "--subject", "02",
        "--rate-hz", "30", "--ci", "--resamples", "20", "--seed", "3", "--rrd", str(theirs))
    assert same_recording(rerun, ours, theirs)
    other_seed = tmp_path / "seed4.rrd"
    study.to_rrd(other_seed, subject="02", rate_hz=30.0, ci=True, resamples=20, seed=4)
    assert not same_recording(rerun, other_seed, theirs)


@needs_rrd
def test_bad_options_and_paths_are_refused_cleanly(demo, tmp_path):
    out = tmp_path / "x.rrd"
    with pytest.raises(ValueError, match="rate_hz"):
        demo.to_rrd(out, rate_hz=0.0)
    with pytest.raises(ValueError, match="segment_s"):
        demo.to_rrd(out, segment_s=-1.0)
    with pytest.raises(ValueError, match="resamples"):
        demo.to_rrd(out, ci=True, resamples=0)
    with pytest.raises(warpbench.StudyError, match="no subject \"nobody\""):
        demo.to_rrd(out, subject="nobody")
    assert not out.exists()
    missing = tmp_path / "no" / "such" / "folder" / "x.rrd"
    with pytest.raises(OSError, match="writing"):
        demo.to_rrd(missing, subject="01")
    assert not missing.parent.exists()


@pytest.mark.skipif(warpbench.HAS_RRD, reason="this build has the Rerun SDK")
def test_without_the_sdk_the_error_says_how_to_get_it(demo, tmp_path):
    with pytest.raises(warpbench.WarpbenchError, match="--features rrd"):
        demo.to_rrd(tmp_path / "x.rrd")
    assert not (tmp_path / "x.rrd").exists()
