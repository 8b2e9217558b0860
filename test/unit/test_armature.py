"""Armature (reflected rotor inertia): ``τ_i += a_i q̈_i`` and ``M += diag(a)`` everywhere M
appears, the ``armature`` parameter (schema, validation, URDF override, writable at runtime).
"""

from helpers import CONFIG_DIR
from helpers import load
from helpers import SHIPPED
from helpers.reference import random_states
from helpers.strategies import robot_and_state
from helpers.strategies import SETTINGS
from hypothesis import given
from newton_euler_ros import dynamics as dyn
from newton_euler_ros.model import ModelError
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
from newton_euler_ros.parameters import model_from_node_parameters
from newton_euler_ros.parameters import model_from_parameters
import numpy as np
import pytest

RR_URDF = """<robot name="rr">
  <link name="base"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit effort="50" lower="-3" upper="3" velocity="2"/></joint>
  <link name="link1"><inertial><origin xyz="1 0 0"/><mass value="2.0"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="joint2" type="prismatic"><parent link="link1"/><child link="link2"/>
    <origin xyz="1 0 0"/><axis xyz="1 0 0"/>
    <limit effort="20" lower="-1" upper="1" velocity="2"/></joint>
  <link name="link2"><inertial><origin xyz="0.3 0 0"/><mass value="1.5"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
</robot>"""


def _pair(name, seed=0):
    model = load(name)
    armature = np.random.default_rng(seed).uniform(0.05, 0.8, model.dof)
    return model, model.with_armature(armature), armature


@pytest.mark.parametrize('name', SHIPPED)
def test_armature_adds_to_tau_and_mass_matrix_diagonal(name):
    bare, model, a = _pair(name)
    q, qd, qdd = random_states(model, f'armature unit {name}', 10)
    # batch and single calls, the compiled entry point and the general path
    diff = dyn.inverse_dynamics(model, q, qd, qdd) - dyn.inverse_dynamics(bare, q, qd, qdd)
    assert np.max(np.abs(diff - a * qdd)) <= 1e-10
    single = dyn.inverse_dynamics(model, q[0], qd[0], qdd[0])
    bare_single = dyn.inverse_dynamics(bare, q[0], qd[0], qdd[0])
    assert np.max(np.abs(single - bare_single - a * qdd[0])) <= 1e-10
    listed = dyn.inverse_dynamics(model, q[0].tolist(), qd[0], qdd[0])
    assert np.max(np.abs(listed - single)) <= 1e-12
    m_diff = dyn.mass_matrix(model, q) - dyn.mass_matrix(bare, q)
    assert np.max(np.abs(m_diff - np.diag(a))) <= 1e-12
    m_single = dyn.mass_matrix(model, q[1]) - dyn.mass_matrix(bare, q[1])
    assert np.max(np.abs(m_single - np.diag(a))) <= 1e-12
    # no acceleration, no armature term: gravity and velocity torques are unchanged
    assert np.array_equal(dyn.gravity_torques(model, q[2]), dyn.gravity_torques(bare, q[2]))
    assert np.allclose(dyn.velocity_torques(model, q, qd), dyn.velocity_torques(bare, q, qd))


@SETTINGS
@given(robot_and_state(max_joints=8))
def test_mass_matrix_columns_and_forward_dynamics_with_armature_on_random_robots(case):
    model, q, qd, qdd = case
    n = model.dof
    model = model.with_armature(np.abs(np.sin(np.arange(1.0, n + 1.0) * q.sum())) + 0.01)
    m = dyn.mass_matrix(model, q)
    for j in range(n):  # column j of M: τ for q̈ = e_j, q̇ = 0, gravity and friction off
        col = dyn.inverse_dynamics(
            model, q, np.zeros(n), np.eye(n)[j], gravity=False, friction=False
        )
        assert np.max(np.abs(m[:, j] - col)) <= 1e-9 * max(1.0, np.max(np.abs(col)))
    tau = dyn.inverse_dynamics(model, q, qd, qdd)
    back = dyn.forward_dynamics(model, q, qd, tau)
    assert np.max(np.abs(back - qdd)) <= 1e-6 * max(1.0, np.max(np.abs(qdd)))


@pytest.mark.parametrize('name', SHIPPED)
def test_forward_dynamics_and_energy_see_the_armature(name):
    bare, model, a = _pair(name, seed=1)
    q, qd, qdd = random_states(model, f'armature fd {name}', 6)
    tau = dyn.inverse_dynamics(model, q, qd, qdd)
    assert np.max(np.abs(dyn.forward_dynamics(model, q, qd, tau) - qdd)) <= 1e-8
    assert np.max(np.abs(dyn.forward_dynamics(bare, q, qd, tau) - qdd)) > 1e-3
    ke = dyn.kinetic_energy(model, q, qd) - dyn.kinetic_energy(bare, q, qd)
    assert np.allclose(ke, 0.5 * np.sum(a * qd * qd, axis=-1), rtol=0, atol=1e-10)
    assert dyn.potential_energy(model, q[0]) == dyn.potential_energy(bare, q[0])


def test_cartesian_dynamics_uses_the_armature_mass_matrix():
    bare, model, a = _pair('planar_rr', seed=2)
    q, qd = np.array([0.4, 1.1]), np.array([0.3, -0.7])
    mx, vx, gx = dyn.cartesian_dynamics(model, q, qd, rows=(0, 1), form='torque')
    j = dyn.jacobian(model, q)[[0, 1]]
    assert np.allclose(mx @ j, dyn.mass_matrix(model, q), rtol=0, atol=1e-12)
    mx_bare = dyn.cartesian_dynamics(bare, q, qd, rows=(0, 1), form='torque')[0]
    assert np.allclose((mx - mx_bare) @ j, np.diag(a), rtol=0, atol=1e-12)


def test_closed_form_has_armature_symbols():
    sp = pytest.importorskip('sympy')
    from newton_euler_ros import symbolic

    _, model, a = _pair('planar_rr', seed=3)
    cf = symbolic.closed_form(model)
    names = {s.name: s for s in cf.values}
    assert names['Ia1'] in cf.M[0, 0].free_symbols and names['Ia2'] in cf.M[1, 1].free_symbols
    assert sp.diff(cf.tau[1], cf.qdd[1]).has(names['Ia2'])
    q, qd, qdd = np.array([0.2, -0.5]), np.array([0.7, 0.4]), np.array([1.5, -2.0])
    fn = cf.compile(['tau', 'M'])
    assert np.allclose(fn.mass_matrix(q), dyn.mass_matrix(model, q), rtol=0, atol=1e-11)
    assert np.allclose(fn.tau(q, qd, qdd), dyn.inverse_dynamics(model, q, qd, qdd), atol=1e-10)


# ---------------------------------------------------------------------------- parameters
def _flat(name='planar_rr', **changes):
    flat = flatten(load_params_file(CONFIG_DIR / f'{name}.yaml'))
    flat.update(changes)
    return flat


def test_schema_key_defaults_to_zero_and_is_read():
    assert np.array_equal(load('puma560').armature, np.zeros(6))
    model = model_from_parameters({**_flat(), 'armature': [0.25, 0.5]})
    assert model.armature.tolist() == [0.25, 0.5]
    assert model.summary()['armature'] == [0.25, 0.5]
    with pytest.raises(ValueError):  # the model is immutable
        model.armature[0] = 1.0


@pytest.mark.parametrize(
    'value, reason',
    [
        ([0.1, -0.2], '>= 0'),
        ([0.1], 'expected 2 values'),
        ([0.1, float('nan')], 'non-finite'),
        ({'joint1': 0.1}, 'not a section'),
        ('heavy', 'list of numbers'),
    ],
)
def test_invalid_armature_is_rejected_with_the_key(value, reason):
    with pytest.raises(ModelError, match=reason) as exc:
        model_from_parameters({**_flat(), 'armature': value})
    assert exc.value.key == 'armature'


def test_urdf_has_no_armature_but_the_parameter_overrides():
    pytest.importorskip('urdf_parser_py')
    flat = {'robot.source': 'urdf', 'robot.root_link': 'base', 'robot.tip_link': 'link2'}
    plain = model_from_node_parameters(flat, RR_URDF)
    assert np.array_equal(plain.armature, np.zeros(2))
    model = model_from_node_parameters({**flat, 'armature': [0.3, 2.0]}, RR_URDF)
    assert model.armature.tolist() == [0.3, 2.0]  # kg·m² for the revolute, kg for the prismatic
    q, qd, qdd = [0.3, 0.1], [0.5, -0.2], [1.0, 2.0]
    diff = dyn.inverse_dynamics(model, q, qd, qdd) - dyn.inverse_dynamics(plain, q, qd, qdd)
    assert np.allclose(diff, [0.3, 4.0], rtol=0, atol=1e-12)


def test_armature_is_writable_at_runtime_and_validated():
    logic = InverseDynamicsLogic(_flat(state_timeout=0.5))
    q, qdd = [0.5, 0.5], [2.0, -1.0]
    old = logic.model
    p = logic.propose({'armature': [0.2, 0.4]})
    assert logic.model is old
    logic.apply(p)
    assert logic.model.armature.tolist() == [0.2, 0.4]
    np.testing.assert_allclose(
        dyn.inverse_dynamics(logic.model, q, [0, 0], qdd)
        - dyn.inverse_dynamics(old, q, [0, 0], qdd),
        [0.4, -0.4],
        rtol=0,
        atol=1e-12,
    )
    current = logic.model
    with pytest.raises(ModelError) as exc:
        logic.propose({'armature': [0.2, -0.4]})
    assert exc.value.key == 'armature' and logic.model is current
    with pytest.raises(ModelError, match='read-only'):
        logic.propose({'robot.joint1.mass': 1.0})
