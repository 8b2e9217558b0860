"""
The inverse-dynamics node over real DDS: its other inputs, rejections and diagnostics.

Reference mode, the contact wrench, rejected inputs counted by reason, the diagnostics' content,
stale input. On the shared planar_rr node (:mod:`helpers.node_session`).
"""

from __future__ import annotations

import time

from geometry_msgs.msg import WrenchStamped
from helpers.node_session import closed_form
from helpers.node_session import M2
from helpers.node_session import NAMES
from helpers.node_session import TIMEOUT
from helpers.node_session import wrench_message
from helpers.ros import joint_state
from helpers.worked_example import M1
from newton_euler_ros import dynamics
import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import JointTrajectoryPoint

pytestmark = pytest.mark.ros


def test_reference_mode_uses_desired_state(ros):
    qm, qdm = [0.1, 0.2], [0.0, 0.0]  # measured
    qr, qdr, qddr = [0.9, -0.5], [0.3, 0.6], [1.0, -1.0]  # desired (reference)
    traj = JointTrajectory()
    traj.joint_names = ['joint2', 'joint1']  # by name, not by position
    traj.points = [
        JointTrajectoryPoint(
            positions=[qr[1], qr[0]], velocities=[qdr[1], qdr[0]], accelerations=[qddr[1], qddr[0]]
        )
    ]
    assert ros.probe.wait_connected(ros.topic('reference'), JointTrajectory)
    desired = dynamics.inverse_dynamics(ros.model, qr, qdr, qddr)
    stamp, ff = ros.send_state(
        NAMES,
        qm,
        qdm,
        expect=desired,
        resend=lambda: ros.probe.publish(ros.topic('reference'), traj),
    )
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, qr, qdr, qddr), rtol=0, atol=1e-12
    )
    tau, _, _ = closed_form(qr, qdr, qddr)
    np.testing.assert_allclose(ff.effort, tau, rtol=0, atol=1e-9)
    g = ros.output_for('gravity_compensation', stamp)
    np.testing.assert_allclose(
        g.effort, dynamics.gravity_torques(ros.model, qm), rtol=0, atol=1e-12
    )
    # after state_timeout the reference is dropped: measured state again
    ros.probe.spin_for(TIMEOUT + 0.1)
    stamp, ff = ros.send_state(NAMES, qm, qdm)
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, qm, qdm, [0, 0]), rtol=0, atol=1e-12
    )


def test_contact_wrench_topic(ros):
    q, qd = [0.3, 0.9], [0.0, 0.0]
    force, torque = (4.0, -2.0, 0.0), (0.0, 0.0, 0.5)
    assert ros.probe.wait_connected(ros.topic('contact_wrench'), WrenchStamped)
    ros.probe.publish(ros.topic('contact_wrench'), wrench_message(force, torque, 'tool'))
    expect = dynamics.inverse_dynamics(ros.model, q, qd, [0, 0], contact=(force, torque))
    _, ff = ros.send_state(NAMES, q, qd, expect=expect)
    np.testing.assert_allclose(ff.effort, expect, rtol=0, atol=1e-12)
    # the wrench the end effector exerts (Craig's f_{n+1}, n_{n+1}): tau adds J^T F
    jt = dynamics.jacobian(ros.model, q, frame='tool').T @ np.r_[force, torque]
    np.testing.assert_allclose(
        np.array(ff.effort) - dynamics.inverse_dynamics(ros.model, q, qd, [0, 0]),
        jt,
        rtol=0,
        atol=1e-9,
    )
    # a wrench in another frame is rejected (counted), the fresh one keeps applying (sent
    # again first: it stays fresh 0.4 s from its arrival, a loaded machine took longer)
    ros.probe.publish(ros.topic('contact_wrench'), wrench_message(force, torque, 'tool'))
    ros.probe.publish(
        ros.topic('contact_wrench'), wrench_message((100.0, 0.0, 0.0), frame='base_link')
    )
    ros.probe.spin_for(0.1)  # no expectation to wait for: the rejected wrench changes nothing
    _, ff2 = ros.send_state(NAMES, q, qd)
    np.testing.assert_allclose(ff2.effort, expect, rtol=0, atol=1e-12)
    ros.probe.spin_for(TIMEOUT + 0.1)
    _, ff3 = ros.send_state(NAMES, q, qd)
    np.testing.assert_allclose(
        ff3.effort, dynamics.inverse_dynamics(ros.model, q, qd, [0, 0]), rtol=0, atol=1e-12
    )


def test_rejected_inputs_counted_in_diagnostics(ros):
    t0 = time.monotonic()
    before = ros.latest_diagnostics(t0)['input'][2]
    count = lambda d, k: int(d.get(f'rejected.{k}', '0'))  # noqa: E731
    p = ros.probe
    ros.send_state(
        NAMES, [0.0, 0.0], [0.0, 0.0]
    )  # fresh joints: a stamp going backwards is noticed
    p.publish(
        ros.topic('joint_states'),
        joint_state(NAMES, [float('nan'), 0.0], [0.0, 0.0], ros.next_stamp()),
    )
    p.publish(ros.topic('joint_states'), joint_state(NAMES, [0.0], [0.0, 0.0], ros.next_stamp()))
    p.publish(
        ros.topic('joint_states'),
        joint_state(['joint1', 'joint1'], [0.0, 0.1], [], ros.next_stamp()),
    )
    p.publish(
        ros.topic('joint_states'), joint_state(NAMES, [0.0, 0.0], [0.0, 0.0], ros.stamp - 5.0)
    )  # backwards
    p.publish(ros.topic('desired_accelerations'), Float64MultiArray(data=[1.0, 2.0, 3.0]))
    p.publish(ros.topic('reference'), JointTrajectory(joint_names=NAMES))
    assert p.wait_connected(ros.topic('contact_wrench'), WrenchStamped)
    p.publish(ros.topic('contact_wrench'), wrench_message((1.0, 0.0, 0.0), frame='base_link'))
    # nothing derived from a rejected message is published
    nan_stamp = ros.stamp + 0.005
    p.publish(
        ros.topic('joint_states'), joint_state(NAMES, [0.0, float('inf')], [0.0, 0.0], nan_stamp)
    )
    p.spin_for(0.3)
    assert ros.output_for('feedforward', nan_stamp, timeout=0.1) is None
    t1 = time.monotonic()
    d = ros.latest_diagnostics(t1)
    inp = d['input'][2]
    assert count(inp, 'joint_states.non_finite') - count(before, 'joint_states.non_finite') == 2
    assert (
        count(inp, 'joint_states.length_mismatch') - count(before, 'joint_states.length_mismatch')
        == 1
    )
    assert (
        count(inp, 'joint_states.duplicate_name') - count(before, 'joint_states.duplicate_name')
        == 1
    )
    assert (
        count(inp, 'joint_states.stamp_backwards') - count(before, 'joint_states.stamp_backwards')
        == 1
    )
    assert (
        count(inp, 'desired_accelerations.wrong_length')
        - count(before, 'desired_accelerations.wrong_length')
        == 1
    )
    assert count(inp, 'reference.no_points') - count(before, 'reference.no_points') == 1
    assert (
        count(inp, 'contact_wrench.wrong_frame') - count(before, 'contact_wrench.wrong_frame')
        == 1
    )
    assert '3 values' in inp['last_rejection.desired_accelerations.wrong_length']
    assert 'rejected' in ros.proc.output()  # rate-limited warning in the log


def test_diagnostics_content(ros):
    q = [0.6, 1.2]
    ros.send_state(NAMES, q, [0.0, 0.0])
    d = ros.latest_diagnostics(time.monotonic())
    assert set(d) >= {'input', 'mass_matrix', 'model', 'effort_limits'}
    level, msg, mm = d['mass_matrix']
    m = dynamics.mass_matrix(ros.model, q)
    ev = np.linalg.eigvalsh(m)
    assert level == 0 and mm['positive_definite'] == 'True'
    assert float(mm['condition_number']) == pytest.approx(ev[-1] / ev[0], rel=1e-5)
    assert float(mm['min_eigenvalue']) == pytest.approx(ev[0], rel=1e-5)
    assert float(mm['max_eigenvalue']) == pytest.approx(ev[-1], rel=1e-5)
    _, _, model = d['model']
    assert model['dof'] == '2' and model['name'] == 'planar_rr'
    assert float(model['total_mass_kg']) == pytest.approx(M1 + M2)
    assert model['jit'] == dynamics.jit_status()
    level, _, inp = d['input']
    assert level == 0 and float(inp['joint_states.rate_hz']) >= 0.0
    assert d['effort_limits'][1] == 'no effort limits known'


def test_stale_input_stops_torques_and_recovers(ros):
    q = [0.2, 0.2]
    ros.send_state(NAMES, q, [0.0, 0.0])
    ros.probe.spin_for(TIMEOUT + 0.3)
    d = ros.latest_diagnostics(time.monotonic())
    level, msg, _ = d['input']
    assert level == 2 and 'stale' in msg
    # joint1 alone does not revive it (joint2 is stale too)
    stamp, ff = ros.send_state(['joint1'], [0.1], [0.0], timeout=0.5)
    assert ff is None and ros.output_for('gravity_compensation', stamp, 0.1) is None
    stamp, ff = ros.send_state(NAMES, q, [0.0, 0.0])
    assert ff is not None
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, q, [0, 0], [0, 0]), rtol=0, atol=1e-12
    )
    assert ros.latest_diagnostics(time.monotonic())['input'][0] == 0
