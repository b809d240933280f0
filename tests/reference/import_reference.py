#!/usr/bin/env python3
"""Reference values of `warpbench import` on the real captures of ../shared/data.

An independent implementation of docs/design.md §3 "Import" (the human side):
the captures are read by the `c3d` package (pip install c3d==0.6.0), the
shoulder frame, the hand and the 120 Hz resampling computed with numpy.
The printed numbers are hard-coded in tests/it/import.rs.

    python3 tests/reference/import_reference.py [path/to/shared/data]
"""
import math
import sys
import warnings

import c3d
import numpy as np

warnings.simplefilter("ignore")
DATA = sys.argv[1] if len(sys.argv) > 1 else "../shared/data"
UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


def read(path):
    reader = c3d.Reader(open(path, "rb"))
    frames = np.array([p.copy() for _, p, _ in reader.read_frames()])
    used = reader.point_used
    labels = [label.strip() for label in reader.point_labels][:used]
    scale = float(reader.point_scale)
    xyz = frames[:, :used, :3].astype(np.float64)
    if scale > 0:
        # Integer data: c3d returns float32(i·s); recover i, then i·s in float64.
        xyz = np.round(xyz / abs(scale)) * abs(scale)
    units = reader.get("POINT:UNITS").string_value.strip().strip("\x00").strip().lower()
    valid = frames[:, :used, 3] >= 0
    return dict(
        labels=labels,
        xyz=xyz * UNITS[units],
        factor=UNITS[units],
        valid=valid,
        rate=float(reader.point_rate),
        first=int(reader.header.first_frame),
    )


def find(labels, name):
    if name in labels:
        return labels.index(name)
    hits = [i for i, l in enumerate(labels) if ":" in l and l.rsplit(":", 1)[1].strip() == name]
    assert len(hits) == 1, (name, hits)
    return hits[0]


def marker_mean(cap, ref):
    if isinstance(ref, tuple):
        return np.array(ref, dtype=np.float64) * cap["factor"]
    i = find(cap["labels"], ref)
    return cap["xyz"][cap["valid"][:, i], i].mean(axis=0)


def import_human(cap, hand, shoulder, medial, up=(0.0, 0.0, 1.0), elbow=None):
    o = marker_mean(cap, shoulder)
    m = marker_mean(cap, medial)
    u = np.array(up)
    d = o - m
    across = d - u * d.dot(u)
    x = across / np.linalg.norm(across)
    y = np.cross(u, x)
    idx = [find(cap["labels"], h) for h in hand]
    hand_valid = cap["valid"][:, idx].all(axis=1)
    hand_lab = cap["xyz"][:, idx].sum(axis=1) / len(idx)
    rel = hand_lab - o
    local = np.stack([rel @ x, rel @ y, rel @ u], axis=1)
    rate, first = cap["rate"], cap["first"]
    valid_frames = np.flatnonzero(hand_valid)
    i0, il = valid_frames[0], valid_frames[-1]
    count = math.floor((il - i0) * 120.0 / rate)
    stamps, points = [], []
    for k in range(count + 1):
        off = k * rate / 120.0
        whole = math.floor(off)
        a = i0 + whole
        if off == whole:
            p = local[a] if hand_valid[a] else None
        elif a + 1 < len(local) and hand_valid[a] and hand_valid[a + 1]:
            p = local[a] + (local[a + 1] - local[a]) * (off - whole)
        else:
            p = None
        if p is not None:
            t = (first - 1 + i0) / rate + k / 120.0
            stamps.append(math.floor(t * 1e9 + 0.5))
            points.append(p)
    points = np.array(points)
    arm = None
    if elbow is not None:
        e = find(cap["labels"], elbow)
        s = find(cap["labels"], shoulder)
        ok = cap["valid"][:, e] & cap["valid"][:, s] & hand_valid
        lengths = np.linalg.norm(cap["xyz"][ok, s] - cap["xyz"][ok, e], axis=1) + np.linalg.norm(
            cap["xyz"][ok, e] - hand_lab[ok], axis=1
        )
        arm = float(np.median(lengths))
    return np.array(stamps), points, arm


def report(name, stamps, points, arm):
    n = len(points)
    k = np.arange(n, dtype=np.float64)
    print(f"// {name}")
    print(f"count: {n}, first_ns: {stamps[0]}, last_ns: {stamps[-1]},")
    print(f"sum_m: [{points[:, 0].sum()!r}, {points[:, 1].sum()!r}, {points[:, 2].sum()!r}],")
    print(f"weighted_sum_m: [{(k * points[:, 0]).sum()!r}, {(k * points[:, 1]).sum()!r}, {(k * points[:, 2]).sum()!r}],")
    for i in (0, n // 3, n - 1):
        print(f"point {i}: stamp {stamps[i]} [{points[i, 0]!r}, {points[i, 1]!r}, {points[i, 2]!r}]")
    if arm is not None:
        print(f"arm_m: {arm!r}")
    print()


tennis = read(f"{DATA}/kinematics_tennis_serve.c3d")
report("tennis", *import_human(tennis, ["RWRA", "RWRB"], "RSHO", "LSHO", elbow="RELB"))

bkin = read(f"{DATA}/BKINtechnologies.c3d")
report("bkin", *import_human(bkin, ["Right_Hand"], (0.25, 0.2, 0.0), (-0.1, 0.2, 0.0)))

for enc in ["pc_int", "dec_int", "sgi_int", "pc_real", "dec_real", "sgi_real"]:
    cap = read(f"{DATA}/sample02/{enc}.c3d")
    valid = cap["valid"].mean(axis=0)
    print(f"// sample02 {enc}: valid fraction RFA1 {valid[find(cap['labels'], 'RFA1')]!r}")
    report(f"sample02 {enc}", *import_human(cap, ["RFA1", "RFA2"], "RAR1", "LAR1"))
