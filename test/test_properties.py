"""Property-based tests (hypothesis) on random valid robots and states (issue 6).

Robots: 1 to 12 joints, revolute and prismatic, described by random placements (``Joint``
objects), random modified DH or random standard DH rows; masses in [0.1, 10] kg, physically
valid inertias ``R diag(I1, I2, I3) Rᵀ`` with the principal moments meeting the triangle
inequality, random com, tool frame, gravity, payload and friction.

Properties: M symmetric positive definite; τ = M Θ̈ + V + G + F; forward(inverse) round
trip; B/C reproduce V; and agreement with Pinocchio on the same random robot.
"""
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from newton_euler_ros import dynamics as dyn
from newton_euler_ros.model import Joint, RobotModel
from newton_euler_ros.transforms import rot_x, rot_y, rot_z

#: NER_HYPOTHESIS_EXAMPLES=1000 for a longer search; no example database (no .hypothesis/ folder)
SETTINGS = settings(max_examples=int(os.environ.get("NER_HYPOTHESIS_EXAMPLES", "40")), deadline=None,
                    database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

unit = st.floats(-1.0, 1.0, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)
length = st.floats(-0.6, 0.6, allow_nan=False)


@st.composite
def rotations(draw):
    return rot_z(draw(angle)) @ rot_y(draw(angle)) @ rot_x(draw(angle))


@st.composite
def inertias(draw):
    """R diag(a, b, c) Rᵀ with a, b >= 1e-3 and |a − b| <= c <= a + b (triangle inequality)."""
    a = draw(st.floats(1e-3, 0.5))
    b = draw(st.floats(1e-3, 0.5))
    c = abs(a - b) + draw(st.floats(0.0, 1.0)) * (a + b - abs(a - b))
    c = max(c, 1e-3)
    r = draw(rotations())
    return r @ np.diag([a, b, c]) @ r.T


@st.composite
def links(draw):
    return dict(mass=draw(st.floats(0.1, 10.0)), com=[draw(length) for _ in range(3)], inertia=draw(inertias()),
                type=draw(st.sampled_from(["revolute", "revolute", "prismatic"])))


def _six(t):
    return [float(t[0, 0]), float(t[1, 1]), float(t[2, 2]), float(t[0, 1]), float(t[0, 2]), float(t[1, 2])]


@st.composite
def robots(draw, max_joints=12):
    n = draw(st.integers(1, max_joints))
    kind = draw(st.sampled_from(["placement", "modified", "standard"]))
    bodies = [draw(links()) for _ in range(n)]
    names = [f"j{i}" for i in range(n)]
    gravity = [draw(st.floats(-10.0, 10.0)) for _ in range(3)]
    if kind == "placement":
        joints = tuple(Joint(name, b["type"], draw(rotations()), [draw(length) for _ in range(3)], b["mass"], b["com"],
                             b["inertia"]) for name, b in zip(names, bodies))
        model = RobotModel(joints=joints, tool_rotation=draw(rotations()),
                           tool_translation=[draw(length) for _ in range(3)], gravity=gravity)
    else:
        robot = {"convention": kind, "joints": names, "gravity": gravity,
                 "tool": {"xyz": [draw(length) for _ in range(3)], "rpy": [draw(angle) for _ in range(3)]}}
        for name, b in zip(names, bodies):
            robot[name] = dict(type=b["type"], a=draw(length), alpha=draw(angle), d=draw(length), theta=draw(angle),
                               mass=b["mass"], com=b["com"], inertia=_six(b["inertia"]))
        model = RobotModel.from_parameters({"robot": robot})
    if draw(st.booleans()):
        model = model.with_payload(mass=draw(st.floats(0.0, 5.0)), com=[draw(length) for _ in range(3)],
                                   inertia=_six(draw(inertias())))
    if draw(st.booleans()):
        model = model.with_friction(viscous=[draw(st.floats(0.0, 2.0)) for _ in range(n)],
                                    coulomb=[draw(st.floats(0.0, 2.0)) for _ in range(n)],
                                    static=[draw(st.floats(0.0, 3.0)) for _ in range(n)],
                                    velocity_threshold=draw(st.floats(1e-4, 0.1)))
    return model


@st.composite
def robot_and_state(draw, max_joints=12):
    model = draw(robots(max_joints))
    n = model.dof
    vec = lambda lo, hi: np.array([draw(st.floats(lo, hi)) for _ in range(n)])  # noqa: E731
    return model, vec(-math.pi, math.pi), vec(-3.0, 3.0), vec(-5.0, 5.0)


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
    m, v, g = dyn.mass_matrix(model, q), dyn.velocity_torques(model, q, qd), dyn.gravity_torques(model, q)
    f = dyn.friction_torques(model, q, qd, qdd)
    np.testing.assert_allclose(tau, m @ qdd + v + g + f, rtol=0, atol=1e-11 * _scale(m @ qdd, v, g, f))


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
    np.testing.assert_allclose(dyn.inverse_dynamics(model, q, qd, back), tau, rtol=0, atol=1e-10 * _scale(tau))


@SETTINGS
@given(robot_and_state(max_joints=8))
def test_B_and_C_reproduce_V(case):
    model, q, qd, _ = case
    n = model.dof
    b, c = dyn.coriolis_centrifugal(model, q)
    assert b.shape == (n, n * (n - 1) // 2) and c.shape == (n, n)
    pairs = np.array([qd[j] * qd[k] for j in range(n) for k in range(j + 1, n)])
    v = dyn.velocity_torques(model, q, qd)
    np.testing.assert_allclose(b @ pairs + c @ qd**2, v, rtol=0, atol=1e-11 * _scale(v, b, c) * _scale(qd) ** 2)


@SETTINGS
@given(robot_and_state())
def test_random_robots_agree_with_pinocchio(case):
    pin = pytest.importorskip("pinocchio")
    from reference import pinocchio_fext, pinocchio_model

    model, q, qd, qdd = case
    model = model.with_contact([1.0, -2.0, 3.0], [0.3, 0.2, -0.1])
    pm, pd, fid = pinocchio_model(model)
    fext = pinocchio_fext(model, pm, model.contact.force, model.contact.torque)
    ref = pin.rnea(pm, pd, q, qd, qdd, fext)
    tau = dyn.inverse_dynamics(model, q, qd, qdd, friction=False)
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-10 * _scale(ref))
    mp = np.asarray(pin.crba(pm, pd, q)).reshape(model.dof, model.dof)  # eigenpy: 1x1 -> (1,) or scalar
    np.testing.assert_allclose(dyn.mass_matrix(model, q), np.triu(mp) + np.triu(mp, 1).T, rtol=0, atol=1e-11 * _scale(mp))
    pin.computeJointJacobians(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    np.testing.assert_allclose(dyn.jacobian(model, q, "tool"), pin.getFrameJacobian(pm, pd, fid, pin.LOCAL).reshape(6, model.dof),
                               rtol=0, atol=1e-12 * model.dof * 10)


@SETTINGS
@given(robot_and_state(max_joints=6), st.integers(2, 5))
def test_batches_equal_single_calls(case, count):
    model, q, qd, qdd = case
    qs = np.array([q + 0.1 * k for k in range(count)])
    tau = dyn.inverse_dynamics(model, qs, np.tile(qd, (count, 1)), np.tile(qdd, (count, 1)))
    for k in range(count):
        np.testing.assert_allclose(tau[k], dyn.inverse_dynamics(model, qs[k], qd, qdd), rtol=0, atol=1e-12 * _scale(tau))
