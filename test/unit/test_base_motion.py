"""
The base IMU's conversion to the root's motion: closed forms, the differentiator, bad input.

A synthetic IMU is a point ``r`` of a rigid root frame whose motion (ω₀, ω̇₀, a₀) and gravity
are known: it reads ``f = Rᵀ (a₀ + ω̇₀ × r + ω₀ × (ω₀ × r) − g)`` and ``ω = Rᵀ ω₀``.
"""

import math

from newton_euler_ros.base_motion import base_motion_from_imu
from newton_euler_ros.base_motion import BaseImu
from newton_euler_ros.base_motion import check_imu_sample
from newton_euler_ros.base_motion import ImuDifferentiator
from newton_euler_ros.base_motion import ImuMount
from newton_euler_ros.base_motion import ImuRejected
from newton_euler_ros.base_motion import MAX_ANGULAR_VELOCITY
from newton_euler_ros.base_motion import MAX_SPECIFIC_FORCE
from newton_euler_ros.model import RobotModel
from newton_euler_ros.transforms import rot_x
from newton_euler_ros.transforms import rpy_matrix
import numpy as np
import pytest

G = 9.81
LEVEL_GRAVITY = np.array([0.0, 0.0, -G])
TOL = 1e-12
MOUNT_XYZ = (0.2, -0.1, 0.05)
MOUNT_RPY = (0.3, -0.5, 1.2)


def imu_reading(mount, omega, omega_dot, accel, gravity):
    """``(f, ω)`` in the IMU frame of a root moving with (ω₀, ω̇₀, a₀) under ``gravity``."""
    rotation, r = mount
    at_imu = accel + np.cross(omega_dot, r) + np.cross(omega, np.cross(omega, r)) - gravity
    return rotation.T @ at_imu, rotation.T @ omega


def test_at_rest_on_a_level_base_the_base_acceleration_is_the_models_default_gravity_up():
    mount = ImuMount.from_xyz_rpy(MOUNT_XYZ, MOUNT_RPY)
    force, omega = imu_reading(mount, np.zeros(3), np.zeros(3), np.zeros(3), LEVEL_GRAVITY)
    motion = base_motion_from_imu(mount, force, omega, np.zeros(3))
    np.testing.assert_allclose(motion.base_acceleration, [0.0, 0.0, G], atol=TOL)
    model_default = -RobotModel.__dataclass_fields__['gravity'].default_factory()
    np.testing.assert_allclose(motion.base_acceleration, model_default, atol=1e-2)
    np.testing.assert_allclose(motion.angular_velocity, np.zeros(3), atol=TOL)


@pytest.mark.parametrize(
    'rpy, force, omega, expected_force, expected_omega',
    [
        # upside down (roll π): the IMU's z points down, so it reads gravity's reaction as −z
        ((math.pi, 0.0, 0.0), (0.0, 0.0, -G), (0.0, 0.0, -0.5), (0.0, 0.0, G), (0.0, 0.0, 0.5)),
        # yawed 90°: the IMU's x is the root's y
        ((0.0, 0.0, math.pi / 2), (1.0, 0.0, G), (0.3, 0.0, 0.0), (0.0, 1.0, G), (0.0, 0.3, 0.0)),
        # pitched 90°: the IMU's x is the root's −z
        ((0.0, math.pi / 2, 0.0), (-G, 0.0, 0.0), (0.0, 0.2, 0.0), (0.0, 0.0, G), (0.0, 0.2, 0.0)),
    ],
)
def test_the_mount_rpy_turns_imu_components_into_root_components_as_urdf_does(
    rpy, force, omega, expected_force, expected_omega
):
    motion = base_motion_from_imu(ImuMount.from_xyz_rpy((0, 0, 0), rpy), force, omega,
                                  np.zeros(3))
    np.testing.assert_allclose(motion.base_acceleration, expected_force, atol=TOL)
    np.testing.assert_allclose(motion.angular_velocity, expected_omega, atol=TOL)


def test_a_base_tilted_30_degrees_about_x_gives_the_rotated_gravity():
    tilt = rot_x(math.radians(30.0))  # root -> world
    gravity_in_root = tilt.T @ LEVEL_GRAVITY
    mount = ImuMount.from_xyz_rpy(MOUNT_XYZ, MOUNT_RPY)
    force, omega = imu_reading(mount, np.zeros(3), np.zeros(3), np.zeros(3), gravity_in_root)
    motion = base_motion_from_imu(mount, force, omega, np.zeros(3))
    expected = [0.0, G * math.sin(math.radians(30.0)), G * math.cos(math.radians(30.0))]
    np.testing.assert_allclose(motion.base_acceleration, expected, atol=TOL)
    gravity, base = motion.split()
    np.testing.assert_allclose(gravity, gravity_in_root, atol=TOL)
    np.testing.assert_allclose(base.linear_acceleration, np.zeros(3), atol=TOL)


def test_an_off_centre_rotated_imu_on_a_turning_base_gets_the_centripetal_correction():
    omega = np.array([0.4, -0.7, 2.5])  # constant: ω̇₀ = 0
    mount = ImuMount.from_xyz_rpy(MOUNT_XYZ, MOUNT_RPY)
    rotation, r = mount
    force, omega_imu = imu_reading(mount, omega, np.zeros(3), np.zeros(3), LEVEL_GRAVITY)
    motion = base_motion_from_imu(mount, force, omega_imu, np.zeros(3))
    np.testing.assert_allclose(motion.angular_velocity, omega, atol=TOL)
    by_hand = rotation @ force - np.cross(omega, np.cross(omega, r))
    np.testing.assert_allclose(motion.base_acceleration, by_hand, atol=TOL)
    np.testing.assert_allclose(motion.base_acceleration, -LEVEL_GRAVITY, atol=TOL)
    # without the correction the error is the centripetal acceleration at r (~0.7 m/s²)
    assert np.linalg.norm(rotation @ force + LEVEL_GRAVITY) > 0.5


def test_the_full_motion_is_recovered_and_the_split_keeps_a_minus_g():
    omega, omega_dot = np.array([0.4, -0.7, 2.5]), np.array([3.0, 1.0, -2.0])
    accel, gravity = np.array([1.5, -0.5, 0.8]), rpy_matrix((0.2, 0.1, 0.0)).T @ LEVEL_GRAVITY
    mount = ImuMount.from_xyz_rpy(MOUNT_XYZ, MOUNT_RPY)
    force, omega_imu = imu_reading(mount, omega, omega_dot, accel, gravity)
    motion = base_motion_from_imu(mount, force, omega_imu, omega_dot)
    np.testing.assert_allclose(motion.base_acceleration, accel - gravity, atol=TOL)
    chosen, base = motion.split(gravity)
    np.testing.assert_allclose(base.linear_acceleration, accel, atol=TOL)
    for a, b in zip(base.craig_initial(chosen), motion.craig_initial()):
        np.testing.assert_allclose(a, b, atol=TOL)


# ------------------------------------------------------------------------ differentiator
def _ramp(differentiator, omega_dot, stamps, offset=(0.1, -0.2, 0.3)):
    return [differentiator.update(t, np.add(offset, np.multiply(omega_dot, t))) for t in stamps]


def test_a_constant_angular_acceleration_is_recovered_once_settled_even_at_irregular_stamps():
    rng = np.random.default_rng(7)
    epoch = 1.7e9  # ROS stamps: the fit centres them, no digits lost
    stamps = epoch + np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 100))
    omega_dot = np.array([2.0, -3.0, 0.5])
    differentiator = ImuDifferentiator(window=0.02)
    settled_after = None
    for t in stamps:
        estimate = differentiator.update(t, np.multiply(omega_dot, t - epoch) + 0.1)
        if differentiator.settled and settled_after is None:
            settled_after = t - stamps[0]
            assert settled_after >= 0.01  # half the window
        if settled_after is not None:
            np.testing.assert_allclose(estimate, omega_dot, atol=1e-9)
        else:
            np.testing.assert_array_equal(estimate, np.zeros(3))
    assert settled_after < 0.012


def test_the_stated_noise_gain_and_delay_hold_at_1_khz():
    differentiator = ImuDifferentiator(window=0.02)
    stamps = np.arange(2000) * 1e-3
    sigma = 2e-3
    rng = np.random.default_rng(3)
    estimates = [differentiator.update(t, rng.normal(0.0, sigma, 3)) for t in stamps]
    assert differentiator.delay() == pytest.approx(0.010)
    assert differentiator.noise_gain() == pytest.approx(36.1, rel=0.01)
    measured = np.std(np.array(estimates[100:]))
    assert measured == pytest.approx(36.1 * sigma, rel=0.1)  # 5700 correlated draws


def test_duplicate_stamps_are_dropped_and_the_window_is_unchanged():
    differentiator = ImuDifferentiator(window=0.02)
    _ramp(differentiator, (1.0, 0.0, 0.0), np.arange(15) * 1e-3)
    before = differentiator.update(0.014, (99.0, 99.0, 99.0))
    assert differentiator.last_event == 'duplicate stamp'
    np.testing.assert_allclose(before, (1.0, 0.0, 0.0), atol=1e-9)
    after = _ramp(differentiator, (1.0, 0.0, 0.0), [0.015])[-1]
    np.testing.assert_allclose(after, (1.0, 0.0, 0.0), atol=1e-9)
    assert differentiator.resets == 0


@pytest.mark.parametrize('next_stamp, event', [(0.005, 'time went back'), (0.5, 'gap')])
def test_time_going_back_or_a_gap_longer_than_the_timeout_resets_the_window(next_stamp, event):
    differentiator = ImuDifferentiator(window=0.02, gap_timeout=0.1)
    _ramp(differentiator, (1.0, 0.0, 0.0), np.arange(30) * 1e-3)
    assert differentiator.settled
    estimate = _ramp(differentiator, (-5.0, 0.0, 0.0), [next_stamp])[-1]
    assert differentiator.last_event == event and differentiator.resets == 1
    assert not differentiator.settled
    np.testing.assert_array_equal(estimate, np.zeros(3))
    later = _ramp(differentiator, (-5.0, 0.0, 0.0), next_stamp + np.arange(1, 15) * 1e-3)
    np.testing.assert_allclose(later[-1], (-5.0, 0.0, 0.0), atol=1e-9)  # no old samples


def test_the_window_is_bounded_in_samples():
    differentiator = ImuDifferentiator(window=0.02)
    _ramp(differentiator, (1.0, 2.0, 3.0), np.arange(1000) * 1e-6)  # 1 MHz: 20001 per window
    assert differentiator.samples == ImuDifferentiator.CAPACITY
    assert differentiator.delay() == pytest.approx(127.5e-6)


def test_fresh_is_false_before_data_and_after_the_state_timeout():
    imu = BaseImu(ImuMount.from_xyz_rpy())
    assert not imu.fresh(0.0, 0.1)
    imu.update(10.0, (0.0, 0.0, G), (0.0, 0.0, 0.0))
    assert imu.fresh(10.05, 0.1) and imu.fresh(9.95, 0.1)
    assert not imu.fresh(10.2, 0.1)


# ------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    'force, omega, field',
    [
        ((0.0, math.nan, G), (0.0, 0.0, 0.0), 'linear_acceleration'),
        ((0.0, 0.0, G), (math.inf, 0.0, 0.0), 'angular_velocity'),
        ((0.0, 0.0, 1.01 * MAX_SPECIFIC_FORCE), (0.0, 0.0, 0.0), 'linear_acceleration'),
        ((0.0, 0.0, G), (0.0, 1.01 * MAX_ANGULAR_VELOCITY, 0.0), 'angular_velocity'),
        ((0.0, G), (0.0, 0.0, 0.0), 'linear_acceleration'),
        ((0.0, 0.0, G), ('x', 0.0, 0.0), 'angular_velocity'),
    ],
)
def test_bad_samples_are_refused_naming_the_field_and_the_state_is_kept(force, omega, field):
    with pytest.raises(ImuRejected) as refused:
        check_imu_sample(force, omega)
    assert refused.value.field == field and str(refused.value).startswith(field)
    imu = BaseImu(ImuMount.from_xyz_rpy())
    good = imu.update(1.0, (0.0, 0.0, G), (0.0, 0.0, 0.1))
    with pytest.raises(ImuRejected):
        imu.update(1.001, force, omega)
    assert imu.motion is good and imu.differentiator.last_stamp == 1.0


def test_an_implausible_angular_acceleration_is_refused_and_the_window_kept():
    imu = BaseImu(ImuMount.from_xyz_rpy(), ImuDifferentiator(window=0.002, gap_timeout=0.1))
    for t in np.arange(3) * 1e-3:
        imu.update(t, (0.0, 0.0, G), (0.0, 0.0, -45.0))
    with pytest.raises(ImuRejected, match='angular_acceleration'):
        imu.update(0.003, (0.0, 0.0, G), (0.0, 0.0, 45.0))  # 90 rad/s in 1 ms
    assert imu.differentiator.last_stamp == pytest.approx(0.002)
    assert np.all(np.isfinite(imu.motion.base_acceleration))


@pytest.mark.parametrize(
    'xyz, rpy, field',
    [((0.0, math.nan, 0.0), (0, 0, 0), 'xyz'), ((0, 0, 0), (0, 0), 'rpy'),
     ((1e3, 0, 0), (0, 0, 0), 'xyz'), ((0, 0, 0), (0, math.inf, 0), 'rpy')],
)
def test_a_bad_mount_is_refused_naming_the_field(xyz, rpy, field):
    with pytest.raises(ImuRejected) as refused:
        ImuMount.from_xyz_rpy(xyz, rpy)
    assert refused.value.field == field


def test_the_differentiator_alone_keeps_non_finite_values_out_of_its_window():
    differentiator = ImuDifferentiator(window=0.02)
    _ramp(differentiator, (1.0, 0.0, 0.0), np.arange(5) * 1e-3)  # not settled yet
    with pytest.raises(ImuRejected, match='angular_velocity'):
        differentiator.update(0.005, (math.nan, 0.0, 0.0))
    later = _ramp(differentiator, (1.0, 0.0, 0.0), np.arange(5, 20) * 1e-3)
    np.testing.assert_allclose(later[-1], (1.0, 0.0, 0.0), atol=1e-9)


@pytest.mark.parametrize('stamp', [math.nan, math.inf])
def test_a_non_finite_stamp_is_refused(stamp):
    imu = BaseImu(ImuMount.from_xyz_rpy())
    with pytest.raises(ImuRejected, match='stamp'):
        imu.update(stamp, (0.0, 0.0, G), (0.0, 0.0, 0.0))
    assert imu.motion is None
