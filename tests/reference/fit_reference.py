#!/usr/bin/env python3
"""Independent reference values for the fitting core (tests/it/fit.rs).

Writes the pairs CSVs under tests/data/ and prints, for each, the mappings an
independent implementation of docs/design.md §2 gives:
  * similarity: scikit-image's SimilarityTransform estimate (Umeyama),
  * affine: numpy.linalg.lstsq on [x y 1] (ordinary least squares; NOT
    scikit-image's AffineTransform, which is a normalized DLT),
  * traditional: numpy means,
  * variable similarity: segments cut here, each fitted with scikit-image,
    planes by numpy.linalg.lstsq.
Run:  pip install numpy scikit-image && python3 tests/reference/fit_reference.py
The numbers it prints are hard-coded in tests/it/fit.rs.
"""
import csv
import json
import os

import numpy as np
from skimage.transform import SimilarityTransform

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "data")
RATE_HZ = 120.0
MIN_SEGMENT_SPREAD_M = 0.005


def human_path(rng, n, phase):
    t = np.arange(n) / RATE_HZ
    x = 0.1 + 0.22 * np.sin(2 * np.pi * 0.31 * t + phase)
    y = 0.45 + 0.16 * np.sin(2 * np.pi * 0.47 * t + 2 * phase + 0.3)
    return np.column_stack([x, y]) + rng.normal(0, 0.001, (n, 2))


def similarity_row(h, c, theta, gamma):
    """[x' y'] = [x y] c T(theta) + gamma, T = [[cos, sin], [-sin, cos]]."""
    T = np.array([[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]])
    return c * h @ T + gamma


def write_csv(name, recordings):
    path = os.path.join(DATA, name)
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["recording", "human_x_m", "human_y_m", "robot_x_m", "robot_y_m"])
        for rec, h, r in recordings:
            for (hx, hy), (rx, ry) in zip(h, r):
                w.writerow([rec, repr(float(hx)), repr(float(hy)), repr(float(rx)), repr(float(ry))])


def skimage_similarity(h, r):
    tf = SimilarityTransform.from_estimate(h, r) if hasattr(SimilarityTransform, "from_estimate") else None
    if tf is None or not tf:
        tf = SimilarityTransform()
        assert tf.estimate(h, r)
    # skimage: dst = s R src + t (column vectors), R a CCW rotation: the same
    # theta and scale as the row-vector convention.
    return {"scale": float(tf.scale), "theta_rad": float(tf.rotation), "offset_m": [float(v) for v in tf.translation]}


def lstsq_affine(h, r):
    A = np.column_stack([h, np.ones(len(h))])
    coef, *_ = np.linalg.lstsq(A, r, rcond=None)
    M, g = coef[:2], coef[2]
    return {"matrix": M.tolist(), "offset_m": g.tolist()}


def traditional(h, r, human_arm_m, robot_arm_m):
    s = robot_arm_m / human_arm_m
    return {"scale": s, "offset_m": (r.mean(0) - s * h.mean(0)).tolist()}


def variable_similarity(recordings, segment_s):
    n = int(round(segment_s * RATE_HZ))
    rows, params = [], []
    for _, h, r in recordings:
        for start in range(0, len(h) - n + 1, n):  # contiguous: no gaps in a CSV
            hs, rs = h[start:start + n], r[start:start + n]
            spread = np.sqrt(np.mean(np.sum((hs - hs.mean(0)) ** 2, axis=1)))
            if spread < MIN_SEGMENT_SPREAD_M:
                continue
            s = skimage_similarity(hs, rs)
            rows.append([hs[0, 0], hs[0, 1], 1.0])
            params.append([s["theta_rad"], s["scale"], s["offset_m"][0], s["offset_m"][1]])
    A, P = np.array(rows), np.array(params)
    coef, *_ = np.linalg.lstsq(A, P, rcond=None)
    names = ["theta_rad", "scale", "offset_x_m", "offset_y_m"]
    return {"segments": len(rows), "planes": {k: coef[:, i].tolist() for i, k in enumerate(names)}}


def main():
    os.makedirs(DATA, exist_ok=True)
    rng = np.random.default_rng(20120624)
    out = {}

    # 1. Nearly a similarity, with noise and a mild non-linearity.
    h = human_path(rng, 1500, 0.0)
    r = similarity_row(h, 1.31, 0.21, np.array([0.05, -0.12]))
    r += 0.02 * np.column_stack([h[:, 1] ** 2, h[:, 0] * h[:, 1]]) + rng.normal(0, 0.0015, h.shape)
    write_csv("similarity_pairs.csv", [("s1", h, r)])
    out["similarity_pairs.csv"] = {
        "similarity": skimage_similarity(h, r),
        "affine": lstsq_affine(h, r),
        "traditional": traditional(h, r, 0.62, 0.821),
    }

    # 2. An affine map with shear and differential scale.
    h = human_path(rng, 1300, 0.7)
    M = np.array([[1.12, 0.31], [-0.18, 1.47]])
    r = h @ M + np.array([-0.07, 0.02]) + 0.05 * np.column_stack([h[:, 0] ** 2, np.zeros(len(h))])
    r += rng.normal(0, 0.002, h.shape)
    write_csv("affine_pairs.csv", [("a1", h, r)])
    out["affine_pairs.csv"] = {"affine": lstsq_affine(h, r), "similarity": skimage_similarity(h, r)}

    # 3. Three recordings of a position-dependent warp; one pauses (spread rule).
    recs = []
    for k, phase in enumerate([0.2, 1.4, 2.9]):
        h = human_path(rng, 1500 + 37 * k, phase)
        if k == 1:  # a 2 s pause: the hand rests (1 mm noise only)
            h[600:840] = h[600] + rng.normal(0, 0.0005, (240, 2))
        theta = -0.35 * h[:, 0] + 0.05
        c = 1.25 + 0.2 * h[:, 1]
        r = np.empty_like(h)
        for i in range(len(h)):
            r[i] = similarity_row(h[i:i + 1], c[i], theta[i], np.array([0.02 + 0.03 * h[i, 1], -0.05]))[0]
        r += rng.normal(0, 0.0015, h.shape)
        recs.append((f"r{k + 1}", h, r))
    write_csv("variable_pairs.csv", recs)
    hall = np.vstack([h for _, h, _ in recs])
    rall = np.vstack([r for _, _, r in recs])
    out["variable_pairs.csv"] = {
        "variable_similarity_0.5": variable_similarity(recs, 0.5),
        "variable_similarity_1.0": variable_similarity(recs, 1.0),
        "similarity": skimage_similarity(hall, rall),
        "affine": lstsq_affine(hall, rall),
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
