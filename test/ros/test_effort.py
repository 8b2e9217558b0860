"""
Measured effort over real DDS.

~/collision after a tip-wrench step, ~/external_wrench, ~/reset_external_torque and
~/estimate_payload (parameters set through the node's own path).

The probe publishes a Panda motion at 1 kHz with the exact effort of our inverse dynamics
(stamps = the motion's times, each message sent when the wall clock reaches its stamp).
"""

from __future__ import annotations

import threading
import time

from helpers import CONFIG_DIR
from helpers import load
from helpers.effort import CENTRES
from helpers.effort import exact_effort
from helpers.effort import sine_motion
from helpers.effort import STEP_FORCE
from helpers.effort import STEP_TORQUE
from helpers.ros import finish_after
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from newton_euler_ros import dynamics
import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from rcl_interfaces.msg import ParameterEvent  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Bool  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

RATE = 1000.0
MODEL = load('panda')
NAMES = MODEL.joint_names


def _start(*params):
    """Start the Panda node and a probe of its effort outputs; stopped again if it fails."""
    name = unique_name('eff')
    probe = Probe(unique_name('probe'))
    for topic, kind in (
        ('collision', Bool),
        ('external_torque', JointState),
        ('external_wrench', WrenchStamped),
    ):
        probe.node.create_subscription(
            kind,
            f'/{name}/{topic}',
            lambda m, t=topic: probe.received[t].append((time.time(), m)),
            1000,
        )
    proc = NodeProcess.inverse_dynamics(
        name, CONFIG_DIR / 'panda.yaml', ('external_torque.gain:=100.0',) + params
    )
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        assert probe.wait_connected(f'/{name}/joint_states', JointState)
    except BaseException:
        finish_after(proc, probe)
        raise
    return name, proc, probe


def _message(q, qd, effort, stamp):
    msg = joint_state(NAMES, q, qd, stamp)
    msg.effort = [float(x) for x in effort]
    return msg


def _play(probe, name, q, qd, effort, start):
    """
    Publish sample k when the wall clock reaches ``start + k / RATE`` (its stamp).

    From a thread, while the probe spins here (arrival times are taken in its callbacks).
    """
    pub = probe.publisher(f'/{name}/joint_states', JointState)
    messages = [_message(q[k], qd[k], effort[k], start + k / RATE) for k in range(len(q))]

    def play():
        for k, msg in enumerate(messages):
            stamp = start + k / RATE
            while time.time() < stamp:
                time.sleep(0.0002)
            pub.publish(msg)

    thread = threading.Thread(target=play)
    thread.start()
    while thread.is_alive():
        probe.executor.spin_once(timeout_sec=0.01)
    thread.join()


def _sample_of(msg, start: float) -> int:
    """Index of the sample ``msg`` is stamped with (sample k is stamped ``start + k / RATE``)."""
    return int(round((stamp_of(msg) - start) * RATE))


def test_collision_after_a_tip_wrench_step_and_the_wrench_over_dds():
    """
    Check that the flag turns true within 10 ms of stamps after the first contact sample.

    The wall-clock latency (to its arrival here) is printed, its target is checked by make
    bench (benchmarks/effort.py: this machine's load must not fail a functional test).
    """
    # thresholds 1 N·m: the step's |τ_ext| reaches 4-13x that, free motion stays below 1e-3;
    # reliable joint_states: a loaded machine delays samples rather than dropping them
    name, proc, probe = _start(
        'external_torque.threshold:=[1.0,1.0,1.0,1.0,1.0,1.0,1.0]',
        'joint_states_qos:=reliable',
        'diagnostics_period:=0.2',
        # the observer goes idle (and publishes collision false) state_timeout after the
        # input stops: longer than the 0.5 s this test listens after the last sample
        'state_timeout:=2.0',
    )
    statuses = []
    try:
        probe.node.create_subscription(
            DiagnosticArray,
            '/diagnostics',
            lambda m: statuses.extend(s for s in m.status if s.name == f'{name}: external_torque'),
            10,
        )
        t = np.arange(0.0, 1.2, 1.0 / RATE)
        t_step = 0.8
        q, qd, qdd = sine_motion(CENTRES['panda'], t)
        effort = exact_effort(MODEL, q, qd, qdd, t, t_step)
        start = float(np.ceil(time.time())) + 1.0
        _play(probe, name, q, qd, effort, start)
        probe.spin_for(0.5)
        flags = probe.received['collision']
        # the probe (one Python executor, three 1 kHz topics) may miss some under load
        assert len(flags) >= 200, (len(flags), proc.output()[-2000:])
        first_contact = start + t_step
        assert not any(m.data for at, m in flags if at < first_contact)
        assert flags[-1][1].data
        torques = probe.received['external_torque']
        assert not any(max(map(abs, m.effort)) > 1e-3 for at, m in torques if at < first_contact)
        # the node's own record: the stamp of the sample that set the flag
        assert probe.wait_for(lambda: statuses, 5)
        values = {kv.key: kv.value for kv in statuses[-1].values}
        assert values['collisions'] == '1' and values['collision'] == 'True'
        detected = float(values['last_collision_time'])
        arrival = next(at for at, m in flags if m.data)
        print(
            f'collision: {1e3 * (detected - first_contact):.2f} ms of stamps, arrival '
            f'{1e3 * (arrival - first_contact):.2f} ms after the first contact sample'
        )
        assert 0.0 < detected - first_contact <= 0.010
        # the last estimates: r and the wrench the end effector exerts (tool frame), within 1 %,
        # against the sample the estimate is stamped with: under load the last estimate to
        # arrive is not the one of the last sample sent
        at, js = torques[-1]
        assert list(js.name) == list(NAMES)
        k = _sample_of(js, start)
        assert t[k] >= t_step + 0.1, f'the last estimate is of t = {t[k]:.3f} s, too early'
        ext = -dynamics.jacobian(MODEL, q[k]).T @ np.concatenate([STEP_FORCE, STEP_TORQUE])
        assert np.abs(np.array(js.effort) - ext).max() <= 0.01 * np.abs(ext).max()
        at, ws = probe.received['external_wrench'][-1]
        assert ws.header.frame_id == 'tool' and ws.header.stamp == js.header.stamp
        f = np.array([ws.wrench.force.x, ws.wrench.force.y, ws.wrench.force.z])
        n = np.array([ws.wrench.torque.x, ws.wrench.torque.y, ws.wrench.torque.z])
        assert np.linalg.norm(f - STEP_FORCE) <= 0.01 * 20.0
        assert np.linalg.norm(n - STEP_TORQUE) <= 0.01 * 2.0
        answer = probe.call(Trigger, f'/{name}/reset_external_torque', Trigger.Request())
        assert answer.success, answer.message
    finally:
        finish_after(proc, probe)


def test_estimate_payload_sets_the_parameters_or_refuses_with_a_reason():
    name, proc, probe = _start('payload_estimation.window:=5.0')
    events = []
    try:
        probe.node.create_subscription(ParameterEvent, '/parameter_events', events.append, 100)
        refused = probe.call(Trigger, f'/{name}/estimate_payload', Trigger.Request())
        assert not refused.success and 'no joint states with effort' in refused.message
        assert 'condition number' in refused.message
        mass, com = 1.3, np.array([0.03, -0.02, 0.05])
        truth = MODEL.with_payload(mass, com)
        poses = np.random.default_rng(9).uniform(-1.0, 1.0, (6, 7))
        q = np.repeat(poses, 400, axis=0)
        zero = np.zeros_like(q)
        noise = np.random.default_rng(10).normal(0.0, 0.05, q.shape)
        effort = dynamics.inverse_dynamics(truth, q, zero, zero) + noise
        _play(probe, name, q, zero, effort, time.time() + 0.2)
        probe.spin_for(0.3)
        answer = probe.call(Trigger, f'/{name}/estimate_payload', Trigger.Request(), timeout=20)
        assert answer.success, answer.message
        assert 'mass and centre of mass only' in answer.message
        assert probe.wait_for(
            lambda: any(
                p.name == 'payload.mass' for e in events if e.node.endswith(name)
                for p in e.changed_parameters + e.new_parameters
            ),
            5,
        )
        from rcl_interfaces.srv import GetParameters

        got = probe.call(
            GetParameters,
            f'/{name}/get_parameters',
            GetParameters.Request(names=['payload.mass', 'payload.com', 'payload.inertia']),
        ).values
        assert abs(got[0].double_value - mass) <= 0.01 * mass
        assert np.abs(np.array(got[1].double_array_value) - com).max() <= 5e-3
        assert list(got[2].double_array_value) == [0.0] * 6
    finally:
        finish_after(proc, probe)


def test_serialized_outputs_deserialize_to_the_messages():
    """The templates ~/external_torque and ~/external_wrench are published from."""
    from newton_euler_ros.node.ros.serialized import joint_state_template as torque_template
    from newton_euler_ros.node.ros.effort_io import wrench_template
    from rclpy.serialization import deserialize_message

    names = list(NAMES)
    r = np.linspace(-3.0, 4.0, len(names))
    torque = torque_template(names)
    for stamp, values in (((12, 345), r), ((1_800_000_000, 999_999_999), -2.0 * r)):
        torque.write('stamp', *stamp)
        torque.write('values', *values)
        js = deserialize_message(torque.serialized(), JointState)
        assert (js.header.stamp.sec, js.header.stamp.nanosec) == stamp
        assert list(js.name) == names and js.header.frame_id == ''
        assert list(js.effort) == list(values) and not js.position and not js.velocity
    wrench = wrench_template('my_tool')
    wrench.write('stamp', 7, 8)
    wrench.write('values', 1.0, 2.0, 3.0, -4.0, -5.0, -6.5)
    ws = deserialize_message(wrench.serialized(), WrenchStamped)
    assert (ws.header.stamp.sec, ws.header.stamp.nanosec, ws.header.frame_id) == (7, 8, 'my_tool')
    f, n = ws.wrench.force, ws.wrench.torque
    assert (f.x, f.y, f.z, n.x, n.y, n.z) == (1.0, 2.0, 3.0, -4.0, -5.0, -6.5)


def test_serialized_node_outputs_deserialize_to_the_messages():
    """The templates ~/feedforward, ~/effort_command and ~/mass_matrix are published from."""
    from newton_euler_ros.node.ros.serialized import array_template
    from newton_euler_ros.node.ros.serialized import joint_state_template
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64MultiArray

    names = [f'joint_{k}' for k in range(9)]  # 81 mass-matrix entries
    tau = np.linspace(-30.0, 40.0, 9)
    ff = joint_state_template(names)
    ff.write('stamp', 1_700_000_000, 123)
    ff.write_array('values', tau)
    js = deserialize_message(ff.serialized(), JointState)
    assert list(js.name) == names and list(js.effort) == list(tau)
    assert (js.header.stamp.sec, js.header.stamp.nanosec) == (1_700_000_000, 123)
    m = np.arange(81.0).reshape(9, 9) - 7.5
    mm = array_template(81, rows=9)
    mm.write_array('values', m.reshape(-1))
    msg = deserialize_message(mm.serialized(), Float64MultiArray)
    assert [(d.label, d.size, d.stride) for d in msg.layout.dim] == [
        ('rows', 9, 81),
        ('cols', 9, 9),
    ]
    np.testing.assert_array_equal(np.reshape(msg.data, (9, 9)), m)
    cmd = array_template(3)
    cmd.write_array('values', tau[:3])
    msg = deserialize_message(cmd.serialized(), Float64MultiArray)
    assert list(msg.data) == list(tau[:3]) and not msg.layout.dim
