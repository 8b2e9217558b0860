"""
Flood: joint_states at 10 kHz for 10 s from another process.

The node (embedded default robot, the Panda; every output on) runs as a subprocess; a second
subprocess (this file run as a script: ``python test/test_flood.py --publish ...``) floods
its ``joint_states`` with sensor-data QoS. The test process meanwhile samples the node's RSS
(``/proc/<pid>/status`` VmRSS) and checks it is alive; before and after the flood it
publishes at a normal rate (200 Hz) and measures the latency publish stamp -> ``~/feedforward``
receipt (the node copies the header stamp; wall clock on both sides).

The flood's rate is scaled to this machine (``timing``): a 1 s flood against the node first
measures what the harness achieves here; the flood runs at the lower of that and 10 kHz, and
the test skips (saying so) when the harness cannot reach a flood at all (2 kHz, 10x the
normal rate).

Asserted: the node stays alive and exits cleanly; its RSS grows < 10 MB; in the window from
1 s to 3 s after the last flood message the latency is back in the normal band measured
before the flood in the same test (median and p90 against generous multiples of the
baseline: a backlog would show up as hundreds of ms); outputs received are finite and equal
the library's value (flood messages carry q, qd as a function of their stamp, so any output
can be checked); the node rejected nothing of the valid flood (``effort`` is NaN throughout).

``-m soak`` (``make soak``): 60 s at 10 kHz with 20 % malformed joint_states and malformed
accelerations / references / wrenches mixed in; rejections counted by reason.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

#: the flood's joint_states name order: reversed model order plus two gripper joints
PANDA = tuple(f'panda_joint{i}' for i in range(1, 8))
EXTRA = ('panda_finger_joint1', 'panda_finger_joint2')
Q0 = np.array([0.1, -0.7, 0.2, -2.2, 0.1, 1.6, 0.7])


def flood_state(t: float):
    """q, qd (model order) the flood publishes for stamp ``t`` [s] (sec + 1e-9 nanosec)."""
    ph = 0.7 * t + np.arange(7)
    return Q0 + 0.4 * np.sin(ph), 0.28 * np.cos(ph)


def _stamp_parts(t: float) -> tuple[int, int]:
    sec = int(t)
    ns = min(int((t - sec) * 1e9), 999_999_999)
    return sec, ns


# ----------------------------------------------------------------------------- publisher process
def publisher_main(argv=None) -> int:
    """Run the flooding process: publish ``rate`` JointStates/s for ``duration`` s, report JSON."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--publish', required=True, help='node name (topics /<name>/...)')
    ap.add_argument('--rate', type=float, default=10_000.0)
    ap.add_argument('--duration', type=float, default=10.0)
    ap.add_argument(
        '--malformed', type=float, default=0.0, help='fraction of malformed joint_states'
    )
    ap.add_argument('--seed', type=int, default=6)
    ap.add_argument(
        '--wait', type=float, default=15.0, help='seconds to wait for the subscriber (0: none)'
    )
    a = ap.parse_args(argv)

    from geometry_msgs.msg import WrenchStamped
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory

    rclpy.init()
    node = rclpy.create_node(f'flood_pub_{os.getpid()}')
    ns = f'/{a.publish}'
    pub = node.create_publisher(JointState, f'{ns}/joint_states', qos_profile_sensor_data)
    others = {
        'desired_accelerations': node.create_publisher(
            Float64MultiArray, f'{ns}/desired_accelerations', 10
        ),
        'reference': node.create_publisher(JointTrajectory, f'{ns}/reference', 10),
        'contact_wrench': node.create_publisher(WrenchStamped, f'{ns}/contact_wrench', 10),
    }
    rng = np.random.default_rng(a.seed)
    names = list(reversed(PANDA)) + list(EXTRA)
    nan9 = [math.nan] * 9
    msg = JointState()
    msg.name = names
    msg.effort = nan9  # real drivers: effort NaN; never a reason to reject
    malformed: dict[str, int] = {}
    end = time.monotonic() + a.wait
    while pub.get_subscription_count() == 0 and time.monotonic() < end:
        time.sleep(0.01)
    if a.malformed:
        while time.monotonic() < end and any(
            p.get_subscription_count() == 0 for p in others.values()
        ):
            time.sleep(0.01)
    print('FLOOD START', flush=True)

    def bad_js(k: int):
        kind = k % 6
        m = JointState()
        t = time.time()
        m.header.stamp.sec, m.header.stamp.nanosec = _stamp_parts(t)
        q, qd = flood_state(t)
        m.name = list(PANDA)
        m.position = [float(x) for x in q]
        m.velocity = [float(x) for x in qd]
        if kind == 0:
            m.position[int(rng.integers(0, 7))] = float(
                rng.choice([math.nan, math.inf, -math.inf])
            )
            r = 'joint_states.non_finite'
        elif kind == 1:
            m.velocity = m.velocity[:3]
            r = 'joint_states.length_mismatch'
        elif kind == 2:
            m.name = list(PANDA[:6]) + [PANDA[0]]
            r = 'joint_states.duplicate_name'
        elif kind == 3:
            m.name = ['wheel_left', 'wheel_right']
            m.position, m.velocity = [0.0, 0.0], [math.nan, math.nan]
            r = 'joint_states.no_model_joints'
        elif kind == 4:
            m.name, m.position, m.velocity = [], [], []
            r = 'joint_states.empty'
        else:
            m.header.stamp.sec, m.header.stamp.nanosec = _stamp_parts(t - 100.0)
            r = 'joint_states.stamp_backwards'
        malformed[r] = malformed.get(r, 0) + 1
        return m

    def bad_other(k: int):
        kind = k % 4
        if kind == 0:
            r, topic, m = (
                'desired_accelerations.wrong_length',
                'desired_accelerations',
                Float64MultiArray(data=[1.0] * 3),
            )
        elif kind == 1:
            d = [0.0] * 7
            d[3] = math.nan
            r, topic, m = (
                'desired_accelerations.non_finite',
                'desired_accelerations',
                Float64MultiArray(data=d),
            )
        elif kind == 2:
            r, topic, m = (
                'reference.no_points',
                'reference',
                JointTrajectory(joint_names=list(PANDA)),
            )
        else:
            m = WrenchStamped()
            m.wrench.force.x = math.inf
            r, topic = 'contact_wrench.non_finite', 'contact_wrench'
        malformed[r] = malformed.get(r, 0) + 1
        others[topic].publish(m)

    sent = 0
    rate, duration = a.rate, a.duration
    t0 = time.perf_counter()
    last_wall = time.time()
    nbad = 0
    try:
        while True:
            el = time.perf_counter() - t0
            if el >= duration:
                break
            target = int(el * rate) + 1
            while sent < target:
                if a.malformed and rng.random() < a.malformed:
                    pub.publish(bad_js(nbad))
                    nbad += 1
                    if nbad % 20 == 0:
                        bad_other(nbad // 20)
                else:
                    t = time.time()
                    msg.header.stamp.sec, msg.header.stamp.nanosec = _stamp_parts(t)
                    q, qd = flood_state(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
                    msg.position = list(reversed(q.tolist())) + [0.02, 0.02]
                    msg.velocity = list(reversed(qd.tolist())) + [math.nan, math.nan]
                    pub.publish(msg)
                    last_wall = t
                sent += 1
            ahead = sent / rate - (time.perf_counter() - t0)
            if ahead > 0:
                time.sleep(ahead)
        elapsed = time.perf_counter() - t0
    finally:
        print(
            json.dumps(
                {
                    'sent': sent,
                    'elapsed': elapsed,
                    'rate': sent / elapsed,
                    'last_wall': last_wall,
                    'malformed': malformed,
                }
            ),
            flush=True,
        )
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__' and '--publish' in sys.argv:
    sys.exit(publisher_main())

# ----------------------------------------------------------------------------- the test
# Imported only here: the publisher process (this file run as a script, above) must start fast
# and has neither ``test/`` on its path nor a use for the test's imports.
import signal  # noqa: E402, I100

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from helpers.ros import fastdds_segments  # noqa: E402
from helpers.ros import mapped_by_live_process  # noqa: E402
from helpers.ros import NodeProcess  # noqa: E402
from helpers.ros import Probe  # noqa: E402
from helpers.ros import PYTHON  # noqa: E402
from helpers.ros import rss  # noqa: E402
from helpers.ros import segments_of  # noqa: E402
from helpers.ros import stamp_of  # noqa: E402
from helpers.ros import unique_name  # noqa: E402
from helpers.timing import bare_node_shutdown  # noqa: E402
from helpers.timing import MIN_FLOOD_HZ  # noqa: E402
from helpers.timing import scaled_bound  # noqa: E402
from newton_euler_ros import dynamics  # noqa: E402
from newton_euler_ros.configs import config_path  # noqa: E402
from newton_euler_ros.model import RobotModel  # noqa: E402
import pytest  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
from rclpy.qos import ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

pytestmark = pytest.mark.ros

MB = 1024 * 1024
#: the probe's output subscriptions: best effort (no back-pressure on the node), the last 200 kept
KEEP_200 = QoSProfile(depth=200, reliability=ReliabilityPolicy.BEST_EFFORT)
NORMAL_HZ = 200.0


class Latency:
    """
    Publish model-order JointStates at a normal rate, stamped with the wall clock.

    Records the latency stamp -> feedforward receipt for each one that comes back.
    """

    def __init__(self, probe: Probe, name: str):
        self.probe, self.name = probe, name
        self.sent: dict[tuple[int, int], float] = {}  # stamp -> wall time sent
        self.latency: dict[tuple[int, int], float] = {}  # stamp -> seconds
        self.flood_outputs: list = []  # feedforward for the flood's messages
        self.all_outputs = 0
        self.non_finite = 0
        self.normal_last = None
        probe.node.create_subscription(JointState, f'/{name}/feedforward', self._on_ff, KEEP_200)
        self.pub = probe.publisher(f'/{name}/joint_states', JointState, qos_profile_sensor_data)

    def _on_ff(self, m):
        now = time.time()
        self.all_outputs += 1
        if not np.isfinite(m.effort).all():
            self.non_finite += 1
        key = (m.header.stamp.sec, m.header.stamp.nanosec)
        if key in self.sent:
            self.latency[key] = now - stamp_of(m)
            self.normal_last = m
        elif len(self.flood_outputs) < 2000:
            self.flood_outputs.append(m)

    def run(self, seconds: float, q=Q0) -> list[tuple[float, float | None]]:
        """Publish at NORMAL_HZ for ``seconds``; [(wall send time, latency or None)]."""
        ex = self.probe.executor
        period = 1.0 / NORMAL_HZ
        keys = []
        t0 = time.monotonic()
        k = 0
        msg = JointState()
        msg.name = list(PANDA)
        msg.position = [float(x) for x in q]
        msg.velocity = [0.0] * 7
        msg.effort = [math.nan] * 7
        while time.monotonic() - t0 < seconds:
            t = time.time()
            key = _stamp_parts(t)
            msg.header.stamp.sec, msg.header.stamp.nanosec = key
            self.sent[key] = stamp_of(msg)
            self.pub.publish(msg)
            keys.append(key)
            k += 1
            deadline = t0 + k * period
            while True:
                rem = deadline - time.monotonic()
                if rem <= 0:
                    break
                ex.spin_once(timeout_sec=rem)
        self.probe.spin_for(0.3)  # late arrivals
        return [(self.sent[key], self.latency.get(key)) for key in keys]


def _band(samples):
    lat = np.array([x for _, x in samples if x is not None])
    return lat, len(lat) / max(1, len(samples))


def _diag_input(diags, name, after):
    for t, m in reversed(diags):
        if t > after:
            for s in m.status:
                if s.name == f'{name}: input':
                    return {kv.key: kv.value for kv in s.values}
    return None


def _start_flood(name: str, rate: float, duration: float, malformed: float = 0.0):
    """Start the flooding process (this file run as a script); wait for 'FLOOD START'."""
    flood = NodeProcess(
        [
            PYTHON,
            os.path.abspath(__file__),
            '--publish',
            name,
            '--rate',
            str(rate),
            '--duration',
            str(duration),
            '--malformed',
            str(malformed),
        ]
    )
    assert flood.wait_for_output('FLOOD START', 30), flood.output()
    return flood


def _report(flood) -> dict:
    """Return the flooding process's JSON report, once it has ended by itself."""
    assert flood.proc.wait(30) == 0, flood.output()
    return json.loads(flood.output().strip().splitlines()[-1])


def _achievable_rate(name: str, rate: float) -> dict:
    """Measure what the harness achieves here: a 1 s flood of the node at ``rate``."""
    flood = _start_flood(name, rate, 1.0)
    try:
        res = _report(flood)
    finally:
        flood.close()
    print(f"timing: the flood harness reached {res['rate']:.0f} Hz (asked {rate:.0f})")
    if res['rate'] < MIN_FLOOD_HZ:
        pytest.skip(
            f"the flood harness reached only {res['rate']:.0f} Hz against the node on this "
            f'machine (a flood needs {MIN_FLOOD_HZ:.0f} Hz): it cannot produce the load'
        )
    return res


def run_flood(rate: float, duration: float, malformed: float):
    name = unique_name('idn_flood')
    node = NodeProcess.module(
        'inverse_dynamics_node',
        name,
        '-p',
        'diagnostics_period:=0.5',
        '-r',
        f'joint_states:=/{name}/joint_states',
    )
    probe = None
    flood = None
    report = {}
    try:
        assert node.wait_for_output('ready', 60), node.output()
        assert "embedded default robot 'panda'" in node.output()
        node.wait_for_backend()  # the flood meets the compiled path, as a running node's
        pid = node.proc.pid
        model = RobotModel.from_yaml(config_path('panda'))
        probe = Probe(unique_name('flood_probe'))
        lat = Latency(probe, name)
        for t, typ in (
            ('gravity_compensation', JointState),
            ('effort_command', Float64MultiArray),
            ('mass_matrix', Float64MultiArray),
        ):
            probe.subscribe(f'/{name}/{t}', typ, KEEP_200)
        diags = []
        probe.node.create_subscription(
            DiagnosticArray, '/diagnostics', lambda m: diags.append((time.monotonic(), m)), 50
        )
        assert probe.wait_connected(
            f'/{name}/joint_states', JointState, qos=qos_profile_sensor_data
        )
        assert probe.wait_for(lambda: probe.node.count_publishers(f'/{name}/feedforward') > 0, 10)

        # warm-up (discovery, JIT); what the flood harness achieves here (the rate is scaled
        # to it); then the baseline band at the normal rate
        warm = lat.run(1.0)
        assert any(x is not None for _, x in warm), node.output()
        calibration = _achievable_rate(name, rate)
        rate = min(rate, calibration['rate'])
        probe.spin_for(1.0)
        # up to 3 attempts: one stall of this shared 2-core machine (seen once in CI: 10 % of a
        # 2 s baseline unanswered, nothing wrong with the node) must not become the normal band
        base_ratios = []
        for _ in range(3):
            base = lat.run(2.0)
            base_lat, base_ratio = _band(base)
            base_ratios.append(round(base_ratio, 3))
            if base_ratio > 0.9:
                break
        assert (
            base_ratio > 0.9
        ), f'normal-rate messages answered in 3 baseline attempts: {base_ratios}'
        b_med, b_p90 = float(np.median(base_lat)), float(np.percentile(base_lat, 90))
        # the value for a normal-rate input equals the library's
        expect0 = dynamics.inverse_dynamics(model, Q0, np.zeros(7), np.zeros(7))
        rss_before = rss(pid)
        # what the node has received so far (the calibration flood included)
        t_d = time.monotonic()
        assert probe.wait_for(lambda: _diag_input(diags, name, t_d) is not None, 3)
        received_before = int(_diag_input(diags, name, t_d)['joint_states.received'])
        normal_before = len(lat.sent)

        # the flood, from another process
        flood = _start_flood(name, rate, duration, malformed)
        rss_peak = rss_before
        t_flood = time.monotonic()
        while flood.alive() and time.monotonic() - t_flood < duration + 30:
            assert node.alive(), node.output()[-3000:]
            rss_peak = max(rss_peak, rss(pid))
            time.sleep(0.2)
        res = _report(flood)
        assert node.alive(), node.output()[-3000:]

        # after the flood: normal rate again; the window 1..3 s after the last flood message
        probe.spin_for(0.2)  # take the flood's outputs queued in the probe first (its own backlog)
        post = lat.run(max(0.5, res['last_wall'] + 3.2 - time.time()))
        rss_after = rss(pid)
        rss_peak = max(rss_peak, rss_after)
        post_lat_all = [(t - res['last_wall'], x) for t, x in post]
        window = [(t, x) for t, x in post_lat_all if 1.0 <= t <= 3.0]
        w_lat, w_ratio = _band(window)
        bins = {}
        for t, x in post_lat_all:
            bins.setdefault(int(t // 0.1), []).append(x)
        # the normal band: generous against load jitter on a shared 2-core machine; a backlog
        # (messages queued during the flood) shows up as 100s of ms or as no answer at all
        thr_med, thr_p90 = 3.0 * b_med + 0.010, 3.0 * b_p90 + 0.020
        first_post = post_lat_all[0][0]
        recovered = next(
            (
                round(k * 0.1, 1)
                for k, xs in sorted(bins.items())
                if sum(x is not None for x in xs) >= 0.8 * len(xs)
                and np.median([x for x in xs if x is not None]) <= thr_med
            ),
            None,
        )
        # diagnostics after everything: what the node received, output and rejected
        t_d = time.monotonic()
        assert probe.wait_for(lambda: _diag_input(diags, name, t_d) is not None, 3)
        inp = _diag_input(diags, name, t_d)
        report = {
            'achieved_rate_hz': round(res['rate'], 1),
            'sent': res['sent'],
            'elapsed_s': round(res['elapsed'], 2),
            'node_received': int(inp['joint_states.received']),
            'node_outputs': int(inp['outputs.total']),
            'node_received_during_flood': int(inp['joint_states.received'])
            - received_before
            - (len(lat.sent) - normal_before),
            'flood_rate_asked_hz': round(rate, 1),
            'rejected': {k[9:]: int(v) for k, v in inp.items() if k.startswith('rejected.')},
            'rss_before_mb': round(rss_before / MB, 2),
            'rss_peak_growth_mb': round((rss_peak - rss_before) / MB, 2),
            'rss_growth_mb': round((rss_after - rss_before) / MB, 2),
            'baseline_ms': {'median': round(b_med * 1e3, 3), 'p90': round(b_p90 * 1e3, 3)},
            'baseline_answered': base_ratios,
            'after_1_3s_ms': {
                'median': round(float(np.median(w_lat)) * 1e3, 3) if len(w_lat) else None,
                'p90': round(float(np.percentile(w_lat, 90)) * 1e3, 3) if len(w_lat) else None,
                'answered': round(w_ratio, 3),
            },
            'post_starts_after_s': round(first_post, 3),
            'recovered_after_s': recovered,
            'flood_outputs_checked': len(lat.flood_outputs),
            'malformed_sent': res['malformed'],
        }
        print('flood:', json.dumps(report))

        # --- assertions
        assert node.alive(), node.output()[-3000:]
        # the rate asked is what the harness reached here in its 1 s calibration
        reached = res['rate']
        assert reached > 0.5 * rate, f'the flood only reached {reached:.0f} Hz of {rate:.0f}'
        # it really was flooded: far more than the normal rate arrived and was processed
        assert report['node_received_during_flood'] > 0.5 * NORMAL_HZ * duration, report
        assert rss_after - rss_before < 10 * MB, report
        # within 1 s of the flood, or in the first bins the harness could measure: on a loaded
        # machine its own backlog can start the measurement after 1 s (seen: 1.03 s)
        assert recovered is not None and recovered <= max(1.0, round(first_post, 1) + 0.1), report
        # answered in the 2 s window from 1 s after the flood: > 85 % leaves room for one stall
        # of the machine like the baseline's; a backlog or a stuck node answers (almost) nothing
        assert w_ratio > 0.85, report
        assert np.median(w_lat) <= thr_med and np.percentile(w_lat, 90) <= thr_p90, report
        # every output finite; flood outputs equal the library's value for their stamp
        assert lat.non_finite == 0
        assert len(lat.flood_outputs) >= 5, report
        for m in lat.flood_outputs:
            assert list(m.name) == list(PANDA)
            q, qd = flood_state(stamp_of(m))
            np.testing.assert_allclose(
                m.effort,
                dynamics.inverse_dynamics(model, q, qd, np.zeros(7)),
                rtol=1e-12,
                atol=1e-9,
            )
        done = list(lat.latency)
        assert done
        for t, typ_field in (
            ('gravity_compensation', 'effort'),
            ('effort_command', 'data'),
            ('mass_matrix', 'data'),
        ):
            msgs = probe.received[f'/{name}/{t}']
            assert msgs, t
            assert all(np.isfinite(getattr(m, typ_field)).all() for m in msgs), t
        grav = [
            m
            for m in probe.received[f'/{name}/gravity_compensation']
            if (m.header.stamp.sec, m.header.stamp.nanosec) not in lat.sent
        ]
        for m in grav[:200]:
            q, _ = flood_state(stamp_of(m))
            np.testing.assert_allclose(
                m.effort, dynamics.gravity_torques(model, q), rtol=1e-12, atol=1e-9
            )
        # the normal-rate outputs (fixed q) equal the library's value: checked on the last one
        last_normal = [
            m
            for m in probe.received[f'/{name}/gravity_compensation']
            if (m.header.stamp.sec, m.header.stamp.nanosec) in lat.sent
        ]
        assert last_normal
        np.testing.assert_allclose(
            last_normal[-1].effort, dynamics.gravity_torques(model, Q0), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(lat.normal_last.effort, expect0, rtol=0, atol=1e-12)
        # rejections: none for the valid flood; for the soak each counted (at most what was sent)
        rejected = {k: v for k, v in report['rejected'].items() if k != 'total'}
        if not malformed:
            assert rejected == {}, rejected
        else:
            for reason, n in res['malformed'].items():
                assert 0 < rejected.get(reason, 0) <= n, (reason, rejected.get(reason), n)
            assert set(rejected) <= set(res['malformed']), rejected
        return report
    finally:
        if flood is not None:
            flood.close()
        if probe is not None:
            probe.close()
        rc, elapsed = node.stop()
        out = node.output()
        node.close()
        assert rc == 0, out[-3000:]
        assert 'Traceback' not in out, out[-3000:]


@pytest.mark.timing
def test_flood_10khz_10s():
    run_flood(10_000.0, 10.0, 0.0)


@pytest.mark.timing
@pytest.mark.soak
def test_flood_soak_60s_mixed_malformed():
    run_flood(10_000.0, 60.0, 0.2)


@pytest.mark.timing
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_signal_during_flood_ends_node_cleanly(sig):
    """
    Shutdown under load: SIGINT/SIGTERM in the middle of a 10 kHz flood still end the node.

    Within 1 s (or 3x what a bare rclpy node takes to end here), exit 0, no traceback, none
    of its Fast DDS segments left behind. The flood is as fast as the harness gets here.
    """
    bound = scaled_bound(1.0, bare_node_shutdown(), 'a bare rclpy node ends in')
    name = unique_name('idn_flood_sig')
    node = NodeProcess.module(
        'inverse_dynamics_node', name, '-r', f'joint_states:=/{name}/joint_states'
    )
    flood = None
    try:
        assert node.wait_for_output('ready', 60), node.output()
        flood = _start_flood(name, 10_000.0, 4.0)
        time.sleep(1.5)
        assert node.alive() and flood.alive()
        own = segments_of(node.proc.pid)
        rc, elapsed = node.stop(sig, timeout=5.0)
        out = node.output()
        assert flood.proc.wait(20) == 0, flood.output()  # the publisher does not care
    finally:
        if flood is not None:
            flood.close()
        node.close()
    assert rc == 0, out[-3000:]
    assert elapsed < bound, f'took {elapsed:.2f} s (bound {bound:.2f} s)'
    assert 'Traceback' not in out and 'Exception' not in out, out[-3000:]
    assert own, 'the node mapped no Fast DDS shared-memory segment'
    new = own & fastdds_segments()
    leftovers = new - mapped_by_live_process(new)
    assert not leftovers, f'Fast DDS segments left behind: {sorted(leftovers)}'


_SHUTDOWN_IN_CALLBACK = r"""
import rclpy
from std_msgs.msg import String
from newton_euler_ros.node.ros.spin import spin_until_shutdown

rclpy.init()
node = rclpy.create_node("shutdown_in_callback_%d")
pub = node.create_publisher(String, "~/out", 10)

def tick():
    rclpy.shutdown()  # what rclpy's SIGINT/SIGTERM handler does, from its thread
    pub.publish(String(data="late"))  # the callback was still publishing: RCLError

node.create_timer(0.05, tick)
spin_until_shutdown(node)
node.destroy_node()
rclpy.try_shutdown()
print("clean shutdown")
"""


@pytest.mark.parametrize('executor', ['events', 'single'])
def test_context_shut_down_inside_a_callback_is_a_clean_shutdown(executor):
    """
    The race behind a traceback seen once with SIGTERM during the flood, made deterministic.

    The context is shut down while a callback publishes -> spin_until_shutdown returns.
    """
    import subprocess

    env = dict(os.environ, NEWTON_EULER_EXECUTOR=executor)
    res = subprocess.run(
        [PYTHON, '-c', _SHUTDOWN_IN_CALLBACK % os.getpid()],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    assert 'clean shutdown' in res.stdout and 'Traceback' not in res.stderr, (
        res.stdout + res.stderr
    )
