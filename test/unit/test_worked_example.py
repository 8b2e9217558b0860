"""
The worked example of doc/equations.md §10 against the library.

The planar RR arm, point masses at the link tips, closed form by closed form, at seeded
random states.

config/planar_rr.yaml: l1 = 1.0 m, l2 = 0.8 m, m1 = 2.0 kg, m2 = 1.5 kg, g = 9.81 m/s² along
−Y0, tool frame {3} at the tip of link 2 (orientation of {2}).
"""

from helpers import load
from helpers.worked_example import closed_B
from helpers.worked_example import closed_C
from helpers.worked_example import closed_force_form
from helpers.worked_example import closed_G
from helpers.worked_example import closed_J
from helpers.worked_example import closed_Jdot
from helpers.worked_example import closed_Jinv
from helpers.worked_example import closed_M
from helpers.worked_example import closed_tau
from helpers.worked_example import closed_V
from helpers.worked_example import G
from helpers.worked_example import M1
from helpers.worked_example import M2
from newton_euler_ros import dynamics as dyn
import numpy as np
import pytest

TOL = 1e-12
STATES = 25


def _states(seed, singular_margin=0.0):
    rng = np.random.default_rng(seed)
    for _ in range(STATES):
        q = rng.uniform(-np.pi, np.pi, 2)
        if singular_margin:
            # keep |sin θ2| >= singular_margin for the Cartesian forms (J singular at s2 = 0)
            q[1] = rng.choice([-1.0, 1.0]) * rng.uniform(
                np.arcsin(singular_margin), np.pi - np.arcsin(singular_margin)
            )
        yield q, rng.uniform(-3.0, 3.0, 2), rng.uniform(-5.0, 5.0, 2)


@pytest.fixture(scope='module')
def arm():
    m = load('planar_rr')
    assert m.dof == 2 and np.allclose(m.gravity, [0.0, -G, 0.0])
    assert [j.mass for j in m.joints] == [M1, M2]
    return m


def test_joint_torques_tau1_tau2(arm):
    for q, qd, qdd in _states(1):
        np.testing.assert_allclose(
            dyn.inverse_dynamics(arm, q, qd, qdd), closed_tau(q, qd, qdd), rtol=0, atol=TOL
        )


def test_mass_matrix_velocity_gravity_terms(arm):
    for q, qd, _ in _states(2):
        np.testing.assert_allclose(dyn.mass_matrix(arm, q), closed_M(q), rtol=0, atol=TOL)
        np.testing.assert_allclose(
            dyn.velocity_torques(arm, q, qd), closed_V(q, qd), rtol=0, atol=TOL
        )
        np.testing.assert_allclose(dyn.gravity_torques(arm, q), closed_G(q), rtol=0, atol=TOL)


def test_coriolis_and_centrifugal_matrices(arm):
    for q, qd, _ in _states(3):
        b, c = dyn.coriolis_centrifugal(arm, q)
        assert b.shape == (2, 1) and c.shape == (2, 2)
        np.testing.assert_allclose(b, closed_B(q), rtol=0, atol=TOL)
        np.testing.assert_allclose(c, closed_C(q), rtol=0, atol=TOL)
        # configuration-space form: V = B [θ̇1θ̇2] + C [θ̇1², θ̇2²]
        np.testing.assert_allclose(
            b @ [qd[0] * qd[1]] + c @ qd**2, closed_V(q, qd), rtol=0, atol=TOL
        )


def test_jacobian_inverse_and_derivative_in_tool_frame(arm):
    for q, qd, _ in _states(4, singular_margin=0.05):
        j6 = dyn.jacobian(arm, q, frame='tool')
        assert j6.shape == (6, 2)
        np.testing.assert_allclose(j6[:2], closed_J(q), rtol=0, atol=TOL)
        # planar: no z velocity, no rotation about x or y; ω_z = θ̇1 + θ̇2
        np.testing.assert_allclose(j6[2:], [[0, 0], [0, 0], [0, 0], [1, 1]], rtol=0, atol=TOL)
        np.testing.assert_allclose(np.linalg.inv(j6[:2]), closed_Jinv(q), rtol=1e-12, atol=TOL)
        jd = dyn.jacobian_derivative(arm, q, qd, frame='tool')
        np.testing.assert_allclose(jd[:2], closed_Jdot(q, qd), rtol=0, atol=TOL)
        np.testing.assert_allclose(jd[2:], 0.0, rtol=0, atol=TOL)


def test_cartesian_dynamics_force_form(arm):
    for q, qd, _ in _states(5, singular_margin=0.2):
        mx, vx, gx = dyn.cartesian_dynamics(arm, q, qd, form='force', frame='tool', rows=(0, 1))
        cmx, cvx, cgx = closed_force_form(q, qd)
        scale = 1.0 / np.sin(q[1]) ** 2  # the closed forms grow like 1/s2²
        np.testing.assert_allclose(mx, cmx, rtol=0, atol=TOL * scale)
        np.testing.assert_allclose(vx, cvx, rtol=0, atol=10 * TOL * scale)
        np.testing.assert_allclose(gx, cgx, rtol=0, atol=10 * TOL * scale)


def test_cartesian_dynamics_torque_form(arm):
    """
    Torque form of doc/equations.md §10.7 built from the closed forms.

    M_X = M J⁻¹, V_X = V − M J⁻¹ J̇ Θ̇, G_X = G.
    """
    for q, qd, _ in _states(6, singular_margin=0.2):
        mx, vx, gx = dyn.cartesian_dynamics(arm, q, qd, form='torque', frame='tool', rows=(0, 1))
        m_jinv = closed_M(q) @ closed_Jinv(q)
        scale = 1.0 / abs(np.sin(q[1]))
        np.testing.assert_allclose(mx, m_jinv, rtol=0, atol=10 * TOL * scale)
        np.testing.assert_allclose(
            vx, closed_V(q, qd) - m_jinv @ closed_Jdot(q, qd) @ qd, rtol=0, atol=10 * TOL * scale
        )
        np.testing.assert_allclose(gx, closed_G(q), rtol=0, atol=TOL)
        # the two forms describe the same motion: τ = Jᵀ F for any Cartesian acceleration
        fmx, fvx, fgx = dyn.cartesian_dynamics(arm, q, qd, form='force', frame='tool', rows=(0, 1))
        xdd = np.array([0.7, -1.3])
        j = closed_J(q)
        np.testing.assert_allclose(
            mx @ xdd + vx + gx, j.T @ (fmx @ xdd + fvx + fgx), rtol=0, atol=100 * TOL * scale
        )


def test_cartesian_dynamics_refuses_singular_and_non_square(arm):
    with pytest.raises(ValueError, match='singular'):
        dyn.cartesian_dynamics(arm, [0.3, 0.0], [0.1, 0.2], rows=(0, 1))
    with pytest.raises(ValueError, match='not square'):
        dyn.cartesian_dynamics(arm, [0.3, 1.0], [0.1, 0.2])
    with pytest.raises(ValueError, match='form'):
        dyn.cartesian_dynamics(arm, [0.3, 1.0], [0.1, 0.2], form='bogus', rows=(0, 1))


def test_batch_of_states_matches_closed_forms(arm):
    qs, qds, qdds = (np.array(x) for x in zip(*_states(7)))
    tau = dyn.inverse_dynamics(arm, qs, qds, qdds)
    assert tau.shape == (STATES, 2)
    np.testing.assert_allclose(tau, [closed_tau(*s) for s in zip(qs, qds, qdds)], rtol=0, atol=TOL)
    np.testing.assert_allclose(
        dyn.mass_matrix(arm, qs), [closed_M(q) for q in qs], rtol=0, atol=TOL
    )
