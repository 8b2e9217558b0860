"""
Rotations and link-frame placements (doc/equations.md §1).

Every joint of a :class:`~newton_euler_ros.model.RobotModel` is stored as a *fixed placement*
``(R, p)`` of its joint frame {i} in the previous frame {i-1} at ``q = 0``, followed by the joint
motion: a rotation about (revolute) or translation along (prismatic) the local ``Ẑ`` axis of {i}.
Craig's modified DH, standard DH and URDF joints all reduce to this form.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    'rot_x',
    'rot_y',
    'rot_z',
    'rpy_matrix',
    'matrix_rpy',
    'homogeneous',
    'modified_dh_placement',
    'standard_dh_parts',
    'align_z',
]


def rot_x(a: float) -> np.ndarray:
    """Rotation about x by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Rotation about y by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Rotation about z by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_matrix(rpy) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes x, y, z): ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = (float(v) for v in rpy)
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def matrix_rpy(rotation) -> list[float]:
    """Inverse of :func:`rpy_matrix` (pitch in [-pi/2, pi/2])."""
    m = np.asarray(rotation, dtype=float)
    pitch = math.atan2(-m[2, 0], math.hypot(m[0, 0], m[1, 0]))
    if abs(math.cos(pitch)) < 1e-12:  # gimbal lock: put everything in yaw
        return [0.0, pitch, math.atan2(-m[0, 1], m[1, 1])]
    return [math.atan2(m[2, 1], m[2, 2]), pitch, math.atan2(m[1, 0], m[0, 0])]


def homogeneous(rotation, translation) -> np.ndarray:
    """4x4 homogeneous transform from a rotation and a translation."""
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def modified_dh_placement(
    a: float, alpha: float, d: float, theta: float
) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the fixed part of Craig's ``^{i-1}T_i = RotX(alpha) TransX(a) RotZ(theta) TransZ(d)``.

    Returns ``(R, p)`` with ``R = RotX(alpha) RotZ(theta)`` and
    ``p = [a, -sin(alpha) d, cos(alpha) d]`` (doc/equations.md §1.2); the joint variable is then a
    rotation about / translation along the local ``Ẑ`` of {i} (``RotZ`` and ``TransZ``
    commute, so ``d`` and ``theta`` may be placed before the motion).
    """
    ca, sa = math.cos(alpha), math.sin(alpha)
    return rot_x(alpha) @ rot_z(theta), np.array([a, -sa * d, ca * d])


def standard_dh_parts(
    a: float, alpha: float, d: float, theta: float
) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the fixed part ``RotZ(theta) TransZ(d) TransX(a) RotX(alpha)`` of a standard DH link.

    In standard DH the joint moves about ``z_{i-1}`` *before* this part; the model therefore
    places joint frame {i} at DH frame {i-1} (rotated by the joint) and carries this part
    as the transform from joint frame {i} to DH link frame {i}.
    """
    r = rot_z(theta) @ rot_x(alpha)
    p = np.array([a * math.cos(theta), a * math.sin(theta), d])
    return r, p


def align_z(axis) -> np.ndarray:
    """
    Return a rotation ``R`` with ``R @ [0, 0, 1] == axis`` (unit), the identity for ``+z``.

    Used to turn a URDF joint about an arbitrary ``<axis>`` into a motion about ``Ẑ``.
    """
    a = np.asarray(axis, dtype=float).reshape(3)
    a = a / np.linalg.norm(a)
    z = np.array([0.0, 0.0, 1.0])
    c = float(a @ z)
    if c > 1.0 - 1e-15:
        return np.eye(3)
    if c < -1.0 + 1e-15:
        return rot_x(math.pi)
    v = np.cross(z, a)
    s = np.linalg.norm(v)
    k = v / s
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    angle = math.atan2(s, c)
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * (kx @ kx)
