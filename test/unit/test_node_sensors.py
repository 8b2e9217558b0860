"""
The node's base IMU and wrist force/torque sensor without ROS (node.base_imu, node.ft_input).

The base IMU: a synthetic IMU, mounted off-centre and turned on a turning, accelerating base,
reads what a rigid body's point reads (``f = Rᵀ (a₀ + ω̇₀ × r + ω₀ × (ω₀ × r) − g)``, numpy's
cross products, not the module's); the node's torques equal the library's inverse dynamics on
that base (the library's base motion is checked against Pinocchio's free flyer elsewhere).
Freshness: a stale IMU falls back to robot.gravity, counted, warned once, in /diagnostics.
The F/T sensor: the tool's load independently of the library's RNEA (the weight turned into
the sensor frame by forward kinematics; in motion, central differences of the tool's pose),
the bias taken at one pose and a contact wrench recovered at another. Every rejection reason.
"""

from __future__ import annotations

from helpers import CONFIG_DIR
from helpers.ft_reference import motion
from helpers.ft_reference import moving_load
from helpers.ft_reference import weight_wrench
from newton_euler_ros import _backend
from newton_euler_ros import dynamics
from newton_euler_ros.model import ModelError
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.node import Rejected
from newton_euler_ros.node.ft_input import BIAS_WINDOW
from newton_euler_ros.node.stack import input_warnings
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
from newton_euler_ros.transforms import rpy_matrix
import numpy as np
import pytest

TIMEOUT = 0.5
IMU_XYZ, IMU_RPY = [0.3, -0.2, 0.1], [0.4, -0.7, 2.1]
#: the base: turning (ω₀ + α t), angular acceleration α, its origin accelerating by a₀
OMEGA0 = np.array([0.3, -0.5, 0.8])
ALPHA = np.array([1.5, 0.7, -2.0])
A0 = np.array([0.6, -1.1, 0.4])
GRAVITY = np.array([0.0, 0.0, -9.81])  # the world's gravity in root components
FT_XYZ, FT_RPY = [0.01, -0.02, 0.035], [0.3, -0.2, 1.1]
TOOL_MASS, TOOL_COM = 1.4, np.array([0.012, -0.025, 0.07])
BIAS = np.array([3.1, -1.7, 0.8, 0.12, -0.05, 0.21])
POSE = np.array([0.4, -0.9, 0.3, -2.0, 0.5, 1.1, -0.4])
MOUNT = (FT_XYZ, FT_RPY)


def _flat(**changes):
    flat = flatten(load_params_file(CONFIG_DIR / 'panda.yaml'))
    flat.update(state_timeout=TIMEOUT, **changes)
    return flat


def _imu_logic(**changes):
    return InverseDynamicsLogic(
        _flat(**{'base_imu.enabled': True, 'base_imu.xyz': IMU_XYZ, 'base_imu.rpy': IMU_RPY},
              **changes)
    )


def _imu_reading(t):
    """``(f, ω)`` in the IMU frame at ``t`` (numpy cross products, the IMU's own frame)."""
    rotation, r = rpy_matrix(IMU_RPY), np.array(IMU_XYZ)
    omega = OMEGA0 + ALPHA * t
    at_imu = A0 + np.cross(ALPHA, r) + np.cross(omega, np.cross(omega, r)) - GRAVITY
    return rotation.T @ at_imu, rotation.T @ omega


def _feed_imu(lg, t_end, now, rate=1000.0, span=0.03):
    """Feed the IMU samples of ``[t_end − span, t_end]`` (stamped), all arriving at ``now``."""
    for t in np.arange(t_end - span, t_end + 0.5 / rate, 1.0 / rate):
        f, w = _imu_reading(t)
        lg.on_imu(f, w, 100.0 + t, now)


def _state(lg, q, qd, now, stamp=0.0):
    return lg.on_joint_state(list(lg.model.joint_names), list(q), list(qd), stamp, now=now)


def _reference_base(t):
    """Return the base in the library's convention: ω₀, ω̇₀ and a₀ (the world's gravity)."""
    return OMEGA0 + ALPHA * t, ALPHA, A0


@pytest.mark.parametrize('backend', ['compiled', 'plain'])
@pytest.mark.parametrize('effort', [False, True])
def test_imu_off_centre_and_turned_gives_the_turning_base_to_every_output(
    backend, effort, monkeypatch
):
    if backend == 'plain':
        monkeypatch.setattr(_backend, 'compiled', lambda: None)
    # a contact wrench of the parameters: in the feed-forward, not in the gravity compensation
    lg = _imu_logic(**{'contact.force': [1.0, -2.0, 3.0]})
    rng = np.random.default_rng(1)
    q, qd = rng.uniform(-1.5, 1.5, (2, 7))
    _feed_imu(lg, 0.5, now=1.0)
    if effort:  # the observer's step first (its sample only starts the observer)
        lg.on_joint_state(list(lg.model.joint_names), list(q), list(qd), 0.0, now=0.999,
                          effort=[1.0] * 7)
        lg.on_joint_state(list(lg.model.joint_names), list(q), list(qd), 0.0, now=1.0,
                          effort=[1.0] * 7)
        out = lg.last
    else:
        out = _state(lg, q, qd, now=1.0)
    model = lg.model.with_gravity(GRAVITY)
    base = _reference_base(0.5)
    expect = dynamics.inverse_dynamics(model, q, qd, np.zeros(7), base=base)
    np.testing.assert_allclose(out.tau, expect, rtol=0, atol=1e-9)
    zero = np.zeros(7)
    held = dynamics.inverse_dynamics(model, q, zero, zero, base=base, friction=False,
                                     contact=(np.zeros(3), np.zeros(3)))
    np.testing.assert_allclose(out.gravity, held, rtol=0, atol=1e-9)
    fixed = dynamics.inverse_dynamics(lg.model, q, qd, np.zeros(7))
    assert np.max(np.abs(out.tau - fixed)) > 0.1  # the base's motion is visible
    assert lg.imu.fallbacks == 0 and (lg.effort_estimate is not None) == effort
    name, level, _, values = lg.imu.status(1.0)
    assert (name, level) == ('base_imu', 0) and values['samples'] == '31'


def test_the_observer_sees_no_external_torque_on_the_moving_base():
    """Effort equal to the arm's torques on the turning base: r stays near zero."""
    lg = _imu_logic(**{'external_torque.gain': 50.0})
    model = lg.model.with_gravity(GRAVITY)
    rng = np.random.default_rng(2)
    q0, qd = rng.uniform(-1.0, 1.0, (2, 7))
    estimates, fixed = [], []
    for k in range(60):  # 1 kHz, q̇ constant, the base turning and accelerating
        t, now = 0.5 + 0.001 * k, 1.0 + 0.001 * k
        q = q0 + qd * 0.001 * k
        _feed_imu(lg, t, now=now, span=0.0 if k else 0.03)
        effort = dynamics.inverse_dynamics(model, q, qd, np.zeros(7), base=_reference_base(t))
        lg.on_joint_state(list(lg.model.joint_names), list(q), list(qd), 0.0, now=now,
                          effort=list(effort))
        if lg.effort_estimate is not None:
            estimates.append(np.abs(lg.effort_estimate.residual).max())
        fixed.append(np.abs(effort - dynamics.inverse_dynamics(model, q, qd, np.zeros(7))).max())
    assert len(estimates) > 50
    # the rectangle rule of the observer's integral: O(h) of the torques' rate, far below
    # what the base's own torques would show as external torque without the correction
    assert max(estimates) < 0.01 * min(fixed), (max(estimates), min(fixed))


def test_tilted_imu_at_rest_needs_no_gravity_setting():
    """A wall mount: the IMU's specific force alone turns gravity; robot.gravity is not used."""
    lg = _imu_logic(**{'robot.gravity': [0.0, 0.0, -9.81]})
    wall = np.array([-9.81, 0.0, 0.0])  # gravity along the root's -x
    rotation = rpy_matrix(IMU_RPY)
    for k in range(30):
        lg.on_imu(rotation.T @ -wall, np.zeros(3), 10.0 + 0.001 * k, 1.0)
    q = POSE
    out = _state(lg, q, np.zeros(7), now=1.0)
    expect = dynamics.gravity_torques(lg.model.with_gravity(wall), q)
    np.testing.assert_allclose(out.gravity, expect, rtol=0, atol=1e-9)
    np.testing.assert_allclose(out.tau, expect, rtol=0, atol=1e-9)


def test_stale_imu_falls_back_to_robot_gravity_warned_once_and_in_diagnostics():
    lg = _imu_logic()
    q, qd = POSE, np.zeros(7)
    out = _state(lg, q, qd, now=1.0)  # nothing received yet: the model's gravity
    np.testing.assert_allclose(out.gravity, dynamics.gravity_torques(lg.model, q), atol=1e-12)
    assert lg.imu.fallbacks == 1 and lg.imu.stale
    assert [k for k, _ in input_warnings(lg, 1.0)] == ['stale_base_imu']
    _feed_imu(lg, 0.5, now=2.0)
    moving = _state(lg, q, qd, now=2.0 + TIMEOUT)  # still fresh (at the bound)
    assert not lg.imu.stale and input_warnings(lg, 2.0 + TIMEOUT) == []
    assert np.max(np.abs(moving.gravity - out.gravity)) > 0.1
    late = _state(lg, q, qd, now=2.01 + TIMEOUT)  # stale now
    np.testing.assert_allclose(late.gravity, out.gravity, rtol=0, atol=1e-12)
    assert lg.imu.fallbacks == 2
    warned = input_warnings(lg, 2.01 + TIMEOUT)
    assert warned[0][0] == 'stale_base_imu' and 'robot.gravity' in warned[0][1]
    entry = {d[0]: d for d in lg.diagnostics(2.01 + TIMEOUT)}['base_imu']
    assert entry[1] == 1 and 'stale' in entry[2] and entry[3]['fallbacks_to_robot_gravity'] == '2'


def test_disabled_imu_is_ignored():
    lg = InverseDynamicsLogic(_flat())
    lg.on_imu([np.nan] * 3, [0.0] * 3, 1.0, 1.0)  # not even checked: nothing subscribes
    out = _state(lg, POSE, np.zeros(7), now=1.0)
    np.testing.assert_allclose(out.gravity, dynamics.gravity_torques(lg.model, POSE), atol=1e-12)
    assert lg.rejections == {} and lg.imu.status(1.0)[1] == 0


@pytest.mark.parametrize(
    'force, omega, reason, field',
    [
        ([np.nan, 0.0, 9.81], [0.0] * 3, 'base_imu.non_finite', 'linear_acceleration'),
        ([0.0, 0.0, 9.81], [0.0, np.inf, 0.0], 'base_imu.non_finite', 'angular_velocity'),
        ([0.0, 0.0, 9.81e3], [0.0] * 3, 'base_imu.implausible', 'linear_acceleration'),
        ([0.0, 0.0, 9.81], [0.0, 0.0, 60.0], 'base_imu.implausible', 'angular_velocity'),
    ],
)
def test_bad_imu_samples_are_rejected_with_the_field_and_the_control_path_goes_on(
    force, omega, reason, field
):
    lg = _imu_logic()
    _feed_imu(lg, 0.5, now=1.0)
    before = _state(lg, POSE, np.zeros(7), now=1.0)
    with pytest.raises(Rejected) as exc:
        lg.on_imu(force, omega, 100.6, 1.0)
    assert exc.value.reason == reason and field in exc.value.detail
    assert lg.rejections == {reason: 1} and field in lg.last_rejection[reason]
    after = _state(lg, POSE, np.zeros(7), now=1.0)  # the last good motion still in use
    np.testing.assert_array_equal(after.gravity, before.gravity)


def test_imu_mount_is_writable_and_restarts_the_differentiator():
    lg = _imu_logic()
    _feed_imu(lg, 0.5, now=1.0)
    lg.apply(lg.propose({'base_imu.xyz': [0.0, 0.0, 0.0]}))
    assert lg.imu.imu.motion is None and not lg.imu.fresh(1.0)
    with pytest.raises(ModelError, match='base_imu.enabled'):
        lg.propose({'base_imu.enabled': False})
    with pytest.raises(ModelError, match='base_imu.xyz'):
        lg.propose({'base_imu.xyz': [0.0, 0.0, 1e3]})


# -- the F/T sensor
def _ft_logic(**changes):
    flat = _flat(**{
        'ft_sensor.enabled': True, 'ft_sensor.xyz': FT_XYZ, 'ft_sensor.rpy': FT_RPY,
        'ft_sensor.frame_id': 'ft_link',
    }, **changes)
    # the tool: the payload, given in the tool frame (the sensor frame's com turned back)
    r, p = rpy_matrix(FT_RPY), np.array(FT_XYZ)
    flat.update({
        'payload.mass': TOOL_MASS, 'payload.com': list(r @ TOOL_COM + p),
        'payload.inertia': [0.0] * 6,
    })
    return InverseDynamicsLogic(flat)


def _weight_wrench(model, q):
    return weight_wrench(model, q, MOUNT, TOOL_MASS, TOOL_COM)


def _moving_load(model, t):
    return moving_load(model, motion, t, MOUNT, TOOL_MASS, TOOL_COM)


def _wrench(lg, wrench, now, frame='ft_link'):
    return lg.on_wrench_in(wrench[:3], wrench[3:], frame, now)


def test_bias_at_one_pose_then_a_contact_at_another_static_and_moving():
    lg = _ft_logic()
    rng = np.random.default_rng(4)
    noise = np.array([0.05] * 3 + [0.002] * 3)
    _state(lg, POSE, np.zeros(7), now=1.0)
    for k in range(200):  # 0.4 s of a 500 Hz sensor, nothing touching the tool
        reading = BIAS + _weight_wrench(lg.model, POSE) + rng.normal(0.0, noise)
        _wrench(lg, reading, now=1.0 + 0.002 * k)
    message = lg.bias_ft_sensor(now=1.4)
    assert 'bias set from 200 samples' in message
    assert np.all(np.abs(lg.ft.bias - BIAS) < 5.0 * noise / np.sqrt(200))
    contact = np.array([4.0, -2.5, 7.0, 0.3, -0.6, 0.15])
    other = np.array([-0.5, 0.6, -0.2, -1.2, -0.8, 2.0, 0.9])
    _state(lg, other, np.zeros(7), now=2.0)
    got = _wrench(lg, BIAS + _weight_wrench(lg.model, other) + contact, now=2.0)
    np.testing.assert_allclose(got, contact, atol=0.01)
    for t in (0.3, 1.1):  # moving, with the desired accelerations
        q, qd, qdd = motion(t)
        lg.on_accelerations(list(qdd), now=3.0 + t)
        _state(lg, q, qd, now=3.0 + t)
        got = _wrench(lg, BIAS + _moving_load(lg.model, t) + contact, now=3.0 + t)
        np.testing.assert_allclose(got, contact, atol=0.02)


def test_bias_uses_only_the_last_half_second():
    lg = _ft_logic()
    _state(lg, POSE, np.zeros(7), now=1.0)
    load = _weight_wrench(lg.model, POSE)
    _wrench(lg, load + 100.0, now=1.0)  # an old sample: outside the window
    _state(lg, POSE, np.zeros(7), now=1.0 + BIAS_WINDOW)
    _wrench(lg, load + BIAS, now=1.0 + BIAS_WINDOW + 0.05)
    lg.bias_ft_sensor(now=1.0 + BIAS_WINDOW + 0.1)
    np.testing.assert_allclose(lg.ft.bias, BIAS, atol=1e-9)


@pytest.mark.parametrize(
    'wrench, frame, reason',
    [
        ([np.nan] + [0.0] * 5, 'ft_link', 'wrench_in.non_finite'),
        ([0.0] * 5 + [np.inf], '', 'wrench_in.non_finite'),
        ([0.0] * 6, 'world', 'wrench_in.wrong_frame'),
    ],
)
def test_bad_wrenches_are_rejected_with_the_reason(wrench, frame, reason):
    lg = _ft_logic()
    _state(lg, POSE, np.zeros(7), now=1.0)
    before = _state(lg, POSE, np.zeros(7), now=1.0)
    with pytest.raises(Rejected) as exc:
        _wrench(lg, np.array(wrench), now=1.0, frame=frame)
    assert exc.value.reason == reason and lg.rejections == {reason: 1}
    assert len(lg.ft.samples) == 0  # nothing kept for the bias
    after = _state(lg, POSE, np.zeros(7), now=1.0)
    np.testing.assert_array_equal(after.tau, before.tau)
    assert np.all(lg.ft.bias == 0.0)


def test_a_wrench_without_a_fresh_state_and_a_bias_without_data_are_refused():
    lg = _ft_logic()
    with pytest.raises(Rejected, match='joint state') as exc:
        _wrench(lg, np.zeros(6), now=1.0)
    assert exc.value.reason == 'wrench_in.no_state'
    with pytest.raises(Rejected) as exc:
        lg.bias_ft_sensor(now=1.0)
    assert exc.value.reason == 'bias_ft_sensor.no_data' and 'bias unchanged' in exc.value.detail
    assert lg.rejections == {'wrench_in.no_state': 1, 'bias_ft_sensor.no_data': 1}
    entry = {d[0]: d for d in lg.diagnostics(1.0)}
    assert entry['ft_sensor'][1] == 1 and 'not biased' in entry['ft_sensor'][2]
    assert entry['input'][3]['rejected.bias_ft_sensor.no_data'] == '1'


def test_disabled_ft_sensor_publishes_nothing_and_refuses_the_bias():
    lg = InverseDynamicsLogic(_flat())
    assert _wrench(lg, np.zeros(6), now=1.0) is None
    with pytest.raises(Rejected) as exc:
        lg.bias_ft_sensor(now=1.0)
    assert exc.value.reason == 'bias_ft_sensor.disabled'


def test_the_sensor_link_must_be_the_tip():
    with pytest.raises(ModelError, match='ft_sensor.link'):
        InverseDynamicsLogic(_flat(**{'ft_sensor.enabled': True, 'ft_sensor.link': 'link3'}))
    InverseDynamicsLogic(_flat(**{'ft_sensor.enabled': True, 'ft_sensor.link': 'tool'}))


def test_a_new_payload_is_the_new_tool():
    lg = _ft_logic()
    lg.apply(lg.propose({'payload.mass': 2.8}))
    assert lg.ft.tool.mass == 2.8 and lg.ft.model is lg.model


def test_the_tool_load_follows_a_fresh_imu():
    """A wall mount seen by the IMU alone: the tool's weight along the IMU's gravity."""
    lg = _ft_logic(**{'base_imu.enabled': True, 'base_imu.xyz': IMU_XYZ,
                      'base_imu.rpy': IMU_RPY})
    wall = np.array([-9.81, 0.0, 0.0])
    rotation = rpy_matrix(IMU_RPY)
    for k in range(30):
        lg.on_imu(rotation.T @ -wall, np.zeros(3), 10.0 + 0.001 * k, 1.0)
    _state(lg, POSE, np.zeros(7), now=1.0)
    weight = _weight_wrench(lg.model.with_gravity(wall), POSE)
    np.testing.assert_allclose(_wrench(lg, weight, now=1.0), np.zeros(6), atol=1e-9)
    upright = _weight_wrench(lg.model, POSE)  # the IMU stale: robot.gravity again
    _state(lg, POSE, np.zeros(7), now=1.0 + 2 * TIMEOUT)
    np.testing.assert_allclose(_wrench(lg, upright, now=1.0 + 2 * TIMEOUT), np.zeros(6),
                               atol=1e-9)


def test_without_desired_accelerations_the_joint_states_are_differentiated():
    """A smooth motion at 1 kHz, no ~/desired_accelerations: the contact within 0.05 N."""
    lg = _ft_logic()
    contact = np.array([4.0, -2.5, 7.0, 0.3, -0.6, 0.15])
    names = list(lg.model.joint_names)
    errors = []
    for k in range(5):
        t = 0.7 + 0.001 * k
        q, qd, _ = motion(t)
        lg.on_joint_state(names, list(q), list(qd), 50.0 + t, now=1.0 + 0.001 * k)
        got = _wrench(lg, _moving_load(lg.model, t) + contact, now=1.0 + 0.001 * k)
        errors.append(np.abs(got - contact).max())
    assert lg.ft.acceleration is not None
    assert max(errors[1:]) < 0.05 < errors[0]  # the first has no q̈ yet (zero)
    # a pause longer than state_timeout (the stamps 1 ms apart): not differentiated across it
    lg.on_joint_state(names, list(POSE), [0.0] * 7, 50.706, now=2.0)
    assert lg.ft.acceleration is None
