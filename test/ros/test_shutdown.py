"""
SIGINT and SIGTERM end a running node within 1 s.

Exit 0, no traceback, no Fast DDS shared-memory segments of its own left behind. The node
runs without a params file, so this also checks the embedded default robot (Panda) it starts
on. The 1 s is scaled to this machine (``timing``): at least 3x what a bare rclpy node takes
to end here (``helpers.timing.bare_node_shutdown``).
"""

from __future__ import annotations

import signal
import time

from helpers.ros import fastdds_segments
from helpers.ros import joint_state
from helpers.ros import mapped_by_live_process
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import segments_of
from helpers.ros import stamp_of
from helpers.ros import unique_name
from helpers.timing import bare_node_shutdown
from helpers.timing import scaled_bound
from newton_euler_ros import dynamics
from newton_euler_ros.configs import config_path
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.ros


@pytest.mark.timing
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
@pytest.mark.parametrize('module', ['inverse_dynamics_node', 'lifecycle_node'])
def test_signal_ends_node_cleanly(sig, module):
    bound = scaled_bound(1.0, bare_node_shutdown(), 'a bare rclpy node ends in')
    name = unique_name(f'idn_sig{int(sig)}')
    proc = NodeProcess.module(module, name, '-r', f'joint_states:=/{name}/joint_states')
    probe = None
    try:
        ready = 'ready' if module == 'inverse_dynamics_node' else 'unconfigured'
        assert proc.wait_for_output(ready, 30), proc.output()
        assert "embedded default robot 'panda'" in proc.output()
        if module == 'inverse_dynamics_node' and sig == signal.SIGINT:
            # the default robot computes the Panda's torques
            probe = Probe(unique_name('sig_probe'))
            probe.subscribe(f'/{name}/feedforward', JointState)
            model = RobotModel.from_yaml(config_path('panda'))
            q = np.array([0.1, -0.7, 0.2, -2.2, 0.1, 1.6, 0.7])
            stamp = 50.0
            assert probe.wait_connected(f'/{name}/joint_states', JointState)

            def got():
                probe.publish(
                    f'/{name}/joint_states', joint_state(model.joint_names, q, np.zeros(7), stamp)
                )
                probe.spin_for(0.1)
                return any(
                    abs(stamp_of(m) - stamp) < 1e-9 for m in probe.received[f'/{name}/feedforward']
                )

            assert probe.wait_for(got, 10), proc.output()
            ff = list(probe.received[f'/{name}/feedforward'])[-1]
            assert list(ff.name) == list(model.joint_names)
            np.testing.assert_allclose(
                ff.effort,
                dynamics.inverse_dynamics(model, q, np.zeros(7), np.zeros(7)),
                rtol=0,
                atol=1e-12,
            )
            probe.close()
            probe = None
        own = segments_of(proc.proc.pid)  # the node's own segments (not other processes')
        time.sleep(0.2)
        rc, elapsed = proc.stop(sig, timeout=5.0)
        out = proc.output()
    finally:
        if probe is not None:
            probe.close()
        proc.close()
    assert rc == 0, out
    assert elapsed < bound, f'took {elapsed:.2f} s (bound {bound:.2f} s)'
    assert 'Traceback' not in out and 'Exception' not in out, out
    # its own shared-memory segments are gone (files still mapped by a live process are others')
    assert own, 'the node mapped no Fast DDS shared-memory segment (shm transport off?)'
    new = own & fastdds_segments()
    leftovers = new - mapped_by_live_process(new)
    assert not leftovers, f'Fast DDS segments left behind: {sorted(leftovers)}'


def test_bad_configuration_exits_1_with_reason(config_dir):
    proc = NodeProcess.module(
        'inverse_dynamics_node',
        unique_name('idn_bad'),
        '--params-file',
        str(config_dir / 'planar_rr.yaml'),
        '-p',
        'robot.joint1.mass:=-1.0',
    )
    rc, out = proc.run_to_end(30)
    assert rc == 1, out
    # the declared range of link masses (doc/parameters.md) names the parameter and the value
    assert 'invalid configuration: robot.joint1.mass: expected a number >= 0' in out, out
    assert 'got -1.0' in out, out
    assert 'Traceback' not in out, out
