"""`import_capture` against `warpbench import`: the same session file, byte for byte."""

import pytest

import warpbench


@pytest.fixture(scope="module")
def raw(tmp_path_factory, cli):
    """One simulated recording as a lab has it: a C3D capture and a robot bag."""
    root = tmp_path_factory.mktemp("raw")
    cli("simulate", "--out", str(root / "study"), "--subjects", "1", "--only", "s01_m1_v1",
        "--no-joint-states", "--raw", str(root / "raw"))
    return root / "raw"


def options(raw):
    """The import's markers and robot, as the simulator's IMPORT.txt gives them."""
    words = (raw / "IMPORT.txt").read_text().split()
    flag = lambda name: words[words.index(name) + 1]  # noqa: E731
    return {
        "hand": [flag("--hand")],
        "shoulder": flag("--shoulder"),
        "medial": flag("--medial"),
        "up": flag("--up"),
        "robot_topic": flag("--robot-topic"),
        "robot_origin_m": tuple(float(v) for v in flag("--robot-origin-m").split(",")),
        "robot_arm_m": float(flag("--robot-arm-m")),
    }


def test_the_session_is_the_command_lines(raw, cli, tmp_path):
    o = options(raw)
    human, robot = raw / "capture" / "s01_m1_v1.c3d", raw / "robot" / "s01_m1_v1.mcap"
    theirs = tmp_path / "cli.mcap"
    cli("import", "--human", str(human), "--robot", str(robot), "--subject", "01", "--motion", "1",
        "--viewing", "1", "--hand", o["hand"][0], "--shoulder", o["shoulder"], "--medial", o["medial"],
        "--up", o["up"], "--robot-topic", o["robot_topic"],
        "--robot-origin-m", ",".join(repr(v) for v in o["robot_origin_m"]),
        "--robot-arm-m", repr(o["robot_arm_m"]), "--human-arm-m", "0.6", "--out", str(theirs))
    ours = tmp_path / "py.mcap"
    written = warpbench.import_capture(human, robot, ours, subject="01", motion="1", viewing="1",
                                       human_arm_m=0.6, **o)
    assert str(written) == str(ours)
    assert ours.read_bytes() == theirs.read_bytes()
    # The session loads, aligned as the command line's.
    study = warpbench.load_study(tmp_path, cache=False, trim_start_s=5.0)
    by_name = {r.name: r for r in study.recordings}
    assert sorted(by_name) == ["cli", "py"]
    assert by_name["py"].offset_samples == by_name["cli"].offset_samples
    assert (by_name["py"].pairs[0] == by_name["cli"].pairs[0]).all()


def test_import_failures_name_the_file(raw, tmp_path):
    o = options(raw)
    robot = raw / "robot" / "s01_m1_v1.mcap"
    missing = tmp_path / "missing.c3d"
    with pytest.raises(warpbench.CaptureImportError, match="missing.c3d"):
        warpbench.import_capture(missing, robot, tmp_path / "x.mcap", subject="01", motion="1",
                                 viewing="1", **o)
    broken = tmp_path / "broken.c3d"
    broken.write_bytes(b"\x02\x50" + b"\x00" * 30)
    with pytest.raises(warpbench.CaptureImportError, match="broken.c3d"):
        warpbench.import_capture(broken, robot, tmp_path / "x.mcap", subject="01", motion="1",
                                 viewing="1", **o)
    assert not (tmp_path / "x.mcap").exists()
    exists = tmp_path / "exists.mcap"
    exists.write_bytes(b"")
    with pytest.raises(warpbench.CaptureImportError, match="exists already"):
        warpbench.import_capture(raw / "capture" / "s01_m1_v1.c3d", robot, exists, subject="01",
                                 motion="1", viewing="1", **o)
    with pytest.raises(ValueError, match="up"):
        warpbench.import_capture(missing, robot, tmp_path / "y.mcap", subject="01", motion="1",
                                 viewing="1", **{**o, "up": "sideways"})
