"""The Python package's speed targets (docs/benchmarks.md): a small fit's
time, a large fit's, `Mapping.apply` of 10⁶ points, and a cached folder
study's load and validation. Prints one line a target, best of rounds.

Run with the package built in release (`pip install ./python`):
    python python/benchmarks/bench.py [STUDY_DIR]
"""

import sys
import time

import numpy as np

import warpbench


def best_ms(work, rounds):
    best = float("inf")
    for _ in range(rounds):
        start = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - start)
    return best * 1e3


def path(n, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 120.0
    human = np.column_stack([0.2 * np.sin(0.9 * t), 0.15 * np.cos(0.6 * t) + 0.3])
    human += rng.normal(0, 0.002, human.shape)
    theta = 0.2
    rotation = np.array([[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]])
    robot = 1.4 * human @ rotation + np.array([0.1, -0.05]) + rng.normal(0, 0.003, human.shape)
    return np.ascontiguousarray(human), np.ascontiguousarray(robot)


def main():
    small = path(100, 1)
    print(f"fit/similarity/100 pairs: {1e3 * best_ms(lambda: warpbench.fit(*small, 'similarity'), 2000):.1f} µs")
    large = path(151_200, 2)
    for model in ("similarity", "affine", "variable_similarity"):
        ms = best_ms(lambda: warpbench.fit(*large, model), 20)
        print(f"fit/{model}/151200 pairs: {ms:.2f} ms")
    mapping = warpbench.fit(*large, "variable_similarity")
    points = np.ascontiguousarray(np.tile(large[0], (7, 1))[:1_000_000])
    print(f"apply/variable_similarity/10^6 points: {best_ms(lambda: mapping.apply(points), 20):.2f} ms")
    affine = warpbench.fit(*large, "affine")
    print(f"apply/affine/10^6 points: {best_ms(lambda: affine.apply(points), 20):.2f} ms")
    if len(sys.argv) > 1:
        folder = sys.argv[1]
        warpbench.load_study(folder).validate()  # fills the cache
        ms = best_ms(lambda: warpbench.load_study(folder).validate(), 5)
        print(f"load_study + validate, cached ({folder}): {ms:.1f} ms")


if __name__ == "__main__":
    main()
