"""
The node's logic without ROS (newton_euler_ros.node.logic).

Name mapping, validation with reasons, parameter sets, output assembly, staleness,
diagnostics.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

from helpers import CONFIG_DIR
from helpers.worked_example import closed_tau
from newton_euler_ros import dynamics
from newton_euler_ros.model import ModelError
from newton_euler_ros.model import RobotModel
from newton_euler_ros.node import ERROR
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.node import JointStateMerger
from newton_euler_ros.node import mass_matrix_stats
from newton_euler_ros.node import OK
from newton_euler_ros.node import RateLimiter
from newton_euler_ros.node import Rejected
from newton_euler_ros.node import REJECTION_REASONS
from newton_euler_ros.node import settings_from_parameters
from newton_euler_ros.node import validate_reference
from newton_euler_ros.node import validate_wrench
from newton_euler_ros.node import WARN
from newton_euler_ros.parameters import default_robot_parameters
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
from newton_euler_ros.parameters import model_from_node_parameters as build_model
import numpy as np
import pytest

NAN = float('nan')


def flat_of(name='planar_rr', **changes):
    flat = flatten(load_params_file(CONFIG_DIR / f'{name}.yaml'))
    flat.update(changes)
    return flat


@pytest.fixture
def logic():
    return InverseDynamicsLogic(flat_of(state_timeout=0.5))


@pytest.fixture
def rr():
    return RobotModel.from_yaml(CONFIG_DIR / 'planar_rr.yaml')


def test_merger_maps_by_name_and_merges_partial_messages():
    m = JointStateMerger(['a', 'b', 'c'])
    m.update(
        ['c', 'x', 'a'], [3.0, 99.0, 1.0], [0.3, NAN, 0.1], 0.0, now=0.0
    )  # NaN on an unused joint
    assert not m.complete and m.missing() == ['b']
    m.update(['b'], [2.0], [], 0.0, now=0.1)  # no velocity: qd = 0
    assert m.complete
    np.testing.assert_array_equal(m.q, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(m.qd, [0.1, 0.0, 0.3])
    assert m.without_velocity == 1
    assert m.stale(0.55, 0.5) == ['a', 'c'] and m.stale(0.55, 1.0) == []


@pytest.mark.parametrize(
    'names, pos, vel, reason',
    [
        ([], [], [], 'joint_states.empty'),
        (['a', 'b'], [1.0], [], 'joint_states.length_mismatch'),
        (['a', 'b'], [1.0, 2.0], [1.0], 'joint_states.length_mismatch'),
        (['a', 'a'], [1.0, 2.0], [], 'joint_states.duplicate_name'),
        (['x', 'y'], [1.0, 2.0], [], 'joint_states.no_model_joints'),
        (['a', 'b'], [1.0, math.inf], [], 'joint_states.non_finite'),
        (['a', 'b'], [1.0, 2.0], [NAN, 0.0], 'joint_states.non_finite'),
    ],
)
def test_merger_rejects_whole_message_with_reason(names, pos, vel, reason):
    m = JointStateMerger(['a', 'b'])
    m.update(['a', 'b'], [0.5, 0.6], [0.0, 0.0], 0.0, now=0.0)
    with pytest.raises(Rejected) as exc:
        m.update(names, pos, vel, 0.0, now=0.1)
    assert exc.value.reason == reason and reason in REJECTION_REASONS
    np.testing.assert_array_equal(m.q, [0.5, 0.6])  # nothing half-applied


def test_merger_stamp_backwards_rejected_until_stale():
    m = JointStateMerger(['a'])
    m.update(['a'], [1.0], [], 10.0, now=0.0, state_timeout=0.5)
    with pytest.raises(Rejected, match='stamp_backwards'):
        m.update(['a'], [2.0], [], 9.0, now=0.1, state_timeout=0.5)
    m.update(['a'], [2.0], [], 10.0, now=0.2, state_timeout=0.5)  # equal stamp is fine
    m.update(['a'], [3.0], [], 0.0, now=0.3, state_timeout=0.5)  # unstamped: not checked
    m.update(
        ['a'], [4.0], [], 1.0, now=5.0, state_timeout=0.5
    )  # after going stale: a restarted clock
    assert m.q[0] == 4.0


def test_merger_merges_effort_by_name_and_gives_it_once_every_joint_has_a_new_one():
    m = JointStateMerger(['a', 'b', 'c'])
    # arm and gripper in two messages, other names and their effort ignored
    m.update(['c', 'x'], [3.0, 9.0], [], 1.0, now=0.0, effort=[30.0, 99.0])
    assert m.take_effort(0.0, 0.5) is None  # a and b have none yet
    m.update(['b', 'a'], [2.0, 1.0], [], 1.0, now=0.01, effort=[20.0, NAN])
    np.testing.assert_array_equal(m.take_effort(0.01, 0.5), [NAN, 20.0, 30.0])
    assert m.take_effort(0.01, 0.5) is None  # given once: every joint needs a new one
    m.update(['a', 'b', 'c'], [1.0, 2.0, 3.0], [], 2.0, now=0.02, effort=[11.0, 21.0, 31.0])
    np.testing.assert_array_equal(m.take_effort(0.02, 0.5), [11.0, 21.0, 31.0])
    # a message whose effort does not match its names gives none (never a rejection)
    m.update(['a', 'b', 'c'], [1.0, 2.0, 3.0], [], 3.0, now=0.03, effort=[1.0, 2.0])
    m.update(['a', 'b', 'c'], [1.0, 2.0, 3.0], [], 3.0, now=0.03, effort=['x', 'y', 'z'])
    assert m.take_effort(0.03, 0.5) is None
    np.testing.assert_array_equal(m.q, [1.0, 2.0, 3.0])
    # the same staleness rule as the positions: an effort older than the timeout is not used
    m.update(['a', 'b'], [1.0, 2.0], [], 4.0, now=0.1, effort=[12.0, 22.0])
    m.update(['c'], [3.0], [], 4.0, now=0.7, effort=[32.0])
    assert m.take_effort(0.7, 0.5) is None
    m.update(['a', 'b'], [1.0, 2.0], [], 5.0, now=0.8, effort=[13.0, 23.0])
    assert m.take_effort(0.8, 0.5) is None  # c's came before the last take: not new
    m.update(['c'], [3.0], [], 5.0, now=0.81, effort=[33.0])
    np.testing.assert_array_equal(m.take_effort(0.81, 0.5), [13.0, 23.0, 33.0])


# ----------------------------------------------------------------------------- other inputs
def _point(p, v=(), a=()):
    return SimpleNamespace(positions=list(p), velocities=list(v), accelerations=list(a))


def test_reference_by_name_and_rejections():
    q, qd, qdd = validate_reference(['b', 'a'], [_point([2.0, 1.0], [0.2, 0.1])], ['a', 'b'])
    np.testing.assert_array_equal(q, [1.0, 2.0])
    np.testing.assert_array_equal(qd, [0.1, 0.2])
    np.testing.assert_array_equal(qdd, [0.0, 0.0])
    cases = [
        ((['a', 'b'], []), 'reference.no_points'),
        ((['a', 'a'], [_point([1, 2])]), 'reference.duplicate_name'),
        ((['a', 'z'], [_point([1, 2])]), 'reference.unknown_name'),
        ((['a'], [_point([1])]), 'reference.missing_joints'),
        ((['a', 'b'], [_point([1])]), 'reference.length_mismatch'),
        ((['a', 'b'], [_point([1, 2], [0, 0], [0])]), 'reference.length_mismatch'),
        ((['a', 'b'], [_point([1, NAN])]), 'reference.non_finite'),
    ]
    for (names, points), reason in cases:
        with pytest.raises(Rejected) as exc:
            validate_reference(names, points, ['a', 'b'])
        assert exc.value.reason == reason


def test_wrench_frame_and_finiteness():
    f, t = validate_wrench((1, 2, 3), (4, 5, 6), '', 'tool')
    np.testing.assert_array_equal(np.r_[f, t], [1, 2, 3, 4, 5, 6])
    validate_wrench((1, 2, 3), (4, 5, 6), 'tool', 'tool')
    with pytest.raises(Rejected, match='wrong_frame'):
        validate_wrench((1, 2, 3), (4, 5, 6), 'base_link', 'tool')
    with pytest.raises(Rejected, match='non_finite'):
        validate_wrench((1, NAN, 3), (4, 5, 6), '', 'tool')


# ----------------------------------------------------------------------------- outputs
def test_outputs_equal_library_and_closed_form(logic, rr):
    q, qd, qdd = [0.3, -0.8], [1.2, 0.4], [0.5, -1.5]
    logic.on_accelerations(qdd, now=0.0)
    out = logic.on_joint_state(['joint2', 'joint1'], [q[1], q[0]], [qd[1], qd[0]], 1.0, now=0.1)
    np.testing.assert_allclose(
        out.tau, dynamics.inverse_dynamics(rr, q, qd, qdd), rtol=0, atol=1e-13
    )
    np.testing.assert_allclose(out.tau, closed_tau(q, qd, qdd), rtol=0, atol=1e-9)
    np.testing.assert_allclose(out.gravity, dynamics.gravity_torques(rr, q), rtol=0, atol=1e-13)
    np.testing.assert_allclose(out.mass_matrix, dynamics.mass_matrix(rr, q), rtol=0, atol=1e-13)
    assert out.mode == 'measured' and out.contact == 'parameters'
    # desired accelerations expire after state_timeout
    out = logic.on_joint_state(['joint1', 'joint2'], q, qd, 1.1, now=0.6)
    np.testing.assert_allclose(
        out.tau, dynamics.inverse_dynamics(rr, q, qd, [0, 0]), rtol=0, atol=1e-13
    )


def test_reference_mode_and_contact(logic, rr):
    logic.on_joint_state(['joint1', 'joint2'], [0.0, 0.0], [0.0, 0.0], 0.0, now=0.0)
    logic.on_reference(['joint1', 'joint2'], [_point([1.0, 0.5], [0.1, 0.2], [0.3, 0.4])], now=0.0)
    logic.on_wrench((1.0, 2.0, 0.0), (0.0, 0.0, 0.3), '', 0.0, now=0.0)
    out = logic.on_joint_state(['joint1', 'joint2'], [0.2, 0.1], [0.0, 0.0], 0.0, now=0.1)
    c = ((1.0, 2.0, 0.0), (0.0, 0.0, 0.3))
    np.testing.assert_allclose(
        out.tau,
        dynamics.inverse_dynamics(rr, [1.0, 0.5], [0.1, 0.2], [0.3, 0.4], contact=c),
        rtol=0,
        atol=1e-13,
    )
    np.testing.assert_allclose(
        out.gravity, dynamics.gravity_torques(rr, [0.2, 0.1]), rtol=0, atol=1e-13
    )
    assert out.mode == 'reference' and out.contact == 'topic'


def test_stale_state_publishes_nothing_and_recovers(logic):
    assert logic.on_joint_state(['joint1', 'joint2'], [0.0, 0.0], [], 0.0, now=0.0) is not None
    assert logic.on_joint_state(['joint1'], [0.1], [], 0.0, now=1.0) is None  # joint2 stale
    diag = {n: (lvl, msg) for n, lvl, msg, _ in logic.diagnostics(now=1.0)}
    assert diag['input'][0] == ERROR and 'joint2' in diag['input'][1]
    assert logic.on_joint_state(['joint2'], [0.1], [], 0.0, now=1.1) is not None  # recovered
    assert {n: lvl for n, lvl, _, _ in logic.diagnostics(now=1.1)}['input'] == OK


def test_rejections_counted_by_reason(logic):
    for _ in range(3):
        with pytest.raises(Rejected):
            logic.on_joint_state(['joint1', 'joint2'], [NAN, 0.0], [], 0.0, now=0.0)
    with pytest.raises(Rejected):
        logic.on_accelerations([1.0], now=0.0)
    with pytest.raises(Rejected):
        logic.on_wrench((0, 0, 0), (0, 0, 0), 'world', 0.0, now=0.0)
    assert logic.rejections == {
        'joint_states.non_finite': 3,
        'desired_accelerations.wrong_length': 1,
        'contact_wrench.wrong_frame': 1,
    }
    values = {n: v for n, _, _, v in logic.diagnostics(now=0.0)}['input']
    assert values['rejected.joint_states.non_finite'] == '3' and values['rejected.total'] == '5'
    assert 'joint1' in values['last_rejection.joint_states.non_finite']


def test_rate_limiter():
    r = RateLimiter(1.0)
    assert r.allow('x', 0.0) == (True, 0)
    assert r.allow('x', 0.5) == (False, 0)
    assert r.allow('y', 0.5) == (True, 0)
    assert r.allow('x', 0.6) == (False, 0)
    assert r.allow('x', 1.1) == (True, 2)


def test_mass_matrix_stats_and_diagnostics(logic, rr):
    q = [0.4, 1.0]
    logic.on_joint_state(['joint1', 'joint2'], q, [], 0.0, now=0.0)
    m = dynamics.mass_matrix(rr, q)
    s = mass_matrix_stats(m)
    assert s.positive_definite and s.condition_number == pytest.approx(
        np.linalg.cond(m), rel=1e-12
    )
    d = {n: (lvl, msg, v) for n, lvl, msg, v in logic.diagnostics(now=0.0)}
    assert d['mass_matrix'][2]['positive_definite'] == 'True'
    assert float(d['mass_matrix'][2]['condition_number']) == pytest.approx(
        np.linalg.cond(m), rel=1e-5
    )
    assert d['model'][2]['dof'] == '2' and float(d['model'][2]['total_mass_kg']) == pytest.approx(
        3.5
    )
    assert not mass_matrix_stats(np.diag([1.0, -1.0])).positive_definite


@pytest.mark.parametrize('with_effort', [False, True])
def test_effort_limit_exceedance(with_effort):
    """Counts and running maxima of |τ| / limit; with effort, from the observer's step."""
    lg = InverseDynamicsLogic(flatten(load_params_file(CONFIG_DIR / 'panda.yaml')))
    model = lg.model
    effort = [1.0] * 7 if with_effort else ()
    q = np.zeros(7)
    big = np.zeros(7)
    big[4] = 1000.0  # joint 5 (12 N·m limit) accelerating hard
    lg.on_accelerations(big, now=0.0)
    out = lg.on_joint_state(model.joint_names, q, [], 0.0, now=0.0)
    assert abs(out.tau[4]) > 12.0
    lvl, msg, v = {n: (a, b, c) for n, a, b, c in lg.diagnostics(now=0.0)}['effort_limits']
    assert lvl == WARN and 'panda_joint5' in msg and v['panda_joint5.exceeded'] == '1'
    # over many states: the counts and the running maximum of |τ| / limit, as numpy has them
    rng = np.random.default_rng(3)
    limits = model.effort_limits
    counts, peak = (np.abs(out.tau) > limits).astype(int), np.abs(out.tau) / limits
    for k in range(1, 60):
        lg.on_accelerations(rng.normal(0.0, 400.0, 7), now=0.0)
        q = rng.uniform(-2, 2, 7)
        # with velocity: a sample without it never feeds the observer (doc/effort.md)
        qd = np.zeros(7)
        tau = lg.on_joint_state(model.joint_names, q, qd, 1e-3 * k, 0.0, effort=effort).tau
        counts += np.abs(tau) > limits
        peak = np.maximum(peak, np.abs(tau) / limits)
    assert (lg.effort.terms is not None and lg.effort.terms[3] is not None) == with_effort
    np.testing.assert_array_equal(lg.exceed_counts, counts)
    np.testing.assert_allclose(lg.max_effort_ratio, peak, rtol=1e-15, atol=0)
    assert 0 < counts.sum() < 59 * 7


# ----------------------------------------------------------------------------- parameters
def test_parameter_set_builds_new_model_atomically(logic, rr):
    q = [0.5, 0.5]
    before = logic.on_joint_state(['joint1', 'joint2'], q, [], 0.0, now=0.0).tau
    old_model = logic.model
    p = logic.propose(
        {'payload.mass': 1.0, 'payload.com': [0.1, 0.0, 0.0], 'friction.viscous': [0.3, 0.3]}
    )
    assert logic.model is old_model  # nothing changed before apply
    logic.apply(p)
    expect = rr.with_payload(1.0, [0.1, 0.0, 0.0]).with_friction(viscous=[0.3, 0.3])
    out = logic.on_joint_state(['joint1', 'joint2'], q, [0.2, 0.2], 0.0, now=0.1).tau
    np.testing.assert_allclose(
        out, dynamics.inverse_dynamics(expect, q, [0.2, 0.2], [0, 0]), rtol=0, atol=1e-13
    )
    assert not np.allclose(before, out)


@pytest.mark.parametrize(
    'changes, key',
    [
        ({'robot.joint1.mass': 1.0}, 'robot.joint1.mass'),
        ({'payload.mass': -2.0}, 'payload.mass'),
        ({'payload.mass': 1.0, 'payload.inertia': [1, 1, 1, 2, 0, 0]}, 'payload.inertia'),
        ({'friction.viscous': [0.1]}, 'friction.viscous'),
        ({'friction.static': [0.1, -0.1]}, 'friction.static'),
        ({'contact.force': [1.0, NAN, 0.0]}, 'contact.force'),
        ({'friction.nope': 1.0}, 'friction.nope'),
        ({'state_timeout': 0.0}, 'state_timeout'),
        ({'mass_matrix_decimation': 0}, 'mass_matrix_decimation'),
        ({'joint_states_qos': 'reliable'}, 'joint_states_qos'),
        ({'typo_setting': True}, 'typo_setting'),
    ],
)
def test_rejected_parameter_set_changes_nothing(logic, changes, key):
    q = [0.7, -0.2]
    before = logic.on_joint_state(['joint1', 'joint2'], q, [0.1, 0.1], 0.0, now=0.0).tau
    model, settings, flat = logic.model, logic.settings, dict(logic.flat)
    with pytest.raises(ModelError) as exc:
        logic.propose(changes)
    assert exc.value.key == key or key in str(exc.value)
    assert logic.model is model and logic.settings is settings and logic.flat == flat
    after = logic.on_joint_state(['joint1', 'joint2'], q, [0.1, 0.1], 0.0, now=0.1).tau
    assert after.tobytes() == before.tobytes()


def test_structure_writable_when_unconfigured(logic):
    p = logic.propose({'robot.joint1.mass': 4.0}, structure_writable=True)
    assert p.model.joints[0].mass == 4.0


def test_settings_parsing():
    s = settings_from_parameters(
        {
            'state_timeout': 2,
            'robot.source': 'urdf',
            'robot.tip_link': 'tool0',
            'robot.locked_joints.finger': 0.01,
        }
    )
    assert s.state_timeout == 2.0 and s.effective_contact_frame == 'tool0'
    assert dict(s.locked_joints) == {'finger': 0.01}
    with pytest.raises(ModelError, match='robot.source'):
        settings_from_parameters({'robot.source': 'sdf'})
    with pytest.raises(ModelError, match='publish_feedforward'):
        settings_from_parameters({'publish_feedforward': 'yes'})


def test_default_robot_is_panda():
    flat, path = default_robot_parameters()
    assert path.endswith('panda.yaml')
    assert build_model(flat).dof == 7


# ----------------------------------------------------------------------------- urdf source
RR_URDF = """<robot name="rr">
  <link name="base"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit effort="50" lower="-3" upper="3" velocity="2"/></joint>
  <link name="link1"><inertial><origin xyz="1 0 0"/><mass value="2.0"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="1 0 0"/>
    <axis xyz="0 0 1"/><limit effort="20" lower="-3" upper="3" velocity="2"/></joint>
  <link name="link2"><inertial><origin xyz="0.8 0 0"/><mass value="1.5"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
</robot>"""  # noqa: E501 (URDF elements kept on one line)


def _urdf_flat(**extra):
    flat = {
        'robot.source': 'urdf',
        'robot.root_link': 'base',
        'robot.tip_link': 'link2',
        'robot.gravity': [0.0, -9.81, 0.0],
    }
    flat.update(extra)
    return flat


def test_urdf_source_waits_then_builds_and_keeps_model_on_bad_description():
    pytest.importorskip('urdf_parser_py')
    lg = InverseDynamicsLogic(_urdf_flat())
    assert lg.model is None
    assert lg.on_joint_state(['joint1'], [0.0], [], 0.0, now=0.0) is None
    assert {n: lvl for n, lvl, _, _ in lg.diagnostics(0.0)}['model'] == ERROR
    lg.on_description(RR_URDF)
    q, qd = [0.3, 0.6], [0.2, -0.4]
    out = lg.on_joint_state(['joint1', 'joint2'], q, qd, 0.0, now=0.1)
    np.testing.assert_allclose(out.tau, closed_tau(q, qd, [0, 0]), rtol=0, atol=1e-9)
    model = lg.model
    with pytest.raises(Rejected, match='robot_description.invalid'):
        lg.on_description("<robot name='x'><link name='base'/></robot>")
    assert lg.model is model and lg.rejections['robot_description.invalid'] == 1
    # explicit friction/payload parameters override the URDF's
    p = lg.propose({'friction.viscous': [1.0, 2.0], 'payload.mass': 0.5})
    lg.apply(p)
    expect = model.with_friction(viscous=[1.0, 2.0]).with_payload(0.5)
    out = lg.on_joint_state(['joint1', 'joint2'], q, qd, 0.0, now=0.2)
    np.testing.assert_allclose(
        out.tau, dynamics.inverse_dynamics(expect, q, qd, [0, 0]), rtol=0, atol=1e-12
    )


def test_urdf_source_requires_links():
    with pytest.raises(ModelError, match='robot.tip_link'):
        build_model(
            {'robot.source': 'urdf', 'robot.root_link': 'base', 'robot_description': RR_URDF}
        )


def test_mass_matrix_decimation():
    lg = InverseDynamicsLogic(flat_of(mass_matrix_decimation=3))
    got = [
        lg.on_joint_state(['joint1', 'joint2'], [0.1 * k, 0.2], [], 0.0, now=0.01 * k).mass_matrix
        is not None
        for k in range(7)
    ]
    assert got == [True, False, False, True, False, False, True]


def test_trajectory_demo_is_smooth_and_consistent():
    from newton_euler_ros.configs import config_path
    from newton_euler_ros.node.ros.trajectory_demo import PANDA_READY
    from newton_euler_ros.node.ros.trajectory_demo import Trajectory

    model = RobotModel.from_yaml(config_path('panda'))
    tr = Trajectory(model)
    h = 1e-5
    for t in (0.0, 0.37, 2.1):
        q, qd, qdd = tr.at(t)
        qp, qdp, _ = tr.at(t + h)
        qm, qdm, _ = tr.at(t - h)
        np.testing.assert_allclose((qp - qm) / (2 * h), qd, rtol=0, atol=1e-6)
        np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, rtol=0, atol=1e-6)
        assert np.all(np.abs(q - np.array(PANDA_READY)) <= 0.4 + 1e-12)


def test_effort_of_whole_and_split_messages_is_taken_once_per_set():
    """Effort is new once every joint has one since the last take, in any mix of messages."""
    m = JointStateMerger(['a', 'b'])

    def send(names, effort, now):
        m.update(names, [0.0] * len(names), [], now, now, math.inf, effort)

    send(['a', 'b'], [1.0, 2.0], 1.0)
    np.testing.assert_array_equal(m.take_effort(1.0, 0.5), [1.0, 2.0])
    assert m.take_effort(1.0, 0.5) is None  # taken
    send(['a'], [3.0], 1.1)
    assert m.take_effort(1.1, 0.5) is None  # b has no new one
    send(['b'], [4.0], 1.2)
    np.testing.assert_array_equal(m.take_effort(1.2, 0.5), [3.0, 4.0])
    send(['b', 'a'], [6.0, 5.0], 1.3)  # whole, not taken: both joints count as new
    send(['a'], [7.0], 1.4)
    np.testing.assert_array_equal(m.take_effort(1.4, 0.5), [7.0, 6.0])
    send(['a', 'b'], [8.0, 9.0], 2.0)
    send(['b'], [10.0], 2.6)  # a's effort of 2.0 is older than the timeout
    assert m.take_effort(2.6, 0.5) is None
    send(['a'], [11.0], 2.7)  # every joint needs a new one again: b's of 2.6 was taken
    assert m.take_effort(2.7, 0.5) is None
    send(['a', 'b'], [12.0, 13.0], 2.8)
    first = m.take_effort(2.8, 0.5)
    send(['a', 'b'], [14.0, 15.0], 2.9)  # the array taken before is not overwritten
    np.testing.assert_array_equal(first, [12.0, 13.0])
    np.testing.assert_array_equal(m.take_effort(2.9, 0.5), [14.0, 15.0])
