"""
The inverse-dynamics node over real DDS on a kinematic tree (``robot.tip_links``).

Two 7-joint arms on a prismatic torso lift (``test/urdf/tree_torso.urdf``): the feedforward
of every joint by name equals the library's, a contact wrench on the second tip enters it,
and the observer's wrench of that tip arrives on ``~/external_wrench/right_tool``.
"""

from __future__ import annotations

import time

from helpers import ROOT
from helpers.node_session import wrench_message
from helpers.ros import finish_after
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from newton_euler_ros import dynamics
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from geometry_msgs.msg import WrenchStamped  # noqa: E402, I100
from sensor_msgs.msg import JointState  # noqa: E402

pytestmark = pytest.mark.ros

URDF = ROOT / 'test' / 'urdf' / 'tree_torso.urdf'
TIPS = ['left_tool', 'right_tool']


def _params(tmp_path):
    import yaml

    params = {
        'robot': {
            'source': 'urdf', 'root_link': 'base_link', 'tip_links': TIPS,
            'description_file': str(URDF),
        },
        'state_timeout': 2.0,
        'external_torque': {'enabled': True, 'gain': 100.0, 'damping': 0.0},
    }
    path = tmp_path / 'tree_params.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}))
    return path


def _wait_stamped(probe, topic, stamp, timeout=5.0, send=None):
    """Return the message of ``topic`` stamped ``stamp`` (``send()`` again every 0.25 s)."""
    box = []

    def find():
        box[:] = [m for m in probe.received[topic] if abs(stamp_of(m) - stamp) < 1e-9]
        return bool(box)

    end = time.monotonic() + timeout
    while not box and time.monotonic() < end:
        if send is not None:
            send()
        probe.wait_for(find, 0.25)
    return box[0] if box else None


def test_tree_node_feedforward_contact_and_tip_wrench(tmp_path):
    pytest.importorskip('urdf_parser_py')
    model = RobotModel.from_urdf(URDF.read_text(), 'base_link', TIPS)
    name = unique_name('idn_tree')
    probe = Probe(unique_name('tree_probe'))
    topics = {k: f'/{name}/{k}' for k in (
        'feedforward', 'external_wrench', 'external_wrench/right_tool',
        'external_wrench/left_tool',
    )}
    probe.subscribe(topics['feedforward'], JointState)
    for key in ('external_wrench', 'external_wrench/right_tool', 'external_wrench/left_tool'):
        probe.subscribe(topics[key], WrenchStamped, 100)
    proc = NodeProcess.inverse_dynamics(name, _params(tmp_path), (), 'js')
    try:
        assert proc.wait_for_output('ready', 60), proc.output()
        assert probe.wait_connected(f'/{name}/js', JointState)
        rng = np.random.default_rng(5)
        q, qd = rng.uniform(-1, 1, model.dof), rng.uniform(-1, 1, model.dof)
        names = list(model.joint_names)[::-1]  # by name, in another order
        state = joint_state(names, q[::-1], qd[::-1], 10.0)
        ff = _wait_stamped(probe, topics['feedforward'], 10.0,
                           send=lambda: probe.publish(f'/{name}/js', state))
        assert ff is not None, proc.output()
        by_name = dict(zip(ff.name, ff.effort))
        zero = np.zeros(model.dof)
        expect = dynamics.inverse_dynamics(model, q, qd, zero)
        np.testing.assert_allclose([by_name[n] for n in model.joint_names], expect, atol=1e-12)
        # a contact wrench on the second tip
        force, torque = (2.0, -1.0, 3.0), (0.1, 0.0, -0.2)
        assert probe.wait_connected(f'/{name}/contact_wrench', WrenchStamped)
        with_contact = dynamics.inverse_dynamics(
            model, q, qd, zero, contact={'right_tool': (force, torque)}
        )
        _check_contact(probe, name, model, (q, qd, names), (force, torque), (expect, with_contact))
        _check_tip_wrench(probe, name, model, q, topics)
    finally:
        rc, out = finish_after(proc, probe)
    assert rc == 0 and 'Traceback' not in out, out


def _check_contact(probe, name, model, state, wrench, answers):
    """
    Send the right tip's contact wrench and joint states: each answer is one of ``answers``.

    The wrench and the joint states travel on two topics (no order between them): the
    answers before the wrench arrived are without it (``answers[0]``), those after with it
    (``answers[1]``, to 1e-12), never anything else; the last one is with it.
    """
    q, qd, names = state
    contact = wrench_message(*wrench, frame='right_tool')
    topic = f'/{name}/feedforward'

    def answered():  # the feedforwards of the joint states of this check (stamps 11.0 on)
        return [m for m in probe.received[topic] if stamp_of(m) >= 11.0 - 1e-9]

    def efforts(m):
        by_name = dict(zip(m.name, m.effort))
        return np.array([by_name[n] for n in model.joint_names])

    def with_contact(m):
        return np.allclose(efforts(m), answers[1], rtol=0.0, atol=1e-12)

    k = 0
    probe.publish(f'/{name}/contact_wrench', contact)
    while not any(with_contact(m) for m in answered()) and k < 200:
        if k % 20 == 19:  # a wrench lost on the way (best effort): again
            probe.publish(f'/{name}/contact_wrench', contact)
        probe.publish(f'/{name}/js', joint_state(names, q[::-1], qd[::-1], 11.0 + 0.01 * k))
        probe.spin_for(0.05)
        k += 1
    got = answered()
    assert got and with_contact(got[-1]), [list(efforts(m)) for m in got[-3:]]
    for m in got:
        assert with_contact(m) or np.allclose(efforts(m), answers[0], rtol=0.0, atol=1e-12)


def _check_tip_wrench(probe, name, model, q, topics):
    """Push at the right tip (static effort): its topic carries the wrench, the left's is 0."""
    pushed = np.array([3.0, -2.0, 5.0, 0.3, 0.1, -0.2])
    jac = dynamics.jacobian(model, q, frame='tool', tip='right_tool')
    effort = dynamics.gravity_torques(model, q) + jac.T @ pushed
    still = np.zeros(model.dof)
    wrench_topics = [topics[k] for k in (
        'external_wrench/right_tool', 'external_wrench/left_tool', 'external_wrench')]
    assert probe.wait_for(
        lambda: all(probe.node.count_publishers(t) > 0 for t in wrench_topics), 10.0
    )

    def settled():  # a message of each stamped after 0.4 s at gain 100 /s (r: 4e-18 of τ_ext)
        return all(any(stamp_of(m) >= 20.4 for m in probe.received[t]) for t in wrench_topics)

    k = 0
    while not settled() and k < 600:  # more stamps until each topic has one (a loaded machine)
        msg = joint_state(list(model.joint_names), q, still, 20.0 + 0.01 * k)
        msg.effort = [float(x) for x in effort]
        probe.publish(f'/{name}/js', msg)
        probe.spin_for(0.005)
        k += 1
    counts = {t: len(probe.received[t]) for t in wrench_topics}
    assert settled(), counts
    right, left, first = (probe.received[t][-1] for t in wrench_topics)
    assert right.header.frame_id == 'right_tool' and left.header.frame_id == 'left_tool'
    assert first.header.frame_id == 'left_tool'  # ~/external_wrench: the first tip's

    def values(m):
        w = m.wrench
        return [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z]

    np.testing.assert_allclose(values(right), pushed, atol=1e-6)
    np.testing.assert_allclose(values(left), np.zeros(6), atol=1e-6)
    np.testing.assert_allclose(values(first), values(left), atol=1e-6)
