"""
The base IMU and the wrist force/torque sensor of a real node over DDS.

One node on the Panda (its URDF written by the library, as MuJoCo accepts it, frictionless),
with a base IMU mounted off-centre and turned and an F/T sensor at an offset mount, the tool
as the payload. References computed without the node: the turning, accelerating base's
torques from Pinocchio with a free-flyer root (test/helpers/base_reference.py); the tool's
load from forward kinematics (static) and central differences of its pose (moving); MuJoCo's
F/T sensor data of a weld-mounted tool with a wrench applied to it (test/helpers/
ft_reference.py). Bad input rows: non-finite IMU and wrench data, a wrong frame_id, a bias
request with no data, each in /diagnostics, the control path answering meanwhile.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from helpers import load
from helpers.base_reference import pinocchio_joint_torques_with_base
from helpers.effort import mujoco_ready
from helpers.ft_reference import applied
from helpers.ft_reference import measure
from helpers.ft_reference import motion
from helpers.ft_reference import moving_load
from helpers.ft_reference import scene
from helpers.ft_reference import weight_wrench
from helpers.node_session import Session
from helpers.ros import finish_after
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from newton_euler_ros import ft_sensor as ft
from newton_euler_ros.transforms import rpy_matrix
import numpy as np
import pytest
from sensor_msgs.msg import Imu
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros

TIMEOUT = 0.6
IMU_XYZ, IMU_RPY = [0.3, -0.2, 0.1], [0.4, -0.7, 2.1]
OMEGA0, ALPHA, A0 = (
    np.array([0.3, -0.5, 0.8]), np.array([1.5, 0.7, -2.0]), np.array([0.6, -1.1, 0.4])
)
GRAVITY = np.array([0.0, 0.0, -9.81])
FT_XYZ, FT_RPY = [0.012, -0.018, 0.04], [0.4, -0.3, 0.9]
MOUNT = ft.SensorMount.from_xyz_rpy(FT_XYZ, FT_RPY)
#: a point-mass tool (the independent references have no spin term), sensor frame
TOOL = ft.Tool(1.3, [0.015, -0.02, 0.075])
BIAS = np.array([3.1, -1.7, 0.8, 0.12, -0.05, 0.21])
POSE = np.array([0.4, -0.9, 0.3, -2.0, 0.5, 1.1, -0.4])
MODEL = mujoco_ready(load('panda'))


def _payload_params():
    r, p = MOUNT.rotation, MOUNT.translation
    com = r @ TOOL.com + p
    return (
        f'payload.mass:={TOOL.mass!r}',
        f'payload.com:={_list(com)}',
    )


def _list(v) -> str:
    return '[' + ', '.join(repr(float(x)) for x in v) + ']'


@pytest.fixture(scope='module')
def urdfs(tmp_path_factory):
    """Return the node's URDF and Pinocchio's (the same, the tool a link under the tip)."""
    folder = tmp_path_factory.mktemp('sensors')
    text = MODEL.to_urdf()
    node_urdf = folder / 'panda.urdf'
    node_urdf.write_text(text)
    com = MOUNT.rotation @ TOOL.com + MOUNT.translation
    xyz = _list(com)[1:-1].replace(',', '')
    tool_link = (
        f'<link name="tool_body"><inertial><origin xyz="{xyz}"/>'
        f'<mass value="{TOOL.mass!r}"/>'
        '<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<joint name="tool_body_joint" type="fixed"><parent link="tool0"/>'
        '<child link="tool_body"/></joint></robot>'
    )
    loaded = folder / 'panda_tool.urdf'
    loaded.write_text(text.replace('</robot>', tool_link))
    return node_urdf, loaded


@pytest.fixture(scope='module')
def node(urdfs):
    name = unique_name('idn_sensors')
    probe = Probe(unique_name('sensors_probe'))
    proc = NodeProcess.inverse_dynamics(
        name, None, (
            'robot.source:=urdf', f'robot.description_file:={urdfs[0]}',
            'robot.root_link:=base_link', 'robot.tip_link:=tool0',
            f'state_timeout:={TIMEOUT}', 'diagnostics_period:=0.2',
            'base_imu.enabled:=true', f'base_imu.xyz:={_list(IMU_XYZ)}',
            f'base_imu.rpy:={_list(IMU_RPY)}',
            'ft_sensor.enabled:=true', f'ft_sensor.xyz:={_list(FT_XYZ)}',
            f'ft_sensor.rpy:={_list(FT_RPY)}', 'ft_sensor.frame_id:=ft_link',
            *_payload_params(),
        ),
    )
    s = Session(probe, proc, name)
    s.model = None
    try:
        for topic, kind in (('feedforward', JointState), ('gravity_compensation', JointState),
                            ('wrench_compensated', WrenchStamped)):
            probe.subscribe(s.topic(topic), kind)
        probe.node.create_subscription(
            DiagnosticArray, '/diagnostics',
            lambda m: probe.received['/diagnostics_t'].append((time.monotonic(), m)), 50,
        )
        assert proc.wait_for_output('ready', 30), proc.output()
        for topic, kind in (('joint_states', JointState), ('base_imu', Imu),
                            ('wrench_in', WrenchStamped),
                            ('desired_accelerations', Float64MultiArray)):
            assert probe.wait_connected(s.topic(topic), kind), topic
        yield s
    finally:
        rc, out = finish_after(proc, probe)
        assert rc == 0 and 'Traceback' not in out, out


@pytest.fixture()
def ros(node):
    """Return the node with every latched input of an earlier test expired."""
    node.probe.spin_for(TIMEOUT + 0.1)
    return node


def _imu(force, omega, stamp):
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp), int(round(stamp % 1 * 1e9))
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = force
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = omega
    return msg


def _imu_reading(t):
    rotation, r = rpy_matrix(IMU_RPY), np.array(IMU_XYZ)
    omega = OMEGA0 + ALPHA * t
    at_imu = A0 + np.cross(ALPHA, r) + np.cross(omega, np.cross(omega, r)) - GRAVITY
    return rotation.T @ at_imu, rotation.T @ omega


def _feed_imu(s, t_end):
    """Publish IMU samples over the 30 ms before ``t_end`` (one per 2 ms), the last 3 times."""
    times = list(np.arange(t_end - 0.03, t_end + 1e-9, 0.002))
    for t in times + [times[-1]] * 2:  # a repeated stamp changes nothing: it only arrives
        f, w = _imu_reading(t)
        s.probe.publish(s.topic('base_imu'), _imu(f, w, 100.0 + t))
        s.probe.spin_for(0.005)
    return times[-1]


def _answer(s, topic, q, qd, accel=None):
    """Publish a joint state (desired accelerations first); return the answer on ``topic``."""
    if accel is not None:
        s.probe.publish(s.topic('desired_accelerations'), Float64MultiArray(data=list(accel)))
        s.probe.spin_for(0.05)
    stamp = s.next_stamp()
    s.probe.publish(s.topic('joint_states'), joint_state(MODEL.joint_names, q, qd, stamp))
    return s.output_for(topic, stamp)


def _wrench(s, wrench, frame='ft_link'):
    """Publish a WrenchStamped; return ~/wrench_compensated of its stamp (or None)."""
    msg = WrenchStamped()
    stamp = s.next_stamp()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp), int(round(stamp % 1 * 1e9))
    msg.header.frame_id = frame
    f, t = list(map(float, wrench[:3])), list(map(float, wrench[3:]))
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = f
    msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = t
    s.probe.publish(s.topic('wrench_in'), msg)
    got = []

    def find():
        got[:] = [m for m in s.probe.received[s.topic('wrench_compensated')]
                  if abs(stamp_of(m) - stamp) < 1e-9]
        return bool(got)

    s.probe.wait_for(find, 2.0)
    return got[0] if got else None


def _vector(msg) -> np.ndarray:
    f, t = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z, t.x, t.y, t.z])


def _bias(s):
    return s.probe.call(Trigger, f'/{s.name}/bias_ft_sensor', Trigger.Request())


def test_imu_off_centre_and_turned_on_a_turning_base_against_pinocchio(ros, urdfs):
    rng = np.random.default_rng(21)
    q, qd, qdd = rng.uniform(-1.5, 1.5, (3, 7))
    t = _feed_imu(ros, 0.5)
    ff = _answer(ros, 'feedforward', q, qd, accel=qdd)
    assert ff is not None, ros.proc.output()[-2000:]
    base = (OMEGA0 + ALPHA * t, ALPHA, A0)
    expect = pinocchio_joint_torques_with_base(urdfs[1], 'base_link', q, qd, qdd, base, GRAVITY)
    scale = max(1.0, np.abs(expect).max())
    np.testing.assert_allclose(ff.effort, expect, rtol=0, atol=1e-8 * scale)
    g = ros.output_for('gravity_compensation', stamp_of(ff))
    zero = np.zeros(7)
    held = pinocchio_joint_torques_with_base(urdfs[1], 'base_link', q, zero, zero, base, GRAVITY)
    np.testing.assert_allclose(g.effort, held, rtol=0, atol=1e-8 * max(1.0, np.abs(held).max()))


def test_stale_and_non_finite_imu_fall_back_to_robot_gravity(ros, urdfs):
    after = time.monotonic()
    ros.probe.publish(ros.topic('base_imu'), _imu([np.nan, 0.0, 9.81], [0.0] * 3, 200.0))
    g = _answer(ros, 'gravity_compensation', POSE, np.zeros(7))  # no fresh IMU: the model's
    assert g is not None, ros.proc.output()[-2000:]
    zero = np.zeros(7)
    fixed = pinocchio_joint_torques_with_base(
        urdfs[1], 'base_link', POSE, zero, zero, (zero[:3],) * 3, GRAVITY
    )
    np.testing.assert_allclose(g.effort, fixed, rtol=0, atol=1e-9)
    diag = ros.latest_diagnostics(after + 0.3)
    assert diag['base_imu'][0] == 1 and 'robot.gravity' in diag['base_imu'][1], diag['base_imu']
    values = diag['input'][2]
    assert values['rejected.base_imu.non_finite'] == '1'
    assert 'linear_acceleration' in values['last_rejection.base_imu.non_finite']
    assert 'robot.gravity on a fixed base instead of the IMU' in ros.proc.output()


def test_bias_at_one_pose_then_a_contact_at_another_static_and_moving(ros):
    assert _answer(ros, 'feedforward', POSE, np.zeros(7)) is not None
    weight = weight_wrench(MODEL, POSE, (FT_XYZ, FT_RPY), TOOL.mass, TOOL.com)
    for k in range(5):  # nothing touching the tool
        assert _answer(ros, 'feedforward', POSE, np.zeros(7)) is not None
        assert _wrench(ros, BIAS + weight) is not None, (k, ros.proc.output()[-1500:])
    res = _bias(ros)
    assert res.success, res.message
    contact = np.array([4.0, -2.5, 7.0, 0.3, -0.6, 0.15])
    other = np.array([-0.5, 0.6, -0.2, -1.2, -0.8, 2.0, 0.9])
    assert _answer(ros, 'feedforward', other, np.zeros(7)) is not None
    w = weight_wrench(MODEL, other, (FT_XYZ, FT_RPY), TOOL.mass, TOOL.com)
    got = _wrench(ros, BIAS + w + contact)
    np.testing.assert_allclose(_vector(got), contact, atol=1e-9)
    q, qd, qdd = motion(0.7)
    assert _answer(ros, 'feedforward', q, qd, accel=qdd) is not None
    moving = moving_load(MODEL, motion, 0.7, (FT_XYZ, FT_RPY), TOOL.mass, TOOL.com)
    got = _wrench(ros, BIAS + moving + contact)
    np.testing.assert_allclose(_vector(got), contact, atol=2e-3)


def test_mujoco_wrench_on_the_tool_is_what_the_node_leaves(ros):
    pytest.importorskip('mujoco')  # a test-only dependency
    # MuJoCo needs a positive inertia: 1e-9 kg·m² changes the wrench by less than 1e-8
    mm, d = scene(MODEL, MOUNT, ft.Tool(TOOL.mass, TOOL.com, [1e-9, 1e-9, 1e-9, 0, 0, 0]))
    force, torque = np.array([6.0, -3.5, 9.0]), np.array([0.4, -0.7, 0.25])
    rng = np.random.default_rng(8)
    # the bias from one MuJoCo sample at rest at POSE, nothing applied: zero
    applied(mm, d, np.zeros(3), np.zeros(3))
    assert _answer(ros, 'feedforward', POSE, np.zeros(7)) is not None
    assert _wrench(ros, measure(mm, d, POSE, np.zeros(7), np.zeros(7))) is not None
    res = _bias(ros)
    assert res.success and 'bias set from 1 samples' in res.message, res.message
    for _ in range(3):
        q, qd, qdd = rng.uniform(-1.5, 1.5, (3, 7))
        expected = applied(mm, d, force, torque)
        measured = measure(mm, d, q, qd, qdd)
        assert _answer(ros, 'feedforward', q, qd, accel=qdd) is not None
        got = _vector(_wrench(ros, measured))
        reference = expected()
        np.testing.assert_allclose(got, reference, rtol=0, atol=1e-6 * np.abs(reference).max())


def test_bad_wrenches_and_a_bias_without_data_are_rejected_with_the_reason(ros):
    res = _bias(ros)  # nothing in the last 0.5 s
    assert not res.success and 'bias_ft_sensor.no_data' in res.message, res.message
    after = time.monotonic()
    assert _answer(ros, 'feedforward', POSE, np.zeros(7)) is not None
    assert _wrench(ros, np.array([np.nan] + [0.0] * 5)) is None
    assert _wrench(ros, np.zeros(6), frame='world') is None
    assert _answer(ros, 'feedforward', POSE, np.zeros(7)) is not None  # control path on
    ros.probe.spin_for(0.3)
    values = ros.latest_diagnostics(after + 0.3)['input'][2]
    assert values['rejected.wrench_in.non_finite'] == '1'
    assert values['rejected.wrench_in.wrong_frame'] == '1'
    assert "'world'" in values['last_rejection.wrench_in.wrong_frame']
    assert int(values['rejected.bias_ft_sensor.no_data']) >= 1
