"""
Gravity at runtime and ``feedforward_gravity`` on a real node over DDS.

``robot.gravity`` set through the node's parameter service turns ``~/gravity_compensation``
into the rotated gravity's G; each ``feedforward_gravity`` mode on ``~/feedforward`` and
``~/effort_command`` against the library computed independently.
"""

from __future__ import annotations

from helpers import CONFIG_DIR
from helpers.node_session import NAMES
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from newton_euler_ros import dynamics
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import JointTrajectoryPoint

pytestmark = pytest.mark.ros

UPRIGHT = [0.0, -9.81, 0.0]  # the planar_rr file's gravity
TILTED = [-9.81, 0.0, 0.0]  # a wall mount: gravity along the base's -x
#: what the tests change, at the node's start values
START = {
    'robot.gravity': UPRIGHT,
    'robot.internal_gravity': [0.0, 0.0, -9.81],
    'feedforward_gravity': 'include',
}


@pytest.fixture()
def node(ros):
    """Yield the shared node; the gravity parameters restored afterwards."""
    try:
        yield ros
    finally:
        res = ros.probe.set_parameters(ros.name, START)
        assert res.successful, res.reason


def _set(node, params):
    res = node.probe.set_parameters(node.name, params)
    assert res.successful, res.reason


def _effort_command_matches(node, count, expect):
    """Wait for an ~/effort_command after the first ``count`` equal to ``expect``."""
    topic = node.topic('effort_command')

    def found():
        return any(
            np.allclose(m.data, expect, rtol=0, atol=1e-12)
            for m in node.probe.received[topic][count:]
        )

    return node.probe.wait_for(found, 2)


def test_tilted_gravity_set_at_runtime(node):
    q, qd = [0.7, -0.4], [0.0, 0.0]
    tilted = node.model.with_gravity(TILTED)
    stamp, ff = node.send_state(NAMES, q, qd)
    g = node.output_for('gravity_compensation', stamp)
    np.testing.assert_allclose(g.effort, dynamics.gravity_torques(node.model, q), atol=1e-12)
    (r,) = node.probe.set_parameters(node.name, {'robot.gravity': TILTED}, atomic=False)
    assert r.successful, r.reason  # ros2 param set
    expect = dynamics.gravity_torques(tilted, q)
    assert not np.allclose(expect, g.effort, atol=1e-3)  # the change is visible
    stamp, ff = node.send_state(NAMES, q, qd)
    g = node.output_for('gravity_compensation', stamp)
    np.testing.assert_allclose(g.effort, expect, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ff.effort, dynamics.inverse_dynamics(tilted, q, qd, [0, 0]),
                               rtol=0, atol=1e-12)


def test_gravity_too_large_is_refused(node):
    res = node.probe.set_parameters(node.name, {'robot.gravity': [0.0, -981.0, 0.0]})
    assert not res.successful and 'robot.gravity' in res.reason
    q = [0.2, 0.3]
    stamp, _ = node.send_state(NAMES, q, [0.0, 0.0])
    g = node.output_for('gravity_compensation', stamp)
    np.testing.assert_allclose(g.effort, dynamics.gravity_torques(node.model, q), atol=1e-12)


@pytest.mark.parametrize('mode', ['include', 'exclude', 'difference'])
def test_feedforward_gravity_modes(node, mode):
    q, qd, qdd = [0.7, -1.1], [0.9, -0.6], [1.5, -2.0]
    internal = [0.0, 0.0, -9.81]  # a controller assuming gravity along its base z
    _set(node, {'robot.gravity': TILTED, 'robot.internal_gravity': internal,
                'feedforward_gravity': mode})
    real = node.model.with_gravity(TILTED)
    tau = dynamics.inverse_dynamics(real, q, qd, qdd)
    removed = {
        'include': np.zeros(2),
        'exclude': dynamics.gravity_torques(real, q),
        'difference': dynamics.gravity_torques(real.with_gravity(internal), q),
    }[mode]
    expect = tau - removed
    cmd_topic = node.topic('effort_command')
    node.probe.spin_for(0.1)  # drain what earlier inputs produced
    count = len(node.probe.received[cmd_topic])
    stamp, ff = node.send_state(NAMES, q, qd, accel=qdd, expect=expect)
    assert ff is not None, node.proc.output()
    np.testing.assert_allclose(ff.effort, expect, rtol=0, atol=1e-12)
    assert _effort_command_matches(node, count, expect), node.probe.received[cmd_topic][-1:]
    g = node.output_for('gravity_compensation', stamp)  # always the full G
    np.testing.assert_allclose(g.effort, dynamics.gravity_torques(real, q), rtol=0, atol=1e-12)


def test_trajectory_out_follows_the_mode(node):
    internal = [0.0, 0.0, -9.81]
    _set(node, {'robot.gravity': TILTED, 'robot.internal_gravity': internal,
                'feedforward_gravity': 'difference'})
    real = node.model.with_gravity(TILTED)
    out_topic = node.topic('trajectory_out')
    if out_topic not in node.probe.received:
        node.probe.subscribe(out_topic, JointTrajectory)
    assert node.probe.wait_connected(node.topic('trajectory_in'), JointTrajectory)
    count = len(node.probe.received[out_topic])
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-2, 2, (10, 2)) for _ in range(3))
    msg = JointTrajectory(joint_names=NAMES)
    for i in range(10):
        msg.points.append(JointTrajectoryPoint(
            positions=list(q[i]), velocities=list(qd[i]), accelerations=list(qdd[i])
        ))
    end = 0
    while len(node.probe.received[out_topic]) <= count and end < 5:  # first message: discovery
        node.probe.publish(node.topic('trajectory_in'), msg)
        node.probe.wait_for(lambda: len(node.probe.received[out_topic]) > count, 1.0)
        end += 1
    out = node.probe.received[out_topic][count]
    for i, p in enumerate(out.points):
        expect = dynamics.inverse_dynamics(real, q[i], qd[i], qdd[i]) - dynamics.gravity_torques(
            real.with_gravity(internal), q[i]
        )
        np.testing.assert_allclose(p.effort, expect, rtol=0, atol=1e-10)


def test_gravity_and_mode_writable_on_the_active_lifecycle_node():
    name = unique_name('idn_lc_g')
    probe = Probe(unique_name('lc_g_probe'))
    proc = NodeProcess.module(
        'lifecycle_node', name, '--params-file', str(CONFIG_DIR / 'planar_rr.yaml'),
        '-r', f'joint_states:=/{name}/joint_states',
    )
    ff_topic, g_topic = f'/{name}/feedforward', f'/{name}/gravity_compensation'
    probe.subscribe(ff_topic, JointState)
    probe.subscribe(g_topic, JointState)
    stamps = iter(np.arange(100.0, 1000.0, 0.01))

    def change(tid):
        req = ChangeState.Request(transition=Transition(id=tid))
        return probe.call(ChangeState, f'/{name}/change_state', req, timeout=10).success

    def answer(q, expect_g):
        """Publish states until ~/gravity_compensation equals ``expect_g``; (ff, G)."""
        for _ in range(40):
            stamp = float(next(stamps))
            probe.publish(f'/{name}/joint_states', joint_state(NAMES, q, [0.0, 0.0], stamp))
            probe.spin_for(0.1)
            got = {
                t: [m for m in probe.received[t] if abs(stamp_of(m) - stamp) < 1e-9]
                for t in (ff_topic, g_topic)
            }
            if got[ff_topic] and got[g_topic]:
                if np.allclose(got[g_topic][0].effort, expect_g, rtol=0, atol=1e-12):
                    return got[ff_topic][0].effort, got[g_topic][0].effort
        raise AssertionError(proc.output()[-2000:])

    try:
        assert proc.wait_for_output('unconfigured', 30), proc.output()
        assert change(Transition.TRANSITION_CONFIGURE) is True
        assert change(Transition.TRANSITION_ACTIVATE) is True
        assert probe.wait_connected(f'/{name}/joint_states', JointState)
        res = probe.set_parameters(
            name, {'robot.gravity': TILTED, 'feedforward_gravity': 'exclude'}
        )
        assert res.successful, res.reason
        tilted = RobotModel.from_yaml(CONFIG_DIR / 'planar_rr.yaml').with_gravity(TILTED)
        q = [0.4, -0.9]
        g = dynamics.gravity_torques(tilted, q)
        ff, _ = answer(q, g)
        # q̇ = q̈ = 0: the feed-forward is the gravity-free torque, zero
        np.testing.assert_allclose(ff, dynamics.inverse_dynamics(tilted, q, [0, 0], [0, 0]) - g,
                                   rtol=0, atol=1e-12)
        res = probe.set_parameters(name, {'robot.joint1.mass': 3.0})  # the structure: no
        assert not res.successful and 'robot.joint1.mass' in res.reason
    finally:
        probe.close()
        proc.close()
