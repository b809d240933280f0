#!/usr/bin/env python3
"""Independent reference values for the 3-D fitting core (tests/it/fit3.rs,
docs/design.md §2.1).

Writes 3-D pairs CSVs under tests/data/ and prints, for each, the mappings an
independent implementation gives:
  * similarity: scikit-image's SimilarityTransform(dimensionality=3)
    (Umeyama), and the rotation again from scipy's Rotation.align_vectors on
    the centred points,
  * affine: numpy.linalg.lstsq on [x y z 1],
  * traditional: numpy means,
  * variable similarity: segments cut here (the second-singular-value rule),
    each fitted with scikit-image, its rotation vector by scipy's
    Rotation.as_rotvec, the seven hyperplanes by numpy.linalg.lstsq.
Run:  pip install numpy scipy scikit-image && python3 tests/reference/fit3_reference.py
The numbers it prints are hard-coded in tests/it/fit3.rs.
"""
import csv
import json
import os

import numpy as np
from scipy.spatial.transform import Rotation
from skimage.transform import SimilarityTransform

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "data")
RATE_HZ = 120.0
MIN_SEGMENT_SPREAD_M = 0.005
COLUMNS = ["recording", "human_x_m", "human_y_m", "human_z_m", "robot_x_m", "robot_y_m", "robot_z_m"]


def human_path(rng, n, phase):
    t = np.arange(n) / RATE_HZ
    x = 0.1 + 0.22 * np.sin(2 * np.pi * 0.31 * t + phase)
    y = 0.45 + 0.16 * np.sin(2 * np.pi * 0.47 * t + 2 * phase + 0.3)
    z = -0.05 + 0.12 * np.sin(2 * np.pi * 0.23 * t + 0.5 * phase + 1.1)
    return np.column_stack([x, y, z]) + rng.normal(0, 0.001, (n, 3))


def write_csv(name, recordings):
    with open(os.path.join(DATA, name), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(COLUMNS)
        for rec, h, r in recordings:
            for hp, rp in zip(h, r):
                w.writerow([rec] + [repr(float(v)) for v in hp] + [repr(float(v)) for v in rp])


def skimage_similarity(h, r):
    tf = SimilarityTransform.from_estimate(h, r)
    assert tf
    m = tf.params[:3, :3]
    scale = float(np.cbrt(np.linalg.det(m)))
    rot = m / scale
    return {
        "scale": scale,
        "rotation_vector_rad": Rotation.from_matrix(rot).as_rotvec().tolist(),
        "offset_m": tf.params[:3, 3].tolist(),
    }


def scipy_rotation(h, r):
    """The rotation alone: align_vectors(a, b) finds R minimising Σ‖a − R b‖²."""
    rot, _ = Rotation.align_vectors(r - r.mean(0), h - h.mean(0))
    return rot.as_rotvec().tolist()


def lstsq_affine(h, r):
    A = np.column_stack([h, np.ones(len(h))])
    coef, *_ = np.linalg.lstsq(A, r, rcond=None)
    return {"matrix": coef[:3].tolist(), "offset_m": coef[3].tolist()}


def traditional(h, r, human_arm_m, robot_arm_m):
    s = robot_arm_m / human_arm_m
    return {"scale": s, "offset_m": (r.mean(0) - s * h.mean(0)).tolist()}


def variable_similarity(recordings, segment_s):
    n = int(round(segment_s * RATE_HZ))
    rows, params = [], []
    for _, h, r in recordings:
        for start in range(0, len(h) - n + 1, n):  # contiguous: no gaps in a CSV
            hs, rs = h[start:start + n], r[start:start + n]
            second = np.linalg.svd(hs - hs.mean(0), compute_uv=False)[1] / np.sqrt(n)
            if second < MIN_SEGMENT_SPREAD_M:
                continue
            s = skimage_similarity(hs, rs)
            rows.append([hs[0, 0], hs[0, 1], hs[0, 2], 1.0])
            params.append(s["rotation_vector_rad"] + [s["scale"]] + s["offset_m"])
    A, P = np.array(rows), np.array(params)
    coef, *_ = np.linalg.lstsq(A, P, rcond=None)
    names = ["omega_x_rad", "omega_y_rad", "omega_z_rad", "scale", "offset_x_m", "offset_y_m", "offset_z_m"]
    return {"segments": len(rows), "planes": {k: coef[:, i].tolist() for i, k in enumerate(names)}}


def main():
    os.makedirs(DATA, exist_ok=True)
    rng = np.random.default_rng(20121215)
    out = {}

    # 1. Nearly a 3-D similarity, with noise and a mild non-linearity.
    h = human_path(rng, 1500, 0.0)
    rot = Rotation.from_rotvec([0.15, -0.32, 0.48]).as_matrix()
    r = 1.31 * h @ rot.T + np.array([0.05, -0.12, 0.3])
    r += 0.02 * np.column_stack([h[:, 1] ** 2, h[:, 0] * h[:, 2], h[:, 0] ** 2]) + rng.normal(0, 0.0015, h.shape)
    write_csv("similarity3_pairs.csv", [("s1", h, r)])
    out["similarity3_pairs.csv"] = {
        "similarity": skimage_similarity(h, r),
        "scipy_rotation_vector_rad": scipy_rotation(h, r),
        "affine": lstsq_affine(h, r),
        "traditional": traditional(h, r, 0.62, 0.821),
    }

    # 2. Three recordings of a position-dependent 3-D warp; one pauses (the
    #    spread rule skips its still segments).
    recs = []
    for k, phase in enumerate([0.2, 1.4, 2.9]):
        h = human_path(rng, 1500 + 37 * k, phase)
        if k == 1:
            h[600:840] = h[600] + rng.normal(0, 0.0005, (240, 3))
        r = np.empty_like(h)
        for i, p in enumerate(h):
            omega = np.array([0.1 * p[2], -0.2 + 0.3 * p[1], -0.35 * p[0] + 0.05])
            c = 1.25 + 0.2 * p[1] - 0.1 * p[2]
            gamma = np.array([0.02 + 0.03 * p[1], -0.05, 0.1 + 0.02 * p[0]])
            r[i] = c * Rotation.from_rotvec(omega).as_matrix() @ p + gamma
        r += rng.normal(0, 0.0015, h.shape)
        recs.append((f"r{k + 1}", h, r))
    write_csv("variable3_pairs.csv", recs)
    hall = np.vstack([h for _, h, _ in recs])
    rall = np.vstack([r for _, _, r in recs])
    out["variable3_pairs.csv"] = {
        "variable_similarity_0.5": variable_similarity(recs, 0.5),
        "similarity": skimage_similarity(hall, rall),
        "affine": lstsq_affine(hall, rall),
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
