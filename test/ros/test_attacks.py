"""
Attack a running node over real DDS.

Attacks on a running node over real DDS: a changed joint count (topic and parameter),
huge name lists, future stamps, absurd but finite values, memory and log amplification,
SIGTERM during a long callback, and the node right after a flood.

Most tests share one node on the embedded Panda (``panda``); every message they send is
stamped with the wall clock (the node's ROS clock), so no test's stamps lock out another's.
"""

from __future__ import annotations

import json
import os
import signal
import time

from helpers.ros import cpu_seconds
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import PYTHON
from helpers.ros import rss
from helpers.ros import stamp_of
from helpers.ros import unique_name
from helpers.timing import bare_node_shutdown
from helpers.timing import MIN_FLOOD_HZ
from helpers.timing import scaled_bound
from helpers.urdfs import planar_chain
from helpers.urdfs import with_disconnected_chain
from newton_euler_ros import dynamics
from newton_euler_ros.configs import config_path
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from rclpy.qos import DurabilityPolicy  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
from rclpy.qos import ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402
from trajectory_msgs.msg import JointTrajectoryPoint  # noqa: E402

PANDA = tuple(f'panda_joint{i}' for i in range(1, 8))
Q = np.array([0.1, -0.7, 0.2, -2.2, 0.1, 1.6, 0.7])
GRAVITY = [0.0, -9.81, 0.0]
MB = 1024 * 1024
LATCHED = QoSProfile(
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: a stamp in 2036 (header.stamp.sec is an int32: 2.2e9 would wrap to a negative, unstamped)
FAR_FUTURE = 2.1e9


class Node:
    """A node process, a probe receiving its feed-forward and diagnostics."""

    def __init__(self, prefix: str, *ros_args: str):
        self.name = unique_name(prefix)
        self.js = f'/{self.name}/joint_states'
        self.proc = NodeProcess.module(
            'inverse_dynamics_node',
            self.name,
            '-p',
            'diagnostics_period:=0.2',
            '-r',
            f'joint_states:={self.js}',
            '-r',
            f'robot_description:=/{self.name}/robot_description',
            *ros_args,
        )
        try:
            self.probe = Probe(unique_name(prefix + '_probe'))
        except BaseException:
            self.proc.close()
            raise
        self.probe.subscribe(self.topic('feedforward'), JointState)
        self.diags = []
        self.probe.node.create_subscription(
            DiagnosticArray, '/diagnostics', self._on_diagnostics, 50
        )

    def _on_diagnostics(self, msg):
        for s in msg.status:
            if s.name == f'{self.name}: input':
                self.diags.append((time.monotonic(), {kv.key: kv.value for kv in s.values}))

    def topic(self, t: str) -> str:
        return f'/{self.name}/{t}'

    def publish(self, t: str, msg, qos=10):
        self.probe.publish(t if t.startswith('/') else self.topic(t), msg, qos)

    def feedforward(self, names, q, timeout: float = 5.0, stamp: float | None = None):
        """Publish the state (again every 0.25 s) until its feed-forward arrives, or None."""
        stamp = time.time() if stamp is None else stamp
        box = []

        def find():
            box[:] = [
                m
                for m in self.probe.received[self.topic('feedforward')]
                if abs(stamp_of(m) - stamp) < 1e-6
            ]
            return bool(box)

        end = time.monotonic() + timeout
        while not box and time.monotonic() < end:
            self.publish(self.js, joint_state(names, q, np.zeros(len(q)), stamp))
            self.probe.wait_for(find, min(0.25, max(0.0, end - time.monotonic())))
        return box[0] if box else None

    def input_diagnostics(self, after: float, timeout: float = 5.0) -> dict:
        """Return the node's ``input`` diagnostics values, the first received after ``after``."""
        box = []

        def find():
            box[:] = [v for t, v in self.diags if t > after][:1]
            return bool(box)

        assert self.probe.wait_for(find, timeout), 'no diagnostics: ' + self.proc.output()[-2000:]
        return box[0]

    def rejected(self, reason: str, after: float = -1.0) -> int:
        """``rejected.<reason>`` in the newest diagnostics received after ``after``."""
        values = [v for t, v in self.diags if t > after][-1:]
        return int(values[0].get(f'rejected.{reason}', 0)) if values else 0

    def until_rejected(self, reason: str, send, timeout: float = 15.0) -> bool:
        """
        Call ``send()`` until the node counts one more ``reason``.

        Call ``send()`` again every 0.1 s until the node counts one more ``reason``: a
        best-effort message of megabytes is often lost between processes (a 2.3 MB
        JointState sent every 0.5 s arrived 0 times in 10 here, while more frequent sends
        get some through).
        """
        self.input_diagnostics(time.monotonic())
        before = self.rejected(reason)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            send()
            if self.probe.wait_for(lambda: self.rejected(reason) > before, 0.1):
                return True
        return False

    def log_bytes(self) -> int:
        return os.path.getsize(self.proc.log.name)

    def close(self) -> str:
        try:
            self.probe.close()
        finally:
            rc, out = self.proc.finish()
        assert rc == 0, out[-3000:]
        assert 'Traceback' not in out, out[-3000:]
        return out


@pytest.fixture(scope='module')
def panda():
    node = Node('idn_attack')
    try:
        assert node.proc.wait_for_output('ready', 60), node.proc.output()
        assert node.probe.wait_connected(node.js, JointState)
        assert node.probe.wait_connected(node.topic('reference'), JointTrajectory)
        assert node.probe.wait_connected(node.topic('contact_wrench'), WrenchStamped)
        assert node.feedforward(PANDA, Q, timeout=20) is not None, node.proc.output()
        yield node
    finally:
        out = node.close()
    assert 'RuntimeWarning' not in out and 'overflow' not in out, out[-3000:]


@pytest.fixture(scope='module')
def panda_model():
    return RobotModel.from_yaml(config_path('panda'))


# ------------------------------------------------------------------ 2: huge name lists
def test_huge_joint_state_and_reference_cost_no_outage(panda):
    """
    Check that huge name lists are rejected without an outage.

    10^5 names with a model joint twice on joint_states, then 10^5 names on ~/reference:
    each rejected and the next valid state answered at once (before: 50,000 names stalled
    the node 26 s).
    """
    wheels = [f'wheel_{k}' for k in range(100_000)]
    names = [PANDA[0]] + wheels + [PANDA[0]]
    log0 = panda.log_bytes()
    state = joint_state(names, np.zeros(len(names)))
    assert panda.until_rejected(
        'joint_states.duplicate_name', lambda: panda.publish(panda.js, state)
    ), panda.proc.output()[-2000:]
    assert panda.feedforward(PANDA, Q, timeout=3.0) is not None, panda.proc.output()[-2000:]
    point = JointTrajectoryPoint(positions=[0.0] * len(wheels))
    reference = JointTrajectory(joint_names=wheels, points=[point])
    assert panda.until_rejected(
        'reference.unknown_name', lambda: panda.publish('reference', reference)
    ), panda.proc.output()[-2000:]
    assert panda.feedforward(PANDA, Q, timeout=3.0) is not None, panda.proc.output()[-2000:]
    values = panda.input_diagnostics(time.monotonic())
    detail = values['last_rejection.reference.unknown_name']
    assert '(100000 names for 7 joints)' in detail and len(detail) < 1100, detail
    detail = values['last_rejection.joint_states.duplicate_name']
    assert f"['{PANDA[0]}'] given twice (of 100002 names)" in detail, detail
    assert panda.log_bytes() - log0 < 20_000  # the log lines name a few of the names only


# ------------------------------------------------------------------ 3: stamp lock-out
def test_future_stamps_do_not_lock_out_the_real_source(panda):
    """
    Check that future stamps do not lock out the real source.

    A second source stamping 2036 every 0.2 s: rejected (stamp_future); the real source,
    stamped by the clock, keeps getting answers.
    """
    answered, sent = 0, 0
    end = time.monotonic() + 3.0
    next_attack = 0.0
    while time.monotonic() < end:
        if time.monotonic() >= next_attack:
            panda.publish(panda.js, joint_state(PANDA, Q + 0.3, np.zeros(7), FAR_FUTURE))
            next_attack = time.monotonic() + 0.2
        sent += 1
        answered += panda.feedforward(PANDA, Q, timeout=0.5) is not None
        panda.probe.spin_for(0.02)
    assert not any(
        stamp_of(m) > 2e9 for m in panda.probe.received[panda.topic('feedforward')]
    ), 'the attacker was answered'
    assert answered >= 0.8 * sent, f'{answered} of {sent} answered'
    values = panda.input_diagnostics(time.monotonic())
    assert int(values['rejected.joint_states.stamp_future']) >= 10
    assert 'rejected.joint_states.stamp_backwards' not in values


def test_future_wrench_stamp_does_not_lock_out_the_real_wrench(panda, panda_model):
    future, real = WrenchStamped(), WrenchStamped()
    future.header.stamp.sec, future.wrench.force.x = int(FAR_FUTURE), 40.0
    real.wrench.force.z = -20.0
    assert panda.until_rejected(
        'contact_wrench.stamp_future', lambda: panda.publish('contact_wrench', future)
    )
    real.header.stamp.sec = int(time.time())
    panda.publish('contact_wrench', real)
    panda.probe.spin_for(0.1)
    ff = panda.feedforward(PANDA, Q)
    expect = dynamics.inverse_dynamics(
        panda_model, Q, np.zeros(7), np.zeros(7), contact=([0.0, 0.0, -20.0], [0.0, 0.0, 0.0])
    )
    np.testing.assert_allclose(ff.effort, expect, rtol=0, atol=1e-9)
    values = panda.input_diagnostics(time.monotonic())
    assert int(values['rejected.contact_wrench.stamp_future']) >= 1
    assert 'rejected.contact_wrench.stamp_backwards' not in values
    panda.probe.spin_for(0.6)  # the wrench expires (state_timeout 0.5 s)


# ------------------------------------------------------------------ 4: absurd values
def test_absurd_values_are_not_published_and_are_logged(panda):
    """
    Check that absurd values are not published and are logged.

    A contact wrench of 1e308 (finite torques of ~1e308 before), then accelerations of
    1e308 (non-finite torques, silent before): nothing published, a warning each, no numpy
    warning on stderr (checked when the node stops).
    """
    huge = WrenchStamped()
    huge.wrench.force.x = 1e308
    panda.publish('contact_wrench', huge)
    panda.probe.spin_for(0.1)
    assert panda.feedforward(PANDA, Q, timeout=0.4) is None
    assert panda.proc.wait_for_output('output.implausible', 3), panda.proc.output()[-2000:]
    panda.probe.spin_for(0.6)  # the wrench expires
    assert panda.feedforward(PANDA, Q) is not None
    panda.publish('desired_accelerations', Float64MultiArray(data=[1e308] * 7))
    panda.probe.spin_for(0.1)
    assert panda.feedforward(PANDA, Q, timeout=0.4) is None
    assert panda.proc.wait_for_output('(output.non_finite)', 3), panda.proc.output()[-2000:]
    panda.probe.spin_for(0.6)
    values = panda.input_diagnostics(time.monotonic())
    assert int(values['rejected.output.implausible']) >= 1
    assert int(values['rejected.output.non_finite']) >= 1


# ------------------------------------------------------------------ 5: memory
def test_many_huge_name_lists_leave_rss_bounded(panda):
    """64 JointStates of 10^5 names each (different lists): +250 MB that stayed, before."""
    panda.proc.wait_for_backend()  # the compiled kernels' one-time load is not a leak
    panda.probe.spin_for(1.0)
    before = rss(panda.proc.proc.pid)

    def received():
        return int(panda.input_diagnostics(time.monotonic())['joint_states.received'])

    first, k = received(), 0
    end = time.monotonic() + 60.0
    # best effort: some are lost on the way (2.3 MB each; on a loaded machine 32 of 368
    # arrived in 60 s); send new lists until 48 arrived (old: +160 MB) or the minute ends,
    # and need 16 (old: about +60 MB, three times the bound below)
    while received() - first < 48 and time.monotonic() < end:
        for _ in range(8):
            names = [f'attack{k}_{i}' for i in range(100_000)] + [PANDA[0]]
            panda.publish(panda.js, joint_state(names, np.zeros(len(names))))  # unstamped
            panda.probe.spin_for(0.05)
            k += 1
    assert received() - first >= 16, f'{received() - first} of {k} huge messages arrived'
    assert panda.feedforward(PANDA, Q, timeout=10.0) is not None
    panda.probe.spin_for(2.0)  # the diagnostics timer gives freed memory back
    grown = rss(panda.proc.proc.pid) - before
    assert grown < 20 * MB, f'RSS grew by {grown / MB:.1f} MB'


def test_references_of_many_points_cost_their_bytes_only(panda, panda_model):
    """
    Check that only names and points[0] of a reference are read, over DDS.

    Ten references of 10^5 points (9.6 MB each) leave RSS within +20 MB (+23-33 MB
    deserialized by rclpy, +116 MB before the depth-1 queue); the first point is the one
    used; bytes that are no JointTrajectory are rejected as ``reference.malformed``.
    """
    panda.proc.wait_for_backend()  # the compiled kernels' one-time load is not a leak
    panda.probe.spin_for(1.0)
    before = rss(panda.proc.proc.pid)
    q_ref = Q + 0.2
    first = JointTrajectoryPoint(positions=q_ref.tolist())
    rest = JointTrajectoryPoint(positions=[0.0] * 7)
    reference = JointTrajectory(joint_names=list(PANDA), points=[first] + [rest] * 99_999)
    for _ in range(10):
        panda.publish('reference', reference)
        panda.probe.spin_for(0.3)
    expect = dynamics.inverse_dynamics(panda_model, q_ref, np.zeros(7), np.zeros(7))
    used = []
    end = time.monotonic() + 10.0
    while not used and time.monotonic() < end:  # answered from points[0] while it is fresh
        ff = panda.feedforward(PANDA, Q, timeout=0.5)
        if ff is not None and np.allclose(ff.effort, expect, rtol=0, atol=1e-9):
            used.append(ff)
        elif ff is not None:
            panda.publish('reference', reference)
    assert used, panda.proc.output()[-2000:]
    panda.probe.spin_for(2.0)  # the reference expires; the diagnostics timer trims
    grown = rss(panda.proc.proc.pid) - before
    assert grown < 20 * MB, f'RSS grew by {grown / MB:.1f} MB'
    garbage = b'\x00\x01\x00\x00' + bytes(range(256)) * 4
    sender = panda.probe.publisher(panda.topic('reference'), JointTrajectory)
    assert panda.until_rejected('reference.malformed', lambda: sender.publish(garbage))
    assert panda.feedforward(PANDA, Q, timeout=3.0) is not None


# ------------------------------------------------------------------ 6: logs and diagnostics
def test_huge_names_and_parameter_values_are_clipped_and_rate_limited(panda):
    """
    Check that huge names and parameter values are clipped and rate-limited.

    Eight 1 MB joint names (an 8 MB log line per second before) and 20 parameter sets of
    a 10^6-element string array (5 MB of log each before).
    """
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    log0 = panda.log_bytes()
    names = ['n' * 1_000_000 + str(k) for k in range(8)]
    # on ~/reference (reliable): an 8 MB best-effort JointState is often lost on the way
    reference = JointTrajectory(joint_names=names, points=[JointTrajectoryPoint()])
    for _ in range(3):
        assert panda.until_rejected(
            'reference.unknown_name', lambda: panda.publish('reference', reference)
        )
    values = panda.input_diagnostics(time.monotonic())
    assert max(len(v) for v in values.values()) < 1100
    # a string array: the reason quotes the value (5 MB)
    huge = Parameter('friction.viscous', value=['x'] * 1_000_000).to_parameter_msg()
    for _ in range(20):
        req = SetParameters.Request(parameters=[huge])
        (res,) = panda.probe.call(SetParameters, f'/{panda.name}/set_parameters', req, 20).results
        assert not res.successful and 'friction.viscous' in res.reason
        assert len(res.reason) < 1100
    written = panda.log_bytes() - log0
    assert written < 20_000, f'{written} bytes of log'


# ------------------------------------------------------------------ 1: another joint count
def chain_params(tmp_path, description=None):
    import yaml

    params = {
        'robot': {'source': 'urdf', 'root_link': 'base', 'tip_link': 'tip', 'gravity': GRAVITY},
        'state_timeout': 2.0,
    }
    if description is not None:
        params['robot_description'] = description
    path = tmp_path / 'chain.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}))
    return str(path)


def chain_model(n, viscous=None):
    model = RobotModel.from_urdf(planar_chain(n), 'base', 'tip', gravity=GRAVITY)
    return model if viscous is None else model.with_friction(viscous=viscous)


def joints(n):
    return [f'joint{i}' for i in range(1, n + 1)]


def check_outputs(node, n, model):
    q = 0.2 + 0.1 * np.arange(n)
    ff = node.feedforward(joints(n), q, timeout=10.0)
    assert ff is not None, node.proc.output()[-3000:]
    assert list(ff.name) == joints(n)
    expect = dynamics.inverse_dynamics(model, q, np.zeros(n), np.zeros(n))
    np.testing.assert_allclose(ff.effort, expect, rtol=0, atol=1e-9)
    t = time.monotonic()
    node.input_diagnostics(t + 0.5)  # diagnostics still come: the node is alive
    assert node.proc.alive()


def set_parameter(node, name, value):
    (res,) = node.probe.set_parameters(node.name, {name: value}, atomic=False)
    return res


@pytest.mark.timing
def test_joint_count_change_on_the_topic_and_sigterm_during_a_huge_urdf(tmp_path):
    pytest.importorskip('urdf_parser_py')
    bound = scaled_bound(1.0, bare_node_shutdown(), 'a bare rclpy node ends in')
    rsp = Probe(unique_name('rsp'))  # plays robot_state_publisher
    node = Node('idn_dof_topic', '--params-file', chain_params(tmp_path))
    node_topic = node.topic('robot_description')
    rsp.publish(node_topic, String(data=planar_chain(2)), LATCHED)
    stopped = None
    try:
        assert node.proc.wait_for_output('model built from robot_description', 30)
        check_outputs(node, 2, chain_model(2))
        # more joints: applied completely (crashed within a second before)
        built = node.proc.output().count('model built from robot_description')
        rsp.publish(node_topic, String(data=planar_chain(3)), LATCHED)
        assert rsp.wait_for(  # else the 2-joint model may answer the first 3-joint state
            lambda: node.proc.output().count('model built from robot_description') > built, 10
        ), node.proc.output()[-2000:]
        check_outputs(node, 3, chain_model(3))
        # friction lists of 3 no longer fit a 2-joint description: rejected, 3 joints stay
        assert set_parameter(node, 'friction.viscous', [0.1, 0.2, 0.3]).successful
        rsp.publish(node_topic, String(data=planar_chain(2)), LATCHED)
        assert node.proc.wait_for_output('robot_description rejected', 10)
        assert 'friction.viscous: expected 2 values' in node.proc.output()
        check_outputs(node, 3, chain_model(3, [0.1, 0.2, 0.3]))
        # a 15,000-link disconnected subtree is checked in linear time (16 s before)
        built = node.proc.output().count('model built from robot_description')
        big = with_disconnected_chain(planar_chain(3), 15_000)
        rsp.publish(node_topic, String(data=big), LATCHED)
        assert rsp.wait_for(
            lambda: node.proc.output().count('model built from robot_description') > built, 15
        ), node.proc.output()[-2000:]
        # SIGTERM while the node parses a URDF of 40,000 links (seconds): ends within 1 s
        huge = with_disconnected_chain(planar_chain(3), 40_000)
        rsp.publish(node_topic, String(data=huge), LATCHED)
        rsp.spin_for(0.5)
        stopped = node.proc.stop(signal.SIGTERM)
    finally:
        rsp.close()
        out = node.close()
    rc, elapsed = stopped
    assert rc == 0 and elapsed < bound, f'exit {rc} after {elapsed:.2f} s\n{out[-2000:]}'


@pytest.mark.timing
def test_control_path_answers_while_a_huge_urdf_is_parsed(tmp_path):
    """
    Check that joint states are answered while a new robot_description is parsed.

    A 40,000-link description takes seconds to parse; the control path keeps answering
    with the running model meanwhile (before: nothing for the whole parse) and the new
    model is swapped in whole. No gap between answers longer than 0.5 s, or 3x the longest
    gap of the same round trips measured just before (the harness on this machine).
    """
    pytest.importorskip('urdf_parser_py')
    rsp = Probe(unique_name('rsp'))
    node = Node('idn_parse', '--params-file', chain_params(tmp_path))
    topic = node.topic('robot_description')
    rsp.publish(topic, String(data=planar_chain(3)), LATCHED)
    try:
        assert node.proc.wait_for_output('model built from robot_description', 30)
        check_outputs(node, 3, chain_model(3))
        q = 0.2 + 0.1 * np.arange(3)
        bound = scaled_bound(0.5, _longest_gap(node, q, 2.0), 'the longest answer gap is')
        built = node.proc.output().count('model built from robot_description')
        rsp.publish(topic, String(data=with_disconnected_chain(planar_chain(3), 40_000)), LATCHED)
        answered = []
        start, end = time.monotonic(), time.monotonic() + 60.0
        while time.monotonic() < end:
            if node.proc.output().count('model built from robot_description') > built:
                break
            ff = node.feedforward(joints(3), q, timeout=0.5)
            if ff is not None:
                answered.append(time.monotonic())
        parse = time.monotonic() - start
        assert parse > 1.0, f'the parse took {parse:.2f} s: too short to tell'
        times = [start, *answered, time.monotonic()]
        gaps = np.diff(times)
        worst = int(gaps.argmax())
        assert gaps.max() < bound, (
            f'no answer for {gaps.max():.2f} s of a {parse:.1f} s parse, from '
            f'{times[worst] - start:.2f} s after the publish ({len(answered)} answers)'
        )
        check_outputs(node, 3, chain_model(3))
    finally:
        rsp.close()
        node.close()


def _longest_gap(node, q, seconds: float) -> float:
    """Return the longest gap [s] between answered round trips of ``q`` over ``seconds``."""
    answered = [time.monotonic()]
    end = answered[0] + seconds
    while time.monotonic() < end:
        if node.feedforward(joints(len(q)), q, timeout=0.5) is not None:
            answered.append(time.monotonic())
    answered.append(time.monotonic())
    return float(np.diff(answered).max())


def test_joint_count_change_through_the_parameter(tmp_path):
    pytest.importorskip('urdf_parser_py')
    node = Node('idn_dof_param', '--params-file', chain_params(tmp_path, planar_chain(2)))
    try:
        assert node.proc.wait_for_output('ready', 30), node.proc.output()
        check_outputs(node, 2, chain_model(2))
        res = set_parameter(node, 'robot_description', planar_chain(3))
        assert res.successful, res.reason
        check_outputs(node, 3, chain_model(3))
        assert set_parameter(node, 'friction.viscous', [0.1, 0.2, 0.3]).successful
        res = set_parameter(node, 'robot_description', planar_chain(2))
        assert not res.successful and 'friction.viscous: expected 2 values' in res.reason
        check_outputs(node, 3, chain_model(3, [0.1, 0.2, 0.3]))
    finally:
        node.close()


# ------------------------------------------------------------------ 8: after a flood
@pytest.mark.timing
def test_node_idle_soon_after_a_flood():
    """
    Check that the node is idle soon after a flood.

    Two processes flood joint_states for 10 s: the node answers at once, and 3 s later it
    is idle (with the EventsExecutor it drained one queued event per message received, an
    empty take for most, at 100 % of a core with its timers starved, for 10 s more; on this
    shared machine it got 35-60 % of a core then, the idle node gets 1 %). The floods go as
    fast as the harness gets here (asked 2 x 25 kHz); below 2 kHz in all the test skips.
    """
    node = Node('idn_aftermath')
    flood = os.path.join(os.path.dirname(__file__), 'test_flood.py')
    try:
        assert node.proc.wait_for_output('ready', 60), node.proc.output()
        assert node.feedforward(PANDA, Q, timeout=20) is not None
        argv = [PYTHON, flood, '--publish', node.name, '--rate', '25000', '--duration', '10']
        pubs = [NodeProcess(argv) for _ in range(2)]
        try:
            sent = 0
            for p in pubs:
                assert p.proc.wait(60) == 0, p.output()
                sent += json.loads(p.output().strip().splitlines()[-1])['sent']
        finally:
            for p in pubs:
                p.close()
        ended = time.monotonic()
        print(f'timing: the two floods reached {sent / 10.0:.0f} Hz together (asked 50000)')
        if sent < 10.0 * MIN_FLOOD_HZ:
            pytest.skip(
                f'the flood harness reached only {sent / 10.0:.0f} Hz on this machine (a flood '
                f'needs {MIN_FLOOD_HZ:.0f} Hz): it cannot produce the load'
            )
        assert node.feedforward(PANDA, Q, timeout=3.0) is not None, f'after {sent} messages'
        node.input_diagnostics(ended, timeout=3.0)
        node.probe.spin_for(max(0.0, ended + 3.0 - time.monotonic()))
        pid = node.proc.proc.pid
        c0, t0 = cpu_seconds(pid), time.monotonic()
        node.probe.spin_for(3.0)
        busy = (cpu_seconds(pid) - c0) / (time.monotonic() - t0)
        assert busy < 0.2, f'{100 * busy:.0f} % of a core 3-6 s after {sent} messages'
    finally:
        node.close()
