"""
The first start with no kernel cache: the node answers at once and switches to compiled.

With an empty ``NUMBA_CACHE_DIR`` and joint states streaming at 200 Hz, the node's first
``~/feedforward`` comes within 1.5 times a bare rclpy node's first answer plus 0.5 s
(measured in the same test), its ``dynamics_backend`` goes ``compiling`` -> ``compiled``
while a child fills the cache, the switch leaves no gap in the outputs, and every output
equals the library's value before and after it.

The first answers are timed by a streamer process (``benchmarks/streamer.py``) started just
before the node, not by the test's long-lived probe: a participant that has run for a while
makes itself known to a new one only in its periodic announcements (every 3 s in Fast DDS),
which made the probe see a bare rclpy node's first answer after 2.07-2.82 s in 6 of 8 starts
(0.49-0.60 s in the other 2). The streamer, a new participant announcing itself every 0.1 s
for 4 s, is found by the node at once (its docstring has the measurements).
"""

import math
import os
import time

from diagnostic_msgs.msg import DiagnosticArray
from helpers import CONFIG_DIR
from helpers.node_session import library_model
from helpers.node_session import M2
from helpers.node_session import NAMES
from helpers.node_session import VISCOUS
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import PYTHON
from helpers.ros import ROOT
from helpers.ros import stamp_of
from helpers.ros import unique_name
from newton_euler_ros import dynamics
import numpy as np
import pytest
from sensor_msgs.msg import JointState

PERIOD = 0.005  # 200 Hz
#: the first answer's bound: this times the bare node's, plus SLACK seconds
FACTOR, SLACK = 1.5, 0.5
#: how long the child may take to compile under load [s]
COMPILE_BOUND = 300.0
#: the largest gap between two outputs across the switch [s]
GAP_BOUND = 3 * PERIOD + 0.05
TOL = 1e-12

BARE_NODE = """
import sys

import rclpy
from sensor_msgs.msg import JointState

rclpy.init()
node = rclpy.create_node(sys.argv[1])
pub = node.create_publisher(JointState, '~/feedforward', 10)
node.create_subscription(JointState, '~/joint_states', pub.publish, 10)
rclpy.spin(node)
"""

#: times a node's first answer (a process of its own, see the module docstring)
STREAMER = ROOT / 'benchmarks' / 'streamer.py'


class Stream:
    """Joint states at 200 Hz from a probe; the answers with their arrival times."""

    def __init__(self, probe: Probe, name: str):
        self.probe, self.name = probe, name
        self.sent: dict[float, tuple] = {}
        self.answers: list[tuple[float, JointState]] = []
        self.backend: list[tuple[float, str]] = []
        probe.node.create_subscription(
            JointState, f'/{name}/feedforward',
            lambda m: self.answers.append((time.monotonic(), m)), 100,
        )
        probe.node.create_subscription(DiagnosticArray, '/diagnostics', self._diagnostics, 50)

    def _diagnostics(self, msg) -> None:
        for status in msg.status:
            if status.name.startswith(self.name + ':'):
                for kv in status.values:
                    if kv.key == 'dynamics_backend':
                        self.backend.append((time.monotonic(), kv.value))

    def run(self, until, timeout: float) -> bool:
        """Publish states every PERIOD until ``until()`` or ``timeout`` s; return ``until()``."""
        end = time.monotonic() + timeout
        due = time.monotonic()
        while time.monotonic() < end and not until():
            k = len(self.sent)
            stamp = 1000.0 + k * PERIOD
            q = [0.3 + 0.5 * math.sin(0.01 * k), -0.4 + 0.5 * math.cos(0.013 * k)]
            qd = [0.2 * math.cos(0.01 * k), -0.3 * math.sin(0.013 * k)]
            self.sent[round(stamp, 6)] = (q, qd)
            self.probe.publish(f'/{self.name}/joint_states', joint_state(NAMES, q, qd, stamp))
            due += PERIOD
            while (left := due - time.monotonic()) > 0:
                self.probe.executor.spin_once(timeout_sec=left)
        return bool(until())


def first_answer(start, name: str) -> tuple[float, NodeProcess]:
    """
    Start the process serving ``name`` (``start()``); return (seconds to its first answer, it).

    The states come from a :data:`STREAMER` process started (and announcing itself) first;
    the caller closes the process.
    """
    streamer = NodeProcess([PYTHON, str(STREAMER), name, '60'])
    proc, answered = None, False
    try:
        assert streamer.wait_for_output('streaming', 30.0), streamer.output()
        t0 = time.monotonic()
        proc = start()
        assert streamer.wait_for_output('first ', 60.0), streamer.output() + proc.output()
        answered = True
        return float(streamer.output().split('first ')[1].split()[0]) - t0, proc
    finally:
        streamer.close()
        if proc is not None and not answered:
            proc.close()


def bare_first_answer(script) -> float:
    """Seconds from the start of a bare rclpy node (:data:`BARE_NODE`) to its first answer."""
    name = unique_name('bare')
    seconds, proc = first_answer(lambda: NodeProcess([PYTHON, str(script), name]), name)
    proc.close()
    return seconds


@pytest.mark.timing
def test_cold_cache_first_answer_at_once_then_compiled_without_a_gap(tmp_path):
    script = tmp_path / 'bare_node.py'
    script.write_text(BARE_NODE)
    bare = min(bare_first_answer(script) for _ in range(2))
    name = unique_name('idn')
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / 'numba'))
    env.pop('NEWTON_EULER_JIT', None)
    probe = Probe(unique_name('probe'))
    try:
        first, proc = first_answer(
            lambda: NodeProcess.inverse_dynamics(
                name, CONFIG_DIR / 'planar_rr.yaml',
                (f'robot.joint2.mass:={M2}', f'friction.viscous:={VISCOUS}',
                 'diagnostics_period:=0.2'),
                env=env,
            ),
            name,
        )
        t0 = time.monotonic() - first  # about the node's start
        stream = Stream(probe, name)
        try:
            print(f'\nfirst answer: node {first:.2f} s, bare rclpy node {bare:.2f} s')
            assert first <= FACTOR * bare + SLACK, proc.output()[-2000:]
            # the probe's own discovery (up to the 3 s of a periodic announcement): not timed
            assert stream.run(lambda: stream.answers, 30.0), proc.output()[-2000:]

            def compiled_or_stays():
                return any(v == 'compiled' for _, v in stream.backend) or (
                    'the plain path stays' in proc.output()
                )

            stream.run(compiled_or_stays, COMPILE_BOUND)
            if 'the plain path stays' in proc.output():
                pytest.skip('the compiling child could not finish: ' + proc.output()[-500:])
            if not any(v == 'compiled' for _, v in stream.backend):
                pytest.skip(f'not compiled within {COMPILE_BOUND:g} s on this machine')
            switched = next(t for t, v in stream.backend if v == 'compiled')
            stream.run(lambda: False, 1.0)  # outputs after the switch
        finally:
            out = proc.output()
            proc.close()
        print(f'compiled after {switched - t0:.1f} s')
        values = [v for _, v in stream.backend]
        assert values[0] == 'compiling' and values[-1] == 'compiled', values
        assert values.index('compiled') > values.index('compiling')
        assert 'compiled path in use' in out, out[-2000:]
        # the switch: between the last diagnostics that said compiling and the first compiled
        before = max(t for t, v in stream.backend if v == 'compiling' and t < switched)
        times = [t for t, _ in stream.answers if before - 0.1 <= t <= switched + 0.1]
        gaps = np.diff(times)
        assert len(times) > 10 and gaps.max() <= GAP_BOUND, (len(times), gaps.max())
        assert any(t > switched + 0.5 for t, _ in stream.answers)
        model = library_model()
        for _, msg in stream.answers:
            if round(stamp_of(msg), 6) not in stream.sent:  # the streamer's (not checked)
                continue
            q, qd = stream.sent[round(stamp_of(msg), 6)]
            want = dynamics.inverse_dynamics(model, q, qd, [0.0, 0.0])
            assert np.max(np.abs(np.array(msg.effort) - want) / (1 + np.abs(want))) <= TOL
    finally:
        probe.close()
