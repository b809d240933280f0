"""Loads and bootstraps report their progress to tqdm when it is installed,
and are silent without it."""

import sys
import types

import warpbench


class FakeBar:
    made = []

    def __init__(self, desc=None, total=None, leave=True):
        self.desc, self.total, self.leave, self.done, self.closed = desc, total, leave, 0, False
        FakeBar.made.append(self)

    def update(self, n):
        self.done += n

    def close(self):
        self.closed = True


def fake_tqdm(monkeypatch):
    """A stand-in tqdm, whether or not the real one is installed."""
    package = types.ModuleType("tqdm")
    fake = types.ModuleType("tqdm.auto")
    fake.tqdm = FakeBar
    package.auto = fake
    monkeypatch.setitem(sys.modules, "tqdm", package)
    monkeypatch.setitem(sys.modules, "tqdm.auto", fake)
    FakeBar.made = []


def test_a_load_drives_a_tqdm_bar(monkeypatch, folder):
    fake_tqdm(monkeypatch)
    study = warpbench.load_study(folder, cache=False)
    assert FakeBar.made, "no bar was made"
    bar = FakeBar.made[0]
    assert bar.total == len(study.recordings) == bar.done
    assert bar.closed and bar.leave is False


def test_without_tqdm_a_load_is_silent(monkeypatch, folder, capsys):
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)  # import fails
    assert len(warpbench.load_study(folder, cache=False).recordings) == 8
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def test_a_studys_bootstrap_counts_every_subjects_resamples(monkeypatch, folder):
    study = warpbench.load_study(folder, cache=False)
    fake_tqdm(monkeypatch)
    study.validate(ci=True, resamples=40)
    (bar,) = [b for b in FakeBar.made if b.desc == "bootstrap"]
    # Two subjects, 40 resamples each, every one counted once.
    assert bar.total == 2 * 40 == bar.done
    assert bar.closed


def test_a_fits_bootstrap_counts_its_resamples(monkeypatch, folder):
    human, robot, _ = warpbench.load_study(folder, cache=False).recordings[0].pairs
    fake_tqdm(monkeypatch)
    warpbench.fit(human, robot, model="similarity", ci=True, resamples=25)
    (bar,) = [b for b in FakeBar.made if b.desc == "bootstrap"]
    assert bar.total == 25 == bar.done
    assert bar.closed
