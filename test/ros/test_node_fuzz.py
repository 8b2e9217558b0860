"""
The inverse-dynamics node over real DDS under random valid and malformed inputs.

Joint states, accelerations, references, wrenches and parameter sets, mixed.
"""

from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from helpers import CONFIG_DIR
from helpers.node_session import NAMES
from helpers.node_session import wrench_message
from helpers.ros import finish_after
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from newton_euler_ros import dynamics
from newton_euler_ros.model import RobotModel
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
from newton_euler_ros.parameters import nest
import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import JointTrajectoryPoint

pytestmark = pytest.mark.ros


# ------------------------------------------------------------------------------------ fuzz
def test_fuzz_random_valid_and_malformed_inputs_and_parameter_sets():
    """
    Send ~2000 JointStates (valid and malformed mixed) and more; the node holds.

    Also malformed accelerations / references / wrenches, random parameter sets through the
    service: the node stays alive, everything it publishes is finite, every output for a valid
    input equals the library's value for the model in force, nothing is published for a
    malformed input, and every message the node received is either counted as rejected or
    produced exactly one output.
    """
    rng = np.random.default_rng(20261213)
    name = unique_name('idn_fuzz')
    probe = Probe(unique_name('fuzz_probe'))
    topic = lambda t: f'/{name}/{t}'  # noqa: E731
    for t in ('feedforward', 'gravity_compensation'):
        probe.subscribe(topic(t), JointState, 5000)
    for t in ('effort_command', 'mass_matrix'):
        probe.subscribe(topic(t), Float64MultiArray, 5000)
    diags = []
    probe.node.create_subscription(
        DiagnosticArray, '/diagnostics', lambda m: diags.append((time.monotonic(), m)), 50
    )
    flat = flatten(load_params_file(CONFIG_DIR / 'planar_rr.yaml'))
    model = RobotModel.from_parameters(nest(flat))
    expected = {}  # stamp -> (tau, G) for valid messages
    unanchored = {}  # the same for the stamp_backwards ones
    sent = {'joint_states': 0, 'desired_accelerations': 0, 'reference': 0, 'contact_wrench': 0}
    sent_bad: dict[str, int] = {}
    stamp = [1000.0]
    old = [10.0]

    def bad(reason):
        sent_bad[reason] = sent_bad.get(reason, 0) + 1

    def random_js():
        stamp[0] += 0.001
        st = stamp[0]
        q, qd = rng.uniform(-math.pi, math.pi, 2), rng.uniform(-3, 3, 2)
        names, pos, vel = ['joint1', 'joint2'], list(q), list(qd)
        kind = rng.integers(0, 12)
        if kind <= 4:  # valid: shuffled, extra joints, NaN effort, maybe no velocity
            extra = rng.integers(0, 3)
            names += [f'other{k}' for k in range(extra)]
            pos += list(rng.uniform(-1, 1, extra))
            vel += [float('nan')] * extra  # NaN velocity of a joint the model does not have: fine
            if kind == 4:
                vel = []
                qd = np.zeros(2)
            perm = rng.permutation(len(names))
            names = [names[i] for i in perm]
            pos = [pos[i] for i in perm]
            vel = [vel[i] for i in perm] if vel else []
            msg = joint_state(names, pos, vel, st)
            msg.effort = [float('nan')] * len(names)
            expected[round(st, 6)] = (
                dynamics.inverse_dynamics(model, q, qd, [0.0, 0.0]),
                dynamics.gravity_torques(model, q),
            )
            return msg
        if kind == 5:
            pos[int(rng.integers(0, 2))] = float(rng.choice([np.nan, np.inf, -np.inf]))
            bad('joint_states.non_finite')
        elif kind == 6:
            vel[int(rng.integers(0, 2))] = float('nan')
            bad('joint_states.non_finite')
        elif kind == 7:
            pos = pos[:1]
            bad('joint_states.length_mismatch')
        elif kind == 8:
            names = ['joint1', 'joint1']
            bad('joint_states.duplicate_name')
        elif kind == 9:
            names = ['wheel_left', 'wheel_right']
            bad('joint_states.no_model_joints')
        elif kind == 10:
            names, pos, vel = [], [], []
            bad('joint_states.empty')
        else:
            old[0] += 0.001
            st = old[0]  # older than every accepted stamp
            bad('joint_states.stamp_backwards')
            # accepted only when no accepted stamp is fresh to compare with (none yet, or
            # the queue dropped them): then it must be answered like a valid one
            unanchored[round(st, 6)] = (
                dynamics.inverse_dynamics(model, q, qd, [0.0, 0.0]),
                dynamics.gravity_torques(model, q),
            )
        return joint_state(names, pos, vel, st)

    def random_other():
        k = rng.integers(0, 3)
        if k == 0:
            sent['desired_accelerations'] += 1
            if rng.random() < 0.5:
                bad('desired_accelerations.wrong_length')
                return 'desired_accelerations', Float64MultiArray(
                    data=list(rng.normal(size=int(rng.choice([0, 1, 3]))))
                )
            bad('desired_accelerations.non_finite')
            return 'desired_accelerations', Float64MultiArray(data=[1.0, float('nan')])
        if k == 1:
            sent['reference'] += 1
            choice = rng.integers(0, 3)
            if choice == 0:
                bad('reference.no_points')
                return 'reference', JointTrajectory(joint_names=NAMES)
            if choice == 1:
                bad('reference.non_finite')
                return 'reference', JointTrajectory(
                    joint_names=NAMES, points=[JointTrajectoryPoint(positions=[0.1, float('inf')])]
                )
            bad('reference.unknown_name')
            return 'reference', JointTrajectory(
                joint_names=['joint1', 'elbow'],
                points=[JointTrajectoryPoint(positions=[0.1, 0.2])],
            )
        sent['contact_wrench'] += 1
        if rng.random() < 0.5:
            bad('contact_wrench.non_finite')
            return 'contact_wrench', wrench_message((float('nan'), 0.0, 0.0))
        bad('contact_wrench.wrong_frame')
        return 'contact_wrench', wrench_message((1.0, 2.0, 3.0), frame='world')

    def random_params():
        good = [
            lambda: {
                'payload.mass': float(rng.uniform(0, 3)),
                'payload.com': list(rng.uniform(-0.1, 0.1, 3)),
            },
            lambda: {
                'friction.viscous': list(rng.uniform(0, 1, 2)),
                'friction.coulomb': list(rng.uniform(0, 1, 2)),
            },
            lambda: {'contact.force': list(rng.uniform(-5, 5, 3))},
        ]
        if rng.random() < 0.5:
            return good[int(rng.integers(0, len(good)))]()
        options = [
            lambda: {'payload.mass': -float(rng.uniform(0.1, 2))},
            lambda: {'friction.viscous': [0.1, float('nan')]},
            lambda: {'payload.mass': 1.0, 'payload.inertia': [0.1, 0.1, 0.1, 0.5, 0.0, 0.0]},
            lambda: {'robot.joint1.mass': 1.0},
            lambda: {'friction.static': [0.1, 0.2, 0.3]},
        ]
        return options[int(rng.integers(0, len(options)))]()

    accepted_sets = rejected_sets = 0
    proc = NodeProcess.inverse_dynamics(
        name,
        CONFIG_DIR / 'planar_rr.yaml',
        ('state_timeout:=30.0', 'diagnostics_period:=0.2', 'joint_states_qos:=reliable'),
    )
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        for t, typ in (
            ('joint_states', JointState),
            ('desired_accelerations', Float64MultiArray),
            ('reference', JointTrajectory),
            ('contact_wrench', WrenchStamped),
        ):
            assert probe.wait_connected(topic(t), typ)
        for rnd in range(8):
            for k in range(250):
                probe.publish(topic('joint_states'), random_js())
                sent['joint_states'] += 1
                if k % 5 == 0:
                    t, msg = random_other()
                    probe.publish(topic(t), msg)
                probe.spin_for(0.002)
            probe.spin_for(0.3)  # drain before the model may change
            params = random_params()
            res = probe.set_parameters(name, params)
            new_flat = dict(flat, **params)
            try:
                new_model = RobotModel.from_parameters(nest(new_flat))
                expect_ok = not any(k.startswith('robot.') for k in params)
            except ValueError:
                expect_ok = False
            assert res.successful == expect_ok, (params, res.reason)
            if res.successful:
                flat, model = new_flat, new_model
                accepted_sets += 1
            else:
                assert any(k in res.reason for k in params), res.reason
                rejected_sets += 1
        probe.spin_for(0.5)
        assert proc.alive(), proc.output()
        # every output is finite, belongs to a valid input and equals the library's value
        ffs = probe.received[topic('feedforward')]
        grs = {round(stamp_of(m), 6): m for m in probe.received[topic('gravity_compensation')]}
        assert len(ffs) > 0.5 * len(expected)
        for m in ffs:
            key = round(stamp_of(m), 6)
            want = expected.get(key, unanchored.get(key))
            assert want is not None, f'output for a malformed input (stamp {key})'
            assert np.isfinite(m.effort).all()
            np.testing.assert_allclose(m.effort, want[0], rtol=0, atol=1e-10)
            if key in grs:
                np.testing.assert_allclose(grs[key].effort, want[1], rtol=0, atol=1e-10)
        for t in ('effort_command', 'mass_matrix'):
            assert all(np.isfinite(m.data).all() for m in probe.received[topic(t)])
        # every received message was rejected (counted by reason) or produced one output
        t0 = time.monotonic()
        # /diagnostics is shared: the module's other node publishes there too

        def mine():
            return [
                m
                for t, m in diags
                if t > t0 and any(s.name == f'{name}: input' for s in m.status)
            ]

        assert probe.wait_for(lambda: bool(mine()), 3)
        arr = mine()[-1]
        inp = {
            kv.key: kv.value for s in arr.status if s.name == f'{name}: input' for kv in s.values
        }
        rejected = {
            k[len('rejected.'):]: int(v)
            for k, v in inp.items()
            if k.startswith('rejected.') and k != 'rejected.total'
        }
        js_rejected = sum(v for k, v in rejected.items() if k.startswith('joint_states.'))
        print(
            f'fuzz: sent {sent}, malformed {sent_bad}; node received '
            f"{ {t: inp[t + '.received'] for t in sent} }, rejected {rejected}, outputs "
            f"{inp['outputs.total']}, "
            f'valid sent {len(expected)}, outputs here {len(ffs)}; parameter sets '
            f'{accepted_sets} accepted, '
            f'{rejected_sets} rejected'
        )
        assert int(inp['joint_states.received']) == js_rejected + int(inp['outputs.total'])
        keys = {round(stamp_of(m), 6) for m in ffs}
        answered = {'joint_states.stamp_backwards': len(keys & unanchored.keys())}
        for reason, count in rejected.items():
            assert reason in sent_bad and count <= sent_bad[reason], (reason, count, sent_bad)
        for t in sent:
            if int(inp[f'{t}.received']) == sent[t]:  # nothing lost on the way: exact counts
                for reason, n in sent_bad.items():
                    if reason.startswith(t + '.'):
                        got = rejected.get(reason, 0) + answered.get(reason, 0)
                        assert got == n, (reason, rejected.get(reason, 0), n)
        assert accepted_sets and rejected_sets
    finally:
        rc, out = finish_after(proc, probe)
    assert rc == 0 and 'Traceback' not in out, out
