#!/usr/bin/env python3
"""Independent reference values for the URDF chains (tests/it/urdf.rs,
docs/robots.md): forward kinematics and the tip's position Jacobian by
Pinocchio (PyPI `pin`, its own URDF reader, urdfdom), and the link frames by
Rerun's own URDF loader (`rerun.urdf.UrdfTree`, rerun-sdk 0.36.3), for the
robots in ../shared/robots/:
  * the PR2's right arm, torso_lift_link -> r_wrist_roll_link (7 moving
    joints, two of them continuous);
  * the SO-101, base_link -> gripper_frame_link (5 moving joints, the last
    joint fixed).

Configurations: the Kronecker sequence warpbench samples its workspace with,
q_i(k) = lower_i + (upper_i - lower_i) * frac((k + 1) * sqrt(p_i)), p_i the
i-th prime (continuous joints over [-pi, pi]); the same IEEE operations give
the same q on both sides.

Run:  pip install pin==4.1.0 numpy rerun-sdk==0.36.3
      python3 tests/reference/urdf_reference.py > tests/reference/urdf_reference.json
The JSON it prints is read by tests/it/urdf.rs (include_str!).
"""
import json
import math
import os
import sys
import tempfile
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import rerun.urdf as rrurdf

HERE = os.path.dirname(os.path.abspath(__file__))
ROBOTS = os.path.join(HERE, "..", "..", "..", "shared", "robots")
PRIMES = [2.0, 3.0, 5.0, 7.0, 11.0, 13.0, 17.0, 19.0, 23.0, 29.0, 31.0, 37.0, 41.0, 43.0, 47.0, 53.0]
CONFIGURATIONS = 1000
FRAMES_CHECKED = 50

CHAINS = {
    "pr2": ("pr2/pr2.urdf", "torso_lift_link", "r_wrist_roll_link"),
    "so101": ("so101/so101_new_calib.urdf", "base_link", "gripper_frame_link"),
}


def kronecker(k, i):
    alpha = math.sqrt(PRIMES[i % len(PRIMES)]) + (i // len(PRIMES)) * 0.5
    x = (k + 1.0) * alpha
    return x - math.floor(x)


def urdfdom_copy(path):
    """The description with each <geometry> cut to its first shape (as
    urdfdom reads it; Rerun's loader refuses the PR2's <material> inside a
    <geometry>), in a temporary file beside the original (meshes resolve)."""
    tree = ET.parse(path)
    for geometry in tree.iter("geometry"):
        shapes = [c for c in geometry if c.tag in ("box", "cylinder", "sphere", "mesh", "capsule")]
        for child in list(geometry):
            geometry.remove(child)
        if shapes:
            geometry.append(shapes[0])
    handle, copy = tempfile.mkstemp(suffix=".urdf", dir=tempfile.gettempdir())
    os.close(handle)
    tree.write(copy)
    return copy


def chain_joints(root, base, tip):
    """The joint elements from base to tip."""
    parent_of = {j.find("child").get("link"): j for j in root.findall("joint")}
    path = []
    link = tip
    while link != base:
        joint = parent_of[link]
        path.append(joint)
        link = joint.find("parent").get("link")
    return list(reversed(path))


def matrix_of_quaternion(q):
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def reference(name, relative, base, tip):
    path = os.path.join(ROBOTS, relative)
    copy = urdfdom_copy(path)
    root = ET.parse(copy).getroot()
    joints = chain_joints(root, base, tip)
    moving = [j for j in joints if j.get("type") != "fixed"]
    ranges = []
    for j in moving:
        if j.get("type") == "continuous":
            ranges.append((-math.pi, math.pi))
        else:
            limit = j.find("limit")
            ranges.append((float(limit.get("lower")), float(limit.get("upper"))))

    model = pin.buildModelFromUrdf(copy)
    data = model.createData()
    base_frame = model.getFrameId(base)
    tip_frame = model.getFrameId(tip)
    tree = rrurdf.UrdfTree.from_file_path(copy)

    positions, jacobians, frames = [], [], []
    for k in range(CONFIGURATIONS):
        values = [lo + (hi - lo) * kronecker(k, i) for i, (lo, hi) in enumerate(ranges)]
        q = pin.neutral(model)
        for j, value in zip(moving, values):
            joint = model.joints[model.getJointId(j.get("name"))]
            if joint.nq == 2:  # continuous: (cos, sin)
                q[joint.idx_q] = math.cos(value)
                q[joint.idx_q + 1] = math.sin(value)
            else:
                q[joint.idx_q] = value
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        world_base = data.oMf[base_frame]
        base_tip = world_base.inverse() * data.oMf[tip_frame]
        positions.append([float(c) for c in base_tip.translation])
        jacobian = pin.computeFrameJacobian(model, data, q, tip_frame, pin.LOCAL_WORLD_ALIGNED)
        linear = world_base.rotation.T @ jacobian[:3, :]
        columns = [model.joints[model.getJointId(j.get("name"))].idx_v for j in moving]
        jacobians.append([[float(linear[r, c]) for c in columns] for r in range(3)])
        if k < FRAMES_CHECKED:
            # Rerun's joint transforms composed from the base (float32 in Rerun).
            rotation, origin = np.eye(3), np.zeros(3)
            links = []
            by_name = dict(zip([j.get("name") for j in moving], values))
            for j in joints:
                transform = tree.get_joint_by_name(j.get("name")).compute_transform(
                    by_name.get(j.get("name"), 0.0), clamp=False
                )
                t = np.array(transform.translation.as_arrow()[0].values, dtype=float) if hasattr(
                    transform.translation, "as_arrow") else np.array(transform.translation.pa_array.to_pylist()[0])
                quat = np.array(transform.quaternion.pa_array.to_pylist()[0], dtype=float)
                origin = origin + rotation @ t
                rotation = rotation @ matrix_of_quaternion(quat)
                links.append([j.find("child").get("link"), [float(c) for c in origin],
                              [float(c) for c in rotation.reshape(-1)]])
            frames.append(links)
    os.remove(copy)
    return {
        "urdf": relative,
        "base_link": base,
        "tip_link": tip,
        "dofs": [j.get("name") for j in moving],
        "positions_m": positions,
        "jacobians": jacobians,
        "rerun_link_frames": frames,
    }


def rounded(value):
    """Floats to 13 decimals (1e-13 m): far below the tests' tolerances."""
    if isinstance(value, float):
        return round(value, 13)
    if isinstance(value, list):
        return [rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: rounded(v) for k, v in value.items()}
    return value


def main():
    out = {"pinocchio": pin.__version__, "configurations": CONFIGURATIONS}
    for name, (relative, base, tip) in CHAINS.items():
        out[name] = rounded(reference(name, relative, base, tip))
    json.dump(out, sys.stdout, separators=(",", ":"))
    print()


if __name__ == "__main__":
    main()
