"""
External joint torques and the tip wrench from measured joint effort.

:class:`MomentumObserver` is the generalized-momentum observer (De Luca and Mattone). With
``p = M(q) q̇`` and the dynamics ``M q̈ + C q̇ + G + F = τ_m + τ_ext`` (``τ_m``: the measured
effort), ``Ṁ = C + Cᵀ`` gives ``ṗ = τ_m + τ_ext + Cᵀ q̇ − G − F``; the residual

    r(t) = K [p(t) − p(t₀) − ∫ (τ_m + Cᵀ q̇ − G − F + r) ds]

obeys ``ṙ = K (τ_ext − r)``: a first-order low pass of the external torque with bandwidth
``K`` [1/s] per joint, without joint accelerations. :func:`external_wrench` turns ``r`` into
the wrench the end effector exerts on the environment (doc/effort.md).
"""

from __future__ import annotations

import math

import numpy as np

from . import _backend
from . import _kernels
from . import dynamics
from .model import ModelError
from .model import RobotModel

__all__ = [
    'MomentumObserver', 'external_wrench', 'observer_gain', 'tips_wrench', 'wrench_from_jacobian',
]

_NDARRAY = np.ndarray
#: no payload window for ``_kernels.observer_window_entry`` (a ring of another width)
_NO_WINDOW = np.zeros((0, 0))
_NO_GRAVITY = np.zeros(3)
_NO_RING = np.zeros(_kernels.RING_FIELDS, dtype=np.int64)
#: the named result of a step the kernel did not take (no JIT)
_NOT_STEPPED = _kernels.StepResult(_kernels.STEP_NOT_DONE, 0.0, 0.0, -1, 0.0)
#: names the entry's plain tuple: 0.46 us against 1.14 us for ``StepResult(*out)`` (measured
#: on a loaded machine)
_STEP_RESULT = tuple.__new__
#: the feedforward arguments of ``_kernels.observer_window_entry`` when it computes none
#: (``e`` = 0: no torques, no checks of them)
_NO_FEEDFORWARD = (
    0, _NO_GRAVITY, _NO_GRAVITY, _NO_GRAVITY, np.zeros(0), False, False, np.zeros(0),
    np.zeros(0), np.zeros(0, dtype=np.int64),
)


def observer_gain(model: RobotModel, gain) -> np.ndarray:
    """``gain`` (a scalar or one value per joint, each finite and > 0 [1/s]) as ``(n,)``."""
    if isinstance(gain, bool):
        raise ModelError('external_torque.gain', f'expected numbers, got {gain!r}')
    try:
        k = np.broadcast_to(np.asarray(gain, dtype=float), (model.dof,)).copy()
    except (TypeError, ValueError):
        raise ModelError(
            'external_torque.gain', f'expected a number or {model.dof} numbers, got {gain!r}'
        ) from None
    if not (np.isfinite(k).all() and (k > 0.0).all()):
        raise ModelError('external_torque.gain', f'every gain must be finite and > 0, got {gain}')
    return k


class MomentumObserver:
    """
    The generalized-momentum observer of one model (see the module docstring).

    ``update(t, q, qd, tau_measured)`` takes one sample (times in seconds, strictly
    increasing, any spacing) and returns ``r``. Between two samples ``ṗ`` is the secant
    ``(p_{k+1} − p_k) / h`` (exact for the integral of ``ṗ``) and ``β = τ_m + Cᵀ q̇ − G − F``
    the trapezoid mean of its two ends; with that input held over the interval, the filter
    ``ṙ = K (ṗ − β − r)`` is solved exactly:

        r_{k+1} = e^{−K h} r_k + (1 − e^{−K h}) [(p_{k+1} − p_k) / h − (β_k + β_{k+1}) / 2]

    so any sampling interval is stable, and the only error is the trapezoid's,
    ``−h² β̈ / 12`` (second order in the sampling interval; doc/effort.md has the figures).
    The first sample after construction or :meth:`reset` starts the integral (``r = 0``).
    """

    def __init__(self, model: RobotModel, gain):
        self.model = model
        self.gain = observer_gain(model, gain)
        # the node's per-message call (step_in_window), looked up once
        jit = _backend.compiled()
        self._entry = None if jit is None else jit.observer_window_entry
        self._pack = model.kernel_pack.data
        self._no_limits = np.zeros(model.dof)  # no collision thresholds: top ratio 0
        self.reset()

    def reset(self) -> None:
        """Forget the integral: the next sample starts it again with ``r = 0``."""
        # r, the last sample's p and β, the gains, its Jacobian: rows OBS_* of the kernels
        self._state = np.zeros((_kernels.OBS_ROWS, self.model.dof))
        self._state[_kernels.OBS_GAIN] = self.gain
        self.samples = 0
        #: time of the last accepted sample [s] (``None`` before the first)
        self.last_time: float | None = None
        self._q = None  # the last sample's q when its Jacobian is not computed yet

    @property
    def residual(self) -> np.ndarray:
        """``r`` after the last sample (a view: copy it to keep it)."""
        return self._state[_kernels.OBS_R]

    @property
    def started(self) -> bool:
        """Tell whether a sample started the integral."""
        return self.last_time is not None

    @property
    def jacobian(self) -> np.ndarray:
        """
        Tool-frame Jacobian (6 × n) at the last sample's ``q``, for :func:`wrench_from_jacobian`.

        The compiled update computes it with ``p``, ``β`` and ``M`` (same frames); the plain
        path on first use.
        """
        jacobian = self._state[_kernels.OBS_JACOBIAN:]
        if self._q is not None:
            # the first tip's on a tree, as the compiled update's (its ~/external_wrench)
            model = self.model
            jacobian[:] = dynamics.jacobian(model, self._q, frame='tool', tip=model.tips[0])
            self._q = None
        return jacobian

    def momentum_terms(self, q, qd, tau_measured) -> tuple[np.ndarray, np.ndarray]:
        """``(p, β)`` of one sample: ``p = M q̇``, ``β = τ_m + Cᵀ q̇ − G − F``."""
        model = self.model
        q, qd, tau = self._sample(q, qd, tau_measured)
        n = model.dof
        p, beta = [0.0] * n, [0.0] * n
        gravity = dynamics.gravity_torques(model, q)  # checks q (ValueError naming it) first
        _kernels.momentum_terms(
            model.kernel_rows(),
            qd.tolist(),
            dynamics.frames(model, q).tolist(),
            gravity.tolist(),
            self._minus_friction(qd, tau).tolist(),
            p,
            beta,
        )
        return np.array(p), np.array(beta)

    def _minus_friction(self, qd, tau):
        if self.model.kernel_pack.has_friction:
            return tau - dynamics.friction_of(self.model, qd, None)  # F(q̇), inputs checked
        return tau

    def _sample(self, q, qd, tau):
        """
        Return the sample as float arrays of shape (n,); ``ValueError`` naming the argument.

        Only ``tau`` is checked for finite values here: the dynamics functions check ``q`` and
        ``qd`` themselves (their compiled entries; a full ``dynamics.checked_state`` costs 10 us).
        """
        out = [np.asarray(x, dtype=float) for x in (q, qd, tau)]
        n = self.model.dof
        if out[0].shape == out[1].shape == out[2].shape == (n,) and math.isfinite(out[2].sum()):
            return out
        for name, a in zip(('q', 'qd', 'tau_measured'), out):
            dynamics.checked_array(self.model, name, a, batch_ok=False)  # names the joint or shape
        raise ValueError('tau_measured: overflow')

    def update(self, t: float, q, qd, tau_measured) -> np.ndarray:
        """
        One sample at time ``t`` [s]; returns ``r`` (an estimate of ``τ_ext``, model order).

        Raises ``ValueError`` for a time that does not increase, wrong shapes or non-finite values
        (nothing changes then).
        """
        h = self._interval(t)
        if not self._compiled_update(q, qd, tau_measured, h):
            self._plain_update(q, qd, tau_measured, h)
        self.last_time = float(t)
        self.samples += 1
        return self._state[_kernels.OBS_R].copy()

    def update_with_wrench(self, t: float, q, qd, tau_measured, damping: float):
        """
        Run :meth:`update`; return ``(r, wrench)``, the wrench from :func:`wrench_from_jacobian`.

        With the JIT and ``damping > 0`` one compiled call does both (the node's per-message
        path: 3.9 us against 5.2 us for the two calls, and one cold call fewer).
        """
        r, wrench, _ = self.update_with_terms(t, q, qd, tau_measured, damping, None)
        return r, wrench

    def update_with_terms(
        self, t: float, q, qd, tau_measured, damping: float, terms
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """
        Run :meth:`update_with_wrench`, keep M and G; ``(r, wrench, done)``.

        ``terms``: ``(M, G)`` arrays (n×n, n) that receive ``M(q)`` and ``G(q)`` (``done``
        is then 1; 0 when they were not written: plain path, bad inputs; ``None``: not
        kept).
        """
        h = self._interval(t)
        lam2 = damping * damping if damping > 0.0 else 0.0
        n = self.model.dof
        r, wrench = np.empty(n), np.empty(6)
        done = self._compiled_update(q, qd, tau_measured, h, lam2, (r, wrench), terms)
        if done:
            self.last_time = float(t)
            self.samples += 1
            if lam2 == 0.0:
                wrench = wrench_from_jacobian(self.jacobian, r, 0.0)
            return r, wrench, done
        r = self.update(t, q, qd, tau_measured)
        return r, wrench_from_jacobian(self.jacobian, r, damping), 0

    def step_in_window(self, t, h, q, qd, tau, estimate, checks, window, outputs) -> tuple:
        """
        One compiled call for a caller that checked its inputs: ``_kernels.observer_window_entry``.

        The node's per-message path; returns the entry's ``_kernels.StepResult`` (``done``
        ``_kernels.STEP_*``, ``peak``, ``top``, ``outcome``, ``out_peak``).
        ``t`` after the last sample by ``h`` > 0, ``q``, ``qd``, ``tau`` (the
        measured effort) float arrays (n,); ``estimate`` ``(M, G, r, wrench)`` arrays it
        writes; ``checks`` ``(λ², inverse collision thresholds, bound)`` with ``λ² > 0``;
        ``window`` the payload window's ``(arm pack, gravity, ring, ring state, batch, may
        grow)`` and its horizon; ``outputs`` the node's outputs computed in the same call
        (``None``: none): ``(e, q, qd, qdd, tau)`` of the rigid-body feedforward torques,
        then ``(check, check M, inverse effort limits, max ratios, exceed counts)`` of
        ``_kernels.output_checks``. ``done`` -1 (the effort is refused: ``peak`` is its
        largest magnitude), 0 (no JIT, or values the kernel refuses: the caller then runs
        :meth:`update_with_terms`, which names the problem), 1 (all but the window), 2 (all);
        nothing changed when it is below 1.
        """
        entry = self._entry
        if entry is None:  # built on the plain path: the compiled one may be in use since
            jit = _backend.compiled()
            if jit is None:
                return _NOT_STEPPED
            entry = self._entry = jit.observer_window_entry
        fixed, horizon = window  # the kernel takes F(q̇) out of tau itself
        out = _STEP_RESULT(_kernels.StepResult, entry(
            self._pack, q, qd, tau, h, self._state, *estimate, *checks, *fixed, t, horizon,
            tau, *(_NO_FEEDFORWARD if outputs is None else outputs),
        ))
        if out.done > 0:
            self.last_time = t
            self.samples += 1
            self._q = None
        return out

    def _interval(self, t) -> float:
        """Return the time since the last sample (0 for the first); ValueError for a bad ``t``."""
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f't: not finite ({t})')
        if self.last_time is not None and not t > self.last_time:
            raise ValueError(f't: {t!r} s is not after the last sample {self.last_time!r} s')
        return 0.0 if self.last_time is None else t - self.last_time

    def _compiled_update(
        self, q, qd, tau, h: float, lam2: float = -1.0, estimate=None, terms=None
    ) -> int:
        """
        Run the sample as one compiled call (:func:`_kernels.observer_terms_entry`).

        False when the JIT is off or the inputs are not float arrays that pass its checks
        (the plain path then names the problem). One call for ``M``, ``G``, ``p``, ``β``
        (``_kernels.momentum_terms``, O(n): no Coriolis matrix), the tool Jacobian and the
        step: 3.7 us a Panda sample against 14.1 us for one call per term and numpy in
        between (benchmarks/effort.py; before the O(n) ``β``). With ``estimate``
        ``(r, wrench)`` and ``terms``, :func:`_kernels.observer_window_entry` without a window.
        """
        jit = _backend.compiled()
        if jit is None or type(q) is not _NDARRAY or type(qd) is not _NDARRAY:
            return False
        if type(tau) is not _NDARRAY:
            return False
        pack = self.model.kernel_pack  # the kernels take F(q̇) out of tau themselves
        try:
            state, n = self._state, self.model.dof
            if terms is None:
                terms = (np.empty((n, n)), np.empty(n))
            if estimate is None:
                ok = jit.observer_terms_entry(pack.data, q, qd, tau, h, state, *terms)
            else:
                ok = jit.observer_window_entry(
                    pack.data, q, qd, tau, h, state, *terms, *estimate, lam2, self._no_limits,
                    math.inf, pack.data, _NO_GRAVITY, _NO_WINDOW, _NO_RING, 0, False, 0.0, 0.0,
                    tau, *_NO_FEEDFORWARD,
                )[0] > 0
        except TypeError:  # not 1-D float arrays
            return False
        if ok:
            self._q = None
        return ok

    def _plain_update(self, q, qd, tau_measured, h: float) -> None:
        """:meth:`update` on the plain path: the same kernels on Python floats."""
        q, qd, tau = self._sample(q, qd, tau_measured)
        p, beta = self.momentum_terms(q, qd, tau)
        state = self._state.tolist()
        if h > 0.0:
            decay = [math.exp(-k * h) for k in self.gain.tolist()]
            _kernels.momentum_step(p.tolist(), beta.tolist(), decay, 1.0 / h, state)
        else:
            _kernels.momentum_start(p.tolist(), beta.tolist(), state)
        self._state[:] = state
        self._q = q


def external_wrench(
    model: RobotModel, q, r, *, damping: float = 0.0, tip: str | None = None
) -> np.ndarray:
    """
    Return the wrench ``[f; n]`` the end effector exerts on the environment, from ``τ_ext``.

    Tool frame, moment about the tool origin: the convention of ``contact=`` and of the node's
    ``~/contact_wrench``, for which ``τ = … + Jᵀ F``; the environment then acts on the robot
    with ``τ_ext = −Jᵀ F``. Solved by damped least squares,
    ``F = −(J Jᵀ + λ² 1)⁻¹ J τ_ext`` with ``λ = damping`` (same units mix as ``J``: metres
    for the force rows). ``λ = 0``: the pseudo-inverse (exact for 6 joints away from
    singularities, and for more joints when ``τ_ext`` comes from a tip wrench; the
    least-squares wrench otherwise); ``λ > 0`` bounds the wrench near singularities and
    biases it by about ``λ² / σ_min²``. ``tip``: the tip of a tree, as for
    :func:`~newton_euler_ros.dynamics.jacobian` (the other tips taken to exert nothing; for
    every tip's wrench at once :func:`tips_wrench`).
    """
    damping = float(damping)
    if not (math.isfinite(damping) and damping >= 0.0):
        raise ValueError(f'damping: expected a finite value >= 0, got {damping!r}')
    r = dynamics.checked_array(model, 'r', r, batch_ok=False)
    return wrench_from_jacobian(dynamics.jacobian(model, q, frame='tool', tip=tip), r, damping)


def wrench_from_jacobian(j: np.ndarray, r: np.ndarray, damping: float) -> np.ndarray:
    """:func:`external_wrench` from the tool-frame Jacobian ``j`` (no input checks)."""
    if damping > 0.0:
        lam2 = damping * damping
        f = np.empty(6)
        jit = _backend.compiled()
        # one compiled call (J Jᵀ + λ² 1, J r, the kernels' L D Lᵀ solve): 0.8 us against
        # about 3 us for numpy's products around the compiled solve (measured)
        if jit is not None and jit.wrench_entry(j, r, lam2, f):
            return f
        fl = [0.0] * 6
        _kernels.damped_wrench(j.tolist(), r.tolist(), lam2, [[0.0] * 6 for _ in range(6)], fl)
        return np.array(fl)
    u, s, vt = np.linalg.svd(j, full_matrices=False)
    keep = s > 1e-12 * max(s[0], 1.0)
    inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    return -(u @ (inv * (vt @ r)))


def tips_wrench(model: RobotModel, q, r, damping: float) -> np.ndarray:
    """
    Return every tip's wrench from ``τ_ext = r``: ``[f_1; n_1; f_2; n_2; …]`` (6 per tip).

    One damped least-squares solve over the stacked tool-frame Jacobians, ``r = −Σ_t J_tᵀ F_t``
    (``J`` of 6T rows, ``F = −(J Jᵀ + λ² 1)⁻¹ J r``; the pseudo-inverse for ``λ = 0``), not
    one solve per tip: a joint two tips share (a torso) carries both tips' torques, and a
    per-tip solve would put the other arm's share on each tip (doc/effort.md). For one tip
    it is :func:`external_wrench`. Tip ``t``'s wrench is entries ``6t .. 6t+5``, in its tool
    frame, moment about its origin.
    """
    jacobian = np.vstack([dynamics.jacobian(model, q, frame='tool', tip=t) for t in model.tips])
    if damping > 0.0:
        gram = jacobian @ jacobian.T + damping * damping * np.eye(jacobian.shape[0])
        return -np.linalg.solve(gram, jacobian @ r)
    return wrench_from_jacobian(jacobian, r, 0.0)
