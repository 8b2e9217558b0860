"""
Nothing the node does beside the control path stalls it, over real DDS.

While joint states stream: a maximal trajectory on ``~/trajectory_in``, ``~/estimate_payload``
and floods of concurrent service calls leave no ``~/feedforward`` gap above 3 state periods
plus 10 ms (plus the harness's own worst gap without them); a stall of the node's main lock
still ends in the zero ``~/effort_command`` on time; SIGINT during a 10^5-point annotation
ends the node within 1 s; rapid lifecycle transitions under a 1 kHz stream never crash the
node, and each deactivation publishes exactly one zero command.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

from helpers import CONFIG_DIR
from helpers import load
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import rss
from helpers.ros import unique_name
from newton_euler_ros import dynamics
from newton_euler_ros.node.ros.entities import publish_large
import numpy as np
import pytest

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip('rclpy')
from lifecycle_msgs.msg import Transition  # noqa: E402, I100
from lifecycle_msgs.srv import ChangeState  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402
from trajectory_msgs.msg import JointTrajectoryPoint  # noqa: E402

PANDA = load('panda')
PLANAR = str(CONFIG_DIR / 'planar_rr.yaml')
RR = ['joint1', 'joint2']


class Stream:
    """
    JointStates published from a thread at ``rate`` [Hz]; ``~/feedforward`` arrival times.

    ``sample``: a function of the sample index giving (q, qd, effort) (None: q fixed, no effort).
    """

    def __init__(self, probe: Probe, name: str, names, rate: float, sample=None):
        self.probe, self.names, self.period = probe, list(names), 1.0 / rate
        self.sample = sample or (lambda k: ([0.3] * len(self.names), [0.0] * len(self.names), []))
        self.pub = probe.publisher(f'/{name}/joint_states', JointState)
        self.arrivals: list[float] = []
        probe.node.create_subscription(
            JointState, f'/{name}/feedforward', lambda m: self.arrivals.append(time.monotonic()),
            1000,
        )
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        k, start = 0, time.monotonic()
        while not self._stop.is_set():
            q, qd, effort = self.sample(k)
            msg = joint_state(self.names, q, qd, 100.0 + k * self.period)
            msg.effort = [float(x) for x in effort]
            self.pub.publish(msg)
            k += 1
            delay = start + k * self.period - time.monotonic()
            if delay > 0:
                time.sleep(delay)

    def start(self):
        self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        self._thread.join(2.0)

    def longest_gap(self, t0: float, t1: float) -> float:
        """Return the longest gap between ``~/feedforward`` arrivals in ``[t0, t1]`` [s]."""
        return self.gap_at(t0, t1)[0]

    def gap_at(self, t0: float, t1: float) -> tuple[float, float]:
        """Return the longest gap in ``[t0, t1]`` and when it began, after ``t0`` [s]."""
        times = np.array([t0] + [t for t in self.arrivals if t0 <= t <= t1] + [t1])
        k = int(np.diff(times).argmax())
        return float(times[k + 1] - times[k]), float(times[k] - t0)

    def bound(self, quiet_gap: float) -> float:
        """3 periods + 10 ms, plus what the harness itself loses beyond one period."""
        return 3 * self.period + 0.010 + max(0.0, quiet_gap - self.period)


def _quiet_gap(probe: Probe, stream: Stream, seconds: float = 2.0) -> float:
    """
    Return the longest gap the harness sees with one more busy CPU on the machine.

    What the work under test adds beside its effect on the node's threads (one busy thread,
    on the shared 2-core machine, load 10-12, delays every other thread by tens of ms): a
    separate process spins meanwhile, so the bound keeps only what the node itself must not
    do (hold its lock or the interpreter).
    """
    busy = subprocess.Popen(
        [sys.executable, '-c', f'import time\nend = time.time() + {seconds}\n'
         'while time.time() < end:\n    pass']
    )
    try:
        t0 = time.monotonic()
        probe.spin_for(seconds)
        return stream.longest_gap(t0, time.monotonic())
    finally:
        busy.kill()
        busy.wait()


#: a subscriber in a process of its own: prints when the first message came and its size
_WATCHER = """
import sys, time
import rclpy
from trajectory_msgs.msg import JointTrajectory
rclpy.init()
node = rclpy.create_node(sys.argv[2])
got = []
node.create_subscription(
    JointTrajectory, sys.argv[1], lambda raw: got.append((time.monotonic(), len(raw))), 1,
    raw=True,
)
print('watching', flush=True)
end = time.monotonic() + 120
while not got and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
print(*(got[0] if got else ()), flush=True)
"""


def _first_arrival(topic: str) -> subprocess.Popen:
    """Watch ``topic`` from another process: reading 14 MB here would stall the probe."""
    watcher = subprocess.Popen(
        [sys.executable, '-c', _WATCHER, topic, unique_name('watcher')],
        stdout=subprocess.PIPE, text=True,
    )
    assert watcher.stdout.readline().strip() == 'watching'
    return watcher


def _panda_node(name, *params):
    args = []
    for p in params:
        args += ['-p', p]
    return NodeProcess.module(
        'inverse_dynamics_node', name, '--params-file', str(CONFIG_DIR / 'panda.yaml'),
        *args, '-r', f'joint_states:=/{name}/joint_states',
    )


def _trajectory(n: int) -> tuple[bytes, np.ndarray]:
    """Return a serialized Panda trajectory of ``n`` points and its positions."""
    rng = np.random.default_rng(5)
    q = rng.uniform(-1.0, 1.0, (n, 7))
    msg = JointTrajectory()
    msg.joint_names = list(PANDA.joint_names)
    points = []
    for i, row in enumerate(q.tolist()):
        p = JointTrajectoryPoint()
        p.positions = row
        p.time_from_start.sec, p.time_from_start.nanosec = i // 1000, (i % 1000) * 1_000_000
        points.append(p)
    msg.points = points
    return serialize_message(msg), q


@pytest.fixture
def started():
    """Register a started process (node or watcher): stopped at teardown, whatever happened."""
    processes = []

    def register(process):
        processes.append(process)
        return process

    yield register
    for process in reversed(processes):
        if isinstance(process, NodeProcess):
            process.close()
        else:
            process.kill()
            process.wait()


# ------------------------------------------------------------------ trajectories
@pytest.mark.timing
def test_a_maximal_trajectory_leaves_no_feedforward_gap(started):
    """
    The harness's own gap: the same message sent while ``trajectory.max_points`` refuses it.

    So the control run moves the same bytes through DDS into the node (3 processes on a
    loaded 2-core machine) and the bound keeps what the annotation adds.
    """
    name = unique_name('stall_traj')
    proc = started(_panda_node(name))
    watcher = started(_first_arrival(f'/{name}/trajectory_out'))
    probe = Probe(unique_name('stall_probe'))
    raw, q = _trajectory(100_000)  # the default trajectory.max_points
    stream = Stream(probe, name, PANDA.joint_names, 250.0)
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        assert probe.wait_connected(f'/{name}/joint_states', JointState)
        assert probe.wait_connected(f'/{name}/trajectory_in', JointTrajectory)
        stream.start()
        assert probe.wait_for(lambda: len(stream.arrivals) > 50, 10), proc.output()
        pub = probe.publisher(f'/{name}/trajectory_in', JointTrajectory)
        assert probe.set_parameters(name, {'trajectory.max_points': len(q) - 1}).successful
        for _ in range(2):  # the first large message costs DDS its buffers: not counted
            t0 = time.monotonic()
            publish_large(pub, raw)
            probe.spin_for(1.5)  # received and refused after about 0.3 s
            quiet = stream.longest_gap(t0, time.monotonic())
        assert 'trajectory.too_many_points' in proc.output()
        assert probe.set_parameters(name, {'trajectory.max_points': len(q)}).successful
        t0 = time.monotonic()
        publish_large(pub, raw)
        assert probe.wait_for(lambda: watcher.poll() is not None, 60), proc.output()
        t1, size = (float(x) for x in watcher.stdout.read().split())
        probe.spin_for(0.2)
        gap, at = stream.gap_at(t0, t1 + 0.2)
        print(f'trajectory of 10^5 points: answered in {t1 - t0:.2f} s, longest feedforward '
              f'gap {1e3 * gap:.1f} ms at {at:.2f} s (quiet {1e3 * quiet:.1f} ms, bound '
              f'{1e3 * stream.bound(quiet):.1f} ms)')
        assert gap <= stream.bound(quiet)
        assert size - len(raw) >= 6 * 8 * len(q)  # every point got its 7 efforts (and padding)
    finally:
        stream.stop()
        probe.close()
    assert 'Traceback' not in proc.output()


def test_too_many_points_rejected_with_the_reason(started):
    name = unique_name('stall_max')
    proc = started(_panda_node(name, 'trajectory.max_points:=1000'))
    probe = Probe(unique_name('stall_probe'))
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        assert probe.wait_connected(f'/{name}/trajectory_in', JointTrajectory)
        probe.publisher(f'/{name}/trajectory_in', JointTrajectory).publish(_trajectory(1001)[0])
        assert proc.wait_for_output('trajectory.too_many_points', 10), proc.output()
        assert 'more than trajectory.max_points = 1000' in proc.output()
        res = probe.set_parameters(name, {'trajectory.max_points': 0})
        assert not res.successful and 'trajectory.max_points' in res.reason
    finally:
        probe.close()
        proc.close()


@pytest.mark.timing
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_a_large_annotation_ends_the_node_within_1_s(sig, started):
    name = unique_name('stall_sig')
    # 3·10^5 points: on a quiet 2-core machine 10^5 are annotated within the 0.6 s below
    proc = started(_panda_node(name, 'trajectory.max_points:=1000000'))
    probe = Probe(unique_name('stall_probe'))
    out = []
    probe.node.create_subscription(
        JointTrajectory, f'/{name}/trajectory_out', lambda raw: out.append(raw), 1, raw=True
    )
    raw, _ = _trajectory(300_000)
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        assert probe.wait_connected(f'/{name}/trajectory_in', JointTrajectory)
        publish_large(probe.publisher(f'/{name}/trajectory_in', JointTrajectory), raw)
        probe.spin_for(0.6)  # delivered and being read (the whole annotation takes seconds)
        rc, elapsed = proc.stop(sig)
        probe.spin_for(0.2)
    finally:
        probe.close()
        output = proc.output()
        proc.close()
    if out:  # a machine fast enough to annotate 3·10^5 points in 0.6 s: nothing to interrupt
        pytest.skip('the annotation had ended before the signal: nothing was tested')
    print(f'{signal.Signals(sig).name} during the annotation: exit {rc} in {elapsed:.2f} s')
    assert rc == 0 and elapsed < 1.0, output
    assert 'Traceback' not in output, output


# ------------------------------------------------------------------ the payload service
def _payload_sample(truth):
    poses = np.random.default_rng(9).uniform(-1.0, 1.0, (6, 7))
    zero = np.zeros(7)
    noise = np.random.default_rng(10).normal(0.0, 0.05, (6, 7))
    effort = dynamics.inverse_dynamics(truth, poses, np.zeros((6, 7)), np.zeros((6, 7))) + noise

    def sample(k):
        i = (k // 200) % 6  # 200 samples per pose
        return poses[i], zero, effort[i]

    return sample


@pytest.mark.timing
def test_estimate_payload_and_service_floods_leave_no_feedforward_gap(started):
    name = unique_name('stall_pay')
    proc = started(_panda_node(name, 'payload_estimation.window:=5.0'))
    probe = Probe(unique_name('stall_probe'))
    stream = Stream(probe, name, PANDA.joint_names, 250.0, _payload_sample(
        PANDA.with_payload(1.3, np.array([0.03, -0.02, 0.05]))
    ))
    try:
        assert proc.wait_for_output('ready', 30), proc.output()
        assert probe.wait_connected(f'/{name}/joint_states', JointState)
        stream.start()
        assert probe.wait_for(lambda: len(stream.arrivals) > 50, 10), proc.output()
        probe.spin_for(5.0)  # 1250 samples, every pose
        quiet = _quiet_gap(probe, stream)
        t0 = time.monotonic()
        try:
            answer = probe.call(
                Trigger, f'/{name}/estimate_payload', Trigger.Request(), timeout=60
            )
        except TimeoutError:
            pytest.fail(f'no answer from ~/estimate_payload: {proc.output()[-3000:]}')
        t1 = time.monotonic()
        assert answer.success, answer.message
        probe.spin_for(0.2)
        gap = stream.longest_gap(t0, t1 + 0.2)
        print(f'estimate_payload: answered in {t1 - t0:.3f} s, longest feedforward gap '
              f'{1e3 * gap:.1f} ms (quiet {1e3 * quiet:.1f} ms)')
        assert gap <= stream.bound(quiet)
        # a flood: 100 concurrent calls, 50 to each service (each client keeps 100 answers)
        from newton_euler_ros.node.ros.entities import SERVICE_QOS

        clients = [
            probe.node.create_client(Trigger, f'/{name}/{srv}', qos_profile=SERVICE_QOS)
            for srv in ('estimate_payload', 'reset_external_torque')
        ]
        assert all(c.wait_for_service(timeout_sec=10) for c in clients)
        probe.spin_for(1.0)  # the servers' response writers match the clients' readers too
        t0 = time.monotonic()
        futures = [clients[i % 2].call_async(Trigger.Request()) for i in range(100)]
        assert probe.wait_for(lambda: all(f.done() for f in futures), 60), (
            f'{sum(f.done() for f in futures)} of 100 answered'
        )
        t1 = time.monotonic()
        probe.spin_for(0.2)
        gap = stream.longest_gap(t0, t1 + 0.2)
        print(f'100 concurrent service calls: answered in {t1 - t0:.2f} s, longest feedforward '
              f'gap {1e3 * gap:.1f} ms')
        assert gap <= stream.bound(quiet)
    finally:
        stream.stop()
        probe.close()
        output = proc.output()
        proc.close()
    assert 'Traceback' not in output


# ------------------------------------------------------------------ the zero command
@pytest.mark.timing
def test_a_stalled_main_lock_still_ends_in_the_zero_command_on_time():
    """
    The node in this process: the test holds its main lock (any long work would).

    Joint states keep coming, but the control path waits for the lock: no output, so the state
    goes stale after ``state_timeout`` and the zero command must follow on its own path.
    """
    from newton_euler_ros.node.ros.inverse_dynamics_node import InverseDynamicsNode
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    name = unique_name('stall_zero')
    node = InverseDynamicsNode(
        name, context=context,
        cli_args=['--ros-args', '--params-file', PLANAR, '-p', 'state_timeout:=0.1',
                  '-r', f'joint_states:=/{name}/joint_states'],
    )
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinning = threading.Thread(target=executor.spin, daemon=True)
    spinning.start()
    probe = Probe(unique_name('stall_probe'))
    commands = []
    probe.node.create_subscription(
        Float64MultiArray, f'/{name}/effort_command',
        lambda m: commands.append((time.monotonic(), list(m.data))), 1000,
    )
    stream = Stream(probe, name, RR, 250.0)
    try:
        assert probe.wait_connected(f'/{name}/joint_states', JointState)
        stream.start()
        assert probe.wait_for(lambda: len(commands) > 20, 10)
        held = threading.Event()

        def stall():
            with node.core.lock:
                held.set()
                time.sleep(0.5)

        staller = threading.Thread(target=stall)
        staller.start()
        held.wait(2.0)
        t0 = time.monotonic()
        probe.spin_for(0.45)
        staller.join()
        zeros = [t for t, data in commands if t >= t0 and data == [0.0, 0.0]]
        assert zeros, 'no zero command while the main lock was held'
        late = zeros[0] - t0
        print(f'zero command {1e3 * late:.1f} ms after the lock was taken (state_timeout 100 ms)')
        # state_timeout + one check period + one stream period + 30 ms for this busy process
        assert late <= 0.1 + 0.02 + stream.period + 0.030
        assert late >= 0.1 - stream.period - 0.01  # not before the state went stale
    finally:
        stream.stop()
        probe.close()
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown(context=context)


# ------------------------------------------------------------------ lifecycle
def _threads(pid: int) -> int:
    with open(f'/proc/{pid}/status') as f:
        for line in f:
            if line.startswith('Threads:'):
                return int(line.split()[1])
    return 0


def _rapid_transitions(started, cycles: int):
    """``cycles`` x configure/activate/deactivate/cleanup under a 1 kHz stream."""
    name = unique_name('stall_lc')
    proc = started(NodeProcess.module(
        'lifecycle_node', name, '--params-file', PLANAR,
        '-r', f'joint_states:=/{name}/joint_states',
    ))
    probe = Probe(unique_name('stall_probe'))
    commands = []
    probe.node.create_subscription(
        Float64MultiArray, f'/{name}/effort_command',
        lambda m: commands.append(list(m.data)), 1000,
    )
    stream = Stream(probe, name, RR, 1000.0)
    client = probe.node.create_client(ChangeState, f'/{name}/change_state')
    deactivations, figures = 0, []

    def change(tid):
        future = client.call_async(ChangeState.Request(transition=Transition(id=tid)))
        assert probe.wait_for(future.done, 20), (tid, proc.output()[-2000:])
        assert future.result().success, (tid, proc.output()[-2000:])

    def zeros():
        return sum(1 for c in commands if c == [0.0, 0.0])

    try:
        assert proc.wait_for_output('unconfigured', 30), proc.output()
        assert client.wait_for_service(timeout_sec=10)
        stream.start()
        for cycle in range(cycles):
            change(Transition.TRANSITION_CONFIGURE)
            change(Transition.TRANSITION_ACTIVATE)
            seen = len(commands)
            assert probe.wait_for(lambda: len(commands) > seen, 10), proc.output()[-2000:]
            change(Transition.TRANSITION_DEACTIVATE)
            deactivations += 1
            assert probe.wait_for(lambda: zeros() >= deactivations, 5), proc.output()[-2000:]
            change(Transition.TRANSITION_CLEANUP)
            if cycle == cycles // 5:
                # the baseline after the one-time load of the compiled kernels (about 75 MB,
                # on the node's thread after its first configure), not during it
                proc.wait_for_backend()
            if cycle in (cycles // 5, cycles - 1):
                figures.append((rss(proc.proc.pid), _threads(proc.proc.pid)))
            assert proc.alive(), proc.output()[-2000:]
        probe.spin_for(0.3)
    finally:
        stream.stop()
        probe.close()
        output = proc.output()
        rc, _ = proc.stop()
        proc.close()
    (rss0, threads0), (rss1, threads1) = figures
    print(f'{4 * cycles} transitions under 1 kHz: {deactivations} deactivations, {zeros()} zero '
          f'commands, RSS {rss0 / 2**20:.1f} -> {rss1 / 2**20:.1f} MB, threads {threads0} -> '
          f'{threads1}')
    assert zeros() == deactivations
    assert 'Traceback' not in output and 'Error' not in output, output[-3000:]
    assert rc == 0
    assert threads1 <= threads0
    assert rss1 - rss0 <= 20 * 2**20


def test_rapid_lifecycle_transitions_under_a_1khz_stream(started):
    _rapid_transitions(started, 40)


@pytest.mark.soak
def test_rapid_lifecycle_transitions_under_a_1khz_stream_soak(started):
    _rapid_transitions(started, 250)
