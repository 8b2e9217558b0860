"""
What this machine's test harness can do right now, for the ``timing`` tests to scale to.

A test whose subject is time or throughput measures its harness first and scales its target
to that (never below the nominal target), or skips with the reason when the machine cannot
produce the load at all: a slow or loaded machine must not fail a correct node.

* :func:`bare_node_shutdown` -- seconds a bare rclpy node (no model, no outputs) takes to end
  on SIGTERM here: the floor under any node's shutdown time on this machine.
* :func:`scaled_bound` -- a nominal bound, or a multiple of what the harness measured.
* :func:`sleep_overshoot` -- the worst overshoot of a short sleep in this process: how late any
  timer of this process can fire here.
* :data:`MIN_FLOOD_HZ` -- below this, a "flood" is no flood (10x the normal rate of 200 Hz).
"""

from __future__ import annotations

import functools
import signal
import sys
import time

from helpers.ros import NodeProcess
from helpers.ros import PYTHON
from helpers.ros import unique_name

#: a joint_states rate below this is not a flood (10x the normal test rate of 200 Hz)
MIN_FLOOD_HZ = 2000.0
#: a scaled bound is this many times what the harness measured (room for the load's jitter)
HEADROOM = 3.0

_BARE_NODE = (
    'import rclpy, sys\n'
    'from rclpy.executors import ExternalShutdownException\n'
    'rclpy.init()\n'
    'node = rclpy.create_node(sys.argv[1])\n'
    'print("ready", flush=True)\n'
    'try:\n'
    '    rclpy.spin(node)\n'
    'except (KeyboardInterrupt, ExternalShutdownException):\n'
    '    pass\n'
)


def scaled_bound(nominal: float, measured: float, what: str) -> float:
    """``max(nominal, HEADROOM x measured)``, printed with what was measured."""
    bound = max(nominal, HEADROOM * measured)
    print(f'timing: {what} {measured:.3f} s here -> bound {bound:.3f} s (nominal {nominal} s)')
    return bound


@functools.lru_cache(maxsize=None)
def bare_node_shutdown() -> float:
    """Seconds from SIGTERM to exit of a bare rclpy node on this machine (measured once)."""
    node = NodeProcess([PYTHON, '-c', _BARE_NODE, unique_name('bare_node')])
    try:
        if not node.wait_for_output('ready', 60):
            print('timing: the bare rclpy node did not start:', node.output()[-500:],
                  file=sys.stderr)
            return 0.0
        time.sleep(0.3)  # its DDS participant is announced, as a test node's is
        _, elapsed = node.stop(signal.SIGTERM, timeout=30.0)
        return elapsed
    finally:
        node.close()


def sleep_overshoot(period: float = 0.02, samples: int = 25) -> float:
    """Worst lateness [s] of ``time.sleep(period)`` over ``samples`` sleeps in this process."""
    worst = 0.0
    for _ in range(samples):
        t0 = time.monotonic()
        time.sleep(period)
        worst = max(worst, time.monotonic() - t0 - period)
    return worst
