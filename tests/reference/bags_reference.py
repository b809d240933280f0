#!/usr/bin/env python3
"""A ROS 2 bag of robot topics written by an independent encoder (the Python
`mcap` + `mcap-ros2-support` packages), and the robot positions that
`warpbench import` must decode from it, computed with numpy.

Writes tests/data/bags/robot_types.mcap and prints the reference values
hard-coded in tests/it/import.rs (module `bags`).

    python3 tests/reference/bags_reference.py
"""
import math
import os

import numpy as np
from mcap.writer import CompressionType, Writer
from mcap_ros2._dynamic import serialize_dynamic

SEP = "=" * 80 + "\n"
HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
POINT = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
QUAT = "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
VEC3 = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
POSE = "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n"
TRANSFORM = "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n"
TS_BODY = "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"
DEFS = {
    "geometry_msgs/msg/PoseStamped": "std_msgs/Header header\nPose pose\n"
    + SEP + HEADER + SEP + TIME + SEP + POSE + SEP + POINT + SEP + QUAT,
    "geometry_msgs/msg/TransformStamped": TS_BODY
    + SEP + HEADER + SEP + TIME + SEP + TRANSFORM + SEP + VEC3 + SEP + QUAT,
    "tf2_msgs/msg/TFMessage": "geometry_msgs/TransformStamped[] transforms\n"
    + SEP + "MSG: geometry_msgs/TransformStamped\n" + TS_BODY
    + SEP + HEADER + SEP + TIME + SEP + TRANSFORM + SEP + VEC3 + SEP + QUAT,
    "sensor_msgs/msg/JointState": "std_msgs/Header header\nstring[] name\nfloat64[] position\n"
    "float64[] velocity\nfloat64[] effort\n" + SEP + HEADER + SEP + TIME,
    "std_msgs/msg/String": "string data\n",
}
CLOCK_NS = 1_700_000_123_000_000_000
N = 200


def stamp(ns):
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def quat_axis(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    s = math.sin(angle / 2)
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2))  # x, y, z, w


def rot(q):
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def tf(parent, child, ns, t, q):
    return {
        "header": {"stamp": stamp(ns), "frame_id": parent},
        "child_frame_id": child,
        "transform": {
            "translation": {"x": t[0], "y": t[1], "z": t[2]},
            "rotation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]},
        },
    }


def main():
    out = os.path.join(os.path.dirname(__file__), "..", "data", "bags", "robot_types.mcap")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    enc = {name: serialize_dynamic(name, text)[name] for name, text in DEFS.items()}
    expected = {"pose": [], "chain": [], "joints": [], "transform": []}
    with open(out, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD, chunk_size=32 * 1024)
        w.start(profile="ros2", library="python-mcap-fixture")
        sid = {n: w.register_schema(n, "ros2msg", t.encode()) for n, t in DEFS.items()}
        ch = {
            "/hand_pose": w.register_channel("/hand_pose", "cdr", sid["geometry_msgs/msg/PoseStamped"]),
            "/hand_tf": w.register_channel("/hand_tf", "cdr", sid["geometry_msgs/msg/TransformStamped"]),
            "/tf": w.register_channel("/tf", "cdr", sid["tf2_msgs/msg/TFMessage"]),
            "/tf_static": w.register_channel("/tf_static", "cdr", sid["tf2_msgs/msg/TFMessage"]),
            "/joint_states": w.register_channel("/joint_states", "cdr", sid["sensor_msgs/msg/JointState"]),
            "/chatter": w.register_channel("/chatter", "cdr", sid["std_msgs/msg/String"]),
        }

        def put(topic, schema, msg, ns):
            w.add_message(ch[topic], log_time=ns, publish_time=ns, data=enc[schema](msg))

        # Static links: base_link → torso (rotated 30° about z), forearm → hand (90° about x).
        q_torso = quat_axis([0, 0, 1], math.radians(30))
        t_torso = (-0.05, 0.0, 0.8)
        q_hand = quat_axis([1, 0, 0], math.radians(90))
        t_hand = (0.2, 0.0, 0.05)
        put("/tf_static", "tf2_msgs/msg/TFMessage", {"transforms": [
            tf("base_link", "torso", CLOCK_NS, t_torso, q_torso),
            tf("r_forearm", "r_hand", CLOCK_NS, t_hand, q_hand),
        ]}, CLOCK_NS)
        T_torso = np.eye(4); T_torso[:3, :3] = rot(q_torso); T_torso[:3, 3] = t_torso
        T_hand = np.eye(4); T_hand[:3, :3] = rot(q_hand); T_hand[:3, 3] = t_hand
        joint_names = ["torso_lift_joint", "r_shoulder_pan_joint", "head_pan_joint", "r_elbow_flex_joint"]
        for i in range(N):
            ns = CLOCK_NS + 10_000_000 * i + 137 * i
            s = i / N
            # PoseStamped
            p = (0.4 + 0.2 * math.sin(2 * math.pi * s), 0.1 * math.cos(3 * s), 0.9 + 0.01 * s)
            put("/hand_pose", "geometry_msgs/msg/PoseStamped", {
                "header": {"stamp": stamp(ns), "frame_id": "base_link"},
                "pose": {"position": {"x": p[0], "y": p[1], "z": p[2]},
                         "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            }, ns)
            origin = np.array([0.1, -0.2, 0.9])
            d = np.array(p) - origin
            expected["pose"].append((ns, [-d[1], d[0], d[2]]))  # rep103
            # TransformStamped, every 4th
            if i % 4 == 0:
                t = (0.3 * s, -0.2 + 0.1 * s, 0.5)
                put("/hand_tf", "geometry_msgs/msg/TransformStamped",
                    tf("base_link", "hand", ns, t, (0.0, 0.0, 0.0, 1.0)), ns)
                expected["transform"].append((ns, [-t[1], t[0], t[2]]))
            # /tf: torso → r_shoulder and r_shoulder → r_forearm move; odom → base_link
            # moves too but is not on the chain. Every 5th message changes only odom.
            if i % 5 == 4:
                put("/tf", "tf2_msgs/msg/TFMessage", {"transforms": [
                    tf("odom", "base_link", ns, (s, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
                ]}, ns)
            else:
                q_sh = quat_axis([0, 0, 1], 0.8 * math.sin(2 * math.pi * s))
                t_sh = (0.0, -0.188, 0.15)
                q_fa = quat_axis([0, 1, 0], 0.3 * s)
                t_fa = (0.4, 0.0, 0.0)
                put("/tf", "tf2_msgs/msg/TFMessage", {"transforms": [
                    tf("odom", "base_link", ns, (s, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
                    tf("torso", "r_shoulder", ns, t_sh, q_sh),
                    tf("r_shoulder", "r_forearm", ns, t_fa, q_fa),
                ]}, ns)
                T_sh = np.eye(4); T_sh[:3, :3] = rot(q_sh); T_sh[:3, 3] = t_sh
                T_fa = np.eye(4); T_fa[:3, :3] = rot(q_fa); T_fa[:3, 3] = t_fa
                pos = (T_torso @ T_sh @ T_fa @ T_hand @ np.array([0, 0, 0, 1.0]))[:3]
                expected["chain"].append((ns, list(pos)))
            # JointState: extra joints, the order rotating from message to message.
            q1 = 0.3 + 0.5 * math.sin(2 * math.pi * s)
            q2 = 1.2 + 0.3 * math.cos(2 * math.pi * s)
            values = {"torso_lift_joint": 0.1, "r_shoulder_pan_joint": q1, "head_pan_joint": -0.4,
                      "r_elbow_flex_joint": q2}
            order = joint_names[i % 4:] + joint_names[:i % 4]
            put("/joint_states", "sensor_msgs/msg/JointState", {
                "header": {"stamp": stamp(ns), "frame_id": ""},
                "name": order, "position": [values[n] for n in order], "velocity": [], "effort": [],
            }, ns)
            hx = 0.5 * math.cos(q1) + 0.321 * math.cos(q1 + q2)
            hy = 0.5 * math.sin(q1) + 0.321 * math.sin(q1 + q2)
            expected["joints"].append((ns, [hx, hy, 0.0]))
            if i % 50 == 0:
                put("/chatter", "std_msgs/msg/String", {"data": "hello"}, ns)
        w.finish()

    for name, samples in expected.items():
        stamps = np.array([s for s, _ in samples])
        pts = np.array([p for _, p in samples])
        print(f"// {name}")
        print(f"count: {len(pts)}, first_ns: {stamps[0]}, last_ns: {stamps[-1]},")
        print(f"sum_m: [{pts[:, 0].sum()!r}, {pts[:, 1].sum()!r}, {pts[:, 2].sum()!r}],")
        mid = len(pts) // 2
        print(f"point {mid}: stamp {stamps[mid]} [{pts[mid, 0]!r}, {pts[mid, 1]!r}, {pts[mid, 2]!r}]")
        print()


if __name__ == "__main__":
    main()
