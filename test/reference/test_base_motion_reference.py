"""
The moving-base reference (test/helpers/base_reference.py) checked, and the IMU chain with it.

* A one-link pendulum on a base that accelerates and turns, against its closed form, and on a
  tilted base in any motion against MuJoCo's inverse dynamics (a free joint).
* Bases at rest or in pure translation against the library's fixed-base RNEA (the translation
  as a changed gravity ``g − a₀``): on ``test/urdf/arm_fixed.urdf`` and on a DH config written
  as URDF by ``RobotModel.to_urdf``. This fixes the helper's joint order and conventions.
* The identities the library's kernels must satisfy once they take a base motion: a tilted
  base under gravity g equals a level base under the rotated gravity; only ``a₀ − g`` enters.
* An IMU on the turning, tilted base read through ``base_motion``: its ``v̇₀`` replaces gravity.
"""

import math

from helpers import load
from helpers import ROOT
from helpers.base_reference import pinocchio_joint_torques_with_base
from newton_euler_ros import dynamics as dyn
from newton_euler_ros.base_motion import BaseImu
from newton_euler_ros.base_motion import ImuDifferentiator
from newton_euler_ros.base_motion import ImuMount
from newton_euler_ros.model import RobotModel
from newton_euler_ros.transforms import rot_x
from newton_euler_ros.transforms import rpy_matrix
import numpy as np
import pytest

pytest.importorskip('pinocchio')

TOL = 1e-9
ARM = ROOT / 'test' / 'urdf' / 'arm_fixed.urdf'
GRAVITY = np.array([0.0, 0.0, -9.81])
MASS, LENGTH, INERTIA = 1.7, 0.6, 0.02  # the pendulum: point-like bob, isotropic inertia
PENDULUM_TEMPLATE = f"""<?xml version="1.0"?>
<robot name="pendulum">
  {{mount}}<link name="base"/>
  <joint name="pivot" type="revolute">
    <parent link="base"/><child link="bob"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="100" lower="-3" upper="3" velocity="5"/>
  </joint>
  <link name="bob">
    <inertial>
      <origin xyz="0 0 {-LENGTH}" rpy="0 0 0"/><mass value="{MASS}"/>
      <inertia ixx="{INERTIA}" iyy="{INERTIA}" izz="{INERTIA}" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
"""
#: the pendulum as given, and with the root frame ``base`` fixed off the URDF's root link (so the
#: free flyer sits elsewhere: the base motion must move to it as a rigid transformation)
PENDULUMS = {
    'root': PENDULUM_TEMPLATE.format(mount=''),
    'mounted': PENDULUM_TEMPLATE.format(mount=(
        '<link name="carrier"/><joint name="carrier_to_base" type="fixed"><parent '
        'link="carrier"/><child link="base"/><origin xyz="0.3 -0.2 0.1" rpy="0.5 0.2 -0.7"/>'
        '</joint>'
    )),
}
PENDULUM = PENDULUMS['root']


def _motion(seed):
    rng = np.random.default_rng(seed)
    return tuple(rng.uniform(-2.0, 2.0, 3) for _ in range(3))


def _state(dof, seed):
    rng = np.random.default_rng(seed)
    return tuple(rng.uniform(-1.5, 1.5, dof) for _ in range(3))


def _pendulum_closed_form(theta, theta_dot, theta_ddot, motion, g0):
    """
    τ of the pivot (axis y through the root origin, bob at ``Ry(θ) (0, 0, −l)``).

    ``τ = (m l² + I)(θ̈ + ω̇_y) + m l (g sinθ − a_x cosθ + a_z sinθ) − m l² ω_z² sinθ cosθ``
    for ``ω₀ = (0, 0, ω_z)``, ``ω̇₀ = (0, ω̇_y, 0)``, ``a₀ = (a_x, 0, a_z)``, gravity
    ``(0, 0, −g)``; θ̇ adds nothing about y (its Coriolis and centripetal forces pass through
    the axis or lie along it).
    """
    del theta_dot
    omega, omega_dot, accel = motion
    s, c = math.sin(theta), math.cos(theta)
    return (
        (MASS * LENGTH**2 + INERTIA) * (theta_ddot + omega_dot[1])
        + MASS * LENGTH * (g0 * s - accel[0] * c + accel[2] * s)
        - MASS * LENGTH**2 * omega[2] ** 2 * s * c
    )


@pytest.mark.parametrize('variant', sorted(PENDULUMS))
@pytest.mark.parametrize('theta', [0.0, 0.4, -1.1, 2.5])
def test_a_pendulum_on_an_accelerating_turning_base_matches_its_closed_form(
    theta, variant, tmp_path
):
    urdf = tmp_path / 'pendulum.urdf'
    urdf.write_text(PENDULUMS[variant])
    motion = (np.array([0.0, 0.0, 1.3]), np.array([0.0, -0.8, 0.0]), np.array([2.0, 0.0, 0.7]))
    for theta_dot, theta_ddot in ((0.0, 0.0), (1.5, -2.0)):
        tau = pinocchio_joint_torques_with_base(
            urdf, 'base', [theta], [theta_dot], [theta_ddot], motion, GRAVITY
        )
        expected = _pendulum_closed_form(theta, theta_dot, theta_ddot, motion, 9.81)
        assert tau[0] == pytest.approx(expected, abs=TOL)
    at_rest = pinocchio_joint_torques_with_base(urdf, 'base', [theta], [0.0], [0.0],
                                                (np.zeros(3),) * 3, GRAVITY)
    assert at_rest[0] == pytest.approx(MASS * LENGTH * 9.81 * math.sin(theta), abs=TOL)


MUJOCO_PENDULUM = f"""<mujoco><option gravity="0 0 -9.81"/><worldbody>
<body name="base"><freejoint/><inertial pos="0.1 0 0" mass="3" diaginertia="0.1 0.2 0.3"/>
  <body name="bob"><joint name="pivot" type="hinge" axis="0 1 0"/>
    <inertial pos="0 0 {-LENGTH}" mass="{MASS}" diaginertia="{INERTIA} {INERTIA} {INERTIA}"/>
  </body>
</body></worldbody></mujoco>"""


@pytest.mark.parametrize('variant', sorted(PENDULUMS))
@pytest.mark.parametrize('seed', range(4))
def test_the_pendulum_on_a_tilted_base_in_any_motion_matches_mujoco(seed, variant, tmp_path):
    """
    Compare with MuJoCo's inverse dynamics of the pendulum on a free joint (independent).

    MuJoCo's free joint: velocity = (linear velocity of the body origin, world frame; angular
    velocity, body frame), acceleration its time derivative, so the linear part is the
    classical acceleration ``R a₀``. A linear velocity of the base changes nothing.
    """
    mujoco = pytest.importorskip('mujoco')
    urdf = tmp_path / 'pendulum.urdf'
    urdf.write_text(PENDULUMS[variant])
    rng = np.random.default_rng(seed)
    tilt = rpy_matrix(rng.uniform(-1.0, 1.0, 3))  # root -> world
    (omega, omega_dot, accel), (theta, theta_dot, theta_ddot) = _motion(seed), rng.normal(0, 1, 3)
    model = mujoco.MjModel.from_xml_string(MUJOCO_PENDULUM)
    data = mujoco.MjData(model)
    quaternion = np.zeros(4)
    mujoco.mju_mat2Quat(quaternion, tilt.flatten())
    data.qpos[:] = np.concatenate([np.zeros(3), quaternion, [theta]])
    data.qvel[:] = np.concatenate([rng.normal(0.0, 1.0, 3), omega, [theta_dot]])
    data.qacc[:] = np.concatenate([tilt @ accel, omega_dot, [theta_ddot]])
    mujoco.mj_inverse(model, data)
    reference = pinocchio_joint_torques_with_base(
        urdf, 'base', [theta], [theta_dot], [theta_ddot], (omega, omega_dot, accel), GRAVITY,
        root_orientation=tilt,
    )
    assert reference[0] == pytest.approx(data.qfrc_inverse[6], abs=TOL)


def _library_cases(tmp_path):
    arm = RobotModel.from_urdf(ARM.read_text(), 'base_link', 'tool0')
    puma = load('puma560')
    written = tmp_path / 'puma560.urdf'
    written.write_text(puma.to_urdf())
    return ((ARM, 'base_link', arm), (written, 'base_link', puma))


def test_a_translating_base_equals_the_library_with_gravity_minus_the_acceleration(tmp_path):
    for urdf, root, model in _library_cases(tmp_path):
        for seed in range(3):
            q, qd, qdd = _state(model.dof, seed)
            _, _, accel = _motion(seed)
            gravity = rpy_matrix((0.3, -0.2, 0.0)).T @ GRAVITY
            for base_accel in (np.zeros(3), accel):
                reference = pinocchio_joint_torques_with_base(
                    urdf, root, q, qd, qdd, (np.zeros(3), np.zeros(3), base_accel), gravity
                )
                ours = dyn.inverse_dynamics(
                    model.with_gravity(gravity - base_accel), q, qd, qdd, friction=False
                )
                np.testing.assert_allclose(reference, ours, rtol=TOL, atol=TOL)


def test_a_tilted_base_under_gravity_equals_a_level_base_under_the_rotated_gravity():
    tilt = rpy_matrix((0.5, -0.3, 1.0))  # root -> world
    for seed in range(3):
        q, qd, qdd = _state(4, seed)
        motion = _motion(seed + 10)
        tilted = pinocchio_joint_torques_with_base(
            ARM, 'base_link', q, qd, qdd, motion, GRAVITY, root_orientation=tilt
        )
        level = pinocchio_joint_torques_with_base(
            ARM, 'base_link', q, qd, qdd, motion, tilt.T @ GRAVITY
        )
        np.testing.assert_allclose(tilted, level, rtol=TOL, atol=TOL)
        assert np.linalg.norm(tilted - pinocchio_joint_torques_with_base(
            ARM, 'base_link', q, qd, qdd, motion, GRAVITY)) > 0.1  # the tilt matters


def test_only_the_acceleration_minus_gravity_enters_the_joint_torques():
    omega, omega_dot, accel = _motion(4)
    q, qd, qdd = _state(4, 4)
    shift = np.array([1.0, -3.0, 2.0])
    moved = pinocchio_joint_torques_with_base(
        ARM, 'base_link', q, qd, qdd, (omega, omega_dot, accel + shift), GRAVITY + shift
    )
    original = pinocchio_joint_torques_with_base(
        ARM, 'base_link', q, qd, qdd, (omega, omega_dot, accel), GRAVITY
    )
    np.testing.assert_allclose(moved, original, rtol=TOL, atol=TOL)


def test_a_batch_is_the_samples_one_by_one():
    q, qd, qdd = (np.array([_state(4, seed)[k] for seed in range(5)]) for k in range(3))
    motions = [_motion(seed) for seed in range(5)]
    batch_motion = tuple(np.array([m[k] for m in motions]) for k in range(3))
    batch = pinocchio_joint_torques_with_base(ARM, 'base_link', q, qd, qdd, batch_motion, GRAVITY)
    assert batch.shape == (5, 4)
    for k, motion in enumerate(motions):
        single = pinocchio_joint_torques_with_base(
            ARM, 'base_link', q[k], qd[k], qdd[k], motion, GRAVITY
        )
        np.testing.assert_array_equal(batch[k], single)


def _imu_readings(mount, stamps, omega_at, accel, gravity):
    """``(stamp, f, ω)`` of an IMU on a root turning with ``ω₀(t)``, linear ``ω̇₀``."""
    rotation, r = mount
    step = stamps[1] - stamps[0]
    for t in stamps:
        omega = omega_at(t)
        omega_dot = (omega_at(t + step) - omega_at(t - step)) / (2.0 * step)
        at_imu = accel + np.cross(omega_dot, r) + np.cross(omega, np.cross(omega, r))
        yield t, rotation.T @ (at_imu - gravity), rotation.T @ omega


def test_an_imu_on_a_tilted_turning_base_gives_the_torques_of_the_true_motion():
    mount = ImuMount.from_xyz_rpy((0.25, -0.15, 0.08), (0.4, -0.6, 2.0))
    tilt = rot_x(math.radians(30.0))
    gravity = tilt.T @ GRAVITY  # root components
    start, omega_dot = np.array([0.3, -0.2, 0.9]), np.array([0.5, 1.0, -1.5])
    accel = np.array([0.8, -0.4, 0.3])
    imu = BaseImu(mount, ImuDifferentiator(window=0.02))
    stamps = 100.0 + np.arange(40) * 1e-3
    for stamp, force, omega in _imu_readings(
        mount, stamps, lambda t: start + omega_dot * (t - 100.0), accel, gravity
    ):
        motion = imu.update(stamp, force, omega)
    true_motion = (start + omega_dot * (stamps[-1] - 100.0), omega_dot, accel)
    np.testing.assert_allclose(motion.angular_acceleration, omega_dot, atol=1e-8)
    q, qd, qdd = _state(4, 5)
    reference = pinocchio_joint_torques_with_base(
        ARM, 'base_link', q, qd, qdd, true_motion, gravity
    )
    implied_gravity, base = motion.split()  # all of v̇₀ as gravity: −f₀
    from_imu = pinocchio_joint_torques_with_base(
        ARM, 'base_link', q, qd, qdd, base, implied_gravity
    )
    np.testing.assert_allclose(from_imu, reference, rtol=1e-7, atol=1e-7)
