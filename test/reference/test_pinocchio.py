"""
Cross-check against Pinocchio on every shipped config.

With and without a payload and a contact wrench, at seeded random states (Stanford has a
prismatic joint).

The Pinocchio model is built from ``model.joints`` (test/reference.py), so the check does not
depend on the DH conversion. Friction is off (Pinocchio has no joint friction model).
Tolerance: max abs difference <= 1e-9 (observed ~1e-13; run with ``-s`` to print).
"""

from helpers import load
from helpers import SHIPPED
from helpers.reference import MaxDiff
from helpers.reference import pinocchio_cartesian
from helpers.reference import pinocchio_fext
from helpers.reference import pinocchio_model
from helpers.reference import random_states
from newton_euler_ros import dynamics as dyn
import numpy as np
import pytest

pin = pytest.importorskip('pinocchio')

TOL = 1e-9
PAYLOAD = {
    'mass': 2.2,
    'com': [0.03, -0.01, 0.06],
    'inertia': [0.012, 0.018, 0.01, 0.001, -0.002, 0.0015],
}
CONTACT = ([4.0, -3.0, 7.5], [0.6, 0.2, -0.9])
VARIANTS = ('bare', 'loaded')
DIFFS = MaxDiff('Pinocchio', TOL)


def _model(name, variant):
    m = load(name).with_friction(
        viscous=[0.0] * load(name).dof,
        coulomb=[0.0] * load(name).dof,
        static=[0.0] * load(name).dof,
    )
    if variant == 'loaded':
        m = m.with_payload(**PAYLOAD).with_contact(*CONTACT)
    return m


@pytest.fixture(
    scope='module',
    params=[(n, v) for n in SHIPPED for v in VARIANTS],
    ids=lambda p: f'{p[0]}-{p[1]}',
)
def case(request):
    name, variant = request.param
    model = _model(name, variant)
    pm, pd, fid = pinocchio_model(model)
    fext = pinocchio_fext(model, pm, model.contact.force, model.contact.torque)
    q, qd, qdd = random_states(model, f'{name}-{variant}', 12)
    return model, pm, pd, fid, fext, q, qd, qdd, f'{name}-{variant}'


@pytest.fixture(scope='module', autouse=True)
def report():
    yield
    DIFFS.report()


_check = DIFFS.check


def test_model_has_same_mass_and_dof(case):
    model, pm, *_ = case
    assert pm.nv == model.dof
    assert sum(i.mass for i in pm.inertias) == pytest.approx(model.total_mass, abs=1e-12)


def test_inverse_dynamics(case):
    model, pm, pd, fid, fext, q, qd, qdd, tag = case
    for x, v, a in zip(q, qd, qdd):
        _check(
            f'{tag} rnea', dyn.inverse_dynamics(model, x, v, a), pin.rnea(pm, pd, x, v, a, fext)
        )
    _check(
        f'{tag} rnea batch',
        dyn.inverse_dynamics(model, q, qd, qdd),
        [pin.rnea(pm, pd, x, v, a, fext) for x, v, a in zip(q, qd, qdd)],
    )


def test_gravity_velocity_and_contact_terms(case):
    model, pm, pd, fid, fext, q, qd, qdd, tag = case
    n = model.dof
    for x, v in zip(q, qd):
        g = pin.computeGeneralizedGravity(pm, pd, x)
        _check(f'{tag} gravity', dyn.gravity_torques(model, x), g)
        _check(
            f'{tag} velocity (nle - g)',
            dyn.velocity_torques(model, x, v),
            pin.nonLinearEffects(pm, pd, x, v) - g,
        )
        _check(
            f'{tag} coriolis matrix',
            dyn.velocity_torques(model, x, v),
            pin.computeCoriolisMatrix(pm, pd, x, v) @ v,
        )
        _check(
            f'{tag} contact',
            dyn.contact_torques(model, x),
            pin.rnea(pm, pd, x, np.zeros(n), np.zeros(n), fext) - g,
        )


def test_mass_matrix(case):
    model, pm, pd, fid, fext, q, *_, tag = case
    for x in q:
        m = pin.crba(pm, pd, x)
        m = np.triu(m) + np.triu(m, 1).T  # Pinocchio fills the upper triangle
        _check(f'{tag} mass matrix', dyn.mass_matrix(model, x), m)


def test_jacobians_tool_and_base(case):
    model, pm, pd, fid, fext, q, qd, qdd, tag = case
    for x, v in zip(q, qd):
        pin.computeJointJacobians(pm, pd, x)
        pin.updateFramePlacements(pm, pd)
        _check(
            f'{tag} jacobian tool (LOCAL)',
            dyn.jacobian(model, x, frame='tool'),
            pin.getFrameJacobian(pm, pd, fid, pin.LOCAL),
        )
        _check(
            f'{tag} jacobian base (LOCAL_WORLD_ALIGNED)',
            dyn.jacobian(model, x, frame='base'),
            pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED),
        )
        pin.computeJointJacobiansTimeVariation(pm, pd, x, v)
        pin.updateFramePlacements(pm, pd)
        _check(
            f'{tag} jacobian dot tool (LOCAL)',
            dyn.jacobian_derivative(model, x, v, frame='tool'),
            pin.getFrameJacobianTimeVariation(pm, pd, fid, pin.LOCAL),
        )
        _check(
            f'{tag} jacobian dot base (LWA)',
            dyn.jacobian_derivative(model, x, v, frame='base'),
            pin.getFrameJacobianTimeVariation(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED),
        )


def test_forward_kinematics(case):
    model, pm, pd, fid, fext, q, *_, tag = case
    for x in q:
        pin.framesForwardKinematics(pm, pd, x)
        t = dyn.forward_kinematics(model, x)
        _check(f'{tag} tool pose', t[-1], pd.oMf[fid].homogeneous)
        for i in range(model.dof):
            _check(f'{tag} joint poses', t[i], pd.oMi[i + 1].homogeneous)


def test_forward_dynamics_aba(case):
    """
    Check pin.aba on the torques (from pin.rnea) of a random motion.

    The accelerations stay of order 1 (random torques on the Puma/Stanford wrists would give
    |θ̈| ~ 1e3-1e4 and only relative agreement would be meaningful).
    """
    model, pm, pd, fid, fext, q, qd, qdd, tag = case
    for x, v, a in zip(q, qd, qdd):
        tau = pin.rnea(pm, pd, x, v, a, fext).copy()
        ours = dyn.forward_dynamics(model, x, v, tau)
        _check(f'{tag} aba', ours, pin.aba(pm, pd, x, v, tau, fext))
        _check(f'{tag} forward(pin.rnea) = qdd', ours, a)


def test_energies(case):
    model, pm, pd, fid, fext, q, qd, qdd, tag = case
    for x, v in zip(q, qd):
        _check(
            f'{tag} kinetic energy',
            dyn.kinetic_energy(model, x, v),
            pin.computeKineticEnergy(pm, pd, x, v),
        )
        _check(
            f'{tag} potential energy',
            dyn.potential_energy(model, x),
            pin.computePotentialEnergy(pm, pd, x),
        )


def test_coriolis_matrix(case):
    """``computeCoriolisMatrix`` (the Christoffel-symbol C), single calls, lists and a batch."""
    model, pm, pd, fid, fext, q, qd, qdd, tag = case
    want = [pin.computeCoriolisMatrix(pm, pd, x, v).copy() for x, v in zip(q, qd)]
    for x, v, c in zip(q, qd, want):
        _check(f'{tag} coriolis matrix', dyn.coriolis_matrix(model, x, v), c)
        _check(f'{tag} coriolis matrix (lists)', dyn.coriolis_matrix(model, list(x), list(v)), c)
    _check(f'{tag} coriolis matrix batch', dyn.coriolis_matrix(model, q, qd), want)


def test_batches_of_the_kinematic_and_energy_functions(case):
    """Batch forms of forward dynamics, Jacobians, velocity torques and kinetic energy."""
    model, pm, pd, fid, fext, q, qd, qdd, tag = case
    tau = np.array([pin.rnea(pm, pd, x, v, a, fext) for x, v, a in zip(q, qd, qdd)])
    aba = [pin.aba(pm, pd, x, v, t, fext).copy() for x, v, t in zip(q, qd, tau)]
    _check(f'{tag} aba batch', dyn.forward_dynamics(model, q, qd, tau), aba)
    nle = [pin.nonLinearEffects(pm, pd, x, v) - pin.computeGeneralizedGravity(pm, pd, x)
           for x, v in zip(q, qd)]
    _check(f'{tag} velocity batch', dyn.velocity_torques(model, q, qd), nle)
    energy = [pin.computeKineticEnergy(pm, pd, x, v) for x, v in zip(q, qd)]
    _check(f'{tag} kinetic energy batch', dyn.kinetic_energy(model, q, qd), energy)
    for frame, ref in (('tool', pin.LOCAL), ('base', pin.LOCAL_WORLD_ALIGNED)):
        j, jd = [], []
        for x, v in zip(q, qd):
            pin.computeJointJacobiansTimeVariation(pm, pd, x, v)
            pin.updateFramePlacements(pm, pd)
            j.append(pin.getFrameJacobian(pm, pd, fid, ref))
            jd.append(pin.getFrameJacobianTimeVariation(pm, pd, fid, ref))
        _check(f'{tag} jacobian {frame} batch', dyn.jacobian(model, q, frame=frame), j)
        _check(
            f'{tag} jacobian dot {frame} batch',
            dyn.jacobian_derivative(model, q, qd, frame=frame),
            jd,
        )


def test_cartesian_dynamics_six_joint_arms(case):
    """Single calls and a batch against the Pinocchio recipe (6-joint arms: J square)."""
    model, pm, pd, fid, fext, q, qd, qdd, tag = case
    if model.dof != 6:
        pytest.skip('the full 6-row Jacobian is square only for 6 joints')
    q, qd = q[:4], qd[:4]  # seeded states away from the wrist singularity
    want = [pinocchio_cartesian(pm, pd, fid, x, v) for x, v in zip(q, qd)]
    batch = dyn.cartesian_dynamics(model, q, qd)
    for b, (x, v, ref) in enumerate(zip(q, qd, want)):
        single = dyn.cartesian_dynamics(model, x, v)
        for name, ours, theirs, stacked in zip(('M_X', 'V_X', 'G_X'), single, ref, batch):
            scale = max(1.0, float(np.abs(theirs).max()))
            _check(f'{tag} cartesian {name} (relative)', ours / scale, theirs / scale)
            _check(f'{tag} cartesian {name} batch (relative)', stacked[b] / scale, ours / scale)
