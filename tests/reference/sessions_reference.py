#!/usr/bin/env python3
"""Sessions written by other ROS 2 tools, and a straightforward alignment.

1. Writes small sessions with the Python MCAP writers (mcap + mcap-ros2-support)
   into tests/data/python_sessions/, in the shapes other tools produce:
   zstd chunks with an extra topic, lz4 chunks, no chunks and no summary,
   PoseStamped instead of PointStamped.
2. Pre-processes each exactly as docs/design.md §2 says, the plain way (numpy:
   np.interp resampling, every offset fitted with scikit-image's
   SimilarityTransform and costed with a mean of distances), and prints
   offset, cost and pair count: tests/it/sessions.rs hard-codes them.
3. With `--decode FILE`, decodes a session with the Python ROS 2 reader and
   prints a JSON summary (used by the interop test on warpbench's own files).

Run:  pip install numpy scikit-image mcap mcap-ros2-support
      python3 tests/reference/sessions_reference.py
"""
import json
import os
import sys

RATE_HZ = 120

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

POSE_STAMPED = """std_msgs/Header header
Pose pose
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Pose
Point position
Quaternion orientation
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
"""

STRING = "string data\n"

META = {"subject": "py1", "motion": "3", "viewing": "1", "human_arm_m": "0.64", "robot_arm_m": "0.821"}


def decode(path):
    from mcap_ros2.reader import read_ros2_messages
    from mcap.reader import make_reader

    topics = {}
    for m in read_ros2_messages(path):
        t = topics.setdefault(m.channel.topic, {"count": 0, "first": None, "last": None, "schema": m.schema.name})
        msg = m.ros_msg
        if hasattr(msg, "point"):
            p = (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.point.x, msg.point.y, msg.header.frame_id)
        elif hasattr(msg, "position") and hasattr(msg, "name"):
            p = (msg.header.stamp.sec, msg.header.stamp.nanosec, list(msg.name), list(msg.position))
        else:
            p = None
        t["count"] += 1
        t["first"] = t["first"] or p
        t["last"] = p
    with open(path, "rb") as f:
        reader = make_reader(f)
        metadata = {rec.name: dict(rec.metadata) for rec in reader.iter_metadata()}
        profile = reader.get_header().profile
    print(json.dumps({"profile": profile, "topics": topics, "metadata": metadata}, sort_keys=True))


def simulate(rng, duration_s, lead_s, lag_s, robot_hz):
    """A robot hand loop and a subject mimicking it (its own similarity)."""
    import numpy as np

    def hand(t):
        u = 2 * np.pi * t / 4.7
        return np.column_stack([0.15 + 0.18 * np.cos(u) + 0.05 * np.cos(3 * u), 0.5 + 0.12 * np.sin(u)])

    # Robot: irregular stamps around robot_hz from an arbitrary ROS clock.
    dt = 1.0 / robot_hz
    steps = dt * (1 + rng.uniform(-0.3, 0.3, int(duration_s * robot_hz * 1.2)))
    t_robot = np.concatenate([[0.0], np.cumsum(steps)])
    t_robot = t_robot[t_robot <= duration_s]
    robot = hand(t_robot)
    # Human: 120 Hz from lead_s before the robot, to 2 s after; a few gaps.
    n = int((lead_s + duration_s + 2.0) * RATE_HZ)
    t_h = np.arange(n) / RATE_HZ - lead_s
    seen = hand(np.clip(t_h - lag_s, 0, duration_s))
    c, th = 0.78, 0.12
    rot = np.array([[np.cos(-th), np.sin(-th)], [-np.sin(-th), np.cos(-th)]])
    human = ((seen - [0.02, -0.03]) @ rot) * c + rng.normal(0, 0.0015, seen.shape)
    human += np.column_stack([0.01 * np.sin(t_h / 7), 0.008 * np.cos(t_h / 5)])  # drift
    keep = np.ones(n, bool)
    for start in rng.integers(0, n - 40, 4):
        keep[start:start + rng.integers(1, 25)] = False
    return t_robot, robot, t_h[keep] + lead_s, human[keep]


def stamp(clock_ns, t_s):
    ns = clock_ns + int(round(t_s * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}, ns


def write_sessions(out_dir):
    import numpy as np
    from mcap.writer import CompressionType, IndexType, Writer
    from mcap_ros2._dynamic import serialize_dynamic

    rng = np.random.default_rng(1234)
    variants = [
        # name, compression, chunked, summary, message type, extra topic
        ("py_zstd", CompressionType.ZSTD, True, True, "point", True),
        ("py_lz4", CompressionType.LZ4, True, True, "point", False),
        ("py_plain_nosummary", CompressionType.NONE, False, False, "point", False),
        ("py_pose", CompressionType.NONE, True, True, "pose", True),
    ]
    for k, (name, compression, chunked, summary, kind, extra) in enumerate(variants):
        t_r, robot, t_h, human = simulate(rng, 30.0 + 2 * k, 1.5 + 0.4 * k, 0.25 + 0.05 * k, 250.0)
        path = os.path.join(out_dir, name + ".mcap")
        with open(path, "wb") as f:
            w = Writer(
                f,
                compression=compression,
                use_chunking=chunked,
                index_types=IndexType.ALL if summary else IndexType.NONE,
                use_statistics=summary,
                use_summary_offsets=summary,
                repeat_channels=summary,
                repeat_schemas=summary,
            )
            w.start(profile="ros2", library="python-mcap-fixture")
            if kind == "point":
                schema_name, text = "geometry_msgs/msg/PointStamped", POINT_STAMPED
            else:
                schema_name, text = "geometry_msgs/msg/PoseStamped", POSE_STAMPED
            encode = serialize_dynamic(schema_name, text)[schema_name]
            sid = w.register_schema(schema_name, "ros2msg", text.encode())
            ch = {t: w.register_channel(t, "cdr", sid) for t in ["/human/hand", "/robot/hand"]}
            if extra:
                sx = w.register_schema("std_msgs/msg/String", "ros2msg", STRING.encode())
                cx = w.register_channel("/extra/chatter", "cdr", sx)
                enc_s = serialize_dynamic("std_msgs/msg/String", STRING)["std_msgs/msg/String"]
            clocks = {"/human/hand": 7_000_000_000_000 + 1000 * k, "/robot/hand": 1_690_000_000_000_000_000 + 77 * k}
            frames = {"/human/hand": "human_shoulder", "/robot/hand": "robot_shoulder"}
            for topic, times, pts in [("/human/hand", t_h, human), ("/robot/hand", t_r, robot)]:
                for i, (t, p) in enumerate(zip(times, pts)):
                    st, ns = stamp(clocks[topic], float(t))
                    header = {"stamp": st, "frame_id": frames[topic]}
                    if kind == "point":
                        msg = {"header": header, "point": {"x": float(p[0]), "y": float(p[1]), "z": 0.9}}
                    else:
                        msg = {"header": header, "pose": {"position": {"x": float(p[0]), "y": float(p[1]), "z": 0.9},
                                                          "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}
                    w.add_message(ch[topic], log_time=ns, publish_time=ns, data=encode(msg), sequence=i)
                    if extra and topic == "/robot/hand" and i % 100 == 0:
                        w.add_message(cx, log_time=ns, publish_time=ns, data=enc_s({"data": f"tick {i}"}))
            w.add_metadata("warpbench", META)
            w.add_metadata("other_tool", {"note": "ignored"})
            w.finish()


def read_points(path):
    from mcap_ros2.reader import read_ros2_messages

    streams = {"/human/hand": [], "/robot/hand": []}
    for m in read_ros2_messages(path, topics=list(streams)):
        msg = m.ros_msg
        p = msg.point if hasattr(msg, "point") else msg.pose.position
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        streams[m.channel.topic].append((ns, p.x, p.y))
    return streams


def align_plain(path, trim_start_s=20.0, trim_end_s=2.0, min_overlap=0.9):
    import numpy as np
    from skimage.transform import SimilarityTransform

    s = read_points(path)
    h = np.array(s["/human/hand"], dtype=object)
    r = np.array(s["/robot/hand"], dtype=object)
    # 1. human onto the grid: round((t - t0) * 120), half up, in integers.
    h_ns = np.array([int(v) for v in h[:, 0]], dtype=np.int64)
    g = (((h_ns - h_ns[0]) * 120 + 500_000_000) // 1_000_000_000).astype(int)
    G = g[-1] + 1
    human = np.zeros((G, 2))
    valid = np.zeros(G, bool)
    human[g] = np.array(h[:, 1:], dtype=float)
    valid[g] = True
    # 2. robot resampled at t0 + k/120 by linear interpolation.
    r_ns = np.array([int(v) for v in r[:, 0]], dtype=np.int64)
    M = int((r_ns[-1] - r_ns[0]) * 120 // 1_000_000_000) + 1
    t_r = (r_ns - r_ns[0]) * 1e-9
    tk = np.arange(M) / 120.0
    rp = np.array(r[:, 1:], dtype=float)
    robot = np.column_stack([np.interp(tk, t_r, rp[:, 0]), np.interp(tk, t_r, rp[:, 1])])
    # 3. every offset j with overlap >= 90 % of M.
    best = None
    for j in range(-(M - 1), G):
        k0, k1 = max(0, -j), min(M, G - j)
        if max(0, k1 - k0) < min_overlap * M:
            continue
        k = np.arange(k0, k1)
        k = k[valid[k + j]]
        if len(k) < 3:
            continue
        src, dst = human[k + j], robot[k]
        tf = SimilarityTransform()
        if not tf.estimate(src, dst):
            continue
        cost = float(np.mean(np.linalg.norm(tf(src) - dst, axis=1)))
        if best is None or cost < best[0]:
            best = (cost, j)
    cost, j = best
    # 4. trim.
    k = np.arange(int(round(trim_start_s * 120)), (M - 1) - int(round(trim_end_s * 120)) + 1)
    k = k[(k + j >= 0) & (k + j < G)]
    k = k[valid[k + j]]
    return {"offset_samples": j, "alignment_cost_m": cost, "pairs": int(len(k)), "robot_samples": M, "human_grid": int(G)}


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--decode":
        decode(sys.argv[2])
        return
    here = os.path.dirname(os.path.abspath(__file__))
    out_dir = os.path.join(here, "..", "data", "python_sessions")
    os.makedirs(out_dir, exist_ok=True)
    write_sessions(out_dir)
    result = {}
    for name in sorted(os.listdir(out_dir)):
        if name.endswith(".mcap"):
            result[name] = align_plain(os.path.join(out_dir, name))
    print(json.dumps(result, indent=1, sort_keys=True))


if __name__ == "__main__":
    main()
