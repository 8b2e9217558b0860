"""
The node's wrist force/torque sensor (``~/wrench_in``), without ROS: :class:`FtSensorInput`.

With ``ft_sensor.enabled``, every accepted ``geometry_msgs/WrenchStamped`` (the wrench the tool
side exerts on the sensor, sensor frame) becomes ``~/wrench_compensated`` = measurement − bias −
the tool's load (:func:`~newton_euler_ros.ft_sensor.tool_load`: the payload beyond the sensor,
its weight and its inertial wrench from the arm's motion at the last joint state: ``q``, ``q̇``
and the desired accelerations while fresh, else ``q̈`` differentiated from the last two joint
states (:meth:`FtSensorInput.joint_state`), else ``q̈ = 0``; with a fresh base IMU its base
motion). :meth:`FtSensorInput.set_bias` (``~/bias_ft_sensor``) sets the bias from the samples of
the last :data:`BIAS_WINDOW` seconds with each sample's tool load taken out, so the sensor can
be zeroed at any pose, nothing touching the tool.

Rejections (doc/failure_behaviour.md): ``wrench_in.non_finite``, ``wrench_in.wrong_frame``
(a ``header.frame_id`` other than ``ft_sensor.frame_id`` or ``''``), ``wrench_in.no_state``
(no complete, fresh joint state to compute the tool's load at); ``bias_ft_sensor.no_data``
(no accepted sample in the window). Nothing is published for a rejected message; the bias and
the control path are unchanged.
"""

from __future__ import annotations

from collections import deque
import math

import numpy as np

from .inputs import Rejected
from .report import clip
from ..ft_sensor import SensorMount
from ..ft_sensor import Tool
from ..ft_sensor import tool_load
from ..model import ModelError
from ..model import RobotModel

__all__ = ['BIAS_WINDOW', 'FT_REASONS', 'FtSensorInput', 'check_link', 'sensor_link_of']

#: [s] the bias is the mean of the last this many seconds of samples (tool load taken out)
BIAS_WINDOW = 0.5
#: samples kept for the bias: 0.5 s of a 7 kHz sensor (ATI's Net F/T streams up to 7 kHz)
_MAX_SAMPLES = 3500
#: every rejection reason of ``~/wrench_in`` and ``~/bias_ft_sensor``
FT_REASONS = (
    'wrench_in.non_finite',
    'wrench_in.wrong_frame',
    'wrench_in.no_state',
    'bias_ft_sensor.no_data',
    'bias_ft_sensor.disabled',
)


def sensor_link_of(settings) -> str:
    """Return the name of the chain's tip link (the only link a sensor may be on)."""
    return settings.tip_link if (settings.source == 'urdf' and settings.tip_link) else 'tool'


def check_link(settings) -> None:
    """Refuse a sensor off a chain's tip or on a tree: :class:`ModelError` naming why."""
    link, tip = settings.ft_link, sensor_link_of(settings)
    if settings.ft_enabled and len(settings.tip_links) > 1:
        raise ModelError(
            'ft_sensor.enabled',
            'a tree (robot.tip_links): the F/T sensor compensation is for a chain; run it on '
            "the arm's chain (robot.tip_link = the sensor's arm tip)",
        )
    if settings.ft_enabled and link not in ('', tip):
        raise ModelError(
            'ft_sensor.link',
            f"{clip(link, 80)!r}: only the chain's tip link ({tip!r}) carries a sensor here "
            '(the tool beyond it is the payload)',
        )


class FtSensorInput:
    """The F/T sensor of one node: wrenches in, compensated wrenches out; the bias."""

    def __init__(self, model: RobotModel | None, settings):
        self.bias = np.zeros(6)
        self.bias_at: float | None = None  #: arrival time (monotonic) of the last bias set
        self.samples: deque = deque(maxlen=_MAX_SAMPLES)  #: (now, measured, load)
        #: q̈ differentiated from the last two joint states (None: not known)
        self.acceleration: np.ndarray | None = None
        self._last_rate = None  # (time, q̇, arrival) of the last joint state
        self.settings = None
        self.model = None
        self.configure(model, settings)

    def configure(self, model: RobotModel | None, settings) -> None:
        """Take a model and settings (another mount or tool: the window starts over)."""
        check_link(settings)
        old = self.settings
        mount_changed = old is None or (old.ft_xyz, old.ft_rpy) != (
            settings.ft_xyz, settings.ft_rpy
        )
        self.settings = settings
        self.enabled = settings.ft_enabled
        if mount_changed:
            self.mount = SensorMount.from_xyz_rpy(settings.ft_xyz, settings.ft_rpy)
        if mount_changed or model is not self.model:
            self.model = model
            self.tool = None if model is None else Tool.from_payload(model, self.mount)
            self.samples.clear()
            self.acceleration = self._last_rate = None

    def joint_state(self, qd: np.ndarray, t: float, now: float) -> None:
        """
        Take the merged q̇ of a joint state at ``t`` [s]: :attr:`acceleration` differentiated.

        The backward difference of the last two joint states with different times ``t``
        (stamps, or arrival times), at most ``state_timeout`` apart and arrived at most
        ``state_timeout`` apart (``now``, monotonic: a stream that paused starts over), else
        not known: for a wrench without desired accelerations. Its delay is half a
        joint-state period; noise σ on q̇ gives σ·√2/Δt on q̈.
        """
        last = self._last_rate
        if last is not None and t == last[0]:
            return  # the same instant (a message merged into it): nothing new
        timeout = self.settings.state_timeout
        h = None if last is None else t - last[0]
        if h is not None and 0.0 < h <= timeout and now - last[2] <= timeout:
            self.acceleration = (qd - last[1]) / h
        else:
            self.acceleration = None
        self._last_rate = (t, qd.copy(), now)

    def on_wrench(self, force, torque, frame_id: str, now: float, state) -> np.ndarray:
        """
        Return the compensated wrench ``[f; t]`` (sensor frame) of one measurement.

        ``state``: ``(q, q̇, q̈, base)`` of the arm now (``base``: library convention, None: a
        fixed base), or None (no fresh, complete joint state). Raises :class:`Rejected`.
        """
        measured = np.array((*force, *torque), dtype=float)
        if not math.isfinite(float(measured.sum())):  # NaN or Inf anywhere makes the sum so
            raise Rejected('wrench_in.non_finite', 'wrench.force/torque: non-finite value')
        expected = self.settings.ft_frame_id
        if frame_id not in ('', expected):
            raise Rejected(
                'wrench_in.wrong_frame',
                f'header.frame_id {clip(frame_id, 80)!r}: expected {expected!r} '
                "(ft_sensor.frame_id) or ''",
            )
        if state is None or self.model is None:
            raise Rejected(
                'wrench_in.no_state',
                'no complete, fresh joint state to compute the tool load at: nothing published',
            )
        q, qd, qdd, base = state
        load = tool_load(self.model, self.mount, self.tool, q, qd, qdd, base)
        self.samples.append((now, measured, load))
        return measured - self.bias - load

    def set_bias(self, now: float) -> str:
        """
        Set the bias from the last :data:`BIAS_WINDOW` s of samples; return what was set.

        ``bias = mean(measured − load)``: the mean of the sensor's reading with each sample's
        tool load taken out (the rule of :func:`~newton_euler_ros.ft_sensor.bias_from_window`,
        on the loads kept with each sample, so the moving base of a fresh IMU is in them too).
        Raises :class:`Rejected` ``bias_ft_sensor.no_data``.
        """
        recent = [(m, load) for t, m, load in self.samples if now - t <= BIAS_WINDOW]
        if not recent:
            raise Rejected(
                'bias_ft_sensor.no_data',
                f'no ~/wrench_in sample accepted in the last {BIAS_WINDOW:g} s '
                '(with a fresh joint state): bias unchanged',
            )
        bias = np.mean([m - load for m, load in recent], axis=0)
        self.bias, self.bias_at = bias, now
        values = ', '.join(f'{x:.4g}' for x in bias.tolist())
        return f'bias set from {len(recent)} samples: [{values}] (N, N·m; sensor frame)'

    def status(self, now: float) -> tuple[str, int, str, dict]:
        """``(name, level, message, values)`` of the F/T sensor for /diagnostics."""
        values = {
            'enabled': str(self.enabled),
            'frame_id': self.settings.ft_frame_id,
            'bias': ', '.join(f'{x:.6g}' for x in self.bias.tolist()),
            'bias_set': 'never' if self.bias_at is None else f'{now - self.bias_at:.3g} s ago',
            'tool_mass_kg': '' if self.tool is None else f'{self.tool.mass:.6g}',
            'window_samples': str(len(self.samples)),
        }
        if not self.enabled:
            return 'ft_sensor', 0, 'disabled (ft_sensor.enabled is false)', values
        if self.bias_at is None:
            return 'ft_sensor', 1, 'not biased yet (call ~/bias_ft_sensor)', values
        return 'ft_sensor', 0, 'compensating', values
