"""
The regressor ``Y`` (``τ = Y π``), the parameter vector and the base parameters.

Identity ``Y @ parameter_vector(model) == inverse_dynamics(model, ...)`` (gravity on, no contact,
static friction = Coulomb) on every shipped config, random robots and the test URDFs; the three
kernel paths agree; base parameters reproduce τ with rank = their number and show the known
structural results.
"""

import os
from pathlib import Path
import subprocess
import sys
import textwrap

from helpers import load
from helpers import ROOT
from helpers import SHIPPED
from helpers.reference import random_states
from helpers.strategies import robot_and_state
from helpers.strategies import SETTINGS
from hypothesis import given
from newton_euler_ros import _backend
from newton_euler_ros import _kernels
from newton_euler_ros import dynamics as dyn
from newton_euler_ros import identification as ident
from newton_euler_ros.model import ModelError
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest

pytest.importorskip('scipy')

URDF_DIR = Path(__file__).resolve().parents[1] / 'urdf'
URDF_CHAINS = (
    ('arm_fixed.urdf', 'base_link', 'tool0', None),
    ('gripper_arm.urdf', 'base', 'tcp', {'finger_left_joint': 0.02, 'thumb_joint': 0.3}),
)
PAYLOAD = {
    'mass': 1.5,
    'com': [0.02, -0.01, 0.04],
    'inertia': [0.01, 0.02, 0.015, 0.001, 0.0, -0.002],
}


def with_joint_terms(model, seed=0):
    """``model`` with armature, viscous and Coulomb friction (static = Coulomb)."""
    rng = np.random.default_rng(seed)
    n = model.dof
    coulomb = rng.uniform(0.1, 1.0, n)
    model = model.with_armature(rng.uniform(0.0, 0.5, n))
    return model.with_friction(viscous=rng.uniform(0.0, 1.0, n), coulomb=coulomb, static=coulomb)


def assert_identity(model, q, qd, qdd, tol=1e-9):
    y = ident.regressor(model, q, qd, qdd)
    tau = dyn.inverse_dynamics(model, q, qd, qdd)
    scale = max(1.0, float(np.max(np.abs(tau))))
    assert np.max(np.abs(y @ ident.parameter_vector(model) - tau)) <= tol * scale


@pytest.mark.parametrize('name', SHIPPED)
def test_identity_on_shipped_configs(name):
    model = with_joint_terms(load(name)).with_payload(**PAYLOAD)
    q, qd, qdd = random_states(model, f'regressor {name}', 30)
    assert_identity(model, q, qd, qdd)
    assert_identity(model, q[3], qd[3], qdd[3])


@pytest.mark.parametrize('urdf, root, tip, locked', URDF_CHAINS)
def test_identity_on_test_urdfs(urdf, root, tip, locked):
    xml = (URDF_DIR / urdf).read_text()
    model = with_joint_terms(RobotModel.from_urdf(xml, root, tip, locked_joints=locked))
    q, qd, qdd = random_states(model, f'regressor {urdf}', 30)
    assert_identity(model, q, qd, qdd)


@SETTINGS
@given(robot_and_state(max_joints=8))
def test_identity_on_random_robots(case):
    model, q, qd, qdd = case
    model = model.with_friction(static=model.friction.coulomb)
    assert_identity(model, q, qd, qdd)


def test_coulomb_column_is_the_zero_velocity_rule():
    # inside the velocity band the Coulomb column is the model's ramp through zero, with the
    # breakaway look-ahead: exact also at rest and at tiny velocities
    model = with_joint_terms(load('puma560')).with_friction(
        velocity_threshold=0.01, breakaway_lookahead=0.002
    )
    model = model.with_friction(static=model.friction.coulomb)
    q, _, qdd = random_states(model, 'coulomb band', 20)
    qd = np.random.default_rng(3).uniform(-0.02, 0.02, q.shape)
    qd[0] = 0.0
    assert_identity(model, q, qd, qdd)


def test_kernel_paths_agree():
    # compiled (when numba is there), plain floats and vectorized numpy: one kernel source. The
    # compiled single call and the plain single call run the same arithmetic on the same
    # cos/sin (math.cos in both): equal to the last bit; the batches take numpy's cos/sin
    model = with_joint_terms(load('stanford')).with_friction(breakaway_lookahead=0.01)
    q, qd, qdd = random_states(model, 'paths', 12)
    qd[0, 1] = 0.0  # inside the Coulomb band: the ramp, not the sign
    qd[1, 2] = -1e-4
    batch = ident.regressor(model, q, qd, qdd)
    single = np.array([ident.regressor(model, *s) for s in zip(q, qd, qdd)])
    with pytest.MonkeyPatch.context() as mp:
        calls = {'n': 0}
        original = _kernels.regressor

        def counted(*args):
            calls['n'] += 1
            return original(*args)

        mp.setattr(_backend, 'compiled', lambda: None)
        mp.setattr(_kernels, 'regressor', counted)
        plain_batch = ident.regressor(model, q, qd, qdd)
        plain_single = np.array([ident.regressor(model, *s) for s in zip(q, qd, qdd)])
        assert calls['n'] == 1 + len(q)  # the plain kernel really ran
    np.testing.assert_array_equal(single, plain_single)
    for other in (single, plain_batch):
        assert np.max(np.abs(other - batch)) <= 1e-12 * max(1.0, np.max(np.abs(batch)))


@pytest.mark.skipif(_backend.compiled() is None, reason='numba path unavailable')
def test_single_call_takes_the_compiled_entry():
    # float arrays go through _kernels.regressor_entry alone (checks included); lists, ints
    # and bad values take the general path, which names the argument
    model = with_joint_terms(load('panda'))
    q, qd, qdd = (x[0] for x in random_states(model, 'entry', 1))
    jit = _backend.compiled()
    with pytest.MonkeyPatch.context() as mp:
        calls = []
        original = jit.regressor_entry

        def counted(*args):
            calls.append(original(*args))
            return calls[-1]

        mp.setattr(jit, 'regressor_entry', counted)
        y = ident.regressor(model, q, qd, qdd)
        assert calls == [True]
        np.testing.assert_array_equal(ident.regressor(model, list(q), list(qd), list(qdd)), y)
        bad = qd.copy()
        bad[4] = np.inf
        with pytest.raises(ValueError, match="qd: non-finite value for joint 'panda_joint5'"):
            ident.regressor(model, q, bad, qdd)
        assert calls[-1] is False


def test_shapes_and_input_errors():
    model = load('panda')
    z = np.zeros(7)
    assert ident.regressor(model, z, z, z).shape == (7, 91)
    assert ident.regressor(model, np.zeros((4, 7)), np.zeros((4, 7)), np.zeros((4, 7))).shape == (
        4,
        7,
        91,
    )
    with pytest.raises(ValueError, match='qd'):
        ident.regressor(model, z, np.zeros(6), z)
    bad = z.copy()
    bad[2] = np.nan
    with pytest.raises(ValueError, match='panda_joint3'):
        ident.regressor(model, z, z, bad)


# ---------------------------------------------------------------------------- parameter vector
def test_parameter_vector_order_and_names():
    model = load('planar_rr').with_armature([0.2, 0.1]).with_friction(viscous=[0.3, 0.4])
    pi = ident.parameter_vector(model)
    names = ident.parameter_names(model)
    assert len(pi) == len(names) == 26
    j = model.joints[1]
    c = j.com
    i_o = j.inertia + j.mass * (c @ c * np.eye(3) - np.outer(c, c))
    expected = [j.mass, *(j.mass * c), i_o[0, 0], i_o[0, 1], i_o[1, 1], i_o[0, 2], i_o[1, 2]]
    assert np.allclose(pi[10:19], expected, rtol=0, atol=1e-15)
    assert pi[19] == pytest.approx(i_o[2, 2], abs=1e-15)
    assert names[10:13] == ('joint2.m', 'joint2.mcx', 'joint2.mcy')
    assert names[19] == 'joint2.Izz'
    assert names[20:] == (
        'joint1.armature',
        'joint2.armature',
        'joint1.viscous',
        'joint2.viscous',
        'joint1.coulomb',
        'joint2.coulomb',
    )
    assert pi[20:24].tolist() == [0.2, 0.1, 0.3, 0.4]


def test_model_from_parameter_vector_round_trip_keeps_the_payload():
    model = with_joint_terms(load('panda')).with_payload(**PAYLOAD)
    pi = ident.parameter_vector(model)
    back = ident.model_from_parameter_vector(model, pi)
    assert np.max(np.abs(ident.parameter_vector(back) - pi)) <= 1e-13
    assert back.payload.mass == model.payload.mass
    assert back.joints[-1].mass == pytest.approx(model.joints[-1].mass, abs=1e-13)
    assert np.array_equal(back.friction.static, back.friction.coulomb)
    q, qd, qdd = random_states(model, 'round trip', 5)
    assert np.allclose(
        dyn.inverse_dynamics(back, q, qd, qdd), dyn.inverse_dynamics(model, q, qd, qdd), atol=1e-11
    )


def test_model_from_parameter_vector_rejects_unphysical_entries():
    model = load('planar_rr')
    pi = ident.parameter_vector(model)
    neg = pi.copy()
    neg[0] = -1.0
    with pytest.raises(ModelError, match=r'robot\.joint1\.m.*negative mass'):
        ident.model_from_parameter_vector(model, neg)
    massless = pi.copy()
    massless[10] = 0.0  # joint2.m = 0 with a first moment: no centre of mass
    with pytest.raises(ModelError, match='no centre of mass'):
        ident.model_from_parameter_vector(model, massless)
    flat = pi.copy()
    flat[19] = -0.5  # joint2.Izz
    with pytest.raises(ModelError, match='joint2.inertia'):
        ident.model_from_parameter_vector(model, flat)
    arm = pi.copy()
    arm[20] = -0.1
    with pytest.raises(ModelError, match='armature'):
        ident.model_from_parameter_vector(model, arm)
    with pytest.raises(ModelError, match='26 values'):
        ident.model_from_parameter_vector(model, pi[:-1])


# ---------------------------------------------------------------------------- base parameters
@pytest.mark.parametrize('name', SHIPPED)
def test_base_parameters_reproduce_tau_with_full_rank(name):
    model = with_joint_terms(load(name), seed=4)
    base = ident.base_parameters(model)
    q, qd, qdd = random_states(model, f'base {name}', 40)
    yb = base.regressor(q, qd, qdd)
    tau = dyn.inverse_dynamics(model, q, qd, qdd)
    assert np.max(np.abs(yb @ base.of(model) - tau)) <= 1e-9 * max(1.0, np.max(np.abs(tau)))
    stacked = yb.reshape(-1, base.size)
    assert np.linalg.matrix_rank(stacked) == base.size == len(base.names)
    # adding any dependent column does not raise the rank
    full = ident.regressor(model, q, qd, qdd).reshape(-1, 13 * model.dof)
    assert np.linalg.matrix_rank(full) == base.size


def _link_entries(base, n, link):
    cols = set(range(10 * link, 10 * link + 10))
    return [i for i in base.independent if i in cols]


@pytest.mark.parametrize('name', SHIPPED)
def test_first_link_of_a_vertical_axis_arm_has_one_inertial_parameter(name):
    # joint 1 turns about the vertical (the planar arm laid flat: gravity along -Z): link 1
    # only ever rotates about z through its origin, so of its 10 entries only Izz is seen
    # (regrouped with joint 1's armature)
    model = load(name).with_gravity([0.0, 0.0, -9.81])
    assert np.allclose(model.joints[0].rotation[:, 2], [0.0, 0.0, 1.0])
    base = ident.base_parameters(model)
    first = _link_entries(base, model.dof, 0)
    assert [base.parameter_names[i] for i in first] == [f'{model.joint_names[0]}.Izz']
    row = list(base.independent).index(first[0])
    assert f'{model.joint_names[0]}.armature' in base.names[row]
    assert f'{model.joint_names[0]}.armature' not in [
        base.parameter_names[i] for i in base.independent
    ]


def test_planar_arm_base_parameters_are_the_textbook_set():
    # planar RR arm, gravity in the plane (config/planar_rr.yaml, l1 = 1 m): the six inertial
    # base parameters of the textbook (ZZR1 = Izz1 + l1² m2, MXR1 = mcx1 + l1 m2, MY1, ZZ2, MX2,
    # MY2), joint 1's armature in ZZR1, joint 2's on its own, and four friction coefficients
    model = load('planar_rr')
    assert ident.base_parameters(model).names == (
        'joint1.mcx + joint2.m',
        'joint1.mcy',
        'joint1.Izz + joint2.m + joint1.armature',
        'joint2.mcx',
        'joint2.mcy',
        'joint2.Izz',
        'joint2.armature',
        'joint1.viscous',
        'joint2.viscous',
        'joint1.coulomb',
        'joint2.coulomb',
    )
    lean = ident.base_parameters(model, friction=False, armature=False)
    assert lean.size == 6 and set(lean.fixed) == set(range(20, 26))


def test_fixed_entries_are_known_and_reproduce_tau():
    model = with_joint_terms(load('puma560'))
    base = ident.base_parameters(model, friction=False)
    assert set(base.fixed) == set(range(11 * 6, 13 * 6))
    q, qd, qdd = random_states(model, 'fixed', 10)
    s = ident.Samples(np.arange(10.0), q, qd, qdd, dyn.inverse_dynamics(model, q, qd, qdd))
    ne = ident.normal_equations(model, s, base)
    # the residual from the sums cancels: round-off of eps · Σ τ² · cond
    assert np.max(ne.residual_sq(base.of(model))) <= 1e-12 * np.max(ne.target_sq)


@pytest.mark.parametrize('name', SHIPPED)
def test_identified_model_writes_a_params_file_that_loads_back(name, tmp_path):
    # modified (panda, planar_rr) and standard DH (puma560, stanford): the written params file
    # builds the same model, inertials in the DH link frames of the convention
    import yaml
    from newton_euler_ros.parameters import model_parameters

    prior = load(name)
    pi = ident.parameter_vector(with_joint_terms(prior).with_payload(**PAYLOAD))
    pi[: 10 * prior.dof] *= 1.1  # every link 10 % heavier (still physical)
    model = ident.model_from_parameter_vector(prior.with_payload(**PAYLOAD), pi)
    path = tmp_path / 'identified.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': model_parameters(model)}}))
    back = RobotModel.from_yaml(path)
    assert np.max(np.abs(ident.parameter_vector(back) - pi)) <= 1e-12 * np.max(np.abs(pi))
    q, qd, qdd = random_states(model, f'written {name}', 5)
    assert np.allclose(
        dyn.inverse_dynamics(back, q, qd, qdd),
        dyn.inverse_dynamics(model, q, qd, qdd),
        rtol=0,
        atol=1e-10,
    )


def test_regressor_needs_no_optional_extra():
    # scipy, cvxpy and clarabel are the optional extra: the package imports and the regressor
    # runs without them (plain path: numba itself would import scipy)
    code = textwrap.dedent("""
        import sys
        for name in ('scipy', 'cvxpy', 'clarabel'):
            sys.modules[name] = None
        from newton_euler_ros import identification as ident
        from newton_euler_ros.configs import config_path
        from newton_euler_ros.model import RobotModel
        m = RobotModel.from_yaml(config_path('planar_rr'))
        print(ident.regressor(m, [0.1, 0.2], [0.0, 0.0], [0.0, 0.0]).shape)
        try:
            ident.base_parameters(m)
        except ImportError as exc:
            print(exc)
    """)
    env = {**os.environ, 'NEWTON_EULER_JIT': '0'}
    out = subprocess.run(
        [sys.executable, '-c', code], cwd=ROOT, capture_output=True, text=True, env=env, timeout=99
    )
    assert out.returncode == 0, out.stderr
    shape, error = out.stdout.split('\n')[:2]
    assert shape == '(2, 26)'
    assert error.startswith('scipy.linalg needs the optional extra')
    assert '[identification]' in error
