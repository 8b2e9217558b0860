"""
What the node does with measured effort, without ROS: :class:`EffortPipeline`.

Per JointState that carries ``effort`` for every model joint (after the joint-state merger accepted
it): the momentum observer (:class:`~newton_euler_ros.observer.MomentumObserver`) gives ``r``
(external torques), :func:`~newton_euler_ros.observer.external_wrench` the tip wrench, and
``collision`` is true while any ``|r_i|`` exceeds its threshold, false again once every ``|r_i|``
is below half of it (hysteresis). The last ``payload_estimation.window`` seconds of samples are
kept for :meth:`EffortPipeline.estimate_payload`.

The rules of every sample (bound, resets, hysteresis) are those of
:class:`~newton_euler_ros.external_torque.ExternalTorqueMonitor`, which the offline CLI runs too;
the node adds: a reset when the time base changes (stamped / unstamped), a new model, the
``~/reset_external_torque`` service; a sample merged after a message without velocity is not
used (the merger sets q̇ = 0 there); and the idle state (:meth:`EffortPipeline.poll`): disabled,
or no estimate for ``state_timeout``, and one ``~/collision: false`` then. Times: header stamps
in seconds, the arrival time (monotonic) when a message is not stamped.
"""

from __future__ import annotations

import math

import numpy as np

from .inputs import stamp_ok
from .payload_window import PayloadWindow
from .report import clip
from .. import _kernels
from ..external_torque import DEFAULT_THRESHOLD
from ..external_torque import effort_thresholds
from ..external_torque import EffortEstimate
from ..external_torque import ExternalTorqueMonitor
from ..external_torque import NOTE_CHARS
from ..external_torque import THRESHOLD_FRACTION
from ..identification.payload import payload_parameters
from ..identification.payload import PayloadError
from ..identification.payload import PayloadEstimate
from ..model import ModelError
from ..model import RobotModel
from ..observer import MomentumObserver
from ..observer import tips_wrench
from ..observer import wrench_from_jacobian
from ..tip_parameters import payload_tip

__all__ = [
    'EffortEstimate',
    'EffortPipeline',
    'effort_thresholds',
    'payload_parameters',
    'DEFAULT_THRESHOLD',
    'THRESHOLD_FRACTION',
]

#: where the feedforward torques are in ``outputs`` (the node's, ``InverseDynamicsLogic``)
_FEEDFORWARD_TAU = 4
_DISABLED_REASON = 'disabled (external_torque.enabled is false)'
#: the state while ``external_torque.enabled`` is false
DISABLED = f'idle: {_DISABLED_REASON}'
#: the note while samples arrive without velocity (they never feed the observer)
WITHOUT_VELOCITY = (
    'joint_states without velocity: the observer needs the measured joint velocity '
    '(samples merged from a message without velocity are not used)'
)


class EffortPipeline(ExternalTorqueMonitor):
    """
    Observer, tip wrench, collision flag and payload window of one node (no ROS).

    The rules of every sample are :class:`~newton_euler_ros.external_torque.
    ExternalTorqueMonitor`'s (the offline CLI runs the same); this adds the node's time base
    (stamps, else arrival times), its compiled per-message step, the payload window and the
    idle state: :meth:`poll`.
    """

    def __init__(self, model: RobotModel | None, settings):
        self._start_counts()
        self.note = 'waiting for effort'
        self.terms: tuple | None = None
        self.enabled = False
        #: the observer has just stopped: publish ``~/collision: false`` once (:meth:`poll`)
        self.clear_due = False
        self._announced = False  # an estimate went out since the observer last stopped
        self._estimated_at = -math.inf  # arrival time of the last estimate
        self._velocity_missing = False  # a message without velocity since the last sample
        self.without_velocity = 0  # samples not used for that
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
        was_enabled = self.enabled
        self.settings = settings
        self.enabled = settings.enabled
        if model is None:
            self.model, self.observer, self.thresholds = None, None, None
            return
        same = getattr(self, 'model', None) is model and old is not None
        if same and old.gain == settings.gain and self.observer is not None:
            self.set_limits(settings.threshold, settings.damping, settings.state_timeout)
        else:
            self.model = model
            self.set_limits(settings.threshold, settings.damping, settings.state_timeout)
            self.observer = MomentumObserver(model, settings.gain)
            self.window = PayloadWindow(model)
            self._clear('model or gain changed' if old is not None else 'waiting for effort')
        self._checks = (self._lam2, self._limits, math.nan)  # the step's; the bound per call
        if was_enabled and not self.enabled:
            self.stop(_DISABLED_REASON)

    def set_model(self, model: RobotModel) -> None:
        """Take a new model: the observer restarts (its momentum belongs to the old one)."""
        self.model = None
        self.configure(model, self.settings)
        self.note = 'reset: model changed'

    def _forget(self, keep_window: bool) -> None:
        if not keep_window:
            self.window.clear()
        self._stamped: bool | None = None

    def _keep(self, t: float, q, qd, tau) -> None:
        self.window.append(t, q, qd, tau, t - self.settings.window)

    def reset(self, reason: str, keep_window: bool = False) -> None:
        """
        Re-zero the observer (service, gap, NaN effort).

        The payload window is kept only for the service (a re-zeroed sensor bias does not change
        the arm's motion).
        """
        if self.observer is None:
            return
        super().reset(reason, keep_window or reason == 'service')

    # -- idle
    def stop(self, reason: str) -> None:
        """
        Stop the observer (``reason``): idle, no collision, until samples come again.

        When an estimate went out since it last stopped, :attr:`clear_due` asks for one
        ``~/collision: false`` (subscribers would otherwise keep the last flag).
        """
        if self.observer is None:
            return
        self._clear(clip(f'idle: {reason}', NOTE_CHARS))
        self.clear_due = self.clear_due or self._announced
        self._announced = False

    def poll(self, now: float) -> bool:
        """
        Stop the observer when no estimate went out for ``state_timeout``; True: clear due.

        ``now``: the arrival clock (monotonic [s]). Called per message without an estimate
        and by the node's timer (all input stopped). True once per stop after an estimate
        went out: publish ``~/collision: false``.
        """
        if self._announced and now - self._estimated_at > self.settings.state_timeout:
            self.stop(self._idle_reason())
        due, self.clear_due = self.clear_due, False
        return due

    def _idle_reason(self) -> str:
        timeout = f'state_timeout ({self.settings.state_timeout:g} s)'
        if self.note.endswith(WITHOUT_VELOCITY):
            return WITHOUT_VELOCITY
        if self.note.startswith('reset: '):
            return f'no estimate for more than {timeout}; last {self.note}'
        return f'no joint state with effort for every model joint for more than {timeout}'

    def velocity_missing(self) -> None:
        """Note a merged message without velocity: the next sample does not feed the observer."""
        self._velocity_missing = True

    # -- per message
    def update(
        self, tau, q, qd, stamp: float, now: float, bound: float = math.inf,
        outputs: tuple | None = None,
    ) -> EffortEstimate | None:
        """
        One accepted joint state (``tau``, ``q``, ``qd``: the merged state, model order).

        ``tau``: the measured effort of every model joint (``None``: not every joint has a new
        one, nothing happens). Returns the estimate to publish, or ``None`` (disabled, no
        effort, first sample, reset, a message without velocity merged since the last
        sample: :meth:`velocity_missing`). ``bound``: the node's plausibility bound [N·m | N]
        (``output_limit``); an effort, an external torque or a wrench component above it
        resets the observer, nothing is published. :attr:`terms` is ``(M(q), G(q), τ,
        checked)`` when the compiled step computed them with the observer (else ``None``):
        the node's mass matrix and gravity outputs, which it then does not compute again,
        and with ``outputs`` (the node's feedforward arguments, ``None``: none) its
        rigid-body feedforward torques ``τ`` and ``checked``, ``_kernels.output_checks``'
        ``(outcome, peak)`` of them (each ``None`` when not computed).

        A sample that continues the observer's run is one compiled call, its checks included
        (the node's per message: the Python around it costs more than the kernel when its
        code is not in the cache); any other takes :meth:`_checked_step`. No path raises a
        numpy warning for NaN/Inf.
        """
        self.terms = None
        if tau is None or not self.enabled or self.observer is None:
            return None
        if self._velocity_missing:  # q̇ = 0 was merged for some joint: r would be invented
            self._velocity_missing = False
            self.without_velocity += 1
            # why it waits (idle or not); the next estimate says 'running' again
            idle = self.note.startswith('idle: ')
            self.note = f'idle: {WITHOUT_VELOCITY}' if idle else WITHOUT_VELOCITY
            return None
        stamped = stamp_ok(stamp)
        t = stamp if stamped else now
        last = self.observer.last_time
        if last is not None and stamped == self._stamped and 0.0 < t - last <= (
            self.settings.state_timeout
        ):  # the common case: one call
            estimate = self._step(t, t - last, q, qd, tau, bound, outputs)
        else:
            estimate = self._checked_step(t, stamped, q, qd, tau, bound)
        if estimate is not None:
            self._announced, self._estimated_at = True, now
        return estimate

    def _step(self, t, h, q, qd, tau, bound: float, outputs):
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
        if done == _kernels.STEP_NO_WINDOW:  # the ring was full: it grows first
            window.append(t, q, qd, tau, t - self.settings.window)
        elif done == _kernels.STEP_REFUSED:
            self._refuse(tau.tolist(), peak, bound)
            return None
        elif done != _kernels.STEP_DONE:
            return self._checked_step(t, self._stamped, q, qd, tau, bound)
        if self._lam2 == 0.0:
            # the kernel's wrench is the damped one only: the pseudo-inverse of the step's
            # Jacobian here (numpy's SVD, as external_wrench; doc/effort.md has its cost)
            wrench = wrench_from_jacobian(self.observer.jacobian, r, 0.0)
            wrench_peak = float(np.abs(wrench).max())  # NaN stays NaN
            if not wrench_peak <= peak:
                peak = wrench_peak
        if self.model.more_tips:  # a tree: every tip's wrench (the kernel's is the first's)
            wrench = tips_wrench(self.model, q, r, self.damping)
            wrench_peak = float(np.abs(wrench).max())  # NaN stays NaN: refused below
            if not wrench_peak <= peak:
                peak = wrench_peak
        tau_ff = outputs[_FEEDFORWARD_TAU] if outputs is not None and outputs[0] else None
        self.terms = (m, g, tau_ff, (outcome, out_peak) if outcome >= 0 else None)
        return self._estimate(r, wrench, t, bound, peak, top)

    def _checked_step(self, t, stamped: bool, q, qd, tau, bound: float):
        """Any other sample: the monitor's checks, reset rules and general update."""
        if self.observer.started and stamped != self._stamped:
            self.reset('time base changed (stamped / unstamped)')
        estimate = self.sample(t, q, qd, tau, bound)
        if self.observer.started:
            self._stamped = stamped
        terms = self.computed_terms
        self.terms = None if terms is None else (*terms, None, None)
        return estimate

    # -- payload
    def estimate_payload(self, link: str = '') -> PayloadEstimate:
        """
        Estimate the payload of tip ``link`` from the window (``payload.link``; '' the only tip).

        :class:`PayloadError` with the reason (a tree's ``link`` not naming one of its tips).
        """
        if self.model is None:
            raise PayloadError('no model yet')
        try:
            tip = payload_tip(self.model, link)
        except ModelError as exc:
            raise PayloadError(str(exc)) from None
        if tip is None:
            raise PayloadError(
                f'payload.link: the model has several tips {list(self.model.tips)}: name the '
                'one carrying the payload'
            )
        if len(self.window) < 3:
            raise PayloadError(
                'no joint states with effort for every model joint in the window '
                f'(payload_estimation.window = {self.settings.window:g} s)'
            )
        return self.window.estimate(tip)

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
            'samples_without_velocity': str(self.without_velocity),
        }
        if self.model is not None and self.last is not None:
            values['gain'] = repr(self.settings.gain)
            for name, r, th in zip(self.model.joint_names, self.last.residual, self.thresholds):
                values[f'{name}.external_torque'] = f'{r:.6g}'
                values[f'{name}.threshold'] = f'{th:.6g}'
        if self.model is not None and self.collision:
            return 'external_torque', 1, 'collision: external torque above the threshold', values
        return 'external_torque', 0, self.note if self.enabled else DISABLED, values
