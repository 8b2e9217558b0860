"""
Joint torques of a robot on a moving base, from Pinocchio with a free-flyer root (test-only).

The URDF's root link gets a ``JointModelFreeFlyer``; the library's root frame ``root`` is a
link rigidly attached to it (fixed joints only between them). The base motion is given in the
library's convention: root-frame components, ``ω₀``, ``ω̇₀`` and the root origin's classical
acceleration ``a₀`` (gravity excluded; see ``newton_euler_ros.base_motion.BaseMotion``).

Pinocchio's free-flyer velocity ``v`` and acceleration ``a`` are spatial motion vectors in the
free-flyer's local frame. A spatial acceleration is not the classical one: its linear part is
``a_classical − ω × v`` of the frame's origin. Here the root origin's linear velocity is zero
(it does not enter the joint torques: Craig's recursion uses accelerations only), so at the
root the spatial and classical accelerations coincide, and both vectors move to the
free-flyer frame with the same rigid transformation ``X = ffMroot.act``.
"""

from __future__ import annotations

import math

import numpy as np


def _root_in_free_flyer(pm, root: str):
    """Placement of frame ``root`` in the free-flyer joint's frame (fixed joints only)."""
    import pinocchio as pin

    if not pm.existFrame(root):
        raise ValueError(f'root: no link {root!r} in the URDF')
    frame = pm.frames[pm.getFrameId(root)]
    if frame.parentJoint != 1:
        raise ValueError(f'root: {root!r} is not rigidly attached to the URDF root link')
    data = pm.createData()
    q = pin.neutral(pm)
    pin.framesForwardKinematics(pm, data, q)
    return data.oMi[1].actInv(data.oMf[pm.getFrameId(root)])


def _configuration(pm, q) -> np.ndarray:
    """Pinocchio's configuration of joint angles ``q`` (a continuous joint: ``cos, sin``)."""
    parts = []
    for joint, angle in zip(pm.joints[2:], q):
        parts.append([math.cos(angle), math.sin(angle)] if joint.nq == 2 else [angle])
    return np.concatenate(parts) if parts else np.zeros(0)


def pinocchio_joint_torques_with_base(
    model_urdf, root, q, qd, qdd, base_motion, gravity, *, root_orientation=None
):
    """
    Joint part of Pinocchio's RNEA for the joint state and the base motion.

    ``model_urdf``: a URDF file path. ``q, qd, qdd``: the URDF's movable joints in
    Pinocchio's order (the chain order for a serial arm), angles even for continuous joints;
    shape ``(n,)``, or ``(N, n)`` for a batch. ``base_motion``: any triple
    ``(angular_velocity, angular_acceleration, linear_acceleration)``, root-frame components,
    each ``(3,)`` or, for a batch, ``(N, 3)`` (one row per sample).
    ``gravity``: world-frame components [m/s²]. ``root_orientation`` (3x3, root → world,
    default identity): how the root frame is turned in the world; with the identity,
    ``gravity`` is in root components. Returns the joint torques, ``(n,)`` or ``(N, n)``
    (the free-flyer's six generalized forces dropped: they hold the base on its path).
    """
    import pinocchio as pin

    pm = pin.buildModelFromUrdf(str(model_urdf), pin.JointModelFreeFlyer())
    pm.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    dof = pm.nv - 6
    batch = np.ndim(q) == 2
    q, qd, qdd = (np.asarray(x, dtype=float).reshape(-1, dof) for x in (q, qd, qdd))
    motions = [np.broadcast_to(np.asarray(v, dtype=float), (len(q), 3)) for v in base_motion]
    rotation = np.eye(3) if root_orientation is None else np.asarray(root_orientation, float)
    ff_root = _root_in_free_flyer(pm, root)
    world_ff = pin.SE3(rotation, np.zeros(3)) * ff_root.inverse()
    data = pm.createData()
    tau = np.empty((len(q), dof))
    for k, (omega, omega_dot, accel) in enumerate(zip(*motions)):
        v_ff = ff_root.act(pin.Motion(np.zeros(3), omega))
        a_ff = ff_root.act(pin.Motion(accel, omega_dot))  # root origin at rest: spatial=classical
        tau[k] = pin.rnea(
            pm,
            data,
            np.concatenate([pin.SE3ToXYZQUAT(world_ff), _configuration(pm, q[k])]),
            np.concatenate([v_ff.vector, qd[k]]),
            np.concatenate([a_ff.vector, qdd[k]]),
        )[6:]
    return tau if batch else tau[0]
