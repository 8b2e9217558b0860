"""
The managed node over real DDS.

Configure fails on a bad config and stays unconfigured, configure/activate/deactivate/cleanup
do what they say, SIGINT ends it cleanly.
"""

from __future__ import annotations

from helpers import CONFIG_DIR
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from lifecycle_msgs.msg import State
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from lifecycle_msgs.srv import GetState
from newton_euler_ros import dynamics
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.ros

NAMES = ['joint1', 'joint2']


def test_lifecycle_transitions():
    name = unique_name('idn_lc')
    proc = NodeProcess.module(
        'lifecycle_node',
        name,
        '--params-file',
        str(CONFIG_DIR / 'planar_rr.yaml'),
        '-p',
        'robot.joint1.mass:=-1.0',
        '-r',
        f'joint_states:=/{name}/joint_states',
    )
    probe = Probe(unique_name('lc_probe'))
    ff_topic = f'/{name}/feedforward'
    probe.subscribe(ff_topic, JointState)
    stamps = iter(np.arange(100.0, 1000.0, 0.01))

    def state():
        return probe.call(GetState, f'/{name}/get_state', GetState.Request()).current_state.id

    def change(tid):
        return probe.call(
            ChangeState,
            f'/{name}/change_state',
            ChangeState.Request(transition=Transition(id=tid)),
            timeout=10,
        ).success

    def outputs_for(q, qd, tries=8, wait=0.15):
        """Publish states; return the feedforwards that came back for them."""
        sent = []
        for _ in range(tries):
            st = float(next(stamps))
            sent.append(st)
            probe.publish(f'/{name}/joint_states', joint_state(NAMES, q, qd, st))
            probe.spin_for(wait)
        return [
            m for m in probe.received[ff_topic] if any(abs(stamp_of(m) - s) < 1e-9 for s in sent)
        ]

    try:
        assert proc.wait_for_output('unconfigured', 30), proc.output()
        assert state() == State.PRIMARY_STATE_UNCONFIGURED
        # a bad configuration: the transition fails with the reason, the node stays unconfigured
        assert change(Transition.TRANSITION_CONFIGURE) is False
        assert state() == State.PRIMARY_STATE_UNCONFIGURED
        assert 'configure failed: robot.joint1.mass' in proc.output()
        # unconfigured: the structure may be changed; then configure succeeds
        res = probe.set_parameters(name, {'robot.joint1.mass': 2.0})
        assert res.successful, res.reason
        assert change(Transition.TRANSITION_CONFIGURE) is True
        assert state() == State.PRIMARY_STATE_INACTIVE
        assert probe.wait_connected(f'/{name}/joint_states', JointState)
        q, qd = [0.4, -0.9], [0.1, 0.2]
        assert outputs_for(q, qd, tries=4) == []  # inactive: nothing published
        # configured: robot.* is read-only again
        res = probe.set_parameters(name, {'robot.joint1.mass': 3.0})
        assert not res.successful and 'robot.joint1.mass' in res.reason
        assert change(Transition.TRANSITION_ACTIVATE) is True
        assert state() == State.PRIMARY_STATE_ACTIVE
        got = outputs_for(q, qd)
        assert got, proc.output()
        model = RobotModel.from_yaml(CONFIG_DIR / 'planar_rr.yaml')
        for m in got:
            np.testing.assert_allclose(
                m.effort, dynamics.inverse_dynamics(model, q, qd, [0, 0]), rtol=0, atol=1e-12
            )
        assert change(Transition.TRANSITION_DEACTIVATE) is True
        assert state() == State.PRIMARY_STATE_INACTIVE
        probe.spin_for(0.2)
        assert outputs_for(q, qd, tries=4) == []
        assert change(Transition.TRANSITION_CLEANUP) is True
        assert state() == State.PRIMARY_STATE_UNCONFIGURED
        assert probe.node.count_publishers(ff_topic) == 0 or probe.wait_for(
            lambda: probe.node.count_publishers(ff_topic) == 0, 3
        )
    finally:
        probe.close()
        rc, elapsed = proc.stop()
        out = proc.output()
        proc.close()
    assert rc == 0, out
    assert 'Traceback' not in out, out
