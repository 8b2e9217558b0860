"""
The parameter schema (README "Parameter schema").

Loaders, validation errors naming the key, warnings, immutable ``with_*`` updates, and
standard vs modified DH giving the same dynamics.
"""

import copy
import math

from helpers import CONFIG_DIR
from helpers import load
from newton_euler_ros import dynamics as dyn
from newton_euler_ros.model import ModelError
from newton_euler_ros.model import RobotModel
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
import numpy as np
import pytest

PLANAR = CONFIG_DIR / 'planar_rr.yaml'


@pytest.fixture
def params():
    """Return the planar arm's ros__parameters as a nested dict (fresh copy per test)."""
    return copy.deepcopy(load_params_file(PLANAR))


def same_model(a, b):
    np.testing.assert_array_equal(a.kernel_data(), b.kernel_data())
    assert a.joint_names == b.joint_names and a.joint_types == b.joint_types
    np.testing.assert_array_equal(a.gravity, b.gravity)
    for name in ('viscous', 'coulomb', 'static'):
        np.testing.assert_array_equal(getattr(a.friction, name), getattr(b.friction, name))
    assert a.friction.velocity_threshold == b.friction.velocity_threshold
    np.testing.assert_array_equal(a.contact.force, b.contact.force)
    np.testing.assert_array_equal(a.contact.torque, b.contact.torque)


# ---------------------------------------------------------------------------- loaders
def test_nested_dotted_and_mixed_parameters_give_the_same_model(params):
    nested = RobotModel.from_parameters(params)
    dotted = RobotModel.from_parameters(flatten(params))
    assert all('.' in k for k in flatten(params))
    mixed = {'robot': {k: v for k, v in params['robot'].items() if k != 'joint2'}}
    mixed.update({f'robot.joint2.{k}': v for k, v in params['robot']['joint2'].items()})
    mixed.update({f'friction.{k}': v for k, v in params['friction'].items()})
    mixed['payload'] = params['payload']
    mixed['contact.force'] = params['contact']['force']
    for model in (dotted, RobotModel.from_parameters(mixed)):
        same_model(nested, model)
    assert nested.name == 'planar_rr' and nested.joint_names == ('joint1', 'joint2')


def test_node_settings_outside_the_model_sections_are_ignored(params):
    params['publish_rate'] = 100.0
    params['topics'] = {'joint_states': '/joint_states'}
    same_model(RobotModel.from_parameters(params), load('planar_rr'))


def test_from_yaml_wildcard_and_named_node(tmp_path, params):
    same_model(RobotModel.from_yaml(PLANAR), RobotModel.from_parameters(params))
    heavy = copy.deepcopy(params)
    heavy['robot']['joint2']['mass'] = 9.0
    import yaml

    path = tmp_path / 'two_nodes.yaml'
    path.write_text(
        yaml.safe_dump(
            {
                '/**': {'ros__parameters': params},
                '/arm/inverse_dynamics': {'ros__parameters': {'robot': {'joint2': {'mass': 9.0}}}},
            }
        )
    )
    # a named node gets its own entry merged over the wildcard, with or without the namespace
    for node in ('inverse_dynamics', '/arm/inverse_dynamics', 'arm/inverse_dynamics'):
        assert RobotModel.from_yaml(path, node).joints[1].mass == 9.0
    assert RobotModel.from_yaml(path).joints[1].mass == 1.5  # no node name: the wildcard
    assert RobotModel.from_yaml(path, 'other_node').joints[1].mass == 1.5
    only_named = tmp_path / 'named.yaml'
    only_named.write_text(yaml.safe_dump({'my_node': {'ros__parameters': heavy}}))
    assert RobotModel.from_yaml(only_named).joints[1].mass == 9.0
    assert RobotModel.from_yaml(only_named, 'my_node').joints[1].mass == 9.0


def test_from_yaml_bad_files(tmp_path):
    with pytest.raises(ModelError) as e:
        RobotModel.from_yaml(tmp_path / 'missing.yaml')
    assert e.value.key.endswith('missing.yaml') and 'cannot read' in e.value.reason
    bad = tmp_path / 'bad.yaml'
    bad.write_text('just: [a, list\n')
    with pytest.raises(ModelError, match='not valid YAML'):
        RobotModel.from_yaml(bad)
    bad.write_text('node: {other: 1}\n')
    with pytest.raises(ModelError, match='ros__parameters'):
        RobotModel.from_yaml(bad)


def test_shipped_configs_load():
    for name in ('planar_rr', 'puma560', 'panda', 'stanford'):
        m = load(name)
        assert m.dof == (2 if name == 'planar_rr' else 7 if name == 'panda' else 6)
    assert load('stanford').joint_types[2] == 'prismatic'


# ---------------------------------------------------------------------------- validation
def _error(params):
    with pytest.raises(ModelError) as e:
        RobotModel.from_parameters(params)
    assert isinstance(e.value, ValueError)
    assert str(e.value).startswith(f'{e.value.key}: ')
    return e.value


CASES = [
    # (mutation, expected key, words in the reason)
    (
        lambda p: p['robot']['joint1'].__setitem__('type', 'spherical'),
        'robot.joint1.type',
        'unknown joint type',
    ),
    (
        lambda p: p['robot']['joint2'].__setitem__('com', [0.8, 0.0]),
        'robot.joint2.com',
        'expected 3 values',
    ),
    (
        lambda p: p['robot']['joint1'].__setitem__('inertia', [0.0] * 5),
        'robot.joint1.inertia',
        'expected 6 values',
    ),
    (
        lambda p: p['friction'].__setitem__('viscous', [0.0, 0.0, 0.0]),
        'friction.viscous',
        'expected 2 values',
    ),
    (
        lambda p: p['robot'].__setitem__('gravity', [0.0, -9.81]),
        'robot.gravity',
        'expected 3 values',
    ),
    (
        lambda p: p['robot']['tool'].__setitem__('xyz', [0.8]),
        'robot.tool.xyz',
        'expected 3 values',
    ),
    (
        lambda p: p['robot']['joint1'].__setitem__('mass', float('nan')),
        'robot.joint1.mass',
        'non-finite',
    ),
    (
        lambda p: p['robot']['joint2'].__setitem__('a', float('inf')),
        'robot.joint2.a',
        'non-finite',
    ),
    (
        lambda p: p['robot'].__setitem__('gravity', [0.0, float('nan'), 0.0]),
        'robot.gravity',
        'non-finite',
    ),
    (
        lambda p: p['robot']['joint2'].__setitem__('com', [0.8, float('inf'), 0.0]),
        'robot.joint2.com',
        'non-finite',
    ),
    (
        lambda p: p['friction'].__setitem__('coulomb', [0.0, float('nan')]),
        'friction.coulomb',
        'non-finite',
    ),
    (
        lambda p: p['contact'].__setitem__('force', [0.0, float('nan'), 0.0]),
        'contact.force',
        'non-finite',
    ),
    (lambda p: p['payload'].__setitem__('mass', float('inf')), 'payload.mass', 'non-finite'),
    (
        lambda p: p['robot']['joint2'].__setitem__('mass', -1.5),
        'robot.joint2.mass',
        'negative mass',
    ),
    (lambda p: p['payload'].__setitem__('mass', -0.1), 'payload.mass', 'negative mass'),
    (
        lambda p: p['robot']['joint1'].__setitem__('inertia', [1.0, 1.0, -0.1, 0.0, 0.0, 0.0]),
        'robot.joint1.inertia',
        'not positive semi-definite',
    ),
    (
        lambda p: p['robot']['joint1'].__setitem__('inertia', [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]),
        'robot.joint1.inertia',
        'not positive semi-definite',
    ),
    (
        lambda p: p['payload'].__setitem__('inertia', [0.1, 0.1, 0.1, 0.0, 0.0, 0.5]),
        'payload.inertia',
        'not positive semi-definite',
    ),
    (
        lambda p: p['robot']['joint1'].__setitem__('bogus', 1.0),
        'robot.joint1.bogus',
        'unknown key',
    ),
    (lambda p: p['robot'].__setitem__('joint3', {'mass': 1.0}), 'robot.joint3', 'unknown key'),
    (
        lambda p: p['friction'].__setitem__('stiction', [0.0, 0.0]),
        'friction.stiction',
        'unknown key',
    ),
    (lambda p: p['payload'].__setitem__('size', 1.0), 'payload.size', 'unknown key'),
    (lambda p: p['contact'].__setitem__('wrench', [0.0] * 6), 'contact.wrench', 'unknown key'),
    (
        lambda p: p['robot']['tool'].__setitem__('quat', [0, 0, 0, 1]),
        'robot.tool.quat',
        'unknown key',
    ),
    (lambda p: p['robot'].pop('joint2'), 'robot.joint2', 'missing joint section'),
    (lambda p: p.pop('robot'), 'robot', 'missing robot section'),
    (lambda p: p['robot'].pop('joints'), 'robot.joints', 'missing'),
    (lambda p: p['robot'].__setitem__('joints', []), 'robot.joints', 'empty'),
    (
        lambda p: p['robot'].__setitem__('joints', ['joint1', 'joint1']),
        'robot.joints',
        'duplicate',
    ),
    (
        lambda p: p['robot'].__setitem__('convention', 'craig'),
        'robot.convention',
        'unknown convention',
    ),
    (
        lambda p: p['robot']['joint1'].__setitem__('mass', 'heavy'),
        'robot.joint1.mass',
        'expected a number',
    ),
    (
        lambda p: p['robot']['joint1'].__setitem__('effort_limit', -5.0),
        'robot.joint1.effort_limit',
        'negative',
    ),
    (
        lambda p: p['friction'].__setitem__('velocity_threshold', 0.0),
        'friction.velocity_threshold',
        '> 0',
    ),
    (lambda p: p['friction'].__setitem__('viscous', [-1.0, 0.0]), 'friction.viscous', '>= 0'),
]


@pytest.mark.parametrize('mutate,key,reason', CASES, ids=[c[1] + ':' + c[2] for c in CASES])
def test_validation_error_names_the_key(params, mutate, key, reason):
    mutate(params)
    err = _error(params)
    assert err.key == key, str(err)
    assert reason in err.reason, str(err)


def test_nested_and_dotted_given_twice_is_an_error(params):
    params['robot.joint1.mass'] = 3.0
    err = _error(params)
    assert err.key == 'robot.joint1.mass' and 'twice' in err.reason


def test_triangle_violations_are_warnings_not_errors():
    puma = load('puma560')  # Corke & Armstrong's link 3 (and the lumped link 1) break it
    assert any(
        w.startswith('robot.joint3.inertia: triangle inequality violated') for w in puma.warnings
    )
    assert puma.summary()['warnings'] == list(puma.warnings)
    assert load('planar_rr').warnings == ()
    # the same tensor through the parameter dict
    p = copy.deepcopy(load_params_file(PLANAR))
    p['robot']['joint2']['inertia'] = [0.066, 0.086, 0.0125, 0.0, 0.0, 0.0]
    m = RobotModel.from_parameters(p)
    assert len(m.warnings) == 1 and m.warnings[0].startswith('robot.joint2.inertia: triangle')


# ---------------------------------------------------------------------------- immutability
def test_with_methods_return_new_models_and_leave_the_original_untouched():
    base = load('planar_rr')
    before = base.kernel_data().copy()
    q, qd, qdd = [0.3, -0.2], [0.5, 1.0], [0.1, -0.4]
    tau0 = dyn.inverse_dynamics(base, q, qd, qdd)

    fr = base.with_friction(viscous=[0.5, 0.25], coulomb=[1.0, 0.5], static=[1.2, 0.6])
    pay = base.with_payload(mass=0.7, com=[0.05, 0.0, 0.0], inertia=[0.001] * 3 + [0.0] * 3)
    con = base.with_contact(force=[1.0, 2.0, 0.0], torque=[0.0, 0.0, 0.3])
    grav = base.with_gravity([0.0, 0.0, -9.81])
    for new in (fr, pay, con, grav):
        assert new is not base and isinstance(new, RobotModel)
        assert new.joint_names == base.joint_names
    # the original is exactly as before
    np.testing.assert_array_equal(base.kernel_data(), before)
    assert base.friction.is_zero and base.payload.mass == 0.0 and not np.any(base.contact.force)
    np.testing.assert_array_equal(dyn.inverse_dynamics(base, q, qd, qdd), tau0)
    # each new model changed only what it was asked to
    np.testing.assert_allclose(
        dyn.inverse_dynamics(fr, q, qd, qdd) - tau0, [0.5 * 0.5 + 1.0, 0.25 + 0.5], atol=1e-13
    )
    assert fr.friction.velocity_threshold == base.friction.velocity_threshold
    assert pay.total_mass == pytest.approx(base.total_mass + 0.7)
    np.testing.assert_array_equal(con.contact.force, [1.0, 2.0, 0.0])
    assert not np.any(dyn.gravity_torques(grav, q))  # gravity along the joint axes: no torque
    # chained updates keep earlier ones
    both = fr.with_payload(mass=0.7)
    assert not both.friction.is_zero and both.payload.mass == 0.7
    keep = fr.with_friction(viscous=[0.0, 0.0])
    np.testing.assert_array_equal(keep.friction.coulomb, [1.0, 0.5])


def test_models_and_their_arrays_are_read_only():
    m = load('panda')
    with pytest.raises(Exception):
        m.gravity[2] = 0.0
    with pytest.raises(Exception):
        m.joints[0].com[0] = 1.0
    with pytest.raises(Exception):
        m.kernel_data()[0, 0] = 2.0
    with pytest.raises(Exception):
        m.name = 'other'


def test_with_methods_validate_their_arguments():
    m = load('planar_rr')
    with pytest.raises(ModelError) as e:
        m.with_friction(viscous=[1.0])
    assert e.value.key == 'friction.viscous'
    with pytest.raises(ModelError) as e:
        m.with_friction(static=[1.0, 2.0, 3.0])
    assert e.value.key == 'friction.static'
    with pytest.raises(ModelError) as e:
        m.with_payload(mass=-1.0)
    assert e.value.key == 'payload.mass'
    with pytest.raises(ModelError) as e:
        m.with_payload(mass=1.0, inertia=[1.0, 1.0, -1.0, 0.0, 0.0, 0.0])
    assert e.value.key == 'payload.inertia'
    with pytest.raises(ModelError) as e:
        m.with_contact(force=[0.0, np.nan, 0.0])
    assert e.value.key == 'contact.force'
    with pytest.raises(ModelError) as e:
        m.with_gravity([0.0, 0.0])
    assert e.value.key == 'robot.gravity'


# ---------------------------------------------------------------------------- DH conventions
def _planar(convention, l1=1.0, l2=0.8, m1=2.0, m2=1.5):
    """
    Return a 2-link planar arm with distributed links in either DH convention.

    Rod-like inertia with products. Standard DH: frame {i} sits at the distal end of link i;
    modified: at the proximal end (joint i).
    """
    i1 = [0.01, 0.2, 0.21, 0.003, 0.0, 0.0]
    i2 = [0.02, 0.1, 0.11, -0.002, 0.001, 0.0]
    if convention == 'modified':
        j1 = {'a': 0.0, 'com': [l1 / 2, 0.01, 0.0]}
        j2 = {'a': l1, 'com': [l2 / 2, -0.02, 0.03]}
        tool = [l2, 0.0, 0.0]
    else:
        j1 = {'a': l1, 'com': [l1 / 2 - l1, 0.01, 0.0]}
        j2 = {'a': l2, 'com': [l2 / 2 - l2, -0.02, 0.03]}
        tool = [0.0, 0.0, 0.0]
    return RobotModel.from_parameters(
        {
            'robot': {
                'convention': convention,
                'joints': ['j1', 'j2'],
                'gravity': [0.0, -9.81, 0.0],
                'j1': dict(j1, mass=m1, inertia=i1),
                'j2': dict(j2, mass=m2, inertia=i2),
                'tool': {'xyz': tool, 'rpy': [0.0, 0.0, 0.0]},
            }
        }
    )


def test_standard_and_modified_dh_give_the_same_dynamics():
    mod, std = _planar('modified'), _planar('standard')
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, qd, qdd = rng.uniform(-3, 3, (3, 2))
        np.testing.assert_allclose(
            dyn.inverse_dynamics(std, q, qd, qdd),
            dyn.inverse_dynamics(mod, q, qd, qdd),
            rtol=0,
            atol=1e-12,
        )
        np.testing.assert_allclose(
            dyn.mass_matrix(std, q), dyn.mass_matrix(mod, q), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(dyn.jacobian(std, q), dyn.jacobian(mod, q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            dyn.forward_kinematics(std, q)[-1],
            dyn.forward_kinematics(mod, q)[-1],
            rtol=0,
            atol=1e-12,
        )


def test_standard_dh_spatial_chain_matches_hand_built_modified_equivalent():
    """
    A spatial 3-joint standard-DH arm equals the same arm in Craig's modified DH.

    The arm has alpha ≠ 0, d ≠ 0, theta offsets and one prismatic joint; written link by link
    in modified DH, the standard row (θ_i, d_i, a_i, α_i) becomes the modified row
    (α_{i-1}, a_{i-1}) = (α_{i-1}, a_{i-1}) of the previous standard row, and the standard link
    frame {i} is the modified frame {i+1} at q_{i+1} = 0 -- here checked through the tool pose
    and the dynamics with the link bodies expressed in the frames each convention uses.
    """
    std_rows = [
        {'type': 'revolute', 'a': 0.1, 'alpha': math.pi / 2, 'd': 0.4, 'theta': 0.2},
        {'type': 'prismatic', 'a': 0.05, 'alpha': -math.pi / 2, 'd': 0.0, 'theta': -math.pi / 2},
        {'type': 'revolute', 'a': 0.3, 'alpha': 0.3, 'd': 0.1, 'theta': 0.0},
    ]
    masses = [3.0, 2.0, 1.0]
    coms_std = [[0.0, -0.1, 0.05], [0.02, 0.0, -0.2], [-0.15, 0.01, 0.0]]  # in standard {i}
    inertias = [
        [0.1, 0.12, 0.05, 0.01, 0.0, 0.0],
        [0.2, 0.2, 0.01, 0.0, 0.0, 0.0],
        [0.02, 0.05, 0.05, 0.0, 0.0, 0.005],
    ]
    names = ['a', 'b', 'c']
    std = RobotModel.from_parameters(
        {
            'robot': dict(
                {'convention': 'standard', 'joints': names},
                **{
                    n: dict(r, mass=m, com=c, inertia=i)
                    for n, r, m, c, i in zip(names, std_rows, masses, coms_std, inertias)
                },
            )
        }
    )
    # modified DH: joint i moves about z_{i-1}^std; frame {i}^mod = standard {i-1} rotated by q_i,
    # the standard link part RotZ(θ) TransZ(d) TransX(a) RotX(α) splits into modified rows:
    # {i}^mod: alpha_{i-1} = α_{i-1}, a_{i-1} = a_{i-1}, theta_i = θ_i, d_i = d_i
    # (with α_0 = a_0 = 0),
    # and link i's body lives in standard {i} = modified {i+1} at q = 0 (tool for the last).
    from newton_euler_ros.transforms import standard_dh_parts

    mod_joints = {}
    prev_a, prev_alpha = 0.0, 0.0
    for n, r, m, c, i in zip(names, std_rows, masses, coms_std, inertias):
        fr, fp = standard_dh_parts(r['a'], r['alpha'], 0.0, 0.0)  # TransX(a) RotX(α) part only
        # body in modified {i}: first TransZ(d) RotZ(θ) are the modified d_i, theta_i,
        # the rest is fr, fp
        from newton_euler_ros.inertia import tensor

        mod_joints[n] = {
            'type': r['type'],
            'a': prev_a,
            'alpha': prev_alpha,
            'd': r['d'],
            'theta': r['theta'],
            'mass': m,
            'com': (fr @ np.array(c) + fp).tolist(),
            'inertia': (lambda t: [t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2]])(
                fr @ tensor(i) @ fr.T
            ),
        }
        prev_a, prev_alpha = r['a'], r['alpha']
    rot_x_rpy = [prev_alpha, 0.0, 0.0]
    mod = RobotModel.from_parameters(
        {
            'robot': dict(
                {
                    'convention': 'modified',
                    'joints': names,
                    'tool': {'xyz': [prev_a, 0.0, 0.0], 'rpy': rot_x_rpy},
                },
                **mod_joints,
            )
        }
    )
    rng = np.random.default_rng(8)
    for _ in range(10):
        q, qd, qdd = rng.uniform(-2, 2, (3, 3))
        np.testing.assert_allclose(
            dyn.forward_kinematics(std, q)[-1],
            dyn.forward_kinematics(mod, q)[-1],
            rtol=0,
            atol=1e-12,
        )
        np.testing.assert_allclose(
            dyn.inverse_dynamics(std, q, qd, qdd),
            dyn.inverse_dynamics(mod, q, qd, qdd),
            rtol=0,
            atol=1e-11,
        )
        np.testing.assert_allclose(
            dyn.mass_matrix(std, q), dyn.mass_matrix(mod, q), rtol=0, atol=1e-12
        )


# ---------------------------------------------------------------------------- README and docs
def _doc_block(doc, section, lang):
    import re

    text = (CONFIG_DIR.parent / doc).read_text()
    body = text.split(f'<!-- SECTION:{section} -->', 1)[1].split(
        f'<!-- /SECTION:{section} -->', 1
    )[0]
    blocks = re.findall(rf'```{lang}\n(.*?)```', body, re.S)
    assert blocks, f'no {lang} block in {doc} section {section}'
    return blocks[0]


def test_readme_library_example_runs_and_prints_what_it_says(capsys):
    code = _doc_block('README.md', 'library', 'python')
    exec(compile(code, 'README.md:library', 'exec'), {})
    printed = capsys.readouterr().out.strip()
    expected = [line[2:].strip() for line in code.splitlines() if line.startswith('# [')]
    assert printed == expected[0]


def test_schema_doc_example_loads(tmp_path):
    path = tmp_path / 'schema.yaml'
    path.write_text(_doc_block('doc/robot_schema.md', 'schema', 'yaml'))
    m = RobotModel.from_yaml(path)
    same_model(m, load('planar_rr'))
