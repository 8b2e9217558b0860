"""
Armature and the regressor against the reference libraries.

* Pinocchio: ``model.armature`` in ``rnea`` and ``crba``; ``computeJointTorqueRegressor``
  equals the link columns of our regressor for a Pinocchio chain whose joint frames are the
  frames {i} (test/helpers/reference.py), payload included; the single call (the compiled
  entry) equals the plain path to the last bit.
* MuJoCo: the chain compiled from ``RobotModel.to_urdf()`` (no meshes, damping and
  frictionloss zeroed, constraints off) with ``dof_armature`` set: ``mj_inverse``'s
  ``qfrc_inverse`` and ``mj_fullM`` against ``inverse_dynamics`` and ``mass_matrix``.
  MuJoCo refuses bodies that break the triangle inequality or have a zero principal moment
  (Puma 560, Stanford, the planar arm's point masses), so its models get an isotropic inertia
  (1e-3 kg·m² beyond the worst violation) and at least 0.1 kg per link — the same model on
  both sides.
"""

from helpers import load
from helpers import SHIPPED
from helpers.reference import pinocchio_model
from helpers.reference import random_states
from helpers.strategies import robot_and_state
from helpers.strategies import SETTINGS
from hypothesis import given
from newton_euler_ros import _backend
from newton_euler_ros import dynamics as dyn
from newton_euler_ros import identification as ident
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest

TOL = 1e-9
PAYLOAD = {
    'mass': 1.2,
    'com': [0.01, 0.03, -0.02],
    'inertia': [0.01, 0.02, 0.015, 0.001, 0.0, 0.002],
}
MUJOCO_COMPILER = (
    '<mujoco><compiler discardvisual="true" inertiafromgeom="false" '
    'balanceinertia="false" fusestatic="false"/></mujoco>'
)


def _frictionless(model, armature):
    n = model.dof
    zero = np.zeros(n)
    return model.with_friction(viscous=zero, coulomb=zero, static=zero).with_armature(armature)


def _scale(x):
    return max(1.0, float(np.max(np.abs(x))))


def _regressor_both_paths(model, q, qd, qdd):
    """
    Return the full regressor of one state from the single-call path and the plain path.

    The single call is the compiled entry (``_kernels.regressor_entry``) when numba is there;
    the plain path (``_backend.compiled()`` None: Python floats) runs the same kernel source
    on the same cos/sin, so the two are equal to the last bit.
    """
    ours = ident.regressor(model, q, qd, qdd)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_backend, 'compiled', lambda: None)
        plain = ident.regressor(model, q, qd, qdd)
    np.testing.assert_array_equal(ours, plain)
    return ours


# ---------------------------------------------------------------------------- Pinocchio
@pytest.mark.parametrize('name', SHIPPED)
def test_armature_matches_pinocchio(name):
    pin = pytest.importorskip('pinocchio')
    model = load(name).with_payload(**PAYLOAD)
    model = _frictionless(model, np.linspace(0.6, 0.05, model.dof))
    pm, pd, _ = pinocchio_model(model)
    pm.armature = np.array(model.armature)
    for q, qd, qdd in zip(*random_states(model, f'armature {name}', 8)):
        tau = pin.rnea(pm, pd, q, qd, qdd)
        assert np.max(np.abs(dyn.inverse_dynamics(model, q, qd, qdd) - tau)) <= TOL * _scale(tau)
        m = pin.crba(pm, pd, q)
        m = np.triu(m) + np.triu(m, 1).T
        assert np.max(np.abs(dyn.mass_matrix(model, q) - m)) <= TOL * _scale(m)
        qdd_pin = pin.aba(pm, pd, q, qd, tau)
        assert np.max(np.abs(dyn.forward_dynamics(model, q, qd, tau) - qdd_pin)) <= 1e-8 * _scale(
            qdd_pin
        )


@pytest.mark.parametrize('name', SHIPPED)
def test_link_columns_equal_pinocchio_regressor(name):
    pin = pytest.importorskip('pinocchio')
    model = load(name).with_payload(**PAYLOAD)
    pm, pd, _ = pinocchio_model(model)
    n = model.dof
    for q, qd, qdd in zip(*random_states(model, f'pin regressor {name}', 8)):
        ref = pin.computeJointTorqueRegressor(pm, pd, q, qd, qdd)
        ours = _regressor_both_paths(model, q, qd, qdd)[:, : 10 * n]
        assert np.max(np.abs(ours - ref)) <= TOL * _scale(ref)
    # and the parameter vector is Pinocchio's, payload merged into the last link
    pi = ident.parameter_vector(model)[: 10 * n]
    ref_pi = np.concatenate([pm.inertias[i].toDynamicParameters() for i in range(1, n + 1)])
    assert np.max(np.abs(pi - ref_pi)) <= 1e-12


@SETTINGS
@given(robot_and_state(max_joints=7))
def test_link_columns_equal_pinocchio_regressor_on_random_robots(case):
    pin = pytest.importorskip('pinocchio')
    model, q, qd, qdd = case
    pm, pd, _ = pinocchio_model(model)
    ref = pin.computeJointTorqueRegressor(pm, pd, q, qd, qdd)
    ours = _regressor_both_paths(model, q, qd, qdd)[:, : 10 * model.dof]
    assert np.max(np.abs(ours - ref)) <= TOL * _scale(ref)


# ---------------------------------------------------------------------------- MuJoCo
def _isotropic_margin(inertia):
    """
    Return the isotropic margin ``c`` for ``inertia``.

    c with ``I + c·1`` positive definite and meeting the triangle inequality (+c on each
    principal moment: the sum of two grows by 2c, the third by c).
    """
    a, b, c = np.linalg.eigvalsh(inertia)
    return max(c - a - b, -a, 0.0) + 1e-3


def _mujoco_ready(model):
    """Every link a body MuJoCo accepts: >= 0.1 kg, an isotropic inertia added."""
    joints = tuple(
        j.replace(
            mass=max(j.mass, 0.1), inertia=j.inertia + _isotropic_margin(j.inertia) * np.eye(3)
        )
        for j in model.joints
    )
    return RobotModel(
        joints=joints,
        name=model.name,
        tool_rotation=model.tool_rotation,
        tool_translation=model.tool_translation,
        gravity=model.gravity,
        armature=model.armature,
    )


def _mujoco(model):
    mujoco = pytest.importorskip('mujoco')
    head = f'<robot name="{model.name}">'
    xml = model.to_urdf()
    assert head in xml
    mm = mujoco.MjModel.from_xml_string(xml.replace(head, head + MUJOCO_COMPILER))
    assert mm.nv == model.dof
    mm.opt.gravity[:] = model.gravity
    mm.dof_damping[:] = 0.0
    mm.dof_frictionloss[:] = 0.0
    mm.dof_armature[:] = model.armature
    mm.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT  # URDF limits: not dynamics
    return mujoco, mm, mujoco.MjData(mm)


def _check_mujoco(model, states):
    mujoco, mm, d = _mujoco(model)
    n = model.dof
    for q, qd, qdd in states:
        d.qpos[:], d.qvel[:], d.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(mm, d)
        tau = dyn.inverse_dynamics(model, q, qd, qdd)
        assert np.max(np.abs(d.qfrc_inverse - tau)) <= TOL * _scale(tau)
        m = np.zeros((n, n))
        mujoco.mj_fullM(mm, d, m)
        assert np.max(np.abs(dyn.mass_matrix(model, q) - m)) <= TOL * _scale(m)


@pytest.mark.parametrize('name', SHIPPED)
def test_armature_matches_mujoco(name):
    model = _mujoco_ready(load(name)).with_armature(np.linspace(0.4, 0.02, load(name).dof))
    _check_mujoco(model, zip(*random_states(model, f'mujoco {name}', 8)))


@SETTINGS
@given(robot_and_state(max_joints=6))
def test_armature_matches_mujoco_on_random_robots(case):
    model, q, qd, qdd = case
    rng = np.random.default_rng(int(abs(q[0]) * 1e6))
    model = _mujoco_ready(model).with_armature(rng.uniform(0.0, 1.0, model.dof))
    _check_mujoco(model, [(q, qd, qdd)])
