"""
The momentum observer and the tip-wrench estimate against exact and simulated effort.

Exact effort: our inverse dynamics of an analytic motion (the observer must then see only its own
discretisation error). Simulated effort: MuJoCo integrating the same arm, a tip wrench applied
through ``xfrc_applied`` (:mod:`helpers.effort`).
"""

from helpers import load
from helpers.effort import CENTRES
from helpers.effort import exact_effort
from helpers.effort import mujoco_ready
from helpers.effort import simulate
from helpers.effort import sine_motion
from helpers.effort import STEP_FORCE
from helpers.effort import STEP_TORQUE
from newton_euler_ros import dynamics
from newton_euler_ros.model import ModelError
from newton_euler_ros.observer import external_wrench
from newton_euler_ros.observer import MomentumObserver
from newton_euler_ros.observer import wrench_from_jacobian
import numpy as np
import pytest

STEP = np.concatenate([STEP_FORCE, STEP_TORQUE])


def _run(model, gain, t, q, qd, effort):
    obs = MomentumObserver(model, gain)
    rows = zip(t, q, qd, effort)
    return np.array([obs.update(ti, qi, qdi, ei).copy() for ti, qi, qdi, ei in rows])


def _true_external(model, q):
    """``τ_ext = −Jᵀ F`` of the step wrench at every sample."""
    return np.array([-dynamics.jacobian(model, qi).T @ STEP for qi in q])


def _wrench_errors(model, q, r):
    """Relative force and moment errors of external_wrench at every sample."""
    w = np.array([external_wrench(model, qi, ri) for qi, ri in zip(q, r)])
    force = np.linalg.norm(w[:, :3] - STEP_FORCE, axis=1) / np.linalg.norm(STEP_FORCE)
    moment = np.linalg.norm(w[:, 3:] - STEP_TORQUE, axis=1) / np.linalg.norm(STEP_TORQUE)
    return np.maximum(force, moment)


def test_free_motion_residual_is_small_and_second_order_in_the_sampling_interval():
    model = load('puma560')  # with its viscous friction: F(q̇) is part of β
    worst = {}
    for rate in (250.0, 1000.0):
        t = np.arange(0.0, 2.0, 1.0 / rate)
        q, qd, qdd = sine_motion(CENTRES['puma560'], t, amplitude=0.5)
        r = _run(model, 50.0, t, q, qd, exact_effort(model, q, qd, qdd, t))
        worst[rate] = np.abs(r).max()
    assert worst[1000.0] <= 1e-3
    # the trapezoid error h² β̈ / 12: a 4x shorter interval, 16x smaller
    assert 12.0 <= worst[250.0] / worst[1000.0] <= 20.0


def test_irregular_sampling_and_the_first_sample_starts_the_integral():
    model = load('panda')
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.2e-3, 1.8e-3, 1500))
    q, qd, qdd = sine_motion(CENTRES['panda'], t)
    effort = exact_effort(model, q, qd, qdd, t)
    r = _run(model, 100.0, t, q, qd, effort)
    assert np.all(r[0] == 0.0)
    assert np.abs(r).max() <= 1e-3


@pytest.mark.parametrize('name', ['puma560', 'panda'])
def test_tip_wrench_step_with_exact_effort(name):
    model = load(name)
    gain, t_step = 100.0, 0.5
    t = np.arange(0.0, 1.2, 1e-3)
    q, qd, qdd = sine_motion(CENTRES[name], t)
    effort = exact_effort(model, q, qd, qdd, t, t_step)
    r = _run(model, gain, t, q, qd, effort)
    after = t >= t_step + 5.0 / gain
    ext = _true_external(model, q[after])
    # e^-5 = 0.67 % of the step is left after 5/K, plus the lag of a moving arm
    assert np.abs(r[after] - ext).max() <= 0.01 * np.abs(ext).max()
    assert _wrench_errors(model, q[after], r[after]).max() <= 0.01
    assert np.abs(r[t < t_step]).max() <= 1e-3


@pytest.mark.parametrize('name', ['puma560', 'panda'])
def test_tip_wrench_step_simulated_by_mujoco(name):
    pytest.importorskip('mujoco')
    model = mujoco_ready(load(name))
    gain, t_step = 100.0, 0.5
    t, q, qd, effort = simulate(model, CENTRES[name], 1.0, t_step=t_step)
    r = _run(model, gain, t, q, qd, effort)
    assert np.abs(r[t < t_step - 1e-9]).max() <= 1e-3
    after = t >= t_step + 5.0 / gain
    ext = _true_external(model, q[after])
    assert np.abs(r[after] - ext).max() <= 0.01 * np.abs(ext).max()
    assert _wrench_errors(model, q[after], r[after]).max() <= 0.01


def test_reset_restarts_from_zero_and_time_must_increase():
    model = load('panda')
    t = np.arange(0.0, 0.3, 1e-3)
    q, qd, qdd = sine_motion(CENTRES['panda'], t)
    effort = exact_effort(model, q, qd, qdd, t, t_step=0.0)
    obs = MomentumObserver(model, [50.0] * model.dof)
    for ti, qi, qdi, ei in zip(t, q, qd, effort):
        r = obs.update(ti, qi, qdi, ei)
    assert np.abs(r).max() > 1.0
    with pytest.raises(ValueError, match='not after'):
        obs.update(t[-1], q[-1], qd[-1], effort[-1])
    obs.reset()
    assert not obs.started
    assert np.all(obs.update(t[-1], q[-1], qd[-1], effort[-1]) == 0.0)


@pytest.mark.parametrize('gain', [0.0, -1.0, float('nan'), [1.0, 2.0], 'x', True])
def test_gain_is_validated(gain):
    with pytest.raises(ModelError, match='external_torque.gain'):
        MomentumObserver(load('panda'), gain)


def test_external_wrench_least_squares_for_fewer_joints_and_damping_bias():
    model = load('planar_rr')
    q = np.array([0.3, 0.9])
    j = dynamics.jacobian(model, q)
    wrench = np.array([3.0, -2.0, 0.0, 0.0, 0.0, 0.5])
    r = -j.T @ wrench
    w = external_wrench(model, q, r)
    # the least-squares wrench reproduces the torques exactly and has minimum norm
    assert np.allclose(-j.T @ w, r, atol=1e-12)
    assert np.linalg.norm(w) <= np.linalg.norm(wrench) + 1e-12
    damped = external_wrench(model, q, r, damping=0.1)
    assert np.linalg.norm(damped) < np.linalg.norm(w)
    with pytest.raises(ValueError, match='damping'):
        external_wrench(model, q, r, damping=-1.0)


@pytest.mark.parametrize('jit', [True, False])
def test_momentum_and_its_drive_are_m_qd_and_c_transpose_qd(shipped_model, jit, monkeypatch):
    """
    ``p = M q̇`` and ``β − τ + F + G = Cᵀ q̇ = ∂T/∂q``, from link momenta alone (no M, C).

    Against the mass matrix, the Coriolis matrix and central differences of the kinetic
    energy, with armature (it is in M, not in ∂T/∂q).
    """
    from newton_euler_ros import _backend

    if not jit:
        monkeypatch.setattr(_backend, 'compiled', lambda: None)
    model = shipped_model.with_armature(np.linspace(0.1, 0.4, shipped_model.dof))
    obs = MomentumObserver(model, 50.0)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, qd, tau = rng.normal(size=(3, model.dof))
        p, beta = obs.momentum_terms(q, qd, tau)
        m = dynamics.mass_matrix(model, q)
        ctqd = dynamics.coriolis_matrix(model, q, qd).T @ qd
        scale = 1.0 + np.abs(m).max() * (1.0 + np.abs(qd).max()) ** 2
        np.testing.assert_allclose(p, m @ qd, rtol=0, atol=1e-13 * scale)
        rigid = tau - dynamics.friction_torques(model, q, qd)  # β has τ_m − F
        drive = beta - rigid + dynamics.gravity_torques(model, q)
        np.testing.assert_allclose(drive, ctqd, rtol=0, atol=1e-13 * scale)
        step = 1e-6
        dt_dq = [
            (dynamics.kinetic_energy(model, q + step * e, qd)
             - dynamics.kinetic_energy(model, q - step * e, qd)) / (2 * step)
            for e in np.eye(model.dof)
        ]
        np.testing.assert_allclose(drive, dt_dq, rtol=0, atol=1e-7 * scale)
        assert np.abs(drive).max() > 1e-3  # the velocity term is not trivially zero


@pytest.mark.parametrize('name', ['puma560', 'panda'])
def test_compiled_and_plain_observer_and_wrench_agree(name, monkeypatch):
    """One compiled call per sample (M, G, p, β, Jacobian, step) against the plain kernels."""
    from newton_euler_ros import _backend

    if _backend.compiled() is None:
        pytest.skip('no JIT')
    model = load(name)
    t = np.arange(0.0, 0.3, 1e-3)
    q, qd, qdd = sine_motion(CENTRES[name], t)
    effort = exact_effort(model, q, qd, qdd, t, t_step=0.1)

    def run():
        obs = MomentumObserver(model, 80.0)
        out = []
        for row in zip(t, q, qd, effort):
            r = obs.update(*row)
            j = obs.jacobian.copy()
            out.append((r, j, wrench_from_jacobian(j, r, 0.01)))
        return out

    compiled = run()
    monkeypatch.setattr(_backend, 'compiled', lambda: None)
    plain = run()
    assert np.abs(compiled[-1][0]).max() > 1.0  # the step is seen
    for (r, j, w), (rp, jp, wp) in zip(compiled, plain):
        np.testing.assert_allclose(r, rp, rtol=0, atol=1e-9)
        np.testing.assert_allclose(j, jp, rtol=0, atol=1e-12)
        np.testing.assert_allclose(w, wp, rtol=0, atol=1e-9)
    np.testing.assert_allclose(compiled[-1][1], dynamics.jacobian(model, q[-1]), atol=1e-15)
    damped = external_wrench(model, q[-1], compiled[-1][0], damping=0.01)
    j = dynamics.jacobian(model, q[-1])
    exact = -np.linalg.solve(j @ j.T + 1e-4 * np.eye(6), j @ compiled[-1][0])
    np.testing.assert_allclose(damped, exact, rtol=0, atol=1e-9 * np.abs(exact).max())


@pytest.mark.parametrize('damping', [0.01, 0.0])
def test_update_with_wrench_is_update_then_the_wrench(damping, monkeypatch):
    """The node's one call per sample: the same r as update(), the wrench of that r."""
    from newton_euler_ros import _backend

    model = load('panda')
    t = np.arange(0.0, 0.2, 1e-3)
    q, qd, qdd = sine_motion(CENTRES['panda'], t)
    effort = exact_effort(model, q, qd, qdd, t, t_step=0.1)

    def run():
        separate, fused = MomentumObserver(model, 80.0), MomentumObserver(model, 80.0)
        for row in zip(t, q, qd, effort):
            r = separate.update(*row)
            w = wrench_from_jacobian(separate.jacobian, r, damping)
            rf, wf = fused.update_with_wrench(*row, damping)
            np.testing.assert_array_equal(rf, r)
            np.testing.assert_allclose(wf, w, rtol=0, atol=1e-12 * max(1.0, np.abs(w).max()))
        assert np.abs(wf).max() > 1.0  # the step is seen
        assert fused.samples == len(t) and fused.last_time == t[-1]
        with pytest.raises(ValueError, match='not after'):
            fused.update_with_wrench(t[-1], q[-1], qd[-1], effort[-1], damping)

    run()
    monkeypatch.setattr(_backend, 'compiled', lambda: None)
    run()
