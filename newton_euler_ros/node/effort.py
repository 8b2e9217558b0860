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

import collections
import math
from typing import Any, NamedTuple, Sequence

import numpy as np

from .inputs import stamp_ok
from .report import clip
from .. import dynamics
from .. import inertia as _inertia
from ..identification.payload import identify_payload
from ..identification.payload import PayloadError
from ..identification.payload import PayloadEstimate
from ..model import ModelError
from ..model import RobotModel
from ..observer import MomentumObserver
from ..observer import wrench_from_jacobian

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
#: the payload window never holds more samples than this (10 s at 10 kHz)
MAX_WINDOW_SAMPLES = 100_000
_MAX_PLANS = 64
_NOTE_CHARS = 200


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
        self._inverse_thresholds = 1.0 / self.thresholds
        same = getattr(self, 'model', None) is model and old is not None
        if not (same and old.gain == settings.gain and self.observer is not None):
            self.model = model
            self.observer = MomentumObserver(model, settings.gain)
            self._plans: dict[tuple, Any] = {}
            self.window: collections.deque = collections.deque(maxlen=MAX_WINDOW_SAMPLES)
            self._clear('model or gain changed' if old is not None else 'waiting for effort')

    def set_model(self, model: RobotModel) -> None:
        """Take a new model: the observer restarts (its momentum belongs to the old one)."""
        self.model = None
        self.configure(model, self.settings)
        self.note = 'reset: model changed'

    def _clear(self, note: str) -> None:
        self.observer.reset()
        self.collision = False
        self.last: EffortEstimate | None = None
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
        keep = list(self.window) if reason == 'service' else []
        self._clear(clip(f'reset: {reason}', _NOTE_CHARS))
        self.window.extend(keep)
        self.resets += 1

    # -- per message
    def _efforts(self, names: Sequence[str], effort: Sequence[float]) -> np.ndarray | None:
        """Return the effort of every model joint (model order); ``None`` if one is missing."""
        if len(effort) == 0 or len(effort) != len(names):
            return None
        key = tuple(names)
        rows = self._plans.get(key)
        if rows is None:
            index = {nm: k for k, nm in enumerate(key)}
            found = [index.get(nm) for nm in self.model.joint_names]
            rows = None if any(k is None for k in found) else np.array(found, dtype=int)
            if len(self._plans) >= _MAX_PLANS:
                self._plans.clear()
            self._plans[key] = rows
        if rows is None:
            return None
        return np.asarray(effort, dtype=float)[rows]

    def update(
        self, names, effort, q, qd, stamp: float, now: float, bound: float = math.inf
    ) -> EffortEstimate | None:
        """
        One accepted joint state (``q``, ``qd``: the merged state, model order).

        Returns the estimate to publish, or ``None`` (disabled, no effort, first sample, reset).
        ``bound``: the node's plausibility bound [N·m | N] (``output_limit``); an effort, an
        external torque or a wrench component above it resets the observer, nothing is
        published.
        """
        if not self.enabled or self.observer is None:
            return None
        tau = self._efforts(names, effort)
        if tau is None:
            return None
        if not math.isfinite(float(tau.sum())):
            bad = self.model.joint_names[int(np.argmax(~np.isfinite(tau)))]
            self.reset(f'non-finite effort of {bad!r}')
            return None
        peak = float(np.abs(tau).max())
        if peak > bound:
            self.reset(f'measured effort {peak:.6g} above the bound {bound:.6g}')
            return None
        stamped = stamp_ok(stamp)
        t = stamp if stamped else now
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
                return None  # the same instant again: nothing to integrate
        self._stamped = stamped
        r = obs.update(t, q, qd, tau)
        self._remember(t, q, qd, tau)
        if obs.samples < 2:
            return None
        return self._estimate(q, r, t, bound)

    def _remember(self, t, q, qd, tau) -> None:
        w = self.window
        w.append((t, q.copy(), qd.copy(), tau))
        horizon = t - self.settings.window
        while w and w[0][0] < horizon:
            w.popleft()

    def _estimate(self, q, r, t, bound: float) -> EffortEstimate | None:
        jacobian = dynamics.jacobian(self.model, q, frame='tool')
        wrench = wrench_from_jacobian(jacobian, r, self.settings.damping)
        peak = max(float(np.abs(r).max()), float(np.abs(wrench).max()))
        if not peak <= bound:  # also NaN
            self.reset(f'external torque or wrench {peak:.6g} above the bound {bound:.6g}')
            return None
        top = float((np.abs(r) * self._inverse_thresholds).max())
        if self.collision:
            self.collision = top >= 0.5
        elif top > 1.0:
            self.collision = True
            self.collisions += 1
            self.last_collision = t
        self.max_ratio = top
        self.note = 'running'
        self.last = EffortEstimate(r.copy(), wrench, self.collision, t)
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
        t, q, qd, effort = (np.array(x) for x in zip(*self.window))
        qdd = np.gradient(qd, t, axis=0)
        samples = {'t': t, 'q': q, 'qd': qd, 'qdd': qdd, 'effort': effort}
        return identify_payload(self.model, samples)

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
