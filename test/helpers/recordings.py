"""Simulated identification data: a robot with other inertias than its prior, moving.

The effort is the library's inverse dynamics of :func:`true_robot` (checked against
Pinocchio and KDL elsewhere) plus Gaussian noise.
"""

import dataclasses

from newton_euler_ros import dynamics
from newton_euler_ros.identification import sources
import numpy as np


def fourier_motion(n, seconds, rate=1000.0, seed=0):
    """``t, q, qd, qdd``: five harmonics of 0.1 Hz per joint (a rich enough motion that every
    base parameter of the shipped arms is excited), ``t = k / rate`` (exact in ns stamps)."""
    t = np.arange(1, int(round(seconds * rate)) + 1) / rate
    rng = np.random.default_rng(seed)
    w = 2.0 * np.pi * 0.1 * np.arange(1, 6)
    a, b = rng.uniform(-0.3, 0.3, (2, 5, n))
    s, c = np.sin(np.outer(t, w)), np.cos(np.outer(t, w))
    return t, s @ a + c @ b, (c * w) @ a - (s * w) @ b, -(s * w**2) @ a - (c * w**2) @ b


def true_robot(prior, seed=0):
    """The robot behind the data: masses and inertias scaled by up to ±30 %, armature,
    viscous and Coulomb friction (static level = Coulomb level, the regressor's law)."""
    rng = np.random.default_rng(seed)
    joints = tuple(
        j.replace(
            mass=j.mass * rng.uniform(0.7, 1.3),
            inertia=np.asarray(j.inertia) * rng.uniform(0.7, 1.3),
        )
        for j in prior.joints
    )
    n = prior.dof
    coulomb = rng.uniform(0.1, 0.5, n)
    return (
        dataclasses.replace(prior, joints=joints)
        .with_armature(rng.uniform(0.05, 0.2, n))
        .with_friction(viscous=rng.uniform(0.1, 0.5, n), coulomb=coulomb, static=coulomb)
    )


def measured_effort(truth, q, qd, qdd, noise, seed=2):
    tau = dynamics.inverse_dynamics(truth, q, qd, qdd)
    return tau + np.random.default_rng(seed).normal(0.0, noise, tau.shape)


def write_simulated_csv(path, prior, seconds=3.0, noise=0.05, derivatives=True):
    """A CSV of :func:`fourier_motion` and its measured effort; returns the true robot."""
    truth = true_robot(prior)
    t, q, qd, qdd = fourier_motion(prior.dof, seconds)
    tau = measured_effort(truth, q, qd, qdd, noise)
    sources.write_samples_csv(
        path,
        prior.joint_names,
        t,
        q,
        tau,
        qd=qd if derivatives else None,
        qdd=qdd if derivatives else None,
    )
    return truth
