"""
Test the node logic under attack, without ROS.

The node logic under attack, without ROS: a changed joint count, inputs whose checks must
stay linear, future stamps, absurd but finite values, bounded caches and clipped details.
"""

from __future__ import annotations

import warnings

from helpers import CONFIG_DIR
from helpers import load
from helpers.urdfs import planar_chain
from helpers.urdfs import with_disconnected_chain
from newton_euler_ros import dynamics
from newton_euler_ros.model import ModelError
from newton_euler_ros.model import RobotModel
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.node import JointStateMerger
from newton_euler_ros.node import Rejected
from newton_euler_ros.node import REJECTION_REASONS
from newton_euler_ros.node import validate_reference
from newton_euler_ros.node.inputs import LISTED_NAMES
from newton_euler_ros.node.inputs import PLAN_CACHE_BYTES
from newton_euler_ros.node.inputs import SEARCHED_JOINTS
from newton_euler_ros.node.logic import output_bound
from newton_euler_ros.node.report import clip
from newton_euler_ros.node.report import clip_items
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
from newton_euler_ros.urdf import parse_urdf
from newton_euler_ros.urdf_tree import UrdfTree
import numpy as np
import pytest

GRAVITY = [0.0, -9.81, 0.0]


def chain_flat(**extra):
    flat = {
        'robot.source': 'urdf',
        'robot.root_link': 'base',
        'robot.tip_link': 'tip',
        'robot.gravity': GRAVITY,
        'state_timeout': 0.5,
    }
    flat.update(extra)
    return flat


def chain_model(n):
    return RobotModel.from_urdf(planar_chain(n), 'base', 'tip', gravity=GRAVITY)


def names(n):
    return [f'joint{i}' for i in range(1, n + 1)]


def run_state(lg, n, now, q0=0.3):
    q, qd = q0 + 0.1 * np.arange(n), 0.2 - 0.05 * np.arange(n)
    return q, qd, lg.on_joint_state(names(n), q, qd, 0.0, now=now)


# ------------------------------------------------------------------ 1: another joint count
@pytest.mark.parametrize('old, new', [(2, 3), (3, 2)])
@pytest.mark.parametrize('route', ['topic', 'parameter'])
def test_description_with_another_joint_count_is_applied_completely(old, new, route):
    pytest.importorskip('urdf_parser_py')
    lg = InverseDynamicsLogic(chain_flat(), description=planar_chain(old))
    lg.on_accelerations([1.0] * old, now=0.0)
    assert run_state(lg, old, 0.1)[2] is not None
    lg.diagnostics(0.1)
    if route == 'topic':
        lg.on_description(planar_chain(new))
    else:
        lg.apply(lg.propose({'robot_description': planar_chain(new)}))
    assert lg.model.dof == new and lg.merger.names == tuple(names(new))
    assert lg.last is None and lg.accel is None and lg.last_mass_stats is None
    assert lg.exceed_counts.shape == lg.max_effort_ratio.shape == (new,)
    diag = {name: values for name, _, _, values in lg.diagnostics(0.15)}  # raised IndexError
    assert diag['model']['dof'] == str(new)
    if new > old:  # a state of the old joints only does not complete the new model's state
        assert lg.on_joint_state(names(old), [0.0] * old, [], 0.0, 0.2) is None
    q, qd, out = run_state(lg, new, 0.3)
    expect = dynamics.inverse_dynamics(chain_model(new), q, qd, np.zeros(new))
    np.testing.assert_allclose(out.tau, expect, rtol=0, atol=1e-12)
    diag = {name: values for name, _, _, values in lg.diagnostics(0.35)}
    assert f'joint{new}.limit' in diag['effort_limits']
    assert f'joint{max(old, new)}.limit' in diag['effort_limits'] or new < old


@pytest.mark.parametrize('route', ['topic', 'parameter'])
def test_description_that_no_longer_fits_the_friction_lists_is_rejected(route):
    pytest.importorskip('urdf_parser_py')
    flat = chain_flat(**{'friction.viscous': [0.5, 0.25]})
    lg = InverseDynamicsLogic(flat, description=planar_chain(2))
    q, qd, before = run_state(lg, 2, 0.1)
    model = lg.model
    if route == 'topic':
        with pytest.raises(Rejected, match='friction.viscous: expected 3 values') as info:
            lg.on_description(planar_chain(3))
        assert info.value.reason == 'robot_description.invalid'
    else:
        with pytest.raises(ModelError) as info:
            lg.propose({'robot_description': planar_chain(3)})
        assert info.value.key == 'friction.viscous'
    assert lg.model is model and lg.merger.names == ('joint1', 'joint2')
    lg.diagnostics(0.15)
    _, _, after = run_state(lg, 2, 0.2)
    np.testing.assert_array_equal(after.tau, before.tau)


# ------------------------------------------------------------------ 2: linear input checks
class CountedName(str):
    """A joint name counting its == comparisons (a hash lookup makes ~1, a scan makes n)."""

    compared = [0]

    def __eq__(self, other):
        CountedName.compared[0] += 1
        return str.__eq__(self, other)

    __hash__ = str.__hash__


def counted_names(n: int) -> list:
    """``n`` names of other joints, one of them twice (an equal, not the same, object)."""
    out = [CountedName(f'unknown_{k}') for k in range(n)]
    return out + [CountedName('unknown_7')]


@pytest.mark.parametrize('n', [3000, LISTED_NAMES + 1000])
def test_joint_state_name_checks_are_linear(n):
    """A repeated model joint is rejected, naming it; repeats of other names are ignored."""
    merger = JointStateMerger(['joint1', 'joint2'])
    big = counted_names(n)
    twice = [CountedName('joint1')] + big + [CountedName('joint1')]
    CountedName.compared[0] = 0
    with pytest.raises(Rejected, match='duplicate_name') as info:
        merger.update(twice, [0.0] * len(twice), [], 0.0, now=0.0)
    assert f"['joint1'] given twice (of {n + 3} names)" in info.value.detail
    once = big + [CountedName('joint2')]
    merger.update(once, np.arange(len(once), dtype=float), [], 0.0, now=0.0)
    assert merger.q[1] == len(once) - 1 and not merger.seen[0]
    # counting every name's occurrences (the check before) compared n^2 = 9e6 times
    assert CountedName.compared[0] < 10 * n


@pytest.mark.parametrize('n', [3000, LISTED_NAMES + 1000])
def test_reference_name_checks_cost_the_model_size(n):
    """More names than the model's joints: rejected from the first dof + 1 names."""
    model = ['joint1', 'joint2']
    point = type('Point', (), {'positions': [0.0] * (n + 1)})()
    CountedName.compared[0] = 0
    with pytest.raises(Rejected, match='reference.unknown_name') as info:
        validate_reference(counted_names(n), [point], model)
    assert f"['unknown_0', 'unknown_1', 'unknown_2'] not in the model ({n + 1} names for 2" in (
        info.value.detail
    )
    repeats = [CountedName('joint2')] + [CountedName('joint1')] * n
    with pytest.raises(Rejected, match='reference.duplicate_name') as info:
        validate_reference(repeats, [point], model)
    assert f"['joint1'] given twice ({n + 1} names for 2 joints)" in info.value.detail
    assert CountedName.compared[0] < 20


def test_a_long_serialized_reference_is_judged_without_deserialising_it():
    """The node reads dof + 1 names of a longer ``~/reference`` from its bytes, no more."""
    serialization = pytest.importorskip('rclpy.serialization')
    from trajectory_msgs.msg import JointTrajectory

    lg = rr_logic()
    raw = serialization.serialize_message(
        JointTrajectory(joint_names=[f'x{k}' for k in range(100_000)])
    )
    deserialized = []
    with pytest.raises(Rejected, match='reference.unknown_name') as info:
        lg.on_serialized_reference(raw, deserialized.append, 0.0)
    assert not deserialized and "['x0', 'x1', 'x2'] not in the model (100000 names for 2" in (
        info.value.detail
    )
    assert lg.rejections == {'reference.unknown_name': 1}


@pytest.mark.parametrize('other', ['other', 'x\0joint1\0'])  # a NUL: the join is not used
@pytest.mark.parametrize('dof', [3, SEARCHED_JOINTS + 1])  # more joints: the dict is
@pytest.mark.parametrize('n', [10, LISTED_NAMES + 10])
def test_long_name_lists_map_the_model_joints_as_short_ones_do(n, dof, other):
    """The ways of finding the model joints (a dict; a search in the joined list) agree."""
    names = [f'{other}_{k}' for k in range(n)]
    names[n // 2], names[-1], names[3] = 'joint2', 'joint1', 'joint3'
    names[1] = names[2] = 'repeated, not a model joint'
    values = np.arange(n, dtype=float)
    model = ['joint1', 'joint2', 'joint3'] + [f'extra{k}' for k in range(dof - 3)]
    merger = JointStateMerger(model)
    merger.update(names, values, -values, 1.0, now=0.0)
    np.testing.assert_array_equal(merger.q[:3], [n - 1, n // 2, 3])
    np.testing.assert_array_equal(merger.qd[:3], [1 - n, -(n // 2), -3])
    point = type('Point', (), {'positions': values, 'velocities': [], 'accelerations': []})()
    with pytest.raises(Rejected, match='reference.unknown_name') as info:
        validate_reference(names, [point], model)
    assert repr(f'{other}_0') in info.value.detail
    names[7] = 'joint2'
    with pytest.raises(Rejected, match='duplicate_name') as info:
        merger.update(names, values, -values, 2.0, now=0.0)
    assert f"['joint2'] given twice (of {n} names)" in info.value.detail


class CountingDict(dict):
    lookups = [0]

    def __contains__(self, key):
        CountingDict.lookups[0] += 1
        return dict.__contains__(self, key)


def test_urdf_loop_check_is_linear_and_still_finds_loops():
    pytest.importorskip('urdf_parser_py')
    n = 3000
    tree = UrdfTree(parse_urdf(with_disconnected_chain(planar_chain(2), n))[0])
    tree.parent_joint = CountingDict(tree.parent_joint)
    CountingDict.lookups[0] = 0
    tree._check_no_cycle()
    # walking up from every link anew made n^2 / 2 = 4.5e6 lookups
    assert CountingDict.lookups[0] < 10 * (n + 3)
    # a cycle without a double parent: link1 -> tip -> link1
    loop = planar_chain(2).replace('<joint name="joint1" type="revolute"><parent link="base"/>',
                                   '<joint name="joint1" type="revolute"><parent link="tip"/>')
    with pytest.raises(ModelError, match='closed loop'):
        UrdfTree(parse_urdf(loop)[0])


# ------------------------------------------------------------------ 3: future stamps
def test_future_stamp_rejected_and_never_the_reference():
    lg = rr_logic()
    clock = 1000.0
    with pytest.raises(Rejected) as info:
        lg.on_joint_state(names(2), [0.1, 0.2], [], 2.2e9, now=0.0, clock=clock)  # in 2039
    assert info.value.reason == 'joint_states.stamp_future'
    assert lg.rejections == {'joint_states.stamp_future': 1}
    # the real source, stamped by the clock, is not "backwards" now
    for k in range(3):
        stamp = clock + 0.01 * k
        out = lg.on_joint_state(names(2), [0.1, 0.2], [], stamp, now=0.1 * k, clock=clock)
        assert out is not None
    # within the tolerance (default 1 s) a stamp ahead of the clock is fine
    assert lg.on_joint_state(names(2), [0.1, 0.2], [], clock + 0.9, 0.35, clock=clock) is not None
    lg.apply(lg.propose({'stamp_future_tolerance': 0.5}))
    with pytest.raises(Rejected, match='stamp_future'):
        lg.on_joint_state(names(2), [0.1, 0.2], [], clock + 1.6, 0.4, clock=clock + 1.0)


def test_future_wrench_stamp_rejected_and_never_the_reference():
    lg = rr_logic()
    with pytest.raises(Rejected) as info:
        lg.on_wrench((1.0, 0, 0), (0, 0, 0), '', 2.2e9, now=0.0, clock=50.0)
    assert info.value.reason == 'contact_wrench.stamp_future'
    assert lg.wrench is None
    lg.on_wrench((2.0, 0, 0), (0, 0, 0), '', 50.0, now=0.1, clock=50.0)
    assert lg.wrench[0][0][0] == 2.0


# ------------------------------------------------------------------ 4: absurd but finite values
def rr_logic(**changes):
    flat = flatten(load_params_file(CONFIG_DIR / 'planar_rr.yaml'))
    flat.update(changes)
    return InverseDynamicsLogic(flat)


def test_output_bound_from_effort_limits_or_setting():
    assert output_bound(load('panda'), 0.0) == pytest.approx(1000.0 * 87.0)
    rr = load('planar_rr')
    assert not np.isfinite(rr.effort_limits).any()
    assert output_bound(rr, 0.0) == 1e6
    assert output_bound(rr, 250.0) == 250.0


def test_absurd_wrench_is_implausible_not_published_and_warns_nothing():
    lg = rr_logic()
    lg.on_wrench((1e308, 0.0, 0.0), (0.0, 0.0, 0.0), '', 0.0, now=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter('error')  # a numpy overflow warning would raise here
        with pytest.raises(Rejected) as info:
            lg.on_joint_state(names(2), [0.3, 0.6], [0.0, 0.0], 0.0, now=0.01)
    assert info.value.reason == 'output.implausible'
    assert lg.rejections['output.implausible'] == 1 and lg.last is None and lg.outputs == 0


def test_non_finite_output_is_raised_not_silent():
    lg = rr_logic()
    lg.on_accelerations([1e308, 1e308], now=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        with pytest.raises(Rejected) as info:
            lg.on_joint_state(names(2), [0.3, 0.6], [0.0, 0.0], 0.0, now=0.01)
    assert info.value.reason in ('output.non_finite', 'output.implausible')
    assert lg.last is None


def test_output_limit_setting_bounds_published_torques():
    lg = rr_logic(output_limit=5.0)  # |G| of the RR arm at q = 0 is about 31 N·m
    with pytest.raises(Rejected, match='output.implausible'):
        lg.on_joint_state(names(2), [0.0, 0.0], [], 0.0, now=0.0)
    lg.apply(lg.propose({'output_limit': 0.0}))
    assert lg.on_joint_state(names(2), [0.0, 0.0], [], 0.0, now=0.1) is not None


def test_every_reason_is_known_and_documented():
    for r in ('joint_states.stamp_future', 'contact_wrench.stamp_future', 'output.implausible'):
        assert r in REJECTION_REASONS
    doc = (CONFIG_DIR.parent / 'doc' / 'failure_behaviour.md').read_text()
    for reason in REJECTION_REASONS:
        assert f'| `{reason}` |' in doc, reason


# ------------------------------------------------------------------ 5: bounded caches
def test_plan_cache_bounded_in_bytes():
    merger = JointStateMerger(['joint1', 'joint2'])
    for k in range(64):  # 64 different name lists of 10^4 names each (6.4e5 names)
        big = [f'm{k}_x{i}' for i in range(10_000)] + ['joint1']
        merger.update(big, [0.0] * len(big), [], 0.0, now=0.0)
    cached = sum(len(key) for key in merger._plans)
    assert cached * 90 <= PLAN_CACHE_BYTES  # at most ~11,600 names kept
    np.testing.assert_array_equal(merger.q, [0.0, 0.0])
    # a real source's name list is still cached (the fast path)
    merger.update(names(2), [0.1, 0.2], [], 0.0, now=0.1)
    assert tuple(names(2)) in merger._plans


# ------------------------------------------------------------------ 6: clipped details
def test_details_clipped_with_total_length():
    text = clip('x' * 10**6)
    assert len(text) < 1100 and text.endswith('[1000000 chars]')
    assert clip('short') == 'short'
    shown = clip_items(['y' * 10**6] * 8, 8)
    assert len(shown) < 8 * 260 and '[1000000 chars]' in shown
    merger = JointStateMerger(['joint1'])
    huge = ['n' * 10**6 + str(k) for k in range(8)]
    with pytest.raises(Rejected) as info:
        merger.update(huge, [0.0] * 8, [], 0.0, now=0.0)
    assert info.value.reason == 'joint_states.no_model_joints'
    assert len(info.value.detail) <= 1100 and 'chars]' in info.value.detail


def test_parameter_rejections_rate_limited_per_section():
    keys = {InverseDynamicsLogic.parameter_reason(f'unknown_{k}') for k in range(1000)}
    assert keys == {'parameters.other'}
    assert InverseDynamicsLogic.parameter_reason('friction.viscous') == 'parameters.friction'
    assert InverseDynamicsLogic.parameter_reason('state_timeout') == 'parameters.state_timeout'
