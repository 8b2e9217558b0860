"""
What the node does with measured effort, without ROS: :class:`EffortPipeline`.

Per JointState that carries ``effort`` for every model joint (after the joint-state merger accepted
it): the momentum observer (:class:`~newton_euler_ros.observer.MomentumObserver`) gives ``r``
(external torques), :func:`~newton_euler_ros.observer.external_wrench` the tip wrench, and
``collision`` is true while any ``|r_i|`` exceeds its threshold, false again once every ``|r_i|``
is below half of it (hysteresis). The last ``payload_estimation.window`` seconds of samples are
kept for :meth:`EffortPipeline.estimate_payload`.

Reset rules (each leaves a note in the diagnostics): a gap between two samples longer than
``state_timeout``, a non-finite effort of a model joint, a new model, a change of the time base
(stamped / unstamped), the ``~/reset_external_torque`` service. Times: header stamps in
seconds, the arrival time (monotonic) when a message is not stamped.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple, Sequence

import numpy as np

from .inputs import stamp_ok
from .payload_window import PayloadWindow
from .report import clip
from .. import _kernels
from .. import inertia as _inertia
from ..identification.payload import PayloadError
from ..identification.payload import PayloadEstimate
from ..model import ModelError
from ..model import RobotModel
from ..observer import MomentumObserver
from ..observer import NO_OUTPUTS

__all__ = [
    'EffortEstimate',
    'EffortPipeline',
    'effort_thresholds',
    'payload_parameters',
    'DEFAULT_THRESHOLD',
    'THRESHOLD_FRACTION',
]

#: threshold of a joint without a known effort limit [N·m | N]
DEFAULT_THRESHOLD = 2.0
#: threshold of a joint with a known effort limit, as a fraction of it
THRESHOLD_FRACTION = 0.1
_NOTE_CHARS = 200
#: where the feedforward torques are in ``outputs`` (``observer.NO_OUTPUTS``)
_FEEDFORWARD_TAU = 4


class EffortEstimate(NamedTuple):
    """
    What is published for one joint state with effort (all finite).

    A NamedTuple: built per message, 0.4 us against 1.5 us for a frozen dataclass.
    """

    residual: np.ndarray  #: r, model joint order [N·m | N]
    wrench: np.ndarray  #: [f; n] the end effector exerts, tool frame (6,)
    collision: bool
    time: float  #: the sample's time [s] (stamp, or arrival time when unstamped)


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


def payload_parameters(estimate: PayloadEstimate) -> dict[str, Any]:
    """
    Return the ``payload.*`` parameters of an estimate.

    Inertia entries ``[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]``; a point mass when the inertia was not
    estimated.
    """
    return {
        'payload.mass': float(estimate.mass),
        'payload.com': [float(x) for x in estimate.com],
        'payload.inertia': [float(x) for x in _inertia.entries(estimate.inertia)],
    }


class EffortPipeline:
    """Observer, tip wrench, collision flag and payload window of one node (no ROS)."""

    def __init__(self, model: RobotModel | None, settings):
        self.collisions = 0
        self.last_collision: float | None = None
        self.resets = 0
        self.note = 'waiting for effort'
        self.max_ratio = 0.0
        self.terms: tuple | None = None
        self.configure(model, settings)

    # -- configuration
    @staticmethod
    def check(model: RobotModel | None, settings) -> None:
        """Raise :class:`ModelError` if ``settings`` do not fit ``model`` (before a swap)."""
        if model is not None:
            effort_thresholds(model, settings.threshold)

    def configure(self, model: RobotModel | None, settings) -> None:
        """Take new settings (same model: the observer keeps running unless its gain changed)."""
        old = getattr(self, 'settings', None)
        self.settings = settings
        self.enabled = settings.enabled
        if model is None:
            self.model, self.observer, self.thresholds = None, None, None
            return
        self.thresholds = effort_thresholds(model, settings.threshold)
        self._limits = 1.0 / self.thresholds  # the kernel's inverse thresholds
        self._inverse_thresholds = self._limits.tolist()
        damping = settings.damping
        self._lam2 = damping * damping if damping > 0.0 else 0.0
        self._checks = (self._lam2, self._limits, math.nan)  # the step's; the bound per call
        same = getattr(self, 'model', None) is model and old is not None
        if not (same and old.gain == settings.gain and self.observer is not None):
            self.model = model
            self.observer = MomentumObserver(model, settings.gain)
            self.window = PayloadWindow(model)
            self._clear('model or gain changed' if old is not None else 'waiting for effort')

    def set_model(self, model: RobotModel) -> None:
        """Take a new model: the observer restarts (its momentum belongs to the old one)."""
        self.model = None
        self.configure(model, self.settings)
        self.note = 'reset: model changed'

    def _clear(self, note: str, keep_window: bool = False) -> None:
        self.observer.reset()
        self.collision = False
        self.last: EffortEstimate | None = None
        if not keep_window:
            self.window.clear()
        self._stamped: bool | None = None
        self.note = note

    def reset(self, reason: str) -> None:
        """
        Re-zero the observer (service, gap, NaN effort).

        The payload window is kept only for the service (a re-zeroed sensor bias does not change
        the arm's motion).
        """
        if self.observer is None:
            return
        self._clear(clip(f'reset: {reason}', _NOTE_CHARS), keep_window=reason == 'service')
        self.resets += 1

    # -- per message
    def update(
        self, tau, q, qd, stamp: float, now: float, bound: float = math.inf,
        outputs: tuple = NO_OUTPUTS,
    ) -> EffortEstimate | None:
        """
        One accepted joint state (``tau``, ``q``, ``qd``: the merged state, model order).

        ``tau``: the measured effort of every model joint (``None``: not every joint has a new
        one, nothing happens). Returns the estimate to publish, or ``None`` (disabled, no
        effort, first sample, reset). ``bound``: the node's plausibility bound [N·m | N]
        (``output_limit``); an effort, an external torque or a wrench component above it
        resets the observer, nothing is published. :attr:`terms` is ``(M(q), G(q), τ,
        checked)`` when the compiled step computed them with the observer (else ``None``):
        the node's mass matrix and gravity outputs, which it then does not compute again,
        and with ``outputs`` (``observer.NO_OUTPUTS``'s fields) its rigid-body feedforward
        torques ``τ`` and ``checked``, ``_kernels.output_checks``' ``(outcome, peak)`` of
        them (each ``None`` when not computed).

        A sample that continues the observer's run is one compiled call, its checks included
        (the node's per message: the Python around it costs more than the kernel when its
        code is not in the cache); any other takes :meth:`_checked_step`. No path raises a
        numpy warning for NaN/Inf.
        """
        self.terms = None
        if tau is None or not self.enabled or self.observer is None:
            return None
        stamped = stamp_ok(stamp)
        t = stamp if stamped else now
        last = self.observer.last_time
        if last is not None and stamped == self._stamped and self._lam2 > 0.0:
            if 0.0 < t - last <= self.settings.state_timeout:  # the common case: one call
                return self._step(t, t - last, q, qd, tau, bound, outputs)
        return self._checked_step(t, stamped, q, qd, tau, bound)

    def _step(self, t, h, q, qd, tau, bound: float, outputs: tuple):
        """Take a sample that continues the observer's run: one compiled call (with the JIT)."""
        n = tau.shape[0]
        m, g, r, wrench = np.empty((n, n)), np.empty(n), np.empty(n), np.empty(6)
        if self._checks[2] != bound:
            self._checks = (self._lam2, self._limits, bound)
        window = self.window
        done, peak, top, outcome, out_peak = self.observer.step_in_window(
            t, h, q, qd, tau, (m, g, r, wrench), self._checks,
            (window.entry_args, t - self.settings.window), outputs,
        )
        if done == _kernels.STEP_DONE:
            if window.friction:
                window.entered()
        elif done == _kernels.STEP_NO_WINDOW:  # the ring was full: it grows first
            window.append(t, q, qd, tau, t - self.settings.window)
        elif done == _kernels.STEP_REFUSED:
            self._refuse(tau.tolist(), peak, bound)
            return None
        else:
            return self._checked_step(t, self._stamped, q, qd, tau, bound)
        tau_ff = outputs[_FEEDFORWARD_TAU] if outputs[0] else None
        self.terms = (m, g, tau_ff, (outcome, out_peak) if outcome >= 0 else None)
        return self._estimate(r, wrench, t, bound, peak, top)

    def _checked_step(self, t, stamped: bool, q, qd, tau, bound: float):
        """
        Any other sample: the checks, the reset rules, the general update.

        The checks are the compiled step's kernels run on Python floats (no numpy warning).
        """
        values = tau.tolist()
        peak = _kernels.peak_of(values)
        if not peak <= bound:  # NaN too
            self._refuse(values, peak, bound)
            return None
        if not self._continues(t, stamped):
            return None
        obs, n = self.observer, tau.shape[0]
        terms = (np.empty((n, n)), np.empty(n))
        try:
            r, wrench, done = obs.update_with_terms(t, q, qd, tau, self.settings.damping, terms)
        finally:  # the sample is kept whatever the observer made of it
            self.window.append(t, q, qd, tau, t - self.settings.window)
        self.terms = (*terms, None, None) if done else None
        if obs.samples < 2:
            return None
        peaks = _kernels.estimate_peaks(r.tolist(), wrench.tolist(), self._inverse_thresholds)
        return self._estimate(r, wrench, t, bound, *peaks)

    def _continues(self, t: float, stamped: bool) -> bool:
        """Reset the observer on a gap or a new time base; False for the same instant again."""
        obs = self.observer
        if obs.started:
            gap = t - obs.last_time
            if stamped != self._stamped:
                self.reset('time base changed (stamped / unstamped)')
            elif gap > self.settings.state_timeout:
                self.reset(f'gap of {gap:.3g} s > state_timeout')
            elif gap < 0.0:  # a restarted source (the merger accepts it once stale)
                self.reset(f'time went back by {-gap:.3g} s')
            elif gap == 0.0:
                return False  # nothing to integrate
        self._stamped = stamped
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

    # -- payload
    def estimate_payload(self) -> PayloadEstimate:
        """Estimate the payload from the window (:class:`PayloadError` with the reason)."""
        if self.model is None:
            raise PayloadError('no model yet')
        if len(self.window) < 3:
            raise PayloadError(
                'no joint states with effort for every model joint in the window '
                f'(payload_estimation.window = {self.settings.window:g} s)'
            )
        return self.window.estimate()

    # -- diagnostics
    def status(self) -> tuple[str, int, str, dict]:
        """``(name, level, message, values)`` of the effort pipeline for /diagnostics."""
        last = self.last_collision
        values = {
            'enabled': str(self.enabled),
            'state': self.note,
            'collision': str(bool(self.model is not None and self.collision)),
            'collisions': str(self.collisions),
            'last_collision_time': '' if last is None else repr(last),
            'max_ratio': f'{self.max_ratio:.4g}',
            'resets': str(self.resets),
            'window_samples': str(len(self.window)) if self.model is not None else '0',
        }
        if self.model is not None and self.last is not None:
            values['gain'] = repr(self.settings.gain)
            for name, r, th in zip(self.model.joint_names, self.last.residual, self.thresholds):
                values[f'{name}.external_torque'] = f'{r:.6g}'
                values[f'{name}.threshold'] = f'{th:.6g}'
        if self.model is not None and self.collision:
            return 'external_torque', 1, 'collision: external torque above the threshold', values
        return 'external_torque', 0, self.note if self.enabled else 'disabled', values
