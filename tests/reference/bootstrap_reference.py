#!/usr/bin/env python3
"""A straightforward numpy/scikit-image block bootstrap of a similarity fit.

The independent side of `warpbench fit --pairs CSV --model similarity --ci`
(docs/uncertainty.md): every resample is built from the pairs themselves —
circular blocks of round(block_s * 120) pairs drawn with replacement within
each recording, ceil(n / b) blocks cut to n pairs — and refitted with
scikit-image's SimilarityTransform (Umeyama); the intervals are
np.percentile's 2.5th and 97.5th. The random numbers are numpy's, not
warpbench's, so the two agree only to the bootstrap's own Monte Carlo error
(with 1000 resamples, a few per cent of an interval's width). Used for the
speed ratio in docs/benchmarks.md.

Run:  pip install numpy scikit-image
      python3 tests/reference/bootstrap_reference.py write PAIRS.csv
      python3 tests/reference/bootstrap_reference.py PAIRS.csv [RESAMPLES] [BLOCK_S]
"""
import csv
import json
import sys

import numpy as np
from skimage.transform import SimilarityTransform

RATE_HZ = 120.0
# The written study: one subject's 14 recordings of 90 s (the demo's shape),
# robot = [x y] c T(theta) + gamma plus AR(1) noise (phi per 120 Hz sample).
RECORDINGS, SECONDS = 14, 90
SCALE, THETA_RAD, OFFSET_M = 1.1, 0.3, (0.05, -0.02)
PHI, SIGMA_M = 0.98, 0.005


def ar1(rng, n):
    e = rng.normal(0.0, SIGMA_M * np.sqrt(1 - PHI**2), (n, 2))
    x = np.empty((n, 2))
    x[0] = rng.normal(0.0, SIGMA_M, 2)
    for i in range(1, n):
        x[i] = PHI * x[i - 1] + e[i]
    return x


def write(path):
    rng = np.random.default_rng(29)
    T = np.array([[np.cos(THETA_RAD), np.sin(THETA_RAD)], [-np.sin(THETA_RAD), np.cos(THETA_RAD)]])
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["recording", "human_x_m", "human_y_m", "robot_x_m", "robot_y_m"])
        for k in range(RECORDINGS):
            n = int(SECONDS * RATE_HZ)
            t = np.arange(n) / RATE_HZ
            phase = 0.7 * k
            h = np.column_stack([
                0.1 + 0.22 * np.sin(2 * np.pi * 0.31 * t + phase),
                0.45 + 0.16 * np.sin(2 * np.pi * 0.47 * t + 2 * phase + 0.3),
            ])
            r = SCALE * h @ T + np.array(OFFSET_M) + ar1(rng, n)
            for (hx, hy), (rx, ry) in zip(h, r):
                w.writerow([f"r{k:02}", repr(float(hx)), repr(float(hy)), repr(float(rx)), repr(float(ry))])


def read(path):
    recordings = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            recordings.setdefault(row["recording"], []).append(
                [float(row[c]) for c in ("human_x_m", "human_y_m", "robot_x_m", "robot_y_m")]
            )
    return [np.array(v) for v in recordings.values()]


def similarity(h, r):
    if hasattr(SimilarityTransform, "from_estimate"):  # scikit-image ≥ 0.26
        tf = SimilarityTransform.from_estimate(h, r)
        assert tf
    else:
        tf = SimilarityTransform()
        assert tf.estimate(h, r)
    return [float(tf.scale), float(tf.rotation), *map(float, tf.translation)]


def bootstrap(recordings, resamples, block_s, seed=0):
    rng = np.random.default_rng(seed)
    b = int(round(block_s * RATE_HZ))
    draws = []
    for _ in range(resamples):
        parts = []
        for rec in recordings:
            n = len(rec)
            starts = rng.integers(0, n, -(-n // b))
            idx = ((starts[:, None] + np.arange(b)[None, :]) % n).ravel()[:n]
            parts.append(rec[idx])
        pairs = np.concatenate(parts)
        draws.append(similarity(pairs[:, :2], pairs[:, 2:]))
    return np.array(draws)


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "write":
        write(sys.argv[2])
        return
    path = sys.argv[1]
    resamples = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    block_s = float(sys.argv[3]) if len(sys.argv) > 3 else 2.0
    recordings = read(path)
    allp = np.concatenate(recordings)
    point = similarity(allp[:, :2], allp[:, 2:])
    draws = bootstrap(recordings, resamples, block_s)
    # Rotations unwrapped about the point estimate before the percentiles.
    draws[:, 1] = point[1] + (draws[:, 1] - point[1] + np.pi) % (2 * np.pi) - np.pi
    names = ["scale", "theta_rad", "offset_x_m", "offset_y_m"]
    lo, hi = np.percentile(draws, [2.5, 97.5], axis=0)
    print(json.dumps({
        "point": dict(zip(names, point)),
        "ci95": {k: [float(a), float(b)] for k, a, b in zip(names, lo, hi)},
        "resamples": resamples,
        "block_s": block_s,
    }, indent=2))


if __name__ == "__main__":
    main()
