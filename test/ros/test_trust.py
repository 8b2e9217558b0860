"""
What a DDS peer can make the node run: nothing.

A xacro file is code, so the node expands one only from its command line or params file.
Every runtime route a peer has is tried with three live payloads (``helpers.xacro_attacks``:
each ``touch``es a marker file when evaluated): the lifecycle node's parameters while
unconfigured, then configure (and the payload file as text on ``robot_description``); every
string parameter of the plain node, and ``robot_description``; the values of
``robot.xacro_args`` (literal strings). No marker may appear.
"""

from __future__ import annotations

from helpers import CONFIG_DIR
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import unique_name
from helpers.xacro_attacks import args_xacro
from helpers.xacro_attacks import evil_xacro
from helpers.xacro_attacks import markers
from helpers.xacro_attacks import payloads
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
import pytest
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import DescribeParameters
from rcl_interfaces.srv import ListParameters
from rclpy.qos import DurabilityPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from std_msgs.msg import String
import yaml

pytestmark = pytest.mark.ros
pytest.importorskip('xacro')

CONFIG = str(CONFIG_DIR / 'planar_rr.yaml')
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def _nothing_ran(marker) -> None:
    ran = [m.name for m in markers(marker) if m.exists()]
    assert not ran, f'a payload ran: {ran}'


def test_lifecycle_parameters_and_configure_run_nothing(tmp_path):
    marker = tmp_path / 'marker'
    evil = evil_xacro(tmp_path, marker)
    name = unique_name('idn_trust_lc')
    proc = NodeProcess.module(
        'lifecycle_node', name, '--params-file', CONFIG,
        '-r', f'robot_description:=/{name}/robot_description',
    )
    probe = Probe(unique_name('trust_probe'))
    try:
        assert proc.wait_for_output('unconfigured', 60), proc.output()
        attack = {
            'robot.source': 'urdf',
            'robot.root_link': 'base_link',
            'robot.tip_link': 'tool0',
            'robot.description_file': str(evil),
            'robot.xacro_args': [f'a:={v}' for v in payloads(marker).values()],
            'robot_description_timeout': 2.0,
        }
        atomic = probe.set_parameters(name, attack)
        results = dict(zip(attack, probe.set_parameters(name, attack, atomic=False)))
        probe.publish(f'/{name}/robot_description', String(data=evil.read_text()), LATCHED)
        done = probe.call(
            ChangeState, f'/{name}/change_state',
            ChangeState.Request(transition=Transition(id=Transition.TRANSITION_CONFIGURE)),
            timeout=30,
        )
        _nothing_ran(marker)
        assert not atomic.successful  # atomically: all refused
        for key in ('robot.description_file', 'robot.xacro_args'):
            assert not results[key].successful, key
            assert 'read-only' in results[key].reason, results[key].reason
        assert results['robot.source'].successful  # data, not code: still settable
        assert not done.success  # the payload file is no URDF (its link names repeat)
        assert 'robot_description' in proc.output()
    finally:
        probe.close()
        proc.close()
    _nothing_ran(marker)


def _writable_text_parameters(probe: Probe, node: str) -> dict[str, int]:
    names = probe.call(
        ListParameters, f'/{node}/list_parameters', ListParameters.Request()
    ).result.names
    req = DescribeParameters.Request(names=list(names))
    described = probe.call(DescribeParameters, f'/{node}/describe_parameters', req).descriptors
    text = (ParameterType.PARAMETER_STRING, ParameterType.PARAMETER_STRING_ARRAY)
    return {d.name: d.type for d in described if d.type in text}


def test_every_text_parameter_of_the_running_node_runs_nothing(tmp_path):
    marker = tmp_path / 'marker'
    evil = evil_xacro(tmp_path, marker)
    name = unique_name('idn_trust')
    proc = NodeProcess.module('inverse_dynamics_node', name, '--params-file', CONFIG)
    probe = Probe(unique_name('trust_probe'))
    try:
        assert proc.wait_for_output('ready', 60), proc.output()
        targets = _writable_text_parameters(probe, name)
        assert {'robot.description_file', 'robot.xacro_args', 'robot_description'} <= set(targets)
        for value in [str(evil), evil.read_text(), *payloads(marker).values()]:
            sets = {
                k: ([value] if t == ParameterType.PARAMETER_STRING_ARRAY else value)
                for k, t in targets.items()
            }
            results = dict(zip(sets, probe.set_parameters(name, sets, atomic=False)))
            _nothing_ran(marker)
            for key in ('robot.description_file', 'robot.xacro_args'):
                assert not results[key].successful
        assert proc.alive()
    finally:
        probe.close()
        proc.close()
    _nothing_ran(marker)


def test_xacro_args_are_passed_as_literal_strings(tmp_path):
    marker = tmp_path / 'marker'
    value = ' '.join(payloads(marker).values())
    params = tmp_path / 'args.yaml'
    params.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'robot': {
        'source': 'urdf', 'root_link': 'base_link', 'tip_link': 'tool0',
        'description_file': str(args_xacro(tmp_path)), 'xacro_args': [f'a:={value}'],
    }}}}))
    name = unique_name('idn_trust_args')
    proc = NodeProcess.module('inverse_dynamics_node', name, '--params-file', str(params))
    try:
        assert proc.wait_for_output('ready', 60), proc.output()
        assert "1 joints ['j1']" in proc.output()
        _nothing_ran(marker)
    finally:
        proc.close()
    _nothing_ran(marker)
