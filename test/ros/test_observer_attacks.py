"""
The observer's inputs under attack, over real DDS.

Joint states with NaN/Inf/huge/partial effort, runtime changes of ``external_torque.*`` at the
edges of their ranges mid-stream, joint states without velocity, and an observer that stops
(disabled, effort gone, input gone) while ``~/collision`` is true. Never a non-finite or
implausible output, never a crash, never a stuck collision flag. Each test prints a figure.
"""

from __future__ import annotations

import threading
import time

from helpers import CONFIG_DIR
from helpers import load
from helpers.effort import CENTRES
from helpers.effort import exact_effort
from helpers.effort import sine_motion
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import unique_name
from newton_euler_ros import dynamics
from newton_euler_ros.external_torque import plausibility_bound
import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Bool  # noqa: E402

MODEL = load('panda')
NAMES = list(MODEL.joint_names)
BOUND = plausibility_bound(MODEL, 0.0)  # 87,000 N·m: the node's default output_limit
RATE = 250.0


class Observed:
    """A node with the effort outputs and its diagnostics collected by a probe."""

    def __init__(self, *params):
        self.name = unique_name('obs')
        args = []
        for p in ('diagnostics_period:=0.1', 'joint_states_qos:=reliable') + params:
            args += ['-p', p]
        self.proc = NodeProcess.module(
            'inverse_dynamics_node', self.name, '--params-file', str(CONFIG_DIR / 'panda.yaml'),
            *args, '-r', f'joint_states:=/{self.name}/joint_states',
        )
        self.probe = Probe(unique_name('probe'))
        self.got = {'collision': [], 'external_torque': [], 'external_wrench': [], 'diag': []}
        for topic, kind in (
            ('collision', Bool), ('external_torque', JointState),
            ('external_wrench', WrenchStamped),
        ):
            self.probe.node.create_subscription(
                kind, f'/{self.name}/{topic}',
                lambda m, t=topic: self.got[t].append((time.monotonic(), m)), 1000,
            )
        status = f'{self.name}: external_torque'
        self.probe.node.create_subscription(
            DiagnosticArray, '/diagnostics',
            lambda m: self.got['diag'].extend(
                (time.monotonic(), {kv.key: kv.value for kv in s.values}, s.message)
                for s in m.status if s.name == status
            ),
            100,
        )
        assert self.proc.wait_for_output('ready', 30), self.proc.output()
        self.pub = self.probe.publisher(f'/{self.name}/joint_states', JointState)
        assert self.probe.wait_connected(f'/{self.name}/joint_states', JointState)

    def play(self, messages, actions=()):
        """
        Publish ``messages`` at :data:`RATE` from a thread; run ``actions`` meanwhile.

        ``actions``: ``(seconds after the start, fn)`` in order, run here (they may call
        services: this thread spins the probe).
        """
        start = time.monotonic()

        def run():
            for k, msg in enumerate(messages):
                while time.monotonic() < start + k / RATE:
                    time.sleep(0.0005)
                self.pub.publish(msg)

        thread = threading.Thread(target=run)
        thread.start()
        pending = list(actions)
        while thread.is_alive():
            if pending and time.monotonic() >= start + pending[0][0]:
                pending.pop(0)[1]()
            else:
                self.probe.executor.spin_once(timeout_sec=0.005)
        thread.join()
        for _, fn in pending:
            fn()

    def outputs(self) -> np.ndarray:
        """Every received r and wrench value (one flat array)."""
        r = [v for _, m in self.got['external_torque'] for v in m.effort]
        w = [
            v for _, m in self.got['external_wrench']
            for v in (m.wrench.force.x, m.wrench.force.y, m.wrench.force.z,
                      m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z)
        ]
        return np.array(r + w, dtype=float)

    def close(self):
        self.probe.close()
        self.proc.close()


def _motion(seconds, start=0.0, t_step=np.inf):
    t = start + np.arange(0.0, seconds, 1.0 / RATE)
    q, qd, qdd = sine_motion(CENTRES['panda'], t, amplitude=0.5)
    return t, q, qd, exact_effort(MODEL, q, qd, qdd, t, t_step)


def _messages(t, q, qd, effort, *, velocity=True, with_effort=True):
    out = []
    for k in range(len(t)):
        msg = joint_state(NAMES, q[k], qd[k] if velocity else None)
        if with_effort:
            msg.effort = [float(x) for x in effort[k]]
        out.append(msg)
    return out


def _check_outputs(node, what: str):
    values = node.outputs()
    assert node.proc.alive(), node.proc.output()[-3000:]
    assert np.isfinite(values).all(), what
    peak = float(np.abs(values).max()) if values.size else 0.0
    assert peak <= BOUND, (what, peak)
    return peak


def test_nan_inf_huge_and_partial_effort_never_give_a_bad_estimate():
    node = Observed()
    try:
        t, q, qd, effort = _motion(4.0)
        attacks = [np.nan, np.inf, -np.inf, 1e308, 1.7e308, -1e308, 1e5, 5e4]
        messages = _messages(t, q, qd, effort)
        for k in range(50, len(t), 25):  # one attacked sample in 25, a joint each time
            value = attacks[(k // 25) % len(attacks)]
            messages[k].effort[(k // 25) % 7] = float(value)
        for k in range(60, len(t), 50):  # partial effort: ignored, never a rejection
            messages[k].effort = messages[k].effort[:3]
        node.play(messages)
        node.probe.spin_for(0.5)
        peak = _check_outputs(node, 'effort attacks')
        assert len(node.got['external_torque']) > 0.3 * len(t)
        assert node.probe.wait_for(lambda: node.got['diag'], 5)
        values = node.got['diag'][-1][1]
        print(
            f'effort attacks: {len(t)} sent, {len(node.got["external_torque"])} estimates, '
            f'max |r|, |F| {peak:.3g} (bound {BOUND:g}), resets {values["resets"]}'
        )
        assert int(values['resets']) >= 10
    finally:
        node.close()


EDGES = [
    # (parameter, value, accepted)
    ('external_torque.gain', 0.01, True),
    ('external_torque.gain', 1e5, True),
    ('external_torque.gain', 0.0, False),
    ('external_torque.gain', 1.1e5, False),
    ('external_torque.gain', float('nan'), False),
    ('external_torque.threshold', [1e-6] * 7, True),
    ('external_torque.threshold', [1e7] * 7, True),
    ('external_torque.threshold', [0.0] * 7, False),
    ('external_torque.threshold', [1.0] * 3, False),
    ('external_torque.damping', 0.0, True),
    ('external_torque.damping', 10.0, True),
    ('external_torque.damping', -1e-9, False),
    ('external_torque.damping', float('inf'), False),
    ('external_torque.enabled', False, True),
    ('external_torque.enabled', True, True),
    ('external_torque.gain', 50.0, True),
]


def test_runtime_changes_at_the_range_edges_mid_stream():
    node = Observed()
    answers = []
    try:
        t, q, qd, effort = _motion(len(EDGES) * 0.25 + 1.0, t_step=2.0)

        def change(name, value, accepted):
            result = node.probe.set_parameters(node.name, {name: value})
            answers.append((name, value, accepted, result.successful))

        actions = [(0.5 + 0.25 * k, lambda e=e: change(*e)) for k, e in enumerate(EDGES)]
        node.play(_messages(t, q, qd, effort), actions)
        node.probe.spin_for(0.5)
        peak = _check_outputs(node, 'range edges')
        assert len(answers) == len(EDGES)
        wrong = [(n, v) for n, v, accepted, ok in answers if accepted != ok]
        assert not wrong, wrong
        print(
            f'range edges: {len(EDGES)} changes ({sum(a[3] for a in answers)} accepted), '
            f'{len(node.got["external_torque"])} estimates, max |r|, |F| {peak:.3g}'
        )
    finally:
        node.close()


def test_joint_states_without_velocity_give_no_estimate_and_say_why():
    node = Observed()
    try:
        t, q, qd, effort = _motion(1.5)
        node.play(_messages(t, q, qd, effort, velocity=False))
        node.probe.spin_for(0.4)
        assert node.proc.alive(), node.proc.output()[-3000:]
        # before: q̇ = 0 gave |r| up to 17 N·m and false ~/collision: true
        assert node.got['external_torque'] == [] and node.got['collision'] == []
        assert node.probe.wait_for(lambda: node.got['diag'], 5)
        values = node.got['diag'][-1][1]
        assert values['state'].startswith('joint_states without velocity'), values['state']
        unused = values['samples_without_velocity']
        print(f'without velocity: {len(t)} sent, 0 estimates, {unused} samples not used')
    finally:
        node.close()


def _collide(node, start):
    t, q, qd, effort = _motion(0.8, start=start, t_step=start + 0.2)
    node.play(_messages(t, q, qd, effort))
    flags = node.got['collision']
    assert node.probe.wait_for(lambda: flags and flags[-1][1].data), node.got['diag'][-1:]
    return t, q, qd


def _cleared_after(node, since: float, timeout: float = 3.0):
    """Seconds until ``~/collision: false`` arrived after ``since`` (None: it did not)."""
    def cleared():
        return any(at >= since and not m.data for at, m in node.got['collision'])

    if not node.probe.wait_for(cleared, timeout):
        return None
    return next(at for at, m in node.got['collision'] if at >= since and not m.data) - since


def test_collision_is_cleared_once_when_the_observer_stops():
    node = Observed(
        'external_torque.gain:=100.0', 'external_torque.threshold:=[1.0,1.0,1.0,1.0,1.0,1.0,1.0]'
    )
    figures = {}
    try:
        # 1. disabled
        _collide(node, 0.0)
        since = time.monotonic()
        assert node.probe.set_parameters(node.name, {'external_torque.enabled': False}).successful
        t, q, qd, effort = _motion(0.4, start=1.0)
        node.play(_messages(t, q, qd, effort))
        figures['disabled'] = _cleared_after(node, since)
        node.probe.spin_for(0.3)
        assert node.got['diag'][-1][2].startswith('idle: disabled'), node.got['diag'][-1]
        assert node.probe.set_parameters(node.name, {'external_torque.enabled': True}).successful
        # 2. effort gone, positions and velocities still coming
        _collide(node, 2.0)
        since = time.monotonic()
        t, q, qd, effort = _motion(1.0, start=3.0)
        node.play(_messages(t, q, qd, effort, with_effort=False))
        figures['effort gone'] = _cleared_after(node, since)
        assert node.got['diag'][-1][2].startswith('idle: no joint state with effort')
        # 3. all input gone: the diagnostics timer
        _collide(node, 5.0)
        since = time.monotonic()
        figures['input gone'] = _cleared_after(node, since)
        node.probe.spin_for(0.3)
        _, values, message = node.got['diag'][-1]
        assert message.startswith('idle: ') and values['collision'] == 'False'
        assert None not in figures.values(), figures
        print('collision cleared after ' + ', '.join(f'{k} {v:.3f} s' for k, v in figures.items()))
        assert node.got['collision'][-1][1].data is False
    finally:
        node.close()


def test_estimate_payload_without_a_payload_says_no_payload_detected():
    from rcl_interfaces.srv import GetParameters
    from std_srvs.srv import Trigger

    node = Observed('payload_estimation.window:=5.0')
    try:
        poses = np.random.default_rng(4).uniform(-1.0, 1.0, (6, 7))
        q = np.repeat(poses, 100, axis=0)
        zero = np.zeros_like(q)
        effort = dynamics.inverse_dynamics(MODEL.with_payload(), q, zero, zero)
        node.play(_messages(np.arange(len(q)) / RATE, q, zero, effort))
        node.probe.spin_for(0.3)
        answer = node.probe.call(
            Trigger, f'/{node.name}/estimate_payload', Trigger.Request(), timeout=20
        )
        # before: applied or refused as 'not positive', with the sign of the round-off
        assert not answer.success and answer.message.startswith('no payload detected')
        assert answer.message.endswith('payload.* unchanged')
        got = node.probe.call(
            GetParameters, f'/{node.name}/get_parameters',
            GetParameters.Request(names=['payload.mass', 'payload.com']),
        ).values
        assert got[0].double_value == 0.0 and list(got[1].double_array_value) == [0.0] * 3
        print(f'no payload: {answer.message}')
    finally:
        node.close()
