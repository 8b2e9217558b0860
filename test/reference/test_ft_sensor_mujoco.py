"""
Wrist force/torque sensor against MuJoCo (test-only dependency): a weld-mounted tool body.

The scene is test/helpers/ft_reference.py's (the arm's MJCF with a welded tool body and the
F/T site); ``measured = −sensordata``: a tool at rest under gravity ``−z`` reads ``+m g``
upward in MuJoCo, and ``m g`` downward (its weight) here.
"""

from helpers import load
from helpers.effort import mujoco_ready
from helpers.ft_reference import applied
from helpers.ft_reference import measure
from helpers.ft_reference import scene
from helpers.reference import random_states
from newton_euler_ros import ft_sensor as ft
import numpy as np
import pytest

mujoco = pytest.importorskip('mujoco')

MOUNT = ft.SensorMount.from_xyz_rpy([0.012, -0.018, 0.04], [0.4, -0.3, 0.9])
TOOL = ft.Tool(1.3, [0.015, -0.02, 0.075], [0.011, 0.014, 0.009, 0.001, -0.0005, 0.0008])
#: relative to the largest component of the wrench compared (observed ~1e-15)
RELATIVE = 1e-9


def _scene(model):
    return scene(model, MOUNT, TOOL)


_measure = measure


def _close(ours, reference):
    scale = max(float(np.max(np.abs(reference))), 1.0)
    assert np.max(np.abs(ours - reference)) <= RELATIVE * scale, (ours, reference)


@pytest.mark.parametrize('name', ['panda', 'puma560'])
def test_tool_load_matches_mujoco_in_motion(name):
    model = mujoco_ready(load(name))
    mm, d = _scene(model)
    q, qd, qdd = random_states(model, f'ft-{name}', 12)
    measured = np.array([_measure(mm, d, *state) for state in zip(q, qd, qdd)])
    for k in range(len(q)):
        _close(ft.tool_load(model, MOUNT, TOOL, q[k], qd[k], qdd[k]), measured[k])
        zero = np.zeros(model.dof)
        _close(ft.tool_load(model, MOUNT, TOOL, q[k]), _measure(mm, d, q[k], zero, zero))
    _close(ft.tool_load(model, MOUNT, TOOL, q, qd, qdd), measured)


def test_static_sign_is_the_weight():
    model = mujoco_ready(load('panda'))
    mm, d = _scene(model)
    zero = np.zeros(model.dof)
    q = np.array([0.1, -0.3, 0.2, -1.8, 0.2, 1.6, 0.5])
    d.qpos[:] = q
    mujoco.mj_inverse(mm, d)
    site = mm.site('ft').id
    support = d.site_xmat[site].reshape(3, 3) @ d.sensordata[:3]
    np.testing.assert_allclose(support, [0.0, 0.0, TOOL.mass * 9.81], atol=1e-9)
    weight = ft.tool_load(model, MOUNT, TOOL, q, zero, zero)[:3]
    np.testing.assert_allclose(d.site_xmat[site].reshape(3, 3) @ weight, -support, atol=1e-9)


def test_applied_wrench_is_recovered_by_compensation():
    """A wrench applied to the tool body in MuJoCo is what compensation leaves, in motion."""
    model = mujoco_ready(load('panda'))
    mm, d = _scene(model)
    force, torque = np.array([6.0, -3.5, 9.0]), np.array([0.4, -0.7, 0.25])  # world axes
    q, qd, qdd = random_states(model, 'ft-contact', 5)
    for state in zip(q, qd, qdd):
        expected = applied(mm, d, force, torque)  # at the tool's centre of mass
        measured = _measure(mm, d, *state)
        load_ = ft.tool_load(model, MOUNT, TOOL, *state)
        compensated = ft.compensate(measured, np.zeros(6), load_)
        _close(compensated, expected())
