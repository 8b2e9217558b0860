"""Synthetic identification data: a "true" robot simulated with the library's forward dynamics.

The true robot is a prior with every link's mass, first moment and inertia perturbed (a
random factor per link in ``1 ± spread``, so each link stays a physical body), plus armature,
viscous and Coulomb friction (static = Coulomb). It tracks an excitation trajectory under a
PD law plus the PRIOR's feed-forward, integrated at 1 kHz with semi-implicit Euler; every
recorded ``(q, qd, qdd, τ)`` satisfies ``τ = inverse_dynamics(true, q, qd, qdd)`` to
round-off, because ``qdd`` is the forward dynamics' own output.
"""

from __future__ import annotations

from newton_euler_ros import dynamics
from newton_euler_ros.identification import Samples
import numpy as np


def perturbed(prior, *, spread=0.3, armature, viscous, coulomb, seed=0):
    """The "true" robot: per-link inertials scaled by a factor in ``1 ± spread`` (mass and
    inertia about the centre of mass independently), com moved by up to ``spread`` of its
    length, and the given armature and friction."""
    rng = np.random.default_rng(seed)
    joints = []
    for j in prior.joints:
        fm, fi, fc = 1.0 + spread * rng.uniform(-1.0, 1.0, 3)
        joints.append(j.replace(mass=j.mass * fm, com=j.com * fc, inertia=j.inertia * fi))
    true = type(prior)(
        joints=tuple(joints),
        name=prior.name,
        tool_rotation=prior.tool_rotation,
        tool_translation=prior.tool_translation,
        gravity=prior.gravity,
        payload=prior.payload,
    )
    true = true.with_armature(armature)
    return true.with_friction(viscous=viscous, coulomb=coulomb, static=coulomb)


def simulate(true, prior, trajectory, *, rate=1000.0, kp=400.0, kd=40.0):
    """Track ``trajectory`` (an ExcitationTrajectory) with ``true``; Samples at ``rate``."""
    t = trajectory.times(rate)
    q_ref, qd_ref, qdd_ref = trajectory.sample(t)
    ff = dynamics.inverse_dynamics(prior, q_ref, qd_ref, qdd_ref)
    dt = 1.0 / rate
    q, qd = q_ref[0].copy(), qd_ref[0].copy()
    out_q, out_qd, out_qdd, out_tau = (np.empty_like(q_ref) for _ in range(4))
    for k in range(t.size):
        tau = ff[k] + kp * (q_ref[k] - q) + kd * (qd_ref[k] - qd)
        qdd = dynamics.forward_dynamics(true, q, qd, tau)
        out_q[k], out_qd[k], out_qdd[k], out_tau[k] = q, qd, qdd, tau
        qd = qd + dt * qdd
        q = q + dt * qd
    return Samples(t, out_q, out_qd, out_qdd, out_tau)
