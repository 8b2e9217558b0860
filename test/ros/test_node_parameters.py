"""
The inverse-dynamics node over real DDS: reconfiguration through its parameter services.

Accepted sets change the outputs to the library's value for the new model; rejected sets
name the parameter and leave the outputs bit-identical. On the shared planar_rr node
(:mod:`helpers.node_session`).
"""

from __future__ import annotations


from helpers.node_session import NAMES
from helpers.node_session import TIMEOUT
from newton_euler_ros import dynamics
import numpy as np
import pytest

pytestmark = pytest.mark.ros


def test_reconfiguration_accepted_through_service(ros):
    q, qd, qdd = [0.4, 0.8], [0.2, -0.1], [0.0, 0.0]
    res = ros.probe.set_parameters(
        ros.name, {'payload.mass': 1.25, 'payload.com': [0.05, 0.0, 0.0]}
    )
    assert res.successful, res.reason
    stamp, ff = ros.send_state(NAMES, q, qd)
    expect = ros.model.with_payload(1.25, [0.05, 0.0, 0.0])
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(expect, q, qd, qdd), rtol=0, atol=1e-12
    )
    g = ros.output_for('gravity_compensation', stamp)
    np.testing.assert_allclose(g.effort, dynamics.gravity_torques(expect, q), rtol=0, atol=1e-12)
    assert not np.allclose(g.effort, dynamics.gravity_torques(ros.model, q))
    # ros2 param set (non-atomic service) of one value, then back to no payload
    (r,) = ros.probe.set_parameters(ros.name, {'payload.mass': 0.0}, atomic=False)
    assert r.successful, r.reason
    stamp, ff = ros.send_state(NAMES, q, qd)
    np.testing.assert_allclose(
        ff.effort, dynamics.inverse_dynamics(ros.model, q, qd, qdd), rtol=0, atol=1e-12
    )


def test_armature_set_at_runtime(ros):
    # the file has no armature (zeros); a parameter set adds a_i q̈_i to τ and diag(a) to M
    q, qd, qdd = [0.3, -0.4], [0.2, 0.5], [2.0, -1.5]
    res = ros.probe.set_parameters(ros.name, {'armature': [0.3, 0.1]})
    try:
        assert res.successful, res.reason
        expect = ros.model.with_armature([0.3, 0.1])
        _, ff = ros.send_state(
            NAMES, q, qd, accel=qdd, expect=dynamics.inverse_dynamics(expect, q, qd, qdd)
        )
        np.testing.assert_allclose(
            ff.effort, dynamics.inverse_dynamics(expect, q, qd, qdd), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            np.asarray(ff.effort) - dynamics.inverse_dynamics(ros.model, q, qd, qdd),
            [0.6, -0.15],
            rtol=0,
            atol=1e-12,
        )
    finally:
        restore = ros.probe.set_parameters(ros.name, {'armature': [0.0, 0.0]})
        ros.probe.spin_for(TIMEOUT + 0.1)  # let the desired accelerations expire
    assert restore.successful, restore.reason


@pytest.mark.parametrize(
    'params, key',
    [
        ({'robot.joint1.mass': 3.0}, 'robot.joint1.mass'),
        ({'armature': [0.1, -0.2]}, 'armature'),
        ({'payload.mass': -1.0}, 'payload.mass'),
        ({'friction.viscous': [0.1, 0.2, 0.3]}, 'friction.viscous'),
        ({'friction.coulomb': [0.1, float('nan')]}, 'friction.coulomb'),
        (
            {'payload.mass': 2.0, 'payload.inertia': [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]},
            'payload.inertia',
        ),
        ({'friction.viscous': [1.0, 1.0], 'state_timeout': -1.0}, 'state_timeout'),
        ({'joint_states_qos': 'sensor_data'}, 'joint_states_qos'),
        ({'no_such_setting': 1.0}, 'no_such_setting'),
    ],
)
def test_reconfiguration_rejected_keeps_outputs_bit_identical(ros, params, key):
    q, qd = [1.1, -0.3], [0.5, 0.5]
    _, before = ros.send_state(NAMES, q, qd)
    res = ros.probe.set_parameters(ros.name, params)
    assert not res.successful
    assert key in res.reason, res.reason
    _, after = ros.send_state(NAMES, q, qd)
    assert list(after.effort) == list(before.effort)  # bit-identical
    np.testing.assert_allclose(
        after.effort, dynamics.inverse_dynamics(ros.model, q, qd, [0, 0]), rtol=0, atol=1e-12
    )
