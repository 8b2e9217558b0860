"""
A wrist force/torque sensor in MuJoCo (test-only): a weld-mounted tool body and its F/T site.

The arm is :func:`helpers.effort.mjcf` of a model; a body ``payload`` without joints (welded)
hangs under the tool frame at the sensor mount, carries the tool's inertia and the site ``ft``
of a ``force`` and a ``torque`` sensor. ``mj_inverse`` at set ``qpos``, ``qvel``, ``qacc``
gives the sensor data; the simulator never calls the library.

MuJoCo's force/torque sensors report the interaction wrench between the site's body and its
parent in the site frame, moment about the site: what the parent (the sensor's arm side)
exerts on the child (the tool), gravity included. F/T drivers publish the opposite (what the
tool side exerts on the sensor), so :func:`measure` returns ``−sensordata``.

Without MuJoCo: the load of a point-mass tool independently of the library's RNEA,
:func:`weight_wrench` (the weight turned into the sensor frame by forward kinematics) and
:func:`moving_load` (central differences of the tool's pose along a smooth motion).
"""

from __future__ import annotations

from helpers.effort import _fmt
from helpers.effort import _quat
from helpers.effort import mjcf
from newton_euler_ros import dynamics
from newton_euler_ros.transforms import rpy_matrix
import numpy as np


def scene(model, mount, tool):
    """Return the MuJoCo model and data of the arm with the welded tool and its F/T sensor."""
    import mujoco

    i = tool.inertia
    full = _fmt([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])
    payload = (
        f'<body name="payload" pos="{_fmt(mount.translation)}" '
        f'quat="{_fmt(_quat(mount.rotation))}">'
        f'<inertial pos="{_fmt(tool.com)}" mass="{tool.mass!r}" fullinertia="{full}"/>'
        '<site name="ft"/></body>'
    )
    xml = mjcf(model, 1e-3)
    start = xml.index('<body name="tool"')
    end = xml.index('/>', start)
    xml = xml[:end] + '>' + payload + '</body>' + xml[end + 2:]
    sensors = '<sensor><force site="ft"/><torque site="ft"/></sensor>'
    xml = xml.replace('</mujoco>', sensors + '</mujoco>')
    mm = mujoco.MjModel.from_xml_string(xml)
    return mm, mujoco.MjData(mm)


def measure(mm, d, q, qd, qdd):
    """Return the F/T driver's reading (the tool's wrench on the sensor) from MuJoCo."""
    import mujoco

    d.qpos[:], d.qvel[:], d.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(mm, d)
    return -np.array(d.sensordata)


def applied(mm, d, force, torque):
    """
    Apply ``force``, ``torque`` (world axes) at the tool's centre of mass in ``d``.

    Returns the wrench the compensation must leave after the next :func:`measure`: what the
    environment exerts on the tool, in the sensor frame, moment about the sensor origin
    (read from ``d`` after that ``measure``; call the returned function then).
    """
    body, site = mm.body('payload').id, mm.site('ft').id
    d.xfrc_applied[body] = np.concatenate([force, torque])

    def expected():
        rotation = d.site_xmat[site].reshape(3, 3)
        lever = d.xipos[body] - d.site_xpos[site]
        return np.concatenate(
            [rotation.T @ force, rotation.T @ (torque + np.cross(lever, force))]
        )

    return expected


def sensor_pose(model, q, mount):
    """``(^0R_S, ^0P_S)`` of the sensor ``mount = (xyz, rpy)`` in the tool frame at ``q``."""
    tf = dynamics.forward_kinematics(model, q)[-1]
    xyz, rpy = mount
    return tf[:3, :3] @ rpy_matrix(rpy), tf[:3, 3] + tf[:3, :3] @ np.asarray(xyz, float)


def weight_wrench(model, q, mount, mass, com):
    """Return a point-mass tool's static load on the sensor: its weight and its moment."""
    weight = mass * sensor_pose(model, q, mount)[0].T @ model.gravity
    return np.concatenate([weight, np.cross(com, weight)])


def motion(t):
    """Return a smooth 7-joint motion ``(q, q̇, q̈)`` at ``t`` (exact derivatives)."""
    centre = np.array([0.1, -0.3, 0.2, -1.8, 0.2, 1.6, 0.5])
    w = np.linspace(1.0, 2.2, 7)
    s, c = np.sin(w * t + np.arange(7)), np.cos(w * t + np.arange(7))
    return centre + 0.6 * s, 0.6 * w * c, -0.6 * w * w * s


def moving_load(model, path, t, mount, mass, com, h=1e-3):
    """
    Return a point-mass tool's load at ``t`` of ``path`` (``t -> (q, q̇, q̈)``).

    From 5-point differences of its centre of mass's position: ``f = m (Rᵀ g − Rᵀ p̈_C)``,
    ``t = c × f`` (no spin term for a point mass).
    """
    second = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / (12.0 * h * h)
    poses = [sensor_pose(model, path(t + s)[0], mount) for s in np.arange(-2, 3) * h]
    rotation = poses[2][0]
    centres = np.array([p + r @ com for r, p in poses])
    force = mass * (rotation.T @ model.gravity - rotation.T @ np.tensordot(second, centres, 1))
    return np.concatenate([force, np.cross(com, force)])
