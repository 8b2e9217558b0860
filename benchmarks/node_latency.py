#!/usr/bin/env python3
"""
Node latency (target 3): the inverse-dynamics node against a bare rclpy echo node.

Both run as subprocesses: ``newton_euler_ros.node.ros.inverse_dynamics_node`` on the embedded Panda
(7-DoF, every output on: feedforward, effort command, gravity compensation, mass matrix) and
``benchmarks/echo_node.py`` (JointState in -> JointState out, nothing computed). This process
publishes ``joint_states`` (header stamp = publish time) and receives ``~/feedforward``; the
latency of a message is receipt time minus its stamp. Blocks alternate between the two nodes
(echo, node, echo, node ...) so that load drifts hit both alike:

* 1 kHz, 2 x 2.5 s per node: p50 / p99 / max latency, and the CPU use of the node process
  (``/proc/<pid>/stat`` utime + stime over the block);
* 2 kHz, 8 x 1.5 s per node (24 000 messages each): messages lost (published, never answered).
  Both lose a few per thousand, in bursts, when this 2-core machine stalls a process for
  longer than the depth-5 best-effort queue covers (2.5 ms at 2 kHz): too few, and too
  bursty, for one short block to rank the two. The blocks are compared pairwise with a
  one-sided sign-flip permutation test (``more_lost_p``).

The observer (doc/effort.md): the harness publishes effort, so the node above runs the
momentum observer, and its 1 kHz p99 is compared with the echo's. A third process, the same
node with ``external_torque.enabled:=false``, alternates with it in :data:`OBSERVER_PAIRS`
short 1 kHz block pairs (short blocks: the load of this shared machine drifts less between the
two of a pair), the two swapping roles every :data:`OBSERVER_SWAP` pairs: the observer's extra
CPU per message is the mean of the two processes' medians of the paired differences (CPU time
summed over the process's threads from ``/proc/<pid>/task/*/schedstat``, ns resolution).

Also reported: time from starting the node process to its first ``~/feedforward``.
Run alone: ``bash scripts/ros_env.sh .venv/bin/python benchmarks/node_latency.py``.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
NODE_MODULE = 'newton_euler_ros.node.ros.inverse_dynamics_node'
JOINTS = [f'panda_joint{i}' for i in range(1, 8)]


def node_available() -> bool:
    return (ROOT / 'newton_euler_ros' / 'node' / 'ros' / 'inverse_dynamics_node.py').is_file()


def more_lost_p(node_blocks: list[int], echo_blocks: list[int]) -> float:
    """
    One-sided paired sign-flip (permutation) test that the node loses more than the echo node.

    The blocks alternate in time (echo, node, echo, node, ...), so block ``i`` of each forms a
    pair run under the same machine conditions. Losses come in bursts, so the unit is the block,
    not the message (a per-message binomial test would count one 20-message burst as 20
    independent events). Under the null hypothesis the sign of each difference
    ``node_i - echo_i`` is a coin flip; returns the share of the 2^k sign assignments whose
    sum is at least the observed one: small (< 0.05) means the node loses significantly more.
    With 8 pairs the smallest possible value is 1/256.
    """
    import itertools

    d = [a - b for a, b in zip(node_blocks, echo_blocks)]
    obs = sum(d)
    if obs <= 0:
        return 1.0
    signs = list(itertools.product((1, -1), repeat=len(d)))
    return sum(1 for sg in signs if sum(x * y for x, y in zip(sg, d)) >= obs) / len(signs)


def cpu_ns(pid: int) -> int | None:
    """
    Return the CPU time of a process's threads [ns] (``schedstat``; None if unavailable).

    Threads that ended before the call are not counted; the node's threads live as long as
    it does.
    """
    total = 0
    try:
        for task in os.listdir(f'/proc/{pid}/task'):
            with open(f'/proc/{pid}/task/{task}/schedstat') as f:
                total += int(f.read().split()[0])
    except (OSError, ValueError, IndexError):
        return None
    return total


#: the OS name of the node's joint_states thread (node/ros/hot_path.py)
CALLBACK_THREAD = 'ne_joint_states'


def thread_cpu_ns(pid: int, name: str = CALLBACK_THREAD) -> int | None:
    """Return the CPU time of the process's threads called ``name`` [ns] (None: none)."""
    total, found = 0, False
    try:
        for task in os.listdir(f'/proc/{pid}/task'):
            with open(f'/proc/{pid}/task/{task}/comm') as f:
                if f.read().strip() != name:
                    continue
            with open(f'/proc/{pid}/task/{task}/schedstat') as f:
                total += int(f.read().split()[0])
            found = True
    except (OSError, ValueError, IndexError):
        return None
    return total if found else None


def cpu_ticks(pid: int) -> int:
    """Return utime + stime of a process, in clock ticks."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return int(fields[11]) + int(fields[12])  # fields 14, 15 of stat(5)


class Bench:

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import JointState

        self.rclpy = rclpy
        self.JointState = JointState
        rclpy.init()
        self.node = rclpy.create_node('latency_bench')
        # the harness's own receiver: rclpy's EventsExecutor costs about half of what the
        # SingleThreadedExecutor does per wake-up (spun with a timeout: spin() without one hangs)
        self.ex = SingleThreadedExecutor()
        if os.environ.get('NE_BENCH_EXECUTOR', 'events') == 'events':
            try:
                from rclpy.experimental.events_executor import EventsExecutor

                self.ex = EventsExecutor()
            except ImportError:
                pass
        self.executor_name = type(self.ex).__name__
        self.ex.add_node(self.node)
        qos = QoSProfile(depth=100)
        self.pubs = {
            'echo': self.node.create_publisher(JointState, '/bench/js_echo', 10),
            'node': self.node.create_publisher(JointState, '/bench/js_node', 10),
        }
        self.recv = {'echo': {}, 'node': {}}
        self.node.create_subscription(
            JointState, '/echo/feedforward', lambda m: self._on('echo', m), qos
        )
        self.node.create_subscription(
            JointState, '/inverse_dynamics/feedforward', lambda m: self._on('node', m), qos
        )
        self.msg = JointState()
        self.msg.name = JOINTS
        self.rng = np.random.default_rng(0)
        # receipts are taken by a thread that only spins; the main thread only publishes (sleeping
        # between messages), so the harness never delays a publish behind a receipt or vice versa
        sys.setswitchinterval(1e-4)
        self._clients = {}
        self._running = True
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def add_target(self, key: str, joint_states: str, feedforward: str) -> None:
        """Another node to time: publish to ``joint_states``, receive ``feedforward``."""
        from rclpy.qos import QoSProfile

        self.pubs[key] = self.node.create_publisher(self.JointState, joint_states, 10)
        self.recv[key] = {}
        self.node.create_subscription(
            self.JointState, feedforward, lambda m: self._on(key, m), QoSProfile(depth=100)
        )

    def _spin(self):
        while self._running:
            try:
                self.ex.spin_once(timeout_sec=0.05)
            except Exception:  # noqa: BLE001 - shutdown races
                if self._running:
                    raise

    def _on(self, key, msg):
        t = time.time_ns()
        self.recv[key][msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec] = t

    def publish(self, key) -> int:
        msg = self.msg
        msg.position = self.rng.uniform(-1.0, 1.0, 7).tolist()
        msg.velocity = self.rng.uniform(-0.5, 0.5, 7).tolist()
        # measured effort: the node also runs the momentum observer (doc/effort.md)
        msg.effort = self.rng.uniform(-5.0, 5.0, 7).tolist()
        t = time.time_ns()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t, 1_000_000_000)
        self.pubs[key].publish(msg)
        return t

    def set_observer(self, node_name: str, enabled: bool, timeout: float = 10.0) -> None:
        """Set ``external_torque.enabled`` of ``node_name`` through its parameter service."""
        from rcl_interfaces.msg import Parameter
        from rcl_interfaces.msg import ParameterType
        from rcl_interfaces.msg import ParameterValue
        from rcl_interfaces.srv import SetParameters

        client = self._clients.get(node_name)
        if client is None:
            client = self.node.create_client(SetParameters, f'/{node_name}/set_parameters')
            self._clients[node_name] = client
        if not client.wait_for_service(timeout_sec=timeout):
            raise RuntimeError(f'/{node_name}/set_parameters not available')
        value = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=enabled)
        request = SetParameters.Request(
            parameters=[Parameter(name='external_torque.enabled', value=value)]
        )
        future = client.call_async(request)  # answered by the receiver thread's executor
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end:
            time.sleep(0.005)
        result = future.result() if future.done() else None
        if result is None or not result.results[0].successful:
            raise RuntimeError(f'{node_name}: external_torque.enabled := {enabled} refused')

    def spin_for(self, seconds: float):
        time.sleep(seconds)  # the receiver thread spins meanwhile

    def wait_first(self, key, timeout: float) -> float | None:
        """Publish at 20 Hz until ``key`` answers; seconds waited, or None."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            self.publish(key)
            self.spin_for(0.05)
            if self.recv[key]:
                return time.monotonic() - t0
        return None

    def block(self, key, rate: float, duration: float, pid: int, drain: float = 0.3) -> dict:
        """
        Publish to ``key`` at ``rate`` for ``duration`` s; return the latencies.

        Latencies [s] and CPU use of ``pid``; ``drain`` [s]: wait for answers in flight.
        """
        self.recv[key].clear()
        sent = []
        period = 1.0 / rate
        n0, c0, w0 = cpu_ns(pid), cpu_ticks(pid), time.monotonic()
        h0 = thread_cpu_ns(pid)
        t_next = w0
        end = w0 + duration
        while True:
            now = time.monotonic()
            if now >= end:
                break
            if now >= t_next:
                sent.append(self.publish(key))
                t_next += period
                if now - t_next > period:  # fell behind (machine busy): do not burst
                    t_next = now + period
            else:
                time.sleep(t_next - now)
        c1, w1, n1 = cpu_ticks(pid), time.monotonic(), cpu_ns(pid)
        h1 = thread_cpu_ns(pid)
        self.spin_for(drain)  # answers still in flight
        got = dict(self.recv[key])
        lat = np.array([got[s] - s for s in sent if s in got], dtype=float) * 1e-9
        return {
            'sent': len(sent),
            'received': int(lat.size),
            'lat': lat,
            'cpu': (c1 - c0) / os.sysconf('SC_CLK_TCK') / (w1 - w0),
            # CPU per message sent [s] at ns resolution (None without schedstat)
            'cpu_msg': None if n0 is None or n1 is None else (n1 - n0) * 1e-9 / max(len(sent), 1),
            # the same for the node's joint_states thread alone (None: no such thread)
            'thread_msg': (
                None if h0 is None or h1 is None else (h1 - h0) * 1e-9 / max(len(sent), 1)
            ),
            'rate': len(sent) / (w1 - w0),
        }

    def close(self):
        self._running = False
        self._thread.join(timeout=2.0)
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def ready_time(log: Path, t0: float) -> float | None:
    """
    Return the seconds from launch to the process's ``ready`` log line.

    rclpy log stamps are wall-clock.
    """
    for line in log.read_text(errors='replace').splitlines():
        m = re.match(r'\[INFO\] \[(\d+\.\d+)\] \[[^\]]+\]: ready$', line.strip())
        if m:
            return float(m.group(1)) - t0
    return None


def callback_profile(n: int = 2000) -> list:
    """
    Measure the per-message cost of the node's callback, in this process.

    Runs with rclpy initialised and no DDS peers: ``[(part, microseconds)]``. Reads node
    internals; returns ``[]`` if they changed shape.
    """
    import timeit

    from newton_euler_ros import dynamics
    from newton_euler_ros.node import diagnostics
    from newton_euler_ros.node.ros.inverse_dynamics_node import InverseDynamicsNode
    from sensor_msgs.msg import JointState

    node = InverseDynamicsNode(node_name='latency_profile')
    try:
        core, logic = node.core, node.core.logic
        msg = JointState()
        msg.name = JOINTS
        rng = np.random.default_rng(1)
        msg.position = rng.uniform(-1, 1, 7).tolist()
        msg.velocity = rng.uniform(-1, 1, 7).tolist()

        def stamp():
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(time.time_ns(), 1_000_000_000)

        def full():
            stamp()
            core._on_joint_state(msg)

        def logic_only():
            stamp()
            logic.on_joint_state(
                msg.name, msg.position, msg.velocity, time.time(), time.monotonic()
            )

        full()
        out = logic.last
        q, qd = np.array(msg.position), np.array(msg.velocity)
        m = logic.model
        parts = [
            ('whole callback (`_on_joint_state`)', full),
            ('- logic (`InverseDynamicsLogic.on_joint_state`)', logic_only),
            (
                '- publishing the 4 outputs (`_publish`)',
                lambda: core._publish(out, msg.header.stamp),
            ),
            (
                '-- in the logic: dynamics (inverse_dynamics + gravity_torques + mass_matrix)',
                lambda: (
                    dynamics.inverse_dynamics(m, q, qd, np.zeros(7)),
                    dynamics.gravity_torques(m, q),
                    dynamics.mass_matrix(m, q),
                ),
            ),
        ]
        if hasattr(diagnostics, 'mass_matrix_stats'):
            mm = dynamics.mass_matrix(m, q)
            parts.append(
                (
                    '-- not per message: `mass_matrix_stats` (eigenvalues, computed when '
                    'diagnostics read them)',
                    lambda: diagnostics.mass_matrix_stats(mm),
                )
            )
        if hasattr(logic, 'merger'):
            parts.append(
                (
                    '-- in the logic: joint-state merge/validation (`merger.update`)',
                    lambda: logic.merger.update(
                        msg.name, msg.position, msg.velocity, time.time(), time.monotonic()
                    ),
                )
            )
        res = []
        for label, f in parts:
            f()
            res.append((label, 1e6 * min(timeit.repeat(f, number=n // 4, repeat=4)) / (n // 4)))
        return res
    except Exception:  # noqa: BLE001 - a profile of someone else's internals: best effort
        return []
    finally:
        node.destroy_node()


VARIANTS = (
    ('bare echo (the baseline above)', []),
    (
        "echo + 5 idle publishers, 5 idle subscriptions, a timer (the node's entity count)",
        ['--extra', '5'],
    ),
    (
        'same, entities created with `use_default_callbacks=False` (no QoS-event waitables)',
        ['--extra', '5', '--no-event-handlers'],
    ),
    (
        'same entities (with event handlers), spun by `EventsExecutor`',
        ['--extra', '5', '--events'],
    ),
)


def executor_variants(bench, logdir: Path) -> list:
    """
    Measure what rclpy itself costs.

    The echo node with more entities / other settings (1 kHz, 2 kHz).
    """
    rows = []
    for label, extra in VARIANTS:
        cmd = [
            sys.executable,
            str(HERE / 'echo_node.py'),
            *extra,
            '--ros-args',
            '-r',
            'joint_states:=/bench/js_echo',
        ]
        proc = start(cmd, open(logdir / 'variant.log', 'w'))
        try:
            bench.recv['echo'].clear()
            if bench.wait_first('echo', 30.0) is None:
                rows.append([label, 'no answer', '', '', ''])
                continue
            bench.spin_for(0.5)
            a = bench.block('echo', 1000.0, 2.0, proc.pid)
            b = bench.block('echo', 2000.0, 1.5, proc.pid)
            lat = a['lat']
            rows.append(
                [
                    label,
                    f"{a['cpu'] / max(a['rate'], 1.0) * 1e6:.0f}",
                    f'{1e3 * np.percentile(lat, 50):.3f}' if lat.size else 'n/a',
                    f'{1e3 * np.percentile(lat, 99):.3f}' if lat.size else 'n/a',
                    f"{b['sent'] - b['received']} of {b['sent']}",
                ]
            )
        finally:
            stop(proc)
    return rows


#: the executors the node can spin (``NEWTON_EULER_EXECUTOR``), the default first
EXECUTORS = ('single', 'events')


def executor_rows(bench, logdir: Path, quick: bool) -> list:
    """
    Measure the node on each executor.

    The node on each executor, blocks alternating (1 kHz for latency and CPU, 2 kHz for
    losses): what the SingleThreadedExecutor (the default: it recovers from a flood at once)
    costs against the EventsExecutor (which drains one queued event per message received).
    """
    procs = {}
    try:
        for ex in EXECUTORS:
            key = f'node_{ex}'
            bench.add_target(key, f'/bench/js_{key}', f'/{key}/feedforward')
            cmd = [sys.executable, '-m', NODE_MODULE, '--ros-args', '-r', f'__node:={key}']
            cmd += ['-r', f'joint_states:=/bench/js_{key}']
            env = dict(os.environ, NEWTON_EULER_EXECUTOR=ex)
            procs[ex] = subprocess.Popen(
                cmd,
                stdout=open(logdir / f'{key}.log', 'w'),
                stderr=subprocess.STDOUT,
                cwd=str(ROOT),
                start_new_session=True,
                env=env,
            )
        for ex in EXECUTORS:
            if bench.wait_first(f'node_{ex}', 60.0) is None:
                return [[ex, 'no answer', '', '', '', '']]
        bench.spin_for(1.0)
        d1, d2, rounds = (1.0, 0.75, 1) if quick else (2.0, 1.5, 3)
        res = {ex: {'1k': [], '2k': []} for ex in EXECUTORS}
        for _ in range(rounds):
            for ex in EXECUTORS:
                pid = procs[ex].pid
                res[ex]['1k'].append(bench.block(f'node_{ex}', 1000.0, d1, pid))
                res[ex]['2k'].append(bench.block(f'node_{ex}', 2000.0, d2, pid))
                bench.spin_for(0.2)
        rows = []
        for ex in EXECUTORS:
            b1, b2 = res[ex]['1k'], res[ex]['2k']
            lat = np.concatenate([b['lat'] for b in b1])
            cpu = np.mean([b['cpu'] / max(b['rate'], 1.0) for b in b1]) * 1e6
            sent2, recv2 = sum(b['sent'] for b in b2), sum(b['received'] for b in b2)
            rows.append(
                [
                    ex + (' (default)' if ex == EXECUTORS[0] else ''),
                    f'{cpu:.0f}',
                    f'{1e3 * np.percentile(lat, 50):.3f}' if lat.size else 'n/a',
                    f'{1e3 * np.percentile(lat, 99):.3f}' if lat.size else 'n/a',
                    f'{1e3 * lat.max():.2f}' if lat.size else 'n/a',
                    f'{sent2 - recv2} of {sent2}',
                ]
            )
        return rows
    finally:
        for p in procs.values():
            stop(p)


def start(cmd, log) -> subprocess.Popen:
    return subprocess.Popen(
        cmd, stdout=log, stderr=subprocess.STDOUT, cwd=str(ROOT), start_new_session=True
    )


def stop(proc: subprocess.Popen):
    """SIGTERM to the process group :func:`start` made, SIGKILL after 5 s."""
    from newton_euler_ros.node.processes import stop_process_group

    stop_process_group(proc, signal.SIGTERM, 5.0, new_session=True)


#: the node with the momentum observer off (the same effort in its joint_states)
OFF_NODE = 'inverse_dynamics_off'
OFF_COMMAND = [
    sys.executable,
    '-m',
    NODE_MODULE,
    '--ros-args',
    '-r',
    f'__node:={OFF_NODE}',
    '-r',
    'joint_states:=/bench/js_off',
    '-p',
    'external_torque.enabled:=false',
]
#: 1 kHz block pairs (observer on and off, in alternating order) for the observer's CPU per
#: message, and their length [s]: 48 x 2 x 0.45 s (answers drained for 0.05 s) add about 43 s
OBSERVER_PAIRS = 48
OBSERVER_BLOCK = 0.4
#: pairs between two swaps of the observer's process (:func:`observer_pairs`)
OBSERVER_SWAP = 8
#: the node names of the two processes the observer pairs time
NODE_NAMES = {'node': 'inverse_dynamics', 'off': OFF_NODE}


def swap_every(count: int) -> int:
    """Return the pairs between two swaps for ``count`` pairs (at least one swap)."""
    return min(OBSERVER_SWAP, max(count // 2, 1))


def observer_pairs(bench: Bench, procs: dict, count: int) -> list:
    """
    Time ``count`` 1 kHz block pairs of the two nodes, one with the observer on: the pairs.

    Each pair is ``(process on, block on, block off)``. The roles swap every
    :data:`OBSERVER_SWAP` pairs (through ``external_torque.enabled``), so what differs
    between the two processes themselves (their memory layout, the core they run on) adds
    to one half of the pairs and subtracts from the other; the order within a pair alternates
    too (a drift of the machine's load within a pair cancels the same way).
    """
    swap = swap_every(count)
    pairs = []
    for i in range(count):
        if i % swap == 0:
            on = 'node' if (i // swap) % 2 == 0 else 'off'
            for key in ('node', 'off'):
                bench.set_observer(NODE_NAMES[key], key == on)
            bench.spin_for(0.3)  # the first samples after a switch start the observer
        off = 'off' if on == 'node' else 'node'
        blocks = {}
        for key in (on, off) if i % 2 == 0 else (off, on):
            blocks[key] = bench.block(key, 1000.0, OBSERVER_BLOCK, procs[key].pid, drain=0.05)
        pairs.append((on, blocks[on], blocks[off]))
    return pairs


def observer_rows(res: dict) -> dict:
    """
    Compare the node with the observer on and off (1 kHz block pairs, :func:`observer_pairs`).

    ``extra_us``: CPU per message, on minus off, per pair; ``extra``: the mean of the two
    processes' medians of them (the processes' own difference cancels); ``by_process``:
    those medians; ``cpu_us``: the medians of on and off; ``p99``: of the main rounds' 1 kHz
    blocks of the echo and the node (observer on) [s].
    """
    p99 = {}
    for key in ('echo', 'node'):
        lat = np.concatenate([b['lat'] for b in res[key]['1k']])
        p99[key] = float(np.percentile(lat, 99)) if lat.size else float('nan')
    rows = [
        (on, a, b) for on, a, b in res['pairs']
        if a['cpu_msg'] is not None and b['cpu_msg'] is not None
    ]
    if not rows:
        return {'extra_us': [], 'p99': p99, 'cpu_us': {}}
    a = 1e6 * np.array([x['cpu_msg'] for _, x, _ in rows])
    b = 1e6 * np.array([y['cpu_msg'] for _, _, y in rows])
    who = np.array([on for on, _, _ in rows])
    by_process = {
        k: float(np.median((a - b)[who == k])) for k in ('node', 'off') if (who == k).any()
    }
    threads = [(x['thread_msg'], y['thread_msg']) for _, x, y in rows]
    threads = [(x, y) for x, y in threads if x is not None and y is not None]
    thread_extra = (1e6 * np.subtract(*np.array(threads).T)).tolist() if threads else []
    return {
        'extra_us': (a - b).tolist(),
        'extra': float(np.mean(list(by_process.values()))),
        'by_process': by_process,
        'p99': p99,
        'cpu_us': {'node': float(np.median(a)), 'off': float(np.median(b))},
        'thread_us': thread_extra,
    }


def measure(quick: bool = False) -> dict:
    """Run the whole measurement; returns the raw results (or ``{"error": ...}``)."""
    if not node_available():
        return {
            'error': 'node not available '
            '(newton_euler_ros/node/ros/inverse_dynamics_node.py does not exist)'
        }
    logdir = Path(tempfile.mkdtemp(prefix='ne_lat_'))
    procs = {}
    bench = None
    try:
        bench = Bench()
        t_start = {}
        for key, cmd in (
            (
                'echo',
                [
                    sys.executable,
                    str(HERE / 'echo_node.py'),
                    '--ros-args',
                    '-r',
                    'joint_states:=/bench/js_echo',
                ],
            ),
            (
                'node',
                [
                    sys.executable,
                    '-m',
                    NODE_MODULE,
                    '--ros-args',
                    '-r',
                    'joint_states:=/bench/js_node',
                ],
            ),
            ('off', OFF_COMMAND),
        ):
            t_start[key] = (time.monotonic(), time.time())
            procs[key] = start(cmd, open(logdir / f'{key}.log', 'w'))
        bench.add_target('off', '/bench/js_off', f'/{OFF_NODE}/feedforward')
        first = {}
        for key in ('echo', 'node', 'off'):
            w = bench.wait_first(key, 60.0)
            if w is None:
                log = (logdir / f'{key}.log').read_text()[-1500:]
                return {
                    'error': f'{key} never answered within 60 s (exit {procs[key].poll()}): {log}'
                }
            first[key] = (
                time.monotonic() - t_start[key][0],
                ready_time(logdir / f'{key}.log', t_start[key][1]),
            )
        bench.spin_for(1.0)  # let both settle (first-message effects, discovery traffic)
        res = {k: {'1k': [], '2k': []} for k in ('echo', 'node', 'off')}
        d1, d2, n2 = (1.0, 0.75, 2) if quick else (2.0, 1.5, 8)
        for _ in range(2 if quick else 4):  # p99 pooled over alternating blocks
            for key in ('echo', 'node'):
                res[key]['1k'].append(bench.block(key, 1000.0, d1, procs[key].pid))
                bench.spin_for(0.2)
        for _ in range(n2):
            for key in ('echo', 'node'):
                res[key]['2k'].append(bench.block(key, 2000.0, d2, procs[key].pid))
                bench.spin_for(0.2)
        res['pairs'] = observer_pairs(bench, procs, 6 if quick else OBSERVER_PAIRS)
        out = {'first': first, 'observer': observer_rows(res)}
        try:
            out['profile'] = callback_profile()
        except Exception:  # noqa: BLE001
            out['profile'] = []
        for key in ('echo', 'node', 'off'):
            stop(procs.pop(key))
        out['variants'] = [] if quick else executor_variants(bench, logdir)
        out['executors'] = executor_rows(bench, logdir, quick)
        for key in ('echo', 'node'):
            b1, b2 = res[key]['1k'], res[key]['2k']
            lat = np.concatenate([b['lat'] for b in b1])
            out[key] = {
                'p50': float(np.percentile(lat, 50)) if lat.size else float('nan'),
                'p99': float(np.percentile(lat, 99)) if lat.size else float('nan'),
                'max': float(lat.max()) if lat.size else float('nan'),
                'sent1k': sum(b['sent'] for b in b1),
                'recv1k': sum(b['received'] for b in b1),
                'rate1k': float(np.mean([b['rate'] for b in b1])),
                'cpu1k': float(np.mean([b['cpu'] for b in b1])),
                'sent2k': sum(b['sent'] for b in b2),
                'recv2k': sum(b['received'] for b in b2),
                'rate2k': float(np.mean([b['rate'] for b in b2])),
                'cpu2k': float(np.mean([b['cpu'] for b in b2])),
                'lost2k_blocks': [b['sent'] - b['received'] for b in b2],
            }
        return out
    except Exception as exc:  # noqa: BLE001
        import traceback

        return {'error': f'{type(exc).__name__}: {exc}\n{traceback.format_exc()[-1500:]}'}
    finally:
        for p in procs.values():
            stop(p)
        if bench is not None:
            bench.close()
        shutil.rmtree(logdir, ignore_errors=True)


def section(rep, quick: bool = False):
    """Add the node-latency section and target-3 rows to a ``run.Report``."""
    r = measure(quick)
    rep.add(
        '## Node latency (publish `joint_states` -> `~/feedforward` received), Panda, all '
        'outputs on',
        '',
    )
    if 'error' in r:
        rep.add(f"Not measured: {r['error']}", '')
        rep.add(
            *_table(['case', 'p50 [ms]', 'p99 [ms]'], [['node not available', 'n/a', 'n/a']]), ''
        )
        rep.target(
            'node p99 / echo p99 at 1 kHz',
            'n/a (node not available)' if 'not available' in r['error'] else 'n/a (error)',
            '<= 1.2x',
            None,
        )
        rep.target("node lost messages at 2 kHz <= echo's", 'n/a', '<= echo', None)
        observer_targets(rep, None)
        return
    e, n = r['echo'], r['node']
    rows = []
    for label, x, key in (
        ('bare rclpy echo node', e, 'echo'),
        ('inverse_dynamics node', n, 'node'),
    ):
        rows.append(
            [
                label,
                f"{1e3 * x['p50']:.3f}",
                f"{1e3 * x['p99']:.3f}",
                f"{1e3 * x['max']:.2f}",
                f"{x['recv1k']}/{x['sent1k']} ({x['rate1k']:.0f} Hz)",
                f"{100 * x['cpu1k']:.0f} %",
                f"{x['sent2k'] - x['recv2k']} of {x['sent2k']} ({x['rate2k']:.0f} Hz)",
                f"{100 * x['cpu2k']:.0f} %",
                _fmt_first(r['first'][key]),
            ]
        )
    rep.add(
        *_table(
            [
                'process',
                'p50 [ms]',
                'p99 [ms]',
                'max [ms]',
                'answered at 1 kHz',
                'CPU at 1 kHz',
                'lost at 2 kHz',
                'CPU at 2 kHz',
                'start -> ready / first output [s]',
            ],
            rows,
        )
    )
    q = n['p99'] / e['p99']
    lost_n, lost_e = n['sent2k'] - n['recv2k'], e['sent2k'] - e['recv2k']
    rep.add(
        '',
        'CPU: share of one core used by the node process (utime + stime from `/proc/<pid>/stat`) '
        'while it is fed; the benchmark process, which publishes and receives, runs on the other '
        'core. Both nodes use a `sensor_data` (best-effort) `joint_states` subscription; the echo '
        "node spins rclpy's default `SingleThreadedExecutor`; the inverse-dynamics node waits "
        'for `joint_states` on a thread and wait set of their own (doc/node.md, "Threads"). '
        'The inverse-dynamics node computes every output per message (feedforward, effort '
        'command, gravity compensation, mass matrix and, since the harness sends measured '
        'effort, external torque, wrench and collision) and publishes those with a subscriber: '
        'here `~/feedforward` (doc/node.md, lazy publishing). Start -> ready: launch to the '
        "process's `ready` log line (model loaded, JIT cache loaded, entities created); "
        'first output additionally waits for DDS discovery (the harness publishes at 20 Hz '
        'until the first answer).',
        '',
    )
    if r.get('profile'):
        per_msg = {
            k: x['cpu1k'] / max(x['rate1k'], 1.0) * 1e6 for k, x in (('echo', e), ('node', n))
        }
        rep.add(
            'Profile: CPU per message at 1 kHz (from the CPU column): echo '
            f"{per_msg['echo']:.0f} us, node "
            f"{per_msg['node']:.0f} us. The node's callback, timed in the benchmark process (no "
            'DDS peers, so the '
            'publish times are lower bounds):',
            '',
        )
        rep.add(
            *_table(['part', 'us per message'], [[a, f'{b:.1f}'] for a, b in r['profile']]), ''
        )
        rep.add(
            "The rest of the node's CPU per message is rclpy and Fast DDS: the wake-up, take "
            'and deserialize, and the DDS threads (shared-memory receive, context switches). '
            'The echo node pays this too, and more: a `SingleThreadedExecutor` rebuilds the '
            'wait set in Python over every entity on each wake-up (see the variants below), '
            'the node waits for `joint_states` on a wait set of its own.',
            '',
        )
    if r.get('variants'):
        rep.add(
            'What rclpy costs per message (echo-node variants, same harness, 1 kHz for 2 s, 2 '
            'kHz for 1.5 s):',
            '',
        )
        rep.add(
            *_table(
                ['echo variant', 'CPU per message [us]', 'p50 [ms]', 'p99 [ms]', 'lost at 2 kHz'],
                r['variants'],
            ),
            '',
        )
    if r.get('executors'):
        rep.add(
            "The node's own executor (`NEWTON_EULER_EXECUTOR`: services, the other "
            'subscriptions, the diagnostics timer; `joint_states` always has its own thread '
            'and wait set), blocks alternating, 1 kHz for CPU and latency, 2 kHz '
            'for losses. The default is the `SingleThreadedExecutor`: after a flood the '
            '`EventsExecutor` works through one queued event per message received (an empty '
            'take for each one the depth-5 queue dropped), at 100 % CPU and with timers '
            'starved, for seconds to minutes; the `SingleThreadedExecutor` is idle at once. '
            'This is what the choice costs:',
            '',
        )
        rep.add(
            *_table(
                [
                    'executor',
                    'CPU per message [us]',
                    'p50 [ms]',
                    'p99 [ms]',
                    'max [ms]',
                    'lost at 2 kHz',
                ],
                r['executors'],
            ),
            '',
        )
    rep.target(
        'node p99 / echo p99 at 1 kHz',
        f"{q:.2f}x ({1e3 * n['p99']:.3f} / {1e3 * e['p99']:.3f} ms)",
        '<= 1.2x',
        q <= 1.2,
    )
    observer_targets(rep, r.get('observer'))
    pval = more_lost_p(n['lost2k_blocks'], e['lost2k_blocks'])
    rep.add(
        f"Lost at 2 kHz in {len(n['lost2k_blocks'])} alternating blocks (echo, node, echo, node, "
        '...): node '
        f"{n['lost2k_blocks']}, echo {e['lost2k_blocks']}. Both lose messages in bursts, when "
        'the machine '
        'stalls a process for longer than the depth-5 best-effort queue covers (2.5 ms at 2 '
        'kHz); a bare '
        'count over a few seconds ranks the two by chance. One-sided paired sign-flip '
        'permutation test '
        f'(block pairs) that the node loses more: p = {pval:.2f} (< 0.05 would mean it does).',
        '',
    )
    rep.target(
        "node lost messages at 2 kHz <= echo's",
        f"{lost_n} vs {lost_e} of {n['sent2k']} each; " f'more than echo: p = {pval:.2f}',
        '<= echo (not more at p < 0.05)',
        lost_n <= lost_e or pval >= 0.05,
    )


#: the observer's targets (the issue): extra CPU per message, p99 against the echo's
OBSERVER_EXTRA_ROW = 'node with the observer on: extra us per message'
OBSERVER_EXTRA_LIMIT = 20.0
OBSERVER_P99_ROW = 'node p99 with the observer on / echo p99'
OBSERVER_P99_LIMIT = 1.2


def observer_targets(rep, obs: dict | None) -> None:
    """Add the observer's paragraph and its two target rows (n/a without a measurement)."""
    if not obs or not obs['extra_us']:
        rep.target(OBSERVER_EXTRA_ROW, 'not measured', f'<= {OBSERVER_EXTRA_LIMIT:g} us', None)
        rep.target(OBSERVER_P99_ROW, 'not measured', f'<= {OBSERVER_P99_LIMIT:g}x', None)
        return
    quart = np.percentile(obs['extra_us'], [25, 50, 75])
    extra, halves = obs['extra'], obs['by_process']
    p99, cpu, count = obs['p99'], obs['cpu_us'], len(obs['extra_us'])
    rep.add(
        'The momentum observer (doc/effort.md): the harness publishes effort, so the node above '
        'runs it. CPU per message (all threads, `schedstat`) in '
        f'{count} alternating {OBSERVER_BLOCK:g} s block pairs at 1 kHz of two node processes, '
        'one with the observer on and one with `external_torque.enabled` false; the two swap '
        f'roles every {swap_every(count)} pairs (through the parameter), so a difference between '
        'the processes themselves cancels: '
        f"{cpu['node']:.0f} us on, {cpu['off']:.0f} us off (medians); on minus off per pair: "
        f'quartiles {quart[0]:.0f} / {quart[1]:.0f} / {quart[2]:.0f} us'
        f'{_thread_part(obs.get("thread_us"))}; median with the first process on '
        f"{halves.get('node', math.nan):.1f} us, with the second "
        f"{halves.get('off', math.nan):.1f} us, their mean is the row below. Nothing "
        'subscribes to `~/external_torque`, `~/external_wrench` and `~/collision` here, so they '
        'are computed but not published (doc/node.md, lazy publishing); the spread is the load '
        'of this shared machine. The same step in one process, its code and data in the cache, '
        'costs about half of this (the effort rows below): in the node every Python and compiled '
        'call of the step starts cold. '
        f"p99 at 1 kHz with the observer on: {1e3 * p99['node']:.3f} ms, echo "
        f"{1e3 * p99['echo']:.3f} ms.",
        '',
    )
    rep.target(
        OBSERVER_EXTRA_ROW,
        f"{extra:.1f} us (mean of the two processes' medians of {count} pairs, quartiles "
        f'{quart[0]:.0f} / {quart[2]:.0f})',
        f'<= {OBSERVER_EXTRA_LIMIT:g} us',
        extra <= OBSERVER_EXTRA_LIMIT,
    )
    q = p99['node'] / p99['echo']
    rep.target(
        OBSERVER_P99_ROW,
        f"{q:.2f}x ({1e3 * p99['node']:.3f} / {1e3 * p99['echo']:.3f} ms)",
        f'<= {OBSERVER_P99_LIMIT:g}x',
        q <= OBSERVER_P99_LIMIT,
    )


def _thread_part(extra: list | None) -> str:
    """Describe the observer's extra CPU in the joint_states thread alone, for the paragraph."""
    if not extra:
        return ''
    q = np.percentile(extra, [25, 50, 75])
    return f' (the `ne_joint_states` thread alone: {q[0]:.0f} / {q[1]:.0f} / {q[2]:.0f} us)'


def _fmt_first(x) -> str:
    first, ready = x
    return f"{'?' if ready is None else f'{ready:.2f}'} / {first:.2f}"


def _table(header, rows):
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '|'.join('---' for _ in header) + '|']
    return lines + ['| ' + ' | '.join(str(c) for c in r) + ' |' for r in rows]


if __name__ == '__main__':

    class _Rep:

        def add(self, *lines):
            print('\n'.join(lines))

        def target(self, *a):
            print('target:', *a)

    section(_Rep(), quick='--quick' in sys.argv)
