"""
The rules of the external-torque estimate, shared by the node and the offline CLI.

:class:`ExternalTorqueMonitor` runs the momentum observer
(:class:`~newton_euler_ros.observer.MomentumObserver`) under the rules the node applies to every
sample, so that ``newton_euler external-torque`` on a recording gives what the node publishes:

* a measured effort that is not finite, or above the plausibility bound
  (:func:`plausibility_bound`) in magnitude, resets the observer and gives no estimate;
* an estimate (``r`` or a wrench component) above the bound resets it too;
* a gap between two samples longer than ``state_timeout``, or a time that goes back, resets it
  (the sample then starts the integral again); the same time again is skipped;
* the collision flag turns true when any ``|r_i|`` exceeds its threshold and false again once
  every ``|r_i|`` is below half of it (hysteresis); a reset clears it.

Every reset leaves its reason in :attr:`ExternalTorqueMonitor.note` and counts in
:attr:`ExternalTorqueMonitor.resets`. No path raises a numpy warning for NaN or Inf.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np

from . import _kernels
from .model import ModelError
from .model import RobotModel
from .observer import MomentumObserver
from .observer import tips_wrench

__all__ = [
    'DEFAULT_GAIN',
    'DEFAULT_DAMPING',
    'DEFAULT_THRESHOLD',
    'THRESHOLD_FRACTION',
    'OUTPUT_LIMIT_PER_EFFORT',
    'OUTPUT_LIMIT_UNKNOWN',
    'EffortEstimate',
    'ExternalTorqueMonitor',
    'Replay',
    'effort_thresholds',
    'plausibility_bound',
    'replay',
]

#: [1/s] observer bandwidth K when none is given (node parameter and CLI option)
DEFAULT_GAIN = 50.0
#: [m] damping λ of the least-squares wrench inverse when none is given (node and CLI)
DEFAULT_DAMPING = 0.005
#: threshold of a joint without a known effort limit [N·m | N]
DEFAULT_THRESHOLD = 2.0
#: threshold of a joint with a known effort limit, as a fraction of it
THRESHOLD_FRACTION = 0.1
#: the plausibility bound when none is set: this many times the largest effort limit ...
OUTPUT_LIMIT_PER_EFFORT = 1000.0
#: ... or this [N·m | N] when the model knows no effort limit
OUTPUT_LIMIT_UNKNOWN = 1e6
#: characters of a reset reason kept in the note (it may name a joint)
NOTE_CHARS = 200


class EffortEstimate(NamedTuple):
    """
    What is published for one sample with effort (all finite).

    A NamedTuple: built per message, 0.4 us against 1.5 us for a frozen dataclass.
    """

    residual: np.ndarray  #: r, model joint order [N·m | N]
    #: [f; n] the end effector exerts, tool frame (6,); a tree's: every tip's, 6 per tip in
    #: the order of ``model.tips`` (:func:`~newton_euler_ros.observer.tips_wrench`)
    wrench: np.ndarray
    collision: bool
    time: float  #: the sample's time [s]


def effort_thresholds(model: RobotModel, values: Sequence[float]) -> np.ndarray:
    """
    Return the collision thresholds per joint.

    ``values`` (one per joint, each > 0) or, when empty, 10 % of the effort limit (2.0 where
    the limit is unknown).
    """
    if len(values) == 0:
        limits = model.effort_limits
        return np.where(np.isfinite(limits), THRESHOLD_FRACTION * limits, DEFAULT_THRESHOLD)
    a = np.asarray(values, dtype=float).reshape(-1)
    if a.size != model.dof:
        raise ModelError(
            'external_torque.threshold',
            f'expected {model.dof} values (one per joint, model order) or none, got {a.size}',
        )
    if not (np.isfinite(a).all() and (a > 0.0).all()):
        raise ModelError('external_torque.threshold', 'every threshold must be finite and > 0')
    return a


def plausibility_bound(model: RobotModel, output_limit: float) -> float:
    """
    Return the largest |torque| the node publishes (its ``output_limit`` rule).

    ``output_limit`` if set (> 0), else :data:`OUTPUT_LIMIT_PER_EFFORT` x the largest known
    effort limit, or :data:`OUTPUT_LIMIT_UNKNOWN` without limits.
    """
    if output_limit > 0.0:
        return output_limit
    limits = np.asarray(model.effort_limits, dtype=float)
    known = limits[np.isfinite(limits) & (limits > 0.0)]
    return OUTPUT_LIMIT_PER_EFFORT * float(known.max()) if known.size else OUTPUT_LIMIT_UNKNOWN


def _clip(text: str) -> str:
    return text if len(text) <= NOTE_CHARS else text[: NOTE_CHARS - 3] + '...'


class ExternalTorqueMonitor:
    """
    The momentum observer of one model under the node's rules (see the module docstring).

    ``thresholds``: :func:`effort_thresholds`' ``values``; ``damping`` [m] the wrench's
    λ (``observer.external_wrench``); ``state_timeout`` [s] the longest gap integrated over.
    """

    def __init__(
        self, model: RobotModel, gain, thresholds=(), *, damping: float, state_timeout: float
    ):
        self.model = model
        self.observer = MomentumObserver(model, gain)
        self._start_counts()
        self.set_limits(thresholds, damping, state_timeout)
        self._clear('waiting for effort')

    def _start_counts(self) -> None:
        """Zero the collision and reset counts (a new monitor)."""
        self.collisions = 0
        self.last_collision: float | None = None
        self.resets = 0
        self.max_ratio = 0.0
        self.computed_terms = None

    def set_limits(self, thresholds, damping: float, state_timeout: float) -> None:
        """
        Take new thresholds, damping and gap limit (the observer keeps running).

        :class:`ModelError` naming the parameter for a bad value (nothing changes then).
        """
        thresholds = effort_thresholds(self.model, thresholds)
        damping = float(damping)
        if not (math.isfinite(damping) and damping >= 0.0):
            raise ModelError(
                'external_torque.damping', f'expected a finite value >= 0, got {damping!r}'
            )
        self.thresholds = thresholds
        self._limits = 1.0 / self.thresholds  # the kernels' inverse thresholds
        self._inverse_thresholds = self._limits.tolist()
        self.damping = damping
        self._lam2 = self.damping * self.damping if self.damping > 0.0 else 0.0
        self.state_timeout = float(state_timeout)

    def _clear(self, note: str, keep_window: bool = False) -> None:
        """Restart the observer: no collision, no last estimate (``keep_window``: see below)."""
        self.observer.reset()
        self.collision = False
        self.last: EffortEstimate | None = None
        self.note = note
        self._forget(keep_window)

    def _forget(self, keep_window: bool) -> None:
        """Drop what a subclass keeps of the samples before a reset (nothing here)."""

    def _keep(self, t: float, q, qd, tau) -> None:
        """Keep a sample the general path took (a subclass's payload window; nothing here)."""

    def reset(self, reason: str, keep_window: bool = False) -> None:
        """Re-zero the observer; the note says ``reset: <reason>``."""
        self._clear(_clip(f'reset: {reason}'), keep_window)
        self.resets += 1

    def sample(self, t: float, q, qd, tau: np.ndarray, bound: float):
        """
        Take one sample: ``q``, ``qd``, ``tau`` float arrays (model order) at ``t`` [s].

        Returns the :class:`EffortEstimate`, or ``None``: the first sample of a run, a reset
        (the note says why), the same time again. The checks are the compiled step's kernels
        on Python floats (no numpy warning). :attr:`computed_terms`: ``(M(q), G(q))`` when the
        compiled update computed them, else ``None``.
        """
        self.computed_terms = None
        values = tau.tolist()
        peak = _kernels.peak_of(values)
        if not peak <= bound:  # NaN too
            self._refuse(values, peak, bound)
            return None
        if not self._continues(t):
            return None
        obs, n = self.observer, tau.shape[0]
        terms = (np.empty((n, n)), np.empty(n))
        try:
            r, wrench, done = obs.update_with_terms(t, q, qd, tau, self.damping, terms)
        except ValueError as exc:  # positions or velocities the dynamics refuse
            self.reset(f'sample refused: {exc}')
            return None
        finally:  # the sample is kept whatever the observer made of it
            self._keep(t, q, qd, tau)
        self.computed_terms = terms if done else None
        if obs.samples < 2:
            return None
        if self.model.more_tips:  # a tree: every tip's wrench
            wrench = tips_wrench(self.model, q, r, self.damping)
        peaks = _kernels.estimate_peaks(r.tolist(), wrench.tolist(), self._inverse_thresholds)
        return self._estimate(r, wrench, t, bound, *peaks)

    def _continues(self, t: float) -> bool:
        """Reset the observer on a gap or a time that goes back; False for the same time."""
        obs = self.observer
        if not obs.started:
            return True
        gap = t - obs.last_time
        if gap > self.state_timeout:
            self.reset(f'gap of {gap:.3g} s > state_timeout')
        elif gap < 0.0:  # a restarted source (the node's merger accepts it once stale)
            self.reset(f'time went back by {-gap:.3g} s')
        elif gap == 0.0:
            return False  # nothing to integrate
        return True

    def _refuse(self, values: list, peak: float, bound: float) -> None:
        """Reset for a non-finite or implausible effort (the note names it)."""
        bad = next((k for k, x in enumerate(values) if not math.isfinite(x)), None)
        if bad is not None:
            self.reset(f'non-finite effort of {self.model.joint_names[bad]!r}')
        else:
            self.reset(f'measured effort {peak:.6g} above the bound {bound:.6g}')

    def _estimate(self, r, wrench, t, bound: float, peak: float, top: float):
        """Check the bound, update the collision flag (hysteresis); the estimate or ``None``."""
        # the wrench of a finite r can still overflow (near a singularity): both are checked
        if not peak <= bound:
            self.reset(f'external torque or wrench {peak:.6g} above the bound {bound:.6g}')
            return None
        if self.collision:
            self.collision = top >= 0.5
        elif top > 1.0:
            self.collision = True
            self.collisions += 1
            self.last_collision = t
        self.max_ratio = top
        self.note = 'running'
        self.last = EffortEstimate(r, wrench, self.collision, t)
        return self.last


class Replay(NamedTuple):
    """:func:`replay`'s estimates (one row per sample that gave one) and its resets."""

    time: np.ndarray  #: (N,) [s]
    residual: np.ndarray  #: (N, n) r [N·m | N]
    wrench: np.ndarray  #: (N, 6) [f; n], tool frame (a tree: (N, 6T), each tip's)
    collision: np.ndarray  #: (N,) bool
    samples: int  #: samples replayed
    resets: int
    reasons: tuple  #: the first distinct reset reasons (at most 5)


def replay_chunk(monitor: ExternalTorqueMonitor, bound: float, t, q, qd, effort,
                 reasons: list) -> list:
    """
    Run one chunk of a recording through ``monitor``: the rows ``(t, r, wrench, collision)``.

    The monitor carries its state over to the next chunk, so a recording replayed chunk by
    chunk gives exactly the rows of the whole at once; the first distinct reset reasons (at
    most 5) are appended to ``reasons``.
    """
    rows = []
    q, qd, effort = (np.asarray(a, dtype=float) for a in (q, qd, effort))
    with np.errstate(all='ignore'):
        for k, tk in enumerate(np.asarray(t, dtype=float).tolist()):
            resets = monitor.resets
            est = monitor.sample(tk, q[k], qd[k], effort[k], bound)
            if monitor.resets != resets and len(reasons) < 5 and monitor.note not in reasons:
                reasons.append(monitor.note)
            if est is not None:
                rows.append((est.time, est.residual, est.wrench, est.collision))
    return rows


def rows_as_arrays(rows: list, n: int) -> tuple:
    """
    :func:`replay_chunk`'s rows as ``(t (N,), r (N, n), wrench (N, 6T), collision (N,))``.

    ``T`` tips: 6 wrench columns per tip (:attr:`EffortEstimate.wrench`).
    """
    width = len(rows[0][2]) if rows else 6
    return (
        np.array([x[0] for x in rows], dtype=float),
        np.array([x[1] for x in rows], dtype=float).reshape(-1, n),
        np.array([x[2] for x in rows], dtype=float).reshape(len(rows), width),
        np.array([x[3] for x in rows], dtype=bool),
    )


def replay(
    model: RobotModel, t, q, qd, effort, *, gain, thresholds=(), damping: float,
    state_timeout: float, output_limit: float = 0.0,
) -> Replay:
    """
    Run a recording through :class:`ExternalTorqueMonitor`: what the node publishes for it.

    ``t`` (N,), ``q``, ``qd``, ``effort`` (N, n); ``output_limit`` as the node's parameter.
    Raises :class:`ModelError` for a bad gain or thresholds.
    """
    monitor = ExternalTorqueMonitor(
        model, gain, thresholds, damping=damping, state_timeout=state_timeout
    )
    reasons: list = []
    rows = replay_chunk(monitor, plausibility_bound(model, output_limit), t, q, qd, effort,
                        reasons)
    return Replay(*rows_as_arrays(rows, model.dof), len(effort), monitor.resets, tuple(reasons))
