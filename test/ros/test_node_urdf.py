"""
The inverse-dynamics node over real DDS on ``robot.source: urdf``.

The description from the parameter and from the latched topic; a bad description is
rejected and the running model kept.
"""

from __future__ import annotations

import time

from helpers.node_session import closed_form
from helpers.node_session import NAMES
from helpers.node_session import VISCOUS
from helpers.ros import finish_after
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from newton_euler_ros import dynamics
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

pytestmark = pytest.mark.ros


# ------------------------------------------------------------------------ robot.source: urdf
def rr_urdf(m2=1.5):
    """Return the planar RR arm of doc/equations.md §10 as a URDF (point masses at the tips)."""
    zero = 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'
    return f"""<?xml version="1.0"?>
<robot name="rr_urdf">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link1"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="50" lower="-3" upper="3" velocity="2"/>
  </joint>
  <link name="link1"><inertial><origin xyz="1 0 0"/><mass value="2.0"/><inertia {zero}/></inertial></link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="20" lower="-3" upper="3" velocity="2"/>
  </joint>
  <link name="link2"><inertial><origin xyz="0.8 0 0"/><mass value="{m2}"/><inertia {zero}/></inertial></link>
</robot>
"""  # noqa: E501 (URDF elements kept on one line)


def _urdf_params(tmp_path, description=None):
    import yaml

    params = {
        'robot': {
            'source': 'urdf',
            'root_link': 'base',
            'tip_link': 'link2',
            'gravity': [0.0, -9.81, 0.0],
        },
        'state_timeout': 2.0,
    }
    if description is not None:
        params['robot_description'] = description
    path = tmp_path / 'urdf_params.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}))
    return path


def _urdf_session(name, params_file, extra=()):
    probe = Probe(unique_name('urdf_probe'))  # first: nothing can fail after the node starts
    probe.subscribe(f'/{name}/feedforward', JointState)
    return NodeProcess.inverse_dynamics(name, params_file, (), 'js', *extra), probe


def _ff(probe, name, q, qd, stamp, timeout=5.0):
    """
    Publish the state until the feedforward with its stamp arrives.

    Again every 0.25 s: the first message after discovery may be lost.
    """
    box = []

    def find():
        box[:] = [
            m for m in probe.received[f'/{name}/feedforward'] if abs(stamp_of(m) - stamp) < 1e-9
        ]
        return bool(box)

    end = time.monotonic() + timeout
    while not box and time.monotonic() < end:
        probe.publish(f'/{name}/js', joint_state(NAMES, q, qd, stamp))
        probe.wait_for(find, min(0.25, max(0.0, end - time.monotonic())))
    return box[0] if box else None


def test_urdf_source_from_parameter(tmp_path):
    pytest.importorskip('urdf_parser_py')
    name = unique_name('idn_urdf_param')
    proc, probe = _urdf_session(name, _urdf_params(tmp_path, rr_urdf()))
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        assert probe.wait_connected(f'/{name}/js', JointState)
        q, qd = [0.5, -0.7], [0.3, 0.2]
        ff = _ff(probe, name, q, qd, 10.0)
        assert ff is not None, proc.output()
        model = RobotModel.from_urdf(rr_urdf(), 'base', 'link2', gravity=[0.0, -9.81, 0.0])
        np.testing.assert_allclose(
            ff.effort, dynamics.inverse_dynamics(model, q, qd, [0, 0]), rtol=0, atol=1e-12
        )
        tau, _, _ = closed_form(q, qd, [0.0, 0.0], m2=1.5)
        np.testing.assert_allclose(ff.effort, tau - np.array(VISCOUS) * qd, rtol=0, atol=1e-9)
    finally:
        rc, out = finish_after(proc, probe)
    assert rc == 0 and 'Traceback' not in out, out


def test_urdf_source_from_latched_topic_and_bad_description(tmp_path):
    pytest.importorskip('urdf_parser_py')
    name = unique_name('idn_urdf_topic')
    latched = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    probe0 = Probe(
        unique_name('rsp')
    )  # plays robot_state_publisher: publishes before the node starts
    topic = f'/{name}/robot_description'
    probe0.publish(topic, String(data=rr_urdf(1.5)), latched)
    probe0.spin_for(0.1)
    proc, probe = _urdf_session(
        name, _urdf_params(tmp_path), ('-r', f'robot_description:={topic}')
    )
    try:
        assert proc.wait_for_output('model built from robot_description', 30), proc.output()
        assert probe.wait_connected(f'/{name}/js', JointState)
        q, qd = [0.2, 0.4], [0.0, 0.0]
        ff = _ff(probe, name, q, qd, 10.0)
        assert ff is not None, proc.output()
        m15 = RobotModel.from_urdf(rr_urdf(1.5), 'base', 'link2', gravity=[0.0, -9.81, 0.0])
        np.testing.assert_allclose(
            ff.effort, dynamics.inverse_dynamics(m15, q, qd, [0, 0]), rtol=0, atol=1e-12
        )
        # a broken description: rejected, the old model keeps running
        probe0.publish(
            topic, String(data="<robot name='broken'><link name='base'/></robot>"), latched
        )
        assert proc.wait_for_output('robot_description rejected', 10), proc.output()
        ff = _ff(probe, name, q, qd, 11.0)
        np.testing.assert_allclose(
            ff.effort, dynamics.inverse_dynamics(m15, q, qd, [0, 0]), rtol=0, atol=1e-12
        )
        # a new good description swaps the model
        probe0.publish(topic, String(data=rr_urdf(3.0)), latched)
        m30 = RobotModel.from_urdf(rr_urdf(3.0), 'base', 'link2', gravity=[0.0, -9.81, 0.0])
        expect = dynamics.inverse_dynamics(m30, q, qd, [0, 0])

        stamps = iter(np.arange(12.0, 100.0, 0.5))

        def swapped():
            f = _ff(probe, name, q, qd, float(next(stamps)), timeout=1.0)
            return f is not None and np.allclose(f.effort, expect, rtol=0, atol=1e-12)

        assert probe.wait_for(swapped, 10), proc.output()
    finally:
        rc, out = finish_after(proc, probe, probe0)
    assert rc == 0 and 'Traceback' not in out, out
