"""
Excitation trajectories: finite Fourier series that make the base regressor well conditioned.

Joint j follows (Swevers, Ganseman, Tükel, De Schutter & Van Brussel 1997)

    q_j(t) = q0_j + s_j Σ_l [a_jl/(ω l) sin(ω l t) − b_jl/(ω l) cos(ω l t)],  ω = 2π f

with ``H`` harmonics of the base frequency ``f``. Rest at both ends (``q̇ = q̈ = 0`` at ``t = 0``
and ``t = duration``) is four linear conditions on each joint's ``(a, b)``, so the coefficients
are a basis of their null space times free parameters; ``q0`` is the middle of the position
range, and the scale ``s_j`` of each joint is the largest that keeps position, velocity and
acceleration inside the limits on a dense time grid. The free parameters minimise
``log cond(Y_b)`` of the base regressor stacked over the trajectory on a design grid of 20
samples per period of the highest harmonic (at least 101: 10 Hz for the default 10 s), whatever
rate the trajectory is sampled at afterwards: L-BFGS from ``starts`` random initial points, the
best is kept, with the gradient from forward differences of the regressor in the states (one
batch call) and a line search on the cost alone. doc/equations.md §11.7.
"""

from __future__ import annotations

from dataclasses import dataclass
import time

import numpy as np

from ._optional import optional
from .base import base_parameters
from .regressor import regressor
from ..model import RobotModel

__all__ = ['ExcitationTrajectory', 'excitation_trajectory', 'progress_printer', 'urdf_limits']

#: the limits are used up to this fraction (room for tracking error on the robot)
LIMIT_MARGIN = 0.95
#: samples per second of the default design grid (10 s, 5 harmonics: 101 samples)
SEARCH_RATE = 10.0
#: samples per second of the grid the limits are enforced on (the final trajectory)
CHECK_RATE = 1000.0
#: samples per period of the highest harmonic on the grid the condition number is minimised
#: on: the default 10 s design (5 harmonics of 0.1 Hz) gets the 10 Hz grid it always had
DESIGN_SAMPLES_PER_PERIOD = 20
#: the design grid has at least this many samples (the default design's 10 s at 10 Hz) and
#: at most MAX (a search step then costs 20 times the default's)
MIN_DESIGN_SAMPLES = 101
MAX_DESIGN_SAMPLES = 2001
#: the scale of each joint is found on a grid this many times denser than the design grid
#: (a peak between its samples is underestimated by at most 1 − cos(π / 200) ≈ 1e-4)
PEAK_SAMPLES_FACTOR = 10
#: forward-difference step of the regressor in q [rad | m], q̇, q̈
STATE_STEP = 1e-6
#: the search's smooth peak: this norm of the uses of the limits (see ``_Problem._scale``)
PEAK_SQUARINGS = 5
PEAK_POWER = 2 ** PEAK_SQUARINGS
#: the search: L-BFGS memory, sufficient-decrease factor, smallest step, flat gradient
MEMORY = 10
ARMIJO = 1e-4
MIN_STEP = 1e-8
GRADIENT_TOLERANCE = 1e-12
#: states per regressor call of the gradient (21 MB of regressor for the Panda)
STEP_BATCH = 4096
#: rows·columns² of one block of ``Y_bᵀ Y_b`` (below OpenBLAS's threading threshold 2^18)
GRAM_BLOCK = 1 << 17


@dataclass(frozen=True, eq=False)
class ExcitationTrajectory:
    """
    A finite Fourier series per joint; :meth:`sample` evaluates it.

    ``a``, ``b``: (n, H) velocity coefficients (scaled into the limits); ``q0``: (n,)
    offsets; ``condition_number``: ``cond(Y_b)`` stacked over the trajectory on its design grid
    (:func:`design_grid_size` samples; 10 Hz for the default 10 s).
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
    ev = np.linalg.eigvalsh(_gram(y))
    return float(np.sqrt(ev[-1] / ev[0])) if ev[0] > 0.0 else float('inf')


def _gram(y: np.ndarray) -> np.ndarray:
    """
    ``yᵀ y``, summed over blocks of rows small enough for BLAS to run them on one thread.

    OpenBLAS splits a (707, 62) product over every core; on a loaded 2-core machine its
    threads wait for each other: 20-97 ms, against 1.0 ms for the blocks (measured). The
    search forms this product once per step.
    """
    width = y.shape[1]
    rows = max(1, GRAM_BLOCK // max(1, width * width))
    out = np.zeros((width, width))
    for start in range(0, y.shape[0], rows):
        block = y[start:start + rows]
        out += block.T @ block
    return out


def design_grid_size(harmonics: int, base_frequency: float, duration: float) -> int:
    """
    Return the number of samples of the grid the condition number is minimised on.

    ``DESIGN_SAMPLES_PER_PERIOD`` samples per period of the highest harmonic, at least
    ``MIN_DESIGN_SAMPLES`` (the 10 Hz grid of the default 10 s design) and at most
    ``MAX_DESIGN_SAMPLES`` (fewer per period beyond 100 periods of the highest harmonic).
    The rate the trajectory is sampled at afterwards plays no part: the stacked condition
    number of a band-limited trajectory changes little once the grid is well above the
    highest harmonic's Nyquist rate (doc/equations.md §11.7 quotes the measured change).
    """
    periods = harmonics * base_frequency * duration
    wanted = int(np.ceil(min(DESIGN_SAMPLES_PER_PERIOD * periods, MAX_DESIGN_SAMPLES))) + 1
    return min(max(MIN_DESIGN_SAMPLES, wanted), MAX_DESIGN_SAMPLES)


class _Problem:
    """
    The scaled trajectory of free parameters ``x`` and its ``log cond(Y_b)`` with gradient.

    ``x`` holds ``k`` free parameters per joint; joint j's unscaled trajectory is linear in
    them (``u = Ψ x_j`` on a grid, ``Ψ`` the Fourier terms times the rest basis) and its scale
    ``s_j = margin / peak_j(x_j)`` makes the largest use of its limits the margin.
    """

    def __init__(self, model, basis, harmonics, f, duration, limits, base, samples):
        self.model, self.basis, self.h, self.f = model, basis, harmonics, f
        self.duration = duration
        self.q_lim, self.qd_lim, self.qdd_lim = limits
        self.q0 = self.q_lim.mean(axis=1)
        self.base = base
        self.search_t = np.linspace(0.0, duration, samples)
        self.check_t = np.linspace(0.0, duration, int(duration * CHECK_RATE) + 1)
        peak_t = np.linspace(0.0, duration, PEAK_SAMPLES_FACTOR * (samples - 1) + 1)
        self.terms = self._terms(self.search_t)  # (3, N, k): q, qd, qdd per unit of x_j
        self.peak_terms = self._terms(peak_t)
        half = 0.5 * (self.q_lim[:, 1] - self.q_lim[:, 0])
        self.reach = np.stack([half, self.qd_lim, self.qdd_lim])  # (3, n)

    def _terms(self, t) -> np.ndarray:
        lw = 2.0 * np.pi * self.f * np.arange(1, self.h + 1)
        sin, cos = np.sin(np.outer(t, lw)), np.cos(np.outer(t, lw))
        fourier = (
            np.hstack([sin / lw, -cos / lw]),
            np.hstack([cos, sin]),
            np.hstack([-sin * lw, cos * lw]),
        )
        return np.stack([phi @ self.basis for phi in fourier])

    def _scale(self, x, gradient: bool = True):
        """
        Per joint: the scale ``margin / peak`` and ``∂peak/∂x_j`` (n, k).

        The search's peak is the ``PEAK_POWER``-norm of the uses of the limits over the peak
        grid, a smooth stand-in for their maximum (larger by at most the count of samples
        near the maximum to the power ``1 / PEAK_POWER``): with the maximum itself the
        search stalls at kinks where two peaks are equal. The final trajectory is scaled
        with the maximum (:meth:`coefficients`).
        """
        xs = x.reshape(self.model.dof, -1).T  # (k, n)
        signed = self.peak_terms @ xs / self.reach[:, None, :]  # (3, Np, n)
        top = np.maximum(np.abs(signed).max(axis=(0, 1)), 1e-300)
        ratio = np.abs(signed) / top
        high = ratio
        # ratio ** PEAK_POWER as 5 products, and no gradient at trial points: 0.7 ms a call
        # against 4 ms with ** (measured)
        for _ in range(PEAK_SQUARINGS):
            high = high * high
        power = high.sum(axis=(0, 1))  # ≥ 1
        peak = top * power ** (1.0 / PEAK_POWER)
        if not gradient:
            return LIMIT_MARGIN / peak, None, xs
        # ∂peak/∂|use| = (ratio / (power^(1/p)))^(p - 1)
        weight = high / np.maximum(ratio, 1e-300) / power ** (1.0 - 1.0 / PEAK_POWER)
        d_use = weight * np.sign(signed) / self.reach[:, None, :]
        d_peak = np.einsum('qtn,qtk->nk', d_use, self.peak_terms)
        return LIMIT_MARGIN / peak, d_peak, xs

    def coefficients(self, x, t):
        """Return ``(a, b)`` (n, H) of ``x``'s trajectory, scaled into the limits on grid ``t``."""
        n = self.model.dof
        ab = (self.basis @ x.reshape(n, -1).T).T  # (n, 2H)
        a, b = ab[:, :self.h], ab[:, self.h:]
        q, qd, qdd = _evaluate(a, b, np.zeros(n), self.f, t)
        peak = np.maximum.reduce(
            [
                np.abs(q).max(axis=0) / self.reach[0],
                np.abs(qd).max(axis=0) / self.qd_lim,
                np.abs(qdd).max(axis=0) / self.qdd_lim,
            ]
        )
        s = LIMIT_MARGIN / np.maximum(peak, 1e-12)
        return a * s[:, None], b * s[:, None]

    def cost(self, x) -> float:
        """``log cond(Y_b)`` over the search grid of the trajectory of ``x``."""
        return self.cost_and_gradient(x, gradient=False)[0]

    def cost_and_gradient(self, x, gradient: bool = True):
        """``(log cond(Y_b), ∂/∂x)`` over the search grid (``None`` for ``gradient=False``)."""
        scale, d_peak, xs = self._scale(x, gradient)
        unit = self.terms @ xs  # (3, N, n): unscaled q, qd, qdd
        states = unit * scale
        states[0] += self.q0
        if not gradient:
            y = self.base.regressor(*states).reshape(-1, self.base.size)
            ev = np.linalg.eigvalsh(_gram(y))
            return float(0.5 * np.log(ev[-1] / ev[0])) if ev[0] > 0.0 else np.inf, None
        cost, d_state = self._state_derivative(states)
        if d_state is None:
            return cost, np.zeros_like(x)
        return cost, self._chain(d_state, unit, scale, d_peak)

    def _state_derivative(self, states):
        """
        ``log cond(Y_b)`` and its derivative (3, N, n) in the states of the grid.

        ``∂ log cond / ∂Y_b = (Y_b v vᵀ)/λ_max − (Y_b v vᵀ)/λ_min`` for the extreme eigenpairs
        of ``Y_bᵀ Y_b``, so only ``Y v`` is needed at each forward step in each joint's q, q̇,
        q̈ (``Y`` is linear in ``q̈`` and quadratic in ``q̇``: those differences are exact up
        to the Coulomb column). The 3n + 1 state sets go to the regressor in batches of at
        most ``STEP_BATCH`` states: for the Panda over 101 samples, one call of 15 ms, against
        57 calls of 2 ms each for differences in ``x`` (measured).
        """
        n, samples = self.model.dof, states.shape[1]
        per_call = max(1, STEP_BATCH // samples)
        d_state = np.empty((3 * n, samples))
        pair = None
        for first in range(0, 3 * n + 1, per_call):
            sets = np.arange(first, min(first + per_call, 3 * n + 1))
            y = regressor(self.model, *self._stepped(states, sets))  # (sets·N, n, 13 n)
            if pair is None:
                y_b = y[:samples][..., self.base.independent].reshape(-1, self.base.size)
                ev, vec = optional('scipy.linalg').eigh(_gram(y_b), driver='ev')
                if not ev[0] > 0.0:
                    return np.inf, None
                pair = np.zeros((2, y.shape[-1]))  # rows: contiguous inner loops, 1.2 ms
                pair[:, self.base.independent] = vec[:, [-1, 0]].T  # against 8 ms as columns
                weight = np.array([1.0 / ev[-1], -1.0 / ev[0]])
            yv = np.einsum('rk,ck->rc', y.reshape(-1, y.shape[-1]), pair)
            yv = yv.reshape(sets.size, samples, n, 2)
            if first == 0:
                at_states, yv, sets = yv[0], yv[1:], sets[1:]
            d_yv = (yv - at_states) / STATE_STEP
            d_state[sets - 1] = np.einsum('tic,mtic,c->mt', at_states, d_yv, weight)
        d_state = d_state.reshape(3, n, samples).transpose(0, 2, 1)  # like states
        return float(0.5 * np.log(ev[-1] / ev[0])), d_state

    def _stepped(self, states, sets):
        """Return the states (3, sets·N, n) of ``sets``: 0 unchanged, 1 + quantity·n + joint."""
        n = self.model.dof
        batch = np.repeat(states[:, None], sets.size, axis=1)  # (3, sets, N, n)
        for row, m in enumerate(sets):
            if m > 0:
                quantity, joint = divmod(int(m) - 1, n)
                batch[quantity, row, :, joint] += STATE_STEP
        return batch.reshape(3, -1, n)

    def _chain(self, d_state, unit, scale, d_peak):
        """``∂/∂x`` from ``∂/∂(q, q̇, q̈)`` on the grid through the scale and the series."""
        # states = s_j · unit: the direct part, then the scale's (s_j = margin / peak_j)
        direct = np.einsum('qtk,qtn->kn', self.terms, d_state) * scale
        through_scale = np.einsum('qtn,qtn->n', d_state, unit)
        d_scale = -(scale * scale / LIMIT_MARGIN)[:, None] * d_peak
        return (direct.T + through_scale[:, None] * d_scale).reshape(-1)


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
    design_samples: int | None = None,
    progress=None,
) -> ExcitationTrajectory:
    """
    Build an excitation trajectory for ``model`` (see the module docstring).

    ``base_frequency`` [Hz] defaults to ``1/duration`` (one period). Limits: ``q_limits``
    (n, 2) [rad | m] (default ±π/2 around 0), ``qd_limits`` (n,) (default 1), ``qdd_limits``
    (n,) (default 5); a scalar applies to every joint, ``None`` in a list gives that joint the
    default (:func:`urdf_limits` reads them from a URDF); they hold on a 1 kHz grid.
    ``design_samples``: samples of the grid ``cond(Y_b)`` is minimised on (default
    :func:`design_grid_size`, 101 for the default 10 s: 10 Hz); ``condition_number`` is
    ``cond(Y_b)`` over that grid of the final trajectory. ``progress(step, steps, cond)``, if
    given, is called after each step of the search (``steps = starts · iterations``) with the
    best condition number so far, and once at the end with ``step == steps``.
    """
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
    if design_samples is None:
        design_samples = design_grid_size(harmonics, f, duration)
    if not (2 <= int(design_samples) <= 10 * MAX_DESIGN_SAMPLES):
        raise ValueError(
            f'design_samples: expected 2 to {10 * MAX_DESIGN_SAMPLES}, got {design_samples}'
        )
    basis = _rest_basis(harmonics, f, duration)
    base = base_parameters(model, friction=friction, armature=armature)
    problem = _Problem(model, basis, harmonics, f, duration, limits, base, int(design_samples))
    best = _search(problem, np.random.default_rng(seed), starts, iterations, progress)
    a, b = problem.coefficients(best, problem.check_t)
    final = ExcitationTrajectory(a, b, problem.q0, f, duration, 0.0)
    cond = stacked_condition(base, *final.sample(problem.search_t))
    if progress is not None:
        progress(starts * iterations, starts * iterations, cond)
    return ExcitationTrajectory(a, b, problem.q0, f, duration, cond)


def progress_printer(stream, *, start: float | None = None, after: float = 2.0,
                     every: float = 1.0, clock=time.monotonic):
    """
    Return a ``progress`` callback for :func:`excitation_trajectory` that writes to ``stream``.

    Silent until ``after`` seconds have passed since ``start`` (a ``clock()`` reading;
    default: now), then one line at most every ``every`` seconds and one at the end.
    """
    begin = clock() if start is None else start
    last = [None]

    def report(step: int, steps: int, condition_number: float) -> None:
        now = clock()
        if now - begin < after:
            return
        if step < steps and last[0] is not None and now - last[0] < every:
            return
        last[0] = now
        print(
            f'excitation: step {step}/{steps}, condition number {condition_number:.4g} '
            f'({now - begin:.1f} s)',
            file=stream,
            flush=True,
        )

    return report


def _search(problem, rng, starts: int, iterations: int, progress):
    """Descend from ``starts`` random points, ``iterations`` steps each: the best ``x``."""
    size = problem.model.dof * problem.basis.shape[1]
    best_x, best_cost = None, np.inf
    for start in range(starts):
        def report(step, cost, done=start * iterations):
            if progress is not None:
                progress(done + step, starts * iterations, float(np.exp(min(best_cost, cost))))

        x, cost = _descend(problem, rng.normal(size=size), iterations, report)
        if best_x is None or cost < best_cost:
            best_x, best_cost = x, cost
    return best_x


def _descend(problem, x, iterations: int, report):
    """
    L-BFGS on ``log cond``, with a backtracking line search on the cost alone.

    A trial point costs one regressor call over the grid (0.7 ms for the Panda over 101
    samples), the gradient 3n + 1 of them (15 ms): scipy's L-BFGS-B asks for both at every
    trial point, 4.5 of them per step on this objective (its scaling into the limits has
    kinks), so that the default design took 9.5 s with it against 3 s here (measured).
    """
    cost = problem.cost(x)
    if iterations <= 0:
        return x, cost
    cost, grad = problem.cost_and_gradient(x)
    memory: list = []  # (s, y, 1 / sᵀy) of the last MEMORY accepted steps
    for step in range(1, iterations + 1):
        direction = -_inverse_hessian_times(grad, memory)
        slope = float(grad @ direction)
        if not slope < 0.0:  # not a descent direction (a kink): start the memory again
            memory.clear()
            direction, slope = -grad, -float(grad @ grad)
        if slope > -GRADIENT_TOLERANCE:
            break
        length = 1.0 if memory else 1.0 / np.sqrt(-slope)
        while True:
            trial = x + length * direction
            trial_cost = problem.cost(trial)
            if trial_cost <= cost + ARMIJO * length * slope or length < MIN_STEP:
                break
            length = _backtrack(length, slope, trial_cost - cost)
        if not trial_cost < cost:
            if not memory:
                break
            memory.clear()  # the curvature pairs misled (a kink): a steepest step next
            continue
        trial_cost, trial_grad = problem.cost_and_gradient(trial)
        change, grad_change = trial - x, trial_grad - grad
        curvature = float(change @ grad_change)
        if curvature > 1e-12 * float(grad_change @ grad_change):
            memory = (memory + [(change, grad_change, 1.0 / curvature)])[-MEMORY:]
        x, cost, grad = trial, trial_cost, trial_grad
        report(step, cost)
    return x, cost


def _backtrack(length: float, slope: float, rise: float) -> float:
    """Return the minimum of the parabola through cost, slope and trial (10-50 % of it)."""
    if not np.isfinite(rise):
        return 0.1 * length
    curvature = rise - slope * length
    best = -slope * length * length / (2.0 * curvature) if curvature > 0.0 else 0.5 * length
    return float(np.clip(best, 0.1 * length, 0.5 * length))


def _inverse_hessian_times(grad, memory):
    """Return ``H g`` for the memory ``[(s, y, 1 / sᵀy)]`` (the L-BFGS two-loop recursion)."""
    q = grad.copy()
    alphas = []
    for s, y, rho in reversed(memory):
        alpha = rho * float(s @ q)
        q -= alpha * y
        alphas.append(alpha)
    if memory:
        s, y, rho = memory[-1]
        q *= 1.0 / (rho * float(y @ y))  # γ = sᵀy / yᵀy
    for (s, y, rho), alpha in zip(memory, reversed(alphas)):
        q += (alpha - rho * float(y @ q)) * s
    return q
