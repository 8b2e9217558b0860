"""
The node's base IMU (``~/base_imu``), without ROS: :class:`BaseImuInput`.

With ``base_imu.enabled``, every accepted ``sensor_msgs/Imu`` goes through
:class:`~newton_euler_ros.base_motion.BaseImu` (the mount ``base_imu.xyz``/``rpy``, ω₀
differentiated over ``base_imu.derivative_window``): the root frame's motion, its specific
force in place of ``robot.gravity``. While the last accepted sample arrived at most
``state_timeout`` ago, :meth:`BaseImuInput.base` gives that motion to the feed-forward, the
gravity compensation, the observer and the payload window; otherwise (stale, or nothing yet)
``None``: the model's gravity on a fixed base, counted in :attr:`BaseImuInput.fallbacks`, said
once in the log (:func:`~.stack.input_warnings`) and in ``/diagnostics`` (:meth:`status`).

Rejections (``<reason>``: what the node does, doc/failure_behaviour.md): ``base_imu.non_finite``
(NaN/Inf in ``linear_acceleration`` or ``angular_velocity``, or a non-finite stamp),
``base_imu.implausible`` (``|f| > 20 g``, ``|ω| > 50 rad/s``, or the differentiated
``|ω̇| > 10^4 rad/s²``): the sample is dropped, the last good motion stays (until it is stale),
the control path goes on.
"""

from __future__ import annotations

import math

import numpy as np

from .inputs import Rejected
from .inputs import stamp_ok
from ..base_motion import BaseImu
from ..base_motion import ImuDifferentiator
from ..base_motion import ImuMount
from ..base_motion import ImuRejected

__all__ = ['BaseImuInput', 'IMU_REASONS', 'imu_mount']

#: every rejection reason of ``~/base_imu``
IMU_REASONS = ('base_imu.non_finite', 'base_imu.implausible')
#: a gap between two samples longer than this many windows restarts the differentiator
_GAP_WINDOWS = 5.0


def imu_mount(settings) -> ImuMount:
    """Return the mount of ``base_imu.xyz``/``rpy`` (checked: ranges of the settings table)."""
    return ImuMount.from_xyz_rpy(settings.imu_xyz, settings.imu_rpy)


def _rejected(exc: ImuRejected) -> Rejected:
    reason = IMU_REASONS[0] if exc.reason == 'not finite' else IMU_REASONS[1]
    return Rejected(reason, f'{exc.field}: {exc.reason}')


class BaseImuInput:
    """The base IMU of one node: samples in, the base motion (or the fallback) out."""

    def __init__(self, settings):
        self.settings = None
        self.fallbacks = 0  #: joint states answered with robot.gravity while enabled
        self.accepted = 0  #: samples taken
        self.received = -math.inf  #: arrival time (monotonic) of the last accepted sample
        self.stale = False  #: the last joint state fell back to robot.gravity
        self.configure(settings)

    def configure(self, settings) -> None:
        """Take new settings: another mount or window starts the differentiator over."""
        old = self.settings
        self.settings = settings
        self.enabled = settings.imu_enabled
        same = old is not None and (old.imu_xyz, old.imu_rpy, old.imu_window) == (
            settings.imu_xyz, settings.imu_rpy, settings.imu_window
        )
        if not same:
            window = settings.imu_window
            self.imu = BaseImu(
                imu_mount(settings), ImuDifferentiator(window, _GAP_WINDOWS * window)
            )
            self.received = -math.inf

    def on_imu(self, specific_force, angular_velocity, stamp: float, now: float) -> None:
        """
        Take one sample (IMU frame; ``stamp`` header [s], 0: unstamped, ``now`` monotonic).

        Raises :class:`Rejected` (``base_imu.*``): the state stays as it was.
        """
        t = stamp if stamp_ok(stamp) else now
        try:
            self.imu.update(t, specific_force, angular_velocity)
        except ImuRejected as exc:
            raise _rejected(exc) from None
        self.accepted += 1
        self.received = now

    def fresh(self, now: float) -> bool:
        """Tell whether the last accepted sample arrived at most ``state_timeout`` ago."""
        return (
            self.imu.motion is not None and now - self.received <= self.settings.state_timeout
        )

    def base(self, now: float) -> tuple | None:
        """
        Return Craig's ``(ω₀, ω̇₀, v̇₀)`` of the IMU for ``gravity=False``, or None.

        None: disabled, or stale / nothing yet (then :attr:`stale` and one more fallback).
        """
        if not self.enabled:
            return None
        if self.fresh(now):
            self.stale = False
            return self.imu.motion.craig_initial()
        self.stale = True
        self.fallbacks += 1
        return None

    def status(self, now: float) -> tuple[str, int, str, dict]:
        """``(name, level, message, values)`` of the base IMU for /diagnostics."""
        timeout = self.settings.state_timeout
        values = {
            'enabled': str(self.enabled),
            'samples': str(self.accepted),
            'fallbacks_to_robot_gravity': str(self.fallbacks),
            'derivative_window_s': repr(self.settings.imu_window),
        }
        if not self.enabled:
            return 'base_imu', 0, 'disabled (base_imu.enabled is false)', values
        motion = self.imu.motion
        if motion is not None:
            for name, v in zip(('angular_velocity', 'angular_acceleration', 'base_acceleration'),
                               motion):
                values[name] = ', '.join(f'{x:.6g}' for x in np.asarray(v).tolist())
            values['age_s'] = f'{now - self.received:.3g}'
        if self.fresh(now):
            return 'base_imu', 0, 'fresh: the base motion comes from the IMU', values
        what = 'no sample yet' if motion is None else f'stale (> {timeout:g} s, state_timeout)'
        return 'base_imu', 1, f'{what}: robot.gravity on a fixed base instead', values
