"""
The node inside a control stack, without ROS.

The parameter tables (types, ranges,
descriptions, doc/parameters.md), command_joints, stale_command, trajectory annotation,
xacro description files, loud configuration (newton_euler_ros.node.settings, .stack,
.trajectory, .config_checks; newton_euler_ros.urdf).
"""

from __future__ import annotations

import array
from types import SimpleNamespace

from helpers import CONFIG_DIR
from helpers import ROOT
from helpers.worked_example import closed_tau
from newton_euler_ros import cli
from newton_euler_ros import dynamics
from newton_euler_ros.model import ModelError
from newton_euler_ros.model import RobotModel
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.node import Rejected
from newton_euler_ros.node.config_checks import entry_matches
from newton_euler_ros.node.config_checks import params_file_warnings
from newton_euler_ros.node.config_checks import params_files
from newton_euler_ros.node.config_checks import unknown_parameter_warnings
from newton_euler_ros.node.settings import check_parameter
from newton_euler_ros.node.settings import MODEL_PARAMETERS
from newton_euler_ros.node.settings import parameter_spec
from newton_euler_ros.node.settings import parameters_markdown
from newton_euler_ros.node.settings import SETTINGS
from newton_euler_ros.node.stack import command_order
from newton_euler_ros.node.stack import CommandGate
from newton_euler_ros.node.stack import input_warnings
from newton_euler_ros.node.trajectory import TRAJECTORY_REJECTIONS
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
from newton_euler_ros.trajectory_io import annotate_efforts
from newton_euler_ros.trajectory_io import TrajectoryError
import numpy as np
import pytest
import yaml

URDF_DIR = ROOT / 'test' / 'urdf'
XACRO = URDF_DIR / 'xacro_arm' / 'arm.urdf.xacro'
EXPANDED = URDF_DIR / 'xacro_arm_expanded.urdf'
XACRO_ARGS = {'prefix': 'left_', 'tool_mass': '0.7'}
NAMES = ('joint1', 'joint2')


def flat_of(name='planar_rr', **changes):
    flat = flatten(load_params_file(CONFIG_DIR / f'{name}.yaml'))
    flat.update(changes)
    return flat


def rr_logic(**changes):
    return InverseDynamicsLogic(flat_of(**{'state_timeout': 0.5, **changes}))


def points_of(q, qd, qdd):
    return [
        SimpleNamespace(positions=list(a), velocities=list(b), accelerations=list(c))
        for a, b, c in zip(q, qd, qdd)
    ]


# ----------------------------------------------------------------------------- tables
def test_every_row_describes_itself_and_every_number_has_a_range():
    for row in SETTINGS + MODEL_PARAMETERS:
        assert row.description.strip(), row.name
        if row.kind in (int, float):
            assert row.minimum is not None and row.maximum is not None, row.name
            assert row.minimum <= row.maximum, row.name
        if row.kind in (int, float) and row.length is None:
            row.check(row.default)  # the default is valid
    structure = [r for r in MODEL_PARAMETERS if r.name.startswith('robot.')]
    # the structure is read-only; gravity is not structure (a tilted or moving mount)
    writable = {r.name for r in structure if r.writable}
    assert structure and writable == {'robot.gravity'}


def test_doc_parameters_md_is_generated_from_the_tables():
    text = (ROOT / 'doc' / 'parameters.md').read_text()
    assert text == parameters_markdown(), 'run: python scripts/gen_parameters_doc.py'
    for row in SETTINGS + MODEL_PARAMETERS:
        assert f'| `{row.name}` |' in text


@pytest.mark.parametrize(
    'name, value, given',
    [
        ('payload.com', '[0, 0, 0.1]', "a string ('[0, 0, 0.1]')"),
        ('payload.com', [b'a', b'b', b'c'], 'a byte array'),
        ('payload.com', [True, False, True], 'a bool array'),
        ('payload.com', ['0', '0', '1'], 'a string array'),
        ('payload.mass', '1.0', "a string ('1.0')"),
        ('payload.mass', True, 'a bool (True)'),
        ('publish_feedforward', 1, 'an integer (1)'),
        ('command_joints', 'joint1', "a string ('joint1')"),
        ('friction.viscous', [0.1, 'x'], 'a mixed array'),
    ],
)
def test_type_errors_name_the_given_type(name, value, given):
    with pytest.raises(ModelError) as exc:
        check_parameter(name, value)
    assert exc.value.key == name
    assert f'got {given}' in exc.value.reason


@pytest.mark.parametrize(
    'name, value',
    [
        ('state_timeout', 1e-300),
        ('state_timeout', 0.0),
        ('payload.mass', 1e308),
        ('payload.mass', -0.1),
        ('robot.joint1.mass', -1.0),
        ('payload.com', [0.0, 0.0, 1e308]),
        ('contact.force', [0.0, float('nan'), 0.0]),
        ('mass_matrix_decimation', 0),
        ('friction.velocity_threshold', 0.0),
        ('stale_command', 'sometimes'),
    ],
)
def test_absurd_values_are_rejected_by_the_ranges(name, value):
    with pytest.raises(ModelError) as exc:
        check_parameter(name, value)
    assert exc.value.key == name


def test_numbers_take_integers_and_doubles_arrays_included():
    assert check_parameter('payload.mass', 2) == 2.0
    assert check_parameter('payload.com', array.array('q', [0, 0, 1])) == (0.0, 0.0, 1.0)
    assert check_parameter('payload.com', array.array('d', [0, 0.5, 1])) == (0.0, 0.5, 1.0)
    assert check_parameter('robot.shoulder.inertia', [1] * 6) == (1.0,) * 6
    assert parameter_spec('robot.locked_joints.finger').name == 'robot.locked_joints.<joint>'
    assert parameter_spec('robot.tool.xyz').length == 3
    assert parameter_spec('no_such_thing') is None


def test_logic_refuses_a_startup_value_out_of_range_naming_it():
    with pytest.raises(ModelError, match='state_timeout'):
        rr_logic(state_timeout=1e-300)
    logic = rr_logic()
    with pytest.raises(ModelError, match='payload.mass'):
        logic.propose({'payload.mass': 1e308})
    with pytest.raises(ModelError, match="did you mean 'state_timeout'"):
        logic.propose({'state_timout': 1.0})


# ----------------------------------------------------------------------------- command_joints
def test_command_order_reorders_and_selects():
    np.testing.assert_array_equal(command_order(['a', 'b', 'c'], ['c', 'a']), [2, 0])
    assert command_order(['a', 'b'], []) is None
    with pytest.raises(ModelError, match="'x' is not a joint of the model") as exc:
        command_order(['a', 'b'], ['b', 'x'])
    assert exc.value.key == 'command_joints'
    with pytest.raises(ModelError, match='listed twice'):
        command_order(['a', 'b'], ['a', 'a'])


def test_logic_command_in_command_joints_order():
    logic = rr_logic(command_joints=['joint2', 'joint1'])
    out = logic.on_joint_state(NAMES, [0.3, -0.2], [0.1, 0.4], 0.0, 0.0)
    np.testing.assert_array_equal(logic.command(out.tau), out.tau[::-1])
    assert logic.zero_command() == [0.0, 0.0]
    assert rr_logic(command_joints=['joint2']).zero_command() == [0.0]
    with pytest.raises(ModelError, match="'elbow' is not a joint") as exc:
        rr_logic(command_joints=['joint1', 'elbow'])
    assert exc.value.key == 'command_joints'


# ----------------------------------------------------------------------------- stale_command
def test_command_gate_zero_once_per_stale_stretch_hold_never():
    gate = CommandGate()
    assert not gate.expire(True, 'zero')  # nothing commanded yet: nothing to cancel
    gate.commanded()
    assert not gate.expire(False, 'zero')
    assert gate.expire(True, 'zero')
    assert not gate.expire(True, 'zero')  # once, then nothing until fresh commands
    gate.commanded()
    assert gate.expire(True, 'zero')
    gate.commanded()
    assert not gate.expire(True, 'hold')
    assert not gate.expire(True, 'zero')


def test_command_expired_follows_the_state():
    logic = rr_logic()
    assert logic.command_expired(0.0)  # nothing received
    logic.on_joint_state(['joint1'], [0.1], [], 0.0, 0.0)
    assert logic.command_expired(0.1)  # incomplete
    logic.on_joint_state(['joint2'], [0.1], [], 0.0, 0.1)
    assert not logic.command_expired(0.2)
    assert logic.command_expired(0.61)  # joint1 older than state_timeout 0.5


def test_input_warnings_waiting_and_stale():
    logic = rr_logic()
    assert input_warnings(logic, 0.0) == []  # nothing yet: the startup log says it
    logic.on_joint_state(['joint1', 'jiont2'], [0.1, 0.2], [], 0.0, 0.0)
    ((key, text),) = input_warnings(logic, 0.1)
    assert key == 'waiting_for_joints' and "['joint2']" in text
    logic.on_joint_state(['joint2'], [0.2], [], 0.0, 0.2)
    assert input_warnings(logic, 0.3) == []
    ((key, text),) = input_warnings(logic, 0.65)
    assert key == 'stale_joint_states' and "['joint1']" in text and '0.5 s' in text


# ----------------------------------------------------------------------------- trajectories
def test_annotation_equals_the_closed_form_at_every_point_in_a_shuffled_order():
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.uniform(-2, 2, (25, 2)) for _ in range(3))
    logic = rr_logic()
    shuffled = ['joint2', 'joint1']
    pts = points_of(q[:, ::-1], qd[:, ::-1], qdd[:, ::-1])
    efforts = logic.annotate(shuffled, pts)
    expect = np.array([closed_tau(*s) for s in zip(q, qd, qdd)])
    np.testing.assert_allclose(efforts[:, ::-1], expect, rtol=0, atol=1e-10)
    lib = annotate_efforts(logic.model, shuffled, q[:, ::-1], qd[:, ::-1], qdd[:, ::-1])
    np.testing.assert_array_equal(efforts, lib)
    # empty velocities/accelerations mean zero (gravity only)
    g = logic.annotate(
        NAMES, [SimpleNamespace(positions=[0.3, 0.4], velocities=[], accelerations=[])]
    )
    np.testing.assert_allclose(g[0], dynamics.gravity_torques(logic.model, [0.3, 0.4]), atol=1e-12)


@pytest.mark.parametrize(
    'names, points, reason',
    [
        (['joint1'], [([0.1], [], [])], 'trajectory.missing_joints'),
        (['joint1', 'joint2', 'grip'], [([0.1] * 3, [], [])], 'trajectory.unknown_name'),
        (['joint1', 'joint1'], [([0.1] * 2, [], [])], 'trajectory.duplicate_name'),
        (['joint1', 'joint2'], [], 'trajectory.no_points'),
        (['joint1', 'joint2'], [([0.1, 0.2], [0.0], [])], 'trajectory.length_mismatch'),
        (
            ['joint1', 'joint2'],
            [([0.1, 0.2], [], []), ([0.1], [], [])],
            'trajectory.length_mismatch',
        ),
        (['joint1', 'joint2'], [([0.1, float('nan')], [], [])], 'trajectory.non_finite'),
    ],
)
def test_bad_trajectories_rejected_with_a_reason(names, points, reason):
    logic = rr_logic()
    pts = [SimpleNamespace(positions=p, velocities=v, accelerations=a) for p, v, a in points]
    with pytest.raises(Rejected) as exc:
        logic.annotate(names, pts)
    assert exc.value.reason == reason and reason in TRAJECTORY_REJECTIONS
    assert logic.rejections[reason] == 1


def test_library_annotation_errors():
    model = RobotModel.from_yaml(CONFIG_DIR / 'planar_rr.yaml')
    with pytest.raises(TrajectoryError, match='missing'):
        annotate_efforts(model, ['joint1'], [[0.0]], [[0.0]], [[0.0]])
    with pytest.raises(TrajectoryError, match='not in the model'):
        annotate_efforts(model, ['joint1', 'joint2', 'x'], [[0.0] * 3], [[0.0] * 3], [[0.0] * 3])


def test_cli_annotate_writes_the_trajectory_with_efforts(tmp_path, capsys):
    traj = {
        'joint_names': ['joint2', 'joint1'],
        'points': [
            {
                'positions': [0.4, 0.3],
                'velocities': [0.2, -0.1],
                'accelerations': [1.0, 0.5],
                'time_from_start': {'sec': 1, 'nanosec': 0},
            },
            {'positions': [0.1, -0.3]},
        ],
    }
    src = tmp_path / 'traj.yaml'
    src.write_text(yaml.safe_dump(traj))
    out = tmp_path / 'out.yaml'
    assert (
        cli.main(
            ['annotate', '--config', 'planar_rr', '--trajectory', str(src), '--out', str(out)]
        )
        == 0
    )
    got = yaml.safe_load(out.read_text())
    assert got['joint_names'] == ['joint2', 'joint1']
    assert got['points'][0]['time_from_start'] == {'sec': 1, 'nanosec': 0}
    t0 = closed_tau([0.3, 0.4], [-0.1, 0.2], [0.5, 1.0])
    np.testing.assert_allclose(got['points'][0]['effort'], t0[::-1], atol=1e-10)
    t1 = closed_tau([-0.3, 0.1], [0.0, 0.0], [0.0, 0.0])
    np.testing.assert_allclose(got['points'][1]['effort'], t1[::-1], atol=1e-10)
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump({'joint_names': ['joint1'], 'points': [{'positions': [0.0]}]}))
    assert cli.main(['annotate', '--config', 'planar_rr', '--trajectory', str(bad)]) == 2
    assert 'missing' in capsys.readouterr().err


# ----------------------------------------------------------------------------- xacro
def expanded_model():
    return RobotModel.from_urdf(EXPANDED.read_text(), 'left_base_link', 'left_tool0')


def same_dynamics(a, b):
    assert a.joint_names == b.joint_names
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, qd, qdd = (rng.uniform(-2, 2, a.dof) for _ in range(3))
        np.testing.assert_allclose(
            dynamics.inverse_dynamics(a, q, qd, qdd),
            dynamics.inverse_dynamics(b, q, qd, qdd),
            rtol=0,
            atol=1e-12,
        )
    np.testing.assert_allclose(a.effort_limits, b.effort_limits)
    np.testing.assert_allclose(a.friction.viscous, b.friction.viscous)


def test_xacro_file_equals_the_expanded_urdf():
    pytest.importorskip('xacro')
    model = RobotModel.from_description_file(
        XACRO, 'left_base_link', 'left_tool0', xacro_args=XACRO_ARGS
    )
    same_dynamics(model, expanded_model())
    assert model.total_mass == pytest.approx(2.0 + 1.2 + 0.7)
    urdf = RobotModel.from_description_file(EXPANDED, 'left_base_link', 'left_tool0')
    same_dynamics(urdf, expanded_model())
    # the default arguments: no prefix, a 0.5 kg tool
    default = RobotModel.from_description_file(XACRO, 'base_link', 'tool0')
    assert default.total_mass == pytest.approx(2.0 + 1.2 + 0.5)


def test_description_file_errors_name_the_parameter(tmp_path):
    with pytest.raises(ModelError) as exc:
        RobotModel.from_description_file(tmp_path / 'nope.urdf', 'a', 'b')
    assert exc.value.key == 'robot.description_file' and 'no such file' in exc.value.reason
    with pytest.raises(ModelError) as exc:
        RobotModel.from_description_file(EXPANDED, 'a', 'b', xacro_args={'x': '1'})
    assert exc.value.key == 'robot.xacro_args'
    broken = tmp_path / 'broken.xacro'
    broken.write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="${nope}"/></robot>'
    )
    with pytest.raises(ModelError, match='xacro failed') as exc:
        RobotModel.from_description_file(broken, 'a', 'b')


def test_node_description_file_source_with_xacro_args():
    pytest.importorskip('xacro')
    flat = {
        'robot.source': 'urdf',
        'robot.root_link': 'left_base_link',
        'robot.tip_link': 'left_tool0',
        'robot.description_file': str(XACRO),
        'robot.xacro_args': ['prefix:=left_', 'tool_mass:=0.7'],
    }
    logic = InverseDynamicsLogic(flat)
    same_dynamics(logic.model, expanded_model())
    with pytest.raises(ModelError, match='name:=value'):
        InverseDynamicsLogic({**flat, 'robot.xacro_args': ['prefix=left_']})
    with pytest.raises(ModelError, match='not both'):
        InverseDynamicsLogic({**flat, 'robot_description': EXPANDED.read_text()})


def test_urdf_source_checked_at_startup():
    with pytest.raises(ModelError) as exc:
        InverseDynamicsLogic({'robot.source': 'urdf', 'robot.root_link': 'base_link'})
    assert exc.value.key == 'robot.tip_link'
    # the topic route without a description yet: no model, waiting
    logic = InverseDynamicsLogic(
        {
            'robot.source': 'urdf',
            'robot.root_link': 'left_base_link',
            'robot.tip_link': 'left_tool0',
        }
    )
    assert logic.model is None


def test_identical_description_is_not_rebuilt():
    flat = {
        'robot.source': 'urdf',
        'robot.root_link': 'left_base_link',
        'robot.tip_link': 'left_tool0',
    }
    logic = InverseDynamicsLogic(flat)
    xml = EXPANDED.read_text()
    model = logic.on_description(xml)
    assert model is not None and logic.model_generation == 1
    assert logic.on_description(xml) is None
    assert logic.model is model and logic.model_generation == 1
    with pytest.raises(Rejected):
        logic.on_description('<robot name="x"/>')
    assert logic.model is model


def test_cli_info_on_a_xacro_file(capsys):
    pytest.importorskip('xacro')
    argv = [
        'info',
        '--config',
        str(XACRO),
        '--root',
        'left_base_link',
        '--tip',
        'left_tool0',
        '--xacro-arg',
        'prefix:=left_',
        '--xacro-arg',
        'tool_mass:=0.7',
        '--json',
    ]
    assert cli.main(argv) == 0
    assert 'left_shoulder' in capsys.readouterr().out
    assert cli.main(['info', '--config', str(XACRO)]) == 2
    assert '--root and --tip' in capsys.readouterr().err


# ----------------------------------------------------------------------------- loud configuration
def test_params_files_from_the_command_line():
    argv = [
        'node',
        '--ros-args',
        '-r',
        '__node:=x',
        '--params-file',
        'a.yaml',
        '--',
        '--params-file',
        'not_ros.yaml',
        '--ros-args',
        '--params-file',
        'b.yaml',
    ]
    assert params_files(argv) == ['a.yaml', 'b.yaml']


@pytest.mark.parametrize(
    'entry, fqn, match',
    [
        ('/**', '/ns/idn', True),
        ('**', '/idn', True),
        ('idn', '/idn', True),
        ('/idn', '/idn', True),
        ('inverse_dynamics', '/idn', False),
        ('/ns/*', '/ns/idn', True),
        ('/ns/*', '/other/idn', False),
        ('/**/idn', '/a/b/idn', True),
        ('idn', '/ns/idn', False),
    ],
)
def test_params_file_entries_match_like_rcl(entry, fqn, match):
    assert entry_matches(entry, fqn) is match


def test_params_file_without_an_entry_for_the_node_is_named(tmp_path):
    f = tmp_path / 'arm.yaml'
    f.write_text(
        yaml.safe_dump({'inverse_dynamics': {'ros__parameters': {'payload': {'mass': 1.0}}}})
    )
    (warning,) = params_file_warnings([str(f)], '/my_idn')
    assert str(f) in warning and "['inverse_dynamics']" in warning and "'/my_idn'" in warning
    assert params_file_warnings([str(f)], '/inverse_dynamics') == []


def test_unknown_parameters_get_the_closest_valid_name():
    warnings = unknown_parameter_warnings(
        ['state_timout', 'payloads.mass', 'robot.joint1.mass', 'robot.joint1.mas', 'zzz_qqq'],
        ['joint1', 'joint2'],
    )
    text = '\n'.join(warnings)
    assert "'state_timout' (ignored); did you mean 'state_timeout'?" in text
    assert "'payloads.mass' (ignored); did you mean 'payload.mass'?" in text
    assert "'robot.joint1.mas' (ignored); did you mean 'robot.joint1.mass'?" in text
    assert "'zzz_qqq' (ignored)" in text and len(warnings) == 4
    assert unknown_parameter_warnings(['qos_overrides./x.subscription.depth'], []) == []


def test_diagnostics_show_the_last_rejected_description():
    flat = {'robot.source': 'urdf', 'robot.root_link': 'left_base_link', 'robot.tip_link': 'nope'}
    logic = InverseDynamicsLogic(flat)
    with pytest.raises(Rejected):
        logic.on_description(EXPANDED.read_text())
    ((name, level, message, values),) = logic.diagnostics(0.0)
    assert name == 'model' and 'rejected' in message and 'nope' in message
    assert 'nope' in values['last_rejection.robot_description.invalid']


def test_trajectory_rejections_truncate_names_and_catch_non_finite_efforts():
    logic = rr_logic()
    long = 'x' * 100_000
    pts = [SimpleNamespace(positions=[0.0] * 3, velocities=[], accelerations=[])]
    with pytest.raises(Rejected) as exc:
        logic.annotate(['joint1', 'joint2', long], pts)
    assert len(exc.value.detail) < 200
    huge = [SimpleNamespace(positions=[0.0, 0.0], velocities=[1e200, 1e200], accelerations=[])]
    with pytest.raises(Rejected) as exc:
        logic.annotate(NAMES, huge)
    assert exc.value.reason == 'trajectory.non_finite' and 'effort' in exc.value.detail


def test_failure_doc_lists_every_trajectory_rejection():
    from newton_euler_ros.node.trajectory import TRAJECTORY_REJECTIONS

    text = (ROOT / 'doc' / 'failure_behaviour.md').read_text()
    for reason in TRAJECTORY_REJECTIONS:
        assert f'| `{reason}` |' in text, reason
