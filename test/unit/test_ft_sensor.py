"""
Wrist force/torque sensor compensation (newton_euler_ros.ft_sensor) against independent loads.

The reference loads are computed without :func:`ft_sensor.tool_load`: at a static pose the
weight rotated into the sensor frame with the moment of the centre of mass; in motion from
central differences of the tool's pose from :func:`dynamics.forward_kinematics` along a smooth
joint motion, and exactly from the joint torques the tool adds to the arm's inverse dynamics.
"""

from helpers import load
from newton_euler_ros import dynamics
from newton_euler_ros import ft_sensor as ft
from newton_euler_ros.identification.payload import NoPayload
from newton_euler_ros.identification.payload import PayloadError
from newton_euler_ros.model import ModelError
from newton_euler_ros.transforms import rpy_matrix
import numpy as np
import pytest

MOUNT = ft.SensorMount.from_xyz_rpy([0.01, -0.02, 0.035], [0.3, -0.2, 1.1])
TOOL = ft.Tool(1.4, [0.012, -0.025, 0.07], [0.011, 0.014, 0.009, 0.001, -0.0005, 0.0008])
BIAS = np.array([3.1, -1.7, 0.8, 0.12, -0.05, 0.21])
#: a sensor's noise: 0.05 N and 0.002 N·m (a 6-axis sensor of the ATI Mini45 class)
NOISE = np.array([0.05] * 3 + [0.002] * 3)


@pytest.fixture(scope='module')
def arm():
    return load('panda')


def _sensor_pose(model, q):
    """``(^0R_S, ^0P_S)`` from forward kinematics and the mount (not from the module)."""
    t = dynamics.forward_kinematics(model, q)[-1]
    rotation = t[:3, :3] @ rpy_matrix([0.3, -0.2, 1.1])
    return rotation, t[:3, 3] + t[:3, :3] @ np.array([0.01, -0.02, 0.035])


def _static_load(model, q, tool=TOOL):
    rotation, _ = _sensor_pose(model, q)
    weight = tool.mass * rotation.T @ model.gravity
    return np.concatenate([weight, np.cross(tool.com, weight)])


def _motion(t):
    """Return a smooth joint motion ``q(t)`` of the panda and its exact derivatives."""
    centre = np.array([0.1, -0.3, 0.2, -1.8, 0.2, 1.6, 0.5])
    w = np.linspace(1.0, 2.2, 7)
    s, c = np.sin(w * t + np.arange(7)), np.cos(w * t + np.arange(7))
    return centre + 0.6 * s, 0.6 * w * c, -0.6 * w * w * s


def _vee(skew):
    return 0.5 * np.array(
        [skew[2, 1] - skew[1, 2], skew[0, 2] - skew[2, 0], skew[1, 0] - skew[0, 1]]
    )


def _finite_difference_load(model, t, h=1e-3):
    """Return the tool's load at ``t`` from 5-point differences of its pose (:func:`_motion`)."""
    steps = np.arange(-2, 3) * h
    poses = [_sensor_pose(model, _motion(t + s)[0]) for s in steps]
    first = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / (12.0 * h)
    second = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / (12.0 * h * h)
    rotation = poses[2][0]
    com_world = np.array([p + r @ TOOL.com for r, p in poses])
    com_acceleration = rotation.T @ np.tensordot(second, com_world, 1)
    r_dot = np.tensordot(first, np.array([r for r, _ in poses]), 1)
    r_ddot = np.tensordot(second, np.array([r for r, _ in poses]), 1)
    # body-frame rates: [ω]× = Rᵀ Ṙ, [ω̇]× = Rᵀ R̈ − [ω]×²
    w_skew = rotation.T @ r_dot
    w = _vee(w_skew)
    wd = _vee(rotation.T @ r_ddot - w_skew @ w_skew)
    force = TOOL.mass * (rotation.T @ model.gravity - com_acceleration)
    spin = TOOL.inertia @ wd + np.cross(w, TOOL.inertia @ w)
    return np.concatenate([force, np.cross(TOOL.com, force) - spin])


def test_static_pose_load_is_the_weight_with_its_moment(arm):
    rng = np.random.default_rng(3)
    q = rng.uniform(-2.5, 2.5, (20, arm.dof))
    expected = np.array([_static_load(arm, qi) for qi in q])
    np.testing.assert_allclose(ft.tool_load(arm, MOUNT, TOOL, q), expected, atol=1e-12)
    for qi, e in zip(q, expected):
        np.testing.assert_allclose(ft.tool_load(arm, MOUNT, TOOL, qi), e, atol=1e-12)
        zero = np.zeros(arm.dof)
        np.testing.assert_allclose(ft.tool_load(arm, MOUNT, TOOL, qi, zero, zero), e, atol=1e-12)


def test_no_contact_compensates_to_zero_in_static_poses(arm):
    rng = np.random.default_rng(4)
    for qi in rng.uniform(-2.5, 2.5, (10, arm.dof)):
        measured = BIAS + _static_load(arm, qi)
        load_ = ft.tool_load(arm, MOUNT, TOOL, qi)
        np.testing.assert_allclose(ft.compensate(measured, BIAS, load_), 0.0, atol=1e-12)


def test_motion_load_matches_finite_differences_of_the_tool_pose(arm):
    times = np.linspace(0.0, 2.0, 9)
    q, qd, qdd = _motion(times[:, None])
    batch = ft.tool_load(arm, MOUNT, TOOL, q, qd, qdd)
    for k, t in enumerate(times):
        expected = _finite_difference_load(arm, t)
        # the inertial part is several N: the differences are good to ~1e-7 of it
        np.testing.assert_allclose(batch[k], expected, atol=2e-6)
        single = ft.tool_load(arm, MOUNT, TOOL, q[k], qd[k], qdd[k])
        np.testing.assert_allclose(single, batch[k], atol=1e-12)
        measured = BIAS + expected
        np.testing.assert_allclose(ft.compensate(measured, BIAS, single), 0.0, atol=2e-6)
    assert np.max(np.abs(batch - ft.tool_load(arm, MOUNT, TOOL, q))) > 1.0  # motion matters


def test_sensor_motion_shapes_and_static_pose(arm):
    q, qd, qdd = _motion(np.linspace(0.0, 1.0, 4)[:, None])
    batch = ft.sensor_motion(arm, MOUNT, q, qd, qdd)
    static = ft.sensor_motion(arm, MOUNT, q[1])
    rotation, _ = _sensor_pose(arm, q[1])
    np.testing.assert_allclose(static.gravity, rotation.T @ arm.gravity, atol=1e-12)
    for name in ('angular_velocity', 'angular_acceleration', 'linear_acceleration'):
        assert getattr(batch, name).shape == (4, 3)
        np.testing.assert_array_equal(getattr(static, name), np.zeros(3))
        single = ft.sensor_motion(arm, MOUNT, q[1], qd[1], qdd[1])
        np.testing.assert_allclose(getattr(single, name), getattr(batch, name)[1], atol=1e-12)
    # the angular velocity in sensor axes: ^0R_Sᵀ times the base-frame ω of the tool
    omega = dynamics.jacobian(arm, q[1], frame='base')[3:] @ qd[1]
    np.testing.assert_allclose(batch.angular_velocity[1], rotation.T @ omega, atol=1e-12)


def _flange_wrench(load_):
    """Move the tool's wrench on the sensor to the tool frame (moment about its origin)."""
    f = MOUNT.rotation @ load_[:3]
    return f, MOUNT.rotation @ load_[3:] + np.cross(MOUNT.translation, f)


def test_motion_load_matches_the_torques_the_tool_adds_to_the_arm(arm):
    """The tool adds ``Jᵀ`` of its wrench on the flange to the arm's torques (exact identity)."""
    tool_frame = ft.Tool.from_payload(arm, ft.SensorMount())
    assert tool_frame.mass == 0.0
    r, p = MOUNT.rotation, MOUNT.translation
    loaded = arm.with_payload(TOOL.mass, r @ TOOL.com + p, r @ TOOL.inertia @ r.T)
    tool = ft.Tool.from_payload(loaded, MOUNT)
    np.testing.assert_allclose(tool.com, TOOL.com, atol=1e-15)
    np.testing.assert_allclose(tool.inertia, TOOL.inertia, atol=1e-15)
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, qd, qdd = rng.uniform(-2.0, 2.0, (3, arm.dof))
        added = dynamics.inverse_dynamics(loaded, q, qd, qdd) - dynamics.inverse_dynamics(
            arm, q, qd, qdd
        )
        # Craig's contact is what the end effector exerts: the tool's wrench on it, negated
        f, n = _flange_wrench(ft.tool_load(arm, MOUNT, tool, q, qd, qdd))
        expected = dynamics.contact_torques(arm, q, (-f, -n))
        np.testing.assert_allclose(added, expected, atol=1e-10)


@pytest.mark.parametrize('backend', ['compiled', 'plain'])
def test_moving_base_load_matches_the_torques_the_tool_adds(arm, backend, monkeypatch):
    """On a turning, accelerating base too (``base=``), compiled and plain kernels alike."""
    if backend == 'plain':
        monkeypatch.setattr(ft._backend, 'compiled', lambda: None)
    r, p = MOUNT.rotation, MOUNT.translation
    loaded = arm.with_payload(TOOL.mass, r @ TOOL.com + p, r @ TOOL.inertia @ r.T)
    tool = ft.Tool.from_payload(loaded, MOUNT)
    rng = np.random.default_rng(15)
    for _ in range(5):
        q, qd, qdd = rng.uniform(-2.0, 2.0, (3, arm.dof))
        base = tuple(rng.uniform(-3.0, 3.0, (3, 3)))
        added = dynamics.inverse_dynamics(
            loaded, q, qd, qdd, base=base
        ) - dynamics.inverse_dynamics(arm, q, qd, qdd, base=base)
        f, n = _flange_wrench(ft.tool_load(arm, MOUNT, tool, q, qd, qdd, base=base))
        np.testing.assert_allclose(added, dynamics.contact_torques(arm, q, (-f, -n)), atol=1e-10)
    with pytest.raises(ModelError, match='base'):
        ft.tool_load(arm, MOUNT, tool, q, qd, qdd, base=(np.zeros(3), np.full(3, np.nan), q[:3]))
    with pytest.raises(ModelError, match='one state'):
        ft.tool_load(arm, MOUNT, tool, q[None], qd[None], qdd[None], base=base)


def test_contact_at_another_pose_is_recovered_after_biasing(arm):
    rng = np.random.default_rng(6)
    # bias window: 0.5 s at 500 Hz, the arm held at a tilted pose, sensor noise
    pose = np.array([0.4, -0.9, 0.3, -2.0, 0.5, 1.1, -0.4])
    q = np.repeat(pose[None], 250, axis=0)
    window = BIAS + _static_load(arm, pose) + rng.normal(0.0, NOISE, (250, 6))
    bias = ft.bias_from_window(arm, MOUNT, TOOL, q, window)
    assert np.all(np.abs(bias - BIAS) < 4.0 * NOISE / np.sqrt(250))
    # then moving elsewhere, the environment pushes on the tool
    contact = np.array([4.0, -2.5, 7.0, 0.3, -0.6, 0.15])
    for t in (0.3, 1.1):
        qm, qdm, qddm = _motion(t)
        measured = BIAS + _finite_difference_load(arm, t) + contact
        load_ = ft.tool_load(arm, MOUNT, TOOL, qm, qdm, qddm)
        np.testing.assert_allclose(ft.compensate(measured, bias, load_), contact, atol=0.02)


def test_bias_window_in_motion_takes_each_samples_load_out(arm):
    times = np.linspace(0.0, 0.5, 6)
    q, qd, qdd = _motion(times[:, None])
    window = BIAS + np.array([_finite_difference_load(arm, t) for t in times])
    bias = ft.bias_from_window(arm, MOUNT, TOOL, q, window, qd, qdd)
    np.testing.assert_allclose(bias, BIAS, atol=2e-6)


def _poses(arm, count, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(-2.0, 2.0, (count, arm.dof))


def test_identify_tool_recovers_mass_com_and_bias_from_noisy_static_poses(arm):
    rng = np.random.default_rng(7)
    poses = _poses(arm, 8, 8)
    q = np.repeat(poses, 100, axis=0)
    wrench = BIAS + ft.tool_load(arm, MOUNT, TOOL, q) + rng.normal(0.0, NOISE, (len(q), 6))
    est = ft.identify_tool(arm, MOUNT, q, wrench)
    assert abs(est.mass - TOOL.mass) < 4.0 * est.mass_std
    assert est.mass_std < 2e-3
    assert np.all(np.abs(est.com - TOOL.com) < 4.0 * est.com_std + 1e-9)
    assert np.all(est.com_std < 1e-3)
    assert np.all(np.abs(est.bias - BIAS) < 4.0 * est.bias_std)
    assert ft.MIN_TOOL_ORIENTATIONS <= est.orientations <= 8 and est.samples == 800
    assert est.rms == pytest.approx(np.sqrt(np.mean(NOISE**2)), rel=0.1)
    assert est.tool.mass == est.mass
    assert 'mass' in est.summary()


def test_identify_tool_refuses_too_few_orientations(arm):
    q = np.repeat(_poses(arm, 2, 9), 50, axis=0)
    wrench = BIAS + ft.tool_load(arm, MOUNT, TOOL, q)
    with pytest.raises(PayloadError, match='2 distinct sensor orientation'):
        ft.identify_tool(arm, MOUNT, q, wrench)


def test_identify_tool_refuses_ill_conditioned_poses(arm, monkeypatch):
    """
    Poses whose gravity directions lie in one narrow cone separate bias and tool badly.

    Three directions 11° apart (the wrist pitched in steps) are distinct but give a condition
    number of about 40: with the limit set below it, the estimate is refused with the figure.
    """
    base = np.array([0.1, -0.3, 0.2, -1.8, 0.2, 1.6, 0.5])
    q = base + np.outer([0.0, 0.19, 0.38], np.eye(arm.dof)[5])
    wrench = BIAS + ft.tool_load(arm, MOUNT, TOOL, q)
    cond = ft.identify_tool(arm, MOUNT, q, wrench).condition_number
    assert 10.0 < cond < 1e3
    monkeypatch.setattr(ft, 'MAX_CONDITION', cond / 2.0)
    with pytest.raises(PayloadError, match='the poses do not determine the tool') as info:
        ft.identify_tool(arm, MOUNT, q, wrench)
    assert info.value.condition_number == pytest.approx(cond)


def test_identify_tool_reports_no_tool(arm):
    rng = np.random.default_rng(10)
    q = np.repeat(_poses(arm, 6, 11), 20, axis=0)
    wrench = BIAS + rng.normal(0.0, NOISE, (len(q), 6))
    with pytest.raises(NoPayload, match='no payload detected'):
        ft.identify_tool(arm, MOUNT, q, wrench)


@pytest.mark.parametrize(
    'call, match',
    [
        (lambda m: ft.tool_load(m, MOUNT, TOOL, np.zeros(6)), 'q: expected shape'),
        (lambda m: ft.tool_load(m, MOUNT, TOOL, [np.nan] + [0.0] * 6), 'q: non-finite'),
        (lambda m: ft.tool_load(m, MOUNT, TOOL, np.zeros(7), np.zeros(7)), None),
        (
            lambda m: ft.tool_load(m, MOUNT, TOOL, np.zeros(7), np.zeros(7), np.full(7, np.inf)),
            'qdd: non-finite',
        ),
        (
            lambda m: ft.tool_load(m, MOUNT, TOOL, np.zeros((2, 7)), np.full((2, 7), np.nan)),
            r'qd: non-finite value \(sample 0\)',
        ),
        (lambda m: ft.tool_load(m, MOUNT, TOOL, np.zeros((2, 7)), np.zeros(7)), 'qd: expected'),
        (lambda m: ft.compensate([1.0] * 5, np.zeros(6), np.zeros(6)), 'wrench: expected shape'),
        (lambda m: ft.compensate([np.inf] + [0.0] * 5, np.zeros(6), np.zeros(6)), 'wrench: non'),
        (lambda m: ft.compensate(np.zeros(6), 'zero', np.zeros(6)), 'bias: expected'),
        (lambda m: ft.compensate(np.zeros((3, 6)), np.zeros((2, 6)), np.zeros(6)), 'bias: exp'),
        (lambda m: ft.bias_from_window(m, MOUNT, TOOL, np.zeros((0, 7)), []), 'no samples'),
        (
            lambda m: ft.bias_from_window(
                m, MOUNT, TOOL, np.zeros((3, 7)), [[0.0] * 6, [0.0] * 6, [np.nan] * 6]
            ),
            r'wrench: non-finite value \(sample 2\)',
        ),
        (lambda m: ft.bias_from_window(m, MOUNT, TOOL, np.zeros((3, 7)), np.zeros((2, 6))),
         'wrench: expected 3 rows'),
        (lambda m: ft.SensorMount.from_xyz_rpy([0.0, 0.0], [0.0] * 3), 'ft_sensor.xyz'),
        (lambda m: ft.SensorMount.from_xyz_rpy([0.0] * 3, [np.nan] * 3), 'ft_sensor.rpy'),
        (lambda m: ft.SensorMount(np.ones((3, 3))), 'ft_sensor.rpy: not a proper rotation'),
        (lambda m: ft.Tool(-1.0), 'tool.mass: negative'),
        (lambda m: ft.Tool(1.0, [0.0, np.inf, 0.0]), 'tool.com: non-finite'),
        (lambda m: ft.Tool(1.0, inertia=[1.0, 1.0, -5.0, 0, 0, 0]), 'tool.inertia: not pos'),
        (lambda m: ft.Tool(1.0, inertia=[1.0, 2.0]), 'tool.inertia'),
    ],
)
def test_bad_inputs_name_the_field(arm, call, match):
    if match is None:  # qd without qdd: qdd taken as zero, not an error
        assert call(arm).shape == (6,)
        return
    with pytest.raises(ModelError, match=match):
        call(arm)


def test_identify_tool_bad_inputs(arm):
    with pytest.raises(PayloadError, match='no samples'):
        ft.identify_tool(arm, MOUNT, np.zeros((0, 7)), np.zeros((0, 6)))
    with pytest.raises(ModelError, match='wrench: non-finite'):
        ft.identify_tool(arm, MOUNT, np.zeros((1, 7)), [[np.nan] * 6])
