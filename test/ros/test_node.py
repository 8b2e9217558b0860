"""
The inverse-dynamics node over real DDS.

Topics, name mapping, parameters, reconfiguration, reference mode, contact wrench,
diagnostics, stale input, robot.source: urdf.

One node process on planar_rr (params file + ``-p`` overrides) serves most tests. Before each
test the ``ros`` fixture waits until every latched input of earlier tests has expired
(state_timeout 0.4 s) and restores the runtime parameters, so the tests run in any order.
"""

from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from helpers import CONFIG_DIR
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from helpers.worked_example import closed_G
from helpers.worked_example import closed_M
from helpers.worked_example import closed_tau
from helpers.worked_example import M1
from newton_euler_ros import dynamics
from newton_euler_ros.model import RobotModel
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
from newton_euler_ros.parameters import nest
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import JointTrajectoryPoint

pytestmark = pytest.mark.ros

TIMEOUT = 0.4
M2 = 2.5  # -p robot.joint2.mass:=2.5 (the file says 1.5)
VISCOUS = [0.5, 0.25]  # -p friction.viscous:=[0.5,0.25] (the file says zeros)
NAMES = ['joint1', 'joint2']


def closed_form(q, qd, qdd, m2=M2):
    """
    Return the worked example (doc/equations.md §10) plus viscous friction.

    Planar RR, point masses: (tau, G, M) for the node started with ``-p robot.joint2.mass`` /
    ``friction.viscous``.
    """
    tau = closed_tau(q, qd, qdd, m2=m2) + np.array(VISCOUS) * np.asarray(qd)
    return tau, closed_G(q, m2=m2), closed_M(q, m2=m2)


def library_model():
    flat = flatten(load_params_file(CONFIG_DIR / 'planar_rr.yaml'))
    flat['robot.joint2.mass'] = M2
    flat['friction.viscous'] = VISCOUS
    return RobotModel.from_parameters(nest(flat))


def _level(level) -> int:
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)


class Session:

    def __init__(self, probe, proc, name):
        self.probe, self.proc, self.name = probe, proc, name
        self.stamp = 1000.0
        self.model = library_model()

    def topic(self, t):
        return f'/{self.name}/{t}'

    def next_stamp(self):
        self.stamp += 0.01
        return self.stamp

    def output_for(self, topic, stamp, timeout=3.0):
        got = []

        def find():
            got[:] = [
                m
                for m in self.probe.received[self.topic(topic)]
                if abs(stamp_of(m) - stamp) < 1e-9
            ]
            return bool(got)

        self.probe.wait_for(find, timeout)
        return got[0] if got else None

    def send_state(self, names, q, qd=None, *, accel=None, expect=None, timeout=3.0):
        """
        Publish (accelerations, then) a JointState; return the feedforward for it or None.

        With ``expect`` (torques an input published just before must produce: the node takes
        each topic when it arrives, in no order across topics), publish fresh states until
        the feed-forward equals ``expect`` or 5 s pass, and return the last one.
        """
        if accel is not None:
            self.probe.publish(
                self.topic('desired_accelerations'),
                Float64MultiArray(data=list(map(float, accel))),
            )
            self.probe.spin_for(0.05)
        end = time.monotonic() + 5.0
        while True:
            stamp = self.next_stamp()
            self.probe.publish(self.topic('joint_states'), joint_state(names, q, qd, stamp))
            ff = self.output_for('feedforward', stamp, timeout)
            if expect is None or time.monotonic() > end:
                return stamp, ff
            if ff is not None and np.allclose(ff.effort, expect, rtol=0, atol=1e-9):
                return stamp, ff

    def latest_diagnostics(self, after: float, timeout=3.0):
        """
        Return a DiagnosticArray from our node received after monotonic time ``after``.

        As {short status name: (level, message, {key: value})}.
        """
        box = []

        def find():
            for t, m in reversed(self.probe.received['/diagnostics_t']):
                if t > after and any(s.name.startswith(self.name + ':') for s in m.status):
                    box[:] = [m]
                    return True
            return False

        assert self.probe.wait_for(find, timeout), 'no diagnostics'
        return {
            s.name.split(': ', 1)[1]: (
                _level(s.level),
                s.message,
                {kv.key: kv.value for kv in s.values},
            )
            for s in box[0].status
            if s.name.startswith(self.name + ':')
        }


def _start_session():
    name = unique_name('idn')
    proc = NodeProcess.module(
        'inverse_dynamics_node',
        name,
        '--params-file',
        str(CONFIG_DIR / 'planar_rr.yaml'),
        '-p',
        f'robot.joint2.mass:={M2}',
        '-p',
        'friction.viscous:=[0.5, 0.25]',
        '-p',
        f'state_timeout:={TIMEOUT}',
        '-p',
        'diagnostics_period:=0.2',
        '-r',
        f'joint_states:=/{name}/joint_states',
    )
    probe = Probe(unique_name('probe'))
    s = Session(probe, proc, name)
    for t, typ in (
        ('feedforward', JointState),
        ('effort_command', Float64MultiArray),
        ('gravity_compensation', JointState),
        ('mass_matrix', Float64MultiArray),
    ):
        probe.subscribe(s.topic(t), typ)
    probe.node.create_subscription(
        DiagnosticArray,
        '/diagnostics',
        lambda m: probe.received['/diagnostics_t'].append((time.monotonic(), m)),
        50,
    )
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        assert probe.wait_connected(
            s.topic('joint_states'), JointState
        ), 'node never subscribed joint_states'
        assert probe.wait_connected(s.topic('desired_accelerations'), Float64MultiArray)
        assert probe.wait_for(
            lambda: probe.node.count_subscribers(s.topic('feedforward')) >= 0
            and probe.node.count_publishers(s.topic('feedforward')) > 0,
            10,
        )
    except BaseException:
        probe.close()
        proc.finish()
        raise
    return s


def _end_session(s):
    s.probe.close()
    rc, out = s.proc.finish()
    assert rc == 0, out
    assert 'Traceback' not in out, out


#: the runtime parameters the tests may change, at their start values
BASELINE = {'payload.mass': 0.0, 'payload.com': [0.0, 0.0, 0.0], 'friction.viscous': VISCOUS,
            'contact.force': [0.0, 0.0, 0.0], 'contact.torque': [0.0, 0.0, 0.0]}


@pytest.fixture(scope='module')
def ros_node():
    s = _start_session()
    try:
        yield s
    finally:
        _end_session(s)


@pytest.fixture()
def ros(ros_node):
    """
    Return the shared node in its start state.

    Earlier latched inputs expired, parameters reset.
    """
    ros_node.probe.spin_for(TIMEOUT + 0.1)
    res = ros_node.probe.set_parameters(ros_node.name, BASELINE)
    assert res.successful, res.reason
    return ros_node


@pytest.fixture()
def fresh_ros():
    """Yield a node of its own, that has seen no joint state yet."""
    s = _start_session()
    try:
        yield s
    finally:
        _end_session(s)


def test_state_complete_only_after_every_joint(fresh_ros):
    ros = fresh_ros
    """A JointState with joint1 only gives nothing; joint2 (another message) completes it."""

    def joint1_seen():
        ros.probe.publish(
            ros.topic('joint_states'), joint_state(['joint1'], [0.3], [0.0], ros.next_stamp())
        )
        inp = ros.latest_diagnostics(time.monotonic())['input']
        return (
            inp[2]['joint_states.missing'] == 'joint2' and int(inp[2]['joint_states.received']) > 0
        )

    assert ros.probe.wait_for(joint1_seen, 10)
    assert not ros.probe.received[ros.topic('feedforward')]
    assert not ros.probe.received[ros.topic('gravity_compensation')]
    stamp, ff = ros.send_state(['joint1'], [0.3], [0.0], timeout=0.05)
    assert ff is None
    stamp, ff = ros.send_state(['joint2'], [-0.4], [0.0])
    assert ff is not None, ros.proc.output()
    tau, grav, _ = closed_form([0.3, -0.4], [0.0, 0.0], [0.0, 0.0])
    np.testing.assert_allclose(ff.effort, tau, rtol=0, atol=1e-9)


def test_torques_equal_library_and_closed_form(ros):
    q, qd, qdd = [0.7, -1.1], [0.9, -0.6], [1.5, -2.0]
    mm_topic, cmd_topic = ros.topic('mass_matrix'), ros.topic('effort_command')
    ros.probe.spin_for(0.2)  # drain what earlier inputs produced
    n_mm, n_cmd = len(ros.probe.received[mm_topic]), len(ros.probe.received[cmd_topic])
    lib = dynamics.inverse_dynamics(ros.model, q, qd, qdd)
    stamp, ff = ros.send_state(NAMES, q, qd, accel=qdd, expect=lib)
    assert ff is not None, ros.proc.output()
    assert list(ff.name) == NAMES
    np.testing.assert_allclose(ff.effort, lib, rtol=0, atol=1e-12)
    tau, grav, mass = closed_form(q, qd, qdd)
    np.testing.assert_allclose(ff.effort, tau, rtol=0, atol=1e-9)
    # same stamp on every output, each equal to the library (and the closed forms)
    g = ros.output_for('gravity_compensation', stamp)
    assert g is not None and list(g.name) == NAMES
    np.testing.assert_allclose(
        g.effort, dynamics.gravity_torques(ros.model, q), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(g.effort, grav, rtol=0, atol=1e-9)
    assert ros.probe.wait_for(
        lambda: len(ros.probe.received[mm_topic]) > n_mm
        and len(ros.probe.received[cmd_topic]) > n_cmd,
        2,
    )
    cmd = ros.probe.received[cmd_topic][n_cmd]  # the first ones after this input
    np.testing.assert_array_equal(cmd.data, ff.effort)
    mm = ros.probe.received[mm_topic][n_mm]
    dims = [(d.label, d.size, d.stride) for d in mm.layout.dim]
    assert dims == [('rows', 2, 4), ('cols', 2, 2)]
    np.testing.assert_allclose(np.reshape(mm.data, (2, 2)), mass, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        np.reshape(mm.data, (2, 2)), dynamics.mass_matrix(ros.model, q), rtol=0, atol=1e-12
    )
    ros.probe.spin_for(TIMEOUT + 0.1)  # let the desired accelerations expire for the next tests


def test_name_mapping_shuffled_extra_and_partial(ros):
    q, qd = np.array([-0.2, 1.3]), np.array([0.4, 0.7])
    # reversed order plus a joint the model does not have (and NaN effort, unused)
    msg_names = ['gripper', 'joint2', 'joint1']
    stamp = ros.next_stamp()
    m = joint_state(msg_names, [5.0, q[1], q[0]], [9.0, qd[1], qd[0]], stamp)
    m.effort = [float('nan')] * 3
    ros.probe.publish(ros.topic('joint_states'), m)
    ff = ros.output_for('feedforward', stamp)
    assert ff is not None
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, q, qd, [0, 0]), rtol=0, atol=1e-12
    )
    # partial: only joint2 changes, joint1 keeps its last value
    stamp, ff = ros.send_state(['joint2'], [0.5], [-0.3])
    assert ff is not None
    np.testing.assert_allclose(
        ff.effort,
        dynamics.inverse_dynamics(ros.model, [q[0], 0.5], [qd[0], -0.3], [0, 0]),
        rtol=0,
        atol=1e-12,
    )
    # position-only message: velocity 0 (documented)
    stamp, ff = ros.send_state(NAMES, q, None)
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, q, [0, 0], [0, 0]), rtol=0, atol=1e-12
    )


def test_reconfiguration_accepted_through_service(ros):
    q, qd, qdd = [0.4, 0.8], [0.2, -0.1], [0.0, 0.0]
    res = ros.probe.set_parameters(
        ros.name, {'payload.mass': 1.25, 'payload.com': [0.05, 0.0, 0.0]}
    )
    assert res.successful, res.reason
    stamp, ff = ros.send_state(NAMES, q, qd)
    expect = ros.model.with_payload(1.25, [0.05, 0.0, 0.0])
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(expect, q, qd, qdd), rtol=0, atol=1e-12
    )
    g = ros.output_for('gravity_compensation', stamp)
    np.testing.assert_allclose(g.effort, dynamics.gravity_torques(expect, q), rtol=0, atol=1e-12)
    assert not np.allclose(g.effort, dynamics.gravity_torques(ros.model, q))
    # ros2 param set (non-atomic service) of one value, then back to no payload
    (r,) = ros.probe.set_parameters(ros.name, {'payload.mass': 0.0}, atomic=False)
    assert r.successful, r.reason
    stamp, ff = ros.send_state(NAMES, q, qd)
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, q, qd, qdd), rtol=0, atol=1e-12
    )


def test_armature_set_at_runtime(ros):
    # the file has no armature (zeros); a parameter set adds a_i q̈_i to τ and diag(a) to M
    q, qd, qdd = [0.3, -0.4], [0.2, 0.5], [2.0, -1.5]
    res = ros.probe.set_parameters(ros.name, {'armature': [0.3, 0.1]})
    try:
        assert res.successful, res.reason
        expect = ros.model.with_armature([0.3, 0.1])
        _, ff = ros.send_state(
            NAMES, q, qd, accel=qdd, expect=dynamics.inverse_dynamics(expect, q, qd, qdd)
        )
        np.testing.assert_allclose(
            ff.effort, dynamics.inverse_dynamics(expect, q, qd, qdd), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            np.asarray(ff.effort) - dynamics.inverse_dynamics(ros.model, q, qd, qdd),
            [0.6, -0.15],
            rtol=0,
            atol=1e-12,
        )
    finally:
        restore = ros.probe.set_parameters(ros.name, {'armature': [0.0, 0.0]})
        ros.probe.spin_for(TIMEOUT + 0.1)  # let the desired accelerations expire
    assert restore.successful, restore.reason


@pytest.mark.parametrize(
    'params, key',
    [
        ({'robot.joint1.mass': 3.0}, 'robot.joint1.mass'),
        ({'armature': [0.1, -0.2]}, 'armature'),
        ({'payload.mass': -1.0}, 'payload.mass'),
        ({'friction.viscous': [0.1, 0.2, 0.3]}, 'friction.viscous'),
        ({'friction.coulomb': [0.1, float('nan')]}, 'friction.coulomb'),
        (
            {'payload.mass': 2.0, 'payload.inertia': [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]},
            'payload.inertia',
        ),
        ({'friction.viscous': [1.0, 1.0], 'state_timeout': -1.0}, 'state_timeout'),
        ({'joint_states_qos': 'sensor_data'}, 'joint_states_qos'),
        ({'no_such_setting': 1.0}, 'no_such_setting'),
    ],
)
def test_reconfiguration_rejected_keeps_outputs_bit_identical(ros, params, key):
    q, qd = [1.1, -0.3], [0.5, 0.5]
    _, before = ros.send_state(NAMES, q, qd)
    res = ros.probe.set_parameters(ros.name, params)
    assert not res.successful
    assert key in res.reason, res.reason
    _, after = ros.send_state(NAMES, q, qd)
    assert list(after.effort) == list(before.effort)  # bit-identical
    np.testing.assert_allclose(
        after.effort, dynamics.inverse_dynamics(ros.model, q, qd, [0, 0]), rtol=0, atol=1e-12
    )


def test_reference_mode_uses_desired_state(ros):
    qm, qdm = [0.1, 0.2], [0.0, 0.0]  # measured
    qr, qdr, qddr = [0.9, -0.5], [0.3, 0.6], [1.0, -1.0]  # desired (reference)
    traj = JointTrajectory()
    traj.joint_names = ['joint2', 'joint1']  # by name, not by position
    traj.points = [
        JointTrajectoryPoint(
            positions=[qr[1], qr[0]], velocities=[qdr[1], qdr[0]], accelerations=[qddr[1], qddr[0]]
        )
    ]
    assert ros.probe.wait_connected(ros.topic('reference'), JointTrajectory)
    ros.probe.publish(ros.topic('reference'), traj)
    desired = dynamics.inverse_dynamics(ros.model, qr, qdr, qddr)
    stamp, ff = ros.send_state(NAMES, qm, qdm, expect=desired)
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, qr, qdr, qddr), rtol=0, atol=1e-12
    )
    tau, _, _ = closed_form(qr, qdr, qddr)
    np.testing.assert_allclose(ff.effort, tau, rtol=0, atol=1e-9)
    g = ros.output_for('gravity_compensation', stamp)
    np.testing.assert_allclose(
        g.effort, dynamics.gravity_torques(ros.model, qm), rtol=0, atol=1e-12
    )
    # after state_timeout the reference is dropped: measured state again
    ros.probe.spin_for(TIMEOUT + 0.1)
    stamp, ff = ros.send_state(NAMES, qm, qdm)
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, qm, qdm, [0, 0]), rtol=0, atol=1e-12
    )


def _wrench(force, torque=(0.0, 0.0, 0.0), frame=''):
    w = WrenchStamped()
    w.header.frame_id = frame
    w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = force
    w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = torque
    return w


def test_contact_wrench_topic(ros):
    q, qd = [0.3, 0.9], [0.0, 0.0]
    force, torque = (4.0, -2.0, 0.0), (0.0, 0.0, 0.5)
    assert ros.probe.wait_connected(ros.topic('contact_wrench'), WrenchStamped)
    ros.probe.publish(ros.topic('contact_wrench'), _wrench(force, torque, 'tool'))
    expect = dynamics.inverse_dynamics(ros.model, q, qd, [0, 0], contact=(force, torque))
    _, ff = ros.send_state(NAMES, q, qd, expect=expect)
    np.testing.assert_allclose(ff.effort, expect, rtol=0, atol=1e-12)
    # the wrench the end effector exerts (Craig's f_{n+1}, n_{n+1}): tau adds J^T F
    jt = dynamics.jacobian(ros.model, q, frame='tool').T @ np.r_[force, torque]
    np.testing.assert_allclose(
        np.array(ff.effort) - dynamics.inverse_dynamics(ros.model, q, qd, [0, 0]),
        jt,
        rtol=0,
        atol=1e-9,
    )
    # a wrench in another frame is rejected (counted), the fresh one keeps applying
    ros.probe.publish(ros.topic('contact_wrench'), _wrench((100.0, 0.0, 0.0), frame='base_link'))
    ros.probe.spin_for(0.3)  # no expectation to wait for: the rejected wrench changes nothing
    _, ff2 = ros.send_state(NAMES, q, qd)
    np.testing.assert_allclose(ff2.effort, expect, rtol=0, atol=1e-12)
    ros.probe.spin_for(TIMEOUT + 0.1)
    _, ff3 = ros.send_state(NAMES, q, qd)
    np.testing.assert_allclose(
        ff3.effort, dynamics.inverse_dynamics(ros.model, q, qd, [0, 0]), rtol=0, atol=1e-12
    )


def test_rejected_inputs_counted_in_diagnostics(ros):
    t0 = time.monotonic()
    before = ros.latest_diagnostics(t0)['input'][2]
    count = lambda d, k: int(d.get(f'rejected.{k}', '0'))  # noqa: E731
    p = ros.probe
    ros.send_state(
        NAMES, [0.0, 0.0], [0.0, 0.0]
    )  # fresh joints: a stamp going backwards is noticed
    p.publish(
        ros.topic('joint_states'),
        joint_state(NAMES, [float('nan'), 0.0], [0.0, 0.0], ros.next_stamp()),
    )
    p.publish(ros.topic('joint_states'), joint_state(NAMES, [0.0], [0.0, 0.0], ros.next_stamp()))
    p.publish(
        ros.topic('joint_states'),
        joint_state(['joint1', 'joint1'], [0.0, 0.1], [], ros.next_stamp()),
    )
    p.publish(
        ros.topic('joint_states'), joint_state(NAMES, [0.0, 0.0], [0.0, 0.0], ros.stamp - 5.0)
    )  # backwards
    p.publish(ros.topic('desired_accelerations'), Float64MultiArray(data=[1.0, 2.0, 3.0]))
    p.publish(ros.topic('reference'), JointTrajectory(joint_names=NAMES))
    assert p.wait_connected(ros.topic('contact_wrench'), WrenchStamped)
    p.publish(ros.topic('contact_wrench'), _wrench((1.0, 0.0, 0.0), frame='base_link'))
    # nothing derived from a rejected message is published
    nan_stamp = ros.stamp + 0.005
    p.publish(
        ros.topic('joint_states'), joint_state(NAMES, [0.0, float('inf')], [0.0, 0.0], nan_stamp)
    )
    p.spin_for(0.3)
    assert ros.output_for('feedforward', nan_stamp, timeout=0.1) is None
    t1 = time.monotonic()
    d = ros.latest_diagnostics(t1)
    inp = d['input'][2]
    assert count(inp, 'joint_states.non_finite') - count(before, 'joint_states.non_finite') == 2
    assert (
        count(inp, 'joint_states.length_mismatch') - count(before, 'joint_states.length_mismatch')
        == 1
    )
    assert (
        count(inp, 'joint_states.duplicate_name') - count(before, 'joint_states.duplicate_name')
        == 1
    )
    assert (
        count(inp, 'joint_states.stamp_backwards') - count(before, 'joint_states.stamp_backwards')
        == 1
    )
    assert (
        count(inp, 'desired_accelerations.wrong_length')
        - count(before, 'desired_accelerations.wrong_length')
        == 1
    )
    assert count(inp, 'reference.no_points') - count(before, 'reference.no_points') == 1
    assert (
        count(inp, 'contact_wrench.wrong_frame') - count(before, 'contact_wrench.wrong_frame')
        == 1
    )
    assert '3 values' in inp['last_rejection.desired_accelerations.wrong_length']
    assert 'rejected' in ros.proc.output()  # rate-limited warning in the log


def test_diagnostics_content(ros):
    q = [0.6, 1.2]
    ros.send_state(NAMES, q, [0.0, 0.0])
    d = ros.latest_diagnostics(time.monotonic())
    assert set(d) >= {'input', 'mass_matrix', 'model', 'effort_limits'}
    level, msg, mm = d['mass_matrix']
    m = dynamics.mass_matrix(ros.model, q)
    ev = np.linalg.eigvalsh(m)
    assert level == 0 and mm['positive_definite'] == 'True'
    assert float(mm['condition_number']) == pytest.approx(ev[-1] / ev[0], rel=1e-5)
    assert float(mm['min_eigenvalue']) == pytest.approx(ev[0], rel=1e-5)
    assert float(mm['max_eigenvalue']) == pytest.approx(ev[-1], rel=1e-5)
    _, _, model = d['model']
    assert model['dof'] == '2' and model['name'] == 'planar_rr'
    assert float(model['total_mass_kg']) == pytest.approx(M1 + M2)
    assert model['jit'] == dynamics.jit_status()
    level, _, inp = d['input']
    assert level == 0 and float(inp['joint_states.rate_hz']) >= 0.0
    assert d['effort_limits'][1] == 'no effort limits known'


def test_stale_input_stops_torques_and_recovers(ros):
    q = [0.2, 0.2]
    ros.send_state(NAMES, q, [0.0, 0.0])
    ros.probe.spin_for(TIMEOUT + 0.3)
    d = ros.latest_diagnostics(time.monotonic())
    level, msg, _ = d['input']
    assert level == 2 and 'stale' in msg
    # joint1 alone does not revive it (joint2 is stale too)
    stamp, ff = ros.send_state(['joint1'], [0.1], [0.0], timeout=0.5)
    assert ff is None and ros.output_for('gravity_compensation', stamp, 0.1) is None
    stamp, ff = ros.send_state(NAMES, q, [0.0, 0.0])
    assert ff is not None
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, q, [0, 0], [0, 0]), rtol=0, atol=1e-12
    )
    assert ros.latest_diagnostics(time.monotonic())['input'][0] == 0


def test_every_published_value_finite(ros):
    ros.send_state(NAMES, [0.3, -0.2], [0.1, 0.4], accel=[1.0, -1.0])
    ros.send_state(NAMES, [float('nan'), 0.0], [0.0, 0.0], timeout=0.2)  # rejected
    ros.send_state(NAMES, [1e3, -1e3], [50.0, -50.0])
    ros.probe.spin_for(0.2)
    for t in ('feedforward', 'gravity_compensation'):
        msgs = ros.probe.received[ros.topic(t)]
        assert msgs
        assert all(np.isfinite(m.effort).all() for m in msgs)
    for t in ('effort_command', 'mass_matrix'):
        assert all(np.isfinite(m.data).all() for m in ros.probe.received[ros.topic(t)])


# ------------------------------------------------------------------------ robot.source: urdf
def rr_urdf(m2=1.5):
    """Return the planar RR arm of doc/equations.md §10 as a URDF (point masses at the tips)."""
    zero = 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'
    return f"""<?xml version="1.0"?>
<robot name="rr_urdf">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link1"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="50" lower="-3" upper="3" velocity="2"/>
  </joint>
  <link name="link1"><inertial><origin xyz="1 0 0"/><mass value="2.0"/><inertia {zero}/></inertial></link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="20" lower="-3" upper="3" velocity="2"/>
  </joint>
  <link name="link2"><inertial><origin xyz="0.8 0 0"/><mass value="{m2}"/><inertia {zero}/></inertial></link>
</robot>
"""  # noqa: E501 (URDF elements kept on one line)


def _urdf_params(tmp_path, description=None):
    import yaml

    params = {
        'robot': {
            'source': 'urdf',
            'root_link': 'base',
            'tip_link': 'link2',
            'gravity': [0.0, -9.81, 0.0],
        },
        'state_timeout': 2.0,
    }
    if description is not None:
        params['robot_description'] = description
    path = tmp_path / 'urdf_params.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}))
    return path


def _urdf_session(name, params_file, extra=()):
    proc = NodeProcess.module(
        'inverse_dynamics_node',
        name,
        '--params-file',
        str(params_file),
        '-r',
        f'joint_states:=/{name}/js',
        *extra,
    )
    probe = Probe(unique_name('urdf_probe'))
    probe.subscribe(f'/{name}/feedforward', JointState)
    return proc, probe


def _ff(probe, name, q, qd, stamp, timeout=5.0):
    """
    Publish the state until the feedforward with its stamp arrives.

    Again every 0.25 s: the first message after discovery may be lost.
    """
    box = []

    def find():
        box[:] = [
            m for m in probe.received[f'/{name}/feedforward'] if abs(stamp_of(m) - stamp) < 1e-9
        ]
        return bool(box)

    end = time.monotonic() + timeout
    while not box and time.monotonic() < end:
        probe.publish(f'/{name}/js', joint_state(NAMES, q, qd, stamp))
        probe.wait_for(find, min(0.25, max(0.0, end - time.monotonic())))
    return box[0] if box else None


def test_urdf_source_from_parameter(tmp_path):
    pytest.importorskip('urdf_parser_py')
    name = unique_name('idn_urdf_param')
    proc, probe = _urdf_session(name, _urdf_params(tmp_path, rr_urdf()))
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        assert probe.wait_connected(f'/{name}/js', JointState)
        q, qd = [0.5, -0.7], [0.3, 0.2]
        ff = _ff(probe, name, q, qd, 10.0)
        assert ff is not None, proc.output()
        model = RobotModel.from_urdf(rr_urdf(), 'base', 'link2', gravity=[0.0, -9.81, 0.0])
        np.testing.assert_allclose(
            ff.effort, dynamics.inverse_dynamics(model, q, qd, [0, 0]), rtol=0, atol=1e-12
        )
        tau, _, _ = closed_form(q, qd, [0.0, 0.0], m2=1.5)
        np.testing.assert_allclose(ff.effort, tau - np.array(VISCOUS) * qd, rtol=0, atol=1e-9)
    finally:
        probe.close()
        rc, out = proc.finish()
    assert rc == 0 and 'Traceback' not in out, out


def test_urdf_source_from_latched_topic_and_bad_description(tmp_path):
    pytest.importorskip('urdf_parser_py')
    name = unique_name('idn_urdf_topic')
    latched = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    probe0 = Probe(
        unique_name('rsp')
    )  # plays robot_state_publisher: publishes before the node starts
    topic = f'/{name}/robot_description'
    probe0.publish(topic, String(data=rr_urdf(1.5)), latched)
    probe0.spin_for(0.1)
    proc, probe = _urdf_session(
        name, _urdf_params(tmp_path), ('-r', f'robot_description:={topic}')
    )
    try:
        assert proc.wait_for_output('model built from robot_description', 30), proc.output()
        assert probe.wait_connected(f'/{name}/js', JointState)
        q, qd = [0.2, 0.4], [0.0, 0.0]
        ff = _ff(probe, name, q, qd, 10.0)
        assert ff is not None, proc.output()
        m15 = RobotModel.from_urdf(rr_urdf(1.5), 'base', 'link2', gravity=[0.0, -9.81, 0.0])
        np.testing.assert_allclose(
            ff.effort, dynamics.inverse_dynamics(m15, q, qd, [0, 0]), rtol=0, atol=1e-12
        )
        # a broken description: rejected, the old model keeps running
        probe0.publish(
            topic, String(data="<robot name='broken'><link name='base'/></robot>"), latched
        )
        assert proc.wait_for_output('robot_description rejected', 10), proc.output()
        ff = _ff(probe, name, q, qd, 11.0)
        np.testing.assert_allclose(
            ff.effort, dynamics.inverse_dynamics(m15, q, qd, [0, 0]), rtol=0, atol=1e-12
        )
        # a new good description swaps the model
        probe0.publish(topic, String(data=rr_urdf(3.0)), latched)
        m30 = RobotModel.from_urdf(rr_urdf(3.0), 'base', 'link2', gravity=[0.0, -9.81, 0.0])
        expect = dynamics.inverse_dynamics(m30, q, qd, [0, 0])

        stamps = iter(np.arange(12.0, 100.0, 0.5))

        def swapped():
            f = _ff(probe, name, q, qd, float(next(stamps)), timeout=1.0)
            return f is not None and np.allclose(f.effort, expect, rtol=0, atol=1e-12)

        assert probe.wait_for(swapped, 10), proc.output()
    finally:
        probe.close()
        probe0.close()
        rc, out = proc.finish()
    assert rc == 0 and 'Traceback' not in out, out


def test_demo_runs_and_summarizes():
    """
    ``make demo`` in short: node on the default robot + trajectory source.

    Table, summary, exit 0.
    """
    import subprocess
    import sys

    res = subprocess.run(
        [
            sys.executable,
            '-m',
            'newton_euler_ros.node.ros.demo',
            '--duration',
            '1.5',
            '--rate',
            '100',
            '--print-hz',
            '2',
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    out = res.stdout
    assert 'panda_joint7' in out and 'cond(M)' in out and 'tau_ff' in out
    assert 'end-to-end latency' in out and 'feedforward received' in out
    assert 'inverse_dynamics_node (exit 0)' in out and 'trajectory_demo (exit 0)' in out


# ------------------------------------------------------------------------------------ fuzz
def test_fuzz_random_valid_and_malformed_inputs_and_parameter_sets():
    """
    Send ~2000 JointStates (valid and malformed mixed) and more; the node holds.

    Also malformed accelerations / references / wrenches, random parameter sets through the
    service: the node stays alive, everything it publishes is finite, every output for a valid
    input equals the library's value for the model in force, nothing is published for a
    malformed input, and every message the node received is either counted as rejected or
    produced exactly one output.
    """
    rng = np.random.default_rng(20261213)
    name = unique_name('idn_fuzz')
    proc = NodeProcess.module(
        'inverse_dynamics_node',
        name,
        '--params-file',
        str(CONFIG_DIR / 'planar_rr.yaml'),
        '-p',
        'state_timeout:=30.0',
        '-p',
        'diagnostics_period:=0.2',
        '-p',
        'joint_states_qos:=reliable',
        '-r',
        f'joint_states:=/{name}/joint_states',
    )
    probe = Probe(unique_name('fuzz_probe'))
    topic = lambda t: f'/{name}/{t}'  # noqa: E731
    for t in ('feedforward', 'gravity_compensation'):
        probe.subscribe(topic(t), JointState, 5000)
    for t in ('effort_command', 'mass_matrix'):
        probe.subscribe(topic(t), Float64MultiArray, 5000)
    diags = []
    probe.node.create_subscription(
        DiagnosticArray, '/diagnostics', lambda m: diags.append((time.monotonic(), m)), 50
    )
    flat = flatten(load_params_file(CONFIG_DIR / 'planar_rr.yaml'))
    model = RobotModel.from_parameters(nest(flat))
    expected = {}  # stamp -> (tau, G) for valid messages
    unanchored = {}  # the same for the stamp_backwards ones
    sent = {'joint_states': 0, 'desired_accelerations': 0, 'reference': 0, 'contact_wrench': 0}
    sent_bad: dict[str, int] = {}
    stamp = [1000.0]
    old = [10.0]

    def bad(reason):
        sent_bad[reason] = sent_bad.get(reason, 0) + 1

    def random_js():
        stamp[0] += 0.001
        st = stamp[0]
        q, qd = rng.uniform(-math.pi, math.pi, 2), rng.uniform(-3, 3, 2)
        names, pos, vel = ['joint1', 'joint2'], list(q), list(qd)
        kind = rng.integers(0, 12)
        if kind <= 4:  # valid: shuffled, extra joints, NaN effort, maybe no velocity
            extra = rng.integers(0, 3)
            names += [f'other{k}' for k in range(extra)]
            pos += list(rng.uniform(-1, 1, extra))
            vel += [float('nan')] * extra  # NaN velocity of a joint the model does not have: fine
            if kind == 4:
                vel = []
                qd = np.zeros(2)
            perm = rng.permutation(len(names))
            names = [names[i] for i in perm]
            pos = [pos[i] for i in perm]
            vel = [vel[i] for i in perm] if vel else []
            msg = joint_state(names, pos, vel, st)
            msg.effort = [float('nan')] * len(names)
            expected[round(st, 6)] = (
                dynamics.inverse_dynamics(model, q, qd, [0.0, 0.0]),
                dynamics.gravity_torques(model, q),
            )
            return msg
        if kind == 5:
            pos[int(rng.integers(0, 2))] = float(rng.choice([np.nan, np.inf, -np.inf]))
            bad('joint_states.non_finite')
        elif kind == 6:
            vel[int(rng.integers(0, 2))] = float('nan')
            bad('joint_states.non_finite')
        elif kind == 7:
            pos = pos[:1]
            bad('joint_states.length_mismatch')
        elif kind == 8:
            names = ['joint1', 'joint1']
            bad('joint_states.duplicate_name')
        elif kind == 9:
            names = ['wheel_left', 'wheel_right']
            bad('joint_states.no_model_joints')
        elif kind == 10:
            names, pos, vel = [], [], []
            bad('joint_states.empty')
        else:
            old[0] += 0.001
            st = old[0]  # older than every accepted stamp
            bad('joint_states.stamp_backwards')
            # accepted only when no accepted stamp is fresh to compare with (none yet, or
            # the queue dropped them): then it must be answered like a valid one
            unanchored[round(st, 6)] = (
                dynamics.inverse_dynamics(model, q, qd, [0.0, 0.0]),
                dynamics.gravity_torques(model, q),
            )
        return joint_state(names, pos, vel, st)

    def random_other():
        k = rng.integers(0, 3)
        if k == 0:
            sent['desired_accelerations'] += 1
            if rng.random() < 0.5:
                bad('desired_accelerations.wrong_length')
                return 'desired_accelerations', Float64MultiArray(
                    data=list(rng.normal(size=int(rng.choice([0, 1, 3]))))
                )
            bad('desired_accelerations.non_finite')
            return 'desired_accelerations', Float64MultiArray(data=[1.0, float('nan')])
        if k == 1:
            sent['reference'] += 1
            choice = rng.integers(0, 3)
            if choice == 0:
                bad('reference.no_points')
                return 'reference', JointTrajectory(joint_names=NAMES)
            if choice == 1:
                bad('reference.non_finite')
                return 'reference', JointTrajectory(
                    joint_names=NAMES, points=[JointTrajectoryPoint(positions=[0.1, float('inf')])]
                )
            bad('reference.unknown_name')
            return 'reference', JointTrajectory(
                joint_names=['joint1', 'elbow'],
                points=[JointTrajectoryPoint(positions=[0.1, 0.2])],
            )
        sent['contact_wrench'] += 1
        if rng.random() < 0.5:
            bad('contact_wrench.non_finite')
            return 'contact_wrench', _wrench((float('nan'), 0.0, 0.0))
        bad('contact_wrench.wrong_frame')
        return 'contact_wrench', _wrench((1.0, 2.0, 3.0), frame='world')

    def random_params():
        good = [
            lambda: {
                'payload.mass': float(rng.uniform(0, 3)),
                'payload.com': list(rng.uniform(-0.1, 0.1, 3)),
            },
            lambda: {
                'friction.viscous': list(rng.uniform(0, 1, 2)),
                'friction.coulomb': list(rng.uniform(0, 1, 2)),
            },
            lambda: {'contact.force': list(rng.uniform(-5, 5, 3))},
        ]
        if rng.random() < 0.5:
            return good[int(rng.integers(0, len(good)))]()
        options = [
            lambda: {'payload.mass': -float(rng.uniform(0.1, 2))},
            lambda: {'friction.viscous': [0.1, float('nan')]},
            lambda: {'payload.mass': 1.0, 'payload.inertia': [0.1, 0.1, 0.1, 0.5, 0.0, 0.0]},
            lambda: {'robot.joint1.mass': 1.0},
            lambda: {'friction.static': [0.1, 0.2, 0.3]},
        ]
        return options[int(rng.integers(0, len(options)))]()

    accepted_sets = rejected_sets = 0
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        for t, typ in (
            ('joint_states', JointState),
            ('desired_accelerations', Float64MultiArray),
            ('reference', JointTrajectory),
            ('contact_wrench', WrenchStamped),
        ):
            assert probe.wait_connected(topic(t), typ)
        for rnd in range(8):
            for k in range(250):
                probe.publish(topic('joint_states'), random_js())
                sent['joint_states'] += 1
                if k % 5 == 0:
                    t, msg = random_other()
                    probe.publish(topic(t), msg)
                probe.spin_for(0.002)
            probe.spin_for(0.3)  # drain before the model may change
            params = random_params()
            res = probe.set_parameters(name, params)
            new_flat = dict(flat, **params)
            try:
                new_model = RobotModel.from_parameters(nest(new_flat))
                expect_ok = not any(k.startswith('robot.') for k in params)
            except ValueError:
                expect_ok = False
            assert res.successful == expect_ok, (params, res.reason)
            if res.successful:
                flat, model = new_flat, new_model
                accepted_sets += 1
            else:
                assert any(k in res.reason for k in params), res.reason
                rejected_sets += 1
        probe.spin_for(0.5)
        assert proc.alive(), proc.output()
        # every output is finite, belongs to a valid input and equals the library's value
        ffs = probe.received[topic('feedforward')]
        grs = {round(stamp_of(m), 6): m for m in probe.received[topic('gravity_compensation')]}
        assert len(ffs) > 0.5 * len(expected)
        for m in ffs:
            key = round(stamp_of(m), 6)
            want = expected.get(key, unanchored.get(key))
            assert want is not None, f'output for a malformed input (stamp {key})'
            assert np.isfinite(m.effort).all()
            np.testing.assert_allclose(m.effort, want[0], rtol=0, atol=1e-10)
            if key in grs:
                np.testing.assert_allclose(grs[key].effort, want[1], rtol=0, atol=1e-10)
        for t in ('effort_command', 'mass_matrix'):
            assert all(np.isfinite(m.data).all() for m in probe.received[topic(t)])
        # every received message was rejected (counted by reason) or produced one output
        t0 = time.monotonic()
        # /diagnostics is shared: the module's other node publishes there too

        def mine():
            return [
                m
                for t, m in diags
                if t > t0 and any(s.name == f'{name}: input' for s in m.status)
            ]

        assert probe.wait_for(lambda: bool(mine()), 3)
        arr = mine()[-1]
        inp = {
            kv.key: kv.value for s in arr.status if s.name == f'{name}: input' for kv in s.values
        }
        rejected = {
            k[len('rejected.'):]: int(v)
            for k, v in inp.items()
            if k.startswith('rejected.') and k != 'rejected.total'
        }
        js_rejected = sum(v for k, v in rejected.items() if k.startswith('joint_states.'))
        print(
            f'fuzz: sent {sent}, malformed {sent_bad}; node received '
            f"{ {t: inp[t + '.received'] for t in sent} }, rejected {rejected}, outputs "
            f"{inp['outputs.total']}, "
            f'valid sent {len(expected)}, outputs here {len(ffs)}; parameter sets '
            f'{accepted_sets} accepted, '
            f'{rejected_sets} rejected'
        )
        assert int(inp['joint_states.received']) == js_rejected + int(inp['outputs.total'])
        keys = {round(stamp_of(m), 6) for m in ffs}
        answered = {'joint_states.stamp_backwards': len(keys & unanchored.keys())}
        for reason, count in rejected.items():
            assert reason in sent_bad and count <= sent_bad[reason], (reason, count, sent_bad)
        for t in sent:
            if int(inp[f'{t}.received']) == sent[t]:  # nothing lost on the way: exact counts
                for reason, n in sent_bad.items():
                    if reason.startswith(t + '.'):
                        got = rejected.get(reason, 0) + answered.get(reason, 0)
                        assert got == n, (reason, rejected.get(reason, 0), n)
        assert accepted_sets and rejected_sets
    finally:
        probe.close()
        rc, out = proc.finish()
    assert rc == 0 and 'Traceback' not in out, out
