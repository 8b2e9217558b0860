"""
The inverse-dynamics node over real DDS: its outputs and the joint-name mapping.

Every output equals the library and the worked example's closed forms (doc/equations.md
§10); a state is complete only once every joint has come; names are matched by name
(shuffled, extra, partial); everything published is finite. On the shared planar_rr node
(:mod:`helpers.node_session`).
"""

from __future__ import annotations

import time

from helpers.node_session import closed_form
from helpers.node_session import NAMES
from helpers.node_session import TIMEOUT
from helpers.ros import joint_state
from newton_euler_ros import dynamics
import numpy as np
import pytest

pytestmark = pytest.mark.ros


def test_state_complete_only_after_every_joint(fresh_ros):
    ros = fresh_ros
    """A JointState with joint1 only gives nothing; joint2 (another message) completes it."""

    def joint1_seen():
        ros.probe.publish(
            ros.topic('joint_states'), joint_state(['joint1'], [0.3], [0.0], ros.next_stamp())
        )
        inp = ros.latest_diagnostics(time.monotonic())['input']
        return (
            inp[2]['joint_states.missing'] == 'joint2' and int(inp[2]['joint_states.received']) > 0
        )

    assert ros.probe.wait_for(joint1_seen, 10)
    assert not ros.probe.received[ros.topic('feedforward')]
    assert not ros.probe.received[ros.topic('gravity_compensation')]
    stamp, ff = ros.send_state(['joint1'], [0.3], [0.0], timeout=0.05)
    assert ff is None
    stamp, ff = ros.send_state(['joint2'], [-0.4], [0.0])
    assert ff is not None, ros.proc.output()
    tau, grav, _ = closed_form([0.3, -0.4], [0.0, 0.0], [0.0, 0.0])
    np.testing.assert_allclose(ff.effort, tau, rtol=0, atol=1e-9)


def test_torques_equal_library_and_closed_form(ros):
    q, qd, qdd = [0.7, -1.1], [0.9, -0.6], [1.5, -2.0]
    mm_topic, cmd_topic = ros.topic('mass_matrix'), ros.topic('effort_command')
    ros.probe.spin_for(0.2)  # drain what earlier inputs produced
    n_mm, n_cmd = len(ros.probe.received[mm_topic]), len(ros.probe.received[cmd_topic])
    lib = dynamics.inverse_dynamics(ros.model, q, qd, qdd)
    stamp, ff = ros.send_state(NAMES, q, qd, accel=qdd, expect=lib)
    assert ff is not None, ros.proc.output()
    assert list(ff.name) == NAMES
    np.testing.assert_allclose(ff.effort, lib, rtol=0, atol=1e-12)
    tau, grav, mass = closed_form(q, qd, qdd)
    np.testing.assert_allclose(ff.effort, tau, rtol=0, atol=1e-9)
    # same stamp on every output, each equal to the library (and the closed forms)
    g = ros.output_for('gravity_compensation', stamp)
    assert g is not None and list(g.name) == NAMES
    np.testing.assert_allclose(
        g.effort, dynamics.gravity_torques(ros.model, q), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(g.effort, grav, rtol=0, atol=1e-9)
    assert ros.probe.wait_for(
        lambda: len(ros.probe.received[mm_topic]) > n_mm
        and len(ros.probe.received[cmd_topic]) > n_cmd,
        2,
    )
    cmd = ros.probe.received[cmd_topic][n_cmd]  # the first ones after this input
    np.testing.assert_array_equal(cmd.data, ff.effort)
    mm = ros.probe.received[mm_topic][n_mm]
    dims = [(d.label, d.size, d.stride) for d in mm.layout.dim]
    assert dims == [('rows', 2, 4), ('cols', 2, 2)]
    np.testing.assert_allclose(np.reshape(mm.data, (2, 2)), mass, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        np.reshape(mm.data, (2, 2)), dynamics.mass_matrix(ros.model, q), rtol=0, atol=1e-12
    )
    ros.probe.spin_for(TIMEOUT + 0.1)  # let the desired accelerations expire for the next tests


def test_name_mapping_shuffled_extra_and_partial(ros):
    q, qd = np.array([-0.2, 1.3]), np.array([0.4, 0.7])
    # reversed order plus a joint the model does not have (and NaN effort, unused)
    msg_names = ['gripper', 'joint2', 'joint1']
    stamp = ros.next_stamp()
    m = joint_state(msg_names, [5.0, q[1], q[0]], [9.0, qd[1], qd[0]], stamp)
    m.effort = [float('nan')] * 3
    ros.probe.publish(ros.topic('joint_states'), m)
    ff = ros.output_for('feedforward', stamp)
    assert ff is not None
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, q, qd, [0, 0]), rtol=0, atol=1e-12
    )
    # partial: only joint2 changes, joint1 keeps its last value
    stamp, ff = ros.send_state(['joint2'], [0.5], [-0.3])
    assert ff is not None
    np.testing.assert_allclose(
        ff.effort,
        dynamics.inverse_dynamics(ros.model, [q[0], 0.5], [qd[0], -0.3], [0, 0]),
        rtol=0,
        atol=1e-12,
    )
    # position-only message: velocity 0 (documented)
    stamp, ff = ros.send_state(NAMES, q, None)
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, q, [0, 0], [0, 0]), rtol=0, atol=1e-12
    )


def test_every_published_value_finite(ros):
    ros.send_state(NAMES, [0.3, -0.2], [0.1, 0.4], accel=[1.0, -1.0])
    ros.send_state(NAMES, [float('nan'), 0.0], [0.0, 0.0], timeout=0.2)  # rejected
    ros.send_state(NAMES, [1e3, -1e3], [50.0, -50.0])
    ros.probe.spin_for(0.2)
    for t in ('feedforward', 'gravity_compensation'):
        msgs = ros.probe.received[ros.topic(t)]
        assert msgs
        assert all(np.isfinite(m.effort).all() for m in msgs)
    for t in ('effort_command', 'mass_matrix'):
        assert all(np.isfinite(m.data).all() for m in ros.probe.received[ros.topic(t)])
