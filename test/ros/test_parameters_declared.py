"""
Every row of the settings tables answers over DDS: list, describe, get, before and after a set.

The rows the node declares for a DH robot: every node setting, every writable model row
(``friction.*``, ``payload.*``, ``contact.*``, ``armature``) and the ``robot.*`` rows of
its params file. Empty-array defaults (``armature``, ``external_torque.threshold``) were not
declared at all ("Parameter not set", "Type: not set"). A list that mixes integers and
doubles arrives from ``ros2 param set`` as a string and is read as the doubles it means.
"""

from __future__ import annotations

from helpers import CONFIG_DIR
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import unique_name
from newton_euler_ros.node.settings import MODEL_PARAMETERS
from newton_euler_ros.node.settings import SETTINGS
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
import pytest
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import DescribeParameters
from rcl_interfaces.srv import GetParameters
from rcl_interfaces.srv import ListParameters

pytestmark = pytest.mark.ros

CONFIG = CONFIG_DIR / 'planar_rr.yaml'


def _expected_names() -> list[str]:
    names = [s.name for s in SETTINGS]
    names += [s.name for s in MODEL_PARAMETERS if s.writable]
    names += [k for k in flatten(load_params_file(CONFIG)) if k.startswith('robot.')]
    return sorted(set(names))


class _Answers:
    """list/describe/get of one node through its parameter services."""

    def __init__(self, probe: Probe, node: str):
        self.probe, self.node = probe, node

    def listed(self) -> set[str]:
        res = self.probe.call(
            ListParameters, f'/{self.node}/list_parameters', ListParameters.Request()
        )
        return set(res.result.names)

    def described(self, names) -> dict:
        req = DescribeParameters.Request(names=list(names))
        res = self.probe.call(DescribeParameters, f'/{self.node}/describe_parameters', req)
        return dict(zip(names, res.descriptors))

    def values(self, names) -> dict:
        req = GetParameters.Request(names=list(names))
        res = self.probe.call(GetParameters, f'/{self.node}/get_parameters', req)
        return dict(zip(names, res.values))

    def check_all(self, names) -> dict:
        """Assert every name is listed, typed and has a value; return the values."""
        missing = sorted(set(names) - self.listed())
        assert not missing, f'not in list_parameters: {missing}'
        untyped = [n for n, d in self.described(names).items()
                   if d.type == ParameterType.PARAMETER_NOT_SET]
        assert not untyped, f'describe_parameters says "not set": {untyped}'
        values = self.values(names)
        unset = [n for n, v in values.items() if v.type == ParameterType.PARAMETER_NOT_SET]
        assert not unset, f'get_parameters says "not set": {unset}'
        return values


@pytest.mark.parametrize('module', ['inverse_dynamics_node', 'lifecycle_node'])
def test_every_row_is_declared_described_and_readable(module):
    name = unique_name('idn_decl')
    proc = NodeProcess.module(module, name, '--params-file', str(CONFIG))
    probe = Probe(unique_name('decl_probe'))
    try:
        assert proc.wait_for_output('ready' if module == 'inverse_dynamics_node'
                                    else 'unconfigured', 60), proc.output()
        answers = _Answers(probe, name)
        names = _expected_names()
        before = answers.check_all(names)
        for row in ('armature', 'external_torque.threshold'):
            assert before[row].type == ParameterType.PARAMETER_DOUBLE_ARRAY
            assert list(before[row].double_array_value) == []
        sets = {
            'armature': [0.1, 0.2],
            'external_torque.threshold': [5.0, 4.0],
            'payload.com': '[0, 0, 0.1]',  # what ros2 param set sends for a mixed list
            'friction.viscous': [1, 2],  # an integer array
        }
        results = probe.set_parameters(name, sets, atomic=False)
        assert all(r.successful for r in results), [r.reason for r in results]
        after = answers.check_all(names)
        doubles = {k: list(after[k].double_array_value) for k in sets}
        assert doubles == {
            'armature': [0.1, 0.2],
            'external_torque.threshold': [5.0, 4.0],
            'payload.com': [0.0, 0.0, 0.1],
            'friction.viscous': [1.0, 2.0],
        }
        assert all(after[k].type == ParameterType.PARAMETER_DOUBLE_ARRAY for k in sets)
        described = answers.described(list(sets))
        assert all(d.type == ParameterType.PARAMETER_DOUBLE_ARRAY for d in described.values())
        assert 'reflected rotor inertia' in described['armature'].description
        # a string that is not a list of numbers is refused, saying how to write it
        bad = probe.set_parameters(name, {'payload.com': '[0, zero, 0.1]'}, atomic=False)[0]
        assert not bad.successful and '[0.0, 0.0, 0.1]' in bad.reason
    finally:
        probe.close()
        proc.close()
