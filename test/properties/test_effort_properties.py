"""
Properties of the momentum observer on random robots (hypothesis).

Random valid robots (1 to 7 joints, revolute and prismatic, random tool frame, gravity,
payload, viscous friction and armature) follow ``q = q₀ + a sin(ω t + φ)``; the measured
effort is our inverse dynamics of that motion, with or without a random tip wrench.
"""

from helpers.strategies import robots
from helpers.strategies import SETTINGS
from hypothesis import given
from hypothesis import strategies as st
from newton_euler_ros import dynamics
from newton_euler_ros.observer import MomentumObserver
import numpy as np

RATE = 1000.0


def _motion(n, seed, t):
    rng = np.random.default_rng(seed)
    q0, phase = rng.uniform(-1.0, 1.0, (2, n))
    w = rng.uniform(0.5, 1.5, n)
    a = 0.3
    s, c = np.sin(w * t[:, None] + phase), np.cos(w * t[:, None] + phase)
    return q0 + a * s, a * w * c, -a * w * w * s


def _viscous_and_armature(model, seed):
    """
    Return the robot with viscous friction only and a random armature.

    Coulomb friction jumps at q̇ = 0: the trapezoid of the observer then sees a step, which
    is not what these properties are about.
    """
    rng = np.random.default_rng(seed)
    n = model.dof
    zero = np.zeros(n)
    model = model.with_friction(rng.uniform(0.0, 2.0, n), zero, zero)
    return model.with_armature(rng.uniform(0.0, 0.5, n))


@SETTINGS
@given(robots(max_joints=7), st.integers(0, 2**31 - 1))
def test_free_motion_gives_no_external_torque(model, seed):
    model = _viscous_and_armature(model, seed)
    t = np.arange(0.0, 0.5, 1.0 / RATE)
    q, qd, qdd = _motion(model.dof, seed, t)
    effort = dynamics.inverse_dynamics(model, q, qd, qdd)
    obs = MomentumObserver(model, 100.0)
    worst = max(np.abs(obs.update(*row)).max() for row in zip(t, q, qd, effort))
    scale = 1.0 + np.abs(effort).max()
    assert worst <= 1e-5 * scale, (worst, scale)


@SETTINGS
@given(robots(max_joints=7), st.integers(0, 2**31 - 1))
def test_a_constant_tip_wrench_is_recovered_as_minus_j_transpose_f(model, seed):
    model = _viscous_and_armature(model, seed)
    rng = np.random.default_rng(seed + 1)
    force, torque = rng.uniform(-20.0, 20.0, 3), rng.uniform(-2.0, 2.0, 3)
    gain = 200.0
    t = np.arange(0.0, 0.1, 1.0 / RATE)
    q, qd, qdd = _motion(model.dof, seed, t)
    effort = dynamics.inverse_dynamics(model, q, qd, qdd, contact=(force, torque))
    obs = MomentumObserver(model, gain)
    for row in zip(t, q, qd, effort):
        r = obs.update(*row)
    ext = -dynamics.contact_torques(model, q[-1], (force, torque))
    # 20/K after the start: e^-20 of the step is left; the lag of a moving arm is ~ τ̇_ext/K
    lag = np.abs(
        dynamics.contact_torques(model, q[-1], (force, torque))
        - dynamics.contact_torques(model, q[-2], (force, torque))
    ).max() * RATE / gain
    assert np.abs(r - ext).max() <= 2.0 * lag + 1e-6 * (1.0 + np.abs(effort).max())
