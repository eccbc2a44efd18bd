"""Rotation helpers (numpy only) shared by the RLBench-like robosuite tasks.

Euler convention used everywhere in this package: **extrinsic x-y-z** ("roll, pitch, yaw" about the
*world* axes, scipy's ``"xyz"``), i.e. ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``.
``mat_to_euler`` returns ``roll, yaw`` in ``(-pi, pi]`` and ``pitch`` in ``[-pi/2, pi/2]``.
Quaternions are MuJoCo's ``(w, x, y, z)`` unless a name says ``xyzw``.
"""
from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def euler_to_mat(euler) -> np.ndarray:
    r, p, y = (float(v) for v in euler)
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def mat_to_euler(mat) -> np.ndarray:
    m = np.asarray(mat, dtype=np.float64).reshape(3, 3)
    sp = -m[2, 0]
    sp = 1.0 if sp > 1.0 else (-1.0 if sp < -1.0 else sp)
    pitch = math.asin(sp)
    if abs(sp) < 1.0 - 1e-9:
        roll = math.atan2(m[2, 1], m[2, 2])
        yaw = math.atan2(m[1, 0], m[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = math.atan2(-m[0, 1], m[1, 1])
    return np.array([roll, pitch, yaw])


def wrap_angle(a):
    """Wrap to ``(-pi, pi]`` (element-wise)."""
    a = np.asarray(a, dtype=np.float64)
    return np.pi - np.mod(np.pi - a, TWO_PI)


def quat_wxyz_to_mat(q) -> np.ndarray:
    w, x, y, z = (float(v) for v in q)
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n if n > 0 else 0.0
    return np.array(
        [
            [1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
            [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
            [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)],
        ]
    )


def euler_to_quat_wxyz(euler) -> np.ndarray:
    r, p, y = (0.5 * float(v) for v in euler)
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    # q = qz(yaw) * qy(pitch) * qx(roll)
    return np.array(
        [
            cy * cp * cr + sy * sp * sr,
            cy * cp * sr - sy * sp * cr,
            cy * sp * cr + sy * cp * sr,
            sy * cp * cr - cy * sp * sr,
        ]
    )


def yaw_quat_wxyz(yaw: float) -> np.ndarray:
    return np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])


def rotation_vector(mat) -> np.ndarray:
    """Axis-angle vector (axis * angle, angle in [0, pi]) of a rotation matrix."""
    m = np.asarray(mat, dtype=np.float64).reshape(3, 3)
    cos = 0.5 * (m[0, 0] + m[1, 1] + m[2, 2] - 1.0)
    cos = min(1.0, max(-1.0, cos))
    angle = math.acos(cos)
    v = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    s = math.sin(angle)
    if angle < 1e-7:
        return 0.5 * v
    if s > 1e-6:
        return v * (angle / (2.0 * s))
    # angle ~ pi: axis from the diagonal
    d = np.sqrt(np.maximum((np.diag(m) + 1.0) / 2.0, 0.0))
    i = int(np.argmax(d))
    axis = np.zeros(3)
    axis[i] = d[i]
    for j in range(3):
        if j != i:
            axis[j] = (m[i, j] + m[j, i]) / (4.0 * d[i])
    return axis / np.linalg.norm(axis) * angle


def rotation_angle_between(mat_a, mat_b) -> float:
    """Geodesic angle (rad) between two rotation matrices."""
    m = np.asarray(mat_a).reshape(3, 3).T @ np.asarray(mat_b).reshape(3, 3)
    cos = 0.5 * (np.trace(m) - 1.0)
    return float(math.acos(min(1.0, max(-1.0, cos))))
