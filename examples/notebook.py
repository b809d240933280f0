"""A notebook's analysis with warpbench, end to end (runs headless:
`python examples/notebook.py`; type-checked with `mypy --strict`).

The demo study's validation as the paper reports it, one subject's
mapping refitted and applied to new positions, a sweep of the variable
similarity's segment length, and a mapping file round trip.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import numpy.typing as npt

import warpbench


def mean_error_by_model(validation: warpbench.Validation, test: int) -> dict[str, float]:
    """Test `test`'s error per model, the mean over its subjects, metres."""
    table = validation.table()
    errors = np.asarray(table["mean_error_m"], dtype=np.float64)
    out: dict[str, float] = {}
    for model in sorted(set(table["model"])):
        rows = [
            i
            for i, (t, m) in enumerate(zip(table["test"], table["model"]))
            if t == test and m == model
        ]
        out[model] = float(errors[rows].mean())
    return out


def main() -> None:
    study = warpbench.demo_study()
    print(study)
    validation = study.validate()
    for test in (1, 2, 3, 4):
        errors = mean_error_by_model(validation, test)
        best = min(errors, key=errors.__getitem__)
        shown = ", ".join(f"{m} {1000 * e:.1f} mm" for m, e in errors.items())
        print(f"test {test}: {shown}; best {best}")
    anova = validation.to_dict()["tests"][0]["anova"]
    print(f"test 1 ANOVA: F({anova['df_model']}, {anova['df_error']}) = {anova['F']:.2f}, p = {anova['p']:.2g}")

    recording = study.recordings[0]
    human, robot, _ = recording.pairs
    mapping = warpbench.fit(human, robot, "variable_similarity")
    grid: npt.NDArray[np.float64] = np.ascontiguousarray(
        np.stack(np.meshgrid(np.linspace(-0.2, 0.2, 5), np.linspace(0.1, 0.5, 5)), axis=-1).reshape(-1, 2)
    )
    mapped = mapping.apply(grid)
    print(f"{recording.name}: 25 lattice points mapped, the first to {mapped[0].round(4).tolist()}")

    for segment_s in (0.25, 0.5, 1.0):
        errors = mean_error_by_model(study.validate(segment_s=segment_s), 1)
        print(f"segment {segment_s} s: variable similarity {1000 * errors['variable_similarity']:.2f} mm")

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "mapping.json"
        path.write_text(mapping.to_json())
        again = warpbench.Mapping.from_json(path.read_text())
        assert again == mapping
        print(f"round trip through {path.name}: {json.loads(again.to_json())['model']}")

        # The study's Rerun recording (`warpbench log`); open it with `rerun study.rrd`.
        if warpbench.HAS_RRD:
            written = study.to_rrd(Path(folder) / "study.rrd", subject="01")
            print(f"study.rrd: {written['recordings']} recordings, {written['bytes'] / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
