"""
The library's base motion (``base=``) against Pinocchio with a free-flyer root joint.

Pinocchio's model is built from the URDF the library writes (``model.to_urdf()``) with
``pin.JointModelFreeFlyer()`` as its root joint, the model's gravity set. At the free flyer's
identity configuration the root frame {0} is the world frame; its velocity and acceleration are
spatial and in the local frame, ``v = (linear, angular)``, and the linear part of a spatial
acceleration is ``a_classical − ω × v``: with ``v_linear = 0`` (the base origin at rest at this
instant, as ``base=`` states it) that is the classical acceleration itself. ``pin.rnea``'s last
n entries are then the joint torques ``inverse_dynamics(..., base=...)`` gives (its first six,
the wrench the free flyer needs, have no counterpart).

Checked to 1e-9 relative (``max|ours − theirs| ≤ 1e-9·max(1, max|theirs|)``), one state at a
time and as batches (one base per sample and one for all), compiled and plain.
"""

import zlib

from helpers import load
from helpers.reference import random_states
from newton_euler_ros import dynamics as dyn
import numpy as np
import pytest

pin = pytest.importorskip('pinocchio')

RTOL = 1e-9
STATES = 8
PAYLOAD = {
    'mass': 1.7,
    'com': [0.02, -0.03, 0.05],
    'inertia': [0.01, 0.014, 0.009, 0.001, -0.0015, 0.002],
}
#: the free flyer's identity configuration: position, then the quaternion (x, y, z, w)
FREE_FLYER_IDENTITY = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
CASES = ('panda', 'panda-loaded', 'stanford', 'puma560-tilted')


def _model(case):
    name, _, variant = case.partition('-')
    m = load(name)
    m = m.with_friction(viscous=[0.0] * m.dof, coulomb=[0.0] * m.dof, static=[0.0] * m.dof)
    if variant == 'loaded':
        m = m.with_payload(**PAYLOAD)
    if variant == 'tilted':
        m = m.with_gravity([2.1, -3.4, -8.9])
    return m


@pytest.fixture(scope='module', params=CASES)
def case(request, tmp_path_factory):
    model = _model(request.param)
    path = tmp_path_factory.mktemp('urdf') / f'{request.param}.urdf'
    path.write_text(model.to_urdf())
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    pay = model.payload
    if pay.mass > 0.0:  # the URDF holds the links only: the payload is a body at the tool frame
        tool = pin.SE3(np.array(model.tool_rotation), np.array(model.tool_translation))
        inertia = pin.Inertia(pay.mass, np.array(pay.com), np.array(pay.inertia))
        pm.appendBodyToJoint(pm.njoints - 1, inertia, tool)
    pm.gravity = pin.Motion(np.concatenate([model.gravity, np.zeros(3)]))
    return request.param, model, pm


def _bases(tag, count):
    """``count`` random base motions ``(ω_0, ω̇_0, a_0)``, each ``(count, 3)``."""
    rng = np.random.default_rng(zlib.crc32(tag.encode()))
    return rng.uniform(-2.0, 2.0, (count, 3)), rng.uniform(-6.0, 6.0, (count, 3)), rng.uniform(
        -8.0, 8.0, (count, 3)
    )


def _pinocchio_tau(pm, q, qd, qdd, base):
    """Return the joint part of Pinocchio's RNEA with the free flyer moving as ``base``."""
    angular_velocity, angular_acceleration, linear_acceleration = base
    config = [FREE_FLYER_IDENTITY]
    for joint, x in zip(list(pm.joints)[2:], q):  # universe, the free flyer, then the chain
        # a continuous joint's configuration is (cos q, sin q)
        config.append([np.cos(x), np.sin(x)] if joint.nq == 2 else [x])
    v = np.concatenate([np.zeros(3), angular_velocity, qd])  # v_linear = 0 at this instant
    a = np.concatenate([linear_acceleration, angular_acceleration, qdd])  # = a_classical
    tau = pin.rnea(pm, pm.createData(), np.concatenate(config), v, a)
    return tau[6:].copy()


def _check(label, ours, theirs):
    scale = max(1.0, float(np.max(np.abs(theirs))))
    diff = float(np.max(np.abs(np.asarray(ours) - theirs)))
    assert diff <= RTOL * scale, f'{label}: max difference {diff:.3g} (scale {scale:.3g})'


def _reference(case):
    tag, model, pm = case
    q, qd, qdd = random_states(model, f'base-{tag}', STATES)
    w, dw, a = _bases(tag, STATES)
    ref = np.array(
        [_pinocchio_tau(pm, q[i], qd[i], qdd[i], (w[i], dw[i], a[i])) for i in range(STATES)]
    )
    return model, (q, qd, qdd), (w, dw, a), ref


def test_same_chain_as_pinocchio(case):
    tag, model, pm = case
    assert pm.nv == model.dof + 6
    assert [pm.names[i] for i in range(2, pm.njoints)] == list(model.joint_names)


def test_inverse_dynamics(case, kernel_path):
    model, (q, qd, qdd), (w, dw, a), ref = _reference(case)
    label = f'{case[0]} {kernel_path}'
    for i in range(STATES):
        one = (w[i], dw[i], a[i])
        single = dyn.inverse_dynamics(model, q[i], qd[i], qdd[i], base=one)
        _check(f'{label} single', single, ref[i])
        lists = [x[i].tolist() for x in (q, qd, qdd)]
        as_lists = tuple(x.tolist() for x in one)
        _check(f'{label} lists', dyn.inverse_dynamics(model, *lists, base=as_lists), ref[i])
    per_sample = dyn.inverse_dynamics(model, q, qd, qdd, base=(w, dw, a))
    _check(f'{label} batch, a base per sample', per_sample, ref)


def test_one_base_for_a_whole_batch(case, kernel_path):
    """A ``(3,)`` base holds for every sample of a batch (Pinocchio: each sample that base)."""
    tag, model, pm = case
    q, qd, qdd = random_states(model, f'shared-{tag}', 4)
    w, dw, a = (x[0] for x in _bases(f'shared-{tag}', 1))
    ref = np.array([_pinocchio_tau(pm, q[i], qd[i], qdd[i], (w, dw, a)) for i in range(4)])
    ours = dyn.inverse_dynamics(model, q, qd, qdd, base=(w, dw, a))
    _check(f'{tag} {kernel_path} one base', ours, ref)


def test_fixed_base_is_pinocchio_at_rest(case, kernel_path):
    """``base=None`` is the free flyer at rest: the URDF round trip itself is exact."""
    model, (q, qd, qdd), _, _ = _reference(case)
    pm = case[2]
    rest = (np.zeros(3), np.zeros(3), np.zeros(3))
    ref = np.array([_pinocchio_tau(pm, q[i], qd[i], qdd[i], rest) for i in range(STATES)])
    _check(f'{case[0]} {kernel_path} fixed base', dyn.inverse_dynamics(model, q, qd, qdd), ref)
