"""
Excitation trajectories: finite Fourier series that make the base regressor well conditioned.

Joint j follows (Swevers, Ganseman, Tükel, De Schutter & Van Brussel 1997)

    q_j(t) = q0_j + s_j Σ_l [a_jl/(ω l) sin(ω l t) − b_jl/(ω l) cos(ω l t)],  ω = 2π f

with ``H`` harmonics of the base frequency ``f``. Rest at both ends (``q̇ = q̈ = 0`` at ``t = 0``
and ``t = duration``) is four linear conditions on each joint's ``(a, b)``, so the coefficients
are a basis of their null space times free parameters; ``q0`` is the middle of the position
range, and the scale ``s_j`` of each joint is the largest that keeps position, velocity and
acceleration inside the limits on a dense time grid. The free parameters minimise
``log cond(Y_b)`` of the base regressor stacked over the trajectory (L-BFGS from ``starts``
random initial points; the best is kept). doc/equations.md §11.7.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._optional import optional
from .base import base_parameters
from ..model import RobotModel

__all__ = ['ExcitationTrajectory', 'excitation_trajectory', 'urdf_limits']

#: the limits are used up to this fraction (room for tracking error on the robot)
LIMIT_MARGIN = 0.95
#: samples per second of the grid the condition number is evaluated on during the search
SEARCH_RATE = 10.0
#: samples per second of the grid the limits are enforced on (the final trajectory)
CHECK_RATE = 1000.0


@dataclass(frozen=True, eq=False)
class ExcitationTrajectory:
    """
    A finite Fourier series per joint; :meth:`sample` evaluates it.

    ``a``, ``b``: (n, H) velocity coefficients (scaled into the limits); ``q0``: (n,)
    offsets; ``condition_number``: ``cond(Y_b)`` stacked over the trajectory sampled at 10 Hz.
    """

    a: np.ndarray
    b: np.ndarray
    q0: np.ndarray
    base_frequency: float
    duration: float
    condition_number: float

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qd, qdd)`` of shape (N, n) at times ``t`` (N,) [s]."""
        return _evaluate(self.a, self.b, self.q0, self.base_frequency, np.asarray(t, float))

    def times(self, rate: float) -> np.ndarray:
        """Sample times ``0 .. duration`` at ``rate`` [Hz] (both ends included)."""
        return np.linspace(0.0, self.duration, int(round(self.duration * rate)) + 1)


def _evaluate(a, b, q0, f, t):
    w = 2.0 * np.pi * f
    lw = w * np.arange(1, a.shape[1] + 1)  # (H,)
    ph = np.outer(t, lw)  # (N, H)
    sin, cos = np.sin(ph), np.cos(ph)
    q = q0 + (sin / lw) @ a.T - (cos / lw) @ b.T
    qd = cos @ a.T + sin @ b.T
    qdd = -(sin * lw) @ a.T + (cos * lw) @ b.T
    return q, qd, qdd


def _rest_basis(harmonics: int, f: float, duration: float) -> np.ndarray:
    """Null space (2H, k) of ``q̇ = q̈ = 0`` at ``t = 0`` and ``t = duration`` for ``[a; b]``."""
    lw = 2.0 * np.pi * f * np.arange(1, harmonics + 1)
    rows = []
    for t in (0.0, duration):
        c, s = np.cos(lw * t), np.sin(lw * t)
        rows.append(np.concatenate([c, s]))  # q̇(t)
        rows.append(np.concatenate([-s * lw, c * lw]))  # q̈(t)
    _, sv, vt = np.linalg.svd(np.array(rows))
    rank = int(np.sum(sv > 1e-9 * sv[0]))
    return vt[rank:].T


def _limits(value, n: int, name: str, default) -> np.ndarray:
    if isinstance(value, (list, tuple)) and any(v is None for v in value):  # per-joint default
        value = [default if v is None else v for v in value]
    v = np.asarray(default if value is None else value, dtype=float)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if name == 'q_limits':
        v = np.broadcast_to(v, (n, 2)) if v.shape == (2,) else v
        if v.shape != (n, 2) or np.any(v[:, 1] <= v[:, 0]):
            raise ValueError(f'q_limits: expected ({n}, 2) [lower, upper] with lower < upper')
    elif v.shape != (n,) or np.any(v <= 0.0):
        raise ValueError(f'{name}: expected {n} values > 0')
    if not np.isfinite(v).all():
        raise ValueError(f'{name}: non-finite value')
    return np.array(v)


def urdf_limits(urdf_xml: str, model: RobotModel) -> dict:
    """
    Read the limits of ``model``'s joints from a URDF.

    ``q_limits``/``qd_limits`` of ``model``'s joints from the URDF's ``<limit>`` tags, as
    keywords of :func:`excitation_trajectory`: ``lower``/``upper`` (``None`` for a continuous
    joint or a joint without them) and ``velocity`` (``None`` when 0 or missing). A URDF has no
    acceleration limit. The joint coordinate of the model is the URDF's (the model turns
    ``Ẑ`` onto ``<axis>``), so the limits carry over unchanged.
    """
    from ..urdf import parse_urdf

    robot, _ = parse_urdf(urdf_xml)
    by_name = {j.name: j for j in robot.joints}
    q_limits, qd_limits = [], []
    for name in model.joint_names:
        joint = by_name.get(name)
        limit = joint.limit if joint is not None else None
        bounded = (
            joint is not None
            and joint.type != 'continuous'
            and limit is not None
            and limit.lower is not None
            and limit.upper is not None
            and limit.upper > limit.lower
        )
        q_limits.append([float(limit.lower), float(limit.upper)] if bounded else None)
        velocity = float(limit.velocity) if limit is not None and limit.velocity else 0.0
        qd_limits.append(velocity if velocity > 0.0 else None)
    return {'q_limits': q_limits, 'qd_limits': qd_limits}


def stacked_condition(base, q, qd, qdd) -> float:
    """
    Return the condition number of the base regressor stacked over the states.

    ``cond(Y_b)`` stacked over the states, from the eigenvalues of ``Y_bᵀ Y_b`` (1.3 ms
    for the Panda over 201 states, against 36 ms for the singular values).
    """
    y = base.regressor(q, qd, qdd).reshape(-1, base.size)
    ev = np.linalg.eigvalsh(y.T @ y)
    return float(np.sqrt(ev[-1] / ev[0])) if ev[0] > 0.0 else float('inf')


class _Problem:
    """The scaled trajectory of free parameters ``x`` and its condition number."""

    def __init__(self, model, basis, harmonics, f, duration, limits, base):
        self.model, self.basis, self.h, self.f = model, basis, harmonics, f
        self.duration = duration
        self.q_lim, self.qd_lim, self.qdd_lim = limits
        self.q0 = self.q_lim.mean(axis=1)
        self.base = base
        self.search_t = np.linspace(0.0, duration, int(duration * SEARCH_RATE) + 1)
        self.check_t = np.linspace(0.0, duration, int(duration * CHECK_RATE) + 1)

    def coefficients(self, x, t):
        n = self.model.dof
        ab = (self.basis @ x.reshape(n, -1).T).T  # (n, 2H)
        a, b = ab[:, :self.h], ab[:, self.h:]
        q, qd, qdd = _evaluate(a, b, np.zeros(n), self.f, t)
        half = 0.5 * (self.q_lim[:, 1] - self.q_lim[:, 0])
        peak = np.maximum.reduce(
            [
                np.abs(q).max(axis=0) / half,
                np.abs(qd).max(axis=0) / self.qd_lim,
                np.abs(qdd).max(axis=0) / self.qdd_lim,
            ]
        )
        s = LIMIT_MARGIN / np.maximum(peak, 1e-12)
        return a * s[:, None], b * s[:, None]

    def cost(self, x) -> float:
        """``log cond(Y_b)`` over the search grid of the trajectory of ``x``."""
        a, b = self.coefficients(x, self.search_t)
        q, qd, qdd = _evaluate(a, b, self.q0, self.f, self.search_t)
        return float(np.log(stacked_condition(self.base, q, qd, qdd)))


#: bounds checked before anything is allocated: the check evaluates (duration × CHECK_RATE,
#: harmonics) arrays, 1e6 harmonics asked for 29 TiB; an identification recording is minutes
#: long and excited by 5 to 20 harmonics. MAX_GRID: 400 MB per such array
MAX_DURATION = 3600.0
MAX_HARMONICS = 100
MAX_GRID = 50_000_000


def excitation_trajectory(
    model: RobotModel,
    *,
    duration: float = 10.0,
    harmonics: int = 5,
    base_frequency: float | None = None,
    q_limits=None,
    qd_limits=None,
    qdd_limits=None,
    seed: int = 0,
    starts: int = 2,
    iterations: int = 60,
    friction: bool = True,
    armature: bool = True,
) -> ExcitationTrajectory:
    """
    Build an excitation trajectory for ``model`` (see the module docstring).

    ``base_frequency`` [Hz] defaults to ``1/duration`` (one period). Limits: ``q_limits``
    (n, 2) [rad | m] (default ±π/2 around 0), ``qd_limits`` (n,) (default 1), ``qdd_limits``
    (n,) (default 5); a scalar applies to every joint, ``None`` in a list gives that joint the
    default (:func:`urdf_limits` reads them from a URDF). ``condition_number`` is
    ``cond(Y_b)`` over the search grid (10 Hz) of the final trajectory.
    """
    minimize = optional('scipy.optimize').minimize

    n = model.dof
    if not (0.0 < duration <= MAX_DURATION):
        raise ValueError(f'duration: expected 0 < duration <= {MAX_DURATION:g} s, got {duration}')
    if not (3 <= harmonics <= MAX_HARMONICS):
        raise ValueError(
            f'harmonics: expected 3 (rest at both ends) to {MAX_HARMONICS}, got {harmonics}'
        )
    if duration * CHECK_RATE * harmonics > MAX_GRID:
        raise ValueError(
            f'duration {duration:g} s with {harmonics} harmonics: more than {MAX_GRID:.0e} '
            f'values per check array ({CHECK_RATE:g} Hz); shorten it or use fewer harmonics'
        )
    f = 1.0 / duration if base_frequency is None else float(base_frequency)
    limits = (
        _limits(q_limits, n, 'q_limits', [-np.pi / 2, np.pi / 2]),
        _limits(qd_limits, n, 'qd_limits', 1.0),
        _limits(qdd_limits, n, 'qdd_limits', 5.0),
    )
    basis = _rest_basis(harmonics, f, duration)
    base = base_parameters(model, friction=friction, armature=armature)
    problem = _Problem(model, basis, harmonics, f, duration, limits, base)
    rng = np.random.default_rng(seed)
    best = None
    for _ in range(starts):
        x0 = rng.normal(size=n * basis.shape[1])
        res = minimize(problem.cost, x0, method='L-BFGS-B', options={'maxiter': iterations})
        if best is None or res.fun < best.fun:
            best = res
    a, b = problem.coefficients(best.x, problem.check_t)
    final = ExcitationTrajectory(a, b, problem.q0, f, duration, 0.0)
    cond = stacked_condition(base, *final.sample(problem.search_t))
    return ExcitationTrajectory(a, b, problem.q0, f, duration, cond)
