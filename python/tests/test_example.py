"""The notebook example runs end to end, and type-checks against the stubs."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "notebook.py"


def test_the_notebook_example_runs():
    done = subprocess.run([sys.executable, str(EXAMPLE)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "test 1 ANOVA: F(3, 24)" in done.stdout
    assert "round trip through mapping.json: variable_similarity" in done.stdout
    import warpbench

    assert ("study.rrd: 14 recordings" in done.stdout) == warpbench.HAS_RRD


def test_the_example_type_checks_strictly():
    try:
        import mypy.api
    except ImportError:
        if os.environ.get("CI"):
            raise
        pytest.skip("mypy is not installed")
    out, err, status = mypy.api.run(["--strict", str(EXAMPLE)])
    assert status == 0, out + err
