"""
The node's logic on a kinematic tree (``robot.tip_links``), without ROS.

Two 7-joint arms on a prismatic torso lift (``test/urdf/tree_torso.urdf``): every output
covers all 15 joints and equals the library's; contact wrenches, payloads and the observer's
external wrench per tip; bad tip names rejected with the parameter or reason named.
"""

from __future__ import annotations

from helpers import ROOT
from newton_euler_ros import _backend
from newton_euler_ros import dynamics
from newton_euler_ros.model import ModelError
from newton_euler_ros.model import RobotModel
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.node import Rejected
from newton_euler_ros.parameters import model_from_node_parameters
import numpy as np
import pytest

TIPS = ['left_tool', 'right_tool']
TREE_URDF = (ROOT / 'test' / 'urdf' / 'tree_torso.urdf').read_text()


def tree_flat(**extra):
    flat = {
        'robot.source': 'urdf',
        'robot.root_link': 'base_link',
        'robot.tip_links': TIPS,
        'robot_description': TREE_URDF,
    }
    flat.update(extra)
    return flat


@pytest.fixture(scope='module')
def tree():
    return RobotModel.from_urdf(TREE_URDF, 'base_link', TIPS)


def _use(backend, monkeypatch):
    """Serve the node's logic on the plain path (no compiled kernels) for ``'plain'``."""
    if backend == 'plain':
        monkeypatch.setattr(_backend, 'compiled', lambda: None)


def _state(model, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, model.dof), rng.uniform(-1.0, 1.0, model.dof)


def test_outputs_cover_every_joint_of_the_tree(tree):
    lg = InverseDynamicsLogic(tree_flat(publish_mass_matrix=True))
    assert lg.model.joint_names == tree.joint_names and lg.model.tips == tuple(TIPS)
    q, qd = _state(tree)
    names = list(tree.joint_names)[::-1]  # by name, in any order
    out = lg.on_joint_state(names, q[::-1], qd[::-1], 0.0, now=0.0)
    zero = np.zeros(tree.dof)
    np.testing.assert_allclose(out.tau, dynamics.inverse_dynamics(tree, q, qd, zero), atol=1e-12)
    np.testing.assert_allclose(out.gravity, dynamics.gravity_torques(tree, q), atol=1e-12)
    np.testing.assert_allclose(out.mass_matrix, dynamics.mass_matrix(tree, q), atol=1e-12)
    values = {n: v for n, _, _, v in lg.diagnostics(0.0)}['model']
    assert values['tips'] == 'left_tool,right_tool' and values['dof'] == '15'


def test_command_joints_pick_a_subset_of_the_tree():
    lg = InverseDynamicsLogic(tree_flat(command_joints=['right_joint2', 'torso_lift']))
    q, qd = _state(lg.model)
    out = lg.on_joint_state(list(lg.model.joint_names), q, qd, 0.0, now=0.0)
    i = [lg.model.index('right_joint2'), lg.model.index('torso_lift')]
    np.testing.assert_array_equal(lg.command(out.tau), out.tau[i])


def test_tip_link_and_one_element_tip_links_give_the_same_chain():
    one = model_from_node_parameters(tree_flat(**{'robot.tip_links': ['right_tool']}))
    chain = model_from_node_parameters(
        tree_flat(**{'robot.tip_links': [], 'robot.tip_link': 'right_tool'})
    )
    assert not one.is_tree and one.joint_names == chain.joint_names
    np.testing.assert_array_equal(one.kernel_data(), chain.kernel_data())


@pytest.mark.parametrize('changes, key', [
    ({'robot.tip_link': 'left_tool'}, 'robot.tip_links'),  # both set
    ({'robot.tip_links': ['left_tool', '']}, 'robot.tip_links'),
    ({'robot.tip_links': ['left_tool', 'no_such_link']}, 'robot.tip_link'),
    ({'payload.mass': 1.0}, 'payload.link'),  # a payload on a tree names its tip
    ({'payload.mass': 1.0, 'payload.link': 'head'}, 'payload.link'),
])
def test_bad_tip_parameters_are_refused_naming_the_parameter(changes, key):
    with pytest.raises(ModelError) as exc:
        InverseDynamicsLogic(tree_flat(**changes))
    assert exc.value.key == key


def test_payload_link_puts_the_payload_on_that_tip(tree):
    lg = InverseDynamicsLogic(tree_flat(**{'payload.mass': 1.5, 'payload.link': 'right_tool'}))
    expect = tree.with_payload(1.5, tip='right_tool')
    q, qd = _state(tree, 1)
    out = lg.on_joint_state(list(tree.joint_names), q, qd, 0.0, now=0.0)
    np.testing.assert_allclose(out.gravity, dynamics.gravity_torques(expect, q), atol=1e-12)
    assert not np.allclose(out.gravity, dynamics.gravity_torques(tree, q))
    with pytest.raises(ModelError, match='payload.link'):
        lg.propose({'payload.link': 'torso'})


def test_contact_wrench_per_tip_from_the_frame_id(tree):
    lg = InverseDynamicsLogic(tree_flat(state_timeout=0.5))
    q, qd = _state(tree, 2)
    names = list(tree.joint_names)
    right = (np.array([1.0, -2.0, 3.0]), np.array([0.1, 0.2, -0.3]))
    left = (np.array([0.0, 4.0, 0.0]), np.zeros(3))
    lg.on_wrench(*right, 'right_tool', 0.0, now=0.0)
    out = lg.on_joint_state(names, q, qd, 0.0, now=0.01)
    zero = np.zeros(tree.dof)
    expect = dynamics.inverse_dynamics(tree, q, qd, zero, contact={'right_tool': right})
    np.testing.assert_allclose(out.tau, expect, atol=1e-12)
    assert out.contact == 'topic'
    lg.on_wrench(*left, 'left_tool', 0.0, now=0.02)  # both tips now
    out = lg.on_joint_state(names, q, qd, 0.0, now=0.03)
    both = {'right_tool': right, 'left_tool': left}
    np.testing.assert_allclose(
        out.tau, dynamics.inverse_dynamics(tree, q, qd, zero, contact=both), atol=1e-12
    )
    out = lg.on_joint_state(names, q, qd, 0.0, now=0.6)  # both stale: no contact
    np.testing.assert_allclose(out.tau, dynamics.inverse_dynamics(tree, q, qd, zero), atol=1e-12)
    for frame in ('', 'torso', 'tool'):  # a tree's wrench names its tip
        with pytest.raises(Rejected, match='contact_wrench.wrong_frame') as exc:
            lg.on_wrench(*left, frame, 0.0, now=0.7)
        assert "'left_tool'" in exc.value.detail and "'right_tool'" in exc.value.detail
    assert lg.rejections['contact_wrench.wrong_frame'] == 3


def test_stamps_go_back_per_tip_only(tree):
    lg = InverseDynamicsLogic(tree_flat())
    w = (np.ones(3), np.zeros(3))
    lg.on_wrench(*w, 'right_tool', 5.0, now=0.0)
    lg.on_wrench(*w, 'left_tool', 4.0, now=0.01)  # another tip: its own stamps
    with pytest.raises(Rejected, match='contact_wrench.stamp_backwards'):
        lg.on_wrench(*w, 'left_tool', 3.0, now=0.02)


@pytest.mark.parametrize('backend', ['compiled', 'plain'])
@pytest.mark.parametrize('damping', [0.0, 1e-3])
def test_observer_estimates_the_wrench_of_each_tip(tree, damping, backend, monkeypatch):
    _use(backend, monkeypatch)
    lg = InverseDynamicsLogic(tree_flat(**{
        'external_torque.enabled': True, 'external_torque.damping': damping,
    }))
    q, _ = _state(tree, 3)
    force = {'left_tool': np.array([2.0, -1.0, 4.0, 0.2, -0.1, 0.3]),
             'right_tool': np.array([-3.0, 0.5, 1.0, 0.0, 0.4, -0.2])}
    effort = dynamics.gravity_torques(tree, q) + sum(
        dynamics.jacobian(tree, q, frame='tool', tip=tip).T @ f for tip, f in force.items()
    )  # the robot pushes with F at each tip: τ = G + Σ J_tᵀ F_t
    names, still = list(tree.joint_names), np.zeros(tree.dof)
    for k in range(40):
        lg.on_joint_state(names, q, still, 0.0, now=0.01 * k, effort=effort)
    est = lg.effort_estimate
    assert est is not None and est.wrench.shape == (12,)
    tol = 1e-6 if damping == 0.0 else 2e-2
    np.testing.assert_allclose(est.wrench[:6], force['left_tool'], atol=tol)
    np.testing.assert_allclose(est.wrench[6:], force['right_tool'], atol=tol)


@pytest.mark.parametrize('backend', ['compiled', 'plain'])
def test_payload_estimate_per_tip(tree, backend, monkeypatch):
    from newton_euler_ros.identification.payload import PayloadError

    _use(backend, monkeypatch)

    held = tree.with_payload(2.0, com=(0.01, 0.02, 0.05), tip='left_tool')
    lg = InverseDynamicsLogic(tree_flat(**{
        'external_torque.enabled': True, 'payload_estimation.window': 100.0,
    }))
    names, rng = list(tree.joint_names), np.random.default_rng(4)
    for k in range(12):  # static poses: many tool orientations
        q = rng.uniform(-1.5, 1.5, tree.dof)
        for j in range(3):
            t = 0.01 * (3 * k + j)
            lg.on_joint_state(names, q, np.zeros(tree.dof), 0.0, now=t,
                              effort=dynamics.gravity_torques(held, q))
    with pytest.raises(PayloadError, match='payload.link'):
        lg.effort.estimate_payload('')
    est = lg.effort.estimate_payload('left_tool')
    assert est.mass == pytest.approx(2.0, abs=1e-6)
    np.testing.assert_allclose(est.com, [0.01, 0.02, 0.05], atol=1e-6)


def test_a_wrist_ft_sensor_on_a_tree_is_refused_naming_the_parameter():
    with pytest.raises(ModelError, match='ft_sensor.enabled'):
        InverseDynamicsLogic(tree_flat(**{'ft_sensor.enabled': True}))


@pytest.mark.parametrize('backend', ['compiled', 'plain'])
def test_a_base_imu_moves_the_base_of_every_joint_of_the_tree(tree, backend, monkeypatch):
    """The compiled base entry reads a tree's tips, not its pack's ext rows, as tool rows."""
    _use(backend, monkeypatch)
    lg = InverseDynamicsLogic(tree_flat(**{'base_imu.enabled': True, 'state_timeout': 0.5}))
    omega, alpha, a0 = np.array([0.3, -0.5, 0.8]), np.array([1.5, 0.7, -2.0]), np.zeros(3)
    gravity = np.array([0.0, 0.0, -9.81])
    for t in np.arange(0.47, 0.5005, 0.001):  # the IMU at the root origin, its axes the root's
        lg.on_imu(a0 - gravity, omega + alpha * t, 100.0 + t, 1.0)
    q, qd = _state(tree, seed=3)
    out = lg.on_joint_state(list(tree.joint_names), list(q), list(qd), 0.0, now=1.0)
    base = (omega + alpha * 0.5, alpha, a0)
    zero = np.zeros(tree.dof)
    expect = dynamics.inverse_dynamics(tree, q, qd, zero, base=base)
    np.testing.assert_allclose(out.tau, expect, rtol=0, atol=1e-9)
    held = dynamics.inverse_dynamics(tree, q, zero, zero, base=base, friction=False)
    np.testing.assert_allclose(out.gravity, held, rtol=0, atol=1e-9)
    assert np.max(np.abs(out.tau - dynamics.inverse_dynamics(tree, q, qd, zero))) > 0.1


@pytest.mark.parametrize('tip, topic', [
    ('left_tool', '~/external_wrench/left_tool'),
    ('left-tool.1', '~/external_wrench/left_tool_1'),
    ('9tool', '~/external_wrench/tip_9tool'),
])
def test_each_tip_has_a_valid_topic_of_bounded_length(tip, topic):
    from newton_euler_ros.node.ros.effort_io import tip_topic
    from rclpy.validate_topic_name import validate_topic_name

    assert tip_topic(tip) == topic
    long_name = tip_topic('l' * 1000)
    validate_topic_name(long_name)
    assert len(long_name) < 130
