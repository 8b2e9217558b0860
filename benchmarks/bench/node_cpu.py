"""
Section "node CPU per message": the inverse-dynamics node against a bare rclpy echo node.

Both run as subprocesses fed by this process (``node_latency.Bench``): the node on the
embedded Panda with every output on, the harness sending measured effort so that the
momentum observer runs too; the echo node (``benchmarks/echo_node.py``) subscribes a
JointState and publishes one. Each block sends a fixed number of joint states at 500 Hz or
1 kHz; the CPU time of the process (every thread, ns resolution, from
``/proc/<pid>/task/*/schedstat``; the same quantity as utime + stime of ``/proc/<pid>/stat``)
over the block and a short drain, minus the process's idle CPU over the same wall time
(measured with no messages, before and after the blocks), divided by the messages sent, is
its CPU per message. Blocks alternate echo, node, echo, node ... so that the load of the
machine drifts over both alike; the ratio is the median of the per-pair ratios.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from . import HERE
from .report import Report
from .report import table

#: messages per block, blocks per process and rate (``quick``: fewer)
MESSAGES = 1000
PAIRS, QUICK_PAIRS = 5, 2
RATES = (500.0, 1000.0)
#: the target: the node's CPU per message at most this times the echo's
LIMIT = 1.3
#: seconds of each idle measurement (one before the blocks, one after)
IDLE_S = 1.5
#: seconds waited after a block's last message for its answer before the CPU is read
DRAIN_S = 0.05
#: the backend the node must report before it is measured (a cold cache compiles first)
COMPILED_TIMEOUT = 240.0


def row_name(rate: float) -> str:
    return f'node CPU per joint state / echo at {rate:g} Hz (observer on)'


def _fixed_block(bench, key: str, rate: float, count: int, pid: int) -> tuple[int, float, int]:
    """Publish ``count`` states at ``rate``; return (CPU ns, wall s, answers) incl. drain."""
    from node_latency import cpu_ns

    bench.recv[key].clear()
    period = 1.0 / rate
    c0, w0 = cpu_ns(pid), time.monotonic()
    due = w0
    for _ in range(count):
        now = time.monotonic()
        if due > now:
            time.sleep(due - now)
        bench.publish(key)
        due = max(due + period, time.monotonic() - period)  # behind: no burst to catch up
    time.sleep(DRAIN_S)
    c1, w1 = cpu_ns(pid), time.monotonic()
    return c1 - c0, w1 - w0, len(bench.recv[key])


def _idle_rate(pids: dict) -> dict:
    """CPU ns per wall second of each process while no message comes."""
    from node_latency import cpu_ns

    c0, w0 = {k: cpu_ns(p) for k, p in pids.items()}, time.monotonic()
    time.sleep(IDLE_S)
    w1 = time.monotonic()
    return {k: (cpu_ns(p) - c0[k]) / (w1 - w0) for k, p in pids.items()}


def _wait_compiled(bench, name: str, timeout: float) -> str:
    """Wait until ``/diagnostics`` of node ``name`` says ``dynamics_backend: compiled``."""
    from diagnostic_msgs.msg import DiagnosticArray

    seen = []

    def on_diag(msg):
        for status in msg.status:
            if status.name.startswith(name + ':'):
                seen.extend(kv.value for kv in status.values if kv.key == 'dynamics_backend')

    sub = bench.node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 50)
    try:
        end = time.monotonic() + timeout
        while time.monotonic() < end and 'compiled' not in seen:
            bench.publish('node')  # keep it fed at 20 Hz meanwhile
            time.sleep(0.05)
        return 'compiled' if 'compiled' in seen else (seen[-1] if seen else 'unknown')
    finally:
        bench.node.destroy_subscription(sub)


def measure(quick: bool = False) -> dict:
    """Start the echo node and the node, time the blocks; the raw results or ``error``."""
    import node_latency as nl

    procs, bench = {}, None
    try:
        bench = nl.Bench()
        commands = {
            'echo': [sys.executable, str(HERE / 'echo_node.py'), '--ros-args', '-r',
                     'joint_states:=/bench/js_echo'],
            'node': [sys.executable, '-m', nl.NODE_MODULE, '--ros-args', '-r',
                     'joint_states:=/bench/js_node'],
        }
        for key, cmd in commands.items():
            procs[key] = nl.start(cmd, open(os.devnull, 'w'))
        for key in procs:
            if bench.wait_first(key, 60.0) is None:
                return {'error': f'{key} never answered within 60 s'}
        backend = _wait_compiled(bench, 'inverse_dynamics', COMPILED_TIMEOUT)
        time.sleep(1.0)  # first-message effects, discovery traffic
        pids = {k: p.pid for k, p in procs.items()}
        idle = [_idle_rate(pids)]
        per_msg = {rate: {'echo': [], 'node': []} for rate in RATES}
        answered = {rate: {'echo': 0, 'node': 0} for rate in RATES}
        for rate in RATES:
            for _ in range(QUICK_PAIRS if quick else PAIRS):
                for key in ('echo', 'node'):
                    cpu, wall, got = _fixed_block(bench, key, rate, MESSAGES, pids[key])
                    per_msg[rate][key].append((cpu, wall))
                    answered[rate][key] += got
                    time.sleep(0.1)
        idle.append(_idle_rate(pids))
        rate_idle = {k: float(np.mean([i[k] for i in idle])) for k in pids}
        out = {'backend': backend, 'idle_us_per_s': {k: v * 1e-3 for k, v in rate_idle.items()},
               'answered': answered, 'rates': {}}
        for rate in RATES:
            us = {
                k: [1e-3 * (cpu - rate_idle[k] * wall) / MESSAGES for cpu, wall in blocks]
                for k, blocks in per_msg[rate].items()
            }
            out['rates'][rate] = us
        return out
    except Exception as exc:  # noqa: BLE001 - a benchmark never fails the build
        return {'error': f'{type(exc).__name__}: {exc}'}
    finally:
        for p in procs.values():
            nl.stop(p)
        if bench is not None:
            bench.close()


def section_node_cpu(rep: Report, quick: bool = False) -> None:
    rep.add('## Node CPU per joint state against a bare rclpy echo node', '')
    r = measure(quick)
    if 'error' in r:
        rep.add(f"Not measured: {r['error']}", '')
        for rate in RATES:
            rep.target(row_name(rate), 'n/a (error)', f'<= {LIMIT:g}x', None)
        return
    rows = []
    for rate, us in r['rates'].items():
        e, n = np.array(us['echo']), np.array(us['node'])
        q = float(np.median(n / e))
        rows.append([f'{rate:g} Hz', f'{np.median(e):.0f}', f'{np.median(n):.0f}', f'{q:.2f}x',
                     f"{r['answered'][rate]['echo']} / {r['answered'][rate]['node']} of "
                     f'{len(e) * MESSAGES}'])
        rep.target(row_name(rate), f'{q:.2f}x ({np.median(n):.0f} / {np.median(e):.0f} us)',
                   f'<= {LIMIT:g}x', q <= LIMIT)
    rep.add(*table(['rate', 'echo [us]', 'node [us]', 'node / echo', 'answered echo / node'],
                   rows))
    idle = r['idle_us_per_s']
    rep.add(
        '',
        f'CPU time per message (every thread of the process, `schedstat`), {MESSAGES} messages '
        'per block, blocks alternating echo / node, the process idle CPU subtracted (echo '
        f"{idle['echo']:.0f} us/s, node {idle['node']:.0f} us/s with no messages); medians over "
        'blocks, the ratio the median of the per-pair ratios. The node serves the '
        f"`{r['backend']}` backend, every output on, the observer on (the harness sends "
        'measured effort).',
        '',
    )
