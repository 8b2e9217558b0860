"""
Identities of the equations of motion (doc/equations.md §6, §8).

On every shipped config, plus input validation, batches and friction.
"""

import math

from helpers import load
from helpers import SHIPPED
from newton_euler_ros import dynamics as dyn
from newton_euler_ros import inertia
from newton_euler_ros.model import Joint
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest

PAYLOAD = {
    'mass': 1.3,
    'com': [0.01, -0.02, 0.05],
    'inertia': [0.011, 0.02, 0.015, 0.001, -0.0005, 0.002],
}
CONTACT = ([3.0, -2.0, 5.0], [0.4, -0.5, 0.6])


def states(model, count, seed):
    rng = np.random.default_rng(seed)
    n = model.dof
    return (
        rng.uniform(-1.5, 1.5, (count, n)),
        rng.uniform(-2.0, 2.0, (count, n)),
        rng.uniform(-4.0, 4.0, (count, n)),
    )


@pytest.fixture(scope='module', params=SHIPPED)
def model(request):
    """Each shipped robot as configured (friction of the config included)."""
    return load(request.param)


@pytest.fixture(scope='module', params=SHIPPED)
def loaded(request):
    """Each shipped robot carrying a payload and pressing on the environment."""
    return load(request.param).with_payload(**PAYLOAD).with_contact(*CONTACT)


def _scale(m):
    return max(1.0, float(np.max(np.abs(m))))


def test_mass_matrix_symmetric_positive_definite(loaded):
    for q in states(loaded, 20, 1)[0]:
        m = dyn.mass_matrix(loaded, q)
        assert m.shape == (loaded.dof, loaded.dof)
        np.testing.assert_array_equal(m, m.T)
        assert np.linalg.eigvalsh(m)[0] > 0.0


def test_structure_tau_equals_M_qdd_plus_V_plus_G_plus_friction(model):
    # the config's own friction (Puma: viscous + Coulomb); no contact here
    for q, qd, qdd in zip(*states(model, 20, 2)):
        tau = dyn.inverse_dynamics(model, q, qd, qdd)
        parts = (
            dyn.mass_matrix(model, q) @ qdd
            + dyn.velocity_torques(model, q, qd)
            + dyn.gravity_torques(model, q)
            + dyn.friction_torques(model, q, qd, qdd)
        )
        np.testing.assert_allclose(tau, parts, rtol=0, atol=1e-11 * _scale(tau))
        np.testing.assert_allclose(
            dyn.inverse_dynamics(model, q, qd, qdd, friction=False),
            parts - dyn.friction_torques(model, q, qd, qdd),
            rtol=0,
            atol=1e-11 * _scale(tau),
        )


def test_structure_with_payload_and_contact(loaded):
    for q, qd, qdd in zip(*states(loaded, 20, 3)):
        tau = dyn.inverse_dynamics(loaded, q, qd, qdd)
        j = dyn.jacobian(loaded, q, frame='tool')
        parts = (
            dyn.mass_matrix(loaded, q) @ qdd
            + dyn.velocity_torques(loaded, q, qd)
            + dyn.gravity_torques(loaded, q)
            + dyn.friction_torques(loaded, q, qd, qdd)
            + j.T @ np.concatenate(CONTACT)
        )
        np.testing.assert_allclose(tau, parts, rtol=0, atol=1e-11 * _scale(tau))
        # gravity=False drops exactly G
        np.testing.assert_allclose(
            dyn.inverse_dynamics(loaded, q, qd, qdd, gravity=False),
            tau - dyn.gravity_torques(loaded, q),
            rtol=0,
            atol=1e-11 * _scale(tau),
        )


def test_crba_equals_rnea_columns(loaded):
    n = loaded.dof
    for q in states(loaded, 10, 4)[0]:
        m = dyn.mass_matrix(loaded, q)
        cols = np.column_stack(
            [
                dyn.inverse_dynamics(
                    loaded,
                    q,
                    np.zeros(n),
                    e,
                    gravity=False,
                    friction=False,
                    contact=([0, 0, 0], [0, 0, 0]),
                )
                for e in np.eye(n)
            ]
        )
        np.testing.assert_allclose(m, cols, rtol=0, atol=1e-12 * _scale(m))


def test_B_and_C_reproduce_V(loaded):
    n = loaded.dof
    for q, qd, _ in zip(*states(loaded, 10, 5)):
        b, c = dyn.coriolis_centrifugal(loaded, q)
        assert b.shape == (n, n * (n - 1) // 2) and c.shape == (n, n)
        pairs = np.array([qd[j] * qd[k] for j in range(n) for k in range(j + 1, n)])
        v = dyn.velocity_torques(loaded, q, qd)
        np.testing.assert_allclose(b @ pairs + c @ qd**2, v, rtol=0, atol=1e-11 * _scale(v))
        # a joint's own velocity produces no centrifugal torque on it (C has a zero diagonal)
        np.testing.assert_allclose(np.diag(c), 0.0, atol=1e-11 * _scale(c))


def test_coriolis_matrix_reproduces_V_and_is_christoffel_consistent(loaded):
    """
    Check that the Coriolis matrix reproduces V and is Christoffel-consistent.

    ``C Θ̇ = V`` and ``Ṁ = C + Cᵀ``, with ``Ṁ`` from central differences of ``M`` along
    ``Θ̇`` (step 1e-5: truncation ~1e-10, round-off ~1e-11 at these magnitudes).
    """
    h = 1e-5
    for q, qd, _ in zip(*states(loaded, 10, 21)):
        c = dyn.coriolis_matrix(loaded, q, qd)
        v = dyn.velocity_torques(loaded, q, qd)
        np.testing.assert_allclose(c @ qd, v, rtol=0, atol=1e-12 * _scale(v))
        m_dot = (dyn.mass_matrix(loaded, q + h * qd) - dyn.mass_matrix(loaded, q - h * qd)) / (
            2 * h
        )
        np.testing.assert_allclose(c + c.T, m_dot, rtol=0, atol=1e-8 * _scale(m_dot))


def test_forward_of_inverse_is_identity(loaded):
    for q, qd, qdd in zip(*states(loaded, 20, 6)):
        tau = dyn.inverse_dynamics(loaded, q, qd, qdd)
        np.testing.assert_allclose(
            dyn.forward_dynamics(loaded, q, qd, tau), qdd, rtol=0, atol=1e-9
        )
        # and with a different contact wrench passed explicitly
        other = ([0.0, 1.0, -1.0], [0.1, 0.0, 0.0])
        tau2 = dyn.inverse_dynamics(loaded, q, qd, qdd, contact=other)
        np.testing.assert_allclose(
            dyn.forward_dynamics(loaded, q, qd, tau2, contact=other), qdd, rtol=0, atol=1e-9
        )


def test_contact_wrench_maps_through_jacobian_transpose(loaded):
    """τ = Jᵀ F (doc/equations.md §8), tool-frame J, F = [f; n] in the tool frame."""
    rng = np.random.default_rng(7)
    for q, qd, qdd in zip(*states(loaded, 10, 7)):
        f, n = rng.normal(size=3) * 10, rng.normal(size=3)
        jt = dyn.jacobian(loaded, q, frame='tool').T
        np.testing.assert_allclose(
            dyn.contact_torques(loaded, q, (f, n)),
            jt @ np.concatenate([f, n]),
            rtol=0,
            atol=1e-12 * max(1.0, np.abs(f).max()),
        )
        free = dyn.inverse_dynamics(loaded, q, qd, qdd, contact=([0, 0, 0], [0, 0, 0]))
        pushing = dyn.inverse_dynamics(loaded, q, qd, qdd, contact=(f, n))
        np.testing.assert_allclose(
            pushing - free, jt @ np.concatenate([f, n]), rtol=0, atol=1e-11 * _scale(free)
        )
    # the model's own contact is used when contact=None
    q = states(loaded, 1, 8)[0][0]
    np.testing.assert_allclose(
        dyn.contact_torques(loaded, q),
        dyn.jacobian(loaded, q).T @ np.concatenate(CONTACT),
        rtol=0,
        atol=1e-11,
    )


def test_base_and_tool_jacobians_are_the_same_twist(model):
    for q in states(model, 5, 9)[0]:
        t = dyn.forward_kinematics(model, q)
        r = t[-1, :3, :3]
        jb, jt = dyn.jacobian(model, q, frame='base'), dyn.jacobian(model, q, frame='tool')
        np.testing.assert_allclose(jb[:3], r @ jt[:3], rtol=0, atol=1e-12)
        np.testing.assert_allclose(jb[3:], r @ jt[3:], rtol=0, atol=1e-12)


def test_jacobian_and_derivative_against_finite_differences(loaded):
    """J from the tool pose by central differences; J̇ = dJ/dt along Θ̇, both frames."""
    h = 1e-6
    for q, qd, _ in zip(*states(loaded, 4, 10)):
        t0 = dyn.forward_kinematics(loaded, q)[-1]
        cols = []
        for k in range(loaded.dof):
            e = np.zeros(loaded.dof)
            e[k] = h
            tp, tm = (
                dyn.forward_kinematics(loaded, q + e)[-1],
                dyn.forward_kinematics(loaded, q - e)[-1],
            )
            dp = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
            dr = (tp[:3, :3] - tm[:3, :3]) / (2 * h) @ t0[:3, :3].T  # [ω]×
            cols.append(np.concatenate([dp, [dr[2, 1], dr[0, 2], dr[1, 0]]]))
        np.testing.assert_allclose(
            dyn.jacobian(loaded, q, frame='base'), np.column_stack(cols), rtol=0, atol=1e-7
        )
        for frame in ('base', 'tool'):
            fd = (
                dyn.jacobian(loaded, q + h * qd, frame) - dyn.jacobian(loaded, q - h * qd, frame)
            ) / (2 * h)
            np.testing.assert_allclose(
                dyn.jacobian_derivative(loaded, q, qd, frame), fd, rtol=0, atol=1e-7
            )


def _merged_by_hand(model):
    """Return the payload merged into the last link with combine(), as a payload-free model."""
    last = model.joints[-1]
    r, p = model.tool_rotation, model.tool_translation
    pay = model.payload
    m, c, i = inertia.combine(
        [(last.mass, last.com, last.inertia), (pay.mass, r @ pay.com + p, r @ pay.inertia @ r.T)]
    )
    joints = model.joints[:-1] + (last.replace(mass=m, com=c, inertia=i),)
    return RobotModel(
        joints=joints,
        tool_rotation=r,
        tool_translation=p,
        gravity=model.gravity,
        friction=model.friction,
        contact=model.contact,
    )


def test_payload_equals_the_same_mass_merged_by_hand(loaded):
    by_hand = _merged_by_hand(loaded)
    assert by_hand.payload.mass == 0.0
    assert by_hand.total_mass == pytest.approx(loaded.total_mass)
    q, qd, qdd = states(loaded, 10, 11)
    np.testing.assert_allclose(
        dyn.inverse_dynamics(loaded, q, qd, qdd),
        dyn.inverse_dynamics(by_hand, q, qd, qdd),
        rtol=0,
        atol=1e-11,
    )
    np.testing.assert_allclose(
        dyn.mass_matrix(loaded, q), dyn.mass_matrix(by_hand, q), rtol=0, atol=1e-12
    )
    for x in q:
        assert dyn.potential_energy(loaded, x) == pytest.approx(
            dyn.potential_energy(by_hand, x), abs=1e-11
        )
    # and the payload really changes the dynamics
    bare = loaded.with_payload()
    assert np.max(np.abs(dyn.gravity_torques(bare, q) - dyn.gravity_torques(loaded, q))) > 1e-3


def test_payload_point_mass_at_tool_adds_its_weight_through_the_jacobian(model):
    """A point payload m at the tool origin adds J_vᵀ (−m g) (base frame) to G."""
    mass = 2.5
    heavy = model.with_payload(mass=mass)
    for q in states(model, 5, 12)[0]:
        jv = dyn.jacobian(model, q, frame='base')[:3]
        np.testing.assert_allclose(
            dyn.gravity_torques(heavy, q) - dyn.gravity_torques(model, q),
            jv.T @ (-mass * model.gravity),
            rtol=0,
            atol=1e-11,
        )


def _rk4(model, q, qd, dt, steps):
    tau = np.zeros(model.dof)

    def f(x, v):
        return v, dyn.forward_dynamics(model, x, v, tau, friction=False)

    energies = []
    for _ in range(steps):
        k1 = f(q, qd)
        k2 = f(q + 0.5 * dt * k1[0], qd + 0.5 * dt * k1[1])
        k3 = f(q + 0.5 * dt * k2[0], qd + 0.5 * dt * k2[1])
        k4 = f(q + dt * k3[0], qd + dt * k3[1])
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        energies.append((dyn.kinetic_energy(model, q, qd), dyn.potential_energy(model, q)))
    return np.array(energies).T


@pytest.mark.parametrize('name', SHIPPED)
def test_energy_conserved_in_frictionless_free_motion(name):
    """
    Integrate with RK4, dt = 1 ms, 2 s of free motion under gravity.

    No friction, no contact, a payload: the drift of the total energy stays below 1e-6 of the
    energy exchanged between kinetic and potential (and does not grow).
    """
    model = load(name).with_payload(**PAYLOAD)
    rng = np.random.default_rng(13)
    q0, qd0 = rng.uniform(-1.0, 1.0, model.dof), rng.uniform(-0.5, 0.5, model.dof)
    if name == 'stanford':
        q0[2] = 0.5  # prismatic joint: a mid-stroke extension [m]
    e0 = dyn.kinetic_energy(model, q0, qd0) + dyn.potential_energy(model, q0)
    ke, pe = _rk4(model, q0, qd0, 1e-3, 2000)
    exchanged = float(ke.max() - ke.min())
    assert exchanged > 0.1  # a real motion: at least 0.1 J went between kinetic and potential
    drift = np.abs(ke + pe - e0)
    print(f'{name}: energy exchanged {exchanged:.4g} J, max drift {drift.max():.3g} J')
    assert drift.max() < 1e-6 * exchanged, (drift.max(), exchanged)
    # bounded: the second second drifts no more than a small multiple of the first
    assert drift[1000:].max() < 10 * drift[:1000].max() + 1e-12


def test_energy_drift_shrinks_with_the_integrator_order():
    """The drift is integration error, not a model error: RK4 halves dt -> ~16x less drift."""
    model = load('panda').with_payload(**PAYLOAD)
    rng = np.random.default_rng(13)
    q0, qd0 = rng.uniform(-1.0, 1.0, model.dof), rng.uniform(-0.5, 0.5, model.dof)
    e0 = dyn.kinetic_energy(model, q0, qd0) + dyn.potential_energy(model, q0)
    coarse, fine = (
        np.abs(np.sum(_rk4(model, q0, qd0, dt, int(round(0.5 / dt))), axis=0) - e0).max()
        for dt in (4e-3, 2e-3)
    )
    assert coarse / fine > 8.0, (coarse, fine)


def test_energy_is_exact_for_the_planar_arm():
    m = load('planar_rr')
    q, qd = np.array([0.3, -0.7]), np.array([1.1, -0.4])
    assert dyn.kinetic_energy(m, q, qd) == pytest.approx(0.5 * qd @ _planar_m(q) @ qd, abs=1e-13)
    # point masses at the link tips, g along −Y0: PE = g Σ m_i y_i
    y1 = math.sin(q[0])
    y2 = y1 + 0.8 * math.sin(q[0] + q[1])
    assert dyn.potential_energy(m, q) == pytest.approx(9.81 * (2.0 * y1 + 1.5 * y2), abs=1e-13)


def _planar_m(q):
    c2 = math.cos(q[1])
    return np.array(
        [
            [1.5 * 0.64 + 2 * 1.5 * 0.8 * c2 + 3.5, 1.5 * 0.64 + 1.5 * 0.8 * c2],
            [1.5 * 0.64 + 1.5 * 0.8 * c2, 1.5 * 0.64],
        ]
    )


def test_batch_inputs_equal_row_by_row(loaded):
    q, qd, qdd = states(loaded, 7, 14)
    tau_b = dyn.inverse_dynamics(loaded, q, qd, qdd)
    assert tau_b.shape == q.shape
    checks = [
        (tau_b, [dyn.inverse_dynamics(loaded, *s) for s in zip(q, qd, qdd)]),
        (dyn.gravity_torques(loaded, q), [dyn.gravity_torques(loaded, x) for x in q]),
        (
            dyn.velocity_torques(loaded, q, qd),
            [dyn.velocity_torques(loaded, *s) for s in zip(q, qd)],
        ),
        (dyn.mass_matrix(loaded, q), [dyn.mass_matrix(loaded, x) for x in q]),
        (dyn.contact_torques(loaded, q), [dyn.contact_torques(loaded, x) for x in q]),
        (
            dyn.friction_torques(loaded, q, qd),
            [dyn.friction_torques(loaded, *s) for s in zip(q, qd)],
        ),
        (
            dyn.forward_dynamics(loaded, q, qd, tau_b),
            [dyn.forward_dynamics(loaded, *s) for s in zip(q, qd, tau_b)],
        ),
        (dyn.kinetic_energy(loaded, q, qd), [dyn.kinetic_energy(loaded, *s) for s in zip(q, qd)]),
        (
            dyn.coriolis_matrix(loaded, q, qd),
            [dyn.coriolis_matrix(loaded, *s) for s in zip(q, qd)],
        ),
        (dyn.jacobian(loaded, q), [dyn.jacobian(loaded, x) for x in q]),
        (
            dyn.jacobian_derivative(loaded, q, qd, frame='base'),
            [dyn.jacobian_derivative(loaded, *s, frame='base') for s in zip(q, qd)],
        ),
    ]
    for batch, rows in checks:
        np.testing.assert_allclose(batch, np.array(rows), rtol=0, atol=1e-12 * _scale(batch))
    # lists are accepted and give the same numbers
    np.testing.assert_array_equal(
        dyn.inverse_dynamics(loaded, q[0].tolist(), qd[0].tolist(), qdd[0].tolist()),
        dyn.inverse_dynamics(loaded, q[0], qd[0], qdd[0]),
    )


def test_non_finite_input_names_argument_and_joint(model):
    n = model.dof
    names = model.joint_names
    z = np.zeros(n)
    bad = z.copy()
    bad[n - 1] = np.nan
    with pytest.raises(ValueError, match=rf"qd: non-finite value for joint '{names[-1]}'"):
        dyn.inverse_dynamics(model, z, bad, z)
    bad[n - 1] = np.inf
    with pytest.raises(ValueError, match=rf"q: non-finite value for joint '{names[-1]}'"):
        dyn.mass_matrix(model, bad)
    with pytest.raises(ValueError, match=rf"qdd: non-finite value for joint '{names[-1]}'"):
        dyn.inverse_dynamics(model, z, z, bad)
    with pytest.raises(ValueError, match=rf"tau: non-finite value for joint '{names[-1]}'"):
        dyn.forward_dynamics(model, z, z, bad)
    batch = np.zeros((3, n))
    batch[2, 0] = -np.inf
    with pytest.raises(
        ValueError, match=rf"q: non-finite value for joint '{names[0]}' \(sample 2\)"
    ):
        dyn.gravity_torques(model, batch)
    with pytest.raises(ValueError, match='contact: non-finite'):
        dyn.inverse_dynamics(model, z, z, z, contact=([np.nan, 0, 0], [0, 0, 0]))


def test_wrong_shape_input_names_argument_and_shape(model):
    n = model.dof
    z = np.zeros(n)
    with pytest.raises(
        ValueError,
        match=rf'qdd: expected shape \({n},\) or \(N, {n}\) for joints .*got \({n + 1},\)',
    ):
        dyn.inverse_dynamics(model, z, z, np.zeros(n + 1))
    with pytest.raises(ValueError, match=r'q: expected shape'):
        dyn.gravity_torques(model, np.zeros((2, n + 1)))
    with pytest.raises(ValueError, match=r'q: expected shape'):
        dyn.forward_kinematics(model, np.zeros((2, n)))  # no batch for the frame poses
    with pytest.raises(ValueError, match=r'q: expected shape'):
        dyn.coriolis_matrix(model, np.zeros((2, n + 1)), np.zeros((2, n + 1)))
    with pytest.raises(ValueError, match=r'qd: expected numbers'):
        dyn.jacobian_derivative(model, z, ['x'] * n)
    with pytest.raises(ValueError, match=r'shapes differ'):
        dyn.inverse_dynamics(model, z, np.zeros((2, n)), z)
    with pytest.raises(ValueError, match=r'q: expected numbers'):
        dyn.mass_matrix(model, ['a'] * n)
    with pytest.raises(ValueError, match=r'contact: expected'):
        dyn.inverse_dynamics(model, z, z, z, contact=([0, 0], [0, 0, 0]))
    with pytest.raises(ValueError, match=r'frame: expected'):
        dyn.jacobian(model, z, frame='world')


def test_forward_kinematics_matches_placements():
    """^0T_i chains the joint placements: check against matrix products of the Joint data."""
    m = load('stanford')
    q = np.array([0.3, -0.4, 0.5, 0.9, -1.1, 0.2])
    t = np.eye(4)
    frames = dyn.forward_kinematics(m, q)
    for i, j in enumerate(m.joints):
        a = np.eye(4)
        a[:3, :3] = j.rotation
        a[:3, 3] = j.translation
        motion = np.eye(4)
        if j.is_prismatic:
            motion[2, 3] = q[i]
        else:
            motion[:2, :2] = [[math.cos(q[i]), -math.sin(q[i])], [math.sin(q[i]), math.cos(q[i])]]
        t = t @ a @ motion
        np.testing.assert_allclose(frames[i], t, rtol=0, atol=1e-14)
    tool = np.eye(4)
    tool[:3, :3], tool[:3, 3] = m.tool_rotation, m.tool_translation
    np.testing.assert_allclose(frames[-1], t @ tool, rtol=0, atol=1e-14)


# ---------------------------------------------------------------------------- friction rule
def _one_joint(**friction):
    j = Joint('j', mass=1.0, com=[0.5, 0.0, 0.0], inertia=np.eye(3) * 0.01)
    return RobotModel(joints=(j,), gravity=[0.0, 0.0, 0.0]).with_friction(**friction)


def test_friction_dynamic_level_outside_the_band():
    m = _one_joint(viscous=[0.3], coulomb=[2.0], static=[3.0], velocity_threshold=0.01)
    for v in (0.0100001, 0.5, 4.0):
        assert dyn.friction_torques(m, [0.0], [v])[0] == pytest.approx(2.0 + 0.3 * v, abs=1e-15)
        assert dyn.friction_torques(m, [0.0], [-v])[0] == pytest.approx(-2.0 - 0.3 * v, abs=1e-15)


def test_friction_is_a_continuous_ramp_through_zero_inside_the_band():
    m = _one_joint(viscous=[0.3], coulomb=[2.0], static=[3.0], velocity_threshold=0.01)
    assert dyn.friction_torques(m, [0.0], [0.0])[0] == 0.0
    vs = np.linspace(-0.01, 0.01, 201)
    f = np.array([dyn.friction_torques(m, [0.0], [v])[0] for v in vs])
    np.testing.assert_allclose(f, 3.0 * vs / 0.01 + 0.3 * vs, rtol=0, atol=1e-13)
    # no chatter: velocity noise of ±1e-6 around zero gives a proportionally small torque
    noise = np.array([dyn.friction_torques(m, [0.0], [v])[0] for v in (-1e-6, 1e-6)])
    assert np.max(np.abs(noise)) < 1e-3
    # at the band edge the ramp reaches the static (breakaway) level
    assert dyn.friction_torques(m, [0.0], [0.01])[0] == pytest.approx(3.0 + 0.003)
    # with static == coulomb the torque is continuous across the band edge as well
    c = _one_joint(coulomb=[2.0], static=[2.0], velocity_threshold=0.01)
    inside, outside = (dyn.friction_torques(c, [0.0], [v])[0] for v in (0.01, 0.01 + 1e-12))
    assert inside == pytest.approx(outside, abs=1e-9)


def test_friction_look_ahead_applies_breakaway_before_motion():
    m = _one_joint(coulomb=[2.0], static=[3.0], velocity_threshold=0.01, breakaway_lookahead=0.05)
    # at rest with a commanded acceleration: u = qd + 0.05 qdd = 0.05 -> saturated breakaway
    assert dyn.friction_torques(m, [0.0], [0.0], [1.0])[0] == pytest.approx(3.0)
    assert dyn.friction_torques(m, [0.0], [0.0], [-1.0])[0] == pytest.approx(-3.0)
    assert dyn.friction_torques(m, [0.0], [0.0], [0.1])[0] == pytest.approx(3.0 * 0.005 / 0.01)
    # without qdd the look-ahead is not used; outside the band it does not matter
    assert dyn.friction_torques(m, [0.0], [0.0])[0] == 0.0
    assert dyn.friction_torques(m, [0.0], [0.5], [-100.0])[0] == pytest.approx(2.0)
    # inverse_dynamics passes qdd to the friction model
    tau = dyn.inverse_dynamics(m, [0.0], [0.0], [1.0])
    np.testing.assert_allclose(
        tau, dyn.inverse_dynamics(m, [0.0], [0.0], [1.0], friction=False) + 3.0, atol=1e-15
    )
    # a model with zero look-ahead ignores qdd
    z = _one_joint(coulomb=[2.0], static=[3.0], velocity_threshold=0.01)
    assert dyn.friction_torques(z, [0.0], [0.0], [1.0])[0] == 0.0


# ---------------------------------------------------------------------------- Corke's RTB data
def _rtb_cases():
    import json
    from pathlib import Path

    data = json.loads(
        (Path(__file__).resolve().parents[1] / 'data' / 'rtb_reference.json').read_text()
    )
    assert data['gravity'] == [0.0, 0.0, -9.81]
    return [
        (name, k, case)
        for name, robot in data['robots'].items()
        for k, case in enumerate(robot['cases'])
    ]


@pytest.mark.parametrize(
    'name,k,case', _rtb_cases(), ids=lambda x: x if isinstance(x, str) else None
)
def test_inverse_dynamics_matches_robotics_toolbox_rne(name, k, case):
    """
    Compare with test/data/rtb_reference.json: RTB DHRobot.rne.

    Gravity [0, 0, −9.81], no friction, no motor inertia, on puma560, stanford and panda.
    Absolute 1e-9 on torques up to ~1e2 N·m.
    """
    model = load(name).with_gravity([0.0, 0.0, -9.81])
    tau = dyn.inverse_dynamics(
        model,
        case['q'],
        case['qd'],
        case['qdd'],
        friction=False,
        contact=([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
    )
    ref = np.array(case['tau'])
    diff = np.max(np.abs(tau - ref))
    print(f'RTB {name}[{k}]: max abs difference {diff:.3g} (max |tau| {np.max(np.abs(ref)):.3g})')
    assert diff <= 1e-9 * max(1.0, np.max(np.abs(ref)))
