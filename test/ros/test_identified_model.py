"""
The node runs an identified model: excitation → simulated recording → identify → node.

``newton_euler excitation`` plans the motion, the robot behind the data (:func:`true_robot`:
other inertias, armature, friction) is simulated along it with effort noise, written as a
rosbag2 of partial, reordered JointState messages, ``newton_euler identify`` writes the
params file, and an ``inverse_dynamics`` node started with ``--params-file`` on it publishes
the identified model's feed-forward torque over real DDS.
"""

from __future__ import annotations

from helpers.recordings import measured_effort
from helpers.recordings import true_robot
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from newton_euler_ros import cli
from newton_euler_ros import dynamics
from newton_euler_ros.configs import config_path
from newton_euler_ros.identification import sources
from newton_euler_ros.model import RobotModel
from newton_euler_ros.trajectory_io import read_trajectory
import numpy as np
import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip('rclpy')
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402


def identified_params_file(tmp_path, capsys) -> tuple:
    """``(params file, true robot)`` made with the two CLI commands on planar_rr."""
    pytest.importorskip('rosbags')
    pytest.importorskip('scipy')
    prior = RobotModel.from_yaml(config_path('planar_rr'))
    plan = tmp_path / 'excitation.csv'
    argv = ['excitation', '--config', 'planar_rr', '--duration', '10', '--rate', '1000']
    assert cli.main(argv + ['--out', str(plan)]) == 0, capsys.readouterr().err
    traj = read_trajectory(plan, prior.joint_names)
    truth = true_robot(prior)
    effort = measured_effort(truth, traj.q, traj.qd, traj.qdd, noise=0.05)
    bag = tmp_path / 'recording'
    t = np.round(traj.t * 1000.0) / 1000.0 + 1.0  # stamps > 0 on the millisecond grid
    sources.write_joint_state_bag(
        bag, prior.joint_names, t, traj.q, effort, traj.qd, storage='mcap', groups=[[1], [0]]
    )
    out = tmp_path / 'identified.yaml'
    argv = ['identify', '--config', 'planar_rr', '--data', str(bag), '--method', 'consistent']
    assert cli.main(argv + ['--out', str(out), '--quiet']) == 0, capsys.readouterr().err
    return out, truth


def test_node_publishes_the_identified_models_feedforward(tmp_path, capsys):
    params_file, truth = identified_params_file(tmp_path, capsys)
    identified = RobotModel.from_yaml(params_file, 'inverse_dynamics')
    assert np.any(identified.armature > 0.0)  # armature identified, carried by the file
    name = unique_name('idn_identified')
    proc = NodeProcess.module(
        'inverse_dynamics_node',
        name,
        '--params-file',
        str(params_file),
        '-r',
        f'joint_states:=/{name}/js',
        '-p',
        'state_timeout:=2.0',
    )
    probe = Probe(unique_name('identified_probe'))
    probe.subscribe(f'/{name}/feedforward', JointState)
    q, qd, qdd = [0.4, -0.9], [0.7, -0.3], [1.5, -2.0]
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        assert probe.wait_connected(f'/{name}/js', JointState)
        assert probe.wait_connected(f'/{name}/desired_accelerations', Float64MultiArray)
        expected = dynamics.inverse_dynamics(identified, q, qd, qdd)
        ff = _feedforward(probe, name, q, qd, qdd, expected)
        assert ff is not None, proc.output()
        np.testing.assert_allclose(ff.effort, expected, rtol=1e-12, atol=1e-12)
        # and the identified model is the robot's, not the prior's
        np.testing.assert_allclose(
            ff.effort, dynamics.inverse_dynamics(truth, q, qd, qdd), rtol=0, atol=0.05
        )
    finally:
        probe.close()
        rc, out = proc.finish()
    assert rc == 0 and 'Traceback' not in out, out


def _feedforward(probe, name, q, qd, qdd, expected, attempts=40):
    """
    Publish the inputs and return the feedforward for them (``None`` if none arrives).

    Publish the desired accelerations, then the state (again, with a new stamp, until a
    feedforward for it arrives that equals ``expected``: the first messages after discovery
    may be lost, and the state, taken on the node's joint_states thread, can overtake the
    accelerations, taken on its executor). The last answer if none equals it.
    """
    topic = f'/{name}/feedforward'
    last = None
    for k in range(attempts):
        probe.publish(f'/{name}/desired_accelerations', Float64MultiArray(data=qdd))
        probe.spin_for(0.05)
        stamp = 100.0 + k
        probe.publish(f'/{name}/js', joint_state(['joint1', 'joint2'], q, qd, stamp))

        def answers(stamp=stamp):
            return [m for m in probe.received[topic] if abs(stamp_of(m) - stamp) < 1e-9]

        if probe.wait_for(lambda: bool(answers()), 0.25):
            last = answers()[0]
            if np.allclose(last.effort, expected, rtol=1e-12, atol=1e-12):
                return last
    return last
