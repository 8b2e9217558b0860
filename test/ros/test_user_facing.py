"""
What a new user reads: a wait is named until it ends, a stale state is warned once.

On the ``robot_description`` topic route the node says "waiting for robot_description" and
"ready" once a model is in (not "ready" at startup); the joint_states subscription's node
is named for its role and ``/diagnostics`` names it; a stale state is warned once, its end
once, and ``/diagnostics`` counts the stretches; a configured lifecycle node's hint for a
``robot.*`` change is cleanup, set, configure.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from helpers import CONFIG_DIR
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import unique_name
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
import pytest
from rclpy.qos import DurabilityPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

pytestmark = pytest.mark.ros

URDF = Path(__file__).resolve().parents[1] / 'urdf' / 'arm_fixed.urdf'
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def _lines(output: str, ending: str) -> int:
    return sum(1 for line in output.splitlines() if line.rstrip().endswith(ending))


def _input_status(probe: Probe, node: str):
    statuses = [
        s for msg in probe.received['/diagnostics'] for s in msg.status
        if s.name == f'{node}: input'
    ]
    return {kv.key: kv.value for kv in statuses[-1].values} if statuses else None


@contextmanager
def _started(module: str, first_line: str, *ros_args: str):
    """Yield ``(name, proc, probe)`` once the node printed ``first_line``; stop both after."""
    name = unique_name('idn_user')
    proc = NodeProcess.module(module, name, *(a.format(name=name) for a in ros_args))
    probe = Probe(unique_name('user_probe'))
    probe.subscribe('/diagnostics', DiagnosticArray)
    try:
        assert proc.wait_for_output(first_line, 60), proc.output()
        yield name, proc, probe
    finally:
        probe.close()
        proc.close()


def test_the_description_topic_route_waits_then_says_ready_once():
    with _started(
        'inverse_dynamics_node', 'waiting for robot_description',
        '-p', 'robot.source:=urdf', '-p', 'robot.root_link:=base_link',
        '-p', 'robot.tip_link:=tool0', '-r', 'robot_description:=/{name}/robot_description',
    ) as (name, proc, probe):
        probe.spin_for(1.0)
        assert _lines(proc.output(), ': ready') == 0, proc.output()
        probe.publish(f'/{name}/robot_description', String(data=URDF.read_text()), LATCHED)
        assert proc.wait_for_output('model built from robot_description', 30), proc.output()
        assert probe.wait_for(lambda: _lines(proc.output(), ': ready') == 1, 10), proc.output()
        # the joint_states subscription's node: visible, named for its role, named in /diagnostics
        aux = f'{name}_joint_states_subscriber'
        assert probe.wait_for(
            lambda: aux in [n for n, _ in probe.node.get_node_names_and_namespaces()], 10
        )
        assert probe.wait_for(lambda: _input_status(probe, name) is not None, 10)
        assert _input_status(probe, name)['joint_states.subscribed_on'] == f'/{aux}'
        probe.spin_for(1.0)
        assert _lines(proc.output(), ': ready') == 1, proc.output()


def test_a_stale_state_is_warned_once_and_its_end_once():
    with _started(
        'inverse_dynamics_node', 'ready', '--params-file', str(CONFIG_DIR / 'planar_rr.yaml'),
        '-p', 'state_timeout:=0.1', '-p', 'diagnostics_period:=0.2',
        '-r', 'joint_states:=/{name}/joint_states',
    ) as (name, proc, probe):
        topic = f'/{name}/joint_states'
        assert probe.wait_connected(topic, JointState)

        def stream(seconds: float) -> None:
            for _ in range(int(seconds * 50)):
                probe.publish(topic, joint_state(['joint1', 'joint2'], [0.1, 0.2], [0.0, 0.0]))
                probe.spin_for(0.02)

        stream(1.0)
        probe.spin_for(6.5)  # the old node repeated the warning every 5 s, with "(+N more)"
        out = proc.output()
        assert out.count('stale joint_states:') == 1, out
        assert 'more)' not in out and 'fresh again' not in out, out
        assert _input_status(probe, name)['joint_states.stale_episodes'] == '1'
        stream(1.0)
        probe.spin_for(0.5)  # fresh again, then stale again: a second stretch
        out = proc.output()
        assert out.count('joint_states fresh again') == 1, out
        assert out.count('stale joint_states:') == 2, out
        assert probe.wait_for(
            lambda: _input_status(probe, name)['joint_states.stale_episodes'] == '2', 5
        )


def test_the_configured_lifecycle_node_says_cleanup_set_configure():
    with _started(
        'lifecycle_node', 'unconfigured', '--params-file', str(CONFIG_DIR / 'planar_rr.yaml')
    ) as (name, proc, probe):
        done = probe.call(
            ChangeState, f'/{name}/change_state',
            ChangeState.Request(transition=Transition(id=Transition.TRANSITION_CONFIGURE)),
            timeout=30,
        )
        assert done.success, proc.output()
        res = probe.set_parameters(name, {'robot.joint1.mass': 3.0})
        assert not res.successful
        assert 'cleanup, set it, configure again' in res.reason, res.reason
        assert 'restart' not in res.reason
