"""
The node inside a control stack, over real DDS.

stale_command, command_joints, trajectory annotation, lifecycle configure with a bad URDF
set, configuration warnings, self-describing parameters (descriptors, ranges, a dump ->
load round trip), an identical description ignored, xacro as file source.

The ``ros2`` CLI is not available here: ``ros2 param dump`` / ``load`` are emulated with the
node's own rcl_interfaces services (ListParameters + GetParameters, then SetParameters one
call for all, non-atomic, which is what ``ros2 param load`` does).
"""

from __future__ import annotations

import time

from helpers import CONFIG_DIR
from helpers import ROOT
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from helpers.worked_example import closed_tau
from newton_euler_ros import dynamics
from newton_euler_ros.model import RobotModel
from newton_euler_ros.node.settings import parameter_spec
import numpy as np
import pytest
import yaml

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from lifecycle_msgs.msg import State  # noqa: E402
from lifecycle_msgs.msg import Transition  # noqa: E402
from lifecycle_msgs.srv import ChangeState  # noqa: E402
from lifecycle_msgs.srv import GetState  # noqa: E402
from rcl_interfaces.msg import ParameterType  # noqa: E402
from rcl_interfaces.srv import DescribeParameters  # noqa: E402
from rcl_interfaces.srv import GetParameters  # noqa: E402
from rcl_interfaces.srv import ListParameters  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
from rclpy.qos import ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402
from trajectory_msgs.msg import JointTrajectoryPoint  # noqa: E402

NAMES = ['joint1', 'joint2']
PLANAR = str(CONFIG_DIR / 'planar_rr.yaml')
EXPANDED = ROOT / 'test' / 'urdf' / 'xacro_arm_expanded.urdf'
XACRO = ROOT / 'test' / 'urdf' / 'xacro_arm' / 'arm.urdf.xacro'
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


class Stack:
    """One node process and a probe subscribed to its outputs."""

    def __init__(self, module, *ros_args, prefix='stack'):
        self.name = unique_name(prefix)
        self.proc = NodeProcess.module(
            module, self.name, *ros_args, '-r', f'joint_states:=/{self.name}/joint_states'
        )
        self.probe = Probe(unique_name('stack_probe'))
        self.stamp = 100.0
        for topic, typ in (
            ('feedforward', JointState),
            ('effort_command', Float64MultiArray),
            ('trajectory_out', JointTrajectory),
        ):
            self.probe.subscribe(self.topic(topic), typ)
        self.probe.node.create_subscription(
            DiagnosticArray,
            '/diagnostics',
            lambda m: self.probe.received['/diagnostics_t'].append((time.monotonic(), m)),
            10,
        )

    def topic(self, t):
        return f'/{self.name}/{t}'

    def received(self, t):
        return self.probe.received[self.topic(t)]

    def send_state(self, q, qd=(0.0, 0.0), names=NAMES):
        self.stamp += 0.01
        self.probe.publish(self.topic('joint_states'), joint_state(names, q, qd, self.stamp))
        return self.stamp

    def feedforward_of(self, q, qd=(0.0, 0.0), names=NAMES, tries=5):
        """Return the feedforward for a state, publishing it again if it is lost (best effort)."""
        for _ in range(tries):
            ff = self.feedforward_for(self.send_state(q, qd, names), timeout=1.0)
            if ff is not None:
                return ff
        return None

    def feedforward_for(self, stamp, timeout=3.0):
        def find():
            return [m for m in self.received('feedforward') if abs(stamp_of(m) - stamp) < 1e-9]

        self.probe.wait_for(lambda: bool(find()), timeout)
        found = find()
        return found[0] if found else None

    def model_status(self, after, timeout=5.0):
        box = []

        def find():
            for t, m in reversed(self.probe.received['/diagnostics_t']):
                for s in m.status:
                    if t > after and s.name == f'{self.name}: model':
                        box[:] = [s]
                        return True
            return False

        assert self.probe.wait_for(find, timeout), 'no diagnostics'
        return box[0].message, {kv.key: kv.value for kv in box[0].values}

    def call(self, srv, suffix, request, timeout=5.0):
        return self.probe.call(srv, f'/{self.name}/{suffix}', request, timeout)

    def close(self):
        self.probe.close()
        return self.proc.finish()


@pytest.fixture
def stacks():
    made = []

    def start(*args, **kw):
        made.append(Stack(*args, **kw))
        return made[-1]

    yield start
    for s in made:
        s.close()


def planar(**extra):
    args = ['--params-file', PLANAR]
    for k, v in extra.items():
        args += ['-p', f'{k}:={v}']
    return args


def ready(stack, timeout=30.0):
    assert stack.proc.wait_for_output('ready', timeout), stack.proc.output()
    assert stack.probe.wait_connected(stack.topic('joint_states'), JointState)


# ----------------------------------------------------------------------------- stale_command
def test_zero_on_stale_once_then_silence_and_command_joints_order(stacks):
    s = stacks(
        'inverse_dynamics_node', *planar(state_timeout=0.3, command_joints='[joint2, joint1]')
    )
    ready(s)
    q = [0.4, -0.3]
    for _ in range(10):
        stamp = s.send_state(q)
        s.probe.spin_for(0.02)
    ff = s.feedforward_for(stamp)
    assert ff is not None
    # stale 0.3 s after the last state: one zero command after the torque commands (a loaded
    # machine may drop a best-effort state, so their count is checked below), then nothing
    assert s.probe.wait_for(
        lambda: [list(m.data) for m in s.received('effort_command')][-1:] == [[0.0, 0.0]], 3.0
    ), [list(m.data) for m in s.received('effort_command')]
    s.probe.spin_for(1.0)
    commands = [list(m.data) for m in s.received('effort_command')]
    torques, after = commands[:-1], commands[-1:]
    tau = closed_tau(q, [0.0, 0.0], [0.0, 0.0])
    # command_joints [joint2, joint1]: the command is the feed-forward reversed
    # joint_states is best effort (sensor-data QoS): a loaded machine may drop a state
    assert len(torques) >= 5, commands
    for command in torques:
        np.testing.assert_allclose(command, tau[::-1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(torques[-1], list(ff.effort)[::-1], rtol=0, atol=0)
    assert after == [[0.0, 0.0]], after
    assert 'published one all-zero ~/effort_command' in s.proc.output()
    assert s.proc.wait_for_output('stale joint_states: [', 3.0), s.proc.output()
    # fresh states: torques again; stale again: one more zero
    for _ in range(5):
        s.send_state(q)
        s.probe.spin_for(0.02)
    s.probe.spin_for(1.0)
    data = [list(m.data) for m in s.received('effort_command')]
    assert data[-1] == [0.0, 0.0] and data[-2] != [0.0, 0.0]
    assert sum(d == [0.0, 0.0] for d in data) == 2
    # hold: nothing after the last torque command
    res = s.probe.set_parameters(s.name, {'stale_command': 'hold'})
    assert res.successful, res.reason
    count = len(data)
    for _ in range(5):
        s.send_state(q)
        s.probe.spin_for(0.02)
    s.probe.spin_for(1.0)
    data = [list(m.data) for m in s.received('effort_command')]
    assert len(data) > count and all(d != [0.0, 0.0] for d in data[count:])


@pytest.mark.parametrize(
    'args, message',
    [
        (
            planar(command_joints='[joint1, elbow]'),
            "command_joints: 'elbow' is not a joint of the model",
        ),
        (['-p', 'robot.source:=urdf', '-p', 'robot.root_link:=base'], 'robot.tip_link: required'),
        (
            [
                '-p',
                'robot.source:=urdf',
                '-p',
                'robot.root_link:=left_base_link',
                '-p',
                'robot.tip_link:=nope',
                '-p',
                f'robot.description_file:={EXPANDED}',
            ],
            "'nope'",
        ),
    ],
    ids=['command_joints', 'urdf_without_tip', 'description_file_bad_tip'],
)
def test_bad_startup_configuration_exits_1_naming_it(args, message):
    name = unique_name('stack_bad')
    proc = NodeProcess.module('inverse_dynamics_node', name, *args)
    proc.proc.wait(60)
    rc, out = proc.finish()
    assert rc == 1, out
    assert 'invalid configuration' in out and message in out, out


# ----------------------------------------------------------------------------- trajectories
def test_trajectory_annotation_equals_the_library_at_every_point(stacks):
    s = stacks('inverse_dynamics_node', *planar())
    ready(s)
    assert s.probe.wait_connected(s.topic('trajectory_in'), JointTrajectory)
    rng = np.random.default_rng(11)
    q, qd, qdd = (rng.uniform(-2, 2, (30, 2)) for _ in range(3))
    msg = JointTrajectory(joint_names=['joint2', 'joint1'])
    for i in range(30):
        p = JointTrajectoryPoint(
            positions=list(q[i, ::-1]),
            velocities=list(qd[i, ::-1]),
            accelerations=list(qdd[i, ::-1]),
        )
        p.time_from_start.sec = i
        msg.points.append(p)
    s.probe.publish(s.topic('trajectory_in'), msg)
    assert s.probe.wait_for(lambda: s.received('trajectory_out'), 5.0)
    out = s.received('trajectory_out')[0]
    assert list(out.joint_names) == ['joint2', 'joint1'] and len(out.points) == 30
    model = RobotModel.from_yaml(PLANAR)
    for i, p in enumerate(out.points):
        expect = dynamics.inverse_dynamics(model, q[i], qd[i], qdd[i])[::-1]
        np.testing.assert_allclose(p.effort, expect, rtol=0, atol=1e-12)
        np.testing.assert_allclose(p.effort, closed_tau(q[i], qd[i], qdd[i])[::-1], atol=1e-9)
        assert p.time_from_start.sec == i and list(p.positions) == list(q[i, ::-1])
    # a model joint missing: rejected with a reason, nothing published
    t0 = time.monotonic()
    s.probe.publish(
        s.topic('trajectory_in'),
        JointTrajectory(joint_names=['joint1'], points=[JointTrajectoryPoint(positions=[0.1])]),
    )
    s.probe.spin_for(0.5)
    assert len(s.received('trajectory_out')) == 1
    assert 'rejected trajectory message (trajectory.missing_joints)' in s.proc.output()
    del t0


# ----------------------------------------------------------------------------- lifecycle
def test_lifecycle_configure_fails_on_a_bad_urdf_set_and_without_a_description(stacks):
    s = stacks(
        'lifecycle_node',
        '-p',
        'robot.source:=urdf',
        '-p',
        'robot.root_link:=left_base_link',
        '-p',
        'robot.tip_link:=left_tool9',
        '-p',
        'robot_description_timeout:=0.5',
        '-r',
        'robot_description:=robot_description_' + unique_name('t'),
        prefix='stack_lc',
    )
    assert s.proc.wait_for_output('unconfigured', 30), s.proc.output()

    def change(tid):
        req = ChangeState.Request(transition=Transition(id=tid))
        return s.call(ChangeState, 'change_state', req, timeout=15).success

    def state():
        return s.call(GetState, 'get_state', GetState.Request()).current_state.id

    # the topic route: no description within robot_description_timeout -> FAILURE
    assert change(Transition.TRANSITION_CONFIGURE) is False
    assert state() == State.PRIMARY_STATE_UNCONFIGURED
    assert 'no valid description within 0.5 s' in s.proc.output()
    # a description given as parameter, with a tip link it does not have -> FAILURE, reason logged
    res = s.probe.set_parameters(s.name, {'robot_description': EXPANDED.read_text()})
    assert res.successful, res.reason
    assert change(Transition.TRANSITION_CONFIGURE) is False
    assert state() == State.PRIMARY_STATE_UNCONFIGURED
    assert 'configure failed' in s.proc.output() and 'left_tool9' in s.proc.output()
    # fixed while unconfigured: configure succeeds, the joint order is readable
    res = s.probe.set_parameters(s.name, {'robot.tip_link': 'left_tool0'})
    assert res.successful, res.reason
    assert change(Transition.TRANSITION_CONFIGURE) is True
    assert state() == State.PRIMARY_STATE_INACTIVE
    got = s.call(GetParameters, 'get_parameters', GetParameters.Request(names=['robot.joints']))
    assert list(got.values[0].string_array_value) == ['left_shoulder', 'left_elbow']


# ----------------------------------------------------------------------------- warnings
def test_configuration_warnings(stacks, tmp_path):
    params = tmp_path / 'arm.yaml'
    params.write_text(
        yaml.safe_dump({'inverse_dynamics': {'ros__parameters': {'payload': {'mass': 1.0}}}})
    )
    s = stacks(
        'inverse_dynamics_node',
        '--params-file',
        str(params),
        '-p',
        'state_timout:=1.0',
        '-p',
        'diagnostics_period:=0.2',
    )
    ready(s)
    out = s.proc.output()
    assert f'--params-file {params} has no entry for this node' in out
    assert "its entries: ['inverse_dynamics']" in out
    assert "unknown parameter 'state_timout' (ignored); did you mean 'state_timeout'?" in out
    assert 'pass --params-file to use yours' not in out  # one was passed
    # a misspelt joint name: the console says which joints are awaited
    panda = [f'panda_joint{i}' for i in range(1, 8)]
    names = panda[:-1] + ['panda_jiont7']
    for i in range(5):  # best effort: the first message after matching may be lost
        s.probe.publish(s.topic('joint_states'), joint_state(names, [0.0] * 7, None, 200.0 + i))
        s.probe.spin_for(0.1)
    assert s.proc.wait_for_output("waiting for joints ['panda_joint7']", 5.0), s.proc.output()
    # unknown parameters are not declared (a dump would carry them into every load)
    got = s.call(ListParameters, 'list_parameters', ListParameters.Request())
    assert 'state_timout' not in got.result.names and 'state_timeout' in got.result.names


# ----------------------------------------------------------------------------- descriptors
def all_parameters(s):
    """``ros2 param dump``: every parameter's name, descriptor and value."""
    names = list(s.call(ListParameters, 'list_parameters', ListParameters.Request()).result.names)
    descs = s.call(
        DescribeParameters, 'describe_parameters', DescribeParameters.Request(names=names)
    )
    values = s.call(GetParameters, 'get_parameters', GetParameters.Request(names=names)).values
    return names, list(descs.descriptors), list(values)


def test_descriptors_describe_every_parameter_and_ranges_are_enforced(stacks):
    s = stacks('inverse_dynamics_node', *planar())
    ready(s)
    names, descs, _ = all_parameters(s)
    by_name = dict(zip(names, descs))
    for required in (
        'stale_command',
        'command_joints',
        'robot_description_timeout',
        'friction.breakaway_lookahead',
        'robot.description_file',
        'robot.joints',
    ):
        assert required in by_name, required
    for name, d in by_name.items():
        if name in ('use_sim_time', 'start_type_description_service'):
            continue
        assert d.description.strip(), name
        assert d.read_only is (not parameter_spec(name).writable), name
    assert by_name['robot.joint1.mass'].read_only and by_name['robot.source'].read_only
    assert not by_name['payload.mass'].read_only
    st = by_name['state_timeout'].floating_point_range[0]
    assert (st.from_value, st.to_value) == (1e-3, 3600.0)
    assert by_name['payload.mass'].floating_point_range[0].to_value == 1e4
    assert by_name['mass_matrix_decimation'].integer_range[0].from_value == 1
    assert '[kg]' in by_name['payload.mass'].description

    def rejected(name, value, text):
        res = s.probe.set_parameters(s.name, {name: value})
        assert not res.successful and text in res.reason, (name, res.reason)

    rejected('state_timeout', 1e-300, 'state_timeout')
    rejected('payload.mass', 1e308, 'payload.mass')
    # '[0, 0, 0.1]' (what ros2 param set sends for a mixed list) is read as doubles:
    # test/ros/test_parameters_declared.py; any other string says how to write the list
    rejected('payload.com', '[0, zero, 0.1]', "got a string ('[0, zero, 0.1]'); write")
    rejected('payload.com', [True, False, True], 'got a bool array')
    rejected('payload.com', [0.0, 0.0, 1e9], 'payload.com')
    rejected('robot.joint1.mass', 2.0, 'read-only')
    rejected('publish_feedforward', 1, 'Type.INTEGER')  # rclpy: static type, names the given one
    # byte arrays (rclpy's Parameter cannot build one from a list of bytes objects: raw message)
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.msg import ParameterValue

    raw = ParameterMsg(
        name='payload.com',
        value=ParameterValue(
            type=ParameterType.PARAMETER_BYTE_ARRAY, byte_array_value=[b'a', b'b', b'c']
        ),
    )
    (res,) = s.call(
        SetParameters, 'set_parameters', SetParameters.Request(parameters=[raw])
    ).results
    assert not res.successful and 'got a byte array' in res.reason, res.reason
    # integers are numbers: accepted for a double, the model uses them
    assert s.probe.set_parameters(s.name, {'payload.mass': 2}).successful


def test_dump_then_load_sets_every_writable_parameter_without_a_failure(stacks):
    s = stacks('inverse_dynamics_node', *planar())
    ready(s)
    before = s.feedforward_of([0.3, 0.2])
    names, descs, values = all_parameters(s)
    params = [
        Parameter.from_parameter_msg(
            __import__('rcl_interfaces.msg', fromlist=['Parameter']).Parameter(name=n, value=v)
        ).to_parameter_msg()
        for n, v in zip(names, values)
        if v.type != ParameterType.PARAMETER_NOT_SET
    ]
    results = s.call(
        SetParameters, 'set_parameters', SetParameters.Request(parameters=params)
    ).results
    read_only = {n for n, d in zip(names, descs) if d.read_only}
    failed = {}
    for p, r in zip(params, results):
        if not r.successful:
            failed[p.name] = r.reason
    assert set(failed) == read_only & {p.name for p in params}, (failed, len(params), results)
    assert all('read-only' in reason for reason in failed.values())
    writable = [p.name for p in params if p.name not in read_only]
    assert 'payload.mass' in writable and 'friction.viscous' in writable
    out = s.proc.output()
    assert 'parameter change rejected' not in out and 'parameters applied' not in out
    after = s.feedforward_of([0.3, 0.2])
    assert list(after.effort) == list(before.effort)


# ----------------------------------------------------------------------------- descriptions
def test_identical_description_ignored_and_joint_order_readable(stacks):
    topic = '/' + unique_name('stack_desc')
    s = stacks(
        'inverse_dynamics_node',
        '-p',
        'robot.source:=urdf',
        '-p',
        'robot.root_link:=left_base_link',
        '-p',
        'robot.tip_link:=left_tool0',
        '-p',
        'diagnostics_period:=0.2',
        '-r',
        f'robot_description:={topic}',
    )
    ready(s)
    pub = s.probe.publisher(topic, String, LATCHED)
    xml = EXPANDED.read_text()
    for _ in range(3):
        pub.publish(String(data=xml))
        s.probe.spin_for(0.3)
    assert s.proc.wait_for_output('model built from robot_description', 5.0)
    s.probe.spin_for(0.5)
    assert s.proc.output().count('model built from robot_description') == 1
    message, values = s.model_status(time.monotonic())
    assert values['generation'] == '1', (message, values)
    got = s.call(GetParameters, 'get_parameters', GetParameters.Request(names=['robot.joints']))
    assert list(got.values[0].string_array_value) == ['left_shoulder', 'left_elbow']
    model = RobotModel.from_urdf(xml, 'left_base_link', 'left_tool0')
    ff = s.feedforward_of([0.2, 0.5], [0.1, -0.3], names=['left_shoulder', 'left_elbow'])
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(model, [0.2, 0.5], [0.1, -0.3], [0, 0]), atol=1e-12
    )
    # a rejected description: diagnostics say why (the running model stays)
    pub.publish(String(data=xml.replace('left_tool0', 'other_tool')))
    assert s.proc.wait_for_output('robot_description rejected', 5.0)


def test_xacro_file_source_equals_the_expanded_urdf(stacks, tmp_path):
    pytest.importorskip('xacro')
    params = tmp_path / 'xacro.yaml'
    params.write_text(
        yaml.safe_dump(
            {
                '/**': {
                    'ros__parameters': {
                        'robot': {
                            'source': 'urdf',
                            'root_link': 'left_base_link',
                            'tip_link': 'left_tool0',
                            'description_file': str(XACRO),
                            'xacro_args': ['prefix:=left_', 'tool_mass:=0.7'],
                        }
                    }
                }
            }
        )
    )
    s = stacks('inverse_dynamics_node', '--params-file', str(params))
    ready(s)
    model = RobotModel.from_urdf(EXPANDED.read_text(), 'left_base_link', 'left_tool0')
    q, qd = [0.7, -0.4], [0.3, 0.2]
    ff = s.feedforward_of(q, qd, names=['left_shoulder', 'left_elbow'])
    assert ff is not None, s.proc.output()
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(model, q, qd, [0, 0]), rtol=0, atol=1e-12
    )
