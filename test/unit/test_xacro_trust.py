"""
xacro is code: what expanding a description file may and may not do.

The operator's file runs like a script (its payloads are live: the first test proves it), but
``robot.xacro_args`` values are literal strings, the node's runtime routes never reach
xacro (``check_runtime_change``; the ROS side: ``test/ros/test_trust.py``), and the child
process that expands a file refuses includes from outside its folder, recursive includes,
macro bombs, runaway memory and output, and is killed after its timeout.
"""

from pathlib import Path

from helpers.xacro_attacks import args_xacro
from helpers.xacro_attacks import evil_xacro
from helpers.xacro_attacks import markers
from helpers.xacro_attacks import payloads
from newton_euler_ros.model import ModelError
from newton_euler_ros.node.logic import InverseDynamicsLogic
from newton_euler_ros.node.settings import check_runtime_change
from newton_euler_ros.node.settings import STARTUP_ONLY
from newton_euler_ros.urdf import read_description_file
from newton_euler_ros.urdf import XacroLimits
import pytest

pytest.importorskip('xacro')

XACRO_ARM = Path(__file__).resolve().parents[1] / 'urdf' / 'xacro_arm' / 'arm.urdf.xacro'
ROBOT = (
    '<?xml version="1.0"?>\n<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
    '{body}\n  <link name="base_link"/>\n</robot>\n'
)


def _write(folder: Path, name: str, body: str) -> Path:
    path = folder / name
    path.write_text(ROBOT.format(body=body))
    return path


def _refusal(path: Path, limits: XacroLimits | None = None) -> str:
    with pytest.raises(ModelError) as info:
        read_description_file(path, limits=limits)
    assert info.value.key == 'robot.description_file'
    return str(info.value)


def test_the_payloads_run_when_the_operator_expands_such_a_file(tmp_path):
    """The operator's file is code, like a launch file: the payloads below are real."""
    marker = tmp_path / 'marker'
    read_description_file(evil_xacro(tmp_path, marker))
    assert all(m.exists() for m in markers(marker))


@pytest.mark.parametrize('name', sorted(payloads(Path('m'))))
def test_xacro_args_are_literal_strings(tmp_path, name):
    marker = tmp_path / 'marker'
    value = payloads(marker)[name]
    urdf = read_description_file(args_xacro(tmp_path), {'a': value})
    assert not any(m.exists() for m in markers(marker))
    escaped = value.replace("'", '&quot;').replace('"', '&quot;')
    # the value comes out as text: in the name, through a property, through xacro.arg()
    assert urdf.count(value[:40]) + urdf.count(escaped[:40]) >= 3


def test_an_eval_substitution_in_an_argument_is_not_run(tmp_path):
    marker = tmp_path / 'marker_eval'
    value = f"$(eval open('{marker}', 'w'))"
    try:
        read_description_file(args_xacro(tmp_path), {'a': value})
    except ModelError:
        pass  # refused ("Unknown substitution command") or kept as text: never run
    assert not marker.exists()


@pytest.mark.parametrize('name', sorted(STARTUP_ONLY))
def test_startup_only_parameters_are_refused_at_runtime(name):
    with pytest.raises(ModelError) as info:
        check_runtime_change(name)
    assert info.value.key == name and 'only at startup' in str(info.value)
    check_runtime_change('payload.mass')  # the others pass on to their own checks


def test_the_lifecycle_hint_says_cleanup_set_configure():
    from newton_euler_ros.configs import config_path
    from newton_euler_ros.parameters import flatten
    from newton_euler_ros.parameters import load_params_file

    logic = InverseDynamicsLogic(flatten(load_params_file(config_path('planar_rr'))))
    with pytest.raises(ModelError, match='cleanup, set it, configure'):
        logic.propose({'robot.joint1.mass': 2.0}, lifecycle=True)
    with pytest.raises(ModelError, match='restart it with another params file'):
        logic.propose({'robot.joint1.mass': 2.0})


@pytest.mark.parametrize('target', ['/etc/passwd', '../../../../../../etc/passwd'])
def test_an_include_from_outside_the_folder_is_refused(tmp_path, target):
    path = _write(tmp_path, 'a.urdf.xacro', f'  <xacro:include filename="{target}"/>')
    text = _refusal(path)
    assert 'outside the folder' in text and 'passwd' in text and 'root:' not in text


def test_load_yaml_from_outside_the_folder_is_refused(tmp_path):
    body = "  <xacro:property name=\"y\" value=\"${xacro.load_yaml('/etc/passwd')}\"/>" \
        '\n  <link name="${y}"/>'
    text = _refusal(_write(tmp_path, 'y.urdf.xacro', body))
    assert 'outside the folder' in text and 'root:' not in text


def test_an_include_inside_the_folder_is_fine():
    assert '<link name="left_upper">' in read_description_file(
        XACRO_ARM, {'prefix': 'left_'}
    )


def test_recursive_includes_are_refused(tmp_path):
    _write(tmp_path, 'b.xacro', '  <xacro:include filename="a.urdf.xacro"/>')
    a = _write(tmp_path, 'a.urdf.xacro', '  <xacro:include filename="b.xacro"/>')
    assert 'recursive xacro:include' in _refusal(a)
    itself = _write(tmp_path, 'self.urdf.xacro', '  <xacro:include filename="self.urdf.xacro"/>')
    assert 'recursive xacro:include' in _refusal(itself)


def _macro_bomb(levels: int) -> str:
    """Macro m<k> calls m<k-1> twice: 2^levels expansions."""
    macros = ['  <xacro:macro name="m0" params=""><link name="x"/></xacro:macro>']
    for k in range(1, levels + 1):
        macros.append(
            f'  <xacro:macro name="m{k}" params=""><xacro:m{k - 1}/><xacro:m{k - 1}/>'
            '</xacro:macro>'
        )
    macros.append(f'  <xacro:m{levels}/>')
    return '\n'.join(macros)


def test_a_macro_bomb_is_refused_by_its_count(tmp_path):
    path = _write(tmp_path, 'bomb.urdf.xacro', _macro_bomb(40))
    assert 'more than 20000 macro expansions' in _refusal(path)


def test_a_macro_bomb_under_the_count_is_stopped_by_the_timeout(tmp_path):
    path = _write(tmp_path, 'bomb.urdf.xacro', _macro_bomb(40))
    limits = XacroLimits(timeout=2.0, macro_calls=10**12)
    text = _refusal(path, limits)
    assert 'took longer than 2 s' in text or 'CPU time limit' in text


def test_a_recursive_macro_is_refused(tmp_path):
    body = '  <xacro:macro name="m" params=""><xacro:m/></xacro:macro>\n  <xacro:m/>'
    text = _refusal(_write(tmp_path, 'loop.urdf.xacro', body))
    assert 'nesting too deep' in text or 'more than' in text


def test_runaway_memory_is_refused(tmp_path):
    body = "  <link name=\"${'x' * 4000000000}\"/>"
    text = _refusal(_write(tmp_path, 'mem.urdf.xacro', body))
    assert 'memory' in text.lower()


def test_an_expansion_larger_than_the_output_bound_is_refused():
    text = _refusal(XACRO_ARM, XacroLimits(output=500))
    assert 'more than 500' in text and 'refused' in text
