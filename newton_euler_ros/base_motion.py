"""
The motion of the robot's root frame {0} from a base IMU (ROS-free, numpy only).

Conventions (root frame {0} = the model's base frame; IMU frame {s})
--------------------------------------------------------------------
* The IMU is mounted rigidly on the root link at ``xyz`` (its origin ``r`` in {0}, m) with
  orientation ``rpy`` (URDF roll-pitch-yaw of {s} in {0}): ``R = Rz(yaw) Ry(pitch) Rx(roll)``
  turns IMU components into root components, ``v_0 = R v_s``.
* The IMU reports its **specific force** ``f = a − g`` (``sensor_msgs/Imu.linear_acceleration``
  as drivers publish it): at rest on a level base ``f = (0, 0, +9.81)``, pointing up. It cannot
  tell gravity from acceleration (the equivalence principle), so neither can this module.
* ``ω₀ = R ω_s`` (a rigid body has one angular velocity, whichever frame measures it);
  ``ω̇₀`` is ω₀ differentiated by :class:`ImuDifferentiator`.
* The root origin's specific force, the IMU's moved from ``r`` to the origin (rigid body,
  ``a_s = a₀ + ω̇₀ × r + ω₀ × (ω₀ × r)``)::

      f₀ = R f − ω̇₀ × r − ω₀ × (ω₀ × r)

* Craig's outward recursion starts from ``v̇₀ = a₀ − g`` (gravity as an upward acceleration of
  the base: ``v̇₀ = −g = (0, 0, +9.81)`` for a fixed level base). That is exactly ``f₀``:
  ``v̇₀ = +f₀``. The IMU's specific force *replaces* the model's gravity.

:class:`ImuBaseMotion` carries ``(ω₀, ω̇₀, v̇₀)`` as the kernels need them;
:meth:`ImuBaseMotion.split` gives an equivalent ``(gravity, BaseMotion)`` pair in the model's
convention (:class:`BaseMotion` ``linear_acceleration`` = ``a₀``, gravity excluded), for any
gravity the caller chooses: only ``a₀ − g`` enters the joint torques.
"""

from __future__ import annotations

import math
import typing

import numpy as np

from . import _backend
from . import _kernels
from .transforms import rpy_matrix

__all__ = [
    'BaseMotion',
    'ImuBaseMotion',
    'ImuMount',
    'ImuRejected',
    'ImuDifferentiator',
    'BaseImu',
    'check_imu_sample',
    'base_motion_from_imu',
    'MAX_SPECIFIC_FORCE',
    'MAX_ANGULAR_VELOCITY',
    'MAX_ANGULAR_ACCELERATION',
    'MAX_MOUNT_DISTANCE',
]

STANDARD_GRAVITY = 9.80665  # m/s²
#: |f| bound [m/s²], 20 g: MEMS IMUs saturate at ±2 .. ±16 g, so a larger reading is a fault
#: or a unit error (mg or ft/s² reported as m/s²); an arm on a base accelerating like that
#: has no meaningful feed-forward
MAX_SPECIFIC_FORCE = 20.0 * STANDARD_GRAVITY
#: |ω| bound [rad/s]: the largest common gyro range is ±2000 °/s = 34.9 rad/s; above 50 rad/s
#: the value is a fault or deg/s reported as rad/s
MAX_ANGULAR_VELOCITY = 50.0
#: |ω̇| bound [rad/s²] on the differentiated value: a 50 rad/s swing in 5 ms; a larger slope
#: comes from a glitch in ω, not from a robot's base
MAX_ANGULAR_ACCELERATION = 1.0e4
#: |xyz| bound [m] of the IMU's mount on the root link
MAX_MOUNT_DISTANCE = 100.0


class ImuRejected(ValueError):
    """An IMU sample or mount refused: ``field`` names the input, ``reason`` says why."""

    def __init__(self, field: str, reason: str):
        super().__init__(f'{field}: {reason}')
        self.field = field
        self.reason = reason


class BaseMotion(typing.NamedTuple):
    """
    The root frame's motion in the model's convention (root-frame components).

    ``angular_velocity`` [rad/s], ``angular_acceleration`` [rad/s²], ``linear_acceleration``
    [m/s²]: the root origin's acceleration ``a₀``, gravity excluded (the model's gravity
    still applies: Craig's ``v̇₀ = a₀ − g``).
    """

    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    linear_acceleration: np.ndarray

    def craig_initial(self, gravity) -> tuple:
        """``(ω₀, ω̇₀, v̇₀)`` of the outward recursion, ``v̇₀ = a₀ − gravity``."""
        acceleration = self.linear_acceleration - np.asarray(gravity, dtype=float)
        return self.angular_velocity, self.angular_acceleration, acceleration


class ImuBaseMotion(typing.NamedTuple):
    """
    The root frame's motion from an IMU (root-frame components), gravity included.

    ``base_acceleration`` is Craig's ``v̇₀ = a₀ − g = f₀`` [m/s²], the root origin's specific
    force: ``(0, 0, +9.81)`` at rest on a level base.
    """

    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    base_acceleration: np.ndarray

    def craig_initial(self) -> tuple:
        """``(ω₀, ω̇₀, v̇₀)`` of the outward recursion."""
        return self.angular_velocity, self.angular_acceleration, self.base_acceleration

    def split(self, gravity=None) -> tuple:
        """
        ``(gravity, BaseMotion)`` with ``linear_acceleration − gravity = v̇₀``.

        ``gravity=None``: all of ``v̇₀`` as gravity, ``gravity = −f₀`` and no linear
        acceleration (what a caller with only a gravity setting can use, exact when ω₀ and
        ω̇₀ are zero). A given gravity (e.g. the model's): ``linear_acceleration = f₀ + g``.
        """
        if gravity is None:
            gravity = -self.base_acceleration
        gravity = np.asarray(gravity, dtype=float)
        motion = BaseMotion(
            self.angular_velocity, self.angular_acceleration, self.base_acceleration + gravity
        )
        return gravity, motion


def _vector(field: str, value, bound: float) -> np.ndarray:
    """``value`` as a finite float 3-vector of norm ≤ ``bound``, or :class:`ImuRejected`."""
    try:  # an array's tolist and map: 0.7 against 1.9 us for a generator of float() (measured)
        x, y, z = map(float, value.tolist() if type(value) is np.ndarray else value)
    except (TypeError, ValueError):
        raise ImuRejected(field, 'not three numbers') from None
    norm = math.sqrt(x * x + y * y + z * z)  # inf or nan for any non-finite component
    if not math.isfinite(norm):
        raise ImuRejected(field, 'not finite')
    if norm > bound:
        raise ImuRejected(field, f'|{field}| = {norm:.4g} above the plausible {bound:.4g}')
    return np.array((x, y, z))


def check_imu_sample(specific_force, angular_velocity) -> tuple:
    """
    ``(f, ω)`` as float 3-vectors, or :class:`ImuRejected` naming the field.

    Refused: not three numbers, non-finite, ``|f| >`` :data:`MAX_SPECIFIC_FORCE` (20 g),
    ``|ω| >`` :data:`MAX_ANGULAR_VELOCITY` (50 rad/s).
    """
    return (
        _vector('linear_acceleration', specific_force, MAX_SPECIFIC_FORCE),
        _vector('angular_velocity', angular_velocity, MAX_ANGULAR_VELOCITY),
    )


class ImuMount(typing.NamedTuple):
    """The IMU frame's pose in the root frame: ``rotation`` R (IMU → root), ``position`` r."""

    rotation: np.ndarray
    position: np.ndarray

    @classmethod
    def from_xyz_rpy(cls, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> 'ImuMount':
        """Build the mount from URDF ``xyz`` [m], ``rpy`` [rad]; :class:`ImuRejected` if bad."""
        position = _vector('xyz', xyz, MAX_MOUNT_DISTANCE)
        angles = _vector('rpy', rpy, math.inf)
        return cls(rpy_matrix(angles), position)


def base_motion_from_imu(
    mount: ImuMount, specific_force, angular_velocity, angular_acceleration
) -> ImuBaseMotion:
    """
    Return the root motion of one checked sample.

    ``f``, ``ω`` in the IMU frame, ``ω̇₀`` in the root frame.

    ``ω₀ = R ω``; ``v̇₀ = f₀ = R f − ω̇₀ × r − ω₀ × (ω₀ × r)``.
    """
    # on Python floats: 5 us against 17 us for numpy's products and cross products on
    # 3-vectors (measured); the same operations in the same order
    rotation, position = mount
    rows = rotation.tolist()
    r = position.tolist()
    omega = _rotated(rows, angular_velocity)
    omega_dot = _floats(angular_acceleration)
    at_imu = _rotated(rows, specific_force)
    tangential = _cross(omega_dot, r)
    centripetal = _cross(omega, _cross(omega, r))
    f0 = [a - t - c for a, t, c in zip(at_imu, tangential, centripetal)]
    return ImuBaseMotion(np.array(omega), np.array(omega_dot), np.array(f0))


def _floats(v) -> tuple:
    """Return the 3-vector ``v`` as three Python floats."""
    x, y, z = v.tolist() if type(v) is np.ndarray else (float(c) for c in v)
    return x, y, z


def _rotated(rows, v) -> tuple:
    """Return ``R v`` for ``R`` as nested floats."""
    x, y, z = _floats(v)
    (a, b, c), (d, e, f), (g, h, i) = rows
    return a * x + b * y + c * z, d * x + e * y + f * z, g * x + h * y + i * z


def _cross(a, b) -> tuple:
    """Return ``a × b`` of two float 3-tuples."""
    ax, ay, az = a
    bx, by, bz = b
    return (ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx)


class ImuDifferentiator:
    """
    Causal ``ω̇`` estimate: the least-squares slope of ω over the last ``window`` seconds.

    The slope of a straight line fitted to the samples stamped within ``window`` of the newest
    one, with their real stamps (irregular rates need nothing special). A constant ω̇ is
    recovered exactly once the window is settled; in general the estimate is the ω̇ at the
    window's mean stamp, so its delay is half the window for even sampling (10 ms for the
    default 20 ms). White noise of standard deviation σ on ω gives a slope of standard
    deviation ``σ / sqrt(Σ (t_i − t̄)²)`` (:meth:`noise_gain`): for the default window at
    1 kHz (21 samples) that is ``36 σ`` per second, e.g. 0.07 rad/s² for σ = 2e-3 rad/s. A
    first-order low-pass on the finite difference with the same delay (time constant 9.5 ms)
    gives ``102 σ`` (both measured on simulated white noise).

    Rules on stamps (seconds, any epoch): a **duplicate** stamp is dropped (the window is
    unchanged); a stamp **earlier** than the last (time went back: a bag looped, a simulator
    reset) or **later by more than** ``gap_timeout`` starts a new window from this sample. The
    estimate is zero until the window is settled: at least two samples spanning at least half
    the window. ``last_event`` says what the last :meth:`update` did to the window.
    """

    #: the most samples a window holds (bounds the cost of one update: 21 at 1 kHz)
    CAPACITY = 256

    def __init__(self, window: float = 0.02, gap_timeout: float = 0.1):
        if not (math.isfinite(window) and window > 0.0):
            raise ValueError(f'window: {window!r} s is not a positive duration')
        if not (math.isfinite(gap_timeout) and gap_timeout >= window):
            raise ValueError(f'gap_timeout: {gap_timeout!r} s is shorter than the window')
        self.window = float(window)
        self.gap_timeout = float(gap_timeout)
        # the window is [_start, _end) of buffers twice its capacity: appending writes past
        # _end (a trial that a refusal simply forgets), moving back to the front is rare
        self._stamps = np.empty(2 * self.CAPACITY)
        self._omegas = np.empty((2 * self.CAPACITY, 3))
        self._start = self._end = 0
        self._estimate = np.zeros(3)
        self.last_event: str | None = None
        self.resets = 0

    def reset(self):
        """Forget every sample (the estimate is zero until settled again)."""
        self._start = self._end = 0
        self._estimate = np.zeros(3)

    @property
    def last_stamp(self) -> float | None:
        """Stamp of the newest sample in the window (None when empty)."""
        return float(self._stamps[self._end - 1]) if self._end > self._start else None

    @property
    def samples(self) -> int:
        """How many samples the window holds."""
        return self._end - self._start

    @property
    def settled(self) -> bool:
        """At least two samples spanning at least half the window."""
        return self._settled(self._start, self._end)

    def _settled(self, start: int, end: int) -> bool:
        span = self._stamps[end - 1] - self._stamps[start]
        return end - start >= 2 and span >= 0.5 * self.window

    def _event(self, stamp: float) -> str | None:
        last = self.last_stamp
        if last is None:
            return None
        if stamp == last:
            return 'duplicate stamp'
        if stamp < last:
            return 'time went back'
        if stamp - last > self.gap_timeout:
            return 'gap'
        return None

    def _to_front(self):
        kept = self._end - self._start
        self._stamps[:kept] = self._stamps[self._start:self._end]
        self._omegas[:kept] = self._omegas[self._start:self._end]
        self._start, self._end = 0, kept

    def _trial(self, stamp: float, omega, restart: bool) -> int:
        """Write the sample after the window; return where the new window starts."""
        if self._end == len(self._stamps):
            self._to_front()
        start = self._end if restart else self._start
        self._stamps[self._end] = stamp
        self._omegas[self._end] = omega
        end = self._end + 1
        start = max(start, end - self.CAPACITY)
        oldest = stamp - self.window
        while self._stamps[start] < oldest:  # amortized O(1): each sample leaves once
            start += 1
        return start

    def update(self, stamp: float, angular_velocity, *, bound: float = math.inf) -> np.ndarray:
        """
        Add ω (root frame) at ``stamp`` [s]; return the ω̇ estimate (a copy).

        A non-finite ω or stamp, or an estimate of norm above ``bound``, is refused
        (:class:`ImuRejected` naming the field) and the window stays as it was.
        """
        stamp = float(stamp)
        if not math.isfinite(stamp):
            raise ImuRejected('stamp', 'not finite')
        omega = _vector('angular_velocity', angular_velocity, math.inf)  # no NaN in the window
        event = self._event(stamp)
        if event == 'duplicate stamp':
            self.last_event = event
            return self._estimate.copy()
        start = self._trial(stamp, omega, restart=event is not None)
        end = self._end + 1
        estimate = self._slope(start, end) if self._settled(start, end) else np.zeros(3)
        _vector('angular_acceleration', estimate, bound)
        self._start, self._end, self._estimate = start, end, estimate
        self.last_event = event
        self.resets += event is not None
        return estimate.copy()

    def _centred_stamps(self, start: int, end: int) -> np.ndarray:
        # relative to the first (exact for close stamps), then centred: an epoch stamp's
        # rounding would otherwise leave Σ t ≠ 0 at ~1e-7 s
        stamps = self._stamps[start:end] - self._stamps[start]
        return stamps - stamps.sum() / (end - start)  # sum/n: ndarray.mean costs 2x more

    def _slope(self, start: int, end: int) -> np.ndarray:
        # one kernel call (compiled: about 1 us; numpy's six calls on 21 samples took 22 us)
        jit = _backend.compiled()
        slope = np.zeros(3)
        (_kernels if jit is None else jit).window_slope(
            self._stamps, self._omegas, start, end, slope
        )
        return slope

    def noise_gain(self) -> float:
        """Slope std per unit ω std [1/s] for the current window (inf when not settled)."""
        if not self.settled:
            return math.inf
        t = self._centred_stamps(self._start, self._end)
        return 1.0 / math.sqrt(float(t @ t))

    def delay(self) -> float:
        """How far the estimate lags the newest sample [s]: newest stamp − mean stamp."""
        if not self.samples:
            return 0.0
        stamps = self._stamps[self._start:self._end]
        return float(stamps[-1] - stamps.mean())

    def fresh(self, now: float, state_timeout: float) -> bool:
        """Whether the newest sample is at most ``state_timeout`` from ``now`` (either way)."""
        last = self.last_stamp
        return last is not None and abs(float(now) - last) <= state_timeout


class BaseImu:
    """
    One base IMU: checked samples in, :class:`ImuBaseMotion` out (never a non-finite value).

    ``update`` refuses a bad sample with :class:`ImuRejected` and leaves the state as it was;
    ``motion`` is the last good result (None before the first), ``fresh`` tells whether it
    may still be used.
    """

    def __init__(self, mount: ImuMount, differentiator: ImuDifferentiator | None = None):
        self.mount = mount
        self.differentiator = differentiator or ImuDifferentiator()
        self.motion: ImuBaseMotion | None = None

    def update(self, stamp: float, specific_force, angular_velocity) -> ImuBaseMotion:
        """Check one sample (IMU frame), differentiate ω₀, return the root's motion."""
        force, omega = check_imu_sample(specific_force, angular_velocity)
        omega_dot = self.differentiator.update(
            stamp, self.mount.rotation @ omega, bound=MAX_ANGULAR_ACCELERATION
        )
        # finite by construction: every input bounded, the mount too
        self.motion = base_motion_from_imu(self.mount, force, omega, omega_dot)
        return self.motion

    def fresh(self, now: float, state_timeout: float) -> bool:
        """Whether the last good sample is at most ``state_timeout`` from ``now``."""
        return self.motion is not None and self.differentiator.fresh(now, state_timeout)
