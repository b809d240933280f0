"""Shared fixtures: the command line to compare with, the demo study, and
a small study folder written by the command line itself."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

import warpbench


def _cli() -> str:
    """The warpbench binary: $WARPBENCH_BIN (scripts/test sets it), else one on the PATH."""
    path = os.environ.get("WARPBENCH_BIN") or shutil.which("warpbench")
    if path is None:
        message = "no warpbench binary: set WARPBENCH_BIN (scripts/test does)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return path


@pytest.fixture(scope="session")
def cli():
    """Runs the command line with `args`; returns its standard output."""
    binary = _cli()

    def run(*args: str) -> str:
        done = subprocess.run([binary, *args], capture_output=True, text=True)
        if done.returncode != 0:
            raise AssertionError(f"warpbench {' '.join(args)}: exit {done.returncode}: {done.stderr}")
        return done.stdout

    return run


@pytest.fixture(scope="session")
def demo():
    return warpbench.demo_study()


@pytest.fixture(scope="session")
def folder(tmp_path_factory, cli):
    """A simulated study folder: 2 subjects × 2 motions × 2 viewings (the CLI's `simulate`)."""
    out = tmp_path_factory.mktemp("study")
    only = [f"s0{s}_m{m}_v{v}" for s in (1, 2) for m in (1, 2) for v in (1, 2)]
    cli("simulate", "--out", str(out), "--subjects", "2", "--no-joint-states", "--only", *only)
    return Path(out)
