"""
Property-based reliability tests (hypothesis) on the node's logic, without ROS.

Random valid robots given as *parameters* (1 to 7 joints, random joint names, modified or
standard DH, revolute and prismatic, physically valid inertias, friction, payload), driven
through :class:`~newton_euler_ros.node.logic.InverseDynamicsLogic` exactly as the node does:

* tau is invariant to the joint-name order of the input: random permutations, the state
  split into partial messages, extra unknown joints (with NaN/Inf values) mixed in -> the
  outputs equal the library's value in model order;
* a rejected message (any input, any reason) leaves the merged state and the outputs
  bit-identical;
* a rejected parameter set (``propose`` raising) leaves model, settings and outputs
  bit-identical; an accepted one is applied entirely;
* NaN/Inf injected anywhere the model needs a value is always rejected with the
  ``non_finite`` reason; NaN in ``effort`` (checked through the node's real message adapter
  with a stand-in for the rclpy node) never is;
* every reason of ``REJECTION_REASONS`` can actually happen and is counted, and
  doc/failure_behaviour.md documents each of them.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import re
import time
from types import SimpleNamespace

from helpers.strategies import _six
from helpers.strategies import inertias
from hypothesis import given
from hypothesis import HealthCheck
from hypothesis import settings
from hypothesis import strategies as st
from newton_euler_ros import dynamics
from newton_euler_ros.model import ModelError
from newton_euler_ros.model import RobotModel
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.node import Rejected
from newton_euler_ros.node import REJECTION_REASONS
from newton_euler_ros.node.base_imu import IMU_REASONS
from newton_euler_ros.node.ft_input import FT_REASONS
from newton_euler_ros.parameters import nest
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SETTINGS = settings(
    max_examples=int(os.environ.get('NER_HYPOTHESIS_EXAMPLES', '30')),
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
NAN, INF = float('nan'), float('inf')
BAD = st.sampled_from([NAN, INF, -INF])
TIMEOUT = 100.0  # state_timeout: freshness never interferes unless a test wants it

angle = st.floats(-math.pi, math.pi)
length = st.floats(-0.6, 0.6)


@st.composite
def robot_params(draw, max_joints=7):
    """Flat node parameters of a random valid robot (and its joint names)."""
    n = draw(st.integers(1, max_joints))
    stems = draw(
        st.lists(st.from_regex(r'[a-z][a-z0-9]{0,6}', fullmatch=True), min_size=n, max_size=n)
    )
    names = [f'{s}_{i}' for i, s in enumerate(stems)]
    order = draw(st.permutations(range(n)))  # model order is not alphabetical
    names = [names[i] for i in order]
    flat = {
        'robot.name': 'random',
        'robot.convention': draw(st.sampled_from(['modified', 'standard'])),
        'robot.joints': names,
        'robot.gravity': [draw(st.floats(-10, 10)) for _ in range(3)],
        'robot.tool.xyz': [draw(length) for _ in range(3)],
        'robot.tool.rpy': [draw(angle) for _ in range(3)],
        'state_timeout': TIMEOUT,
    }
    for j in names:
        flat.update(
            {
                f'robot.{j}.type': draw(st.sampled_from(['revolute', 'revolute', 'prismatic'])),
                f'robot.{j}.a': draw(length),
                f'robot.{j}.alpha': draw(angle),
                f'robot.{j}.d': draw(length),
                f'robot.{j}.theta': draw(angle),
                f'robot.{j}.mass': draw(st.floats(0.1, 10.0)),
                f'robot.{j}.com': [draw(length) for _ in range(3)],
                f'robot.{j}.inertia': _six(draw(inertias())),
            }
        )
    if draw(st.booleans()):
        flat.update(
            {
                'friction.viscous': [draw(st.floats(0, 2)) for _ in range(n)],
                'friction.coulomb': [draw(st.floats(0, 2)) for _ in range(n)],
            }
        )
    if draw(st.booleans()):
        flat.update(
            {
                'payload.mass': draw(st.floats(0, 5)),
                'payload.com': [draw(length) for _ in range(3)],
            }
        )
    return flat


def library_model(flat) -> RobotModel:
    """
    Return the model the library builds from the same parameters.

    Independently of node_logic.
    """
    return RobotModel.from_parameters(
        nest(
            {
                k: v
                for k, v in flat.items()
                if k.split('.')[0] in ('robot', 'friction', 'payload', 'contact')
            }
        )
    )


@st.composite
def case(draw, max_joints=7):
    flat = draw(robot_params(max_joints))
    n = len(flat['robot.joints'])
    vec = lambda lo, hi: np.array([draw(st.floats(lo, hi)) for _ in range(n)])  # noqa: E731
    return flat, vec(-math.pi, math.pi), vec(-3.0, 3.0), vec(-5.0, 5.0)


@st.composite
def messages(draw, names, q, qd, *, allow_partial=True, extras_bad=True):
    """
    Draw the state (names, q, qd) as 1..n JointState-like messages in random order.

    Each has unknown joints mixed in: [(names, position, velocity)].
    """
    n = len(names)
    perm = draw(st.permutations(range(n)))
    cuts = (
        sorted(draw(st.sets(st.integers(1, n - 1), max_size=min(3, n - 1))))
        if allow_partial and n > 1
        else []
    )
    chunks = [perm[a:b] for a, b in zip([0] + cuts, cuts + [n])]
    out = []
    for chunk in chunks:
        no_vel = draw(st.booleans()) and not np.any(qd[list(chunk)])
        rows = [(names[i], float(q[i]), float(qd[i])) for i in chunk]
        for k in range(draw(st.integers(0, 3))):
            v = draw(BAD) if extras_bad and draw(st.booleans()) else draw(st.floats(-1, 1))
            rows.insert(
                draw(st.integers(0, len(rows))),
                (f'unknown_{k}', v, draw(BAD) if extras_bad else 0.0),
            )
        out.append(
            ([r[0] for r in rows], [r[1] for r in rows], [] if no_vel else [r[2] for r in rows])
        )
    return out


def feed(logic, msgs, stamp, now):
    out = None
    for names, pos, vel in msgs:
        out = logic.on_joint_state(names, pos, vel, stamp, now)
    return out


def outputs_bytes(out):
    return (
        out.tau.tobytes(),
        out.gravity.tobytes(),
        None if out.mass_matrix is None else out.mass_matrix.tobytes(),
        out.mode,
        out.contact,
    )


def merger_bytes(logic):
    m = logic.merger
    return (
        m.q.tobytes(),
        m.qd.tobytes(),
        m.seen.tobytes(),
        m.received.tobytes(),
        m.stamp.tobytes(),
        m.without_velocity,
    )


# ----------------------------------------------------------------------------- name order
@SETTINGS
@given(case(), st.data())
def test_tau_invariant_to_name_order_partial_messages_and_unknown_joints(c, data):
    flat, q, qd, qdd = c
    names = flat['robot.joints']
    logic = InverseDynamicsLogic(flat)
    model = library_model(flat)
    use_acc = data.draw(st.booleans())
    if use_acc:
        logic.on_accelerations(list(qdd), now=0.0)
    msgs = data.draw(messages(names, q, qd))
    out = feed(logic, msgs, 1.0, 0.1)
    assert out is not None  # complete after the last part
    acc = qdd if use_acc else np.zeros(len(names))
    scale = 1.0 + float(np.max(np.abs(dynamics.inverse_dynamics(model, q, qd, acc))))
    np.testing.assert_allclose(
        out.tau, dynamics.inverse_dynamics(model, q, qd, acc), rtol=0, atol=1e-10 * scale
    )
    np.testing.assert_allclose(
        out.gravity, dynamics.gravity_torques(model, q), rtol=0, atol=1e-10 * scale
    )
    np.testing.assert_allclose(
        out.mass_matrix, dynamics.mass_matrix(model, q), rtol=0, atol=1e-10 * scale
    )
    # the same state in model order, one message: bit-identical outputs
    ref = InverseDynamicsLogic(flat)
    if use_acc:
        ref.on_accelerations(list(qdd), now=0.0)
    out2 = ref.on_joint_state(names, list(q), list(qd), 1.0, 0.1)
    assert outputs_bytes(out) == outputs_bytes(out2)
    assert logic.rejections == {}


# ----------------------------------------------------------------------------- rejected messages
def _malformed_joint_state(draw, names, q, qd, stamp):
    """Draw a malformed JointState for a model with ``names`` and the reason it must get."""
    n = len(names)
    nm, pos, vel = list(names), [float(x) for x in q], [float(x) for x in qd]
    kind = draw(
        st.sampled_from(
            ['pos_nan', 'vel_nan', 'pos_len', 'vel_len', 'dup', 'empty', 'unknown', 'back']
        )
    )
    st_ = stamp
    if kind == 'pos_nan':
        pos[draw(st.integers(0, n - 1))] = draw(BAD)
        reason = 'joint_states.non_finite'
    elif kind == 'vel_nan':
        vel[draw(st.integers(0, n - 1))] = draw(BAD)
        reason = 'joint_states.non_finite'
    elif kind == 'pos_len':
        pos = pos + [0.0] if draw(st.booleans()) else pos[:-1]
        reason = 'joint_states.length_mismatch'
    elif kind == 'vel_len':
        vel = vel + [0.0]
        reason = 'joint_states.length_mismatch'
    elif kind == 'dup':
        nm, pos, vel = nm + [nm[0]], pos + [0.0], vel + [0.0]
        reason = 'joint_states.duplicate_name'
    elif kind == 'empty':
        nm, pos, vel = [], [], []
        reason = 'joint_states.empty'
    elif kind == 'unknown':
        nm = [f'other_{i}' for i in range(n)]
        reason = 'joint_states.no_model_joints'
    else:
        st_ = stamp - draw(st.floats(1e-3, 0.9 * stamp))  # still stamped (> 0)
        reason = 'joint_states.stamp_backwards'
    perm = draw(st.permutations(range(len(nm))))
    if len(pos) == len(nm) and len(vel) in (0, len(nm)):
        nm, pos = [nm[i] for i in perm], [pos[i] for i in perm]
        vel = [vel[i] for i in perm] if vel else vel
    return (nm, pos, vel, st_), reason


def _point(p, v=(), a=()):
    return SimpleNamespace(positions=list(p), velocities=list(v), accelerations=list(a))


def _malformed_other(draw, names):
    """Draw a malformed acceleration / reference / wrench: (method name, args, reason)."""
    n = len(names)
    kind = draw(st.integers(0, 9))
    good = [0.1] * n
    if kind == 0:
        return (
            'on_accelerations',
            ([0.0] * (n + draw(st.sampled_from([-n, 1, 2]))),),
            'desired_accelerations.wrong_length',
        )
    if kind == 1:
        a = list(good)
        a[draw(st.integers(0, n - 1))] = draw(BAD)
        return 'on_accelerations', (a,), 'desired_accelerations.non_finite'
    if kind == 2:
        return 'on_reference', (list(names), []), 'reference.no_points'
    if kind == 3:
        return (
            'on_reference',
            (list(names) + [names[0]], [_point(good + [0.0])]),
            'reference.duplicate_name',
        )
    if kind == 4:
        return (
            'on_reference',
            (list(names) + ['nope'], [_point(good + [0.0])]),
            'reference.unknown_name',
        )
    if kind == 5 and n > 1:
        return 'on_reference', (list(names[1:]), [_point(good[1:])]), 'reference.missing_joints'
    if kind == 6:
        return 'on_reference', (list(names), [_point(good + [0.0])]), 'reference.length_mismatch'
    if kind in (5, 7):
        p = [list(good), list(good), list(good)]
        p[draw(st.integers(0, 2))][draw(st.integers(0, n - 1))] = draw(BAD)
        return 'on_reference', (list(names), [_point(*p)]), 'reference.non_finite'
    if kind == 8:
        w = [0.0] * 6
        w[draw(st.integers(0, 5))] = draw(BAD)
        return 'on_wrench', (w[:3], w[3:], '', 0.0), 'contact_wrench.non_finite'
    return (
        'on_wrench',
        (
            (1.0, 2.0, 3.0),
            (0.0, 0.0, 0.0),
            draw(st.sampled_from(['world', 'base_link', 'x'])),
            0.0,
        ),
        'contact_wrench.wrong_frame',
    )


@SETTINGS
@given(case(), st.data())
def test_rejected_message_leaves_state_and_outputs_bit_identical(c, data):
    flat, q, qd, qdd = c
    names = flat['robot.joints']
    logic = InverseDynamicsLogic(flat)
    logic.on_accelerations(list(qdd), now=0.0)
    before = logic.on_joint_state(names, list(q), list(qd), 10.0, 0.1)
    state = merger_bytes(logic)
    inputs = (logic.accel[0].tobytes(), logic.reference, logic.wrench)
    for _ in range(data.draw(st.integers(1, 4))):
        if data.draw(st.booleans()):
            args, reason = _malformed_joint_state(data.draw, names, q * 0.5 + 0.1, qd * 0.5, 10.0)
            with pytest.raises(Rejected) as exc:
                logic.on_joint_state(*args, 0.2)
        else:
            method, args, reason = _malformed_other(data.draw, names)
            with pytest.raises(Rejected) as exc:
                getattr(logic, method)(*args, now=0.2)
        assert exc.value.reason == reason, (exc.value, args)
        assert reason in REJECTION_REASONS
        assert merger_bytes(logic) == state
        assert (logic.accel[0].tobytes(), logic.reference, logic.wrench) == inputs
        assert outputs_bytes(logic.last) == outputs_bytes(before)
    # the next valid message gives exactly what it gave before the rejected ones
    after = logic.on_joint_state(names, list(q), list(qd), 10.0, 0.3)
    assert outputs_bytes(after) == outputs_bytes(before)
    assert sum(logic.rejections.values()) == logic.rejected_total > 0


# ----------------------------------------------------------------------------- parameter sets
@st.composite
def parameter_sets(draw, n):
    """Draw (changes, valid?): random sets mixing good changes with at most one bad one."""
    good = {}
    if draw(st.booleans()):
        good['payload.mass'] = draw(st.floats(0.0, 3.0))
        good['payload.com'] = [draw(length) for _ in range(3)]
    if draw(st.booleans()):
        good['friction.viscous'] = [draw(st.floats(0.0, 1.0)) for _ in range(n)]
    if draw(st.booleans()):
        good['contact.force'] = [draw(st.floats(-5.0, 5.0)) for _ in range(3)]
    if draw(st.booleans()):
        good['state_timeout'] = draw(st.floats(1.0, 200.0))
    if draw(st.booleans()):  # a tilted or moving mount
        good['robot.gravity'] = [draw(st.floats(-10.0, 10.0)) for _ in range(3)]
    bad_options = [
        ('payload.mass', -draw(st.floats(0.01, 3.0))),
        ('payload.mass', draw(BAD)),
        ('friction.viscous', [0.1] * (n + 1)),
        ('friction.viscous', [draw(BAD)] * n),
        ('friction.coulomb', [-1.0] * n),
        ('contact.force', [0.0, draw(BAD), 0.0]),
        ('payload.inertia', [0.1, 0.1, 0.1, 0.5, 0.0, 0.0]),
        (f"robot.{draw(st.sampled_from(['joints', 'tool.xyz', 'name']))}", [0.0, 0.0, 1.0]),
        ('robot.gravity', [0.0, 0.0, draw(st.sampled_from([-981.0, NAN]))]),  # writable
        ('feedforward_gravity', 'half'),
        ('state_timeout', draw(st.sampled_from([0.0, -1.0, NAN, INF]))),
        ('mass_matrix_decimation', 0),
        ('joint_states_qos', 'reliable'),
        ('diagnostics_period', 2.0),
        ('no_such_setting', True),
        ('friction.nope', 1.0),
        ('publish_feedforward', 'yes'),
    ]
    if not good or draw(st.booleans()):
        k, v = draw(st.sampled_from(bad_options))
        changes = dict(good)
        changes[k] = v
        return changes, False
    return good, True


@SETTINGS
@given(case(), st.data())
def test_rejected_parameter_set_leaves_outputs_bit_identical(c, data):
    flat, q, qd, qdd = c
    names = flat['robot.joints']
    n = len(names)
    logic = InverseDynamicsLogic(flat)
    before = logic.on_joint_state(names, list(q), list(qd), 10.0, 0.1)
    model, settings_, flat0 = logic.model, logic.settings, dict(logic.flat)
    changes, valid = data.draw(parameter_sets(n))
    if not valid:
        with pytest.raises(ModelError):
            logic.propose(changes)
        assert logic.model is model and logic.settings is settings_ and logic.flat == flat0
        after = logic.on_joint_state(names, list(q), list(qd), 10.0, 0.2)
        assert outputs_bytes(after) == outputs_bytes(before)
        return
    p = logic.propose(changes)
    assert logic.model is model  # nothing changed before apply
    logic.apply(p)
    new_flat = dict(flat0, **changes)
    expect = library_model(new_flat)
    after = logic.on_joint_state(names, list(q), list(qd), 10.0, 0.2)
    tau = dynamics.inverse_dynamics(expect, q, qd, np.zeros(n))
    np.testing.assert_allclose(after.tau, tau, rtol=0, atol=1e-10 * (1 + np.max(np.abs(tau))))
    if 'state_timeout' in changes:
        assert logic.settings.state_timeout == changes['state_timeout']


# ----------------------------------------------------------------------------- non-finite values
@SETTINGS
@given(case(), st.data())
def test_non_finite_where_the_model_needs_it_always_rejected(c, data):
    flat, q, qd, qdd = c
    names = flat['robot.joints']
    n = len(names)
    logic = InverseDynamicsLogic(flat)
    ((nm, pos, vel),) = data.draw(messages(names, q, qd, allow_partial=False))
    model_rows = [k for k, x in enumerate(nm) if not x.startswith('unknown_')]
    field = data.draw(st.sampled_from(['position', 'velocity'] if vel else ['position']))
    k = data.draw(st.sampled_from(model_rows))
    (pos if field == 'position' else vel)[k] = data.draw(BAD)
    with pytest.raises(Rejected) as exc:
        logic.on_joint_state(nm, pos, vel, 1.0, 0.1)
    assert exc.value.reason == 'joint_states.non_finite' and nm[k] in exc.value.detail
    assert logic.rejections == {'joint_states.non_finite': 1}
    assert not logic.merger.seen.any() and logic.last is None
    # desired accelerations, reference, wrench
    a = list(qdd)
    a[data.draw(st.integers(0, n - 1))] = data.draw(BAD)
    with pytest.raises(Rejected, match='desired_accelerations.non_finite'):
        logic.on_accelerations(a, now=0.1)
    pts = [list(q), list(qd), list(qdd)]
    pts[data.draw(st.integers(0, 2))][data.draw(st.integers(0, n - 1))] = data.draw(BAD)
    with pytest.raises(Rejected, match='reference.non_finite'):
        logic.on_reference(names, [_point(*pts)], now=0.1)
    w = [0.5] * 6
    w[data.draw(st.integers(0, 5))] = data.draw(BAD)
    with pytest.raises(Rejected, match='contact_wrench.non_finite'):
        logic.on_wrench(w[:3], w[3:], '', 0.0, now=0.1)
    assert logic.accel is None and logic.reference is None and logic.wrench is None
    assert logic.rejected_total == 4


# -- NaN in effort: through the node's real message adapter (InverseDynamicsCore)
def _refuse(raw: bytes):
    raise ValueError('not a JointTrajectory')  # as rclpy's deserialization of bad bytes


class _Pub:

    def __init__(self, box, topic, msg_type):
        self.box, self.topic, self.msg_type = box, topic, msg_type

    def publish(self, msg):
        if isinstance(msg, bytes):  # published serialized, as rclpy takes it
            from rclpy.serialization import deserialize_message

            msg = deserialize_message(msg, self.msg_type)
        self.box.append((self.topic, msg))


class _Log:

    def __init__(self):
        self.lines = []

    def info(self, m):
        self.lines.append(('info', m))

    warning = error = info


class FakeNode:
    """What InverseDynamicsCore uses of an rclpy Node, recording publications."""

    def __init__(self, flat):
        self._parameter_overrides = {k: SimpleNamespace(value=v) for k, v in flat.items()}
        self.published = []
        self.log = _Log()
        self.declared = {}

    def get_logger(self):
        return self.log

    def get_name(self):
        return 'fake'

    def get_fully_qualified_name(self):
        return '/fake'

    def get_clock(self):  # the ROS clock future stamps are judged against: the wall clock
        return SimpleNamespace(now=lambda: SimpleNamespace(nanoseconds=time.time_ns()))

    def has_parameter(self, name):
        return name in self.declared

    def declare_parameter(self, name, value, descriptor=None):
        self.declared[name] = value

    def get_parameter(self, name):
        return SimpleNamespace(value=self.declared[name])

    def set_parameters(self, params):
        self.declared.update({p.name: p.value for p in params})

    def set_descriptor(self, name, descriptor):
        pass

    def add_on_set_parameters_callback(self, cb):
        pass

    add_post_set_parameters_callback = add_on_set_parameters_callback
    add_pre_set_parameters_callback = add_on_set_parameters_callback
    add_pre_set_parameters_callback = add_on_set_parameters_callback

    def create_subscription(self, *a, **k):
        return object()

    def create_publisher(self, msg_type, topic, qos, event_callbacks=None):
        return _Pub(self.published, topic, msg_type)

    def create_timer(self, period, cb):
        return object()

    def create_service(self, srv_type, name, cb, **options):
        return object()


@pytest.fixture(scope='module')
def ros_msgs():
    pytest.importorskip('rclpy')
    from newton_euler_ros.node.ros.core import InverseDynamicsCore
    from sensor_msgs.msg import JointState

    return JointState, InverseDynamicsCore


@settings(
    max_examples=20, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(case(max_joints=6), st.data())
def test_nan_effort_is_never_a_reason_to_reject(ros_msgs, c, data):
    JointState, Core = ros_msgs
    flat, q, qd, _ = c
    names = flat['robot.joints']
    node = FakeNode(flat)
    core = Core(node)
    assert core.configure() is None
    core.active = True
    ((nm, pos, vel),) = data.draw(messages(names, q, qd, allow_partial=False))
    msg = JointState(
        name=nm,
        position=pos,
        velocity=vel,
        effort=[data.draw(st.sampled_from([NAN, INF, -INF, 1.0])) for _ in nm],
    )
    msg.header.stamp.sec = 5
    core._on_joint_state(msg)
    assert core.logic.rejections == {}
    ff = [m for t, m in node.published if t == '~/feedforward']
    assert len(ff) == 1 and list(ff[0].name) == list(names)
    model = library_model(flat)
    vel_used = qd if vel else np.zeros(len(names))
    tau = dynamics.inverse_dynamics(model, q, vel_used, np.zeros(len(names)))
    np.testing.assert_allclose(ff[0].effort, tau, rtol=0, atol=1e-10 * (1 + np.max(np.abs(tau))))
    # the same message with NaN in a position the model needs: nothing published at all
    node.published.clear()
    k = data.draw(st.sampled_from([i for i, x in enumerate(nm) if not x.startswith('unknown_')]))
    bad = list(pos)
    bad[k] = NAN
    msg.position = bad
    msg.header.stamp.sec = 6
    core._on_joint_state(msg)
    assert node.published == [] and core.logic.rejections == {'joint_states.non_finite': 1}
    assert any('joint_states.non_finite' in line for _, line in node.log.lines)


# ----------------------------------------------------------------------------- every reason
RR_URDF = """<?xml version="1.0"?>
<robot name="rr">
  <link name="base"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit effort="50" lower="-3" upper="3" velocity="2"/></joint>
  <link name="l1"><inertial><origin xyz="1 0 0"/><mass value="2.0"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="joint2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit effort="20" lower="-3" upper="3" velocity="2"/></joint>
  <link name="l2"><inertial><origin xyz="0.8 0 0"/><mass value="1.5"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
</robot>
"""  # noqa: E501 (URDF elements kept on one line)


def test_every_rejection_reason_happens_and_is_counted():
    """
    Trigger each reason in REJECTION_REASONS through the logic's public inputs.

    Nothing is published for any of them and diagnostics list each count.
    """
    pytest.importorskip('urdf_parser_py')
    logic = InverseDynamicsLogic(
        {
            'robot.source': 'urdf',
            'robot.root_link': 'base',
            'robot.tip_link': 'l2',
            'robot_description': RR_URDF,
            'state_timeout': 1.0,
        }
    )
    J = ['joint1', 'joint2']
    P = _point
    ok = logic.on_joint_state(J, [0.1, 0.2], [0.0, 0.0], 5.0, 0.0)
    assert ok is not None
    cases = [
        (lambda: logic.on_joint_state([], [], [], 6.0, 0.1), 'joint_states.empty'),
        (lambda: logic.on_joint_state(J, [0.1], [], 6.0, 0.1), 'joint_states.length_mismatch'),
        (
            lambda: logic.on_joint_state(['joint1', 'joint1'], [0.1, 0.1], [], 6.0, 0.1),
            'joint_states.duplicate_name',
        ),
        (
            lambda: logic.on_joint_state(['wheel'], [0.1], [NAN], 6.0, 0.1),
            'joint_states.no_model_joints',
        ),
        (lambda: logic.on_joint_state(J, [0.1, INF], [], 6.0, 0.1), 'joint_states.non_finite'),
        (
            lambda: logic.on_joint_state(J, [0.1, 0.2], [], 4.0, 0.1),
            'joint_states.stamp_backwards',
        ),
        (lambda: logic.on_accelerations([1.0], 0.1), 'desired_accelerations.wrong_length'),
        (lambda: logic.on_accelerations([1.0, NAN], 0.1), 'desired_accelerations.non_finite'),
        (lambda: logic.on_reference(J, [], 0.1), 'reference.no_points'),
        (
            lambda: logic.on_reference(['joint1', 'joint1'], [P([0, 0])], 0.1),
            'reference.duplicate_name',
        ),
        (lambda: logic.on_reference(['joint1', 'x'], [P([0, 0])], 0.1), 'reference.unknown_name'),
        (lambda: logic.on_reference(['joint1'], [P([0])], 0.1), 'reference.missing_joints'),
        (lambda: logic.on_reference(J, [P([0, 0], [0])], 0.1), 'reference.length_mismatch'),
        (lambda: logic.on_reference(J, [P([0, 0], [], [0, NAN])], 0.1), 'reference.non_finite'),
        (
            lambda: logic.on_serialized_reference(b'\x00\x01\x00\x00\xff', _refuse, 0.1),
            'reference.malformed',
        ),
        (
            lambda: logic.on_wrench((NAN, 0, 0), (0, 0, 0), '', 3.0, 0.1),
            'contact_wrench.non_finite',
        ),
        (
            lambda: logic.on_wrench((1, 0, 0), (0, 0, 0), 'world', 3.0, 0.1),
            'contact_wrench.wrong_frame',
        ),
        (
            lambda: (
                logic.on_wrench((1, 0, 0), (0, 0, 0), 'l2', 3.0, 0.1),
                logic.on_wrench((1, 0, 0), (0, 0, 0), '', 2.0, 0.1),
            ),
            'contact_wrench.stamp_backwards',
        ),
        (
            lambda: logic.on_joint_state(J, [0.1, 0.2], [], 9.0, 0.1, clock=6.0),
            'joint_states.stamp_future',
        ),
        (
            lambda: logic.on_wrench((1, 0, 0), (0, 0, 0), '', 9.0, 0.1, clock=6.0),
            'contact_wrench.stamp_future',
        ),
        (
            lambda: logic.on_description("<robot name='broken'><link name='base'/></robot>"),
            'robot_description.invalid',
        ),
    ]
    for fn, reason in cases:
        with pytest.raises(Rejected) as exc:
            fn()
        assert exc.value.reason == reason, (reason, exc.value)
    assert logic.model.name == 'rr'  # the bad description left the model running
    # valid messages whose torques overflow / are absurd: the last guard, nothing returned
    n_out = logic.outputs
    with pytest.raises(Rejected, match='output.non_finite'):
        logic.on_joint_state(J, [0.1, 0.2], [1e160, 1e160], 7.0, 0.2)
    logic.on_wrench((1e300, 0, 0), (0, 0, 0), '', 3.0, 0.2)
    with pytest.raises(Rejected, match='output.implausible'):
        logic.on_joint_state(J, [0.1, 0.2], [0.0, 0.0], 8.0, 0.2)
    assert logic.outputs == n_out and logic.last is ok
    assert set(logic.rejections) == set(REJECTION_REASONS), set(REJECTION_REASONS) ^ set(
        logic.rejections
    )
    assert all(v == 1 for v in logic.rejections.values()), logic.rejections
    values = {n: v for n, _, _, v in logic.diagnostics(now=0.2)}['input']
    for reason in REJECTION_REASONS:
        assert values[f'rejected.{reason}'] == '1' and values[f'last_rejection.{reason}']
    assert values['rejected.total'] == str(len(REJECTION_REASONS))


def test_failure_doc_lists_every_rejection_reason():
    text = (ROOT / 'doc' / 'failure_behaviour.md').read_text()
    section = re.search(
        r'<!-- SECTION:failure -->(.*?)<!-- /SECTION:failure -->', text, re.S
    ).group(1)
    rows = {}
    for line in section.splitlines():
        if line.startswith('| `'):
            cells = [c.strip() for c in line.strip('|').split('|')]
            rows[cells[0].strip('`')] = cells
    documented = set(rows)
    # the sensors' inputs count their rejections too (node/base_imu.py, node/ft_input.py)
    reasons = set(REJECTION_REASONS) | set(IMU_REASONS) | set(FT_REASONS)
    assert documented == reasons, documented ^ reasons
    for reason, cells in rows.items():
        assert len(cells) == 3 and cells[1] and cells[2], reason  # when / what the node does
    for topic in ('Stale input', 'Parameters', 'Shutdown', 'Lifecycle', 'Flood'):
        assert f'**{topic}' in section, topic
