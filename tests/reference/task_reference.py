#!/usr/bin/env python3
"""The task measures, computed the plain way (numpy), on a logged block.

The block is built from closed formulas (below; tests/it/task.rs builds the
same one): a ring task of 5 targets, amplitudes 0.1 and 0.2 m, widths 0.02
and 0.04 m; each trial a minimum-jerk move past or short of the target, a
pause, a corrective move, a hold; one time-out; two clamped spells; the
robot stream sampled at 100 Hz on a clock that starts at 1.7e9 s.

1. Prints every trial's measures, every condition's (effective width,
   amplitude, ID, throughput, movement time, error rate) and the block's
   (means, Fitts' regression) as JSON: tests/it/task.rs hard-codes them.
2. With `--write FILE`, writes the block as a task session with the Python
   ROS 2 MCAP writer (mcap + mcap-ros2-support): the interop test reads it
   and must score it to the same numbers.

Run:  pip install numpy mcap mcap-ros2-support
      python3 tests/reference/task_reference.py [--write FILE.mcap]
"""
import json
import math
import sys

import numpy as np

ORIGIN_NS = 1_700_000_000_000_000_000
TARGETS = 5
AMPLITUDES_M = [0.1, 0.2]
WIDTHS_M = [0.02, 0.04]
DWELL_S = 0.3
TIMEOUT_S = 6.0
CENTRE_M = (0.15, 0.5)
SAMPLE_NS = 10_000_000
TIMEOUT_TRIAL = 16  # the 17th trial end of the block (condition 2, trial 4)


def conditions():
    return [(a, w) for a in AMPLITUDES_M for w in WIDTHS_M]


def ring(amplitude_m):
    out = []
    for j in range(TARGETS):
        angle = math.pi / 2 - 2 * math.pi * j / TARGETS
        out.append((CENTRE_M[0] + amplitude_m / 2 * math.cos(angle),
                    CENTRE_M[1] + amplitude_m / 2 * math.sin(angle)))
    return out


def min_jerk(tau):
    t = min(max(tau, 0.0), 1.0)
    return t * t * t * (10.0 + t * (-15.0 + 6.0 * t))


def build():
    """Pieces of the path, the trial ends and the events, all in ns after the origin."""
    order = [(i * ((TARGETS + 1) // 2)) % TARGETS for i in range(TARGETS + 1)]
    pieces = []  # (t0_ns, t1_ns, from, to): min-jerk from -> to; from == to holds
    events = []  # (ns, kind, condition, trial, target)
    previous = CENTRE_M
    start = 0
    g = 0
    for c, (a, w) in enumerate(conditions()):
        targets = ring(a)
        for i, j in enumerate(order):
            tx, ty = targets[j]
            dx, dy = tx - previous[0], ty - previous[1]
            d = math.hypot(dx, dy)
            ux, uy = dx / d, dy / d
            nx, ny = -uy, ux
            over = 0.012 * math.sin(1.3 * g + 0.2)
            lat = 0.006 * math.cos(0.7 * g)
            q = (tx + ux * over + nx * lat, ty + uy * over + ny * lat)
            if g == TIMEOUT_TRIAL:
                e = (tx + nx * (w / 2 + 0.01), ty + ny * (w / 2 + 0.01))
            else:
                ea, ec = 0.003 * math.sin(2.1 * g), 0.002 * math.cos(1.7 * g)
                e = (tx + ux * ea + nx * ec, ty + uy * ea + ny * ec)
            d1 = 400_000_000 + 3_700_000 * (g % 5)
            p1 = 100_000_000 + 1_300_000 * (g % 3)
            d2 = 250_000_000 + 2_900_000 * (g % 4)
            hold = 350_000_000 + 1_100_000 * (g % 2)
            events.append((start, "onset", c, i, (tx, ty)))
            if g == 3:
                events.append((start + 50_000_000, "clamp_on", c, i, (tx, ty)))
                events.append((start + 300_000_000, "clamp_off", c, i, (tx, ty)))
            if g == 9:
                events.append((start + 120_000_000, "clamp_on", c, i, (tx, ty)))
            if g == 10:
                events.append((start + 20_000_000, "clamp_off", c, i, (tx, ty)))
            t = start
            pieces.append((t, t + d1, previous, q))
            t += d1
            pieces.append((t, t + p1, q, q))
            t += p1
            pieces.append((t, t + d2, q, e))
            t += d2
            pieces.append((t, t + hold, e, e))
            t += hold
            kind = "timeout" if g == TIMEOUT_TRIAL else "selection"
            events.append((t, kind, c, i, (tx, ty)))
            previous = e
            start = t
            g += 1
    return pieces, events, start


def position(pieces, t_ns):
    if t_ns <= pieces[0][0]:
        return pieces[0][2]
    for t0, t1, a, b in pieces:
        if t0 <= t_ns < t1:
            s = min_jerk((t_ns - t0) / (t1 - t0))
            return (a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s)
    return pieces[-1][3]


def streams():
    pieces, events, end = build()
    times_ns = list(range(0, end + 50_000_000 + 1, SAMPLE_NS))
    robot = [position(pieces, t) for t in times_ns]
    hand = [(0.8 * x - 0.05, 0.8 * y - 0.1) for x, y in robot]
    return times_ns, robot, hand, events


def measures():
    times_ns, robot, _, events = streams()
    t = np.array(times_ns, dtype=np.float64) / 1e9
    rx = np.array([p[0] for p in robot])
    ry = np.array([p[1] for p in robot])

    def at(time_s):
        return np.array([np.interp(time_s, t, rx), np.interp(time_s, t, ry)])

    clamps = []
    on = None
    for ns, kind, *_ in events:
        if kind == "clamp_on" and on is None:
            on = ns / 1e9
        elif kind == "clamp_off" and on is not None:
            clamps.append((on, ns / 1e9))
            on = None
    if on is not None:
        clamps.append((on, t[-1]))

    ends = [(ns / 1e9, kind == "selection", c, i, target) for ns, kind, c, i, target in events
            if kind in ("selection", "timeout")]
    out_conditions = []
    trials = []
    for c, (a, w) in enumerate(conditions()):
        mine = [e for e in ends if e[2] == c]
        rows = []
        for k in range(1, TARGETS + 1):
            t0 = mine[k - 1][0]
            t1, selected, _, _, target = mine[k]
            target = np.array(target)
            inner = (t > t0) & (t < t1)
            pts = np.vstack([at(t0), np.column_stack([rx[inner], ry[inner]]), at(t1)])
            pts_t = np.concatenate([[t0], t[inner], [t1]])
            start, endpoint = pts[0], pts[-1]
            axis = target - start
            u = axis / np.linalg.norm(axis)
            dx = float(np.dot(endpoint - target, u))
            steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
            path = float(steps.sum())
            inside = np.linalg.norm(pts - target, axis=1) <= w / 2
            entries = int(inside[0]) + int(np.sum(inside[1:] & ~inside[:-1]))
            dt = np.diff(pts_t)
            speeds = steps[dt > 0] / dt[dt > 0]
            threshold = 0.2 * speeds.max()
            corrections, above_once, dipped = 0, False, False
            for v in speeds:
                if v > threshold:
                    if dipped:
                        corrections += 1
                        dipped = False
                    above_once = True
                elif v < threshold and above_once:
                    dipped = True
            clamped = sum(max(0.0, min(off, t1) - max(on_, t0)) for on_, off in clamps) / (t1 - t0)
            row = {
                "condition": c, "trial": k,
                "movement_time_s": t1 - t0, "selected": selected,
                "dx_m": dx, "actual_amplitude_m": float(np.linalg.norm(axis)) + dx,
                "path_length_m": path,
                "path_efficiency": float(np.linalg.norm(endpoint - start)) / path,
                "entries": entries, "corrections": corrections, "clamped_fraction": clamped,
            }
            rows.append(row)
        dxs = np.array([r["dx_m"] for r in rows])
        we = 4.133 * np.std(dxs, ddof=1)
        ae = np.mean([r["actual_amplitude_m"] for r in rows])
        ide = math.log2(ae / we + 1)
        mt = np.mean([r["movement_time_s"] for r in rows])
        out_conditions.append({
            "amplitude_m": a, "width_m": w,
            "effective_width_m": float(we), "effective_amplitude_m": float(ae),
            "effective_id_bits": ide, "throughput_bps": ide / mt,
            "movement_time_s": float(mt),
            "error_rate": float(np.mean([not r["selected"] for r in rows])),
        })
        trials.extend(rows)
    ids = np.array([math.log2(a / w + 1) for a, w in conditions()])
    mts = np.array([c["movement_time_s"] for c in out_conditions])
    b, a0 = np.polyfit(ids, mts, 1)
    r2 = np.corrcoef(ids, mts)[0, 1] ** 2
    block = {
        "throughput_bps": float(np.mean([c["throughput_bps"] for c in out_conditions])),
        "movement_time_s": float(np.mean(mts)),
        "error_rate": float(np.mean([c["error_rate"] for c in out_conditions])),
        "path_efficiency": float(np.mean([r["path_efficiency"] for r in trials])),
        "corrections_per_trial": float(np.mean([r["corrections"] for r in trials])),
        "clamped_fraction": float(np.mean([r["clamped_fraction"] for r in trials])),
        "fitts": {"a_s": float(a0), "b_s_per_bit": float(b), "r2": float(r2)},
    }
    return {"block": block, "conditions": out_conditions, "trials": trials}


POINT_STAMPED = """std_msgs/Header header
Point point
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
"""

TASK_EVENT = """std_msgs/Header header
string kind
uint32 condition
uint32 trial
float64 amplitude_m
float64 width_m
geometry_msgs/Point target
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
"""


def write(path):
    from mcap_ros2.writer import Writer

    times_ns, robot, hand, events = streams()

    def stamp(ns):
        absolute = ORIGIN_NS + ns
        return {"sec": absolute // 1_000_000_000, "nanosec": absolute % 1_000_000_000}

    with open(path, "wb") as f:
        writer = Writer(f)
        point = writer.register_msgdef("geometry_msgs/msg/PointStamped", POINT_STAMPED)
        event = writer.register_msgdef("warpbench_msgs/msg/TaskEvent", TASK_EVENT)
        # Topics interleaved in time, as a rig logs them.
        merged = []
        for ns, p in zip(times_ns, hand):
            merged.append((ns, 0, "/human/hand", point, {
                "header": {"stamp": stamp(ns), "frame_id": "human_shoulder"},
                "point": {"x": p[0], "y": p[1], "z": 0.0}}))
        for ns, p in zip(times_ns, robot):
            merged.append((ns, 1, "/robot/hand", point, {
                "header": {"stamp": stamp(ns), "frame_id": "robot_shoulder"},
                "point": {"x": p[0], "y": p[1], "z": 0.0}}))
        conds = conditions()
        for n, (ns, kind, c, i, target) in enumerate(events):
            merged.append((ns, 2 + n, "/task/events", event, {
                "header": {"stamp": stamp(ns), "frame_id": "robot_shoulder"},
                "kind": kind, "condition": c, "trial": i,
                "amplitude_m": conds[c][0], "width_m": conds[c][1],
                "target": {"x": target[0], "y": target[1], "z": 0.0}}))
        merged.sort(key=lambda m: (m[0], m[1]))
        for ns, _, topic, schema, message in merged:
            writer.write_message(topic=topic, schema=schema, message=message,
                                 log_time=ORIGIN_NS + ns, publish_time=ORIGIN_NS + ns)
        writer._writer.add_metadata("warpbench_task", {
            "subject": "07",
            "model": "similarity",
            "mapping": json.dumps({"model": "similarity", "scale": 1.3, "theta_rad": 0.05,
                                   "offset_m": [0.02, -0.01]}),
            "operator": "recorded",
            "targets": str(TARGETS),
            "amplitudes_m": ",".join(str(a) for a in AMPLITUDES_M),
            "widths_m": ",".join(str(w) for w in WIDTHS_M),
            "dwell_s": str(DWELL_S),
            "timeout_s": str(TIMEOUT_S),
            "centre_m": f"{CENTRE_M[0]},{CENTRE_M[1]}",
        })
        writer.finish()


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--write":
        write(sys.argv[2])
    else:
        print(json.dumps(measures(), indent=1))
