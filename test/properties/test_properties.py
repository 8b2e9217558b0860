"""
Property-based tests (hypothesis) on random valid robots and states.

Robots: 1 to 12 joints, revolute and prismatic, described by random placements (``Joint``
objects), random modified DH or random standard DH rows; masses in [0.1, 10] kg, physically
valid inertias ``R diag(I1, I2, I3) Rᵀ`` with the principal moments meeting the triangle
inequality, random com, tool frame, gravity, payload and friction.

Properties: M symmetric positive definite; τ = M Θ̈ + V + G + F; forward(inverse) round
trip; B/C reproduce V; the Coriolis matrix (C Θ̇ = V, Ṁ = C + Cᵀ); and agreement with
Pinocchio on the same random robot.
"""

from helpers.strategies import robot_and_state
from helpers.strategies import SETTINGS
from hypothesis import given
from hypothesis import strategies as st
from newton_euler_ros import dynamics as dyn
import numpy as np
import pytest


def _scale(*arrays):
    return 1.0 + max(float(np.max(np.abs(a))) if np.size(a) else 0.0 for a in arrays)


@SETTINGS
@given(robot_and_state())
def test_mass_matrix_symmetric_positive_definite(case):
    model, q, _, _ = case
    m = dyn.mass_matrix(model, q)
    np.testing.assert_array_equal(m, m.T)
    eig = np.linalg.eigvalsh(m)
    assert eig[0] > 1e-12 * eig[-1], eig
    np.linalg.cholesky(m)


@SETTINGS
@given(robot_and_state())
def test_tau_is_M_qdd_plus_V_plus_G_plus_F(case):
    model, q, qd, qdd = case
    tau = dyn.inverse_dynamics(model, q, qd, qdd)
    m, v, g = (
        dyn.mass_matrix(model, q),
        dyn.velocity_torques(model, q, qd),
        dyn.gravity_torques(model, q),
    )
    f = dyn.friction_torques(model, q, qd, qdd)
    np.testing.assert_allclose(
        tau, m @ qdd + v + g + f, rtol=0, atol=1e-11 * _scale(m @ qdd, v, g, f)
    )


@SETTINGS
@given(robot_and_state())
def test_forward_of_inverse_round_trip(case):
    model, q, qd, qdd = case
    tau = dyn.inverse_dynamics(model, q, qd, qdd)
    back = dyn.forward_dynamics(model, q, qd, tau)
    m = dyn.mass_matrix(model, q)
    # backward-stable solve: error bounded by cond(M)·eps relative to the size of the problem
    tol = 1e-13 * np.linalg.cond(m) * _scale(qdd)
    np.testing.assert_allclose(back, qdd, rtol=0, atol=max(tol, 1e-10))
    # and the residual in torque space is at round-off
    np.testing.assert_allclose(
        dyn.inverse_dynamics(model, q, qd, back), tau, rtol=0, atol=1e-10 * _scale(tau)
    )


@SETTINGS
@given(robot_and_state(max_joints=8))
def test_B_and_C_reproduce_V(case):
    model, q, qd, _ = case
    n = model.dof
    b, c = dyn.coriolis_centrifugal(model, q)
    assert b.shape == (n, n * (n - 1) // 2) and c.shape == (n, n)
    pairs = np.array([qd[j] * qd[k] for j in range(n) for k in range(j + 1, n)])
    v = dyn.velocity_torques(model, q, qd)
    np.testing.assert_allclose(
        b @ pairs + c @ qd**2, v, rtol=0, atol=1e-11 * _scale(v, b, c) * _scale(qd) ** 2
    )


@SETTINGS
@given(robot_and_state())
def test_random_robots_agree_with_pinocchio(case):
    pin = pytest.importorskip('pinocchio')
    from helpers.reference import pinocchio_fext
    from helpers.reference import pinocchio_model

    model, q, qd, qdd = case
    model = model.with_contact([1.0, -2.0, 3.0], [0.3, 0.2, -0.1])
    pm, pd, fid = pinocchio_model(model)
    fext = pinocchio_fext(model, pm, model.contact.force, model.contact.torque)
    ref = pin.rnea(pm, pd, q, qd, qdd, fext)
    tau = dyn.inverse_dynamics(model, q, qd, qdd, friction=False)
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-10 * _scale(ref))
    mp = np.asarray(pin.crba(pm, pd, q)).reshape(
        model.dof, model.dof
    )  # eigenpy: 1x1 -> (1,) or scalar
    np.testing.assert_allclose(
        dyn.mass_matrix(model, q), np.triu(mp) + np.triu(mp, 1).T, rtol=0, atol=1e-11 * _scale(mp)
    )
    pin.computeJointJacobians(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    np.testing.assert_allclose(
        dyn.jacobian(model, q, 'tool'),
        pin.getFrameJacobian(pm, pd, fid, pin.LOCAL).reshape(6, model.dof),
        rtol=0,
        atol=1e-12 * model.dof * 10,
    )


@SETTINGS
@given(robot_and_state(max_joints=6), st.integers(2, 5))
def test_batches_equal_single_calls(case, count):
    model, q, qd, qdd = case
    qs = np.array([q + 0.1 * k for k in range(count)])
    tau = dyn.inverse_dynamics(model, qs, np.tile(qd, (count, 1)), np.tile(qdd, (count, 1)))
    for k in range(count):
        np.testing.assert_allclose(
            tau[k], dyn.inverse_dynamics(model, qs[k], qd, qdd), rtol=0, atol=1e-12 * _scale(tau)
        )


@SETTINGS
@given(robot_and_state())
def test_coriolis_matrix_on_random_robots(case):
    """
    Check the Coriolis matrix on random robots.

    ``C Θ̇ = V``, ``Ṁ = C + Cᵀ`` (central differences of M along Θ̇) and Pinocchio's
    ``computeCoriolisMatrix``, on random robots (revolute and prismatic, 1 to 12 joints).
    """
    model, q, qd, _ = case
    c = dyn.coriolis_matrix(model, q, qd)
    v = dyn.velocity_torques(model, q, qd)
    np.testing.assert_allclose(c @ qd, v, rtol=0, atol=1e-11 * _scale(c, v, qd))
    h = 1e-6
    m_dot = (dyn.mass_matrix(model, q + h * qd) - dyn.mass_matrix(model, q - h * qd)) / (2 * h)
    np.testing.assert_allclose(c + c.T, m_dot, rtol=0, atol=1e-6 * _scale(m_dot))
    pin = pytest.importorskip('pinocchio')
    from helpers.reference import pinocchio_model

    pm, pd, _ = pinocchio_model(model)
    ref = np.asarray(pin.computeCoriolisMatrix(pm, pd, q, qd)).reshape(model.dof, model.dof)
    np.testing.assert_allclose(c, ref, rtol=0, atol=1e-10 * _scale(ref))


@SETTINGS
@given(
    robot_and_state(max_joints=8),
    st.floats(1e-4, 0.1),
    st.floats(0.0, 0.2),
    st.lists(st.sampled_from([1.0, 1e-3, 1e-6, 0.0]), min_size=8, max_size=8),
)
def test_friction_in_the_kernels_is_the_friction_rule(case, band, lookahead, scales):
    """
    ``inverse_dynamics`` adds, inside its kernel, exactly the §9 friction of ``friction_of``.

    Velocities scaled into the band (and to zero) as often as out of it; the rule written with
    numpy's ``where``/``sign``/``clip`` is the reference, bit for bit (up to the sign of a zero).
    """
    model, q, qd, qdd = case
    n = model.dof
    model = model.with_friction(
        viscous=np.linspace(0.0, 1.0, n), coulomb=np.linspace(0.5, 2.0, n),
        static=np.linspace(2.5, 1.0, n), velocity_threshold=band, breakaway_lookahead=lookahead,
    )
    qd = qd * np.array(scales[:n])
    f = model.friction
    u = qd + lookahead * qdd if lookahead != 0.0 else qd
    rule = np.where(
        np.abs(qd) > band, f.coulomb * np.sign(qd), f.static * np.clip(u / band, -1.0, 1.0)
    ) + f.viscous * qd
    np.testing.assert_array_equal(dyn.friction_of(model, qd, qdd), rule)
    rigid = dyn.inverse_dynamics(model, q, qd, qdd, friction=False)
    np.testing.assert_array_equal(dyn.inverse_dynamics(model, q, qd, qdd), rigid + rule)
    batch = dyn.inverse_dynamics(model, np.tile(q, (3, 1)), np.tile(qd, (3, 1)),
                                 np.tile(qdd, (3, 1)))
    np.testing.assert_array_equal(batch, np.tile(rigid + rule, (3, 1)))
